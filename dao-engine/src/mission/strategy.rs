//! The strategies a mission compares, and the pilot that gives each vehicle its control at
//! every step.
//!
//! - [`Strategy::Dao`]: DAO replanning, [`dao_core::mission::Mission`] around the core planner.
//!   Every `M` steps (and at once when a vehicle is lost) the next problem is built from the
//!   filter's variance (and estimate, for a growing field) and the vehicles' actual states; the
//!   previous plan shifted by the executed steps is the warm start; the planner improves it
//!   within the per-replan budget (`--evals N`: at most `N` evaluations of `J`, deterministic;
//!   `--budget SECS`: wall clock) and the first `M` controls are flown.
//! - [`Strategy::OpenLoop`]: the frozen-prior plan, what `dao-host plan` makes: one plan at step
//!   0 from the prior, over the whole mission (its horizon is `T` steps, its forecast `F - K`
//!   past it with a rolling verification, the scenario's `F` with a fixed one), flown to the
//!   end without replanning. It gets the budget DAO spends over the whole mission in one go:
//!   `ceil(T / M)` times the per-replan budget. A lost vehicle simply stops; the others fly on.
//! - [`Strategy::Shrinking`]: DAO replanning every `M` steps with a horizon that shrinks to
//!   the mission's end: each plan runs `K' = T - s` steps and is verified as the open-loop
//!   plan is (rolling: `F' = T - s + (F - K)`, so `F' = T` in mission time when the scenario's
//!   `F = K`; fixed: `F' = F - s`). Its first plan is the open-loop plan (the same problem, the
//!   same warm start, the same budget); every later plan starts from the shifted tail of the
//!   last one, which is a candidate, so with nothing to disturb it its objective can only go
//!   down.
//! - [`Strategy::Lawnmower`]: boustrophedon lanes, see [`crate::mission::lawnmower`].
//! - [`Strategy::Greedy`]: the greedy information baseline, see [`crate::mission::greedy`].
//!
//! All of them fly through the same truth, current and measurement noise of a seed, start from
//! the scenario's states and feed the same filter.
//!
//! Each strategy has one *knob* that trades effort for information ([`Entry`]): the scale of
//! the control weight `Qu` the planning strategies plan with (`--effort-scales`; their effort
//! is still counted with the scenario's `Qu`), the lawnmower's passes over its pattern
//! (`--lawnmower-passes`) and the greedy baseline's speed as a multiple of the lawnmower's
//! one-pass speed (`--greedy-speeds`).

use std::time::Instant;

use dao_core::Real;
use dao_core::dynamics::{CONTROL_CAP, Control, State};
use dao_core::filter::Filter;

use dao_core::mission::{MissionIn, MissionSettings};
use dao_core::optimize::{Settings, Silent};
use dao_core::plan::Outcome;

use dao_core::plan::Evaluator;
use dao_ensemble::filter::EnsembleFilter;

use crate::capacity::{Grown, HostControls, HostLoaded, HostParallel, HostWorkspace, PLAN_HISTORY, PLAN_PAIRS};
use crate::ensemble::{HostPartial, Members};
use crate::error::{Error, InFile, Result};
use crate::format::ensemble::EnsembleSpec;
use crate::mission::greedy::Greedy;
use crate::mission::lawnmower::Lawnmower;
use crate::parallel::ParallelEvaluator;
use crate::plan::HostSearch;
use crate::watch::Watch;

/// A mission strategy.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum Strategy {
    /// DAO replanning every M steps.
    Dao,
    /// One DAO plan over the whole mission from the prior, never replanned.
    OpenLoop,
    /// DAO replanning every M steps over the rest of the mission (K' = T - s).
    #[cfg_attr(feature = "clap", value(name = "dao-shrinking"))]
    Shrinking,
    /// Boustrophedon lanes tracked by a feedback controller.
    Lawnmower,
    /// Every M steps each vehicle steers to the reachable point that most lowers the variance.
    Greedy,
    /// DAO replanning every M steps over the ensemble re-forecast from the analysis (an
    /// ensemble mission only).
    EnsembleDao,
    /// One DAO plan over the whole mission from the initial ensemble, never replanned (an
    /// ensemble mission only).
    EnsembleOpenLoop,
}

impl Strategy {
    /// Every strategy, in the default order of the tables.
    pub const ALL: [Strategy; 7] = [
        Strategy::Dao,
        Strategy::Shrinking,
        Strategy::OpenLoop,
        Strategy::Lawnmower,
        Strategy::Greedy,
        Strategy::EnsembleDao,
        Strategy::EnsembleOpenLoop,
    ];

    /// The name used in files and tables: `dao`, `dao-shrinking`, `open-loop`, `lawnmower`,
    /// `greedy`, `ensemble-dao`, `ensemble-open-loop`.
    pub fn name(self) -> &'static str {
        match self {
            Strategy::Dao => "dao",
            Strategy::OpenLoop => "open-loop",
            Strategy::Shrinking => "dao-shrinking",
            Strategy::Lawnmower => "lawnmower",
            Strategy::Greedy => "greedy",
            Strategy::EnsembleDao => "ensemble-dao",
            Strategy::EnsembleOpenLoop => "ensemble-open-loop",
        }
    }

    /// The strategy named `name` ([`Self::name`]).
    pub fn named(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|s| s.name() == name)
    }

    /// Whether it plans with DAO (its knob is the control-weight scale).
    pub fn plans(self) -> bool {
        matches!(
            self,
            Strategy::Dao
                | Strategy::OpenLoop
                | Strategy::Shrinking
                | Strategy::EnsembleDao
                | Strategy::EnsembleOpenLoop
        )
    }

    /// Whether it plans over the ensemble (and so needs an ensemble mission).
    pub fn ensemble(self) -> bool {
        matches!(self, Strategy::EnsembleDao | Strategy::EnsembleOpenLoop)
    }
}

/// One curve point of a mission: a strategy at one setting of its knob (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Entry {
    /// The strategy.
    pub strategy: Strategy,
    /// Its knob: the control-weight scale of a planning strategy (`Qu` times this), the
    /// lawnmower's passes, the greedy baseline's speed in lawnmower one-pass speeds (`> 0`).
    pub knob: f64,
    /// Whether the knob is part of the name (the strategy is flown at several settings, or at
    /// one that is not 1).
    pub labelled: bool,
}

impl Entry {
    /// The name used in files and tables: the strategy's, with `-x<knob>` when labelled
    /// (`dao-x0.1`, `lawnmower-x2`).
    pub fn name(&self) -> String {
        if self.labelled { format!("{}-x{}", self.strategy.name(), self.knob) } else { self.strategy.name().into() }
    }
}

/// The mission state with the host capacities.
pub type HostMission<T> = MissionIn<T, Grown>;

/// How long each plan may search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Budget {
    /// At most this many evaluations of `J` per plan (deterministic).
    Evaluations(usize),
    /// At most this many seconds of wall clock per plan.
    Seconds(f64),
}

impl Budget {
    /// This budget `times` over (the open-loop plan's share).
    pub fn times(self, times: usize) -> Self {
        match self {
            Budget::Evaluations(n) => Budget::Evaluations(n.saturating_mul(times.max(1))),
            Budget::Seconds(s) => Budget::Seconds(s * times.max(1) as f64),
        }
    }
}

/// One replan: when, how long, and what the plan predicted.
#[derive(Debug, Clone, PartialEq)]
pub struct Replan {
    /// Mission step at which it was made.
    pub step: usize,
    /// Its horizon `K'` (steps).
    pub horizon: usize,
    /// Evaluations of `J` spent.
    pub evaluations: usize,
    /// Why the search stopped (the core's status name).
    pub status: &'static str,
    /// The plan's predicted trace term `sum_j t_j pF_j`.
    pub predicted_trace: f64,
    /// The plan's predicted effort term.
    pub predicted_effort: f64,
    /// Wall time of the replan (seconds).
    pub seconds: f64,
}

/// The controls of one step for every vehicle of the scenario (`None`: lost, or no plan), and
/// the replan made first, if any.
pub type Step<T> = (Vec<Option<Control<T>>>, Option<Replan>);

/// A planning strategy's state: its loaded scenario, mission and planner.
pub struct Planned<'a, T: Real> {
    loaded: HostLoaded<'a, T>,
    mission: Box<HostMission<T>>,
    search: Box<HostSearch<T>>,
    /// What every replan evaluates on.
    engine: Engine<T>,
    settings: Settings<T>,
    /// The budget of the first plan (step 0).
    first: Budget,
    /// The budget of every later plan.
    budget: Budget,
    replans: bool,
    source: &'a str,
}

/// What a planning strategy's replans evaluate `J` on.
pub enum Engine<T: Real> {
    /// The diagonal field's threaded engine (the same bits for any thread count).
    Diagonal(Box<HostParallel<T>>),
    /// The ensemble's engine over the analysed ensemble, re-forecast at every replan.
    Ensemble(Box<EnsembleEngine<T>>),
}

impl<T: Real> Engine<T> {
    /// The diagonal engine on `threads` threads.
    pub fn diagonal(threads: usize) -> Self {
        Engine::Diagonal(Box::new(HostParallel::<T>::new(threads)))
    }
}

/// The ensemble engine of a planning strategy: at every replan the analysed anomalies are run
/// forward by the ensemble's model to the plan's horizon and forecast step
/// ([`dao_ensemble::free_forecast`]) and the plan is made over that factor, localised as the
/// scenario's ensemble says.
pub struct EnsembleEngine<T: Real> {
    /// The ensemble member of the scenario (for its localisation).
    pub spec: EnsembleSpec,
    /// The ensemble's field model.
    pub model: dao_ensemble::Model,
    /// Its multiplicative inflation per step.
    pub inflation: f64,
    /// Threads each evaluation runs on (the same bits for any count).
    pub threads: usize,
    workspace: Box<HostWorkspace<T>>,
    total: Box<HostPartial<T>>,
}

impl<T: Real> EnsembleEngine<T> {
    /// The engine over the field model `model` with inflation `inflation`, localised as `spec`.
    pub fn new(spec: EnsembleSpec, model: dao_ensemble::Model, inflation: f64, threads: usize) -> Self {
        let (workspace, total) = (Box::new(HostWorkspace::<T>::new()), Box::new(HostPartial::<T>::new()));
        Self { spec, model, inflation, threads, workspace, total }
    }
}

/// Gives every vehicle its control, step by step.
pub enum Pilot<'a, T: Real> {
    /// DAO replanning or the open-loop plan.
    Planned(Box<Planned<'a, T>>),
    /// The lawnmower (computed in `f64`).
    Lawnmower(Box<Lawnmower>),
    /// The greedy baseline (computed in `f64`).
    Greedy(Box<Greedy>),
}

impl<'a, T: Real> Pilot<'a, T> {
    /// A planning pilot over `loaded` (the scenario for DAO, the whole-mission scenario for
    /// open loop and the shrinking horizon), replanning every `settings.replan_every` steps if
    /// `replans`, with `first` for the plan at step 0 and `budget` for every later one, each
    /// plan evaluated on `engine`; `source` names the scenario in errors.
    pub fn planned(
        loaded: HostLoaded<'a, T>,
        initial: &HostControls<T>,
        settings: MissionSettings,
        (first, budget): (Budget, Budget),
        replans: bool,
        engine: Engine<T>,
        source: &'a str,
    ) -> Result<Self> {
        let mut mission = Box::new(HostMission::<T>::new());
        mission.start(&loaded.problem, settings, initial).in_file(source)?;
        let plan_settings = crate::plan::settings::<T>(&loaded.optimizer, None, PLAN_PAIRS);
        Ok(Pilot::Planned(Box::new(Planned {
            loaded,
            mission,
            search: Box::new(HostSearch::<T>::new()),
            engine,
            settings: plan_settings,
            first,
            budget,
            replans,
            source,
        })))
    }

    /// Sets the budget of every plan made from now on (a planning pilot's; the others do not
    /// plan).
    pub fn set_budget(&mut self, budget: Budget) {
        if let Pilot::Planned(p) = self {
            (p.first, p.budget) = (budget, budget);
        }
    }

    /// The control the current plan gives vehicle `i` at mission step `at` (`None`: no plan
    /// covers it, or the pilot does not plan ahead).
    pub fn planned_control(&self, i: usize, at: usize) -> Option<Control<T>> {
        match self {
            Pilot::Planned(p) => p.mission.control(i, at),
            Pilot::Lawnmower(_) | Pilot::Greedy(_) => None,
        }
    }

    /// Reports vehicle `i` lost; returns whether the pilot replans at once.
    pub fn lose(&mut self, i: usize) -> Result<bool> {
        match self {
            Pilot::Planned(p) => {
                p.mission.lose(i).in_file("--lose-vehicle")?;
                Ok(p.replans)
            }
            Pilot::Lawnmower(_) | Pilot::Greedy(_) => Ok(false),
        }
    }

    /// The controls of mission step `step` for every vehicle of the scenario (`None` for a
    /// lost one), replanning first when due (or when `force`d), with the filter's state (per
    /// cell, and in an ensemble mission the ensemble filter's) and the actual `states` (one per
    /// vehicle of the scenario); the replan made, if any. A replan's search also stops when
    /// `watch` asks ([`Watch::stopped`]).
    pub fn controls(
        &mut self,
        step: usize,
        (filter, ensemble): (&Filter<'_, T>, Option<&EnsembleFilter>),
        states: &[State<T>],
        lost: &[bool],
        force: bool,
        watch: &dyn Watch,
    ) -> Result<Step<T>> {
        match self {
            Pilot::Planned(p) => p.controls(step, (filter, ensemble), states, force, watch),
            Pilot::Lawnmower(l) => {
                let out = states
                    .iter()
                    .enumerate()
                    .map(|(i, q)| {
                        (!lost.get(i).copied().unwrap_or(true)).then(|| {
                            let u = l.control(i, step, &q.map(|x| x.as_f64()));
                            u.map(T::of_f64)
                        })
                    })
                    .collect();
                Ok((out, None))
            }
            Pilot::Greedy(g) => {
                let states: Vec<State<f64>> = states.iter().map(|q| q.map(|x| x.as_f64())).collect();
                let variance: Vec<f64> = filter.variance().iter().map(|p| p.as_f64()).collect();
                let out = g.controls(step, &states, lost, &variance)?;
                Ok((out.into_iter().map(|u| u.map(|u| u.map(T::of_f64))).collect(), None))
            }
        }
    }
}

impl<T: Real> Planned<'_, T> {
    /// See [`Pilot::controls`].
    fn controls(
        &mut self,
        step: usize,
        (filter, ensemble): (&Filter<'_, T>, Option<&EnsembleFilter>),
        states: &[State<T>],
        force: bool,
        watch: &dyn Watch,
    ) -> Result<Step<T>> {
        let first = step == 0;
        let due = first || (self.replans && (self.mission.replan_due() || force));
        let mut made = None;
        if due && !self.mission.vehicles().is_empty() {
            let source = self.source;
            let base = &self.loaded.problem;
            let problem = self.mission.problem(base, filter, states).in_file(source)?;
            let limits: Vec<Option<[T; CONTROL_CAP]>> = self.loaded.limits.iter().copied().collect();
            let start = Instant::now();
            let budget = if first { self.first } else { self.budget };
            let deadline = match budget {
                Budget::Seconds(s) => Some(s),
                Budget::Evaluations(n) => {
                    self.settings.stopping.max_evaluations = n.max(1);
                    None
                }
            };
            let mut budget = || watch.stopped() || deadline.is_some_and(|s| start.elapsed().as_secs_f64() >= s);
            let (mission, search, settings) = (&mut self.mission, &mut self.search, &self.settings);
            let mut replan = |evaluator: &mut dyn Evaluator<T, Grown>| {
                mission.replan_by(search, evaluator, &problem, &limits, settings, &mut budget, &mut Silent)
            };
            let outcome: Outcome<T, PLAN_HISTORY> = match &mut self.engine {
                Engine::Diagonal(parallel) => {
                    replan(&mut ParallelEvaluator { problem: &problem, parallel }).in_file(source)?
                }
                Engine::Ensemble(e) => {
                    let Some(analysed) = ensemble else {
                        return Err(Error::internal("an ensemble strategy flown without an ensemble filter"));
                    };
                    let m = analysed.members();
                    let z0: Vec<T> = analysed.anomalies().iter().map(|x| T::of_f64(*x)).collect();
                    let fail = |e: dao_ensemble::Error| Error::input(source, format_args!("ensemble re-forecast: {e}"));
                    let factor =
                        dao_ensemble::free_forecast(&e.model, &z0, m, problem.steps(), problem.forecast(), e.inflation)
                            .map_err(fail)?;
                    let members = Members::Built { z0, factor };
                    let (workspace, total) = (&mut e.workspace, &mut e.total);
                    let mut evaluator =
                        crate::ensemble::evaluator(&problem, &members, &e.spec, workspace, total, e.threads, source)?;
                    let out = replan(&mut evaluator);
                    match (out, evaluator.take_failure()) {
                        (Ok(o), _) => o,
                        (Err(_), Some(failure)) => return Err(Error::input(source, failure)),
                        (Err(e), None) => return Err(Error::input(source, e)),
                    }
                }
            };
            made = Some(Replan {
                step,
                horizon: problem.steps(),
                evaluations: outcome.report.evaluations,
                status: outcome.report.status.name(),
                predicted_trace: outcome.cost.trace.as_f64(),
                predicted_effort: outcome.cost.effort.as_f64(),
                seconds: start.elapsed().as_secs_f64(),
            });
        }
        let n = states.len();
        let controls: Vec<Option<Control<T>>> = (0..n).map(|i| self.mission.control(i, step)).collect();
        if !self.mission.vehicles().is_empty() {
            self.mission.advance(1).in_file(self.source)?;
        }
        Ok((controls, made))
    }
}

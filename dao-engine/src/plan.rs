//! Planning a scenario on the host: the on-board planner's search over the host's threaded
//! evaluation, producing a [`PlanFile`] and the maps a picture needs.
//!
//! [`search`] is the one search on the host: every surface that plans (`dao-host plan`, the
//! ensemble engine, the MPI ranks, `dao-host paper`, `dao-host bench`, Python) runs it over its
//! own [`Evaluator`]. It checks the scenario's actuator limits, takes the scenario's optimiser
//! settings with the caller's iteration cap and L-BFGS pairs, and runs
//! [`dao_core::plan::SearchIn`] (the paper's algorithm: L-BFGS by default, inside the limits)
//! under a wall-clock limit (the core's budget hook). Each iteration's `J`, projected-gradient
//! norm and evaluation count go to the caller's [`Watch`], and the iteration itself (its point
//! included) to the caller's observer.
//!
//! [`plan_with`] is the road of a scenario file: loaded exactly as a vehicle loads it, planned
//! by [`search`] on [`Parallel`], written up as a [`Planned`].

use std::time::{Duration, Instant};

use dao_core::Real;
use dao_core::optimize::{Observer, Progress, Settings, Silent, observe};
use dao_core::plan::{Evaluator, Outcome};
use dao_core::scenario::OptimizerSpec;
use dao_core::sweep::Maps;

use crate::capacity::{Grown, HostControls, HostLoaded, LANES, PLAN_HISTORY, PLAN_PAIRS, check_lanes};
use crate::error::{InFile, Result};
use crate::format::controls_file::ControlShape;
use crate::format::plan_file::PlanFile;
use crate::held::Held;
use crate::parallel::{Parallel, ParallelEvaluator};
use crate::session::{Precision, waypoints};
use crate::watch::Watch;
use dao_ensemble::split::Split;

/// The planner's search with the host capacities.
pub type HostSearch<T> = dao_core::plan::SearchIn<T, Grown, PLAN_PAIRS>;

/// What a run produced: the plan file and `J` at the initial controls.
#[derive(Debug, Clone, PartialEq)]
pub struct Planned {
    /// The plan.
    pub plan: PlanFile,
    /// `J` at the scenario's initial controls.
    pub initial_cost: f64,
    /// The arithmetic used.
    pub precision: Precision,
    /// Every vehicle's waypoints `(x, y)` at steps `0..=K` under the initial controls.
    pub initial_waypoints: Vec<Vec<[f64; 2]>>,
    /// The prior variance `p0` per cell (`j = iy * nx + ix`).
    pub p0: Vec<f64>,
    /// The forecast variance `pF` per cell under the plan.
    pub forecast: Vec<f64>,
}

/// How the host plans: what the command line can change about a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanOptions {
    /// Most iterations (the scenario's `optimizer.max_iterations` when `None`).
    pub max_iters: Option<u32>,
    /// Wall-clock limit, keeping the best controls found.
    pub time_limit: Option<Duration>,
    /// Threads sweeping bands of cells (the bits do not depend on it).
    pub threads: usize,
    /// Sweep lanes `B`, one of [`crate::capacity::LANE_CHOICES`] (the bits depend on it).
    pub lanes: usize,
    /// L-BFGS pairs kept, 1 to [`PLAN_PAIRS`] (the bits depend on it).
    pub pairs: usize,
}

impl Default for PlanOptions {
    fn default() -> Self {
        Self { max_iters: None, time_limit: None, threads: 1, lanes: LANES, pairs: PLAN_PAIRS }
    }
}

/// The planner settings a scenario's optimiser section asks for (`max_iterations` replaced by
/// `max_iters` if given), keeping `pairs` L-BFGS pairs.
pub fn settings<T: Real>(spec: &OptimizerSpec, max_iters: Option<u32>, pairs: usize) -> Settings<T> {
    let mut s = spec.settings::<T>();
    if let Some(n) = max_iters {
        s.stopping.max_iterations = n as usize;
    }
    s.pairs = Some(pairs);
    s
}

/// The longest wall-clock limit a plan takes, in seconds (about 32 years).
pub const MAX_TIME_LIMIT: f64 = 1e9;

/// `seconds` as a plan's wall-clock limit; `name` (a flag or an argument) names it in errors.
///
/// # Errors
///
/// An input error about `name` unless `seconds` is finite, `> 0` and at most
/// [`MAX_TIME_LIMIT`].
pub fn time_limit(seconds: f64, name: &str) -> Result<Duration> {
    if seconds.is_finite() && seconds > 0.0 && seconds <= MAX_TIME_LIMIT {
        return Ok(Duration::from_secs_f64(seconds));
    }
    let why = format!("must be a number of seconds > 0 and at most {MAX_TIME_LIMIT:e}, got {seconds:e}");
    Err(crate::error::Error::input(name, why))
}

/// How a search is limited: iterations, wall clock and the L-BFGS pairs it keeps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Most iterations (the scenario's `optimizer.max_iterations` when `None`).
    pub max_iters: Option<u32>,
    /// Wall-clock limit, keeping the best controls found.
    pub time_limit: Option<Duration>,
    /// L-BFGS pairs kept, 1 to [`PLAN_PAIRS`].
    pub pairs: usize,
}

/// The one search on the host, which every planning surface runs (the `plan` command, the
/// ensemble engine, the MPI ranks, the `paper` cases, the bench, Python): `search` improves
/// `start` by `evaluator`'s evaluations with the settings of `loaded`'s optimiser section as
/// `limits` change them, inside `loaded`'s actuator limits (checked here), stopped by the time
/// limit or by `watch` ([`Watch::stopped`]: the caller then returns [`crate::error::Error::Stopped`]
/// instead of the outcome). Every iteration is shown on `watch` and passed to `observer` (the
/// iterate included).
///
/// # Errors
///
/// Those of [`dao_core::plan::check_limits`] and of the search.
pub fn search<T: Real, E: Evaluator<T, Grown> + ?Sized>(
    search: &mut HostSearch<T>,
    evaluator: &mut E,
    loaded: &HostLoaded<'_, T>,
    start: &HostControls<T>,
    limits: &Limits,
    watch: &dyn Watch,
    observer: &mut dyn Observer<HostControls<T>>,
) -> dao_core::Result<Outcome<T, PLAN_HISTORY>> {
    dao_core::plan::check_limits(&loaded.problem, &loaded.limits)?;
    let settings = settings::<T>(&loaded.optimizer, limits.max_iters, limits.pairs);
    watch.begin(settings.stopping.max_iterations as u64, "");
    let mut shown = observe(|p: &Progress<'_, HostControls<T>>| {
        let note =
            format!("J {:.8e}  |pg| {:.3e}  evaluations {}", p.value.as_f64(), p.pg_norm.as_f64(), p.evaluations);
        watch.reach(p.iteration as u64, &note);
        observer.iteration(p);
    });
    let begun = Instant::now();
    let time_limit = limits.time_limit;
    let mut budget = || watch.stopped() || time_limit.is_some_and(|limit| begun.elapsed() >= limit);
    let outcome =
        search.run::<_, PLAN_HISTORY, _, _>(evaluator, start, &loaded.limits, &settings, &mut budget, &mut shown);
    watch.end();
    outcome
}

/// The plan file of a search's `outcome`: its best controls as `controls`, their `waypoints`,
/// `J` and its parts, the report, and the sweep lanes and L-BFGS pairs that set its bits.
pub(crate) fn plan_file<T: Real, const H: usize>(
    controls: crate::format::controls_file::ControlTable,
    waypoints: Vec<Vec<[f64; 2]>>,
    outcome: &dao_core::plan::Outcome<T, H>,
    lanes: usize,
    pairs: usize,
) -> PlanFile {
    let report = &outcome.report;
    PlanFile {
        controls,
        waypoints,
        cost: outcome.cost.total.as_f64(),
        trace_term: outcome.cost.trace.as_f64(),
        effort_term: outcome.cost.effort.as_f64(),
        status: report.status.name().to_string(),
        iterations: report.iterations,
        evaluations: report.evaluations,
        history: report.history.iter().map(|v| v.as_f64()).collect(),
        lanes,
        pairs,
    }
}

/// Plans the validated postcard scenario `bytes` in precision `T` as `options` say. `source`
/// names the scenario in errors.
///
/// # Errors
///
/// An input error naming `--lanes` for lanes outside [`crate::capacity::LANE_CHOICES`] or
/// `--pairs` for pairs outside `1..=PLAN_PAIRS`, then those of loading and planning.
pub fn plan_with<T: Real>(bytes: &[u8], source: &str, options: &PlanOptions, watch: &dyn Watch) -> Result<Planned> {
    plan_split::<T>(bytes, source, options, watch, None, None)
}

/// [`plan_with`] with the search's evaluations shared with other processes through `split`
/// (see [`dao_ensemble::split`]); the maps of the [`Planned`] are then evaluated on this process
/// alone, after the search. With `held`, `bytes` is a lean scenario and this process holds
/// only the cells of its own bands ([`crate::held`]): its [`Planned`] then has no maps
/// (empty `p0`, `forecast` and initial waypoints), since it cannot evaluate the other cells.
///
/// # Errors
///
/// As [`plan_with`].
pub fn plan_split<'a, T: Real>(
    bytes: &'a [u8],
    source: &str,
    options: &PlanOptions,
    watch: &dyn Watch,
    split: Option<Box<dyn Split<T>>>,
    held: Option<&'a Held>,
) -> Result<Planned> {
    check_lanes(options.lanes, "--lanes")?;
    if !(1..=PLAN_PAIRS).contains(&options.pairs) {
        let why = format!("must be in 1..={PLAN_PAIRS} (the host planner's room), got {}", options.pairs);
        return Err(crate::error::Error::input("--pairs", why));
    }
    match options.lanes {
        1 => plan_in::<T, 1>(bytes, source, options, watch, split, held),
        2 => plan_in::<T, 2>(bytes, source, options, watch, split, held),
        4 => plan_in::<T, 4>(bytes, source, options, watch, split, held),
        _ => plan_in::<T, 8>(bytes, source, options, watch, split, held),
    }
}

/// [`plan_with`] with `B` lanes.
fn plan_in<'a, T: Real, const B: usize>(
    bytes: &'a [u8],
    source: &str,
    options: &PlanOptions,
    watch: &dyn Watch,
    split: Option<Box<dyn Split<T>>>,
    held: Option<&'a Held>,
) -> Result<Planned> {
    let &PlanOptions { max_iters, time_limit, threads, lanes: _, pairs } = options;
    let mut initial = Box::new(HostControls::<T>::empty());
    let mut loaded = dao_core::scenario::load::<T, Grown>(bytes, &mut initial).in_file(source)?;
    if let Some(held) = held {
        let field = held.field(loaded.problem.field());
        loaded.problem = loaded.problem.clone().with_field(field).in_file(source)?;
    }
    let shape = ControlShape::of(&loaded.problem);
    let mut found = Box::new(HostSearch::<T>::new());
    let mut engine = Parallel::<T, Grown, B>::new(threads);
    engine.set_split(split);
    let mut evaluator = ParallelEvaluator { problem: &loaded.problem, parallel: &mut engine };
    let limits = Limits { max_iters, time_limit, pairs };
    let outcome = search(&mut found, &mut evaluator, &loaded, &initial, &limits, watch, &mut Silent).in_file(source)?;
    if watch.stopped() {
        return Err(crate::error::Error::Stopped);
    }
    engine.set_split(None);
    let table = shape.table(found.best());
    let plan = plan_file(table, waypoints(&loaded.problem, engine.workspace().positions()), &outcome, B, pairs);
    let precision = Precision::of::<T>();
    let problem = &loaded.problem;
    if held.is_some() {
        let (initial_cost, initial_waypoints) = (outcome.initial.total.as_f64(), Vec::new());
        return Ok(Planned { plan, initial_cost, precision, initial_waypoints, p0: Vec::new(), forecast: Vec::new() });
    }
    let (grid, field) = (problem.grid(), problem.field());
    let p0 = (0..grid.cells())
        .map(|j| field.p0.at(j, grid.position(j)).map(|p| p.as_f64()))
        .collect::<dao_core::Result<_>>()
        .in_file(source)?;
    let mut forecast = vec![T::ZERO; grid.cells()];
    engine
        .run(problem, found.best(), None, Maps { forecast: Some(&mut forecast), sensitivity: None })
        .in_file(source)?;
    engine.run(problem, &initial, None, Maps::default()).in_file(source)?;
    let initial_waypoints = waypoints(problem, engine.workspace().positions());
    let forecast = forecast.iter().map(|v| v.as_f64()).collect();
    Ok(Planned { plan, initial_cost: outcome.initial.total.as_f64(), precision, initial_waypoints, p0, forecast })
}

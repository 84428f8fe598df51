//! The on-board planner: the paper's algorithm run to a plan.
//!
//! The paper's steps 1 to 5 (propagate the vehicles and the covariance, run the adjoint, form
//! `dJ/du`, step with a line search, repeat) are [`PlannerIn::plan`]: a [`WorkspaceIn`] evaluates
//! `J` and its gradient ([`WorkspaceEvaluator`]), an [`Optimizer`] (L-BFGS by default) improves the
//! controls inside the actuator limits, and the caller's [`Budget`] can stop it at a deadline of
//! its own clock (polled between iterations, before every trial evaluation and between two bands
//! of cells inside it, see [`crate::optimize::budget`]). Everything lives in one struct with a
//! `const fn` constructor, so a vehicle can keep its planner in a `static`.
//!
//! Memory, with `C = size_of::<Controls<T, NV, NK>>()`:
//!
//! ```text
//! size_of::<Planner<T, NV, NK, B, M>>() = size_of::<Workspace<T, NV, NK, B>>()
//!                                       + size_of::<Optimizer<Controls<T, NV, NK>, M>>()
//!                                       + 2 * C                  // lower and upper bounds
//! size_of::<Optimizer<..>>() = (6 + 2M) * C + (2M + 33) * size_of::<T>() + 3 * size_of::<usize>()
//! ```
//!
//! (rounded up to alignment; pinned by a test). The optimiser's part grows with history length
//! x vehicles x steps x control size. For the paper example in `f32` (`NV = 2`, `NK = 300`, so
//! `C = 4,816` bytes) with `M = 8` and `B = 1`, on a 64-bit host: 34,840 + 106,176 + 9,632 =
//! 150,648 bytes.

use crate::Real;
use crate::controls::ControlsIn;
use crate::dynamics::CONTROL_CAP;
use crate::error::{Error, Location, Result, non_negative, positive};
use crate::optimize::{Budget, Objective, Observer, Optimizer, Report, Settings, Silent, Vector};
use crate::problem::ProblemIn;
use crate::scenario::LoadedIn;
use crate::storage::{Fixed, Fleet, Layout, List};
use crate::sweep::Maps;
use crate::vehicle::Vehicle;
use crate::workspace::{Cost, WorkspaceIn};

/// Evaluates `J` of one fixed problem at given controls, with the gradient on request. The
/// core's [`WorkspaceEvaluator`] runs in a [`WorkspaceIn`]; a host can run the same bands on threads.
pub trait Evaluator<T: Real, L: Layout> {
    /// `J` and its parts at `controls`; `dJ/du` into `grad` when given.
    fn evaluate(&mut self, controls: &ControlsIn<T, L>, grad: Option<&mut ControlsIn<T, L>>) -> Result<Cost<T>>;

    /// [`Self::evaluate`], stopping part way with [`crate::Error::Interrupted`] when `budget`
    /// answers `true` at one of the evaluation's own polls (the core's evaluator polls between
    /// two bands of cells). The planner uses it for the line search's trial points; the start
    /// point and the final evaluation of the best plan are never interrupted. The default
    /// ignores the budget.
    fn evaluate_within(
        &mut self,
        controls: &ControlsIn<T, L>,
        grad: Option<&mut ControlsIn<T, L>>,
        budget: &mut dyn Budget,
    ) -> Result<Cost<T>> {
        let _ = budget;
        self.evaluate(controls, grad)
    }
}

/// The core's [`Evaluator`]: `J(u)` of one problem, evaluated sequentially in a [`WorkspaceIn`].
pub struct WorkspaceEvaluator<'w, 'p, 'a, T: Real, L: Layout, const B: usize> {
    /// The problem.
    pub problem: &'p ProblemIn<'a, T, Fleet<T, L>>,
    /// Where evaluations run.
    pub workspace: &'w mut WorkspaceIn<T, L, B>,
}

impl<T: Real, L: Layout, const B: usize> Evaluator<T, L> for WorkspaceEvaluator<'_, '_, '_, T, L, B> {
    fn evaluate(&mut self, controls: &ControlsIn<T, L>, grad: Option<&mut ControlsIn<T, L>>) -> Result<Cost<T>> {
        match grad {
            Some(g) => self.workspace.gradient(self.problem, controls, g, Maps::default()),
            None => self.workspace.evaluate(self.problem, controls, Maps::default()),
        }
    }

    fn evaluate_within(
        &mut self,
        controls: &ControlsIn<T, L>,
        grad: Option<&mut ControlsIn<T, L>>,
        budget: &mut dyn Budget,
    ) -> Result<Cost<T>> {
        match grad {
            Some(g) => self.workspace.gradient_within(self.problem, controls, g, Maps::default(), budget),
            None => self.workspace.evaluate_within(self.problem, controls, Maps::default(), budget),
        }
    }
}

/// Any [`Evaluator`] as the optimiser's [`Objective`].
struct AsObjective<'e, E: ?Sized>(&'e mut E);

impl<T: Real, L: Layout, E: Evaluator<T, L> + ?Sized> Objective<ControlsIn<T, L>> for AsObjective<'_, E> {
    fn evaluate(&mut self, x: &ControlsIn<T, L>, grad: &mut ControlsIn<T, L>) -> Result<T> {
        Ok(self.0.evaluate(x, Some(grad))?.total)
    }

    fn evaluate_within(
        &mut self,
        x: &ControlsIn<T, L>,
        grad: &mut ControlsIn<T, L>,
        budget: &mut dyn Budget,
    ) -> Result<T> {
        Ok(self.0.evaluate_within(x, Some(grad), budget)?.total)
    }
}

/// What a planning run produced (the plan itself is [`SearchIn::best`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome<T, const H: usize> {
    /// The optimiser's report: status, iterations, evaluations, `J` history.
    pub report: Report<T, H>,
    /// `J` and its parts at the initial controls.
    pub initial: Cost<T>,
    /// `J` and its parts at the best plan (never above `initial.total`).
    pub cost: Cost<T>,
}

/// The optimiser's side of a planner: its state and the bound vectors, for any [`Evaluator`].
pub struct SearchIn<T: Real, L: Layout, const M: usize> {
    optimizer: Optimizer<ControlsIn<T, L>, M>,
    lower: ControlsIn<T, L>,
    upper: ControlsIn<T, L>,
}

/// A search in fixed storage for at most `NV` vehicles and `NK` steps, with room for `M` L-BFGS
/// pairs.
pub type Search<T, const NV: usize, const NK: usize, const M: usize> = SearchIn<T, Fixed<NV, NK>, M>;

impl<T: Real, L: Layout, const M: usize> SearchIn<T, L, M> {
    /// Empty storage. A `const fn`, so it can initialise a `static`.
    pub const fn new() -> Self {
        Self { optimizer: Optimizer::new(), lower: ControlsIn::empty(), upper: ControlsIn::empty() }
    }

    /// Improves `initial` by the evaluations of `evaluator` within the per-vehicle actuator
    /// limits `limits` (`|u_c| <= limits[i][c]`; `None` or a missing entry leaves a vehicle
    /// unbounded), until a stopping rule of `settings` or the `budget` ends the run. The best
    /// plan is then [`Self::best`], and the evaluator's last evaluation was of that plan.
    pub fn run<E, const H: usize, Bu: Budget + ?Sized, Ob: Observer<ControlsIn<T, L>> + ?Sized>(
        &mut self,
        evaluator: &mut E,
        initial: &ControlsIn<T, L>,
        limits: &[Option<[T; CONTROL_CAP]>],
        settings: &Settings<T>,
        budget: &mut Bu,
        observer: &mut Ob,
    ) -> Result<Outcome<T, H>>
    where
        E: Evaluator<T, L> + ?Sized,
    {
        let start = evaluator.evaluate(initial, None)?;
        let bounded = self.set_bounds(initial, limits);
        let bounds = if bounded { Some((&self.lower, &self.upper)) } else { None };
        let report =
            self.optimizer.minimize(&mut AsObjective(evaluator), initial, bounds, settings, budget, observer)?;
        let cost = evaluator.evaluate(self.optimizer.best(), None)?;
        Ok(Outcome { report, initial: start, cost })
    }

    /// Fills the bound vectors from the limits; false when no vehicle is limited.
    fn set_bounds(&mut self, shape: &ControlsIn<T, L>, limits: &[Option<[T; CONTROL_CAP]>]) -> bool {
        self.lower.copy_from(shape);
        self.upper.copy_from(shape);
        let mut any = false;
        for v in 0..shape.vehicles() {
            let limit = limits.get(v).copied().flatten();
            any |= limit.is_some();
            let (lo, hi) = match limit {
                Some(l) => (l.map(|x| -x), l),
                None => {
                    ([T::min_value().unwrap_or(T::ZERO); CONTROL_CAP], [T::max_value().unwrap_or(T::ZERO); CONTROL_CAP])
                }
            };
            self.lower.vehicle_mut(v).fill(lo);
            self.upper.vehicle_mut(v).fill(hi);
        }
        any
    }

    /// The best plan of the last run.
    pub fn best(&self) -> &ControlsIn<T, L> {
        self.optimizer.best()
    }
}

impl<T: Real, L: Layout, const M: usize> Default for SearchIn<T, L, M> {
    fn default() -> Self {
        Self::new()
    }
}

/// Checks actuator limits for `problem` (`limits[i][c]` bounds `|u_c|` of vehicle `i`): at most
/// one entry per vehicle, and each limit finite and strictly positive on the components the
/// vehicle's model uses (a zero limit would freeze it), finite and `>= 0` on the others.
///
/// # Errors
///
/// [`Error::SizeMismatch`] at `control_limits` for more entries than vehicles;
/// [`Error::NonFinite`], [`Error::NotPositive`] or [`Error::Negative`] at
/// `vehicles[i].control_limits[c]`.
pub fn check_limits<T: Real, F: List<Vehicle<T>>>(
    problem: &ProblemIn<'_, T, F>,
    limits: &[Option<[T; CONTROL_CAP]>],
) -> Result<()> {
    let fleet = problem.fleet();
    if limits.len() > fleet.len() {
        let at = Location::field("control_limits");
        return Err(Error::SizeMismatch { at, expected: fleet.len(), got: limits.len() });
    }
    for (i, (limit, vehicle)) in limits.iter().zip(fleet).enumerate() {
        let Some(limit) = limit else { continue };
        for (c, l) in limit.iter().enumerate() {
            let at = Location::vehicle(i, "control_limits").at(c);
            if c < vehicle.dynamics.control_dim() {
                positive(at, *l)?;
            } else {
                non_negative(at, *l)?;
            }
        }
    }
    Ok(())
}

/// Checks that `controls` are coordinates of the precision (magnitude at most
/// [`crate::error::length_limit`]) and keep within the actuator limits `limits`
/// (`|u_c| <= limits[i][c]`, as every plan of [`SearchIn::run`] does); `None` or a missing entry
/// leaves a vehicle without an actuator limit.
///
/// # Errors
///
/// [`Error::Range`] at the first control past the coordinate limit (`vehicles[i].controls[k]`);
/// [`Error::Limit`] at the first control beyond its actuator limit (`vehicles[i].controls[k]`,
/// component `c`).
pub fn check_within<T: Real, L: Layout>(
    controls: &ControlsIn<T, L>,
    limits: &[Option<[T; CONTROL_CAP]>],
) -> Result<()> {
    let max = crate::error::length_limit::<T>();
    for i in 0..controls.vehicles() {
        for (k, u) in controls.vehicle(i).iter().enumerate() {
            if let Some(x) = u.iter().find(|x| x.as_f64().is_nan() || x.as_f64().abs() > max) {
                let at = Location::vehicle(i, "controls").at(k);
                let reason = "the largest magnitude of a control component, a coordinate of this precision";
                return Err(Error::Range { at, value: x.as_f64(), min: -max, max, reason });
            }
        }
    }
    for (i, limit) in limits.iter().enumerate().take(controls.vehicles()) {
        let Some(limit) = limit else { continue };
        for (k, u) in controls.vehicle(i).iter().enumerate() {
            for (c, (x, l)) in u.iter().zip(limit).enumerate() {
                if x.abs() > *l {
                    let at = Location::vehicle(i, "controls").at(k);
                    return Err(Error::Limit { at, component: c, value: x.as_f64(), limit: l.as_f64() });
                }
            }
        }
    }
    Ok(())
}

/// Sweep lanes of a [`Planner`] whose type does not name them: 4 cells per block, which suits
/// a microcontroller's registers and a host's 128-bit vectors alike.
pub const DEFAULT_LANES: usize = 4;

/// L-BFGS pairs of a [`Planner`] whose type does not name them.
pub const DEFAULT_PAIRS: usize = 8;

/// Values of `J` that [`PlannerIn::plan`] records in its report's history (the start point and
/// the first iterations; later ones are counted in `history_dropped`).
pub const SUMMARY_HISTORY: usize = 64;

/// What [`PlannerIn::plan`] returns: an [`Outcome`] with [`SUMMARY_HISTORY`] values of history.
pub type Summary<T> = Outcome<T, SUMMARY_HISTORY>;

/// Planner storage for at most `NV` vehicles and `NK` steps, with `B` sweep lanes and room for
/// `M` L-BFGS pairs: a [`WorkspaceIn`] and a [`SearchIn`]. `B` and `M` default to
/// [`DEFAULT_LANES`] and [`DEFAULT_PAIRS`], so `Planner<f32, 2, 300>` is a complete type.
///
/// **What changes the bits of a plan.** The precision `T`, the lane count `B` (it sets how the
/// cells are grouped, so the order of the additions) and the pairs the run keeps
/// ([`Settings::pairs`], `M` when not set); and, of course, the scenario and the settings. Not
/// `NV` or `NK`, which are capacities only, nor the processor: the same `T`, `B` and pairs give
/// the same bits on a Cortex-M and on an x86-64 host (neither side fuses multiply-adds). So a host
/// reproduces a vehicle's plan with `dao-host plan --lanes B --pairs M`.
///
/// The planner is large (about 150 KB for the paper example in `f32`), so keep it out of a small
/// stack: in a `static` (its constructor is a `const fn`) or, on a host, in a `Box`.
///
/// ```
/// use dao_core::plan::Planner;
/// use dao_core::controls::Controls;
/// use dao_core::optimize::Unlimited;
/// use dao_core::scenario;
///
/// # fn main() -> dao_core::Result<()> {
/// // The paper's example as `dao-host preset paper` writes it (postcard bytes).
/// let bytes = include_bytes!("../../firmware/paper/paper.dao");
/// let mut initial = Controls::empty();
/// let mut loaded = scenario::load(bytes, &mut initial)?;
/// loaded.optimizer.max_iterations = 3; // the scenario's own limit would apply otherwise
///
/// let mut planner = Box::new(Planner::<f32, 2, 300>::new());
/// let outcome = planner.plan(&loaded, &initial, &mut Unlimited)?;
/// assert!(outcome.cost.total < outcome.initial.total);
/// assert_eq!(outcome.report.iterations, 3);
/// assert_eq!(planner.best().steps(), 300);
/// # Ok(())
/// # }
/// ```
pub struct PlannerIn<T: Real, L: Layout, const B: usize = DEFAULT_LANES, const M: usize = DEFAULT_PAIRS> {
    workspace: WorkspaceIn<T, L, B>,
    search: SearchIn<T, L, M>,
}

/// A planner in fixed storage for at most `NV` vehicles and `NK` steps (see [`PlannerIn`]).
pub type Planner<T, const NV: usize, const NK: usize, const B: usize = DEFAULT_LANES, const M: usize = DEFAULT_PAIRS> =
    PlannerIn<T, Fixed<NV, NK>, B, M>;

impl<T: Real, L: Layout, const B: usize, const M: usize> PlannerIn<T, L, B, M> {
    /// Empty storage. A `const fn`, so it can initialise a `static`.
    pub const fn new() -> Self {
        Self { workspace: WorkspaceIn::new(), search: SearchIn::new() }
    }

    /// Plans a loaded scenario from `initial` (the controls [`scenario::load`] wrote), with the
    /// scenario's actuator limits and its optimiser settings, until one of the settings'
    /// stopping rules or the `budget` ends the run. The settings are the scenario's own:
    /// `max_iterations`, for example, is `loaded.optimizer.max_iterations` (20 in the paper
    /// preset), which the caller may change before planning; the report's status says which
    /// rule stopped the run. For other settings, a progress observer or a longer history, use
    /// [`Self::plan_with`].
    ///
    /// `budget` is any `FnMut() -> bool` that returns `true` when time is up (see
    /// [`crate::optimize::budget`]), or [`crate::optimize::Unlimited`].
    ///
    /// # Errors
    ///
    /// Those of [`Self::plan_with`].
    ///
    /// [`scenario::load`]: crate::scenario::load
    pub fn plan<Bu: Budget + ?Sized>(
        &mut self,
        loaded: &LoadedIn<'_, T, Fleet<T, L>>,
        initial: &ControlsIn<T, L>,
        budget: &mut Bu,
    ) -> Result<Summary<T>> {
        let settings = loaded.optimizer.settings::<T>();
        self.plan_with(&loaded.problem, initial, loaded.limits.as_slice(), &settings, budget, &mut Silent)
    }

    /// Plans `problem` from `initial` within the actuator limits, with explicit settings and an
    /// observer, keeping the first `H` values of `J` in the report (see [`SearchIn::run`]).
    ///
    /// # Errors
    ///
    /// The errors of [`check_limits`], then those of [`SearchIn::run`] (among them
    /// [`Error::Capacity`] when `settings.pairs` exceeds `M`).
    pub fn plan_with<const H: usize, Bu: Budget + ?Sized, Ob: Observer<ControlsIn<T, L>> + ?Sized>(
        &mut self,
        problem: &ProblemIn<'_, T, Fleet<T, L>>,
        initial: &ControlsIn<T, L>,
        limits: &[Option<[T; CONTROL_CAP]>],
        settings: &Settings<T>,
        budget: &mut Bu,
        observer: &mut Ob,
    ) -> Result<Outcome<T, H>> {
        check_limits(problem, limits)?;
        let mut evaluator = WorkspaceEvaluator { problem, workspace: &mut self.workspace };
        self.search.run(&mut evaluator, initial, limits, settings, budget, observer)
    }

    /// The best plan of the last run.
    pub fn best(&self) -> &ControlsIn<T, L> {
        self.search.best()
    }

    /// The workspace and the search, apart (the mission's replan evaluates in one and searches
    /// with the other).
    pub(crate) fn parts(&mut self) -> (&mut WorkspaceIn<T, L, B>, &mut SearchIn<T, L, M>) {
        (&mut self.workspace, &mut self.search)
    }

    /// The workspace, holding the rollout of the last evaluation (after [`Self::plan`], that of
    /// the best plan: its positions are the plan's waypoints).
    pub fn workspace(&self) -> &WorkspaceIn<T, L, B> {
        &self.workspace
    }
}

impl<T: Real, L: Layout, const B: usize, const M: usize> Default for PlannerIn<T, L, B, M> {
    fn default() -> Self {
        Self::new()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::controls::Controls;

    /// Controls beyond a limit are found, with their vehicle, step, component, value and limit.
    #[test]
    fn controls_within_limits() {
        let mut u = Controls::<f64, 2, 4>::empty();
        u.reset(2, 4).unwrap();
        u.set(1, 3, crate::dynamics::Control::new(0.25, -0.75)).unwrap();
        assert_eq!(check_within(&u, &[Some([0.5, 0.5]), None]), Ok(()));
        assert_eq!(check_within(&u, &[None, Some([1.0, 1.0])]), Ok(()));
        let at = Location::vehicle(1, "controls").at(3);
        let e = check_within(&u, &[None, Some([1.0, 0.5])]);
        assert_eq!(e, Err(Error::Limit { at, component: 1, value: -0.75, limit: 0.5 }));
        let mut text = heapless::String::<96>::new();
        core::fmt::write(&mut text, format_args!("{}", e.unwrap_err())).unwrap();
        assert_eq!(text.as_str(), "vehicles[1].controls[3][1]: -0.75 is beyond the control limit 0.5");
        assert_eq!(check_within(&u, &[]), Ok(()), "no limits, no bounds");
    }

    /// Limits that would freeze a vehicle or that name a vehicle the problem lacks are errors.
    #[test]
    fn limits_are_checked() {
        let problem = crate::preset::paper::<f32, 2>(crate::preset::Prior::Uniform, 0.1, 11, 5).unwrap();
        assert_eq!(check_limits(&problem, &[Some([0.5, 0.5]), None]), Ok(()));
        let at = Location::vehicle(1, "control_limits").at(1);
        assert_eq!(check_limits(&problem, &[None, Some([0.5, 0.0])]), Err(Error::NotPositive { at, value: 0.0 }));
        let e = check_limits(&problem, &[None, Some([f32::NAN, 1.0])]);
        assert!(matches!(e, Err(Error::NonFinite { .. })));
        let e = check_limits(&problem, &[None, None, None]);
        assert!(matches!(e, Err(Error::SizeMismatch { expected: 2, got: 3, .. })));
        let mut planner = Planner::<f32, 2, 5, 1, 2>::new();
        let mut u = Controls::empty();
        crate::preset::arc_controls(5, &mut u).unwrap();
        let settings = Settings::default();
        let out: Result<Outcome<f32, 4>> = planner.plan_with(
            &problem,
            &u,
            &[Some([0.0, 1.0])],
            &settings,
            &mut crate::optimize::Unlimited,
            &mut crate::optimize::Silent,
        );
        assert!(matches!(out, Err(Error::NotPositive { .. })));
    }

    #[test]
    fn memory_follows_the_documented_formula() {
        let c = core::mem::size_of::<Controls<f32, 2, 300>>();
        assert_eq!(c, 4_816);
        let optimizer = (6 + 2 * 8) * c + (2 * 8 + 33) * 4 + 3 * core::mem::size_of::<usize>();
        assert_eq!(core::mem::size_of::<Optimizer<Controls<f32, 2, 300>, 8>>(), optimizer.next_multiple_of(8));
        let planner = core::mem::size_of::<Planner<f32, 2, 300, 1, 8>>();
        assert_eq!(planner, 34_840 + optimizer.next_multiple_of(8) + 2 * c);
        assert_eq!(planner, 150_648);
    }
}

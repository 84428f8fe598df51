//! The storage of one evaluation, and the evaluation itself: rollout, sweep, vehicle adjoint.
//!
//! [`Workspace`] holds everything an evaluation of `J` and `dJ/du` needs, in fixed-size arrays
//! sized by const generics: `NV` vehicles, `NK` steps and `B` lanes (cells per block of the
//! sweep; 8 suits AVX hosts, 1 or 4 suits microcontrollers). Its constructor is a `const fn`,
//! so a firmware image can place it in a `static`. Per-cell maps are written into slices the
//! caller lends.
//!
//! Memory, with `S = size_of::<T>()` and `STATE_CAP = 4`:
//!
//! ```text
//! size_of::<Workspace<T, NV, NK, B>>() = S * (NV * NK * (STATE_CAP + 2)    // states, positions
//!                                           + (3 + 3 * NV) * NK * B        // sweep scratch
//!                                           + 3 * NV                       // prepared sensors
//!                                           + 2 * (1 + 2 * NV * NK))       // band and total partials
//!                                       + 8                                // sensor count
//! ```
//!
//! on a 64-bit target, rounded up to a multiple of 8 (pinned by a test). For the paper example
//! (`NV = 2`, `NK = 300`) with `B = 8` that is 110,440 bytes in `f32` and 220,872 bytes in `f64`;
//! with `B = 4`, 67,240 bytes in `f32`, and with `B = 1` (a microcontroller without SIMD), 34,840
//! bytes in `f32`. A growing layout holds the same rows for the scenario's own vehicles and
//! steps, on the heap.
//!
//! An evaluation runs in three stages:
//! 1. rollout: every vehicle's states `q_1..q_K` from `q_0` and the controls;
//! 2. sweep: the grid in bands of [`BAND_CELLS`] cells ([`Sweep::band`]), each band's partial
//!    added in band order, giving the trace term and the position sensitivities;
//! 3. vehicle adjoint (docs/math.md section 9): `lambda_K = d_K`,
//!    `lambda_k = d_k + F_k^T lambda_{k+1}`, `dJ/du_k = G_k^T lambda_{k+1} + Qu u_k`.
//!
//! A host that runs bands on several threads calls [`Workspace::rollout`], runs
//! [`Sweep::band`] per band itself, adds the partials in band order and calls
//! [`Workspace::finish`]: the bits are the same as [`Workspace::gradient`]'s.

use core::ops::Range;

use crate::Real;
use crate::controls::ControlsIn;
use crate::dynamics::{Control, STATE_CAP, State};
use crate::error::{Error, Location, Result};
use crate::optimize::{Budget, Unlimited};
use crate::problem::ProblemIn;
use crate::storage::{Fixed, Fleet, Layout, Table};
use crate::sweep::{BAND_CELLS, Maps, PartialIn, Positions, SweepIn};

/// `J` and its parts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cost<T> {
    /// `J = trace + effort`.
    pub total: T,
    /// `trace(T P_F) = sum_j t_j pF_j`.
    pub trace: T,
    /// Sum of the vehicles' running and terminal costs (for the default cost,
    /// `sum_i sum_k 1/2 u^T Qu u`).
    pub effort: T,
}

/// Storage for evaluating problems of at most `NV` vehicles and `NK` steps, sweeping `B` cells
/// per block.
///
/// `J` and its gradient at the paper's arc start, on a small grid, with the forecast variance
/// map (one entry per cell):
///
/// ```
/// use dao_core::controls::Controls;
/// use dao_core::preset::{Prior, arc_controls, paper};
/// use dao_core::sweep::Maps;
/// use dao_core::workspace::Workspace;
///
/// # fn main() -> dao_core::Result<()> {
/// let problem = paper::<f64, 2>(Prior::Bumps, 0.1, 21, 40)?; // 21 x 21 cells, K = 40
/// let mut u = Controls::<f64, 2, 40>::empty();
/// arc_controls(40, &mut u)?;
/// let mut ws = Box::new(Workspace::<f64, 2, 40, 4>::new());
/// let mut grad = Controls::empty();
/// let mut forecast = vec![0.0; problem.grid().cells()];
/// let maps = Maps { forecast: Some(&mut forecast), sensitivity: None };
/// let cost = ws.gradient(&problem, &u, &mut grad, maps)?;
/// assert!(cost.total > cost.effort && cost.effort > 0.0);
/// assert_eq!((grad.vehicles(), grad.steps()), (2, 40));
/// // Without the gradient: the same J, bit for bit.
/// assert_eq!(ws.evaluate(&problem, &u, Maps::default())?.total, cost.total);
/// # Ok(())
/// # }
/// ```
#[derive(Debug, Clone)]
pub struct WorkspaceIn<T: Real, L: Layout, const B: usize> {
    states: L::ByVehicle<[T; STATE_CAP]>,
    positions: Positions<T, L>,
    sweep: SweepIn<T, L, B>,
    band: PartialIn<T, L>,
    total: PartialIn<T, L>,
}

/// Evaluation storage in fixed arrays for at most `NV` vehicles and `NK` steps.
pub type Workspace<T, const NV: usize, const NK: usize, const B: usize> = WorkspaceIn<T, Fixed<NV, NK>, B>;

/// The names of the sizes of a vehicles-by-steps table in capacity errors.
const SIZES: (&str, &str) = ("vehicles", "steps");

impl<T: Real, L: Layout, const B: usize> WorkspaceIn<T, L, B> {
    /// Zeroed storage (nothing reserved yet, for a growing layout). A `const fn`, so it can
    /// initialise a `static`.
    pub const fn new() -> Self {
        Self {
            states: <L::ByVehicle<[T; STATE_CAP]> as Table<_>>::EMPTY,
            positions: <Positions<T, L> as Table<_>>::EMPTY,
            sweep: SweepIn::new(),
            band: PartialIn::new(),
            total: PartialIn::new(),
        }
    }

    /// `J` and its parts at `controls`, without the gradient (forward pass only). Fills
    /// `maps.forecast` if given (one entry per cell); `maps.sensitivity` is left untouched.
    pub fn evaluate(
        &mut self,
        problem: &ProblemIn<'_, T, Fleet<T, L>>,
        controls: &ControlsIn<T, L>,
        maps: Maps<'_, T>,
    ) -> Result<Cost<T>> {
        self.run(problem, controls, None, maps, &mut Unlimited)
    }

    /// `J`, its parts and `dJ/du` (written into `grad`, reshaped to the controls' shape) at
    /// `controls`. Fills the per-cell maps that are given (one entry per cell).
    pub fn gradient(
        &mut self,
        problem: &ProblemIn<'_, T, Fleet<T, L>>,
        controls: &ControlsIn<T, L>,
        grad: &mut ControlsIn<T, L>,
        maps: Maps<'_, T>,
    ) -> Result<Cost<T>> {
        self.run(problem, controls, Some(grad), maps, &mut Unlimited)
    }

    /// [`Self::evaluate`], polling `budget` between two bands (before every band but the first):
    /// when it answers `true` the evaluation stops there with [`Error::Interrupted`] and
    /// `maps.forecast` is partly written. A grid of `n` bands is polled at most `n - 1` times;
    /// when the budget never fires the result is bit for bit that of [`Self::evaluate`].
    pub fn evaluate_within(
        &mut self,
        problem: &ProblemIn<'_, T, Fleet<T, L>>,
        controls: &ControlsIn<T, L>,
        maps: Maps<'_, T>,
        budget: &mut dyn Budget,
    ) -> Result<Cost<T>> {
        self.run(problem, controls, None, maps, budget)
    }

    /// [`Self::gradient`], polling `budget` between two bands as [`Self::evaluate_within`] does
    /// (`grad` is left untouched when the evaluation is interrupted).
    pub fn gradient_within(
        &mut self,
        problem: &ProblemIn<'_, T, Fleet<T, L>>,
        controls: &ControlsIn<T, L>,
        grad: &mut ControlsIn<T, L>,
        maps: Maps<'_, T>,
        budget: &mut dyn Budget,
    ) -> Result<Cost<T>> {
        self.run(problem, controls, Some(grad), maps, budget)
    }

    fn run(
        &mut self,
        problem: &ProblemIn<'_, T, Fleet<T, L>>,
        controls: &ControlsIn<T, L>,
        grad: Option<&mut ControlsIn<T, L>>,
        mut maps: Maps<'_, T>,
        budget: &mut dyn Budget,
    ) -> Result<Cost<T>> {
        maps.check(problem.grid().cells())?;
        self.rollout(problem, controls)?;
        let gradient = grad.is_some();
        let (sweep, positions) = (&mut self.sweep, &self.positions);
        sweep_bands(problem, &mut maps, &mut self.total, &mut self.band, budget, |range, maps, out| {
            sweep.band(problem, positions, range, gradient, maps, out)
        })?;
        self.finish(problem, controls, &self.total, grad)
    }

    /// Checks the shapes of `problem` and `controls` against each other and the capacities, then
    /// rolls every vehicle out: states `q_1..q_K` and positions, kept for the sweep and the
    /// adjoint.
    pub fn rollout(&mut self, problem: &ProblemIn<'_, T, Fleet<T, L>>, controls: &ControlsIn<T, L>) -> Result<()> {
        let (vehicles, steps) = (problem.fleet().len(), problem.steps());
        self.states.reserve(vehicles, steps, SIZES)?;
        self.positions.reserve(vehicles, steps, SIZES)?;
        check_shape(problem, controls)?;
        for (i, vehicle) in problem.fleet().iter().enumerate() {
            let mut q = vehicle.initial;
            let (states, positions) = (self.states.row_mut(i), self.positions.row_mut(i));
            for (k, ((u, state), position)) in
                controls.vehicle(i).iter().zip(states.iter_mut()).zip(positions.iter_mut()).enumerate()
            {
                for (c, x) in u.iter().enumerate() {
                    let index = k.saturating_mul(u.len()).saturating_add(c);
                    crate::error::finite(Location::vehicle(i, "controls").at(index), *x)?;
                }
                q = vehicle.dynamics.step(&q, &(*u).into());
                if !q.iter().all(|x| x.is_finite()) {
                    return Err(Error::NonFiniteResult { stage: "vehicle state" });
                }
                *state = q.into();
                *position = vehicle.dynamics.position(&q);
            }
        }
        Ok(())
    }

    /// Completes an evaluation from the summed band partials `total` (see the module docs):
    /// adds the vehicles' costs to the trace term and, if `grad` is given, runs the vehicle
    /// adjoint into it. Requires a preceding [`Self::rollout`] with the same inputs.
    ///
    /// # Errors
    ///
    /// The shape errors of [`Self::rollout`] ([`Error::SizeMismatch`] for controls of another
    /// shape), checked here too; [`Error::Capacity`] when `total` or the rollout does not hold
    /// the problem's shape;
    /// [`Error::NonFiniteResult`] for a non-finite gradient or cost.
    pub fn finish(
        &self,
        problem: &ProblemIn<'_, T, Fleet<T, L>>,
        controls: &ControlsIn<T, L>,
        total: &PartialIn<T, L>,
        mut grad: Option<&mut ControlsIn<T, L>>,
    ) -> Result<Cost<T>> {
        check_shape(problem, controls)?;
        let steps = problem.steps();
        let fleet = problem.fleet();
        for i in 0..fleet.len() {
            let held = total.d.row(i).len().min(self.states.row(i).len());
            crate::error::fits("steps", steps, held)?;
        }
        if let Some(g) = grad.as_deref_mut() {
            g.reset(fleet.len(), steps)?;
        }
        let mut effort = T::ZERO;
        for (i, vehicle) in fleet.iter().enumerate() {
            let (d, states) = (total.d.row(i), self.states.row(i));
            let dynamics = &vehicle.dynamics;
            let state = |k: usize| match k.checked_sub(1).and_then(|k1| states.get(k1)) {
                None => vehicle.initial,
                Some(q) => State::from(*q),
            };
            // lambda_{K+1} = 0 and dg/dq at step K is the terminal penalty's gradient, so the
            // loop below starts with lambda_K = d_K + dh/dq.
            let (terminal, mut dgdq) = vehicle.penalties.terminal(dynamics, &state(steps));
            effort += terminal;
            let mut lambda = State::zeros();
            let mut f_next = crate::dynamics::StateJacobian::zeros();
            for (k, (dk, u)) in d.iter().zip(controls.vehicle(i)).enumerate().take(steps).rev() {
                // lambda becomes lambda_{k+1} = d_{k+1} + dg/dq(q_{k+1}) + F_{k+1}^T lambda_{k+2}.
                lambda = dynamics.position_to_state(*dk) + dgdq + f_next.transpose() * lambda;
                let (q, u) = (state(k), Control::from(*u));
                let (f, g) = dynamics.jacobians(&q, &u);
                f_next = f;
                let (running, dq) = vehicle.penalties.running(dynamics, &q);
                dgdq = dq;
                let (cost, dgdu) = vehicle.running_cost(&u);
                effort += cost + running;
                if let Some(out) = grad.as_deref_mut() {
                    let du = g.transpose() * lambda + dgdu;
                    if !du.iter().all(|x| x.is_finite()) {
                        return Err(Error::NonFiniteResult { stage: "gradient" });
                    }
                    out.set(i, k, du)?;
                }
            }
        }
        let total = total.trace + effort;
        if !total.is_finite() {
            return Err(Error::NonFiniteResult { stage: "cost" });
        }
        Ok(Cost { total, trace: total - effort, effort })
    }

    /// Positions of every vehicle at steps `1..=K` from the last rollout
    /// (`positions()[i][k - 1]`, length units).
    pub fn positions(&self) -> &Positions<T, L> {
        &self.positions
    }

    /// States `q_1..q_K` of vehicle `i` from the last rollout, `steps` of them.
    ///
    /// # Errors
    ///
    /// [`Error::OutOfRange`] at `workspace.vehicle` for a vehicle past the stored rows;
    /// [`Error::Capacity`] for more steps than a row stores.
    pub fn states(&self, i: usize, steps: usize) -> Result<&[[T; STATE_CAP]]> {
        let stride = self.states.stride();
        crate::error::fits("steps", steps, stride)?;
        let rows = self.states.entries().len().checked_div(stride).unwrap_or(0);
        crate::error::in_range("workspace.vehicle", i, rows)?;
        self.states.row(i).get(..steps).ok_or(Error::Capacity { what: "steps", got: steps, max: stride })
    }
}

/// The sweep of one evaluation on one thread: every band of `problem` in band order, each swept
/// by `sweep(cells, maps, partial)` into `band` (the maps are the band's slices of `maps`) and
/// added into `total` (cleared first) at once, which are the additions a threaded host makes
/// after sweeping the bands apart, in the same order. Polls `budget` before every band but the
/// first: when it answers `true` the sweep stops with [`Error::Interrupted`].
///
/// # Errors
///
/// [`Error::Interrupted`]; the errors of `sweep` and of [`PartialIn::clear`].
pub fn sweep_bands<T: Real, L: Layout>(
    problem: &ProblemIn<'_, T, Fleet<T, L>>,
    maps: &mut Maps<'_, T>,
    total: &mut PartialIn<T, L>,
    band: &mut PartialIn<T, L>,
    budget: &mut dyn Budget,
    mut sweep: impl FnMut(Range<usize>, &mut Maps<'_, T>, &mut PartialIn<T, L>) -> Result<()>,
) -> Result<()> {
    let (vehicles, steps) = (problem.fleet().len(), problem.steps());
    total.clear(vehicles, steps)?;
    let bands = problem.grid().band_count(BAND_CELLS);
    for b in 0..bands {
        if b > 0 && budget.exhausted() {
            return Err(Error::Interrupted { band: b, bands });
        }
        let range = problem.grid().band(b, BAND_CELLS);
        let mut band_maps = Maps {
            forecast: maps.forecast.as_deref_mut().and_then(|m| m.get_mut(range.clone())),
            sensitivity: maps.sensitivity.as_deref_mut().and_then(|m| m.get_mut(range.clone())),
        };
        sweep(range, &mut band_maps, band)?;
        total.add(band, vehicles, steps);
    }
    Ok(())
}

/// Checks the shapes of `problem` and `controls` against each other.
fn check_shape<T: Real, L: Layout>(problem: &ProblemIn<'_, T, Fleet<T, L>>, controls: &ControlsIn<T, L>) -> Result<()> {
    let steps = problem.steps();
    let fleet = problem.fleet();
    if controls.vehicles() != fleet.len() {
        return Err(Error::SizeMismatch {
            at: Location::field("controls"),
            expected: fleet.len(),
            got: controls.vehicles(),
        });
    }
    if controls.steps() != steps {
        return Err(Error::SizeMismatch {
            at: Location::field("controls.steps"),
            expected: steps,
            got: controls.steps(),
        });
    }
    Ok(())
}

impl<T: Real, L: Layout, const B: usize> Default for WorkspaceIn<T, L, B> {
    fn default() -> Self {
        Self::new()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::controls::Controls;
    use crate::sweep::Partial;

    /// The memory formula of the module docs.
    fn formula(s: usize, nv: usize, nk: usize, b: usize) -> usize {
        (s * (nv * nk * (STATE_CAP + 2) + (3 + 3 * nv) * nk * b + 3 * nv + 2 * (1 + 2 * nv * nk))
            + core::mem::size_of::<usize>())
        .next_multiple_of(8)
    }

    use crate::preset::{Prior, arc_controls, paper};

    /// A problem longer than the workspace's step capacity, or controls of another shape, are
    /// errors of `finish` (as of `rollout`), not a shorter adjoint.
    #[test]
    fn finish_checks_the_shapes() {
        let ws = Workspace::<f64, 2, 4, 1>::new();
        let total = Partial::<f64, 2, 4>::new();
        let long = paper::<f64, 2>(Prior::Uniform, 0.1, 5, 6).unwrap();
        let mut u = Controls::<f64, 2, 4>::zeros(2, 4).unwrap();
        let e = ws.finish(&long, &u, &total, None);
        assert_eq!(e, Err(Error::SizeMismatch { at: Location::field("controls.steps"), expected: 6, got: 4 }));
        let short = paper::<f64, 2>(Prior::Uniform, 0.1, 5, 3).unwrap();
        let e = ws.finish(&short, &u, &total, None);
        assert_eq!(e, Err(Error::SizeMismatch { at: Location::field("controls.steps"), expected: 3, got: 4 }));
        u.reset(1, 3).unwrap();
        let e = ws.finish(&short, &u, &total, None);
        assert_eq!(e, Err(Error::SizeMismatch { at: Location::field("controls"), expected: 2, got: 1 }));
        u.reset(2, 3).unwrap();
        assert!(ws.finish(&short, &u, &total, None).is_ok());
    }

    /// `states` names a vehicle past the capacity or more steps than it holds as an error.
    #[test]
    fn states_are_checked() {
        let mut ws = Workspace::<f64, 2, 8, 1>::new();
        let problem = paper::<f64, 2>(Prior::Uniform, 0.1, 5, 8).unwrap();
        let mut u = Controls::<f64, 2, 8>::empty();
        arc_controls(8, &mut u).unwrap();
        ws.rollout(&problem, &u).unwrap();
        assert_eq!(ws.states(1, 8).map(|s| s.len()), Ok(8));
        assert_eq!(ws.states(2, 8), Err(Error::OutOfRange { what: "workspace.vehicle", index: 2, len: 2 }));
        assert_eq!(ws.states(0, 9), Err(Error::Capacity { what: "steps", got: 9, max: 8 }));
    }

    #[test]
    fn memory_follows_the_documented_formula() {
        assert_eq!(core::mem::size_of::<Workspace<f32, 2, 300, 8>>(), formula(4, 2, 300, 8));
        assert_eq!(core::mem::size_of::<Workspace<f32, 2, 300, 8>>(), 110_440);
        assert_eq!(core::mem::size_of::<Workspace<f64, 2, 300, 8>>(), 220_872);
        assert_eq!(core::mem::size_of::<Workspace<f32, 2, 300, 4>>(), 67_240);
        assert_eq!(core::mem::size_of::<Workspace<f32, 2, 300, 1>>(), 34_840);
        assert_eq!(core::mem::size_of::<Workspace<f64, 3, 17, 4>>(), formula(8, 3, 17, 4));
    }
}

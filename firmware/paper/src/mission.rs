//! A short receding-horizon mission as a vehicle flies it, shared by the mission image
//! (`dao-mission`, Cortex-M4F, `f32`) and its host twin (`dao-paper-host --mission`), so that both
//! run the same dao-core calls in the same order and their lines can be compared bit for bit.
//!
//! The mission is the paper's field on the paper's grid (bump prior, `a = sqrt(1.01)`, `w = 0`,
//! cameras with `beta = 0.1`, 101 x 101 cells, two point masses from rest at the origin), built
//! on board by [`dao_core::preset::paper`] with a horizon of [`HORIZON`] steps. It lasts
//! [`MISSION_STEPS`] steps and replans every [`REPLAN_EVERY`] steps (three cycles), the first
//! plan from the arc controls within [`FIRST_ITERATIONS`] L-BFGS iterations, each replan from the
//! shifted previous plan within [`REPLAN_ITERATIONS`] (the iteration count is the budget that
//! the device and the host share; the device also has a clock deadline that QEMU never reaches).
//!
//! Between plans the vehicles execute their controls without disturbance, and at every step the
//! filter ([`dao_core::filter`]) predicts and assimilates one synthetic measurement per camera:
//! every cell's value is `f_j + sqrt(r_j) nu`, with a fixed "true" field `f_j` and `nu` from a
//! deterministic generator ([`synthetic`]), so the estimate moves as with real data while the
//! variances, which for this linear field depend only on where the cameras were, are what the
//! next plan starts from.
//!
//! Memory (all lent by the caller): the filter's estimate and variance ([`Storage`]) and one
//! measurement buffer, `3 x 4 x 10,201 = 122,412` bytes in `f32`, beside a planner for
//! [`HORIZON`] steps (about 20 KB). On the STM32F405 the first two and the planner take 102 KB of
//! the 128 KiB SRAM and the buffer 40.8 KB of the 64 KiB CCM, the stack the rest of the CCM. The
//! planner of the paper plan (300 steps) is not needed at the same time, which is why the mission
//! is an image of its own: the two do not fit the board side by side.

use core::fmt;

use dao_core::controls::Controls;
use dao_core::dynamics::State;
use dao_core::filter::{Filter, Measurement, Source};
use dao_core::mission::{Mission, MissionSettings, Verification};
use dao_core::optimize::{Budget, Silent};
use dao_core::plan::{Outcome, Planner};
use dao_core::preset::{Prior, arc_controls, paper};
use dao_core::problem::{MAX_FIXED, Problem};
use dao_core::scenario::OptimizerSpec;
use dao_core::{Error, Location, Real, Result};

use crate::{B, Bits, M, NC, NV, checksum_bits};

/// Planned steps `K` of every plan (and the planner's step capacity).
pub const HORIZON: usize = 40;
/// Mission length `T` in steps.
pub const MISSION_STEPS: usize = 120;
/// Steps executed from each plan before the next one (`m`).
pub const REPLAN_EVERY: usize = 40;
/// L-BFGS iterations of the first plan.
pub const FIRST_ITERATIONS: usize = 10;
/// L-BFGS iterations of every later plan.
pub const REPLAN_ITERATIONS: usize = 5;
/// Capacity of the `J` history of one plan.
pub const HISTORY: usize = FIRST_ITERATIONS + 1;
/// Grid points per side.
pub const GRID: usize = 101;

/// The mission's planner: [`HORIZON`] steps, the paper image's lanes and L-BFGS pairs.
pub type MissionPlanner<T> = Planner<T, NV, HORIZON, B, M>;
/// Controls of one plan.
pub type MissionPlan<T> = Controls<T, NV, HORIZON>;

/// What the mission keeps from cycle to cycle, lent by the caller (a `static` on the device):
/// the planner, the mission's state and the filter's two per-cell arrays, about 102 KB in `f32`.
/// The measurement buffer is lent to [`fly`] apart, so that a device can place it elsewhere
/// (the firmware puts it in the STM32F405's core-coupled memory).
pub struct Storage<T: Real> {
    /// The planner.
    pub planner: MissionPlanner<T>,
    /// The mission's state: its step, the vehicles flying and the present plan.
    pub mission: Mission<T, NV, HORIZON>,
    /// The first warm start (the arc controls).
    pub initial: MissionPlan<T>,
    /// The filter's estimate per cell (field units).
    pub estimate: [T; NC],
    /// The filter's variance per cell (field units²).
    pub variance: [T; NC],
    /// The mission's scenario (the paper preset with a [`HORIZON`]-step horizon), kept here
    /// rather than on the stack.
    pub base: Problem<'static, T, NV>,
}

impl<T: Real> Storage<T> {
    /// Empty storage. A `const fn`, so it can initialise a `static`.
    pub const fn new() -> Self {
        Self {
            planner: Planner::new(),
            mission: Mission::new(),
            initial: Controls::empty(),
            estimate: [T::ZERO; NC],
            variance: [T::ZERO; NC],
            base: Problem::empty(),
        }
    }
}

impl<T: Real> Default for Storage<T> {
    fn default() -> Self {
        Self::new()
    }
}

/// What one cycle did: the plan made at `step`, and the filter after executing it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cycle<T> {
    /// Cycle number, from 0.
    pub index: usize,
    /// The mission step the plan was made at.
    pub step: usize,
    /// Steps of the plan (`K'`).
    pub steps: usize,
    /// `J` of the warm start.
    pub initial: T,
    /// `J` of the plan.
    pub cost: T,
    /// The plan's predicted trace term `trace(T P_F')` (its `J` less the effort).
    pub trace: T,
    /// Iterations and evaluations the plan took.
    pub iterations: usize,
    /// Evaluations of `J` and its gradient.
    pub evaluations: usize,
    /// FNV-1a of the plan's control bits.
    pub plan: u32,
    /// The filter's weighted variance `sum_j t_j p_j` after the executed steps.
    pub weighted_variance: T,
    /// FNV-1a of the filter's variance bits and of its estimate bits after the executed steps.
    pub filter: [u32; 2],
}

/// The line both sides print and `.ci/firmware` compares: every number that is a float as its
/// IEEE bits (the device formats no floats; [`Cycle::values`] gives them in decimal on the host).
impl<T: Bits> fmt::Display for Cycle<T> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let w = 2 * T::BYTES;
        write!(
            f,
            "cycle {} step {} steps {} J {:0w$x} -> {:0w$x} trace {:0w$x} iterations {} evaluations {} plan fnv1a \
             {:08x} filter weighted-variance {:0w$x} variance fnv1a {:08x} estimate fnv1a {:08x}",
            self.index,
            self.step,
            self.steps,
            self.initial.bits(),
            self.cost.bits(),
            self.trace.bits(),
            self.iterations,
            self.evaluations,
            self.plan,
            self.weighted_variance.bits(),
            self.filter[0],
            self.filter[1]
        )
    }
}

impl<T: Real> Cycle<T> {
    /// The cycle's floats in decimal, for people (the host twin prints it beside each line):
    /// `(J of the warm start, J of the plan, its trace term, the filter's weighted variance)`.
    pub fn values(&self) -> [T; 4] {
        [self.initial, self.cost, self.trace, self.weighted_variance]
    }
}

/// The "true" field the synthetic measurements are drawn around: a smooth ripple (field units).
fn truth<T: Real>(z: [T; 2]) -> T {
    let (s, _) = (z[0] * T::of_f64(0.07)).sin_cos_libm();
    let (_, c) = (z[1] * T::of_f64(0.05)).sin_cos_libm();
    s * c
}

/// A deterministic draw for measurement `source` of cell `j` at mission step `step`: uniform on
/// `[-sqrt(3), sqrt(3))` (unit variance), from a SplitMix64 hash of the three indices.
pub fn synthetic<T: Real>(step: usize, source: usize, j: usize) -> T {
    let mut x = (step as u64) << 40 ^ (source as u64) << 32 ^ j as u64;
    x = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
    x = (x ^ (x >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    x ^= x >> 31;
    let unit = T::of_f64((x >> 11) as f64 / (1u64 << 53) as f64);
    (unit * T::of_f64(2.0) - T::ONE) * T::of_f64(3.0).sqrt()
}

/// Flies the mission in `storage`, with `values` (one entry per cell, [`NC`]) as the buffer of
/// one camera's measurement, calling `report` after every cycle; `budget` can end a plan early
/// (the device's clock; the host passes none). Returns the number of cycles.
pub fn fly<T: Bits, Bu: Budget + ?Sized>(
    storage: &mut Storage<T>,
    values: &mut [T],
    budget: &mut Bu,
    report: &mut dyn FnMut(&Cycle<T>),
) -> Result<usize> {
    let Storage { planner, mission, initial, estimate, variance, base } = storage;
    if values.len() != NC {
        return Err(Error::SizeMismatch { at: Location::field("mission.values"), expected: NC, got: values.len() });
    }
    setup(base, initial, mission)?;
    let base: &Problem<'static, T, NV> = base;
    let mut filter = Filter::prior(base, &mut estimate[..], &mut variance[..])?;
    let mut states = [State::<T>::zeros(); NV];
    for (q, v) in states.iter_mut().zip(base.fleet()) {
        *q = v.initial;
    }
    let mut index = 0;
    while !mission.is_over() {
        let at = mission.step();
        let iterations = if index == 0 { FIRST_ITERATIONS } else { REPLAN_ITERATIONS };
        let (steps, outcome) = replan(planner, mission, base, &filter, &states, iterations, budget)?;
        execute(mission, base, &mut filter, &mut states, values)?;
        report(&Cycle {
            index,
            step: at,
            steps,
            initial: outcome.initial.total,
            cost: outcome.cost.total,
            trace: outcome.cost.trace,
            iterations: outcome.report.iterations,
            evaluations: outcome.report.evaluations,
            plan: crate::checksum(mission.plan()),
            weighted_variance: filter.weighted_variance(base)?,
            filter: [checksum_bits(filter.variance()), checksum_bits(filter.estimate())],
        });
        index += 1;
    }
    Ok(index)
}

/// The mission's scenario into `base`, the arc controls into `initial`, and the mission started.
/// Out of line, like the two steps of a cycle: each has its own frame, so the deepest stack is the
/// deepest of them, not their sum.
#[inline(never)]
fn setup<T: Real>(
    base: &mut Problem<'static, T, NV>,
    initial: &mut MissionPlan<T>,
    mission: &mut Mission<T, NV, HORIZON>,
) -> Result<()> {
    *base = paper::<T, NV>(Prior::Bumps, T::of_f64(0.1), GRID, HORIZON)?;
    arc_controls(HORIZON, initial)?;
    let settings =
        MissionSettings { steps: MISSION_STEPS, replan_every: REPLAN_EVERY, verification: Verification::Rolling };
    mission.start(base, settings, initial)
}

/// One plan: the next problem from the filter and the vehicles' states, improved from the
/// shifted previous plan within `iterations`; returns its horizon and the outcome.
#[inline(never)]
fn replan<T: Real, Bu: Budget + ?Sized>(
    planner: &mut MissionPlanner<T>,
    mission: &mut Mission<T, NV, HORIZON>,
    base: &Problem<'static, T, NV>,
    filter: &Filter<'_, T>,
    states: &[State<T>; NV],
    iterations: usize,
    budget: &mut Bu,
) -> Result<(usize, Outcome<T, HISTORY>)> {
    let mut settings = OptimizerSpec::DEFAULT.settings::<T>();
    settings.stopping.max_iterations = iterations;
    let problem = mission.problem(base, filter, states)?;
    let limits = [None; NV];
    let mut quiet = Silent;
    let outcome = mission.replan::<B, M, HISTORY, _, _>(planner, &problem, &limits, &settings, budget, &mut quiet)?;
    Ok((problem.steps(), outcome))
}

/// Executes the plan's window: the vehicles move without disturbance, and at every step the
/// filter predicts and assimilates one synthetic measurement per camera, one camera at a time
/// through the one buffer `values`.
#[inline(never)]
fn execute<T: Real>(
    mission: &mut Mission<T, NV, HORIZON>,
    base: &Problem<'static, T, NV>,
    filter: &mut Filter<'_, T>,
    states: &mut [State<T>; NV],
    values: &mut [T],
) -> Result<()> {
    let window = mission.window();
    for s in window.clone() {
        for &v in mission.vehicles() {
            let (Some(vehicle), Some(u)) = (base.fleet().get(v), mission.control(v, s)) else {
                return Err(Error::Invalid { at: Location::vehicle(v, "mission"), rule: "has no control" });
            };
            if let Some(q) = states.get_mut(v) {
                *q = vehicle.dynamics.step(q, &u);
            }
        }
        filter.predict(base)?;
        let sources = mission.sources::<{ NV + MAX_FIXED }>(base, s + 1, states)?;
        for (i, source) in sources.iter().enumerate() {
            let Source::Carried { sensor, position } = *source else { continue };
            for (j, y) in values.iter_mut().enumerate() {
                let z = base.grid().position(j);
                let d2 = (z[0] - position[0]) * (z[0] - position[0]) + (z[1] - position[1]) * (z[1] - position[1]);
                *y = truth(z) + sensor.variance(d2).sqrt() * synthetic::<T>(s + 1, i, j);
            }
            filter.assimilate(base, &[Measurement { source: *source, values: &values[..] }])?;
        }
    }
    mission.advance(window.len())
}

//! The paper example as the firmware plans it, shared by the firmware image (`dao-firmware`,
//! Cortex-M4F, `f32`) and its host twin (`dao-paper-host`, x86_64 std), so that both run exactly
//! the same sequence of dao-core calls and their outputs can be compared bit for bit.
//!
//! The scenario is [`SCENARIO`], the postcard bytes of `dao-host preset paper` (bump prior,
//! `beta = 0.1`, 101 x 101 points over `[0, 100]^2`, `K = F = 300`, two point-mass vehicles from
//! rest at the origin, the arc initial controls, default optimiser settings), embedded with
//! `include_bytes!`. [`load`] decodes and validates it with [`dao_core::scenario::load`] (the
//! per-cell arrays and the initial controls stay in the bytes, borrowed), then [`plan_loaded`]
//! runs [`dao_core::plan::Planner`] (L-BFGS with [`M`] pairs, [`B`] sweep lanes) for a fixed
//! number of iterations, [`ITERATIONS`].
//!
//! All storage is lent by the caller: nothing here allocates. Regenerate the bytes with
//! `cargo run --release -p dao-host -- preset paper -o firmware/paper/paper.dao` (from the
//! repository root).

#![no_std]
#![forbid(unsafe_code)]

pub mod mission;

use dao_core::controls::Controls;
use dao_core::optimize::{Budget, Observer, Settings};
use dao_core::plan::{Outcome, Planner};
use dao_core::scenario::{self, Loaded, OptimizerSpec};
use dao_core::{Real, Result};

/// The paper scenario, postcard (`dao-host preset paper -o firmware/paper/paper.dao`).
#[cfg(not(feature = "profile-64k"))]
pub static SCENARIO: &[u8] = include_bytes!("../paper.dao");
/// The paper scenario with a 150-step horizon, the longest the 64 KiB profile holds, postcard
/// (`dao-host preset paper --steps 150 -o firmware/paper/paper-150.dao`).
#[cfg(feature = "profile-64k")]
pub static SCENARIO: &[u8] = include_bytes!("../paper-150.dao");

/// Vehicles (capacity).
pub const NV: usize = 2;
/// Grid cells (capacity: 101 x 101).
pub const NC: usize = 101 * 101;
/// Steps `K` (capacity).
#[cfg(not(feature = "profile-64k"))]
pub const NK: usize = 300;
/// Steps `K` (capacity) of the 64 KiB profile.
#[cfg(feature = "profile-64k")]
pub const NK: usize = 150;
/// Lanes of the sweep, and [`M`], L-BFGS pairs, chosen for the real STM32F405 map: the statics
/// (planner and initial controls, `Planner<f32, 2, 300, 2, 4>` = 122,720 bytes + 4,816) must fit
/// its 128 KiB SRAM, the stack going to the 64 KiB CCM. `B = 4` (149 KB of statics, a fifth fewer
/// instructions per gradient) would not fit the SRAM. The memory formulas are in the root README
/// and in `dao_core::workspace`, `dao_core::plan`.
#[cfg(not(feature = "profile-64k"))]
pub const B: usize = 2;
/// L-BFGS pairs (see [`B`]).
#[cfg(not(feature = "profile-64k"))]
pub const M: usize = 4;
/// Lanes of the 64 KiB profile: one, the smallest workspace.
#[cfg(feature = "profile-64k")]
pub const B: usize = 1;
/// L-BFGS pairs of the 64 KiB profile: three, the most that fit beside a 150-step plan.
#[cfg(feature = "profile-64k")]
pub const M: usize = 3;
/// Iterations the planner runs (the scenario's `max_iterations` if lower).
pub const ITERATIONS: u32 = 20;
/// Most evaluations of `J` and its gradient (the scenario's `max_evaluations` if lower). Twice
/// the iterations: on the paper example 20 iterations take 26, so the iteration limit ends the
/// run.
pub const EVALUATIONS: u32 = 2 * ITERATIONS;
/// Capacity of the `J` history in the report (the start point and every iteration).
pub const HISTORY: usize = ITERATIONS as usize + 1;

/// The planner storage (`Planner::new` is a `const fn`: a `static` on the device).
pub type PaperPlanner<T> = Planner<T, NV, NK, B, M>;
/// Controls of the paper problem (the initial controls and the plan).
pub type Plan<T> = Controls<T, NV, NK>;
/// The decoded scenario, borrowing [`SCENARIO`].
pub type PaperLoaded<T> = Loaded<'static, T, NV>;

/// The optimiser settings the scenario asks for ([`OptimizerSpec::settings`], as `dao-host plan`
/// uses them), with the iterations capped at [`ITERATIONS`] and the evaluations at
/// [`EVALUATIONS`].
pub fn settings<T: Real>(spec: &OptimizerSpec) -> Settings<T> {
    let mut s = spec.settings::<T>();
    s.stopping.max_iterations = s.stopping.max_iterations.min(ITERATIONS as usize);
    s.stopping.max_evaluations = s.stopping.max_evaluations.min(EVALUATIONS as usize);
    s
}

/// Decodes and validates [`SCENARIO`] into `loaded` (caller storage: a `static` on the device)
/// with [`scenario::load_into`], writing its initial controls into `initial`. The load streams
/// the bytes (header, then one vehicle at a time, then the rest) straight into `loaded`, so
/// neither a whole wire `Scenario` nor the problem is ever on the stack; the per-cell arrays and
/// the initial controls are borrowed from the bytes.
#[inline(never)]
pub fn load<T: Real>(initial: &mut Plan<T>, loaded: &mut PaperLoaded<T>) -> Result<()> {
    scenario::load_into::<T, dao_core::storage::Fixed<NV, NK>>(SCENARIO, initial, loaded)
}

/// What a planning run produced (the plan itself is `planner.best()`).
#[derive(Debug, Clone, PartialEq)]
pub struct Summary<T> {
    /// The optimiser's outcome: report (status, iterations, evaluations, history), `J` at the
    /// initial controls and at the plan.
    pub outcome: Outcome<T, HISTORY>,
    /// FNV-1a of the plan's control bits ([`checksum`]).
    pub checksum: u32,
}

/// Plans a scenario returned by [`load`] with `planner`, from `initial`, under the [`settings`]
/// of its optimiser section, `budget` and `observer`.
pub fn plan_loaded<T: Bits, Bu: Budget + ?Sized, Ob: Observer<Plan<T>> + ?Sized>(
    planner: &mut PaperPlanner<T>,
    loaded: &PaperLoaded<T>,
    initial: &Plan<T>,
    budget: &mut Bu,
    observer: &mut Ob,
) -> Result<Summary<T>> {
    let settings = settings::<T>(&loaded.optimizer);
    let p = &loaded.problem;
    let outcome = planner.plan_with::<HISTORY, _, _>(p, initial, &loaded.limits, &settings, budget, observer)?;
    Ok(Summary { checksum: checksum(planner.best()), outcome })
}

/// Raw bits of a scalar, for checksums and exact comparisons.
pub trait Bits: Real {
    /// The IEEE representation, zero-extended.
    fn bits(self) -> u64;
    /// Bytes of the representation (4 or 8).
    const BYTES: usize;
}

impl Bits for f32 {
    fn bits(self) -> u64 {
        u64::from(self.to_bits())
    }
    const BYTES: usize = 4;
}

impl Bits for f64 {
    fn bits(self) -> u64 {
        self.to_bits()
    }
    const BYTES: usize = 8;
}

/// 32-bit FNV-1a over the little-endian IEEE bits of every used entry of `u` (vehicle, step,
/// component order; all `CONTROL_CAP` components of each entry), for plans of any step
/// capacity `K`.
pub fn checksum<T: Bits, const K: usize>(u: &Controls<T, NV, K>) -> u32 {
    let mut h = Fnv::new();
    for v in 0..u.vehicles() {
        for e in u.vehicle(v) {
            h.add(e);
        }
    }
    h.0
}

/// 32-bit FNV-1a over the little-endian IEEE bits of `values` (a per-cell array).
pub fn checksum_bits<T: Bits>(values: &[T]) -> u32 {
    let mut h = Fnv::new();
    h.add(values);
    h.0
}

/// A running 32-bit FNV-1a hash.
struct Fnv(u32);

impl Fnv {
    fn new() -> Self {
        Self(0x811c_9dc5)
    }

    /// Hashes the little-endian IEEE bytes of each value.
    fn add<T: Bits>(&mut self, values: &[T]) {
        for x in values {
            for b in &x.bits().to_le_bytes()[..T::BYTES] {
                self.0 ^= u32::from(*b);
                self.0 = self.0.wrapping_mul(0x0100_0193);
            }
        }
    }
}

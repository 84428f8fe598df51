//! The compiled capacities of the host and the core types instantiated with them.
//!
//! dao-core sizes all its storage with const generics. The host instantiates it once, with
//! capacities generous enough for any scenario a workstation can plan in reasonable time;
//! a scenario beyond them is rejected with a capacity error (for example
//! `steps: 5000 exceeds the compiled capacity of 4096`), never truncated.
//!
//! The big structs are large (a [`HostWorkspace<f64>`] is about 18 MB, a
//! [`HostControls<f64>`] 1 MB), so the host keeps them in `Box`es. The evaluation engine and
//! the sessions allocate theirs as untouched zero pages ([`crate::zeroed`]), so that a
//! process pays for the rows its scenario uses, not for these capacities; the rest of the host
//! runs its commands on a thread with a large stack (see [`crate::stack`]), because
//! building them with `Box::new` may pass through the stack in unoptimised builds.

use dao_core::controls::Controls;
use dao_core::problem::Problem;
use dao_core::scenario::{Loaded, WIRE_VEHICLES};
use dao_core::workspace::Workspace;

/// Most vehicles (the most the wire format carries).
pub const VEHICLES: usize = WIRE_VEHICLES;

/// Most planned steps `K`.
pub const STEPS: usize = 4096;

/// Cells per block of the sweep unless `--lanes` says otherwise (SIMD lanes; 8 suits AVX hosts).
pub const LANES: usize = 8;

/// The lane counts `--lanes` accepts (the host is compiled for each): a vehicle built with one
/// of them is reproduced bit for bit.
pub const LANE_CHOICES: [usize; 4] = [1, 2, 4, 8];

/// Room for L-BFGS pairs in the host's planner, and the pairs it keeps unless `--pairs` says
/// otherwise (any count from 1 to this one gives the bits of a planner built with that count).
pub const PLAN_PAIRS: usize = 20;

/// Most values of `J` a plan's history records (the start and one per iteration).
pub const PLAN_HISTORY: usize = 4096;

/// Controls (or a gradient) with the host capacities.
pub type HostControls<T> = Controls<T, VEHICLES, STEPS>;

/// The evaluation storage with the host capacities.
pub type HostWorkspace<T> = Workspace<T, VEHICLES, STEPS, LANES>;

/// A validated problem with the host capacities, borrowing the scenario bytes.
pub type HostProblem<'a, T> = Problem<'a, T, VEHICLES>;

/// A loaded scenario with the host capacities, borrowing the scenario bytes.
pub type HostLoaded<'a, T> = Loaded<'a, T, VEHICLES>;

/// Fails unless `lanes` is one of [`LANE_CHOICES`].
///
/// # Errors
///
/// An input error about `source` naming `--lanes`.
pub fn check_lanes(lanes: usize, source: &str) -> crate::error::Result<()> {
    if LANE_CHOICES.contains(&lanes) {
        return Ok(());
    }
    let why = format!("--lanes {lanes} is not one of {LANE_CHOICES:?}, the lane counts the host is built for");
    Err(crate::error::Error::input(source, why))
}

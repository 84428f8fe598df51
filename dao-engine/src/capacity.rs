//! The host's instantiation of the core: its storage layout, its lanes, pairs and history.
//!
//! dao-core's types are generic over a storage layout. The host uses [`Grown`], which holds
//! the rows a scenario's vehicles and steps need, allocated at run time, so no vehicle or step
//! count is compiled in; what is compiled in are the choices below, each of which sets bits or
//! bounds a report, never the size of a scenario.

use dao_core::controls::ControlsIn;
use dao_core::problem::ProblemIn;
use dao_core::scenario::LoadedIn;
use dao_core::storage::Fleet;
use dao_core::workspace::WorkspaceIn;

pub use crate::grown::Grown;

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

/// Controls (or a gradient) in the host's storage.
pub type HostControls<T> = ControlsIn<T, Grown>;

/// The evaluation storage of the host, with the default lanes.
pub type HostWorkspace<T> = WorkspaceIn<T, Grown, LANES>;

/// The host's threaded evaluation in its storage, with the default lanes.
pub type HostParallel<T> = crate::parallel::Parallel<T, Grown, LANES>;

/// A validated problem in the host's storage, borrowing the scenario bytes.
pub type HostProblem<'a, T> = ProblemIn<'a, T, Fleet<T, Grown>>;

/// A loaded scenario in the host's storage, borrowing the scenario bytes.
pub type HostLoaded<'a, T> = LoadedIn<'a, T, Fleet<T, Grown>>;

/// Fails unless `lanes` is one of [`LANE_CHOICES`].
///
/// # Errors
///
/// An input error about `name`, the flag or argument the count came from (`--lanes`).
pub fn check_lanes(lanes: usize, name: &str) -> crate::error::Result<()> {
    if LANE_CHOICES.contains(&lanes) {
        return Ok(());
    }
    let why = format!("must be one of {LANE_CHOICES:?} (the lane counts the host is built for), got {lanes}");
    Err(crate::error::Error::input(name, why))
}

//! The compiled capacities of the library and the dao-core types instantiated with them.
//!
//! dao-core sizes its storage with const generics; the C ABI instantiates it once. A scenario
//! beyond a capacity is rejected at [`crate::api::dao_load`] with a capacity error naming it (for
//! example `steps: 600 exceeds the compiled capacity of 512`), never truncated.
//!
//! Two of them change the bits of a plan, not only its size: the sweep's lanes
//! [`DAO_LANES`] (`B`, cells per block: the order in which cell contributions are added) and
//! the L-BFGS history [`DAO_LBFGS_PAIRS`] (`M`). They equal the host's (`dao-host`'s
//! `engine::capacity::LANES` and `PLAN_PAIRS`), so that [`crate::api::dao_plan`] gives the same
//! bits as `dao-host plan` (precision `f32`, one or any number of threads). The vehicle and step
//! capacities only bound what fits. The grid has no compiled limit: nothing here grows with the
//! cells (the per-cell arrays stay in the caller's scenario bytes).
//!
//! The cargo feature `device` selects the firmware's profile instead: 2 vehicles, 300 steps,
//! `B = 2`, `M = 4` (`firmware/paper`'s values, so a plan has the firmware's bits), a context of
//! about 146 KB rather than 1.2 MB. The header then needs `DAO_DEVICE` defined before it is
//! included (`-DDAO_DEVICE`), so that its constants match the library.

use dao_core::controls::Controls;
use dao_core::mission::Mission;
use dao_core::plan::Search;
use dao_core::scenario::Loaded;
use dao_core::workspace::Workspace;

/// Most vehicles a scenario may have.
#[cfg(not(feature = "device"))]
pub const DAO_MAX_VEHICLES: usize = 4;
/// Most vehicles a scenario may have (the `device` profile: the paper's two).
#[cfg(feature = "device")]
pub const DAO_MAX_VEHICLES: usize = 2;

/// Most planned steps `K` a scenario may have.
#[cfg(not(feature = "device"))]
pub const DAO_MAX_STEPS: usize = 512;
/// Most planned steps `K` a scenario may have (the `device` profile: the paper's 300).
#[cfg(feature = "device")]
pub const DAO_MAX_STEPS: usize = 300;

/// Most fixed sensors a scenario may have (dao-core's `MAX_FIXED`).
pub const DAO_MAX_FIXED_SENSORS: usize = 8;
const _: () = assert!(DAO_MAX_FIXED_SENSORS == dao_core::problem::MAX_FIXED);

/// Control components per vehicle and step in the caller's arrays (`u_x, u_y`; a vehicle model
/// with fewer inputs leaves the rest at zero).
pub const DAO_CONTROL_COMPONENTS: usize = 2;

/// Coordinates per waypoint (`x, y`, length units).
pub const DAO_WAYPOINT_COMPONENTS: usize = 2;

/// Lanes `B` of the sweep (cells per block). Changes the bits: the host's value, 8.
#[cfg(not(feature = "device"))]
pub const DAO_LANES: usize = 8;
/// Lanes `B` of the sweep (the `device` profile: the firmware's 2). Changes the bits.
#[cfg(feature = "device")]
pub const DAO_LANES: usize = 2;

/// L-BFGS pairs `M` the planner keeps. Changes the bits: the host's value, 20.
#[cfg(not(feature = "device"))]
pub const DAO_LBFGS_PAIRS: usize = 20;
/// L-BFGS pairs `M` the planner keeps (the `device` profile: the firmware's 4). Changes the bits.
#[cfg(feature = "device")]
pub const DAO_LBFGS_PAIRS: usize = 4;

/// Bytes of the error message a context keeps, the terminating NUL included (longer messages
/// are cut).
pub const DAO_ERROR_CAPACITY: usize = 256;

/// `J` values of the planner's history kept (the history is not part of the ABI; only its
/// capacity must be named).
pub(crate) const HISTORY: usize = 1;

/// Controls or a gradient, `f32`, with the library's capacities.
pub type FfiControls = Controls<f32, DAO_MAX_VEHICLES, DAO_MAX_STEPS>;

/// The evaluation storage.
pub type FfiWorkspace = Workspace<f32, DAO_MAX_VEHICLES, DAO_MAX_STEPS, DAO_LANES>;

/// The optimiser's state and bounds.
pub type FfiSearch = Search<f32, DAO_MAX_VEHICLES, DAO_MAX_STEPS, DAO_LBFGS_PAIRS>;

/// A loaded scenario. Its per-cell arrays borrow the caller's scenario bytes, which must
/// outlive the context (see [`crate::api::dao_load`]): the `'static` is the caller's promise.
pub type FfiLoaded = Loaded<'static, f32, DAO_MAX_VEHICLES>;

/// The live mission's state (its plan is a controls array), with the library's capacities.
pub type FfiMission = Mission<f32, DAO_MAX_VEHICLES, DAO_MAX_STEPS>;

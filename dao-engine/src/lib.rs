//! # dao-engine
//!
//! dao on a host (std): the one road a scenario takes from a file, a Python dict or bytes to
//! `J`, a plan or a mission, shared by every surface (`dao-host`'s commands, `dao-python`, the
//! MPI ranks). It draws nothing and parses no command line: progress goes to a [`watch::Watch`]
//! the client lends, and the option enums derive `clap::ValueEnum` only with the feature `clap`.
//!
//! The rooms, in the order a scenario passes through them:
//!
//! - [`format`]: the files: scenarios (JSON and postcard, and the host-only `ensemble` and
//!   `geography` members), controls, plans, JSON layout, atomic writes.
//! - [`preset`]: ready-made scenarios (the paper's example, a mixed fleet, a mission, a
//!   targeting problem over a field that moves).
//! - [`capacity`] and [`grown`]: how the host instantiates dao-core: storage sized by the
//!   scenario at run time (the `Grown` layout), the lanes, pairs and history it is built for.
//! - [`footprint`]: the memory and work a command will take, estimated before it allocates,
//!   and the host's limits.
//! - [`session`]: a loaded scenario and its evaluation (`J`, its parts, its gradient).
//! - [`parallel`]: threaded, AVX2-dispatched evaluation of bands of cells.
//! - [`held`] and `ranks` (feature `mpi`): evaluations shared between processes (through
//!   `dao_ensemble::split::Split`), each holding only its own cells.
//! - [`plan`]: the one search every planning surface runs ([`plan::search`]), and the road of a
//!   scenario file to a plan file over the threaded evaluation.
//! - [`ensemble`]: evaluation and planning over an ensemble factor (fields that move).
//! - [`mission`]: the adaptive loop simulated: truth, measurements, filter, DAO replanning and
//!   its baselines, their metrics and files.
//! - [`geography`] and [`export`]: the grid placed on the Earth (PROJ's projections through
//!   `proj4rs`), and a plan as the files ground stations and autopilots load (QGroundControl
//!   `.plan`, MAVLink `QGC WPL 110`, GeoJSON).
//! - [`watch`]: what a long run tells whoever watches it.
//! - [`error`]: the error of every room, its one-line message and its exit code.

pub mod capacity;
pub mod ensemble;
pub mod error;
pub mod export;
pub mod footprint;
pub mod format;
pub mod geography;
pub mod grown;
pub mod held;
pub mod mission;
pub mod parallel;
pub mod plan;
pub mod preset;
#[cfg(feature = "mpi")]
pub mod ranks;
pub mod session;
pub mod watch;

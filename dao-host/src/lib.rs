//! dao-host as a library: the pieces the `dao-host` binary and the integration tests share.
//!
//! The rooms, in the order a command passes through them:
//!
//! - [`cli`]: the command line (clap), one file per command: its arguments and what it does.
//! - [`format`]: the files: scenarios (JSON and postcard, and the host-only `ensemble` member),
//!   controls, plans, JSON layout, atomic writes.
//! - [`preset`]: ready-made scenarios (the paper's example, a mixed fleet, a mission, a
//!   targeting problem over a field that moves).
//! - [`engine`]: capacities, a loaded scenario and its evaluation, threaded bands, planning,
//!   and evaluation and planning over an ensemble factor (fields that move, `dao-ensemble`).
//! - [`checks`]: the bridge to the dense float64 reference (the `dao-reference` crate), the
//!   golden fixtures, finite-difference gradient checks.
//! - [`paper`]: the paper's section V runs, measured against its claims, and their report.
//! - [`mission`]: the adaptive loop simulated: truth, measurements, filter, DAO replanning and
//!   its baselines, their metrics, files and figures.
//! - [`plot`]: the pictures (PNG and SVG).
//! - [`bench`]: timings and memory.
//! - [`error`]: the host's error, its one-line message and its exit code.

pub mod bench;
pub mod checks;
pub mod cli;
pub mod engine;
pub mod error;
pub mod format;
pub mod mission;
pub mod paper;
pub mod plot;
pub mod preset;

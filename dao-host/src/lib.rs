//! dao-host as a library: the command line and what only a command line needs (progress bars,
//! pictures, reports, the reference checks, benchmarks), over dao-engine's one road.
//!
//! The rooms, in the order a command passes through them:
//!
//! - [`cli`]: the command line (clap), one file per command: its arguments and what it does.
//! - [`progress`]: the progress bars on stderr (dao-engine's `Watch`).
//! - [`checks`]: the bridge to the dense float64 reference (the `dao-reference` crate), the
//!   golden fixtures, finite-difference gradient checks.
//! - [`paper`]: the paper's section V runs, measured against its claims, and their report.
//! - [`plot`]: the pictures (PNG, SVG and GIF).
//! - [`bench`]: timings and memory.
//!
//! Scenarios, evaluation, planning, missions and the error type are dao-engine's.

pub mod bench;
pub mod checks;
pub mod cli;
pub mod paper;
pub mod plot;
pub mod progress;

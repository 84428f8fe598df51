//! dao-host as a library: the pieces the `dao-host` binary and the integration tests share.

pub mod bench;
pub mod capacity;
pub mod cli;
pub mod commands;
pub mod controls_file;
pub mod error;
pub mod evaluator;
pub mod fixtures;
pub mod float_vec;
pub mod gradcheck;
pub mod io;
pub mod json_text;
pub mod paper;
pub mod parallel;
pub mod plan;
pub mod plot;
pub mod preset;
pub mod reference;
pub mod scenario;
pub mod stack;

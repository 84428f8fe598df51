//! The `dao-host` binary and library tested from outside, built as one test binary (one
//! compile and link instead of one per file): each module is one subject, named for it.

mod bench_peer;
mod cli_bad_input;
mod cli_commands;
mod common;
mod ensemble_targeting;
mod export;
mod fixtures_check;
mod mission;
mod preset_fleet;
mod replay;
mod threads;

//! `dao-host bench`: timings and memory of the sweep ([`crate::bench`]).

use clap::Args;

use crate::bench::{self, BenchOptions};
use crate::error::Result;

/// Arguments of `bench`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Repetitions of each evaluation timing (the median is reported).
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u32).range(1..))]
    pub runs: u32,
    /// Thread counts to time, comma-separated (e.g. 1,2).
    #[arg(long, value_delimiter = ',', default_value = "1", value_parser = clap::value_parser!(u32).range(1..))]
    pub threads: Vec<u32>,
    /// Repetitions of each full plan (0 skips the plans).
    #[arg(long, default_value_t = 1)]
    pub plan_runs: u32,
}

/// Runs `dao-host bench`.
pub fn run(args: &BenchArgs) -> Result<()> {
    bench::command(&BenchOptions {
        runs: args.runs as usize,
        threads: args.threads.iter().map(|&t| t as usize).collect(),
        plan_runs: args.plan_runs as usize,
        progress: true,
    })
}

//! `dao-host bench`: timings and memory of the sweep, the start-up row and, with `--peer`, the
//! numpy/scipy peer beside dao ([`crate::bench`]).

use std::path::PathBuf;

use clap::Args;

use crate::bench::{self, BenchOptions, peer};
use dao_engine::error::{Error, Result};

/// Arguments of `bench`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Repetitions of each evaluation timing (the median is reported); also the start-up row's
    /// and the peer's repetitions.
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u32).range(1..))]
    pub runs: u32,
    /// Thread counts to time, comma-separated (e.g. 1,2).
    #[arg(long, value_delimiter = ',', default_value = "1", value_parser = clap::value_parser!(u32).range(1..))]
    pub threads: Vec<u32>,
    /// Repetitions of each full plan (0 skips the plans, the peer's too).
    #[arg(long, default_value_t = 1)]
    pub plan_runs: u32,
    /// Skip the start-up row (a whole-process `dao-host eval` against the in-process one).
    #[arg(long)]
    pub no_startup: bool,
    /// Also run the numpy/scipy peer (bench/peer) on the six paper cases and report dao beside
    /// it: agreement, evaluation time, plan time and final J. Creates bench/peer/.venv with
    /// python3 and pip on first use. Takes minutes: scipy's plans dominate.
    #[arg(long)]
    pub peer: bool,
    /// Also time the ensemble engine (paper size, m = 32 members, f32 on the given thread
    /// counts and on 2, f64 on 1).
    #[arg(long)]
    pub ensemble: bool,
    /// Also time a mission's replans (the mission preset flown by rolling DAO, 2 seeds, with a
    /// current) on one thread and on the given thread counts and 2, --runs times each,
    /// interleaved; the ratio to one thread is taken within each repetition.
    #[arg(long)]
    pub replans: bool,
    /// The peer's directory (its peer.py and requirements.txt).
    #[arg(long, value_name = "DIR", default_value = peer::DEFAULT_DIR)]
    pub peer_dir: PathBuf,
}

/// Runs `dao-host bench`: JSON on stdout, the table on stderr.
pub fn run(args: &BenchArgs) -> Result<()> {
    let startup = if args.no_startup {
        None
    } else {
        Some(std::env::current_exe().map_err(|e| Error::internal(format_args!("bench: this program's path: {e}")))?)
    };
    bench::command(&BenchOptions {
        runs: args.runs as usize,
        threads: args.threads.iter().map(|&t| t as usize).collect(),
        plan_runs: args.plan_runs as usize,
        progress: true,
        startup,
        peer: args.peer.then(|| args.peer_dir.clone()),
        ensemble: args.ensemble,
        replans: args.replans,
    })
}

//! `dao-host paper`: the paper's six cases planned, measured, drawn and written up
//! ([`crate::paper`]).

use std::path::PathBuf;

use clap::Args;

use crate::paper::{self, Options};
use dao_engine::error::Result;

/// Arguments of `paper`.
#[derive(Debug, Args)]
pub struct PaperRunArgs {
    /// Directory for the pictures, plans and report.md (created if missing).
    #[arg(long, value_name = "DIR", default_value = "out/paper")]
    pub out: PathBuf,
    /// Coarser grid and shorter horizon (41 x 41, 120 steps): seconds instead of minutes.
    #[arg(long)]
    pub quick: bool,
    /// Threads of the evaluation [default: every core].
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=256))]
    pub threads: Option<u32>,
    /// Most L-BFGS iterations per plan.
    #[arg(long, default_value_t = 1000, value_parser = clap::value_parser!(u32).range(1..))]
    pub max_iters: u32,
}

/// Runs `dao-host paper`.
pub fn run(args: &PaperRunArgs) -> Result<()> {
    let mut o = Options::new(&args.out, args.quick);
    o.planning.threads = args.threads.map_or(0, |t| t as usize);
    o.planning.max_iterations = args.max_iters as usize;
    paper::command(&o)
}

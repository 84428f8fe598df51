//! `dao-host decode`: a postcard scenario in (validated first), JSON out.

use std::path::PathBuf;

use clap::Args;

use dao_engine::error::{InFile, Result};
use dao_engine::format::io::{Destination, Format};
use dao_engine::format::scenario;

/// Arguments of `decode`.
#[derive(Debug, Args)]
pub struct DecodeArgs {
    /// The postcard scenario.
    #[arg(value_name = "IN.dao")]
    pub input: PathBuf,
    /// The JSON file to write [default: stdout].
    #[arg(short, long, value_name = "OUT.json")]
    pub output: Option<PathBuf>,
}

/// Runs `dao-host decode`: validated postcard in, JSON out.
pub fn run(args: &DecodeArgs) -> Result<()> {
    let bytes = scenario::read_as(&args.input, Format::Postcard)?;
    let s = scenario::from_postcard(&bytes).in_file(args.input.display())?;
    Destination::of(args.output.as_deref()).write(scenario::to_json(&s)?.as_bytes())
}

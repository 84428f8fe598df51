//! `dao-host encode`: a JSON scenario in, validated postcard (the wire form) out.

use std::path::PathBuf;

use clap::Args;

use dao_engine::error::Result;
use dao_engine::format::io::{self, Format};
use dao_engine::format::scenario;

/// Arguments of `encode`.
#[derive(Debug, Args)]
pub struct EncodeArgs {
    /// The JSON scenario.
    #[arg(value_name = "IN.json")]
    pub input: PathBuf,
    /// The postcard file to write.
    #[arg(short, long, value_name = "OUT.dao")]
    pub output: PathBuf,
}

/// Runs `dao-host encode`: JSON in, validated postcard out.
pub fn run(args: &EncodeArgs) -> Result<()> {
    let bytes = scenario::read_as(&args.input, Format::Json)?;
    io::write_atomic(&args.output, &bytes)
}

//! `dao-host fixtures init|bless`: write the standard fixture scenarios, or regenerate their
//! golden results from the float64 dense reference ([`crate::checks::fixtures`]).

use std::path::PathBuf;

use clap::{Args, Subcommand};

use crate::checks::{ensemble, fixtures};
use dao_engine::error::Result;
use dao_engine::format::io;

/// The fixture commands.
#[derive(Debug, Subcommand)]
pub enum Fixtures {
    /// Write the standard fixture scenarios (NAME.json) into DIR and the ensemble ones into
    /// DIR/ensemble; then run `fixtures bless`.
    Init(DirArgs),
    /// Rewrite NAME.dao and NAME.golden.json of every NAME.json in DIR, and NAME.golden.json of
    /// every ensemble fixture in DIR/ensemble, from the float64 dense reference.
    Bless(DirArgs),
}

/// A fixtures directory.
#[derive(Debug, Args)]
pub struct DirArgs {
    /// The directory.
    #[arg(value_name = "DIR", default_value = "fixtures")]
    pub dir: PathBuf,
}

/// Runs `dao-host fixtures`.
pub fn run(command: &Fixtures) -> Result<()> {
    match command {
        Fixtures::Init(args) => {
            let names = fixtures::init(&args.dir)?;
            let ensembles = ensemble::init(&args.dir)?;
            let line = format!(
                "wrote {} fixture scenarios to {} (and {} ensemble ones to its {}/); now run: dao-host fixtures bless {}\n",
                names.len(),
                args.dir.display(),
                ensembles.len(),
                ensemble::SUBDIR,
                args.dir.display()
            );
            io::write_stdout(line.as_bytes())
        }
        Fixtures::Bless(args) => {
            let names = fixtures::bless(&args.dir)?;
            let ensembles = ensemble::bless(&args.dir)?;
            let line = format!(
                "blessed {} fixtures in {} and {} ensemble fixtures in its {}/ from the float64 dense reference\n",
                names.len(),
                args.dir.display(),
                ensembles.len(),
                ensemble::SUBDIR
            );
            io::write_stdout(line.as_bytes())
        }
    }
}

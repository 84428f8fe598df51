//! `dao-host check`: dao-core in f64 and f32 against the golden fixtures of a directory, and the
//! ensemble engine against those of its `ensemble/` subdirectory (exit 1 on any failure).

use crate::checks::{ensemble, fixtures};
use crate::cli::fixtures::DirArgs;
use dao_engine::error::{Error, Result};
use dao_engine::format::io;

/// Runs `dao-host check`.
pub fn run(args: &DirArgs) -> Result<()> {
    let mut rows = fixtures::check(&args.dir)?;
    rows.extend(ensemble::check(&args.dir)?);
    io::write_stdout(fixtures::table(&rows).as_bytes())?;
    let failed = rows.iter().filter(|r| !r.pass).count();
    if failed > 0 {
        return Err(Error::check(format!("{failed} of {} fixture checks failed", rows.len())));
    }
    io::write_stdout(format!("all {} fixture checks passed\n", rows.len()).as_bytes())
}

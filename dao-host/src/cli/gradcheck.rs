//! `dao-host gradcheck`: the adjoint gradient against central finite differences (exit 1 when
//! it fails; the rule is in [`crate::checks::gradcheck`]).

use std::path::{Path, PathBuf};

use clap::Args;
use dao_core::Real;

use crate::checks::gradcheck::{self, Rule};
use dao_engine::error::{Error, InFile, Result};
use dao_engine::format::{io, scenario};
use dao_engine::session::{Precision, Session};

/// Arguments of `gradcheck`.
#[derive(Debug, Args)]
pub struct GradcheckArgs {
    /// The scenario (.dao: postcard, otherwise JSON).
    #[arg(value_name = "SCENARIO")]
    pub scenario: PathBuf,
    /// The arithmetic of the adjoint gradient (tolerance 1e-5 in f64, 1e-3 in f32); the finite
    /// differences are always f64, with step 1e-4 * max(1, |u|).
    #[arg(long, value_enum, default_value_t = Precision::F64)]
    pub precision: Precision,
    /// Number of control components to check, spread evenly over vehicles, steps and
    /// components.
    #[arg(long, default_value_t = 16, value_parser = clap::value_parser!(u32).range(1..))]
    pub samples: u32,
}

/// Runs `dao-host gradcheck`; a failure is exit code 1.
pub fn run(args: &GradcheckArgs) -> Result<()> {
    let bytes = scenario::read_bytes(&args.scenario)?;
    let precision = args.precision;
    let samples = args.samples as usize;
    let check = match precision {
        Precision::F32 => check_in::<f32>(&bytes, &args.scenario, samples, Rule::of(precision))?,
        Precision::F64 => check_in::<f64>(&bytes, &args.scenario, samples, Rule::of(precision))?,
    };
    io::write_stdout(check.table(precision).as_bytes())?;
    if check.passed() {
        Ok(())
    } else {
        Err(Error::check(format_args!(
            "gradcheck: {}: worst relative error {:.3e} exceeds the tolerance {:.0e} ({})",
            args.scenario.display(),
            check.worst,
            check.rule.tolerance,
            precision.name()
        )))
    }
}

/// The check of the scenario `bytes` in precision `T` against its f64 evaluation.
fn check_in<T: Real>(bytes: &[u8], scenario: &Path, samples: usize, rule: Rule) -> Result<gradcheck::Check> {
    let label = scenario.display();
    let mut ev = Session::<T>::load(bytes).in_file(&label)?;
    let mut reference = Session::<f64>::load(bytes).in_file(&label)?;
    let u = Box::new(ev.initial().clone());
    gradcheck::run(&mut ev, &mut reference, &u, samples, rule).in_file(&label)
}

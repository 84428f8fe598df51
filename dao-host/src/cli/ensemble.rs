//! `dao-host ensemble write SCENARIO -o OUT.nc`: the built-in ensemble of a scenario (its prior
//! `Z0`, `E_1..E_K` and `E_F`) as a NetCDF file that a `{"file": ...}` ensemble reads back
//! (needs dao-host's `netcdf` feature). `dao-host ensemble score SCENARIO --controls PLAN`:
//! the target variance a plan really leaves, by the exact Kalman filter
//! ([`dao_engine::ensemble::score`]).

use std::path::PathBuf;

use clap::{Args, Subcommand};

use dao_engine::error::{Error, Result};
use dao_engine::format::ensemble;
use dao_engine::session::Precision;

/// The `ensemble` commands.
#[derive(Debug, Subcommand)]
pub enum EnsembleCommand {
    /// Write the scenario's built-in ensemble as NetCDF: variable (member, time, y, x), times
    /// 0 (the prior), 1..K and F (needs dao-host built with --features netcdf).
    Write(WriteArgs),
    /// Score controls (a plan file, or the scenario's initial controls) with the exact Kalman
    /// filter of a builtin ensemble: the prior's true covariance and the model without
    /// inflation; prints the exact trace(T P_F) next to the ensemble's own estimate.
    Score(ScoreArgs),
}

/// Arguments of `ensemble score`.
#[derive(Debug, Args)]
pub struct ScoreArgs {
    /// The scenario (JSON, with a builtin `ensemble` member).
    #[arg(value_name = "SCENARIO")]
    pub scenario: PathBuf,
    /// Score these controls (a plan file works) instead of the scenario's initial controls.
    #[arg(long, value_name = "CONTROLS.json")]
    pub controls: Option<PathBuf>,
    /// Print one JSON object {exact_trace, ensemble_trace, effort, columns, cells}.
    #[arg(long)]
    pub json: bool,
    /// Threads of the dense kernels (and of the ensemble's estimate).
    #[arg(long, default_value_t = 2, value_parser = clap::value_parser!(u16).range(1..=256))]
    pub threads: u16,
}

/// Arguments of `ensemble write`.
#[derive(Debug, Args)]
pub struct WriteArgs {
    /// The scenario (JSON, with a builtin `ensemble` member).
    #[arg(value_name = "SCENARIO")]
    pub scenario: PathBuf,
    /// The NetCDF file to write.
    #[arg(short, long, value_name = "OUT.nc")]
    pub output: PathBuf,
    /// The values' type: f32 writes NetCDF `float`, f64 `double`.
    #[arg(long, value_enum, default_value_t = Precision::F64)]
    pub precision: Precision,
    /// The variable's name.
    #[arg(long, default_value = ensemble::DEFAULT_VARIABLE)]
    pub variable: String,
}

/// Runs `dao-host ensemble`.
pub fn run(command: &EnsembleCommand) -> Result<()> {
    match command {
        EnsembleCommand::Write(args) => write(args),
        EnsembleCommand::Score(args) => score(args),
    }
}

/// `ensemble score`.
fn score(args: &ScoreArgs) -> Result<()> {
    let file = ensemble::read(&args.scenario)?;
    let source = args.scenario.display().to_string();
    let Some(spec) = &file.ensemble else {
        return Err(Error::input(&source, "ensemble: the scenario has no ensemble member (nothing to score over)"));
    };
    let (controls, threads) = (args.controls.as_deref(), usize::from(args.threads));
    let scored = dao_engine::ensemble::score(&file.bytes, &file.scenario.grid, spec, &source, controls, threads)?;
    let text = if args.json {
        dao_engine::format::json_text::to_text(&scored)?
    } else {
        let what = controls.map_or_else(|| "the initial controls".to_string(), |p| p.display().to_string());
        format!(
            "{what}: exact trace(T P_F) = {:.10e} (the exact filter over {} of {} prior columns)\n\
             ensemble estimate = {:.10e}, effort term = {:.10e}\n",
            scored.exact_trace, scored.columns, scored.cells, scored.ensemble_trace, scored.effort
        )
    };
    dao_engine::format::io::write_stdout(text.as_bytes())
}

/// `ensemble write`.
fn write(args: &WriteArgs) -> Result<()> {
    let file = ensemble::read(&args.scenario)?;
    let source = args.scenario.display().to_string();
    let Some(spec) = &file.ensemble else {
        return Err(Error::input(&source, "ensemble: the scenario has no ensemble member to write"));
    };
    let s = &file.scenario;
    #[cfg(feature = "netcdf")]
    {
        match args.precision {
            Precision::F32 => write_as::<f32>(args, s, spec, &source),
            Precision::F64 => write_as::<f64>(args, s, spec, &source),
        }
    }
    #[cfg(not(feature = "netcdf"))]
    {
        let _ = (s, spec, args.precision);
        Err(Error::input(
            args.output.display(),
            "writing NetCDF needs dao-host built with `--features netcdf` (and the system libnetcdf)",
        ))
    }
}

#[cfg(feature = "netcdf")]
fn write_as<T: dao_core::Real>(
    args: &WriteArgs,
    s: &dao_engine::format::scenario::HostScenario,
    spec: &ensemble::EnsembleSpec,
    source: &str,
) -> Result<()> {
    let (steps, forecast) = (s.horizon.steps as usize, s.horizon.forecast as usize);
    let (z0, factor) = dao_engine::ensemble::builtin_members::<T>(spec, &s.grid, steps, forecast, source)?;
    let axes = dao_ensemble::Axes {
        nx: s.grid.nx as usize,
        ny: s.grid.ny as usize,
        origin: s.grid.origin,
        spacing: s.grid.spacing,
    };
    if args.output.exists() {
        return Err(Error::input(
            args.output.display(),
            "exists already (remove it first; NetCDF files are not overwritten)",
        ));
    }
    dao_ensemble::write_ensemble(&args.output, &axes, &z0, &factor, &args.variable)
        .map_err(|e| Error::input(args.output.display(), e))?;
    dao_engine::format::io::write_stdout(format!("{}: wrote {}\n", source, args.output.display()).as_bytes())
}

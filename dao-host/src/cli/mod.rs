//! The command line of `dao-host`: its commands, arguments and defaults (clap, derive).
//!
//! The commands are `preset`, `encode`, `decode`, `eval`, `gradcheck`, `plan`, `fixtures`,
//! `check`, `paper`, `bench`, `ensemble`, `mission` and `export`. Their flags and defaults are written once,
//! on the argument structs of each command's file, and `dao-host --help` and
//! `dao-host COMMAND --help` print them from there.
//!
//! `plan` and `eval` plan and evaluate over an ensemble when a JSON scenario has the host-only
//! `ensemble` member ([`dao_engine::format::ensemble`]).
//!
//! A SCENARIO is read as postcard when its name ends in `.dao` and as JSON otherwise. Each command
//! has its own file here: its arguments and what it does. Every command reads its inputs,
//! validates them through the device's decoder, computes, and only then writes its output
//! (atomically), so bad input never creates an output file. Exit codes and the error line are in
//! [`dao_engine::error`].

use clap::{Parser, Subcommand};

use dao_engine::error::Result;

pub mod bench;
pub mod check;
pub mod decode;
pub mod encode;
pub mod ensemble;
pub mod eval;
pub mod export;
pub mod fixtures;
pub mod gradcheck;
pub mod mission;
pub mod paper;
pub mod plan;
pub mod preset;
#[cfg(feature = "mpi")]
pub mod ranks;
pub mod replay;

use bench::BenchArgs;
use decode::DecodeArgs;
use encode::EncodeArgs;
use ensemble::EnsembleCommand;
use eval::EvalArgs;
use export::ExportArgs;
use fixtures::{DirArgs, Fixtures};
use gradcheck::GradcheckArgs;
use mission::MissionArgs;
use paper::PaperRunArgs;
use plan::PlanArgs;
use preset::Preset;
use replay::ReplayArgs;

/// `dao-host`: scenarios, evaluation, gradient checks and planning for Dynamic Adaptive
/// Observation.
#[derive(Debug, Parser)]
#[command(
    name = "dao-host",
    version,
    about = "Scenarios, evaluation, gradient checks and planning for Dynamic Adaptive Observation",
    after_help = "Exit codes: 0 success, 1 a check failed, 2 bad input or usage.\nScenario files ending in .dao are postcard (the wire form); any other name is JSON (see docs/scenario.md)."
)]
pub struct Cli {
    /// The command to run.
    #[command(subcommand)]
    pub command: Command,
}

/// The commands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Write a ready-made scenario (JSON, or postcard when the output ends in .dao).
    #[command(subcommand)]
    Preset(Preset),
    /// Encode a JSON scenario into the postcard wire form a vehicle receives (validated first).
    Encode(EncodeArgs),
    /// Decode a postcard scenario (validated first) into JSON.
    Decode(DecodeArgs),
    /// Evaluate J and its gradient at the scenario's initial controls or at given ones.
    Eval(EvalArgs),
    /// Check the adjoint gradient against central finite differences (exit 1 if it fails).
    Gradcheck(GradcheckArgs),
    /// Plan: optimise the controls and write the plan as JSON.
    Plan(PlanArgs),
    /// Golden fixtures: write the standard scenarios, or regenerate the golden results from
    /// the float64 dense reference.
    #[command(subcommand)]
    Fixtures(Fixtures),
    /// Check dao-core (f64 and f32) against the golden fixtures (exit 1 on any failure).
    Check(DirArgs),
    /// Plan the paper's six cases (section V); write pictures, plans and report.md.
    Paper(PaperRunArgs),
    /// Time the cell-major sweep against a textbook step-major one, start-up, and with --peer
    /// the numpy/scipy peer (JSON on stdout, a table with the targets on stderr).
    Bench(BenchArgs),
    /// Export a plan for a ground station or autopilot: QGroundControl .plan, MAVLink
    /// waypoints (QGC WPL 110) and GeoJSON, placed by the scenario's geography member.
    Export(ExportArgs),
    /// Ensemble files: write a scenario's built-in ensemble as NetCDF.
    #[command(subcommand)]
    Ensemble(EnsembleCommand),
    /// Simulate a mission (truth, measurements, filter, replanning) of DAO, the open-loop plan
    /// and a lawnmower on the same seeded worlds (over an ensemble scenario: a field that moves,
    /// an ensemble filter, ensemble DAO); write CSVs, a summary, report.md and figures.
    Mission(Box<MissionArgs>),
    /// Run a measurement log (CSV) through the live loop: the filter assimilates it step by
    /// step and DAO replans as a ground station would; write each replan's plan and exports.
    Replay(Box<ReplayArgs>),
}

/// Runs the command of `cli`. `Ok` means exit code 0; see [`dao_engine::error::Error::exit_code`]
/// otherwise.
pub fn run(cli: &Cli) -> Result<()> {
    match &cli.command {
        Command::Preset(preset) => preset::run(preset),
        Command::Encode(args) => encode::run(args),
        Command::Decode(args) => decode::run(args),
        #[cfg(feature = "mpi")]
        Command::Eval(args) if args.mpi => ranks::eval(args),
        Command::Eval(args) => eval::run(args),
        Command::Gradcheck(args) => gradcheck::run(args),
        #[cfg(feature = "mpi")]
        Command::Plan(args) if args.mpi => ranks::plan(args),
        Command::Plan(args) => plan::run(args),
        Command::Fixtures(fixtures) => fixtures::run(fixtures),
        Command::Check(args) => check::run(args),
        Command::Paper(args) => paper::run(args),
        Command::Bench(args) => bench::run(args),
        Command::Mission(args) => mission::run(args),
        Command::Ensemble(command) => ensemble::run(command),
        Command::Export(args) => export::run(args),
        Command::Replay(args) => replay::run(args),
    }
}

/// A finite number `> 0`.
pub(crate) fn positive_number(s: &str) -> std::result::Result<f64, String> {
    let v: f64 = s.trim().parse().map_err(|_| format!("`{s}` is not a number"))?;
    if v.is_finite() && v > 0.0 { Ok(v) } else { Err(format!("must be a finite number > 0, got {s}")) }
}

#[cfg(test)]
mod tests {
    use std::path::PathBuf;

    use super::*;
    use crate::cli::preset::{FleetArgs, Prior};
    use clap::CommandFactory;

    #[test]
    fn the_command_line_is_consistent() {
        Cli::command().debug_assert();
        let cli = Cli::try_parse_from(["dao-host", "preset", "paper", "--grid", "5", "-o", "x.dao"]).unwrap();
        match cli.command {
            Command::Preset(Preset::Paper(a)) => {
                assert_eq!((a.grid, a.steps, a.beta, a.p0), (5, 300, 0.1, Prior::Bumps));
                assert_eq!(a.output, Some(PathBuf::from("x.dao")));
            }
            other => panic!("{other:?}"),
        }
        assert!(Cli::try_parse_from(["dao-host", "preset", "paper", "--beta", "-0.1"]).is_err());
        assert!(Cli::try_parse_from(["dao-host", "preset", "paper", "--grid", "1"]).is_err());
        assert!(Cli::try_parse_from(["dao-host", "encode", "a.json"]).is_err());
        let cli = Cli::try_parse_from(["dao-host", "preset", "fleet"]).unwrap();
        assert!(matches!(cli.command, Command::Preset(Preset::Fleet(FleetArgs { grid: 61, steps: 150, .. }))));
    }
}

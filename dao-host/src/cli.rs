//! The command line of `dao-host`: its commands, arguments and defaults (clap, derive).
//!
//! ```text
//! dao-host preset paper [--p0 uniform|bumps|sum] [--beta B] [--grid G] [--steps S] [-o FILE]
//! dao-host preset fleet [--grid G] [--steps S] [-o FILE]
//! dao-host encode IN.json -o OUT.dao
//! dao-host decode IN.dao [-o OUT.json]
//! dao-host eval SCENARIO [--controls CONTROLS.json] [--precision f64|f32] [--json]
//! dao-host gradcheck SCENARIO [--precision f64|f32] [--samples N]
//! dao-host plan SCENARIO [--precision f32|f64] [--max-iters N] [--time-limit SECS] [-o PLAN.json]
//!               [--picture OUT.png]
//! dao-host fixtures init|bless [DIR]
//! dao-host check [DIR]
//! dao-host paper [--out DIR] [--quick] [--threads N] [--max-iters N]
//! dao-host bench [--runs N] [--threads 1,2] [--plan-runs N]
//! ```
//!
//! A SCENARIO is read as postcard when its name ends in `.dao` and as JSON otherwise. What each
//! command does is in [`crate::commands`]; exit codes and the error line in [`crate::error`].

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand, ValueEnum};

use crate::evaluator::Precision;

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
    /// Time the cell-major sweep against a textbook step-major one (JSON on stdout).
    Bench(BenchArgs),
}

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
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    pub threads: Option<u32>,
    /// Most L-BFGS iterations per plan.
    #[arg(long, default_value_t = 1000, value_parser = clap::value_parser!(u32).range(1..))]
    pub max_iters: u32,
}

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

/// The fixture commands.
#[derive(Debug, Subcommand)]
pub enum Fixtures {
    /// Write the standard fixture scenarios (NAME.json) into DIR; then run `fixtures bless`.
    Init(DirArgs),
    /// Rewrite NAME.dao and NAME.golden.json of every NAME.json in DIR from the float64 dense
    /// reference.
    Bless(DirArgs),
}

/// A fixtures directory.
#[derive(Debug, Args)]
pub struct DirArgs {
    /// The directory.
    #[arg(value_name = "DIR", default_value = "fixtures")]
    pub dir: PathBuf,
}

/// The ready-made scenarios.
#[derive(Debug, Subcommand)]
pub enum Preset {
    /// The paper's example with the values of dao-math.md section 8: G x G points over
    /// [0,100]^2, two point-mass vehicles from (0, 0), cameras, the arc initial controls.
    Paper(PaperArgs),
    /// A mixed fleet over [0,100]^2: two camera drones returning to base, a probe boat
    /// measuring every 3 steps, four buoys on the east edge measuring every 5 steps, process
    /// noise, penalties (see dao_host::preset::fleet).
    Fleet(FleetArgs),
}

/// Arguments of `preset fleet`.
#[derive(Debug, Args)]
pub struct FleetArgs {
    /// Grid points per side (>= 2; spacing 100 / (G - 1)).
    #[arg(long, default_value_t = 61, value_parser = clap::value_parser!(u32).range(2..))]
    pub grid: u32,
    /// Steps S: planned steps K and forecast time F (>= 2).
    #[arg(long, default_value_t = 150, value_parser = clap::value_parser!(u32).range(2..))]
    pub steps: u32,
    /// Output file: postcard if it ends in .dao, JSON otherwise [default: JSON on stdout].
    #[arg(short, long, value_name = "FILE")]
    pub output: Option<PathBuf>,
}

/// Arguments of `preset paper`.
#[derive(Debug, Args)]
pub struct PaperArgs {
    /// The prior variance p0: 1 everywhere, three Gaussian bumps, or 1 + the bumps.
    #[arg(long, value_enum, default_value_t = Prior::Bumps)]
    pub p0: Prior,
    /// The cameras' beta (> 0): 0.1 is the paper's wide view, 1 its narrow view.
    #[arg(long, default_value_t = 0.1, value_parser = positive_number, allow_negative_numbers = true)]
    pub beta: f64,
    /// Grid points per side (>= 2; spacing 100 / (G - 1)).
    #[arg(long, default_value_t = 101, value_parser = clap::value_parser!(u32).range(2..))]
    pub grid: u32,
    /// Steps S: planned steps K and forecast time F (>= 1).
    #[arg(long, default_value_t = 300, value_parser = clap::value_parser!(u32).range(1..))]
    pub steps: u32,
    /// Output file: postcard if it ends in .dao, JSON otherwise [default: JSON on stdout].
    #[arg(short, long, value_name = "FILE")]
    pub output: Option<PathBuf>,
}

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

/// Arguments of `eval`.
#[derive(Debug, Args)]
pub struct EvalArgs {
    /// The scenario (.dao: postcard, otherwise JSON).
    #[arg(value_name = "SCENARIO")]
    pub scenario: PathBuf,
    /// Evaluate at these controls ({"controls": [[[u1, u2] per step] per vehicle]}; a plan
    /// file works too) instead of the scenario's initial controls.
    #[arg(long, value_name = "CONTROLS.json")]
    pub controls: Option<PathBuf>,
    /// The arithmetic.
    #[arg(long, value_enum, default_value_t = PrecisionArg::F64)]
    pub precision: PrecisionArg,
    /// Print one JSON object {precision, cost, trace_term, effort_term, gradient} instead of a
    /// summary.
    #[arg(long)]
    pub json: bool,
    /// Threads that sweep bands of cells in parallel (the result is the same bits for any
    /// count).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u16).range(1..))]
    pub threads: u16,
}

/// Arguments of `gradcheck`.
#[derive(Debug, Args)]
pub struct GradcheckArgs {
    /// The scenario (.dao: postcard, otherwise JSON).
    #[arg(value_name = "SCENARIO")]
    pub scenario: PathBuf,
    /// The arithmetic of the adjoint gradient (tolerance 1e-5 in f64, 1e-3 in f32); the finite
    /// differences are always f64, with step 1e-4 * max(1, |u|).
    #[arg(long, value_enum, default_value_t = PrecisionArg::F64)]
    pub precision: PrecisionArg,
    /// Number of control components to check, spread evenly over vehicles, steps and
    /// components.
    #[arg(long, default_value_t = 16, value_parser = clap::value_parser!(u32).range(1..))]
    pub samples: u32,
}

/// Arguments of `plan`.
#[derive(Debug, Args)]
pub struct PlanArgs {
    /// The scenario (.dao: postcard, otherwise JSON).
    #[arg(value_name = "SCENARIO")]
    pub scenario: PathBuf,
    /// The arithmetic (f32 is what a vehicle runs).
    #[arg(long, value_enum, default_value_t = PrecisionArg::F32)]
    pub precision: PrecisionArg,
    /// Most iterations [default: the scenario's optimizer.max_iterations; its
    /// optimizer.max_evaluations still applies].
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..))]
    pub max_iters: Option<u32>,
    /// Stop after this many seconds of wall-clock time, keeping the best controls found.
    #[arg(long, value_name = "SECS", value_parser = positive_number)]
    pub time_limit: Option<f64>,
    /// The plan file to write [default: stdout].
    #[arg(short, long, value_name = "PLAN.json")]
    pub output: Option<PathBuf>,
    /// Also draw the plan (initial and optimised waypoints over p0, fixed sensors as
    /// triangles, and the forecast variance) into this PNG and the SVG beside it; needs a
    /// square grid with origin (0, 0).
    #[arg(long, value_name = "OUT.png")]
    pub picture: Option<PathBuf>,
    /// Threads that sweep bands of cells in parallel (the plan is the same bits for any count).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u16).range(1..))]
    pub threads: u16,
}

/// `--p0` of `preset paper`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Prior {
    /// p0 = 1 everywhere.
    Uniform,
    /// Three Gaussian bumps, no floor.
    Bumps,
    /// 1 + the three bumps.
    Sum,
}

impl From<Prior> for dao_core::preset::Prior {
    fn from(p: Prior) -> Self {
        match p {
            Prior::Uniform => Self::Uniform,
            Prior::Bumps => Self::Bumps,
            Prior::Sum => Self::Sum,
        }
    }
}

/// `--precision`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum PrecisionArg {
    /// Single precision (as on the vehicles).
    F32,
    /// Double precision.
    F64,
}

impl From<PrecisionArg> for Precision {
    fn from(p: PrecisionArg) -> Self {
        match p {
            PrecisionArg::F32 => Precision::F32,
            PrecisionArg::F64 => Precision::F64,
        }
    }
}

/// A finite number `> 0`.
fn positive_number(s: &str) -> Result<f64, String> {
    let v: f64 = s.trim().parse().map_err(|_| format!("`{s}` is not a number"))?;
    if v.is_finite() && v > 0.0 { Ok(v) } else { Err(format!("must be a finite number > 0, got {s}")) }
}

#[cfg(test)]
mod tests {
    use super::*;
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

//! `dao-host preset paper|fleet|mission|targeting`: ready-made scenarios, validated through the bytes a vehicle
//! would receive, written as JSON or postcard.

use std::path::{Path, PathBuf};

use clap::{Args, Subcommand, ValueEnum};

use crate::cli::positive_number;
use dao_engine::error::{Error, InFile, Result};
use dao_engine::format::ensemble;
use dao_engine::format::geography::{GeographySpec, ProjectionSpec};
use dao_engine::format::io::{Destination, Format};
use dao_engine::format::scenario::{self, HostScenario};
use dao_engine::preset::{self, FleetOptions, MissionOptions, PaperOptions, TargetingOptions};

/// The ready-made scenarios.
#[derive(Debug, Subcommand)]
pub enum Preset {
    /// The paper's example with the values of docs/math.md section 13: G x G points over
    /// [0,100]^2, two point-mass vehicles from (0, 0), cameras, the arc initial controls.
    Paper(PaperArgs),
    /// A mixed fleet over [0,100]^2: two camera drones returning to base, a probe boat
    /// measuring every 3 steps, four buoys on the east edge measuring every 5 steps, process
    /// noise, penalties (see dao_host::preset::fleet).
    Fleet(FleetArgs),
    /// The paper's field and fleet sized for `dao-host mission`: 51 x 51 points over
    /// [0,100]^2, K = F = 50, bumps prior, cameras beta 0.1. `dao-host mission` flies it for
    /// T = 4 K = 200 steps, replanning every M = K / 5 = 10, with no current unless given
    /// (docs/mission-report.md uses --current 0.15,0.1). --growing adds logistic growth.
    Mission(MissionPresetArgs),
    /// A field that moves, for the ensemble planner: 41 x 41 points over [0,100]^2, a current
    /// along +x (0.625 per step), a target box at the east edge, K = 60, F = K + 80, a built-in
    /// ensemble of 32 members localised by the default rule, two vehicles with short-range
    /// probes starting in the middle (JSON only: the ensemble member is host only).
    Targeting(TargetingArgs),
}

/// Arguments of `preset targeting`.
#[derive(Debug, Args)]
pub struct TargetingArgs {
    /// Grid points per side (>= 2; spacing 100 / (G - 1)).
    #[arg(long, default_value_t = 41, value_parser = clap::value_parser!(u32).range(2..))]
    pub grid: u32,
    /// Planned steps K (>= 1); the forecast time is F = K + 80.
    #[arg(long, default_value_t = 60, value_parser = clap::value_parser!(u32).range(1..))]
    pub steps: u32,
    /// Ensemble members (>= 2).
    #[arg(long, default_value_t = 32, value_parser = clap::value_parser!(u32).range(2..))]
    pub members: u32,
    #[command(flatten)]
    pub place: PlaceArgs,
    /// Output file (JSON) [default: stdout].
    #[arg(short, long, value_name = "FILE")]
    pub output: Option<PathBuf>,
}

/// Arguments of `preset mission`.
#[derive(Debug, Args)]
pub struct MissionPresetArgs {
    /// A logistically growing field (gamma 0.01, kappa 3, estimate 1.5 + 1.5 at the centre;
    /// p0 a tenth of the paper's bumps so the field stays positive, t = 10).
    #[arg(long)]
    pub growing: bool,
    /// Grid points per side (>= 2; spacing 100 / (G - 1)).
    #[arg(long, default_value_t = 51, value_parser = clap::value_parser!(u32).range(2..))]
    pub grid: u32,
    /// The planning horizon K = F (>= 1).
    #[arg(long, default_value_t = 50, value_parser = clap::value_parser!(u32).range(1..))]
    pub steps: u32,
    #[command(flatten)]
    pub place: PlaceArgs,
    /// Output file: postcard if it ends in .dao, JSON otherwise [default: JSON on stdout].
    #[arg(short, long, value_name = "FILE")]
    pub output: Option<PathBuf>,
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
    #[command(flatten)]
    pub place: PlaceArgs,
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
    /// Write a, w, p0 and t as explicit per-cell arrays (the values the preset gives each
    /// cell in f64: the same problem, 32 bytes per cell more).
    #[arg(long)]
    pub explicit: bool,
    #[command(flatten)]
    pub place: PlaceArgs,
    /// Output file: postcard if it ends in .dao, JSON otherwise [default: JSON on stdout].
    #[arg(short, long, value_name = "FILE")]
    pub output: Option<PathBuf>,
}

/// `--geography` of every preset.
#[derive(Debug, Args)]
pub struct PlaceArgs {
    /// Place the grid over Monterey Bay (a 20 km square, 200 m per length unit, one minute per
    /// step; dao_engine::preset::monterey_bay) with this projection, for `dao-host export`
    /// (JSON only: the geography member is host only).
    #[arg(long, value_enum, value_name = "PROJECTION")]
    pub geography: Option<Projection>,
}

/// The projections `--geography` offers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Projection {
    /// A local tangent plane (azimuthal equidistant about the origin).
    Local,
    /// UTM, the origin's zone (10 N).
    Utm,
}

impl PlaceArgs {
    /// The geography member asked for, refused for a postcard `output`.
    fn geography(&self, source: &str, output: Option<&Path>) -> Result<Option<GeographySpec>> {
        let Some(p) = self.geography else { return Ok(None) };
        if output.map(Format::of_path) == Some(Format::Postcard) {
            let why = "--geography adds a host-only member, which postcard scenarios do not carry: write JSON";
            return Err(Error::input(source, why));
        }
        let projection = match p {
            Projection::Local => ProjectionSpec::Local,
            Projection::Utm => ProjectionSpec::Utm { zone: None, south: None },
        };
        Ok(Some(preset::monterey_bay(projection)))
    }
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

/// Runs `dao-host preset`.
pub fn run(preset: &Preset) -> Result<()> {
    match preset {
        Preset::Paper(args) => paper(args),
        Preset::Fleet(args) => fleet(args),
        Preset::Mission(args) => mission(args),
        Preset::Targeting(args) => targeting(args),
    }
}

/// `preset paper`: builds, validates through the bytes, writes JSON or postcard.
fn paper(args: &PaperArgs) -> Result<()> {
    let options = PaperOptions { prior: args.p0.into(), beta: args.beta, grid: args.grid, steps: args.steps };
    let source = "preset paper";
    let s = preset::paper(&options).in_file(source)?;
    let s = if args.explicit { preset::explicit(&s).in_file(source)? } else { s };
    write_preset(&s, source, args.output.as_deref(), &args.place)
}

/// `preset fleet`: builds, validates through the bytes, writes JSON or postcard.
fn fleet(args: &FleetArgs) -> Result<()> {
    let source = "preset fleet";
    let s = preset::fleet(&FleetOptions { grid: args.grid, steps: args.steps }).in_file(source)?;
    write_preset(&s, source, args.output.as_deref(), &args.place)
}

/// `preset mission`: builds, validates through the bytes, writes JSON or postcard.
fn mission(args: &MissionPresetArgs) -> Result<()> {
    let source = "preset mission";
    let options = MissionOptions { growing: args.growing, grid: args.grid, steps: args.steps };
    let s = preset::mission(&options).in_file(source)?;
    write_preset(&s, source, args.output.as_deref(), &args.place)
}

/// `preset targeting`: builds, validates through the bytes, writes JSON with the ensemble.
fn targeting(args: &TargetingArgs) -> Result<()> {
    let source = "preset targeting";
    let output = args.output.as_deref();
    if output.map(Format::of_path) == Some(Format::Postcard) {
        return Err(Error::input(
            source,
            "the targeting preset has a host-only ensemble member, which postcard scenarios do not carry: write JSON",
        ));
    }
    let geography = args.place.geography(source, output)?;
    let options = TargetingOptions { grid: args.grid, steps: args.steps, members: args.members as usize };
    let (s, e) = preset::targeting(&options).in_file(source)?;
    scenario::encode_checked(&s, source)?;
    let text = ensemble::to_json(&s, Some(&e), geography.as_ref())?;
    ensemble::from_json(&text).in_file(source)?;
    Destination::of(output).write(text.as_bytes())
}

/// Validates a preset through the bytes and writes it as postcard (`.dao`) or JSON (with the
/// geography `place` asks for).
fn write_preset(s: &HostScenario, source: &str, output: Option<&Path>, place: &PlaceArgs) -> Result<()> {
    let geography = place.geography(source, output)?;
    let bytes = scenario::encode_checked(s, source)?;
    let out = Destination::of(output);
    match output.map(Format::of_path) {
        Some(Format::Postcard) => out.write(&bytes),
        _ => out.write(ensemble::to_json(s, None, geography.as_ref())?.as_bytes()),
    }
}

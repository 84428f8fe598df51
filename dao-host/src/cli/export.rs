//! `dao-host export SCENARIO PLAN`: a plan as the files a ground station or an autopilot
//! loads (QGroundControl `.plan`, MAVLink `QGC WPL 110` waypoints, GeoJSON), placed on the
//! Earth by the scenario's `geography` member ([`dao_engine::export`] says what each file
//! holds and how waypoints are thinned).

use std::path::PathBuf;

use clap::Args;

use dao_engine::error::{InFile, Result};
use dao_engine::export::{self, Format, Thinning};
use dao_engine::format::io;
use dao_engine::format::{controls_file, ensemble};

/// Arguments of `export`.
#[derive(Debug, Args)]
pub struct ExportArgs {
    /// The scenario, JSON with a `geography` member.
    #[arg(value_name = "SCENARIO")]
    pub scenario: PathBuf,
    /// The plan (`dao-host plan`'s JSON) or a controls file.
    #[arg(value_name = "PLAN")]
    pub plan: PathBuf,
    /// The formats and the waypoint thinning.
    #[command(flatten)]
    pub flags: ExportFlags,
    /// The output directory (created if needed; the files are moved into place together).
    #[arg(short, long, value_name = "DIR")]
    pub out: PathBuf,
}

/// The formats and the waypoint thinning of an export (`export`, and each replan of `replay`).
#[derive(Debug, Args)]
pub struct ExportFlags {
    /// The formats to write (repeat or separate with commas) [default: all three].
    #[arg(long, value_enum, value_delimiter = ',')]
    pub format: Vec<Format>,
    /// Keep every Nth step as a waypoint (and the last) instead of thinning by --tolerance.
    #[arg(long, value_name = "N", conflicts_with = "tolerance")]
    pub every: Option<usize>,
    /// Keep as few waypoints as hold the flown path within this many metres of the plan, in
    /// time (constant speed between waypoints).
    #[arg(long, value_name = "METRES", default_value_t = 1.0, allow_negative_numbers = true)]
    pub tolerance: f64,
}

impl ExportFlags {
    /// The thinning rule asked for.
    ///
    /// # Errors
    ///
    /// An input error naming `--every` or `--tolerance` for a value out of range.
    pub fn rule(&self) -> Result<Thinning> {
        match self.every {
            Some(n) => Thinning::Every(n).check("--every"),
            None => Thinning::Tolerance(self.tolerance).check("--tolerance"),
        }
    }

    /// The formats asked for, all three by default.
    pub fn formats(&self) -> Vec<Format> {
        if self.format.is_empty() { Format::ALL.to_vec() } else { self.format.clone() }
    }
}

/// Runs `dao-host export`.
pub fn run(args: &ExportArgs) -> Result<()> {
    let (rule, formats) = (args.flags.rule()?, args.flags.formats());
    let file = ensemble::read(&args.scenario)?;
    let source = args.scenario.display().to_string();
    let text = io::read_text(&args.plan)?;
    let controls = controls_file::from_json(&text).in_file(args.plan.display())?.controls;
    let plan_source = args.plan.display().to_string();
    let files = export::files(&file, &controls, &formats, rule, (&source, &plan_source))?;
    for path in export::write(&args.out, &files)? {
        println!("wrote {}", path.display());
    }
    Ok(())
}

//! `dao-host eval`: `J`, its parts and the gradient at the scenario's initial controls or at
//! those of a controls file, as a summary or as JSON.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use clap::Args;
use dao_core::Real;

use crate::engine::capacity::HostControls;
use crate::engine::session::{Evaluation, Precision, Session};
use crate::error::{InFile, Result};
use crate::format::{controls_file, io, json_text, scenario};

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
    #[arg(long, value_enum, default_value_t = Precision::F64)]
    pub precision: Precision,
    /// Print one JSON object {precision, cost, trace_term, effort_term, gradient} instead of a
    /// summary.
    #[arg(long)]
    pub json: bool,
    /// Threads that sweep bands of cells in parallel (the result is the same bits for any
    /// count).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u16).range(1..))]
    pub threads: u16,
}

/// Runs `dao-host eval`: J and the gradient at the initial or the given controls.
pub fn run(args: &EvalArgs) -> Result<()> {
    let bytes = scenario::read_bytes(&args.scenario)?;
    let e = match args.precision {
        Precision::F32 => evaluate::<f32>(&bytes, &args.scenario, args.controls.as_deref(), args.threads)?,
        Precision::F64 => evaluate::<f64>(&bytes, &args.scenario, args.controls.as_deref(), args.threads)?,
    };
    let text = if args.json { json_text::to_text(&e)? } else { summary(&e, &args.scenario) };
    io::write_stdout(text.as_bytes())
}

/// Loads `bytes` in precision `T` and evaluates at the initial controls or those of the file
/// `controls`.
fn evaluate<T: Real>(bytes: &[u8], scenario: &Path, controls: Option<&Path>, threads: u16) -> Result<Evaluation> {
    let mut ev = Session::<T>::load(bytes).in_file(scenario.display())?;
    ev.set_threads(usize::from(threads));
    let (u, source) = controls_at(&ev, scenario, controls)?;
    ev.evaluation(&u).in_file(source)
}

/// The controls to evaluate at (the scenario's, or the file's) and the file they came from.
pub fn controls_at<T: Real>(
    ev: &Session<'_, T>,
    scenario: &Path,
    controls: Option<&Path>,
) -> Result<(Box<HostControls<T>>, String)> {
    match controls {
        None => Ok((Box::new(ev.initial().clone()), scenario.display().to_string())),
        Some(path) => {
            let table = controls_file::read(path, ev.shape())?;
            let label = path.display().to_string();
            Ok((ev.controls_of(&table).in_file(&label)?, label))
        }
    }
}

/// The human summary of `eval`.
fn summary(e: &Evaluation, scenario: &Path) -> String {
    let mut out = String::new();
    let steps = e.gradient.first().map_or(0, Vec::len);
    let _ = writeln!(out, "{}: {} vehicles, {} steps, {}", scenario.display(), e.gradient.len(), steps, e.precision);
    let _ = writeln!(out, "J           = {:.10e}", e.cost);
    let _ = writeln!(out, "trace term  = {:.10e}", e.trace_term);
    let _ = writeln!(out, "effort term = {:.10e}", e.effort_term);
    let _ = writeln!(out, "gradient: norm {:.6e}, largest component {:.6e}", e.gradient_norm(), e.gradient_max());
    out
}

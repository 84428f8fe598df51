//! `dao-host eval`: `J`, its parts and the gradient at the scenario's initial controls or at
//! those of a controls file, as a summary or as JSON; over the ensemble
//! ([`dao_engine::ensemble::evaluate`]) when the scenario has an `ensemble` member.

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use clap::Args;
use dao_core::Real;

use dao_engine::capacity::HostControls;
use dao_engine::error::{InFile, Result};
use dao_engine::format::{controls_file, ensemble, io, json_text};
use dao_engine::session::{Evaluation, Precision, Session};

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
    /// Print one JSON object {precision, lanes, cost, trace_term, effort_term, gradient}
    /// instead of a summary.
    #[arg(long)]
    pub json: bool,
    /// Threads that sweep bands of cells in parallel (the result is the same bits for any
    /// count).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u16).range(1..=256))]
    pub threads: u16,
    /// Print on stderr the wall time of each stage: read, load (decode, validate, storage),
    /// controls, evaluate (J and the gradient), output.
    #[arg(long)]
    pub timings: bool,
    /// Sweep lanes B: 1, 2, 4 or 8 (the bits of J depend on it; a vehicle's B reproduces its
    /// numbers).
    #[arg(long, default_value_t = dao_engine::capacity::LANES)]
    pub lanes: usize,
    /// Share the bands of cells between the ranks of an MPI job (`mpirun -n R dao-host eval
    /// ... --mpi`); rank 0 reads the scenario and prints; the result is the same bits for any
    /// rank count (diagonal scenarios).
    #[cfg(feature = "mpi")]
    #[arg(long)]
    pub mpi: bool,
}

/// Runs `dao-host eval`: J and the gradient at the initial or the given controls.
pub fn run(args: &EvalArgs) -> Result<()> {
    let mut stages = Stages::start();
    let file = ensemble::read(&args.scenario)?;
    stages.done("read");
    let bytes = &file.bytes;
    let e = match (&file.ensemble, args.precision) {
        (Some(_), _) if args.lanes != dao_engine::capacity::LANES => {
            let why = format!("an ensemble scenario is evaluated with {} lanes only", dao_engine::capacity::LANES);
            return Err(dao_engine::error::Error::input(args.scenario.display().to_string(), why));
        }
        (Some(spec), precision) => {
            let (source, grid) = (args.scenario.display().to_string(), &file.scenario.grid);
            let (controls, threads) = (args.controls.as_deref(), usize::from(args.threads));
            let e = match precision {
                Precision::F32 => dao_engine::ensemble::evaluate::<f32>(bytes, grid, spec, &source, controls, threads)?,
                Precision::F64 => dao_engine::ensemble::evaluate::<f64>(bytes, grid, spec, &source, controls, threads)?,
            };
            stages.done("ensemble and evaluate");
            e
        }
        (None, Precision::F32) => evaluate::<f32>(bytes, args, &mut stages)?,
        (None, Precision::F64) => evaluate::<f64>(bytes, args, &mut stages)?,
    };
    let text = if args.json { json_text::to_text(&e)? } else { summary(&e, &args.scenario) };
    io::write_stdout(text.as_bytes())?;
    stages.done("output");
    if args.timings {
        // Diagnostics only: a closed stderr does not fail the command.
        let _ = std::io::stderr().write_all(stages.report().as_bytes());
    }
    Ok(())
}

/// Loads `bytes` in precision `T` and evaluates at the initial controls or those of the file
/// `args.controls`, timing the stages into `stages`.
fn evaluate<T: Real>(bytes: &[u8], args: &EvalArgs, stages: &mut Stages) -> Result<Evaluation> {
    let mut ev = Session::<T>::load(bytes).in_file(args.scenario.display())?;
    ev.set_threads(usize::from(args.threads));
    ev.set_lanes(args.lanes, "--lanes")?;
    stages.done("load");
    let (u, source) = controls_at(&ev, &args.scenario, args.controls.as_deref())?;
    stages.done("controls");
    let e = ev.evaluation(&u).in_file(source)?;
    stages.done("evaluate");
    Ok(e)
}

/// The wall time of each finished stage of `eval` (`--timings`).
pub(crate) struct Stages {
    /// When the current stage began.
    began: Instant,
    /// Each finished stage's name and duration, in order.
    done: Vec<(&'static str, Duration)>,
}

impl Stages {
    /// Starts timing the first stage now.
    pub(crate) fn start() -> Self {
        Self { began: Instant::now(), done: Vec::new() }
    }

    /// Ends the current stage, naming it `name`, and starts the next.
    pub(crate) fn done(&mut self, name: &'static str) {
        let now = Instant::now();
        self.done.push((name, now - self.began));
        self.began = now;
    }

    /// One line, `timings (ms): read 0.012, load 0.210, ..., total 12.345`.
    pub(crate) fn report(&self) -> String {
        let ms = |d: Duration| d.as_secs_f64() * 1e3;
        let mut out = String::from("timings (ms):");
        for (name, d) in &self.done {
            let _ = write!(out, " {name} {:.3},", ms(*d));
        }
        let total: Duration = self.done.iter().map(|(_, d)| *d).sum();
        let _ = writeln!(out, " total {:.3}", ms(total));
        out
    }
}

/// The controls to evaluate at (the scenario's, or the file's) and the file they came from.
pub fn controls_at<T: Real>(
    ev: &Session<'_, T>,
    scenario: &Path,
    controls: Option<&Path>,
) -> Result<(Box<HostControls<T>>, String)> {
    match controls {
        None => Ok((ev.initial_copy().in_file(scenario.display())?, scenario.display().to_string())),
        Some(path) => {
            let table = controls_file::read(path, ev.shape())?;
            let label = path.display().to_string();
            Ok((ev.controls_of(&table).in_file(&label)?, label))
        }
    }
}

/// The human summary of `eval`.
pub(crate) fn summary(e: &Evaluation, scenario: &Path) -> String {
    let mut out = String::new();
    let steps = e.gradient.first().map_or(0, Vec::len);
    let (vehicles, precision, lanes) = (e.gradient.len(), e.precision, e.lanes);
    let _ = writeln!(out, "{}: {vehicles} vehicles, {steps} steps, {precision}, lanes B = {lanes}", scenario.display());
    let _ = writeln!(out, "J           = {:.10e}", e.cost);
    let _ = writeln!(out, "trace term  = {:.10e}", e.trace_term);
    let _ = writeln!(out, "effort term = {:.10e}", e.effort_term);
    let _ = writeln!(out, "gradient: norm {:.6e}, largest component {:.6e}", e.gradient_norm(), e.gradient_max());
    out
}

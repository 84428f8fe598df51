//! `dao-host plan`: the on-board planner run on the host ([`dao_engine::plan`]); writes the
//! plan file ([`dao_engine::format::plan_file`]) and a summary.
//!
//! With `--picture OUT.png`, [`picture`] also draws the plan as the `paper` command draws a
//! case ([`crate::plot::case_figure`]): the initial and optimised waypoints over `p0`, fixed
//! sensors as triangles, and the forecast variance of the plan; into `OUT.png` and `OUT.svg`.
//!
//! A JSON scenario with an `ensemble` member ([`dao_engine::format::ensemble`]) is planned over the
//! ensemble ([`dao_engine::ensemble`]); its picture ([`ensemble_picture`]) shows the
//! ensemble spread, the sensitivity at the initial controls and the forecast variance of the
//! plan, with the target region.

use std::path::{Path, PathBuf};

use clap::Args;
use dao_core::scenario::{DynamicsSpec, ScheduleSpec, SensorSpec};

use crate::cli::positive_number;
use crate::plot;
use crate::progress::Bar;
use dao_engine::capacity::{LANES, PLAN_PAIRS};
use dao_engine::ensemble::EnsembleRun;
use dao_engine::error::{Error, InFile, Result};
use dao_engine::format::ensemble::{self, EnsembleSpec};
use dao_engine::format::io::{self, Destination};
use dao_engine::format::json_text;
use dao_engine::format::scenario::{self, HostScenario};
use dao_engine::plan::{PlanOptions, Planned, plan_with};
use dao_engine::session::Precision;

/// Arguments of `plan`.
#[derive(Debug, Args)]
pub struct PlanArgs {
    /// The scenario (.dao: postcard, otherwise JSON).
    #[arg(value_name = "SCENARIO")]
    pub scenario: PathBuf,
    /// The arithmetic (f32 is what a vehicle runs).
    #[arg(long, value_enum, default_value_t = Precision::F32)]
    pub precision: Precision,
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
    /// triangles, and the forecast variance; for an ensemble scenario the ensemble spread, the
    /// sensitivity at the initial controls and the forecast variance, with the target box)
    /// into this PNG and the SVG beside it; needs a square grid with origin (0, 0).
    #[arg(long, value_name = "OUT.png")]
    pub picture: Option<PathBuf>,
    /// Threads that sweep bands of cells in parallel (the plan is the same bits for any count).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u16).range(1..=256))]
    pub threads: u16,
    /// Sweep lanes B: 1, 2, 4 or 8. With the precision and --pairs, what a plan's bits depend on
    /// besides the scenario: set them to a vehicle's B and M to reproduce its plan bit for bit.
    #[arg(long, default_value_t = LANES)]
    pub lanes: usize,
    /// L-BFGS pairs kept, 1 to 20 (see --lanes).
    #[arg(long, default_value_t = PLAN_PAIRS)]
    pub pairs: usize,
    /// Share the bands of cells between the ranks of an MPI job (`mpirun -n R dao-host plan
    /// ... --mpi`); rank 0 reads the scenario and writes the outputs; the plan is the same bits
    /// for any rank count.
    #[cfg(feature = "mpi")]
    #[arg(long)]
    pub mpi: bool,
}

/// Draws the plan `run` of `scenario` (named `source` in the title) into `OUT.png` and
/// `OUT.svg`, where `OUT` is `path` without a `.png` or `.svg` extension; returns the paths.
/// Fails unless the grid is square with origin `(0, 0)`.
pub fn picture(path: &Path, scenario: &HostScenario, run: &Planned, source: &str) -> Result<Vec<PathBuf>> {
    let side = drawable_side(scenario, source)?;
    let g = &scenario.grid;
    let stem = stem_of(path);
    let names: Vec<String> = scenario.vehicles.iter().enumerate().map(|(i, v)| vehicle_name(i, v)).collect();
    let fixed: Vec<[f64; 2]> = scenario.fixed_sensors.iter().map(|f| f.position).collect();
    let p = &run.plan;
    let name = Path::new(source).file_name().map_or_else(|| source.into(), |n| n.to_string_lossy().into_owned());
    let change = if run.initial_cost != 0.0 { 100.0 * (p.cost - run.initial_cost) / run.initial_cost } else { 0.0 };
    let figure = plot::CaseFigure {
        title: format!(
            "{name} · {} vehicles, {} fixed sensors · {}x{} grid, K = {}, F = {} · J: {:.5e} → {:.5e} ({change:+.1}%)",
            scenario.vehicles.len(),
            fixed.len(),
            g.nx,
            g.ny,
            scenario.horizon.steps,
            scenario.horizon.forecast,
            run.initial_cost,
            p.cost,
        ),
        grid: g.nx as usize,
        side,
        p0: &run.p0,
        forecast: &run.forecast,
        initial: &run.initial_waypoints,
        optimised: &p.waypoints,
        forecast_note: format!("{}, {} after {} iterations", run.precision.name(), p.status, p.iterations),
        ring_every: (scenario.horizon.steps as usize / 6).max(1),
        fixed: &fixed,
        names: &names,
    };
    plot::case_figure(&stem, &figure)
}

/// The stem of a picture path: `path` without a `.png` or `.svg` extension.
fn stem_of(path: &Path) -> PathBuf {
    match path.extension().and_then(|e| e.to_str()) {
        Some("png" | "svg") => path.with_extension(""),
        _ => path.to_path_buf(),
    }
}

/// Checks, before anything is planned or written, that the picture `path` can be drawn: the
/// grid of `scenario` ([`drawable_side`]) and the folder it goes into (an existing directory).
fn check_picture(path: &Path, scenario: &HostScenario, source: &str) -> Result<()> {
    drawable_side(scenario, source)?;
    let folder = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    if !folder.is_dir() {
        let why = format!("{}: the folder does not exist (or is not a directory)", folder.display());
        return Err(Error::input("--picture", why));
    }
    Ok(())
}

/// Checks that `scenario`'s grid can be drawn (square, origin `(0, 0)`); returns the side of
/// the domain (length units).
fn drawable_side(scenario: &HostScenario, source: &str) -> Result<f64> {
    let g = &scenario.grid;
    if g.nx != g.ny || g.spacing[0] != g.spacing[1] || g.origin != [0.0, 0.0] {
        return Err(Error::input(source, "--picture needs a square grid (nx = ny, equal spacing) with origin (0, 0)"));
    }
    Ok(g.spacing[0] * f64::from(g.nx.max(2) - 1))
}

/// Draws the ensemble plan `e` of `scenario` (ensemble `spec`, named `source` in the title)
/// into `OUT.png` and `OUT.svg` ([`plot::ensemble::ensemble_figure`]); returns the paths.
/// Fails unless the grid is square with origin `(0, 0)`.
pub fn ensemble_picture(
    path: &Path,
    scenario: &HostScenario,
    spec: &EnsembleSpec,
    e: &EnsembleRun,
    source: &str,
) -> Result<Vec<PathBuf>> {
    let side = drawable_side(scenario, source)?;
    let g = &scenario.grid;
    let grid = g.nx as usize;
    let t = target_weights(scenario, source)?;
    let run = &e.run;
    let p = &run.plan;
    let name = Path::new(source).file_name().map_or_else(|| source.into(), |n| n.to_string_lossy().into_owned());
    let change = if run.initial_cost != 0.0 { 100.0 * (p.cost - run.initial_cost) / run.initial_cost } else { 0.0 };
    let (kind, current) = match spec {
        EnsembleSpec::Builtin(b) => (format!("built-in ensemble, {} members", b.members), Some(b.current)),
        EnsembleSpec::File(_) => (format!("file ensemble, {} members", e.members), None),
    };
    let figure = plot::ensemble::EnsembleFigure {
        title: format!(
            "{name} · {kind} · {} vehicles · {}x{} grid, K = {}, F = {} · J: {:.5e} → {:.5e} ({change:+.1}%)",
            scenario.vehicles.len(),
            g.nx,
            g.ny,
            scenario.horizon.steps,
            scenario.horizon.forecast,
            run.initial_cost,
            p.cost,
        ),
        grid,
        side,
        spread: &run.p0,
        spread_of: e.spread_of,
        sensitivity: &e.sensitivity,
        forecast: &run.forecast,
        initial: &run.initial_waypoints,
        planned: &p.waypoints,
        target: plot::ensemble::target_box(&t, grid, side),
        note: format!("{}, {} after {} iterations", run.precision.name(), p.status, p.iterations),
        current,
    };
    plot::ensemble::ensemble_figure(&stem_of(path), &figure)
}

/// The target weights `t` per cell of `scenario`, as the loaded problem has them.
fn target_weights(scenario: &HostScenario, source: &str) -> Result<Vec<f64>> {
    let bytes = scenario::to_postcard(scenario)?;
    let mut initial = Box::new(dao_engine::capacity::HostControls::<f64>::empty());
    let loaded = dao_core::scenario::load::<f64, dao_engine::capacity::Grown>(&bytes, &mut initial).in_file(source)?;
    let (grid, field) = (loaded.problem.grid(), loaded.problem.field());
    (0..grid.cells()).map(|j| field.t.at(j, grid.position(j))).collect::<dao_core::Result<Vec<f64>>>().in_file(source)
}

/// The legend name of vehicle `i`: number, dynamics, sensor and schedule.
fn vehicle_name<A>(i: usize, v: &dao_core::scenario::VehicleSpec<A>) -> String {
    let dynamics = match v.dynamics {
        DynamicsSpec::PointMass { .. } => "point mass",
        DynamicsSpec::Linear { .. } => "linear",
        DynamicsSpec::Unicycle { .. } => "unicycle",
    };
    let sensor = match v.sensor {
        SensorSpec::Camera { beta, .. } => format!("camera β {beta}"),
        SensorSpec::Probe { sigma, .. } => format!("probe σ {sigma}"),
    };
    let schedule = match &v.schedule {
        ScheduleSpec::Every { period: 1, .. } => String::new(),
        ScheduleSpec::Every { period, .. } => format!(", every {period} steps"),
        ScheduleSpec::Steps(list) => format!(", {} steps", list.len()),
    };
    format!("{}: {dynamics}, {sensor}{schedule}", i + 1)
}

/// The short summary `plan` prints.
pub fn summary(run: &Planned, source: &str) -> String {
    let p = &run.plan;
    let change = if run.initial_cost != 0.0 { 100.0 * (p.cost - run.initial_cost) / run.initial_cost } else { 0.0 };
    format!(
        "{source}: {} plan (lanes B = {}, L-BFGS pairs M = {}), {}: J {:.8e} -> {:.8e} ({change:+.2}%), trace term {:.8e}, effort term {:.8e}, {} iterations, {} evaluations\n",
        run.precision.name(),
        p.lanes,
        p.pairs,
        p.status,
        run.initial_cost,
        p.cost,
        p.trace_term,
        p.effort_term,
        p.iterations,
        p.evaluations
    )
}

/// Runs `dao-host plan`: over the ensemble when the scenario has one, otherwise the diagonal
/// field as a vehicle plans it.
pub fn run(args: &PlanArgs) -> Result<()> {
    let file = ensemble::read(&args.scenario)?;
    let source = args.scenario.display().to_string();
    if let Some(path) = &args.picture {
        check_picture(path, &file.scenario, &source)?;
    }
    let limit = args.time_limit.map(|s| dao_engine::plan::time_limit(s, "--time-limit")).transpose()?;
    let threads = usize::from(args.threads);
    let bytes = &file.bytes;
    let mut ensemble_run = None;
    let bar = Bar::new(true, "iteration");
    let options =
        PlanOptions { max_iters: args.max_iters, time_limit: limit, threads, lanes: args.lanes, pairs: args.pairs };
    let run = match (&file.ensemble, args.precision) {
        (Some(_), _) if (args.lanes, args.pairs) != (LANES, PLAN_PAIRS) => {
            let why = format!("an ensemble scenario is planned with {LANES} lanes and {PLAN_PAIRS} pairs only");
            return Err(Error::input(&source, why));
        }
        (Some(spec), precision) => {
            let grid = &file.scenario.grid;
            let limits = (args.max_iters, limit);
            let e = match precision {
                Precision::F32 => dao_engine::ensemble::plan::<f32>(bytes, grid, spec, &source, limits, threads, &bar)?,
                Precision::F64 => dao_engine::ensemble::plan::<f64>(bytes, grid, spec, &source, limits, threads, &bar)?,
            };
            let run = e.run.clone();
            ensemble_run = Some(e);
            run
        }
        (None, Precision::F32) => plan_with::<f32>(bytes, &source, &options, &bar)?,
        (None, Precision::F64) => plan_with::<f64>(bytes, &source, &options, &bar)?,
    };
    write(args, &file, &run, ensemble_run.as_ref(), "")
}

/// Writes the plan `run` of the scenario `file` (and its picture, over the ensemble when
/// `ensemble_run` is given) as `args` ask, and the summary, with `note` lines added to it.
pub(crate) fn write(
    args: &PlanArgs,
    file: &ensemble::HostFile,
    run: &Planned,
    ensemble_run: Option<&EnsembleRun>,
    note: &str,
) -> Result<()> {
    let source = args.scenario.display().to_string();
    let text = json_text::to_text(&run.plan)?;
    let out = Destination::of(args.output.as_deref());
    out.write(text.as_bytes())?;
    let mut summary = summary(run, &source);
    summary.push_str(note);
    if let Some(path) = &args.picture {
        let files = match (ensemble_run, &file.ensemble) {
            (Some(e), Some(spec)) => ensemble_picture(path, &file.scenario, spec, e, &source)?,
            _ => picture(path, &file.scenario, run, &source)?,
        };
        let shown: Vec<String> = files.iter().map(|f| f.display().to_string()).collect();
        summary.push_str(&format!("picture: {}\n", shown.join(", ")));
    }
    if args.output.is_some() {
        io::write_stdout(summary.as_bytes())
    } else {
        use std::io::Write;
        let _ = std::io::stderr().write_all(summary.as_bytes());
        Ok(())
    }
}

//! The `plan` command: the on-board planner run on the host, and the plan file it writes.
//!
//! The scenario is loaded exactly as a vehicle loads it, then [`dao_core::plan::Planner`]
//! (the paper's algorithm: L-BFGS by default, inside the actuator limits) improves the initial
//! controls with the scenario's optimiser settings, optionally capped by `--max-iters` and
//! stopped by `--time-limit`. An indicatif progress bar on stderr shows the iteration, `J` and
//! the projected-gradient norm (hidden when stderr is not a terminal).
//!
//! The plan file ([`PlanFile`]) is JSON:
//!
//! ```json
//! {"controls": [[[ux, uy] per step] per vehicle], "waypoints": [[[x, y] per step 0..=K] per vehicle],
//!  "cost": J, "trace_term": ..., "effort_term": ..., "status": "converged_gradient",
//!  "iterations": 41, "evaluations": 47, "history": [J_0, J_1, ...]}
//! ```
//!
//! Its `controls` member has the controls-file shape, so `dao-host eval SCENARIO --controls
//! PLAN.json` evaluates the plan again.
//!
//! With `--picture OUT.png`, [`picture`] also draws the plan as the `paper` command draws a
//! case ([`crate::plot::case_figure`]): the initial and optimised waypoints over `p0`, fixed
//! sensors as triangles, and the forecast variance of the plan; into `OUT.png` and `OUT.svg`.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use dao_core::Real;
use dao_core::optimize::{Progress, Settings, Status};
use dao_core::plan::Search;
use dao_core::scenario::{DynamicsSpec, OptimizerSpec, ScheduleSpec, SensorSpec};
use dao_core::sweep::Maps;
use indicatif::{ProgressBar, ProgressStyle};
use serde::Serialize;

use crate::capacity::{CELLS, HostControls, HostEngine, PLAN_HISTORY, PLAN_PAIRS, STEPS, VEHICLES};
use crate::cli::PlanArgs;
use crate::controls_file::{ControlShape, ControlTable};
use crate::error::{Error, InFile, Result};
use crate::evaluator::{Precision, waypoints};
use crate::io::{self, Destination};
use crate::json_text;
use crate::parallel::ParallelEvaluator;
use crate::plot;
use crate::scenario::{self, HostScenario};

/// The planner's search with the host capacities.
pub type HostSearch<T> = Search<T, VEHICLES, STEPS, PLAN_PAIRS>;

/// The plan file `dao-host plan` writes.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct PlanFile {
    /// The best controls found, `controls[i][k][c]` (the controls-file shape).
    pub controls: ControlTable,
    /// Every vehicle's position `(x, y)` at steps `0..=K` under those controls,
    /// `waypoints[i][k]` (length units).
    pub waypoints: Vec<Vec<[f64; 2]>>,
    /// `J` of the plan.
    pub cost: f64,
    /// `trace(T P_F)` of the plan.
    pub trace_term: f64,
    /// Control effort of the plan.
    pub effort_term: f64,
    /// How the run ended: `converged_gradient`, `converged_relative_decrease`,
    /// `iteration_limit`, `evaluation_limit`, `time_limit` or `line_search_failed`.
    pub status: String,
    /// Iterations (accepted steps).
    pub iterations: usize,
    /// Evaluations of `J` and its gradient, the start point included.
    pub evaluations: usize,
    /// `J` at the start and after every iteration (at most the first
    /// [`PLAN_HISTORY`] values).
    pub history: Vec<f64>,
}

/// What a run produced: the plan file and `J` at the initial controls.
#[derive(Debug, Clone, PartialEq)]
pub struct Run {
    /// The plan.
    pub plan: PlanFile,
    /// `J` at the scenario's initial controls.
    pub initial_cost: f64,
    /// The arithmetic used.
    pub precision: Precision,
    /// Every vehicle's waypoints `(x, y)` at steps `0..=K` under the initial controls.
    pub initial_waypoints: Vec<Vec<[f64; 2]>>,
    /// The prior variance `p0` per cell (`j = iy * nx + ix`).
    pub p0: Vec<f64>,
    /// The forecast variance `pF` per cell under the plan.
    pub forecast: Vec<f64>,
}

/// The planner settings a scenario's optimiser section asks for (`max_iterations` replaced by
/// `max_iters` if given).
pub fn settings<T: Real>(spec: &OptimizerSpec, max_iters: Option<u32>) -> Settings<T> {
    let mut s = spec.settings::<T>();
    if let Some(n) = max_iters {
        s.stopping.max_iterations = n as usize;
    }
    s
}

/// The plan file's name for a status: the core's name, except that a budget stop is the
/// `--time-limit` the host implements it with.
pub fn status_name(status: Status) -> &'static str {
    match status {
        Status::Budget => "time_limit",
        other => other.name(),
    }
}

/// Plans the validated postcard scenario `bytes` in precision `T`. `source` names the scenario
/// in errors; `progress` shows a progress bar on stderr.
pub fn plan<T: Real>(
    bytes: &[u8],
    source: &str,
    max_iters: Option<u32>,
    time_limit: Option<Duration>,
    threads: usize,
    progress: bool,
) -> Result<Run> {
    let mut initial = Box::new(HostControls::<T>::empty());
    let loaded = dao_core::scenario::load::<T, VEHICLES, CELLS, STEPS>(bytes, &mut initial).in_file(source)?;
    let settings = settings::<T>(&loaded.optimizer, max_iters);
    let shape = ControlShape::of(&loaded.problem);
    let bar = if progress { ProgressBar::new(settings.stopping.max_iterations as u64) } else { ProgressBar::hidden() };
    if let Ok(style) = ProgressStyle::with_template("{elapsed_precise} [{bar:30}] iteration {pos}/{len}  {msg}") {
        bar.set_style(style.progress_chars("=> "));
    }
    let mut observer = |p: &Progress<T>| {
        bar.set_position(p.iteration as u64);
        bar.set_message(format!(
            "J {:.8e}  |pg| {:.3e}  evaluations {}",
            p.value.as_f64(),
            p.pg_norm.as_f64(),
            p.evaluations
        ));
    };
    let start = Instant::now();
    let mut budget = || time_limit.is_some_and(|limit| start.elapsed() >= limit);
    let mut search = Box::new(HostSearch::<T>::new());
    let mut engine = HostEngine::<T>::new(threads);
    let mut evaluator = ParallelEvaluator { problem: &loaded.problem, parallel: &mut engine };
    let outcome = search
        .run::<_, PLAN_HISTORY, _, _>(&mut evaluator, &initial, &loaded.limits, &settings, &mut budget, &mut observer)
        .in_file(source);
    bar.finish_and_clear();
    let outcome = outcome?;
    let report = &outcome.report;
    let plan = PlanFile {
        controls: shape.table(search.best()),
        waypoints: waypoints(&loaded.problem, engine.workspace()),
        cost: outcome.cost.total.as_f64(),
        trace_term: outcome.cost.trace.as_f64(),
        effort_term: outcome.cost.effort.as_f64(),
        status: status_name(report.status).to_string(),
        iterations: report.iterations,
        evaluations: report.evaluations,
        history: report.history.iter().map(|v| v.as_f64()).collect(),
    };
    let precision = if T::NAME == "f32" { Precision::F32 } else { Precision::F64 };
    let problem = &loaded.problem;
    let (grid, field) = (problem.grid(), problem.field());
    let p0 = (0..grid.cells()).map(|j| field.p0.at(j, grid.position(j)).as_f64()).collect();
    let mut forecast = vec![T::ZERO; grid.cells()];
    engine
        .evaluate(problem, search.best(), None, Maps { forecast: Some(&mut forecast), sensitivity: None })
        .in_file(source)?;
    engine.evaluate(problem, &initial, None, Maps::default()).in_file(source)?;
    let initial_waypoints = waypoints(problem, engine.workspace());
    let forecast = forecast.iter().map(|v| v.as_f64()).collect();
    Ok(Run { plan, initial_cost: outcome.initial.total.as_f64(), precision, initial_waypoints, p0, forecast })
}

/// Draws the plan `run` of `scenario` (named `source` in the title) into `OUT.png` and
/// `OUT.svg`, where `OUT` is `path` without a `.png` or `.svg` extension; returns the paths.
/// Fails unless the grid is square with origin `(0, 0)`.
pub fn picture(path: &Path, scenario: &HostScenario, run: &Run, source: &str) -> Result<Vec<PathBuf>> {
    let g = &scenario.grid;
    if g.nx != g.ny || g.spacing[0] != g.spacing[1] || g.origin != [0.0, 0.0] {
        return Err(Error::input(source, "--picture needs a square grid (nx = ny, equal spacing) with origin (0, 0)"));
    }
    let side = g.spacing[0] * f64::from(g.nx.max(2) - 1);
    let stem = match path.extension().and_then(|e| e.to_str()) {
        Some("png" | "svg") => path.with_extension(""),
        _ => path.to_path_buf(),
    };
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
pub fn summary(run: &Run, source: &str) -> String {
    let p = &run.plan;
    let change = if run.initial_cost != 0.0 { 100.0 * (p.cost - run.initial_cost) / run.initial_cost } else { 0.0 };
    format!(
        "{source}: {} plan, {}: J {:.8e} -> {:.8e} ({change:+.2}%), trace term {:.8e}, effort term {:.8e}, {} iterations, {} evaluations\n",
        run.precision.name(),
        p.status,
        run.initial_cost,
        p.cost,
        p.trace_term,
        p.effort_term,
        p.iterations,
        p.evaluations
    )
}

/// Runs `dao-host plan`.
pub fn command(args: &PlanArgs) -> Result<()> {
    let bytes = scenario::read_bytes(&args.scenario)?;
    let source = args.scenario.display().to_string();
    let limit = args.time_limit.map(Duration::from_secs_f64);
    let run = match Precision::from(args.precision) {
        Precision::F32 => plan::<f32>(&bytes, &source, args.max_iters, limit, usize::from(args.threads), true)?,
        Precision::F64 => plan::<f64>(&bytes, &source, args.max_iters, limit, usize::from(args.threads), true)?,
    };
    let text = json_text::to_text(&run.plan)?;
    let out = Destination::of(args.output.as_deref());
    out.write(text.as_bytes())?;
    let mut summary = summary(&run, &source);
    if let Some(path) = &args.picture {
        let s = scenario::from_postcard(&bytes).in_file(&source)?;
        let files = picture(path, &s, &run, &source)?;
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

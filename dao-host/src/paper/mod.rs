//! The `paper` command: the paper's section V example planned, measured against the paper's
//! claims, drawn and written up.
//!
//! Six plans, one per prior `p0` (uniform, bumps, sum) and camera `beta` (0.1, 1), on the
//! paper preset of docs/math.md section 13 ([`dao_engine::preset::paper`], from the arc
//! controls). Each case is a scenario like any other: the preset with the optimiser section
//! set to the core's default [`Settings`] ([`case_scenario`]), encoded, loaded and planned by
//! the host's one search ([`dao_engine::plan::search`], L-BFGS with [`PAIRS`] pairs, the
//! scenario's limits: none) in `f64` on the host's threaded, AVX2-dispatched evaluation
//! ([`HostParallel`]). Its evaluations have the bits of the on-board evaluation with the same
//! lanes. A progress bar on stderr ([`crate::progress::Bar`]) shows the case, the iteration
//! and `J` (hidden when stderr is not a terminal; one line per finished case is printed
//! instead).
//!
//! [`run`] writes into the output directory, for every case `NAME` (for example
//! `bumps-beta0.1`):
//!
//! - `NAME.png`, `NAME.svg`: the initial and optimised waypoints over a heat map of `p0`, and
//!   the forecast variance `pF` of the optimised plan ([`crate::plot::case_figure`]);
//! - `NAME-convergence.png`, `NAME-convergence.svg`: `J` per iteration (and, for the
//!   symmetric uniform prior, the mirror mismatch of the two paths);
//! - `NAME.json`: the plan: controls, initial and optimised waypoints, `J` and mirror mismatch
//!   per iteration;
//!
//! and `report.md` (the tables and the tests of the paper's claims, [`report`]) and
//! `summary.json` (the same numbers for programs). What is measured is in [`measure`].
//!
//! The uniform prior makes the problem exactly symmetric about the diagonal, so for it two more
//! runs answer whether the paths stay symmetric: the plan made symmetric and optimised among
//! symmetric plans ([`SymmetricPlan`]), and that plan nudged off symmetry and optimised freely
//! ([`Escape`], the saddle test). The reported plan itself is never forced to be symmetric.
//!
//! `--quick` runs the same on a coarser grid and a shorter horizon ([`Config::QUICK`]) for a
//! look in seconds.

pub mod measure;
pub mod report;

use std::path::{Path, PathBuf};
use std::time::Instant;

use dao_core::controls::ControlsIn;
use dao_core::dynamics::Control;
use dao_core::optimize::{Budget, Progress, Report, Settings, Status, observe};
use dao_core::plan::Evaluator;
use dao_core::preset::Prior;
use dao_core::scenario::OptimizerSpec;
use dao_core::storage::Layout;
use dao_core::sweep::Maps;
use dao_core::workspace::Cost;
use serde::Serialize;

use crate::plot;
use crate::progress::Bar;
use dao_core::grid::MAX_CELLS;
use dao_engine::capacity::{Grown, HostControls, HostLoaded, HostParallel, HostWorkspace, PLAN_HISTORY, PLAN_PAIRS};
use dao_engine::error::{Error, InFile, Result};
use dao_engine::format::io;
use dao_engine::format::staging::Staging;
use dao_engine::parallel::ParallelEvaluator;
use dao_engine::plan::{HostSearch, Limits};
use dao_engine::preset::{PAPER_SIDE, PaperOptions};
use dao_engine::session::waypoints;

/// Most steps `S` the `paper` command plans (a bound on its work; the paper's example has 300).
pub const MAX_STEPS: usize = 512;

/// L-BFGS pairs kept by the optimiser (the host planner's default).
pub const PAIRS: usize = PLAN_PAIRS;

/// The pictures ring every this many steps of the paths.
pub const RING_EVERY: usize = 20;

/// Grid and horizon of a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Config {
    /// Points per side `G` of the square grid over `[0, 100]^2` (spacing `100 / (G - 1)`).
    pub grid: usize,
    /// Steps `S = K = F`.
    pub steps: usize,
}

impl Config {
    /// The paper's example: 101 x 101 points, 300 steps.
    pub const FULL: Self = Self { grid: 101, steps: 300 };
    /// The quick look (`--quick`): 41 x 41 points (spacing 2.5), 120 steps.
    pub const QUICK: Self = Self { grid: 41, steps: 120 };

    /// Distance between neighbouring grid points (length units).
    pub fn spacing(&self) -> f64 {
        PAPER_SIDE / (self.grid.max(2) - 1) as f64
    }

    /// Checks the sizes against the rules and the command's capacities.
    pub fn check(&self) -> Result<()> {
        if self.grid < 2 || self.grid.saturating_mul(self.grid) > MAX_CELLS {
            return Err(Error::usage(format_args!(
                "--grid: must be between 2 and {} points per side, got {}",
                MAX_CELLS.isqrt(),
                self.grid
            )));
        }
        if self.steps == 0 || self.steps > MAX_STEPS {
            return Err(Error::usage(format_args!("--steps: must be between 1 and {MAX_STEPS}, got {}", self.steps)));
        }
        Ok(())
    }
}

/// One of the paper's six cases: a prior and a camera `beta`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Case {
    /// The prior `p0`.
    pub prior: Prior,
    /// The cameras' `beta`.
    pub beta: f64,
}

/// The six cases, in the order they are planned and reported.
pub const CASES: [Case; 6] = [
    Case { prior: Prior::Uniform, beta: 0.1 },
    Case { prior: Prior::Bumps, beta: 0.1 },
    Case { prior: Prior::Sum, beta: 0.1 },
    Case { prior: Prior::Uniform, beta: 1.0 },
    Case { prior: Prior::Bumps, beta: 1.0 },
    Case { prior: Prior::Sum, beta: 1.0 },
];

impl Case {
    /// `uniform`, `bumps` or `sum`.
    pub fn prior_name(&self) -> &'static str {
        prior_name(self.prior)
    }

    /// The file-name stem, for example `bumps-beta0.1`.
    pub fn name(&self) -> String {
        format!("{}-beta{}", self.prior_name(), self.beta)
    }

    /// The label in titles and tables, for example `bumps P0, β = 0.1`.
    pub fn label(&self) -> String {
        format!("{} P0, β = {}", self.prior_name(), self.beta)
    }
}

/// `uniform`, `bumps` or `sum`.
pub fn prior_name(prior: Prior) -> &'static str {
    match prior {
        Prior::Uniform => "uniform",
        Prior::Bumps => "bumps",
        Prior::Sum => "sum",
    }
}

/// How each plan is computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Planning {
    /// Threads of the evaluation; 0 means every core.
    pub threads: usize,
    /// Most L-BFGS iterations per plan.
    pub max_iterations: usize,
}

impl Default for Planning {
    /// Every core, the core's default of 1000 iterations.
    fn default() -> Self {
        Self { threads: 0, max_iterations: Settings::<f64>::default().stopping.max_iterations }
    }
}

impl Planning {
    /// The number of threads to use (every core for 0).
    pub fn thread_count(&self) -> usize {
        if self.threads > 0 { self.threads } else { std::thread::available_parallelism().map_or(1, usize::from) }
    }

    /// The optimiser settings: the core's defaults with [`Self::max_iterations`].
    pub fn settings(&self) -> Settings<f64> {
        let mut s = Settings::<f64>::default();
        s.stopping.max_iterations = self.max_iterations;
        s
    }

    /// The scenario's optimiser section that loads as [`Self::settings`] (the core's default
    /// stopping rules, which differ from a scenario's defaults).
    pub fn optimizer(&self) -> OptimizerSpec {
        OptimizerSpec::of_settings(&self.settings())
    }
}

/// What `dao-host paper` is asked to do.
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    /// Directory the pictures and the report are written to (created if missing).
    pub out: PathBuf,
    /// Grid and horizon.
    pub config: Config,
    /// Threads and iterations.
    pub planning: Planning,
    /// Whether to show progress on stderr.
    pub progress: bool,
}

impl Options {
    /// The default output directory, relative to the working directory.
    pub const DEFAULT_OUT: &'static str = "out/paper";

    /// The paper's example ([`Config::FULL`]) or, with `quick`, [`Config::QUICK`], into `out`,
    /// on every core, with progress.
    pub fn new(out: impl Into<PathBuf>, quick: bool) -> Self {
        let config = if quick { Config::QUICK } else { Config::FULL };
        Self { out: out.into(), config, planning: Planning::default(), progress: true }
    }
}

/// A plan of one case and everything the pictures and measurements need.
#[derive(Debug, Clone, PartialEq)]
pub struct CaseRun {
    /// The case.
    pub case: Case,
    /// Grid and horizon.
    pub config: Config,
    /// `J` and its parts at the arc controls.
    pub initial: Cost<f64>,
    /// `J` and its parts at the best plan.
    pub cost: Cost<f64>,
    /// How the optimiser stopped.
    pub status: Status,
    /// Iterations (accepted steps).
    pub iterations: usize,
    /// Evaluations of `J` and its gradient, the start included.
    pub evaluations: usize,
    /// Wall time of the optimisation (seconds).
    pub seconds: f64,
    /// Threads of the evaluation.
    pub threads: usize,
    /// `J` at the start and after every iteration.
    pub history: Vec<f64>,
    /// Mirror mismatch ([`mirror_mismatch`]) of the iterate at the start and after every
    /// iteration (length units).
    pub mirror: Vec<f64>,
    /// Waypoints `(x, y)` at steps `0..=K` of the arc controls, `[vehicle][step]`.
    pub initial_waypoints: Vec<Vec<[f64; 2]>>,
    /// Waypoints `(x, y)` at steps `0..=K` of the best plan, `[vehicle][step]`.
    pub waypoints: Vec<Vec<[f64; 2]>>,
    /// Controls `(ux, uy)` of the best plan, `[vehicle][step]`.
    pub controls: Vec<Vec<[f64; 2]>>,
    /// The prior `p0` per cell (cell `j = iy * G + ix`).
    pub p0: Vec<f64>,
    /// The forecast variance `pF` per cell under the arc controls.
    pub forecast_initial: Vec<f64>,
    /// The forecast variance `pF` per cell under the best plan.
    pub forecast: Vec<f64>,
    /// For the uniform prior (whose problem is symmetric about the diagonal): the best plan
    /// among the symmetric ones, for comparison.
    pub symmetric: Option<SymmetricPlan>,
}

/// The symmetric plan nearest the optimised one: the optimised controls made symmetric
/// ([`symmetrise`]) and optimised again with the gradient symmetrised the same way, so that
/// every iterate stays an exact mirror image.
///
/// It is a reference, not the reported plan: it tells whether breaking the symmetry, as the
/// unconstrained run may, reaches a lower `J` than the symmetric plans around it (then the
/// symmetric plan is a saddle) or not.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SymmetricPlan {
    /// `J` at the optimised controls made symmetric, before optimising again.
    pub projected: f64,
    /// `J` and its parts at the best symmetric plan.
    pub cost: Cost<f64>,
    /// How the optimiser stopped.
    pub status: Status,
    /// Iterations.
    pub iterations: usize,
    /// Largest mirror mismatch over its iterates (0 when the symmetrisation is exact).
    pub max_mismatch: f64,
    /// Wall time (seconds).
    pub seconds: f64,
    /// The saddle test: the unconstrained optimisation restarted from the best symmetric plan
    /// nudged off symmetry.
    pub escape: Escape,
}

/// The unconstrained optimisation restarted from the best symmetric plan with an
/// antisymmetric nudge of [`ESCAPE_NUDGE`] per control component: if the symmetric plan is a
/// local minimum the iterates come back to it; if it is a saddle they leave it for a lower,
/// asymmetric plan.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Escape {
    /// `J` at the best plan of the restarted run.
    pub cost: f64,
    /// How it stopped.
    pub status: Status,
    /// Iterations.
    pub iterations: usize,
    /// Mirror mismatch right after the nudge (length units).
    pub start_mismatch: f64,
    /// Mirror mismatch of its last iterate (length units).
    pub last_mismatch: f64,
}

/// Size of the antisymmetric nudge of the saddle test ([`Escape`]), per control component
/// (about 0.3% of the arc's push): large enough to move the gradient past the stopping
/// tolerance, small enough to stay in the symmetric plan's basin if it is a minimum.
pub const ESCAPE_NUDGE: f64 = 1e-3;

/// What `dao-host paper` produced.
#[derive(Debug, Clone, PartialEq)]
pub struct PaperSummary {
    /// The output directory.
    pub out: PathBuf,
    /// Grid and horizon.
    pub config: Config,
    /// Whether the evaluation ran its AVX2 build.
    pub avx2: bool,
    /// The plans, in the order of [`CASES`].
    pub runs: Vec<CaseRun>,
    /// The measurements of each plan, in the same order.
    pub measurements: Vec<measure::Measurements>,
    /// Every file written, in the order written.
    pub files: Vec<PathBuf>,
}

impl PaperSummary {
    /// The lines `dao-host paper` prints when done: one per case and where the files are.
    pub fn describe(&self) -> String {
        let mut s = String::new();
        for run in &self.runs {
            s.push_str(&case_line(run));
            s.push('\n');
        }
        let shown = self.out.display();
        s.push_str(&format!("report: {}\n", self.out.join("report.md").display()));
        s.push_str(&format!(
            "pictures: {shown}/<case>.png and .svg (paths over p0, forecast variance), {shown}/<case>-convergence.png and .svg\n"
        ));
        s.push_str(&format!("{} files written to {shown}\n", self.files.len()));
        s
    }
}

/// One line about a finished case.
fn case_line(run: &CaseRun) -> String {
    format!(
        "{}: J {:.6e} -> {:.6e} ({:+.1}%), {} iterations, {} evaluations, {}, {:.1} s",
        run.case.label(),
        run.initial.total,
        run.cost.total,
        100.0 * (run.cost.total - run.initial.total) / run.initial.total,
        run.iterations,
        run.evaluations,
        run.status.words(),
        run.seconds
    )
}

/// Runs `dao-host paper`: plans the six cases, writes the pictures, `report.md` and
/// `summary.json` into `options.out`, and returns what it did.
pub fn run(options: &Options) -> Result<PaperSummary> {
    options.config.check()?;
    let out = &options.out;
    // Every output is made in a hidden staging directory and moved into place at the end.
    let stage = Staging::begin(out, &["report.md", "summary.json"])?;
    let mut runs = Vec::with_capacity(CASES.len());
    for (i, case) in CASES.iter().enumerate() {
        let label = format!("{}/{} {}", i + 1, CASES.len(), case.label());
        let bar = Bar::labelled(options.progress, "iteration", &label);
        let run = plan_case_with(options.config, *case, &options.planning, &bar);
        if options.progress
            && let Ok(run) = &run
        {
            bar.println(&format!("{}/{} {}", i + 1, CASES.len(), case_line(run)));
        }
        runs.push(run?);
    }
    let measurements: Vec<_> = runs.iter().map(measure::measure).collect();
    let mut files = Vec::new();
    for (run, m) in runs.iter().zip(&measurements) {
        files.extend(write_case(stage.dir(), run, m)?);
    }
    let avx2 = HostParallel::<f64>::new(1).uses_avx2();
    let mut summary = PaperSummary { out: out.clone(), config: options.config, avx2, runs, measurements, files };
    // The report counts every file, itself and summary.json included.
    summary.files.extend([stage.path("report.md"), stage.path("summary.json")]);
    io::write_atomic(&stage.path("report.md"), report::markdown(&summary, &options.planning).as_bytes())?;
    io::write_atomic(&stage.path("summary.json"), report::summary_json(&summary)?.as_bytes())?;
    summary.files = stage.commit()?;
    Ok(summary)
}

/// Runs `dao-host paper` and prints [`PaperSummary::describe`] on stdout.
pub fn command(options: &Options) -> Result<()> {
    let summary = run(options)?;
    io::write_stdout(summary.describe().as_bytes())
}

/// The scenario of one case: the paper preset on `config` with the optimiser section of
/// `planning` ([`Planning::optimizer`]), in postcard bytes.
pub fn case_scenario(config: Config, case: Case, planning: &Planning) -> Result<Vec<u8>> {
    config.check()?;
    let size = |n: usize| u32::try_from(n).unwrap_or(u32::MAX);
    let options =
        PaperOptions { prior: case.prior, beta: case.beta, grid: size(config.grid), steps: size(config.steps) };
    let mut scenario = dao_engine::preset::paper(&options).in_file(case.name())?;
    scenario.optimizer = planning.optimizer();
    dao_engine::format::scenario::to_postcard(&scenario)
}

/// Plans one case on `config` from the arc controls, silently.
pub fn plan_case(config: Config, case: Case, planning: &Planning) -> Result<CaseRun> {
    plan_case_with(config, case, planning, &Bar::new(false, "iteration"))
}

/// Plans one case on `config` from the arc controls (its scenario's initial controls), showing
/// progress on `bar`.
pub fn plan_case_with(config: Config, case: Case, planning: &Planning, bar: &Bar) -> Result<CaseRun> {
    let bytes = case_scenario(config, case, planning)?;
    let name = case.name();
    let mut arc = Box::new(HostControls::<f64>::empty());
    let loaded = dao_core::scenario::load::<f64, Grown>(&bytes, &mut arc).in_file(&name)?;
    let problem = &loaded.problem;
    let threads = planning.thread_count();
    let mut engine = HostParallel::<f64>::new(threads);
    let cells = problem.grid().cells();
    let p0: Vec<f64> = (0..cells)
        .map(|j| problem.field().p0.at(j, problem.grid().position(j)))
        .collect::<dao_core::Result<_>>()
        .in_file(&name)?;

    let mut forecast_initial = vec![0.0; cells];
    let maps = Maps { forecast: Some(&mut forecast_initial), sensitivity: None };
    let initial = engine.run(problem, &arc, None, maps).in_file(&name)?;
    let initial_waypoints = waypoints(problem, engine.workspace().positions());

    let mut found = Box::new(HostSearch::<f64>::new());
    let free = optimise(&loaded, &arc, &mut engine, &mut found, false, bar).in_file(&name)?;
    let best = found.best();
    let mut forecast = vec![0.0; cells];
    let maps = Maps { forecast: Some(&mut forecast), sensitivity: None };
    let cost = engine.run(problem, best, None, maps).in_file(&name)?;
    let waypoints = waypoints(problem, engine.workspace().positions());
    let controls = (0..best.vehicles()).map(|v| best.vehicle(v).to_vec()).collect();
    let symmetric = if case.prior == Prior::Uniform {
        bar.extend_label("(symmetric reference)");
        let mut start = Box::new(best.clone());
        symmetrise(&mut start);
        Some(symmetric_reference(&loaded, &start, &mut engine, &mut found, bar).in_file(&name)?)
    } else {
        None
    };
    Ok(CaseRun {
        case,
        config,
        initial,
        cost,
        status: free.report.status,
        iterations: free.report.iterations,
        evaluations: free.report.evaluations,
        seconds: free.seconds,
        threads,
        history: free.values,
        mirror: free.mirror,
        initial_waypoints,
        waypoints,
        controls,
        p0,
        forecast_initial,
        forecast,
        symmetric,
    })
}

/// The [`SymmetricPlan`] from the symmetric controls `start`.
fn symmetric_reference(
    loaded: &HostLoaded<'_, f64>,
    start: &HostControls<f64>,
    engine: &mut HostParallel<f64>,
    found: &mut HostSearch<f64>,
    bar: &Bar,
) -> dao_core::Result<SymmetricPlan> {
    let problem = &loaded.problem;
    let projected = engine.run(problem, start, None, Maps::default())?.total;
    let run = optimise(loaded, start, engine, found, true, bar)?;
    let cost = engine.run(problem, found.best(), None, Maps::default())?;
    let mut nudged = Box::new(found.best().clone());
    nudge_antisymmetric(&mut nudged, ESCAPE_NUDGE);
    let free = optimise(loaded, &nudged, engine, found, false, bar)?;
    let escape = Escape {
        cost: free.report.value,
        status: free.report.status,
        iterations: free.report.iterations,
        start_mismatch: free.mirror.first().copied().unwrap_or(f64::NAN),
        last_mismatch: free.mirror.last().copied().unwrap_or(f64::NAN),
    };
    Ok(SymmetricPlan {
        projected,
        cost,
        status: run.report.status,
        iterations: run.report.iterations,
        max_mismatch: run.mirror.iter().copied().fold(0.0, f64::max),
        seconds: run.seconds,
        escape,
    })
}

/// Adds an antisymmetric perturbation of size `size` per component to the two vehicles'
/// controls: `d_k` to vehicle 1 and `-mirror(d_k)` to vehicle 2, with `d_k` a fixed
/// deterministic pattern of `+-size` entries, so that [`symmetrise`] would undo it.
pub fn nudge_antisymmetric<L: Layout>(u: &mut ControlsIn<f64, L>, size: f64) {
    for k in 0..u.steps() {
        // A fixed pattern that is not itself aligned with the arc.
        let d = [if k % 3 == 0 { size } else { -size }, if k % 2 == 0 { size } else { -size }];
        // The paper's plans have two vehicles, so every index here is inside the shape.
        let (Ok(a), Ok(b)) = (u.get(0, k), u.get(1, k)) else { continue };
        let _ = u.set(0, k, Control::new(a[0] + d[0], a[1] + d[1]));
        let _ = u.set(1, k, Control::new(b[0] - d[1], b[1] - d[0]));
    }
}

/// What one optimisation run gave (the plan itself stays in the search).
struct Optimised {
    report: Report<f64, PLAN_HISTORY>,
    values: Vec<f64>,
    mirror: Vec<f64>,
    seconds: f64,
}

/// Minimises `J` from `start` by the host's one search on `engine`, noting every iterate's `J`
/// and mirror mismatch (of the iterate's own rollout); with `symmetric`, the gradient is
/// symmetrised ([`SymmetricPlan`]).
fn optimise(
    loaded: &HostLoaded<'_, f64>,
    start: &HostControls<f64>,
    engine: &mut HostParallel<f64>,
    found: &mut HostSearch<f64>,
    symmetric: bool,
    bar: &Bar,
) -> dao_core::Result<Optimised> {
    let problem = &loaded.problem;
    let mut rollout = Box::new(HostWorkspace::<f64>::new());
    let (mut values, mut mirror) = (Vec::new(), Vec::new());
    let mut track = observe(|p: &Progress<'_, HostControls<f64>>| {
        values.push(p.value);
        let mismatch =
            rollout.rollout(problem, p.point).map(|()| mirror_mismatch(rollout.positions(), problem.steps()));
        mirror.push(mismatch.unwrap_or(f64::NAN));
    });
    let started = Instant::now();
    let mut evaluator = Symmetrised { inner: ParallelEvaluator { problem, parallel: engine }, symmetric };
    let limits = Limits { max_iters: None, time_limit: None, pairs: PAIRS };
    let outcome = dao_engine::plan::search(found, &mut evaluator, loaded, start, &limits, bar, &mut track)?;
    let seconds = started.elapsed().as_secs_f64();
    Ok(Optimised { report: outcome.report, values, mirror, seconds })
}

/// The largest distance, over steps `1..=K`, between vehicle 1's position and vehicle 2's
/// mirrored about the diagonal (`(x, y) -> (y, x)`), in length units. Zero for paths that are
/// exact mirror images, as the arc controls give.
pub fn mirror_mismatch(positions: &impl dao_core::storage::Table<[f64; 2]>, steps: usize) -> f64 {
    positions
        .row(0)
        .iter()
        .zip(positions.row(1).iter())
        .take(steps)
        .map(|(a, b)| (a[0] - b[1]).hypot(a[1] - b[0]))
        .fold(0.0, f64::max)
}

/// An evaluator whose gradient, with `symmetric`, is replaced by its symmetric part
/// ([`symmetrise`]).
struct Symmetrised<E> {
    inner: E,
    symmetric: bool,
}

impl<E: Evaluator<f64, Grown>> Evaluator<f64, Grown> for Symmetrised<E> {
    fn evaluate(&mut self, x: &HostControls<f64>, grad: Option<&mut HostControls<f64>>) -> dao_core::Result<Cost<f64>> {
        self.evaluate_within(x, grad, &mut dao_core::optimize::Unlimited)
    }

    fn evaluate_within(
        &mut self,
        x: &HostControls<f64>,
        grad: Option<&mut HostControls<f64>>,
        budget: &mut dyn Budget,
    ) -> dao_core::Result<Cost<f64>> {
        match grad {
            Some(g) => {
                let cost = self.inner.evaluate_within(x, Some(&mut *g), budget)?;
                if self.symmetric {
                    symmetrise(g);
                }
                Ok(cost)
            }
            None => self.inner.evaluate_within(x, None, budget),
        }
    }
}

/// Replaces the two vehicles' entries (controls or gradient) by their part that is symmetric
/// about the diagonal: vehicle 1's `v1` becomes `(v1 + mirror(v2)) / 2` and vehicle 2's its
/// mirror image, where `mirror((a, b)) = (b, a)`. Starting from mirror-image controls with
/// symmetrised gradients, every iterate stays an exact mirror image (the optimiser only adds
/// multiples of such vectors).
pub fn symmetrise<L: Layout>(v: &mut ControlsIn<f64, L>) {
    for k in 0..v.steps() {
        // The paper's plans have two vehicles, so every index here is inside the shape.
        let (Ok(a), Ok(b)) = (v.get(0, k), v.get(1, k)) else { continue };
        let (x, y) = ((a[0] + b[1]) * 0.5, (a[1] + b[0]) * 0.5);
        let _ = v.set(0, k, Control::new(x, y));
        let _ = v.set(1, k, Control::new(y, x));
    }
}

/// The plan file `NAME.json` of a case.
#[derive(Debug, Serialize)]
struct CaseFile<'a> {
    case: String,
    config: Config,
    cost: f64,
    trace_term: f64,
    effort_term: f64,
    initial_cost: f64,
    status: &'static str,
    iterations: usize,
    evaluations: usize,
    controls: &'a [Vec<[f64; 2]>],
    waypoints: &'a [Vec<[f64; 2]>],
    initial_waypoints: &'a [Vec<[f64; 2]>],
    history: &'a [f64],
    mirror_mismatch: Vec<Option<f64>>,
}

/// Writes the pictures and the plan file of one case; returns the paths written.
fn write_case(out: &Path, run: &CaseRun, m: &measure::Measurements) -> Result<Vec<PathBuf>> {
    let name = run.case.name();
    let mut files = Vec::new();
    let figure = plot::CaseFigure {
        title: format!(
            "{} · {}x{} grid, K = F = {} · J: {:.5e} → {:.5e} ({:+.1}%)",
            run.case.label(),
            run.config.grid,
            run.config.grid,
            run.config.steps,
            run.initial.total,
            run.cost.total,
            100.0 * (run.cost.total - run.initial.total) / run.initial.total
        ),
        grid: run.config.grid,
        side: PAPER_SIDE,
        p0: &run.p0,
        forecast: &run.forecast,
        initial: &run.initial_waypoints,
        optimised: &run.waypoints,
        ring_every: RING_EVERY,
        forecast_note: format!("{:.0}% of cells below p0, CV {:.2}", 100.0 * m.coverage.below_initial, m.coverage.cv),
        fixed: &[],
        names: &[],
    };
    files.extend(plot::case_figure(&out.join(&name), &figure)?);
    let convergence = plot::ConvergenceFigure {
        title: format!(
            "{}: convergence · {} after {} iterations, {} evaluations",
            run.case.label(),
            run.status.words(),
            run.iterations,
            run.evaluations
        ),
        history: &run.history,
        mirror: if run.case.prior == Prior::Uniform { Some(&run.mirror) } else { None },
        mirror_tolerance: measure::SYMMETRY_TOLERANCE,
    };
    files.extend(plot::convergence_figure(&out.join(format!("{name}-convergence")), &convergence)?);
    let plan = CaseFile {
        case: run.case.label(),
        config: run.config,
        cost: run.cost.total,
        trace_term: run.cost.trace,
        effort_term: run.cost.effort,
        initial_cost: run.initial.total,
        status: run.status.words(),
        iterations: run.iterations,
        evaluations: run.evaluations,
        controls: &run.controls,
        waypoints: &run.waypoints,
        initial_waypoints: &run.initial_waypoints,
        history: &run.history,
        mirror_mismatch: run.mirror.iter().map(|m| m.is_finite().then_some(*m)).collect(),
    };
    let path = out.join(format!("{name}.json"));
    io::write_atomic(&path, dao_engine::format::json_text::to_text(&plan)?.as_bytes())?;
    files.push(path);
    Ok(files)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cases_are_named_for_files_and_titles() {
        assert_eq!(CASES[0].name(), "uniform-beta0.1");
        assert_eq!(CASES[4].name(), "bumps-beta1");
        assert_eq!(CASES[2].label(), "sum P0, β = 0.1");
        assert!(Config::QUICK.check().is_ok() && Config::FULL.check().is_ok());
        assert!(Config { grid: 1, steps: 10 }.check().is_err());
        assert!(Config { grid: 11, steps: 0 }.check().is_err());
        assert!(Config { grid: 11, steps: MAX_STEPS + 1 }.check().is_err());
    }

    #[test]
    fn symmetrise_undoes_an_antisymmetric_nudge() {
        let mut u = Box::new(HostControls::<f64>::empty());
        dao_core::preset::arc_controls(12, &mut u).unwrap();
        let arc = u.clone();
        nudge_antisymmetric(&mut u, 1e-3);
        assert_ne!(u, arc);
        symmetrise(&mut u);
        for k in 0..12 {
            let (a, b) = (u.get(0, k).unwrap(), u.get(1, k).unwrap());
            assert_eq!((a[0], a[1]), (b[1], b[0]), "step {k} is an exact mirror image");
            let c = arc.get(0, k).unwrap();
            assert!((a[0] - c[0]).abs() < 1e-15 && (a[1] - c[1]).abs() < 1e-15, "step {k}");
        }
    }

    /// The whole command on a tiny grid: every file is written and the report has its parts.
    #[test]
    fn run_writes_the_pictures_and_the_report() {
        let dir = tempfile::tempdir().unwrap();
        let options = Options {
            out: dir.path().join("paper"),
            config: Config { grid: 11, steps: 16 },
            planning: Planning { threads: 1, max_iterations: 20 },
            progress: false,
        };
        let summary = run(&options).unwrap();
        assert_eq!(summary.runs.len(), 6);
        // Per case: two pictures in two formats and the plan; then the report and the summary.
        assert_eq!(summary.files.len(), 6 * 5 + 2);
        for f in &summary.files {
            assert!(f.is_file(), "{}", f.display());
        }
        assert!(summary.runs.iter().all(|r| r.cost.total <= r.initial.total));
        assert!(summary.runs.iter().filter(|r| r.case.prior == Prior::Uniform).all(|r| r.symmetric.is_some()));
        let report = std::fs::read_to_string(dir.path().join("paper/report.md")).unwrap();
        for part in ["## Plans", "### 1.", "### 2.", "### 3.", "### 4.", "![uniform P0, β = 0.1](uniform-beta0.1.png)"]
        {
            assert!(report.contains(part), "{part}");
        }
        let text = summary.describe();
        assert!(text.contains("report.md") && text.contains("pictures:"), "{text}");
    }
}

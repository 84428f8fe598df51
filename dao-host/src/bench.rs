//! The `bench` command: timings and memory of the cell-major sweep against a textbook
//! step-major one, on the paper example.
//!
//! The problem is the paper's example at full size (101 x 101 cells, K = F = 300, two vehicles,
//! bumps prior, beta = 0.1, arc controls). [`run`] times, as the median of `runs` repetitions
//! after one warm-up, in `f32` and in `f64`:
//!
//! - one evaluation of `J`, and one of `J` with its gradient, through the host's [`HostParallel`]
//!   evaluation (the core's cell-major sweep) on each requested thread count, with its AVX2 build
//!   and, on one thread, with its portable build too;
//! - the same two evaluations by [`Naive`], a textbook step-major implementation: the forward
//!   pass runs over the steps for all cells and stores the posterior variance `p+_{k,j}` of every
//!   step and cell (a K x n history), then the adjoint pass runs back over the steps reading it;
//! - one full plan (L-BFGS with the core's default settings, from the arc controls) by the
//!   host's one search ([`dao_engine::plan::search`]) over [`HostParallel`] on each thread count,
//!   timed `plan_runs` times.
//!
//! The problem is loaded from the paper scenario's bytes into the host's grown storage, as
//! every command loads a scenario, so the rows time the road users run.
//!
//! It reports the medians, the speed-ups over the naive sweep, the memory each evaluator
//! allocates and the ratio, as JSON ([`BenchSummary`]). The naive sweep agrees with the core on
//! `J` to about `1e-12` relative in `f64` (checked by a unit test, and its `J` is in the summary).
//!
//! Optionally, in the same run:
//!
//! - the start-up row ([`startup`]): a whole-process `dao-host eval` of the paper scenario
//!   against the same evaluation in process;
//! - the numpy/scipy peer ([`peer`]): its evaluations and scipy L-BFGS-B plans of the six paper
//!   cases beside dao's (f32 plans on two threads), with its agreement with dao's f64 result;
//! - the ensemble engine's rows ([`ensemble`]);
//! - a mission's replans on one thread and more ([`replans`]).
//!
//! The project's speed targets are checked against the medians ([`Target`]) and everything is also
//! rendered as a table ([`table`]). Nothing here bends a result towards its target: a missed
//! target is reported as missed.

pub mod ensemble;
pub mod peer;
pub mod replans;
pub mod startup;
pub mod table;

use std::fmt::Display;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use dao_core::controls::ControlsIn;
use dao_core::dynamics::Control;
use dao_core::optimize::{Settings, Silent};
use dao_core::preset::Prior;
use dao_core::problem::ProblemIn;
use dao_core::scenario::OptimizerSpec;
use dao_core::sensor::FixedSensor;
use dao_core::storage::{Fleet, Layout, Table};
use dao_core::sweep::{BAND_CELLS, Maps, Partial, PartialIn, Sweep};
use dao_core::workspace::{Cost, Workspace, WorkspaceIn};
use dao_core::{Real, Result as CoreResult};
use serde::Serialize;

use dao_engine::capacity::{Grown, HostControls, HostLoaded, HostParallel, LANES, PLAN_PAIRS};
use dao_engine::error::{Error, InFile, Result};
use dao_engine::parallel::ParallelEvaluator;
use dao_engine::plan::{HostSearch, Limits};
use dao_engine::preset::PaperOptions;
use dao_engine::watch::Unwatched;

/// Vehicles of the paper example.
const NV: usize = 2;

/// Steps of the paper example (the benchmark's step capacity).
pub const STEPS: usize = 300;

/// Points per side of the paper example.
pub const GRID: usize = 101;

/// The paper scenario of `prior` and `beta` at full size (`GRID`, `STEPS`), from the arc
/// controls, in postcard bytes, with the core's default optimiser settings or, if `timed`,
/// those without the gradient tests or caps (a plan that runs until its wall-clock limit, the
/// relative-decrease rule or a failed line search).
pub(crate) fn scenario(prior: Prior, beta: f64, timed: bool) -> Result<Vec<u8>> {
    let options = PaperOptions { prior, beta, grid: GRID as u32, steps: STEPS as u32 };
    let mut scenario = dao_engine::preset::paper(&options).in_file("bench")?;
    let mut settings = Settings::<f64>::default();
    if timed {
        let stop = &mut settings.stopping;
        (stop.gradient_abs, stop.gradient_rel) = (0.0, 0.0);
        (stop.max_iterations, stop.max_evaluations) = (usize::MAX, usize::MAX);
    }
    scenario.optimizer = OptimizerSpec::of_settings(&settings);
    dao_engine::format::scenario::to_postcard(&scenario)
}

/// The scenario `bytes` loaded in `T` as every command loads it, and its initial controls.
pub(crate) fn load<T: Real>(bytes: &[u8]) -> Result<(HostLoaded<'_, T>, Box<HostControls<T>>)> {
    let mut initial = Box::new(HostControls::<T>::empty());
    let loaded = dao_core::scenario::load::<T, Grown>(bytes, &mut initial).in_file("bench")?;
    Ok((loaded, initial))
}

/// What to time.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BenchOptions {
    /// Repetitions of each evaluation timing (the median is reported), at least 1.
    pub runs: usize,
    /// Thread counts of the [`HostParallel`] evaluation to time.
    pub threads: Vec<usize>,
    /// Repetitions of each full plan (0 skips the plans).
    pub plan_runs: usize,
    /// Whether to report progress on stderr.
    pub progress: bool,
    /// The `dao-host` binary whose whole-process `eval` the start-up row times (no row if
    /// absent).
    pub startup: Option<PathBuf>,
    /// The peer's directory (`bench/peer`): run the numpy/scipy peer beside dao (not if absent).
    pub peer: Option<PathBuf>,
    /// Whether to time the ensemble engine too ([`ensemble`]).
    pub ensemble: bool,
    /// Whether to time a mission's replans too ([`replans`]).
    pub replans: bool,
}

impl Default for BenchOptions {
    /// Five evaluation runs, one thread, one plan run.
    fn default() -> Self {
        Self {
            runs: 5,
            threads: vec![1],
            plan_runs: 1,
            progress: true,
            startup: None,
            peer: None,
            ensemble: false,
            replans: false,
        }
    }
}

/// The problem timed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BenchCase {
    /// Points per side.
    pub grid: usize,
    /// Cells `n`.
    pub cells: usize,
    /// Steps `K = F`.
    pub steps: usize,
    /// Vehicles.
    pub vehicles: usize,
    /// The prior.
    pub prior: &'static str,
    /// The cameras' beta.
    pub beta: f64,
}

/// Everything `dao-host bench` measured.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BenchSummary {
    /// The problem.
    pub problem: BenchCase,
    /// Repetitions per evaluation timing.
    pub runs: usize,
    /// Repetitions per plan timing.
    pub plan_runs: usize,
    /// Whether the processor runs the AVX2 build.
    pub avx2: bool,
    /// One entry per precision (`f32`, then `f64`).
    pub precisions: Vec<PrecisionBench>,
    /// The start-up row, if measured.
    pub startup: Option<startup::StartupBench>,
    /// The numpy/scipy peer beside dao, if run.
    pub peer: Option<peer::PeerComparison>,
    /// The ensemble engine's row, if measured.
    pub ensemble: Option<ensemble::EnsembleBench>,
    /// The mission replans' row, if measured.
    pub replans: Option<replans::ReplanBench>,
    /// The speed targets against what was measured.
    pub targets: Vec<Target>,
}

/// One of the bench's targets (its speed and memory goals) against its measurement.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Target {
    /// What is measured.
    pub what: String,
    /// The measured value, in `unit`.
    pub measured: f64,
    /// The target: `measured <= limit`.
    pub limit: f64,
    /// The unit of `measured` and `limit` (`ms`, `s`, or `x` for a ratio).
    pub unit: &'static str,
    /// `measured <= limit`.
    pub met: bool,
}

impl Target {
    /// The target `measured <= limit`.
    pub(crate) fn new(what: impl Into<String>, measured: f64, limit: f64, unit: &'static str) -> Self {
        Self { what: what.into(), measured, limit, unit, met: measured <= limit }
    }
}

/// The timings of one precision.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PrecisionBench {
    /// `"f32"` or `"f64"`.
    pub precision: &'static str,
    /// The textbook step-major sweep.
    pub naive: NaiveBench,
    /// The core's cell-major sweep through [`HostParallel`], one entry per configuration.
    pub cell_major: Vec<CellMajorBench>,
}

/// Timings and memory of the step-major sweep.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NaiveBench {
    /// Median seconds of one evaluation of `J`.
    pub j_seconds: f64,
    /// Median seconds of one evaluation of `J` and its gradient.
    pub gradient_seconds: f64,
    /// Bytes it allocates: the K x n history, the per-cell arrays, the band partial and the
    /// workspace used for the rollout and the vehicle adjoint.
    pub memory_bytes: usize,
    /// Of which the K x n history.
    pub history_bytes: usize,
    /// `J` at the arc controls.
    pub cost: f64,
}

/// Timings and memory of the cell-major sweep in one configuration.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CellMajorBench {
    /// Threads.
    pub threads: usize,
    /// Whether the AVX2 build ran.
    pub avx2: bool,
    /// Median seconds of one evaluation of `J`.
    pub j_seconds: f64,
    /// Median seconds of one evaluation of `J` and its gradient.
    pub gradient_seconds: f64,
    /// Naive `j_seconds` over this one.
    pub j_speedup: f64,
    /// Naive `gradient_seconds` over this one.
    pub gradient_speedup: f64,
    /// Bytes the evaluator allocates: workspace, one sweep scratch per thread, one partial per
    /// band and the total.
    pub memory_bytes: usize,
    /// Naive `memory_bytes` over this one.
    pub memory_ratio: f64,
    /// `J` at the arc controls.
    pub cost: f64,
    /// Relative difference of `J` to the naive sweep's.
    pub cost_difference: f64,
    /// The full plan, if timed (not for the extra portable-build configuration).
    pub plan: Option<PlanBench>,
}

/// A timed plan.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PlanBench {
    /// Median seconds of the whole plan.
    pub seconds: f64,
    /// Iterations.
    pub iterations: usize,
    /// Evaluations of `J` and its gradient.
    pub evaluations: usize,
    /// `J` of the plan.
    pub cost: f64,
    /// Median seconds per evaluation within the plan.
    pub seconds_per_evaluation: f64,
    /// Why the optimiser stopped (the core's status name).
    pub status: String,
}

impl BenchSummary {
    /// The summary as JSON text.
    pub fn to_json(&self) -> Result<String> {
        dao_engine::format::json_text::to_text(self)
    }
}

/// Runs `dao-host bench`.
pub fn run(options: &BenchOptions) -> Result<BenchSummary> {
    if options.runs == 0 {
        return Err(Error::usage("--runs: must be >= 1"));
    }
    if options.threads.is_empty() || options.threads.contains(&0) {
        return Err(Error::usage("--threads: every thread count must be >= 1"));
    }
    // The peer's environment first, so that a missing python3 fails before the long timings.
    let python = match &options.peer {
        Some(dir) => Some(peer::python(dir, options.progress)?),
        None => None,
    };
    let precisions = vec![precision::<f32>(options)?, precision::<f64>(options)?];
    let startup = match &options.startup {
        Some(exe) => {
            if options.progress {
                eprintln!("bench: start-up, whole-process eval against in-process");
            }
            Some(startup::measure(exe, options.runs)?)
        }
        None => None,
    };
    let peer = match (&python, &options.peer) {
        (Some(python), Some(dir)) => {
            Some(peer::compare(python, dir, options.runs, options.plan_runs, options.progress)?)
        }
        _ => None,
    };
    // The ensemble and replan rows time 2 threads whatever was asked: their targets are there.
    let mut with_two = options.threads.clone();
    if !with_two.contains(&2) {
        with_two.push(2);
    }
    let ensemble =
        options.ensemble.then(|| ensemble::measure(options.runs, &with_two, options.progress)).transpose()?;
    let replans = options.replans.then(|| replans::measure(options.runs, &with_two, options.progress)).transpose()?;
    let avx2 = HostParallel::<f64>::new(1).uses_avx2();
    let mut targets = targets(avx2, &precisions, startup.as_ref(), peer.as_ref());
    targets.extend(ensemble.iter().flat_map(ensemble::targets));
    targets.extend(replans.iter().flat_map(replans::targets));
    Ok(BenchSummary {
        problem: BenchCase { grid: GRID, cells: GRID * GRID, steps: STEPS, vehicles: NV, prior: "bumps", beta: 0.1 },
        runs: options.runs,
        plan_runs: options.plan_runs,
        avx2,
        precisions,
        startup,
        peer,
        ensemble,
        replans,
        targets,
    })
}

/// Runs `dao-host bench`: the JSON summary on stdout, the table on stderr. A check failure
/// (exit 1) if the peer disagrees with dao.
pub fn command(options: &BenchOptions) -> Result<()> {
    let summary = run(options)?;
    dao_engine::format::io::write_stdout(summary.to_json()?.as_bytes())?;
    eprint!("{}", table::render(&summary));
    let disagreeing: Vec<String> = summary
        .peer
        .iter()
        .flat_map(|p| &p.cases)
        .filter(|c| !c.peer.agreement.as_ref().is_some_and(|a| a.agrees))
        .map(|c| format!("{} beta {}", c.prior, c.beta))
        .collect();
    if disagreeing.is_empty() {
        Ok(())
    } else {
        Err(Error::check(format_args!(
            "bench --peer: the peer disagrees with dao's f64 result on {}",
            disagreeing.join(", ")
        )))
    }
}

/// The configuration of `p` that the targets are about: one thread, the best build.
pub fn headline(p: &PrecisionBench, avx2: bool) -> Option<&CellMajorBench> {
    p.cell_major.iter().find(|c| c.threads == 1 && c.avx2 == avx2)
}

/// The speed targets against the measurements.
fn targets(
    avx2: bool,
    precisions: &[PrecisionBench],
    startup: Option<&startup::StartupBench>,
    peer: Option<&peer::PeerComparison>,
) -> Vec<Target> {
    let build = if avx2 { "AVX2" } else { "portable (no AVX2 here)" };
    let mut out = Vec::new();
    for p in precisions {
        let Some(best) = headline(p, avx2) else { continue };
        let limit = if p.precision == "f32" { 3.0 } else { 6.0 };
        out.push(Target::new(
            format!("{} J+gradient, 1 thread, {build}", p.precision),
            best.gradient_seconds * 1e3,
            limit,
            "ms",
        ));
        if let Some(portable) = p.cell_major.iter().find(|c| c.threads == 1 && !c.avx2).filter(|_| avx2) {
            out.push(Target::new(
                format!("{} J+gradient portable / AVX2", p.precision),
                portable.gradient_seconds / best.gradient_seconds,
                1.5,
                "x",
            ));
        }
        out.push(Target::new(
            format!("{} J+gradient / J, 1 thread, {build}", p.precision),
            best.gradient_seconds / best.j_seconds,
            2.0,
            "x",
        ));
    }
    if let Some(s) = startup {
        out.push(Target::new("start-up: whole-process eval - in-process", s.difference_seconds * 1e3, 2.0, "ms"));
    }
    for c in peer.iter().flat_map(|p| &p.cases) {
        // dao's plan runs under a 1 s budget, so its time is not a target of its own: the target
        // is the J it reaches within that second.
        if let Some(r) = c.plan_cost_ratio {
            let name = format!("plan {} beta {}: dao J in 1 s (f32, 2 thr) / scipy J", c.prior, c.beta);
            out.push(Target::new(name, r, 1.0, "x"));
        }
    }
    out
}

/// The median of `runs` timings of `work` (after one untimed warm-up), in seconds.
pub(crate) fn median<R, E: Display>(runs: usize, mut work: impl FnMut() -> std::result::Result<R, E>) -> Result<f64> {
    let fail = |e: E| Error::internal(format_args!("bench: {e}"));
    work().map_err(fail)?;
    let mut t = Vec::with_capacity(runs);
    for _ in 0..runs {
        let start = Instant::now();
        work().map_err(fail)?;
        t.push(start.elapsed().as_secs_f64());
    }
    Ok(median_of(&mut t))
}

/// The median of `t` (the mean of the middle two for an even count).
pub(crate) fn median_of(t: &mut [f64]) -> f64 {
    t.sort_by(f64::total_cmp);
    let n = t.len();
    if n == 0 {
        f64::NAN
    } else if n % 2 == 1 {
        t[n / 2]
    } else {
        (t[n / 2 - 1] + t[n / 2]) / 2.0
    }
}

/// The timings of one precision.
fn precision<T: Real>(options: &BenchOptions) -> Result<PrecisionBench> {
    let core = |e: dao_core::Error| Error::internal(format_args!("bench: {e}"));
    let bytes = scenario(Prior::Bumps, 0.1, false)?;
    let (loaded, u) = load::<T>(&bytes)?;
    let problem = &loaded.problem;
    let mut g = Box::new(HostControls::<T>::empty());
    let note = |what: &str| {
        if options.progress {
            eprintln!("bench {}: {what}", T::NAME);
        }
    };

    note("naive step-major sweep");
    let mut naive = Naive::<T, Grown>::new(problem.grid().cells(), STEPS);
    let naive_cost = naive.evaluate(problem, &u, None).map_err(core)?.total.as_f64();
    let naive_j = median(options.runs, || naive.evaluate(problem, &u, None))?;
    let naive_g = median(options.runs, || naive.evaluate(problem, &u, Some(&mut g)))?;
    let naive = NaiveBench {
        j_seconds: naive_j,
        gradient_seconds: naive_g,
        memory_bytes: naive.memory_bytes(),
        history_bytes: naive.history.len() * size_of::<T>(),
        cost: naive_cost,
    };

    // The portable build on one thread (when AVX2 would otherwise run), then every requested
    // thread count with the best build; plans only for the latter.
    let avx2 = HostParallel::<T>::new(1).uses_avx2();
    let mut configs: Vec<(usize, bool, bool)> = Vec::new();
    if avx2 {
        configs.push((1, false, false));
    }
    configs.extend(options.threads.iter().map(|&t| (t, avx2, options.plan_runs > 0)));
    let mut cell_major = Vec::new();
    for (threads, avx2, with_plan) in configs {
        let mut par = HostParallel::<T>::new(threads);
        par.set_avx2(avx2);
        note(&format!("cell-major sweep, {threads} thread(s), {}", if avx2 { "AVX2" } else { "portable" }));
        let cost = par.run(problem, &u, None, Maps::default()).map_err(core)?.total.as_f64();
        let j = median(options.runs, || par.run(problem, &u, None, Maps::default()))?;
        let grad = median(options.runs, || par.run(problem, &u, Some(&mut g), Maps::default()))?;
        let plan = if with_plan {
            note(&format!("plan, {threads} thread(s)"));
            Some(plan(&loaded, &u, &mut par, options.plan_runs, None, None)?)
        } else {
            None
        };
        let memory = parallel_bytes::<T>(threads, problem.grid().band_count(BAND_CELLS));
        cell_major.push(CellMajorBench {
            threads,
            avx2,
            j_seconds: j,
            gradient_seconds: grad,
            j_speedup: naive.j_seconds / j,
            gradient_speedup: naive.gradient_seconds / grad,
            memory_bytes: memory,
            memory_ratio: naive.memory_bytes as f64 / memory as f64,
            cost,
            cost_difference: (cost - naive.cost).abs() / naive.cost.abs(),
            plan,
        });
    }
    Ok(PrecisionBench { precision: T::NAME, naive, cell_major })
}

/// Bytes a [`HostParallel`] evaluator allocates with `threads` threads on `bands` bands for the
/// paper's shape (its grown storage holds the entries of the fixed layout of that shape).
fn parallel_bytes<T: Real>(threads: usize, bands: usize) -> usize {
    size_of::<Workspace<T, NV, STEPS, LANES>>()
        + threads * size_of::<Sweep<T, NV, STEPS, LANES>>()
        + (bands + 1) * size_of::<Partial<T, NV, STEPS>>()
}

/// Times `runs` full plans of `loaded` from `initial` on `par` by the host's one search
/// ([`dao_engine::plan::search`], [`PLAN_PAIRS`] pairs, the scenario's optimiser settings, see
/// [`scenario`]), within the wall-clock limit `within` if given. The last run's controls are
/// copied into `last_controls` (widened to `f64`) when given.
fn plan<T: Real>(
    loaded: &HostLoaded<'_, T>,
    initial: &HostControls<T>,
    par: &mut HostParallel<T>,
    runs: usize,
    last_controls: Option<&mut HostControls<f64>>,
    within: Option<Duration>,
) -> Result<PlanBench> {
    let core = |e: dao_core::Error| Error::internal(format_args!("bench plan: {e}"));
    let mut found = Box::new(HostSearch::<T>::new());
    let limits = Limits { max_iters: None, time_limit: within, pairs: PLAN_PAIRS };
    let mut times = Vec::with_capacity(runs);
    let mut last = None;
    for _ in 0..runs {
        let mut evaluator = ParallelEvaluator { problem: &loaded.problem, parallel: &mut *par };
        let start = Instant::now();
        let outcome =
            dao_engine::plan::search(&mut found, &mut evaluator, loaded, initial, &limits, &Unwatched, &mut Silent)
                .map_err(core)?;
        times.push(start.elapsed().as_secs_f64());
        last = Some(outcome.report);
    }
    let report = last.ok_or_else(|| Error::internal("bench plan: no run"))?;
    if let Some(out) = last_controls {
        let best = found.best();
        let (vehicles, steps) = (best.vehicles(), best.steps());
        out.reset(vehicles, steps).map_err(core)?;
        for v in 0..vehicles {
            for k in 0..steps {
                let c = best.get(v, k).map_err(core)?;
                out.set(v, k, Control::new(c[0].as_f64(), c[1].as_f64())).map_err(core)?;
            }
        }
    }
    let seconds = median_of(&mut times);
    Ok(PlanBench {
        seconds,
        iterations: report.iterations,
        evaluations: report.evaluations,
        cost: report.value.as_f64(),
        seconds_per_evaluation: seconds / report.evaluations.max(1) as f64,
        status: report.status.name().to_string(),
    })
}

/// The textbook step-major evaluation: the forward pass over the steps for all cells, storing
/// the posterior variance of every step and cell, then the adjoint pass back over the steps.
///
/// It handles sensor schedules and routine sensors but not a growing field (an error). The
/// rollout and the vehicle adjoint are the core's ([`Workspace::rollout`], [`Workspace::finish`]),
/// so the comparison is of the field sweep alone.
///
/// Memory: `(K n + 7 n) * size_of::<T>()` for the history and the per-cell arrays, plus a band
/// partial and a one-lane workspace.
pub struct Naive<T: Real, L: Layout> {
    /// `p+_{k,j}` at `history[k * n + j]`, steps `1..=K`.
    history: Vec<T>,
    /// Per-cell constants: position, `a^2`, `w`, `p0`, `t`.
    zx: Vec<T>,
    zy: Vec<T>,
    a2: Vec<T>,
    w: Vec<T>,
    p0: Vec<T>,
    t: Vec<T>,
    /// The field adjoint `s_j` of the current step (the forward pass's running variance
    /// shares it).
    s: Vec<T>,
    /// The trace term and the position sensitivities.
    partial: Box<PartialIn<T, L>>,
    /// Rollout and vehicle adjoint.
    workspace: Box<WorkspaceIn<T, L, 1>>,
}

impl<T: Real, L: Layout> Naive<T, L> {
    /// Storage for `cells` cells and `steps` steps.
    pub fn new(cells: usize, steps: usize) -> Self {
        let v = || vec![T::ZERO; cells];
        Self {
            history: vec![T::ZERO; cells * steps],
            zx: v(),
            zy: v(),
            a2: v(),
            w: v(),
            p0: v(),
            t: v(),
            s: v(),
            partial: Box::new(PartialIn::new()),
            workspace: Box::new(WorkspaceIn::new()),
        }
    }

    /// Bytes allocated for the paper's shape (the grown storage holds the entries of the fixed
    /// layout of that shape).
    pub fn memory_bytes(&self) -> usize {
        let arrays = self.history.len() + 7 * self.s.len();
        arrays * size_of::<T>() + size_of::<Partial<T, NV, STEPS>>() + size_of::<Workspace<T, NV, STEPS, 1>>()
    }

    /// `J`, its parts and, if `grad` is given, `dJ/du` at `controls`.
    // Written as the textbook loops over step and cell indices, on purpose.
    #[allow(clippy::needless_range_loop)]
    pub fn evaluate(
        &mut self,
        problem: &ProblemIn<'_, T, Fleet<T, L>>,
        controls: &ControlsIn<T, L>,
        grad: Option<&mut ControlsIn<T, L>>,
    ) -> CoreResult<Cost<T>> {
        let (n, steps, forecast) = (problem.grid().cells(), problem.steps(), problem.forecast());
        if problem.growth().is_some() {
            return Err(dao_core::Error::Invalid {
                at: dao_core::Location::field("field.growth"),
                rule: "the naive benchmark sweep does not model a growing field",
            });
        }
        if self.s.len() != n || self.history.len() != n * steps {
            *self = Self::new(n, steps);
        }
        self.workspace.rollout(problem, controls)?;
        let field = problem.field();
        for j in 0..n {
            let z = problem.grid().position(j);
            let a = field.a.at(j, z)?;
            (self.zx[j], self.zy[j]) = (z[0], z[1]);
            self.a2[j] = a * a;
            self.w[j] = field.w.at(j, z)?;
            self.p0[j] = field.p0.at(j, z)?;
            self.t[j] = field.t.at(j, z)?;
        }
        let fleet = problem.fleet();
        let fixed = problem.fixed_sensors();
        let positions = self.workspace.positions();
        // Forward, step-major: the running variance lives in `s` until the adjoint needs it.
        let p = &mut self.s;
        p.copy_from_slice(&self.p0);
        for k in 0..steps {
            let row = &mut self.history[k * n..(k + 1) * n];
            for j in 0..n {
                let mut rho = fixed_information(fixed, k + 1, self.zx[j], self.zy[j]);
                for (i, v) in fleet.iter().enumerate().filter(|(_, v)| v.schedule.active(k + 1)) {
                    let at = positions.row(i)[k];
                    let (dx, dy) = (at[0] - self.zx[j], at[1] - self.zy[j]);
                    rho += v.sensor.information(dx * dx + dy * dy);
                }
                let prior = self.a2[j] * p[j] + self.w[j];
                p[j] = prior / (T::ONE + prior * rho);
                row[j] = p[j];
            }
        }
        let mut trace = T::ZERO;
        for j in 0..n {
            let mut pf = p[j];
            for _ in steps..forecast {
                pf = self.a2[j] * pf + self.w[j];
            }
            trace += self.t[j] * pf;
        }
        self.partial.clear(fleet.len(), steps)?;
        self.partial.trace = trace;
        if grad.is_some() {
            // Backward, step-major, reading the stored history.
            let s = &mut self.s;
            for j in 0..n {
                let mut sj = self.t[j];
                for _ in steps..forecast {
                    sj *= self.a2[j];
                }
                s[j] = sj;
            }
            let two = T::of_f64(2.0);
            let mut d = vec![[T::ZERO; 2]; fleet.len()];
            for k in (0..steps).rev() {
                d.fill([T::ZERO; 2]);
                for j in 0..n {
                    let post = self.history[k * n + j];
                    let before = if k == 0 { self.p0[j] } else { self.history[(k - 1) * n + j] };
                    let prior = self.a2[j] * before + self.w[j];
                    let g = s[j] * post * post;
                    let mut rho = fixed_information(fixed, k + 1, self.zx[j], self.zy[j]);
                    for (i, v) in fleet.iter().enumerate().filter(|(_, v)| v.schedule.active(k + 1)) {
                        let at = positions.row(i)[k];
                        let (dx, dy) = (at[0] - self.zx[j], at[1] - self.zy[j]);
                        let d2 = dx * dx + dy * dy;
                        let phi = v.sensor.information(d2);
                        rho += phi;
                        let w = -(g * two * v.sensor.slope(phi, d2));
                        d[i][0] += w * dx;
                        d[i][1] += w * dy;
                    }
                    let c = T::ONE / (T::ONE + prior * rho);
                    s[j] = s[j] * self.a2[j] * c * c;
                }
                for (i, di) in d.iter().enumerate() {
                    self.partial.d.row_mut(i)[k] = *di;
                }
            }
        }
        self.workspace.finish(problem, controls, &self.partial, grad)
    }
}

/// The information the routine sensors `fixed` add at step `step` about the cell at `(zx, zy)`.
fn fixed_information<T: Real>(fixed: &[FixedSensor<T>], step: usize, zx: T, zy: T) -> T {
    let mut rho = T::ZERO;
    for f in fixed.iter().filter(|f| f.schedule.active(step)) {
        let (dx, dy) = (f.position[0] - zx, f.position[1] - zy);
        rho += f.sensor.information(dx * dx + dy * dy);
    }
    rho
}

#[cfg(test)]
mod tests {
    use super::*;
    use dao_core::controls::Controls;
    use dao_core::preset;
    use dao_core::problem::Problem;
    use dao_core::storage::Fixed;

    /// Controls in the paper's fixed layout.
    type BenchControls<T> = Controls<T, NV, STEPS>;

    /// The paper's problem in the fixed layout.
    type BenchProblem<T> = Problem<'static, T, NV>;

    /// The step-major sweep in the paper's fixed layout.
    type FixedNaive = Naive<f64, Fixed<NV, STEPS>>;

    /// The step-major sweep computes what the core computes: `J` to 1e-12 and the gradient to
    /// 1e-9 of its largest entry in f64, on a small paper problem of every prior.
    #[test]
    fn naive_sweep_agrees_with_the_core() {
        for prior in [Prior::Uniform, Prior::Bumps, Prior::Sum] {
            let problem: BenchProblem<f64> = preset::paper(prior, 0.1, 21, 40).unwrap();
            let mut u = Box::new(BenchControls::<f64>::empty());
            preset::arc_controls(40, &mut u).unwrap();
            let mut ws = Box::new(Workspace::<f64, NV, STEPS, LANES>::new());
            let (mut g_core, mut g_naive) = (Box::new(BenchControls::empty()), Box::new(BenchControls::empty()));
            let core = ws.gradient(&problem, &u, &mut g_core, Maps::default()).unwrap();
            let mut naive = FixedNaive::new(problem.grid().cells(), 40);
            let j_only = naive.evaluate(&problem, &u, None).unwrap();
            let with_grad = naive.evaluate(&problem, &u, Some(&mut g_naive)).unwrap();
            assert_eq!(j_only, with_grad);
            assert!((with_grad.total - core.total).abs() <= 1e-12 * core.total, "{prior:?}: {with_grad:?} {core:?}");
            assert!((with_grad.effort - core.effort).abs() <= 1e-14 * core.effort.max(1.0));
            let scale = g_core.max_abs();
            for v in 0..NV {
                for k in 0..40 {
                    let (a, b) = (g_naive.get(v, k).unwrap(), g_core.get(v, k).unwrap());
                    for c in 0..2 {
                        assert!((a[c] - b[c]).abs() <= 1e-9 * scale, "{prior:?} v{v} k{k}: {} {}", a[c], b[c]);
                    }
                }
            }
        }
    }

    /// The same with a routine sensor: its information enters both sweeps alike.
    #[test]
    fn naive_sweep_agrees_with_routine_sensors() {
        let mut fixed = heapless::Vec::new();
        let sensor = dao_core::sensor::Sensor::camera(0.5, 0.001);
        let every = dao_core::sensor::Schedule::Every { period: 3, offset: 1 };
        fixed.push(FixedSensor { position: [60.0, 40.0], sensor, schedule: every }).unwrap();
        let problem: BenchProblem<f64> =
            preset::paper(Prior::Sum, 1.0, 17, 24).unwrap().with_fixed_sensors(fixed).unwrap();
        let mut u = Box::new(BenchControls::<f64>::empty());
        preset::arc_controls(24, &mut u).unwrap();
        let mut ws = Box::new(Workspace::<f64, NV, STEPS, LANES>::new());
        let (mut g_core, mut g_naive) = (Box::new(BenchControls::empty()), Box::new(BenchControls::empty()));
        let core = ws.gradient(&problem, &u, &mut g_core, Maps::default()).unwrap();
        let naive = FixedNaive::new(problem.grid().cells(), 24).evaluate(&problem, &u, Some(&mut g_naive)).unwrap();
        assert!((naive.total - core.total).abs() <= 1e-12 * core.total, "{naive:?} {core:?}");
        let scale = g_core.max_abs();
        for v in 0..NV {
            for k in 0..24 {
                let (a, b) = (g_naive.get(v, k).unwrap(), g_core.get(v, k).unwrap());
                assert!((a[0] - b[0]).abs().max((a[1] - b[1]).abs()) <= 1e-9 * scale, "v{v} k{k}");
            }
        }
    }

    #[test]
    fn median_takes_the_middle() {
        assert_eq!(median_of(&mut [3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median_of(&mut [4.0, 1.0, 2.0, 3.0]), 2.5);
        assert!(median_of(&mut []).is_nan());
    }

    /// A summary with made-up timings: one thread, both builds, a start-up row.
    fn made_up() -> BenchSummary {
        let config = |avx2: bool, j: f64, grad: f64| CellMajorBench {
            threads: 1,
            avx2,
            j_seconds: j,
            gradient_seconds: grad,
            j_speedup: 1.0,
            gradient_speedup: 1.0,
            memory_bytes: 1,
            memory_ratio: 1.0,
            cost: 1.0,
            cost_difference: 0.0,
            plan: None,
        };
        let naive =
            NaiveBench { j_seconds: 0.08, gradient_seconds: 0.16, memory_bytes: 1, history_bytes: 1, cost: 1.0 };
        let precisions = vec![
            PrecisionBench {
                precision: "f32",
                naive: naive.clone(),
                cell_major: vec![config(false, 0.004, 0.0045), config(true, 0.002, 0.0025)],
            },
            PrecisionBench {
                precision: "f64",
                naive,
                cell_major: vec![config(false, 0.01, 0.03), config(true, 0.005, 0.012)],
            },
        ];
        let startup = startup::StartupBench {
            scenario: "paper",
            runs: 5,
            process_seconds: 0.021,
            in_process_seconds: 0.0125,
            difference_seconds: 0.0085,
        };
        let targets = targets(true, &precisions, Some(&startup), None);
        BenchSummary {
            problem: BenchCase {
                grid: GRID,
                cells: GRID * GRID,
                steps: STEPS,
                vehicles: NV,
                prior: "bumps",
                beta: 0.1,
            },
            runs: 5,
            plan_runs: 0,
            avx2: true,
            precisions,
            startup: Some(startup),
            peer: None,
            ensemble: None,
            replans: None,
            targets,
        }
    }

    /// The targets take the one-thread AVX2 medians and say plainly which are missed.
    #[test]
    fn targets_compare_the_headline_medians() {
        let s = made_up();
        let find = |what: &str| s.targets.iter().find(|t| t.what.starts_with(what)).unwrap();
        let t = find("f32 J+gradient, 1 thread");
        assert!((t.measured - 2.5).abs() < 1e-12 && t.met);
        let t = find("f32 J+gradient portable / AVX2");
        assert!((t.measured - 1.8).abs() < 1e-12 && !t.met);
        let t = find("f64 J+gradient / J");
        assert!((t.measured - 2.4).abs() < 1e-12 && !t.met);
        let t = find("start-up");
        assert!((t.measured - 8.5).abs() < 1e-9 && !t.met);
        assert_eq!(s.targets.len(), 7);
        let text = table::render(&s);
        assert!(
            text.contains("f64 cell-major") && text.contains("NO") && text.contains("difference 8.50 ms"),
            "{text}"
        );
    }

    #[test]
    fn memory_counts_the_history() {
        let n = Naive::<f32, Grown>::new(100, 30);
        assert!(n.memory_bytes() > 100 * 30 * 4);
        assert!(parallel_bytes::<f32>(2, 1) > parallel_bytes::<f32>(1, 1));
    }
}

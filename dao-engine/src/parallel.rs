//! Evaluating `J` and its gradient on several threads, with AVX2 where the processor has it,
//! giving the same bits as the core's sequential evaluation.
//!
//! The grid is cut into the core's fixed bands of [`BAND_CELLS`] cells, and each band's
//! [`Partial`] goes to its own slot. The calling thread and the workers of a pool (started by the
//! first evaluation that needs them and kept as long as this storage) each take the next band
//! nobody has taken and sweep it with their own [`Sweep`] scratch, so a worker that wakes late
//! takes fewer bands; a replan's evaluations last a fraction of a millisecond, about what it
//! costs to start and join a thread, so no thread is started per evaluation. The partials are
//! then added in band order, exactly as
//! [`Workspace::gradient`](dao_core::workspace::Workspace::gradient) adds them, so which thread
//! swept a band changes no bit and the result does not depend on the thread count. One thread
//! adds each band's partial as soon as it is swept, in the same order, and so needs one partial
//! in all. The per-band work runs in a function compiled for
//! AVX2 when the processor reports it at run time: with the same lane count `B` every lane
//! does the same IEEE operations in the same order either way (Rust never fuses a multiply and
//! an add on its own), so AVX2 changes the speed, not the bits.
//!
//! With a [`Split`] set ([`Parallel::set_split`]), this process sweeps only its own contiguous
//! range of bands ([`Parallel::evaluate_split`]), keeping each band's partial packed
//! ([`Layout`]), and the split's ordered fold adds them to the running sum of the earlier
//! processes' bands: the same additions in the same order, so the same bits for any number of
//! processes.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Mutex, PoisonError};
use std::time::{Duration, Instant};

use dao_core::controls::ControlsIn;
use dao_core::optimize::{Budget, Unlimited};
use dao_core::plan::Evaluator;
use dao_core::problem::ProblemIn;
use dao_core::storage::{Fleet, Table};
use dao_core::sweep::{BAND_CELLS, Maps, PartialIn, SweepIn};
use dao_core::workspace::{Cost, WorkspaceIn, sweep_bands};
use dao_core::{Error, Real, Result};

use dao_ensemble::split::Split;

/// Evaluation storage for one problem size class: a workspace for the rollout and the vehicle
/// adjoint, one sweep scratch per thread, one partial per band (one in all on one thread).
pub struct Parallel<T: Real, L: dao_core::storage::Layout, const B: usize> {
    workspace: Box<WorkspaceIn<T, L, B>>,
    sweeps: Vec<Box<SweepIn<T, L, B>>>,
    partials: Vec<Box<PartialIn<T, L>>>,
    total: Box<PartialIn<T, L>>,
    avx2: bool,
    split: Option<Box<dyn Split<T>>>,
    /// This process's band partials, packed ([`Layout`]), with a split.
    packed: Vec<T>,
    /// The worker threads (one fewer than the threads), started by the first evaluation that
    /// needs them and kept until the thread count changes.
    pool: Option<rayon::ThreadPool>,
}

impl<T: Real, L: dao_core::storage::Layout, const B: usize> Parallel<T, L, B> {
    /// Storage for `threads >= 1` threads (0 is taken as 1).
    pub fn new(threads: usize) -> Self {
        let threads = threads.max(1);
        Self {
            workspace: Box::default(),
            sweeps: (0..threads).map(|_| Box::default()).collect(),
            partials: Vec::new(),
            total: Box::default(),
            avx2: detect_avx2(),
            split: None,
            packed: Vec::new(),
            pool: None,
        }
    }

    /// Evaluates on `threads >= 1` threads from now on (0 is taken as 1), keeping the
    /// workspace and the partials: only sweep scratch is added or dropped.
    pub fn set_threads(&mut self, threads: usize) {
        let threads = threads.max(1);
        if threads != self.sweeps.len() {
            self.pool = None;
        }
        self.sweeps.truncate(threads);
        while self.sweeps.len() < threads {
            self.sweeps.push(Box::default());
        }
    }

    /// Number of threads used.
    pub fn threads(&self) -> usize {
        self.sweeps.len()
    }

    /// Whether the band sweeps run the AVX2 build.
    pub fn uses_avx2(&self) -> bool {
        self.avx2
    }

    /// Forces the portable (baseline) build of the band sweep, for comparisons.
    pub fn set_avx2(&mut self, on: bool) {
        self.avx2 = on && detect_avx2();
    }

    /// Shares the bands with other processes through `split` from now on (`None`: this
    /// process sweeps every band). Per-cell maps and budgets are then not available: each
    /// process has only its own bands' cells, and the processes must agree on every stop.
    pub fn set_split(&mut self, split: Option<Box<dyn Split<T>>>) {
        self.split = split;
        if self.split.is_none() {
            self.packed = Vec::new();
        }
    }

    /// The workspace of the last evaluation (its rollout: positions and states).
    pub fn workspace(&self) -> &WorkspaceIn<T, L, B> {
        &self.workspace
    }

    /// `J`, its parts and, if `grad` is given, `dJ/du`; fills the given per-cell maps (one entry
    /// per cell). Same bits as the core's sequential evaluation with `B` lanes
    /// ([`WorkspaceIn::evaluate`] without the gradient, [`WorkspaceIn::gradient`] with it).
    /// Named as the ensemble engine's [`dao_ensemble::Ensemble::run`], which takes the same
    /// arguments.
    pub fn run(
        &mut self,
        problem: &ProblemIn<'_, T, Fleet<T, L>>,
        controls: &ControlsIn<T, L>,
        grad: Option<&mut ControlsIn<T, L>>,
        maps: Maps<'_, T>,
    ) -> Result<Cost<T>> {
        self.run_within(problem, controls, grad, maps, &mut Unlimited)
    }

    /// [`Self::run`], stopping with [`Error::Interrupted`] when `budget` runs out part way.
    /// The calling thread polls `budget` before each band it takes but band 0; when it fires it
    /// raises a flag that the other threads read before each of their bands, so every thread
    /// stops within one band. When the budget never fires the
    /// bits are those of [`Self::run`].
    pub fn run_within(
        &mut self,
        problem: &ProblemIn<'_, T, Fleet<T, L>>,
        controls: &ControlsIn<T, L>,
        grad: Option<&mut ControlsIn<T, L>>,
        maps: Maps<'_, T>,
        budget: &mut dyn Budget,
    ) -> Result<Cost<T>> {
        maps.check(problem.grid().cells())?;
        if self.split.is_some() {
            if maps.forecast.is_some() || maps.sensitivity.is_some() {
                return Err(Error::Invalid {
                    at: dao_core::error::Location::field("maps"),
                    rule: "per-cell maps need every band on this process (no split)",
                });
            }
            return self.evaluate_split(problem, controls, grad);
        }
        self.workspace.rollout(problem, controls)?;
        let bands = problem.grid().band_count(BAND_CELLS);
        let threads = self.sweeps.len().min(bands).max(1);
        if threads == 1 {
            return self.sequential(problem, controls, grad, maps, budget);
        }
        while self.partials.len() < bands {
            self.partials.push(Box::default());
        }
        let gradient = grad.is_some();
        let mut forecast = split(maps.forecast, bands);
        let mut sensitivity = split(maps.sensitivity, bands);
        let positions = self.workspace.positions();
        let avx2 = self.avx2;
        let jobs = self.partials.iter_mut().take(bands).zip(forecast.iter_mut()).zip(sensitivity.iter_mut());
        let jobs = jobs.enumerate().map(|(b, ((partial, f), s))| (b, (partial, f.take(), s.take()))).collect();
        let mut poll = || budget.exhausted();
        let pool = workers(&mut self.pool, self.sweeps.len())?;
        share(pool, self.sweeps.iter_mut(), jobs, &mut poll, |sweep, b, (partial, forecast, sensitivity)| {
            let range = problem.grid().band(b, BAND_CELLS);
            let mut maps = Maps { forecast, sensitivity };
            band(avx2, sweep, problem, positions, range, gradient, &mut maps, partial)
        })?;
        self.finish(problem, controls, bands, grad)
    }

    /// The evaluation on this thread alone: the core's [`sweep_bands`] (the band loop of the
    /// core's own evaluation) with this host's band sweep, one partial in memory instead of one
    /// per band; the additions are those of [`Self::finish`] in the same order, so the same bits.
    /// Polls `budget` before every band but band 0.
    fn sequential(
        &mut self,
        problem: &ProblemIn<'_, T, Fleet<T, L>>,
        controls: &ControlsIn<T, L>,
        grad: Option<&mut ControlsIn<T, L>>,
        mut maps: Maps<'_, T>,
        budget: &mut dyn Budget,
    ) -> Result<Cost<T>> {
        if self.partials.is_empty() {
            self.partials.push(Box::default());
        }
        if self.sweeps.is_empty() {
            self.sweeps.push(Box::default());
        }
        let gradient = grad.is_some();
        let avx2 = self.avx2;
        let (sweep, positions) = (&mut self.sweeps[0], self.workspace.positions());
        sweep_bands(problem, &mut maps, &mut self.total, &mut self.partials[0], budget, |range, maps, out| {
            band(avx2, sweep, problem, positions, range, gradient, maps, out)
        })?;
        self.workspace.finish(problem, controls, &self.total, grad)
    }

    /// The evaluation of this process's bands with the split set: the bands are swept on the
    /// threads (each taking the next band nobody has taken, with its own partial), each band's
    /// partial packed into [`Self::packed`] ([`Layout`]: the trace and, with the gradient, the
    /// sensitivities, so memory and messages follow the problem, not the capacities), then the
    /// split's fold adds them in band order after the earlier processes' bands. Adding packed
    /// values is [`Partial::add`] component by component, so the bits are those of one process.
    fn evaluate_split(
        &mut self,
        problem: &ProblemIn<'_, T, Fleet<T, L>>,
        controls: &ControlsIn<T, L>,
        grad: Option<&mut ControlsIn<T, L>>,
    ) -> Result<Cost<T>> {
        self.workspace.rollout(problem, controls)?;
        let bands = problem.grid().band_count(BAND_CELLS);
        let Some(split) = self.split.as_mut() else {
            return Err(Error::Invalid { at: dao_core::error::Location::field("split"), rule: "a split is set" });
        };
        let own = split.bands(bands);
        let (vehicles, steps) = (problem.fleet().len(), problem.steps());
        let gradient = grad.is_some();
        let layout = Layout { vehicles, steps, gradient };
        let values = layout.values();
        self.packed.clear();
        self.packed.resize(own.len() * values, T::ZERO);
        let threads = self.sweeps.len().min(own.len()).max(1);
        while self.partials.len() < threads {
            self.partials.push(Box::default());
        }
        let jobs = self.packed.chunks_exact_mut(values).enumerate().map(|(i, out)| (own.start + i, out)).collect();
        let (positions, avx2) = (self.workspace.positions(), self.avx2);
        let pool = workers(&mut self.pool, self.sweeps.len());
        let scratch = self.sweeps.iter_mut().zip(self.partials.iter_mut());
        let failure = pool
            .and_then(|pool| {
                share(pool, scratch, jobs, &mut || false, |(sweep, partial), b, out: &mut [T]| {
                    let range = problem.grid().band(b, BAND_CELLS);
                    band(avx2, sweep, problem, positions, range, gradient, &mut Maps::default(), partial)?;
                    layout.pack(partial, out);
                    Ok(())
                })
            })
            .err();
        let packed = &self.packed;
        let mut local = |state: &mut [T]| {
            for partial in packed.chunks_exact(values) {
                for (s, x) in state.iter_mut().zip(partial) {
                    *s += *x;
                }
            }
        };
        let mut state = vec![T::ZERO; values];
        let folded = split.fold(&mut state, &mut local, failure.as_ref().map(|e| e as &dyn std::fmt::Display));
        if let Some(own_error) = failure {
            return Err(own_error);
        }
        folded.map_err(|_| Error::NonFiniteResult { stage: "another MPI rank's evaluation" })?;
        self.total.clear(vehicles, steps)?;
        layout.unpack(&state, &mut self.total);
        self.workspace.finish(problem, controls, &self.total, grad)
    }

    /// Adds the band partials in band order and completes the evaluation.
    fn finish(
        &mut self,
        problem: &ProblemIn<'_, T, Fleet<T, L>>,
        controls: &ControlsIn<T, L>,
        bands: usize,
        grad: Option<&mut ControlsIn<T, L>>,
    ) -> Result<Cost<T>> {
        let (vehicles, steps) = (problem.fleet().len(), problem.steps());
        self.total.clear(vehicles, steps)?;
        for partial in self.partials.iter().take(bands) {
            self.total.add(partial, vehicles, steps);
        }
        self.workspace.finish(problem, controls, &self.total, grad)
    }
}

/// How a [`Partial`] of `vehicles x steps` is laid out as the values a split's fold carries:
/// the trace, then (with the gradient) `d[i][k][c]` vehicle by vehicle, step by step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Layout {
    /// Vehicles of the problem.
    pub vehicles: usize,
    /// Steps `K` of the problem.
    pub steps: usize,
    /// Whether the sensitivities are carried (evaluations with the gradient).
    pub gradient: bool,
}

impl Layout {
    /// Values per message: `1 + 2 x vehicles x steps` with the gradient, else 1.
    pub fn values(&self) -> usize {
        1 + if self.gradient { 2 * self.vehicles * self.steps } else { 0 }
    }

    /// Copies `state` (laid out as [`Self::values`] says) into `total`.
    fn unpack<T: Real, L: dao_core::storage::Layout>(&self, state: &[T], total: &mut PartialIn<T, L>) {
        let Some((trace, d)) = state.split_first() else { return };
        total.trace = *trace;
        if self.gradient {
            let steps = self.steps;
            for (i, ds) in d.chunks_exact(2 * steps.max(1)).enumerate().take(self.vehicles) {
                for (x, y) in total.d.row_mut(i).iter_mut().take(steps).zip(ds.chunks_exact(2)) {
                    *x = [y[0], y[1]];
                }
            }
        }
    }

    /// Copies `total` into `state` (laid out as [`Self::values`] says).
    fn pack<T: Real, L: dao_core::storage::Layout>(&self, total: &PartialIn<T, L>, state: &mut [T]) {
        let Some((trace, d)) = state.split_first_mut() else { return };
        *trace = total.trace;
        if self.gradient {
            let steps = self.steps;
            for (i, ds) in d.chunks_exact_mut(2 * steps.max(1)).enumerate().take(self.vehicles) {
                for (x, y) in total.d.row(i).iter().take(steps).zip(ds.chunks_exact_mut(2)) {
                    y.copy_from_slice(x);
                }
            }
        }
    }
}

/// A problem bound to a [`Parallel`], as the planner's [`Evaluator`].
pub struct ParallelEvaluator<'p, 'a, T: Real, L: dao_core::storage::Layout, const B: usize> {
    /// The problem.
    pub problem: &'p ProblemIn<'a, T, Fleet<T, L>>,
    /// Where it is evaluated.
    pub parallel: &'p mut Parallel<T, L, B>,
}

impl<T: Real, L: dao_core::storage::Layout, const B: usize> Evaluator<T, L> for ParallelEvaluator<'_, '_, T, L, B> {
    fn evaluate(&mut self, controls: &ControlsIn<T, L>, grad: Option<&mut ControlsIn<T, L>>) -> Result<Cost<T>> {
        self.parallel.run(self.problem, controls, grad, Maps::default())
    }

    fn evaluate_within(
        &mut self,
        controls: &ControlsIn<T, L>,
        grad: Option<&mut ControlsIn<T, L>>,
        budget: &mut dyn Budget,
    ) -> Result<Cost<T>> {
        self.parallel.run_within(self.problem, controls, grad, Maps::default(), budget)
    }
}

/// The pool of `threads - 1` workers in `pool` (an evaluation may use fewer), started now if it
/// is not there yet (`None` for one thread).
fn workers(pool: &mut Option<rayon::ThreadPool>, threads: usize) -> Result<Option<&rayon::ThreadPool>> {
    if threads < 2 {
        return Ok(None);
    }
    if pool.as_ref().is_none_or(|p| p.current_num_threads() != threads - 1) {
        let built = rayon::ThreadPoolBuilder::new()
            .num_threads(threads - 1)
            .thread_name(|i| format!("dao-sweep-{}", i + 1))
            .build()
            .map_err(|_| Error::Invalid {
                at: dao_core::error::Location::field("threads"),
                rule: "the operating system must start this many worker threads",
            })?;
        *pool = Some(built);
    }
    Ok(pool.as_ref())
}

/// How long this thread spins for the workers' last jobs before it sleeps until they end: a
/// sleeping thread takes some ten microseconds to wake, a twentieth of a replan's evaluation.
const SPIN: Duration = Duration::from_micros(200);

/// Does `work(scratch, band, job)` for every `(band, job)` of `jobs` on this thread and the
/// workers of `pool` (this thread alone without one): each thread, with its own item of
/// `scratch` (one per thread), takes the next job nobody has taken, so a worker that starts late
/// or runs slow takes fewer. Which thread does a job changes no bit: each job writes only its
/// own output. This thread calls `poll` before every job but band 0's; when it returns `true`
/// (or any job fails) the other threads stop before their next job too, and the result is
/// [`Error::Interrupted`] naming the band not swept. Returns the error of the earliest failed
/// job. A worker that panicked is a bug: its panic is carried on to this thread, where the
/// command's own panic handling reports it as one (see `engine::stack`).
fn share<S: Send, J: Send>(
    pool: Option<&rayon::ThreadPool>,
    scratch: impl Iterator<Item = S>,
    jobs: Vec<(usize, J)>,
    poll: &mut dyn FnMut() -> bool,
    work: impl Fn(&mut S, usize, J) -> Result<()> + Sync,
) -> Result<()> {
    let bands = jobs.last().map_or(0, |(b, _)| b + 1);
    let slots: Vec<(usize, Mutex<Option<J>>)> = jobs.into_iter().map(|(b, j)| (b, Mutex::new(Some(j)))).collect();
    let next = AtomicUsize::new(0);
    let stop = AtomicBool::new(false);
    let failures: Mutex<Vec<(usize, Error)>> = Mutex::new(Vec::new());
    let take = |state: &mut S, poll: &mut dyn FnMut() -> bool| loop {
        let Some((b, slot)) = slots.get(next.fetch_add(1, Ordering::Relaxed)) else { return };
        let job = slot.lock().unwrap_or_else(PoisonError::into_inner).take();
        let Some(job) = job else { continue };
        let outcome = if *b > 0 && poll() { Err(Error::Interrupted { band: *b, bands }) } else { work(state, *b, job) };
        if let Err(e) = outcome {
            stop.store(true, Ordering::Relaxed);
            failures.lock().unwrap_or_else(PoisonError::into_inner).push((*b, e));
            return;
        }
    };
    let mut scratch = scratch;
    let mine = scratch.next();
    let done = AtomicUsize::new(0);
    let mut own_poll = || {
        let out = poll() || stop.load(Ordering::Relaxed);
        stop.fetch_or(out, Ordering::Relaxed);
        out
    };
    match pool {
        None => {
            if let Some(mut state) = mine {
                take(&mut state, &mut own_poll);
            }
        }
        Some(pool) => pool.in_place_scope(|scope| {
            let mut spawned = 0;
            for mut state in scratch.take(pool.current_num_threads()) {
                let (take, stop, done) = (&take, &stop, &done);
                scope.spawn(move |_| {
                    take(&mut state, &mut || stop.load(Ordering::Relaxed));
                    done.fetch_add(1, Ordering::Release);
                });
                spawned += 1;
            }
            if let Some(mut state) = mine {
                take(&mut state, &mut own_poll);
            }
            let waiting = Instant::now();
            while done.load(Ordering::Acquire) < spawned && waiting.elapsed() < SPIN {
                std::hint::spin_loop();
            }
        }),
    }
    let failures = failures.into_inner().unwrap_or_else(PoisonError::into_inner);
    failures.into_iter().min_by_key(|(b, _)| *b).map_or(Ok(()), |(_, e)| Err(e))
}

/// Cuts a per-cell map into per-band pieces (`None` for every band when there is no map).
fn split<T>(map: Option<&mut [T]>, bands: usize) -> Vec<Option<&mut [T]>> {
    match map {
        Some(m) => m.chunks_mut(BAND_CELLS).map(Some).collect(),
        None => (0..bands).map(|_| None).collect(),
    }
}

/// Whether this processor runs AVX2.
fn detect_avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// One band, in the AVX2 build when `avx2` is set (and detected), else the portable build.
#[allow(clippy::too_many_arguments)]
fn band<T: Real, L: dao_core::storage::Layout, const B: usize>(
    avx2: bool,
    sweep: &mut SweepIn<T, L, B>,
    problem: &ProblemIn<'_, T, Fleet<T, L>>,
    positions: &dao_core::sweep::Positions<T, L>,
    range: std::ops::Range<usize>,
    gradient: bool,
    maps: &mut Maps<'_, T>,
    out: &mut PartialIn<T, L>,
) -> Result<()> {
    #[cfg(target_arch = "x86_64")]
    if avx2 {
        // SAFETY: `avx2` is only true when the processor reported AVX2 at run time.
        return unsafe { band_avx2(sweep, problem, positions, range, gradient, maps, out) };
    }
    let _ = avx2;
    sweep.band(problem, positions, range, gradient, maps, out)
}

/// [`Sweep::band`] compiled with AVX2 enabled (the core's sweep is inlined into it).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[allow(clippy::too_many_arguments)]
fn band_avx2<T: Real, L: dao_core::storage::Layout, const B: usize>(
    sweep: &mut SweepIn<T, L, B>,
    problem: &ProblemIn<'_, T, Fleet<T, L>>,
    positions: &dao_core::sweep::Positions<T, L>,
    range: std::ops::Range<usize>,
    gradient: bool,
    maps: &mut Maps<'_, T>,
    out: &mut PartialIn<T, L>,
) -> Result<()> {
    sweep.band(problem, positions, range, gradient, maps, out)
}

//! `J` and `dJ/du` over an ensemble factor (docs/math.md section 7, "The filter in m x m" and
//! "The gradient"), as a dao-core [`Evaluator`], so dao-core's planner runs on it unchanged.
//!
//! One evaluation:
//! 1. dao-core's rollout of every vehicle ([`Workspace::rollout`]);
//! 2. pass 1, forward in `k`: `C = I + sum_k E_k^T diag(rho_k) E_k`, where `rho_{k,j}` is the
//!    information about cell `j` of the sensors active at step `k` (vehicles at their rolled-out
//!    positions, and the fixed sensors);
//! 3. `C^-1` by Cholesky, `J_field = trace(Q C^-1)` with `Q = E_F^T diag(t) E_F` (made once);
//! 4. for the gradient, pass 2, forward in `k` again: `S = C^-1 Q C^-1`, `s_{k,j} = e_{k,j}^T S
//!    e_{k,j}` (`= -dJ/drho_{k,j}`), and each vehicle's position sensitivity
//!    `d_k = sum_j -s_{k,j} dphi/dx(x_k, z_j)`;
//! 5. dao-core's vehicle adjoint and costs ([`Workspace::finish`]).
//!
//! Cells are taken in fixed bands of [`BAND_CELLS`]; each band's partial `C` and partial
//! sensitivities are kept apart and added in band order, so the bits do not depend on how many
//! threads ran the bands; with a [`Split`] ([`Ensemble::run_split`], [`Shared`]) this process sweeps
//! only its own bands and the split folds them in order across processes, with the same bits
//! for any process count. The model behind `E_k` must have no process noise (`W = 0`); the
//! problem's diagonal field contributes only its target weights `t`.

use std::ops::Range;

use dao_core::Real;
use dao_core::controls::ControlsIn;
use dao_core::plan::Evaluator;
use dao_core::problem::ProblemIn;
use dao_core::sensor::{Radial, Sensor};
use dao_core::storage::{Fleet, Layout, Table};
use dao_core::sweep::PartialIn;
use dao_core::sweep::position;
use dao_core::workspace::{Cost, WorkspaceIn};

use crate::cholesky;
use crate::error::{Error, Result};
use crate::factor::Source;
use crate::kernel;
use crate::localisation::Localisation;
use crate::split::Split;

mod local;

/// Cells per band (the unit of work of a thread and of the fixed-order reduction).
pub const BAND_CELLS: usize = 256;

/// Per-cell maps an evaluation can fill (each `cells` long, in grid order).
#[derive(Debug, Default)]
pub struct Maps<'m, T> {
    /// Forecast variance `pF_j = e_{F,j}^T C^-1 e_{F,j}` (field unit²).
    pub forecast: Option<&'m mut [T]>,
    /// Sensitivity at the first step, `s_{1,j} = -dJ/drho_{1,j}`: how much `J` falls per unit
    /// of information about cell `j` measured at step 1 (field unit² per unit of information).
    pub sensitivity: Option<&'m mut [T]>,
}

/// The ensemble evaluator of one problem over one factor, with the storage it borrows.
pub struct Ensemble<'w, 'p, 'a, 's, T: Real, S: Source<T> + ?Sized, L: Layout, const B: usize> {
    problem: &'p ProblemIn<'a, T, Fleet<T, L>>,
    source: &'s S,
    workspace: &'w mut WorkspaceIn<T, L, B>,
    total: &'w mut PartialIn<T, L>,
    /// `Q = E_F^T diag(t) E_F`, `m x m` row-major.
    q: Vec<f64>,
    threads: usize,
    failure: Option<Error>,
    /// The localisation, when set ([`Ensemble::localise`]).
    local: Option<local::Local<T>>,
}

/// What one band's pass-2 work leaves: `d[i * K + k - 1]` of its cells, and `s_{1,j}` if asked.
struct BandD<T> {
    d: Vec<[T; 2]>,
    first: Vec<T>,
}

/// Per-thread buffers.
struct Scratch<T> {
    read: Vec<T>,
    e: Vec<T>,
    we: Vec<T>,
    s: Vec<T>,
    rho: Vec<T>,
    /// The band's cell positions, x and y.
    zx: Vec<T>,
    zy: Vec<T>,
}

impl<T: Real> Scratch<T> {
    fn new(m: usize, mp: usize) -> Self {
        let cells = BAND_CELLS;
        Self {
            read: vec![T::ZERO; cells * m],
            e: vec![T::ZERO; cells * mp],
            we: vec![T::ZERO; cells * mp],
            s: vec![T::ZERO; cells],
            rho: vec![T::ZERO; cells],
            zx: Vec::with_capacity(cells),
            zy: Vec::with_capacity(cells),
        }
    }

    /// Fills the cell positions of `range`.
    fn locate(&mut self, grid: &dao_core::grid::Grid<T>, range: Range<usize>) {
        self.zx.clear();
        self.zy.clear();
        for j in range {
            let z = grid.position(j);
            self.zx.push(z[0]);
            self.zy.push(z[1]);
        }
    }
}

impl<'w, 'p, 'a, 's, T, S, L: Layout, const B: usize> Ensemble<'w, 'p, 'a, 's, T, S, L, B>
where
    T: Real + Send + Sync,
    S: Source<T> + ?Sized,
{
    /// An evaluator of `problem` over `source` on `threads` threads (at least 1), with the
    /// caller's `workspace` (for the rollout and the adjoint) and `total` (the summed band
    /// sensitivities). Computes `Q` from the problem's target weights and `E_F`.
    ///
    /// # Errors
    ///
    /// [`Error::Shape`] when the factor's cells differ from the grid's, it holds fewer steps
    /// than `K`, or its forecast step is not the problem's `F`; [`Error::Parameter`] for a
    /// problem with process noise (`w > 0` in some cell) or logistic growth, which the factor
    /// form cannot represent; the source's read errors.
    pub fn new(
        problem: &'p ProblemIn<'a, T, Fleet<T, L>>,
        source: &'s S,
        workspace: &'w mut WorkspaceIn<T, L, B>,
        total: &'w mut PartialIn<T, L>,
        threads: usize,
    ) -> Result<Self> {
        let shape = source.shape();
        let grid = problem.grid();
        let cells = grid.cells();
        if shape.cells != cells {
            return Err(Error::Shape {
                what: "ensemble factor cells vs grid cells",
                expected: cells,
                got: shape.cells,
            });
        }
        if shape.steps < problem.steps() {
            return Err(Error::MissingStep { step: problem.steps(), available: shape.steps });
        }
        if shape.forecast != problem.forecast() {
            return Err(Error::Shape {
                what: "ensemble forecast step vs F",
                expected: problem.forecast(),
                got: shape.forecast,
            });
        }
        if problem.growth().is_some() {
            return Err(Error::Parameter { what: "logistic growth (unsupported by the ensemble form)", value: 1.0 });
        }
        let field = problem.field();
        let m = shape.members;
        let mut q = vec![0.0; m * m];
        let mut rows = vec![T::ZERO; BAND_CELLS * m];
        for b in 0..grid.band_count(BAND_CELLS) {
            let range = grid.band(b, BAND_CELLS);
            let rows = &mut rows[..range.len() * m];
            source.forecast(range.clone(), rows)?;
            for (j, e) in range.zip(rows.chunks_exact(m)) {
                let z = grid.position(j);
                let w = field.w.at(j, z)?.as_f64();
                if w != 0.0 {
                    return Err(Error::Parameter { what: "process noise w (the ensemble form needs w = 0)", value: w });
                }
                let t = field.t.at(j, z)?.as_f64();
                if t == 0.0 {
                    continue;
                }
                for r in 0..m {
                    let tr = t * e[r].as_f64();
                    for c in r..m {
                        q[r * m + c] += tr * e[c].as_f64();
                    }
                }
            }
        }
        for r in 0..m {
            for c in 0..r {
                q[r * m + c] = q[c * m + r];
            }
        }
        Ok(Self { problem, source, workspace, total, q, threads: threads.max(1), failure: None, local: None })
    }

    /// Localises every later evaluation with `localisation` (docs/math.md section 7,
    /// "Localisation": one local analysis per target cell, the taper following the flow back
    /// from `F`), or, with `None`, evaluates with the one global `C` again.
    ///
    /// # Errors
    ///
    /// [`Error::Shape`] for a per-cell current whose entries are not the grid's cells; the
    /// problem's errors reading its target weights.
    pub fn localise(&mut self, localisation: Option<Localisation>) -> Result<()> {
        self.local = localisation.map(|l| local::Local::<T>::new::<L>(l, self.problem)).transpose()?;
        Ok(())
    }

    /// The localisation in use, if any.
    pub fn localisation(&self) -> Option<&Localisation> {
        self.local.as_ref().map(|l| &l.localisation)
    }

    /// Sets the number of threads (at least 1); the results do not depend on it.
    pub fn set_threads(&mut self, threads: usize) {
        self.threads = threads.max(1);
    }

    /// `out` as the [`Evaluator`] trait returns it: dao-core's errors pass through; an error
    /// of the ensemble's own becomes [`dao_core::Error::NonFiniteResult`] at stage
    /// `"ensemble evaluation"` and is kept for [`Self::take_failure`].
    fn keep_failure(&mut self, out: Result<Cost<T>>) -> dao_core::Result<Cost<T>> {
        out.map_err(|e| match e {
            Error::Core(core) => core,
            other => {
                self.failure = Some(other);
                dao_core::Error::NonFiniteResult { stage: "ensemble evaluation" }
            }
        })
    }

    /// The ensemble error that stopped the last evaluation run through the [`Evaluator`] trait
    /// (which can only return dao-core's errors), if any; taking it clears it.
    pub fn take_failure(&mut self) -> Option<Error> {
        self.failure.take()
    }

    /// Bytes of the engine's own storage at its largest during an evaluation, beyond the factor
    /// and the lent workspace: the per-band partials of pass 1 (`mp x mp` each) or pass 2
    /// (`2 K` per vehicle each), whichever is larger, the per-thread scratch, and the `m x m`
    /// matrices in `f64` (`Q`, `C`, `C^-1`, `S` and two products). `O(n m^2 / BAND_CELLS + m^2)`.
    pub fn memory_bytes(&self) -> usize {
        let m = self.source.shape().members;
        let mp = kernel::padded(m);
        let bands = self.problem.grid().band_count(BAND_CELLS);
        let t = core::mem::size_of::<T>();
        let pass1 = bands * mp * mp * t;
        let pass2 = bands * self.problem.fleet().len() * self.problem.steps() * 2 * t + self.problem.grid().cells() * t;
        let threads = self.threads.min(bands).max(1);
        let scratch = threads * (BAND_CELLS * (m + 2 * mp + 4) * t);
        let (held, per_thread) = self
            .local
            .as_ref()
            .map_or((0, 0), |l| l.memory_bytes(m, self.problem.grid().cells(), self.problem.steps()));
        pass1.max(pass2) + scratch + 6 * m * m * 8 + 2 * mp * mp * t + held + self.threads * per_thread
    }

    /// The workspace of the last evaluation (its rollout: states and positions).
    pub fn workspace(&self) -> &WorkspaceIn<T, L, B> {
        self.workspace
    }

    /// `J`, its parts and, if `grad` is given, `dJ/du` at `controls`; fills the maps given.
    ///
    /// # Errors
    ///
    /// dao-core's rollout and adjoint errors (shapes, non-finite controls or results);
    /// [`Error::Shape`] for maps of the wrong length; [`Error::NotPositiveDefinite`] if `C`
    /// overflowed; the source's read errors.
    pub fn run(
        &mut self,
        controls: &ControlsIn<T, L>,
        grad: Option<&mut ControlsIn<T, L>>,
        maps: Maps<'_, T>,
    ) -> Result<Cost<T>> {
        self.run_split(controls, grad, maps, None)
    }

    /// [`Self::run`] sweeping only the bands of `split` and folding them across processes
    /// through it (see [`crate::split`]); the same bits as [`Self::run`] for any split. Maps
    /// need every band, so they are refused with a split.
    ///
    /// # Errors
    ///
    /// As [`Self::run`]; [`Error::Parameter`] for maps with a split; [`Error::Elsewhere`] when
    /// another process failed.
    pub fn run_split(
        &mut self,
        controls: &ControlsIn<T, L>,
        grad: Option<&mut ControlsIn<T, L>>,
        maps: Maps<'_, T>,
        mut split: Option<&mut (dyn Split<T> + '_)>,
    ) -> Result<Cost<T>> {
        if split.is_some() && (maps.forecast.is_some() || maps.sensitivity.is_some()) {
            return Err(Error::Parameter {
                what: "per-cell maps with a split (each process has its own cells)",
                value: 0.0,
            });
        }
        let cells = self.problem.grid().cells();
        for map in [maps.forecast.as_deref(), maps.sensitivity.as_deref()].into_iter().flatten() {
            if map.len() != cells {
                return Err(Error::Shape { what: "map length vs grid cells", expected: cells, got: map.len() });
            }
        }
        self.workspace.rollout(self.problem, controls)?;
        let m = self.source.shape().members;
        let mp = kernel::padded(m);
        if self.local.is_some() {
            self.run_local(m, mp, grad.is_some(), maps, split)?;
            return Ok(self.workspace.finish(self.problem, controls, self.total, grad)?);
        }
        let c = self.information(m, mp, split.as_deref_mut())?;
        let cinv = cholesky::inverse(&c, m)?;
        let trace = cholesky::trace_of_product(&cinv, &self.q, m);
        let (vehicles, steps) = (self.problem.fleet().len(), self.problem.steps());
        self.total.clear(vehicles, steps)?;
        self.total.trace = T::of_f64(trace);
        if grad.is_some() || maps.sensitivity.is_some() {
            let s = cholesky::product(&cholesky::product(&cinv, &self.q, m), &cinv, m);
            let ut = upper_by_columns::<T>(&s, m, mp);
            self.sensitivities(&ut, m, mp, grad.is_some(), maps.sensitivity, split)?;
        }
        if let Some(out) = maps.forecast {
            let ut = upper_by_columns::<T>(&cinv, m, mp);
            self.forecast_map(&ut, m, mp, out)?;
        }
        Ok(self.workspace.finish(self.problem, controls, self.total, grad)?)
    }

    /// Pass 1: `C = I + sum_b C_b` (`m x m`, row-major, upper triangle filled), the band
    /// partials added in band order.
    fn information(&self, m: usize, mp: usize, split: Option<&mut (dyn Split<T> + '_)>) -> Result<Vec<f64>> {
        let steps = self.problem.steps();
        let own = self.own_bands(split.as_deref());
        let partials = self.bands(own, m, mp, |range, scratch| {
            let mut cb = vec![T::ZERO; mp * mp];
            scratch.locate(self.problem.grid(), range.clone());
            let n = range.len();
            for k in 1..=steps {
                let Scratch { read, e, we, rho, zx, zy, .. } = scratch;
                if !self.information_at(k, zx, zy, &mut rho[..n]) {
                    continue;
                }
                let rows = self.rows_for(k, range.clone(), m, mp, read, e)?;
                for ((w, x), r) in we[..n * mp].chunks_exact_mut(mp).zip(rows.chunks_exact(mp)).zip(rho.iter()) {
                    for (wc, xc) in w.iter_mut().zip(x) {
                        *wc = *r * *xc;
                    }
                }
                kernel::accumulate(rows, &we[..n * mp], mp, &mut cb);
            }
            Ok(cb)
        });
        let mut sum = vec![T::ZERO; mp * mp];
        fold(split, &mut sum, partials, |sum, cb| {
            for (s, x) in sum.iter_mut().zip(cb) {
                *s += *x;
            }
        })?;
        let mut c = vec![0.0; m * m];
        for r in 0..m {
            for col in r..m {
                let v = sum[r * mp + col].as_f64() + if r == col { 1.0 } else { 0.0 };
                c[r * m + col] = v;
                c[col * m + r] = v;
            }
        }
        Ok(c)
    }

    /// Pass 2: every vehicle's `d_k` from the band's cells, added in band order into
    /// `self.total`; `s_{1,j}` into `first` if given.
    fn sensitivities(
        &mut self,
        ut: &[T],
        m: usize,
        mp: usize,
        gradient: bool,
        first: Option<&mut [T]>,
        split: Option<&mut (dyn Split<T> + '_)>,
    ) -> Result<()> {
        let (vehicles, steps) = (self.problem.fleet().len(), self.problem.steps());
        let want_first = first.is_some();
        let this = &*self;
        let own = this.own_bands(split.as_deref());
        let partials = this.bands(own, m, mp, |range, scratch| {
            let n = range.len();
            let mut out = BandD { d: vec![[T::ZERO; 2]; vehicles * steps], first: Vec::new() };
            scratch.locate(this.problem.grid(), range.clone());
            for k in 1..=steps {
                let measured = this.measuring(k);
                let record = want_first && k == 1;
                if !(record || gradient && measured) {
                    continue;
                }
                let Scratch { read, e, s, .. } = scratch;
                let rows = this.rows_for(k, range.clone(), m, mp, read, e)?;
                kernel::quadratic(rows, ut, mp, &mut s[..n]);
                if record {
                    out.first = scratch.s[..n].to_vec();
                }
                if gradient && measured {
                    this.position_sensitivity(k, scratch, &mut out.d);
                }
            }
            Ok(out)
        });
        if let (Some(map), Ok(partials)) = (first, partials.as_ref()) {
            for (b, band) in partials.iter().enumerate() {
                map[self.problem.grid().band(b, BAND_CELLS)].copy_from_slice(&band.first);
            }
        }
        // `d[(i * K + k - 1) * 2 + c]`, from zero: the additions into the cleared total.
        let mut d = vec![T::ZERO; 2 * vehicles * steps];
        fold(split, &mut d, partials, |d, band| {
            for (x, y) in d.chunks_exact_mut(2).zip(&band.d) {
                x[0] += y[0];
                x[1] += y[1];
            }
        })?;
        for i in 0..vehicles {
            for (x, y) in self.total.d.row_mut(i).iter_mut().zip(d[2 * i * steps..].chunks_exact(2)).take(steps) {
                *x = [y[0], y[1]];
            }
        }
        Ok(())
    }

    /// The bands this process sweeps: those of `split`, or all of them.
    fn own_bands(&self, split: Option<&dyn Split<T>>) -> Range<usize> {
        let count = self.problem.grid().band_count(BAND_CELLS);
        split.map_or(0..count, |s| s.bands(count))
    }

    /// `pF_j = e_{F,j} . (U e_{F,j})` with `U` from `C^-1`, into `out`.
    fn forecast_map(&self, ut: &[T], m: usize, mp: usize, out: &mut [T]) -> Result<()> {
        let maps = self.bands(self.own_bands(None), m, mp, |range, scratch| {
            let n = range.len();
            self.source.forecast(range.clone(), &mut scratch.read[..n * m])?;
            pad(&scratch.read[..n * m], m, mp, &mut scratch.e[..n * mp]);
            let mut pf = vec![T::ZERO; n];
            kernel::quadratic(&scratch.e[..n * mp], ut, mp, &mut pf);
            Ok(pf)
        })?;
        for (b, pf) in maps.iter().enumerate() {
            out[self.problem.grid().band(b, BAND_CELLS)].copy_from_slice(pf);
        }
        Ok(())
    }

    /// Whether some vehicle or fixed sensor measures at step `k`.
    fn measuring(&self, k: usize) -> bool {
        self.problem.fleet().iter().any(|v| v.schedule.active(k))
            || self.problem.fixed_sensors().iter().any(|f| f.schedule.active(k))
    }

    /// [`information`] of this evaluation's rollout.
    fn information_at(&self, k: usize, zx: &[T], zy: &[T], rho: &mut [T]) -> bool {
        information::<T, L>(self.problem, self.workspace.positions(), k, zx, zy, rho)
    }

    /// Adds `-s_j dphi_i/dx` over the band's cells (located in `scratch`, `s_j` in
    /// `scratch.s`) to `d[i * K + k - 1]` for every vehicle measuring at step `k`.
    fn position_sensitivity(&self, k: usize, scratch: &Scratch<T>, d: &mut [[T; 2]]) {
        let steps = self.problem.steps();
        let positions = self.workspace.positions();
        let n = scratch.zx.len();
        let (s, zx, zy) = (&scratch.s[..n], &scratch.zx[..n], &scratch.zy[..n]);
        for (i, vehicle) in self.problem.fleet().iter().enumerate() {
            if !vehicle.schedule.active(k) {
                continue;
            }
            let acc = pull_any(&vehicle.sensor, position(positions, i, k - 1), zx, zy, s);
            if let Some(slot) = d.get_mut(i * steps + k - 1) {
                slot[0] += acc[0];
                slot[1] += acc[1];
            }
        }
    }

    /// The band's rows of `E_k` with `mp` columns: the source's own rows when they need no
    /// padding, else copied (through `read` for a source that is not in memory) into `e`.
    fn rows_for<'b>(
        &'b self,
        k: usize,
        range: Range<usize>,
        m: usize,
        mp: usize,
        read: &mut [T],
        e: &'b mut [T],
    ) -> Result<&'b [T]> {
        let n = range.len();
        match self.source.rows(k, range.clone()) {
            Some(rows) if m == mp => return Ok(rows),
            Some(rows) => pad(rows, m, mp, &mut e[..n * mp]),
            None => {
                self.source.read(k, range, &mut read[..n * m])?;
                pad(&read[..n * m], m, mp, &mut e[..n * mp]);
            }
        }
        Ok(&e[..n * mp])
    }

    /// Runs `work` on the bands `own` (see [`Self::spread`]) and returns the results in band
    /// order.
    fn bands<R: Send>(
        &self,
        own: Range<usize>,
        m: usize,
        mp: usize,
        work: impl Fn(Range<usize>, &mut Scratch<T>) -> Result<R> + Sync,
    ) -> Result<Vec<R>> {
        let grid = self.problem.grid();
        self.spread(own.len(), m, mp, |i, scratch| work(grid.band(own.start + i, BAND_CELLS), scratch))
    }

    /// Runs `work` on the items `0..count` (on `self.threads` threads, item `i` on thread
    /// `i % threads`, each thread with its own scratch) and returns the results in item order.
    fn spread<R: Send>(
        &self,
        count: usize,
        m: usize,
        mp: usize,
        work: impl Fn(usize, &mut Scratch<T>) -> Result<R> + Sync,
    ) -> Result<Vec<R>> {
        let threads = self.threads.min(count).max(1);
        let run = |t: usize| -> Result<Vec<(usize, R)>> {
            let mut scratch = Scratch::new(m, mp);
            (t..count).step_by(threads).map(|i| Ok((i, work(i, &mut scratch)?))).collect()
        };
        let mut done: Vec<Option<R>> = (0..count).map(|_| None).collect();
        let results: Vec<Result<Vec<(usize, R)>>> = if threads == 1 {
            vec![run(0)]
        } else {
            std::thread::scope(|scope| {
                let handles: Vec<_> = (1..threads).map(|t| scope.spawn(move || run(t))).collect();
                let mut all = vec![run(0)];
                for h in handles {
                    all.push(
                        h.join().unwrap_or(Err(Error::Parameter { what: "a worker thread panicked", value: 0.0 })),
                    );
                }
                all
            })
        };
        for r in results {
            for (b, x) in r? {
                done[b] = Some(x);
            }
        }
        done.into_iter()
            .map(|x| x.ok_or(Error::Parameter { what: "a work item was not evaluated", value: 0.0 }))
            .collect()
    }
}

/// Adds the band `partials` (or this process's error) into `state` with `add`, in band order:
/// here, or through `split` across processes.
fn fold<T: Real, R>(
    split: Option<&mut (dyn Split<T> + '_)>,
    state: &mut [T],
    partials: Result<Vec<R>>,
    add: impl Fn(&mut [T], &R),
) -> Result<()> {
    let Some(split) = split else {
        for p in &partials? {
            add(state, p);
        }
        return Ok(());
    };
    let (partials, failure) = match partials {
        Ok(p) => (p, None),
        Err(e) => (Vec::new(), Some(e)),
    };
    let folded = split.fold(
        state,
        &mut |s| {
            for p in &partials {
                add(s, p);
            }
        },
        failure.as_ref().map(|e| e as &dyn core::fmt::Display),
    );
    if let Some(e) = failure {
        return Err(e);
    }
    folded.map_err(|f| Error::Elsewhere { message: f.message })
}

/// Writes `rho_{k,j}`, the information about the cells at `(zx_j, zy_j)` of every sensor of
/// `problem` measuring at step `k` (vehicles at their rolled-out `positions`, and the fixed
/// sensors), into `rho` (as long); false when no sensor measures at step `k`.
pub(crate) fn information<T: Real, L: Layout>(
    problem: &ProblemIn<'_, T, Fleet<T, L>>,
    positions: &impl Table<[T; 2]>,
    k: usize,
    zx: &[T],
    zy: &[T],
    rho: &mut [T],
) -> bool {
    rho.iter_mut().for_each(|x| *x = T::ZERO);
    let mut any = false;
    let vehicles =
        problem.fleet().iter().enumerate().map(|(i, v)| (&v.sensor, &v.schedule, position(positions, i, k - 1)));
    let fixed = problem.fixed_sensors().iter().map(|f| (&f.sensor, &f.schedule, f.position));
    for (sensor, schedule, x) in vehicles.chain(fixed) {
        if !schedule.active(k) {
            continue;
        }
        any = true;
        match sensor {
            Sensor::Camera(c) => add_information(c, x, zx, zy, rho),
            Sensor::Probe(p) => add_information(p, x, zx, zy, rho),
            other => add_information(&AnyKind(other), x, zx, zy, rho),
        }
    }
    any
}

/// Copies `n` rows of `m` into rows of `mp` (zero-padded).
fn pad<T: Real>(rows: &[T], m: usize, mp: usize, out: &mut [T]) {
    for (src, dst) in rows.chunks_exact(m).zip(out.chunks_exact_mut(mp)) {
        dst[..m].copy_from_slice(src);
        dst[m..].iter_mut().for_each(|x| *x = T::ZERO);
    }
}

/// The upper triangle of `U = 2 A - diag(A)` for a symmetric `m x m` `a`, by columns and padded
/// to `mp` (see [`kernel::quadratic`]), converted to `T`.
fn upper_by_columns<T: Real>(a: &[f64], m: usize, mp: usize) -> Vec<T> {
    let mut ut = vec![T::ZERO; mp * mp];
    for col in 0..m {
        for r in 0..=col {
            let v = a[r * m + col];
            ut[col * mp + r] = T::of_f64(if r == col { v } else { 2.0 * v });
        }
    }
    ut
}

/// `rho_j += phi(|x - z_j|^2)` for one sensor over cells at `(zx_j, zy_j)`.
#[inline(always)]
fn add_information<T: Real, R: Radial<T>>(sensor: &R, x: [T; 2], zx: &[T], zy: &[T], rho: &mut [T]) {
    for ((r, &px), &py) in rho.iter_mut().zip(zx).zip(zy) {
        let (dx, dy) = (x[0] - px, x[1] - py);
        *r += sensor.information(dx * dx + dy * dy);
    }
}

/// [`pull`] for the sensor kind of `sensor`.
fn pull_any<T: Real>(sensor: &Sensor<T>, x: [T; 2], zx: &[T], zy: &[T], s: &[T]) -> [T; 2] {
    match sensor {
        Sensor::Camera(c) => pull(c, x, zx, zy, s),
        Sensor::Probe(p) => pull(p, x, zx, zy, s),
        other => pull(&AnyKind(other), x, zx, zy, s),
    }
}

/// `sum_j -s_j dphi/dx(x, z_j)` for one sensor at `x` (`dphi/dx = 2 (x - z) dphi/dd2`).
#[inline(always)]
fn pull<T: Real, R: Radial<T>>(sensor: &R, x: [T; 2], zx: &[T], zy: &[T], s: &[T]) -> [T; 2] {
    let mut acc = [T::ZERO; 2];
    let two = T::of_f64(2.0);
    for ((&sj, &px), &py) in s.iter().zip(zx).zip(zy) {
        let (dx, dy) = (x[0] - px, x[1] - py);
        let d2 = dx * dx + dy * dy;
        let g = -sj * sensor.slope(sensor.information(d2), d2) * two;
        acc[0] += g * dx;
        acc[1] += g * dy;
    }
    acc
}

/// Any sensor kind through its enum (for kinds added to dao-core after this engine was written).
#[derive(Clone, Copy)]
struct AnyKind<'s, T>(&'s Sensor<T>);

impl<T: Real> Radial<T> for AnyKind<'_, T> {
    fn information(&self, d2: T) -> T {
        self.0.information(d2)
    }

    fn slope(&self, phi: T, d2: T) -> T {
        self.0.slope(phi, d2)
    }
}

/// An [`Ensemble`] with a [`Split`], as the planner's [`Evaluator`]: every evaluation sweeps
/// this process's bands and folds them across the processes (see [`Ensemble::run_split`]).
pub struct Shared<'e, 'w, 'p, 'a, 's, T: Real, S: Source<T> + ?Sized, L: Layout, const B: usize> {
    /// The evaluator.
    pub ensemble: &'e mut Ensemble<'w, 'p, 'a, 's, T, S, L, B>,
    /// How the bands are shared.
    pub split: &'e mut dyn Split<T>,
}

impl<T, S, L: Layout, const B: usize> Evaluator<T, L> for Shared<'_, '_, '_, '_, '_, T, S, L, B>
where
    T: Real + Send + Sync,
    S: Source<T> + ?Sized,
{
    /// As the [`Ensemble`]'s own [`Evaluator::evaluate`], over the split.
    fn evaluate(
        &mut self,
        controls: &ControlsIn<T, L>,
        grad: Option<&mut ControlsIn<T, L>>,
    ) -> dao_core::Result<Cost<T>> {
        let out = self.ensemble.run_split(controls, grad, Maps::default(), Some(&mut *self.split));
        self.ensemble.keep_failure(out)
    }
}

impl<T, S, L: Layout, const B: usize> Evaluator<T, L> for Ensemble<'_, '_, '_, '_, T, S, L, B>
where
    T: Real + Send + Sync,
    S: Source<T> + ?Sized,
{
    /// [`Ensemble::run`] without maps. dao-core's errors pass through; an error of the
    /// ensemble's own (a file that fails mid-plan, `C` not positive definite) stops the
    /// planner with [`dao_core::Error::NonFiniteResult`] at stage `"ensemble evaluation"` and
    /// is kept whole for [`Ensemble::take_failure`].
    fn evaluate(
        &mut self,
        controls: &ControlsIn<T, L>,
        grad: Option<&mut ControlsIn<T, L>>,
    ) -> dao_core::Result<Cost<T>> {
        let out = self.run(controls, grad, Maps::default());
        self.keep_failure(out)
    }
}

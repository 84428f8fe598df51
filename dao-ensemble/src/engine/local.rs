//! The localised evaluation (docs/math.md section 7, "Localisation"): one local analysis per
//! target cell instead of one global `m x m` information matrix.
//!
//! For each target cell `j` (`t_j > 0`), with `l_jk(i)` the taper on the distance between cell
//! `i` and the back-trajectory point `b_j(k)` ([`crate::localisation`]):
//!
//! ```text
//! C_j = I + sum_k sum_i rho_{k,i} l_jk(i) e_{k,i} e_{k,i}^T,   s_j = C_j^-1 e_{F,j}
//! J_field = sum_j t_j e_{F,j} . s_j,   -dJ/drho_{k,i} = g_{k,i} = sum_j t_j l_jk(i) (e_{k,i} . s_j)^2
//! ```
//!
//! Pass 1 runs over the targets (each its own `C_j`, Cholesky and `s_j`), pass 2 over the
//! steps (each step's `g_k` summed over the targets in their order, then every measuring
//! vehicle's position sensitivity). Each result is computed by one thread of one process, in
//! an order that does not depend on how many there are, and a [`Split`] moves finished values
//! only (adding zeros), so threads and processes give the same bits as one.

use super::*;

use crate::localisation::{Geometry, Localisation, Tapers};

/// What a localised evaluator keeps: the localisation, the grid's geometry and cell
/// positions, the target cells with their weights and their tapers (none of which depends on
/// the controls).
pub(super) struct Local<T> {
    pub(super) localisation: Localisation,
    geometry: Geometry,
    zx: Vec<T>,
    zy: Vec<T>,
    weights: Vec<f64>,
    /// The tapers of the target cells (those with `t_j > 0`, in the grid's order).
    tapers: Tapers,
}

impl<T: Real> Local<T> {
    /// The localisation of `problem`'s target cells (those with `t_j > 0`).
    pub(super) fn new<L: Layout>(localisation: Localisation, problem: &ProblemIn<'_, T, Fleet<T, L>>) -> Result<Self> {
        let grid = problem.grid();
        if let crate::advection::Current::PerCell(w) = localisation.current()
            && w.len() != grid.cells()
        {
            return Err(Error::Shape {
                what: "localisation current entries vs grid cells",
                expected: grid.cells(),
                got: w.len(),
            });
        }
        let (mut cells, mut weights) = (Vec::new(), Vec::new());
        let (mut zx, mut zy) = (Vec::with_capacity(grid.cells()), Vec::with_capacity(grid.cells()));
        for j in 0..grid.cells() {
            let z = grid.position(j);
            zx.push(z[0]);
            zy.push(z[1]);
            let t = problem.field().t.at(j, z)?.as_f64();
            if t > 0.0 {
                cells.push(j);
                weights.push(t);
            }
        }
        let geometry = Geometry::of(grid);
        let tapers = Tapers::new(&localisation, geometry, &cells, problem.steps(), problem.forecast());
        Ok(Self { localisation, geometry, zx, zy, weights, tapers })
    }

    /// Bytes held (with the information of every step, `K x n`, made by each evaluation), and
    /// per thread during an evaluation, for `m` columns on `n` cells and `steps = K`.
    pub(super) fn memory_bytes(&self, m: usize, n: usize, steps: usize) -> (usize, usize) {
        let t = core::mem::size_of::<T>();
        let held = (2 + steps) * n * t + self.weights.len() * (8 + (m + 1) * t) + self.tapers.bytes();
        let per_thread = n * t + 8 * (m * m + 2 * m);
        (held, per_thread)
    }
}

/// One analysed target: its index, `t_j e_{F,j} . s_j` and `s_j`.
struct Analysis {
    target: usize,
    variance: f64,
    s: Vec<f64>,
}

/// One step's pass-2 result: its `k`, each vehicle's `d_k` and, if asked, `g_k` over the grid.
struct Pulled<T> {
    k: usize,
    d: Vec<[T; 2]>,
    g: Option<Vec<T>>,
}

impl<'w, 'p, 'a, 's, T, S, L: Layout, const B: usize> Ensemble<'w, 'p, 'a, 's, T, S, L, B>
where
    T: Real + Send + Sync,
    S: Source<T> + ?Sized,
{
    /// Both localised passes after the rollout: `self.total.trace`, and `self.total.d` when
    /// `gradient`; the maps given.
    pub(super) fn run_local(
        &mut self,
        m: usize,
        mp: usize,
        gradient: bool,
        maps: Maps<'_, T>,
        mut split: Option<&mut (dyn Split<T> + '_)>,
    ) -> Result<()> {
        let this = &*self;
        let Some(local) = this.local.as_ref() else {
            return Err(Error::Parameter { what: "a localised evaluation without a localisation", value: 0.0 });
        };
        let (vehicles, steps) = (this.problem.fleet().len(), this.problem.steps());
        let count = local.weights.len();
        let width = m + 1;
        // `rho_{k,i}` at `rho[(k - 1) n + i]`, made once for every analysis (zero where no one
        // measures).
        let n = local.zx.len();
        let mut rho = vec![T::ZERO; steps * n];
        for (k, r) in (1..=steps).zip(rho.chunks_exact_mut(n.max(1))) {
            this.information_at(k, &local.zx, &local.zy, r);
        }
        let own = split.as_deref().map_or(0..count, |s| s.bands(count));
        let analyses = this.spread(own.len(), m, mp, |i, scratch| {
            let t = own.start + i;
            this.analyse(&local.tapers, t, local.weights[t], &rho, m, mp, scratch).map(|(variance, s)| Analysis {
                target: t,
                variance,
                s,
            })
        });
        // `[t_j e_{F,j} . s_j, s_j]` per target, in T: what pass 2 and the other processes use.
        let mut packed = vec![T::ZERO; count * width];
        fold(split.as_deref_mut(), &mut packed, analyses, |packed, a| {
            let slot = &mut packed[a.target * width..(a.target + 1) * width];
            slot[0] += T::of_f64(a.variance);
            for (x, s) in slot[1..].iter_mut().zip(&a.s) {
                *x += T::of_f64(*s);
            }
        })?;
        let trace: f64 = packed.chunks_exact(width).map(|p| p[0].as_f64()).sum();
        let want_first = maps.sensitivity.is_some();
        let mut d = vec![T::ZERO; 2 * vehicles * steps];
        if gradient || want_first {
            let own = split.as_deref().map_or(0..steps, |s| s.bands(steps));
            let pulled = this.spread(own.len(), m, mp, |i, scratch| {
                let k = own.start + i + 1;
                this.pull_step(local, k, &packed, m, gradient, want_first && k == 1, scratch)
            });
            if let (Some(map), Ok(pulled)) = (maps.sensitivity, pulled.as_ref())
                && let Some(g) = pulled.iter().find_map(|p| p.g.as_ref())
            {
                map.copy_from_slice(g);
            }
            // `d[(i * K + k - 1) * 2 + c]`.
            fold(split, &mut d, pulled, |d, p| {
                for (i, acc) in p.d.iter().enumerate() {
                    let at = 2 * (i * steps + p.k - 1);
                    d[at] += acc[0];
                    d[at + 1] += acc[1];
                }
            })?;
        }
        if let Some(out) = maps.forecast {
            let cells: Vec<usize> = (0..n).collect();
            let every = Tapers::new(&local.localisation, local.geometry, &cells, steps, this.problem.forecast());
            let variances = this.spread(n, m, mp, |j, scratch| {
                this.analyse(&every, j, 1.0, &rho, m, mp, scratch).map(|(v, _)| T::of_f64(v))
            })?;
            out.copy_from_slice(&variances);
        }
        self.total.clear(vehicles, steps)?;
        self.total.trace = T::of_f64(trace);
        for i in 0..vehicles {
            for (x, y) in self.total.d.row_mut(i).iter_mut().zip(d[2 * i * steps..].chunks_exact(2)).take(steps) {
                *x = [y[0], y[1]];
            }
        }
        Ok(())
    }

    /// The local analysis of the `index`-th cell `j` of `tapers` with weight `t`, from the
    /// information `rho` of every step (`K x n`): `(t e_{F,j} . s_j, s_j)`, in `f64`. The rows
    /// within the radius are gathered scaled by `sqrt(rho l)`, `BAND_CELLS` at a time, into the
    /// rank-1 kernel.
    #[allow(clippy::too_many_arguments)]
    fn analyse(
        &self,
        tapers: &Tapers,
        index: usize,
        t: f64,
        rho: &[T],
        m: usize,
        mp: usize,
        scratch: &mut Scratch<T>,
    ) -> Result<(f64, Vec<f64>)> {
        let steps = self.problem.steps();
        let n = rho.len() / steps.max(1);
        let mut cb = vec![T::ZERO; mp * mp];
        let mut filled = 0;
        for k in 1..=steps {
            if !self.measuring(k) {
                continue;
            }
            let rho_k = &rho[(k - 1) * n..k * n];
            let mut failure = None;
            let Scratch { read, e, we, .. } = scratch;
            tapers.each_run(index, k, BAND_CELLS, |run, l| {
                if failure.is_some() || rho_k[run.clone()].iter().all(|r| *r == T::ZERO) {
                    return;
                }
                let rows = match self.rows_for(k, run.clone(), m, mp, read, e) {
                    Ok(rows) => rows,
                    Err(err) => {
                        failure = Some(err);
                        return;
                    }
                };
                for ((cell, row), &l) in run.zip(rows.chunks_exact(mp)).zip(l) {
                    let w = rho_k[cell] * T::of_f64(l);
                    if w <= T::ZERO {
                        continue;
                    }
                    let root = w.sqrt();
                    let at = filled * mp;
                    for (x, y) in we[at..at + mp].iter_mut().zip(row) {
                        *x = root * *y;
                    }
                    filled += 1;
                    if filled == BAND_CELLS {
                        let rows = &we[..BAND_CELLS * mp];
                        kernel::accumulate(rows, rows, mp, &mut cb);
                        filled = 0;
                    }
                }
            });
            if let Some(err) = failure {
                return Err(err);
            }
        }
        let rows = &scratch.we[..filled * mp];
        kernel::accumulate(rows, rows, mp, &mut cb);
        let mut c = vec![0.0; m * m];
        for r in 0..m {
            for col in r..m {
                c[r * m + col] = cb[r * mp + col].as_f64() + if r == col { 1.0 } else { 0.0 };
            }
        }
        let l = cholesky::factor(&c, m)?;
        let j = tapers.cell(index);
        self.source.forecast(j..j + 1, &mut scratch.read[..m])?;
        let ef: Vec<f64> = scratch.read[..m].iter().map(|x| x.as_f64()).collect();
        let s = cholesky::solve(&l, &ef, m);
        let variance = t * ef.iter().zip(&s).map(|(a, b)| a * b).sum::<f64>();
        Ok((variance, s))
    }

    /// Pass 2 at step `k`: `g_{k,i}` over the grid from every target's `s_j` (in `packed`, in
    /// target order), then each measuring vehicle's `d_k` if `gradient`; `g_k` kept if `keep`.
    #[allow(clippy::too_many_arguments)]
    fn pull_step(
        &self,
        local: &Local<T>,
        k: usize,
        packed: &[T],
        m: usize,
        gradient: bool,
        keep: bool,
        scratch: &mut Scratch<T>,
    ) -> Result<Pulled<T>> {
        let vehicles = self.problem.fleet().len();
        let mut out = Pulled { k, d: vec![[T::ZERO; 2]; vehicles], g: None };
        let measured = gradient && self.problem.fleet().iter().any(|v| v.schedule.active(k));
        if !(measured || keep) {
            return Ok(out);
        }
        let mp = kernel::padded(m);
        let mut g = vec![T::ZERO; local.zx.len()];
        for (t, &weight) in local.weights.iter().enumerate() {
            let s = &packed[t * (m + 1) + 1..(t + 1) * (m + 1)];
            let mut failure = None;
            let Scratch { read, e, .. } = scratch;
            local.tapers.each_run(t, k, BAND_CELLS, |run, tapers| {
                if failure.is_some() {
                    return;
                }
                let rows = match self.rows_for(k, run.clone(), m, mp, read, e) {
                    Ok(rows) => rows,
                    Err(err) => {
                        failure = Some(err);
                        return;
                    }
                };
                for ((cell, row), &l) in run.zip(rows.chunks_exact(mp)).zip(tapers) {
                    if l == 0.0 {
                        continue;
                    }
                    let v = kernel::dot(&row[..m], s);
                    g[cell] += T::of_f64(weight * l) * v * v;
                }
            });
            if let Some(err) = failure {
                return Err(err);
            }
        }
        if measured {
            let positions = self.workspace.positions();
            for (i, vehicle) in self.problem.fleet().iter().enumerate() {
                if vehicle.schedule.active(k) {
                    out.d[i] = pull_any(&vehicle.sensor, position(positions, i, k - 1), &local.zx, &local.zy, &g);
                }
            }
        }
        if keep {
            out.g = Some(g);
        }
        Ok(out)
    }
}

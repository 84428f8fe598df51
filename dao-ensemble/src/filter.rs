//! The ensemble filter of a mission: a mean and an `n x m` anomaly factor `Z` (`P = Z Z^T`),
//! analysed by a deterministic square-root update in ensemble space (the ETKF).
//!
//! The vehicles' and fixed sensors' measurements are of every cell (`H = I`, a diagonal `R`:
//! docs/math.md section 1), so one step's measurements of cell `j` reach the filter as two
//! numbers: the information `rho_j = sum_i 1/r_ij` and the information-weighted value
//! `b_j = sum_i y_ij / r_ij` ([`Observations`]). With them the update is
//!
//! ```text
//! C      = I + Z^T diag(rho) Z              (m x m: the planner's information matrix)
//! w      = C^-1 Z^T (b - rho . mean)        (the mean's weights)
//! mean+  = mean + Z w
//! Z+     = Z C^-1/2                         (the symmetric square root)
//! ```
//!
//! so that `Z+ Z+^T = Z C^-1 Z^T`, the Kalman filter's analysis covariance of the prior
//! `Z Z^T` (exactly, whatever `m`: a rank-deficient prior stays in its span), and the mean is the
//! Kalman filter's. `C` is symmetric positive definite (`I` plus a sum of positive
//! semi-definite terms); its square root comes from one symmetric eigendecomposition. All
//! arithmetic is `f64`.
//!
//! With `m < n` the analysis also draws on spurious long-range correlations; the local analysis
//! ([`EnsembleFilter::assimilate_local`], the LETKF) analyses every cell on its own with the
//! measurements tapered by distance, Gaspari and Cohn's taper of the planner's localisation.

use faer::{Accum, Par};

use crate::error::{Error, Result};
use crate::exact::Step;
use crate::prior::ensemble_variance;

/// One step's measurements, per cell: `information[j] = sum_i 1/r_ij >= 0` (1 / field units²)
/// and `weighted[j] = sum_i y_ij / r_ij` (1 / field units), both of length `n`. A cell nobody
/// measured has 0 in both.
#[derive(Debug, Clone, Copy)]
pub struct Observations<'a> {
    /// `rho_j`, the summed information of the measurements of cell `j`.
    pub information: &'a [f64],
    /// `b_j`, the information-weighted sum of the measured values of cell `j`.
    pub weighted: &'a [f64],
}

/// The filter's state: the ensemble mean (`n` values, field units) and the anomalies `Z`
/// (`n x m`, row-major: `z[j * m + c]`, field units), `P = Z Z^T`.
#[derive(Debug, Clone, PartialEq)]
pub struct EnsembleFilter {
    members: usize,
    mean: Vec<f64>,
    anomalies: Vec<f64>,
}

impl EnsembleFilter {
    /// The filter of `mean` (`n` values) and `anomalies` (`n x members`, row-major).
    ///
    /// # Errors
    ///
    /// [`Error::TooFewMembers`] for no column, [`Error::Shape`] when the anomalies are not
    /// `n x members`, [`Error::NonFinite`] for a non-finite number (step 0).
    pub fn new(mean: Vec<f64>, anomalies: Vec<f64>, members: usize) -> Result<Self> {
        if members == 0 {
            return Err(Error::TooFewMembers { got: 0 });
        }
        let n = mean.len();
        if anomalies.len() != n * members {
            return Err(Error::Shape {
                what: "anomalies vs cells x members",
                expected: n * members,
                got: anomalies.len(),
            });
        }
        if let Some(j) = mean.iter().position(|x| !x.is_finite()) {
            return Err(Error::NonFinite { step: 0, cell: j, member: 0 });
        }
        if let Some(i) = anomalies.iter().position(|x| !x.is_finite()) {
            return Err(Error::NonFinite { step: 0, cell: i / members, member: i % members });
        }
        Ok(Self { members, mean, anomalies })
    }

    /// Cells `n`.
    pub fn cells(&self) -> usize {
        self.mean.len()
    }

    /// Columns `m` of the anomalies.
    pub fn members(&self) -> usize {
        self.members
    }

    /// The mean (`n` values, field units).
    pub fn mean(&self) -> &[f64] {
        &self.mean
    }

    /// The anomalies `Z` (`n x m`, row-major, field units).
    pub fn anomalies(&self) -> &[f64] {
        &self.anomalies
    }

    /// The variance of every cell, the diagonal of `Z Z^T` (field units²).
    pub fn variance(&self) -> Vec<f64> {
        ensemble_variance(&self.anomalies, self.members)
    }

    /// Multiplies the anomalies by `lambda` (multiplicative inflation: `P` by `lambda²`).
    ///
    /// # Errors
    ///
    /// [`Error::Parameter`] unless `lambda` is finite and `> 0`; the state is unchanged then.
    pub fn inflate(&mut self, lambda: f64) -> Result<()> {
        if !(lambda.is_finite() && lambda > 0.0) {
            return Err(Error::Parameter { what: "inflation factor", value: lambda });
        }
        self.anomalies.iter_mut().for_each(|z| *z *= lambda);
        Ok(())
    }

    /// The forecast of one step: `mean <- A mean`, `Z <- lambda A Z` with the field model
    /// `model` and multiplicative inflation `lambda` (1: none).
    ///
    /// # Errors
    ///
    /// [`Error::Parameter`] unless `lambda` is finite and `> 0`, the model's
    /// [`Error::Shape`] when it is not of this filter's cells; the state is unchanged then.
    pub fn predict(&mut self, model: &impl Step, lambda: f64) -> Result<()> {
        let (mean, anomalies) = self.stepped(model, lambda)?;
        (self.mean, self.anomalies) = (mean, anomalies);
        Ok(())
    }

    /// The mean and variance per cell `steps` steps ahead of the present state under `model`
    /// and inflation `lambda` per step, without changing the state (what a mission scores at
    /// the verification step).
    ///
    /// # Errors
    ///
    /// As [`Self::predict`].
    pub fn forecast(&self, model: &impl Step, lambda: f64, steps: usize) -> Result<(Vec<f64>, Vec<f64>)> {
        let mut ahead = self.clone();
        for _ in 0..steps {
            ahead.predict(model, lambda)?;
        }
        let variance = ahead.variance();
        Ok((ahead.mean, variance))
    }

    /// `(A mean, lambda A Z)`.
    fn stepped(&self, model: &impl Step, lambda: f64) -> Result<(Vec<f64>, Vec<f64>)> {
        if !(lambda.is_finite() && lambda > 0.0) {
            return Err(Error::Parameter { what: "inflation factor", value: lambda });
        }
        let mut mean = vec![0.0; self.mean.len()];
        model.apply(&self.mean, &mut mean, 1)?;
        let mut anomalies = vec![0.0; self.anomalies.len()];
        model.apply(&self.anomalies, &mut anomalies, self.members)?;
        if lambda != 1.0 {
            anomalies.iter_mut().for_each(|z| *z *= lambda);
        }
        Ok((mean, anomalies))
    }

    /// The analysis of one step's measurements `obs` (see the module docs).
    ///
    /// # Errors
    ///
    /// [`Error::Shape`] when `obs` is not of `n` cells, [`Error::Parameter`] for information
    /// that is negative or not finite or a weighted value that is not finite,
    /// [`Error::NotPositiveDefinite`] if `C` loses definiteness (only through overflow). The
    /// state is unchanged on error.
    pub fn assimilate(&mut self, obs: &Observations<'_>) -> Result<()> {
        let (n, m) = (self.cells(), self.members);
        self.check(obs)?;
        let measured: Vec<(usize, f64)> = (0..n).filter(|&i| obs.information[i] > 0.0).map(|i| (i, 1.0)).collect();
        let mut rows = Rows::new();
        let (w, root) = self.transform(obs, &measured, &mut rows)?;
        let mut next = vec![0.0; n * m];
        for ((row, out), mean) in self.anomalies.chunks_exact(m).zip(next.chunks_exact_mut(m)).zip(self.mean.iter_mut())
        {
            *mean += analysed(row, &w, &root, out);
        }
        self.anomalies = next;
        Ok(())
    }

    /// The local analysis of `obs` (the LETKF): every cell `j` is analysed on its own, with the
    /// measurements of cell `i` weighted by Gaspari and Cohn's taper `l_ij` of the distance
    /// `|z_i - z_j|` with support `radius` (the planner's localisation at zero lag,
    /// [`crate::localisation`]): `C_j = I + Z^T diag(rho l_j) Z`, `d_j = Z^T diag(l_j) (b - rho
    /// mean)`, then row `j` of the mean and of `Z` as in [`Self::assimilate`]. An infinite
    /// radius gives the global analysis (the same bits). `positions` are the cells' `(x, y)`
    /// (length units). Work: for every cell, `L m^2` multiply-adds over the `L` measured cells
    /// within `radius` and one `m x m` symmetric eigendecomposition; the cells within reach are
    /// found through square buckets of side `radius`.
    ///
    /// # Errors
    ///
    /// As [`Self::assimilate`], and [`Error::Shape`] for `positions` not of `n` cells,
    /// [`Error::Parameter`] for a radius that is not `> 0` (or NaN) or a position that is not
    /// finite.
    pub fn assimilate_local(&mut self, obs: &Observations<'_>, positions: &[[f64; 2]], radius: f64) -> Result<()> {
        let (n, m) = (self.cells(), self.members);
        self.check(obs)?;
        if positions.len() != n {
            return Err(Error::Shape { what: "cell positions vs cells", expected: n, got: positions.len() });
        }
        if radius.is_nan() || radius <= 0.0 {
            return Err(Error::Parameter { what: "localisation radius", value: radius });
        }
        if let Some(p) = positions.iter().flatten().find(|x| !x.is_finite()) {
            return Err(Error::Parameter { what: "cell position (finite)", value: *p });
        }
        let measured: Vec<usize> = (0..n).filter(|&i| obs.information[i] > 0.0).collect();
        let buckets = Buckets::new(positions, &measured, radius);
        let (mut mean, mut next) = (self.mean.clone(), vec![0.0; n * m]);
        let (mut near, mut rows) = (Vec::new(), Rows::new());
        for j in 0..n {
            near.clear();
            buckets.near(positions, j, |i| {
                let (dx, dy) = (positions[i][0] - positions[j][0], positions[i][1] - positions[j][1]);
                // The taper is 0 from the radius on: only closer cells need the distance.
                if dx * dx + dy * dy < radius * radius {
                    let taper = crate::localisation::gaspari_cohn(dx.hypot(dy), radius);
                    if taper > 0.0 {
                        near.push((i, taper));
                    }
                }
            });
            let (w, root) = self.transform(obs, &near, &mut rows)?;
            mean[j] += analysed(&self.anomalies[j * m..(j + 1) * m], &w, &root, &mut next[j * m..(j + 1) * m]);
        }
        (self.mean, self.anomalies) = (mean, next);
        Ok(())
    }

    /// `(C^-1 d, C^-1/2)` for the measured cells `near` (cell, taper `l`), in increasing cell
    /// order: `C = I + G^T G` with the rows `G_r = sqrt(l rho_i) z_i` (one dense product) and
    /// `d = sum_r l z_i (b_i - rho_i mean_i)`; `rows` is the reused storage of `G`.
    fn transform(
        &self,
        obs: &Observations<'_>,
        near: &[(usize, f64)],
        rows: &mut Rows,
    ) -> Result<(Vec<f64>, faer::Mat<f64>)> {
        let m = self.members;
        let g = rows.sized(near.len(), m);
        let mut d = vec![0.0; m];
        for (r, &(i, taper)) in near.iter().enumerate() {
            let z = &self.anomalies[i * m..(i + 1) * m];
            let rho = obs.information[i];
            let (scale, innovation) = ((taper * rho).sqrt(), taper * (obs.weighted[i] - rho * self.mean[i]));
            for (a, za) in z.iter().enumerate() {
                g[(r, a)] = scale * za;
                d[a] += za * innovation;
            }
        }
        let mut c = faer::Mat::<f64>::identity(m, m);
        if !near.is_empty() {
            crate::exact::add_gram(c.as_mut(), g.as_ref(), Par::Seq);
        }
        symmetric_root(&c, &d)
    }

    /// Checks that `obs` is of this filter's cells, with finite information `>= 0` and finite
    /// weighted values.
    fn check(&self, obs: &Observations<'_>) -> Result<()> {
        let n = self.cells();
        for (what, v) in [("information per cell", obs.information), ("weighted values per cell", obs.weighted)] {
            if v.len() != n {
                return Err(Error::Shape { what, expected: n, got: v.len() });
            }
        }
        if let Some(&r) = obs.information.iter().find(|r| !(r.is_finite() && **r >= 0.0)) {
            return Err(Error::Parameter { what: "measurement information (finite and >= 0)", value: r });
        }
        if let Some(&b) = obs.weighted.iter().find(|b| !b.is_finite()) {
            return Err(Error::Parameter { what: "information-weighted measurement (finite)", value: b });
        }
        Ok(())
    }
}

/// `(C^-1 d, C^-1/2)` for the symmetric positive definite `C` (its lower triangle read), from
/// one symmetric eigendecomposition `C = U S U^T`: `C^-1 d = U S^-1 U^T d` and
/// `C^-1/2 = (U S^-1/2) U^T` (one dense product).
fn symmetric_root(c: &faer::Mat<f64>, d: &[f64]) -> Result<(Vec<f64>, faer::Mat<f64>)> {
    let m = d.len();
    // nalgebra's symmetric eigensolver: about 1.7 times faster than faer's at m = 32.
    let full = nalgebra::DMatrix::<f64>::from_fn(m, m, |a, b| if a >= b { c[(a, b)] } else { c[(b, a)] });
    let eigen =
        nalgebra::SymmetricEigen::try_new(full, f64::EPSILON, 0).ok_or(Error::NotPositiveDefinite { pivot: 0 })?;
    let (u, s) = (&eigen.eigenvectors, &eigen.eigenvalues);
    if let Some(q) = (0..m).find(|&q| !(s[q].is_finite() && s[q] > 0.0)) {
        return Err(Error::NotPositiveDefinite { pivot: q });
    }
    let ud: Vec<f64> = (0..m).map(|q| u.column(q).iter().zip(d).map(|(x, y)| x * y).sum::<f64>() / s[q]).collect();
    let mut w = vec![0.0; m];
    for (q, c) in ud.iter().enumerate() {
        w.iter_mut().zip(u.column(q).iter()).for_each(|(w, x)| *w += x * c);
    }
    let scaled = faer::Mat::<f64>::from_fn(m, m, |a, q| u[(a, q)] / s[q].sqrt());
    let unscaled = faer::Mat::<f64>::from_fn(m, m, |a, q| u[(a, q)]);
    let mut root = faer::Mat::<f64>::zeros(m, m);
    faer::linalg::matmul::matmul(root.as_mut(), Accum::Replace, scaled.as_ref(), unscaled.transpose(), 1.0, Par::Seq);
    Ok((w, root))
}

/// The reused storage of the rows `G` of one analysis.
struct Rows(faer::Mat<f64>);

impl Rows {
    fn new() -> Self {
        Self(faer::Mat::zeros(0, 0))
    }

    /// `G` as an `rows x m` matrix (its entries are all written by the caller).
    fn sized(&mut self, rows: usize, m: usize) -> &mut faer::Mat<f64> {
        if self.0.nrows() != rows || self.0.ncols() != m {
            self.0 = faer::Mat::zeros(rows, m);
        }
        &mut self.0
    }
}

/// The measured cells sorted into square buckets of side `radius` over their bounding box, so
/// that the cells within `radius` of a point are in its bucket and the eight around it (one
/// bucket for an infinite or very large radius).
struct Buckets {
    origin: [f64; 2],
    side: f64,
    shape: [usize; 2],
    /// Cells of bucket `by * shape[0] + bx`, in increasing order.
    cells: Vec<Vec<usize>>,
}

impl Buckets {
    /// Most buckets along an axis.
    const MAX_PER_AXIS: f64 = 4096.0;

    fn new(positions: &[[f64; 2]], measured: &[usize], radius: f64) -> Self {
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for p in positions {
            for a in 0..2 {
                lo[a] = lo[a].min(p[a]);
                hi[a] = hi[a].max(p[a]);
            }
        }
        let extent = (hi[0] - lo[0]).max(hi[1] - lo[1]).max(0.0);
        // A side of at least `radius`, and few enough buckets to hold.
        let side = radius.max(extent / Self::MAX_PER_AXIS).max(f64::MIN_POSITIVE);
        let count = |a: usize| {
            if hi[a] >= lo[a] && side.is_finite() { ((hi[a] - lo[a]) / side).floor() as usize + 1 } else { 1 }
        };
        let shape = [count(0), count(1)];
        let mut buckets = Self { origin: lo, side, shape, cells: vec![Vec::new(); shape[0] * shape[1]] };
        for &i in measured {
            let b = buckets.of(positions[i]);
            buckets.cells[b[1] * shape[0] + b[0]].push(i);
        }
        buckets
    }

    /// The bucket of `p`.
    fn of(&self, p: [f64; 2]) -> [usize; 2] {
        let at = |a: usize| {
            if self.side.is_finite() {
                (((p[a] - self.origin[a]) / self.side).floor().max(0.0) as usize).min(self.shape[a] - 1)
            } else {
                0
            }
        };
        [at(0), at(1)]
    }

    /// Calls `visit` with every measured cell in the buckets around cell `j`, in increasing
    /// cell order.
    fn near(&self, positions: &[[f64; 2]], j: usize, mut visit: impl FnMut(usize)) {
        let [bx, by] = self.of(positions[j]);
        let span = |b: usize, len: usize| b.saturating_sub(1)..(b + 2).min(len);
        let mut found: Vec<usize> = Vec::new();
        for y in span(by, self.shape[1]) {
            for x in span(bx, self.shape[0]) {
                found.extend(&self.cells[y * self.shape[0] + x]);
            }
        }
        found.sort_unstable();
        found.into_iter().for_each(&mut visit);
    }
}

/// One cell's analysis from its anomaly row `z` (length `m`): writes `z T` into `out` and
/// returns the mean's increment `z w`.
fn analysed(z: &[f64], w: &[f64], root: &faer::Mat<f64>, out: &mut [f64]) -> f64 {
    for (b, o) in out.iter_mut().enumerate() {
        *o = root.col(b).iter().zip(z).map(|(t, z)| z * t).sum();
    }
    z.iter().zip(w).map(|(a, b)| a * b).sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{DMatrix, DVector};

    /// A prior of `n` cells: a mean, and anomalies `n x m` from a fixed pseudo-random pattern.
    fn prior(n: usize, m: usize) -> (Vec<f64>, Vec<f64>) {
        let mean = (0..n).map(|j| 1.0 + 0.3 * (j as f64).sin()).collect();
        let z = (0..n * m).map(|i| ((i * 7919 % 113) as f64 / 113.0 - 0.45) * 0.8).collect();
        (mean, z)
    }

    /// The dense Kalman filter (covariance form, Joseph update) of the prior `Z Z^T` with the
    /// measured cells' rows of `H = I` and `R = diag(1 / rho)`; `y_j = b_j / rho_j`.
    fn dense(mean: &[f64], z: &[f64], m: usize, rho: &[f64], b: &[f64]) -> (DVector<f64>, DMatrix<f64>) {
        let n = mean.len();
        let zm = DMatrix::from_row_slice(n, m, z);
        let p = &zm * zm.transpose();
        let seen: Vec<usize> = (0..n).filter(|&j| rho[j] > 0.0).collect();
        let h = DMatrix::from_fn(seen.len(), n, |r, c| if seen[r] == c { 1.0 } else { 0.0 });
        let r = DMatrix::from_diagonal(&DVector::from_iterator(seen.len(), seen.iter().map(|&j| 1.0 / rho[j])));
        let s = &h * &p * h.transpose() + &r;
        let gain = &p * h.transpose() * s.try_inverse().unwrap();
        let x = DVector::from_column_slice(mean);
        let y = DVector::from_iterator(seen.len(), seen.iter().map(|&j| b[j] / rho[j]));
        let mean_plus = &x + &gain * (y - &h * &x);
        let ikh = DMatrix::identity(n, n) - &gain * &h;
        let p_plus = &ikh * p * ikh.transpose() + &gain * r * gain.transpose();
        (mean_plus, p_plus)
    }

    #[test]
    fn the_analysis_is_the_dense_kalman_filters_for_full_and_deficient_factors() {
        let n = 7;
        // Cells 2 and 5 unmeasured; the others with uneven information and values.
        let rho = [2.0, 0.5, 0.0, 4.0, 1.5, 0.0, 0.25];
        let y = [1.3, 0.7, 0.0, 1.1, 0.4, 0.0, 2.0];
        let b: Vec<f64> = rho.iter().zip(&y).map(|(r, y)| r * y).collect();
        for m in [7, 3] {
            let (mean, z) = prior(n, m);
            let (mean_ref, p_ref) = dense(&mean, &z, m, &rho, &b);
            let mut f = EnsembleFilter::new(mean, z, m).unwrap();
            f.assimilate(&Observations { information: &rho, weighted: &b }).unwrap();
            let zp = DMatrix::from_row_slice(n, m, f.anomalies());
            let p = &zp * zp.transpose();
            let scale = p_ref.amax();
            assert!((p - &p_ref).amax() <= 1e-12 * scale, "m = {m}: covariance");
            for (a, r) in f.mean().iter().zip(mean_ref.iter()) {
                assert!((a - r).abs() <= 1e-12 * r.abs().max(1.0), "m = {m}: mean {a} vs {r}");
            }
            let variance = f.variance();
            for j in 0..n {
                assert!((variance[j] - p_ref[(j, j)]).abs() <= 1e-12 * scale);
            }
        }
    }

    #[test]
    fn a_forecast_is_the_dense_models_on_the_mean_and_the_covariance() {
        use crate::advection::{Current, Model};
        let model = Model::new(4, 3, [1.0, 1.5], Current::Uniform([0.3, -0.2]), 0.2).unwrap();
        let (n, m) = (12, 5);
        // The model's dense A, column by column from the identity.
        let mut a = DMatrix::zeros(n, n);
        for c in 0..n {
            let mut e = vec![0.0; n];
            e[c] = 1.0;
            let mut out = vec![0.0; n];
            model.apply(&e, &mut out, 1).unwrap();
            a.set_column(c, &DVector::from_vec(out));
        }
        let (mean, z) = prior(n, m);
        let f = EnsembleFilter::new(mean.clone(), z.clone(), m).unwrap();
        let lambda = 1.1;
        let (mean2, var2) = f.forecast(&model, lambda, 2).unwrap();
        let x = DVector::from_column_slice(&mean);
        let zm = DMatrix::from_row_slice(n, m, &z);
        let a2 = &a * &a;
        let mean_ref = &a2 * x;
        let p_ref = &a2 * &zm * zm.transpose() * a2.transpose() * lambda.powi(4);
        for j in 0..n {
            assert!((mean2[j] - mean_ref[j]).abs() <= 1e-13 * mean_ref.amax());
            assert!((var2[j] - p_ref[(j, j)]).abs() <= 1e-13 * p_ref.amax());
        }
        assert_eq!(f.mean(), &mean[..], "a forecast leaves the state");
        let mut g = f.clone();
        assert!(g.predict(&model, 0.0).is_err());
        assert_eq!(g, f);
        let small = Model::new(2, 2, [1.0, 1.0], Current::Uniform([0.0, 0.0]), 0.1).unwrap();
        assert!(matches!(g.predict(&small, 1.0), Err(Error::Shape { .. })));
        assert_eq!(g, f);
    }

    /// A dense `A` (`n x n`) as a field model.
    struct Dense(DMatrix<f64>);

    impl Step for Dense {
        fn cells(&self) -> usize {
            self.0.nrows()
        }

        fn apply(&self, from: &[f64], to: &mut [f64], columns: usize) -> Result<()> {
            let n = self.0.nrows();
            let x = DMatrix::from_row_slice(n, columns, from);
            let y = &self.0 * x;
            for (j, row) in to.chunks_exact_mut(columns).enumerate() {
                for (c, o) in row.iter_mut().enumerate() {
                    *o = y[(j, c)];
                }
            }
            Ok(())
        }
    }

    #[test]
    fn a_filter_over_a_horizon_is_dao_references_dense_kalman_filter() {
        // 5 x 4 cells, the built-in advection-diffusion model's dense A, a smooth dense P0
        // factored by Cholesky (m = n: the exact factor), W = 0, one camera vehicle flying 8
        // steps: the filter (predict, then the camera's information at the reference's own
        // rollout positions) against dao-reference's Joseph-form P+_k at every step.
        use crate::advection::{Current, Model};
        use dao_reference::{Field, Grid, Problem, SensorModel, Vehicle, gaussian_covariance};
        let (nx, ny, spacing, steps) = (5, 4, [1.0, 1.0], 8);
        let n = nx * ny;
        let model = Model::new(nx, ny, spacing, Current::Uniform([0.3, -0.15]), 0.05).unwrap();
        let identity: Vec<f64> = (0..n * n).map(|i| if i / n == i % n { 1.0 } else { 0.0 }).collect();
        let mut a = vec![0.0; n * n];
        model.apply(&identity, &mut a, n).unwrap();
        let a = DMatrix::from_row_slice(n, n, &a);
        let grid = Grid::new(nx, ny, [0.0, 0.0], spacing).unwrap();
        let p0 = gaussian_covariance(&grid.positions(), 1.5, 2.0).unwrap() + DMatrix::identity(n, n) * 0.01;
        let camera = SensorModel::camera(0.1, 0.01).unwrap();
        let vehicle = Vehicle::point_mass([0.5, 0.5], 0.5, camera.clone()).unwrap();
        let field = Field::new(grid.positions(), a.clone(), DMatrix::zeros(n, n), p0.clone(), DMatrix::identity(n, n));
        let problem = Problem::new(field.unwrap(), steps, steps, vec![vehicle], Vec::new()).unwrap();
        let controls = vec![(0..steps).map(|k| vec![0.4, 0.1 * k as f64]).collect::<Vec<_>>()];
        let reference = problem.covariances(&controls).unwrap();
        let positions = problem.evaluate(&controls).unwrap().positions;

        let l = p0.clone().cholesky().unwrap().l();
        let z0: Vec<f64> = (0..n * n).map(|i| l[(i / n, i % n)]).collect();
        let mut filter = EnsembleFilter::new(vec![0.0; n], z0, n).unwrap();
        let dense = Dense(a);
        let cells = grid.positions();
        let mut worst: f64 = 0.0;
        for k in 1..=steps {
            filter.predict(&dense, 1.0).unwrap();
            let rho: Vec<f64> = cells.iter().map(|&z| 1.0 / camera.noise(positions[0][k], z)).collect();
            filter.assimilate(&Observations { information: &rho, weighted: &vec![0.0; n] }).unwrap();
            let z = DMatrix::from_row_slice(n, n, filter.anomalies());
            let p = &z * z.transpose();
            worst = worst.max((p - &reference[k]).amax() / reference[k].amax());
        }
        println!("ETKF against the dense Joseph-form filter over {steps} steps: worst relative {worst:.2e}");
        assert!(worst <= 1e-10, "worst relative difference {worst:e}");
    }

    #[test]
    fn each_cells_local_analysis_is_the_dense_filter_with_tapered_information() {
        // Row j of the LETKF is the dense Kalman filter's cell j when every measurement of cell
        // i enters with information rho_i l_ij (R localisation): checked cell by cell, for a
        // factor with fewer columns than cells, against the dense Joseph-form update.
        let (nx, ny, m) = (4usize, 3usize, 5usize);
        let n = nx * ny;
        let positions: Vec<[f64; 2]> = (0..n).map(|j| [(j % nx) as f64 * 1.5, (j / nx) as f64]).collect();
        let rho: Vec<f64> = (0..n).map(|j| if j % 5 == 2 { 0.0 } else { 0.5 + 0.25 * (j % 3) as f64 }).collect();
        let b: Vec<f64> = (0..n).map(|j| rho[j] * (0.8 + 0.1 * j as f64)).collect();
        let (mean, z) = prior(n, m);
        let radius = 3.0;
        let mut local = EnsembleFilter::new(mean.clone(), z.clone(), m).unwrap();
        local.assimilate_local(&Observations { information: &rho, weighted: &b }, &positions, radius).unwrap();
        let variance = local.variance();
        for j in 0..n {
            let taper: Vec<f64> = (0..n)
                .map(|i| {
                    let d = (positions[i][0] - positions[j][0]).hypot(positions[i][1] - positions[j][1]);
                    crate::localisation::gaspari_cohn(d, radius)
                })
                .collect();
            let rho_j: Vec<f64> = rho.iter().zip(&taper).map(|(r, l)| r * l).collect();
            let b_j: Vec<f64> = b.iter().zip(&taper).map(|(b, l)| b * l).collect();
            let (mean_ref, p_ref) = dense(&mean, &z, m, &rho_j, &b_j);
            assert!((local.mean()[j] - mean_ref[j]).abs() <= 1e-12 * mean_ref[j].abs().max(1.0), "cell {j} mean");
            assert!((variance[j] - p_ref[(j, j)]).abs() <= 1e-12 * p_ref[(j, j)].max(1e-3), "cell {j} variance");
        }
        // An infinite radius is the global analysis, bit for bit.
        let mut global = EnsembleFilter::new(mean.clone(), z.clone(), m).unwrap();
        global.assimilate(&Observations { information: &rho, weighted: &b }).unwrap();
        let mut wide = EnsembleFilter::new(mean, z, m).unwrap();
        wide.assimilate_local(&Observations { information: &rho, weighted: &b }, &positions, f64::INFINITY).unwrap();
        assert_eq!(wide, global);
        let before = wide.clone();
        let obs = Observations { information: &rho, weighted: &b };
        assert!(wide.assimilate_local(&obs, &positions[1..], radius).is_err());
        assert!(wide.assimilate_local(&obs, &positions, 0.0).is_err());
        assert!(wide.assimilate_local(&obs, &positions, f64::NAN).is_err());
        assert_eq!(wide, before);
    }

    #[test]
    fn two_halves_of_the_information_give_one_whole_analysis() {
        let (n, m) = (5, 4);
        let rho = [1.0, 3.0, 0.0, 0.5, 2.0];
        let b = [0.4, 2.1, 0.0, -0.3, 1.0];
        let (mean, z) = prior(n, m);
        let mut once = EnsembleFilter::new(mean.clone(), z.clone(), m).unwrap();
        once.assimilate(&Observations { information: &rho, weighted: &b }).unwrap();
        let half = |v: &[f64]| v.iter().map(|x| x / 2.0).collect::<Vec<f64>>();
        let (rh, bh) = (half(&rho), half(&b));
        let mut twice = EnsembleFilter::new(mean, z, m).unwrap();
        for _ in 0..2 {
            twice.assimilate(&Observations { information: &rh, weighted: &bh }).unwrap();
        }
        for (a, b) in once.mean().iter().zip(twice.mean()) {
            assert!((a - b).abs() <= 1e-12, "{a} vs {b}");
        }
        for (a, b) in once.variance().iter().zip(twice.variance()) {
            assert!((a - b).abs() <= 1e-12, "{a} vs {b}");
        }
    }

    #[test]
    fn bad_inputs_are_refused_and_leave_the_state() {
        let (mean, z) = prior(3, 2);
        assert!(matches!(EnsembleFilter::new(mean.clone(), z.clone(), 0), Err(Error::TooFewMembers { .. })));
        assert!(matches!(EnsembleFilter::new(mean.clone(), z[..5].to_vec(), 2), Err(Error::Shape { .. })));
        let mut f = EnsembleFilter::new(mean, z, 2).unwrap();
        let before = f.clone();
        let ok = [1.0, 1.0, 1.0];
        for (rho, b) in [([1.0, -1.0, 0.0], ok), ([1.0, f64::NAN, 0.0], ok), (ok, [0.0, f64::INFINITY, 0.0])] {
            assert!(f.assimilate(&Observations { information: &rho, weighted: &b }).is_err());
        }
        assert!(f.assimilate(&Observations { information: &ok[..2], weighted: &ok }).is_err());
        assert!(f.inflate(0.0).is_err() && f.inflate(f64::NAN).is_err());
        assert_eq!(f, before);
        f.inflate(2.0).unwrap();
        for (a, b) in f.variance().iter().zip(before.variance()) {
            assert!((a - 4.0 * b).abs() <= 1e-15 * b.max(1.0));
        }
    }
}

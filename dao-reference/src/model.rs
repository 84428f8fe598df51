//! The grid and the field model: full `A`, `W`, `P0`, `T` matrices, and logistic growth.

use nalgebra::{DMatrix, DVector};

use crate::error::*;
use crate::*;

/// A regular `nx x ny` grid; cell `j = iy * nx + ix` sits at `origin + (ix * hx, iy * hy)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    /// Cells along x.
    pub nx: usize,
    /// Cells along y.
    pub ny: usize,
    /// Position of cell (0, 0).
    pub origin: Point,
    /// Spacing `[hx, hy]`.
    pub spacing: Point,
}

impl Grid {
    /// A validated grid (`nx, ny >= 1`, finite origin, positive finite spacing).
    pub fn new(nx: usize, ny: usize, origin: Point, spacing: Point) -> Result<Self> {
        if nx == 0 || ny == 0 {
            return param_err("grid needs at least one cell in each direction");
        }
        if !origin.iter().all(|x| x.is_finite()) {
            return Err(RefError::NonFinite("grid origin".into()));
        }
        if !spacing.iter().all(|h| h.is_finite() && *h > 0.0) {
            return param_err("grid spacing must be positive and finite");
        }
        Ok(Grid { nx, ny, origin, spacing })
    }

    /// Number of cells.
    pub fn len(&self) -> usize {
        self.nx * self.ny
    }

    /// Whether the grid has no cells (never, for a validated grid).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Cell number of `(ix, iy)`, `None` outside the grid.
    pub fn index(&self, ix: usize, iy: usize) -> Option<usize> {
        (ix < self.nx && iy < self.ny).then(|| iy * self.nx + ix)
    }

    /// Position of cell `j`, `None` outside the grid.
    pub fn position(&self, j: usize) -> Option<Point> {
        (j < self.len()).then(|| {
            let (ix, iy) = (j % self.nx, j / self.nx);
            [self.origin[0] + ix as f64 * self.spacing[0], self.origin[1] + iy as f64 * self.spacing[1]]
        })
    }

    /// Positions of all cells in cell order.
    pub fn positions(&self) -> Vec<Point> {
        (0..self.len()).filter_map(|j| self.position(j)).collect()
    }
}

/// The linear Gaussian field model with full matrices.
#[derive(Debug, Clone, PartialEq)]
pub struct Field {
    /// Cell positions `z_j` (n of them).
    pub positions: Vec<Point>,
    /// State transition `A` (n x n).
    pub a: DMatrix<f64>,
    /// Process noise covariance `B W B^T` (n x n; symmetric part used).
    pub w: DMatrix<f64>,
    /// Initial covariance `P0 = P+_0` (n x n; symmetric part used).
    pub p0: DMatrix<f64>,
    /// Target weight matrix `T` (n x n; symmetric part used).
    pub t: DMatrix<f64>,
}

impl Field {
    /// A validated field from full matrices.
    pub fn new(
        positions: Vec<Point>,
        a: DMatrix<f64>,
        w: DMatrix<f64>,
        p0: DMatrix<f64>,
        t: DMatrix<f64>,
    ) -> Result<Self> {
        let f = Field { positions, a, w, p0, t };
        f.validate()?;
        Ok(f)
    }

    /// A diagonal field `A = diag(a)`, `W = diag(w)`, `P0 = diag(p0)`, `T = diag(t)`.
    pub fn diagonal(positions: Vec<Point>, a: &[f64], w: &[f64], p0: &[f64], t: &[f64]) -> Result<Self> {
        let n = positions.len();
        for (name, v) in [("a", a), ("w", w), ("p0", p0), ("t", t)] {
            if v.len() != n {
                return size_err(format!("{name} has {} entries, expected {n}", v.len()));
            }
        }
        let d = |v: &[f64]| DMatrix::from_diagonal(&DVector::from_column_slice(v));
        Field::new(positions, d(a), d(w), d(p0), d(t))
    }

    /// An advection field on `grid`: `A = advection_operator(grid, c)`, with the given full
    /// process noise, initial covariance and target weight matrices.
    pub fn advection(grid: &Grid, c: f64, w: DMatrix<f64>, p0: DMatrix<f64>, t: DMatrix<f64>) -> Result<Self> {
        Field::new(grid.positions(), advection_operator(grid, c)?, w, p0, t)
    }

    /// Number of cells.
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    /// Whether the field has no cells.
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    /// Checks sizes and finiteness.
    pub fn validate(&self) -> Result<()> {
        let n = self.len();
        if n == 0 {
            return size_err("field has no cells");
        }
        if !self.positions.iter().flatten().all(|x| x.is_finite()) {
            return Err(RefError::NonFinite("cell positions".into()));
        }
        check_shape("A", &self.a, n, n)?;
        check_shape("W", &self.w, n, n)?;
        check_shape("P0", &self.p0, n, n)?;
        check_shape("T", &self.t, n, n)
    }
}

/// Upwind advection in +x on `grid`: `A = (1 - c) I + c S_x`, where `(S_x f)(ix, iy) =
/// f(ix - 1, iy)` and zero inflow at `ix = 0`. Non-diagonal; `0 <= c <= 1` is the stable range
/// (not enforced, `c` only has to be finite).
pub fn advection_operator(grid: &Grid, c: f64) -> Result<DMatrix<f64>> {
    if !c.is_finite() {
        return Err(RefError::NonFinite("advection Courant number".into()));
    }
    let n = grid.len();
    let mut a = DMatrix::identity(n, n) * (1.0 - c);
    for iy in 0..grid.ny {
        for ix in 1..grid.nx {
            let j = iy * grid.nx + ix;
            a[(j, j - 1)] += c;
        }
    }
    Ok(a)
}

/// The Gaussian covariance `C_ij = variance * exp(-|z_i - z_j|^2 / (2 length^2))` (positive
/// semidefinite; add a multiple of the identity where a definite matrix is needed).
pub fn gaussian_covariance(positions: &[Point], variance: f64, length: f64) -> Result<DMatrix<f64>> {
    if !(variance.is_finite() && variance >= 0.0 && length.is_finite() && length > 0.0) {
        return param_err("gaussian covariance needs variance >= 0 and length > 0");
    }
    let n = positions.len();
    Ok(DMatrix::from_fn(n, n, |i, j| {
        let dx = positions[i][0] - positions[j][0];
        let dy = positions[i][1] - positions[j][1];
        variance * (-(dx * dx + dy * dy) / (2.0 * length * length)).exp()
    }))
}

/// Logistic growth of the field: `f_k = A f_{k-1} + gamma f_{k-1} o (1 - f_{k-1} / kappa)`
/// (`o` elementwise; with a diagonal `A` this is dao-core's per-cell `f+ = a f + gamma f (1 -
/// f/kappa)`).
///
/// The filter is then the extended Kalman filter whose transition into step k is the Jacobian of
/// that map at the estimate of step k - 1, `A_k = A + gamma diag(1 - 2 fhat_{k-1} / kappa)`,
/// taken along the open-loop forecast `fhat_k` (the same map, no measurements) of the current
/// estimate `fhat_0`, for every step k = 1..F. The forecast does not depend on the controls, so
/// the `A_k` are constants of the problem.
#[derive(Debug, Clone, PartialEq)]
pub struct Growth {
    /// Growth rate per step.
    pub gamma: f64,
    /// Carrying capacity (`> 0`).
    pub kappa: f64,
    /// The current estimate `fhat_0`, one value per cell.
    pub estimate: Vec<f64>,
}

impl Growth {
    pub(crate) fn validate(&self, n: usize) -> Result<()> {
        if !(self.gamma.is_finite() && self.kappa.is_finite() && self.estimate.iter().all(|x| x.is_finite())) {
            return Err(RefError::NonFinite("growth".into()));
        }
        if self.kappa <= 0.0 {
            return param_err("growth needs kappa > 0");
        }
        if self.estimate.len() != n {
            return size_err(format!("growth estimate has {} entries, expected {n}", self.estimate.len()));
        }
        Ok(())
    }

    /// One step of the nonlinear map, `A f + gamma f o (1 - f / kappa)`.
    pub(crate) fn step(&self, a: &DMatrix<f64>, f: &DVector<f64>) -> DVector<f64> {
        a * f + f.map(|x| self.gamma * x * (1.0 - x / self.kappa))
    }

    /// Its Jacobian at `f`, `A + gamma diag(1 - 2 f / kappa)`.
    pub(crate) fn jacobian(&self, a: &DMatrix<f64>, f: &DVector<f64>) -> DMatrix<f64> {
        let mut j = a.clone();
        for (i, x) in f.iter().enumerate() {
            j[(i, i)] += self.gamma * (1.0 - 2.0 * x / self.kappa);
        }
        j
    }
}

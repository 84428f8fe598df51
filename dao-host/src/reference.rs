//! Dense float64 reference of the paper's general matrix equations.
//!
//! This module evaluates the DAO cost and its control gradient with full `n x n` matrices, the
//! way the paper writes them (covariance recursion eqs. 7-8, matrix adjoint eq. 16a, vehicle
//! adjoint eqs. 19-20, gradient eq. 21), without using any diagonal structure. It is slow
//! (`O(K (m^3 + n^3))` per evaluation, `m` = rows of all sensors active at a step) and exists
//! to check the fast diagonal code of `dao-core` on small grids (up to about 20 x 20 cells and
//! K of about 60), and to show what happens when `A`, `W`, `P0` or `T` are not diagonal.
//!
//! # Conventions
//!
//! Time indexing follows `dao-math.md` section 2: `q_0` and `P0 = P+_0` are known at k = 0,
//! controls `u_0..u_{K-1}` produce `q_1..q_K`, and measurements happen at k = 1..K at the
//! positions `q_k`. Only the symmetric parts of `W`, `P0` and `T` are used (a non-symmetric
//! `T` enters `trace(T P)` only through its symmetric part anyway); likewise for `Qu`.
//!
//! # Forward pass
//!
//! For k = 1..K:
//!
//! ```text
//! P-_k = A_k P+_{k-1} A_k^T + W
//! H_k  = the observation matrices of the sensors active at step k, stacked (m x n)
//! R_k  = their noise covariances, block diagonal (m x m; each block is diagonal here)
//! M_k  = H_k P-_k H_k^T + R_k,     L_k = P-_k H_k^T M_k^{-1}   (Cholesky of M_k)
//! P+_k = (I - L_k H_k) P-_k (I - L_k H_k)^T + L_k R_k L_k^T     (Joseph form, symmetrised)
//! ```
//!
//! A step at which no sensor is active has `P+_k = P-_k`. The Joseph form equals the plain form
//! `P- - P- H^T M^{-1} H P-` identically when `L` is the optimal gain, so it has the same
//! derivatives; it is used because it stays symmetric positive semidefinite under round-off.
//! Then `P_F` is `P+_K` propagated `F - K` more steps with `P <- A_k P A_k^T + W`, k = K+1..F
//! (which is `Phi P+_K Phi^T`, `Phi = A_F ... A_{K+1}`, plus the propagated process noise), and
//!
//! ```text
//! J = trace(T P_F) + sum_i ( sum_{k=0}^{K-1} g_i(q_k, u_k) + h_i(q_K) ).
//! ```
//!
//! The field transition `A_k` is the constant `A` for a linear field. For a logistically
//! growing field ([`Growth`]) it is the extended Kalman filter's linearisation
//! `A_k = A + gamma diag(1 - 2 fhat_{k-1} / kappa)` along the open-loop forecast `fhat` of the
//! current estimate, for every k = 1..F; it does not depend on the controls.
//!
//! The running cost `g_i` is a sum of [`RunningCost`]s: the control effort `1/2 u^T Qu u` (full
//! `Qu`) and state penalties (a quadratic about a reference state, a soft keep-in rectangle on
//! the position), charged at k = 0..K-1 (at k = 0 the state part is a constant); the terminal
//! cost `h_i` is a sum of [`TerminalCost`]s (a quadratic about a target state, return to a
//! point). Vehicles move by linear dynamics (the paper's point mass among them) or by the
//! nonlinear unicycle ([`Dynamics::Unicycle`]), whose Jacobians are taken along the trajectory.
//! Sensors are the paper's camera or a short-range probe ([`SensorModel`]).
//!
//! # Adjoint derivation
//!
//! Let `S_k = dJ/dP+_k` (symmetric, gradient with respect to the Frobenius inner product
//! `<X, Y> = trace(X^T Y)`).
//!
//! *Terminal.* `P_F = Phi P+_K Phi^T + const` with `Phi = A_F ... A_{K+1}`, so
//! `<T, dP_F> = <Phi^T T Phi, dP+_K>` and `S_K = Phi^T T Phi` (paper eq. 16a's start; computed
//! by applying `S <- A_k^T S A_k` to `T` for k = F down to K+1).
//!
//! *Update.* Differentiate `P+ = P- - P- H^T M^{-1} H P-` with `M = H P- H^T + R`, using
//! `d(M^{-1}) = -M^{-1} dM M^{-1}` and `dM = H dP- H^T + dR`:
//!
//! ```text
//! dP+ = dP- - dP- H^T L^T - L H dP- + L (H dP- H^T + dR) L^T
//!     = (I - L H) dP- (I - L H)^T + L dR L^T          (using L^T = M^{-1} H P-).
//! ```
//!
//! Taking `<S, .>` and moving the factors across the trace:
//!
//! ```text
//! dJ/dP- = (I - L H)^T S (I - L H)                    (the paper's L*(S) = 0, eq. 16a)
//! dJ/dR  = L^T S L = M^{-1} H P- S P- H^T M^{-1}      (the paper's (L^T S L)_ii, eq. 18)
//! ```
//!
//! A sensor `i` with `H_i = I` and `R_i = diag(r_i(pos, z_j))` therefore has
//! `dJ/dr_{i,j} = (L^T S L)[o_i + j, o_i + j]` (`o_i` = its row offset in the stack); this is
//! reported as [`Evaluation::noise_sensitivity`]. (A position-dependent `H_i` would add
//! `dJ/dH = -2 L^T S (I - L H) P-`, the paper's second term in eq. 20a; `H_i = I` here, so it
//! is zero.)
//!
//! *Propagation.* `P-_k = A_k P+_{k-1} A_k^T + W` gives `S_{k-1} = A_k^T (dJ/dP-_k) A_k`, down to
//! `S_0 = dJ/dP0` ([`Evaluation::sensitivity`] is its diagonal).
//!
//! *Vehicles.* The position sensitivity of vehicle `i` at step `k` is
//! `d_k = sum_j dJ/dr_{i,j} * dr_i/dpos(pos_k, z_j)`, placed into the position components of
//! the state. With the Jacobians `F_k = df/dq`, `G_k = df/du` along the trajectory:
//!
//! ```text
//! lambda_K = d_K + dh/dq(q_K)
//! lambda_k = d_k + dg/dq(q_k, u_k) + F_k^T lambda_{k+1}        k = K-1..1
//! dJ/du_k  = G_k^T lambda_{k+1} + dg/du(q_k, u_k)              k = 0..K-1
//! ```
//!
//! (the paper's eqs. 20a and 21, with its `r_k` shifted by one index to match this time
//! convention).
//!
//! # Cost
//!
//! The forward pass keeps the gain `L_k` (n x m) of every step with a measurement for the adjoint
//! pass: about `8 n m K` bytes (150 MB for n = 400, two sensors, K = 60). The work is dominated by
//! the dense products and the Cholesky solve of the `m x m` innovation covariance per step.
//!
//! # Building a problem
//!
//! ```
//! use dao_host::reference::*;
//! let grid = Grid::new(5, 6, [0.0, 0.0], [1.0, 1.0]).unwrap();
//! let n = grid.len();
//! let field = Field::diagonal(grid.positions(), &vec![1.005; n], &vec![0.01; n],
//!     &vec![1.0; n], &vec![1.0; n]).unwrap();
//! let camera = SensorModel::camera(1.0, 0.001).unwrap();
//! let v = Vehicle::point_mass([0.0, 0.0], 1.0, camera).unwrap();
//! let problem = Problem::new(field, 8, 10, vec![v], vec![]).unwrap();
//! let controls = vec![vec![vec![0.1, 0.2]; 8]];
//! let e = problem.evaluate(&controls).unwrap();
//! assert!(e.cost.is_finite() && e.gradient[0].len() == 8);
//! ```

use std::collections::BTreeSet;
use std::fmt;

use nalgebra::{DMatrix, DVector};

/// A point in the plane, `[x, y]`.
pub type Point = [f64; 2];

/// Controls (and control gradients) laid out as `[vehicle][step k = 0..K-1][component]`.
pub type Controls = Vec<Vec<Vec<f64>>>;

/// What can go wrong in the reference.
#[derive(Debug, Clone, PartialEq)]
pub enum RefError {
    /// Inconsistent sizes (matrix shapes, control counts, indices).
    Size(String),
    /// A parameter outside its allowed range (non-positive spacing, zero period, ...).
    Parameter(String),
    /// A non-finite input or intermediate result.
    NonFinite(String),
    /// The innovation covariance `H P- H^T + R` at this step was not positive definite.
    NotPositiveDefinite {
        /// The measurement step k (1..=K).
        step: usize,
    },
}

impl fmt::Display for RefError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RefError::Size(s) => write!(f, "size mismatch: {s}"),
            RefError::Parameter(s) => write!(f, "invalid parameter: {s}"),
            RefError::NonFinite(s) => write!(f, "non-finite value: {s}"),
            RefError::NotPositiveDefinite { step } => {
                write!(f, "innovation covariance not positive definite at step {step}")
            }
        }
    }
}

impl std::error::Error for RefError {}

/// Result alias of this module.
pub type Result<T> = std::result::Result<T, RefError>;

fn size_err<T>(msg: impl Into<String>) -> Result<T> {
    Err(RefError::Size(msg.into()))
}

fn param_err<T>(msg: impl Into<String>) -> Result<T> {
    Err(RefError::Parameter(msg.into()))
}

fn check_finite_matrix(name: &str, m: &DMatrix<f64>) -> Result<()> {
    if m.iter().all(|x| x.is_finite()) { Ok(()) } else { Err(RefError::NonFinite(name.to_string())) }
}

fn check_shape(name: &str, m: &DMatrix<f64>, rows: usize, cols: usize) -> Result<()> {
    if m.nrows() != rows || m.ncols() != cols {
        return size_err(format!("{name} is {}x{}, expected {rows}x{cols}", m.nrows(), m.ncols()));
    }
    check_finite_matrix(name, m)
}

fn sym(m: &DMatrix<f64>) -> DMatrix<f64> {
    (m + m.transpose()) * 0.5
}

fn diag_vec(m: &DMatrix<f64>) -> Vec<f64> {
    (0..m.nrows().min(m.ncols())).map(|i| m[(i, i)]).collect()
}

// ---------------------------------------------------------------------------------------------
// Grid and field
// ---------------------------------------------------------------------------------------------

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

// ---------------------------------------------------------------------------------------------
// Sensors and schedules
// ---------------------------------------------------------------------------------------------

/// A sensor noise model. Every kind observes every cell (`H = I`) with diagonal noise
/// `R = diag(r(pos, z_j))`.
#[derive(Debug, Clone, PartialEq)]
pub enum SensorModel {
    /// The paper's camera, eq. (26): `r = beta/2 (|pos - z|^2 + eps)`.
    Camera {
        /// Width parameter (0.1 wide view, 1 narrow view in the paper).
        beta: f64,
        /// Regularisation at zero distance.
        eps: f64,
    },
    /// A short-range probe: `r = r0 exp(|pos - z|^2 / (2 sigma^2))`, precise at the sensor and
    /// blind far from it.
    Probe {
        /// Noise variance at zero distance.
        r0: f64,
        /// Reach (length units).
        sigma: f64,
    },
}

impl SensorModel {
    /// A validated camera (`beta > 0`, `eps > 0`).
    pub fn camera(beta: f64, eps: f64) -> Result<Self> {
        let s = SensorModel::Camera { beta, eps };
        s.validate()?;
        Ok(s)
    }

    /// A validated probe (`r0 > 0`, `sigma > 0`).
    pub fn probe(r0: f64, sigma: f64) -> Result<Self> {
        let s = SensorModel::Probe { r0, sigma };
        s.validate()?;
        Ok(s)
    }

    /// Checks the parameters.
    pub fn validate(&self) -> Result<()> {
        let positive = |x: f64| x.is_finite() && x > 0.0;
        match *self {
            SensorModel::Camera { beta, eps } => {
                if positive(beta) && positive(eps) {
                    Ok(())
                } else {
                    param_err("camera needs beta > 0 and eps > 0")
                }
            }
            SensorModel::Probe { r0, sigma } => {
                if positive(r0) && positive(sigma) {
                    Ok(())
                } else {
                    param_err("probe needs r0 > 0 and sigma > 0")
                }
            }
        }
    }

    /// Observation matrix of this sensor on a field of `n` cells (rows = measurements).
    pub fn observation_matrix(&self, n: usize) -> DMatrix<f64> {
        match self {
            SensorModel::Camera { .. } | SensorModel::Probe { .. } => DMatrix::identity(n, n),
        }
    }

    /// Noise variance `r(pos, z)` of the measurement of the cell at `z`.
    pub fn noise(&self, pos: Point, z: Point) -> f64 {
        let (dx, dy) = (pos[0] - z[0], pos[1] - z[1]);
        let d2 = dx * dx + dy * dy;
        match *self {
            SensorModel::Camera { beta, eps } => 0.5 * beta * (d2 + eps),
            SensorModel::Probe { r0, sigma } => r0 * (d2 / (2.0 * sigma * sigma)).exp(),
        }
    }

    /// Gradient `dr/dpos` of [`SensorModel::noise`].
    pub fn noise_gradient(&self, pos: Point, z: Point) -> Point {
        let (dx, dy) = (pos[0] - z[0], pos[1] - z[1]);
        match *self {
            SensorModel::Camera { beta, .. } => [beta * dx, beta * dy],
            // d/dpos of r0 exp(|pos - z|^2 / (2 sigma^2)) = r * (pos - z) / sigma^2.
            SensorModel::Probe { sigma, .. } => {
                let r = self.noise(pos, z);
                let s2 = sigma * sigma;
                [r * dx / s2, r * dy / s2]
            }
        }
    }
}

/// At which steps k (1..=K) a sensor measures. Steps outside 1..=K are never active (`P0`
/// already contains anything measured at k = 0).
#[derive(Debug, Clone, PartialEq, Default)]
pub enum Schedule {
    /// Every step 1..=K.
    #[default]
    Always,
    /// Steps with `k % period == offset % period`.
    Every {
        /// The period, at least 1.
        period: usize,
        /// The phase.
        offset: usize,
    },
    /// An explicit set of steps.
    Steps(BTreeSet<usize>),
}

impl Schedule {
    /// `Every { period, offset }`, validated (`period >= 1`).
    pub fn every(period: usize, offset: usize) -> Result<Self> {
        if period == 0 {
            return param_err("schedule period must be at least 1");
        }
        Ok(Schedule::Every { period, offset })
    }

    /// An explicit set of steps.
    pub fn steps(steps: impl IntoIterator<Item = usize>) -> Self {
        Schedule::Steps(steps.into_iter().collect())
    }

    /// Whether the sensor measures at step `k` (always false for k = 0).
    pub fn is_active(&self, k: usize) -> bool {
        if k == 0 {
            return false;
        }
        match self {
            Schedule::Always => true,
            Schedule::Every { period, offset } => *period > 0 && k % period == offset % period,
            Schedule::Steps(s) => s.contains(&k),
        }
    }

    fn validate(&self) -> Result<()> {
        match self {
            Schedule::Every { period: 0, .. } => param_err("schedule period must be at least 1"),
            _ => Ok(()),
        }
    }
}

/// A routine sensor at a fixed position; no controls.
#[derive(Debug, Clone, PartialEq)]
pub struct FixedSensor {
    /// Where it sits.
    pub position: Point,
    /// Its noise model.
    pub model: SensorModel,
    /// When it measures.
    pub schedule: Schedule,
}

// ---------------------------------------------------------------------------------------------
// Vehicles
// ---------------------------------------------------------------------------------------------

/// Vehicle dynamics `q_{k+1} = f_k(q_k, u_k)` with Jacobians `F_k = df/dq`, `G_k = df/du`.
#[derive(Debug, Clone, PartialEq)]
pub enum Dynamics {
    /// `q_{k+1} = F q_k + G u_k`.
    Linear {
        /// State matrix (nq x nq).
        f: DMatrix<f64>,
        /// Control matrix (nq x nu).
        g: DMatrix<f64>,
    },
    /// The unicycle, state `(x, y, heading, speed)`, control `(acceleration, turn rate)`,
    /// explicit Euler over `dt`: `x+ = x + dt v cos th`, `y+ = y + dt v sin th`,
    /// `th+ = th + dt w`, `v+ = v + dt a`. Nonlinear: its Jacobians depend on the state.
    Unicycle {
        /// Time step.
        dt: f64,
    },
}

impl Dynamics {
    /// Validated linear dynamics.
    pub fn linear(f: DMatrix<f64>, g: DMatrix<f64>) -> Result<Self> {
        let d = Dynamics::Linear { f, g };
        d.validate()?;
        Ok(d)
    }

    /// The paper's point mass with linear drag, state `(x, xdot, y, ydot)`, control
    /// `(ux, uy)`, discretised by exact zero-order hold with step `dt` (dao-math section 6).
    pub fn point_mass_drag(dt: f64) -> Result<Self> {
        if !(dt.is_finite() && dt > 0.0) {
            return param_err("point mass needs dt > 0");
        }
        let e = (-dt).exp();
        let mut f = DMatrix::zeros(4, 4);
        let mut g = DMatrix::zeros(4, 2);
        for axis in 0..2 {
            let o = 2 * axis;
            f[(o, o)] = 1.0;
            f[(o, o + 1)] = 1.0 - e;
            f[(o + 1, o + 1)] = e;
            g[(o, axis)] = dt - (1.0 - e);
            g[(o + 1, axis)] = 1.0 - e;
        }
        Dynamics::linear(f, g)
    }

    /// The unicycle with time step `dt > 0` (position indices `[0, 1]`).
    pub fn unicycle(dt: f64) -> Result<Self> {
        let d = Dynamics::Unicycle { dt };
        d.validate()?;
        Ok(d)
    }

    /// State dimension nq.
    pub fn state_dim(&self) -> usize {
        match self {
            Dynamics::Linear { f, .. } => f.nrows(),
            Dynamics::Unicycle { .. } => 4,
        }
    }

    /// Control dimension nu.
    pub fn control_dim(&self) -> usize {
        match self {
            Dynamics::Linear { g, .. } => g.ncols(),
            Dynamics::Unicycle { .. } => 2,
        }
    }

    /// One step from `q_k` with `u_k`.
    pub fn step(&self, _k: usize, q: &DVector<f64>, u: &DVector<f64>) -> DVector<f64> {
        match self {
            Dynamics::Linear { f, g } => f * q + g * u,
            Dynamics::Unicycle { dt } => {
                let (th, v) = (q[2], q[3]);
                DVector::from_column_slice(&[
                    q[0] + dt * v * th.cos(),
                    q[1] + dt * v * th.sin(),
                    th + dt * u[1],
                    v + dt * u[0],
                ])
            }
        }
    }

    /// `(F_k, G_k)` at `(q_k, u_k)`.
    pub fn jacobians(&self, _k: usize, q: &DVector<f64>, _u: &DVector<f64>) -> (DMatrix<f64>, DMatrix<f64>) {
        match self {
            Dynamics::Linear { f, g } => (f.clone(), g.clone()),
            Dynamics::Unicycle { dt } => {
                let (th, v) = (q[2], q[3]);
                #[rustfmt::skip]
                let f = DMatrix::from_row_slice(4, 4, &[
                    1.0, 0.0, -dt * v * th.sin(), dt * th.cos(),
                    0.0, 1.0,  dt * v * th.cos(), dt * th.sin(),
                    0.0, 0.0,  1.0,               0.0,
                    0.0, 0.0,  0.0,               1.0,
                ]);
                #[rustfmt::skip]
                let g = DMatrix::from_row_slice(4, 2, &[
                    0.0, 0.0,
                    0.0, 0.0,
                    0.0, *dt,
                    *dt, 0.0,
                ]);
                (f, g)
            }
        }
    }

    fn validate(&self) -> Result<()> {
        match self {
            Dynamics::Linear { f, g } => {
                let nq = f.nrows();
                if nq == 0 {
                    return size_err("vehicle state dimension is zero");
                }
                check_shape("vehicle F", f, nq, nq)?;
                check_shape("vehicle G", g, nq, g.ncols())
            }
            Dynamics::Unicycle { dt } => {
                if dt.is_finite() && *dt > 0.0 {
                    Ok(())
                } else {
                    param_err("unicycle needs dt > 0")
                }
            }
        }
    }
}

/// `weight/2 * (distance of x outside [lo, hi])^2` and its derivative in `x`.
fn outside_penalty(x: f64, lo: f64, hi: f64, weight: f64) -> (f64, f64) {
    let below = (lo - x).max(0.0);
    let above = (x - hi).max(0.0);
    (0.5 * weight * (below * below + above * above), weight * (above - below))
}

/// One running cost `g(q_k, u_k)`, charged at every step k = 0..K-1 (at k = 0 it depends on the
/// fixed `q_0` only through its state part, a constant). A vehicle's running cost is the sum of
/// its list of them.
#[derive(Debug, Clone, PartialEq)]
pub enum RunningCost {
    /// `1/2 u^T Qu u` (symmetric part of `Qu` used).
    Effort {
        /// The control weight (nu x nu).
        qu: DMatrix<f64>,
    },
    /// `1/2 (q - target)^T weight (q - target)` (symmetric part of `weight` used); a diagonal
    /// `weight` on the velocity components with a zero target is a speed penalty.
    StateQuadratic {
        /// Weight (nq x nq).
        weight: DMatrix<f64>,
        /// Reference state (nq).
        target: DVector<f64>,
    },
    /// Soft keep-in rectangle on the position: `weight/2 * e^2` per axis, `e` the distance of the
    /// coordinate outside `[min, max]` (zero inside).
    KeepIn {
        /// Lower-left corner.
        min: Point,
        /// Upper-right corner.
        max: Point,
        /// Weight `>= 0`.
        weight: f64,
    },
}

impl RunningCost {
    /// Value at `(q, u)`; `position_index` gives the position components of `q`.
    pub fn value(&self, position_index: [usize; 2], q: &DVector<f64>, u: &DVector<f64>) -> f64 {
        match self {
            RunningCost::Effort { qu } => 0.5 * u.dot(&(qu * u)),
            RunningCost::StateQuadratic { weight, target } => {
                let e = q - target;
                0.5 * e.dot(&(weight * &e))
            }
            RunningCost::KeepIn { min, max, weight } => {
                (0..2).map(|axis| outside_penalty(q[position_index[axis]], min[axis], max[axis], *weight).0).sum()
            }
        }
    }

    /// `dg/dq`.
    pub fn grad_q(&self, position_index: [usize; 2], q: &DVector<f64>, _u: &DVector<f64>) -> DVector<f64> {
        match self {
            RunningCost::Effort { .. } => DVector::zeros(q.len()),
            RunningCost::StateQuadratic { weight, target } => sym(weight) * (q - target),
            RunningCost::KeepIn { min, max, weight } => {
                let mut g = DVector::zeros(q.len());
                for axis in 0..2 {
                    let c = position_index[axis];
                    g[c] += outside_penalty(q[c], min[axis], max[axis], *weight).1;
                }
                g
            }
        }
    }

    /// `dg/du`.
    pub fn grad_u(&self, _q: &DVector<f64>, u: &DVector<f64>) -> DVector<f64> {
        match self {
            RunningCost::Effort { qu } => sym(qu) * u,
            RunningCost::StateQuadratic { .. } | RunningCost::KeepIn { .. } => DVector::zeros(u.len()),
        }
    }

    fn validate(&self, nq: usize, nu: usize) -> Result<()> {
        match self {
            RunningCost::Effort { qu } => check_shape("Qu", qu, nu, nu),
            RunningCost::StateQuadratic { weight, target } => {
                check_shape("state penalty weight", weight, nq, nq)?;
                check_vector("state penalty target", target, nq)
            }
            RunningCost::KeepIn { min, max, weight } => {
                if !(min.iter().chain(max).all(|x| x.is_finite()) && weight.is_finite()) {
                    return Err(RefError::NonFinite("keep-in rectangle".into()));
                }
                if *weight < 0.0 || min[0] > max[0] || min[1] > max[1] {
                    return param_err("keep-in needs weight >= 0 and min <= max");
                }
                Ok(())
            }
        }
    }
}

fn check_vector(name: &str, v: &DVector<f64>, len: usize) -> Result<()> {
    if v.len() != len {
        return size_err(format!("{name} has {} entries, expected {len}", v.len()));
    }
    if !v.iter().all(|x| x.is_finite()) {
        return Err(RefError::NonFinite(name.into()));
    }
    Ok(())
}

/// One terminal cost `h(q_K)`; a vehicle's terminal cost is the sum of its list of them.
#[derive(Debug, Clone, PartialEq)]
pub enum TerminalCost {
    /// `h = 1/2 (q - target)^T weight (q - target)` (symmetric part of `weight` used).
    Quadratic {
        /// Weight (nq x nq).
        weight: DMatrix<f64>,
        /// Target state (nq).
        target: DVector<f64>,
    },
    /// `h = weight/2 |pos(q) - point|^2`: return to a point.
    ReturnTo {
        /// Where to end.
        point: Point,
        /// Weight `>= 0`.
        weight: f64,
    },
}

impl TerminalCost {
    /// Value at `q_K`; `position_index` gives the position components of `q`.
    pub fn value(&self, position_index: [usize; 2], q: &DVector<f64>) -> f64 {
        match self {
            TerminalCost::Quadratic { weight, target } => {
                let e = q - target;
                0.5 * e.dot(&(weight * &e))
            }
            TerminalCost::ReturnTo { point, weight } => {
                let dx = q[position_index[0]] - point[0];
                let dy = q[position_index[1]] - point[1];
                0.5 * weight * (dx * dx + dy * dy)
            }
        }
    }

    /// `dh/dq` at `q_K`.
    pub fn grad(&self, position_index: [usize; 2], q: &DVector<f64>) -> DVector<f64> {
        match self {
            TerminalCost::Quadratic { weight, target } => sym(weight) * (q - target),
            TerminalCost::ReturnTo { point, weight } => {
                let mut g = DVector::zeros(q.len());
                for axis in 0..2 {
                    g[position_index[axis]] += weight * (q[position_index[axis]] - point[axis]);
                }
                g
            }
        }
    }

    fn validate(&self, nq: usize) -> Result<()> {
        match self {
            TerminalCost::Quadratic { weight, target } => {
                check_shape("terminal weight", weight, nq, nq)?;
                check_vector("terminal target", target, nq)
            }
            TerminalCost::ReturnTo { point, weight } => {
                if !(point.iter().all(|x| x.is_finite()) && weight.is_finite()) {
                    return Err(RefError::NonFinite("return-to point".into()));
                }
                if *weight < 0.0 {
                    return param_err("return-to needs weight >= 0");
                }
                Ok(())
            }
        }
    }
}

/// A sensor vehicle.
#[derive(Debug, Clone, PartialEq)]
pub struct Vehicle {
    /// Its dynamics.
    pub dynamics: Dynamics,
    /// Initial state `q_0`.
    pub q0: DVector<f64>,
    /// Indices of x and y in the state.
    pub position_index: [usize; 2],
    /// Its sensor.
    pub sensor: SensorModel,
    /// When its sensor measures.
    pub schedule: Schedule,
    /// Running costs, summed.
    pub running: Vec<RunningCost>,
    /// Terminal costs, summed (none: `h = 0`).
    pub terminal: Vec<TerminalCost>,
}

impl Vehicle {
    /// A vehicle with running cost `1/2 u^T u` (`Qu = I`), schedule [`Schedule::Always`] and no
    /// terminal cost.
    pub fn new(dynamics: Dynamics, q0: DVector<f64>, position_index: [usize; 2], sensor: SensorModel) -> Result<Self> {
        let nu = dynamics.control_dim();
        let v = Vehicle {
            dynamics,
            q0,
            position_index,
            sensor,
            schedule: Schedule::Always,
            running: vec![RunningCost::Effort { qu: DMatrix::identity(nu, nu) }],
            terminal: Vec::new(),
        };
        v.validate(0)?;
        Ok(v)
    }

    /// The paper's point mass with drag ([`Dynamics::point_mass_drag`]) at rest at `start`.
    pub fn point_mass(start: Point, dt: f64, sensor: SensorModel) -> Result<Self> {
        let q0 = DVector::from_column_slice(&[start[0], 0.0, start[1], 0.0]);
        Vehicle::new(Dynamics::point_mass_drag(dt)?, q0, [0, 2], sensor)
    }

    /// A unicycle ([`Dynamics::unicycle`]) starting at `start` with `heading` and `speed`.
    pub fn unicycle(start: Point, heading: f64, speed: f64, dt: f64, sensor: SensorModel) -> Result<Self> {
        let q0 = DVector::from_column_slice(&[start[0], start[1], heading, speed]);
        Vehicle::new(Dynamics::unicycle(dt)?, q0, [0, 1], sensor)
    }

    /// With another schedule.
    pub fn with_schedule(mut self, schedule: Schedule) -> Self {
        self.schedule = schedule;
        self
    }

    /// With another control weight `Qu` (replacing the effort term).
    pub fn with_control_weight(mut self, qu: DMatrix<f64>) -> Self {
        self.running.retain(|r| !matches!(r, RunningCost::Effort { .. }));
        self.running.insert(0, RunningCost::Effort { qu });
        self
    }

    /// With one more running cost.
    pub fn with_running(mut self, running: RunningCost) -> Self {
        self.running.push(running);
        self
    }

    /// With one more terminal cost.
    pub fn with_terminal(mut self, terminal: TerminalCost) -> Self {
        self.terminal.push(terminal);
        self
    }

    /// Position `(q[ix], q[iy])` of state `q` (indices must be valid).
    pub fn position(&self, q: &DVector<f64>) -> Point {
        [q[self.position_index[0]], q[self.position_index[1]]]
    }

    /// Sum of the running costs at `(q, u)`.
    pub fn running_value(&self, q: &DVector<f64>, u: &DVector<f64>) -> f64 {
        self.running.iter().map(|r| r.value(self.position_index, q, u)).sum()
    }

    /// Sum of the terminal costs at `q`.
    pub fn terminal_value(&self, q: &DVector<f64>) -> f64 {
        self.terminal.iter().map(|h| h.value(self.position_index, q)).sum()
    }

    fn running_grad_q(&self, q: &DVector<f64>, u: &DVector<f64>) -> DVector<f64> {
        self.running.iter().fold(DVector::zeros(q.len()), |acc, r| acc + r.grad_q(self.position_index, q, u))
    }

    fn running_grad_u(&self, q: &DVector<f64>, u: &DVector<f64>) -> DVector<f64> {
        self.running.iter().fold(DVector::zeros(u.len()), |acc, r| acc + r.grad_u(q, u))
    }

    fn terminal_grad(&self, q: &DVector<f64>) -> DVector<f64> {
        self.terminal.iter().fold(DVector::zeros(q.len()), |acc, h| acc + h.grad(self.position_index, q))
    }

    fn validate(&self, i: usize) -> Result<()> {
        self.dynamics.validate()?;
        let nq = self.dynamics.state_dim();
        let nu = self.dynamics.control_dim();
        if self.q0.len() != nq {
            return size_err(format!("vehicle {i}: q0 has {} entries, expected {nq}", self.q0.len()));
        }
        if !self.q0.iter().all(|x| x.is_finite()) {
            return Err(RefError::NonFinite(format!("vehicle {i}: q0")));
        }
        if self.position_index.iter().any(|&p| p >= nq) {
            return size_err(format!("vehicle {i}: position index outside the state"));
        }
        self.sensor.validate()?;
        self.schedule.validate()?;
        for r in &self.running {
            r.validate(nq, nu)?;
        }
        for h in &self.terminal {
            h.validate(nq)?;
        }
        Ok(())
    }
}

// ---------------------------------------------------------------------------------------------
// Logistic growth
// ---------------------------------------------------------------------------------------------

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
    fn validate(&self, n: usize) -> Result<()> {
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
    fn step(&self, a: &DMatrix<f64>, f: &DVector<f64>) -> DVector<f64> {
        a * f + f.map(|x| self.gamma * x * (1.0 - x / self.kappa))
    }

    /// Its Jacobian at `f`, `A + gamma diag(1 - 2 f / kappa)`.
    fn jacobian(&self, a: &DMatrix<f64>, f: &DVector<f64>) -> DMatrix<f64> {
        let mut j = a.clone();
        for (i, x) in f.iter().enumerate() {
            j[(i, i)] += self.gamma * (1.0 - 2.0 * x / self.kappa);
        }
        j
    }
}

/// The field transitions `A_k` (into step k, k = 1..F) of a problem.
struct Transitions<'a> {
    a: &'a DMatrix<f64>,
    /// The growth model and its open-loop forecast `fhat_0..fhat_{F-1}`.
    growth: Option<(&'a Growth, Vec<DVector<f64>>)>,
}

impl Transitions<'_> {
    /// `A_k`, the transition from step k - 1 to step k (k >= 1).
    fn get(&self, k: usize) -> std::borrow::Cow<'_, DMatrix<f64>> {
        match &self.growth {
            None => std::borrow::Cow::Borrowed(self.a),
            Some((g, fhat)) => std::borrow::Cow::Owned(g.jacobian(self.a, &fhat[k - 1])),
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Problem and evaluation
// ---------------------------------------------------------------------------------------------

/// A complete DAO problem.
#[derive(Debug, Clone, PartialEq)]
pub struct Problem {
    /// The field.
    pub field: Field,
    /// Horizon K (controls k = 0..K-1, measurements k = 1..K).
    pub horizon: usize,
    /// Forecast time F >= K.
    pub forecast: usize,
    /// The vehicles.
    pub vehicles: Vec<Vehicle>,
    /// Routine sensors.
    pub fixed: Vec<FixedSensor>,
    /// Logistic growth of the field (`None`: the linear field `f+ = A f`).
    pub growth: Option<Growth>,
}

/// Everything one evaluation produces.
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluation {
    /// `J = trace_term + effort`.
    pub cost: f64,
    /// `trace(T P_F)`.
    pub trace_term: f64,
    /// Sum over vehicles of their running costs (control effort and state penalties) and
    /// terminal costs.
    pub effort: f64,
    /// `dJ/du`, `[vehicle][k = 0..K-1][component]`.
    pub gradient: Controls,
    /// Diagonal of `P_F` (forecast variance map).
    pub forecast_variance: Vec<f64>,
    /// Diagonal of `S_0 = dJ/dP0` (sensitivity map).
    pub sensitivity: Vec<f64>,
    /// Vehicle positions `[vehicle][k = 0..=K]`.
    pub positions: Vec<Vec<Point>>,
    /// Vehicle states `[vehicle][k = 0..=K][component]`.
    pub states: Vec<Vec<Vec<f64>>>,
    /// Diagonal of `P+_k`, `[k = 0..=K][cell]` (k = 0 is `P0`).
    pub posterior_variance: Vec<Vec<f64>>,
    /// Diagonal of `S_k = dJ/dP+_k`, `[k = 0..=K][cell]`.
    pub adjoint_diagonal: Vec<Vec<f64>>,
    /// `dJ/dr` per sensor, step and cell, `[sensor][k = 0..=K][cell]`; sensors are the
    /// vehicles in order followed by the fixed sensors; zero where the sensor is inactive (and
    /// at k = 0).
    pub noise_sensitivity: Vec<Vec<Vec<f64>>>,
    /// Position sensitivity `d_k = dJ/dpos` of each vehicle's measurement,
    /// `[vehicle][k = 0..=K]` (zero where inactive and at k = 0).
    pub position_gradient: Vec<Vec<Point>>,
}

/// A sensor active at one step.
struct ActiveSensor<'a> {
    /// Global sensor number (vehicles first, then fixed).
    sensor: usize,
    position: Point,
    model: &'a SensorModel,
}

/// The stacked observation of the sensors active at one step.
struct Stack {
    /// Stacked observation matrix (m x n).
    h: DMatrix<f64>,
    /// Diagonal of the block-diagonal noise covariance (m).
    r: DVector<f64>,
    /// Row offset of each active sensor in the stack.
    offsets: Vec<usize>,
}

/// What the adjoint pass needs of one measurement update.
struct StepTape {
    /// Kalman gain `L_k` (n x m).
    gain: DMatrix<f64>,
    /// Row offset of each active sensor in the stack.
    offsets: Vec<usize>,
}

struct Forward {
    states: Vec<Vec<DVector<f64>>>,
    controls: Vec<Vec<DVector<f64>>>,
    /// The update of step k = 1..=K at index k - 1, `None` without measurements (only when a
    /// tape was requested).
    tape: Vec<Option<StepTape>>,
    posterior_variance: Vec<Vec<f64>>,
    p_forecast: DMatrix<f64>,
    trace_term: f64,
    effort: f64,
}

impl Problem {
    /// A validated problem.
    pub fn new(
        field: Field,
        horizon: usize,
        forecast: usize,
        vehicles: Vec<Vehicle>,
        fixed: Vec<FixedSensor>,
    ) -> Result<Self> {
        let p = Problem { field, horizon, forecast, vehicles, fixed, growth: None };
        p.validate()?;
        Ok(p)
    }

    /// The same problem with a logistically growing field.
    pub fn with_growth(mut self, growth: Growth) -> Result<Self> {
        self.growth = Some(growth);
        self.validate()?;
        Ok(self)
    }

    /// Checks every size and parameter.
    pub fn validate(&self) -> Result<()> {
        self.field.validate()?;
        if self.forecast < self.horizon {
            return param_err(format!("forecast time {} is before the horizon {}", self.forecast, self.horizon));
        }
        for (i, v) in self.vehicles.iter().enumerate() {
            v.validate(i)?;
        }
        for (i, s) in self.fixed.iter().enumerate() {
            if !s.position.iter().all(|x| x.is_finite()) {
                return Err(RefError::NonFinite(format!("fixed sensor {i}: position")));
            }
            s.model.validate()?;
            s.schedule.validate()?;
        }
        if let Some(g) = &self.growth {
            g.validate(self.field.len())?;
        }
        Ok(())
    }

    /// The open-loop forecast `fhat_0..=fhat_F` of the growth model's estimate (`None` without
    /// growth).
    pub fn estimate_forecast(&self) -> Result<Option<Vec<DVector<f64>>>> {
        let Some(g) = &self.growth else { return Ok(None) };
        let mut out = Vec::with_capacity(self.forecast + 1);
        out.push(DVector::from_column_slice(&g.estimate));
        for k in 1..=self.forecast {
            let next = g.step(&self.field.a, &out[k - 1]);
            if !next.iter().all(|x| x.is_finite()) {
                return Err(RefError::NonFinite(format!("growth forecast at step {k}")));
            }
            out.push(next);
        }
        Ok(Some(out))
    }

    fn transitions(&self) -> Result<Transitions<'_>> {
        let growth = match (&self.growth, self.estimate_forecast()?) {
            (Some(g), Some(fhat)) => Some((g, fhat)),
            _ => None,
        };
        Ok(Transitions { a: &self.field.a, growth })
    }

    /// All-zero controls of the right shape.
    pub fn zero_controls(&self) -> Controls {
        self.vehicles.iter().map(|v| vec![vec![0.0; v.dynamics.control_dim()]; self.horizon]).collect()
    }

    /// `J` only (forward pass, no tape).
    pub fn cost(&self, controls: &[Vec<Vec<f64>>]) -> Result<f64> {
        self.validate()?;
        let fw = self.forward(controls, false)?;
        Ok(fw.trace_term + fw.effort)
    }

    /// `J`, its gradient and the diagnostic maps (forward and adjoint pass).
    pub fn evaluate(&self, controls: &[Vec<Vec<f64>>]) -> Result<Evaluation> {
        self.validate()?;
        let fw = self.forward(controls, true)?;
        self.backward(fw)
    }

    fn check_controls(&self, controls: &[Vec<Vec<f64>>]) -> Result<Vec<Vec<DVector<f64>>>> {
        if controls.len() != self.vehicles.len() {
            return size_err(format!("controls for {} vehicles, expected {}", controls.len(), self.vehicles.len()));
        }
        let mut out = Vec::with_capacity(controls.len());
        for (i, (v, c)) in self.vehicles.iter().zip(controls).enumerate() {
            if c.len() != self.horizon {
                return size_err(format!("vehicle {i}: {} control steps, expected {}", c.len(), self.horizon));
            }
            let nu = v.dynamics.control_dim();
            let mut row = Vec::with_capacity(c.len());
            for (k, u) in c.iter().enumerate() {
                if u.len() != nu {
                    return size_err(format!(
                        "vehicle {i} step {k}: control has {} components, expected {nu}",
                        u.len()
                    ));
                }
                if !u.iter().all(|x| x.is_finite()) {
                    return Err(RefError::NonFinite(format!("vehicle {i} step {k}: control")));
                }
                row.push(DVector::from_column_slice(u));
            }
            out.push(row);
        }
        Ok(out)
    }

    fn active_sensors<'a>(&'a self, k: usize, states: &[Vec<DVector<f64>>]) -> Vec<ActiveSensor<'a>> {
        let mut act = Vec::new();
        for (i, v) in self.vehicles.iter().enumerate() {
            if v.schedule.is_active(k) {
                act.push(ActiveSensor { sensor: i, position: v.position(&states[i][k]), model: &v.sensor });
            }
        }
        let nv = self.vehicles.len();
        for (i, s) in self.fixed.iter().enumerate() {
            if s.schedule.is_active(k) {
                act.push(ActiveSensor { sensor: nv + i, position: s.position, model: &s.model });
            }
        }
        act
    }

    /// The stacked `H_k` and `R_k` of the active sensors at step `k`, `None` if none is active.
    /// Every current sensor kind has one measurement row per cell, in cell order.
    fn stack(&self, k: usize, active: &[ActiveSensor<'_>]) -> Result<Option<Stack>> {
        if active.is_empty() {
            return Ok(None);
        }
        let n = self.field.len();
        let blocks: Vec<DMatrix<f64>> = active.iter().map(|s| s.model.observation_matrix(n)).collect();
        let m: usize = blocks.iter().map(|b| b.nrows()).sum();
        let mut h = DMatrix::zeros(m, n);
        let mut r = DVector::zeros(m);
        let mut offsets = Vec::with_capacity(active.len());
        let mut o = 0;
        for (s, b) in active.iter().zip(&blocks) {
            offsets.push(o);
            h.view_mut((o, 0), (b.nrows(), n)).copy_from(b);
            for row in 0..b.nrows() {
                let rv = s.model.noise(s.position, self.field.positions[row]);
                if !(rv.is_finite() && rv > 0.0) {
                    return Err(RefError::NonFinite(format!(
                        "sensor {} noise at step {k} cell {row} is {rv}",
                        s.sensor
                    )));
                }
                r[o + row] = rv;
            }
            o += b.nrows();
        }
        Ok(Some(Stack { h, r, offsets }))
    }

    /// The Kalman update of `p_minus` at step `k`: `(L_k, P+_k)`.
    fn update(&self, k: usize, p_minus: &DMatrix<f64>, st: &Stack) -> Result<(DMatrix<f64>, DMatrix<f64>)> {
        let n = self.field.len();
        let (h, r) = (&st.h, &st.r);
        let hp = h * p_minus; // m x n
        let mut innov = sym(&(&hp * h.transpose()));
        for (i, ri) in r.iter().enumerate() {
            innov[(i, i)] += ri;
        }
        let chol = innov.cholesky().ok_or(RefError::NotPositiveDefinite { step: k })?;
        let gain = chol.solve(&hp).transpose(); // (M^{-1} H P-)^T = P- H^T M^{-1}
        let c = DMatrix::identity(n, n) - &gain * h;
        let mut lr = gain.clone();
        for (col, mut v) in lr.column_iter_mut().enumerate() {
            v *= r[col];
        }
        let p_plus = sym(&(&c * p_minus * c.transpose() + &lr * gain.transpose()));
        Ok((gain, p_plus))
    }

    fn forward(&self, controls: &[Vec<Vec<f64>>], tape: bool) -> Result<Forward> {
        let controls = self.check_controls(controls)?;
        let kk = self.horizon;
        // Vehicle rollout.
        let mut states = Vec::with_capacity(self.vehicles.len());
        let mut effort = 0.0;
        for (v, us) in self.vehicles.iter().zip(&controls) {
            let mut qs = Vec::with_capacity(kk + 1);
            qs.push(v.q0.clone());
            for (k, u) in us.iter().enumerate() {
                effort += v.running_value(&qs[k], u);
                let next = v.dynamics.step(k, &qs[k], u);
                if !next.iter().all(|x| x.is_finite()) {
                    return Err(RefError::NonFinite(format!("vehicle state at step {}", k + 1)));
                }
                qs.push(next);
            }
            effort += v.terminal_value(&qs[kk]);
            states.push(qs);
        }
        // Covariance.
        let f = &self.field;
        let transitions = self.transitions()?;
        let w = sym(&f.w);
        let mut p = sym(&f.p0);
        let mut steps = Vec::new();
        let mut posterior_variance = Vec::with_capacity(kk + 1);
        posterior_variance.push(diag_vec(&p));
        for k in 1..=kk {
            let a = transitions.get(k);
            let pm = sym(&(&*a * &p * a.transpose() + &w));
            check_finite_matrix(&format!("P- at step {k}"), &pm)?;
            let active = self.active_sensors(k, &states);
            let step = match self.stack(k, &active)? {
                Some(st) => {
                    let (gain, p_plus) = self.update(k, &pm, &st)?;
                    p = p_plus;
                    Some(StepTape { gain, offsets: st.offsets })
                }
                None => {
                    p = pm;
                    None
                }
            };
            check_finite_matrix(&format!("P+ at step {k}"), &p)?;
            posterior_variance.push(diag_vec(&p));
            if tape {
                steps.push(step);
            }
        }
        for k in kk + 1..=self.forecast {
            let a = transitions.get(k);
            p = sym(&(&*a * &p * a.transpose() + &w));
        }
        check_finite_matrix("P_F", &p)?;
        let t = sym(&f.t);
        let trace_term = t.component_mul(&p).sum(); // trace(T P) for symmetric P
        if !(trace_term.is_finite() && effort.is_finite()) {
            return Err(RefError::NonFinite("cost".into()));
        }
        Ok(Forward { states, controls, tape: steps, posterior_variance, p_forecast: p, trace_term, effort })
    }

    fn backward(&self, fw: Forward) -> Result<Evaluation> {
        let kk = self.horizon;
        let n = self.field.len();
        let transitions = self.transitions()?;
        let nv = self.vehicles.len();
        let nsens = nv + self.fixed.len();

        // S_F = T, S_{k-1} = A_k^T S_k A_k down to S_K = Phi^T T Phi, Phi = A_F ... A_{K+1}.
        let mut s = sym(&self.field.t);
        for k in (kk + 1..=self.forecast).rev() {
            let a = transitions.get(k);
            s = sym(&(a.transpose() * &s * &*a));
        }
        let mut adjoint_diagonal = vec![Vec::new(); kk + 1];
        adjoint_diagonal[kk] = diag_vec(&s);
        let mut noise_sensitivity = vec![vec![vec![0.0; n]; kk + 1]; nsens];
        for k in (1..=kk).rev() {
            let active = self.active_sensors(k, &fw.states);
            let s_minus = match (&fw.tape[k - 1], self.stack(k, &active)?) {
                (Some(u), Some(st)) => {
                    // dJ/dR = L^T S L: only the diagonal entries are needed.
                    let sl = &s * &u.gain;
                    for (act, &o) in active.iter().zip(&u.offsets) {
                        let dst = &mut noise_sensitivity[act.sensor][k];
                        for (j, d) in dst.iter_mut().enumerate() {
                            *d = u.gain.column(o + j).dot(&sl.column(o + j));
                        }
                    }
                    // dJ/dP- = (I - L H)^T S (I - L H).
                    let c = DMatrix::identity(n, n) - &u.gain * &st.h;
                    c.transpose() * &s * c
                }
                (None, None) => s.clone(),
                _ => return Err(RefError::Size(format!("tape and sensors disagree at step {k}"))),
            };
            let a = transitions.get(k);
            s = sym(&(a.transpose() * s_minus * &*a));
            check_finite_matrix(&format!("adjoint at step {}", k - 1), &s)?;
            adjoint_diagonal[k - 1] = diag_vec(&s);
        }

        // Vehicle adjoint.
        let mut gradient = Vec::with_capacity(nv);
        let mut position_gradient = Vec::with_capacity(nv);
        for (i, v) in self.vehicles.iter().enumerate() {
            let qs = &fw.states[i];
            let us = &fw.controls[i];
            let nq = v.dynamics.state_dim();
            let mut dpos = vec![[0.0; 2]; kk + 1];
            let mut d = vec![DVector::zeros(nq); kk + 1];
            for k in 1..=kk {
                if !v.schedule.is_active(k) {
                    continue;
                }
                let pos = v.position(&qs[k]);
                let mut g = [0.0; 2];
                for (j, &dr) in noise_sensitivity[i][k].iter().enumerate() {
                    let gr = v.sensor.noise_gradient(pos, self.field.positions[j]);
                    g[0] += dr * gr[0];
                    g[1] += dr * gr[1];
                }
                dpos[k] = g;
                d[k][v.position_index[0]] += g[0];
                d[k][v.position_index[1]] += g[1];
            }
            let mut grad = vec![Vec::new(); kk];
            if kk > 0 {
                let mut lambda = &d[kk] + v.terminal_grad(&qs[kk]);
                for k in (0..kk).rev() {
                    let (fk, gk) = v.dynamics.jacobians(k, &qs[k], &us[k]);
                    let gu = gk.tr_mul(&lambda) + v.running_grad_u(&qs[k], &us[k]);
                    if !gu.iter().all(|x| x.is_finite()) {
                        return Err(RefError::NonFinite(format!("gradient of vehicle {i} step {k}")));
                    }
                    grad[k] = gu.iter().copied().collect();
                    if k >= 1 {
                        lambda = &d[k] + v.running_grad_q(&qs[k], &us[k]) + fk.tr_mul(&lambda);
                    }
                }
            }
            gradient.push(grad);
            position_gradient.push(dpos);
        }

        let positions =
            self.vehicles.iter().zip(&fw.states).map(|(v, qs)| qs.iter().map(|q| v.position(q)).collect()).collect();
        let states = fw.states.iter().map(|qs| qs.iter().map(|q| q.iter().copied().collect()).collect()).collect();
        Ok(Evaluation {
            cost: fw.trace_term + fw.effort,
            trace_term: fw.trace_term,
            effort: fw.effort,
            gradient,
            forecast_variance: diag_vec(&fw.p_forecast),
            sensitivity: adjoint_diagonal[0].clone(),
            positions,
            states,
            posterior_variance: fw.posterior_variance,
            adjoint_diagonal,
            noise_sensitivity,
            position_gradient,
        })
    }
}

// ---------------------------------------------------------------------------------------------
// Tests
// ---------------------------------------------------------------------------------------------

#[cfg(test)]
mod tests {
    use super::*;

    /// Small deterministic generator in [-1, 1).
    struct Lcg(u64);
    impl Lcg {
        fn next(&mut self) -> f64 {
            self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        }
    }

    fn random_controls(p: &Problem, scale: f64, seed: u64) -> Controls {
        let mut g = Lcg(seed);
        p.vehicles
            .iter()
            .map(|v| {
                (0..p.horizon).map(|_| (0..v.dynamics.control_dim()).map(|_| scale * g.next()).collect()).collect()
            })
            .collect()
    }

    /// Fourth-order central difference of `f` at `x` along one coordinate.
    fn fd4(f: &mut dyn FnMut(f64) -> f64, h: f64) -> f64 {
        (8.0 * (f(h) - f(-h)) - (f(2.0 * h) - f(-2.0 * h))) / (12.0 * h)
    }

    /// Worst relative error over components at least 1e-4 of the largest; the rest must agree
    /// to 1e-8 of the largest in absolute terms. Returns the worst relative error.
    fn compare(an: &[f64], fd: &[f64]) -> f64 {
        let scale = an.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        assert!(scale > 0.0);
        let mut worst = 0.0f64;
        for (x, y) in an.iter().zip(fd) {
            if x.abs() >= 1e-4 * scale {
                worst = worst.max((x - y).abs() / x.abs());
            } else {
                assert!((x - y).abs() <= 1e-8 * scale, "tiny component {x} vs {y}");
            }
        }
        worst
    }

    fn check_gradient(p: &Problem, controls: &Controls, label: &str) -> f64 {
        let e = p.evaluate(controls).unwrap();
        assert!((e.cost - p.cost(controls).unwrap()).abs() <= 1e-12 * e.cost.abs());
        let mut an = Vec::new();
        let mut fd = Vec::new();
        for i in 0..controls.len() {
            for k in 0..controls[i].len() {
                for c in 0..controls[i][k].len() {
                    let mut f = |d: f64| {
                        let mut u = controls.clone();
                        u[i][k][c] += d;
                        p.cost(&u).unwrap()
                    };
                    fd.push(fd4(&mut f, 1e-3));
                    an.push(e.gradient[i][k][c]);
                }
            }
        }
        let worst = compare(&an, &fd);
        println!("{label}: J = {:.12}, worst relative gradient error {worst:.3e}", e.cost);
        assert!(worst < 1e-6, "{label}: worst relative error {worst}");
        worst
    }

    /// Checks `dJ/dP0_jj` on every `stride`-th cell.
    fn check_p0_sensitivity(p: &Problem, controls: &Controls, stride: usize, label: &str) -> f64 {
        let e = p.evaluate(controls).unwrap();
        let n = p.field.len();
        let cells: Vec<usize> = (0..n).step_by(stride).collect();
        let mut fd = Vec::new();
        for &j in &cells {
            let mut f = |d: f64| {
                let mut q = p.clone();
                q.field.p0[(j, j)] += d;
                q.cost(controls).unwrap()
            };
            fd.push(fd4(&mut f, 1e-3));
        }
        let an: Vec<f64> = cells.iter().map(|&j| e.sensitivity[j]).collect();
        let worst = compare(&an, &fd);
        println!("{label}: worst relative dJ/dP0 error {worst:.3e}");
        assert!(worst < 1e-6, "{label}: worst relative error {worst}");
        worst
    }

    fn diagonal_problem() -> Problem {
        let grid = Grid::new(5, 6, [0.0, 0.0], [1.0, 1.0]).unwrap();
        let n = grid.len();
        let jf = |j: usize| j as f64;
        let a: Vec<f64> = (0..n).map(|j| 1.0 + 0.02 * (0.9 * jf(j)).sin()).collect();
        let w: Vec<f64> = (0..n).map(|j| 0.02 + 0.01 * (0.5 * jf(j)).cos()).collect();
        let p0: Vec<f64> = (0..n).map(|j| 1.0 + 0.6 * (0.7 * jf(j)).sin()).collect();
        let t: Vec<f64> = (0..n).map(|j| 1.0 + 0.5 * (1.3 * jf(j)).cos()).collect();
        let field = Field::diagonal(grid.positions(), &a, &w, &p0, &t).unwrap();
        let cam = SensorModel::camera(0.5, 0.1).unwrap();
        let v1 = Vehicle::point_mass([0.5, 1.0], 1.0, cam.clone()).unwrap();
        let v2 = Vehicle::point_mass([3.5, 4.0], 1.0, SensorModel::camera(1.0, 0.05).unwrap())
            .unwrap()
            .with_control_weight(DMatrix::from_row_slice(2, 2, &[1.0, 0.2, 0.2, 0.5]));
        Problem::new(field, 8, 11, vec![v1, v2], vec![]).unwrap()
    }

    fn advection_problem() -> Problem {
        let grid = Grid::new(5, 4, [0.0, 0.0], [1.0, 1.0]).unwrap();
        let n = grid.len();
        let pos = grid.positions();
        let w = gaussian_covariance(&pos, 0.03, 1.5).unwrap() + DMatrix::identity(n, n) * 0.002;
        let p0 = gaussian_covariance(&pos, 1.0, 1.2).unwrap() + DMatrix::identity(n, n) * 0.3;
        let t = DMatrix::from_fn(n, n, |i, j| {
            if i == j {
                1.0 + 0.3 * (i as f64).sin()
            } else if i.abs_diff(j) == 1 {
                0.1
            } else {
                0.0
            }
        });
        let mut field = Field::advection(&grid, 0.3, w, p0, t).unwrap();
        field.a *= 1.02;
        let v1 = Vehicle::point_mass([0.5, 0.5], 1.0, SensorModel::camera(0.5, 0.1).unwrap()).unwrap();
        let v2 = Vehicle::point_mass([3.0, 2.5], 0.7, SensorModel::camera(0.8, 0.2).unwrap()).unwrap();
        Problem::new(field, 6, 9, vec![v1, v2], vec![]).unwrap()
    }

    fn scheduled_problem() -> Problem {
        let mut p = diagonal_problem();
        p.horizon = 9;
        p.forecast = 10;
        p.vehicles[0].schedule = Schedule::every(3, 1).unwrap(); // 1, 4, 7
        p.vehicles[1].schedule = Schedule::every(3, 2).unwrap(); // 2, 5, 8
        p.vehicles[1].terminal = vec![TerminalCost::Quadratic {
            weight: DMatrix::identity(4, 4) * 0.05,
            target: DVector::from_column_slice(&[2.0, 0.0, 2.0, 0.0]),
        }];
        p.fixed = vec![
            FixedSensor {
                position: [2.0, 2.5],
                model: SensorModel::camera(1.0, 0.5).unwrap(),
                schedule: Schedule::every(4, 0).unwrap(), // 4, 8
            },
            FixedSensor {
                position: [4.0, 0.0],
                model: SensorModel::camera(0.3, 1.0).unwrap(),
                schedule: Schedule::steps([2, 3, 5]),
            },
        ];
        // Step 6 and 9 have no measurement at all.
        p.validate().unwrap();
        p
    }

    #[test]
    fn gradient_diagonal_field() {
        let p = diagonal_problem();
        let u = random_controls(&p, 0.3, 1);
        check_gradient(&p, &u, "diagonal");
        check_p0_sensitivity(&p, &u, 2, "diagonal");
    }

    #[test]
    fn gradient_non_diagonal_field() {
        let p = advection_problem();
        assert!(p.field.a[(1, 0)] != 0.0 && p.field.w[(0, 7)] != 0.0);
        let u = random_controls(&p, 0.3, 2);
        check_gradient(&p, &u, "advection");
        check_p0_sensitivity(&p, &u, 1, "advection");
    }

    #[test]
    fn gradient_schedules_and_fixed_sensors() {
        let p = scheduled_problem();
        let u = random_controls(&p, 0.3, 3);
        let e = p.evaluate(&u).unwrap();
        // No update at steps 6 and 9: P+ = P- there (diagonal field).
        let f = &p.field;
        for k in [6, 9] {
            for j in 0..f.len() {
                let pm = f.a[(j, j)].powi(2) * e.posterior_variance[k - 1][j] + f.w[(j, j)];
                assert!((pm - e.posterior_variance[k][j]).abs() < 1e-12 * pm);
            }
        }
        // Inactive steps carry no sensitivity.
        assert!(e.noise_sensitivity[0][2].iter().all(|&x| x == 0.0));
        assert!(e.noise_sensitivity[2][5].iter().all(|&x| x == 0.0));
        assert!(e.noise_sensitivity[3][5].iter().all(|&x| x > 0.0));
        check_gradient(&p, &u, "schedules+fixed");
        check_p0_sensitivity(&p, &u, 3, "schedules+fixed");
    }

    #[test]
    fn closed_form_without_process_noise() {
        let mut p = diagonal_problem();
        p.horizon = 10;
        p.forecast = 13;
        p.vehicles[1].running = vec![RunningCost::Effort { qu: DMatrix::identity(2, 2) }];
        p.field.w.fill(0.0);
        let u = random_controls(&p, 0.4, 4);
        let e = p.evaluate(&u).unwrap();
        let f = &p.field;
        let (kk, ff) = (p.horizon as i32, p.forecast as i32);
        let mut trace = 0.0;
        for j in 0..f.len() {
            let a = f.a[(j, j)];
            let mut info = a.powi(-2 * kk) / f.p0[(j, j)];
            for k in 1..=p.horizon {
                let rho: f64 = p
                    .vehicles
                    .iter()
                    .enumerate()
                    .map(|(i, v)| {
                        let [x, y] = e.positions[i][k];
                        let z = f.positions[j];
                        let SensorModel::Camera { beta, eps } = v.sensor else { panic!("cameras only") };
                        1.0 / (0.5 * beta * ((x - z[0]).powi(2) + (y - z[1]).powi(2) + eps))
                    })
                    .sum();
                info += a.powi(-2 * (kk - k as i32)) * rho;
            }
            let pk = 1.0 / info;
            assert!((pk - e.posterior_variance[p.horizon][j]).abs() < 1e-12 * pk);
            let pf = a.powi(2 * (ff - kk)) * pk;
            assert!((pf - e.forecast_variance[j]).abs() < 1e-12 * pf);
            trace += f.t[(j, j)] * pf;
        }
        let effort: f64 = u.iter().flatten().map(|v| 0.5 * (v[0] * v[0] + v[1] * v[1])).sum();
        let closed = trace + effort;
        let rel = (closed - e.cost).abs() / closed;
        println!("closed form: J = {closed:.15}, reference {:.15}, rel {rel:.2e}", e.cost);
        assert!(rel < 1e-12);
        assert!((e.effort - effort).abs() < 1e-12 * effort);
    }

    /// The per-cell recursion of dao-math sections 3-4 with a time-varying `a_{k,j}`, written
    /// independently with scalars (and, for a growing field, the scalar logistic forecast
    /// `a_{k,j} = a_j + gamma - 2 gamma fhat_{k-1,j} / kappa`), agrees with the dense matrices on a
    /// diagonal problem: posterior and forecast variances, field adjoint, `dJ/dr` and `dJ/dP0`.
    fn check_per_cell(p: &Problem, u: &Controls) {
        let e = p.evaluate(u).unwrap();
        let f = &p.field;
        let (kk, ff, n) = (p.horizon, p.forecast, f.len());
        for j in 0..n {
            let (a0, w) = (f.a[(j, j)], f.w[(j, j)]);
            // a[k] = transition into step k, k = 1..=F.
            let mut a = vec![a0; ff + 1];
            if let Some(g) = &p.growth {
                let mut fh = g.estimate[j];
                for ak in a.iter_mut().skip(1) {
                    *ak = a0 + g.gamma - 2.0 * g.gamma * fh / g.kappa;
                    fh = a0 * fh + g.gamma * fh * (1.0 - fh / g.kappa);
                }
            }
            let z = f.positions[j];
            let mut pm = vec![0.0; kk + 1];
            let mut pp = vec![f.p0[(j, j)]; kk + 1];
            let mut rho = vec![0.0; kk + 1];
            for k in 1..=kk {
                pm[k] = a[k] * a[k] * pp[k - 1] + w;
                for (i, v) in p.vehicles.iter().enumerate() {
                    if v.schedule.is_active(k) {
                        rho[k] += 1.0 / v.sensor.noise(e.positions[i][k], z);
                    }
                }
                for s in &p.fixed {
                    if s.schedule.is_active(k) {
                        rho[k] += 1.0 / s.model.noise(s.position, z);
                    }
                }
                pp[k] = pm[k] / (1.0 + pm[k] * rho[k]);
                assert!((pp[k] - e.posterior_variance[k][j]).abs() < 1e-12 * pp[k]);
            }
            let mut pf = pp[kk];
            for ak in &a[kk + 1..] {
                pf = ak * ak * pf + w;
            }
            assert!((pf - e.forecast_variance[j]).abs() < 1e-12 * pf, "{pf} vs {}", e.forecast_variance[j]);
            let mut s = f.t[(j, j)];
            for ak in a[kk + 1..].iter().rev() {
                s *= ak * ak;
            }
            for k in (1..=kk).rev() {
                assert!((s - e.adjoint_diagonal[k][j]).abs() < 1e-11 * s.abs());
                // dJ/dr_i = -dJ/drho * d(1/r)/dr... = s p+^2 / r^2 for each active sensor.
                for (i, v) in p.vehicles.iter().enumerate() {
                    if v.schedule.is_active(k) {
                        let r = v.sensor.noise(e.positions[i][k], z);
                        let expect = s * pp[k] * pp[k] / (r * r);
                        let got = e.noise_sensitivity[i][k][j];
                        assert!((expect - got).abs() <= 1e-10 * expect.abs(), "{expect} vs {got}");
                    }
                }
                s = s * a[k] * a[k] / (1.0 + pm[k] * rho[k]).powi(2);
            }
            assert!((s - e.sensitivity[j]).abs() < 1e-11 * s.abs());
        }
    }

    #[test]
    fn diagonal_recursion_agrees() {
        let p = scheduled_problem();
        let u = random_controls(&p, 0.3, 5);
        check_per_cell(&p, &u);
    }

    #[test]
    fn bad_inputs_are_errors() {
        let p = diagonal_problem();
        let u = random_controls(&p, 0.3, 6);
        // Wrong number of vehicles, steps, components, non-finite control.
        assert!(matches!(p.evaluate(&u[..1]), Err(RefError::Size(_))));
        let mut bad = u.clone();
        bad[0].pop();
        assert!(matches!(p.evaluate(&bad), Err(RefError::Size(_))));
        let mut bad = u.clone();
        bad[1][3].push(0.0);
        assert!(matches!(p.cost(&bad), Err(RefError::Size(_))));
        let mut bad = u.clone();
        bad[1][3][0] = f64::NAN;
        assert!(matches!(p.cost(&bad), Err(RefError::NonFinite(_))));
        // Wrong matrix shapes, F < K, bad index, zero period, bad sensor.
        let mut q = p.clone();
        q.field.w = DMatrix::zeros(3, 3);
        assert!(matches!(q.evaluate(&u), Err(RefError::Size(_))));
        let mut q = p.clone();
        q.forecast = 2;
        assert!(matches!(q.evaluate(&u), Err(RefError::Parameter(_))));
        let mut q = p.clone();
        q.vehicles[0].position_index = [0, 7];
        assert!(matches!(q.evaluate(&u), Err(RefError::Size(_))));
        let mut q = p.clone();
        q.vehicles[0].schedule = Schedule::Every { period: 0, offset: 1 };
        assert!(matches!(q.evaluate(&u), Err(RefError::Parameter(_))));
        let mut q = p.clone();
        q.vehicles[1].running = vec![RunningCost::Effort { qu: DMatrix::identity(3, 3) }];
        assert!(matches!(q.evaluate(&u), Err(RefError::Size(_))));
        let mut q = p.clone();
        q.vehicles[0].running.push(RunningCost::KeepIn { min: [1.0, 0.0], max: [0.0, 1.0], weight: 1.0 });
        assert!(matches!(q.evaluate(&u), Err(RefError::Parameter(_))));
        let mut q = p.clone();
        q.vehicles[0].terminal.push(TerminalCost::ReturnTo { point: [0.0, f64::NAN], weight: 1.0 });
        assert!(matches!(q.evaluate(&u), Err(RefError::NonFinite(_))));
        let mut q = p.clone();
        let target = DVector::zeros(3);
        q.vehicles[0].running.push(RunningCost::StateQuadratic { weight: DMatrix::identity(4, 4), target });
        assert!(matches!(q.evaluate(&u), Err(RefError::Size(_))));
        let growth = |kappa: f64, cells: usize| Growth { gamma: 0.1, kappa, estimate: vec![1.0; cells] };
        assert!(matches!(p.clone().with_growth(growth(0.0, 30)), Err(RefError::Parameter(_))));
        assert!(matches!(p.clone().with_growth(growth(1.0, 29)), Err(RefError::Size(_))));
        assert!(SensorModel::camera(-1.0, 0.1).is_err());
        assert!(SensorModel::probe(0.1, 0.0).is_err());
        assert!(SensorModel::probe(-0.1, 1.0).is_err());
        assert!(Dynamics::unicycle(0.0).is_err());
        assert!(Grid::new(0, 3, [0.0, 0.0], [1.0, 1.0]).is_err());
        assert!(Field::diagonal(vec![[0.0, 0.0]], &[1.0, 2.0], &[0.0], &[1.0], &[1.0]).is_err());
        assert!(Dynamics::linear(DMatrix::zeros(2, 3), DMatrix::zeros(2, 1)).is_err());
        // A non-positive-definite innovation: negative P0 large enough to cancel R.
        let mut q = p.clone();
        q.field.p0 = DMatrix::identity(30, 30) * -100.0;
        q.field.w.fill(0.0);
        assert!(q.evaluate(&u).is_err());
    }

    #[test]
    fn noise_gradients_match_differences() {
        let probe = SensorModel::probe(0.02, 3.0).unwrap();
        assert!((probe.noise([1.0, 2.0], [1.0, 2.0]) - 0.02).abs() < 1e-16);
        // d2 = 18 = 2 sigma^2: r = r0 e.
        assert!((probe.noise([0.0, 0.0], [3.0, 3.0]) - 0.02 * 1.0f64.exp()).abs() < 1e-15);
        let models = [SensorModel::camera(0.4, 0.05).unwrap(), probe, SensorModel::probe(0.3, 0.8).unwrap()];
        for m in &models {
            for (pos, z) in [([0.3, -1.2], [1.0, 0.5]), ([2.0, 2.0], [2.0, 2.0]), ([-0.7, 3.1], [1.5, 0.0])] {
                let g = m.noise_gradient(pos, z);
                for (axis, ga) in g.iter().enumerate() {
                    let mut f = |d: f64| {
                        let mut p = pos;
                        p[axis] += d;
                        m.noise(p, z)
                    };
                    let fd = fd4(&mut f, 1e-4);
                    assert!(
                        (fd - ga).abs() <= 1e-8 * (1.0 + ga.abs()),
                        "{m:?} {pos:?} {z:?} axis {axis}: {fd} vs {ga}"
                    );
                }
            }
        }
    }

    fn probe_problem() -> Problem {
        let mut p = diagonal_problem();
        p.vehicles[1].sensor = SensorModel::probe(0.05, 1.5).unwrap();
        p.fixed = vec![FixedSensor {
            position: [2.0, 3.0],
            model: SensorModel::probe(0.2, 1.0).unwrap(),
            schedule: Schedule::every(2, 0).unwrap(),
        }];
        p
    }

    #[test]
    fn gradient_probe() {
        let p = probe_problem();
        let u = random_controls(&p, 0.3, 11);
        check_gradient(&p, &u, "probe");
        check_p0_sensitivity(&p, &u, 2, "probe");
        check_per_cell(&p, &u);
    }

    fn penalty_problem() -> Problem {
        let mut p = diagonal_problem();
        let speed = DMatrix::from_diagonal(&DVector::from_column_slice(&[0.0, 2.0, 0.0, 3.0]));
        let target = DVector::from_column_slice(&[0.0, 0.1, 0.0, -0.1]);
        p.vehicles[0].running.push(RunningCost::StateQuadratic { weight: speed, target });
        p.vehicles[0].running.push(RunningCost::KeepIn { min: [0.15, 0.0], max: [3.0, 1.4], weight: 4.0 });
        p.vehicles[1].running.push(RunningCost::KeepIn { min: [0.0, 0.0], max: [3.35, 5.0], weight: 2.0 });
        p.vehicles[1].terminal.push(TerminalCost::ReturnTo { point: [1.0, 1.5], weight: 0.6 });
        p
    }

    /// Steps k = 1..K-1 at which vehicle `i`'s position is outside `[min, max]`, and the number
    /// of those steps.
    fn steps_outside(e: &Evaluation, i: usize, min: Point, max: Point) -> usize {
        let pos = &e.positions[i];
        let kk = pos.len() - 1;
        (1..kk).filter(|&k| (0..2).any(|a| pos[k][a] < min[a] || pos[k][a] > max[a])).count()
    }

    #[test]
    fn gradient_penalties() {
        let p = penalty_problem();
        let u = random_controls(&p, 0.3, 12);
        let e = p.evaluate(&u).unwrap();
        // Both keep-in penalties are active at some steps and inactive at others.
        let kk = p.horizon;
        for (i, min, max) in [(0, [0.15, 0.0], [3.0, 1.4]), (1, [0.0, 0.0], [3.35, 5.0])] {
            let out = steps_outside(&e, i, min, max);
            println!("vehicle {i}: outside the keep-in rectangle at {out} of {} steps", kk - 1);
            assert!(out > 0 && out < kk - 1, "vehicle {i}: {out}");
        }
        // The penalties' value adds up: effort + speed + keep-in + return-to.
        let plain = {
            let mut q = p.clone();
            q.vehicles[0].running.truncate(1);
            q.vehicles[1].running.truncate(1);
            q.vehicles[1].terminal.clear();
            q.evaluate(&u).unwrap()
        };
        let q_k = &e.states[1][kk];
        let back = 0.3 * ((q_k[0] - 1.0).powi(2) + (q_k[2] - 1.5).powi(2));
        assert!(e.effort > plain.effort + back && (e.trace_term - plain.trace_term).abs() < 1e-14 * e.trace_term);
        check_gradient(&p, &u, "penalties");
    }

    #[test]
    fn unicycle_jacobians_match_differences() {
        let d = Dynamics::unicycle(0.3).unwrap();
        let q = DVector::from_column_slice(&[1.0, -2.0, 0.7, 1.5]);
        let u = DVector::from_column_slice(&[0.4, -0.9]);
        let next = d.step(0, &q, &u);
        let expect =
            [1.0 + 0.3 * 1.5 * 0.7f64.cos(), -2.0 + 0.3 * 1.5 * 0.7f64.sin(), 0.7 - 0.3 * 0.9, 1.5 + 0.3 * 0.4];
        for (a, b) in next.iter().zip(expect) {
            assert!((a - b).abs() < 1e-15);
        }
        let (f, g) = d.jacobians(0, &q, &u);
        for c in 0..4 {
            for r in 0..4 {
                let mut fdf = |h: f64| {
                    let mut x = q.clone();
                    x[c] += h;
                    d.step(0, &x, &u)[r]
                };
                assert!((fd4(&mut fdf, 1e-4) - f[(r, c)]).abs() < 1e-10, "F[{r},{c}]");
            }
        }
        for c in 0..2 {
            for r in 0..4 {
                let mut fdg = |h: f64| {
                    let mut x = u.clone();
                    x[c] += h;
                    d.step(0, &q, &x)[r]
                };
                assert!((fd4(&mut fdg, 1e-4) - g[(r, c)]).abs() < 1e-10, "G[{r},{c}]");
            }
        }
    }

    fn unicycle_problem() -> Problem {
        let mut p = diagonal_problem();
        let cam = SensorModel::camera(0.5, 0.1).unwrap();
        p.vehicles[0] = Vehicle::unicycle([0.5, 1.0], 0.6, 0.5, 0.7, cam)
            .unwrap()
            .with_control_weight(DMatrix::from_row_slice(2, 2, &[0.8, -0.3, -0.3, 1.5]));
        p
    }

    #[test]
    fn gradient_unicycle() {
        let p = unicycle_problem();
        let u = random_controls(&p, 0.3, 13);
        let e = p.evaluate(&u).unwrap();
        // The heading turns, so the Jacobians change along the path.
        let th: Vec<f64> = e.states[0].iter().map(|q| q[2]).collect();
        assert!(th.iter().any(|&t| (t - th[0]).abs() > 0.1));
        check_gradient(&p, &u, "unicycle");
        check_p0_sensitivity(&p, &u, 2, "unicycle");
    }

    fn growth_estimate(n: usize) -> Vec<f64> {
        (0..n).map(|j| 1.2 + 0.9 * (0.8 * j as f64).sin()).collect()
    }

    fn growth_problem() -> Problem {
        let mut p = diagonal_problem();
        p.forecast = 12;
        let n = p.field.len();
        p.with_growth(Growth { gamma: 0.2, kappa: 2.5, estimate: growth_estimate(n) }).unwrap()
    }

    #[test]
    fn logistic_transitions_are_the_jacobians_of_the_map() {
        for p in [
            growth_problem(),
            advection_problem().with_growth(Growth { gamma: 0.15, kappa: 1.5, estimate: growth_estimate(20) }).unwrap(),
        ] {
            let g = p.growth.as_ref().unwrap();
            let fhat = p.estimate_forecast().unwrap().unwrap();
            assert_eq!(fhat.len(), p.forecast + 1);
            let tr = p.transitions().unwrap();
            let n = p.field.len();
            for k in 1..=p.forecast {
                let ak = tr.get(k);
                // Column c of the Jacobian of the map at fhat_{k-1}, by differences.
                for c in 0..n {
                    let col = |h: f64| {
                        let mut f = fhat[k - 1].clone();
                        f[c] += h;
                        g.step(&p.field.a, &f)
                    };
                    let fd = (col(1e-5) - col(-1e-5)) / 2e-5;
                    assert!((fd - ak.column(c)).amax() < 1e-9, "step {k} column {c}");
                }
            }
            // The transition varies with time and across cells.
            let (a1, a5) = (tr.get(1), tr.get(5));
            assert!((a1[(0, 0)] - a5[(0, 0)]).abs() > 1e-3 && (a1[(0, 0)] - a1[(1, 1)]).abs() > 1e-3);
        }
    }

    #[test]
    fn gradient_logistic_growth() {
        let p = growth_problem();
        let u = random_controls(&p, 0.3, 14);
        check_gradient(&p, &u, "growth");
        check_p0_sensitivity(&p, &u, 2, "growth");
        check_per_cell(&p, &u);
        let q = advection_problem().with_growth(Growth { gamma: 0.15, kappa: 1.5, estimate: growth_estimate(20) });
        let q = q.unwrap();
        let u = random_controls(&q, 0.3, 15);
        check_gradient(&q, &u, "growth+advection");
        check_p0_sensitivity(&q, &u, 1, "growth+advection");
    }

    /// Everything at once: point masses and a unicycle, cameras and probes, schedules (one
    /// every 3 steps), fixed sensors, state, keep-in and terminal penalties, full `Qu`, process
    /// noise, `F > K` and a growing field.
    fn mixed_problem() -> Problem {
        let mut p = scheduled_problem();
        p.vehicles[1].sensor = SensorModel::probe(0.08, 1.8).unwrap();
        p.fixed[1].model = SensorModel::probe(0.1, 1.2).unwrap();
        let speed = DMatrix::from_diagonal(&DVector::from_column_slice(&[0.0, 1.5, 0.0, 1.5]));
        p.vehicles[0].running.push(RunningCost::StateQuadratic { weight: speed, target: DVector::zeros(4) });
        let boat = Vehicle::unicycle([4.0, 0.5], 1.9, 0.6, 0.8, SensorModel::camera(0.7, 0.1).unwrap())
            .unwrap()
            .with_schedule(Schedule::every(3, 0).unwrap())
            .with_control_weight(DMatrix::from_row_slice(2, 2, &[1.0, 0.3, 0.3, 0.6]))
            .with_running(RunningCost::KeepIn { min: [0.0, 0.0], max: [3.8, 5.0], weight: 3.0 })
            .with_terminal(TerminalCost::ReturnTo { point: [4.0, 0.0], weight: 0.4 });
        p.vehicles.push(boat);
        p.forecast = 13;
        let n = p.field.len();
        p.with_growth(Growth { gamma: -0.1, kappa: 2.0, estimate: growth_estimate(n) }).unwrap()
    }

    #[test]
    fn gradient_everything_mixed() {
        let p = mixed_problem();
        let u = random_controls(&p, 0.3, 16);
        let e = p.evaluate(&u).unwrap();
        let out = steps_outside(&e, 2, [0.0, 0.0], [3.8, 5.0]);
        assert!(out > 0 && out < p.horizon - 1, "{out}");
        check_gradient(&p, &u, "mixed");
        check_p0_sensitivity(&p, &u, 2, "mixed");
        check_per_cell(&p, &u);
    }

    #[test]
    fn helpers() {
        let g = Grid::new(3, 2, [1.0, -1.0], [0.5, 2.0]).unwrap();
        assert_eq!(g.index(2, 1), Some(5));
        assert_eq!(g.position(5), Some([2.0, 1.0]));
        assert_eq!(g.position(6), None);
        let a = advection_operator(&g, 0.25).unwrap();
        assert_eq!(a[(0, 0)], 0.75);
        assert_eq!(a[(1, 0)], 0.25);
        assert_eq!(a[(3, 2)], 0.0); // no wrap between rows
        let Dynamics::Linear { f, g: gm } = Dynamics::point_mass_drag(1.0).unwrap() else { panic!("linear") };
        let e = (-1.0f64).exp();
        assert!((f[(0, 1)] - (1.0 - e)).abs() < 1e-15 && (f[(3, 3)] - e).abs() < 1e-15);
        assert!((gm[(0, 0)] - e).abs() < 1e-15 && (gm[(3, 1)] - (1.0 - e)).abs() < 1e-15);
        let s = Schedule::every(3, 1).unwrap();
        let on: Vec<usize> = (0..10).filter(|&k| s.is_active(k)).collect();
        assert_eq!(on, vec![1, 4, 7]);
        assert!(!Schedule::Always.is_active(0));
    }

    /// Largest intended size (20 x 20 cells, K = 60, two vehicles): timing only.
    /// `cargo test -p dao-host --release --lib -- --ignored --nocapture timing`
    #[test]
    #[ignore]
    fn timing_20x20() {
        let grid = Grid::new(20, 20, [0.0, 0.0], [1.0, 1.0]).unwrap();
        let n = grid.len();
        let field =
            Field::diagonal(grid.positions(), &vec![1.005; n], &vec![0.0; n], &vec![1.0; n], &vec![1.0; n]).unwrap();
        let cam = SensorModel::camera(0.1, 0.001).unwrap();
        let v1 = Vehicle::point_mass([0.0, 0.0], 1.0, cam.clone()).unwrap();
        let v2 = Vehicle::point_mass([0.0, 0.0], 1.0, cam).unwrap();
        let p = Problem::new(field, 60, 60, vec![v1, v2], vec![]).unwrap();
        let u = random_controls(&p, 0.3, 7);
        let t0 = std::time::Instant::now();
        let e = p.evaluate(&u).unwrap();
        println!("20x20, K = 60: J = {}, {:?}", e.cost, t0.elapsed());
    }
}

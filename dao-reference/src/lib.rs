//! # dao-reference
//!
//! The dense float64 reference of the paper's general matrix equations.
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
//! Time indexing follows `docs/math.md` section 1: `q_0` and `P0 = P+_0` are known at k = 0,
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
//! use dao_reference::*;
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
//!
//! # Layout
//!
//! - `error`: [`RefError`] and the checks every constructor shares.
//! - `model`: the grid, the field (`A`, `W`, `P0`, `T` as full matrices) and its logistic growth.
//! - `sensors`: sensor noise models, measurement schedules, routine sensors.
//! - `vehicles`: dynamics, running and terminal costs, one vehicle.
//! - `evaluation`: a problem, its forward pass, the matrix adjoint and the gradient.
//!
//! This crate depends on std and nalgebra only, never on dao-core: it is the independent
//! computation that dao-core's golden fixtures are made from.

#![deny(missing_docs)]
#![forbid(unsafe_code)]

mod error;
mod evaluation;
mod model;
mod sensors;
#[cfg(test)]
mod tests;
mod vehicles;

pub use error::{RefError, Result};
pub use evaluation::{Evaluation, Problem};
pub use model::{Field, Grid, Growth, advection_operator, gaussian_covariance};
pub use sensors::{FixedSensor, Schedule, SensorModel};
pub use vehicles::{Dynamics, RunningCost, TerminalCost, Vehicle};

/// A point in the plane, `[x, y]`.
pub type Point = [f64; 2];

/// Controls (and control gradients) laid out as `[vehicle][step k = 0..K-1][component]`.
pub type Controls = Vec<Vec<Vec<f64>>>;

//! The exact Kalman filter of a field model, to score any plan (docs/math.md section 7, "The
//! exact scorer"): the target variance at `F` that the vehicles' measurements along their
//! rolled-out paths really leave, with the true prior covariance and the true model step.
//!
//! With no process noise the information form over any exact factor `Z0` of `P0`
//! (`Z0 Z0^T = P0`, for example [`crate::prior::covariance_factor`]) is the Kalman filter
//! exactly, whatever the model: `E_k = A^k Z0`, `C = I + sum_k E_k^T diag(rho_k) E_k` (`r x r`
//! for `r` columns), `pF_j = e_{F,j}^T C^-1 e_{F,j}`. The products run on faer's dense `f64`
//! kernels: each measuring step adds `G^T G` with `G = diag(sqrt(rho_k)) E_k` to the lower
//! triangle of `C`, and the model step is any linear [`Step`] on the `r` columns (the built-in
//! advection-diffusion [`Model`], or a caller's operator). Work: `K n r^2` multiply-adds for `C`, `F` model steps of `n r`, one
//! Cholesky and one solve of `n` right-hand sides; memory: four `n x r` and two `r x r`
//! matrices.

use dao_core::problem::ProblemIn;
use dao_core::storage::{Fleet, Layout, Table};
use faer::linalg::matmul::triangular::{BlockStructure, matmul};
use faer::linalg::solvers::Solve;
use faer::{Accum, Mat, Par, Side};

use crate::advection::Model;
use crate::engine::information;
use crate::error::{Error, Result};

/// What the exact filter says of one plan.
#[derive(Debug, Clone, PartialEq)]
pub struct Score {
    /// `trace(T P_F) = sum_j t_j pF_j` (field units²).
    pub trace: f64,
    /// `pF_j` of every cell, in grid order (field units²).
    pub forecast: Vec<f64>,
    /// Columns `r` of the factor the filter ran on.
    pub columns: usize,
}

/// One step of a linear field model `A`, applied to the columns of a factor.
pub trait Step {
    /// Cells `n` of the field (`A` is `n x n`).
    fn cells(&self) -> usize;
    /// `to = A from` for `from`, `to` of `cells() x columns`, row-major (field units).
    ///
    /// # Errors
    ///
    /// [`Error::Shape`] when the lengths are not `cells() x columns`.
    fn apply(&self, from: &[f64], to: &mut [f64], columns: usize) -> Result<()>;
}

impl Step for Model {
    fn cells(&self) -> usize {
        Model::cells(self)
    }

    fn apply(&self, from: &[f64], to: &mut [f64], columns: usize) -> Result<()> {
        self.step(from, to, columns)
    }
}

/// `c += g^T g` on the lower triangle of `c` (`r x r`), for `g` of `rows x r`, on `par` (the
/// strict upper triangle of `c` is left as it is).
pub(crate) fn add_gram(c: faer::MatMut<'_, f64>, g: faer::MatRef<'_, f64>, par: Par) {
    matmul(
        c,
        BlockStructure::TriangularLower,
        Accum::Add,
        g.transpose(),
        BlockStructure::Rectangular,
        g,
        BlockStructure::Rectangular,
        1.0,
        par,
    );
}

/// Bytes [`score`] holds for `cells` cells and `columns` columns.
pub fn memory_bytes(cells: usize, columns: usize) -> u64 {
    let (n, r) = (cells as u64, columns as u64);
    8 * (4 * n * r + 2 * r * r + 3 * n)
}

/// The exact filter's forecast variance of `problem` (its sensors, target weights `t`, `K` and
/// `F`) with the vehicles at `positions` (a rollout's, `positions.row(i)[k - 1]` at step `k`),
/// the field carried by the model step `model` from the prior whose exact factor is `z0` (`n x columns`,
/// row-major), on `threads` threads.
///
/// # Errors
///
/// [`Error::Shape`] when `z0` or the model does not match the grid; [`Error::NotPositiveDefinite`]
/// if `C` is not (only through non-finite information); the problem's errors reading `t`.
pub fn score<L: Layout>(
    problem: &ProblemIn<'_, f64, Fleet<f64, L>>,
    positions: &impl Table<[f64; 2]>,
    model: &impl Step,
    z0: &[f64],
    columns: usize,
    threads: usize,
) -> Result<Score> {
    let grid = problem.grid();
    let n = grid.cells();
    if model.cells() != n {
        return Err(Error::Shape { what: "model cells vs grid cells", expected: n, got: model.cells() });
    }
    if z0.len() != n * columns {
        return Err(Error::Shape {
            what: "exact factor entries vs cells x columns",
            expected: n * columns,
            got: z0.len(),
        });
    }
    let par = if threads > 1 { Par::rayon(threads) } else { Par::Seq };
    let r = columns;
    let (mut zx, mut zy) = (Vec::with_capacity(n), Vec::with_capacity(n));
    for j in 0..n {
        let z = grid.position(j);
        zx.push(z[0]);
        zy.push(z[1]);
    }
    let mut e = z0.to_vec();
    let mut next = vec![0.0; n * r];
    let mut rho = vec![0.0; n];
    let mut g = Mat::<f64>::zeros(n, r);
    let mut c = Mat::<f64>::zeros(r, r);
    for k in 1..=problem.forecast() {
        model.apply(&e, &mut next, r)?;
        core::mem::swap(&mut e, &mut next);
        if k > problem.steps() || !information::<f64, L>(problem, positions, k, &zx, &zy, &mut rho) {
            continue;
        }
        for (j, (row, p)) in e.chunks_exact(r).zip(&rho).enumerate() {
            let root = p.sqrt();
            for (col, x) in row.iter().enumerate() {
                g[(j, col)] = root * x;
            }
        }
        add_gram(c.as_mut(), g.as_ref(), par);
    }
    for i in 0..r {
        c[(i, i)] += 1.0;
    }
    let llt = c.llt(Side::Lower).map_err(|_| Error::NotPositiveDefinite { pivot: 0 })?;
    let ef_t = Mat::<f64>::from_fn(r, n, |col, j| e[j * r + col]);
    let x = llt.solve(&ef_t);
    let field = problem.field();
    let mut forecast = Vec::with_capacity(n);
    let mut trace = 0.0;
    for j in 0..n {
        let pf: f64 = (0..r).map(|col| ef_t[(col, j)] * x[(col, j)]).sum();
        trace += field.t.at(j, grid.position(j))? * pf;
        forecast.push(pf);
    }
    Ok(Score { trace, forecast, columns: r })
}

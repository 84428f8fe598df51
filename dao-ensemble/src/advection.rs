//! A linear advection-diffusion field model on the grid, and the free forecast of an ensemble
//! factor under it (docs/math.md section 7, "The factor": `E_k = A^k Z0`, optionally inflated).
//!
//! The field is carried by a steady current and spread by diffusion:
//!
//! ```text
//! dc/dt + u dc/dx + v dc/dy = kappa (d2c/dx2 + d2c/dy2)
//! ```
//!
//! discretised on the cell centres (`j = iy * nx + ix`, spacing `hx`, `hy`) with first-order
//! upwind differences for the advection and centred differences for the diffusion, explicit in
//! time. One planning step is split into `s` equal substeps (see [`Model::substeps`]) so that
//! every substep is a convex combination of a cell and its four neighbours: the update is
//! monotone, has no new extrema, and never grows the largest absolute value.
//!
//! The advection is in advective form, each cell using its own velocity for the upwind
//! difference: with a per-cell current that converges or diverges this keeps the maximum
//! principle but not the sum of the field (a flux form would do the reverse).
//!
//! The boundaries are zero-gradient: a neighbour outside the grid takes the value of the edge
//! cell itself. A uniform field therefore stays uniform, diffusion alone conserves the sum of
//! the field, and what the current brings in at an inflow edge is the edge value (not zero).
//!
//! All arithmetic is in `f64` whatever the factor's precision `T`; values are rounded to `T`
//! once per planning step in [`Model::step`] and once per stored step in [`free_forecast`].

use dao_core::Real;

use crate::error::{Error, Result};
use crate::factor::Factor;

/// The largest Courant-type number a substep may have (the rule of [`Model::substeps`]).
pub const MAX_SUBSTEP_CFL: f64 = 0.9;

/// The substeps one planning step needs (before rounding up to at least one) on a grid of
/// `spacing` for the currents `velocities` (length units per step) and diffusivity `kappa`
/// (length² per step): `ceil(max rate / MAX_SUBSTEP_CFL)`, the rate of a cell being
/// `|u|/hx + |v|/hy + 2 kappa (1/hx² + 1/hy²)`; `inf` or NaN for rates that overflow. Callers
/// estimate the forecast's work with it before making a [`Model`].
pub fn substeps_needed(spacing: [f64; 2], velocities: &[[f64; 2]], kappa: f64) -> f64 {
    let [hx, hy] = spacing;
    // Written so that `kappa = 0` on a very fine grid gives 0, not `0 * inf`.
    let diffusion = if kappa > 0.0 { 2.0 * kappa * (1.0 / (hx * hx) + 1.0 / (hy * hy)) } else { 0.0 };
    let mut worst: f64 = 0.0;
    for w in velocities {
        let rate = w[0].abs() / hx + w[1].abs() / hy + diffusion;
        // An infinite rate (a tiny spacing) is caught by the caller's substep limit.
        if rate > worst || rate.is_nan() {
            worst = rate;
        }
    }
    (worst / MAX_SUBSTEP_CFL).ceil()
}

/// The most substeps one planning step may need before [`Model::new`] refuses the model (a
/// current or diffusion this strong relative to the grid is almost surely a unit mistake).
pub const MAX_SUBSTEPS: usize = 1 << 20;

/// A steady current, in grid length units per planning step.
#[derive(Debug, Clone, PartialEq)]
pub enum Current {
    /// The same velocity `[u, v]` in every cell.
    Uniform([f64; 2]),
    /// One velocity `[u, v]` per cell, in the grid's order `j = iy * nx + ix` (`nx * ny`
    /// entries).
    PerCell(Vec<[f64; 2]>),
}

impl Current {
    fn at(&self, j: usize) -> [f64; 2] {
        match self {
            Current::Uniform(w) => *w,
            Current::PerCell(w) => w.get(j).copied().unwrap_or([0.0, 0.0]),
        }
    }
}

/// The advection-diffusion model `A` of one planning step on an `nx x ny` grid.
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    nx: usize,
    ny: usize,
    spacing: [f64; 2],
    current: Current,
    kappa: f64,
    substeps: usize,
}

impl Model {
    /// The model on an `nx x ny` grid of spacing `[hx, hy]` (length units), carried by
    /// `current` (length units per planning step) and diffused with `kappa` (length² per
    /// planning step, `kappa >= 0`).
    ///
    /// # Errors
    ///
    /// [`Error::Shape`] for an empty grid or a per-cell current without `nx * ny` entries;
    /// [`Error::Parameter`] for a spacing that is not finite and positive, a velocity component
    /// that is not finite, a `kappa` that is negative or not finite, or a model that would need
    /// more than [`MAX_SUBSTEPS`] substeps per planning step.
    pub fn new(nx: usize, ny: usize, spacing: [f64; 2], current: Current, kappa: f64) -> Result<Self> {
        let cells =
            nx.checked_mul(ny).ok_or(Error::Shape { what: "grid cells nx * ny", expected: usize::MAX, got: nx })?;
        if cells == 0 {
            return Err(Error::Shape { what: "grid cells nx * ny", expected: 1, got: 0 });
        }
        for (what, h) in [("grid spacing hx", spacing[0]), ("grid spacing hy", spacing[1])] {
            if !(h.is_finite() && h > 0.0) {
                return Err(Error::Parameter { what, value: h });
            }
        }
        if !(kappa.is_finite() && kappa >= 0.0) {
            return Err(Error::Parameter { what: "diffusion kappa (zero allowed)", value: kappa });
        }
        let velocities: &[[f64; 2]] = match &current {
            Current::Uniform(w) => core::slice::from_ref(w),
            Current::PerCell(w) => {
                if w.len() != cells {
                    return Err(Error::Shape {
                        what: "per-cell current entries vs grid cells",
                        expected: cells,
                        got: w.len(),
                    });
                }
                w
            }
        };
        for w in velocities {
            for (what, value) in [("current velocity u (any sign)", w[0]), ("current velocity v (any sign)", w[1])] {
                if !value.is_finite() {
                    return Err(Error::Parameter { what, value });
                }
            }
        }
        let needed = substeps_needed(spacing, velocities, kappa);
        if needed.is_nan() || needed > MAX_SUBSTEPS as f64 {
            return Err(Error::Parameter { what: "substeps per planning step (at most MAX_SUBSTEPS)", value: needed });
        }
        // `needed` is a non-negative integer no larger than MAX_SUBSTEPS here.
        let substeps = (needed as usize).max(1);
        Ok(Self { nx, ny, spacing, current, kappa, substeps })
    }

    /// Cells `n = nx * ny`.
    pub fn cells(&self) -> usize {
        self.nx * self.ny
    }

    /// The number `s` of equal substeps one planning step is split into:
    ///
    /// ```text
    /// s = max(1, ceil( max_j (|u_j| / hx + |v_j| / hy + 2 kappa (1/hx² + 1/hy²)) / 0.9 ))
    /// ```
    ///
    /// so that in every substep (length `1/s` of a planning step) the weights a cell gives its
    /// upwind neighbours and its diffusion neighbours add up to at most 0.9, the cell keeps at
    /// least 0.1 of itself, and the update is a convex combination.
    pub fn substeps(&self) -> usize {
        self.substeps
    }

    /// Advances one planning step: `to = A from`, applied to each of the `members` columns of
    /// the row-major `n x members` matrix `from` (`from[j * members + c]`). Computes in `f64`
    /// (two `n x members` buffers are allocated per call) and rounds to `T` at the end.
    ///
    /// # Errors
    ///
    /// [`Error::Shape`] if `from` or `to` does not hold `cells() * members` entries.
    pub fn step<T: Real>(&self, from: &[T], to: &mut [T], members: usize) -> Result<()> {
        let entries = self.entries(members)?;
        for (what, got) in [("advection input entries", from.len()), ("advection output entries", to.len())] {
            if got != entries {
                return Err(Error::Shape { what, expected: entries, got });
            }
        }
        let mut state: Vec<f64> = from.iter().map(|x| x.as_f64()).collect();
        let mut scratch = vec![0.0; entries];
        self.advance(&mut state, &mut scratch, members);
        for (o, x) in to.iter_mut().zip(&state) {
            *o = T::of_f64(*x);
        }
        Ok(())
    }

    fn entries(&self, members: usize) -> Result<usize> {
        self.cells().checked_mul(members).ok_or(Error::Shape {
            what: "cells x members",
            expected: usize::MAX,
            got: members,
        })
    }

    /// One planning step in place on `state` (`n x m`), `scratch` of the same size.
    fn advance(&self, state: &mut [f64], scratch: &mut [f64], m: usize) {
        for i in 0..self.substeps {
            if i % 2 == 0 {
                self.substep(state, scratch, m);
            } else {
                self.substep(scratch, state, m);
            }
        }
        // After an odd number of substeps the result is in `scratch`.
        if self.substeps % 2 == 1 {
            state.copy_from_slice(scratch);
        }
    }

    /// One substep `to = S from`, both `n x m` row-major.
    fn substep(&self, from: &[f64], to: &mut [f64], m: usize) {
        let (nx, ny) = (self.nx, self.ny);
        let dt = 1.0 / self.substeps as f64;
        let [hx, hy] = self.spacing;
        let (dx, dy) =
            if self.kappa > 0.0 { (self.kappa * dt / (hx * hx), self.kappa * dt / (hy * hy)) } else { (0.0, 0.0) };
        for iy in 0..ny {
            for ix in 0..nx {
                let j = iy * nx + ix;
                let [u, v] = self.current.at(j);
                let (cu, cv) = (u * dt / hx, v * dt / hy);
                // Neighbours, zero-gradient at the edges (the cell itself stands in).
                let west = if ix > 0 { j - 1 } else { j };
                let east = if ix + 1 < nx { j + 1 } else { j };
                let south = if iy > 0 { j - nx } else { j };
                let north = if iy + 1 < ny { j + nx } else { j };
                // Weights: upwind advection (from the side the current comes from) plus
                // centred diffusion; they are non-negative and sum to one with the centre.
                let w_west = dx + cu.max(0.0);
                let w_east = dx + (-cu).max(0.0);
                let w_south = dy + cv.max(0.0);
                let w_north = dy + (-cv).max(0.0);
                let w_centre = 1.0 - (w_west + w_east + w_south + w_north);
                let row = |k: usize| from.get(k * m..(k + 1) * m).unwrap_or(&[]);
                let (c0, cw, ce, cs, cn) = (row(j), row(west), row(east), row(south), row(north));
                let out = to.get_mut(j * m..(j + 1) * m).unwrap_or(&mut []);
                for (c, o) in out.iter_mut().enumerate() {
                    let at = |r: &[f64]| r.get(c).copied().unwrap_or(0.0);
                    *o = w_centre * at(c0) + w_west * at(cw) + w_east * at(ce) + w_south * at(cs) + w_north * at(cn);
                }
            }
        }
    }
}

/// The free forecast of a factor under `model`: `E_k = lambda^k A^k Z0` for `k = 1..=steps`
/// (`K`) and for `k = forecast` (`F >= K`), as a [`Factor`] of `members` columns.
///
/// `z0` is the `n x members` row-major initial factor (`z0[j * members + c]`, for example the
/// anomalies of [`crate::prior::gaussian_prior`]); `inflation` is the multiplicative inflation
/// `lambda >= 1` per planning step. Steps between `K` and `F` are run but not stored, so memory
/// is `(K + 1) * n * members` values of `T` plus two `f64` work buffers of `n * members`.
///
/// # Errors
///
/// [`Error::Shape`] if `z0` does not hold `n * members` entries or `forecast < steps`;
/// [`Error::Parameter`] for an `inflation` that is below one or not finite;
/// [`Error::NonFinite`] (step 0) for a non-finite entry of `z0`, or (later steps) for an
/// inflated forecast that overflows; [`Factor::new`]'s errors (for example
/// [`Error::TooFewMembers`]).
pub fn free_forecast<T: Real>(
    model: &Model,
    z0: &[T],
    members: usize,
    steps: usize,
    forecast: usize,
    inflation: f64,
) -> Result<Factor<T>> {
    let entries = model.entries(members)?;
    if z0.len() != entries {
        return Err(Error::Shape {
            what: "initial factor entries vs cells x members",
            expected: entries,
            got: z0.len(),
        });
    }
    if forecast < steps {
        return Err(Error::Shape { what: "forecast step (at least the steps held)", expected: steps, got: forecast });
    }
    if !(inflation.is_finite() && inflation >= 1.0) {
        return Err(Error::Parameter { what: "inflation lambda (at least 1)", value: inflation });
    }
    if let Some(i) = z0.iter().position(|x| !x.is_finite()) {
        let (cell, member) = i.checked_div(members).map_or((i, 0), |cell| (cell, i % members));
        return Err(Error::NonFinite { step: 0, cell, member });
    }
    let stored = steps.checked_mul(entries).ok_or(Error::Shape {
        what: "stored steps x cells x members",
        expected: usize::MAX,
        got: steps,
    })?;
    let mut held: Vec<T> = Vec::with_capacity(stored);
    let mut state: Vec<f64> = z0.iter().map(|x| x.as_f64()).collect();
    let mut scratch = vec![0.0; entries];
    let mut scale = 1.0;
    for k in 1..=forecast {
        model.advance(&mut state, &mut scratch, members);
        scale *= inflation;
        if k <= steps {
            held.extend(state.iter().map(|x| T::of_f64(scale * x)));
        }
    }
    let last: Vec<T> = state.iter().map(|x| T::of_f64(scale * x)).collect();
    Factor::new(model.cells(), members, forecast, held, last)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A Gaussian blob of width `w` (length units) centred at `[x0, y0]` on a unit-spacing grid.
    fn blob(nx: usize, ny: usize, centre: [f64; 2], w: f64) -> Vec<f64> {
        (0..nx * ny)
            .map(|j| {
                let (x, y) = ((j % nx) as f64, (j / nx) as f64);
                (-((x - centre[0]).powi(2) + (y - centre[1]).powi(2)) / (2.0 * w * w)).exp()
            })
            .collect()
    }

    fn centroid(nx: usize, c: &[f64]) -> [f64; 2] {
        let mass: f64 = c.iter().sum();
        let mx: f64 = c.iter().enumerate().map(|(j, v)| (j % nx) as f64 * v).sum();
        let my: f64 = c.iter().enumerate().map(|(j, v)| (j / nx) as f64 * v).sum();
        [mx / mass, my / mass]
    }

    #[test]
    fn uniform_field_stays_uniform_and_diffusion_conserves_mass() {
        let model = Model::new(7, 5, [0.5, 2.0], Current::Uniform([0.3, -0.2]), 0.4).expect("valid");
        let from = vec![2.5_f64; 35];
        let mut to = vec![0.0; 35];
        model.step(&from, &mut to, 1).expect("sizes");
        for x in &to {
            assert!((x - 2.5).abs() <= 1e-14, "{x}");
        }
        // Pure diffusion with zero-gradient edges moves mass around but keeps the sum.
        let model = Model::new(9, 6, [1.0, 1.5], Current::Uniform([0.0, 0.0]), 0.7).expect("valid");
        let from = blob(9, 6, [1.0, 4.0], 1.2);
        let mut to = vec![0.0; 54];
        model.step(&from, &mut to, 1).expect("sizes");
        let (before, after): (f64, f64) = (from.iter().sum(), to.iter().sum());
        assert!((before - after).abs() <= 1e-12 * before, "{before} vs {after}");
    }

    #[test]
    fn blob_is_carried_downstream_by_the_current() {
        let (nx, ny) = (60, 32);
        let current = [0.6, -0.25];
        let model = Model::new(nx, ny, [1.0, 1.0], Current::Uniform(current), 0.05).expect("valid");
        let mut c = blob(nx, ny, [20.0, 18.0], 1.5);
        let start = centroid(nx, &c);
        let mut next = vec![0.0; c.len()];
        let steps = 12;
        for _ in 0..steps {
            model.step(&c, &mut next, 1).expect("sizes");
            core::mem::swap(&mut c, &mut next);
        }
        let end = centroid(nx, &c);
        // Away from the edges, upwind moves the first moment by exactly the current per step;
        // the blob stays six or more of its (numerically widened) widths from every edge.
        for d in 0..2 {
            let moved = end[d] - start[d];
            let expected = current[d] * steps as f64;
            assert!((moved - expected).abs() <= 1e-3, "axis {d}: moved {moved}, expected {expected}");
        }
    }

    #[test]
    fn no_new_extrema_and_columns_are_independent() {
        let (nx, ny) = (12, 10);
        let current: Vec<[f64; 2]> =
            (0..nx * ny).map(|j| [((j % 7) as f64 - 3.0) * 0.4, ((j % 5) as f64 - 2.0) * 0.7]).collect();
        let model = Model::new(nx, ny, [0.8, 1.1], Current::PerCell(current), 0.3).expect("valid");
        let m = 3;
        // Column 0: a blob; column 1: a rough pattern with both signs; column 2: zero.
        let rough: Vec<f64> = (0..nx * ny).map(|j| ((j * 37 % 11) as f64 - 5.0) / 5.0).collect();
        let b = blob(nx, ny, [4.0, 6.0], 1.0);
        let mut from = vec![0.0; nx * ny * m];
        for j in 0..nx * ny {
            from[j * m] = b[j];
            from[j * m + 1] = rough[j];
        }
        let mut to = vec![0.0; from.len()];
        model.step(&from, &mut to, m).expect("sizes");
        for c in 0..m {
            let col = |v: &[f64]| (0..nx * ny).map(|j| v[j * m + c]).collect::<Vec<_>>();
            let (a, z) = (col(&from), col(&to));
            let (lo, hi) = a.iter().fold((f64::MAX, f64::MIN), |(l, h), x| (l.min(*x), h.max(*x)));
            for x in &z {
                assert!(*x >= lo - 1e-14 && *x <= hi + 1e-14, "column {c}: {x} outside [{lo}, {hi}]");
            }
            // A column stepped alone gives the same numbers.
            let mut alone = vec![0.0; nx * ny];
            model.step(&a, &mut alone, 1).expect("sizes");
            assert_eq!(alone, z, "column {c}");
        }
    }

    #[test]
    fn substep_rule() {
        let cases: [([f64; 2], [f64; 2], f64, usize); 5] = [
            ([0.0, 0.0], [1.0, 1.0], 0.0, 1),
            // 0.5 / 1 + 0.3 / 1 = 0.8 <= 0.9: one substep.
            ([0.5, 0.3], [1.0, 1.0], 0.0, 1),
            // 1.0 / 0.5 + 0 = 2.0, / 0.9 = 2.22: three.
            ([-1.0, 0.0], [0.5, 1.0], 0.0, 3),
            // diffusion only: 2 * 1 * (1 + 1) = 4, / 0.9 = 4.44: five.
            ([0.0, 0.0], [1.0, 1.0], 1.0, 5),
            // 2 / 1 + 3 / 2 + 2 * 0.5 * (1 + 1/4) = 4.75, / 0.9 = 5.28: six.
            ([2.0, -3.0], [1.0, 2.0], 0.5, 6),
        ];
        for (w, h, kappa, s) in cases {
            let model = Model::new(4, 3, h, Current::Uniform(w), kappa).expect("valid");
            assert_eq!(model.substeps(), s, "current {w:?}, spacing {h:?}, kappa {kappa}");
        }
        // A per-cell current takes the worst cell.
        let mut w = vec![[0.1, 0.1]; 12];
        w[7] = [0.0, 4.0];
        let model = Model::new(4, 3, [1.0, 1.0], Current::PerCell(w), 0.0).expect("valid");
        assert_eq!(model.substeps(), 5);
        // Many substeps still give a monotone, mass-conserving diffusion.
        let model = Model::new(6, 6, [1.0, 1.0], Current::Uniform([0.0, 0.0]), 3.0).expect("valid");
        // 2 * 3 * (1 + 1) = 12, / 0.9 = 13.3: fourteen.
        assert_eq!(model.substeps(), 14);
        let from = blob(6, 6, [2.0, 2.0], 0.8);
        let mut to = vec![0.0; 36];
        model.step(&from, &mut to, 1).expect("sizes");
        assert!(to.iter().all(|x| *x >= 0.0 && *x <= 1.0));
        assert!((from.iter().sum::<f64>() - to.iter().sum::<f64>()).abs() <= 1e-12);
    }

    #[test]
    fn bad_inputs_are_errors() {
        let ok = Current::Uniform([0.1, 0.1]);
        assert!(matches!(Model::new(0, 3, [1.0, 1.0], ok.clone(), 0.1), Err(Error::Shape { .. })));
        assert!(matches!(
            Model::new(3, 3, [0.0, 1.0], ok.clone(), 0.1),
            Err(Error::Parameter { what: "grid spacing hx", .. })
        ));
        assert!(matches!(
            Model::new(3, 3, [1.0, f64::NAN], ok.clone(), 0.1),
            Err(Error::Parameter { what: "grid spacing hy", .. })
        ));
        assert!(
            matches!(Model::new(3, 3, [1.0, 1.0], ok.clone(), -0.1), Err(Error::Parameter { value, .. }) if value == -0.1)
        );
        assert!(matches!(Model::new(3, 3, [1.0, 1.0], ok.clone(), f64::INFINITY), Err(Error::Parameter { .. })));
        assert!(matches!(
            Model::new(3, 3, [1.0, 1.0], Current::Uniform([f64::NAN, 0.0]), 0.0),
            Err(Error::Parameter { what: "current velocity u (any sign)", .. })
        ));
        assert_eq!(
            Model::new(3, 3, [1.0, 1.0], Current::PerCell(vec![[0.0, 0.0]; 8]), 0.0),
            Err(Error::Shape { what: "per-cell current entries vs grid cells", expected: 9, got: 8 })
        );
        assert!(matches!(Model::new(3, 3, [1e-300, 1.0], ok.clone(), 0.0), Err(Error::Parameter { .. })));
        assert!(matches!(Model::new(3, 3, [1e-300, 1.0], ok.clone(), 1.0), Err(Error::Parameter { .. })));
        // No current and no diffusion on a tiny grid is the identity, not NaN.
        let still = Model::new(3, 3, [1e-300, 1.0], Current::Uniform([0.0, 0.0]), 0.0).expect("valid");
        let mut to = [0.0_f64; 9];
        still.step(&[1.0_f64; 9], &mut to, 1).expect("sizes");
        assert_eq!(to, [1.0; 9]);

        let model = Model::new(3, 3, [1.0, 1.0], ok, 0.1).expect("valid");
        let mut to = vec![0.0_f64; 18];
        assert!(matches!(model.step(&[0.0_f64; 17], &mut to, 2), Err(Error::Shape { .. })));
        assert!(matches!(model.step(&[0.0_f64; 18], &mut to[..9], 2), Err(Error::Shape { .. })));
        let z0 = vec![0.0_f64; 18];
        assert!(matches!(free_forecast(&model, &z0[..17], 2, 2, 3, 1.0), Err(Error::Shape { .. })));
        assert!(matches!(free_forecast(&model, &z0, 2, 3, 2, 1.0), Err(Error::Shape { .. })));
        assert!(matches!(free_forecast(&model, &z0, 2, 2, 3, 0.99), Err(Error::Parameter { .. })));
        assert!(matches!(free_forecast(&model, &z0, 2, 2, 3, f64::NAN), Err(Error::Parameter { .. })));
        let mut bad = z0.clone();
        bad[2 * 4 + 1] = f64::NAN;
        assert_eq!(free_forecast(&model, &bad, 2, 2, 3, 1.0), Err(Error::NonFinite { step: 0, cell: 4, member: 1 }));
        let one = vec![0.0_f64; 9];
        assert_eq!(free_forecast(&model, &one, 1, 2, 3, 1.0), Err(Error::TooFewMembers { got: 1 }));
    }

    #[test]
    fn free_forecast_repeats_the_step_and_inflates() {
        let (nx, ny, m) = (6, 4, 2);
        let model = Model::new(nx, ny, [1.0, 1.0], Current::Uniform([0.7, 0.2]), 0.2).expect("valid");
        let a = blob(nx, ny, [2.0, 1.0], 1.0);
        let z0: Vec<f64> = (0..nx * ny * m).map(|i| if i % m == 0 { a[i / m] } else { -a[i / m] }).collect();
        let lambda = 1.05;
        let f = free_forecast(&model, &z0, m, 3, 5, lambda).expect("valid");
        assert_eq!(f.shape(), crate::factor::Shape { cells: nx * ny, members: m, steps: 3, forecast: 5 });
        let mut x = z0.clone();
        let mut next = vec![0.0; x.len()];
        for k in 1..=5 {
            model.step(&x, &mut next, m).expect("sizes");
            core::mem::swap(&mut x, &mut next);
            let expected: Vec<f64> = x.iter().map(|v| lambda.powi(k) * v).collect();
            let got = if k <= 3 { f.step(k as usize).expect("held") } else { f.forecast_rows() };
            if k <= 3 || k == 5 {
                for (g, e) in got.iter().zip(&expected) {
                    assert!((g - e).abs() <= 1e-14, "step {k}: {g} vs {e}");
                }
            }
        }
        // The same forecast in f32 agrees to f32 rounding.
        let z32: Vec<f32> = z0.iter().map(|v| *v as f32).collect();
        let f32_factor = free_forecast(&model, &z32, m, 3, 5, lambda).expect("valid");
        for (g, e) in f32_factor.forecast_rows().iter().zip(f.forecast_rows()) {
            assert!((f64::from(*g) - e).abs() <= 1e-6, "{g} vs {e}");
        }
    }
}

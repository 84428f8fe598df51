//! Localisation that follows the flow (docs/math.md section 7, "Localisation"): which cells'
//! measurements may inform the forecast of a target cell, and by how much.
//!
//! A small ensemble correlates cells that are not correlated at all, so a measurement seems to
//! teach something about cells far away. Localisation cuts those correlations with a taper
//! `l(d)` that is 1 at distance 0 and 0 beyond a radius. For targeting the distance that
//! matters is not the one between the measured cell and the target cell: what is measured at
//! step `k` informs the target's forecast at `F` where the target's water *was* at step `k`,
//! upstream. So each target cell `j` carries its back-trajectory `b_j(k)` (the point that the
//! current carries onto `z_j` between `k` and `F`), and a measurement of cell `i` at step `k`
//! counts for `j` with the weight `l(|z_i - b_j(k)|)`.
//!
//! The taper is Gaspari and Cohn's fifth-order piecewise rational function (their equation
//! 4.10), a compactly supported stand-in for a Gaussian whose product with a covariance stays
//! a covariance.

use core::ops::Range;

use dao_core::Real;
use dao_core::grid::Grid;

use crate::advection::Current;
use crate::error::{Error, Result};

/// How measurements are localised: the taper's radius and the current that carries the field.
#[derive(Debug, Clone, PartialEq)]
pub struct Localisation {
    radius: f64,
    current: Current,
}

impl Localisation {
    /// Localisation with the taper reaching zero at `radius` (length units, `> 0`; infinite
    /// means no localisation at all, the weights all exactly 1), along the back-trajectories
    /// of `current` (length units per planning step; a per-cell current in the grid's order).
    ///
    /// # Errors
    ///
    /// [`Error::Parameter`] for a radius that is not positive (or NaN) and for a velocity
    /// component that is not finite.
    pub fn new(radius: f64, current: Current) -> Result<Self> {
        if radius.is_nan() || radius <= 0.0 {
            return Err(Error::Parameter { what: "localisation radius (> 0)", value: radius });
        }
        let velocities: &[[f64; 2]] = match &current {
            Current::Uniform(w) => core::slice::from_ref(w),
            Current::PerCell(w) => w,
        };
        for w in velocities {
            for value in *w {
                if !value.is_finite() {
                    return Err(Error::Parameter { what: "localisation current (finite)", value });
                }
            }
        }
        Ok(Self { radius, current })
    }

    /// The distance at which the taper reaches zero (length units).
    pub fn radius(&self) -> f64 {
        self.radius
    }

    /// The current the back-trajectories follow.
    pub fn current(&self) -> &Current {
        &self.current
    }

    /// The weight `l(d)` of a measurement at distance `d` (length units) from a back-trajectory
    /// point: Gaspari-Cohn with half-width `radius / 2`, so 1 at 0 and 0 from `radius` on.
    pub fn taper(&self, d: f64) -> f64 {
        gaspari_cohn(d, self.radius)
    }

    /// The tapers of the cells `run` (contiguous cells of one grid row, as
    /// [`Geometry::runs_near`] gives them) for the back-trajectory point `b`, into
    /// `out[..run.len()]`: [`Self::taper`] of each cell's distance to `b`, with the row's `y`
    /// offset and `2 / radius` computed once.
    fn tapers(&self, geometry: &Geometry, run: Range<usize>, b: [f64; 2], out: &mut [f64]) {
        if self.radius == f64::INFINITY {
            out[..run.len()].fill(1.0);
            return;
        }
        let (ix0, iy) = (run.start % geometry.nx, run.start / geometry.nx);
        let dy = geometry.origin[1] + iy as f64 * geometry.spacing[1] - b[1];
        let scale = 2.0 / self.radius;
        for (i, o) in out[..run.len()].iter_mut().enumerate() {
            let dx = geometry.origin[0] + (ix0 + i) as f64 * geometry.spacing[0] - b[0];
            *o = gaspari_cohn_of((dx * dx + dy * dy).sqrt() * scale);
        }
    }
}

/// Gaspari and Cohn's taper of distance `d >= 0` with support `radius`: a fifth-order piecewise
/// rational in `z = 2 d / radius`, 1 at `z = 0`, 0 for `z >= 2`; exactly 1 for an infinite
/// radius.
pub fn gaspari_cohn(d: f64, radius: f64) -> f64 {
    if radius == f64::INFINITY {
        return 1.0;
    }
    gaspari_cohn_of(2.0 * d / radius)
}

/// Gaspari-Cohn of the scaled distance `z = 2 d / radius >= 0`. Just inside `z = 2` the outer
/// piece's rounding can fall a few ulps below zero; the taper is clamped at 0 (a weight that
/// the analysis takes the square root of).
#[inline]
fn gaspari_cohn_of(z: f64) -> f64 {
    if z >= 2.0 {
        0.0
    } else if z <= 1.0 {
        let z2 = z * z;
        (((-0.25 * z + 0.5) * z + 0.625) * z - 5.0 / 3.0) * z2 + 1.0
    } else {
        let outer = ((((z / 12.0 - 0.5) * z + 0.625) * z + 5.0 / 3.0) * z - 5.0) * z + 4.0 - 2.0 / (3.0 * z);
        outer.max(0.0)
    }
}

/// The grid's geometry in `f64`, for distances.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Geometry {
    nx: usize,
    ny: usize,
    origin: [f64; 2],
    spacing: [f64; 2],
}

impl Geometry {
    pub(crate) fn of<T: Real>(grid: &Grid<T>) -> Self {
        let (o, h) = (grid.origin(), grid.spacing());
        Self {
            nx: grid.nx(),
            ny: grid.ny(),
            origin: [o[0].as_f64(), o[1].as_f64()],
            spacing: [h[0].as_f64(), h[1].as_f64()],
        }
    }

    /// Position of cell `j`.
    pub(crate) fn position(&self, j: usize) -> [f64; 2] {
        let (ix, iy) = (j % self.nx, j / self.nx);
        [self.origin[0] + ix as f64 * self.spacing[0], self.origin[1] + iy as f64 * self.spacing[1]]
    }

    /// The cell whose centre is nearest to `p`, clamped to the grid.
    fn nearest(&self, p: [f64; 2]) -> usize {
        let index = |c: usize, n: usize| {
            ((p[c] - self.origin[c]) / self.spacing[c]).round().clamp(0.0, (n - 1) as f64) as usize
        };
        index(1, self.ny) * self.nx + index(0, self.nx)
    }

    /// Calls `each` with the runs of cells (contiguous in the grid's order, at most `longest`
    /// long) that cover every cell closer than `radius` to `centre`, row by row.
    fn runs_near(&self, centre: [f64; 2], radius: f64, longest: usize, mut each: impl FnMut(Range<usize>)) {
        let [hx, hy] = self.spacing;
        let last_y = (self.ny - 1) as f64;
        let y0 = ((centre[1] - radius - self.origin[1]) / hy).ceil().max(0.0);
        let y1 = ((centre[1] + radius - self.origin[1]) / hy).floor().min(last_y);
        // `max` and `min` turn a NaN bound into the grid's edge, so the bounds are ordered numbers.
        if y0 > y1 {
            return;
        }
        let last_x = (self.nx - 1) as f64;
        for iy in y0 as usize..=y1 as usize {
            let dy = self.origin[1] + iy as f64 * hy - centre[1];
            let half = (radius * radius - dy * dy).max(0.0).sqrt();
            let x0 = ((centre[0] - half - self.origin[0]) / hx).ceil().max(0.0);
            let x1 = ((centre[0] + half - self.origin[0]) / hx).floor().min(last_x);
            if x0 > x1 {
                continue;
            }
            let (start, end) = (iy * self.nx + x0 as usize, iy * self.nx + x1 as usize + 1);
            let mut at = start;
            while at < end {
                let stop = end.min(at + longest.max(1));
                each(at..stop);
                at = stop;
            }
        }
    }
}

/// The tapers of the analyses of some cells at every step `k = 1..=K`, visited run by run.
///
/// Under a uniform current `u` every cell's back-trajectory point at step `k` is the cell
/// moved by the same `-u (F - k)`, so the taper of cell `z_j + d` for target `z_j` depends on
/// the offset `d` alone: one *stencil* per step (the tapers over the offsets within the radius,
/// made once) serves every target. A per-cell current (or an infinite radius) keeps each
/// target's back-trajectory and computes the tapers of a run as it is visited.
pub(crate) struct Tapers {
    localisation: Localisation,
    geometry: Geometry,
    /// The cells analysed, in the caller's order.
    cells: Vec<usize>,
    steps: usize,
    kind: Kind,
}

/// How [`Tapers`] finds a target's tapers.
enum Kind {
    /// Step `k`'s rows of offsets at `rows[bounds[k - 1]..bounds[k]]`, their tapers in `values`.
    Stencils { bounds: Vec<usize>, rows: Vec<StencilRow>, values: Vec<f64> },
    /// Target `t`'s back-trajectory point at step `k` at `trails[t * K + k - 1]`.
    Trails(Vec<[f64; 2]>),
}

/// One grid row of a stencil: offsets `(dx0 + i, dy)` (in cells) for `i < len`, their tapers at
/// `values[start + i]`.
struct StencilRow {
    dy: isize,
    dx0: isize,
    start: usize,
    len: usize,
}

impl Tapers {
    /// The tapers of the analyses of `cells` over `steps` steps with forecast step `forecast`.
    pub(crate) fn new(
        localisation: &Localisation,
        geometry: Geometry,
        cells: &[usize],
        steps: usize,
        forecast: usize,
    ) -> Self {
        let kind = match localisation.current {
            Current::Uniform(w) if localisation.radius.is_finite() => {
                let (mut bounds, mut rows, mut values) = (vec![0], Vec::new(), Vec::new());
                for k in 1..=steps {
                    let back = (forecast - k) as f64;
                    stencil(localisation, &geometry, [w[0] * back, w[1] * back], &mut rows, &mut values);
                    bounds.push(rows.len());
                }
                Kind::Stencils { bounds, rows, values }
            }
            _ => {
                let mut trails = vec![[0.0; 2]; cells.len() * steps];
                for (&j, trail) in cells.iter().zip(trails.chunks_exact_mut(steps.max(1))) {
                    back_trajectory(localisation, &geometry, geometry.position(j), steps, forecast, trail);
                }
                Kind::Trails(trails)
            }
        };
        Self { localisation: localisation.clone(), geometry, cells: cells.to_vec(), steps, kind }
    }

    /// The `t`-th cell analysed.
    pub(crate) fn cell(&self, t: usize) -> usize {
        self.cells[t]
    }

    /// Bytes held.
    pub(crate) fn bytes(&self) -> usize {
        let kind = match &self.kind {
            Kind::Stencils { bounds, rows, values } => {
                8 * bounds.len() + core::mem::size_of::<StencilRow>() * rows.len() + 8 * values.len()
            }
            Kind::Trails(trails) => 16 * trails.len(),
        };
        8 * self.cells.len() + kind
    }

    /// Calls `each(run, tapers)` for the runs of cells (contiguous in the grid's order, at most
    /// `longest` long) within the radius of the back-trajectory point of the `t`-th cell at step
    /// `k`, with their tapers (`tapers.len() == run.len()`), row by row.
    pub(crate) fn each_run(&self, t: usize, k: usize, longest: usize, mut each: impl FnMut(Range<usize>, &[f64])) {
        let longest = longest.max(1);
        match &self.kind {
            Kind::Stencils { bounds, rows, values } => {
                let Some(&j) = self.cells.get(t) else { return };
                let Geometry { nx, ny, .. } = self.geometry;
                let (jx, jy) = ((j % nx) as isize, (j / nx) as isize);
                for row in &rows[bounds[k - 1]..bounds[k]] {
                    let iy = jy + row.dy;
                    let first = jx + row.dx0;
                    let (a, b) = (first.max(0), (first + row.len as isize).min(nx as isize));
                    if iy < 0 || iy >= ny as isize || a >= b {
                        continue;
                    }
                    let (base, skip) = (iy as usize * nx, row.start + (a - first) as usize);
                    let (mut at, end) = (a as usize, b as usize);
                    while at < end {
                        let stop = end.min(at + longest);
                        let from = skip + (at - a as usize);
                        each(base + at..base + stop, &values[from..from + stop - at]);
                        at = stop;
                    }
                }
            }
            Kind::Trails(trails) => {
                let b = trails[t * self.steps + k - 1];
                let mut out = vec![0.0; longest];
                self.geometry.runs_near(b, self.localisation.radius, longest, |run| {
                    self.localisation.tapers(&self.geometry, run.clone(), b, &mut out);
                    each(run.clone(), &out[..run.len()]);
                });
            }
        }
    }
}

/// Appends the stencil of the back-trajectory offset `o` (a target's point is the target moved
/// by `-o`) to `rows` and `values`: the offsets `d` (in cells, at most the grid's extent) with
/// `|d h + o|` below the radius, row by row, and their tapers.
fn stencil(
    localisation: &Localisation,
    geometry: &Geometry,
    o: [f64; 2],
    rows: &mut Vec<StencilRow>,
    values: &mut Vec<f64>,
) {
    let ([hx, hy], radius) = (geometry.spacing, localisation.radius);
    let scale = 2.0 / radius;
    // Offsets `d` in cells within `[-(n - 1), n - 1]`: no other offset lands on the grid.
    let span = |n: usize| n as f64 - 1.0;
    let (cx, cy) = (-o[0], -o[1]);
    let y0 = ((cy - radius) / hy).ceil().max(-span(geometry.ny));
    let y1 = ((cy + radius) / hy).floor().min(span(geometry.ny));
    if y0 > y1 {
        return;
    }
    for dy in y0 as isize..=y1 as isize {
        let ddy = dy as f64 * hy - cy;
        let half = (radius * radius - ddy * ddy).max(0.0).sqrt();
        let x0 = ((cx - half) / hx).ceil().max(-span(geometry.nx));
        let x1 = ((cx + half) / hx).floor().min(span(geometry.nx));
        if x0 > x1 {
            continue;
        }
        let (dx0, dx1) = (x0 as isize, x1 as isize);
        let start = values.len();
        for dx in dx0..=dx1 {
            let ddx = dx as f64 * hx - cx;
            values.push(gaspari_cohn_of((ddx * ddx + ddy * ddy).sqrt() * scale));
        }
        rows.push(StencilRow { dy, dx0, start, len: (dx1 - dx0 + 1) as usize });
    }
}

/// Fills `out[k - 1]` with the point carried onto `z` between step `k` and step `forecast`, for
/// `k = 1..=out.len()`. A uniform current gives `z - u (F - k)` exactly; a per-cell current is
/// followed backwards in substeps of at most half a cell, each with the velocity of the cell
/// nearest to the point (explicit Euler; the taper's radius is what absorbs its error and the
/// spreading by diffusion, which a trajectory does not follow).
fn back_trajectory(
    localisation: &Localisation,
    geometry: &Geometry,
    z: [f64; 2],
    steps: usize,
    forecast: usize,
    out: &mut [[f64; 2]],
) {
    match &localisation.current {
        Current::Uniform(w) => {
            for (k, b) in (1..=steps).zip(out.iter_mut()) {
                let back = (forecast - k) as f64;
                *b = [z[0] - w[0] * back, z[1] - w[1] * back];
            }
        }
        Current::PerCell(w) => {
            let h = geometry.spacing[0].min(geometry.spacing[1]);
            let fastest = w.iter().map(|v| v[0].hypot(v[1])).fold(0.0, f64::max);
            let substeps = ((2.0 * fastest / h).ceil() as usize).clamp(1, 64);
            let dt = 1.0 / substeps as f64;
            let mut p = z;
            for step in (1..=forecast).rev() {
                if step <= steps {
                    out[step - 1] = p;
                }
                if step == 1 {
                    break;
                }
                for _ in 0..substeps {
                    let v = w.get(geometry.nearest(p)).copied().unwrap_or([0.0; 2]);
                    p = [p[0] - v[0] * dt, p[1] - v[1] * dt];
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_taper_is_gaspari_and_cohns() {
        // Closed-form values of the fifth-order function at z = 0, 1 and 2 (half-width c = 1):
        // 1, 1 - 5/3 + 5/8 + 1/2 - 1/4 = 5/24, and 0; continuous at z = 1 from both sides.
        assert_eq!(gaspari_cohn(0.0, 2.0), 1.0);
        assert!((gaspari_cohn(1.0, 2.0) - 5.0 / 24.0).abs() < 1e-15);
        let above = gaspari_cohn(1.0 + 1e-9, 2.0);
        assert!((above - 5.0 / 24.0).abs() < 1e-8, "{above}");
        assert_eq!(gaspari_cohn(2.0, 2.0), 0.0);
        assert!(gaspari_cohn(2.0 - 1e-6, 2.0) < 1e-15);
        assert_eq!(gaspari_cohn(1e300, f64::INFINITY), 1.0);
        let mut last = 1.0;
        for i in 1..200 {
            let l = gaspari_cohn(i as f64 * 0.01, 2.0);
            assert!(l <= last && l >= 0.0, "not decreasing at {i}");
            last = l;
        }
        // Just inside the support the outer piece rounds to a few ulps either side of zero;
        // the taper never goes below it (a cell 18 spacings of 100/60 from a trajectory point
        // is at 30 to rounding: the 61 x 61 targeting preset's radius).
        for i in 1..100_000 {
            let d = 30.0 - i as f64 * 1e-15 * 30.0;
            assert!(gaspari_cohn(d, 30.0) >= 0.0, "negative at {d}");
        }
        let geometry = Geometry { nx: 61, ny: 61, origin: [0.0, 0.0], spacing: [100.0 / 60.0; 2] };
        let localisation = Localisation::new(30.0, Current::Uniform([0.0; 2])).unwrap();
        let mut out = [0.0; 61];
        for iy in 0..61 {
            for b in [[50.0, 50.0], [0.0, 30.0], [100.0 / 60.0 * 7.0, 100.0 / 60.0 * 11.0]] {
                localisation.tapers(&geometry, iy * 61..(iy + 1) * 61, b, &mut out);
                assert!(out.iter().all(|l| (0.0..=1.0).contains(l)), "{out:?}");
            }
        }
    }

    #[test]
    fn runs_cover_exactly_the_disc() {
        let g = Geometry { nx: 13, ny: 9, origin: [0.5, -1.0], spacing: [1.0, 0.5] };
        for (centre, radius) in [([6.0, 1.0], 2.3), ([-1.0, 0.2], 3.1), ([40.0, 1.0], 2.0), ([3.0, 2.0], f64::INFINITY)]
        {
            let mut seen = [false; 13 * 9];
            g.runs_near(centre, radius, 4, |r| {
                assert!(r.len() <= 4);
                r.for_each(|j| seen[j] = true);
            });
            for (j, &s) in seen.iter().enumerate() {
                let z = g.position(j);
                let inside = (z[0] - centre[0]).hypot(z[1] - centre[1]) < radius;
                // Cells on the circle itself (taper 0) may be either side.
                let on = ((z[0] - centre[0]).hypot(z[1] - centre[1]) - radius).abs() < 1e-12;
                assert!(on || s == inside, "cell {j} at {z:?}: seen {s}, inside {inside}");
            }
        }
    }

    #[test]
    fn a_stencil_gives_each_targets_own_runs_and_tapers() {
        // A uniform current through the stencils against the same current per cell through
        // each target's back-trajectory: the same runs, the same tapers to rounding, for
        // targets in the middle, at the edges and corners, with trajectories leaving the grid.
        let g = Geometry { nx: 17, ny: 11, origin: [1.0, -2.0], spacing: [1.5, 1.0] };
        let (steps, forecast, w) = (6, 15, [0.7, -0.3]);
        let cells: Vec<usize> = (0..17 * 11).collect();
        let uniform = Localisation::new(4.1, Current::Uniform(w)).unwrap();
        let per_cell = Localisation::new(4.1, Current::PerCell(vec![w; 17 * 11])).unwrap();
        let (a, b) =
            (Tapers::new(&uniform, g, &cells, steps, forecast), Tapers::new(&per_cell, g, &cells, steps, forecast));
        assert!(matches!(a.kind, Kind::Stencils { .. }) && matches!(b.kind, Kind::Trails(_)));
        let visit = |tapers: &Tapers, t: usize, k: usize| {
            let mut seen = Vec::new();
            tapers.each_run(t, k, 4, |run, l| {
                assert_eq!(run.len(), l.len());
                seen.extend(run.zip(l.iter().copied()));
            });
            seen
        };
        let mut visited = 0;
        for t in 0..cells.len() {
            for k in 1..=steps {
                let (x, y) = (visit(&a, t, k), visit(&b, t, k));
                // Cells on the circle itself (taper 0) may be visited by one road only.
                let kept = |v: Vec<(usize, f64)>| v.into_iter().filter(|p| p.1 > 1e-12).collect::<Vec<_>>();
                let (x, y) = (kept(x), kept(y));
                assert_eq!(x.len(), y.len(), "target {t}, step {k}");
                for (p, q) in x.iter().zip(&y) {
                    assert!(p.0 == q.0 && (p.1 - q.1).abs() < 1e-13, "target {t}, step {k}: {p:?} vs {q:?}");
                }
                visited += x.len();
            }
        }
        assert!(visited > 1000, "{visited}");
    }

    #[test]
    fn a_uniform_current_is_followed_back_exactly_and_a_per_cell_one_closely() {
        let g = Geometry { nx: 30, ny: 10, origin: [0.0, 0.0], spacing: [1.0, 1.0] };
        let uniform = Localisation::new(3.0, Current::Uniform([0.25, -0.1])).unwrap();
        let cells = Current::PerCell(vec![[0.25, -0.1]; 300]);
        let per_cell = Localisation::new(3.0, cells).unwrap();
        let (mut a, mut b) = (vec![[0.0; 2]; 12], vec![[0.0; 2]; 12]);
        back_trajectory(&uniform, &g, [20.0, 5.0], 12, 30, &mut a);
        back_trajectory(&per_cell, &g, [20.0, 5.0], 12, 30, &mut b);
        assert_eq!(a[0], [20.0 - 0.25 * 29.0, 5.0 + 0.1 * 29.0]);
        assert_eq!(a[11], [20.0 - 0.25 * 18.0, 5.0 + 0.1 * 18.0]);
        for (x, y) in a.iter().zip(&b) {
            assert!((x[0] - y[0]).abs() < 1e-12 && (x[1] - y[1]).abs() < 1e-12, "{x:?} vs {y:?}");
        }
        assert!(Localisation::new(0.0, Current::Uniform([0.0; 2])).is_err());
        assert!(Localisation::new(f64::NAN, Current::Uniform([0.0; 2])).is_err());
        assert!(Localisation::new(1.0, Current::Uniform([f64::INFINITY, 0.0])).is_err());
    }
}

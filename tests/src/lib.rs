//! Shared helpers of dao's whole-scenario tests (the tests live in `tests/tests/`): a small
//! deterministic random generator and random problems with non-uniform per-cell fields, built
//! in either precision from the same `f64` description.

use dao_core::controls::Controls;
use dao_core::dynamics::{Control, Dynamics, Linear, State};
use dao_core::field::{CellValue, Field};
use dao_core::grid::Grid;
use dao_core::problem::Problem;
use dao_core::sensor::Sensor;
use dao_core::vehicle::Vehicle;
use dao_core::workspace::{Cost, Workspace};
use dao_core::{Real, Result};

/// Vehicle capacity of the test problems.
pub const NV: usize = 4;
/// Step capacity of the test problems.
pub const NK: usize = 64;

/// Test controls.
pub type TestControls<T> = Controls<T, NV, NK>;

/// One `(x, y)` pair per vehicle and step, in `f64`.
pub type PerStep = Vec<Vec<[f64; 2]>>;

/// xorshift64* generator: deterministic, good enough for test inputs.
#[derive(Debug, Clone)]
pub struct Rng(u64);

impl Rng {
    /// A generator from a non-zero seed.
    pub fn new(seed: u64) -> Self {
        Self(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }

    /// Uniform in `[0, 1)`.
    pub fn unit(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let x = self.0.wrapping_mul(0x2545_F491_4F6C_DD1D);
        (x >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in `[lo, hi)`.
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
}

/// An interval for the mean `X / N` of a chi-square variable `X` with `N` degrees of freedom
/// that holds with probability at least `1 - 2 tail`: Chernoff's bounds
/// `P(X >= (1 + d) N) <= ((1 + d) e^-d)^(N/2)` and `P(X <= (1 - d) N) <= ((1 - d) e^d)^(N/2)`,
/// each set to `tail` and solved for `d` by bisection.
pub fn chi_square_mean_interval(n: f64, tail: f64) -> (f64, f64) {
    let target = (1.0 / tail).ln() * 2.0 / n;
    let solve = |rate: &dyn Fn(f64) -> f64, hi: f64| {
        let (mut lo, mut hi) = (0.0, hi);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if rate(mid) < target { lo = mid } else { hi = mid }
        }
        hi
    };
    let up = solve(&|d| d - (1.0 + d).ln(), 1.0);
    let down = solve(&|d| -d - (1.0 - d).ln(), 1.0 - 1e-12);
    (1.0 - down, 1.0 + up)
}

/// A vehicle of a random case: point mass with drag.
#[derive(Debug, Clone)]
pub struct CaseVehicle {
    /// Time step of the zero-order hold.
    pub dt: f64,
    /// `(x, xdot, y, ydot)` at step 0.
    pub initial: [f64; 4],
    /// Camera `beta`.
    pub beta: f64,
    /// Camera `eps`.
    pub eps: f64,
    /// `Qu = qu * I`.
    pub qu: f64,
}

/// A problem description in `f64`, buildable in any precision.
#[derive(Debug, Clone)]
pub struct Case {
    /// Cells along x.
    pub nx: usize,
    /// Cells along y.
    pub ny: usize,
    /// Grid origin.
    pub origin: [f64; 2],
    /// Grid spacing.
    pub spacing: [f64; 2],
    /// Per-cell `a`.
    pub a: Vec<f64>,
    /// Per-cell `w`.
    pub w: Vec<f64>,
    /// Per-cell `p0`.
    pub p0: Vec<f64>,
    /// Per-cell `t`.
    pub t: Vec<f64>,
    /// `K`.
    pub steps: usize,
    /// `F`.
    pub forecast: usize,
    /// The fleet.
    pub vehicles: Vec<CaseVehicle>,
    /// Controls `[vehicle][step] = (ux, uy)`.
    pub controls: Vec<Vec<[f64; 2]>>,
}

/// Per-cell arrays of a case converted to `T`, lent to the problem.
#[derive(Debug, Clone)]
pub struct CellArrays<T> {
    a: Vec<T>,
    w: Vec<T>,
    p0: Vec<T>,
    t: Vec<T>,
}

impl Case {
    /// A random case on a `nx x ny` grid with `vehicles` vehicles, `steps = K` and
    /// `forecast = F`: non-uniform `a` (around 1), `w > 0`, `p0 > 0` and `t >= 0`, vehicles
    /// starting inside the domain, moderate random controls.
    pub fn random(seed: u64, nx: usize, ny: usize, vehicles: usize, steps: usize, forecast: usize) -> Self {
        let mut r = Rng::new(seed);
        let n = nx * ny;
        let spacing = [r.range(0.8, 1.5), r.range(0.8, 1.5)];
        let origin = [r.range(-1.0, 1.0), r.range(-1.0, 1.0)];
        let a = (0..n).map(|_| r.range(0.97, 1.03)).collect();
        let w = (0..n).map(|_| r.range(0.0, 0.05)).collect();
        let p0 = (0..n).map(|_| r.range(0.2, 3.0)).collect();
        let t = (0..n).map(|_| if r.unit() < 0.2 { 0.0 } else { r.range(0.1, 2.0) }).collect();
        let width = [spacing[0] * (nx - 1) as f64, spacing[1] * (ny - 1) as f64];
        let vehicles: Vec<CaseVehicle> = (0..vehicles)
            .map(|_| CaseVehicle {
                dt: r.range(0.5, 1.0),
                initial: [
                    origin[0] + r.range(0.2, 0.8) * width[0],
                    r.range(-0.3, 0.3),
                    origin[1] + r.range(0.2, 0.8) * width[1],
                    r.range(-0.3, 0.3),
                ],
                beta: r.range(0.2, 2.0),
                eps: r.range(0.01, 0.5),
                qu: r.range(0.5, 2.0),
            })
            .collect();
        let controls =
            vehicles.iter().map(|_| (0..steps).map(|_| [r.range(-0.5, 0.5), r.range(-0.5, 0.5)]).collect()).collect();
        Self { nx, ny, origin, spacing, a, w, p0, t, steps, forecast, vehicles, controls }
    }

    /// The per-cell arrays in precision `T`.
    pub fn arrays<T: Real>(&self) -> CellArrays<T> {
        let conv = |v: &[f64]| v.iter().map(|x| T::of_f64(*x)).collect();
        CellArrays { a: conv(&self.a), w: conv(&self.w), p0: conv(&self.p0), t: conv(&self.t) }
    }

    /// The problem in precision `T`, borrowing `arrays` (from [`Case::arrays`]).
    pub fn problem<'a, T: Real>(&self, arrays: &'a CellArrays<T>) -> Result<Problem<'a, T, NV>> {
        let c = |x: f64| T::of_f64(x);
        let grid = Grid::new(self.nx, self.ny, self.origin.map(c), self.spacing.map(c))?;
        let field = Field {
            a: CellValue::Explicit(&arrays.a),
            w: CellValue::Explicit(&arrays.w),
            p0: CellValue::Explicit(&arrays.p0),
            t: CellValue::Explicit(&arrays.t),
        };
        let mut fleet = heapless::Vec::new();
        for v in &self.vehicles {
            let dynamics = Dynamics::Linear(Linear::point_mass_with_drag(c(v.dt))?);
            let initial = State::new(c(v.initial[0]), c(v.initial[1]), c(v.initial[2]), c(v.initial[3]));
            let vehicle = Vehicle::new(dynamics, Sensor::camera(c(v.beta), c(v.eps)), initial, c(v.qu));
            fleet.push(vehicle).map_err(|_| dao_core::Error::Capacity {
                what: "vehicles",
                got: self.vehicles.len(),
                max: NV,
            })?;
        }
        Problem::new(grid, field, self.steps, self.forecast, fleet)
    }

    /// The case's controls in precision `T`.
    pub fn controls<T: Real>(&self) -> Result<TestControls<T>> {
        controls_from(&self.controls)
    }
}

/// Controls in precision `T` from `[vehicle][step] = (ux, uy)`.
pub fn controls_from<T: Real>(u: &[Vec<[f64; 2]>]) -> Result<TestControls<T>> {
    let steps = u.first().map_or(0, Vec::len);
    let mut out = TestControls::zeros(u.len(), steps)?;
    for (i, row) in u.iter().enumerate() {
        for (k, e) in row.iter().enumerate() {
            out.set(i, k, Control::new(T::of_f64(e[0]), T::of_f64(e[1])))?;
        }
    }
    Ok(out)
}

/// `J` and `dJ/du` as `f64`, `[vehicle][step][component]`, with `B` lanes.
pub fn cost_and_gradient<T: Real, const B: usize>(
    problem: &Problem<'_, T, NV>,
    controls: &TestControls<T>,
) -> Result<(Cost<f64>, PerStep)> {
    let mut ws = Box::new(Workspace::<T, NV, NK, B>::new());
    let mut grad = TestControls::<T>::empty();
    let c = ws.gradient(problem, controls, &mut grad, Default::default())?;
    let g = (0..grad.vehicles())
        .map(|i| grad.vehicle(i).iter().map(|e| [e[0].as_f64(), e[1].as_f64()]).collect())
        .collect();
    Ok((Cost { total: c.total.as_f64(), trace: c.trace.as_f64(), effort: c.effort.as_f64() }, g))
}

/// `J` alone in `f64` arithmetic at controls `u`.
pub fn cost_at(case: &Case, arrays: &CellArrays<f64>, u: &[Vec<[f64; 2]>]) -> Result<f64> {
    let problem = case.problem(arrays)?;
    let mut ws = Box::new(Workspace::<f64, NV, NK, 4>::new());
    Ok(ws.evaluate(&problem, &controls_from(u)?, Default::default())?.total)
}

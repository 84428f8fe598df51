//! The value of modelling the advection, measured with the exact Kalman filter.
//!
//! A 21 x 21 grid (spacing 1); the field is carried along +x at half a cell per step (upwind,
//! dao-reference's advection operator, no diffusion, no process noise); a smooth prior
//! (squared-exponential covariance, variance 1, length 2, nugget 1e-3); the target region is a
//! box of 5 x 5 cells near the downstream edge; K = 16 planned steps and the forecast at F = 22,
//! so the water that fills the target at F is 11 cells upstream of it at step 0.
//! Two point-mass vehicles with short-range probes (r0 = 0.05, sigma = 1.5 cells) start at rest
//! at (10, 3) and (10, 17), out of the stream that will fill the target.
//!
//! Five plans are made and all five are scored by the exact filter with the true model
//! ([`dao_ensemble::exact::score`] over `Z0 = chol(P0)` and the advection operator; on grids up
//! to 25 x 25 also by `dao-reference`'s dense Joseph-form filter, as a check):
//! - the initial plan (no control: the vehicles stay put);
//! - the diagonal model's plan: dao-core's planner on the model that ignores the current
//!   (`a = 1`, `p0 = diag(P0)`), with the same targets;
//! - the ensemble engine's plan: dao-core's planner over a 32-member ensemble of the prior run
//!   forward by the true model (`E_k = A^k Z0`);
//! - the same 32 members localised along the current (radius 6 correlation lengths, the
//!   scenario format's default rule, docs/math.md section 7);
//! - the same engine over the exact factor (`m = n`, `Z0 = chol(P0)`), which is the exact
//!   filter's own plan (docs/math.md section 7): the best that modelling can do here.
//!
//! Run with `cargo run --release -p dao-ensemble --example value_of_the_model [G [MINUTES]]`:
//! `G` points per side (default 21, the geometry scaled with it: K = 4G/5, F = K + 3G/10, the
//! target box and the starts at the same fractions of the domain, the probes' reach and the
//! prior's correlation length in proportion); `MINUTES` bounds the exact-factor plan's search
//! (default: none; at G = 41 one of its evaluations takes about 15 s, and the plan is then the
//! best found in that time).

use dao_core::controls::Controls;
use dao_core::dynamics::{Dynamics, Linear, State};
use dao_core::field::{CellValue, Field};
use dao_core::grid::Grid;
use dao_core::optimize::{Settings, Silent};
use dao_core::plan::{Search, WorkspaceEvaluator};
use dao_core::problem::Problem;
use dao_core::sensor::Sensor;
use dao_core::sweep::Partial;
use dao_core::vehicle::Vehicle;
use dao_core::workspace::Workspace;
use dao_ensemble::exact::Step;
use dao_ensemble::{Current, Ensemble, Factor, Localisation, gaussian_prior};
use nalgebra::{DMatrix, DVector};

/// Largest grid this example plans (`g * g <= NC` cells: the exact factor has `n^2` entries
/// per step).
const NC: usize = 4096;
/// Largest grid also scored by the dense reference (O(n^3) per step: minutes at 41 x 41).
const DENSE_SIDE: usize = 25;
/// Step capacity (`K <= NK`).
const NK: usize = 64;
const MEMBERS: usize = 32;
const COURANT: f64 = 0.5;
const DT: f64 = 1.0;
const R0: f64 = 0.05;
/// The probes' reach and the prior's correlation length on the 21 x 21 grid, in cells (both
/// scale with the grid: `scale = (g - 1) / 20`).
const SIGMA: f64 = 1.5;
const LENGTH: f64 = 2.0;
const QU: f64 = 0.2;

type Plan = Vec<Vec<Vec<f64>>>;

/// The geometry for `g` points per side (`g = 21` is the default; the doc above gives it).
struct Geometry {
    g: usize,
    steps: usize,
    forecast: usize,
    starts: [[f64; 2]; 2],
    /// Target box: `x` in `[x0, x1)`, `y` in `[y0, y1)` (cell indices).
    target: [usize; 4],
}

impl Geometry {
    fn of(g: usize) -> Self {
        let at = |f: f64| (f * (g - 1) as f64).round();
        let steps = (g * 4) / 5;
        Self {
            g,
            steps,
            forecast: steps + (g * 3) / 10,
            starts: [[at(0.5), at(0.15)], [at(0.5), at(0.85)]],
            target: [at(0.75) as usize, at(0.75) as usize + g / 4, at(0.4) as usize, at(0.4) as usize + g / 4],
        }
    }

    fn target(&self, j: usize) -> f64 {
        let (ix, iy) = (j % self.g, j / self.g);
        let [x0, x1, y0, y1] = self.target;
        if (x0..x1).contains(&ix) && (y0..y1).contains(&iy) { 1.0 } else { 0.0 }
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let g: usize = std::env::args().nth(1).map(|a| a.parse()).transpose()?.unwrap_or(21);
    let minutes: Option<f64> = std::env::args().nth(2).map(|a| a.parse()).transpose()?;
    let geo = Geometry::of(g);
    let (n, big_k, f) = (g * g, geo.steps, geo.forecast);
    let scale = (g - 1) as f64 / 20.0;
    let (sigma, length) = (SIGMA * scale, LENGTH * scale);
    if n > NC || big_k > NK || g < 8 {
        return Err(format!("grid {g}: needs 8 <= g and g * g <= {NC}").into());
    }
    let positions: Vec<[f64; 2]> = (0..n).map(|j| [(j % g) as f64, (j / g) as f64]).collect();
    let ref_grid = dao_reference::Grid::new(g, g, [0.0, 0.0], [1.0, 1.0])?;
    let p0 = dao_reference::gaussian_covariance(&positions, 1.0, length)? + DMatrix::identity(n, n) * 1e-3;
    let a = dao_reference::advection_operator(&ref_grid, COURANT)?;
    let model = Sparse::of(&a);
    let t: Vec<f64> = (0..n).map(|j| geo.target(j)).collect();

    // The planning problem for dao-core: p0 = diag(P0), a = 1 (the diagonal model); the
    // ensemble engine uses only its grid, targets, horizon and fleet.
    let p0_diag: Vec<f64> = (0..n).map(|j| p0[(j, j)]).collect();
    let grid = Grid::<f64>::new(g, g, [0.0, 0.0], [1.0, 1.0])?;
    let field = Field {
        a: CellValue::Uniform(1.0),
        w: CellValue::Uniform(0.0),
        p0: CellValue::Explicit(&p0_diag),
        t: CellValue::Explicit(&t),
    };
    let mut fleet = heapless::Vec::<Vehicle<f64>, 2>::new();
    for s in geo.starts {
        let d = Dynamics::Linear(Linear::point_mass_with_drag(DT)?);
        let _ = fleet.push(Vehicle::new(d, Sensor::probe(R0, sigma), State::new(s[0], 0.0, s[1], 0.0), QU));
    }
    let problem = Problem::new(grid, field, big_k, f, fleet)?;
    let initial = Controls::<f64, 2, NK>::zeros(2, big_k)?;
    let settings = Settings::<f64>::default();
    let limits = [None, None];

    // The diagonal model's plan.
    let mut ws = Box::new(Workspace::<f64, 2, NK, 4>::new());
    let mut search = Box::new(Search::<f64, 2, NK, 8>::new());
    let mut evaluator = WorkspaceEvaluator { problem: &problem, workspace: &mut ws };
    let diag = search.run::<_, 1024, _, _>(&mut evaluator, &initial, &limits, &settings, &mut || false, &mut Silent)?;
    let diagonal_plan = table(search.best());
    eprintln!("diagonal model: {} iterations, J (its own model) {:.4}", diag.report.iterations, diag.cost.total);

    // The ensemble engine's plan: 32 members of the prior, run forward by the true A.
    let z0: Vec<f64> = gaussian_prior(g, g, [1.0, 1.0], MEMBERS, 1.0, length, 7)?;
    let factor = factor_of(&model, &z0, MEMBERS, big_k, f)?;
    let mut ews = Box::new(Workspace::<f64, 2, NK, 1>::new());
    let mut total = Box::new(Partial::<f64, 2, NK>::new());
    let mut ensemble =
        Ensemble::<f64, _, dao_core::storage::Fixed<2, NK>, 1>::new(&problem, &factor, &mut ews, &mut total, 2)?;
    let mut esearch = Box::new(Search::<f64, 2, NK, 8>::new());
    let ens = esearch.run::<_, 1024, _, _>(&mut ensemble, &initial, &limits, &settings, &mut || false, &mut Silent)?;
    let ensemble_plan = table(esearch.best());
    eprintln!("ensemble engine: {} iterations, J (its ensemble) {:.4}", ens.report.iterations, ens.cost.total);

    // The same members, localised along the current (cells of spacing 1: the current in cells).
    let mut lws = Box::new(Workspace::<f64, 2, NK, 1>::new());
    let mut ltotal = Box::new(Partial::<f64, 2, NK>::new());
    let mut local =
        Ensemble::<f64, _, dao_core::storage::Fixed<2, NK>, 1>::new(&problem, &factor, &mut lws, &mut ltotal, 2)?;
    local.localise(Some(Localisation::new(6.0 * length, Current::Uniform([COURANT, 0.0]))?))?;
    let mut lsearch = Box::new(Search::<f64, 2, NK, 8>::new());
    let loc = lsearch.run::<_, 1024, _, _>(&mut local, &initial, &limits, &settings, &mut || false, &mut Silent)?;
    let local_plan = table(lsearch.best());
    eprintln!("localised ensemble: {} iterations, J (its ensemble) {:.4}", loc.report.iterations, loc.cost.total);

    // The same engine over the exact factor (m = n, Z0 = chol(P0)): the plan of the exact filter.
    let chol = p0.clone().cholesky().ok_or("P0 is not positive definite")?.l();
    let z0_exact: Vec<f64> = (0..n).flat_map(|j| (0..n).map(move |c| (j, c))).map(|(j, c)| chol[(j, c)]).collect();
    let exact_factor = factor_of(&model, &z0_exact, n, big_k, f)?;
    let mut xws = Box::new(Workspace::<f64, 2, NK, 1>::new());
    let mut xtotal = Box::new(Partial::<f64, 2, NK>::new());
    let mut exact_engine =
        Ensemble::<f64, _, dao_core::storage::Fixed<2, NK>, 1>::new(&problem, &exact_factor, &mut xws, &mut xtotal, 2)?;
    let mut xsearch = Box::new(Search::<f64, 2, NK, 8>::new());
    let deadline = minutes.map(|m| std::time::Instant::now() + std::time::Duration::from_secs_f64(60.0 * m));
    let mut stop = || deadline.is_some_and(|d| std::time::Instant::now() > d);
    let x = xsearch.run::<_, 1024, _, _>(&mut exact_engine, &initial, &limits, &settings, &mut stop, &mut Silent)?;
    let exact_plan = table(xsearch.best());
    eprintln!(
        "exact factor (m = n): {} iterations ({:?}), J {:.4}",
        x.report.iterations, x.report.status, x.cost.total
    );
    drop(exact_engine);
    drop(exact_factor);

    // Score them all with the exact filter and the true model (and the dense reference on small grids).
    let tm = DMatrix::from_diagonal(&DVector::from_vec(t.clone()));
    let field = dao_reference::Field::advection(&ref_grid, COURANT, DMatrix::zeros(n, n), p0.clone(), tm)?;
    let vehicles = geo
        .starts
        .iter()
        .map(|s| {
            let d = dao_reference::Dynamics::point_mass_drag(DT)?;
            let q0 = DVector::from_column_slice(&[s[0], 0.0, s[1], 0.0]);
            let sensor = dao_reference::SensorModel::probe(R0, sigma)?;
            Ok(dao_reference::Vehicle::new(d, q0, [0, 2], sensor)?.with_control_weight(DMatrix::identity(2, 2) * QU))
        })
        .collect::<Result<Vec<_>, dao_reference::RefError>>()?;
    let dense = dao_reference::Problem::new(field, big_k, f, vehicles, Vec::new())?;
    let zero: Plan = vec![vec![vec![0.0; 2]; big_k]; 2];
    let cells = t.iter().filter(|x| **x > 0.0).count() as f64;
    println!("exact Kalman filter, true model (advection), {g} x {g} cells, K = {big_k}, F = {f}, m = {MEMBERS}");
    println!(
        "plan                      target variance (sum)  mean per target cell  effort   mean x, |y - middle| of the vehicles  dense check"
    );
    let prior_target: f64 = (0..n).map(|j| t[j] * p0[(j, j)]).sum();
    println!("{:<25} {:>21.4} {:>21.4}", "prior at step 0", prior_target, prior_target / cells);
    let mut ws = Box::new(Workspace::<f64, 2, NK, 1>::new());
    for (name, plan) in [
        ("initial (no control)", &zero),
        ("diagonal model's plan", &diagonal_plan),
        ("ensemble engine's plan", &ensemble_plan),
        ("localised ensemble plan", &local_plan),
        ("exact factor's plan", &exact_plan),
    ] {
        let mut u = Controls::<f64, 2, NK>::zeros(2, big_k)?;
        for (i, vehicle) in plan.iter().enumerate() {
            for (k, c) in vehicle.iter().enumerate() {
                u.set(i, k, dao_core::dynamics::Control::from([c[0], c[1]]))?;
            }
        }
        ws.rollout(&problem, &u)?;
        // The trace term is not summed here (a zero partial): `finish` adds the effort alone.
        let effort = ws.finish(&problem, &u, &Partial::<f64, 2, NK>::new(), None)?.effort;
        let score = dao_ensemble::exact::score::<dao_core::storage::Fixed<2, NK>>(
            &problem,
            ws.positions(),
            &model,
            &z0_exact,
            n,
            2,
        )?;
        let check = if g <= DENSE_SIDE {
            let e = dense.evaluate(plan)?;
            format!("{:.1e}", (e.trace_term - score.trace).abs() / e.trace_term)
        } else {
            "-".into()
        };
        let positions = ws.positions();
        let count = (2 * big_k) as f64;
        let all = || positions.iter().flat_map(|p| p.iter().take(big_k));
        let mean_x = all().map(|q| q[0]).sum::<f64>() / count;
        // The two vehicles start mirror images about the middle line y = c: the mean |y - c|
        // says how close to the stream's axis they went.
        let c = (g - 1) as f64 / 2.0;
        let off = all().map(|q| (q[1] - c).abs()).sum::<f64>() / count;
        println!(
            "{name:<25} {:>21.4} {:>21.4} {:>8.4}   x {:>5.2}, {:>5.2}                      {check}",
            score.trace,
            score.trace / cells,
            effort,
            mean_x,
            off
        );
    }
    Ok(())
}

/// `[vehicle][step][component]` of a plan.
fn table(u: &Controls<f64, 2, NK>) -> Plan {
    (0..u.vehicles()).map(|i| u.vehicle(i).iter().map(|c| vec![c[0], c[1]]).collect()).collect()
}

/// A sparse copy of a dense model matrix (its nonzeros row by row), applied to factor columns.
struct Sparse {
    rows: Vec<Vec<(usize, f64)>>,
}

impl Sparse {
    fn of(a: &DMatrix<f64>) -> Self {
        let rows =
            (0..a.nrows()).map(|j| (0..a.ncols()).filter(|&c| a[(j, c)] != 0.0).map(|c| (c, a[(j, c)])).collect());
        Self { rows: rows.collect() }
    }
}

impl Step for Sparse {
    fn cells(&self) -> usize {
        self.rows.len()
    }

    fn apply(&self, from: &[f64], to: &mut [f64], columns: usize) -> dao_ensemble::Result<()> {
        let entries = self.rows.len() * columns;
        if from.len() != entries || to.len() != entries {
            return Err(dao_ensemble::Error::Shape { what: "factor entries", expected: entries, got: from.len() });
        }
        for (row, out) in self.rows.iter().zip(to.chunks_exact_mut(columns)) {
            out.fill(0.0);
            for &(c, v) in row {
                for (o, x) in out.iter_mut().zip(&from[c * columns..(c + 1) * columns]) {
                    *o += v * x;
                }
            }
        }
        Ok(())
    }
}

/// `E_k = A^k Z0` for `k = 1..=steps` and `E_forecast`, from `z0` (`n x m`, row-major).
fn factor_of(a: &Sparse, z0: &[f64], m: usize, steps: usize, forecast: usize) -> dao_ensemble::Result<Factor<f64>> {
    let n = a.cells();
    let (mut e, mut next) = (z0.to_vec(), vec![0.0; n * m]);
    let mut stacked = Vec::with_capacity(steps * n * m);
    for k in 1..=forecast {
        a.apply(&e, &mut next, m)?;
        core::mem::swap(&mut e, &mut next);
        if k <= steps {
            stacked.extend_from_slice(&e);
        }
    }
    Factor::new(n, m, forecast, stacked, e)
}

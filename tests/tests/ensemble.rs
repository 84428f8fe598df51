//! The ensemble engine (docs/math.md section 7, "Checks"): its diagonal limit against dao-core's
//! sweep, its dense limit against the float64 dense Kalman filter of `dao-reference` (Joseph
//! form, dense `P0`, an advection `A`), central finite differences on its gradient, and the same
//! bits on 1, 2 and 3 threads.

use dao_core::Real;
use dao_core::sweep::Partial;
use dao_core::workspace::Workspace;
use dao_ensemble::{Current, Ensemble, Factor, Localisation, Maps};
use dao_tests::{Case, NK, NV, PerStep, Rng, TestControls, controls_from, cost_and_gradient};
use nalgebra::{DMatrix, DVector};

/// `J` and `dJ/du` (as `f64`) of `case` over `factor`, on `threads` threads.
fn ensemble_eval<T: Real + Send + Sync>(
    case: &Case,
    factor: &Factor<T>,
    threads: usize,
    u: &PerStep,
) -> (f64, PerStep) {
    let (cost, g, _) = localised_eval(case, factor, threads, u, None);
    (cost.total, g)
}

/// `J` (its total, trace and effort), `dJ/du` and each vehicle's positions at the steps
/// `1..=K`, of `case` over `factor` on `threads` threads, localised with `localisation`.
fn localised_eval<T: Real + Send + Sync>(
    case: &Case,
    factor: &Factor<T>,
    threads: usize,
    u: &PerStep,
    localisation: Option<Localisation>,
) -> (dao_core::workspace::Cost<f64>, PerStep, Vec<Vec<[f64; 2]>>) {
    let arrays = case.arrays::<T>();
    let problem = case.problem(&arrays).expect("valid case");
    let mut ws = Box::new(Workspace::<T, NV, NK, 1>::new());
    let mut total = Box::new(Partial::<T, NV, NK>::new());
    let mut engine =
        Ensemble::<T, _, dao_core::storage::Fixed<NV, NK>, 1>::new(&problem, factor, &mut ws, &mut total, threads)
            .expect("engine");
    engine.localise(localisation).expect("localisation");
    let mut grad = TestControls::<T>::empty();
    let controls = controls_from::<T>(u).expect("controls");
    let cost = engine.run(&controls, Some(&mut grad), Maps::default()).expect("evaluation");
    let g = (0..grad.vehicles())
        .map(|i| grad.vehicle(i).iter().map(|e| [e[0].as_f64(), e[1].as_f64()]).collect())
        .collect();
    let positions = engine.workspace().positions();
    let paths = (0..case.vehicles.len())
        .map(|i| (1..=case.steps).map(|k| dao_core::sweep::position(positions, i, k - 1).map(|x| x.as_f64())).collect())
        .collect();
    let cost = dao_core::workspace::Cost {
        total: cost.total.as_f64(),
        trace: cost.trace.as_f64(),
        effort: cost.effort.as_f64(),
    };
    (cost, g, paths)
}

/// The factor `E_k = A^k Z0` for `k = 1..=K` and `k = F`, from a dense `A` and `Z0`.
fn factor_of<T: Real>(a: &DMatrix<f64>, z0: &DMatrix<f64>, steps: usize, forecast: usize) -> Factor<T> {
    let (n, m) = z0.shape();
    let mut e = z0.clone();
    let mut stacked = Vec::with_capacity(steps * n * m);
    let mut last = Vec::new();
    for k in 1..=forecast {
        e = a * &e;
        if k <= steps || k == forecast {
            let rows: Vec<T> =
                (0..n).flat_map(|j| (0..m).map(move |c| (j, c))).map(|(j, c)| T::of_f64(e[(j, c)])).collect();
            if k <= steps {
                stacked.extend_from_slice(&rows);
            }
            if k == forecast {
                last = rows;
            }
        }
    }
    Factor::new(n, m, forecast, stacked, last).expect("valid factor")
}

fn worst_relative(a: &PerStep, b: &PerStep) -> f64 {
    let flat = |g: &PerStep| g.iter().flatten().flatten().copied().collect::<Vec<f64>>();
    let (a, b) = (flat(a), flat(b));
    let scale = b.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    a.iter().zip(&b).map(|(x, y)| (x - y).abs() / scale).fold(0.0, f64::max)
}

/// A random case with no process noise (the factor form's scope).
fn case(seed: u64, nx: usize, ny: usize, vehicles: usize, k: usize, f: usize) -> Case {
    let mut c = Case::random(seed, nx, ny, vehicles, k, f);
    c.w.iter_mut().for_each(|w| *w = 0.0);
    c
}

#[test]
fn diagonal_limit_matches_the_diagonal_sweep() {
    for (seed, nx, ny, nv, k, f) in [(21, 7, 9, 2, 12, 15), (22, 5, 4, 3, 8, 8), (23, 9, 7, 1, 10, 30)] {
        let c = case(seed, nx, ny, nv, k, f);
        let n = nx * ny;
        // E_k = diag(a^k sqrt(p0)): the factor of the diagonal model's free forecast.
        let a = DMatrix::from_diagonal(&DVector::from_vec(c.a.clone()));
        let z0 = DMatrix::from_diagonal(&DVector::from_iterator(n, c.p0.iter().map(|p| p.sqrt())));
        let factor = factor_of::<f64>(&a, &z0, k, f);
        let (j, g) = ensemble_eval(&c, &factor, 1, &c.controls);
        let arrays = c.arrays::<f64>();
        let problem = c.problem(&arrays).expect("valid");
        let (cost, grad) = cost_and_gradient::<f64, 4>(&problem, &c.controls().expect("controls")).expect("sweep");
        let (rel_j, rel_g) = ((j - cost.total).abs() / cost.total, worst_relative(&g, &grad));
        println!("case {seed}: J {j:.17e} vs sweep {:.17e}: relative {rel_j:.2e}, gradient {rel_g:.2e}", cost.total);
        assert!(rel_j < 1e-12, "case {seed}: J relative {rel_j:e}");
        assert!(rel_g < 1e-12, "case {seed}: gradient relative {rel_g:e}");
    }
}

/// The dense reference's problem for `case` with a dense `P0` and the advection operator.
fn reference_problem(c: &Case, p0: DMatrix<f64>, courant: f64) -> dao_reference::Problem {
    use dao_reference::{Field, Grid};
    let grid = Grid::new(c.nx, c.ny, c.origin, c.spacing).expect("grid");
    let n = grid.len();
    let t = DMatrix::from_diagonal(&DVector::from_vec(c.t.clone()));
    let field = Field::advection(&grid, courant, DMatrix::zeros(n, n), p0, t).expect("field");
    let vehicles = c
        .vehicles
        .iter()
        .map(|v| {
            let dynamics = dao_reference::Dynamics::point_mass_drag(v.dt).expect("dynamics");
            let q0 = DVector::from_column_slice(&v.initial);
            let sensor = dao_reference::SensorModel::camera(v.beta, v.eps).expect("sensor");
            dao_reference::Vehicle::new(dynamics, q0, [0, 2], sensor)
                .expect("vehicle")
                .with_control_weight(DMatrix::identity(2, 2) * v.qu)
        })
        .collect();
    dao_reference::Problem::new(field, c.steps, c.forecast, vehicles, Vec::new()).expect("reference problem")
}

/// A smooth dense prior: squared-exponential covariance (length 2 cells) plus a small nugget.
fn smooth_prior(c: &Case) -> DMatrix<f64> {
    let grid = dao_reference::Grid::new(c.nx, c.ny, c.origin, c.spacing).expect("grid");
    let p = dao_reference::gaussian_covariance(&grid.positions(), 1.5, 2.0 * c.spacing[0]).expect("kernel");
    p + DMatrix::identity(grid.len(), grid.len()) * 1e-3
}

#[test]
fn dense_limit_matches_the_dense_kalman_filter() {
    for (seed, nx, ny, nv, k, f, courant) in [(31, 7, 9, 2, 12, 15, 0.4), (32, 6, 5, 3, 8, 20, 0.9)] {
        let c = case(seed, nx, ny, nv, k, f);
        let p0 = smooth_prior(&c);
        let reference = reference_problem(&c, p0.clone(), courant);
        let z0 = p0.clone().cholesky().expect("definite prior").l();
        let factor = factor_of::<f64>(&reference.field.a, &z0, k, f);
        let (j, g) = ensemble_eval(&c, &factor, 1, &c.controls);
        let u: Vec<Vec<Vec<f64>>> = c.controls.iter().map(|v| v.iter().map(|e| e.to_vec()).collect()).collect();
        let exact = reference.evaluate(&u).expect("reference evaluation");
        let grad: PerStep = exact.gradient.iter().map(|v| v.iter().map(|e| [e[0], e[1]]).collect()).collect();
        let (rel_j, rel_g) = ((j - exact.cost).abs() / exact.cost, worst_relative(&g, &grad));
        println!("case {seed}: J {j:.17e} vs dense {:.17e}: relative {rel_j:.2e}, gradient {rel_g:.2e}", exact.cost);
        assert!(rel_j < 1e-10, "case {seed}: J relative {rel_j:e}");
        assert!(rel_g < 1e-10, "case {seed}: gradient relative {rel_g:e}");
    }
}

/// A random ensemble factor: `m` columns of `chol(P0) xi / sqrt(m - 1)`, centred.
fn random_factor<T: Real>(c: &Case, m: usize, courant: f64, seed: u64) -> (Factor<T>, DMatrix<f64>) {
    let p0 = smooth_prior(c);
    let a = reference_problem(c, p0.clone(), courant).field.a;
    let l = p0.cholesky().expect("definite prior").l();
    let mut rng = Rng::new(seed);
    let n = l.nrows();
    let xi = DMatrix::from_fn(n, m, |_, _| {
        // Box-Muller from two uniforms in (0, 1].
        let (u1, u2) = (1.0 - rng.unit(), rng.unit());
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    });
    let mut x = l * xi;
    for mut row in x.row_iter_mut() {
        let mean = row.mean();
        row.add_scalar_mut(-mean);
    }
    let z0 = x / ((m - 1) as f64).sqrt();
    (factor_of::<T>(&a, &z0, c.steps, c.forecast), a)
}

/// The largest difference between the gradient `g` of `case` at its controls and central
/// differences (step 1e-5) of `j`, over the largest `|g|`.
fn central_difference_error(case: &Case, g: &PerStep, j: impl Fn(&PerStep) -> f64) -> f64 {
    let (mut worst, h) = (0.0f64, 1e-5);
    let scale = g.iter().flatten().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
    for i in 0..case.vehicles.len() {
        for k in 0..case.steps {
            for comp in 0..2 {
                let (mut up, mut down) = (case.controls.clone(), case.controls.clone());
                up[i][k][comp] += h;
                down[i][k][comp] -= h;
                let fd = (j(&up) - j(&down)) / (2.0 * h);
                worst = worst.max((fd - g[i][k][comp]).abs() / scale);
            }
        }
    }
    worst
}

#[test]
fn gradient_matches_central_differences() {
    let c = case(41, 8, 7, 2, 10, 14);
    let (factor, _) = random_factor::<f64>(&c, 12, 0.5, 7);
    let (_, g) = ensemble_eval(&c, &factor, 1, &c.controls);
    let worst = central_difference_error(&c, &g, |u| ensemble_eval(&c, &factor, 1, u).0);
    println!("ensemble gradient vs central differences: worst error / max |g| = {worst:.2e}");
    assert!(worst < 1e-7, "worst {worst:e}");
}

#[test]
fn one_two_and_three_threads_give_the_same_bits() {
    // 23 x 23 = 529 cells: three bands of 256.
    let c = case(51, 23, 23, 2, 6, 9);
    for threads in [2, 3] {
        let (factor, _) = random_factor::<f32>(&c, 10, 0.3, 3);
        let one = ensemble_eval(&c, &factor, 1, &c.controls);
        let more = ensemble_eval(&c, &factor, threads, &c.controls);
        assert_eq!(one.0.to_bits(), more.0.to_bits(), "J on {threads} threads");
        assert_eq!(one.1, more.1, "gradient on {threads} threads");
    }
}

#[test]
fn f32_matches_f64_to_single_precision() {
    let c = case(61, 9, 8, 2, 10, 12);
    let (f64_factor, _) = random_factor::<f64>(&c, 16, 0.5, 11);
    let (f32_factor, _) = random_factor::<f32>(&c, 16, 0.5, 11);
    let (j64, g64) = ensemble_eval(&c, &f64_factor, 1, &c.controls);
    let (j32, g32) = ensemble_eval(&c, &f32_factor, 1, &c.controls);
    let (rel_j, rel_g) = ((j32 - j64).abs() / j64, worst_relative(&g32, &g64));
    println!("f32 vs f64: J relative {rel_j:.2e}, gradient {rel_g:.2e}");
    assert!(rel_j < 1e-4 && rel_g < 1e-3, "J {rel_j:e}, gradient {rel_g:e}");
}

#[test]
fn j_converges_in_the_number_of_members() {
    // A 12 x 12 grid, smooth prior (length 2 cells), advection at Courant 0.5, two vehicles.
    let c = case(71, 12, 12, 2, 10, 16);
    let p0 = smooth_prior(&c);
    let reference = reference_problem(&c, p0.clone(), 0.5);
    let z0 = p0.cholesky().expect("definite prior").l();
    let exact_factor = factor_of::<f64>(&reference.field.a, &z0, c.steps, c.forecast);
    let exact = ensemble_eval(&c, &exact_factor, 1, &c.controls).0;
    println!("J exact (m = n = {}) {exact:.6}", c.nx * c.ny);
    println!("    m   mean |J_m - J| / J over 8 ensembles   worst");
    let mut errors = Vec::new();
    for m in [8, 16, 32, 64, 128, 256] {
        let rel: Vec<f64> = (0..8)
            .map(|seed| {
                let (factor, _) = random_factor::<f64>(&c, m, 0.5, 100 + seed);
                (ensemble_eval(&c, &factor, 1, &c.controls).0 - exact).abs() / exact
            })
            .collect();
        let mean = rel.iter().sum::<f64>() / rel.len() as f64;
        let worst = rel.iter().copied().fold(0.0, f64::max);
        println!("{m:>5}   {mean:>36.4} {worst:>9.4}");
        errors.push(mean);
    }
    // Pure sampling noise would fall like 1/sqrt(m) (a factor 5.7 from m = 8 to 256); the
    // measured error falls about like 1/m (it is mostly the bias of a finite ensemble). Either
    // way, 32 times the members must cut it by more than 3.
    let (first, last) = (errors[0], errors[errors.len() - 1]);
    assert!(last < first / 3.0, "no convergence: {first:e} at m = 8, {last:e} at m = 256");
}

/// Localisation along the uniform current `[u, v]` with the taper reaching zero at `radius`.
fn along(radius: f64, current: [f64; 2]) -> Option<Localisation> {
    Some(Localisation::new(radius, Current::Uniform(current)).expect("localisation"))
}

#[test]
fn an_infinite_radius_is_the_unlocalised_engine() {
    // A random 12-member ensemble, then the exact factor (m = n, Z0 = chol(P0)) against the
    // float64 dense Kalman filter: with l = 1 every local C_j is the global C.
    let c = case(81, 9, 8, 2, 10, 14);
    let (factor, _) = random_factor::<f64>(&c, 12, 0.5, 5);
    let (global, g_global, _) = localised_eval(&c, &factor, 1, &c.controls, None);
    let (local, g_local, _) = localised_eval(&c, &factor, 1, &c.controls, along(f64::INFINITY, [0.3, -0.1]));
    let (rel_j, rel_g) = ((local.total - global.total).abs() / global.total, worst_relative(&g_local, &g_global));
    println!("infinite radius vs unlocalised: J relative {rel_j:.2e}, gradient {rel_g:.2e}");
    assert!(rel_j < 1e-12 && rel_g < 1e-12, "J {rel_j:e}, gradient {rel_g:e}");

    let c = case(82, 7, 6, 2, 8, 12);
    let p0 = smooth_prior(&c);
    let reference = reference_problem(&c, p0.clone(), 0.6);
    let z0 = p0.cholesky().expect("definite prior").l();
    let exact = factor_of::<f64>(&reference.field.a, &z0, c.steps, c.forecast);
    let (local, g_local, _) = localised_eval(&c, &exact, 2, &c.controls, along(f64::INFINITY, [0.0, 0.0]));
    let u: Vec<Vec<Vec<f64>>> = c.controls.iter().map(|v| v.iter().map(|e| e.to_vec()).collect()).collect();
    let dense = reference.evaluate(&u).expect("reference evaluation");
    let grad: PerStep = dense.gradient.iter().map(|v| v.iter().map(|e| [e[0], e[1]]).collect()).collect();
    let (rel_j, rel_g) = ((local.total - dense.cost).abs() / dense.cost, worst_relative(&g_local, &grad));
    println!("infinite radius, m = n vs the dense filter: J relative {rel_j:.2e}, gradient {rel_g:.2e}");
    assert!(rel_j < 1e-10 && rel_g < 1e-10, "J {rel_j:e}, gradient {rel_g:e}");
}

/// Gaspari and Cohn (1999), equation 4.10, with half-width `c` (zero from `2 c`).
fn gaspari_cohn_4_10(r: f64, c: f64) -> f64 {
    let z = r / c;
    if z <= 1.0 {
        -z.powi(5) / 4.0 + z.powi(4) / 2.0 + 5.0 * z.powi(3) / 8.0 - 5.0 * z.powi(2) / 3.0 + 1.0
    } else if z <= 2.0 {
        z.powi(5) / 12.0 - z.powi(4) / 2.0 + 5.0 * z.powi(3) / 8.0 + 5.0 * z.powi(2) / 3.0 - 5.0 * z + 4.0
            - 2.0 / (3.0 * z)
    } else {
        0.0
    }
}

#[test]
fn the_localised_j_is_the_documented_formula() {
    // Dense loops over targets j, steps k and cells i of docs/math.md's localised J:
    // C_j = I + sum_k sum_i rho_ki GC(|z_i - (z_j - u (F - k))|) e_ki e_ki^T and
    // J = sum_j t_j e_Fj^T C_j^-1 e_Fj, with rho from dao-reference's camera noise at the
    // engine's rolled-out positions.
    let c = case(83, 10, 9, 2, 9, 13);
    let (factor, _) = random_factor::<f64>(&c, 10, 0.4, 9);
    let (radius, current) = (3.2, [0.35, 0.1]);
    let (cost, _, paths) = localised_eval(&c, &factor, 1, &c.controls, along(radius, current));
    let (n, m) = (c.nx * c.ny, 10);
    let z = |j: usize| [c.origin[0] + (j % c.nx) as f64 * c.spacing[0], c.origin[1] + (j / c.nx) as f64 * c.spacing[1]];
    let row = |rows: &[f64], j: usize| DVector::from_column_slice(&rows[j * m..(j + 1) * m]);
    let mut j_field = 0.0;
    for target in (0..n).filter(|&j| c.t[j] > 0.0) {
        let mut cj = DMatrix::<f64>::identity(m, m);
        for k in 1..=c.steps {
            let back = (c.forecast - k) as f64;
            let b = [z(target)[0] - current[0] * back, z(target)[1] - current[1] * back];
            let rows = factor.step(k).expect("step");
            for i in 0..n {
                let zi = z(i);
                let l = gaspari_cohn_4_10((zi[0] - b[0]).hypot(zi[1] - b[1]), radius / 2.0);
                let rho: f64 = c
                    .vehicles
                    .iter()
                    .zip(&paths)
                    .map(|(v, path)| {
                        1.0 / dao_reference::SensorModel::camera(v.beta, v.eps).expect("camera").noise(path[k - 1], zi)
                    })
                    .sum();
                let e = row(rows, i);
                cj += &e * e.transpose() * (rho * l);
            }
        }
        let ef = row(factor.forecast_rows(), target);
        let s = cj.cholesky().expect("definite").solve(&ef);
        j_field += c.t[target] * ef.dot(&s);
    }
    let rel = (cost.trace - j_field).abs() / j_field;
    println!("localised trace {:.17e} vs dense loops {j_field:.17e}: relative {rel:.2e}", cost.trace);
    assert!(rel < 1e-12, "relative {rel:e}");
    // The localisation changed something: the unlocalised trace is another number.
    let (global, _, _) = localised_eval(&c, &factor, 1, &c.controls, None);
    assert!((global.trace - j_field).abs() / j_field > 1e-3, "unlocalised {} vs {j_field}", global.trace);
}

#[test]
fn a_per_cell_current_follows_each_trajectory_to_the_stencils_result() {
    // A uniform current is served by one taper stencil per step; the same current given per
    // cell takes the other road (each target's back-trajectory, tapers as cells are visited).
    // Both evaluate the same formula, so J and the gradient agree to rounding.
    let c = case(85, 10, 9, 2, 9, 13);
    let (factor, _) = random_factor::<f64>(&c, 10, 0.4, 11);
    let (radius, current) = (3.2, [0.35, 0.1]);
    let per_cell = Localisation::new(radius, Current::PerCell(vec![current; c.nx * c.ny])).expect("localisation");
    let (stencil, g_stencil, _) = localised_eval(&c, &factor, 1, &c.controls, along(radius, current));
    let (trails, g_trails, _) = localised_eval(&c, &factor, 1, &c.controls, Some(per_cell));
    let (rel_j, rel_g) = ((stencil.total - trails.total).abs() / trails.total, worst_relative(&g_stencil, &g_trails));
    println!("stencil vs per-cell trajectories: J relative {rel_j:.2e}, gradient {rel_g:.2e}");
    assert!(rel_j < 1e-12 && rel_g < 1e-12, "J {rel_j:e}, gradient {rel_g:e}");
}

#[test]
fn the_localised_gradient_matches_central_differences() {
    let c = case(84, 9, 8, 2, 8, 12);
    let (factor, _) = random_factor::<f64>(&c, 12, 0.5, 13);
    let loc = along(3.0, [0.4, -0.2]);
    let eval = |u: &PerStep| localised_eval(&c, &factor, 1, u, loc.clone());
    let (_, g, _) = eval(&c.controls);
    let worst = central_difference_error(&c, &g, |u| eval(u).0.total);
    println!("localised gradient vs central differences: worst error / max |g| = {worst:.2e}");
    assert!(worst < 1e-7, "worst {worst:e}");
}

#[test]
fn the_localised_engine_in_f32_and_on_threads() {
    // 23 x 23 = 529 cells; f32 within single precision of f64, the same bits on 1, 2, 3 threads.
    let c = case(85, 23, 23, 2, 6, 9);
    let loc = along(4.0, [0.5, 0.2]);
    let (f64_factor, _) = random_factor::<f64>(&c, 16, 0.3, 17);
    let (f32_factor, _) = random_factor::<f32>(&c, 16, 0.3, 17);
    let (c64, g64, _) = localised_eval(&c, &f64_factor, 1, &c.controls, loc.clone());
    let (c32, g32, _) = localised_eval(&c, &f32_factor, 1, &c.controls, loc.clone());
    let (rel_j, rel_g) = ((c32.total - c64.total).abs() / c64.total, worst_relative(&g32, &g64));
    println!("localised f32 vs f64: J relative {rel_j:.2e}, gradient {rel_g:.2e}");
    assert!(rel_j < 1e-4 && rel_g < 1e-3, "J {rel_j:e}, gradient {rel_g:e}");
    for threads in [2, 3] {
        let (more, g_more, _) = localised_eval(&c, &f32_factor, threads, &c.controls, loc.clone());
        assert_eq!(c32.total.to_bits(), more.total.to_bits(), "J on {threads} threads");
        assert_eq!(g32, g_more, "gradient on {threads} threads");
    }
}

#[test]
fn the_exact_scorer_is_the_dense_kalman_filter() {
    // 11 x 11, the built-in advection-diffusion model as the true A (its dense matrix made by
    // stepping the identity), a smooth dense P0 factored by Cholesky: the scorer's trace(T P_F)
    // and forecast map against dao-reference's Joseph-form filter over the same A and P0.
    let c = case(91, 11, 11, 2, 10, 16);
    let n = c.nx * c.ny;
    let model = dao_ensemble::Model::new(c.nx, c.ny, c.spacing, Current::Uniform([0.3, -0.15]), 0.05).expect("model");
    let identity: Vec<f64> = (0..n * n).map(|i| if i / n == i % n { 1.0 } else { 0.0 }).collect();
    let mut a = vec![0.0; n * n];
    model.step(&identity, &mut a, n).expect("step");
    let a = DMatrix::from_row_slice(n, n, &a);
    let p0 = smooth_prior(&c);
    let z0 = p0.clone().cholesky().expect("definite prior").l();
    let z0_rows: Vec<f64> = (0..n).flat_map(|j| (0..n).map(move |col| (j, col))).map(|(j, col)| z0[(j, col)]).collect();

    let arrays = c.arrays::<f64>();
    let problem = c.problem(&arrays).expect("valid case");
    let mut ws = Box::new(Workspace::<f64, NV, NK, 1>::new());
    ws.rollout(&problem, &c.controls::<f64>().expect("controls")).expect("rollout");
    let score = dao_ensemble::exact::score::<dao_core::storage::Fixed<NV, NK>>(
        &problem,
        ws.positions(),
        &model,
        &z0_rows,
        n,
        2,
    )
    .expect("score");

    let mut reference = reference_problem(&c, p0, 0.5);
    let grid = dao_reference::Grid::new(c.nx, c.ny, c.origin, c.spacing).expect("grid");
    let t = DMatrix::from_diagonal(&DVector::from_vec(c.t.clone()));
    reference.field =
        dao_reference::Field::new(grid.positions(), a, DMatrix::zeros(n, n), reference.field.p0.clone(), t)
            .expect("field");
    let u: Vec<Vec<Vec<f64>>> = c.controls.iter().map(|v| v.iter().map(|e| e.to_vec()).collect()).collect();
    let dense = reference.evaluate(&u).expect("reference evaluation");
    let rel = (score.trace - dense.trace_term).abs() / dense.trace_term;
    let map =
        score.forecast.iter().zip(&dense.forecast_variance).map(|(x, y)| (x - y).abs() / y.abs()).fold(0.0, f64::max);
    println!(
        "exact scorer {:.17e} vs Joseph form {:.17e}: relative {rel:.2e}, map {map:.2e}",
        score.trace, dense.trace_term
    );
    assert!(rel < 1e-10 && map < 1e-10, "trace {rel:e}, map {map:e}");
}

//! Gradient, closed-form and bad-input tests of the reference.

use nalgebra::{DMatrix, DVector};

use crate::*;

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
        .map(|v| (0..p.horizon).map(|_| (0..v.dynamics.control_dim()).map(|_| scale * g.next()).collect()).collect())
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

/// The per-cell recursion of docs/math.md sections 1 and 2 with a time-varying `a_{k,j}`, written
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
                assert!((fd - ga).abs() <= 1e-8 * (1.0 + ga.abs()), "{m:?} {pos:?} {z:?} axis {axis}: {fd} vs {ga}");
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
    let expect = [1.0 + 0.3 * 1.5 * 0.7f64.cos(), -2.0 + 0.3 * 1.5 * 0.7f64.sin(), 0.7 - 0.3 * 0.9, 1.5 + 0.3 * 0.4];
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

#[test]
fn the_whole_covariances_carry_the_evaluations_diagonals() {
    // The same filter run twice: `covariances` keeps P+_k whole, `evaluate` its diagonal.
    let p = advection_problem();
    let u = random_controls(&p, 0.5, 11);
    let whole = p.covariances(&u).unwrap();
    let e = p.evaluate(&u).unwrap();
    assert_eq!(whole.len(), e.posterior_variance.len());
    for (pk, diag) in whole.iter().zip(&e.posterior_variance) {
        assert_eq!(pk.nrows(), diag.len());
        for (j, d) in diag.iter().enumerate() {
            assert_eq!(pk[(j, j)].to_bits(), d.to_bits(), "cell {j}");
        }
        assert!((pk - pk.transpose()).amax() <= 1e-15 * pk.amax(), "symmetric");
    }
}

//! Closed-form checks of the forward pass and of the gradient, and the paper preset's mirror
//! symmetry.

use dao_core::controls::Controls;
use dao_core::preset::{Prior, arc_controls, paper};
use dao_core::problem::Problem;
use dao_core::workspace::Workspace;
use dao_tests::{Case, NV, cost_and_gradient};

/// With `w = 0` the information form telescopes:
/// `1/p+_K = a^-2K / p0 + sum_{k=1..K} a^-2(K-k) rho_k`, and `pF = a^2(F-K) p+_K`.
/// The positions are propagated here by hand from the zero-order-hold formulas of docs/math.md
/// section 9, independently of the core's rollout.
#[test]
fn information_form_closed_form_with_no_process_noise() {
    let mut case = Case::random(11, 6, 5, 2, 9, 14);
    case.w.iter_mut().for_each(|w| *w = 0.0);
    let arrays = case.arrays::<f64>();
    let problem = case.problem(&arrays).unwrap();
    let (cost, _) = cost_and_gradient::<f64, 4>(&problem, &case.controls().unwrap()).unwrap();

    // Positions at steps 1..=K per vehicle.
    let positions: Vec<Vec<[f64; 2]>> = case
        .vehicles
        .iter()
        .zip(&case.controls)
        .map(|(v, u)| {
            let e = (-v.dt).exp();
            let mut q = v.initial;
            u.iter()
                .map(|uk| {
                    for (axis, ua) in [(0, uk[0]), (2, uk[1])] {
                        let (x, xd) = (q[axis], q[axis + 1]);
                        q[axis] = x + (1.0 - e) * xd + (v.dt - (1.0 - e)) * ua;
                        q[axis + 1] = e * xd + (1.0 - e) * ua;
                    }
                    [q[0], q[2]]
                })
                .collect()
        })
        .collect();
    let (k_steps, f) = (case.steps as i32, case.forecast as i32);
    let mut trace = 0.0;
    for j in 0..case.nx * case.ny {
        let z = [
            case.origin[0] + (j % case.nx) as f64 * case.spacing[0],
            case.origin[1] + (j / case.nx) as f64 * case.spacing[1],
        ];
        let a = case.a[j];
        let mut inv = a.powi(-2 * k_steps) / case.p0[j];
        for k in 1..=k_steps {
            let rho: f64 = case
                .vehicles
                .iter()
                .zip(&positions)
                .map(|(v, pos)| {
                    let p = pos[(k - 1) as usize];
                    let d2 = (p[0] - z[0]).powi(2) + (p[1] - z[1]).powi(2);
                    1.0 / (v.beta / 2.0 * (d2 + v.eps))
                })
                .sum();
            inv += a.powi(-2 * (k_steps - k)) * rho;
        }
        trace += case.t[j] * a.powi(2 * (f - k_steps)) / inv;
    }
    let effort: f64 = case
        .vehicles
        .iter()
        .zip(&case.controls)
        .map(|(v, u)| u.iter().map(|e| 0.5 * v.qu * (e[0] * e[0] + e[1] * e[1])).sum::<f64>())
        .sum();
    assert!((cost.trace - trace).abs() <= 1e-12 * trace, "{} vs {trace}", cost.trace);
    assert!((cost.effort - effort).abs() <= 1e-12 * effort);
}

/// Sensors so imprecise that they see nothing: `J = sum_j t_j (a_j^2F p0_j + w_j sum_{l<F} a_j^2l)
/// + effort`, and the gradient is `Qu u`.
#[test]
fn blind_sensors_leave_the_prior_and_the_effort_gradient() {
    let mut case = Case::random(12, 7, 9, 3, 12, 15);
    case.vehicles.iter_mut().for_each(|v| v.beta = 1e30);
    let arrays = case.arrays::<f64>();
    let problem = case.problem(&arrays).unwrap();
    let (cost, grad) = cost_and_gradient::<f64, 8>(&problem, &case.controls().unwrap()).unwrap();
    let f = case.forecast as i32;
    let trace: f64 = (0..case.a.len())
        .map(|j| {
            let a2 = case.a[j] * case.a[j];
            let noise: f64 = (0..f).map(|l| a2.powi(l)).sum::<f64>() * case.w[j];
            case.t[j] * (a2.powi(f) * case.p0[j] + noise)
        })
        .sum();
    assert!((cost.trace - trace).abs() <= 1e-12 * trace, "{} vs {trace}", cost.trace);
    for (i, v) in case.vehicles.iter().enumerate() {
        for (k, u) in case.controls[i].iter().enumerate() {
            for c in 0..2 {
                let expected = v.qu * u[c];
                assert!((grad[i][k][c] - expected).abs() <= 1e-12 * expected.abs().max(1e-3));
            }
        }
    }
}

/// The paper preset with the uniform prior is symmetric about the diagonal (the bump priors are
/// not) and the arc controls are mirror images, so vehicle 2's gradient is vehicle 1's with x
/// and y swapped, to rounding.
#[test]
fn mirrored_vehicles_get_mirrored_gradients() {
    for beta in [0.1, 1.0] {
        let problem: Problem<'_, f64, NV> = paper(Prior::Uniform, beta, 21, 40).unwrap();
        let mut u = Controls::empty();
        arc_controls(40, &mut u).unwrap();
        let mut grad = Controls::empty();
        let mut ws = Box::new(Workspace::<f64, NV, 64, 8>::new());
        ws.gradient(&problem, &u, &mut grad, Default::default()).unwrap();
        let scale = grad.max_abs();
        let mut worst = 0.0f64;
        for k in 0..40 {
            let (g1, g2) = (grad.get(0, k).unwrap(), grad.get(1, k).unwrap());
            worst = worst.max((g1[0] - g2[1]).abs()).max((g1[1] - g2[0]).abs());
        }
        assert!(worst <= 1e-12 * scale, "beta {beta}: mirror mismatch {worst:e} of {scale:e}");
        assert!(scale > 1e-3, "the gradient must not vanish");
    }
}

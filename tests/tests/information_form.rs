//! The sweep's information form (linear field, no process noise: `y = 1 / p` follows
//! `y_k = y_{k-1} / a^2 + rho_k`; docs/math.md section 4) against central finite differences and
//! against the variance form, on the random cases of `gradient.rs` with `w = 0`.
//!
//! The variance form is forced by a process noise of `1e-300`: it is far below one unit in the
//! last place of any prior variance of these cases (about `1e-17` at the smallest), so the two
//! forms compute the same mathematical recursion, and any difference is the rounding of their
//! different algebra.

use dao_tests::{Case, cost_and_gradient, cost_at};

/// `(seed, nx, ny, vehicles, K, F)`: one to three vehicles, `F = K` and `F > K`.
const CASES: [(u64, usize, usize, usize, usize, usize); 5] =
    [(11, 7, 9, 1, 12, 15), (12, 7, 9, 2, 12, 12), (13, 7, 9, 3, 12, 20), (14, 5, 4, 2, 8, 11), (15, 9, 7, 3, 10, 10)];

/// A random case of `gradient.rs` with every cell's process noise set to `w`.
fn case_with_noise(seed: u64, nx: usize, ny: usize, nv: usize, k: usize, f: usize, w: f64) -> Case {
    let mut case = Case::random(seed, nx, ny, nv, k, f);
    case.w.iter_mut().for_each(|x| *x = w);
    case
}

fn worst_relative(a: &[f64], b: &[f64], floor: f64) -> f64 {
    let scale = b.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    a.iter().zip(b).map(|(x, y)| (x - y).abs() / y.abs().max(floor * scale)).fold(0.0, f64::max)
}

#[test]
fn information_form_gradient_matches_central_differences() {
    for (seed, nx, ny, nv, k, f) in CASES {
        let case = case_with_noise(seed, nx, ny, nv, k, f, 0.0);
        let arrays = case.arrays::<f64>();
        let problem = case.problem(&arrays).unwrap();
        let (_, grad) = cost_and_gradient::<f64, 4>(&problem, &case.controls().unwrap()).unwrap();
        let (mut ad, mut fd) = (Vec::new(), Vec::new());
        for i in 0..nv {
            for step in 0..k {
                for c in 0..2 {
                    let h = 1e-5;
                    let (mut up, mut down) = (case.controls.clone(), case.controls.clone());
                    up[i][step][c] += h;
                    down[i][step][c] -= h;
                    let d =
                        (cost_at(&case, &arrays, &up).unwrap() - cost_at(&case, &arrays, &down).unwrap()) / (2.0 * h);
                    fd.push(d);
                    ad.push(grad[i][step][c]);
                }
            }
        }
        let err = worst_relative(&ad, &fd, 1e-3);
        println!("case {seed}: {} components, worst relative error {err:.3e}", ad.len());
        assert!(err < 1e-6, "case {seed}: worst relative error {err:e}");
    }
}

#[test]
fn information_form_agrees_with_the_variance_form() {
    let (mut worst_j, mut worst_g) = (0.0f64, 0.0f64);
    for (seed, nx, ny, nv, k, f) in CASES {
        let run = |w: f64| {
            let case = case_with_noise(seed, nx, ny, nv, k, f, w);
            let arrays = case.arrays::<f64>();
            let problem = case.problem(&arrays).unwrap();
            cost_and_gradient::<f64, 4>(&problem, &case.controls().unwrap()).unwrap()
        };
        let (ci, gi) = run(0.0);
        let (cv, gv) = run(1e-300);
        let rel_j = (ci.total - cv.total).abs() / cv.total.abs();
        let flat = |g: &Vec<Vec<[f64; 2]>>| g.iter().flatten().flatten().copied().collect::<Vec<f64>>();
        let rel_g = worst_relative(&flat(&gi), &flat(&gv), 1e-6);
        println!("case {seed}: J {:.17e} vs {:.17e} (relative {rel_j:.2e}), gradient {rel_g:.2e}", ci.total, cv.total);
        assert!(rel_j < 1e-13, "case {seed}: J relative {rel_j:e}");
        assert!(rel_g < 1e-11, "case {seed}: gradient relative {rel_g:e}");
        worst_j = worst_j.max(rel_j);
        worst_g = worst_g.max(rel_g);
    }
    println!("information vs variance form: worst J {worst_j:.2e}, worst gradient {worst_g:.2e}");
}

/// A grid where only some cells have process noise: blocks that mix both kinds run the variance
/// form, the others the information form, and the total still matches a run in the variance form
/// everywhere.
#[test]
fn mixed_blocks_agree_with_the_variance_form() {
    let (seed, nx, ny, nv, k, f) = (16, 9, 9, 2, 12, 14);
    let mut mixed = case_with_noise(seed, nx, ny, nv, k, f, 0.0);
    for (j, w) in mixed.w.iter_mut().enumerate() {
        if j % 11 == 3 {
            *w = 0.02;
        }
    }
    let mut variance = mixed.clone();
    variance.w.iter_mut().filter(|w| **w == 0.0).for_each(|w| *w = 1e-300);
    let run = |case: &Case| {
        let arrays = case.arrays::<f64>();
        let problem = case.problem(&arrays).unwrap();
        cost_and_gradient::<f64, 4>(&problem, &case.controls().unwrap()).unwrap()
    };
    let ((cm, gm), (cv, gv)) = (run(&mixed), run(&variance));
    let rel_j = (cm.total - cv.total).abs() / cv.total.abs();
    let flat = |g: &Vec<Vec<[f64; 2]>>| g.iter().flatten().flatten().copied().collect::<Vec<f64>>();
    let rel_g = worst_relative(&flat(&gm), &flat(&gv), 1e-6);
    assert!(rel_j < 1e-13 && rel_g < 1e-11, "J {rel_j:e}, gradient {rel_g:e}");
}

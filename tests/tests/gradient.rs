//! The adjoint gradient against central finite differences, and the two precisions against each
//! other, on small random problems (non-uniform `a, w, p0, t`, `F > K`, `w > 0`, 1 to 3
//! vehicles).

use dao_tests::{Case, cost_and_gradient, cost_at};

/// `(seed, nx, ny, vehicles, K, F)` of the random cases.
const CASES: [(u64, usize, usize, usize, usize, usize); 5] =
    [(1, 7, 9, 1, 12, 15), (2, 7, 9, 2, 12, 12), (3, 7, 9, 3, 12, 20), (4, 5, 4, 2, 8, 11), (5, 9, 7, 3, 10, 10)];

/// Largest relative error between `a` and `b` over components larger than
/// `floor * max|b|` (smaller ones are compared absolutely against that floor).
fn worst_relative(a: &[f64], b: &[f64], floor: f64) -> f64 {
    let scale = b.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    a.iter().zip(b).map(|(x, y)| (x - y).abs() / y.abs().max(floor * scale)).fold(0.0, f64::max)
}

#[test]
fn adjoint_gradient_matches_central_differences_in_f64() {
    let mut worst = 0.0f64;
    for (seed, nx, ny, nv, k, f) in CASES {
        let case = Case::random(seed, nx, ny, nv, k, f);
        let arrays = case.arrays::<f64>();
        let problem = case.problem(&arrays).unwrap();
        let (_, grad) = cost_and_gradient::<f64, 4>(&problem, &case.controls().unwrap()).unwrap();
        let mut ad = Vec::new();
        let mut fd = Vec::new();
        for i in 0..nv {
            for step in 0..k {
                for c in 0..2 {
                    let h = 1e-5;
                    let mut up = case.controls.clone();
                    up[i][step][c] += h;
                    let mut down = case.controls.clone();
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
        worst = worst.max(err);
    }
    println!("worst relative finite-difference error over all cases: {worst:.3e}");
}

#[test]
fn f32_agrees_with_f64() {
    let (mut worst_j, mut worst_g) = (0.0f64, 0.0f64);
    for (seed, nx, ny, nv, k, f) in CASES {
        let case = Case::random(seed, nx, ny, nv, k, f);
        let a64 = case.arrays::<f64>();
        let a32 = case.arrays::<f32>();
        let (c64, g64) = cost_and_gradient::<f64, 8>(&case.problem(&a64).unwrap(), &case.controls().unwrap()).unwrap();
        let (c32, g32) = cost_and_gradient::<f32, 8>(&case.problem(&a32).unwrap(), &case.controls().unwrap()).unwrap();
        let rel_j = (c32.total - c64.total).abs() / c64.total.abs();
        let flat = |g: &Vec<Vec<[f64; 2]>>| g.iter().flatten().flatten().copied().collect::<Vec<_>>();
        // Dominant components: at least 1% of the largest.
        let rel_g = worst_relative(&flat(&g32), &flat(&g64), 1e-2);
        println!("case {seed}: J rel {rel_j:.2e}, gradient rel {rel_g:.2e}");
        assert!(rel_j < 1e-4, "case {seed}: J relative error {rel_j:e}");
        assert!(rel_g < 1e-3, "case {seed}: gradient relative error {rel_g:e}");
        worst_j = worst_j.max(rel_j);
        worst_g = worst_g.max(rel_g);
    }
    println!("worst f32/f64 relative error: J {worst_j:.2e}, gradient {worst_g:.2e}");
}

#[test]
fn lane_count_changes_only_rounding() {
    let case = Case::random(7, 9, 7, 2, 10, 13);
    let arrays = case.arrays::<f64>();
    let problem = case.problem(&arrays).unwrap();
    let u = case.controls().unwrap();
    let (c1, g1) = cost_and_gradient::<f64, 1>(&problem, &u).unwrap();
    let (c8, g8) = cost_and_gradient::<f64, 8>(&problem, &u).unwrap();
    let (c3, g3) = cost_and_gradient::<f64, 16>(&problem, &u).unwrap();
    for (c, g) in [(c8, &g8), (c3, &g3)] {
        assert!((c.total - c1.total).abs() <= 1e-13 * c1.total.abs());
        let flat = |g: &Vec<Vec<[f64; 2]>>| g.iter().flatten().flatten().copied().collect::<Vec<_>>();
        assert!(worst_relative(&flat(g), &flat(&g1), 1e-6) < 1e-11);
    }
}

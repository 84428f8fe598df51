//! The ensemble filter (`dao_ensemble::filter`) over seeded runs: its spread matches its error.

use dao_ensemble::filter::{EnsembleFilter, Observations};
use dao_ensemble::{Current, Model};
use nalgebra::{DMatrix, DVector};
use rand::SeedableRng;
use rand::rngs::StdRng;
use rand_distr::{Distribution, StandardNormal};

/// Consistency over 300 seeded runs on a 6 x 6 grid, 10 steps each: the truth drawn from the
/// prior `N(mean0, P0)` (a smooth dense `P0`, factored by Cholesky, `m = n`: the exact factor)
/// and carried by the built-in advection-diffusion model with no process noise, the model the
/// filter forecasts with; a camera on a circle measures every cell each step,
/// `y = f + sqrt(r) nu`.
///
/// The interval: the filter is then the exact Kalman filter, whose final error is
/// `N(0, P_K)` with `P_K` fixed in advance (the covariances do not depend on the data), so the
/// whitened squared error `e^T P_K^-1 e` of a run is chi-square with as many degrees of freedom
/// as `P_K` has directions (those above rounding) and their sum over the independent runs
/// chi-square with 300 times that; Chernoff's bounds at
/// 0.0005 each side give an interval for the mean that holds with probability at least 99.9 %
/// (`dao_tests::chi_square_mean_interval`). The same runs through a filter that inflates its
/// anomalies by 1.05 every step (a wrong inflation: its covariance too large) fall outside it.
#[test]
fn the_ensemble_filters_spread_matches_its_error() {
    let (nx, ny, steps, runs) = (6usize, 6usize, 10usize, 300u64);
    let n = nx * ny;
    let spacing = [1.0, 1.0];
    let model = Model::new(nx, ny, spacing, Current::Uniform([0.3, -0.15]), 0.05).expect("model");
    let cells: Vec<[f64; 2]> = (0..n).map(|j| [(j % nx) as f64, (j / nx) as f64]).collect();
    let p0 = DMatrix::from_fn(n, n, |a, b| {
        let d2 = (cells[a][0] - cells[b][0]).powi(2) + (cells[a][1] - cells[b][1]).powi(2);
        1.5 * (-d2 / (2.0 * 2.0f64.powi(2))).exp() + if a == b { 0.05 } else { 0.0 }
    });
    let l = p0.clone().cholesky().expect("definite prior").l();
    let z0: Vec<f64> = (0..n * n).map(|i| l[(i / n, i % n)]).collect();
    let mean0: Vec<f64> = (0..n).map(|j| 0.5 * (j as f64 * 0.7).sin()).collect();
    let camera = dao_reference::SensorModel::camera(0.1, 0.05).expect("camera");
    // (sum of whitened squared errors, degrees of freedom) of the exact and the inflated filter.
    let (mut exact, mut inflated) = ((0.0, 0.0), (0.0, 0.0));
    for run in 0..runs {
        let mut rng = StdRng::seed_from_u64(5000 + run);
        let mut normal = || -> f64 { StandardNormal.sample(&mut rng) };
        let xi = DVector::from_iterator(n, (0..n).map(|_| normal()));
        let mut truth: Vec<f64> = (&l * xi).iter().zip(&mean0).map(|(d, m)| m + d).collect();
        let mut filters = [
            (EnsembleFilter::new(mean0.clone(), z0.clone(), n).expect("filter"), 1.0),
            (EnsembleFilter::new(mean0.clone(), z0.clone(), n).expect("filter"), 1.05),
        ];
        for k in 1..=steps {
            let mut next = vec![0.0; n];
            model.step(&truth, &mut next, 1).expect("truth step");
            truth = next;
            let angle = 0.6 * k as f64;
            let position = [2.5 + 2.0 * angle.cos(), 2.5 + 2.0 * angle.sin()];
            let rho: Vec<f64> = cells.iter().map(|&z| 1.0 / camera.noise(position, z)).collect();
            let b: Vec<f64> = (0..n).map(|j| rho[j] * (truth[j] + normal() / rho[j].sqrt())).collect();
            for (filter, lambda) in &mut filters {
                filter.predict(&model, *lambda).expect("predict");
                filter.assimilate(&Observations { information: &rho, weighted: &b }).expect("analysis");
            }
        }
        for ((filter, _), (sum, dof)) in filters.iter().zip([&mut exact, &mut inflated]) {
            // Whitened in P's eigenvectors: the model's diffusion leaves directions whose
            // variance is below rounding (their errors are rounding too), so only those above
            // 1e-9 of the largest count; P is the same in every run (it does not depend on the
            // data), so are they.
            let z = DMatrix::from_row_slice(n, n, filter.anomalies());
            let eigen = (&z * z.transpose()).symmetric_eigen();
            let top = eigen.eigenvalues.max();
            let e = DVector::from_iterator(n, filter.mean().iter().zip(&truth).map(|(m, t)| m - t));
            for (q, &s) in eigen.eigenvalues.iter().enumerate() {
                if s > 1e-9 * top {
                    *sum += eigen.eigenvectors.column(q).dot(&e).powi(2) / s;
                    *dof += 1.0;
                }
            }
        }
    }
    let (dof, dof_inflated) = (exact.1, inflated.1);
    let (lo, hi) = dao_tests::chi_square_mean_interval(dof, 0.0005);
    let (mean, wrong) = (exact.0 / dof, inflated.0 / dof_inflated);
    println!("{} of {n} directions above 1e-9 of the largest variance", dof / runs as f64);
    println!(
        "ensemble filter: mean whitened squared error {mean:.4} in [{lo:.4}, {hi:.4}]; inflated by 1.05: {wrong:.4}"
    );
    assert!(lo < mean && mean < hi, "mean {mean} outside [{lo}, {hi}]");
    assert!(!(lo < wrong && wrong < hi), "a filter inflating by 1.05 per step ({wrong}) must be caught");
}

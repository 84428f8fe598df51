//! The mission's field filter (`dao_core::filter`) on whole scenarios: the identity of
//! docs/math.md section 12 against the planner's own sweep, a dense float64 Kalman update
//! written here independently, consistency over seeded runs, and bad input.

// Cell loops index several per-cell arrays (filter, map, truth, dense matrices) by one cell
// number on purpose.
#![allow(clippy::needless_range_loop)]

use dao_core::Real;
use dao_core::controls::Controls;
use dao_core::dynamics::{Control, Dynamics, Linear, State};
use dao_core::error::{Error, MeasurementFault};
use dao_core::field::{Bump, CellValue, Field};
use dao_core::filter::{Filter, Measurement, Source};
use dao_core::grid::Grid;
use dao_core::optimize::{Settings, Silent};
use dao_core::plan::{Outcome, Planner};
use dao_core::problem::Problem;
use dao_core::sensor::{FixedSensor, Schedule, Sensor};
use dao_core::sweep::{BAND_CELLS, Maps};
use dao_core::vehicle::Vehicle;
use dao_core::workspace::Workspace;
use heapless::Vec as HVec;
use nalgebra::{DMatrix, DVector};
use rand::SeedableRng;
use rand::rngs::StdRng;
use rand_distr::{Distribution, StandardNormal};

const NV: usize = 2;
const NK: usize = 16;
/// Units in the last place by which a cell's filtered variance may differ from the sweep's.
const CELL_ULPS: f64 = 16.0;

/// Per-cell arrays of a test model, in `f64`, converted to the precision under test.
struct Arrays {
    a: Vec<f64>,
    w: Vec<f64>,
    t: Vec<f64>,
}

impl Arrays {
    /// Non-uniform `a` around 1, `w >= 0` and target weights on a grid of `cells` cells.
    fn new(cells: usize) -> Self {
        let a = (0..cells).map(|j| 0.98 + 0.05 * ((j * 7919) % 100) as f64 / 100.0).collect();
        let w = (0..cells).map(|j| 0.01 * ((j * 31) % 10) as f64 / 10.0).collect();
        let t = (0..cells).map(|j| if j % 30 >= 15 { 1.0 } else { 0.3 }).collect();
        Self { a, w, t }
    }

    fn to<T: Real>(v: &[f64]) -> Vec<T> {
        v.iter().map(|x| T::of_f64(*x)).collect()
    }
}

/// Two vehicles (a camera measuring every step, a probe every other step) and a fixed camera
/// every third step over a 30 x 25 grid (750 cells: two bands of the sweep), `K = F = 12`.
fn identity_problem<'a, T: Real>(a: &'a [T], w: &'a [T], t: &'a [T]) -> Problem<'a, T, NV> {
    let c = T::of_f64;
    let grid = Grid::new(30, 25, [T::ZERO; 2], [T::ONE; 2]).unwrap();
    let mut bumps = HVec::new();
    bumps.push(Bump { amplitude: c(2.0), center: [c(10.0), c(12.0)], width: c(4.0) }).unwrap();
    bumps.push(Bump { amplitude: c(1.0), center: [c(22.0), c(6.0)], width: c(3.0) }).unwrap();
    let field = Field {
        a: CellValue::Explicit(a),
        w: CellValue::Explicit(w),
        p0: CellValue::Bumps { base: c(0.5), bumps },
        t: CellValue::Explicit(t),
    };
    let dynamics = Dynamics::Linear(Linear::point_mass_with_drag(T::ONE).unwrap());
    let camera =
        Vehicle::new(dynamics, Sensor::camera(c(0.5), c(0.01)), State::new(c(5.0), T::ZERO, c(5.0), T::ZERO), T::ONE);
    let mut probe =
        Vehicle::new(dynamics, Sensor::probe(c(0.05), c(4.0)), State::new(c(20.0), T::ZERO, c(15.0), T::ZERO), T::ONE);
    probe.schedule = Schedule::Every { period: 2, offset: 1 };
    let fixed = FixedSensor {
        position: [c(15.0), c(20.0)],
        sensor: Sensor::camera(c(2.0), c(0.1)),
        schedule: Schedule::Every { period: 3, offset: 0 },
    };
    Problem::new(grid, field, 12, 12, HVec::from_slice(&[camera, probe]).unwrap())
        .unwrap()
        .with_fixed_sensors(HVec::from_slice(&[fixed]).unwrap())
        .unwrap()
}

/// Flies `positions` (the rollout of a plan, `[i][k - 1]`) with the filter: predict, then the
/// variance-only update with every sensor scheduled at step `k`, for `k = 1..=K`.
fn fly<T: Real>(problem: &Problem<'_, T, NV>, positions: &[[[T; 2]; NK]; NV], filter: &mut Filter<'_, T>) {
    for k in 1..=problem.steps() {
        filter.predict(problem).unwrap();
        let mut sources = Vec::new();
        for (i, v) in problem.fleet().iter().enumerate() {
            if v.schedule.active(k) {
                sources.push(Source::Carried { sensor: v.sensor, position: positions[i][k - 1] });
            }
        }
        for (f, s) in problem.fixed_sensors().iter().enumerate() {
            if s.schedule.active(k) {
                sources.push(Source::Fixed(f));
            }
        }
        filter.assimilate_variance(problem, &sources).unwrap();
    }
}

/// The identity in precision `T`: returns the largest relative gap between the filter's
/// weighted variance and the plan's trace term over the evaluations compared.
fn identity<T: Real>() -> f64 {
    let arrays = Arrays::new(750);
    let (a, w, t) = (Arrays::to::<T>(&arrays.a), Arrays::to::<T>(&arrays.w), Arrays::to::<T>(&arrays.t));
    let problem = identity_problem(&a, &w, &t);
    let cells = problem.grid().cells();
    assert!(cells > BAND_CELLS, "the grid must span more than one band");

    // One plan: a few planner iterations from constant pushes.
    let mut initial = Controls::<T, NV, NK>::zeros(2, 12).unwrap();
    for k in 0..12 {
        initial.set(0, k, Control::new(T::of_f64(0.3), T::of_f64(0.2))).unwrap();
        initial.set(1, k, Control::new(T::of_f64(-0.2), T::of_f64(0.1))).unwrap();
    }
    let mut planner = Box::new(Planner::<T, NV, NK, 4, 4>::new());
    let mut polls = 0;
    let mut budget = || {
        polls += 1;
        polls > 40
    };
    let out: Outcome<T, 16> =
        planner.plan_with(&problem, &initial, &[], &Settings::default(), &mut budget, &mut Silent).unwrap();
    assert!(out.cost.total < out.initial.total, "the planner must have moved the plan");
    let plan = planner.best().clone();

    let u = T::default_epsilon().as_f64() / 2.0;
    let mut worst: f64 = 0.0;
    let mut compare = |cost: dao_core::workspace::Cost<T>, map: &[T], positions: &[[[T; 2]; NK]; NV], lanes: usize| {
        let (mut e, mut p) = (vec![T::ZERO; cells], vec![T::ZERO; cells]);
        let mut filter = Filter::prior(&problem, &mut e, &mut p).unwrap();
        fly(&problem, positions, &mut filter);
        // Per cell: the same recursion, with the sensors' information summed in a different
        // order (the sweep folds the cameras into one fraction, the filter adds them one by
        // one), so the same value to a few units in the last place.
        for j in 0..cells {
            let (f, m) = (filter.variance()[j].as_f64(), map[j].as_f64());
            assert!(
                (f - m).abs() <= CELL_ULPS * u * m.abs(),
                "{} B = {lanes}: cell {j}: filter {f} vs sweep {m}: {:.1} ulp",
                T::NAME,
                (f - m).abs() / (u * m.abs())
            );
        }
        // The sum over cells: the sweep adds lanes pairwise, blocks and bands in order, the filter
        // in cell order; both sum the same n non-negative terms, each within (n - 1) u of the
        // exact sum. Cost::trace is then (trace + effort) - effort: two more roundings of at most
        // u (trace + effort) each.
        let weighted = filter.weighted_variance(&problem).unwrap().as_f64();
        let (trace, effort) = (cost.trace.as_f64(), cost.effort.as_f64());
        let bound = 2.0 * (cells as f64 - 1.0) * u * trace + 2.0 * u * (trace + effort) + CELL_ULPS * u * trace;
        let gap = (weighted - trace).abs();
        assert!(
            gap <= bound,
            "{} B = {lanes}: filter {weighted} vs plan {trace}: gap {gap:e} > bound {bound:e}",
            T::NAME
        );
        worst = worst.max(gap / trace);
    };
    let mut map = vec![T::ZERO; cells];
    let mut ws1 = Box::new(Workspace::<T, NV, NK, 1>::new());
    let cost = ws1.evaluate(&problem, &plan, Maps { forecast: Some(&mut map), sensitivity: None }).unwrap();
    compare(cost, &map, ws1.positions(), 1);
    let mut ws4 = Box::new(Workspace::<T, NV, NK, 4>::new());
    let cost = ws4.evaluate(&problem, &plan, Maps { forecast: Some(&mut map), sensitivity: None }).unwrap();
    assert_eq!(cost, out.cost, "the planner's own cost of its best plan");
    compare(cost, &map, ws4.positions(), 4);
    worst
}

/// docs/math.md section 12: no disturbance, a linear field (with process noise), one plan
/// flown whole, with a probe on every other step and a fixed camera on every third. The
/// filter's variances are the sweep's `p+_K` within [`CELL_ULPS`] units in the last place, for 1
/// and 4 sweep lanes (the same recursion; the sweep sums the cameras' information as one
/// fraction, docs/math.md section 5, the filter one camera at a time). Its weighted variance is
/// the plan's trace term within `2 (n - 1) u trace + 2 u (trace + effort) + CELL_ULPS u trace`
/// (`u` the unit roundoff, `n = 750` cells): the sweep and the filter sum the n non-negative
/// terms in different orders (lanes pairwise, blocks and bands in order, against cell order),
/// each within `(n - 1) u` of the exact sum, `Cost::trace` is `(trace + effort) - effort`, two
/// more roundings, and the terms themselves differ by the per-cell bound. Measured: about
/// 1e-15 relative in f64 and 3e-7 in f32.
#[test]
fn flying_a_plan_gives_its_predicted_trace_f64_and_f32() {
    let gap64 = identity::<f64>();
    let gap32 = identity::<f32>();
    println!("largest relative gap: f64 {gap64:e}, f32 {gap32:e}");
    assert!(gap64 < 1e-13 && gap32 < 1e-4);
}

/// The dense Kalman filter with `n x n` covariance and all sensors stacked (`H = [I; I; ..]`):
/// `P- = A P A^T + W`, `f- = A f`, then `S = H P- H^T + R`, `G = P- H^T S^-1`,
/// `f+ = f- + G (y - H f-)`, `P+ = P- - G H P-`.
struct Dense {
    f: DVector<f64>,
    p: DMatrix<f64>,
}

impl Dense {
    fn predict(&mut self, a: &[f64], w: &[f64]) {
        let am = DMatrix::from_diagonal(&DVector::from_column_slice(a));
        self.f = &am * &self.f;
        self.p = &am * &self.p * am.transpose() + DMatrix::from_diagonal(&DVector::from_column_slice(w));
    }

    /// `r[i][j]`: noise variance of sensor `i` at cell `j`; `y[i][j]` its value.
    fn update(&mut self, r: &[Vec<f64>], y: &[Vec<f64>]) {
        let (n, m) = (self.f.len(), r.len());
        let mut h = DMatrix::zeros(m * n, n);
        for i in 0..m {
            for j in 0..n {
                h[(i * n + j, j)] = 1.0;
            }
        }
        let rm = DMatrix::from_diagonal(&DVector::from_iterator(m * n, r.iter().flatten().copied()));
        let yv = DVector::from_iterator(m * n, y.iter().flatten().copied());
        let s = &h * &self.p * h.transpose() + rm;
        let gain = &self.p * h.transpose() * s.try_inverse().unwrap();
        self.f = &self.f + &gain * (yv - &h * &self.f);
        self.p = &self.p - &gain * &h * &self.p;
    }
}

/// The filter against the dense float64 Kalman update on a 4 x 3 grid: three carried sensors
/// (two cameras, a probe) and a fixed camera, four steps with random positions and values, one
/// cell with `p0 = w = 0`. Mean and variance agree to 1e-10 relative, and the dense
/// covariance stays diagonal (off-diagonal entries 0 to 1e-14), which is the diagonal model's
/// premise.
#[test]
fn filter_matches_a_dense_kalman_update() {
    let mut rng = dao_tests::Rng::new(2024);
    let (nx, ny) = (4, 3);
    let n = nx * ny;
    let a: Vec<f64> = (0..n).map(|_| rng.range(0.9, 1.1)).collect();
    let mut w: Vec<f64> = (0..n).map(|_| rng.range(0.0, 0.05)).collect();
    let mut p0: Vec<f64> = (0..n).map(|_| rng.range(0.2, 2.0)).collect();
    let (w5, p5) = (&mut w[5], &mut p0[5]);
    *w5 = 0.0;
    *p5 = 0.0;
    let t = vec![1.0; n];
    let grid = Grid::<f64>::new(nx, ny, [0.5, -1.0], [1.0, 1.5]).unwrap();
    let field = Field {
        a: CellValue::Explicit(&a),
        w: CellValue::Explicit(&w),
        p0: CellValue::Explicit(&p0),
        t: CellValue::Explicit(&t),
    };
    let fixed = FixedSensor { position: [1.5, 2.5], sensor: Sensor::camera(1.5, 0.2), schedule: Schedule::default() };
    let model = Problem::<f64, NV>::new(grid, field, 4, 4, HVec::new())
        .unwrap()
        .with_fixed_sensors(HVec::from_slice(std::slice::from_ref(&fixed)).unwrap())
        .unwrap();
    let mut e: Vec<f64> = (0..n).map(|_| rng.range(-1.0, 1.0)).collect();
    let mut p = p0.clone();
    let mut dense =
        Dense { f: DVector::from_column_slice(&e), p: DMatrix::from_diagonal(&DVector::from_column_slice(&p0)) };
    let mut filter = Filter::new(&mut e, &mut p).unwrap();
    let sensors = [Sensor::camera(0.3, 0.05), Sensor::camera(1.0, 0.01), Sensor::probe(0.1, 1.2)];
    let mut worst: f64 = 0.0;
    for _step in 0..4 {
        filter.predict(&model).unwrap();
        dense.predict(&a, &w);
        let mut sources: Vec<Source<f64>> = sensors
            .iter()
            .map(|s| Source::Carried { sensor: *s, position: [rng.range(0.0, 4.0), rng.range(-1.0, 3.0)] })
            .collect();
        sources.push(Source::Fixed(0));
        let y: Vec<Vec<f64>> = sources.iter().map(|_| (0..n).map(|_| rng.range(-2.0, 2.0)).collect()).collect();
        let r: Vec<Vec<f64>> = sources
            .iter()
            .map(|s| {
                let (sensor, pos) = match s {
                    Source::Carried { sensor, position } => (*sensor, *position),
                    Source::Fixed(_) => (fixed.sensor, fixed.position),
                };
                (0..n)
                    .map(|j| {
                        let z = model.grid().position(j);
                        sensor.variance((pos[0] - z[0]).powi(2) + (pos[1] - z[1]).powi(2))
                    })
                    .collect()
            })
            .collect();
        let measurements: Vec<Measurement<'_, f64>> =
            sources.iter().zip(&y).map(|(s, v)| Measurement { source: *s, values: v }).collect();
        filter.assimilate(&model, &measurements).unwrap();
        dense.update(&r, &y);
        for j in 0..n {
            let (pd, fd) = (dense.p[(j, j)], dense.f[j]);
            let (pf, ff) = (filter.variance()[j], filter.estimate()[j]);
            let rel_p = (pf - pd).abs() / pd.abs().max(f64::MIN_POSITIVE);
            let rel_f = (ff - fd).abs() / fd.abs().max(1e-3);
            if j == 5 {
                assert_eq!(pf, 0.0, "p- = 0 stays 0");
                assert!(pd.abs() <= 1e-15);
            } else {
                assert!(rel_p <= 1e-10, "cell {j}: variance {pf} vs dense {pd}");
                worst = worst.max(rel_p);
            }
            assert!(rel_f <= 1e-10, "cell {j}: estimate {ff} vs dense {fd}");
            worst = worst.max(rel_f);
            for i in 0..n {
                if i != j {
                    assert!(dense.p[(i, j)].abs() <= 1e-14, "dense P stays diagonal");
                }
            }
        }
    }
    println!("largest relative difference to the dense update: {worst:e}");
}

/// Filter consistency over 300 seeded runs on a 10 x 10 grid, 15 steps each: the truth
/// `f_0 ~ N(fhat_0, p0)`, `f_{k+1} = a f_k + sqrt(w) xi`, measurements `y = f + sqrt(r) nu` from
/// a camera on a circle, a probe on a line and a fixed camera every other step.
///
/// The interval: for a linear Gaussian model whose filter is exact, the final error of each cell
/// is `N(0, p_j)` with `p_j` fixed in advance (the variances do not depend on the data), and the
/// cells and runs are independent (independent draws per cell, a diagonal model), so the sum of
/// the `N = 30,000` normalised squared errors is chi-square with N degrees of freedom. The
/// Chernoff bounds `P(X >= (1 + d) N) <= ((1 + d) e^-d)^(N/2)` and
/// `P(X <= (1 - d) N) <= ((1 - d) e^d)^(N/2)`, each set to 0.0005, give an interval for the mean
/// that holds with probability at least 99.9 % (about [0.968, 1.033]; the normal approximation
/// would give +- 0.027). The share of errors within 2 sigma is checked against
/// `P(|Z| <= 2) = 0.9545` with Hoeffding's bound at the same level (+- 0.011). A filter whose
/// variances were 10 % too large is shown to fall outside the interval.
#[test]
fn filter_is_consistent_over_seeded_runs() {
    let (nx, ny, runs, steps) = (10usize, 10usize, 300usize, 15usize);
    let n = nx * ny;
    let mut setup = dao_tests::Rng::new(77);
    let a: Vec<f64> = (0..n).map(|_| setup.range(0.9, 1.05)).collect();
    let w: Vec<f64> = (0..n).map(|_| setup.range(0.01, 0.1)).collect();
    let p0: Vec<f64> = (0..n).map(|_| setup.range(0.5, 2.0)).collect();
    let fhat0: Vec<f64> = (0..n).map(|_| setup.range(-1.0, 1.0)).collect();
    let t = vec![1.0; n];
    let grid = Grid::<f64>::new(nx, ny, [0.0; 2], [1.0; 2]).unwrap();
    let field = Field {
        a: CellValue::Explicit(&a),
        w: CellValue::Explicit(&w),
        p0: CellValue::Explicit(&p0),
        t: CellValue::Explicit(&t),
    };
    let fixed = FixedSensor {
        position: [0.0, 9.0],
        sensor: Sensor::camera(2.0, 0.5),
        schedule: Schedule::Every { period: 2, offset: 0 },
    };
    let model = Problem::<f64, NV>::new(grid, field, 4, 4, HVec::new())
        .unwrap()
        .with_fixed_sensors(HVec::from_slice(std::slice::from_ref(&fixed)).unwrap())
        .unwrap();
    let camera = Sensor::camera(1.0, 0.5);
    let probe = Sensor::probe(0.2, 2.0);
    let (mut sum_nees, mut inside, mut count) = (0.0, 0usize, 0usize);
    let mut sum_scaled = 0.0;
    for run in 0..runs {
        let mut rng = StdRng::seed_from_u64(1000 + run as u64);
        let mut normal = || -> f64 { StandardNormal.sample(&mut rng) };
        let mut truth: Vec<f64> = (0..n).map(|j| fhat0[j] + p0[j].sqrt() * normal()).collect();
        let (mut e, mut p) = (fhat0.clone(), p0.clone());
        let mut filter = Filter::new(&mut e, &mut p).unwrap();
        for k in 1..=steps {
            for j in 0..n {
                truth[j] = a[j] * truth[j] + w[j].sqrt() * normal();
            }
            filter.predict(&model).unwrap();
            let th = 0.4 * k as f64;
            let mut sources = vec![
                Source::Carried { sensor: camera, position: [4.5 + 3.0 * th.cos(), 4.5 + 3.0 * th.sin()] },
                Source::Carried { sensor: probe, position: [0.6 * k as f64, 2.0] },
            ];
            if fixed.schedule.active(k) {
                sources.push(Source::Fixed(0));
            }
            let values: Vec<Vec<f64>> = sources
                .iter()
                .map(|s| {
                    let (sensor, pos) = match s {
                        Source::Carried { sensor, position } => (*sensor, *position),
                        Source::Fixed(_) => (fixed.sensor, fixed.position),
                    };
                    (0..n)
                        .map(|j| {
                            let z = model.grid().position(j);
                            let r = sensor.variance((pos[0] - z[0]).powi(2) + (pos[1] - z[1]).powi(2));
                            truth[j] + r.sqrt() * normal()
                        })
                        .collect()
                })
                .collect();
            let measurements: Vec<Measurement<'_, f64>> =
                sources.iter().zip(&values).map(|(s, v)| Measurement { source: *s, values: v }).collect();
            filter.assimilate(&model, &measurements).unwrap();
        }
        let metrics = filter.metrics(&model, &truth).unwrap();
        assert_eq!(metrics.cells, n);
        for j in 0..n {
            let err = filter.estimate()[j] - truth[j];
            let nees = err * err / filter.variance()[j];
            sum_nees += nees;
            sum_scaled += nees / 1.1;
            inside += usize::from(err.abs() <= 2.0 * filter.variance()[j].sqrt());
            count += 1;
        }
    }
    let nn = count as f64;
    let (lo, hi) = dao_tests::chi_square_mean_interval(nn, 0.0005);
    let mean = sum_nees / nn;
    let share = inside as f64 / nn;
    let half = ((1.0f64 / 0.0005).ln() / (2.0 * nn)).sqrt();
    let expected_share = 0.954_499_736_103_641_6;
    println!("mean NEES {mean:.4} in [{lo:.4}, {hi:.4}]; 2-sigma share {share:.4} in {expected_share:.4} +- {half:.4}");
    assert!(lo < mean && mean < hi, "mean NEES {mean} outside [{lo}, {hi}]");
    assert!((share - expected_share).abs() < half, "2-sigma share {share}");
    let scaled = sum_scaled / nn;
    assert!(!(lo < scaled && scaled < hi), "a 10 % too large variance ({scaled}) must be caught");
}

/// Bad input names what is wrong and leaves the filter exactly as it was.
#[test]
fn bad_input_changes_nothing() {
    let arrays = Arrays::new(750);
    let problem = identity_problem::<f64>(&arrays.a, &arrays.w, &arrays.t);
    let cells = problem.grid().cells();
    let (mut e, mut p) = (vec![0.0; cells], vec![0.0; cells]);
    let mut filter = Filter::prior(&problem, &mut e, &mut p).unwrap();
    filter.predict(&problem).unwrap();
    let (e0, p0) = (filter.estimate().to_vec(), filter.variance().to_vec());
    let same = |f: &Filter<'_, f64>| {
        f.estimate().iter().zip(&e0).all(|(a, b)| a.to_bits() == b.to_bits())
            && f.variance().iter().zip(&p0).all(|(a, b)| a.to_bits() == b.to_bits())
    };
    let camera = Source::Carried { sensor: Sensor::camera(0.5, 0.01), position: [3.0, 4.0] };
    let good = vec![1.0; cells];
    let mut bad = good.clone();
    bad[37] = f64::NAN;

    let err = filter
        .assimilate(
            &problem,
            &[Measurement { source: camera, values: &good }, Measurement { source: Source::Fixed(0), values: &bad }],
        )
        .unwrap_err();
    assert_eq!(err.to_string(), "measurements[1][37]: must be finite, got NaN");
    assert!(same(&filter));

    let err = filter.assimilate(&problem, &[Measurement { source: camera, values: &good[..cells - 1] }]).unwrap_err();
    assert_eq!(
        err,
        Error::Measurement { index: 0, fault: MeasurementFault::Length { expected: cells, got: cells - 1 } }
    );
    assert!(same(&filter));

    let err = filter.assimilate_variance(&problem, &[camera, Source::Fixed(4)]).unwrap_err();
    assert_eq!(err.to_string(), "measurements[1]: fixed sensor 4 does not exist (the problem has 1)");
    assert!(same(&filter));

    let lost = Source::Carried { sensor: Sensor::camera(0.5, 0.01), position: [f64::INFINITY, 4.0] };
    let err = filter.assimilate_variance(&problem, &[lost]).unwrap_err();
    assert_eq!(err.to_string(), "measurements[0].position[0]: must be finite, got inf");
    assert!(same(&filter));

    // Values so large that the update overflows: found before anything is written.
    let huge = vec![f64::MAX; cells];
    let err = filter.assimilate(&problem, &[Measurement { source: camera, values: &huge }]).unwrap_err();
    assert_eq!(err, Error::NonFiniteResult { stage: "filter update" });
    assert!(same(&filter));

    // A grid of another size.
    let small = dao_core::preset::paper::<f64, NV>(dao_core::preset::Prior::Uniform, 0.1, 11, 4).unwrap();
    assert!(matches!(filter.predict(&small), Err(Error::SizeMismatch { .. })));
    assert!(matches!(filter.assimilate_variance(&small, &[camera]), Err(Error::SizeMismatch { .. })));
    assert!(same(&filter));

    // A prediction that overflows in a late cell leaves the early cells untouched too.
    let late = (0..cells).rev().find(|j| arrays.a[*j] > 1.0).unwrap();
    assert!(late > cells / 2);
    let (mut e2, mut p2) = (vec![0.0; cells], vec![1.0; cells]);
    p2[late] = f64::MAX;
    let mut big = Filter::new(&mut e2, &mut p2).unwrap();
    assert_eq!(big.predict(&problem), Err(Error::NonFiniteResult { stage: "filter prediction" }));
    assert!(big.variance().iter().enumerate().all(|(j, v)| *v == if j == late { f64::MAX } else { 1.0 }));
}

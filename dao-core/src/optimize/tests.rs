//! Tests of the optimisers on small array vectors: quadratics, Rosenbrock, bounds, budgets,
//! limits, determinism and memory.

use super::*;
use crate::error::{Error, Location};

/// A test vector: up to `N` entries, exposed as two chunks (the halves) to exercise chunking.
#[derive(Debug, Clone, PartialEq)]
struct Arr<T, const N: usize> {
    len: usize,
    v: [T; N],
}

impl<T: Real, const N: usize> Arr<T, N> {
    fn of(values: &[T]) -> Self {
        let mut a = Self::EMPTY;
        a.len = values.len();
        a.v[..values.len()].copy_from_slice(values);
        a
    }
    fn filled(len: usize, value: T) -> Self {
        let mut a = Self::EMPTY;
        a.len = len;
        a.v[..len].fill(value);
        a
    }
    fn s(&self) -> &[T] {
        &self.v[..self.len]
    }
}

impl<T: Real, const N: usize> Vector for Arr<T, N> {
    type Scalar = T;
    const EMPTY: Self = Self { len: 0, v: [T::ZERO; N] };

    fn chunks(&self) -> impl Iterator<Item = &[T]> {
        let (a, b) = self.v[..self.len].split_at(self.len / 2);
        [a, b].into_iter()
    }
    fn chunks_mut(&mut self) -> impl Iterator<Item = &mut [T]> {
        let h = self.len / 2;
        let (a, b) = self.v[..self.len].split_at_mut(h);
        [a, b].into_iter()
    }
    fn copy_from(&mut self, other: &Self) {
        self.len = other.len;
        self.v[..other.len].copy_from_slice(&other.v[..other.len]);
    }
}

type V10 = Arr<f64, 10>;

/// Wraps a function `f(x, g) -> value` on slices: counts evaluations, remembers the lowest
/// value and where, and asserts that every point is inside the box.
struct Probe<T, const N: usize, F> {
    f: F,
    evaluations: usize,
    lowest: Option<(T, Arr<T, N>)>,
    bounds: Option<(Arr<T, N>, Arr<T, N>)>,
}

fn probe<T: Real, const N: usize, F: FnMut(&[T], &mut [T]) -> T>(f: F) -> Probe<T, N, F> {
    Probe { f, evaluations: 0, lowest: None, bounds: None }
}

impl<T: Real, const N: usize, F: FnMut(&[T], &mut [T]) -> T> Objective<Arr<T, N>> for Probe<T, N, F> {
    fn evaluate(&mut self, x: &Arr<T, N>, grad: &mut Arr<T, N>) -> crate::Result<T> {
        self.evaluations += 1;
        if let Some((lo, hi)) = &self.bounds {
            for ((&v, &l), &h) in x.s().iter().zip(lo.s()).zip(hi.s()) {
                assert!(l <= v && v <= h, "evaluated outside the box: {v} not in [{l}, {h}]");
            }
        }
        grad.copy_from(x);
        let value = (self.f)(x.s(), &mut grad.v[..x.len]);
        if value.is_finite() && self.lowest.as_ref().is_none_or(|(low, _)| value < *low) {
            self.lowest = Some((value, x.clone()));
        }
        Ok(value)
    }
}

/// `f = 1/2 (x - c)' A (x - c)` with `A = Q D Q'`, `Q = I - 2 v v' / v'v` and `D` log-spaced in
/// `[1, 100]` (condition 100).
fn quadratic(n: usize, c: [f64; 10]) -> impl FnMut(&[f64], &mut [f64]) -> f64 {
    move |x: &[f64], g: &mut [f64]| {
        let v: [f64; 10] = core::array::from_fn(|i| 1.0 + (i as f64) * 0.37);
        let vv: f64 = v[..n].iter().map(|a| a * a).sum();
        let e: [f64; 10] = core::array::from_fn(|i| if i < n { x[i] - c[i] } else { 0.0 });
        // q = Q' e, then D q, then Q (D q)
        let ve: f64 = (0..n).map(|i| v[i] * e[i]).sum();
        let mut q: [f64; 10] = core::array::from_fn(|i| e[i] - 2.0 * v[i] * ve / vv);
        let mut value = 0.0;
        for (i, qi) in q.iter_mut().enumerate().take(n) {
            let d = 100f64.powf(i as f64 / (n as f64 - 1.0));
            value += 0.5 * d * *qi * *qi;
            *qi *= d;
        }
        let vq: f64 = (0..n).map(|i| v[i] * q[i]).sum();
        for i in 0..n {
            g[i] = q[i] - 2.0 * v[i] * vq / vv;
        }
        value
    }
}

/// The extended Rosenbrock function (More, Garbow and Hillstrom no. 21): minimum 0 at all ones.
fn rosenbrock<T: Real>(x: &[T], g: &mut [T]) -> T {
    let (one, two, h) = (T::ONE, T::of_f64(2.0), T::of_f64(100.0));
    let mut value = T::ZERO;
    for i in (0..x.len()).step_by(2) {
        let (a, b) = (x[i], x[i + 1]);
        let (u, w) = (b - a * a, one - a);
        value += h * u * u + w * w;
        g[i] = -two * two * h * a * u - two * w;
        g[i + 1] = two * h * u;
    }
    value
}

fn standard_start<T: Real, const N: usize>(n: usize) -> Arr<T, N> {
    let mut x = Arr::filled(n, T::ONE);
    for i in (0..n).step_by(2) {
        x.v[i] = T::of_f64(-1.2);
    }
    x
}

fn tight(method: Method) -> Settings<f64> {
    let mut s = Settings::with_method(method);
    s.stopping.gradient_abs = 1e-10;
    s.stopping.gradient_rel = 0.0;
    s.stopping.decrease_window = 0;
    s.stopping.max_iterations = 20_000;
    s.stopping.max_evaluations = 100_000;
    s
}

fn run<F: FnMut(&[f64], &mut [f64]) -> f64, const H: usize>(
    opt: &mut Optimizer<V10, 8>,
    p: &mut Probe<f64, 10, F>,
    x0: &V10,
    bounds: Option<(&V10, &V10)>,
    settings: &Settings<f64>,
) -> Report<f64, H> {
    opt.minimize(p, x0, bounds, settings, &mut Unlimited, &mut Silent).unwrap()
}

fn dist(x: &[f64], y: &[f64]) -> f64 {
    x.iter().zip(y).map(|(a, b)| (a - b) * (a - b)).sum::<f64>().sqrt()
}

const METHODS: [Method; 3] = [Method::Lbfgs, Method::ConjugateGradient, Method::SteepestDescent];

static STATE: Optimizer<V10, 8> = Optimizer::new();

#[test]
fn quadratic_is_solved_by_every_method() {
    let c = [1.0, -2.0, 3.0, -4.0, 5.0, 0.5, -0.5, 2.5, -1.5, 0.25];
    let mut opt = Optimizer::<V10, 8>::new();
    for method in METHODS {
        let mut p = probe(quadratic(10, c));
        let mut s = tight(method);
        s.stopping.gradient_abs = 1e-8;
        let r: Report<f64, 64> = run(&mut opt, &mut p, &V10::filled(10, 0.0), None, &s);
        assert_eq!(r.status, Status::Converged { reason: ConvergenceReason::Gradient }, "{method:?}");
        assert!(dist(opt.best().s(), &c) < 1e-7, "{method:?}: {:?}", opt.best().s());
        assert_eq!(r.evaluations, p.evaluations);
        // L-BFGS: scipy's L-BFGS-B (maxcor = 8) needs the same 58 iterations here.
        let limit = match method {
            Method::ConjugateGradient => 10 + 2,
            Method::Lbfgs => 60,
            Method::SteepestDescent => 5000,
        };
        assert!(r.iterations <= limit, "{method:?}: {} iterations", r.iterations);
    }
}

#[test]
fn lbfgs_solves_rosenbrock_in_2_and_10_dimensions() {
    let mut opt = Optimizer::<V10, 8>::new();
    for n in [2, 10] {
        let mut p = probe(rosenbrock::<f64>);
        let r: Report<f64, 256> = run(&mut opt, &mut p, &standard_start(n), None, &tight(Method::Lbfgs));
        assert!(r.status.is_converged(), "{:?}", r.status);
        assert!(dist(opt.best().s(), &[1.0; 10][..n]) < 1e-6, "{:?}", opt.best().s());
        assert!(r.iterations < 100);
        // The history decreases and ends at the best value.
        assert!(r.history.windows(2).all(|w| w[1] <= w[0]));
        assert_eq!(r.history.last(), Some(&r.value));
        assert_eq!(r.history.len(), r.iterations + 1);
    }
}

#[test]
fn other_methods_also_reach_the_rosenbrock_minimum() {
    let mut opt = Optimizer::<V10, 8>::new();
    for method in [Method::ConjugateGradient, Method::SteepestDescent] {
        let mut p = probe(rosenbrock::<f64>);
        let mut s = tight(method);
        s.stopping.gradient_abs = 1e-8;
        let r: Report<f64, 4> = run(&mut opt, &mut p, &standard_start(2), None, &s);
        assert!(r.status.is_converged(), "{method:?}: {:?}", r.status);
        assert!(dist(opt.best().s(), &[1.0, 1.0]) < 1e-5);
    }
}

#[test]
fn f32_solves_rosenbrock_2d() {
    let mut opt = Optimizer::<Arr<f32, 2>, 6>::new();
    let mut p = probe(rosenbrock::<f32>);
    let x0 = standard_start::<f32, 2>(2);
    let r: Report<f32, 8> = opt.minimize(&mut p, &x0, None, &Settings::default(), &mut Unlimited, &mut Silent).unwrap();
    let x = opt.best().s();
    assert!(r.status.is_converged() || r.status == Status::LineSearchFailed, "{:?}", r.status);
    assert!((x[0] - 1.0).abs() < 1e-3 && (x[1] - 1.0).abs() < 2e-3, "{x:?}");
    assert!(r.value < 1e-4);
}

/// Checks the KKT conditions of `min f` over the box at `x` with gradient `g`.
fn assert_kkt(x: &[f64], g: &[f64], lo: &[f64], hi: &[f64], tol: f64) -> usize {
    let mut active = 0;
    for i in 0..x.len() {
        assert!(lo[i] <= x[i] && x[i] <= hi[i]);
        if x[i] == lo[i] {
            assert!(g[i] >= -tol, "{i}: at lower bound with g = {}", g[i]);
            active += 1;
        } else if x[i] == hi[i] {
            assert!(g[i] <= tol, "{i}: at upper bound with g = {}", g[i]);
            active += 1;
        } else {
            assert!(g[i].abs() <= tol, "{i}: free with g = {}", g[i]);
        }
    }
    active
}

#[test]
fn bounds_are_respected_and_the_solution_meets_kkt() {
    let c = [3.0, -3.0, 0.2, 3.0, -0.3, -3.0, 0.1, 3.0, -3.0, 0.0];
    let (lo, hi) = (V10::filled(10, -1.0), V10::filled(10, 1.0));
    let mut opt = Optimizer::<V10, 8>::new();
    for method in METHODS {
        let mut p = probe(quadratic(10, c));
        p.bounds = Some((lo.clone(), hi.clone()));
        // A start outside the box is projected onto it.
        let x0 = V10::of(&[5.0, 0.0, 0.0, -5.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
        // J is about 209 at the solution: a smaller tolerance is below rounding.
        let mut s = tight(method);
        s.stopping.gradient_abs = 1e-6;
        let r: Report<f64, 4> = run(&mut opt, &mut p, &x0, Some((&lo, &hi)), &s);
        assert_eq!(r.status, Status::Converged { reason: ConvergenceReason::Gradient }, "{method:?}");
        // KKT at the last iterate, where the projected gradient was measured; the best point
        // can be a trial point of the last line search with a value lower by rounding.
        let mut g = V10::EMPTY;
        let at_iterate = p.evaluate(opt.iterate(), &mut g).unwrap();
        let active = assert_kkt(opt.iterate().s(), g.s(), lo.s(), hi.s(), 1e-6);
        assert!(active >= 4, "{method:?}: only {active} active bounds");
        assert!(r.pg_norm <= 1e-6);
        assert!(r.value <= at_iterate && dist(opt.best().s(), opt.iterate().s()) < 1e-5);
        assert!(opt.best().s().iter().zip(lo.s()).all(|(x, l)| x >= l));
    }
}

#[test]
fn bounded_rosenbrock_ends_on_the_bound() {
    // min over x0 <= 0.5: the solution is (0.5, 0.25), with dJ/dx0 = -1 pushing outward.
    let (lo, hi) = (V10::of(&[-2.0, -2.0]), V10::of(&[0.5, 2.0]));
    let mut opt = Optimizer::<V10, 8>::new();
    for method in METHODS {
        let mut p = probe(rosenbrock::<f64>);
        p.bounds = Some((lo.clone(), hi.clone()));
        let mut s = tight(method);
        s.stopping.gradient_abs = 1e-9;
        let r: Report<f64, 4> = run(&mut opt, &mut p, &standard_start(2), Some((&lo, &hi)), &s);
        assert!(r.status.is_converged(), "{method:?}: {:?}", r.status);
        let x = opt.best().s();
        assert_eq!(x[0], 0.5);
        assert!((x[1] - 0.25).abs() < 1e-8, "{x:?}");
        let mut g = V10::EMPTY;
        p.evaluate(opt.best(), &mut g).unwrap();
        assert!((g.v[0] + 1.0).abs() < 1e-6 && g.v[1].abs() < 1e-8, "{:?}", g.s());
    }
}

#[test]
fn budget_stops_early_with_the_best_point_seen() {
    let mut opt = Optimizer::<V10, 8>::new();
    for method in METHODS {
        let mut polls = 0;
        let mut budget = || {
            polls += 1;
            polls > 25
        };
        let mut p = probe(rosenbrock::<f64>);
        let r: Report<f64, 64> =
            opt.minimize(&mut p, &standard_start(10), None, &tight(method), &mut budget, &mut Silent).unwrap();
        assert_eq!(r.status, Status::Budget);
        let (low, at) = p.lowest.clone().unwrap();
        assert_eq!(r.value.to_bits(), low.to_bits());
        assert_eq!(opt.best_value().to_bits(), low.to_bits());
        assert_eq!(opt.best(), &at);
        assert!(r.value < r.history[0]);
        assert_eq!(r.evaluations, p.evaluations);
    }
}

#[test]
fn evaluation_limit_is_never_exceeded() {
    let mut opt = Optimizer::<V10, 8>::new();
    for method in METHODS {
        for max in 1..40 {
            let mut p = probe(rosenbrock::<f64>);
            let mut s = tight(method);
            s.stopping.max_evaluations = max;
            let r: Report<f64, 64> = run(&mut opt, &mut p, &standard_start(10), None, &s);
            assert_eq!(r.status, Status::EvaluationLimit, "{method:?}, {max}");
            assert_eq!(p.evaluations, max, "{method:?}");
            assert_eq!(r.evaluations, max);
            let (low, at) = p.lowest.clone().unwrap();
            assert_eq!(r.value.to_bits(), low.to_bits());
            assert_eq!(opt.best(), &at);
        }
    }
}

#[test]
fn same_input_gives_the_same_bits() {
    let bits = |x: &[f64]| -> [u64; 10] { core::array::from_fn(|i| x.get(i).map_or(0, |v| v.to_bits())) };
    for method in METHODS {
        let mut a = Optimizer::<V10, 8>::new();
        let mut b = Optimizer::<V10, 8>::new();
        let s = Settings::with_method(method);
        let x0 = standard_start(10);
        let (lo, hi) = (V10::filled(10, -1.0), V10::filled(10, 0.9));
        for bounds in [None, Some((&lo, &hi))] {
            let mut p = probe(rosenbrock::<f64>);
            let r1: Report<f64, 256> = a.minimize(&mut p, &x0, bounds, &s, &mut Unlimited, &mut Silent).unwrap();
            let first = bits(a.best().s());
            let mut p = probe(rosenbrock::<f64>);
            let r2: Report<f64, 256> = a.minimize(&mut p, &x0, bounds, &s, &mut Unlimited, &mut Silent).unwrap();
            let mut p = probe(rosenbrock::<f64>);
            let r3: Report<f64, 256> = b.minimize(&mut p, &x0, bounds, &s, &mut Unlimited, &mut Silent).unwrap();
            assert_eq!(first, bits(a.best().s()));
            assert_eq!(first, bits(b.best().s()));
            for r in [&r2, &r3] {
                assert_eq!(r.status, r1.status);
                assert_eq!((r.iterations, r.evaluations), (r1.iterations, r1.evaluations));
                assert_eq!(r.value.to_bits(), r1.value.to_bits());
                assert!(r.history.iter().zip(&r1.history).all(|(x, y)| x.to_bits() == y.to_bits()));
            }
        }
    }
}

#[test]
fn state_size_follows_the_formula() {
    use core::mem::size_of;
    let v = size_of::<V10>();
    assert_eq!(v, 8 + 10 * 8);
    let scalars = |m: usize| (2 * m + DECREASE_WINDOW_MAX + 2) * 8 + 3 * size_of::<usize>();
    assert_eq!(size_of::<Optimizer<V10, 8>>(), (6 + 2 * 8) * v + scalars(8));
    assert_eq!(size_of::<Optimizer<V10, 0>>(), 6 * v + scalars(0));
    type C = crate::controls::Controls<f32, 2, 300>;
    let v = size_of::<C>();
    let expected = (6 + 2 * 5) * v + (2 * 5 + DECREASE_WINDOW_MAX + 2) * 4 + 3 * size_of::<usize>();
    assert_eq!(size_of::<Optimizer<C, 5>>(), expected.next_multiple_of(core::mem::align_of::<C>()));
    assert_eq!(size_of::<Optimizer<C, 5>>(), 77_256);
    assert_eq!(size_of::<Optimizer<C, 0>>(), 29_056);
    assert_eq!(STATE.best().dim(), 0);
}

#[test]
fn history_stops_recording_when_full_and_counts() {
    let mut opt = Optimizer::<V10, 8>::new();
    let mut p = probe(rosenbrock::<f64>);
    let r: Report<f64, 4> = run(&mut opt, &mut p, &standard_start(2), None, &tight(Method::Lbfgs));
    assert!(r.iterations > 4);
    assert_eq!(r.history.len(), 4);
    assert_eq!(r.history_dropped, r.iterations + 1 - 4);
}

#[test]
fn observer_sees_every_iteration() {
    let mut opt = Optimizer::<V10, 8>::new();
    let mut p = probe(rosenbrock::<f64>);
    // (iteration, value, projected-gradient norm, value at the reported point)
    let mut seen: heapless::Vec<(usize, f64, f64, f64), 128> = heapless::Vec::new();
    let mut observer = |pr: &Progress<V10>| {
        let at = rosenbrock::<f64>(pr.point.s(), &mut [0.0; 10][..pr.point.len]);
        let _ = seen.push((pr.iteration, pr.value, pr.pg_norm, at));
    };
    let r: Report<f64, 128> =
        opt.minimize(&mut p, &standard_start(2), None, &tight(Method::Lbfgs), &mut Unlimited, &mut observer).unwrap();
    assert_eq!(seen.len(), r.iterations + 1);
    for (k, &(iteration, value, _, at)) in seen.iter().enumerate() {
        assert_eq!(iteration, k);
        assert_eq!(value.to_bits(), r.history[k].to_bits());
        // The reported point is the iterate whose value is reported.
        assert_eq!(at.to_bits(), value.to_bits(), "iteration {k}");
    }
    assert_eq!(seen.last().map(|pr| pr.2), Some(r.pg_norm));
}

#[test]
fn non_finite_trials_shrink_the_step() {
    // f = sqrt(1 + (x - 0.9)^2) below 1, NaN from 1 on: far from the minimum the slope is
    // almost flat, so the steps overshoot into the NaN region; the line search must back off.
    let nans = core::cell::Cell::new(0);
    let f = |x: &[f64], g: &mut [f64]| {
        if x[0] >= 1.0 {
            nans.set(nans.get() + 1);
            g[0] = f64::NAN;
            return f64::NAN;
        }
        let r = (1.0 + (x[0] - 0.9) * (x[0] - 0.9)).sqrt();
        g[0] = (x[0] - 0.9) / r;
        r
    };
    // Unbounded (More-Thuente) and with an upper bound beyond the NaN region that the first
    // steps cross (projected backtracking).
    let (lo, hi) = (Arr::of(&[-40.0]), Arr::of(&[5.0]));
    for bounds in [None, Some((&lo, &hi))] {
        for method in METHODS {
            nans.set(0);
            let mut opt = Optimizer::<Arr<f64, 1>, 4>::new();
            let mut p = probe(f);
            let s = Settings::with_method(method);
            let x0 = Arr::of(&[-30.0]);
            let r: Report<f64, 8> = opt.minimize(&mut p, &x0, bounds, &s, &mut Unlimited, &mut Silent).unwrap();
            assert!(r.status.is_converged(), "{method:?}: {:?}", r.status);
            assert!((opt.best().v[0] - 0.9).abs() < 1e-6, "{method:?}: {:?}", opt.best().v);
            assert!(nans.get() > 0, "{method:?}: no NaN trial was made");
        }
    }
}

#[test]
fn start_at_the_minimum_and_zero_iterations() {
    let mut opt = Optimizer::<V10, 8>::new();
    let mut p = probe(rosenbrock::<f64>);
    let r: Report<f64, 4> = run(&mut opt, &mut p, &V10::filled(4, 1.0), None, &tight(Method::Lbfgs));
    assert_eq!(
        (r.status, r.iterations, r.evaluations),
        (Status::Converged { reason: ConvergenceReason::Gradient }, 0, 1)
    );
    let mut s = tight(Method::Lbfgs);
    s.stopping.max_iterations = 0;
    let r: Report<f64, 4> = run(&mut opt, &mut p, &standard_start(4), None, &s);
    assert_eq!((r.status, r.iterations, r.evaluations), (Status::IterationLimit, 0, 1));
    assert_eq!(opt.best(), &standard_start(4));
}

#[test]
fn relative_decrease_stops_a_stalled_run() {
    let mut opt = Optimizer::<V10, 8>::new();
    let mut p = probe(rosenbrock::<f64>);
    let mut s = tight(Method::SteepestDescent);
    s.stopping.decrease_window = 5;
    s.stopping.decrease_rel = 0.5;
    let r: Report<f64, 4> = run(&mut opt, &mut p, &standard_start(2), None, &s);
    assert_eq!(r.status, Status::Converged { reason: ConvergenceReason::RelativeDecrease });
    assert!(r.iterations >= 5);
}

#[test]
fn the_default_decrease_rule_is_scipys_in_f64_and_ten_eps_in_f32() {
    assert_eq!(Stopping::<f64>::default().decrease_rel, DECREASE_REL_MIN);
    assert_eq!(Stopping::<f32>::default().decrease_rel, 10.0 * f32::EPSILON);
    assert_eq!(Stopping::<f64>::default().decrease_window, 10);
}

#[test]
fn invalid_input_is_an_error() {
    let mut opt = Optimizer::<V10, 8>::new();
    let x0 = standard_start::<f64, 10>(4);
    let call = |opt: &mut Optimizer<V10, 8>, x0: &V10, b: Option<(&V10, &V10)>, s: &Settings<f64>| {
        let mut p = probe(rosenbrock::<f64>);
        opt.minimize::<_, _, _, 4>(&mut p, x0, b, s, &mut Unlimited, &mut Silent).map(|r| r.status)
    };
    let invalid = |name| Err(Error::Invalid { at: Location::field(name), rule: "" });
    let same = |got: crate::Result<Status>, want: crate::Result<Status>| match (got, want) {
        (Err(Error::Invalid { at, .. }), Err(Error::Invalid { at: w, .. })) => assert_eq!(at, w),
        (got, want) => assert_eq!(got, want),
    };
    let mut s = Settings::default();
    s.line_search.c2 = Some(1e-5);
    same(call(&mut opt, &x0, None, &s), invalid("optimizer.line_search.c2"));
    let mut s = Settings::default();
    s.stopping.max_evaluations = 0;
    same(call(&mut opt, &x0, None, &s), invalid("optimizer.stopping.max_evaluations"));
    let mut s = Settings::default();
    s.stopping.decrease_window = DECREASE_WINDOW_MAX + 1;
    same(call(&mut opt, &x0, None, &s), invalid("optimizer.stopping.decrease_window"));
    let mut s = Settings::default();
    s.line_search.c1 = 0.6;
    same(call(&mut opt, &x0, None, &s), invalid("optimizer.line_search.c1"));
    let mut p = probe(rosenbrock::<f64>);
    let mut zero = Optimizer::<V10, 0>::new();
    assert!(matches!(
        zero.minimize::<_, _, _, 4>(&mut p, &x0, None, &Settings::default(), &mut Unlimited, &mut Silent),
        Err(Error::Invalid { at: Location { name: "optimizer.method", .. }, .. })
    ));
    assert!(
        zero.minimize::<_, _, _, 4>(
            &mut p,
            &x0,
            None,
            &Settings::with_method(Method::ConjugateGradient),
            &mut Unlimited,
            &mut Silent
        )
        .is_ok()
    );

    let s = Settings::default();
    let (lo, hi) = (V10::filled(4, -1.0), V10::filled(4, 1.0));
    let short = V10::filled(3, 1.0);
    assert_eq!(
        call(&mut opt, &x0, Some((&short, &hi)), &s),
        Err(Error::SizeMismatch { at: Location::field("optimizer.lower"), expected: 4, got: 3 })
    );
    assert!(matches!(
        call(&mut opt, &x0, Some((&hi, &lo)), &s),
        Err(Error::Invalid { at: Location { name: "optimizer.upper", index: Some(0), .. }, .. })
    ));
    let mut nan = lo.clone();
    nan.v[2] = f64::NAN;
    assert!(matches!(
        call(&mut opt, &x0, Some((&nan, &hi)), &s),
        Err(Error::NonFinite { at: Location { name: "optimizer.lower", index: Some(2), .. }, .. })
    ));
    let mut open = lo.clone();
    open.v[1] = f64::NEG_INFINITY;
    assert!(call(&mut opt, &x0, Some((&open, &hi)), &s).is_ok());
    let mut bad = x0.clone();
    bad.v[3] = f64::INFINITY;
    assert!(matches!(
        call(&mut opt, &bad, None, &s),
        Err(Error::NonFinite { at: Location { name: "optimizer.x0", index: Some(3), .. }, .. })
    ));
    // A non-finite value at the start point.
    let mut p = probe(|_: &[f64], _: &mut [f64]| f64::INFINITY);
    assert_eq!(
        opt.minimize::<_, _, _, 4>(&mut p, &x0, None, &s, &mut Unlimited, &mut Silent).map(|r| r.status),
        Err(Error::NonFiniteResult { stage: "objective at the start point" })
    );
}

#[test]
fn objective_errors_are_passed_on() {
    struct Failing(usize);
    impl Objective<V10> for Failing {
        fn evaluate(&mut self, x: &V10, grad: &mut V10) -> crate::Result<f64> {
            self.0 += 1;
            if self.0 > 1 {
                return Err(Error::NonFiniteResult { stage: "test" });
            }
            grad.copy_from(x);
            Ok(x.dot(x))
        }
    }
    let mut opt = Optimizer::<V10, 8>::new();
    let r = opt.minimize::<_, _, _, 4>(
        &mut Failing(0),
        &V10::filled(3, 1.0),
        None,
        &tight(Method::Lbfgs),
        &mut Unlimited,
        &mut Silent,
    );
    assert_eq!(r.map(|r| r.status), Err(Error::NonFiniteResult { stage: "test" }));
}

//! The planner on a reduced paper preset (21 x 21 grid, K = 150, bumps prior, beta = 0.1):
//! monotone decrease, a large improvement, budget stops that keep the best plan, determinism,
//! actuator limits and warm starts.

use dao_core::controls::{Controls, Tail};
use dao_core::optimize::{Budget, Method, Settings, Silent, Status, Unlimited, observe};
use dao_core::plan::{Evaluator, Planner, Search, WorkspaceEvaluator};
use dao_core::preset::{Prior, arc_controls, paper};
use dao_core::problem::Problem;
use dao_core::sweep::Maps;
use dao_core::workspace::Cost;
use dao_core::workspace::Workspace;
use dao_core::{Error, Result};

const STEPS: usize = 150;
type Small = Problem<'static, f64, 2>;
type SmallPlanner = Planner<f64, 2, STEPS, 4, 8>;

fn setup() -> (Small, Controls<f64, 2, STEPS>) {
    let problem = paper(Prior::Bumps, 0.1, 21, STEPS).unwrap();
    let mut u = Controls::empty();
    arc_controls(STEPS, &mut u).unwrap();
    (problem, u)
}

fn settings(iterations: usize) -> Settings<f64> {
    let mut s = Settings::default();
    s.stopping.max_iterations = iterations;
    s
}

#[test]
fn lbfgs_decreases_j_monotonically_and_by_much() {
    let (problem, u) = setup();
    let mut planner = Box::new(SmallPlanner::new());
    let out = planner.plan_with::<256, _, _>(&problem, &u, &[], &settings(150), &mut Unlimited, &mut Silent).unwrap();
    let h = &out.report.history;
    assert!(h.len() > 10, "{} iterations", h.len());
    for w in h.windows(2) {
        assert!(w[1] <= w[0], "J rose from {} to {}", w[0], w[1]);
    }
    // L-BFGS converges (projected gradient below 1e-6) at J = 0.806 of the arc's J on this
    // problem (41 iterations when this test was written); requiring 0.85 leaves room for
    // harmless changes of rounding while still failing if the optimiser stalls early.
    assert!(out.report.status.is_converged(), "{:?}", out.report.status);
    assert!(out.cost.total < 0.85 * out.initial.total, "{} -> {}", out.initial.total, out.cost.total);
    assert_eq!(out.cost.total, out.report.value);
    // The reported plan is the one evaluated.
    let mut ws = Box::new(Workspace::<f64, 2, STEPS, 4>::new());
    let again = ws.evaluate(&problem, planner.best(), Maps::default()).unwrap();
    assert_eq!(again.total, out.cost.total);
    println!(
        "J {} -> {} in {} iterations, {:?}",
        out.initial.total, out.cost.total, out.report.iterations, out.report.status
    );
}

#[test]
fn every_method_improves_the_plan() {
    let (problem, u) = setup();
    for method in [Method::ConjugateGradient, Method::SteepestDescent] {
        let mut planner = Box::new(SmallPlanner::new());
        let mut s = settings(40);
        s.method = method;
        let out = planner.plan_with::<64, _, _>(&problem, &u, &[], &s, &mut Unlimited, &mut Silent).unwrap();
        // 40 iterations of either gets at least half of L-BFGS's decrease (0.806).
        assert!(out.cost.total < 0.9 * out.initial.total, "{method:?}: {} -> {}", out.initial.total, out.cost.total);
    }
}

#[test]
fn budget_stops_early_with_the_best_plan_seen() {
    let (problem, u) = setup();
    let mut planner = Box::new(SmallPlanner::new());
    let mut polls = 0;
    let mut budget = || {
        polls += 1;
        polls > 12
    };
    let mut seen = Vec::new();
    let mut observer = observe(|p| seen.push(p.value));
    let out = planner.plan_with::<64, _, _>(&problem, &u, &[], &settings(500), &mut budget, &mut observer).unwrap();
    assert_eq!(out.report.status, Status::Budget);
    assert!(out.report.evaluations <= 13);
    let best_seen = seen.iter().copied().fold(f64::INFINITY, f64::min);
    assert!(out.cost.total <= best_seen);
    assert!(out.cost.total < out.initial.total);
}

#[test]
fn two_runs_give_identical_bits() {
    let (problem, u) = setup();
    let run = || {
        let mut planner = Box::new(SmallPlanner::new());
        let out = planner.plan_with::<64, _, _>(&problem, &u, &[], &settings(25), &mut Unlimited, &mut Silent).unwrap();
        let bits: Vec<u64> =
            (0..2).flat_map(|v| planner.best().vehicle(v).to_vec()).flatten().map(f64::to_bits).collect();
        (out.cost.total.to_bits(), bits)
    };
    assert_eq!(run(), run());
}

#[test]
fn actuator_limits_are_never_exceeded() {
    let (problem, u) = setup();
    let mut planner = Box::new(SmallPlanner::new());
    let limit = 0.4;
    let limits = [Some([limit, limit]), Some([limit, limit])];
    let out = planner.plan_with::<64, _, _>(&problem, &u, &limits, &settings(60), &mut Unlimited, &mut Silent).unwrap();
    assert!(planner.best().max_abs() <= limit);
    // Unconstrained plans push harder than 0.4 somewhere, so the limit is active.
    let mut free = Box::new(SmallPlanner::new());
    free.plan_with::<64, _, _>(&problem, &u, &[], &settings(60), &mut Unlimited, &mut Silent).unwrap();
    assert!(free.best().max_abs() > limit);
    assert!(out.cost.total < out.initial.total);
}

#[test]
fn warm_start_from_a_shifted_plan_starts_lower() {
    let (problem, u) = setup();
    let mut planner = Box::new(SmallPlanner::new());
    planner.plan_with::<64, _, _>(&problem, &u, &[], &settings(80), &mut Unlimited, &mut Silent).unwrap();
    // Receding horizon: the vehicles have flown 5 steps of the plan; re-plan from there.
    let mut shifted = planner.best().clone();
    shifted.shift(5, Tail::RepeatLast);
    let mut ws = Box::new(Workspace::<f64, 2, STEPS, 4>::new());
    let cold = ws.evaluate(&problem, &u, Maps::default()).unwrap().total;
    let warm = ws.evaluate(&problem, &shifted, Maps::default()).unwrap().total;
    assert!(warm < cold, "warm start {warm} should beat the arc {cold}");
}

/// The planner's evaluation polls the budget between two bands: on a 61 x 61 grid (3,721 cells,
/// eight bands of 512) a budget that fires at its third poll stops an evaluation before band 3
/// and leaves the gradient untouched; one that never fires is polled seven times per evaluation
/// and changes no bit.
#[test]
fn the_budget_is_polled_between_bands() {
    let problem: Problem<'static, f64, 2> = paper(Prior::Bumps, 0.1, 61, 40).unwrap();
    let mut u = Controls::<f64, 2, 40>::empty();
    arc_controls(40, &mut u).unwrap();
    let mut ws = Box::new(Workspace::<f64, 2, 40, 4>::new());
    let mut g_plain = Controls::empty();
    let plain = ws.gradient(&problem, &u, &mut g_plain, Maps::default()).unwrap();

    let mut polls = 0;
    let mut never = || {
        polls += 1;
        false
    };
    let mut g = Controls::empty();
    let c = ws.gradient_within(&problem, &u, &mut g, Maps::default(), &mut never).unwrap();
    assert_eq!(polls, 7);
    assert_eq!(c.total.to_bits(), plain.total.to_bits());
    assert_eq!(g, g_plain);

    let mut polls = 0;
    let mut third = || {
        polls += 1;
        polls >= 3
    };
    let mut g = Controls::empty();
    let e = ws.gradient_within(&problem, &u, &mut g, Maps::default(), &mut third).unwrap_err();
    assert_eq!(e, Error::Interrupted { band: 3, bands: 8 });
    assert_eq!(polls, 3);
    assert_eq!(g.vehicles(), 0, "the gradient is not written by an interrupted evaluation");
    let mut forecast = vec![-1.0; 3721];
    let mut polls = 0;
    let mut first = || {
        polls += 1;
        true
    };
    let maps = Maps { forecast: Some(&mut forecast), sensitivity: None };
    assert_eq!(ws.evaluate_within(&problem, &u, maps, &mut first), Err(Error::Interrupted { band: 1, bands: 8 }));
    assert!(forecast[..512].iter().all(|&p| p >= 0.0) && forecast[512..].iter().all(|&p| p == -1.0));
}

/// An evaluator that counts the evaluations a budget stopped part way.
struct Watch<'w> {
    inner: WorkspaceEvaluator<'w, 'w, 'static, f64, dao_core::storage::Fixed<2, 40>, 4>,
    interrupted: usize,
}

impl Evaluator<f64, dao_core::storage::Fixed<2, 40>> for Watch<'_> {
    fn evaluate(&mut self, c: &Controls<f64, 2, 40>, g: Option<&mut Controls<f64, 2, 40>>) -> Result<Cost<f64>> {
        self.inner.evaluate(c, g)
    }

    fn evaluate_within(
        &mut self,
        c: &Controls<f64, 2, 40>,
        g: Option<&mut Controls<f64, 2, 40>>,
        budget: &mut dyn Budget,
    ) -> Result<Cost<f64>> {
        let r = self.inner.evaluate_within(c, g, budget);
        if matches!(r, Err(Error::Interrupted { .. })) {
            self.interrupted += 1;
        }
        r
    }
}

/// A budget that fires after `n` polls, for `n` over ten consecutive values: the run stops at
/// that very poll (no poll after it), with `Status::Budget`, a plan no worse than any iterate
/// seen and than the start, whose cost is that of re-evaluating it; most of those budgets fire
/// inside an evaluation (seven of the nine polls of an iteration are between bands).
#[test]
fn a_budget_that_fires_inside_an_evaluation_keeps_the_best_plan() {
    let problem: Problem<'static, f64, 2> = paper(Prior::Bumps, 0.1, 61, 40).unwrap();
    let mut u = Controls::<f64, 2, 40>::empty();
    arc_controls(40, &mut u).unwrap();
    let mut ws = Box::new(Workspace::<f64, 2, 40, 4>::new());
    let mut inside = 0;
    for n in 30..40 {
        let mut search = Box::new(Search::<f64, 2, 40, 8>::new());
        let mut watch = Watch { inner: WorkspaceEvaluator { problem: &problem, workspace: &mut ws }, interrupted: 0 };
        let mut polls = 0;
        let mut budget = || {
            polls += 1;
            polls >= n
        };
        let mut seen = Vec::new();
        let mut observer = observe(|p| seen.push(p.value));
        let out = search.run::<_, 64, _, _>(&mut watch, &u, &[], &settings(500), &mut budget, &mut observer).unwrap();
        let interrupted = watch.interrupted;
        assert_eq!(out.report.status, Status::Budget, "n {n}");
        assert_eq!(polls, n, "n {n}: the run stops at the poll that fires");
        assert!(interrupted <= 1);
        inside += interrupted;
        assert!(out.cost.total <= seen.iter().copied().fold(f64::INFINITY, f64::min), "n {n}");
        assert!(out.cost.total < out.initial.total, "n {n}");
        assert_eq!(out.cost.total, out.report.value, "n {n}");
        let again = ws.evaluate(&problem, search.best(), Maps::default()).unwrap();
        assert_eq!(again.total.to_bits(), out.cost.total.to_bits(), "n {n}");
    }
    assert!(inside >= 5, "only {inside} of 10 budgets fired inside an evaluation");
}

/// Two identical vehicles from zero controls stay together (the planner moves them alike); the
/// default start of a blank scenario nudges the copy, and they part for a lower `J` (79.0
/// against 84.0 when this test was written).
#[test]
fn a_blank_start_does_not_keep_identical_vehicles_together() {
    let (problem, _) = setup();
    let run = |u: &Controls<f64, 2, STEPS>| {
        let mut planner = Box::new(SmallPlanner::new());
        let out = planner.plan_with::<2, _, _>(&problem, u, &[], &settings(60), &mut Unlimited, &mut Silent).unwrap();
        let best = planner.best();
        let apart = best.vehicle(0).iter().zip(best.vehicle(1)).any(|(a, b)| a != b);
        (out.cost.total, apart)
    };
    let zero = Controls::zeros(2, STEPS).unwrap();
    let mut nudged = zero.clone();
    dao_core::start::blank(nudged.vehicle_mut(1), 2, 1, None);
    let (together, apart) = run(&zero);
    assert!(!apart, "identical vehicles from identical controls stay identical");
    let (parted, apart) = run(&nudged);
    assert!(apart);
    assert!(parted < 0.97 * together, "J {parted} from the nudged start, {together} from zero");
}

/// A planner with room for 8 pairs told to keep 3 plans exactly as one built with 3: the
/// run-time pair count is what a host sets to reproduce a vehicle. Asking for more pairs than
/// the capacity is a capacity error, and a different count gives a different plan (so the
/// equality is not vacuous).
#[test]
fn run_time_pairs_reproduce_a_smaller_capacity_bit_for_bit() {
    let (problem, u) = setup();
    let mut small = Box::new(Planner::<f64, 2, STEPS, 4, 3>::new());
    let mut large = Box::new(Planner::<f64, 2, STEPS, 4, 8>::new());
    let built = small.plan_with::<64, _, _>(&problem, &u, &[], &settings(30), &mut Unlimited, &mut Silent).unwrap();
    let mut three = settings(30);
    three.pairs = Some(3);
    let limited = large.plan_with::<64, _, _>(&problem, &u, &[], &three, &mut Unlimited, &mut Silent).unwrap();
    assert_eq!(built.report.history, limited.report.history);
    let bits = |c: &Controls<f64, 2, STEPS>| -> Vec<[u64; 2]> {
        (0..2).flat_map(|v| c.vehicle(v).to_vec()).map(|e| e.map(f64::to_bits)).collect()
    };
    assert_eq!(bits(small.best()), bits(large.best()));
    let full = large.plan_with::<64, _, _>(&problem, &u, &[], &settings(30), &mut Unlimited, &mut Silent).unwrap();
    assert_ne!(full.report.history, built.report.history);
    three.pairs = Some(9);
    let e = large.plan_with::<64, _, _>(&problem, &u, &[], &three, &mut Unlimited, &mut Silent).unwrap_err();
    assert_eq!(e, Error::Capacity { what: "L-BFGS pairs", got: 9, max: 8 });
}

/// A closure observer written in place, its argument's type left to inference, works through
/// `observe` (without it the call does not compile: the observer bound needs a higher-ranked
/// signature that an unannotated closure does not get). It sees every iteration, the start
/// included, in order.
#[test]
fn a_closure_observer_in_place_through_observe() {
    let (problem, u) = setup();
    let mut planner = Box::new(SmallPlanner::new());
    let mut seen = Vec::new();
    let out = planner
        .plan_with::<64, _, _>(
            &problem,
            &u,
            &[],
            &settings(5),
            &mut Unlimited,
            &mut observe(|p| seen.push(p.iteration)),
        )
        .unwrap();
    assert_eq!(out.report.iterations, 5);
    assert_eq!(seen, (0..=5).collect::<Vec<_>>());
}

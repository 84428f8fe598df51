//! Fuzz target: arbitrary bytes through the loader, then the evaluation and the planner.
//!
//! For every input, in `f32` and in `f64`:
//!
//! 1. `dao_core::scenario::load_into` streams the bytes into a lent `Loaded::empty()` with small
//!    capacities ([`NV`] vehicles, [`NK`] steps); it must return `Ok` or `Err` (a scenario
//!    beyond the capacities is a `Capacity` error, which is fine). A grid of more than [`NC`]
//!    cells is then refused with `Grid::within`, the run-time ceiling, to keep each run short.
//! 2. For a scenario that loads: `Workspace::evaluate` (with the forecast map) and
//!    `Workspace::gradient` (with both maps) at the scenario's initial controls, then the same
//!    through `evaluate_within` / `gradient_within` with a budget that never fires (the result
//!    must be bit for bit the same, as documented) and with one that always fires (an
//!    evaluation of more than one band must stop with `Error::Interrupted`).
//! 3. `Planner::plan` for at most [`MAX_ITERATIONS`] iterations and [`MAX_EVALUATIONS`]
//!    evaluations, with a budget that fires after 1, 2 or 3 polls or never (by the input's
//!    length); a plan must never cost more than its start point, and the caps must hold.
//!
//! Any panic (an arithmetic overflow included: cargo-fuzz builds with debug assertions), an
//! out-of-bounds access, or a run longer than libFuzzer's `-timeout` is a crash. Errors
//! returned by the core (non-finite results, bad settings) are fine.

#![no_main]

use dao_core::controls::Controls;
use dao_core::optimize::{Silent, Unlimited};
use dao_core::plan::{Outcome, Planner};
use dao_core::scenario::{Loaded, load_into};
use dao_core::sweep::{BAND_CELLS, Maps};
use dao_core::workspace::{Cost, Workspace};
use dao_core::{Error, Real};
use libfuzzer_sys::fuzz_target;

/// Vehicle capacity.
const NV: usize = 4;
/// Step capacity.
const NK: usize = 32;
/// Cell ceiling (run time): two bands of `BAND_CELLS = 512`, so the budget is polled inside an evaluation.
const NC: usize = 1024;
/// Sweep lanes.
const B: usize = 4;
/// L-BFGS pairs.
const M: usize = 4;
/// History length of the planner's report.
const H: usize = 8;
/// The planner's caps, whatever the scenario asks for.
const MAX_ITERATIONS: usize = 2;
const MAX_EVALUATIONS: usize = 4;

fuzz_target!(|data: &[u8]| {
    run::<f32>(data);
    run::<f64>(data);
});

fn run<T: Real>(data: &[u8]) {
    let mut controls = Box::new(Controls::<T, NV, NK>::empty());
    let mut loaded = Box::new(Loaded::<T, NV>::empty());
    if load_into::<T, NV, NK>(data, &mut controls, &mut loaded).is_err() {
        return;
    }
    let problem = &loaded.problem;
    let cells = problem.grid().cells();
    assert!(cells >= 1);
    if problem.grid().within(NC).is_err() {
        return;
    }
    assert!(problem.steps() >= 1 && problem.steps() <= NK);
    assert!(problem.forecast() >= problem.steps());
    assert!(problem.fleet().len() <= NV);
    assert_eq!(controls.vehicles(), problem.fleet().len());
    assert_eq!(controls.steps(), problem.steps());

    // One evaluation, forward only and with the gradient.
    let mut ws = Box::new(Workspace::<T, NV, NK, B>::new());
    let mut grad = Box::new(Controls::<T, NV, NK>::empty());
    let mut forecast = vec![T::ZERO; cells];
    let mut sensitivity = vec![T::ZERO; cells];
    let j = ws.evaluate(problem, &controls, Maps { forecast: Some(&mut forecast), sensitivity: None });
    check_cost(&j);
    let g = ws.gradient(
        problem,
        &controls,
        &mut grad,
        Maps { forecast: Some(&mut forecast), sensitivity: Some(&mut sensitivity) },
    );
    check_cost(&g);
    if g.is_ok() {
        assert_eq!(grad.vehicles(), controls.vehicles());
        assert_eq!(grad.steps(), controls.steps());
        for v in 0..grad.vehicles() {
            for k in 0..grad.steps() {
                let du = grad.get(v, k).expect("gradient entry inside its shape");
                assert!(du.iter().all(|x| x.is_finite()), "non-finite gradient returned as Ok");
            }
        }
        assert!(forecast.iter().all(|x| x.is_finite()), "non-finite forecast map returned as Ok");
    }
    // Out of shape is an error, not a panic or a silent no-op.
    assert!(grad.get(grad.vehicles(), 0).is_err());
    assert!(grad.get(0, grad.steps()).is_err());

    // The same through the budgeted entry points: never firing gives the same bits, always
    // firing stops an evaluation of more than one band.
    let bands = cells.div_ceil(BAND_CELLS);
    let j2 = ws.evaluate_within(problem, &controls, Maps::default(), &mut Unlimited);
    assert_eq!(j.is_ok(), j2.is_ok());
    if let (Ok(a), Ok(b)) = (&j, &j2) {
        assert_eq!(a, b, "evaluate_within (never firing) differs from evaluate");
    }
    let mut grad2 = Box::new(Controls::<T, NV, NK>::empty());
    let g2 = ws.gradient_within(problem, &controls, &mut grad2, Maps::default(), &mut Unlimited);
    assert_eq!(g.is_ok(), g2.is_ok());
    if let (Ok(a), Ok(b)) = (&g, &g2) {
        assert_eq!(a, b, "gradient_within (never firing) differs from gradient");
        assert_eq!(*grad, *grad2, "gradient_within (never firing) gives another gradient");
    }
    let mut always = || true;
    let g3 = ws.gradient_within(problem, &controls, &mut grad2, Maps::default(), &mut always);
    if let Ok(a) = &g {
        if bands > 1 {
            assert!(matches!(g3, Err(Error::Interrupted { band: 1, .. })), "not interrupted: {g3:?}");
        } else {
            assert_eq!(g3.as_ref(), Ok(a), "a one-band evaluation polled its budget");
        }
    }

    // A couple of planner iterations under a small evaluation cap, with a budget that fires
    // after `polls` polls (chosen by the input's length, so that runs which end by the caps, by
    // the budget between iterations and by the budget inside a trial evaluation are all seen).
    let mut settings = loaded.optimizer.settings::<T>();
    settings.stopping.max_iterations = settings.stopping.max_iterations.min(MAX_ITERATIONS);
    settings.stopping.max_evaluations = settings.stopping.max_evaluations.min(MAX_EVALUATIONS);
    let polls = match data.len() % 4 {
        0 => usize::MAX,
        n => n,
    };
    let mut polled = 0usize;
    let mut budget = || {
        polled = polled.saturating_add(1);
        polled > polls
    };
    let mut planner = Box::new(Planner::<T, NV, NK, B, M>::new());
    let out: Result<Outcome<T, H>, Error> =
        planner.plan_with(problem, &controls, &loaded.limits, &settings, &mut budget, &mut Silent);
    check_outcome(&out, &settings);
}

/// A cost returned as `Ok` is finite, all three parts of it.
fn check_cost<T: Real>(cost: &Result<Cost<T>, Error>) {
    if let Ok(c) = cost {
        assert!(c.total.is_finite() && c.trace.is_finite() && c.effort.is_finite(), "non-finite cost: {c:?}");
    }
}

/// A plan never costs more than its start point, and the caps hold.
fn check_outcome<T: Real>(out: &Result<Outcome<T, H>, Error>, settings: &dao_core::optimize::Settings<T>) {
    if let Ok(o) = out {
        check_cost(&Ok(o.initial));
        check_cost(&Ok(o.cost));
        assert!(o.cost.total <= o.initial.total, "plan worse than its start: {:?} > {:?}", o.cost, o.initial);
        assert!(o.report.value <= o.initial.total, "report value above the start point");
        assert!(o.report.evaluations <= settings.stopping.max_evaluations, "evaluation cap exceeded");
        assert!(o.report.iterations <= settings.stopping.max_iterations, "iteration cap exceeded");
    }
}

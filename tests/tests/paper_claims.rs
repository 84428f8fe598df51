//! The paper's claims about its section V example, tested on the `--quick` configuration of
//! `dao-host paper` (41 x 41 grid, K = F = 120, f64 L-BFGS from the arc controls).
//!
//! Each threshold below was set after measuring the quick plans, with a margin, and the
//! comment beside it gives the measured value. The plans are deterministic (the threaded
//! evaluation gives the same bits whatever the thread count), so the margins guard against
//! changes to the optimiser or the model, not against noise. Only the cases a claim needs are
//! planned, each once: a few seconds in all.
//!
//! Claim 3 (the two vehicles split the bumps of the sum prior) and the symmetry part of claim 1
//! are reported by `dao-host paper` but not asserted here: which vehicle takes which bump, and
//! how far rounding pushes the paths off symmetry along the way, are properties of one run
//! rather than robust claims. (On the quick configuration the uniform paths end symmetric to
//! the eye; at full size they do not, see the report.)
//!
//! What holds here is not everything the paper says at full size (101 x 101, K = 300): there
//! the bumps plan with beta = 0.1 moves about as fast inside the bumps as in transit (0.63
//! against 0.61 at the main threshold; slower only deep inside, 0.50 against 0.63 where the
//! bumps exceed 1), and the narrow camera brings the vehicles closer on the bumps prior only,
//! not on the uniform and sum priors. `dao-host paper` reports those results as they are.

use std::sync::OnceLock;

use dao_core::preset::Prior;
use dao_host::paper::measure::{self, Measurements};
use dao_host::paper::{self, Case, CaseRun, Config, Planning};

/// A quick plan of `case` and its measurements, planned once per test binary.
fn planned(case: Case, cell: &'static OnceLock<(CaseRun, Measurements)>) -> &'static (CaseRun, Measurements) {
    cell.get_or_init(|| {
        let planning = Planning { threads: 2, ..Planning::default() };
        let run = paper::plan_case(Config::QUICK, case, &planning).expect("quick plan");
        let m = measure::measure(&run);
        (run, m)
    })
}

fn uniform_wide() -> &'static (CaseRun, Measurements) {
    static CELL: OnceLock<(CaseRun, Measurements)> = OnceLock::new();
    planned(Case { prior: Prior::Uniform, beta: 0.1 }, &CELL)
}

fn bumps_wide() -> &'static (CaseRun, Measurements) {
    static CELL: OnceLock<(CaseRun, Measurements)> = OnceLock::new();
    planned(Case { prior: Prior::Bumps, beta: 0.1 }, &CELL)
}

fn bumps_narrow() -> &'static (CaseRun, Measurements) {
    static CELL: OnceLock<(CaseRun, Measurements)> = OnceLock::new();
    planned(Case { prior: Prior::Bumps, beta: 1.0 }, &CELL)
}

/// Every quick plan used here converges and lowers `J` substantially from the arc.
#[test]
fn quick_plans_converge_and_improve_on_the_arc() {
    for (run, _) in [uniform_wide(), bumps_wide(), bumps_narrow()] {
        assert!(run.status.is_converged(), "{}: {:?}", run.case.label(), run.status);
        // Measured: J falls by 57.5% (uniform), 46.7% (bumps, beta 0.1), 51.9% (bumps, beta 1).
        assert!(run.cost.total < 0.7 * run.initial.total, "{}: {:?} -> {:?}", run.case.label(), run.initial, run.cost);
    }
}

/// Claim 1, coverage: with a uniform prior the paths spread out over the domain. Against the
/// arc, many more cells end below their prior variance and the worst-covered cell is much
/// better.
#[test]
fn uniform_prior_paths_cover_the_domain() {
    let (run, m) = uniform_wide();
    let c = &m.coverage;
    // Measured: 55.8% of the cells below p0 under the arc, 100% under the plan.
    assert!(c.below_initial_arc < 0.7, "{c:?}");
    assert!(c.below_initial > 0.95, "{c:?}");
    // Measured: the worst-covered cell's pF falls from 1.97 to 0.97, a ratio of 0.49.
    assert!(c.max < 0.7 * c.max_arc, "{c:?}");
    // The paths reach far into the domain: both vehicles end beyond x + y = 100 (measured
    // 153 and 153: (86, 67) and (67, 86)).
    for w in &run.waypoints {
        let end = w.last().unwrap();
        assert!(end[0] + end[1] > 120.0, "{end:?}");
    }
}

/// Claim 2: with the bumps prior the vehicles head into the bumps and move slower inside
/// them than in transit, with either camera.
#[test]
fn bumps_prior_vehicles_slow_down_inside_the_bumps() {
    for (run, m) in [bumps_wide(), bumps_narrow()] {
        let s = m.speed().expect("the bumps prior has speeds");
        let (inside, transit) = (s.inside.unwrap(), s.transit.unwrap());
        // Measured inside / transit: 0.56 (beta 0.1) and 0.59 (beta 1).
        assert!(inside < 0.75 * transit, "{}: {s:?}", run.case.label());
        // They head for the bumps: both vehicles get inside one, and a large share of all steps
        // is spent inside (measured 105 and 140 of 240 steps, 44% and 58%).
        assert!(s.first_inside.iter().all(Option::is_some), "{}: {s:?}", run.case.label());
        assert!(s.steps_inside as f64 > 0.3 * (s.steps_inside + s.steps_transit) as f64, "{}: {s:?}", run.case.label());
    }
}

/// Claim 4: the narrow camera (beta = 1) gives more aggressive manoeuvres than the wide one
/// (beta = 0.1) on the bumps prior, and its vehicles are no farther apart.
#[test]
fn narrow_camera_manoeuvres_more_aggressively() {
    let (wide, narrow) = (&bumps_wide().1.motion, &bumps_narrow().1.motion);
    // Measured effort: 99.8 (beta 1) against 61.9 (beta 0.1), a ratio of 1.61; largest |u|
    // 1.35 against 0.96.
    assert!(narrow.effort > 1.3 * wide.effort, "{narrow:?} {wide:?}");
    assert!(narrow.max_control > 1.2 * wide.max_control, "{narrow:?} {wide:?}");
    // Closer together: measured mean distance 25.33 (beta 1) against 25.44 (beta 0.1), closer by
    // only 0.4% on this short horizon (at full size, K = 300, it is 29.7 against 36.0). Too thin
    // a margin to assert "closer", so this only guards against the narrow camera's vehicles
    // ending clearly farther apart.
    assert!(narrow.mean_distance < 1.02 * wide.mean_distance, "{narrow:?} {wide:?}");
}

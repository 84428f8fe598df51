//! The ensemble mission (`dao_engine::mission` over a scenario with an ensemble): the section-3
//! identity for ensembles (a plan flown whole leaves the forecast variance it predicted), and
//! the same results for any thread count.

use dao_core::mission::Verification;
use dao_engine::format::ensemble::EnsembleSpec;
use dao_engine::mission::run::Record;
use dao_engine::mission::strategy::Strategy;
use dao_engine::mission::{Request, Setup, simulate};
use dao_engine::preset::{TargetingOptions, targeting};
use dao_engine::session::Precision;
use dao_engine::watch::Unwatched;

/// A small targeting scenario (11 x 11, K = 6, F = K + 80) with its builtin ensemble changed by
/// `change`.
fn scenario(change: impl Fn(&mut dao_engine::format::ensemble::BuiltinSpec)) -> Setup0 {
    let (s, mut e) = targeting(&TargetingOptions { grid: 11, steps: 6, members: 8 }).expect("preset");
    let EnsembleSpec::Builtin(b) = &mut e else { panic!("the preset's ensemble is builtin") };
    change(b);
    let bytes = dao_engine::format::scenario::to_postcard(&s).expect("bytes");
    (s, bytes, e)
}

type Setup0 = (dao_engine::format::scenario::HostScenario, Vec<u8>, EnsembleSpec);

fn request(strategies: Vec<Strategy>, steps: usize, threads: usize) -> Request {
    Request {
        steps: Some(steps),
        replan_every: Some(3),
        budget: None,
        evals: 8,
        current: [0.0, 0.0],
        current_walk: 0.0,
        current_error: [0.0, 0.0],
        current_error_walk: 0.0,
        seeds: 2,
        seed: 5,
        lose: None,
        strategies,
        effort_scales: vec![1.0],
        lawnmower_passes: vec![1.0],
        greedy_speeds: vec![1.0],
        verification: Verification::Rolling,
        precision: Precision::F64,
        threads,
        plan_threads: threads,
    }
}

fn fly(setup0: &Setup0, request: &Request) -> Vec<Vec<Record>> {
    let (s, bytes, e) = setup0;
    let options = request.options(s.horizon.steps as usize, s.vehicles.len()).expect("options");
    let setup = Setup::new("targeting", s.clone(), bytes.clone(), Some(e.clone()), options).expect("setup");
    simulate(&setup, &Unwatched).expect("mission").records
}

/// With no model error and no localisation, the one plan of `ensemble-open-loop` (horizon T,
/// forecast T + 80) flown whole leaves, at the end, the forecast variance over the target that
/// it predicted: the ensemble filter's analyses along the flown path are the planner's
/// information form over the same factor. For the prior's exact factor (m = n columns kept) and
/// for 8 sampled members.
#[test]
fn a_plan_flown_whole_leaves_the_variance_it_predicted() {
    for (exact, label) in [(true, "exact factor"), (false, "8 members")] {
        let setup0 = scenario(|b| {
            b.exact = exact;
            b.localisation = Some(None);
        });
        let t = 12;
        let records = fly(&setup0, &request(vec![Strategy::EnsembleOpenLoop], t, 1));
        for r in &records[0] {
            assert_eq!(r.replans.len(), 1, "{label}: one plan");
            let predicted = r.replans[0].predicted_trace;
            let left = r.rows[t].weighted_variance;
            let rel = (left - predicted).abs() / predicted;
            println!("{label}, seed {}: predicted {predicted:.15e}, left {left:.15e}, relative {rel:.2e}", r.seed);
            assert!(rel < 1e-12, "{label}: predicted {predicted}, left {left}");
            // Before the end the plan has measurements still to make: more variance is left.
            assert!(r.rows[t / 2].weighted_variance > left * (1.0 + 1e-6), "{label}");
        }
    }
}

/// Every strategy of an ensemble mission (localised by the default rule) gives the same rows,
/// paths and replans on one thread and on two (runs and each plan's evaluations).
#[test]
fn ensemble_missions_do_not_depend_on_the_thread_count() {
    let setup0 = scenario(|_| {});
    let all = vec![Strategy::EnsembleDao, Strategy::EnsembleOpenLoop, Strategy::Dao, Strategy::Greedy];
    let one = fly(&setup0, &request(all.clone(), 9, 1));
    let two = fly(&setup0, &request(all, 9, 2));
    for (a, b) in one.iter().flatten().zip(two.iter().flatten()) {
        assert_eq!(a.rows, b.rows, "{}", a.entry.name());
        assert_eq!(a.paths, b.paths, "{}", a.entry.name());
        let evals =
            |r: &Record| r.replans.iter().map(|p| (p.step, p.evaluations, p.predicted_trace)).collect::<Vec<_>>();
        assert_eq!(evals(a), evals(b));
    }
    // The runs are not all the same: the strategies fly differently.
    assert_ne!(one[0][0].paths, one[3][0].paths);
}

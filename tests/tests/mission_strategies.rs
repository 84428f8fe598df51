//! Every strategy of `dao_engine::mission` is measured by the same bookkeeping: the weighted
//! variance and the efforts of each run (DAO, the shrinking horizon, the lawnmower, the greedy
//! baseline) are recomputed here from its executed controls and paths alone, with a per-cell
//! Kalman filter written independently (information form: `1/p+ = 1/p- + sum_i 1/r_i`).

use dao_core::mission::Verification;
use dao_core::scenario::load;
use dao_engine::capacity::{Grown, HostControls};
use dao_engine::mission::strategy::Strategy;
use dao_engine::mission::{Request, Setup, simulate};
use dao_engine::preset::{MissionOptions, mission};
use dao_engine::session::Precision;
use dao_engine::watch::Unwatched;

#[test]
fn every_strategy_is_scored_by_the_same_filter_and_effort() {
    let mut scenario = mission(&MissionOptions { growing: false, grid: 13, steps: 8 }).expect("preset");
    scenario.field.t = dao_core::scenario::CellSpec::Uniform(16.0);
    // A control weight that is not the identity, and planners that plan with a tenth of it: the
    // effort must still be counted with the scenario's, and the physical effort apart.
    for v in &mut scenario.vehicles {
        v.control_weight = heapless::Vec::from_slice(&[2.0, 0.0, 0.0, 1.0]).expect("weight");
    }
    let bytes = dao_engine::format::scenario::to_postcard(&scenario).expect("bytes");
    let request = Request {
        steps: Some(24),
        replan_every: Some(4),
        budget: None,
        evals: 6,
        current: [0.0, 0.0],
        current_walk: 0.0,
        current_error: [0.0, 0.0],
        current_error_walk: 0.0,
        seeds: 2,
        seed: 3,
        lose: Some((1, 13)),
        strategies: vec![Strategy::Dao, Strategy::Shrinking, Strategy::Lawnmower, Strategy::Greedy],
        effort_scales: vec![0.1],
        lawnmower_passes: vec![1.5],
        greedy_speeds: vec![1.0],
        verification: Verification::Rolling,
        precision: Precision::F64,
        threads: 2,
        plan_threads: 1,
    };
    let options = request.options(8, 2).expect("options");
    let setup = Setup::new("mission preset", scenario, bytes.clone(), None, options).expect("setup");
    let results = simulate(&setup, &Unwatched).expect("mission");
    let mut init = Box::new(HostControls::<f64>::empty());
    let loaded = load::<f64, Grown>(&bytes, &mut init).expect("load");
    let p = &loaded.problem;
    let grid = p.grid();
    let cell = |j: usize| grid.position(j);
    for runs in &results.records {
        for r in runs {
            let name = r.entry.name();
            // Efforts: sum over steps and vehicles of 1/2 u^T Qu u and of 1/2 |u|^2.
            let (mut effort, mut physical) = (0.0, 0.0);
            for s in 0..24 {
                for (i, v) in p.fleet().iter().enumerate() {
                    if let Some(u) = r.controls[i][s] {
                        let w = &v.control_weight;
                        let qu = [w[(0, 0)] * u[0] + w[(0, 1)] * u[1], w[(1, 0)] * u[0] + w[(1, 1)] * u[1]];
                        effort += 0.5 * (u[0] * qu[0] + u[1] * qu[1]);
                        physical += 0.5 * (u[0] * u[0] + u[1] * u[1]);
                    }
                }
            }
            let last = r.rows.last().expect("rows");
            let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * a.abs().max(b.abs()).max(1e-300);
            assert!(close(effort, last.effort), "{name}: effort {effort} vs {}", last.effort);
            assert!(close(physical, last.physical_effort), "{name}: physical {physical} vs {}", last.physical_effort);
            assert!(physical > 0.0, "{name} never moved");
            assert!(!close(effort, physical), "{name}: Qu is not the identity, yet effort {effort} = {physical}");
            // The lost vehicle gave no control from step 13 on.
            assert!(r.controls[1][13..].iter().all(Option::is_none), "{name}: vehicle 1 flew after it was lost");
            // The filter from the paths: predict, then every flying vehicle measures where it is.
            let n = grid.cells();
            let mut var: Vec<f64> = (0..n).map(|j| p.field().p0.at(j, cell(j)).expect("p0")).collect();
            for s in 0..24 {
                for (j, v) in var.iter_mut().enumerate() {
                    let (a, w) = (p.field().a.at(j, cell(j)).expect("a"), p.field().w.at(j, cell(j)).expect("w"));
                    *v = a * a * *v + w;
                }
                for (j, var) in var.iter_mut().enumerate() {
                    let mut information = 1.0 / *var;
                    for (i, v) in p.fleet().iter().enumerate() {
                        if i == 1 && s + 1 > 13 {
                            continue;
                        }
                        let x = r.paths[i][s + 1];
                        let z = cell(j);
                        let d2 = (x[0] - z[0]).powi(2) + (x[1] - z[1]).powi(2);
                        information += 1.0 / v.sensor.variance(d2);
                    }
                    *var = 1.0 / information;
                }
                let weighted: f64 = (0..n).map(|j| p.field().t.at(j, cell(j)).expect("t") * var[j]).sum();
                let row = &r.rows[s + 1];
                assert!(
                    (weighted - row.weighted_variance).abs() <= 1e-10 * weighted,
                    "{name}, seed {}, step {}: {weighted} vs {}",
                    r.seed,
                    s + 1,
                    row.weighted_variance
                );
            }
        }
    }
    let names: Vec<String> = results.records.iter().map(|r| r[0].entry.name()).collect();
    assert_eq!(names, ["dao-x0.1", "dao-shrinking-x0.1", "lawnmower-x1.5", "greedy"]);
}

//! The `dao-host` commands on good input: presets, encode/decode round trips, `eval --json`
//! against the library, `gradcheck`, `plan` and `--help` everywhere.
//!
//! (In the dao-host package because only its own tests can locate the binary.)

use std::fs;
use std::path::Path;

use dao_engine::capacity::HostControls;
use dao_engine::session::Session;

use crate::common::{dao_host, ok};

#[test]
fn preset_encode_decode_round_trip_is_identical() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let stdout = ok(&["preset", "paper", "--grid", "7", "--steps", "9", "--p0", "sum", "--beta", "1"], d);
    ok(&["preset", "paper", "--grid", "7", "--steps", "9", "--p0", "sum", "--beta", "1", "-o", "p.json"], d);
    assert_eq!(fs::read_to_string(d.join("p.json")).unwrap(), stdout);
    ok(&["preset", "paper", "--grid", "7", "--steps", "9", "--p0", "sum", "--beta", "1", "-o", "direct.dao"], d);
    ok(&["encode", "p.json", "-o", "p.dao"], d);
    assert_eq!(fs::read(d.join("p.dao")).unwrap(), fs::read(d.join("direct.dao")).unwrap());
    ok(&["decode", "p.dao", "-o", "back.json"], d);
    assert_eq!(fs::read_to_string(d.join("back.json")).unwrap(), stdout);
    assert_eq!(ok(&["decode", "p.dao"], d), stdout);
    // Encoding the decoded JSON gives the same bytes again.
    ok(&["encode", "back.json", "-o", "again.dao"], d);
    assert_eq!(fs::read(d.join("again.dao")).unwrap(), fs::read(d.join("p.dao")).unwrap());
    // The default preset is the paper's example.
    let v: serde_json::Value = serde_json::from_str(&ok(&["preset", "paper"], d)).unwrap();
    assert_eq!(v["grid"]["nx"], 101);
    assert_eq!(v["horizon"]["steps"], 300);
    assert_eq!(v["vehicles"][0]["sensor"]["camera"]["beta"], 0.1);
    assert_eq!(v["field"]["p0"]["bumps"]["base"], 0.0);
}

#[test]
fn eval_json_matches_the_library() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    ok(&["preset", "paper", "--grid", "9", "--steps", "12", "-o", "s.dao"], d);
    let bytes = fs::read(d.join("s.dao")).unwrap();
    for precision in ["f64", "f32"] {
        let text = ok(&["eval", "s.dao", "--json", "--precision", precision], d);
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        let keys: Vec<&str> = v.as_object().unwrap().keys().map(String::as_str).collect();
        let mut expected = vec!["cost", "effort_term", "gradient", "lanes", "precision", "trace_term"];
        expected.sort_unstable();
        let mut sorted = keys.clone();
        sorted.sort_unstable();
        assert_eq!(sorted, expected);
        assert_eq!(v["precision"], precision);
        let bytes = bytes.clone();
        let lib = {
            if precision == "f64" {
                let mut ev = Session::<f64>::load(&bytes).unwrap();
                let u = Box::new(ev.initial().clone());
                ev.evaluation(&u).unwrap()
            } else {
                let mut ev = Session::<f32>::load(&bytes).unwrap();
                let u = Box::new(ev.initial().clone());
                ev.evaluation(&u).unwrap()
            }
        };
        assert_eq!(v["cost"].as_f64().unwrap(), lib.cost);
        assert_eq!(v["trace_term"].as_f64().unwrap(), lib.trace_term);
        assert_eq!(v["effort_term"].as_f64().unwrap(), lib.effort_term);
        let grad: Vec<Vec<Vec<f64>>> = serde_json::from_value(v["gradient"].clone()).unwrap();
        assert_eq!(grad, lib.gradient);
        assert_eq!(grad.len(), 2);
        assert_eq!(grad[0].len(), 12);
        assert_eq!(grad[0][0].len(), 2);
    }
    let summary = ok(&["eval", "s.dao"], d);
    assert!(summary.contains("J ") && summary.contains("gradient"), "{summary}");
}

#[test]
fn eval_at_given_controls() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    ok(&["preset", "paper", "--grid", "5", "--steps", "3", "-o", "s.json"], d);
    let zero = serde_json::json!({"controls": [vec![[0.0, 0.0]; 3], vec![[0.0, 0.0]; 3]]});
    fs::write(d.join("zero.json"), zero.to_string()).unwrap();
    let v: serde_json::Value =
        serde_json::from_str(&ok(&["eval", "s.json", "--controls", "zero.json", "--json"], d)).unwrap();
    assert_eq!(v["effort_term"].as_f64().unwrap(), 0.0);
    let at_arc: serde_json::Value = serde_json::from_str(&ok(&["eval", "s.json", "--json"], d)).unwrap();
    assert!(at_arc["effort_term"].as_f64().unwrap() > 0.0);
    assert_ne!(v["cost"], at_arc["cost"]);
}

#[test]
fn gradcheck_passes_on_small_presets() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    ok(&["preset", "paper", "--grid", "11", "--steps", "20", "-o", "s.json"], d);
    for precision in ["f64", "f32"] {
        let table = ok(&["gradcheck", "s.json", "--samples", "10", "--precision", precision], d);
        assert_eq!(table.lines().count(), 12, "{table}");
        assert!(table.lines().last().unwrap().ends_with(": ok"), "{table}");
    }
    ok(&["preset", "paper", "--grid", "11", "--steps", "20", "--beta", "1", "--p0", "uniform", "-o", "u.dao"], d);
    ok(&["gradcheck", "u.dao"], d);
}

#[test]
fn plan_improves_and_its_controls_evaluate_to_its_cost() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    ok(&["preset", "paper", "--grid", "11", "--steps", "20", "-o", "s.json"], d);
    let summary = ok(&["plan", "s.json", "--precision", "f64", "--max-iters", "15", "-o", "plan.json"], d);
    assert!(summary.contains("->"), "{summary}");
    let plan: serde_json::Value = serde_json::from_str(&fs::read_to_string(d.join("plan.json")).unwrap()).unwrap();
    for key in
        ["controls", "waypoints", "cost", "trace_term", "effort_term", "status", "iterations", "evaluations", "history"]
    {
        assert!(plan.get(key).is_some(), "plan lacks {key}");
    }
    let history: Vec<f64> = serde_json::from_value(plan["history"].clone()).unwrap();
    assert!(history.windows(2).all(|w| w[1] <= w[0]), "{history:?}");
    assert!(plan["cost"].as_f64().unwrap() < history[0]);
    assert!(plan["iterations"].as_u64().unwrap() <= 15);
    let waypoints: Vec<Vec<[f64; 2]>> = serde_json::from_value(plan["waypoints"].clone()).unwrap();
    assert_eq!(waypoints.len(), 2);
    assert_eq!(waypoints[0].len(), 21);
    assert_eq!(waypoints[0][0], [0.0, 0.0]);
    // The plan is a controls file: evaluating it gives its cost, bit for bit.
    let again: serde_json::Value =
        serde_json::from_str(&ok(&["eval", "s.json", "--controls", "plan.json", "--json"], d)).unwrap();
    assert_eq!(again["cost"], plan["cost"]);
    // The waypoints are the rollout of the plan's controls.
    let bytes = fs::read(d.join("s.json")).unwrap();
    let table: Vec<Vec<Vec<f64>>> = serde_json::from_value(plan["controls"].clone()).unwrap();
    let expected = {
        let bytes = dao_engine::format::scenario::to_postcard(
            &dao_engine::format::scenario::from_json(std::str::from_utf8(&bytes).unwrap()).unwrap(),
        )
        .unwrap();
        let mut ev = Session::<f64>::load(&bytes).unwrap();
        let u: Box<HostControls<f64>> = ev.controls_of(&table).unwrap();
        ev.waypoints(&u).unwrap()
    };
    assert_eq!(waypoints, expected);
    // f32 (the default) to stdout, stopped by a time limit.
    let out = dao_host(&["plan", "s.json", "--time-limit", "0.000001"], d);
    assert!(out.status.success());
    let plan: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(plan["status"], "budget");
    assert!(String::from_utf8_lossy(&out.stderr).contains("f32 plan (lanes B = 8, L-BFGS pairs M = 20), budget"));
}

/// `--lanes` and `--pairs` are recorded with the result and change its bits (so a vehicle's
/// configuration must be named to be reproduced); the thread count does not; counts the host
/// is not built for are errors naming the option.
#[test]
fn lanes_and_pairs_are_reported_and_set_the_bits() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    ok(&["preset", "paper", "--grid", "21", "--steps", "30", "-o", "s.json"], d);
    let plan = |extra: &[&str], out: &str| -> serde_json::Value {
        let mut args = vec!["plan", "s.json", "--max-iters", "12", "-o", out];
        args.extend_from_slice(extra);
        ok(&args, d);
        serde_json::from_str(&fs::read_to_string(d.join(out)).unwrap()).unwrap()
    };
    let default = plan(&[], "a.json");
    assert_eq!((default["lanes"].as_u64(), default["pairs"].as_u64()), (Some(8), Some(20)));
    let vehicle = plan(&["--lanes", "2", "--pairs", "4"], "b.json");
    assert_eq!((vehicle["lanes"].as_u64(), vehicle["pairs"].as_u64()), (Some(2), Some(4)));
    assert_ne!(vehicle["controls"], default["controls"]);
    let threaded = plan(&["--lanes", "2", "--pairs", "4", "--threads", "2"], "c.json");
    assert_eq!(threaded["controls"], vehicle["controls"]);
    let lanes4: serde_json::Value =
        serde_json::from_str(&ok(&["eval", "s.json", "--json", "--lanes", "4"], d)).unwrap();
    assert_eq!(lanes4["lanes"].as_u64(), Some(4));
    for (option, value) in [("--lanes", "3"), ("--pairs", "21"), ("--pairs", "0")] {
        let out = dao_host(&["plan", "s.json", option, value], d);
        assert!(!out.status.success());
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.starts_with(&format!("dao-host: {option}: must be ")) && err.contains(&format!("got {value}")),
            "{err}"
        );
    }
}

#[test]
fn every_command_has_help() {
    let dir = tempfile::tempdir().unwrap();
    for args in [
        &["--help"][..],
        &["preset", "--help"],
        &["preset", "paper", "--help"],
        &["encode", "--help"],
        &["decode", "--help"],
        &["eval", "--help"],
        &["gradcheck", "--help"],
        &["plan", "--help"],
    ] {
        let text = ok(args, dir.path());
        assert!(text.contains("Usage: dao-host"), "{args:?}: {text}");
    }
    assert!(ok(&["--version"], dir.path()).starts_with("dao-host "));
}

/// A scenario using every part of the format: explicit arrays, a probe on a schedule with
/// penalties and limits, a unicycle, a one-control linear vehicle, a fixed sensor, growth.
fn mixed(d: &Path) {
    ok(&["preset", "paper", "--grid", "9", "--steps", "12", "-o", "base.json"], d);
    let mut s: serde_json::Value = serde_json::from_str(&fs::read_to_string(d.join("base.json")).unwrap()).unwrap();
    s["field"]["p0"] = serde_json::json!({"explicit": (0..81).map(|j| 1.0 + 0.01 * f64::from(j)).collect::<Vec<_>>()});
    s["field"]["w"] = serde_json::json!({"uniform": 0.01});
    s["field"]["growth"] = serde_json::json!({"gamma": 0.05, "kappa": 10.0, "estimate": {"uniform": 1.0}});
    s["horizon"]["forecast"] = 15.into();
    s["vehicles"][1]["control_limits"] = serde_json::json!([0.4, 0.4]);
    s["vehicles"][1]["sensor"] = serde_json::json!({"probe": {"r0": 0.05, "sigma": 15.0}});
    s["vehicles"][1]["schedule"] = serde_json::json!({"every": {"period": 2, "offset": 1}});
    s["vehicles"][1]["penalties"] = serde_json::json!({
        "running": [{"keep_in": {"min": [0.0, 0.0], "max": [100.0, 100.0], "weight": 1.0}}],
        "terminal": [{"return_to": {"point": [0.0, 0.0], "weight": 0.01}}]
    });
    let vehicles = s["vehicles"].as_array_mut().unwrap();
    vehicles.push(serde_json::json!({
        "dynamics": {"unicycle": {"dt": 1.0}}, "sensor": {"camera": {"beta": 0.1, "eps": 0.001}},
        "initial": [50.0, 50.0, 0.0, 0.5], "control_weight": [1.0, 0.0, 0.0, 1.0], "control_limits": null,
        "controls": []
    }));
    vehicles.push(serde_json::json!({
        "dynamics": {"linear": {"state_dim": 2, "control_dim": 1, "f": [1.0, 1.0, 0.0, 0.9], "g": [0.0, 1.0],
                                "position": [0, 0]}},
        "sensor": {"camera": {"beta": 1.0, "eps": 0.001}}, "initial": [10.0, 0.0], "control_weight": [2.0],
        "control_limits": [1.0], "controls": vec![0.1; 12]
    }));
    s["fixed_sensors"] = serde_json::json!([
        {"position": [50.0, 50.0], "sensor": {"camera": {"beta": 1.0, "eps": 0.01}}, "schedule": {"steps": [3, 6, 9]}}
    ]);
    fs::write(d.join("mixed.json"), serde_json::to_string(&s).unwrap()).unwrap();
}

#[test]
fn every_part_of_the_format_evaluates_checks_and_plans() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    mixed(d);
    ok(&["encode", "mixed.json", "-o", "mixed.dao"], d);
    ok(&["decode", "mixed.dao", "-o", "back.json"], d);
    ok(&["encode", "back.json", "-o", "again.dao"], d);
    assert_eq!(fs::read(d.join("again.dao")).unwrap(), fs::read(d.join("mixed.dao")).unwrap());
    let v: serde_json::Value = serde_json::from_str(&ok(&["eval", "mixed.dao", "--json"], d)).unwrap();
    let grad: Vec<Vec<Vec<f64>>> = serde_json::from_value(v["gradient"].clone()).unwrap();
    assert_eq!(grad.iter().map(|g| g[0].len()).collect::<Vec<_>>(), vec![2, 2, 2, 1], "control_dim per vehicle");
    assert!(grad.iter().all(|g| g.len() == 12));
    ok(&["gradcheck", "mixed.dao", "--samples", "24"], d);
    ok(&["plan", "mixed.dao", "--precision", "f64", "--max-iters", "10", "-o", "plan.json"], d);
    let plan: serde_json::Value = serde_json::from_str(&fs::read_to_string(d.join("plan.json")).unwrap()).unwrap();
    let controls: Vec<Vec<Vec<f64>>> = serde_json::from_value(plan["controls"].clone()).unwrap();
    assert!(controls[1].iter().flatten().all(|u| u.abs() <= 0.4), "vehicle 1's limits hold");
    assert!(controls[3].iter().flatten().all(|u| u.abs() <= 1.0), "vehicle 3's limit holds");
    let again: serde_json::Value =
        serde_json::from_str(&ok(&["eval", "mixed.dao", "--controls", "plan.json", "--json"], d)).unwrap();
    assert_eq!(again["cost"], plan["cost"]);
}

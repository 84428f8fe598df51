//! The `dao-host` commands on good input: presets, encode/decode round trips, `eval --json`
//! against the library, `gradcheck`, `plan` and `--help` everywhere.
//!
//! (In the dao-host package because only its own tests can locate the binary.)

use std::fs;
use std::path::Path;
use std::process::{Command, Output};

use dao_host::capacity::HostControls;
use dao_host::evaluator::Evaluator;
use dao_host::stack::on_large_stack;

fn dao_host(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_dao-host")).args(args).current_dir(dir).output().expect("run dao-host")
}

fn ok(args: &[&str], dir: &Path) -> String {
    let out = dao_host(args, dir);
    assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8(out.stdout).unwrap()
}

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
        let mut expected = vec!["cost", "effort_term", "gradient", "precision", "trace_term"];
        expected.sort_unstable();
        let mut sorted = keys.clone();
        sorted.sort_unstable();
        assert_eq!(sorted, expected);
        assert_eq!(v["precision"], precision);
        let bytes = bytes.clone();
        let lib = on_large_stack(move || {
            if precision == "f64" {
                let mut ev = Evaluator::<f64>::load(&bytes).unwrap();
                let u = Box::new(ev.initial().clone());
                ev.evaluation(&u).unwrap()
            } else {
                let mut ev = Evaluator::<f32>::load(&bytes).unwrap();
                let u = Box::new(ev.initial().clone());
                ev.evaluation(&u).unwrap()
            }
        })
        .unwrap();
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
    let zero = serde_json::json!({"controls": [[[0.0, 0.0]; 3], [[0.0, 0.0]; 3]]});
    fs::write(d.join("zero.json"), zero.to_string()).unwrap();
    let v: serde_json::Value = serde_json::from_str(&ok(&["eval", "s.json", "--controls", "zero.json", "--json"], d)).unwrap();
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
    for key in ["controls", "waypoints", "cost", "trace_term", "effort_term", "status", "iterations", "evaluations", "history"]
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
    let expected = on_large_stack(move || {
        let bytes = dao_host::scenario::to_postcard(&dao_host::scenario::from_json(std::str::from_utf8(&bytes).unwrap()).unwrap())
            .unwrap();
        let mut ev = Evaluator::<f64>::load(&bytes).unwrap();
        let u: Box<HostControls<f64>> = ev.controls_of(&table).unwrap();
        ev.waypoints(&u).unwrap()
    })
    .unwrap();
    assert_eq!(waypoints, expected);
    // f32 (the default) to stdout, stopped by a time limit.
    let out = dao_host(&["plan", "s.json", "--time-limit", "0.000001"], d);
    assert!(out.status.success());
    let plan: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(plan["status"], "time_limit");
    assert!(String::from_utf8_lossy(&out.stderr).contains("f32 plan, time_limit"));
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

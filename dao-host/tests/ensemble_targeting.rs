//! The targeting preset end to end through the binary: it is written as JSON with its
//! ensemble (never as postcard), `eval` gives a finite `J` and gradient that agree in f32 and
//! f64, `plan` lowers `J` and draws the three-panel picture, the other commands refuse the
//! host-only member, and a file ensemble without the `netcdf` feature says how to build.

use std::fs;

use crate::common::{dao_host, ok};

/// `eval --json` of `file` in `precision`: cost and gradient.
fn eval(file: &str, precision: &str, dir: &std::path::Path) -> (f64, Vec<f64>) {
    let v: serde_json::Value =
        serde_json::from_str(&ok(&["eval", file, "--json", "--precision", precision, "--threads", "2"], dir)).unwrap();
    let grad: Vec<f64> = v["gradient"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|vehicle| vehicle.as_array().unwrap().iter())
        .flat_map(|step| step.as_array().unwrap().iter().map(|g| g.as_f64().unwrap()))
        .collect();
    (v["cost"].as_f64().unwrap(), grad)
}

#[test]
fn the_targeting_preset_evaluates_plans_and_draws() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    ok(&["preset", "targeting", "--grid", "21", "--steps", "20", "--members", "12", "-o", "t.json"], d);
    let v: serde_json::Value = serde_json::from_str(&fs::read_to_string(d.join("t.json")).unwrap()).unwrap();
    assert_eq!(v["ensemble"]["builtin"]["members"].as_u64(), Some(12));
    assert_eq!((v["horizon"]["steps"].as_u64(), v["horizon"]["forecast"].as_u64()), (Some(20), Some(100)));

    let (j64, g64) = eval("t.json", "f64", d);
    let (j32, g32) = eval("t.json", "f32", d);
    assert!(j64.is_finite() && j64 > 0.0);
    assert!(g64.iter().all(|g| g.is_finite()) && g64.iter().any(|g| *g != 0.0));
    assert!((j64 - j32).abs() <= 1e-3 * j64, "{j64} vs {j32}");
    let scale = g64.iter().fold(0.0f64, |m, g| m.max(g.abs()));
    for (a, b) in g64.iter().zip(&g32) {
        assert!((a - b).abs() <= 1e-3 * scale, "{a} vs {b}");
    }

    ok(&["plan", "t.json", "--precision", "f64", "--max-iters", "10", "-o", "plan.json", "--picture", "t.png"], d);
    let plan: serde_json::Value = serde_json::from_str(&fs::read_to_string(d.join("plan.json")).unwrap()).unwrap();
    let history: Vec<f64> = serde_json::from_value(plan["history"].clone()).unwrap();
    assert!(plan["cost"].as_f64().unwrap() < history[0]);
    assert_eq!(plan["waypoints"][0].as_array().unwrap().len(), 21);
    for f in ["t.png", "t.svg"] {
        assert!(fs::metadata(d.join(f)).unwrap().len() > 1000, "{f}");
    }
    // The plan file is an ordinary controls file for `eval`.
    let (at_plan, _) = {
        let v: serde_json::Value =
            serde_json::from_str(&ok(&["eval", "t.json", "--json", "--controls", "plan.json"], d)).unwrap();
        (v["cost"].as_f64().unwrap(), ())
    };
    assert!((at_plan - plan["cost"].as_f64().unwrap()).abs() <= 1e-9 * at_plan.abs());
}

#[test]
fn the_host_only_member_is_refused_where_it_cannot_go() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let out = dao_host(&["preset", "targeting", "-o", "t.dao"], d);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("postcard scenarios do not carry"));
    assert!(!d.join("t.dao").exists());
    ok(&["preset", "targeting", "--grid", "11", "--steps", "5", "--members", "4", "-o", "t.json"], d);
    let out = dao_host(&["encode", "t.json", "-o", "t.dao"], d);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("ensemble: the ensemble section is host only"));

    let text = fs::read_to_string(d.join("t.json")).unwrap();
    let bad = text.replace("\"members\": 4", "\"members\": 1");
    fs::write(d.join("bad.json"), bad).unwrap();
    let out = dao_host(&["eval", "bad.json"], d);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("bad.json: ensemble.builtin.members: an ensemble needs at least 2 members, got 1"), "{err}");

    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    // The builtin is localised by the default rule; the file states the same localisation.
    let b = &v["ensemble"]["builtin"];
    let radius = dao_engine::format::ensemble::RADIUS_PER_LENGTH * b["length"].as_f64().unwrap();
    let localisation = serde_json::json!({"radius": radius, "current": b["current"].clone()});
    v["ensemble"] = serde_json::json!({"file": {"path": "members.nc", "localisation": localisation}});
    fs::write(d.join("file.json"), serde_json::to_string(&v).unwrap()).unwrap();
    let out = dao_host(&["eval", "file.json"], d);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    if cfg!(feature = "netcdf") {
        assert!(err.contains("members.nc"), "{err}");
    } else {
        assert!(err.contains("--features netcdf"), "{err}");
    }
}

/// `ensemble write` and reading the file back (localised alike) give the same `J` as the built-in
/// ensemble.
#[cfg(feature = "netcdf")]
#[test]
fn a_written_ensemble_reads_back_as_a_file_ensemble() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    ok(&["preset", "targeting", "--grid", "11", "--steps", "6", "--members", "5", "-o", "t.json"], d);
    ok(&["ensemble", "write", "t.json", "-o", "members.nc"], d);
    let mut v: serde_json::Value = serde_json::from_str(&fs::read_to_string(d.join("t.json")).unwrap()).unwrap();
    // The builtin is localised by the default rule; the file states the same localisation.
    let b = &v["ensemble"]["builtin"];
    let radius = dao_engine::format::ensemble::RADIUS_PER_LENGTH * b["length"].as_f64().unwrap();
    let localisation = serde_json::json!({"radius": radius, "current": b["current"].clone()});
    v["ensemble"] = serde_json::json!({"file": {"path": "members.nc", "localisation": localisation}});
    fs::create_dir(d.join("sub")).unwrap();
    fs::rename(d.join("members.nc"), d.join("sub/members.nc")).unwrap();
    fs::write(d.join("sub/file.json"), serde_json::to_string(&v).unwrap()).unwrap();
    let (built, _) = eval("t.json", "f64", d);
    // Run from `d`: the file's relative path is taken from the scenario's directory, `sub`.
    let (read, _) = eval("sub/file.json", "f64", d);
    assert!((built - read).abs() <= 1e-9 * built.abs(), "{built} vs {read}");
}

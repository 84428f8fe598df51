//! `dao-host export`: a plan over a scenario with a geography, written as the files a ground
//! station loads, read back here as plain JSON and text (the Python tests read them with
//! pymavlink, the `geojson` package and pyproj).

use std::fs;
use std::path::Path;

use serde_json::Value;

use crate::common::{dao_host, ok};

/// A temporary directory with `bay.json` (the paper preset on 5 x 5 points, K = 4, over
/// Monterey Bay on the local plane), `plain.json` (the same without a geography) and
/// `plan.json` (its plan).
fn placed() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let small = ["preset", "paper", "--grid", "5", "--steps", "4"];
    ok(&[&small[..], &["--geography", "local", "-o", "bay.json"]].concat(), d);
    ok(&[&small[..], &["-o", "plain.json"]].concat(), d);
    ok(&["plan", "bay.json", "-o", "plan.json"], d);
    dir
}

fn json(path: &Path) -> Value {
    serde_json::from_str(&fs::read_to_string(path).unwrap()).unwrap()
}

/// The `kind` features of a GeoJSON collection.
fn features<'a>(g: &'a Value, kind: &str) -> Vec<&'a Value> {
    g["features"].as_array().unwrap().iter().filter(|f| f["properties"]["kind"] == kind).collect()
}

/// The `(latitude, longitude)` of the `MAV_CMD_NAV_WAYPOINT` lines of a `QGC WPL 110` file,
/// after the home line.
fn wpl_waypoints(text: &str) -> Vec<(f64, f64)> {
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("QGC WPL 110"));
    let home: Vec<&str> = lines.next().unwrap().split('\t').collect();
    assert_eq!((home[0], home[3]), ("0", "16"), "item 0 is the home position");
    lines
        .map(|l| l.split('\t').collect::<Vec<_>>())
        .inspect(|f| assert_eq!(f.len(), 12, "{f:?}"))
        .filter(|f| f[3] == "16")
        .map(|f| (f[8].parse().unwrap(), f[9].parse().unwrap()))
        .collect()
}

#[test]
fn every_format_tells_the_same_waypoints() {
    let dir = placed();
    let d = dir.path();
    let out = ok(&["export", "bay.json", "plan.json", "-o", "out"], d);
    let names = ["plan.geojson", "vehicle-0.plan", "vehicle-0.waypoints", "vehicle-1.plan", "vehicle-1.waypoints"];
    for name in names {
        assert!(out.contains(&format!("wrote out/{name}")), "{out}");
    }
    let g = json(&d.join("out/plan.geojson"));
    assert_eq!(g["type"], "FeatureCollection");
    assert_eq!(features(&g, "forecast_variance").len(), 25);
    assert_eq!(features(&g, "start").len(), 2);
    for v in 0..2 {
        let path = features(&g, "path").into_iter().find(|f| f["properties"]["vehicle"] == v).unwrap();
        let vertices = path["geometry"]["coordinates"].as_array().unwrap();
        let times: Vec<f64> =
            path["properties"]["times"].as_array().unwrap().iter().map(|t| t.as_f64().unwrap()).collect();
        // K = 4 steps of the preset geography's 60 s: a vertex per step.
        assert_eq!(times, [0.0, 60.0, 120.0, 180.0, 240.0]);
        assert_eq!(vertices.len(), 5);
        let waypoints: Vec<(f64, f64)> = features(&g, "waypoint")
            .into_iter()
            .filter(|f| f["properties"]["vehicle"] == v)
            .map(|f| {
                (f["geometry"]["coordinates"][1].as_f64().unwrap(), f["geometry"]["coordinates"][0].as_f64().unwrap())
            })
            .collect();
        // The same numbers, to the bit, in the text file and the QGroundControl items.
        assert_eq!(
            wpl_waypoints(&fs::read_to_string(d.join(format!("out/vehicle-{v}.waypoints"))).unwrap()),
            waypoints
        );
        let plan = json(&d.join(format!("out/vehicle-{v}.plan")));
        let items: Vec<(f64, f64)> = plan["mission"]["items"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|i| i["command"] == 16)
            .map(|i| (i["params"][4].as_f64().unwrap(), i["params"][5].as_f64().unwrap()))
            .collect();
        assert_eq!(items, waypoints);
        // The first and last waypoints are the path's ends.
        let end = |c: &Value| (c[1].as_f64().unwrap(), c[0].as_f64().unwrap());
        assert_eq!(waypoints.first(), Some(&end(&vertices[0])));
        assert_eq!(waypoints.last(), Some(&end(&vertices[4])));
    }
}

#[test]
fn the_thinning_rule_is_obeyed() {
    let dir = placed();
    let d = dir.path();
    let count = |args: &[&str]| {
        let _ = fs::remove_dir_all(d.join("out"));
        ok(&[&["export", "bay.json", "plan.json", "--format", "geojson", "-o", "out"], args].concat(), d);
        features(&json(&d.join("out/plan.geojson")), "waypoint").len()
    };
    // Every step of both vehicles; every 3rd (0, 3) and the last (4); a tolerance as large as
    // the grid keeps only the ends.
    assert_eq!(count(&["--every", "1"]), 2 * 5);
    assert_eq!(count(&["--every", "3"]), 2 * 3);
    assert_eq!(count(&["--tolerance", "1e6"]), 2 * 2);
    assert!(!d.join("out/vehicle-0.plan").exists(), "--format geojson wrote only the GeoJSON");
}

#[test]
fn bad_exports_are_named_and_write_nothing() {
    let dir = placed();
    let d = dir.path();
    fs::create_dir(d.join("out")).unwrap();
    fs::write(d.join("out/vehicle-0.plan"), b"previous").unwrap();
    ok(&["preset", "paper", "--grid", "5", "--steps", "5", "--geography", "utm", "-o", "longer.json"], d);
    ok(&["plan", "longer.json", "-o", "longer-plan.json"], d);
    let cases: [(&[&str], &str); 6] = [
        (&["encode", "bay.json", "-o", "bay.dao"], "bay.json: geography: the geography section is host only"),
        (&["export", "plain.json", "plan.json", "-o", "out"], "plain.json: has no `geography` member"),
        (&["export", "bay.json", "plan.json", "--every", "0", "-o", "out"], "--every: must be a step count >= 1"),
        (&["export", "bay.json", "plan.json", "--tolerance", "-1", "-o", "out"], "--tolerance: must be a distance"),
        (&["export", "bay.json", "longer-plan.json", "-o", "out"], "longer-plan.json: "),
        (&["preset", "paper", "--geography", "local", "-o", "bay.dao"], "--geography adds a host-only member"),
    ];
    for (args, expect) in cases {
        let run = dao_host(args, d);
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert_eq!(run.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(expect) && !stderr.contains("panicked"), "{args:?}: {stderr}");
    }
    assert!(!d.join("bay.dao").exists());
    let left: Vec<_> = fs::read_dir(d.join("out")).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(left, ["vehicle-0.plan"], "only the earlier file");
    assert_eq!(fs::read(d.join("out/vehicle-0.plan")).unwrap(), b"previous");
    // A UTM export of the longer plan goes through.
    ok(&["export", "longer.json", "longer-plan.json", "--format", "wpl", "-o", "utm"], d);
    assert!(d.join("utm/vehicle-1.waypoints").exists());
}

//! `dao-host replay`: the live loop fed the measurement log that `dao-host mission --logs`
//! wrote of its own simulated DAO run gives that run's controls and weighted variances bit for
//! bit (the run itself is the reference: nothing here is a stored number); hostile logs are
//! refused naming the line and the column, and leave the output directory as it was.

use std::fs;
use std::path::Path;

use crate::common::{dao_host, ok};

/// `m.json`: the mission preset on 11 x 11 points, K = 6, with a fixed probe at (35, 65)
/// (so the log has fixed readings too); `bay.json`: the same over Monterey Bay.
fn scenarios(d: &Path) {
    ok(&["preset", "mission", "--grid", "11", "--steps", "6", "-o", "m.json"], d);
    ok(&["preset", "mission", "--grid", "11", "--steps", "6", "--geography", "local", "-o", "bay.json"], d);
    for name in ["m.json", "bay.json"] {
        let path = d.join(name);
        let mut s: serde_json::Value = serde_json::from_str(&fs::read_to_string(&path).unwrap()).unwrap();
        s["fixed_sensors"] =
            serde_json::json!([{"position": [35.0, 65.0], "sensor": {"probe": {"r0": 0.5, "sigma": 20.0}}}]);
        fs::write(&path, serde_json::to_string_pretty(&s).unwrap()).unwrap();
    }
}

/// The `weighted_variance` column of `dao.csv` for `seed`, as written.
fn mission_variances(csv: &str, seed: u64) -> Vec<String> {
    csv.lines()
        .skip(1)
        .map(|l| l.split(',').collect::<Vec<_>>())
        .filter(|f| f[0] == seed.to_string())
        .map(|f| f[2].to_string())
        .collect()
}

/// The `weighted_variance` column of replay's `steps.csv`, as written.
fn replay_variances(csv: &str) -> Vec<String> {
    csv.lines().skip(1).map(|l| l.split(',').nth(1).unwrap().to_string()).collect()
}

#[test]
fn a_simulated_run_replays_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    scenarios(d);
    for (scenario, precision) in [("m.json", "f64"), ("m.json", "f32"), ("bay.json", "f64")] {
        let common = ["--replan-every", "3", "--evals", "8", "--precision", precision];
        let flown = ["mission", scenario, "--steps", "14", "--seeds", "2", "--strategies", "dao"];
        let current = ["--current", "0.15,0.1", "--current-walk", "0.02", "--no-figures", "--logs", "--out", "mo"];
        ok(&[&flown[..], &common, &current].concat(), d);
        let dao = fs::read_to_string(d.join("mo/dao.csv")).unwrap();
        for seed in [0, 1] {
            let log = format!("mo/dao-seed-{seed}.log.csv");
            let text = fs::read_to_string(d.join(&log)).unwrap();
            assert!(text.contains(",fixed-0,35,65,0,"), "the log has the fixed probe's readings");
            if scenario == "bay.json" {
                assert!(text.lines().nth(1).unwrap().starts_with("60,vehicle-0,"), "times in seconds");
            }
            ok(&[&["replay", scenario, log.as_str()][..], &common, &["-o", "ro"]].concat(), d);
            let controls = fs::read_to_string(d.join(format!("mo/dao-seed-{seed}.controls.csv"))).unwrap();
            assert_eq!(controls.lines().count(), 1 + 14 * 2, "a control per vehicle and step");
            assert_eq!(
                fs::read_to_string(d.join("ro/controls.csv")).unwrap(),
                controls,
                "{scenario} {precision} seed {seed}"
            );
            let replayed = replay_variances(&fs::read_to_string(d.join("ro/steps.csv")).unwrap());
            assert_eq!(replayed, mission_variances(&dao, seed), "{scenario} {precision} seed {seed}");
            let replans = fs::read_to_string(d.join("ro/replans.csv")).unwrap();
            let steps: Vec<&str> = replans.lines().skip(1).map(|l| l.split(',').next().unwrap()).collect();
            assert_eq!(steps, ["0", "3", "6", "9", "12"]);
            if scenario == "bay.json" {
                for name in
                    ["replan-0003-vehicle-1.plan", "replan-0003-vehicle-0.waypoints", "replan-0012-plan.geojson"]
                {
                    assert!(d.join("ro").join(name).is_file(), "{name}");
                }
            }
            fs::remove_dir_all(d.join("ro")).unwrap();
        }
        fs::remove_dir_all(d.join("mo")).unwrap();
    }
}

#[test]
fn hostile_logs_name_the_line_and_the_column() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    scenarios(d);
    let flown = ["mission", "m.json", "--steps", "4", "--seeds", "1", "--strategies", "dao", "--evals", "4"];
    ok(&[&flown[..], &["--no-figures", "--logs", "--out", "mo"]].concat(), d);
    let good = fs::read_to_string(d.join("mo/dao-seed-0.log.csv")).unwrap();
    let lines: Vec<&str> = good.lines().collect();
    // Line numbers from 1: the header is line 1, the first fix line 2.
    let edit = |n: usize, f: &dyn Fn(&str) -> String| {
        let mut l: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
        l[n - 1] = f(&l[n - 1]);
        l.join("\n") + "\n"
    };
    let field = |line: &str, k: usize, v: &str| {
        let mut f: Vec<&str> = line.split(',').collect();
        f[k] = v;
        f.join(",")
    };
    let first_reading = lines.iter().position(|l| l.contains(",0,") && !l.ends_with(",,,")).unwrap() + 1;
    let last_step_line = lines.iter().position(|l| l.starts_with("4,")).unwrap() + 1;
    let cases: Vec<(&str, String, String)> = vec![
        (
            "unsorted times",
            edit(last_step_line, &|l| field(l, 0, "1")),
            format!("line {last_step_line}: time: 1 is before"),
        ),
        (
            "NaN value",
            edit(first_reading + 3, &|l| field(l, 5, "NaN")),
            format!("line {}: value: NaN is not finite", first_reading + 3),
        ),
        (
            "unknown sensor",
            edit(2, &|l| field(l, 1, "vehicle-x")),
            "line 2: sensor: `vehicle-x` is not a sensor".into(),
        ),
        (
            "a sensor the scenario lacks",
            edit(2, &|l| field(l, 1, "vehicle-9")),
            "line 2 (step 1): fixes[0].vehicle: vehicle-9 is not a vehicle".into(),
        ),
        ("off the grid", edit(2, &|l| field(l, 2, "1e6")), "line 2 (step 1): fixes[0].position: (1000000, ".into()),
        (
            "a cell off the grid",
            edit(first_reading, &|l| field(l, 4, "121")),
            format!("line {first_reading}: cell: `121` is not a cell"),
        ),
        (
            "truncated mid-reading",
            lines[..first_reading + 10].join("\n") + "\n",
            "after 11 of its 121 cells: is the file truncated?".into(),
        ),
        (
            "truncated mid-line",
            lines[..first_reading + 10].join("\n") + "\n" + &lines[first_reading + 10][..9],
            format!("line {}: line: ", first_reading + 11),
        ),
        (
            "a noise the model does not give",
            edit(first_reading, &|l| field(l, 6, "123")),
            "noise[0]: 123 disagrees with the scenario's sensor model".into(),
        ),
        ("a bad header", edit(1, &|_| "t,who,x,y,cell,value".into()), "line 1: header".into()),
    ];
    fs::create_dir(d.join("ro")).unwrap();
    fs::write(d.join("ro/keep.txt"), "an earlier result").unwrap();
    for (what, text, expected) in cases {
        fs::write(d.join("bad.csv"), &text).unwrap();
        let out = dao_host(&["replay", "m.json", "bad.csv", "--evals", "4", "-o", "ro"], d);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{what}: {stderr}");
        assert!(stderr.contains("bad.csv") && stderr.contains(&expected), "{what}: expected {expected:?} in {stderr}");
        assert_eq!(stderr.lines().count(), 1, "{what}: one line: {stderr}");
        let left: Vec<_> = fs::read_dir(d.join("ro")).unwrap().map(|e| e.unwrap().file_name()).collect();
        assert_eq!(left, ["keep.txt"], "{what}: nothing written, nothing lost");
        assert_eq!(fs::read_to_string(d.join("ro/keep.txt")).unwrap(), "an earlier result");
    }
}

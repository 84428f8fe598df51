//! Bad input to the `dao-host` binary: every case exits with code 2, prints exactly one line on
//! stderr naming the file and the problem, never panics, and writes no output file.
//!
//! (In the dao-host package because only its own tests can locate the binary; see `common`.)

use std::fs;
use std::path::{Path, PathBuf};

use crate::common::dao_host;

/// A temporary directory holding a small valid scenario as `small.json` and `small.dao`.
fn setup() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    let out = dao_host(&["preset", "paper", "--grid", "5", "--steps", "4", "-o", "small.json"], dir.path());
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let out = dao_host(&["encode", "small.json", "-o", "small.dao"], dir.path());
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    dir
}

/// Runs `args` in `dir` and checks: exit code 2, one stderr line starting `dao-host: ` and
/// containing every piece of `expect`, nothing on stdout, and no file `output` created.
fn fails(dir: &Path, args: &[&str], expect: &[&str], output: Option<&str>) -> String {
    let out = dao_host(args, dir);
    let stderr = String::from_utf8_lossy(&out.stderr).to_string();
    assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
    assert_eq!(stderr.lines().count(), 1, "{args:?}: not one line: {stderr}");
    assert!(stderr.starts_with("dao-host: "), "{args:?}: {stderr}");
    assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
    for piece in expect {
        assert!(stderr.contains(piece), "{args:?}: {stderr:?} lacks {piece:?}");
    }
    assert!(out.stdout.is_empty(), "{args:?}: wrote to stdout");
    if let Some(name) = output {
        assert!(!dir.join(name).exists(), "{args:?}: created {name}");
    }
    let leftovers: Vec<PathBuf> = fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.file_name().is_some_and(|n| n.to_string_lossy().starts_with(".dao-host-")))
        .collect();
    assert!(leftovers.is_empty(), "temporary files left: {leftovers:?}");
    stderr
}

/// The JSON scenario `small.json` after `edit`, written to `name`.
fn edited(dir: &Path, name: &str, edit: impl FnOnce(&mut serde_json::Value)) {
    let mut v: serde_json::Value = serde_json::from_str(&fs::read_to_string(dir.join("small.json")).unwrap()).unwrap();
    edit(&mut v);
    fs::write(dir.join(name), serde_json::to_string_pretty(&v).unwrap()).unwrap();
}

#[test]
fn truncated_and_random_postcard_is_rejected() {
    let dir = setup();
    let d = dir.path();
    let bytes = fs::read(d.join("small.dao")).unwrap();
    for cut in [1, 2, 10, bytes.len() / 2, bytes.len() - 1] {
        fs::write(d.join("cut.dao"), &bytes[..cut]).unwrap();
        fails(d, &["decode", "cut.dao", "-o", "out.json"], &["cut.dao: scenario bytes: "], Some("out.json"));
        fails(d, &["eval", "cut.dao"], &["cut.dao: "], None);
    }
    fs::write(d.join("empty.dao"), b"").unwrap();
    fails(
        d,
        &["decode", "empty.dao", "-o", "out.json"],
        &["empty.dao: scenario bytes: the bytes end early"],
        Some("out.json"),
    );
    let mut long = bytes.clone();
    long.push(0);
    fs::write(d.join("long.dao"), &long).unwrap();
    fails(
        d,
        &["decode", "long.dao", "-o", "out.json"],
        &["long.dao: scenario bytes: trailing bytes"],
        Some("out.json"),
    );
    // Deterministic "random" bytes, with and without a valid version in front.
    let mut x = 0x2545_F491_4F6C_DD1Du64;
    for n in [3usize, 50, 700] {
        let mut noise: Vec<u8> = (0..n)
            .map(|_| {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                (x >> 32) as u8
            })
            .collect();
        fs::write(d.join("noise.dao"), &noise).unwrap();
        fails(d, &["decode", "noise.dao", "-o", "out.json"], &["noise.dao: "], Some("out.json"));
        noise[0] = 1;
        fs::write(d.join("noise.dao"), &noise).unwrap();
        fails(d, &["gradcheck", "noise.dao"], &["noise.dao: "], None);
    }
}

#[test]
fn a_wrong_format_version_is_named() {
    let dir = setup();
    let d = dir.path();
    let mut bytes = fs::read(d.join("small.dao")).unwrap();
    bytes[0] = 7;
    fs::write(d.join("v7.dao"), &bytes).unwrap();
    fails(
        d,
        &["decode", "v7.dao", "-o", "out.json"],
        &[
            "v7.dao: scenario format version 7 is not supported (this build reads version 1; bytes that are not a dao scenario",
        ],
        Some("out.json"),
    );
    edited(d, "v2.json", |v| v["version"] = 2.into());
    fails(
        d,
        &["encode", "v2.json", "-o", "out.dao"],
        &["v2.json: version: scenario format version 2"],
        Some("out.dao"),
    );
}

#[test]
fn bad_numbers_in_json_are_named() {
    let dir = setup();
    let d = dir.path();
    let text = fs::read_to_string(d.join("small.json")).unwrap();
    fs::write(d.join("nan.json"), text.replacen("\"dt\": 1.0", "\"dt\": NaN", 1)).unwrap();
    fails(d, &["encode", "nan.json", "-o", "out.dao"], &["nan.json: ", "line ", "column ", "NaN"], Some("out.dao"));
    fs::write(d.join("inf.json"), text.replacen("\"beta\": 0.1", "\"beta\": 1e999", 1)).unwrap();
    fails(d, &["eval", "inf.json"], &["inf.json: vehicles[0].sensor.camera.beta: number out of range at line "], None);
    edited(d, "p0.json", |v| v["field"]["p0"] = serde_json::json!({"uniform": -1.0}));
    fails(d, &["encode", "p0.json", "-o", "out.dao"], &["p0.json: field.p0: must be >= 0, got -1"], Some("out.dao"));
    edited(d, "beta.json", |v| v["vehicles"][1]["sensor"]["camera"]["beta"] = (-0.1).into());
    let e = fails(d, &["encode", "beta.json", "-o", "out.dao"], &[], Some("out.dao"));
    assert_eq!(e, "dao-host: beta.json: vehicles[1].sensor.beta: must be > 0, got -0.1\n");
    edited(d, "w.json", |v| v["field"]["w"] = serde_json::json!({"explicit": [0.0, 1.0, -2.0]}));
    fails(d, &["eval", "w.json"], &["w.json: field.w: expected length 25, got 3"], None);
    edited(d, "typo.json", |v| v["grid"]["spacingg"] = 1.into());
    fails(d, &["eval", "typo.json"], &["typo.json: grid.spacingg: unknown member"], None);
    fs::write(d.join("syntax.json"), "{\"version\": 1,\n  \"grid\": {]\n}").unwrap();
    fails(d, &["eval", "syntax.json"], &["syntax.json: ", "line 2 column"], None);
    // Beyond f32's range: fine in f64, an error in f32.
    edited(d, "big.json", |v| v["field"]["p0"] = serde_json::json!({"uniform": 1e300}));
    fails(
        d,
        &["eval", "big.json", "--precision", "f32"],
        &["big.json: field.p0: 1e300 rounds to zero or overflows in f32"],
        None,
    );
}

#[test]
fn capacities_are_reported() {
    let dir = setup();
    let d = dir.path();
    edited(d, "grid.json", |v| {
        v["grid"]["nx"] = 40_000.into();
        v["grid"]["ny"] = 40_000.into();
    });
    // The cell count is a run-time size with one ceiling, 2^30 (dao_core::grid::MAX_CELLS).
    fails(
        d,
        &["encode", "grid.json", "-o", "out.dao"],
        &["grid.json: grid cells: 1600000000 exceeds the compiled capacity of 1073741824"],
        Some("out.dao"),
    );
    // The host holds no compiled vehicle or step count: 5,000 steps and a fleet of 17 (past the
    // 4,096 and 16 it was once built for) are scenarios like any other.
    let out = dao_host(&["preset", "paper", "--grid", "5", "--steps", "5000", "-o", "long.json"], d);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    edited(d, "fleet.json", |v| {
        let one = v["vehicles"][0].clone();
        v["vehicles"] = serde_json::Value::Array(vec![one; 17]);
    });
    for file in ["long.json", "fleet.json"] {
        let out = dao_host(&["eval", file, "--json"], d);
        assert!(out.status.success(), "{file}: {}", String::from_utf8_lossy(&out.stderr));
    }
    // A device's fixed storage still reports its capacity by name (two vehicles into room for one).
    let bytes = fs::read(d.join("small.dao")).unwrap();
    let mut room = dao_core::controls::Controls::<f32, 1, 8>::empty();
    let e = dao_core::scenario::load(&bytes, &mut room).unwrap_err();
    assert_eq!(e, dao_core::Error::Capacity { what: "vehicles", got: 2, max: 1 });
}

#[test]
fn missing_and_unwritable_files_are_named() {
    let dir = setup();
    let d = dir.path();
    fails(d, &["eval", "missing.json"], &["missing.json: cannot read: no such file or directory"], None);
    fails(d, &["decode", "missing.dao", "-o", "out.json"], &["missing.dao: cannot read"], Some("out.json"));
    fails(d, &["encode", "small.json", "-o", "no/such/dir/out.dao"], &["no/such/dir/out.dao: cannot write"], None);
    fails(d, &["decode", "small.json"], &["small.json: this looks like JSON text"], None);
    fails(d, &["encode", "small.dao", "-o", "out.dao"], &["small.dao: not UTF-8 JSON text"], Some("out.dao"));
    fails(d, &["eval", "small.json", "--controls", "missing.json"], &["missing.json: cannot read"], None);
}

#[test]
fn controls_files_of_the_wrong_shape_are_named() {
    let dir = setup();
    let d = dir.path();
    fs::write(d.join("one.json"), "{\"controls\": [[[0.1, 0.2]]]}").unwrap();
    fails(d, &["eval", "small.json", "--controls", "one.json"], &["one.json: controls: expected 2 vehicles"], None);
    let steps3 = serde_json::json!({"controls": [vec![[0.0, 0.0]; 3], vec![[0.0, 0.0]; 4]]});
    fs::write(d.join("steps.json"), steps3.to_string()).unwrap();
    fails(
        d,
        &["eval", "small.json", "--controls", "steps.json"],
        &["steps.json: controls[0]: expected 4 steps, got 3"],
        None,
    );
    let comp = serde_json::json!({"controls": [[[0.0, 0.0], [0.0], [0.0, 0.0], [0.0, 0.0]], vec![[0.0, 0.0]; 4]]});
    fs::write(d.join("comp.json"), comp.to_string()).unwrap();
    fails(
        d,
        &["eval", "small.json", "--controls", "comp.json"],
        &["comp.json: controls[0][1]: expected 2 components, got 1"],
        None,
    );
    fs::write(d.join("text.json"), "{\"controls\": \"none\"}").unwrap();
    fails(
        d,
        &["eval", "small.json", "--controls", "text.json"],
        &["text.json: controls: invalid type", "line 1"],
        None,
    );
    let huge = serde_json::json!({"controls": [vec![[1e300, 0.0]; 4], vec![[0.0, 0.0]; 4]]});
    fs::write(d.join("huge.json"), huge.to_string()).unwrap();
    fails(d, &["eval", "small.json", "--controls", "huge.json"], &["huge.json: "], None);
}

/// Inputs a hostile user tried that were taken or crashed: no vehicle, controls beyond the
/// actuator limits, a wall-clock limit past what a `Duration` holds, a seed count that overflows.
#[test]
fn limits_of_counts_and_controls_are_named() {
    let dir = setup();
    let d = dir.path();
    edited(d, "none.json", |v| v["vehicles"] = serde_json::json!([]));
    let none = ["none.json: vehicles: a scenario has at least one vehicle"];
    fails(d, &["eval", "none.json"], &none, None);
    fails(d, &["plan", "none.json", "-o", "out.json"], &none, Some("out.json"));
    fails(d, &["encode", "none.json", "-o", "out.dao"], &none, Some("out.dao"));
    edited(d, "limited.json", |v| v["vehicles"][1]["control_limits"] = serde_json::json!([1.0, 1.0]));
    let five = serde_json::json!({"controls": [vec![[0.0, 0.0]; 4], [[0.0, 0.0], [0.0, 5.0], [0.0, 0.0], [0.0, 0.0]]]});
    fs::write(d.join("five.json"), five.to_string()).unwrap();
    fails(
        d,
        &["eval", "limited.json", "--controls", "five.json"],
        &["five.json: vehicles[1].controls[1][1]: 5 is beyond the control limit 1"],
        None,
    );
    // A picture that cannot be drawn fails before the plan is written.
    fails(
        d,
        &["plan", "small.json", "--picture", "missing/plan.png", "-o", "out.json"],
        &["--picture: missing: the folder does not exist"],
        Some("out.json"),
    );
    edited(d, "oblong.json", |v| v["grid"]["nx"] = serde_json::json!(6));
    let args = ["plan", "oblong.json", "--picture", "p.png", "-o", "out.json"];
    fails(d, &args, &["oblong.json: --picture needs a square grid"], Some("out.json"));
    fails(
        d,
        &["plan", "small.json", "--time-limit", "1e20", "-o", "out.json"],
        &["--time-limit: must be a number of seconds > 0 and at most 1e9, got 1e20"],
        Some("out.json"),
    );
    fails(
        d,
        &["mission", "small.json", "--seeds", "18446744073709551615", "--out", "m"],
        &["--seeds: must be at most 100000"],
        Some("m"),
    );
    fails(
        d,
        &["mission", "small.json", "--seed", "18446744073709551615", "--seeds", "2", "--out", "m"],
        &["--seed: ", "runs past the last seed"],
        Some("m"),
    );
}

#[test]
fn a_bad_input_leaves_an_existing_output_untouched() {
    let dir = setup();
    let d = dir.path();
    fs::write(d.join("keep.dao"), b"previous").unwrap();
    edited(d, "p0.json", |v| v["field"]["p0"] = serde_json::json!({"uniform": -1.0}));
    fails(d, &["encode", "p0.json", "-o", "keep.dao"], &["p0.json: field.p0"], None);
    assert_eq!(fs::read(d.join("keep.dao")).unwrap(), b"previous");
}

#[test]
fn usage_errors_exit_with_2() {
    let dir = setup();
    let d = dir.path();
    for args in [
        &["frobnicate"][..],
        &["encode", "small.json"],
        &["preset", "paper", "--grid", "1"],
        &["preset", "paper", "--beta", "-0.1"],
        &["preset", "paper", "--p0", "lumpy"],
        &["eval", "small.json", "--precision", "f16"],
        &["gradcheck", "small.json", "--samples", "0"],
        &["plan", "small.json", "--time-limit", "-1"],
    ] {
        let out = dao_host(args, d);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        assert!(!String::from_utf8_lossy(&out.stderr).contains("panicked"));
    }
    assert!(!d.join("out.json").exists());
}

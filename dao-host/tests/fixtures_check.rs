//! `dao-host check` on the committed golden fixtures (the ensemble ones too) passes, and fails
//! (exit code 1) when one golden value is perturbed in a temporary copy, or when a postcard file
//! no longer matches the encoding of its JSON scenario (a change of the wire format).
//!
//! (In the dao-host package because only its own tests can locate the binary.)

use std::fs;
use std::path::{Path, PathBuf};
use std::process::Output;

use crate::common::dao_host;

fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../fixtures")
}

fn check(dir: &Path) -> Output {
    dao_host(&["check", &dir.display().to_string()], Path::new("."))
}

/// The files of `from` (not its subdirectories) copied into `to`.
fn copy_files(from: &Path, to: &Path) {
    for entry in fs::read_dir(from).unwrap() {
        let path = entry.unwrap().path();
        if path.is_file() {
            fs::copy(&path, to.join(path.file_name().unwrap())).unwrap();
        }
    }
}

/// A copy of the fixtures, with the ensemble ones in its `ensemble/`, in a temporary directory.
fn copy() -> tempfile::TempDir {
    let tmp = tempfile::tempdir().unwrap();
    copy_files(&fixtures(), tmp.path());
    fs::create_dir(tmp.path().join("ensemble")).unwrap();
    copy_files(&fixtures().join("ensemble"), &tmp.path().join("ensemble"));
    tmp
}

/// Golden files in `dir`.
fn goldens(dir: &Path) -> usize {
    fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().ends_with(".golden.json"))
        .count()
}

#[test]
fn the_committed_fixtures_pass() {
    let out = check(&fixtures());
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}\n{}", String::from_utf8_lossy(&out.stderr));
    // Every committed fixture (each `NAME.json` beside its golden file, and the ensemble ones)
    // passes in both precisions: one row per fixture and precision.
    let (plain, ensemble) = (goldens(&fixtures()), goldens(&fixtures().join("ensemble")));
    let rows = stdout.lines().filter(|l| l.ends_with(" pass")).count();
    assert!(plain >= 18 && ensemble >= 2, "fixtures went missing: {plain} and {ensemble} ensemble ones");
    assert_eq!(rows, 2 * (plain + ensemble), "{stdout}");
}

#[test]
fn a_perturbed_golden_value_fails_the_check() {
    let tmp = copy();
    let path = tmp.path().join("paper_bumps_b01.golden.json");
    let mut golden: serde_json::Value = serde_json::from_str(&fs::read_to_string(&path).unwrap()).unwrap();
    // One gradient component moved by one part in a million: f32 would not notice, f64 must.
    let g = &mut golden["gradient"][0][3][1];
    *g = serde_json::json!(g.as_f64().unwrap() * (1.0 + 1e-6));
    fs::write(&path, serde_json::to_string_pretty(&golden).unwrap()).unwrap();
    let out = check(tmp.path());
    assert_eq!(out.status.code(), Some(1), "{}", String::from_utf8_lossy(&out.stdout));
    let stdout = String::from_utf8_lossy(&out.stdout);
    let failed: Vec<&str> = stdout.lines().filter(|l| l.contains("FAIL")).collect();
    assert_eq!(failed.len(), 1, "{stdout}");
    assert!(failed[0].starts_with("paper_bumps_b01") && failed[0].contains("f64"));
}

#[test]
fn a_perturbed_ensemble_golden_value_fails_the_check() {
    let tmp = copy();
    let path = tmp.path().join("ensemble/ensemble_small.golden.json");
    let mut golden: serde_json::Value = serde_json::from_str(&fs::read_to_string(&path).unwrap()).unwrap();
    // J moved by one part in a million: f32 would not notice, f64 must.
    let j = &mut golden["cost"];
    *j = serde_json::json!(j.as_f64().unwrap() * (1.0 + 1e-6));
    fs::write(&path, serde_json::to_string_pretty(&golden).unwrap()).unwrap();
    let out = check(tmp.path());
    assert_eq!(out.status.code(), Some(1), "{}", String::from_utf8_lossy(&out.stdout));
    let stdout = String::from_utf8_lossy(&out.stdout);
    let failed: Vec<&str> = stdout.lines().filter(|l| l.contains("FAIL")).collect();
    assert_eq!(failed.len(), 1, "{stdout}");
    assert!(failed[0].starts_with("ensemble_small") && failed[0].contains("f64"));
}

#[test]
fn postcard_bytes_that_differ_from_the_json_encoding_fail_the_check() {
    let tmp = copy();
    // The same scenario except for a setting that no evaluation reads: the golden values still
    // match, so only the byte comparison can fail, as it would after a wire-format change.
    let json = fs::read_to_string(tmp.path().join("mixed.json")).unwrap();
    let mut s = dao_engine::format::scenario::from_json(&json).unwrap();
    s.optimizer.max_iterations += 1;
    fs::write(tmp.path().join("mixed.dao"), dao_engine::format::scenario::to_postcard(&s).unwrap()).unwrap();
    let out = check(tmp.path());
    assert_eq!(out.status.code(), Some(1));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.lines().any(|l| l.starts_with("mixed ") && l.contains("DIFF") && l.contains("FAIL")), "{stdout}");
}

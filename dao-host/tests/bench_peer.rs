//! The numpy/scipy peer (`bench/peer`) agrees with `dao-host eval --precision f64 --json`, and
//! its check notices a mismatch; `bench --peer` fails clearly without the peer.
//!
//! The agreement test needs the peer's environment (`bench/peer/.venv` with numpy and scipy,
//! which `.ci/run` creates). Without it the test says loudly on stderr that it is SKIPPED; with
//! `DAO_PEER_REQUIRED` set (as `.ci/run` sets it) a missing environment is a failure instead.

use std::path::{Path, PathBuf};
use std::process::Command;

use crate::common::{dao_host, ok};

/// The peer's directory in this checkout.
fn peer_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../bench/peer")
}

/// The peer's Python with numpy and scipy, or `None` (after saying so) if it is not set up.
fn peer_python() -> Option<PathBuf> {
    let python = peer_dir().join(".venv/bin/python");
    let ready = Command::new(&python).args(["-c", "import numpy, scipy"]).output().is_ok_and(|o| o.status.success());
    if ready {
        return Some(python);
    }
    let how = "python3 -m venv bench/peer/.venv && bench/peer/.venv/bin/pip install -r bench/peer/requirements.txt";
    assert!(
        std::env::var_os("DAO_PEER_REQUIRED").is_none(),
        "DAO_PEER_REQUIRED is set but {} cannot import numpy and scipy; run: {how}",
        python.display()
    );
    eprintln!(
        "\n*** SKIPPED: the peer agreement test: {} cannot import numpy and scipy; run: {how} ***\n",
        python.display()
    );
    None
}

/// Runs `peer.py check` for `prior`, `beta` on a 21 x 21 grid, 40 steps, against `eval`.
fn check(python: &Path, eval: &Path, prior: &str, beta: &str) -> std::process::Output {
    Command::new(python)
        .arg(peer_dir().join("peer.py"))
        .args(["check", "--dao-eval"])
        .arg(eval)
        .args(["--prior", prior, "--beta", beta, "--grid", "21", "--steps", "40"])
        .output()
        .expect("run peer.py")
}

#[test]
fn the_peer_agrees_with_dao_f64_and_notices_a_mismatch() {
    let Some(python) = peer_python() else { return };
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    for (prior, beta) in [("bumps", "0.1"), ("sum", "1"), ("uniform", "0.1")] {
        let scenario = format!("{prior}-{beta}.dao");
        ok(&["preset", "paper", "--p0", prior, "--beta", beta, "--grid", "21", "--steps", "40", "-o", &scenario], d);
        let eval = ok(&["eval", &scenario, "--precision", "f64", "--json"], d);
        let eval_path = d.join(format!("{prior}-{beta}.json"));
        std::fs::write(&eval_path, eval).unwrap();
        let out = check(&python, &eval_path, prior, beta);
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(out.status.success(), "{prior} {beta}: {text}{}", String::from_utf8_lossy(&out.stderr));
        assert!(text.contains("agrees with dao"), "{text}");
    }
    // The same dao result against another case: the check must fail (exit 1).
    let out = check(&python, &d.join("bumps-0.1.json"), "uniform", "0.1");
    assert_eq!(out.status.code(), Some(1), "{}", String::from_utf8_lossy(&out.stdout));
    assert!(String::from_utf8_lossy(&out.stdout).contains("DISAGREES"));
}

#[test]
fn bench_peer_without_the_peer_is_a_clear_usage_error() {
    let dir = tempfile::tempdir().unwrap();
    let out = dao_host(&["bench", "--peer", "--peer-dir", "no-such-dir"], dir.path());
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--peer-dir no-such-dir") && err.contains("peer.py"), "{err}");
}

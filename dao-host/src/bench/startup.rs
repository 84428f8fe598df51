//! The start-up row of `dao-host bench`: a whole-process `dao-host eval` of the paper scenario
//! against the same evaluation in process.
//!
//! The paper scenario (bumps, beta 0.1, 101 x 101, K = F = 300, postcard) is written to a
//! temporary file. Each run spawns `exe eval FILE` (f64, one thread, its summary discarded)
//! and then, in this process, loads the same bytes into a new [`Session`] and evaluates `J` and
//! the gradient at its initial controls: what `eval` computes. The two are interleaved run by
//! run, after one untimed warm-up of each, and the medians are reported with their difference:
//! what starting a process, reading the file and writing the summary cost beyond the work (the
//! target: at most 2 ms). The host's storage is sized by the scenario, so a load in a warm
//! process costs what it costs in a fresh one.

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Instant;

use serde::Serialize;

use super::median_of;
use dao_engine::error::{Error, Result};
use dao_engine::format::scenario;
use dao_engine::preset::{self, PaperOptions};
use dao_engine::session::Session;

/// The start-up measurement.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StartupBench {
    /// The scenario evaluated.
    pub scenario: &'static str,
    /// Repetitions (the medians are reported).
    pub runs: usize,
    /// Median wall seconds of the whole process `dao-host eval FILE`.
    pub process_seconds: f64,
    /// Median wall seconds of `J` and the gradient of the loaded scenario in process.
    pub in_process_seconds: f64,
    /// `process_seconds - in_process_seconds`.
    pub difference_seconds: f64,
}

/// Measures the start-up row with `runs` repetitions, spawning `exe` (a `dao-host` binary).
pub fn measure(exe: &Path, runs: usize) -> Result<StartupBench> {
    let core = |e: dao_core::Error| Error::internal(format_args!("bench start-up: {e}"));
    let bytes = scenario::encode_checked(&preset::paper(&PaperOptions::default()).map_err(core)?, "preset paper")?;
    let dir = tempfile::tempdir().map_err(|e| Error::internal(format_args!("bench start-up: {e}")))?;
    let file = dir.path().join("paper.dao");
    std::fs::write(&file, &bytes)
        .map_err(|e| Error::internal(format_args!("bench start-up: {}: {e}", file.display())))?;
    let (mut process, mut in_process) = (Vec::with_capacity(runs), Vec::with_capacity(runs));
    for run in 0..=runs {
        let p = timed(|| whole_process(exe, &file))?;
        let i = timed(|| evaluate_in_process(&bytes))?;
        if run > 0 {
            process.push(p);
            in_process.push(i);
        }
    }
    let (p, i) = (median_of(&mut process), median_of(&mut in_process));
    Ok(StartupBench {
        scenario: "paper: bumps, beta 0.1, 101 x 101, K = F = 300 (postcard), f64, 1 thread",
        runs,
        process_seconds: p,
        in_process_seconds: i,
        difference_seconds: p - i,
    })
}

/// Wall seconds of `work`.
fn timed(work: impl FnOnce() -> Result<()>) -> Result<f64> {
    let start = Instant::now();
    work()?;
    Ok(start.elapsed().as_secs_f64())
}

/// Runs `exe eval file` to completion; an error if it fails.
fn whole_process(exe: &Path, file: &Path) -> Result<()> {
    let out = Command::new(exe)
        .arg("eval")
        .arg(file)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .output()
        .map_err(|e| Error::internal(format_args!("bench start-up: cannot run {}: {e}", exe.display())))?;
    if out.status.success() {
        Ok(())
    } else {
        Err(Error::internal(format_args!(
            "bench start-up: `{} eval {}` failed ({}): {}",
            exe.display(),
            file.display(),
            out.status,
            String::from_utf8_lossy(&out.stderr).trim()
        )))
    }
}

/// What `eval` computes from the scenario's bytes, in this process: the load, then `J` and the
/// gradient at the initial controls.
fn evaluate_in_process(bytes: &[u8]) -> Result<()> {
    let fail = |e: dao_core::Error| Error::internal(format_args!("bench start-up: {e}"));
    let mut session = Session::<f64>::load(bytes).map_err(fail)?;
    let initial = session.initial().clone();
    session.evaluation(&initial).map(|_| ()).map_err(fail)
}

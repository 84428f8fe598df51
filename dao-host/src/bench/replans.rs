//! The replan row of `dao-host bench`: the wall time of a mission's replans on one thread and on
//! more.
//!
//! The mission is `dao-host mission` on the mission preset as `dao-host preset mission` writes
//! it (51 x 51 cells in bands of [`dao_core::sweep::BAND_CELLS`], `K = F = 50`, two vehicles),
//! flown by rolling DAO alone under the current `(0.15, 0.1)` with a random walk of 0.005 per
//! step, [`SEEDS`] seeds, `f64`, the command's default budget of 40 evaluations per replan: some
//! 40 replans of about 17 evaluations each, a fraction of a millisecond per evaluation, which is
//! where starting threads or waking them costs most. Every repetition flies the whole mission
//! once per thread count, the thread counts one after the other, so that a slow spell of this
//! shared machine falls on both sides of a ratio; a repetition's time per thread count is the
//! median over its replans, and the ratio on `t` threads is the median over repetitions of
//! `time(t) / time(1)` within each repetition. Every thread count's CSV bytes are compared with
//! one thread's (the same bits are required).

use serde::Serialize;

use crate::bench::{Target, median_of};
use dao_core::mission::Verification;
use dao_engine::error::{InFile, Result};
use dao_engine::format::scenario::encode_checked;
use dao_engine::mission::output::strategy_csv;
use dao_engine::mission::{LiveRequest, Request, Setup, simulate};
use dao_engine::preset::{MissionOptions, mission};
use dao_engine::session::Precision;
use dao_engine::watch::Unwatched;

/// Seeds flown per repetition.
pub const SEEDS: u64 = 2;

/// The target: a replan on 2 threads takes at most this fraction of one thread's time.
pub const TWO_THREAD_RATIO: f64 = 0.6;

/// One thread count's medians.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReplanRow {
    /// Threads each replan's evaluations ran on (`--plan-threads`).
    pub threads: usize,
    /// Median wall time of one replan over every replan of every repetition (seconds).
    pub replan_seconds: f64,
    /// Median over repetitions of this count's median replan time over one thread's in the
    /// same repetition (1 for one thread).
    pub ratio: f64,
    /// The smallest and largest of those per-repetition ratios.
    pub ratio_range: [f64; 2],
    /// Wall time per evaluation: all replans' seconds over all their evaluations (seconds).
    pub evaluation_seconds: f64,
}

/// The replan row.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReplanBench {
    /// Cells of the mission preset.
    pub cells: usize,
    /// Replans per mission flight (all seeds).
    pub replans: usize,
    /// Evaluations per mission flight (all seeds, as the replans report them).
    pub evaluations: usize,
    /// Repetitions.
    pub runs: usize,
    /// One row per thread count, in the order timed.
    pub rows: Vec<ReplanRow>,
    /// Whether every thread count wrote one thread's CSV bytes.
    pub same_bits: bool,
}

/// Flies the mission `runs` times on each of `threads` (1 is added first if missing).
///
/// # Errors
///
/// A mission that fails (a bug: the preset is valid).
pub fn measure(runs: usize, threads: &[usize], progress: bool) -> Result<ReplanBench> {
    let mut counts = vec![1];
    counts.extend(threads.iter().copied().filter(|&t| t != 1));
    let scenario = mission(&MissionOptions::default()).in_file("the mission preset")?;
    let bytes = encode_checked(&scenario, "the mission preset")?;
    let cells = scenario.grid.nx as usize * scenario.grid.ny as usize;
    let (k, vehicles) = (scenario.horizon.steps as usize, scenario.vehicles.len());
    let mut setups = Vec::new();
    for &t in &counts {
        let live = LiveRequest {
            steps: None,
            replan_every: None,
            budget: None,
            evals: 40,
            verification: Verification::Rolling,
            precision: Precision::F64,
            plan_threads: t,
        };
        let request = Request { current: [0.15, 0.1], current_walk: 0.005, seeds: SEEDS, ..live.into() };
        let options = request.options(k, vehicles)?;
        setups.push(Setup::new("the mission preset", scenario.clone(), bytes.clone(), None, options)?);
    }
    // medians[c][r]: repetition r's median replan time on counts[c] threads.
    let mut medians = vec![Vec::with_capacity(runs); counts.len()];
    let mut all = vec![Vec::new(); counts.len()];
    let mut evaluations = vec![(0.0, 0usize); counts.len()];
    let mut csvs = vec![String::new(); counts.len()];
    let (mut replans, mut evals_per_flight) = (0, 0);
    for run in 0..runs {
        for (c, setup) in setups.iter().enumerate() {
            if progress {
                eprintln!("bench: replans, repetition {} of {runs}, {} thread(s)", run + 1, counts[c]);
            }
            let results = simulate(setup, &Unwatched)?;
            let flown: Vec<_> = results.records.iter().flatten().flat_map(|r| &r.replans).collect();
            let mut seconds: Vec<f64> = flown.iter().map(|p| p.seconds).collect();
            all[c].extend(&seconds);
            evaluations[c].0 += seconds.iter().sum::<f64>();
            evaluations[c].1 += flown.iter().map(|p| p.evaluations).sum::<usize>();
            (replans, evals_per_flight) = (flown.len(), flown.iter().map(|p| p.evaluations).sum());
            medians[c].push(median_of(&mut seconds));
            if run == 0 {
                csvs[c] = results.records.iter().map(|r| strategy_csv(r)).collect();
            }
        }
    }
    let rows = counts
        .iter()
        .enumerate()
        .map(|(c, &threads)| {
            let mut ratios: Vec<f64> = medians[c].iter().zip(&medians[0]).map(|(t, one)| t / one).collect();
            let range = ratios.iter().fold([f64::INFINITY, f64::NEG_INFINITY], |[lo, hi], r| [lo.min(*r), hi.max(*r)]);
            ReplanRow {
                threads,
                replan_seconds: median_of(&mut all[c]),
                ratio: median_of(&mut ratios),
                ratio_range: range,
                evaluation_seconds: evaluations[c].0 / evaluations[c].1.max(1) as f64,
            }
        })
        .collect();
    let same_bits = csvs.windows(2).all(|w| w[0] == w[1]);
    Ok(ReplanBench { cells, replans, evaluations: evals_per_flight, runs, rows, same_bits })
}

/// The replan target: 2 threads at most [`TWO_THREAD_RATIO`] of one thread's time (when 2
/// threads were timed).
pub fn targets(bench: &ReplanBench) -> Vec<Target> {
    bench
        .rows
        .iter()
        .filter(|r| r.threads == 2)
        .map(|r| {
            Target::new(
                "mission preset replan on 2 threads over 1 thread (median of paired repetitions)",
                r.ratio,
                TWO_THREAD_RATIO,
                "x",
            )
        })
        .collect()
}

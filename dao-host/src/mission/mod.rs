//! The adaptive loop on the host: a simulated mission in which the vehicles fly, measure a
//! simulated truth, update the field filter and (for DAO) replan, compared with two baselines
//! on the same worlds (docs/math.md section 12; `dao-host mission`).
//!
//! The rooms:
//!
//! - [`truth`]: the simulated world: the true field, the current, the measurements, and the
//!   seeded generators they draw from;
//! - [`strategy`]: DAO replanning, the open-loop plan and the lawnmower, and the pilot that
//!   gives each vehicle its control;
//! - [`lawnmower`]: the lawnmower's lanes and controllers;
//! - [`run`]: one strategy flown through one seed's world;
//! - [`metrics`]: the per-step numbers and their spread over seeds;
//! - [`output`]: the CSV files, the JSON summary and `report.md`;
//! - [`figures`]: the metrics plot, the paths over the final error map, the animated GIF.
//!
//! [`simulate`] runs every strategy on every seed, on `--threads` threads (each run is
//! independent and deterministic, so the results do not depend on the thread count).

pub mod figures;
pub mod lawnmower;
pub mod metrics;
pub mod output;
pub mod run;
pub mod strategy;
pub mod truth;

use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use dao_core::mission::Verification;
use indicatif::{ProgressBar, ProgressStyle};

use crate::engine::session::Precision;
use crate::engine::stack::STACK_BYTES;
use crate::error::{Error, Result};
use crate::format::scenario::HostScenario;
use run::Record;
use strategy::{Budget, Strategy};

/// Frames of the animated GIF.
pub const GIF_FRAMES: usize = 30;

/// The settings of a simulated mission.
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    /// Mission length `T` (steps, `>= 1`).
    pub steps: usize,
    /// Replan interval `M` (steps, `>= 1`).
    pub replan_every: usize,
    /// How each plan's forecast time is chosen.
    pub verification: Verification,
    /// The search budget of each DAO replan.
    pub budget: Budget,
    /// The current at step 0 (length units per step).
    pub current: [f64; 2],
    /// Standard deviation of the current's random walk per axis and step (length units per
    /// step; 0: constant).
    pub current_walk: f64,
    /// Seeds `first_seed .. first_seed + seeds`.
    pub seeds: u64,
    /// The first seed.
    pub first_seed: u64,
    /// `(vehicle, step)`: the vehicle lost at that step, if any.
    pub lose: Option<(usize, usize)>,
    /// The strategies, in the order of the tables.
    pub strategies: Vec<Strategy>,
    /// The arithmetic of the filter and the planner.
    pub precision: Precision,
    /// Runs in parallel.
    pub threads: usize,
}

/// Everything a run needs: the scenario, its bytes, and the whole-mission scenario of the
/// open-loop plan.
#[derive(Debug, Clone)]
pub struct Setup {
    /// The scenario file as named on the command line.
    pub source: String,
    /// The scenario.
    pub scenario: HostScenario,
    /// Its validated postcard bytes.
    pub bytes: Vec<u8>,
    /// The open-loop plan's scenario: horizon `T`, its forecast per the verification rule,
    /// initial controls extended by repeating the last (validated postcard bytes).
    pub open_bytes: Vec<u8>,
    /// The mission's settings.
    pub options: Options,
}

impl Setup {
    /// The setup of `scenario` (validated `bytes`) under `options`.
    ///
    /// # Errors
    ///
    /// A fixed verification time `F` shorter than the mission (`--steps`), or a whole-mission
    /// scenario beyond the host's capacities.
    pub fn new(source: &str, scenario: HostScenario, bytes: Vec<u8>, options: Options) -> Result<Self> {
        let (k, f) = (scenario.horizon.steps, scenario.horizon.forecast);
        let t = u32::try_from(options.steps).map_err(|_| Error::input("--steps", "too large"))?;
        let mut open = scenario.clone();
        open.horizon.steps = t;
        open.horizon.forecast = match options.verification {
            Verification::Rolling => t.saturating_add(f.saturating_sub(k)),
            Verification::Fixed => {
                if f < t {
                    return Err(Error::input(
                        "--verification",
                        format_args!("fixed: the scenario's forecast step F = {f} is before the mission's end T = {t}"),
                    ));
                }
                f
            }
        };
        for v in &mut open.vehicles {
            let c = v.dynamics_control_dim();
            let mut u = v.controls.0.clone();
            let last: Vec<f64> = if u.len() >= c { u[u.len() - c..].to_vec() } else { vec![0.0; c] };
            while u.len() < c * options.steps {
                u.extend_from_slice(&last);
            }
            u.truncate(c * options.steps);
            v.controls.0 = u;
        }
        let open_bytes = crate::format::scenario::encode_checked(&open, &format!("{source} (open-loop, K = T)"))?;
        Ok(Self { source: source.to_string(), scenario, bytes, open_bytes, options })
    }
}

/// The control size of a vehicle spec.
trait ControlDim {
    fn dynamics_control_dim(&self) -> usize;
}

impl<A> ControlDim for dao_core::scenario::VehicleSpec<A> {
    fn dynamics_control_dim(&self) -> usize {
        match &self.dynamics {
            dao_core::scenario::DynamicsSpec::Linear { control_dim, .. } => usize::from(*control_dim),
            _ => 2,
        }
    }
}

/// Every run of a mission: one [`Record`] per strategy and seed.
#[derive(Debug, Clone)]
pub struct Results {
    /// `records[strategy][seed]`, in the order of [`Options::strategies`] and of the seeds.
    pub records: Vec<Vec<Record>>,
    /// Wall time of the whole simulation (seconds).
    pub seconds: f64,
}

/// Runs every strategy on every seed (the first seed's run of the first strategy keeps
/// [`GIF_FRAMES`] variance maps for the GIF), with a progress bar on stderr if `progress`.
///
/// # Errors
///
/// The first error of any run.
pub fn simulate(setup: &Setup, progress: bool) -> Result<Results> {
    let o = &setup.options;
    let jobs: Vec<(usize, u64)> =
        (0..o.strategies.len()).flat_map(|s| (0..o.seeds).map(move |k| (s, o.first_seed + k))).collect();
    let total = (jobs.len() * o.steps) as u64;
    let bar = if progress { ProgressBar::new(total) } else { ProgressBar::hidden() };
    if let Ok(style) = ProgressStyle::with_template("{elapsed_precise} [{bar:30}] {pos}/{len} steps  {msg}") {
        bar.set_style(style.progress_chars("=> "));
    }
    bar.set_message(format!("{} runs on {} threads", jobs.len(), o.threads.max(1)));
    let start = std::time::Instant::now();
    let next = AtomicUsize::new(0);
    let done: Mutex<Vec<Option<Result<Record>>>> = Mutex::new(jobs.iter().map(|_| None).collect());
    let work = || {
        loop {
            let j = next.fetch_add(1, Ordering::Relaxed);
            let Some(&(s, seed)) = jobs.get(j) else { break };
            let frames = if s == 0 && seed == o.first_seed { GIF_FRAMES } else { 0 };
            let tick = || bar.inc(1);
            let strategy = o.strategies[s];
            let out = match o.precision {
                Precision::F32 => run::fly::<f32>(setup, strategy, seed, frames, &tick),
                Precision::F64 => run::fly::<f64>(setup, strategy, seed, frames, &tick),
            };
            let failed = out.is_err();
            if let Ok(mut d) = done.lock() {
                d[j] = Some(out);
            }
            if failed {
                // Let the other workers stop early.
                next.store(jobs.len(), Ordering::Relaxed);
            }
        }
    };
    let threads = o.threads.clamp(1, jobs.len().max(1));
    std::thread::scope(|scope| -> Result<()> {
        let mut handles = Vec::new();
        for _ in 0..threads {
            let h = std::thread::Builder::new()
                .name("dao-host-mission".into())
                .stack_size(STACK_BYTES)
                .spawn_scoped(scope, work)
                .map_err(|e| Error::internal(format_args!("cannot start a thread: {e}")))?;
            handles.push(h);
        }
        for h in handles {
            h.join().unwrap_or_else(|payload| std::panic::resume_unwind(payload));
        }
        Ok(())
    })?;
    bar.finish_and_clear();
    let done = done.into_inner().map_err(|_| Error::internal("a mission worker failed"))?;
    if let Some(e) = done.iter().find_map(|d| match d {
        Some(Err(e)) => Some(e.clone()),
        _ => None,
    }) {
        return Err(e);
    }
    let mut records: Vec<Vec<Record>> = o.strategies.iter().map(|_| Vec::new()).collect();
    for (out, (s, _)) in done.into_iter().zip(&jobs) {
        match out {
            Some(Ok(r)) => records[*s].push(r),
            _ => return Err(Error::internal("a mission run did not finish")),
        }
    }
    Ok(Results { records, seconds: start.elapsed().as_secs_f64() })
}

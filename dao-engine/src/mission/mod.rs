//! The adaptive loop on the host: a simulated mission in which the vehicles fly, measure a
//! simulated truth, update the field filter and (for DAO) replan, compared with two baselines
//! on the same worlds (docs/math.md section 12; `dao-host mission`).
//!
//! The rooms:
//!
//! - [`truth`]: the simulated world: the true field, the current, the measurements, and the
//!   seeded generators they draw from;
//! - [`flow`]: the moving world of an ensemble mission: the true field carried by a current the
//!   ensemble's model gets wrong;
//! - [`world`]: either world with its filter (per cell, or the ensemble filter) and the per-step
//!   metrics;
//! - [`strategy`]: DAO replanning (rolling or shrinking horizon), the open-loop plan, the
//!   lawnmower and the greedy baseline, each at one or more settings of its effort knob, and
//!   the pilot that gives each vehicle its control;
//! - [`lawnmower`]: the lawnmower's lanes and controllers;
//! - [`greedy`]: the greedy information baseline;
//! - [`run`]: one strategy flown through one seed's world;
//! - [`metrics`]: the per-step numbers and their spread over seeds;
//! - [`output`]: the CSV files, the JSON summary and `report.md` (the figures are dao-host's
//!   `plot::mission`).
//!
//! [`simulate`] runs every entry (strategy and knob) on every seed, on `--threads` threads (each
//! run is independent and deterministic, so the results do not depend on the thread count).

pub mod flow;
pub mod greedy;
pub mod lawnmower;
pub mod live;
pub mod log;
pub mod metrics;
pub mod output;
pub mod run;
pub mod strategy;
pub mod truth;
pub mod world;

use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use dao_core::error::Short;
use dao_core::mission::Verification;

use crate::error::{Error, Result};
use crate::footprint::MAX_THREADS;
use crate::format::ensemble::EnsembleSpec;
use crate::format::scenario::HostScenario;
use crate::session::Precision;
use crate::watch::Watch;
use flow::CurrentError;
use run::Record;
use strategy::{Budget, Entry, Strategy};

/// Most steps a mission flies (`--steps`), and most planned steps of a preset.
pub const MISSION_STEPS: usize = 1_000_000;

/// Most seeds (worlds) a mission flies; every strategy flies each one.
pub const MISSION_SEEDS: u64 = 100_000;

/// Frames of the animated GIF.
pub const GIF_FRAMES: usize = 30;

/// Most settings in each knob list (`--effort-scales`, `--lawnmower-passes`, `--greedy-speeds`).
pub const MAX_KNOBS: usize = 16;

/// The range of every knob value: `KNOB_RANGE.0 ..= KNOB_RANGE.1`.
pub const KNOB_RANGE: (f64, f64) = (1e-6, 1e6);

/// The strategies a mission flies unless told: `dao`, `open-loop` and `lawnmower`; over an
/// ensemble scenario (`ensemble`) `ensemble-dao`, `ensemble-open-loop`, `dao` (fed the
/// ensemble's spread), `lawnmower` and `greedy`.
pub fn default_strategies(ensemble: bool) -> Vec<Strategy> {
    if ensemble {
        vec![Strategy::EnsembleDao, Strategy::EnsembleOpenLoop, Strategy::Dao, Strategy::Lawnmower, Strategy::Greedy]
    } else {
        vec![Strategy::Dao, Strategy::OpenLoop, Strategy::Lawnmower]
    }
}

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
    /// An ensemble mission's error of the water's current (zero otherwise).
    pub current_error: CurrentError,
    /// Seeds `first_seed .. first_seed + seeds`.
    pub seeds: u64,
    /// The first seed.
    pub first_seed: u64,
    /// `(vehicle, step)`: the vehicle lost at that step, if any.
    pub lose: Option<(usize, usize)>,
    /// The strategies, in the order of the tables.
    pub strategies: Vec<Strategy>,
    /// Scales of the control weight `Qu` the planning strategies plan with (each `> 0`).
    pub effort_scales: Vec<f64>,
    /// The lawnmower's passes over its pattern (each `> 0`).
    pub lawnmower_passes: Vec<f64>,
    /// The greedy baseline's speeds, in lawnmower one-pass speeds (each `> 0`).
    pub greedy_speeds: Vec<f64>,
    /// The arithmetic of the filter and the planner.
    pub precision: Precision,
    /// Runs in parallel.
    pub threads: usize,
    /// Threads each plan is evaluated on (the same bits for any count).
    pub plan_threads: usize,
    /// Whether every run keeps its measurement log ([`run::Record::log`]; diagonal missions).
    pub log: bool,
}

impl Options {
    /// Every entry flown: each strategy in order, at each setting of its knob in order.
    pub fn entries(&self) -> Vec<Entry> {
        let mut out = Vec::new();
        for &strategy in &self.strategies {
            let knobs = match strategy {
                Strategy::Lawnmower => &self.lawnmower_passes,
                Strategy::Greedy => &self.greedy_speeds,
                _ => &self.effort_scales,
            };
            let labelled = knobs.len() > 1 || knobs.iter().any(|k| *k != 1.0);
            out.extend(knobs.iter().map(|&knob| Entry { strategy, knob, labelled }));
        }
        out
    }
}

/// A mission as a user asks for it (`dao-host mission`'s flags, `dao.mission`'s arguments),
/// before it is checked against a scenario by [`Request::options`]. Errors name the flag
/// (`--steps`, `--lose-vehicle`, ...), which dao-python renames to its argument.
#[derive(Debug, Clone, PartialEq)]
pub struct Request {
    /// Mission length `T` in steps (`4 K` when `None`).
    pub steps: Option<usize>,
    /// Replan interval `M` in steps (`max(1, K / 5)` when `None`).
    pub replan_every: Option<usize>,
    /// Wall-clock budget of each replan in seconds, instead of `evals` (not reproducible).
    pub budget: Option<f64>,
    /// Evaluations of `J` per replan (deterministic).
    pub evals: usize,
    /// The current at step 0, length units per step.
    pub current: [f64; 2],
    /// Standard deviation of the current's random walk per axis and step.
    pub current_walk: f64,
    /// An ensemble mission: the true current minus the ensemble's at step 0 (length units per
    /// step).
    pub current_error: [f64; 2],
    /// An ensemble mission: standard deviation of that error's random walk per axis and step.
    pub current_error_walk: f64,
    /// Number of seeds (worlds).
    pub seeds: u64,
    /// The first seed.
    pub seed: u64,
    /// `(vehicle, step)`: the vehicle (from 0) lost at that mission step.
    pub lose: Option<(usize, usize)>,
    /// The strategies to fly (repeats are flown once).
    pub strategies: Vec<Strategy>,
    /// Scales of the control weight for the planning strategies (`[1]`: the scenario's).
    pub effort_scales: Vec<f64>,
    /// The lawnmower's passes over its pattern (`[1]`: once in the mission).
    pub lawnmower_passes: Vec<f64>,
    /// The greedy baseline's speeds in lawnmower one-pass speeds (`[1]`).
    pub greedy_speeds: Vec<f64>,
    /// When each replanned forecast is verified.
    pub verification: Verification,
    /// The arithmetic of the filter and the planner.
    pub precision: Precision,
    /// Runs flown in parallel (`>= 1`).
    pub threads: usize,
    /// Threads each plan is evaluated on (`>= 1`; the same bits for any count).
    pub plan_threads: usize,
}

/// What a live mission asks for ([`live::Live`]): DAO alone, one world, no simulated current.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LiveRequest {
    /// Mission length `T` in steps (`4 K` when `None`).
    pub steps: Option<usize>,
    /// Replan interval `M` in steps (`max(1, K / 5)` when `None`).
    pub replan_every: Option<usize>,
    /// Wall-clock budget of each replan in seconds, instead of `evals`.
    pub budget: Option<f64>,
    /// Evaluations of `J` per replan.
    pub evals: usize,
    /// When each replanned forecast is verified.
    pub verification: Verification,
    /// The arithmetic of the filter and the planner.
    pub precision: Precision,
    /// Threads each plan is evaluated on.
    pub plan_threads: usize,
}

impl From<LiveRequest> for Request {
    fn from(r: LiveRequest) -> Self {
        Request {
            steps: r.steps,
            replan_every: r.replan_every,
            budget: r.budget,
            evals: r.evals,
            current: [0.0; 2],
            current_walk: 0.0,
            current_error: [0.0; 2],
            current_error_walk: 0.0,
            seeds: 1,
            seed: 0,
            lose: None,
            strategies: vec![Strategy::Dao],
            effort_scales: vec![1.0],
            lawnmower_passes: vec![1.0],
            greedy_speeds: vec![1.0],
            verification: r.verification,
            precision: r.precision,
            threads: 1,
            plan_threads: r.plan_threads,
        }
    }
}

impl Request {
    /// The checked options of this request for a scenario of horizon `k` and `vehicles`
    /// vehicles.
    ///
    /// # Errors
    ///
    /// An input error naming the flag of the first value out of range.
    pub fn options(&self, k: usize, vehicles: usize) -> Result<Options> {
        let steps = self.steps.unwrap_or(4 * k);
        if steps == 0 || steps > MISSION_STEPS {
            return Err(Error::input("--steps", format_args!("must be in 1..={MISSION_STEPS}, got {steps}")));
        }
        let replan_every = self.replan_every.unwrap_or((k / 5).max(1));
        let counts = [("--replan-every", replan_every as u64), ("--evals", self.evals as u64)];
        let counts = counts.into_iter().chain([
            ("--seeds", self.seeds),
            ("--threads", self.threads as u64),
            ("--plan-threads", self.plan_threads as u64),
        ]);
        for (flag, n) in counts {
            if n == 0 {
                return Err(Error::input(flag, "must be >= 1, got 0"));
            }
        }
        if self.seeds > MISSION_SEEDS {
            return Err(Error::input("--seeds", format_args!("must be at most {MISSION_SEEDS}, got {}", self.seeds)));
        }
        if self.seed.checked_add(self.seeds).is_none() {
            let why = format_args!("{} + {} seeds runs past the last seed, {}", self.seed, self.seeds, u64::MAX);
            return Err(Error::input("--seed", why));
        }
        if let Some(b) = self.budget
            && !(b.is_finite() && b > 0.0)
        {
            return Err(Error::input("--budget", format_args!("must be a finite number of seconds > 0, got {b}")));
        }
        if !(self.current_walk.is_finite() && self.current_walk >= 0.0) {
            let why = format_args!("must be a finite number >= 0, got {}", Short(self.current_walk));
            return Err(Error::input("--current-walk", why));
        }
        if !(self.current_error_walk.is_finite() && self.current_error_walk >= 0.0) {
            let why = format_args!("must be a finite number >= 0, got {}", Short(self.current_error_walk));
            return Err(Error::input("--current-error-walk", why));
        }
        for (flag, c) in [("--current", self.current), ("--current-error", self.current_error)] {
            if !c.iter().all(|c| c.is_finite()) {
                return Err(Error::input(flag, format_args!("expected two finite numbers, got {c:?}")));
            }
        }
        // The drift over the mission (and a walk's spread, bounded by the same) must stay a
        // coordinate the filter's squared distances can carry.
        let drift = dao_core::error::length_limit::<f32>() / steps as f64;
        for (flag, v) in [
            ("--current", self.current[0]),
            ("--current", self.current[1]),
            ("--current-walk", self.current_walk),
            ("--current-error", self.current_error[0]),
            ("--current-error", self.current_error[1]),
            ("--current-error-walk", self.current_error_walk),
        ] {
            if v.abs() > drift {
                let why = format_args!(
                    "{} length units per step over {steps} steps drifts past {}, the largest coordinate (at most {} per step)",
                    Short(v),
                    Short(dao_core::error::length_limit::<f32>()),
                    Short(drift)
                );
                return Err(Error::input(flag, why));
            }
        }
        for (flag, n) in [("--threads", self.threads), ("--plan-threads", self.plan_threads)] {
            if n > MAX_THREADS {
                return Err(Error::input(flag, format_args!("must be at most {MAX_THREADS}, got {n}")));
            }
        }
        if let Some((i, at)) = self.lose {
            let flag = "--lose-vehicle";
            if i >= vehicles {
                let why = format_args!("vehicle {i} does not exist (the scenario has {vehicles}, numbered from 0)");
                return Err(Error::input(flag, why));
            }
            if at >= steps {
                return Err(Error::input(flag, format_args!("step {at} is not before the mission's end T = {steps}")));
            }
        }
        if self.strategies.is_empty() {
            return Err(Error::input("--strategies", "must name at least one strategy"));
        }
        let mut strategies = Vec::new();
        for s in &self.strategies {
            if !strategies.contains(s) {
                strategies.push(*s);
            }
        }
        let knobs = |flag: &str, values: &[f64]| -> Result<Vec<f64>> {
            if values.is_empty() || values.len() > MAX_KNOBS {
                let why = format_args!("must list 1 to {MAX_KNOBS} numbers, got {}", values.len());
                return Err(Error::input(flag, why));
            }
            let mut out: Vec<f64> = Vec::new();
            for &v in values {
                if !(v.is_finite() && v > 0.0) {
                    let why = format_args!("every value must be a finite number > 0, got {}", Short(v));
                    return Err(Error::input(flag, why));
                }
                let (lo, hi) = KNOB_RANGE;
                if !(lo..=hi).contains(&v) {
                    let why = format_args!("every value must be in {lo:e}..={hi:e}, got {}", Short(v));
                    return Err(Error::input(flag, why));
                }
                if !out.contains(&v) {
                    out.push(v);
                }
            }
            Ok(out)
        };
        let effort_scales = knobs("--effort-scales", &self.effort_scales)?;
        let lawnmower_passes = knobs("--lawnmower-passes", &self.lawnmower_passes)?;
        let greedy_speeds = knobs("--greedy-speeds", &self.greedy_speeds)?;
        Ok(Options {
            steps,
            replan_every,
            verification: self.verification,
            budget: self.budget.map_or(Budget::Evaluations(self.evals), Budget::Seconds),
            current: self.current,
            current_walk: self.current_walk,
            current_error: CurrentError { bias: self.current_error, walk: self.current_error_walk },
            seeds: self.seeds,
            first_seed: self.seed,
            lose: self.lose,
            strategies,
            effort_scales,
            lawnmower_passes,
            greedy_speeds,
            precision: self.precision,
            threads: self.threads,
            plan_threads: self.plan_threads,
            log: false,
        })
    }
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
    /// initial controls extended by repeating the last (validated postcard bytes); the
    /// shrinking horizon's base problem too.
    pub open_bytes: Vec<u8>,
    /// The same scenario, decoded.
    pub open: HostScenario,
    /// The ensemble member of the scenario: an ensemble mission (a moving field) when present.
    pub ensemble: Option<EnsembleSpec>,
    /// The mission's settings.
    pub options: Options,
}

impl Setup {
    /// The setup of `scenario` (validated `bytes`, with its `ensemble` member if any) under
    /// `options`.
    ///
    /// # Errors
    ///
    /// A fixed verification time `F` shorter than the mission (`--steps`), or a whole-mission
    /// scenario beyond the host's capacities; an ensemble strategy or a current error without
    /// an ensemble, a file ensemble, or an ensemble mission whose truths are beyond the
    /// [`crate::footprint::Allowance`].
    pub fn new(
        source: &str,
        scenario: HostScenario,
        bytes: Vec<u8>,
        ensemble: Option<EnsembleSpec>,
        options: Options,
    ) -> Result<Self> {
        let (k, f) = (scenario.horizon.steps, scenario.horizon.forecast);
        match &ensemble {
            None => {
                if let Some(s) = options.strategies.iter().find(|s| s.ensemble()) {
                    let why =
                        format_args!("{} plans over an ensemble: the scenario has no `ensemble` member", s.name());
                    return Err(Error::input("--strategies", why));
                }
                let e = options.current_error;
                for (flag, on) in [("--current-error", e.bias != [0.0, 0.0]), ("--current-error-walk", e.walk != 0.0)] {
                    if on {
                        let why = "moves the true field of an ensemble mission: the scenario has no `ensemble` member";
                        return Err(Error::input(flag, why));
                    }
                }
            }
            Some(spec) => {
                let b = world::builtin(spec, source)?;
                let cells = u64::from(scenario.grid.nx) * u64::from(scenario.grid.ny);
                let lead = f.saturating_sub(k) as usize;
                let len = options.steps.saturating_add(lead);
                // The largest factor a replan makes: the whole mission's for the open loop.
                let whole = options.strategies.contains(&Strategy::EnsembleOpenLoop);
                let horizon = if whole { options.steps } else { k as usize };
                crate::ensemble::estimate::<f64>(b, &scenario.grid, horizon, horizon.saturating_add(lead))
                    .map_err(|e| Error::input("--steps", format_args!("an ensemble plan of {horizon} steps: {e}")))?;
                // Every step forecasts the analysis F - K steps ahead: lead x cells x members
                // per step, and analyses every cell.
                let members = if b.exact { cells } else { b.members as u64 };
                let work = crate::footprint::product(&[options.steps as u64, lead as u64 + 1, cells, members]);
                let what = format_args!(
                    "the ensemble filter's forecasts ({} steps x {} steps ahead x {} cells x {} members)",
                    options.steps,
                    lead + 1,
                    crate::footprint::Count(cells),
                    members
                );
                crate::footprint::Allowance::from_env()?.work("--steps", work, what)?;
                let bytes = flow::Flow::bytes(cells as usize, len).saturating_mul(options.threads.max(1) as u64);
                let what = format_args!(
                    "the true field at every step (T + F - K + 1 = {} steps x {} cells, per thread)",
                    len.saturating_add(1),
                    crate::footprint::Count(cells)
                );
                crate::footprint::Allowance::from_env()?.memory("--steps", bytes, what)?;
            }
        }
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
        Ok(Self { source: source.to_string(), scenario, bytes, open_bytes, open, ensemble, options })
    }

    /// The scenario bytes a planning strategy plans with: the scenario's (`whole`: the
    /// whole-mission scenario's) with every vehicle's control weight `Qu` times `scale`; the
    /// bytes as given for a scale of 1.
    ///
    /// # Errors
    ///
    /// A scaled scenario that no longer validates (a weight that overflows).
    pub fn planning_bytes(&self, whole: bool, scale: f64) -> Result<Vec<u8>> {
        let given = if whole { &self.open_bytes } else { &self.bytes };
        if scale == 1.0 {
            return Ok(given.clone());
        }
        let mut s = if whole { self.open.clone() } else { self.scenario.clone() };
        for v in &mut s.vehicles {
            v.control_weight.iter_mut().for_each(|w| *w *= scale);
        }
        crate::format::scenario::encode_checked(&s, &format!("{} (control weight x {scale})", self.source))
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
    /// `records[entry][seed]`, in the order of [`Options::entries`] and of the seeds.
    pub records: Vec<Vec<Record>>,
    /// Wall time of the whole simulation (seconds).
    pub seconds: f64,
}

/// Runs every entry on every seed (the first seed's run of the first entry keeps
/// [`GIF_FRAMES`] variance maps for the GIF), telling `watch` of every step flown.
///
/// # Errors
///
/// The first error of any run.
pub fn simulate(setup: &Setup, watch: &dyn Watch) -> Result<Results> {
    let o = &setup.options;
    let entries = o.entries();
    let jobs: Vec<(usize, u64)> =
        (0..entries.len()).flat_map(|s| (0..o.seeds).map(move |k| (s, o.first_seed + k))).collect();
    let total = (jobs.len() * o.steps) as u64;
    watch.begin(total, &format!("{} runs on {} threads", jobs.len(), o.threads.max(1)));
    let start = std::time::Instant::now();
    let next = AtomicUsize::new(0);
    let done: Mutex<Vec<Option<Result<Record>>>> = Mutex::new(jobs.iter().map(|_| None).collect());
    let work = || {
        loop {
            let j = next.fetch_add(1, Ordering::Relaxed);
            let Some(&(s, seed)) = jobs.get(j) else { break };
            let frames = if s == 0 && seed == o.first_seed { GIF_FRAMES } else { 0 };
            let entry = entries[s];
            let out = match o.precision {
                Precision::F32 => run::fly::<f32>(setup, entry, seed, frames, watch),
                Precision::F64 => run::fly::<f64>(setup, entry, seed, frames, watch),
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
                .spawn_scoped(scope, work)
                .map_err(|e| Error::internal(format_args!("cannot start a thread: {e}")))?;
            handles.push(h);
        }
        for h in handles {
            h.join().unwrap_or_else(|payload| std::panic::resume_unwind(payload));
        }
        Ok(())
    })?;
    watch.end();
    let done = done.into_inner().map_err(|_| Error::internal("a mission worker failed"))?;
    if let Some(e) = done.iter().find_map(|d| match d {
        Some(Err(e)) => Some(e.clone()),
        _ => None,
    }) {
        return Err(e);
    }
    let mut records: Vec<Vec<Record>> = entries.iter().map(|_| Vec::new()).collect();
    for (out, (s, _)) in done.into_iter().zip(&jobs) {
        match out {
            Some(Ok(r)) => records[*s].push(r),
            _ => return Err(Error::internal("a mission run did not finish")),
        }
    }
    Ok(Results { records, seconds: start.elapsed().as_secs_f64() })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn request() -> Request {
        Request {
            steps: Some(200),
            replan_every: None,
            budget: None,
            evals: 40,
            current: [0.15, 0.1],
            current_walk: 0.0,
            current_error: [0.0, 0.0],
            current_error_walk: 0.0,
            seeds: 2,
            seed: 0,
            lose: Some((1, 100)),
            strategies: vec![Strategy::Dao, Strategy::Dao, Strategy::Lawnmower],
            effort_scales: vec![1.0, 0.1, 1.0],
            lawnmower_passes: vec![1.0],
            greedy_speeds: vec![1.0],
            verification: Verification::Rolling,
            precision: Precision::F64,
            threads: 1,
            plan_threads: 1,
        }
    }

    /// A mission whose watch asks to stop part way ends in `Stopped` (exit code 130).
    #[test]
    fn a_watch_stops_a_mission() {
        use crate::watch::tests::StopAfter;
        let s = crate::preset::mission(&crate::preset::MissionOptions { growing: false, grid: 15, steps: 10 }).unwrap();
        let request = Request { steps: Some(20), lose: None, ..request() };
        let options = request.options(10, s.vehicles.len()).unwrap();
        let bytes = crate::format::scenario::to_postcard(&s).unwrap();
        let setup = Setup::new("s", s, bytes, None, options).unwrap();
        let stop = StopAfter { after: 40, polls: std::sync::atomic::AtomicUsize::new(0) };
        let e = simulate(&setup, &stop).unwrap_err();
        assert_eq!((e.clone(), e.exit_code()), (Error::Stopped, crate::error::EXIT_STOPPED));
    }

    /// Defaults come from the horizon, repeats of a strategy are flown once, and every value
    /// out of range is an error naming its flag.
    #[test]
    fn requests_are_checked_against_the_scenario() {
        let o = request().options(50, 2).unwrap();
        assert_eq!((o.steps, o.replan_every, o.lose), (200, 10, Some((1, 100))));
        assert_eq!(o.strategies, [Strategy::Dao, Strategy::Lawnmower]);
        assert_eq!(o.effort_scales, [1.0, 0.1]);
        let names: Vec<String> = o.entries().iter().map(|e| e.name()).collect();
        assert_eq!(names, ["dao-x1", "dao-x0.1", "lawnmower"]);
        let bad = |change: fn(&mut Request), flag: &str, why: &str| {
            let mut r = request();
            change(&mut r);
            let e = r.options(50, 2).unwrap_err().to_string();
            assert!(e.starts_with(flag) && e.contains(why), "{flag}: {e}");
        };
        bad(|r| r.lose = Some((2, 5)), "--lose-vehicle", "vehicle 2 does not exist");
        bad(|r| r.lose = Some((1, 200)), "--lose-vehicle", "step 200 is not before");
        bad(|r| r.steps = Some(0), "--steps", "must be in 1..=");
        bad(|r| r.replan_every = Some(0), "--replan-every", ">= 1");
        bad(|r| r.evals = 0, "--evals", ">= 1");
        bad(|r| r.seeds = 0, "--seeds", ">= 1");
        bad(|r| r.seeds = u64::MAX, "--seeds", "at most 100000");
        bad(|r| r.seed = u64::MAX - 1, "--seed", "runs past the last seed");
        bad(|r| r.threads = 0, "--threads", ">= 1");
        bad(|r| r.plan_threads = 0, "--plan-threads", ">= 1");
        bad(|r| r.plan_threads = MAX_THREADS + 1, "--plan-threads", "at most");
        bad(|r| r.budget = Some(f64::NAN), "--budget", "finite");
        bad(|r| r.current_walk = -1.0, "--current-walk", ">= 0");
        bad(|r| r.current = [f64::INFINITY, 0.0], "--current", "finite");
        bad(|r| r.current_error = [0.0, f64::NAN], "--current-error", "finite");
        bad(|r| r.current_error = [1e30, 0.0], "--current-error", "drifts past");
        bad(|r| r.current_error_walk = -0.5, "--current-error-walk", ">= 0");
        bad(|r| r.strategies.clear(), "--strategies", "at least one");
        bad(|r| r.effort_scales = vec![1.0, 0.0], "--effort-scales", "finite number > 0, got 0");
        bad(|r| r.lawnmower_passes = vec![f64::NAN], "--lawnmower-passes", "finite number > 0");
        bad(|r| r.greedy_speeds.clear(), "--greedy-speeds", "1 to 16 numbers, got 0");
        bad(|r| r.greedy_speeds = vec![1.0; 17], "--greedy-speeds", "got 17");
        bad(|r| r.lawnmower_passes = vec![1e-300], "--lawnmower-passes", "must be in 1e-6..=1e6");
    }
}

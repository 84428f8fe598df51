//! One run: one strategy flown through the world of one seed, step by step.
//!
//! At mission step `s` (`0..T`), in this order: a vehicle reported lost at `s` is dropped
//! (it neither moves nor measures from now on; DAO replans at once); the pilot gives the
//! controls of step `s` (replanning first when due); every flying vehicle moves by its dynamics
//! and then by the current; the truth advances to `s + 1`; the filter predicts; every sensor
//! scheduled at `s + 1` measures the truth from where its vehicle is (fixed sensors from their
//! posts) and the filter assimilates; the metrics of step `s + 1` are recorded. Step 0's row is
//! the prior against the initial truth.
//!
//! The planning arithmetic (filter, planner) is `T`; the truth, the measurements' noise and the
//! metrics' sums are computed in `f64` and rounded to `T` where the filter takes them.

use dao_core::Real;
use dao_core::dynamics::{CONTROL_CAP, State};
use dao_core::filter::Source;
use dao_core::mission::{MissionIn, MissionSettings};
use dao_core::scenario::load;

use crate::capacity::{Grown, HostControls};
use crate::error::{InFile, Result};
use crate::grown::GrownList;
use crate::mission::Setup;
use crate::mission::greedy::{Greedy, GreedySettings};
use crate::mission::lawnmower::Lawnmower;
use crate::mission::live::{Reading, SensorId};
use crate::mission::log::Entry as LogEntry;
use crate::mission::metrics::{Row, effort, physical_effort};
use crate::mission::strategy::{Engine, EnsembleEngine, Entry, Pilot, Replan, Strategy};
use crate::mission::truth::{Current, FIXED_ID, Stream};
use crate::mission::world::{Seen, World, builtin, ensemble_model};
use crate::watch::Watch;
use dao_core::storage::List;

/// What one run recorded.
#[derive(Debug, Clone)]
pub struct Record {
    /// The strategy and knob flown.
    pub entry: Entry,
    /// The seed of the world.
    pub seed: u64,
    /// One row per step, `0..=T`.
    pub rows: Vec<Row>,
    /// Every replan made.
    pub replans: Vec<Replan>,
    /// Every vehicle's executed positions at steps `0..=T`, `paths[i][s]` (length units).
    pub paths: Vec<Vec<[f64; 2]>>,
    /// Every vehicle's executed control at steps `0..T`, `controls[i][s]` (`None`: lost, or no
    /// control given).
    pub controls: Vec<Vec<Option<[f64; CONTROL_CAP]>>>,
    /// `|fhat_j - f_j|` per cell at the end (field units).
    pub final_error: Vec<f64>,
    /// The truth, the filter's estimate and its variance at a few steps, when asked for.
    pub frames: Vec<Frame>,
    /// What the vehicles and sensors reported at steps `1..=T` (fixes of every flying vehicle,
    /// every reading with its noise), when [`crate::mission::Options::log`] asks for it in a
    /// diagonal mission: the input of the live loop that replays this run.
    pub log: Vec<LogEntry>,
}

/// The maps of one step, per cell in grid order.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Mission step.
    pub step: usize,
    /// The true field (field units).
    pub truth: Vec<f64>,
    /// The filter's estimate (the ensemble's mean in an ensemble mission; field units).
    pub estimate: Vec<f64>,
    /// The filter's variance (the ensemble's spread; field units²).
    pub variance: Vec<f64>,
}

/// Flies `entry` through the world of `seed`. With `frames > 0`, keeps the maps ([`Frame`]) at
/// about that many evenly spaced steps. `watch` ticks once per step; when it asks to stop
/// ([`Watch::stopped`], polled by every replan's search too) the run ends in
/// [`crate::error::Error::Stopped`].
pub fn fly<T: Real + Send + Sync>(
    setup: &Setup,
    entry: Entry,
    seed: u64,
    frames: usize,
    watch: &dyn Watch,
) -> Result<Record> {
    let o = &setup.options;
    let source = setup.source.as_str();
    let mut initial = Box::new(HostControls::<T>::empty());
    let loaded = load::<T, crate::capacity::Grown>(&setup.bytes, &mut initial).in_file(source)?;
    let mut initial64 = Box::new(HostControls::<f64>::empty());
    let model = load::<f64, crate::capacity::Grown>(&setup.bytes, &mut initial64).in_file(source)?;
    let base = &loaded.problem;
    let truth_model = &model.problem;
    let nv = base.fleet().len();
    let settings = MissionSettings { steps: o.steps, replan_every: o.replan_every, verification: o.verification };

    let strategy = entry.strategy;
    // The open-loop plan's budget: what DAO spends over the whole mission, in one go.
    let whole_budget = o.budget.times(o.steps.div_ceil(o.replan_every));
    let whole = strategy != Strategy::Dao && strategy != Strategy::EnsembleDao;
    let planning = if strategy.plans() { setup.planning_bytes(whole, entry.knob)? } else { Vec::new() };
    let mut init = Box::new(HostControls::<T>::empty());
    let limits: Vec<_> = model.limits.iter().copied().collect();
    let engine = || -> Result<Engine<T>> {
        if !strategy.ensemble() {
            return Ok(Engine::diagonal(o.plan_threads));
        }
        let spec = setup.ensemble.clone().ok_or_else(|| crate::error::Error::internal("no ensemble"))?;
        let b = builtin(&spec, source)?;
        let (model, inflation) = (ensemble_model(b, &setup.scenario.grid, source)?, b.inflation);
        Ok(Engine::Ensemble(Box::new(EnsembleEngine::new(spec, model, inflation, o.plan_threads))))
    };
    let mut pilot = match strategy {
        Strategy::Dao | Strategy::EnsembleDao => {
            let own = load::<T, crate::capacity::Grown>(&planning, &mut init).in_file(source)?;
            Pilot::planned(own, &init, settings, (o.budget, o.budget), true, engine()?, source)?
        }
        Strategy::OpenLoop | Strategy::EnsembleOpenLoop => {
            let own = load::<T, crate::capacity::Grown>(&planning, &mut init).in_file(source)?;
            let whole = MissionSettings { replan_every: o.steps, ..settings };
            Pilot::planned(own, &init, whole, (whole_budget, whole_budget), false, engine()?, source)?
        }
        Strategy::Shrinking => {
            let own = load::<T, crate::capacity::Grown>(&planning, &mut init).in_file(source)?;
            Pilot::planned(own, &init, settings, (whole_budget, o.budget), true, engine()?, source)?
        }
        Strategy::Lawnmower => {
            let lawnmower = Lawnmower::new(&setup.scenario, truth_model, &limits, (o.steps, entry.knob), "lawnmower")?;
            Pilot::Lawnmower(Box::new(lawnmower))
        }
        Strategy::Greedy => {
            // The unit of the knob: the fastest lawnmower vehicle's one-pass speed.
            let once = Lawnmower::new(&setup.scenario, truth_model, &limits, (o.steps, 1.0), "greedy baseline")?;
            let unit = (0..nv).map(|i| once.speed(i)).fold(0.0, f64::max);
            if unit <= 0.0 {
                let why = "the lawnmower's pattern (the unit of the greedy speeds) has no length here";
                return Err(crate::error::Error::input("--greedy-speeds", why));
            }
            let speed = entry.knob * unit;
            let every = o.replan_every;
            let settings = GreedySettings { speed, every, lookahead: every };
            Pilot::Greedy(Box::new(Greedy::new(&setup.scenario, truth_model, &limits, settings)?))
        }
    };
    // Bookkeeping of who flies and what measures, the same for every strategy.
    let mut tracker = Box::new(MissionIn::<T, Grown>::new());
    tracker.start(base, settings, &initial).in_file(source)?;

    let mut world = World::<T>::new(setup, base, truth_model, seed)?;
    let mut current = Current::new(o.current, o.current_walk, seed, Stream::Current);
    let mut states: Vec<State<T>> = base.fleet().iter().map(|v| v.initial).collect();
    let mut lost = vec![false; nv];
    let position = |i: usize, q: &State<T>| base.fleet()[i].dynamics.position(q).map(|x| x.as_f64());
    let mut paths: Vec<Vec<[f64; 2]>> = states.iter().enumerate().map(|(i, q)| vec![position(i, q)]).collect();
    let mut executed: Vec<Vec<Option<[f64; CONTROL_CAP]>>> = vec![Vec::with_capacity(o.steps); nv];
    let frame_every = if frames > 0 { o.steps.div_ceil(frames).max(1) } else { 0 };
    let mut kept = Vec::new();
    let keep = |step: usize, world: &World<T>, kept: &mut Vec<Frame>| {
        if frame_every > 0 && (step.is_multiple_of(frame_every) || step == o.steps) {
            let (truth, estimate, variance) = (world.truth().to_vec(), world.estimate(), world.variance());
            kept.push(Frame { step, truth, estimate, variance });
        }
    };

    let mut rows = vec![world.row(base, 0, [0.0, 0.0])?];
    keep(0, &world, &mut kept);
    let mut replans = Vec::new();
    let mut log = Vec::new();
    let (mut spent, mut physical) = (0.0, 0.0);
    for s in 0..o.steps {
        if watch.stopped() {
            return Err(crate::error::Error::Stopped);
        }
        let mut force = false;
        if let Some((i, at)) = o.lose
            && at == s
            && !lost[i]
        {
            lost[i] = true;
            tracker.lose(i).in_file("--lose-vehicle")?;
            force = pilot.lose(i)?;
        }
        let (controls, replan) = {
            let (filter, ensemble) = world.knowledge()?;
            pilot.controls(s, (&filter, ensemble), &states, &lost, force, watch)?
        };
        if watch.stopped() {
            return Err(crate::error::Error::Stopped);
        }
        let evaluations = replan.as_ref().map_or(0, |r| r.evaluations);
        replans.extend(replan);
        let c = current.step();
        for (i, q) in states.iter_mut().enumerate() {
            let mut flown = None;
            if let (false, Some(u)) = (lost[i], controls.get(i).copied().flatten()) {
                let v = &base.fleet()[i];
                spent += effort(&v.control_weight, &u);
                physical += physical_effort(&u);
                *q = v.dynamics.step(q, &u) + v.dynamics.position_to_state([T::of_f64(c[0]), T::of_f64(c[1])]);
                flown = Some(core::array::from_fn(|c| u[c].as_f64()));
            }
            executed[i].push(flown);
            paths[i].push(position(i, q));
        }
        world.advance(base)?;
        let at = s + 1;
        let mut sources = <GrownList<Source<T>> as List<_>>::EMPTY;
        tracker.sources_into(base, at, &states, &mut sources).in_file(source)?;
        // The same order as `sources`: flying vehicles whose schedule is on, then fixed sensors.
        let mut seen: Vec<Seen> = tracker
            .vehicles()
            .iter()
            .filter(|v| base.fleet()[**v].schedule.active(at))
            .map(|&i| (i as u64, truth_model.fleet()[i].sensor, position(i, &states[i])))
            .collect();
        seen.extend(
            truth_model
                .fixed_sensors()
                .iter()
                .enumerate()
                .filter(|(_, f)| f.schedule.active(at))
                .map(|(k, f)| (FIXED_ID + k as u64, f.sensor, f.position)),
        );
        let values = world.assimilate(base, truth_model, (seed, at), &seen, sources.as_slice())?;
        if o.log && !values.is_empty() {
            log.push(logged(at, &seen, values, &lost, &paths, truth_model));
        }
        rows.push(world.row(base, at, [spent, physical])?);
        if let Some(row) = rows.get_mut(s) {
            row.replan_evaluations = evaluations;
        }
        keep(at, &world, &mut kept);
        watch.tick();
    }
    let final_error = world.error();
    Ok(Record { entry, seed, rows, replans, paths, controls: executed, final_error, frames: kept, log })
}

/// The log entry of step `at`: a fix of every flying vehicle (its path's last position), and
/// what each of `seen` measured (`values`, in its order) with the sensor model's noise.
fn logged(
    at: usize,
    seen: &[Seen],
    values: Vec<Vec<f64>>,
    lost: &[bool],
    paths: &[Vec<[f64; 2]>],
    model: &crate::capacity::HostProblem<'_, f64>,
) -> LogEntry {
    let grid = *model.grid();
    let fixes =
        paths.iter().enumerate().filter(|(i, _)| !lost[*i]).filter_map(|(i, p)| p.last().map(|q| (i, *q))).collect();
    let readings = seen
        .iter()
        .zip(values)
        .map(|((id, sensor, position), values)| {
            let noise = (0..grid.cells())
                .map(|j| {
                    let z = grid.position(j);
                    let (dx, dy) = (position[0] - z[0], position[1] - z[1]);
                    sensor.variance(dx * dx + dy * dy)
                })
                .collect();
            let sensor = match id.checked_sub(FIXED_ID) {
                Some(k) => SensorId::Fixed(k as usize),
                None => SensorId::Vehicle(*id as usize),
            };
            Reading { sensor, position: *position, values, noise: Some(noise) }
        })
        .collect();
    LogEntry { step: at, fixes, readings, ..LogEntry::default() }
}

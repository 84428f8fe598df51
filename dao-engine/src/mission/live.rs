//! The live loop: DAO flown on real measurements rather than simulated ones.
//!
//! A ground station or a companion computer drives a [`Live`] mission step by step. At
//! mission step `s`:
//!
//! 1. [`Live::replan`] (optional) plans now with a given budget; otherwise [`Live::controls`]
//!    replans when the scenario's replan interval says so, as `dao-host mission`'s DAO does;
//! 2. [`Live::controls`] gives every vehicle its control for step `s` (send it to the
//!    autopilot);
//! 3. [`Live::assimilate`] closes the step with what came back for step `s + 1`: where each
//!    vehicle is (a position fix; a vehicle without one is dead-reckoned by its dynamics) and
//!    what each sensor read. The filter predicts to `s + 1` and assimilates the readings.
//!
//! It is the diagonal field's per-cell filter and the same planner, problem and warm start as
//! the DAO strategy of [`crate::mission::run::fly`], so a log of that run's measurements
//! replayed here gives its controls and variances bit for bit (`tests/live.rs` checks it).
//! A reading is one sensor's value of every cell, as the core's measurement model has it: its
//! noise comes from the scenario's sensor model at the sensor's distance from each cell, and a
//! noise given with the reading must agree with it (a different instrument is a different
//! scenario).

use dao_core::Real;
use dao_core::dynamics::{Control, State};
use dao_core::error::Short;
use dao_core::filter::{Filter, Measurement, Source};
use dao_core::mission::MissionSettings;
use dao_core::scenario::load;

use crate::capacity::{Grown, HostControls, HostLoaded};
use crate::error::{Error, InFile, Result};
use crate::mission::Setup;
use crate::mission::strategy::{Budget, Engine, Pilot, Replan};
use crate::watch::Watch;

/// Relative disagreement allowed between a reading's noise and the sensor model's.
pub const NOISE_TOLERANCE: f64 = 1e-6;

/// Which sensor a reading comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum SensorId {
    /// The sensor carried by the scenario's vehicle of this index (from 0).
    Vehicle(usize),
    /// The scenario's fixed sensor of this index (from 0).
    Fixed(usize),
}

impl SensorId {
    /// Parses `vehicle-I` or `fixed-K`.
    pub fn parse(s: &str) -> Option<Self> {
        let (kind, n) = s.split_once('-')?;
        let n: usize = n.parse().ok()?;
        match kind {
            "vehicle" => Some(SensorId::Vehicle(n)),
            "fixed" => Some(SensorId::Fixed(n)),
            _ => None,
        }
    }
}

impl core::fmt::Display for SensorId {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            SensorId::Vehicle(i) => write!(f, "vehicle-{i}"),
            SensorId::Fixed(k) => write!(f, "fixed-{k}"),
        }
    }
}

/// One sensor's reading of every cell at one step.
#[derive(Debug, Clone, PartialEq)]
pub struct Reading {
    /// The sensor.
    pub sensor: SensorId,
    /// Where it measured from (length units; a fixed sensor's must be its post).
    pub position: [f64; 2],
    /// The value read of each cell, in grid order (field units; one per cell).
    pub values: Vec<f64>,
    /// The noise variance of each value (field units²), if the instrument reports it; checked
    /// against the sensor model to [`NOISE_TOLERANCE`].
    pub noise: Option<Vec<f64>>,
}

/// A live DAO mission over a diagonal scenario (see the module docs).
pub struct Live<'a, T: Real> {
    base: HostLoaded<'a, T>,
    pilot: Pilot<'a, T>,
    estimate: Vec<T>,
    variance: Vec<T>,
    states: Vec<State<T>>,
    lost: Vec<bool>,
    step: usize,
    steps: usize,
    /// The controls of `step`, once given (what the vehicles fly until the step is closed).
    given: Option<Vec<Option<Control<T>>>>,
    replans: Vec<Replan>,
    /// Whether the next step replans whatever the interval says (after a loss).
    force: bool,
}

impl<'a, T: Real + Send + Sync> Live<'a, T> {
    /// The live mission of `setup` (its steps, replan interval, budget, verification and plan
    /// threads), starting from the scenario's prior and the vehicles' initial states.
    ///
    /// # Errors
    ///
    /// An input error naming the scenario for an ensemble scenario (the live loop runs the
    /// diagonal field's filter), and the scenario's own errors.
    pub fn new(setup: &'a Setup) -> Result<Self> {
        let source = setup.source.as_str();
        if setup.ensemble.is_some() {
            let why = "ensemble: the live loop runs the diagonal field's per-cell filter; an ensemble scenario's \
                       live loop is not built yet (fly it with `dao-host mission`)";
            return Err(Error::input(source, why));
        }
        let o = &setup.options;
        let mut initial = Box::new(HostControls::<T>::empty());
        let base = load::<T, Grown>(&setup.bytes, &mut initial).in_file(source)?;
        let mut init = Box::new(HostControls::<T>::empty());
        let own = load::<T, Grown>(&setup.bytes, &mut init).in_file(source)?;
        let settings = MissionSettings { steps: o.steps, replan_every: o.replan_every, verification: o.verification };
        let engine = Engine::diagonal(o.plan_threads);
        let pilot = Pilot::planned(own, &init, settings, (o.budget, o.budget), true, engine, source)?;
        let cells = base.problem.grid().cells();
        let (mut estimate, mut variance) = (vec![T::ZERO; cells], vec![T::ZERO; cells]);
        Filter::prior(&base.problem, &mut estimate, &mut variance).in_file(source)?;
        let states: Vec<State<T>> = base.problem.fleet().iter().map(|v| v.initial).collect();
        let lost = vec![false; states.len()];
        let given = None;
        Ok(Self {
            base,
            pilot,
            estimate,
            variance,
            states,
            lost,
            step: 0,
            steps: o.steps,
            given,
            replans: Vec::new(),
            force: false,
        })
    }

    /// The present mission step `s` (steps closed so far).
    pub fn step(&self) -> usize {
        self.step
    }

    /// The mission's length `T` (steps).
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// Every replan made so far.
    pub fn replans(&self) -> &[Replan] {
        &self.replans
    }

    /// The filter's estimate per cell (field units, grid order).
    pub fn estimate(&self) -> Vec<f64> {
        self.estimate.iter().map(|v| v.as_f64()).collect()
    }

    /// The filter's variance per cell (field units², grid order).
    pub fn variance(&self) -> Vec<f64> {
        self.variance.iter().map(|v| v.as_f64()).collect()
    }

    /// `sum_j t_j p_j`, the filter's target-weighted variance now.
    ///
    /// # Errors
    ///
    /// The core's filter errors (none for a loaded scenario).
    pub fn weighted_variance(&self) -> Result<f64> {
        let (mut e, mut p) = (self.estimate.clone(), self.variance.clone());
        let filter = Filter::new(&mut e, &mut p).in_file("live filter")?;
        Ok(filter.weighted_variance(&self.base.problem).in_file("live filter")?.as_f64())
    }

    /// Every vehicle's number of control components, in the scenario's order.
    pub fn control_dims(&self) -> Vec<usize> {
        self.base.problem.fleet().iter().map(|v| v.dynamics.control_dim()).collect()
    }

    /// Every vehicle's position now (length units).
    pub fn positions(&self) -> Vec<[f64; 2]> {
        let fleet = self.base.problem.fleet();
        self.states.iter().zip(fleet).map(|(q, v)| v.dynamics.position(q).map(|x| x.as_f64())).collect()
    }

    /// Plans now, within `budget`, from the filter's state and the vehicles' states, and takes
    /// the new plan's controls for this step; later replans keep this budget.
    ///
    /// # Errors
    ///
    /// An input error at `replan` once this step's controls were given (close the step with
    /// [`Self::assimilate`] first), after the mission's end, or with no vehicle left; the
    /// planner's errors.
    pub fn replan(&mut self, budget: Budget, watch: &dyn Watch) -> Result<Replan> {
        if self.given.is_some() {
            let why = format_args!(
                "the controls of step {} were already given: assimilate step {} first",
                self.step,
                self.step + 1
            );
            return Err(Error::input("replan", why));
        }
        self.pilot.set_budget(budget);
        self.take(true, watch)?;
        self.replans
            .last()
            .cloned()
            .filter(|r| r.step == self.step)
            .ok_or_else(|| Error::input("replan", "no vehicle is left to plan for"))
    }

    /// The controls of this step for every vehicle of the scenario (`None`: lost), replanning
    /// first when the replan interval says so (with the last budget given).
    ///
    /// # Errors
    ///
    /// An input error at `controls` after the mission's end; the planner's errors.
    pub fn controls(&mut self, watch: &dyn Watch) -> Result<Vec<Option<Control<T>>>> {
        if self.given.is_none() {
            self.take(false, watch)?;
        }
        Ok(self.given.clone().unwrap_or_default())
    }

    /// The present plan's predicted positions of every vehicle from this step to the plan's
    /// end, `paths[i][k]` at mission step `s + k` (length units; a lost vehicle's is its
    /// position alone).
    pub fn plan_paths(&self) -> Vec<Vec<[f64; 2]>> {
        let fleet = self.base.problem.fleet();
        let start = self.step;
        let mut out = Vec::with_capacity(fleet.len());
        for (i, v) in fleet.iter().enumerate() {
            let (mut q, mut path) = (self.states[i], vec![v.dynamics.position(&self.states[i]).map(|x| x.as_f64())]);
            let mut at = start;
            while let Some(u) = self.control_at(i, at) {
                q = v.dynamics.step(&q, &u);
                path.push(v.dynamics.position(&q).map(|x| x.as_f64()));
                at += 1;
            }
            out.push(path);
        }
        out
    }

    /// The control of vehicle `i` at mission step `at`: the given ones at this step, the plan's
    /// later.
    fn control_at(&self, i: usize, at: usize) -> Option<Control<T>> {
        if self.lost.get(i).copied().unwrap_or(true) {
            return None;
        }
        match (&self.given, at == self.step) {
            (Some(given), true) => given.get(i).copied().flatten(),
            _ => self.pilot.planned_control(i, at),
        }
    }

    /// Reports vehicle `i` (from 0) lost: it neither moves nor measures from now on, and the
    /// next step is replanned without it.
    ///
    /// # Errors
    ///
    /// An input error at `vehicle` for an unknown or already lost vehicle, or once this step's
    /// controls were given.
    pub fn lose(&mut self, i: usize) -> Result<()> {
        if self.lost.get(i).copied().unwrap_or(true) {
            return Err(Error::input("vehicle", format_args!("{i} is not a flying vehicle of the scenario")));
        }
        if self.given.is_some() {
            return Err(Error::input("vehicle", "the step's controls were already given: report the loss before them"));
        }
        self.pilot.lose(i)?;
        self.lost[i] = true;
        self.force = true;
        Ok(())
    }

    /// Closes step `s` with what came back for step `at = s + 1`: the vehicles' position
    /// `fixes` (`(vehicle, position)`, length units; a vehicle's reading places it too, unless
    /// it has a fix; a vehicle placed by neither is dead-reckoned) and the sensors' `readings` (any order;
    /// they are assimilated vehicles first, then fixed sensors, each by index, as the mission's
    /// simulation orders them). This step's controls are taken first if they were not.
    ///
    /// # Errors
    ///
    /// An input error naming `time` when `at` is not `s + 1`, `fixes[i]` or `readings[i]` (and
    /// the field) for an unknown or lost vehicle, a repeated sensor, a non-finite or
    /// out-of-reach position, a fixed sensor away from its post, a values length other than the
    /// number of cells, a non-finite value or a noise that disagrees with the sensor model; the
    /// filter's errors. Nothing changes on error.
    pub fn assimilate(
        &mut self,
        at: usize,
        fixes: &[(usize, [f64; 2])],
        readings: &[Reading],
        watch: &dyn Watch,
    ) -> Result<()> {
        if at != self.step + 1 {
            return Err(Error::input("time", format_args!("step {at} is not the next step, {}", self.step + 1)));
        }
        if self.given.is_none() {
            self.take(false, watch)?;
        }
        let problem = &self.base.problem;
        let fleet = problem.fleet();
        let grid = *problem.grid();
        let reach = Reach::of(&grid);
        for (n, (i, p)) in fixes.iter().enumerate() {
            self.flying(*i, &format!("fixes[{n}].vehicle"))?;
            if fixes[..n].iter().any(|(v, _)| v == i) {
                return Err(Error::input(
                    format_args!("fixes[{n}].vehicle"),
                    format_args!("vehicle-{i} has a second fix at step {at}"),
                ));
            }
            reach.check(*p, &format!("fixes[{n}].position"))?;
        }
        let mut order: Vec<usize> = (0..readings.len()).collect();
        order.sort_by_key(|n| readings[*n].sensor);
        for w in order.windows(2) {
            if readings[w[0]].sensor == readings[w[1]].sensor {
                let why = format_args!("{} read twice at step {at}", readings[w[1]].sensor);
                return Err(Error::input(format_args!("readings[{}].sensor", w[1]), why));
            }
        }
        let cells = grid.cells();
        let mut sources = Vec::with_capacity(readings.len());
        for (n, r) in readings.iter().enumerate() {
            let field = |f: &str| format!("readings[{n}].{f}");
            reach.check(r.position, &field("position"))?;
            let sensor = match r.sensor {
                SensorId::Vehicle(i) => {
                    self.flying(i, &field("sensor"))?;
                    let position = r.position.map(T::of_f64);
                    (fleet[i].sensor, Source::Carried { sensor: fleet[i].sensor, position })
                }
                SensorId::Fixed(k) => {
                    let Some(f) = problem.fixed_sensors().get(k) else {
                        let why = format_args!(
                            "{} is not a fixed sensor of the scenario (it has {})",
                            r.sensor,
                            problem.fixed_sensors().len()
                        );
                        return Err(Error::input(field("sensor"), why));
                    };
                    let post = f.position.map(|x| x.as_f64());
                    let tol = reach.size * 1e-9;
                    if (post[0] - r.position[0]).abs() > tol || (post[1] - r.position[1]).abs() > tol {
                        let why = format_args!(
                            "{} stands at ({}, {}) in the scenario, not at ({}, {})",
                            r.sensor,
                            Short(post[0]),
                            Short(post[1]),
                            Short(r.position[0]),
                            Short(r.position[1])
                        );
                        return Err(Error::input(field("position"), why));
                    }
                    (f.sensor, Source::Fixed(k))
                }
            };
            if r.values.len() != cells {
                let why = format_args!("{} values, the grid has {cells} cells", r.values.len());
                return Err(Error::input(field("values"), why));
            }
            if let Some(j) = r.values.iter().position(|v| !v.is_finite()) {
                return Err(Error::input(
                    format_args!("{}[{j}]", field("values")),
                    format_args!("{} is not finite", Short(r.values[j])),
                ));
            }
            if let Some(noise) = &r.noise {
                if noise.len() != cells {
                    let why = format_args!("{} noises, the grid has {cells} cells", noise.len());
                    return Err(Error::input(field("noise"), why));
                }
                for (j, given) in noise.iter().enumerate() {
                    let z = grid.position(j).map(|x| x.as_f64());
                    let (dx, dy) = (r.position[0] - z[0], r.position[1] - z[1]);
                    let model = sensor.0.variance(T::of_f64(dx * dx + dy * dy)).as_f64();
                    let agrees = (given - model).abs() <= NOISE_TOLERANCE * model.abs().max(f64::MIN_POSITIVE)
                        || (given.is_infinite() && model.is_infinite() && *given > 0.0);
                    if !agrees {
                        let why = format_args!(
                            "{} disagrees with the scenario's sensor model, which gives {} at this distance \
                             (dao's filter takes the model's noise; a different instrument is a different scenario)",
                            Short(*given),
                            Short(model)
                        );
                        return Err(Error::input(format_args!("{}[{j}]", field("noise")), why));
                    }
                }
            }
            sources.push((r.sensor, sensor.1, r.values.iter().map(|v| T::of_f64(*v)).collect::<Vec<T>>()));
        }
        sources.sort_by_key(|s| s.0);
        let mut states = self.states.clone();
        for (i, q) in states.iter_mut().enumerate() {
            if let Some(u) = self.given.as_ref().and_then(|g| g.get(i).copied().flatten()) {
                *q = fleet[i].dynamics.step(q, &u);
            }
        }
        // A vehicle's reading places it too, unless a fix is given.
        let placed = readings.iter().filter_map(|r| match r.sensor {
            SensorId::Vehicle(i) if !fixes.iter().any(|(v, _)| *v == i) => Some((i, r.position)),
            _ => None,
        });
        for (i, p) in fixes.iter().copied().chain(placed) {
            // The fix replaces the position exactly; the other components stay the
            // dynamics' (added to zero as the simulation adds the current).
            let d = &fleet[i].dynamics;
            let q = &mut states[i];
            *q = *q - d.position_to_state(d.position(q)) + d.position_to_state(p.map(T::of_f64));
        }
        let (mut estimate, mut variance) = (self.estimate.clone(), self.variance.clone());
        let measurements: Vec<Measurement<'_, T>> =
            sources.iter().map(|(_, source, values)| Measurement { source: *source, values }).collect();
        Filter::new(&mut estimate, &mut variance)
            .and_then(|mut f| {
                f.predict(problem)?;
                f.assimilate(problem, &measurements)
            })
            .in_file("live filter")?;
        (self.estimate, self.variance, self.states) = (estimate, variance, states);
        self.step = at;
        self.given = None;
        Ok(())
    }

    /// Checks that `i` is a flying vehicle of the scenario.
    fn flying(&self, i: usize, field: &str) -> Result<()> {
        match self.lost.get(i) {
            Some(false) => Ok(()),
            Some(true) => Err(Error::input(field, format_args!("vehicle-{i} was reported lost"))),
            None => Err(Error::input(
                field,
                format_args!("vehicle-{i} is not a vehicle of the scenario (it has {})", self.lost.len()),
            )),
        }
    }

    /// Takes this step's controls from the pilot (replanning first when due or `force`d).
    fn take(&mut self, force: bool, watch: &dyn Watch) -> Result<()> {
        if self.step >= self.steps {
            return Err(Error::input(
                "controls",
                format_args!("the mission is over: all {} steps were flown", self.steps),
            ));
        }
        let (mut e, mut p) = (self.estimate.clone(), self.variance.clone());
        let filter = Filter::new(&mut e, &mut p).in_file("live filter")?;
        let force = force || core::mem::take(&mut self.force);
        let (controls, replan) =
            self.pilot.controls(self.step, (&filter, None), &self.states, &self.lost, force, watch)?;
        self.replans.extend(replan);
        self.given = Some(controls);
        Ok(())
    }
}

/// Where a position may be: within the grid's own size of its first and last cell on every
/// side (a sensor further out sees nothing of the field; its position is more likely in other
/// units).
struct Reach {
    lo: [f64; 2],
    hi: [f64; 2],
    size: f64,
}

impl Reach {
    fn of<T: Real>(grid: &dao_core::grid::Grid<T>) -> Self {
        let lo = grid.position(0).map(|x| x.as_f64());
        let hi = grid.position(grid.cells().saturating_sub(1)).map(|x| x.as_f64());
        let size = (hi[0] - lo[0]).max(hi[1] - lo[1]).max(f64::MIN_POSITIVE);
        Self { lo, hi, size }
    }

    /// Checks that `p` is finite and within reach; errors name `field`.
    fn check(&self, p: [f64; 2], field: &str) -> Result<()> {
        if !(p[0].is_finite() && p[1].is_finite()) {
            return Err(Error::input(field, format_args!("({}, {}) is not finite", Short(p[0]), Short(p[1]))));
        }
        let inside = (0..2).all(|a| p[a] >= self.lo[a] - self.size && p[a] <= self.hi[a] + self.size);
        if !inside {
            let why = format_args!(
                "({}, {}) is off the grid: more than the grid's size ({}) beyond its cells ({}, {}) .. ({}, {})",
                Short(p[0]),
                Short(p[1]),
                Short(self.size),
                Short(self.lo[0]),
                Short(self.lo[1]),
                Short(self.hi[0]),
                Short(self.hi[1])
            );
            return Err(Error::input(field, why));
        }
        Ok(())
    }
}

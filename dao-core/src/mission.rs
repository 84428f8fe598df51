//! The receding-horizon step of a mission: replan from the filter's state, the vehicles' actual
//! states and the previous plan, within the caller's budget (docs/math.md section 12).
//!
//! A mission runs `T` steps ([`MissionSettings::steps`]) with the scenario's planning problem
//! (the *base* problem: grid, field model, horizon `K`, forecast `F`, fleet, fixed sensors,
//! growth). Mission step `s` is the time at which the vehicles are in state `q_s`; control
//! `u_s` moves them to `q_{s+1}`, where they measure (docs/math.md section 1, shifted by `s`).
//! The loop a caller runs, every `m` steps ([`MissionSettings::replan_every`]):
//!
//! 1. [`Mission::problem`]: the next problem. Its prior `p0` is the filter's variance (lent
//!    per-cell array), a growing field's estimate is the filter's estimate, each vehicle starts
//!    at its *actual* state, the schedules of the sensors are shifted so that the problem's step
//!    `k` is mission step `s + k`, and the horizon is [`MissionSettings::horizon`]:
//!    - `K' = min(K, T - s)` steps;
//!    - with a [`Verification::Fixed`] time, `F' = F - s` (the original verification step, now
//!      closer), and `K'` is also clamped to `K' <= F'` so that the plan never measures past the
//!      time it is verified at; replanning at or after step `F` is an error;
//!    - with a [`Verification::Rolling`] window, `F' = K' + (F - K)`: the same lead past the
//!      plan's end as the scenario.
//! 2. [`Mission::replan`]: the previous plan shifted by the steps executed since it was made
//!    ([`Controls::shift`] with [`Tail::RepeatLast`]) and cut (or extended) to `K'` steps is the
//!    warm start; the [`Planner`] improves it within the caller's [`Budget`] and the best plan
//!    becomes the mission's plan. With a budget that is used up at once the plan is the shifted
//!    one, unchanged.
//! 3. The caller executes the controls of [`Mission::window`] (at most `m` steps,
//!    [`Mission::control`]), moves the truth, measures, runs the filter ([`crate::filter`]; the
//!    measurement sources of a step come from [`Mission::sources`]) and records the executed
//!    steps with [`Mission::advance`].
//!
//! A vehicle that fails mid-mission is reported with [`Mission::lose`]: its row leaves the plan
//! and the next problem, and the others replan without it. The problem's and the plan's vehicle
//! `r` is the scenario's vehicle [`Mission::vehicles`]`()[r]`; every method that takes a vehicle
//! index or a per-vehicle array (states, limits) takes the scenario's numbering, and errors about
//! a vehicle name the scenario's index.
//!
//! The vehicles' penalties are kept as the scenario gives them; a terminal penalty (return to a
//! base) is therefore charged at the end of each plan, which is the end of the mission once
//! `T - s <= K`.
//!
//! Memory: `size_of::<Mission<T, NV, NK>>()` is `size_of::<Controls<T, NV, NK>>()` (the plan)
//! plus `(NV + 6)` words (vehicle list, settings, counters); pinned by a test. The problem it
//! builds borrows the filter's slices and holds no per-cell array of its own.

use core::ops::Range;

use heapless::Vec;

use crate::Real;
use crate::controls::{ControlsIn, Tail};
use crate::dynamics::{CONTROL_CAP, Control, State};
use crate::error::{Error, Location, Result};
use crate::field::{CellValue, Growth};
use crate::filter::{Filter, Source};
use crate::optimize::{Budget, Observer, Settings, Vector};
use crate::plan::{Evaluator, Outcome, PlannerIn, SearchIn, WorkspaceEvaluator, check_limits};
use crate::problem::{MAX_FIXED, ProblemIn};
use crate::sensor::{FixedSensor, Schedule};
use crate::storage::{Fixed, Fleet, Layout, List};

/// When the forecast of each replanned problem is verified.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Verification {
    /// At the scenario's forecast step `F`, counted from the mission's start: `F' = F - s`.
    Fixed,
    /// At the scenario's lead `F - K` past each plan's end: `F' = K' + (F - K)`.
    #[default]
    Rolling,
}

/// The settings of a mission.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MissionSettings {
    /// Mission length `T` in steps (`>= 1`).
    pub steps: usize,
    /// Replan interval `m` in steps (`>= 1`): the controls executed from each plan.
    pub replan_every: usize,
    /// How each plan's forecast step is chosen.
    pub verification: Verification,
}

impl MissionSettings {
    /// Checks `steps >= 1` and `replan_every >= 1`.
    pub fn validate(&self) -> Result<()> {
        for (name, v) in [("mission.steps", self.steps), ("mission.replan_every", self.replan_every)] {
            if v == 0 {
                return Err(Error::Invalid { at: Location::field(name), rule: "must be >= 1" });
            }
        }
        Ok(())
    }

    /// `(K', F')` of a plan made at mission step `at` for a scenario of horizon `steps = K` and
    /// forecast `forecast = F >= K` (see the module docs).
    ///
    /// # Errors
    ///
    /// [`Error::Invalid`] at `mission.step` when `at >= T` (the mission is over) or, with a fixed
    /// verification time, `at >= F` (it has passed); at `horizon.forecast` when `F < K`.
    pub fn horizon(&self, steps: usize, forecast: usize, at: usize) -> Result<(usize, usize)> {
        let lead = forecast
            .checked_sub(steps)
            .ok_or(Error::Invalid { at: Location::field("horizon.forecast"), rule: "must be >= horizon.steps" })?;
        let left = self
            .steps
            .checked_sub(at)
            .filter(|l| *l >= 1)
            .ok_or(Error::Invalid { at: Location::field("mission.step"), rule: "the mission is over" })?;
        let k = steps.min(left);
        match self.verification {
            Verification::Rolling => Ok((k, k + lead)),
            Verification::Fixed => {
                let f = forecast.checked_sub(at).filter(|f| *f >= 1).ok_or(Error::Invalid {
                    at: Location::field("mission.step"),
                    rule: "the fixed verification time has passed",
                })?;
                Ok((k.min(f), f))
            }
        }
    }
}

/// A mission in progress: its settings, where it is, the vehicles still flying and the present
/// plan, for at most `NV` vehicles and plans of at most `NK` steps.
#[derive(Debug, Clone, PartialEq)]
pub struct MissionIn<T: Real, L: Layout> {
    settings: MissionSettings,
    step: usize,
    plan_start: usize,
    plan: ControlsIn<T, L>,
    vehicles: L::Vehicles<usize>,
}

/// A mission in fixed storage for at most `NV` vehicles and plans of at most `NK` steps.
pub type Mission<T, const NV: usize, const NK: usize> = MissionIn<T, Fixed<NV, NK>>;

impl<T: Real, L: Layout> MissionIn<T, L> {
    /// No mission (call [`Self::start`]). A `const fn`, so it can initialise a `static`.
    pub const fn new() -> Self {
        Self {
            settings: MissionSettings { steps: 0, replan_every: 1, verification: Verification::Rolling },
            step: 0,
            plan_start: 0,
            plan: ControlsIn::empty(),
            vehicles: <L::Vehicles<usize> as List<_>>::EMPTY,
        }
    }

    /// Starts a mission of `base`'s whole fleet at step 0 with `initial` as the first warm
    /// start (one row per vehicle of `base`, any number of steps; the first [`Self::replan`]
    /// cuts or extends it to the first horizon).
    ///
    /// # Errors
    ///
    /// Invalid `settings`; [`Error::SizeMismatch`] at `mission.initial` if `initial` has another
    /// number of vehicles than `base`. Nothing changes on error.
    pub fn start(
        &mut self,
        base: &ProblemIn<'_, T, Fleet<T, L>>,
        settings: MissionSettings,
        initial: &ControlsIn<T, L>,
    ) -> Result<()> {
        settings.validate()?;
        settings.horizon(base.steps(), base.forecast(), 0)?;
        let n = base.fleet().len();
        if initial.vehicles() != n {
            return Err(Error::SizeMismatch {
                at: Location::field("mission.initial"),
                expected: n,
                got: initial.vehicles(),
            });
        }
        let mut vehicles = <L::Vehicles<usize> as List<_>>::EMPTY;
        for v in 0..n {
            vehicles.push(v, "vehicles")?;
        }
        self.settings = settings;
        self.step = 0;
        self.plan_start = 0;
        self.plan.copy_from(initial);
        self.vehicles = vehicles;
        Ok(())
    }

    /// The mission's settings.
    pub fn settings(&self) -> &MissionSettings {
        &self.settings
    }

    /// The present mission step `s` (steps executed so far).
    pub fn step(&self) -> usize {
        self.step
    }

    /// Whether all `T` steps have been executed.
    pub fn is_over(&self) -> bool {
        self.step >= self.settings.steps
    }

    /// The scenario's indices of the vehicles still flying, in the order of the plan's and the
    /// next problem's rows (ascending).
    pub fn vehicles(&self) -> &[usize] {
        self.vehicles.as_slice()
    }

    /// The present plan: one row per vehicle of [`Self::vehicles`]; its step `k` is mission step
    /// [`Self::plan_start`]` + k`.
    pub fn plan(&self) -> &ControlsIn<T, L> {
        &self.plan
    }

    /// The mission step at which the present plan's step 0 is executed.
    pub fn plan_start(&self) -> usize {
        self.plan_start
    }

    /// The mission steps whose controls are to come from the present plan before the next
    /// replan: `plan_start .. plan_start + min(m, plan steps)`, and not past `T`.
    pub fn window(&self) -> Range<usize> {
        let len = self.settings.replan_every.min(self.plan.steps());
        self.plan_start..(self.plan_start + len).min(self.settings.steps)
    }

    /// Whether the next step should be replanned first: the window is used up and the mission
    /// is not over.
    pub fn replan_due(&self) -> bool {
        !self.is_over() && self.step >= self.window().end
    }

    /// The control the present plan gives the scenario's vehicle `vehicle` at mission step `at`
    /// (`None` for a lost or unknown vehicle, or a step outside the plan).
    pub fn control(&self, vehicle: usize, at: usize) -> Option<Control<T>> {
        let row = self.row(vehicle)?;
        let k = at.checked_sub(self.plan_start).filter(|k| *k < self.plan.steps())?;
        self.plan.get(row, k).ok()
    }

    /// Records that `steps` more steps were executed (from the present plan).
    ///
    /// # Errors
    ///
    /// [`Error::Invalid`] at `mission.step` if that would go past the end of the plan or of the
    /// mission. Nothing changes on error.
    pub fn advance(&mut self, steps: usize) -> Result<()> {
        let to = self.step.saturating_add(steps);
        if to > self.settings.steps {
            return Err(Error::Invalid {
                at: Location::field("mission.step"),
                rule: "cannot go past the mission's end",
            });
        }
        if to > self.plan_start + self.plan.steps() {
            return Err(Error::Invalid { at: Location::field("mission.step"), rule: "cannot go past the plan's end" });
        }
        self.step = to;
        Ok(())
    }

    /// Drops the scenario's vehicle `vehicle` (lost): it leaves the plan and every later problem.
    ///
    /// # Errors
    ///
    /// [`Error::Invalid`] at `vehicles[<vehicle>].mission` if it is not flying (unknown or
    /// already lost). Nothing changes on error.
    pub fn lose(&mut self, vehicle: usize) -> Result<()> {
        let row = self
            .row(vehicle)
            .ok_or(Error::Invalid { at: Location::vehicle(vehicle, "mission"), rule: "is not flying" })?;
        self.plan.remove_vehicle(row)?;
        self.vehicles.remove(row);
        Ok(())
    }

    /// `(K', F')` of a plan made now (see [`MissionSettings::horizon`]).
    pub fn horizon(&self, base: &ProblemIn<'_, T, Fleet<T, L>>) -> Result<(usize, usize)> {
        self.settings.horizon(base.steps(), base.forecast(), self.step)
    }

    /// The problem to replan at the present step (see the module docs): `base` with the
    /// filter's variance as prior (and estimate, for a growing field), the vehicles still flying
    /// starting at `states` (one actual state per vehicle of `base`, lost ones ignored), shifted
    /// schedules and the present horizon. The problem borrows the filter's slices.
    ///
    /// # Errors
    ///
    /// The horizon's errors; [`Error::Invalid`] at `mission.vehicles` when no vehicle is left;
    /// [`Error::SizeMismatch`] at `filter.variance` or `mission.states` on a grid or fleet of
    /// another size; any validation error of the new problem (a non-finite state is
    /// `vehicles[i].initial[c]`, with the scenario's index `i`).
    pub fn problem<'p>(
        &self,
        base: &ProblemIn<'p, T, Fleet<T, L>>,
        filter: &'p Filter<'_, T>,
        states: &[State<T>],
    ) -> Result<ProblemIn<'p, T, Fleet<T, L>>> {
        if self.vehicles.as_slice().is_empty() {
            return Err(Error::Invalid {
                at: Location::field("mission.vehicles"),
                rule: "no vehicle is left to plan for",
            });
        }
        let (k, f) = self.horizon(base)?;
        let cells = base.grid().cells();
        if filter.cells() != cells {
            return Err(Error::SizeMismatch {
                at: Location::field("filter.variance"),
                expected: cells,
                got: filter.cells(),
            });
        }
        self.check_states(base, states)?;
        let mut fleet = <Fleet<T, L> as List<_>>::EMPTY;
        for &v in self.vehicles.as_slice() {
            let (Some(vehicle), Some(state)) = (base.fleet().get(v), states.get(v)) else {
                return Err(Error::Invalid { at: Location::vehicle(v, "mission"), rule: "not in the scenario" });
            };
            let mut vehicle = vehicle.clone();
            vehicle.initial = *state;
            vehicle.schedule = shifted(&vehicle.schedule, self.step);
            fleet.push(vehicle, "vehicles")?;
        }
        let mut field = base.field().clone();
        field.p0 = CellValue::Explicit(filter.variance());
        let mut problem = ProblemIn::new(*base.grid(), field, k, f, fleet).map_err(|e| self.in_scenario(e))?;
        if !base.fixed_sensors().is_empty() {
            let mut fixed: Vec<FixedSensor<T>, MAX_FIXED> = Vec::new();
            for sensor in base.fixed_sensors() {
                let mut sensor = sensor.clone();
                sensor.schedule = shifted(&sensor.schedule, self.step);
                let full = Error::Capacity { what: "fixed sensors", got: base.fixed_sensors().len(), max: MAX_FIXED };
                fixed.push(sensor).map_err(|_| full)?;
            }
            problem = problem.with_fixed_sensors(fixed)?;
        }
        if let Some(g) = base.growth() {
            let estimate = CellValue::Explicit(filter.estimate());
            problem = problem.with_growth(Growth { gamma: g.gamma, kappa: g.kappa, estimate })?;
        }
        Ok(problem)
    }

    /// Replans `problem` (made by [`Self::problem`] at the present step): shifts the previous
    /// plan by the steps executed since it was made, cuts or extends it to the problem's
    /// horizon, and lets `planner` improve it within `budget`; the best plan becomes the
    /// mission's plan, starting now. `limits` are the actuator limits per vehicle of the
    /// scenario (as for [`Planner::plan`]; lost vehicles' entries are skipped).
    ///
    /// # Errors
    ///
    /// [`Error::SizeMismatch`] at `mission.problem` if the problem's fleet is not the vehicles
    /// still flying, and the limits' errors ([`check_limits`]; nothing changes then either);
    /// the search's errors (the plan is then the shifted warm start, starting now, which can
    /// still be flown).
    pub fn replan<const B: usize, const M: usize, const H: usize, Bu, Ob>(
        &mut self,
        planner: &mut PlannerIn<T, L, B, M>,
        problem: &ProblemIn<'_, T, Fleet<T, L>>,
        limits: &[Option<[T; CONTROL_CAP]>],
        settings: &Settings<T>,
        budget: &mut Bu,
        observer: &mut Ob,
    ) -> Result<Outcome<T, H>>
    where
        Bu: Budget + ?Sized,
        Ob: Observer<ControlsIn<T, L>> + ?Sized,
    {
        let (workspace, search) = planner.parts();
        let mut evaluator = WorkspaceEvaluator { problem, workspace };
        self.replan_by(search, &mut evaluator, problem, limits, settings, budget, observer)
    }

    /// [`Self::replan`] with the caller's search and any evaluator of `problem` (the host's
    /// threaded one, for example): the same warm start, limits and bookkeeping, the
    /// evaluations made by `evaluator`, which must evaluate that same `problem` (nothing here
    /// can check it).
    ///
    /// # Errors
    ///
    /// Those of [`Self::replan`].
    #[allow(clippy::too_many_arguments)]
    pub fn replan_by<const M: usize, const H: usize, E, Bu, Ob>(
        &mut self,
        search: &mut SearchIn<T, L, M>,
        evaluator: &mut E,
        problem: &ProblemIn<'_, T, Fleet<T, L>>,
        limits: &[Option<[T; CONTROL_CAP]>],
        settings: &Settings<T>,
        budget: &mut Bu,
        observer: &mut Ob,
    ) -> Result<Outcome<T, H>>
    where
        E: Evaluator<T, L> + ?Sized,
        Bu: Budget + ?Sized,
        Ob: Observer<ControlsIn<T, L>> + ?Sized,
    {
        let n = self.vehicles.as_slice().len();
        if problem.fleet().len() != n {
            return Err(Error::SizeMismatch {
                at: Location::field("mission.problem"),
                expected: n,
                got: problem.fleet().len(),
            });
        }
        let mut active = <L::Vehicles<Option<[T; CONTROL_CAP]>> as List<_>>::EMPTY;
        for &v in self.vehicles.as_slice() {
            active.push(limits.get(v).copied().flatten(), "vehicles")?;
        }
        check_limits(problem, active.as_slice())?;
        self.warm_start(problem.steps())?;
        let outcome = search.run(evaluator, &self.plan, active.as_slice(), settings, budget, observer)?;
        self.plan.copy_from(search.best());
        Ok(outcome)
    }

    /// Makes the plan the warm start at the present step: shifted by the executed steps and
    /// reshaped to `steps` steps.
    fn warm_start(&mut self, steps: usize) -> Result<()> {
        let executed = self.step.saturating_sub(self.plan_start);
        self.plan.shift(executed, Tail::RepeatLast);
        self.plan.resize_steps(steps, Tail::RepeatLast)?;
        self.plan_start = self.step;
        Ok(())
    }

    /// What measures at mission step `at` (`>= 1`) with the vehicles at `states` (one state per
    /// vehicle of `base`): the vehicles still flying whose sensor's schedule is on, in the
    /// scenario's order, then the fixed sensors whose schedule is on, in the problem's order (the
    /// sweep's order, see [`crate::filter`]). At most `N` sources.
    ///
    /// # Errors
    ///
    /// [`Error::SizeMismatch`] at `mission.states`; [`Error::Capacity`] if more than `N` sensors
    /// measure.
    pub fn sources<const N: usize>(
        &self,
        base: &ProblemIn<'_, T, Fleet<T, L>>,
        at: usize,
        states: &[State<T>],
    ) -> Result<Vec<Source<T>, N>> {
        let mut out = Vec::new();
        self.sources_into(base, at, states, &mut out)?;
        Ok(out)
    }

    /// [`Self::sources`] into a list the caller lends (cleared first), of any storage.
    ///
    /// # Errors
    ///
    /// As [`Self::sources`], the capacity error being the list's.
    pub fn sources_into<S: List<Source<T>>>(
        &self,
        base: &ProblemIn<'_, T, Fleet<T, L>>,
        at: usize,
        states: &[State<T>],
        out: &mut S,
    ) -> Result<()> {
        self.check_states(base, states)?;
        out.clear();
        for &v in self.vehicles.as_slice() {
            if let (Some(vehicle), Some(q)) = (base.fleet().get(v), states.get(v))
                && vehicle.schedule.active(at)
            {
                let source = Source::Carried { sensor: vehicle.sensor, position: vehicle.dynamics.position(q) };
                out.push(source, "measurement sources")?;
            }
        }
        for (k, sensor) in base.fixed_sensors().iter().enumerate() {
            if sensor.schedule.active(at) {
                out.push(Source::Fixed(k), "measurement sources")?;
            }
        }
        Ok(())
    }

    /// Row of the scenario's vehicle `vehicle` in the plan.
    fn row(&self, vehicle: usize) -> Option<usize> {
        self.vehicles.as_slice().iter().position(|v| *v == vehicle)
    }

    /// Checks that there is one state per vehicle of `base`.
    fn check_states(&self, base: &ProblemIn<'_, T, Fleet<T, L>>, states: &[State<T>]) -> Result<()> {
        let n = base.fleet().len();
        if states.len() == n {
            Ok(())
        } else {
            Err(Error::SizeMismatch { at: Location::field("mission.states"), expected: n, got: states.len() })
        }
    }

    /// The same error, naming the scenario's vehicle instead of the problem's row.
    fn in_scenario(&self, e: Error) -> Error {
        let row = match e {
            Error::NonFinite { at, .. }
            | Error::NotPositive { at, .. }
            | Error::Negative { at, .. }
            | Error::SizeMismatch { at, .. }
            | Error::Invalid { at, .. } => at.vehicle,
            _ => None,
        };
        match row.and_then(|r| self.vehicles.as_slice().get(r)) {
            Some(v) => e.in_vehicle(*v),
            None => e,
        }
    }
}

impl<T: Real, L: Layout> Default for MissionIn<T, L> {
    fn default() -> Self {
        Self::new()
    }
}

/// `schedule` as seen from a problem whose step `k` is mission step `s + k`.
pub fn shifted(schedule: &Schedule, s: usize) -> Schedule {
    match schedule {
        Schedule::Every { period, offset } => {
            let p = usize::from(*period).max(1);
            let phase = (usize::from(*offset) % p + p - s % p) % p;
            Schedule::Every { period: *period, offset: u16::try_from(phase).unwrap_or(0) }
        }
        Schedule::Steps(list) => {
            let mut out = Vec::new();
            for step in list {
                if let Some(k) = usize::from(*step).checked_sub(s).filter(|k| *k >= 1) {
                    // A subset of a list that fitted, and every k < step fits in a u16.
                    let _ = out.push(u16::try_from(k).unwrap_or(*step));
                }
            }
            Schedule::Steps(out)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::controls::Controls;
    use crate::optimize::{Silent, Unlimited};
    use crate::plan::Planner;
    use crate::preset::{Prior, arc_controls, paper};

    #[test]
    fn horizons_follow_the_rules() {
        let rolling = MissionSettings { steps: 25, replan_every: 5, verification: Verification::Rolling };
        assert_eq!(rolling.horizon(10, 14, 0), Ok((10, 14)));
        assert_eq!(rolling.horizon(10, 14, 20), Ok((5, 9)));
        assert!(rolling.horizon(10, 14, 25).is_err());
        let fixed = MissionSettings { verification: Verification::Fixed, ..rolling };
        assert_eq!(fixed.horizon(10, 14, 0), Ok((10, 14)));
        assert_eq!(fixed.horizon(10, 14, 8), Ok((6, 6)));
        assert_eq!(fixed.horizon(10, 14, 13), Ok((1, 1)));
        assert!(fixed.horizon(10, 14, 14).is_err());
        assert!(MissionSettings { replan_every: 0, ..rolling }.validate().is_err());
    }

    #[test]
    fn shifted_schedules_keep_the_mission_steps() {
        let every = Schedule::Every { period: 3, offset: 1 };
        for s in 0..7 {
            let sh = shifted(&every, s);
            for k in 1..12 {
                assert_eq!(sh.active(k), every.active(s + k), "s = {s}, k = {k}");
            }
        }
        let list = Schedule::Steps(Vec::from_slice(&[2, 5, 9]).unwrap());
        let sh = shifted(&list, 5);
        assert_eq!(sh, Schedule::Steps(Vec::from_slice(&[4]).unwrap()));
    }

    #[test]
    fn memory_follows_the_documented_formula() {
        let words = core::mem::size_of::<usize>();
        let c = core::mem::size_of::<Controls<f32, 2, 300>>();
        assert_eq!(core::mem::size_of::<Mission<f32, 2, 300>>(), c + (2 + 6) * words);
    }

    #[test]
    fn loop_keeps_track_of_plan_steps_and_vehicles() {
        let base = paper::<f64, 3>(Prior::Uniform, 0.1, 21, 8).unwrap();
        let mut initial = Controls::<f64, 3, 8>::empty();
        arc_controls(8, &mut initial).unwrap();
        let mut mission = Mission::<f64, 3, 8>::new();
        let settings = MissionSettings { steps: 12, replan_every: 3, verification: Verification::Rolling };
        assert!(mission.start(&base, MissionSettings { steps: 0, ..settings }, &initial).is_err());
        mission.start(&base, settings, &initial).unwrap();
        assert_eq!(mission.vehicles(), &[0, 1]);
        let (mut e, mut p) = ([0.0; 441], [0.0; 441]);
        let filter = Filter::prior(&base, &mut e, &mut p).unwrap();
        let states = [State::zeros(); 2];
        let problem = mission.problem(&base, &filter, &states).unwrap();
        let mut planner = Planner::<f64, 3, 8, 1, 4>::new();
        let mut limited = || false;
        let settings_opt = Settings::<f64>::default();
        let _ = Unlimited;
        let out: Outcome<f64, 8> =
            mission.replan(&mut planner, &problem, &[], &settings_opt, &mut limited, &mut Silent).unwrap();
        assert!(out.cost.total <= out.initial.total);
        assert_eq!(mission.window(), 0..3);
        assert!(!mission.replan_due());
        assert!(mission.advance(9).is_err());
        mission.advance(3).unwrap();
        assert!(mission.replan_due());
        assert_eq!(mission.control(1, 3), Some(mission.plan().get(1, 3).unwrap()));
        assert!(mission.lose(2).is_err());
        mission.lose(0).unwrap();
        assert_eq!(mission.vehicles(), &[1]);
        assert_eq!(mission.control(0, 3), None);
        let sources: Vec<Source<f64>, 4> = mission.sources(&base, 4, &states).unwrap();
        assert_eq!(sources.len(), 1);
        assert!(mission.sources::<4>(&base, 4, &states[..1]).is_err());
        let problem = mission.problem(&base, &filter, &states).unwrap();
        assert_eq!((problem.fleet().len(), problem.steps(), problem.forecast()), (1, 8, 8));
        mission.lose(1).unwrap();
        assert!(mission.problem(&base, &filter, &states).is_err());
    }
}

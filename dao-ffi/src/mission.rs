//! The live mission behind the `dao_mission_*` functions, in safe Rust on slices: a
//! receding-horizon mission of the loaded scenario ([`dao_core::mission`]) and its field filter
//! ([`dao_core::filter`]), driven by a ground station or companion computer with real data.
//!
//! The loop a caller runs, one mission step at a time:
//!
//! 1. when [`DaoMissionState::replan_due`] (at the start, then every `replan_every` steps),
//!    replan with a deadline ([`Context::mission_replan`]): the planner improves the shifted
//!    previous plan from the filter's variance and the vehicles' present states;
//! 2. read the control every vehicle flies next ([`Context::mission_controls`]) and, for an
//!    autopilot, the positions the rest of the plan passes ([`Context::mission_waypoints`]);
//! 3. after the step, hand over what happened ([`Context::mission_assimilate`]): where the
//!    vehicles actually are (fixes; a vehicle without one is where its control took it) and
//!    what the sensors measured (one value per cell, with the scenario's noise model); the
//!    filter predicts and assimilates, and the mission advances one step.
//!
//! The filter's two per-cell arrays (estimate, variance) are the caller's, lent at
//! [`Context::mission_start`] for the mission's life; the caller copies them out with
//! [`Context::mission_map`]. Everything else lives in the context: the mission's plan (one
//! controls array) and the vehicles' states.
//!
//! Vehicles are numbered as in the scenario throughout; a lost vehicle ([`Context::mission_lose`])
//! keeps its index, and its entries in the output arrays are NaN.

use core::mem::MaybeUninit;

use dao_core::Error;
use dao_core::filter::{Filter, Measurement, Source};
use dao_core::mission::{MissionSettings, Verification};
use dao_core::optimize::{Budget, Silent};
use dao_core::plan::{Outcome, WorkspaceEvaluator};
use heapless::Vec;

use crate::capacity::{
    DAO_CONTROL_COMPONENTS, DAO_MAX_FIXED_SENSORS, DAO_MAX_VEHICLES, DAO_WAYPOINT_COMPONENTS, HISTORY,
};
use crate::context::{Context, DaoPlanOptions, DaoResult};
use crate::message::Message;
use crate::status::DaoStatus;

/// [`DaoReading::kind`] of a reading from a vehicle's sensor, taken where the vehicle is after
/// the step.
pub const DAO_SENSOR_VEHICLE: u32 = 0;
/// [`DaoReading::kind`] of a reading from one of the scenario's fixed sensors.
pub const DAO_SENSOR_FIXED: u32 = 1;

/// Most readings one step may assimilate: one per vehicle and one per fixed sensor.
pub const DAO_MAX_READINGS: usize = DAO_MAX_VEHICLES + DAO_MAX_FIXED_SENSORS;

/// How a mission runs (`DaoMissionOptions` in C).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct DaoMissionOptions {
    /// Mission length `T` in steps (`>= 1`).
    pub steps: u32,
    /// Steps flown from each plan before the next replan is due (`>= 1`).
    pub replan_every: u32,
    /// When each plan's forecast is verified: 0 a rolling window (the scenario's lead `F - K`
    /// past each plan's end, `dao-host mission`'s default), 1 the scenario's fixed step `F`.
    pub verification: u32,
}

/// Where a mission stands (`DaoMissionState` in C).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct DaoMissionState {
    /// Steps executed so far, `s`.
    pub step: u32,
    /// Mission length `T`.
    pub steps: u32,
    /// The step the present plan was made at.
    pub plan_start: u32,
    /// Steps of the present plan; the plan covers mission steps `plan_start .. plan_start +
    /// plan_steps`.
    pub plan_steps: u32,
    /// Vehicles still flying.
    pub vehicles_flying: u32,
    /// Whether a replan is due before the next step: at the start (the plan is then the
    /// scenario's initial controls) and every `replan_every` steps after the last replan.
    pub replan_due: bool,
    /// Whether all `T` steps were executed.
    pub over: bool,
}

/// Where a vehicle actually is after a step (`DaoFix` in C), length units: it replaces the
/// position the vehicle's control took it to (its other state components, a velocity say, are
/// kept).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DaoFix {
    /// The scenario's vehicle index.
    pub vehicle: u32,
    /// Position `x`.
    pub x: f32,
    /// Position `y`.
    pub y: f32,
}

/// One sensor's measurement of every cell after a step (`DaoReading` in C).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DaoReading {
    /// [`DAO_SENSOR_VEHICLE`] or [`DAO_SENSOR_FIXED`].
    pub kind: u32,
    /// The vehicle's index in the scenario, or the fixed sensor's.
    pub index: u32,
    /// The measured values, one per cell (field units), in the grid's cell order.
    pub values: *const f32,
    /// Entries of `values` (the grid's cells).
    pub len: usize,
}

/// A reading after [`crate::raw`] checked its pointer: which sensor, and its values.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Reading<'a> {
    /// [`DaoReading::kind`].
    pub kind: u32,
    /// [`DaoReading::index`].
    pub index: u32,
    /// The values.
    pub values: &'a [f32],
}

/// Which per-cell map [`Context::mission_map`] copies.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Map {
    /// The filter's estimate (field units).
    Estimate,
    /// The filter's variance (field units²).
    Variance,
}

/// A position is accepted within this many grid extents beyond the first and last cell (a
/// vehicle may fly outside the grid, not across the world).
const REACH: f32 = 1.0;

impl Context {
    /// The mission's filter, or the error that no mission runs.
    fn running(&mut self, function: &str) -> Result<(), DaoStatus> {
        self.shape(function)?;
        if self.filter.is_none() {
            self.error.set(format_args!("{function}: no mission runs (dao_mission_start)"));
            return Err(DaoStatus::NoMission);
        }
        Ok(())
    }

    /// Ends the mission (the estimate and variance arrays are no longer borrowed).
    pub(crate) fn mission_end(&mut self) {
        self.filter = None;
    }

    /// Checks, before [`Self::mission_start`] touches the caller's arrays, that a scenario is
    /// loaded and that `cells` is its grid's number of cells.
    pub(crate) fn mission_cells(&mut self, cells: usize) -> Result<(), DaoStatus> {
        const F: &str = "dao_mission_start";
        self.shape(F)?;
        let want = self.loaded.problem.grid().cells();
        if cells != want {
            self.error.set(format_args!("{F}: cells: must be the grid's {want} cells, got {cells}"));
            return Err(DaoStatus::ArrayTooShort);
        }
        Ok(())
    }

    /// Starts a mission of the loaded scenario at step 0: the whole fleet at its initial
    /// states, the scenario's initial controls as the first plan, the filter at the prior in
    /// the lent arrays (`estimate` and `variance`, one entry per cell each), which stay borrowed
    /// until [`Self::mission_end`], the next start, load or initialisation. A running mission is
    /// ended first; on an error none runs.
    pub(crate) fn mission_start(
        &mut self,
        options: DaoMissionOptions,
        estimate: &'static mut [f32],
        variance: &'static mut [f32],
    ) -> Result<(), DaoStatus> {
        const F: &str = "dao_mission_start";
        self.shape(F)?;
        self.mission_end();
        self.result = None;
        let verification = match options.verification {
            0 => Verification::Rolling,
            1 => Verification::Fixed,
            v => {
                self.error.set(format_args!("{F}: options.verification: must be 0 (rolling) or 1 (fixed), got {v}"));
                return Err(DaoStatus::Invalid);
            }
        };
        let settings = MissionSettings {
            steps: options.steps as usize,
            replan_every: options.replan_every as usize,
            verification,
        };
        let base = &self.loaded.problem;
        let started = Filter::prior(base, estimate, variance)
            .and_then(|filter| self.mission.start(base, settings, &self.initial).map(|()| filter));
        match started {
            Ok(filter) => {
                for (q, v) in self.states.iter_mut().zip(base.fleet()) {
                    *q = v.initial;
                }
                self.filter = Some(filter);
                self.replanned = false;
                Ok(())
            }
            Err(e) => Err(self.fail(F, &e)),
        }
    }

    /// Where the mission stands.
    pub(crate) fn mission_state(&mut self) -> Result<DaoMissionState, DaoStatus> {
        self.running("dao_mission_state")?;
        let m = &self.mission;
        let settings = m.settings();
        let count = |n: usize| u32::try_from(n).unwrap_or(u32::MAX);
        Ok(DaoMissionState {
            step: count(m.step()),
            steps: count(settings.steps),
            plan_start: count(m.plan_start()),
            plan_steps: count(m.plan().steps()),
            vehicles_flying: count(m.vehicles().len()),
            replan_due: m.replan_due() || (!self.replanned && !m.is_over()),
            over: m.is_over(),
        })
    }

    /// Replans at the present step with the scenario's optimiser settings and `options` (as
    /// [`Self::plan`]); the plan becomes the mission's, starting now. The context's plan of
    /// `dao_plan` is discarded (the planner's storage is shared).
    pub(crate) fn mission_replan(
        &mut self,
        options: DaoPlanOptions,
        budget: &mut dyn Budget,
    ) -> Result<DaoResult, DaoStatus> {
        const F: &str = "dao_mission_replan";
        self.running(F)?;
        self.result = None;
        let mut settings = self.loaded.optimizer.settings::<f32>();
        if options.max_iterations > 0 {
            settings.stopping.max_iterations = options.max_iterations as usize;
        }
        if options.lbfgs_pairs > 0 {
            settings.pairs = Some(options.lbfgs_pairs as usize);
        }
        let Some(filter) = self.filter.as_ref() else { return Err(DaoStatus::NoMission) };
        let base = &self.loaded.problem;
        let n = base.fleet().len();
        let run: dao_core::Result<Outcome<f32, HISTORY>> =
            self.mission.problem(base, filter, self.states.get(..n).unwrap_or(&[])).and_then(|problem| {
                let mut evaluator = WorkspaceEvaluator { problem: &problem, workspace: &mut self.workspace };
                self.mission.replan_by(
                    &mut self.search,
                    &mut evaluator,
                    &problem,
                    &self.loaded.limits,
                    &settings,
                    budget,
                    &mut Silent,
                )
            });
        self.replanned = true;
        match run {
            Ok(outcome) => Ok(DaoResult::of(&outcome)),
            Err(e) => Err(self.fail(F, &e)),
        }
    }

    /// Writes the control every vehicle of the scenario flies at the present step into `out`
    /// (`vehicles x DAO_CONTROL_COMPONENTS` floats; NaN for a lost vehicle, zeros in the
    /// components its model does not use).
    pub(crate) fn mission_controls(&mut self, out: &mut [MaybeUninit<f32>]) -> Result<(), DaoStatus> {
        const F: &str = "dao_mission_controls";
        self.running(F)?;
        let (vehicles, _) = self.shape(F)?;
        let need = vehicles * DAO_CONTROL_COMPONENTS;
        if out.len() < need {
            return Err(self.too_short(F, "out", need, out.len(), "vehicles x DAO_CONTROL_COMPONENTS"));
        }
        let at = self.mission.step();
        self.planned(F, at)?;
        for (v, dst) in out.chunks_exact_mut(DAO_CONTROL_COMPONENTS).take(vehicles).enumerate() {
            let u = self.mission.control(v, at);
            for (c, d) in dst.iter_mut().enumerate() {
                d.write(u.and_then(|u| u.get(c).copied()).unwrap_or(f32::NAN));
            }
        }
        Ok(())
    }

    /// Checks that the plan has a control at mission step `at` (it has unless the mission is
    /// over or has outrun its plan).
    fn planned(&mut self, function: &str, at: usize) -> Result<(), DaoStatus> {
        let m = &self.mission;
        if m.is_over() {
            self.error.set(format_args!("{function}: the mission is over (step {at} of {})", m.settings().steps));
            return Err(DaoStatus::Invalid);
        }
        if at >= m.plan_start() + m.plan().steps() {
            self.error.set(format_args!("{function}: the plan ends before step {at} (dao_mission_replan)"));
            return Err(DaoStatus::NoPlan);
        }
        Ok(())
    }

    /// Writes the positions the rest of the plan passes into `out`: for every vehicle of the
    /// scenario, `points` = `plan_start + plan_steps - step + 1` positions `(x, y)` (its present
    /// one, then one after each remaining control), laid out `[vehicle][point][component]`
    /// (`vehicles x points x DAO_WAYPOINT_COMPONENTS` floats; NaN for a lost vehicle). Returns
    /// `points`.
    pub(crate) fn mission_waypoints(&mut self, out: &mut [MaybeUninit<f32>]) -> Result<usize, DaoStatus> {
        const F: &str = "dao_mission_waypoints";
        self.running(F)?;
        let (vehicles, _) = self.shape(F)?;
        let (at, plan_end) = (self.mission.step(), self.mission.plan_start() + self.mission.plan().steps());
        let points = plan_end.saturating_sub(at) + 1;
        let need = vehicles * points * DAO_WAYPOINT_COMPONENTS;
        if out.len() < need {
            let layout = "vehicles x (plan_start + plan_steps - step + 1) x DAO_WAYPOINT_COMPONENTS";
            return Err(self.too_short(F, "out", need, out.len(), layout));
        }
        let m = &self.mission;
        let fleet = self.loaded.problem.fleet();
        for (v, (dst, (vehicle, start))) in
            out.chunks_exact_mut(points * DAO_WAYPOINT_COMPONENTS).zip(fleet.iter().zip(&self.states)).enumerate()
        {
            let flying = m.vehicles().contains(&v);
            let mut q = *start;
            for (k, point) in dst.chunks_exact_mut(DAO_WAYPOINT_COMPONENTS).enumerate() {
                if k > 0
                    && let Some(u) = m.control(v, at + k - 1)
                {
                    q = vehicle.dynamics.step(&q, &u);
                }
                let p = vehicle.dynamics.position(&q);
                for (d, x) in point.iter_mut().zip(p) {
                    d.write(if flying { x } else { f32::NAN });
                }
            }
        }
        Ok(points)
    }

    /// Copies the filter's estimate or variance into `out` (one entry per cell).
    pub(crate) fn mission_map(&mut self, map: Map, out: &mut [MaybeUninit<f32>]) -> Result<(), DaoStatus> {
        let function = match map {
            Map::Estimate => "dao_mission_estimate",
            Map::Variance => "dao_mission_variance",
        };
        self.running(function)?;
        let Some(filter) = self.filter.as_ref() else { return Err(DaoStatus::NoMission) };
        let src = match map {
            Map::Estimate => filter.estimate(),
            Map::Variance => filter.variance(),
        };
        let cells = src.len();
        if out.len() < cells {
            return Err(self.too_short(function, "out", cells, out.len(), "one entry per cell"));
        }
        for (d, s) in out.iter_mut().zip(src) {
            d.write(*s);
        }
        Ok(())
    }

    /// The filter's weighted variance `sum_j t_j p_j` (the scenario's target weights `t`).
    pub(crate) fn mission_weighted_variance(&mut self) -> Result<f32, DaoStatus> {
        const F: &str = "dao_mission_weighted_variance";
        self.running(F)?;
        let Some(filter) = self.filter.as_ref() else { return Err(DaoStatus::NoMission) };
        match filter.weighted_variance(&self.loaded.problem) {
            Ok(w) => Ok(w),
            Err(e) => Err(self.fail(F, &e)),
        }
    }

    /// Records that the scenario's vehicle `vehicle` is lost: it leaves the plan and every later
    /// problem.
    pub(crate) fn mission_lose(&mut self, vehicle: u32) -> Result<(), DaoStatus> {
        const F: &str = "dao_mission_lose";
        self.running(F)?;
        match self.mission.lose(vehicle as usize) {
            Ok(()) => Ok(()),
            Err(e) => Err(self.fail(F, &e)),
        }
    }

    /// Executes the present step `s` (`time` must be `s + 1`, the step the data are of): every
    /// flying vehicle flies its planned control, a vehicle with
    /// a fix is then placed at it, the filter predicts and assimilates `readings` (in
    /// ascending order of sensor: the vehicles by index, then the fixed sensors), and the
    /// mission advances one step. Everything is checked before anything changes; an error
    /// names the argument and its field (`fixes[1].vehicle`, `readings[0].values[17]`).
    pub(crate) fn mission_assimilate(
        &mut self,
        time: u32,
        fixes: &[DaoFix],
        readings: &[Reading<'_>],
    ) -> Result<(), DaoStatus> {
        const F: &str = "dao_mission_assimilate";
        self.running(F)?;
        let at = self.mission.step();
        self.planned(F, at)?;
        if time as usize != at + 1 {
            self.error.set(format_args!("{F}: at: must be the step after the present one, {}, got {time}", at + 1));
            return Err(DaoStatus::Invalid);
        }
        let base = &self.loaded.problem;
        let (lo, hi) = reach(base.grid());
        let flying = self.mission.vehicles();
        let mut moved = self.states;
        for (v, (q, vehicle)) in moved.iter_mut().zip(base.fleet()).enumerate() {
            if let Some(u) = self.mission.control(v, at) {
                *q = vehicle.dynamics.step(q, &u);
            }
        }
        for (i, fix) in fixes.iter().enumerate() {
            let v = fix.vehicle as usize;
            let bad = if !flying.contains(&v) {
                Some(("vehicle", "is not a flying vehicle of the scenario"))
            } else if fixes.iter().take(i).any(|f| f.vehicle == fix.vehicle) {
                Some(("vehicle", "has a second fix in this step"))
            } else if !(fix.x.is_finite() && (lo[0]..=hi[0]).contains(&fix.x)) {
                Some(("x", "must be finite and within one grid extent of the grid"))
            } else if !(fix.y.is_finite() && (lo[1]..=hi[1]).contains(&fix.y)) {
                Some(("y", "must be finite and within one grid extent of the grid"))
            } else {
                None
            };
            if let Some((field, rule)) = bad {
                let value = [f64::from(fix.vehicle), f64::from(fix.x), f64::from(fix.y)];
                let got = match field {
                    "vehicle" => value[0],
                    "x" => value[1],
                    _ => value[2],
                };
                self.error.set(format_args!("{F}: fixes[{i}].{field}: {rule}, got {got}"));
                return Err(DaoStatus::Invalid);
            }
            if let (Some(q), Some(vehicle)) = (moved.get_mut(v), base.fleet().get(v)) {
                let d = vehicle.dynamics.position(q);
                *q = *q - vehicle.dynamics.position_to_state(d) + vehicle.dynamics.position_to_state([fix.x, fix.y]);
            }
        }
        let cells = base.grid().cells();
        let mut measurements: Vec<Measurement<'_, f32>, DAO_MAX_READINGS> = Vec::new();
        for (i, r) in readings.iter().enumerate() {
            let source = match r.kind {
                DAO_SENSOR_VEHICLE if flying.contains(&(r.index as usize)) => {
                    let v = r.index as usize;
                    match (base.fleet().get(v), moved.get(v)) {
                        (Some(vehicle), Some(q)) => {
                            Source::Carried { sensor: vehicle.sensor, position: vehicle.dynamics.position(q) }
                        }
                        _ => return Err(reading_error(&mut self.error, i, "index", "is not a flying vehicle")),
                    }
                }
                DAO_SENSOR_VEHICLE => {
                    return Err(reading_error(&mut self.error, i, "index", "is not a flying vehicle"));
                }
                DAO_SENSOR_FIXED if (r.index as usize) < base.fixed_sensors().len() => Source::Fixed(r.index as usize),
                DAO_SENSOR_FIXED => {
                    return Err(reading_error(&mut self.error, i, "index", "is not a fixed sensor of the scenario"));
                }
                _ => {
                    return Err(reading_error(
                        &mut self.error,
                        i,
                        "kind",
                        "must be DAO_SENSOR_VEHICLE or DAO_SENSOR_FIXED",
                    ));
                }
            };
            if let Some(prev) = i.checked_sub(1).and_then(|p| readings.get(p))
                && (prev.kind, prev.index) >= (r.kind, r.index)
            {
                return Err(reading_error(
                    &mut self.error,
                    i,
                    "index",
                    "is not after the previous reading's sensor (ascending)",
                ));
            }
            if r.values.len() != cells {
                self.error.set(format_args!(
                    "{F}: readings[{i}].len: must be the grid's {cells} cells, got {}",
                    r.values.len()
                ));
                return Err(DaoStatus::Invalid);
            }
            if let Some((j, y)) = r.values.iter().enumerate().find(|(_, y)| !y.is_finite()) {
                self.error.set(format_args!("{F}: readings[{i}].values[{j}]: must be finite, got {y}"));
                return Err(DaoStatus::Invalid);
            }
            if measurements.push(Measurement { source, values: r.values }).is_err() {
                let full = Error::Capacity { what: "readings", got: readings.len(), max: DAO_MAX_READINGS };
                self.error.set(format_args!("{F}: {full}"));
                return Err(DaoStatus::of(&full));
            }
        }
        let Some(filter) = self.filter.as_mut() else { return Err(DaoStatus::NoMission) };
        let step = filter.predict(base).and_then(|()| filter.assimilate(base, &measurements));
        if let Err(e) = step.and_then(|()| self.mission.advance(1)) {
            return Err(self.fail(F, &e));
        }
        self.states = moved;
        Ok(())
    }
}

/// Records the error about field `field` of `readings[i]` in `error`.
fn reading_error(error: &mut Message, i: usize, field: &str, rule: &str) -> DaoStatus {
    error.set(format_args!("dao_mission_assimilate: readings[{i}].{field}: {rule}"));
    DaoStatus::Invalid
}

/// The box a position must lie in: the grid's cell centres widened by [`REACH`] extents on
/// every side (length units).
fn reach(grid: &dao_core::grid::Grid<f32>) -> ([f32; 2], [f32; 2]) {
    let axis = |a: f32, b: f32| {
        let (lo, hi) = (a.min(b), a.max(b));
        let extent = (hi - lo).max(1.0);
        (lo - REACH * extent, hi + REACH * extent)
    };
    let ([fx, fy], [lx, ly]) = (grid.position(0), grid.position(grid.cells().saturating_sub(1)));
    let ((x0, x1), (y0, y1)) = (axis(fx, lx), axis(fy, ly));
    ([x0, y0], [x1, y1])
}

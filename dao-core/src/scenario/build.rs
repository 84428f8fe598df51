//! Validation of a decoded scenario and assembly of what a planner needs: the [`Problem`], the
//! initial [`Controls`], the actuator limits and the optimiser settings.

use heapless::Vec;

use super::{
    CellSpec, DynamicsSpec, FieldSpec, FixedSensorSpec, Floats, GridSpec, HorizonSpec, Loaded, MethodSpec,
    OptimizerSpec, RunningSpec, Scenario, ScheduleSpec, SensorSpec, TerminalSpec, VehicleSpec,
};
use crate::Real;
use crate::controls::Controls;
use crate::cost::{MAX_RUNNING, MAX_TERMINAL, Penalties, Running, Terminal};
use crate::error::{Error, Location, Result, finite, fits, positive};
use crate::field::Growth;
use crate::field::{Bump, CellValue, Field, MAX_BUMPS};
use crate::grid::Grid;
use crate::optimize::{Method, Settings};
use crate::problem::MAX_FIXED;
use crate::problem::Problem;
use crate::sensor::{FixedSensor, Schedule, Sensor};
use crate::vehicle::{CONTROL_CAP, Control, ControlWeight, Dynamics, Linear, STATE_CAP, State, Unicycle, Vehicle};

impl<'a, const NW: usize> Scenario<Floats<'a>, NW> {
    /// Validates the scenario and builds what [`load`](super::load) returns, from a scenario
    /// already decoded as a whole (a host's path; a device's [`load`](super::load) streams the
    /// bytes through the same checks, in the same order, without the whole scenario on its
    /// stack).
    pub fn build<T: Real, const NV: usize, const NC: usize, const NK: usize>(
        &self,
        controls: &mut Controls<T, NV, NK>,
    ) -> Result<Loaded<'a, T, NV, NC>> {
        let mut assembly = Assembly::<T, NV, NC>::start(&self.grid, &self.field, self.horizon, self.vehicles.len())?;
        assembly.begin_controls(controls)?;
        for spec in &self.vehicles {
            assembly.vehicle(spec, controls)?;
        }
        assembly.finish(&self.field, &self.fixed_sensors, &self.optimizer)
    }

    /// Validates and builds the problem alone.
    pub fn problem<T: Real, const NV: usize, const NC: usize>(&self) -> Result<Problem<'a, T, NV, NC>> {
        let mut assembly = Assembly::<T, NV, NC>::start(&self.grid, &self.field, self.horizon, self.vehicles.len())?;
        for spec in &self.vehicles {
            assembly.fleet_push(spec)?;
        }
        assembly.problem(&self.field, &self.fixed_sensors)
    }
}

/// A problem being assembled one wire piece at a time, in the wire's order: grid and field, then
/// each vehicle (with its initial controls and limits), then the fixed sensors, the growth and
/// the optimiser settings. [`Scenario::build`] feeds it a decoded scenario; the streaming
/// [`load`](super::load) feeds it each piece as it is decoded, so both check the same rules in
/// the same order.
pub(super) struct Assembly<'a, T: Real, const NV: usize, const NC: usize> {
    grid: Grid<T, NC>,
    field: Field<'a, T>,
    horizon: HorizonSpec,
    vehicles: usize,
    fleet: Vec<Vehicle<T>, NV>,
    limits: Vec<Option<[T; CONTROL_CAP]>, NV>,
}

impl<'a, T: Real, const NV: usize, const NC: usize> Assembly<'a, T, NV, NC> {
    /// Checks the grid, the field's four quantities, the horizon's rules, and that `vehicles`
    /// fit `NV`.
    pub(super) fn start(
        g: &GridSpec,
        f: &FieldSpec<Floats<'a>>,
        horizon: HorizonSpec,
        vehicles: usize,
    ) -> Result<Self> {
        for (name, v) in [("grid.origin", g.origin), ("grid.spacing", g.spacing)] {
            for (i, x) in v.iter().enumerate() {
                finite(Location::field(name).at(i), *x)?;
            }
        }
        let grid = Grid::new(g.nx as usize, g.ny as usize, g.origin.map(T::of_f64), g.spacing.map(T::of_f64))?;
        let field = Field {
            a: f.a.cells("field.a")?,
            w: f.w.cells("field.w")?,
            p0: f.p0.cells("field.p0")?,
            t: f.t.cells("field.t")?,
        };
        Problem::<T, NV, NC>::check_horizon(horizon.steps as usize, horizon.forecast as usize)?;
        fits("vehicles", vehicles, NV)?;
        Ok(Self { grid, field, horizon, vehicles, fleet: Vec::new(), limits: Vec::new() })
    }

    /// Shapes `controls` for the fleet and the horizon (all zero until the vehicles fill them).
    pub(super) fn begin_controls<const NK: usize>(&self, controls: &mut Controls<T, NV, NK>) -> Result<()> {
        controls.reset(self.vehicles, self.horizon.steps as usize)
    }

    /// Validates the next vehicle and adds it to the fleet; returns it.
    fn fleet_push(&mut self, spec: &VehicleSpec<Floats<'a>>) -> Result<&Vehicle<T>> {
        let i = self.fleet.len();
        let vehicle = spec.vehicle::<T>(i)?;
        self.fleet.push(vehicle).map_err(|_| Error::Capacity { what: "vehicles", got: self.vehicles, max: NV })?;
        self.fleet.last().ok_or(Error::Capacity { what: "vehicles", got: self.vehicles, max: NV })
    }

    /// Validates the next vehicle, writes its initial controls into `controls` and records its
    /// actuator limits.
    pub(super) fn vehicle<const NK: usize>(
        &mut self,
        spec: &VehicleSpec<Floats<'a>>,
        controls: &mut Controls<T, NV, NK>,
    ) -> Result<()> {
        let i = self.fleet.len();
        let steps = self.horizon.steps as usize;
        let nu = self.fleet_push(spec)?.dynamics.control_dim();
        let at = Location::vehicle(i, "controls");
        if !spec.controls.is_empty() {
            if spec.controls.len() != steps * nu {
                return Err(Error::SizeMismatch { at, expected: steps * nu, got: spec.controls.len() });
            }
            for k in 0..steps {
                let mut u = Control::zeros();
                for c in 0..nu {
                    u[c] = T::of_f64(finite(at.at(k * nu + c), spec.controls.get(k * nu + c))?);
                }
                controls.set(i, k, u);
            }
        }
        let limit = match &spec.control_limits {
            None => None,
            Some(l) => {
                let at = Location::vehicle(i, "control_limits");
                if l.len() != nu {
                    return Err(Error::SizeMismatch { at, expected: nu, got: l.len() });
                }
                let mut out = [T::ZERO; CONTROL_CAP];
                for (c, v) in l.iter().enumerate() {
                    out[c] = T::of_f64(positive(at.at(c), *v)?);
                }
                for k in 0..steps {
                    let u = controls.get(i, k);
                    for c in 0..nu {
                        if u[c].abs() > out[c] {
                            return Err(Error::Invalid { at: at.at(c), rule: "initial controls exceed the limit" });
                        }
                    }
                }
                Some(out)
            }
        };
        self.limits.push(limit).map_err(|_| Error::Capacity { what: "vehicles", got: self.vehicles, max: NV })
    }

    /// The problem: the horizon's rules, the fixed sensors and the growth model.
    fn problem(self, f: &FieldSpec<Floats<'a>>, fixed_sensors: &[FixedSensorSpec]) -> Result<Problem<'a, T, NV, NC>> {
        let h = self.horizon;
        let mut problem = Problem::new(self.grid, self.field, h.steps as usize, h.forecast as usize, self.fleet)?;
        if !fixed_sensors.is_empty() {
            let mut fixed = Vec::new();
            for (i, f) in fixed_sensors.iter().enumerate() {
                let at = |name| Location { vehicle: None, name, index: Some(i) };
                let sensor = FixedSensor {
                    position: [
                        T::of_f64(finite(at("fixed_sensors.position"), f.position[0])?),
                        T::of_f64(finite(at("fixed_sensors.position"), f.position[1])?),
                    ],
                    sensor: f.sensor.sensor(at("fixed_sensors"))?,
                    schedule: f.schedule.schedule(),
                };
                fixed.push(sensor).map_err(|_| Error::Capacity {
                    what: "fixed sensors",
                    got: fixed_sensors.len(),
                    max: MAX_FIXED,
                })?;
            }
            problem = problem.with_fixed_sensors(fixed)?;
        }
        if let Some(g) = &f.growth {
            let growth = Growth {
                gamma: T::of_f64(finite(Location::field("field.growth.gamma"), g.gamma)?),
                kappa: T::of_f64(positive(Location::field("field.growth.kappa"), g.kappa)?),
                estimate: g.estimate.cells("field.growth.estimate")?,
            };
            problem = problem.with_growth(growth)?;
        }
        Ok(problem)
    }

    /// What [`load`](super::load) returns: the problem, the limits and the validated settings.
    pub(super) fn finish(
        mut self,
        f: &FieldSpec<Floats<'a>>,
        fixed_sensors: &[FixedSensorSpec],
        optimizer: &OptimizerSpec,
    ) -> Result<Loaded<'a, T, NV, NC>> {
        if self.fleet.len() != self.vehicles {
            return Err(Error::SizeMismatch {
                at: Location::field("vehicles"),
                expected: self.vehicles,
                got: self.fleet.len(),
            });
        }
        let limits = core::mem::take(&mut self.limits);
        let problem = self.problem(f, fixed_sensors)?;
        let optimizer = optimizer.validated()?;
        Ok(Loaded { problem, limits, optimizer })
    }
}

impl<'a> CellSpec<Floats<'a>> {
    /// The core's per-cell value (checked later by [`Problem::new`]), with the bumps' numbers
    /// checked in `f64` first so that the error shows the value as sent.
    fn cells<T: Real>(&self, name: &'static str) -> Result<CellValue<'a, T>> {
        let at = Location::field(name);
        Ok(match self {
            CellSpec::Uniform(v) => CellValue::Uniform(T::of_f64(finite(at, *v)?)),
            CellSpec::Bumps { base, bumps } => {
                let mut out = Vec::new();
                for (i, b) in bumps.iter().enumerate() {
                    let at = at.at(i);
                    let bump = Bump {
                        amplitude: T::of_f64(finite(at, b.amplitude)?),
                        center: [T::of_f64(finite(at, b.center[0])?), T::of_f64(finite(at, b.center[1])?)],
                        width: T::of_f64(positive(at, b.width)?),
                    };
                    out.push(bump).map_err(|_| Error::Capacity { what: "bumps", got: bumps.len(), max: MAX_BUMPS })?;
                }
                CellValue::Bumps { base: T::of_f64(finite(at, *base)?), bumps: out }
            }
            CellSpec::Explicit(values) => CellValue::Encoded(values.bytes()),
        })
    }
}

impl<A> VehicleSpec<A> {
    /// The core's vehicle `i`, validated.
    fn vehicle<T: Real>(&self, i: usize) -> Result<Vehicle<T>> {
        let dynamics = match &self.dynamics {
            DynamicsSpec::PointMass { dt } => {
                Linear::point_mass_with_drag(T::of_f64(positive(Location::vehicle(i, "dynamics.dt"), *dt)?))
                    .map(Dynamics::Linear)
            }
            DynamicsSpec::Unicycle { dt } => {
                Ok(Dynamics::Unicycle(Unicycle { dt: T::of_f64(positive(Location::vehicle(i, "dynamics.dt"), *dt)?) }))
            }
            DynamicsSpec::Linear { state_dim, control_dim, f, g, position } => {
                let conv = |name: &'static str, v: &[f64], out: &mut [T]| -> Result<()> {
                    for (j, (o, x)) in out.iter_mut().zip(v).enumerate() {
                        *o = T::of_f64(finite(Location::vehicle(i, name).at(j), *x)?);
                    }
                    Ok(())
                };
                let (mut fb, mut gb) = ([T::ZERO; STATE_CAP * STATE_CAP], [T::ZERO; STATE_CAP * CONTROL_CAP]);
                conv("dynamics.f", f, &mut fb)?;
                conv("dynamics.g", g, &mut gb)?;
                let (nq, nu) = (*state_dim as usize, *control_dim as usize);
                let fl = f.len().min(fb.len());
                let gl = g.len().min(gb.len());
                Linear::new(&fb[..fl], &gb[..gl], nq, nu, [position[0] as usize, position[1] as usize])
                    .map(Dynamics::Linear)
            }
        }
        .map_err(|e| e.in_vehicle(i))?;
        let sensor = self.sensor.sensor(Location::vehicle(i, "sensor"))?;
        let (nq, nu) = (dynamics.state_dim(), dynamics.control_dim());
        let at = Location::vehicle(i, "initial");
        if self.initial.len() != nq {
            return Err(Error::SizeMismatch { at, expected: nq, got: self.initial.len() });
        }
        let mut initial = State::zeros();
        for (c, v) in self.initial.iter().enumerate() {
            initial[c] = T::of_f64(finite(at.at(c), *v)?);
        }
        let at = Location::vehicle(i, "control_weight");
        if self.control_weight.len() != nu * nu {
            return Err(Error::SizeMismatch { at, expected: nu * nu, got: self.control_weight.len() });
        }
        let mut control_weight = ControlWeight::zeros();
        for (c, v) in self.control_weight.iter().enumerate() {
            control_weight[(c / nu, c % nu)] = T::of_f64(finite(at.at(c), *v)?);
        }
        let mut penalties = Penalties::default();
        for (j, p) in self.penalties.running.iter().enumerate() {
            let at = Location::vehicle(i, "penalties.running").at(j);
            let penalty = match p {
                RunningSpec::Quadratic { weights, reference } => {
                    for v in [weights, reference] {
                        if v.len() != nq {
                            return Err(Error::SizeMismatch { at, expected: nq, got: v.len() });
                        }
                    }
                    let (mut w, mut r) = (State::zeros(), State::zeros());
                    for c in 0..nq {
                        w[c] = T::of_f64(finite(at, weights[c])?);
                        r[c] = T::of_f64(finite(at, reference[c])?);
                    }
                    Running::Quadratic { weights: w, reference: r }
                }
                RunningSpec::KeepIn { min, max, weight } => Running::KeepIn {
                    min: [T::of_f64(finite(at, min[0])?), T::of_f64(finite(at, min[1])?)],
                    max: [T::of_f64(finite(at, max[0])?), T::of_f64(finite(at, max[1])?)],
                    weight: T::of_f64(finite(at, *weight)?),
                },
            };
            penalties.running.push(penalty).map_err(|_| Error::Capacity {
                what: "running penalties",
                got: j + 1,
                max: MAX_RUNNING,
            })?;
        }
        for (j, p) in self.penalties.terminal.iter().enumerate() {
            let at = Location::vehicle(i, "penalties.terminal").at(j);
            let penalty = match p {
                TerminalSpec::ReturnTo { point, weight } => Terminal::ReturnTo {
                    point: [T::of_f64(finite(at, point[0])?), T::of_f64(finite(at, point[1])?)],
                    weight: T::of_f64(finite(at, *weight)?),
                },
            };
            penalties.terminal.push(penalty).map_err(|_| Error::Capacity {
                what: "terminal penalties",
                got: j + 1,
                max: MAX_TERMINAL,
            })?;
        }
        Ok(Vehicle { dynamics, sensor, initial, control_weight, schedule: self.schedule.schedule(), penalties })
    }
}

impl OptimizerSpec {
    /// The planner's settings for these wire settings: the method, the iteration and
    /// evaluation limits, and the gradient and decrease tolerances (the other settings keep
    /// their defaults, [`Settings::default`]).
    pub fn settings<T: Real>(&self) -> Settings<T> {
        let mut s = Settings::<T>::with_method(match self.method {
            MethodSpec::Lbfgs => Method::Lbfgs,
            MethodSpec::ConjugateGradient => Method::ConjugateGradient,
            MethodSpec::SteepestDescent => Method::SteepestDescent,
        });
        s.stopping.max_iterations = self.max_iterations as usize;
        s.stopping.max_evaluations = self.max_evaluations as usize;
        s.stopping.gradient_abs = T::of_f64(self.gradient_tolerance);
        s.stopping.gradient_rel = T::of_f64(self.relative_gradient_tolerance);
        s.stopping.decrease_rel = T::of_f64(self.relative_decrease);
        s
    }

    /// Checks the settings.
    pub fn validated(self) -> Result<Self> {
        for (name, n) in
            [("optimizer.max_iterations", self.max_iterations), ("optimizer.max_evaluations", self.max_evaluations)]
        {
            if n == 0 {
                return Err(Error::Invalid { at: Location::field(name), rule: "must be >= 1" });
            }
        }
        crate::error::non_negative(Location::field("optimizer.gradient_tolerance"), self.gradient_tolerance)?;
        crate::error::non_negative(
            Location::field("optimizer.relative_gradient_tolerance"),
            self.relative_gradient_tolerance,
        )?;
        crate::error::non_negative(Location::field("optimizer.relative_decrease"), self.relative_decrease)?;
        Ok(self)
    }
}

impl ScheduleSpec {
    fn schedule(&self) -> Schedule {
        match self {
            ScheduleSpec::Every { period, offset } => Schedule::Every { period: *period, offset: *offset },
            ScheduleSpec::Steps(list) => Schedule::Steps(list.clone()),
        }
    }
}

impl SensorSpec {
    /// The core's sensor, its parameters checked with locations based on `at`.
    fn sensor<T: Real>(&self, at: Location) -> Result<Sensor<T>> {
        let field = |name| Location { name, ..at };
        Ok(match *self {
            SensorSpec::Camera { beta, eps } => Sensor::camera(
                T::of_f64(positive(field("sensor.beta"), beta)?),
                T::of_f64(positive(field("sensor.eps"), eps)?),
            ),
            SensorSpec::Probe { r0, sigma } => Sensor::probe(
                T::of_f64(positive(field("sensor.r0"), r0)?),
                T::of_f64(positive(field("sensor.sigma"), sigma)?),
            ),
        })
    }
}

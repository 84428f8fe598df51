//! Validation of a decoded scenario and assembly of what a planner needs: the [`Problem`](crate::problem::Problem), the
//! initial [`Controls`], the actuator limits and the optimiser settings.

use heapless::Vec;

use super::{
    CellSpec, DynamicsSpec, FixedSensorSpec, Floats, GridSpec, GrowthSpec, HorizonSpec, LoadedIn, MethodSpec,
    OptimizerSpec, RunningSpec, ScenarioIn, ScheduleSpec, SensorSpec, TerminalSpec, VehicleSpec,
};
use crate::Real;
use crate::controls::ControlsIn;
use crate::cost::{MAX_RUNNING, MAX_TERMINAL, Penalties, Running, Terminal};
use crate::dynamics::{CONTROL_CAP, ControlWeight, Dynamics, Linear, STATE_CAP, State, Unicycle};
use crate::error::{
    Error, Location, Result, finite, finite_in, fits, length_in, length_limit, length_reason, noise_floor, positive_in,
};
use crate::field::Growth;
use crate::field::{Bump, CellValue, Field, MAX_BUMPS};
use crate::grid::Grid;
use crate::optimize::{Method, Settings};
use crate::problem::MAX_FIXED;
use crate::sensor::{FixedSensor, Schedule, Sensor};
use crate::storage::{Fleet, Layout, List};
use crate::vehicle::Vehicle;

impl<'a, V: AsRef<[VehicleSpec<Floats<'a>>]>> ScenarioIn<Floats<'a>, V> {
    /// Validates the scenario and builds what [`load`](super::load) returns, from a scenario
    /// already decoded as a whole (a host's path; a device's [`load_into`](super::load_into)
    /// streams the bytes through the same checks, in the same order, into storage it is lent).
    pub fn build<T: Real, L: Layout>(&self, controls: &mut ControlsIn<T, L>) -> Result<LoadedIn<'a, T, Fleet<T, L>>> {
        let mut out = LoadedIn::empty();
        let built = self.build_into(controls, &mut out);
        built.map(|()| out)
    }

    fn build_into<T: Real, L: Layout>(
        &self,
        controls: &mut ControlsIn<T, L>,
        out: &mut LoadedIn<'a, T, Fleet<T, L>>,
    ) -> Result<()> {
        let f = &self.field;
        let growth = f.growth.as_ref().map(GrowthSpec::growth).transpose()?;
        let mut b =
            Builder::start(out, &self.grid, [&f.a, &f.w, &f.p0, &f.t], self.horizon, self.vehicles.as_ref().len())?;
        b.begin_controls(controls)?;
        for spec in self.vehicles.as_ref() {
            b.vehicle(spec, controls)?;
        }
        b.fixed_count(self.fixed_sensors.len())?;
        for spec in &self.fixed_sensors {
            b.fixed(spec)?;
        }
        b.finish(growth, &self.optimizer)
    }
}

/// Builds a [`Loaded`] in place, one wire piece at a time in the wire's order: grid, field and
/// horizon, then each vehicle (with its initial controls and limits), then the fixed sensors,
/// the growth and the optimiser settings. [`ScenarioIn::build`] feeds it a decoded scenario; the
/// streaming [`load_into`](super::load_into) feeds it each piece as it is decoded, so both check
/// the same rules in the same order and neither holds a second copy of the problem.
pub(super) struct Builder<'o, 'a, T: Real, V: List<Vehicle<T>>> {
    out: &'o mut LoadedIn<'a, T, V>,
    vehicles: usize,
}

impl<'o, 'a, T: Real, V: List<Vehicle<T>>> Builder<'o, 'a, T, V> {
    /// Clears `out`, then checks that there is at least one vehicle, the grid, the field's four
    /// quantities (`a, w, p0, t`), the horizon's rules, and that `vehicles` fit the fleet's
    /// storage.
    pub(super) fn start(
        out: &'o mut LoadedIn<'a, T, V>,
        g: &GridSpec,
        field: [&CellSpec<Floats<'a>>; 4],
        horizon: HorizonSpec,
        vehicles: usize,
    ) -> Result<Self> {
        out.clear();
        if vehicles == 0 {
            return Err(Error::Invalid {
                at: Location::field("vehicles"),
                rule: "a scenario has at least one vehicle",
            });
        }
        for (name, v) in [("grid.origin", g.origin), ("grid.spacing", g.spacing)] {
            for (i, x) in v.iter().enumerate() {
                finite(Location::field(name).at(i), *x)?;
                length_in::<T>(Location::field(name).at(i), *x)?;
            }
        }
        // The far corner must be a coordinate too.
        for (i, (h, n)) in g.spacing.iter().zip([g.nx, g.ny]).enumerate() {
            let max = length_limit::<T>() / f64::from(n.max(1)) / 2.0;
            if h.abs() > max {
                let at = Location::field("grid.spacing").at(i);
                return Err(Error::Range { at, value: *h, min: -max, max, reason: length_reason::<T>() });
            }
        }
        let grid = Grid::new(g.nx as usize, g.ny as usize, g.origin.map(T::of_f64), g.spacing.map(T::of_f64))?;
        let [a, w, p0, t] = field;
        let field =
            Field { a: a.cells("field.a")?, w: w.cells("field.w")?, p0: p0.cells("field.p0")?, t: t.cells("field.t")? };
        out.problem.reset(grid, field, horizon.steps as usize, horizon.forecast as usize)?;
        // The limits' list has the fleet's room.
        out.limits.reserve(vehicles, "vehicles")?;
        Ok(Self { out, vehicles })
    }

    /// Shapes `controls` for the fleet and the horizon (all zero until the vehicles fill them).
    pub(super) fn begin_controls<L: Layout>(&self, controls: &mut ControlsIn<T, L>) -> Result<()> {
        controls.reset(self.vehicles, self.out.problem.steps())
    }

    /// Validates the next vehicle and adds it to the fleet; returns its control size.
    fn fleet_push(&mut self, spec: &VehicleSpec<Floats<'a>>) -> Result<usize> {
        let i = self.out.problem.fleet().len();
        let vehicle = spec.vehicle::<T>(i)?;
        let nu = vehicle.dynamics.control_dim();
        self.out.problem.push_vehicle(vehicle)?;
        Ok(nu)
    }

    /// Validates the next vehicle, writes its initial controls into `controls` (for a blank
    /// vehicle, the default start of [`crate::start`]) and records its actuator limits.
    pub(super) fn vehicle<L: Layout>(
        &mut self,
        spec: &VehicleSpec<Floats<'a>>,
        controls: &mut ControlsIn<T, L>,
    ) -> Result<()> {
        let i = self.out.problem.fleet().len();
        let steps = self.out.problem.steps();
        let nu = self.fleet_push(spec)?;
        let at = Location::vehicle(i, "controls");
        if !spec.controls.is_empty() {
            if spec.controls.len() != steps * nu {
                return Err(Error::SizeMismatch { at, expected: steps * nu, got: spec.controls.len() });
            }
            let row = controls.vehicle_mut(i);
            if row.len() != steps {
                return Err(Error::SizeMismatch { at, expected: steps, got: row.len() });
            }
            for (k, entry) in row.iter_mut().enumerate() {
                for (c, x) in entry.iter_mut().enumerate().take(nu) {
                    *x = length_in::<T>(at.at(k * nu + c), spec.controls.get(k * nu + c))?;
                }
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
                for (c, (o, v)) in out.iter_mut().zip(l.iter()).enumerate() {
                    *o = positive_in::<T>(at.at(c), *v)?;
                }
                for entry in controls.vehicle(i) {
                    for (c, (x, limit)) in entry.iter().zip(&out).enumerate().take(nu) {
                        if x.abs() > *limit {
                            return Err(Error::Invalid { at: at.at(c), rule: "initial controls exceed the limit" });
                        }
                    }
                }
                Some(out)
            }
        };
        self.out.limits.push(limit, "vehicles")?;
        if spec.controls.is_empty() {
            let copies = crate::start::copies(self.out.problem.fleet(), self.out.limits.as_slice(), i);
            crate::start::blank(controls.vehicle_mut(i), nu, copies, limit.as_ref());
        }
        Ok(())
    }

    /// Checks that every announced vehicle came, and that `n` fixed sensors fit.
    pub(super) fn fixed_count(&self, n: usize) -> Result<()> {
        let got = self.out.problem.fleet().len();
        if got != self.vehicles {
            return Err(Error::SizeMismatch { at: Location::field("vehicles"), expected: self.vehicles, got });
        }
        fits("fixed sensors", n, MAX_FIXED)
    }

    /// Validates the next fixed sensor and adds it.
    pub(super) fn fixed(&mut self, f: &FixedSensorSpec) -> Result<()> {
        let i = self.out.problem.fixed_sensors().len();
        let at = |name| Location { vehicle: None, name, index: Some(i) };
        let sensor = FixedSensor {
            position: [
                length_in::<T>(at("fixed_sensors.position"), f.position[0])?,
                length_in::<T>(at("fixed_sensors.position"), f.position[1])?,
            ],
            sensor: f.sensor.sensor(at("fixed_sensors"))?,
            schedule: f.schedule.schedule(),
        };
        self.out.problem.push_fixed_sensor(sensor)
    }

    /// Sets the growth model and validates the optimiser settings: `out` is complete.
    pub(super) fn finish(self, growth: Option<Growth<'a, T>>, optimizer: &OptimizerSpec) -> Result<()> {
        if let Some(g) = growth {
            self.out.problem.set_growth(g)?;
        }
        self.out.optimizer = optimizer.validated()?;
        Ok(())
    }
}

impl<'a> GrowthSpec<Floats<'a>> {
    /// The core's growth model, its numbers checked in `f64` first (a problem takes it last,
    /// once its horizon and grid are known).
    pub(super) fn growth<T: Real>(&self) -> Result<Growth<'a, T>> {
        Ok(Growth {
            gamma: finite_in::<T>(Location::field("field.growth.gamma"), self.gamma)?,
            kappa: positive_in::<T>(Location::field("field.growth.kappa"), self.kappa)?,
            estimate: self.estimate.cells("field.growth.estimate")?,
        })
    }
}

impl<'a> CellSpec<Floats<'a>> {
    /// The core's per-cell value (checked later by [`Problem::new`](crate::problem::Problem::new)), with the bumps' numbers
    /// checked in `f64` first so that the error shows the value as sent.
    fn cells<T: Real>(&self, name: &'static str) -> Result<CellValue<'a, T>> {
        let at = Location::field(name);
        Ok(match self {
            CellSpec::Uniform(v) => CellValue::Uniform(finite_in::<T>(at, *v)?),
            CellSpec::Bumps { base, bumps } => {
                let mut out = Vec::new();
                for (i, b) in bumps.iter().enumerate() {
                    let at = at.at(i);
                    let bump = Bump {
                        amplitude: finite_in::<T>(at, b.amplitude)?,
                        center: [length_in::<T>(at, b.center[0])?, length_in::<T>(at, b.center[1])?],
                        width: positive_in::<T>(at, b.width)?,
                    };
                    out.push(bump).map_err(|_| Error::Capacity { what: "bumps", got: bumps.len(), max: MAX_BUMPS })?;
                }
                CellValue::Bumps { base: finite_in::<T>(at, *base)?, bumps: out }
            }
            CellSpec::Explicit(values) => CellValue::Encoded(values.bytes()),
        })
    }
}

/// The time steps a vehicle's `dt` may take (time units): outside, a control's effort
/// (`1/dt^2` per length) or a state's change per step overflows or vanishes.
pub const TIME_STEPS: core::ops::RangeInclusive<f64> = 1e-6..=1e6;

/// Vehicle `i`'s time step `dt`, checked against [`TIME_STEPS`] and converted to `T`.
fn time_step<T: Real>(i: usize, dt: f64) -> Result<T> {
    let at = Location::vehicle(i, "dynamics.dt");
    let dt_t = positive_in::<T>(at, dt)?;
    if !TIME_STEPS.contains(&dt) {
        let (min, max) = (*TIME_STEPS.start(), *TIME_STEPS.end());
        return Err(Error::Range {
            at,
            value: dt,
            min,
            max,
            reason: "the time steps whose control effort stays finite",
        });
    }
    Ok(dt_t)
}

impl<A> VehicleSpec<A> {
    /// The core's vehicle `i`, validated.
    fn vehicle<T: Real>(&self, i: usize) -> Result<Vehicle<T>> {
        let dynamics = match &self.dynamics {
            DynamicsSpec::PointMass { dt } => {
                Linear::point_mass_with_drag(time_step::<T>(i, *dt)?).map(Dynamics::Linear)
            }
            DynamicsSpec::Unicycle { dt } => Ok(Dynamics::Unicycle(Unicycle { dt: time_step::<T>(i, *dt)? })),
            DynamicsSpec::Linear { state_dim, control_dim, f, g, position } => {
                let conv = |name: &'static str, v: &[f64], out: &mut [T]| -> Result<()> {
                    for (j, (o, x)) in out.iter_mut().zip(v).enumerate() {
                        *o = finite_in::<T>(Location::vehicle(i, name).at(j), *x)?;
                    }
                    Ok(())
                };
                let (mut fb, mut gb) = ([T::ZERO; STATE_CAP * STATE_CAP], [T::ZERO; STATE_CAP * CONTROL_CAP]);
                conv("dynamics.f", f, &mut fb)?;
                conv("dynamics.g", g, &mut gb)?;
                let (nq, nu) = (*state_dim as usize, *control_dim as usize);
                // The wire's capacities are those of the buffers, so the prefixes always exist.
                let (fs, gs) = (fb.get(..f.len()).unwrap_or(&fb), gb.get(..g.len()).unwrap_or(&gb));
                Linear::new(fs, gs, nq, nu, [usize::from(position[0]), usize::from(position[1])]).map(Dynamics::Linear)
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
        for (c, (q, v)) in initial.iter_mut().zip(self.initial.iter()).enumerate() {
            *q = length_in::<T>(at.at(c), *v)?;
        }
        let at = Location::vehicle(i, "control_weight");
        if self.control_weight.len() != nu * nu {
            return Err(Error::SizeMismatch { at, expected: nu * nu, got: self.control_weight.len() });
        }
        let mut control_weight = ControlWeight::zeros();
        for (c, v) in self.control_weight.iter().enumerate() {
            // `nu >= 1` here (the length is `nu * nu > 0`) and `c < nu * nu`; the checked forms
            // and `get_mut` keep a division by zero and an index panic out of the code anyway.
            let (Some(row), Some(col)) = (c.checked_div(nu), c.checked_rem(nu)) else { break };
            if let Some(w) = control_weight.get_mut((row, col)) {
                *w = finite_in::<T>(at.at(c), *v)?;
            }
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
                    for (wc, v) in w.iter_mut().zip(weights.iter()) {
                        *wc = finite_in::<T>(at, *v)?;
                    }
                    for (rc, v) in r.iter_mut().zip(reference.iter()) {
                        *rc = length_in::<T>(at, *v)?;
                    }
                    Running::Quadratic { weights: w, reference: r }
                }
                RunningSpec::KeepIn { min, max, weight } => Running::KeepIn {
                    min: [length_in::<T>(at, min[0])?, length_in::<T>(at, min[1])?],
                    max: [length_in::<T>(at, max[0])?, length_in::<T>(at, max[1])?],
                    weight: finite_in::<T>(at, *weight)?,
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
                    point: [length_in::<T>(at, point[0])?, length_in::<T>(at, point[1])?],
                    weight: finite_in::<T>(at, *weight)?,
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
    /// The wire settings that load as `settings` as far as a scenario can say: the method, the
    /// iteration and evaluation limits (`u32::MAX` for larger ones) and the three tolerances.
    /// The rest (the line search, the decrease window, the L-BFGS pairs) is not on the wire,
    /// so [`Self::settings`] gives it back only when it has its default.
    pub fn of_settings(settings: &Settings<f64>) -> Self {
        let count = |n: usize| u32::try_from(n).unwrap_or(u32::MAX);
        let stop = &settings.stopping;
        Self {
            method: match settings.method {
                Method::Lbfgs => MethodSpec::Lbfgs,
                Method::ConjugateGradient => MethodSpec::ConjugateGradient,
                Method::SteepestDescent => MethodSpec::SteepestDescent,
            },
            max_iterations: count(stop.max_iterations),
            max_evaluations: count(stop.max_evaluations),
            gradient_tolerance: stop.gradient_abs,
            relative_gradient_tolerance: stop.gradient_rel,
            relative_decrease: stop.decrease_rel,
        }
    }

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
        // Below the floor, the information at the sensor (and its slope) overflows.
        let floor = noise_floor::<T>();
        let reason = "the noise variance at the sensor must keep its information finite";
        let at_least = |name, value: f64, min: f64| {
            if value >= min {
                Ok(())
            } else {
                Err(Error::Range { at: field(name), value, min, max: f64::INFINITY, reason })
            }
        };
        Ok(match *self {
            SensorSpec::Camera { beta, eps } => {
                let sensor = Sensor::camera(
                    positive_in::<T>(field("sensor.beta"), beta)?,
                    positive_in::<T>(field("sensor.eps"), eps)?,
                );
                // r = beta/2 (d2 + eps) is smallest, beta eps / 2, at the sensor.
                at_least("sensor.eps", eps, floor)?;
                at_least("sensor.beta", beta, 2.0 * floor / eps)?;
                sensor
            }
            SensorSpec::Probe { r0, sigma } => {
                let sensor = Sensor::probe(
                    positive_in::<T>(field("sensor.r0"), r0)?,
                    positive_in::<T>(field("sensor.sigma"), sigma)?,
                );
                at_least("sensor.r0", r0, floor)?;
                // The information's slope carries 1 / sigma^2.
                at_least("sensor.sigma", sigma, libm::sqrt(floor))?;
                sensor
            }
        })
    }
}

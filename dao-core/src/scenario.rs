//! The scenario wire format: what a ground station radios to a vehicle.
//!
//! A [`Scenario`] is a plain serde structure: grid, per-cell field model, horizon, vehicles
//! (dynamics, sensor, start, control weight, optional actuator limits, initial controls) and
//! optimiser settings. On the wire it is postcard, led by [`FORMAT_VERSION`] so that a vehicle
//! rejects a scenario from a newer ground station with [`Error::Version`] instead of misreading
//! it. All numbers travel as `f64`, whatever precision the receiver computes in.
//!
//! Per-cell arrays and control sequences are [`Floats`]: on the wire, a byte string of
//! little-endian `f64` values that decoding *borrows* from the received buffer. The caller
//! therefore lends the storage (the buffer it received), decoding copies nothing and needs no
//! heap, and a vehicle's RAM does not have to hold a grid-sized array twice. The alternative, a
//! fixed-capacity copy, would cost `8 x cells` bytes of RAM per array even for scenarios that
//! use none. The host's JSON form uses the same structure with a growable array type in place
//! of [`Floats`] (see `docs/scenario.md`).
//!
//! [`load`] decodes, checks the version, validates every field (the error names it, for
//! example `vehicles[1].sensor.beta: must be > 0, got -0.1`) and builds the [`Problem`], the
//! initial [`Controls`] and the actuator limits in one call.

// Wire enums hold fixed-capacity lists (nothing can be boxed without a heap), so some variants
// are much larger than others by design.
#![allow(clippy::large_enum_variant)]

use core::fmt;

use heapless::Vec;
use serde::de::{self, Deserializer, Visitor};
use serde::ser::{SerializeSeq, Serializer};
use serde::{Deserialize, Serialize};

use crate::Real;
use crate::controls::Controls;
use crate::cost::{MAX_RUNNING, MAX_TERMINAL, Penalties, Running, Terminal};
use crate::error::{Error, Location, Result, finite, fits, positive};
use crate::field::Growth;
use crate::field::{self, Bump, CellValue, Field, MAX_BUMPS};
use crate::grid::Grid;
use crate::optimize::{Method, Settings};
use crate::problem::MAX_FIXED;
use crate::problem::Problem;
use crate::sensor::{FixedSensor, MAX_SCHEDULE_STEPS, Schedule, Sensor};
use crate::vehicle::{CONTROL_CAP, Control, ControlWeight, Dynamics, Linear, STATE_CAP, State, Unicycle, Vehicle};

/// The wire format version this build writes and reads.
pub const FORMAT_VERSION: u16 = 1;

/// Most vehicles a scenario can carry on the wire (a receiver's own capacity may be lower).
pub const WIRE_VEHICLES: usize = 16;

/// A scenario with arrays of type `A` ([`Floats`] on a device, a growable array on the host)
/// and room for `NV` vehicles.
///
/// `NV` does not change the wire form (a vehicle list is a length and its entries); it is the
/// receiver's capacity. A vehicle built for two decodes into `Scenario<Floats, 2>`, which is a
/// fraction of the size of one with room for [`WIRE_VEHICLES`], and so needs a fraction of the
/// stack to decode; a scenario with more vehicles than that is rejected as a decoding error.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Scenario<A, const NV: usize = WIRE_VEHICLES> {
    /// Wire format version; must be [`FORMAT_VERSION`].
    pub version: u16,
    /// Grid geometry.
    pub grid: GridSpec,
    /// Per-cell field model.
    pub field: FieldSpec<A>,
    /// Planning window and forecast time.
    pub horizon: HorizonSpec,
    /// The fleet, at most [`WIRE_VEHICLES`].
    pub vehicles: Vec<VehicleSpec<A>, NV>,
    /// Routine sensors at fixed positions, at most [`MAX_FIXED`].
    #[serde(default)]
    pub fixed_sensors: Vec<FixedSensorSpec, MAX_FIXED>,
    /// How to optimise.
    pub optimizer: OptimizerSpec,
}

/// A routine sensor (buoy, station): position, noise model and schedule; no controls.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FixedSensorSpec {
    /// Position (length units).
    pub position: [f64; 2],
    /// Noise model.
    pub sensor: SensorSpec,
    /// When it measures.
    #[serde(default)]
    pub schedule: ScheduleSpec,
}

/// When a sensor measures (steps `1..=K`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ScheduleSpec {
    /// Every `period >= 1` steps, at the steps `k` with `k % period == offset % period`.
    Every {
        /// Interval in steps (1: every step).
        period: u16,
        /// Phase.
        offset: u16,
    },
    /// At the listed steps, at most [`MAX_SCHEDULE_STEPS`].
    Steps(Vec<u16, MAX_SCHEDULE_STEPS>),
}

impl Default for ScheduleSpec {
    fn default() -> Self {
        ScheduleSpec::Every { period: 1, offset: 0 }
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

/// Running and terminal penalties of a vehicle (see [`crate::cost`]).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct PenaltiesSpec {
    /// Charged at steps `0..K-1`, at most [`MAX_RUNNING`].
    #[serde(default)]
    pub running: Vec<RunningSpec, MAX_RUNNING>,
    /// Charged at step `K`, at most [`MAX_TERMINAL`].
    #[serde(default)]
    pub terminal: Vec<TerminalSpec, MAX_TERMINAL>,
}

/// A running penalty on the wire.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RunningSpec {
    /// `1/2 sum_c weights_c (q_c - reference_c)^2` (`state_dim` entries each, weights `>= 0`).
    Quadratic {
        /// Per-component weights.
        weights: Vec<f64, STATE_CAP>,
        /// Reference state.
        reference: Vec<f64, STATE_CAP>,
    },
    /// `weight/2 * (distance outside [min, max])^2` per axis.
    KeepIn {
        /// Lower-left corner.
        min: [f64; 2],
        /// Upper-right corner.
        max: [f64; 2],
        /// Weight `>= 0`.
        weight: f64,
    },
}

/// A terminal penalty on the wire.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TerminalSpec {
    /// `weight/2 * |position(q_K) - point|^2`.
    ReturnTo {
        /// Where to end.
        point: [f64; 2],
        /// Weight `>= 0`.
        weight: f64,
    },
}

/// The default of [`FieldSpec::growth`] (a function, so that serde asks nothing of `A`).
fn no_growth<A>() -> Option<GrowthSpec<A>> {
    None
}

/// Logistic growth of the field, `f+ = a f + gamma f (1 - f / kappa)` (see
/// [`crate::field::Growth`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GrowthSpec<A> {
    /// Growth rate per step.
    pub gamma: f64,
    /// Carrying capacity (`> 0`).
    pub kappa: f64,
    /// The current estimate `f_hat_0` per cell.
    pub estimate: CellSpec<A>,
}

/// Grid geometry: `nx x ny` cells, cell `(0, 0)` at `origin`, neighbours `spacing` apart.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GridSpec {
    /// Cells along x.
    pub nx: u32,
    /// Cells along y.
    pub ny: u32,
    /// Position of cell `(0, 0)` (length units).
    pub origin: [f64; 2],
    /// Cell spacing along x and y (length units, `> 0`).
    pub spacing: [f64; 2],
}

/// The four per-cell quantities (see [`crate::field`] for their meaning and rules).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FieldSpec<A> {
    /// Diagonal of the state transition.
    pub a: CellSpec<A>,
    /// Process noise variance per step (`>= 0`).
    pub w: CellSpec<A>,
    /// Prior variance (`>= 0`).
    pub p0: CellSpec<A>,
    /// Target weights (`>= 0`).
    pub t: CellSpec<A>,
    /// Logistic growth; absent for the linear field `f+ = a f`.
    #[serde(default = "no_growth")]
    pub growth: Option<GrowthSpec<A>>,
}

/// A per-cell quantity on the wire.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CellSpec<A> {
    /// The same value everywhere.
    Uniform(f64),
    /// `base + sum of Gaussian bumps`.
    Bumps {
        /// Value far from the bumps.
        base: f64,
        /// At most [`MAX_BUMPS`] bumps.
        bumps: Vec<BumpSpec, MAX_BUMPS>,
    },
    /// One value per cell, numbered `iy * nx + ix`.
    Explicit(A),
}

/// One Gaussian bump `amplitude * exp(-|z - center|^2 / (2 width^2))`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BumpSpec {
    /// Height at the centre.
    pub amplitude: f64,
    /// Centre (length units).
    pub center: [f64; 2],
    /// Standard deviation (length units, `> 0`).
    pub width: f64,
}

/// Planning window `steps = K` and forecast time `forecast = F >= K`, both in steps.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct HorizonSpec {
    /// Controls per vehicle, `K >= 1`.
    pub steps: u32,
    /// Step at which `trace(T P_F)` is taken, `F >= K`.
    pub forecast: u32,
}

/// One vehicle on the wire.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VehicleSpec<A> {
    /// How it moves.
    pub dynamics: DynamicsSpec,
    /// What it carries.
    pub sensor: SensorSpec,
    /// State at step 0 (`state_dim` values; for the point mass `(x, xdot, y, ydot)`).
    pub initial: Vec<f64, STATE_CAP>,
    /// Control weight `Qu`, row-major `control_dim x control_dim`, symmetric positive definite.
    pub control_weight: Vec<f64, { CONTROL_CAP * CONTROL_CAP }>,
    /// Actuator limits `|u_c| <= limit_c` per control component (`> 0`), or none.
    pub control_limits: Option<Vec<f64, CONTROL_CAP>>,
    /// Initial controls, `steps x control_dim` values, step-major; empty means all zero.
    pub controls: A,
    /// When its sensor measures (default: every step).
    #[serde(default)]
    pub schedule: ScheduleSpec,
    /// Penalties on its state (default: none).
    #[serde(default)]
    pub penalties: PenaltiesSpec,
}

/// A vehicle's dynamics on the wire.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DynamicsSpec {
    /// The paper's point mass with linear drag, exact zero-order hold over `dt` (time units,
    /// `> 0`). State `(x, xdot, y, ydot)`, control `(ux, uy)`.
    PointMass {
        /// Time step.
        dt: f64,
    },
    /// General linear dynamics `q+ = F q + G u`.
    Linear {
        /// State size, at most [`STATE_CAP`].
        state_dim: u8,
        /// Control size, at most [`CONTROL_CAP`].
        control_dim: u8,
        /// `F`, row-major `state_dim x state_dim`.
        f: Vec<f64, { STATE_CAP * STATE_CAP }>,
        /// `G`, row-major `state_dim x control_dim`.
        g: Vec<f64, { STATE_CAP * CONTROL_CAP }>,
        /// Indices of the state components that are the position `(x, y)`.
        position: [u8; 2],
    },
    /// The nonlinear unicycle, explicit Euler over `dt` (`> 0`): state `(x, y, heading,
    /// speed)`, control `(acceleration, turn rate)`.
    Unicycle {
        /// Time step.
        dt: f64,
    },
}

/// A sensor on the wire.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SensorSpec {
    /// The paper's camera `r = beta/2 (d^2 + eps)`.
    Camera {
        /// Growth of the noise variance with squared distance (`> 0`).
        beta: f64,
        /// Variance regularisation at zero distance (`> 0`).
        eps: f64,
    },
    /// A short-range probe `r = r0 exp(d^2 / (2 sigma^2))`.
    Probe {
        /// Variance at the sensor (`> 0`).
        r0: f64,
        /// Reach (length units, `> 0`).
        sigma: f64,
    },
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

/// The optimiser to run and when to stop.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct OptimizerSpec {
    /// Which method.
    pub method: MethodSpec,
    /// Most iterations (`>= 1`).
    pub max_iterations: u32,
    /// Most evaluations of `J` and its gradient (`>= 1`).
    pub max_evaluations: u32,
    /// Stop when the projected-gradient norm is below `max(gradient_tolerance,
    /// relative_gradient_tolerance * |J|)` (both `>= 0`).
    pub gradient_tolerance: f64,
    /// See `gradient_tolerance`.
    pub relative_gradient_tolerance: f64,
    /// Stop when `J` decreased by less than this fraction over the last iterations (`>= 0`).
    pub relative_decrease: f64,
}

/// The optimisation methods.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MethodSpec {
    /// Limited-memory BFGS (the default).
    Lbfgs,
    /// Nonlinear conjugate gradient, Polak-Ribiere+.
    ConjugateGradient,
    /// Steepest descent.
    SteepestDescent,
}

impl Default for OptimizerSpec {
    fn default() -> Self {
        Self {
            method: MethodSpec::Lbfgs,
            max_iterations: 200,
            max_evaluations: 400,
            gradient_tolerance: 0.0,
            relative_gradient_tolerance: 1e-6,
            relative_decrease: 1e-9,
        }
    }
}

/// Little-endian `f64` values borrowed from the received bytes.
///
/// Binary formats (postcard) carry it as one byte string; human-readable ones as a list of
/// numbers, which only the host's owning array type can receive.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Floats<'a>(&'a [u8]);

impl<'a> Floats<'a> {
    /// Wraps little-endian `f64` bytes; fails unless the length is a multiple of 8.
    pub fn new(bytes: &'a [u8]) -> Result<Self> {
        if bytes.len().is_multiple_of(8) {
            Ok(Self(bytes))
        } else {
            Err(Error::Decode { reason: "an f64 array's byte length is not a multiple of 8" })
        }
    }

    /// Number of values.
    pub fn len(&self) -> usize {
        self.0.len() / 8
    }

    /// True when there are no values.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// Value `i` (zero past the end).
    pub fn get(&self, i: usize) -> f64 {
        field::encoded(self.0, i)
    }

    /// The raw bytes.
    pub fn bytes(&self) -> &'a [u8] {
        self.0
    }
}

impl Serialize for Floats<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> core::result::Result<S::Ok, S::Error> {
        if s.is_human_readable() {
            let mut seq = s.serialize_seq(Some(self.len()))?;
            for i in 0..self.len() {
                seq.serialize_element(&self.get(i))?;
            }
            seq.end()
        } else {
            s.serialize_bytes(self.0)
        }
    }
}

impl<'de: 'a, 'a> Deserialize<'de> for Floats<'a> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> core::result::Result<Self, D::Error> {
        struct Borrow;
        impl<'de> Visitor<'de> for Borrow {
            type Value = Floats<'de>;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a byte string of little-endian f64 values")
            }
            fn visit_borrowed_bytes<E: de::Error>(self, v: &'de [u8]) -> core::result::Result<Self::Value, E> {
                Floats::new(v).map_err(|_| E::custom("f64 array length is not a multiple of 8"))
            }
        }
        if d.is_human_readable() {
            return Err(de::Error::custom("borrowed f64 arrays cannot be read from a human-readable format"));
        }
        d.deserialize_bytes(Borrow)
    }
}

/// A decoded and validated scenario, ready to plan.
#[derive(Debug, Clone)]
pub struct Loaded<'a, T: Real, const NV: usize, const NC: usize> {
    /// The problem (its explicit arrays borrow the scenario bytes).
    pub problem: Problem<'a, T, NV, NC>,
    /// Actuator limits per vehicle (`None`: unbounded), per control component.
    pub limits: Vec<Option<[T; CONTROL_CAP]>, NV>,
    /// The optimiser settings, validated.
    pub optimizer: OptimizerSpec,
}

/// Decodes `bytes` (postcard) into a scenario with room for `NV` vehicles, borrowing them, after
/// checking the leading format version. Does not validate the contents: [`load`] does.
pub fn decode<const NV: usize>(bytes: &[u8]) -> Result<Scenario<Floats<'_>, NV>> {
    let (version, _) = postcard::take_from_bytes::<u16>(bytes).map_err(decode_error)?;
    if version != FORMAT_VERSION {
        return Err(Error::Version { got: version, supported: FORMAT_VERSION });
    }
    let (scenario, rest) = postcard::take_from_bytes::<Scenario<Floats<'_>, NV>>(bytes).map_err(decode_error)?;
    if !rest.is_empty() {
        return Err(Error::Decode { reason: "trailing bytes after the scenario" });
    }
    Ok(scenario)
}

/// Decodes, validates and builds: the problem, the initial controls (into `controls`) and the
/// limits. Every number is checked; the first problem found is returned naming its field.
pub fn load<'a, T: Real, const NV: usize, const NC: usize, const NK: usize>(
    bytes: &'a [u8],
    controls: &mut Controls<T, NV, NK>,
) -> Result<Loaded<'a, T, NV, NC>> {
    let scenario = decode::<NV>(bytes)?;
    scenario.build(controls)
}

impl<'a, const NW: usize> Scenario<Floats<'a>, NW> {
    /// Validates the scenario and builds what [`load`] returns.
    pub fn build<T: Real, const NV: usize, const NC: usize, const NK: usize>(
        &self,
        controls: &mut Controls<T, NV, NK>,
    ) -> Result<Loaded<'a, T, NV, NC>> {
        let optimizer = self.optimizer.validated()?;
        let problem = self.problem::<T, NV, NC>()?;
        let steps = problem.steps();
        fits("steps", steps, NK)?;
        controls.reset(self.vehicles.len(), steps)?;
        let mut limits = Vec::new();
        for (i, (spec, vehicle)) in self.vehicles.iter().zip(problem.fleet()).enumerate() {
            let nu = vehicle.dynamics.control_dim();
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
            limits.push(limit).map_err(|_| Error::Capacity { what: "vehicles", got: self.vehicles.len(), max: NV })?;
        }
        Ok(Loaded { problem, limits, optimizer })
    }

    /// Validates and builds the problem alone.
    pub fn problem<T: Real, const NV: usize, const NC: usize>(&self) -> Result<Problem<'a, T, NV, NC>> {
        let g = &self.grid;
        for (name, v) in [("grid.origin", g.origin), ("grid.spacing", g.spacing)] {
            for (i, x) in v.iter().enumerate() {
                finite(Location::field(name).at(i), *x)?;
            }
        }
        let grid = Grid::new(g.nx as usize, g.ny as usize, g.origin.map(T::of_f64), g.spacing.map(T::of_f64))?;
        let f = &self.field;
        let field = Field {
            a: f.a.cells("field.a")?,
            w: f.w.cells("field.w")?,
            p0: f.p0.cells("field.p0")?,
            t: f.t.cells("field.t")?,
        };
        fits("vehicles", self.vehicles.len(), NV)?;
        let mut fleet = Vec::new();
        for (i, v) in self.vehicles.iter().enumerate() {
            let vehicle = v.vehicle(i)?;
            fleet.push(vehicle).map_err(|_| Error::Capacity { what: "vehicles", got: self.vehicles.len(), max: NV })?;
        }
        let h = self.horizon;
        let mut problem = Problem::new(grid, field, h.steps as usize, h.forecast as usize, fleet)?;
        if !self.fixed_sensors.is_empty() {
            let mut fixed = Vec::new();
            for (i, f) in self.fixed_sensors.iter().enumerate() {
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
                    got: self.fixed_sensors.len(),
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

/// Maps postcard's decoding errors to a reason a person can act on.
fn decode_error(e: postcard::Error) -> Error {
    let reason = match e {
        postcard::Error::DeserializeUnexpectedEnd => "the bytes end early (truncated scenario)",
        postcard::Error::DeserializeBadVarint => "a length or integer is malformed",
        postcard::Error::DeserializeBadBool | postcard::Error::DeserializeBadOption => "a flag byte is neither 0 nor 1",
        postcard::Error::DeserializeBadEnum => "an unknown kind (enum variant)",
        postcard::Error::DeserializeBadUtf8 | postcard::Error::DeserializeBadChar => "malformed text",
        postcard::Error::SerdeDeCustom => "a value does not fit its field (too many entries, or a bad array)",
        _ => "malformed scenario bytes",
    };
    Error::Decode { reason }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn floats_bytes<const N: usize, const M: usize>(values: [f64; N]) -> [u8; M] {
        let mut out = [0u8; M];
        for (chunk, v) in out.chunks_exact_mut(8).zip(values) {
            chunk.copy_from_slice(&v.to_le_bytes());
        }
        out
    }

    fn sample<'a>(p0: &'a [u8], controls: &'a [u8]) -> Scenario<Floats<'a>> {
        let mut bumps = Vec::new();
        bumps.push(BumpSpec { amplitude: 2.0, center: [1.0, 1.0], width: 0.7 }).unwrap();
        let mut vehicles = Vec::new();
        vehicles
            .push(VehicleSpec {
                dynamics: DynamicsSpec::PointMass { dt: 1.0 },
                sensor: SensorSpec::Camera { beta: 0.1, eps: 0.001 },
                initial: Vec::from_slice(&[0.5, 0.0, 0.5, 0.0]).unwrap(),
                control_weight: Vec::from_slice(&[1.0, 0.0, 0.0, 1.0]).unwrap(),
                control_limits: Some(Vec::from_slice(&[1.0, 1.0]).unwrap()),
                controls: Floats::new(controls).unwrap(),
                schedule: ScheduleSpec::default(),
                penalties: PenaltiesSpec::default(),
            })
            .unwrap();
        Scenario {
            version: FORMAT_VERSION,
            grid: GridSpec { nx: 3, ny: 2, origin: [0.0, 0.0], spacing: [1.0, 1.0] },
            field: FieldSpec {
                a: CellSpec::Uniform(1.005),
                w: CellSpec::Bumps { base: 0.01, bumps },
                p0: CellSpec::Explicit(Floats::new(p0).unwrap()),
                t: CellSpec::Uniform(1.0),
                growth: None,
            },
            horizon: HorizonSpec { steps: 2, forecast: 3 },
            vehicles,
            fixed_sensors: Vec::new(),
            optimizer: OptimizerSpec::default(),
        }
    }

    #[test]
    fn postcard_round_trip_borrows_the_arrays() {
        let p0: [u8; 48] = floats_bytes([1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        let u: [u8; 32] = floats_bytes([0.1, 0.2, -0.3, 0.4]);
        let s = sample(&p0, &u);
        let mut buf = [0u8; 512];
        let bytes = postcard::to_slice(&s, &mut buf).unwrap();
        let back = decode(bytes).unwrap();
        assert_eq!(back, s);
        let mut controls = Controls::<f64, 2, 8>::empty();
        let loaded = load::<f64, 2, 16, 8>(bytes, &mut controls).unwrap();
        assert_eq!(controls.get(0, 1), Control::new(-0.3, 0.4));
        assert_eq!(loaded.limits[0], Some([1.0, 1.0]));
        assert_eq!(loaded.problem.field().p0.at(4, [0.0, 0.0]), 5.0);
    }

    #[test]
    fn errors_name_the_field() {
        let p0: [u8; 48] = floats_bytes([1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        let u: [u8; 32] = floats_bytes([0.1, 0.2, -0.3, 0.4]);
        let mut buf = [0u8; 512];
        let mut controls = Controls::<f32, 2, 8>::empty();

        let mut s = sample(&p0, &u);
        s.vehicles[0].sensor = SensorSpec::Camera { beta: -0.1, eps: 0.001 };
        let bytes = postcard::to_slice(&s, &mut buf).unwrap();
        let e = load::<f32, 2, 16, 8>(bytes, &mut controls).unwrap_err();
        assert_eq!(e, Error::NotPositive { at: Location::vehicle(0, "sensor.beta"), value: -0.1 });

        let mut s = sample(&p0, &u);
        s.version = FORMAT_VERSION + 1;
        let bytes = postcard::to_slice(&s, &mut buf).unwrap();
        assert_eq!(
            decode::<WIRE_VEHICLES>(bytes),
            Err(Error::Version { got: FORMAT_VERSION + 1, supported: FORMAT_VERSION })
        );

        let s = sample(&p0, &u);
        let bytes = postcard::to_slice(&s, &mut buf).unwrap();
        let n = bytes.len();
        assert!(matches!(decode::<WIRE_VEHICLES>(&buf[..n - 3]), Err(Error::Decode { .. })));

        let mut s = sample(&p0, &u);
        s.horizon = HorizonSpec { steps: 3, forecast: 2 };
        let bytes = postcard::to_slice(&s, &mut buf).unwrap();
        assert!(matches!(load::<f32, 2, 16, 8>(bytes, &mut controls), Err(Error::Invalid { .. })));

        let mut s = sample(&p0, &u);
        s.field.p0 = CellSpec::Explicit(Floats::new(&p0[..40]).unwrap());
        let bytes = postcard::to_slice(&s, &mut buf).unwrap();
        let e = load::<f32, 2, 16, 8>(bytes, &mut controls).unwrap_err();
        assert_eq!(e, Error::SizeMismatch { at: Location::field("field.p0"), expected: 6, got: 5 });

        let s = sample(&p0, &u);
        let bytes = postcard::to_slice(&s, &mut buf).unwrap();
        assert_eq!(
            load::<f32, 2, 4, 8>(bytes, &mut controls).unwrap_err(),
            Error::Capacity { what: "grid cells", got: 6, max: 4 }
        );

        let bad: [u8; 48] = floats_bytes([1.0, 2.0, f64::NAN, 4.0, 5.0, 6.0]);
        let s = sample(&bad, &u);
        let bytes = postcard::to_slice(&s, &mut buf).unwrap();
        let e = load::<f32, 2, 16, 8>(bytes, &mut controls).unwrap_err();
        assert!(matches!(e, Error::NonFinite { at, .. } if at == Location::field("field.p0").at(2)));

        let big: [u8; 32] = floats_bytes([0.1, 2.0, -0.3, 0.4]);
        let s = sample(&p0, &big);
        let bytes = postcard::to_slice(&s, &mut buf).unwrap();
        assert!(matches!(load::<f32, 2, 16, 8>(bytes, &mut controls), Err(Error::Invalid { .. })));
    }
}

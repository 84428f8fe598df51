//! The wire types: plain serde structures of a scenario, generic over the array type `A`
//! ([`Floats`] on a device, a growable array on the host).

// Wire enums hold fixed-capacity lists (nothing can be boxed without a heap), so some variants
// are much larger than others by design.
#![allow(clippy::large_enum_variant)]

use heapless::Vec;
use serde::{Deserialize, Serialize};

use crate::cost::{MAX_RUNNING, MAX_TERMINAL};
use crate::dynamics::{CONTROL_CAP, STATE_CAP};
use crate::field::MAX_BUMPS;
use crate::problem::MAX_FIXED;
use crate::sensor::MAX_SCHEDULE_STEPS;

/// The wire format version this build writes and reads.
pub const FORMAT_VERSION: u16 = 1;

/// The vehicles a decoded [`Scenario`] has room for unless its type says otherwise. Not a limit
/// of the wire form: a vehicle list is a length and its entries, the streamed loader
/// ([`load`](super::load)) takes as many as the caller's storage holds, and the host's
/// [`ScenarioIn`] keeps them in a growable list.
pub const WIRE_VEHICLES: usize = 16;

/// A scenario decoded whole on a device: arrays of type `A` ([`Floats`](super::Floats)) and room
/// for `NV` vehicles in a fixed list.
///
/// `NV` does not change the wire form; it is the receiver's capacity. A vehicle built for two
/// decodes into `Scenario<Floats, 2>`, which is a fraction of the size of one with room for
/// [`WIRE_VEHICLES`], and so needs a fraction of the stack to decode; a scenario with more
/// vehicles than that is rejected as a decoding error.
pub type Scenario<A, const NV: usize = WIRE_VEHICLES> = ScenarioIn<A, Vec<VehicleSpec<A>, NV>>;

/// A scenario with arrays of type `A` and its vehicles in the list `V` (a fixed list on a
/// device, [`Scenario`]; a growable one on the host, whose scenarios have any number of
/// vehicles). Every `V` has the same wire form.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScenarioIn<A, V> {
    /// Wire format version; must be [`FORMAT_VERSION`].
    pub version: u16,
    /// Grid geometry.
    pub grid: GridSpec,
    /// Per-cell field model.
    pub field: FieldSpec<A>,
    /// Planning window and forecast time.
    pub horizon: HorizonSpec,
    /// The fleet.
    pub vehicles: V,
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
    /// Initial controls, `steps x control_dim` values, step-major; empty means the default
    /// start of [`crate::start`] (zero, nudged for copies of earlier vehicles).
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

impl OptimizerSpec {
    /// The default settings: L-BFGS, at most 200 iterations and 400 evaluations, a relative
    /// gradient tolerance of `1e-6` and a relative decrease of `1e-9`.
    pub const DEFAULT: Self = Self {
        method: MethodSpec::Lbfgs,
        max_iterations: 200,
        max_evaluations: 400,
        gradient_tolerance: 0.0,
        relative_gradient_tolerance: 1e-6,
        relative_decrease: 1e-9,
    };
}

impl Default for OptimizerSpec {
    fn default() -> Self {
        Self::DEFAULT
    }
}

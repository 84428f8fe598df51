//! Ready-made scenarios, built on the host as [`HostScenario`]s.
//!
//! [`paper`] is the paper's example with the values `docs/math.md` section 13 fixes, written as a
//! scenario file so that it can be edited, encoded and radioed like any other. It takes every
//! number from [`dao_core::preset`] (the bumps, the camera's `eps`, the arc controls), so the
//! scenario loads to the same problem and controls as `dao_core::preset::paper` and
//! `dao_core::preset::arc_controls`.
//!
//! [`fleet`] shows what the format can say beyond the paper: a mixed fleet (two drones with
//! cameras, a slow boat with a probe), measurement schedules, running and terminal penalties,
//! a buoy network of fixed sensors, and process noise.
//!
//! [`targeting`] is a field that moves, for the ensemble planner (`dao-host plan` over the
//! scenario's host-only `ensemble` member): a current carries the field toward a target
//! region at the downstream edge, and the forecast time lies well past the plan.
//!
//! [`mission`] is the paper's field and fleet sized for `dao-host mission`: a grid and horizon
//! small enough that several horizons, ten seeds and three strategies fly in minutes, and a
//! variant whose field grows logistically.
//!
//! [`monterey_bay`] places any of them over a real place, for `dao-host export`.
//!
//! [`explicit`] writes any scenario's field cell by cell, for the paths that treat explicit
//! per-cell arrays differently (an MPI rank holds only its own cells' values of them).

use dao_core::dynamics::{CONTROL_CAP, STATE_CAP};
use dao_core::field::MAX_BUMPS;
use dao_core::grid::Grid;
use dao_core::preset::{PAPER_BUMPS, PAPER_EPS, Prior, arc_controls};
use dao_core::problem::MAX_FIXED;
use dao_core::scenario::{
    BumpSpec, CellSpec, DynamicsSpec, FORMAT_VERSION, FieldSpec, FixedSensorSpec, GridSpec, GrowthSpec, HorizonSpec,
    OptimizerSpec, PenaltiesSpec, RunningSpec, ScheduleSpec, SensorSpec, TerminalSpec, VehicleSpec,
};
use dao_core::{Error, Location};

use crate::format::ensemble::{BuiltinSpec, EnsembleSpec};
use crate::format::float_vec::FloatVec;
use crate::format::geography::{GeographySpec, LatLon, ProjectionSpec};
use crate::format::scenario::HostScenario;

/// `scenario` with each of the field's four quantities (`a`, `w`, `p0`, `t`) as an explicit
/// per-cell array: the values dao-core's `f64` field gives at each cell, so that the scenario
/// loads to the same `f64` problem. A growth estimate is kept as it is.
///
/// # Errors
///
/// The scenario's own errors, as a vehicle's load reports them.
pub fn explicit(scenario: &HostScenario) -> Result<HostScenario, Error> {
    let bytes = crate::format::scenario::to_postcard(scenario)
        .map_err(|_| Error::Invalid { at: Location::field("scenario"), rule: "must encode" })?;
    let mut controls = Box::new(crate::capacity::HostControls::<f64>::empty());
    let loaded = dao_core::scenario::load(&bytes, &mut controls)?;
    let (grid, field) = (loaded.problem.grid(), loaded.problem.field());
    let cells = |v: &dao_core::field::CellValue<'_, f64>| -> Result<CellSpec<FloatVec>, Error> {
        let values = (0..grid.cells()).map(|j| v.at(j, grid.position(j))).collect::<Result<Vec<f64>, Error>>()?;
        Ok(CellSpec::Explicit(FloatVec(values)))
    };
    let mut out = scenario.clone();
    out.field.a = cells(&field.a)?;
    out.field.w = cells(&field.w)?;
    out.field.p0 = cells(&field.p0)?;
    out.field.t = cells(&field.t)?;
    Ok(out)
}

/// Side of the paper's square domain `[0, 100]^2` (length units).
pub const PAPER_SIDE: f64 = 100.0;

/// The choices of the paper preset.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PaperOptions {
    /// The prior `p0`.
    pub prior: Prior,
    /// The cameras' `beta` (`> 0`; 0.1 is the paper's wide view, 1 its narrow view).
    pub beta: f64,
    /// Points per side `G >= 2`.
    pub grid: u32,
    /// Steps `K = F = S >= 1`.
    pub steps: u32,
}

impl Default for PaperOptions {
    /// `bumps`, `beta = 0.1`, `G = 101`, `S = 300`: the paper's example.
    fn default() -> Self {
        Self { prior: Prior::Bumps, beta: 0.1, grid: 101, steps: 300 }
    }
}

/// The paper's scenario (docs/math.md section 13): `G x G` points over `[0, 100]^2`,
/// `a = sqrt(1.01)`, `w = 0`, `t = 1`, `K = F = S`, two point masses with `dt = 1` at rest at
/// `(0, 0)`, cameras with `beta` and `eps = 0.001`, `Qu = I`, no limits, the arc controls
/// written out, and the default optimiser settings.
///
/// Fails on `G < 2`, `S = 0` or `S` above the host's step capacity. (Other rules, such as
/// `beta > 0`, are checked when the scenario is loaded, like those of any scenario.)
pub fn paper(options: &PaperOptions) -> Result<HostScenario, Error> {
    let g = options.grid;
    let spacing = Grid::<f64>::square_spacing(g as usize, PAPER_SIDE)?;
    let steps = options.steps as usize;
    let mut arc = crate::capacity::HostControls::<f64>::empty();
    arc_controls(steps, &mut arc)?;
    let p0 = match options.prior {
        Prior::Uniform => CellSpec::Uniform(1.0),
        Prior::Bumps => CellSpec::Bumps { base: 0.0, bumps: paper_bumps()? },
        Prior::Sum => CellSpec::Bumps { base: 1.0, bumps: paper_bumps()? },
    };
    let mut vehicles = Vec::new();
    for v in 0..2 {
        let controls: Vec<f64> = arc.vehicle(v).iter().flatten().copied().collect();
        let vehicle = VehicleSpec {
            dynamics: DynamicsSpec::PointMass { dt: 1.0 },
            sensor: SensorSpec::Camera { beta: options.beta, eps: PAPER_EPS },
            initial: heapless::Vec::from_slice(&[0.0; 4]).map_err(|_| Error::Capacity {
                what: "vehicle state",
                got: 4,
                max: STATE_CAP,
            })?,
            control_weight: heapless::Vec::from_slice(&[1.0, 0.0, 0.0, 1.0]).map_err(|_| Error::Capacity {
                what: "control weight",
                got: 4,
                max: CONTROL_CAP * CONTROL_CAP,
            })?,
            control_limits: None,
            controls: FloatVec(controls),
            schedule: Default::default(),
            penalties: Default::default(),
        };
        vehicles.push(vehicle);
    }
    Ok(HostScenario {
        version: FORMAT_VERSION,
        grid: GridSpec { nx: g, ny: g, origin: [0.0, 0.0], spacing: [spacing, spacing] },
        field: FieldSpec {
            a: CellSpec::Uniform(1.01f64.sqrt()),
            w: CellSpec::Uniform(0.0),
            p0,
            t: CellSpec::Uniform(1.0),
            growth: None,
        },
        horizon: HorizonSpec { steps: options.steps, forecast: options.steps },
        vehicles,
        fixed_sensors: heapless::Vec::new(),
        optimizer: OptimizerSpec::default(),
    })
}

/// The choices of the fleet preset.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FleetOptions {
    /// Points per side `G >= 2` over `[0, 100]^2`.
    pub grid: u32,
    /// Steps `K = F = S >= 2`.
    pub steps: u32,
}

impl Default for FleetOptions {
    /// `G = 61`, `S = 150`.
    fn default() -> Self {
        Self { grid: 61, steps: 150 }
    }
}

/// Where the drones start and must return to (length units).
pub const FLEET_BASE: [f64; 2] = [5.0, 5.0];

/// The buoys of the fleet preset: probes along the east edge.
pub const FLEET_BUOYS: [[f64; 2]; 4] = [[95.0, 20.0], [95.0, 40.0], [95.0, 60.0], [95.0, 80.0]];

/// The boat's cruising speed (length units per step).
pub const FLEET_BOAT_SPEED: f64 = 0.3;

/// A mixed fleet over `G x G` points of `[0, 100]^2`, `K = F = S`:
///
/// - field: `a = sqrt(1.01)`, `w = 0.002`, `t = 1`, `p0 = 0.2 +` the paper's bumps;
/// - two drones (point mass, `dt = 1`, at rest at [`FLEET_BASE`]) with cameras `beta = 0.1`
///   and `0.3` (`eps = 0.001`), `Qu = I`, a keep-in penalty for `[0, 100]^2` (weight 10) and a
///   return-to-base terminal penalty (weight 1); initial controls: the paper's arcs over the
///   first half of the steps out and the same pushes reversed and negated back;
/// - a boat (unicycle, `dt = 1`, at `(50, 5)` heading north at [`FLEET_BOAT_SPEED`]) with a
///   probe (`r0 = 0.05`, `sigma = 8`) measuring every 3 steps, `Qu = diag(10, 1)`, actuator
///   limits `|acceleration| <= 0.05`, `|turn rate| <= 0.2`, a quadratic penalty (weight 100)
///   on its speed about the cruising speed, a keep-in penalty, and zero initial controls;
/// - four buoys ([`FLEET_BUOYS`], probes `r0 = 0.02`, `sigma = 6`) measuring every 5 steps;
/// - the default optimiser settings with at most 1000 iterations and 2000 evaluations.
///
/// Fails on `G < 2`, `S < 2` or `S` above the host's step capacity.
pub fn fleet(options: &FleetOptions) -> Result<HostScenario, Error> {
    let g = options.grid;
    let spacing = Grid::<f64>::square_spacing(g as usize, PAPER_SIDE)?;
    if options.steps < 2 {
        return Err(Error::Invalid { at: Location::field("horizon.steps"), rule: "the fleet preset needs >= 2 steps" });
    }
    let steps = options.steps as usize;
    let mut arc = crate::capacity::HostControls::<f64>::empty();
    let out = steps.div_ceil(2);
    arc_controls(out, &mut arc)?;
    let side = [PAPER_SIDE, PAPER_SIDE];
    let keep_in = RunningSpec::KeepIn { min: [0.0, 0.0], max: side, weight: 10.0 };
    let mut vehicles = Vec::new();
    for (v, beta) in [0.1, 0.3].into_iter().enumerate() {
        // Out along the arc, then the same pushes reversed and negated: back.
        let half: Vec<[f64; 2]> = arc.vehicle(v).iter().map(|u| [u[0], u[1]]).collect();
        let back = half.iter().rev().map(|u| [-u[0], -u[1]]);
        let controls: Vec<f64> = half.iter().copied().chain(back).take(steps).flatten().collect();
        let penalties = PenaltiesSpec {
            running: vec_of("running penalties", std::slice::from_ref(&keep_in))?,
            terminal: vec_of("terminal penalties", &[TerminalSpec::ReturnTo { point: FLEET_BASE, weight: 1.0 }])?,
        };
        let drone = VehicleSpec {
            dynamics: DynamicsSpec::PointMass { dt: 1.0 },
            sensor: SensorSpec::Camera { beta, eps: PAPER_EPS },
            initial: vec_of("vehicle state", &[FLEET_BASE[0], 0.0, FLEET_BASE[1], 0.0])?,
            control_weight: vec_of("control weight", &[1.0, 0.0, 0.0, 1.0])?,
            control_limits: None,
            controls: FloatVec(controls),
            schedule: ScheduleSpec::default(),
            penalties,
        };
        vehicles.push(drone);
    }
    let speed = RunningSpec::Quadratic {
        weights: vec_of("penalty weights", &[0.0, 0.0, 0.0, 100.0])?,
        reference: vec_of("penalty reference", &[0.0, 0.0, 0.0, FLEET_BOAT_SPEED])?,
    };
    let boat = VehicleSpec {
        dynamics: DynamicsSpec::Unicycle { dt: 1.0 },
        sensor: SensorSpec::Probe { r0: 0.05, sigma: 8.0 },
        initial: vec_of("vehicle state", &[50.0, 5.0, core::f64::consts::FRAC_PI_2, FLEET_BOAT_SPEED])?,
        control_weight: vec_of("control weight", &[10.0, 0.0, 0.0, 1.0])?,
        control_limits: Some(vec_of("control limits", &[0.05, 0.2])?),
        controls: FloatVec(vec![0.0; 2 * steps]),
        schedule: ScheduleSpec::Every { period: 3, offset: 0 },
        penalties: PenaltiesSpec {
            running: vec_of("running penalties", &[speed, keep_in])?,
            terminal: heapless::Vec::new(),
        },
    };
    vehicles.push(boat);
    let buoys: Vec<FixedSensorSpec> = FLEET_BUOYS
        .iter()
        .map(|&position| FixedSensorSpec {
            position,
            sensor: SensorSpec::Probe { r0: 0.02, sigma: 6.0 },
            schedule: ScheduleSpec::Every { period: 5, offset: 0 },
        })
        .collect();
    Ok(HostScenario {
        version: FORMAT_VERSION,
        grid: GridSpec { nx: g, ny: g, origin: [0.0, 0.0], spacing: [spacing, spacing] },
        field: FieldSpec {
            a: CellSpec::Uniform(1.01f64.sqrt()),
            w: CellSpec::Uniform(0.002),
            p0: CellSpec::Bumps { base: 0.2, bumps: paper_bumps()? },
            t: CellSpec::Uniform(1.0),
            growth: None,
        },
        horizon: HorizonSpec { steps: options.steps, forecast: options.steps },
        vehicles,
        fixed_sensors: heapless::Vec::from_slice(&buoys).map_err(|_| Error::Capacity {
            what: "fixed sensors",
            got: buoys.len(),
            max: MAX_FIXED,
        })?,
        optimizer: OptimizerSpec { max_iterations: 1000, max_evaluations: 2000, ..OptimizerSpec::default() },
    })
}

/// Monterey Bay, California: where the presets' `[0, 100]^2` grid lies when a preset is asked
/// for a geography. The origin `(36.72 N, 122.08 W)` lies in the mouth of the bay, and at 200 m
/// per length unit the grid is a 20 km square of open water between Santa Cruz (north) and
/// Monterey (south-east) that reaches to a few kilometres off Moss Landing; a step lasts a minute (a point mass at 1 length unit per step moves at
/// 3.3 m/s) and waypoints fly 50 m above home.
pub fn monterey_bay(projection: ProjectionSpec) -> GeographySpec {
    GeographySpec {
        origin: LatLon { lat: 36.72, lon: -122.08 },
        projection,
        metres_per_unit: 200.0,
        step_seconds: 60.0,
        altitude: 50.0,
    }
}

/// The choices of the mission preset.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MissionOptions {
    /// A logistically growing field instead of the paper's linear one.
    pub growing: bool,
    /// Points per side `G >= 2` over `[0, 100]^2`.
    pub grid: u32,
    /// The planning horizon `K = F` (steps, `>= 1`).
    pub steps: u32,
}

impl Default for MissionOptions {
    /// The linear field, `G = 51`, `K = 50`.
    fn default() -> Self {
        Self { growing: false, grid: 51, steps: 50 }
    }
}

/// Growth rate of the growing mission preset (per step).
pub const MISSION_GAMMA: f64 = 0.01;

/// Carrying capacity of the growing mission preset (field units).
pub const MISSION_KAPPA: f64 = 3.0;

/// The mission preset: the paper's scenario ([`paper`] with the bumps prior and the wide-view
/// cameras, `beta = 0.1`: `a = sqrt(1.01)`, `w = 0`, `t = 1`, two point masses at rest at
/// `(0, 0)`, the arc initial controls) on `G x G` points (default 51, spacing 2) with horizon
/// `K = F` (default 50).
///
/// The mission is not part of the scenario; `dao-host mission` flies it for `T = 4 K` steps
/// (200 by default), replanning every `M = K / 5` steps (10), under no current unless asked:
/// the report in `docs/mission-report.md` uses `--current 0.15,0.1` (length units per step, so
/// about 37 length units of drift over the mission, which the planner does not know about).
///
/// With `growing`, the field also grows logistically, `f+ = a f + gamma f (1 - f / kappa)` with
/// [`MISSION_GAMMA`] and [`MISSION_KAPPA`], from the estimate `fhat_0 = 1.5 + 1.5 exp(-|z -
/// (50, 50)|^2 / (2 * 25^2))` (about 1.5 near the edges, growing; 3 = kappa in the middle). The
/// logistic map diverges from any negative value, so the prior must keep the true field
/// positive: the growing variant's `p0` is a tenth of the paper's bumps (standard deviations
/// at most 0.55, at least four of them above zero everywhere), and its target weights are
/// `t = 10`, which keeps the trace term's weight against the effort that of the linear preset.
///
/// Fails on `G < 2`, `K = 0` or `K` above the host's step capacity.
pub fn mission(options: &MissionOptions) -> Result<HostScenario, Error> {
    let mut s = paper(&PaperOptions { prior: Prior::Bumps, beta: 0.1, grid: options.grid, steps: options.steps })?;
    if options.growing {
        let centre = BumpSpec { amplitude: 1.5, center: [50.0, 50.0], width: 25.0 };
        s.field.growth = Some(GrowthSpec {
            gamma: MISSION_GAMMA,
            kappa: MISSION_KAPPA,
            estimate: CellSpec::Bumps { base: 1.5, bumps: vec_of("bumps", &[centre])? },
        });
        let mut tenth = paper_bumps()?;
        for b in tenth.iter_mut() {
            b.amplitude *= 0.1;
        }
        s.field.p0 = CellSpec::Bumps { base: 0.0, bumps: tenth };
        s.field.t = CellSpec::Uniform(10.0);
    }
    Ok(s)
}

/// The choices of the targeting preset.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TargetingOptions {
    /// Points per side `G >= 2` over `[0, 100]^2`.
    pub grid: u32,
    /// Planned steps `K >= 1` (the forecast time is `F = K +` [`TARGETING_LEAD`]).
    pub steps: u32,
    /// Ensemble members `N >= 2`.
    pub members: usize,
}

impl Default for TargetingOptions {
    /// `G = 41` (spacing 2.5), `K = 60`, `N = 32`: a plan runs in seconds.
    fn default() -> Self {
        Self { grid: 41, steps: 60, members: 32 }
    }
}

/// The current of the targeting preset: along `+x` (length units per step, a quarter cell at
/// the default 41 x 41).
pub const TARGETING_CURRENT: [f64; 2] = [0.625, 0.0];

/// Steps from the end of the plan to the forecast time, `F - K`: the current carries the field
/// 50 length units in that time, half the domain.
pub const TARGETING_LEAD: u32 = 80;

/// The target region of the targeting preset, `[[x0, y0], [x1, y1]]` (length units): a box at
/// the downstream (east) edge.
pub const TARGETING_BOX: [[f64; 2]; 2] = [[80.0, 35.0], [95.0, 65.0]];

/// Where the two vehicles of the targeting preset start, at rest (length units).
pub const TARGETING_STARTS: [[f64; 2]; 2] = [[50.0, 40.0], [50.0, 60.0]];

/// The vehicles' probes `[r0, sigma]` in the targeting preset, `r = r0 exp(d² / (2 sigma²))`
/// (field units², length units): a sensor whose reach is local (1.5 cells at 41 x 41), so
/// that where a vehicle goes decides what it learns. (The paper's camera measures the far field
/// too: a smooth field is then pinned down wherever the vehicles fly, even by the exact filter,
/// and position does not matter.)
pub const TARGETING_PROBE: [f64; 2] = [0.05, 3.75];

/// The correlation length of the targeting preset's prior (length units, 2 cells at 41 x 41).
pub const TARGETING_LENGTH: f64 = 5.0;

/// The targeting preset: a field that moves, for the ensemble planner.
///
/// - `G x G` points over `[0, 100]^2`, horizon `K` (default 60) and forecast time
///   `F = K +` [`TARGETING_LEAD`];
/// - field: `t = 1` inside [`TARGETING_BOX`] and 0 outside (`t` given cell by cell), `w = 0`;
///   `a = 1` and `p0 = 1` are not used by the ensemble planner (a vehicle planning this
///   scenario's diagonal field would use them);
/// - ensemble: built in, `N` members (default 32) of point variance 1 and correlation length
///   [`TARGETING_LENGTH`], seed 1, carried by [`TARGETING_CURRENT`] and diffused with
///   `kappa = 0.1` (length² per step), no inflation, localised by the default rule (no
///   `localisation` member: a radius of
///   [`RADIUS_PER_LENGTH`](crate::format::ensemble::RADIUS_PER_LENGTH) times the length, 30).
///   The water in the target box at `F` is, at the end of the plan, 50 length units upstream
///   (`x` in 30..45), and at the start 87.5 upstream, at the west edge;
/// - two point masses with drag (`dt = 1`) at rest at [`TARGETING_STARTS`], probes
///   [`TARGETING_PROBE`], `Qu = I`, a keep-in penalty for the domain (weight 10); initial
///   controls: a steady push of the paper's arc size (0.35) downstream, toward the target (the
///   naive plan);
/// - the default optimiser settings with at most 300 iterations.
///
/// Fails on `G < 2`, `K = 0`, `K` above 1,000,000 or `N < 2`.
pub fn targeting(options: &TargetingOptions) -> Result<(HostScenario, EnsembleSpec), Error> {
    let g = options.grid;
    let spacing = Grid::<f64>::square_spacing(g as usize, PAPER_SIDE)?;
    if options.steps == 0 || options.steps > crate::mission::MISSION_STEPS as u32 {
        return Err(Error::Invalid { at: Location::field("horizon.steps"), rule: "must be in 1..=1000000" });
    }
    if options.members < 2 {
        return Err(Error::Invalid { at: Location::field("ensemble.builtin.members"), rule: "must be >= 2" });
    }
    let steps = options.steps as usize;
    let n = g as usize;
    let [lo, hi] = TARGETING_BOX;
    let t: Vec<f64> = (0..n * n)
        .map(|j| {
            let (x, y) = ((j % n) as f64 * spacing, (j / n) as f64 * spacing);
            let inside = x >= lo[0] && x <= hi[0] && y >= lo[1] && y <= hi[1];
            if inside { 1.0 } else { 0.0 }
        })
        .collect();
    let keep_in = RunningSpec::KeepIn { min: [0.0, 0.0], max: [PAPER_SIDE, PAPER_SIDE], weight: 10.0 };
    let push = dao_core::preset::ARC_PUSH;
    let mut vehicles = Vec::new();
    for start in TARGETING_STARTS {
        let vehicle = VehicleSpec {
            dynamics: DynamicsSpec::PointMass { dt: 1.0 },
            sensor: SensorSpec::Probe { r0: TARGETING_PROBE[0], sigma: TARGETING_PROBE[1] },
            initial: vec_of("vehicle state", &[start[0], 0.0, start[1], 0.0])?,
            control_weight: vec_of("control weight", &[1.0, 0.0, 0.0, 1.0])?,
            control_limits: None,
            controls: FloatVec([push, 0.0].repeat(steps)),
            schedule: ScheduleSpec::default(),
            penalties: PenaltiesSpec {
                running: vec_of("running penalties", std::slice::from_ref(&keep_in))?,
                terminal: heapless::Vec::new(),
            },
        };
        vehicles.push(vehicle);
    }
    let scenario = HostScenario {
        version: FORMAT_VERSION,
        grid: GridSpec { nx: g, ny: g, origin: [0.0, 0.0], spacing: [spacing, spacing] },
        field: FieldSpec {
            a: CellSpec::Uniform(1.0),
            w: CellSpec::Uniform(0.0),
            p0: CellSpec::Uniform(1.0),
            t: CellSpec::Explicit(FloatVec(t)),
            growth: None,
        },
        horizon: HorizonSpec { steps: options.steps, forecast: options.steps + TARGETING_LEAD },
        vehicles,
        fixed_sensors: heapless::Vec::new(),
        optimizer: OptimizerSpec { max_iterations: 300, ..OptimizerSpec::default() },
    };
    let ensemble = EnsembleSpec::Builtin(BuiltinSpec {
        members: options.members,
        variance: 1.0,
        length: TARGETING_LENGTH,
        seed: 1,
        current: TARGETING_CURRENT,
        diffusion: 0.1,
        inflation: 1.0,
        localisation: None,
        exact: false,
    });
    Ok((scenario, ensemble))
}

/// A fixed-capacity list of `items`, or a capacity error naming `what`.
fn vec_of<X: Clone, const N: usize>(what: &'static str, items: &[X]) -> Result<heapless::Vec<X, N>, Error> {
    heapless::Vec::from_slice(items).map_err(|_| Error::Capacity { what, got: items.len(), max: N })
}

/// The paper's three bumps as wire specs.
fn paper_bumps() -> Result<heapless::Vec<BumpSpec, MAX_BUMPS>, Error> {
    let mut out = heapless::Vec::new();
    for (amplitude, center, width) in PAPER_BUMPS {
        out.push(BumpSpec { amplitude, center, width }).map_err(|_| Error::Capacity {
            what: "bumps",
            got: PAPER_BUMPS.len(),
            max: MAX_BUMPS,
        })?;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use dao_core::preset::ARC_PUSH;

    #[test]
    fn arc_controls_have_the_documented_magnitude_and_mirror() {
        let s = paper(&PaperOptions { grid: 5, steps: 4, ..Default::default() }).unwrap();
        let (u1, u2) = (&s.vehicles[0].controls.0, &s.vehicles[1].controls.0);
        assert_eq!(u1.len(), 8);
        for k in 0..4 {
            assert!(((u1[2 * k].powi(2) + u1[2 * k + 1].powi(2)).sqrt() - ARC_PUSH).abs() < 1e-15);
            assert_eq!((u1[2 * k], u1[2 * k + 1]), (u2[2 * k + 1], u2[2 * k]));
        }
        assert_eq!(s.grid.spacing, [25.0, 25.0]);
        assert!(paper(&PaperOptions { grid: 1, ..Default::default() }).is_err());
    }

    /// The explicit form is the same `f64` problem: the same `J` and gradient bits.
    #[test]
    fn the_explicit_form_evaluates_to_the_same_bits() {
        let bumps = paper(&PaperOptions { grid: 21, steps: 12, ..Default::default() }).unwrap();
        let cells = explicit(&bumps).unwrap();
        assert!(matches!(&cells.field.p0, CellSpec::Explicit(v) if v.0.len() == 21 * 21));
        let evaluate = |s: &HostScenario| {
            let bytes = crate::format::scenario::to_postcard(s).unwrap();
            let mut session = crate::session::Session::<f64>::load(&bytes).unwrap();
            let u = session.initial_copy().unwrap();
            session.evaluation(&u).unwrap()
        };
        let (a, b) = (evaluate(&bumps), evaluate(&cells));
        assert_eq!(a.cost.to_bits(), b.cost.to_bits());
        assert!(a.cost > 0.0);
        assert_eq!(a.gradient, b.gradient);
    }

    #[test]
    fn the_targeting_preset_round_trips_through_its_json() {
        let (s, e) = targeting(&TargetingOptions::default()).unwrap();
        assert_eq!((s.horizon.steps, s.horizon.forecast), (60, 140));
        let text = crate::format::ensemble::to_json(&s, Some(&e), None).unwrap();
        let (back, ensemble) = crate::format::ensemble::from_json(&text).unwrap();
        assert_eq!(back, s);
        assert_eq!(ensemble, Some(e));
        crate::format::scenario::encode_checked(&s, "preset targeting").unwrap();
        let CellSpec::Explicit(t) = &s.field.t else { panic!("t is given cell by cell") };
        // The box [80, 95] x [35, 65] on a 2.5 grid: 7 x 13 cells.
        assert_eq!(t.0.iter().filter(|w| **w == 1.0).count(), 7 * 13);
        assert!(targeting(&TargetingOptions { members: 1, ..Default::default() }).is_err());
        assert!(targeting(&TargetingOptions { steps: 0, ..Default::default() }).is_err());
    }
}

//! The bridge from a host scenario to the float64 dense reference: every wire feature
//! (dynamics, sensors, schedules, penalties, full `Qu`, fixed sensors, logistic growth) mapped
//! to the reference's own description of it, with per-cell values computed here in f64 from the
//! scenario's parametric description, never through dao-core's evaluation.

use dao_core::scenario::{CellSpec, DynamicsSpec, RunningSpec, ScheduleSpec, SensorSpec, TerminalSpec, VehicleSpec};
use dao_reference as reference;
use nalgebra::{DMatrix, DVector};

use dao_engine::format::float_vec::FloatVec;
use dao_engine::format::scenario::HostScenario;

/// Per-cell values of a quantity, computed here in f64 from the scenario's description.
fn cell_values(spec: &CellSpec<FloatVec>, positions: &[[f64; 2]]) -> Vec<f64> {
    match spec {
        CellSpec::Uniform(v) => vec![*v; positions.len()],
        CellSpec::Bumps { base, bumps } => positions
            .iter()
            .map(|z| {
                bumps.iter().fold(*base, |acc, b| {
                    let d2 = (z[0] - b.center[0]).powi(2) + (z[1] - b.center[1]).powi(2);
                    acc + b.amplitude * (-d2 / (2.0 * b.width * b.width)).exp()
                })
            })
            .collect(),
        CellSpec::Explicit(v) => v.0.clone(),
    }
}

/// The reference's schedule of a wire schedule (steps `k` with `k % period == offset % period`,
/// or the listed steps; only steps 1..=K ever measure).
fn reference_schedule(spec: &ScheduleSpec) -> reference::Result<reference::Schedule> {
    match spec {
        ScheduleSpec::Every { period, offset } => {
            reference::Schedule::every(usize::from(*period), usize::from(*offset))
        }
        ScheduleSpec::Steps(list) => Ok(reference::Schedule::steps(list.iter().map(|&k| usize::from(k)))),
    }
}

/// The reference's sensor model of a wire sensor.
fn reference_sensor(spec: &SensorSpec) -> reference::Result<reference::SensorModel> {
    match *spec {
        SensorSpec::Camera { beta, eps } => reference::SensorModel::camera(beta, eps),
        SensorSpec::Probe { r0, sigma } => reference::SensorModel::probe(r0, sigma),
    }
}

/// The reference vehicle of a wire vehicle, with its controls `[k][component]` (missing
/// controls are zero).
fn reference_vehicle(
    v: &VehicleSpec<FloatVec>,
    steps: usize,
) -> reference::Result<(reference::Vehicle, Vec<Vec<f64>>)> {
    use reference::{RunningCost, TerminalCost};
    let (dynamics, position) = match &v.dynamics {
        DynamicsSpec::PointMass { dt } => (reference::Dynamics::point_mass_drag(*dt)?, [0, 2]),
        DynamicsSpec::Unicycle { dt } => (reference::Dynamics::unicycle(*dt)?, [0, 1]),
        DynamicsSpec::Linear { state_dim, control_dim, f, g, position } => {
            let (nq, nu) = (usize::from(*state_dim), usize::from(*control_dim));
            if f.len() != nq * nq || g.len() != nq * nu {
                return Err(reference::RefError::Size("linear dynamics matrices".into()));
            }
            let fm = DMatrix::from_row_slice(nq, nq, f);
            let gm = DMatrix::from_row_slice(nq, nu, g);
            (reference::Dynamics::linear(fm, gm)?, [usize::from(position[0]), usize::from(position[1])])
        }
    };
    let nu = dynamics.control_dim();
    if v.control_weight.len() != nu * nu {
        return Err(reference::RefError::Size("control weight".into()));
    }
    let qu = DMatrix::from_row_slice(nu, nu, &v.control_weight);
    let q0 = DVector::from_column_slice(&v.initial);
    let mut vehicle = reference::Vehicle::new(dynamics, q0, position, reference_sensor(&v.sensor)?)?
        .with_control_weight(qu)
        .with_schedule(reference_schedule(&v.schedule)?);
    for p in &v.penalties.running {
        vehicle = vehicle.with_running(match p {
            RunningSpec::Quadratic { weights, reference } => RunningCost::StateQuadratic {
                weight: DMatrix::from_diagonal(&DVector::from_column_slice(weights)),
                target: DVector::from_column_slice(reference),
            },
            RunningSpec::KeepIn { min, max, weight } => RunningCost::KeepIn { min: *min, max: *max, weight: *weight },
        });
    }
    for p in &v.penalties.terminal {
        vehicle = vehicle.with_terminal(match p {
            TerminalSpec::ReturnTo { point, weight } => TerminalCost::ReturnTo { point: *point, weight: *weight },
        });
    }
    let controls =
        (0..steps).map(|k| (0..nu).map(|c| v.controls.0.get(k * nu + c).copied().unwrap_or(0.0)).collect()).collect();
    Ok((vehicle, controls))
}

/// The reference problem and controls of a scenario: every wire feature (dynamics, sensors,
/// schedules, penalties, full `Qu`, fixed sensors, logistic growth) mapped to the reference's
/// own description of it.
pub fn reference_problem(s: &HostScenario) -> reference::Result<(reference::Problem, reference::Controls)> {
    let grid = reference::Grid::new(s.grid.nx as usize, s.grid.ny as usize, s.grid.origin, s.grid.spacing)?;
    let positions = grid.positions();
    let f = &s.field;
    let field = reference::Field::diagonal(
        positions.clone(),
        &cell_values(&f.a, &positions),
        &cell_values(&f.w, &positions),
        &cell_values(&f.p0, &positions),
        &cell_values(&f.t, &positions),
    )?;
    let steps = s.horizon.steps as usize;
    let mut vehicles = Vec::new();
    let mut controls = Vec::new();
    for v in &s.vehicles {
        let (vehicle, u) = reference_vehicle(v, steps)?;
        vehicles.push(vehicle);
        controls.push(u);
    }
    let fixed = s
        .fixed_sensors
        .iter()
        .map(|fs| {
            Ok(reference::FixedSensor {
                position: fs.position,
                model: reference_sensor(&fs.sensor)?,
                schedule: reference_schedule(&fs.schedule)?,
            })
        })
        .collect::<reference::Result<Vec<_>>>()?;
    let mut problem = reference::Problem::new(field, steps, s.horizon.forecast as usize, vehicles, fixed)?;
    if let Some(g) = &f.growth {
        let estimate = cell_values(&g.estimate, &positions);
        problem = problem.with_growth(reference::Growth { gamma: g.gamma, kappa: g.kappa, estimate })?;
    }
    Ok((problem, controls))
}

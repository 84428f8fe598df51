//! The paper's generalisations (its section IV) and its future work (section VI), each checked
//! alone against central finite differences in f64, then all mixed in one problem:
//! vehicle penalties, a heterogeneous fleet with a probe sensor, nonlinear (unicycle) dynamics,
//! a logistically growing field, routine (fixed) sensors, and measurement schedules.

use dao_core::controls::Controls;
use dao_core::cost::{Running, Terminal};
use dao_core::dynamics::{Control, Dynamics, Linear, State, Unicycle};
use dao_core::field::{Bump, CellValue, Field, Growth};
use dao_core::grid::Grid;
use dao_core::problem::Problem;
use dao_core::sensor::{FixedSensor, Schedule, Sensor};
use dao_core::sweep::Maps;
use dao_core::vehicle::Vehicle;
use dao_core::workspace::Workspace;
use dao_tests::Rng;

const STEPS: usize = 12;
type P = Problem<'static, f64, 4>;
type U = Controls<f64, 4, 16>;

fn field() -> Field<'static, f64> {
    let mut bumps = heapless::Vec::new();
    bumps.push(Bump { amplitude: 2.0, center: [2.0, 6.0], width: 2.5 }).unwrap();
    bumps.push(Bump { amplitude: 1.0, center: [6.0, 2.0], width: 1.5 }).unwrap();
    let mut tb = heapless::Vec::new();
    tb.push(Bump { amplitude: 1.5, center: [5.0, 5.0], width: 2.0 }).unwrap();
    Field {
        a: CellValue::Uniform(1.01),
        w: CellValue::Uniform(0.01),
        p0: CellValue::Bumps { base: 0.5, bumps },
        t: CellValue::Bumps { base: 0.2, bumps: tb },
    }
}

fn point_mass(x: f64, y: f64, sensor: Sensor<f64>) -> Vehicle<f64> {
    let d = Dynamics::Linear(Linear::point_mass_with_drag(0.8).unwrap());
    Vehicle::new(d, sensor, State::new(x, 0.1, y, -0.1), 1.0)
}

fn problem(fleet: Vec<Vehicle<f64>>) -> P {
    let grid = Grid::new(7, 9, [0.0, 0.0], [1.0, 1.0]).unwrap();
    Problem::new(grid, field(), STEPS, STEPS + 4, heapless::Vec::from_slice(&fleet).unwrap()).unwrap()
}

fn controls(p: &P, seed: u64) -> U {
    let mut r = Rng::new(seed);
    let mut u = U::zeros(p.fleet().len(), STEPS).unwrap();
    for v in 0..p.fleet().len() {
        for k in 0..STEPS {
            u.set(v, k, Control::new(r.range(-0.4, 0.4), r.range(-0.4, 0.4))).unwrap();
        }
    }
    u
}

/// Worst relative error of the adjoint gradient against central differences, over components
/// larger than 1e-3 of the largest (smaller ones are compared against that floor).
fn gradient_error(p: &P, u: &U) -> f64 {
    let mut ws = Box::new(Workspace::<f64, 4, 16, 4>::new());
    let mut grad = U::empty();
    ws.gradient(p, u, &mut grad, Maps::default()).unwrap();
    let scale = grad.max_abs();
    assert!(scale > 0.0);
    let mut worst = 0.0f64;
    for v in 0..p.fleet().len() {
        for k in 0..STEPS {
            for c in 0..p.fleet()[v].dynamics.control_dim() {
                let h = 1e-5;
                let mut plus = u.clone();
                let mut e = plus.get(v, k).unwrap();
                e[c] += h;
                plus.set(v, k, e).unwrap();
                let mut minus = u.clone();
                let mut e = minus.get(v, k).unwrap();
                e[c] -= h;
                minus.set(v, k, e).unwrap();
                let jp = ws.evaluate(p, &plus, Maps::default()).unwrap().total;
                let jm = ws.evaluate(p, &minus, Maps::default()).unwrap().total;
                let fd = (jp - jm) / (2.0 * h);
                let ad = grad.get(v, k).unwrap()[c];
                worst = worst.max((fd - ad).abs() / ad.abs().max(1e-3 * scale));
            }
        }
    }
    worst
}

fn assert_gradient(name: &str, p: &P, seed: u64) {
    let err = gradient_error(p, &controls(p, seed));
    println!("{name}: worst relative finite-difference error {err:.2e}");
    assert!(err < 1e-6, "{name}: {err:e}");
}

#[test]
fn vehicle_penalties() {
    let mut v = point_mass(1.0, 2.0, Sensor::camera(0.5, 0.01));
    v.control_weight[(0, 1)] = 0.4;
    v.control_weight[(1, 0)] = 0.4;
    let speed = State::new(0.0, 3.0, 0.0, 3.0);
    v.penalties.running.push(Running::Quadratic { weights: speed, reference: State::zeros() }).unwrap();
    // A small rectangle the random controls leave, so the penalty is active.
    v.penalties.running.push(Running::KeepIn { min: [0.5, 1.5], max: [2.0, 2.5], weight: 4.0 }).unwrap();
    v.penalties.terminal.push(Terminal::ReturnTo { point: [0.0, 0.0], weight: 2.0 }).unwrap();
    assert_gradient("penalties", &problem(vec![v]), 1);
}

#[test]
fn heterogeneous_fleet_with_a_probe() {
    let camera = point_mass(1.0, 2.0, Sensor::camera(0.5, 0.01));
    let probe = point_mass(5.0, 6.0, Sensor::probe(0.05, 2.0));
    // A single integrator: two states (the position), control = velocity.
    let lin = Linear::new(&[1.0, 0.0, 0.0, 1.0], &[0.5, 0.0, 0.0, 0.5], 2, 2, [0, 1]).unwrap();
    let small = Vehicle::new(Dynamics::Linear(lin), Sensor::probe(0.1, 3.0), State::new(3.0, 4.0, 0.0, 0.0), 2.0);
    assert_gradient("heterogeneous fleet", &problem(vec![camera, probe, small]), 2);
}

#[test]
fn unicycle_dynamics() {
    let d = Dynamics::Unicycle(Unicycle { dt: 0.5 });
    let v = Vehicle::new(d, Sensor::camera(0.5, 0.01), State::new(2.0, 3.0, 0.4, 0.8), 1.0);
    assert_gradient("unicycle", &problem(vec![v, point_mass(5.0, 5.0, Sensor::camera(1.0, 0.1))]), 3);
}

#[test]
fn logistically_growing_field() {
    let v = point_mass(2.0, 3.0, Sensor::camera(0.5, 0.01));
    let mut bumps = heapless::Vec::new();
    bumps.push(Bump { amplitude: 3.0, center: [3.0, 4.0], width: 2.0 }).unwrap();
    let growth = Growth { gamma: 0.15, kappa: 4.0, estimate: CellValue::Bumps { base: 0.5, bumps } };
    let p = problem(vec![v]).with_growth(growth).unwrap();
    assert_gradient("logistic field", &p, 4);
}

#[test]
fn routine_sensors_and_schedules() {
    let mut v = point_mass(2.0, 3.0, Sensor::camera(0.5, 0.01));
    v.schedule = Schedule::Every { period: 3, offset: 1 };
    let mut w = point_mass(5.0, 6.0, Sensor::probe(0.05, 2.0));
    w.schedule = Schedule::Steps(heapless::Vec::from_slice(&[2, 3, 7, 12]).unwrap());
    let fixed = heapless::Vec::from_slice(&[
        FixedSensor { position: [1.0, 7.0], sensor: Sensor::camera(0.3, 0.01), schedule: Schedule::default() },
        FixedSensor {
            position: [6.0, 1.0],
            sensor: Sensor::probe(0.02, 1.5),
            schedule: Schedule::Every { period: 2, offset: 0 },
        },
    ])
    .unwrap();
    let p = problem(vec![v, w]).with_fixed_sensors(fixed).unwrap();
    assert_gradient("routine sensors and schedules", &p, 5);
}

#[test]
fn schedule_with_interval_one_is_the_plain_algorithm_exactly() {
    let plain =
        problem(vec![point_mass(2.0, 3.0, Sensor::camera(0.5, 0.01)), point_mass(4.0, 1.0, Sensor::probe(0.1, 2.0))]);
    let mut fleet: Vec<_> = plain.fleet().to_vec();
    fleet[0].schedule = Schedule::Every { period: 1, offset: 5 };
    fleet[1].schedule = Schedule::Steps(heapless::Vec::from_slice(&(1..=12).collect::<Vec<u16>>()).unwrap());
    let every = problem(fleet);
    let u = controls(&plain, 6);
    let mut ws = Box::new(Workspace::<f64, 4, 16, 4>::new());
    let (mut g1, mut g2) = (U::empty(), U::empty());
    let a = ws.gradient(&plain, &u, &mut g1, Maps::default()).unwrap();
    let b = ws.gradient(&every, &u, &mut g2, Maps::default()).unwrap();
    assert_eq!(a.total.to_bits(), b.total.to_bits());
    assert_eq!(g1, g2);
    // And a sparser schedule measures less, so it leaves more uncertainty.
    let mut fleet: Vec<_> = plain.fleet().to_vec();
    fleet[0].schedule = Schedule::Every { period: 3, offset: 0 };
    let sparse = ws.evaluate(&problem(fleet), &u, Maps::default()).unwrap();
    assert!(sparse.trace > a.trace);
}

#[test]
fn everything_mixed() {
    // Three vehicles of two kinds, two sensor kinds, a routine sensor, a schedule with M = 3,
    // a keep-in penalty and a terminal penalty, on a growing field.
    let mut drone = point_mass(1.0, 1.0, Sensor::camera(0.5, 0.01));
    drone.penalties.running.push(Running::KeepIn { min: [0.0, 0.0], max: [3.0, 3.0], weight: 3.0 }).unwrap();
    let mut second = point_mass(6.0, 7.0, Sensor::camera(1.0, 0.05));
    second.schedule = Schedule::Every { period: 3, offset: 2 };
    let mut boat = Vehicle::new(
        Dynamics::Unicycle(Unicycle { dt: 0.5 }),
        Sensor::probe(0.05, 2.0),
        State::new(4.0, 4.0, 1.0, 0.5),
        1.0,
    );
    boat.penalties.terminal.push(Terminal::ReturnTo { point: [4.0, 4.0], weight: 1.0 }).unwrap();
    let fixed = heapless::Vec::from_slice(&[FixedSensor {
        position: [3.0, 8.0],
        sensor: Sensor::camera(0.2, 0.01),
        schedule: Schedule::Every { period: 3, offset: 0 },
    }])
    .unwrap();
    let growth = Growth { gamma: 0.1, kappa: 3.0, estimate: CellValue::Uniform(1.0) };
    let p = problem(vec![drone, second, boat]).with_fixed_sensors(fixed).unwrap().with_growth(growth).unwrap();
    assert_gradient("everything mixed", &p, 7);
}

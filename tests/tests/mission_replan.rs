//! The receding-horizon step (`dao_core::mission`) on a small fleet: the first plan, execution
//! with the filter, replanning from the filter's state and the actual states, zero-budget
//! replanning, a lost vehicle, a growing field and errors that change nothing.

// Cell loops index several per-cell arrays (filter, map, truth, dense matrices) by one cell
// number on purpose.
#![allow(clippy::needless_range_loop)]

use dao_core::controls::Controls;
use dao_core::dynamics::{CONTROL_CAP, Control, Dynamics, Linear, State};
use dao_core::error::Error;
use dao_core::field::{CellValue, Field, Growth};
use dao_core::filter::Filter;
use dao_core::grid::Grid;
use dao_core::mission::{Mission, MissionSettings, Verification};
use dao_core::optimize::{Settings, Silent, Status};
use dao_core::plan::{Outcome, Planner};
use dao_core::problem::Problem;
use dao_core::sensor::{FixedSensor, Schedule, Sensor};
use dao_core::sweep::Maps;
use dao_core::vehicle::Vehicle;
use dao_core::workspace::Workspace;
use heapless::Vec as HVec;

const NV: usize = 3;
const NK: usize = 16;

type TestPlanner = Planner<f64, NV, NK, 4, 4>;
type TestMission = Mission<f64, NV, NK>;

/// Three camera point masses on a 21 x 21 grid over [0, 20]^2, `K = 10`, forecast `forecast`,
/// and a fixed camera on a list of steps.
fn base(forecast: usize) -> Problem<'static, f64, NV> {
    let grid = Grid::square(21, 20.0).unwrap();
    let field = Field {
        a: CellValue::Uniform(1.01f64.sqrt()),
        w: CellValue::Uniform(0.002),
        p0: CellValue::Uniform(1.0),
        t: CellValue::Uniform(1.0),
    };
    let dynamics = Dynamics::Linear(Linear::point_mass_with_drag(1.0).unwrap());
    let starts = [(1.0, 1.0), (10.0, 1.0), (19.0, 1.0)];
    let fleet = starts
        .iter()
        .map(|(x, y)| Vehicle::new(dynamics, Sensor::camera(1.0, 0.01), State::new(*x, 0.0, *y, 0.0), 1.0))
        .collect::<HVec<_, NV>>();
    let fixed = FixedSensor {
        position: [10.0, 18.0],
        sensor: Sensor::camera(2.0, 0.1),
        schedule: Schedule::Steps(HVec::from_slice(&[3, 7, 12]).unwrap()),
    };
    Problem::new(grid, field, 10, forecast, fleet)
        .unwrap()
        .with_fixed_sensors(HVec::from_slice(&[fixed]).unwrap())
        .unwrap()
}

/// Every vehicle pushes north, spreading a little.
fn initial(vehicles: usize, steps: usize) -> Controls<f64, NV, NK> {
    let mut c = Controls::zeros(vehicles, steps).unwrap();
    for v in 0..vehicles {
        for k in 0..steps {
            c.set(v, k, Control::new(0.1 * (v as f64 - 1.0), 0.3)).unwrap();
        }
    }
    c
}

/// A budget of `n` polls.
fn polls(n: usize) -> impl FnMut() -> bool {
    let mut count = 0;
    move || {
        count += 1;
        count > n
    }
}

/// Executes the present window: moves every flying vehicle by its planned control (no
/// disturbance), then predicts and assimilates (positions only) each step.
fn execute(
    mission: &mut TestMission,
    base: &Problem<'_, f64, NV>,
    filter: &mut Filter<'_, f64>,
    states: &mut [State<f64>],
) {
    for s in mission.window() {
        for &v in mission.vehicles() {
            let u = mission.control(v, s).unwrap();
            states[v] = base.fleet()[v].dynamics.step(&states[v], &u);
        }
        filter.predict(base).unwrap();
        let sources: HVec<_, 8> = mission.sources(base, s + 1, states).unwrap();
        filter.assimilate_variance(base, &sources).unwrap();
        mission.advance(1).unwrap();
    }
}

fn bits(c: &Controls<f64, NV, NK>, v: usize) -> Vec<[u64; CONTROL_CAP]> {
    c.vehicle(v).iter().map(|e| e.map(f64::to_bits)).collect()
}

/// `plan`'s row `v` shifted by `m` with the last control repeated, over `steps` steps, written
/// out here independently of `Controls::shift`.
fn shifted_row(plan: &Controls<f64, NV, NK>, v: usize, m: usize, steps: usize) -> Vec<[u64; CONTROL_CAP]> {
    let row = plan.vehicle(v);
    (0..steps).map(|k| row[(k + m).min(row.len() - 1)].map(f64::to_bits)).collect()
}

/// Replanning with a budget that is used up at once returns the previous plan shifted by the
/// executed steps, bit for bit: with a rolling window (the horizon stays K = 10) and with a
/// fixed verification time (the horizon shrinks to F - s = 8) under actuator limits.
#[test]
fn zero_budget_replanning_returns_the_shifted_plan() {
    for (verification, forecast, steps, limits) in
        [(Verification::Rolling, 10, 24, None), (Verification::Fixed, 12, 12, Some([0.6; CONTROL_CAP]))]
    {
        let base = base(forecast);
        let limits = [limits; NV];
        let mut planner = Box::new(TestPlanner::new());
        let mut mission = TestMission::new();
        let settings = MissionSettings { steps, replan_every: 4, verification };
        mission.start(&base, settings, &initial(3, 10)).unwrap();
        let (mut e, mut p) = (vec![0.0; 441], vec![0.0; 441]);
        let mut filter = Filter::prior(&base, &mut e, &mut p).unwrap();
        let mut states: Vec<State<f64>> = base.fleet().iter().map(|v| v.initial).collect();

        let problem = mission.problem(&base, &filter, &states).unwrap();
        let first: Outcome<f64, 8> =
            mission.replan(&mut planner, &problem, &limits, &Settings::default(), &mut polls(30), &mut Silent).unwrap();
        assert!(first.cost.total < first.initial.total);
        let plan0 = mission.plan().clone();
        execute(&mut mission, &base, &mut filter, &mut states);
        assert_eq!(mission.step(), 4);

        let problem = mission.problem(&base, &filter, &states).unwrap();
        let k = if verification == Verification::Rolling { 10 } else { 8 };
        assert_eq!((problem.steps(), problem.forecast()), (k, k));
        for j in [0, 220, 440] {
            assert_eq!(problem.field().p0.at(j, problem.grid().position(j)).unwrap(), filter.variance()[j]);
        }
        for (r, v) in problem.fleet().iter().enumerate() {
            assert_eq!(v.initial, states[r]);
        }
        let out: Outcome<f64, 8> =
            mission.replan(&mut planner, &problem, &limits, &Settings::default(), &mut || true, &mut Silent).unwrap();
        assert_eq!((out.report.status, out.report.iterations), (Status::Budget, 0));
        assert_eq!(out.cost, out.initial);
        assert_eq!((mission.plan().vehicles(), mission.plan().steps(), mission.plan_start()), (3, k, 4));
        for v in 0..3 {
            assert_eq!(bits(mission.plan(), v), shifted_row(&plan0, v, 4, k), "{verification:?}: vehicle {v}");
        }
    }
}

/// The section-3 identity after a replan: the problem made at mission step 4 (prior from the
/// filter, actual states, sensor schedules shifted by 4: a fixed sensor on mission steps 3, 7
/// and 12, a vehicle on every third step) predicts, cell for cell to 16 units in the last place,
/// the variances the filter reaches by flying its plan whole.
#[test]
fn flying_a_replanned_plan_gives_its_predicted_variances() {
    let mut base = base(10);
    let grid = *base.grid();
    let field = base.field().clone();
    let mut fleet: HVec<Vehicle<f64>, NV> = base.fleet().iter().cloned().collect();
    fleet[2].schedule = Schedule::Every { period: 3, offset: 1 };
    let fixed: HVec<FixedSensor<f64>, 8> = base.fixed_sensors().iter().cloned().collect();
    base = Problem::new(grid, field, 10, 10, fleet).unwrap().with_fixed_sensors(fixed).unwrap();
    let mut planner = Box::new(TestPlanner::new());
    let mut mission = TestMission::new();
    let settings = MissionSettings { steps: 24, replan_every: 4, verification: Verification::Rolling };
    mission.start(&base, settings, &initial(3, 10)).unwrap();
    let (mut e, mut p) = (vec![0.0; 441], vec![0.0; 441]);
    let mut filter = Filter::prior(&base, &mut e, &mut p).unwrap();
    let mut states: Vec<State<f64>> = base.fleet().iter().map(|v| v.initial).collect();
    let problem = mission.problem(&base, &filter, &states).unwrap();
    let _: Outcome<f64, 8> =
        mission.replan(&mut planner, &problem, &[], &Settings::default(), &mut polls(20), &mut Silent).unwrap();
    execute(&mut mission, &base, &mut filter, &mut states);

    let problem = mission.problem(&base, &filter, &states).unwrap();
    let _: Outcome<f64, 8> =
        mission.replan(&mut planner, &problem, &[], &Settings::default(), &mut polls(20), &mut Silent).unwrap();
    let mut ws = Box::new(Workspace::<f64, NV, NK, 1>::new());
    let mut map = vec![0.0; 441];
    let cost = ws.evaluate(&problem, mission.plan(), Maps { forecast: Some(&mut map), sensitivity: None }).unwrap();
    drop(problem);
    // Fly all ten steps of the new plan, not only its window.
    for s in 4..14 {
        for &v in mission.vehicles() {
            states[v] = base.fleet()[v].dynamics.step(&states[v], &mission.control(v, s).unwrap());
        }
        filter.predict(&base).unwrap();
        let sources: HVec<_, 8> = mission.sources(&base, s + 1, &states).unwrap();
        filter.assimilate_variance(&base, &sources).unwrap();
    }
    // The same recursion with the sensors' information summed in a different order (the sweep
    // folds the cameras into one fraction, docs/math.md section 5): equal to a few ulps.
    let u = f64::EPSILON / 2.0;
    for j in 0..441 {
        let (f, m) = (filter.variance()[j], map[j]);
        assert!((f - m).abs() <= 16.0 * u * m.abs(), "cell {j}: {f} vs {m}: {:.1} ulp", (f - m).abs() / (u * m.abs()));
    }
    let gap = (filter.weighted_variance(&base).unwrap() - cost.trace).abs() / cost.trace;
    assert!(gap < 1e-12, "{gap:e}");
}

/// A vehicle lost after the first window leaves the plan and the problem; the others start at
/// their actual states, replan without it (and improve on their shifted plan), keep their
/// scenario indices, and fly the mission to its end. Losing a sensor leaves more uncertainty.
#[test]
fn a_lost_vehicle_is_dropped_and_the_rest_replan() {
    let base = base(10);
    let mut planner = Box::new(TestPlanner::new());
    let mut mission = TestMission::new();
    let settings = MissionSettings { steps: 24, replan_every: 4, verification: Verification::Rolling };
    mission.start(&base, settings, &initial(3, 10)).unwrap();
    let (mut e, mut p) = (vec![0.0; 441], vec![0.0; 441]);
    let mut filter = Filter::prior(&base, &mut e, &mut p).unwrap();
    let mut states: Vec<State<f64>> = base.fleet().iter().map(|v| v.initial).collect();
    let problem = mission.problem(&base, &filter, &states).unwrap();
    let _: Outcome<f64, 8> =
        mission.replan(&mut planner, &problem, &[], &Settings::default(), &mut polls(30), &mut Silent).unwrap();
    let plan0 = mission.plan().clone();
    execute(&mut mission, &base, &mut filter, &mut states);

    // The cost of the shifted plan with the whole fleet, for comparison.
    let whole = {
        let mut keep = mission.clone();
        let problem = keep.problem(&base, &filter, &states).unwrap();
        let out: Outcome<f64, 8> =
            keep.replan(&mut planner, &problem, &[], &Settings::default(), &mut || true, &mut Silent).unwrap();
        out.initial
    };

    let stale = mission.problem(&base, &filter, &states).unwrap();
    mission.lose(1).unwrap();
    assert_eq!(mission.vehicles(), &[0, 2]);
    assert_eq!(mission.plan().vehicles(), 2);
    assert_eq!(mission.control(1, 4), None);
    assert_eq!(mission.control(2, 4), Some(mission.plan().get(1, 4).unwrap()));
    // A problem made before the loss no longer fits, and nothing changes.
    let before = mission.clone();
    let err =
        mission.replan::<4, 4, 8, _, _>(&mut planner, &stale, &[], &Settings::default(), &mut || true, &mut Silent);
    assert!(matches!(err, Err(Error::SizeMismatch { .. })));
    assert_eq!(mission, before);

    let problem = mission.problem(&base, &filter, &states).unwrap();
    assert_eq!(problem.fleet().len(), 2);
    assert_eq!((problem.fleet()[0].initial, problem.fleet()[1].initial), (states[0], states[2]));
    // Zero budget: the survivors' shifted rows.
    let mut frozen = mission.clone();
    let out: Outcome<f64, 8> =
        frozen.replan(&mut planner, &problem, &[], &Settings::default(), &mut || true, &mut Silent).unwrap();
    assert_eq!(bits(frozen.plan(), 0), shifted_row(&plan0, 0, 4, 10));
    assert_eq!(bits(frozen.plan(), 1), shifted_row(&plan0, 2, 4, 10));
    assert!(out.initial.trace > whole.trace, "two sensors leave more variance than three");
    // With a budget they improve on it.
    let out: Outcome<f64, 8> =
        mission.replan(&mut planner, &problem, &[], &Settings::default(), &mut polls(30), &mut Silent).unwrap();
    assert!(out.cost.total < out.initial.total, "{} vs {}", out.cost.total, out.initial.total);

    // Vehicle 1 no longer measures.
    let sources: HVec<_, 8> = mission.sources(&base, 5, &states).unwrap();
    assert_eq!(sources.len(), 2);

    // An error about a survivor names its scenario index.
    let mut broken = states.clone();
    broken[2][0] = f64::NAN;
    match mission.problem(&base, &filter, &broken) {
        Err(Error::NonFinite { at, .. }) => assert_eq!(at.vehicle, Some(2), "{at}"),
        other => panic!("expected a non-finite state, got {other:?}"),
    }

    // Fly to the end: the horizon shrinks to what is left of the mission.
    let mut horizons = Vec::new();
    while !mission.is_over() {
        if mission.replan_due() {
            let problem = mission.problem(&base, &filter, &states).unwrap();
            horizons.push(problem.steps());
            let _: Outcome<f64, 8> =
                mission.replan(&mut planner, &problem, &[], &Settings::default(), &mut polls(10), &mut Silent).unwrap();
        }
        execute(&mut mission, &base, &mut filter, &mut states);
    }
    assert_eq!(mission.step(), 24);
    assert_eq!(horizons, [10, 10, 8, 4]);
    assert!(mission.advance(1).is_err());
    assert!(mission.problem(&base, &filter, &states).is_err());
}

/// A growing field: the next problem linearises about the filter's estimate, and the plan's
/// forecast map with `F = K` is what the filter predicts for the variance when flown (the
/// logistic map's slope along the open-loop forecast, equal to the filter's own prediction when
/// no measurement moves the estimate: all sensors blind).
#[test]
fn a_growing_field_replans_about_the_filter_estimate() {
    let growth = Growth { gamma: 0.05, kappa: 4.0, estimate: CellValue::Uniform(1.0) };
    let mut blind = base(10);
    let grid = *blind.grid();
    let field = blind.field().clone();
    let fleet: HVec<Vehicle<f64>, NV> =
        blind.fleet().iter().map(|v| Vehicle { sensor: Sensor::camera(1e12, 1.0), ..v.clone() }).collect();
    blind = Problem::new(grid, field, 10, 10, fleet).unwrap().with_growth(growth).unwrap();
    let mut mission = TestMission::new();
    let settings = MissionSettings { steps: 20, replan_every: 5, verification: Verification::Rolling };
    mission.start(&blind, settings, &initial(3, 10)).unwrap();
    let (mut e, mut p) = (vec![0.0; 441], vec![0.0; 441]);
    let mut filter = Filter::prior(&blind, &mut e, &mut p).unwrap();
    assert!(filter.estimate().iter().all(|x| *x == 1.0));
    let mut states: Vec<State<f64>> = blind.fleet().iter().map(|v| v.initial).collect();
    execute(&mut mission, &blind, &mut filter, &mut states);
    let problem = mission.problem(&blind, &filter, &states).unwrap();
    let g = problem.growth().unwrap();
    assert_eq!(g.estimate, CellValue::Explicit(filter.estimate()));
    assert!(filter.estimate()[0] > 1.0, "the estimate grew");

    // Fly the warm start for K steps with the blind sensors: the filter's variances follow the
    // same linearisation as the sweep's forecast (to rounding: the information is 1e-12, not 0).
    let mut ws = Box::new(Workspace::<f64, NV, NK, 1>::new());
    let mut map = vec![0.0; 441];
    let mut plan = mission.plan().clone();
    plan.shift(5, dao_core::controls::Tail::RepeatLast);
    ws.evaluate(&problem, &plan, Maps { forecast: Some(&mut map), sensitivity: None }).unwrap();
    for _ in 0..10 {
        filter.predict(&blind).unwrap();
    }
    for j in 0..441 {
        let rel = (filter.variance()[j] - map[j]).abs() / map[j];
        assert!(rel < 1e-9, "cell {j}: {} vs {}", filter.variance()[j], map[j]);
    }
}

/// Errors of the mission's own bookkeeping leave it as it was.
#[test]
fn mission_errors_change_nothing() {
    let base = base(10);
    let mut mission = TestMission::new();
    let settings = MissionSettings { steps: 12, replan_every: 4, verification: Verification::Fixed };
    assert!(mission.start(&base, settings, &initial(2, 10)).is_err());
    assert!(mission.start(&base, MissionSettings { replan_every: 0, ..settings }, &initial(3, 10)).is_err());
    assert_eq!(mission, TestMission::new());
    mission.start(&base, settings, &initial(3, 10)).unwrap();
    let before = mission.clone();
    assert!(mission.advance(11).is_err());
    assert!(mission.lose(3).is_err());
    let (mut e, mut p) = (vec![0.0; 441], vec![0.0; 441]);
    let filter = Filter::prior(&base, &mut e, &mut p).unwrap();
    let states = vec![State::zeros(); 2];
    assert!(matches!(mission.problem(&base, &filter, &states), Err(Error::SizeMismatch { .. })));
    assert_eq!(mission, before);
}

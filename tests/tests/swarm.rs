//! Host storage sized by the scenario: the host's growing layout gives the bits of the fixed
//! layout, and a fleet far past any device's capacity (40 vehicles over 10,000 steps) plans.

use dao_core::controls::Controls;
use dao_core::dynamics::{Control, Dynamics, Linear, State};
use dao_core::field::{CellValue, Field};
use dao_core::grid::Grid;
use dao_core::optimize::{Settings, Silent, Unlimited};
use dao_core::plan::Outcome;
use dao_core::preset::{Prior, arc_controls, paper};
use dao_core::problem::{Problem, ProblemIn};
use dao_core::sensor::Sensor;
use dao_core::storage::{Fixed, List};
use dao_core::sweep::Maps;
use dao_core::vehicle::Vehicle;
use dao_engine::capacity::{Grown, HostControls, HostProblem};
use dao_engine::grown::GrownList;
use dao_engine::parallel::{Parallel, ParallelEvaluator};
use dao_engine::plan::HostSearch;

/// The same problem with its fleet in a growing list.
fn grown<'a>(p: &Problem<'a, f64, 2>) -> HostProblem<'a, f64> {
    let mut fleet = <GrownList<Vehicle<f64>> as List<_>>::EMPTY;
    for v in p.fleet() {
        fleet.push(v.clone(), "vehicles").unwrap();
    }
    ProblemIn::new(*p.grid(), p.field().clone(), p.steps(), p.forecast(), fleet).unwrap()
}

/// `J`, the gradient and the forecast map of the paper's arc (41 x 41 cells, four bands, the last
/// partial; `K = 120`) have the same bits in fixed arrays and in the host's run-time storage.
#[test]
fn the_growing_layout_gives_the_fixed_layouts_bits() {
    let fixed: Problem<'static, f64, 2> = paper(Prior::Bumps, 0.1, 41, 120).unwrap();
    let host = grown(&fixed);
    let mut u = Controls::<f64, 2, 120>::empty();
    arc_controls(120, &mut u).unwrap();
    let mut v = HostControls::<f64>::empty();
    arc_controls(120, &mut v).unwrap();
    for threads in [1, 2] {
        let (mut ga, mut gb) = (Controls::<f64, 2, 120>::empty(), HostControls::<f64>::empty());
        let (mut ma, mut mb) = (vec![0.0; 41 * 41], vec![0.0; 41 * 41]);
        let mut a = Parallel::<f64, Fixed<2, 120>, 8>::new(threads);
        let ja = a.run(&fixed, &u, Some(&mut ga), Maps { forecast: Some(&mut ma), sensitivity: None }).unwrap();
        let mut b = Parallel::<f64, Grown, 8>::new(threads);
        let jb = b.run(&host, &v, Some(&mut gb), Maps { forecast: Some(&mut mb), sensitivity: None }).unwrap();
        assert_eq!(ja.total.to_bits(), jb.total.to_bits(), "threads {threads}");
        for i in 0..2 {
            let (x, y): (Vec<u64>, Vec<u64>) = (
                ga.vehicle(i).iter().flatten().map(|g| g.to_bits()).collect(),
                gb.vehicle(i).iter().flatten().map(|g| g.to_bits()).collect(),
            );
            assert_eq!(x, y, "vehicle {i}, threads {threads}");
        }
        assert!(ma.iter().zip(&mb).all(|(p, q)| p.to_bits() == q.to_bits()));
    }
}

/// Peak resident memory of this process, in KiB (Linux's `VmHWM`).
fn peak_kib() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

/// 40 point-mass drones with cameras over 10,000 steps on a 21 x 21 grid: far past the 16
/// vehicles and 4,096 steps the host was once compiled for. Two L-BFGS iterations lower `J`
/// and the plan has the scenario's shape.
#[test]
fn forty_vehicles_over_ten_thousand_steps_plan() {
    const VEHICLES: usize = 40;
    const STEPS: usize = 10_000;
    let grid = Grid::square(21, 100.0).unwrap();
    let field = Field {
        a: CellValue::Uniform(1.0005),
        w: CellValue::Uniform(0.0),
        p0: CellValue::Uniform(1.0),
        t: CellValue::Uniform(1.0),
    };
    let dynamics = Dynamics::Linear(Linear::point_mass_with_drag(1.0).unwrap());
    let mut fleet = <GrownList<Vehicle<f64>> as List<_>>::EMPTY;
    for i in 0..VEHICLES {
        let (x, y) = (5.0 + 2.0 * i as f64, 50.0);
        let start = State::new(x, y, 0.0, 0.0);
        let vehicle = Vehicle::new(dynamics, Sensor::camera(0.1, 0.001), start, 1.0);
        fleet.push(vehicle, "vehicles").unwrap();
    }
    let problem: HostProblem<'_, f64> = ProblemIn::new(grid, field, STEPS, STEPS, fleet).unwrap();
    let mut initial = HostControls::<f64>::zeros(VEHICLES, STEPS).unwrap();
    for i in 0..VEHICLES {
        for k in 0..STEPS {
            initial.set(i, k, Control::new(0.0, if i % 2 == 0 { 0.01 } else { -0.01 })).unwrap();
        }
    }
    let mut engine = Parallel::<f64, Grown, 8>::new(2);
    let mut search = Box::new(HostSearch::<f64>::new());
    let mut settings = Settings { pairs: Some(4), ..Settings::default() };
    settings.stopping.max_iterations = 2;
    let mut evaluator = ParallelEvaluator { problem: &problem, parallel: &mut engine };
    let outcome: Outcome<f64, 8> =
        search.run(&mut evaluator, &initial, &[], &settings, &mut Unlimited, &mut Silent).unwrap();
    assert!(outcome.cost.total < outcome.initial.total, "{:?}", outcome.cost);
    assert_eq!((search.best().vehicles(), search.best().steps()), (VEHICLES, STEPS));
    if let Some(kib) = peak_kib() {
        eprintln!("40 x 10,000: J {} -> {}, peak RSS {kib} KiB", outcome.initial.total, outcome.cost.total);
    }
}

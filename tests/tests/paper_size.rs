//! The paper-size problem (101 x 101 cells, K = 300, two vehicles) evaluates with the workspace
//! whose memory the core documents, in both precisions, and shape errors are reported.

use dao_core::Error;
use dao_core::controls::Controls;
use dao_core::preset::{Prior, arc_controls, paper};
use dao_core::problem::Problem;
use dao_core::sweep::Maps;
use dao_core::workspace::Workspace;

/// The paper example's capacities: 2 vehicles, 300 steps, 10,201 cells.
type PaperProblem<T> = Problem<'static, T, 2>;

#[test]
fn paper_example_runs_in_the_documented_workspace() {
    let p32: PaperProblem<f32> = paper(Prior::Bumps, 0.1, 101, 300).unwrap();
    let p64: PaperProblem<f64> = paper(Prior::Bumps, 0.1, 101, 300).unwrap();
    // 110,440 bytes in f32 (see the dao_core::workspace docs and their size_of test).
    let mut w32 = Box::new(Workspace::<f32, 2, 300, 8>::new());
    let mut w64 = Box::new(Workspace::<f64, 2, 300, 8>::new());
    let (mut u32_, mut u64_) = (Controls::empty(), Controls::empty());
    arc_controls(300, &mut u32_).unwrap();
    arc_controls(300, &mut u64_).unwrap();
    let (mut g32, mut g64) = (Controls::empty(), Controls::empty());
    let mut forecast = vec![0.0f64; 10_201];
    let mut sens = vec![0.0f64; 10_201];
    let maps = Maps { forecast: Some(&mut forecast), sensitivity: Some(&mut sens) };
    let c64 = w64.gradient(&p64, &u64_, &mut g64, maps).unwrap();
    let c32 = w32.gradient(&p32, &u32_, &mut g32, Maps::default()).unwrap();
    assert!((f64::from(c32.total) - c64.total).abs() < 1e-4 * c64.total);
    let trace: f64 = forecast.iter().sum(); // t = 1
    assert!((trace - c64.trace).abs() < 1e-10 * trace);
    // Every cell's forecast variance is below its prior grown over F steps (measurements only
    // remove uncertainty), and the sensitivity dJ/dp0 = prod a^2 c^2 is positive.
    assert!(sens.iter().all(|s| *s > 0.0 && *s <= 1.01f64.powi(300) * (1.0 + 1e-12)));
    let dominant = g64.max_abs();
    for k in 0..300 {
        for v in 0..2 {
            let (a, b) = (g32.get(v, k).unwrap(), g64.get(v, k).unwrap());
            for c in 0..2 {
                assert!((f64::from(a[c]) - b[c]).abs() < 2e-3 * dominant, "step {k} vehicle {v}");
            }
        }
    }
}

#[test]
fn shape_and_capacity_errors_are_reported() {
    let p: Problem<'static, f64, 2> = paper(Prior::Uniform, 0.1, 21, 40).unwrap();
    let mut ws = Box::new(Workspace::<f64, 2, 30, 4>::new());
    let u = Controls::<f64, 2, 30>::zeros(2, 30).unwrap();
    assert_eq!(ws.evaluate(&p, &u, Maps::default()), Err(Error::Capacity { what: "steps", got: 40, max: 30 }));
    let mut ws = Box::new(Workspace::<f64, 2, 64, 4>::new());
    let u = Controls::<f64, 2, 64>::zeros(2, 39).unwrap();
    assert!(matches!(ws.evaluate(&p, &u, Maps::default()), Err(Error::SizeMismatch { expected: 40, got: 39, .. })));
    let mut u = Controls::<f64, 2, 64>::zeros(2, 40).unwrap();
    let mut short = vec![0.0; 10];
    let maps = Maps { forecast: Some(&mut short), sensitivity: None };
    assert!(matches!(ws.evaluate(&p, &u, maps), Err(Error::SizeMismatch { expected: 441, got: 10, .. })));
    u.set(1, 3, dao_core::dynamics::Control::new(f64::NAN, 0.0)).unwrap();
    let e = ws.evaluate(&p, &u, Maps::default()).unwrap_err();
    assert_eq!(e.to_string(), "vehicles[1].controls[6]: must be finite, got NaN");
    u.set(1, 3, dao_core::dynamics::Control::new(1e300, 0.0)).unwrap();
    assert_eq!(ws.evaluate(&p, &u, Maps::default()), Err(Error::NonFiniteResult { stage: "cost" }));
    assert!(matches!(p.grid().within(400), Err(Error::Capacity { what: "grid cells", got: 441, max: 400 })));
    assert!(matches!(paper::<f64, 1>(Prior::Uniform, 0.1, 21, 40), Err(Error::Capacity { what: "vehicles", .. })));
}

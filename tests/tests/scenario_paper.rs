//! The host's paper scenario, loaded through its postcard bytes like any scenario, is the same
//! problem as dao-core's `preset::paper` with `preset::arc_controls`: same `J` and gradient,
//! bit for bit, in f64. (In f32 they agree to f32 rounding only: the scenario carries the arc
//! controls and the spacing computed in f64 and rounded, the core preset computes them in f32.)

use dao_core::Real;
use dao_core::controls::Controls;
use dao_core::preset::{Prior, arc_controls, paper};
use dao_core::problem::Problem;
use dao_core::sweep::Maps;
use dao_core::workspace::Workspace;
use dao_engine::capacity::{HostControls, LANES};
use dao_engine::format::scenario;
use dao_engine::preset::{self, PaperOptions};
use dao_engine::session::Session;

/// `(J, trace, effort, gradient[vehicle][step])` of the core preset.
fn core_paper<T: Real, const NK: usize>(prior: Prior, beta: f64, g: usize) -> (T, T, T, Vec<Vec<[T; 2]>>) {
    let problem: Problem<'static, T, 2> = paper(prior, T::of_f64(beta), g, NK).unwrap();
    let mut u = Box::new(Controls::<T, 2, NK>::empty());
    arc_controls(NK, &mut u).unwrap();
    let mut grad = Box::new(Controls::<T, 2, NK>::empty());
    let mut ws = Box::new(Workspace::<T, 2, NK, LANES>::new());
    let c = ws.gradient(&problem, &u, &mut grad, Maps::default()).unwrap();
    let g =
        (0..2).map(|v| (0..NK).map(|k| [grad.get(v, k).unwrap()[0], grad.get(v, k).unwrap()[1]]).collect()).collect();
    (c.total, c.trace, c.effort, g)
}

/// The same numbers from the host's scenario, through JSON text and postcard bytes.
fn host_paper<T: Real>(prior: Prior, beta: f64, g: u32, steps: u32) -> (T, T, T, Vec<Vec<[T; 2]>>) {
    let s = preset::paper(&PaperOptions { prior, beta, grid: g, steps }).unwrap();
    let text = scenario::to_json(&s).unwrap();
    let bytes = scenario::to_postcard(&scenario::from_json(&text).unwrap()).unwrap();
    let mut ev = Session::<T>::load(&bytes).unwrap();
    let u = Box::new(ev.initial().clone());
    let mut grad = Box::new(HostControls::<T>::empty());
    let c = ev.gradient(&u, &mut grad).unwrap();
    let n = steps as usize;
    let g =
        (0..2).map(|v| (0..n).map(|k| [grad.get(v, k).unwrap()[0], grad.get(v, k).unwrap()[1]]).collect()).collect();
    (c.total, c.trace, c.effort, g)
}

#[test]
fn small_paper_scenarios_match_the_core_preset_bit_for_bit() {
    {
        for prior in [Prior::Uniform, Prior::Bumps, Prior::Sum] {
            for beta in [0.1, 1.0] {
                let host = host_paper::<f64>(prior, beta, 21, 40);
                let core = core_paper::<f64, 40>(prior, beta, 21);
                assert_eq!(host, core, "{prior:?}, beta {beta}");
                let host = host_paper::<f32>(prior, beta, 21, 40);
                let core = core_paper::<f32, 40>(prior, beta, 21);
                assert!((host.0 - core.0).abs() <= 1e-5 * core.0, "f32 J: {} vs {}", host.0, core.0);
                let flat = |g: &Vec<Vec<[f32; 2]>>| g.iter().flatten().flatten().copied().collect::<Vec<f32>>();
                let (h, c) = (flat(&host.3), flat(&core.3));
                let scale = c.iter().fold(0.0f32, |m, x| m.max(x.abs()));
                assert!(
                    h.iter().zip(&c).all(|(a, b)| (a - b).abs() <= 1e-4 * scale),
                    "f32 gradient: {prior:?}, beta {beta}"
                );
            }
        }
    }
}

#[test]
fn the_full_paper_scenario_matches_the_core_preset_bit_for_bit() {
    {
        let host = host_paper::<f64>(Prior::Bumps, 0.1, 101, 300);
        let core = core_paper::<f64, 300>(Prior::Bumps, 0.1, 101);
        assert_eq!(host.0.to_bits(), core.0.to_bits(), "J {} vs {}", host.0, core.0);
        assert_eq!(host, core);
        println!("paper J = {} (trace {}, effort {})", host.0, host.1, host.2);
    }
}

use dao_core::controls::Controls;
use dao_core::field::{CellValue, Field};
use dao_core::grid::Grid;
use dao_core::problem::Problem;
use dao_core::sensor::Sensor;
use dao_core::sweep::Partial;
use dao_core::vehicle::{Dynamics, Linear, State, Vehicle};
use dao_core::workspace::Workspace;
use dao_ensemble::{Ensemble, Factor, Maps};
use std::time::Instant;
fn cpu() -> f64 {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").unwrap();
    s.split_whitespace().next().unwrap().parse::<f64>().unwrap() / 1e6
}

fn main() {
    let threads: usize = std::env::args().nth(1).and_then(|s| s.parse().ok()).unwrap_or(1);
    let (g, k, m) = (101usize, 300usize, 32usize);
    let n = g * g;
    let grid = Grid::<f32, { 1 << 14 }>::square(g, 10.0).unwrap();
    let field = Field {
        a: CellValue::Uniform(1.0),
        w: CellValue::Uniform(0.0),
        p0: CellValue::Uniform(1.0),
        t: CellValue::Uniform(1.0),
    };
    let mut fleet = heapless::Vec::<Vehicle<f32>, 2>::new();
    for s in [[2.0f32, 2.0], [8.0, 8.0]] {
        let d = Dynamics::Linear(Linear::point_mass_with_drag(0.1).unwrap());
        let _ = fleet.push(Vehicle::new(d, Sensor::camera(0.1, 0.001), State::new(s[0], 0.0, s[1], 0.0), 1.0));
    }
    let problem = Problem::new(grid, field, k, k, fleet).unwrap();
    let mut x = 12345u64;
    let mut rnd = || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        ((x >> 11) as f64 / (1u64 << 53) as f64 - 0.5) as f32 * 0.3
    };
    let steps: Vec<f32> = (0..k * n * m).map(|_| rnd()).collect();
    let fc: Vec<f32> = (0..n * m).map(|_| rnd()).collect();
    let factor = Factor::new(n, m, k, steps, fc).unwrap();
    let mut ws = Box::new(Workspace::<f32, 2, 300, 1>::new());
    let mut total = Box::new(Partial::<f32, 2, 300>::new());
    let mut e =
        Ensemble::<f32, _, 2, { 1 << 14 }, 300, 1>::new(&problem, &factor, &mut ws, &mut total, threads).unwrap();
    let mut u = Controls::<f32, 2, 300>::zeros(2, k).unwrap();
    let mut grad = Controls::<f32, 2, 300>::empty();
    let _ = &mut u;
    let mut tj = vec![];
    let mut tg = vec![];
    for _ in 0..5 {
        let t = cpu();
        let c = e.run(&u, None, Maps::default()).unwrap();
        tj.push(cpu() - t);
        let t = cpu();
        let c2 = e.run(&u, Some(&mut grad), Maps::default()).unwrap();
        tg.push(cpu() - t);
        assert_eq!(c.total, c2.total);
    }
    tj.sort_by(|a, b| a.partial_cmp(b).unwrap());
    tg.sort_by(|a, b| a.partial_cmp(b).unwrap());
    println!("threads {threads}: J {:.1} ms, J+grad {:.1} ms (medians of 5)", tj[2], tg[2]);
}

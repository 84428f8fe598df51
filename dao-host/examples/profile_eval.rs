//! One evaluation of the paper example, for instruction counting under
//! `valgrind --tool=callgrind` (repeatable on a noisy machine, unlike wall time):
//!
//!     cargo build --release -p dao-host --example profile_eval
//!     valgrind --tool=callgrind target/release/examples/profile_eval f32 gradient
//!
//! Arguments: precision (`f32` or `f64`) and what to compute (`cost` or `gradient`).

use dao_core::Real;
use dao_core::controls::Controls;
use dao_core::preset::{Prior, arc_controls, paper};
use dao_core::problem::Problem;
use dao_core::sweep::Maps;
use dao_core::workspace::Workspace;

fn run<T: Real>(gradient: bool) -> Result<f64, dao_core::Error> {
    let problem: Problem<'static, T, 2> = paper(Prior::Bumps, T::of_f64(0.1), 101, 300)?;
    let mut ws = Box::new(Workspace::<T, 2, 300, 8>::new());
    let mut u = Controls::empty();
    arc_controls(300, &mut u)?;
    let mut g = Controls::empty();
    let cost = if gradient {
        ws.gradient(&problem, &u, &mut g, Maps::default())?
    } else {
        ws.evaluate(&problem, &u, Maps::default())?
    };
    Ok(cost.total.as_f64())
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let gradient = args.get(2).is_none_or(|a| a == "gradient");
    let result = match args.get(1).map(String::as_str) {
        Some("f64") => run::<f64>(gradient),
        _ => run::<f32>(gradient),
    };
    match result {
        Ok(j) => println!("J = {j}"),
        Err(e) => {
            eprintln!("profile_eval: {e}");
            std::process::exit(2);
        }
    }
}

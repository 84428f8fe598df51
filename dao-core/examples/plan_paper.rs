//! Plans the paper's example the way a vehicle does, on the host: the scenario arrives as
//! postcard bytes, the planner lives in a `static`, and a deadline closure can stop it.
//!
//! Run it with `cargo run --release -p dao-core --example plan_paper`, optionally with a time
//! limit in milliseconds (`-- 500`). The code between the `README` markers is quoted, word for
//! word, by the README's firmware section (a test in `tests/tests/readme.rs` checks that), and
//! compiles on a device as it is: it uses no `std`.

use std::time::{Duration, Instant};

// README: begin
use dao_core::controls::Controls;
use dao_core::plan::{Planner, Summary};
use dao_core::{Error, Result, scenario};
use static_cell::ConstStaticCell;

/// The planner for 2 vehicles and 300 steps; the sweep lanes `B` and the L-BFGS pairs `M` take
/// their defaults (4 and 8). About 150 KB, so in a `static`, not on the stack.
static PLANNER: ConstStaticCell<Planner<f32, 2, 300>> = ConstStaticCell::new(Planner::new());
/// The initial controls the scenario carries (4.8 KB).
static INITIAL: ConstStaticCell<Controls<f32, 2, 300>> = ConstStaticCell::new(Controls::empty());

/// Plans the postcard scenario `bytes` until a stopping rule of the scenario or `time_is_up`
/// ends the run; returns the planner (its `best()` is the plan) and what the run did.
fn plan(bytes: &[u8], mut time_is_up: impl FnMut() -> bool) -> Result<(&'static Planner<f32, 2, 300>, Summary<f32>)> {
    let taken = Error::Invalid { at: dao_core::Location::field("planner"), rule: "plan runs once" };
    let (planner, initial) = PLANNER.try_take().zip(INITIAL.try_take()).ok_or(taken)?;
    let loaded = scenario::load(bytes, initial)?; // checks every field; errors name it
    let outcome = planner.plan(&loaded, initial, &mut time_is_up)?;
    Ok((planner, outcome))
}
// README: end

fn main() {
    let limit = std::env::args().nth(1).and_then(|a| a.parse::<u64>().ok()).map(Duration::from_millis);
    let bytes = include_bytes!("../../firmware/paper/paper.dao");
    let start = Instant::now();
    match plan(bytes, || limit.is_some_and(|l| start.elapsed() >= l)) {
        Ok((planner, outcome)) => {
            let r = &outcome.report;
            println!(
                "J {:.6} -> {:.6}: {} after {} iterations, {} evaluations, {:.0} ms (f32, B = 4, M = 8)",
                outcome.initial.total,
                outcome.cost.total,
                r.status.words(),
                r.iterations,
                r.evaluations,
                start.elapsed().as_secs_f64() * 1e3
            );
            let steps = planner.best().steps();
            let positions = planner.workspace().positions();
            for (i, path) in positions.iter().enumerate().take(planner.best().vehicles()) {
                if let Some([x, y]) = path.get(steps.saturating_sub(1)) {
                    println!("vehicle {i}: ends at ({x:.3}, {y:.3})");
                }
            }
        }
        Err(e) => {
            eprintln!("plan_paper: {e}");
            std::process::exit(1);
        }
    }
}

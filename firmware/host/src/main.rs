//! The firmware's evaluation run natively: prints the same `J ... bits ...`, `grad fnv1a` and
//! `result` lines as the firmware, so `.ci/firmware` can tell whether the device's `f32` bits
//! equal the host's. Then prints the `f64` values for scale.

use dao_core::controls::Controls;
use dao_core::workspace::{Cost, Workspace};
use dao_paper::{Bits, Plan, Ws};

fn run<T: Bits>(print_steps: bool) -> dao_core::Result<dao_paper::Report<T>> {
    let mut ws: Box<Ws<T>> = Box::new(Workspace::new());
    let mut u: Box<Plan<T>> = Box::new(Controls::empty());
    let mut g: Box<Plan<T>> = Box::new(Controls::empty());
    let problem = dao_paper::problem::<T>()?;
    let line = |step: usize, c: &Cost<T>| {
        if print_steps {
            let (bytes, n) = c.total.le_bytes();
            let mut b = [0u8; 8];
            b[..n].copy_from_slice(&bytes[..n]);
            let bits = u64::from_le_bytes(b);
            println!("J {} {} bits {:0w$x} trace {} effort {}", step, c.total, bits, c.trace, c.effort, w = 2 * n);
        }
    };
    dao_paper::descend(&problem, &mut ws, &mut u, &mut g, dao_paper::DESCENT_STEPS, dao_paper::MOVE_MAX, line)
}

fn main() {
    let t = std::time::Instant::now();
    let r = run::<f32>(true).unwrap_or_else(|e| fail(e));
    let elapsed = t.elapsed();
    println!("grad fnv1a {:08x} max {}", r.checksum, r.grad_max);
    println!("result J {} -> {}", r.before.total, r.after.total);
    println!("host f32 time {:.3} s", elapsed.as_secs_f64());
    let r64 = run::<f64>(false).unwrap_or_else(|e| fail(e));
    println!("f64 J {} -> {} grad max {}", r64.before.total, r64.after.total, r64.grad_max);
}

fn fail(e: dao_core::Error) -> ! {
    eprintln!("error: {e}");
    std::process::exit(1)
}

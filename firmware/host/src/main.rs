//! The firmware's plan computed natively: prints the same `scenario`, `iter`, `result`, `plan`
//! and `u` lines as the firmware (without its timings; floats as their bits, as the firmware
//! prints them, each with a `*-values` line in decimal), so `.ci/firmware` can tell whether
//! the device's `f32` bits equal the host's. Then plans in `f64` for scale.
//!
//! `dao-paper-host --compare DEVICE.log` also reads the firmware's output and ends with one line,
//!
//! ```text
//! compare identical <yes|no> J <device> vs <host> rel <|dJ| / |J|> controls <differing> of <n> max-abs <max |du|>
//! ```
//!
//! which bounds the difference when the bits are not the same.

use std::fmt::Write as _;
use std::process::exit;

use dao_core::optimize::{Progress, Unlimited, observe};
use dao_paper::mission::{Cycle, Storage};
use dao_paper::{Bits, PaperLoaded, PaperPlanner, Plan, Summary};

/// Steps per `u` line (as the firmware prints them).
const STEPS_PER_LINE: usize = 10;

fn run<T: Bits>(print: bool) -> dao_core::Result<(Summary<T>, Box<PaperPlanner<T>>)> {
    let mut planner: Box<PaperPlanner<T>> = Box::new(PaperPlanner::new());
    let mut initial: Box<Plan<T>> = Box::new(Plan::empty());
    let w = 2 * T::BYTES;
    let mut observer = observe(|p: &Progress<Plan<T>>| {
        if print {
            println!(
                "iter {} evals {} J {:0w$x} pg {:0w$x}",
                p.iteration,
                p.evaluations,
                p.value.bits(),
                p.pg_norm.bits()
            );
            println!("iter-values {} J {} pg {}", p.iteration, p.value, p.pg_norm);
        }
    });
    let mut loaded: Box<PaperLoaded<T>> = Box::new(PaperLoaded::empty());
    dao_paper::load(&mut initial, &mut loaded)?;
    if print {
        let p = &loaded.problem;
        println!(
            "scenario bytes {} cells {} steps {} vehicles {}",
            dao_paper::SCENARIO.len(),
            p.grid().cells(),
            p.steps(),
            p.fleet().len()
        );
    }
    let s = dao_paper::plan_loaded(&mut planner, &loaded, &initial, &mut Unlimited, &mut observer)?;
    Ok((s, planner))
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let device_log = match args.as_slice() {
        [] => None,
        [flag, path] if flag == "--compare" => Some(path.clone()),
        [flag] if flag == "--mission" => return mission(None),
        [flag, compare, path] if flag == "--mission" && compare == "--compare" => return mission(Some(path)),
        _ => {
            eprintln!("usage: dao-paper-host [--mission] [--compare DEVICE.log]");
            exit(2)
        }
    };
    let t = std::time::Instant::now();
    let (s, planner) = run::<f32>(true).unwrap_or_else(|e| fail(e));
    let elapsed = t.elapsed();
    let best = planner.best();
    let (before, after) = (s.outcome.initial.total, s.outcome.cost.total);
    let r = &s.outcome.report;
    println!("result J {:08x} -> {:08x}", before.to_bits(), after.to_bits());
    println!("result-values J {before} -> {after}");
    println!(
        "plan fnv1a {:08x} iterations {} evaluations {} status {}",
        s.checksum,
        r.iterations,
        r.evaluations,
        r.status.name()
    );
    for v in 0..best.vehicles() {
        for (n, chunk) in best.vehicle(v).chunks(STEPS_PER_LINE).enumerate() {
            let mut line = format!("u {} {}", v, n * STEPS_PER_LINE);
            for x in chunk.iter().flatten() {
                let _ = write!(line, " {:08x}", x.to_bits());
            }
            println!("{line}");
        }
    }
    println!("host f32 time {:.3} s", elapsed.as_secs_f64());
    let (s64, _) = run::<f64>(false).unwrap_or_else(|e| fail(e));
    println!(
        "f64 J {} -> {} iterations {} evaluations {}",
        s64.outcome.initial.total,
        s64.outcome.cost.total,
        s64.outcome.report.iterations,
        s64.outcome.report.evaluations
    );
    if let Some(path) = device_log {
        compare(&path, best, after);
    }
}

/// Flies the firmware's receding-horizon mission ([`dao_paper::mission`]) in `f32` and prints
/// its `cycle` lines as the mission image does; with a device log, ends with
/// `mission-compare identical <yes|no> cycles <device> vs <host>`, comparing the lines whole.
fn mission(device_log: Option<&String>) {
    let mut storage: Box<Storage<f32>> = Box::new(Storage::new());
    let mut values = vec![0.0f32; dao_paper::NC];
    let mut lines = Vec::new();
    let t = std::time::Instant::now();
    let cycles = dao_paper::mission::fly(&mut storage, &mut values, &mut Unlimited, &mut |c: &Cycle<f32>| {
        let line = c.to_string();
        println!("{line}");
        let [initial, cost, trace, variance] = c.values();
        println!("cycle-values {} J {initial} -> {cost} trace {trace} filter weighted-variance {variance}", c.index);
        lines.push(line);
    })
    .unwrap_or_else(|e| fail(e));
    println!("mission cycles {cycles} host time {:.3} s", t.elapsed().as_secs_f64());
    if let Some(path) = device_log {
        let text = std::fs::read_to_string(path).unwrap_or_else(|e| {
            eprintln!("error: {path}: {e}");
            exit(1)
        });
        let device: Vec<&str> = text.lines().filter(|l| l.starts_with("cycle ")).collect();
        let identical = device.len() == lines.len() && device.iter().zip(&lines).all(|(a, b)| *a == b.as_str());
        println!(
            "mission-compare identical {} cycles {} vs {}",
            if identical { "yes" } else { "no" },
            device.len(),
            lines.len()
        );
    }
}

/// Compares the device's plan (its `u` and `bits J` lines) with the host's.
fn compare(path: &str, host: &Plan<f32>, host_j: f32) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| {
        eprintln!("error: {path}: {e}");
        exit(1)
    });
    let hex = |s: &str| {
        u32::from_str_radix(s, 16).map(f32::from_bits).unwrap_or_else(|_| {
            eprintln!("error: {path}: bad hex {s:?}");
            exit(1)
        })
    };
    let mut device_j = None;
    let mut device: Vec<Vec<[f32; 2]>> = Vec::new();
    for line in text.lines() {
        let f: Vec<&str> = line.split_whitespace().collect();
        match f.as_slice() {
            ["result", "J", _, "->", after] => device_j = Some(hex(after)),
            ["u", v, _, rest @ ..] => {
                let v: usize = v.parse().unwrap_or(usize::MAX);
                if v >= device.len() {
                    device.resize(v + 1, Vec::new());
                }
                for pair in rest.chunks(2) {
                    if let [x, y] = pair {
                        device[v].push([hex(x), hex(y)]);
                    }
                }
            }
            _ => {}
        }
    }
    let Some(device_j) = device_j else {
        eprintln!("error: {path}: no `result J` line");
        exit(1)
    };
    let (mut n, mut differing, mut max_abs) = (0usize, 0usize, 0f64);
    let mut shape_ok = device.len() == host.vehicles();
    for (v, dev) in device.iter().enumerate().take(host.vehicles()) {
        let mine = host.vehicle(v);
        shape_ok &= dev.len() == mine.len();
        for (a, b) in dev.iter().flatten().zip(mine.iter().flatten()) {
            n += 1;
            if a.to_bits() != b.to_bits() {
                differing += 1;
                max_abs = max_abs.max((f64::from(*a) - f64::from(*b)).abs());
            }
        }
    }
    let identical = shape_ok && differing == 0 && device_j.to_bits() == host_j.to_bits();
    let rel = (f64::from(device_j) - f64::from(host_j)).abs() / f64::from(host_j).abs();
    println!(
        "compare identical {} J {} vs {} rel {:.3e} controls {} of {} max-abs {:.3e}{}",
        if identical { "yes" } else { "no" },
        device_j,
        host_j,
        rel,
        differing,
        n,
        max_abs,
        if shape_ok { "" } else { " (shapes differ)" }
    );
}

fn fail(e: dao_core::Error) -> ! {
    eprintln!("error: {e}");
    exit(1)
}

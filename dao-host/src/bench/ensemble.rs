//! The ensemble row of `dao-host bench`: `J` and `J` with its gradient
//! of the ensemble engine ([`dao_ensemble::Ensemble`]) at the paper's size.
//!
//! The problem is the paper example's grid, horizon and fleet (101 x 101 cells, K = F = 300,
//! two vehicles with cameras, arc controls); the factor is the built-in model's: `m = 32`
//! members of a Gaussian random field prior (correlation length 5 cells, seed 1) carried by a
//! uniform current of a quarter cell per step along x with a little diffusion. The factor is
//! made once, before the timings, and held in memory (`K n m` numbers: the ensemble itself).
//!
//! Each timing is the median of `runs` repetitions after one warm-up, as wall-clock time and,
//! on one thread, as the calling thread's CPU time too (Linux `/proc/thread-self/schedstat`),
//! which a loaded machine inflates less. The multiply-add count is given two ways: the
//! mathematics' (`K n m (m + 1) / 2` for `C`, the same again for the sensitivities) and what
//! the kernels' tiles execute (they compute whole tiles along the diagonal); the fraction of
//! peak uses the executed count against 16 `f32` multiply-adds per cycle (two 8-lane multiplies
//! and two 8-lane adds per cycle on this core) at the nominal clock.
//!
//! The localised rows time the targeting preset as `dao-host preset targeting` writes it
//! (41 x 41, `K = 60`, `F = 140`, 32 members, 91 target cells, the default radius 30) with and
//! without its localisation, in `f32`, and check that every thread count gives one thread's `J`
//! and gradient bits.

use dao_core::Real;
use dao_core::preset::Prior;
use dao_core::sweep::PartialIn;
use dao_core::workspace::WorkspaceIn;
use dao_ensemble::{Current, Ensemble, Factor, Maps, Model, free_forecast, gaussian_prior, kernel};
use serde::Serialize;

use crate::bench::{GRID, STEPS, Target, median, median_of};
use dao_engine::capacity::{Grown, HostControls};
use dao_engine::ensemble::Members;
use dao_engine::error::{Error, Result};

/// Members of the benchmark's ensemble.
pub const MEMBERS: usize = 32;

/// This core's nominal clock, for the fraction of peak (AMD EPYC, Zen 3, as `lscpu` reports).
pub const NOMINAL_GHZ: f64 = 2.45;

/// `f32` multiply-adds per cycle at peak (two 8-lane multiplies and two 8-lane adds).
pub const PEAK_PER_CYCLE: f64 = 16.0;

/// One configuration's medians.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EnsembleRow {
    /// `"f32"` or `"f64"`.
    pub precision: &'static str,
    /// Threads.
    pub threads: usize,
    /// `J` alone, wall clock (seconds).
    pub j_seconds: f64,
    /// `J` and the gradient, wall clock (seconds).
    pub gradient_seconds: f64,
    /// `J` and the gradient, the calling thread's CPU time (seconds; one thread only).
    pub gradient_cpu_seconds: Option<f64>,
    /// `J` at the arc controls.
    pub cost: f64,
}

/// The ensemble row.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EnsembleBench {
    /// Cells `n`.
    pub cells: usize,
    /// Steps `K = F`.
    pub steps: usize,
    /// Columns `m`.
    pub members: usize,
    /// Bytes of the factor (the ensemble itself, `K n m` numbers in `f32`).
    pub factor_bytes: usize,
    /// Bytes of the engine's own storage on two threads ([`Ensemble::memory_bytes`]).
    pub engine_bytes: usize,
    /// Multiply-adds of one `J` and gradient as the mathematics counts them.
    pub multiply_adds: f64,
    /// Multiply-adds the kernels execute for one `J` and gradient.
    pub executed_multiply_adds: f64,
    /// Executed multiply-adds per second of thread CPU time over this core's `f32` peak, for
    /// the `f32` gradient on one thread.
    pub peak_fraction: f64,
    /// The timings.
    pub rows: Vec<EnsembleRow>,
    /// The localised engine on the targeting preset.
    pub localised: LocalisedBench,
}

/// The localised engine against the unlocalised one on the targeting preset (`f32`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LocalisedBench {
    /// Cells `n`.
    pub cells: usize,
    /// Steps `K`.
    pub steps: usize,
    /// Members `m`.
    pub members: usize,
    /// Target cells (`t_j > 0`): one local analysis each.
    pub targets: usize,
    /// The localisation radius (length units; the preset's default rule).
    pub radius: f64,
    /// Whether every thread count gave the one-thread `J` and gradient bits, localised.
    pub same_bits: bool,
    /// The timings, one per thread count.
    pub rows: Vec<LocalisedRow>,
}

/// One thread count's medians of `J` with its gradient.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LocalisedRow {
    /// Threads.
    pub threads: usize,
    /// Localised, wall clock (seconds).
    pub localised_seconds: f64,
    /// Localised, the calling thread's CPU time (seconds; one thread only).
    pub localised_cpu_seconds: Option<f64>,
    /// Unlocalised (one global analysis), wall clock (seconds).
    pub unlocalised_seconds: f64,
}

/// Times the ensemble engine in `f32` on `threads` (and in `f64` on one thread).
pub fn measure(runs: usize, threads: &[usize], progress: bool) -> Result<EnsembleBench> {
    let mut rows = Vec::new();
    let mut facts = None;
    for (precision, counts) in [("f32", threads.to_vec()), ("f64", vec![1])] {
        if progress {
            eprintln!("bench: ensemble engine, {precision}, m = {MEMBERS}, threads {counts:?}");
        }
        let (r, f) = if precision == "f32" { rows_for::<f32>(runs, &counts)? } else { rows_for::<f64>(runs, &counts)? };
        rows.extend(r);
        facts.get_or_insert(f);
    }
    let (factor_bytes, engine_bytes) = facts.unwrap_or((0, 0));
    if progress {
        eprintln!("bench: localised ensemble engine, the targeting preset, f32, threads {threads:?}");
    }
    let localised = localised(runs, threads)?;
    let cells = GRID * GRID;
    let (k, m) = (STEPS as f64, MEMBERS as f64);
    let multiply_adds = 2.0 * k * cells as f64 * m * (m + 1.0) / 2.0;
    let executed_multiply_adds = 2.0 * k * cells as f64 * executed_per_cell(MEMBERS, 16) as f64;
    let cpu = rows.iter().find(|r| r.precision == "f32" && r.threads == 1).and_then(|r| r.gradient_cpu_seconds);
    let peak_fraction = cpu.map_or(f64::NAN, |s| executed_multiply_adds / s / (PEAK_PER_CYCLE * NOMINAL_GHZ * 1e9));
    Ok(EnsembleBench {
        cells,
        steps: STEPS,
        members: MEMBERS,
        factor_bytes,
        engine_bytes,
        multiply_adds,
        executed_multiply_adds,
        peak_fraction,
        rows,
        localised,
    })
}

/// Times the localised and the unlocalised engine on the targeting preset on `threads`.
fn localised(runs: usize, threads: &[usize]) -> Result<LocalisedBench> {
    let ens = |e: dao_ensemble::Error| Error::internal(format_args!("bench localised ensemble: {e}"));
    let (scenario, spec) = dao_engine::preset::targeting(&dao_engine::preset::TargetingOptions::default())
        .map_err(|e| Error::internal(format_args!("preset targeting: {e}")))?;
    let bytes = dao_engine::format::scenario::to_postcard(&scenario)?;
    let (loaded, u) = crate::bench::load::<f32>(&bytes)?;
    let problem = &loaded.problem;
    let (steps, forecast) = (problem.steps(), problem.forecast());
    let members = Members::<f32>::build(&spec, &scenario.grid, steps, forecast, "preset targeting")?;
    let localisation = spec.localisation()?;
    let radius = localisation.as_ref().map_or(f64::INFINITY, |l| l.radius());
    let mut g = Box::new(HostControls::<f32>::empty());
    let mut ws = Box::new(WorkspaceIn::<f32, Grown, 1>::new());
    let mut total = Box::new(PartialIn::<f32, Grown>::new());
    let mut engine =
        Ensemble::<f32, _, Grown, 1>::new(problem, members.source(), &mut ws, &mut total, 1).map_err(ens)?;
    let mut rows = Vec::new();
    let mut bits: Option<(u32, Vec<u32>)> = None;
    let mut same_bits = true;
    for &t in threads {
        engine.set_threads(t);
        engine.localise(None).map_err(ens)?;
        let unlocalised = median(runs, || engine.run(&u, Some(&mut g), Maps::default()).map(|_| ()))?;
        engine.localise(localisation.clone()).map_err(ens)?;
        let cost = engine.run(&u, Some(&mut g), Maps::default()).map_err(ens)?.total.to_bits();
        let gradient: Vec<u32> =
            (0..g.vehicles()).flat_map(|i| g.vehicle(i).iter().flatten().map(|x| x.to_bits())).collect();
        same_bits &= bits.get_or_insert((cost, gradient.clone())) == &(cost, gradient);
        let run = || engine.run(&u, Some(&mut g), Maps::default()).map(|_| ());
        let local = median(runs, run)?;
        let cpu =
            if t == 1 { thread_cpu(runs, || engine.run(&u, Some(&mut g), Maps::default()).map(|_| ()))? } else { None };
        rows.push(LocalisedRow {
            threads: t,
            localised_seconds: local,
            localised_cpu_seconds: cpu,
            unlocalised_seconds: unlocalised,
        });
    }
    let targets = (0..problem.grid().cells())
        .filter(|&j| problem.field().t.at(j, problem.grid().position(j)).is_ok_and(|t| t > 0.0))
        .count();
    Ok(LocalisedBench {
        cells: problem.grid().cells(),
        steps,
        members: members.source().shape().members,
        targets,
        radius,
        same_bits,
        rows,
    })
}

/// The tiles' multiply-adds per cell and step for `m` columns with tiles `ROWS` x `cols` wide.
fn executed_per_cell(m: usize, cols: usize) -> usize {
    let mp = kernel::padded(m);
    (0..mp).step_by(kernel::ROWS).map(|r0| (mp - (r0 / cols) * cols) * kernel::ROWS).sum()
}

/// The speed targets of this row.
pub fn targets(bench: &EnsembleBench) -> Vec<Target> {
    let mut out = Vec::new();
    let l = &bench.localised;
    if let Some(r) = l.rows.iter().find(|r| r.threads == 1) {
        let case = format!(
            "({} x {} cells, K {}, m {}, {} targets)",
            l.cells.isqrt(),
            l.cells.isqrt(),
            l.steps,
            l.members,
            l.targets
        );
        out.push(Target::new(
            format!("localised ensemble f32 J+gradient {case}, 1 thread, wall"),
            r.localised_seconds * 1e3,
            250.0,
            "ms",
        ));
        if let Some(cpu) = r.localised_cpu_seconds {
            out.push(Target::new(
                "localised ensemble f32 J+gradient, 1 thread, thread CPU time",
                cpu * 1e3,
                250.0,
                "ms",
            ));
        }
        // One local analysis per target cell against the one global analysis.
        let per_target = r.localised_seconds / l.targets.max(1) as f64 / r.unlocalised_seconds;
        out.push(Target::new("localised time per target cell / unlocalised time, 1 thread", per_target, 2.0, "x"));
    }
    for (threads, limit) in [(1, 250.0), (2, 150.0)] {
        if let Some(r) = bench.rows.iter().find(|r| r.precision == "f32" && r.threads == threads) {
            let name = format!("ensemble f32 J+gradient (101 x 101, K 300, m 32), {threads} thread(s), wall");
            out.push(Target::new(name, r.gradient_seconds * 1e3, limit, "ms"));
            if let Some(cpu) = r.gradient_cpu_seconds {
                let name = "ensemble f32 J+gradient, 1 thread, thread CPU time";
                out.push(Target::new(name, cpu * 1e3, limit, "ms"));
            }
        }
    }
    out
}

/// The rows of one precision and the (factor, engine) bytes.
fn rows_for<T: Real + Send + Sync>(runs: usize, threads: &[usize]) -> Result<(Vec<EnsembleRow>, (usize, usize))> {
    let ens = |e: dao_ensemble::Error| Error::internal(format_args!("bench ensemble: {e}"));
    let bytes = crate::bench::scenario(Prior::Uniform, 0.1, false)?;
    let (loaded, u) = crate::bench::load::<T>(&bytes)?;
    let problem = &loaded.problem;
    let grid = problem.grid();
    let spacing = grid.spacing().map(|h| h.as_f64());
    let z0 = gaussian_prior::<T>(GRID, GRID, spacing, MEMBERS, 1.0, 5.0 * spacing[0], 1).map_err(ens)?;
    let current = Current::Uniform([0.25 * spacing[0], 0.0]);
    let model = Model::new(GRID, GRID, spacing, current, 0.05 * spacing[0] * spacing[0]).map_err(ens)?;
    let factor: Factor<T> = free_forecast(&model, &z0, MEMBERS, STEPS, STEPS, 1.0).map_err(ens)?;
    let mut g = Box::new(HostControls::<T>::empty());
    let mut ws = Box::new(WorkspaceIn::<T, Grown, 1>::new());
    let mut total = Box::new(PartialIn::<T, Grown>::new());
    let mut engine = Ensemble::<T, _, Grown, 1>::new(problem, &factor, &mut ws, &mut total, 1).map_err(ens)?;
    let mut rows = Vec::new();
    for &t in threads {
        engine.set_threads(t);
        let cost = engine.run(&u, None, Maps::default()).map_err(ens)?.total.as_f64();
        let j = median(runs, || engine.run(&u, None, Maps::default()).map(|_| ()))?;
        let gradient = median(runs, || engine.run(&u, Some(&mut g), Maps::default()).map(|_| ()))?;
        let gradient_cpu =
            if t == 1 { thread_cpu(runs, || engine.run(&u, Some(&mut g), Maps::default()).map(|_| ()))? } else { None };
        rows.push(EnsembleRow {
            precision: T::NAME,
            threads: t,
            j_seconds: j,
            gradient_seconds: gradient,
            gradient_cpu_seconds: gradient_cpu,
            cost,
        });
    }
    engine.set_threads(2);
    let factor_bytes = STEPS * GRID * GRID * MEMBERS * size_of::<T>();
    Ok((rows, (factor_bytes, engine.memory_bytes())))
}

/// The median CPU time of the calling thread over `runs` runs of `work` (seconds), `None` where
/// the system does not report it.
fn thread_cpu(runs: usize, mut work: impl FnMut() -> dao_ensemble::Result<()>) -> Result<Option<f64>> {
    let fail = |e: dao_ensemble::Error| Error::internal(format_args!("bench ensemble: {e}"));
    let mut t = Vec::with_capacity(runs);
    for _ in 0..runs {
        let Some(start) = cpu_seconds() else { return Ok(None) };
        work().map_err(fail)?;
        let Some(end) = cpu_seconds() else { return Ok(None) };
        t.push(end - start);
    }
    Ok(Some(median_of(&mut t)))
}

/// The calling thread's CPU time so far (Linux: the first field of `/proc/thread-self/schedstat`,
/// in nanoseconds).
fn cpu_seconds() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: f64 = text.split_whitespace().next()?.parse().ok()?;
    Some(ns * 1e-9)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn executed_count_covers_the_triangle_and_not_much_more() {
        // m = 32, tiles 4 x 16: rows 0..16 see both column blocks, rows 16..32 one.
        assert_eq!(executed_per_cell(32, 16), 16 * 32 + 16 * 16);
        let m = 32;
        assert!(executed_per_cell(m, 16) >= m * (m + 1) / 2);
    }
}

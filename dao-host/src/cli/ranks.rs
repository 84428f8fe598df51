//! `plan --mpi` and `eval --mpi` (feature `mpi`): the commands run by every rank of an MPI job
//! ([`crate::engine::ranks`]).
//!
//! Rank 0 reads the scenario and shares its validated bytes (and ensemble member) with every
//! rank; every rank loads it, runs the same planner iterations and evaluations, sweeping its own
//! bands of cells; rank 0 alone writes the plan, the picture and the summary, with a line on
//! the traffic (`mpi: R ranks, ... bytes per message ...`).

use std::io::Write as _;
use std::path::Path;
use std::rc::Rc;

use dao_core::Real;
use mpi::traits::Equivalence;

use crate::cli::eval::{EvalArgs, Stages};
use crate::cli::plan::PlanArgs;
use crate::engine::ensemble::{EnsembleRun, plan_split as ensemble_plan};
use crate::engine::plan::{PlanOptions, Run, plan_split};
use crate::engine::ranks::{Ranks, Stage};
use crate::engine::session::{Evaluation, Precision, Session};
use crate::error::{Error, InFile, Result};
use crate::format::ensemble::{self, EnsembleSpec, HostFile};
use crate::format::{io, json_text, scenario};
use dao_core::scenario::GridSpec;

/// `dao-host plan ... --mpi` on one rank.
///
/// # Errors
///
/// A usage error for `--time-limit` (which ranks could not agree on), and the errors of `plan`,
/// on every rank when one rank fails.
pub fn plan(args: &PlanArgs) -> Result<()> {
    if args.time_limit.is_some() {
        return Err(Error::usage("--time-limit cannot be used with --mpi (the ranks' clocks would stop them apart)"));
    }
    let ranks = Ranks::init()?;
    let outcome = plan_on(&ranks, args);
    finish(ranks, outcome)
}

/// [`plan`] once MPI is up.
fn plan_on(ranks: &Rc<Ranks>, args: &PlanArgs) -> Result<()> {
    let file = shared_file(ranks, &args.scenario)?;
    let source = args.scenario.display().to_string();
    let (limits, threads) = ((args.max_iters, None), usize::from(args.threads));
    let progress = ranks.is_root();
    let options = PlanOptions {
        max_iters: args.max_iters,
        time_limit: None,
        threads,
        progress,
        lanes: args.lanes,
        pairs: args.pairs,
    };
    let bytes = &file.bytes;
    let (run, ensemble_run): (Run, Option<EnsembleRun>) = match (&file.ensemble, args.precision) {
        (Some(spec), precision) => {
            let grid = file.grid.as_ref().ok_or_else(|| Error::internal("an ensemble without its grid"))?;
            let e = match precision {
                Precision::F32 => {
                    let split = Some(ranks.ensemble_split::<f32>());
                    ensemble_plan::<f32>(bytes, grid, spec, &source, limits, threads, progress, split)?
                }
                Precision::F64 => {
                    let split = Some(ranks.ensemble_split::<f64>());
                    ensemble_plan::<f64>(bytes, grid, spec, &source, limits, threads, progress, split)?
                }
            };
            (e.run.clone(), Some(e))
        }
        (None, Precision::F32) => (plan_split::<f32>(bytes, &source, &options, Some(ranks.split()))?, None),
        (None, Precision::F64) => (plan_split::<f64>(bytes, &source, &options, Some(ranks.split()))?, None),
    };
    let Some(host_file) = file.file.as_ref() else { return Ok(()) };
    let note = format!("{}\n", ranks.traffic().line(run.plan.evaluations as u64));
    crate::cli::plan::write(args, host_file, &run, ensemble_run.as_ref(), &note)
}

/// `dao-host eval ... --mpi` on one rank.
///
/// # Errors
///
/// As `eval`, on every rank when one rank fails; a usage error for an ensemble scenario.
pub fn eval(args: &EvalArgs) -> Result<()> {
    let ranks = Ranks::init()?;
    let outcome = eval_on(&ranks, args);
    finish(ranks, outcome)
}

/// [`eval`] once MPI is up.
fn eval_on(ranks: &Rc<Ranks>, args: &EvalArgs) -> Result<()> {
    let mut stages = Stages::start();
    let file = shared_file(ranks, &args.scenario)?;
    stages.done("read and share");
    if file.ensemble.is_some() {
        return Err(Error::usage("--mpi does not evaluate ensemble scenarios yet (evaluate them without --mpi)"));
    }
    let e = match args.precision {
        Precision::F32 => evaluate::<f32>(ranks, &file.bytes, args, &mut stages)?,
        Precision::F64 => evaluate::<f64>(ranks, &file.bytes, args, &mut stages)?,
    };
    if !ranks.is_root() {
        return Ok(());
    }
    let text = if args.json { json_text::to_text(&e)? } else { crate::cli::eval::summary(&e, &args.scenario) };
    io::write_stdout(text.as_bytes())?;
    stages.done("output");
    if args.timings {
        let report = format!("{}{}\n", stages.report(), ranks.traffic().line(1));
        let _ = std::io::stderr().write_all(report.as_bytes());
    }
    Ok(())
}

/// Loads `bytes` in precision `T` on this rank and evaluates at the initial controls or those
/// of `args.controls` (read by every rank), sweeping this rank's bands.
fn evaluate<T: Real + Equivalence + 'static>(
    ranks: &Rc<Ranks>,
    bytes: &[u8],
    args: &EvalArgs,
    stages: &mut Stages,
) -> Result<Evaluation> {
    let loaded = Session::<T>::load(bytes).in_file(args.scenario.display());
    let mut session = ranks.agree(loaded, "while loading the scenario")?;
    session.set_threads(usize::from(args.threads));
    session.set_lanes(args.lanes, &args.scenario.display().to_string())?;
    session.set_split(Some(ranks.split()));
    stages.done("load");
    let controls = crate::cli::eval::controls_at(&session, &args.scenario, args.controls.as_deref());
    let (u, source) = ranks.agree(controls, "while reading the controls")?;
    stages.done("controls");
    let e = session.evaluation(&u).in_file(source)?;
    stages.done("evaluate");
    Ok(e)
}

/// The scenario as every rank has it.
struct Shared {
    /// The validated postcard bytes.
    bytes: Vec<u8>,
    /// The ensemble member, if any.
    ensemble: Option<EnsembleSpec>,
    /// The grid, with an ensemble (the factor is made on it).
    grid: Option<GridSpec>,
    /// The file as rank 0 read it (on rank 0 only: it writes the outputs).
    file: Option<HostFile>,
}

/// The scenario as rank 0 read it, on every rank: rank 0 shares its validated postcard bytes
/// and ensemble member; the other ranks decode the scenario only for an ensemble's grid (the
/// bytes are what dao-core loads). An injected load failure
/// ([`crate::engine::ranks::FAIL_VARIABLE`]) strikes here, in the agreement step after the
/// sharing.
fn shared_file(ranks: &Ranks, path: &Path) -> Result<Shared> {
    let (file, mine) = if ranks.is_root() {
        match ensemble::read(path) {
            Ok(file) => {
                let payload = encode(&file);
                (Some(file), payload)
            }
            Err(e) => (None, Err(e)),
        }
    } else {
        (None, Ok(Vec::new()))
    };
    let payload = ranks.share(mine)?;
    let shared = match file {
        Some(mut file) => {
            drop(payload);
            let grid = file.ensemble.as_ref().map(|_| file.scenario.grid);
            // Rank 0's outputs need the scenario, not its bytes: move them, do not copy them.
            let bytes = std::mem::take(&mut file.bytes);
            Ok(Shared { bytes, ensemble: file.ensemble.clone(), grid, file: Some(file) })
        }
        None => decode(payload, path),
    };
    let shared = if ranks.injected(Stage::Load) {
        Err(Error::input(format_args!("MPI rank {}", ranks.rank()), "injected failure while loading"))
    } else {
        shared
    };
    ranks.agree(shared, "while loading the scenario")
}

/// The payload rank 0 shares: the postcard bytes' length (8 bytes, little-endian), the bytes,
/// then the ensemble member as JSON (empty without one).
fn encode(file: &HostFile) -> Result<Vec<u8>> {
    let mut out = (file.bytes.len() as u64).to_le_bytes().to_vec();
    out.extend_from_slice(&file.bytes);
    if let Some(spec) = &file.ensemble {
        out.extend_from_slice(json_text::to_text(spec)?.as_bytes());
    }
    Ok(out)
}

/// The [`Shared`] scenario of a payload of [`encode`] (`path` names it in errors), reusing the
/// payload's storage for the bytes.
fn decode(mut payload: Vec<u8>, path: &Path) -> Result<Shared> {
    let label = path.display();
    let bad = || Error::internal(format_args!("{label}: the scenario shared by rank 0 is malformed"));
    let length = payload.first_chunk::<8>().map(|b| u64::from_le_bytes(*b)).ok_or_else(bad)?;
    let end =
        usize::try_from(length).ok().and_then(|n| n.checked_add(8)).filter(|&e| e <= payload.len()).ok_or_else(bad)?;
    let member = payload.split_off(end);
    payload.drain(..8);
    let bytes = payload;
    let (ensemble, grid) = if member.is_empty() {
        (None, None)
    } else {
        let text = std::str::from_utf8(&member).map_err(|_| bad())?;
        let spec = serde_json::from_str::<EnsembleSpec>(text).map_err(|_| bad())?;
        (Some(spec), Some(scenario::from_postcard(&bytes).in_file(&label)?.grid))
    };
    Ok(Shared { bytes, ensemble, grid, file: None })
}

/// Ends the run of this rank with `outcome`. An error that stopped an evaluation because of
/// another rank's failure (or an injected one) is explained by that failure. On an error every
/// rank prints its line, waits for the others to have printed theirs (the failure is known to
/// all of them by now, through the fold or an agreement step), leaves MPI and exits with the
/// error's code: `mpirun` ends the job as soon as one rank exits non-zero, which would
/// otherwise cut the other ranks' lines.
fn finish(ranks: Rc<Ranks>, outcome: Result<()>) -> Result<()> {
    let outcome = match (outcome, ranks.take_failure()) {
        (Err(_), Some(failed)) if failed.process != ranks.rank() || ranks.injected(Stage::Eval) => {
            Err(Error::input(format_args!("MPI rank {}", ranks.rank()), failed))
        }
        (outcome, _) => outcome,
    };
    let Err(e) = outcome else { return Ok(()) };
    if ranks.size() == 1 {
        return Err(e);
    }
    // One write, so that the ranks' lines do not interleave.
    let mut stderr = std::io::stderr();
    let _ = stderr.write_all(format!("dao-host: {e}\n").as_bytes());
    let _ = stderr.flush();
    ranks.barrier();
    drop(ranks);
    std::process::exit(i32::from(e.exit_code()))
}

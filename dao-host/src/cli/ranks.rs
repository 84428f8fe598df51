//! `plan --mpi` and `eval --mpi` (feature `mpi`): the commands run by every rank of an MPI job
//! ([`dao_engine::ranks`]).
//!
//! Rank 0 reads the scenario and deals every other rank what it needs: for a diagonal scenario
//! a lean scenario with the per-cell arrays of the rank's own bands only
//! ([`dao_engine::held`]), for an ensemble one the whole scenario and its member. Every rank
//! loads it, runs the same planner iterations and evaluations, sweeping its own bands of cells;
//! rank 0 alone writes the plan, the picture and the summary, with a line on the traffic
//! (`mpi: R ranks, ... bytes per message ...`).

use std::io::Write as _;
use std::path::Path;
use std::rc::Rc;

use dao_core::Real;
use mpi::traits::Equivalence;

use crate::cli::eval::{EvalArgs, Stages};
use crate::cli::plan::PlanArgs;
use crate::progress::Bar;
use dao_core::scenario::GridSpec;
use dao_core::sweep::BAND_CELLS;
use dao_engine::ensemble::{EnsembleRun, plan_split as ensemble_plan};
use dao_engine::error::{Error, InFile, Result};
use dao_engine::format::ensemble::{self, EnsembleSpec, HostFile};
use dao_engine::format::{io, json_text, scenario};
use dao_engine::held::Held;
use dao_engine::plan::{PlanOptions, Planned, plan_split};
use dao_engine::ranks::{Ranks, Stage};
use dao_engine::session::{Evaluation, Precision, Session};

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
    let bar = Bar::new(ranks.is_root(), "iteration");
    let options =
        PlanOptions { max_iters: args.max_iters, time_limit: None, threads, lanes: args.lanes, pairs: args.pairs };
    let bytes = &file.bytes;
    let (run, ensemble_run): (Planned, Option<EnsembleRun>) = match (&file.ensemble, args.precision) {
        (Some(spec), precision) => {
            let grid = file.grid.as_ref().ok_or_else(|| Error::internal("an ensemble without its grid"))?;
            let e = match precision {
                Precision::F32 => {
                    let split = Some(ranks.split::<f32>());
                    ensemble_plan::<f32>(bytes, grid, spec, &source, limits, threads, &bar, split)?
                }
                Precision::F64 => {
                    let split = Some(ranks.split::<f64>());
                    ensemble_plan::<f64>(bytes, grid, spec, &source, limits, threads, &bar, split)?
                }
            };
            (e.run.clone(), Some(e))
        }
        (None, Precision::F32) => {
            // Ranks load different bytes (rank 0 the whole scenario, the others a lean one and
            // their own cells), so one may fail where another does not: agree first.
            drop(load::<f32>(ranks, bytes, file.held.as_ref(), &source)?);
            (plan_split::<f32>(bytes, &source, &options, &bar, Some(ranks.split()), file.held.as_ref())?, None)
        }
        (None, Precision::F64) => {
            drop(load::<f64>(ranks, bytes, file.held.as_ref(), &source)?);
            (plan_split::<f64>(bytes, &source, &options, &bar, Some(ranks.split()), file.held.as_ref())?, None)
        }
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
    let held = file.held.as_ref();
    let e = match args.precision {
        Precision::F32 => evaluate::<f32>(ranks, &file.bytes, held, args, &mut stages)?,
        Precision::F64 => evaluate::<f64>(ranks, &file.bytes, held, args, &mut stages)?,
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

/// Loads `bytes` in precision `T` on this rank, with the `held` cells' values of a lean
/// scenario, in an agreement step (`source` names the scenario in errors).
///
/// # Errors
///
/// This rank's load error, or on the others one naming the first rank that failed.
fn load<'a, T: Real>(ranks: &Ranks, bytes: &'a [u8], held: Option<&'a Held>, source: &str) -> Result<Session<'a, T>> {
    let loaded = Session::<T>::load(bytes).and_then(|mut session| {
        if let Some(held) = held {
            session.hold(held)?;
        }
        Ok(session)
    });
    ranks.agree(loaded.in_file(source), "while loading the scenario")
}

/// Loads `bytes` in precision `T` on this rank ([`load`]) and evaluates at the initial
/// controls or those of `args.controls` (read by every rank), sweeping this rank's bands.
fn evaluate<'a, T: Real + Equivalence + 'static>(
    ranks: &Rc<Ranks>,
    bytes: &'a [u8],
    held: Option<&'a Held>,
    args: &EvalArgs,
    stages: &mut Stages,
) -> Result<Evaluation> {
    let mut session = load::<T>(ranks, bytes, held, &args.scenario.display().to_string())?;
    session.set_threads(usize::from(args.threads));
    session.set_lanes(args.lanes, "--lanes")?;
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
    /// The validated postcard bytes (a lean scenario's, with [`Self::held`]).
    bytes: Vec<u8>,
    /// On a rank other than 0, for a diagonal scenario: the per-cell values of this rank's own
    /// bands, which the lean scenario lacks.
    held: Option<Held>,
    /// The ensemble member, if any.
    ensemble: Option<EnsembleSpec>,
    /// The grid, with an ensemble (the factor is made on it).
    grid: Option<GridSpec>,
    /// The file as rank 0 read it (on rank 0 only: it writes the outputs).
    file: Option<HostFile>,
}

/// The scenario as rank 0 read it, on every rank: rank 0 deals each other rank a payload of
/// [`payload`], which that rank decodes (an ensemble's grid too; the bytes are what dao-core
/// loads). An injected load failure ([`dao_engine::ranks::FAIL_VARIABLE`]) strikes here, in
/// the agreement step after the dealing.
fn shared_file(ranks: &Ranks, path: &Path) -> Result<Shared> {
    let read = if ranks.is_root() { Some(ensemble::read(path)) } else { None };
    let (file, payload) = match read {
        Some(Ok(file)) => {
            let mut make = |rank: usize| if rank == 0 { Vec::new() } else { payload(&file, ranks, rank) };
            let dealt = ranks.deal(Ok(&mut make));
            (Some(file), dealt)
        }
        Some(Err(e)) => (None, ranks.deal(Err(e))),
        // What the other ranks pass is not used: they receive.
        None => (None, ranks.deal(Err(Error::internal("not rank 0")))),
    };
    let shared = match (payload, file) {
        (Err(e), _) => Err(e),
        (Ok(_), Some(mut file)) => {
            let grid = file.ensemble.as_ref().map(|_| file.scenario.grid);
            // Rank 0's outputs need the scenario, not its bytes: move them, do not copy them.
            let bytes = std::mem::take(&mut file.bytes);
            Ok(Shared { bytes, held: None, ensemble: file.ensemble.clone(), grid, file: Some(file) })
        }
        (Ok(payload), _) => decode(payload, path),
    };
    let shared = if ranks.injected(Stage::Load) {
        Err(Error::input(format_args!("MPI rank {}", ranks.rank()), "injected failure while loading"))
    } else {
        shared
    };
    ranks.agree(shared, "while loading the scenario")
}

/// The payload rank 0 deals rank `rank`: a kind byte, the postcard bytes' length (8 bytes,
/// little-endian) and the bytes, then for an ensemble scenario (kind 1) its member as JSON,
/// for a diagonal one (kind 0) the [`Held`] values of the rank's own bands in their wire form
/// (the bytes being the lean scenario's, see [`dao_engine::held`]). Empty if encoding
/// fails, which the rank reports as malformed.
fn payload(file: &HostFile, ranks: &Ranks, rank: usize) -> Vec<u8> {
    let (bytes, tail) = match &file.ensemble {
        Some(spec) => match json_text::to_text(spec) {
            Ok(text) => (file.bytes.clone(), text.into_bytes()),
            Err(_) => return Vec::new(),
        },
        None => {
            let grid = file.scenario.grid;
            let cells = (grid.nx as usize).saturating_mul(grid.ny as usize);
            let bands = ranks.bands_of(rank, cells.div_ceil(BAND_CELLS));
            let own = (bands.start * BAND_CELLS).min(cells)..(bands.end * BAND_CELLS).min(cells);
            let (lean, held) = Held::split(&file.scenario, own);
            match scenario::to_postcard(&lean) {
                Ok(bytes) => (bytes, held.into_wire()),
                Err(_) => return Vec::new(),
            }
        }
    };
    let mut out = vec![u8::from(file.ensemble.is_some())];
    out.extend_from_slice(&(bytes.len() as u64).to_le_bytes());
    out.extend_from_slice(&bytes);
    out.extend_from_slice(&tail);
    out
}

/// The [`Shared`] scenario of a payload of [`payload`] (`path` names it in errors). The held
/// values stay where they arrived: the payload's storage becomes the [`Held`]'s.
fn decode(mut payload: Vec<u8>, path: &Path) -> Result<Shared> {
    let label = path.display();
    let bad = || Error::internal(format_args!("{label}: the scenario dealt by rank 0 is malformed"));
    let (&kind, rest) = payload.split_first().ok_or_else(bad)?;
    let (length, rest) = rest.split_first_chunk::<8>().ok_or_else(bad)?;
    let length = usize::try_from(u64::from_le_bytes(*length)).ok().filter(|&n| n <= rest.len()).ok_or_else(bad)?;
    let bytes = rest[..length].to_vec();
    payload.drain(..9 + length);
    match kind {
        0 => {
            let held = Held::from_wire(payload).ok_or_else(bad)?;
            Ok(Shared { bytes, held: Some(held), ensemble: None, grid: None, file: None })
        }
        1 => {
            let text = std::str::from_utf8(&payload).map_err(|_| bad())?;
            let spec = serde_json::from_str::<EnsembleSpec>(text).map_err(|_| bad())?;
            let grid = Some(scenario::from_postcard(&bytes).in_file(&label)?.grid);
            Ok(Shared { bytes, held: None, ensemble: Some(spec), grid, file: None })
        }
        _ => Err(bad()),
    }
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

//! `dao-host replay SCENARIO LOG`: a measurement log ([`dao_engine::mission::log`]) run
//! through the live loop ([`dao_engine::mission::live`]) as a ground station would run it:
//! at every step the controls are taken (replanning when due), and the step is closed with
//! the log's fixes and readings.
//!
//! The whole log is read and checked before anything runs; its errors name the line and
//! column. Every output is written at the end, all together, so an error leaves the output
//! directory as it was. Outputs in DIR:
//!
//! - `steps.csv`: `step,weighted_variance` at steps `0..=T` (the filter's `sum_j t_j p_j`
//!   after each step's readings, as `dao-host mission`'s `dao.csv` has it);
//! - `controls.csv`: the controls given at every step (`step,vehicle,control`, as
//!   `dao-host mission --logs` writes them);
//! - `replans.csv`: `step,horizon,evaluations,status,predicted_trace,predicted_effort`;
//! - `replan-SSSS.json` per replan: its step and every vehicle's predicted path under the new
//!   plan (grid units, and latitude/longitude with a `geography` member);
//! - with a `geography` member, each replan's exports (`replan-SSSS-vehicle-I.plan`,
//!   `replan-SSSS-vehicle-I.waypoints`, `replan-SSSS-plan.geojson`; times count from the
//!   replan, the GeoJSON's variance layer is the filter's variance then).

use std::fmt::Write as _;
use std::path::PathBuf;

use clap::Args;
use dao_core::Real;
use serde_json::json;

use crate::cli::export::ExportFlags;
use crate::cli::mission::{ReplanArgs, VerificationArg};
use dao_engine::error::{Error, InFile, Result};
use dao_engine::export::{self, Format, Layers, Thinning};
use dao_engine::format::ensemble::HostFile;
use dao_engine::format::io;
use dao_engine::geography::Geography;
use dao_engine::mission::live::Live;
use dao_engine::mission::log::{self, Frame};
use dao_engine::mission::output;
use dao_engine::mission::{LiveRequest, Request, Setup};
use dao_engine::session::Precision;
use dao_engine::watch::Unwatched;

/// Arguments of `replay`.
#[derive(Debug, Args)]
pub struct ReplayArgs {
    /// The scenario (.dao: postcard, otherwise JSON; a diagonal one).
    #[arg(value_name = "SCENARIO")]
    pub scenario: PathBuf,
    /// The measurement log (CSV: time,sensor,x,y,cell,value,noise or lat,lon for x,y).
    #[arg(value_name = "LOG")]
    pub log: PathBuf,
    /// The mission's length and replanning.
    #[command(flatten)]
    pub replan: ReplanArgs,
    /// When each replanned forecast is verified.
    #[arg(long, value_enum, default_value_t = VerificationArg::Rolling)]
    pub verification: VerificationArg,
    /// The arithmetic of the filter and the planner.
    #[arg(long, value_enum, default_value_t = Precision::F64)]
    pub precision: Precision,
    /// Threads each replan is evaluated on; the results are the same for any count.
    #[arg(long, value_name = "N", default_value_t = 1)]
    pub plan_threads: usize,
    /// What each replan exports (with a `geography` member).
    #[command(flatten)]
    pub exports: ExportFlags,
    /// Output directory (created if needed).
    #[arg(short, long, value_name = "DIR")]
    pub out: PathBuf,
}

/// Runs `dao-host replay`.
pub fn run(args: &ReplayArgs) -> Result<()> {
    let (rule, formats) = (args.exports.rule()?, args.exports.formats());
    let file = dao_engine::format::ensemble::read(&args.scenario)?;
    let source = args.scenario.display().to_string();
    let cells = file.scenario.grid.nx as usize * file.scenario.grid.ny as usize;
    let geography = file.geography.as_ref().map(Geography::new).transpose()?;
    let log_source = args.log.display().to_string();
    let text = io::read_text(&args.log)?;
    let entries = log::parse(&text, &log_source, Frame { geography: geography.as_ref(), cells })?;
    let last = entries.last().map_or(0, |e| e.step);
    let steps = args.replan.steps.unwrap_or(last.max(1));
    if last > steps {
        return Err(Error::input("--steps", format_args!("{steps}, but the log runs to step {last}")));
    }
    let (k, nv) = (file.scenario.horizon.steps as usize, file.scenario.vehicles.len());
    let request: Request = LiveRequest {
        steps: Some(steps),
        replan_every: args.replan.replan_every,
        budget: args.replan.budget,
        evals: args.replan.evals,
        verification: match args.verification {
            VerificationArg::Rolling => dao_core::mission::Verification::Rolling,
            VerificationArg::Fixed => dao_core::mission::Verification::Fixed,
        },
        precision: args.precision,
        plan_threads: args.plan_threads,
    }
    .into();
    let options = request.options(k, nv)?;
    let setup = Setup::new(&source, file.scenario.clone(), file.bytes.clone(), file.ensemble.clone(), options)?;
    let place = geography.as_ref().map(|_| &file);
    let files = match args.precision {
        Precision::F64 => replay::<f64>(&setup, &entries, (place, &formats, rule), &log_source)?,
        Precision::F32 => replay::<f32>(&setup, &entries, (place, &formats, rule), &log_source)?,
    };
    let written = export::write(&args.out, &files)?;
    println!(
        "replayed {} steps of {} ({} replans); wrote {} files into {}",
        steps,
        log_source,
        files.iter().filter(|(n, _)| n.ends_with(".json")).count(),
        written.len(),
        args.out.display()
    );
    Ok(())
}

/// What each replan exports: the scenario file (when it has a geography), formats and rule.
type Exports<'a> = (Option<&'a HostFile>, &'a [Format], Thinning);

/// The replay of `entries` under `setup`: every output file, `(name, text)`.
fn replay<T: Real + Send + Sync>(
    setup: &Setup,
    entries: &[log::Entry],
    (file, formats, rule): Exports<'_>,
    log_source: &str,
) -> Result<Vec<(String, String)>> {
    let mut live = Live::<T>::new(setup)?;
    let source = setup.source.as_str();
    let session = dao_engine::session::Session::<f64>::load(&setup.bytes).in_file(source)?;
    let grid = *session.problem().grid();
    let target = export::targets(session.problem()).in_file(source)?;
    let geo = file.map(|f| export::place(f, &grid, source)).transpose()?;
    let dims = live.control_dims();
    let mut steps = format!("step,weighted_variance\n{},{}\n", 0, live.weighted_variance()?);
    let mut flown: Vec<Vec<Option<[f64; dao_core::dynamics::CONTROL_CAP]>>> = vec![Vec::new(); dims.len()];
    let mut files = Vec::new();
    let mut next = entries.iter().peekable();
    for s in 0..live.steps() {
        let made = live.replans().len();
        let controls = live.controls(&Unwatched)?;
        if live.replans().len() > made {
            files.extend(replan_files(&live, file.zip(geo.as_ref()), (&grid, &target), formats, rule)?);
        }
        for (i, u) in controls.iter().enumerate() {
            flown[i].push(u.map(|u| core::array::from_fn(|c| u[c].as_f64())));
        }
        let at = s + 1;
        let empty = log::Entry { step: at, ..log::Entry::default() };
        let entry = next.next_if(|e| e.step == at).unwrap_or(&empty);
        live.assimilate(at, &entry.fixes, &entry.readings, &Unwatched).map_err(|e| match e {
            Error::Input { source: Some(field), message } => {
                let line = entry.line_of(&field);
                Error::input(format_args!("{log_source}: line {line} (step {at}): {field}"), message)
            }
            other => other,
        })?;
        let _ = writeln!(steps, "{at},{}", live.weighted_variance()?);
    }
    let mut replans = "step,horizon,evaluations,status,predicted_trace,predicted_effort\n".to_string();
    for r in live.replans() {
        let _ = writeln!(
            replans,
            "{},{},{},{},{},{}",
            r.step, r.horizon, r.evaluations, r.status, r.predicted_trace, r.predicted_effort
        );
    }
    files.push(("steps.csv".into(), steps));
    files.push(("controls.csv".into(), output::controls_csv(&flown, &dims)));
    files.push(("replans.csv".into(), replans));
    Ok(files)
}

/// The files of the replan just made at the live mission's step: its JSON and, with a
/// geography, its exports.
fn replan_files<T: Real + Send + Sync>(
    live: &Live<'_, T>,
    place: Option<(&HostFile, &Geography)>,
    (grid, target): (&dao_core::grid::Grid<f64>, &[f64]),
    formats: &[Format],
    rule: Thinning,
) -> Result<Vec<(String, String)>> {
    let s = live.step();
    let paths = live.plan_paths();
    let prefix = format!("replan-{s:04}");
    let lat_lon = match place {
        Some((_, geo)) => Some(
            paths
                .iter()
                .map(|p| p.iter().map(|q| geo.lat_lon(*q, "a replanned path")).collect::<Result<Vec<_>>>())
                .collect::<Result<Vec<_>>>()?,
        ),
        None => None,
    };
    let doc = json!({ "step": s, "paths": paths, "lat_lon": lat_lon });
    let text = serde_json::to_string_pretty(&doc).map_err(|e| Error::internal(format_args!("replan JSON: {e}")))?;
    let mut out = vec![(format!("{prefix}.json"), format!("{text}\n"))];
    if let Some((file, geo)) = place {
        let variance = live.variance();
        let layers = Layers { grid, target, variance: &variance };
        for (name, text) in export::render(file, geo, &paths, &layers, formats, rule)? {
            out.push((format!("{prefix}-{name}"), text));
        }
    }
    Ok(out)
}

//! `dao-host mission`: a simulated mission (truth, measurements, filter, replanning) of every
//! strategy on the same seeded worlds ([`dao_engine::mission`]), with its CSVs, summary, report and
//! figures.
//!
//! The flags are checked before anything runs; a bad one is one error line naming it (exit
//! code 2) and no output is written.

use std::path::PathBuf;

use clap::{Args, ValueEnum};
use dao_core::mission::Verification;

use crate::cli::positive_number;
use crate::plot::mission::{self as figures, Square};
use crate::progress::Bar;
use dao_engine::capacity::HostControls;
use dao_engine::error::{Error, InFile, Result};
use dao_engine::format::io::{self, write_atomic};
use dao_engine::format::staging::Staging;
use dao_engine::mission::lawnmower::Lawnmower;
use dao_engine::mission::output::{self, Notes};
use dao_engine::mission::strategy::Strategy;
use dao_engine::mission::{Request, Setup, simulate};
use dao_engine::session::Precision;

/// Arguments of `mission`.
#[derive(Debug, Args)]
#[command(after_help = "Defaults: T = 4 K and M = max(1, K / 5) for the scenario's horizon K, no current, \
    40 evaluations of J per replan, 10 seeds from 0, the strategies dao, open-loop and lawnmower, each at \
    knob 1, rolling verification, f64. For the mission preset (K = 50): T = 200, M = 10; its report uses \
    --current 0.15,0.1.\n\
    Outputs in DIR: one CSV per strategy and knob (dao.csv, open-loop.csv, lawnmower.csv, ...; dao-x0.1.csv \
    for a knob; one row per seed and step), replans.csv, pareto.csv, summary.json, report.md, \
    metrics.png/.svg, pareto.png/.svg, paths.png/.svg, run.gif.")]
pub struct MissionArgs {
    /// The scenario (.dao: postcard, otherwise JSON); its horizon K is the planning window.
    #[arg(value_name = "SCENARIO")]
    pub scenario: PathBuf,
    /// The mission's length and replanning.
    #[command(flatten)]
    pub replan: ReplanArgs,
    /// The current, length units per step added to every vehicle's position: CX,CY.
    #[arg(long, value_name = "CX,CY", allow_hyphen_values = true)]
    pub current: Option<String>,
    /// Standard deviation of a random walk of the current per axis and step.
    #[arg(long, value_name = "SIGMA", default_value_t = 0.0)]
    pub current_walk: f64,
    /// Number of seeds (worlds): each strategy flies each one.
    #[arg(long, value_name = "N", default_value_t = 10)]
    pub seeds: u64,
    /// The first seed; the runs use SEED, SEED + 1, ...
    #[arg(long, value_name = "SEED", default_value_t = 0)]
    pub seed: u64,
    /// Lose vehicle I (numbered from 0) at mission step STEP: it stops moving and measuring.
    #[arg(long, value_name = "I@STEP")]
    pub lose_vehicle: Option<String>,
    /// An ensemble mission (a scenario with an `ensemble` member): the true current of the
    /// field minus the ensemble's, length units per step: BX,BY [default: 0,0].
    #[arg(long, value_name = "BX,BY", allow_hyphen_values = true)]
    pub current_error: Option<String>,
    /// An ensemble mission: standard deviation of a random walk of that error per axis and step.
    #[arg(long, value_name = "SIGMA", default_value_t = 0.0)]
    pub current_error_walk: f64,
    /// The strategies to fly, comma-separated [default: dao,open-loop,lawnmower; for an
    /// ensemble scenario ensemble-dao,ensemble-open-loop,dao,lawnmower,greedy].
    #[arg(long, value_enum, value_delimiter = ',')]
    pub strategies: Option<Vec<Strategy>>,
    /// Scales of the control weight Qu that dao, dao-shrinking and open-loop plan with,
    /// comma-separated (each flown; effort is still counted with the scenario's Qu).
    #[arg(long, value_name = "S,...", value_delimiter = ',', allow_hyphen_values = true, default_values_t = [1.0])]
    pub effort_scales: Vec<f64>,
    /// The lawnmower's passes over its pattern in the mission, comma-separated (a pass is the
    /// pattern flown once; below 1 only its front part; above 1 its lanes back and forth).
    #[arg(long, value_name = "P,...", value_delimiter = ',', allow_hyphen_values = true, default_values_t = [1.0])]
    pub lawnmower_passes: Vec<f64>,
    /// The greedy baseline's speeds, in multiples of the lawnmower's one-pass speed,
    /// comma-separated.
    #[arg(long, value_name = "V,...", value_delimiter = ',', allow_hyphen_values = true, default_values_t = [1.0])]
    pub greedy_speeds: Vec<f64>,
    /// When each replanned forecast is verified: a rolling window past each plan, or the
    /// scenario's fixed step F.
    #[arg(long, value_enum, default_value_t = VerificationArg::Rolling)]
    pub verification: VerificationArg,
    /// The arithmetic of the filter and the planner.
    #[arg(long, value_enum, default_value_t = Precision::F64)]
    pub precision: Precision,
    /// Runs (strategy x seed) flown in parallel; the results are the same for any count.
    #[arg(long, value_name = "N", default_value_t = 1)]
    pub threads: usize,
    /// Threads each plan (and replan) is evaluated on; the results are the same for any count.
    #[arg(long, value_name = "N", default_value_t = 1)]
    pub plan_threads: usize,
    /// Output directory.
    #[arg(long, value_name = "DIR", default_value = "out/mission")]
    pub out: PathBuf,
    /// Skip the figures (PNG, SVG, GIF).
    #[arg(long)]
    pub no_figures: bool,
    /// Also write every run's measurement log and flown controls (a diagonal mission):
    /// ENTRY-seed-N.log.csv (`dao-host replay`'s input) and ENTRY-seed-N.controls.csv.
    #[arg(long)]
    pub logs: bool,
}

/// The length and replanning of a mission, flown (`mission`) or replayed (`replay`).
#[derive(Debug, Args)]
pub struct ReplanArgs {
    /// Mission length T in steps [default: 4 K; replay: the log's last step].
    #[arg(long, value_name = "T")]
    pub steps: Option<usize>,
    /// Replan every M steps (DAO) [default: max(1, K / 5)].
    #[arg(long, value_name = "M")]
    pub replan_every: Option<usize>,
    /// Wall-clock budget of each replan in seconds (not reproducible; instead of --evals).
    #[arg(long, value_name = "SECS", value_parser = positive_number, conflicts_with = "evals")]
    pub budget: Option<f64>,
    /// Evaluations of J per replan (deterministic).
    #[arg(long, value_name = "N", default_value_t = 40)]
    pub evals: usize,
}

/// `--verification`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum VerificationArg {
    /// `F' = K' + (F - K)` for each plan.
    Rolling,
    /// `F' = F - s`: the scenario's forecast step, counted from the mission's start.
    Fixed,
}

/// Parses `X,Y` (two finite numbers), the value of `flag`.
pub fn parse_current(flag: &str, s: &str) -> Result<[f64; 2]> {
    let bad = || Error::input(flag, format_args!("expected two finite numbers X,Y, got `{s}`"));
    let parts: Vec<&str> = s.split(',').collect();
    let [x, y] = parts.as_slice() else { return Err(bad()) };
    let (x, y): (f64, f64) = (x.trim().parse().map_err(|_| bad())?, y.trim().parse().map_err(|_| bad())?);
    if x.is_finite() && y.is_finite() { Ok([x, y]) } else { Err(bad()) }
}

/// Parses `I@STEP` (a vehicle number from 0 and a mission step; [`Request::options`] checks
/// them against the scenario).
pub fn parse_loss(s: &str) -> Result<(usize, usize)> {
    let bad = || {
        let why = format_args!("expected I@STEP (vehicle number from 0, mission step), got `{s}`");
        Error::input("--lose-vehicle", why)
    };
    let (i, at) = s.split_once('@').ok_or_else(bad)?;
    Ok((i.trim().parse().map_err(|_| bad())?, at.trim().parse().map_err(|_| bad())?))
}

/// The mission `args` ask for (their strings parsed, nothing checked against a scenario yet),
/// for a scenario with an ensemble member when `ensemble`.
pub fn request(args: &MissionArgs, ensemble: bool) -> Result<Request> {
    let pair = |flag: &str, v: &Option<String>| v.as_deref().map(|s| parse_current(flag, s)).transpose();
    Ok(Request {
        steps: args.replan.steps,
        replan_every: args.replan.replan_every,
        budget: args.replan.budget,
        evals: args.replan.evals,
        current: pair("--current", &args.current)?.unwrap_or([0.0; 2]),
        current_walk: args.current_walk,
        current_error: pair("--current-error", &args.current_error)?.unwrap_or([0.0; 2]),
        current_error_walk: args.current_error_walk,
        seeds: args.seeds,
        seed: args.seed,
        lose: args.lose_vehicle.as_deref().map(parse_loss).transpose()?,
        strategies: args.strategies.clone().unwrap_or_else(|| dao_engine::mission::default_strategies(ensemble)),
        effort_scales: args.effort_scales.clone(),
        lawnmower_passes: args.lawnmower_passes.clone(),
        greedy_speeds: args.greedy_speeds.clone(),
        verification: match args.verification {
            VerificationArg::Rolling => Verification::Rolling,
            VerificationArg::Fixed => Verification::Fixed,
        },
        precision: args.precision,
        threads: args.threads,
        plan_threads: args.plan_threads,
    })
}

/// Runs `dao-host mission`.
pub fn run(args: &MissionArgs) -> Result<()> {
    let file = dao_engine::format::ensemble::read(&args.scenario)?;
    let source = args.scenario.display().to_string();
    let (s, bytes) = (file.scenario, file.bytes);
    let options = request(args, file.ensemble.is_some())?.options(s.horizon.steps as usize, s.vehicles.len())?;
    let mut setup = Setup::new(&source, s, bytes, file.ensemble, options)?;
    if args.logs && setup.ensemble.is_some() {
        let why = "logs what a diagonal mission's sensors read; an ensemble mission's measurements are drawn \
                   in information form, and the live loop replays the diagonal filter";
        return Err(Error::input("--logs", why));
    }
    setup.options.log = args.logs;
    let step_seconds = file.geography.as_ref().map(|g| g.step_seconds);
    let o = &setup.options;
    // The lawnmower's pattern, for the report (and its errors before any run).
    let mut init = Box::new(HostControls::<f64>::empty());
    let model =
        dao_core::scenario::load::<f64, dao_engine::capacity::Grown>(&setup.bytes, &mut init).in_file(&source)?;
    let lawnmower = if o.strategies.iter().any(|s| matches!(s, Strategy::Lawnmower | Strategy::Greedy)) {
        let limits: Vec<_> = model.limits.iter().copied().collect();
        let who = if o.strategies.contains(&Strategy::Lawnmower) { "lawnmower" } else { "greedy baseline" };
        Some(Lawnmower::new(&setup.scenario, &model.problem, &limits, (o.steps, 1.0), who).in_file(&source)?)
    } else {
        None
    };
    let entries = o.entries();

    let g = &setup.scenario.grid;
    let square_grid = g.nx == g.ny && g.spacing[0] == g.spacing[1] && g.origin == [0.0, 0.0];
    let csvs: Vec<String> = entries.iter().map(|e| format!("{}.csv", e.name())).collect();
    let mut names: Vec<&str> = csvs.iter().map(String::as_str).collect();
    names.extend(["replans.csv", "pareto.csv", "summary.json", "report.md"]);
    if !args.no_figures {
        names.extend(["metrics.png", "metrics.svg", "pareto.png", "pareto.svg"]);
        if square_grid {
            names.extend(["paths.png", "paths.svg", "run.gif"]);
        }
    }
    let seeds: Vec<u64> = (o.first_seed..o.first_seed + o.seeds).collect();
    let logs: Vec<(String, String)> = if args.logs {
        entries
            .iter()
            .flat_map(|e| {
                seeds.iter().map(move |s| {
                    (format!("{}-seed-{s}.log.csv", e.name()), format!("{}-seed-{s}.controls.csv", e.name()))
                })
            })
            .collect()
    } else {
        Vec::new()
    };
    names.extend(logs.iter().flat_map(|(a, b)| [a.as_str(), b.as_str()]));
    // Every output is made in a hidden staging directory and moved into place at the end, so a
    // failure (or an interruption) leaves the output directory as it was.
    let stage = Staging::begin(&args.out, &names)?;

    let results = simulate(&setup, &Bar::new(true, "steps"))?;

    for (csv, runs) in csvs.iter().zip(&results.records) {
        write_atomic(&stage.path(csv), output::strategy_csv(runs).as_bytes())?;
    }
    write_atomic(&stage.path("replans.csv"), output::replans_csv(&results.records).as_bytes())?;
    if args.logs {
        let dims: Vec<usize> = model.problem.fleet().iter().map(|v| v.dynamics.control_dim()).collect();
        for ((log, controls), record) in logs.iter().zip(results.records.iter().flatten()) {
            let text = dao_engine::mission::log::write(&record.log, step_seconds);
            write_atomic(&stage.path(log), text.as_bytes())?;
            write_atomic(&stage.path(controls), output::controls_csv(&record.controls, &dims).as_bytes())?;
        }
    }
    let command = std::iter::once("dao-host".to_string()).chain(std::env::args().skip(1)).collect::<Vec<_>>().join(" ");
    let summary = output::summary(o, &source, &command, &results.records, results.seconds);
    let text = serde_json::to_string_pretty(&summary).map_err(|e| Error::internal(format_args!("summary: {e}")))?;
    write_atomic(&stage.path("summary.json"), format!("{text}\n").as_bytes())?;
    write_atomic(&stage.path("pareto.csv"), output::pareto_csv(&summary.strategies).as_bytes())?;

    let mut notes = Notes::default();
    if let Some(spec) = &setup.ensemble {
        let b = dao_engine::mission::world::builtin(spec, &source)?;
        let (k, f) = (setup.scenario.horizon.steps, setup.scenario.horizon.forecast);
        let members = if b.exact {
            "the prior's exact factor".to_string()
        } else {
            format!("{} members drawn fresh for every seed", b.members)
        };
        let analysis = spec
            .radius()
            .map_or("the global ETKF".to_string(), |r| format!("the LETKF with radius {}", output::sig(r)));
        notes.ensemble = Some(format!(
            "An ensemble mission: the field moves. The filter is an ensemble of {members}, carried by the ensemble's current ({}, {}) and diffusion {} with inflation {} per step, analysed by {analysis}; the planners' localisation is the scenario's. Every step's variance, RMSE and consistency are of the forecast from that step's analysis F - K = {} steps ahead, scored against the truth at that step.",
            b.current[0],
            b.current[1],
            b.diffusion,
            b.inflation,
            f.saturating_sub(k)
        ));
    }
    if let Some(l) = &lawnmower {
        let speeds: Vec<String> = (0..setup.scenario.vehicles.len()).map(|i| output::sig(l.speed(i))).collect();
        notes.lawnmower = Some(format!(
            "Reference variance p_ref = Σ t p0² / Σ t p0 = {}; the first vehicle's sensor has r(d²) = p_ref at d = {} \
             length units, so the {} lanes are {} apart; reference speeds (length units per step): {}.",
            output::sig(l.reference_variance),
            output::sig(l.reach),
            l.lanes.len(),
            output::sig(l.spacing),
            speeds.join(", ")
        ));
    }
    let names: Vec<String> = entries.iter().map(|e| e.name()).collect();
    let names: Vec<&str> = names.iter().map(String::as_str).collect();
    if !args.no_figures {
        let lost = o.lose.map_or(String::new(), |(i, at)| format!(" · vehicle {} lost at step {at}", i + 1));
        let error = if setup.ensemble.is_some() {
            format!(", current error ({}, {})", o.current_error.bias[0], o.current_error.bias[1])
        } else {
            String::new()
        };
        let title = format!(
            "{} · T = {}, M = {}, current ({}, {}){error}{lost} · {} seeds",
            args.scenario.file_name().map_or(source.clone(), |n| n.to_string_lossy().into_owned()),
            o.steps,
            o.replan_every,
            o.current[0],
            o.current[1],
            o.seeds
        );
        figures::metrics_figure(&stage.path("metrics"), &title, &names, &results.records)?;
        notes.figures.push("metrics.png".into());
        figures::pareto_figure(&stage.path("pareto"), &title, &summary.strategies)?;
        notes.figures.push("pareto.png".into());
        if square_grid {
            let square = Square { grid: g.nx as usize, side: g.spacing[0] * f64::from(g.nx.max(2) - 1) };
            // One panel per strategy: its entry at knob 1 (or its first), the first seed's run.
            let mut shown: Vec<usize> = Vec::new();
            for s in &o.strategies {
                let mine = || entries.iter().enumerate().filter(|(_, e)| e.strategy == *s);
                if let Some((k, _)) = mine().find(|(_, e)| e.knob == 1.0).or_else(|| mine().next()) {
                    shown.push(k);
                }
            }
            let first: Vec<&dao_engine::mission::run::Record> =
                shown.iter().filter_map(|&k| results.records.get(k).and_then(|r| r.first())).collect();
            let panel_names: Vec<&str> = shown.iter().map(|&k| names[k]).collect();
            let lanes = lawnmower.as_ref().map(|l| l.lanes.as_slice());
            let t = format!("{title} · executed paths over the final error, seed {}", o.first_seed);
            figures::paths_figure(&stage.path("paths"), &t, square, &panel_names, &first, lanes)?;
            notes.figures.push("paths.png".into());
            // The first entry's first seed kept the frames.
            if let Some(run) = results.records.first().and_then(|r| r.first()) {
                let t = format!("{} seed {}", names[0], o.first_seed);
                figures::gif(&stage.path("run.gif"), &t, square, run, 200)?;
                notes.figures.push("run.gif".into());
            }
        }
    }
    write_atomic(&stage.path("report.md"), output::report(&summary, &notes).as_bytes())?;
    let written = stage.commit()?;

    let mut text = String::new();
    for st in &summary.strategies {
        text.push_str(&format!(
            "{:<10} final weighted variance {} ± {}, RMSE {}, effort {}\n",
            st.name,
            output::sig(st.last.weighted_variance.mean),
            output::sig(st.last.weighted_variance.std),
            output::sig(st.last.weighted_rmse.mean),
            output::sig(st.last.effort.mean)
        ));
    }
    text.push_str(&format!("{} runs in {:.1} s; wrote:\n", o.seeds as usize * entries.len(), results.seconds));
    for w in &written {
        text.push_str(&format!("  {}\n", w.display()));
    }
    io::write_stdout(text.as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flags_parse_or_name_themselves() {
        assert_eq!(parse_current("--current", "0.15,-0.1").unwrap(), [0.15, -0.1]);
        assert_eq!(parse_current("--current-error", " 1 , 2 ").unwrap(), [1.0, 2.0]);
        for bad in ["", "1", "1,2,3", "a,b", "inf,0", "1;2"] {
            let e = parse_current("--current-error", bad).unwrap_err().to_string();
            assert!(e.starts_with("--current-error: expected two finite numbers X,Y"), "{bad}: {e}");
        }
        assert_eq!(parse_loss("1@100").unwrap(), (1, 100));
        assert_eq!(parse_loss(" 0 @ 0").unwrap(), (0, 0));
        for bad in ["1", "@5", "1@", "x@1", "1@-3"] {
            assert!(parse_loss(bad).unwrap_err().to_string().contains("expected I@STEP"), "{bad}");
        }
    }
}

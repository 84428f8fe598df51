//! The files a mission writes: per-step CSVs, the replans, a JSON summary and `report.md`.
//!
//! - `ENTRY.csv` (`dao.csv`, `open-loop.csv`, `lawnmower.csv`, ...; `dao-x0.1.csv` for a
//!   strategy flown at a knob setting, [`Entry::name`]): one row per seed and step `0..=T`:
//!   `seed,step,weighted_variance,weighted_rmse,consistency,within_two_sigma,effort,
//!   replan_evaluations,physical_effort,grid_rmse` (`effort` with the scenario's `Qu`,
//!   `physical_effort` `sum 1/2 |u|^2`; `replan_evaluations`: evaluations of `J` spent by a
//!   replan made at that step; `grid_rmse` over every cell). In an ensemble mission the
//!   variance, RMSE and consistency columns are of the forecast `F - K` steps past the step
//!   ([`crate::mission::world`]). No wall time is in them, so the same command gives the same
//!   bytes.
//! - `pareto.csv`: one row per entry: its strategy and knob and, over the seeds, the mean and
//!   standard deviation of the final and the mission-mean weighted variance and of the
//!   physical effort (the points of the Pareto fronts).
//! - `replans.csv`: one row per plan made: `strategy,seed,step,horizon,evaluations,status,
//!   predicted_trace,predicted_effort,seconds` (the plan's own prediction of its trace and
//!   effort terms, and the replan's wall time).
//! - `summary.json`: the settings, and per strategy the spread over seeds ([`Spread`]: mean,
//!   std, min, max) of the final metrics, of the replans and of their wall time.
//! - `report.md`: the same as tables, with the command, the settings and the figures.
//!
//! Numbers in the CSVs are Rust's shortest round-trip form of the `f64` values.

use std::fmt::Write as _;

use dao_core::dynamics::CONTROL_CAP;
use serde::Serialize;

use crate::mission::Options;
use crate::mission::metrics::{Row, Spread};
use crate::mission::run::Record;
use crate::mission::strategy::{Budget, Entry, Strategy};

/// The header of an entry's CSV.
pub const CSV_HEADER: &str = "seed,step,weighted_variance,weighted_rmse,consistency,within_two_sigma,effort,replan_evaluations,physical_effort,grid_rmse";

/// The CSV of one strategy's runs (one row per seed and step).
pub fn strategy_csv(records: &[Record]) -> String {
    let mut out = format!("{CSV_HEADER}\n");
    for r in records {
        for row in &r.rows {
            let _ = writeln!(
                out,
                "{},{},{},{},{},{},{},{},{},{}",
                r.seed,
                row.step,
                row.weighted_variance,
                row.weighted_rmse,
                row.consistency,
                row.within_two_sigma,
                row.effort,
                row.replan_evaluations,
                row.physical_effort,
                row.grid_rmse
            );
        }
    }
    out
}

/// The header of a run's controls CSV.
pub const CONTROLS_HEADER: &str = "step,vehicle,control";

/// The CSV of the controls flown, `controls[i][s]` for vehicle `i` at step `s`, the first
/// `dims[i]` components of each: one row per step and flying vehicle,
/// `step,vehicle,control` with the components separated by `;` (shortest round-trip form).
pub fn controls_csv(controls: &[Vec<Option<[f64; CONTROL_CAP]>>], dims: &[usize]) -> String {
    let mut out = format!("{CONTROLS_HEADER}\n");
    let steps = controls.iter().map(Vec::len).max().unwrap_or(0);
    for s in 0..steps {
        for (i, row) in controls.iter().enumerate() {
            if let Some(Some(u)) = row.get(s) {
                let c = dims.get(i).copied().unwrap_or(CONTROL_CAP).min(CONTROL_CAP);
                let parts: Vec<String> = u[..c].iter().map(|x| x.to_string()).collect();
                let _ = writeln!(out, "{s},{i},{}", parts.join(";"));
            }
        }
    }
    out
}

/// The CSV of every plan made.
pub fn replans_csv(records: &[Vec<Record>]) -> String {
    let mut out =
        String::from("strategy,seed,step,horizon,evaluations,status,predicted_trace,predicted_effort,seconds\n");
    for r in records.iter().flatten() {
        for p in &r.replans {
            let _ = writeln!(
                out,
                "{},{},{},{},{},{},{},{},{}",
                r.entry.name(),
                r.seed,
                p.step,
                p.horizon,
                p.evaluations,
                p.status,
                p.predicted_trace,
                p.predicted_effort,
                p.seconds
            );
        }
    }
    out
}

/// The final (step `T`) numbers of one strategy, spread over seeds.
#[derive(Debug, Clone, Serialize)]
pub struct Final {
    /// `sum_j t_j p_j`.
    pub weighted_variance: Spread,
    /// Weighted RMSE against the truth.
    pub weighted_rmse: Spread,
    /// RMSE over every cell against the truth.
    pub grid_rmse: Spread,
    /// Mean normalised squared error.
    pub consistency: Spread,
    /// Share within two sigma.
    pub within_two_sigma: Spread,
    /// Effort of the whole mission (the scenario's `Qu`).
    pub effort: Spread,
    /// Physical effort of the whole mission, `sum 1/2 |u|^2`.
    pub physical_effort: Spread,
    /// `sum_j t_j p_j + effort` at the end: the mission's value of DAO's objective `J`
    /// (trace term with `F = T`, plus the effort of every executed control).
    pub objective: Spread,
    /// The weighted variance averaged over steps `1..=T`.
    pub mean_weighted_variance: Spread,
}

/// One entry's summary.
#[derive(Debug, Clone, Serialize)]
pub struct StrategySummary {
    /// The entry's name ([`Entry::name`]): `dao`, `open-loop`, `lawnmower-x2`, ...
    pub name: String,
    /// Its strategy's name.
    pub strategy: &'static str,
    /// Its knob (see [`Entry`]).
    pub knob: f64,
    /// The final numbers.
    #[serde(rename = "final")]
    pub last: Final,
    /// The weighted variance at steps `T/4`, `T/2`, `3T/4` and `T`: `(step, spread)`.
    pub weighted_variance_at: Vec<(usize, Spread)>,
    /// Plans made per run.
    pub plans: Spread,
    /// Evaluations of `J` per run.
    pub evaluations: Spread,
    /// Wall time per plan (seconds), over every plan of every run.
    pub plan_seconds: Spread,
}

/// The JSON summary.
#[derive(Debug, Clone, Serialize)]
pub struct MissionSummary {
    /// The scenario file.
    pub scenario: String,
    /// The command line that made it.
    pub command: String,
    /// Mission length `T`.
    pub steps: usize,
    /// Replan interval `M`.
    pub replan_every: usize,
    /// `rolling` or `fixed`.
    pub verification: &'static str,
    /// `evaluations N` or `seconds S` per replan.
    pub budget: String,
    /// Current at step 0 (length units per step).
    pub current: [f64; 2],
    /// Standard deviation of its random walk per step.
    pub current_walk: f64,
    /// An ensemble mission's error of the water's current at step 0 (length units per step).
    pub current_error: [f64; 2],
    /// The standard deviation of that error's random walk per axis and step.
    pub current_error_walk: f64,
    /// The seeds.
    pub seeds: Vec<u64>,
    /// `(vehicle, step)` of a lost vehicle (vehicle numbered from 0).
    pub lose_vehicle: Option<(usize, usize)>,
    /// `f32` or `f64`.
    pub precision: &'static str,
    /// Wall time of all runs (seconds).
    pub wall_seconds: f64,
    /// Per entry, in the order of [`Options::entries`].
    pub strategies: Vec<StrategySummary>,
    /// The equal-effort comparison read off the Pareto fronts.
    pub equal_effort: Vec<EqualEffort>,
}

/// One strategy's front read at one effort.
#[derive(Debug, Clone, Serialize)]
pub struct FrontValue {
    /// The strategy's name.
    pub strategy: &'static str,
    /// Its final weighted variance at that effort, interpolated on its front (`None`: the
    /// effort is outside the efforts its settings spent).
    pub final_variance: Option<f64>,
    /// Its mission-mean weighted variance at that effort, likewise.
    pub mean_variance: Option<f64>,
}

/// The strategies compared at one physical effort.
#[derive(Debug, Clone, Serialize)]
pub struct EqualEffort {
    /// Which effort: `the lawnmower's` (its one-pass setting; when that is not flown, its first
    /// setting's, named as `lawnmower-x2's`), `a quarter of` that, or another lawnmower
    /// setting's.
    pub at: String,
    /// The physical effort `sum 1/2 |u|^2` compared at (the mean over seeds).
    pub effort: f64,
    /// One value per strategy flown, in the order of the entries.
    pub values: Vec<FrontValue>,
}

/// `y` at `x` on the polyline through `points` (`(x, y)` with `x > 0`, sorted by `x`), linear
/// in `log x`; `None` outside `[x_first, x_last]`.
fn on_front(points: &[(f64, f64)], x: f64) -> Option<f64> {
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * a.abs().max(b.abs());
    for w in points.windows(2) {
        let ((x0, y0), (x1, y1)) = (w[0], w[1]);
        if x >= x0 && x <= x1 && x1 > x0 && x0 > 0.0 {
            let f = (x / x0).ln() / (x1 / x0).ln();
            return Some(y0 + f * (y1 - y0));
        }
    }
    points.iter().find(|p| close(p.0, x)).map(|p| p.1)
}

/// The equal-effort comparison of `entries`: every strategy's front at the lawnmower's effort,
/// at a quarter of it, and at the effort of each of the lawnmower's other settings (nothing
/// without a lawnmower).
pub fn equal_effort(entries: &[StrategySummary]) -> Vec<EqualEffort> {
    let lawnmower = Strategy::Lawnmower.name();
    let mowers: Vec<&StrategySummary> = entries.iter().filter(|e| e.strategy == lawnmower).collect();
    let Some(mower) = mowers.iter().find(|e| e.knob == 1.0).or(mowers.first()) else { return Vec::new() };
    let own = mower.last.physical_effort.mean;
    let mut names: Vec<&'static str> = Vec::new();
    for e in entries {
        if !names.contains(&e.strategy) {
            names.push(e.strategy);
        }
    }
    let front = |name: &str, f: &dyn Fn(&StrategySummary) -> f64| {
        let mut p: Vec<(f64, f64)> =
            entries.iter().filter(|e| e.strategy == name).map(|e| (e.last.physical_effort.mean, f(e))).collect();
        p.sort_by(|a, b| a.0.total_cmp(&b.0));
        p
    };
    // Named for its one-pass setting when it is flown, else for the setting it is.
    let name = if mower.knob == 1.0 { "the lawnmower's".to_string() } else { format!("{}'s", mower.name) };
    let quarter = format!("a quarter of {name}");
    let mut efforts = vec![(name, own), (quarter, own / 4.0)];
    for m in &mowers {
        if !core::ptr::eq(*m, *mower) {
            efforts.push((format!("{}'s", m.name), m.last.physical_effort.mean));
        }
    }
    efforts.sort_by(|a, b| a.1.total_cmp(&b.1));
    efforts
        .into_iter()
        .map(|(at, effort)| EqualEffort {
            at,
            effort,
            values: names
                .iter()
                .map(|&strategy| FrontValue {
                    strategy,
                    final_variance: on_front(&front(strategy, &|e| e.last.weighted_variance.mean), effort),
                    mean_variance: on_front(&front(strategy, &|e| e.last.mean_weighted_variance.mean), effort),
                })
                .collect(),
        })
        .collect()
}

/// `pareto.csv`: one row per entry (see the module docs).
pub fn pareto_csv(entries: &[StrategySummary]) -> String {
    let mut out = String::from(
        "strategy,knob,name,final_weighted_variance,final_weighted_variance_std,mean_weighted_variance,\
         mean_weighted_variance_std,physical_effort,physical_effort_std\n",
    );
    for e in entries {
        let l = &e.last;
        let _ = writeln!(
            out,
            "{},{},{},{},{},{},{},{},{}",
            e.strategy,
            e.knob,
            e.name,
            l.weighted_variance.mean,
            l.weighted_variance.std,
            l.mean_weighted_variance.mean,
            l.mean_weighted_variance.std,
            l.physical_effort.mean,
            l.physical_effort.std
        );
    }
    out
}

/// The budget in words.
pub fn budget_words(b: Budget) -> String {
    match b {
        Budget::Evaluations(n) => format!("{n} evaluations per replan"),
        Budget::Seconds(s) => format!("{s} s per replan"),
    }
}

/// The summary of `records` (`records[strategy][seed]`).
pub fn summary(options: &Options, scenario: &str, command: &str, records: &[Vec<Record>], wall: f64) -> MissionSummary {
    let strategies: Vec<StrategySummary> =
        options.entries().iter().zip(records).map(|(e, runs)| strategy_summary(*e, runs, options.steps)).collect();
    let equal_effort = equal_effort(&strategies);
    MissionSummary {
        scenario: scenario.to_string(),
        command: command.to_string(),
        steps: options.steps,
        replan_every: options.replan_every,
        verification: match options.verification {
            dao_core::mission::Verification::Rolling => "rolling",
            dao_core::mission::Verification::Fixed => "fixed",
        },
        budget: budget_words(options.budget),
        current: options.current,
        current_walk: options.current_walk,
        current_error: options.current_error.bias,
        current_error_walk: options.current_error.walk,
        seeds: (0..options.seeds).map(|k| options.first_seed + k).collect(),
        lose_vehicle: options.lose,
        precision: options.precision.name(),
        wall_seconds: wall,
        strategies,
        equal_effort,
    }
}

/// The spread of `f(row at step)` over runs.
fn at(runs: &[Record], step: usize, f: impl Fn(&Row) -> f64) -> Spread {
    let v: Vec<f64> = runs.iter().filter_map(|r| r.rows.get(step)).map(f).collect();
    Spread::of(&v)
}

fn strategy_summary(e: Entry, runs: &[Record], steps: usize) -> StrategySummary {
    let last = Final {
        weighted_variance: at(runs, steps, |r| r.weighted_variance),
        weighted_rmse: at(runs, steps, |r| r.weighted_rmse),
        grid_rmse: at(runs, steps, |r| r.grid_rmse),
        consistency: at(runs, steps, |r| r.consistency),
        within_two_sigma: at(runs, steps, |r| r.within_two_sigma),
        effort: at(runs, steps, |r| r.effort),
        physical_effort: at(runs, steps, |r| r.physical_effort),
        objective: at(runs, steps, |r| r.weighted_variance + r.effort),
        mean_weighted_variance: Spread::of(
            &runs
                .iter()
                .map(|r| {
                    let later = r.rows.get(1..).unwrap_or(&[]);
                    later.iter().map(|x| x.weighted_variance).sum::<f64>() / later.len().max(1) as f64
                })
                .collect::<Vec<f64>>(),
        ),
    };
    let quarters = [steps / 4, steps / 2, 3 * steps / 4, steps];
    let weighted_variance_at = quarters.iter().map(|q| (*q, at(runs, *q, |r| r.weighted_variance))).collect();
    let plans: Vec<f64> = runs.iter().map(|r| r.replans.len() as f64).collect();
    let evaluations: Vec<f64> = runs.iter().map(|r| r.replans.iter().map(|p| p.evaluations as f64).sum()).collect();
    let seconds: Vec<f64> = runs.iter().flat_map(|r| r.replans.iter().map(|p| p.seconds)).collect();
    StrategySummary {
        name: e.name(),
        strategy: e.strategy.name(),
        knob: e.knob,
        last,
        weighted_variance_at,
        plans: Spread::of(&plans),
        evaluations: Spread::of(&evaluations),
        plan_seconds: Spread::of(&seconds),
    }
}

/// `x` with four significant digits (no exponent between 1e-3 and 1e6).
pub fn sig(x: f64) -> String {
    let a = x.abs();
    if a == 0.0 {
        "0".into()
    } else if !(1e-3..1e6).contains(&a) {
        format!("{x:.3e}")
    } else {
        let digits = (3 - a.log10().floor() as i32).max(0) as usize;
        format!("{x:.digits$}")
    }
}

/// `mean ± std [min, max]`.
fn spread(s: &Spread) -> String {
    format!("{} ± {} [{}, {}]", sig(s.mean), sig(s.std), sig(s.min), sig(s.max))
}

/// Extra lines of the report: the lawnmower's pattern, the figures.
#[derive(Debug, Clone, Default)]
pub struct Notes {
    /// Lines about the ensemble of an ensemble mission (Markdown).
    pub ensemble: Option<String>,
    /// Lines about the lawnmower's pattern (Markdown).
    pub lawnmower: Option<String>,
    /// The figure files, relative to the report.
    pub figures: Vec<String>,
}

/// `report.md`.
pub fn report(summary: &MissionSummary, notes: &Notes) -> String {
    let mut o = String::new();
    let _ = writeln!(o, "# Mission report: {}\n", summary.scenario);
    let _ = writeln!(o, "Made by:\n\n    {}\n", summary.command);
    let lose = summary.lose_vehicle.map_or("none".to_string(), |(v, s)| format!("vehicle {v} (from 0) at step {s}"));
    let _ = writeln!(
        o,
        "Mission: T = {} steps, replanning every M = {} steps ({} verification), budget {}, current ({}, {}) length \
         units per step (random walk {} per step), {} seeds ({}..={}), lost vehicle: {lose}, {} arithmetic. All runs \
         took {:.1} s of wall time.\n",
        summary.steps,
        summary.replan_every,
        summary.verification,
        summary.budget,
        summary.current[0],
        summary.current[1],
        summary.current_walk,
        summary.seeds.len(),
        summary.seeds.first().copied().unwrap_or(0),
        summary.seeds.last().copied().unwrap_or(0),
        summary.precision,
        summary.wall_seconds
    );
    if let Some(e) = &notes.ensemble {
        let _ = writeln!(
            o,
            "{e} The water's true current differs from the ensemble's by ({}, {}) length units per step (random walk {} per step).\n",
            summary.current_error[0], summary.current_error[1], summary.current_error_walk
        );
    }
    if let Some(first) = summary.equal_effort.first() {
        o.push_str(
            "## Equal effort\n\nEach strategy's weighted variance at the same physical effort (Σ ½|u|², the mean over \
             seeds), read off its Pareto front (`pareto.csv`, `pareto.png`: one point per setting of its knob, \
             interpolated linearly in log effort; `-` where that effort is outside what its settings spent), at the \
             lawnmower's one-pass effort, a quarter of it, and the efforts of its other settings.\n",
        );
        type Pick = fn(&FrontValue) -> Option<f64>;
        let tables: [(&str, Pick); 2] =
            [("final Σ t p", |v| v.final_variance), ("mission-mean Σ t p (steps 1..T)", |v| v.mean_variance)];
        let show = |x: Option<f64>| x.map_or("-".to_string(), sig);
        for (what, pick) in tables {
            let _ = write!(o, "\n{what} at equal effort:\n\n| effort | at |");
            for v in &first.values {
                let _ = write!(o, " {} |", v.strategy);
            }
            o.push_str("\n|---|---|");
            for _ in &first.values {
                o.push_str("---|");
            }
            o.push('\n');
            for e in &summary.equal_effort {
                let _ = write!(o, "| {} | {} |", sig(e.effort), e.at);
                for v in &e.values {
                    let _ = write!(o, " {} |", show(pick(v)));
                }
                o.push('\n');
            }
        }
        o.push('\n');
    }
    let _ =
        writeln!(o, "## At the end of the mission (step {}), over the seeds: mean ± std [min, max]\n", summary.steps);
    o.push_str("| strategy | weighted variance Σ t p | weighted RMSE | grid RMSE | consistency (≈ 1) | within 2σ (≈ 0.95) | effort Σ ½ uᵀQu | Σ t p + effort | physical effort Σ ½ \\|u\\|² |\n");
    o.push_str("|---|---|---|---|---|---|---|---|---|\n");
    for s in &summary.strategies {
        let f = &s.last;
        let _ = writeln!(
            o,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            s.name,
            spread(&f.weighted_variance),
            spread(&f.weighted_rmse),
            spread(&f.grid_rmse),
            spread(&f.consistency),
            spread(&f.within_two_sigma),
            spread(&f.effort),
            spread(&f.objective),
            spread(&f.physical_effort)
        );
    }
    o.push_str("\n## Weighted variance along the mission (mean over the seeds)\n\n| strategy | mean over steps 1..T |");
    let steps: Vec<usize> =
        summary.strategies.first().map_or(Vec::new(), |s| s.weighted_variance_at.iter().map(|x| x.0).collect());
    for s in &steps {
        let _ = write!(o, " step {s} |");
    }
    o.push_str("\n|---|---|");
    for _ in &steps {
        o.push_str("---|");
    }
    o.push('\n');
    for s in &summary.strategies {
        let _ = write!(o, "| {} | {} |", s.name, spread(&s.last.mean_weighted_variance));
        for (_, v) in &s.weighted_variance_at {
            let _ = write!(o, " {} |", sig(v.mean));
        }
        o.push('\n');
    }
    o.push_str("\n## Planning\n\n| strategy | plans per run | evaluations per run | wall time per plan (s): mean [min, max] |\n|---|---|---|---|\n");
    for s in &summary.strategies {
        let _ = writeln!(
            o,
            "| {} | {} | {} | {} [{}, {}] |",
            s.name,
            sig(s.plans.mean),
            sig(s.evaluations.mean),
            sig(s.plan_seconds.mean),
            sig(s.plan_seconds.min),
            sig(s.plan_seconds.max)
        );
    }
    if let Some(l) = &notes.lawnmower {
        let _ = writeln!(o, "\n## The lawnmower's pattern\n\n{l}");
    }
    if !notes.figures.is_empty() {
        o.push_str("\n## Figures\n\n");
        for f in &notes.figures {
            let _ = writeln!(o, "![{f}]({f})\n");
        }
    }
    o
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn significant_digits() {
        assert_eq!(sig(1234.5678), "1235");
        assert_eq!(sig(12.345678), "12.35");
        assert_eq!(sig(0.012345), "0.01235");
        assert_eq!(sig(0.0), "0");
        assert_eq!(sig(2.5e-5), "2.500e-5");
    }

    #[test]
    fn fronts_interpolate_in_log_effort_and_not_beyond() {
        // Closed form: halfway in log between efforts 10 and 1000 is 100.
        let p = [(10.0, 4.0), (1000.0, 2.0)];
        assert_eq!(on_front(&p, 100.0), Some(3.0));
        assert_eq!(on_front(&p, 10.0), Some(4.0));
        assert_eq!(on_front(&p, 1000.0), Some(2.0));
        assert_eq!(on_front(&p, 9.0), None);
        assert_eq!(on_front(&p, 1001.0), None);
        assert_eq!(on_front(&[(5.0, 1.0)], 5.0), Some(1.0));
        assert_eq!(on_front(&[], 5.0), None);
    }
}

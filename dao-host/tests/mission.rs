//! `dao-host mission` on small, fast configurations: the files it writes, the section-3
//! identity through the host's loop, replanning against the open-loop plan under a current,
//! reproducibility from the seed, a lost vehicle, the growing preset, and bad flags.
//!
//! (In the dao-host package because only its own tests can locate the binary; see `common`.)

use std::collections::BTreeSet;
use std::fs;
use std::path::Path;

use crate::common::{dao_host, ok};

/// The mission preset on 15 x 15 points with horizon `k`, as `name` in `dir`; with `scaled`,
/// the target weights are `t = (50 / 14)^2`: the cell area of this grid over that of the 51 x 51
/// preset, so that the trace term weighs against the effort as on the full preset (with `t = 1`
/// a coarse grid makes every move too dear and the plans barely leave the start).
fn small(dir: &Path, name: &str, k: u32, scaled: bool) {
    ok(&["preset", "mission", "--grid", "15", "--steps", &k.to_string(), "-o", name], dir);
    if scaled {
        let path = dir.join(name);
        let mut v: serde_json::Value = serde_json::from_str(&fs::read_to_string(&path).unwrap()).unwrap();
        v["field"]["t"] = serde_json::json!({ "uniform": (50.0f64 / 14.0).powi(2) });
        fs::write(&path, serde_json::to_string_pretty(&v).unwrap()).unwrap();
    }
}

/// One parsed row of a strategy's CSV.
#[derive(Debug, Clone, PartialEq)]
struct Row {
    seed: u64,
    step: usize,
    values: Vec<f64>,
    evaluations: usize,
}

/// The rows of `path` (header checked).
fn rows(path: &Path) -> Vec<Row> {
    let text = fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some(
            "seed,step,weighted_variance,weighted_rmse,consistency,within_two_sigma,effort,replan_evaluations,\
             physical_effort,grid_rmse"
        )
    );
    lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            assert_eq!(f.len(), 10, "{l}");
            Row {
                seed: f[0].parse().unwrap(),
                step: f[1].parse().unwrap(),
                values: f[2..7].iter().chain(&f[8..10]).map(|x| x.parse().unwrap()).collect(),
                evaluations: f[7].parse().unwrap(),
            }
        })
        .collect()
}

/// The JSON summary in `dir`.
fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

/// The mean over seeds of the final weighted variance of `strategy` in a summary.
fn final_variance(s: &serde_json::Value, strategy: &str) -> f64 {
    let all = s["strategies"].as_array().unwrap();
    let st = all.iter().find(|x| x["name"] == strategy).unwrap();
    st["final"]["weighted_variance"]["mean"].as_f64().unwrap()
}

/// (a) Every file exists; each strategy's CSV has one row per seed and step `0..=T`, every
/// number finite and the consistency numbers plausible; the report has a row per strategy.
#[test]
fn every_output_is_written_with_one_row_per_seed_and_step() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    small(d, "small.json", 10, false);
    let out =
        ok(&["mission", "small.json", "--steps", "30", "--seeds", "3", "--current", "0.3,0.2", "--out", "out"], d);
    assert!(out.contains("dao ") && out.contains("lawnmower"), "{out}");
    let o = d.join("out");
    for f in ["metrics.png", "metrics.svg", "paths.png", "paths.svg", "report.md", "replans.csv", "summary.json"] {
        assert!(fs::metadata(o.join(f)).unwrap().len() > 500, "{f}");
    }
    let gif = fs::read(o.join("run.gif")).unwrap();
    assert!(gif.starts_with(b"GIF89a") && gif.len() > 10_000, "run.gif");
    for strategy in ["dao", "open-loop", "lawnmower"] {
        let rows = rows(&o.join(format!("{strategy}.csv")));
        assert_eq!(rows.len(), 3 * 31, "{strategy}");
        let keys: BTreeSet<(u64, usize)> = rows.iter().map(|r| (r.seed, r.step)).collect();
        let expected: BTreeSet<(u64, usize)> = (0..3).flat_map(|s| (0..=30).map(move |k| (s, k))).collect();
        assert_eq!(keys, expected, "{strategy}");
        for r in &rows {
            assert!(r.values.iter().all(|v| v.is_finite()), "{strategy}: {r:?}");
            assert!((0.3..3.0).contains(&r.values[2]), "{strategy}: consistency {r:?}");
            assert!((0.7..=1.0).contains(&r.values[3]), "{strategy}: 2-sigma share {r:?}");
        }
        // The effort only grows.
        for w in rows.windows(2).filter(|w| w[0].seed == w[1].seed) {
            assert!(w[1].values[4] >= w[0].values[4], "{strategy}: effort fell");
        }
    }
    let s = summary(&o);
    assert_eq!(s["seeds"].as_array().unwrap().len(), 3);
    assert_eq!(s["strategies"].as_array().unwrap().len(), 3);
    let report = fs::read_to_string(o.join("report.md")).unwrap();
    for strategy in ["| dao |", "| open-loop |", "| lawnmower |"] {
        assert!(report.matches(strategy).count() >= 3, "report.md lacks rows for {strategy}");
    }
    assert!(report.contains("lanes are"), "report.md lacks the lawnmower's rule");
}

/// (b) docs/math.md section 12 through the host: no current, a linear field, the first plan
/// flown for its whole window (M = K = 10, F = K): the filter's weighted variance at step 10 is
/// the trace term the first plan predicted, to rounding (f64), and so is the effort. With a
/// current the executed path leaves the plan and the two part, which shows the comparison can
/// fail.
#[test]
fn the_first_window_flies_the_predicted_variance() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    small(d, "small.json", 10, true);
    let gap = |current: &str, out: &str| -> (f64, f64) {
        let args = [
            "mission",
            "small.json",
            "--steps",
            "30",
            "--replan-every",
            "10",
            "--seeds",
            "1",
            "--strategies",
            "dao",
            "--no-figures",
            "--current",
            current,
            "--out",
            out,
        ];
        ok(&args, d);
        let replans = fs::read_to_string(d.join(out).join("replans.csv")).unwrap();
        let first: Vec<&str> = replans.lines().nth(1).unwrap().split(',').collect();
        assert_eq!((first[0], first[2], first[3]), ("dao", "0", "10"), "the first plan: {first:?}");
        let (trace, effort): (f64, f64) = (first[6].parse().unwrap(), first[7].parse().unwrap());
        let row = rows(&d.join(out).join("dao.csv")).into_iter().find(|r| r.step == 10).unwrap();
        assert!(trace > 0.0 && effort > 0.0);
        ((row.values[0] - trace).abs() / trace, (row.values[4] - effort).abs() / effort)
    };
    let (variance, effort) = gap("0,0", "still");
    assert!(variance < 1e-12 && effort < 1e-12, "identity: relative gaps {variance:e}, {effort:e}");
    let (variance, _) = gap("0.3,0.2", "drift");
    assert!(variance > 1e-6, "with a current the executed variance must differ: {variance:e}");
}

/// (c) Replanning is no worse than the open-loop plan under a current. Configuration: 15 x 15
/// points with the preset's trace/effort balance (see `small`), K = 30, T = 90, M = 6, current
/// (0.3, 0.2) with a random walk of 0.01 per step, three seeds, 40 evaluations per replan (the
/// open-loop plan gets the 15 replans' 600 in one search).
///
/// The margin, 2 %: both plans are local optima found with a finite budget, and the open-loop
/// plan optimises exactly the final variance (its forecast step is T) while DAO's rolling
/// windows look K steps ahead; where the current does not matter that mismatch can favour the
/// open loop (on the 51 x 51 preset with K = 50, T = 150 and no current we measured it 0.4 %
/// ahead). The current costs the open-loop plan far more than the margin here, which the test
/// checks too, so the comparison is not vacuous (measured: open loop 224 under the random walk
/// alone, 237 with the current, DAO 199).
#[test]
fn replanning_is_no_worse_than_open_loop_under_a_current() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    small(d, "c.json", 30, true);
    let run = |current: &str, out: &str| {
        let args = [
            "mission",
            "c.json",
            "--steps",
            "90",
            "--seeds",
            "3",
            "--strategies",
            "dao,open-loop",
            "--current",
            current,
            "--current-walk",
            "0.01",
            "--no-figures",
            "--out",
            out,
        ];
        ok(&args, d);
        summary(&d.join(out))
    };
    let drift = run("0.3,0.2", "drift");
    let (dao, open) = (final_variance(&drift, "dao"), final_variance(&drift, "open-loop"));
    println!("final weighted variance under the current: dao {dao}, open loop {open}");
    assert!(dao <= open * 1.02, "DAO {dao} worse than open loop {open} beyond the 2 % margin");
    let still = run("0,0", "still");
    let open_still = final_variance(&still, "open-loop");
    assert!(open > open_still * 1.02, "the current must matter: open loop {open} vs {open_still} without it");
}

/// The shrinking horizon (`K' = T - s`) without a current, at the control-weight scale
/// `c = 0.1`: its first plan is the open-loop plan (the same prediction, to the bit), and every
/// replan starts from the shifted tail of the last plan, which is a candidate, so the mission's
/// own objective (final weighted variance plus `c` times all effort, with `F = K` so the plans
/// are verified at `T`) never rises from one plan to the next (each plan's prediction plus the
/// weighted effort flown before it) and ends at or below the open-loop plan's on every seed, to
/// f64 rounding and no more. At this scale the replans improve on their warm starts by far more
/// than rounding (the test checks it), so the comparison is not vacuous.
#[test]
fn a_shrinking_horizon_never_loses_to_its_open_loop_plan() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    small(d, "s.json", 10, true);
    let args = [
        "mission",
        "s.json",
        "--steps",
        "30",
        "--seeds",
        "3",
        "--evals",
        "8",
        "--strategies",
        "open-loop,dao-shrinking",
        "--effort-scales",
        "0.1",
        "--no-figures",
        "--out",
        "out",
    ];
    ok(&args, d);
    let c = 0.1;
    let o = d.join("out");
    let (open, shrinking) = (rows(&o.join("open-loop-x0.1.csv")), rows(&o.join("dao-shrinking-x0.1.csv")));
    for seed in 0..3u64 {
        let end = |rows: &[Row]| rows.iter().find(|r| r.seed == seed && r.step == 30).unwrap().values.clone();
        let (a, b) = (end(&open), end(&shrinking));
        // values: weighted variance, RMSE, consistency, within 2 sigma, effort, physical effort.
        let (objective_open, objective_shrinking) = (a[0] + c * a[4], b[0] + c * b[4]);
        println!(
            "seed {seed}: open loop {objective_open} (variance {}, effort {}), shrinking {objective_shrinking} (variance {}, effort {})",
            a[0], a[4], b[0], b[4]
        );
        assert!(
            objective_shrinking <= objective_open * (1.0 + 1e-13),
            "seed {seed}: shrinking {objective_shrinking} above open loop {objective_open}"
        );
    }
    let replans = fs::read_to_string(o.join("replans.csv")).unwrap();
    let plans: Vec<Vec<&str>> = replans.lines().skip(1).map(|l| l.split(',').collect()).collect();
    let first =
        |name: &str, seed: &str| plans.iter().find(|p| p[0] == name && p[1] == seed && p[2] == "0").unwrap().clone();
    for seed in ["0", "1", "2"] {
        let (a, b) = (first("open-loop-x0.1", seed), first("dao-shrinking-x0.1", seed));
        assert_eq!((a[3], a[4], a[6], a[7]), (b[3], b[4], b[6], b[7]), "seed {seed}: the first plans differ");
    }
    // Horizons shrink to the end: a plan made at step s runs T - s steps.
    let mine: Vec<&Vec<&str>> = plans.iter().filter(|p| p[0] == "dao-shrinking-x0.1").collect();
    assert!(mine.len() >= 3 * 10, "{} plans", mine.len());
    for p in &mine {
        assert_eq!(p[3].parse::<usize>().unwrap(), 30 - p[2].parse::<usize>().unwrap(), "{p:?}");
    }
    // The mission objective as each plan saw it: its predicted trace and (scaled) effort terms
    // plus the weighted effort flown before it was made.
    let flown = |seed: &str, step: usize| {
        let s: u64 = seed.parse().unwrap();
        shrinking.iter().find(|r| r.seed == s && r.step == step).unwrap().values[4]
    };
    let seen = |p: &Vec<&str>| {
        let step: usize = p[2].parse().unwrap();
        p[6].parse::<f64>().unwrap() + p[7].parse::<f64>().unwrap() + c * flown(p[1], step)
    };
    let mut improved = 0;
    for w in mine.windows(2).filter(|w| w[0][1] == w[1][1]) {
        let (before, after) = (seen(w[0]), seen(w[1]));
        assert!(
            after <= before * (1.0 + 1e-13),
            "seed {}: the objective rose at step {}: {before} -> {after}",
            w[1][1],
            w[1][2]
        );
        if after < before * (1.0 - 1e-6) {
            improved += 1;
        }
    }
    assert!(improved >= 3, "only {improved} replans improved on their warm start: the test would not see a loss");
}

/// `--effort-scales`, `--lawnmower-passes` and `--greedy-speeds` fly each setting as its own
/// entry; `pareto.csv` has one row per entry, more lawnmower passes cost more effort, and the
/// report leads with the equal-effort table read off the fronts.
#[test]
fn knob_settings_give_pareto_fronts_and_an_equal_effort_table() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    small(d, "p.json", 10, true);
    let args = [
        "mission",
        "p.json",
        "--steps",
        "30",
        "--seeds",
        "2",
        "--evals",
        "8",
        "--strategies",
        "dao,lawnmower,greedy",
        "--effort-scales",
        "1,0.1",
        "--lawnmower-passes",
        "0.5,1,2",
        "--greedy-speeds",
        "0.5,1",
        "--out",
        "out",
    ];
    ok(&args, d);
    let o = d.join("out");
    for f in [
        "dao-x1.csv",
        "dao-x0.1.csv",
        "lawnmower-x0.5.csv",
        "lawnmower-x1.csv",
        "lawnmower-x2.csv",
        "greedy-x0.5.csv",
        "greedy-x1.csv",
        "pareto.png",
        "pareto.svg",
    ] {
        assert!(fs::metadata(o.join(f)).unwrap().len() > 100, "{f}");
    }
    let pareto = fs::read_to_string(o.join("pareto.csv")).unwrap();
    let lines: Vec<&str> = pareto.lines().collect();
    assert_eq!(lines.len(), 1 + 7, "{pareto}");
    let effort = |name: &str| -> f64 {
        let l = lines.iter().find(|l| l.split(',').nth(2) == Some(name)).unwrap();
        l.split(',').nth(7).unwrap().parse().unwrap()
    };
    assert!(effort("lawnmower-x0.5") < effort("lawnmower-x1") && effort("lawnmower-x1") < effort("lawnmower-x2"));
    // The physical effort in pareto.csv is the CSV's last row's, averaged over the seeds.
    let mower = rows(&o.join("lawnmower-x1.csv"));
    let ends: Vec<f64> = mower.iter().filter(|r| r.step == 30).map(|r| r.values[5]).collect();
    assert_eq!(effort("lawnmower-x1"), (ends[0] + ends[1]) / 2.0);
    let report = fs::read_to_string(o.join("report.md")).unwrap();
    let first_table = report.find("## Equal effort").unwrap();
    assert!(first_table < report.find("## At the end").unwrap(), "the equal-effort table must lead");
    let s = summary(&o);
    let eq = s["equal_effort"].as_array().unwrap();
    // The one-pass effort, a quarter of it and the two other settings', in effort order.
    let at: Vec<&str> = eq.iter().map(|e| e["at"].as_str().unwrap()).collect();
    assert_eq!(at.len(), 4, "{at:?}");
    assert!(at.contains(&"the lawnmower's") && at.contains(&"lawnmower-x2's"), "{at:?}");
    assert!(eq.windows(2).all(|w| w[0]["effort"].as_f64() <= w[1]["effort"].as_f64()));
    // At the lawnmower's own effort its front gives back its own final variance.
    let own_at = eq.iter().find(|e| e["at"] == "the lawnmower's").unwrap();
    let own = own_at["values"].as_array().unwrap().iter().find(|v| v["strategy"] == "lawnmower").unwrap();
    let mower_final = final_variance(&s, "lawnmower-x1");
    assert!((own["final_variance"].as_f64().unwrap() - mower_final).abs() <= 1e-12 * mower_final);
}

/// (d) The same command gives the same CSV bytes, for any thread count; another first seed
/// gives other bytes, and within one run the seeds differ.
#[test]
fn same_seed_same_bytes_other_seed_other_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    small(d, "small.json", 10, true);
    let base = ["mission", "small.json", "--steps", "20", "--seeds", "2", "--current", "0.3,0.2", "--current-walk"];
    let all = "dao,dao-shrinking,open-loop,lawnmower,greedy";
    let run = |extra: &[&str], out: &str| {
        let mut args: Vec<&str> = base.to_vec();
        args.extend_from_slice(&["0.01", "--no-figures", "--strategies", all, "--out", out]);
        args.extend_from_slice(extra);
        ok(&args, d);
    };
    run(&[], "a");
    run(&["--threads", "2", "--plan-threads", "3"], "b");
    run(&["--seed", "5"], "c");
    for f in ["dao.csv", "dao-shrinking.csv", "open-loop.csv", "lawnmower.csv", "greedy.csv"] {
        let (a, b, c) = (
            fs::read(d.join("a").join(f)).unwrap(),
            fs::read(d.join("b").join(f)).unwrap(),
            fs::read(d.join("c").join(f)).unwrap(),
        );
        assert_eq!(a, b, "{f}: not reproducible");
        assert_ne!(a, c, "{f}: another seed gave the same bytes");
        let rows = rows(&d.join("a").join(f));
        let (s0, s1): (Vec<&Row>, Vec<&Row>) = rows.iter().partition(|r| r.seed == 0);
        assert_ne!(s0.last().unwrap().values, s1.last().unwrap().values, "{f}: two seeds gave the same run");
    }
}

/// A vehicle lost mid-mission: DAO replans at that step, the open-loop plan does not, and losing
/// a vehicle from the start leaves more variance than keeping it, for every strategy.
#[test]
fn a_lost_vehicle_makes_dao_replan_and_costs_variance() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    small(d, "small.json", 10, true);
    let run = |extra: &[&str], out: &str| {
        let mut args = vec!["mission", "small.json", "--steps", "30", "--seeds", "1", "--replan-every", "4"];
        args.extend_from_slice(&["--current", "0.3,0.2", "--no-figures", "--out", out]);
        args.extend_from_slice(extra);
        ok(&args, d);
        summary(&d.join(out))
    };
    let all = run(&[], "all");
    let _ = run(&["--lose-vehicle", "1@10"], "mid");
    let replans = fs::read_to_string(d.join("mid").join("replans.csv")).unwrap();
    let steps = |strategy: &str| -> Vec<usize> {
        replans
            .lines()
            .skip(1)
            .map(|l| l.split(',').collect::<Vec<_>>())
            .filter(|f| f[0] == strategy)
            .map(|f| f[2].parse().unwrap())
            .collect()
    };
    assert_eq!(steps("dao"), vec![0, 4, 8, 10, 14, 18, 22, 26]);
    assert_eq!(steps("open-loop"), vec![0]);
    let rows = rows(&d.join("mid").join("dao.csv"));
    assert!(rows[10].evaluations > 0, "the replan at the loss is recorded on its step");
    let none = run(&["--lose-vehicle", "0@0"], "none");
    for s in ["dao", "open-loop", "lawnmower"] {
        let (with, without) = (final_variance(&all, s), final_variance(&none, s));
        assert!(without > with, "{s}: losing a vehicle from the start must leave more variance: {without} vs {with}");
    }
}

/// The growing preset flies: a growing field's estimate feeds each replan's linearisation.
#[test]
fn the_growing_preset_flies() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    ok(&["preset", "mission", "--growing", "--grid", "15", "--steps", "10", "-o", "g.json"], d);
    let v: serde_json::Value = serde_json::from_str(&fs::read_to_string(d.join("g.json")).unwrap()).unwrap();
    assert_eq!(v["field"]["growth"]["kappa"].as_f64(), Some(3.0));
    ok(
        &["mission", "g.json", "--steps", "20", "--seeds", "2", "--current", "0.3,0.2", "--no-figures", "--out", "o"],
        d,
    );
    for r in rows(&d.join("o").join("dao.csv")) {
        assert!(r.values.iter().all(|x| x.is_finite()), "{r:?}");
        assert!((0.2..5.0).contains(&r.values[2]), "EKF consistency out of range: {r:?}");
    }
}

/// (e) Bad flags: exit code 2, one line naming the flag, nothing written.
#[test]
fn bad_flags_are_one_line_and_exit_code_2() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    small(d, "small.json", 10, false);
    let cases: [(&[&str], &str); 11] = [
        (&["--current-error", "0.1"], "--current-error: expected two finite numbers X,Y, got `0.1`"),
        (&["--current-error", "0.1,0"], "--current-error: moves the true field of an ensemble mission"),
        (&["--current-error-walk", "0.1"], "--current-error-walk: moves the true field of an ensemble mission"),
        (&["--strategies", "ensemble-dao"], "--strategies: ensemble-dao plans over an ensemble: the scenario has no"),
        (&["--lose-vehicle", "9@5"], "--lose-vehicle: vehicle 9 does not exist (the scenario has 2"),
        (&["--lose-vehicle", "1@30"], "--lose-vehicle: step 30 is not before the mission's end T = 30"),
        (&["--lose-vehicle", "one@5"], "--lose-vehicle: expected I@STEP"),
        (&["--replan-every", "0"], "--replan-every: must be >= 1, got 0"),
        (&["--current", "abc"], "--current: expected two finite numbers X,Y, got `abc`"),
        (&["--current", "1,2,3"], "--current: expected two finite numbers X,Y"),
        (&["--verification", "fixed"], "--verification: fixed: the scenario's forecast step F = 10"),
    ];
    for (extra, expect) in cases {
        let mut args = vec!["mission", "small.json", "--steps", "30", "--seeds", "1", "--out", "bad"];
        args.extend_from_slice(extra);
        let out = dao_host(&args, d);
        let stderr = String::from_utf8_lossy(&out.stderr).to_string();
        assert_eq!(out.status.code(), Some(2), "{extra:?}: {stderr}");
        assert_eq!(stderr.lines().count(), 1, "{extra:?}: not one line: {stderr}");
        assert!(stderr.starts_with("dao-host: ") && stderr.contains(expect), "{extra:?}: {stderr}");
        assert!(!d.join("bad").exists(), "{extra:?}: wrote an output");
    }
    let out = dao_host(&["mission", "missing.json", "--out", "bad"], d);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).starts_with("dao-host: missing.json: "));
}

/// An ensemble mission whose factors or forecasts are beyond the limits is refused before
/// anything runs, naming `--steps`; a small one flies.
#[test]
fn ensemble_missions_are_bounded_before_they_run() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    ok(&["preset", "targeting", "--grid", "15", "--steps", "8", "--members", "6", "-o", "t.json"], d);
    for strategies in ["ensemble-open-loop", "ensemble-dao"] {
        let out = dao_host(&["mission", "t.json", "--steps", "900000", "--strategies", strategies, "--out", "o"], d);
        let stderr = String::from_utf8_lossy(&out.stderr).to_string();
        assert_eq!(out.status.code(), Some(2), "{strategies}: {stderr}");
        assert!(stderr.starts_with("dao-host: --steps: ") && stderr.lines().count() == 1, "{stderr}");
        assert!(!d.join("o").exists());
    }
    let out = dao_host(
        &["mission", "t.json", "--steps", "6", "--seeds", "1", "--evals", "3", "--no-figures", "--out", "o"],
        d,
    );
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(fs::read_to_string(d.join("o/report.md")).unwrap().contains("An ensemble mission: the field moves."));
}

//! The `paper` command's write-up: `report.md` (tables, pictures and the tests of the paper's
//! claims, each with what the paper says, what was measured and a verdict) and `summary.json`
//! (the same numbers for programs).
//!
//! The verdicts follow fixed rules, stated in the report next to each one, so a claim that does
//! not hold in a run is reported as such.

use std::fmt::Write;

use dao_core::preset::Prior;
use serde::Serialize;

use super::measure::{self, Measurements};
use super::{CaseRun, Config, PaperSummary, Planning};
use dao_engine::error::Result;

/// The text of `report.md`.
pub fn markdown(summary: &PaperSummary, planning: &Planning) -> String {
    let mut s = String::new();
    header(&mut s, summary, planning);
    plans_table(&mut s, summary);
    pictures(&mut s, summary);
    let _ = writeln!(s, "## The paper's claims\n");
    claim_coverage(&mut s, summary);
    claim_speed(&mut s, summary);
    claim_split(&mut s, summary);
    claim_beta(&mut s, summary);
    s
}

/// The title and the configuration.
fn header(s: &mut String, summary: &PaperSummary, planning: &Planning) {
    let c = summary.config;
    let threads = summary.runs.first().map_or(0, |r| r.threads);
    let _ = writeln!(s, "# The paper's example (section V), planned by dao\n");
    let _ = writeln!(
        s,
        "Written by `dao-host paper{}`. The paper preset of docs/math.md section 13: a {g} x {g} grid over \
         [0, 100]² (spacing {h}), K = F = {k} steps of dt = 1, `a = sqrt(1.01)`, `w = 0`, `t = 1`, two \
         point-mass vehicles with drag starting at rest at (0, 0), cameras with eps = 0.001, `Qu = I`, \
         and the arc initial controls (the two initial paths are mirror images about the diagonal).\n",
        if c == Config::QUICK { " --quick" } else { "" },
        g = c.grid,
        h = fmt_num(c.spacing()),
        k = c.steps,
    );
    let _ = writeln!(
        s,
        "Every plan: the host's planner (the search `dao-host plan` runs) on the case's scenario, \
         L-BFGS with {pairs} pairs in f64, no actuator limits, the core's default stopping rules \
         (gradient tolerance sqrt(eps) absolute and relative to J, relative decrease max(10 eps, 2.2e-8) \
         over 10 iterations) with at most {it} iterations, on the host's threaded evaluation ({threads} \
         thread{plural}, AVX2 {avx}), whose evaluations have the bits of the on-board evaluation with 8 \
         lanes. Units: lengths in the grid's length units, time in steps (dt = 1), variances in field units².\n",
        pairs = super::PAIRS,
        it = planning.max_iterations,
        plural = if threads == 1 { "" } else { "s" },
        avx = if summary.avx2 { "on" } else { "off" },
    );
}

/// The table of plans.
fn plans_table(s: &mut String, summary: &PaperSummary) {
    let _ = writeln!(s, "## Plans\n");
    let _ = writeln!(
        s,
        "| case | J arc | J plan | change | trace term arc → plan | effort term arc → plan | iterations | evaluations | status | wall time |"
    );
    let _ = writeln!(s, "|---|---:|---:|---:|---:|---:|---:|---:|---|---:|");
    for r in &summary.runs {
        let _ = writeln!(
            s,
            "| {} | {:.6e} | {:.6e} | {:+.1}% | {:.5e} → {:.5e} | {:.4} → {:.4} | {} | {} | {} | {:.1} s |",
            r.case.label(),
            r.initial.total,
            r.cost.total,
            change(r),
            r.initial.trace,
            r.cost.trace,
            r.initial.effort,
            r.cost.effort,
            r.iterations,
            r.evaluations,
            r.status.words(),
            r.seconds
        );
    }
    let _ = writeln!(s);
}

/// Relative change of `J` in percent.
fn change(r: &CaseRun) -> f64 {
    100.0 * (r.cost.total - r.initial.total) / r.initial.total
}

/// The pictures, embedded.
fn pictures(s: &mut String, summary: &PaperSummary) {
    let _ = writeln!(s, "## Pictures\n");
    let _ = writeln!(
        s,
        "Left: the prior p0 with the initial (arc, dashed) and optimised waypoints (one dot per step, so \
         the spacing shows the speed; circle: start, square: end). Right: the forecast variance pF of \
         the optimised plan. Each picture is also an SVG beside the PNG; `<case>-convergence` shows J \
         per iteration.\n"
    );
    for r in &summary.runs {
        let n = r.case.name();
        let _ = writeln!(s, "### {}\n", r.case.label());
        let _ = writeln!(s, "![{}]({n}.png)\n", r.case.label());
        let _ = writeln!(s, "Convergence: [{n}-convergence.png]({n}-convergence.png), plan: [{n}.json]({n}.json)\n");
    }
}

/// The runs and measurements of the cases with `prior`, in order of `beta`.
fn cases(summary: &PaperSummary, prior: Prior) -> Vec<(&CaseRun, &Measurements)> {
    let mut v: Vec<_> = summary.runs.iter().zip(&summary.measurements).filter(|(r, _)| r.case.prior == prior).collect();
    v.sort_by(|a, b| a.0.case.beta.total_cmp(&b.0.case.beta));
    v
}

/// Claim 1: coverage and symmetry for the uniform prior.
fn claim_coverage(s: &mut String, summary: &PaperSummary) {
    let _ = writeln!(s, "### 1. Uniform p0: the paths spread out to cover the domain, symmetric about the diagonal\n");
    let _ = writeln!(
        s,
        "The paper (Fig. 4a): \"when the uncertainty is uniform the resulting waypoint sequences take on an \
         uniform-coverage approach. The symmetry in the converged waypoint sequences is due to the \
         symmetric vehicle initial conditions.\"\n"
    );
    let _ = writeln!(
        s,
        "Coverage: the fraction of cells whose forecast variance fell below their prior (pF < p0), the \
         worst-covered cell (largest pF) and the mean pF, under the arc and under the plan; and how \
         evenly pF is spread (its coefficient of variation over the cells, standard deviation over mean, \
         0 for perfectly even). Rules: the paths cover the domain when the plan has more cells below \
         their prior and a lower worst cell than the arc; the variance is spread more evenly when the \
         CV is smaller.\n"
    );
    let _ = writeln!(
        s,
        "| case | cells with pF < p0: arc → plan | largest pF: arc → plan | mean pF: arc → plan | covers the domain | CV of pF: arc → plan | more even |"
    );
    let _ = writeln!(s, "|---|---:|---:|---:|---|---:|---|");
    for (r, m) in cases(summary, Prior::Uniform) {
        let c = &m.coverage;
        let covers = c.below_initial > c.below_initial_arc && c.max < c.max_arc;
        let _ = writeln!(
            s,
            "| {} | {:.1}% → {:.1}% | {:.3} → {:.3} | {:.3} → {:.3} | {} | {:.3} → {:.3} | {} |",
            r.case.label(),
            100.0 * c.below_initial_arc,
            100.0 * c.below_initial,
            c.max_arc,
            c.max,
            c.mean_arc,
            c.mean,
            verdict(covers),
            c.cv_arc,
            c.cv,
            if c.cv < c.cv_arc { "yes" } else { "no" }
        );
    }
    let _ = writeln!(s);
    let _ = writeln!(
        s,
        "Symmetry: after every iteration, the largest distance between vehicle 1's waypoint and vehicle 2's \
         mirrored (x ↔ y), over the steps (the mirror mismatch, length units). The problem is exactly \
         symmetric, so any mismatch is rounding: the sweep adds the cells in a fixed order that is not \
         symmetric in x and y. When it grows past {} length units, the plan is also made symmetric \
         (vehicle 1's controls averaged with vehicle 2's mirrored) and optimised again with the gradient \
         symmetrised (every iterate then stays an exact mirror image), giving the nearest symmetric plan; \
         the reported plan is never forced to be symmetric. That plan is then nudged off symmetry and \
         optimised again without constraint (the saddle test). Rules: the converged paths are symmetric \
         when their mismatch is at most {} length units (invisible in the pictures); the symmetric plan \
         is a saddle when the nudged run ends visibly asymmetric and lower than it by more than {} of its J.\n",
        fmt_num(measure::SYMMETRY_TOLERANCE),
        fmt_num(measure::VISIBLE_MISMATCH),
        fmt_num(measure::SYMMETRY_GAIN_TOLERANCE)
    );
    let _ = writeln!(
        s,
        "| case | mismatch at start | largest | last | first iteration above {} | best symmetric iterate: J (iteration) | J of the nearest symmetric plan | J of the plan |",
        fmt_num(measure::SYMMETRY_TOLERANCE)
    );
    let _ = writeln!(s, "|---|---:|---:|---:|---:|---:|---:|---:|");
    let mut notes = Vec::new();
    for (r, m) in cases(summary, Prior::Uniform) {
        let y = &m.symmetry;
        let best = y.best_symmetric.map_or("none".to_string(), |(k, j)| format!("{j:.6e} ({k})"));
        let _ = writeln!(
            s,
            "| {} | {:.2e} | {:.2e} | {:.2e} | {} | {} | {} | {:.8e} |",
            r.case.label(),
            y.start,
            y.max,
            y.last,
            y.broken_at.map_or("never".to_string(), |k| k.to_string()),
            best,
            y.symmetric_plan.map_or("-".to_string(), |j| format!("{j:.8e}")),
            r.cost.total
        );
        notes.push(symmetry_note(r, m));
    }
    let _ = writeln!(s);
    for n in notes {
        let _ = writeln!(s, "- {n}");
    }
    let _ = writeln!(s);
}

/// What the symmetry measurements of one uniform case say.
fn symmetry_note(r: &CaseRun, m: &Measurements) -> String {
    let y = &m.symmetry;
    let label = r.case.label();
    let tol = fmt_num(measure::SYMMETRY_TOLERANCE);
    let Some(k) = y.broken_at else {
        return format!(
            "{label}: the paths stay mirror images along all {} iterations (largest mismatch {:.1e}): the claim holds.",
            r.iterations, y.max
        );
    };
    let growth = format!(
        "{label}: the mismatch grows from rounding ({:.1e} at the start) past {tol} at iteration {k} to at most {:.3} \
         length units, and the converged plan's is {:.2e}.",
        y.start, y.max, y.last
    );
    let reference = match (r.symmetric.as_ref(), y.symmetric_plan, y.symmetry_gain) {
        (Some(p), Some(j_sym), Some(gain)) => format!(
            " The plan made symmetric has J = {:.8e}; optimised again among symmetric plans ({} iterations, {}, \
             mismatch {:.1e}) J = {j_sym:.8e}, against the plan's {:.8e} ({:+.2e} relative).",
            p.projected,
            p.iterations,
            p.status.words(),
            p.max_mismatch,
            r.cost.total,
            -gain
        ),
        _ => String::new(),
    };
    let visible = y.last > measure::VISIBLE_MISMATCH;
    let converged = if visible {
        format!(
            " The converged paths are visibly asymmetric (mismatch {:.2} length units): the claim that they stay \
             symmetric does not hold in this run.",
            y.last
        )
    } else {
        format!(
            " The converged paths are symmetric to {:.1e} length units (at most {}, invisible): the asymmetry was \
             transient and the claim holds{}.",
            y.last,
            fmt_num(measure::VISIBLE_MISMATCH),
            if y.last > measure::SYMMETRY_TOLERANCE { " to the eye, not to rounding" } else { "" }
        )
    };
    let saddle = match (r.symmetric.as_ref(), y.escape_gain, y.saddle) {
        (Some(p), Some(gain), Some(saddle)) => format!(
            " Saddle test: restarted from the best symmetric plan nudged off symmetry by {} per control \
             (mismatch {:.1e}), the unconstrained optimiser ends after {} iterations ({}) at J = {:.8e}, {:.2e} \
             below the symmetric plan, with mismatch {:.2e}: the symmetric plan is {}.",
            fmt_num(super::ESCAPE_NUDGE),
            p.escape.start_mismatch,
            p.escape.iterations,
            p.escape.status.words(),
            p.escape.cost,
            gain,
            p.escape.last_mismatch,
            if saddle {
                "a saddle (the optimiser leaves it for a lower, asymmetric plan)"
            } else {
                "not a saddle as far as this test tells (the nudged run ends no lower, or symmetric again)"
            }
        ),
        _ => String::new(),
    };
    let verdict = format!("{converged}{saddle}");
    format!("{growth}{reference}{verdict}")
}

/// Claim 2: speed inside the bumps against speed in transit.
fn claim_speed(s: &mut String, summary: &PaperSummary) {
    let _ = writeln!(s, "### 2. Bumps p0: the vehicles head for the bumps and move slower inside them\n");
    let _ = writeln!(
        s,
        "The paper (Fig. 4b): \"the vehicles move straight into the Gaussian bumps [...] the vehicles head \
         toward the Gaussian bumps at a higher speed than when they are inside.\"\n"
    );
    let _ = writeln!(
        s,
        "Speed of a step = distance between consecutive waypoints (length units per time unit). A step is \
         inside a bump when the bumps' part of p0 at its midpoint is at least the threshold ({} = half \
         the smallest bump's amplitude; 0.25 and 1 shown for sensitivity). Rule: the claim holds when the \
         mean speed inside is below the mean speed in transit at the main threshold. The sum prior is shown \
         too (its bumps sit on a uniform background, so the claim is weaker there).\n",
        fmt_num(measure::INSIDE_THRESHOLD)
    );
    let _ = writeln!(
        s,
        "| case | threshold | steps inside (of {}) | first step inside, vehicle 1 / 2 | mean speed inside | in transit | inside / transit | verdict |",
        2 * summary.config.steps
    );
    let _ = writeln!(s, "|---|---:|---:|---:|---:|---:|---:|---|");
    for prior in [Prior::Bumps, Prior::Sum] {
        for (r, m) in cases(summary, prior) {
            for sp in &m.speeds {
                let main = sp.threshold == measure::INSIDE_THRESHOLD;
                let ratio = match (sp.inside, sp.transit) {
                    (Some(i), Some(t)) if t > 0.0 => Some(i / t),
                    _ => None,
                };
                let v = if main { verdict(ratio.is_some_and(|q| q < 1.0)).to_string() } else { String::new() };
                let first: Vec<String> =
                    sp.first_inside.iter().map(|f| f.map_or("never".to_string(), |k| k.to_string())).collect();
                let _ = writeln!(
                    s,
                    "| {} | {} | {} | {} | {} | {} | {} | {} |",
                    r.case.label(),
                    fmt_num(sp.threshold),
                    sp.steps_inside,
                    first.join(" / "),
                    opt(sp.inside, 3),
                    opt(sp.transit, 3),
                    opt(ratio, 2),
                    v
                );
            }
        }
    }
    let _ = writeln!(s);
}

/// Claim 3: the two vehicles split the bumps on the sum prior.
fn claim_split(s: &mut String, summary: &PaperSummary) {
    let _ = writeln!(s, "### 3. Sum p0: the two vehicles split the work\n");
    let _ = writeln!(
        s,
        "The paper (Fig. 4c): \"vehicle 1 concentrates on reducing the lower-triangular region of the uniform \
         uncertainty and the main bump, vehicle 2 focuses on the upper-triangular region and the isolated \
         small bump. Reducing the second largest bump is divided among both vehicles.\" (Our vehicle 1 is \
         the one whose arc starts along x.)\n"
    );
    let _ = writeln!(
        s,
        "Steps (of {}) each vehicle spends within {} widths of each bump's centre, and the share of each \
         vehicle's steps above the diagonal (y > x). Rule: the work is split when each vehicle leads \
         (spends the most steps near) at least one bump, or the vehicles keep mostly to opposite sides of \
         the diagonal.\n",
        summary.config.steps,
        fmt_num(measure::NEAR_WIDTHS)
    );
    for (r, m) in cases(summary, Prior::Sum) {
        let _ = writeln!(s, "{}:\n", r.case.label());
        let _ = writeln!(s, "| bump (amplitude, centre, width) | vehicle 1 | vehicle 2 | lead |");
        let _ = writeln!(s, "|---|---:|---:|---|");
        for b in &m.bumps {
            let lead = b.lead().map_or("tie".to_string(), |v| format!("vehicle {}", v + 1));
            let _ = writeln!(
                s,
                "| {}, ({}, {}), {} | {} | {} | {} |",
                fmt_num(b.amplitude),
                fmt_num(b.center[0]),
                fmt_num(b.center[1]),
                fmt_num(b.width),
                b.steps.first().copied().unwrap_or(0),
                b.steps.get(1).copied().unwrap_or(0),
                lead
            );
        }
        let above = &m.motion.above_diagonal;
        let leads: Vec<Option<usize>> = m.bumps.iter().map(|b| b.lead()).collect();
        let both_lead = leads.contains(&Some(0)) && leads.contains(&Some(1));
        let sides = above.len() == 2 && (above[0] - 0.5) * (above[1] - 0.5) < 0.0;
        let _ = writeln!(
            s,
            "\nSteps above the diagonal: vehicle 1 {:.0}%, vehicle 2 {:.0}%. Verdict: {} (each vehicle leads a bump: {}; \
             opposite sides of the diagonal: {}).\n",
            100.0 * above.first().copied().unwrap_or(0.0),
            100.0 * above.get(1).copied().unwrap_or(0.0),
            verdict(both_lead || sides),
            yes(both_lead),
            yes(sides)
        );
    }
}

/// Claim 4: the narrow camera gives more aggressive manoeuvres and closer vehicles.
fn claim_beta(s: &mut String, summary: &PaperSummary) {
    let _ = writeln!(s, "### 4. β = 1 against β = 0.1 on the bumps: more aggressive, closer together\n");
    let _ = writeln!(
        s,
        "The paper (Fig. 5 against 4b): \"the waypoint sequences [...] are more aggressive and closer to each \
         other. This is the direct result of a bigger β.\"\n"
    );
    let _ = writeln!(
        s,
        "Rule: the claim holds when β = 1 has the larger control effort (1/2 Σ|u|², the measure of how \
         aggressive the manoeuvres are) and the smaller mean distance between the vehicles (over steps 1..K). \
         All three priors are shown; the paper's claim is about the bumps.\n"
    );
    let _ = writeln!(
        s,
        "| case | control effort | largest \\|u\\| | mean speed | path length, vehicle 1 / 2 | mean inter-vehicle distance |"
    );
    let _ = writeln!(s, "|---|---:|---:|---:|---:|---:|");
    for prior in [Prior::Bumps, Prior::Uniform, Prior::Sum] {
        for (r, m) in cases(summary, prior) {
            let mo = &m.motion;
            let lengths: Vec<String> = mo.path_length.iter().map(|l| format!("{l:.1}")).collect();
            let _ = writeln!(
                s,
                "| {} | {:.4} | {:.4} | {:.3} | {} | {:.2} |",
                r.case.label(),
                mo.effort,
                mo.max_control,
                mo.mean_speed,
                lengths.join(" / "),
                mo.mean_distance
            );
        }
    }
    let _ = writeln!(s);
    for prior in [Prior::Bumps, Prior::Uniform, Prior::Sum] {
        let v = cases(summary, prior);
        let (Some(wide), Some(narrow)) =
            (v.iter().find(|(r, _)| r.case.beta == 0.1), v.iter().find(|(r, _)| r.case.beta == 1.0))
        else {
            continue;
        };
        let (w, n) = (&wide.1.motion, &narrow.1.motion);
        let aggressive = n.effort > w.effort;
        let closer = n.mean_distance < w.mean_distance;
        let _ = writeln!(
            s,
            "- {} p0: effort {:.4} (β = 1) against {:.4} (β = 0.1): {}; mean distance {:.2} against {:.2}: {}. \
             Verdict: {}.",
            super::prior_name(prior),
            n.effort,
            w.effort,
            if aggressive { "more aggressive" } else { "not more aggressive" },
            n.mean_distance,
            w.mean_distance,
            if closer { "closer" } else { "not closer" },
            verdict(aggressive && closer)
        );
    }
    let _ = writeln!(s);
}

/// `holds` or `does not hold`.
fn verdict(holds: bool) -> &'static str {
    if holds { "holds" } else { "does not hold" }
}

/// `yes` or `no`.
fn yes(b: bool) -> &'static str {
    if b { "yes" } else { "no" }
}

/// An optional number with `digits` decimals, `-` when absent.
fn opt(x: Option<f64>, digits: usize) -> String {
    x.map_or("-".to_string(), |v| format!("{v:.digits$}"))
}

/// A number in its shortest form (`0.1`, `1`, `1e-6`).
fn fmt_num(x: f64) -> String {
    if x != 0.0 && (x.abs() < 1e-3 || x.abs() >= 1e6) { format!("{x:e}") } else { format!("{x}") }
}

/// `J` and its parts, for `summary.json`.
#[derive(Debug, Serialize)]
struct CostJson {
    total: f64,
    trace: f64,
    effort: f64,
}

/// One case in `summary.json`.
#[derive(Debug, Serialize)]
struct CaseJson<'a> {
    name: String,
    prior: &'static str,
    beta: f64,
    initial: CostJson,
    cost: CostJson,
    status: &'static str,
    iterations: usize,
    evaluations: usize,
    seconds: f64,
    threads: usize,
    measurements: &'a Measurements,
}

/// `summary.json`.
#[derive(Debug, Serialize)]
struct SummaryJson<'a> {
    config: Config,
    avx2: bool,
    precision: &'static str,
    cases: Vec<CaseJson<'a>>,
}

/// The text of `summary.json`: per case, `J` before and after, the run's counts and every
/// measurement.
pub fn summary_json(summary: &PaperSummary) -> Result<String> {
    let cost = |c: &dao_core::workspace::Cost<f64>| CostJson { total: c.total, trace: c.trace, effort: c.effort };
    let cases = summary
        .runs
        .iter()
        .zip(&summary.measurements)
        .map(|(r, m)| CaseJson {
            name: r.case.name(),
            prior: r.case.prior_name(),
            beta: r.case.beta,
            initial: cost(&r.initial),
            cost: cost(&r.cost),
            status: r.status.words(),
            iterations: r.iterations,
            evaluations: r.evaluations,
            seconds: r.seconds,
            threads: r.threads,
            measurements: m,
        })
        .collect();
    dao_engine::format::json_text::to_text(&SummaryJson {
        config: summary.config,
        avx2: summary.avx2,
        precision: "f64",
        cases,
    })
}

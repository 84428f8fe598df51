//! The readable table of a [`BenchSummary`]: the same medians as the JSON, milliseconds for
//! evaluations, seconds for plans, and the speed targets beside what was measured.

use std::fmt::Write as _;

use super::{BenchSummary, headline};

/// The summary as a plain-text table (ends with a newline).
pub fn render(s: &BenchSummary) -> String {
    let mut out = String::new();
    let p = &s.problem;
    let _ = writeln!(
        out,
        "\ndao-host bench: paper example {g} x {g} ({} cells), K = F = {}, {} vehicles, {} prior, beta {}; \
         medians of {} runs (plans: {}); AVX2 {}",
        p.cells,
        p.steps,
        p.vehicles,
        p.prior,
        p.beta,
        s.runs,
        s.plan_runs,
        if s.avx2 { "yes" } else { "no" },
        g = p.grid,
    );
    evaluations(&mut out, s);
    targets(&mut out, s);
    if let Some(st) = &s.startup {
        let _ = writeln!(
            out,
            "\nstart-up ({}): whole-process eval {:.2} ms, in process {:.2} ms, difference {:.2} ms (target <= 2 ms)",
            st.scenario,
            st.process_seconds * 1e3,
            st.in_process_seconds * 1e3,
            st.difference_seconds * 1e3
        );
    }
    peer(&mut out, s);
    ensemble(&mut out, s);
    replans(&mut out, s);
    out
}

/// The mission replans' rows.
fn replans(out: &mut String, s: &BenchSummary) {
    let Some(r) = &s.replans else { return };
    let _ = writeln!(
        out,
        "\nmission replans (the mission preset, {} cells, rolling DAO, {} replans and {} evaluations per flight, {} repetitions); the same CSV bytes on every thread count: {}",
        r.cells,
        r.replans,
        r.evaluations,
        r.runs,
        if r.same_bits { "yes" } else { "NO" }
    );
    let _ = writeln!(out, "threads  replan (ms)  per evaluation (ms)  over 1 thread (min..max)");
    for row in &r.rows {
        let _ = writeln!(
            out,
            "{:>7} {:>12.2} {:>20.3}  {:.3} ({:.3}..{:.3})",
            row.threads,
            row.replan_seconds * 1e3,
            row.evaluation_seconds * 1e3,
            row.ratio,
            row.ratio_range[0],
            row.ratio_range[1]
        );
    }
}

/// The ensemble engine's rows, its multiply-adds, memory and fraction of peak.
fn ensemble(out: &mut String, s: &BenchSummary) {
    let Some(e) = &s.ensemble else { return };
    let _ = writeln!(
        out,
        "\nensemble engine ({} cells, K {}, m {}): factor {:.1} MB, engine {:.2} MB; {:.3e} multiply-adds per J+gradient ({:.3e} executed), {:.0} % of f32 peak",
        e.cells,
        e.steps,
        e.members,
        e.factor_bytes as f64 / 1e6,
        e.engine_bytes as f64 / 1e6,
        e.multiply_adds,
        e.executed_multiply_adds,
        e.peak_fraction * 100.0
    );
    let _ = writeln!(out, "precision  threads  J (ms)   J+grad (ms)  J+grad CPU (ms)");
    for r in &e.rows {
        let cpu = r.gradient_cpu_seconds.map_or("-".to_string(), |c| format!("{:.1}", c * 1e3));
        let _ = writeln!(
            out,
            "{:<10} {:>7} {:>8.1} {:>12.1} {:>16}",
            r.precision,
            r.threads,
            r.j_seconds * 1e3,
            r.gradient_seconds * 1e3,
            cpu
        );
    }
    localised(out, &e.localised);
}

/// The localised engine's rows on the targeting preset.
fn localised(out: &mut String, l: &crate::bench::ensemble::LocalisedBench) {
    let _ = writeln!(
        out,
        "\nlocalised ensemble engine, the targeting preset ({} cells, K {}, m {}, {} target cells, radius {}), f32; the same bits on every thread count: {}",
        l.cells,
        l.steps,
        l.members,
        l.targets,
        l.radius,
        if l.same_bits { "yes" } else { "NO" }
    );
    let _ = writeln!(out, "threads  localised J+grad (ms)  CPU (ms)  unlocalised J+grad (ms)  ratio");
    for r in &l.rows {
        let cpu = r.localised_cpu_seconds.map_or("-".to_string(), |c| format!("{:.1}", c * 1e3));
        let _ = writeln!(
            out,
            "{:>7} {:>22.1} {:>9} {:>24.1} {:>6.1}",
            r.threads,
            r.localised_seconds * 1e3,
            cpu,
            r.unlocalised_seconds * 1e3,
            r.localised_seconds / r.unlocalised_seconds
        );
    }
}

/// The evaluation rows: every configuration of both precisions and the naive sweep.
fn evaluations(out: &mut String, s: &BenchSummary) {
    let _ = writeln!(out, "\nevaluation (ms)        threads  build     J        J+grad   J+grad/J  J+grad vs naive");
    for p in &s.precisions {
        for c in &p.cell_major {
            let _ = writeln!(
                out,
                "{:<22} {:>7}  {:<8} {:>8.3} {:>8.3} {:>9.2} {:>12.2}x",
                format!("{} cell-major", p.precision),
                c.threads,
                if c.avx2 { "AVX2" } else { "portable" },
                c.j_seconds * 1e3,
                c.gradient_seconds * 1e3,
                c.gradient_seconds / c.j_seconds,
                c.gradient_speedup
            );
        }
        let n = &p.naive;
        let _ = writeln!(
            out,
            "{:<22} {:>7}  {:<8} {:>8.3} {:>8.3} {:>9.2}",
            format!("{} naive step-major", p.precision),
            1,
            "-",
            n.j_seconds * 1e3,
            n.gradient_seconds * 1e3,
            n.gradient_seconds / n.j_seconds
        );
    }
    for p in &s.precisions {
        for c in p.cell_major.iter().filter(|c| c.plan.is_some()) {
            if let Some(plan) = &c.plan {
                let _ = writeln!(
                    out,
                    "{} plan on {} thread(s): {:.3} s, {} iterations, {} evaluations, J {:.4}, stopped: {}",
                    p.precision, c.threads, plan.seconds, plan.iterations, plan.evaluations, plan.cost, plan.status
                );
            }
        }
    }
}

/// The targets: measured, limit, met.
fn targets(out: &mut String, s: &BenchSummary) {
    if s.targets.is_empty() {
        return;
    }
    let _ = writeln!(out, "\ntarget                                                 measured      target   met");
    for t in &s.targets {
        let _ = writeln!(
            out,
            "{:<54} {:>9.3} {:<2} <= {:<5} {}",
            t.what,
            t.measured,
            t.unit,
            t.limit,
            if t.met { "yes" } else { "NO" }
        );
    }
}

/// The peer rows: agreement, evaluation ratios, plans.
fn peer(out: &mut String, s: &BenchSummary) {
    let Some(c) = &s.peer else { return };
    let pe = &c.peer;
    let _ = writeln!(
        out,
        "\npeer: numpy {} / scipy {} on Python {} ({}), BLAS threads {}; float64",
        pe.numpy, pe.scipy, pe.python, c.python_path, pe.blas_threads
    );
    let _ = writeln!(
        out,
        "agreement with dao f64 at the arc start: J relative, gradient max diff / max (tolerances 1e-10, 1e-8)"
    );
    let _ = writeln!(out, "case             information: J   gradient   step-major: J   gradient   agrees");
    for case in &c.cases {
        let name = format!("{} beta {}", case.prior, case.beta);
        match &case.peer.agreement {
            Some(a) => {
                let _ = writeln!(
                    out,
                    "{:<16} {:>15.1e} {:>10.1e} {:>15.1e} {:>10.1e}   {}",
                    name,
                    a.information.cost_relative,
                    a.information.gradient_relative,
                    a.step_major.cost_relative,
                    a.step_major.gradient_relative,
                    if a.agrees { "yes" } else { "NO" }
                );
            }
            None => {
                let _ = writeln!(out, "{name:<16} (no agreement reported)");
            }
        }
    }
    // Evaluation ratios on the benchmark's own case, where dao's evaluations were timed.
    let bench_case = c.cases.iter().find(|k| k.prior == s.problem.prior && k.beta == s.problem.beta);
    if let Some(k) = bench_case {
        let _ = writeln!(
            out,
            "\nevaluation, {} beta {} (ms)   numpy J  numpy J+grad  (step-major: J, J+grad)   dao build   dao J  dao J+grad  numpy/dao J  numpy/dao J+grad",
            k.prior, k.beta
        );
        for p in &s.precisions {
            let Some(d) = headline(p, s.avx2) else { continue };
            let _ = writeln!(
                out,
                "dao {} 1 thread vs numpy f64 {:>10.3} {:>13.3}  ({:>8.3}, {:>8.3})    {:<9} {:>7.3} {:>11.3} {:>11.1}x {:>16.1}x",
                p.precision,
                k.peer.j_seconds * 1e3,
                k.peer.gradient_seconds * 1e3,
                k.peer.step_major_j_seconds * 1e3,
                k.peer.step_major_gradient_seconds * 1e3,
                if d.avx2 { "AVX2" } else { "portable" },
                d.j_seconds * 1e3,
                d.gradient_seconds * 1e3,
                k.peer.j_seconds / d.j_seconds,
                k.peer.gradient_seconds / d.gradient_seconds
            );
        }
    }
    let _ = writeln!(
        out,
        "\nplans from the arc start: dao f32 on 2 threads for at most 1 s (L-BFGS, core defaults, gradient tests off) vs scipy L-BFGS-B (maxcor {}, otherwise defaults);\n\
         dao's J is its planned controls evaluated in f64, like scipy's; dao stopped: {}",
        pe.maxcor,
        c.cases
            .iter()
            .filter_map(|k| k.dao_plan.as_ref().map(|d| format!("{} {} {}", k.prior, k.beta, d.status)))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let _ = writeln!(
        out,
        "case             dao s  iters  evals          dao J | scipy s  iters  evals        scipy J | time dao/scipy  J dao/scipy  dao J<=scipy"
    );
    for case in &c.cases {
        let name = format!("{} beta {}", case.prior, case.beta);
        let dao = case.dao_plan.as_ref().map_or_else(
            || format!("{:>36}", "(not planned)"),
            |d| {
                let j = case.dao_plan_cost_f64.unwrap_or(f64::NAN);
                format!("{:>6.2} {:>6} {:>6} {:>14.6}", d.seconds, d.iterations, d.evaluations, j)
            },
        );
        let scipy = case.peer.plan.as_ref().map_or_else(
            || format!("{:>37}", "(not planned)"),
            |q| format!("{:>7.2} {:>6} {:>6} {:>14.6}", q.seconds, q.iterations, q.evaluations, q.cost),
        );
        let ratio = |r: Option<f64>| r.map_or_else(|| "-".to_string(), |r| format!("{r:.3}"));
        let yes = |b: Option<bool>| match b {
            Some(true) => "yes",
            Some(false) => "NO",
            None => "-",
        };
        let _ = writeln!(
            out,
            "{:<16} {} | {} | {:>14} {:>12} {:>13}",
            name,
            dao,
            scipy,
            ratio(case.plan_time_ratio),
            ratio(case.plan_cost_ratio),
            yes(case.dao_cost_at_most_scipy)
        );
    }
}

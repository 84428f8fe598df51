//! The numpy/scipy peer (`bench/peer/` in the repository) run beside dao: its Python
//! environment, its run, its JSON, and dao's side of the comparison.
//!
//! [`python`] finds the peer's virtual environment (`<dir>/.venv`), creating it with
//! `python3 -m venv` and installing `requirements.txt` with pip when it is missing or lacks numpy
//! or scipy. [`compare`] then, case by case for the six paper cases, writes dao's f64 `J` and
//! gradient at the arc controls to a temporary file, runs `peer.py bench` on that case with it
//! (the peer checks its agreement with them and times its evaluations and its scipy plan),
//! plans the same case with dao (f32, two threads, [`HostParallel`], the core's default optimiser
//! settings, from the arc controls) and pairs the results.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Duration;

use dao_core::preset::Prior;
use dao_core::sweep::Maps;
use serde::{Deserialize, Serialize};

use super::{GRID, PlanBench, STEPS, load, plan, scenario};
use dao_engine::capacity::{HostControls, HostParallel};
use dao_engine::error::{Error, Result};

/// The peer's directory in a checkout of the repository.
pub const DEFAULT_DIR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../bench/peer");

/// Threads of dao's plans in the comparison (the speed target is on two).
pub const PLAN_THREADS: usize = 2;

/// The six paper cases: every prior with both cameras.
pub const CASES: [(Prior, f64); 6] = [
    (Prior::Uniform, 0.1),
    (Prior::Uniform, 1.0),
    (Prior::Bumps, 0.1),
    (Prior::Bumps, 1.0),
    (Prior::Sum, 0.1),
    (Prior::Sum, 1.0),
];

/// The name of `prior` as the peer spells it.
pub fn prior_name(prior: Prior) -> &'static str {
    match prior {
        Prior::Uniform => "uniform",
        Prior::Bumps => "bumps",
        Prior::Sum => "sum",
    }
}

/// What the peer reported (`peer.py bench`'s JSON).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PeerSummary {
    /// Python's version.
    pub python: String,
    /// numpy's version.
    pub numpy: String,
    /// scipy's version.
    pub scipy: String,
    /// The BLAS thread limit the peer ran with.
    pub blas_threads: String,
    /// Points per side.
    pub grid: usize,
    /// Steps `K = F`.
    pub steps: usize,
    /// Repetitions per evaluation timing.
    pub runs: usize,
    /// Repetitions per plan.
    pub plan_runs: usize,
    /// L-BFGS-B's history length.
    pub maxcor: usize,
    /// One entry per paper case.
    pub cases: Vec<PeerCase>,
}

/// The peer's results on one paper case.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PeerCase {
    /// `uniform`, `bumps` or `sum`.
    pub prior: String,
    /// The cameras' beta.
    pub beta: f64,
    /// `J` at the arc controls.
    pub cost: f64,
    /// Median seconds of `J` (information form).
    pub j_seconds: f64,
    /// Median seconds of `J` and its gradient (information form).
    pub gradient_seconds: f64,
    /// Median seconds of `J` by the step-major recursions.
    pub step_major_j_seconds: f64,
    /// Median seconds of `J` and its gradient by the step-major recursions.
    pub step_major_gradient_seconds: f64,
    /// Agreement with dao's f64 result (absent if no reference was given).
    pub agreement: Option<Agreement>,
    /// scipy's plan (absent if plans were skipped).
    pub plan: Option<PeerPlan>,
}

/// How the peer's two evaluators agree with dao's f64 `J` and gradient at the arc controls.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Agreement {
    /// The information-form evaluator.
    pub information: Difference,
    /// The step-major evaluator.
    pub step_major: Difference,
    /// Both within `1e-10` (J, relative) and `1e-8` (gradient, over its largest entry).
    pub agrees: bool,
}

/// One evaluator's difference to dao.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Difference {
    /// The peer's `J`.
    pub cost: f64,
    /// `|J_peer - J_dao| / |J_dao|`.
    pub cost_relative: f64,
    /// `max |g_peer - g_dao| / max |g_dao|`.
    pub gradient_relative: f64,
}

/// scipy's L-BFGS-B plan from the arc controls.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PeerPlan {
    /// Median wall seconds.
    pub seconds: f64,
    /// Iterations.
    pub iterations: usize,
    /// Evaluations of `J` and its gradient.
    pub evaluations: usize,
    /// Final `J`.
    pub cost: f64,
    /// scipy's success flag.
    pub success: bool,
    /// scipy's stopping message.
    pub message: String,
}

/// dao beside the peer on one paper case.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CaseComparison {
    /// `uniform`, `bumps` or `sum`.
    pub prior: &'static str,
    /// The cameras' beta.
    pub beta: f64,
    /// dao's f64 `J` at the arc controls.
    pub dao_cost: f64,
    /// dao's plan: f32, [`PLAN_THREADS`] threads, default settings, from the arc controls.
    pub dao_plan: Option<PlanBench>,
    /// `J` of dao's planned controls evaluated in f64 (the number compared with scipy's, which
    /// is f64 too).
    pub dao_plan_cost_f64: Option<f64>,
    /// What the peer measured.
    pub peer: PeerCase,
    /// dao's plan seconds over scipy's.
    pub plan_time_ratio: Option<f64>,
    /// dao's final `J` (in f64) over scipy's.
    pub plan_cost_ratio: Option<f64>,
    /// dao's final `J` (in f64) is at most scipy's.
    pub dao_cost_at_most_scipy: Option<bool>,
}

/// The whole comparison.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PeerComparison {
    /// The Python interpreter run.
    pub python_path: String,
    /// The peer's own summary (versions, settings) without its cases, which are in `cases`.
    pub peer: PeerSummary,
    /// One entry per paper case.
    pub cases: Vec<CaseComparison>,
}

/// The Python of the peer's virtual environment under `dir`, made ready with numpy and scipy.
///
/// Creates `dir/.venv` with `python3 -m venv` and installs `dir/requirements.txt` with pip
/// when the environment is missing or cannot import numpy and scipy. pip's output goes to
/// stderr when `progress`.
pub fn python(dir: &Path, progress: bool) -> Result<PathBuf> {
    let requirements = dir.join("requirements.txt");
    if !dir.join("peer.py").is_file() || !requirements.is_file() {
        return Err(Error::usage(format_args!(
            "--peer-dir {}: no peer.py and requirements.txt there (the peer lives in bench/peer of the repository)",
            dir.display()
        )));
    }
    let venv = dir.join(".venv");
    let python = venv.join("bin").join("python");
    if python.is_file() && imports_numpy_and_scipy(&python) {
        return Ok(python);
    }
    let say = |what: String| {
        if progress {
            eprintln!("bench peer: {what}");
        }
    };
    if !python.is_file() {
        say(format!("creating the virtual environment {}", venv.display()));
        let status = Command::new("python3").arg("-m").arg("venv").arg(&venv).stdout(Stdio::null()).status();
        match status {
            Err(e) => {
                return Err(Error::usage(format_args!(
                    "bench --peer needs python3 (with its venv module) on PATH: {e}"
                )));
            }
            Ok(s) if !s.success() => {
                return Err(Error::usage(format_args!(
                    "bench --peer: `python3 -m venv {}` failed ({s}); install Python's venv module (Debian: python3-venv)",
                    venv.display()
                )));
            }
            Ok(_) => {}
        }
    }
    say(format!("installing {}", requirements.display()));
    let mut pip = Command::new(&python);
    pip.args(["-m", "pip", "install", "--quiet", "-r"]).arg(&requirements);
    if !progress {
        pip.stdout(Stdio::null()).stderr(Stdio::null());
    } else {
        pip.stdout(Stdio::null());
    }
    let status =
        pip.status().map_err(|e| Error::usage(format_args!("bench --peer: cannot run {}: {e}", python.display())))?;
    if !status.success() || !imports_numpy_and_scipy(&python) {
        return Err(Error::usage(format_args!(
            "bench --peer: installing {} into {} failed ({status}); install numpy and scipy there by hand",
            requirements.display(),
            venv.display()
        )));
    }
    Ok(python)
}

/// Whether `python` imports numpy and scipy.
fn imports_numpy_and_scipy(python: &Path) -> bool {
    Command::new(python)
        .args(["-c", "import numpy, scipy"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

/// dao's f64 result at the arc controls of one case, as the peer reads it.
#[derive(Debug, Serialize)]
struct Reference {
    prior: &'static str,
    beta: f64,
    cost: f64,
    /// `gradient[vehicle][step] = [dJ/dux, dJ/duy]`.
    gradient: Vec<Vec<[f64; 2]>>,
}

/// dao's f64 `J` and gradient at the arc controls of `prior`, `beta` on one thread.
fn reference(prior: Prior, beta: f64) -> Result<Reference> {
    let core = |e: dao_core::Error| Error::internal(format_args!("bench peer reference: {e}"));
    let bytes = scenario(prior, beta, false)?;
    let (loaded, u) = load::<f64>(&bytes)?;
    let mut g = Box::new(HostControls::<f64>::empty());
    let mut par = HostParallel::<f64>::new(1);
    let cost = par.run(&loaded.problem, &u, Some(&mut g), Maps::default()).map_err(core)?.total;
    let mut gradient = Vec::with_capacity(g.vehicles());
    for v in 0..g.vehicles() {
        let mut row = Vec::with_capacity(STEPS);
        for k in 0..STEPS {
            let c = g.get(v, k).map_err(core)?;
            row.push([c[0], c[1]]);
        }
        gradient.push(row);
    }
    Ok(Reference { prior: prior_name(prior), beta, cost, gradient })
}

/// Runs the peer and dao's plans on the six paper cases, case by case (the peer's
/// `peer.py bench` for one case, its progress on stderr, then dao's plan of the same case, so
/// that the machine's background load falls on both alike). `runs` is the peer's repetitions
/// per evaluation, `plan_runs` each side's per plan (none when 0).
pub fn compare(python: &Path, dir: &Path, runs: usize, plan_runs: usize, progress: bool) -> Result<PeerComparison> {
    let io = |what: &str, e: std::io::Error| Error::internal(format_args!("bench peer: {what}: {e}"));
    let scratch = tempfile::tempdir().map_err(|e| io("temporary directory", e))?;
    let (reference_path, out_path) = (scratch.path().join("dao-reference.json"), scratch.path().join("peer.json"));
    let mut summary = None;
    let mut cases = Vec::with_capacity(CASES.len());
    for (prior, beta) in CASES {
        let name = prior_name(prior);
        let reference = reference(prior, beta)?;
        let text = serde_json::to_string(&serde_json::json!({ "cases": [&reference] }))
            .map_err(|e| Error::internal(format_args!("bench peer: {e}")))?;
        std::fs::write(&reference_path, text).map_err(|e| io("writing the reference", e))?;
        let status = Command::new(python)
            .arg(dir.join("peer.py"))
            .arg("bench")
            .args(["--prior", name, "--beta", &beta.to_string()])
            .args(["--runs", &runs.to_string(), "--plan-runs", &plan_runs.to_string()])
            .args(["--grid", &GRID.to_string(), "--steps", &STEPS.to_string()])
            .arg("--reference")
            .arg(&reference_path)
            .arg("--out")
            .arg(&out_path)
            .stdin(Stdio::null())
            .stderr(if progress { Stdio::inherit() } else { Stdio::null() })
            .status()
            .map_err(|e| io("running peer.py", e))?;
        // Exit 1 is a disagreement, reported in the JSON; anything else is a failed run.
        if !(status.success() || status.code() == Some(1)) || !out_path.is_file() {
            return Err(Error::internal(format_args!(
                "bench peer: peer.py bench on {name} beta {beta} failed ({status})"
            )));
        }
        let json = std::fs::read_to_string(&out_path).map_err(|e| io("reading the peer's JSON", e))?;
        std::fs::remove_file(&out_path).map_err(|e| io("removing the peer's JSON", e))?;
        let mut peer = parse(&json)?;
        let found = peer.cases.iter().position(|c| c.prior == name && c.beta == beta);
        let case = found
            .map(|i| peer.cases.swap_remove(i))
            .ok_or_else(|| Error::internal(format_args!("bench peer: no {name} beta {beta} in the peer's JSON")))?;
        let dao_plan = if plan_runs > 0 {
            if progress {
                eprintln!("bench peer: dao plan, {name} beta {beta}, f32 on {PLAN_THREADS} threads");
            }
            Some(dao_plan(prior, beta, plan_runs)?)
        } else {
            None
        };
        cases.push(pair(prior, beta, reference.cost, dao_plan, case));
        summary = Some(PeerSummary { cases: Vec::new(), ..peer });
    }
    let peer = summary.ok_or_else(|| Error::internal("bench peer: no case ran"))?;
    Ok(PeerComparison { python_path: python.display().to_string(), peer, cases })
}

/// Parses `peer.py bench`'s JSON.
pub fn parse(json: &str) -> Result<PeerSummary> {
    serde_json::from_str(json).map_err(|e| Error::internal(format_args!("bench peer: the peer's JSON: {e}")))
}

/// dao's plan of one case: f32 on [`PLAN_THREADS`] threads from the arc controls for one second
/// of wall time (the planning target: the `J` reached within 1 s), and `J` of its
/// controls evaluated in f64.
fn dao_plan(prior: Prior, beta: f64, runs: usize) -> Result<(PlanBench, f64)> {
    let core = |e: dao_core::Error| Error::internal(format_args!("bench peer plan: {e}"));
    let timed = scenario(prior, beta, true)?;
    let (loaded, u) = load::<f32>(&timed)?;
    let mut par = HostParallel::<f32>::new(PLAN_THREADS);
    let mut planned = Box::new(HostControls::<f64>::empty());
    let report = plan(&loaded, &u, &mut par, runs, Some(&mut planned), Some(Duration::from_secs(1)))?;
    let (exact, _) = load::<f64>(&timed)?;
    let mut par = HostParallel::<f64>::new(PLAN_THREADS);
    let cost = par.run(&exact.problem, &planned, None, Maps::default()).map_err(core)?.total;
    Ok((report, cost))
}

/// dao's and the peer's results on one case, and their ratios. `dao_plan` carries dao's plan
/// and the f64 `J` of its controls.
fn pair(prior: Prior, beta: f64, dao_cost: f64, dao_plan: Option<(PlanBench, f64)>, peer: PeerCase) -> CaseComparison {
    let both = dao_plan.as_ref().zip(peer.plan.as_ref());
    CaseComparison {
        prior: prior_name(prior),
        beta,
        dao_cost,
        plan_time_ratio: both.map(|((d, _), s)| d.seconds / s.seconds),
        plan_cost_ratio: both.map(|((_, j), s)| j / s.cost),
        dao_cost_at_most_scipy: both.map(|((_, j), s)| *j <= s.cost),
        dao_plan_cost_f64: dao_plan.as_ref().map(|(_, j)| *j),
        dao_plan: dao_plan.map(|(d, _)| d),
        peer,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SAMPLE: &str = r#"{"python": "3.11.7", "numpy": "2.4.6", "scipy": "1.17.1", "blas_threads": "1",
      "grid": 101, "steps": 300, "runs": 5, "plan_runs": 1, "maxcor": 20,
      "cases": [{"prior": "bumps", "beta": 0.1, "cost": 1171.9, "j_seconds": 0.017, "gradient_seconds": 0.045,
        "step_major_j_seconds": 0.05, "step_major_gradient_seconds": 0.12,
        "agreement": {"information": {"cost": 1171.9, "cost_relative": 1e-16, "gradient_relative": 4e-15},
                      "step_major": {"cost": 1171.9, "cost_relative": 1e-16, "gradient_relative": 2e-15}, "agrees": true},
        "plan": {"seconds": 14.4, "iterations": 294, "evaluations": 316, "cost": 778.3, "success": true, "message": "ok"}}]}"#;

    #[test]
    fn the_peer_json_parses() {
        let s = parse(SAMPLE).unwrap();
        assert_eq!((s.grid, s.steps, s.maxcor, s.cases.len()), (101, 300, 20, 1));
        let c = &s.cases[0];
        assert!(c.agreement.as_ref().unwrap().agrees);
        assert_eq!(c.plan.as_ref().unwrap().iterations, 294);
        assert!(parse("{}").is_err());
    }

    #[test]
    fn pairing_reports_the_ratios_as_measured() {
        let peer = parse(SAMPLE).unwrap().cases.remove(0);
        let dao = PlanBench {
            seconds: 2.0,
            iterations: 500,
            evaluations: 520,
            cost: 779.0,
            seconds_per_evaluation: 0.004,
            status: "converged".into(),
        };
        let c = pair(Prior::Bumps, 0.1, 1171.9, Some((dao, 778.9)), peer.clone());
        assert!((c.plan_time_ratio.unwrap() - 2.0 / 14.4).abs() < 1e-12);
        assert!((c.plan_cost_ratio.unwrap() - 778.9 / 778.3).abs() < 1e-12);
        assert_eq!(c.dao_cost_at_most_scipy, Some(false));
        let none = pair(Prior::Bumps, 0.1, 1171.9, None, peer);
        assert_eq!((none.plan_time_ratio, none.dao_cost_at_most_scipy), (None, None));
    }

    #[test]
    fn a_missing_peer_directory_is_a_usage_error() {
        let e = python(Path::new("/nonexistent/peer"), false).unwrap_err();
        assert_eq!(e.exit_code(), 2);
        assert!(e.to_string().contains("peer.py"), "{e}");
    }
}

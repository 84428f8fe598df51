//! `dao.mission`: the adaptive loop simulated, as `dao-host mission` flies it
//! (`dao_engine::mission`): a seeded truth is measured with noise, a per-cell Kalman filter
//! assimilates, DAO replans every `M` steps from the filter and the actual states, beside the
//! open-loop plan and a lawnmower on the same worlds. The arguments are checked by the engine's
//! `Request::options`, as the command line's flags are; the metrics are those of its CSVs and
//! `summary.json` (no files or figures are written).

use numpy::ndarray::{Array3, Array4};
use numpy::{IntoPyArray, PyArray3, PyArray4};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use dao_core::mission::Verification;
use dao_engine::error::{Error, Result};
use dao_engine::mission::run::Record;
use dao_engine::mission::strategy::{Replan, Strategy};
use dao_engine::mission::{Request, Results, Setup, output, simulate};
use dao_engine::watch::Watch;

use crate::arrays::read_only;
use crate::compute::detached;
use crate::error::{from_flag, input};
use crate::options::{self as shared, whole, whole_or_none};
use crate::scenario::{Data, Scenario};

/// The columns of [`StrategyRuns::rows`], in order.
pub const COLUMNS: [&str; 9] = [
    "step",
    "weighted_variance",
    "weighted_rmse",
    "consistency",
    "within_two_sigma",
    "effort",
    "replan_evaluations",
    "physical_effort",
    "grid_rmse",
];

/// Every seed's run of one strategy at one knob setting (read-only arrays; `replans` is a
/// fresh list of fresh dicts on every read).
#[pyclass(frozen, module = "dao")]
pub struct StrategyRuns {
    /// `"dao"`, `"dao-shrinking"`, `"open-loop"`, `"lawnmower"` or `"greedy"`, with `-x<knob>`
    /// when the strategy is flown at several knob settings or at one that is not 1
    /// (`"dao-x0.1"`).
    #[pyo3(get)]
    pub name: String,
    /// The seeds, in the order of the runs.
    #[pyo3(get)]
    pub seeds: Vec<u64>,
    /// The names of the last axis of `rows`.
    #[pyo3(get)]
    pub columns: Vec<String>,
    /// Per seed and mission step `0..=T`, float64 `(seeds, T + 1, 8)`: the step, the filter's
    /// weighted variance `sum_j t_j p_j`, the weighted RMSE of the estimate against the truth
    /// (field units), the mean normalised squared error, the share of cells within two sigma,
    /// the control effort executed so far (`sum 1/2 u^T Qu u` with the scenario's `Qu`), the
    /// evaluations of `J` of a replan made at that step (0: none) and the physical effort so
    /// far (`sum 1/2 |u|^2`). Step 0 is the prior.
    #[pyo3(get)]
    pub rows: Py<PyArray3<f64>>,
    /// The executed positions `(x, y)` of every vehicle at steps `0..=T`, float64
    /// `(seeds, vehicles, T + 1, 2)` (length units).
    #[pyo3(get)]
    pub paths: Py<PyArray4<f64>>,
    /// `|estimate - truth|` per cell at the end, float64 `(seeds, ny, nx)` (field units).
    #[pyo3(get)]
    pub final_error: Py<PyArray3<f64>>,
    /// Per seed, every plan made (the getter `replans` makes them dicts).
    pub plans: Vec<Vec<Replan>>,
}

#[pymethods]
impl StrategyRuns {
    /// Per seed, every plan made: dicts with `step`, `horizon`, `evaluations`, `status`,
    /// `predicted_trace`, `predicted_effort` and `seconds`.
    #[getter]
    fn replans<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let seeds = PyList::empty(py);
        for plans in &self.plans {
            let list = PyList::empty(py);
            for p in plans {
                list.append(replan_dict(py, p)?)?;
            }
            seeds.append(list)?;
        }
        Ok(seeds)
    }

    fn __repr__(&self) -> String {
        format!("StrategyRuns({}: {} seeds)", self.name, self.seeds.len())
    }
}

/// A simulated mission: every strategy (at every knob setting) on every seed.
#[pyclass(frozen, module = "dao")]
pub struct Mission {
    /// The names of the runs flown (strategy and knob), in order.
    #[pyo3(get)]
    pub strategies: Vec<String>,
    /// The runs of each, in the order of `strategies`.
    pub flown: Vec<(String, Py<StrategyRuns>)>,
    /// `dao-host mission`'s `summary.json` text.
    pub summary_json: String,
    /// Wall time of the whole simulation (seconds).
    #[pyo3(get)]
    pub seconds: f64,
}

#[pymethods]
impl Mission {
    /// The runs of each strategy, by name, in the order of `strategies` (a fresh dict on
    /// every read).
    #[getter]
    fn runs<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (name, r) in &self.flown {
            d.set_item(name, r.clone_ref(py))?;
        }
        Ok(d)
    }

    /// `dao-host mission`'s `summary.json` as a dict (a fresh one on every read): the settings
    /// and, per strategy, the spread over seeds (mean, std, min, max) of the final metrics, the
    /// plans and their wall time.
    #[getter]
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        py.import("json")?.call_method1("loads", (self.summary_json.as_str(),))
    }

    fn __repr__(&self) -> String {
        format!("Mission({}; {:.1} s)", self.strategies.join(", "), self.seconds)
    }
}

/// The strategy named `name`.
fn strategy(name: &str) -> PyResult<Strategy> {
    Strategy::named(name).ok_or_else(|| {
        let all: Vec<String> = Strategy::ALL.iter().map(|s| format!("{:?}", s.name())).collect();
        input("strategies", format_args!("expected one of {}, got {name:?}", all.join(", ")))
    })
}

/// Flies the mission `args` over `data`, the summary as JSON text; stops when `watch` asks.
fn compute(
    data: &Data,
    request: &Request,
    watch: &dyn Watch,
) -> Result<(Results, String, dao_engine::mission::Options)> {
    let source = data.source.as_str();
    let s = &data.scenario;
    let options = request.options(s.horizon.steps as usize, s.vehicles.len())?;
    let setup = Setup::new(source, s.clone(), data.bytes.clone(), data.ensemble.clone(), options)?;
    let results = simulate(&setup, watch)?;
    let summary = output::summary(&setup.options, source, "dao.mission", &results.records, results.seconds);
    let text = serde_json::to_string(&summary).map_err(|e| Error::internal(format_args!("summary: {e}")))?;
    Ok((results, text, setup.options))
}

/// One replan as a dict: `step`, `horizon`, `evaluations`, `status`, `predicted_trace`,
/// `predicted_effort`, `seconds`.
pub fn replan_dict<'py>(py: Python<'py>, p: &Replan) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("step", p.step)?;
    d.set_item("horizon", p.horizon)?;
    d.set_item("evaluations", p.evaluations)?;
    d.set_item("status", p.status)?;
    d.set_item("predicted_trace", p.predicted_trace)?;
    d.set_item("predicted_effort", p.predicted_effort)?;
    d.set_item("seconds", p.seconds)?;
    Ok(d)
}

/// The runs of one strategy as arrays.
fn runs(py: Python<'_>, name: &str, records: &[Record], nx: usize, ny: usize) -> PyResult<StrategyRuns> {
    let seeds = records.len();
    let points = records.first().map_or(0, |r| r.rows.len());
    let vehicles = records.first().map_or(0, |r| r.paths.len());
    let rows: Vec<f64> = records
        .iter()
        .flat_map(|r| r.rows.iter())
        .flat_map(|w| {
            [
                w.step as f64,
                w.weighted_variance,
                w.weighted_rmse,
                w.consistency,
                w.within_two_sigma,
                w.effort,
                w.replan_evaluations as f64,
                w.physical_effort,
                w.grid_rmse,
            ]
        })
        .collect();
    let rows = Array3::from_shape_vec((seeds, points, COLUMNS.len()), rows).map_err(|e| input("mission rows", e))?;
    let paths: Vec<f64> = records.iter().flat_map(|r| r.paths.iter().flatten().flatten().copied()).collect();
    let paths = Array4::from_shape_vec((seeds, vehicles, points, 2), paths).map_err(|e| input("mission paths", e))?;
    let error: Vec<f64> = records.iter().flat_map(|r| r.final_error.iter().copied()).collect();
    let error = Array3::from_shape_vec((seeds, ny, nx), error).map_err(|e| input("mission final error", e))?;
    Ok(StrategyRuns {
        name: name.to_string(),
        seeds: records.iter().map(|r| r.seed).collect(),
        columns: COLUMNS.iter().map(|c| c.to_string()).collect(),
        rows: read_only(rows.into_pyarray(py))?.unbind(),
        paths: read_only(paths.into_pyarray(py))?.unbind(),
        final_error: read_only(error.into_pyarray(py))?.unbind(),
        plans: records.iter().map(|r| r.replans.clone()).collect(),
    })
}

/// Simulates the adaptive mission over `scenario` (its horizon `K` is the planning window),
/// as `dao-host mission` does, and returns its metrics (no files are written).
///
/// `steps`: mission length `T` (default `4 K`). `replan_every`: DAO replans every `M` steps
/// (default `max(1, K / 5)`). `evals`: evaluations of `J` per replan (deterministic);
/// `budget`: seconds of wall clock per replan instead (not reproducible). `current`: `(cx,
/// cy)` length units per step added to every vehicle's position; `current_walk`: standard
/// deviation of its random walk per axis and step. A scenario with an ensemble member flies an
/// ensemble mission (the field moves): `current_error`: `(bx, by)`, the true current of the
/// field minus the ensemble's, length units per step, and `current_error_walk` its random
/// walk's standard deviation per axis and step. `seeds` worlds from `seed` on.
/// `lose_vehicle`: `(vehicle, step)`, the vehicle (from 0) lost at that mission step.
/// `strategies`: some of `"dao"`, `"dao-shrinking"` (replanning to the mission's end, `K' = T -
/// s`), `"open-loop"`, `"lawnmower"`, `"greedy"`, and over an ensemble `"ensemble-dao"`,
/// `"ensemble-open-loop"` (default `dao`, `open-loop`, `lawnmower`; over an ensemble
/// `ensemble-dao`, `ensemble-open-loop`, `dao`, `lawnmower`, `greedy`).
/// `effort_scales`: scales of the control weight the planning strategies plan with, each flown
/// (default `[1]`); `lawnmower_passes`: the lawnmower's passes over its pattern (default `[1]`);
/// `greedy_speeds`: the greedy baseline's speeds in lawnmower one-pass speeds (default `[1]`).
/// Effort is counted with the scenario's `Qu` (`effort`) and as `sum 1/2 |u|^2`
/// (`physical_effort`); `summary["equal_effort"]` reads every strategy's front at the
/// lawnmower's effort and at a quarter of it.
/// `verification`: `"rolling"` or `"fixed"`. `precision`: of the filter and the planner.
/// `threads`: runs (strategy x seed) flown in parallel; `plan_threads`: threads each plan is
/// evaluated on; the results depend on neither.
/// The GIL is released while dao flies; Ctrl-C stops it with `KeyboardInterrupt`. Raises
/// `DaoError` naming the argument.
#[pyfunction]
#[pyo3(signature = (
    scenario, steps=None, replan_every=None, evals=40, budget=None, current=(0.0, 0.0), current_walk=0.0,
    current_error=(0.0, 0.0), current_error_walk=0.0, seeds=10, seed=0, lose_vehicle=None, strategies=None, effort_scales=None, lawnmower_passes=None,
    greedy_speeds=None, verification="rolling", precision="f64", threads=1, plan_threads=1
))]
// Python shows literal defaults only: the tuples are spelled out here.
#[pyo3(text_signature = "(scenario, steps=None, replan_every=None, evals=40, budget=None, current=(0.0, 0.0), \
    current_walk=0.0, current_error=(0.0, 0.0), current_error_walk=0.0, seeds=10, seed=0, lose_vehicle=None, \
    strategies=None, effort_scales=None, lawnmower_passes=None, greedy_speeds=None, verification='rolling', \
    precision='f64', threads=1, plan_threads=1)")]
#[allow(clippy::too_many_arguments)]
pub fn mission(
    py: Python<'_>,
    scenario: &Bound<'_, Scenario>,
    steps: Option<i64>,
    replan_every: Option<i64>,
    evals: i64,
    budget: Option<f64>,
    current: (f64, f64),
    current_walk: f64,
    current_error: (f64, f64),
    current_error_walk: f64,
    seeds: i64,
    seed: i64,
    lose_vehicle: Option<(i64, i64)>,
    strategies: Option<Vec<String>>,
    effort_scales: Option<Vec<f64>>,
    lawnmower_passes: Option<Vec<f64>>,
    greedy_speeds: Option<Vec<f64>>,
    verification: &str,
    precision: &str,
    threads: i64,
    plan_threads: i64,
) -> PyResult<Mission> {
    let data = scenario.get().data.clone();
    let any = 0..=i64::MAX;
    let (steps, replan_every) =
        (whole_or_none("steps", steps, any.clone())?, whole_or_none("replan_every", replan_every, any.clone())?);
    let (evals, seeds, seed) =
        (whole("evals", evals, any.clone())?, whole("seeds", seeds, any.clone())?, whole("seed", seed, any.clone())?);
    let lose = match lose_vehicle {
        Some((v, s)) => Some((whole("lose_vehicle[0]", v, any.clone())?, whole("lose_vehicle[1]", s, any.clone())?)),
        None => None,
    };
    let (threads, plan_threads) = (whole("threads", threads, any.clone())?, whole("plan_threads", plan_threads, any)?);
    let precision = shared::precision(precision)?;
    let verification = match verification {
        "rolling" => Verification::Rolling,
        "fixed" => Verification::Fixed,
        other => return Err(input("verification", format_args!("expected \"rolling\" or \"fixed\", got {other:?}"))),
    };
    let strategies = match strategies {
        None => dao_engine::mission::default_strategies(data.ensemble.is_some()),
        Some(names) => names.iter().map(|n| strategy(n)).collect::<PyResult<_>>()?,
    };
    let request = Request {
        steps,
        replan_every,
        budget,
        evals,
        current: [current.0, current.1],
        current_walk,
        current_error: [current_error.0, current_error.1],
        current_error_walk,
        seeds,
        seed,
        lose,
        strategies,
        effort_scales: effort_scales.unwrap_or_else(|| vec![1.0]),
        lawnmower_passes: lawnmower_passes.unwrap_or_else(|| vec![1.0]),
        greedy_speeds: greedy_speeds.unwrap_or_else(|| vec![1.0]),
        verification,
        precision,
        threads,
        plan_threads,
    };
    let (results, summary_json, options) = detached(py, from_flag, |watch| compute(&data, &request, watch))?;
    let (nx, ny) = (data.scenario.grid.nx as usize, data.scenario.grid.ny as usize);
    let mut flown = Vec::new();
    for (e, records) in options.entries().iter().zip(&results.records) {
        flown.push((e.name(), Py::new(py, runs(py, &e.name(), records, nx, ny)?)?));
    }
    let strategies = flown.iter().map(|(name, _)| name.clone()).collect();
    Ok(Mission { strategies, flown, summary_json, seconds: results.seconds })
}

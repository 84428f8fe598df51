//! `dao.plan`: the on-board planner run over the host's threaded evaluation, as `dao-host
//! plan` runs it (`dao_engine::plan::plan_with`, or `dao_engine::ensemble::plan` for a
//! scenario with an ensemble): L-BFGS from the scenario's initial controls, within its
//! actuator limits, with its optimiser settings.

use numpy::{PyArray1, PyArray2, PyArray3};
use pyo3::prelude::*;

use dao_core::Real;
use dao_engine::capacity::{LANES, PLAN_PAIRS};
use dao_engine::ensemble;
use dao_engine::error::Result;
use dao_engine::plan::{self as host_plan, PlanOptions, Planned};
use dao_engine::session::Precision;
use dao_engine::watch::Watch;

use crate::arrays;
use crate::compute::detached;
use crate::error::{from_flag, host};
use crate::options;
use crate::scenario::{Data, Scenario};

/// A plan: the best controls found, where they take the vehicles, what they cost and how the
/// search went.
#[pyclass(frozen, get_all, module = "dao")]
pub struct Plan {
    /// `"f32"` or `"f64"`: the arithmetic the planner ran in.
    pub precision: String,
    /// The best controls, float64 `(vehicles, steps, components)`.
    pub controls: Py<PyArray3<f64>>,
    /// Every vehicle's position `(x, y)` at steps `0..=K` under them, float64
    /// `(vehicles, steps + 1, 2)` (length units).
    pub waypoints: Py<PyArray3<f64>>,
    /// The same under the scenario's initial controls.
    pub initial_waypoints: Py<PyArray3<f64>>,
    /// `J` of the plan.
    pub cost: f64,
    /// `trace(T P_F)` of the plan.
    pub trace_term: f64,
    /// The control effort of the plan.
    pub effort_term: f64,
    /// `J` at the scenario's initial controls.
    pub initial_cost: f64,
    /// How the search ended: `converged_gradient`, `converged_relative_decrease`,
    /// `iteration_limit`, `evaluation_limit`, `budget` (the time limit) or
    /// `line_search_failed`.
    pub status: String,
    /// Iterations (accepted steps).
    pub iterations: usize,
    /// Evaluations of `J` and its gradient, the start included.
    pub evaluations: usize,
    /// `J` at the start and after every iteration, float64 `(iterations + 1,)` (at most the
    /// first 4096 values).
    pub history: Py<PyArray1<f64>>,
    /// The prior variance `p0` per cell, float64 `(ny, nx)` (for an ensemble scenario, the
    /// ensemble's spread).
    pub p0: Py<PyArray2<f64>>,
    /// The forecast variance `pF` under the plan, float64 `(ny, nx)`.
    pub forecast: Py<PyArray2<f64>>,
    /// For an ensemble scenario, the sensitivity `-dJ/drho` at step 1 under the initial
    /// controls, float64 `(ny, nx)`; `None` otherwise.
    pub sensitivity: Option<Py<PyArray2<f64>>>,
    /// Sweep lanes `B` the plan was computed with.
    pub lanes: usize,
    /// L-BFGS pairs kept.
    pub pairs: usize,
}

#[pymethods]
impl Plan {
    fn __repr__(&self) -> String {
        format!(
            "Plan({} lanes={} pairs={}: {}, J {:e} -> {:e}, {} iterations, {} evaluations)",
            self.precision,
            self.lanes,
            self.pairs,
            self.status,
            self.initial_cost,
            self.cost,
            self.iterations,
            self.evaluations
        )
    }
}

// The signature's literal defaults (Python shows literals only) are the host's.
const _: () = assert!(LANES == 8 && PLAN_PAIRS == 20);

/// What a plan computed: the engine's run and, for an ensemble, the sensitivity map.
type Computed = (Planned, Option<Vec<f64>>);

/// Plans `data` in precision `T`, stopping when `watch` asks.
fn compute<T: Real + Send + Sync>(data: &Data, options: &PlanOptions, watch: &dyn Watch) -> Result<Computed> {
    let (bytes, source) = (&data.bytes, data.source.as_str());
    let &PlanOptions { max_iters, time_limit, threads, .. } = options;
    match &data.ensemble {
        Some(_) if (options.lanes, options.pairs) != (LANES, PLAN_PAIRS) => {
            let why = format!("an ensemble scenario is planned with {LANES} lanes and {PLAN_PAIRS} pairs only");
            Err(dao_engine::error::Error::input(source, why))
        }
        Some(spec) => {
            let limits = (max_iters, time_limit);
            let e = ensemble::plan::<T>(bytes, &data.scenario.grid, spec, source, limits, threads, watch)?;
            Ok((e.run, Some(e.sensitivity)))
        }
        None => Ok((host_plan::plan_with::<T>(bytes, source, options, watch)?, None)),
    }
}

/// Plans `scenario`: L-BFGS (or the scenario's optimiser) from its initial controls, inside
/// its actuator limits, exactly as `dao-host plan` does.
///
/// `precision`: `"f32"` (the default, what a vehicle runs) or `"f64"`. `max_iters`: at most
/// this many iterations (default: the scenario's `optimizer.max_iterations`; its
/// `max_evaluations` still applies). `time_limit`: stop after this many seconds of wall
/// clock, keeping the best controls found. `threads`: threads sweeping bands of cells; the
/// plan is the same bits for any count. `lanes` (1, 2, 4 or 8) and `pairs` (1 to 20): the
/// sweep's lane count `B` and the L-BFGS pairs `M`, which set the plan's bits; a vehicle's
/// values reproduce its plan (the defaults are `dao-host plan`'s; dao-core's `Planner` and the
/// firmware use `lanes=4, pairs=8`, so their plans differ in the last digits). The GIL is
/// released while dao plans; Ctrl-C stops it with `KeyboardInterrupt`.
#[pyfunction]
#[pyo3(signature = (scenario, precision="f32", max_iters=None, time_limit=None, threads=1, lanes=8, pairs=20))]
#[allow(clippy::too_many_arguments)]
pub fn plan(
    py: Python<'_>,
    scenario: &Bound<'_, Scenario>,
    precision: &str,
    max_iters: Option<i64>,
    time_limit: Option<f64>,
    threads: i64,
    lanes: i64,
    pairs: i64,
) -> PyResult<Plan> {
    let data = scenario.get().data.clone();
    let precision = options::precision(precision)?;
    let threads = options::threads("threads", threads)?;
    let max_iters = options::whole_or_none("max_iters", max_iters, 1..=i64::from(u32::MAX))?;
    let lanes = options::whole("lanes", lanes, 1..=LANES as i64)?;
    let pairs = options::whole("pairs", pairs, 1..=PLAN_PAIRS as i64)?;
    let limit = time_limit.map(|s| host_plan::time_limit(s, "time_limit")).transpose().map_err(host)?;
    let options = PlanOptions { max_iters, time_limit: limit, threads, lanes, pairs };
    let (run, sensitivity) = detached(py, from_flag, |watch| match precision {
        Precision::F32 => compute::<f32>(&data, &options, watch),
        Precision::F64 => compute::<f64>(&data, &options, watch),
    })?;
    let (nx, ny) = (data.scenario.grid.nx as usize, data.scenario.grid.ny as usize);
    let p = run.plan;
    Ok(Plan {
        precision: run.precision.name().to_string(),
        controls: arrays::controls(py, &data.shape, &p.controls)?.unbind(),
        waypoints: arrays::waypoints(py, &p.waypoints)?.unbind(),
        initial_waypoints: arrays::waypoints(py, &run.initial_waypoints)?.unbind(),
        cost: p.cost,
        trace_term: p.trace_term,
        effort_term: p.effort_term,
        initial_cost: run.initial_cost,
        status: p.status,
        iterations: p.iterations,
        evaluations: p.evaluations,
        history: arrays::vector(py, p.history)?.unbind(),
        p0: arrays::grid_map(py, run.p0, nx, ny)?.unbind(),
        forecast: arrays::grid_map(py, run.forecast, nx, ny)?.unbind(),
        sensitivity: sensitivity.map(|s| arrays::grid_map(py, s, nx, ny).map(Bound::unbind)).transpose()?,
        lanes: p.lanes,
        pairs: p.pairs,
    })
}

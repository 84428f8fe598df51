//! `dao.evaluate`: `J`, its two terms and its gradient `dJ/du` at the scenario's initial
//! controls or at given ones, as `dao-host eval --json` computes them (the same library
//! calls: `dao_engine::session::Session::evaluation`, or
//! `dao_engine::ensemble::evaluate` for a scenario with an ensemble).

use std::io::Write as _;

use numpy::PyArray3;
use pyo3::prelude::*;

use dao_core::Real;
use dao_engine::ensemble;
use dao_engine::error::{Error, InFile, Result};
use dao_engine::format::controls_file::{ControlTable, ControlsFile};
use dao_engine::session::{Evaluation as HostEvaluation, Precision, Session};

use crate::arrays;
use crate::compute::detached;
use crate::error::host;
use crate::options;
use crate::scenario::{Data, Scenario};

/// `J = trace_term + effort_term` and its gradient at one set of controls.
#[pyclass(frozen, get_all, module = "dao")]
pub struct Evaluation {
    /// `"f32"` or `"f64"`: the arithmetic used (the numbers are its results, converted to
    /// float exactly).
    pub precision: String,
    /// `J`, the objective: `trace_term + effort_term`.
    pub cost: f64,
    /// `trace(T P_F)`: the target-weighted forecast variance (field units² times the weights).
    pub trace_term: f64,
    /// The control effort `sum over vehicles and steps of 1/2 u^T Qu u`.
    pub effort_term: f64,
    /// `dJ/du`, float64 `(vehicles, steps, components)` (the controls' shape; padding 0).
    pub gradient: Py<PyArray3<f64>>,
}

#[pymethods]
impl Evaluation {
    fn __repr__(&self) -> String {
        format!(
            "Evaluation({}: cost={:e}, trace_term={:e}, effort_term={:e})",
            self.precision, self.cost, self.trace_term, self.effort_term
        )
    }
}

/// Evaluates `data` in precision `T` at `table` (the initial controls if `None`) on `threads`
/// threads.
fn compute<T: Real + Send + Sync>(data: &Data, table: Option<&ControlTable>, threads: usize) -> Result<HostEvaluation> {
    let source = data.source.as_str();
    match &data.ensemble {
        Some(spec) => {
            // dao-host's ensemble evaluation reads given controls from a controls file.
            let file = match table {
                Some(t) => Some(controls_file(t)?),
                None => None,
            };
            let path = file.as_ref().map(|f| f.path());
            ensemble::evaluate::<T>(&data.bytes, &data.scenario.grid, spec, source, path, threads)
        }
        None => {
            let mut session = Session::<T>::load(&data.bytes).in_file(source)?;
            session.set_threads(threads);
            let u = match table {
                None => session.initial_copy().in_file(source)?,
                Some(t) => session.controls_of(t).in_file("controls")?,
            };
            session.evaluation(&u).in_file(source)
        }
    }
}

/// A temporary controls file holding `table` (deleted when dropped).
fn controls_file(table: &ControlTable) -> Result<tempfile::NamedTempFile> {
    let text = serde_json::to_string(&ControlsFile { controls: table.clone() })
        .map_err(|e| Error::internal(format_args!("controls as JSON: {e}")))?;
    let mut file = tempfile::Builder::new()
        .prefix("dao-controls-")
        .suffix(".json")
        .tempfile()
        .map_err(|e| Error::usage(format_args!("cannot create a temporary controls file: {e}")))?;
    file.write_all(text.as_bytes())
        .map_err(|e| Error::usage(format_args!("cannot write a temporary controls file: {e}")))?;
    Ok(file)
}

/// `J`, its trace and effort terms, and the gradient `dJ/du` of `scenario`.
///
/// `controls`: float64-convertible array `(vehicles, steps, components)` (default: the
/// scenario's initial controls). `precision`: `"f64"` or `"f32"` (what a vehicle runs).
/// `threads`: threads sweeping bands of cells; the result is the same bits for any count.
/// The GIL is released while dao computes. Raises `DaoError` on a controls array of the wrong
/// shape or with a non-finite entry, naming the entry.
#[pyfunction]
#[pyo3(signature = (scenario, controls=None, precision="f64", threads=1))]
pub fn evaluate(
    py: Python<'_>,
    scenario: &Bound<'_, Scenario>,
    controls: Option<&Bound<'_, PyAny>>,
    precision: &str,
    threads: i64,
) -> PyResult<Evaluation> {
    let data = scenario.get().data.clone();
    let precision = options::precision(precision)?;
    let threads = options::threads("threads", threads)?;
    let table = controls.map(|c| arrays::table_of(c, &data.shape, "controls")).transpose()?;
    let e = detached(py, host, |_| match precision {
        Precision::F32 => compute::<f32>(&data, table.as_ref(), threads),
        Precision::F64 => compute::<f64>(&data, table.as_ref(), threads),
    })?;
    Ok(Evaluation {
        precision: e.precision.to_string(),
        cost: e.cost,
        trace_term: e.trace_term,
        effort_term: e.effort_term,
        gradient: arrays::controls(py, &data.shape, &e.gradient)?.unbind(),
    })
}

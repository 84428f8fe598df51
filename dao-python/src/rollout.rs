//! `dao.waypoints`: where the vehicles go under a set of controls (the rollout of the
//! vehicles' dynamics, `dao_engine::session::Session::waypoints`).

use numpy::PyArray3;
use pyo3::prelude::*;

use dao_core::Real;
use dao_engine::error::{InFile, Result};
use dao_engine::format::controls_file::ControlTable;
use dao_engine::session::{Precision, Session};

use crate::arrays;
use crate::compute::detached;
use crate::error::host;
use crate::options;
use crate::scenario::{Data, Scenario};

/// The waypoints of `data` in precision `T` under `table` (the initial controls if `None`).
fn compute<T: Real>(data: &Data, table: Option<&ControlTable>) -> Result<Vec<Vec<[f64; 2]>>> {
    let source = data.source.as_str();
    let mut session = Session::<T>::load(&data.bytes).in_file(source)?;
    let u = match table {
        None => session.initial_copy().in_file(source)?,
        Some(t) => session.controls_of(t).in_file("controls")?,
    };
    session.waypoints(&u).in_file(source)
}

/// Every vehicle's position `(x, y)` (length units) at steps `0..=K` under `controls`
/// (default: the scenario's initial controls), float64 `(vehicles, steps + 1, 2)`; step 0 is
/// the initial state. `controls` and `precision` as for `dao.evaluate`.
#[pyfunction]
#[pyo3(signature = (scenario, controls=None, precision="f64"))]
pub fn waypoints<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, Scenario>,
    controls: Option<&Bound<'py, PyAny>>,
    precision: &str,
) -> PyResult<Bound<'py, PyArray3<f64>>> {
    let data = scenario.get().data.clone();
    let precision = options::precision(precision)?;
    let table = controls.map(|c| arrays::table_of(c, &data.shape, "controls")).transpose()?;
    let points = detached(py, host, |_| match precision {
        Precision::F32 => compute::<f32>(&data, table.as_ref()),
        Precision::F64 => compute::<f64>(&data, table.as_ref()),
    })?;
    arrays::waypoints(py, &points)
}

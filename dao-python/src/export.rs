//! `dao.export`: a plan as the files a ground station or an autopilot loads (QGroundControl
//! `.plan`, MAVLink `QGC WPL 110`, GeoJSON), the files `dao-host export` writes
//! (`dao_engine::export`).

use std::collections::BTreeMap;
use std::path::PathBuf;

use pyo3::prelude::*;

use dao_engine::export::{Format, Thinning};

use crate::arrays;
use crate::compute::detached;
use crate::error::{host, input};
use crate::options::whole_or_none;
use crate::scenario::Scenario;

/// The formats named in `formats` (default: all three).
fn formats(names: Option<Vec<String>>) -> PyResult<Vec<Format>> {
    let Some(names) = names else { return Ok(Format::ALL.to_vec()) };
    names
        .iter()
        .map(|n| {
            Format::named(n)
                .ok_or_else(|| input("formats", format_args!("expected \"qgc\", \"wpl\" or \"geojson\", got {n:?}")))
        })
        .collect()
}

/// The export of `controls` (default: the scenario's initial controls; float64 `(vehicles,
/// steps, components)` as for `dao.evaluate`, e.g. `dao.plan(s).controls`) over a scenario
/// with a `geography` member: a dict of file name to text, `vehicle-I.plan` (QGroundControl)
/// and `vehicle-I.waypoints` (`QGC WPL 110`) per vehicle and `plan.geojson`.
///
/// `formats` is a list of `"qgc"`, `"wpl"` and `"geojson"` (default all). Waypoints are thinned
/// to every `every`th step (and the last), or, when `every` is None, to as few as keep the
/// flown path within `tolerance` metres of the plan in time (`dao-host export --help` and the
/// `dao_engine::export` docs give the rule). With `out` (a directory, created if needed) the
/// files are also written there, all moved into place together. Raises `DaoError` naming the
/// argument or the scenario's missing `geography`.
#[pyfunction]
#[pyo3(signature = (scenario, controls=None, formats=None, every=None, tolerance=1.0, out=None))]
pub fn export(
    py: Python<'_>,
    scenario: &Bound<'_, Scenario>,
    controls: Option<&Bound<'_, PyAny>>,
    formats: Option<Vec<String>>,
    every: Option<i64>,
    tolerance: f64,
    out: Option<PathBuf>,
) -> PyResult<BTreeMap<String, String>> {
    let data = scenario.get().data.clone();
    let formats = self::formats(formats)?;
    let rule = match whole_or_none("every", every, 0..=i64::from(u32::MAX))? {
        Some(n) => Thinning::Every(n).check("every"),
        None => Thinning::Tolerance(tolerance).check("tolerance"),
    }
    .map_err(host)?;
    let table = match controls {
        Some(c) => arrays::table_of(c, &data.shape, "controls")?,
        None => data.initial.clone(),
    };
    detached(py, host, move |_| {
        let files = dao_engine::export::files(&data.host_file(), &table, &formats, rule, (&data.source, "controls"))?;
        if let Some(dir) = &out {
            dao_engine::export::write(dir, &files)?;
        }
        Ok(files.into_iter().collect())
    })
}

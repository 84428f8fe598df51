//! The ready-made scenarios of `dao-host preset`: `dao.preset_paper`, `dao.preset_fleet`,
//! `dao.preset_mission` and `dao.preset_targeting` (each built by `dao_engine::preset` and
//! validated like any scenario).

use pyo3::prelude::*;

use dao_core::preset::Prior;
use dao_engine::error::{InFile, Result};
use dao_engine::format::geography::{GeographySpec, ProjectionSpec};
use dao_engine::preset::{self, FleetOptions, MissionOptions, PaperOptions, TargetingOptions};

use crate::compute::detached;
use crate::error::{host, input};
use crate::options::whole;
use crate::scenario::{Data, Scenario};

/// `"uniform"`, `"bumps"` or `"sum"` as the paper's prior.
fn prior(name: &str) -> PyResult<Prior> {
    match name {
        "uniform" => Ok(Prior::Uniform),
        "bumps" => Ok(Prior::Bumps),
        "sum" => Ok(Prior::Sum),
        other => Err(input("prior", format_args!("expected \"uniform\", \"bumps\" or \"sum\", got {other:?}"))),
    }
}

/// The whole numbers a preset's `grid` (points per side) and `steps` may be before the preset
/// itself checks them against its own rules (a `u32`).
const GRID: std::ops::RangeInclusive<i64> = 0..=u32::MAX as i64;
/// See [`GRID`].
const STEPS: std::ops::RangeInclusive<i64> = GRID;

/// `None`, `"local"` or `"utm"` as the geography of a preset: the grid over Monterey Bay
/// (`dao_engine::preset::monterey_bay`) on that projection.
fn place(geography: Option<&str>) -> PyResult<Option<GeographySpec>> {
    let projection = match geography {
        None => return Ok(None),
        Some("local") => ProjectionSpec::Local,
        Some("utm") => ProjectionSpec::Utm { zone: None, south: None },
        Some(other) => {
            return Err(input("geography", format_args!("expected None, \"local\" or \"utm\", got {other:?}")));
        }
    };
    Ok(Some(preset::monterey_bay(projection)))
}

/// Builds and validates a preset with `build`, the GIL released.
fn build(py: Python<'_>, build: impl FnOnce() -> Result<Data> + Send) -> PyResult<Scenario> {
    detached(py, host, |_| build()).map(Scenario::of)
}

/// The paper's example (section V): `grid x grid` points over `[0, 100]^2`, `K = F = steps`,
/// two point-mass vehicles at rest at `(0, 0)` with cameras of `beta` (`> 0`; 0.1 the wide
/// view, 1 the narrow one) and `eps = 0.001`, the prior `p0` `"uniform"` (1), `"bumps"` (three
/// Gaussian bumps) or `"sum"` (1 + the bumps), and the arc initial controls. The defaults are
/// the paper's full size (101 x 101, 300 steps).
///
/// Every preset takes `geography`: `None`, or `"local"` (a local tangent plane) or `"utm"` to
/// place the `[0, 100]^2` grid over Monterey Bay (a 20 km square, 200 m per length unit, 60 s
/// per step, waypoints 50 m above home), for `dao.export`.
#[pyfunction]
#[pyo3(signature = (prior="bumps", beta=0.1, grid=101, steps=300, geography=None))]
pub fn preset_paper(
    py: Python<'_>,
    prior: &str,
    beta: f64,
    grid: i64,
    steps: i64,
    geography: Option<&str>,
) -> PyResult<Scenario> {
    let (grid, steps) = (whole("grid", grid, GRID)?, whole("steps", steps, STEPS)?);
    let options = PaperOptions { prior: self::prior(prior)?, beta, grid, steps };
    let place = place(geography)?;
    build(py, move || {
        let source = "preset paper";
        Data::checked(source, preset::paper(&options).in_file(source)?, None, place)
    })
}

/// A mixed fleet over `grid x grid` points of `[0, 100]^2`, `K = F = steps`: two camera
/// drones that return to base, a probe boat (unicycle) measuring every third step, four buoys
/// measuring every fifth step, process noise and penalties (`dao_engine::preset::fleet`).
#[pyfunction]
#[pyo3(signature = (grid=61, steps=150, geography=None))]
pub fn preset_fleet(py: Python<'_>, grid: i64, steps: i64, geography: Option<&str>) -> PyResult<Scenario> {
    let (grid, steps) = (whole("grid", grid, GRID)?, whole("steps", steps, STEPS)?);
    let place = place(geography)?;
    build(py, move || {
        let source = "preset fleet";
        Data::checked(source, preset::fleet(&FleetOptions { grid, steps }).in_file(source)?, None, place)
    })
}

/// The paper's field and fleet sized for `dao.mission`: `grid x grid` points, `K = F =
/// steps`, bumps prior, cameras `beta = 0.1`; `growing=True` adds logistic growth.
#[pyfunction]
#[pyo3(signature = (growing=false, grid=51, steps=50, geography=None))]
pub fn preset_mission(
    py: Python<'_>,
    growing: bool,
    grid: i64,
    steps: i64,
    geography: Option<&str>,
) -> PyResult<Scenario> {
    let (grid, steps) = (whole("grid", grid, GRID)?, whole("steps", steps, STEPS)?);
    let place = place(geography)?;
    build(py, move || {
        let source = "preset mission";
        Data::checked(source, preset::mission(&MissionOptions { growing, grid, steps }).in_file(source)?, None, place)
    })
}

/// A field that moves, for the ensemble engine: `grid x grid` points over `[0, 100]^2`, a
/// current of 0.625 length units per step along `+x`, a target box at the east edge, `K =
/// steps`, `F = K + 80`, a built-in ensemble of `members` members localised by the default
/// rule, two vehicles with short-range probes starting in the middle. The scenario carries the host-only `ensemble` member.
#[pyfunction]
#[pyo3(signature = (grid=41, steps=60, members=32, geography=None))]
pub fn preset_targeting(
    py: Python<'_>,
    grid: i64,
    steps: i64,
    members: i64,
    geography: Option<&str>,
) -> PyResult<Scenario> {
    let (grid, steps) = (whole("grid", grid, GRID)?, whole("steps", steps, STEPS)?);
    let members = whole("members", members, GRID)?;
    let place = place(geography)?;
    build(py, move || {
        let source = "preset targeting";
        let (s, e) = preset::targeting(&TargetingOptions { grid, steps, members }).in_file(source)?;
        Data::checked(source, s, Some(e), place)
    })
}

//! The Python module `dao`: dao's scenarios, presets, `J` and its gradient, plans and the
//! simulated mission, as numpy arrays and plain values, and plans as the files autopilots load.
//!
//! It wraps dao-engine (the library the `dao-host` commands are thin clients of), so a result
//! from Python is the result of the same command: the same loading and validation
//! ([`scenario`], [`presets`]), evaluation ([`evaluate`], [`rollout`]), planner ([`plan`]) and
//! mission ([`mission`]). Arrays cross as float64 numpy arrays of documented shapes
//! ([`arrays`], read-only); every computation runs off the interpreter with the GIL released
//! and stops on Ctrl-C ([`compute`]); dao's errors raise [`error::DaoError`] with the
//! argument's name or the field path.
//!
//! Built with maturin as an abi3 extension (CPython 3.9 and later): `pip install ./dao-python`.

pub mod arrays;
pub mod compute;
pub mod error;
pub mod evaluate;
pub mod export;
pub mod live;
pub mod mission;
pub mod options;
pub mod plan;
pub mod presets;
pub mod rollout;
pub mod scenario;

use pyo3::prelude::*;

/// dao plans where sensor vehicles go so that what they measure leaves the least forecast
/// uncertainty of a field a Kalman filter estimates (Dynamic Adaptive Observation).
///
/// Quick start (a few seconds; `help(dao.plan)` and the others say every argument)::
///
///     import dao
///     s = dao.preset_paper(grid=41, steps=60)   # the paper's example, smaller (default 101, 300)
///     p = dao.plan(s)                           # L-BFGS in f32, as a vehicle plans
///     print(p)                                  # Plan(f32 lanes=8 pairs=20: ..., J ... -> ...)
///     p.waypoints.shape                         # (vehicles, steps + 1, 2): x, y at steps 0..=K
///     e = dao.evaluate(s, p.controls)           # J, its trace and effort terms, dJ/du, in f64
///     m = dao.mission(dao.preset_mission(grid=21, steps=10), steps=20, seeds=2)
///     list(m.runs)                              # ['dao', 'open-loop', 'lawnmower']
///     b = dao.preset_mission(grid=21, steps=10, geography="local")  # over Monterey Bay
///     files = dao.export(b, dao.plan(b).controls)  # {'plan.geojson': ..., 'vehicle-0.plan': ...}
///
/// Scenarios come from `dao.load` (a path, JSON text, a dict or postcard bytes) or a preset.
/// Results are read-only numpy float64 arrays and plain values; bad input raises `DaoError`
/// (a `ValueError`) naming the argument or the scenario's field; Ctrl-C during a call raises
/// `KeyboardInterrupt` within a few tens of milliseconds. The defaults (f32, `lanes=8`,
/// `pairs=20`) are those of `dao-host plan` and the C library, so the same scenario gives the
/// same plan bits on every host surface.
#[pymodule]
fn dao(m: &Bound<'_, PyModule>) -> PyResult<()> {
    // numpy's C API now, while no signal is pending: fetched lazily, on the first array made,
    // a pending Ctrl-C would fail the fetch (and that call) instead of raising cleanly.
    numpy::PyArray1::<f64>::from_vec(m.py(), Vec::new());
    m.add("DaoError", m.py().get_type::<error::DaoError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<scenario::Scenario>()?;
    m.add_class::<evaluate::Evaluation>()?;
    m.add_class::<plan::Plan>()?;
    m.add_class::<mission::Mission>()?;
    m.add_class::<live::Live>()?;
    m.add_class::<mission::StrategyRuns>()?;
    m.add_function(wrap_pyfunction!(scenario::load, m)?)?;
    m.add_function(wrap_pyfunction!(presets::preset_paper, m)?)?;
    m.add_function(wrap_pyfunction!(presets::preset_fleet, m)?)?;
    m.add_function(wrap_pyfunction!(presets::preset_mission, m)?)?;
    m.add_function(wrap_pyfunction!(presets::preset_targeting, m)?)?;
    m.add_function(wrap_pyfunction!(evaluate::evaluate, m)?)?;
    m.add_function(wrap_pyfunction!(rollout::waypoints, m)?)?;
    m.add_function(wrap_pyfunction!(plan::plan, m)?)?;
    m.add_function(wrap_pyfunction!(export::export, m)?)?;
    m.add_function(wrap_pyfunction!(mission::mission, m)?)?;
    Ok(())
}

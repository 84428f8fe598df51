//! The Python module `dao`: dao's scenarios, presets, `J` and its gradient, plans and the
//! simulated mission, as numpy arrays and plain values.
//!
//! It wraps dao-engine (the library the `dao-host` commands are thin clients of), so a result
//! from Python is the result of the same command: the same loading and validation
//! ([`scenario`], [`presets`]), evaluation ([`evaluate`], [`rollout`]), planner ([`plan`]) and
//! mission ([`mission`]). Arrays cross as float64 numpy arrays of documented shapes
//! ([`arrays`]); every computation runs with the GIL released
//! ([`compute`]); dao's errors raise [`error::DaoError`] with the field path.
//!
//! Built with maturin as an abi3 extension (CPython 3.9 and later): `pip install ./dao-python`.

pub mod arrays;
pub mod compute;
pub mod error;
pub mod evaluate;
pub mod mission;
pub mod options;
pub mod plan;
pub mod presets;
pub mod rollout;
pub mod scenario;

use pyo3::prelude::*;

/// The module: its classes, functions and exception.
#[pymodule]
fn dao(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("DaoError", m.py().get_type::<error::DaoError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<scenario::Scenario>()?;
    m.add_class::<evaluate::Evaluation>()?;
    m.add_class::<plan::Plan>()?;
    m.add_class::<mission::Mission>()?;
    m.add_class::<mission::StrategyRuns>()?;
    m.add_function(wrap_pyfunction!(scenario::load, m)?)?;
    m.add_function(wrap_pyfunction!(presets::preset_paper, m)?)?;
    m.add_function(wrap_pyfunction!(presets::preset_fleet, m)?)?;
    m.add_function(wrap_pyfunction!(presets::preset_mission, m)?)?;
    m.add_function(wrap_pyfunction!(presets::preset_targeting, m)?)?;
    m.add_function(wrap_pyfunction!(evaluate::evaluate, m)?)?;
    m.add_function(wrap_pyfunction!(rollout::waypoints, m)?)?;
    m.add_function(wrap_pyfunction!(plan::plan, m)?)?;
    m.add_function(wrap_pyfunction!(mission::mission, m)?)?;
    Ok(())
}

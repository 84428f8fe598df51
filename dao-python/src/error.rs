//! The exception dao raises, [`DaoError`], and the conversions of dao-engine's and dao-core's
//! errors into it.
//!
//! The message is dao-engine's one-line message: where the problem is (the file, `json text`,
//! `dict`, a preset, or the argument), then the field path dao-engine's validation names, then
//! what is wrong, for example
//! `dict: vehicles[0].sensor.camera.beta: must be > 0, got -0.1`.

use pyo3::PyErr;
use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};

create_exception!(
    dao,
    DaoError,
    PyValueError,
    "A scenario, argument or file that dao refuses (a subclass of ValueError). The message names \
     where the problem is and the field path, for example \
     `dict: vehicles[0].sensor.camera.beta: must be > 0, got -0.1`."
);

/// A dao-engine error as a [`DaoError`] (an internal one, a bug, as a `RuntimeError`).
pub fn host(e: dao_engine::error::Error) -> PyErr {
    match e {
        dao_engine::error::Error::Internal { .. } => PyRuntimeError::new_err(e.to_string()),
        other => DaoError::new_err(other.to_string()),
    }
}

/// A [`DaoError`] about `source` (a file, a kind of input, or an argument's name).
pub fn input(source: impl std::fmt::Display, message: impl std::fmt::Display) -> PyErr {
    DaoError::new_err(format!("{source}: {message}"))
}

/// A dao-engine error whose source is a command-line flag (`--steps`) renamed as the Python
/// keyword argument it came from (`steps`); other errors as [`host`].
pub fn from_flag(e: dao_engine::error::Error) -> PyErr {
    match e {
        dao_engine::error::Error::Input { source: Some(flag), message } if flag.starts_with("--") => {
            input(flag.trim_start_matches('-').replace('-', "_"), message)
        }
        other => host(other),
    }
}

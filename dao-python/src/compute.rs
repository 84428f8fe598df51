//! Running dao's work with the GIL released.
//!
//! [`detached`] releases the GIL ([`Python::detach`]), so that other Python threads run while
//! dao computes, and turns a panic of the work (a bug) into a Python exception instead of an
//! abort. The engine sizes its storage by the scenario, on the heap, so no large stack is needed.

use pyo3::exceptions::PyRuntimeError;
use pyo3::{PyResult, Python};

/// Runs `work` with the GIL released; its error becomes a Python
/// exception through `error` (normally [`crate::error::host`]).
pub fn detached<R, E>(
    py: Python<'_>,
    error: impl FnOnce(E) -> pyo3::PyErr,
    work: impl FnOnce() -> Result<R, E> + Send,
) -> PyResult<R>
where
    R: Send,
    E: Send,
{
    match py.detach(|| std::panic::catch_unwind(std::panic::AssertUnwindSafe(work))) {
        Ok(Ok(value)) => Ok(value),
        Ok(Err(e)) => Err(error(e)),
        Err(_) => Err(PyRuntimeError::new_err("dao: internal error (a bug): the computation panicked")),
    }
}

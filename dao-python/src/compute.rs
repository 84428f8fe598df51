//! Running dao's work with the GIL released, on a thread with a large stack.
//!
//! The engine's core structs are megabytes in size (see `dao_engine::capacity`), and
//! dao-host runs every command through `dao_engine::stack::on_large_stack`, so the
//! extension does the same: [`detached`] releases the GIL ([`Python::detach`]), so that other
//! Python threads run while dao computes, and runs the work on such a thread.

use pyo3::exceptions::PyRuntimeError;
use pyo3::{PyResult, Python};

use dao_engine::stack::{Failure, on_large_stack};

/// Runs `work` with the GIL released on a large-stack thread; its error becomes a Python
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
    match py.detach(|| on_large_stack(work)) {
        Ok(Ok(value)) => Ok(value),
        Ok(Err(e)) => Err(error(e)),
        Err(Failure::Spawn(e)) => Err(PyRuntimeError::new_err(format!("dao: cannot start a worker thread: {e}"))),
        Err(Failure::Panicked) => Err(PyRuntimeError::new_err("dao: internal error (a bug): the computation panicked")),
    }
}

//! Running dao's work off the interpreter, so that other Python threads run and Ctrl-C stops
//! it.
//!
//! [`detached`] runs the work on a thread of its own and waits for it with the GIL released,
//! taking the GIL back every [`SIGNAL_POLL`] to let the interpreter run its signal handlers
//! ([`Python::check_signals`]). When one raises (a Ctrl-C: `KeyboardInterrupt`), the work's
//! [`Watch`] answers `true` from then on ([`Watch::stopped`]): the engine polls it between the
//! sweep bands of every evaluation and after every mission step, so the work ends within one
//! band's time and the caller gets the handler's exception, typically within a few tens of
//! milliseconds; what was computed is dropped and the process stays usable. A panic of the
//! work (a bug) becomes a `RuntimeError` instead of an abort. Signals are delivered to the main
//! thread only (a rule of CPython): a call from another Python thread cannot be interrupted
//! this way.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Condvar, Mutex, PoisonError};
use std::time::Duration;

use pyo3::exceptions::PyRuntimeError;
use pyo3::{PyErr, PyResult, Python};

use dao_engine::watch::Watch;

/// How often the waiting thread lets the interpreter handle signals.
pub const SIGNAL_POLL: Duration = Duration::from_millis(10);

/// Stack of the thread that runs the work: that of a process's main thread on Linux (the
/// engine keeps its storage on the heap; this is room for the call chain).
const STACK: usize = 8 << 20;

/// The watch of detached work: stopped once the interpreter raised from a signal handler.
#[derive(Default)]
pub struct Interrupt {
    raised: AtomicBool,
}

impl Watch for Interrupt {
    fn stopped(&self) -> bool {
        self.raised.load(Ordering::Relaxed)
    }
}

/// Runs `work` (given the watch the engine should poll) on its own thread with the GIL
/// released; its error becomes a Python exception through `error` (normally
/// [`crate::error::host`]). A signal handler's exception (`KeyboardInterrupt`) raised while
/// it runs stops it and is raised instead of its result.
pub fn detached<R, E>(
    py: Python<'_>,
    error: impl FnOnce(E) -> PyErr,
    work: impl FnOnce(&dyn Watch) -> Result<R, E> + Send,
) -> PyResult<R>
where
    R: Send,
    E: Send,
{
    let watch = Interrupt::default();
    let finished = (Mutex::new(false), Condvar::new());
    let mut raised: Option<PyErr> = None;
    let outcome = std::thread::scope(|scope| {
        let worker = std::thread::Builder::new().name("dao".into()).stack_size(STACK).spawn_scoped(scope, || {
            let out = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| work(&watch)));
            *finished.0.lock().unwrap_or_else(PoisonError::into_inner) = true;
            finished.1.notify_all();
            out
        });
        let worker = worker.map_err(|e| PyRuntimeError::new_err(format!("dao: cannot start its thread: {e}")))?;
        loop {
            let done = py.detach(|| {
                let guard = finished.0.lock().unwrap_or_else(PoisonError::into_inner);
                let (guard, _) = finished
                    .1
                    .wait_timeout_while(guard, SIGNAL_POLL, |done| !*done)
                    .unwrap_or_else(PoisonError::into_inner);
                *guard
            });
            if done {
                break;
            }
            if raised.is_none()
                && let Err(e) = py.check_signals()
            {
                raised = Some(e);
                watch.raised.store(true, Ordering::Relaxed);
            }
        }
        Ok::<_, PyErr>(py.detach(|| worker.join()).unwrap_or_else(Err))
    })?;
    if let Some(e) = raised {
        return Err(e);
    }
    match outcome {
        Ok(Ok(value)) => Ok(value),
        Ok(Err(e)) => Err(error(e)),
        Err(_) => Err(PyRuntimeError::new_err("dao: internal error (a bug): the computation panicked")),
    }
}

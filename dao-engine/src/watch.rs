//! What a long run tells whoever watches it: a plan's iterations, a mission's steps.
//!
//! The engine draws nothing itself. A client that shows progress (dao-host's progress bars on
//! stderr) implements [`Watch`]; one that shows nothing (dao-python, the tests) passes
//! [`Unwatched`]. A watch is shared by the threads of a run, so its methods take `&self`.

/// Receives the progress of one run. Every method has an empty default.
pub trait Watch: Sync {
    /// A run of at most `total` units (iterations, steps) starts; `note` describes it.
    fn begin(&self, total: u64, note: &str) {
        let _ = (total, note);
    }
    /// `done` units are finished; `note` is the run's latest state (for a plan, `J`, the
    /// projected-gradient norm and the evaluations).
    fn reach(&self, done: u64, note: &str) {
        let _ = (done, note);
    }
    /// One more unit is finished (for runs whose workers finish units in any order).
    fn tick(&self) {}
    /// The run is over, finished or failed.
    fn end(&self) {}
}

/// A watch that shows nothing.
#[derive(Debug, Clone, Copy, Default)]
pub struct Unwatched;

impl Watch for Unwatched {}

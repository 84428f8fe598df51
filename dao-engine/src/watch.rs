//! What a long run tells whoever watches it: a plan's iterations, a mission's steps.
//!
//! The engine draws nothing itself. A client that shows progress (dao-host's progress bars on
//! stderr) implements [`Watch`]; one that shows nothing (dao-python, the tests) passes
//! [`Unwatched`]. A watch is shared by the threads of a run, so its methods take `&self`.
//!
//! A watch may also stop a run ([`Watch::stopped`]): dao-python answers `true` once the
//! interpreter has seen a Ctrl-C. The engine asks between sweep bands of every evaluation of a
//! search and after every mission step, so a run stops within one band's work; it then ends in
//! [`crate::error::Error::Stopped`] (a search stops early, the caller drops its result).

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
    /// Whether the run should stop now (polled often, from any of the run's threads; it must be
    /// cheap). Once `true` it should stay `true`.
    fn stopped(&self) -> bool {
        false
    }
}

/// A watch that shows nothing.
#[derive(Debug, Clone, Copy, Default)]
pub struct Unwatched;

impl Watch for Unwatched {}

#[cfg(test)]
pub(crate) mod tests {
    use std::sync::atomic::{AtomicUsize, Ordering};

    use super::*;
    use crate::error::Error;
    use crate::format::scenario::to_postcard;
    use crate::plan::{PlanOptions, plan_with};
    use crate::preset::{MissionOptions, mission};

    /// Asks to stop from its `after`-th poll on, counting the polls.
    pub(crate) struct StopAfter {
        pub(crate) after: usize,
        pub(crate) polls: AtomicUsize,
    }

    impl Watch for StopAfter {
        fn stopped(&self) -> bool {
            self.polls.fetch_add(1, Ordering::Relaxed) >= self.after
        }
    }

    /// A plan whose watch asks to stop part way ends in `Stopped` (on one and two threads); one
    /// whose watch never asks is the unwatched plan, bit for bit.
    #[test]
    fn a_watch_stops_a_plan_and_otherwise_changes_nothing() {
        let bytes = to_postcard(&mission(&MissionOptions { growing: false, grid: 41, steps: 20 }).unwrap()).unwrap();
        for threads in [1, 2] {
            let options = PlanOptions { threads, max_iters: Some(30), ..PlanOptions::default() };
            let stop = StopAfter { after: 3, polls: AtomicUsize::new(0) };
            assert_eq!(plan_with::<f64>(&bytes, "s", &options, &stop).unwrap_err(), Error::Stopped);
            assert!(stop.polls.load(Ordering::Relaxed) > 3);
            let never = StopAfter { after: usize::MAX, polls: AtomicUsize::new(0) };
            let watched = plan_with::<f64>(&bytes, "s", &options, &never).unwrap();
            let unwatched = plan_with::<f64>(&bytes, "s", &options, &Unwatched).unwrap();
            assert_eq!(watched.plan, unwatched.plan);
            assert!(never.polls.load(Ordering::Relaxed) > 0);
        }
    }
}

//! Sharing an evaluation's bands of cells between processes (a host's MPI ranks, say).
//!
//! Both passes of an evaluation ([`crate::engine`]) are left folds of band partials in band
//! order. A [`Split`] names the contiguous bands this process sweeps and runs each fold across
//! the processes in order, so that every process ends with the fold of all the bands: the same
//! additions in the same order as one process, so the same bits for any process count.

use core::fmt;
use core::ops::Range;

/// How the bands of an evaluation are shared between processes, and the ordered fold across
/// them. The diagonal sweep (dao-engine's `parallel`) and the ensemble engine ([`crate::engine`])
/// both fold through it; dao-engine's `ranks` implements it over MPI ranks.
pub trait Split<T> {
    /// The bands, out of `count`, that this process sweeps: a contiguous range, the ranges of
    /// all processes covering `0..count` in process order.
    fn bands(&self, count: usize) -> Range<usize>;

    /// The ordered fold: `state` holds the fold's starting value (all zero) on entry; on return
    /// it holds the fold of every process's bands, the same on every process. `local` adds this
    /// process's bands, in band order, to the running sum of the earlier processes' bands
    /// (`state`'s layout is the caller's: every process passes the same length). `failure` is
    /// this process's own error, if its sweep failed: `local` is not run then, and every
    /// process returns an error naming the first process that failed.
    ///
    /// # Errors
    ///
    /// [`Failed`] when a process failed (its own message when it is this one), or the
    /// transport failed.
    fn fold(
        &mut self,
        state: &mut [T],
        local: &mut dyn FnMut(&mut [T]),
        failure: Option<&dyn fmt::Display>,
    ) -> Result<(), Failed>;
}

/// An ordered fold that could not complete because a process failed.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Failed {
    /// The first process (in process order) that failed.
    pub process: usize,
    /// What failed: this process's own error, or a note that another one failed.
    pub message: String,
}

impl fmt::Display for Failed {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

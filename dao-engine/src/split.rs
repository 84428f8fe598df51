//! The seam through which an evaluation's bands of cells are shared between processes.
//!
//! An evaluation's result is a left fold of band partials in band order (see
//! [`crate::parallel`]). A [`Split`] names the contiguous range of bands this process
//! sweeps and runs the fold across processes: the running sum of the bands before this
//! process's range arrives, this process adds its own bands' partials to it in order, and the
//! fold of all bands is handed back, the same on every process. Since the additions are those
//! of one process, in the same order, the result is the same bits for any number of processes.
//! [`crate::ranks`] (feature `mpi`) implements it over MPI ranks.

use std::ops::Range;

/// How the bands of an evaluation are shared between processes, and the ordered fold across
/// them.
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
    /// [`dao_core::Error`]-free host errors: a process failed (its own message when it is this
    /// one), or the transport failed.
    fn fold(
        &mut self,
        state: &mut [T],
        local: &mut dyn FnMut(&mut [T]),
        failure: Option<&dao_core::Error>,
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

impl std::fmt::Display for Failed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.message)
    }
}

//! Sharing an evaluation's bands of cells between processes (a host's MPI ranks, say).
//!
//! Both passes of an evaluation ([`crate::engine`]) are left folds of band partials in band
//! order. A [`Split`] names the contiguous bands this process sweeps and runs each fold across
//! the processes in order, so that every process ends with the fold of all the bands: the same
//! additions in the same order as one process, so the same bits for any process count.

use core::ops::Range;

use crate::error::Error;

/// How the bands of an evaluation are shared between processes, and the ordered fold across
/// them.
pub trait Split<T> {
    /// The bands, out of `count`, that this process sweeps: a contiguous range, the ranges of
    /// all processes covering `0..count` in process order.
    fn bands(&self, count: usize) -> Range<usize>;

    /// The ordered fold: `state` holds the fold's starting value on entry and the fold of every
    /// process's bands on return, the same on every process. `local` adds this process's bands,
    /// in band order, to the running sum of the earlier processes' bands. `failure` is this
    /// process's own error, if its sweep failed (`local` is not run then).
    ///
    /// # Errors
    ///
    /// A message when some process failed (every process then fails).
    fn fold(
        &mut self,
        state: &mut [T],
        local: &mut dyn FnMut(&mut [T]),
        failure: Option<&Error>,
    ) -> core::result::Result<(), String>;
}

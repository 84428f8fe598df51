//! MPI ranks (feature `mpi`): the scenario dealt from rank 0, agreement steps, and the ordered
//! fold of band partials across ranks as a [`Split`].
//!
//! Every rank runs the same planner iterations on the same scenario, so every rank asks for the
//! same evaluations in the same order; only band partials travel. Rank `r` of `R` sweeps the
//! contiguous bands `r n / R .. (r + 1) n / R` of the `n` bands. The fold is a chain: rank 0
//! starts from zero and adds its bands' partials in band order, sends the running sum to
//! rank 1, which adds its own and sends it on, and the last rank broadcasts the total. Those are
//! the additions of one process in the same order ([`crate::parallel`], and the
//! core's sequential evaluation on a vehicle), so the result is the same bits for any rank
//! count. A message is one status value (0, or `1 +` the first failing rank) then the running
//! sum: for the diagonal engine `1 + 1 + 2 x vehicles x steps` values with the gradient, 2
//! without; for the ensemble engine `1 + mp^2` (the information matrix, `mp` the members
//! padded to the kernel's width) then `1 + 2 x vehicles x steps` (the sensitivities).
//!
//! A rank that fails tells the others through the same messages (the status value), or through
//! [`Ranks::agree`] outside evaluations, so every rank ends with an error naming it; a rank that
//! panics aborts the whole job (`MPI_Abort`) rather than leaving the others waiting.

use std::cell::{Cell, RefCell};
use std::ops::Range;
use std::rc::Rc;

use dao_core::Real;
use mpi::collective::SystemOperation;
use mpi::topology::SimpleCommunicator;
use mpi::traits::{Communicator, CommunicatorCollectives, Destination, Equivalence, Root, Source};

use crate::error::{Error, Result};
use dao_ensemble::split::{Failed, Split};

/// The environment variable that injects a failure, for tests of the failure paths:
/// `RANK` or `RANK:load` fails rank `RANK` while loading, `RANK:eval` at its first evaluation.
pub const FAIL_VARIABLE: &str = "DAO_MPI_FAIL";

/// Where an injected failure ([`FAIL_VARIABLE`]) strikes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    /// While loading the scenario, before any evaluation.
    Load,
    /// In the first evaluation (inside the fold).
    Eval,
}

/// This process's place in the MPI job, and the job's traffic so far.
pub struct Ranks {
    // Dropped last: finalises MPI.
    world: SimpleCommunicator,
    rank: usize,
    size: usize,
    inject: Option<(usize, Stage)>,
    folds: Cell<u64>,
    bytes: Cell<u64>,
    largest: Cell<u64>,
    failure: RefCell<Option<Failed>>,
    _universe: mpi::environment::Universe,
}

impl Ranks {
    /// Initialises MPI (once per process) and reads [`FAIL_VARIABLE`].
    ///
    /// # Errors
    ///
    /// A usage error when MPI cannot be initialised (already initialised in this process) or
    /// [`FAIL_VARIABLE`] is malformed.
    pub fn init() -> Result<Rc<Self>> {
        let universe = mpi::initialize().ok_or_else(|| Error::usage("--mpi: MPI is already initialised"))?;
        let world = universe.world();
        let (rank, size) = (index(world.rank()), index(world.size()).max(1));
        let inject = match std::env::var(FAIL_VARIABLE) {
            Ok(text) => Some(parse_injection(&text)?),
            Err(_) => None,
        };
        Ok(Rc::new(Self {
            world,
            rank,
            size,
            inject,
            folds: Cell::new(0),
            bytes: Cell::new(0),
            largest: Cell::new(0),
            failure: RefCell::new(None),
            _universe: universe,
        }))
    }

    /// This process's rank.
    pub fn rank(&self) -> usize {
        self.rank
    }

    /// The number of ranks.
    pub fn size(&self) -> usize {
        self.size
    }

    /// Whether this is rank 0 (which reads the scenario and writes the outputs).
    pub fn is_root(&self) -> bool {
        self.rank == 0
    }

    /// The bands of `count` that `rank` sweeps: `rank count / R .. (rank + 1) count / R`.
    pub fn bands_of(&self, rank: usize, count: usize) -> Range<usize> {
        let at = |r: usize| r * count / self.size;
        at(rank)..at(rank + 1)
    }

    /// Whether an injected failure ([`FAIL_VARIABLE`]) strikes this rank at `stage`.
    pub fn injected(&self, stage: Stage) -> bool {
        self.inject == Some((self.rank, stage))
    }

    /// Deals each rank its own bytes from rank 0: rank 0 passes `Ok(make)` (or the error that
    /// kept it from making them), where `make(r)` gives rank `r`'s bytes, and the others pass
    /// anything; rank 0 keeps `make(0)`, rank `r` receives `make(r)`. Rank 0 makes and sends
    /// one rank's bytes at a time, so it never holds two ranks' bytes at once.
    ///
    /// # Errors
    ///
    /// Rank 0's own error on rank 0; on the others, an error saying that rank 0 failed.
    pub fn deal(&self, mine: Result<&mut dyn FnMut(usize) -> Vec<u8>>) -> Result<Vec<u8>> {
        let root = self.world.process_at_rank(0);
        let mut ok = u64::from(mine.is_ok() && self.is_root());
        root.broadcast_into(&mut ok);
        if ok == 0 {
            return match (mine, self.is_root()) {
                (Err(e), true) => Err(e),
                _ => Err(self.elsewhere(0, "while reading the scenario")),
            };
        }
        match mine {
            Ok(make) if self.is_root() => {
                for r in 1..self.size {
                    let bytes = make(r);
                    self.world.process_at_rank(rank_of(r)).send(&bytes[..]);
                }
                Ok(make(0))
            }
            _ => Ok(root.receive_vec::<u8>().0),
        }
    }

    /// An agreement step: every rank passes its own outcome of the same stage (`what`, for the
    /// message); if any failed, every rank returns an error (its own, or one naming the first
    /// failing rank).
    ///
    /// # Errors
    ///
    /// As above.
    pub fn agree<R>(&self, mine: Result<R>, what: &str) -> Result<R> {
        let flag: u64 = if mine.is_err() { self.rank as u64 } else { u64::MAX };
        let mut first = u64::MAX;
        self.world.all_reduce_into(&flag, &mut first, SystemOperation::min());
        match mine {
            Err(e) => Err(e),
            Ok(_) if first != u64::MAX => Err(self.elsewhere(index_u64(first), what)),
            Ok(r) => Ok(r),
        }
    }

    /// The error every other rank reports when `rank` failed during `what`.
    fn elsewhere(&self, rank: usize, what: &str) -> Error {
        Error::input(
            format_args!("MPI rank {}", self.rank),
            format_args!("rank {rank} failed {what} (see its message)"),
        )
    }

    /// The failure the last fold reported, if any (taking it clears it).
    pub fn take_failure(&self) -> Option<Failed> {
        self.failure.borrow_mut().take()
    }

    /// Waits until every rank has called this (`MPI_Barrier`).
    pub fn barrier(&self) {
        self.world.barrier();
    }

    /// Ends the whole job at once with exit code `code` (`MPI_Abort`), for a failure the other
    /// ranks cannot learn of.
    pub fn abort(&self, code: i32) -> ! {
        self.world.abort(code)
    }

    /// The traffic so far, summed over all ranks.
    pub fn traffic(&self) -> Traffic {
        Traffic { ranks: self.size, folds: self.folds.get(), bytes: self.bytes.get(), largest: self.largest.get() }
    }

    /// The split of this rank's bands in precision `T`, as [`crate::parallel`] and the
    /// ensemble engine take it.
    pub fn split<T: Real + Equivalence + 'static>(self: &Rc<Self>) -> Box<dyn Split<T>> {
        Box::new(RankSplit { ranks: Rc::clone(self), injected: self.injected(Stage::Eval) })
    }
}

impl Drop for Ranks {
    fn drop(&mut self) {
        // A rank that unwinds out of a run cannot reach the other ranks' next collective: end
        // them all rather than leave them waiting.
        if std::thread::panicking() && self.size > 1 {
            self.world.abort(101);
        }
    }
}

/// The messages of the folds so far, summed over every rank's sends.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Traffic {
    /// Ranks in the job.
    pub ranks: usize,
    /// Folds: one per diagonal evaluation, two per ensemble evaluation with the gradient
    /// (the information matrix, then the sensitivities), one without.
    pub folds: u64,
    /// Bytes sent, over all ranks: `2 (R - 1)` messages per fold (`R - 1` along the chain,
    /// `R - 1` in the broadcast, whatever tree the library uses).
    pub bytes: u64,
    /// Bytes of the largest message.
    pub largest: u64,
}

impl Traffic {
    /// Bytes sent over all ranks by one fold whose messages are `message` bytes.
    pub fn per_fold(ranks: usize, message: u64) -> u64 {
        2 * (ranks.saturating_sub(1) as u64) * message
    }

    /// One line for `evaluations` evaluations: the ranks, the messages and the bytes sent per
    /// evaluation (on average) and in all.
    pub fn line(&self, evaluations: u64) -> String {
        format!(
            "mpi: {} ranks, {} folds, messages of at most {} bytes; {} bytes sent over all ranks, {} per evaluation ({} evaluations)",
            self.ranks,
            self.folds,
            self.largest,
            self.bytes,
            self.bytes.checked_div(evaluations).unwrap_or(0),
            evaluations
        )
    }
}

/// The [`Split`] of one rank: its bands, and the chain-and-broadcast fold.
struct RankSplit {
    ranks: Rc<Ranks>,
    injected: bool,
}

impl<T: Real + Equivalence> Split<T> for RankSplit {
    fn bands(&self, count: usize) -> Range<usize> {
        self.ranks.bands_of(self.ranks.rank, count)
    }

    /// The chain-and-broadcast fold; `failure` is this rank's own error.
    fn fold(
        &mut self,
        state: &mut [T],
        local: &mut dyn FnMut(&mut [T]),
        failure: Option<&dyn std::fmt::Display>,
    ) -> std::result::Result<(), Failed> {
        let ranks = &*self.ranks;
        let (rank, size) = (ranks.rank, ranks.size);
        let world = &ranks.world;
        let injected = std::mem::take(&mut self.injected);
        let mut message = vec![T::ZERO; state.len() + 1];
        if rank > 0 {
            world.process_at_rank(rank_of(rank - 1)).receive_into(&mut message[..]);
        } else {
            message[1..].copy_from_slice(state);
        }
        if message[0] == T::ZERO {
            if failure.is_some() || injected {
                message[0] = T::of_f64((rank + 1) as f64);
            } else {
                local(&mut message[1..]);
            }
        }
        if rank + 1 < size {
            world.process_at_rank(rank_of(rank + 1)).send(&message[..]);
        }
        world.process_at_rank(rank_of(size - 1)).broadcast_into(&mut message[..]);
        let bytes = (message.len() * std::mem::size_of::<T>()) as u64;
        ranks.folds.set(ranks.folds.get() + 1);
        ranks.largest.set(ranks.largest.get().max(bytes));
        ranks.bytes.set(ranks.bytes.get() + Traffic::per_fold(size, bytes));
        if message[0] != T::ZERO {
            let process = index_u64(message[0].as_f64() as u64).saturating_sub(1);
            let text = match (failure, injected && process == rank) {
                (Some(e), _) if process == rank => e.to_string(),
                (_, true) => format!("injected failure in an evaluation ({FAIL_VARIABLE})"),
                _ => format!("rank {process} failed in an evaluation (see its message)"),
            };
            let failed = Failed { process, message: text };
            *ranks.failure.borrow_mut() = Some(failed.clone());
            return Err(failed);
        }
        state.copy_from_slice(&message[1..]);
        Ok(())
    }
}

/// Parses [`FAIL_VARIABLE`]: `RANK`, `RANK:load` or `RANK:eval`.
fn parse_injection(text: &str) -> Result<(usize, Stage)> {
    let bad = || Error::usage(format_args!("{FAIL_VARIABLE}={text}: expected RANK, RANK:load or RANK:eval"));
    let (rank, stage) = text.split_once(':').unwrap_or((text, "load"));
    let rank = rank.trim().parse::<usize>().map_err(|_| bad())?;
    let stage = match stage.trim() {
        "load" => Stage::Load,
        "eval" => Stage::Eval,
        _ => return Err(bad()),
    };
    Ok((rank, stage))
}

/// An MPI rank as an index (ranks are never negative).
fn index(rank: mpi::Rank) -> usize {
    usize::try_from(rank).unwrap_or(0)
}

/// A `u64` rank as an index.
fn index_u64(rank: u64) -> usize {
    usize::try_from(rank).unwrap_or(usize::MAX)
}

/// An index as an MPI rank (below the job's size, so it fits).
fn rank_of(index: usize) -> mpi::Rank {
    mpi::Rank::try_from(index).unwrap_or(mpi::Rank::MAX)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn injections_parse() {
        assert_eq!(parse_injection("2").unwrap(), (2, Stage::Load));
        assert_eq!(parse_injection("1:eval").unwrap(), (1, Stage::Eval));
        assert!(parse_injection("x").is_err());
        assert!(parse_injection("1:later").is_err());
    }

    #[test]
    fn traffic_counts_both_directions() {
        assert_eq!(Traffic::per_fold(1, 4808), 0);
        assert_eq!(Traffic::per_fold(3, 4808), 4 * 4808);
    }
}

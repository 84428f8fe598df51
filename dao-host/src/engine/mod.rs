//! The evaluation engine: the host's capacities for the core's storage, a loaded scenario
//! ([`session`]), threaded and AVX2-dispatched evaluation of bands of cells ([`parallel`]),
//! planning over it ([`plan`]), evaluation and planning over an ensemble factor for fields
//! that move ([`ensemble`]), the large-stack thread commands run on ([`stack`]), and the
//! zeroed allocation that makes the storage cost follow the scenario ([`zeroed`]), and the
//! per-cell data of some cells only, for a process that sweeps only their bands ([`held`]).

pub mod capacity;
pub mod ensemble;
pub mod held;
pub mod parallel;
pub mod plan;
#[cfg(feature = "mpi")]
pub mod ranks;
pub mod session;
pub mod split;
pub mod stack;
pub mod zeroed;

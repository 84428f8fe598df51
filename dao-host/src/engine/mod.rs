//! The evaluation engine: the host's capacities for the core's storage, a loaded scenario
//! ([`session`]), threaded and AVX2-dispatched evaluation of bands of cells ([`parallel`]),
//! planning over it ([`plan`]), and the large-stack thread commands run on ([`stack`]).

pub mod capacity;
pub mod parallel;
pub mod plan;
pub mod session;
pub mod stack;

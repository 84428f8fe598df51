//! Checks of dao-core against independent computations: the bridge to the float64 dense
//! reference ([`adapter`]), the golden fixtures made from it ([`fixtures`]) and those of the
//! ensemble engine ([`ensemble`]), and the adjoint gradient against finite differences
//! ([`gradcheck`]).

pub mod adapter;
pub mod ensemble;
pub mod fixtures;
pub mod gradcheck;

//! Gradient-based minimisation of the DAO cost over the controls, without a heap.
//!
//! The optimisers here know nothing about grids or vehicles: they minimise any
//! [`Objective`] over any [`Vector`] type whose storage is fixed-size. dao-core implements
//! [`Vector`] for [`crate::controls::Controls`] and [`Objective`] for the DAO cost; tests use
//! small arrays.

use crate::Real;
use crate::error::Result;

/// A point (or gradient, or step) of the search space, held in fixed-size storage.
///
/// The used part of the vector is exposed as a sequence of contiguous chunks; two vectors of the
/// same shape always yield chunks of the same lengths in the same order, so element-wise
/// operations zip their chunks.
pub trait Vector {
    /// The scalar type.
    type Scalar: Real;
    /// The empty vector (no used entries), usable in `const` contexts so that optimiser state
    /// can live in a `static`.
    const EMPTY: Self;

    /// The used entries, in chunks.
    fn chunks(&self) -> impl Iterator<Item = &[Self::Scalar]>;
    /// The used entries, in chunks, mutably.
    fn chunks_mut(&mut self) -> impl Iterator<Item = &mut [Self::Scalar]>;
    /// Makes `self` a copy of `other`, shape and values.
    fn copy_from(&mut self, other: &Self);
}

/// A differentiable function to minimise.
pub trait Objective<V: Vector> {
    /// Returns `f(x)` and writes `df/dx` into `grad` (which it reshapes to `x`'s shape).
    fn evaluate(&mut self, x: &V, grad: &mut V) -> Result<V::Scalar>;
}

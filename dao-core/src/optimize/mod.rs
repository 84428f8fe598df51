//! Gradient-based minimisation of the DAO cost over the controls, without a heap.
//!
//! The optimisers here know nothing about grids or vehicles: they minimise any
//! [`Objective`] over any [`Vector`] type whose storage is fixed-size. dao-core implements
//! [`Vector`] for [`crate::controls::Controls`] and [`Objective`] for the DAO cost; tests use
//! small arrays.
//!
//! # Overview
//!
//! [`Optimizer`] holds every vector a run needs (current point and gradient, direction, trial
//! point and gradient, best point, the L-BFGS pairs), so it can live in a `static` and nothing is
//! built on the stack inside the loop. [`Optimizer::minimize`] runs one of three [`Method`]s:
//!
//! - [`Method::Lbfgs`] (the default): limited-memory BFGS with `M` pairs ([`lbfgs`]);
//! - [`Method::ConjugateGradient`]: nonlinear conjugate gradient, Polak-Ribiere+ with restarts
//!   ([`cg`]);
//! - [`Method::SteepestDescent`].
//!
//! All three share one line search ([`line_search`]): the More-Thuente strong-Wolfe search
//! ([`more_thuente`]) and, when box bounds clip the step, a projected Armijo backtracking along
//! the projected path ([`backtracking`]). Box bounds, the active set and the projected gradient
//! are in [`bounds`]. The stopping rules are [`Stopping`]; the caller's time budget and progress
//! display hook in through [`Budget`] and [`Observer`]; the outcome is a [`Report`].
//!
//! Element-wise helpers (dot products, `axpy`, norms) are default methods of [`Vector`] built on
//! [`Vector::chunks`] and [`Vector::chunks_mut`]; every sum runs over the entries in chunk order,
//! so results are bit-for-bit reproducible.

use crate::Real;
use crate::error::Result;
use nalgebra::ComplexField;

pub mod backtracking;
pub mod bounds;
pub mod budget;
pub mod cg;
pub mod lbfgs;
pub mod line_search;
pub mod more_thuente;
pub mod optimizer;
pub mod report;
pub mod settings;

#[cfg(test)]
mod tests;

pub use bounds::Bounds;
pub use budget::{Budget, Observer, Progress, Silent, Unlimited, observe};
pub use optimizer::Optimizer;
pub use report::{ConvergenceReason, Report, Status};
pub use settings::{DECREASE_REL_MIN, DECREASE_WINDOW_MAX, LineSearch, Method, Settings, Stopping};

/// A point (or gradient, or step) of the search space, held in fixed-size storage.
///
/// The used part of the vector is exposed as a sequence of contiguous chunks; two vectors of the
/// same shape always yield chunks of the same lengths in the same order, so element-wise
/// operations zip their chunks.
///
/// Only [`Vector::chunks`], [`Vector::chunks_mut`] and [`Vector::copy_from`] are required; the
/// other methods are element-wise helpers built on them. Binary helpers assume both vectors have
/// the same shape ([`Vector::same_shape`]); entries beyond the shorter one are ignored.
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

    /// Number of used entries.
    fn dim(&self) -> usize {
        self.chunks().map(<[Self::Scalar]>::len).sum()
    }

    /// Whether `self` and `other` have the same chunk lengths in the same order.
    fn same_shape(&self, other: &Self) -> bool {
        let mut a = self.chunks();
        let mut b = other.chunks();
        loop {
            match (a.next(), b.next()) {
                (None, None) => return true,
                (Some(ca), Some(cb)) if ca.len() == cb.len() => {}
                _ => return false,
            }
        }
    }

    /// Whether every used entry is finite.
    fn is_finite(&self) -> bool {
        self.chunks().all(|c| c.iter().all(|v| v.is_finite()))
    }

    /// Sets every used entry to `value`.
    fn fill(&mut self, value: Self::Scalar) {
        for c in self.chunks_mut() {
            c.fill(value);
        }
    }

    /// `self <- a * self`.
    fn scale(&mut self, a: Self::Scalar) {
        for c in self.chunks_mut() {
            for v in c {
                *v *= a;
            }
        }
    }

    /// `self <- self + a * x`.
    fn axpy(&mut self, a: Self::Scalar, x: &Self) {
        for (cs, cx) in self.chunks_mut().zip(x.chunks()) {
            for (s, &xv) in cs.iter_mut().zip(cx) {
                *s += a * xv;
            }
        }
    }

    /// `self <- -x` (shape and values).
    fn negate_from(&mut self, x: &Self) {
        self.copy_from(x);
        for c in self.chunks_mut() {
            for v in c {
                *v = -*v;
            }
        }
    }

    /// `sum_i self_i * other_i`, summed in chunk order.
    fn dot(&self, other: &Self) -> Self::Scalar {
        let mut sum = Self::Scalar::ZERO;
        for (ca, cb) in self.chunks().zip(other.chunks()) {
            for (&a, &b) in ca.iter().zip(cb) {
                sum += a * b;
            }
        }
        sum
    }

    /// Euclidean norm.
    fn norm2(&self) -> Self::Scalar {
        self.dot(self).sqrt()
    }

    /// Largest absolute entry (0 when empty).
    fn norm_inf(&self) -> Self::Scalar {
        let mut m = Self::Scalar::ZERO;
        for c in self.chunks() {
            for v in c {
                let a = v.abs();
                if a > m {
                    m = a;
                }
            }
        }
        m
    }
}

/// The machine epsilon of `T`.
pub(crate) fn epsilon<T: Real>() -> T {
    T::default_epsilon()
}

/// A differentiable function to minimise.
pub trait Objective<V: Vector> {
    /// Returns `f(x)` and writes `df/dx` into `grad` (which it reshapes to `x`'s shape).
    fn evaluate(&mut self, x: &V, grad: &mut V) -> Result<V::Scalar>;

    /// [`Self::evaluate`], for an objective whose evaluation is long enough to be stopped part
    /// way: it may poll `budget` during the evaluation and return [`crate::Error::Interrupted`]
    /// as soon as it answers `true` (`grad` is then unspecified). The line search calls this for
    /// its trial points. The default ignores the budget.
    fn evaluate_within(&mut self, x: &V, grad: &mut V, budget: &mut dyn Budget) -> Result<V::Scalar> {
        let _ = budget;
        self.evaluate(x, grad)
    }
}

//! The L-BFGS memory: the last `m <= M` step and gradient-change pairs and the two-loop
//! recursion.
//!
//! `M` is the capacity (the storage); `m`, set with [`Memory::limit`] at the start of a run, is
//! how many pairs the run keeps. A memory of capacity `M` limited to `m` does exactly the same
//! operations as one of capacity `m`, so the same bits, which lets a host with a large capacity
//! reproduce a vehicle built with a small one. After every accepted step the pair
//! `s = x_new - x`, `y = g_new - g` is stored, overwriting the oldest one when `m` are held, provided it has positive curvature, `s . y > eps y . y` (always
//! so after a strong Wolfe step; not guaranteed after a projected one, which is then skipped).
//! The direction is `d = -H g` with `H` the L-BFGS inverse-Hessian approximation built from the
//! pairs on top of `H0 = gamma I`, `gamma = s . y / y . y` of the newest pair (Nocedal and
//! Wright, *Numerical Optimization*, algorithm 7.4).
//!
//! With box bounds, the recursion runs on the free variables only (a mask from
//! [`crate::optimize::bounds`]): every curvature `s_F . y_F` and `gamma` is recomputed on them,
//! pairs without positive curvature there are skipped, and `d` is 0 on the fixed variables. The
//! approximation stays positive definite, so `d` is a descent direction for the free variables.

use crate::Real;
use crate::optimize::Vector;
use crate::optimize::bounds::{Scalar, apply_mask, axpy_masked, dot_masked};
use nalgebra::ComplexField;

/// The pairs `(s, y)`, their `rho = 1 / s . y`, and the scratch `alpha` of the two-loop
/// recursion: `2 M size_of::<V>() + 2 M size_of::<V::Scalar>() + 3 size_of::<usize>()` bytes.
#[derive(Debug, Clone)]
pub struct Memory<V: Vector, const M: usize> {
    s: [V; M],
    y: [V; M],
    rho: [Scalar<V>; M],
    alpha: [Scalar<V>; M],
    start: usize,
    len: usize,
    /// Pairs kept, `m <= M`.
    limit: usize,
}

impl<V: Vector, const M: usize> Default for Memory<V, M> {
    fn default() -> Self {
        Self::new()
    }
}

impl<V: Vector, const M: usize> Memory<V, M> {
    /// An empty memory. A `const fn`, so it can initialise a `static`.
    pub const fn new() -> Self {
        Self {
            s: [const { V::EMPTY }; M],
            y: [const { V::EMPTY }; M],
            rho: [Scalar::<V>::ZERO; M],
            alpha: [Scalar::<V>::ZERO; M],
            start: 0,
            len: 0,
            limit: M,
        }
    }

    /// Keeps at most `m` pairs from now on (`m` is capped at the capacity `M`) and forgets every
    /// pair held.
    pub fn limit(&mut self, m: usize) {
        self.limit = m.min(M);
        self.clear();
    }

    /// Forgets every pair (the storage stays).
    pub fn clear(&mut self) {
        self.start = 0;
        self.len = 0;
    }

    /// Number of pairs held.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether no pair is held.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Storage index of the `j`-th oldest pair (`j < len`): `(start + j) mod m`, so always below
    /// `m <= M`, the length of every array it indexes (0 when `m = 0`, when no pair is ever
    /// stored). The final `min` changes nothing (the remainder is already below `m <= M`) but
    /// lets the compiler see the bound, which `m`, a run-time value, does not show: without it
    /// the indexing keeps a bounds check, a panic path the firmware's panic-never link refuses.
    fn slot(&self, j: usize) -> usize {
        self.start.saturating_add(j).checked_rem(self.limit).unwrap_or(0).min(M.saturating_sub(1))
    }

    /// Stores the pair `s = x_new - x`, `y = g_new - g` if its curvature is positive; returns
    /// whether it was stored.
    pub fn push(&mut self, x_new: &V, x: &V, g_new: &V, g: &V) -> bool {
        if self.limit == 0 {
            return false;
        }
        let (sy, yy) = curvature(x_new, x, g_new, g);
        if !(sy.is_finite() && yy.is_finite() && sy > super::epsilon::<Scalar<V>>() * yy) {
            return false;
        }
        let i = if self.len < self.limit {
            self.len += 1;
            self.slot(self.len - 1)
        } else {
            let i = self.start;
            self.start = self.slot(1);
            i
        };
        let one = Scalar::<V>::ONE;
        // `i` is below `M` (a slot, or `start`, which only ever holds a slot), but through a
        // field the optimiser cannot see it: `get_mut` keeps a panic out of the image.
        let (Some(s), Some(y), Some(rho)) = (self.s.get_mut(i), self.y.get_mut(i), self.rho.get_mut(i)) else {
            return false;
        };
        s.copy_from(x_new);
        s.axpy(-one, x);
        y.copy_from(g_new);
        y.axpy(-one, g);
        *rho = one / sy;
        true
    }

    /// Writes `d = -H g` (on the free variables of `mask`, 0 elsewhere). Returns whether any
    /// pair took part; if none did, `d` is the (projected) steepest descent `-g`.
    // Every index is a `slot`, a remainder modulo `M`, into arrays of length `M`.
    #[allow(clippy::indexing_slicing)]
    pub fn direction(&mut self, d: &mut V, g: &V, mask: Option<&V>) -> bool {
        let zero = Scalar::<V>::ZERO;
        d.negate_from(g);
        if let Some(m) = mask {
            apply_mask(d, m);
        }
        let mut gamma = None;
        if mask.is_some() {
            // Curvature on the free variables only.
            for j in (0..self.len).rev() {
                let i = self.slot(j);
                let sy = dot_masked(&self.s[i], &self.y[i], mask);
                let yy = dot_masked(&self.y[i], &self.y[i], mask);
                if sy.is_finite() && yy.is_finite() && sy > super::epsilon::<Scalar<V>>() * yy {
                    self.rho[i] = Scalar::<V>::ONE / sy;
                    gamma = gamma.or(Some(sy / yy));
                } else {
                    self.rho[i] = zero;
                }
            }
        } else if self.len > 0 {
            let i = self.slot(self.len - 1);
            let yy = self.y[i].dot(&self.y[i]);
            gamma = Some(Scalar::<V>::ONE / (self.rho[i] * yy));
        }
        let Some(gamma) = gamma else { return false };
        // The fixed entries of d are 0 and stay 0, so plain dot products with d only see the
        // free variables.
        for j in (0..self.len).rev() {
            let i = self.slot(j);
            if self.rho[i] == zero {
                continue;
            }
            let a = self.rho[i] * self.s[i].dot(d);
            self.alpha[i] = a;
            axpy_masked(d, -a, &self.y[i], mask);
        }
        d.scale(gamma);
        for j in 0..self.len {
            let i = self.slot(j);
            if self.rho[i] == zero {
                continue;
            }
            let b = self.rho[i] * self.y[i].dot(d);
            axpy_masked(d, self.alpha[i] - b, &self.s[i], mask);
        }
        true
    }
}

/// `(s . y, y . y)` for `s = x_new - x`, `y = g_new - g`, without storing `s` or `y`.
fn curvature<V: Vector>(x_new: &V, x: &V, g_new: &V, g: &V) -> (Scalar<V>, Scalar<V>) {
    let (mut sy, mut yy) = (Scalar::<V>::ZERO, Scalar::<V>::ZERO);
    let xs = x_new.chunks().zip(x.chunks());
    let gs = g_new.chunks().zip(g.chunks());
    for ((cxn, cx), (cgn, cg)) in xs.zip(gs) {
        for ((&xn, &xv), (&gn, &gv)) in cxn.iter().zip(cx).zip(cgn.iter().zip(cg)) {
            let (s, y) = (xn - xv, gn - gv);
            sy += s * y;
            yy += y * y;
        }
    }
    (sy, yy)
}

//! Nonlinear conjugate gradient, Polak-Ribiere+ with restarts.
//!
//! The direction is `d_new = -g_new + beta d` with
//!
//! ```text
//! beta = max(0, g_new . (g_new - g) / g . g)          (Polak-Ribiere+, Gilbert and Nocedal 1992)
//! ```
//!
//! restarted along the steepest descent `-g` every `restart` iterations (the number of variables
//! by default), when `beta` is truncated to 0, when it is not finite, and whenever the new
//! direction is not a descent direction (`g . d >= 0`). With box bounds every product is taken
//! over the free variables of the new point and `d` is 0 on the fixed ones.
//!
//! The state is three scalars and a counter; the previous direction lives in the optimiser's
//! direction vector, which the update scales in place.

use crate::Real;
use crate::optimize::Vector;
use crate::optimize::bounds::{apply_mask, dot_masked};

/// The scalars conjugate gradient carries from one iteration to the next.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConjugateGradient<T> {
    beta: T,
    gg: T,
    since_restart: usize,
    restart: usize,
    pending: bool,
}

impl<T: Real> ConjugateGradient<T> {
    /// A fresh state that restarts every `restart` iterations (at least 1); the first direction
    /// is the steepest descent.
    pub fn new(restart: usize) -> Self {
        Self { beta: T::ZERO, gg: T::ZERO, since_restart: 0, restart: restart.max(1), pending: true }
    }

    /// Makes the next direction the steepest descent.
    pub fn restart(&mut self) {
        self.pending = true;
    }

    /// Writes the next direction into `d` (which holds the previous one) from the gradient `g`
    /// and the active-set `mask`. Returns whether it is a conjugate direction (`false`: steepest
    /// descent).
    pub fn direction<V: Vector<Scalar = T>>(&mut self, d: &mut V, g: &V, mask: Option<&V>) -> bool {
        let gg = dot_masked(g, g, mask);
        let conjugate = !self.pending && self.since_restart < self.restart && self.beta > T::ZERO;
        if conjugate {
            d.scale(self.beta);
            d.axpy(-T::ONE, g);
            if let Some(m) = mask {
                apply_mask(d, m);
            }
        }
        let descent = conjugate && g.dot(d) < T::ZERO;
        if !descent {
            d.negate_from(g);
            if let Some(m) = mask {
                apply_mask(d, m);
            }
            self.since_restart = 0;
        }
        self.pending = false;
        self.since_restart += 1;
        self.gg = gg;
        descent
    }

    /// After an accepted step from gradient `g` to `g_new`: computes `beta` for the next
    /// direction over the free variables `mask` of the new point.
    pub fn update<V: Vector<Scalar = T>>(&mut self, g_new: &V, g: &V, mask: Option<&V>) {
        let mut num = T::ZERO;
        match mask {
            None => {
                for (cn, co) in g_new.chunks().zip(g.chunks()) {
                    for (&n, &o) in cn.iter().zip(co) {
                        num += n * (n - o);
                    }
                }
            }
            Some(m) => {
                for ((cn, co), cm) in g_new.chunks().zip(g.chunks()).zip(m.chunks()) {
                    for ((&n, &o), &mv) in cn.iter().zip(co).zip(cm) {
                        if mv != T::ZERO {
                            num += n * (n - o);
                        }
                    }
                }
            }
        }
        let beta = num / self.gg;
        self.beta = if beta.is_finite() && beta > T::ZERO { beta } else { T::ZERO };
    }
}

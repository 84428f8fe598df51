//! Box bounds `lower <= x <= upper`, the projection onto the box and the active set.
//!
//! Bounds are two vectors of the start point's shape; an entry may be infinite (`-inf` below,
//! `+inf` above) to leave that side open. The projection `P(x)` clamps every entry into its
//! interval; the optimiser projects the start point and every trial point, so no point outside
//! the box is ever evaluated.
//!
//! A variable is *held fixed* when it sits on a bound and its gradient pushes it outward:
//! `x_i <= lower_i` and `g_i > 0`, or `x_i >= upper_i` and `g_i < 0`. The others are *free*. The
//! *projected gradient* `pg` equals `g` on the free variables and 0 on the fixed ones; its
//! infinity norm `max_i |pg_i|` is the convergence measure (with no bounds it is `max_i |g_i|`).
//! At a KKT point of the box-constrained problem `pg = 0`.
//!
//! While it builds a direction, the optimiser stores the active set as a *mask*: a vector of the
//! same shape holding 1 on free variables and 0 on fixed ones. Directions are built on the free
//! variables only and are 0 on the fixed ones.

use crate::Real;
use crate::error::{Error, Location, Result};
use crate::optimize::Vector;
use nalgebra::ComplexField;

/// Validated box bounds, borrowed from the caller.
#[derive(Debug, Clone, Copy)]
pub struct Bounds<'a, V> {
    lower: &'a V,
    upper: &'a V,
}

/// Whether a variable at `x` with gradient `g` is free (not held on a bound).
#[inline]
fn free<T: Real>(x: T, g: T, lo: T, hi: T) -> bool {
    !((x <= lo && g > T::ZERO) || (x >= hi && g < T::ZERO))
}

/// Clamps `x` into `[lo, hi]` (`lo <= hi` assumed).
#[inline]
fn clamp<T: Real>(x: T, lo: T, hi: T) -> T {
    if x < lo {
        lo
    } else if x > hi {
        hi
    } else {
        x
    }
}

impl<'a, V: Vector> Bounds<'a, V> {
    /// Checks `lower` and `upper` against the start point `x0`: same shape, no NaN, `lower` not
    /// `+inf`, `upper` not `-inf`, and `lower <= upper` entry by entry.
    ///
    /// # Errors
    ///
    /// [`Error::SizeMismatch`] (lengths) or [`Error::Invalid`] (chunk layout) at
    /// `optimizer.lower` / `optimizer.upper`; [`Error::NonFinite`] at `optimizer.lower[i]` /
    /// `optimizer.upper[i]`; [`Error::Invalid`] at `optimizer.upper[i]` if it is below the lower
    /// bound.
    pub fn new(lower: &'a V, upper: &'a V, x0: &V) -> Result<Self> {
        for (v, name) in [(lower, "optimizer.lower"), (upper, "optimizer.upper")] {
            let (expected, got) = (x0.dim(), v.dim());
            if expected != got {
                return Err(Error::SizeMismatch { at: Location::field(name), expected, got });
            }
            if !v.same_shape(x0) {
                return Err(Error::Invalid {
                    at: Location::field(name),
                    rule: "must have the chunk layout of the start point",
                });
            }
        }
        let mut i = 0;
        for (cl, ch) in lower.chunks().zip(upper.chunks()) {
            for (&lo, &hi) in cl.iter().zip(ch) {
                if lo.partial_cmp(&lo).is_none() || (!lo.is_finite() && lo > Scalar::<V>::ZERO) {
                    let at = Location::field("optimizer.lower").at(i);
                    return Err(Error::NonFinite { at, value: lo.as_f64() });
                }
                if hi.partial_cmp(&hi).is_none() || (!hi.is_finite() && hi < Scalar::<V>::ZERO) {
                    let at = Location::field("optimizer.upper").at(i);
                    return Err(Error::NonFinite { at, value: hi.as_f64() });
                }
                if lo > hi {
                    let at = Location::field("optimizer.upper").at(i);
                    return Err(Error::Invalid { at, rule: "must be >= optimizer.lower" });
                }
                i += 1;
            }
        }
        Ok(Self { lower, upper })
    }

    /// The lower bounds.
    pub fn lower(&self) -> &'a V {
        self.lower
    }

    /// The upper bounds.
    pub fn upper(&self) -> &'a V {
        self.upper
    }

    /// `x <- P(x)`, the projection onto the box.
    pub fn project(&self, x: &mut V) {
        for ((cx, cl), ch) in x.chunks_mut().zip(self.lower.chunks()).zip(self.upper.chunks()) {
            for ((v, &lo), &hi) in cx.iter_mut().zip(cl).zip(ch) {
                *v = clamp(*v, lo, hi);
            }
        }
    }

    /// Writes the active-set mask of `(x, g)` into `mask` (1 free, 0 fixed; `mask` takes `x`'s
    /// shape) and returns the infinity norm of the projected gradient.
    pub fn mask(&self, mask: &mut V, x: &V, g: &V) -> Scalar<V> {
        mask.copy_from(x);
        let mut norm = Scalar::<V>::ZERO;
        let chunks = mask.chunks_mut().zip(x.chunks()).zip(g.chunks());
        for (((cm, cx), cg), (cl, ch)) in chunks.zip(self.lower.chunks().zip(self.upper.chunks())) {
            for (((m, &xv), &gv), (&lo, &hi)) in cm.iter_mut().zip(cx).zip(cg).zip(cl.iter().zip(ch)) {
                if free(xv, gv, lo, hi) {
                    *m = Scalar::<V>::ONE;
                    let a = gv.abs();
                    if a > norm {
                        norm = a;
                    }
                } else {
                    *m = Scalar::<V>::ZERO;
                }
            }
        }
        norm
    }

    /// The largest `a >= 0` such that `x + a d` stays in the box (infinite if no entry of `d`
    /// leads to a finite bound): the first breakpoint of the projected path.
    pub fn max_step(&self, x: &V, d: &V) -> Scalar<V> {
        let zero = Scalar::<V>::ZERO;
        let mut step = Scalar::<V>::ONE / zero;
        for ((cx, cd), (cl, ch)) in x.chunks().zip(d.chunks()).zip(self.lower.chunks().zip(self.upper.chunks())) {
            for ((&xv, &dv), (&lo, &hi)) in cx.iter().zip(cd).zip(cl.iter().zip(ch)) {
                let room = if dv > zero {
                    (hi - xv) / dv
                } else if dv < zero {
                    (lo - xv) / dv
                } else {
                    continue;
                };
                let room = if room > zero { room } else { zero };
                if room < step {
                    step = room;
                }
            }
        }
        step
    }
}

/// The scalar type of vector `V`.
pub type Scalar<V> = <V as Vector>::Scalar;

/// `d <- 0` wherever `mask` is 0.
pub fn apply_mask<V: Vector>(d: &mut V, mask: &V) {
    for (cd, cm) in d.chunks_mut().zip(mask.chunks()) {
        for (v, &m) in cd.iter_mut().zip(cm) {
            if m == Scalar::<V>::ZERO {
                *v = Scalar::<V>::ZERO;
            }
        }
    }
}

/// `sum_i a_i b_i` over the free entries of `mask` (all entries when `mask` is `None`).
pub fn dot_masked<V: Vector>(a: &V, b: &V, mask: Option<&V>) -> Scalar<V> {
    let Some(mask) = mask else { return a.dot(b) };
    let mut sum = Scalar::<V>::ZERO;
    for ((ca, cb), cm) in a.chunks().zip(b.chunks()).zip(mask.chunks()) {
        for ((&av, &bv), &m) in ca.iter().zip(cb).zip(cm) {
            if m != Scalar::<V>::ZERO {
                sum += av * bv;
            }
        }
    }
    sum
}

/// `y <- y + a x` on the free entries of `mask` (all entries when `mask` is `None`).
pub fn axpy_masked<V: Vector>(y: &mut V, a: Scalar<V>, x: &V, mask: Option<&V>) {
    let Some(mask) = mask else { return y.axpy(a, x) };
    for ((cy, cx), cm) in y.chunks_mut().zip(x.chunks()).zip(mask.chunks()) {
        for ((yv, &xv), &m) in cy.iter_mut().zip(cx).zip(cm) {
            if m != Scalar::<V>::ZERO {
                *yv += a * xv;
            }
        }
    }
}

/// `sum_i g_i (a_i - b_i)`: the first-order change of `f` from `b` to `a`.
pub fn dot_difference<V: Vector>(g: &V, a: &V, b: &V) -> Scalar<V> {
    let mut sum = Scalar::<V>::ZERO;
    for ((cg, ca), cb) in g.chunks().zip(a.chunks()).zip(b.chunks()) {
        for ((&gv, &av), &bv) in cg.iter().zip(ca).zip(cb) {
            sum += gv * (av - bv);
        }
    }
    sum
}

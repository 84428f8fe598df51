//! Projected Armijo backtracking, the line search used when box bounds clip the step.
//!
//! Along the projected path `x(a) = P(x + a d)` the function `a -> f(x(a))` has kinks at every
//! step where an entry reaches its bound, so the curvature condition of the strong Wolfe
//! conditions is not meaningful there. The search then asks only for the sufficient decrease of
//! Bertsekas' projected Armijo rule,
//!
//! ```text
//! f(x(a)) <= f(x) + c1 g . (x(a) - x),
//! ```
//!
//! starting from the method's first step and shrinking it by the minimiser of the quadratic
//! through `f(x)`, the slope `g . (x(a) - x) / a` and `f(x(a))`, safeguarded into `[a/10, a/2]`
//! (halving when `f(x(a))` is not finite).

use crate::Real;

/// Minimum and maximum shrink factors of one backtracking step.
const SHRINK_MIN: f64 = 0.1;
const SHRINK_MAX: f64 = 0.5;

/// The projected Armijo rule from value `f0` with constant `c1`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Backtracking<T> {
    f0: T,
    c1: T,
}

impl<T: Real> Backtracking<T> {
    /// The rule for a search from a point with value `f0`.
    pub fn new(f0: T, c1: T) -> Self {
        Self { f0, c1 }
    }

    /// Whether value `f` at a trial point whose first-order change is `change = g . (x(a) - x)`
    /// gives sufficient decrease.
    pub fn accepts(&self, f: T, change: T) -> bool {
        f <= self.f0 + self.c1 * change
    }

    /// The next, smaller step after step `stp` was rejected with value `f` and first-order
    /// change `change < 0`.
    pub fn shrink(&self, stp: T, f: T, change: T) -> T {
        let (lo, hi) = (T::of_f64(SHRINK_MIN) * stp, T::of_f64(SHRINK_MAX) * stp);
        if !f.is_finite() {
            return hi;
        }
        // Minimiser of q(a) = f0 + change * a / stp + c a^2 through q(stp) = f.
        let curvature = f - self.f0 - change;
        let a = -change * stp / (curvature + curvature);
        if a.is_finite() { a.max(lo).min(hi) } else { hi }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shrink_interpolates_and_is_safeguarded() {
        let b = Backtracking::new(0.0_f64, 1e-4);
        // f(a) = a^2 - a along a unit path: slope -1 at 0, minimiser 0.5; a trial at 4 gives 12.
        let s = b.shrink(4.0, 12.0, -4.0);
        assert!((s - 0.5).abs() < 1e-12, "{s}");
        assert!(!b.accepts(12.0, -4.0));
        assert!(b.accepts(-0.25, -0.5));
        assert_eq!(b.shrink(1.0, f64::NAN, -1.0), 0.5);
        assert_eq!(b.shrink(1.0, 1e-300, -1e-300), 0.25);
        assert_eq!(b.shrink(1.0, 1e6, -1.0), 0.1);
    }
}

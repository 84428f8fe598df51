//! The More-Thuente line search for the strong Wolfe conditions, as a scalar state machine.
//!
//! This is the algorithm of J. J. More and D. J. Thuente, "Line search algorithms with
//! guaranteed sufficient decrease", ACM TOMS 20 (1994), following MINPACK-2's `dcsrch` and
//! `dcstep`: safeguarded cubic and quadratic interpolation inside an interval of uncertainty
//! that is extrapolated (factors 1.1 to 4) until it brackets a step meeting
//!
//! ```text
//! phi(a) <= phi(0) + c1 a phi'(0)        (sufficient decrease, ftol = c1)
//! |phi'(a)| <= c2 |phi'(0)|              (curvature, gtol = c2)
//! ```
//!
//! for `phi(a) = f(x + a d)`. It works by reverse communication: [`MoreThuente::start`] takes
//! `phi(0)`, `phi'(0)` and a first step; the caller evaluates `phi` and `phi'` at the step and
//! passes them to [`MoreThuente::next`], which answers with the next step to evaluate, with
//! [`Next::Converged`], or with [`Next::Stalled`] when rounding, the interval width (`xtol`) or
//! the step limits prevent progress (the caller then decides from the sufficient-decrease
//! condition whether to accept the last step).
//!
//! Addition to MINPACK-2: a trial where `phi` or `phi'` is not finite is passed to
//! [`MoreThuente::retreat`], which halves the step towards the best step so far and caps all
//! later steps there.

use crate::Real;

/// What to do after a trial.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Next<T> {
    /// Evaluate `phi` and `phi'` at this step and call [`MoreThuente::next`] again.
    Evaluate(T),
    /// The last step meets the strong Wolfe conditions.
    Converged,
    /// No further progress is possible; the last step may or may not meet sufficient decrease.
    Stalled,
}

/// The constants of one search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Params<T> {
    /// Sufficient-decrease constant `c1`.
    pub ftol: T,
    /// Curvature constant `c2`.
    pub gtol: T,
    /// Relative width of the interval of uncertainty below which the search stalls.
    pub xtol: T,
    /// Smallest step.
    pub stpmin: T,
    /// Largest step.
    pub stpmax: T,
}

/// The state of one More-Thuente search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MoreThuente<T> {
    p: Params<T>,
    brackt: bool,
    stage: u8,
    finit: T,
    ginit: T,
    gtest: T,
    width: T,
    width1: T,
    stx: T,
    fx: T,
    gx: T,
    sty: T,
    fy: T,
    gy: T,
    stmin: T,
    stmax: T,
}

const XTRAPL: f64 = 1.1;
const XTRAPU: f64 = 4.0;

impl<T: Real> MoreThuente<T> {
    /// Starts a search from `phi(0) = f0`, `phi'(0) = g0 < 0` with first step `stp`; returns the
    /// state and the first step to evaluate (`stp` clamped into `[stpmin, stpmax]`).
    pub fn start(stp: T, f0: T, g0: T, p: Params<T>) -> (Self, T) {
        let stp = stp.max(p.stpmin).min(p.stpmax);
        let width = p.stpmax - p.stpmin;
        let s = Self {
            p,
            brackt: false,
            stage: 1,
            finit: f0,
            ginit: g0,
            gtest: p.ftol * g0,
            width,
            width1: width + width,
            stx: T::ZERO,
            fx: f0,
            gx: g0,
            sty: T::ZERO,
            fy: f0,
            gy: g0,
            stmin: T::ZERO,
            stmax: stp + T::of_f64(XTRAPU) * stp,
        };
        (s, stp)
    }

    /// Whether `phi(stp) = f` meets the sufficient-decrease condition.
    pub fn sufficient_decrease(&self, stp: T, f: T) -> bool {
        f <= self.finit + stp * self.gtest
    }

    /// Takes `phi(stp) = f` and `phi'(stp) = g` (both finite) and says what to do next.
    pub fn next(&mut self, stp: T, f: T, g: T) -> Next<T> {
        let ftest = self.finit + stp * self.gtest;
        if self.stage == 1 && f <= ftest && g >= T::ZERO {
            self.stage = 2;
        }
        // Warnings: no further progress is possible.
        if self.brackt && (stp <= self.stmin || stp >= self.stmax) {
            return Next::Stalled;
        }
        if self.brackt && self.stmax - self.stmin <= self.p.xtol * self.stmax {
            return Next::Stalled;
        }
        if stp == self.p.stpmax && f <= ftest && g <= self.gtest {
            return Next::Stalled;
        }
        if stp == self.p.stpmin && (f > ftest || g >= self.gtest) {
            return Next::Stalled;
        }
        // Convergence: the strong Wolfe conditions.
        if f <= ftest && g.abs() <= self.p.gtol * (-self.ginit) {
            return Next::Converged;
        }
        let mut stp = stp;
        if self.stage == 1 && f <= self.fx && f > ftest {
            // The modified function psi(a) = phi(a) - phi(0) - a gtest, while psi(a) > 0 is
            // possible and phi has not been seen to increase.
            let gt = self.gtest;
            let mut fxm = self.fx - self.stx * gt;
            let mut fym = self.fy - self.sty * gt;
            let mut gxm = self.gx - gt;
            let mut gym = self.gy - gt;
            let fm = f - stp * gt;
            let gm = g - gt;
            self.step(&mut fxm, &mut gxm, &mut fym, &mut gym, &mut stp, fm, gm);
            self.fx = fxm + self.stx * gt;
            self.fy = fym + self.sty * gt;
            self.gx = gxm + gt;
            self.gy = gym + gt;
        } else {
            let (mut fx, mut gx, mut fy, mut gy) = (self.fx, self.gx, self.fy, self.gy);
            self.step(&mut fx, &mut gx, &mut fy, &mut gy, &mut stp, f, g);
            (self.fx, self.gx, self.fy, self.gy) = (fx, gx, fy, gy);
        }
        if self.brackt {
            // Bisect if the interval did not shrink enough.
            if (self.sty - self.stx).abs() >= T::of_f64(0.66) * self.width1 {
                stp = self.stx + T::of_f64(0.5) * (self.sty - self.stx);
            }
            self.width1 = self.width;
            self.width = (self.sty - self.stx).abs();
            self.stmin = self.stx.min(self.sty);
            self.stmax = self.stx.max(self.sty);
        } else {
            self.stmin = stp + T::of_f64(XTRAPL) * (stp - self.stx);
            self.stmax = stp + T::of_f64(XTRAPU) * (stp - self.stx);
        }
        stp = stp.max(self.p.stpmin).min(self.p.stpmax);
        if self.brackt
            && (stp <= self.stmin || stp >= self.stmax || self.stmax - self.stmin <= self.p.xtol * self.stmax)
        {
            stp = self.stx;
        }
        Next::Evaluate(stp)
    }

    /// After a trial at `stp` gave a non-finite `phi` or `phi'`: restarts the search from 0
    /// with the step halfway between the best step so far and `stp`, which also becomes the
    /// largest step allowed from now on. Returns that step, or `None` if it is not between the
    /// best step and `stp` (no room left).
    pub fn retreat(&mut self, stp: T) -> Option<T> {
        let new = self.stx + T::of_f64(0.5) * (stp - self.stx);
        if !(new > self.stx && new < stp && new >= self.p.stpmin) {
            return None;
        }
        let p = Params { stpmax: new, ..self.p };
        let (restarted, new) = Self::start(new, self.finit, self.ginit, p);
        *self = restarted;
        Some(new)
    }

    /// MINPACK-2's `dcstep`: updates the interval `[stx, sty]` with the trial `(stp, fp, dp)`
    /// and computes the next trial step into `stp`.
    #[allow(clippy::too_many_arguments)]
    fn step(&mut self, fx: &mut T, dx: &mut T, fy: &mut T, dy: &mut T, stp: &mut T, fp: T, dp: T) {
        let (zero, two, three) = (T::ZERO, T::of_f64(2.0), T::of_f64(3.0));
        let (stx, sty, st) = (self.stx, self.sty, *stp);
        let (stpmin, stpmax) = (self.stmin, self.stmax);
        let sgnd = if *dx > zero {
            dp
        } else if *dx < zero {
            -dp
        } else {
            zero
        };
        let root = |theta: T, s: T, a: T, b: T| -> T {
            let v = (theta / s) * (theta / s) - (a / s) * (b / s);
            s * v.max(zero).sqrt()
        };
        let stpf;
        if fp > *fx {
            // Case 1: higher value; the minimum is bracketed.
            let theta = three * (*fx - fp) / (st - stx) + *dx + dp;
            let s = theta.abs().max(dx.abs()).max(dp.abs());
            let mut gamma = root(theta, s, *dx, dp);
            if st < stx {
                gamma = -gamma;
            }
            let p = (gamma - *dx) + theta;
            let q = ((gamma - *dx) + gamma) + dp;
            let r = p / q;
            let stpc = stx + r * (st - stx);
            let stpq = stx + ((*dx / ((*fx - fp) / (st - stx) + *dx)) / two) * (st - stx);
            stpf = if (stpc - stx).abs() < (stpq - stx).abs() { stpc } else { stpc + (stpq - stpc) / two };
            self.brackt = true;
        } else if sgnd < zero {
            // Case 2: lower value, derivatives of opposite sign; bracketed.
            let theta = three * (*fx - fp) / (st - stx) + *dx + dp;
            let s = theta.abs().max(dx.abs()).max(dp.abs());
            let mut gamma = root(theta, s, *dx, dp);
            if st > stx {
                gamma = -gamma;
            }
            let p = (gamma - dp) + theta;
            let q = ((gamma - dp) + gamma) + *dx;
            let r = p / q;
            let stpc = st + r * (stx - st);
            let stpq = st + (dp / (dp - *dx)) * (stx - st);
            stpf = if (stpc - st).abs() > (stpq - st).abs() { stpc } else { stpq };
            self.brackt = true;
        } else if dp.abs() < dx.abs() {
            // Case 3: lower value, same-sign derivative decreasing in magnitude.
            let theta = three * (*fx - fp) / (st - stx) + *dx + dp;
            let s = theta.abs().max(dx.abs()).max(dp.abs());
            let mut gamma = root(theta, s, *dx, dp);
            if st > stx {
                gamma = -gamma;
            }
            let p = (gamma - dp) + theta;
            let q = (gamma + (*dx - dp)) + gamma;
            let r = p / q;
            let stpc = if r < zero && gamma != zero {
                st + r * (stx - st)
            } else if st > stx {
                stpmax
            } else {
                stpmin
            };
            let stpq = st + (dp / (dp - *dx)) * (stx - st);
            if self.brackt {
                let mut f = if (stpc - st).abs() < (stpq - st).abs() { stpc } else { stpq };
                let limit = st + T::of_f64(0.66) * (sty - st);
                f = if st > stx { limit.min(f) } else { limit.max(f) };
                stpf = f;
            } else {
                let f = if (stpc - st).abs() > (stpq - st).abs() { stpc } else { stpq };
                stpf = f.min(stpmax).max(stpmin);
            }
        } else {
            // Case 4: lower value, same-sign derivative not decreasing in magnitude.
            stpf = if self.brackt {
                let theta = three * (fp - *fy) / (sty - st) + *dy + dp;
                let s = theta.abs().max(dy.abs()).max(dp.abs());
                let mut gamma = root(theta, s, *dy, dp);
                if st > sty {
                    gamma = -gamma;
                }
                let p = (gamma - dp) + theta;
                let q = ((gamma - dp) + gamma) + *dy;
                let r = p / q;
                st + r * (sty - st)
            } else if st > stx {
                stpmax
            } else {
                stpmin
            };
        }
        // Update the interval of uncertainty.
        if fp > *fx {
            self.sty = st;
            *fy = fp;
            *dy = dp;
        } else {
            if sgnd < zero {
                self.sty = stx;
                *fy = *fx;
                *dy = *dx;
            }
            self.stx = st;
            *fx = fp;
            *dx = dp;
        }
        *stp = stpf;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Runs a search on a scalar function, returning (step, evaluations, converged).
    fn run(phi: impl Fn(f64) -> (f64, f64), stp: f64, ftol: f64, gtol: f64) -> (f64, usize, bool) {
        let (f0, g0) = phi(0.0);
        let p = Params { ftol, gtol, xtol: 1e-12, stpmin: 0.0, stpmax: 1e10 };
        let (mut mt, mut stp) = MoreThuente::start(stp, f0, g0, p);
        for n in 1..=40 {
            let (f, g) = phi(stp);
            match mt.next(stp, f, g) {
                Next::Evaluate(s) => stp = s,
                Next::Converged => return (stp, n, true),
                Next::Stalled => return (stp, n, false),
            }
        }
        (stp, 40, false)
    }

    fn strong_wolfe(phi: impl Fn(f64) -> (f64, f64), a: f64, ftol: f64, gtol: f64) -> bool {
        let (f0, g0) = phi(0.0);
        let (f, g) = phi(a);
        f <= f0 + ftol * a * g0 && g.abs() <= gtol * g0.abs()
    }

    #[test]
    fn more_thuente_table_functions_meet_strong_wolfe() {
        // Functions 1 and 2 of More & Thuente (1994), from four starting steps each.
        let f1 = |a: f64| {
            let b = 2.0;
            (-a / (a * a + b), (a * a - b) / ((a * a + b) * (a * a + b)))
        };
        let f2 = |a: f64| {
            let b = 0.004;
            ((a + b).powi(5) - 2.0 * (a + b).powi(4), (a + b).powi(3) * (5.0 * a + 5.0 * b - 8.0))
        };
        for (phi, ftol, gtol) in [(&f1 as &dyn Fn(f64) -> (f64, f64), 1e-3, 0.1), (&f2, 0.1, 0.1)] {
            for a0 in [1e-3, 1e-1, 1e1, 1e3] {
                let (a, n, ok) = run(phi, a0, ftol, gtol);
                assert!(ok, "a0 = {a0}: stalled at {a} after {n}");
                assert!(strong_wolfe(phi, a, ftol, gtol), "a0 = {a0}: a = {a}");
                assert!(n <= 12, "a0 = {a0}: {n} evaluations");
            }
        }
        // The paper's reference for function 1: from 1e-3 the search ends near 1.4.
        let (a, _, _) = run(f1, 1e-3, 1e-3, 0.1);
        assert!((a - 1.4).abs() < 0.1, "{a}");
    }

    #[test]
    fn quadratic_is_solved_by_one_interpolation() {
        // phi(a) = (a - 3)^2: the cubic through two points is exact.
        let phi = |a: f64| ((a - 3.0) * (a - 3.0), 2.0 * (a - 3.0));
        let (a, n, ok) = run(phi, 1.0, 1e-4, 1e-3);
        assert!(ok);
        assert!((a - 3.0).abs() < 1e-9 && n <= 3, "{a} after {n}");
    }

    #[test]
    fn retreat_halves_towards_the_best_step_and_caps() {
        let p = Params { ftol: 1e-4, gtol: 0.9, xtol: 1e-12, stpmin: 0.0, stpmax: 100.0 };
        let (mut mt, stp) = MoreThuente::start(8.0_f64, 0.0, -1.0, p);
        assert_eq!(mt.retreat(stp), Some(4.0));
        assert_eq!(mt.p.stpmax, 4.0);
        assert!(mt.sufficient_decrease(1.0, -0.5));
        assert!(!mt.sufficient_decrease(1.0, 0.0));
    }
}

//! The one line search every method shares: it places and evaluates the trial points.
//!
//! From the current point `x` with gradient `g`, along a descent direction `d` (0 on the fixed
//! variables), the trial points are `x(a) = P(x + a d)`, projected onto the box when there are
//! bounds, so no point outside the box is ever evaluated. Two acceptance rules:
//!
//! - **strong Wolfe, More-Thuente** ([`crate::optimize::more_thuente`]) when there are no bounds,
//!   or when the first step stays short of the first breakpoint `a_b` of the projected path (the
//!   largest step for which `x + a d` is inside the box): then `f(x(a))` is smooth on `[0, a_b]`
//!   and the search runs there with `a <= a_b`, with `c1` (default `1e-4`) and `c2` (default 0.9
//!   for L-BFGS and steepest descent, 0.05 for conjugate gradient), `xtol = eps`;
//! - **projected Armijo backtracking** ([`crate::optimize::backtracking`]) when the first step
//!   already crosses a breakpoint, where the curvature condition is not meaningful.
//!
//! Before every evaluation the search checks the evaluation limit and polls the budget, and it
//! lends the budget to the evaluation itself ([`Objective::evaluate_within`]), which may stop
//! part way (a trial stopped so is discarded and the search ends as the budget says); every
//! evaluation that improves on the best value so far is copied into the best point. A trial whose
//! value or gradient is not finite shrinks the step (halving towards the best step) instead of
//! failing. If More-Thuente stalls (rounding, interval width, step limit) or runs out of its
//! evaluations, the last finite trial is still accepted when it meets sufficient decrease.

use crate::Real;
use crate::error::{Error, Location, Result};
use crate::optimize::backtracking::Backtracking;
use crate::optimize::bounds::{Bounds, Scalar, dot_difference};
use crate::optimize::more_thuente::{MoreThuente, Next, Params};
use crate::optimize::{Budget, Objective, Vector};
use nalgebra::{ComplexField, RealField};

/// How a line search ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Outcome<T> {
    /// The trial point and gradient hold an acceptable step.
    Accepted {
        /// The step length `a`.
        step: T,
        /// `f` at the trial point.
        value: T,
    },
    /// No acceptable step was found.
    Failed,
    /// The caller's budget ran out.
    Budget,
    /// The evaluation limit was reached.
    EvaluationLimit,
}

/// The evaluations spent and allowed, and the caller's budget.
pub(crate) struct Spend<'b, B: ?Sized> {
    /// The caller's budget.
    pub budget: &'b mut B,
    /// Evaluations done.
    pub evaluations: usize,
    /// Evaluations allowed.
    pub max_evaluations: usize,
}

impl<B: Budget + ?Sized> Spend<'_, B> {
    /// `Some(reason)` if no further evaluation may be done.
    pub fn stop<T>(&mut self) -> Option<Outcome<T>> {
        if self.evaluations >= self.max_evaluations {
            Some(Outcome::EvaluationLimit)
        } else if self.budget.exhausted() {
            Some(Outcome::Budget)
        } else {
            None
        }
    }
}

/// A borrowed budget as a sized value, so that any budget (even an unsized one) can be lent as
/// `&mut dyn Budget` to [`Objective::evaluate_within`].
struct Polled<'b, B: ?Sized>(&'b mut B);

impl<B: Budget + ?Sized> Budget for Polled<'_, B> {
    fn exhausted(&mut self) -> bool {
        self.0.exhausted()
    }
}

/// The line-search constants of one run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Constants<T> {
    /// Sufficient-decrease constant.
    pub c1: T,
    /// Curvature constant.
    pub c2: T,
    /// Most evaluations per search.
    pub max_evaluations: usize,
    /// Largest step.
    pub step_max: T,
}

/// The vectors a line search reads and writes, borrowed from the optimiser.
pub(crate) struct Line<'a, V: Vector> {
    /// The current point.
    pub x: &'a V,
    /// The gradient at `x`.
    pub g: &'a V,
    /// The search direction.
    pub d: &'a V,
    /// The trial point.
    pub xt: &'a mut V,
    /// The gradient at the trial point.
    pub gt: &'a mut V,
    /// The best point evaluated so far.
    pub best: &'a mut V,
    /// The value at `best`.
    pub best_value: &'a mut Scalar<V>,
}

/// Evaluates `objective` at `x` into `grad`, checking that the gradient has `x`'s shape.
pub(crate) fn evaluate<V: Vector, O: Objective<V> + ?Sized>(
    objective: &mut O,
    x: &V,
    grad: &mut V,
) -> Result<Scalar<V>> {
    let f = objective.evaluate(x, grad)?;
    if grad.same_shape(x) {
        Ok(f)
    } else {
        let (expected, got) = (x.dim(), grad.dim());
        Err(Error::SizeMismatch { at: Location::field("optimizer.gradient"), expected, got })
    }
}

impl<V: Vector> Line<'_, V> {
    /// `xt <- P(x + step d)`.
    fn place(&mut self, step: Scalar<V>, bounds: Option<&Bounds<'_, V>>) {
        self.xt.copy_from(self.x);
        self.xt.axpy(step, self.d);
        if let Some(b) = bounds {
            b.project(self.xt);
        }
    }

    /// Evaluates at `xt` into `gt`, keeping the best point; the objective may poll the budget
    /// inside the evaluation, and `None` means it stopped there ([`Error::Interrupted`]): the
    /// trial is then discarded and the best point is untouched.
    fn evaluate<O: Objective<V> + ?Sized, B: Budget + ?Sized>(
        &mut self,
        objective: &mut O,
        spend: &mut Spend<'_, B>,
    ) -> Result<Option<Scalar<V>>> {
        spend.evaluations = spend.evaluations.saturating_add(1);
        let f = match objective.evaluate_within(self.xt, self.gt, &mut Polled(&mut *spend.budget)) {
            Err(Error::Interrupted { .. }) => return Ok(None),
            other => other?,
        };
        if !self.gt.same_shape(self.xt) {
            let (expected, got) = (self.xt.dim(), self.gt.dim());
            return Err(Error::SizeMismatch { at: Location::field("optimizer.gradient"), expected, got });
        }
        if f.is_finite() && f < *self.best_value {
            self.best.copy_from(self.xt);
            *self.best_value = f;
        }
        Ok(Some(f))
    }

    /// Searches from `f0 = f(x)`, `dphi0 = g . d < 0`, starting with step `step0`.
    pub fn search<O: Objective<V> + ?Sized, B: Budget + ?Sized>(
        &mut self,
        objective: &mut O,
        bounds: Option<&Bounds<'_, V>>,
        (f0, dphi0, step0): (Scalar<V>, Scalar<V>, Scalar<V>),
        c: &Constants<Scalar<V>>,
        spend: &mut Spend<'_, B>,
    ) -> Result<Outcome<Scalar<V>>> {
        let step0 = step0.min(c.step_max);
        let breakpoint = bounds.map(|b| b.max_step(self.x, self.d));
        match breakpoint {
            Some(limit) if step0 > limit => self.backtrack(objective, bounds, f0, step0, c, spend),
            _ => {
                let stpmax = breakpoint.map_or(c.step_max, |limit| limit.min(c.step_max));
                self.wolfe(objective, bounds, (f0, dphi0, step0), stpmax, c, spend)
            }
        }
    }

    /// More-Thuente on `[0, stpmax]`.
    fn wolfe<O: Objective<V> + ?Sized, B: Budget + ?Sized>(
        &mut self,
        objective: &mut O,
        bounds: Option<&Bounds<'_, V>>,
        (f0, dphi0, step0): (Scalar<V>, Scalar<V>, Scalar<V>),
        stpmax: Scalar<V>,
        c: &Constants<Scalar<V>>,
        spend: &mut Spend<'_, B>,
    ) -> Result<Outcome<Scalar<V>>> {
        let zero = Scalar::<V>::ZERO;
        let xtol = super::epsilon::<Scalar<V>>();
        let p = Params { ftol: c.c1, gtol: c.c2, xtol, stpmin: zero, stpmax };
        let (mut mt, mut stp) = MoreThuente::start(step0, f0, dphi0, p);
        let mut last = None;
        for _ in 0..c.max_evaluations {
            if let Some(stop) = spend.stop() {
                return Ok(stop);
            }
            self.place(stp, bounds);
            let Some(f) = self.evaluate(objective, spend)? else {
                return Ok(Outcome::Budget);
            };
            let dphi = self.gt.dot(self.d);
            if !(f.is_finite() && dphi.is_finite()) {
                last = None;
                match mt.retreat(stp) {
                    Some(s) => {
                        stp = s;
                        continue;
                    }
                    None => return Ok(Outcome::Failed),
                }
            }
            last = Some((stp, f));
            match mt.next(stp, f, dphi) {
                Next::Evaluate(s) => stp = s,
                Next::Converged => return Ok(Outcome::Accepted { step: stp, value: f }),
                Next::Stalled => break,
            }
        }
        // Stalled or out of evaluations: the last trial, if it decreases enough.
        Ok(match last {
            Some((step, value)) if mt.sufficient_decrease(step, value) && value < f0 => {
                Outcome::Accepted { step, value }
            }
            _ => Outcome::Failed,
        })
    }

    /// Projected Armijo backtracking from `step0`.
    fn backtrack<O: Objective<V> + ?Sized, B: Budget + ?Sized>(
        &mut self,
        objective: &mut O,
        bounds: Option<&Bounds<'_, V>>,
        f0: Scalar<V>,
        step0: Scalar<V>,
        c: &Constants<Scalar<V>>,
        spend: &mut Spend<'_, B>,
    ) -> Result<Outcome<Scalar<V>>> {
        let rule = Backtracking::new(f0, c.c1);
        let mut stp = step0;
        for _ in 0..c.max_evaluations {
            self.place(stp, bounds);
            let change = dot_difference(self.g, self.xt, self.x);
            let downhill = change < Scalar::<V>::ZERO;
            if !downhill {
                // The projected step does not go downhill (or does not move): give up.
                return Ok(Outcome::Failed);
            }
            if let Some(stop) = spend.stop() {
                return Ok(stop);
            }
            let Some(f) = self.evaluate(objective, spend)? else {
                return Ok(Outcome::Budget);
            };
            if f.is_finite() && self.gt.is_finite() && rule.accepts(f, change) {
                return Ok(Outcome::Accepted { step: stp, value: f });
            }
            let f = if self.gt.is_finite() { f } else { Scalar::<V>::ONE / Scalar::<V>::ZERO };
            stp = rule.shrink(stp, f, change);
        }
        Ok(Outcome::Failed)
    }
}

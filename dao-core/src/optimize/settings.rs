//! What the caller chooses: the method, the stopping rules and the line-search constants.
//!
//! [`Settings::default`] gives L-BFGS with the defaults documented on each field;
//! [`Settings::validate`] (called by [`crate::optimize::Optimizer::minimize`]) rejects
//! inconsistent values with [`Error::Invalid`] naming the field, for example
//! `optimizer.line_search.c2`.

use crate::Real;
use crate::error::{Error, Location, Result};

/// The largest [`Stopping::decrease_window`]: the optimiser keeps the values of the last
/// `DECREASE_WINDOW_MAX + 1` iterations in a ring.
pub const DECREASE_WINDOW_MAX: usize = 31;

/// The smallest default [`Stopping::decrease_rel`]: ten times scipy's L-BFGS-B per-iteration
/// tolerance `ftol = 2.2e-9`, for the default window of 10 iterations.
pub const DECREASE_REL_MIN: f64 = 2.2e-8;

/// Which direction the optimiser follows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Method {
    /// Limited-memory BFGS with the optimiser's `M` most recent pairs (needs `M >= 1`).
    #[default]
    Lbfgs,
    /// Nonlinear conjugate gradient, Polak-Ribiere+ (`beta = max(0, PR)`), restarted along the
    /// steepest descent every [`Settings::cg_restart`] iterations and whenever the direction is
    /// not a descent direction.
    ConjugateGradient,
    /// Steepest descent, `d = -g` (projected).
    SteepestDescent,
}

/// When to stop. Every rule is checked at every iteration; the first one met ends the run.
///
/// With `|pg|` the infinity norm of the projected gradient (see [`crate::optimize::bounds`]) and
/// `J_k` the value after iteration `k`:
///
/// - converged, [`crate::optimize::ConvergenceReason::Gradient`]:
///   `|pg| <= max(gradient_abs, gradient_rel * |J_k|)`;
/// - converged, [`crate::optimize::ConvergenceReason::RelativeDecrease`]: `k >= w` (`w =
///   decrease_window > 0`) and `J_{k-w} - J_k <= decrease_rel * max(|J_{k-w}|, |J_k|)`;
/// - [`crate::optimize::Status::IterationLimit`]: `k >= max_iterations`;
/// - [`crate::optimize::Status::EvaluationLimit`]: the next evaluation would exceed
///   `max_evaluations` (checked before every evaluation, so the count is never exceeded).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stopping<T> {
    /// Most iterations (accepted steps). Default 1000; 0 only evaluates the start point.
    pub max_iterations: usize,
    /// Most evaluations of the objective, the start point included. Default 10 000; must be
    /// at least 1.
    pub max_evaluations: usize,
    /// Absolute tolerance on the projected-gradient infinity norm. Default `sqrt(eps)`
    /// (`1.5e-8` in `f64`, `3.5e-4` in `f32`).
    pub gradient_abs: T,
    /// Tolerance on the projected-gradient infinity norm relative to `|J|`. Default
    /// `sqrt(eps)`.
    pub gradient_rel: T,
    /// Number of iterations `w` over which the relative decrease is measured; 0 disables the
    /// rule. Default 10; at most [`DECREASE_WINDOW_MAX`].
    pub decrease_window: usize,
    /// Relative-decrease tolerance. Default `max(10 eps, DECREASE_REL_MIN)` (`2.2e-8` in
    /// `f64`, `1.2e-6` in `f32`): the run stops when `w` iterations together gained almost
    /// nothing. In `f64` this is scipy's L-BFGS-B rule (`ftol = 2.2e-9`, factr `1e7`, per
    /// iteration) over the window of 10: with `10 eps` (`2.2e-15`) the rule never fired on the
    /// paper's bumps case (`beta = 0.1`), which ran 889 iterations to the gradient test, the last
    /// ~460 of them for a relative gain of `1e-6` (778.3827 to 778.3819); with `2.2e-8` it stops
    /// at iteration 425, where scipy's own rule would have stopped the same run at 389.
    pub decrease_rel: T,
}

/// Constants of the shared line search (see [`crate::optimize::line_search`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LineSearch<T> {
    /// Sufficient-decrease (Armijo) constant `c1`, in `(0, 1/2)`. Default `1e-4`.
    pub c1: T,
    /// Curvature constant `c2` of the strong Wolfe condition `|phi'(a)| <= c2 |phi'(0)|`, in
    /// `(c1, 1)`; `None` takes the method's default: 0.9 for L-BFGS and steepest descent, 0.05
    /// for conjugate gradient. (0.05 rather than the textbook 0.1: conjugate gradient needs
    /// nearly exact steps to keep its conjugacy; on a 10-variable quadratic of condition 100 it
    /// then needs 12 iterations instead of 31, at the same two evaluations per iteration, and
    /// on Rosenbrock it costs the same.)
    pub c2: Option<T>,
    /// Most evaluations in one line search. Default 20; at least 1.
    pub max_evaluations: usize,
    /// Largest step length `a` along a direction. Default `1e20`.
    pub step_max: T,
}

/// Everything the caller chooses for one run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settings<T> {
    /// The method. Default [`Method::Lbfgs`].
    pub method: Method,
    /// Stopping rules.
    pub stopping: Stopping<T>,
    /// Line-search constants.
    pub line_search: LineSearch<T>,
    /// Conjugate gradient only: restart along the steepest descent every this many iterations;
    /// 0 (the default) means the number of variables.
    pub cg_restart: usize,
    /// L-BFGS only: how many pairs to keep, at most the optimiser's capacity `M`; `None` (the
    /// default) keeps `M`. The result depends on it (not its accuracy, its bits): a host set
    /// to a vehicle's pair count reproduces the vehicle's plan.
    pub pairs: Option<usize>,
}

impl<T: Real> Default for Stopping<T> {
    fn default() -> Self {
        let eps = T::default_epsilon();
        Self {
            max_iterations: 1000,
            max_evaluations: 10_000,
            gradient_abs: eps.sqrt(),
            gradient_rel: eps.sqrt(),
            decrease_window: 10,
            decrease_rel: (T::of_f64(10.0) * eps).max(T::of_f64(DECREASE_REL_MIN)),
        }
    }
}

impl<T: Real> Default for LineSearch<T> {
    fn default() -> Self {
        Self { c1: T::of_f64(1e-4), c2: None, max_evaluations: 20, step_max: T::of_f64(1e20) }
    }
}

impl<T: Real> Default for Settings<T> {
    fn default() -> Self {
        Self {
            method: Method::default(),
            stopping: Stopping::default(),
            line_search: LineSearch::default(),
            cg_restart: 0,
            pairs: None,
        }
    }
}

impl<T: Real> Settings<T> {
    /// The default settings with another method.
    pub fn with_method(method: Method) -> Self {
        Self { method, ..Self::default() }
    }

    /// The curvature constant `c2` in effect for the chosen method.
    pub fn c2(&self) -> T {
        self.line_search.c2.unwrap_or_else(|| match self.method {
            Method::ConjugateGradient => T::of_f64(0.05),
            Method::Lbfgs | Method::SteepestDescent => T::of_f64(0.9),
        })
    }

    /// The L-BFGS pairs a run keeps in an optimiser with room for `capacity`.
    pub fn pairs_in(&self, capacity: usize) -> usize {
        self.pairs.unwrap_or(capacity)
    }

    /// Checks every rule, for an optimiser with room for `m` L-BFGS pairs.
    ///
    /// # Errors
    ///
    /// [`Error::Invalid`] at the first offending field, for example `optimizer.line_search.c2`
    /// or `optimizer.method` (L-BFGS with `m = 0`); [`Error::Capacity`] for `L-BFGS pairs` when
    /// `pairs` asks for more than `m`.
    pub fn validate(&self, m: usize) -> Result<()> {
        let invalid = |name, rule| Err(Error::Invalid { at: Location::field(name), rule });
        if self.method == Method::Lbfgs && m == 0 {
            return invalid("optimizer.method", "L-BFGS needs an optimiser with M >= 1 pairs");
        }
        if let Some(pairs) = self.pairs {
            if pairs > m {
                return Err(Error::Capacity { what: "L-BFGS pairs", got: pairs, max: m });
            }
            if pairs == 0 && self.method == Method::Lbfgs {
                return invalid("optimizer.pairs", "L-BFGS needs >= 1 pair");
            }
        }
        let s = &self.stopping;
        if s.max_evaluations == 0 {
            return invalid("optimizer.stopping.max_evaluations", "must be >= 1");
        }
        let tolerance = |value: T| value.is_finite() && value >= T::ZERO;
        if !tolerance(s.gradient_abs) {
            return invalid("optimizer.stopping.gradient_abs", "must be finite and >= 0");
        }
        if !tolerance(s.gradient_rel) {
            return invalid("optimizer.stopping.gradient_rel", "must be finite and >= 0");
        }
        if !tolerance(s.decrease_rel) {
            return invalid("optimizer.stopping.decrease_rel", "must be finite and >= 0");
        }
        if s.decrease_window > DECREASE_WINDOW_MAX {
            return invalid("optimizer.stopping.decrease_window", "must be <= DECREASE_WINDOW_MAX");
        }
        let l = &self.line_search;
        let half = T::of_f64(0.5);
        if !(l.c1 > T::ZERO && l.c1 < half) {
            return invalid("optimizer.line_search.c1", "must be in (0, 1/2)");
        }
        let c2 = self.c2();
        if !(c2 > l.c1 && c2 < T::ONE) {
            return invalid("optimizer.line_search.c2", "must be in (c1, 1)");
        }
        if l.max_evaluations == 0 {
            return invalid("optimizer.line_search.max_evaluations", "must be >= 1");
        }
        if !(l.step_max.is_finite() && l.step_max > T::ZERO) {
            return invalid("optimizer.line_search.step_max", "must be finite and > 0");
        }
        Ok(())
    }
}

//! The optimiser: all the state of a run in one struct, and the iteration loop.
//!
//! [`Optimizer<V, M>`] owns every vector a run touches, so nothing of the size of `V` is ever
//! built on the stack:
//!
//! | vector | use |
//! |---|---|
//! | `x`, `g` | current iterate and its gradient |
//! | `d` | search direction (conjugate gradient keeps the previous one here) |
//! | `xt`, `gt` | trial point and its gradient; `xt` holds the active-set mask while the direction is built |
//! | `best` | best point evaluated |
//! | `s[M]`, `y[M]` | L-BFGS pairs |
//!
//! Memory, with `S = size_of::<V::Scalar>()`, pinned by a test:
//!
//! ```text
//! size_of::<Optimizer<V, M>>() = (6 + 2 M) * size_of::<V>()                        // x g d xt gt best, s y
//!                              + (2 M + DECREASE_WINDOW_MAX + 2) * S               // rho alpha, ring, best value
//!                              + 3 * size_of::<usize>()                            // ring indices and limit of the pairs
//! ```
//!
//! rounded up to the alignment of `V`. For example with `V = Controls<f32, 2, 300>` (4,816
//! bytes) and `M = 5`, on a 64-bit host: 77,056 + 172 + 24 = 77,252, padded to 77,256 bytes;
//! with `M = 0` (conjugate gradient and steepest descent do not use the pairs) 29,056 bytes. Place it in a
//! `static`: its constructor is a `const fn`.
//!
//! An iteration: compute the active set and projected gradient at `x`; report progress; check
//! the stopping rules; build the direction; run the shared line search; on success update the
//! L-BFGS pairs or the conjugate-gradient `beta` and move to the trial point. If the line search
//! fails along an L-BFGS or conjugate direction (or with a step guessed from the previous
//! iteration), the memory is dropped and the search is retried once along the steepest descent
//! with first step `1 / |d|`; a second failure ends the run with
//! [`Status::LineSearchFailed`]. Everything is deterministic: the same inputs give the same bits.

use crate::Real;
use crate::error::{Error, Location, Result};
use crate::optimize::bounds::{Bounds, Scalar, apply_mask};
use crate::optimize::cg::ConjugateGradient;
use crate::optimize::lbfgs::Memory;
use crate::optimize::line_search::{Constants, Line, Outcome, Spend, evaluate};
use crate::optimize::{
    Budget, ConvergenceReason, DECREASE_WINDOW_MAX, Method, Objective, Observer, Progress, Report, Settings, Status,
    Vector,
};
use nalgebra::{ComplexField, RealField};

/// Length of the ring of recent values used by the relative-decrease rule.
const RING: usize = DECREASE_WINDOW_MAX + 1;

/// The state of the optimiser: every vector of a run, with room for `M` L-BFGS pairs.
#[derive(Debug, Clone)]
pub struct Optimizer<V: Vector, const M: usize> {
    x: V,
    g: V,
    d: V,
    xt: V,
    gt: V,
    best: V,
    memory: Memory<V, M>,
    recent: [Scalar<V>; RING],
    best_value: Scalar<V>,
}

impl<V: Vector, const M: usize> Default for Optimizer<V, M> {
    fn default() -> Self {
        Self::new()
    }
}

/// How the current direction was made, which decides the first step and whether a failed line
/// search is retried.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    /// From L-BFGS pairs: first step 1.
    QuasiNewton,
    /// Conjugate gradient or steepest descent: first step from the previous iteration.
    Scaled,
    /// Steepest descent with first step `1 / |d|` (first iteration, after a reset).
    Fresh,
}

impl<V: Vector, const M: usize> Optimizer<V, M> {
    /// Empty state. A `const fn`, so it can initialise a `static`.
    pub const fn new() -> Self {
        Self {
            x: V::EMPTY,
            g: V::EMPTY,
            d: V::EMPTY,
            xt: V::EMPTY,
            gt: V::EMPTY,
            best: V::EMPTY,
            memory: Memory::new(),
            recent: [Scalar::<V>::ZERO; RING],
            best_value: Scalar::<V>::ZERO,
        }
    }

    /// The best point evaluated by the last run (never worse than its start point).
    pub fn best(&self) -> &V {
        &self.best
    }

    /// The value at [`Optimizer::best`].
    pub fn best_value(&self) -> Scalar<V> {
        self.best_value
    }

    /// The last iterate of the last run (usually the best point).
    pub fn iterate(&self) -> &V {
        &self.x
    }

    /// The gradient at [`Optimizer::iterate`].
    pub fn gradient(&self) -> &V {
        &self.g
    }

    /// Minimises `objective` from `x0` (projected onto the box `bounds = (lower, upper)` if
    /// given) with `settings`, polling `budget` and reporting to `observer`.
    ///
    /// The start point is always evaluated. After an `Ok`, [`Optimizer::best`] holds the best
    /// point evaluated and the report says why the run stopped; not converging is an `Ok`
    /// [`Status`].
    ///
    /// # Errors
    ///
    /// Invalid settings ([`Settings::validate`]) or bounds ([`Bounds::new`]); a non-finite entry
    /// of `x0` ([`Error::NonFinite`] at `optimizer.x0[i]`); a non-finite value or gradient at the
    /// start point ([`Error::NonFiniteResult`]); a gradient whose shape differs from the point's
    /// ([`Error::SizeMismatch`] at `optimizer.gradient`); and any error of the objective, passed
    /// on as is. A non-finite value at a trial point is not an error: the step shrinks.
    pub fn minimize<O, B, Obs, const H: usize>(
        &mut self,
        objective: &mut O,
        x0: &V,
        bounds: Option<(&V, &V)>,
        settings: &Settings<Scalar<V>>,
        budget: &mut B,
        observer: &mut Obs,
    ) -> Result<Report<Scalar<V>, H>>
    where
        O: Objective<V> + ?Sized,
        B: Budget + ?Sized,
        Obs: Observer<V> + ?Sized,
    {
        settings.validate(M)?;
        let bounds = match bounds {
            Some((lower, upper)) => Some(Bounds::new(lower, upper, x0)?),
            None => None,
        };
        let bounds = bounds.as_ref();
        for (i, &v) in x0.chunks().flatten().enumerate() {
            if !v.is_finite() {
                let at = Location::field("optimizer.x0").at(i);
                return Err(Error::NonFinite { at, value: v.as_f64() });
            }
        }
        self.x.copy_from(x0);
        if let Some(b) = bounds {
            b.project(&mut self.x);
        }
        self.memory.limit(settings.pairs_in(M));

        let mut f = evaluate(objective, &self.x, &mut self.g)?;
        if !(f.is_finite() && self.g.is_finite()) {
            return Err(Error::NonFiniteResult { stage: "objective at the start point" });
        }
        self.best.copy_from(&self.x);
        self.best_value = f;
        self.recent[0] = f;

        let stop = &settings.stopping;
        let mut report = Report::start(f, Scalar::<V>::ZERO);
        let mut spend = Spend { budget, evaluations: 1, max_evaluations: stop.max_evaluations };
        let c = Constants {
            c1: settings.line_search.c1,
            c2: settings.c2(),
            max_evaluations: settings.line_search.max_evaluations,
            step_max: settings.line_search.step_max,
        };
        let restart = if settings.cg_restart == 0 { x0.dim() } else { settings.cg_restart };
        let mut cg = ConjugateGradient::new(restart);
        let mut iteration = 0;
        // Step and directional derivative of the last accepted line search.
        let mut previous: Option<(Scalar<V>, Scalar<V>)> = None;

        let status = 'run: loop {
            let pg = self.active_set(bounds);
            report.pg_norm = pg;
            observer.iteration(&Progress {
                iteration,
                evaluations: spend.evaluations,
                value: f,
                pg_norm: pg,
                point: &self.x,
            });
            if let Some(status) = self.converged(settings, iteration, f, pg) {
                break status;
            }
            if iteration >= stop.max_iterations {
                break Status::IterationLimit;
            }
            match spend.stop::<Scalar<V>>() {
                Some(Outcome::Budget) => break Status::Budget,
                Some(_) => break Status::EvaluationLimit,
                None => {}
            }

            let mut kind = self.direction(settings.method, &mut cg, bounds.is_some());
            let mut dphi0 = self.g.dot(&self.d);
            if kind != Kind::Fresh && !(dphi0 < Scalar::<V>::ZERO && dphi0.is_finite()) {
                kind = self.reset(&mut cg, bounds);
                dphi0 = self.g.dot(&self.d);
            }
            loop {
                if !(dphi0 < Scalar::<V>::ZERO && dphi0.is_finite()) {
                    break 'run Status::LineSearchFailed;
                }
                let fresh = Scalar::<V>::ONE / self.d.norm2();
                let step0 = match (kind, previous) {
                    (Kind::QuasiNewton, _) => Scalar::<V>::ONE,
                    (Kind::Scaled, Some((step, dphi))) => {
                        // Nocedal and Wright (3.60): the same first-order change as last time.
                        let s = step * dphi / dphi0;
                        if s.is_finite() && s > Scalar::<V>::ZERO { s } else { fresh }
                    }
                    _ => fresh,
                };
                if kind == Kind::Scaled && previous.is_none() {
                    kind = Kind::Fresh;
                }
                let mut line = Line {
                    x: &self.x,
                    g: &self.g,
                    d: &self.d,
                    xt: &mut self.xt,
                    gt: &mut self.gt,
                    best: &mut self.best,
                    best_value: &mut self.best_value,
                };
                match line.search(objective, bounds, (f, dphi0, step0), &c, &mut spend)? {
                    Outcome::Accepted { step, value } => {
                        self.accept(settings.method, &mut cg, bounds);
                        f = value;
                        iteration += 1;
                        report.record(f);
                        if let Some(r) = self.recent.get_mut(iteration % RING) {
                            *r = f;
                        }
                        previous = Some((step, dphi0));
                        break;
                    }
                    Outcome::Failed if kind != Kind::Fresh => {
                        self.active_set(bounds);
                        kind = self.reset(&mut cg, bounds);
                        dphi0 = self.g.dot(&self.d);
                    }
                    Outcome::Failed => break 'run Status::LineSearchFailed,
                    Outcome::Budget => break 'run Status::Budget,
                    Outcome::EvaluationLimit => break 'run Status::EvaluationLimit,
                }
            }
        };

        report.status = status;
        report.value = self.best_value;
        report.iterations = iteration;
        report.evaluations = spend.evaluations;
        Ok(report)
    }

    /// With bounds, writes the active-set mask of `(x, g)` into `xt`; returns the projected
    /// gradient's infinity norm.
    fn active_set(&mut self, bounds: Option<&Bounds<'_, V>>) -> Scalar<V> {
        match bounds {
            Some(b) => b.mask(&mut self.xt, &self.x, &self.g),
            None => self.g.norm_inf(),
        }
    }

    /// The convergence tests.
    fn converged(
        &self,
        settings: &Settings<Scalar<V>>,
        iteration: usize,
        f: Scalar<V>,
        pg: Scalar<V>,
    ) -> Option<Status> {
        let s = &settings.stopping;
        if pg <= s.gradient_abs.max(s.gradient_rel * f.abs()) {
            return Some(Status::Converged { reason: ConvergenceReason::Gradient });
        }
        let w = s.decrease_window;
        if w > 0 && iteration >= w {
            // `% RING` keeps the index in range; the fallback is never taken.
            let old = self.recent.get((iteration - w) % RING).copied().unwrap_or(f);
            if old - f <= s.decrease_rel * old.abs().max(f.abs()) {
                return Some(Status::Converged { reason: ConvergenceReason::RelativeDecrease });
            }
        }
        None
    }

    /// Writes the direction of `method` into `d` (the mask is in `xt` when bounded).
    fn direction(&mut self, method: Method, cg: &mut ConjugateGradient<Scalar<V>>, bounded: bool) -> Kind {
        let mask = if bounded { Some(&self.xt) } else { None };
        match method {
            Method::Lbfgs => {
                if self.memory.direction(&mut self.d, &self.g, mask) {
                    Kind::QuasiNewton
                } else {
                    Kind::Fresh
                }
            }
            Method::ConjugateGradient => {
                cg.direction(&mut self.d, &self.g, mask);
                Kind::Scaled
            }
            Method::SteepestDescent => {
                self.d.negate_from(&self.g);
                if let Some(m) = mask {
                    apply_mask(&mut self.d, m);
                }
                Kind::Scaled
            }
        }
    }

    /// Drops the L-BFGS pairs and the conjugate-gradient history and sets `d` to the projected
    /// steepest descent (the mask must be in `xt` when bounded).
    fn reset(&mut self, cg: &mut ConjugateGradient<Scalar<V>>, bounds: Option<&Bounds<'_, V>>) -> Kind {
        self.memory.clear();
        cg.restart();
        let mask = if bounds.is_some() { Some(&self.xt) } else { None };
        self.d.negate_from(&self.g);
        if let Some(m) = mask {
            apply_mask(&mut self.d, m);
        }
        Kind::Fresh
    }

    /// Moves to the accepted trial point, updating the L-BFGS pairs or the CG `beta`.
    fn accept(&mut self, method: Method, cg: &mut ConjugateGradient<Scalar<V>>, bounds: Option<&Bounds<'_, V>>) {
        if method == Method::Lbfgs {
            self.memory.push(&self.xt, &self.x, &self.gt, &self.g);
        }
        self.x.copy_from(&self.xt);
        if method == Method::ConjugateGradient {
            let mask = match bounds {
                Some(b) => {
                    b.mask(&mut self.xt, &self.x, &self.gt);
                    Some(&self.xt)
                }
                None => None,
            };
            cg.update(&self.gt, &self.g, mask);
        }
        self.g.copy_from(&self.gt);
    }
}

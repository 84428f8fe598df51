//! Hooks the caller passes to a run: a time or energy [`Budget`] and a progress [`Observer`].
//!
//! The optimiser polls [`Budget::exhausted`] between iterations and inside the line search
//! before every evaluation except the start point's (which is always evaluated, so that a best
//! point and its value exist), and it lends the budget to each trial evaluation
//! ([`crate::optimize::Objective::evaluate_within`]): the planner's evaluation polls it between
//! two bands of [`crate::sweep::BAND_CELLS`] cells, so a deadline holds to within about one band
//! rather than one whole evaluation. When it answers `true` the run stops with
//! [`crate::optimize::Status::Budget`] and the best point seen so far (a trial stopped part way
//! is discarded). A grid of `n` bands therefore sees up to `n - 1` extra polls per trial
//! evaluation; a budget that counts polls should expect them. Any `FnMut() -> bool`
//! closure is a budget; [`Unlimited`] never runs out.
//!
//! [`Observer::iteration`] is called once per iteration, before the stopping rules are checked,
//! with the iteration number, the current value and projected-gradient norm (a host shows them in
//! a progress bar) and the current iterate itself. Any `FnMut(&Progress<V>)` closure is an observer; [`Silent`] ignores
//! everything. A closure written in place, `&mut |p| ...`, cannot have its argument's type
//! inferred through the trait bound (the borrow needs a higher-ranked signature), so wrap it
//! with [`observe`], which gives it one: `&mut observe(|p: &Progress<Controls<f32, 2, 300>>| ...)` or, where `T`
//! is known from the call, `&mut observe(|p| ...)`.

use crate::optimize::Vector;

/// A budget the optimiser polls; see the [module documentation](self).
pub trait Budget {
    /// Whether the budget is used up; the run stops at the next poll that returns `true`.
    fn exhausted(&mut self) -> bool;
}

/// A budget that never runs out.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Unlimited;

impl Budget for Unlimited {
    fn exhausted(&mut self) -> bool {
        false
    }
}

impl<F: FnMut() -> bool> Budget for F {
    fn exhausted(&mut self) -> bool {
        self()
    }
}

/// The state of a run at the start of an iteration, with the iterate itself.
pub struct Progress<'a, V: Vector> {
    /// Iterations completed so far (0 at the start point).
    pub iteration: usize,
    /// Evaluations of the objective so far.
    pub evaluations: usize,
    /// The value at the current iterate.
    pub value: V::Scalar,
    /// The infinity norm of the projected gradient at the current iterate.
    pub pg_norm: V::Scalar,
    /// The current iterate (the point whose value is [`Self::value`]).
    pub point: &'a V,
}

/// Receives the progress of a run over vectors `V`; see the [module documentation](self).
pub trait Observer<V: Vector> {
    /// Called at the start of every iteration, the start point included.
    fn iteration(&mut self, progress: &Progress<'_, V>);
}

/// An observer that ignores everything.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Silent;

impl<V: Vector> Observer<V> for Silent {
    fn iteration(&mut self, _progress: &Progress<'_, V>) {}
}

impl<V: Vector, F: FnMut(&Progress<'_, V>)> Observer<V> for F {
    fn iteration(&mut self, progress: &Progress<'_, V>) {
        self(progress);
    }
}

/// The closure `f` as an observer, its argument typed `&Progress<V>` for every borrow (see the
/// [module documentation](self)).
///
/// ```
/// use dao_core::controls::Controls;
/// use dao_core::optimize::{Observer, Progress, observe};
///
/// let mut best = f32::INFINITY;
/// let point = Controls::<f32, 1, 4>::empty();
/// let mut watch = observe(|p: &Progress<Controls<f32, 1, 4>>| best = best.min(p.value));
/// watch.iteration(&Progress { iteration: 0, evaluations: 1, value: 2.5, pg_norm: 1.0, point: &point });
/// drop(watch);
/// assert_eq!(best, 2.5);
/// ```
pub fn observe<V: Vector, F: FnMut(&Progress<'_, V>)>(f: F) -> F {
    f
}

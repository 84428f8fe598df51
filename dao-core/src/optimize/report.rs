//! The outcome of a run: why it stopped, what it reached and how much it spent.
//!
//! Not converging is not an error: every way a run can end, apart from invalid input and errors
//! of the objective, is a [`Status`] inside an `Ok(`[`Report`]`)`. The best point itself stays in
//! the optimiser ([`crate::optimize::Optimizer::best`]) so that the report is small.
//!
//! The history holds `J` per iteration: entry 0 is the value at the start point, entry `k` the
//! value after iteration `k`. Its capacity `H` is a const generic chosen by the caller; once it
//! is full, later values are not recorded and only counted in [`Report::history_dropped`].

use heapless::Vec;

/// Why a run counts as converged.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ConvergenceReason {
    /// The projected-gradient norm met its tolerance.
    Gradient,
    /// `J` decreased by less than the relative tolerance over the last `w` iterations.
    RelativeDecrease,
}

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// A convergence test passed.
    Converged {
        /// Which test.
        reason: ConvergenceReason,
    },
    /// [`crate::optimize::Stopping::max_iterations`] iterations were done.
    IterationLimit,
    /// The next evaluation would have exceeded
    /// [`crate::optimize::Stopping::max_evaluations`].
    EvaluationLimit,
    /// The caller's [`crate::optimize::Budget`] ran out.
    Budget,
    /// The line search found no acceptable step, even along the steepest descent after a reset
    /// (usually: the point is as good as the arithmetic allows).
    LineSearchFailed,
}

impl Status {
    /// A short snake_case name for reports and logs, for example `"converged_gradient"` or
    /// `"iteration_limit"`.
    pub fn name(self) -> &'static str {
        match self {
            Status::Converged { reason: ConvergenceReason::Gradient } => "converged_gradient",
            Status::Converged { reason: ConvergenceReason::RelativeDecrease } => "converged_relative_decrease",
            Status::IterationLimit => "iteration_limit",
            Status::EvaluationLimit => "evaluation_limit",
            Status::Budget => "budget",
            Status::LineSearchFailed => "line_search_failed",
        }
    }

    /// The same in words, for prose (reports, progress lines), for example
    /// `"converged (gradient)"` or `"iteration limit"`; also the [`core::fmt::Display`] text.
    pub fn words(self) -> &'static str {
        match self {
            Status::Converged { reason: ConvergenceReason::Gradient } => "converged (gradient)",
            Status::Converged { reason: ConvergenceReason::RelativeDecrease } => "converged (relative decrease)",
            Status::IterationLimit => "iteration limit",
            Status::EvaluationLimit => "evaluation limit",
            Status::Budget => "budget",
            Status::LineSearchFailed => "line search failed",
        }
    }

    /// Whether the run converged.
    pub fn is_converged(self) -> bool {
        matches!(self, Status::Converged { .. })
    }
}

impl core::fmt::Display for Status {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(self.words())
    }
}

/// What a run reached; see the [module documentation](self).
#[derive(Debug, Clone, PartialEq)]
pub struct Report<T, const H: usize> {
    /// How the run ended.
    pub status: Status,
    /// The value at the best point evaluated ([`crate::optimize::Optimizer::best`]); never above
    /// the value at the start point.
    pub value: T,
    /// Iterations (accepted steps) done.
    pub iterations: usize,
    /// Evaluations of the objective, the start point included (a trial evaluation the budget
    /// stopped part way counts as one).
    pub evaluations: usize,
    /// Infinity norm of the projected gradient at the last iterate. The last iterate is the best
    /// point except when a line search that did not finish evaluated a lower value.
    pub pg_norm: T,
    /// `J` at the start point and after every iteration, while there is room.
    pub history: Vec<T, H>,
    /// Values not recorded because the history was full.
    pub history_dropped: usize,
}

impl<T: Copy, const H: usize> Report<T, H> {
    /// A report for a run that starts at value `value`, with that value recorded.
    pub(crate) fn start(value: T, pg_norm: T) -> Self {
        let mut r = Self {
            status: Status::IterationLimit,
            value,
            iterations: 0,
            evaluations: 1,
            pg_norm,
            history: Vec::new(),
            history_dropped: 0,
        };
        r.record(value);
        r
    }

    /// Appends `value` to the history, or counts it if the history is full.
    pub(crate) fn record(&mut self, value: T) {
        if self.history.push(value).is_err() {
            self.history_dropped += 1;
        }
    }
}

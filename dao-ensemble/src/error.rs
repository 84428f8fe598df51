//! The ensemble engine's errors: a small enum that names what is wrong and where.

use core::fmt;

/// What went wrong in building a factor or evaluating over it.
#[derive(Debug, Clone, PartialEq)]
pub enum Error {
    /// An error of dao-core (the problem, the rollout, the vehicle adjoint).
    Core(dao_core::Error),
    /// Two sizes that must agree do not (`what` names them).
    Shape {
        /// What was measured, for example `"factor cells vs grid cells"`.
        what: &'static str,
        /// The size required.
        expected: usize,
        /// The size found.
        got: usize,
    },
    /// Fewer than two ensemble members (no spread to estimate a covariance from).
    TooFewMembers {
        /// Members found.
        got: usize,
    },
    /// A non-finite number in the factor: member (column) `member` of cell `cell` at step `step`.
    NonFinite {
        /// Forecast step `k` of the factor.
        step: usize,
        /// Cell `j`.
        cell: usize,
        /// Column (member) of the factor.
        member: usize,
    },
    /// The factor does not reach a step the problem needs (`step > available`).
    MissingStep {
        /// The step asked for.
        step: usize,
        /// The last step the factor holds.
        available: usize,
    },
    /// `C` lost positive definiteness in the Cholesky factorisation (pivot `pivot` was not
    /// positive): only possible through overflow or non-finite information.
    NotPositiveDefinite {
        /// Row of the failing pivot.
        pivot: usize,
    },
    /// A number that must be finite and positive was not (`what` names it).
    Parameter {
        /// The parameter.
        what: &'static str,
        /// Its value.
        value: f64,
    },
    /// An error reading or writing an ensemble file (`path`, then the library's message).
    File {
        /// The file.
        path: String,
        /// What failed.
        message: String,
    },
    /// Another process that shares the evaluation (see [`crate::split`]) failed.
    Elsewhere {
        /// What the fold reported.
        message: String,
    },
}

impl From<dao_core::Error> for Error {
    fn from(e: dao_core::Error) -> Self {
        Error::Core(e)
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Core(e) => write!(f, "{e}"),
            Error::Shape { what, expected, got } => write!(f, "{what}: expected {expected}, got {got}"),
            Error::TooFewMembers { got } => write!(f, "an ensemble needs at least 2 members, got {got}"),
            Error::NonFinite { step, cell, member } => {
                write!(f, "non-finite value in the ensemble factor at step {step}, cell {cell}, member {member}")
            }
            Error::MissingStep { step, available } => {
                write!(f, "the ensemble factor stops at step {available}, the problem needs step {step}")
            }
            Error::NotPositiveDefinite { pivot } => {
                write!(f, "the information matrix C is not positive definite (pivot {pivot})")
            }
            Error::Parameter { what, value } => write!(f, "{what} must be finite and positive, got {value}"),
            Error::File { path, message } => write!(f, "{path}: {message}"),
            Error::Elsewhere { message } => f.write_str(message),
        }
    }
}

impl std::error::Error for Error {}

/// The crate's result type.
pub type Result<T> = core::result::Result<T, Error>;

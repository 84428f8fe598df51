//! What can go wrong in the reference, and the small checks and matrix helpers every part shares.

use std::fmt;

use nalgebra::DMatrix;

/// What can go wrong in the reference.
#[derive(Debug, Clone, PartialEq)]
pub enum RefError {
    /// Inconsistent sizes (matrix shapes, control counts, indices).
    Size(String),
    /// A parameter outside its allowed range (non-positive spacing, zero period, ...).
    Parameter(String),
    /// A non-finite input or intermediate result.
    NonFinite(String),
    /// The innovation covariance `H P- H^T + R` at this step was not positive definite.
    NotPositiveDefinite {
        /// The measurement step k (1..=K).
        step: usize,
    },
}

impl fmt::Display for RefError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RefError::Size(s) => write!(f, "size mismatch: {s}"),
            RefError::Parameter(s) => write!(f, "invalid parameter: {s}"),
            RefError::NonFinite(s) => write!(f, "non-finite value: {s}"),
            RefError::NotPositiveDefinite { step } => {
                write!(f, "innovation covariance not positive definite at step {step}")
            }
        }
    }
}

impl std::error::Error for RefError {}

/// Result alias of this crate.
pub type Result<T> = std::result::Result<T, RefError>;

pub(crate) fn size_err<T>(msg: impl Into<String>) -> Result<T> {
    Err(RefError::Size(msg.into()))
}

pub(crate) fn param_err<T>(msg: impl Into<String>) -> Result<T> {
    Err(RefError::Parameter(msg.into()))
}

pub(crate) fn check_finite_matrix(name: &str, m: &DMatrix<f64>) -> Result<()> {
    if m.iter().all(|x| x.is_finite()) { Ok(()) } else { Err(RefError::NonFinite(name.to_string())) }
}

pub(crate) fn check_shape(name: &str, m: &DMatrix<f64>, rows: usize, cols: usize) -> Result<()> {
    if m.nrows() != rows || m.ncols() != cols {
        return size_err(format!("{name} is {}x{}, expected {rows}x{cols}", m.nrows(), m.ncols()));
    }
    check_finite_matrix(name, m)
}

pub(crate) fn sym(m: &DMatrix<f64>) -> DMatrix<f64> {
    (m + m.transpose()) * 0.5
}

pub(crate) fn diag_vec(m: &DMatrix<f64>) -> Vec<f64> {
    (0..m.nrows().min(m.ncols())).map(|i| m[(i, i)]).collect()
}

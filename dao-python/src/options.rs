//! The keyword arguments several functions share, checked: `precision` and `threads`.

use pyo3::PyResult;

use dao_engine::session::Precision;

use crate::error::input;

/// `"f32"` or `"f64"` as dao-engine's [`Precision`]; anything else is a `DaoError` naming
/// `precision`.
pub fn precision(name: &str) -> PyResult<Precision> {
    match name {
        "f32" => Ok(Precision::F32),
        "f64" => Ok(Precision::F64),
        other => Err(input("precision", format_args!("expected \"f32\" or \"f64\", got {other:?}"))),
    }
}

/// Most threads an evaluation may use (the command line's limit).
pub const MAX_THREADS: usize = u16::MAX as usize;

/// A thread count in `1..=MAX_THREADS`; anything else is a `DaoError` naming `threads`.
pub fn threads(n: usize) -> PyResult<usize> {
    if (1..=MAX_THREADS).contains(&n) {
        Ok(n)
    } else {
        Err(input("threads", format_args!("must be in 1..={MAX_THREADS}, got {n}")))
    }
}

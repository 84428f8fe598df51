//! The keyword arguments several functions share, checked: `precision`, `threads` and whole
//! numbers.
//!
//! Whole-number arguments are taken as Python ints of any sign (`i64`) and checked here, so
//! that a negative or too large one is a `DaoError` naming the argument and its range, not
//! pyo3's unnamed `OverflowError`.

use std::ops::RangeInclusive;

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

/// A thread count in `1..=MAX_THREADS` (the argument `name`); anything else is a `DaoError`
/// naming it.
pub fn threads(name: &str, n: i64) -> PyResult<usize> {
    whole(name, n, 1..=MAX_THREADS as i64)
}

/// The whole-number argument `name` as a `T`; outside `range` (or `T`) a `DaoError` naming
/// `name` and the range.
pub fn whole<T: TryFrom<i64>>(name: &str, value: i64, range: RangeInclusive<i64>) -> PyResult<T> {
    match T::try_from(value) {
        Ok(v) if range.contains(&value) => Ok(v),
        _ => {
            Err(input(name, format_args!("must be a whole number in {}..={}, got {value}", range.start(), range.end())))
        }
    }
}

/// `whole` for an optional argument.
pub fn whole_or_none<T: TryFrom<i64>>(
    name: &str,
    value: Option<i64>,
    range: RangeInclusive<i64>,
) -> PyResult<Option<T>> {
    value.map(|v| whole(name, v, range)).transpose()
}

//! The estimated field's diagonal model: per-cell dynamics, process noise, prior and target.
//!
//! The core works with a field whose covariance stays diagonal (docs/math.md section 1). Each
//! cell `j` then carries four numbers:
//!
//! | quantity | meaning | unit | rule |
//! |---|---|---|---|
//! | `a_j` | diagonal of the field's state transition `A` | 1 | finite |
//! | `w_j` | diagonal of the process noise `B W B^T`, added every step | field unit² | `>= 0` |
//! | `p0_j` | prior variance at step 0 | field unit² | `>= 0` |
//! | `t_j` | weight of the cell in the cost `trace(T P_F)` | 1 / field unit² | `>= 0` |
//!
//! Each is a [`CellValue`]: a uniform value, a base plus a sum of Gaussian bumps evaluated per
//! cell on the fly (so a vehicle needs no grid-sized array for the paper's priors), or an explicit
//! per-cell array lent by the caller (length `nx * ny`, numbered as in [`crate::grid`]). A
//! process that sweeps only some of the cells (one rank of an MPI job) can hold only theirs
//! ([`CellValue::Held`]).

use core::ops::Range;

use heapless::Vec;

use crate::Real;
use crate::error::{Error, Location, Result, finite, non_negative, positive};

/// Most Gaussian bumps one [`CellValue::Bumps`] can hold.
pub const MAX_BUMPS: usize = 8;

/// One Gaussian bump `amplitude * exp(-|z - center|^2 / (2 width^2))`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bump<T> {
    /// Height at the centre (unit of the quantity).
    pub amplitude: T,
    /// Centre (length units).
    pub center: [T; 2],
    /// Standard deviation of the bump (length units, `> 0`).
    pub width: T,
}

/// A per-cell quantity.
#[derive(Debug, Clone, PartialEq)]
pub enum CellValue<'a, T> {
    /// The same value in every cell.
    Uniform(T),
    /// `base + sum of bumps`, evaluated at each cell's position.
    Bumps {
        /// Value far from every bump.
        base: T,
        /// The bumps, at most [`MAX_BUMPS`].
        bumps: Vec<Bump<T>, MAX_BUMPS>,
    },
    /// One value per cell, `nx * ny` of them, lent by the caller.
    Explicit(&'a [T]),
    /// One value per cell as little-endian `f64` bytes (8 per cell), borrowed straight from a
    /// received scenario (see [`crate::scenario`]), so decoding copies nothing.
    Encoded(&'a [u8]),
    /// The values of the cells `first .. first + n` only, `n = bytes.len() / 8`, as
    /// little-endian `f64` bytes: what a process that sweeps only those cells needs (one rank
    /// of an MPI job). A cell outside them has no value: [`CellValue::at`] is an error there,
    /// and sweeping a band outside [`crate::problem::Problem::held`] is one too.
    Held {
        /// The first cell held (numbered as in [`crate::grid`]).
        first: usize,
        /// The held cells' values, 8 bytes each.
        bytes: &'a [u8],
    },
}

/// Which sign rule a quantity obeys.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Sign {
    /// Any finite value.
    Any,
    /// Finite and `>= 0`; bumps must then have `base >= 0` and amplitudes `>= 0`.
    NonNegative,
}

impl<T: Real> CellValue<'_, T> {
    /// Value at cell `j`, which sits at `z` (length units).
    ///
    /// # Errors
    ///
    /// [`Error::OutOfRange`] (what: `"cell"`) when `j` is past the end of an explicit or encoded
    /// per-cell array, [`Error::Invalid`] at `cell[j]` when a [`CellValue::Held`] does not hold
    /// cell `j`. Uniform and bump values exist at every cell.
    #[inline]
    pub fn at(&self, j: usize, z: [T; 2]) -> Result<T> {
        match self {
            CellValue::Explicit(values) => {
                values.get(j).copied().ok_or(Error::OutOfRange { what: "cell", index: j, len: values.len() })
            }
            CellValue::Encoded(bytes) => match encoded_checked(bytes, j) {
                Some(v) => Ok(T::of_f64(v)),
                None => Err(Error::OutOfRange { what: "cell", index: j, len: bytes.len() / 8 }),
            },
            CellValue::Held { first, bytes } => match j.checked_sub(*first).and_then(|i| encoded_checked(bytes, i)) {
                Some(v) => Ok(T::of_f64(v)),
                None => Err(Error::Invalid { at: Location::field("cell").at(j), rule: "not among the cells held" }),
            },
            _ => Ok(self.value(j, z)),
        }
    }

    /// Value at cell `j` of a validated problem, which sits at `z`: the sweep's fast path.
    /// Validation ([`crate::problem::Problem::new`]) makes every per-cell array exactly as long
    /// as the grid (a held array no longer than the grid past its first cell) and the sweep
    /// reads only the grid's cells (the held cells), so the fallback to zero for an index
    /// outside an array is never taken.
    #[inline]
    pub(crate) fn value(&self, j: usize, z: [T; 2]) -> T {
        match self {
            CellValue::Uniform(v) => *v,
            CellValue::Bumps { base, bumps } => {
                let mut v = *base;
                for b in bumps {
                    let dx = z[0] - b.center[0];
                    let dy = z[1] - b.center[1];
                    let e = -(dx * dx + dy * dy) / (b.width * b.width * T::of_f64(2.0));
                    v += b.amplitude * e.exp_libm();
                }
                v
            }
            CellValue::Explicit(values) => values.get(j).copied().unwrap_or(T::ZERO),
            CellValue::Encoded(bytes) => T::of_f64(encoded(bytes, j)),
            CellValue::Held { first, bytes } => T::of_f64(j.checked_sub(*first).map_or(0.0, |i| encoded(bytes, i))),
        }
    }

    /// The cells this value holds, of a grid of `cells` cells: every cell, or those of a
    /// [`CellValue::Held`].
    pub fn held(&self, cells: usize) -> Range<usize> {
        match self {
            CellValue::Held { first, bytes } => *first..first.saturating_add(bytes.len() / 8),
            _ => 0..cells,
        }
    }

    /// Checks the quantity named `name` against its rule and the number of cells.
    pub(crate) fn validate(&self, name: &'static str, sign: Sign, cells: usize) -> Result<()> {
        let at = Location::field(name);
        let check = |at: Location, v: T| match sign {
            Sign::Any => finite(at, v).map(|_| ()),
            Sign::NonNegative => non_negative(at, v).map(|_| ()),
        };
        match self {
            CellValue::Uniform(v) => check(at, *v),
            CellValue::Bumps { base, bumps } => {
                check(at, *base)?;
                for (i, b) in bumps.iter().enumerate() {
                    check(at.at(i), b.amplitude)?;
                    finite(at.at(i), b.center[0])?;
                    finite(at.at(i), b.center[1])?;
                    positive(at.at(i), b.width)?;
                }
                Ok(())
            }
            CellValue::Explicit(values) => {
                if values.len() != cells {
                    return Err(Error::SizeMismatch { at, expected: cells, got: values.len() });
                }
                values.iter().enumerate().try_for_each(|(j, v)| check(at.at(j), *v))
            }
            CellValue::Encoded(bytes) => {
                let len = bytes.len() / 8;
                if len != cells || !bytes.len().is_multiple_of(8) {
                    return Err(Error::SizeMismatch { at, expected: cells, got: len });
                }
                // The check is made in f64; the value used is then rounded to T, which keeps
                // the sign and, for finite f64 beyond T's range, overflows: caught below.
                (0..len).try_for_each(|j| check(at.at(j), T::of_f64(encoded(bytes, j))))
            }
            CellValue::Held { first, bytes } => {
                let len = bytes.len() / 8;
                if !bytes.len().is_multiple_of(8) || first.checked_add(len).is_none_or(|end| end > cells) {
                    return Err(Error::Invalid { at, rule: "the held cells must be whole f64 values inside the grid" });
                }
                (0..len).try_for_each(|i| check(at.at(first.saturating_add(i)), T::of_f64(encoded(bytes, i))))
            }
        }
    }
}

/// Element `j` of little-endian `f64` bytes (zero past the end; for validated arrays only).
#[inline]
pub(crate) fn encoded(bytes: &[u8], j: usize) -> f64 {
    encoded_checked(bytes, j).unwrap_or(0.0)
}

/// Element `j` of little-endian `f64` bytes, `None` past the end.
#[inline]
pub(crate) fn encoded_checked(bytes: &[u8], j: usize) -> Option<f64> {
    let at = j.checked_mul(8)?;
    let src = bytes.get(at..at.checked_add(8)?)?;
    let b: [u8; 8] = src.try_into().ok()?;
    Some(f64::from_le_bytes(b))
}

/// Elementwise logistic growth of the field (paper section IV-B):
/// `f+ = a f + gamma f (1 - f / kappa)` per cell.
///
/// The filter is then an extended Kalman filter whose transition is the linearisation
/// `a_{k,j} = a_j + gamma - 2 gamma f_hat_{k-1,j} / kappa`, taken along the open-loop forecast
/// `f_hat_k` of the current estimate `f_hat_0`: that forecast is what the filter will predict
/// before any planned measurement arrives, so it is where the covariance will actually be
/// propagated. The diagonal sweep then uses a time-varying `a_{k,j}`.
#[derive(Debug, Clone, PartialEq)]
pub struct Growth<'a, T> {
    /// Growth rate per step (1 / step).
    pub gamma: T,
    /// Carrying capacity (field units, `> 0`).
    pub kappa: T,
    /// The current estimate `f_hat_0` per cell (field units).
    pub estimate: CellValue<'a, T>,
}

impl<T: Real> Growth<'_, T> {
    /// Checks the growth model for a grid of `cells` cells.
    pub(crate) fn validate(&self, cells: usize) -> Result<()> {
        finite(Location::field("field.growth.gamma"), self.gamma)?;
        positive(Location::field("field.growth.kappa"), self.kappa)?;
        self.estimate.validate("field.growth.estimate", Sign::Any, cells)
    }
}

/// The four per-cell quantities of the diagonal field model.
#[derive(Debug, Clone, PartialEq)]
pub struct Field<'a, T> {
    /// Diagonal of the state transition, `a_j`.
    pub a: CellValue<'a, T>,
    /// Process noise variance added each step, `w_j >= 0`.
    pub w: CellValue<'a, T>,
    /// Prior variance, `p0_j >= 0`.
    pub p0: CellValue<'a, T>,
    /// Target weights of the forecast cost, `t_j >= 0`.
    pub t: CellValue<'a, T>,
}

impl<T: Real> Field<'_, T> {
    /// Checks every quantity for a grid of `cells` cells.
    pub(crate) fn validate(&self, cells: usize) -> Result<()> {
        self.a.validate("field.a", Sign::Any, cells)?;
        self.w.validate("field.w", Sign::NonNegative, cells)?;
        self.p0.validate("field.p0", Sign::NonNegative, cells)?;
        self.t.validate("field.t", Sign::NonNegative, cells)
    }

    /// The cells whose values all four quantities hold, of a grid of `cells` cells (every
    /// cell unless one is a [`CellValue::Held`]; empty when two held ranges do not meet).
    pub fn held(&self, cells: usize) -> Range<usize> {
        [&self.a, &self.w, &self.p0, &self.t].iter().fold(0..cells, |r, v| meet(r, v.held(cells)))
    }
}

/// The cells in both `a` and `b` (an empty range when they do not meet).
pub(crate) fn meet(a: Range<usize>, b: Range<usize>) -> Range<usize> {
    let start = a.start.max(b.start);
    start..a.end.min(b.end).max(start)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bumps_evaluate_gaussians() {
        let mut bumps = Vec::new();
        bumps.push(Bump { amplitude: 3.0, center: [30.0, 60.0], width: 10.0 }).unwrap();
        let v = CellValue::Bumps { base: 1.0, bumps };
        assert_eq!(v.at(0, [30.0, 60.0]), Ok(4.0));
        let expected = 1.0 + 3.0 * (-200.0f64 / 200.0).exp();
        assert!((v.at(0, [40.0, 70.0]).unwrap() - expected).abs() < 1e-15);
    }

    /// A per-cell array read past its end is an error, not zero.
    #[test]
    fn reading_past_an_array_is_an_error() {
        let values = [1.0f64, 2.0, 3.0];
        let v = CellValue::Explicit(&values[..]);
        assert_eq!(v.at(2, [0.0; 2]), Ok(3.0));
        assert_eq!(v.at(3, [0.0; 2]), Err(Error::OutOfRange { what: "cell", index: 3, len: 3 }));
        let bytes: [u8; 16] = [0, 0, 0, 0, 0, 0, 0xf0, 0x3f, 0, 0, 0, 0, 0, 0, 0, 0x40];
        let e = CellValue::<f32>::Encoded(&bytes[..]);
        assert_eq!(e.at(1, [0.0; 2]), Ok(2.0));
        assert_eq!(e.at(2, [0.0; 2]), Err(Error::OutOfRange { what: "cell", index: 2, len: 2 }));
        assert_eq!(e.at(usize::MAX, [0.0; 2]), Err(Error::OutOfRange { what: "cell", index: usize::MAX, len: 2 }));
        assert_eq!(CellValue::Uniform(5.0f64).at(usize::MAX, [0.0; 2]), Ok(5.0));
    }

    #[test]
    fn validation_names_the_cell() {
        let values = [1.0, 2.0, -0.5];
        let v = CellValue::Explicit(&values[..]);
        assert_eq!(
            v.validate("field.p0", Sign::NonNegative, 3),
            Err(Error::Negative { at: Location::field("field.p0").at(2), value: -0.5 })
        );
        assert_eq!(v.validate("field.a", Sign::Any, 3), Ok(()));
        assert!(matches!(v.validate("field.a", Sign::Any, 4), Err(Error::SizeMismatch { expected: 4, got: 3, .. })));
        assert!(CellValue::Uniform(f64::INFINITY).validate("field.a", Sign::Any, 1).is_err());
    }
}

//! The free-forecast factor `E_k` (docs/math.md section 7, "The factor"): where the field's uncertainty
//! lives, step by step, in ensemble coordinates.
//!
//! `E_k` is an `n x m` matrix (cells x columns) with `P_k = E_k E_k^T` when no measurement is
//! taken; row `j`, `e_{k,j}`, is what cell `j` is at step `k` in ensemble coordinates. It does
//! not depend on the controls, so it is made once per plan: by the built-in advection-diffusion
//! model ([`crate::advection`]), read from a file of ensemble forecasts, or given directly.
//!
//! The engine reads it through [`Source`]: the rows of a range of cells at one step, for the
//! steps `1..=K` in order and for the forecast step `F`. [`Factor`] holds every step in memory;
//! a file-backed source reads the rows it is asked for, so a plan never needs `E_k` for all `k`
//! at once.

use core::ops::Range;

use dao_core::Real;

use crate::error::{Error, Result};

/// The sizes of a factor.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shape {
    /// Cells `n` (rows), in the grid's order `j = iy * nx + ix`.
    pub cells: usize,
    /// Columns `m` (for an ensemble of `m` members, `m` anomaly columns).
    pub members: usize,
    /// The measurement steps held, `1..=steps` (`K` of the problem must not exceed it).
    pub steps: usize,
    /// The forecast step `F >= steps` whose factor [`Source::forecast`] gives.
    pub forecast: usize,
}

/// Where the engine reads `E_k`.
pub trait Source<T>: Sync {
    /// The sizes.
    fn shape(&self) -> Shape;

    /// Rows `cells` of `E_k` (step `k` in `1..=shape().steps`) into `out`, row-major
    /// (`out[(j - cells.start) * m + c]`, `out.len() == cells.len() * m`).
    ///
    /// # Errors
    ///
    /// [`Error::MissingStep`] for a step the source does not hold; [`Error::Shape`] for a range
    /// or buffer of the wrong size; a file source's read errors.
    fn read(&self, k: usize, cells: Range<usize>, out: &mut [T]) -> Result<()>;

    /// Rows `cells` of `E_F`, as [`Self::read`].
    ///
    /// # Errors
    ///
    /// As [`Self::read`].
    fn forecast(&self, cells: Range<usize>, out: &mut [T]) -> Result<()>;

    /// Rows `cells` of `E_k` without a copy, when the source holds them in memory (`None`
    /// otherwise, and the engine calls [`Self::read`]).
    fn rows(&self, k: usize, cells: Range<usize>) -> Option<&[T]> {
        let _ = (k, cells);
        None
    }
}

/// A factor held in memory: `E_1..E_K` and `E_F`, row-major per step.
#[derive(Debug, Clone, PartialEq)]
pub struct Factor<T> {
    shape: Shape,
    /// `steps[(k - 1) * n * m + j * m + c]`.
    steps: Vec<T>,
    /// `forecast[j * m + c]`.
    forecast: Vec<T>,
}

impl<T: Real> Factor<T> {
    /// A factor of `members` columns over `cells` cells from the stacked steps `E_1..E_K`
    /// (`steps.len() == K * cells * members`) and `E_F` (`forecast.len() == cells * members`),
    /// with `F = forecast_step >= K`.
    ///
    /// # Errors
    ///
    /// [`Error::TooFewMembers`] for `members < 2` unless `members == cells` (a square factor
    /// such as a Cholesky factor of a known `P0` may have any size); [`Error::Shape`] for sizes
    /// that do not agree or `forecast_step < K`; [`Error::NonFinite`] naming the first
    /// non-finite entry.
    pub fn new(cells: usize, members: usize, forecast_step: usize, steps: Vec<T>, forecast: Vec<T>) -> Result<Self> {
        if members < 2 && members != cells {
            return Err(Error::TooFewMembers { got: members });
        }
        let per_step = cells.checked_mul(members).ok_or(Error::Shape {
            what: "factor cells x members",
            expected: usize::MAX,
            got: cells,
        })?;
        if per_step == 0 {
            return Err(Error::Shape { what: "factor cells", expected: 1, got: 0 });
        }
        if forecast.len() != per_step {
            return Err(Error::Shape { what: "forecast factor entries", expected: per_step, got: forecast.len() });
        }
        if !steps.len().is_multiple_of(per_step) {
            return Err(Error::Shape {
                what: "step factor entries (a multiple of cells x members)",
                expected: per_step * (steps.len() / per_step + 1),
                got: steps.len(),
            });
        }
        let k = steps.len() / per_step;
        if forecast_step < k {
            return Err(Error::Shape {
                what: "forecast step (at least the steps held)",
                expected: k,
                got: forecast_step,
            });
        }
        let check = |values: &[T], step_of: &dyn Fn(usize) -> usize| -> Result<()> {
            match values.iter().position(|x| !x.is_finite()) {
                None => Ok(()),
                Some(i) => {
                    let within = i % per_step;
                    Err(Error::NonFinite { step: step_of(i), cell: within / members, member: within % members })
                }
            }
        };
        check(&steps, &|i| i / per_step + 1)?;
        check(&forecast, &|_| forecast_step)?;
        Ok(Self { shape: Shape { cells, members, steps: k, forecast: forecast_step }, steps, forecast })
    }

    /// The sizes.
    pub fn shape(&self) -> Shape {
        self.shape
    }

    /// All of `E_k`, `k` in `1..=K` (`None` outside).
    pub fn step(&self, k: usize) -> Option<&[T]> {
        let per_step = self.shape.cells * self.shape.members;
        let start = k.checked_sub(1)?.checked_mul(per_step)?;
        self.steps.get(start..start.checked_add(per_step)?)
    }

    /// All of `E_F`.
    pub fn forecast_rows(&self) -> &[T] {
        &self.forecast
    }

    fn range_of(&self, cells: &Range<usize>) -> Result<Range<usize>> {
        let m = self.shape.members;
        if cells.start > cells.end || cells.end > self.shape.cells {
            return Err(Error::Shape { what: "cell range end", expected: self.shape.cells, got: cells.end });
        }
        Ok(cells.start * m..cells.end * m)
    }
}

fn copy_into<T: Copy>(from: &[T], out: &mut [T]) -> Result<()> {
    if from.len() != out.len() {
        return Err(Error::Shape { what: "factor read buffer", expected: from.len(), got: out.len() });
    }
    out.copy_from_slice(from);
    Ok(())
}

impl<T: Real> Source<T> for Factor<T> {
    fn shape(&self) -> Shape {
        self.shape
    }

    fn read(&self, k: usize, cells: Range<usize>, out: &mut [T]) -> Result<()> {
        let range = self.range_of(&cells)?;
        let step = self.step(k).ok_or(Error::MissingStep { step: k, available: self.shape.steps })?;
        copy_into(&step[range], out)
    }

    fn forecast(&self, cells: Range<usize>, out: &mut [T]) -> Result<()> {
        let range = self.range_of(&cells)?;
        copy_into(&self.forecast[range], out)
    }

    fn rows(&self, k: usize, cells: Range<usize>) -> Option<&[T]> {
        let range = self.range_of(&cells).ok()?;
        self.step(k)?.get(range)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn checks_sizes_members_and_values() {
        let ok = Factor::<f64>::new(3, 2, 4, vec![0.0; 12], vec![0.0; 6]).map(|f| f.shape());
        assert_eq!(ok, Ok(Shape { cells: 3, members: 2, steps: 2, forecast: 4 }));
        assert_eq!(Factor::<f64>::new(3, 1, 2, vec![0.0; 6], vec![0.0; 3]), Err(Error::TooFewMembers { got: 1 }));
        assert!(matches!(Factor::<f64>::new(3, 2, 1, vec![0.0; 12], vec![0.0; 6]), Err(Error::Shape { .. })));
        assert!(matches!(Factor::<f64>::new(3, 2, 4, vec![0.0; 11], vec![0.0; 6]), Err(Error::Shape { .. })));
        let mut steps = vec![0.0; 12];
        steps[6 + 2 * 2 + 1] = f64::NAN;
        assert_eq!(
            Factor::<f64>::new(3, 2, 4, steps, vec![0.0; 6]),
            Err(Error::NonFinite { step: 2, cell: 2, member: 1 })
        );
    }

    #[test]
    fn reads_rows_of_a_step() {
        let steps: Vec<f64> = (0..12).map(f64::from).collect();
        let f = Factor::new(3, 2, 2, steps, vec![0.5; 6]).expect("valid");
        let mut out = [0.0; 4];
        f.read(2, 1..3, &mut out).expect("in range");
        assert_eq!(out, [8.0, 9.0, 10.0, 11.0]);
        assert_eq!(f.rows(1, 0..1), Some(&[0.0, 1.0][..]));
        assert_eq!(f.read(3, 0..1, &mut out[..2]), Err(Error::MissingStep { step: 3, available: 2 }));
    }
}

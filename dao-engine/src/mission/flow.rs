//! The moving world of an ensemble mission: the true field, drawn from the ensemble's prior
//! and carried by the *true* current, which differs from the current the ensemble's model
//! assumes by a known error (docs/mission-report.md, "Moving fields").
//!
//! - The field at step 0 is one draw of the builtin ensemble's Gaussian prior
//!   ([`dao_ensemble::gaussian_fields`], seeded from the run's seed, [`Stream::Water`]): mean
//!   0, point variance `variance`, correlation length `length`.
//! - Every step it moves by the advection-diffusion model ([`dao_ensemble::Model`]) with the
//!   ensemble's diffusion and the true current of that step: the ensemble's `current` plus the
//!   error `--current-error BX,BY`, whose bias random-walks by `N(0, SIGMA^2)` per axis and
//!   step with `--current-error-walk SIGMA` ([`Stream::WaterCurrent`]). With no error the truth
//!   follows the ensemble's model exactly.
//!
//! The whole trajectory `f_0 ..= f_len` is made at once (it does not depend on the vehicles), so
//! that the forecast from any step can be scored against the truth it forecasts.

use dao_ensemble::{Current as Flowing, Model, gaussian_fields};

use crate::error::{Error, Result};
use crate::format::ensemble::BuiltinSpec;
use crate::mission::truth::{Current, Stream, derive};

/// The error of the water's current that the ensemble's model does not know.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CurrentError {
    /// The bias at step 0 (length units per step), added to the ensemble's current.
    pub bias: [f64; 2],
    /// Standard deviation of the bias's random walk per axis and step (length units per step).
    pub walk: f64,
}

/// The true field of one run at every step `0..=len` (field units, grid order).
#[derive(Debug, Clone)]
pub struct Flow {
    cells: usize,
    /// `values[s * cells + j]`.
    values: Vec<f64>,
}

impl Flow {
    /// The truth of seed `seed` on the grid `nx x ny` of `spacing` for the builtin ensemble `b`,
    /// carried by `b.current` plus `error`, for steps `0..=len`. `source` names the scenario.
    ///
    /// # Errors
    ///
    /// The prior's errors as input errors about `source`; a true current whose model needs too
    /// many substeps (or is not finite) as an input error naming `--current-error`.
    pub fn new(
        b: &BuiltinSpec,
        (nx, ny, spacing): (usize, usize, [f64; 2]),
        error: CurrentError,
        seed: u64,
        len: usize,
        source: &str,
    ) -> Result<Self> {
        let drawn = derive(seed, Stream::Water, 0, 0);
        let first = gaussian_fields(nx, ny, spacing, 1, b.variance, b.length, drawn)
            .map_err(|e| Error::input(source, format_args!("ensemble.builtin: {e}")))?;
        let cells = first.len();
        let start = [b.current[0] + error.bias[0], b.current[1] + error.bias[1]];
        let mut current = Current::new(start, error.walk, seed, Stream::WaterCurrent);
        let mut values = Vec::with_capacity(cells * (len + 1));
        values.extend_from_slice(&first);
        let mut next = vec![0.0; cells];
        for s in 0..len {
            let c = current.step();
            let model = Model::new(nx, ny, spacing, Flowing::Uniform(c), b.diffusion).map_err(|e| {
                let why = format_args!("the true current ({}, {}) at step {s}: {e}", c[0], c[1]);
                Error::input("--current-error", why)
            })?;
            let now = &values[s * cells..(s + 1) * cells];
            model.step(now, &mut next, 1).map_err(|e| Error::internal(format_args!("the true field's step: {e}")))?;
            values.extend_from_slice(&next);
        }
        Ok(Self { cells, values })
    }

    /// The field at step `s` (`None` past the last step made).
    pub fn at(&self, s: usize) -> Option<&[f64]> {
        self.values.get(s * self.cells..(s + 1) * self.cells)
    }

    /// Bytes a flow of `cells` cells over `len` steps holds.
    pub fn bytes(cells: usize, len: usize) -> u64 {
        (cells as u64).saturating_mul(len as u64 + 1).saturating_mul(8)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec() -> BuiltinSpec {
        BuiltinSpec {
            members: 4,
            variance: 1.0,
            length: 3.0,
            seed: 1,
            current: [0.5, 0.25],
            diffusion: 0.05,
            inflation: 1.0,
            localisation: None,
            exact: false,
        }
    }

    /// Without an error the truth is the ensemble's model applied to the first field; a bias
    /// moves it differently; the same seed gives the same truth.
    #[test]
    fn the_truth_follows_the_true_current() {
        let grid = (12, 10, [1.0, 1.0]);
        let b = spec();
        let exact = Flow::new(&b, grid, CurrentError::default(), 3, 4, "s").unwrap();
        let model = Model::new(12, 10, [1.0, 1.0], Flowing::Uniform(b.current), b.diffusion).unwrap();
        let mut f = exact.at(0).unwrap().to_vec();
        for s in 1..=4 {
            let mut next = vec![0.0; f.len()];
            model.step(&f, &mut next, 1).unwrap();
            f = next;
            assert_eq!(exact.at(s).unwrap(), &f[..], "step {s}");
        }
        assert!(exact.at(5).is_none());
        let biased = Flow::new(&b, grid, CurrentError { bias: [0.3, 0.0], walk: 0.0 }, 3, 4, "s").unwrap();
        assert_eq!(biased.at(0), exact.at(0));
        assert_ne!(biased.at(4), exact.at(4));
        let again = Flow::new(&b, grid, CurrentError { bias: [0.3, 0.0], walk: 0.0 }, 3, 4, "s").unwrap();
        assert_eq!(again.values, biased.values);
        assert_ne!(Flow::new(&b, grid, CurrentError::default(), 4, 4, "s").unwrap().at(0), exact.at(0));
        let e = Flow::new(&b, grid, CurrentError { bias: [1e12, 0.0], walk: 0.0 }, 3, 4, "s").unwrap_err();
        assert!(e.to_string().starts_with("--current-error"), "{e}");
    }
}

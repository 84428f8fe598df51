//! What a mission measures, per step and over seeds (docs/math.md section 12).
//!
//! Per step ([`Row`]): the filter's weighted variance `sum_j t_j p_j` (what DAO minimises), the
//! weighted RMSE of the estimate against the truth, the consistency numbers (mean normalised
//! squared error, share within two sigma; [`dao_core::filter::Metrics`] defines all four), the
//! control effort executed so far ([`effort`]) and the evaluations of a replan made at that
//! step. Over seeds ([`Spread`]): mean, standard deviation, minimum and maximum.

use dao_core::Real;
use dao_core::dynamics::{Control, ControlWeight};
use dao_core::filter::Metrics;
use serde::Serialize;

/// The numbers of one mission step (after the measurements of that step; step 0 is the prior).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Row {
    /// Mission step `s` (`0..=T`).
    pub step: usize,
    /// `sum_j t_j p_j` (field units² times the weights' unit).
    pub weighted_variance: f64,
    /// `sqrt(sum_j t_j (fhat_j - f_j)^2 / sum_j t_j)` (field units).
    pub weighted_rmse: f64,
    /// `sqrt(mean_j (fhat_j - f_j)^2)` over every cell of the grid (field units).
    pub grid_rmse: f64,
    /// Mean over cells of `(fhat_j - f_j)^2 / p_j` (about 1 when consistent).
    pub consistency: f64,
    /// Share of cells with `|fhat_j - f_j| <= 2 sqrt(p_j)` (about 0.95 when consistent).
    pub within_two_sigma: f64,
    /// `sum 1/2 u^T Qu u` over the controls executed by every vehicle up to this step, with
    /// the scenario's `Qu` (whatever weight a strategy planned with).
    pub effort: f64,
    /// `sum 1/2 |u|^2` over the same controls: the physical effort, one unit for every
    /// strategy and vehicle.
    pub physical_effort: f64,
    /// Evaluations of `J` spent by a replan made at this step (0: none).
    pub replan_evaluations: usize,
}

impl Row {
    /// The row of step `step` from the filter's metrics, the RMSE over the grid, the effort
    /// and the physical effort so far and the evaluations of a replan made at that step.
    pub fn new<T: Real>(
        step: usize,
        m: &Metrics<T>,
        grid_rmse: f64,
        [effort, physical_effort]: [f64; 2],
        replan_evaluations: usize,
    ) -> Self {
        Self {
            step,
            weighted_variance: m.weighted_variance.as_f64(),
            weighted_rmse: m.weighted_rmse.as_f64(),
            grid_rmse,
            consistency: m.consistency.as_f64(),
            within_two_sigma: m.within_two_sigma.as_f64(),
            effort,
            physical_effort,
            replan_evaluations,
        }
    }
}

/// The running cost `1/2 u^T Qu u` of one executed control, in `f64` (the same term the planner
/// charges, [`dao_core::vehicle::Vehicle::running_cost`]).
pub fn effort<T: Real>(weight: &ControlWeight<T>, u: &Control<T>) -> f64 {
    let w = weight.map(|x| x.as_f64());
    let u = u.map(|x| x.as_f64());
    0.5 * u.dot(&(w * u))
}

/// The physical effort `1/2 |u|^2` of one executed control, in `f64`.
pub fn physical_effort<T: Real>(u: &Control<T>) -> f64 {
    0.5 * u.iter().map(|x| x.as_f64() * x.as_f64()).sum::<f64>()
}

/// Mean, spread and range of one number over seeds.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Spread {
    /// Arithmetic mean.
    pub mean: f64,
    /// Sample standard deviation (`n - 1` in the denominator; 0 for one seed).
    pub std: f64,
    /// Smallest value.
    pub min: f64,
    /// Largest value.
    pub max: f64,
}

impl Spread {
    /// The spread of `values` (all zero when empty).
    pub fn of(values: &[f64]) -> Self {
        if values.is_empty() {
            return Self { mean: 0.0, std: 0.0, min: 0.0, max: 0.0 };
        }
        let n = values.len() as f64;
        let mean = values.iter().sum::<f64>() / n;
        let var =
            if values.len() > 1 { values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0) } else { 0.0 };
        let min = values.iter().copied().fold(f64::INFINITY, f64::min);
        let max = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        Self { mean, std: var.sqrt(), min, max }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spread_and_effort_follow_their_definitions() {
        let s = Spread::of(&[1.0, 2.0, 6.0]);
        assert_eq!((s.mean, s.min, s.max), (3.0, 1.0, 6.0));
        assert!((s.std - 7.0f64.sqrt()).abs() < 1e-15);
        assert_eq!(Spread::of(&[4.0]).std, 0.0);
        let w = ControlWeight::<f64>::new(2.0, 0.5, 0.5, 1.0);
        let u = Control::new(1.0, -2.0);
        // 1/2 (2 - 2 * 0.5 * 2 + 4) = 2.
        assert_eq!(effort(&w, &u), 2.0);
        // 1/2 (1 + 4).
        assert_eq!(physical_effort(&u), 2.5);
    }
}

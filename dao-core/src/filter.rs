//! The field filter of a mission: the per-cell estimate and variance that a vehicle or a ground
//! station keeps between plans (docs/math.md section 12).
//!
//! The model is the planner's own: cells are independent (the diagonal model), each sensor
//! measures every cell with its own noise variance `r(x, z_j)` (`H = I`), so each cell carries
//! two numbers, its estimate `fhat_j` (field units) and its variance `p_j` (field units²). Both
//! live in slices the caller lends ([`Filter::new`]), one entry per cell of the grid, numbered as
//! in [`crate::grid`]. For the paper grid (101 x 101) that is 40,804 bytes per slice in `f32`.
//!
//! One mission step is [`Filter::predict`] then [`Filter::assimilate`]:
//!
//! ```text
//! predict, linear field:  fhat- = a fhat+,                   p- = a^2 p+ + w
//! predict, growing field: fhat- = g(fhat+) = a f + gamma f (1 - f / kappa),
//!                         p-    = g'(fhat+)^2 p+ + w,   g'(f) = a + gamma - 2 gamma f / kappa
//! assimilate (rho_i = 1 / r_i, information of measurement i at the cell):
//!     p+    = 1 / (1/p- + sum_i rho_i)              computed as  p+ = p- c,  c = 1 / (1 + p- rho)
//!     fhat+ = p+ (fhat- / p- + sum_i rho_i y_i)     computed as  fhat+ = c fhat- + p+ sum_i rho_i y_i
//! ```
//!
//! The computed forms are the same quantities without a division by `p-`, so `p- = 0` needs no
//! special case (`c = 1`, `p+ = 0`, `fhat+ = fhat-`). They follow the sweep's variance form
//! ([`crate::sweep`]): `a^2` is formed first, `rho` is summed from zero in the order the
//! measurements are given, and `p+ = p- * (1 / (1 + p- rho))`. The sweep itself sums the
//! cameras' information as one fraction and, for a field without process noise, runs the
//! information form (docs/math.md sections 4 and 5), so after executing a plan without
//! disturbance the filter's variances are the sweep's `p+_{K,j}` to a few units in the last
//! place: the identity of docs/math.md section 12, to rounding (tested in
//! `tests/tests/mission_filter.rs`).
//!
//! For a linear field the variances do not depend on the measured values, so
//! [`Filter::assimilate_variance`] updates them from where and when the sensors measured alone:
//! a vehicle can replan from its own and its peers' executed positions without their data.
//!
//! The model (grid, `a`, `w`, `t`, growth, fixed sensors) is read from a [`Problem`], normally
//! the mission's scenario; its prior `p0` and its growth estimate are not used after
//! [`Filter::prior`].
//!
//! Every operation checks its whole input and computes every cell's result before it writes
//! anything: on an error (a bad measurement, a length that does not match the grid, a result
//! that overflows) the filter's state is exactly what it was.

use crate::Real;
use crate::error::{Error, Location, MeasurementFault, Result, finite, non_negative};
use crate::problem::ProblemIn;
use crate::sensor::{FixedSensor, Sensor};
use crate::storage::List;
use crate::vehicle::Vehicle;

/// Where one measurement comes from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Source<T> {
    /// A sensor carried by a vehicle, at the vehicle's position at the measurement step
    /// (length units).
    Carried {
        /// The sensor's noise model.
        sensor: Sensor<T>,
        /// Where it measured from.
        position: [T; 2],
    },
    /// The fixed (routine) sensor of this index in the model problem's
    /// [`Problem::fixed_sensors`], at its own position.
    Fixed(usize),
}

/// One sensor's measurement of every cell at one step: `values[j] = y_j` (field units), one per
/// cell of the grid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measurement<'y, T> {
    /// Which sensor measured, and from where.
    pub source: Source<T>,
    /// The measured values, one per cell.
    pub values: &'y [T],
}

/// A measurement with or without its values: what the update kernel reads.
trait Observation<T> {
    fn source(&self) -> Source<T>;
    fn values(&self) -> Option<&[T]>;
}

impl<T: Copy> Observation<T> for Source<T> {
    fn source(&self) -> Source<T> {
        *self
    }
    fn values(&self) -> Option<&[T]> {
        None
    }
}

impl<T: Copy> Observation<T> for Measurement<'_, T> {
    fn source(&self) -> Source<T> {
        self.source
    }
    fn values(&self) -> Option<&[T]> {
        Some(self.values)
    }
}

/// Summary numbers of the filter against a known truth (docs/math.md section 12).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Metrics<T> {
    /// `sum_j t_j p_j` (field units² times the weights' unit): what DAO minimises.
    pub weighted_variance: T,
    /// `sqrt(sum_j t_j (fhat_j - f_j)^2 / sum_j t_j)` (field units; 0 when every `t_j = 0`).
    pub weighted_rmse: T,
    /// Mean over the cells with `p_j > 0` of `(fhat_j - f_j)^2 / p_j`: about 1 for a consistent
    /// filter (0 when no cell has `p_j > 0`).
    pub consistency: T,
    /// Share of the cells with `p_j > 0` whose error is within two standard deviations,
    /// `|fhat_j - f_j| <= 2 sqrt(p_j)`: about 0.95 for a consistent filter.
    pub within_two_sigma: T,
    /// Number of cells with `p_j > 0` (those the last two numbers are taken over).
    pub cells: usize,
}

/// The per-cell estimate and variance of the field, in slices lent for `'s`.
#[derive(Debug, PartialEq)]
pub struct Filter<'s, T> {
    estimate: &'s mut [T],
    variance: &'s mut [T],
}

impl<'s, T: Real> Filter<'s, T> {
    /// A filter whose state is the given slices as they are: `estimate[j]` (field units, finite)
    /// and `variance[j]` (field units², finite and `>= 0`), one entry per cell, the same length.
    ///
    /// # Errors
    ///
    /// [`Error::SizeMismatch`] at `filter.variance` if the lengths differ; [`Error::NonFinite`]
    /// or [`Error::Negative`] naming the first bad entry (`filter.estimate[j]`,
    /// `filter.variance[j]`).
    pub fn new(estimate: &'s mut [T], variance: &'s mut [T]) -> Result<Self> {
        if estimate.len() != variance.len() {
            let at = Location::field("filter.variance");
            return Err(Error::SizeMismatch { at, expected: estimate.len(), got: variance.len() });
        }
        for (j, v) in estimate.iter().enumerate() {
            finite(Location::field("filter.estimate").at(j), *v)?;
        }
        for (j, v) in variance.iter().enumerate() {
            non_negative(Location::field("filter.variance").at(j), *v)?;
        }
        Ok(Self { estimate, variance })
    }

    /// A filter at the prior of `model`: `variance[j] = p0_j`, and `estimate[j]` the growth
    /// estimate `fhat_0` of a growing field, or 0 for a linear field (whose prior mean the
    /// planning problem does not carry; write it into `estimate` and use [`Filter::new`] if it
    /// is not 0).
    ///
    /// # Errors
    ///
    /// [`Error::Invalid`] at `filter.model` if the model holds only some cells' data
    /// ([`crate::field::CellValue::Held`]);
    /// [`Error::SizeMismatch`] at `filter.estimate` or `filter.variance` if a slice does not
    /// have one entry per cell of the model's grid (then nothing is written).
    pub fn prior<V: List<Vehicle<T>>>(
        model: &ProblemIn<'_, T, V>,
        estimate: &'s mut [T],
        variance: &'s mut [T],
    ) -> Result<Self> {
        let cells = model.grid().cells();
        for (name, len) in [("filter.estimate", estimate.len()), ("filter.variance", variance.len())] {
            if len != cells {
                return Err(Error::SizeMismatch { at: Location::field(name), expected: cells, got: len });
            }
        }
        holds_every_cell(model)?;
        for (j, (e, p)) in estimate.iter_mut().zip(variance.iter_mut()).enumerate() {
            let z = model.grid().position(j);
            *p = model.field().p0.value(j, z);
            *e = model.growth().map_or(T::ZERO, |g| g.estimate.value(j, z));
        }
        Ok(Self { estimate, variance })
    }

    /// Number of cells.
    pub fn cells(&self) -> usize {
        self.variance.len()
    }

    /// The estimate `fhat_j` per cell (field units).
    pub fn estimate(&self) -> &[T] {
        self.estimate
    }

    /// The variance `p_j` per cell (field units²).
    pub fn variance(&self) -> &[T] {
        self.variance
    }

    /// Advances the state one step through the field's dynamics (the module docs give the
    /// formulas): a linear field with its `a_j`, a growing field with the logistic map and its
    /// slope at the present estimate (the extended Kalman filter's linearisation).
    ///
    /// # Errors
    ///
    /// [`Error::Invalid`] at `filter.model` if the model holds only some cells' data
    /// ([`crate::field::CellValue::Held`]);
    /// [`Error::SizeMismatch`] at `filter.variance` if the model's grid has another number of
    /// cells; [`Error::NonFiniteResult`] (stage `"filter prediction"`) if a result overflows.
    /// The state is unchanged on error.
    pub fn predict<V: List<Vehicle<T>>>(&mut self, model: &ProblemIn<'_, T, V>) -> Result<()> {
        self.check_model(model)?;
        for j in 0..self.cells() {
            let (e, p) = self.predicted(model, j);
            if !(e.is_finite() && p.is_finite()) {
                return Err(Error::NonFiniteResult { stage: "filter prediction" });
            }
        }
        for j in 0..self.cells() {
            let (e, p) = self.predicted(model, j);
            self.set(j, e, p);
        }
        Ok(())
    }

    /// Assimilates one step's measurements (any mix of carried and fixed sensors, each of every
    /// cell; the module docs give the formulas). An empty list leaves the state unchanged.
    ///
    /// # Errors
    ///
    /// [`Error::Invalid`] at `filter.model` if the model holds only some cells' data
    /// ([`crate::field::CellValue::Held`]);
    /// [`Error::SizeMismatch`] at `filter.variance` if the model's grid has another number of
    /// cells; [`Error::Measurement`] naming the first bad measurement (a non-finite value as
    /// `measurements[i][j]`, a values length other than the number of cells, an unknown fixed
    /// sensor, a non-finite position or an invalid carried sensor);
    /// [`Error::NonFiniteResult`] (stage `"filter update"`) if a result overflows. The state is
    /// unchanged on error.
    pub fn assimilate<V: List<Vehicle<T>>>(
        &mut self,
        model: &ProblemIn<'_, T, V>,
        measurements: &[Measurement<'_, T>],
    ) -> Result<()> {
        self.update(model, measurements)
    }

    /// Assimilates where and when the sensors of one step measured, without their values: the
    /// variances become what [`Filter::assimilate`] would make them; the estimate keeps its
    /// predicted value (it is not the posterior mean then). For a linear field the variances
    /// never depend on the values, so this is all a vehicle needs to replan.
    ///
    /// # Errors
    ///
    /// As [`Filter::assimilate`], without the value checks. The state is unchanged on error.
    pub fn assimilate_variance<V: List<Vehicle<T>>>(
        &mut self,
        model: &ProblemIn<'_, T, V>,
        sources: &[Source<T>],
    ) -> Result<()> {
        self.update(model, sources)
    }

    /// `sum_j t_j p_j` with the model's target weights `t`, summed in cell order: the filter's
    /// weighted variance, the trace term a plan predicts for `F = K`.
    ///
    /// # Errors
    ///
    /// [`Error::Invalid`] at `filter.model` if the model holds only some cells' data
    /// ([`crate::field::CellValue::Held`]);
    /// [`Error::SizeMismatch`] at `filter.variance` if the model's grid has another number of
    /// cells.
    pub fn weighted_variance<V: List<Vehicle<T>>>(&self, model: &ProblemIn<'_, T, V>) -> Result<T> {
        self.check_model(model)?;
        let mut sum = T::ZERO;
        for (j, p) in self.variance.iter().enumerate() {
            let t = model.field().t.value(j, model.grid().position(j));
            sum += t * *p;
        }
        Ok(sum)
    }

    /// The summary numbers of [`Metrics`] against the true field `truth` (one value per cell,
    /// field units; a simulation knows it, a vehicle does not).
    ///
    /// # Errors
    ///
    /// [`Error::Invalid`] at `filter.model` if the model holds only some cells' data
    /// ([`crate::field::CellValue::Held`]);
    /// [`Error::SizeMismatch`] at `filter.variance` (model) or `metrics.truth` (truth) on a
    /// length other than the number of cells; [`Error::NonFinite`] at `metrics.truth[j]`.
    pub fn metrics<V: List<Vehicle<T>>>(&self, model: &ProblemIn<'_, T, V>, truth: &[T]) -> Result<Metrics<T>> {
        self.check_model(model)?;
        if truth.len() != self.cells() {
            let at = Location::field("metrics.truth");
            return Err(Error::SizeMismatch { at, expected: self.cells(), got: truth.len() });
        }
        let (mut wv, mut we, mut wt, mut nees, mut inside, mut cells) =
            (T::ZERO, T::ZERO, T::ZERO, T::ZERO, T::ZERO, 0usize);
        let two = T::of_f64(2.0);
        for (j, ((e, p), f)) in self.estimate.iter().zip(self.variance.iter()).zip(truth).enumerate() {
            finite(Location::field("metrics.truth").at(j), *f)?;
            let t = model.field().t.value(j, model.grid().position(j));
            let err = *e - *f;
            wv += t * *p;
            we += t * err * err;
            wt += t;
            if *p > T::ZERO {
                cells += 1;
                nees += err * err / *p;
                if err.abs() <= two * p.sqrt() {
                    inside += T::ONE;
                }
            }
        }
        let rmse = if wt > T::ZERO { (we / wt).sqrt() } else { T::ZERO };
        let n = T::of_usize(cells.max(1));
        Ok(Metrics {
            weighted_variance: wv,
            weighted_rmse: rmse,
            consistency: nees / n,
            within_two_sigma: inside / n,
            cells,
        })
    }

    /// Checks that `model`'s grid has as many cells as the filter, and that the model holds
    /// every cell's data.
    fn check_model<V: List<Vehicle<T>>>(&self, model: &ProblemIn<'_, T, V>) -> Result<()> {
        let cells = model.grid().cells();
        if cells != self.cells() {
            return Err(Error::SizeMismatch {
                at: Location::field("filter.variance"),
                expected: cells,
                got: self.cells(),
            });
        }
        holds_every_cell(model)
    }

    /// The checked update shared by [`Self::assimilate`] and [`Self::assimilate_variance`].
    fn update<O: Observation<T>, V: List<Vehicle<T>>>(
        &mut self,
        model: &ProblemIn<'_, T, V>,
        observations: &[O],
    ) -> Result<()> {
        self.check_model(model)?;
        let cells = self.cells();
        for (index, o) in observations.iter().enumerate() {
            let fault = |fault| Error::Measurement { index, fault };
            check_source(model.fixed_sensors(), o.source()).map_err(fault)?;
            if let Some(values) = o.values() {
                if values.len() != cells {
                    return Err(fault(MeasurementFault::Length { expected: cells, got: values.len() }));
                }
                if let Some((cell, v)) = values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                    return Err(fault(MeasurementFault::Value { cell, value: v.as_f64() }));
                }
            }
        }
        if observations.is_empty() {
            return Ok(());
        }
        for j in 0..cells {
            let (e, p) = self.updated(model, observations, j);
            if !(e.is_finite() && p.is_finite()) {
                return Err(Error::NonFiniteResult { stage: "filter update" });
            }
        }
        for j in 0..cells {
            let (e, p) = self.updated(model, observations, j);
            self.set(j, e, p);
        }
        Ok(())
    }

    /// The predicted `(fhat-, p-)` of cell `j`.
    #[inline]
    fn predicted<V: List<Vehicle<T>>>(&self, model: &ProblemIn<'_, T, V>, j: usize) -> (T, T) {
        let (f, p) = self.at(j);
        let z = model.grid().position(j);
        let a = model.field().a.value(j, z);
        let w = model.field().w.value(j, z);
        match model.growth() {
            None => {
                let a2 = a * a;
                (a * f, a2 * p + w)
            }
            Some(g) => {
                let (gamma, kappa, two) = (g.gamma, g.kappa, T::of_f64(2.0));
                // The same expressions as the sweep's linearisation.
                let lin = a + gamma - two * gamma * f / kappa;
                let a2 = lin * lin;
                (a * f + gamma * f * (T::ONE - f / kappa), a2 * p + w)
            }
        }
    }

    /// The assimilated `(fhat+, p+)` of cell `j`.
    #[inline]
    fn updated<O: Observation<T>, V: List<Vehicle<T>>>(
        &self,
        model: &ProblemIn<'_, T, V>,
        observations: &[O],
        j: usize,
    ) -> (T, T) {
        let (f, prior) = self.at(j);
        let z = model.grid().position(j);
        let mut rho = T::ZERO;
        let mut ry = T::ZERO;
        let mut data = false;
        for o in observations {
            let Some((sensor, pos)) = locate(model.fixed_sensors(), o.source()) else { continue };
            let dx = pos[0] - z[0];
            let dy = pos[1] - z[1];
            let phi = sensor.information(dx * dx + dy * dy);
            rho += phi;
            if let Some(values) = o.values() {
                data = true;
                ry += phi * values.get(j).copied().unwrap_or(T::ZERO);
            }
        }
        let c = T::ONE / (T::ONE + prior * rho);
        let post = prior * c;
        let estimate = if data { c * f + post * ry } else { f };
        (estimate, post)
    }

    /// `(fhat_j, p_j)` (zero past the end, which the callers never reach).
    #[inline]
    fn at(&self, j: usize) -> (T, T) {
        (self.estimate.get(j).copied().unwrap_or(T::ZERO), self.variance.get(j).copied().unwrap_or(T::ZERO))
    }

    /// Writes cell `j`'s state.
    #[inline]
    fn set(&mut self, j: usize, estimate: T, variance: T) {
        if let (Some(e), Some(p)) = (self.estimate.get_mut(j), self.variance.get_mut(j)) {
            *e = estimate;
            *p = variance;
        }
    }
}

/// The filter runs over every cell: a model that holds only some cells' data
/// ([`crate::field::CellValue::Held`]) is refused.
fn holds_every_cell<T: Real, V: List<Vehicle<T>>>(model: &ProblemIn<'_, T, V>) -> Result<()> {
    if model.held() == (0..model.grid().cells()) {
        Ok(())
    } else {
        Err(Error::Invalid {
            at: Location::field("filter.model"),
            rule: "must hold every cell's data (no CellValue::Held)",
        })
    }
}

/// The sensor and position of a checked source (`None` for an unknown fixed sensor, which the
/// checks have ruled out).
#[inline]
fn locate<T: Real>(fixed: &[FixedSensor<T>], source: Source<T>) -> Option<(Sensor<T>, [T; 2])> {
    match source {
        Source::Carried { sensor, position } => Some((sensor, position)),
        Source::Fixed(k) => fixed.get(k).map(|f| (f.sensor, f.position)),
    }
}

/// Checks one source against the model's fixed sensors.
fn check_source<T: Real>(fixed: &[FixedSensor<T>], source: Source<T>) -> core::result::Result<(), MeasurementFault> {
    match source {
        Source::Fixed(sensor) if sensor >= fixed.len() => {
            Err(MeasurementFault::UnknownFixedSensor { sensor, count: fixed.len() })
        }
        Source::Fixed(_) => Ok(()),
        Source::Carried { sensor, position } => {
            if let Some((axis, v)) = position.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                return Err(MeasurementFault::Position { axis, value: v.as_f64() });
            }
            sensor.validate(Location::field("sensor")).map_err(|e| match e {
                Error::NonFinite { at, value } | Error::NotPositive { at, value } | Error::Negative { at, value } => {
                    MeasurementFault::Sensor { parameter: at.name, value }
                }
                _ => MeasurementFault::Sensor { parameter: "sensor", value: f64::NAN },
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::field::{CellValue, Field, Growth};
    use crate::grid::Grid;
    use crate::problem::Problem;
    use crate::sensor::Schedule;
    use heapless::Vec;

    type P = Problem<'static, f64, 2>;

    fn model(a: f64, w: f64) -> P {
        let grid = Grid::new(4, 3, [0.0, 0.0], [1.0, 2.0]).unwrap();
        let field = Field {
            a: CellValue::Uniform(a),
            w: CellValue::Uniform(w),
            p0: CellValue::Uniform(2.0),
            t: CellValue::Uniform(0.5),
        };
        let fixed =
            FixedSensor { position: [1.5, 2.0], sensor: Sensor::camera(0.4, 0.1), schedule: Schedule::default() };
        Problem::new(grid, field, 3, 3, Vec::new())
            .unwrap()
            .with_fixed_sensors(Vec::from_slice(&[fixed]).unwrap())
            .unwrap()
    }

    #[test]
    fn one_cell_update_is_the_scalar_kalman_update() {
        let m = model(1.0, 0.0);
        let (mut e, mut p) = ([1.0; 12], [2.0; 12]);
        let mut filter = Filter::new(&mut e, &mut p).unwrap();
        let sensor = Sensor::camera(0.2, 0.05);
        let y = [3.0; 12];
        filter
            .assimilate(&m, &[Measurement { source: Source::Carried { sensor, position: [0.0, 0.0] }, values: &y }])
            .unwrap();
        // Cell 0 sits at the sensor: r = 0.1 * 0.05 = 0.005.
        let r = 0.2 / 2.0 * 0.05;
        let gain = 2.0 / (2.0 + r);
        assert!((filter.variance()[0] - 2.0 * r / (2.0 + r)).abs() < 1e-15);
        assert!((filter.estimate()[0] - (1.0 + gain * 2.0)).abs() < 1e-13);
        // Cell 11 sits at (3, 4): r = 0.1 * (25 + 0.05).
        let r = 0.1 * 25.05;
        assert!((filter.variance()[11] - 2.0 * r / (2.0 + r)).abs() < 1e-15);
    }

    #[test]
    fn zero_prior_variance_keeps_the_estimate() {
        let m = model(1.0, 0.0);
        let (mut e, mut p) = ([4.0; 12], [0.0; 12]);
        let mut filter = Filter::new(&mut e, &mut p).unwrap();
        let y = [-7.0; 12];
        filter.assimilate(&m, &[Measurement { source: Source::Fixed(0), values: &y }]).unwrap();
        assert!(filter.variance().iter().all(|p| *p == 0.0));
        assert!(filter.estimate().iter().all(|e| *e == 4.0));
    }

    #[test]
    fn predict_linear_and_growing() {
        let m = model(1.5, 0.25);
        let (mut e, mut p) = ([2.0; 12], [1.0; 12]);
        let mut filter = Filter::new(&mut e, &mut p).unwrap();
        filter.predict(&m).unwrap();
        assert_eq!((filter.estimate()[3], filter.variance()[3]), (3.0, 2.25 + 0.25));

        let growth = Growth { gamma: 0.1, kappa: 10.0, estimate: CellValue::Uniform(2.0) };
        let g = model(1.0, 0.0).with_growth(growth).unwrap();
        let (mut e, mut p) = ([0.0; 12], [0.0; 12]);
        let mut filter = Filter::prior(&g, &mut e, &mut p).unwrap();
        assert_eq!((filter.estimate()[5], filter.variance()[5]), (2.0, 2.0));
        filter.predict(&g).unwrap();
        // g(2) = 2 + 0.1 * 2 * 0.8 = 2.16, g'(2) = 1 + 0.1 - 0.04 = 1.06.
        assert!((filter.estimate()[5] - 2.16).abs() < 1e-15);
        assert!((filter.variance()[5] - 1.06f64 * 1.06 * 2.0).abs() < 1e-14);
    }

    #[test]
    fn variance_only_update_matches_the_full_one() {
        let m = model(1.0, 0.0);
        let sensor = Sensor::probe(0.3, 1.5);
        let sources = [Source::Carried { sensor, position: [2.0, 1.0] }, Source::Fixed(0)];
        let y = [1.0; 12];
        let measurements = sources.map(|source| Measurement { source, values: &y });
        let (mut e1, mut p1, mut e2, mut p2) = ([0.5; 12], [1.5; 12], [0.5; 12], [1.5; 12]);
        let mut full = Filter::new(&mut e1, &mut p1).unwrap();
        let mut only = Filter::new(&mut e2, &mut p2).unwrap();
        full.assimilate(&m, &measurements).unwrap();
        only.assimilate_variance(&m, &sources).unwrap();
        assert_eq!(full.variance(), only.variance());
        assert!(only.estimate().iter().all(|e| *e == 0.5));
        assert!(full.estimate().iter().all(|e| *e > 0.5));
    }

    #[test]
    fn bad_input_names_it_and_changes_nothing() {
        let m = model(1.0, 0.0);
        let (mut e, mut p) = ([0.5; 12], [1.5; 12]);
        let mut filter = Filter::new(&mut e, &mut p).unwrap();
        let good = [1.0; 12];
        let mut bad = [1.0; 12];
        bad[7] = f64::NAN;
        let sensor = Sensor::camera(0.1, 0.01);
        let carried = Source::Carried { sensor, position: [1.0, 1.0] };
        let list =
            [Measurement { source: carried, values: &good }, Measurement { source: Source::Fixed(0), values: &bad }];
        let err = filter.assimilate(&m, &list).unwrap_err();
        assert!(matches!(err, Error::Measurement { index: 1, fault: MeasurementFault::Value { cell: 7, .. } }));
        let list = [Measurement { source: Source::Fixed(3), values: &good }];
        let err = filter.assimilate(&m, &list).unwrap_err();
        assert_eq!(
            err,
            Error::Measurement { index: 0, fault: MeasurementFault::UnknownFixedSensor { sensor: 3, count: 1 } }
        );
        let list = [Measurement { source: carried, values: &good[..11] }];
        assert!(matches!(
            filter.assimilate(&m, &list),
            Err(Error::Measurement { fault: MeasurementFault::Length { .. }, .. })
        ));
        let bad_sensor = Source::Carried { sensor: Sensor::camera(-1.0, 0.01), position: [0.0, 0.0] };
        let err = filter.assimilate_variance(&m, &[carried, bad_sensor]).unwrap_err();
        assert_eq!(
            err,
            Error::Measurement { index: 1, fault: MeasurementFault::Sensor { parameter: "sensor.beta", value: -1.0 } }
        );
        assert_eq!(filter.estimate(), &[0.5; 12]);
        assert_eq!(filter.variance(), &[1.5; 12]);
        let mut short = [0.0; 3];
        let mut shortp = [0.0; 3];
        assert!(Filter::prior(&m, &mut short, &mut shortp).is_err());
        assert!(Filter::new(&mut [0.0; 2][..], &mut [-1.0, 0.0][..]).is_err());
    }

    #[test]
    fn metrics_follow_their_definitions() {
        let m = model(1.0, 0.0);
        let (mut e, mut p) = ([1.0; 12], [4.0; 12]);
        p[0] = 0.0;
        let filter = Filter::new(&mut e, &mut p).unwrap();
        let mut truth = [1.0; 12];
        truth[1] = 6.0; // error -5 against sigma 2: outside
        truth[2] = 0.0; // error 1: inside
        let metrics = filter.metrics(&m, &truth).unwrap();
        assert_eq!(metrics.cells, 11);
        assert!((metrics.weighted_variance - 0.5 * 44.0).abs() < 1e-12);
        assert!((metrics.weighted_rmse - (26.0f64 / 12.0).sqrt()).abs() < 1e-12);
        assert!((metrics.consistency - (25.0 / 4.0 + 1.0 / 4.0) / 11.0).abs() < 1e-12);
        assert!((metrics.within_two_sigma - 10.0 / 11.0).abs() < 1e-12);
        assert_eq!(filter.weighted_variance(&m).unwrap(), metrics.weighted_variance);
    }
}

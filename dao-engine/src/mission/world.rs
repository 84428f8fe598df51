//! The world a mission flies through and what the filter knows of it, in one of two kinds:
//!
//! - [`World::Still`]: the diagonal field ([`crate::mission::truth::Truth`]: every cell on its
//!   own, `f_{k+1} = a f_k + noise`) and the per-cell Kalman filter of dao-core;
//! - [`World::Moving`]: an ensemble mission: the true field carried by the true current
//!   ([`crate::mission::flow::Flow`]) and an ensemble filter ([`EnsembleFilter`]: the ETKF, or
//!   the LETKF with the scenario's localisation radius) whose members the ensemble's own model
//!   (and multiplicative inflation) carries. Its initial ensemble is drawn fresh for every seed
//!   ([`Stream::Members`]), or is the prior's exact factor for an `exact` builtin ensemble.
//!
//! Both give the pilots a per-cell view ([`World::knowledge`]: for the moving world the
//! ensemble's mean and spread, which is what the diagonal planner and the greedy baseline are
//! fed) and both score every step into a [`Row`]. The moving world's row is about the forecast
//! that a plan optimises: the analysis run `F - K` steps ahead with the ensemble's model, its
//! weighted variance `sum_j t_j var_j` against the truth at that step (target RMSE, grid RMSE,
//! consistency), since `F - K` is how far past its last measurement each plan is verified.

use dao_core::Real;
use dao_core::filter::{Filter, Measurement, Metrics, Source};
use dao_core::sensor::Sensor;
use dao_ensemble::filter::{EnsembleFilter, Observations};
use dao_ensemble::{Current as Flowing, Model, covariance_factor, gaussian_prior};
use rand_distr::{Distribution, StandardNormal};

use crate::capacity::HostProblem;
use crate::error::{Error, InFile, Result};
use crate::format::ensemble::{BuiltinSpec, EnsembleSpec};
use crate::mission::Setup;
use crate::mission::flow::Flow;
use crate::mission::metrics::Row;
use crate::mission::truth::{Stream, Truth, derive, generator, measure};

/// One sensor that measures at a step: its source id (a vehicle's index, or
/// [`crate::mission::truth::FIXED_ID`] plus a fixed sensor's), its model (`f64`) and where it is
/// (length units).
pub type Seen = (u64, Sensor<f64>, [f64; 2]);

/// The diagonal world and its per-cell filter.
#[derive(Debug)]
pub struct Still<T> {
    estimate: Vec<T>,
    variance: Vec<T>,
    truth: Truth,
}

/// The moving world and its ensemble filter (see the module docs).
#[derive(Debug)]
pub struct Moving<T> {
    filter: EnsembleFilter,
    flow: Flow,
    model: Model,
    inflation: f64,
    radius: Option<f64>,
    positions: Vec<[f64; 2]>,
    lead: usize,
    step: usize,
    /// The ensemble's mean and spread, rounded to `T` (what the pilots see).
    estimate: Vec<T>,
    variance: Vec<T>,
}

/// The world of one run and the filter's knowledge of it.
#[derive(Debug)]
pub enum World<T> {
    /// A field at rest, per cell.
    Still(Box<Still<T>>),
    /// A field that moves, known through an ensemble.
    Moving(Box<Moving<T>>),
}

/// The builtin ensemble of an ensemble mission, or the error that names why there is none.
///
/// # Errors
///
/// An input error about `source` for a file ensemble (a mission draws its truths from the
/// builtin prior and model, which a file does not give).
pub fn builtin<'s>(spec: &'s EnsembleSpec, source: &str) -> Result<&'s BuiltinSpec> {
    match spec {
        EnsembleSpec::Builtin(b) => Ok(b),
        EnsembleSpec::File(_) => Err(Error::input(
            source,
            "ensemble.file: a mission draws its truths from the ensemble's prior and moves them with its model, \
             which dao knows only for a builtin ensemble",
        )),
    }
}

/// The ensemble's own field model (its current and diffusion).
///
/// # Errors
///
/// The model's errors, as input errors about `source`.
pub fn ensemble_model(b: &BuiltinSpec, grid: &dao_core::scenario::GridSpec, source: &str) -> Result<Model> {
    let (nx, ny) = (grid.nx as usize, grid.ny as usize);
    Model::new(nx, ny, grid.spacing, Flowing::Uniform(b.current), b.diffusion)
        .map_err(|e| Error::input(source, format_args!("ensemble.builtin: {e}")))
}

impl<T: Real> World<T> {
    /// The world of seed `seed`: [`World::Moving`] when the setup has an ensemble, otherwise
    /// [`World::Still`]; `base` is the scenario in `T`, `model` in `f64`.
    ///
    /// # Errors
    ///
    /// The prior's, the model's and the filter's errors, about the scenario.
    pub fn new(setup: &Setup, base: &HostProblem<'_, T>, model: &HostProblem<'_, f64>, seed: u64) -> Result<Self> {
        let source = setup.source.as_str();
        let Some(spec) = &setup.ensemble else {
            let (mut estimate, mut variance) = (vec![T::ZERO; base.grid().cells()], vec![T::ZERO; base.grid().cells()]);
            Filter::prior(base, &mut estimate, &mut variance).in_file(source)?;
            let truth = Truth::new(model, seed).in_file(source)?;
            return Ok(World::Still(Box::new(Still { estimate, variance, truth })));
        };
        let b = builtin(spec, source)?;
        let g = &setup.scenario.grid;
        let (nx, ny) = (g.nx as usize, g.ny as usize);
        let lead = base.forecast() - base.steps();
        let o = &setup.options;
        let flow = Flow::new(b, (nx, ny, g.spacing), o.current_error, seed, o.steps + lead, source)?;
        let fail = |e: dao_ensemble::Error| Error::input(source, format_args!("ensemble.builtin: {e}"));
        let (z0, members) = if b.exact {
            covariance_factor(nx, ny, g.spacing, b.variance, b.length).map_err(fail)?
        } else {
            let drawn = derive(seed, Stream::Members, 0, 0);
            let z0 = gaussian_prior::<f64>(nx, ny, g.spacing, b.members, b.variance, b.length, drawn).map_err(fail)?;
            (z0, b.members)
        };
        let cells = nx * ny;
        let filter = EnsembleFilter::new(vec![0.0; cells], z0, members).map_err(fail)?;
        let positions = (0..cells).map(|j| model.grid().position(j)).collect();
        let mut moving = Moving {
            filter,
            flow,
            model: ensemble_model(b, g, source)?,
            inflation: b.inflation,
            radius: spec.radius(),
            positions,
            lead,
            step: 0,
            estimate: Vec::new(),
            variance: Vec::new(),
        };
        moving.show();
        Ok(World::Moving(Box::new(moving)))
    }

    /// What the pilots read: the per-cell filter (for the moving world, the ensemble's mean and
    /// spread) and the ensemble filter, if any.
    ///
    /// # Errors
    ///
    /// A per-cell state the core refuses (a non-finite mean or spread).
    pub fn knowledge(&mut self) -> Result<(Filter<'_, T>, Option<&EnsembleFilter>)> {
        match self {
            World::Still(s) => Ok((Filter::new(&mut s.estimate, &mut s.variance).in_file("mission filter")?, None)),
            World::Moving(m) => {
                let filter = Filter::new(&mut m.estimate, &mut m.variance).in_file("ensemble filter")?;
                Ok((filter, Some(&m.filter)))
            }
        }
    }

    /// One step: the truth moves on, the filter forecasts.
    ///
    /// # Errors
    ///
    /// The filter's errors.
    pub fn advance(&mut self, base: &HostProblem<'_, T>) -> Result<()> {
        match self {
            World::Still(s) => {
                s.truth.advance();
                Filter::new(&mut s.estimate, &mut s.variance)
                    .and_then(|mut f| f.predict(base))
                    .in_file("mission filter")
            }
            World::Moving(m) => {
                m.step += 1;
                m.filter.predict(&m.model, m.inflation).map_err(ensemble_error)?;
                m.show();
                Ok(())
            }
        }
    }

    /// The truth now (field units, grid order).
    pub fn truth(&self) -> &[f64] {
        match self {
            World::Still(s) => s.truth.values(),
            World::Moving(m) => m.flow.at(m.step).unwrap_or(&[]),
        }
    }

    /// The measurements of step `at` of seed `seed` by `seen` (the same order as `sources`, the
    /// core's view of the same sensors), assimilated; the values each measured (rounded to `T`,
    /// in the order of `seen`) for the diagonal world, none for the moving one (its
    /// measurements are drawn in information form).
    ///
    /// # Errors
    ///
    /// The filter's errors.
    pub fn assimilate(
        &mut self,
        base: &HostProblem<'_, T>,
        model: &HostProblem<'_, f64>,
        (seed, at): (u64, usize),
        seen: &[Seen],
        sources: &[Source<T>],
    ) -> Result<Vec<Vec<f64>>> {
        let grid = *model.grid();
        let cells = || (0..grid.cells()).map(|j| grid.position(j));
        match self {
            World::Still(s) => {
                let truth = s.truth.values();
                let values: Vec<Vec<T>> = seen
                    .iter()
                    .map(|(id, sensor, pos)| {
                        measure(seed, at, *id, sensor, *pos, truth, cells()).into_iter().map(T::of_f64).collect()
                    })
                    .collect();
                let measurements: Vec<Measurement<'_, T>> =
                    sources.iter().zip(&values).map(|(source, v)| Measurement { source: *source, values: v }).collect();
                Filter::new(&mut s.estimate, &mut s.variance)
                    .and_then(|mut f| f.assimilate(base, &measurements))
                    .in_file("mission filter")?;
                Ok(values.iter().map(|v| v.iter().map(|x| x.as_f64()).collect()).collect())
            }
            World::Moving(m) => {
                let n = grid.cells();
                let (mut information, mut weighted) = (vec![0.0; n], vec![0.0; n]);
                let truth = m.flow.at(at).unwrap_or(&[]);
                for (id, sensor, pos) in seen {
                    // The same draws as `measure`: y = f + sqrt(r) nu, entered as
                    // phi y = phi f + sqrt(phi) nu (finite where r is not).
                    let mut rng = generator(seed, Stream::Noise, at as u64, *id);
                    for (j, (f, z)) in truth.iter().zip(cells()).enumerate() {
                        let (dx, dy) = (pos[0] - z[0], pos[1] - z[1]);
                        let phi = sensor.information(dx * dx + dy * dy);
                        let nu: f64 = StandardNormal.sample(&mut rng);
                        information[j] += phi;
                        weighted[j] += phi * f + phi.sqrt() * nu;
                    }
                }
                let obs = Observations { information: &information, weighted: &weighted };
                match m.radius {
                    Some(r) => m.filter.assimilate_local(&obs, &m.positions, r),
                    None => m.filter.assimilate(&obs),
                }
                .map_err(ensemble_error)?;
                m.show();
                Ok(Vec::new())
            }
        }
    }

    /// The row of step `at` with the effort and physical effort so far.
    ///
    /// # Errors
    ///
    /// The filter's errors.
    pub fn row(&self, base: &HostProblem<'_, T>, at: usize, effort: [f64; 2]) -> Result<Row> {
        let (estimate, variance, truth): (Vec<T>, Vec<T>, &[f64]) = match self {
            World::Still(s) => (s.estimate.clone(), s.variance.clone(), s.truth.values()),
            World::Moving(m) => {
                let (mean, spread) = m.filter.forecast(&m.model, m.inflation, m.lead).map_err(ensemble_error)?;
                let truth = m.flow.at(at + m.lead).unwrap_or(&[]);
                (mean.into_iter().map(T::of_f64).collect(), spread.into_iter().map(T::of_f64).collect(), truth)
            }
        };
        let (mut e, mut p) = (estimate, variance);
        let filter = Filter::new(&mut e, &mut p).in_file("mission filter")?;
        let truth_t: Vec<T> = truth.iter().map(|v| T::of_f64(*v)).collect();
        let metrics: Metrics<T> = filter.metrics(base, &truth_t).in_file("mission filter")?;
        let squared: f64 = e.iter().zip(truth).map(|(e, f)| (e.as_f64() - f).powi(2)).sum();
        let rmse = (squared / truth.len().max(1) as f64).sqrt();
        Ok(Row::new(at, &metrics, rmse, effort, 0))
    }

    /// The filter's variance per cell now (the ensemble's spread).
    pub fn variance(&self) -> Vec<f64> {
        match self {
            World::Still(s) => s.variance.iter().map(|v| v.as_f64()).collect(),
            World::Moving(m) => m.variance.iter().map(|v| v.as_f64()).collect(),
        }
    }

    /// The filter's estimate per cell now (the ensemble's mean).
    pub fn estimate(&self) -> Vec<f64> {
        let estimate = match self {
            World::Still(s) => &s.estimate,
            World::Moving(m) => &m.estimate,
        };
        estimate.iter().map(|e| e.as_f64()).collect()
    }

    /// `|fhat_j - f_j|` per cell now.
    pub fn error(&self) -> Vec<f64> {
        self.estimate().iter().zip(self.truth()).map(|(e, f)| (e - f).abs()).collect()
    }
}

impl<T: Real> Moving<T> {
    /// Rounds the ensemble's mean and spread into the pilots' view.
    fn show(&mut self) {
        self.estimate = self.filter.mean().iter().map(|v| T::of_f64(*v)).collect();
        self.variance = self.filter.variance().into_iter().map(T::of_f64).collect();
    }
}

/// An ensemble filter's error, as an input error about the mission's filter.
fn ensemble_error(e: dao_ensemble::Error) -> Error {
    Error::input("ensemble filter", e)
}

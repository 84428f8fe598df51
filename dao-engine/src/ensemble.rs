//! Evaluating and planning a scenario over an ensemble factor (a field that moves), with the
//! [`dao_ensemble`] engine at the host's capacities.
//!
//! The scenario is loaded exactly as for the diagonal path (its field contributes only the
//! target weights `t`; `w` must be 0, `a` and `p0` are not used), the factor `E_1..E_K`, `E_F`
//! is made once ([`Members::build`]: the built-in prior and advection-diffusion model, or a
//! NetCDF file with the `netcdf` feature), and dao-core's planner runs on
//! [`dao_ensemble::Ensemble`] as its evaluator. A plan is written in the ordinary plan-file
//! format; [`EnsembleRun`] also keeps the three maps the `plan --picture` figure draws.

use std::path::Path;
use std::time::Duration;

use dao_core::Real;
use dao_core::error::Short;
use dao_core::optimize::Silent;
use dao_core::plan::Evaluator;
use dao_core::scenario::GridSpec;
use dao_ensemble::{
    Current, Ensemble, Factor, Maps, Model, Shared, Source, Split, covariance_factor, ensemble_variance, free_forecast,
    gaussian_prior, kernel_radius, substeps_needed,
};
use serde::Serialize;

use crate::capacity::{Grown, HostControls, HostLoaded, HostProblem, HostWorkspace, PLAN_PAIRS};
use crate::error::{Error, InFile, Result};
use crate::footprint::{Allowance, Count, product};
use crate::format::controls_file::{self, ControlShape};
use crate::format::ensemble::{BuiltinSpec, EnsembleSpec, FileSpec};
use crate::plan::{HostSearch, Limits, Planned, plan_file};
use crate::session::{Evaluation, Precision, waypoints};
use crate::watch::Watch;

/// The band sensitivities the ensemble engine sums, at the host's capacities.
pub type HostPartial<T> = dao_core::sweep::PartialIn<T, Grown>;

/// The ensemble factor of a plan, held in memory or read from a file.
pub enum Members<T> {
    /// The built-in ensemble: its prior anomalies `Z0` (`cells x members`, row-major) and the
    /// free forecast factor.
    Built {
        /// `Z0[j * members + c]` (field units).
        z0: Vec<T>,
        /// `E_1..E_K` and `E_F`.
        factor: Factor<T>,
    },
    /// A NetCDF file of ensemble members, read a band of rows at a time.
    #[cfg(feature = "netcdf")]
    File(dao_ensemble::NetcdfSource<T>),
}

impl<T: Real> Members<T> {
    /// Makes the factor of `spec` on the grid `grid` for `steps = K` and `forecast = F`;
    /// `source` names the scenario in errors.
    ///
    /// # Errors
    ///
    /// The ensemble crate's errors (a prior or model it refuses, a non-finite value naming its
    /// step, cell and member, a file it cannot read), as input errors about `source` (a file's
    /// errors name the file); a file ensemble when dao-host was built without `netcdf`.
    pub fn build(spec: &EnsembleSpec, grid: &GridSpec, steps: usize, forecast: usize, source: &str) -> Result<Self> {
        let (nx, ny) = (grid.nx as usize, grid.ny as usize);
        match spec {
            EnsembleSpec::Builtin(b) => {
                estimate::<T>(b, grid, steps, forecast).in_file(source)?;
                let fail = |e: dao_ensemble::Error| Error::input(source, format_args!("ensemble.builtin: {e}"));
                let (z0, members) = if b.exact {
                    let (z0, r) = covariance_factor(nx, ny, grid.spacing, b.variance, b.length).map_err(fail)?;
                    (z0.iter().map(|x| T::of_f64(*x)).collect(), r)
                } else {
                    let z0 = gaussian_prior::<T>(nx, ny, grid.spacing, b.members, b.variance, b.length, b.seed)
                        .map_err(fail)?;
                    (z0, b.members)
                };
                let model = Model::new(nx, ny, grid.spacing, Current::Uniform(b.current), b.diffusion).map_err(fail)?;
                let factor = free_forecast(&model, &z0, members, steps, forecast, b.inflation).map_err(fail)?;
                Ok(Members::Built { z0, factor })
            }
            EnsembleSpec::File(f) => Self::open(f, nx, ny, steps, forecast, source),
        }
    }

    #[cfg(feature = "netcdf")]
    fn open(f: &FileSpec, nx: usize, ny: usize, steps: usize, forecast: usize, source: &str) -> Result<Self> {
        let file =
            dao_ensemble::NetcdfSource::open(&f.path, &f.variable, nx, ny, steps, forecast).map_err(|e| match e {
                dao_ensemble::Error::File { .. } => {
                    Error::input(source, format_args!("ensemble.file: {e} (variable `{}`)", f.variable))
                }
                other => Error::input(
                    source,
                    format_args!("ensemble.file: {} (variable `{}`): {other}", f.path.display(), f.variable),
                ),
            })?;
        Ok(Members::File(file))
    }

    #[cfg(not(feature = "netcdf"))]
    fn open(f: &FileSpec, _nx: usize, _ny: usize, _steps: usize, _forecast: usize, source: &str) -> Result<Self> {
        Err(Error::input(
            source,
            format_args!(
                "ensemble.file: reading the ensemble file {} needs dao-host built with `--features netcdf`",
                f.path.display()
            ),
        ))
    }

    /// The factor as the engine reads it.
    pub fn source(&self) -> &dyn Source<T> {
        match self {
            Members::Built { factor, .. } => factor,
            #[cfg(feature = "netcdf")]
            Members::File(file) => file,
        }
    }

    /// The ensemble's spread per cell (field units², `cells` long, grid order) and what it is
    /// of: the prior `Z0` for the built-in ensemble, the first step `E_1` for a file (whose
    /// prior the engine does not read).
    pub fn spread(&self) -> Result<(Vec<f64>, &'static str)> {
        match self {
            Members::Built { z0, factor } => Ok((ensemble_variance(z0, factor.shape().members), "prior")),
            #[cfg(feature = "netcdf")]
            Members::File(file) => {
                let shape = file.shape();
                let mut rows = vec![T::ZERO; shape.cells * shape.members];
                file.read(1, 0..shape.cells, &mut rows).in_file(file.path())?;
                Ok((ensemble_variance(&rows, shape.members), "step 1"))
            }
        }
    }
}

/// Refuses a built-in ensemble whose variance the precision `T` cannot carry, or whose
/// memory (the prior's padded noise, the factor, the engine's copies) or forecast work (cells x
/// members x sub-steps x steps) exceeds the [`Allowance`] of the environment, before anything is
/// allocated.
pub(crate) fn estimate<T: Real>(b: &BuiltinSpec, grid: &GridSpec, steps: usize, forecast: usize) -> Result<()> {
    let max = dao_core::error::length_limit::<T>();
    if b.variance > max {
        let why = format_args!(
            "{} is above {}, the largest variance whose products stay finite in this precision",
            Short(b.variance),
            Short(max)
        );
        return Err(Error::input("ensemble.builtin.variance", why));
    }
    let limits = Allowance::from_env()?;
    let (nx, ny) = (u64::from(grid.nx), u64::from(grid.ny));
    let h = grid.spacing[0].min(grid.spacing[1]);
    // Both at most 2^16 and 2^20 once the scenario was read; saturating for other callers.
    let radius = kernel_radius(b.length, h).clamp(0.0, 1e15) as u64;
    let substeps = substeps_needed(grid.spacing, &[b.current], b.diffusion).clamp(1.0, 1e15) as u64;
    let cells = nx.saturating_mul(ny);
    // An exact factor has at most one column per cell (fewer for a smooth prior).
    let members = if b.exact { usize::try_from(cells.min(1 << 40)).unwrap_or(usize::MAX) } else { b.members };
    let m = members as u64;
    let mp = dao_ensemble::kernel::padded(members) as u64;
    let padded = product(&[nx.saturating_add(radius.saturating_mul(2)), ny.saturating_add(radius.saturating_mul(2))]);
    // f64 noise and its x pass; the prior, the held steps, the forecast's state, scratch and
    // last step (at most 8 bytes each); the engine's read, E and W E copies.
    let factor = product(&[cells, m, steps as u64 + 6]).saturating_add(product(&[cells, mp, 3]));
    let noise = padded.saturating_mul(2);
    let bytes = factor.saturating_add(noise).saturating_mul(8);
    if noise > factor {
        // The prior's padding (its correlation length against the spacing) drives the estimate.
        let factors = format_args!(
            "{} length units is a kernel of {} cells a side; the prior's noise padded by it ({} cells)",
            Short(b.length),
            Count(radius),
            Count(padded)
        );
        limits.memory("ensemble.builtin.length", bytes, factors)?;
    }
    let factors = format_args!(
        "the ensemble ({} cells x {} members x {} held steps, and a prior padded to {} cells)",
        Count(cells),
        Count(m),
        Count(steps as u64),
        Count(padded)
    );
    limits.memory("ensemble", bytes, factors)?;
    let factors = format_args!(
        "its forecast of {} cells x {} members x {} sub-steps per step x {} steps",
        Count(cells),
        Count(m),
        Count(substeps),
        Count(forecast as u64)
    );
    limits.work("ensemble", product(&[cells, m, substeps, forecast as u64]), factors)
}

/// An ensemble plan and the maps of its picture.
#[derive(Debug, Clone, PartialEq)]
pub struct EnsembleRun {
    /// The plan, `J` at the initial controls, both waypoint sets and the forecast variance of
    /// the plan (`run.p0` holds the ensemble spread, see [`Members::spread`]).
    pub run: Planned,
    /// What `run.p0` is the spread of (`"prior"` or `"step 1"`).
    pub spread_of: &'static str,
    /// `s_{1,j} = -dJ/drho_{1,j}` at the initial controls, per cell (field unit² per unit of
    /// information).
    pub sensitivity: Vec<f64>,
    /// Members of the ensemble.
    pub members: usize,
}

/// A loaded scenario, its initial controls and its ensemble factor.
type LoadedEnsemble<'b, T> = (HostLoaded<'b, T>, Box<HostControls<T>>, Members<T>);

/// Loads the validated postcard `bytes` in precision `T` and makes the factor of `spec`.
fn load<'b, T: Real>(
    bytes: &'b [u8],
    grid: &GridSpec,
    spec: &EnsembleSpec,
    source: &str,
) -> Result<LoadedEnsemble<'b, T>> {
    let mut initial = Box::new(HostControls::<T>::empty());
    let loaded = dao_core::scenario::load::<T, Grown>(bytes, &mut initial).in_file(source)?;
    let (steps, forecast) = (loaded.problem.steps(), loaded.problem.forecast());
    let members = Members::build(spec, grid, steps, forecast, source)?;
    Ok((loaded, initial, members))
}

/// The controls to evaluate: the scenario's `initial` ones, or those of the controls (or plan)
/// file `controls`, checked against the scenario's limits; with the name errors should give.
fn controls_at<T: Real>(
    loaded: &HostLoaded<'_, T>,
    initial: Box<HostControls<T>>,
    controls: Option<&Path>,
    source: &str,
) -> Result<(Box<HostControls<T>>, String)> {
    let Some(path) = controls else {
        return Ok((initial, source.to_string()));
    };
    let shape = ControlShape::of(&loaded.problem);
    let table = controls_file::read(path, &shape)?;
    let label = path.display().to_string();
    let mut u = Box::new(HostControls::<T>::empty());
    shape.fill(&table, &mut u).in_file(&label)?;
    dao_core::plan::check_within(&u, &loaded.limits).in_file(&label)?;
    Ok((u, label))
}

/// What the exact Kalman filter says of one set of controls of a builtin-ensemble scenario
/// (`dao-host ensemble score`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Scored {
    /// `trace(T P_F)` of the exact filter: the prior's own covariance and the model without
    /// inflation (field units²).
    pub exact_trace: f64,
    /// `trace(T P_F)` as the scenario's ensemble (and localisation) estimates it at the same
    /// controls: what the planner believed.
    pub ensemble_trace: f64,
    /// The vehicles' effort term at these controls.
    pub effort: f64,
    /// Columns `r` of the exact factor (of `cells`): the prior's covariance eigenvalues kept.
    pub columns: usize,
    /// Cells `n`.
    pub cells: usize,
    /// The exact forecast variance `pF_j` of every cell (field units²), in grid order.
    #[serde(skip)]
    pub forecast: Vec<f64>,
}

/// Scores the scenario's initial controls, or those of the controls (or plan) file
/// `controls`, with the exact filter of its builtin ensemble's prior and model
/// ([`dao_ensemble::exact`]), on `threads` threads; `source` names the scenario.
///
/// # Errors
///
/// An input error naming `ensemble.file` for a file ensemble (its true covariance is not
/// known); a factor whose storage or work is beyond the [`Allowance`]; load and evaluation
/// errors as input errors about `source` (or the controls file).
pub fn score(
    bytes: &[u8],
    grid: &GridSpec,
    spec: &EnsembleSpec,
    source: &str,
    controls: Option<&Path>,
    threads: usize,
) -> Result<Scored> {
    let EnsembleSpec::Builtin(b) = spec else {
        return Err(Error::input(
            source,
            "ensemble.file: the exact scorer needs the field's true prior covariance, which dao knows only for a builtin ensemble (from its kernel); a file ensemble cannot be scored",
        ));
    };
    let believed = evaluate::<f64>(bytes, grid, spec, source, controls, threads)?;
    let mut initial = Box::new(HostControls::<f64>::empty());
    let loaded = dao_core::scenario::load::<f64, Grown>(bytes, &mut initial).in_file(source)?;
    let problem = &loaded.problem;
    let (u, label) = controls_at(&loaded, initial, controls, source)?;
    let (nx, ny) = (grid.nx as usize, grid.ny as usize);
    let (cells, steps) = (problem.grid().cells() as u64, problem.steps() as u64);
    let limits = Allowance::from_env()?;
    let factors = format_args!(
        "the exact filter's factor ({} cells x at most {} columns, four copies)",
        Count(cells),
        Count(cells)
    );
    limits.memory("ensemble", dao_ensemble::exact::memory_bytes(cells as usize, cells as usize), factors)?;
    let fail = |e: dao_ensemble::Error| Error::input(source, format_args!("ensemble.builtin (exact scorer): {e}"));
    let (z0, columns) = dao_ensemble::covariance_factor(nx, ny, grid.spacing, b.variance, b.length).map_err(fail)?;
    // Counted in rows of the factor, as the ensemble's other work: one row's update of C is
    // columns / 2 multiply-adds on dense kernels.
    let factors = format_args!(
        "the exact filter: {} cells x {} steps x {} columns",
        Count(cells),
        Count(steps),
        Count(columns as u64)
    );
    limits.work("ensemble", product(&[cells, steps, columns as u64]), factors)?;
    let model = Model::new(nx, ny, grid.spacing, Current::Uniform(b.current), b.diffusion).map_err(fail)?;
    let mut workspace = Box::new(HostWorkspace::<f64>::new());
    workspace.rollout(problem, &u).in_file(&label)?;
    let exact = dao_ensemble::exact::score::<Grown>(problem, workspace.positions(), &model, &z0, columns, threads)
        .map_err(fail)?;
    Ok(Scored {
        exact_trace: exact.trace,
        ensemble_trace: believed.trace_term,
        effort: believed.effort_term,
        columns,
        cells: cells as usize,
        forecast: exact.forecast,
    })
}

/// The evaluator over `members` at the host capacities, borrowing `workspace` and `total`,
/// localised as `spec` says.
///
/// # Errors
///
/// The engine's errors; a localised evaluation whose work (every cell a target, as for the
/// forecast map: cells x steps x cells within the radius x padded columns) is beyond the
/// [`Allowance`].
pub(crate) fn evaluator<'w, 'p, 'a, 's, T: Real + Send + Sync>(
    problem: &'p HostProblem<'a, T>,
    members: &'s Members<T>,
    spec: &EnsembleSpec,
    workspace: &'w mut HostWorkspace<T>,
    total: &'w mut HostPartial<T>,
    threads: usize,
    source: &str,
) -> Result<HostEnsemble<'w, 'p, 'a, 's, T>> {
    let mut ensemble = Ensemble::new(problem, members.source(), workspace, total, threads).in_file(source)?;
    let localisation = spec.localisation()?;
    if let Some(l) = &localisation {
        let grid = problem.grid();
        let (h, cells) = (grid.spacing(), grid.cells() as u64);
        let disc = (std::f64::consts::PI * l.radius() * l.radius() / (h[0].as_f64() * h[1].as_f64())).ceil();
        let support = (disc.clamp(1.0, 1e15) as u64).min(cells);
        let mp = dao_ensemble::kernel::padded(members.source().shape().members) as u64;
        let at = match spec {
            EnsembleSpec::Builtin(_) => "ensemble.builtin.localisation.radius",
            EnsembleSpec::File(_) => "ensemble.file.localisation.radius",
        };
        // Counted as the forecast's work is, in rows of the factor: one row's rank-1 update of
        // a local C_j is mp / 2 vector multiply-adds.
        let factors = format_args!(
            "the forecast map's local analyses: {} cells x {} steps x {} cells within the radius x {} columns",
            Count(cells),
            Count(problem.steps() as u64),
            Count(support),
            Count(mp)
        );
        Allowance::from_env()?.work(at, product(&[cells, problem.steps() as u64, support, mp]), factors)?;
    }
    ensemble.localise(localisation).in_file(source)?;
    Ok(ensemble)
}

/// The ensemble evaluator at the host capacities.
pub type HostEnsemble<'w, 'p, 'a, 's, T> =
    Ensemble<'w, 'p, 'a, 's, T, dyn Source<T> + 's, Grown, { crate::capacity::LANES }>;

/// `J`, its parts and the gradient over the ensemble of `spec` at the scenario's initial
/// controls, or at those of the controls file `controls`; `source` names the scenario.
///
/// # Errors
///
/// Load, factor and evaluation errors as input errors about `source` (or the controls file).
pub fn evaluate<T: Real + Send + Sync>(
    bytes: &[u8],
    grid: &GridSpec,
    spec: &EnsembleSpec,
    source: &str,
    controls: Option<&Path>,
    threads: usize,
) -> Result<Evaluation> {
    let (loaded, initial, members) = load::<T>(bytes, grid, spec, source)?;
    let problem = &loaded.problem;
    let shape = ControlShape::of(problem);
    let (u, label) = controls_at(&loaded, initial, controls, source)?;
    let mut workspace = Box::new(HostWorkspace::<T>::new());
    let mut total = Box::new(HostPartial::<T>::new());
    let mut ensemble = evaluator(problem, &members, spec, &mut workspace, &mut total, threads, source)?;
    let mut grad = Box::new(HostControls::<T>::empty());
    let cost = ensemble.run(&u, Some(&mut grad), Maps::default()).in_file(&label)?;
    Ok(Evaluation {
        precision: T::NAME,
        lanes: crate::capacity::LANES,
        cost: cost.total.as_f64(),
        trace_term: cost.trace.as_f64(),
        effort_term: cost.effort.as_f64(),
        gradient: shape.table(&grad),
    })
}

/// Plans the scenario `bytes` (grid `grid`) over the ensemble of `spec` in precision `T`, with
/// the scenario's optimiser settings (`max_iters` and `time_limit` as for the diagonal plan);
/// progress goes to `watch`.
///
/// # Errors
///
/// Load, factor and planning errors as input errors about `source`; an ensemble error that
/// stopped the planner (a file that fails mid-plan) is reported whole.
pub fn plan<T: Real + Send + Sync>(
    bytes: &[u8],
    grid: &GridSpec,
    spec: &EnsembleSpec,
    source: &str,
    limits: (Option<u32>, Option<Duration>),
    threads: usize,
    watch: &dyn Watch,
) -> Result<EnsembleRun> {
    plan_split::<T>(bytes, grid, spec, source, limits, threads, watch, None)
}

/// [`plan`] with the search's evaluations shared with other processes through `split` (see
/// [`dao_ensemble::split`]); the maps of the [`EnsembleRun`] are then evaluated on this
/// process alone, after the search.
///
/// # Errors
///
/// As [`plan`]; another process's failure, as an input error about `source`.
#[allow(clippy::too_many_arguments)]
pub fn plan_split<T: Real + Send + Sync>(
    bytes: &[u8],
    grid: &GridSpec,
    spec: &EnsembleSpec,
    source: &str,
    limits: (Option<u32>, Option<Duration>),
    threads: usize,
    watch: &dyn Watch,
    mut split: Option<Box<dyn Split<T>>>,
) -> Result<EnsembleRun> {
    let (max_iters, time_limit) = limits;
    let (loaded, initial, members) = load::<T>(bytes, grid, spec, source)?;
    let problem = &loaded.problem;
    let shape = ControlShape::of(problem);
    let (spread, spread_of) = members.spread()?;
    let mut workspace = Box::new(HostWorkspace::<T>::new());
    let mut total = Box::new(HostPartial::<T>::new());
    let mut ensemble = evaluator(problem, &members, spec, &mut workspace, &mut total, threads, source)?;
    let mut search: Box<HostSearch<T>> = Box::new(HostSearch::new());
    let mut shared;
    let evaluator: &mut dyn Evaluator<T, Grown> = match split.as_deref_mut() {
        Some(split) => {
            shared = Shared { ensemble: &mut ensemble, split };
            &mut shared
        }
        None => &mut ensemble,
    };
    let limits = Limits { max_iters, time_limit, pairs: PLAN_PAIRS };
    let outcome = crate::plan::search(&mut search, evaluator, &loaded, &initial, &limits, watch, &mut Silent);
    let outcome = match outcome {
        Ok(o) => o,
        Err(e) => {
            return Err(match ensemble.take_failure() {
                Some(failure) => Error::input(source, failure),
                None => Error::input(source, e),
            });
        }
    };
    if watch.stopped() {
        return Err(Error::Stopped);
    }
    let cells = problem.grid().cells();
    let mut forecast = vec![T::ZERO; cells];
    let best = search.best();
    ensemble.run(best, None, Maps { forecast: Some(&mut forecast), sensitivity: None }).in_file(source)?;
    let path = waypoints(problem, ensemble.workspace().positions());
    let plan = plan_file(shape.table(best), path, &outcome, crate::capacity::LANES, PLAN_PAIRS);
    let mut sensitivity = vec![T::ZERO; cells];
    ensemble.run(&initial, None, Maps { forecast: None, sensitivity: Some(&mut sensitivity) }).in_file(source)?;
    let initial_waypoints = waypoints(problem, ensemble.workspace().positions());
    let precision = Precision::of::<T>();
    let run = Planned {
        plan,
        initial_cost: outcome.initial.total.as_f64(),
        precision,
        initial_waypoints,
        p0: spread,
        forecast: forecast.iter().map(|v| v.as_f64()).collect(),
    };
    let m = members.source().shape().members;
    Ok(EnsembleRun { run, spread_of, sensitivity: sensitivity.iter().map(|v| v.as_f64()).collect(), members: m })
}

/// The built-in ensemble of `spec` (its prior `Z0` and factor) for writing to a file.
///
/// # Errors
///
/// As [`Members::build`]; an error for a file ensemble (it is a file already).
pub fn builtin_members<T: Real>(
    spec: &EnsembleSpec,
    grid: &GridSpec,
    steps: usize,
    forecast: usize,
    source: &str,
) -> Result<(Vec<T>, Factor<T>)> {
    if let EnsembleSpec::File(_) = spec {
        return Err(Error::input(
            source,
            "ensemble: this scenario's ensemble is a file already (only a builtin one is written)",
        ));
    }
    match Members::<T>::build(spec, grid, steps, forecast, source)? {
        Members::Built { z0, factor } => Ok((z0, factor)),
        #[cfg(feature = "netcdf")]
        Members::File(_) => Err(Error::internal("a builtin ensemble was built as a file")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::format::scenario::to_postcard;
    use crate::preset::{TargetingOptions, targeting};
    use crate::watch::Unwatched;
    use dao_core::scenario::CellSpec;

    /// The targeting preset, smaller: its bytes, grid and ensemble.
    fn small() -> (Vec<u8>, GridSpec, EnsembleSpec) {
        let (s, e) = targeting(&TargetingOptions { grid: 21, steps: 20, members: 12 }).unwrap();
        (to_postcard(&s).unwrap(), s.grid, e)
    }

    #[test]
    fn the_exact_score_is_below_the_prior_and_refuses_a_file_ensemble() {
        let (bytes, grid, spec) = small();
        let s = score(&bytes, &grid, &spec, "t", None, 2).unwrap();
        // The prior's target variance: the 1 of every target cell, times their weight 1.
        let EnsembleSpec::Builtin(b) = &spec else { unreachable!() };
        let targets = match &crate::format::scenario::from_postcard(&bytes).unwrap().field.t {
            CellSpec::Explicit(t) => t.0.iter().filter(|t| **t > 0.0).count() as f64,
            other => panic!("{other:?}"),
        };
        assert!(s.exact_trace > 0.0 && s.exact_trace < targets * b.variance, "{s:?}");
        assert!(s.columns > 0 && s.columns <= s.cells && s.forecast.len() == s.cells);
        // The ensemble engine over the same exact factor is the exact filter too: two
        // implementations (the tiled f64 kernels, faer) of one number.
        let mut exact = spec.clone();
        if let EnsembleSpec::Builtin(b) = &mut exact {
            b.exact = true;
        }
        let engine = evaluate::<f64>(&bytes, &grid, &exact, "t", None, 2).unwrap().trace_term;
        assert!((engine - s.exact_trace).abs() < 1e-10 * s.exact_trace, "{engine} vs {}", s.exact_trace);
        let file = EnsembleSpec::File(FileSpec { path: "m.nc".into(), variable: "field".into(), localisation: None });
        let e = score(&bytes, &grid, &file, "t", None, 1).unwrap_err().to_string();
        assert!(e.contains("ensemble.file: the exact scorer needs"), "{e}");
    }

    #[test]
    fn a_localised_scenario_evaluates_through_the_engine() {
        // The spec's localisation reaches the engine: a radius wider than the grid is the
        // unlocalised J (to rounding), a short one another J.
        // Absent is the default rule's radius, `null` none.
        let (bytes, grid, spec) = small();
        let with = |localisation: Option<Option<f64>>| {
            let mut spec = spec.clone();
            if let EnsembleSpec::Builtin(b) = &mut spec {
                b.localisation = localisation
                    .map(|r| r.map(|radius| crate::format::ensemble::LocalisationSpec { radius, current: None }));
            }
            evaluate::<f64>(&bytes, &grid, &spec, "t", None, 2).unwrap().trace_term
        };
        let global = with(Some(None));
        assert!((with(Some(Some(1e9))) - global).abs() < 1e-12 * global, "{} vs {global}", with(Some(Some(1e9))));
        assert!((with(Some(Some(10.0))) - global).abs() > 1e-3 * global, "{} vs {global}", with(Some(Some(10.0))));
        let EnsembleSpec::Builtin(b) = &spec else { unreachable!() };
        let rule = crate::format::ensemble::RADIUS_PER_LENGTH * b.length;
        assert_eq!(with(None).to_bits(), with(Some(Some(rule))).to_bits());
        assert!((with(None) - global).abs() > 1e-3 * global);
    }

    #[test]
    fn the_targeting_preset_evaluates_alike_in_both_precisions() {
        {
            // The preset as `dao-host preset targeting` writes it: 41 x 41, K = 60, 32 members.
            let (s, spec) = targeting(&TargetingOptions::default()).unwrap();
            let (bytes, grid) = (to_postcard(&s).unwrap(), s.grid);
            let a = evaluate::<f64>(&bytes, &grid, &spec, "t", None, 1).unwrap();
            let b = evaluate::<f32>(&bytes, &grid, &spec, "t", None, 2).unwrap();
            assert!(a.cost.is_finite() && a.cost > 0.0 && a.trace_term > 0.0, "{a:?}");
            assert!(a.gradient.iter().flatten().flatten().all(|g| g.is_finite()));
            assert!(a.gradient_norm() > 0.0);
            let rel = |x: f64, y: f64| (x - y).abs() / x.abs().max(y.abs()).max(1e-300);
            assert!(rel(a.cost, b.cost) < 1e-3, "{} vs {}", a.cost, b.cost);
            assert!(rel(a.trace_term, b.trace_term) < 1e-3);
            let scale = a.gradient_max();
            for (x, y) in a.gradient.iter().flatten().flatten().zip(b.gradient.iter().flatten().flatten()) {
                assert!((x - y).abs() <= 1e-3 * scale, "{x} vs {y}");
            }
        }
    }

    #[test]
    fn a_short_plan_lowers_j_and_fills_the_maps() {
        {
            let (bytes, grid, spec) = small();
            let e = plan::<f64>(&bytes, &grid, &spec, "t", (Some(5), None), 2, &Unwatched).unwrap();
            let cells = 21 * 21;
            assert!(e.run.plan.cost <= e.run.initial_cost);
            assert_eq!((e.run.p0.len(), e.sensitivity.len(), e.run.forecast.len()), (cells, cells, cells));
            assert!(e.sensitivity.iter().all(|s| s.is_finite() && *s >= -1e-12));
            assert!(e.run.forecast.iter().all(|p| p.is_finite() && *p >= -1e-12));
            assert_eq!((e.spread_of, e.members), ("prior", 12));
            assert_eq!(e.run.plan.waypoints[0].len(), 21);
        }
    }

    #[test]
    fn bad_ensembles_are_input_errors() {
        {
            let (bytes, grid, spec) = small();
            let EnsembleSpec::Builtin(b) = spec else { panic!("builtin") };
            let huge = EnsembleSpec::Builtin(BuiltinSpec { current: [1e9, 0.0], ..b });
            let e = evaluate::<f64>(&bytes, &grid, &huge, "t.json", None, 1).unwrap_err();
            // Refused by the work estimate, before the model is made.
            let e = e.to_string();
            assert!(e.starts_with("t.json: ensemble: its forecast of 441 cells x 12 members x"), "{e}");
            assert!(e.contains("sub-steps per step") && e.contains("DAO_WORK_LIMIT"), "{e}");
            let file = EnsembleSpec::File(FileSpec {
                path: "members.nc".into(),
                variable: "field".into(),
                localisation: None,
            });
            let e = evaluate::<f64>(&bytes, &grid, &file, "t.json", None, 1).unwrap_err();
            #[cfg(not(feature = "netcdf"))]
            assert!(e.to_string().contains("--features netcdf"), "{e}");
            #[cfg(feature = "netcdf")]
            assert!(e.to_string().contains("members.nc"), "{e}");
        }
    }
}

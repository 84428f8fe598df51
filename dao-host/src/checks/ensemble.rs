//! Golden fixtures of ensemble scenarios (the host-only `ensemble` member, docs/scenario.md):
//! the ensemble engine in f64 and f32 against the float64 dense Kalman filter.
//!
//! They live in the `ensemble/` subdirectory of a fixtures directory as `NAME.json` (the
//! scenario with its built-in ensemble) and `NAME.golden.json` ([`Golden`]); there is no
//! postcard file, because a vehicle never receives an ensemble scenario.
//!
//! The golden values come from [`dao_reference`]'s dense filter (Joseph form) run with the
//! covariance and the model the ensemble stands for: `P0 = Z0 Z0^T` from the scenario's seeded
//! prior, and the dense matrix of the built-in model's step (`lambda A`, obtained by stepping the
//! identity's columns), with `W = 0`. The reference shares no code with the engine's factor
//! algebra (`C`, its inverse, the sensitivities), which is what these fixtures pin; the model's
//! own discretisation is tested in `dao-ensemble`.

use std::path::{Path, PathBuf};

use dao_core::Real;
use dao_ensemble::{Current, Ensemble, Maps, Model, gaussian_prior};
use nalgebra::DMatrix;

use crate::checks::adapter::reference_problem;
use crate::checks::fixtures::{Golden, MAP_CELLS, Provenance, Row, Tolerance, worst};
use dao_engine::capacity::{HostControls, HostWorkspace};
use dao_engine::ensemble::{HostPartial, Members};
use dao_engine::error::{Error, Result};
use dao_engine::format::ensemble::{self, EnsembleSpec, HostFile};
use dao_engine::format::io;
use dao_engine::format::scenario::HostScenario;
use dao_engine::preset::{TargetingOptions, targeting};

/// The subdirectory of a fixtures directory that holds the ensemble fixtures.
pub const SUBDIR: &str = "ensemble";

/// The standard ensemble fixtures: small targeting presets, one with inflation and a current
/// that is not along an axis.
pub fn standard() -> Result<Vec<(&'static str, HostScenario, EnsembleSpec)>> {
    let make = |grid, steps, members| {
        targeting(&TargetingOptions { grid, steps, members }).map_err(|e| Error::internal(format_args!("preset: {e}")))
    };
    // The dense reference is the global analysis: these fixtures are unlocalised (`null`).
    let (small, mut small_e) = make(9, 6, 8)?;
    let (mut tilted, mut tilted_e) = make(11, 8, 16)?;
    if let EnsembleSpec::Builtin(b) = &mut small_e {
        b.localisation = Some(None);
    }
    if let EnsembleSpec::Builtin(b) = &mut tilted_e {
        b.current = [b.current[0] * 0.8, b.current[0] * 0.5];
        b.inflation = 1.02;
        b.seed += 1;
        b.localisation = Some(None);
    }
    tilted.horizon.forecast += 3;
    Ok(vec![("ensemble_small", small, small_e), ("ensemble_tilted_inflated", tilted, tilted_e)])
}

/// Writes the standard ensemble scenarios into `dir/ensemble/` (creating it).
pub fn init(dir: &Path) -> Result<Vec<String>> {
    let sub = dir.join(SUBDIR);
    std::fs::create_dir_all(&sub).map_err(|e| Error::input(sub.display(), e))?;
    let mut names = Vec::new();
    for (name, s, e) in standard()? {
        io::write_atomic(&sub.join(format!("{name}.json")), ensemble::to_json(&s, Some(&e), None)?.as_bytes())?;
        names.push(name.to_string());
    }
    Ok(names)
}

/// The ensemble fixture names in `dir/ensemble/` (none if it does not exist), sorted.
pub fn names(dir: &Path) -> Result<Vec<String>> {
    let sub = dir.join(SUBDIR);
    if !sub.is_dir() {
        return Ok(Vec::new());
    }
    let entries = std::fs::read_dir(&sub).map_err(|e| Error::input(sub.display(), e))?;
    let mut names: Vec<String> = entries
        .filter_map(|e| e.ok())
        .filter_map(|e| e.file_name().into_string().ok())
        .filter_map(|n| n.strip_suffix(".json").map(str::to_owned))
        .filter(|n| !n.ends_with(".golden"))
        .collect();
    names.sort();
    Ok(names)
}

fn path(dir: &Path, name: &str, ext: &str) -> PathBuf {
    dir.join(SUBDIR).join(format!("{name}.{ext}"))
}

/// Reads fixture `name` and insists on its built-in ensemble.
fn read(dir: &Path, name: &str) -> Result<(HostFile, EnsembleSpec)> {
    let p = path(dir, name, "json");
    let file = ensemble::read(&p)?;
    match &file.ensemble {
        Some(e @ EnsembleSpec::Builtin(_)) => {
            let e = e.clone();
            Ok((file, e))
        }
        _ => Err(Error::input(p.display(), "an ensemble fixture needs a builtin `ensemble` member")),
    }
}

/// The golden result of an ensemble scenario, from the dense reference (see the module docs).
pub fn golden(s: &HostScenario, spec: &EnsembleSpec) -> Result<Golden> {
    let EnsembleSpec::Builtin(b) = spec else {
        return Err(Error::internal("ensemble golden values need a builtin ensemble"));
    };
    let fail = |e: dao_ensemble::Error| Error::check(format!("ensemble: {e}"));
    let reff = |e: dao_reference::RefError| Error::check(format!("reference: {e}"));
    let (nx, ny) = (s.grid.nx as usize, s.grid.ny as usize);
    let n = nx * ny;
    let z0 = gaussian_prior::<f64>(nx, ny, s.grid.spacing, b.members, b.variance, b.length, b.seed).map_err(fail)?;
    let model = Model::new(nx, ny, s.grid.spacing, Current::Uniform(b.current), b.diffusion).map_err(fail)?;
    let identity: Vec<f64> = (0..n * n).map(|i| if i / n == i % n { 1.0 } else { 0.0 }).collect();
    let mut columns = vec![0.0; n * n];
    model.step(&identity, &mut columns, n).map_err(fail)?;
    let (mut problem, controls) = reference_problem(s).map_err(reff)?;
    problem.field.a = DMatrix::from_row_slice(n, n, &columns) * b.inflation;
    let z = DMatrix::from_row_slice(n, b.members, &z0);
    problem.field.p0 = &z * z.transpose();
    let e = problem.evaluate(&controls).map_err(reff)?;
    Ok(Golden {
        cost: e.cost,
        trace_term: e.trace_term,
        effort_term: e.effort,
        gradient: e.gradient,
        forecast: (n <= MAP_CELLS).then(|| e.forecast_variance.clone()),
        sensitivity: None,
        provenance: Provenance {
            reference: "dao_reference: the full-matrix Kalman recursion (Joseph form) and matrix adjoint in float64, \
                        with P0 = Z0 Z0^T and A the built-in model's step matrix"
                .into(),
            command: "dao-host fixtures bless fixtures".into(),
            version: env!("CARGO_PKG_VERSION").into(),
        },
    })
}

/// Rewrites `NAME.golden.json` of every ensemble fixture in `dir/ensemble/`.
pub fn bless(dir: &Path) -> Result<Vec<String>> {
    let names = names(dir)?;
    for name in &names {
        let (file, spec) = read(dir, name)?;
        let text = serde_json::to_string_pretty(&golden(&file.scenario, &spec)?).map_err(Error::internal)? + "\n";
        io::write_atomic(&path(dir, name, "golden.json"), text.as_bytes())?;
    }
    Ok(names)
}

/// Checks every ensemble fixture of `dir` in f64 and f32 against its golden file.
pub fn check(dir: &Path) -> Result<Vec<Row>> {
    let mut rows = Vec::new();
    for name in names(dir)? {
        let (file, spec) = read(dir, &name)?;
        let gpath = path(dir, &name, "golden.json");
        let golden: Golden =
            serde_json::from_str(&io::read_text(&gpath)?).map_err(|e| Error::input(gpath.display(), e))?;
        for precision in ["f64", "f32"] {
            let (value, gradient) = if precision == "f64" {
                compare::<f64>(&file, &spec, &name, &golden)?
            } else {
                compare::<f32>(&file, &spec, &name, &golden)?
            };
            let tol = Tolerance::of(precision);
            let pass = value <= tol.value && gradient <= tol.gradient;
            rows.push(Row { name: name.clone(), precision, value, gradient, bytes_match: None, pass });
        }
    }
    Ok(rows)
}

/// The ensemble engine in precision `T` on fixture `file` against `golden`: the worst relative
/// errors on `J`, its parts and the forecast map, and on the gradient.
fn compare<T: Real + Send + Sync>(
    file: &HostFile,
    spec: &EnsembleSpec,
    name: &str,
    golden: &Golden,
) -> Result<(f64, f64)> {
    let tol = Tolerance::of(T::NAME);
    let core = |e: dao_core::Error| Error::check(format!("{name} ({}): {e}", T::NAME));
    let ens = |e: dao_ensemble::Error| Error::check(format!("{name} ({}): {e}", T::NAME));
    let mut initial = Box::new(HostControls::<T>::empty());
    let loaded = dao_core::scenario::load::<T, dao_engine::capacity::Grown>(&file.bytes, &mut initial).map_err(core)?;
    let problem = &loaded.problem;
    let members = Members::<T>::build(spec, &file.scenario.grid, problem.steps(), problem.forecast(), name)?;
    let mut workspace = Box::new(HostWorkspace::<T>::new());
    let mut total = Box::new(HostPartial::<T>::new());
    let mut engine = Ensemble::new(problem, members.source(), &mut workspace, &mut total, 2).map_err(ens)?;
    let mut grad = Box::new(HostControls::<T>::empty());
    let mut forecast = vec![T::ZERO; problem.grid().cells()];
    let maps = Maps { forecast: Some(&mut forecast), sensitivity: None };
    let cost = engine.run(&initial, Some(&mut grad), maps).map_err(ens)?;
    let mut value = worst(&[cost.total.as_f64(), cost.trace.as_f64()], &[golden.cost, golden.trace_term], 0.0);
    value = value.max((cost.effort.as_f64() - golden.effort_term).abs() / golden.cost.abs());
    if let Some(want) = &golden.forecast {
        let got: Vec<f64> = forecast.iter().map(|x| x.as_f64()).collect();
        value = value.max(worst(&got, want, tol.floor));
    }
    let (mut got, mut want) = (Vec::new(), Vec::new());
    for (i, (vehicle, g)) in problem.fleet().iter().zip(&golden.gradient).enumerate() {
        let nu = vehicle.dynamics.control_dim();
        for (k, gk) in g.iter().enumerate() {
            let c = grad.get(i, k).map_err(core)?;
            got.extend((0..nu).map(|j| c[j].as_f64()));
            want.extend(gk.iter().copied());
        }
    }
    Ok((value, worst(&got, &want, tol.floor)))
}

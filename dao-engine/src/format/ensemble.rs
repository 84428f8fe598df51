//! The host-only `ensemble` member of a JSON scenario: where the planner takes the ensemble
//! factor `E_k` of a field that moves (`docs/scenario.md`, section "ensemble (host only)").
//!
//! A vehicle plans with the diagonal field of the scenario; the host can instead plan over an
//! ensemble of the field's forecasts ([`dao_ensemble`]). The ensemble is described by one
//! top-level member, which the postcard form does not carry:
//!
//! - `{"builtin": {...}}`: a seeded Gaussian random field prior carried by a uniform current
//!   and diffused ([`BuiltinSpec`]);
//! - `{"file": {"path": "...", "variable": "field"}}`: the members of a NetCDF file
//!   ([`FileSpec`], needs dao-host's `netcdf` feature).
//!
//! [`from_json`] reads the member strictly (unknown members and wrong types are errors naming
//! the member path, with serde_json's line and column), validates it ([`EnsembleSpec::check`]),
//! and parses the rest of the text as the ordinary scenario, with the `ensemble` member left
//! out. The scenario's field must then have no process noise (`w = 0`) and no logistic growth
//! ([`check_field`]), which the ensemble form cannot represent.

use std::path::{Path, PathBuf};

use dao_core::scenario::CellSpec;
use serde::{Deserialize, Serialize};

use dao_core::error::Short;
use dao_ensemble::{Current, Localisation, MAX_KERNEL_RADIUS, kernel_radius, substeps_needed};

use crate::error::{InFile, Result};
use crate::footprint::{self, Count, MAX_MEMBERS};
use crate::format::geography::{self, GeographySpec};
use crate::format::invalid::Invalid;
use crate::format::io::{self, Format};
use crate::format::scenario::{self, HostScenario};

/// The variable name a file ensemble is read from when none is given.
pub const DEFAULT_VARIABLE: &str = "field";

/// Where the ensemble factor comes from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum EnsembleSpec {
    /// The built-in prior and advection-diffusion model.
    Builtin(BuiltinSpec),
    /// The members of a NetCDF file.
    File(FileSpec),
}

/// The built-in ensemble: `members` random fields of the Gaussian correlation
/// `exp(-d² / (2 length²))` and point variance `variance`, run forward by a uniform `current`
/// and `diffusion`, inflated by `inflation` per step.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BuiltinSpec {
    /// Members `N >= 2` (the factor has `N` columns).
    pub members: usize,
    /// Point variance of the prior (field units², `> 0`).
    pub variance: f64,
    /// Correlation length of the prior (length units, `> 0`).
    pub length: f64,
    /// Seed of the random fields (the same seed gives the same ensemble).
    pub seed: u64,
    /// The uniform current `[u, v]` (length units per step, finite).
    pub current: [f64; 2],
    /// Diffusivity (length² per step, `>= 0`).
    pub diffusion: f64,
    /// Multiplicative inflation per step (`>= 1`, default 1: none).
    #[serde(default = "one")]
    pub inflation: f64,
    /// Localisation along `current`: absent (`None`) is the default rule, a radius of
    /// [`RADIUS_PER_LENGTH`] times `length` for sampled members and none with `exact`; `null`
    /// (`Some(None)`) is none, the one global analysis; an object (`Some(Some(spec))`) states it.
    #[serde(default, deserialize_with = "present", skip_serializing_if = "Option::is_none")]
    pub localisation: Option<Option<LocalisationSpec>>,
    /// Plan over the prior's exact covariance factor (its columns of eigenvalues above 1e-14
    /// of the largest, [`dao_ensemble::covariance_factor`]) instead of `members` sampled
    /// fields: the exact filter's plan, for comparisons (`members` and `seed` are unused).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub exact: bool,
}

/// How the ensemble's analysis is localised (docs/math.md section 7, "Localisation"): a target
/// cell's forecast is informed by a measurement of cell `i` at step `k` with the weight of a
/// Gaspari-Cohn taper on the distance from `z_i` to where the current carried the target's
/// water from at step `k`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LocalisationSpec {
    /// The distance at which the taper reaches zero (length units, finite and `> 0`).
    pub radius: f64,
    /// The uniform current `[u, v]` the back-trajectories follow (length units per step): only
    /// for a file ensemble, whose model dao does not know (default `[0, 0]`, a field at rest);
    /// a builtin ensemble follows its own `current`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub current: Option<[f64; 2]>,
}

/// A file ensemble: the variable `variable` over `(member, time, y, x)` of the NetCDF file
/// `path`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FileSpec {
    /// The file; a relative path is taken from the scenario file's directory.
    pub path: PathBuf,
    /// The variable (default [`DEFAULT_VARIABLE`]).
    #[serde(default = "default_variable")]
    pub variable: String,
    /// Localisation (absent: none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub localisation: Option<LocalisationSpec>,
}

/// The default localisation radius of a builtin ensemble in units of its correlation length:
/// the taper falls to zero at `6 length`, where the prior's
/// correlation is `exp(-18)`. Chosen on a radius sweep of the targeting preset at 41 x 41
/// (docs/localisation.md): the exact target variance of 32-member plans improves with the radius
/// up to this value and no seed was tuned.
pub const RADIUS_PER_LENGTH: f64 = 6.0;

/// A member that is present, `null` included, as `Some` (absent stays `None` by `default`).
fn present<'de, D: serde::Deserializer<'de>, X: Deserialize<'de>>(d: D) -> std::result::Result<Option<X>, D::Error> {
    X::deserialize(d).map(Some)
}

fn one() -> f64 {
    1.0
}

fn default_variable() -> String {
    DEFAULT_VARIABLE.to_string()
}

impl EnsembleSpec {
    /// Checks the rules of the member; the error names the member path, for example
    /// `ensemble.builtin.members: an ensemble needs at least 2 members, got 1`.
    pub fn check(&self) -> std::result::Result<(), Invalid> {
        match self {
            EnsembleSpec::Builtin(b) => {
                b.check()?;
                match &b.localisation {
                    Some(Some(l)) if l.current.is_some() => Err(Invalid::rule(
                        "ensemble.builtin.localisation.current",
                        "a builtin ensemble's localisation follows ensemble.builtin.current; leave it out",
                    )),
                    Some(Some(l)) => l.check("ensemble.builtin.localisation"),
                    Some(None) | None => Ok(()),
                }
            }
            EnsembleSpec::File(f) => {
                if f.path.as_os_str().is_empty() {
                    return Err(Invalid::rule("ensemble.file.path", "must name a file"));
                }
                if f.variable.is_empty() {
                    return Err(Invalid::rule("ensemble.file.variable", "must name a variable"));
                }
                f.localisation.as_ref().map_or(Ok(()), |l| l.check("ensemble.file.localisation"))
            }
        }
    }

    /// The localisation radius the engine uses (length units), if any: the stated one, or for a
    /// builtin ensemble of sampled members without one the default rule
    /// ([`RADIUS_PER_LENGTH`] times its `length`).
    pub fn radius(&self) -> Option<f64> {
        match self {
            EnsembleSpec::Builtin(b) => match &b.localisation {
                None if b.exact => None,
                None => Some(RADIUS_PER_LENGTH * b.length),
                Some(spec) => spec.as_ref().map(|l| l.radius),
            },
            EnsembleSpec::File(f) => f.localisation.as_ref().map(|l| l.radius),
        }
    }

    /// The localisation the engine uses, if any ([`EnsembleSpec::radius`]): the builtin's along
    /// its own current, a file's along the current it states.
    ///
    /// # Errors
    ///
    /// The engine's refusal of a checked spec cannot happen; reported as an internal error.
    pub fn localisation(&self) -> crate::error::Result<Option<Localisation>> {
        let current = match self {
            EnsembleSpec::Builtin(b) => b.current,
            EnsembleSpec::File(f) => f.localisation.as_ref().and_then(|l| l.current).unwrap_or([0.0; 2]),
        };
        self.radius()
            .map(|radius| Localisation::new(radius, Current::Uniform(current)))
            .transpose()
            .map_err(|e| crate::error::Error::internal(format!("a checked localisation was refused: {e}")))
    }

    /// A file ensemble's relative path taken from `dir` (the scenario file's directory).
    pub fn resolve(&mut self, dir: &Path) {
        if let EnsembleSpec::File(f) = self
            && f.path.is_relative()
        {
            f.path = dir.join(&f.path);
        }
    }
}

impl LocalisationSpec {
    fn check(&self, at: &str) -> std::result::Result<(), Invalid> {
        let max = dao_core::error::length_limit::<f32>();
        if !(self.radius.is_finite() && self.radius > 0.0 && self.radius <= max) {
            let rule =
                format!("must be finite, > 0 and at most {} (length units), got {}", Short(max), Short(self.radius));
            return Err(Invalid::rule(format!("{at}.radius"), rule));
        }
        if let Some(current) = self.current
            && let Some(c) = current.iter().position(|v| !(v.is_finite() && v.abs() <= max))
        {
            let rule = format!("must be finite and at most {} in size, got {}", Short(max), Short(current[c]));
            return Err(Invalid::rule(format!("{at}.current[{c}]"), rule));
        }
        Ok(())
    }
}

impl BuiltinSpec {
    fn check(&self) -> std::result::Result<(), Invalid> {
        let at = |name: &str, rule: String| Err(Invalid::rule(format!("ensemble.builtin.{name}"), rule));
        if self.members < 2 {
            return at("members", format!("an ensemble needs at least 2 members, got {}", self.members));
        }
        if self.members > MAX_MEMBERS {
            return at(
                "members",
                format!("{} members exceed the limit of {}", Count(self.members as u64), Count(MAX_MEMBERS as u64)),
            );
        }
        if !(self.variance.is_finite() && self.variance > 0.0) {
            return at("variance", format!("must be finite and > 0 (field units²), got {}", Short(self.variance)));
        }
        if !(self.length.is_finite() && self.length > 0.0) {
            return at("length", format!("must be finite and > 0 (length units), got {}", Short(self.length)));
        }
        if let Some(c) = self.current.iter().position(|v| !v.is_finite()) {
            return at(&format!("current[{c}]"), format!("must be finite, got {}", Short(self.current[c])));
        }
        if !(self.diffusion.is_finite() && self.diffusion >= 0.0) {
            return at(
                "diffusion",
                format!("must be finite and >= 0 (length² per step), got {}", Short(self.diffusion)),
            );
        }
        if !(self.inflation.is_finite() && self.inflation >= 1.0) {
            return at("inflation", format!("must be finite and >= 1, got {}", Short(self.inflation)));
        }
        Ok(())
    }

    /// Checks the ensemble against the scenario's grid and forecast: the prior's kernel must
    /// span at most [`MAX_KERNEL_RADIUS`] cells, and the forecast's sub-steps (per step, from
    /// the current and the diffusion, times `horizon.forecast`) at most
    /// [`footprint::MAX_SUBSTEPS`].
    fn check_on(&self, s: &HostScenario) -> std::result::Result<(), Invalid> {
        let h = s.grid.spacing;
        let radius = kernel_radius(self.length, h[0].min(h[1]));
        if radius.is_nan() || radius > MAX_KERNEL_RADIUS as f64 {
            let rule = format!(
                "{} is a kernel radius of {} cells at grid.spacing {}; the prior's kernel (4 lengths / sqrt 2) spans at most {} cells",
                Short(self.length),
                Short(radius),
                Short(h[0].min(h[1])),
                Count(MAX_KERNEL_RADIUS as u64)
            );
            return Err(Invalid::rule("ensemble.builtin.length", rule));
        }
        if s.horizon.forecast > footprint::MAX_FORECAST {
            // The scenario's validation refuses it, naming horizon.forecast.
            return Ok(());
        }
        let per_step = substeps_needed(h, &[self.current], self.diffusion).max(1.0);
        let forecast = f64::from(s.horizon.forecast);
        let total = per_step * forecast;
        if total.is_nan() || total > footprint::MAX_SUBSTEPS {
            // Blame the larger of the two rates.
            let advection = substeps_needed(h, &[self.current], 0.0);
            let (member, what, value) = if advection * 2.0 >= per_step {
                ("current", "the current", format!("[{}, {}]", Short(self.current[0]), Short(self.current[1])))
            } else {
                ("diffusion", "the diffusion", Short(self.diffusion).to_string())
            };
            let rule = format!(
                "{value} needs {} sub-steps per step x {} steps = {} sub-steps, beyond the limit of {}; lower {what} or coarsen the grid",
                Short(per_step),
                Count(u64::from(s.horizon.forecast)),
                Short(total),
                Count(footprint::MAX_SUBSTEPS as u64)
            );
            return Err(Invalid::rule(format!("ensemble.builtin.{member}"), rule));
        }
        Ok(())
    }
}

/// Parses a JSON scenario that may carry an `ensemble` member: the ordinary scenario (strict,
/// as [`scenario::from_json`]) and the validated ensemble, if present. Errors name the member
/// path (and, for parse errors, the line and column).
pub fn from_json(text: &str) -> std::result::Result<(HostScenario, Option<EnsembleSpec>), Invalid> {
    #[derive(Deserialize)]
    #[serde(expecting = "a JSON object (a scenario)")]
    struct Probe {
        #[serde(default)]
        ensemble: Option<serde_json::Value>,
    }
    scenario::check_json_version(text)?;
    let probe: Probe = serde_path_to_error::deserialize(&mut serde_json::Deserializer::from_str(text))
        .map_err(|e| scenario::json_error(text, e))?;
    let ensemble = probe.ensemble.map(of_value).transpose()?;
    if let Some(e) = &ensemble {
        e.check()?;
    }
    let s = scenario::from_json_with(text, &[scenario::ENSEMBLE_MEMBER, scenario::GEOGRAPHY_MEMBER])?;
    if let Some(e) = &ensemble {
        check_field(&s)?;
        if let EnsembleSpec::Builtin(b) = e {
            b.check_on(&s)?;
        }
    }
    Ok((s, ensemble))
}

/// The `ensemble` member's value as a spec: exactly one of its two forms, read strictly.
fn of_value(value: serde_json::Value) -> std::result::Result<EnsembleSpec, Invalid> {
    let forms = "{\"builtin\": {...}} or {\"file\": {...}}";
    let serde_json::Value::Object(members) = &value else {
        return Err(Invalid::rule("ensemble", format!("must be {forms}, got {}", kind(&value))));
    };
    if let Some(other) = members.keys().find(|k| !["builtin", "file"].contains(&k.as_str())) {
        return Err(Invalid::rule("ensemble", format!("unknown form `{other}`; the ensemble is {forms}")));
    }
    match members.len() {
        0 => return Err(Invalid::rule("ensemble", format!("names no form; it is {forms}"))),
        1 => {}
        _ => return Err(Invalid::rule("ensemble", "names both forms, builtin and file; give one")),
    }
    serde_path_to_error::deserialize(value).map_err(|e| {
        let path = e.path().to_string();
        Invalid::Syntax(format!("ensemble.{path}: {}", e.into_inner()))
    })
}

/// The JSON type of `value`, for errors.
fn kind(value: &serde_json::Value) -> &'static str {
    match value {
        serde_json::Value::Null => "null",
        serde_json::Value::Bool(_) => "a boolean",
        serde_json::Value::Number(_) => "a number",
        serde_json::Value::String(_) => "a string",
        serde_json::Value::Array(_) => "an array",
        serde_json::Value::Object(_) => "an object",
    }
}

/// Checks that the scenario's field suits the ensemble form: no process noise (`field.w` zero
/// everywhere) and no logistic growth.
pub fn check_field(s: &HostScenario) -> std::result::Result<(), Invalid> {
    let nonzero = match &s.field.w {
        CellSpec::Uniform(v) => (*v != 0.0).then_some(*v),
        CellSpec::Bumps { base, bumps } => {
            std::iter::once(*base).chain(bumps.iter().map(|b| b.amplitude)).find(|v| *v != 0.0)
        }
        CellSpec::Explicit(values) => values.0.iter().copied().find(|v| *v != 0.0),
    };
    if let Some(w) = nonzero {
        let rule = format!(
            "the ensemble form needs no process noise (w = 0 everywhere; use ensemble inflation instead), got {w}"
        );
        return Err(Invalid::rule("field.w", rule));
    }
    if s.field.growth.is_some() {
        return Err(Invalid::rule(
            "field.growth",
            "logistic growth is not supported with an ensemble (set it to null)",
        ));
    }
    Ok(())
}

/// A scenario file as the host's ensemble-aware commands read it.
#[derive(Debug, Clone, PartialEq)]
pub struct HostFile {
    /// The validated postcard bytes of the ordinary scenario.
    pub bytes: Vec<u8>,
    /// The ordinary scenario.
    pub scenario: HostScenario,
    /// The ensemble member, validated, a file's path taken from the scenario's directory;
    /// `None` for a postcard scenario or a JSON one without it.
    pub ensemble: Option<EnsembleSpec>,
    /// The geography member, validated; `None` for a postcard scenario or a JSON one without it.
    pub geography: Option<GeographySpec>,
}

/// Reads the scenario file `path` (postcard if it ends in `.dao`, JSON otherwise) with its
/// ensemble member, if any. Errors name the file.
pub fn read(path: &Path) -> Result<HostFile> {
    let label = path.display();
    if Format::of_path(path) == Format::Postcard {
        let bytes = scenario::read_bytes(path)?;
        let s = scenario::from_postcard(&bytes).in_file(&label)?;
        return Ok(HostFile { bytes, scenario: s, ensemble: None, geography: None });
    }
    let text = io::read_text(path)?;
    let (s, ensemble) = from_json(&text).in_file(&label)?;
    let geography = geography::from_json(&text).in_file(&label)?;
    let bytes = scenario::to_postcard(&s)?;
    scenario::validate(&bytes).in_file(&label)?;
    let dir = path.parent().unwrap_or(Path::new(""));
    let ensemble = ensemble.map(|mut e| {
        e.resolve(dir);
        e
    });
    Ok(HostFile { bytes, scenario: s, ensemble, geography })
}

/// The JSON text of `scenario` with the host-only `ensemble` and `geography` members that are
/// given added after the ordinary members, in dao-host's layout.
pub fn to_json(s: &HostScenario, ensemble: Option<&EnsembleSpec>, geography: Option<&GeographySpec>) -> Result<String> {
    let mut members = Vec::new();
    if let Some(e) = ensemble {
        members.push((scenario::ENSEMBLE_MEMBER, crate::format::json_text::to_text(e)?));
    }
    if let Some(g) = geography {
        members.push((scenario::GEOGRAPHY_MEMBER, crate::format::json_text::to_text(g)?));
    }
    scenario::to_json_with(s, &members)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paper_text(ensemble: &str, w: f64) -> String {
        let mut s =
            crate::preset::paper(&crate::preset::PaperOptions { grid: 5, steps: 4, ..Default::default() }).unwrap();
        s.field.w = CellSpec::Uniform(w);
        let text = scenario::to_json(&s).unwrap();
        let body = text.trim_end().strip_suffix('}').unwrap().trim_end();
        format!("{body},\n  \"ensemble\": {ensemble}\n}}\n")
    }

    fn builtin(change: &str) -> String {
        let base =
            r#""members": 8, "variance": 1.0, "length": 20.0, "seed": 3, "current": [0.5, 0.0], "diffusion": 0.1"#;
        format!("{{\"builtin\": {{{base}{change}}}}}")
    }

    #[test]
    fn reads_a_builtin_ensemble_and_its_default_inflation() {
        let (s, e) = from_json(&paper_text(&builtin(""), 0.0)).unwrap();
        assert_eq!(s.grid.nx, 5);
        match e {
            Some(EnsembleSpec::Builtin(b)) => {
                assert_eq!((b.members, b.seed, b.inflation, b.current), (8, 3, 1.0, [0.5, 0.0]));
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn errors_name_the_member() {
        let text = paper_text(&builtin("").replace("\"members\": 8", "\"members\": 1"), 0.0);
        assert_eq!(
            from_json(&text).unwrap_err().to_string(),
            "ensemble.builtin.members: an ensemble needs at least 2 members, got 1"
        );
        let text = paper_text(&builtin("").replace("\"variance\": 1.0", "\"variance\": -1.0"), 0.0);
        assert!(
            from_json(&text).unwrap_err().to_string().starts_with("ensemble.builtin.variance: must be finite and > 0")
        );
        let e = from_json(&paper_text(&builtin(", \"membres\": 3"), 0.0)).unwrap_err().to_string();
        assert!(e.starts_with("ensemble.builtin.membres: unknown field `membres`"), "{e}");
        let e = from_json(&paper_text(&builtin(", \"inflation\": 0.5"), 0.0)).unwrap_err().to_string();
        assert!(e.starts_with("ensemble.builtin.inflation: must be finite and >= 1"), "{e}");
        let e = from_json(&paper_text(r#"{"fil": {"path": "x.nc"}}"#, 0.0)).unwrap_err().to_string();
        assert!(e.starts_with("ensemble: unknown form `fil`"), "{e}");
        for (member, says) in
            [("{}", "names no form"), ("[]", "got an array"), (r#"{"builtin": {}, "file": {}}"#, "both forms")]
        {
            let e = from_json(&paper_text(member, 0.0)).unwrap_err().to_string();
            assert!(e.starts_with("ensemble: ") && e.contains(says), "{member}: {e}");
        }
        let e = from_json(&paper_text(r#"{"file": {"path": "x.nc", "variable": ""}}"#, 0.0)).unwrap_err().to_string();
        assert_eq!(e, "ensemble.file.variable: must name a variable");
    }

    #[test]
    fn process_noise_is_refused_naming_field_w() {
        let e = from_json(&paper_text(&builtin(""), 0.01)).unwrap_err().to_string();
        assert!(e.starts_with("field.w: the ensemble form needs no process noise"), "{e}");
    }

    #[test]
    fn the_ordinary_parser_refuses_the_member_and_says_why() {
        let e = scenario::from_json(&paper_text(&builtin(""), 0.0)).unwrap_err().to_string();
        assert!(e.starts_with("ensemble: the ensemble section is host only"), "{e}");
        let (s, e) = from_json(&paper_text("null", 0.0)).unwrap();
        assert_eq!((s.grid.nx, e), (5, None));
    }

    #[test]
    fn relative_files_are_taken_from_the_scenario_directory() {
        let text = paper_text(r#"{"file": {"path": "members.nc"}}"#, 0.0);
        let (_, e) = from_json(&text).unwrap();
        let mut e = e.unwrap();
        e.resolve(Path::new("/data/run"));
        assert_eq!(
            e,
            EnsembleSpec::File(FileSpec {
                path: PathBuf::from("/data/run/members.nc"),
                variable: "field".into(),
                localisation: None
            })
        );
    }

    #[test]
    fn to_json_reads_back() {
        let spec = EnsembleSpec::Builtin(BuiltinSpec {
            members: 4,
            variance: 2.0,
            length: 7.5,
            seed: 9,
            current: [0.25, -0.5],
            diffusion: 0.0,
            inflation: 1.01,
            localisation: Some(Some(LocalisationSpec { radius: 20.0, current: None })),
            exact: true,
        });
        let s = crate::preset::paper(&crate::preset::PaperOptions { grid: 5, steps: 4, ..Default::default() }).unwrap();
        let mut s = s;
        s.field.w = CellSpec::Uniform(0.0);
        let place = crate::preset::monterey_bay(crate::format::geography::ProjectionSpec::Local);
        let text = to_json(&s, Some(&spec), Some(&place)).unwrap();
        let (back, e) = from_json(&text).unwrap();
        assert_eq!((back, e), (s.clone(), Some(spec.clone())));
        assert_eq!(geography::from_json(&text).unwrap(), Some(place));
        // Absent (the rule) and `null` (none) stay apart through the text.
        for (localisation, radius) in [(None, None), (Some(None), None)] {
            let EnsembleSpec::Builtin(mut b) = spec.clone() else { unreachable!() };
            b.localisation = localisation.clone();
            let spec = EnsembleSpec::Builtin(b);
            let text = to_json(&s, Some(&spec), None).unwrap();
            assert_eq!(text.contains("\"localisation\": null"), matches!(localisation, Some(None)), "{text}");
            let (_, e) = from_json(&text).unwrap();
            assert_eq!(e.as_ref(), Some(&spec));
            assert_eq!(spec.radius(), radius);
        }
        let EnsembleSpec::Builtin(mut sampled) = spec.clone() else { unreachable!() };
        (sampled.localisation, sampled.exact) = (None, false);
        assert_eq!(EnsembleSpec::Builtin(sampled).radius(), Some(RADIUS_PER_LENGTH * 7.5));
    }
}

//! The host side of the scenario format: JSON text, postcard bytes, and validation through the
//! device's own decoder.
//!
//! The host works with [`HostScenario`], dao-core's [`ScenarioIn`] with [`FloatVec`] arrays and a growable vehicle list. Its
//! JSON form is the same structure (documented field by field in `docs/scenario.md`); its
//! postcard form is exactly what a vehicle receives. Every scenario the host reads, whatever
//! its file format, is turned into postcard bytes and checked with
//! [`dao_core::scenario::load`], so the host accepts a scenario exactly when a vehicle would
//! (up to the host's larger capacities, [`crate::capacity`]).
//!
//! Reading JSON is strict: the `version` is checked before anything else (so a newer file is
//! reported as such instead of as a confusing parse error), a member the format does not know is
//! an error (a misspelt `"betta"` is not silently ignored), and every parse error names the
//! member path and serde_json's line and column.
//!
//! JSON -> postcard -> JSON is exact: serde_json writes every `f64` in its shortest round-trip
//! form, and dao-host enables serde_json's `float_roundtrip` feature so that reading is
//! correctly rounded too (the default parser may be one unit in the last place off, which the
//! round-trip tests catch).

use std::path::Path;

use dao_core::scenario::{FORMAT_VERSION, ScenarioIn, VehicleSpec};

use crate::capacity::HostControls;
use crate::error::{Error, InFile, Result};
use crate::format::float_vec::FloatVec;
use crate::format::invalid::Invalid;
use crate::format::io::{self, Format};
use crate::format::json_text;

/// The name of the host-only top-level member of a JSON scenario that holds an ensemble
/// ([`crate::format::ensemble`] reads it; this module refuses it).
pub const ENSEMBLE_MEMBER: &str = "ensemble";

/// The name of the host-only member that places the grid on the Earth
/// ([`crate::format::geography`]).
pub const GEOGRAPHY_MEMBER: &str = "geography";

/// A scenario as the host holds it: owned arrays and any number of vehicles.
pub type HostScenario = ScenarioIn<FloatVec, Vec<VehicleSpec<FloatVec>>>;

/// Parses the JSON form. The error message names the member path and the line and column, for
/// example `vehicles[0].sensor.camera.beta: invalid type: string "x", expected f64 at line 40
/// column 19`.
///
/// A top-level `ensemble` member (host only, [`crate::format::ensemble`]) is refused here with
/// a message saying which commands read it; [`crate::format::ensemble::from_json`] reads it.
pub fn from_json(text: &str) -> std::result::Result<HostScenario, Invalid> {
    from_json_with(text, &[])
}

/// [`from_json`], except that the top-level members named in `host_members` are skipped (their
/// own parser reads them from the same text, so line and column numbers stay those of the
/// file).
pub(crate) fn from_json_with(text: &str, host_members: &[&str]) -> std::result::Result<HostScenario, Invalid> {
    check_json_version(text)?;
    let mut unknown: Option<String> = None;
    let mut de = serde_json::Deserializer::from_str(text);
    let mut note = |path: serde_ignored::Path<'_>| {
        let name = member_path(&path);
        if unknown.is_none() && !host_members.contains(&name.as_str()) {
            unknown = Some(name);
        }
    };
    let scenario: HostScenario = serde_path_to_error::deserialize(serde_ignored::Deserializer::new(&mut de, &mut note))
        .map_err(|e| json_error(text, e))?;
    de.end().map_err(|e| Invalid::Syntax(with_hint(text, e.to_string(), &e)))?;
    if let Some(path) = unknown {
        let readers = match path.as_str() {
            ENSEMBLE_MEMBER => Some(
                "`dao-host plan`, `dao-host eval` and `dao-host ensemble write` read it; postcard scenarios and the other commands do not carry it (remove it to use the diagonal field)",
            ),
            GEOGRAPHY_MEMBER => Some(
                "`dao-host plan`, `dao-host export` and the other commands that read JSON scenarios take it; postcard scenarios do not carry it (a vehicle plans in grid units)",
            ),
            _ => None,
        };
        if let Some(readers) = readers {
            return Err(Invalid::HostOnly { member: path, readers });
        }
        return Err(Invalid::Unknown { member: path });
    }
    Ok(scenario)
}

/// Checks the `version` member of a JSON scenario before the rest is parsed.
pub(crate) fn check_json_version(text: &str) -> std::result::Result<(), Invalid> {
    #[derive(serde::Deserialize)]
    #[serde(expecting = "a JSON object (a scenario)")]
    struct Probe {
        version: Option<u64>,
    }
    let probe: Probe = serde_path_to_error::deserialize(&mut serde_json::Deserializer::from_str(text))
        .map_err(|e| json_error(text, e))?;
    match probe.version {
        Some(found) if found != u64::from(FORMAT_VERSION) => Err(Invalid::Version { found }),
        _ => Ok(()),
    }
}

/// A JSON error as one line: the member path (when known), serde_json's message with its line
/// and column, and a hint for the usual mistakes.
pub fn json_error(text: &str, e: serde_path_to_error::Error<serde_json::Error>) -> Invalid {
    let path = e.path().to_string();
    let inner = e.into_inner();
    if let Some(message) = over_capacity(&path, &inner) {
        return Invalid::Syntax(message);
    }
    let message = if path == "." { inner.to_string() } else { format!("{path}: {inner}") };
    Invalid::Syntax(with_hint(text, message, &inner))
}

/// The lists of the wire format with a fixed capacity (the last part of their member path):
/// a longer one is refused by heapless as `invalid length N, expected a sequence`, which
/// [`json_error`] restates with the limit.
const CAPACITIES: [(&str, &str, usize); 5] = [
    ("bumps", "bumps", dao_core::field::MAX_BUMPS),
    ("fixed_sensors", "fixed sensors", dao_core::problem::MAX_FIXED),
    ("schedule.steps", "schedule steps", dao_core::sensor::MAX_SCHEDULE_STEPS),
    ("penalties.running", "running penalties", dao_core::cost::MAX_RUNNING),
    ("penalties.terminal", "terminal penalties", dao_core::cost::MAX_TERMINAL),
];

/// `path: N what exceed the limit of M (line L column C)` for a list past its capacity.
fn over_capacity(path: &str, e: &serde_json::Error) -> Option<String> {
    let text = e.to_string();
    let n = text.strip_prefix("invalid length ")?.split(',').next()?.parse::<usize>().ok()?;
    let (_, what, max) = CAPACITIES.iter().find(|(suffix, _, _)| path.ends_with(suffix))?;
    (n > *max)
        .then(|| format!("{path}: {n} {what} exceed the limit of {max} (line {} column {})", e.line(), e.column()))
}

/// `message` with a hint when the error is a non-finite number.
fn with_hint(text: &str, message: String, e: &serde_json::Error) -> String {
    let at = text.lines().nth(e.line().saturating_sub(1)).and_then(|l| l.get(e.column().saturating_sub(1)..));
    let non_finite = ["NaN", "nan", "Infinity", "-Infinity", "inf", "-inf"];
    if at.is_some_and(|rest| non_finite.iter().any(|w| rest.starts_with(w))) {
        format!("{message} (NaN and infinities are not JSON numbers; every value must be finite)")
    } else if message.contains("number out of range") {
        format!("{message} (every value must be a finite f64)")
    } else {
        message
    }
}

/// A serde_ignored path as the error messages write member paths: `vehicles[0].sensor.camera`.
fn member_path(path: &serde_ignored::Path<'_>) -> String {
    use serde_ignored::Path as P;
    match path {
        P::Root => String::new(),
        P::Seq { parent, index } => format!("{}[{index}]", member_path(parent)),
        P::Map { parent, key } => {
            let p = member_path(parent);
            if p.is_empty() { key.clone() } else { format!("{p}.{key}") }
        }
        P::Some { parent } | P::NewtypeStruct { parent } | P::NewtypeVariant { parent } => member_path(parent),
    }
}

/// The JSON form, in dao-host's layout (see [`crate::format::json_text`]).
pub fn to_json(scenario: &HostScenario) -> Result<String> {
    json_text::to_text(scenario)
}

/// The JSON form with host-only members added after the ordinary ones: `(name, JSON text of
/// the value)` in order.
pub fn to_json_with(scenario: &HostScenario, members: &[(&str, String)]) -> Result<String> {
    let text = to_json(scenario)?;
    let mut body = text
        .trim_end()
        .strip_suffix('}')
        .ok_or_else(|| Error::internal("the scenario's JSON text does not end in a closing brace"))?
        .trim_end()
        .to_string();
    for (name, value) in members {
        body.push_str(&format!(",\n  \"{name}\": {}", value.trim_end().replace('\n', "\n  ")));
    }
    Ok(body + "\n}\n")
}

/// The postcard form: the wire bytes a vehicle receives, led by the format version.
pub fn to_postcard(scenario: &HostScenario) -> Result<Vec<u8>> {
    postcard::to_stdvec(scenario).map_err(|e| Error::internal(format_args!("postcard encoding: {e}")))
}

/// Decodes and validates `bytes` exactly as a vehicle does ([`dao_core::scenario::load`], in
/// `f64`, with the host's capacities), then holds it to the host's limits on the grid's cells
/// and the forecast ([`crate::footprint`]).
pub fn validate(bytes: &[u8]) -> dao_core::Result<()> {
    use crate::footprint::{MAX_CELLS, MAX_FORECAST};
    use dao_core::error::Location;
    let mut controls = Box::new(HostControls::<f64>::empty());
    let loaded = dao_core::scenario::load::<f64, crate::capacity::Grown>(bytes, &mut controls)?;
    let (cells, forecast) = (loaded.problem.grid().cells(), loaded.problem.forecast());
    let within = |name, value: usize, max: usize, reason| {
        if value <= max {
            return Ok(());
        }
        let (value, max) = (value as f64, max as f64);
        Err(dao_core::Error::Range { at: Location::field(name), value, min: 1.0, max, reason })
    };
    within("grid", cells, MAX_CELLS, "cells nx * ny of the host's largest grid, 2^20")?;
    within("horizon.forecast", forecast, MAX_FORECAST as usize, "the host's longest forecast, in steps")?;
    // One evaluation sweeps every cell through every step for every sensor.
    let sensors = loaded.problem.fleet().len() + loaded.problem.fixed_sensors().len();
    let work = crate::footprint::product(&[cells as u64, loaded.problem.steps() as u64, sensors as u64]);
    let limit = crate::footprint::work_allowance();
    if work > limit {
        return Err(dao_core::Error::Range {
            at: Location::field("horizon.steps"),
            value: work as f64,
            min: 1.0,
            max: limit as f64,
            reason: "cells x steps x sensors of one evaluation, at most DAO_WORK_LIMIT",
        });
    }
    Ok(())
}

/// The owned scenario of validated postcard `bytes`.
pub fn from_postcard(bytes: &[u8]) -> dao_core::Result<HostScenario> {
    validate(bytes)?;
    postcard::from_bytes(bytes).map_err(|_| dao_core::Error::Decode { reason: "malformed scenario bytes" })
}

/// Reads the scenario file `path` (postcard if it ends in `.dao`, JSON otherwise) and returns
/// its validated postcard bytes. Errors name the file.
pub fn read_bytes(path: &Path) -> Result<Vec<u8>> {
    read_as(path, Format::of_path(path))
}

/// Reads the scenario file `path` in the given format and returns its validated postcard bytes.
pub fn read_as(path: &Path, format: Format) -> Result<Vec<u8>> {
    let label = path.display();
    let bytes = match format {
        Format::Postcard => {
            let bytes = io::read_bytes(path)?;
            if bytes.trim_ascii_start().starts_with(b"{") {
                return Err(Error::input(
                    label,
                    "this looks like JSON text, not a postcard scenario (see `dao-host encode`)",
                ));
            }
            bytes
        }
        Format::Json => {
            let bytes = io::read_bytes(path)?;
            let text = String::from_utf8(bytes).map_err(|e| {
                let at = e.utf8_error().valid_up_to();
                Error::input(
                    &label,
                    format_args!("not UTF-8 JSON text (invalid byte at offset {at}; postcard files must end in .dao)"),
                )
            })?;
            let scenario = from_json(&text).in_file(&label)?;
            to_postcard(&scenario)?
        }
    };
    validate(&bytes).in_file(&label)?;
    Ok(bytes)
}

/// Encodes a scenario built on the host into validated postcard bytes; `source` names it in
/// errors (for example `preset paper`).
pub fn encode_checked(scenario: &HostScenario, source: &str) -> Result<Vec<u8>> {
    let bytes = to_postcard(scenario)?;
    validate(&bytes).map_err(|e| Error::input(source, e))?;
    Ok(bytes)
}

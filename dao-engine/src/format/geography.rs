//! The host-only `geography` member of a JSON scenario: where the grid lies on the Earth and how
//! long a time step lasts, so that plans can be flown ([`crate::geography`] projects with it,
//! [`crate::export`] writes what autopilots load).
//!
//! ```json
//! "geography": {"origin": {"lat": 36.6, "lon": -122.1}, "projection": "local",
//!               "metres_per_unit": 200, "step_seconds": 60, "altitude": 50}
//! ```
//!
//! - `origin`: the grid's point `(0, 0)`, degrees on WGS 84;
//! - `projection`: `"local"` (an azimuthal equidistant plane about the origin, for areas up to
//!   a few tens of kilometres) or `{"utm": {"zone": 10, "south": false}}` (either member may be
//!   left out: the zone is then the origin's standard 6-degree zone, the hemisphere the
//!   origin's);
//! - `metres_per_unit`: metres per grid length unit (default 1: the grid is in metres). The
//!   grid's `x` points east and `y` north of the origin (grid north for UTM);
//! - `step_seconds`: the duration of one time step, seconds;
//! - `altitude`: the height of exported waypoints above the home position, metres (default 0,
//!   for boats).
//!
//! Postcard scenarios do not carry it: a vehicle plans in grid units and steps.

use serde::{Deserialize, Serialize};

use crate::format::invalid::Invalid;
use crate::format::scenario::{self, GEOGRAPHY_MEMBER};

/// Largest `metres_per_unit`, `step_seconds` and `|altitude|`.
pub const GEOGRAPHY_LIMIT: f64 = 1e6;

/// A latitude and a longitude, degrees (WGS 84).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LatLon {
    /// Latitude, degrees north, `-90..=90`.
    pub lat: f64,
    /// Longitude, degrees east, `-180..=180`.
    pub lon: f64,
}

/// The map projection from the Earth to the grid.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum ProjectionSpec {
    /// Azimuthal equidistant about the origin (distances and bearings from the origin are those
    /// of the geodesic on the ellipsoid): for a small area.
    Local,
    /// Universal Transverse Mercator, offset so that the origin is the grid's `(0, 0)`: for a
    /// large area.
    Utm {
        /// Zone `1..=60`; the origin's standard zone when absent.
        #[serde(default)]
        zone: Option<u8>,
        /// Southern hemisphere; the origin's hemisphere when absent.
        #[serde(default)]
        south: Option<bool>,
    },
}

/// The `geography` member.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GeographySpec {
    /// The grid's point `(0, 0)`.
    pub origin: LatLon,
    /// How the Earth is mapped to the grid.
    pub projection: ProjectionSpec,
    /// Metres per grid length unit.
    #[serde(default = "one")]
    pub metres_per_unit: f64,
    /// Duration of one time step, seconds.
    pub step_seconds: f64,
    /// Height of exported waypoints above the home position, metres.
    #[serde(default)]
    pub altitude: f64,
}

fn one() -> f64 {
    1.0
}

impl GeographySpec {
    /// Checks every member's range; errors name the member (`geography.origin.lat`, ...).
    pub fn check(&self) -> std::result::Result<(), Invalid> {
        let at = |m: &str| format!("{GEOGRAPHY_MEMBER}.{m}");
        let LatLon { lat, lon } = self.origin;
        if !(-90.0..=90.0).contains(&lat) {
            return Err(Invalid::rule(at("origin.lat"), format!("must be a latitude in -90..=90 degrees, got {lat}")));
        }
        if !(-180.0..=180.0).contains(&lon) {
            return Err(Invalid::rule(
                at("origin.lon"),
                format!("must be a longitude in -180..=180 degrees, got {lon}"),
            ));
        }
        if let ProjectionSpec::Utm { zone, .. } = self.projection {
            if !(-80.0..=84.0).contains(&lat) {
                let rule = format!("UTM covers latitudes -80..=84 degrees, got {lat} (use \"local\" near the poles)");
                return Err(Invalid::rule(at("origin.lat"), rule));
            }
            if let Some(z) = zone
                && !(1..=60).contains(&z)
            {
                return Err(Invalid::rule(at("projection.utm.zone"), format!("must be in 1..=60, got {z}")));
            }
        }
        let positive = [("metres_per_unit", self.metres_per_unit), ("step_seconds", self.step_seconds)];
        for (name, v) in positive {
            if !(v > 0.0 && v <= GEOGRAPHY_LIMIT) {
                return Err(Invalid::rule(at(name), format!("must be in (0, {GEOGRAPHY_LIMIT}], got {v}")));
            }
        }
        if !(self.altitude.is_finite() && self.altitude.abs() <= GEOGRAPHY_LIMIT) {
            let rule = format!("must be in -{GEOGRAPHY_LIMIT}..={GEOGRAPHY_LIMIT} metres, got {}", self.altitude);
            return Err(Invalid::rule(at("altitude"), rule));
        }
        Ok(())
    }

    /// The UTM zone and hemisphere of a `utm` projection, filled in from the origin where the
    /// spec leaves them out (the standard 6-degree zones, without the Norway and Svalbard
    /// exceptions).
    pub fn utm_zone(&self) -> Option<(u8, bool)> {
        let ProjectionSpec::Utm { zone, south } = self.projection else { return None };
        let standard = (((self.origin.lon + 180.0) / 6.0).floor() as i64).clamp(0, 59) as u8 + 1;
        Some((zone.unwrap_or(standard), south.unwrap_or(self.origin.lat < 0.0)))
    }
}

/// The `geography` member of a JSON scenario, validated, if it has one. Errors name the member
/// path (and, for parse errors, the line and column).
pub fn from_json(text: &str) -> std::result::Result<Option<GeographySpec>, Invalid> {
    #[derive(Deserialize)]
    #[serde(expecting = "a JSON object (a scenario)")]
    struct Probe {
        #[serde(default)]
        geography: Option<serde_json::Value>,
    }
    let probe: Probe = serde_path_to_error::deserialize(&mut serde_json::Deserializer::from_str(text))
        .map_err(|e| scenario::json_error(text, e))?;
    let Some(value) = probe.geography else { return Ok(None) };
    let spec: GeographySpec = serde_path_to_error::deserialize(value).map_err(|e| {
        let path = e.path().to_string();
        Invalid::Syntax(format!("{GEOGRAPHY_MEMBER}.{path}: {}", e.into_inner()))
    })?;
    spec.check()?;
    Ok(Some(spec))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn member(geography: &str) -> String {
        format!("{{\"version\": 1, \"geography\": {geography}}}")
    }

    #[test]
    fn both_projections_read_with_their_defaults() {
        let local = r#"{"origin": {"lat": 46.4, "lon": 6.5}, "projection": "local", "step_seconds": 30}"#;
        let spec = from_json(&member(local)).unwrap().unwrap();
        assert_eq!((spec.metres_per_unit, spec.altitude, spec.projection), (1.0, 0.0, ProjectionSpec::Local));
        let utm = r#"{"origin": {"lat": -33.9, "lon": 151.2}, "projection": {"utm": {}}, "step_seconds": 30}"#;
        let spec = from_json(&member(utm)).unwrap().unwrap();
        // 151.2 E lies in zone 56 (150..156 E); the origin is south of the equator.
        assert_eq!(spec.utm_zone(), Some((56, true)));
        assert_eq!(from_json("{\"version\": 1}").unwrap(), None);
    }

    #[test]
    fn bad_members_are_named() {
        let cases = [
            (r#"{"origin": {"lat": 91, "lon": 0}, "projection": "local", "step_seconds": 1}"#, "geography.origin.lat"),
            (r#"{"origin": {"lat": 0, "lon": 181}, "projection": "local", "step_seconds": 1}"#, "geography.origin.lon"),
            (
                r#"{"origin": {"lat": 85, "lon": 0}, "projection": {"utm": {}}, "step_seconds": 1}"#,
                "geography.origin.lat",
            ),
            (
                r#"{"origin": {"lat": 0, "lon": 0}, "projection": {"utm": {"zone": 61}}, "step_seconds": 1}"#,
                "geography.projection.utm.zone",
            ),
            (r#"{"origin": {"lat": 0, "lon": 0}, "projection": "local", "step_seconds": 0}"#, "geography.step_seconds"),
            (
                r#"{"origin": {"lat": 0, "lon": 0}, "projection": "local", "step_seconds": 1, "metres_per_unit": -2}"#,
                "geography.metres_per_unit",
            ),
            (
                r#"{"origin": {"lat": 0, "lon": 0}, "projection": "local", "step_seconds": 1, "altitude": 1e9}"#,
                "geography.altitude",
            ),
            (
                r#"{"origin": {"lat": 0, "lon": 0}, "projection": "mercator", "step_seconds": 1}"#,
                "geography.projection",
            ),
            (r#"{"origin": {"lat": 0, "lon": 0}, "projection": "local", "step": 1}"#, "geography"),
        ];
        for (text, named) in cases {
            let e = from_json(&member(text)).unwrap_err().to_string();
            assert!(e.starts_with(named), "{text}: {e}");
        }
    }
}

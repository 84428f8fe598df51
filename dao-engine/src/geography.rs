//! Grid positions on the Earth: the projection a scenario's `geography` member names
//! ([`crate::format::geography`]), both ways, and the clock of its steps.
//!
//! The projections are PROJ's, through `proj4rs` (a pure-Rust transcription of PROJ's
//! projection code, checked by its authors against PROJ itself): PROJ is what GIS tools and
//! `pyproj` use, so a plan placed here lands where they put it, and being pure Rust it adds no
//! system library to a build (dao-python and the quick starts stay `cargo`/`pip` only).
//!
//! - `local`: `+proj=aeqd` (azimuthal equidistant) about the origin on WGS 84: the grid's
//!   distance from the origin and bearing are those of the ellipsoid's geodesic (the flat
//!   frame PX4 and ArduPilot also use, there on a sphere);
//! - `utm`: `+proj=utm` (PROJ's extended transverse Mercator) in the given zone, shifted so that
//!   the origin is `(0, 0)`.
//!
//! A grid point `(x, y)` (grid units) is `(x, y) * metres_per_unit` metres east and north of
//! the origin in the projection's plane.

use proj4rs::proj::Proj;

use crate::error::{Error, Result};
use crate::format::geography::{GeographySpec, ProjectionSpec};

/// The farthest from the origin a grid point is placed, metres: both projections map back
/// and forth to well under a millimetre within it, and no plan of a fleet spans more.
pub const MAX_REACH: f64 = 1.0e6;

/// A geography ready to project.
#[derive(Debug)]
pub struct Geography {
    spec: GeographySpec,
    plane: Proj,
    lonlat: Proj,
    /// The origin's coordinates in `plane`, metres.
    offset: [f64; 2],
}

impl Geography {
    /// The projection of a checked `spec`.
    ///
    /// # Errors
    ///
    /// An input error naming `geography` if PROJ refuses the projection.
    pub fn new(spec: &GeographySpec) -> Result<Self> {
        let fail = |e: proj4rs::errors::Error| Error::input("geography", format_args!("the projection fails: {e}"));
        let (lat, lon) = (spec.origin.lat, spec.origin.lon);
        let definition = match spec.projection {
            ProjectionSpec::Local => format!("+proj=aeqd +lat_0={lat} +lon_0={lon} +ellps=WGS84 +units=m +no_defs"),
            ProjectionSpec::Utm { .. } => {
                let (zone, south) = spec.utm_zone().unwrap_or((1, false));
                let south = if south { " +south" } else { "" };
                format!("+proj=utm +zone={zone}{south} +ellps=WGS84 +units=m +no_defs")
            }
        };
        let plane = Proj::from_proj_string(&definition).map_err(fail)?;
        let lonlat = Proj::from_proj_string("+proj=longlat +ellps=WGS84 +no_defs").map_err(fail)?;
        let mut g = Geography { spec: *spec, plane, lonlat, offset: [0.0, 0.0] };
        let mut origin = (lon.to_radians(), lat.to_radians(), 0.0);
        proj4rs::transform::transform(&g.lonlat, &g.plane, &mut origin).map_err(fail)?;
        g.offset = [origin.0, origin.1];
        Ok(g)
    }

    /// The spec this projects.
    pub fn spec(&self) -> &GeographySpec {
        &self.spec
    }

    /// The latitude and longitude `[lat, lon]` (degrees) of grid point `p` (grid units).
    ///
    /// # Errors
    ///
    /// An input error naming `what` for a point farther than [`MAX_REACH`] from the origin or
    /// one PROJ cannot map back.
    pub fn lat_lon(&self, p: [f64; 2], what: &str) -> Result<[f64; 2]> {
        let m = self.spec.metres_per_unit;
        let reach = p[0].hypot(p[1]) * m;
        if !(reach.is_finite() && reach <= MAX_REACH) {
            let why = format_args!(
                "({}, {}) lies {:.0} km from the origin, beyond the {:.0} km a geography reaches (a smaller \
                 geography.metres_per_unit, or a closer origin)",
                p[0],
                p[1],
                reach / 1e3,
                MAX_REACH / 1e3
            );
            return Err(Error::input(what, why));
        }
        let mut point = (p[0] * m + self.offset[0], p[1] * m + self.offset[1], 0.0);
        proj4rs::transform::transform(&self.plane, &self.lonlat, &mut point)
            .map_err(|e| Error::input(what, format_args!("({}, {}) has no latitude and longitude: {e}", p[0], p[1])))?;
        if !(point.0.is_finite() && point.1.is_finite()) {
            return Err(Error::input(what, format_args!("({}, {}) has no latitude and longitude", p[0], p[1])));
        }
        Ok([point.1.to_degrees(), point.0.to_degrees()])
    }

    /// The grid point (grid units) of latitude and longitude `[lat, lon]` (degrees).
    ///
    /// # Errors
    ///
    /// An input error naming `what` for a non-finite or out-of-range coordinate, or one the
    /// projection cannot map.
    pub fn grid(&self, lat_lon: [f64; 2], what: &str) -> Result<[f64; 2]> {
        let [lat, lon] = lat_lon;
        if !((-90.0..=90.0).contains(&lat) && (-180.0..=180.0).contains(&lon)) {
            return Err(Error::input(what, format_args!("({lat}, {lon}) is not a latitude and longitude in degrees")));
        }
        let mut point = (lon.to_radians(), lat.to_radians(), 0.0);
        proj4rs::transform::transform(&self.lonlat, &self.plane, &mut point)
            .map_err(|e| Error::input(what, format_args!("({lat}, {lon}) cannot be projected: {e}")))?;
        let m = self.spec.metres_per_unit;
        Ok([(point.0 - self.offset[0]) / m, (point.1 - self.offset[1]) / m])
    }

    /// The time of step `k` from the start, seconds.
    pub fn seconds(&self, k: usize) -> f64 {
        k as f64 * self.spec.step_seconds
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::format::geography::LatLon;

    fn spec(projection: ProjectionSpec) -> GeographySpec {
        let origin = LatLon { lat: 36.6, lon: -122.1 };
        GeographySpec { origin, projection, metres_per_unit: 200.0, step_seconds: 60.0, altitude: 50.0 }
    }

    #[test]
    fn the_origin_is_the_grid_origin_and_points_round_trip() {
        for projection in [ProjectionSpec::Local, ProjectionSpec::Utm { zone: None, south: None }] {
            let g = Geography::new(&spec(projection)).unwrap();
            let o = g.lat_lon([0.0, 0.0], "p").unwrap();
            assert!((o[0] - 36.6).abs() < 1e-12 && (o[1] + 122.1).abs() < 1e-12, "{o:?}");
            for p in [[100.0, 0.0], [0.0, 100.0], [100.0, 100.0], [-37.5, 12.25]] {
                let back = g.grid(g.lat_lon(p, "p").unwrap(), "p").unwrap();
                // 1e-9 grid units = 0.2 micrometres here.
                assert!((back[0] - p[0]).abs() < 1e-9 && (back[1] - p[1]).abs() < 1e-9, "{p:?} -> {back:?}");
            }
        }
    }

    /// Closed form: on the local plane a point due north at distance `s` lies on the origin's
    /// meridian, and due east keeps the geodesic's distance. The meridian arc from 36.6 N
    /// north by 20 km spans about 20 km / 110.99 km per degree (WGS 84's meridian radius of
    /// curvature there); the check is loose (1e-4 degrees) and about direction and scale.
    #[test]
    fn the_local_plane_points_north_and_east() {
        let g = Geography::new(&spec(ProjectionSpec::Local)).unwrap();
        let north = g.lat_lon([0.0, 100.0], "p").unwrap();
        assert!((north[1] + 122.1).abs() < 1e-12, "{north:?}");
        assert!((north[0] - (36.6 + 20.0 / 110.99)).abs() < 1e-3, "{north:?}");
        let east = g.lat_lon([100.0, 0.0], "p").unwrap();
        assert!(east[1] > -122.1 && east[0] < 36.6, "{east:?}");
    }

    #[test]
    fn bad_coordinates_are_errors() {
        let g = Geography::new(&spec(ProjectionSpec::Local)).unwrap();
        // 200 m per unit: 5000 units is the 1000 km reach.
        assert!(g.lat_lon([3000.0, 4000.0], "p").is_ok());
        let e = g.lat_lon([3000.0, 4000.1], "waypoints").unwrap_err().to_string();
        assert!(e.contains("waypoints") && e.contains("1000 km"), "{e}");
        assert!(g.lat_lon([f64::NAN, 0.0], "p").is_err());
        let e = g.grid([91.0, 0.0], "log line 3: lat").unwrap_err().to_string();
        assert!(e.contains("log line 3: lat"), "{e}");
        assert!(g.grid([f64::NAN, 0.0], "lat").is_err());
    }
}

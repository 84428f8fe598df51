//! Plans in the files that ground stations and autopilots load: QGroundControl `.plan`
//! missions, MAVLink waypoint text (`QGC WPL 110`) and GeoJSON (RFC 7946), from a plan's
//! waypoints and a scenario's [`Geography`].
//!
//! **Thinning.** A plan has a position per step; a mission needs far fewer. [`Thinning`] keeps
//! step 0, the last step, and in between either every `n`th step or, with a tolerance `d`
//! metres, as few steps as keep the flown path within `d` of the plan *in time*: between two
//! kept steps `a < b` the vehicle is taken to fly the straight line at constant speed, so each
//! dropped step `m` must lie within `d` metres (in the projection's plane) of the point
//! `(m - a) / (b - a)` of the way from `a` to `b`. The greedy scan extends each segment as far
//! as the rule allows, at most [`MAX_SEGMENT`] steps. Every kept waypoint carries its step, its
//! time (`step * step_seconds`) and the ground speed of the segment that reaches it.
//!
//! **The files.**
//!
//! - `.plan` (QGroundControl's JSON, one per vehicle): the home position at the start, then a
//!   `MAV_CMD_NAV_WAYPOINT` (16) per kept step at the geography's altitude above home (frame
//!   `MAV_FRAME_GLOBAL_RELATIVE_ALT`, 3), and a `MAV_CMD_DO_CHANGE_SPEED` (178, ground speed)
//!   before every waypoint whose segment speed differs from the last one commanded by more than
//!   [`SPEED_STEP`];
//! - `.waypoints` (`QGC WPL 110`, one per vehicle): the same items as text (item 0 the home);
//! - `.geojson` (one for the plan): per vehicle its path (a `LineString` with a time per
//!   vertex, property `times`), its waypoints and its start (`Point`s), the target region (a
//!   `MultiPolygon` of the cells with `t > 0`: rectangles, each a row's run of such cells
//!   stacked over the following rows that repeat it, with a vertex at every cell corner along
//!   its edges so that it follows the grid's lines on the map) and
//!   the forecast variance (a `Polygon` per cell with property `variance`). Every feature has a
//!   `kind`; positions are `[longitude, latitude]`.
//!
//! A cell is the square of one grid spacing about its grid point.

use std::path::{Path, PathBuf};

use dao_core::grid::Grid;
use serde_json::{Value, json};

use crate::error::{Error, InFile, Result};
use crate::format::controls_file::ControlTable;
use crate::format::ensemble::HostFile;
use crate::format::io::write_atomic;
use crate::format::staging::Staging;
use crate::geography::Geography;
use crate::session::Session;

/// Most steps between two kept waypoints under a tolerance.
pub const MAX_SEGMENT: usize = 256;

/// The change of segment speed (m/s) that makes a `.plan` or `.waypoints` file command a new
/// speed.
pub const SPEED_STEP: f64 = 0.05;

/// How a path is thinned to waypoints (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Thinning {
    /// Every `n`th step (`n >= 1`), and the last.
    Every(usize),
    /// As few steps as keep the path within this many metres, in time.
    Tolerance(f64),
}

impl Thinning {
    /// Checks the rule; errors name `name` (the flag or argument).
    ///
    /// # Errors
    ///
    /// An input error for `n = 0` or a tolerance that is not a finite number `>= 0`.
    pub fn check(self, name: &str) -> Result<Self> {
        match self {
            Thinning::Every(0) => Err(Error::input(name, "must be a step count >= 1, got 0")),
            Thinning::Tolerance(d) if !(d.is_finite() && d >= 0.0) => {
                Err(Error::input(name, format_args!("must be a distance in metres >= 0, got {d}")))
            }
            rule => Ok(rule),
        }
    }
}

/// One kept waypoint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Waypoint {
    /// The plan's step.
    pub step: usize,
    /// Seconds from the start.
    pub time: f64,
    /// Latitude and longitude, degrees.
    pub lat_lon: [f64; 2],
    /// The ground speed of the segment from the previous waypoint (m/s; 0 for the first).
    pub speed: f64,
}

/// The steps kept from `path` (grid units, one position per step) by `rule`, with
/// `metres_per_unit`: always step 0 and the last.
pub fn thin(path: &[[f64; 2]], rule: Thinning, metres_per_unit: f64) -> Vec<usize> {
    let last = path.len().saturating_sub(1);
    let mut kept = vec![0];
    match rule {
        Thinning::Every(n) => kept.extend((1..=last).filter(|k| k % n.max(1) == 0 || *k == last)),
        Thinning::Tolerance(d) => {
            let within = |a: usize, b: usize| {
                (a + 1..b).all(|m| {
                    let s = (m - a) as f64 / (b - a) as f64;
                    let dx = path[a][0] + s * (path[b][0] - path[a][0]) - path[m][0];
                    let dy = path[a][1] + s * (path[b][1] - path[a][1]) - path[m][1];
                    (dx * dx + dy * dy).sqrt() * metres_per_unit <= d
                })
            };
            let mut a = 0;
            while a < last {
                let mut b = a + 1;
                while b < last && b - a < MAX_SEGMENT && within(a, b + 1) {
                    b += 1;
                }
                kept.push(b);
                a = b;
            }
        }
    }
    kept.dedup();
    kept
}

/// The waypoints of one vehicle's `path` (grid units, steps `0..=K`) under `rule`.
///
/// # Errors
///
/// A position the projection cannot map, naming `what`.
pub fn waypoints(geo: &Geography, path: &[[f64; 2]], rule: Thinning, what: &str) -> Result<Vec<Waypoint>> {
    let m = geo.spec().metres_per_unit;
    let mut out: Vec<Waypoint> = Vec::new();
    for k in thin(path, rule, m) {
        let lat_lon = geo.lat_lon(path[k], what)?;
        let speed = match out.last() {
            Some(prev) => {
                let p = path[prev.step];
                let metres = ((path[k][0] - p[0]).powi(2) + (path[k][1] - p[1]).powi(2)).sqrt() * m;
                metres / (geo.seconds(k) - prev.time)
            }
            None => 0.0,
        };
        out.push(Waypoint { step: k, time: geo.seconds(k), lat_lon, speed });
    }
    Ok(out)
}

/// A MAVLink mission item: `(frame, command, params 1..=7)`.
type Item = (u8, u16, [f64; 7]);

/// `MAV_CMD_NAV_WAYPOINT`.
pub const NAV_WAYPOINT: u16 = 16;
/// `MAV_CMD_DO_CHANGE_SPEED`.
pub const DO_CHANGE_SPEED: u16 = 178;
/// `MAV_FRAME_GLOBAL_RELATIVE_ALT`.
const FRAME_RELATIVE: u8 = 3;
/// `MAV_FRAME_MISSION`.
const FRAME_MISSION: u8 = 2;

/// The mission items of one vehicle after its home: waypoints and speed changes.
fn items(track: &[Waypoint], altitude: f64) -> Vec<Item> {
    let mut items = Vec::new();
    let mut commanded: Option<f64> = None;
    for w in track {
        if w.step > 0 && commanded.is_none_or(|c| (c - w.speed).abs() > SPEED_STEP) {
            // Ground speed (1), the speed, throttle unchanged (-1).
            items.push((FRAME_MISSION, DO_CHANGE_SPEED, [1.0, w.speed, -1.0, 0.0, 0.0, 0.0, 0.0]));
            commanded = Some(w.speed);
        }
        let [lat, lon] = w.lat_lon;
        items.push((FRAME_RELATIVE, NAV_WAYPOINT, [0.0, 0.0, 0.0, 0.0, lat, lon, altitude]));
    }
    items
}

/// The MAVLink vehicle type of a vehicle: a surface boat for unicycle dynamics, a multirotor
/// otherwise.
pub fn vehicle_type(dynamics: &dao_core::scenario::DynamicsSpec) -> u8 {
    match dynamics {
        dao_core::scenario::DynamicsSpec::Unicycle { .. } => 11,
        _ => 2,
    }
}

/// QGroundControl's `.plan` JSON of one vehicle's `track` (home at its first waypoint), for
/// MAVLink vehicle type `vehicle_type`.
pub fn qgc_plan(geo: &Geography, track: &[Waypoint], vehicle_type: u8) -> Result<String> {
    let home = track.first().ok_or_else(|| Error::internal("a track without waypoints"))?.lat_lon;
    let altitude = geo.spec().altitude;
    let items: Vec<Value> = items(track, altitude)
        .into_iter()
        .enumerate()
        .map(|(n, (frame, command, params))| {
            let mut item = json!({
                "autoContinue": true, "command": command, "doJumpId": n + 1, "frame": frame,
                "params": params, "type": "SimpleItem",
            });
            if command == NAV_WAYPOINT {
                item["Altitude"] = json!(altitude);
                item["AltitudeMode"] = json!(1);
                item["AMSLAltAboveTerrain"] = Value::Null;
            }
            item
        })
        .collect();
    let cruise = track.iter().map(|w| w.speed).fold(0.0, f64::max);
    let plan = json!({
        "fileType": "Plan",
        "geoFence": {"circles": [], "polygons": [], "version": 2},
        "groundStation": "dao",
        "mission": {
            "cruiseSpeed": cruise, "hoverSpeed": cruise, "firmwareType": 12, "vehicleType": vehicle_type,
            "globalPlanAltitudeMode": 1, "items": items, "plannedHomePosition": [home[0], home[1], 0.0], "version": 2,
        },
        "rallyPoints": {"points": [], "version": 2},
        "version": 1,
    });
    crate::format::json_text::to_text(&plan)
}

/// MAVLink waypoint text (`QGC WPL 110`) of one vehicle's `track`: item 0 the home (its first
/// waypoint, absolute frame), then the items of [`qgc_plan`]. Numbers are written in their
/// shortest round-trip form.
pub fn wpl(geo: &Geography, track: &[Waypoint]) -> Result<String> {
    let home = track.first().ok_or_else(|| Error::internal("a track without waypoints"))?.lat_lon;
    let mut text = String::from("QGC WPL 110\n");
    let all = std::iter::once((0u8, NAV_WAYPOINT, [0.0, 0.0, 0.0, 0.0, home[0], home[1], 0.0]))
        .chain(items(track, geo.spec().altitude));
    for (seq, (frame, command, p)) in all.enumerate() {
        let current = u8::from(seq == 0);
        let params: Vec<String> = p.iter().map(|v| format!("{v:?}")).collect();
        text.push_str(&format!("{seq}\t{current}\t{frame}\t{command}\t{}\t1\n", params.join("\t")));
    }
    Ok(text)
}

/// What the GeoJSON shows besides the paths: the grid, the target weights `t` per cell and the
/// forecast variance per cell (grid order).
#[derive(Debug, Clone, Copy)]
pub struct Layers<'a> {
    /// The scenario's grid (grid units).
    pub grid: &'a Grid<f64>,
    /// `t` per cell.
    pub target: &'a [f64],
    /// The forecast variance `pF` per cell under the plan.
    pub variance: &'a [f64],
}

/// The GeoJSON FeatureCollection of a plan: every vehicle's `paths` (grid units, steps
/// `0..=K`) and `tracks`, the target region and the variance layer (see the module docs).
///
/// # Errors
///
/// A position the projection cannot map.
pub fn geojson(
    geo: &Geography,
    paths: &[Vec<[f64; 2]>],
    tracks: &[Vec<Waypoint>],
    layers: &Layers<'_>,
) -> Result<String> {
    let lon_lat = |p: [f64; 2], what: &str| geo.lat_lon(p, what).map(|[lat, lon]| json!([lon, lat]));
    let mut features = Vec::new();
    for (i, (path, track)) in paths.iter().zip(tracks).enumerate() {
        let coordinates = path.iter().map(|p| lon_lat(*p, "waypoints")).collect::<Result<Vec<_>>>()?;
        let times: Vec<f64> = (0..path.len()).map(|k| geo.seconds(k)).collect();
        features.push(feature(
            json!({"type": "LineString", "coordinates": coordinates}),
            json!({"kind": "path", "vehicle": i, "times": times}),
        ));
        let start = path.first().copied().unwrap_or_default();
        features.push(feature(
            json!({"type": "Point", "coordinates": lon_lat(start, "waypoints")?}),
            json!({"kind": "start", "vehicle": i}),
        ));
        for (n, w) in track.iter().enumerate() {
            features.push(feature(
                json!({"type": "Point", "coordinates": [w.lat_lon[1], w.lat_lon[0]]}),
                json!({"kind": "waypoint", "vehicle": i, "seq": n, "step": w.step, "time": w.time, "speed": w.speed}),
            ));
        }
    }
    let g = layers.grid;
    let (nx, ny) = (g.nx(), g.cells() / g.nx().max(1));
    let [hx, hy] = g.spacing().map(|h| h / 2.0);
    // A ring around the cells `x0..=x1` by `y0..=y1` (counter-clockwise), a vertex at every
    // cell corner along its edges so that it follows the grid's lines on the map.
    let origin = g.position(0);
    let ring = |[x0, x1, y0, y1]: [usize; 4]| -> Result<Value> {
        let corner = |ix: usize, iy: usize| {
            let (x, y) = (ix as f64 * 2.0 * hx - hx, iy as f64 * 2.0 * hy - hy);
            lon_lat([origin[0] + x, origin[1] + y], "grid")
        };
        let (w, h) = (x1 + 1 - x0, y1 + 1 - y0);
        let mut vertices = Vec::with_capacity(2 * (w + h) + 1);
        for k in 0..w {
            vertices.push(corner(x0 + k, y0)?);
        }
        for k in 0..h {
            vertices.push(corner(x1 + 1, y0 + k)?);
        }
        for k in 0..w {
            vertices.push(corner(x1 + 1 - k, y1 + 1)?);
        }
        for k in 0..h {
            vertices.push(corner(x0, y1 + 1 - k)?);
        }
        vertices.push(corner(x0, y0)?);
        Ok(json!([vertices]))
    };
    let runs = target_blocks(layers.target, nx, ny).into_iter().map(ring).collect::<Result<Vec<_>>>()?;
    features.push(feature(json!({"type": "MultiPolygon", "coordinates": runs}), json!({"kind": "target"})));
    for (j, v) in layers.variance.iter().enumerate() {
        let (ix, iy) = (j % nx, j / nx);
        features.push(feature(
            json!({"type": "Polygon", "coordinates": ring([ix, ix, iy, iy])?}),
            json!({"kind": "forecast_variance", "cell": j, "variance": v}),
        ));
    }
    let spec = geo.spec();
    let collection = json!({
        "type": "FeatureCollection",
        "features": features,
        "properties": {
            "step_seconds": spec.step_seconds, "metres_per_unit": spec.metres_per_unit,
            "forecast_variance": if layers.variance.is_empty() { "omitted (an ensemble scenario)" } else { "per cell" },
        },
    });
    serde_json::to_string(&collection).map_err(|e| Error::internal(format_args!("GeoJSON text: {e}")))
}

/// The cells of `target` (`nx` by `ny`, row-major) with a weight `> 0` as rectangles `[x0, x1,
/// y0, y1]` (inclusive cell indices): each row's runs of such cells, stacked over the rows
/// that follow while they repeat the run exactly.
fn target_blocks(target: &[f64], nx: usize, ny: usize) -> Vec<[usize; 4]> {
    let row_runs = |iy: usize| {
        let inside = |ix: usize| target.get(iy * nx + ix).is_some_and(|t| *t > 0.0);
        let mut runs = Vec::new();
        let mut ix = 0;
        while ix < nx {
            if inside(ix) {
                let start = ix;
                while ix + 1 < nx && inside(ix + 1) {
                    ix += 1;
                }
                runs.push((start, ix));
            }
            ix += 1;
        }
        runs
    };
    let (mut open, mut blocks): (Vec<[usize; 3]>, Vec<[usize; 4]>) = (Vec::new(), Vec::new());
    for iy in 0..=ny {
        let runs = if iy < ny { row_runs(iy) } else { Vec::new() };
        open.retain(|&[x0, x1, y0]| {
            let kept = runs.contains(&(x0, x1));
            if !kept {
                blocks.push([x0, x1, y0, iy - 1]);
            }
            kept
        });
        for (x0, x1) in runs {
            if !open.iter().any(|o| (o[0], o[1]) == (x0, x1)) {
                open.push([x0, x1, iy]);
            }
        }
    }
    blocks
}

/// A GeoJSON Feature.
fn feature(geometry: Value, properties: Value) -> Value {
    json!({"type": "Feature", "geometry": geometry, "properties": properties})
}

/// The file formats of an export.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum Format {
    /// QGroundControl `.plan` JSON, `vehicle-I.plan` per vehicle.
    Qgc,
    /// MAVLink waypoint text `QGC WPL 110`, `vehicle-I.waypoints` per vehicle.
    Wpl,
    /// GeoJSON (RFC 7946), `plan.geojson`.
    Geojson,
}

impl Format {
    /// Every format.
    pub const ALL: [Format; 3] = [Format::Qgc, Format::Wpl, Format::Geojson];

    /// The format named `qgc`, `wpl` or `geojson` (as the command line spells them).
    pub fn named(name: &str) -> Option<Format> {
        match name {
            "qgc" => Some(Format::Qgc),
            "wpl" => Some(Format::Wpl),
            "geojson" => Some(Format::Geojson),
            _ => None,
        }
    }

    /// The names of the files of this format for `vehicles` vehicles.
    pub fn names(self, vehicles: usize) -> Vec<String> {
        match self {
            Format::Qgc => (0..vehicles).map(|i| format!("vehicle-{i}.plan")).collect(),
            Format::Wpl => (0..vehicles).map(|i| format!("vehicle-{i}.waypoints")).collect(),
            Format::Geojson => vec!["plan.geojson".to_string()],
        }
    }
}

/// Every file of the export of `controls` (the controls-file shape, checked) over the scenario
/// `file` in `formats` under `rule`: `(name, text)`, each format once, in the order of
/// [`Format::ALL`]. The paths are
/// the controls rolled out in `f64`; the variance layer is the diagonal field's forecast
/// variance (left out for an ensemble scenario, whose collection then says so).
///
/// # Errors
///
/// An input error naming `source` when the scenario has no `geography` member, the errors of
/// the controls' shape (naming `controls_source`) and of the projection.
pub fn files(
    file: &HostFile,
    controls: &ControlTable,
    formats: &[Format],
    rule: Thinning,
    (source, controls_source): (&str, &str),
) -> Result<Vec<(String, String)>> {
    let mut session = Session::<f64>::load(&file.bytes).in_file(source)?;
    let grid = *session.problem().grid();
    let geo = place(file, &grid, source)?;
    session.shape().check(controls).in_file(controls_source)?;
    let u = session.controls_of(controls).in_file(controls_source)?;
    let paths = session.waypoints(&u).in_file(source)?;
    let problem = session.problem();
    let target = targets(problem).in_file(source)?;
    let variance = if file.ensemble.is_some() { Vec::new() } else { session.forecast(&u).in_file(source)? };
    let layers = Layers { grid: &grid, target: &target, variance: &variance };
    render(file, &geo, &paths, &layers, formats, rule)
}

/// The scenario `file`'s geography (named `source` in errors), with every corner of its
/// `grid` checked to be within the projection's reach.
///
/// # Errors
///
/// An input error naming `source` when the scenario has no `geography` member or a corner of
/// the grid is beyond reach.
pub fn place(file: &HostFile, grid: &Grid<f64>, source: &str) -> Result<Geography> {
    let spec = file.geography.as_ref().ok_or_else(|| {
        Error::input(
            source,
            "has no `geography` member, so its grid has no place on the Earth: add one (docs/scenario.md, \"Geography\")",
        )
    })?;
    let geo = Geography::new(spec)?;
    let (lo, hi) = (grid.position(0), grid.position(grid.cells().saturating_sub(1)));
    let [hx, hy] = grid.spacing().map(|h| h / 2.0);
    for corner in
        [[lo[0] - hx, lo[1] - hy], [hi[0] + hx, lo[1] - hy], [lo[0] - hx, hi[1] + hy], [hi[0] + hx, hi[1] + hy]]
    {
        geo.lat_lon(corner, &format!("{source}: geography: the grid's corner"))?;
    }
    Ok(geo)
}

/// The target weight `t_j` of every cell of `problem`, in grid order.
///
/// # Errors
///
/// The core's errors for a field that holds only some cells.
pub fn targets<V: dao_core::storage::List<dao_core::vehicle::Vehicle<f64>>>(
    problem: &dao_core::problem::ProblemIn<'_, f64, V>,
) -> dao_core::Result<Vec<f64>> {
    let grid = *problem.grid();
    (0..grid.cells()).map(|j| problem.field().t.at(j, grid.position(j))).collect()
}

/// The files of `paths` (every vehicle's positions at steps `0..`, grid units) over the
/// scenario `file` placed by `geo`, in `formats` under `rule`, with `layers` in the GeoJSON:
/// `(name, text)` as [`files`] returns them.
///
/// # Errors
///
/// A position the projection cannot map.
pub fn render(
    file: &HostFile,
    geo: &Geography,
    paths: &[Vec<[f64; 2]>],
    layers: &Layers<'_>,
    formats: &[Format],
    rule: Thinning,
) -> Result<Vec<(String, String)>> {
    let tracks = paths
        .iter()
        .enumerate()
        .map(|(i, p)| waypoints(geo, p, rule, &format!("vehicle {i}'s path")))
        .collect::<Result<Vec<_>>>()?;
    let mut out = Vec::new();
    for format in Format::ALL.iter().filter(|f| formats.contains(f)) {
        match format {
            Format::Qgc | Format::Wpl => {
                for (i, (name, track)) in format.names(tracks.len()).into_iter().zip(&tracks).enumerate() {
                    let text = if *format == Format::Qgc {
                        qgc_plan(geo, track, file.scenario.vehicles.get(i).map_or(2, |v| vehicle_type(&v.dynamics)))?
                    } else {
                        wpl(geo, track)?
                    };
                    out.push((name, text));
                }
            }
            Format::Geojson => out.push(("plan.geojson".to_string(), geojson(geo, paths, &tracks, layers)?)),
        }
    }
    Ok(out)
}

/// Writes `files` (`(name, text)`, as [`files`] returns them) into the directory `out`
/// (created if needed) all together: each is written beside the others in a staging directory
/// and they are moved into place only when all are written, so an error leaves `out` as it
/// was. Returns the paths written.
///
/// # Errors
///
/// The output errors, naming the path.
pub fn write(out: &Path, files: &[(String, String)]) -> Result<Vec<PathBuf>> {
    let names: Vec<&str> = files.iter().map(|(n, _)| n.as_str()).collect();
    let stage = Staging::begin(out, &names)?;
    for (name, text) in files {
        write_atomic(&stage.path(name), text.as_bytes())?;
    }
    stage.commit()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_nth_keeps_the_ends() {
        let path: Vec<[f64; 2]> = (0..=10).map(|k| [k as f64, 0.0]).collect();
        assert_eq!(thin(&path, Thinning::Every(4), 1.0), vec![0, 4, 8, 10]);
        assert_eq!(thin(&path, Thinning::Every(1), 1.0), (0..=10).collect::<Vec<_>>());
        assert_eq!(thin(&path[..1], Thinning::Every(3), 1.0), vec![0]);
    }

    /// A steady straight path needs only its ends; a path that stops for a while needs the
    /// stop, because the rule is in time (the same line at another speed is another flight).
    #[test]
    fn a_tolerance_follows_the_path_in_time() {
        let steady: Vec<[f64; 2]> = (0..=20).map(|k| [k as f64, 2.0 * k as f64]).collect();
        assert_eq!(thin(&steady, Thinning::Tolerance(0.001), 1.0), vec![0, 20]);
        let stop: Vec<[f64; 2]> = (0..=20).map(|k| [(k.min(10)) as f64, 0.0]).collect();
        assert_eq!(thin(&stop, Thinning::Tolerance(0.001), 1.0), vec![0, 10, 20]);
        // Every dropped step is within the tolerance of the timed line (checked directly).
        let wavy: Vec<[f64; 2]> = (0..=200).map(|k| [k as f64, (k as f64 / 7.0).sin()]).collect();
        for d in [0.01, 0.1, 0.5] {
            let kept = thin(&wavy, Thinning::Tolerance(d), 3.0);
            for w in kept.windows(2) {
                let (a, b) = (w[0], w[1]);
                for m in a + 1..b {
                    let s = (m - a) as f64 / (b - a) as f64;
                    let y = wavy[a][1] + s * (wavy[b][1] - wavy[a][1]);
                    assert!((y - wavy[m][1]).abs() * 3.0 <= d + 1e-12, "{d}: {a}..{b} at {m}");
                }
            }
            assert!(kept.len() < 200, "{d}: {}", kept.len());
        }
    }

    #[test]
    fn bad_rules_are_named() {
        assert!(Thinning::Every(0).check("--every").unwrap_err().to_string().contains("--every"));
        let e = Thinning::Tolerance(f64::NAN).check("--tolerance").unwrap_err().to_string();
        assert!(e.contains("--tolerance"), "{e}");
        assert_eq!(Thinning::Tolerance(0.0).check("x").unwrap(), Thinning::Tolerance(0.0));
    }

    #[test]
    fn speed_changes_follow_the_segments() {
        let track = [
            Waypoint { step: 0, time: 0.0, lat_lon: [1.0, 2.0], speed: 0.0 },
            Waypoint { step: 5, time: 50.0, lat_lon: [1.0, 2.1], speed: 3.0 },
            Waypoint { step: 6, time: 60.0, lat_lon: [1.0, 2.2], speed: 3.02 },
            Waypoint { step: 9, time: 90.0, lat_lon: [1.0, 2.3], speed: 1.0 },
        ];
        let commands: Vec<u16> = items(&track, 10.0).iter().map(|i| i.1).collect();
        assert_eq!(commands, [16, 178, 16, 16, 178, 16]);
    }

    #[test]
    fn target_cells_become_few_rectangles() {
        // 4 x 3 cells, row-major from the bottom row.
        assert_eq!(target_blocks(&[1.0; 12], 4, 3), vec![[0, 3, 0, 2]]);
        assert_eq!(target_blocks(&[0.0; 12], 4, 3), Vec::<[usize; 4]>::new());
        #[rustfmt::skip]
        let ell = [
            1.0, 1.0, 1.0, 0.0,
            1.0, 0.0, 0.0, 0.0,
            1.0, 0.0, 0.0, 0.5,
        ];
        assert_eq!(target_blocks(&ell, 4, 3), vec![[0, 2, 0, 0], [0, 0, 1, 2], [3, 3, 2, 2]]);
    }
}

//! The measurement log: what a mission's vehicles and sensors reported, as CSV, the input of
//! `dao-host replay` and what `dao-host mission --logs` writes of its simulated runs.
//!
//! The header is `time,sensor,x,y,cell,value,noise` (or `lat,lon` for `x,y`; the `noise`
//! column may be left out). Each line is one of:
//!
//! - a **reading**: sensor `vehicle-I` or `fixed-K` (from 0) at position `(x, y)` (length
//!   units; `lat, lon` in degrees for a scenario with a `geography` member) read `value` (field
//!   units) of cell `cell` (its index in grid order, `i + nx * j`), with noise variance `noise`
//!   (field units², optional: it must agree with the sensor model, see
//!   [`crate::mission::live`]). A sensor's reading at one time has one line per cell, all
//!   together, from the same position;
//! - a **fix**: `cell` and `value` empty: where vehicle `vehicle-I` is (a vehicle without a fix
//!   at a step is dead-reckoned; a reading's position is its fix too).
//!
//! `time` is the mission step the line closes (`1..`) or, with a `geography` member, the time in
//! seconds since the start (a whole number of the scenario's step durations). Lines are in time
//! order. Numbers are Rust's shortest round-trip form of the `f64`s, so the log of a simulated
//! run replays it bit for bit.

use std::fmt::Write as _;

use dao_core::error::Short;

use crate::error::{Error, Result};
use crate::geography::Geography;
use crate::mission::MISSION_STEPS;
use crate::mission::live::{Reading, SensorId};

/// The log's header in grid units.
pub const HEADER: &str = "time,sensor,x,y,cell,value,noise";

/// The log's header in degrees.
pub const HEADER_LAT_LON: &str = "time,sensor,lat,lon,cell,value,noise";

/// What came back for one mission step.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Entry {
    /// The mission step it closes (`>= 1`).
    pub step: usize,
    /// `(vehicle, position)` fixes (length units), one per vehicle at most.
    pub fixes: Vec<(usize, [f64; 2])>,
    /// The readings, one per sensor at most.
    pub readings: Vec<Reading>,
    /// The line of the step's first line in the file (from 1).
    pub line: usize,
    /// The line of each fix (from 1).
    pub fix_lines: Vec<usize>,
    /// The line of every cell of each reading (from 1), in grid order.
    pub reading_lines: Vec<Vec<usize>>,
}

impl Entry {
    /// The line (from 1) of the item an error of [`crate::mission::live::Live::assimilate`]
    /// names in `field` (`fixes[n]...`; `readings[n]...`, and its cell's line for
    /// `readings[n].values[j]` or `.noise[j]`), else the step's first line.
    pub fn line_of(&self, field: &str) -> usize {
        let index = |s: &str| s.split(']').next().and_then(|n| n.parse::<usize>().ok());
        if let Some(rest) = field.strip_prefix("fixes[") {
            return index(rest).and_then(|n| self.fix_lines.get(n).copied()).unwrap_or(self.line);
        }
        let Some(rest) = field.strip_prefix("readings[") else { return self.line };
        let Some(cells) = index(rest).and_then(|n| self.reading_lines.get(n)) else { return self.line };
        let cell = rest.split_once("[").and_then(|(_, j)| index(j));
        cell.and_then(|j| cells.get(j)).or(cells.iter().min()).copied().unwrap_or(self.line)
    }
}

/// How the log places things: in grid units (and steps), or on the Earth (and in seconds).
#[derive(Clone, Copy)]
pub struct Frame<'g> {
    /// The scenario's geography, when the log is in degrees or its times in seconds.
    pub geography: Option<&'g Geography>,
    /// Cells of the grid.
    pub cells: usize,
}

/// Parses the log `text` (named `source` in errors).
///
/// # Errors
///
/// An input error naming `source`, the line (from 1) and the column for: a header other than
/// [`HEADER`] or [`HEADER_LAT_LON`] (with or without `noise`), `lat,lon` without a geography;
/// a line with another number of fields; a time that is not a number, not a whole step (of
/// the step duration), before the previous line's or beyond [`MISSION_STEPS`]; an unknown
/// sensor name; a non-finite number; a cell outside the grid or repeated; a reading whose
/// lines are not together or do not share one position; a fixed sensor's fix; two fixes of one
/// vehicle at one step; and a reading cut short by the end of the file (a truncated log).
pub fn parse(text: &str, source: &str, frame: Frame<'_>) -> Result<Vec<Entry>> {
    let mut lines = text.lines().enumerate().map(|(n, l)| (n + 1, l.trim_end_matches('\r')));
    let at = |n: usize, column: &str| format!("{source}: line {n}: {column}");
    let Some((_, header)) = lines.next() else {
        return Err(Error::input(source, format_args!("is empty: a log starts with the header `{HEADER}`")));
    };
    let columns: Vec<&str> = header.split(',').map(str::trim).collect();
    let degrees = match columns.as_slice() {
        ["time", "sensor", "x", "y", "cell", "value", rest @ ..] if rest.is_empty() || rest == ["noise"] => false,
        ["time", "sensor", "lat", "lon", "cell", "value", rest @ ..] if rest.is_empty() || rest == ["noise"] => true,
        _ => {
            let why =
                format_args!("`{header}` is not a log's header: `{HEADER}` or `{HEADER_LAT_LON}` (`noise` optional)");
            return Err(Error::input(at(1, "header"), why));
        }
    };
    let width = columns.len();
    if degrees && frame.geography.is_none() {
        let why = "lat,lon: the scenario has no `geography` member to place them on its grid";
        return Err(Error::input(at(1, "header"), why));
    }
    let mut out: Vec<Entry> = Vec::new();
    let mut open: Option<Open> = None;
    let mut last_time = None::<f64>;
    let mut last_line = 1;
    for (n, line) in lines {
        last_line = n;
        if line.trim().is_empty() {
            continue;
        }
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        if fields.len() != width {
            let why = format_args!("{} fields, the header has {width} (a truncated or malformed line)", fields.len());
            return Err(Error::input(at(n, "line"), why));
        }
        let number = |k: usize, column: &str| -> Result<f64> {
            let v: f64 = fields[k]
                .parse()
                .map_err(|_| Error::input(at(n, column), format_args!("`{}` is not a number", fields[k])))?;
            if v.is_finite() {
                Ok(v)
            } else {
                Err(Error::input(at(n, column), format_args!("{} is not finite", Short(v))))
            }
        };
        let time = number(0, "time")?;
        if let Some(t) = last_time
            && time < t
        {
            let why =
                format_args!("{} is before the previous line's {} (a log is in time order)", Short(time), Short(t));
            return Err(Error::input(at(n, "time"), why));
        }
        last_time = Some(time);
        let step = step_of(time, frame.geography).map_err(|why| Error::input(at(n, "time"), why))?;
        let sensor = SensorId::parse(fields[1]).ok_or_else(|| {
            Error::input(
                at(n, "sensor"),
                format_args!("`{}` is not a sensor: `vehicle-I` or `fixed-K` (from 0)", fields[1]),
            )
        })?;
        let (a, b) = (number(2, if degrees { "lat" } else { "x" })?, number(3, if degrees { "lon" } else { "y" })?);
        let position = match frame.geography {
            Some(g) if degrees => g.grid([a, b], &at(n, "lat,lon"))?,
            _ => [a, b],
        };
        let noise = if width == 7 && !fields[6].is_empty() { Some(number(6, "noise")?) } else { None };
        if out.last().is_none_or(|e| e.step != step) {
            close(&mut open, &mut out, frame.cells, source)?;
            out.push(Entry { step, line: n, ..Entry::default() });
        }
        let Some(entry) = out.last_mut() else { return Err(Error::internal("log: no entry")) };
        if fields[4].is_empty() && fields[5].is_empty() {
            let SensorId::Vehicle(i) = sensor else {
                return Err(Error::input(at(n, "sensor"), format_args!("{sensor} is fixed: only a vehicle has a fix")));
            };
            if entry.fixes.iter().any(|(v, _)| *v == i) {
                return Err(Error::input(
                    at(n, "sensor"),
                    format_args!("{sensor} has a second fix at time {}", Short(time)),
                ));
            }
            entry.fixes.push((i, position));
            entry.fix_lines.push(n);
            continue;
        }
        let cell = fields[4].parse::<usize>().ok().filter(|c| *c < frame.cells).ok_or_else(|| {
            let why = format_args!("`{}` is not a cell of the grid (0..{})", fields[4], frame.cells);
            Error::input(at(n, "cell"), why)
        })?;
        let value = number(5, "value")?;
        let same = open.as_ref().is_some_and(|o| o.sensor == sensor && o.step == step);
        if !same {
            close(&mut open, &mut out, frame.cells, source)?;
            let Some(entry) = out.last_mut() else { return Err(Error::internal("log: no entry")) };
            if entry.readings.iter().any(|r| r.sensor == sensor) {
                let why = format_args!("{sensor} at time {} again (a reading's lines are together)", Short(time));
                return Err(Error::input(at(n, "sensor"), why));
            }
            open = Some(Open {
                sensor,
                step,
                position,
                line: n,
                time,
                values: vec![None; frame.cells],
                lines: vec![0; frame.cells],
                noise: Vec::new(),
            });
        }
        let Some(o) = open.as_mut() else { return Err(Error::internal("log: no reading")) };
        if o.position != position {
            let why = format_args!(
                "({a}, {b}) differs from the reading's position on line {} (one reading, one position)",
                o.line
            );
            return Err(Error::input(at(n, if degrees { "lat,lon" } else { "x,y" }), why));
        }
        if o.values[cell].replace(value).is_some() {
            return Err(Error::input(
                at(n, "cell"),
                format_args!("{cell} again in {sensor}'s reading at time {}", Short(time)),
            ));
        }
        o.lines[cell] = n;
        if let Some(r) = noise {
            o.noise.push((cell, r));
        }
    }
    if let Some(o) = &open {
        let got = o.values.iter().filter(|v| v.is_some()).count();
        if got < frame.cells {
            let why = format_args!(
                "the log ends in {}'s reading at time {} (line {}) after {got} of its {} cells: is the file truncated?",
                o.sensor,
                Short(o.time),
                o.line,
                frame.cells
            );
            return Err(Error::input(at(last_line, "cell"), why));
        }
    }
    close(&mut open, &mut out, frame.cells, source)?;
    Ok(out)
}

/// A reading being read.
struct Open {
    sensor: SensorId,
    step: usize,
    position: [f64; 2],
    line: usize,
    time: f64,
    values: Vec<Option<f64>>,
    lines: Vec<usize>,
    noise: Vec<(usize, f64)>,
}

/// Ends the reading being read, if any, into the last entry.
fn close(open: &mut Option<Open>, out: &mut [Entry], cells: usize, source: &str) -> Result<()> {
    let Some(o) = open.take() else { return Ok(()) };
    let values: Option<Vec<f64>> = o.values.iter().copied().collect();
    let Some(values) = values else {
        let got = o.values.iter().filter(|v| v.is_some()).count();
        let why =
            format_args!("{}'s reading at time {} has {got} of the grid's {cells} cells", o.sensor, Short(o.time));
        return Err(Error::input(format!("{source}: line {}: cell", o.line), why));
    };
    let noise = match o.noise.len() {
        0 => None,
        k if k == cells => {
            let mut n = vec![0.0; cells];
            o.noise.iter().for_each(|(c, r)| n[*c] = *r);
            Some(n)
        }
        k => {
            let why = format_args!(
                "{}'s reading at time {} gives a noise for {k} of its {cells} cells (all or none)",
                o.sensor,
                Short(o.time)
            );
            return Err(Error::input(format!("{source}: line {}: noise", o.line), why));
        }
    };
    let Some(entry) = out.last_mut() else { return Err(Error::internal("log: no entry")) };
    entry.readings.push(Reading { sensor: o.sensor, position: o.position, values, noise });
    entry.reading_lines.push(o.lines);
    Ok(())
}

/// The mission step of `time`: the step itself, or with a geography a whole number of its step
/// durations (to a millionth of one); the error says why not.
///
/// # Errors
///
/// The reason, for a time that is not a whole step in `1..=`[`MISSION_STEPS`].
pub fn step_of(time: f64, geography: Option<&Geography>) -> core::result::Result<usize, String> {
    let (steps, unit) = match geography {
        Some(g) => (time / g.spec().step_seconds, format!(" s (steps of {} s)", Short(g.spec().step_seconds))),
        None => (time, String::new()),
    };
    let k = steps.round();
    if (steps - k).abs() > 1e-6 || k < 1.0 || k > MISSION_STEPS as f64 {
        return Err(format!(
            "{}{unit} is not a mission step in 1..={MISSION_STEPS} (step 0 is the start: measurements close steps from 1)",
            Short(time)
        ));
    }
    Ok(k as usize)
}

/// The log of `entries` in grid units, with times in steps or (`step_seconds`) in seconds.
pub fn write(entries: &[Entry], step_seconds: Option<f64>) -> String {
    let mut out = format!("{HEADER}\n");
    for e in entries {
        let time = match step_seconds {
            Some(s) => format!("{}", e.step as f64 * s),
            None => e.step.to_string(),
        };
        for (i, p) in &e.fixes {
            let _ = writeln!(out, "{time},vehicle-{i},{},{},,,", p[0], p[1]);
        }
        for r in &e.readings {
            for (j, v) in r.values.iter().enumerate() {
                let noise = r.noise.as_ref().and_then(|n| n.get(j)).map(|n| n.to_string()).unwrap_or_default();
                let _ = writeln!(out, "{time},{},{},{},{j},{v},{noise}", r.sensor, r.position[0], r.position[1]);
            }
        }
    }
    out
}

//! Golden fixtures: scenarios whose results the float64 dense reference computed, and the check
//! of dao-core against them.
//!
//! A fixture is `NAME.json` (the scenario, for people), `NAME.dao` (the same scenario as postcard
//! bytes, byte-exact: a change of the wire format shows up as a difference) and
//! `NAME.golden.json` ([`Golden`]: `J` and its parts, the gradient at the scenario's initial
//! controls, the forecast and sensitivity maps, and where they came from).
//!
//! [`bless`] recomputes the golden files with [`dao_reference`], the paper's general matrix
//! equations in float64, which shares no code with the core's diagonal sweep; [`check`] runs
//! dao-core in f64 and f32 on every fixture and compares under the tolerances of [`Tolerance`],
//! the one place they are stated.

use std::path::{Path, PathBuf};

use dao_core::Real;
use dao_core::problem::MAX_FIXED;
use dao_core::scenario::{
    CellSpec, DynamicsSpec, FixedSensorSpec, RunningSpec, ScheduleSpec, SensorSpec, TerminalSpec, VehicleSpec,
};
use dao_core::sensor::MAX_SCHEDULE_STEPS;
use dao_core::sweep::Maps;
use serde::{Deserialize, Serialize};

use dao_engine::capacity::{HostControls, HostWorkspace};
use dao_engine::error::{Error, Result};
use dao_engine::format::float_vec::FloatVec;
use dao_engine::format::io;
use dao_reference as reference;

use crate::checks::adapter::reference_problem;
use dao_engine::format::scenario::{self, HostScenario};

/// Grids up to this many cells keep their forecast and sensitivity maps in the golden file.
pub const MAP_CELLS: usize = 400;

/// Tolerances of [`check`], relative: `|core - golden| / max(|golden|, floor * max|golden|)`,
/// where the floor keeps components that are tiny next to the largest from dominating.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerance {
    /// Bound on the relative error of `J`, its parts and the maps.
    pub value: f64,
    /// Bound on the relative error of the gradient components.
    pub gradient: f64,
    /// Components below `floor * max|component|` are compared against that floor.
    pub floor: f64,
}

impl Tolerance {
    /// The tolerance for a precision: f64 must reproduce the reference to about 1e-10; f32 to
    /// about 1e-4 on `J` and 1e-3 on the gradient (single precision carries 7 digits, and the
    /// gradient sums thousands of cell contributions of both signs).
    pub fn of(precision: &str) -> Self {
        if precision == "f64" {
            Self { value: 1e-10, gradient: 1e-10, floor: 1e-6 }
        } else {
            Self { value: 1e-4, gradient: 1e-3, floor: 1e-2 }
        }
    }
}

/// Where a golden file came from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Provenance {
    /// Which computation made it.
    pub reference: String,
    /// The command that regenerates it.
    pub command: String,
    /// The dao-host version that ran it.
    pub version: String,
}

/// The golden result of one fixture, as the float64 reference computed it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Golden {
    /// `J`.
    pub cost: f64,
    /// `trace(T P_F)`.
    pub trace_term: f64,
    /// Control effort.
    pub effort_term: f64,
    /// `dJ/du`, `[vehicle][step][component]`.
    pub gradient: Vec<Vec<Vec<f64>>>,
    /// Forecast variance per cell (grids up to [`MAP_CELLS`] cells).
    pub forecast: Option<Vec<f64>>,
    /// `dJ/dp0` per cell (grids up to [`MAP_CELLS`] cells).
    pub sensitivity: Option<Vec<f64>>,
    /// How it was made.
    pub provenance: Provenance,
}

/// The golden result of a scenario, from the reference.
pub fn golden(s: &HostScenario) -> Result<Golden> {
    let fail = |e: reference::RefError| Error::check(format!("reference: {e}"));
    let (problem, controls) = reference_problem(s).map_err(fail)?;
    let e = problem.evaluate(&controls).map_err(fail)?;
    let small = e.forecast_variance.len() <= MAP_CELLS;
    Ok(Golden {
        cost: e.cost,
        trace_term: e.trace_term,
        effort_term: e.effort,
        gradient: e.gradient,
        forecast: small.then(|| e.forecast_variance.clone()),
        sensitivity: small.then(|| e.sensitivity.clone()),
        provenance: Provenance {
            reference: "dao_reference: the paper's full-matrix Kalman recursion and matrix adjoint in float64".into(),
            command: "dao-host fixtures bless fixtures".into(),
            version: env!("CARGO_PKG_VERSION").into(),
        },
    })
}

/// The fixture names in `dir` (every `NAME.json` that is not a golden file), sorted.
pub fn names(dir: &Path) -> Result<Vec<String>> {
    let entries = std::fs::read_dir(dir).map_err(|e| Error::input(dir.display(), e))?;
    let mut names: Vec<String> = entries
        .filter_map(|e| e.ok())
        .filter_map(|e| e.file_name().into_string().ok())
        .filter_map(|n| n.strip_suffix(".json").map(str::to_owned))
        .filter(|n| !n.ends_with(".golden"))
        .collect();
    names.sort();
    if names.is_empty() {
        return Err(Error::input(dir.display(), "no fixtures (NAME.json files) here"));
    }
    Ok(names)
}

fn path(dir: &Path, name: &str, ext: &str) -> PathBuf {
    dir.join(format!("{name}.{ext}"))
}

/// Reads `NAME.json` and checks it.
fn read_scenario(dir: &Path, name: &str) -> Result<HostScenario> {
    let p = path(dir, name, "json");
    let text = io::read_text(&p)?;
    scenario::from_json(&text).map_err(|m| Error::input(p.display(), m))
}

/// Rewrites `NAME.dao` and `NAME.golden.json` of every fixture in `dir` from its `NAME.json`.
/// Returns the names blessed.
pub fn bless(dir: &Path) -> Result<Vec<String>> {
    let names = names(dir)?;
    for name in &names {
        let s = read_scenario(dir, name)?;
        let bytes = scenario::encode_checked(&s, &format!("{name}.json"))?;
        io::write_atomic(&path(dir, name, "dao"), &bytes)?;
        let golden = golden(&s)?;
        let text = serde_json::to_string_pretty(&golden).map_err(Error::internal)? + "\n";
        io::write_atomic(&path(dir, name, "golden.json"), text.as_bytes())?;
    }
    Ok(names)
}

/// One line of the check's table.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// Fixture name.
    pub name: String,
    /// `"f64"` or `"f32"`.
    pub precision: &'static str,
    /// Worst relative error on `J`, its parts and the maps.
    pub value: f64,
    /// Worst relative error on the gradient.
    pub gradient: f64,
    /// Whether the postcard file is byte-identical to the encoding of the JSON file (`None` for
    /// an ensemble fixture, which has no postcard file).
    pub bytes_match: Option<bool>,
    /// Whether everything is within tolerance.
    pub pass: bool,
}

/// Worst relative error of `got` against `want` with the floor of `tol`.
pub(crate) fn worst(got: &[f64], want: &[f64], floor: f64) -> f64 {
    if got.len() != want.len() {
        return f64::INFINITY;
    }
    let scale = want.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    got.iter()
        .zip(want)
        .map(|(g, w)| {
            let e = (g - w).abs() / w.abs().max(floor * scale);
            if e.is_nan() { f64::INFINITY } else { e }
        })
        .fold(0.0, f64::max)
}

/// Runs dao-core in precision `T` on postcard `bytes` and compares with `golden`.
fn compare<T: Real>(bytes: &[u8], golden: &Golden) -> Result<(f64, f64)> {
    let tol = Tolerance::of(T::NAME);
    let core = |e: dao_core::Error| Error::check(format!("dao-core ({}): {e}", T::NAME));
    let mut initial = Box::new(HostControls::<T>::empty());
    let loaded = dao_core::scenario::load::<T, dao_engine::capacity::Grown>(bytes, &mut initial).map_err(core)?;
    let problem = &loaded.problem;
    let cells = problem.grid().cells();
    let mut ws = Box::new(HostWorkspace::<T>::new());
    let mut grad = Box::new(HostControls::<T>::empty());
    let (mut forecast, mut sensitivity) = (vec![T::ZERO; cells], vec![T::ZERO; cells]);
    let maps = Maps { forecast: Some(&mut forecast), sensitivity: Some(&mut sensitivity) };
    let cost = ws.gradient(problem, &initial, &mut grad, maps).map_err(core)?;
    let f64s = |v: &[T]| v.iter().map(|x| x.as_f64()).collect::<Vec<_>>();
    let mut value = worst(
        &[cost.total.as_f64(), cost.trace.as_f64(), cost.effort.as_f64()],
        &[golden.cost, golden.trace_term, golden.effort_term],
        0.0,
    );
    // The effort is zero for zero controls; compare it absolutely against J in that case.
    if golden.effort_term == 0.0 {
        value = worst(&[cost.total.as_f64(), cost.trace.as_f64()], &[golden.cost, golden.trace_term], 0.0)
            .max((cost.effort.as_f64()).abs() / golden.cost.abs());
    }
    for (map, want) in [(&forecast, &golden.forecast), (&sensitivity, &golden.sensitivity)] {
        if let Some(want) = want {
            value = value.max(worst(&f64s(map), want, tol.floor));
        }
    }
    let mut got = Vec::new();
    let mut want = Vec::new();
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

/// Checks every fixture of `dir` in f64 and f32 against its golden file and the byte-exactness
/// of its postcard file; returns the table's rows (the caller prints them and fails on any row
/// that did not pass).
pub fn check(dir: &Path) -> Result<Vec<Row>> {
    let mut rows = Vec::new();
    for name in names(dir)? {
        let s = read_scenario(dir, &name)?;
        let encoded = scenario::encode_checked(&s, &format!("{name}.json"))?;
        let bytes = io::read_bytes(&path(dir, &name, "dao"))?;
        let gpath = path(dir, &name, "golden.json");
        let golden: Golden =
            serde_json::from_str(&io::read_text(&gpath)?).map_err(|e| Error::input(gpath.display(), e))?;
        let bytes_match = encoded == bytes;
        for precision in ["f64", "f32"] {
            let (value, gradient) =
                if precision == "f64" { compare::<f64>(&bytes, &golden)? } else { compare::<f32>(&bytes, &golden)? };
            let tol = Tolerance::of(precision);
            let pass = bytes_match && value <= tol.value && gradient <= tol.gradient;
            rows.push(Row { name: name.clone(), precision, value, gradient, bytes_match: Some(bytes_match), pass });
        }
    }
    Ok(rows)
}

/// The check's rows as an aligned text table.
pub fn table(rows: &[Row]) -> String {
    let mut out = format!(
        "{:<24} {:<4} {:>12} {:>12} {:>6} {}\n",
        "fixture", "prec", "J/maps err", "grad err", "bytes", "result"
    );
    for r in rows {
        out += &format!(
            "{:<24} {:<4} {:>12.3e} {:>12.3e} {:>6} {}\n",
            r.name,
            r.precision,
            r.value,
            r.gradient,
            match r.bytes_match {
                Some(true) => "same",
                Some(false) => "DIFF",
                None => "-",
            },
            if r.pass { "pass" } else { "FAIL" }
        );
    }
    out
}

/// The standard fixture set, each exercising something different (reduced paper presets on an
/// 11 x 11 grid with 12 steps unless said otherwise). `dao-host fixtures init DIR` writes them.
pub fn standard() -> Result<Vec<(&'static str, HostScenario)>> {
    use dao_core::preset::Prior;
    use dao_core::scenario::{BumpSpec, GrowthSpec};
    use dao_engine::preset::{PaperOptions, paper};
    let base = |prior, beta| {
        paper(&PaperOptions { prior, beta, grid: 11, steps: STANDARD_STEPS as u32 })
            .map_err(|e| Error::internal(format!("preset: {e}")))
    };
    let mut set = vec![
        ("paper_uniform_b01", base(Prior::Uniform, 0.1)?),
        ("paper_bumps_b01", base(Prior::Bumps, 0.1)?),
        ("paper_sum_b01", base(Prior::Sum, 0.1)?),
        ("paper_uniform_b1", base(Prior::Uniform, 1.0)?),
        ("paper_bumps_b1", base(Prior::Bumps, 1.0)?),
        ("paper_sum_b1", base(Prior::Sum, 1.0)?),
    ];

    // Forecast 9 steps beyond the window, with process noise that varies in space.
    let mut s = base(Prior::Sum, 0.1)?;
    s.horizon.forecast = s.horizon.steps + 9;
    set.push(("forecast_beyond", s));

    let mut s = base(Prior::Bumps, 0.1)?;
    let mut bumps = heapless::Vec::new();
    let _ = bumps.push(BumpSpec { amplitude: 0.05, center: [50.0, 50.0], width: 20.0 });
    s.field.w = CellSpec::Bumps { base: 0.01, bumps };
    s.horizon.forecast = s.horizon.steps + 3;
    set.push(("process_noise", s));

    // A growing region and a target region: explicit per-cell a and t.
    let mut s = base(Prior::Uniform, 0.1)?;
    let n = (s.grid.nx * s.grid.ny) as usize;
    let nx = s.grid.nx as usize;
    s.field.a = CellSpec::Explicit(FloatVec((0..n).map(|j| 1.0 + 0.002 * (j % nx) as f64).collect()));
    s.field.t =
        CellSpec::Explicit(FloatVec((0..n).map(|j| if (j % nx) >= 6 && (j / nx) >= 6 { 1.0 } else { 0.05 }).collect()));
    set.push(("target_region", s));

    // Three vehicles from different starts, speeds, cameras and control weights.
    let mut s = base(Prior::Sum, 0.1)?;
    let mut third = s.vehicles[0].clone();
    third.initial = heapless::Vec::from_slice(&[60.0, -0.5, 20.0, 0.8]).map_err(|_| Error::internal("state"))?;
    third.sensor = SensorSpec::Camera { beta: 0.4, eps: 0.01 };
    third.control_weight = heapless::Vec::from_slice(&[2.0, 0.5, 0.5, 1.0]).map_err(|_| Error::internal("weight"))?;
    third.controls = FloatVec((0..24).map(|i| 0.1 * ((i as f64) * 0.7).sin()).collect());
    s.vehicles[1].initial = heapless::Vec::from_slice(&[10.0, 0.3, 80.0, 0.0]).map_err(|_| Error::internal("state"))?;
    s.vehicles.push(third);
    set.push(("three_vehicles", s));

    // A vehicle at rest exactly on a grid point with a tiny eps: the noise variance there is
    // 5e-10, so that cell is almost perfectly known; the gradient must stay finite.
    let mut s = base(Prior::Uniform, 0.1)?;
    s.vehicles[0].initial = heapless::Vec::from_slice(&[30.0, 0.0, 40.0, 0.0]).map_err(|_| Error::internal("state"))?;
    s.vehicles[0].sensor = SensorSpec::Camera { beta: 0.1, eps: 1e-8 };
    s.vehicles[0].controls = FloatVec(vec![0.0; 24]);
    set.push(("on_grid_point", s));

    // General linear dynamics: a single integrator (state = position, control = velocity).
    let mut s = base(Prior::Bumps, 1.0)?;
    s.vehicles[1].dynamics = DynamicsSpec::Linear {
        state_dim: 2,
        control_dim: 2,
        f: heapless::Vec::from_slice(&[1.0, 0.0, 0.0, 1.0]).map_err(|_| Error::internal("f"))?,
        g: heapless::Vec::from_slice(&[2.0, 0.0, 0.0, 2.0]).map_err(|_| Error::internal("g"))?,
        position: [0, 1],
    };
    s.vehicles[1].initial = heapless::Vec::from_slice(&[5.0, 5.0]).map_err(|_| Error::internal("state"))?;
    set.push(("single_integrator", s));

    // Running and terminal penalties: vehicle 0 (from (20, 30)) pays for its speed and for
    // leaving the keep-in rectangle, whose right edge x = 21.5 it crosses half way; vehicle 1
    // starts outside its keep-in rectangle (the corner (0, 0)) and leaves the penalty zone after a
    // few steps, and must return to (0, 0) at the end.
    let mut s = base(Prior::Sum, 0.1)?;
    let v = &mut s.vehicles[0];
    v.initial = list(&[20.0, 0.0, 30.0, 0.0])?;
    v.penalties.running.push(speed_penalty(4.0)?).map_err(|_| Error::internal("penalties"))?;
    v.penalties
        .running
        .push(RunningSpec::KeepIn { min: [10.0, 10.0], max: [21.5, 60.0], weight: 2.0 })
        .map_err(|_| Error::internal("penalties"))?;
    let v = &mut s.vehicles[1];
    v.penalties
        .running
        .push(RunningSpec::KeepIn { min: [0.6, 0.6], max: [100.0, 100.0], weight: 4.0 })
        .map_err(|_| Error::internal("penalties"))?;
    v.penalties
        .terminal
        .push(TerminalSpec::ReturnTo { point: [0.0, 0.0], weight: 1.0 })
        .map_err(|_| Error::internal("penalties"))?;
    set.push(("penalties", s));

    // A heterogeneous fleet: the paper's wide camera and a short-range probe (reach 12, about
    // one cell spacing) with a full control weight, starting in the middle of the field.
    let mut s = base(Prior::Bumps, 0.1)?;
    let v = &mut s.vehicles[1];
    v.sensor = SensorSpec::Probe { r0: 0.05, sigma: 12.0 };
    v.initial = list(&[60.0, 0.0, 40.0, 0.0])?;
    v.control_weight = list(&[1.5, 0.4, 0.4, 0.8])?;
    set.push(("probe_and_camera", s));

    // A unicycle (a boat at speed 2, turning) next to a point mass, with process noise and a
    // forecast 4 steps beyond the window.
    let mut s = base(Prior::Sum, 0.1)?;
    s.vehicles[1] = unicycle([30.0, 20.0], 0.8, 2.0, SensorSpec::Camera { beta: 0.3, eps: 0.01 })?;
    s.field.w = CellSpec::Uniform(0.005);
    s.horizon.forecast = s.horizon.steps + 4;
    set.push(("unicycle", s));

    // Measurement schedules and routine sensors: vehicle 0 measures every 3 steps (offset 4,
    // that is steps 1, 4, 7, 10), vehicle 1 at steps 2, 5, 6, 11; a fixed camera at the centre
    // every 4 steps (4, 8, 12) and a fixed probe at steps 3, 7, 12. Step 9 measures nothing.
    let mut s = base(Prior::Uniform, 0.1)?;
    s.vehicles[0].schedule = ScheduleSpec::Every { period: 3, offset: 4 };
    s.vehicles[1].schedule = ScheduleSpec::Steps(steps(&[2, 5, 6, 11])?);
    s.fixed_sensors = fixed(&[
        ([50.0, 50.0], SensorSpec::Camera { beta: 0.5, eps: 0.01 }, ScheduleSpec::Every { period: 4, offset: 0 }),
        ([80.0, 20.0], SensorSpec::Probe { r0: 0.1, sigma: 15.0 }, ScheduleSpec::Steps(steps(&[3, 7, 12])?)),
    ])?;
    s.horizon.forecast = s.horizon.steps + 3;
    set.push(("schedules_fixed", s));

    // A logistically growing field: the estimate is 1 far out and 3.5 at the centre, so the
    // transitions a_k range from about 1.03 (growing) to 0.9 (saturated) and change with k;
    // with process noise and 6 forecast steps beyond the window, along which growth continues.
    let mut s = base(Prior::Bumps, 0.1)?;
    let mut bumps = heapless::Vec::new();
    let _ = bumps.push(BumpSpec { amplitude: 2.5, center: [50.0, 50.0], width: 25.0 });
    s.field.growth = Some(GrowthSpec { gamma: 0.08, kappa: 3.0, estimate: CellSpec::Bumps { base: 1.0, bumps } });
    let mut bumps = heapless::Vec::new();
    let _ = bumps.push(BumpSpec { amplitude: 0.03, center: [30.0, 60.0], width: 15.0 });
    s.field.w = CellSpec::Bumps { base: 0.005, bumps };
    s.horizon.forecast = s.horizon.steps + 6;
    set.push(("logistic_growth", s));

    // Everything at once: two point masses (a camera measuring every 3 steps, a probe with a
    // full control weight, a penalty on straying from (10, 10) and on speeds other than 0.2,
    // and a return to base) and a unicycle with a camera,
    // a keep-in rectangle whose top edge it crosses and a return to its start; a fixed camera
    // every step and a fixed probe on some; a growing field with an explicit estimate, process
    // noise and a forecast 5 steps beyond the window.
    let mut s = base(Prior::Sum, 0.1)?;
    s.vehicles[0].schedule = ScheduleSpec::Every { period: 3, offset: 2 };
    let v = &mut s.vehicles[1];
    v.sensor = SensorSpec::Probe { r0: 0.05, sigma: 15.0 };
    v.control_weight = list(&[1.0, 0.3, 0.3, 2.0])?;
    let cruise =
        RunningSpec::Quadratic { weights: list(&[0.002, 2.0, 0.002, 2.0])?, reference: list(&[10.0, 0.2, 10.0, 0.2])? };
    v.penalties.running.push(cruise).map_err(|_| Error::internal("penalties"))?;
    v.penalties
        .terminal
        .push(TerminalSpec::ReturnTo { point: [0.0, 0.0], weight: 0.5 })
        .map_err(|_| Error::internal("penalties"))?;
    let mut boat = unicycle([70.0, 30.0], 2.0, 1.5, SensorSpec::Camera { beta: 0.3, eps: 0.01 })?;
    boat.penalties
        .running
        .push(RunningSpec::KeepIn { min: [40.0, 0.0], max: [100.0, 40.0], weight: 0.3 })
        .map_err(|_| Error::internal("penalties"))?;
    boat.penalties
        .terminal
        .push(TerminalSpec::ReturnTo { point: [70.0, 30.0], weight: 0.01 })
        .map_err(|_| Error::internal("penalties"))?;
    s.vehicles.push(boat);
    s.fixed_sensors = fixed(&[
        ([50.0, 50.0], SensorSpec::Camera { beta: 1.0, eps: 0.01 }, ScheduleSpec::default()),
        ([20.0, 80.0], SensorSpec::Probe { r0: 0.1, sigma: 12.0 }, ScheduleSpec::Steps(steps(&[4, 8, 9])?)),
    ])?;
    let (nx, n) = (s.grid.nx as usize, (s.grid.nx * s.grid.ny) as usize);
    let estimate = (0..n).map(|j| 0.5 + 0.25 * (j % nx) as f64 + 0.1 * (j / nx) as f64).collect();
    s.field.growth = Some(GrowthSpec { gamma: 0.05, kappa: 2.0, estimate: CellSpec::Explicit(FloatVec(estimate)) });
    s.field.w = CellSpec::Uniform(0.002);
    s.horizon.forecast = s.horizon.steps + 5;
    set.push(("mixed", s));
    Ok(set)
}

/// A fixed-capacity list of `values` (for the fixtures' scenario fields).
fn list<T: Clone, const N: usize>(values: &[T]) -> Result<heapless::Vec<T, N>> {
    heapless::Vec::from_slice(values).map_err(|_| Error::internal("fixture list over its capacity"))
}

/// A schedule's list of steps.
fn steps(values: &[u16]) -> Result<heapless::Vec<u16, MAX_SCHEDULE_STEPS>> {
    list(values)
}

/// A speed penalty `weight/2 |velocity|^2` of the point mass `(x, xdot, y, ydot)`.
fn speed_penalty(weight: f64) -> Result<RunningSpec> {
    Ok(RunningSpec::Quadratic { weights: list(&[0.0, weight, 0.0, weight])?, reference: list(&[0.0; 4])? })
}

/// A unicycle (`dt = 1`) at `start` with `heading` and `speed`, `Qu = diag(1, 5)`, and gentle
/// controls: acceleration `0.05 sin(0.5 k)`, turn rate `0.12 cos(0.4 k)`.
fn unicycle(start: [f64; 2], heading: f64, speed: f64, sensor: SensorSpec) -> Result<VehicleSpec<FloatVec>> {
    let controls = (0..STANDARD_STEPS)
        .flat_map(|k| {
            let k = k as f64;
            [0.05 * (0.5 * k).sin(), 0.12 * (0.4 * k).cos()]
        })
        .collect();
    Ok(VehicleSpec {
        dynamics: DynamicsSpec::Unicycle { dt: 1.0 },
        sensor,
        initial: list(&[start[0], start[1], heading, speed])?,
        control_weight: list(&[1.0, 0.0, 0.0, 5.0])?,
        control_limits: None,
        controls: FloatVec(controls),
        schedule: ScheduleSpec::default(),
        penalties: Default::default(),
    })
}

/// Fixed sensors from `(position, sensor, schedule)`.
fn fixed(sensors: &[([f64; 2], SensorSpec, ScheduleSpec)]) -> Result<heapless::Vec<FixedSensorSpec, MAX_FIXED>> {
    let specs: Vec<FixedSensorSpec> = sensors
        .iter()
        .map(|(position, sensor, schedule)| FixedSensorSpec {
            position: *position,
            sensor: *sensor,
            schedule: schedule.clone(),
        })
        .collect();
    list(&specs)
}

/// Steps of the standard fixtures.
const STANDARD_STEPS: usize = 12;

/// Writes the [`standard`] set's scenario files into `dir` (then run [`bless`]).
pub fn init(dir: &Path) -> Result<Vec<String>> {
    std::fs::create_dir_all(dir).map_err(|e| Error::input(dir.display(), e))?;
    let mut names = Vec::new();
    for (name, s) in standard()? {
        io::write_atomic(&path(dir, name, "json"), (scenario::to_json(&s)? + "\n").as_bytes())?;
        names.push(name.to_owned());
    }
    Ok(names)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every standard fixture: the reference and dao-core agree to the f64 tolerance of
    /// [`check`] on `J`, its parts, the maps and the gradient (and f32 to its own).
    #[test]
    fn reference_and_core_agree_on_the_standard_set() {
        {
            let mut failures = Vec::new();
            for (name, s) in standard().unwrap() {
                let bytes = scenario::encode_checked(&s, name).unwrap();
                let golden = golden(&s).unwrap();
                let (v64, g64) = compare::<f64>(&bytes, &golden).unwrap();
                let (v32, g32) = compare::<f32>(&bytes, &golden).unwrap();
                println!(
                    "{name:<20} J = {:>12.6} (trace {:>12.6}, effort {:>10.6})  f64: {v64:.2e} {g64:.2e}  f32: {v32:.2e} {g32:.2e}",
                    golden.cost, golden.trace_term, golden.effort_term
                );
                let (t64, t32) = (Tolerance::of("f64"), Tolerance::of("f32"));
                if v64 > t64.value || g64 > t64.gradient || v32 > t32.value || g32 > t32.gradient {
                    failures.push(name);
                }
            }
            assert!(failures.is_empty(), "disagree: {failures:?}");
        }
    }

    /// The reference's gradient on the new fixtures matches central differences of its cost
    /// (a sample of components per fixture; slow, about a minute).
    /// `cargo test -p dao-host --lib -- --ignored --nocapture fixture_gradients`
    #[test]
    #[ignore]
    fn fixture_gradients_match_differences() {
        let new = ["penalties", "probe_and_camera", "unicycle", "schedules_fixed", "logistic_growth", "mixed"];
        for (name, s) in standard().unwrap().into_iter().filter(|(n, _)| new.contains(n)) {
            let (problem, controls) = reference_problem(&s).unwrap();
            let e = problem.evaluate(&controls).unwrap();
            let scale = e.gradient.iter().flatten().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
            let mut worst = 0.0f64;
            for i in 0..controls.len() {
                for k in [0, 5, controls[i].len() - 1] {
                    for c in 0..controls[i][k].len() {
                        let h = 1e-4;
                        let f = |d: f64| {
                            let mut u = controls.clone();
                            u[i][k][c] += d;
                            problem.cost(&u).unwrap()
                        };
                        let fd = (f(h) - f(-h)) / (2.0 * h);
                        let an = e.gradient[i][k][c];
                        worst = worst.max((fd - an).abs() / an.abs().max(1e-3 * scale));
                    }
                }
            }
            println!("{name}: largest |dJ/du| {scale:.3e}, worst relative difference error {worst:.2e}");
            assert!(worst < 1e-5, "{name}: {worst}");
        }
    }

    /// The standard fixtures are sensible: every vehicle stays in the domain, and the keep-in
    /// penalties are active at some steps and not at others.
    #[test]
    fn standard_fixtures_are_sensible() {
        for (name, s) in standard().unwrap() {
            let (problem, controls) = reference_problem(&s).unwrap();
            let e = problem.evaluate(&controls).unwrap();
            for (i, path) in e.positions.iter().enumerate() {
                assert!(path.iter().flatten().all(|x| (-1.0..=101.0).contains(x)), "{name} vehicle {i} leaves");
                for p in &s.vehicles[i].penalties.running {
                    if let RunningSpec::KeepIn { min, max, .. } = p {
                        let out = (0..s.horizon.steps as usize)
                            .filter(|&k| (0..2).any(|a| path[k][a] < min[a] || path[k][a] > max[a]))
                            .count();
                        println!("{name} vehicle {i}: outside its keep-in at {out} of steps 0..K-1");
                        assert!(out > 0 && out < s.horizon.steps as usize, "{name} vehicle {i}: keep-in at {out}");
                    }
                }
                let (a, b) = (path[0], path[path.len() - 1]);
                println!("{name} vehicle {i}: ({:.2}, {:.2}) -> ({:.2}, {:.2})", a[0], a[1], b[0], b[1]);
            }
        }
    }
}

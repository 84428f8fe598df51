//! `dao.Live`: the live loop a ground station or companion computer drives with real data
//! (`dao_engine::mission::live`): take the controls of a step, send them, assimilate what
//! came back, replan.

use numpy::{IntoPyArray, PyArray2, PyArrayMethods, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use self_cell::self_cell;

use dao_core::mission::Verification;
use dao_engine::geography::Geography;
use dao_engine::mission::live::{Live as Engine, Reading, SensorId};
use dao_engine::mission::log::step_of;
use dao_engine::mission::strategy::Budget;
use dao_engine::mission::{LiveRequest, Request, Setup};
use dao_engine::session::Precision;
use dao_engine::watch::Unwatched;

use crate::error::{from_flag, host, input};
use crate::mission::replan_dict;
use crate::options::{whole, whole_or_none};
use crate::scenario::Scenario;

self_cell!(
    /// A setup and the live mission that borrows it.
    struct Owned {
        owner: Setup,
        #[not_covariant]
        dependent: Flying,
    }
);

/// The live mission over a setup it borrows.
type Flying<'a> = Engine<'a, f64>;

/// A live DAO mission over a diagonal scenario, driven step by step with real measurements
/// (float64). At step `s`: `replan(...)` (optional: otherwise `controls()` replans every
/// `replan_every` steps), `controls()` (send them to the vehicles), then `assimilate(time,
/// measurements)` with what came back for step `s + 1`. The mission filter, planner and warm
/// start are `dao-host mission`'s DAO; a log of a simulated run replays it bit for bit. The
/// object stays on the thread that made it, and its replans run there, holding the
/// interpreter (bound them with `evals` or `budget`).
#[pyclass(module = "dao", unsendable)]
pub struct Live {
    owned: Owned,
    geography: Option<Geography>,
    nx: usize,
    ny: usize,
}

/// The budget of `evals` evaluations or `budget` seconds.
fn budget_of(evals: Option<i64>, budget: Option<f64>) -> PyResult<Option<Budget>> {
    match (evals, budget) {
        (Some(_), Some(_)) => Err(input("budget", "give evals or budget, not both")),
        (Some(n), None) => Ok(Some(Budget::Evaluations(whole("evals", n, 1..=i64::MAX)?))),
        (None, Some(s)) if s.is_finite() && s > 0.0 => Ok(Some(Budget::Seconds(s))),
        (None, Some(s)) => Err(input("budget", format_args!("must be a positive number of seconds, got {s}"))),
        (None, None) => Ok(None),
    }
}

#[pymethods]
impl Live {
    /// The live mission of `scenario` (a diagonal one) of `steps` steps (default `4 K`),
    /// replanning every `replan_every` steps (default `max(1, K / 5)`) within `evals`
    /// evaluations of J (or `budget` seconds) each; `verification` is `"rolling"` or
    /// `"fixed"`; `plan_threads` threads evaluate each plan (the same bits for any count).
    /// Raises `DaoError` naming the argument.
    #[new]
    #[pyo3(signature = (scenario, steps=None, replan_every=None, evals=40, budget=None, verification="rolling", plan_threads=1))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        scenario: Bound<'_, Scenario>,
        steps: Option<i64>,
        replan_every: Option<i64>,
        evals: i64,
        budget: Option<f64>,
        verification: &str,
        plan_threads: i64,
    ) -> PyResult<Self> {
        let data = scenario.get().data.clone();
        let any = 0..=i64::MAX;
        let verification = match verification {
            "rolling" => Verification::Rolling,
            "fixed" => Verification::Fixed,
            other => {
                return Err(input("verification", format_args!("expected \"rolling\" or \"fixed\", got {other:?}")));
            }
        };
        let request: Request = LiveRequest {
            steps: whole_or_none("steps", steps, any.clone())?,
            replan_every: whole_or_none("replan_every", replan_every, any.clone())?,
            budget,
            evals: whole("evals", evals, any.clone())?,
            verification,
            precision: Precision::F64,
            plan_threads: whole("plan_threads", plan_threads, any)?,
        }
        .into();
        let s = &data.scenario;
        let options = request.options(s.horizon.steps as usize, s.vehicles.len()).map_err(from_flag)?;
        let setup = Setup::new(&data.source, s.clone(), data.bytes.clone(), data.ensemble.clone(), options)
            .map_err(from_flag)?;
        let geography = data.geography.as_ref().map(Geography::new).transpose().map_err(host)?;
        let owned = Owned::try_new(setup, |setup| Engine::<f64>::new(setup)).map_err(host)?;
        Ok(Self { owned, geography, nx: s.grid.nx as usize, ny: s.grid.ny as usize })
    }

    /// The present mission step `s` (steps closed so far).
    #[getter]
    fn step(&mut self) -> usize {
        self.owned.with_dependent_mut(|_, live| live.step())
    }

    /// The mission's length `T` in steps.
    #[getter]
    fn steps(&mut self) -> usize {
        self.owned.with_dependent_mut(|_, live| live.steps())
    }

    /// The time of the present step: seconds since the start with a `geography` member, else
    /// the step.
    #[getter]
    fn time(&mut self) -> f64 {
        let s = self.step() as f64;
        self.geography.as_ref().map_or(s, |g| s * g.spec().step_seconds)
    }

    /// Plans now within `evals` evaluations of J or `budget` seconds (default: the mission's
    /// budget; later replans keep the one given) and takes the plan's controls for this step.
    /// Returns the replan: a dict of `step`, `horizon`, `evaluations`, `status`,
    /// `predicted_trace`, `predicted_effort`, `seconds`. Raises `DaoError` once this step's
    /// controls were given (assimilate first) or after the mission's end.
    #[pyo3(signature = (evals=None, budget=None))]
    fn replan<'py>(
        &mut self,
        py: Python<'py>,
        evals: Option<i64>,
        budget: Option<f64>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let given = budget_of(evals, budget)?;
        let r = self.owned.with_dependent_mut(|setup, live| {
            let b = given.unwrap_or(setup.options.budget);
            live.replan(b, &Unwatched).map_err(host)
        })?;
        replan_dict(py, &r)
    }

    /// The controls of this step, one per vehicle: a float64 array of its components, or None
    /// for a lost vehicle. Replans first when the interval says so.
    fn controls<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let (controls, dims) = self.owned.with_dependent_mut(|_, live| {
            let dims = live.control_dims();
            live.controls(&Unwatched).map(|c| (c, dims)).map_err(host)
        })?;
        let out = PyList::empty(py);
        for (u, c) in controls.iter().zip(dims) {
            match u {
                Some(u) => out.append(u.as_slice()[..c].to_vec().into_pyarray(py))?,
                None => out.append(py.None())?,
            }
        }
        Ok(out)
    }

    /// Every vehicle's predicted positions under the present plan from this step on: a list of
    /// float64 `(k, 2)` arrays, grid units, or latitude/longitude in degrees with
    /// `lat_lon=True` (a scenario with a `geography` member).
    #[pyo3(signature = (lat_lon=false))]
    fn waypoints<'py>(&mut self, py: Python<'py>, lat_lon: bool) -> PyResult<Bound<'py, PyList>> {
        let paths = self.owned.with_dependent_mut(|_, live| live.plan_paths());
        let out = PyList::empty(py);
        for path in paths {
            let points = if lat_lon {
                let geo = self
                    .geography
                    .as_ref()
                    .ok_or_else(|| input("lat_lon", "the scenario has no `geography` member"))?;
                path.iter().map(|p| geo.lat_lon(*p, "waypoints")).collect::<Result<Vec<_>, _>>().map_err(host)?
            } else {
                path
            };
            let flat: Vec<f64> = points.iter().flatten().copied().collect();
            let array = flat.into_pyarray(py).reshape([points.len(), 2])?;
            out.append(array)?;
        }
        Ok(out)
    }

    /// Closes this step with what came back for the next one, at `time` (seconds since the
    /// start with a `geography` member, else the step `s + 1`). `measurements` is a list of
    /// dicts: `sensor` (`"vehicle-I"` or `"fixed-K"`), `position` (x, y in grid units) or
    /// `lat_lon` (degrees), and for a reading `values` (one per cell, grid order) and
    /// optionally `noise` (variances; they must agree with the sensor model); one without
    /// `values` is a vehicle's position fix. Nothing changes on error (`DaoError` naming the
    /// item and field).
    fn assimilate(&mut self, time: f64, measurements: Bound<'_, PyList>) -> PyResult<()> {
        let at = step_of(time, self.geography.as_ref()).map_err(|why| input("time", why))?;
        let (mut fixes, mut readings) = (Vec::new(), Vec::new());
        for (n, item) in measurements.iter().enumerate() {
            let field = |f: &str| format!("measurements[{n}].{f}");
            let d = item.cast::<PyDict>().map_err(|_| input(format!("measurements[{n}]"), "is not a dict"))?;
            let name: String = d
                .get_item("sensor")?
                .ok_or_else(|| input(field("sensor"), "is missing"))?
                .extract()
                .map_err(|_| input(field("sensor"), "is not a string"))?;
            let sensor = SensorId::parse(&name).ok_or_else(|| {
                input(field("sensor"), format_args!("{name:?} is not `vehicle-I` or `fixed-K` (from 0)"))
            })?;
            let position = match (d.get_item("position")?, d.get_item("lat_lon")?) {
                (Some(p), None) => {
                    let (x, y): (f64, f64) =
                        p.extract().map_err(|_| input(field("position"), "is not a pair of numbers"))?;
                    [x, y]
                }
                (None, Some(p)) => {
                    let ll: (f64, f64) =
                        p.extract().map_err(|_| input(field("lat_lon"), "is not a pair of numbers"))?;
                    let geo = self
                        .geography
                        .as_ref()
                        .ok_or_else(|| input(field("lat_lon"), "the scenario has no `geography` member"))?;
                    geo.grid([ll.0, ll.1], &field("lat_lon")).map_err(host)?
                }
                _ => return Err(input(field("position"), "give `position` (x, y) or `lat_lon`, one of them")),
            };
            let array = |key: &str| -> PyResult<Option<Vec<f64>>> {
                match d.get_item(key)? {
                    None => Ok(None),
                    Some(v) if v.is_none() => Ok(None),
                    Some(v) => {
                        let a: PyReadonlyArray1<'_, f64> =
                            v.extract().map_err(|_| input(field(key), "is not a 1-D sequence of numbers"))?;
                        Ok(Some(a.as_array().to_vec()))
                    }
                }
            };
            match (array("values")?, sensor) {
                (None, SensorId::Vehicle(i)) => fixes.push((i, position)),
                (None, SensorId::Fixed(_)) => {
                    return Err(input(field("values"), "a fixed sensor's item needs its values"));
                }
                (Some(values), _) => readings.push(Reading { sensor, position, values, noise: array("noise")? }),
            }
        }
        self.owned.with_dependent_mut(|_, live| live.assimilate(at, &fixes, &readings, &Unwatched).map_err(host))
    }

    /// Reports vehicle `vehicle` (from 0) lost: it neither moves nor measures from now on, and
    /// the next step is replanned without it.
    fn lose(&mut self, vehicle: i64) -> PyResult<()> {
        let i = whole("vehicle", vehicle, 0..=i64::MAX)?;
        self.owned.with_dependent_mut(|_, live| live.lose(i)).map_err(host)
    }

    /// The filter's estimate, float64 `(ny, nx)` (field units).
    #[getter]
    fn estimate<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let v = self.owned.with_dependent_mut(|_, live| live.estimate());
        v.into_pyarray(py).reshape([self.ny, self.nx])
    }

    /// The filter's variance, float64 `(ny, nx)` (field units²).
    #[getter]
    fn variance<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let v = self.owned.with_dependent_mut(|_, live| live.variance());
        v.into_pyarray(py).reshape([self.ny, self.nx])
    }

    /// The filter's target-weighted variance `sum_j t_j p_j` now.
    #[getter]
    fn weighted_variance(&mut self) -> PyResult<f64> {
        self.owned.with_dependent_mut(|_, live| live.weighted_variance()).map_err(host)
    }

    /// Every vehicle's position now, float64 `(vehicles, 2)` (grid units).
    #[getter]
    fn positions<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let p = self.owned.with_dependent_mut(|_, live| live.positions());
        let n = p.len();
        p.into_iter().flatten().collect::<Vec<f64>>().into_pyarray(py).reshape([n, 2])
    }

    fn __repr__(&mut self) -> String {
        let (s, t) = (self.step(), self.steps());
        format!("dao.Live(step {s} of {t}, {} x {} grid)", self.nx, self.ny)
    }
}

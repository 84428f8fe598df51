//! `dao.Scenario`: a validated scenario, loaded from a JSON file, JSON text, a dict, postcard
//! bytes or a preset.
//!
//! Every way in ends where dao-host's commands end: the scenario is encoded to the postcard
//! bytes a vehicle receives and decoded and validated by dao-core's own loader
//! (`dao_engine::format::scenario::encode_checked`), so Python accepts a scenario exactly when
//! `dao-host` and a vehicle would. A JSON scenario may carry dao-host's host-only `ensemble`
//! member (a field that moves); `dao.evaluate` and `dao.plan` then use the ensemble engine, as
//! `dao-host eval` and `dao-host plan` do.

use std::path::PathBuf;
use std::sync::Arc;

use numpy::PyArray3;
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyFloat, PyList, PyString, PyTuple};

use dao_engine::error::{Error, InFile, Result};
use dao_engine::format::controls_file::{ControlShape, ControlTable};
use dao_engine::format::ensemble::{self, EnsembleSpec, HostFile};
use dao_engine::format::geography::{self, GeographySpec};
use dao_engine::format::scenario::{self, HostScenario};
use dao_engine::session::Session;

use crate::compute::detached;
use crate::error::{host, input};

/// A validated scenario and what the functions need of it.
#[derive(Debug, Clone)]
pub struct Data {
    /// Where it came from, as errors name it (a file path, `json text`, `dict`, `bytes`,
    /// `preset paper`, ...).
    pub source: String,
    /// The scenario.
    pub scenario: HostScenario,
    /// The host-only ensemble member, if any (validated).
    pub ensemble: Option<EnsembleSpec>,
    /// The host-only geography member, if any (validated).
    pub geography: Option<GeographySpec>,
    /// The validated postcard bytes of the ordinary scenario.
    pub bytes: Vec<u8>,
    /// The shape of its controls.
    pub shape: ControlShape,
    /// Its initial controls, `[vehicle][step][component]`.
    pub initial: ControlTable,
}

impl Data {
    /// Validates `scenario` (and `ensemble` and `geography`) through the postcard bytes;
    /// `source` names it in errors.
    pub fn checked(
        source: &str,
        scenario: HostScenario,
        ensemble: Option<EnsembleSpec>,
        geography: Option<GeographySpec>,
    ) -> Result<Self> {
        let bytes = scenario::encode_checked(&scenario, source)?;
        if let Some(e) = &ensemble {
            e.check().in_file(source)?;
            ensemble::check_field(&scenario).in_file(source)?;
        }
        if let Some(g) = &geography {
            g.check().in_file(source)?;
        }
        Self::of_file(source, HostFile { bytes, scenario, ensemble, geography })
    }

    /// The data of a validated scenario file.
    fn of_file(source: &str, file: HostFile) -> Result<Self> {
        let HostFile { bytes, scenario, ensemble, geography } = file;
        let session = Session::<f64>::load(&bytes).in_file(source)?;
        let shape = session.shape().clone();
        let initial = shape.table(session.initial());
        drop(session);
        Ok(Self { source: source.to_string(), scenario, ensemble, geography, bytes, shape, initial })
    }

    /// The scenario's JSON text (with its host-only members, if any), in dao-host's layout.
    pub fn json(&self) -> Result<String> {
        ensemble::to_json(&self.scenario, self.ensemble.as_ref(), self.geography.as_ref())
    }

    /// The scenario as the file dao-host reads (a copy).
    pub fn host_file(&self) -> HostFile {
        HostFile {
            bytes: self.bytes.clone(),
            scenario: self.scenario.clone(),
            ensemble: self.ensemble.clone(),
            geography: self.geography,
        }
    }
}

/// Reads the scenario file `path`: postcard if it ends in `.dao`, JSON otherwise.
fn read_file(path: PathBuf) -> Result<Data> {
    Data::of_file(&path.display().to_string(), ensemble::read(&path)?)
}

/// Parses JSON text, `source` naming it in errors.
fn parse_json(text: &str, source: &str) -> Result<Data> {
    let (s, e) = ensemble::from_json(text).in_file(source)?;
    let g = geography::from_json(text).in_file(source)?;
    Data::checked(source, s, e, g)
}

/// [`parse_json`] of the text a dict was dumped to: its errors name the member path only,
/// since a line and column of text the caller never wrote mean nothing to them.
fn parse_dict(text: &str) -> Result<Data> {
    parse_json(text, "dict").map_err(|e| match e {
        Error::Input { source, message } => Error::Input { source, message: without_position(&message) },
        other => other,
    })
}

/// `message` without serde_json's ` at line L column C` and ` (line L column C)`.
fn without_position(message: &str) -> String {
    let mut out = message.to_string();
    for (open, close) in [(" at line ", ""), (" (line ", ")")] {
        while let Some(i) = out.find(open) {
            let rest = &out[i + open.len()..];
            let digits = |s: &str| s.find(|c: char| !c.is_ascii_digit()).unwrap_or(s.len());
            let n = digits(rest);
            let Some(tail) = rest[n..].strip_prefix(" column ") else { break };
            let m = digits(tail);
            let Some(after) = tail[m..].strip_prefix(close) else { break };
            if n == 0 || m == 0 {
                break;
            }
            out = format!("{}{after}", &out[..i]);
        }
    }
    out
}

/// Decodes postcard bytes.
fn decode(bytes: Vec<u8>) -> Result<Data> {
    let source = "bytes";
    if bytes.trim_ascii_start().starts_with(b"{") {
        let why = "these look like JSON text, not postcard: pass the text (`dao.load(data.decode())`) or use \
                   `dao.Scenario.from_json`";
        return Err(Error::input(source, why));
    }
    let s = scenario::from_postcard(&bytes).map_err(|e| Error::input(source, e))?;
    Data::of_file(source, HostFile { bytes, scenario: s, ensemble: None, geography: None })
}

/// A validated dao scenario (immutable). Make one with `dao.load`, the `Scenario.from_*`
/// constructors or a preset (`dao.preset_paper`, ...); pass it to `dao.evaluate`, `dao.plan`,
/// `dao.waypoints` and `dao.mission`.
///
/// Controls arrays have shape `(vehicles, steps, components)`: `components` is the largest
/// control dimension of the fleet (2 for point masses and unicycles: accelerations or
/// acceleration and turn rate per step); a vehicle with fewer components is padded with 0.
#[pyclass(frozen, module = "dao")]
pub struct Scenario {
    /// The scenario and what the functions need of it.
    pub data: Arc<Data>,
}

impl Scenario {
    /// Wraps `data`.
    pub fn of(data: Data) -> Self {
        Self { data: Arc::new(data) }
    }
}

#[pymethods]
impl Scenario {
    /// Reads a scenario file: postcard if the name ends in `.dao`, JSON otherwise
    /// (`docs/scenario.md`). Raises `DaoError` naming the file and the field.
    #[staticmethod]
    fn from_file(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        detached(py, host, move |_| read_file(path)).map(Self::of)
    }

    /// Parses a scenario from JSON text. Raises `DaoError` naming the member path (and line and
    /// column for a parse error).
    #[staticmethod]
    fn from_json(py: Python<'_>, text: String) -> PyResult<Self> {
        detached(py, host, move |_| parse_json(&text, "json text")).map(Self::of)
    }

    /// A scenario from a dict of the JSON form (converted with `json.dumps`; numpy arrays and
    /// scalars inside are converted with their `tolist()`). Raises `DaoError` naming the
    /// member path, also of a NaN or infinite number.
    #[staticmethod]
    fn from_dict(py: Python<'_>, value: &Bound<'_, PyAny>) -> PyResult<Self> {
        let source = "dict";
        if let Some((path, x)) = non_finite(value, String::new())? {
            return Err(input(
                source,
                format_args!("{path}: must be a finite number (NaN and infinities are not JSON numbers), got {x}"),
            ));
        }
        let kwargs = PyDict::new(py);
        kwargs.set_item("default", wrap_pyfunction!(json_default, py)?)?;
        let text: String = py
            .import("json")?
            .call_method("dumps", (value,), Some(&kwargs))
            .map_err(|e| input(source, format_args!("not a JSON form: {e}")))?
            .extract()?;
        detached(py, host, move |_| parse_dict(&text)).map(Self::of)
    }

    /// Decodes and validates postcard bytes (what a vehicle receives).
    #[staticmethod]
    fn from_postcard(py: Python<'_>, data: Vec<u8>) -> PyResult<Self> {
        detached(py, host, move |_| decode(data)).map(Self::of)
    }

    /// Where the scenario came from, as error messages name it.
    #[getter]
    fn source(&self) -> String {
        self.data.source.clone()
    }

    /// Number of vehicles.
    #[getter]
    fn vehicles(&self) -> usize {
        self.data.shape.dims.len()
    }

    /// Planned steps `K`.
    #[getter]
    fn steps(&self) -> usize {
        self.data.shape.steps
    }

    /// The forecast step `F >= K`.
    #[getter]
    fn forecast(&self) -> u32 {
        self.data.scenario.horizon.forecast
    }

    /// Grid points along x.
    #[getter]
    fn nx(&self) -> u32 {
        self.data.scenario.grid.nx
    }

    /// Grid points along y.
    #[getter]
    fn ny(&self) -> u32 {
        self.data.scenario.grid.ny
    }

    /// Control components of each vehicle.
    #[getter]
    fn control_dims(&self) -> Vec<usize> {
        self.data.shape.dims.clone()
    }

    /// True when the scenario has the host-only `ensemble` member (a field that moves).
    #[getter]
    fn has_ensemble(&self) -> bool {
        self.data.ensemble.is_some()
    }

    /// The scenario's initial controls, float64 `(vehicles, steps, components)`.
    #[getter]
    fn initial_controls<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray3<f64>>> {
        crate::arrays::controls(py, &self.data.shape, &self.data.initial)
    }

    /// The host-only `geography` member as a dict of its JSON form (origin, projection,
    /// metres per unit, step seconds, altitude), or `None`: where the grid lies on the Earth,
    /// which `dao.export` needs.
    #[getter]
    fn geography<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        let Some(g) = &self.data.geography else { return Ok(None) };
        let text = dao_engine::format::json_text::to_text(g).map_err(host)?;
        py.import("json")?.call_method1("loads", (text,)).map(Some)
    }

    /// The JSON text of the scenario (with its host-only members, if any).
    fn to_json(&self) -> PyResult<String> {
        self.data.json().map_err(host)
    }

    /// The scenario as a dict of its JSON form (`json.loads(self.to_json())`).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let text = self.to_json()?;
        py.import("json")?.call_method1("loads", (text,))
    }

    /// The postcard bytes a vehicle receives (without the host-only members).
    fn to_postcard<'py>(&self, py: Python<'py>) -> Bound<'py, PyBytes> {
        PyBytes::new(py, &self.data.bytes)
    }

    fn __repr__(&self) -> String {
        let g = &self.data.scenario.grid;
        let ensemble = if self.data.ensemble.is_some() { ", ensemble" } else { "" };
        format!(
            "Scenario({}: {} x {} grid, {} vehicles, K = {}, F = {}{ensemble})",
            self.data.source,
            g.nx,
            g.ny,
            self.data.shape.dims.len(),
            self.data.shape.steps,
            self.data.scenario.horizon.forecast
        )
    }
}

/// `json.dumps`'s fallback for what it cannot write itself: numpy arrays and scalars (anything
/// with `tolist()`) become lists and numbers.
#[pyfunction]
fn json_default<'py>(value: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    if value.hasattr("tolist")? {
        value.call_method0("tolist")
    } else {
        Err(PyTypeError::new_err(format!("{} is not a JSON value", value.get_type().name()?)))
    }
}

/// The member path (`vehicles[0].sensor.camera.beta`) and value of the first NaN or infinite
/// float in the dicts, lists and tuples of `value` (numpy arrays through `tolist()`), below
/// the path `at`.
fn non_finite(value: &Bound<'_, PyAny>, at: String) -> PyResult<Option<(String, f64)>> {
    if let Ok(d) = value.cast::<PyDict>() {
        for (k, v) in d.iter() {
            let key: String = k.str()?.extract()?;
            let path = if at.is_empty() { key } else { format!("{at}.{key}") };
            if let Some(found) = non_finite(&v, path)? {
                return Ok(Some(found));
            }
        }
    } else if value.is_instance_of::<PyList>() || value.is_instance_of::<PyTuple>() {
        for (i, v) in value.try_iter()?.enumerate() {
            if let Some(found) = non_finite(&v?, format!("{at}[{i}]"))? {
                return Ok(Some(found));
            }
        }
    } else if value.is_instance_of::<PyFloat>() {
        let x: f64 = value.extract()?;
        if !x.is_finite() {
            return Ok(Some((at, x)));
        }
    } else if !value.is_instance_of::<PyString>() && value.hasattr("tolist")? {
        return non_finite(&value.call_method0("tolist")?, at);
    }
    Ok(None)
}

/// Loads a scenario from any of: a path (`str` or `os.PathLike`; `.dao` is postcard, anything
/// else JSON), JSON text (a `str` starting with `{`), a dict of the JSON form, or postcard
/// `bytes`. Raises `DaoError` naming the source and the field.
#[pyfunction]
pub fn load(py: Python<'_>, source: &Bound<'_, PyAny>) -> PyResult<Scenario> {
    if source.is_instance_of::<PyDict>() {
        return Scenario::from_dict(py, source);
    }
    if let Ok(bytes) = source.cast::<PyBytes>() {
        return Scenario::from_postcard(py, bytes.as_bytes().to_vec());
    }
    if let Ok(text) = source.cast::<PyString>() {
        let text: String = text.extract()?;
        if text.trim_start().starts_with('{') {
            return Scenario::from_json(py, text);
        }
        return Scenario::from_file(py, PathBuf::from(text));
    }
    match source.extract::<PathBuf>() {
        Ok(path) => Scenario::from_file(py, path),
        Err(_) => Err(input(
            "load",
            format_args!(
                "expected a path, JSON text, a dict or postcard bytes, got {}",
                source.get_type().name().map_or_else(|_| "an unknown type".to_string(), |n| n.to_string())
            ),
        )),
    }
}

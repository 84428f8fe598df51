//! Between dao-engine's nested lists and numpy arrays.
//!
//! - Controls and gradients: dao-engine's `ControlTable` (`[vehicle][step][component]`) and a
//!   float64 array of shape `(vehicles, steps, components)`, where `components` is the largest
//!   `control_dim` of the fleet (2 for every dynamics but a 1-input linear model). A vehicle
//!   with fewer components has its last columns padded with zeros; on input those entries must
//!   be 0.
//! - Waypoints: `(vehicles, steps + 1, 2)`, positions `(x, y)` in length units at steps
//!   `0..=K`.
//! - Maps over the grid: `(ny, nx)`, row `iy`, column `ix` (cell `j = iy * nx + ix`).
//!
//! Every array dao returns is read-only ([`read_only`]): a result is a value, and writing
//! into it raises `ValueError` instead of changing what the next read of the attribute
//! returns (copy it with `numpy.array(x)` to change it).

use numpy::ndarray::{Array1, Array2, Array3, Dimension};
use numpy::{IntoPyArray, PyArray, PyArray1, PyArray2, PyArray3, PyArrayDyn, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use dao_engine::format::controls_file::{ControlShape, ControlTable};

use crate::error::input;

/// `array` with numpy's `writeable` flag cleared.
pub fn read_only<'py, D: Dimension>(array: Bound<'py, PyArray<f64, D>>) -> PyResult<Bound<'py, PyArray<f64, D>>> {
    let kwargs = PyDict::new(array.py());
    kwargs.set_item("write", false)?;
    array.call_method("setflags", (), Some(&kwargs))?;
    Ok(array)
}

/// Components per step of a control array of `shape`: the largest `control_dim`.
pub fn components(shape: &ControlShape) -> usize {
    shape.dims.iter().copied().max().unwrap_or(0)
}

/// A control table of `shape` as a float64 array `(vehicles, steps, components)`, padded
/// with zeros.
pub fn controls<'py>(
    py: Python<'py>,
    shape: &ControlShape,
    table: &ControlTable,
) -> PyResult<Bound<'py, PyArray3<f64>>> {
    let (nv, nk, nc) = (shape.dims.len(), shape.steps, components(shape));
    let mut flat = vec![0.0; nv * nk * nc];
    for (i, steps) in table.iter().enumerate().take(nv) {
        for (k, u) in steps.iter().enumerate().take(nk) {
            for (c, x) in u.iter().enumerate().take(nc) {
                if let Some(slot) = flat.get_mut((i * nk + k) * nc + c) {
                    *slot = *x;
                }
            }
        }
    }
    let array = Array3::from_shape_vec((nv, nk, nc), flat).map_err(|e| input("controls", e))?;
    read_only(array.into_pyarray(py))
}

/// The array-like `value` (anything `numpy.asarray` takes) as a control table of `shape`.
/// Errors name `what` (the argument) and the first entry that does not fit: the shape,
/// a non-finite entry (`controls[1][4][0]: must be finite, got NaN`) or a non-zero padding
/// entry.
pub fn table_of(value: &Bound<'_, PyAny>, shape: &ControlShape, what: &str) -> PyResult<ControlTable> {
    let py = value.py();
    let kwargs = PyDict::new(py);
    kwargs.set_item("dtype", "float64")?;
    let array = py
        .import("numpy")?
        .call_method("asarray", (value,), Some(&kwargs))
        .map_err(|e| input(what, format_args!("not an array of numbers: {e}")))?;
    let array = array.cast::<PyArrayDyn<f64>>().map_err(|e| input(what, e))?;
    let view = array.readonly();
    let view = view.as_array();
    let (nv, nk, nc) = (shape.dims.len(), shape.steps, components(shape));
    if view.shape() != [nv, nk, nc] {
        return Err(input(
            what,
            format_args!(
                "expected an array of shape (vehicles, steps, components) = ({nv}, {nk}, {nc}), got {:?}",
                view.shape()
            ),
        ));
    }
    let mut table = ControlTable::with_capacity(nv);
    for (i, dim) in shape.dims.iter().copied().enumerate() {
        let mut steps = Vec::with_capacity(nk);
        for k in 0..nk {
            let mut u = Vec::with_capacity(dim);
            for c in 0..nc {
                let x = view.get([i, k, c]).copied().unwrap_or(0.0);
                if !x.is_finite() {
                    return Err(input(format_args!("{what}[{i}][{k}][{c}]"), format_args!("must be finite, got {x}")));
                }
                if c < dim {
                    u.push(x);
                } else if x != 0.0 {
                    return Err(input(
                        format_args!("{what}[{i}][{k}][{c}]"),
                        format_args!("vehicle {i} has {dim} control components; padding must be 0, got {x}"),
                    ));
                }
            }
            steps.push(u);
        }
        table.push(steps);
    }
    Ok(table)
}

/// Waypoints `points[i][k]` as a float64 array `(vehicles, points, 2)` (every vehicle has the
/// same number of points).
pub fn waypoints<'py>(py: Python<'py>, points: &[Vec<[f64; 2]>]) -> PyResult<Bound<'py, PyArray3<f64>>> {
    let n = points.first().map_or(0, Vec::len);
    let flat: Vec<f64> = points.iter().flat_map(|v| v.iter().flatten().copied()).collect();
    let array = Array3::from_shape_vec((points.len(), n, 2), flat).map_err(|e| input("waypoints", e))?;
    read_only(array.into_pyarray(py))
}

/// A per-cell map (`j = iy * nx + ix`) as a float64 array `(ny, nx)`.
pub fn grid_map<'py>(py: Python<'py>, values: Vec<f64>, nx: usize, ny: usize) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let array = Array2::from_shape_vec((ny, nx), values).map_err(|e| input("map", e))?;
    read_only(array.into_pyarray(py))
}

/// A list of numbers as a float64 array.
pub fn vector<'py>(py: Python<'py>, values: Vec<f64>) -> PyResult<Bound<'py, PyArray1<f64>>> {
    read_only(Array1::from_vec(values).into_pyarray(py))
}

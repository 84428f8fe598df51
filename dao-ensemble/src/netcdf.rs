//! Ensembles as NetCDF files (cargo feature `netcdf`): writing a factor's members, and reading
//! a file of ensemble forecasts as a [`Source`] that holds one hyperslab at a time, never the
//! whole file.
//!
//! The layout is the one ensemble tools and xarray expect: a variable over the dimensions
//! `(member, time, y, x)`, in that order, holding the members' values `X` (not anomalies), with
//! coordinate variables `member`, `time`, `y` and `x`. The `time` coordinate holds the planning
//! step of each time index, so a file may hold any set of steps (the writer stores
//! `0, 1, ..., K, F`). The reader turns the members into the factor's rows,
//! `e_{k,j} = (x_{k,j} - mean over members) / sqrt(N - 1)`, cell by cell.

use core::marker::PhantomData;
use core::ops::Range;
use std::path::Path;
use std::sync::Mutex;

use dao_core::Real;

use crate::error::{Error, Result};
use crate::factor::{Factor, Shape, Source};

/// The variable name [`write_ensemble`] is usually given, and readers usually look for.
pub const DEFAULT_VARIABLE: &str = "field";

/// The dimension names of the field variable, in the order the file must have them.
pub const DIMENSIONS: [&str; 4] = ["member", "time", "y", "x"];

/// Where the grid's cells are, for the `x` and `y` coordinate variables of a written file.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Axes {
    /// Cells along `x`.
    pub nx: usize,
    /// Cells along `y`.
    pub ny: usize,
    /// The centre of cell `(0, 0)`, length units.
    pub origin: [f64; 2],
    /// The spacing `[hx, hy]`, length units; cell `(ix, iy)` is at `origin + (ix hx, iy hy)`.
    pub spacing: [f64; 2],
}

fn file_error(path: &Path, message: impl core::fmt::Display) -> Error {
    Error::File { path: path.display().to_string(), message: message.to_string() }
}

/// Writes the ensemble of `factor` and its prior `z0` to a new NetCDF-4 file at `path`.
///
/// The variable `variable` (usually [`DEFAULT_VARIABLE`]) has dimensions
/// `(member, time, y, x)` = `(N, K + 2, ny, nx)`, `N = factor.shape().members`, and holds the
/// members `X = sqrt(N - 1) E` at time indices `0` (the prior, `E = z0`), `1..=K` (`E_1..E_K`)
/// and `K + 1` (`E_F`); the `time` coordinate says which planning step each index is
/// (`0, 1, ..., K, F`). The values are `f32` (NetCDF `float`) for `T = f32` and `f64`
/// (`double`) for `T = f64`, in the field's units. `z0` is `n x N` row-major, as the factor.
///
/// The members are centred on zero, so reading the file back ([`NetcdfSource`]) gives the
/// factor to rounding when its rows sum to zero (anomaly factors, and their free forecasts
/// under a linear model); a factor whose rows do not (a Cholesky factor) comes back centred.
///
/// Memory: one step's `n * N` values at a time.
///
/// # Errors
///
/// [`Error::Shape`] if the factor does not have `nx * ny` cells or `z0` does not hold
/// `nx * ny * N` values; [`Error::TooFewMembers`] for a factor of one column (a square factor
/// of one cell: one member has no spread to write); [`Error::File`] for a variable name that is empty or taken by a
/// coordinate, or a failure to create or write the file.
pub fn write_ensemble<T: Real>(
    path: impl AsRef<Path>,
    axes: &Axes,
    z0: &[T],
    factor: &Factor<T>,
    variable: &str,
) -> Result<()> {
    let path = path.as_ref();
    let shape = factor.shape();
    let (nx, ny, m) = (axes.nx, axes.ny, shape.members);
    let cells = nx.checked_mul(ny).ok_or(Error::Shape { what: "grid cells nx * ny", expected: usize::MAX, got: nx })?;
    if shape.cells != cells {
        return Err(Error::Shape { what: "factor cells vs grid nx * ny", expected: cells, got: shape.cells });
    }
    if m < 2 {
        return Err(Error::TooFewMembers { got: m });
    }
    if z0.len() != cells * m {
        return Err(Error::Shape { what: "prior z0 entries vs cells x members", expected: cells * m, got: z0.len() });
    }
    if variable.is_empty() || DIMENSIONS.contains(&variable) {
        return Err(file_error(path, format!("the field variable cannot be named '{variable}'")));
    }
    let fail = |e: ::netcdf::Error| file_error(path, e);
    let mut file = ::netcdf::create(path).map_err(fail)?;
    let times = shape.steps + 2;
    for (name, len) in DIMENSIONS.iter().zip([m, times, ny, nx]) {
        file.add_dimension(name, len).map_err(fail)?;
    }
    file.add_attribute("title", "ensemble members of a dao-ensemble free forecast").map_err(fail)?;
    file.add_attribute("Conventions", "CF-1.8").map_err(fail)?;

    let mut member = file.add_variable::<i32>("member", &["member"]).map_err(fail)?;
    member.put_attribute("long_name", "ensemble member").map_err(fail)?;
    let ids: Vec<i32> = (0..m).map(|c| i32::try_from(c).unwrap_or(i32::MAX)).collect();
    member.put_values(&ids, ..).map_err(fail)?;

    let mut time = file.add_variable::<i64>("time", &["time"]).map_err(fail)?;
    time.put_attribute("long_name", "planning step").map_err(fail)?;
    time.put_attribute("units", "steps").map_err(fail)?;
    let steps: Vec<i64> = (0..=shape.steps)
        .chain(core::iter::once(shape.forecast))
        .map(|k| i64::try_from(k).unwrap_or(i64::MAX))
        .collect();
    time.put_values(&steps, ..).map_err(fail)?;

    for (name, len, o, h, axis) in
        [("y", ny, axes.origin[1], axes.spacing[1], "Y"), ("x", nx, axes.origin[0], axes.spacing[0], "X")]
    {
        let mut coordinate = file.add_variable::<f64>(name, &[name]).map_err(fail)?;
        coordinate.put_attribute("long_name", format!("cell centre {name}")).map_err(fail)?;
        coordinate.put_attribute("units", "grid length units").map_err(fail)?;
        coordinate.put_attribute("axis", axis).map_err(fail)?;
        let values: Vec<f64> = (0..len).map(|i| o + i as f64 * h).collect();
        coordinate.put_values(&values, ..).map_err(fail)?;
    }

    let single = T::BITS == 32;
    let mut field = if single {
        file.add_variable::<f32>(variable, &DIMENSIONS).map_err(fail)?
    } else {
        file.add_variable::<f64>(variable, &DIMENSIONS).map_err(fail)?
    };
    field.put_attribute("long_name", "ensemble members (sqrt(members - 1) times the anomaly factor)").map_err(fail)?;
    let spread = ((m - 1) as f64).sqrt();
    let mut buffer = vec![0.0_f64; cells * m];
    let step_rows = (1..=shape.steps).map(|k| factor.step(k).unwrap_or(&[]));
    let all = core::iter::once(z0).chain(step_rows).chain(core::iter::once(factor.forecast_rows()));
    for (t, e) in all.enumerate() {
        // (member, y, x) order: member c's field is contiguous.
        for (j, row) in e.chunks_exact(m).enumerate() {
            for (c, v) in row.iter().enumerate() {
                if let Some(slot) = buffer.get_mut(c * cells + j) {
                    *slot = spread * v.as_f64();
                }
            }
        }
        let extents = ([0, t, 0, 0], [m, 1, ny, nx]);
        if single {
            let narrow: Vec<f32> = buffer.iter().map(|v| *v as f32).collect();
            field.put_values(&narrow, extents).map_err(fail)?;
        } else {
            field.put_values(&buffer, extents).map_err(fail)?;
        }
    }
    file.close().map_err(fail)
}

/// The open file and one reusable read buffer, behind the source's lock.
struct Open {
    file: ::netcdf::File,
    /// `members * rows * nx` values of the last hyperslab read.
    buffer: Vec<f64>,
}

/// A [`Source`] reading `E_k` from a NetCDF file of ensemble members, one hyperslab of whole
/// grid rows per call: memory is one read's `N * rows * nx` values, whatever the file holds.
///
/// The file needs a variable of type `float` or `double` over the dimensions
/// `(member, time, y, x)` in that order ([`DIMENSIONS`]), as [`write_ensemble`] writes. If it
/// has a `time` coordinate variable, step `k` is the first time index whose value is `k` and
/// the forecast step `F` the last whose value is `F`; without one, time index `i` is step `i`.
/// The handle is behind a [`Mutex`], so reads from several threads take turns.
pub struct NetcdfSource<T> {
    path: String,
    variable: String,
    nx: usize,
    shape: Shape,
    /// The time index of step `k` at `k - 1`, and of the forecast step at `steps`.
    index: Vec<usize>,
    open: Mutex<Open>,
    precision: PhantomData<fn() -> T>,
}

impl<T> core::fmt::Debug for NetcdfSource<T> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("NetcdfSource")
            .field("path", &self.path)
            .field("variable", &self.variable)
            .field("shape", &self.shape)
            .field("time indices", &self.index)
            .finish_non_exhaustive()
    }
}

impl<T: Real> NetcdfSource<T> {
    /// Opens `path` and checks that its `variable` covers an `nx x ny` grid (dimensions `x`
    /// and `y`), at least two members, and the steps `1..=steps` (`K`) and `forecast` (`F`).
    ///
    /// # Errors
    ///
    /// [`Error::File`] for a file that cannot be opened, a missing variable, a variable that is
    /// not `float`/`double` or whose dimensions are not `(member, time, y, x)`, or an unreadable
    /// `time` coordinate; [`Error::Shape`] for an `x` or `y` dimension that is not `nx` or `ny`,
    /// or `forecast < steps`; [`Error::TooFewMembers`] for fewer than two members;
    /// [`Error::MissingStep`] for a step the file does not hold.
    pub fn open(
        path: impl AsRef<Path>,
        variable: &str,
        nx: usize,
        ny: usize,
        steps: usize,
        forecast: usize,
    ) -> Result<Self> {
        let path = path.as_ref();
        if forecast < steps {
            return Err(Error::Shape {
                what: "forecast step (at least the steps held)",
                expected: steps,
                got: forecast,
            });
        }
        let file = ::netcdf::open(path).map_err(|e| file_error(path, format!("cannot open as NetCDF: {e}")))?;
        let (members, times) = {
            let var = file.variable(variable).ok_or_else(|| {
                let names: Vec<String> = file.variables().map(|v| v.name()).collect();
                file_error(path, format!("no variable '{variable}' (the file has: {})", names.join(", ")))
            })?;
            if !matches!(var.vartype(), ::netcdf::types::NcVariableType::Float(_)) {
                return Err(file_error(
                    path,
                    format!("variable '{variable}' is of type {:?}, expected float or double", var.vartype()),
                ));
            }
            let dims: Vec<String> = var.dimensions().iter().map(|d| d.name()).collect();
            if dims != DIMENSIONS {
                return Err(file_error(
                    path,
                    format!(
                        "variable '{variable}' has dimensions ({}), expected (member, time, y, x)",
                        dims.join(", ")
                    ),
                ));
            }
            let lens: Vec<usize> = var.dimensions().iter().map(|d| d.len()).collect();
            let len = |i: usize| lens.get(i).copied().unwrap_or(0);
            if len(3) != nx {
                return Err(Error::Shape { what: "NetCDF dimension x vs grid nx", expected: nx, got: len(3) });
            }
            if len(2) != ny {
                return Err(Error::Shape { what: "NetCDF dimension y vs grid ny", expected: ny, got: len(2) });
            }
            if len(0) < 2 {
                return Err(Error::TooFewMembers { got: len(0) });
            }
            (len(0), len(1))
        };
        let labels: Vec<Option<usize>> = match file.variable("time") {
            None => (0..times).map(Some).collect(),
            Some(time) => {
                let dims: Vec<String> = time.dimensions().iter().map(|d| d.name()).collect();
                if dims != ["time"] {
                    return Err(file_error(path, format!("the time coordinate has dimensions ({})", dims.join(", "))));
                }
                let values: Vec<f64> = time
                    .get_values::<f64, _>(..)
                    .map_err(|e| file_error(path, format!("cannot read the time coordinate: {e}")))?;
                // Step numbers are whole and non-negative; anything else labels no step.
                values
                    .iter()
                    .map(|v| {
                        (v.is_finite() && *v >= 0.0 && v.fract() == 0.0 && *v <= u32::MAX as f64).then_some(*v as usize)
                    })
                    .collect()
            }
        };
        let available = labels.iter().flatten().copied().max().unwrap_or(0);
        let mut index = Vec::with_capacity(steps + 1);
        for k in 1..=steps {
            let i = labels.iter().position(|l| *l == Some(k)).ok_or(Error::MissingStep { step: k, available })?;
            index.push(i);
        }
        let last = labels
            .iter()
            .rposition(|l| *l == Some(forecast))
            .ok_or(Error::MissingStep { step: forecast, available })?;
        index.push(last);
        let cells =
            nx.checked_mul(ny).ok_or(Error::Shape { what: "grid cells nx * ny", expected: usize::MAX, got: nx })?;
        Ok(Self {
            path: path.display().to_string(),
            variable: variable.to_owned(),
            nx,
            shape: Shape { cells, members, steps, forecast },
            index,
            open: Mutex::new(Open { file, buffer: Vec::new() }),
            precision: PhantomData,
        })
    }

    /// The file's path.
    pub fn path(&self) -> &str {
        &self.path
    }

    /// Reads rows `cells` of the members at time index `time` (step `step`, for errors) and
    /// writes the anomaly rows into `out`.
    fn read_at(&self, time: usize, step: usize, cells: Range<usize>, out: &mut [T]) -> Result<()> {
        let Shape { cells: n, members: m, .. } = self.shape;
        if cells.start > cells.end || cells.end > n {
            return Err(Error::Shape { what: "cell range end", expected: n, got: cells.end });
        }
        let wanted = cells.len() * m;
        if out.len() != wanted {
            return Err(Error::Shape { what: "factor read buffer", expected: wanted, got: out.len() });
        }
        if cells.is_empty() {
            return Ok(());
        }
        let nx = self.nx;
        let (first, rows) = (cells.start / nx, (cells.end - 1) / nx + 1 - cells.start / nx);
        let per_member = rows * nx;
        let mut open = self.open.lock().map_err(|_| Error::File {
            path: self.path.clone(),
            message: "the file's lock was poisoned by a thread that panicked while reading".to_owned(),
        })?;
        let Open { file, buffer } = &mut *open;
        let var = file.variable(&self.variable).ok_or_else(|| Error::File {
            path: self.path.clone(),
            message: format!("variable '{}' disappeared", self.variable),
        })?;
        buffer.resize(m * per_member, 0.0);
        var.get_values_into::<f64, _>(buffer.as_mut_slice(), ([0, time, first, 0], [m, 1, rows, nx])).map_err(|e| {
            Error::File {
                path: self.path.clone(),
                message: format!("reading variable '{}' at time index {time}: {e}", self.variable),
            }
        })?;
        let offset = first * nx;
        let spread = 1.0 / ((m - 1) as f64).sqrt();
        for (j, row) in cells.clone().zip(out.chunks_exact_mut(m)) {
            let at = |c: usize| buffer.get(c * per_member + j - offset).copied().unwrap_or(f64::NAN);
            let mut sum = 0.0;
            for c in 0..m {
                let x = at(c);
                if !x.is_finite() {
                    return Err(Error::NonFinite { step, cell: j, member: c });
                }
                sum += x;
            }
            let mean = sum / m as f64;
            for (c, o) in row.iter_mut().enumerate() {
                *o = T::of_f64((at(c) - mean) * spread);
            }
        }
        Ok(())
    }
}

impl<T: Real> Source<T> for NetcdfSource<T> {
    fn shape(&self) -> Shape {
        self.shape
    }

    fn read(&self, k: usize, cells: Range<usize>, out: &mut [T]) -> Result<()> {
        let missing = Error::MissingStep { step: k, available: self.shape.steps };
        let time = *k.checked_sub(1).and_then(|i| self.index.get(..self.shape.steps)?.get(i)).ok_or(missing)?;
        self.read_at(time, k, cells, out)
    }

    fn forecast(&self, cells: Range<usize>, out: &mut [T]) -> Result<()> {
        let missing = Error::MissingStep { step: self.shape.forecast, available: self.shape.steps };
        let time = *self.index.get(self.shape.steps).ok_or(missing)?;
        self.read_at(time, self.shape.forecast, cells, out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::advection::{Current, Model, free_forecast};
    use crate::prior::gaussian_prior;

    const NX: usize = 5;
    const NY: usize = 4;
    const M: usize = 6;

    fn axes() -> Axes {
        Axes { nx: NX, ny: NY, origin: [0.5, -1.0], spacing: [1.0, 0.5] }
    }

    fn ensemble<T: Real>() -> (Vec<T>, Factor<T>) {
        let z0 = gaussian_prior::<T>(NX, NY, [1.0, 0.5], M, 2.0, 1.5, 3).expect("valid");
        let model = Model::new(NX, NY, [1.0, 0.5], Current::Uniform([0.4, 0.1]), 0.05).expect("valid");
        let factor = free_forecast(&model, &z0, M, 3, 5, 1.02).expect("valid");
        (z0, factor)
    }

    /// A raw file with the field over (member, time, y, x) = `dims`, values `f(c, t, j)`.
    fn raw(path: &Path, dims: [usize; 4], names: [&str; 4], f: impl Fn(usize, usize, usize) -> f64) {
        let mut file = ::netcdf::create(path).expect("create");
        for (name, len) in names.iter().zip(dims) {
            file.add_dimension(name, len).expect("dimension");
        }
        let mut var = file.add_variable::<f64>("field", &names).expect("variable");
        let [m, t, ny, nx] = dims;
        let values: Vec<f64> =
            (0..m * t * ny * nx).map(|i| f(i / (t * ny * nx), i / (ny * nx) % t, i % (ny * nx))).collect();
        var.put_values(&values, ..).expect("values");
        file.close().expect("close");
    }

    fn check_round_trip<T: Real>(tolerance: f64) {
        let dir = tempfile::tempdir().expect("temp dir");
        let path = dir.path().join("ensemble.nc");
        let (z0, factor) = ensemble::<T>();
        write_ensemble(&path, &axes(), &z0, &factor, DEFAULT_VARIABLE).expect("written");

        let source = NetcdfSource::<T>::open(&path, DEFAULT_VARIABLE, NX, NY, 3, 5).expect("opened");
        assert_eq!(source.shape(), factor.shape());
        let scale = factor.forecast_rows().iter().map(|v| v.as_f64().abs()).fold(0.0, f64::max);
        let compare = |got: &[T], want: &[T], what: &str| {
            for (i, (g, w)) in got.iter().zip(want).enumerate() {
                assert!((g.as_f64() - w.as_f64()).abs() <= tolerance * scale, "{what} entry {i}: {g} vs {w}");
            }
        };
        for range in [0..NX * NY, 3..17, 7..8, 10..15, 4..4] {
            let mut got = vec![T::ZERO; range.len() * M];
            let mut want = got.clone();
            for k in 1..=3 {
                source.read(k, range.clone(), &mut got).expect("read");
                factor.read(k, range.clone(), &mut want).expect("read");
                compare(&got, &want, &format!("step {k} cells {range:?}"));
            }
            source.forecast(range.clone(), &mut got).expect("read");
            factor.forecast(range.clone(), &mut want).expect("read");
            compare(&got, &want, &format!("forecast cells {range:?}"));
        }
        let mut out = vec![T::ZERO; 2 * M];
        assert_eq!(source.read(4, 0..2, &mut out), Err(Error::MissingStep { step: 4, available: 3 }));
        assert_eq!(source.read(0, 0..2, &mut out), Err(Error::MissingStep { step: 0, available: 3 }));
        assert!(matches!(source.read(1, 0..3, &mut out), Err(Error::Shape { .. })));
        assert!(matches!(source.read(1, 19..21, &mut out), Err(Error::Shape { .. })));

        // The layout a reader sees: dimensions, the step of each time index, coordinates.
        let file = ::netcdf::open(&path).expect("open");
        for (name, len) in DIMENSIONS.iter().zip([M, 5, NY, NX]) {
            assert_eq!(file.dimension_len(name), Some(len), "dimension {name}");
        }
        let time: Vec<i64> = file.variable("time").expect("time").get_values(..).expect("values");
        assert_eq!(time, [0, 1, 2, 3, 5]);
        let y: Vec<f64> = file.variable("y").expect("y").get_values(..).expect("values");
        assert_eq!(y, [-1.0, -0.5, 0.0, 0.5]);
        // Time index 0 is the prior, members = sqrt(N - 1) Z0.
        let x0: Vec<f64> =
            file.variable("field").expect("field").get_values(([0, 0, 0, 0], [M, 1, NY, NX])).expect("values");
        let c = 4;
        let j = 13;
        let expected = (M as f64 - 1.0).sqrt() * z0[j * M + c].as_f64();
        assert!((x0[c * NX * NY + j] - expected).abs() <= tolerance * scale * 3.0);
    }

    #[test]
    fn round_trip_f64() {
        check_round_trip::<f64>(1e-13);
    }

    #[test]
    fn round_trip_f32() {
        check_round_trip::<f32>(1e-6);
    }

    #[test]
    fn a_file_without_a_time_coordinate_counts_time_indices_as_steps() {
        let dir = tempfile::tempdir().expect("temp dir");
        let path = dir.path().join("plain.nc");
        raw(&path, [3, 4, NY, NX], DIMENSIONS, |c, t, j| (c * 100 + t * 10) as f64 + j as f64 * 0.5);
        let source = NetcdfSource::<f64>::open(&path, "field", NX, NY, 2, 3).expect("opened");
        let mut out = vec![0.0; 3];
        source.forecast(9..10, &mut out).expect("read");
        // Members 9.5 + 300 + (0, 100, 200): anomalies (-100, 0, 100) / sqrt(2).
        let s = 100.0 / 2.0_f64.sqrt();
        for (g, w) in out.iter().zip([-s, 0.0, s]) {
            assert!((g - w).abs() <= 1e-12, "{g} vs {w}");
        }
        assert_eq!(
            NetcdfSource::<f64>::open(&path, "field", NX, NY, 2, 4).map(|s| s.shape()),
            Err(Error::MissingStep { step: 4, available: 3 })
        );
    }

    #[test]
    fn each_problem_with_a_file_is_its_own_error() {
        let dir = tempfile::tempdir().expect("temp dir");
        let path = dir.path().join("ensemble.nc");
        let (z0, factor) = ensemble::<f64>();
        write_ensemble(&path, &axes(), &z0, &factor, DEFAULT_VARIABLE).expect("written");

        let missing = dir.path().join("absent.nc");
        match NetcdfSource::<f64>::open(&missing, "field", NX, NY, 3, 5) {
            Err(Error::File { path, message }) => {
                assert!(path.ends_with("absent.nc"), "{path}");
                assert!(message.contains("cannot open"), "{message}");
            }
            other => panic!("expected a file error, got {other:?}"),
        }
        match NetcdfSource::<f64>::open(&path, "temperature", NX, NY, 3, 5) {
            Err(Error::File { message, .. }) => {
                assert!(message.contains("no variable 'temperature'") && message.contains("field"), "{message}")
            }
            other => panic!("expected a file error, got {other:?}"),
        }
        assert_eq!(
            NetcdfSource::<f64>::open(&path, "field", NX + 1, NY, 3, 5).map(|s| s.shape()),
            Err(Error::Shape { what: "NetCDF dimension x vs grid nx", expected: NX + 1, got: NX })
        );
        assert_eq!(
            NetcdfSource::<f64>::open(&path, "field", NX, NY - 1, 3, 5).map(|s| s.shape()),
            Err(Error::Shape { what: "NetCDF dimension y vs grid ny", expected: NY - 1, got: NY })
        );
        assert_eq!(
            NetcdfSource::<f64>::open(&path, "field", NX, NY, 3, 4).map(|s| s.shape()),
            Err(Error::MissingStep { step: 4, available: 5 })
        );
        match NetcdfSource::<f64>::open(&path, "time", NX, NY, 3, 5) {
            Err(Error::File { message, .. }) => assert!(message.contains("'time'"), "{message}"),
            other => panic!("expected a file error, got {other:?}"),
        }

        let one = dir.path().join("one.nc");
        raw(&one, [1, 6, NY, NX], DIMENSIONS, |_, _, _| 1.0);
        assert_eq!(
            NetcdfSource::<f64>::open(&one, "field", NX, NY, 3, 5).map(|s| s.shape()),
            Err(Error::TooFewMembers { got: 1 })
        );

        let swapped = dir.path().join("swapped.nc");
        raw(&swapped, [NX, 6, NY, 3], ["x", "time", "y", "member"], |_, _, _| 1.0);
        match NetcdfSource::<f64>::open(&swapped, "field", NX, NY, 3, 5) {
            Err(Error::File { message, .. }) => {
                assert!(message.contains("(x, time, y, member)") && message.contains("'field'"), "{message}")
            }
            other => panic!("expected a file error, got {other:?}"),
        }

        // A NaN in member 2 of cell 7 at time index (= step) 2.
        let holed = dir.path().join("holed.nc");
        raw(&holed, [4, 6, NY, NX], DIMENSIONS, |c, t, j| if (c, t, j) == (2, 2, 7) { f64::NAN } else { c as f64 });
        let source = NetcdfSource::<f64>::open(&holed, "field", NX, NY, 3, 5).expect("opened");
        let mut out = vec![0.0; NX * NY * 4];
        assert_eq!(source.read(2, 0..NX * NY, &mut out), Err(Error::NonFinite { step: 2, cell: 7, member: 2 }));
        // Other steps, and rows of step 2 that do not hold cell 7, read fine.
        source.read(1, 0..NX * NY, &mut out).expect("step 1 is finite");
        source.read(2, 10..20, &mut out[..40]).expect("rows 2 and 3 are finite");
        source.forecast(0..NX * NY, &mut out).expect("the forecast is finite");

        // The writer refuses a grid that does not match the factor and a name a coordinate has.
        let other = dir.path().join("other.nc");
        let bad_axes = Axes { nx: NX + 1, ..axes() };
        assert!(matches!(write_ensemble(&other, &bad_axes, &z0, &factor, "field"), Err(Error::Shape { .. })));
        assert!(matches!(write_ensemble(&other, &axes(), &z0[1..], &factor, "field"), Err(Error::Shape { .. })));
        assert!(matches!(write_ensemble(&other, &axes(), &z0, &factor, "x"), Err(Error::File { .. })));
        let single = Factor::new(1, 1, 1, vec![0.5_f64], vec![0.5]).expect("a 1 x 1 square factor");
        let tiny = Axes { nx: 1, ny: 1, ..axes() };
        assert_eq!(write_ensemble(&other, &tiny, &[0.5], &single, "field"), Err(Error::TooFewMembers { got: 1 }));
    }

    #[test]
    fn reads_from_threads_agree() {
        let dir = tempfile::tempdir().expect("temp dir");
        let path = dir.path().join("ensemble.nc");
        let (z0, factor) = ensemble::<f64>();
        write_ensemble(&path, &axes(), &z0, &factor, DEFAULT_VARIABLE).expect("written");
        let source = NetcdfSource::<f64>::open(&path, DEFAULT_VARIABLE, NX, NY, 3, 5).expect("opened");
        let bands = [0..7, 7..13, 13..20];
        std::thread::scope(|scope| {
            for band in bands {
                let (source, factor) = (&source, &factor);
                scope.spawn(move || {
                    let mut got = vec![0.0; band.len() * M];
                    let mut want = got.clone();
                    for k in 1..=3 {
                        source.read(k, band.clone(), &mut got).expect("read");
                        factor.read(k, band.clone(), &mut want).expect("read");
                        for (g, w) in got.iter().zip(&want) {
                            assert!((g - w).abs() <= 1e-12);
                        }
                    }
                });
            }
        });
    }
}

//! The one error type of dao-core.
//!
//! Every fallible function in the core returns [`Result<T>`](Result). Variants are small and
//! `Copy`, carry the numbers that explain the failure, and name the offending input with a
//! [`Location`] such as `vehicles[1].sensor.beta` or `field.p0[17]`. Not converging is never an
//! error: the planner reports it as a status.

use core::fmt;

/// Where in the problem description a bad value sits.
///
/// Displayed as `vehicles[<vehicle>].<name>[<index>]`, with the parts that are absent left out,
/// for example `grid.spacing[0]`, `vehicles[1].sensor.beta` or `field.p0[17]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Location {
    /// Index of the vehicle the value belongs to, if any.
    pub vehicle: Option<usize>,
    /// Dotted path of the field, for example `"sensor.beta"`.
    pub name: &'static str,
    /// Index inside an array-valued field, if any.
    pub index: Option<usize>,
}

impl Location {
    /// A field that belongs to no vehicle.
    pub const fn field(name: &'static str) -> Self {
        Self { vehicle: None, name, index: None }
    }

    /// A field of vehicle `vehicle`.
    pub const fn vehicle(vehicle: usize, name: &'static str) -> Self {
        Self { vehicle: Some(vehicle), name, index: None }
    }

    /// The same field, at element `index` of an array.
    pub const fn at(self, index: usize) -> Self {
        Self { index: Some(index), ..self }
    }
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(v) = self.vehicle {
            write!(f, "vehicles[{v}].")?;
        }
        f.write_str(self.name)?;
        if let Some(i) = self.index {
            write!(f, "[{i}]")?;
        }
        Ok(())
    }
}

/// Everything that can go wrong in dao-core.
#[non_exhaustive]
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Error {
    /// An input number is NaN or infinite.
    NonFinite {
        /// Which input.
        at: Location,
        /// The value found.
        value: f64,
    },
    /// An input that must be strictly positive (a variance, width, spacing, weight) is not.
    NotPositive {
        /// Which input.
        at: Location,
        /// The value found.
        value: f64,
    },
    /// An input that must be zero or positive (process noise, target weight) is negative.
    Negative {
        /// Which input.
        at: Location,
        /// The value found.
        value: f64,
    },
    /// A run-time size is larger than the capacity compiled into the storage.
    Capacity {
        /// What overflowed, for example `"vehicles"` or `"steps"`.
        what: &'static str,
        /// The size asked for.
        got: usize,
        /// The compiled capacity.
        max: usize,
    },
    /// Two sizes that must agree do not.
    SizeMismatch {
        /// Which input has the wrong size.
        at: Location,
        /// The size the rest of the problem implies.
        expected: usize,
        /// The size found.
        got: usize,
    },
    /// A setting is outside its allowed range or inconsistent with another one.
    Invalid {
        /// Which input.
        at: Location,
        /// What the rule is, for example `"forecast must be >= steps"`.
        rule: &'static str,
    },
    /// Scenario bytes that are not a well-formed scenario.
    Decode {
        /// What is wrong with them.
        reason: &'static str,
    },
    /// A scenario of a wire format version this build does not read.
    Version {
        /// The version found in the bytes.
        got: u16,
        /// The version this build reads.
        supported: u16,
    },
    /// A computed quantity overflowed or became NaN.
    NonFiniteResult {
        /// The stage that produced it, for example `"trace term"` or `"vehicle state"`.
        stage: &'static str,
    },
    /// A measurement (or measurement source) given to the field filter is unusable; the filter
    /// assimilated nothing (see [`crate::filter`]).
    Measurement {
        /// Position of the measurement in the list given to the filter.
        index: usize,
        /// What is wrong with it.
        fault: MeasurementFault,
    },
    /// A finite input that the precision it is used in cannot hold: it overflows to infinity, or
    /// (for an input that must be strictly positive) rounds to zero, when converted from `f64`.
    Precision {
        /// Which input.
        at: Location,
        /// The value given (in `f64`).
        value: f64,
        /// The precision it is used in, `"f32"` or `"f64"`.
        precision: &'static str,
    },
    /// A finite input outside the range the arithmetic can carry it through in its precision (a
    /// coordinate whose squared distances would overflow, a sensor so precise that its
    /// information overflows, a time step whose effort would).
    Range {
        /// Which input.
        at: Location,
        /// The value given (in `f64`).
        value: f64,
        /// The smallest allowed value (`-inf` for none).
        min: f64,
        /// The largest allowed value (`inf` for none).
        max: f64,
        /// Why the range is what it is, for the message.
        reason: &'static str,
    },
    /// A control is beyond its vehicle's actuator limit (`|u_c| <= control_limits[c]`).
    Limit {
        /// The vehicle and step of the control (`vehicles[i].controls[k]`).
        at: Location,
        /// The control component `c`.
        component: usize,
        /// The control's value.
        value: f64,
        /// The limit on its magnitude.
        limit: f64,
    },
    /// An index is outside the range of what it indexes: a vehicle or step outside a plan's
    /// shape, a cell past the end of a grid or a per-cell array.
    OutOfRange {
        /// What was indexed, for example `"controls.step"` or `"field.p0"`.
        what: &'static str,
        /// The index given.
        index: usize,
        /// The length of the range, `0..len`.
        len: usize,
    },
    /// The caller's budget ran out part-way through an evaluation, which stopped between two
    /// bands of cells (see [`crate::workspace::Workspace::gradient_within`]). The optimiser turns
    /// it into [`crate::optimize::Status::Budget`] and keeps its best point; it is an error only
    /// to a caller that evaluates directly.
    Interrupted {
        /// The first band that was not swept (bands of [`crate::sweep::BAND_CELLS`] cells).
        band: usize,
        /// The bands of the whole evaluation.
        bands: usize,
    },
}

/// What is wrong with one measurement given to the field filter ([`Error::Measurement`]).
#[non_exhaustive]
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MeasurementFault {
    /// The value measured at a cell is NaN or infinite.
    Value {
        /// The cell.
        cell: usize,
        /// The value found.
        value: f64,
    },
    /// The number of values is not the number of cells.
    Length {
        /// Cells of the grid.
        expected: usize,
        /// Values given.
        got: usize,
    },
    /// The measurement names a fixed sensor the problem does not have.
    UnknownFixedSensor {
        /// The index given.
        sensor: usize,
        /// How many fixed sensors the problem has.
        count: usize,
    },
    /// A coordinate of the sensor's position is NaN or infinite.
    Position {
        /// 0 for x, 1 for y.
        axis: usize,
        /// The value found.
        value: f64,
    },
    /// A parameter of the carried sensor's noise model is not finite and positive.
    Sensor {
        /// The parameter, for example `"sensor.beta"`.
        parameter: &'static str,
        /// The value found.
        value: f64,
    },
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Error::NonFinite { at, value } => write!(f, "{at}: must be finite, got {}", Short(value)),
            Error::NotPositive { at, value } => write!(f, "{at}: must be > 0, got {}", Short(value)),
            Error::Negative { at, value } => write!(f, "{at}: must be >= 0, got {}", Short(value)),
            Error::Range { at, value, min, max, reason } => {
                let v = Short(value);
                if max == f64::INFINITY {
                    write!(f, "{at}: {v} is below {} ({reason})", Short(min))
                } else if min == f64::NEG_INFINITY {
                    write!(f, "{at}: {v} is above {} ({reason})", Short(max))
                } else {
                    write!(f, "{at}: {v} is outside {}..={} ({reason})", Short(min), Short(max))
                }
            }
            Error::Capacity { what, got, max } => {
                write!(f, "{what}: {got} exceeds the compiled capacity of {max}")
            }
            Error::SizeMismatch { at, expected, got } => {
                write!(f, "{at}: expected length {expected}, got {got}")
            }
            Error::Invalid { at, rule } => write!(f, "{at}: {rule}"),
            Error::Decode { reason } => write!(f, "scenario bytes: {reason}"),
            Error::Version { got, supported } => {
                write!(
                    f,
                    "scenario format version {got} is not supported (this build reads version {supported}; \
                     bytes that are not a dao scenario at all also end here)"
                )
            }
            Error::NonFiniteResult { stage } => {
                write!(f, "numerical failure: the {stage} is not finite")
            }
            Error::Precision { at, value, precision } => {
                write!(f, "{at}: {} rounds to zero or overflows in {precision}", Short(value))
            }
            Error::Limit { at, component, value, limit } => {
                write!(f, "{at}[{component}]: {} is beyond the control limit {}", Short(value), Short(limit))
            }
            Error::OutOfRange { what, index, len } => write!(f, "{what}: index {index} is outside 0..{len}"),
            Error::Interrupted { band, bands } => {
                write!(f, "evaluation interrupted by the budget before band {band} of {bands}")
            }
            Error::Measurement { index, fault } => match fault {
                MeasurementFault::Value { cell, value } => {
                    write!(f, "measurements[{index}][{cell}]: must be finite, got {value}")
                }
                MeasurementFault::Length { expected, got } => {
                    write!(f, "measurements[{index}]: expected {expected} values (one per cell), got {got}")
                }
                MeasurementFault::UnknownFixedSensor { sensor, count } => {
                    write!(f, "measurements[{index}]: fixed sensor {sensor} does not exist (the problem has {count})")
                }
                MeasurementFault::Position { axis, value } => {
                    write!(f, "measurements[{index}].position[{axis}]: must be finite, got {value}")
                }
                MeasurementFault::Sensor { parameter, value } => {
                    write!(f, "measurements[{index}].{parameter}: must be finite and > 0, got {value}")
                }
            },
        }
    }
}

impl core::error::Error for Error {}

impl Error {
    /// The same error, with its location attributed to vehicle `vehicle` (for errors raised by
    /// a model constructor that does not know which vehicle it builds).
    pub fn in_vehicle(self, vehicle: usize) -> Self {
        let tag = |at: Location| Location { vehicle: Some(vehicle), ..at };
        match self {
            Error::NonFinite { at, value } => Error::NonFinite { at: tag(at), value },
            Error::NotPositive { at, value } => Error::NotPositive { at: tag(at), value },
            Error::Negative { at, value } => Error::Negative { at: tag(at), value },
            Error::SizeMismatch { at, expected, got } => Error::SizeMismatch { at: tag(at), expected, got },
            Error::Invalid { at, rule } => Error::Invalid { at: tag(at), rule },
            Error::Precision { at, value, precision } => Error::Precision { at: tag(at), value, precision },
            Error::Range { at, value, min, max, reason } => Error::Range { at: tag(at), value, min, max, reason },
            other => other,
        }
    }
}

/// The result type of dao-core.
pub type Result<T> = core::result::Result<T, Error>;

/// Checks that `value` is finite.
pub(crate) fn finite<T: crate::Real>(at: Location, value: T) -> Result<T> {
    if value.is_finite() { Ok(value) } else { Err(Error::NonFinite { at, value: value.as_f64() }) }
}

/// Checks that `value` is finite and strictly positive.
pub(crate) fn positive<T: crate::Real>(at: Location, value: T) -> Result<T> {
    finite(at, value)?;
    if value > T::ZERO { Ok(value) } else { Err(Error::NotPositive { at, value: value.as_f64() }) }
}

/// Checks that `value` is finite and not negative.
pub(crate) fn non_negative<T: crate::Real>(at: Location, value: T) -> Result<T> {
    finite(at, value)?;
    if value >= T::ZERO { Ok(value) } else { Err(Error::Negative { at, value: value.as_f64() }) }
}

/// Converts the finite `f64` input `value` at `at` to the precision `T` it is used in.
///
/// # Errors
///
/// [`Error::NonFinite`] if `value` is NaN or infinite; [`Error::Precision`] if it is finite but
/// overflows to infinity in `T`.
pub fn finite_in<T: crate::Real>(at: Location, value: f64) -> Result<T> {
    finite(at, value)?;
    let t = T::of_f64(value);
    if t.is_finite() { Ok(t) } else { Err(Error::Precision { at, value, precision: precision::<T>() }) }
}

/// Converts the finite, strictly positive `f64` input `value` at `at` (an actuator limit, a
/// time step, a noise parameter) to the precision `T` it is used in, where it must still be
/// finite and positive: a limit that rounds to zero in `f32` would freeze the vehicle.
///
/// # Errors
///
/// [`Error::NonFinite`] or [`Error::NotPositive`] on the `f64` value; [`Error::Precision`] if it
/// rounds to zero or overflows in `T`.
pub fn positive_in<T: crate::Real>(at: Location, value: f64) -> Result<T> {
    positive(at, value)?;
    let t = finite_in::<T>(at, value)?;
    if t > T::ZERO { Ok(t) } else { Err(Error::Precision { at, value, precision: precision::<T>() }) }
}

/// Converts the finite, non-negative `f64` input `value` at `at` to the precision `T` it is used
/// in, where it must still be finite (a positive value may round to zero, which the rule allows).
///
/// # Errors
///
/// [`Error::NonFinite`] or [`Error::Negative`] on the `f64` value; [`Error::Precision`] if it
/// overflows in `T`.
pub fn non_negative_in<T: crate::Real>(at: Location, value: f64) -> Result<T> {
    non_negative(at, value)?;
    finite_in::<T>(at, value)
}

/// A number as errors print it: plainly between `1e-3` and `1e6` (`0.35`, `28284.27`), in
/// exponent form outside (`1e300`, `5e-324`), never as hundreds of digits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Short(pub f64);

impl fmt::Display for Short {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let v = self.0;
        let a = libm::fabs(v);
        let mut buf = heapless::String::<64>::new();
        if !v.is_finite() || v == 0.0 || (a < 1e15 && libm::trunc(v) == v) {
            // Infinities, zero and whole numbers (counts, cells) as they are.
            return write!(f, "{v}");
        }
        if (1e-3..1e6).contains(&a) {
            // Seven significant digits, trailing zeros dropped.
            let decimals = (6.0 - libm::floor(libm::log10(a))).clamp(0.0, 9.0) as usize;
            fmt::write(&mut buf, format_args!("{v:.decimals$}"))?;
            let text = if buf.contains('.') { buf.trim_end_matches('0').trim_end_matches('.') } else { buf.as_str() };
            return f.write_str(text);
        }
        // The shortest exponent form when it is short (`1e300`, `5e-324`), else seven digits.
        fmt::write(&mut buf, format_args!("{v:e}"))?;
        if buf.len() <= 12 {
            return f.write_str(&buf);
        }
        buf.clear();
        fmt::write(&mut buf, format_args!("{v:.6e}"))?;
        match buf.split_once('e') {
            Some((m, e)) => {
                let m = if m.contains('.') { m.trim_end_matches('0').trim_end_matches('.') } else { m };
                write!(f, "{m}e{e}")
            }
            None => f.write_str(&buf),
        }
    }
}

/// The largest magnitude of a coordinate, a state component or a control in precision `T`:
/// `2^(E/2 - 20)` for `T`'s largest binary exponent `E` (`6.4e147` in `f64`, `8.8e12` in
/// `f32`), so that squared distances, and their sums over cells, steps and vehicles, stay
/// finite.
pub fn length_limit<T: crate::Real>() -> f64 {
    libm::pow(2.0, f64::from(T::MAX_EXPONENT / 2 - 20))
}

/// The smallest sensor noise variance (at the sensor) in precision `T`, the reciprocal of
/// [`length_limit`] (`1.6e-148` in `f64`, `1.1e-13` in `f32`): its information and the
/// information's slope stay finite.
pub fn noise_floor<T: crate::Real>() -> f64 {
    1.0 / length_limit::<T>()
}

/// Converts the coordinate-like input `value` (a position, a length, a state component, a
/// control) to `T`, within [`length_limit`].
///
/// # Errors
///
/// As [`finite_in`]; [`Error::Range`] beyond the limit.
pub fn length_in<T: crate::Real>(at: Location, value: f64) -> Result<T> {
    finite(at, value)?;
    let max = length_limit::<T>();
    if value.abs() > max {
        return Err(Error::Range { at, value, min: -max, max, reason: length_reason::<T>() });
    }
    finite_in::<T>(at, value)
}

/// Why [`length_limit`] is the limit, in errors.
pub(crate) fn length_reason<T: crate::Real>() -> &'static str {
    if precision::<T>() == "f32" {
        "the largest coordinate whose squared distances stay finite in f32"
    } else {
        "the largest coordinate whose squared distances stay finite in f64"
    }
}

/// `"f32"` or `"f64"`: the name of the precision `T` in errors.
fn precision<T: crate::Real>() -> &'static str {
    if T::of_f64(1.0 + 1e-10) == T::ONE { "f32" } else { "f64" }
}

/// Checks that `index` lies in `0..len`.
pub(crate) fn in_range(what: &'static str, index: usize, len: usize) -> Result<usize> {
    if index < len { Ok(index) } else { Err(Error::OutOfRange { what, index, len }) }
}

/// Checks that a run-time size `got` fits a capacity `max`: [`Error::Capacity`] naming `what`
/// otherwise.
pub fn fits(what: &'static str, got: usize, max: usize) -> Result<()> {
    if got <= max { Ok(()) } else { Err(Error::Capacity { what, got, max }) }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shown(v: f64) -> heapless::String<64> {
        let mut out = heapless::String::new();
        fmt::write(&mut out, format_args!("{}", Short(v))).unwrap();
        out
    }

    /// Numbers in errors are short: plain in the everyday range, exponent form outside it.
    #[test]
    fn numbers_in_errors_are_short() {
        for (v, text) in [
            (0.35, "0.35"),
            (28284.271247461897, "28284.27"),
            (1e300, "1e300"),
            (5e-324, "5e-324"),
            (-1e308, "-1e308"),
            (2.8284271247461903e300, "2.828427e300"),
            (1e-3, "0.001"),
            (0.0, "0"),
            (f64::NEG_INFINITY, "-inf"),
            (1e6, "1000000"),
            (1048576.0, "1048576"),
            (1e15, "1e15"),
            (999999.5, "999999.5"),
        ] {
            assert_eq!(shown(v).as_str(), text, "{v:e}");
        }
    }

    /// The coordinate limit is a power of two per precision, and refuses past it.
    #[test]
    fn coordinates_are_bounded_by_the_precision() {
        assert_eq!(length_limit::<f64>(), libm::pow(2.0, 491.0));
        assert_eq!(length_limit::<f32>(), libm::pow(2.0, 43.0));
        let at = Location::vehicle(0, "initial").at(0);
        assert_eq!(length_in::<f64>(at, 1e100), Ok(1e100));
        let Err(Error::Range { max, .. }) = length_in::<f64>(at, 1e308) else { panic!("refused") };
        assert_eq!(max, length_limit::<f64>());
        assert!(length_in::<f32>(at, 1e13).is_err());
        assert_eq!(length_in::<f32>(at, -1e12), Ok(-1e12));
    }

    /// A value that rounds to zero or overflows in `f32` is an error there and fine in `f64`.
    #[test]
    fn limits_are_checked_in_the_precision_they_are_used_in() {
        let at = Location::vehicle(1, "control_limits").at(0);
        assert_eq!(positive_in::<f32>(at, 0.5), Ok(0.5));
        assert_eq!(positive_in::<f32>(at, 1e-50), Err(Error::Precision { at, value: 1e-50, precision: "f32" }));
        assert_eq!(positive_in::<f64>(at, 1e-50), Ok(1e-50));
        assert_eq!(positive_in::<f32>(at, 1e39), Err(Error::Precision { at, value: 1e39, precision: "f32" }));
        assert_eq!(finite_in::<f32>(at, -1e39), Err(Error::Precision { at, value: -1e39, precision: "f32" }));
        assert_eq!(finite_in::<f64>(at, -1e39), Ok(-1e39));
        assert_eq!(positive_in::<f32>(at, -1.0), Err(Error::NotPositive { at, value: -1.0 }));
        assert!(matches!(positive_in::<f32>(at, f64::NAN), Err(Error::NonFinite { .. })));
        assert_eq!(non_negative_in::<f32>(at, 1e-50), Ok(0.0));
        assert_eq!(non_negative_in::<f32>(at, 1e39), Err(Error::Precision { at, value: 1e39, precision: "f32" }));
        assert_eq!(non_negative_in::<f32>(at, -1e-9), Err(Error::Negative { at, value: -1e-9 }));
    }
}

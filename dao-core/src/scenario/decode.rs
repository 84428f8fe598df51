//! From bytes to a [`Scenario`]: the format version, postcard without heap, and errors a
//! person can act on; [`load`] then builds what a planner needs.

use heapless::Vec;

use super::build::Assembly;
use super::{
    FORMAT_VERSION, FieldSpec, FixedSensorSpec, Floats, GridSpec, HorizonSpec, OptimizerSpec, Scenario, VehicleSpec,
    WIRE_VEHICLES,
};

use crate::Real;
use crate::controls::Controls;
use crate::error::{Error, Result};
use crate::problem::{MAX_FIXED, Problem};
use crate::vehicle::CONTROL_CAP;

/// A decoded and validated scenario, ready to plan.
#[derive(Debug, Clone)]
pub struct Loaded<'a, T: Real, const NV: usize, const NC: usize> {
    /// The problem (its explicit arrays borrow the scenario bytes).
    pub problem: Problem<'a, T, NV, NC>,
    /// Actuator limits per vehicle (`None`: unbounded), per control component.
    pub limits: Vec<Option<[T; CONTROL_CAP]>, NV>,
    /// The optimiser settings, validated.
    pub optimizer: OptimizerSpec,
}

/// Decodes `bytes` (postcard) into a scenario with room for `NV` vehicles, borrowing them, after
/// checking the leading format version. Does not validate the contents: [`load`] does.
pub fn decode<const NV: usize>(bytes: &[u8]) -> Result<Scenario<Floats<'_>, NV>> {
    let (version, _) = postcard::take_from_bytes::<u16>(bytes).map_err(decode_error)?;
    if version != FORMAT_VERSION {
        return Err(Error::Version { got: version, supported: FORMAT_VERSION });
    }
    let (scenario, rest) = postcard::take_from_bytes::<Scenario<Floats<'_>, NV>>(bytes).map_err(decode_error)?;
    if !rest.is_empty() {
        return Err(Error::Decode { reason: "trailing bytes after the scenario" });
    }
    Ok(scenario)
}

/// Decodes, validates and builds: the problem, the initial controls (into `controls`) and the
/// limits. Every number is checked; the first problem found is returned naming its field.
///
/// The bytes are streamed: the header (version, grid, field, horizon), then one vehicle at a
/// time, then the fixed sensors and the optimiser settings are each decoded and checked as they
/// come, so only one wire vehicle is ever on the stack (a whole [`Scenario`] is not), and each
/// vehicle goes straight into the problem's fleet. It accepts exactly the bytes [`decode`] does
/// and builds the same result as [`Scenario::build`] on them, with the same first error.
pub fn load<'a, T: Real, const NV: usize, const NC: usize, const NK: usize>(
    bytes: &'a [u8],
    controls: &mut Controls<T, NV, NK>,
) -> Result<Loaded<'a, T, NV, NC>> {
    let mut r = Reader(bytes);
    let version: u16 = r.take()?;
    if version != FORMAT_VERSION {
        return Err(Error::Version { got: version, supported: FORMAT_VERSION });
    }
    let grid: GridSpec = r.take()?;
    let field: FieldSpec<Floats<'a>> = r.take()?;
    let horizon: HorizonSpec = r.take()?;
    let vehicles: usize = r.take()?;
    if vehicles > WIRE_VEHICLES {
        return Err(Error::Decode { reason: "a value does not fit its field (too many entries, or a bad array)" });
    }
    let mut assembly = Assembly::<T, NV, NC>::start(&grid, &field, horizon, vehicles)?;
    assembly.begin_controls(controls)?;
    for _ in 0..vehicles {
        let spec: VehicleSpec<Floats<'a>> = r.take()?;
        assembly.vehicle(&spec, controls)?;
    }
    let fixed: Vec<FixedSensorSpec, MAX_FIXED> = r.take()?;
    let optimizer: OptimizerSpec = r.take()?;
    if !r.0.is_empty() {
        return Err(Error::Decode { reason: "trailing bytes after the scenario" });
    }
    assembly.finish(&field, &fixed, &optimizer)
}

/// The bytes not yet decoded.
struct Reader<'a>(&'a [u8]);

impl<'a> Reader<'a> {
    /// Decodes the next value (postcard) and moves past it.
    #[inline(never)]
    fn take<D: serde::Deserialize<'a>>(&mut self) -> Result<D> {
        let (value, rest) = postcard::take_from_bytes::<D>(self.0).map_err(decode_error)?;
        self.0 = rest;
        Ok(value)
    }
}

/// Maps postcard's decoding errors to a reason a person can act on.
fn decode_error(e: postcard::Error) -> Error {
    let reason = match e {
        postcard::Error::DeserializeUnexpectedEnd => "the bytes end early (truncated scenario)",
        postcard::Error::DeserializeBadVarint => "a length or integer is malformed",
        postcard::Error::DeserializeBadBool | postcard::Error::DeserializeBadOption => "a flag byte is neither 0 nor 1",
        postcard::Error::DeserializeBadEnum => "an unknown kind (enum variant)",
        postcard::Error::DeserializeBadUtf8 | postcard::Error::DeserializeBadChar => "malformed text",
        postcard::Error::SerdeDeCustom => "a value does not fit its field (too many entries, or a bad array)",
        _ => "malformed scenario bytes",
    };
    Error::Decode { reason }
}

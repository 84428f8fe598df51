//! From bytes to a [`Scenario`]: the format version, postcard without heap, and errors a
//! person can act on; [`load`] then builds what a planner needs.

use heapless::Vec;

use super::{FORMAT_VERSION, Floats, OptimizerSpec, Scenario};

use crate::Real;
use crate::controls::Controls;
use crate::error::{Error, Result};
use crate::problem::Problem;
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
pub fn load<'a, T: Real, const NV: usize, const NC: usize, const NK: usize>(
    bytes: &'a [u8],
    controls: &mut Controls<T, NV, NK>,
) -> Result<Loaded<'a, T, NV, NC>> {
    let scenario = decode::<NV>(bytes)?;
    scenario.build(controls)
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

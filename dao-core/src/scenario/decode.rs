//! From bytes to a [`Scenario`]: the format version, postcard without heap, and errors a
//! person can act on; [`load`] then builds what a planner needs.

use heapless::Vec;

use super::build::Builder;
use super::{
    CellSpec, FORMAT_VERSION, FixedSensorSpec, Floats, GridSpec, GrowthSpec, HorizonSpec, OptimizerSpec, Scenario,
    VehicleSpec,
};

use crate::Real;
use crate::controls::ControlsIn;
use crate::dynamics::CONTROL_CAP;
use crate::error::{Error, Result};
use crate::problem::{MAX_FIXED, ProblemIn};
use crate::storage::{Fleet, Layout, List};
use crate::vehicle::Vehicle;

/// A decoded and validated scenario, ready to plan, whose fleet is kept in the list `F`.
#[derive(Debug, Clone)]
pub struct LoadedIn<'a, T: Real, F: List<Vehicle<T>>> {
    /// The problem (its explicit arrays borrow the scenario bytes).
    pub problem: ProblemIn<'a, T, F>,
    /// Actuator limits per vehicle (`None`: unbounded), per control component.
    pub limits: F::Like<Option<[T; CONTROL_CAP]>>,
    /// The optimiser settings, validated.
    pub optimizer: OptimizerSpec,
}

/// A loaded scenario with room for at most `NV` vehicles.
pub type Loaded<'a, T, const NV: usize> = LoadedIn<'a, T, Vec<Vehicle<T>, NV>>;

impl<T: Real, F: List<Vehicle<T>>> LoadedIn<'_, T, F> {
    /// Nothing loaded yet: an empty problem, no limits, the default settings. A `const fn`, so a
    /// device can keep its loaded scenario in a `static` and [`load_into`] it in place.
    pub const fn empty() -> Self {
        Self {
            problem: ProblemIn::empty(),
            limits: <F::Like<Option<[T; CONTROL_CAP]>> as List<_>>::EMPTY,
            optimizer: OptimizerSpec::DEFAULT,
        }
    }

    /// Back to [`Self::empty`], in place.
    pub fn clear(&mut self) {
        self.problem.clear();
        self.limits.clear();
        self.optimizer = OptimizerSpec::DEFAULT;
    }
}

/// Bytes that begin (after ASCII white space) with `{` are JSON text, whose first byte would
/// otherwise read as format version 123: they get an error saying so.
fn refuse_json(bytes: &[u8]) -> Result<()> {
    if bytes.trim_ascii_start().starts_with(b"{") {
        return Err(Error::Decode {
            reason: "these look like JSON text (they begin with `{`), not a postcard scenario: convert the JSON \
                     first (`dao-host encode FILE.json -o FILE.dao`, or `dao.Scenario.from_json` in Python)",
        });
    }
    Ok(())
}

/// Decodes `bytes` (postcard) into a scenario with room for `NV` vehicles, borrowing them, after
/// checking the leading format version. Does not validate the contents: [`load`] does.
pub fn decode<const NV: usize>(bytes: &[u8]) -> Result<Scenario<Floats<'_>, NV>> {
    refuse_json(bytes)?;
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
/// limits. Every number is checked; the first problem found is returned naming its field. This is
/// [`load_into`] into a value it returns; a device that must keep its stack small keeps a
/// [`Loaded`] in a `static` and calls [`load_into`] itself.
///
/// The storage comes from `controls`' layout: in fixed storage, a scenario with more vehicles
/// than `NV` or more steps than `NK` is an [`Error::Capacity`]; growing storage makes room. The grid's size is not a capacity (nothing is stored per
/// cell); a device that wants a ceiling checks `problem.grid().within(max)`.
///
/// ```
/// use dao_core::controls::Controls;
/// use dao_core::{Error, scenario};
///
/// # fn main() -> dao_core::Result<()> {
/// let bytes = include_bytes!("../../../firmware/paper/paper.dao"); // `dao-host preset paper`
/// let mut initial = Controls::<f32, 2, 300>::empty();
/// let loaded = scenario::load(bytes, &mut initial)?;
/// assert_eq!(loaded.problem.grid().cells(), 101 * 101);
/// assert_eq!((initial.vehicles(), initial.steps()), (2, 300));
///
/// // Too few steps of capacity, and cut-off bytes: errors that say what is wrong.
/// let mut short = Controls::<f32, 2, 100>::empty();
/// let e = scenario::load(bytes, &mut short).unwrap_err();
/// assert_eq!(e, Error::Capacity { what: "steps", got: 300, max: 100 });
/// assert!(matches!(scenario::load(&bytes[..500], &mut initial), Err(Error::Decode { .. })));
/// # Ok(())
/// # }
/// ```
pub fn load<'a, T: Real, L: Layout>(
    bytes: &'a [u8],
    controls: &mut ControlsIn<T, L>,
) -> Result<LoadedIn<'a, T, Fleet<T, L>>> {
    let mut out = LoadedIn::empty();
    load_into(bytes, controls, &mut out)?;
    Ok(out)
}

/// [`load`] into storage the caller lends, `out`, which is overwritten in place (on error it is
/// left [`Loaded::empty`]).
///
/// The bytes are streamed: the version, the grid, each of the field's quantities and the horizon,
/// then one vehicle at a time, then one fixed sensor at a time and the optimiser settings, each
/// decoded and checked as it comes and written straight into `out`, so that neither a whole wire
/// `Scenario` nor a second copy of the problem is ever on the stack: only one wire vehicle at a
/// time. It accepts exactly the bytes [`decode`] does and builds the same result as
/// [`Scenario::build`] on them (when bytes are both malformed and invalid, the two may name
/// different first faults).
pub fn load_into<'a, T: Real, L: Layout>(
    bytes: &'a [u8],
    controls: &mut ControlsIn<T, L>,
    out: &mut LoadedIn<'a, T, Fleet<T, L>>,
) -> Result<()> {
    let loaded = stream(bytes, controls, out);
    if loaded.is_err() {
        out.clear();
    }
    loaded
}

fn stream<'a, T: Real, L: Layout>(
    bytes: &'a [u8],
    controls: &mut ControlsIn<T, L>,
    out: &mut LoadedIn<'a, T, Fleet<T, L>>,
) -> Result<()> {
    refuse_json(bytes)?;
    let mut r = Reader(bytes);
    let version: u16 = r.take()?;
    if version != FORMAT_VERSION {
        return Err(Error::Version { got: version, supported: FORMAT_VERSION });
    }
    let grid: GridSpec = r.take()?;
    let a: CellSpec<Floats<'a>> = r.take()?;
    let w: CellSpec<Floats<'a>> = r.take()?;
    let p0: CellSpec<Floats<'a>> = r.take()?;
    let t: CellSpec<Floats<'a>> = r.take()?;
    let growth: Option<GrowthSpec<Floats<'a>>> = r.take()?;
    let horizon: HorizonSpec = r.take()?;
    // Each vehicle takes bytes: a count past what is left is malformed, and bounds the work
    // before the fleet's storage is asked for room.
    let vehicles = r.len(r.0.len())?;
    let growth = growth.as_ref().map(GrowthSpec::growth).transpose()?;
    let mut b = Builder::start(out, &grid, [&a, &w, &p0, &t], horizon, vehicles)?;
    b.begin_controls(controls)?;
    for _ in 0..vehicles {
        let spec: VehicleSpec<Floats<'a>> = r.take()?;
        b.vehicle(&spec, controls)?;
    }
    let fixed = r.len(MAX_FIXED)?;
    b.fixed_count(fixed)?;
    for _ in 0..fixed {
        let spec: FixedSensorSpec = r.take()?;
        b.fixed(&spec)?;
    }
    let optimizer: OptimizerSpec = r.take()?;
    if !r.0.is_empty() {
        return Err(Error::Decode { reason: "trailing bytes after the scenario" });
    }
    b.finish(growth, &optimizer)
}

/// The bytes not yet decoded.
struct Reader<'a>(&'a [u8]);

impl<'a> Reader<'a> {
    /// The length of the next list, at most `max` (the wire format's capacity).
    fn len(&mut self, max: usize) -> Result<usize> {
        let n: usize = self.take()?;
        if n > max {
            return Err(Error::Decode { reason: "a value does not fit its field (too many entries, or a bad array)" });
        }
        Ok(n)
    }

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

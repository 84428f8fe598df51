//! The scenario wire format: what a ground station radios to a vehicle.
//!
//! A [`Scenario`] is a plain serde structure: grid, per-cell field model, horizon, vehicles
//! (dynamics, sensor, start, control weight, optional actuator limits, initial controls) and
//! optimiser settings. On the wire it is postcard, led by [`FORMAT_VERSION`] so that a vehicle
//! rejects a scenario from a newer ground station with [`Error::Version`](crate::Error::Version) instead of misreading
//! it. All numbers travel as `f64`, whatever precision the receiver computes in.
//!
//! Per-cell arrays and control sequences are [`Floats`]: on the wire, a byte string of
//! little-endian `f64` values that decoding *borrows* from the received buffer. The caller
//! therefore lends the storage (the buffer it received), decoding copies nothing and needs no
//! heap, and a vehicle's RAM does not have to hold a grid-sized array twice. The alternative, a
//! fixed-capacity copy, would cost `8 x cells` bytes of RAM per array even for scenarios that
//! use none. The host's JSON form uses the same structure with a growable array type in place
//! of [`Floats`] (see `docs/scenario.md`).
//!
//! [`load`] decodes, checks the version, validates every field (the error names it, for
//! example `vehicles[1].sensor.beta: must be > 0, got -0.1`) and builds the [`Problem`](crate::problem::Problem), the
//! initial [`Controls`](crate::controls::Controls) and the actuator limits in one call.
//!
//! The module is split along the path of the bytes: the plain serde types (`wire`, re-exported
//! here), the borrowed [`Floats`], [`decode`](fn@decode) from bytes, and the validation that
//! builds a problem ([`Scenario::build`], [`load`]).

mod build;
mod decode;
mod floats;
#[cfg(test)]
mod tests;
mod wire;

pub use decode::{Loaded, LoadedIn, decode, load, load_into};
pub use floats::Floats;
pub use wire::*;

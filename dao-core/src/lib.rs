//! # dao-core
//!
//! Dynamic Adaptive Observation on diagonal grids, for firmware: no `std`, no heap.
//!
//! A fleet of vehicles carries sensors over a field whose uncertainty a Kalman filter tracks.
//! dao-core computes how much forecast uncertainty a planned set of controls leaves,
//! `J = trace(T P_F) + control effort`, and its gradient with respect to every control by an
//! adjoint pass, then improves the controls iteratively. The mathematics and its conventions are
//! those of the project's `docs/math.md`, which the module docs cite by section.
//!
//! The modules, in the order the data flows through them:
//!
//! - [`real`]: the scalar trait, implemented for `f32` and `f64`.
//! - [`grid`]: where each cell sits; its cell capacity is a const generic.
//! - [`field`]: the per-cell diagonal model `a, w, p0, t` (uniform, bumps or lent arrays).
//! - [`sensor`]: sensor noise models (camera, probe), measurement schedules, fixed sensors.
//! - [`dynamics`]: how a vehicle moves (linear, unicycle): steps, Jacobians, positions.
//! - [`cost`]: running and terminal penalties on the vehicles' states.
//! - [`vehicle`]: one vehicle: dynamics, sensor, start, schedule and costs.
//! - [`problem`]: a validated problem: grid, field, horizon and fleet.
//! - [`storage`]: who owns the storage that grows with vehicles and steps ([`storage::Fixed`]
//!   arrays on a device, a host's run-time sizes), and its row layout.
//! - [`controls`]: fixed-capacity storage for controls and their gradients.
//! - [`start`]: the default start of a vehicle given no controls, which keeps identical
//!   vehicles apart.
//! - [`sweep`]: the cell-major forward and adjoint passes over bands of cells, the hot loop.
//! - [`workspace`]: the storage one evaluation needs, and the evaluation itself: rollout, sweep,
//!   vehicle adjoint.
//! - [`preset`]: the paper's example, ready made.
//! - [`optimize`]: optimisers over any fixed-size vector (L-BFGS, conjugate gradient, steepest
//!   descent) with a strong-Wolfe line search, box bounds, stopping rules and a budget hook.
//! - [`plan`]: the planner, the paper's algorithm: evaluate, adjoint, gradient, step, repeat.
//! - [`filter`]: the mission's field filter: per-cell estimate and variance in lent slices,
//!   predicted and updated with measurements from any mix of carried and fixed sensors.
//! - [`mission`]: the receding-horizon step: the next problem from the filter's state and the
//!   vehicles' actual states, the shifted previous plan as warm start, lost vehicles.
//! - [`scenario`]: the postcard wire format, its version and its validation into a problem.
//! - [`error`]: the error enum.
//!
//! Design rules: nothing allocates; every capacity is a const generic and every run-time size is
//! checked against it with an error, not a panic; storage that scales with the grid is lent by
//! the caller; no `unsafe`.

#![no_std]
#![forbid(unsafe_code)]
#![deny(missing_docs)]

pub mod controls;
pub mod cost;
pub mod dynamics;
pub mod error;
pub mod field;
pub mod filter;
pub mod grid;
pub mod mission;
pub mod optimize;
pub mod plan;
pub mod preset;
pub mod problem;
pub mod real;
pub mod scenario;
pub mod sensor;
pub mod start;
pub mod storage;
pub mod sweep;
pub mod vehicle;
pub mod workspace;

pub use error::{Error, Location, Result};
pub use real::Real;

//! Ensemble DAO: `J` and `dJ/du` for fields that move, over an ensemble factor of the forecast
//! covariance (the paper's announced extension; the mathematics is in `docs/math.md`, section
//! 7).
//!
//! With no process noise, every covariance of the Kalman filter stays in the span of the free
//! forecast factor `E_k` ([`factor`]), and the whole filter over the horizon is one `m x m`
//! information matrix `C = I + sum_k E_k^T diag(rho_k) E_k`; `J = trace(Q C^-1)` plus the
//! vehicles' costs, and the gradient needs no backward sweep over the field. The vehicles'
//! models, rollout, adjoint and the planner are dao-core's, unchanged.

#![deny(unsafe_code)]
#![warn(missing_docs)]

pub mod advection;
pub mod cholesky;
pub mod engine;
pub mod error;
pub mod exact;
pub mod factor;
pub mod filter;
pub mod kernel;
pub mod localisation;
#[cfg(feature = "netcdf")]
pub mod netcdf;
pub mod prior;
pub mod split;

pub use advection::{Current, MAX_SUBSTEP_CFL, Model, free_forecast, substeps_needed};
pub use engine::{BAND_CELLS, Ensemble, Maps, Shared};
pub use error::{Error, Result};
pub use factor::{Factor, Shape, Source};
pub use localisation::{Localisation, gaspari_cohn};
#[cfg(feature = "netcdf")]
pub use netcdf::{Axes, NetcdfSource, write_ensemble};
pub use prior::{
    MAX_KERNEL_RADIUS, covariance_factor, ensemble_variance, gaussian_fields, gaussian_prior, kernel_radius,
};
pub use split::Split;

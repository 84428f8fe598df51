//! Sensor models: how precisely a sensor at a given position measures each cell.
//!
//! A sensor at position `x` (length units) measures every cell `j` independently (`H = I`) with
//! noise variance `r(x, z_j) > 0` (field unit²). The sweep works with the *information*
//! `phi = 1 / r` and, for the gradient, with its slope with respect to the squared distance
//! `d2 = |x - z_j|^2`. Every model here is radial (it depends on `x` only through `d2`), so
//! `dphi/dx = 2 (x - z_j) dphi/dd2` and the sweep never needs a per-model position derivative.
//!
//! The models form an enum so that a fleet can mix kinds and the hot loop stays free of dynamic
//! dispatch.

use crate::Real;
use crate::error::{Location, Result, positive};

/// A radial sensor model: information as a function of the squared distance to the cell.
///
/// The sweep calls these once per cell and step, inside loops over cells that the compiler
/// vectorises, so implementations are small and branch-free.
pub trait Radial<T: Real>: Copy {
    /// Information `phi = 1 / r` (per field unit²) about a cell at squared distance `d2`
    /// (length units²).
    fn information(&self, d2: T) -> T;
    /// Its slope `dphi/dd2` at a cell whose information is `phi` and squared distance is `d2`.
    fn slope(&self, phi: T, d2: T) -> T;
}

/// The paper's camera, eq. (26): `r = beta/2 * (d2 + eps)`.
///
/// A small `beta` is a wide view (still precise far away), a large one a narrow view. `beta` is
/// in field unit² per length unit², `eps` in length unit²; both `> 0`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera<T> {
    /// Growth of the noise variance with squared distance.
    pub beta: T,
    /// Regularisation of the variance at zero distance.
    pub eps: T,
}

impl<T: Real> Radial<T> for Camera<T> {
    #[inline(always)]
    fn information(&self, d2: T) -> T {
        T::ONE / (self.beta * T::of_f64(0.5) * (d2 + self.eps))
    }

    #[inline(always)]
    fn slope(&self, phi: T, _d2: T) -> T {
        -(self.beta * T::of_f64(0.5)) * phi * phi
    }
}

/// A sensor model of any kind the core knows.
#[non_exhaustive]
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Sensor<T> {
    /// The paper's camera.
    Camera(Camera<T>),
}

impl<T: Real> Sensor<T> {
    /// The paper's camera with `beta` and `eps`.
    pub fn camera(beta: T, eps: T) -> Self {
        Sensor::Camera(Camera { beta, eps })
    }

    /// Information `phi = 1 / r` about a cell at squared distance `d2` (dispatching on the kind).
    pub fn information(&self, d2: T) -> T {
        match self {
            Sensor::Camera(c) => c.information(d2),
        }
    }

    /// Slope `dphi/dd2` (dispatching on the kind).
    pub fn slope(&self, phi: T, d2: T) -> T {
        match self {
            Sensor::Camera(c) => c.slope(phi, d2),
        }
    }

    /// Noise variance `r = 1 / phi` at squared distance `d2` (field unit²).
    pub fn variance(&self, d2: T) -> T {
        T::ONE / self.information(d2)
    }

    /// Checks the parameters of the sensor of vehicle `vehicle`.
    pub(crate) fn validate(&self, vehicle: usize) -> Result<()> {
        match self {
            Sensor::Camera(c) => {
                positive(Location::vehicle(vehicle, "sensor.beta"), c.beta)?;
                positive(Location::vehicle(vehicle, "sensor.eps"), c.eps)?;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::Error;

    #[test]
    fn camera_matches_eq_26_and_its_slope_matches_differences() {
        let s = Sensor::camera(0.1f64, 0.001);
        assert!((s.variance(4.0) - 0.05 * 4.001).abs() < 1e-15);
        let d2 = 3.7;
        let h = 1e-6;
        let fd = (s.information(d2 + h) - s.information(d2 - h)) / (2.0 * h);
        let an = s.slope(s.information(d2), d2);
        assert!((fd - an).abs() <= 1e-8 * an.abs(), "{fd} vs {an}");
    }

    #[test]
    fn rejects_non_positive_parameters() {
        assert_eq!(
            Sensor::camera(-0.1f64, 0.001).validate(1),
            Err(Error::NotPositive { at: Location::vehicle(1, "sensor.beta"), value: -0.1 })
        );
        assert!(Sensor::camera(0.1f64, 0.0).validate(0).is_err());
    }
}

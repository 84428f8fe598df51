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

use heapless::Vec;

use crate::Real;
use crate::error::{Error, Location, Result, finite, positive};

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

/// A short-range probe: `r = r0 * exp(d2 / (2 sigma^2))`, precise near the sensor and blind
/// far from it. `r0` (field unit², `> 0`) is the variance at the sensor, `sigma` (length units,
/// `> 0`) its reach.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Probe<T> {
    /// Noise variance at zero distance.
    pub r0: T,
    /// Distance scale of the growth of the variance.
    pub sigma: T,
}

impl<T: Real> Radial<T> for Probe<T> {
    #[inline(always)]
    fn information(&self, d2: T) -> T {
        (-d2 / (T::of_f64(2.0) * self.sigma * self.sigma)).exp_libm() / self.r0
    }

    #[inline(always)]
    fn slope(&self, phi: T, _d2: T) -> T {
        -phi / (T::of_f64(2.0) * self.sigma * self.sigma)
    }
}

/// A sensor model of any kind the core knows.
#[non_exhaustive]
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Sensor<T> {
    /// The paper's camera.
    Camera(Camera<T>),
    /// A short-range probe.
    Probe(Probe<T>),
}

impl<T: Real> Sensor<T> {
    /// The paper's camera with `beta` and `eps`.
    pub fn camera(beta: T, eps: T) -> Self {
        Sensor::Camera(Camera { beta, eps })
    }

    /// A probe with variance `r0` at the sensor and reach `sigma`.
    pub fn probe(r0: T, sigma: T) -> Self {
        Sensor::Probe(Probe { r0, sigma })
    }

    /// Information `phi = 1 / r` about a cell at squared distance `d2` (dispatching on the kind).
    pub fn information(&self, d2: T) -> T {
        match self {
            Sensor::Camera(c) => c.information(d2),
            Sensor::Probe(p) => p.information(d2),
        }
    }

    /// Slope `dphi/dd2` (dispatching on the kind).
    pub fn slope(&self, phi: T, d2: T) -> T {
        match self {
            Sensor::Camera(c) => c.slope(phi, d2),
            Sensor::Probe(p) => p.slope(phi, d2),
        }
    }

    /// Noise variance `r = 1 / phi` at squared distance `d2` (field unit²).
    pub fn variance(&self, d2: T) -> T {
        T::ONE / self.information(d2)
    }

    /// Checks the parameters; `at` names the sensor (its `name` is replaced by the parameter's).
    pub(crate) fn validate(&self, at: Location) -> Result<()> {
        let field = |name| Location { name, ..at };
        match self {
            Sensor::Camera(c) => {
                positive(field("sensor.beta"), c.beta)?;
                positive(field("sensor.eps"), c.eps)?;
            }
            Sensor::Probe(p) => {
                positive(field("sensor.r0"), p.r0)?;
                positive(field("sensor.sigma"), p.sigma)?;
            }
        }
        Ok(())
    }
}

/// A sensor's constants in the form the sweep's lane loops use, with every division done once
/// per sensor and step instead of once per cell.
///
/// A camera is handled through its noise variance `r = h (d2 + eps)` (`h = beta / 2`), so that
/// the sweep can add several cameras' information `sum_i 1 / r_i` as one fraction and pay one
/// division for all of them; a probe is handled through its information
/// `phi = exp(q d2) / r0` (`q = -1 / (2 sigma^2)`), which needs no division at all.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Prepared<T> {
    /// A camera: `r = h (d2 + eps)`.
    Camera {
        /// `beta / 2` (field unit² per length unit²).
        h: T,
        /// `eps` (length unit²).
        eps: T,
    },
    /// A probe: `phi = exp(q d2) * inv_r0`.
    Probe {
        /// `-1 / (2 sigma^2)` (per length unit²).
        q: T,
        /// `1 / r0` (per field unit²).
        inv_r0: T,
    },
}

impl<T: Real> Prepared<T> {
    /// The noise variance of a camera at squared distance `d2` (the caller knows it is one; a
    /// probe gives its information's reciprocal through [`Prepared::information`] instead).
    #[inline(always)]
    pub(crate) fn camera_variance(h: T, eps: T, d2: T) -> T {
        h * (d2 + eps)
    }

    /// A probe's information at squared distance `d2`.
    #[inline(always)]
    pub(crate) fn probe_information(q: T, inv_r0: T, d2: T) -> T {
        (q * d2).exp_libm() * inv_r0
    }

    /// `-2 dphi/dd2` as a function of the information `phi`: the weight that turns
    /// `-dJ/drho` into the position sensitivity `dJ/dx = weight * (-dJ/drho) * (x - z)`.
    /// Camera: `2 h phi^2`; probe: `-2 q phi`.
    #[inline(always)]
    pub(crate) fn weight(&self, phi: T) -> T {
        match *self {
            Prepared::Camera { h, .. } => (h + h) * phi * phi,
            Prepared::Probe { q, .. } => -(q + q) * phi,
        }
    }
}

impl<T: Real> Sensor<T> {
    /// The sensor's constants for the sweep ([`Prepared`]).
    pub(crate) fn prepared(&self) -> Prepared<T> {
        match *self {
            Sensor::Camera(c) => Prepared::Camera { h: c.beta * T::of_f64(0.5), eps: c.eps },
            Sensor::Probe(p) => {
                Prepared::Probe { q: -T::ONE / (T::of_f64(2.0) * p.sigma * p.sigma), inv_r0: T::ONE / p.r0 }
            }
        }
    }
}

/// Most steps an explicit [`Schedule::Steps`] list holds.
pub const MAX_SCHEDULE_STEPS: usize = 64;

/// When a sensor measures. Vehicles and the field propagate every step; a sensor adds its
/// information only at the steps of its schedule (steps `1..=K`; docs/math.md section 8).
#[derive(Debug, Clone, PartialEq)]
pub enum Schedule {
    /// At every step `k` with `k % period == offset % period` (`period >= 1`); `period = 1`
    /// is every step, the paper's algorithm.
    Every {
        /// Measurement interval, in steps.
        period: u16,
        /// Phase of the interval.
        offset: u16,
    },
    /// At the listed steps only.
    Steps(Vec<u16, MAX_SCHEDULE_STEPS>),
}

impl Default for Schedule {
    fn default() -> Self {
        Schedule::Every { period: 1, offset: 0 }
    }
}

impl Schedule {
    /// Whether the sensor measures at step `k`.
    #[inline]
    pub fn active(&self, k: usize) -> bool {
        match self {
            Schedule::Every { period: 1, .. } => true,
            Schedule::Every { period, offset } => {
                let p = usize::from(*period).max(1);
                k % p == usize::from(*offset) % p
            }
            Schedule::Steps(list) => list.iter().any(|s| usize::from(*s) == k),
        }
    }

    /// Checks the schedule; `at` names it.
    pub(crate) fn validate(&self, at: Location) -> Result<()> {
        match self {
            Schedule::Every { period: 0, .. } => Err(Error::Invalid { at, rule: "schedule period must be >= 1" }),
            _ => Ok(()),
        }
    }
}

/// A routine sensor (buoy, station) at a fixed position: it adds information on its schedule,
/// has no controls and no gradient (paper section IV-D).
#[derive(Debug, Clone, PartialEq)]
pub struct FixedSensor<T> {
    /// Position (length units).
    pub position: [T; 2],
    /// Its noise model.
    pub sensor: Sensor<T>,
    /// When it measures.
    pub schedule: Schedule,
}

impl<T: Real> FixedSensor<T> {
    /// Checks fixed sensor `index`.
    pub(crate) fn validate(&self, index: usize) -> Result<()> {
        let at = |name| Location { vehicle: None, name, index: Some(index) };
        finite(at("fixed_sensors.position"), self.position[0])?;
        finite(at("fixed_sensors.position"), self.position[1])?;
        self.sensor.validate(Location { name: "fixed_sensors", ..at("fixed_sensors") })?;
        self.schedule.validate(at("fixed_sensors.schedule"))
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
            Sensor::camera(-0.1f64, 0.001).validate(Location::vehicle(1, "sensor")),
            Err(Error::NotPositive { at: Location::vehicle(1, "sensor.beta"), value: -0.1 })
        );
        assert!(Sensor::camera(0.1f64, 0.0).validate(Location::vehicle(0, "sensor")).is_err());
        assert!(Sensor::probe(0.1f64, -1.0).validate(Location::vehicle(0, "sensor")).is_err());
    }

    #[test]
    fn probe_is_precise_only_nearby_and_its_slope_matches_differences() {
        let s = Sensor::probe(0.02f64, 3.0);
        assert!((s.variance(0.0) - 0.02).abs() < 1e-15);
        assert!((s.variance(18.0) - 0.02 * 1.0f64.exp()).abs() < 1e-14);
        let (d2, h) = (5.3, 1e-6);
        let fd = (s.information(d2 + h) - s.information(d2 - h)) / (2.0 * h);
        let an = s.slope(s.information(d2), d2);
        assert!((fd - an).abs() <= 1e-8 * an.abs(), "{fd} vs {an}");
    }

    /// The sweep's prepared form gives the same information and slope as the models (closed
    /// forms, eq. 26 and the probe's), to rounding.
    #[test]
    fn prepared_form_matches_the_models() {
        for s in [Sensor::camera(0.1f64, 0.001), Sensor::camera(1.0, 0.5), Sensor::probe(0.02, 3.0)] {
            for d2 in [0.0, 0.3, 5.3, 400.0] {
                let phi = s.information(d2);
                let (info, weight) = match s.prepared() {
                    p @ Prepared::Camera { h, eps } => (1.0 / Prepared::camera_variance(h, eps, d2), p.weight(phi)),
                    p @ Prepared::Probe { q, inv_r0 } => (Prepared::probe_information(q, inv_r0, d2), p.weight(phi)),
                };
                assert!((info - phi).abs() <= 1e-14 * phi, "{s:?} d2 {d2}: {info} vs {phi}");
                let slope = s.slope(phi, d2);
                assert!((weight + 2.0 * slope).abs() <= 1e-14 * slope.abs().max(1e-300), "{s:?} d2 {d2}");
            }
        }
    }

    #[test]
    fn schedules_pick_their_steps() {
        let every = Schedule::Every { period: 3, offset: 1 };
        let on: heapless::Vec<usize, 8> = (1..=9).filter(|k| every.active(*k)).collect();
        assert_eq!(&on[..], &[1, 4, 7]);
        assert!((1..=9).all(|k| Schedule::default().active(k)));
        let list = Schedule::Steps(Vec::from_slice(&[2, 5]).unwrap());
        assert!(list.active(5) && !list.active(4));
        assert!(Schedule::Every { period: 0, offset: 0 }.validate(Location::field("s")).is_err());
    }
}

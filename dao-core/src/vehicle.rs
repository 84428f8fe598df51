//! A vehicle of the fleet: its dynamics ([`crate::dynamics`]), the sensor it carries, when it
//! measures, its start, its control cost and the penalties on its state ([`crate::cost`]).

use crate::Real;
use crate::cost::Penalties;
use crate::dynamics::{CONTROL_CAP, Control, ControlWeight, Dynamics, State};
use crate::error::{Error, Location, Result, finite, positive};
use crate::sensor::{Schedule, Sensor};

/// One vehicle of the fleet.
#[derive(Debug, Clone, PartialEq)]
pub struct Vehicle<T: Real> {
    /// How it moves.
    pub dynamics: Dynamics<T>,
    /// What it carries.
    pub sensor: Sensor<T>,
    /// State at step 0, `q_0` (unused entries zero).
    pub initial: State<T>,
    /// Control weight `Qu` of the running cost `1/2 u^T Qu u` (paper eq. 9).
    pub control_weight: ControlWeight<T>,
    /// When its sensor measures.
    pub schedule: Schedule,
    /// Running and terminal penalties on its state.
    pub penalties: Penalties<T>,
}

impl<T: Real> Vehicle<T> {
    /// A vehicle with control weight `Qu = qu * I`, measuring at every step, with no penalties.
    pub fn new(dynamics: Dynamics<T>, sensor: Sensor<T>, initial: State<T>, qu: T) -> Self {
        let mut w = ControlWeight::zeros();
        for i in 0..dynamics.control_dim() {
            if let Some(e) = w.get_mut((i, i)) {
                *e = qu;
            }
        }
        Self {
            dynamics,
            sensor,
            initial,
            control_weight: w,
            schedule: Schedule::default(),
            penalties: Penalties::default(),
        }
    }

    /// Running cost `g(q, u) = 1/2 u^T Qu u` and its gradient in `u`.
    #[inline]
    pub fn running_cost(&self, u: &Control<T>) -> (T, Control<T>) {
        let qu = self.control_weight * u;
        (u.dot(&qu) * T::of_f64(0.5), qu)
    }

    /// Checks vehicle `index`: finite start, unused state entries zero, `Qu` symmetric positive
    /// definite on the used block, and a valid sensor.
    pub(crate) fn validate(&self, index: usize) -> Result<()> {
        let nq = self.dynamics.state_dim();
        let nu = self.dynamics.control_dim();
        for (i, v) in self.initial.iter().enumerate() {
            finite(Location::vehicle(index, "initial").at(i), *v)?;
            if i >= nq && *v != T::ZERO {
                return Err(Error::Invalid {
                    at: Location::vehicle(index, "initial").at(i),
                    rule: "entries past the state size must be 0",
                });
            }
        }
        let at = Location::vehicle(index, "control_weight");
        for (i, v) in self.control_weight.iter().enumerate() {
            finite(at.at(i), *v)?;
        }
        let w = &self.control_weight;
        for r in 0..CONTROL_CAP {
            for c in 0..CONTROL_CAP {
                if (r >= nu || c >= nu) && w[(r, c)] != T::ZERO {
                    return Err(Error::Invalid { at, rule: "entries past the control size must be 0" });
                }
                if w[(r, c)] != w[(c, r)] {
                    return Err(Error::Invalid { at, rule: "must be symmetric" });
                }
            }
        }
        // Positive definite on the used block: leading principal minors (nu <= 2).
        if nu >= 1 {
            positive(at.at(0), w[(0, 0)])?;
        }
        if nu >= 2 && w[(0, 0)] * w[(1, 1)] - w[(0, 1)] * w[(1, 0)] <= T::ZERO {
            return Err(Error::Invalid { at, rule: "must be positive definite" });
        }
        self.dynamics.validate(index)?;
        self.penalties.validate(index, nq)?;
        self.schedule.validate(Location::vehicle(index, "schedule"))?;
        self.sensor.validate(Location::vehicle(index, "sensor"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::{Linear, Unicycle};

    #[test]
    fn validation_catches_bad_weights_and_states() {
        let d = Dynamics::Linear(Linear::point_mass_with_drag(1.0f64).unwrap());
        let s = Sensor::camera(0.1, 0.001);
        let mut v = Vehicle::new(d, s, State::zeros(), 1.0);
        assert_eq!(v.validate(0), Ok(()));
        v.control_weight[(0, 1)] = 2.0;
        v.control_weight[(1, 0)] = 2.0;
        assert!(matches!(v.validate(0), Err(Error::Invalid { rule: "must be positive definite", .. })));
        let v = Vehicle::new(d, s, State::new(0.0, f64::NAN, 0.0, 0.0), 1.0);
        assert!(matches!(v.validate(3), Err(Error::NonFinite { .. })));
        let v = Vehicle::new(Dynamics::Unicycle(Unicycle { dt: -1.0 }), s, State::zeros(), 1.0);
        assert!(matches!(v.validate(0), Err(Error::NotPositive { .. })));
        assert!(Linear::<f64>::new(&[1.0], &[1.0, 2.0], 1, 1, [0, 0]).is_err());
        assert!(Linear::<f64>::new(&[1.0; 25], &[1.0; 10], 5, 2, [0, 1]).is_err());
    }
}

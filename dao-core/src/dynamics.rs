//! Vehicle dynamics: how a state moves under a control, its Jacobians, where it puts the
//! vehicle.
//!
//! A vehicle's state `q` and control `u` are stored in fixed-size nalgebra vectors of
//! [`STATE_CAP`] and [`CONTROL_CAP`] entries; a model uses the first `state_dim` and
//! `control_dim` of them and keeps the rest at zero, so a fleet can mix models of different sizes
//! in one fixed-size container. The dynamics are an enum so the fleet can mix kinds.
//!
//! Time convention (docs/math.md section 1): control `u_k` acts over step `k` and gives
//! `q_{k+1} = f(q_k, u_k)`, for `k = 0..K-1`; the vehicle measures at `q_1..q_K`.

use nalgebra::{SMatrix, SVector};

use crate::Real;
use crate::error::{Error, Location, Result, finite, fits, positive};

/// Most state components any vehicle model has.
pub const STATE_CAP: usize = 4;
/// Most control components any vehicle model has.
pub const CONTROL_CAP: usize = 2;

/// A vehicle state (`STATE_CAP` entries, unused ones zero).
pub type State<T> = SVector<T, STATE_CAP>;
/// A control input (`CONTROL_CAP` entries, unused ones zero).
pub type Control<T> = SVector<T, CONTROL_CAP>;
/// State Jacobian `df/dq` (`STATE_CAP x STATE_CAP`).
pub type StateJacobian<T> = SMatrix<T, STATE_CAP, STATE_CAP>;
/// Control Jacobian `df/du` (`STATE_CAP x CONTROL_CAP`).
pub type ControlJacobian<T> = SMatrix<T, STATE_CAP, CONTROL_CAP>;
/// Control weight `Qu` (`CONTROL_CAP x CONTROL_CAP`, symmetric positive definite on the used block).
pub type ControlWeight<T> = SMatrix<T, CONTROL_CAP, CONTROL_CAP>;

/// Linear time-invariant dynamics `q_{k+1} = F q_k + G u_k`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Linear<T: Real> {
    f: StateJacobian<T>,
    g: ControlJacobian<T>,
    state_dim: usize,
    control_dim: usize,
    position: [usize; 2],
}

impl<T: Real> Linear<T> {
    /// Dynamics from row-major `f` (`state_dim x state_dim`) and `g` (`state_dim x control_dim`);
    /// `position` gives the indices of the state components that are the vehicle's x and y
    /// (length units). Fails on sizes over the caps, wrong slice lengths or non-finite entries.
    pub fn new(f: &[T], g: &[T], state_dim: usize, control_dim: usize, position: [usize; 2]) -> Result<Self> {
        fits("vehicle state size", state_dim, STATE_CAP)?;
        fits("vehicle control size", control_dim, CONTROL_CAP)?;
        let dims = [("dynamics.f", f, state_dim * state_dim), ("dynamics.g", g, state_dim * control_dim)];
        for (name, values, len) in dims {
            if values.len() != len {
                return Err(Error::SizeMismatch { at: Location::field(name), expected: len, got: values.len() });
            }
            for (i, v) in values.iter().enumerate() {
                finite(Location::field(name).at(i), *v)?;
            }
        }
        for p in position {
            if p >= state_dim {
                return Err(Error::Invalid {
                    at: Location::field("dynamics.position"),
                    rule: "position index must be < state size",
                });
            }
        }
        let mut fm = StateJacobian::zeros();
        let mut gm = ControlJacobian::zeros();
        // Row-major copies; every index is in range after the length checks above.
        for (n, v) in f.iter().enumerate() {
            if let Some(e) = n.checked_div(state_dim).zip(n.checked_rem(state_dim)).and_then(|rc| fm.get_mut(rc)) {
                *e = *v;
            }
        }
        for (n, v) in g.iter().enumerate() {
            if let Some(e) = n.checked_div(control_dim).zip(n.checked_rem(control_dim)).and_then(|rc| gm.get_mut(rc)) {
                *e = *v;
            }
        }
        Ok(Self { f: fm, g: gm, state_dim, control_dim, position })
    }

    /// The paper's point mass with linear drag, `xdot' = -xdot + ux` (and the same in y),
    /// discretised by an exact zero-order hold over `dt` time units (docs/math.md section 9).
    /// State `(x, xdot, y, ydot)`, control `(ux, uy)`.
    pub fn point_mass_with_drag(dt: T) -> Result<Self> {
        positive(Location::field("dynamics.dt"), dt)?;
        let e = (-dt).exp_libm();
        let one = T::ONE;
        let z = T::ZERO;
        let f = [one, one - e, z, z, z, e, z, z, z, z, one, one - e, z, z, z, e];
        let gp = dt - (one - e);
        let gv = one - e;
        let g = [gp, z, gv, z, z, gp, z, gv];
        Self::new(&f, &g, 4, 2, [0, 2])
    }

    /// The state transition matrix `F` (padded with zeros to the caps).
    pub fn f(&self) -> &StateJacobian<T> {
        &self.f
    }

    /// The control matrix `G` (padded with zeros to the caps).
    pub fn g(&self) -> &ControlJacobian<T> {
        &self.g
    }
}

/// A unicycle (a boat, a fixed-wing drone at constant altitude): state `(x, y, heading, speed)`
/// (length units, radians, length units per time unit), control `(acceleration, turn rate)`.
///
/// Discretised by the explicit Euler scheme over `dt`:
/// `x+ = x + dt v cos th`, `y+ = y + dt v sin th`, `th+ = th + dt w`, `v+ = v + dt a`.
/// It is nonlinear, so the vehicle adjoint uses its Jacobians along the trajectory.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Unicycle<T> {
    /// Time step (`> 0`).
    pub dt: T,
}

/// A vehicle's dynamics model.
#[non_exhaustive]
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Dynamics<T: Real> {
    /// Linear time-invariant dynamics.
    Linear(Linear<T>),
    /// The nonlinear unicycle.
    Unicycle(Unicycle<T>),
}

impl<T: Real> Dynamics<T> {
    /// Number of state components used.
    pub fn state_dim(&self) -> usize {
        match self {
            Dynamics::Linear(l) => l.state_dim,
            Dynamics::Unicycle(_) => 4,
        }
    }

    /// Number of control components used.
    pub fn control_dim(&self) -> usize {
        match self {
            Dynamics::Linear(l) => l.control_dim,
            Dynamics::Unicycle(_) => 2,
        }
    }

    /// One step: `q_{k+1} = f(q_k, u_k)`.
    #[inline]
    pub fn step(&self, q: &State<T>, u: &Control<T>) -> State<T> {
        match self {
            Dynamics::Linear(l) => l.f * q + l.g * u,
            Dynamics::Unicycle(c) => {
                let (s, co) = q[2].sin_cos_libm();
                State::new(q[0] + c.dt * q[3] * co, q[1] + c.dt * q[3] * s, q[2] + c.dt * u[1], q[3] + c.dt * u[0])
            }
        }
    }

    /// Jacobians `(df/dq, df/du)` at `(q_k, u_k)`.
    #[inline]
    pub fn jacobians(&self, q: &State<T>, _u: &Control<T>) -> (StateJacobian<T>, ControlJacobian<T>) {
        match self {
            Dynamics::Linear(l) => (l.f, l.g),
            Dynamics::Unicycle(c) => {
                let (s, co) = q[2].sin_cos_libm();
                let (o, z, v) = (T::ONE, T::ZERO, q[3]);
                #[rustfmt::skip]
                let f = StateJacobian::new(
                    o, z, -c.dt * v * s, c.dt * co,
                    z, o, c.dt * v * co, c.dt * s,
                    z, z, o, z,
                    z, z, z, o,
                );
                let g = ControlJacobian::new(z, z, z, z, z, c.dt, c.dt, z);
                (f, g)
            }
        }
    }

    /// Index of the state components that are the position `(x, y)`.
    #[inline]
    fn position_index(&self) -> [usize; 2] {
        match self {
            Dynamics::Linear(l) => l.position,
            Dynamics::Unicycle(_) => [0, 1],
        }
    }

    /// The vehicle's position `(x, y)` in state `q` (length units).
    #[inline]
    pub fn position(&self, q: &State<T>) -> [T; 2] {
        // The indices are below the state size (checked when the model is built).
        let [ix, iy] = self.position_index();
        [q.get(ix).copied().unwrap_or(T::ZERO), q.get(iy).copied().unwrap_or(T::ZERO)]
    }

    /// Maps a sensitivity to the position, `dJ/d(x, y)`, to a sensitivity to the state, `dJ/dq`.
    #[inline]
    pub fn position_to_state(&self, d: [T; 2]) -> State<T> {
        let mut out = State::zeros();
        let [ix, iy] = self.position_index();
        for (i, v) in [(ix, d[0]), (iy, d[1])] {
            if let Some(e) = out.get_mut(i) {
                *e += v;
            }
        }
        out
    }

    /// Checks the model's own parameters for vehicle `index`.
    pub(crate) fn validate(&self, index: usize) -> Result<()> {
        match self {
            Dynamics::Linear(_) => Ok(()),
            Dynamics::Unicycle(c) => positive(Location::vehicle(index, "dynamics.dt"), c.dt).map(|_| ()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unicycle_jacobians_match_differences() {
        let d = Dynamics::Unicycle(Unicycle { dt: 0.3f64 });
        let (q, u) = (State::new(1.0, -2.0, 0.7, 1.5), Control::new(0.4, -0.9));
        let (f, g) = d.jacobians(&q, &u);
        let h = 1e-6;
        for c in 0..4 {
            let (mut a, mut b) = (q, q);
            a[c] += h;
            b[c] -= h;
            let col = (d.step(&a, &u) - d.step(&b, &u)) / (2.0 * h);
            assert!((col - f.column(c)).norm() < 1e-8, "state column {c}");
        }
        for c in 0..2 {
            let (mut a, mut b) = (u, u);
            a[c] += h;
            b[c] -= h;
            let col = (d.step(&q, &a) - d.step(&q, &b)) / (2.0 * h);
            assert!((col - g.column(c)).norm() < 1e-8, "control column {c}");
        }
        assert_eq!(d.position(&q), [1.0, -2.0]);
    }

    #[test]
    fn zero_order_hold_matches_the_continuous_solution() {
        // xdot' = -xdot + u with constant u from rest: xdot(t) = u (1 - e^-t),
        // x(t) = u (t - (1 - e^-t)). Compare after 3 steps of dt = 0.5 with t = 1.5.
        let d = Dynamics::Linear(Linear::point_mass_with_drag(0.5f64).unwrap());
        let u = Control::new(0.7, -0.2);
        let mut q = State::zeros();
        for _ in 0..3 {
            q = d.step(&q, &u);
        }
        let t: f64 = 1.5;
        for (axis, ui) in [(0usize, 0.7), (2, -0.2)] {
            assert!((q[axis] - ui * (t - (1.0 - (-t).exp()))).abs() < 1e-14);
            assert!((q[axis + 1] - ui * (1.0 - (-t).exp())).abs() < 1e-14);
        }
        assert_eq!(d.position(&q), [q[0], q[2]]);
    }
}

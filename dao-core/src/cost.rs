//! Vehicle costs beyond control effort: running penalties `g(q, u)` and terminal penalties
//! `h(q_K)` (paper section IV-A).
//!
//! A vehicle's cost is the sum over steps `k = 0..K-1` of `1/2 u_k^T Qu u_k` plus its running
//! penalties at `q_k`, plus its terminal penalties at `q_K`. Their state gradients enter the
//! vehicle adjoint (docs/math.md section 9): `lambda_K = d_K + dh/dq` and
//! `lambda_k = d_k + dg/dq + F_k^T lambda_{k+1}`. The penalties here depend on the state only; the control part of `g` is the
//! effort term with its full weight matrix `Qu` ([`crate::vehicle::Vehicle::control_weight`]).

use heapless::Vec;

use crate::Real;
use crate::dynamics::{Dynamics, STATE_CAP, State};
use crate::error::{Error, Location, Result, finite, non_negative};

/// Most running penalties per vehicle.
pub const MAX_RUNNING: usize = 4;
/// Most terminal penalties per vehicle.
pub const MAX_TERMINAL: usize = 2;

/// A running penalty on the state, charged at steps `0..K-1`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Running<T: Real> {
    /// `1/2 sum_c weights_c (q_c - reference_c)^2`: a diagonal quadratic about a reference
    /// state, for example a penalty on speed (weights on the velocity components, reference 0).
    Quadratic {
        /// Per-component weights `>= 0` (unused components 0).
        weights: State<T>,
        /// Reference state.
        reference: State<T>,
    },
    /// `weight/2 * (distance outside the rectangle [min, max])^2` per axis: zero inside and
    /// growing smoothly (continuous slope) outside; keeps a vehicle in its operating area.
    KeepIn {
        /// Lower-left corner (length units).
        min: [T; 2],
        /// Upper-right corner (length units).
        max: [T; 2],
        /// Weight `>= 0` (cost per length unit²).
        weight: T,
    },
}

/// A terminal penalty on the final state `q_K`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Terminal<T> {
    /// `weight/2 * |position(q_K) - point|^2`: return to a point (a base, a recovery boat).
    ReturnTo {
        /// Where to end (length units).
        point: [T; 2],
        /// Weight `>= 0` (cost per length unit²).
        weight: T,
    },
}

/// The penalties of one vehicle.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Penalties<T: Real> {
    /// Running penalties.
    pub running: Vec<Running<T>, MAX_RUNNING>,
    /// Terminal penalties.
    pub terminal: Vec<Terminal<T>, MAX_TERMINAL>,
}

/// `weight/2 * excess^2` and its slope for one coordinate outside `[lo, hi]`.
fn outside<T: Real>(x: T, lo: T, hi: T, weight: T) -> (T, T) {
    let e = if x < lo {
        x - lo
    } else if x > hi {
        x - hi
    } else {
        T::ZERO
    };
    (weight * e * e * T::of_f64(0.5), weight * e)
}

impl<T: Real> Penalties<T> {
    /// Sum of the running penalties at state `q` and its gradient `dg/dq`.
    pub fn running(&self, dynamics: &Dynamics<T>, q: &State<T>) -> (T, State<T>) {
        let mut value = T::ZERO;
        let mut grad = State::zeros();
        for p in &self.running {
            match p {
                Running::Quadratic { weights, reference } => {
                    let e = q - reference;
                    let we = e.component_mul(weights);
                    value += we.dot(&e) * T::of_f64(0.5);
                    grad += we;
                }
                Running::KeepIn { min, max, weight } => {
                    let pos = dynamics.position(q);
                    let (vx, gx) = outside(pos[0], min[0], max[0], *weight);
                    let (vy, gy) = outside(pos[1], min[1], max[1], *weight);
                    value += vx + vy;
                    grad += dynamics.position_to_state([gx, gy]);
                }
            }
        }
        (value, grad)
    }

    /// Sum of the terminal penalties at the final state `q` and its gradient `dh/dq`.
    pub fn terminal(&self, dynamics: &Dynamics<T>, q: &State<T>) -> (T, State<T>) {
        let mut value = T::ZERO;
        let mut grad = State::zeros();
        for p in &self.terminal {
            match p {
                Terminal::ReturnTo { point, weight } => {
                    let pos = dynamics.position(q);
                    let (dx, dy) = (pos[0] - point[0], pos[1] - point[1]);
                    value += *weight * (dx * dx + dy * dy) * T::of_f64(0.5);
                    grad += dynamics.position_to_state([*weight * dx, *weight * dy]);
                }
            }
        }
        (value, grad)
    }

    /// Checks the penalties of vehicle `vehicle` with a state of `state_dim` components.
    pub(crate) fn validate(&self, vehicle: usize, state_dim: usize) -> Result<()> {
        for (i, p) in self.running.iter().enumerate() {
            let at = Location::vehicle(vehicle, "penalties.running").at(i);
            match p {
                Running::Quadratic { weights, reference } => {
                    for c in 0..STATE_CAP {
                        non_negative(at, weights[c])?;
                        finite(at, reference[c])?;
                        if c >= state_dim && (weights[c] != T::ZERO || reference[c] != T::ZERO) {
                            return Err(Error::Invalid { at, rule: "entries past the state size must be 0" });
                        }
                    }
                }
                Running::KeepIn { min, max, weight } => {
                    non_negative(at, *weight)?;
                    for (lo, hi) in min.iter().zip(max) {
                        finite(at, *lo)?;
                        finite(at, *hi)?;
                        if lo > hi {
                            return Err(Error::Invalid { at, rule: "keep-in rectangle needs min <= max" });
                        }
                    }
                }
            }
        }
        for (i, p) in self.terminal.iter().enumerate() {
            let at = Location::vehicle(vehicle, "penalties.terminal").at(i);
            match p {
                Terminal::ReturnTo { point, weight } => {
                    non_negative(at, *weight)?;
                    finite(at, point[0])?;
                    finite(at, point[1])?;
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::Linear;

    fn check_gradient(p: &Penalties<f64>, d: &Dynamics<f64>, q: State<f64>, terminal: bool) {
        let f = |q: &State<f64>| if terminal { p.terminal(d, q) } else { p.running(d, q) };
        let (_, g) = f(&q);
        for c in 0..4 {
            let h = 1e-6;
            let (mut up, mut down) = (q, q);
            up[c] += h;
            down[c] -= h;
            let fd = (f(&up).0 - f(&down).0) / (2.0 * h);
            assert!((fd - g[c]).abs() <= 1e-7 * (1.0 + g[c].abs()), "component {c}: {fd} vs {}", g[c]);
        }
    }

    #[test]
    fn gradients_match_differences() {
        let d = Dynamics::Linear(Linear::point_mass_with_drag(1.0).unwrap());
        let mut p = Penalties::default();
        p.running
            .push(Running::Quadratic { weights: State::new(0.0, 2.0, 0.0, 3.0), reference: State::zeros() })
            .unwrap();
        p.running.push(Running::KeepIn { min: [0.0, 0.0], max: [10.0, 10.0], weight: 5.0 }).unwrap();
        p.terminal.push(Terminal::ReturnTo { point: [1.0, 2.0], weight: 0.7 }).unwrap();
        for q in [State::new(-1.3, 0.2, 4.0, -0.5), State::new(12.0, -1.0, 11.5, 0.3), State::new(5.0, 0.1, 5.0, 0.0)] {
            check_gradient(&p, &d, q, false);
            check_gradient(&p, &d, q, true);
        }
        // Inside the rectangle the keep-in penalty is exactly zero.
        let mut only = Penalties::default();
        only.running.push(Running::KeepIn { min: [0.0, 0.0], max: [10.0, 10.0], weight: 5.0 }).unwrap();
        assert_eq!(only.running(&d, &State::new(5.0, 1.0, 5.0, 1.0)).0, 0.0);
        assert!((only.running(&d, &State::new(-2.0, 0.0, 12.0, 0.0)).0 - 5.0 * (4.0 + 4.0) / 2.0).abs() < 1e-12);
    }
}

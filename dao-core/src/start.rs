//! The default start of a vehicle whose scenario gives no controls: zero, with a small nudge
//! for every copy of an earlier vehicle, so that identical vehicles do not stay on top of each
//! other.
//!
//! Two vehicles with the same model, sensor, start, weights, schedule, penalties and limits, and
//! the same controls, have the same gradient: every gradient-based step moves them alike, so the
//! planner can never separate them and plans the fleet as one vehicle carrying two sensors. With
//! the paper's two cameras from a blank start the f32 planner ends so at `J = 962.9`
//! (line search failed after 98 iterations) on the bumps prior with `beta = 0.1`, 24 % above the
//! 778.5 it reaches from the arc.
//!
//! So a blank vehicle that is the `m`-th copy (`m >= 1`) of earlier vehicles ([`copies`]) starts
//! from a fixed pattern of `+-a` per step and used control component ([`blank`]), with
//! `a = m * NUDGE` in the unit of the model's inputs, at most half its actuator limit. A first
//! (or only) vehicle of its kind starts from zero. The pattern's components have different
//! periods (3 and 2 steps), so it is not aligned with any one direction of motion; the copies
//! differ from each other by their amplitudes. The nudge costs next to nothing (effort
//! `K m^2 NUDGE^2` for two components) and is enough: from a blank start the six paper cases
//! (priors uniform, bumps, sum; `beta` 0.1 and 1; f32, the scenario's 200 iterations) end at
//! most 0.6 % above the `J` they reach from the arc (bumps 0.1: 780.3 against 778.5), and two of
//! them below it (uniform 0.1: 1849.1 against 1865.2).

use crate::Real;
use crate::dynamics::CONTROL_CAP;
use crate::vehicle::Vehicle;

/// The nudge of the first copy, in the unit of the model's inputs (for the paper's point mass,
/// an acceleration; its arc start pushes with 0.35).
pub const NUDGE: f64 = 0.01;

/// Periods of the pattern's sign, per control component: `+a` at steps `k` with `k % period ==
/// 0`, `-a` at the others.
const PERIODS: [usize; CONTROL_CAP] = [3, 2];

/// How many vehicles before `index` in `fleet` are copies of vehicle `index` (the same
/// [`Vehicle`] and the same actuator limits, `limits[i]` for vehicle `i`, a missing entry being
/// no limit). 0 when `index` is outside the fleet.
pub fn copies<T: Real>(fleet: &[Vehicle<T>], limits: &[Option<[T; CONTROL_CAP]>], index: usize) -> usize {
    let Some(me) = fleet.get(index) else { return 0 };
    let limit = |i: usize| limits.get(i).copied().flatten();
    let mine = limit(index);
    fleet.iter().take(index).enumerate().filter(|&(i, v)| v == me && limit(i) == mine).count()
}

/// Writes the default start of a blank vehicle that is the `copies`-th copy of earlier ones
/// into its controls `row` (one entry per step): zero when `copies = 0`, otherwise the pattern
/// of the [module documentation](self) on the first `control_dim` components, of amplitude
/// `copies * NUDGE`, at most half of `limit` where a limit is given. The other components are
/// zero.
pub fn blank<T: Real>(
    row: &mut [[T; CONTROL_CAP]],
    control_dim: usize,
    copies: usize,
    limit: Option<&[T; CONTROL_CAP]>,
) {
    let size = T::of_usize(copies) * T::of_f64(NUDGE);
    let half = T::of_f64(0.5);
    for (k, entry) in row.iter_mut().enumerate() {
        for (c, (x, period)) in entry.iter_mut().zip(PERIODS).enumerate() {
            let a = match limit.and_then(|l| l.get(c)) {
                Some(&l) => size.min(half * l),
                None => size,
            };
            *x = if c >= control_dim || copies == 0 {
                T::ZERO
            } else if k.checked_rem(period) == Some(0) {
                a
            } else {
                -a
            };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::{Dynamics, Linear, State};
    use crate::sensor::Sensor;

    fn camera(beta: f64, at: f64) -> Vehicle<f64> {
        let dynamics = Dynamics::Linear(Linear::point_mass_with_drag(1.0).unwrap());
        Vehicle::new(dynamics, Sensor::camera(beta, 1e-3), State::new(at, 0.0, 0.0, 0.0), 1.0)
    }

    #[test]
    fn copies_count_identical_earlier_vehicles_with_the_same_limits() {
        let fleet = [camera(0.1, 0.0), camera(0.1, 0.0), camera(1.0, 0.0), camera(0.1, 0.0), camera(0.1, 5.0)];
        assert_eq!(copies(&fleet, &[], 0), 0);
        assert_eq!(copies(&fleet, &[], 1), 1);
        assert_eq!(copies(&fleet, &[], 2), 0, "another sensor is not a copy");
        assert_eq!(copies(&fleet, &[], 3), 2);
        assert_eq!(copies(&fleet, &[], 4), 0, "another start is not a copy");
        assert_eq!(copies(&fleet, &[], 9), 0);
        let limits = [None, Some([1.0, 1.0]), None, None];
        assert_eq!(copies(&fleet, &limits, 1), 0, "other limits are not a copy");
        assert_eq!(copies(&fleet, &limits, 3), 1);
    }

    #[test]
    fn blank_is_zero_for_a_first_vehicle_and_a_bounded_pattern_for_copies() {
        let mut row = [[7.0; CONTROL_CAP]; 6];
        blank::<f64>(&mut row, 2, 0, None);
        assert!(row.iter().flatten().all(|&x| x == 0.0));
        blank::<f64>(&mut row, 2, 2, None);
        let a = 2.0 * NUDGE;
        let expected = [[a, a], [-a, -a], [-a, a], [a, -a], [-a, a], [-a, -a]];
        assert_eq!(row, expected);
        blank::<f64>(&mut row, 1, 1, Some(&[0.004, 1.0]));
        assert_eq!(row[0], [0.002, 0.0], "half the limit, and nothing on an unused component");
        assert_eq!(row[1], [-0.002, 0.0]);
    }
}

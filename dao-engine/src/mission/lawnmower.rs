//! The lawnmower baseline: boustrophedon lanes over the target region, flown by a simple
//! feedback controller on each vehicle's own dynamics.
//!
//! **The pattern.** The target region is the bounding box of the cells with `t_j > 0`. Lanes
//! run along its longer side. Their spacing comes from the sensor: a cell at distance `d` from
//! a lane is measured with noise variance `r(d^2)`, and a pass halves its variance where
//! `r(d^2) = p_ref`; that `d` (the *reach*) is found by bisection for the first vehicle's
//! sensor, and lanes are `2 d` apart (at least one grid spacing, at most the region's width),
//! so every cell is within the reach of a lane. The reference variance is the prior's own
//! scale, `p_ref = sum_j t_j p0_j^2 / sum_j t_j p0_j` (the mean prior variance where the prior
//! variance is; for a uniform prior it is that value). The lanes are cut into contiguous
//! blocks, one per vehicle in order; each vehicle flies from its start to the nearer end of its
//! first lane, then along its lanes, turning at the ends. Its reference point moves along that
//! path at a constant speed chosen so that the pattern is flown once in the mission's `T`
//! steps (a vehicle with no lane holds its start).
//!
//! **The controllers** (gains for the time step `dt`):
//!
//! - point mass (`xdot' = -xdot + u` per axis): `u = v_ref + kp (p_ref - p) + kd (v_ref - v)`
//!   with `kp = 0.5`, `kd = 0.414` (the error then obeys `e'' + (1 + kd) e' + kp e = 0`:
//!   critically damped); the feed-forward `v_ref` holds the drag, so a straight lane is flown
//!   without lag when there is no current;
//! - unicycle (`(x, y, heading, speed)`, control `(acceleration, turn rate)`): the heading is
//!   steered towards a point two steps of travel ahead on the path (`turn = 0.5 wrap(th_ref -
//!   th) / dt`) and the speed to the reference speed plus `0.5` times the along-track error
//!   (`acceleration = 0.5 (v_cmd - v) / dt`).
//!
//! Every control is clipped to the vehicle's actuator limits, if it has any. Other linear
//! dynamics are not supported (an error names the vehicle). The lawnmower never replans: a lost
//! vehicle's lanes are left unflown. Its effort is the same `1/2 u^T Qu u` per executed control
//! as DAO's.

use dao_core::dynamics::{CONTROL_CAP, Control, State};
use dao_core::scenario::DynamicsSpec;
use dao_core::sensor::Sensor;

use crate::capacity::HostProblem;
use crate::error::{Error, Result};
use crate::format::scenario::HostScenario;

/// Position gain of the point-mass controller (1 / time²).
const KP: f64 = 0.5;
/// Velocity gain of the point-mass controller (1 / time): `(1 + KD)^2 = 4 KP`.
const KD: f64 = 0.414;
/// Heading gain of the unicycle controller (per step).
const K_HEADING: f64 = 0.5;
/// Speed gain of the unicycle controller (per step).
const K_SPEED: f64 = 0.5;
/// Along-track gain of the unicycle's speed command (1 / time).
const K_ALONG: f64 = 0.5;

/// How one vehicle is flown.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Kind {
    /// The paper's point mass with drag; state `(x, xdot, y, ydot)`.
    PointMass,
    /// The unicycle; state `(x, y, heading, speed)`.
    Unicycle,
}

/// One vehicle's path and controller.
#[derive(Debug, Clone)]
struct Track {
    kind: Kind,
    dt: f64,
    limits: Option<[f64; CONTROL_CAP]>,
    /// The path's corners (length units): start, lane ends.
    corners: Vec<[f64; 2]>,
    /// Arc length at each corner.
    lengths: Vec<f64>,
    /// Reference speed (length units per step).
    speed: f64,
}

/// The lawnmower of a scenario: the lanes and every vehicle's path and controller.
#[derive(Debug, Clone)]
pub struct Lawnmower {
    tracks: Vec<Track>,
    /// The lanes, each `[start, end]` (length units).
    pub lanes: Vec<[[f64; 2]; 2]>,
    /// The lane spacing (length units).
    pub spacing: f64,
    /// The sensor's reach `d`, `r(d^2) = p_ref` (length units).
    pub reach: f64,
    /// The reference variance `p_ref` (field units²).
    pub reference_variance: f64,
}

/// The distance `d >= 0` with `sensor.variance(d^2) = p`, by bisection up to `far` (0 when the
/// sensor is never that precise, `far` when it is everywhere).
pub fn reach(sensor: &Sensor<f64>, p: f64, far: f64) -> f64 {
    if sensor.variance(0.0) >= p {
        return 0.0;
    }
    if sensor.variance(far * far) <= p {
        return far;
    }
    let (mut lo, mut hi) = (0.0, far);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if sensor.variance(mid * mid) < p { lo = mid } else { hi = mid }
    }
    0.5 * (lo + hi)
}

impl Lawnmower {
    /// The pattern and controllers for `scenario` (loaded as `model`) over a mission of `steps`
    /// steps; `limits` are the actuator limits per vehicle.
    ///
    /// # Errors
    ///
    /// A vehicle with general linear dynamics (`vehicles[i].dynamics`), or no cell with `t > 0`.
    pub fn new(
        scenario: &HostScenario,
        model: &HostProblem<'_, f64>,
        limits: &[Option<[f64; CONTROL_CAP]>],
        steps: usize,
    ) -> Result<Self> {
        let (grid, field) = (model.grid(), model.field());
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        let (mut tp, mut tp2) = (0.0, 0.0);
        for j in 0..grid.cells() {
            let z = grid.position(j);
            let t = field.t.at(j, z).map_err(|e| Error::usage(format_args!("lawnmower: {e}")))?;
            if t > 0.0 {
                for a in 0..2 {
                    lo[a] = lo[a].min(z[a]);
                    hi[a] = hi[a].max(z[a]);
                }
                let p = field.p0.at(j, z).map_err(|e| Error::usage(format_args!("lawnmower: {e}")))?;
                tp += t * p;
                tp2 += t * p * p;
            }
        }
        if !lo[0].is_finite() {
            return Err(Error::usage("lawnmower: no cell has a target weight t > 0"));
        }
        let p_ref = if tp > 0.0 { tp2 / tp } else { 0.0 };
        let h = [grid.spacing()[0].abs(), grid.spacing()[1].abs()];
        // Lanes along the longer side; `along` is that axis, `across` the other.
        let (along, across) = if hi[0] - lo[0] >= hi[1] - lo[1] { (0, 1) } else { (1, 0) };
        let width = hi[across] - lo[across];
        let far = (hi[0] - lo[0]).hypot(hi[1] - lo[1]).max(h[0].max(h[1]));
        let sensor = model.fleet().first().map(|v| v.sensor);
        let reach = sensor.map_or(0.0, |s| reach(&s, p_ref, far));
        let spacing = (2.0 * reach).max(h[across]).min(width.max(h[across]));
        let count = ((width / spacing).ceil() as usize).max(1);
        let pitch = width / count as f64;
        let lanes: Vec<[[f64; 2]; 2]> = (0..count)
            .map(|i| {
                let c = if count == 1 && width == 0.0 { lo[across] } else { lo[across] + (i as f64 + 0.5) * pitch };
                let mut a = [0.0; 2];
                let mut b = [0.0; 2];
                a[along] = lo[along];
                b[along] = hi[along];
                a[across] = c;
                b[across] = c;
                [a, b]
            })
            .collect();
        let n = model.fleet().len();
        let mut tracks = Vec::with_capacity(n);
        for (i, v) in model.fleet().iter().enumerate() {
            let (kind, dt) = match scenario.vehicles.get(i).map(|s| &s.dynamics) {
                Some(DynamicsSpec::PointMass { dt }) => (Kind::PointMass, *dt),
                Some(DynamicsSpec::Unicycle { dt }) => (Kind::Unicycle, *dt),
                _ => {
                    return Err(Error::usage(format_args!(
                        "vehicles[{i}].dynamics: the lawnmower flies point-mass and unicycle vehicles only"
                    )));
                }
            };
            let start = v.dynamics.position(&v.initial);
            let mine = &lanes[i * count / n..(i + 1) * count / n];
            let mut corners = vec![start];
            let mut forward = mine.first().is_none_or(|l| dist(start, l[0]) <= dist(start, l[1]));
            for lane in mine {
                let (a, b) = if forward { (lane[0], lane[1]) } else { (lane[1], lane[0]) };
                corners.push(a);
                corners.push(b);
                forward = !forward;
            }
            let mut lengths = vec![0.0];
            for w in corners.windows(2) {
                let last = lengths.last().copied().unwrap_or(0.0);
                lengths.push(last + dist(w[0], w[1]));
            }
            let total = lengths.last().copied().unwrap_or(0.0);
            let speed = total / steps.max(1) as f64;
            tracks.push(Track { kind, dt, limits: limits.get(i).copied().flatten(), corners, lengths, speed });
        }
        Ok(Self { tracks, lanes, spacing, reach, reference_variance: p_ref })
    }

    /// The reference speed of vehicle `i` (length units per step).
    pub fn speed(&self, i: usize) -> f64 {
        self.tracks.get(i).map_or(0.0, |t| t.speed)
    }

    /// The control of vehicle `i` in state `q` at mission step `step` (zero for an unknown
    /// vehicle).
    pub fn control(&self, i: usize, step: usize, q: &State<f64>) -> Control<f64> {
        let Some(t) = self.tracks.get(i) else { return Control::zeros() };
        let s = t.speed * step as f64;
        let (p_ref, dir) = t.at(s);
        let v_ref = [dir[0] * t.speed / t.dt, dir[1] * t.speed / t.dt];
        let u = match t.kind {
            Kind::PointMass => {
                let (p, v) = ([q[0], q[2]], [q[1], q[3]]);
                let ux = v_ref[0] + KP * (p_ref[0] - p[0]) + KD * (v_ref[0] - v[0]);
                let uy = v_ref[1] + KP * (p_ref[1] - p[1]) + KD * (v_ref[1] - v[1]);
                [ux, uy]
            }
            Kind::Unicycle => {
                let p = [q[0], q[1]];
                let (ahead, _) = t.at(s + 2.0 * t.speed.max(1e-9));
                let heading = (ahead[1] - p[1]).atan2(ahead[0] - p[0]);
                let turn = K_HEADING * wrap(heading - q[2]) / t.dt;
                let along = (p_ref[0] - p[0]) * dir[0] + (p_ref[1] - p[1]) * dir[1];
                let command = t.speed / t.dt + K_ALONG * along;
                [K_SPEED * (command - q[3]) / t.dt, turn]
            }
        };
        let clip = |c: usize, x: f64| t.limits.map_or(x, |l| x.clamp(-l[c], l[c]));
        Control::new(clip(0, u[0]), clip(1, u[1]))
    }

    /// The path of vehicle `i` (its corners, length units).
    pub fn path(&self, i: usize) -> &[[f64; 2]] {
        self.tracks.get(i).map_or(&[], |t| &t.corners)
    }
}

impl Track {
    /// The point at arc length `s` (clamped to the path) and the unit direction there (zero
    /// past the end or on an empty path).
    fn at(&self, s: f64) -> ([f64; 2], [f64; 2]) {
        let last = self.corners.last().copied().unwrap_or([0.0; 2]);
        for (k, w) in self.corners.windows(2).enumerate() {
            let (l0, l1) = (self.lengths[k], self.lengths[k + 1]);
            if s < l1 && l1 > l0 {
                let f = ((s - l0) / (l1 - l0)).clamp(0.0, 1.0);
                let d = [w[1][0] - w[0][0], w[1][1] - w[0][1]];
                let len = l1 - l0;
                return ([w[0][0] + f * d[0], w[0][1] + f * d[1]], [d[0] / len, d[1] / len]);
            }
        }
        (last, [0.0; 2])
    }
}

/// Euclidean distance.
fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

/// An angle wrapped to `(-pi, pi]`.
fn wrap(a: f64) -> f64 {
    let tau = std::f64::consts::TAU;
    let w = a.rem_euclid(tau);
    if w > std::f64::consts::PI { w - tau } else { w }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_reach_halves_the_variance() {
        let camera = Sensor::camera(0.1, 0.001);
        let d = reach(&camera, 1.0, 100.0);
        // beta/2 (d^2 + eps) = 1: d^2 = 20 - 0.001.
        assert!((d * d - 19.999).abs() < 1e-9, "{d}");
        assert_eq!(reach(&camera, 1e-9, 100.0), 0.0);
        assert_eq!(reach(&camera, 1e9, 100.0), 100.0);
    }

    #[test]
    fn the_path_is_followed_at_its_speed() {
        let t = Track {
            kind: Kind::PointMass,
            dt: 1.0,
            limits: None,
            corners: vec![[0.0, 0.0], [10.0, 0.0], [10.0, 5.0]],
            lengths: vec![0.0, 10.0, 15.0],
            speed: 1.0,
        };
        assert_eq!(t.at(4.0), ([4.0, 0.0], [1.0, 0.0]));
        assert_eq!(t.at(12.0), ([10.0, 2.0], [0.0, 1.0]));
        assert_eq!(t.at(99.0), ([10.0, 5.0], [0.0, 0.0]));
        assert!((wrap(3.0 * std::f64::consts::PI) - std::f64::consts::PI).abs() < 1e-12);
        assert!((wrap(-0.5) + 0.5).abs() < 1e-15);
    }
}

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
//! path at the constant speed `passes * L / T` length units per step, `L` being the path's
//! length, `T` the mission's steps and `passes > 0` the effort knob (`--lawnmower-passes`): at
//! step `s` the reference is at arc length `s passes L / T`. With `passes = 1` the pattern is
//! flown once in the mission; with `passes < 1` only its front part, the first `passes L` of
//! arc length, is flown, more slowly. With `passes > 1` the lanes are flown back and forth: let
//! `a` be the arc length where the first lane starts (the transit from the start, flown once)
//! and `W = L - a` the length of the lanes; an arc length `s > L` is flown at `a + m` in the
//! forward direction if `m = (s - a) mod 2W <= W`, and at `a + 2W - m` in reverse otherwise
//! (a triangle wave over `[a, L]`). Arc lengths past the end are held at the end when
//! `passes <= 1` (only the unicycle's look-ahead point goes there) or `W = 0`. A vehicle with
//! no lane holds its start. Since the point mass's feed-forward holds the drag at the
//! reference speed, its effort grows roughly as `passes^2` (a little faster past one pass: the
//! reversals at the lanes' ends cost extra).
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
//! dynamics are not supported (an error names the vehicle). The same path-and-controller code
//! flies the greedy baseline's vehicles towards their goals ([`crate::mission::greedy`]). The
//! lawnmower never replans: a lost vehicle's lanes are left unflown. Its effort is the same
//! `1/2 u^T Qu u` per executed control as DAO's.

use dao_core::dynamics::{CONTROL_CAP, Control, State};
use dao_core::error::Short;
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

/// One vehicle's path, the reference point moving along it, and the feedback law that makes
/// the vehicle follow that point (the lawnmower's and the greedy baseline's).
#[derive(Debug, Clone)]
pub(crate) struct Track {
    kind: Kind,
    dt: f64,
    limits: Option<[f64; CONTROL_CAP]>,
    /// The path's corners (length units): start, then the points it runs through.
    corners: Vec<[f64; 2]>,
    /// Arc length at each corner (length units), `lengths[0] = 0`.
    lengths: Vec<f64>,
    /// Reference speed (length units per step).
    speed: f64,
    /// `Some(a)`: arc lengths past the end fold back over `[a, end]` (a triangle wave);
    /// `None`: they are held at the end.
    fold: Option<f64>,
}

impl Track {
    /// The track of vehicle `i` of `scenario`, holding `start` (length units) until it is given
    /// a path; `limits` are its actuator limits, `who` names the baseline in the error.
    ///
    /// # Errors
    ///
    /// A vehicle that is neither a point mass nor a unicycle (`vehicles[i].dynamics`).
    pub(crate) fn new(
        scenario: &HostScenario,
        i: usize,
        limits: Option<[f64; CONTROL_CAP]>,
        start: [f64; 2],
        who: &str,
    ) -> Result<Self> {
        let (kind, dt) = match scenario.vehicles.get(i).map(|s| &s.dynamics) {
            Some(DynamicsSpec::PointMass { dt }) => (Kind::PointMass, *dt),
            Some(DynamicsSpec::Unicycle { dt }) => (Kind::Unicycle, *dt),
            _ => {
                return Err(Error::usage(format_args!(
                    "vehicles[{i}].dynamics: the {who} flies point-mass and unicycle vehicles only"
                )));
            }
        };
        Ok(Self { kind, dt, limits, corners: vec![start], lengths: vec![0.0], speed: 0.0, fold: None })
    }

    /// Replaces the path by `corners` (length units, at least one), flown from its first corner
    /// at `speed` (length units per step) from relative step 0, past the end as `fold` says.
    pub(crate) fn fly(&mut self, corners: Vec<[f64; 2]>, speed: f64, fold: Option<f64>) {
        let mut lengths = vec![0.0];
        for w in corners.windows(2) {
            let last = lengths.last().copied().unwrap_or(0.0);
            lengths.push(last + dist(w[0], w[1]));
        }
        self.corners = corners;
        self.lengths = lengths;
        self.speed = speed;
        self.fold = fold;
    }

    /// The path's length (length units).
    fn total(&self) -> f64 {
        self.lengths.last().copied().unwrap_or(0.0)
    }

    /// The reference point at `step` steps after the path began and its unit direction of
    /// travel (zero while it holds).
    pub(crate) fn reference(&self, step: usize) -> ([f64; 2], [f64; 2]) {
        self.folded(self.speed * step as f64)
    }

    /// The control of the vehicle in state `q`, `step` steps after its path began.
    pub(crate) fn control(&self, step: usize, q: &State<f64>) -> Control<f64> {
        let (p_ref, dir) = self.reference(step);
        let v_ref = [dir[0] * self.speed / self.dt, dir[1] * self.speed / self.dt];
        let u = match self.kind {
            Kind::PointMass => {
                let (p, v) = ([q[0], q[2]], [q[1], q[3]]);
                let ux = v_ref[0] + KP * (p_ref[0] - p[0]) + KD * (v_ref[0] - v[0]);
                let uy = v_ref[1] + KP * (p_ref[1] - p[1]) + KD * (v_ref[1] - v[1]);
                [ux, uy]
            }
            Kind::Unicycle => {
                let p = [q[0], q[1]];
                let s = self.speed * step as f64;
                let (ahead, _) = self.folded(s + 2.0 * self.speed.max(1e-9));
                let heading = (ahead[1] - p[1]).atan2(ahead[0] - p[0]);
                let turn = K_HEADING * wrap(heading - q[2]) / self.dt;
                let along = (p_ref[0] - p[0]) * dir[0] + (p_ref[1] - p[1]) * dir[1];
                let command = self.speed / self.dt + K_ALONG * along;
                [K_SPEED * (command - q[3]) / self.dt, turn]
            }
        };
        let clip = |c: usize, x: f64| self.limits.map_or(x, |l| x.clamp(-l[c], l[c]));
        Control::new(clip(0, u[0]), clip(1, u[1]))
    }

    /// [`Self::at`] after folding arc lengths past the end back over `[a, end]` when
    /// `fold = Some(a)` (the direction is reversed on the way back).
    fn folded(&self, s: f64) -> ([f64; 2], [f64; 2]) {
        let total = self.total();
        match self.fold {
            Some(a) if s > total && total > a => {
                let lanes = total - a;
                let m = (s - a).rem_euclid(2.0 * lanes);
                if m <= lanes {
                    self.at(a + m)
                } else {
                    let (p, d) = self.at(a + 2.0 * lanes - m);
                    (p, [-d[0], -d[1]])
                }
            }
            _ => self.at(s),
        }
    }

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
    /// steps, the pattern flown `passes` times (see the module doc: `passes = 1` flies it once,
    /// fractions fly its front part, more folds the lanes back and forth); `limits` are the
    /// actuator limits per vehicle.
    ///
    /// # Errors
    ///
    /// `passes` not finite and `> 0` (`--lawnmower-passes`), a vehicle with general linear
    /// dynamics (`vehicles[i].dynamics`), or no cell with `t > 0`; the last two name `who` as
    /// the strategy that needs the pattern (`"lawnmower"`, or `"greedy baseline"` for its unit
    /// of speed).
    pub fn new(
        scenario: &HostScenario,
        model: &HostProblem<'_, f64>,
        limits: &[Option<[f64; CONTROL_CAP]>],
        (steps, passes): (usize, f64),
        who: &str,
    ) -> Result<Self> {
        if !(passes.is_finite() && passes > 0.0) {
            let why = format_args!("must be a finite number > 0, got {}", Short(passes));
            return Err(Error::input("--lawnmower-passes", why));
        }
        let (grid, field) = (model.grid(), model.field());
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        let (mut tp, mut tp2) = (0.0, 0.0);
        for j in 0..grid.cells() {
            let z = grid.position(j);
            let t = field.t.at(j, z).map_err(|e| Error::usage(format_args!("{who}: {e}")))?;
            if t > 0.0 {
                for a in 0..2 {
                    lo[a] = lo[a].min(z[a]);
                    hi[a] = hi[a].max(z[a]);
                }
                let p = field.p0.at(j, z).map_err(|e| Error::usage(format_args!("{who}: {e}")))?;
                tp += t * p;
                tp2 += t * p * p;
            }
        }
        if !lo[0].is_finite() {
            return Err(Error::usage(format_args!("{who}: no cell has a target weight t > 0")));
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
            let start = v.dynamics.position(&v.initial);
            let mut track = Track::new(scenario, i, limits.get(i).copied().flatten(), start, who)?;
            let mine = &lanes[i * count / n..(i + 1) * count / n];
            let mut corners = vec![start];
            let mut forward = mine.first().is_none_or(|l| dist(start, l[0]) <= dist(start, l[1]));
            for lane in mine {
                let (a, b) = if forward { (lane[0], lane[1]) } else { (lane[1], lane[0]) };
                corners.push(a);
                corners.push(b);
                forward = !forward;
            }
            track.fly(corners, 0.0, None);
            // `passes = 1` multiplies by exactly one: the speed of a single pass, bit for bit.
            track.speed = passes * track.total() / steps.max(1) as f64;
            track.fold = if passes > 1.0 { track.lengths.get(1).copied() } else { None };
            tracks.push(track);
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
        self.tracks.get(i).map_or_else(Control::zeros, |t| t.control(step, q))
    }

    /// The path of vehicle `i` (its corners, length units).
    pub fn path(&self, i: usize) -> &[[f64; 2]] {
        self.tracks.get(i).map_or(&[], |t| &t.corners)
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
pub(crate) mod tests {
    use super::*;
    use crate::capacity::{Grown, HostControls, HostLoaded};
    use crate::mission::metrics::effort;

    /// A scenario on an `nx x ny` grid of unit spacing from the origin (uniform `a = 1`,
    /// `w = 0`, `p0 = 1`, `t = 1`), with one vehicle per `(dynamics, start)` (`point_mass`,
    /// `unicycle` or `linear`, at rest), every one carrying `sensor` (its JSON); the scenario
    /// and its postcard bytes.
    pub(crate) fn world(nx: usize, ny: usize, sensor: &str, vehicles: &[(&str, [f64; 2])]) -> (HostScenario, Vec<u8>) {
        let vehicles: Vec<String> = vehicles
            .iter()
            .map(|(kind, [x, y])| {
                let (dynamics, initial) = match *kind {
                    "point_mass" => (r#"{"point_mass": {"dt": 1.0}}"#.to_string(), format!("[{x}, 0.0, {y}, 0.0]")),
                    "unicycle" => (r#"{"unicycle": {"dt": 1.0}}"#.to_string(), format!("[{x}, {y}, 0.0, 0.0]")),
                    _ => (
                        r#"{"linear": {"state_dim": 2, "control_dim": 2, "f": [1.0, 0.0, 0.0, 1.0],
                            "g": [1.0, 0.0, 0.0, 1.0], "position": [0, 1]}}"#
                            .to_string(),
                        format!("[{x}, {y}]"),
                    ),
                };
                format!(
                    r#"{{"dynamics": {dynamics}, "sensor": {sensor}, "initial": {initial},
                        "control_weight": [1.0, 0.0, 0.0, 1.0], "control_limits": null, "controls": []}}"#
                )
            })
            .collect();
        let text = format!(
            r#"{{"version": 1,
                "grid": {{"nx": {nx}, "ny": {ny}, "origin": [0.0, 0.0], "spacing": [1.0, 1.0]}},
                "field": {{"a": {{"uniform": 1.0}}, "w": {{"uniform": 0.0}}, "p0": {{"uniform": 1.0}},
                          "t": {{"uniform": 1.0}}}},
                "horizon": {{"steps": 4, "forecast": 4}},
                "vehicles": [{}],
                "optimizer": {{"method": "lbfgs", "max_iterations": 10, "max_evaluations": 20,
                              "gradient_tolerance": 0.0, "relative_gradient_tolerance": 1e-6,
                              "relative_decrease": 1e-9}}}}"#,
            vehicles.join(", ")
        );
        let scenario = crate::format::scenario::from_json(&text).unwrap();
        let bytes = crate::format::scenario::to_postcard(&scenario).unwrap();
        (scenario, bytes)
    }

    /// The `f64` problem of postcard `bytes`.
    pub(crate) fn loaded(bytes: &[u8]) -> HostLoaded<'_, f64> {
        let mut controls = Box::new(HostControls::<f64>::empty());
        dao_core::scenario::load::<f64, Grown>(bytes, &mut controls).unwrap()
    }

    /// The camera of the paper's narrow case, as scenario JSON.
    pub(crate) const CAMERA: &str = r#"{"camera": {"beta": 0.1, "eps": 0.001}}"#;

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
            fold: None,
        };
        assert_eq!(t.at(4.0), ([4.0, 0.0], [1.0, 0.0]));
        assert_eq!(t.at(12.0), ([10.0, 2.0], [0.0, 1.0]));
        assert_eq!(t.at(99.0), ([10.0, 5.0], [0.0, 0.0]));
        assert_eq!(t.folded(99.0), t.at(99.0));
        assert!((wrap(3.0 * std::f64::consts::PI) - std::f64::consts::PI).abs() < 1e-12);
        assert!((wrap(-0.5) + 0.5).abs() < 1e-15);
    }

    /// Past the end, the lanes (from arc length 2 on) are flown back in reverse, then forth
    /// again; the transit is not repeated.
    #[test]
    fn passes_fold_the_lanes_as_a_triangle_wave() {
        let mut t = Track::new(&world(3, 3, CAMERA, &[("point_mass", [0.0; 2])]).0, 0, None, [0.0; 2], "x").unwrap();
        // Transit (0,0)-(0,2), then lanes (0,2)-(10,2)-(10,4)-(0,4): arc lengths 0, 2, 12, 14, 24.
        t.fly(vec![[0.0, 0.0], [0.0, 2.0], [10.0, 2.0], [10.0, 4.0], [0.0, 4.0]], 1.0, Some(2.0));
        assert_eq!(t.lengths, [0.0, 2.0, 12.0, 14.0, 24.0]);
        assert_eq!(t.folded(20.0), t.at(20.0));
        // 3 past the end: back at arc length 21, on the last lane, heading the other way.
        assert_eq!(t.folded(27.0), ([3.0, 4.0], [1.0, 0.0]));
        // Back along the whole lane part (22) reaches the first lane's start, then forth again.
        assert_eq!(t.folded(46.0), ([0.0, 2.0], [1.0, 0.0]));
        assert_eq!(t.folded(51.0), ([5.0, 2.0], [1.0, 0.0]));
        assert_eq!(t.folded(46.0 + 22.0 + 3.0), t.folded(27.0));
        assert_eq!(t.reference(27), t.folded(27.0));
        t.fold = None;
        assert_eq!(t.folded(27.0), ([0.0, 4.0], [0.0, 0.0]));
    }

    #[test]
    fn passes_must_be_finite_and_positive() {
        let (scenario, bytes) = world(11, 11, CAMERA, &[("point_mass", [0.0; 2])]);
        let m = loaded(&bytes);
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let e = Lawnmower::new(&scenario, &m.problem, &[None], (100, bad), "lawnmower").unwrap_err().to_string();
            assert!(e.starts_with("--lawnmower-passes: must be a finite number > 0, got"), "{e}");
            assert!(e.contains(&format!("{bad}")), "{e}");
        }
        let (scenario, bytes) = world(11, 11, CAMERA, &[("point_mass", [0.0; 2]), ("linear", [0.0; 2])]);
        let m = loaded(&bytes);
        let e = Lawnmower::new(&scenario, &m.problem, &[None, None], (100, 1.0), "lawnmower").unwrap_err().to_string();
        assert_eq!(e, "vehicles[1].dynamics: the lawnmower flies point-mass and unicycle vehicles only");
        let e = Lawnmower::new(&scenario, &m.problem, &[None, None], (100, 1.0), "greedy baseline").unwrap_err();
        assert_eq!(
            e.to_string(),
            "vehicles[1].dynamics: the greedy baseline flies point-mass and unicycle vehicles only"
        );
    }

    /// `passes = 1` is the single pass of before: the reference at arc length `s L / T` along
    /// the corners, tracked by the point-mass law, bit for bit.
    #[test]
    fn one_pass_is_the_pattern_flown_once() {
        let (scenario, bytes) = world(21, 11, CAMERA, &[("point_mass", [3.0, 1.0])]);
        let m = loaded(&bytes);
        let steps = 37;
        let l = Lawnmower::new(&scenario, &m.problem, &[None], (steps, 1.0), "lawnmower").unwrap();
        let c = l.path(0).to_vec();
        assert!(c.len() >= 3, "{c:?}");
        let mut lengths = vec![0.0];
        for w in c.windows(2) {
            lengths.push(lengths[lengths.len() - 1] + (w[0][0] - w[1][0]).hypot(w[0][1] - w[1][1]));
        }
        let speed = lengths[lengths.len() - 1] / steps as f64;
        assert_eq!(l.speed(0).to_bits(), speed.to_bits());
        let v = &m.problem.fleet()[0];
        let mut q = v.initial;
        for step in 0..steps + 5 {
            let s = speed * step as f64;
            let k = (0..c.len() - 1).find(|&k| s < lengths[k + 1] && lengths[k + 1] > lengths[k]);
            let (p, d) = match k {
                Some(k) => {
                    let (l0, l1) = (lengths[k], lengths[k + 1]);
                    let f = ((s - l0) / (l1 - l0)).clamp(0.0, 1.0);
                    let d = [c[k + 1][0] - c[k][0], c[k + 1][1] - c[k][1]];
                    ([c[k][0] + f * d[0], c[k][1] + f * d[1]], [d[0] / (l1 - l0), d[1] / (l1 - l0)])
                }
                None => (c[c.len() - 1], [0.0; 2]),
            };
            let vr = [d[0] * speed, d[1] * speed];
            let ux = vr[0] + KP * (p[0] - q[0]) + KD * (vr[0] - q[1]);
            let uy = vr[1] + KP * (p[1] - q[2]) + KD * (vr[1] - q[3]);
            let u = l.control(0, step, &q);
            assert_eq!((u[0].to_bits(), u[1].to_bits()), (ux.to_bits(), uy.to_bits()), "step {step}");
            q = v.dynamics.step(&q, &u);
        }
    }

    /// The point mass's effort over the mission against the number of passes: the
    /// feed-forward holds the drag at the reference speed, so it grows about as `passes^2`.
    #[test]
    fn effort_grows_about_as_the_square_of_the_passes() {
        let (scenario, bytes) = world(41, 21, CAMERA, &[("point_mass", [0.0, 0.0])]);
        let m = loaded(&bytes);
        let v = &m.problem.fleet()[0];
        let steps = 400;
        let spent = |passes: f64| {
            let l = Lawnmower::new(&scenario, &m.problem, &[None], (steps, passes), "lawnmower").unwrap();
            let mut q = v.initial;
            let mut e = 0.0;
            for step in 0..steps {
                let u = l.control(0, step, &q);
                e += effort(&v.control_weight, &u);
                q = v.dynamics.step(&q, &u);
            }
            e
        };
        let one = spent(1.0);
        for passes in [0.5, 2.0, 3.0] {
            let ratio = spent(passes) / one;
            // Measured: 0.246, 4.35 and 10.3 (the reversals at the lanes' ends add a little).
            assert!((ratio / (passes * passes) - 1.0).abs() < 0.2, "passes {passes}: effort ratio {ratio}");
        }
    }
}

//! The greedy information baseline: each vehicle repeatedly heads for the nearby point where one
//! measurement would remove the most target-weighted variance, the standard myopic baseline of
//! informative path planning. It looks one measurement ahead, where DAO plans a whole horizon of
//! controls; comparing the two shows what the planning buys.
//!
//! **The rule.** At mission step 0, every `every` steps after, and whenever a flying vehicle has
//! no goal yet, the flying vehicles choose new goals, one after the other in scenario order
//! (lost ones are skipped). A vehicle at position `x0` considers 33 candidates, in this order:
//! `x0` itself, then the 16 points `x0 + R (cos θ_k, sin θ_k)` with `θ_k = 2 π k / 16`,
//! `k = 0..16`, on the outer ring `R = lookahead * speed` (as far as it travels in `lookahead`
//! steps), then the same 16 directions on the inner ring `R / 2`; every candidate is clamped to
//! the grid's extent (`[origin, origin + (n - 1) spacing]` per axis). A candidate `x` scores the
//! target-weighted variance that one measurement there by the vehicle's own sensor would remove
//! under the filter's diagonal (per-cell) Kalman update,
//!
//! `g(x) = sum_j t_j (p_j - p_j r_j / (p_j + r_j)) = sum_j t_j p_j^2 / (p_j + r_j)`,
//! `r_j = r(|x - z_j|^2)`,
//!
//! with `p_j` the filter's present variance of cell `j` and `t_j` the target weight (computed in
//! the second, equal form, which stays finite where a probe's `r_j` overflows). The vehicle's goal
//! is the candidate of the highest score, the first in the order above on a tie (so with nothing
//! to gain it stays where it is). Before the next vehicle chooses, its goal's update
//! `p_j <- p_j r_j / (p_j + r_j)` is applied to a working copy of `p`, so that two vehicles do
//! not chase the same cells.
//!
//! **The flight.** Between choices, a vehicle's reference point starts where the vehicle was when
//! it chose and moves in a straight line towards its goal at `speed` length units per step, then
//! holds at the goal. The vehicle tracks it with the lawnmower's controller
//! ([`crate::mission::lawnmower`], the same code: point mass and unicycle only, clipped to the
//! actuator limits); a unicycle cannot hover, so it keeps its reference speed and circles near
//! a goal it has reached, as the lawnmower's does at the end of its path. The baseline is
//! computed in `f64`.

use dao_core::dynamics::{CONTROL_CAP, Control, Dynamics, State};
use dao_core::error::Short;
use dao_core::sensor::Sensor;

use crate::capacity::HostProblem;
use crate::error::{Error, Result};
use crate::format::scenario::HostScenario;
use crate::mission::lawnmower::Track;

/// Directions per ring of candidates.
const DIRECTIONS: usize = 16;

/// The greedy baseline's settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GreedySettings {
    /// Speed of the reference point towards the goal (length units per step, finite, `> 0`).
    pub speed: f64,
    /// Steps between choices of goals (`>= 1`).
    pub every: usize,
    /// Steps of travel that set the outer ring of candidates, `lookahead * speed` length units
    /// from the vehicle (`>= 1`).
    pub lookahead: usize,
}

/// One vehicle of the greedy baseline.
#[derive(Debug, Clone)]
struct Seeker {
    /// Its dynamics (where its position is in its state).
    dynamics: Dynamics<f64>,
    /// Its sensor, which scores its candidates.
    sensor: Sensor<f64>,
    /// Its reference path (from where it chose to its goal) and controller.
    track: Track,
    /// Its present goal (length units), if it has chosen one and is not lost.
    goal: Option<[f64; 2]>,
    /// The mission step at which it chose that goal.
    chosen: usize,
}

/// The greedy information baseline of a scenario: every vehicle's goal, path and controller.
#[derive(Debug, Clone)]
pub struct Greedy {
    settings: GreedySettings,
    /// Cell positions `z_j` (length units), `grid.cells()` of them.
    cells: Vec<[f64; 2]>,
    /// Target weights `t_j`, one per cell.
    targets: Vec<f64>,
    /// The grid's extent, lowest and highest cell position per axis (length units).
    extent: [[f64; 2]; 2],
    vehicles: Vec<Seeker>,
}

impl Greedy {
    /// The baseline for `scenario` (loaded as `model`) with `settings`; `limits` are the
    /// actuator limits per vehicle (as the lawnmower's). Every vehicle holds its start until
    /// the first call of [`Self::controls`] chooses its goal.
    ///
    /// # Errors
    ///
    /// `speed` not finite and `> 0` (`--greedy-speeds`), `every = 0` (`--replan-every`, which
    /// sets it), `lookahead = 0` (`--replan-every`) or `lookahead * speed` not finite
    /// (`--greedy-speeds`), a vehicle that
    /// is neither a point mass nor a unicycle (`vehicles[i].dynamics`), or target weights that
    /// cannot be read.
    pub fn new(
        scenario: &HostScenario,
        model: &HostProblem<'_, f64>,
        limits: &[Option<[f64; CONTROL_CAP]>],
        settings: GreedySettings,
    ) -> Result<Self> {
        let GreedySettings { speed, every, lookahead } = settings;
        if !(speed.is_finite() && speed > 0.0) {
            let why = format_args!("must be a finite speed > 0 (length units per step), got {}", Short(speed));
            return Err(Error::input("--greedy-speeds", why));
        }
        if every == 0 {
            return Err(Error::input("--replan-every", "must be >= 1, got 0"));
        }
        if lookahead == 0 {
            return Err(Error::input("--replan-every", "must be >= 1, got 0 (the greedy look-ahead)"));
        }
        if !(lookahead as f64 * speed).is_finite() {
            let why = format_args!("{lookahead} steps at speed {} is not a finite distance", Short(speed));
            return Err(Error::input("--greedy-speeds", why));
        }
        let (grid, field) = (model.grid(), model.field());
        let cells: Vec<[f64; 2]> = (0..grid.cells()).map(|j| grid.position(j)).collect();
        let targets = cells
            .iter()
            .enumerate()
            .map(|(j, z)| field.t.at(j, *z).map_err(|e| Error::usage(format_args!("greedy baseline: {e}"))))
            .collect::<Result<Vec<f64>>>()?;
        let (o, h) = (grid.origin(), grid.spacing());
        let far = [o[0] + grid.nx().saturating_sub(1) as f64 * h[0], o[1] + grid.ny().saturating_sub(1) as f64 * h[1]];
        let extent = [[o[0].min(far[0]), o[1].min(far[1])], [o[0].max(far[0]), o[1].max(far[1])]];
        let mut vehicles = Vec::with_capacity(model.fleet().len());
        for (i, v) in model.fleet().iter().enumerate() {
            let start = v.dynamics.position(&v.initial);
            let track = Track::new(scenario, i, limits.get(i).copied().flatten(), start, "greedy baseline")?;
            vehicles.push(Seeker { dynamics: v.dynamics, sensor: v.sensor, track, goal: None, chosen: 0 });
        }
        Ok(Self { settings, cells, targets, extent, vehicles })
    }

    /// The controls of every vehicle of the scenario at mission step `step`, choosing new goals
    /// first when due (see the module doc); `None` for a lost vehicle. `states` holds the
    /// vehicles' actual states (one per vehicle of the scenario), `lost[i]` whether vehicle `i`
    /// is lost (a missing entry counts as lost), and `variance` the filter's present variance
    /// per cell (field units², `grid.cells()` values in the grid's cell order).
    ///
    /// # Errors
    ///
    /// `variance` or `states` of the wrong length (an internal error: a bug of the caller).
    pub fn controls(
        &mut self,
        step: usize,
        states: &[State<f64>],
        lost: &[bool],
        variance: &[f64],
    ) -> Result<Vec<Option<Control<f64>>>> {
        if variance.len() != self.cells.len() {
            return Err(Error::internal(format_args!(
                "greedy baseline: the variance has {} values, the grid {} cells",
                variance.len(),
                self.cells.len()
            )));
        }
        if states.len() != self.vehicles.len() {
            return Err(Error::internal(format_args!(
                "greedy baseline: {} vehicle states for {} vehicles",
                states.len(),
                self.vehicles.len()
            )));
        }
        let flying = |i: usize| !lost.get(i).copied().unwrap_or(true);
        for (i, v) in self.vehicles.iter_mut().enumerate() {
            if !flying(i) {
                v.goal = None;
            }
        }
        let waiting = self.vehicles.iter().enumerate().any(|(i, v)| flying(i) && v.goal.is_none());
        if step.is_multiple_of(self.settings.every) || waiting {
            let mut p = variance.to_vec();
            for (i, q) in states.iter().enumerate() {
                if flying(i) {
                    self.choose(i, step, q, &mut p);
                }
            }
        }
        Ok(self
            .vehicles
            .iter()
            .zip(states)
            .enumerate()
            .map(|(i, (v, q))| flying(i).then(|| v.track.control(step.saturating_sub(v.chosen), q)))
            .collect())
    }

    /// The present goal of vehicle `i` (length units): `None` before its first choice, once it is
    /// lost, or for an unknown vehicle.
    pub fn goal(&self, i: usize) -> Option<[f64; 2]> {
        self.vehicles.get(i).and_then(|v| v.goal)
    }

    /// Vehicle `i`, in state `q` at `step`, chooses its goal against the working variance `p`,
    /// which then takes the update of a measurement at that goal.
    fn choose(&mut self, i: usize, step: usize, q: &State<f64>, p: &mut [f64]) {
        let Some(v) = self.vehicles.get(i) else { return };
        let (sensor, x0) = (v.sensor, v.dynamics.position(q));
        let mut best = (f64::NEG_INFINITY, self.clamp(x0));
        for x in self.candidates(x0) {
            let score = self.gain(&sensor, x, p);
            if score > best.0 {
                best = (score, x);
            }
        }
        let goal = best.1;
        for (z, pj) in self.cells.iter().zip(p.iter_mut()) {
            *pj -= reduction(*pj, sensor.variance(d2(goal, *z)));
        }
        let speed = self.settings.speed;
        if let Some(v) = self.vehicles.get_mut(i) {
            v.track.fly(vec![x0, goal], speed, None);
            v.goal = Some(goal);
            v.chosen = step;
        }
    }

    /// The candidates of a vehicle at `x0`, in the order of the module doc, clamped to the grid.
    fn candidates(&self, x0: [f64; 2]) -> Vec<[f64; 2]> {
        let outer = self.settings.lookahead as f64 * self.settings.speed;
        let mut out = Vec::with_capacity(1 + 2 * DIRECTIONS);
        out.push(self.clamp(x0));
        for radius in [outer, 0.5 * outer] {
            for k in 0..DIRECTIONS {
                let (s, c) = (std::f64::consts::TAU * k as f64 / DIRECTIONS as f64).sin_cos();
                out.push(self.clamp([x0[0] + radius * c, x0[1] + radius * s]));
            }
        }
        out
    }

    /// `x` clamped to the grid's extent.
    fn clamp(&self, x: [f64; 2]) -> [f64; 2] {
        let [lo, hi] = self.extent;
        [x[0].clamp(lo[0], hi[0]), x[1].clamp(lo[1], hi[1])]
    }

    /// The score `g(x)` of one measurement by `sensor` at `x` against the variance `p`.
    fn gain(&self, sensor: &Sensor<f64>, x: [f64; 2], p: &[f64]) -> f64 {
        let mut sum = 0.0;
        for ((z, t), pj) in self.cells.iter().zip(&self.targets).zip(p) {
            if *t != 0.0 {
                sum += t * reduction(*pj, sensor.variance(d2(x, *z)));
            }
        }
        sum
    }
}

/// The variance a measurement of noise variance `r` removes from a cell of variance `p`,
/// `p - p r / (p + r) = p^2 / (p + r)` (0 when `p + r` is not positive).
fn reduction(p: f64, r: f64) -> f64 {
    let s = p + r;
    if s > 0.0 { p * p / s } else { 0.0 }
}

/// Squared distance.
fn d2(a: [f64; 2], b: [f64; 2]) -> f64 {
    let (dx, dy) = (a[0] - b[0], a[1] - b[1]);
    dx * dx + dy * dy
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mission::lawnmower::tests::{CAMERA, loaded, world};

    /// A short-range probe: cells more than a few units away barely count.
    const PROBE: &str = r#"{"probe": {"r0": 0.01, "sigma": 1.0}}"#;

    fn settings(speed: f64, every: usize, lookahead: usize) -> GreedySettings {
        GreedySettings { speed, every, lookahead }
    }

    /// The index of the cell at integer position `(x, y)` of a grid `nx` wide.
    fn cell(nx: usize, x: usize, y: usize) -> usize {
        y * nx + x
    }

    /// One hot cell in a flat map: the goal is the candidate nearest to it, and that is the
    /// best of a brute-force scoring of the 33 candidates written out here.
    #[test]
    fn the_goal_is_the_candidate_nearest_a_hot_cell() {
        let n = 21;
        let (scenario, bytes) = world(n, n, PROBE, &[("point_mass", [10.0, 10.0])]);
        let m = loaded(&bytes);
        let mut g = Greedy::new(&scenario, &m.problem, &[None], settings(1.0, 5, 4)).unwrap();
        let mut p = vec![0.1; n * n];
        let hot = [14.0, 12.0];
        p[cell(n, 14, 12)] = 10.0;
        let x0 = [10.0, 10.0];
        // Present position, the ring of radius 4, the ring of radius 2 (all inside the grid).
        let mut candidates = vec![x0];
        for radius in [4.0, 2.0] {
            for k in 0..16 {
                let a = std::f64::consts::PI * k as f64 / 8.0;
                candidates.push([x0[0] + radius * a.cos(), x0[1] + radius * a.sin()]);
            }
        }
        let score = |x: [f64; 2]| -> f64 {
            (0..n * n)
                .map(|j| {
                    let z = [(j % n) as f64, (j / n) as f64];
                    let r = 0.01 * (((x[0] - z[0]).powi(2) + (x[1] - z[1]).powi(2)) / 2.0).exp();
                    p[j] - p[j] * r / (p[j] + r)
                })
                .sum()
        };
        let scores: Vec<f64> = candidates.iter().map(|x| score(*x)).collect();
        let best = (0..candidates.len()).fold(0, |b, k| if scores[k] > scores[b] { k } else { b });
        let dist = |x: [f64; 2]| (x[0] - hot[0]).hypot(x[1] - hot[1]);
        let nearest =
            (0..candidates.len()).fold(0, |b, k| if dist(candidates[k]) < dist(candidates[b]) { k } else { b });
        // The outer ring at 22.5 degrees, about 0.56 from the hot cell.
        assert_eq!((best, nearest), (2, 2), "{scores:?}");
        let states = [m.problem.fleet()[0].initial];
        g.controls(0, &states, &[false], &p).unwrap();
        let goal = g.goal(0).unwrap();
        let want = candidates[best];
        assert!((goal[0] - want[0]).abs() < 1e-12 && (goal[1] - want[1]).abs() < 1e-12, "{goal:?} {want:?}");

        // Near a corner, the candidates are clamped to the grid: the outer ring's point at 225
        // degrees, (-0.83, -0.83), becomes the corner, where the hot cell is.
        let (scenario, bytes) = world(n, n, PROBE, &[("point_mass", [2.0, 2.0])]);
        let m = loaded(&bytes);
        let mut g = Greedy::new(&scenario, &m.problem, &[None], settings(1.0, 5, 4)).unwrap();
        let mut p = vec![1e-4; n * n];
        p[cell(n, 0, 0)] = 10.0;
        g.controls(0, &[m.problem.fleet()[0].initial], &[false], &p).unwrap();
        assert_eq!(g.goal(0), Some([0.0, 0.0]));
    }

    /// Two vehicles at the same start and two hot cells: the second chooses after the first's
    /// measurement is accounted for, so they split. A lost vehicle gets no control and no goal.
    #[test]
    fn vehicles_choose_in_turn_and_do_not_chase_the_same_cells() {
        let n = 21;
        let start = [10.0, 10.0];
        let (scenario, bytes) = world(n, n, PROBE, &[("point_mass", start), ("unicycle", start)]);
        let m = loaded(&bytes);
        let mut g = Greedy::new(&scenario, &m.problem, &[None, None], settings(1.0, 5, 4)).unwrap();
        let mut p = vec![0.1; n * n];
        p[cell(n, 14, 10)] = 10.0;
        p[cell(n, 6, 10)] = 10.0;
        let states: Vec<_> = m.problem.fleet().iter().map(|v| v.initial).collect();
        let u = g.controls(0, &states, &[false, false], &p).unwrap();
        assert!(u.iter().all(Option::is_some));
        let (a, b) = (g.goal(0).unwrap(), g.goal(1).unwrap());
        let near = |x: [f64; 2], z: [f64; 2]| (x[0] - z[0]).hypot(x[1] - z[1]) < 1e-9;
        // Both cells lie on the outer ring (k = 0 and k = 8), one goal on each.
        let (east, west) = ([14.0, 10.0], [6.0, 10.0]);
        assert!((near(a, east) && near(b, west)) || (near(a, west) && near(b, east)), "{a:?} {b:?}");
        // Vehicle 1 alone, from the same place, chases the first vehicle's cell.
        let u = g.controls(5, &states, &[true, false], &p).unwrap();
        assert!(u[0].is_none() && u[1].is_some());
        assert_eq!(g.goal(0), None);
        assert!(near(g.goal(1).unwrap(), a), "{:?} {a:?}", g.goal(1));
    }

    /// The reference leaves the vehicle's position at `speed` per step and holds at the goal;
    /// goals are kept between choices; a point mass tracking it ends up at the goal.
    #[test]
    fn the_reference_moves_at_its_speed_and_holds_at_the_goal() {
        let n = 21;
        let (scenario, bytes) = world(n, n, PROBE, &[("point_mass", [10.0, 10.0])]);
        let m = loaded(&bytes);
        let v = &m.problem.fleet()[0];
        let mut g = Greedy::new(&scenario, &m.problem, &[None], settings(0.5, 1000, 4)).unwrap();
        let mut p = vec![0.1; n * n];
        p[cell(n, 12, 10)] = 10.0;
        let p = p;
        let mut q = v.initial;
        for step in 0..60 {
            let u = g.controls(step, &[q], &[false], &p).unwrap()[0].unwrap();
            // Chosen at step 0, on the outer ring (radius 2) towards the hot cell.
            assert_eq!(g.goal(0), Some([12.0, 10.0]));
            let (r, d) = g.vehicles[0].track.reference(step);
            let want = if step < 4 { [10.0 + 0.5 * step as f64, 10.0] } else { [12.0, 10.0] };
            assert!((r[0] - want[0]).abs() < 1e-12 && (r[1] - want[1]).abs() < 1e-12, "step {step}: {r:?}");
            assert_eq!(d, if step < 4 { [1.0, 0.0] } else { [0.0, 0.0] }, "step {step}");
            q = v.dynamics.step(&q, &u);
        }
        let x = v.dynamics.position(&q);
        assert!((x[0] - 12.0).hypot(x[1] - 10.0) < 1e-3, "{x:?}");
    }

    /// Every bad setting is an error naming its flag, and so is a unicycle-or-point-mass rule
    /// break; a variance of the wrong length is an error, not a panic.
    #[test]
    fn bad_settings_and_inputs_are_errors() {
        let (scenario, bytes) = world(5, 5, CAMERA, &[("point_mass", [1.0, 1.0])]);
        let m = loaded(&bytes);
        let new = |s: GreedySettings| Greedy::new(&scenario, &m.problem, &[None], s).unwrap_err().to_string();
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let e = new(settings(bad, 1, 1));
            assert!(e.starts_with("--greedy-speeds: must be a finite speed > 0"), "{e}");
            assert!(e.contains(&format!("got {bad}")), "{e}");
        }
        assert_eq!(new(settings(1.0, 0, 1)), "--replan-every: must be >= 1, got 0");
        assert_eq!(new(settings(1.0, 1, 0)), "--replan-every: must be >= 1, got 0 (the greedy look-ahead)");
        assert!(new(settings(f64::MAX, 1, 4)).starts_with("--greedy-speeds:"));

        let mut g = Greedy::new(&scenario, &m.problem, &[None], settings(1.0, 1, 1)).unwrap();
        let q = [m.problem.fleet()[0].initial];
        for len in [0, 24, 26] {
            let e = g.controls(0, &q, &[false], &vec![1.0; len]).unwrap_err();
            assert!(e.to_string().contains(&format!("the variance has {len} values, the grid 25 cells")), "{e}");
        }
        assert!(g.controls(0, &[], &[false], &[1.0; 25]).is_err());
        assert!(g.controls(0, &q, &[false], &[1.0; 25]).is_ok());

        let (scenario, bytes) = world(5, 5, CAMERA, &[("point_mass", [1.0, 1.0]), ("linear", [1.0, 1.0])]);
        let m = loaded(&bytes);
        let e = Greedy::new(&scenario, &m.problem, &[None, None], settings(1.0, 1, 1)).unwrap_err().to_string();
        assert_eq!(e, "vehicles[1].dynamics: the greedy baseline flies point-mass and unicycle vehicles only");
    }
}

//! What the `paper` command measures in a plan, to test the paper's claims about it.
//!
//! Every number is computed from a [`CaseRun`] alone (waypoints, controls, per-cell maps, the
//! iterates' `J` and mirror mismatch), with the rules stated on each item:
//!
//! - [`Coverage`] (claim 1, uniform prior): how much of the domain the plan covers;
//! - [`Symmetry`] (claim 1): whether the paths stay mirror images about the diagonal;
//! - [`Speeds`] (claim 2, bumps): speed inside the bumps against speed in transit;
//! - [`BumpShare`] (claim 3, sum): which vehicle spends the most steps near each bump;
//! - [`Motion`] (claim 4, beta = 1 against 0.1): control effort and inter-vehicle distance.
//!
//! Speeds are waypoint spacings per step (`dt = 1`), in length units per time unit, which is
//! what the paper reads off its figures.

use dao_core::preset::{PAPER_BUMPS, Prior};
use serde::Serialize;

use super::CaseRun;

/// A mirror mismatch up to this (length units, a millionth of a grid spacing at `G = 101`) is
/// rounding: the paths count as exactly symmetric.
pub const SYMMETRY_TOLERANCE: f64 = 1e-6;

/// A mirror mismatch up to this (length units, a hundredth of a grid spacing at `G = 101`, far
/// below what a picture shows) counts as symmetric to the eye.
pub const VISIBLE_MISMATCH: f64 = 1e-2;

/// A point is inside a bump where the bumps' part of `p0` (`p0` less its uniform base) is at
/// least this: half the smallest bump's amplitude, so every bump has an inside.
pub const INSIDE_THRESHOLD: f64 = 0.5;

/// Other thresholds the report also shows the speed comparison at, to show how much it depends
/// on the choice.
pub const INSIDE_THRESHOLDS: [f64; 3] = [0.25, INSIDE_THRESHOLD, 1.0];

/// A vehicle is near a bump within this many bump widths of its centre.
pub const NEAR_WIDTHS: f64 = 2.0;

/// How the forecast variance covers the domain.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Coverage {
    /// Fraction of cells whose forecast variance under the plan is below their prior,
    /// `pF_j < p0_j`.
    pub below_initial: f64,
    /// The same under the arc controls.
    pub below_initial_arc: f64,
    /// Coefficient of variation of `pF` over the cells under the plan (standard deviation over
    /// mean): 0 for a perfectly even spread.
    pub cv: f64,
    /// The same under the arc controls.
    pub cv_arc: f64,
    /// Mean `pF` under the plan.
    pub mean: f64,
    /// The same under the arc controls.
    pub mean_arc: f64,
    /// Largest `pF` under the plan: the worst-covered cell.
    pub max: f64,
    /// The same under the arc controls.
    pub max_arc: f64,
}

/// Whether the paths stayed mirror images of each other along the iterations.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Symmetry {
    /// Mirror mismatch at the start (length units).
    pub start: f64,
    /// Largest mirror mismatch over the iterates.
    pub max: f64,
    /// Mirror mismatch of the last iterate.
    pub last: f64,
    /// First iteration whose mismatch exceeds [`SYMMETRY_TOLERANCE`], if any.
    pub broken_at: Option<usize>,
    /// Iteration and `J` of the best iterate whose mismatch is within [`SYMMETRY_TOLERANCE`].
    pub best_symmetric: Option<(usize, f64)>,
    /// `J` of the nearest symmetric plan ([`super::SymmetricPlan`]), when one was computed.
    pub symmetric_plan: Option<f64>,
    /// How much lower the plan's `J` is than the nearest symmetric plan's, relative to the latter:
    /// `(J_sym - J) / J_sym` (negative when the symmetric plan is better).
    pub symmetry_gain: Option<f64>,
    /// The saddle test ([`super::Escape`]): how much lower the run restarted from the nudged
    /// symmetric plan ends, relative to the symmetric plan's `J`.
    pub escape_gain: Option<f64>,
    /// Whether the symmetric plan is a saddle: the restarted run ends lower than it by more
    /// than [`SYMMETRY_GAIN_TOLERANCE`] with visibly asymmetric paths (mismatch above
    /// [`VISIBLE_MISMATCH`]). `None` when no symmetric plan was computed.
    pub saddle: Option<bool>,
}

/// A visibly asymmetric plan whose `J` is lower than the nearest symmetric plan's by more than
/// this fraction has found what the symmetric plans around it cannot reach: the symmetric plan
/// is then a saddle. (The optimiser stops at a projected gradient of `sqrt(eps) |J|`, so
/// smaller differences are the stopping tolerance, not a different optimum.)
pub const SYMMETRY_GAIN_TOLERANCE: f64 = 1e-6;

/// Mean speeds inside and outside the bumps.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Speeds {
    /// The bumps' part of `p0` above which a step is inside.
    pub threshold: f64,
    /// Mean speed over the steps inside (both vehicles), if any.
    pub inside: Option<f64>,
    /// Mean speed over the other steps, if any.
    pub transit: Option<f64>,
    /// Steps inside (both vehicles).
    pub steps_inside: usize,
    /// Steps in transit (both vehicles).
    pub steps_transit: usize,
    /// First step `k` at which each vehicle's waypoint `w_k` is inside, if any.
    pub first_inside: Vec<Option<usize>>,
}

/// How many steps each vehicle spends near one bump.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BumpShare {
    /// Amplitude of the bump.
    pub amplitude: f64,
    /// Centre (length units).
    pub center: [f64; 2],
    /// Width (standard deviation, length units).
    pub width: f64,
    /// Steps `1..=K` each vehicle spends within [`NEAR_WIDTHS`] widths of the centre.
    pub steps: Vec<usize>,
}

impl BumpShare {
    /// The vehicle (0-based) with the most steps near the bump, `None` on a tie or if none
    /// comes near.
    pub fn lead(&self) -> Option<usize> {
        let most = self.steps.iter().copied().max().unwrap_or(0);
        let leaders: Vec<usize> = (0..self.steps.len()).filter(|&v| self.steps[v] == most).collect();
        (most > 0 && leaders.len() == 1).then(|| leaders[0])
    }
}

/// How the vehicles move.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Motion {
    /// Control effort `sum_i sum_k 1/2 |u|^2` of the plan.
    pub effort: f64,
    /// Mean distance between the two vehicles over steps `1..=K` (length units).
    pub mean_distance: f64,
    /// Largest control magnitude `|u|` of either vehicle.
    pub max_control: f64,
    /// Mean speed of both vehicles (length units per time unit).
    pub mean_speed: f64,
    /// Path length of each vehicle (length units).
    pub path_length: Vec<f64>,
    /// Fraction of each vehicle's steps `1..=K` above the diagonal (`y > x`).
    pub above_diagonal: Vec<f64>,
}

/// Everything measured in one plan.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Measurements {
    /// Coverage of the domain.
    pub coverage: Coverage,
    /// Mirror symmetry along the iterations.
    pub symmetry: Symmetry,
    /// Speeds inside and outside the bumps at each of [`INSIDE_THRESHOLDS`] (empty for the
    /// uniform prior, which has no bumps).
    pub speeds: Vec<Speeds>,
    /// Steps near each bump per vehicle (empty for the uniform prior).
    pub bumps: Vec<BumpShare>,
    /// How the vehicles move.
    pub motion: Motion,
}

impl Measurements {
    /// The speeds at [`INSIDE_THRESHOLD`].
    pub fn speed(&self) -> Option<&Speeds> {
        self.speeds.iter().find(|s| s.threshold == INSIDE_THRESHOLD)
    }
}

/// Measures a plan.
pub fn measure(run: &CaseRun) -> Measurements {
    let has_bumps = run.case.prior != Prior::Uniform;
    Measurements {
        coverage: coverage(&run.p0, &run.forecast, &run.forecast_initial),
        symmetry: {
            let mut y = symmetry(&run.history, &run.mirror, run.symmetric.map(|p| p.cost.total), run.cost.total);
            if let Some(p) = &run.symmetric {
                let gain = (p.cost.total - p.escape.cost) / p.cost.total;
                y.escape_gain = Some(gain);
                y.saddle = Some(gain > SYMMETRY_GAIN_TOLERANCE && p.escape.last_mismatch > VISIBLE_MISMATCH);
            }
            y
        },
        speeds: if has_bumps {
            INSIDE_THRESHOLDS.iter().map(|&t| speeds(&run.waypoints, t)).collect()
        } else {
            Vec::new()
        },
        bumps: if has_bumps { bump_shares(&run.waypoints) } else { Vec::new() },
        motion: motion(run),
    }
}

/// [`Coverage`] of the forecast maps `forecast` (plan) and `arc` against the prior `p0`.
pub fn coverage(p0: &[f64], forecast: &[f64], arc: &[f64]) -> Coverage {
    let below = |pf: &[f64]| {
        let n = pf.iter().zip(p0).filter(|(f, p)| f < p).count();
        n as f64 / pf.len().max(1) as f64
    };
    let (mean, sd) = mean_sd(forecast);
    let (mean_arc, sd_arc) = mean_sd(arc);
    Coverage {
        below_initial: below(forecast),
        below_initial_arc: below(arc),
        cv: sd / mean,
        cv_arc: sd_arc / mean_arc,
        mean,
        mean_arc,
        max: largest(forecast),
        max_arc: largest(arc),
    }
}

/// The largest value (`-inf` when empty).
fn largest(x: &[f64]) -> f64 {
    x.iter().copied().fold(f64::NEG_INFINITY, f64::max)
}

/// Mean and (population) standard deviation.
fn mean_sd(x: &[f64]) -> (f64, f64) {
    let n = x.len().max(1) as f64;
    let mean = x.iter().sum::<f64>() / n;
    let var = x.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / n;
    (mean, var.sqrt())
}

/// [`Symmetry`] from the iterates' `J` and mirror mismatch, the best symmetric plan's `J` (if
/// computed) and the plan's `J`.
pub fn symmetry(history: &[f64], mirror: &[f64], symmetric_plan: Option<f64>, cost: f64) -> Symmetry {
    let finite = |m: &f64| m.is_finite();
    let max = mirror.iter().copied().filter(finite).fold(0.0, f64::max);
    let broken_at = mirror.iter().position(|m| m.is_finite() && *m > SYMMETRY_TOLERANCE);
    let best_symmetric = history
        .iter()
        .zip(mirror)
        .enumerate()
        .filter(|(_, (_, m))| m.is_finite() && **m <= SYMMETRY_TOLERANCE)
        .map(|(k, (j, _))| (k, *j))
        .min_by(|a, b| a.1.total_cmp(&b.1));
    Symmetry {
        start: mirror.first().copied().unwrap_or(f64::NAN),
        max,
        last: mirror.last().copied().unwrap_or(f64::NAN),
        broken_at,
        best_symmetric,
        symmetric_plan,
        symmetry_gain: symmetric_plan.map(|j| (j - cost) / j),
        escape_gain: None,
        saddle: None,
    }
}

/// The bumps' part of the paper's `p0` at `z` (the same for the bumps and the sum prior).
pub fn bump_level(z: [f64; 2]) -> f64 {
    PAPER_BUMPS
        .iter()
        .map(|(a, c, s)| {
            let d2 = (z[0] - c[0]).powi(2) + (z[1] - c[1]).powi(2);
            a * (-d2 / (2.0 * s * s)).exp()
        })
        .sum()
}

/// Speed per step `k = 1..=K` of every vehicle, `|w_k - w_{k-1}|`, with the step's midpoint.
fn steps(waypoints: &[Vec<[f64; 2]>]) -> impl Iterator<Item = (f64, [f64; 2])> + '_ {
    waypoints.iter().flat_map(|w| {
        w.windows(2).map(|p| {
            let (a, b) = (p[0], p[1]);
            ((b[0] - a[0]).hypot(b[1] - a[1]), [(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0])
        })
    })
}

/// [`Speeds`]: a step is inside when the bumps' part of `p0` at its midpoint is at least
/// `threshold`.
pub fn speeds(waypoints: &[Vec<[f64; 2]>], threshold: f64) -> Speeds {
    let (mut inside, mut transit) = ((0.0, 0usize), (0.0, 0usize));
    for (speed, mid) in steps(waypoints) {
        let bin = if bump_level(mid) >= threshold { &mut inside } else { &mut transit };
        bin.0 += speed;
        bin.1 += 1;
    }
    let mean = |(sum, n): (f64, usize)| (n > 0).then(|| sum / n as f64);
    let first_inside = waypoints.iter().map(|w| w.iter().position(|p| bump_level(*p) >= threshold)).collect();
    Speeds {
        threshold,
        inside: mean(inside),
        transit: mean(transit),
        steps_inside: inside.1,
        steps_transit: transit.1,
        first_inside,
    }
}

/// [`BumpShare`] of every bump of the paper.
pub fn bump_shares(waypoints: &[Vec<[f64; 2]>]) -> Vec<BumpShare> {
    PAPER_BUMPS
        .iter()
        .map(|&(amplitude, center, width)| {
            let near = |p: &&[f64; 2]| (p[0] - center[0]).hypot(p[1] - center[1]) <= NEAR_WIDTHS * width;
            let steps = waypoints.iter().map(|w| w.iter().skip(1).filter(near).count()).collect();
            BumpShare { amplitude, center, width, steps }
        })
        .collect()
}

/// [`Motion`] of a plan.
pub fn motion(run: &CaseRun) -> Motion {
    let w = &run.waypoints;
    let steps_k = w.first().map_or(0, |v| v.len().saturating_sub(1));
    let mean_distance = if w.len() >= 2 && steps_k > 0 {
        (1..=steps_k).map(|k| (w[0][k][0] - w[1][k][0]).hypot(w[0][k][1] - w[1][k][1])).sum::<f64>() / steps_k as f64
    } else {
        0.0
    };
    let max_control = run.controls.iter().flatten().map(|u| u[0].hypot(u[1])).fold(0.0, f64::max);
    let all: Vec<f64> = steps(w).map(|(s, _)| s).collect();
    let mean_speed = all.iter().sum::<f64>() / all.len().max(1) as f64;
    let path_length =
        w.iter().map(|v| v.windows(2).map(|p| (p[1][0] - p[0][0]).hypot(p[1][1] - p[0][1])).sum()).collect();
    let above_diagonal = w
        .iter()
        .map(|v| v.iter().skip(1).filter(|p| p[1] > p[0]).count() as f64 / v.len().saturating_sub(1).max(1) as f64)
        .collect();
    Motion { effort: run.cost.effort, mean_distance, max_control, mean_speed, path_length, above_diagonal }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coverage_and_speeds_follow_their_rules() {
        let c = coverage(&[1.0, 1.0, 1.0, 1.0], &[0.5, 0.5, 1.5, 1.5], &[2.0; 4]);
        assert_eq!(c.below_initial, 0.5);
        assert_eq!(c.below_initial_arc, 0.0);
        assert!((c.cv - 0.5).abs() < 1e-15);
        assert_eq!(c.cv_arc, 0.0);
        // One slow step at the main bump's centre, two fast ones far from every bump.
        let w = vec![vec![[30.0, 59.5], [30.0, 60.5], [0.0, 0.0], [0.0, 3.0]]];
        let s = speeds(&w, INSIDE_THRESHOLD);
        assert_eq!((s.steps_inside, s.steps_transit), (1, 2));
        assert_eq!(s.inside, Some(1.0));
        assert!(s.transit.unwrap() > 30.0);
        let share = bump_shares(&[vec![[0.0, 0.0], [30.0, 60.0]], vec![[0.0, 0.0], [31.0, 61.0]]]);
        assert_eq!(share[0].steps, vec![1, 1]);
        assert_eq!(share[0].lead(), None);
        assert_eq!(share[1].steps, vec![0, 0]);
    }

    #[test]
    fn symmetry_finds_the_break_and_the_best_symmetric_iterate() {
        let s = symmetry(&[10.0, 8.0, 7.0, 6.0], &[0.0, 1e-9, 1e-3, 2.0], Some(6.5), 6.0);
        assert_eq!(s.broken_at, Some(2));
        assert!((s.symmetry_gain.unwrap() - 0.5 / 6.5).abs() < 1e-15);
        assert_eq!(s.best_symmetric, Some((1, 8.0)));
        assert_eq!((s.start, s.max, s.last), (0.0, 2.0, 2.0));
    }
}

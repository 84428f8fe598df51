//! The simulated world of a mission: the true field, the current that pushes the vehicles, and
//! the noisy measurements (docs/math.md section 12). Only the host knows any of this; the
//! filter and the planners see the measurements alone.
//!
//! - The field: `f_0 ~ N(fhat_0, p0)` per cell (`fhat_0` is the growth estimate of a growing
//!   field and 0 for a linear one), then every step `f_{k+1} = a f_k + sqrt(w) xi` (a growing
//!   field adds `gamma f_k (1 - f_k / kappa)`), `xi ~ N(0, 1)` per cell and step. Field units.
//! - The current: `c_k` (length units per step) is added to every flying vehicle's position
//!   after its dynamics step. It starts at `--current` and, with `--current-walk SIGMA`, moves
//!   by `N(0, SIGMA^2)` per axis and step (a random walk).
//! - A measurement of step `k` by source `id` (a vehicle's index, or [`FIXED_ID`] plus a fixed
//!   sensor's index): `y_{k,j} = f_{k,j} + sqrt(r(q, z_j)) nu_{k,id,j}`.
//!
//! Random numbers: every run of one seed draws from generators derived from that seed alone,
//! one per purpose ([`Stream`]), so the strategies of a seed fly through the same world. The
//! field's and the current's generators run through the mission in order and never depend on
//! where the vehicles are; the measurement noise `nu_{k,id,j}` comes from a generator of its own
//! per (step, source), so the same sensor at the same step sees the same standard draws `nu`
//! whatever the strategy (the measured value differs only through `r`, i.e. through where the
//! vehicle is). A generator is rand's `StdRng` seeded by [`derive`] (SplitMix64 over the seed,
//! the stream and the indices): a run is reproducible from its seed with the same build.

use dao_core::Real;
use dao_core::problem::ProblemIn;
use dao_core::sensor::Sensor;
use rand::SeedableRng;
use rand::rngs::StdRng;
use rand_distr::{Distribution, StandardNormal};

/// Offset of the fixed sensors' source ids (above any vehicle index).
pub const FIXED_ID: u64 = 1 << 16;

/// What a derived generator is for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stream {
    /// The initial field and its process noise.
    Field = 1,
    /// The current's random walk.
    Current = 2,
    /// Measurement noise (one generator per step and source).
    Noise = 3,
    /// An ensemble mission's true field at step 0 (one draw of the ensemble's prior).
    Water = 4,
    /// An ensemble mission's error of the water's current (its bias's random walk).
    WaterCurrent = 5,
    /// An ensemble mission's initial ensemble (a fresh one per seed).
    Members = 6,
}

/// One SplitMix64 step: a well-mixed 64-bit value of `x`.
fn splitmix(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// The seed of the generator for `stream` and indices `(a, b)` of run seed `seed`.
pub fn derive(seed: u64, stream: Stream, a: u64, b: u64) -> u64 {
    let mut h = splitmix(seed);
    for x in [stream as u64, a, b] {
        h = splitmix(h ^ x);
    }
    h
}

/// A generator for `stream` and indices `(a, b)` of run seed `seed`.
pub fn generator(seed: u64, stream: Stream, a: u64, b: u64) -> StdRng {
    StdRng::seed_from_u64(derive(seed, stream, a, b))
}

/// A standard normal draw.
fn normal(rng: &mut StdRng) -> f64 {
    StandardNormal.sample(rng)
}

/// The true field of one run: one value per cell (field units), numbered as the grid.
#[derive(Debug)]
pub struct Truth {
    values: Vec<f64>,
    a: Vec<f64>,
    noise: Vec<f64>,
    growth: Option<(f64, f64)>,
    rng: StdRng,
}

impl Truth {
    /// The field at step 0 of seed `seed`, drawn from the prior of `model` (`fhat_0` plus
    /// `sqrt(p0)` times a standard draw per cell).
    ///
    /// # Errors
    ///
    /// A per-cell value of the model that cannot be read (the core's error).
    pub fn new<V: dao_core::storage::List<dao_core::vehicle::Vehicle<f64>>>(
        model: &ProblemIn<'_, f64, V>,
        seed: u64,
    ) -> dao_core::Result<Self> {
        let (grid, field) = (model.grid(), model.field());
        let mut rng = generator(seed, Stream::Field, 0, 0);
        let cells = grid.cells();
        let (mut values, mut a, mut noise) = (Vec::with_capacity(cells), Vec::with_capacity(cells), Vec::new());
        for j in 0..cells {
            let z = grid.position(j);
            let mean = match model.growth() {
                Some(g) => g.estimate.at(j, z)?,
                None => 0.0,
            };
            values.push(mean + field.p0.at(j, z)?.max(0.0).sqrt() * normal(&mut rng));
            a.push(field.a.at(j, z)?);
            noise.push(field.w.at(j, z)?.max(0.0).sqrt());
        }
        let growth = model.growth().map(|g| (g.gamma, g.kappa));
        Ok(Self { values, a, noise, growth, rng })
    }

    /// One step of the field's dynamics with fresh process noise.
    pub fn advance(&mut self) {
        for ((f, a), s) in self.values.iter_mut().zip(&self.a).zip(&self.noise) {
            let grown = match self.growth {
                None => *a * *f,
                Some((gamma, kappa)) => *a * *f + gamma * *f * (1.0 - *f / kappa),
            };
            // Draw even where w = 0, so the stream does not depend on the model's zeros.
            let xi = normal(&mut self.rng);
            *f = grown + *s * xi;
        }
    }

    /// The field now, per cell.
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// The field now, rounded to `T`.
    pub fn values_as<T: Real>(&self) -> Vec<T> {
        self.values.iter().map(|v| T::of_f64(*v)).collect()
    }
}

/// The current of one run (length units per step).
#[derive(Debug)]
pub struct Current {
    now: [f64; 2],
    walk: f64,
    rng: StdRng,
}

impl Current {
    /// A current starting at `start`, random-walking with standard deviation `walk` per axis
    /// and step (0: constant), drawn from the `stream` of `seed`.
    pub fn new(start: [f64; 2], walk: f64, seed: u64, stream: Stream) -> Self {
        Self { now: start, walk, rng: generator(seed, stream, 0, 0) }
    }

    /// The current of this step; then it moves on by one step of its walk.
    pub fn step(&mut self) -> [f64; 2] {
        let now = self.now;
        // Always two draws per step, so the stream is the same whatever `walk` is.
        let d = [normal(&mut self.rng), normal(&mut self.rng)];
        self.now = [now[0] + self.walk * d[0], now[1] + self.walk * d[1]];
        now
    }
}

/// The measurement of every cell at step `step` by source `id` of seed `seed`: `sensor` at
/// `position` (length units) looking at the field `truth` over the cells at `cells`:
/// `y_j = f_j + sqrt(r(|position - z_j|^2)) nu_j`.
pub fn measure(
    seed: u64,
    step: usize,
    id: u64,
    sensor: &Sensor<f64>,
    position: [f64; 2],
    truth: &[f64],
    cells: impl Iterator<Item = [f64; 2]>,
) -> Vec<f64> {
    let mut rng = generator(seed, Stream::Noise, step as u64, id);
    truth
        .iter()
        .zip(cells)
        .map(|(f, z)| {
            let (dx, dy) = (position[0] - z[0], position[1] - z[1]);
            let r = sensor.variance(dx * dx + dy * dy);
            f + r.sqrt() * normal(&mut rng)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use dao_core::preset::{Prior, paper};

    #[test]
    fn streams_are_independent_and_reproducible() {
        assert_eq!(derive(3, Stream::Noise, 4, 1), derive(3, Stream::Noise, 4, 1));
        let all = [
            derive(3, Stream::Noise, 4, 1),
            derive(3, Stream::Noise, 1, 4),
            derive(3, Stream::Field, 4, 1),
            derive(4, Stream::Noise, 4, 1),
        ];
        for i in 0..all.len() {
            for j in 0..i {
                assert_ne!(all[i], all[j]);
            }
        }
    }

    #[test]
    fn the_truth_follows_its_model() {
        // Uniform prior 1, a = sqrt(1.01), w = 0: the field is drawn with unit variance and then
        // only multiplied by a.
        let model = paper::<f64, 2>(Prior::Uniform, 0.1, 21, 4).unwrap();
        let mut truth = Truth::new(&model, 7).unwrap();
        let f0 = truth.values().to_vec();
        let mean = f0.iter().sum::<f64>() / f0.len() as f64;
        let var = f0.iter().map(|f| (f - mean).powi(2)).sum::<f64>() / (f0.len() - 1) as f64;
        assert!(mean.abs() < 0.2 && (var - 1.0).abs() < 0.2, "mean {mean}, variance {var}");
        truth.advance();
        let a = 1.01f64.sqrt();
        for (f1, f0) in truth.values().iter().zip(&f0) {
            assert_eq!(*f1, a * f0);
        }
        assert_eq!(Truth::new(&model, 7).unwrap().values(), &f0[..]);
        assert_ne!(Truth::new(&model, 8).unwrap().values(), &f0[..]);
    }

    #[test]
    fn measurements_share_their_draws_and_scale_with_the_sensor() {
        let sensor = Sensor::camera(0.1, 0.001);
        let truth = vec![0.0; 3];
        let cells = || [[0.0, 0.0], [3.0, 4.0], [6.0, 8.0]].into_iter();
        let near = measure(1, 5, 0, &sensor, [0.0, 0.0], &truth, cells());
        let far = measure(1, 5, 0, &sensor, [0.0, 0.0], &truth, cells());
        assert_eq!(near, far);
        // The same draw nu at cell 1 seen from two distances: the values scale with sqrt(r).
        let moved = measure(1, 5, 0, &sensor, [3.0, 4.0], &truth, cells());
        let ratio = near[1] / moved[1];
        let expected = (sensor.variance(25.0) / sensor.variance(0.0)).sqrt();
        assert!((ratio - expected).abs() < 1e-9 * expected, "{ratio} vs {expected}");
        assert_ne!(measure(1, 6, 0, &sensor, [0.0, 0.0], &truth, cells()), near);
    }

    #[test]
    fn the_current_walks_only_when_asked() {
        let mut still = Current::new([0.1, -0.2], 0.0, 3, Stream::Current);
        assert_eq!((still.step(), still.step()), ([0.1, -0.2], [0.1, -0.2]));
        let mut walk = Current::new([0.1, -0.2], 0.05, 3, Stream::Current);
        assert_eq!(walk.step(), [0.1, -0.2]);
        assert_ne!(walk.step(), [0.1, -0.2]);
    }
}

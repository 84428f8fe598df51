//! Sensor noise models, measurement schedules and routine (fixed) sensors.

use std::collections::BTreeSet;

use nalgebra::DMatrix;

use crate::error::*;
use crate::*;

/// A sensor noise model. Every kind observes every cell (`H = I`) with diagonal noise
/// `R = diag(r(pos, z_j))`.
#[derive(Debug, Clone, PartialEq)]
pub enum SensorModel {
    /// The paper's camera, eq. (26): `r = beta/2 (|pos - z|^2 + eps)`.
    Camera {
        /// Width parameter (0.1 wide view, 1 narrow view in the paper).
        beta: f64,
        /// Regularisation at zero distance.
        eps: f64,
    },
    /// A short-range probe: `r = r0 exp(|pos - z|^2 / (2 sigma^2))`, precise at the sensor and
    /// blind far from it.
    Probe {
        /// Noise variance at zero distance.
        r0: f64,
        /// Reach (length units).
        sigma: f64,
    },
}

impl SensorModel {
    /// A validated camera (`beta > 0`, `eps > 0`).
    pub fn camera(beta: f64, eps: f64) -> Result<Self> {
        let s = SensorModel::Camera { beta, eps };
        s.validate()?;
        Ok(s)
    }

    /// A validated probe (`r0 > 0`, `sigma > 0`).
    pub fn probe(r0: f64, sigma: f64) -> Result<Self> {
        let s = SensorModel::Probe { r0, sigma };
        s.validate()?;
        Ok(s)
    }

    /// Checks the parameters.
    pub fn validate(&self) -> Result<()> {
        let positive = |x: f64| x.is_finite() && x > 0.0;
        match *self {
            SensorModel::Camera { beta, eps } => {
                if positive(beta) && positive(eps) {
                    Ok(())
                } else {
                    param_err("camera needs beta > 0 and eps > 0")
                }
            }
            SensorModel::Probe { r0, sigma } => {
                if positive(r0) && positive(sigma) {
                    Ok(())
                } else {
                    param_err("probe needs r0 > 0 and sigma > 0")
                }
            }
        }
    }

    /// Observation matrix of this sensor on a field of `n` cells (rows = measurements).
    pub fn observation_matrix(&self, n: usize) -> DMatrix<f64> {
        match self {
            SensorModel::Camera { .. } | SensorModel::Probe { .. } => DMatrix::identity(n, n),
        }
    }

    /// Noise variance `r(pos, z)` of the measurement of the cell at `z`.
    pub fn noise(&self, pos: Point, z: Point) -> f64 {
        let (dx, dy) = (pos[0] - z[0], pos[1] - z[1]);
        let d2 = dx * dx + dy * dy;
        match *self {
            SensorModel::Camera { beta, eps } => 0.5 * beta * (d2 + eps),
            SensorModel::Probe { r0, sigma } => r0 * (d2 / (2.0 * sigma * sigma)).exp(),
        }
    }

    /// Gradient `dr/dpos` of [`SensorModel::noise`].
    pub fn noise_gradient(&self, pos: Point, z: Point) -> Point {
        let (dx, dy) = (pos[0] - z[0], pos[1] - z[1]);
        match *self {
            SensorModel::Camera { beta, .. } => [beta * dx, beta * dy],
            // d/dpos of r0 exp(|pos - z|^2 / (2 sigma^2)) = r * (pos - z) / sigma^2.
            SensorModel::Probe { sigma, .. } => {
                let r = self.noise(pos, z);
                let s2 = sigma * sigma;
                [r * dx / s2, r * dy / s2]
            }
        }
    }
}

/// At which steps k (1..=K) a sensor measures. Steps outside 1..=K are never active (`P0`
/// already contains anything measured at k = 0).
#[derive(Debug, Clone, PartialEq, Default)]
pub enum Schedule {
    /// Every step 1..=K.
    #[default]
    Always,
    /// Steps with `k % period == offset % period`.
    Every {
        /// The period, at least 1.
        period: usize,
        /// The phase.
        offset: usize,
    },
    /// An explicit set of steps.
    Steps(BTreeSet<usize>),
}

impl Schedule {
    /// `Every { period, offset }`, validated (`period >= 1`).
    pub fn every(period: usize, offset: usize) -> Result<Self> {
        if period == 0 {
            return param_err("schedule period must be at least 1");
        }
        Ok(Schedule::Every { period, offset })
    }

    /// An explicit set of steps.
    pub fn steps(steps: impl IntoIterator<Item = usize>) -> Self {
        Schedule::Steps(steps.into_iter().collect())
    }

    /// Whether the sensor measures at step `k` (always false for k = 0).
    pub fn is_active(&self, k: usize) -> bool {
        if k == 0 {
            return false;
        }
        match self {
            Schedule::Always => true,
            Schedule::Every { period, offset } => *period > 0 && k % period == offset % period,
            Schedule::Steps(s) => s.contains(&k),
        }
    }

    pub(crate) fn validate(&self) -> Result<()> {
        match self {
            Schedule::Every { period: 0, .. } => param_err("schedule period must be at least 1"),
            _ => Ok(()),
        }
    }
}

/// A routine sensor at a fixed position; no controls.
#[derive(Debug, Clone, PartialEq)]
pub struct FixedSensor {
    /// Where it sits.
    pub position: Point,
    /// Its noise model.
    pub model: SensorModel,
    /// When it measures.
    pub schedule: Schedule,
}

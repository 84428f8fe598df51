//! The paper problem, built in code with dao-core's API, and the evaluation the firmware runs.
//!
//! Shared by the firmware image (`dao-firmware`, Cortex-M4F, f32) and its host twin
//! (`dao-paper-host`, x86_64 std), so that both run exactly the same sequence of dao-core calls
//! and their outputs can be compared bit for bit.
//!
//! The problem (until scenario decoding lands) is dao-core's [`preset::paper`]: a 101 x 101 grid
//! over `[0, 100]^2` (spacing 1), `a = sqrt(1.01)`, `w = 0`, `t = 1`, `K = F = 300`, the prior of
//! three Gaussian bumps on a zero base, two point-mass-with-drag vehicles (`dt = 1`) starting at
//! rest at the origin with the paper's camera (`beta = 0.1`, `eps = 0.001`) and `Qu = I`, and the
//! arc controls `u_k = 0.35 (cos th_k, sin th_k)` (vehicle 1) and `0.35 (sin th_k, cos th_k)`
//! (vehicle 2), `th_k = (pi / 2) k / (K - 1)`.
//!
//! All storage is lent by the caller: nothing here allocates or needs more than a few hundred
//! bytes of stack beyond dao-core's own.

#![no_std]
#![forbid(unsafe_code)]

use dao_core::controls::Controls;
use dao_core::preset::{self, Prior};
use dao_core::problem::Problem;
use dao_core::sweep::Maps;
use dao_core::workspace::{Cost, Workspace};
use dao_core::{Real, Result};

/// Vehicles.
pub const NV: usize = 2;
/// Steps `K` (capacity and run-time value).
pub const NK: usize = 300;
/// Grid cells (101 x 101).
pub const NC: usize = 101 * 101;
/// Lanes of the sweep. 4 on a Cortex-M4F: `B = 8` saves 4% of the gradient's instructions for
/// 38 KB more RAM, `B = 1` saves 29 KB and costs 34% more (figures in firmware/README.md).
pub const B: usize = 4;
/// Points per grid side.
pub const GRID_POINTS: usize = 101;
/// The cameras' `beta` (field unit² per length unit²).
pub const BETA: f64 = 0.1;

/// Steepest-descent steps the firmware and its host twin take after the first gradient.
pub const DESCENT_STEPS: usize = 1;
/// Largest control change per descent step (control units).
pub const MOVE_MAX: f64 = 0.05;

/// The workspace the evaluation needs.
pub type Ws<T> = Workspace<T, NV, NK, B>;
/// Controls or gradients of the paper problem.
pub type Plan<T> = Controls<T, NV, NK>;
/// The checked paper problem.
pub type Paper<T> = Problem<'static, T, NV, NC>;

/// The paper problem in scalar `T` (dao-core's preset, bump prior, `beta = 0.1`).
pub fn problem<T: Real>() -> Result<Paper<T>> {
    preset::paper(Prior::Bumps, T::of_f64(BETA), GRID_POINTS, NK)
}

/// Writes the paper's arc controls into `u` (reshaped to `NV x NK`).
pub fn arc_controls<T: Real>(u: &mut Plan<T>) -> Result<()> {
    preset::arc_controls(NK, u)
}

/// Raw bits of a scalar, for checksums and exact comparisons.
pub trait Bits: Real {
    /// Little-endian bytes of the IEEE representation, zero-padded to 8.
    fn le_bytes(self) -> ([u8; 8], usize);
}

impl Bits for f32 {
    fn le_bytes(self) -> ([u8; 8], usize) {
        let mut out = [0; 8];
        out[..4].copy_from_slice(&self.to_bits().to_le_bytes());
        (out, 4)
    }
}

impl Bits for f64 {
    fn le_bytes(self) -> ([u8; 8], usize) {
        (self.to_bits().to_le_bytes(), 8)
    }
}

/// 32-bit FNV-1a over the IEEE bits of every used entry of `g` (vehicle, step, component order).
pub fn checksum<T: Bits>(g: &Plan<T>) -> u32 {
    let mut h: u32 = 0x811c_9dc5;
    for v in 0..g.vehicles() {
        for e in g.vehicle(v) {
            for x in e {
                let (bytes, n) = x.le_bytes();
                for b in &bytes[..n] {
                    h ^= u32::from(*b);
                    h = h.wrapping_mul(0x0100_0193);
                }
            }
        }
    }
    h
}

/// What one run of [`descend`] found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Report<T> {
    /// `J` at the arc controls.
    pub before: Cost<T>,
    /// `J` after the descent steps.
    pub after: Cost<T>,
    /// FNV-1a of the gradient at the arc controls.
    pub checksum: u32,
    /// Largest absolute entry of that gradient.
    pub grad_max: T,
    /// Descent steps taken.
    pub steps: usize,
}

/// Evaluates `J` and `dJ/du` at the arc controls, then takes `steps` steepest-descent steps,
/// each moving the controls by `-(move_max / max|g|) g` (so no control moves by more than
/// `move_max`), and evaluates `J` at the result. `u` ends at the last controls and `g` holds the
/// last gradient (the first one when `steps == 0`). `progress` is told each `(step, J)`.
pub fn descend<T: Bits>(
    problem: &Paper<T>,
    ws: &mut Ws<T>,
    u: &mut Plan<T>,
    g: &mut Plan<T>,
    steps: usize,
    move_max: f64,
    mut progress: impl FnMut(usize, &Cost<T>),
) -> Result<Report<T>> {
    arc_controls(u)?;
    let before = ws.gradient(problem, u, g, Maps::default())?;
    progress(0, &before);
    let checksum = checksum(g);
    let grad_max = g.max_abs();
    let mut after = before;
    for step in 1..=steps {
        let m = g.max_abs();
        if m <= T::ZERO {
            break;
        }
        let alpha = T::of_f64(move_max) / m;
        for v in 0..u.vehicles() {
            for k in 0..u.steps() {
                let next = u.get(v, k) - g.get(v, k) * alpha;
                u.set(v, k, next);
            }
        }
        after = if step < steps {
            ws.gradient(problem, u, g, Maps::default())?
        } else {
            ws.evaluate(problem, u, Maps::default())?
        };
        progress(step, &after);
    }
    Ok(Report { before, after, checksum, grad_max, steps })
}

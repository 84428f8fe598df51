//! The computation both sides of the no-std check run: the paper preset on a 21 x 21 grid with
//! 40 steps, bumps prior, `beta = 0.1`, at the arc controls.

use dao_core::controls::Controls;
use dao_core::preset::{Prior, arc_controls, paper};
use dao_core::problem::Problem;
use dao_core::sweep::Maps;
use dao_core::workspace::Workspace;
use dao_core::{Real, Result};

/// Steps of the check problem.
const STEPS: usize = 40;
/// Grid points per side.
const GRID: usize = 21;
/// Length of the result line: two precisions, each `"<name> <16 hex> <16 hex> "`.
pub const LINE_CAP: usize = 2 * (4 + 17 + 17);

/// FNV-1a over 64-bit words.
fn fnv(hash: u64, word: u64) -> u64 {
    word.to_le_bytes().iter().fold(hash, |h, b| (h ^ u64::from(*b)).wrapping_mul(0x0100_0000_01b3))
}

/// `J` and an FNV-1a hash of the gradient, as bit patterns widened to `u64`.
fn evaluate<T: Real>(bits: fn(T) -> u64) -> Result<(u64, u64)> {
    let problem: Problem<'static, T, 2> = paper(Prior::Bumps, T::of_f64(0.1), GRID, STEPS)?;
    let mut ws = Workspace::<T, 2, STEPS, 4>::new();
    let mut u = Controls::empty();
    let mut g = Controls::empty();
    arc_controls(STEPS, &mut u)?;
    let cost = ws.gradient(&problem, &u, &mut g, Maps::default())?;
    let mut hash = 0xcbf2_9ce4_8422_2325;
    for v in 0..g.vehicles() {
        for e in g.vehicle(v) {
            hash = fnv(fnv(hash, bits(e[0])), bits(e[1]));
        }
    }
    Ok((bits(cost.total), hash))
}

/// Appends `"<name> <J bits> <gradient hash> "` to `out` at `at`, returns the new end.
fn put(out: &mut [u8], mut at: usize, name: &str, words: (u64, u64)) -> usize {
    for b in name.bytes().chain(*b" ") {
        out[at] = b;
        at += 1;
    }
    for w in [words.0, words.1] {
        for i in (0..16).rev() {
            out[at] = b"0123456789abcdef"[((w >> (4 * i)) & 0xf) as usize];
            at += 1;
        }
        out[at] = b' ';
        at += 1;
    }
    at
}

/// Writes the result line into `out` (at least [`LINE_CAP`] bytes) and returns its length.
pub fn line(out: &mut [u8; LINE_CAP]) -> Result<usize> {
    let d = evaluate::<f64>(f64::to_bits)?;
    let s = evaluate::<f32>(|x| u64::from(x.to_bits()))?;
    let at = put(out, 0, "f64", d);
    Ok(put(out, at, "f32", s))
}

//! Checking the adjoint gradient against central finite differences.
//!
//! `dao-host gradcheck` compares `dJ/du` from the adjoint pass with
//! `(J(u + h e) - J(u - h e)) / (2 h)` for `N` control components spread evenly over
//! the vehicles, steps and components (component `floor(s (D - 1) / (N - 1))`, `s = 0..N`, of
//! the `D` components laid out vehicle by vehicle, step by step, so the first and the last are
//! always included; the middle one when `N = 1`), with `h = 1e-4 * max(1, |u|)`.
//!
//! The adjoint gradient is computed in the precision asked for; the finite differences always
//! in `f64`, at the same controls (an `f32` control is exactly an `f64` one). An `f32`
//! difference quotient would resolve only two or three digits (rounding `eps J / h` with
//! `eps = 6e-8`), so the `f32` check measures the `f32` adjoint's own error against an accurate
//! reference rather than the noise of `f32` differences.
//!
//! The relative error of a component is
//!
//! ```text
//! |adjoint - fd| / max(|adjoint|, |fd|, FLOOR * max_c |adjoint_c|),    FLOOR = 1e-3,
//! ```
//!
//! so components a thousand times smaller than the largest are compared against that scale
//! rather than against their own (a finite difference cannot resolve them better). The check
//! passes when the worst relative error is at most the tolerance of the precision:
//!
//! | precision of the adjoint | tolerance | why |
//! |---|---|---|
//! | f64 | `1e-5` | the differences' truncation `O(h^2)` and rounding `O(eps J / h)` are both far below it |
//! | f32 | `1e-3` | the f32 adjoint carries f32 rounding (about `1e-5` relative on the dominant components, more on small ones) |
//!
//! Why `h = 1e-4`: the rounding error of `J` is not one ulp but the rounding of a sum over all
//! cells, which changes chaotically with the controls, so the differences' rounding error is
//! some `10 eps J / h`; the truncation error grows like `(h K / L)^2` (a control moves every
//! later position, `K` steps, against features of size `L`). On the paper preset and smaller
//! ones (G = 5..101, S = 4..300, beta = 0.1 and 1, all three priors) `h = 1e-4` gave worst
//! errors of `2e-8..1.3e-7` over 60 components, against up to `4e-5` with `h = 1e-7`, up to
//! `4e-6` with `1e-6` and up to `1e-5` with `1e-3`.

use dao_core::Real;

use dao_engine::capacity::HostControls;
use dao_engine::format::controls_file::ControlShape;
use dao_engine::session::{Precision, Session};

/// Components smaller than this fraction of the largest are compared against that scale.
pub const FLOOR: f64 = 1e-3;

/// Step and tolerance of the check in one precision.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rule {
    /// Relative step: `h = relative_step * max(1, |u|)`.
    pub relative_step: f64,
    /// Largest acceptable relative error.
    pub tolerance: f64,
}

impl Rule {
    /// The documented rule of `precision`.
    pub fn of(precision: Precision) -> Self {
        match precision {
            Precision::F64 => Rule { relative_step: 1e-4, tolerance: 1e-5 },
            Precision::F32 => Rule { relative_step: 1e-4, tolerance: 1e-3 },
        }
    }
}

/// One compared component.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Vehicle index.
    pub vehicle: usize,
    /// Step `k` of the control `u_k`.
    pub step: usize,
    /// Control component.
    pub component: usize,
    /// `dJ/du` from the adjoint pass.
    pub adjoint: f64,
    /// The central finite difference (in `f64`).
    pub finite_difference: f64,
    /// The relative error defined in the module docs.
    pub relative_error: f64,
}

/// The outcome of a check.
#[derive(Debug, Clone, PartialEq)]
pub struct Check {
    /// The compared components.
    pub samples: Vec<Sample>,
    /// Largest relative error among them.
    pub worst: f64,
    /// The rule used.
    pub rule: Rule,
}

impl Check {
    /// Whether the worst relative error is within the tolerance.
    pub fn passed(&self) -> bool {
        self.worst <= self.rule.tolerance
    }

    /// The table `dao-host gradcheck` prints, one line per sample and a closing line.
    pub fn table(&self, precision: Precision) -> String {
        let mut out = format!(
            "{:>7} {:>6} {:>9} {:>24} {:>24} {:>14}\n",
            "vehicle", "step", "component", "adjoint", "finite difference", "relative error"
        );
        for s in &self.samples {
            out.push_str(&format!(
                "{:>7} {:>6} {:>9} {:>24.16e} {:>24.16e} {:>14.3e}\n",
                s.vehicle, s.step, s.component, s.adjoint, s.finite_difference, s.relative_error
            ));
        }
        out.push_str(&format!(
            "worst relative error {:.3e}, tolerance {:.0e} ({} adjoint, f64 differences with h = {:.0e} * max(1, |u|)): {}\n",
            self.worst,
            self.rule.tolerance,
            precision.name(),
            self.rule.relative_step,
            if self.passed() { "ok" } else { "FAILED" }
        ));
        out
    }
}

/// The `(vehicle, step, component)` of `n` components spread evenly over `shape` (all of them
/// if `n` is at least their number).
pub fn picks(shape: &ControlShape, n: usize) -> Vec<(usize, usize, usize)> {
    let total = shape.len();
    let n = n.min(total);
    (0..n)
        .map(|s| {
            let mut flat = if n == 1 { total / 2 } else { s * (total - 1) / (n - 1) };
            for (v, &dim) in shape.dims.iter().enumerate() {
                let here = dim * shape.steps;
                if flat < here {
                    return (v, flat / dim, flat % dim);
                }
                flat -= here;
            }
            (0, 0, 0)
        })
        .collect()
}

/// Runs the check at `controls`: the adjoint gradient of `adjoint` (precision `T`) against
/// central differences of `reference` (the same scenario loaded in `f64`) on `samples`
/// components, with `rule`.
pub fn run<T: Real>(
    adjoint: &mut Session<'_, T>,
    reference: &mut Session<'_, f64>,
    controls: &HostControls<T>,
    samples: usize,
    rule: Rule,
) -> dao_core::Result<Check> {
    let mut grad = Box::new(HostControls::<T>::empty());
    adjoint.gradient(controls, &mut grad)?;
    let scale = grad.max_abs().as_f64();
    // The same point in f64 (exactly: every f32 is an f64).
    let table = adjoint.shape().table(controls);
    let mut u = reference.controls_of(&table)?;
    let mut out = Vec::new();
    for (vehicle, step, component) in picks(adjoint.shape(), samples) {
        let base = u.get(vehicle, step)?;
        let x = base[component];
        let h = rule.relative_step * x.abs().max(1.0);
        let (up, down) = (x + h, x - h);
        let mut at = |value: f64, u: &mut HostControls<f64>| {
            let mut c = base;
            c[component] = value;
            u.set(vehicle, step, c)?;
            reference.cost(u).map(|c| c.total)
        };
        let (j_up, j_down) = (at(up, &mut u)?, at(down, &mut u)?);
        u.set(vehicle, step, base)?;
        let fd = (j_up - j_down) / (up - down);
        let g = grad.get(vehicle, step)?[component].as_f64();
        let denom = g.abs().max(fd.abs()).max(FLOOR * scale);
        let relative_error = if denom > 0.0 { (g - fd).abs() / denom } else { 0.0 };
        out.push(Sample { vehicle, step, component, adjoint: g, finite_difference: fd, relative_error });
    }
    let worst =
        out.iter().fold(0.0f64, |m, s| if s.relative_error.is_nan() { f64::INFINITY } else { m.max(s.relative_error) });
    Ok(Check { samples: out, worst, rule })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn picks_spread_over_vehicles_and_steps() {
        let shape = ControlShape { steps: 10, dims: vec![2, 2] };
        let p = picks(&shape, 4);
        assert_eq!(p, vec![(0, 0, 0), (0, 6, 1), (1, 3, 0), (1, 9, 1)]);
        assert_eq!(picks(&shape, 1), vec![(1, 0, 0)]);
        assert_eq!(picks(&shape, 100).len(), 40);
        assert!(picks(&ControlShape { steps: 3, dims: vec![] }, 5).is_empty());
    }
}

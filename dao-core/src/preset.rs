//! The paper's example (its section V) as a ready-made problem, with the values docs/math.md
//! section 13 fixes where the paper leaves them open.
//!
//! `G x G` points over `[0, 100]^2`, `a = sqrt(1.01)`, `w = 0`, `t = 1`, `K = F = S` steps of
//! `dt = 1`, two point-mass vehicles with drag starting at rest at `(0, 0)`, cameras with the
//! same `beta` and `eps = 0.001`, `Qu = I`, and one of three priors. The initial controls are the
//! "arc": vehicle 1 pushes with `0.35 (cos th_k, sin th_k)`, `th_k = (pi/2) k / (S - 1)`, and
//! vehicle 2 is its mirror image about the diagonal.

use heapless::Vec;

use crate::Real;
use crate::controls::ControlsIn;
use crate::dynamics::{Control, Dynamics, Linear, State};
use crate::error::{Error, Result};
use crate::field::{Bump, CellValue, Field, MAX_BUMPS};
use crate::grid::Grid;
use crate::problem::Problem;
use crate::sensor::Sensor;
use crate::storage::Layout;
use crate::vehicle::Vehicle;

/// The three priors of the paper's example.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Prior {
    /// `p0 = 1` everywhere.
    Uniform,
    /// Three Gaussian bumps and no floor.
    Bumps,
    /// `1 +` the three bumps.
    Sum,
}

/// The paper's three bumps `(amplitude, centre, width)`.
pub const PAPER_BUMPS: [(f64, [f64; 2], f64); 3] =
    [(3.0, [30.0, 60.0], 10.0), (2.0, [65.0, 35.0], 8.0), (1.0, [80.0, 80.0], 5.0)];

/// The paper's camera regularisation `eps` (length units²).
pub const PAPER_EPS: f64 = 0.001;

/// Magnitude of the arc controls.
pub const ARC_PUSH: f64 = 0.35;

/// The prior `p0` of the paper's example.
pub fn paper_prior<T: Real>(prior: Prior) -> Result<CellValue<'static, T>> {
    let base = match prior {
        Prior::Uniform => return Ok(CellValue::Uniform(T::ONE)),
        Prior::Bumps => T::ZERO,
        Prior::Sum => T::ONE,
    };
    let mut bumps: Vec<Bump<T>, MAX_BUMPS> = Vec::new();
    for (a, c, s) in PAPER_BUMPS {
        let b = Bump { amplitude: T::of_f64(a), center: [T::of_f64(c[0]), T::of_f64(c[1])], width: T::of_f64(s) };
        bumps.push(b).map_err(|_| Error::Capacity { what: "bumps", got: PAPER_BUMPS.len(), max: MAX_BUMPS })?;
    }
    Ok(CellValue::Bumps { base, bumps })
}

/// The paper's problem on a `grid x grid` grid with `steps` steps and camera `beta`.
pub fn paper<T: Real, const NV: usize>(
    prior: Prior,
    beta: T,
    grid: usize,
    steps: usize,
) -> Result<Problem<'static, T, NV>> {
    let g = Grid::square(grid, T::of_f64(100.0))?;
    let field = Field {
        a: CellValue::Uniform(T::of_f64(1.01).sqrt()),
        w: CellValue::Uniform(T::ZERO),
        p0: paper_prior(prior)?,
        t: CellValue::Uniform(T::ONE),
    };
    let dynamics = Dynamics::Linear(Linear::point_mass_with_drag(T::ONE)?);
    let vehicle = Vehicle::new(dynamics, Sensor::camera(beta, T::of_f64(PAPER_EPS)), State::zeros(), T::ONE);
    let mut fleet = Vec::new();
    for _ in 0..2 {
        fleet.push(vehicle.clone()).map_err(|_| Error::Capacity { what: "vehicles", got: 2, max: NV })?;
    }
    Problem::new(g, field, steps, steps, fleet)
}

/// The arc controls of the paper's example for two vehicles over `steps` steps, written into
/// `out` (reshaped to 2 x `steps`).
pub fn arc_controls<T: Real, L: Layout>(steps: usize, out: &mut ControlsIn<T, L>) -> Result<()> {
    out.reset(2, steps)?;
    let push = T::of_f64(ARC_PUSH);
    let span = T::of_usize(steps.saturating_sub(1).max(1));
    for k in 0..steps {
        let th = T::frac_pi_2() * T::of_usize(k) / span;
        let (s, c) = th.sin_cos_libm();
        out.set(0, k, Control::new(push * c, push * s))?;
        out.set(1, k, Control::new(push * s, push * c))?;
    }
    Ok(())
}

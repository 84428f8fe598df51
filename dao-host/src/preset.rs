//! Ready-made scenarios, built on the host as [`HostScenario`]s.
//!
//! [`paper`] is the paper's example with the values `dao-math.md` section 8 fixes, written as a
//! scenario file so that it can be edited, encoded and radioed like any other. It takes every
//! number from [`dao_core::preset`] (the bumps, the camera's `eps`, the arc controls), so the
//! scenario loads to the same problem and controls as `dao_core::preset::paper` and
//! `dao_core::preset::arc_controls`.

use dao_core::controls::Controls;
use dao_core::field::MAX_BUMPS;
use dao_core::preset::{PAPER_BUMPS, PAPER_EPS, Prior, arc_controls};
use dao_core::scenario::{
    BumpSpec, CellSpec, DynamicsSpec, FORMAT_VERSION, FieldSpec, GridSpec, HorizonSpec, OptimizerSpec, SensorSpec,
    VehicleSpec, WIRE_VEHICLES,
};
use dao_core::vehicle::{CONTROL_CAP, STATE_CAP};
use dao_core::{Error, Location};

use crate::capacity::STEPS;
use crate::float_vec::FloatVec;
use crate::scenario::HostScenario;

/// Side of the paper's square domain `[0, 100]^2` (length units).
pub const PAPER_SIDE: f64 = 100.0;

/// The choices of the paper preset.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PaperOptions {
    /// The prior `p0`.
    pub prior: Prior,
    /// The cameras' `beta` (`> 0`; 0.1 is the paper's wide view, 1 its narrow view).
    pub beta: f64,
    /// Points per side `G >= 2`.
    pub grid: u32,
    /// Steps `K = F = S >= 1`.
    pub steps: u32,
}

impl Default for PaperOptions {
    /// `bumps`, `beta = 0.1`, `G = 101`, `S = 300`: the paper's example.
    fn default() -> Self {
        Self { prior: Prior::Bumps, beta: 0.1, grid: 101, steps: 300 }
    }
}

/// The paper's scenario (dao-math.md section 8): `G x G` points over `[0, 100]^2`,
/// `a = sqrt(1.01)`, `w = 0`, `t = 1`, `K = F = S`, two point masses with `dt = 1` at rest at
/// `(0, 0)`, cameras with `beta` and `eps = 0.001`, `Qu = I`, no limits, the arc controls
/// written out, and the default optimiser settings.
///
/// Fails on `G < 2`, `S = 0` or `S` above the host's step capacity. (Other rules, such as
/// `beta > 0`, are checked when the scenario is loaded, like those of any scenario.)
pub fn paper(options: &PaperOptions) -> Result<HostScenario, Error> {
    let g = options.grid;
    if g < 2 {
        return Err(Error::Invalid {
            at: Location::field("grid.nx"),
            rule: "a square grid needs >= 2 points per side",
        });
    }
    let steps = options.steps as usize;
    let mut arc = Box::new(Controls::<f64, 2, STEPS>::empty());
    arc_controls(steps, &mut arc)?;
    let spacing = PAPER_SIDE / f64::from(g - 1);
    let p0 = match options.prior {
        Prior::Uniform => CellSpec::Uniform(1.0),
        Prior::Bumps => CellSpec::Bumps { base: 0.0, bumps: paper_bumps()? },
        Prior::Sum => CellSpec::Bumps { base: 1.0, bumps: paper_bumps()? },
    };
    let mut vehicles = heapless::Vec::new();
    for v in 0..2 {
        let controls: Vec<f64> = arc.vehicle(v).iter().flatten().copied().collect();
        let vehicle = VehicleSpec {
            dynamics: DynamicsSpec::PointMass { dt: 1.0 },
            sensor: SensorSpec::Camera { beta: options.beta, eps: PAPER_EPS },
            initial: heapless::Vec::from_slice(&[0.0; 4]).map_err(|_| Error::Capacity {
                what: "vehicle state",
                got: 4,
                max: STATE_CAP,
            })?,
            control_weight: heapless::Vec::from_slice(&[1.0, 0.0, 0.0, 1.0]).map_err(|_| Error::Capacity {
                what: "control weight",
                got: 4,
                max: CONTROL_CAP * CONTROL_CAP,
            })?,
            control_limits: None,
            controls: FloatVec(controls),
            schedule: Default::default(),
            penalties: Default::default(),
        };
        vehicles.push(vehicle).map_err(|_| Error::Capacity { what: "vehicles", got: 2, max: WIRE_VEHICLES })?;
    }
    Ok(HostScenario {
        version: FORMAT_VERSION,
        grid: GridSpec { nx: g, ny: g, origin: [0.0, 0.0], spacing: [spacing, spacing] },
        field: FieldSpec {
            a: CellSpec::Uniform(1.01f64.sqrt()),
            w: CellSpec::Uniform(0.0),
            p0,
            t: CellSpec::Uniform(1.0),
            growth: None,
        },
        horizon: HorizonSpec { steps: options.steps, forecast: options.steps },
        vehicles,
        fixed_sensors: heapless::Vec::new(),
        optimizer: OptimizerSpec::default(),
    })
}

/// The paper's three bumps as wire specs.
fn paper_bumps() -> Result<heapless::Vec<BumpSpec, MAX_BUMPS>, Error> {
    let mut out = heapless::Vec::new();
    for (amplitude, center, width) in PAPER_BUMPS {
        out.push(BumpSpec { amplitude, center, width }).map_err(|_| Error::Capacity {
            what: "bumps",
            got: PAPER_BUMPS.len(),
            max: MAX_BUMPS,
        })?;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use dao_core::preset::ARC_PUSH;

    #[test]
    fn arc_controls_have_the_documented_magnitude_and_mirror() {
        let s = crate::stack::on_large_stack(|| paper(&PaperOptions { grid: 5, steps: 4, ..Default::default() }))
            .unwrap()
            .unwrap();
        let (u1, u2) = (&s.vehicles[0].controls.0, &s.vehicles[1].controls.0);
        assert_eq!(u1.len(), 8);
        for k in 0..4 {
            assert!(((u1[2 * k].powi(2) + u1[2 * k + 1].powi(2)).sqrt() - ARC_PUSH).abs() < 1e-15);
            assert_eq!((u1[2 * k], u1[2 * k + 1]), (u2[2 * k + 1], u2[2 * k]));
        }
        assert_eq!(s.grid.spacing, [25.0, 25.0]);
        assert!(paper(&PaperOptions { grid: 1, ..Default::default() }).is_err());
    }
}

//! The per-cell data of some cells only, for a process that sweeps only their bands (one MPI
//! rank, dao-host's `cli::ranks`), so that its memory falls with the number of processes.
//!
//! [`Held::split`] turns a scenario into a lean one, whose explicit per-cell arrays (`a`, `w`,
//! `p0`, `t`) are replaced by a uniform value, and a [`Held`]: those arrays' values for the
//! cells `first .. first + n`. A process loads the lean scenario, then swaps in
//! [`Held::field`] with [`dao_core::problem::Problem::with_field`]: its cells read the very
//! `f64` values of the full scenario, so its band partials are the same bits, and the sweep
//! refuses any band outside them. Growth estimates and the ensemble engine's data are not
//! split (every process keeps them whole).

use std::ops::Range;

use dao_core::Real;
use dao_core::field::{CellValue, Field};
use dao_core::scenario::{CellSpec, FieldSpec};

use crate::format::float_vec::FloatVec;
use crate::format::scenario::HostScenario;

/// The explicit per-cell values of the cells `first .. first + n`, for the field's four
/// quantities in the order `a`, `w`, `p0`, `t`, kept in their wire form ([`Self::wire`]) so
/// that a received payload becomes a [`Held`] without a copy.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Held {
    first: usize,
    /// The wire form: the first cell (8 bytes, little-endian), then per quantity a flag byte
    /// (1: held) and, when held, the values' length in bytes (8 bytes) and the values as
    /// little-endian `f64`s.
    wire: Vec<u8>,
    /// Per quantity: where its values lie in `wire`, or `None` where the scenario's quantity
    /// is not an explicit array.
    parts: [Option<Range<usize>>; 4],
}

impl Held {
    /// The lean scenario of `scenario` and its values for the cells `cells` (of the grid's
    /// cells): each explicit quantity becomes, in the lean scenario, the uniform value of cell
    /// `cells.start` (a value it already has, so the lean scenario is as valid as the full
    /// one; cell 0's for an empty range), and its values for `cells` go into the [`Held`].
    pub fn split(scenario: &HostScenario, cells: Range<usize>) -> (HostScenario, Self) {
        let f = &scenario.field;
        let mut wire = (cells.start as u64).to_le_bytes().to_vec();
        let mut parts: [Option<Range<usize>>; 4] = Default::default();
        let mut lean = |i: usize, spec: &CellSpec<FloatVec>| match spec {
            CellSpec::Explicit(v) => {
                let part = v.0.get(cells.clone()).unwrap_or_default();
                wire.push(1);
                wire.extend_from_slice(&((part.len() * 8) as u64).to_le_bytes());
                let start = wire.len();
                wire.extend(part.iter().flat_map(|x| x.to_le_bytes()));
                parts[i] = Some(start..wire.len());
                let at = if cells.is_empty() { 0 } else { cells.start };
                CellSpec::Uniform(v.0.get(at).copied().unwrap_or(0.0))
            }
            other => {
                wire.push(0);
                other.clone()
            }
        };
        let field = FieldSpec {
            a: lean(0, &f.a),
            w: lean(1, &f.w),
            p0: lean(2, &f.p0),
            t: lean(3, &f.t),
            growth: f.growth.clone(),
        };
        let lean = HostScenario {
            version: scenario.version,
            grid: scenario.grid,
            field,
            horizon: scenario.horizon,
            vehicles: scenario.vehicles.clone(),
            fixed_sensors: scenario.fixed_sensors.clone(),
            optimizer: scenario.optimizer,
        };
        (lean, Self { first: cells.start, wire, parts })
    }

    /// `base` (the lean scenario's field, loaded) with the held quantities in place of its
    /// uniform stand-ins.
    pub fn field<'a, T: Real>(&'a self, base: &Field<'a, T>) -> Field<'a, T> {
        let pick = |i: usize, lean: &CellValue<'a, T>| match self.parts[i].clone().and_then(|r| self.wire.get(r)) {
            Some(bytes) => CellValue::Held { first: self.first, bytes },
            None => lean.clone(),
        };
        Field { a: pick(0, &base.a), w: pick(1, &base.w), p0: pick(2, &base.p0), t: pick(3, &base.t) }
    }

    /// The wire form (see the struct's field docs).
    pub fn into_wire(self) -> Vec<u8> {
        self.wire
    }

    /// The [`Held`] whose wire form is `wire`, kept as it is; `None` when malformed.
    pub fn from_wire(wire: Vec<u8>) -> Option<Self> {
        let (first, _) = take_u64(&wire)?;
        let mut at = 8;
        let mut parts: [Option<Range<usize>>; 4] = Default::default();
        for part in &mut parts {
            let flag = *wire.get(at)?;
            at += 1;
            if flag == 1 {
                let (len, _) = take_u64(wire.get(at..)?)?;
                at += 8;
                let len = usize::try_from(len).ok().filter(|n| n % 8 == 0 && *n <= wire.len() - at)?;
                *part = Some(at..at + len);
                at += len;
            } else if flag != 0 {
                return None;
            }
        }
        (at == wire.len()).then_some(Self { first: usize::try_from(first).ok()?, wire, parts })
    }
}

/// A little-endian `u64` at the start of `bytes`, and the bytes after it.
fn take_u64(bytes: &[u8]) -> Option<(u64, &[u8])> {
    let (head, rest) = bytes.split_first_chunk::<8>()?;
    Some((u64::from_le_bytes(*head), rest))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::format::scenario;
    use crate::preset::{self, PaperOptions};
    use crate::session::Session;
    use dao_core::sweep::BAND_CELLS;

    /// The paper preset with an explicit `a` and `t` beside its bumps prior.
    fn explicit_paper() -> HostScenario {
        let mut s = preset::paper(&PaperOptions { grid: 41, steps: 30, ..PaperOptions::default() }).unwrap();
        let cells = s.grid.nx as usize * s.grid.ny as usize;
        s.field.a = CellSpec::Explicit(FloatVec((0..cells).map(|j| 1.0 - 1e-4 * (j % 7) as f64).collect()));
        s.field.t = CellSpec::Explicit(FloatVec((0..cells).map(|j| 0.5 + (j % 3) as f64).collect()));
        s
    }

    #[test]
    fn a_lean_scenario_with_its_held_band_gives_the_band_s_bits() {
        let full = explicit_paper();
        let bytes = scenario::to_postcard(&full).unwrap();
        let whole = Session::<f64>::load(&bytes).unwrap();
        let problem = &whole.loaded().problem;
        let band = problem.grid().band(1, BAND_CELLS);
        let (lean, held) = Held::split(&full, band.clone());
        assert!(held.parts.iter().any(Option::is_some), "the band holds explicit per-cell arrays");
        let held = Held::from_wire(held.into_wire()).unwrap();
        let lean_bytes = scenario::to_postcard(&lean).unwrap();
        assert!(lean_bytes.len() < bytes.len() / 2, "{} of {}", lean_bytes.len(), bytes.len());
        let part = Session::<f64>::load(&lean_bytes).unwrap();
        let field = held.field(part.loaded().problem.field());
        let part = part.loaded().problem.clone().with_field(field).unwrap();
        assert_eq!(part.held(), band);
        for j in band.clone() {
            let z = problem.grid().position(j);
            for (a, b) in [(&part.field().a, &problem.field().a), (&part.field().t, &problem.field().t)] {
                assert_eq!(a.at(j, z).unwrap().to_bits(), b.at(j, z).unwrap().to_bits(), "cell {j}");
            }
        }
        assert!(part.field().a.at(band.end, problem.grid().position(band.end)).is_err());
    }

    #[test]
    fn malformed_held_bytes_are_refused() {
        let (_, held) = Held::split(&explicit_paper(), 0..10);
        let bytes = held.clone().into_wire();
        assert_eq!(Held::from_wire(bytes.clone()).as_ref(), Some(&held));
        assert!(Held::from_wire(bytes[..bytes.len() - 1].to_vec()).is_none());
        assert!(Held::from_wire(bytes[..5].to_vec()).is_none());
        let mut longer = bytes.to_vec();
        longer.push(0);
        assert!(Held::from_wire(longer).is_none());
        let mut bad = bytes.to_vec();
        bad[8] = 7;
        assert!(Held::from_wire(bad).is_none());
    }
}

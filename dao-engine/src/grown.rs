//! The host's storage layout: rows allocated for the shape a scenario asks for, at run time.
//!
//! dao-core's types keep everything that grows with vehicles and steps in a
//! [`Layout`](dao_core::storage::Layout)'s storage. A device uses fixed arrays; the host uses
//! [`Grown`], whose tables and lists are `Vec`s that make room for the rows and columns a
//! problem needs the first time it needs them, keep what they hold when they grow, and never
//! shrink. So a process holds the vehicles, steps and L-BFGS pairs its scenario uses and
//! nothing more: a 2-vehicle, 300-step plan a few hundred kilobytes, a 40-vehicle, 10,000-step
//! plan what that shape takes. The kernels are the core's, so the bits are those of a device
//! with the same lanes and pairs.

use core::fmt::Debug;

use dao_core::Result;
use dao_core::storage::{Layout, List, Table, Zero};

/// The host's layout (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Grown;

impl Layout for Grown {
    type Vehicles<E: Clone + Debug + PartialEq + Send + Sync> = GrownList<E>;
    type ByVehicle<E: Zero + PartialEq> = GrownTable<E>;
    type ByStep<E: Zero + PartialEq> = GrownTable<E>;
    type Steps<E: Zero + PartialEq> = GrownTable<E>;
}

/// Rows of `stride` entries in a `Vec`, grown on demand.
#[derive(Debug, Clone, PartialEq)]
pub struct GrownTable<E> {
    stride: usize,
    entries: Vec<E>,
}

impl<E: Zero + PartialEq> Table<E> for GrownTable<E> {
    const EMPTY: Self = Self { stride: 0, entries: Vec::new() };

    fn stride(&self) -> usize {
        self.stride
    }

    fn entries(&self) -> &[E] {
        &self.entries
    }

    fn entries_mut(&mut self) -> &mut [E] {
        &mut self.entries
    }

    fn reserve(&mut self, rows: usize, cols: usize, names: (&'static str, &'static str)) -> Result<()> {
        // Not a compiled capacity: the entry count itself does not fit in a `usize`.
        let overflow = dao_core::Error::Invalid {
            at: dao_core::Location::field(names.0),
            rule: "too many entries for this machine's addresses (rows x columns overflow)",
        };
        // Within the memory allowance, and allocated fallibly: a shape no machine holds is an
        // error value, never an aborted process.
        let too_big = dao_core::Error::Invalid {
            at: dao_core::Location::field(names.0),
            rule: "the storage for this many vehicles and steps is beyond the memory limit (DAO_MEMORY_LIMIT)",
        };
        let fits = |n: usize| {
            let bytes = (n as u64).saturating_mul(core::mem::size_of::<E>() as u64);
            if bytes <= crate::footprint::memory_allowance() { Ok(()) } else { Err(too_big) }
        };
        if cols > self.stride {
            // Lay the stored rows out again with the wider stride, each entry at its (row, col).
            let held = self.entries.len().checked_div(self.stride).unwrap_or(0);
            let n = rows.max(held).checked_mul(cols).ok_or(overflow)?;
            fits(n)?;
            let mut wider = Vec::new();
            wider.try_reserve_exact(n).map_err(|_| too_big)?;
            wider.resize(n, E::ZERO);
            if self.stride > 0 {
                for (old, new) in self.entries.chunks_exact(self.stride).zip(wider.chunks_exact_mut(cols)) {
                    new.iter_mut().zip(old).for_each(|(d, s)| *d = *s);
                }
            }
            self.entries = wider;
            self.stride = cols;
        }
        let n = rows.checked_mul(self.stride).ok_or(overflow)?;
        if self.entries.len() < n {
            fits(n)?;
            self.entries.try_reserve_exact(n - self.entries.len()).map_err(|_| too_big)?;
            self.entries.resize(n, E::ZERO);
        }
        Ok(())
    }
}

/// A list in a `Vec`.
#[derive(Debug, Clone, PartialEq)]
pub struct GrownList<E>(Vec<E>);

impl<E> core::ops::Deref for GrownList<E> {
    type Target = [E];

    fn deref(&self) -> &[E] {
        &self.0
    }
}

impl<E: Clone + Debug + PartialEq + Send + Sync> List<E> for GrownList<E> {
    type Like<F: Clone + Debug + PartialEq + Send + Sync> = GrownList<F>;
    const EMPTY: Self = Self(Vec::new());

    fn as_slice(&self) -> &[E] {
        &self.0
    }

    fn push(&mut self, e: E, _what: &'static str) -> Result<()> {
        self.0.push(e);
        Ok(())
    }

    fn reserve(&mut self, n: usize, _what: &'static str) -> Result<()> {
        self.0.reserve(n.saturating_sub(self.0.len()));
        Ok(())
    }

    fn remove(&mut self, i: usize) {
        if i < self.0.len() {
            self.0.remove(i);
        }
    }

    fn clear(&mut self) {
        self.0.clear();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Widening keeps every entry at its row and column; a narrower request keeps the stride.
    #[test]
    fn tables_grow_keeping_their_entries() {
        let mut t = <GrownTable<f64> as Table<f64>>::EMPTY;
        assert_eq!(t.entries().len(), 0);
        t.reserve(2, 2, ("vehicles", "steps")).unwrap();
        t.row_mut(0).copy_from_slice(&[1.0, 2.0]);
        t.row_mut(1).copy_from_slice(&[3.0, 4.0]);
        t.reserve(3, 3, ("vehicles", "steps")).unwrap();
        assert_eq!(t.row(0), &[1.0, 2.0, 0.0]);
        assert_eq!(t.row(1), &[3.0, 4.0, 0.0]);
        assert_eq!(t.row(2), &[0.0; 3]);
        t.reserve(1, 1, ("vehicles", "steps")).unwrap();
        assert_eq!((t.stride(), t.entries().len()), (3, 9));
        let e = t.reserve(usize::MAX, 5, ("vehicles", "steps"));
        let vehicles = dao_core::Location::field("vehicles");
        assert!(matches!(e, Err(dao_core::Error::Invalid { at, .. }) if at == vehicles), "{e:?}");
        // A shape that fits the addresses but not the memory limit is refused before allocating.
        let e = t.reserve(1 << 40, 3, ("vehicles", "steps"));
        assert!(matches!(e, Err(dao_core::Error::Invalid { rule, .. }) if rule.contains("DAO_MEMORY_LIMIT")), "{e:?}");
        assert_eq!(t.entries().len(), 9);
    }
}

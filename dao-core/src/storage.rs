//! Who owns the storage that grows with vehicles and steps, and how it is laid out.
//!
//! Every type that keeps something per vehicle or per step (a plan, the rollout, the sweep's
//! scratch, a band's partial, the fleet) is generic over a [`Layout`], which names the storage
//! behind it, as heapless's containers are generic over their storage:
//!
//! - [`Fixed<NV, NK>`]: arrays sized by const generics, at most `NV` vehicles and `NK` steps,
//!   with `const` constructors, so that firmware keeps its planner in a `static`; a shape past
//!   the capacity is an [`Error::Capacity`] value. The core's usual names (`Controls<T, NV, NK>`,
//!   `Workspace<T, NV, NK, B>`, `Planner<T, NV, NK>`, ...) are this layout.
//! - a host's layout (dao-engine's `Grown`), whose storage is allocated for the shape the
//!   scenario asks for, at run time, and nothing more.
//!
//! The arithmetic never sees which: kernels read and write rows of a [`Table`] (a flat slice
//! with a row stride) and the entries of a [`List`], so the same inputs give the same bits under
//! every layout.

use core::fmt::Debug;

use crate::error::{Result, fits};

/// A value with a `const` zero, from which empty fixed storage is built.
pub trait Zero: Copy + Debug + Send + Sync {
    /// All bits of every component zero.
    const ZERO: Self;
}

impl<T: crate::Real> Zero for T {
    const ZERO: Self = <T as crate::Real>::ZERO;
}

impl<E: Zero, const N: usize> Zero for [E; N] {
    const ZERO: Self = [E::ZERO; N];
}

/// Rows of entries stored flat, row `r` at `r * stride()..(r + 1) * stride()`. What the rows
/// and columns are (vehicles and steps, or steps and vehicles) the [`Layout`] item says.
pub trait Table<E>: Clone + Debug + PartialEq + Send + Sync {
    /// Storage with nothing reserved for growing layouts, all zeros for fixed ones. Usable in
    /// `const` contexts.
    const EMPTY: Self;

    /// Entries per row.
    fn stride(&self) -> usize;

    /// Every stored entry, row after row.
    fn entries(&self) -> &[E];

    /// Every stored entry, mutably.
    fn entries_mut(&mut self) -> &mut [E];

    /// Makes room for `rows x cols` entries, keeping the entry at every `(row, col)` that was
    /// stored (new entries are zero). `names` are the two sizes' names in errors.
    ///
    /// # Errors
    ///
    /// [`crate::Error::Capacity`] naming `names.0` or `names.1` when fixed storage has fewer
    /// rows or columns; nothing changes then.
    fn reserve(&mut self, rows: usize, cols: usize, names: (&'static str, &'static str)) -> Result<()>;

    /// Row `r` (empty past the stored rows).
    #[inline]
    fn row(&self, r: usize) -> &[E] {
        let s = self.stride();
        let start = r.saturating_mul(s);
        self.entries().get(start..start.saturating_add(s)).unwrap_or(&[])
    }

    /// Row `r`, mutably (empty past the stored rows).
    #[inline]
    fn row_mut(&mut self, r: usize) -> &mut [E] {
        let s = self.stride();
        let start = r.saturating_mul(s);
        self.entries_mut().get_mut(start..start.saturating_add(s)).unwrap_or(&mut [])
    }
}

impl<E: Zero + PartialEq, const C: usize, const R: usize> Table<E> for [[E; C]; R] {
    const EMPTY: Self = [[E::ZERO; C]; R];

    #[inline]
    fn stride(&self) -> usize {
        C
    }

    #[inline]
    fn entries(&self) -> &[E] {
        self.as_flattened()
    }

    #[inline]
    fn entries_mut(&mut self) -> &mut [E] {
        self.as_flattened_mut()
    }

    fn reserve(&mut self, rows: usize, cols: usize, names: (&'static str, &'static str)) -> Result<()> {
        fits(names.0, rows, R)?;
        fits(names.1, cols, C)
    }

    #[inline]
    fn row(&self, r: usize) -> &[E] {
        self.get(r).map_or(&[], |row| row.as_slice())
    }

    #[inline]
    fn row_mut(&mut self, r: usize) -> &mut [E] {
        self.get_mut(r).map_or(&mut [], |row| row.as_mut_slice())
    }
}

/// A list of entries in order (the fleet's vehicles, their prepared sensors).
pub trait List<E>: Clone + Debug + PartialEq + Send + Sync {
    /// A list of other entries with the same room (a fixed list's capacity, a growing list).
    type Like<F: Clone + Debug + PartialEq + Send + Sync>: List<F>;

    /// The empty list. Usable in `const` contexts.
    const EMPTY: Self;

    /// The entries.
    fn as_slice(&self) -> &[E];

    /// Appends `e`.
    ///
    /// # Errors
    ///
    /// [`crate::Error::Capacity`] naming `what` when fixed storage is full; the list is
    /// unchanged then.
    fn push(&mut self, e: E, what: &'static str) -> Result<()>;

    /// Makes room for `n` entries in all.
    ///
    /// # Errors
    ///
    /// [`crate::Error::Capacity`] naming `what` when fixed storage holds fewer.
    fn reserve(&mut self, n: usize, what: &'static str) -> Result<()>;

    /// Removes entry `i`, moving the later ones up one place (nothing happens past the end).
    fn remove(&mut self, i: usize);

    /// Removes every entry.
    fn clear(&mut self);
}

impl<E: Clone + Debug + PartialEq + Send + Sync, const N: usize> List<E> for heapless::Vec<E, N> {
    type Like<F: Clone + Debug + PartialEq + Send + Sync> = heapless::Vec<F, N>;
    const EMPTY: Self = heapless::Vec::new();

    #[inline]
    fn as_slice(&self) -> &[E] {
        self
    }

    fn push(&mut self, e: E, what: &'static str) -> Result<()> {
        let got = self.len().saturating_add(1);
        heapless::Vec::push(self, e).map_err(|_| crate::Error::Capacity { what, got, max: N })
    }

    fn reserve(&mut self, n: usize, what: &'static str) -> Result<()> {
        fits(what, n, N)
    }

    fn remove(&mut self, i: usize) {
        if i < self.len() {
            heapless::Vec::remove(self, i);
        }
    }

    fn clear(&mut self) {
        heapless::Vec::clear(self);
    }
}

/// Where the per-vehicle and per-step storage of the core's types lives (see the module docs).
pub trait Layout: Sized + Send + Sync + 'static {
    /// One entry per vehicle: the fleet and its prepared sensors.
    type Vehicles<E: Clone + Debug + PartialEq + Send + Sync>: List<E>;
    /// One entry per vehicle (rows) and step (columns): plans, states, positions,
    /// sensitivities.
    type ByVehicle<E: Zero + PartialEq>: Table<E>;
    /// One entry per step (rows) and vehicle (columns): the sweep's per-vehicle scratch.
    type ByStep<E: Zero + PartialEq>: Table<E>;
    /// One entry per step (rows of one column): the sweep's per-step scratch.
    type Steps<E: Zero + PartialEq>: Table<E>;
}

/// Arrays for at most `NV` vehicles and `NK` steps (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Fixed<const NV: usize, const NK: usize>;

impl<const NV: usize, const NK: usize> Layout for Fixed<NV, NK> {
    type Vehicles<E: Clone + Debug + PartialEq + Send + Sync> = heapless::Vec<E, NV>;
    type ByVehicle<E: Zero + PartialEq> = [[E; NK]; NV];
    type ByStep<E: Zero + PartialEq> = [[E; NV]; NK];
    type Steps<E: Zero + PartialEq> = [[E; 1]; NK];
}

/// The fleet list of layout `L` for precision `T`: what a problem keeps its vehicles in.
pub type Fleet<T, L> = <L as Layout>::Vehicles<crate::vehicle::Vehicle<T>>;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Error;

    /// Fixed tables refuse a shape past their capacity, naming the size, and keep their rows.
    #[test]
    fn fixed_tables_check_their_capacity() {
        let mut t = <[[f64; 3]; 2] as Table<f64>>::EMPTY;
        assert_eq!(t.reserve(2, 3, ("vehicles", "steps")), Ok(()));
        assert_eq!(t.reserve(3, 1, ("vehicles", "steps")), Err(Error::Capacity { what: "vehicles", got: 3, max: 2 }));
        assert_eq!(t.reserve(1, 4, ("vehicles", "steps")), Err(Error::Capacity { what: "steps", got: 4, max: 3 }));
        t.row_mut(1).copy_from_slice(&[1.0, 2.0, 3.0]);
        assert_eq!(t.row(1), &[1.0, 2.0, 3.0]);
        assert_eq!(t.row(2), &[] as &[f64]);
        assert_eq!(t.entries().len(), 6);
        let mut l = <heapless::Vec<u8, 1> as List<u8>>::EMPTY;
        assert_eq!(List::push(&mut l, 7, "vehicles"), Ok(()));
        assert_eq!(List::push(&mut l, 8, "vehicles"), Err(Error::Capacity { what: "vehicles", got: 2, max: 1 }));
        assert_eq!(l.as_slice(), &[7]);
    }
}

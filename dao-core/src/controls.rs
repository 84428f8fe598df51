//! Controls: one value per vehicle, step and control component, in a layout's storage.
//!
//! [`Controls`] holds a plan (the controls `u^i_k`, in the unit of the vehicle model's inputs,
//! for example acceleration for the paper's point mass) and, with the same shape, the gradient
//! `dJ/du^i_k`. Its storage is that of a [`Layout`]: [`Controls<T, NV, NK>`] holds arrays for at
//! most `NV` vehicles and `NK` steps (const generics), a host's layout is sized at run time; the
//! run-time numbers of vehicles and steps live beside the storage and never exceed it. Each entry has
//! [`CONTROL_CAP`] components; a vehicle whose model uses fewer keeps the rest at zero.
//!
//! Memory: `size_of::<Controls<T, NV, NK>>() = NV * NK * CONTROL_CAP * size_of::<T>()` plus two
//! `usize` lengths (pinned by a test).

use crate::Real;
use crate::dynamics::{CONTROL_CAP, Control};
use crate::error::{Error, Result, in_range};
use crate::optimize::Vector;
use crate::storage::{Fixed, Layout, Table};

/// How [`Controls::shift`] fills the steps it frees at the end.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Tail {
    /// With zero controls (coast).
    Zero,
    /// By repeating the last control that remains.
    RepeatLast,
}

/// One `CONTROL_CAP`-vector per vehicle and step, in the storage of layout `L`.
#[derive(Debug, Clone, PartialEq)]
pub struct ControlsIn<T: Real, L: Layout> {
    vehicles: usize,
    steps: usize,
    u: L::ByVehicle<[T; CONTROL_CAP]>,
}

/// Controls in fixed storage for at most `NV` vehicles and `NK` steps.
pub type Controls<T, const NV: usize, const NK: usize> = ControlsIn<T, Fixed<NV, NK>>;

/// The names of the two sizes in capacity errors.
const SIZES: (&str, &str) = ("vehicles", "steps");

impl<T: Real, L: Layout> ControlsIn<T, L> {
    /// No vehicles, no steps. A `const fn`, so it can initialise a `static`.
    pub const fn empty() -> Self {
        Self { vehicles: 0, steps: 0, u: <L::ByVehicle<[T; CONTROL_CAP]> as Table<_>>::EMPTY }
    }

    /// All zeros for `vehicles` vehicles over `steps` steps.
    pub fn zeros(vehicles: usize, steps: usize) -> Result<Self> {
        let mut c = Self::empty();
        c.reset(vehicles, steps)?;
        Ok(c)
    }

    /// Reshapes to `vehicles x steps` and sets every entry to zero, without moving fixed
    /// storage (growing storage makes room first).
    pub fn reset(&mut self, vehicles: usize, steps: usize) -> Result<()> {
        self.u.reserve(vehicles, steps, SIZES)?;
        self.vehicles = vehicles;
        self.steps = steps;
        // Only the new shape is ever read, so only it is cleared: the cost follows the
        // problem's size, not the capacity.
        for v in 0..vehicles {
            self.u.row_mut(v).iter_mut().take(steps).for_each(|e| *e = [T::ZERO; CONTROL_CAP]);
        }
        Ok(())
    }

    /// Number of vehicles.
    pub fn vehicles(&self) -> usize {
        self.vehicles
    }

    /// Number of steps.
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// Entry of vehicle `v` at step `k`.
    ///
    /// # Errors
    ///
    /// [`Error::OutOfRange`] at `controls.vehicle` or `controls.step` when `(v, k)` is outside
    /// the shape `vehicles x steps`.
    #[inline]
    pub fn get(&self, v: usize, k: usize) -> Result<Control<T>> {
        in_range("controls.vehicle", v, self.vehicles)?;
        in_range("controls.step", k, self.steps)?;
        let e = self.u.row(v).get(k).ok_or(Error::OutOfRange { what: "controls.step", index: k, len: self.steps })?;
        Ok(Control::from(*e))
    }

    /// Sets the entry of vehicle `v` at step `k`.
    ///
    /// # Errors
    ///
    /// [`Error::OutOfRange`] as [`Self::get`]; nothing is written then.
    #[inline]
    pub fn set(&mut self, v: usize, k: usize, value: Control<T>) -> Result<()> {
        let (vehicles, steps) = (self.vehicles, self.steps);
        in_range("controls.vehicle", v, vehicles)?;
        in_range("controls.step", k, steps)?;
        let e =
            self.u.row_mut(v).get_mut(k).ok_or(Error::OutOfRange { what: "controls.step", index: k, len: steps })?;
        *e = value.into();
        Ok(())
    }

    /// The used steps of vehicle `v`, `steps` entries of `CONTROL_CAP` components (empty for a
    /// vehicle outside the shape, which has no controls).
    pub fn vehicle(&self, v: usize) -> &[[T; CONTROL_CAP]] {
        let n = if v < self.vehicles { self.steps } else { 0 };
        self.u.row(v).get(..n).unwrap_or(&[])
    }

    /// The used steps of vehicle `v`, mutably (empty outside the shape).
    pub fn vehicle_mut(&mut self, v: usize) -> &mut [[T; CONTROL_CAP]] {
        let n = if v < self.vehicles { self.steps } else { 0 };
        self.u.row_mut(v).get_mut(..n).unwrap_or(&mut [])
    }

    /// Shifts the plan `m` steps earlier for receding-horizon use: drops the first `m` controls
    /// of every vehicle and fills the last `m` steps as `tail` says. The shape is unchanged;
    /// `m >= steps` leaves only the tail.
    pub fn shift(&mut self, m: usize, tail: Tail) {
        let steps = self.steps;
        if steps == 0 {
            return;
        }
        let m = m.min(steps);
        let keep = steps.saturating_sub(m);
        for v in 0..self.vehicles {
            let row = self.vehicle_mut(v);
            // `RepeatLast` repeats the plan's last control, the last that remains after the shift
            // (or the last of all when the shift drops every step).
            let fill = match tail {
                Tail::Zero => [T::ZERO; CONTROL_CAP],
                Tail::RepeatLast => row.last().copied().unwrap_or([T::ZERO; CONTROL_CAP]),
            };
            for i in 0..keep {
                if let Some(x) = row.get(i.saturating_add(m)).copied()
                    && let Some(d) = row.get_mut(i)
                {
                    *d = x;
                }
            }
            row.iter_mut().skip(keep).for_each(|e| *e = fill);
        }
    }

    /// Changes the number of steps to `steps` keeping the entries that remain: a shorter plan is
    /// cut at its end, a longer one is filled as `tail` says (`RepeatLast` repeats each vehicle's
    /// last control, or zero when there was none).
    pub fn resize_steps(&mut self, steps: usize, tail: Tail) -> Result<()> {
        self.u.reserve(self.vehicles, steps, SIZES)?;
        let old = self.steps;
        for v in 0..self.vehicles {
            let row = self.u.row_mut(v);
            if steps > old {
                let fill = match (tail, old.checked_sub(1).and_then(|last| row.get(last))) {
                    (Tail::RepeatLast, Some(last)) => *last,
                    _ => [T::ZERO; CONTROL_CAP],
                };
                row.iter_mut().take(steps).skip(old).for_each(|e| *e = fill);
            }
        }
        self.steps = steps;
        Ok(())
    }

    /// Removes vehicle `v`: the vehicles after it move up one place (vehicle `v + 1` becomes
    /// `v`).
    ///
    /// # Errors
    ///
    /// [`Error::OutOfRange`] at `controls.vehicle` when `v` is outside the shape; nothing
    /// changes then.
    pub fn remove_vehicle(&mut self, v: usize) -> Result<()> {
        let n = self.vehicles;
        in_range("controls.vehicle", v, n)?;
        // Move the rows after `v` up one place, entry by entry (no row-sized temporary on the
        // stack, no slice method with a length assertion).
        let stride = self.u.stride();
        let entries = self.u.entries_mut();
        for r in v..n.saturating_sub(1) {
            if let Some((head, tail)) = entries.split_at_mut_checked(r.saturating_add(1).saturating_mul(stride)) {
                let row = head.get_mut(r.saturating_mul(stride)..).unwrap_or(&mut []);
                for (e, x) in row.iter_mut().zip(tail.iter()) {
                    *e = *x;
                }
            }
        }
        self.vehicles = n - 1;
        Ok(())
    }

    /// Largest absolute entry (0 when empty).
    pub fn max_abs(&self) -> T {
        let mut m = T::ZERO;
        for c in Vector::chunks(self) {
            for x in c {
                let a = x.abs();
                if a > m {
                    m = a;
                }
            }
        }
        m
    }
}

impl<T: Real, L: Layout> Vector for ControlsIn<T, L> {
    type Scalar = T;
    const EMPTY: Self = Self::empty();

    fn chunks(&self) -> impl Iterator<Item = &[T]> {
        (0..self.vehicles).map(|v| self.vehicle(v).as_flattened())
    }

    fn chunks_mut(&mut self) -> impl Iterator<Item = &mut [T]> {
        let (n, s) = (self.vehicles, self.steps);
        let stride = self.u.stride().max(1);
        let rows = if self.u.stride() == 0 { 0 } else { n };
        self.u
            .entries_mut()
            .chunks_mut(stride)
            .take(rows)
            .map(move |row| row.get_mut(..s).unwrap_or(&mut []).as_flattened_mut())
    }

    fn copy_from(&mut self, other: &Self) {
        // Fixed storage always has room for a value of its own type; growing storage makes it.
        if self.u.reserve(other.vehicles, other.steps, SIZES).is_err() {
            return;
        }
        self.vehicles = other.vehicles;
        self.steps = other.steps;
        for v in 0..other.vehicles {
            for (d, s) in self.u.row_mut(v).iter_mut().zip(other.vehicle(v)) {
                *d = *s;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::Error;

    #[test]
    fn shape_is_checked_and_storage_is_fixed() {
        assert_eq!(core::mem::size_of::<Controls<f32, 2, 300>>(), 2 * 300 * 2 * 4 + 2 * core::mem::size_of::<usize>());
        assert_eq!(Controls::<f32, 2, 10>::zeros(3, 5), Err(Error::Capacity { what: "vehicles", got: 3, max: 2 }));
        let mut c = Controls::<f64, 2, 10>::zeros(2, 4).unwrap();
        c.set(1, 3, Control::new(1.0, -2.0)).unwrap();
        assert_eq!(c.get(1, 3), Ok(Control::new(1.0, -2.0)));
        assert_eq!(c.max_abs(), 2.0);
        let lens: heapless::Vec<usize, 4> = Vector::chunks(&c).map(|s| s.len()).collect();
        assert_eq!(&lens[..], &[8, 8]);
        let mut d = Controls::<f64, 2, 10>::empty();
        d.copy_from(&c);
        assert_eq!(d, c);
    }

    /// Reading or writing outside the shape is an error, and a failed write changes nothing.
    #[test]
    fn get_and_set_outside_the_shape_are_errors() {
        let mut c = Controls::<f64, 2, 10>::zeros(2, 4).unwrap();
        let before = c.clone();
        let step = |index| Error::OutOfRange { what: "controls.step", index, len: 4 };
        let vehicle = |index| Error::OutOfRange { what: "controls.vehicle", index, len: 2 };
        assert_eq!(c.set(1, 4, Control::new(9.0, 9.0)), Err(step(4)));
        assert_eq!(c.set(2, 0, Control::new(9.0, 9.0)), Err(vehicle(2)));
        // Inside the capacity but outside the shape.
        assert_eq!(c.set(0, 9, Control::new(9.0, 9.0)), Err(step(9)));
        assert_eq!(c.set(7, 70, Control::new(9.0, 9.0)), Err(vehicle(7)));
        assert_eq!(c, before);
        assert_eq!(c.get(1, 4), Err(step(4)));
        assert_eq!(c.get(2, 0), Err(vehicle(2)));
        assert_eq!(c.get(0, usize::MAX), Err(step(usize::MAX)));
        let none = Error::OutOfRange { what: "controls.vehicle", index: 0, len: 0 };
        assert_eq!(Controls::<f64, 2, 10>::empty().get(0, 0), Err(none));
    }

    #[test]
    fn shift_drops_the_head_and_fills_the_tail() {
        let mut c = Controls::<f64, 1, 8>::zeros(1, 4).unwrap();
        for k in 0..4 {
            c.set(0, k, Control::new(k as f64, -(k as f64))).unwrap();
        }
        let mut z = c.clone();
        z.shift(1, Tail::Zero);
        assert_eq!(z.vehicle(0), &[[1.0, -1.0], [2.0, -2.0], [3.0, -3.0], [0.0, 0.0]]);
        let mut r = c.clone();
        r.shift(2, Tail::RepeatLast);
        assert_eq!(r.vehicle(0), &[[2.0, -2.0], [3.0, -3.0], [3.0, -3.0], [3.0, -3.0]]);
        let mut all = c.clone();
        all.shift(9, Tail::RepeatLast);
        assert_eq!(all.vehicle(0), &[[3.0, -3.0]; 4]);
        all.shift(9, Tail::Zero);
        assert_eq!(all.vehicle(0), &[[0.0, 0.0]; 4]);
    }

    #[test]
    fn resize_and_remove_keep_the_rest() {
        let mut c = Controls::<f64, 3, 8>::zeros(3, 3).unwrap();
        for v in 0..3 {
            for k in 0..3 {
                c.set(v, k, Control::new(v as f64, k as f64)).unwrap();
            }
        }
        let mut r = c.clone();
        r.resize_steps(5, Tail::RepeatLast).unwrap();
        assert_eq!(r.vehicle(2), &[[2.0, 0.0], [2.0, 1.0], [2.0, 2.0], [2.0, 2.0], [2.0, 2.0]]);
        r.resize_steps(2, Tail::Zero).unwrap();
        assert_eq!(r.vehicle(1), &[[1.0, 0.0], [1.0, 1.0]]);
        r.resize_steps(3, Tail::Zero).unwrap();
        assert_eq!(r.vehicle(1), &[[1.0, 0.0], [1.0, 1.0], [0.0, 0.0]]);
        assert!(r.resize_steps(9, Tail::Zero).is_err());
        c.remove_vehicle(1).unwrap();
        assert_eq!((c.vehicles(), c.steps()), (2, 3));
        assert_eq!(c.vehicle(0), &[[0.0, 0.0], [0.0, 1.0], [0.0, 2.0]]);
        assert_eq!(c.vehicle(1), &[[2.0, 0.0], [2.0, 1.0], [2.0, 2.0]]);
        assert_eq!(c.remove_vehicle(2), Err(Error::OutOfRange { what: "controls.vehicle", index: 2, len: 2 }));
        assert_eq!(c.vehicles(), 2);
    }
}

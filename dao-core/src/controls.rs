//! Fixed-capacity storage for one value per vehicle, step and control component.
//!
//! [`Controls`] holds a plan (the controls `u^i_k`, in the unit of the vehicle model's inputs,
//! for example acceleration for the paper's point mass) and, with the same shape, the gradient
//! `dJ/du^i_k`. The capacities `NV` (vehicles) and `NK` (steps) are const generics; the run-time
//! numbers of vehicles and steps live beside the storage and never exceed them. Each entry has
//! [`CONTROL_CAP`] components; a vehicle whose model uses fewer keeps the rest at zero.
//!
//! Memory: `size_of::<Controls<T, NV, NK>>() = NV * NK * CONTROL_CAP * size_of::<T>()` plus two
//! `usize` lengths (pinned by a test).

use crate::Real;
use crate::error::{Result, fits};
use crate::optimize::Vector;
use crate::vehicle::{CONTROL_CAP, Control};

/// How [`Controls::shift`] fills the steps it frees at the end.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Tail {
    /// With zero controls (coast).
    Zero,
    /// By repeating the last control that remains.
    RepeatLast,
}

/// One `CONTROL_CAP`-vector per vehicle (at most `NV`) and step (at most `NK`).
#[derive(Debug, Clone, PartialEq)]
pub struct Controls<T, const NV: usize, const NK: usize> {
    vehicles: usize,
    steps: usize,
    u: [[[T; CONTROL_CAP]; NK]; NV],
}

impl<T: Real, const NV: usize, const NK: usize> Controls<T, NV, NK> {
    /// No vehicles, no steps. A `const fn`, so it can initialise a `static`.
    pub const fn empty() -> Self {
        Self { vehicles: 0, steps: 0, u: [[[T::ZERO; CONTROL_CAP]; NK]; NV] }
    }

    /// All zeros for `vehicles` vehicles over `steps` steps.
    pub fn zeros(vehicles: usize, steps: usize) -> Result<Self> {
        let mut c = Self::empty();
        c.reset(vehicles, steps)?;
        Ok(c)
    }

    /// Reshapes to `vehicles x steps` and sets every entry to zero, without moving the storage.
    pub fn reset(&mut self, vehicles: usize, steps: usize) -> Result<()> {
        fits("vehicles", vehicles, NV)?;
        fits("steps", steps, NK)?;
        self.vehicles = vehicles;
        self.steps = steps;
        // Only the new shape is ever read, so only it is cleared: the cost follows the
        // problem's size, not the capacity.
        for row in self.u.iter_mut().take(vehicles) {
            row[..steps].fill([T::ZERO; CONTROL_CAP]);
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

    /// Entry of vehicle `v` at step `k` (zero outside the shape).
    #[inline]
    pub fn get(&self, v: usize, k: usize) -> Control<T> {
        match self.u.get(v).and_then(|row| row.get(k)) {
            Some(e) if v < self.vehicles && k < self.steps => Control::from(*e),
            _ => Control::zeros(),
        }
    }

    /// Sets the entry of vehicle `v` at step `k`; ignored outside the shape.
    #[inline]
    pub fn set(&mut self, v: usize, k: usize, value: Control<T>) {
        if v < self.vehicles
            && k < self.steps
            && let Some(e) = self.u.get_mut(v).and_then(|row| row.get_mut(k))
        {
            *e = value.into();
        }
    }

    /// The used steps of vehicle `v`, `steps` entries of `CONTROL_CAP` components.
    pub fn vehicle(&self, v: usize) -> &[[T; CONTROL_CAP]] {
        let n = if v < self.vehicles { self.steps } else { 0 };
        self.u.get(v).map_or(&[], |row| &row[..n.min(NK)])
    }

    /// The used steps of vehicle `v`, mutably.
    pub fn vehicle_mut(&mut self, v: usize) -> &mut [[T; CONTROL_CAP]] {
        let n = if v < self.vehicles { self.steps } else { 0 };
        match self.u.get_mut(v) {
            Some(row) => &mut row[..n.min(NK)],
            None => &mut [],
        }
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
        for v in 0..self.vehicles {
            let row = self.vehicle_mut(v);
            row.copy_within(m.., 0);
            let fill = match tail {
                Tail::Zero => [T::ZERO; CONTROL_CAP],
                Tail::RepeatLast if m < steps => row[steps - m - 1],
                Tail::RepeatLast => row[steps - 1],
            };
            row[steps - m..].fill(fill);
        }
    }

    /// Changes the number of steps to `steps` keeping the entries that remain: a shorter plan is
    /// cut at its end, a longer one is filled as `tail` says (`RepeatLast` repeats each vehicle's
    /// last control, or zero when there was none).
    pub fn resize_steps(&mut self, steps: usize, tail: Tail) -> Result<()> {
        fits("steps", steps, NK)?;
        let old = self.steps;
        for row in self.u.iter_mut().take(self.vehicles) {
            if steps > old {
                let fill = match (tail, old.checked_sub(1)) {
                    (Tail::RepeatLast, Some(last)) => row[last],
                    _ => [T::ZERO; CONTROL_CAP],
                };
                row[old..steps].fill(fill);
            }
        }
        self.steps = steps;
        Ok(())
    }

    /// Removes vehicle `v`: the vehicles after it move up one place (vehicle `v + 1` becomes
    /// `v`). Ignored if `v` is outside the shape.
    pub fn remove_vehicle(&mut self, v: usize) {
        let n = self.vehicles.min(NV);
        if v >= n {
            return;
        }
        self.u.copy_within(v + 1..n, v);
        self.vehicles = n - 1;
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

impl<T: Real, const NV: usize, const NK: usize> Vector for Controls<T, NV, NK> {
    type Scalar = T;
    const EMPTY: Self = Self::empty();

    fn chunks(&self) -> impl Iterator<Item = &[T]> {
        (0..self.vehicles).map(|v| self.vehicle(v).as_flattened())
    }

    fn chunks_mut(&mut self) -> impl Iterator<Item = &mut [T]> {
        let (n, s) = (self.vehicles.min(NV), self.steps.min(NK));
        self.u.iter_mut().take(n).map(move |row| row[..s].as_flattened_mut())
    }

    fn copy_from(&mut self, other: &Self) {
        self.vehicles = other.vehicles;
        self.steps = other.steps;
        for (dst, src) in self.u.iter_mut().zip(other.u.iter()).take(other.vehicles) {
            dst[..other.steps].copy_from_slice(&src[..other.steps]);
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
        c.set(1, 3, Control::new(1.0, -2.0));
        c.set(1, 4, Control::new(9.0, 9.0)); // outside the shape: ignored
        assert_eq!(c.get(1, 3), Control::new(1.0, -2.0));
        assert_eq!(c.get(1, 4), Control::zeros());
        assert_eq!(c.max_abs(), 2.0);
        let lens: heapless::Vec<usize, 4> = Vector::chunks(&c).map(|s| s.len()).collect();
        assert_eq!(&lens[..], &[8, 8]);
        let mut d = Controls::<f64, 2, 10>::empty();
        d.copy_from(&c);
        assert_eq!(d, c);
    }

    #[test]
    fn shift_drops_the_head_and_fills_the_tail() {
        let mut c = Controls::<f64, 1, 8>::zeros(1, 4).unwrap();
        for k in 0..4 {
            c.set(0, k, Control::new(k as f64, -(k as f64)));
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
                c.set(v, k, Control::new(v as f64, k as f64));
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
        c.remove_vehicle(1);
        assert_eq!((c.vehicles(), c.steps()), (2, 3));
        assert_eq!(c.vehicle(0), &[[0.0, 0.0], [0.0, 1.0], [0.0, 2.0]]);
        assert_eq!(c.vehicle(1), &[[2.0, 0.0], [2.0, 1.0], [2.0, 2.0]]);
        c.remove_vehicle(5);
        assert_eq!(c.vehicles(), 2);
    }
}

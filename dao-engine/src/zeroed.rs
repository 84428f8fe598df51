//! The host's large core storage, allocated as untouched zero pages so that what it costs
//! follows the scenario rather than the compiled capacities.
//!
//! The core's structs are sized by the capacities of [`crate::capacity`] (a
//! [`HostWorkspace<f64>`](crate::capacity::HostWorkspace) is about 18 MB, a
//! [`HostControls<f64>`](crate::capacity::HostControls) 1 MB), but an evaluation only
//! reads and writes the rows of the scenario's vehicles and steps (the core's `clear` and
//! `reset` methods clear in time proportional to the problem). `Box::new(Workspace::new())`
//! may write every byte of the capacity (whether it does is up to the optimiser), and builds
//! the value on the stack first in unoptimised builds. [`boxed`] instead asks the allocator
//! for zeroed memory: an allocation this large that the allocator has not recycled is fresh
//! pages from the operating system, which cost nothing until first touched (recycled memory
//! the allocator clears itself). A process that evaluates a 5 x 5 grid over 5 steps therefore
//! touches a few hundred kilobytes, not the tens of megabytes of the capacities, and builds
//! nothing on the stack.
//!
//! Only the core's storage types can be made so (the trait [`Zeroed`] is sealed): their
//! all-zero bytes in `f32` and `f64` are a valid value, and the same value as their
//! constructor's, which the tests check. For any other scalar (dao-core's `Real` is open) the
//! constructor is used.

use std::any::TypeId;

use dao_core::Real;
use dao_core::controls::Controls;
use dao_core::sweep::{Partial, Sweep};
use dao_core::workspace::Workspace;

/// The core's storage that [`boxed`] allocates: `Controls`, `Partial`, `Sweep` and `Workspace`
/// at any capacities (sealed).
pub trait Zeroed: Sized + sealed::Sealed {
    /// The scalar the storage holds.
    type Scalar: 'static;
    /// The empty value (`Controls::empty`, otherwise `new`).
    fn empty() -> Self;
}

mod sealed {
    /// Seals [`super::Zeroed`]: the safety of [`super::boxed`] rests on the list of types
    /// implementing it, each checked field by field.
    pub trait Sealed {}
}

// Field by field (dao-core's definitions): `Controls` is two `usize` counts (zero: no vehicles,
// no steps, as `Controls::empty`) and an array of `T`; `Partial` is a `T` and an array of `T`;
// `Sweep` is five arrays of `T`; `Workspace` is two arrays of `T`, a `Sweep` and two
// `Partial`s. Zero bytes are a valid `usize` and a valid `f32`/`f64` (`0.0`), hence a valid
// array or struct of them when `T` is `f32` or `f64`. A change to those fields must be checked
// against this list (the tests compare the values).
impl<T: Real, const NV: usize, const NK: usize> sealed::Sealed for Controls<T, NV, NK> {}
impl<T: Real, const NV: usize, const NK: usize> Zeroed for Controls<T, NV, NK> {
    type Scalar = T;
    fn empty() -> Self {
        Controls::empty()
    }
}
impl<T: Real, const NV: usize, const NK: usize> sealed::Sealed for Partial<T, NV, NK> {}
impl<T: Real, const NV: usize, const NK: usize> Zeroed for Partial<T, NV, NK> {
    type Scalar = T;
    fn empty() -> Self {
        Partial::new()
    }
}
impl<T: Real, const NV: usize, const NK: usize, const B: usize> sealed::Sealed for Sweep<T, NV, NK, B> {}
impl<T: Real, const NV: usize, const NK: usize, const B: usize> Zeroed for Sweep<T, NV, NK, B> {
    type Scalar = T;
    fn empty() -> Self {
        Sweep::new()
    }
}
impl<T: Real, const NV: usize, const NK: usize, const B: usize> sealed::Sealed for Workspace<T, NV, NK, B> {}
impl<T: Real, const NV: usize, const NK: usize, const B: usize> Zeroed for Workspace<T, NV, NK, B> {
    type Scalar = T;
    fn empty() -> Self {
        Workspace::new()
    }
}

/// A `V` in its empty state on the heap: zeroed memory, touched only as the core uses it, when
/// its scalar is `f32` or `f64` (the test is resolved at compile time), else built by its
/// constructor. Aborts the process, as `Box::new` does, when the allocation fails.
pub fn boxed<V: Zeroed>() -> Box<V> {
    let scalar = TypeId::of::<V::Scalar>();
    if scalar == TypeId::of::<f32>() || scalar == TypeId::of::<f64>() {
        // SAFETY: `V` is one of the sealed list above, made only of `usize` fields and of
        // `V::Scalar`s and arrays of them; `V::Scalar` is `f32` or `f64`. All-zero bytes are
        // a valid value of each of those, so of `V`.
        unsafe { Box::<V>::new_zeroed().assume_init() }
    } else {
        Box::new(V::empty())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Zeroed memory is the value the constructors build (compared through `Debug`, which shows
    /// every field), at small capacities and in both precisions.
    #[test]
    fn zeroed_storage_is_the_constructors_value() {
        fn same<V: Zeroed + std::fmt::Debug>() {
            assert_eq!(format!("{:?}", boxed::<V>()), format!("{:?}", V::empty()));
        }
        same::<Controls<f64, 3, 5>>();
        same::<Controls<f32, 2, 7>>();
        same::<Partial<f64, 3, 5>>();
        same::<Partial<f32, 2, 4>>();
        same::<Sweep<f64, 3, 5, 4>>();
        same::<Sweep<f32, 2, 3, 8>>();
        same::<Workspace<f64, 3, 5, 4>>();
        same::<Workspace<f32, 2, 3, 8>>();
    }
}

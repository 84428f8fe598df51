//! The scalar type the whole core is generic over.
//!
//! dao-core runs the same code in `f32` (firmware, where an FPU handles single precision) and in
//! `f64` (the host, where results are checked against the float64 reference). [`Real`] gathers
//! what the core needs from a scalar: nalgebra's field operations for the vehicle dynamics, a few
//! constants usable in `const fn`, and lossless-enough conversions from and to `f64` for reading
//! scenarios and reporting results. The transcendental functions come from `libm` through
//! nalgebra, so the results do not depend on a platform maths library.

use core::fmt::{Debug, Display};

use nalgebra::RealField;

/// A floating-point scalar: `f32` or `f64`.
pub trait Real: RealField + Copy + Default + Debug + Display + PartialOrd + 'static {
    /// Zero, usable in `const` contexts (workspace constructors).
    const ZERO: Self;
    /// One.
    const ONE: Self;
    /// The type's name, `"f32"` or `"f64"`, for reports.
    const NAME: &'static str;
    /// Bits of the representation: 32 for `f32`, 64 for `f64`.
    const BITS: u32;
    /// The largest binary exponent of a finite value (127 for `f32`, 1023 for `f64`): the sweep
    /// sizes its products of noise variances by it.
    const MAX_EXPONENT: i32;

    /// Converts from `f64`, rounding to nearest.
    fn of_f64(x: f64) -> Self;
    /// Converts to `f64` exactly.
    fn as_f64(self) -> f64;
    /// Converts a count (step numbers, grid indices) to the scalar.
    fn of_usize(n: usize) -> Self;
    /// `e^x` from `libm`, whatever maths library the platform has, so that a host with std and
    /// a microcontroller compute the same bits (nalgebra's `exp` calls the platform's with std).
    fn exp_libm(self) -> Self;
    /// `(sin x, cos x)` from `libm`, for the same reason.
    fn sin_cos_libm(self) -> (Self, Self);
    /// `e^x - 1` from `libm`, accurate near `x = 0` (the forecast tail's geometric series).
    fn exp_m1_libm(self) -> Self;
    /// `ln(1 + x)` from `libm`, accurate near `x = 0`.
    fn ln_1p_libm(self) -> Self;
}

impl Real for f32 {
    const ZERO: Self = 0.0;
    const ONE: Self = 1.0;
    const NAME: &'static str = "f32";
    const BITS: u32 = 32;
    const MAX_EXPONENT: i32 = f32::MAX_EXP - 1;

    fn of_f64(x: f64) -> Self {
        x as f32
    }
    fn as_f64(self) -> f64 {
        f64::from(self)
    }
    fn of_usize(n: usize) -> Self {
        n as f32
    }
    fn exp_libm(self) -> Self {
        libm::expf(self)
    }
    fn sin_cos_libm(self) -> (Self, Self) {
        libm::sincosf(self)
    }
    fn exp_m1_libm(self) -> Self {
        libm::expm1f(self)
    }
    fn ln_1p_libm(self) -> Self {
        libm::log1pf(self)
    }
}

impl Real for f64 {
    const ZERO: Self = 0.0;
    const ONE: Self = 1.0;
    const NAME: &'static str = "f64";
    const BITS: u32 = 64;
    const MAX_EXPONENT: i32 = f64::MAX_EXP - 1;

    fn of_f64(x: f64) -> Self {
        x
    }
    fn as_f64(self) -> f64 {
        self
    }
    fn of_usize(n: usize) -> Self {
        n as f64
    }
    fn exp_libm(self) -> Self {
        libm::exp(self)
    }
    fn sin_cos_libm(self) -> (Self, Self) {
        libm::sincos(self)
    }
    fn exp_m1_libm(self) -> Self {
        libm::expm1(self)
    }
    fn ln_1p_libm(self) -> Self {
        libm::log1p(self)
    }
}

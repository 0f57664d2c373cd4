//! Small helpers of every controller: saturation and finiteness checks.

// Index loops mirror the math (and the emitted code before this crate).
#![allow(clippy::needless_range_loop)]

use super::real::Real;

/// Saturate an input to `±max`; NaN becomes 0 (passive).
#[inline]
pub fn clamp_input<T: Real>(u: T, max: T) -> T {
    if u.is_nan() {
        T::ZERO
    } else if u > max {
        max
    } else if u < -max {
        -max
    } else {
        u
    }
}

/// Whether every entry is finite.
#[inline]
pub fn all_finite<T: Real, const N: usize>(v: &[T; N]) -> bool {
    let mut ok = true;
    for i in 0..N {
        ok &= v[i].is_finite();
    }
    ok
}

//! The float type a controller runs in: `f64` or `f32` (`[codegen] precision`), with the
//! solver tolerances that depend on it.

use core::fmt::Debug;
use core::ops::{Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Sub, SubAssign};

mod sealed {
    pub trait Sealed {}
    impl Sealed for f64 {}
    impl Sealed for f32 {}
}

/// `f64` or `f32`: the arithmetic the run time uses, and the solver tolerances of that
/// precision (implemented for these two types only).
///
/// The `f64` tolerances sit 10⁵–10⁷ units in the last place above `f64` rounding
/// (ε = 2.2e-16). In `f32` (ε = 1.2e-7) a primal slack or a working-set pivot of a
/// well-scaled QP carries rounding error of a few `n·ε ≈ 1e-6`, so with the `f64` values the
/// solver would call rounding noise infeasibility, add dependent constraints, or never meet
/// its stop test; the `f32` values keep one to two decades of headroom above that noise
/// (`n ≤ 30` variables, rows normalized to a largest entry of 1).
pub trait Real:
    sealed::Sealed
    + Copy
    + Debug
    + PartialEq
    + PartialOrd
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
    + DivAssign
    + 'static
{
    /// `0`.
    const ZERO: Self;
    /// `1`.
    const ONE: Self;
    /// `+∞`.
    const INFINITY: Self;
    /// `−∞`.
    const NEG_INFINITY: Self;
    /// Primal feasibility tolerance on the normalized rows: `âᵢᵀz ≤ b̂ᵢ + PRIMAL_TOL`
    /// (`f64` 1e-9; `f32` 1e-5 ≈ 84 ε₃₂).
    const PRIMAL_TOL: Self;
    /// A working-set pivot below `PIVOT_TOL · Mᵣᵣ` marks a linearly dependent constraint
    /// (`f64` 1e-10; `f32` 1e-5: the pivot's relative rounding error is ≈ `n·ε₃₂` ≤ 4e-6).
    const PIVOT_TOL: Self;
    /// Convergence of the box solver (`qp::solve_box`): a sweep that moves no variable by
    /// more than `BOX_TOL · (1 + max |zᵢ|)` ends it (`f64` 1e-12; `f32` 1e-6 ≈ 8 ε₃₂, above
    /// the rounding of one sweep, or the descent would only stop at its iteration bound).
    const BOX_TOL: Self;
    /// Margin of the slack screen (`qp::PairedRows`): a block is skipped only when each of
    /// its bounds exceeds `SCREEN_MARGIN·(hₙ‖y_head‖∞ + tₙ‖y_tail‖∞)`, which covers the
    /// rounding of the slack's own sum and of the screen (a few dozen units in the last
    /// place, at either precision) many times over (1.0001 in both).
    const SCREEN_MARGIN: Self;

    /// `|x|` (`core`'s, bit for bit).
    fn abs(self) -> Self;
    /// The larger of the two, the number when one is NaN (`core`'s `max`).
    fn max(self, other: Self) -> Self;
    /// The smaller of the two, the number when one is NaN (`core`'s `min`).
    fn min(self, other: Self) -> Self;
    /// `x` rounded to this type (to nearest; exact for `f64`).
    fn from_f64(x: f64) -> Self;
    /// This value as `f64` (exact).
    fn to_f64(self) -> f64;
    /// Whether this is NaN.
    fn is_nan(self) -> bool;
    /// Whether this is neither NaN nor infinite.
    fn is_finite(self) -> bool;
}

impl Real for f64 {
    const ZERO: Self = 0.0;
    const ONE: Self = 1.0;
    const INFINITY: Self = f64::INFINITY;
    const NEG_INFINITY: Self = f64::NEG_INFINITY;
    const PRIMAL_TOL: Self = 1e-9;
    const PIVOT_TOL: Self = 1e-10;
    const BOX_TOL: Self = 1e-12;
    const SCREEN_MARGIN: Self = 1.0001;

    #[inline]
    fn from_f64(x: f64) -> Self {
        x
    }
    #[inline]
    fn to_f64(self) -> f64 {
        self
    }
    #[inline]
    fn abs(self) -> Self {
        f64::abs(self)
    }
    #[inline]
    fn max(self, other: Self) -> Self {
        f64::max(self, other)
    }
    #[inline]
    fn min(self, other: Self) -> Self {
        f64::min(self, other)
    }
    #[inline]
    fn is_nan(self) -> bool {
        f64::is_nan(self)
    }
    #[inline]
    fn is_finite(self) -> bool {
        f64::is_finite(self)
    }
}

impl Real for f32 {
    const ZERO: Self = 0.0;
    const ONE: Self = 1.0;
    const INFINITY: Self = f32::INFINITY;
    const NEG_INFINITY: Self = f32::NEG_INFINITY;
    const PRIMAL_TOL: Self = 1e-5;
    const PIVOT_TOL: Self = 1e-5;
    const BOX_TOL: Self = 1e-6;
    const SCREEN_MARGIN: Self = 1.0001;

    #[inline]
    fn from_f64(x: f64) -> Self {
        x as f32
    }
    #[inline]
    fn to_f64(self) -> f64 {
        f64::from(self)
    }
    #[inline]
    fn abs(self) -> Self {
        f32::abs(self)
    }
    #[inline]
    fn max(self, other: Self) -> Self {
        f32::max(self, other)
    }
    #[inline]
    fn min(self, other: Self) -> Self {
        f32::min(self, other)
    }
    #[inline]
    fn is_nan(self) -> bool {
        f32::is_nan(self)
    }
    #[inline]
    fn is_finite(self) -> bool {
        f32::is_finite(self)
    }
}

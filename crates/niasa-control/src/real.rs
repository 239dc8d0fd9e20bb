//! The floating-point type a law runs in: `f32` or `f64`.
//!
//! Only the operations the laws use. `abs`, `min`, `max` and `clamp` follow `core`'s `f64`
//! semantics exactly (so the f64 path keeps niasa-core's bits); `exp`, `sin` and `powf` are
//! the same functions the simulator calls, written so that they give the same bits on every CPU:
//! for f64 the project's exponential ([`crate::exp`]) and libm's `sin` and `pow` (pure Rust,
//! no platform library); for f32 libm's `expf`, `sinf` and `powf`.

use core::fmt::Debug;
use core::ops::{Add, Mul, Neg, Sub};

/// A floating-point type the laws are generic over (`f32`, `f64`).
pub trait Real:
    Copy
    + Debug
    + Default
    + PartialEq
    + PartialOrd
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + core::ops::Div<Output = Self>
    + Neg<Output = Self>
    + core::iter::Sum
    + Send
    + Sync
{
    /// 0.
    const ZERO: Self;
    /// 1.
    const ONE: Self;
    /// 2.
    const TWO: Self;
    /// The machine epsilon (`f32::EPSILON`, `f64::EPSILON`).
    const EPSILON: Self;
    /// The nearest value to `x` (exact for f64).
    fn from_f64(x: f64) -> Self;
    /// The value widened to f64 (exact).
    fn to_f64(self) -> f64;
    /// The nearest value to the integer `n` (`n as T`).
    fn from_i64(n: i64) -> Self;
    /// The nearest value to the integer `n` (`n as T`).
    fn from_u32(n: u32) -> Self;
    /// Whether the value is neither infinite nor NaN.
    fn is_finite(self) -> bool;
    /// Absolute value (the sign bit cleared).
    fn abs(self) -> Self;
    /// `core`'s `min` (NaN-ignoring).
    fn min(self, other: Self) -> Self;
    /// `core`'s `max` (NaN-ignoring).
    fn max(self, other: Self) -> Self;
    /// `core`'s `clamp`: `lo` below `lo`, `hi` above `hi` (NaN stays NaN); never panics.
    #[inline(always)]
    fn clamp(self, lo: Self, hi: Self) -> Self {
        let mut x = self;
        if x < lo {
            x = lo;
        }
        if x > hi {
            x = hi;
        }
        x
    }
    /// e^self.
    fn exp(self) -> Self;
    /// sin(self) (rad).
    fn sin(self) -> Self;
    /// self^y.
    fn powf(self, y: Self) -> Self;
    /// The smallest whole number `>= self` (exact).
    fn ceil(self) -> Self;
}

impl Real for f32 {
    const ZERO: Self = 0.0;
    const ONE: Self = 1.0;
    const TWO: Self = 2.0;
    const EPSILON: Self = f32::EPSILON;
    #[inline(always)]
    fn from_f64(x: f64) -> Self {
        x as f32
    }
    #[inline(always)]
    fn to_f64(self) -> f64 {
        self as f64
    }
    #[inline(always)]
    fn from_i64(n: i64) -> Self {
        n as f32
    }
    #[inline(always)]
    fn from_u32(n: u32) -> Self {
        n as f32
    }
    #[inline(always)]
    fn is_finite(self) -> bool {
        f32::is_finite(self)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f32::from_bits(self.to_bits() & 0x7fff_ffff)
    }
    #[inline(always)]
    fn min(self, other: Self) -> Self {
        f32::min(self, other)
    }
    #[inline(always)]
    fn max(self, other: Self) -> Self {
        f32::max(self, other)
    }
    #[inline(always)]
    fn exp(self) -> Self {
        libm::expf(self)
    }
    #[inline(always)]
    fn sin(self) -> Self {
        libm::sinf(self)
    }
    #[inline(always)]
    fn powf(self, y: Self) -> Self {
        libm::powf(self, y)
    }
    #[inline(always)]
    fn ceil(self) -> Self {
        libm::ceilf(self)
    }
}

impl Real for f64 {
    const ZERO: Self = 0.0;
    const ONE: Self = 1.0;
    const TWO: Self = 2.0;
    const EPSILON: Self = f64::EPSILON;
    #[inline(always)]
    fn from_f64(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn to_f64(self) -> f64 {
        self
    }
    #[inline(always)]
    fn from_i64(n: i64) -> Self {
        n as f64
    }
    #[inline(always)]
    fn from_u32(n: u32) -> Self {
        n as f64
    }
    #[inline(always)]
    fn is_finite(self) -> bool {
        f64::is_finite(self)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f64::from_bits(self.to_bits() & 0x7fff_ffff_ffff_ffff)
    }
    #[inline(always)]
    fn min(self, other: Self) -> Self {
        f64::min(self, other)
    }
    #[inline(always)]
    fn max(self, other: Self) -> Self {
        f64::max(self, other)
    }
    #[inline(always)]
    fn exp(self) -> Self {
        exp64(self)
    }
    #[inline(always)]
    fn sin(self) -> Self {
        sin64(self)
    }
    #[inline(always)]
    fn powf(self, y: Self) -> Self {
        pow64(self, y)
    }
    #[inline(always)]
    fn ceil(self) -> Self {
        libm::ceil(self)
    }
}

/// The f64 exponential: the project's one ([`crate::exp::exp`]), the simulator's too.
#[inline(always)]
pub fn exp64(x: f64) -> f64 {
    crate::exp::exp(x)
}

#[inline(always)]
fn sin64(x: f64) -> f64 {
    libm::sin(x)
}

#[inline(always)]
fn pow64(x: f64, y: f64) -> f64 {
    libm::pow(x, y)
}

//! The friction observer's Maxwell-slip model: elastic-slip elements in parallel, exact over
//! any displacement (niasa-core's `friction/maxwell_slip.rs`, operation for operation).
//!
//! Element `i` (stiffness `k_i`, slip force `f_i`, `w_i = f_i / k_i`): `δ_i ← clamp(δ_i + dx,
//! -w_i, w_i)`; force `F = Σ k_i δ_i`.

use crate::error::{positive, InvalidParameter, Result};
use crate::Real;

/// Most elements a model holds.
pub const MAX_ELEMENTS: usize = 32;

// The arrays are written with literal lengths so that the C header has them.
const _: () = assert!(MAX_ELEMENTS == 32);

/// Maxwell-slip parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C)]
pub struct MaxwellSlipParams<T> {
    /// Element stiffnesses k_i [N/m].
    pub stiffness: [T; 32],
    /// Element slip forces f_i (N).
    pub slip_force: [T; 32],
    /// Element deflection limits `f_i / k_i` (m).
    pub w: [T; 32],
    /// Elements in use, 1 to 32.
    pub len: u32,
}

impl<T: Real> Default for MaxwellSlipParams<T> {
    fn default() -> Self {
        Self {
            stiffness: [T::ZERO; 32],
            slip_force: [T::ZERO; 32],
            w: [T::ZERO; 32],
            len: 0,
        }
    }
}

/// Maxwell-slip state.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C)]
pub struct MaxwellSlipState<T> {
    /// Element deflections δ_i (m).
    pub deflection: [T; 32],
    /// Remembered direction of motion, ±1.
    pub s: T,
}

impl<T: Real> Default for MaxwellSlipState<T> {
    fn default() -> Self {
        Self {
            deflection: [T::ZERO; 32],
            s: T::ONE,
        }
    }
}

impl<T: Real> MaxwellSlipParams<T> {
    /// The model of elements `stiffness` [N/m] and `slip_force` (N) (one each, 1 to 32, all
    /// > 0), computed in f64 and rounded to `T`.
    pub fn new(stiffness: &[f64], slip_force: &[f64]) -> Result<Self> {
        let n = stiffness.len();
        if n != slip_force.len() || n == 0 || n > MAX_ELEMENTS {
            return Err(InvalidParameter {
                name: "slip_force",
                value: f64::NAN,
                unit: "N",
                reason: "one slip force per stiffness, 1 to 32 elements",
            });
        }
        let mut p = Self {
            len: n as u32,
            ..Self::default()
        };
        for i in 0..n {
            positive("stiffness", stiffness[i], "N/m")?;
            positive("slip_force", slip_force[i], "N")?;
            p.stiffness[i] = T::from_f64(stiffness[i]);
            p.slip_force[i] = T::from_f64(slip_force[i]);
            p.w[i] = T::from_f64(slip_force[i] / stiffness[i]);
        }
        Ok(p)
    }

    fn n(&self) -> usize {
        (self.len as usize).min(MAX_ELEMENTS)
    }

    /// A state at rest holding `f0` (N) (|f0| ≤ Σ f_i), reached along the virgin curve in the
    /// direction of its sign.
    pub fn state(&self, f0: T) -> Result<MaxwellSlipState<T>> {
        let n = self.n();
        let bound: T = self.slip_force[..n].iter().copied().sum();
        if !(f0.is_finite() && f0.abs() <= bound) {
            return Err(InvalidParameter {
                name: "start.friction_model",
                value: f64::NAN,
                unit: "N",
                reason: "initial friction must satisfy |f0| <= the sum of the slip forces",
            });
        }
        let s = if f0 < T::ZERO { -T::ONE } else { T::ONE };
        let target = f0.abs();
        // The elements by deflection limit (a stable insertion sort: the core's stable sort).
        let mut order = [(T::ZERO, T::ZERO); MAX_ELEMENTS];
        for i in 0..n {
            let item = (self.w[i], self.stiffness[i]);
            let mut j = i;
            while j > 0 && order[j - 1].0 > item.0 {
                order[j] = order[j - 1];
                j -= 1;
            }
            order[j] = item;
        }
        let mut force = T::ZERO;
        let mut slope: T = self.stiffness[..n].iter().copied().sum();
        let mut d = T::ZERO;
        for &(wi, ki) in &order[..n] {
            let at = force + slope * (wi - d);
            if at >= target {
                break;
            }
            force = at;
            d = wi;
            slope = slope - ki;
        }
        let mut st = MaxwellSlipState {
            deflection: [T::ZERO; 32],
            s,
        };
        for i in 0..n {
            let limit = self.w[i];
            st.deflection[i] = if target >= bound {
                s * limit // every element slips
            } else if slope > T::ZERO {
                s * (d + (target - force) / slope).min(limit)
            } else {
                s * d.min(limit)
            };
        }
        Ok(st)
    }

    /// Moves `st` along `dx` (m) ([`step`]).
    #[inline(always)]
    pub fn advance(&self, st: &mut MaxwellSlipState<T>, dx: T) {
        let n = self.n();
        step(
            &mut st.deflection[..n],
            &mut st.s,
            dx,
            self.w[..n].iter().copied(),
        );
    }

    /// Friction force (N) ([`force`]).
    #[inline(always)]
    pub fn force(&self, st: &MaxwellSlipState<T>) -> T {
        force(&self.stiffness[..self.n()], &st.deflection)
    }
}

/// Moves the element deflections `deflection` (m) along `dx` (m), each clamped to `±w_i` for
/// the deflection limits `w` (m, `f_i / k_i`, in element order), and sets the remembered
/// direction `s` to that of a nonzero `dx`: the one Maxwell-slip step of the drive (its `w`
/// formed once) and of niasa-core's plant (its `w` formed as it goes, so that its state stays
/// the compact elements).
#[inline(always)]
pub fn step<T: Real>(deflection: &mut [T], s: &mut T, dx: T, w: impl IntoIterator<Item = T>) {
    if dx != T::ZERO {
        *s = if dx < T::ZERO { -T::ONE } else { T::ONE };
    }
    for (d, w) in deflection.iter_mut().zip(w) {
        *d = (*d + dx).clamp(-w, w);
    }
}

/// The friction force `Σ k_i δ_i` (N) of elements of stiffnesses `k` [N/m] at deflections
/// `deflection` (m), summed in element order (over the shorter of the two).
#[inline(always)]
pub fn force<T: Real>(k: &[T], deflection: &[T]) -> T {
    k.iter().zip(deflection).map(|(&k, &d)| k * d).sum()
}

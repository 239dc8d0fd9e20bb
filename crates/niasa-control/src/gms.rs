//! Generalized Maxwell-slip (GMS) friction (Lampaert, Al-Bender and Swevers 2003; Al-Bender,
//! Lampaert and Swevers 2005): niasa-core's `friction/gms.rs` `advance`, operation for
//! operation.
//!
//! Element `i` (stiffness `k_i`, Coulomb slip force `f_i`) has the slip level `s_i(v) = f_i (1 +
//! (fs_ratio - 1) exp(-(v/vs)²))`. It sticks (`F_i += k_i dx`) until its force reaches the
//! level, then slips, relaxing to it as `exp(-C h / (Σf · factor))` per sample, until the motion
//! reverses and every element sticks again. `F = Σ F_i + sigma1 ΔΣF_i / (Σ k_i h) + sigma2 v`
//! for the velocity `v = dx/h` held over the sample `h`; a sample without motion gives `Σ F_i`.

use crate::error::{non_negative, positive, InvalidParameter, Result};
use crate::maxwell_slip::{MaxwellSlipParams, MAX_ELEMENTS};
use crate::Real;

/// A GMS model's rate law in SI units (as niasa-core's `GeneralizedMaxwellSlip`, whose
/// elements come separately).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct GmsModel {
    /// Micro-damping `sigma1` [N·s/m].
    pub sigma1: f64,
    /// Viscous friction `sigma2` [N·s/m].
    pub sigma2: f64,
    /// Stribeck velocity `vs` [m/s].
    pub vs: f64,
    /// Stiction-to-Coulomb ratio of the slip levels [-], `>= 1`.
    pub fs_ratio: f64,
    /// Attraction `C` of the sliding rate law [N/s].
    pub attraction: f64,
}

/// GMS coefficients for one sample period.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C)]
pub struct GmsParams<T> {
    /// Element stiffnesses k_i [N/m] and Coulomb slip forces f_i (N) (its `w` unused).
    pub elements: MaxwellSlipParams<T>,
    /// The static elements, slip forces `fs_ratio f_i`: the start's virgin curve.
    pub static_elements: MaxwellSlipParams<T>,
    /// Viscous friction `sigma2` [N·s/m].
    pub sigma2: T,
    /// Stiction-to-Coulomb ratio [-].
    pub fs_ratio: T,
    /// The sample period `h` (s).
    pub period: T,
    /// `1 / (h vs)` [1/m].
    pub inv_hvs: T,
    /// `(C / Σf) h` [-].
    pub rate_h: T,
    /// `sigma1 / (Σ k_i) / h` [-].
    pub damping: T,
}

/// GMS state.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C)]
pub struct GmsState<T> {
    /// Element forces F_i (N).
    pub element_force: [T; 32],
    /// Bit `i` set: element `i` slips.
    pub slipping: u32,
    /// Remembered direction of motion, ±1.
    pub s: T,
    /// Friction force over the last sample (N).
    pub force: T,
    /// `Σ F_i` (N), summed in element order.
    pub elastic: T,
}

impl<T: Real> Default for GmsParams<T> {
    fn default() -> Self {
        Self {
            elements: MaxwellSlipParams::default(),
            static_elements: MaxwellSlipParams::default(),
            sigma2: T::ZERO,
            fs_ratio: T::ONE,
            period: T::ZERO,
            inv_hvs: T::ZERO,
            rate_h: T::ZERO,
            damping: T::ZERO,
        }
    }
}

impl<T: Real> Default for GmsState<T> {
    fn default() -> Self {
        Self {
            element_force: [T::ZERO; 32],
            slipping: 0,
            s: T::ONE,
            force: T::ZERO,
            elastic: T::ZERO,
        }
    }
}

impl GmsModel {
    /// Checks the rate law as niasa-core checks its `GeneralizedMaxwellSlip`'s (the one check
    /// of both; the elements are checked apart): `sigma1`, `sigma2` >= 0, `vs`, `attraction`
    /// > 0, `fs_ratio >= 1`.
    pub fn validate(&self) -> Result<()> {
        non_negative("sigma1", self.sigma1, "N*s/m")?;
        non_negative("sigma2", self.sigma2, "N*s/m")?;
        positive("vs", self.vs, "m/s")?;
        positive("fs_ratio", self.fs_ratio, "")?;
        positive("attraction", self.attraction, "N/s")?;
        if self.fs_ratio < 1.0 {
            return Err(InvalidParameter {
                name: "fs_ratio",
                value: self.fs_ratio,
                unit: "",
                reason: "the stiction level must be at least the Coulomb level (fs_ratio >= 1)",
            });
        }
        Ok(())
    }

    /// The constants of a sample (or substep) of `h` (s): `1 / (h vs)` [1/m], `rate h` [-]
    /// and `sigma1 inv_k / h` [-], for `rate = C / Σ f_i` [1/s] and `inv_k = 1 / Σ k_i` [m/N].
    #[inline(always)]
    pub fn per_sample(&self, rate: f64, inv_k: f64, h: f64) -> [f64; 3] {
        [1.0 / (h * self.vs), rate * h, self.sigma1 * inv_k / h]
    }
}

/// The constants of one sample (or substep) that [`step`] reads.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GmsStep<T> {
    /// Stiction-to-Coulomb ratio [-].
    pub fs_ratio: T,
    /// Viscous friction `sigma2` [N·s/m].
    pub sigma2: T,
    /// The sample's duration `h` (s).
    pub period: T,
    /// `1 / (h vs)` [1/m], `(C / Σf) h` [-] and `sigma1 / (Σ k_i) / h` [-]
    /// ([`GmsModel::per_sample`]).
    pub per_sample: [T; 3],
}

/// The Stribeck factor `1 + (fs_ratio - 1) exp(-r²)` [-] at `r = v / vs` [-].
#[inline(always)]
pub fn stribeck_at<T: Real>(fs_ratio: T, r: T) -> T {
    T::ONE + (fs_ratio - T::ONE) * (-r * r).exp()
}

/// Moves `st` along displacement `dx` (m) held over the sample: elements of stiffnesses `k`
/// [N/m] and Coulomb slip forces `f` (N) (the same length, at most 32) under the rate law's
/// constants that `constants` gives (the one GMS step of the drive and of niasa-core's plant).
///
/// `constants` is called only on a sample with motion (a sample without motion reads none),
/// and its constants are read from where it points, when first needed: niasa-core's plant
/// refreshes its per-substep cache in it, and a copy of the constants per substep (or a
/// second test of `dx`) costs more than the step's sticking elements.
#[inline(always)]
pub fn step<'c, T: Real + 'c>(
    st: &mut GmsState<T>,
    k: &[T],
    f: &[T],
    dx: T,
    constants: impl FnOnce() -> &'c GmsStep<T>,
) {
    let before = st.elastic;
    if dx == T::ZERO {
        st.force = before;
        return;
    }
    let c = constants();
    let s = if dx < T::ZERO { -T::ONE } else { T::ONE };
    if s != st.s {
        st.slipping = 0;
        st.s = s;
    }
    let [inv_hvs, rate_h, _] = c.per_sample;
    // The Stribeck factor and the relaxation, each evaluated once, when an element first
    // needs it: an element that sticks below its Coulomb slip force keeps sticking whatever
    // the factor (`factor >= 1`, so `s level_i = f_i factor >= f_i`), which is most of them
    // in pre-sliding.
    let (mut factor, mut decay) = (None, None);
    let mut factor = || *factor.get_or_insert_with(|| stribeck_at(c.fs_ratio, dx * inv_hvs));
    // exp(-C_i h / s_i) with C_i / s_i = (C / Σf) / factor, the same for every element.
    let mut decay = |factor: T| *decay.get_or_insert_with(|| (-rate_h / factor).exp());
    let n = k.len();
    for i in 0..n {
        let fi = &mut st.element_force[i];
        if st.slipping & (1 << i) != 0 {
            let factor = factor();
            let level = s * f[i] * factor;
            *fi = level + (*fi - level) * decay(factor);
        } else {
            let moved = *fi + k[i] * dx;
            if s * moved < f[i] {
                *fi = moved;
                continue;
            }
            let factor = factor();
            let level = s * f[i] * factor;
            if s * moved >= s * level {
                // Reaches its slip level within the sample (or has exceeded it): slips.
                st.slipping |= 1 << i;
                *fi = if s * *fi > s * level {
                    level + (*fi - level) * decay(factor)
                } else {
                    level
                };
            } else {
                *fi = moved;
            }
        }
    }
    let after: T = st.element_force[..n].iter().copied().sum();
    st.elastic = after;
    // The damping terms read here, after the loop (read before it, they only take registers).
    let (damping, v) = (c.per_sample[2], dx / c.period);
    st.force = after + damping * (after - before) + c.sigma2 * v;
}

impl<T: Real> GmsParams<T> {
    /// The coefficients of elements `stiffness` [N/m] and `slip_force` (N) (1 to 32 of each,
    /// all > 0) with rate law `model`, advanced once per `period` (s): validated as niasa-core
    /// validates them, the per-sample constants formed in f64 as niasa-core forms them, and
    /// rounded to `T`.
    pub fn new(
        stiffness: &[f64],
        slip_force: &[f64],
        model: &GmsModel,
        period: f64,
    ) -> Result<Self> {
        let elements = MaxwellSlipParams::new(stiffness, slip_force)?;
        model.validate()?;
        positive("period", period, "s")?;
        let mut static_force = [0.0; MAX_ELEMENTS];
        for (s, f) in static_force.iter_mut().zip(slip_force) {
            *s = f * model.fs_ratio;
        }
        let static_elements = MaxwellSlipParams::new(stiffness, &static_force[..slip_force.len()])?;
        let total: f64 = slip_force.iter().sum();
        let inv_k = 1.0 / stiffness.iter().sum::<f64>();
        let rate = model.attraction / total;
        let [inv_hvs, rate_h, damping] = model.per_sample(rate, inv_k, period);
        Ok(Self {
            elements,
            static_elements,
            sigma2: T::from_f64(model.sigma2),
            fs_ratio: T::from_f64(model.fs_ratio),
            period: T::from_f64(period),
            inv_hvs: T::from_f64(inv_hvs),
            rate_h: T::from_f64(rate_h),
            damping: T::from_f64(damping),
        })
    }

    fn n(&self) -> usize {
        (self.elements.len as usize).min(MAX_ELEMENTS)
    }

    /// The quasi-static virgin-curve state holding `f0` (N), every element sticking (that of
    /// the static elements, so `|f0| <= fs_ratio Σ f_i`).
    pub fn state(&self, f0: T) -> Result<GmsState<T>> {
        let st = self.static_elements.state(f0)?;
        let (n, k) = (self.n(), &self.elements.stiffness);
        let mut force = [T::ZERO; 32];
        for i in 0..n {
            force[i] = k[i] * st.deflection[i];
        }
        Ok(GmsState {
            element_force: force,
            slipping: 0,
            s: if f0 < T::ZERO { -T::ONE } else { T::ONE },
            force: force.iter().copied().sum(),
            elastic: force[..n].iter().copied().sum(),
        })
    }

    /// Moves `st` along displacement `dx` (m) held over one period ([`step`]).
    #[inline(always)]
    pub fn advance(&self, st: &mut GmsState<T>, dx: T) {
        let n = self.n();
        let c = GmsStep {
            fs_ratio: self.fs_ratio,
            sigma2: self.sigma2,
            period: self.period,
            per_sample: [self.inv_hvs, self.rate_h, self.damping],
        };
        step(
            st,
            &self.elements.stiffness[..n],
            &self.elements.slip_force[..n],
            dx,
            || &c,
        );
    }

    /// Friction force (N) over the last sample.
    #[inline(always)]
    pub fn force(&self, st: &GmsState<T>) -> T {
        st.force
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Fails if, without Stribeck or damping, the model is not Maxwell-slip on a wandering
    /// path (a sticking element moved otherwise, a slipping one not held at its level).
    #[test]
    fn without_stribeck_or_damping_it_is_maxwell_slip() {
        let (k, f) = ([3e6, 1e6, 5e5], [0.3, 0.2, 0.1]);
        let m = GmsModel {
            sigma1: 0.0,
            sigma2: 0.0,
            vs: 1e-3,
            fs_ratio: 1.0,
            attraction: 100.0,
        };
        let g = GmsParams::<f64>::new(&k, &f, &m, 1e-4).unwrap();
        let ms = MaxwellSlipParams::<f64>::new(&k, &f).unwrap();
        let (mut a, mut b) = (g.state(0.1).unwrap(), ms.state(0.1).unwrap());
        let mut x = 0.0;
        for j in 0..3000 {
            let next = 300e-9 * (j as f64 * 0.01).sin() * (1.0 + j as f64 * 1e-3);
            g.advance(&mut a, next - x);
            ms.advance(&mut b, next - x);
            x = next;
            assert!((g.force(&a) - ms.force(&b)).abs() < 1e-12, "{j}");
        }
    }

    /// Fails if a bad rate-law parameter is taken or refused under another name.
    #[test]
    fn refuses_bad_parameters_by_name() {
        let ok = GmsModel {
            sigma1: 0.0,
            sigma2: 0.0,
            vs: 1e-3,
            fs_ratio: 1.3,
            attraction: 100.0,
        };
        let name = |m: GmsModel| {
            GmsParams::<f32>::new(&[1e6], &[0.1], &m, 1e-4)
                .unwrap_err()
                .name
        };
        assert_eq!(
            name(GmsModel {
                fs_ratio: 0.9,
                ..ok
            }),
            "fs_ratio"
        );
        assert_eq!(
            name(GmsModel {
                attraction: 0.0,
                ..ok
            }),
            "attraction"
        );
        assert_eq!(name(GmsModel { sigma1: -1.0, ..ok }), "sigma1");
        assert_eq!(name(GmsModel { vs: 0.0, ..ok }), "vs");
        let p = GmsParams::<f64>::new(&[1e6], &[0.1], &ok, 1e-4).unwrap();
        assert!(p.state(0.13).is_ok());
        assert_eq!(p.state(0.14).unwrap_err().name, "start.friction_model");
    }
}

//! The friction family: plant friction models behind one trait.
//!
//! A model ([`FrictionModel`]) is a small `Copy` set of parameters; its state
//! ([`FrictionState`]) advances over one plant substep of duration `h` with displacement `dx`
//! (the velocity `dx/h` held over it), exactly or by a scheme that stays stable whatever the
//! stiffness: the friction states are stiff while sliding (rates ~1e6 1/s against substeps of
//! ~30 µs), so none of them meets an explicit time step. The plant loop is generic over the
//! state, so it is compiled once per model and [`Friction`] is matched once per simulation or
//! chain, outside the substep loop (`with_friction!`, declared with the family: see
//! [`crate::family`]).
//!
//! Members: [`Dahl`] (paper eq. 3, exact over displacement), [`LuGre`] (exact in z for a held
//! velocity, impulse-consistent micro-damping), [`MaxwellSlip`] (elastic-slip elements, exact
//! over displacement), [`Elastoplastic`] (LuGre without pre-sliding drift; exact in its elastic
//! and sliding pieces, backward Euler over the transition), [`GeneralizedMaxwellSlip`]
//! (elements with Stribeck slip levels and a sliding rate law, exact). A new model is one file here and one arm of the `friction_family!` declaration below.

/// In a model's [`FrictionState::advance_fused_lanes`] with `LANES` lanes: on the AVX2 path
/// (`simd`) of a CPU that has AVX2 (tested here too: the trait and `Plant::advance_lanes` are
/// public, so `simd` may come from a caller that never asked the CPU), runs the model's
/// `kernel::<G, LANES>(plant, st, i_cmd, f_noise)` (four lanes in one register, `G = 1`; eight
/// in two, `G = 2`) and returns `true`; otherwise falls through.
macro_rules! avx2_lanes {
    ($kernel:ident::<$lanes:ident>, $simd:expr, $plant:expr, $st:expr, $i_cmd:expr, $f_noise:expr) => {
        #[cfg(target_arch = "x86_64")]
        if $simd == crate::simd::Simd::Avx2 && crate::simd::Simd::Avx2.available() {
            // SAFETY: the CPU has AVX2 (`Simd::available`, just tested).
            match $lanes {
                4 => {
                    unsafe { $kernel::<1, $lanes>($plant, $st, $i_cmd, $f_noise) };
                    return true;
                }
                8 => {
                    unsafe { $kernel::<2, $lanes>($plant, $st, $i_cmd, $f_noise) };
                    return true;
                }
                _ => {}
            }
        }
    };
}

mod dahl;
mod elastoplastic;
mod gms;
mod lugre;
mod maxwell_slip;

#[cfg(target_arch = "x86_64")]
pub(crate) use dahl::DahlLanes;
pub use dahl::{fit_costs, Dahl, DahlState};
pub use elastoplastic::{Elastoplastic, ElastoplasticState, TRANSITION_STEP};
pub use gms::{GeneralizedMaxwellSlip, GmsState};
pub use lugre::{LuGre, LuGreState};
pub use maxwell_slip::{MaxwellSlip, MaxwellSlipState, MAX_ELEMENTS};

use crate::error::{NiasaError, Result};
use crate::family::Member;
use crate::plant::{Plant, PlantState};
use crate::simd::Simd;

/// Parameters of one friction model of the family.
pub trait FrictionModel:
    Copy + std::fmt::Debug + PartialEq + Send + Sync + Member<Friction>
{
    /// The model's running state.
    type State: FrictionState<Model = Self>;

    /// Checks the parameters (the error names the parameter and its unit).
    fn validate(&self) -> Result<()>;

    /// A state at rest holding force `f0` (N), as if reached by moving in the direction of its
    /// sign from a state of no force; `|f0|` at most [`FrictionModel::force_bound`].
    fn state(&self, f0: f64) -> Result<Self::State>;

    /// The largest force magnitude the model holds at rest \[N\] (Coulomb or breakaway level).
    fn force_bound(&self) -> f64;

    /// The model with its stiffnesses multiplied by `stiffness` and its force levels by
    /// `force` \[-\] (a friction draw expressed as scales of a nominal model).
    fn scaled(&self, stiffness: f64, force: f64) -> Result<Self>;

    /// Friction force \[N\] at each sample of a motion: positions `path` \[m\] at times `times`
    /// \[s\] (increasing; empty for a rate-independent model, which then takes unit steps), from
    /// a state at rest holding `f0` \[N\] at `path[0]`.
    fn force_along_path(&self, path: &[f64], times: &[f64], f0: f64) -> Result<Vec<f64>> {
        if !(times.is_empty() || times.len() == path.len()) {
            return Err(NiasaError::Inconsistent {
                name: "t",
                reason: format!("{} times for {} positions", times.len(), path.len()),
            });
        }
        let mut state = self.state(f0)?;
        let mut out = crate::error::buffer("path", path.len())?;
        let (mut prev, mut t_prev) = match path.first() {
            Some(&p) => (p, times.first().copied().unwrap_or(0.0)),
            None => return Ok(out),
        };
        for (k, &p) in path.iter().enumerate() {
            if !p.is_finite() {
                return Err(NiasaError::Inconsistent {
                    name: "path",
                    reason: format!("path[{k}] = {p} m is not finite"),
                });
            }
            if k > 0 {
                let t = times.get(k).copied().unwrap_or(k as f64);
                let h = t - t_prev;
                if !(h > 0.0 && h.is_finite()) {
                    return Err(NiasaError::Inconsistent {
                        name: "t",
                        reason: format!("t[{k}] = {t} s does not follow t[{}] = {t_prev} s", k - 1),
                    });
                }
                state.advance(p - prev, h);
                t_prev = t;
            }
            prev = p;
            out.push(state.force());
        }
        Ok(out)
    }
}

/// The running state of a friction model.
pub trait FrictionState: Copy + std::fmt::Debug + Send + Sync {
    /// The model this state belongs to.
    type Model: FrictionModel<State = Self>;

    /// Advances over a substep of duration `h` \[s\] > 0 with displacement `dx` \[m\] (velocity
    /// `dx/h` held over it). `dx == 0` keeps the remembered direction of motion.
    fn advance(&mut self, dx: f64, h: f64);

    /// Friction force \[N\] opposing positive motion (after the last substep).
    fn force(&self) -> f64;

    /// Local slope `dF/dx` \[N/m\] for continued slow motion in the remembered direction.
    fn slope(&self) -> f64;

    /// The same force (clipped to the new bound) and remembered direction under new
    /// parameters `model`. Unchanged parameters leave the state bit for bit as it is.
    fn reparametrised(&self, model: &Self::Model) -> Self;

    /// Advances `st` over one control period by a fused kernel of this model, if it has one
    /// for the state's parameters (the same arithmetic as [`Plant::advance`]'s general scheme,
    /// arranged for speed); `false` leaves `st` untouched for the general scheme. Only called
    /// for a stage without a structural mode.
    #[inline(always)]
    fn advance_fused(
        _plant: &Plant,
        _st: &mut PlantState<Self>,
        _i_cmd: f64,
        _f_noise: f64,
    ) -> bool {
        false
    }

    /// [`FrictionState::advance_fused`] for `LANES` states at once, when every lane has the
    /// fused kernel (`false` leaves every lane untouched), in the instruction set `simd` where
    /// the model has a vector form (the same bits on every path).
    #[inline(always)]
    fn advance_fused_lanes<const LANES: usize>(
        _plant: &Plant,
        _st: &mut [&mut PlantState<Self>; LANES],
        _i_cmd: [f64; LANES],
        _f_noise: [f64; LANES],
        _simd: Simd,
    ) -> bool {
        false
    }

    /// `st` as the plant state of a shape-1 Dahl model, if it is one (the model the vector
    /// lanes' whole-sample kernel runs: `crate::sim`'s lanes engine); `None` for every other.
    #[inline(always)]
    fn unit_dahl(st: &mut PlantState<Self>) -> Option<&mut PlantState<DahlState>> {
        let _ = st;
        None
    }
}

/// Declares the friction family once: the model enum [`Friction`] and the state enum
/// [`AnyFrictionState`], each with its dispatch macro (see [`crate::family`]).
macro_rules! friction_family {
    ($d:tt $( $(#[$doc:meta])* $variant:ident($model:ty) ),+ $(,)?) => {
        crate::family::family! { $d
            /// A friction model of any family member.
            ///
            /// Kept inline (Maxwell-slip's elements are a fixed array) so that a stage stays
            /// `Copy` and allocation-free, as a stage description and an embedded controller
            /// need; a stage is copied once per simulation or chain, never per sample.
            #[allow(clippy::large_enum_variant)]
            #[derive(Debug, Clone, Copy, PartialEq)]
            #[cfg_attr(feature = "serde", derive(serde::Serialize), serde(tag = "kind"))]
            pub enum Friction in friction, dispatched by with_friction, tagged by "kind" {
                $( $(#[$doc])* $variant($model), )+
            }
        }
        crate::family::family! { $d
            /// The running state of any family member, dispatched per call: for a
            /// controller's online copy of a friction model (one update per control sample),
            /// not for the plant's substeps, which are generic.
            #[allow(clippy::large_enum_variant)]
            #[derive(Debug, Clone, Copy)]
            pub enum AnyFrictionState in friction, dispatched by with_friction_state {
                $(
                    #[doc = concat!("A state of [`", stringify!($variant), "`].")]
                    $variant(<$model as FrictionModel>::State),
                )+
            }
        }
    };
}

friction_family! { $
    /// Dahl (paper eq. 3).
    Dahl(Dahl),
    /// LuGre (Canudas de Wit et al., 1995).
    LuGre(LuGre),
    /// Maxwell-slip (generalised elastic-slip elements, Lampaert et al., 2002).
    MaxwellSlip(MaxwellSlip),
    /// Elastoplastic (Dupont et al., 2002).
    Elastoplastic(Elastoplastic),
    /// Generalized Maxwell-slip (Lampaert et al., 2003; Al-Bender et al., 2005).
    GeneralizedMaxwellSlip(GeneralizedMaxwellSlip),
}

impl Friction {
    /// Checks the parameters.
    pub fn validate(&self) -> Result<()> {
        with_friction!(self, |m| m.validate())
    }

    /// See [`FrictionModel::force_bound`].
    pub fn force_bound(&self) -> f64 {
        with_friction!(self, |m| m.force_bound())
    }

    /// See [`FrictionModel::scaled`].
    pub fn scaled(&self, stiffness: f64, force: f64) -> Result<Self> {
        with_friction!(self, |m| m.scaled(stiffness, force).map(Friction::from))
    }

    /// See [`FrictionModel::force_along_path`].
    pub fn force_along_path(&self, path: &[f64], times: &[f64], f0: f64) -> Result<Vec<f64>> {
        with_friction!(self, |m| m.force_along_path(path, times, f0))
    }

    /// A state of this model at rest holding `f0` (N) (see [`FrictionModel::state`]).
    pub fn state(&self, f0: f64) -> Result<AnyFrictionState> {
        with_friction!(self, |m| m.state(f0).map(AnyFrictionState::from))
    }

    /// The concrete model of type `M` inside, or an error naming `name` when it is another
    /// member of the family.
    pub fn model<M: FrictionModel>(&self, name: &'static str) -> Result<M> {
        M::from_family(self).ok_or_else(|| NiasaError::Inconsistent {
            name,
            reason: format!(
                "a {} model where the stage has {} friction",
                self.kind(),
                M::KIND
            ),
        })
    }
}

impl AnyFrictionState {
    /// See [`FrictionState::advance`].
    #[inline]
    pub fn advance(&mut self, dx: f64, h: f64) {
        with_friction_state!(self, |s| s.advance(dx, h))
    }

    /// See [`FrictionState::force`].
    #[inline]
    pub fn force(&self) -> f64 {
        with_friction_state!(self, |s| FrictionState::force(s))
    }
}

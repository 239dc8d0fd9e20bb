//! A control law outside niasa, called through niasa-control-ffi's C ABI: a user's firmware
//! controller compiled for the host (a shared library), or a callback compiled at run time
//! (numba's `cfunc`).
//!
//! The law is two C functions with the signatures of `niasa_<law>_f64_reset` and
//! `niasa_<law>_f64_update` (`crates/niasa-control-ffi/include/niasa_control.h`):
//!
//! ```c
//! int32_t reset(const P *params, S *state, double reference_m, int64_t counts,
//!               double integral, double friction_model);   /* 0: ready */
//! double update(const P *params, S *state, double reference_m, int64_t counts,
//!               double vff, double aff);                  /* force command (N) */
//! ```
//!
//! or, for an f32 law ([`ExternalController::precision`] [`Precision::F32`]), those of
//! `niasa_<law>_f32_reset_counts` and `niasa_<law>_f32_update_counts`, the form a drive runs:
//!
//! ```c
//! int32_t reset(const P *params, S *state, int64_t reference_counts, int64_t counts,
//!               float integral, float friction_model);     /* 0: ready */
//! float update(const P *params, S *state, int64_t reference_counts, int64_t counts,
//!              float vff, float aff);                     /* force command (N) */
//! ```
//!
//! fed as `controller_precision="f32"` feeds niasa-control's own f32 build (the reference and
//! the reading rounded to whole counts, ties to even; the feedforward inputs rounded to f32;
//! the command widened to f64), so the project's f32 library reproduces that run bit for bit.
//! An external law runs in its own precision; `controller_precision="f32"` refuses an f64 one.
//!
//! The simulator calls `reset` once at the start of a run (a chain: once, its steps carry the
//! state) and `update` every sample, with the reference \[m\], the encoder reading in whole counts
//! (`measured / resolution`, exact: the reading is a whole number of counts), and the
//! feedforward velocity \[m/s\] and acceleration \[m/s²\] by the base PID's
//! [`FeedforwardTiming`](super::FeedforwardTiming) rule — the inputs niasa-control's metre path
//! takes, so the project's own library reproduces the built-in law bit for bit. Each run (each
//! lane of a campaign) owns its state buffer, [`MAX_STATE_SIZE`] bytes at most, zeroed before
//! `reset`; the parameter struct is shared read-only.
//!
//! # Safety
//!
//! This file holds the crate's only `unsafe` code. An [`ExternalController`] carries raw
//! addresses: its two functions and its parameter struct. Whoever builds one (the Python
//! layer's `niasa.ExternalController`, the only producer) promises that, for as long as the
//! value is used, `update` (and `reset`, if non-zero) are C functions of the signatures above,
//! `params` points to `params_size` readable bytes aligned for the law's struct (or is 0 when
//! the law takes none), and the law reads and writes at most `state_size` bytes of its state.
//! The Python object keeps its library loaded and its parameter buffer alive, and a simulation
//! holds that object for the whole call. What niasa can check it checks: non-zero addresses,
//! the state size, `reset`'s status and, in the loop, a finite command.

use niasa_control::PidParams;

use super::law_state::{check_start, control_loop, counts, only_f64, refused, Precision};
use super::{ControlLaw, ControlStart, ControlState, Pid};
use crate::error::{NiasaError, Result};

/// The largest state buffer an external law may use (bytes).
pub const MAX_STATE_SIZE: usize = 4096;

/// Words of the state buffer (8-byte aligned, as a C struct of doubles and int64s needs).
const WORDS: usize = MAX_STATE_SIZE / 8;

/// `<prefix>_reset`: a fresh state; 0, or a status code.
type ResetFn = unsafe extern "C" fn(*const u8, *mut u8, f64, i64, f64, f64) -> i32;
/// `<prefix>_update`: one sample's force command \[N\].
type UpdateFn = unsafe extern "C" fn(*const u8, *mut u8, f64, i64, f64, f64) -> f64;
/// `<prefix>_reset_counts` of an f32 law: a fresh state; 0, or a status code.
type ResetFn32 = unsafe extern "C" fn(*const u8, *mut u8, i64, i64, f32, f32) -> i32;
/// `<prefix>_update_counts` of an f32 law: one sample's force command \[N\].
type UpdateFn32 = unsafe extern "C" fn(*const u8, *mut u8, i64, i64, f32, f32) -> f32;

/// The law's update function, by its precision.
#[derive(Debug, Clone, Copy)]
enum Update {
    /// Metre reference, f64.
    F64(UpdateFn),
    /// Count reference, f32, with `1 / encoder_resolution` \[counts/m\].
    F32(UpdateFn32, f64),
}

/// A law outside niasa, by the addresses of its C functions and parameter struct (see the
/// module documentation for the contract these addresses carry).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize))]
pub struct ExternalController {
    /// The base PID: its feedforward gains and timing set which feedforward inputs the loop
    /// hands the law (and prime the delay line); linear analysis reads it.
    pub pid: Pid,
    /// Address of `<prefix>_update`.
    pub update: usize,
    /// Address of `<prefix>_reset`, or 0: the state starts zeroed.
    pub reset: usize,
    /// Address of the parameter struct (0 for none).
    pub params: usize,
    /// Size of the parameter struct \[bytes\].
    pub params_size: usize,
    /// Size of the state struct \[bytes\], at most [`MAX_STATE_SIZE`].
    pub state_size: usize,
    /// The law's precision: the signatures its two functions have (see the module
    /// documentation).
    #[cfg_attr(feature = "serde", serde(default))]
    pub precision: Precision,
}

impl ExternalController {
    /// Checks the addresses and sizes (not what they point to: see the module documentation).
    pub fn validate(&self) -> Result<()> {
        self.pid.validate()?;
        let refused = |name: &'static str, reason: &str| {
            Err(NiasaError::Inconsistent {
                name,
                reason: reason.into(),
            })
        };
        if self.update == 0 {
            return refused("update", "the update function's address is null");
        }
        if self.pid.ksff != 0.0 {
            return refused(
                "ksff",
                &format!(
                    "{} N*s^4/m; the C ABI passes no snap to an external law: its base PID's \
                     ksff must be 0",
                    self.pid.ksff
                ),
            );
        }
        if self.state_size == 0 || self.state_size > MAX_STATE_SIZE {
            return refused(
                "state_size",
                &format!(
                    "{} bytes; the law's state struct must be 1 to {MAX_STATE_SIZE} bytes",
                    self.state_size
                ),
            );
        }
        if (self.params == 0) != (self.params_size == 0) {
            return refused(
                "params",
                "an empty parameter struct has no address, a non-empty one needs one",
            );
        }
        if self.params % 8 != 0 {
            return refused("params", "the parameter struct must be 8-byte aligned");
        }
        Ok(())
    }
}

/// The running state of an external law: its buffer and what the loop reads of it.
#[derive(Debug, Clone, Copy)]
pub struct ExternalState {
    update: Update,
    params: *const u8,
    /// The law's own state (its C struct), zeroed, then set by `reset`.
    buffer: [u64; WORDS],
    /// The base PID's coefficients, for the feedforward that primes the delay line (in f64).
    pid: PidParams<f64>,
    /// The same in f32, for an f32 law (primed as niasa-control's f32 build primes it).
    pid32: PidParams<f32>,
    /// The integral term at the start \[N\] (clamped; the law's own integral is inside it).
    integral: f64,
    /// Encoder resolution \[m/count\].
    resolution: f64,
}

// SAFETY: the parameter struct is read-only while laws run, and each state owns its buffer; the
// contract of the module documentation makes the pointer valid on any thread.
unsafe impl Send for ExternalState {}
// SAFETY: as for Send: shared references never write through `params`.
unsafe impl Sync for ExternalState {}

impl ControlLaw for ExternalController {
    type State = ExternalState;

    fn validate(&self) -> Result<()> {
        ExternalController::validate(self)
    }

    fn pid(&self) -> &Pid {
        &self.pid
    }

    fn start(&self, period: f64, force_limit: f64, start: &ControlStart) -> Result<ExternalState> {
        self.validate()?;
        if start.resolution.is_nan() || start.resolution <= 0.0 {
            return Err(NiasaError::InvalidParameter {
                name: "encoder_resolution",
                value: start.resolution,
                unit: "m",
                reason: "an external law reads counts: the stage needs an encoder (> 0)",
            });
        }
        check_start(start)?;
        if self.precision == Precision::F64 {
            only_f64(
                start,
                "this external law has niasa-control-ffi's f64 signature (load its f32 build \
                 with precision=\"f32\")",
            )?;
        }
        let lp = control_loop(period, force_limit, start.resolution);
        let pid = PidParams::new(&self.pid.gains(), &lp)
            .and_then(|p| p.snap(self.pid.ksff))
            .map_err(refused)?;
        let pid32 = PidParams::new(&self.pid.gains(), &lp)
            .and_then(|p| p.snap(self.pid.ksff))
            .map_err(refused)?;
        let integral = start.integral.clamp(-force_limit, force_limit);
        let inv_resolution = 1.0 / start.resolution;
        // SAFETY: `update` is non-zero (validated) and, by the module's contract, a C function
        // of the type of the law's precision; a function address and a fn pointer have the
        // same representation.
        let update = unsafe {
            match self.precision {
                Precision::F64 => Update::F64(std::mem::transmute::<usize, UpdateFn>(self.update)),
                Precision::F32 => Update::F32(
                    std::mem::transmute::<usize, UpdateFn32>(self.update),
                    inv_resolution,
                ),
            }
        };
        let mut state = ExternalState {
            update,
            params: self.params as *const u8,
            buffer: [0; WORDS],
            pid,
            pid32,
            integral,
            resolution: start.resolution,
        };
        if self.reset != 0 {
            let (params, buffer) = (state.params, state.buffer.as_mut_ptr().cast());
            // SAFETY: `reset` is non-zero, by the contract a C function of the law's
            // precision's type; `params` is the law's struct and the law writes at most
            // `state_size` <= MAX_STATE_SIZE bytes of the buffer, which is 8-byte aligned.
            let status = unsafe {
                match self.precision {
                    Precision::F64 => {
                        let reset = std::mem::transmute::<usize, ResetFn>(self.reset);
                        let counts = (start.measured / start.resolution).round() as i64;
                        let f0 = start.friction_model;
                        reset(params, buffer, start.reference, counts, integral, f0)
                    }
                    Precision::F32 => {
                        let reset = std::mem::transmute::<usize, ResetFn32>(self.reset);
                        let r = counts(start.reference, inv_resolution);
                        let c = counts(start.measured, inv_resolution);
                        let f0 = start.friction_model as f32;
                        reset(params, buffer, r, c, integral as f32, f0)
                    }
                }
            };
            if status != 0 {
                return Err(NiasaError::Inconsistent {
                    name: "reset",
                    reason: format!("the external law's reset returned status {status} (not 0)"),
                });
            }
        }
        Ok(state)
    }
}

impl ControlState for ExternalState {
    #[inline(always)]
    fn feedforward(&self, vff: f64, aff: f64, sff: f64) -> f64 {
        match self.update {
            Update::F64(_) => self.pid.feedforward(vff, aff, sff),
            Update::F32(..) => {
                f64::from(self.pid32.feedforward(vff as f32, aff as f32, sff as f32))
            }
        }
    }

    #[inline(always)]
    fn integral(&self) -> f64 {
        self.integral
    }

    #[inline(always)]
    fn step(&mut self, reference: f64, vff: f64, aff: f64, _sff: f64, measured: f64) -> f64 {
        let (params, buffer) = (self.params, self.buffer.as_mut_ptr().cast());
        match self.update {
            Update::F64(update) => {
                // The reading is a whole number of counts (the loop checked the resolution).
                let counts = (measured / self.resolution).round() as i64;
                // SAFETY: as in `start`: `update` and `params` by the contract, the buffer ours.
                unsafe { update(params, buffer, reference, counts, vff, aff) }
            }
            Update::F32(update, inv_resolution) => {
                let r = counts(reference, inv_resolution);
                let c = counts(measured, inv_resolution);
                // SAFETY: as for F64.
                f64::from(unsafe { update(params, buffer, r, c, vff as f32, aff as f32) })
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A P law on `params[0]` \[N/m\] at 1 nm per count, counting its samples in the state.
    extern "C" fn update(p: *const u8, s: *mut u8, r: f64, counts: i64, _: f64, _: f64) -> f64 {
        // SAFETY: the tests pass an f64 parameter and a state of at least 8 bytes.
        unsafe {
            *s.cast::<f64>() += 1.0;
            *p.cast::<f64>() * (r - counts as f64 * 1e-9)
        }
    }

    extern "C" fn refuse(_: *const u8, _: *mut u8, _: f64, _: i64, _: f64, _: f64) -> i32 {
        7
    }

    fn law(params: &f64) -> ExternalController {
        ExternalController {
            pid: Pid {
                kp: 0.0,
                ki: 0.0,
                kd: 0.0,
                derivative_cutoff: None,
                kvff: 0.0,
                kaff: 0.0,
                ksff: 0.0,
                feedforward_timing: Default::default(),
            },
            update: update as *const () as usize,
            reset: 0,
            params: params as *const f64 as usize,
            params_size: 8,
            state_size: 8,
            precision: Precision::F64,
        }
    }

    fn start() -> ControlStart {
        ControlStart {
            resolution: 1e-9,
            ..ControlStart::default()
        }
    }

    #[test]
    fn calls_the_law_with_counts_and_its_own_state() {
        let gain = 2.0e6;
        let l = law(&gain);
        let mut a = l.start(1e-4, 10.0, &start()).unwrap();
        let b = l.start(1e-4, 10.0, &start()).unwrap();
        assert_eq!(
            a.step(5e-9, 0.0, 0.0, 0.0, 3e-9),
            gain * (5e-9 - 3.0 * 1e-9)
        );
        assert_eq!(a.step(0.0, 0.0, 0.0, 0.0, 0.0), 0.0);
        assert_eq!(a.buffer[0], 2.0f64.to_bits());
        assert_eq!(b.buffer[0], 0, "a second run has its own zeroed state");
    }

    /// The f32 form: `params[0]` \[N/count\] times the count error, in f32.
    extern "C" fn update32(p: *const u8, _: *mut u8, r: i64, counts: i64, _: f32, _: f32) -> f32 {
        // SAFETY: the test passes an f64 parameter.
        unsafe { *p.cast::<f64>() as f32 * (r - counts) as f32 }
    }

    /// Fails if an f32 law is called with the f64 signature, or is fed anything but the
    /// reference and the reading rounded to whole counts; or if `controller_precision="f32"`
    /// runs an f64 law.
    #[test]
    fn an_f32_law_takes_counts_and_f32() {
        let gain = 0.5;
        let l = ExternalController {
            update: update32 as *const () as usize,
            precision: Precision::F32,
            ..law(&gain)
        };
        let mut s = l.start(1e-4, 10.0, &start()).unwrap();
        assert_eq!(s.step(7.4e-9, 0.0, 0.0, 0.0, 3e-9), 0.5 * 4.0);
        let f32_start = ControlStart {
            precision: Precision::F32,
            ..start()
        };
        assert!(l.start(1e-4, 10.0, &f32_start).is_ok());
        assert!(matches!(
            law(&gain).start(1e-4, 10.0, &f32_start),
            Err(NiasaError::Inconsistent {
                name: "controller_precision",
                ..
            })
        ));
    }

    #[test]
    fn refuses_what_it_can_check() {
        let gain = 1.0;
        let name = |l: ExternalController| match l.start(1e-4, 10.0, &start()) {
            Err(NiasaError::Inconsistent { name, .. }) => name,
            other => panic!("not refused: {other:?}"),
        };
        assert_eq!(
            name(ExternalController {
                update: 0,
                ..law(&gain)
            }),
            "update"
        );
        for size in [0, MAX_STATE_SIZE + 1] {
            let l = ExternalController {
                state_size: size,
                ..law(&gain)
            };
            assert_eq!(name(l), "state_size");
        }
        assert_eq!(
            name(ExternalController {
                params: 0,
                ..law(&gain)
            }),
            "params"
        );
        let l = ExternalController {
            reset: refuse as *const () as usize,
            ..law(&gain)
        };
        assert_eq!(name(l), "reset");
        // Fails if a snap feedforward the C ABI cannot pass is silently ignored.
        let mut snap = law(&gain);
        snap.pid.ksff = -1e-9;
        assert_eq!(name(snap), "ksff");
        let no_encoder = law(&gain).start(1e-4, 10.0, &ControlStart::default());
        assert!(matches!(
            no_encoder,
            Err(NiasaError::InvalidParameter {
                name: "encoder_resolution",
                ..
            })
        ));
    }
}

//! The lock-step lanes' whole-sample kernel on AVX2: four or eight loops of one stage in
//! structure-of-arrays form, every quantity of four lanes in one 256-bit register, for the
//! campaigns' common case — a shape-1 Dahl plant without a structural mode, a plain PID or
//! PID + NIASA (a shape-1 model) in f64, a record of the error only.
//!
//! [`run`] loads the loops' states into registers once per lock-step segment
//! ([`ServoLoop::run_lockstep`]), runs every sample of the segment there — noise
//! ([`FourStreams`]), quantiser, controller, delay line, amplifier, record, plant
//! ([`DahlLanes`]), divergence test — and stores them back at its end. Each lane performs the
//! operations of [`ServoLoop::sample`] on that loop alone, in the same order, with no FMA (the
//! clamps as `Real::clamp` and `f64::clamp` do them: NaN stays NaN; the quantiser's magic-number
//! rounding below 2^51 counts and ties-to-even above; the exponential
//! [`crate::exp::exp_avx2`], the scalar one's bits), so every result is bit for bit the
//! scalar lanes'. On a divergence the states go back at the sample that diverged and the
//! loops' own [`ServoLoop::finish_sample`] reports it, the same error at the same sample and
//! lane. A group of two or three loops runs as four lanes, of five to seven as eight: the lanes
//! beyond the group are copies of its first loop (each lane's arithmetic is its own, so a copy
//! changes no other lane's bits, and it diverges exactly when the first loop does), run and then
//! dropped. Every other case (another friction model or law, f32, a structural mode, a full
//! trace, an injected force, a group of one loop, the portable path) runs on the scalar lanes:
//! [`run`] returns `None` for it and touches nothing.

use core::arch::x86_64::*;

use niasa_control::{DahlParams, DahlState as ModelState, PidCore, PidParams, Sensor};

use super::ServoLoop;
use crate::control::{ControlState, VectorLaw};
use crate::encoder::{ROUND_MAGIC, SMALL_COUNTS};
use crate::error::Result;
use crate::friction::{DahlLanes, DahlState, FrictionState};
use crate::noise::FourStreams;
use crate::plant::{Plant, PlantState};
use crate::profile::Reference;
use crate::simd::{clamp, each_lane, lanes_of, Simd};
use crate::trace::Recorder;

/// NIASA's model in one lane: `T/tau_d` \[-\], the model, its state.
type LaneModel = (f64, DahlParams<f64>, ModelState<f64>);

/// One lane's controller as the kernel reads it: the base PID's coefficients and state, the
/// encoder's memory, and NIASA's model (`T/tau_d`, the model, its state) for PID + NIASA.
#[derive(Clone, Copy)]
struct LaneLaw {
    pid: PidParams<f64>,
    core: PidCore<f64>,
    sensor: Sensor<f64>,
    model: Option<LaneModel>,
}

impl LaneLaw {
    /// The lane's law, if the kernel runs it (a plain PID, or NIASA with a shape-1 model).
    fn read(law: VectorLaw<'_>) -> Option<Self> {
        match law {
            VectorLaw::Pid(p, s) => Some(Self {
                pid: *p,
                core: s.pid,
                sensor: s.sensor,
                model: None,
            }),
            VectorLaw::Niasa(p, s) => p.model.unit_shape.then_some(Self {
                pid: p.pid,
                core: s.pid,
                sensor: s.sensor,
                model: Some((p.slope_t, p.model, s.model)),
            }),
        }
    }

    /// Writes the running state back into `law`.
    fn write(&self, law: VectorLaw<'_>) {
        match law {
            VectorLaw::Pid(_, s) => {
                (s.pid, s.sensor) = (self.core, self.sensor);
            }
            VectorLaw::Niasa(_, s) => {
                (s.pid, s.sensor) = (self.core, self.sensor);
                if let Some((_, _, m)) = self.model {
                    s.model = m;
                }
            }
        }
    }
}

/// Runs samples of `loops` (already primed) as [`ServoLoop::run_lockstep`] does, in the
/// whole-sample kernel, when it has a form of them (see the module's text): all `n`, or up to
/// the first that diverges (its error); the count run. `None` (nothing touched) when it has
/// no form of them.
pub(super) fn run<S: FrictionState, C: ControlState, R: Recorder>(
    loops: &mut [ServoLoop<S, C>],
    references: &[(&Reference, usize)],
    n: usize,
    recs: &mut [R],
    simd: Simd,
) -> Option<Result<usize>> {
    let m = loops.len();
    // One loop runs faster alone than as one of four lanes.
    if simd != Simd::Avx2 || !(2..=8).contains(&m) || loops[0].plant.has_mode() {
        return None;
    }
    let lanes = if m <= 4 { 4 } else { 8 };
    let mut plants = Vec::with_capacity(lanes);
    let mut laws = Vec::with_capacity(lanes);
    for servo in loops.iter_mut() {
        plants.push(*S::unit_dahl(&mut servo.ps)?);
        laws.push(LaneLaw::read(servo.cs.vector_law()?)?);
    }
    // The padding lanes: copies of the first loop.
    plants.resize(lanes, plants[0]);
    laws.resize(lanes, laws[0]);
    let niasa = laws[0].model.is_some();
    if laws.iter().any(|l| l.model.is_some() != niasa) {
        return None;
    }
    // A chain's references inject nothing (`Reference::injection` is for a loop transmission's
    // test signal, which a whole trace records).
    if references.iter().any(|(r, _)| !r.injection.is_empty()) {
        return None;
    }
    let mut padding: Vec<Vec<f64>> = (m..lanes).map(|_| Vec::with_capacity(n)).collect();
    let mut errors = Vec::with_capacity(lanes);
    for rec in recs.iter_mut() {
        errors.push(rec.errors()?);
    }
    errors.extend(padding.iter_mut());
    let mut references = references.to_vec();
    references.resize(lanes, references[0]);
    let references = &references[..];
    // SAFETY: the AVX2 path is chosen only where the CPU has AVX2 (`Simd::available`).
    Some(unsafe {
        match (lanes, niasa) {
            (4, false) => {
                kernel::<1, false, S, C>(loops, &mut plants, &mut laws, references, n, &mut errors)
            }
            (4, true) => {
                kernel::<1, true, S, C>(loops, &mut plants, &mut laws, references, n, &mut errors)
            }
            (_, false) => {
                kernel::<2, false, S, C>(loops, &mut plants, &mut laws, references, n, &mut errors)
            }
            (_, true) => {
                kernel::<2, true, S, C>(loops, &mut plants, &mut laws, references, n, &mut errors)
            }
        }
    })
}

/// The controllers of `4 G` lanes in registers: the base PID's coefficients (`-limit` beside
/// `limit`, a mask of the lanes with a snap feedforward) and state, the encoder's previous
/// reading, and NIASA's model (`T/tau_d`, `sigma_hat`, `-rate`, a mask of the zero-stiffness
/// models, the direction and `y`).
struct LawLanes<const G: usize> {
    kp: [__m256d; G],
    ki_t: [__m256d; G],
    kd_gain: [__m256d; G],
    alpha: [__m256d; G],
    kvff: [__m256d; G],
    kaff: [__m256d; G],
    limit: [__m256d; G],
    neg_limit: [__m256d; G],
    ksff: [__m256d; G],
    snap: [__m256d; G],
    integral: [__m256d; G],
    derivative: [__m256d; G],
    prev_error: [__m256d; G],
    prev_measured: [__m256d; G],
    slope_t: [__m256d; G],
    sigma: [__m256d; G],
    neg_rate: [__m256d; G],
    still: [__m256d; G],
    ms: [__m256d; G],
    my: [__m256d; G],
}

/// All bits set where `on(l)` (a blend mask), lane by lane.
#[target_feature(enable = "avx2")]
#[inline]
fn mask_of<const G: usize>(on: impl Fn(usize) -> bool) -> [__m256d; G] {
    lanes_of(|l| if on(l) { f64::from_bits(u64::MAX) } else { 0.0 })
}

impl<const G: usize> LawLanes<G> {
    #[target_feature(enable = "avx2")]
    fn load(laws: &[LaneLaw]) -> Self {
        let p = |f: fn(&PidParams<f64>) -> f64| lanes_of(|l| f(&laws[l].pid));
        let model = |f: fn(&LaneModel) -> f64, none: f64| {
            lanes_of(|l| laws[l].model.as_ref().map_or(none, f))
        };
        let sign = _mm256_set1_pd(-0.0);
        let limit = p(|p| p.limit);
        Self {
            kp: p(|p| p.kp),
            ki_t: p(|p| p.ki_t),
            kd_gain: p(|p| p.kd_gain),
            alpha: p(|p| p.alpha),
            kvff: p(|p| p.kvff),
            kaff: p(|p| p.kaff),
            limit,
            neg_limit: limit.map(|x| _mm256_xor_pd(x, sign)),
            ksff: p(|p| p.ksff),
            snap: mask_of(|l| laws[l].pid.ksff != 0.0),
            integral: lanes_of(|l| laws[l].core.integral),
            derivative: lanes_of(|l| laws[l].core.derivative),
            prev_error: lanes_of(|l| laws[l].core.prev_error),
            prev_measured: lanes_of(|l| laws[l].sensor.prev_measured),
            slope_t: model(|m| m.0, 0.0),
            sigma: model(|m| m.1.sigma, 0.0),
            neg_rate: model(|m| -m.1.rate, 0.0),
            still: mask_of(|l| laws[l].model.is_some_and(|m| m.1.rate == 0.0)),
            ms: model(|m| m.2.s, 1.0),
            my: model(|m| m.2.y, 1.0),
        }
    }

    /// Writes the running state back into `laws`.
    #[target_feature(enable = "avx2")]
    fn store(&self, laws: &mut [LaneLaw]) {
        each_lane(&self.integral, |l, e| laws[l].core.integral = e);
        each_lane(&self.derivative, |l, e| laws[l].core.derivative = e);
        each_lane(&self.prev_error, |l, e| laws[l].core.prev_error = e);
        each_lane(&self.prev_measured, |l, e| laws[l].sensor.prev_measured = e);
        each_lane(&self.ms, |l, e| {
            if let Some(m) = &mut laws[l].model {
                m.2.s = e;
            }
        });
        each_lane(&self.my, |l, e| {
            if let Some(m) = &mut laws[l].model {
                m.2.y = e;
            }
        });
    }

    /// One sample of group `g`: the command \[N\] for references `r` \[m\], feedforward inputs
    /// `vff` \[m/s\], `aff` \[m/s²\], `sff` \[m/s⁴\] and measured positions `measured` \[m\]:
    /// the metre-fed measurement (`Sensor::read_meters`), NIASA's model moved by the
    /// increment and its integral gain (`NiasaParams::step`), the PID (`PidParams::step`).
    ///
    /// # Safety
    /// The CPU must have AVX2 (inlined into its caller's AVX2 code).
    #[inline(always)]
    unsafe fn step<const NIASA: bool>(
        &mut self,
        g: usize,
        [r, vff, aff, sff, measured]: [__m256d; 5],
    ) -> __m256d {
        let all = _mm256_set1_pd;
        let (add, sub, mul) = (_mm256_add_pd, _mm256_sub_pd, _mm256_mul_pd);
        let e = sub(r, measured);
        let step = sub(measured, self.prev_measured[g]);
        self.prev_measured[g] = measured;
        let gain_t = if NIASA {
            let sign = all(-0.0);
            let (ms, my) = (self.ms[g], self.my[g]);
            let flip = _mm256_cmp_pd::<_CMP_LT_OQ>(mul(step, ms), _mm256_setzero_pd());
            let ms = _mm256_blendv_pd(ms, _mm256_xor_pd(ms, sign), flip);
            let my = _mm256_blendv_pd(my, sub(all(2.0), my), flip);
            let d = _mm256_andnot_pd(sign, step);
            let moved = mul(my, crate::exp::exp_avx2(mul(self.neg_rate[g], d)));
            let my = _mm256_blendv_pd(moved, my, self.still[g]);
            (self.ms[g], self.my[g]) = (ms, my);
            add(self.ki_t[g], mul(self.slope_t[g], mul(self.sigma[g], my)))
        } else {
            self.ki_t[g]
        };
        let integral = add(self.integral[g], mul(gain_t, e));
        self.integral[g] = clamp(integral, self.neg_limit[g], self.limit[g]);
        self.derivative[g] = add(
            mul(self.alpha[g], self.derivative[g]),
            mul(self.kd_gain[g], sub(e, self.prev_error[g])),
        );
        self.prev_error[g] = e;
        let u = add(
            add(
                add(
                    add(mul(self.kp[g], e), self.integral[g]),
                    self.derivative[g],
                ),
                mul(self.kvff[g], vff),
            ),
            mul(self.kaff[g], aff),
        );
        _mm256_blendv_pd(u, add(u, mul(self.ksff[g], sff)), self.snap[g])
    }
}

/// A lane's inputs at sample `j` of `reference`: reference \[m\], feedforward velocity
/// \[m/s\], acceleration \[m/s²\] and snap \[m/s⁴\], by the loop's timing rule (`interval`:
/// the interval `delay` samples on, of period `period` \[s\]); the snap only where the law
/// reads it (`snap`: a snap feedforward; without one the command is the sum without it, so
/// 0 stands in).
#[inline(always)]
fn inputs(
    reference: &Reference,
    j: usize,
    delay: usize,
    period: f64,
    (interval, snap): (bool, bool),
) -> [f64; 4] {
    let (vff, aff, sff) = if interval {
        let (vff, aff) = reference.interval_mean(j + delay, period);
        let sff = if snap {
            reference.interval_snap(j + delay, period)
        } else {
            0.0
        };
        (vff, aff, sff)
    } else {
        (reference.velocity[j], reference.acceleration[j], 0.0)
    };
    [reference.position[j], vff, aff, sff]
}

/// [`run`]'s kernel for `4 G` lanes, a plain PID or (`NIASA`) PID + NIASA: `plants` and `laws`
/// are the loops' states as read, `errors` their records. The samples run, or the error of
/// the one that diverged.
///
/// # Safety
/// The CPU must have AVX2.
#[target_feature(enable = "avx2")]
unsafe fn kernel<const G: usize, const NIASA: bool, S: FrictionState, C: ControlState>(
    loops: &mut [ServoLoop<S, C>],
    plants: &mut [PlantState<DahlState>],
    laws: &mut [LaneLaw],
    references: &[(&Reference, usize)],
    n: usize,
    errors: &mut [&mut Vec<f64>],
) -> Result<usize> {
    let all = _mm256_set1_pd;
    let (add, sub, mul) = (_mm256_add_pd, _mm256_sub_pd, _mm256_mul_pd);
    let sign = all(-0.0);
    let first = &loops[0];
    let p: Plant = first.plant;
    let (sn, fnz) = (first.sensor_noise, first.force_noise);
    let draws = first.draws();
    let q = first.quantiser;
    let (resolution, inv_resolution) = (all(q.resolution), all(q.inv));
    let (inv_kf, i_limit) = (all(first.inv_kf), all(first.amp.current_limit));
    let neg_i_limit = _mm256_xor_pd(i_limit, sign);
    let travel_limit = all(first.limit);
    let delay = first.pending.len();
    let period = first.period;
    // Each lane's feedforward timing and whether its law reads the snap.
    // Lane `l`'s loop: the first beyond the group (a padding lane).
    let m = loops.len();
    let of = |l: usize| if l < m { l } else { 0 };
    let rules: Vec<(bool, bool)> = (0..4 * G)
        .map(|l| (loops[of(l)].interval_ff, laws[l].pid.ksff != 0.0))
        .collect();
    let mut streams: [FourStreams; G] = core::array::from_fn(|g| {
        FourStreams::load(core::array::from_fn(|k| &loops[of(4 * g + k)].rng))
    });
    let mut plant = DahlLanes::<G>::load(&p, |l| &plants[l]);
    let mut law = LawLanes::<G>::load(laws);
    // The delay lines from each lane's slot on: `ring[q]` holds what lane l's line holds at
    // `(slot + q) mod delay`; `t` is the kernel's slot.
    let mut ring: Vec<[__m256d; G]> = (0..delay)
        .map(|q| lanes_of(|l| loops[of(l)].pending[(loops[of(l)].slot + q) % delay]))
        .collect();
    let mut t = 0;
    let zero = _mm256_setzero_pd();
    let mut done = n;
    let mut u_last = [zero; G];
    for j in 0..n {
        let mut i_cmd = [zero; G];
        let mut f_noise = [zero; G];
        for g in 0..G {
            let mut normals = [zero; 2];
            for d in normals.iter_mut().take(draws) {
                *d = streams[g].normal();
            }
            let noise_x = if sn > 0.0 {
                mul(all(sn), normals[0])
            } else {
                zero
            };
            f_noise[g] = if fnz > 0.0 {
                mul(all(fnz), normals[usize::from(sn > 0.0)])
            } else {
                zero
            };
            let xm = add(plant.x[g], noise_x);
            let measured = if q.resolution > 0.0 {
                let c = mul(xm, inv_resolution);
                let small =
                    _mm256_cmp_pd::<_CMP_LT_OQ>(_mm256_andnot_pd(sign, c), all(SMALL_COUNTS));
                let magic = sub(add(c, all(ROUND_MAGIC)), all(ROUND_MAGIC));
                let even = _mm256_round_pd::<{ _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC }>(c);
                mul(_mm256_blendv_pd(even, magic, small), resolution)
            } else {
                xm
            };
            let mut input = [[0.0; 4]; 4];
            for k in 0..4 {
                let l = 4 * g + k;
                let (reference, from) = references[l];
                let values = inputs(reference, from + j, delay, period, rules[l]);
                for (row, v) in input.iter_mut().zip(values) {
                    row[k] = v;
                }
            }
            // SAFETY: each row holds four doubles; the load needs no alignment.
            let [r, vff, aff, sff] =
                core::array::from_fn(|k| unsafe { _mm256_loadu_pd(input[k].as_ptr()) });
            let u = law.step::<NIASA>(g, [r, vff, aff, sff, measured]);
            let applied = if delay == 0 {
                u
            } else {
                let a = ring[t][g];
                ring[t][g] = u;
                a
            };
            i_cmd[g] = clamp(mul(applied, inv_kf), neg_i_limit, i_limit);
            if p.lag == 0.0 {
                plant.i[g] = i_cmd[g];
            }
            // The record: `reference - measured`, the law's error (the same operation).
            let e = sub(r, measured);
            each_lane(&[e], |k, e| errors[4 * g + k].push(e));
            u_last[g] = u;
        }
        if delay > 0 {
            t = if t + 1 == delay { 0 } else { t + 1 };
        }
        plant.advance(&p, i_cmd, f_noise);
        let inf = all(f64::INFINITY);
        let mut fine = true;
        for ((x, v), u) in plant.x.iter().zip(&plant.v).zip(&u_last) {
            let x_ok = _mm256_cmp_pd::<_CMP_LE_OQ>(_mm256_andnot_pd(sign, *x), travel_limit);
            let v_ok = _mm256_cmp_pd::<_CMP_LT_OQ>(_mm256_andnot_pd(sign, *v), inf);
            let u_ok = _mm256_cmp_pd::<_CMP_LT_OQ>(_mm256_andnot_pd(sign, *u), inf);
            fine &= _mm256_movemask_pd(_mm256_and_pd(_mm256_and_pd(x_ok, v_ok), u_ok)) == 0b1111;
        }
        if !fine {
            done = j;
            break;
        }
    }
    // Back into the loops: after `done` whole samples, and the one that diverged if any.
    for (group, streams) in loops.chunks_mut(4).zip(&streams) {
        streams.store(group.iter_mut().map(|servo| &mut servo.rng));
    }
    plant.store(|l, x, v, i, s, y| {
        let ps = &mut plants[l];
        (ps.x, ps.v, ps.current, ps.friction.s, ps.friction.y) = (x, v, i, s, y);
    });
    law.store(laws);
    for (q, held) in ring.iter().enumerate() {
        each_lane(held, |l, e| {
            if let Some(servo) = loops.get_mut(l) {
                servo.pending[(servo.slot + q) % delay] = e;
            }
        });
    }
    let ran = if done < n { done + 1 } else { n };
    for (l, servo) in loops.iter_mut().enumerate() {
        if let Some(ps) = S::unit_dahl(&mut servo.ps) {
            *ps = plants[l];
        }
        if let Some(cs) = servo.cs.vector_law() {
            laws[l].write(cs);
        }
        if delay > 0 {
            servo.slot = (servo.slot + ran) % delay;
        }
    }
    if done < n {
        // The loops' own test and error (the vector test is the same predicate).
        let mut u = [0.0; 8];
        each_lane(&u_last, |l, e| u[l] = e);
        for (l, servo) in loops.iter_mut().enumerate() {
            servo.k += done;
            servo.finish_sample(u[l])?;
        }
        return Ok(ran);
    }
    for servo in loops.iter_mut() {
        servo.k += n;
    }
    Ok(n)
}

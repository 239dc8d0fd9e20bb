//! The friction-free servo loop as a discrete linear system (nalgebra): the one implementation
//! behind `niasa.linear_loop`, the PID tuner and the linear-limit tests.
//!
//! With no friction, no noise, no quantisation and no saturation the loop of [`crate::sim`] is
//! linear and time invariant at the sample rate. Its parts:
//!
//! * [`DiscretePlant`]: the exact zero-order-hold discretisation of the rigid body (mass, viscous
//!   term) and of the optional first-order current loop, from force command \[N\] to position \[m\],
//!   plus the computational delay of `d` samples;
//! * [`pid_terms`]: the discrete PID's integral and filtered-derivative factors at `z`;
//! * [`plant_response`], [`controller_response`], [`loop_response`]: `P`, `C` and the loop
//!   transmission `L = C P` at `z = e^{j2πf/f_s}`;
//! * [`ClosedLoop`]: the closed loop's state-space matrices, its time response (against which
//!   the simulation is checked in the linear limit) and its poles.
//!
//! The frequency responses are evaluated with the same floating-point operations, in the same
//! order, as the LAPACK/numpy path niasa's Python layer used before it called this module (a
//! resolvent solve by back substitution with the reciprocal of each pivot, complex products with
//! fused multiply-adds, Smith's complex division), so that a PID tuned on the default stage is
//! bit for bit the one of earlier versions, and so is every result computed with it.

use crate::exp::exp;
use nalgebra::{Complex, DMatrix, DVector};

use crate::control::{Controller, Pid};
use crate::error::{NiasaError, Result};
use crate::stage::Stage;

/// A complex number (the type numpy calls `complex128`).
pub type C64 = Complex<f64>;

/// `a · b` with each part formed by one fused multiply-add (as an optimised BLAS does).
fn mul_fused(a: C64, b: C64) -> C64 {
    C64::new(
        a.re.mul_add(b.re, -(a.im * b.im)),
        a.re.mul_add(b.im, a.im * b.re),
    )
}

/// `1 / u` as a triangular solve forms a pivot's reciprocal (scaled by the larger part).
fn pivot_reciprocal(u: C64) -> C64 {
    if u.re.abs() >= u.im.abs() {
        let ratio = u.im / u.re;
        let den = 1.0 / (u.re * ratio.mul_add(ratio, 1.0));
        C64::new(den, -ratio * den)
    } else {
        let ratio = u.re / u.im;
        let den = 1.0 / (u.im * ratio.mul_add(ratio, 1.0));
        C64::new(ratio * den, -den)
    }
}

/// `1 / w`, scaled by the larger part of `w`.
fn reciprocal(w: C64) -> C64 {
    if w.im.abs() <= w.re.abs() {
        let r = w.im / w.re;
        let d = w.re + w.im * r;
        C64::new(1.0 / d, -r / d)
    } else {
        let r = w.re / w.im;
        let d = w.re * r + w.im;
        C64::new(r / d, -1.0 / d)
    }
}

/// `a / b` by Smith's algorithm (no overflow for large parts of `b`).
fn divide(a: C64, b: C64) -> C64 {
    if b.re.abs() >= b.im.abs() {
        let rat = b.im / b.re;
        let scl = 1.0 / (b.re + b.im * rat);
        C64::new((a.re + a.im * rat) * scl, (a.im - a.re * rat) * scl)
    } else {
        let rat = b.re / b.im;
        let scl = 1.0 / (b.im + b.re * rat);
        C64::new((a.re * rat + a.im) * scl, (a.im * rat - a.re) * scl)
    }
}

/// `a · b`, plainly.
fn mul(a: C64, b: C64) -> C64 {
    C64::new(a.re * b.re - a.im * b.im, a.re * b.im + a.im * b.re)
}

/// The matrix exponential `e^M` by its Taylor series, with scaling and squaring so that the
/// series runs on a matrix of 1-norm at most 1/2 (it then converges to rounding in about 15
/// terms). On a nilpotent matrix, such as a rigid body's augmented matrix, the series ends by
/// itself and the result is exact to the rounding of its few products.
pub(crate) fn expm(m: &DMatrix<f64>) -> DMatrix<f64> {
    let n = m.nrows();
    let norm = (0..n)
        .map(|j| m.column(j).iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max);
    let squarings = if norm > 0.5 {
        libm::log2(norm / 0.5).ceil() as i32
    } else {
        0
    };
    let x = m * 2f64.powi(-squarings);
    let mut sum = DMatrix::identity(n, n);
    let mut term = DMatrix::identity(n, n);
    for k in 1..=40 {
        term = &term * &x / f64::from(k);
        sum += &term;
        if term.amax() <= f64::EPSILON * 1e-3 * sum.amax() {
            break;
        }
    }
    for _ in 0..squarings {
        sum = &sum * &sum;
    }
    sum
}

/// The stage's plant under a zero-order hold: rigid body, viscous term and current loop.
///
/// State `p = [x [m], v [m/s]]`, with a current loop `[x, v, i [A]]`:
/// `ẋ = v`, `m v̇ = -c v + K_f i + F` and `i̇ = ω_c (u / K_f - i)` (`ω_c = 2π·current_bandwidth`);
/// without one the force command `u` \[N\] acts on the mass directly. `F` \[N\] is a force on the
/// mass itself (the bias). The matrices are the exact discretisation over one period `T`: the
/// exponential of the augmented matrix `T [[A, B], [0, 0]]`.
#[derive(Debug, Clone)]
pub struct DiscretePlant {
    /// State matrix `A_d` (upper triangular).
    pub a: DMatrix<f64>,
    /// Input column of the force command \[N\] (through the current loop, if any).
    pub b_command: DVector<f64>,
    /// Input column of a force on the mass \[N\] (the bias force).
    pub b_force: DVector<f64>,
    /// Computational delay from measurement to applied command \[samples\].
    pub delay: usize,
    /// Sample period \[s\].
    pub period: f64,
}

impl DiscretePlant {
    /// The plant of `stage` (its friction, noise, quantisation and saturation are ignored).
    pub fn new(stage: &Stage) -> Self {
        if let Some(mode) = &stage.mode {
            return Self::flexible(stage, mode);
        }
        let m = stage.mass;
        let c = stage.viscous;
        let n = if stage.current_bandwidth.is_some() {
            3
        } else {
            2
        };
        // Augmented matrix [[A, b_command, b_force], [0, 0, 0]] · T.
        let mut aug = DMatrix::zeros(n + 2, n + 2);
        aug[(0, 1)] = 1.0;
        aug[(1, 1)] = -c / m;
        aug[(1, n + 1)] = 1.0 / m;
        match stage.current_bandwidth {
            Some(bw) => {
                let wc = 2.0 * std::f64::consts::PI * bw;
                let kf = stage.force_constant;
                aug[(1, 2)] = kf / m;
                aug[(2, 2)] = -wc;
                aug[(2, n)] = wc / kf;
            }
            None => aug[(1, n)] = 1.0 / m,
        }
        Self::discretised(stage, &aug, n)
    }

    /// With a structural mode ([`crate::mode`]): state `[x, v, q, w]` (load position and
    /// velocity, motor-load deflection and its rate), `[x, v, q, w, i]` with a current loop; the
    /// force command and the bias act on the motor, the encoder reads the load.
    fn flexible(stage: &Stage, mode: &crate::mode::Mode) -> Self {
        let (a4, b_motor) = mode.continuous(stage.mass, stage.viscous);
        let n = if stage.current_bandwidth.is_some() {
            5
        } else {
            4
        };
        let mut aug = DMatrix::zeros(n + 2, n + 2);
        aug.view_mut((0, 0), (4, 4)).copy_from(&a4);
        aug[(3, n + 1)] = b_motor;
        match stage.current_bandwidth {
            Some(bw) => {
                let wc = 2.0 * std::f64::consts::PI * bw;
                let kf = stage.force_constant;
                aug[(3, 4)] = kf * b_motor;
                aug[(4, 4)] = -wc;
                aug[(4, n)] = wc / kf;
            }
            None => aug[(3, n)] = b_motor,
        }
        Self::discretised(stage, &aug, n)
    }

    /// The plant of the continuous augmented matrix `aug` (`n` states, then the force command
    /// and the bias force as two inputs) held over `stage`'s period: `expm(aug T)`'s blocks.
    fn discretised(stage: &Stage, aug: &DMatrix<f64>, n: usize) -> Self {
        let t = stage.period();
        let e = expm(&(aug * t));
        Self {
            a: e.view((0, 0), (n, n)).into_owned(),
            b_command: e.view((0, n), (n, 1)).column(0).into_owned(),
            b_force: e.view((0, n + 1), (n, 1)).column(0).into_owned(),
            delay: stage.delay_samples,
            period: t,
        }
    }

    /// Number of plant states (2, or 3 with a current loop; 4 or 5 with a structural mode).
    pub fn states(&self) -> usize {
        self.a.nrows()
    }

    /// `P(z)`: position \[m\] per force command \[N\] at `z`, delay included,
    /// `x₀` of `(zI − A_d)⁻¹ b_command` times `z^{-d}`.
    pub fn response(&self, z: C64) -> C64 {
        if self.states() > 3 {
            return self.response_general(z);
        }
        let n = self.states();
        // zI - A_d is upper triangular: back substitution.
        let mut rhs: Vec<C64> = self.b_command.iter().map(|&b| C64::new(b, 0.0)).collect();
        let mut x = vec![C64::new(0.0, 0.0); n];
        for i in (0..n).rev() {
            let pivot = C64::new(z.re - self.a[(i, i)], z.im);
            x[i] = mul_fused(pivot_reciprocal(pivot), rhs[i]);
            for (k, r) in rhs.iter_mut().enumerate().take(i) {
                let u = -self.a[(k, i)];
                *r = C64::new(r.re - x[i].re * u, r.im - x[i].im * u);
            }
        }
        match self.delay {
            0 => x[0],
            d => {
                let mut w = z;
                for _ in 1..d {
                    w = mul(w, z);
                }
                mul_fused(x[0], reciprocal(w))
            }
        }
    }

    /// [`DiscretePlant::response`] for a state matrix that is not triangular (a structural
    /// mode): an LU solve of `(zI − A_d) x = b_command`.
    fn response_general(&self, z: C64) -> C64 {
        let n = self.states();
        let m = DMatrix::from_fn(n, n, |r, c| {
            let diag = if r == c { z } else { C64::new(0.0, 0.0) };
            diag - C64::new(self.a[(r, c)], 0.0)
        });
        let rhs = DVector::from_fn(n, |r, _| C64::new(self.b_command[r], 0.0));
        let x0 = m
            .lu()
            .solve(&rhs)
            .map_or(C64::new(f64::NAN, f64::NAN), |x| x[0]);
        let mut w = C64::new(1.0, 0.0);
        for _ in 0..self.delay {
            w = mul(w, z);
        }
        x0 / w
    }
}

/// `z = e^{j2πf/f_s}` for each frequency `f` \[Hz\], which must be finite and in (0, Nyquist).
pub fn unit_circle(stage: &Stage, freqs: &[f64]) -> Result<Vec<C64>> {
    let fs = stage.sample_rate;
    let mut out = crate::error::buffer("freqs", freqs.len())?;
    for &f in freqs {
        if !(f.is_finite() && f > 0.0 && f < 0.5 * fs) {
            return Err(NiasaError::InvalidParameter {
                name: "freqs",
                value: f,
                unit: "Hz",
                reason: "every frequency must be finite and lie in (0, Nyquist)",
            });
        }
        let theta = 2.0 * std::f64::consts::PI * f * (1.0 / fs);
        out.push(C64::new(libm::cos(theta), libm::sin(theta)));
    }
    Ok(out)
}

/// Pole `α = e^{-2π f_d T}` of the derivative's low-pass (0 when unfiltered).
fn derivative_pole(cutoff: Option<f64>, period: f64) -> f64 {
    match cutoff {
        Some(f) => exp(-2.0 * std::f64::consts::PI * f * period),
        None => 0.0,
    }
}

/// The discrete PID's factors at `z`: the integral `T z / (z − 1)` \[s\] and the filtered
/// derivative `(1 − α)/T · (z − 1)/(z − α)` \[1/s\], so that `C = kp + ki·I + kd·D`
/// (backward-rectangular integral, derivative through a first-order low-pass of corner
/// `cutoff` \[Hz\], `α = e^{-2π·cutoff·T}`; unfiltered when `None`).
pub fn pid_terms(cutoff: Option<f64>, period: f64, z: C64) -> (C64, C64) {
    let alpha = derivative_pole(cutoff, period);
    let zm1 = C64::new(z.re - 1.0, z.im);
    let integral = divide(C64::new(period * z.re, period * z.im), zm1);
    let g = (1.0 - alpha) / period;
    let derivative = divide(
        C64::new(g * zm1.re, g * zm1.im),
        C64::new(z.re - alpha, z.im),
    );
    (integral, derivative)
}

/// `C(z)` \[N/m\] of `pid` at `z`.
fn pid_response(pid: &Pid, period: f64, z: C64) -> C64 {
    let (i, d) = pid_terms(pid.derivative_cutoff, period, z);
    C64::new(
        pid.kp + pid.ki * i.re + pid.kd * d.re,
        pid.ki * i.im + pid.kd * d.im,
    )
}

/// The plant `P` from force command \[N\] to measured position \[m\] at `freqs` \[Hz\].
pub fn plant_response(stage: &Stage, freqs: &[f64]) -> Result<Vec<C64>> {
    let plant = DiscretePlant::new(stage);
    Ok(unit_circle(stage, freqs)?
        .into_iter()
        .map(|z| plant.response(z))
        .collect())
}

/// The controller `C` \[N/m\] at `freqs` \[Hz\]: the base PID (a NIASA term is a nonlinear
/// function of the friction state and absent from the friction-free loop).
pub fn controller_response(
    stage: &Stage,
    controller: &Controller,
    freqs: &[f64],
) -> Result<Vec<C64>> {
    let (pid, t) = (controller.base(), stage.period());
    Ok(unit_circle(stage, freqs)?
        .into_iter()
        .map(|z| pid_response(pid, t, z))
        .collect())
}

/// The loop transmission `L = C P` \[-\] of the friction-free loop at `freqs` \[Hz\]; the closed
/// loop is `1 / (1 + L)`.
pub fn loop_response(stage: &Stage, controller: &Controller, freqs: &[f64]) -> Result<Vec<C64>> {
    let plant = DiscretePlant::new(stage);
    let (pid, t) = (controller.base(), stage.period());
    Ok(unit_circle(stage, freqs)?
        .into_iter()
        .map(|z| mul_fused(pid_response(pid, t, z), plant.response(z)))
        .collect())
}

/// `D⁻¹ M D` for the diagonal `D` of powers of two that makes each row and column of similar
/// size (the balancing of Parlett and Reinsch, as LAPACK's `gebal`): same eigenvalues, computed
/// far more accurately when the entries differ by many orders of magnitude.
fn balanced(m: &DMatrix<f64>) -> DMatrix<f64> {
    let mut a = m.clone();
    let n = a.nrows();
    let mut converged = false;
    while !converged {
        converged = true;
        for i in 0..n {
            let off = |v: nalgebra::DVectorView<'_, f64>| -> f64 {
                v.iter()
                    .enumerate()
                    .filter(|&(j, _)| j != i)
                    .map(|(_, x)| x.abs())
                    .sum()
            };
            let (mut c, mut r) = (off(a.column(i)), off(a.row(i).transpose().as_view()));
            if c == 0.0 || r == 0.0 {
                continue;
            }
            let total = c + r;
            let mut f = 1.0;
            while c < r / 2.0 {
                c *= 2.0;
                r /= 2.0;
                f *= 2.0;
            }
            while c >= r * 2.0 {
                c /= 2.0;
                r *= 2.0;
                f /= 2.0;
            }
            if c + r < 0.95 * total {
                converged = false;
                a.row_mut(i).scale_mut(1.0 / f);
                a.column_mut(i).scale_mut(f);
            }
        }
    }
    a
}

/// State-space matrices of the friction-free closed loop, `s[k+1] = A s[k] + B w[k]`.
///
/// State `s = [p, I[k-1], ζ[k], q_1 … q_d]`: the plant's state `p` ([`DiscretePlant`]), the
/// integral term \[N\], the derivative filter's state `ζ[k] = α D[k-1] − g e[k-1]` \[N\] (with
/// `g = kd (1 − α)/T`, so that `D[k] = ζ[k] + g e[k]`: a minimal realisation, two states for
/// the PID's two poles 1 and α) and the `d` delayed commands \[N\], oldest first. Input
/// `w = [r, v_ff, a_ff, F_bias]`: reference \[m\], the velocity \[m/s\] and acceleration \[m/s²\]
/// the feedforward multiplies at that sample (by the loop's [`crate::FeedforwardTiming`] rule)
/// and the bias force \[N\]. The eigenvalues of `A` are the closed-loop poles.
#[derive(Debug, Clone)]
pub struct ClosedLoop {
    /// State matrix.
    pub a: DMatrix<f64>,
    /// Input matrix (inputs: reference \[m\], reference velocity \[m/s\], reference acceleration
    /// \[m/s²\], bias force \[N\]).
    pub b: DMatrix<f64>,
    /// Number of plant states (the integral term's index).
    plant_states: usize,
    /// `g = kd (1 − α)/T` \[N/m\], the derivative gain per sample.
    derivative_gain: f64,
}

impl ClosedLoop {
    /// Builds the loop for `stage` (its friction, noise and quantisation are ignored) and
    /// `controller`'s base PID (a NIASA model, if any, is ignored: friction-free means no slope).
    /// The snap feedforward `ksff` is not one of the inputs: [`ClosedLoop::response`] is that of
    /// a PID with `ksff = 0` (the poles do not depend on it).
    pub fn new(stage: &Stage, controller: &Controller) -> Self {
        let plant = DiscretePlant::new(stage);
        let t = stage.period();
        let p = *controller.base();
        let alpha = derivative_pole(p.derivative_cutoff, t);
        let g = p.kd * (1.0 - alpha) / t;
        let np = plant.states();
        let d = plant.delay;
        let (ii, iz, iq) = (np, np + 1, np + 2);
        let n = np + 2 + d;
        // e[k] = r - x as coefficients over (state, input).
        let mut e_s = DVector::zeros(n);
        e_s[0] = -1.0;
        let mut e_w = DVector::zeros(4);
        e_w[0] = 1.0;
        // I[k] = I[k-1] + ki T e ; D[k] = ζ + g e ; ζ+ = α ζ + (α g − g) e
        let mut i_s = &e_s * (p.ki * t);
        i_s[ii] += 1.0;
        let i_w = &e_w * (p.ki * t);
        let mut d_s = &e_s * g;
        d_s[iz] += 1.0;
        let d_w = &e_w * g;
        let mut z_s = &e_s * (alpha * g - g);
        z_s[iz] += alpha;
        let z_w = &e_w * (alpha * g - g);
        // u = kp e + I + D + kvff v_ff + kaff a_ff
        let u_s = &e_s * p.kp + &i_s + &d_s;
        let mut u_w = &e_w * p.kp + &i_w + &d_w;
        u_w[1] += p.kvff;
        u_w[2] += p.kaff;
        // Applied command: the oldest pending output, or u itself without delay.
        let (f_s, f_w) = if d == 0 {
            (u_s.clone(), u_w.clone())
        } else {
            let mut fs = DVector::zeros(n);
            fs[iq] = 1.0;
            (fs, DVector::zeros(4))
        };

        let mut a = DMatrix::zeros(n, n);
        let mut b = DMatrix::zeros(n, 4);
        // p+ = A_d p + b_command F + b_force F_bias
        for r in 0..np {
            let mut row_s = &f_s * plant.b_command[r];
            for c in 0..np {
                row_s[c] += plant.a[(r, c)];
            }
            let mut row_w = &f_w * plant.b_command[r];
            row_w[3] += plant.b_force[r];
            a.set_row(r, &row_s.transpose());
            b.set_row(r, &row_w.transpose());
        }
        let mut set_row = |row: usize, s: &DVector<f64>, w: &DVector<f64>| {
            a.set_row(row, &s.transpose());
            b.set_row(row, &w.transpose());
        };
        set_row(ii, &i_s, &i_w);
        set_row(iz, &z_s, &z_w);
        for j in 0..d {
            if j + 1 < d {
                let mut q = DVector::zeros(n);
                q[iq + j + 1] = 1.0;
                set_row(iq + j, &q, &DVector::zeros(4));
            } else {
                set_row(iq + j, &u_s, &u_w);
            }
        }
        Self {
            a,
            b,
            plant_states: np,
            derivative_gain: g,
        }
    }

    /// Positions \[m\] at each sample for inputs `w[k] = [r, v_ff, a_ff, F_bias]`, starting at rest
    /// at position `x0` with the previous error equal to the first one (as the simulation does)
    /// and the delay line holding `held` \[N\] (oldest first; missing entries are 0).
    pub fn response(&self, x0: f64, held: &[f64], inputs: &[[f64; 4]]) -> Vec<f64> {
        let n = self.a.nrows();
        let iq = self.plant_states + 2;
        let mut s = DVector::zeros(n);
        s[0] = x0;
        for (j, &q) in held.iter().enumerate().take(n - iq) {
            s[iq + j] = q;
        }
        if let Some(w) = inputs.first() {
            // ζ[0] = α·0 − g e[-1] with e[-1] = e[0].
            s[self.plant_states + 1] = -self.derivative_gain * (w[0] - x0);
        }
        let mut out = Vec::with_capacity(inputs.len());
        for w in inputs {
            out.push(s[0]);
            let wv = DVector::from_row_slice(w);
            s = &self.a * &s + &self.b * wv;
        }
        out
    }

    /// The closed-loop poles (z-plane): the eigenvalues of the state matrix, balanced first
    /// (its entries span some fifteen orders of magnitude, from metres to newtons).
    pub fn poles(&self) -> Vec<C64> {
        balanced(&self.a)
            .complex_eigenvalues()
            .iter()
            .copied()
            .collect()
    }

    /// Largest magnitude among the closed-loop poles (< 1 for a stable loop).
    pub fn spectral_radius(&self) -> f64 {
        self.poles().iter().map(|c| c.norm()).fold(0.0, f64::max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rigid(viscous: f64, current_bandwidth: Option<f64>) -> Stage {
        let mut s = Stage::als130h();
        s.viscous = viscous;
        s.current_bandwidth = current_bandwidth;
        s
    }

    #[test]
    fn rigid_body_zoh_is_the_closed_form() {
        let s = rigid(0.0, None);
        let p = DiscretePlant::new(&s);
        let (t, m) = (s.period(), s.mass);
        assert_eq!(p.a[(0, 0)], 1.0);
        assert_eq!(p.a[(0, 1)], t);
        assert_eq!(p.a[(1, 0)], 0.0);
        assert_eq!(p.a[(1, 1)], 1.0);
        assert_eq!(p.b_command[0], t * t / (2.0 * m));
        assert_eq!(p.b_command[1], t / m);
        assert_eq!(p.b_force, p.b_command);
    }

    #[test]
    fn viscous_zoh_matches_the_exponentials() {
        let s = rigid(40.0, None);
        let p = DiscretePlant::new(&s);
        let (t, m, a) = (s.period(), s.mass, 40.0 / s.mass);
        let e = (-a * t).exp();
        let close = |x: f64, y: f64| (x - y).abs() <= 1e-9 * y.abs();
        assert!(close(p.a[(1, 1)], e));
        assert!(close(p.a[(0, 1)], (1.0 - e) / a));
        assert!(close(p.b_command[1], (1.0 - e) / (a * m)));
        assert!(close(p.b_command[0], (t - (1.0 - e) / a) / (a * m)));
    }

    #[test]
    fn plant_response_of_the_double_integrator() {
        // P(z) = T²/(2m) (z + 1) / (z − 1)² z^{-d}
        let s = rigid(0.0, None);
        let (t, m) = (s.period(), s.mass);
        let freqs = [1.0, 37.0, 100.0, 999.0, 3999.0];
        for (z, p) in unit_circle(&s, &freqs)
            .unwrap()
            .into_iter()
            .zip(plant_response(&s, &freqs).unwrap())
        {
            let one = C64::new(1.0, 0.0);
            let want = (z + one) / ((z - one) * (z - one) * z) * (t * t / (2.0 * m));
            assert!((p - want).norm() <= 1e-12 * want.norm(), "{p} vs {want}");
        }
    }

    #[test]
    fn current_loop_reduces_to_the_rigid_body_when_fast() {
        let fast = plant_response(&rigid(0.0, Some(1e9)), &[50.0]).unwrap()[0];
        let ideal = plant_response(&rigid(0.0, None), &[50.0]).unwrap()[0];
        assert!((fast - ideal).norm() <= 1e-6 * ideal.norm());
    }

    #[test]
    fn closed_loop_poles_are_the_roots_of_one_plus_l() {
        for (v, bw) in [
            (0.0, None),
            (3.0, None),
            (0.0, Some(2500.0)),
            (3.0, Some(2500.0)),
        ] {
            let s = rigid(v, bw);
            let pid = Pid {
                kp: 4.0e5,
                ki: 4.0e7,
                kd: 900.0,
                derivative_cutoff: Some(500.0),
                kvff: 0.0,
                kaff: 0.0,
                ksff: 0.0,
                feedforward_timing: crate::FeedforwardTiming::Interval,
            };
            let c = Controller::pid(pid);
            let cl = ClosedLoop::new(&s, &c);
            let plant = DiscretePlant::new(&s);
            assert_eq!(cl.poles().len(), plant.states() + 2 + s.delay_samples);
            for z in cl.poles() {
                if z.norm() < 1e-6 {
                    continue;
                }
                // 1 + C P = 0 at every pole.
                let l = pid_response(&pid, s.period(), z) * plant.response(z);
                assert!(
                    (l + 1.0).norm() < 1e-7 * l.norm(),
                    "pole {z}: 1 + L = {}",
                    l + 1.0
                );
            }
            assert!(cl.spectral_radius() < 1.0);
        }
    }

    #[test]
    fn frequencies_outside_the_band_are_refused() {
        let s = rigid(0.0, None);
        for f in [0.0, -1.0, 4000.0, f64::NAN, f64::INFINITY] {
            let e = plant_response(&s, &[10.0, f]).unwrap_err();
            assert!(matches!(
                e,
                NiasaError::InvalidParameter { name: "freqs", .. }
            ));
        }
    }
}

//! The friction-free servo loop as a discrete linear state-space system (nalgebra).
//!
//! With no friction, no noise, no quantisation, no viscous term, an ideal current loop and no
//! saturation, the loop of [`crate::sim`] is linear and time invariant at the sample rate:
//! `z[k+1] = A z[k] + B w[k]`, `x[k] = C z[k]`, with state
//! `z = [x, v, I[k-1], D[k-1], e[k-1], q_1 … q_d]` (position, velocity, integral, derivative,
//! previous error and the `d` delayed outputs, oldest first) and input
//! `w = [r, v_ff, a_ff, F_bias]`, where `v_ff` and `a_ff` are the velocity and acceleration the
//! feedforward multiplies at that sample (by the loop's [`crate::FeedforwardTiming`] rule). The
//! plant part is the exact zero-order-hold discretisation
//! of the double integrator. This is the independent computation the simulation is checked
//! against in the linear limit.

use nalgebra::{DMatrix, DVector};

use crate::control::Controller;
use crate::stage::Stage;

/// State-space matrices of the friction-free closed loop.
#[derive(Debug, Clone)]
pub struct ClosedLoop {
    /// State matrix.
    pub a: DMatrix<f64>,
    /// Input matrix (inputs: reference [m], reference velocity [m/s], reference acceleration
    /// [m/s²], bias force [N]).
    pub b: DMatrix<f64>,
}

impl ClosedLoop {
    /// Builds the loop for `stage` (its friction, noise and quantisation are ignored) and
    /// `controller`'s base PID (a NIASA model, if any, is ignored: friction-free means no slope).
    pub fn new(stage: &Stage, controller: &Controller) -> Self {
        let t = stage.period();
        let m = stage.mass;
        let p = *controller.base();
        let alpha = match p.derivative_cutoff {
            Some(f) => (-2.0 * std::f64::consts::PI * f * t).exp(),
            None => 0.0,
        };
        let g = p.kd * (1.0 - alpha) / t;
        let d = stage.delay_samples;
        let n = 5 + d;
        // Rows of e[k] = r - x as coefficients over (state, input).
        let mut e_z = DVector::zeros(n);
        e_z[0] = -1.0;
        let mut e_w = DVector::zeros(4);
        e_w[0] = 1.0;
        // I[k] = I[k-1] + ki*T*e ; D[k] = alpha*D[k-1] + g*(e - e[k-1])
        let mut i_z = e_z.clone() * (p.ki * t);
        i_z[2] += 1.0;
        let i_w = e_w.clone() * (p.ki * t);
        let mut d_z = e_z.clone() * g;
        d_z[3] += alpha;
        d_z[4] -= g;
        let d_w = e_w.clone() * g;
        // u = kp e + I + D + kvff vr + kaff ar
        let u_z = e_z.clone() * p.kp + &i_z + &d_z;
        let mut u_w = e_w.clone() * p.kp + &i_w + &d_w;
        u_w[1] += p.kvff;
        u_w[2] += p.kaff;
        // Applied force: the oldest pending output, or u itself without delay; plus bias.
        let (f_z, mut f_w) = if d == 0 {
            (u_z.clone(), u_w.clone())
        } else {
            let mut fz = DVector::zeros(n);
            fz[5] = 1.0;
            (fz, DVector::zeros(4))
        };
        f_w[3] += 1.0;

        let mut a = DMatrix::zeros(n, n);
        let mut b = DMatrix::zeros(n, 4);
        let mut set_row = |row: usize, z: &DVector<f64>, w: &DVector<f64>| {
            a.set_row(row, &z.transpose());
            b.set_row(row, &w.transpose());
        };
        // x+ = x + T v + T²/(2m) F ; v+ = v + T/m F
        let mut x_z = f_z.clone() * (t * t / (2.0 * m));
        x_z[0] += 1.0;
        x_z[1] += t;
        set_row(0, &x_z, &(f_w.clone() * (t * t / (2.0 * m))));
        let mut v_z = f_z.clone() * (t / m);
        v_z[1] += 1.0;
        set_row(1, &v_z, &(f_w.clone() * (t / m)));
        set_row(2, &i_z, &i_w);
        set_row(3, &d_z, &d_w);
        set_row(4, &e_z, &e_w);
        for j in 0..d {
            if j + 1 < d {
                let mut q = DVector::zeros(n);
                q[5 + j + 1] = 1.0;
                set_row(5 + j, &q, &DVector::zeros(4));
            } else {
                set_row(5 + j, &u_z, &u_w);
            }
        }
        Self { a, b }
    }

    /// Positions [m] at each sample for inputs `w[k] = [r, v_ff, a_ff, F_bias]`, starting at rest
    /// at position `x0` with the previous error equal to the first one (as the simulation does)
    /// and the delay line holding `held` [N] (oldest first; missing entries are 0).
    pub fn response(&self, x0: f64, held: &[f64], inputs: &[[f64; 4]]) -> Vec<f64> {
        let n = self.a.nrows();
        let mut z = DVector::zeros(n);
        z[0] = x0;
        for (j, &q) in held.iter().enumerate().take(n - 5) {
            z[5 + j] = q;
        }
        if let Some(w) = inputs.first() {
            z[4] = w[0] - x0;
        }
        let mut out = Vec::with_capacity(inputs.len());
        for w in inputs {
            out.push(z[0]);
            let wv = DVector::from_row_slice(w);
            z = &self.a * &z + &self.b * wv;
        }
        out
    }

    /// Largest magnitude among the closed-loop poles (< 1 for a stable loop).
    pub fn spectral_radius(&self) -> f64 {
        self.a
            .complex_eigenvalues()
            .iter()
            .map(|c| c.norm())
            .fold(0.0, f64::max)
    }
}

//! Reference profiles: point-to-point moves, the decaying-sinusoid identification profile
//! (paper Fig. 7), and arbitrary position arrays — all turned into sampled position, velocity and
//! acceleration for the controller and its feedforward.

use crate::error::{buffer, finite, non_negative, positive, sample_count, NiasaError, Result};
use crate::exp::exp;

/// A piece of constant jerk \[m/s³\] lasting `duration` \[s\], entered with acceleration
/// `accel` \[m/s²\] (acceleration may jump between pieces; position and velocity are continuous).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Piece {
    duration: f64,
    accel: f64,
    jerk: f64,
}

/// A rest-to-rest move of `distance` \[m\] with limited acceleration, optional velocity and jerk
/// limits; it holds the target afterwards.
///
/// Without a jerk limit the acceleration is a bang-bang profile: triangular velocity when the
/// velocity limit does not bind, trapezoidal otherwise. With a jerk limit every acceleration
/// step becomes a ramp of slope `jerk` (an S-curve); the peak acceleration and velocity are
/// lowered where the distance is too short to reach them.
///
/// A snap limit ([`PointToPoint::snap_limited`]) averages the jerk-limited plan over a moving
/// window of `w = (j_max - j_min)/snap = 2·jerk/snap` \[s\] (a moving-average FIR filter on the
/// plan, Biagiotti & Melchiorri, "FIR filters for online trajectory planning with time- and
/// frequency-domain specifications", Control Eng. Practice 20(12), 2012): position
/// `p_s(t) = (1/w) ∫_{t-w}^{t} p(τ) dτ`, and each derivative the window's difference of the
/// next lower one, `v_s(t) = (p(t) - p(t-w))/w`, `a_s(t) = (v(t) - v(t-w))/w`,
/// `j_s(t) = (a(t) - a(t-w))/w`, `s_s(t) = (j(t) - j(t-w))/w`, all exact (the plan is
/// piecewise polynomial). So `|s_s| ≤ (j_max - j_min)/w = snap`, velocity, acceleration and
/// jerk stay within their limits (a window mean), the distance is unchanged and the move lasts
/// `w` longer.
#[derive(Debug, Clone, PartialEq)]
pub struct PointToPoint {
    /// Signed move distance \[m\].
    pub distance: f64,
    /// Peak velocity actually reached \[m/s\] (≤ the velocity limit).
    pub peak_velocity: f64,
    /// Peak acceleration actually reached \[m/s²\] (≤ the acceleration limit).
    pub peak_accel: f64,
    pieces: Vec<Piece>,
    /// Width of the snap-limiting window \[s\] (0: none).
    window: f64,
}

impl PointToPoint {
    /// Plans the move. `accel` \[m/s²\] > 0; `vmax` \[m/s\] and `jerk` \[m/s³\] > 0 when given.
    pub fn new(distance: f64, accel: f64, vmax: Option<f64>, jerk: Option<f64>) -> Result<Self> {
        finite("distance", distance, "m")?;
        positive("accel", accel, "m/s^2")?;
        let vmax = vmax.map(|v| positive("vmax", v, "m/s")).transpose()?;
        let jerk = jerk.map(|j| positive("jerk", j, "m/s^3")).transpose()?;
        let d = distance.abs();
        let sign = if distance < 0.0 { -1.0 } else { 1.0 };
        if d == 0.0 {
            return Ok(Self {
                distance,
                peak_velocity: 0.0,
                peak_accel: 0.0,
                pieces: Vec::new(),
                window: 0.0,
            });
        }
        // Time to ramp to acceleration a (0 without a jerk limit), and the plateau velocity v.
        let ramp = |a: f64| jerk.map_or(0.0, |j| a / j);
        // Distance covered accelerating to v and back to 0 with peak acceleration a:
        // v * (v/a + a/j) for the S-curve (the a/j term vanishes without jerk limit).
        let mut a = accel;
        let mut v = vmax.unwrap_or(f64::INFINITY);
        if let Some(j) = jerk {
            // The acceleration plateau vanishes when v < a²/j.
            if v < a * a / j {
                a = (v * j).sqrt();
            }
        }
        if !v.is_finite() || v * (v / a + ramp(a)) > d {
            // Velocity limit not reached: solve v²/a + v·a/j = d, then re-check a for the jerk.
            a = accel;
            let t = ramp(a);
            // hypot: t² overflows for a jerk far below the acceleration (then v → 0 and the
            // triangular branch below takes over); with t = 0 it is sqrt(4d/a) exactly.
            v = 0.5 * a * (-t + libm::hypot(t, (4.0 * d / a).sqrt()));
            if let Some(j) = jerk {
                if v < a * a / j {
                    // Triangular acceleration: d = 2 v^(3/2) / sqrt(j).
                    v = libm::pow(0.5 * d * j.sqrt(), 2.0 / 3.0);
                    a = (v * j).sqrt();
                }
            }
        }
        let tj = ramp(a);
        let ta = v / a - tj; // acceleration plateau
        let cruise = d / v - (v / a + tj);
        let mut pieces = Vec::new();
        let mut push = |duration: f64, accel: f64, jerk: f64| {
            if duration > 0.0 {
                pieces.push(Piece {
                    duration,
                    accel: sign * accel,
                    jerk: sign * jerk,
                });
            }
        };
        let j = jerk.unwrap_or(0.0);
        push(tj, 0.0, j);
        push(ta.max(0.0), a, 0.0);
        push(tj, a, -j);
        push(cruise.max(0.0), 0.0, 0.0);
        push(tj, 0.0, -j);
        push(ta.max(0.0), -a, 0.0);
        push(tj, -a, j);
        let plan = Self {
            distance,
            peak_velocity: v,
            peak_accel: a,
            pieces,
            window: 0.0,
        };
        // Limits many orders of magnitude apart (e.g. a jerk of 1e-250 m/s³) give a plan whose
        // durations overflow or whose peaks underflow: refused, never returned non-finite.
        let duration = plan.duration();
        if !(duration.is_finite() && v.is_finite() && v > 0.0 && a.is_finite() && a > 0.0) {
            let (name, value, unit) = match jerk {
                Some(j) => ("jerk", j, "m/s^3"),
                None => ("accel", accel, "m/s^2"),
            };
            return Err(NiasaError::InvalidParameter {
                name,
                value,
                unit,
                reason: "too far from the other limits and the distance: the move's duration \
                         or peaks are not representable",
            });
        }
        Ok(plan)
    }

    /// The plan limited to snap `snap` \[m/s⁴\] > 0 by a moving-average window (see the type's
    /// documentation); it needs a jerk limit, and a snap limit is applied once.
    pub fn snap_limited(self, snap: f64) -> Result<Self> {
        positive("snap", snap, "m/s^4")?;
        let jerks = self.pieces.iter().map(|p| p.jerk);
        let (lo, hi) = jerks.fold((0.0f64, 0.0f64), |(lo, hi), j| (lo.min(j), hi.max(j)));
        let refuse = |reason: &'static str| NiasaError::InvalidParameter {
            name: "snap",
            value: snap,
            unit: "m/s^4",
            reason,
        };
        if self.window > 0.0 {
            return Err(refuse("the move is snap-limited already"));
        }
        if hi == lo && !self.pieces.is_empty() {
            return Err(refuse(
                "a snap limit needs a jerk limit (the acceleration would step)",
            ));
        }
        let window = (hi - lo) / snap;
        if !(window.is_finite() && (self.duration() + window).is_finite()) {
            return Err(refuse(
                "too far below the jerk limit: the move's duration is not representable",
            ));
        }
        Ok(Self { window, ..self })
    }

    /// Duration of the move \[s\].
    pub fn duration(&self) -> f64 {
        self.pieces.iter().map(|p| p.duration).sum::<f64>() + self.window
    }

    /// Width of the snap-limiting window \[s\] (0 without a snap limit).
    pub fn window(&self) -> f64 {
        self.window
    }

    /// Position \[m\], velocity \[m/s\] and acceleration \[m/s²\] at time `t` \[s\] (relative to the
    /// start, at position 0). Before the start and after the end the stage is at rest.
    pub fn sample(&self, t: f64) -> (f64, f64, f64) {
        let [p, v, a, _] = self.sample_jerk(t);
        (p, v, a)
    }

    /// `[position [m], velocity [m/s], acceleration [m/s²], jerk [m/s³]]` at time `t` \[s\].
    pub fn sample_jerk(&self, t: f64) -> [f64; 4] {
        self.sample_moving(t)
            .unwrap_or([self.distance, 0.0, 0.0, 0.0])
    }

    /// [`PointToPoint::sample_jerk`] at `t` \[s\] while the move runs; `None` once the stage
    /// rests at the target (`[distance, 0, 0, 0]`), which it then does at every later time.
    pub fn sample_moving(&self, t: f64) -> Option<[f64; 4]> {
        if self.window == 0.0 {
            let [_, p, v, a, j] = self.plan_moving(t).ok()?;
            return Some([p, v, a, j]);
        }
        if t >= self.duration() {
            return None;
        }
        let (now, before) = (self.plan(t), self.plan(t - self.window));
        let w = self.window;
        Some([
            (now[0] - before[0]) / w,
            (now[1] - before[1]) / w,
            (now[2] - before[2]) / w,
            (now[3] - before[3]) / w,
        ])
    }

    /// The unfiltered plan at `t` \[s\]: `[∫p dt [m·s], p [m], v [m/s], a [m/s²], j [m/s³]]`.
    fn plan(&self, t: f64) -> [f64; 5] {
        self.plan_moving(t).unwrap_or_else(|(i, t0)| {
            // Hold the target exactly (no accumulated rounding in the held position).
            [i + self.distance * (t - t0), self.distance, 0.0, 0.0, 0.0]
        })
    }

    /// [`PointToPoint::plan`] at `t` \[s\] within the pieces; past the last one (and so at every
    /// later time: `t - t0` only grows with `t`), `Err((∫p dt [m·s], t0 [s]))` at its end.
    fn plan_moving(&self, t: f64) -> std::result::Result<[f64; 5], (f64, f64)> {
        let (mut i, mut p, mut v) = (0.0, 0.0, 0.0);
        let mut t0 = 0.0;
        if t <= 0.0 {
            return Ok([0.0; 5]);
        }
        for piece in &self.pieces {
            let dt = (t - t0).min(piece.duration);
            let (a0, j) = (piece.accel, piece.jerk);
            if t - t0 <= piece.duration {
                let area = i
                    + p * dt
                    + v * dt * dt / 2.0
                    + a0 * dt * dt * dt / 6.0
                    + j * dt * dt * dt * dt / 24.0;
                return Ok([
                    area,
                    p + v * dt + a0 * dt * dt / 2.0 + j * dt * dt * dt / 6.0,
                    v + a0 * dt + j * dt * dt / 2.0,
                    a0 + j * dt,
                    j,
                ]);
            }
            i +=
                p * dt + v * dt * dt / 2.0 + a0 * dt * dt * dt / 6.0 + j * dt * dt * dt * dt / 24.0;
            p += v * dt + a0 * dt * dt / 2.0 + j * dt * dt * dt / 6.0;
            v += a0 * dt + j * dt * dt / 2.0;
            t0 += piece.duration;
        }
        Err((i, t0))
    }
}

/// The identification profile of Fig. 7: `x(t) = A·exp(-λt)·sin(2πft)` for `t` in
/// `[0, duration]`, then hold at the final value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DecayingSine {
    /// Start amplitude A \[m\].
    pub amplitude: f64,
    /// Base frequency f \[Hz\].
    pub frequency: f64,
    /// Decay rate λ \[1/s\].
    pub decay: f64,
    /// Length of the profile \[s\].
    pub duration: f64,
}

impl DecayingSine {
    /// Validates the parameters.
    pub fn new(amplitude: f64, frequency: f64, decay: f64, duration: f64) -> Result<Self> {
        Ok(Self {
            amplitude: finite("amplitude", amplitude, "m")?,
            frequency: positive("frequency", frequency, "Hz")?,
            decay: non_negative("decay", decay, "1/s")?,
            duration: positive("duration", duration, "s")?,
        })
    }

    /// Position \[m\], velocity \[m/s\] and acceleration \[m/s²\] at time `t` \[s\].
    pub fn sample(&self, t: f64) -> (f64, f64, f64) {
        let t = t.clamp(0.0, self.duration);
        let w = 2.0 * std::f64::consts::PI * self.frequency;
        let (s, c) = (w * t).sin_cos();
        let g = self.amplitude * exp(-self.decay * t);
        let l = self.decay;
        let x = g * s;
        if t >= self.duration {
            return (x, 0.0, 0.0);
        }
        (
            x,
            g * (w * c - l * s),
            g * ((l * l - w * w) * s - 2.0 * l * w * c),
        )
    }
}

/// A reference sampled at the control rate: position \[m\], velocity \[m/s\], acceleration \[m/s²\].
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Reference {
    /// Position \[m\].
    pub position: Vec<f64>,
    /// Velocity \[m/s\] (for velocity feedforward).
    pub velocity: Vec<f64>,
    /// Acceleration \[m/s²\] (for acceleration feedforward).
    pub acceleration: Vec<f64>,
    /// Jerk \[m/s³\] (for snap feedforward, [`crate::Pid::ksff`]), the length of `position`;
    /// empty: the reference carries no jerk (a non-zero `ksff` is then refused).
    pub jerk: Vec<f64>,
    /// Time at which the commanded motion ends \[s\].
    pub move_end: f64,
    /// Test force added to the controller output at each sample \[N\] (before the computational
    /// delay and the amplifier), e.g. the sinusoid of a loop-transmission measurement; empty for
    /// none. The trace's `control` channel records the controller's own output, without it.
    pub injection: Vec<f64>,
    /// `[position [m], velocity [m/s], jerk [m/s³]]` of the samples that follow the last one on
    /// the reference timeline (e.g. the first samples of the next step of a chain, or of a
    /// profile beyond the record), read by the interval feedforward
    /// ([`crate::FeedforwardTiming::Interval`]), which looks `delay_samples + 1` samples ahead
    /// (the jerk only by the snap feedforward). Beyond them the reference repeats its last
    /// sample (a hold). Empty: a hold right after the last sample.
    pub lookahead: Vec<[f64; 3]>,
}

impl Reference {
    /// Room for `n` samples of position, velocity and acceleration, checked against
    /// [`crate::error::MAX_SAMPLES`] and allocated fallibly.
    fn with_capacity(n: usize, move_end: f64) -> Result<Self> {
        let n = sample_count("duration", n as f64, "samples", n as f64, 3)?;
        Ok(Reference {
            position: buffer("duration", n)?,
            velocity: buffer("duration", n)?,
            acceleration: buffer("duration", n)?,
            move_end,
            ..Reference::default()
        })
    }

    /// Samples `f(t)` at `t = k/sample_rate`, k = 0..n, offset by `start` \[m\] (no jerk).
    pub fn sample(
        f: impl Fn(f64) -> (f64, f64, f64),
        start: f64,
        n: usize,
        sample_rate: f64,
        move_end: f64,
    ) -> Result<Self> {
        let g = |t| {
            let (p, v, a) = f(t);
            Some([p, v, a, 0.0])
        };
        Reference::sampled(g, false, start, n, sample_rate, move_end)
    }

    /// [`Reference::sample`] of `f(t) = [position, velocity, acceleration, jerk]`, with the
    /// jerk channel (e.g. [`PointToPoint::sample_jerk`]).
    pub fn sample_jerk(
        f: impl Fn(f64) -> [f64; 4],
        start: f64,
        n: usize,
        sample_rate: f64,
        move_end: f64,
    ) -> Result<Self> {
        Reference::sampled(|t| Some(f(t)), true, start, n, sample_rate, move_end)
    }

    /// [`Reference::sample_jerk`] of `move_`'s [`PointToPoint::sample_jerk`], the move ending
    /// at its duration: the same samples, those at rest at the target filled without
    /// evaluating the plan ([`PointToPoint::sample_moving`]).
    pub fn point_to_point(
        move_: &PointToPoint,
        start: f64,
        n: usize,
        sample_rate: f64,
    ) -> Result<Self> {
        let f = |t| move_.sample_moving(t);
        let mut r = Reference::sampled(f, true, start, n, sample_rate, move_.duration())?;
        r.position.resize(n, start + move_.distance);
        for channel in [&mut r.velocity, &mut r.acceleration, &mut r.jerk] {
            channel.resize(n, 0.0);
        }
        Ok(r)
    }

    /// The samples of `f`, with the jerk channel if `jerk`, up to the first time `f` gives
    /// `None` (or `n`).
    fn sampled(
        f: impl Fn(f64) -> Option<[f64; 4]>,
        jerk: bool,
        start: f64,
        n: usize,
        sample_rate: f64,
        move_end: f64,
    ) -> Result<Self> {
        let mut r = Reference::with_capacity(n, move_end)?;
        if jerk {
            r.jerk = buffer("duration", n)?;
        }
        for k in 0..n {
            let Some([p, v, a, j]) = f(k as f64 / sample_rate) else {
                break;
            };
            r.position.push(start + p);
            r.velocity.push(v);
            r.acceleration.push(a);
            if jerk {
                r.jerk.push(j);
            }
        }
        Ok(r)
    }

    /// An arbitrary position array sampled at `sample_rate` \[Hz\], held at its last value up to
    /// `n` samples. Velocity and acceleration (for feedforward) are central differences; the move
    /// ends at the last sample where the position changes.
    pub fn from_positions(positions: &[f64], n: usize, sample_rate: f64) -> Result<Self> {
        if positions.is_empty() {
            return Err(NiasaError::Inconsistent {
                name: "reference",
                reason: "the reference array is empty".into(),
            });
        }
        if let Some(k) = positions.iter().position(|p| !p.is_finite()) {
            return Err(NiasaError::Inconsistent {
                name: "reference",
                reason: format!("reference[{k}] = {} m is not finite", positions[k]),
            });
        }
        let last = *positions.last().unwrap_or(&0.0);
        let at = |k: isize| -> f64 {
            if k < 0 {
                positions[0]
            } else {
                *positions.get(k as usize).unwrap_or(&last)
            }
        };
        let h = 1.0 / sample_rate;
        let mut r = Reference::with_capacity(n, 0.0)?;
        let mut last_change = 0usize;
        for k in 0..n as isize {
            let (p0, p1, p2) = (at(k - 1), at(k), at(k + 1));
            if p1 != p0 {
                last_change = k as usize;
            }
            r.position.push(p1);
            r.velocity.push((p2 - p0) / (2.0 * h));
            r.acceleration.push((p2 - 2.0 * p1 + p0) / (h * h));
        }
        r.move_end = last_change as f64 * h;
        Ok(r)
    }

    /// Position \[m\] and velocity \[m/s\] at sample `i` of the reference timeline: the reference's
    /// own samples, then its [`Reference::lookahead`], then a hold of the last sample.
    #[inline]
    pub fn at(&self, i: usize) -> (f64, f64) {
        let n = self.position.len();
        if i < n {
            return (self.position[i], self.velocity[i]);
        }
        let held = self
            .lookahead
            .get(i - n)
            .or(self.lookahead.last())
            .map(|s| (s[0], s[1]));
        held.unwrap_or_else(|| match (self.position.last(), self.velocity.last()) {
            (Some(&p), Some(&v)) => (p, v),
            _ => (0.0, 0.0),
        })
    }

    /// Jerk \[m/s³\] at sample `i` of the reference timeline, as [`Reference::at`] (0 for a
    /// reference without a jerk channel).
    #[inline]
    pub fn jerk_at(&self, i: usize) -> f64 {
        let n = self.position.len();
        match self.jerk.get(i) {
            Some(&j) => j,
            None if i < n => 0.0,
            None => self
                .lookahead
                .get(i - n)
                .or(self.lookahead.last())
                .map_or_else(|| self.jerk.last().copied().unwrap_or(0.0), |s| s[2]),
        }
    }

    /// The mean snap \[m/s⁴\] of the reference over the hold interval `[iT, (i+1)T)`:
    /// `(j[i+1] - j[i])/T`.
    #[inline]
    pub fn interval_snap(&self, i: usize, period: f64) -> f64 {
        (self.jerk_at(i + 1) - self.jerk_at(i)) / period
    }

    /// The mean velocity \[m/s\] and mean acceleration \[m/s²\] of the reference over the hold
    /// interval `[iT, (i+1)T)` of period `period` \[s\]: `(r[i+1] - r[i])/T` and
    /// `(v[i+1] - v[i])/T`.
    #[inline]
    pub fn interval_mean(&self, i: usize, period: f64) -> (f64, f64) {
        let ((r0, v0), (r1, v1)) = (self.at(i), self.at(i + 1));
        ((r1 - r0) / period, (v1 - v0) / period)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn triangular_move_matches_the_paper_numbers() {
        // 5 mm at 1 m/s²: 141 ms, peak 70.7 mm/s (paper: "143 ms", "about 70 mm/s").
        let m = PointToPoint::new(5e-3, 1.0, None, None).unwrap();
        assert!((m.duration() - 2.0 * (5e-3f64).sqrt()).abs() < 1e-12);
        assert!((m.peak_velocity - (5e-3f64).sqrt()).abs() < 1e-12);
        let (p, v, a) = m.sample(m.duration() + 1.0);
        assert_eq!((p, v, a), (5e-3, 0.0, 0.0));
        let (p, v, _) = m.sample(m.duration() * 0.5);
        assert!((p - 2.5e-3).abs() < 1e-12 && (v - m.peak_velocity).abs() < 1e-12);
    }

    #[test]
    fn limited_moves_reach_the_target_at_rest() {
        for &(d, a, vm, j) in &[
            (5e-3, 10.0, Some(0.1), None),
            (5e-3, 10.0, None, Some(1000.0)),
            (-5e-3, 10.0, Some(0.1), Some(1000.0)),
            (50e-9, 1e-3, None, Some(1.0)),
            (5e-3, 10.0, Some(0.05), Some(1e6)),
        ] {
            let m = PointToPoint::new(d, a, vm, j).unwrap();
            let te = m.duration();
            // Integrate the sampled velocity and check the end state.
            let n = 200_000;
            let h = te / n as f64;
            let mut x = 0.0;
            let mut vpeak: f64 = 0.0;
            let mut apeak: f64 = 0.0;
            for k in 0..n {
                let (_, v, acc) = m.sample((k as f64 + 0.5) * h);
                x += v * h;
                vpeak = vpeak.max(v.abs());
                apeak = apeak.max(acc.abs());
            }
            let (p_end, v_end, _) = m.sample(te * (1.0 - 1e-12));
            assert!((x - d).abs() < 1e-6 * d.abs(), "{d} {a} {vm:?} {j:?}: {x}");
            assert!((p_end - d).abs() < 1e-9 * d.abs().max(1e-9));
            assert!(v_end.abs() < 1e-6 * m.peak_velocity.max(1e-12));
            assert!(vpeak <= vm.unwrap_or(f64::INFINITY) * (1.0 + 1e-9));
            assert!(apeak <= a * (1.0 + 1e-9));
        }
    }

    #[test]
    fn snap_limited_moves_are_window_means_within_every_limit() {
        // Fails if the window is not 2 jerk/snap, a limit is exceeded, the distance changes, the
        // derivatives are not those of the position, or the position is not the window mean of
        // the jerk-limited plan (checked by independent quadrature).
        for &(d, a, vm, j, s) in &[
            (5e-3, 10.0, None, 1000.0, 1e6),
            (-5e-3, 10.0, Some(0.1), 2000.0, 5e5),
            (50e-9, 1e-3, None, 1.0, 30.0),
        ] {
            let base = PointToPoint::new(d, a, vm, Some(j)).unwrap();
            let m = base.clone().snap_limited(s).unwrap();
            let w = 2.0 * j / s;
            assert!((m.window() - w).abs() < 1e-12 * w, "{} {w}", m.window());
            assert!((m.duration() - base.duration() - w).abs() < 1e-12);
            let te = m.duration();
            let n = 20_000;
            let h = te / n as f64;
            let mut prev = m.sample_jerk(0.0);
            for k in 1..=n {
                let t = k as f64 * h;
                let now = m.sample_jerk(t);
                for (i, lim) in [vm.unwrap_or(f64::INFINITY), a, j].iter().enumerate() {
                    assert!(now[i + 1].abs() <= lim * (1.0 + 1e-9), "{d}: {i} at {t}");
                }
                // Snap: the jerk's slope never exceeds the limit.
                assert!(
                    (now[3] - prev[3]).abs() <= s * h * (1.0 + 1e-6),
                    "{d}: snap at {t}"
                );
                // Each derivative is the slope of the one below (trapezoid over the step).
                for i in 0..3 {
                    let slope = (now[i] - prev[i]) / h;
                    let mean = 0.5 * (now[i + 1] + prev[i + 1]);
                    let scale = [d.abs() / te, a, j][i];
                    assert!((slope - mean).abs() < 1e-3 * scale, "{d}: {i} at {t}");
                }
                prev = now;
            }
            assert_eq!(m.sample(te), (d, 0.0, 0.0));
            // The window mean of the unfiltered plan, by Simpson quadrature.
            for &t in &[0.3 * te, 0.5 * te, 0.9 * te] {
                let q = 2000;
                let dq = w / q as f64;
                let mut sum = 0.0;
                for i in 0..=q {
                    let c = if i == 0 || i == q {
                        1.0
                    } else if i % 2 == 1 {
                        4.0
                    } else {
                        2.0
                    };
                    sum += c * base.sample(t - w + i as f64 * dq).0;
                }
                let mean = sum * dq / 3.0 / w;
                assert!((m.sample(t).0 - mean).abs() < 1e-12 * d.abs(), "{d} at {t}");
            }
        }
    }

    #[test]
    fn snap_limit_refuses_what_it_cannot_shape() {
        // Fails if a snap limit on a move without jerk limit, a second snap limit or a bad snap
        // is accepted, or the error does not name `snap` with its unit.
        let plain = PointToPoint::new(5e-3, 10.0, None, None).unwrap();
        let jerk = PointToPoint::new(5e-3, 10.0, None, Some(1e3)).unwrap();
        for err in [
            plain.snap_limited(1e6).unwrap_err(),
            jerk.clone()
                .snap_limited(1e6)
                .unwrap()
                .snap_limited(1e6)
                .unwrap_err(),
            jerk.clone().snap_limited(0.0).unwrap_err(),
            jerk.clone().snap_limited(f64::NAN).unwrap_err(),
            jerk.snap_limited(1e-320).unwrap_err(),
        ] {
            let text = err.to_string();
            assert!(text.contains("snap") && text.contains("m/s^4"), "{text}");
        }
    }

    #[test]
    fn point_to_point_reference_is_the_sampled_plan_bit_for_bit() {
        // Fails if the samples at rest are filled with anything but what sampling the plan
        // gives (a rounding of the held position, a sign of zero), or the fill starts early.
        let moves = [
            PointToPoint::new(5e-3, 10.0, None, None).unwrap(),
            PointToPoint::new(-0.005000000000000001, 1.0, Some(0.05), Some(100.0)).unwrap(),
            PointToPoint::new(5e-3, 10.0, None, Some(1e3))
                .unwrap()
                .snap_limited(1e6)
                .unwrap(),
        ];
        for m in &moves {
            for (start, n) in [(0.0, 4000), (1.25e-3, 4000), (-0.0, 7)] {
                let fast = Reference::point_to_point(m, start, n, 8e3).unwrap();
                let f = |t| m.sample_jerk(t);
                let slow = Reference::sample_jerk(f, start, n, 8e3, m.duration()).unwrap();
                let bits = |r: &Reference| {
                    [&r.position, &r.velocity, &r.acceleration, &r.jerk]
                        .map(|c| c.iter().map(|x| x.to_bits()).collect::<Vec<_>>())
                };
                assert_eq!(bits(&fast), bits(&slow), "{m:?} from {start}, {n} samples");
                assert_eq!(fast.move_end, slow.move_end);
            }
        }
    }

    #[test]
    fn decaying_sine_derivatives_are_consistent() {
        let s = DecayingSine::new(1e-6, 8.0, 3.0, 1.0).unwrap();
        let h = 1e-6;
        for &t in &[0.1, 0.37, 0.8] {
            let (x0, v0, a0) = s.sample(t);
            let (x1, v1, _) = s.sample(t + h);
            let (xm, vm, _) = s.sample(t - h);
            assert!(((x1 - xm) / (2.0 * h) - v0).abs() < 1e-9 * 1e-6 * 100.0);
            assert!(((v1 - vm) / (2.0 * h) - a0).abs() < 1e-6 * a0.abs().max(1e-6));
            assert!(x0.abs() <= 1e-6);
        }
    }

    #[test]
    fn array_reference_holds_and_differentiates() {
        let r = Reference::from_positions(&[0.0, 1.0, 2.0, 3.0], 6, 1.0).unwrap();
        assert_eq!(r.position, vec![0.0, 1.0, 2.0, 3.0, 3.0, 3.0]);
        assert_eq!(r.velocity[1], 1.0);
        assert_eq!(r.move_end, 3.0);
        assert!(Reference::from_positions(&[], 3, 1.0).is_err());
        assert!(Reference::from_positions(&[f64::NAN], 3, 1.0).is_err());
        // A finite but huge count is an error before anything is allocated, not an abort.
        let huge = Reference::from_positions(&[0.0], 8_000_000_000_000, 8e3).unwrap_err();
        assert!(matches!(huge, NiasaError::TooLarge { .. }), "{huge}");
    }
}

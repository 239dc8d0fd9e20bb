//! The interval feedforward on a case whose answer is known exactly.
//!
//! Friction-free, noise-free stage with an ideal current loop, no viscous term and no bias;
//! kp = ki = kd = 0 and kaff = mass: pure feedforward. The command acting over
//! `[iT, (i+1)T)` is `m (v_ref((i+1)T) - v_ref(iT)) / T`, the mass times the reference's mean
//! acceleration over the interval, so the stage's velocity equals the reference's at every
//! sample. Within an interval the reference acceleration is constant except where a switch of
//! the bang-bang profile falls inside it.
//!
//! The bound (derived here): let a switch from `a1` to `a2` fall at `θT` inside an interval,
//! `Δ = a1 - a2`. The applied acceleration is the mean `θ a1 + (1-θ) a2`, so the error
//! `e = r - x` obeys `e'' = a_ref - a_mean`, which is `(1-θ)Δ` before the switch and `-θΔ`
//! after, with `e'` = 0 at both ends of the interval. `e'` keeps one sign over the interval and
//! `e` grows monotonically by `∫_0^T (T-s)(a_ref - a_mean) ds = θ(1-θ) Δ T²/2 ≤ |Δ|T²/8`; the
//! following intervals have matching acceleration, so the offset then stays. Switches on sample
//! instants (θ = 0) leave no error. So `|e| ≤ Σ |Δa| T²/8` over the switches inside an interval,
//! and the end offset is exactly `Σ θ(1-θ) Δ T²/2`.

use niasa_core::{
    simulate, Controller, FeedforwardTiming, Pid, PointToPoint, Reference, Stage, Start,
};

fn stage(delay: usize, substeps: usize) -> Stage {
    let mut s = Stage {
        friction: None,
        viscous: 0.0,
        sensor_noise: 0.0,
        force_noise: 0.0,
        bias_force: 0.0,
        delay_samples: delay,
        substeps,
        ..Stage::als130h()
    };
    s.current_bandwidth = None;
    s
}

fn feedforward_only(mass: f64, timing: FeedforwardTiming) -> Controller {
    Controller::pid(Pid {
        kp: 0.0,
        ki: 0.0,
        kd: 0.0,
        derivative_cutoff: None,
        kvff: 0.0,
        kaff: mass,
        ksff: 0.0,
        feedforward_timing: timing,
    })
}

/// `(r - x)` at every sample of a `distance` move at 10 m/s² \[m\].
fn errors(distance: f64, st: &Stage, timing: FeedforwardTiming) -> Vec<f64> {
    let m = PointToPoint::new(distance, 10.0, None, None).unwrap();
    let n = ((m.duration() + 0.01) * st.sample_rate).round() as usize;
    let r = Reference::sample(|t| m.sample(t), 0.0, n, st.sample_rate, m.duration()).unwrap();
    let c = feedforward_only(st.mass, timing);
    let tr = simulate(st, &c, &r, 0, &Start::default()).unwrap();
    tr.reference
        .iter()
        .zip(&tr.position)
        .map(|(r, x)| r - x)
        .collect()
}

/// The switches of a triangular move of `distance` at 10 m/s²: (time \[s\], a before, a after).
fn switches(distance: f64) -> Vec<(f64, f64, f64)> {
    let m = PointToPoint::new(distance, 10.0, None, None).unwrap();
    let te = m.duration();
    vec![(0.0, 0.0, 10.0), (te / 2.0, 10.0, -10.0), (te, -10.0, 0.0)]
}

#[test]
fn pure_feedforward_follows_a_move_whose_switches_fall_on_samples() {
    // 4 mm at 10 m/s²: 40 ms, switches at 0, 20 and 40 ms = samples 0, 160, 320.
    for delay in [0, 1, 2] {
        for substeps in [4, 16] {
            let st = stage(delay, substeps);
            let e = errors(4e-3, &st, FeedforwardTiming::Interval);
            let worst = e.iter().fold(0.0f64, |a, b| a.max(b.abs()));
            assert!(
                worst <= 1e-12,
                "delay {delay}, substeps {substeps}: {worst:e} m"
            );
        }
    }
}

#[test]
fn pure_feedforward_stays_within_the_hold_bound_when_switches_fall_inside_intervals() {
    let period = 1.0 / 8000.0;
    let (mut bound, mut offset) = (0.0, 0.0);
    for (ts, a1, a2) in switches(5e-3) {
        let theta = (ts / period).fract();
        if theta > 1e-9 {
            bound += (a1 - a2).abs() * period * period / 8.0;
            offset += theta * (1.0 - theta) * (a1 - a2) * period * period / 2.0;
        }
    }
    assert!(
        bound > 1e-9,
        "the 5 mm move's switches fall inside intervals"
    );
    for delay in [0, 1, 2] {
        for substeps in [4, 16] {
            let st = stage(delay, substeps);
            let e = errors(5e-3, &st, FeedforwardTiming::Interval);
            let worst = e.iter().fold(0.0f64, |a, b| a.max(b.abs()));
            assert!(
                worst <= bound + 1e-12,
                "delay {delay}, substeps {substeps}: {worst:e} > {bound:e} m"
            );
            let end = *e.last().unwrap();
            assert!(
                (end - offset).abs() <= 1e-12,
                "delay {delay}, substeps {substeps}: end offset {end:e}, predicted {offset:e}"
            );
        }
    }
}

#[test]
fn sampled_feedforward_is_still_available_and_acts_late() {
    // The old form, kaff a_ref(kT) through the delay, misses the same 4 mm move by far more.
    for delay in [0, 1, 2] {
        let st = stage(delay, 4);
        let e = errors(4e-3, &st, FeedforwardTiming::Sampled);
        let worst = e.iter().fold(0.0f64, |a, b| a.max(b.abs()));
        // At least the first sample's missing acceleration, a T²/2 (~78 nm), is never recovered.
        assert!(worst > 50e-9, "delay {delay}: {worst:e} m");
    }
}

/// Max `|r - x|` \[m\] of pure feedforward (`kaff` = mass, snap gain `ksff`) on a snap-limited
/// 5 mm move at 10 m/s², 1000 m/s³, 4e5 m/s⁴.
fn snap_limited_worst(st: &Stage, ksff: f64) -> f64 {
    let m = PointToPoint::new(5e-3, 10.0, None, Some(1e3))
        .and_then(|m| m.snap_limited(4e5))
        .unwrap();
    let n = ((m.duration() + 0.01) * st.sample_rate).round() as usize;
    let f = |t| m.sample_jerk(t);
    let r = Reference::sample_jerk(f, 0.0, n, st.sample_rate, m.duration()).unwrap();
    let c = Controller::pid(Pid {
        ksff,
        ..*feedforward_only(st.mass, FeedforwardTiming::Interval).base()
    });
    let tr = simulate(st, &c, &r, 0, &Start::default()).unwrap();
    let e = tr.reference.iter().zip(&tr.position).map(|(r, x)| r - x);
    e.fold(0.0f64, |a, b| a.max(b.abs()))
}

#[test]
fn snap_feedforward_removes_the_interval_feedforwards_t2_a_over_12_lead() {
    // Fails if the snap term is missing (13.02 nm, the trapezoid rule's T² a/12 lead), has the
    // wrong sign (twice that) or reads the wrong sample (one interval late leaves 0.16 nm,
    // one early a drift: tests/test_feedforward.py), at any delay.
    for delay in [0, 1, 2] {
        let st = stage(delay, 4);
        let t = st.period();
        let lead = t * t * 10.0 / 12.0;
        let without = snap_limited_worst(&st, 0.0);
        assert!((without - lead).abs() < 1e-8 * lead, "{delay}: {without}");
        let with = snap_limited_worst(&st, -st.mass * t * t / 12.0);
        assert!(with < 2e-12, "{delay}: {with}");
        let wrong = snap_limited_worst(&st, st.mass * t * t / 12.0);
        assert!((wrong - 2.0 * lead).abs() < 1e-3 * lead, "{delay}: {wrong}");
    }
}

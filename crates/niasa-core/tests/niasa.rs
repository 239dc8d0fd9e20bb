//! PID + NIASA (paper eq. 4) sample by sample: the model channel is the Dahl law driven by the
//! measured increments, and the integral grows by `T (kI + σ̂'/τ_d) e` with the model's slope
//! `σ̂' = σ̂ (1 − s F̂/f̂c)` — both written out here, on the noisy default stage (so that the
//! measurement reverses often). Fails if the model is driven by anything but the measured
//! increments, if its force is not recorded, or if the slope enters as anything but σ̂'/τ_d
//! (cargo-mutants: `period * tau_d` for `period / tau_d` passed every other core test).

use niasa_core::{simulate, Controller, Pid, PointToPoint, Reference, Stage, Start};

#[test]
fn niasa_integrates_at_ki_plus_model_slope_over_tau_d() {
    let stage = Stage::als130h();
    let pid = Pid {
        kp: 4.18e5,
        ki: 4.18e7,
        kd: 894.0,
        derivative_cutoff: Some(500.0),
        kvff: 0.0,
        kaff: 0.0,
        ksff: 0.0,
        feedforward_timing: Default::default(),
    };
    let (tau_d, sigma_hat, fc_hat) = (0.01, 4e6, 0.6);
    let c = Controller::niasa(pid, tau_d, sigma_hat, fc_hat, 1.0).unwrap();
    let m = PointToPoint::new(1e-3, 1.0, None, None).unwrap();
    let n = (0.3 * stage.sample_rate) as usize;
    let r = Reference::sample(|t| m.sample(t), 0.0, n, stage.sample_rate, m.duration()).unwrap();
    let tr = simulate(&stage, &c, &r, 7, &Start::default()).unwrap();
    let t = stage.period();
    let limit = stage.amplifier.force_limit();
    let (mut f, mut s) = (0.0f64, 1.0f64);
    let (mut checked, mut reversals) = (0, 0);
    for k in 0..tr.len() {
        // Before the first sample the model starts from the start position (noise-free).
        let prev = if k == 0 {
            tr.position[0]
        } else {
            tr.measured[k - 1]
        };
        let dx = tr.measured[k] - prev;
        if dx != 0.0 {
            if dx.signum() != s {
                reversals += 1;
            }
            s = dx.signum();
            f = s * fc_hat - (s * fc_hat - f) * (-sigma_hat * dx.abs() / fc_hat).exp();
        }
        assert!(
            (tr.friction_model[k] - f).abs() <= 1e-9 * fc_hat,
            "sample {k}: model {} vs {f}",
            tr.friction_model[k]
        );
        if k == 0 || tr.integrator[k].abs() >= limit {
            continue;
        }
        let slope = sigma_hat * (1.0 - s * f / fc_hat);
        let want = t * (pid.ki + slope / tau_d) * tr.error[k];
        let step = tr.integrator[k] - tr.integrator[k - 1];
        assert!(
            (step - want).abs() <= 1e-9 * want.abs() + 1e-12 * (1.0 + tr.integrator[k].abs()),
            "sample {k}: integral step {step} vs {want}"
        );
        checked += 1;
    }
    assert!(
        checked > 2000 && reversals > 100,
        "{checked} steps, {reversals} reversals"
    );
}

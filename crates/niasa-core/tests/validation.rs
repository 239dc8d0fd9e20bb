//! Every control law refuses each invalid parameter, by name: its own and its base PID's.
//! Fails if a law's `validate` lets a parameter through (e.g. `validate` replaced by `Ok(())`,
//! a mutant that every other core test passed for friction feedforward).

use niasa_core::control::{
    DisturbanceObserver, Dither, Drive, FrictionFeedforward, ResetPid, VariableGainIntegral,
};
use niasa_core::{Controller, Dahl, Friction, Niasa, NiasaError, Pid};

fn pid() -> Pid {
    Pid {
        kp: 4.18e5,
        ki: 4.18e7,
        kd: 894.0,
        derivative_cutoff: Some(500.0),
        kvff: 0.0,
        kaff: 0.0,
        ksff: 0.0,
        feedforward_timing: Default::default(),
    }
}

fn refused(c: Controller, name: &str) {
    match c.validate() {
        Err(NiasaError::InvalidParameter { name: got, .. }) => {
            assert_eq!(got, name, "{c:?}")
        }
        other => panic!("{c:?}: {other:?}, expected {name} refused"),
    }
}

fn laws(base: Pid) -> Vec<Controller> {
    let dahl = Dahl::new(8.66e6, 0.64, 1.0).unwrap();
    vec![
        Controller::Pid(base),
        Controller::Niasa(Niasa {
            pid: base,
            tau_d: 0.01,
            sigma_hat: 4e6,
            fc_hat: 0.6,
            shape: 1.0,
        }),
        Controller::FrictionFeedforward(FrictionFeedforward {
            pid: base,
            model: Friction::Dahl(dahl),
            drive: Drive::Measured,
        }),
        Controller::DisturbanceObserver(DisturbanceObserver::strict(base, 1.8, 20.0)),
        Controller::ResetPid(ResetPid::every(base, 7e-8)),
        Controller::VariableGainIntegral(VariableGainIntegral {
            pid: base,
            band: 7e-8,
            gain: 10.0,
        }),
        Controller::Dither(Dither {
            pid: base,
            amplitude: 0.064,
            frequency_hz: 1000.0,
            off_band: 1e-8,
            off_hold: 0.01,
            fade: 0.0,
        }),
    ]
}

#[test]
fn valid_laws_pass() {
    for c in laws(pid()) {
        c.validate().unwrap();
    }
}

#[test]
fn an_invalid_base_pid_is_refused_by_every_law() {
    let bad: [(&str, Pid); 6] = [
        ("kp", Pid { kp: -1.0, ..pid() }),
        (
            "ki",
            Pid {
                ki: f64::NAN,
                ..pid()
            },
        ),
        ("kd", Pid { kd: -1.0, ..pid() }),
        (
            "derivative_cutoff",
            Pid {
                derivative_cutoff: Some(0.0),
                ..pid()
            },
        ),
        (
            "kvff",
            Pid {
                kvff: f64::INFINITY,
                ..pid()
            },
        ),
        (
            "kaff",
            Pid {
                kaff: f64::NAN,
                ..pid()
            },
        ),
    ];
    for (name, base) in bad {
        for c in laws(base) {
            refused(c, name);
        }
    }
}

#[test]
fn each_laws_own_parameters_are_refused_by_name() {
    let base = pid();
    let dahl = Dahl::new(8.66e6, 0.64, 1.0).unwrap();
    let ff = |model| {
        Controller::FrictionFeedforward(FrictionFeedforward {
            pid: base,
            model,
            drive: Drive::Reference,
        })
    };
    refused(
        ff(Friction::Dahl(Dahl {
            sigma: -1.0,
            ..dahl
        })),
        "sigma",
    );
    refused(ff(Friction::Dahl(Dahl { fc: 0.0, ..dahl })), "fc");
    let niasa = |tau_d, sigma_hat, fc_hat| {
        Controller::Niasa(Niasa {
            pid: base,
            tau_d,
            sigma_hat,
            fc_hat,
            shape: 1.0,
        })
    };
    refused(niasa(0.0, 4e6, 0.6), "tau_d");
    refused(niasa(0.01, -4e6, 0.6), "sigma_hat");
    refused(niasa(0.01, 4e6, f64::NAN), "fc_hat");
    let dob = |mass, bandwidth_hz| {
        Controller::DisturbanceObserver(DisturbanceObserver::strict(base, mass, bandwidth_hz))
    };
    refused(dob(0.0, 20.0), "mass");
    refused(dob(1.8, -20.0), "bandwidth_hz");
    refused(Controller::ResetPid(ResetPid::every(base, -1e-9)), "band");
    let vg = |band, gain| {
        Controller::VariableGainIntegral(VariableGainIntegral {
            pid: base,
            band,
            gain,
        })
    };
    refused(vg(f64::NAN, 10.0), "band");
    refused(vg(7e-8, -1.0), "gain");
    let dither = |amplitude, frequency_hz, off_band, off_hold| {
        Controller::Dither(Dither {
            pid: base,
            amplitude,
            frequency_hz,
            off_band,
            off_hold,
            fade: 0.0,
        })
    };
    refused(dither(f64::NAN, 1000.0, 1e-8, 0.01), "amplitude");
    refused(dither(0.064, 0.0, 1e-8, 0.01), "frequency_hz");
    refused(dither(0.064, 1000.0, -1e-8, 0.01), "off_band");
    refused(dither(0.064, 1000.0, 1e-8, -0.01), "off_hold");
}

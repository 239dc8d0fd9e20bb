//! Every instruction-set path of the lock-step lanes gives the bits of a chain run alone,
//! whatever the chains beside it.

use std::sync::Mutex;

use niasa_core::control::{Drive, FrictionFeedforward, Precision};
use niasa_core::metrics::MetricSettings;
use niasa_core::simd::{selected, set_simd, Simd};
use niasa_core::{run_chain, run_chains, Chain, ChainSettings, ChainStep, Controller, Dahl};
use niasa_core::{Friction, LuGre, MaxwellSlip, Stage};

mod common;

/// Held by a test while it forces paths (the choice is the process's; tests run in threads).
static PATHS: Mutex<()> = Mutex::new(());

/// The paths this CPU runs, the portable one among them.
fn paths() -> Vec<Simd> {
    let paths: Vec<Simd> = Simd::ALL.into_iter().filter(|p| p.available()).collect();
    assert!(paths.contains(&Simd::Portable));
    paths
}

/// Fails unless each of `lanes` run together in one call, on every path, gives in every bit
/// what it gives alone (the forced path read back).
fn assert_lanes_alone(stage: &Stage, lanes: &[(Controller, &Chain, u64)]) {
    assert_lanes_alone_in(stage, lanes, Precision::F64);
}

/// [`assert_lanes_alone`] with the controllers in `precision`.
fn assert_lanes_alone_in(stage: &Stage, lanes: &[(Controller, &Chain, u64)], precision: Precision) {
    let settings = ChainSettings {
        controller_precision: precision,
        ..settings()
    };
    assert_lanes_alone_with(stage, lanes, &settings);
}

/// [`assert_lanes_alone`] with the chains' `settings`.
fn assert_lanes_alone_with(
    stage: &Stage,
    lanes: &[(Controller, &Chain, u64)],
    settings: &ChainSettings,
) {
    let _paths = PATHS.lock().unwrap_or_else(|e| e.into_inner());
    let alone: Vec<String> = lanes
        .iter()
        .map(|(c, ch, seed)| format!("{:?}", run_chain(stage, settings, c, ch, *seed).unwrap()))
        .collect();
    for path in paths() {
        set_simd(Some(path)).unwrap();
        assert_eq!(selected().unwrap(), path);
        let together = run_chains(stage, settings, lanes).unwrap();
        assert_eq!(together.len(), lanes.len());
        for (k, got) in together.iter().enumerate() {
            assert_eq!(alone[k], format!("{got:?}"), "lane {k} on {path:?}");
        }
    }
    set_simd(None).unwrap();
}

/// The unquantised default stage: an ulp in a lane's position reaches the controller and the
/// metrics.
fn unquantised() -> Stage {
    Stage {
        encoder_resolution: 0.0,
        ..Stage::als130h()
    }
}

/// Steps up and back, each with its own Dahl friction: the default's, a softer one, and a
/// stiff, weak one whose exponent reaches beyond −708 while the stage slides (the vector
/// exponential's far path).
fn chain(sign: f64) -> Chain {
    let frictions = [
        Dahl::new(8.66e6, 0.64, 1.0),
        Dahl::new(3e6, 0.3, 1.0),
        Dahl::new(3e7, 0.02, 1.0),
    ];
    Chain {
        start: 0.0,
        steps: frictions
            .iter()
            .enumerate()
            .map(|(j, d)| ChainStep {
                target: if j % 2 == 0 { sign * 5e-3 } else { 0.0 },
                friction: Some(Friction::Dahl(d.clone().unwrap())),
                recorded: true,
            })
            .collect(),
    }
}

fn settings() -> ChainSettings {
    ChainSettings {
        step_move: niasa_core::StepMove {
            accel: 20.0,
            vmax: None,
            jerk: None,
            snap: None,
            record: 0.05,
        },
        tolerances: vec![3e-9, 1e-7],
        metrics: MetricSettings {
            in_position_tol: 3e-9,
            in_position_window: 0.01,
        },
        controller_precision: Precision::F64,
    }
}

/// Fails if a lane of a batch (two groups of four, and a ninth that waits for a place)
/// differs from its chain run alone in any bit on any path this CPU runs, forced with
/// `set_simd` — e.g. an AVX2 kernel whose operations are not the scalar kernel's in the same
/// order, or a path that is never reached (the forced path is read back).
#[test]
fn every_path_gives_the_bits_of_a_chain_alone() {
    let niasa = Controller::niasa(common::factory(), 0.01, 4e6, 0.6, 1.0).unwrap();
    let (up, down) = (chain(1.0), chain(-1.0));
    let lanes: Vec<(Controller, &Chain, u64)> = (0..9)
        .map(|k| (niasa, if k % 3 == 0 { &down } else { &up }, 100 + k as u64))
        .collect();
    assert_lanes_alone(&unquantised(), &lanes);
}

/// Fails if chains of unequal steps lose a bit or a step side by side: steps of other
/// lengths (so a lane's step ends while the others' run on, and it begins its next at once),
/// a hold (a step to where the chain stands), a chain of no steps and one of a single step
/// (their places refilled at once), more chains than places (the waiting ones refilled where
/// chains end), two controller kinds, a step whose metrics are not kept — e.g. a lane that
/// restarts its step's record or reference mid-step, a place refilled with another lane's
/// loop or buffers left over, or a chain that never gets a place.
#[test]
fn unequal_chains_run_side_by_side_with_the_bits_of_each_alone() {
    let niasa = Controller::niasa(common::factory(), 0.01, 4e6, 0.6, 1.0).unwrap();
    let pid = Controller::pid(common::factory());
    let targets: [&[f64]; 6] = [
        &[5e-3, 0.0, 2e-3],
        &[1e-3],
        &[],
        &[2.5e-3, 2.5e-3, -1e-3, 4e-3],
        &[-3e-3, 0.0],
        &[0.0, 1.5e-3],
    ];
    let chains: Vec<Chain> = targets
        .iter()
        .enumerate()
        .map(|(i, t)| Chain {
            start: 0.0,
            steps: t
                .iter()
                .enumerate()
                .map(|(j, &target)| ChainStep {
                    target,
                    friction: None,
                    recorded: (i + j) % 4 != 3,
                })
                .collect(),
        })
        .collect();
    let lanes: Vec<(Controller, &Chain, u64)> = (0..13)
        .map(|k| {
            let c = if k % 5 == 2 { pid } else { niasa };
            (c, &chains[k % chains.len()], 7 + k as u64)
        })
        .collect();
    assert_lanes_alone(&unquantised(), &lanes);
    assert_lanes_alone(&Stage::als130h(), &lanes[..3]);
}

/// Fails if lanes of one controller kind but each with its own parameters, or controllers
/// in f32, lose a bit side by side: NIASA lanes in one group of four whose models take the
/// common exponent, one beyond −708 while the stage slides (the exponential's far path), none
/// (`sigma_hat = 0`) and a shaped move (shape 1.5), in f64 and in f32, then friction
/// feedforward's Dahl model beside its Maxwell-slip one — e.g. every lane of a group (the
/// lanes of one kind) run with its first lane's law, which the tests of one law per kind
/// cannot see.
#[test]
fn lanes_of_one_kind_keep_their_own_laws_and_precision() {
    let niasa = |tau_d, sigma_hat, fc_hat, shape| {
        Controller::niasa(common::factory(), tau_d, sigma_hat, fc_hat, shape).unwrap()
    };
    let laws = [
        niasa(0.01, 4e6, 0.6, 1.0),
        niasa(1.0, 4e7, 0.02, 1.0),
        niasa(0.01, 0.0, 0.6, 1.0),
        niasa(0.01, 4e6, 0.6, 1.5),
    ];
    let (up, down) = (chain(1.0), chain(-1.0));
    let lanes: Vec<(Controller, &Chain, u64)> = (0..8)
        .map(|k| (laws[k % 4], if k < 4 { &up } else { &down }, 40 + k as u64))
        .collect();
    assert_lanes_alone(&unquantised(), &lanes);
    assert_lanes_alone_in(&Stage::als130h(), &lanes[..5], Precision::F32);
    let feedforward = |model| {
        Controller::FrictionFeedforward(FrictionFeedforward {
            pid: common::factory(),
            model,
            drive: Drive::Measured,
        })
    };
    let dahl = feedforward(Friction::Dahl(Dahl::new(8e6, 0.6, 1.0).unwrap()));
    let slip = feedforward(Friction::MaxwellSlip(
        MaxwellSlip::new(&[2e6, 4e6], &[0.2, 0.4]).unwrap(),
    ));
    let lanes: Vec<(Controller, &Chain, u64)> = (0..4)
        .map(|k| ([dahl, slip][k % 2], &up, 60 + k as u64))
        .collect();
    assert_lanes_alone(&unquantised(), &lanes);
}

/// Fails if the vector lanes' whole-sample kernel breaks a rule of the loop that the default
/// stage never meets, in groups it runs (four or eight lanes of a plain PID or of NIASA with
/// shape-1 models): no delay, a current loop of finite bandwidth and an amplifier that
/// saturates (the integral at its clamp); three samples of delay
/// (each lane's delay line from its own slot); counts beyond 2^51 (the quantiser's library
/// rounding); sensor noise only, force noise only, none; a model of zero stiffness, a stiff
/// one (the exponential's far path); feedforward on the interval with its snap term, and on
/// the samples; and a lane that diverges, whose error must be the one it gives alone (the
/// same sample, state and reason).
#[test]
fn the_vector_lanes_keep_every_rule_of_the_loop() {
    let niasa = |tau_d, sigma_hat, fc_hat| {
        Controller::niasa(common::factory(), tau_d, sigma_hat, fc_hat, 1.0).unwrap()
    };
    let laws = [
        niasa(0.01, 4e6, 0.6),
        niasa(1.0, 4e7, 0.02),
        niasa(0.01, 0.0, 0.6),
        niasa(0.003, 8e6, 0.7),
    ];
    let (up, down) = (chain(1.0), chain(-1.0));
    let niasa_lanes: Vec<(Controller, &Chain, u64)> = (0..8)
        .map(|k| {
            (
                laws[k % 4],
                if k % 3 == 1 { &down } else { &up },
                500 + k as u64,
            )
        })
        .collect();
    let period = 1.0 / Stage::als130h().sample_rate;
    let with = |f: &dyn Fn(&mut niasa_core::Pid)| {
        let mut p = common::factory();
        f(&mut p);
        Controller::pid(p)
    };
    let pids = [
        with(&|_| {}),
        with(&|p| {
            p.kvff = 12.0;
            p.kaff = 2.3;
            p.ksff = -2.3 * period * period / 12.0;
        }),
        with(&|p| {
            p.kvff = 12.0;
            p.kaff = 2.3;
            p.feedforward_timing = niasa_core::FeedforwardTiming::Sampled;
        }),
        with(&|p| {
            p.kp *= 0.5;
            p.derivative_cutoff = None;
        }),
    ];
    let pid_lanes: Vec<(Controller, &Chain, u64)> = (0..8)
        .map(|k| {
            (
                pids[k % 4],
                if k % 2 == 1 { &down } else { &up },
                900 + k as u64,
            )
        })
        .collect();
    let base = Stage::als130h();
    let stages = [
        Stage {
            delay_samples: 0,
            current_bandwidth: Some(3000.0),
            sensor_noise: 0.0,
            current_limit: 0.5,
            ..base
        },
        Stage {
            delay_samples: 3,
            encoder_resolution: 1e-18,
            force_noise: 0.0,
            ..base
        },
        Stage {
            sensor_noise: 0.0,
            force_noise: 0.0,
            ..unquantised()
        },
        base,
    ];
    let jerk = ChainSettings {
        step_move: niasa_core::StepMove {
            jerk: Some(4000.0),
            ..settings().step_move
        },
        ..settings()
    };
    for stage in &stages {
        assert_lanes_alone(stage, &niasa_lanes);
        assert_lanes_alone(stage, &niasa_lanes[..4]);
        assert_lanes_alone_with(stage, &pid_lanes, &jerk);
    }
    // One lane of eight diverges (a proportional gain far past stability, an amplifier that
    // never saturates): the batch's error is that lane's own, on every path.
    let mut lanes = pid_lanes.clone();
    lanes[5].0 = with(&|p| p.kp = 4e10);
    let base = Stage {
        current_limit: 1e12,
        ..base
    };
    let _paths = PATHS.lock().unwrap_or_else(|e| e.into_inner());
    let (c, ch, seed) = lanes[5];
    let alone = run_chain(&base, &jerk, &c, ch, seed).unwrap_err();
    assert!(
        matches!(alone, niasa_core::NiasaError::Diverged { .. }),
        "{alone}"
    );
    for path in paths() {
        set_simd(Some(path)).unwrap();
        let together = run_chains(&base, &jerk, &lanes).unwrap_err();
        assert_eq!(format!("{together:?}"), format!("{alone:?}"), "{path:?}");
    }
    set_simd(None).unwrap();
}

/// Fails if a lane of a LuGre or a Maxwell-slip stage (on AVX2 the plant substeps of four or
/// eight lanes in vector registers) differs from its chain run alone in any bit on any path:
/// steps of the stage's model and of another (for LuGre one whose Stribeck velocity sends the
/// exponential to its far path while sliding), in a group of eight and one of four.
#[test]
fn lugre_and_maxwell_slip_lanes_keep_the_bits_of_each_chain_alone() {
    let lugre =
        |sigma1, vs| Friction::LuGre(LuGre::new(8.66e6, sigma1, 0.0, 0.64, 0.96, vs).unwrap());
    let slip = |sigma, fc| {
        let dahl = Dahl::new(sigma, fc, 1.0).unwrap();
        Friction::MaxwellSlip(MaxwellSlip::matching(&dahl, 8).unwrap())
    };
    let families = [
        [lugre(3948.0, 1e-3), lugre(1000.0, 1e-6)],
        [slip(8.66e6, 0.64), slip(3e7, 0.2)],
    ];
    let niasa = Controller::niasa(common::factory(), 0.01, 4e6, 0.6, 1.0).unwrap();
    for [own, other] in families {
        let stage = Stage {
            friction: Some(own),
            ..unquantised()
        };
        let chain = |sign: f64| Chain {
            start: 0.0,
            steps: [own, other, own]
                .iter()
                .enumerate()
                .map(|(j, &f)| ChainStep {
                    target: if j % 2 == 0 { sign * 5e-3 } else { 0.0 },
                    friction: Some(f),
                    recorded: true,
                })
                .collect(),
        };
        let (up, down) = (chain(1.0), chain(-1.0));
        let lanes: Vec<(Controller, &Chain, u64)> = (0..8)
            .map(|k| (niasa, if k % 3 == 0 { &down } else { &up }, 70 + k as u64))
            .collect();
        assert_lanes_alone(&stage, &lanes);
        assert_lanes_alone(&stage, &lanes[..4]);
    }
}

/// Fails if a group of two, three or five to seven chains (a batch's last, a batch whose
/// chains have left) loses a bit in the vector lanes, which run it as four or eight lanes with
/// copies of its first loop beyond it: e.g. the noise streams or delay lines of a part-filled
/// group of four left unstored after a segment (the next step's samples then draw other
/// noise), a copy's record or state written into a loop, or a divergence of the first loop (so
/// of its copies too) reported as another lane's or not at all.
#[test]
fn part_filled_groups_keep_the_bits_of_each_chain_alone() {
    let laws = [
        Controller::niasa(common::factory(), 0.01, 4e6, 0.6, 1.0).unwrap(),
        Controller::niasa(common::factory(), 0.003, 8e6, 0.7, 1.0).unwrap(),
    ];
    let (up, down) = (chain(1.0), chain(-1.0));
    let lanes: Vec<(Controller, &Chain, u64)> = (0..7)
        .map(|k| {
            (
                laws[k % 2],
                if k % 3 == 1 { &down } else { &up },
                300 + k as u64,
            )
        })
        .collect();
    let base = Stage::als130h();
    let delayed = Stage {
        delay_samples: 3,
        ..base
    };
    for m in [2, 3, 5, 6, 7] {
        assert_lanes_alone(&base, &lanes[..m]);
        assert_lanes_alone(&delayed, &lanes[..m]);
    }
    // The first loop of a group of six diverges, then the third of a group of three.
    let mut wild = common::factory();
    wild.kp = 4e10;
    let wild = Controller::pid(wild);
    let pids: Vec<(Controller, &Chain, u64)> = (0..6)
        .map(|k| (Controller::pid(common::factory()), &up, 40 + k as u64))
        .collect();
    let base = Stage {
        current_limit: 1e12,
        ..base
    };
    let _paths = PATHS.lock().unwrap_or_else(|e| e.into_inner());
    for (group, wild_at) in [(6, 0), (3, 2)] {
        let mut lanes = pids[..group].to_vec();
        lanes[wild_at].0 = wild;
        let (c, ch, seed) = lanes[wild_at];
        let alone = run_chain(&base, &settings(), &c, ch, seed).unwrap_err();
        assert!(
            matches!(alone, niasa_core::NiasaError::Diverged { .. }),
            "{alone}"
        );
        for path in paths() {
            set_simd(Some(path)).unwrap();
            let together = run_chains(&base, &settings(), &lanes).unwrap_err();
            assert_eq!(format!("{together:?}"), format!("{alone:?}"), "{path:?}");
        }
    }
    set_simd(None).unwrap();
}

/// Fails if forcing a path this CPU cannot run is accepted instead of an error naming `simd`.
#[test]
fn an_unavailable_path_is_refused() {
    for path in Simd::ALL.into_iter().filter(|p| !p.available()) {
        let e = set_simd(Some(path)).unwrap_err().to_string();
        assert!(e.contains("simd") && e.contains(path.name()), "{e}");
    }
}

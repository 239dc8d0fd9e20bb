//! A chain of steps is the servo loop run back to back: its metrics equal those of one
//! `simulate` call over the concatenated reference.

use niasa_core::control::Precision;
use niasa_core::metrics::{MetricSettings, StepMetrics};
use niasa_core::{
    run_chain, simulate, Chain, ChainSettings, ChainStep, Controller, Dahl, Friction, PointToPoint,
    Reference, Stage, Start,
};

mod common;

fn pid() -> Controller {
    Controller::niasa(common::factory(), 0.01, 4e6, 0.6, 1.0).unwrap()
}

fn chain(targets: &[f64], stage: &Stage) -> Chain {
    let Some(Friction::Dahl(d)) = stage.friction else {
        panic!("the default stage has Dahl friction")
    };
    Chain {
        start: 0.0,
        steps: targets
            .iter()
            .map(|&target| ChainStep {
                target,
                friction: Some(Friction::Dahl(d)),
                recorded: true,
            })
            .collect(),
    }
}

/// The batch settings of every chain here: 1 m/s² moves, 0.3 s record, three tolerances.
fn settings() -> ChainSettings {
    ChainSettings {
        step_move: niasa_core::StepMove {
            accel: 1.0,
            vmax: None,
            jerk: None,
            snap: None,
            record: 0.3,
        },
        tolerances: vec![3e-9, 10e-9, 100e-9],
        metrics: MetricSettings {
            in_position_tol: 3e-9,
            in_position_window: 0.05,
        },
        controller_precision: Precision::F64,
    }
}

#[test]
fn chain_equals_one_long_simulation() {
    chain_equals_simulation(pid());
}

#[test]
fn chain_with_interval_feedforward_equals_one_long_simulation() {
    // The commands issued in the last samples of a step carry the next step's first intervals'
    // feedforward, as they do in one simulation over the concatenated reference.
    let Controller::Niasa(mut law) = pid() else {
        unreachable!("pid() is PID + NIASA")
    };
    law.pid.kaff = 1.8;
    law.pid.kvff = 3.0;
    let ctrl = Controller::from(law);
    let stage = Stage {
        delay_samples: 2,
        ..Stage::als130h()
    };
    chain_equals_simulation_on(&stage, ctrl);
}

fn chain_equals_simulation(ctrl: Controller) {
    chain_equals_simulation_on(&Stage::als130h(), ctrl);
}

fn chain_equals_simulation_on(stage: &Stage, ctrl: Controller) {
    let stage = *stage;
    let targets = [1e-3, 2e-3, 1e-3];
    let c = chain(&targets, &stage);
    let got = run_chain(&stage, &settings(), &ctrl, &c, 7).unwrap();
    assert_eq!(got.len(), 3);

    // The same three steps as one reference.
    let fs = stage.sample_rate;
    let (mut pos, mut vel, mut acc) = (vec![], vec![], vec![]);
    let mut bounds = vec![];
    let mut from = 0.0;
    for &to in &targets {
        let p = PointToPoint::new(to - from, 1.0, None, None).unwrap();
        let n = ((p.duration() + 0.3) * fs).round() as usize;
        let r = Reference::sample(|t| p.sample(t), from, n, fs, p.duration()).unwrap();
        bounds.push((pos.len(), n, p.duration(), (to - from).signum()));
        pos.extend(r.position);
        vel.extend(r.velocity);
        acc.extend(r.acceleration);
        from = to;
    }
    let whole = Reference {
        position: pos,
        velocity: vel,
        acceleration: acc,
        jerk: vec![],
        move_end: 0.0,
        injection: vec![],
        lookahead: vec![],
    };
    let trace = simulate(&stage, &ctrl, &whole, 7, &Start::default()).unwrap();
    for (j, &(k0, n, move_end, dir)) in bounds.iter().enumerate() {
        let want = StepMetrics::of(
            |k| k as f64 * stage.period(),
            &trace.error[k0..k0 + n],
            stage.period(),
            move_end,
            dir,
            &settings().tolerances,
            &settings().metrics,
        );
        assert_eq!(format!("{:?}", got[j]), format!("{want:?}"), "step {j}");
    }
    // Something was measured: the 100 nm band is reached within the record.
    assert!(got.iter().all(|m| m.settling[2].is_finite()));
}

#[test]
fn new_friction_per_step_changes_results_and_warmup_is_not_recorded() {
    let stage = Stage::als130h();
    let ctrl = pid();
    let mut c = chain(&[1e-3, 0.0], &stage);
    let base = run_chain(&stage, &settings(), &ctrl, &c, 3).unwrap();
    c.steps[1].friction = Some(Friction::Dahl(Dahl::new(4e6, 1.2, 1.0).unwrap()));
    let changed = run_chain(&stage, &settings(), &ctrl, &c, 3).unwrap();
    let same = |a: &StepMetrics, b: &StepMetrics| format!("{a:?}") == format!("{b:?}");
    assert!(same(&base[0], &changed[0]));
    assert!(!same(&base[1], &changed[1]));
    c.steps[0].recorded = false;
    let warm = run_chain(&stage, &settings(), &ctrl, &c, 3).unwrap();
    assert_eq!(warm.len(), 1);
    assert!(same(&warm[0], &changed[1]));
}

#[test]
fn bad_chains_are_refused_with_names() {
    let stage = Stage::als130h();
    let c = chain(&[1e-3], &stage);
    let mut bad = settings();
    bad.tolerances.clear();
    let e = run_chain(&stage, &bad, &pid(), &c, 0)
        .unwrap_err()
        .to_string();
    assert!(e.contains("tolerances"), "{e}");
    let mut c = chain(&[1e-3], &stage);
    c.steps[0].friction = Some(Friction::Dahl(Dahl {
        sigma: 8.66e6,
        fc: -1.0,
        shape: 1.0,
    }));
    let e = run_chain(&stage, &settings(), &pid(), &c, 0)
        .unwrap_err()
        .to_string();
    assert!(e.contains("step 0") && e.contains("fc"), "{e}");
    let mut bad = settings();
    bad.step_move.record = 0.0;
    let e = run_chain(&stage, &bad, &pid(), &c, 0)
        .unwrap_err()
        .to_string();
    assert!(e.contains("record"), "{e}");
}

#[test]
fn lockstep_lanes_equal_single_chains_bit_for_bit() {
    let stage = Stage::als130h();
    let niasa = pid();
    let plain = Controller::pid(*niasa.base());
    let a = chain(&[1e-3, 0.0], &stage);
    let mut b = chain(&[-1e-3, 0.0], &stage);
    b.steps[0].friction = Some(Friction::Dahl(Dahl::new(5e6, 0.64, 1.0).unwrap()));
    b.steps[1].friction = Some(Friction::Dahl(Dahl::new(8.66e6, 0.9, 1.0).unwrap()));
    let lanes = [
        (niasa, &a, 1),
        (plain, &a, 1),
        (niasa, &b, 2),
        (plain, &b, 9),
    ];
    let together = niasa_core::run_chains(&stage, &settings(), &lanes).unwrap();
    for (k, (ctrl, c, seed)) in lanes.iter().enumerate() {
        let alone = run_chain(&stage, &settings(), ctrl, c, *seed).unwrap();
        assert_eq!(
            format!("{alone:?}"),
            format!("{:?}", together[k]),
            "lane {k}"
        );
    }
    // A step of another length runs beside them all the same.
    let c = chain(&[3e-3], &stage);
    let mixed =
        niasa_core::run_chains(&stage, &settings(), &[(niasa, &a, 1), (niasa, &c, 1)]).unwrap();
    assert_eq!(format!("{:?}", mixed[0]), format!("{:?}", together[0]));
    assert_eq!(mixed[1].len(), 1);
}

/// Settings of `accel` \[m/s²\] moves and `record` \[s\] records, two tolerances.
fn settings_of(accel: f64, record: f64) -> ChainSettings {
    let mut s = settings();
    s.step_move.accel = accel;
    s.step_move.record = record;
    s.tolerances = vec![3e-9, 100e-9];
    s.metrics.in_position_window = 0.02;
    s
}

/// Fails if a thread's reused buffers carry anything from one call to the next: a step
/// shape of another move or record kept, a record or reference not emptied, a buffer too
/// short for a longer step. Each batch must give, after any others in this thread, what it
/// gives on a fresh thread (no buffers yet), whether its chains' steps are of one length or
/// not.
#[test]
fn reused_buffers_change_no_result() {
    let stage = Stage::als130h();
    let ctrl = pid();
    let bare = |targets: &[f64]| {
        let mut c = chain(targets, &stage);
        for s in &mut c.steps {
            s.friction = None;
        }
        c
    };
    let (up, long, other) = (bare(&[1e-3, 0.0]), bare(&[2e-3]), bare(&[-1e-3, 0.0]));
    type Batch<'a> = (ChainSettings, Vec<(Controller, &'a Chain, u64)>);
    let batches: Vec<Batch> = vec![
        (
            settings_of(1.0, 0.05),
            vec![(ctrl, &up, 1), (ctrl, &other, 2)],
        ),
        (
            settings_of(1.0, 0.08),
            vec![(ctrl, &up, 1), (ctrl, &long, 3)],
        ),
        (settings_of(4.0, 0.05), vec![(ctrl, &other, 2); 5]),
        (settings_of(1.0, 0.05), vec![(ctrl, &long, 3)]),
    ];
    let fresh: Vec<String> = batches
        .iter()
        .map(|(s, lanes)| {
            std::thread::scope(|t| {
                t.spawn(|| format!("{:?}", niasa_core::run_chains(&stage, s, lanes).unwrap()))
                    .join()
                    .unwrap()
            })
        })
        .collect();
    for _ in 0..2 {
        for ((s, lanes), want) in batches.iter().zip(&fresh) {
            let got = format!("{:?}", niasa_core::run_chains(&stage, s, lanes).unwrap());
            assert_eq!(&got, want, "{s:?}");
        }
    }
}

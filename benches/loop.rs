//! Loop throughput: control samples per second of PID + NIASA on the default stage with
//! everything on (sensor and force noise, quantisation, one-sample delay, all channels recorded).
//!
//! Run with `cargo bench` from the workspace root; criterion reports the throughput in
//! elements/s, one element being one control sample.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use niasa_core::control::Precision;
use niasa_core::friction::{Friction, FrictionModel};
use niasa_core::metrics::MetricSettings;
use niasa_core::plant::{Plant, PlantState};
use niasa_core::simd::{set_simd, Simd};
use niasa_core::{
    run_chains, simulate, Chain, ChainSettings, ChainStep, Controller, Dahl, Elastoplastic,
    GeneralizedMaxwellSlip, LuGre, MaxwellSlip, PointToPoint, Reference, Stage, Start, StepMove,
};

/// The factory tuning of the default stage (as `niasa.tunings.factory` computes it:
/// crossover 100 Hz, 35° phase margin, ki = kp / 0.01 s, derivative corner 500 Hz).
fn factory_pid() -> niasa_core::Pid {
    niasa_core::Pid {
        kp: 4.183e5,
        ki: 4.183e7,
        kd: 894.0,
        derivative_cutoff: Some(500.0),
        kvff: 0.0,
        kaff: 0.0,
        ksff: 0.0,
        feedforward_timing: Default::default(),
    }
}

/// PID + NIASA of every benchmark: the factory PID, tau_d 0.01 s, the model's sigma 4e6 N/m,
/// fc 0.6 N and shape 1.
fn pid_niasa() -> Controller {
    Controller::niasa(factory_pid(), 0.01, 4e6, 0.6, 1.0).expect("valid controller")
}

fn bench_loop(c: &mut Criterion) {
    let move_ = PointToPoint::new(5e-3, 1.0, None, None).expect("valid move");
    let n = 8000; // one second at 8 kHz
    let reference =
        Reference::sample(|t| move_.sample(t), 0.0, n, 8000.0, move_.duration()).unwrap();
    let controller = pid_niasa();
    let mut group = c.benchmark_group("pid_niasa_default_stage");
    group.throughput(Throughput::Elements(n as u64));
    for substeps in [4usize, 8] {
        let stage = Stage {
            substeps,
            ..Stage::als130h()
        };
        group.bench_with_input(
            BenchmarkId::new("substeps", substeps),
            &stage,
            |b, stage| {
                let mut seed = 0u64;
                b.iter(|| {
                    seed += 1;
                    simulate(stage, &controller, &reference, seed, &Start::default()).expect("runs")
                })
            },
        );
    }
    group.finish();
}

/// The yardstick: a minimal scalar loop of the campaign's arithmetic — a PID on the
/// exact position, Euler on `substeps` substeps, shape-1 Dahl friction with one `exp` per
/// substep; no noise, no quantisation, no delay, no metrics — over `reference` \[m\]. Returns
/// the final position (kept by the benchmark so that nothing is optimised away).
fn minimal_loop(stage: &Stage, dahl: &Dahl, pid: &niasa_core::Pid, reference: &[f64]) -> f64 {
    let period = 1.0 / stage.sample_rate;
    let h = period / stage.substeps as f64;
    let (inv_m, kf) = (1.0 / stage.mass, stage.force_constant);
    let neg_rate = -dahl.sigma / dahl.fc;
    let (mut x, mut v, mut s, mut y, mut integral) = (0.0f64, 0.0f64, 1.0f64, 1.0f64, 0.0f64);
    for &r in reference {
        let e = r - x;
        integral += e * period;
        let i = (pid.kp * e + pid.ki * integral - pid.kd * v) / kf;
        for _ in 0..stage.substeps {
            let friction = s * dahl.fc * (1.0 - y);
            v += h * (kf * i - friction - stage.viscous * v) * inv_m;
            let dx = h * v;
            x += dx;
            if dx * s < 0.0 {
                s = -s;
                y = 2.0 - y;
            }
            y *= niasa_core::exp::exp(neg_rate * dx.abs());
        }
    }
    x
}

/// A campaign's unit — chains of steps (5 mm up then back at 10 m/s², 0.25 s record each, all
/// metrics; PID + NIASA with every feature of the stage on: noise, quantisation, the one-sample
/// delay, 4 substeps) — as `bench_lanes` and `bench_lanes_friction` run it.
struct CampaignUnit {
    controller: Controller,
    chain: Chain,
    settings: ChainSettings,
    /// The move of one step.
    move_: PointToPoint,
    /// Control samples of one step.
    per_step: usize,
}

impl CampaignUnit {
    fn new() -> CampaignUnit {
        let move_ = PointToPoint::new(5e-3, 10.0, None, None).unwrap();
        let record = 0.25;
        let per_step = ((move_.duration() + record) * 8000.0).round() as usize;
        CampaignUnit {
            controller: pid_niasa(),
            chain: up_and_back(5e-3),
            settings: ChainSettings {
                step_move: StepMove {
                    accel: 10.0,
                    vmax: None,
                    jerk: None,
                    snap: None,
                    record,
                },
                tolerances: vec![3e-9, 5e-9, 10e-9, 20e-9, 50e-9, 100e-9],
                metrics: MetricSettings {
                    in_position_tol: 3e-9,
                    in_position_window: 0.1,
                },
                controller_precision: Precision::F64,
            },
            move_,
            per_step,
        }
    }

    /// Control samples of one chain (its two steps).
    fn per_chain(&self) -> u64 {
        2 * self.per_step as u64
    }

    /// Benchmarks `id`: batches of `lanes` chains on `stage` run in lock-step in one thread
    /// (on the path `set_simd` selects), throughput in control samples.
    fn bench<M: criterion::measurement::Measurement>(
        &self,
        group: &mut criterion::BenchmarkGroup<'_, M>,
        id: BenchmarkId,
        stage: &Stage,
        lanes: usize,
    ) {
        let chains = vec![&self.chain; lanes];
        self.bench_batch(group, id, stage, &chains, self.per_chain() * lanes as u64);
    }

    /// Benchmarks `id`: the batch `chains` (`samples` control samples in all) on `stage` run in
    /// lock-step in one thread, a new noise seed for each lane every iteration.
    fn bench_batch<M: criterion::measurement::Measurement>(
        &self,
        group: &mut criterion::BenchmarkGroup<'_, M>,
        id: BenchmarkId,
        stage: &Stage,
        chains: &[&Chain],
        samples: u64,
    ) {
        group.throughput(Throughput::Elements(samples));
        group.bench_function(id, |b| {
            let mut seed = 0u64;
            b.iter(|| {
                seed += 1;
                let batch: Vec<_> = chains
                    .iter()
                    .enumerate()
                    .map(|(k, &c)| (self.controller, c, seed * 16 + k as u64))
                    .collect();
                run_chains(stage, &self.settings, &batch).expect("runs")
            })
        });
    }
}

/// A chain of two steps: `distance` \[m\] from 0 and back, in the stage's own friction.
fn up_and_back(distance: f64) -> Chain {
    Chain {
        start: 0.0,
        steps: [distance, 0.0]
            .iter()
            .map(|&target| ChainStep {
                target,
                friction: None,
                recorded: true,
            })
            .collect(),
    }
}

/// The campaign unit in batches of 1, 4 and 8 chains run in lock-step in one thread on the
/// default stage, on each instruction-set path this CPU runs (`simd/<path>/<chains>`); and, in
/// the same group (the same run), the minimal scalar loop of the same arithmetic over the same
/// number of samples, so that the ratio campaign / minimal loop is read from one run.
fn bench_lanes(c: &mut Criterion) {
    let stage = Stage::als130h();
    let unit = CampaignUnit::new();
    let mut group = c.benchmark_group("chains_lockstep");
    for path in Simd::ALL.into_iter().filter(|p| p.available()) {
        set_simd(Some(path)).expect("available");
        for lanes in [1usize, 4, 8] {
            let id = BenchmarkId::new(format!("simd/{}", path.name()), lanes);
            unit.bench(&mut group, id, &stage, lanes);
        }
    }
    set_simd(None).expect("the default");
    unequal_chains(&mut group, &unit, &stage);
    let move_ = &unit.move_;
    let up = Reference::sample(
        |t| move_.sample(t),
        0.0,
        unit.per_step,
        8000.0,
        move_.duration(),
    )
    .unwrap()
    .position;
    let reference: Vec<f64> = up
        .iter()
        .copied()
        .chain(up.iter().map(|p| 5e-3 - p))
        .collect();
    let Some(Friction::Dahl(dahl)) = stage.friction else {
        panic!("the default stage has Dahl friction");
    };
    let pid = factory_pid();
    group.throughput(Throughput::Elements(unit.per_chain()));
    group.bench_function("minimal_scalar_loop", |b| {
        b.iter(|| minimal_loop(&stage, &dahl, &pid, std::hint::black_box(&reference)))
    });
    group.finish();
}

/// Batches of 4 and 8 chains whose steps all differ in length (chain k moves
/// `5 mm × (0.6 + 0.1 k)` and back, so no two lanes' steps end together) on the default path
/// (`unequal/<chains>`): a lane whose step ends begins its next at once, beside the others.
/// Before lanes kept their places, such chains ran one after the other (the `simd/*/1` figure).
fn unequal_chains<M: criterion::measurement::Measurement>(
    group: &mut criterion::BenchmarkGroup<'_, M>,
    unit: &CampaignUnit,
    stage: &Stage,
) {
    let chains: Vec<Chain> = (0..8)
        .map(|k| up_and_back(5e-3 * (0.6 + 0.1 * k as f64)))
        .collect();
    let record = unit.settings.step_move.record;
    let samples = |c: &Chain| -> u64 {
        let d = c.steps[0].target;
        let n = unit.settings.step_move.profile(d).unwrap().duration() + record;
        2 * (n * stage.sample_rate).round() as u64
    };
    for lanes in [4usize, 8] {
        let batch: Vec<&Chain> = chains[..lanes].iter().collect();
        let total = batch.iter().map(|c| samples(c)).sum();
        unit.bench_batch(
            group,
            BenchmarkId::new("unequal", lanes),
            stage,
            &batch,
            total,
        );
    }
}

/// The friction family, each model matched to the default stage's Dahl friction (as in the
/// report's section 14): `(name, model)`, the default Dahl first.
fn friction_family() -> Vec<(&'static str, Friction)> {
    let dahl = Dahl::new(8.66e6, 0.64, 1.0).unwrap();
    let sigma0 = 0.65 * dahl.sigma;
    vec![
        ("Dahl", Friction::Dahl(dahl)),
        (
            "LuGre",
            Friction::LuGre(LuGre::new(8.66e6, 3948.0, 0.0, 0.64, 0.96, 1e-3).unwrap()),
        ),
        (
            "MaxwellSlip8",
            Friction::MaxwellSlip(MaxwellSlip::matching(&dahl, 8).unwrap()),
        ),
        (
            "Elastoplastic",
            Friction::Elastoplastic(
                Elastoplastic::new(sigma0, 0.0, 0.0, 0.64, 0.64, 1e-3, 0.5 * 0.64 / sigma0)
                    .unwrap(),
            ),
        ),
        (
            "GMS8",
            Friction::GeneralizedMaxwellSlip(
                GeneralizedMaxwellSlip::matching(&dahl, 8, 3948.0, 0.0, 1e-3, 1.5, 640.0).unwrap(),
            ),
        ),
    ]
}

/// The campaign unit in batches of 1 and 4 chains in lock-step on the path selected (the best
/// this CPU runs, unless `NIASA_SIMD` forces one), on the default stage with each friction
/// model of the family (`<model>/<chains>`), Dahl of shape 2 included: on the AVX2 path only
/// shape-1 Dahl's four lanes are vector code, every other model runs its lanes scalar.
fn bench_lanes_friction(c: &mut Criterion) {
    set_simd(None).expect("the default");
    let unit = CampaignUnit::new();
    let shape2 = Dahl::new(8.66e6, 0.64, 2.0).unwrap();
    let mut family = friction_family();
    family.insert(1, ("Dahl_shape2", Friction::Dahl(shape2)));
    let mut group = c.benchmark_group("chains_lockstep_friction");
    for (name, friction) in family {
        let stage = Stage {
            friction: Some(friction),
            ..Stage::als130h()
        };
        for lanes in [1usize, 4] {
            unit.bench(&mut group, BenchmarkId::new(name, lanes), &stage, lanes);
        }
    }
    group.finish();
}

/// Per-sample cost of each friction model and of the structural mode: the loop of
/// `bench_loop` (4 substeps) on the default stage with each model of [`friction_family`],
/// rigid and with the flexible default's mode.
fn bench_models(c: &mut Criterion) {
    let move_ = PointToPoint::new(5e-3, 1.0, None, None).expect("valid move");
    let n = 8000;
    let reference =
        Reference::sample(|t| move_.sample(t), 0.0, n, 8000.0, move_.duration()).unwrap();
    let controller = pid_niasa();
    let models = friction_family();
    let mut group = c.benchmark_group("friction_models");
    group.throughput(Throughput::Elements(n as u64));
    for (name, friction) in models {
        for (variant, base) in [
            ("rigid", Stage::als130h()),
            ("mode", Stage::als130h_flexible()),
        ] {
            let stage = Stage {
                friction: Some(friction),
                ..base
            };
            group.bench_with_input(BenchmarkId::new(name, variant), &stage, |b, stage| {
                let mut seed = 0u64;
                b.iter(|| {
                    seed += 1;
                    simulate(stage, &controller, &reference, seed, &Start::default()).expect("runs")
                })
            });
        }
    }
    group.finish();
}

/// The plant kernel alone (shape-1 Dahl, the default stage's substeps), eight lanes a period:
/// in one call (`eight`: on AVX2 two vector registers a quantity, two independent chains side
/// by side) or in two calls of four (`four_twice`: one chain, then the other), on each
/// instruction-set path this CPU runs (`<path>/<form>`); throughput in lane-periods.
fn bench_plant_lanes(c: &mut Criterion) {
    let stage = Stage::als130h();
    let plant = Plant::new(&stage);
    let Some(Friction::Dahl(dahl)) = stage.friction else {
        panic!("the default stage has Dahl friction");
    };
    let start = |l: usize| PlantState {
        x: 0.0,
        v: 1e-3 * (l as f64 + 1.0),
        deflection: 0.0,
        deflection_rate: 0.0,
        current: 0.0,
        friction: dahl.state(0.1).expect("within fc"),
    };
    let periods = 1000;
    let mut group = c.benchmark_group("plant_lanes");
    group.throughput(Throughput::Elements(8 * periods));
    for path in Simd::ALL.into_iter().filter(|p| p.available()) {
        for form in ["eight", "four_twice"] {
            group.bench_function(format!("{}/{form}", path.name()), |b| {
                let mut states: [PlantState<_>; 8] = core::array::from_fn(start);
                b.iter(|| {
                    for k in 0..periods {
                        let i_cmd: [f64; 8] = core::array::from_fn(|l| {
                            std::hint::black_box(((k as usize + l) % 7) as f64 * 0.1 - 0.3)
                        });
                        if form == "eight" {
                            plant.advance_lanes(states.each_mut(), i_cmd, [0.0; 8], path);
                        } else {
                            let (lo, hi) = states.split_at_mut(4);
                            for (half, i) in [lo, hi].into_iter().zip([0, 4]) {
                                let Ok(four) = <&mut [PlantState<_>; 4]>::try_from(half) else {
                                    unreachable!("halves of eight");
                                };
                                let i_cmd = core::array::from_fn(|l| i_cmd[i + l]);
                                plant.advance_lanes(four.each_mut(), i_cmd, [0.0; 4], path);
                            }
                        }
                    }
                    std::hint::black_box(&states);
                })
            });
        }
    }
    group.finish();
}

/// The exponential of the lanes' kernels, four lanes a call: the scalar form
/// (`niasa_core::exp::exp` on each lane) and the AVX2 form (`exp_avx2`), in one dependency
/// chain (`/1`: its latency) and in eight independent ones (`/8`: its throughput, as the
/// lanes' kernels interleave them). An element is one lane's exponential, `y ← exp(-0.7 y)`
/// (the near path, as the plant's substeps take it).
fn bench_exp_lanes(c: &mut Criterion) {
    let calls = 1000u64;
    let mut group = c.benchmark_group("exp_lanes");
    for chains in [1usize, 8] {
        group.throughput(Throughput::Elements(4 * chains as u64 * calls));
        group.bench_function(format!("scalar/{chains}"), |b| {
            let mut y = [[0.5f64; 4]; 8];
            b.iter(|| {
                for _ in 0..calls {
                    for lanes in y.iter_mut().take(chains) {
                        *lanes = lanes.map(|v| niasa_core::exp::exp(-0.7 * v));
                    }
                }
                std::hint::black_box(&y);
            })
        });
        #[cfg(target_arch = "x86_64")]
        if Simd::Avx2.available() {
            group.bench_function(format!("avx2/{chains}"), |b| {
                let mut y = [[0.5f64; 4]; 8];
                // SAFETY: the CPU has AVX2 (checked above).
                b.iter(|| unsafe { exp_avx2_chains(std::hint::black_box(&mut y), chains, calls) })
            });
        }
    }
    group.finish();
}

/// `calls` times `y ← exp(-0.7 y)` on the first `chains` rows of `y`, four lanes a call.
///
/// # Safety
/// The CPU must have AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn exp_avx2_chains(y: &mut [[f64; 4]; 8], chains: usize, calls: u64) {
    use core::arch::x86_64::*;
    // SAFETY: every row holds four doubles; the loads and stores need no alignment.
    let mut r: [__m256d; 8] = core::array::from_fn(|k| unsafe { _mm256_loadu_pd(y[k].as_ptr()) });
    let c = _mm256_set1_pd(-0.7);
    for _ in 0..calls {
        for v in r.iter_mut().take(chains) {
            // SAFETY: the caller's CPU has AVX2.
            *v = unsafe { niasa_core::exp::exp_avx2(_mm256_mul_pd(*v, c)) };
        }
    }
    for (row, v) in y.iter_mut().zip(r) {
        // SAFETY: as for the loads.
        unsafe { _mm256_storeu_pd(row.as_mut_ptr(), v) };
    }
}

criterion_group!(
    benches,
    bench_loop,
    bench_lanes,
    bench_lanes_friction,
    bench_plant_lanes,
    bench_exp_lanes,
    bench_models
);
criterion_main!(benches);

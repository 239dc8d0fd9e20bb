//! Loop throughput: control samples per second of PID + NIASA on the default stage with
//! everything on (sensor and force noise, quantisation, one-sample delay, all channels recorded).
//!
//! Run with `cargo bench` from the workspace root; criterion reports the throughput in
//! elements/s, one element being one control sample.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use niasa_core::{simulate, Controller, PointToPoint, Reference, Stage, Start};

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
    }
}

fn bench_loop(c: &mut Criterion) {
    let move_ = PointToPoint::new(5e-3, 1.0, None, None).expect("valid move");
    let n = 8000; // one second at 8 kHz
    let reference = Reference::sample(|t| move_.sample(t), 0.0, n, 8000.0, move_.duration());
    let controller =
        Controller::niasa(factory_pid(), 0.01, 4e6, 0.6, 1.0).expect("valid controller");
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

criterion_group!(benches, bench_loop);
criterion_main!(benches);

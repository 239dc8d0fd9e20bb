//! Digests of fixed simulations, bit for bit: the same on every CPU, or the core is not
//! deterministic. `tests/test_cross_cpu.py` runs this example built for the host and built for
//! aarch64 (under qemu-user) and compares the lines.
//!
//! Each line is `name digest`, the digest an FNV-1a 64 of the bit patterns of every recorded
//! signal of the trace. The cases cover every transcendental the loop calls: the Dahl and LuGre
//! decays (exp), the derivative-filter and amplifier poles (exp), the non-unit Dahl shape (pow),
//! the dither (sin) and the normal noise draws (the sampler's exp and ln in its tails).
//!
//! Run: `cargo run --release -p niasa-core --example digests`

use niasa_core::control::Dither;
use niasa_core::{
    simulate, Controller, Dahl, Friction, LuGre, Niasa, Pid, PointToPoint, Reference, Stage, Start,
    Trace,
};

/// FNV-1a over the little-endian bytes of each value's bits.
fn digest(trace: &Trace) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let signals = [
        &trace.position,
        &trace.velocity,
        &trace.measured,
        &trace.control,
        &trace.current,
        &trace.friction,
        &trace.friction_model,
        &trace.integrator,
    ];
    for s in signals {
        for v in s.iter() {
            for b in v.to_bits().to_le_bytes() {
                h ^= u64::from(b);
                h = h.wrapping_mul(0x0000_0100_0000_01b3);
            }
        }
    }
    h
}

fn factory() -> Pid {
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

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let stage = Stage::als130h();
    let fs = stage.sample_rate;
    let p = PointToPoint::new(5e-3, 1.0, None, None)?;
    let n = ((p.duration() + 1.0) * fs).round() as usize;
    let step = Reference::sample(|t| p.sample(t), 0.0, n, fs, p.duration())?;
    let pid = factory();
    let niasa = Niasa::new(pid, 0.01, 4e6, 0.6, 1.0)?;
    let shaped = Stage {
        friction: Some(Friction::Dahl(Dahl::new(4e6, 0.6, 1.5)?)),
        ..stage
    };
    let lugre = Stage {
        friction: Some(Friction::LuGre(LuGre::new(4e6, 3e3, 20.0, 0.6, 0.8, 1e-3)?)),
        ..stage
    };
    let dither = Controller::Dither(Dither {
        pid,
        amplitude: 0.3,
        frequency_hz: 1000.0,
        off_band: 20e-9,
        off_hold: 0.005,
        fade: 0.0,
    });
    let cases: [(&str, &Stage, Controller); 5] = [
        ("pid_dahl", &stage, Controller::Pid(pid)),
        ("niasa_dahl", &stage, Controller::Niasa(niasa)),
        ("pid_dahl_shape_1.5", &shaped, Controller::Pid(pid)),
        ("niasa_lugre", &lugre, Controller::Niasa(niasa)),
        ("dither_dahl", &stage, dither),
    ];
    for (name, st, c) in cases {
        let trace = simulate(st, &c, &step, 7, &Start::default())?;
        println!("{name} {:016x}", digest(&trace));
    }
    Ok(())
}

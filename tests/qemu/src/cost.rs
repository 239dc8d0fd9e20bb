//! Instructions per update on the Cortex-M4F, counted under QEMU's `-icount shift=0` (one
//! nanosecond of virtual time per instruction) with SysTick on the 25 MHz core clock (40 ns a
//! tick). A run of 100 000 `nop`s calibrates the count (and checks the premise).

use core::fmt::Write;

use cortex_m::peripheral::syst::SystClkSource;
use cortex_m::peripheral::SYST;
use niasa_control::{
    update, ElastoplasticModel, FeedforwardDrive, FrictionFeedforwardParams, GmsModel, Law, Loop,
    LuGreModel, NiasaParams, PidGains, PidParams, Reference, Start,
};

/// Virtual nanoseconds (instructions) per SysTick tick on mps2-an386.
const NS_PER_TICK: u32 = 40;
const N: i64 = 2000;

/// Instructions `f` runs (SysTick counts down; one call stays far below its 24-bit wrap).
fn elapsed(f: impl FnOnce()) -> u32 {
    let t0 = SYST::get_current();
    f();
    let t1 = SYST::get_current();
    (t0.wrapping_sub(t1) & 0x00ff_ffff) * NS_PER_TICK
}

/// The settling-like record of benches/control_cost.c: 40 counts off, decaying, ±2 counts.
fn reading(k: i64, reference: i64, rng: &mut u64) -> i64 {
    *rng ^= *rng << 13;
    *rng ^= *rng >> 7;
    *rng ^= *rng << 17;
    reference - (40 * 4000) / (4000 + k) + (*rng % 5) as i64 - 2
}

/// Instructions per update of `law` over the record, the block loop's `empty` cost removed.
fn per_update<T: niasa_control::Real, L: Law<T>>(law: &L, counts_form: bool, empty: u32) -> u32 {
    let res = 4e-6 / 65536.0;
    let reference = (1e-3 / res) as i64;
    let r = if counts_form {
        Reference::Counts(reference)
    } else {
        Reference::Meters(T::from_f64(reference as f64 * res))
    };
    let Ok(mut s) = law.start(&Start::at_rest(r, reference)) else {
        return 0;
    };
    let mut rng = 88172645463325252u64;
    let mut readings = [0i64; 64];
    let mut total = 0u32;
    let mut sink = T::ZERO;
    for block in 0..N / 64 {
        for (j, c) in readings.iter_mut().enumerate() {
            *c = reading(block * 64 + j as i64, reference, &mut rng);
        }
        total += elapsed(|| {
            for &c in &readings {
                sink = sink + update(law, &mut s, r, c, T::ZERO, T::ZERO);
            }
        });
    }
    core::hint::black_box(sink);
    (total - empty * (N / 64) as u32) / (N / 64 * 64) as u32
}

/// Writes one line per law and precision: instructions per update.
pub fn run<W: Write>(out: &mut W) -> core::fmt::Result {
    let mut p = cortex_m::Peripherals::take().unwrap();
    p.SYST.set_clock_source(SystClkSource::Core);
    p.SYST.set_reload(0x00ff_ffff);
    p.SYST.clear_current();
    p.SYST.enable_counter();
    let nops = elapsed(|| {
        for _ in 0..100 {
            // SAFETY: a thousand `nop`s touch nothing.
            unsafe { core::arch::asm!(".rept 1000", "nop", ".endr") };
        }
    });
    writeln!(
        out,
        "calibration: 100000 nops + loop counted as {nops} instructions"
    )?;
    let empty = elapsed(|| {
        for _ in 0..64 {
            core::hint::black_box(());
        }
    });
    let gains = PidGains {
        kp: 3.2e5,
        ki: 1.1e7,
        kd: 540.0,
        derivative_cutoff: 2100.0,
        kvff: 12.5,
        kaff: 2.35,
    };
    let lp = Loop {
        period: 1.0 / 8000.0,
        force_limit: 12.0,
        resolution: 4e-6 / 65536.0,
    };
    let (Ok(p64), Ok(p32), Ok(n64), Ok(n32)) = (
        PidParams::<f64>::new(&gains, &lp),
        PidParams::<f32>::new(&gains, &lp),
        NiasaParams::<f64>::new(&gains, &lp, 0.01, 8.66e6, 0.64, 1.0),
        NiasaParams::<f32>::new(&gains, &lp, 0.01, 8.66e6, 0.64, 1.0),
    ) else {
        return Err(core::fmt::Error);
    };
    writeln!(
        out,
        "pid f64 (metre reference): {}",
        per_update(&p64, false, empty)
    )?;
    writeln!(
        out,
        "pid f32 (count reference): {}",
        per_update(&p32, true, empty)
    )?;
    writeln!(
        out,
        "niasa f64 (metre reference): {}",
        per_update(&n64, false, empty)
    )?;
    writeln!(
        out,
        "niasa f32 (count reference): {}",
        per_update(&n32, true, empty)
    )?;
    // Friction feedforward of each model in f32 on the measured drive (the settling record:
    // nanometre increments, so the elastoplastic step takes its trapezoidal path).
    let m = FeedforwardDrive::Measured;
    let lugre = LuGreModel {
        sigma0: 8.66e6,
        sigma1: 4e3,
        sigma2: 0.0,
        fc: 0.64,
        fs: 0.8,
        vs: 1e-3,
    };
    let (k, f) = ([3e6, 2e6, 1e6, 5e5], [0.3, 0.2, 0.1, 0.04]);
    let gms = GmsModel {
        sigma1: 300.0,
        sigma2: 0.0,
        vs: 1e-3,
        fs_ratio: 1.3,
        attraction: 600.0,
    };
    let ep = ElastoplasticModel { lugre, z_ba: 3e-8 };
    let laws = [
        (
            "dahl",
            FrictionFeedforwardParams::<f32>::dahl(&gains, &lp, m, 4e6, 0.6, 1.0),
        ),
        (
            "maxwell_slip (4)",
            FrictionFeedforwardParams::maxwell_slip(&gains, &lp, m, &k, &f),
        ),
        (
            "lugre",
            FrictionFeedforwardParams::lugre(&gains, &lp, m, &lugre),
        ),
        (
            "gms (4)",
            FrictionFeedforwardParams::gms(&gains, &lp, m, (&k, &f), &gms),
        ),
        (
            "elastoplastic",
            FrictionFeedforwardParams::elastoplastic(&gains, &lp, m, &ep),
        ),
    ];
    for (name, law) in laws {
        let law = law.map_err(|_| core::fmt::Error)?;
        writeln!(
            out,
            "friction feedforward {name} f32 (count reference): {}",
            per_update(&law, true, empty)
        )?;
    }
    Ok(())
}

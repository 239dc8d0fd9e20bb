//! The same bits on every SIMD path: the exponential's lane form compiled for each path against
//! the scalar `exp`, and batches of chains with each path forced against each chain run alone.
//!
//! The vector code exists only where the compiler vectorises (the test profile builds
//! niasa-core and niasa-control optimised for this reason: see the workspace's Cargo.toml); a
//! path this CPU cannot run is skipped, saying so.

use niasa_core::control::Precision;
use niasa_core::exp::{exp, exp_lanes};
use niasa_core::metrics::MetricSettings;
use niasa_core::simd::{run, selected, set_simd, Kernel, Simd};
use niasa_core::{
    run_chain, run_chains_on, Chain, ChainSettings, ChainStep, Controller, Dahl, Friction, LuGre,
    Niasa, Stage, StepMetrics, StepMove,
};

mod common;
use common::factory;

/// The paths this CPU runs (the others are reported as skipped).
fn paths() -> Vec<Simd> {
    Simd::ALL
        .into_iter()
        .filter(|p| {
            let ok = p.available();
            if !ok {
                eprintln!("skipped: this CPU cannot run the {} path", p.name());
            }
            ok
        })
        .collect()
}

/// `exp_lanes::<W>` over `xs` (whole chunks of `W`), compiled for the path it runs on.
struct ExpLanes<'a, const W: usize>(&'a [f64], &'a mut Vec<f64>);

impl<const W: usize> Kernel for ExpLanes<'_, W> {
    type Output = ();

    #[inline(always)]
    fn run(self) {
        let mut k = 0;
        while k + W <= self.0.len() {
            let mut x = [0.0; W];
            x.copy_from_slice(&self.0[k..k + W]);
            let y = exp_lanes(x);
            self.1.extend_from_slice(&y);
            k += W;
        }
    }
}

/// A deterministic stream of `n` arguments in `[lo, hi)` (splitmix64).
fn arguments(n: usize, lo: f64, hi: f64, seed: u64) -> Vec<f64> {
    let mut s = seed;
    (0..n)
        .map(|_| {
            s = s.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = s;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            z ^= z >> 31;
            lo + (hi - lo) * ((z >> 11) as f64 / (1u64 << 53) as f64)
        })
        .collect()
}

/// Fails if the lane form compiled for any path (AVX2's or AVX-512's gather, the portable
/// path's) differs in one bit from the scalar `exp`, at width 4 or 8: millions of arguments over
/// the models' range (the friction decays' `−rate·h·|v|` down to the underflow, the filter
/// poles near zero), the far-path bound ±708, the specials, with far and near arguments mixed
/// in one vector.
#[test]
fn exp_lanes_equal_the_scalar_on_every_path() {
    let mut xs = arguments(2_000_000, -745.5, 710.0, 1);
    xs.extend(arguments(1_000_000, -40.0, 0.0, 2));
    xs.extend(arguments(500_000, -1e-3, 1e-3, 3));
    for b in [708.0f64, -708.0, 709.78, -745.13] {
        for d in 0..16u64 {
            xs.push(f64::from_bits(b.to_bits() + d));
            xs.push(f64::from_bits(b.to_bits() - d));
        }
    }
    xs.extend([
        0.0,
        -0.0,
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        1e-300,
        -1e300,
        1e300,
    ]);
    xs.truncate(xs.len() / 8 * 8);
    let want: Vec<u64> = xs.iter().map(|&x| exp(x).to_bits()).collect();
    for path in paths() {
        for width in [4, 8] {
            let mut got = Vec::with_capacity(xs.len());
            match width {
                4 => run(path, ExpLanes::<4>(&xs, &mut got)),
                _ => run(path, ExpLanes::<8>(&xs, &mut got)),
            }
            assert_eq!(got.len(), xs.len());
            for (k, (g, w)) in got.iter().zip(&want).enumerate() {
                assert_eq!(
                    g.to_bits(),
                    *w,
                    "{} path, width {width}: exp({:e})",
                    path.name(),
                    xs[k]
                );
            }
        }
    }
}

fn settings() -> ChainSettings {
    ChainSettings {
        step_move: StepMove {
            accel: 10.0,
            vmax: None,
            jerk: None,
            snap: None,
            record: 0.04,
        },
        tolerances: vec![3e-9, 1e-7],
        metrics: MetricSettings {
            in_position_tol: 3e-9,
            in_position_window: 0.01,
        },
        controller_precision: Precision::F64,
    }
}

/// A chain of three steps with the true friction drawn per step (scaled by `k`).
fn chain(stage: &Stage, k: usize) -> Chain {
    let scale = 1.0 + 0.07 * k as f64;
    Chain {
        start: 0.0,
        steps: [2e-3, -1e-3, 1e-6]
            .iter()
            .enumerate()
            .map(|(j, &target)| ChainStep {
                target,
                friction: stage
                    .friction
                    .map(|f| f.scaled(scale, 1.0 / (scale + 0.01 * j as f64)).unwrap()),
                recorded: j > 0,
            })
            .collect(),
    }
}

/// The metrics' bits (NaN for a censored settling time included).
fn bits(m: &[StepMetrics]) -> String {
    format!("{m:?}")
}

/// Fails if any lane of a batch, on any path, differs in one bit from its chain run alone:
/// batches of 1 to 13 chains (groups of 8, the remainder's group of 4, the loops left alone),
/// each chain its own seed and drawn friction, the factory PID and NIASA in one batch, on the
/// Dahl stage (the vector kernel) and on a LuGre stage (no vector kernel: lanes advance one by
/// one inside the path's compiled loop).
#[test]
fn every_lane_of_every_path_equals_the_chain_alone() {
    let pid = Controller::Pid(factory());
    let niasa = Controller::Niasa(Niasa::new(factory(), 0.01, 4e6, 0.6, 1.0).unwrap());
    let dahl = Stage::als130h();
    let lugre = Stage {
        friction: Some(Friction::LuGre(
            LuGre::new(8.66e6, 3948.0, 0.0, 0.64, 0.96, 1e-3).unwrap(),
        )),
        ..Stage::als130h()
    };
    let shaped = Stage {
        friction: Some(Friction::Dahl(Dahl::new(8.66e6, 0.64, 1.5).unwrap())),
        ..Stage::als130h()
    };
    let s = settings();
    for stage in [dahl, lugre, shaped] {
        let chains: Vec<Chain> = (0..13).map(|k| chain(&stage, k)).collect();
        let lanes: Vec<(Controller, &Chain, u64)> = chains
            .iter()
            .enumerate()
            .map(|(k, c)| (if k % 5 == 3 { pid } else { niasa }, c, 1000 + k as u64))
            .collect();
        let alone: Vec<String> = lanes
            .iter()
            .map(|(c, ch, seed)| bits(&run_chain(&stage, &s, c, ch, *seed).unwrap()))
            .collect();
        for path in paths() {
            for n in [1, 4, 5, 8, 12, 13] {
                let got = run_chains_on(path, &stage, &s, &lanes[..n]).unwrap();
                for (k, g) in got.iter().enumerate() {
                    assert_eq!(
                        bits(g),
                        alone[k],
                        "{} path, batch of {n}, lane {k}, friction {:?}",
                        path.name(),
                        stage.friction
                    );
                }
            }
        }
    }
}

/// Fails if forcing a path is not obeyed or not undone, or if a path this CPU cannot run is
/// accepted (it would run the portable code while claiming another).
#[test]
fn forcing_a_path_is_obeyed_and_checked() {
    for p in Simd::ALL {
        match set_simd(Some(p)) {
            Ok(()) => {
                assert!(p.available());
                assert_eq!(selected().unwrap(), p);
            }
            Err(e) => {
                assert!(!p.available());
                assert!(e.to_string().contains(p.name()), "{e}");
            }
        }
    }
    set_simd(None).unwrap();
    if std::env::var_os("NIASA_SIMD").is_none() {
        assert_eq!(selected().unwrap(), Simd::best());
    }
}

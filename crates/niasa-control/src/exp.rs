//! The project's one exponential: the same bits on every CPU.
//!
//! `f64::exp` calls the platform's libm, and glibc picks an FMA or a non-FMA variant by CPU: the
//! same binary then gives results one ulp apart on two machines, and a seed no longer fixes the
//! bits. [`exp`] is written with IEEE additions and multiplications only (Rust never fuses them
//! into an FMA) and one table read, so that the scalar form here and any vector form written from
//! the same steps (a load a lane for the table, a select for the far path) perform the same operations
//! in the same order and round the same way everywhere.
//!
//! The method is the table-driven one of today's C libraries (Tang 1989; Szabolcs Nagy's exp of
//! musl and glibc): with `k = round(x · 128 / ln 2)` (ties to even) and
//! `r = x − k · ln 2 / 128` (Cody–Waite, `|r| ≤ ln 2 / 256`),
//! `e^x = 2^(k div 128) · 2^((k mod 128)/128) · e^r`. The 128 values `2^(j/128)` are held as
//! double-double pairs computed at compile time (`TABLE`), `e^r − 1` is a degree-5 Taylor
//! polynomial (truncation below 6e-19). Below `|x| = 708` the power of two goes into the
//! table value's exponent bits; beyond (and for NaN) a second path clamps the argument and applies
//! it as two exact factors, so that a subnormal result is rounded once. The error is below one ulp against the correctly
//! rounded value (the tests check millions of arguments against an independent double-double
//! reference); its dependency chain is about as short as glibc's (the loop's friction update is
//! latency-bound on it).

/// `ln 2`, high part (fdlibm's, given by its bits): 32 significant bits, so `k · LN2_HI / 128` is
/// exact for `|k| < 2^21`.
const LN2_HI: f64 = f64::from_bits(0x3fe6_2e42_fee0_0000);
/// `ln 2 − LN2_HI` (fdlibm's).
const LN2_LO: f64 = f64::from_bits(0x3dea_39ef_3579_3c76);
/// `ln 2` as a double-double: `LN_2 + LN2_TAIL` to about 107 bits.
const LN2_TAIL: f64 = f64::from_bits(0x3c7a_bc9e_3b39_803f);
/// Table size: `2^(j/N)` for `j = 0 … N − 1`.
const N: usize = 128;
/// `N / ln 2` (an exact power-of-two multiple of `log2 e`).
const N_OVER_LN2: f64 = N as f64 * core::f64::consts::LOG2_E;
/// `1.5 · 2^52`: adding and subtracting it rounds a value below `2^51` to an integer, ties to
/// even, in any IEEE double arithmetic.
const ROUNDER: f64 = 6_755_399_441_055_744.0;
/// Taylor coefficients of `e^r − 1` beyond `r + r²/2`.
const C3: f64 = 1.0 / 6.0;
const C4: f64 = 1.0 / 24.0;
const C5: f64 = 1.0 / 120.0;
/// Arguments are clamped to `[X_MIN, X_MAX]` before the reduction: beyond them the result is
/// `0` or `+∞` anyway, and the clamp keeps `k` within the range of the two-step scale.
const X_MIN: f64 = -746.0;
const X_MAX: f64 = 710.0;

/// `(hi, lo)` with `hi + lo = a + b` exactly (Knuth's two-sum).
const fn two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    let bb = s - a;
    (s, (a - (s - bb)) + (b - bb))
}

/// `(hi, lo)` with `hi + lo = a · b` exactly (Dekker's product, no FMA: usable in `const`).
const fn two_prod(a: f64, b: f64) -> (f64, f64) {
    const SPLIT: f64 = 134_217_729.0; // 2^27 + 1
    let p = a * b;
    let (ca, cb) = (SPLIT * a, SPLIT * b);
    let (ah, bh) = (ca - (ca - a), cb - (cb - b));
    let (al, bl) = (a - ah, b - bh);
    (p, ((ah * bh - p) + ah * bl + al * bh) + al * bl)
}

/// Double-double product (relative error near 2^-104).
const fn dd_mul(a: (f64, f64), b: (f64, f64)) -> (f64, f64) {
    let (p, e) = two_prod(a.0, b.0);
    two_sum(p, e + (a.0 * b.1 + a.1 * b.0))
}

/// Double-double sum.
const fn dd_add(a: (f64, f64), b: (f64, f64)) -> (f64, f64) {
    let (s, e) = two_sum(a.0, b.0);
    two_sum(s, e + (a.1 + b.1))
}

/// Double-double quotient by a small integer `n`.
const fn dd_div(a: (f64, f64), n: f64) -> (f64, f64) {
    let q = a.0 / n;
    let (p, e) = two_prod(q, n);
    two_sum(q, (((a.0 - p) - e) + a.1) / n)
}

/// `2^(j/N)` as `[hi, lo / hi]` from a double-double `hi + lo`, `j = 0 … N − 1`: `2^(1/N) = e^(ln 2 / N)` by a
/// 16-term Taylor series in double-double (the last term below 1e-50), then successive products
/// (accumulated error below 1e-29, far under the 1.1e-16 of an ulp).
const TABLE: [[f64; 2]; N] = {
    let r = (core::f64::consts::LN_2 / N as f64, LN2_TAIL / N as f64);
    let mut step = (1.0, 0.0);
    let mut term = (1.0, 0.0);
    let mut n = 1;
    while n <= 16 {
        term = dd_div(dd_mul(term, r), n as f64);
        step = dd_add(step, term);
        n += 1;
    }
    let mut table = [[1.0, 0.0]; N];
    let mut power = (1.0, 0.0);
    let mut j = 1;
    while j < N {
        power = dd_mul(power, step);
        // The tail relative to the head: `s · (1 + t_rel)` is the entry times `2^(k div N)`.
        table[j] = [power.0, power.1 / power.0];
        j += 1;
    }
    table
};

/// `2^k` for `−1022 ≤ k ≤ 1023`, built from its bits.
#[inline(always)]
fn pow2(k: i64) -> f64 {
    f64::from_bits(((k + 1023) as u64) << 52)
}

/// The reduction shared by both paths: `k` and `r` with `x = k · ln 2 / N + r`.
#[inline(always)]
fn reduce(x: f64) -> (i64, f64) {
    let kd = (x * N_OVER_LN2 + ROUNDER) - ROUNDER;
    // Exact: `kd · LN2_HI / N` has at most 50 significant bits, and it is within a factor of
    // two of `x` (Sterbenz).
    let r = (x - kd * (LN2_HI / N as f64)) - kd * (LN2_LO / N as f64);
    (kd as i64, r)
}

/// `r² · (e^r − 1 − r) / r²`, the polynomial beyond `r` (Estrin's scheme: a short chain).
#[inline(always)]
fn beyond_linear(r: f64) -> f64 {
    let r2 = r * r;
    r2 * ((0.5 + r * C3) + r2 * (C4 + r * C5))
}

/// `e^x`, the same bits on every CPU; below one ulp from the correctly rounded value.
///
/// `NaN` gives `NaN`, `+∞` gives `+∞`, `−∞` gives `0`; results beyond the double range overflow
/// to `+∞` or underflow (through the subnormals) to `0`.
#[inline(always)]
pub fn exp(x: f64) -> f64 {
    // |x| < 708: the result and 2^(k div N) are normal, so the scale is built from the bits
    // (NaN fails the test and takes the far path too).
    let near = x.abs() < 708.0;
    if !near {
        return exp_far(x);
    }
    let (k, r) = reduce(x);
    let [t_hi, t_rel] = TABLE[(k & (N as i64 - 1)) as usize];
    // s = 2^(k div N) · 2^((k mod N)/N), exact: the power of two added to t_hi's exponent.
    let s = f64::from_bits((t_hi.to_bits() as i64).wrapping_add((k >> 7) << 52) as u64);
    s + s * ((t_rel + r) + beyond_linear(r))
}

/// `e^x` for `|x| ≥ 708` and NaN: the argument clamped, the scale applied as two exact factors
/// (`y · 2^e1` is normal, the second product rounds once: a subnormal result is rounded once).
#[inline(never)]
fn exp_far(x: f64) -> f64 {
    if x.is_nan() {
        return x;
    }
    let (k, r) = reduce(x.clamp(X_MIN, X_MAX));
    let [t_hi, t_rel] = TABLE[(k & (N as i64 - 1)) as usize];
    let y = t_hi + t_hi * ((t_rel + r) + beyond_linear(r));
    let e = k >> 7;
    let e1 = e >> 1;
    y * pow2(e1) * pow2(e - e1)
}

/// [`exp`] of four lanes with AVX2: the same IEEE operations in the same order on each lane,
/// so each lane's result is [`exp`]'s, bit for bit. The integer `k` is read from the bits of
/// the rounded `x · N / ln 2 + ROUNDER` (the same value as `kd as i64`), the table by one load
/// a lane (`table_pairs`),
/// and `(k div N) · 2^52` as `(k − k mod N) · 2^45` (the same bits: AVX2 has no 64-bit
/// arithmetic shift). A lane at `|x| ≥ 708` or NaN sends all four to the scalar [`exp`].
///
/// Call it from a function compiled with AVX2 (`#[target_feature(enable = "avx2")]`): it is
/// `#[inline(always)]` without a target feature of its own (a function with one is inlined
/// only when the compiler judges it cheap, and a call per substep costs a tenth of the loop),
/// so that its intrinsics are compiled into the caller with the caller's AVX2.
///
/// # Safety
/// The CPU must have AVX2.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
pub unsafe fn exp_avx2(x: core::arch::x86_64::__m256d) -> core::arch::x86_64::__m256d {
    use core::arch::x86_64::*;
    let abs = _mm256_andnot_pd(_mm256_set1_pd(-0.0), x);
    let near = _mm256_cmp_pd::<_CMP_LT_OQ>(abs, _mm256_set1_pd(708.0));
    if _mm256_movemask_pd(near) != 0b1111 {
        let mut lanes = [0.0; 4];
        // SAFETY: `lanes` holds four doubles; the store and load need no alignment.
        unsafe {
            _mm256_storeu_pd(lanes.as_mut_ptr(), x);
            for l in lanes.iter_mut() {
                *l = exp(*l);
            }
            return _mm256_loadu_pd(lanes.as_ptr());
        }
    }
    let rounder = _mm256_set1_pd(ROUNDER);
    let t = _mm256_add_pd(_mm256_mul_pd(x, _mm256_set1_pd(N_OVER_LN2)), rounder);
    let kd = _mm256_sub_pd(t, rounder);
    let r = _mm256_sub_pd(
        _mm256_sub_pd(x, _mm256_mul_pd(kd, _mm256_set1_pd(LN2_HI / N as f64))),
        _mm256_mul_pd(kd, _mm256_set1_pd(LN2_LO / N as f64)),
    );
    let k = _mm256_sub_epi64(
        _mm256_castpd_si256(t),
        _mm256_set1_epi64x(ROUNDER.to_bits() as i64),
    );
    let j = _mm256_and_si256(k, _mm256_set1_epi64x(N as i64 - 1));
    let (t_hi, t_rel) = table_pairs(j);
    let scale = _mm256_slli_epi64::<45>(_mm256_sub_epi64(k, j));
    let s = _mm256_castsi256_pd(_mm256_add_epi64(_mm256_castpd_si256(t_hi), scale));
    let r2 = _mm256_mul_pd(r, r);
    let beyond = _mm256_mul_pd(
        r2,
        _mm256_add_pd(
            _mm256_add_pd(_mm256_set1_pd(0.5), _mm256_mul_pd(r, _mm256_set1_pd(C3))),
            _mm256_mul_pd(
                r2,
                _mm256_add_pd(_mm256_set1_pd(C4), _mm256_mul_pd(r, _mm256_set1_pd(C5))),
            ),
        ),
    );
    _mm256_add_pd(
        s,
        _mm256_mul_pd(s, _mm256_add_pd(_mm256_add_pd(t_rel, r), beyond)),
    )
}

/// `(TABLE[j[l]][0], TABLE[j[l]][1])` of the four lanes of `j` (each in `[0, N)`): each pair
/// one 128-bit load, the four paired up by unpacking: the same values as two `vgatherqpd`
/// gathers, which are slow on the AMD Zen 3 this project measures on (eight independent
/// chains, `cargo bench --bench loop -- exp_lanes`, `avx2/8`: 312 M lane-exponentials/s with
/// the gathers, 404 with these loads, back to back). The mask keeps the index in the table
/// (it is already) so that no bounds check is compiled.
///
/// # Safety
/// The CPU must have AVX2.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn table_pairs(
    j: core::arch::x86_64::__m256i,
) -> (core::arch::x86_64::__m256d, core::arch::x86_64::__m256d) {
    use core::arch::x86_64::*;
    let mut at = [0u64; 4];
    // SAFETY: `at` holds four 64-bit words; the store needs no alignment.
    unsafe { _mm256_storeu_si256(at.as_mut_ptr().cast(), j) };
    let pair = |l: usize| {
        let [hi, rel] = &TABLE[at[l] as usize & (N - 1)];
        _mm_set_pd(*rel, *hi)
    };
    let (p0, p1, p2, p3) = (pair(0), pair(1), pair(2), pair(3));
    (
        _mm256_set_m128d(_mm_unpacklo_pd(p2, p3), _mm_unpacklo_pd(p0, p1)),
        _mm256_set_m128d(_mm_unpackhi_pd(p2, p3), _mm_unpackhi_pd(p0, p1)),
    )
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;

    /// A double-double number `hi + lo`, `|lo| ≤ ulp(hi) / 2`.
    #[derive(Clone, Copy)]
    struct Dd(f64, f64);

    fn two_sum(a: f64, b: f64) -> Dd {
        let s = a + b;
        let bb = s - a;
        Dd(s, (a - (s - bb)) + (b - bb))
    }

    fn two_prod(a: f64, b: f64) -> Dd {
        let p = a * b;
        Dd(p, a.mul_add(b, -p))
    }

    fn add(a: Dd, b: Dd) -> Dd {
        let s = two_sum(a.0, b.0);
        let e = s.1 + a.1 + b.1;
        two_sum(s.0, e)
    }

    fn mul(a: Dd, b: Dd) -> Dd {
        let p = two_prod(a.0, b.0);
        two_sum(p.0, p.1 + a.0 * b.1 + a.1 * b.0)
    }

    /// `ln 2` to about 107 bits (hi, lo).
    const LN2_DD: Dd = Dd(
        std::f64::consts::LN_2,
        f64::from_bits(0x3c7a_bc9e_3b39_803f),
    );

    /// An independent reference: `e^x` in double-double (relative error near 1e-30), by a
    /// reduction `x = k·ln 2 + 256·r'`, a 30-term Taylor series of `e^r'` and eight squarings.
    fn exp_reference(x: f64) -> f64 {
        let k = (x / LN2_DD.0).round();
        let r = add(Dd(x, 0.0), mul(Dd(-k, 0.0), LN2_DD));
        let r = Dd(r.0 / 256.0, r.1 / 256.0);
        let mut term = Dd(1.0, 0.0);
        let mut sum = Dd(1.0, 0.0);
        for n in 1..30 {
            term = mul(term, r);
            term = Dd(term.0 / n as f64, term.1 / n as f64);
            // `term / n` in double precision loses ~1e-16 relative of a term below r^n/n!; the
            // terms that matter (n ≤ 2) divide by 1 or 2 exactly.
            sum = add(sum, term);
        }
        for _ in 0..8 {
            sum = mul(sum, sum);
        }
        // Scale by 2^k in two exact steps, then round the double-double once.
        let k = k as i64;
        let k1 = k >> 1;
        let s1 = pow2(k1);
        let s2 = pow2(k - k1);
        let v = Dd(sum.0 * s1, sum.1 * s1);
        v.0 * s2 + v.1 * s2
    }

    /// Distance in ulps between two finite positive doubles.
    fn ulps(a: f64, b: f64) -> u64 {
        a.to_bits().abs_diff(b.to_bits())
    }

    /// A deterministic stream of arguments in `[lo, hi)` (splitmix64).
    fn arguments(n: usize, lo: f64, hi: f64, seed: u64) -> impl Iterator<Item = f64> {
        let mut s = seed;
        (0..n).map(move |_| {
            s = s.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = s;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            z ^= z >> 31;
            lo + (hi - lo) * ((z >> 11) as f64 / (1u64 << 53) as f64)
        })
    }

    /// Fails if the kernel is more than one ulp from the correctly rounded value anywhere in
    /// the models' range (friction decays `−rate·|dx|` and Stribeck `−r²` down to the underflow,
    /// filter poles `−2πf·h` near zero, the few positive arguments of the linear analysis).
    #[test]
    fn within_one_ulp_over_millions_of_arguments() {
        let ranges = [
            (-745.0, 709.7, 1_000_000),
            (-40.0, 0.0, 1_000_000),
            (-1e-3, 1e-3, 500_000),
            (-708.5, -700.0, 200_000),
        ];
        let mut worst = 0;
        for (i, &(lo, hi, n)) in ranges.iter().enumerate() {
            for x in arguments(n, lo, hi, i as u64 + 1) {
                let (got, want) = (exp(x), exp_reference(x));
                let d = ulps(got, want);
                assert!(d <= 1, "exp({x:e}) = {got:e}, reference {want:e}: {d} ulp");
                worst = worst.max(d);
            }
        }
        assert!(worst <= 1);
    }

    /// Fails if the reference itself is wrong (it would make the test above vacuous): it must
    /// agree with the platform's exp to one ulp and give e exactly rounded.
    #[test]
    fn reference_agrees_with_the_platform() {
        assert_eq!(exp_reference(1.0), std::f64::consts::E);
        for x in arguments(10_000, -700.0, 700.0, 99) {
            assert!(ulps(exp_reference(x), x.exp()) <= 1, "{x}");
        }
    }

    /// Fails if the compile-time table is wrong (a bad double-double step or index): each entry
    /// must round to the platform's `2^(j/128)` within one ulp, carry a tail below half an ulp,
    /// and `2^(64/128)` must square to 2 within 1e-28 (64 double-double products).
    #[test]
    fn table_holds_the_powers_of_two() {
        for (j, &[hi, rel]) in TABLE.iter().enumerate() {
            let want = 2f64.powf(j as f64 / N as f64);
            assert!(ulps(hi, want) <= 1, "{j}: {hi:e} vs {want:e}");
            assert!(rel.abs() <= f64::EPSILON / 2.0, "{j}");
        }
        let [hi, rel] = TABLE[64];
        let lo = hi * rel;
        let sq = dd_mul((hi, lo), (hi, lo));
        assert!(((sq.0 - 2.0) + sq.1).abs() < 1e-28, "{sq:?}");
    }

    /// Fails if the special values or the range ends are mishandled (NaN swallowed by the clamp,
    /// an overflow that wraps, a subnormal rounded twice or flushed).
    #[test]
    fn special_values_and_range_ends() {
        assert!(exp(f64::NAN).is_nan());
        assert_eq!(exp(f64::INFINITY), f64::INFINITY);
        assert_eq!(exp(f64::NEG_INFINITY), 0.0);
        assert_eq!(exp(0.0), 1.0);
        assert_eq!(exp(-0.0), 1.0);
        assert_eq!(exp(709.8), f64::INFINITY);
        assert_eq!(exp(1e300), f64::INFINITY);
        assert_eq!(exp(-746.0), 0.0);
        assert_eq!(exp(-1e300), 0.0);
        assert!(exp(709.78) < f64::INFINITY);
        // Subnormal results: within one ulp of the platform (which rounds once).
        for x in [-708.5, -720.0, -740.0, -744.4] {
            let (a, b) = (exp(x), x.exp());
            assert!(
                a > 0.0 && a < f64::MIN_POSITIVE && ulps(a, b) <= 1,
                "{x}: {a:e} {b:e}"
            );
        }
        assert_eq!(exp(1e-300), 1.0);
    }

    /// Fails if the AVX2 form differs from the scalar form in any bit on any lane: 4 million
    /// arguments over the models' range (`−800 … 1`, each lane its own stream, one near zero), the far path
    /// (a lane beyond ±708 among near ones), the reduction's ties and the specials.
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn avx2_lanes_equal_the_scalar_bits() {
        use core::arch::x86_64::*;
        if !std::arch::is_x86_feature_detected!("avx2") {
            std::eprintln!("no AVX2 on this CPU: nothing to compare");
            return;
        }
        let check = |x: [f64; 4]| {
            let mut got = [0.0; 4];
            // SAFETY: AVX2 is present (checked above); the arrays hold four doubles.
            unsafe { _mm256_storeu_pd(got.as_mut_ptr(), exp_avx2(_mm256_loadu_pd(x.as_ptr()))) };
            for l in 0..4 {
                assert_eq!(got[l].to_bits(), exp(x[l]).to_bits(), "lane {l} of {x:?}");
            }
        };
        let mut lanes = [
            arguments(1_000_000, -800.0, 1.0, 11),
            arguments(1_000_000, -800.0, 1.0, 12),
            arguments(1_000_000, -800.0, 1.0, 13),
            arguments(1_000_000, -1e-300, 1e-300, 14),
        ];
        for _ in 0..1_000_000 {
            check(lanes.each_mut().map(|a| a.next().unwrap()));
        }
        let ln2_n = core::f64::consts::LN_2 / N as f64;
        for k in -5000..5000 {
            let tie = (k as f64 + 0.5) * ln2_n;
            check([tie, -tie, f64::from_bits(tie.to_bits() + 1), -0.0]);
        }
        for far in [
            708.0,
            -708.0,
            709.9,
            -745.2,
            -746.5,
            1e308,
            f64::NAN,
            f64::INFINITY,
        ] {
            check([far, -1.0, 0.0, f64::NEG_INFINITY]);
            check([-0.5, far, -1e-9, 2.0]);
        }
    }
}

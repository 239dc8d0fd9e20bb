//! The loop's noise streams: one xoshiro256++ generator per loop (the words and the seeding of
//! `rand_xoshiro`'s `Xoshiro256PlusPlus`: SplitMix64 from the seed), drawn through
//! `rand_distr`'s ziggurat `StandardNormal`; and the draws of four streams at once
//! ([`normals_four`]), on the AVX2 path with the ziggurat's common case (≈ 98.8 % of draws) in
//! one register and the rest redrawn by the scalar sampler from the lane's saved state — every
//! lane's draws bit for bit those of its stream alone.

use rand::rand_core::{impls, RngCore, SeedableRng};
use rand_distr::{Distribution, StandardNormal};
use rand_xoshiro::SplitMix64;

use crate::simd::Simd;

/// One noise stream: xoshiro256++ state words.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct NoiseRng {
    s: [u64; 4],
}

impl NoiseRng {
    /// The stream of `seed`: `Xoshiro256PlusPlus::seed_from_u64(seed)`'s state.
    pub(crate) fn seed_from_u64(seed: u64) -> Self {
        let mut split = SplitMix64::seed_from_u64(seed);
        let s = [(); 4].map(|_| split.next_u64());
        if s == [0; 4] {
            // rand_xoshiro's rule for an all-zero seed (never met from SplitMix64 in practice).
            return Self::seed_from_u64(0);
        }
        Self { s }
    }

    /// One standard-normal draw.
    #[inline(always)]
    pub(crate) fn normal(&mut self) -> f64 {
        StandardNormal.sample(self)
    }
}

impl RngCore for NoiseRng {
    #[inline(always)]
    fn next_u32(&mut self) -> u32 {
        (self.next_u64() >> 32) as u32
    }

    #[inline(always)]
    fn next_u64(&mut self) -> u64 {
        let s = &mut self.s;
        let result = s[0].wrapping_add(s[3]).rotate_left(23).wrapping_add(s[0]);
        let t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(45);
        result
    }

    fn fill_bytes(&mut self, dest: &mut [u8]) {
        impls::fill_bytes_via_next(self, dest);
    }
}

/// The next `draws` (at most 2) standard-normal draws of each of four streams: `out[d][l]` is
/// lane `l`'s draw `d`, bit for bit [`NoiseRng::normal`] on that stream alone, on every path.
#[inline(always)]
pub(crate) fn normals_four(rngs: [&mut NoiseRng; 4], draws: usize, simd: Simd) -> [[f64; 4]; 2] {
    debug_assert!(draws <= 2);
    #[cfg(target_arch = "x86_64")]
    if simd == Simd::Avx2 {
        // SAFETY: the path is chosen only where the CPU has AVX2 (`Simd::available`).
        return unsafe { normals_four_avx2(rngs, draws) };
    }
    let _ = simd;
    let mut out = [[0.0; 4]; 2];
    for (l, rng) in rngs.into_iter().enumerate() {
        for row in out.iter_mut().take(draws) {
            row[l] = rng.normal();
        }
    }
    out
}

/// [`normals_four`] on AVX2: the four streams' words loaded into [`FourStreams`], drawn
/// from together, stored back.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn normals_four_avx2(rngs: [&mut NoiseRng; 4], draws: usize) -> [[f64; 4]; 2] {
    use core::arch::x86_64::_mm256_storeu_pd;
    let [a, b, c, d] = rngs;
    let mut streams = FourStreams::load([&*a, &*b, &*c, &*d]);
    let mut out = [[0.0; 4]; 2];
    for row in out.iter_mut().take(draws) {
        // SAFETY: `row` holds four doubles; the store needs no alignment.
        unsafe { _mm256_storeu_pd(row.as_mut_ptr(), streams.normal()) };
    }
    streams.store([a, b, c, d]);
    out
}

/// Four noise streams' xoshiro256++ words in four AVX2 registers (element `l` of word `w`:
/// stream `l`'s `s[w]`), drawn from together ([`FourStreams::normal`]): the lock-step lanes
/// keep their streams so for as long as they run side by side.
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy)]
pub(crate) struct FourStreams {
    s: [core::arch::x86_64::__m256i; 4],
}

#[cfg(target_arch = "x86_64")]
impl FourStreams {
    /// The words of `rngs` (stream `l` in element `l`).
    #[target_feature(enable = "avx2")]
    pub(crate) fn load(rngs: [&NoiseRng; 4]) -> Self {
        use core::arch::x86_64::_mm256_set_epi64x;
        Self {
            s: [0, 1, 2, 3].map(|w| {
                _mm256_set_epi64x(
                    rngs[3].s[w] as i64,
                    rngs[2].s[w] as i64,
                    rngs[1].s[w] as i64,
                    rngs[0].s[w] as i64,
                )
            }),
        }
    }

    /// Each stream's words, by stream: `[l][w]`.
    #[target_feature(enable = "avx2")]
    fn words(&self) -> [[u64; 4]; 4] {
        use core::arch::x86_64::_mm256_storeu_si256;
        let mut by_word = [[0u64; 4]; 4];
        for (w, word) in self.s.iter().enumerate() {
            // SAFETY: `by_word[w]` holds four 64-bit words; the store needs no alignment.
            unsafe { _mm256_storeu_si256(by_word[w].as_mut_ptr().cast(), *word) };
        }
        core::array::from_fn(|l| core::array::from_fn(|w| by_word[w][l]))
    }

    /// Stores the words back into `rngs`.
    #[target_feature(enable = "avx2")]
    pub(crate) fn store(&self, rngs: [&mut NoiseRng; 4]) {
        for (rng, words) in rngs.into_iter().zip(self.words()) {
            rng.s = words;
        }
    }

    /// One standard-normal draw of each stream, element `l` bit for bit [`NoiseRng::normal`]
    /// on stream `l` alone: the xoshiro256++ step and the ziggurat's first test (`|u x[i]| <
    /// x[i+1]`, with `u` from the draw's top 52 bits in `[-1, 1)` and `i` its low byte) four
    /// lanes at once, each lane's table pair `(x[i], x[i+1])` by one 128-bit load; a lane
    /// that fails the test gets its words back and the scalar sampler draws again from them
    /// (the same first word, then the sampler's own rejection path).
    ///
    /// # Safety
    /// The CPU must have AVX2 (inlined into its caller's AVX2 code).
    #[inline(always)]
    pub(crate) unsafe fn normal(&mut self) -> core::arch::x86_64::__m256d {
        use core::arch::x86_64::*;
        let s = &mut self.s;
        let saved = *s;
        let sum = _mm256_add_epi64(s[0], s[3]);
        let rotated = _mm256_or_si256(_mm256_slli_epi64::<23>(sum), _mm256_srli_epi64::<41>(sum));
        let bits = _mm256_add_epi64(rotated, s[0]);
        let t = _mm256_slli_epi64::<17>(s[1]);
        s[2] = _mm256_xor_si256(s[2], s[0]);
        s[3] = _mm256_xor_si256(s[3], s[1]);
        s[1] = _mm256_xor_si256(s[1], s[2]);
        s[0] = _mm256_xor_si256(s[0], s[3]);
        s[2] = _mm256_xor_si256(s[2], t);
        s[3] = _mm256_or_si256(_mm256_slli_epi64::<45>(s[3]), _mm256_srli_epi64::<19>(s[3]));
        let mut at = [0u64; 4];
        // SAFETY: `at` holds four 64-bit words; the store needs no alignment.
        unsafe { _mm256_storeu_si256(at.as_mut_ptr().cast(), bits) };
        // Lane l's `(x[i], x[i+1])`, `i` its low byte (so `i + 1 <= 256`, inside the table).
        let pair = |l: usize| {
            let i = (at[l] & 0xff) as usize;
            let [lo, hi] = [ZIG_NORM_X[i], ZIG_NORM_X[i + 1]];
            _mm_set_pd(hi, lo)
        };
        let (p0, p1, p2, p3) = (pair(0), pair(1), pair(2), pair(3));
        let xi = _mm256_set_m128d(_mm_unpacklo_pd(p2, p3), _mm_unpacklo_pd(p0, p1));
        let xi1 = _mm256_set_m128d(_mm_unpackhi_pd(p2, p3), _mm_unpackhi_pd(p0, p1));
        let exponent = _mm256_set1_epi64x((1024i64) << 52);
        let u = _mm256_sub_pd(
            _mm256_castsi256_pd(_mm256_or_si256(_mm256_srli_epi64::<12>(bits), exponent)),
            _mm256_set1_pd(3.0),
        );
        let x = _mm256_mul_pd(u, xi);
        let ax = _mm256_andnot_pd(_mm256_set1_pd(-0.0), x);
        let accepted = _mm256_movemask_pd(_mm256_cmp_pd::<_CMP_LT_OQ>(ax, xi1));
        if accepted == 0b1111 {
            return x;
        }
        self.redraw(saved, x, accepted)
    }

    /// The draw `x` with the lanes not in the mask `accepted` drawn again by the scalar
    /// sampler from their words `saved` (before the draw); the streams move on accordingly.
    #[target_feature(enable = "avx2")]
    #[inline(never)]
    fn redraw(
        &mut self,
        saved: [core::arch::x86_64::__m256i; 4],
        x: core::arch::x86_64::__m256d,
        accepted: i32,
    ) -> core::arch::x86_64::__m256d {
        use core::arch::x86_64::{_mm256_loadu_pd, _mm256_storeu_pd};
        let mut row = [0.0; 4];
        // SAFETY: `row` holds four doubles; the store needs no alignment.
        unsafe { _mm256_storeu_pd(row.as_mut_ptr(), x) };
        let before = Self { s: saved }.words();
        let mut rngs = self.words().map(|s| NoiseRng { s });
        for l in (0..4).filter(|l| accepted & (1 << l) == 0) {
            rngs[l].s = before[l];
            row[l] = rngs[l].normal();
        }
        let [a, b, c, d] = &rngs;
        *self = Self::load([a, b, c, d]);
        // SAFETY: `row` holds four doubles; the load needs no alignment.
        unsafe { _mm256_loadu_pd(row.as_ptr()) }
    }
}

/// `rand_distr` 0.5's ziggurat table of the standard normal, `x[i]` (`ZIG_NORM_X`, MIT or
/// Apache-2.0, the Rand project; autogenerated there by `ziggurat_tables.py`): the vector
/// path's first test reads it; the tests check that every draw equals the crate's sampler's.
#[cfg(target_arch = "x86_64")]
#[rustfmt::skip]
#[allow(clippy::excessive_precision)] // the crate's literals, as written there
static ZIG_NORM_X: [f64; 257] =
    [3.910757959537090045, 3.654152885361008796, 3.449278298560964462, 3.320244733839166074,
     3.224575052047029100, 3.147889289517149969, 3.083526132001233044, 3.027837791768635434,
     2.978603279880844834, 2.934366867207854224, 2.894121053612348060, 2.857138730872132548,
     2.822877396825325125, 2.790921174000785765, 2.760944005278822555, 2.732685359042827056,
     2.705933656121858100, 2.680514643284522158, 2.656283037575502437, 2.633116393630324570,
     2.610910518487548515, 2.589575986706995181, 2.569035452680536569, 2.549221550323460761,
     2.530075232158516929, 2.511544441625342294, 2.493583041269680667, 2.476149939669143318,
     2.459208374333311298, 2.442725318198956774, 2.426670984935725972, 2.411018413899685520,
     2.395743119780480601, 2.380822795170626005, 2.366237056715818632, 2.351967227377659952,
     2.337996148795031370, 2.324308018869623016, 2.310888250599850036, 2.297723348901329565,
     2.284800802722946056, 2.272108990226823888, 2.259637095172217780, 2.247375032945807760,
     2.235313384928327984, 2.223443340090905718, 2.211756642882544366, 2.200245546609647995,
     2.188902771624720689, 2.177721467738641614, 2.166695180352645966, 2.155817819875063268,
     2.145083634046203613, 2.134487182844320152, 2.124023315687815661, 2.113687150684933957,
     2.103474055713146829, 2.093379631137050279, 2.083399693996551783, 2.073530263516978778,
     2.063767547809956415, 2.054107931648864849, 2.044547965215732788, 2.035084353727808715,
     2.025713947862032960, 2.016433734904371722, 2.007240830558684852, 1.998132471356564244,
     1.989106007615571325, 1.980158896898598364, 1.971288697931769640, 1.962493064942461896,
     1.953769742382734043, 1.945116560006753925, 1.936531428273758904, 1.928012334050718257,
     1.919557336591228847, 1.911164563769282232, 1.902832208548446369, 1.894558525668710081,
     1.886341828534776388, 1.878180486290977669, 1.870072921069236838, 1.862017605397632281,
     1.854013059758148119, 1.846057850283119750, 1.838150586580728607, 1.830289919680666566,
     1.822474540091783224, 1.814703175964167636, 1.806974591348693426, 1.799287584547580199,
     1.791640986550010028, 1.784033659547276329, 1.776464495522344977, 1.768932414909077933,
     1.761436365316706665, 1.753975320315455111, 1.746548278279492994, 1.739154261283669012,
     1.731792314050707216, 1.724461502945775715, 1.717160915015540690, 1.709889657069006086,
     1.702646854797613907, 1.695431651932238548, 1.688243209434858727, 1.681080704722823338,
     1.673943330923760353, 1.666830296159286684, 1.659740822855789499, 1.652674147080648526,
     1.645629517902360339, 1.638606196773111146, 1.631603456932422036, 1.624620582830568427,
     1.617656869570534228, 1.610711622367333673, 1.603784156023583041, 1.596873794420261339,
     1.589979870021648534, 1.583101723393471438, 1.576238702733332886, 1.569390163412534456,
     1.562555467528439657, 1.555733983466554893, 1.548925085471535512, 1.542128153226347553,
     1.535342571438843118, 1.528567729435024614, 1.521803020758293101, 1.515047842773992404,
     1.508301596278571965, 1.501563685112706548, 1.494833515777718391, 1.488110497054654369,
     1.481394039625375747, 1.474683555695025516, 1.467978458615230908, 1.461278162507407830,
     1.454582081885523293, 1.447889631277669675, 1.441200224845798017, 1.434513276002946425,
     1.427828197027290358, 1.421144398672323117, 1.414461289772464658, 1.407778276843371534,
     1.401094763676202559, 1.394410150925071257, 1.387723835686884621, 1.381035211072741964,
     1.374343665770030531, 1.367648583594317957, 1.360949343030101844, 1.354245316759430606,
     1.347535871177359290, 1.340820365893152122, 1.334098153216083604, 1.327368577624624679,
     1.320630975217730096, 1.313884673146868964, 1.307128989027353860, 1.300363230327433728,
     1.293586693733517645, 1.286798664489786415, 1.279998415710333237, 1.273185207661843732,
     1.266358287014688333, 1.259516886060144225, 1.252660221891297887, 1.245787495544997903,
     1.238897891102027415, 1.231990574742445110, 1.225064693752808020, 1.218119375481726552,
     1.211153726239911244, 1.204166830140560140, 1.197157747875585931, 1.190125515422801650,
     1.183069142678760732, 1.175987612011489825, 1.168879876726833800, 1.161744859441574240,
     1.154581450355851802, 1.147388505416733873, 1.140164844363995789, 1.132909248648336975,
     1.125620459211294389, 1.118297174115062909, 1.110938046009249502, 1.103541679420268151,
     1.096106627847603487, 1.088631390649514197, 1.081114409698889389, 1.073554065787871714,
     1.065948674757506653, 1.058296483326006454, 1.050595664586207123, 1.042844313139370538,
     1.035040439828605274, 1.027181966030751292, 1.019266717460529215, 1.011292417434978441,
     1.003256679539591412, 0.995156999629943084, 0.986990747093846266, 0.978755155288937750,
     0.970447311058864615, 0.962064143217605250, 0.953602409875572654, 0.945058684462571130,
     0.936429340280896860, 0.927710533396234771, 0.918898183643734989, 0.909987953490768997,
     0.900975224455174528, 0.891855070726792376, 0.882622229578910122, 0.873271068082494550,
     0.863795545546826915, 0.854189171001560554, 0.844444954902423661, 0.834555354079518752,
     0.824512208745288633, 0.814306670128064347, 0.803929116982664893, 0.793369058833152785,
     0.782615023299588763, 0.771654424216739354, 0.760473406422083165, 0.749056662009581653,
     0.737387211425838629, 0.725446140901303549, 0.713212285182022732, 0.700661841097584448,
     0.687767892786257717, 0.674499822827436479, 0.660822574234205984, 0.646695714884388928,
     0.632072236375024632, 0.616896989996235545, 0.601104617743940417, 0.584616766093722262,
     0.567338257040473026, 0.549151702313026790, 0.529909720646495108, 0.509423329585933393,
     0.487443966121754335, 0.463634336771763245, 0.437518402186662658, 0.408389134588000746,
     0.375121332850465727, 0.335737519180459465, 0.286174591747260509, 0.215241895913273806,
     0.000000000000000000];

#[cfg(test)]
mod tests {
    use super::*;
    use rand_xoshiro::Xoshiro256PlusPlus;

    /// Fails if the stream is not `Xoshiro256PlusPlus::seed_from_u64`'s, word for word (the
    /// loop's noise since the first golden digests), for seeds near 0 and far.
    #[test]
    fn streams_are_rand_xoshiro_s() {
        for seed in (0..200u64).chain([u64::MAX, 1 << 63, 0x9e37_79b9_7f4a_7c15]) {
            let (mut ours, mut theirs) = (
                NoiseRng::seed_from_u64(seed),
                Xoshiro256PlusPlus::seed_from_u64(seed),
            );
            for _ in 0..1000 {
                assert_eq!(ours.next_u64(), theirs.next_u64(), "seed {seed}");
            }
            let (a, b): (f64, f64) = (
                StandardNormal.sample(&mut ours),
                StandardNormal.sample(&mut theirs),
            );
            assert_eq!(a.to_bits(), b.to_bits());
        }
    }

    /// Fails if four streams drawn together on any path differ in any bit or in their order
    /// from each stream alone, over 2 M draws per lane (every ziggurat layer and its rare
    /// rejection and tail paths met thousands of times), one draw or two a call.
    #[test]
    fn four_streams_at_once_equal_each_alone() {
        for path in Simd::ALL.into_iter().filter(|p| p.available()) {
            let seeds = [3u64, 1 << 40, 77, u64::MAX];
            let mut together = seeds.map(NoiseRng::seed_from_u64);
            let mut alone = seeds.map(NoiseRng::seed_from_u64);
            for k in 0..1_000_000 {
                let draws = 1 + k % 2;
                let [a, b, c, d] = &mut together;
                let got = normals_four([a, b, c, d], draws, path);
                for (l, rng) in alone.iter_mut().enumerate() {
                    for row in got.iter().take(draws) {
                        assert_eq!(
                            row[l].to_bits(),
                            rng.normal().to_bits(),
                            "{path:?} lane {l} at {k}"
                        );
                    }
                }
            }
            assert_eq!(together, alone);
        }
    }
}

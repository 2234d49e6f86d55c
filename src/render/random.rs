//! Deterministic random numbers for the renderer: the same seed gives the same image for any thread count.
//!
//! The generator is SplitMix64 (Steele, Lea & Flood, "Fast splittable pseudorandom number generators",
//! OOPSLA 2014; constants of Vigna's reference `splitmix64.c`): a 64-bit counter advanced by the golden-ratio
//! increment 0x9E3779B97F4A7C15, each value passed through a bijective 64-bit finalizer. It is small, fast,
//! passes BigCrush, and its state is one `u64`, so a sequence per pixel costs nothing to create.
//!
//! Per-pixel sequences: [`Rng::for_pixel`] starts the generator at finalizer(key XOR finalizer(seed)), key =
//! (y << 32) | x. For a fixed seed the map from pixel to state is a bijection, so no two pixels share a
//! starting state, and the finalizer's avalanche makes neighbouring pixels' states unrelated. Two sequences
//! overlap only if their states happen to differ by a small multiple of the increment: for a 4K image drawing
//! a thousand numbers per pixel the chance that any pair overlaps at all is about 0.4 %, and an overlap is a
//! shifted shared subsequence, harmless for Monte Carlo rendering.

/// The golden-ratio increment of SplitMix64, 2⁶⁴/φ rounded to odd.
const GOLDEN_GAMMA: u64 = 0x9E37_79B9_7F4A_7C15;

/// 2⁻⁵³: one unit in the last place of a 53-bit fraction in [0, 1).
const TWO_POW_MINUS_53: f64 = 1.0 / (1u64 << 53) as f64;

/// The largest f64 below 1.
const ONE_MINUS_ULP: f64 = 1.0 - f64::EPSILON / 2.0;

/// SplitMix64's finalizer (a variant of MurmurHash3's fmix64 with Stafford's "Mix13" constants): a bijection
/// of u64 in which every input bit affects every output bit.
#[must_use]
pub fn mix64(z: u64) -> u64 {
    let z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    let z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A SplitMix64 generator: deterministic, one `u64` of state, cheap to create per pixel.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Rng {
    state: u64,
}

impl Rng {
    /// The generator of Vigna's reference implementation started at `seed`.
    #[must_use]
    pub fn new(seed: u64) -> Self {
        Self { state: seed }
    }

    /// The sequence of pixel (`x`, `y`) for `seed`: distinct pixels get distinct, decorrelated starting states.
    #[must_use]
    pub fn for_pixel(x: u32, y: u32, seed: u64) -> Self {
        let key = (u64::from(y) << 32) | u64::from(x);
        Self::new(mix64(key ^ mix64(seed)))
    }

    /// The next 64 uniformly distributed bits.
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(GOLDEN_GAMMA);
        mix64(self.state)
    }

    /// A uniform number in [0, 1) with 53 random bits (every multiple of 2⁻⁵³ equally likely).
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * TWO_POW_MINUS_53
    }
}

/// The jittered point of stratum `index` of an n × n grid over [0, 1)², strata numbered row by row
/// (index = row · n + column; x runs along a row). Two draws from `rng` place the point uniformly in its cell.
/// `index` is taken modulo n², and n = 0 is treated as 1, so every input gives a point in [0, 1)².
pub fn stratified_2d(index: u32, n: u32, rng: &mut Rng) -> (f64, f64) {
    let n = u64::from(n.max(1));
    let cell = u64::from(index) % (n * n);
    let (column, row) = (cell % n, cell / n);
    let x = stratum_coordinate(column, n, rng.next_f64());
    let y = stratum_coordinate(row, n, rng.next_f64());
    (x, y)
}

/// (cell + u) / n for u in [0, 1), kept below 1: (n − 1 + u) rounds up to n when u is within an ulp of 1.
fn stratum_coordinate(cell: u64, n: u64, u: f64) -> f64 {
    ((cell as f64 + u) / n as f64).min(ONE_MINUS_ULP)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_util::assert_close;

    #[test]
    fn matches_the_reference_splitmix64_outputs() {
        // Vigna's splitmix64.c: seed 0 starts with 0xE220A8397B1DCDAF; seed 1234567 is a widely used test vector.
        assert_eq!(Rng::new(0).next_u64(), 0xE220_A839_7B1D_CDAF);
        let mut rng = Rng::new(1_234_567);
        let want = [
            6_457_827_717_110_365_317,
            3_203_168_211_198_807_973,
            9_817_491_932_198_370_423,
            4_593_380_528_125_082_431,
            16_408_922_859_458_223_821,
        ];
        for w in want {
            assert_eq!(rng.next_u64(), w);
        }
    }

    #[test]
    fn same_seed_gives_the_same_sequence() {
        let (mut a, mut b) = (Rng::new(42), Rng::new(42));
        let (mut p, mut q) = (Rng::for_pixel(17, 5, 42), Rng::for_pixel(17, 5, 42));
        for _ in 0..1000 {
            assert_eq!(a.next_u64(), b.next_u64());
            assert_eq!(p.next_f64().to_bits(), q.next_f64().to_bits());
        }
        assert_ne!(Rng::new(42).next_u64(), Rng::new(43).next_u64());
        assert_ne!(Rng::for_pixel(17, 5, 42).next_u64(), Rng::for_pixel(17, 5, 43).next_u64());
    }

    #[test]
    fn different_pixels_get_different_uncorrelated_sequences() {
        const SIDE: u32 = 256;
        let first = |x: u32, y: u32| Rng::for_pixel(x, y, 7).next_f64();
        let mut seen: Vec<u64> =
            (0..SIDE).flat_map(|y| (0..SIDE).map(move |x| Rng::for_pixel(x, y, 7).next_u64())).collect();
        seen.sort_unstable();
        seen.dedup();
        assert_eq!(seen.len(), (SIDE * SIDE) as usize, "every pixel's first draw is distinct");
        // x and y must not be interchangeable in the key.
        assert_ne!(Rng::for_pixel(1, 2, 7).next_u64(), Rng::for_pixel(2, 1, 7).next_u64());

        // Pearson correlation of first draws of horizontal and vertical neighbours: the standard error of r for
        // independent samples is 1/√N, allow 4 of them.
        for (dx, dy, what) in [(1, 0, "horizontal"), (0, 1, "vertical")] {
            let pairs: Vec<(f64, f64)> = (0..SIDE - dy)
                .flat_map(|y| (0..SIDE - dx).map(move |x| (x, y)))
                .map(|(x, y)| (first(x, y), first(x + dx, y + dy)))
                .collect();
            let n = pairs.len() as f64;
            let (ma, mb) = (pairs.iter().map(|p| p.0).sum::<f64>() / n, pairs.iter().map(|p| p.1).sum::<f64>() / n);
            let cov = pairs.iter().map(|p| (p.0 - ma) * (p.1 - mb)).sum::<f64>();
            let va = pairs.iter().map(|p| (p.0 - ma).powi(2)).sum::<f64>();
            let vb = pairs.iter().map(|p| (p.1 - mb).powi(2)).sum::<f64>();
            assert_close(cov / (va * vb).sqrt(), 0.0, 4.0 / n.sqrt(), &format!("{what} neighbour correlation"));
        }
    }

    #[test]
    fn next_f64_is_uniform_on_the_unit_interval() {
        // Uniform on [0, 1): mean 1/2, variance 1/12, Var[(X − μ)²] = 1/80 − 1/144 = 1/180. Four standard errors.
        const N: usize = 100_000;
        let mut rng = Rng::new(2024);
        let draws: Vec<f64> = (0..N).map(|_| rng.next_f64()).collect();
        assert!(draws.iter().all(|&u| (0.0..1.0).contains(&u)));
        let n = N as f64;
        let mean = draws.iter().sum::<f64>() / n;
        let var = draws.iter().map(|u| (u - mean).powi(2)).sum::<f64>() / (n - 1.0);
        assert_close(mean, 0.5, 4.0 * (1.0 / 12.0 / n).sqrt(), "mean of next_f64");
        assert_close(var, 1.0 / 12.0, 4.0 * (1.0 / 180.0 / n).sqrt(), "variance of next_f64");
    }

    #[test]
    fn stratified_points_fall_in_their_strata() {
        let mut rng = Rng::new(9);
        for n in [1u32, 2, 3, 7, 16] {
            for index in 0..n * n {
                let (x, y) = stratified_2d(index, n, &mut rng);
                assert!((0.0..1.0).contains(&x) && (0.0..1.0).contains(&y), "n {n} index {index}: ({x}, {y})");
                let (column, row) = ((x * f64::from(n)).floor() as u32, (y * f64::from(n)).floor() as u32);
                assert_eq!((column, row), (index % n, index / n), "n {n} index {index}: ({x}, {y})");
            }
        }
        // Out-of-range inputs still land in [0, 1)², and the last cell stays below 1 for u → 1.
        let (x, y) = stratified_2d(10, 0, &mut rng);
        assert!((0.0..1.0).contains(&x) && (0.0..1.0).contains(&y));
        assert_eq!(stratified_2d(9, 3, &mut Rng::new(1)), stratified_2d(0, 3, &mut Rng::new(1)));
        for n in [3u64, 7, 1000, 1 << 32] {
            let top = stratum_coordinate(n - 1, n, ONE_MINUS_ULP);
            assert!(top < 1.0 && top >= (n - 1) as f64 / n as f64, "n {n}: {top}");
        }
    }
}

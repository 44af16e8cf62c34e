//! The one seeded random number generator of netcast: xoshiro256** (Blackman and
//! Vigna) seeded through SplitMix64. Its output is fixed by its seed alone, on every
//! platform and thread count. The launch scatter of an ensemble
//! ([`crate::Scenario::draw`]) and the design studies (`netcast-study`, which
//! re-exports this module) both draw from it.

/// SplitMix64: used to expand a 64-bit seed into xoshiro's state.
#[derive(Clone, Debug)]
pub struct SplitMix64(pub u64);

impl SplitMix64 {
    /// The next 64-bit output.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
}

/// xoshiro256**, a fast generator of good statistical quality.
///
/// ```
/// use netcast_core::rng::Rng;
/// let mut a = Rng::new(7);
/// let mut b = Rng::new(7);
/// assert_eq!(a.next_u64(), b.next_u64());
/// let u = a.uniform();
/// assert!((0.0..1.0).contains(&u));
/// ```
#[derive(Clone, Debug)]
pub struct Rng {
    s: [u64; 4],
}

impl Rng {
    /// A generator from a seed.
    pub fn new(seed: u64) -> Rng {
        let mut sm = SplitMix64(seed);
        let s = [sm.next_u64(), sm.next_u64(), sm.next_u64(), sm.next_u64()];
        Rng { s }
    }

    /// Generator number `stream` of the family of `seed`: a generator of its own,
    /// fixed by the pair alone, so that flight k of an ensemble draws the same numbers
    /// whichever flights are drawn before it, on any thread. Within one seed, two
    /// streams never share a state: the key `SplitMix64(SplitMix64(seed) ^ stream)`
    /// is a bijection of `stream`, and seeds the generator as [`Rng::new`] does.
    ///
    /// ```
    /// use netcast_core::rng::Rng;
    /// let mut a = Rng::stream(7, 3);
    /// let mut b = Rng::stream(7, 3);
    /// assert_eq!(a.next_u64(), b.next_u64());
    /// assert_ne!(Rng::stream(7, 3).next_u64(), Rng::stream(7, 4).next_u64());
    /// ```
    pub fn stream(seed: u64, stream: u64) -> Rng {
        let family = SplitMix64(seed).next_u64();
        Rng::new(SplitMix64(family ^ stream).next_u64())
    }

    /// The next 64-bit output.
    pub fn next_u64(&mut self) -> u64 {
        let result = self.s[1].wrapping_mul(5).rotate_left(7).wrapping_mul(9);
        let t = self.s[1] << 17;
        self.s[2] ^= self.s[0];
        self.s[3] ^= self.s[1];
        self.s[1] ^= self.s[2];
        self.s[0] ^= self.s[3];
        self.s[2] ^= t;
        self.s[3] = self.s[3].rotate_left(45);
        result
    }

    /// Uniform in [0, 1), with 53 random bits.
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform in [lo, hi).
    pub fn uniform_in(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }

    /// Uniform integer in 0..n (n > 0), without modulo bias worth mentioning (n is small).
    pub fn below(&mut self, n: usize) -> usize {
        ((self.uniform() * n as f64) as usize).min(n - 1)
    }

    /// Standard normal draw (Box-Muller; one draw per call, two uniforms used).
    pub fn normal(&mut self) -> f64 {
        let u1 = 1.0 - self.uniform(); // (0, 1]
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }

    /// A random permutation of 0..n (Fisher-Yates).
    pub fn permutation(&mut self, n: usize) -> Vec<usize> {
        let mut p: Vec<usize> = (0..n).collect();
        for i in (1..n).rev() {
            let j = self.below(i + 1);
            p.swap(i, j);
        }
        p
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splitmix_matches_the_reference_output() {
        // First outputs of SplitMix64 seeded with 1234567 (from the reference C code).
        let mut s = SplitMix64(1234567);
        assert_eq!(s.next_u64(), 6457827717110365317);
        assert_eq!(s.next_u64(), 3203168211198807973);
    }

    #[test]
    fn uniform_and_normal_moments() {
        let mut r = Rng::new(42);
        let n = 200_000;
        let (mut su, mut sn, mut sn2) = (0.0, 0.0, 0.0);
        for _ in 0..n {
            su += r.uniform();
            let z = r.normal();
            sn += z;
            sn2 += z * z;
        }
        let n = n as f64;
        assert!((su / n - 0.5).abs() < 0.005);
        assert!((sn / n).abs() < 0.01);
        assert!((sn2 / n - 1.0).abs() < 0.01);
    }

    #[test]
    fn streams_are_fixed_by_seed_and_number_and_differ() {
        let first = |seed, k| Rng::stream(seed, k).next_u64();
        assert_eq!(first(5, 9), first(5, 9));
        let mut seen: Vec<u64> = (0..1000).map(|k| first(5, k)).collect();
        seen.sort_unstable();
        seen.dedup();
        assert_eq!(seen.len(), 1000, "two streams of one seed start alike");
        assert_ne!(first(5, 0), first(6, 0));
        // Neighbouring streams are not correlated: the mean product of their
        // uniforms is that of independent ones (1/4; the sd of this mean is 0.0016).
        let n = 20_000;
        let mut sum = 0.0;
        for k in 0..n {
            let (mut a, mut b) = (Rng::stream(1, k), Rng::stream(1, k + 1));
            sum += a.uniform() * b.uniform();
        }
        assert!((sum / n as f64 - 0.25).abs() < 0.0064, "{}", sum / n as f64);
    }

    #[test]
    fn permutation_is_a_permutation() {
        let mut r = Rng::new(3);
        let mut p = r.permutation(50);
        p.sort();
        assert_eq!(p, (0..50).collect::<Vec<_>>());
    }
}

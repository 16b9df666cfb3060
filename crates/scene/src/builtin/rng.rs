//! A tiny seeded PCG32 generator for the procedural scenes.
//!
//! The scenes must be bit-identical on every build, so they use their own
//! generator (no `rand` crate whose streams may change between versions) and
//! draw from it strictly sequentially on one thread.

/// PCG32 (O'Neill, "PCG: A Family of Simple Fast Space-Efficient
/// Statistically Good Algorithms for Random Number Generation", XSH-RR
/// output, 64-bit LCG state).
#[derive(Clone, Debug)]
pub(crate) struct Pcg32 {
    state: u64,
    inc: u64,
}

impl Pcg32 {
    const MULT: u64 = 6_364_136_223_846_793_005;

    /// A generator for `seed` on stream `stream` (the reference seeding:
    /// advance once, add the seed, advance again).
    pub(crate) fn new(seed: u64, stream: u64) -> Self {
        let mut rng = Pcg32 { state: 0, inc: (stream << 1) | 1 };
        rng.next_u32();
        rng.state = rng.state.wrapping_add(seed);
        rng.next_u32();
        rng
    }

    /// The next 32 uniformly distributed bits.
    pub(crate) fn next_u32(&mut self) -> u32 {
        let old = self.state;
        self.state = old.wrapping_mul(Self::MULT).wrapping_add(self.inc);
        let xorshifted = (((old >> 18) ^ old) >> 27) as u32;
        let rot = (old >> 59) as u32;
        xorshifted.rotate_right(rot)
    }

    /// Uniform in `[0, 1)`: the top 24 bits scaled exactly, so every value is
    /// an f32 and no rounding can reach 1.
    pub(crate) fn next_f32(&mut self) -> f32 {
        (self.next_u32() >> 8) as f32 * (1.0 / 16_777_216.0)
    }

    /// Uniform in `[lo, hi)`.
    pub(crate) fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.next_f32()
    }

    /// Uniform integer in `lo..=hi` (`lo <= hi`); the slight modulo bias is
    /// irrelevant for scene layout.
    pub(crate) fn range_u32(&mut self, lo: u32, hi: u32) -> u32 {
        lo + self.next_u32() % (hi - lo + 1)
    }

    /// `true` with probability `p`.
    pub(crate) fn chance(&mut self, p: f32) -> bool {
        self.next_f32() < p
    }

    /// A uniformly distributed unit vector (Archimedes: uniform `z`, uniform angle).
    pub(crate) fn unit_vector(&mut self) -> glam::Vec3 {
        let z = self.range(-1.0, 1.0);
        let phi = self.range(0.0, std::f32::consts::TAU);
        let r = (1.0 - z * z).max(0.0).sqrt();
        glam::Vec3::new(r * phi.cos(), r * phi.sin(), z)
    }

    /// A point uniformly distributed in the unit ball (rejection sampling;
    /// deterministic because the draws are sequential).
    pub(crate) fn in_unit_ball(&mut self) -> glam::Vec3 {
        loop {
            let p = glam::Vec3::new(self.range(-1.0, 1.0), self.range(-1.0, 1.0), self.range(-1.0, 1.0));
            if p.length_squared() <= 1.0 {
                return p;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Pcg32;

    #[test]
    fn matches_reference_pcg32_stream() {
        // The first outputs of the reference `pcg32_srandom(42, 54)` from the
        // PCG C demo program (pcg32-global-demo).
        let mut rng = Pcg32::new(42, 54);
        let got: Vec<u32> = (0..6).map(|_| rng.next_u32()).collect();
        assert_eq!(got, [0xa15c02b7, 0x7b47f409, 0xba1d3330, 0x83d2f293, 0xbfa4784b, 0xcbed606e]);
    }

    #[test]
    fn floats_stay_in_range() {
        let mut rng = Pcg32::new(1, 1);
        for _ in 0..10_000 {
            let x = rng.next_f32();
            assert!((0.0..1.0).contains(&x));
            let v = rng.unit_vector();
            assert!((v.length() - 1.0).abs() < 1e-5);
        }
    }
}

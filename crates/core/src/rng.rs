//! Counter-based random numbers addressed by (seed, iteration, frame, unit, sample, dimension).
//!
//! Nothing here keeps sequential state across work items, so a pixel's samples are the same
//! whichever thread, task or `--frames` range renders them, and a re-run task reproduces its
//! result bit for bit. Dimensions follow a fixed layout ([`dims`]) so primary-sample-space
//! methods can later replay or perturb individual dimensions.

/// SplitMix64's finaliser: a bijective 64-bit mixer with full avalanche.
#[inline]
pub fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// The address of one stream of random numbers.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct StreamKey {
    pub seed: u64,
    pub iteration: u32,
    pub frame: u32,
    /// The work unit: a pixel index for path tracing, a chain or task id for MCMC.
    pub unit: u64,
    pub sample: u32,
}

impl StreamKey {
    pub fn hash(&self) -> u64 {
        let mut h = mix64(self.seed ^ 0x9e37_79b9_7f4a_7c15);
        h = mix64(h ^ (self.iteration as u64) ^ ((self.frame as u64) << 32));
        h = mix64(h ^ self.unit);
        mix64(h ^ (self.sample as u64).wrapping_mul(0xd6e8_feb8_6659_fd93))
    }
}

/// Converts the top 24 bits to a float in [0, 1) exactly representable in f32.
#[inline]
pub(crate) fn to_unit_f32(x: u64) -> f32 {
    (x >> 40) as f32 * (1.0 / (1u64 << 24) as f32)
}

/// The fixed layout of dimensions: primary (film, lens, time) then a block per bounce. A light
/// path (light tracing) has no film or lens sample: its emission takes their places and the
/// spare dimensions, and its bounces the same blocks as a camera path's.
pub mod dims {
    pub const FILM: u32 = 0; // 2 dims
    pub const LENS: u32 = 2; // 2 dims
    pub const TIME: u32 = 4; // 1 dim
    pub const EMIT_DIR: u32 = 0; // 2 dims (light paths)
    pub const EMIT_POINT: u32 = 2; // 2 dims (light paths)
    pub const EMIT_SELECT: u32 = 5; // 1 dim (light paths)
    pub const FIRST_BOUNCE: u32 = 8;
    pub const PER_BOUNCE: u32 = 8;
    // Offsets inside a bounce block.
    pub const LIGHT_SELECT: u32 = 0; // 1
    pub const LIGHT_POINT: u32 = 1; // 2
    pub const BSDF_LOBE: u32 = 3; // 1
    pub const BSDF_DIR: u32 = 4; // 2
    pub const ROULETTE: u32 = 6; // 1

    #[inline]
    pub fn bounce(depth: u32, offset: u32) -> u32 {
        FIRST_BOUNCE + depth * PER_BOUNCE + offset
    }
}

/// A source of uniform numbers in [0, 1) addressed by dimension.
pub trait Sampler {
    fn get(&mut self, dim: u32) -> f32;
    fn get2(&mut self, dim: u32) -> (f32, f32) {
        (self.get(dim), self.get(dim + 1))
    }
}

/// Independent uniform numbers: every (stream, dimension) pair hashes to its own value.
#[derive(Clone, Copy, Debug)]
pub struct IndependentSampler {
    key: u64,
}

impl IndependentSampler {
    pub fn new(key: StreamKey) -> Self {
        IndependentSampler { key: key.hash() }
    }
    pub fn from_raw(key: u64) -> Self {
        IndependentSampler { key }
    }
}

impl IndependentSampler {
    /// The hashed stream key (what `uniform_at` takes).
    pub fn key(&self) -> u64 {
        self.key
    }
}

/// Dimension `dim` of the independent stream with hashed key `key`: what
/// `IndependentSampler::get` returns, as a pure function for loops over many streams at once.
#[inline(always)]
pub fn uniform_at(key: u64, dim: u32) -> f32 {
    to_unit_f32(mix64(key ^ (dim as u64 + 1).wrapping_mul(0x9e37_79b9_7f4a_7c15)))
}

impl Sampler for IndependentSampler {
    #[inline]
    fn get(&mut self, dim: u32) -> f32 {
        uniform_at(self.key, dim)
    }
}

/// A small sequential generator for tests and set-up work (not for rendering).
#[derive(Clone, Debug)]
pub struct SequentialRng {
    state: u64,
}

impl SequentialRng {
    pub fn new(seed: u64) -> Self {
        SequentialRng { state: mix64(seed ^ 0x5851_f42d_4c95_7f2d) }
    }
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        mix64(self.state)
    }
    pub fn next_f32(&mut self) -> f32 {
        to_unit_f32(self.next_u64())
    }
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_are_addressed_not_sequential() {
        let k = StreamKey { seed: 7, iteration: 0, frame: 3, unit: 42, sample: 5 };
        let mut a = IndependentSampler::new(k);
        let mut b = IndependentSampler::new(k);
        let x: Vec<f32> = (0..16).map(|d| a.get(d)).collect();
        let y: Vec<f32> = (0..16).rev().map(|d| b.get(d)).collect();
        assert_eq!(x, y.into_iter().rev().collect::<Vec<_>>());
        let mut c = IndependentSampler::new(StreamKey { frame: 4, ..k });
        assert_ne!(x[0], c.get(0));
    }

    #[test]
    fn uniform_mean_and_variance() {
        let n = 200_000;
        let mut s = 0.0f64;
        let mut s2 = 0.0f64;
        for i in 0..n {
            let mut smp = IndependentSampler::new(StreamKey { seed: 1, iteration: 0, frame: 0, unit: i, sample: 0 });
            let u = smp.get(3) as f64;
            assert!((0.0..1.0).contains(&u));
            s += u;
            s2 += u * u;
        }
        let mean = s / n as f64;
        let var = s2 / n as f64 - mean * mean;
        // Standard error of the mean is sqrt(1/12/n) ≈ 6.5e-4; allow 5 sigma.
        assert!((mean - 0.5).abs() < 5.0 * (1.0f64 / 12.0 / n as f64).sqrt(), "mean {mean}");
        assert!((var - 1.0 / 12.0).abs() < 2e-3, "var {var}");
    }
}

//! Low-discrepancy samples for the camera passes: padded, Owen-scrambled
//! Sobol points, keyed by (seed, stream, pixel, sample index, dimension).
//!
//! Each pair of dimensions (film position, lens, the light pick and point,
//! each bounce's BSDF sample, ...) takes the first two dimensions of the
//! Sobol sequence, the (0, 2)-sequence in base 2, whose first 2^m points
//! put one point in every elementary interval of area 2^-m: the samples of
//! one pixel are stratified in every pair at once, at any sample count.
//! The pairs are decorrelated from one another by shuffling the sample
//! index with a hash-based Owen scramble keyed by the pair, and every
//! coordinate is Owen-scrambled with its own key (Burley, "Practical
//! Hash-based Owen Scrambling", JCGT 2020; Laine and Karras 2011), so the
//! points stay stratified, are uniformly distributed, and the estimate is
//! unbiased. Single dimensions use the scrambled van der Corput sequence
//! the same way.
//!
//! Nothing depends on the thread that asks: a pixel's samples are the same
//! bits at any thread count, and on any machine.

use crate::math::Vec2;
use crate::sampling::{Rng, mix64};

/// The direction numbers of the second Sobol dimension (the generator
/// matrix of the polynomial x + 1: Pascal's triangle mod 2), column j
/// being bit 31 - j of the output.
const SOBOL_DIM1: [u32; 32] = {
    let mut v = [0u32; 32];
    v[0] = 1 << 31;
    let mut j = 1;
    while j < 32 {
        v[j] = v[j - 1] ^ (v[j - 1] >> 1);
        j += 1;
    }
    v
};

/// The second Sobol dimension of index `i`, as 32 fraction bits.
fn sobol_dim1(mut i: u32) -> u32 {
    let mut x = 0;
    let mut j = 0;
    while i != 0 {
        if i & 1 != 0 {
            x ^= SOBOL_DIM1[j];
        }
        i >>= 1;
        j += 1;
    }
    x
}

/// Laine and Karras's hash-based permutation of the bits of `x` in which
/// each bit depends only on lower bits (Burley's constants).
fn laine_karras(mut x: u32, seed: u32) -> u32 {
    x ^= x.wrapping_mul(0x3d20_adea);
    x = x.wrapping_add(seed);
    x = x.wrapping_mul((seed >> 16) | 1);
    x ^= x.wrapping_mul(0x0552_6c56);
    x ^= x.wrapping_mul(0x53a2_2864);
    x
}

/// Nested uniform (Owen) scrambling of the fraction bits `x`: each bit is
/// flipped by a hash of the bits above it.
fn owen_scramble(x: u32, seed: u32) -> u32 {
    laine_karras(x.reverse_bits(), seed).reverse_bits()
}

/// 32 fraction bits to a float in [0, 1), rounding down so 1 is never reached.
fn to_unit(bits: u32) -> f32 {
    (bits >> 8) as f32 * (1.0 / 16_777_216.0)
}

/// Which points a [`Sampler`] hands out.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SamplerKind {
    /// Padded, Owen-scrambled Sobol points (the default).
    Sobol,
    /// Independent uniform random numbers (PCG32), for comparison.
    Independent,
}

/// The sample points of one camera sample: call [`Self::get_1d`] and
/// [`Self::get_2d`] in the same order for every sample of a pixel, and
/// each call's values are stratified across the pixel's samples.
#[derive(Debug, Clone)]
pub struct Sampler {
    /// Hash of (seed, stream, pixel): the scrambles' key.
    key: u64,
    /// The sample's index within its pixel.
    index: u32,
    /// The next dimension to hand out.
    dimension: u32,
    /// For [`SamplerKind::Independent`], the stream that replaces the points.
    random: Option<Rng>,
}

impl Sampler {
    /// The sampler of sample `index` of `pixel` in stream `stream` (a pass,
    /// or a sub-sequence such as a final gather's rays) under `seed`.
    #[must_use]
    pub fn new(kind: SamplerKind, seed: u64, stream: u64, pixel: u64, index: u32) -> Self {
        let key = mix64(seed ^ mix64(stream.wrapping_add(0x2545_f491_4f6c_dd1d) ^ mix64(pixel)));
        Self::from_key(kind, key, index)
    }

    fn from_key(kind: SamplerKind, key: u64, index: u32) -> Self {
        let random = (kind == SamplerKind::Independent).then(|| Rng::from_key(key, u64::from(index)));
        Sampler { key, index, dimension: 0, random }
    }

    /// The sampler of item `j` of `count` drawn at this sample (a final
    /// gather's rays, a vertex's light samples): sample `index * count + j`
    /// of a sequence of its own, so the items are stratified among
    /// themselves and across the pixel's samples. `stream` tells apart the
    /// sequences one sample spawns.
    #[must_use]
    pub fn child(&self, stream: u64, count: u32, j: u32) -> Self {
        let kind = if self.random.is_some() { SamplerKind::Independent } else { SamplerKind::Sobol };
        let key = mix64(self.key ^ mix64(stream ^ (u64::from(self.dimension) << 32)));
        Self::from_key(kind, key, self.index.wrapping_mul(count).wrapping_add(j))
    }

    /// The sample's index within its pixel.
    #[must_use]
    pub fn index(&self) -> u32 {
        self.index
    }

    /// A key for dimension `d` and purpose `salt`.
    fn hash(&self, d: u32, salt: u64) -> u32 {
        (mix64(self.key ^ (u64::from(d) << 8 | salt)) >> 32) as u32
    }

    /// The next dimension, uniform in [0, 1).
    pub fn get_1d(&mut self) -> f32 {
        if let Some(r) = &mut self.random {
            return r.f32();
        }
        let d = self.dimension;
        self.dimension += 1;
        let i = owen_scramble(self.index, self.hash(d, 1));
        to_unit(owen_scramble(i.reverse_bits(), self.hash(d, 2)))
    }

    /// A random stream of its own, for work whose number of draws varies
    /// from sample to sample (tracking through a density grid), keyed by
    /// this sample and its next dimension, which it uses up: the draws
    /// after it stay in step whatever the stream was asked for.
    pub fn stream(&mut self) -> Rng {
        let d = self.dimension;
        self.dimension += 1;
        Rng::from_key(mix64(self.key ^ (u64::from(d) << 40 | 0x5eed)), u64::from(self.index))
    }

    /// The next two dimensions, uniform in [0, 1)^2.
    pub fn get_2d(&mut self) -> Vec2 {
        if let Some(r) = &mut self.random {
            return r.vec2();
        }
        let d = self.dimension;
        self.dimension += 2;
        let i = owen_scramble(self.index, self.hash(d, 3));
        let x = owen_scramble(i.reverse_bits(), self.hash(d, 4));
        let y = owen_scramble(sobol_dim1(i), self.hash(d, 5));
        Vec2::new(to_unit(x), to_unit(y))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_second_dimension_is_the_known_sobol_sequence() {
        // The first points of Sobol's second dimension in index (not Gray
        // code) order: 0, 1/2, 3/4, 1/4, 5/8, 1/8, 3/8, 7/8.
        let expect = [0.0, 0.5, 0.75, 0.25, 0.625, 0.125, 0.375, 0.875];
        for (i, e) in expect.iter().enumerate() {
            assert_eq!(f64::from(sobol_dim1(i as u32)) / 2f64.powi(32), *e, "index {i}");
        }
    }

    #[test]
    fn scrambled_pairs_stay_stratified_in_every_elementary_interval() {
        // 2^m points of any pair must put exactly one point in each of the
        // 2^m cells of every elementary interval shape 2^-a x 2^-(m-a).
        for m in [4u32, 6, 8] {
            let n = 1u32 << m;
            for (pixel, pair) in [(3u64, 0usize), (8, 1), (1234, 5)] {
                let pts: Vec<Vec2> = (0..n)
                    .map(|i| {
                        let mut s = Sampler::new(SamplerKind::Sobol, 7, 1, pixel, i);
                        for _ in 0..pair {
                            s.get_2d();
                        }
                        s.get_2d()
                    })
                    .collect();
                for a in 0..=m {
                    let (nx, ny) = (1u32 << a, 1u32 << (m - a));
                    let mut seen = vec![false; n as usize];
                    for p in &pts {
                        let cell = ((p.x * nx as f32) as u32).min(nx - 1) * ny + ((p.y * ny as f32) as u32).min(ny - 1);
                        assert!(
                            !seen[cell as usize],
                            "m {m}, pixel {pixel}, pair {pair}: cell {cell} of {nx} x {ny} twice"
                        );
                        seen[cell as usize] = true;
                    }
                }
            }
        }
    }

    #[test]
    fn one_dimension_is_stratified_and_pairs_are_independent() {
        let n = 256u32;
        let xs: Vec<f32> = (0..n).map(|i| Sampler::new(SamplerKind::Sobol, 1, 2, 9, i).get_1d()).collect();
        let mut cells: Vec<u32> = xs.iter().map(|x| (x * n as f32) as u32).collect();
        cells.sort_unstable();
        assert_eq!(cells, (0..n).collect::<Vec<_>>(), "one point per 1/256");
        // Two different pairs of one pixel are not the same points (the
        // index shuffle decorrelates them): their correlation over many
        // samples is near zero (standard error 1 / sqrt(n) = 0.03 here).
        let n = 1024u32;
        let (mut sxy, mut sx, mut sy, mut sxx, mut syy) = (0f64, 0f64, 0f64, 0f64, 0f64);
        for i in 0..n {
            let mut s = Sampler::new(SamplerKind::Sobol, 1, 2, 9, i);
            let a = f64::from(s.get_2d().x);
            let b = f64::from(s.get_2d().x);
            sxy += a * b;
            sx += a;
            sy += b;
            sxx += a * a;
            syy += b * b;
        }
        let nf = f64::from(n);
        let cov = sxy / nf - sx / nf * sy / nf;
        let r = cov / ((sxx / nf - (sx / nf).powi(2)) * (syy / nf - (sy / nf).powi(2))).sqrt();
        assert!(r.abs() < 5.0 / nf.sqrt(), "correlation {r}");
    }

    #[test]
    fn children_are_stratified_across_samples_and_items() {
        // 16 samples x 16 items: 256 points of one child sequence's first
        // pair, one per cell of a 16 x 16 grid.
        let mut seen = [false; 256];
        for s in 0..16 {
            let parent = Sampler::new(SamplerKind::Sobol, 3, 1, 77, s);
            for j in 0..16 {
                let p = parent.child(9, 16, j).get_2d();
                let cell = (p.x * 16.0) as usize * 16 + (p.y * 16.0) as usize;
                assert!(!seen[cell], "cell {cell} twice");
                seen[cell] = true;
            }
        }
    }

    #[test]
    fn scrambling_is_uniform_over_pixels() {
        // Over many pixels, sample 0 of the first pair is uniform: its mean
        // is 1/2 within 5 standard errors (1 / sqrt(12 n)).
        let n = 20_000u64;
        let mean: f64 =
            (0..n).map(|p| f64::from(Sampler::new(SamplerKind::Sobol, 0, 1, p, 0).get_2d().y)).sum::<f64>() / n as f64;
        assert!((mean - 0.5).abs() < 5.0 / (12.0 * n as f64).sqrt(), "{mean}");
    }
}

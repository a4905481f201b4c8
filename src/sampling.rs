//! Random numbers and the warps that turn them into directions and points.
//!
//! Every random number in photon-render comes from a [`Rng`] stream keyed by
//! the scene seed, the pass, and the index of the work item (pixel and
//! sample, or photon). No stream depends on which thread runs it, so a scene
//! renders to the same bits at any thread count.
//!
//! Each warp comes with its density, so that estimators divide by exactly the
//! pdf they sampled with.

use crate::math::{Vec2, Vec3};
use rand::Rng as _;
use std::f32::consts::PI;

/// Which part of the renderer a stream belongs to; keeps the streams of
/// different passes from ever coinciding.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u64)]
pub enum Pass {
    /// Camera paths.
    Camera = 1,
    /// Global-map photons.
    GlobalPhotons = 2,
    /// Caustic-map photons.
    CausticPhotons = 3,
    /// Volume-map photons.
    VolumePhotons = 4,
    /// Anything a test or bench needs.
    Test = 5,
    /// Subsurface sample points and their irradiance.
    Subsurface = 6,
    /// Irradiance-cache records.
    IrradianceCache = 7,
    /// Volume-caustic-map photons.
    VolumeCausticPhotons = 8,
    /// Volume-map photons aimed at the media.
    VolumeDirectPhotons = 9,
    /// The light tracer's light paths.
    LightPaths = 10,
    /// The radiosity solve's shadow rays.
    Radiosity = 11,
}

/// SplitMix64 finaliser: a bijective, well-mixing hash of a 64-bit word.
#[must_use]
pub fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// A deterministic random stream (PCG32) for one work item.
#[derive(Debug, Clone)]
pub struct Rng(rand_pcg::Pcg32);

impl Rng {
    /// The stream of work item (`index`, `sub`) of `pass` under `seed`.
    #[must_use]
    pub fn new(seed: u64, pass: Pass, index: u64, sub: u64) -> Self {
        let state = mix64(seed ^ mix64(index ^ mix64(sub.wrapping_add(0x9e37_79b9_7f4a_7c15))));
        let stream = mix64((pass as u64) ^ seed.rotate_left(17));
        Rng(rand_pcg::Pcg32::new(state, stream))
    }

    /// A stream from a 64-bit key (already hashed) and an index.
    #[must_use]
    pub fn from_key(key: u64, index: u64) -> Self {
        Rng(rand_pcg::Pcg32::new(mix64(key ^ mix64(index)), mix64(key.rotate_left(29)) | 1))
    }

    /// Uniform in [0, 1).
    pub fn f32(&mut self) -> f32 {
        // 24 random mantissa bits: every value is exactly representable and < 1.
        (self.0.next_u32() >> 8) as f32 * (1.0 / 16_777_216.0)
    }

    /// Two uniforms in [0, 1).
    pub fn vec2(&mut self) -> Vec2 {
        Vec2::new(self.f32(), self.f32())
    }

    /// Uniform integer in 0..n (n > 0), by Lemire's multiply-shift (bias below 2^-32 n).
    pub fn below(&mut self, n: u32) -> u32 {
        ((u64::from(self.0.next_u32()) * u64::from(n)) >> 32) as u32
    }
}

/// The highest probability with which Russian roulette lets a path (or a
/// photon) go on when `max_depth` is "unlimited": below 1 so that every
/// path ends even where nothing absorbs (a closed box of perfect mirrors);
/// dividing by it keeps the estimate unbiased. With a depth limit the
/// limit ends paths, and survival is capped at 1 (so a path whose
/// throughput stays 1 is never killed: no added noise).
pub const MAX_SURVIVAL_UNLIMITED: f32 = 0.999;

/// Cosine-weighted direction on the hemisphere around +z; pdf = cos / pi.
#[must_use]
pub fn cosine_hemisphere(u: Vec2) -> Vec3 {
    let d = concentric_disk(u);
    let z = (1.0 - d.length_squared()).max(0.0).sqrt();
    Vec3::new(d.x, d.y, z)
}

/// Density of [`cosine_hemisphere`] for a local direction.
#[must_use]
pub fn cosine_hemisphere_pdf(cos_theta: f32) -> f32 {
    cos_theta.max(0.0) / PI
}

/// Uniform point on the unit disk (Shirley–Chiu concentric map).
#[must_use]
pub fn concentric_disk(u: Vec2) -> Vec2 {
    let o = 2.0 * u - Vec2::ONE;
    if o.x == 0.0 && o.y == 0.0 {
        return Vec2::ZERO;
    }
    let (r, theta) =
        if o.x.abs() > o.y.abs() { (o.x, PI / 4.0 * (o.y / o.x)) } else { (o.y, PI / 2.0 - PI / 4.0 * (o.x / o.y)) };
    r * Vec2::new(theta.cos(), theta.sin())
}

/// Uniform direction on the unit sphere; pdf = 1 / (4 pi).
#[must_use]
pub fn uniform_sphere(u: Vec2) -> Vec3 {
    let z = 1.0 - 2.0 * u.x;
    let r = (1.0 - z * z).max(0.0).sqrt();
    let phi = 2.0 * PI * u.y;
    Vec3::new(r * phi.cos(), r * phi.sin(), z)
}

/// Density of [`uniform_sphere`].
pub const UNIFORM_SPHERE_PDF: f32 = 1.0 / (4.0 * PI);

/// Uniform direction in the cone of half-angle acos(`cos_max`) around +z;
/// pdf = 1 / (2 pi (1 - cos_max)).
#[must_use]
pub fn uniform_cone(u: Vec2, cos_max: f32) -> Vec3 {
    let z = 1.0 - u.x * (1.0 - cos_max);
    let r = (1.0 - z * z).max(0.0).sqrt();
    let phi = 2.0 * PI * u.y;
    Vec3::new(r * phi.cos(), r * phi.sin(), z)
}

/// Density of [`uniform_cone`].
#[must_use]
pub fn uniform_cone_pdf(cos_max: f32) -> f32 {
    1.0 / (2.0 * PI * (1.0 - cos_max))
}

/// Uniform barycentric coordinates (b1, b2) on a triangle; pdf = 1 / area.
#[must_use]
pub fn uniform_triangle(u: Vec2) -> Vec2 {
    let s = u.x.sqrt();
    Vec2::new(1.0 - s, u.y * s)
}

/// Veach's power heuristic (beta = 2) weight of the strategy with density `a`
/// against one with density `b`, one sample each.
#[must_use]
pub fn power_heuristic(a: f32, b: f32) -> f32 {
    let (a2, b2) = (a * a, b * b);
    if a2 + b2 == 0.0 { 0.0 } else { a2 / (a2 + b2) }
}

/// A discrete distribution over indices 0..n in proportion to weights
/// (lights by power, say): a cumulative table searched by binary search.
#[derive(Debug, Clone, Default)]
pub struct Discrete {
    /// Normalised running sums, the last exactly 1; empty when the
    /// weights sum to zero.
    cdf: Vec<f32>,
}

impl Discrete {
    /// The distribution of `weights` (non-negative); summed in f64 so a
    /// long list of small weights keeps its last entries.
    #[must_use]
    pub fn new(weights: impl IntoIterator<Item = f64>) -> Self {
        let weights: Vec<f64> = weights.into_iter().collect();
        let total: f64 = weights.iter().sum();
        if total <= 0.0 {
            return Discrete::default();
        }
        let mut acc = 0.0f64;
        let mut cdf: Vec<f32> = weights
            .iter()
            .map(|&x| {
                acc += x;
                (acc / total) as f32
            })
            .collect();
        if let Some(last) = cdf.last_mut() {
            *last = 1.0;
        }
        Discrete { cdf }
    }

    /// Whether every weight is zero (nothing can be drawn).
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.cdf.is_empty()
    }

    /// The index `u` in [0, 1) selects, with its probability.
    #[must_use]
    pub fn sample(&self, u: f32) -> Option<(usize, f32)> {
        if self.cdf.is_empty() {
            return None;
        }
        let i = self.cdf.partition_point(|&c| c <= u).min(self.cdf.len() - 1);
        let p = self.prob(i);
        (p > 0.0).then_some((i, p))
    }

    /// As [`Self::sample`], with `u` stretched back to [0, 1) within the
    /// chosen index's share (to use again for a choice inside it).
    #[must_use]
    pub fn sample_remapped(&self, u: f32) -> Option<(usize, f32, f32)> {
        let (i, p) = self.sample(u)?;
        let lo = if i == 0 { 0.0 } else { self.cdf[i - 1] };
        Some((i, p, ((u - lo) / p).clamp(0.0, 1.0 - f32::EPSILON)))
    }

    /// The probability of index `i`.
    #[must_use]
    pub fn prob(&self, i: usize) -> f32 {
        match self.cdf.get(i) {
            Some(&c) => c - if i == 0 { 0.0 } else { self.cdf[i - 1] },
            None => 0.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn discrete_draws_in_proportion_to_weights() {
        let d = Discrete::new([1.0, 0.0, 3.0]);
        assert_eq!(d.prob(0), 0.25);
        assert_eq!(d.prob(1), 0.0);
        assert_eq!(d.sample(0.1), Some((0, 0.25)));
        assert_eq!(d.sample(0.25), Some((2, 0.75)));
        assert_eq!(d.sample(0.999_999), Some((2, 0.75)));
        assert!(Discrete::new([0.0, 0.0]).sample(0.5).is_none());
    }

    #[test]
    fn streams_are_deterministic_and_distinct() {
        let a: Vec<f32> = (0..4).scan(Rng::new(7, Pass::Camera, 3, 1), |r, _| Some(r.f32())).collect();
        let b: Vec<f32> = (0..4).scan(Rng::new(7, Pass::Camera, 3, 1), |r, _| Some(r.f32())).collect();
        let c: Vec<f32> = (0..4).scan(Rng::new(7, Pass::Camera, 3, 2), |r, _| Some(r.f32())).collect();
        assert_eq!(a, b);
        assert_ne!(a, c);
    }

    #[test]
    fn uniforms_have_the_right_mean_and_range() {
        // Mean of n uniforms: standard error 1/sqrt(12 n); 5 sigma bound.
        let n = 200_000;
        let mut rng = Rng::new(1, Pass::Test, 0, 0);
        let mut sum = 0.0f64;
        for _ in 0..n {
            let x = rng.f32();
            assert!((0.0..1.0).contains(&x));
            sum += f64::from(x);
        }
        let se = (1.0 / (12.0 * n as f64)).sqrt();
        assert!((sum / n as f64 - 0.5).abs() < 5.0 * se);
    }

    #[test]
    fn cosine_hemisphere_has_mean_cos_two_thirds() {
        // E[cos] under pdf cos/pi is 2/3, variance 1/2 - 4/9 = 1/18.
        let n = 100_000;
        let mut rng = Rng::new(2, Pass::Test, 0, 0);
        let mean: f64 = (0..n).map(|_| f64::from(cosine_hemisphere(rng.vec2()).z)).sum::<f64>() / n as f64;
        let se = (1.0 / 18.0 / n as f64).sqrt();
        assert!((mean - 2.0 / 3.0).abs() < 5.0 * se, "{mean}");
    }

    #[test]
    fn warps_land_where_they_should() {
        let mut rng = Rng::new(3, Pass::Test, 0, 0);
        for _ in 0..10_000 {
            let u = rng.vec2();
            assert!((uniform_sphere(u).length() - 1.0).abs() < 1e-5);
            let c = uniform_cone(u, 0.9);
            assert!(c.z >= 0.9 - 1e-6 && (c.length() - 1.0).abs() < 1e-5);
            assert!(concentric_disk(u).length() <= 1.0 + 1e-6);
            let b = uniform_triangle(u);
            assert!(b.x >= 0.0 && b.y >= 0.0 && b.x + b.y <= 1.0 + 1e-6);
        }
    }
}

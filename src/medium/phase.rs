//! The Henyey–Greenstein phase function: the one-parameter model of how a
//! medium scatters light by angle, with exact inversion sampling.
//!
//! Directions: `d` is the direction light travels along the path (the ray's
//! direction); the scattering angle is the angle between `d` and the new
//! direction `wi`, so g > 0 scatters forward.

use crate::math::{Frame, Vec2, Vec3};
use std::f32::consts::PI;

/// The Henyey–Greenstein phase function of mean cosine `g` (-1 < g < 1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HenyeyGreenstein {
    /// Mean cosine of the scattering angle.
    pub g: f32,
}

/// Below this |g| the phase function is treated as isotropic when
/// sampling (the inversion formula divides by g).
const ISOTROPIC_G: f32 = 1e-3;

impl HenyeyGreenstein {
    /// The density per steradian of scattering by the angle whose cosine
    /// is `cos`: (1 - g^2) / (4 pi (1 + g^2 - 2 g cos)^(3/2)).
    #[must_use]
    pub fn p(&self, cos: f32) -> f32 {
        let g = self.g;
        let denom = 1.0 + g * g - 2.0 * g * cos;
        (1.0 - g * g) / (4.0 * PI * denom * denom.max(0.0).sqrt())
    }

    /// The phase function for light travelling along `d` scattered into
    /// `wi` (both unit).
    #[must_use]
    pub fn eval(&self, d: Vec3, wi: Vec3) -> f32 {
        self.p(d.dot(wi))
    }

    /// The cosine of the scattering angle for a uniform `u`, by inverting
    /// the angle's CDF (exact: the density of the result is [`Self::p`]).
    #[must_use]
    pub fn sample_cos(&self, u: f32) -> f32 {
        let g = self.g;
        if g.abs() < ISOTROPIC_G {
            return 1.0 - 2.0 * u;
        }
        let s = (1.0 - g * g) / (1.0 - g + 2.0 * g * u);
        ((1.0 + g * g - s * s) / (2.0 * g)).clamp(-1.0, 1.0)
    }

    /// A direction for light travelling along `d`, and its density
    /// (phase sampling is perfect: the weight p / pdf is 1).
    #[must_use]
    pub fn sample(&self, d: Vec3, u: Vec2) -> (Vec3, f32) {
        let cos = self.sample_cos(u.x);
        let sin = (1.0 - cos * cos).max(0.0).sqrt();
        let phi = 2.0 * PI * u.y;
        let wi = Frame::from_normal(d).to_world(Vec3::new(sin * phi.cos(), sin * phi.sin(), cos));
        (wi, self.p(cos))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::{Pass, Rng, uniform_sphere};

    /// The CDF of the scattering angle's cosine under HG.
    fn hg_cdf(g: f64, mu: f64) -> f64 {
        if g.abs() < 1e-3 {
            return 0.5 * (mu + 1.0);
        }
        (1.0 - g * g) / (2.0 * g) * ((1.0 + g * g - 2.0 * g * mu).powf(-0.5) - 1.0 / (1.0 + g))
    }

    #[test]
    fn henyey_greenstein_is_normalised() {
        for g in [-0.9f32, -0.3, 0.0, 0.5, 0.95] {
            let hg = HenyeyGreenstein { g };
            // Midpoint rule in cos over [-1, 1], times 2 pi.
            let n = 200_000;
            let sum: f64 =
                (0..n).map(|i| f64::from(hg.p(-1.0 + 2.0 * (i as f32 + 0.5) / n as f32)) * 2.0 / f64::from(n)).sum();
            let total = sum * 2.0 * std::f64::consts::PI;
            // The midpoint rule's error on the forward peak of g = 0.95 is
            // below 1e-4 at this step.
            assert!((total - 1.0).abs() < 1e-3, "g = {g}: integral {total}");
        }
    }

    /// The sampled cosines follow the exact CDF (Kolmogorov–Smirnov at
    /// 1e-3: D < 1.95 / sqrt n), their mean is g within 5 standard errors,
    /// the azimuth is uniform about d, and the density returned is p.
    #[test]
    fn henyey_greenstein_sampling_matches_its_density() {
        let mut rng = Rng::new(21, Pass::Test, 0, 0);
        for g in [-0.7f32, 0.0, 0.3, 0.9] {
            let hg = HenyeyGreenstein { g };
            let d = uniform_sphere(rng.vec2());
            let n = 100_000;
            let mut cos: Vec<f64> = Vec::with_capacity(n);
            let mut x_sum = 0.0f64;
            let frame = Frame::from_normal(d);
            for _ in 0..n {
                let (wi, pdf) = hg.sample(d, rng.vec2());
                assert!((wi.length() - 1.0).abs() < 1e-4);
                let c = d.dot(wi);
                assert!((pdf - hg.p(c)).abs() <= 1e-3 * pdf.max(1.0), "{pdf} vs {}", hg.p(c));
                cos.push(f64::from(c));
                x_sum += f64::from(frame.to_local(wi).x);
            }
            cos.sort_by(f64::total_cmp);
            let ks = cos
                .iter()
                .enumerate()
                .map(|(i, &mu)| {
                    let f = hg_cdf(f64::from(g), mu);
                    (f - i as f64 / n as f64).abs().max((f - (i + 1) as f64 / n as f64).abs())
                })
                .fold(0.0, f64::max);
            assert!(ks < 1.95 / (n as f64).sqrt(), "g = {g}: KS distance {ks}");
            let mean = cos.iter().sum::<f64>() / n as f64;
            let var = cos.iter().map(|c| (c - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
            assert!((mean - f64::from(g)).abs() < 5.0 * (var / n as f64).sqrt(), "g = {g}: mean cosine {mean}");
            // The tangent component has mean 0 and variance at most 1.
            assert!((x_sum / n as f64).abs() < 5.0 / (n as f64).sqrt(), "g = {g}: azimuth not uniform");
        }
    }
}

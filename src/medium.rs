//! Participating media, the models: the Henyey–Greenstein phase function
//! and the homogeneous medium (absorption and scattering coefficients per
//! colour channel, per scene unit), with its transmittance and its
//! free-flight distance sampling.
//!
//! Distances in a chromatic medium (sigma_t differing per channel) are
//! sampled by one channel chosen uniformly per sample and weighted by the
//! one-sample MIS over the channels (the balance heuristic over "which
//! channel drew it"): the density of a distance t is the mean over
//! channels c of sigma_t,c e^(-sigma_t,c t), and every channel's estimate
//! stays unbiased, with no per-channel re-render. In a grey medium the
//! weights reduce to the albedo (a scattering) and 1 (passing through).
//!
//! Directions: `d` is the direction light travels along the path (the ray's
//! direction); the scattering angle is the angle between `d` and the new
//! direction `wi`, so g > 0 scatters forward.

use crate::color::Rgb;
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

/// A homogeneous medium.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Homogeneous {
    /// Absorption coefficient per channel (per scene unit).
    pub sigma_a: Rgb,
    /// Scattering coefficient per channel (per scene unit).
    pub sigma_s: Rgb,
    /// Its phase function.
    pub phase: HenyeyGreenstein,
}

/// A free-flight sample along a ray segment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FreeFlight {
    /// The distance reached: where it scatters, or the segment's end.
    pub t: f32,
    /// Whether it scatters at `t` (false: it passes the whole segment).
    pub scattered: bool,
    /// The throughput factor: sigma_s e^(-sigma_t t) / pdf(t) at a
    /// scattering, e^(-sigma_t t_max) / P(passing) otherwise.
    pub weight: Rgb,
}

impl Homogeneous {
    /// Extinction sigma_a + sigma_s.
    #[must_use]
    pub fn sigma_t(&self) -> Rgb {
        self.sigma_a + self.sigma_s
    }

    /// The fraction of light that crosses a distance `d`: e^(-sigma_t d)
    /// per channel.
    #[must_use]
    pub fn transmittance(&self, d: f32) -> Rgb {
        if d.is_infinite() {
            return Rgb::new(
                if self.sigma_t().x > 0.0 { 0.0 } else { 1.0 },
                if self.sigma_t().y > 0.0 { 0.0 } else { 1.0 },
                if self.sigma_t().z > 0.0 { 0.0 } else { 1.0 },
            );
        }
        (-self.sigma_t() * d).exp()
    }

    /// Sample where a path travelling a segment of length `t_max` first
    /// interacts: a channel c chosen by `u_channel`, a distance
    /// t = -ln(1 - u) / sigma_t,c; past `t_max` the path passes. The
    /// weights use the mean density over the channels (see the module
    /// doc), so each channel's expected contribution is exact.
    #[must_use]
    pub fn sample_distance(&self, t_max: f32, u_channel: f32, u: f32) -> FreeFlight {
        let sigma_t = self.sigma_t();
        let c = ((u_channel * 3.0) as usize).min(2);
        let sc = sigma_t[c];
        let t = if sc > 0.0 { -(1.0 - u).ln() / sc } else { f32::INFINITY };
        let scattered = t < t_max;
        let t = t.min(t_max);
        let tr = self.transmittance(t);
        if scattered {
            // pdf(t) = mean over channels of sigma_t,c e^(-sigma_t,c t).
            let pdf = (sigma_t * tr).element_sum() / 3.0;
            FreeFlight { t, scattered, weight: self.sigma_s * tr / pdf }
        } else {
            // P(passing) = mean over channels of e^(-sigma_t,c t_max).
            let p = tr.element_sum() / 3.0;
            FreeFlight { t, scattered, weight: if p > 0.0 { tr / p } else { Rgb::ZERO } }
        }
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

    fn chromatic() -> Homogeneous {
        Homogeneous {
            sigma_a: Rgb::new(0.1, 0.5, 0.02),
            sigma_s: Rgb::new(0.8, 0.3, 1.5),
            phase: HenyeyGreenstein { g: 0.0 },
        }
    }

    #[test]
    fn transmittance_is_beer_lambert() {
        let m = chromatic();
        let t = m.transmittance(2.0);
        for c in 0..3 {
            assert!((t[c] - (-m.sigma_t()[c] * 2.0).exp()).abs() < 1e-6);
        }
        assert_eq!(m.transmittance(0.0), Rgb::ONE);
        assert_eq!(m.transmittance(f32::INFINITY), Rgb::ZERO);
    }

    /// In a grey medium the free paths have mean 1 / sigma_t (5 standard
    /// errors; the exponential's standard deviation is its mean).
    #[test]
    fn free_paths_have_mean_one_over_sigma_t() {
        let m = Homogeneous { sigma_a: Rgb::splat(0.5), sigma_s: Rgb::splat(1.5), phase: HenyeyGreenstein { g: 0.0 } };
        let mut rng = Rng::new(22, Pass::Test, 0, 0);
        let n = 200_000;
        let mut sum = 0.0f64;
        for _ in 0..n {
            let s = m.sample_distance(f32::INFINITY, rng.f32(), rng.f32());
            assert!(s.scattered);
            assert!((s.weight - Rgb::splat(0.75)).abs().max_element() < 1e-5, "grey weight is the albedo");
            sum += f64::from(s.t);
        }
        let mean = sum / f64::from(n);
        assert!((mean - 0.5).abs() < 5.0 * 0.5 / f64::from(n).sqrt(), "mean free path {mean}");
    }

    /// Chromatic sampling is unbiased per channel: over a segment of length
    /// L, the expected weight of scatterings is the single-scattering
    /// albedo integral sigma_s / sigma_t (1 - e^(-sigma_t L)), and of
    /// passings e^(-sigma_t L). Tolerance: 5 standard errors per channel.
    #[test]
    fn chromatic_free_flight_is_unbiased_per_channel() {
        let m = chromatic();
        let l = 1.3;
        let mut rng = Rng::new(23, Pass::Test, 0, 0);
        let n = 400_000;
        let (mut scat, mut pass) = (vec![Vec::new(); 3], vec![Vec::new(); 3]);
        for _ in 0..n {
            let s = m.sample_distance(l, rng.f32(), rng.f32());
            for c in 0..3 {
                let w = f64::from(s.weight[c]);
                scat[c].push(if s.scattered { w } else { 0.0 });
                pass[c].push(if s.scattered { 0.0 } else { w });
            }
        }
        let stats = |v: &[f64]| {
            let mean = v.iter().sum::<f64>() / v.len() as f64;
            let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (v.len() - 1) as f64;
            (mean, (var / v.len() as f64).sqrt())
        };
        for c in 0..3 {
            let (st, ss) = (f64::from(m.sigma_t()[c]), f64::from(m.sigma_s[c]));
            let expect_scat = ss / st * (1.0 - (-st * l as f64).exp());
            let expect_pass = (-st * l as f64).exp();
            let ((a, sa), (b, sb)) = (stats(&scat[c]), stats(&pass[c]));
            assert!((a - expect_scat).abs() < 5.0 * sa, "channel {c}: scattered {a} +- {sa} vs {expect_scat}");
            assert!((b - expect_pass).abs() < 5.0 * sb, "channel {c}: passed {b} +- {sb} vs {expect_pass}");
        }
    }
}

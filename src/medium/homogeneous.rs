//! The homogeneous medium: absorption and scattering coefficients per
//! colour channel (per scene unit), its Beer–Lambert transmittance and
//! its free-flight distance sampling.
//!
//! Distances in a chromatic medium (sigma_t differing per channel) are
//! sampled by the density of one channel, and each sample reports every
//! channel's density of having drawn it, so that a path can weight its
//! channels by the balance heuristic over "which channel drew it" (the
//! spectral MIS of [`super::SpectralMis`]): every channel's estimate stays
//! unbiased, with no per-channel re-render. In a grey medium the weights
//! reduce to the albedo (a scattering) and 1 (passing through).

use super::{FreeFlight, HenyeyGreenstein};
use crate::color::Rgb;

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
    /// interacts, by the density of `channel`: t = -ln(1 - u) /
    /// sigma_t,channel; past `t_max` the path passes. The sample carries
    /// every channel's density of having drawn it, for the spectral MIS
    /// (see the module doc and [`super::SpectralMis`]).
    #[must_use]
    pub fn sample_distance(&self, t_max: f32, channel: usize, u: f32) -> FreeFlight {
        let sigma_t = self.sigma_t();
        let sc = sigma_t[channel];
        let t = if sc > 0.0 { -(1.0 - u).ln() / sc } else { f32::INFINITY };
        let scattered = t < t_max;
        let t = t.min(t_max);
        let tr = self.transmittance(t);
        if scattered {
            // Each channel's density sigma_t,c e^(-sigma_t,c t).
            FreeFlight { t, scattered, f: self.sigma_s * tr, pdf: sigma_t * tr }
        } else {
            // Each channel's probability of passing, e^(-sigma_t,c t_max).
            FreeFlight { t, scattered, f: tr, pdf: tr }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::{Pass, Rng};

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
            let s = m.sample_distance(f32::INFINITY, rng.below(3) as usize, rng.f32());
            assert!(s.scattered);
            assert!((s.weight() - Rgb::splat(0.75)).abs().max_element() < 1e-5, "grey weight is the albedo");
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
            let s = m.sample_distance(l, rng.below(3) as usize, rng.f32());
            for c in 0..3 {
                let w = f64::from(s.weight()[c]);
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

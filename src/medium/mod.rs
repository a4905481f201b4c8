//! Participating media, the models: the Henyey–Greenstein phase function
//! ([`phase`]), the homogeneous medium ([`homogeneous`]) and the density
//! grid read from a `.vol` file ([`grid`]), behind one [`Medium`] that the
//! transport code asks three things: where along a ray segment light next
//! interacts (free-flight sampling, with the throughput factor that keeps
//! every colour channel unbiased), what fraction of light crosses a
//! segment (transmittance), and the coefficients at a point.
//!
//! Where a medium is (outside every closed shape, or inside one) is the
//! scene's business; a medium here fills all space, and a grid's density
//! is zero outside its box.

pub mod grid;
pub mod homogeneous;
pub mod phase;

pub use grid::{DensityGrid, GridMedium};
pub use homogeneous::Homogeneous;
pub use phase::HenyeyGreenstein;

use crate::color::Rgb;
use crate::math::{Ray, Vec3};
use crate::sampling::Rng;

/// A free-flight sample along a ray segment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FreeFlight {
    /// The distance reached: where it scatters (or is absorbed), or the
    /// segment's end.
    pub t: f32,
    /// Whether it scatters at `t` (false: it passes the whole segment, or
    /// was absorbed, and then `f` is 0).
    pub scattered: bool,
    /// What the sample contributes per channel: sigma_s e^(-sigma_t t) at a
    /// scattering, e^(-sigma_t t_max) passing.
    pub f: Rgb,
    /// Each channel's density of drawing the sample (all ones when the
    /// sampling was the same for every channel, as in grids: `f` is then
    /// the whole weight).
    pub pdf: Rgb,
}

impl FreeFlight {
    /// The sample's weight by the one-sample MIS over the channels that
    /// could have drawn it: f / (mean of the channels' densities).
    #[must_use]
    pub fn weight(&self) -> Rgb {
        let p = self.pdf.element_sum() / 3.0;
        if p > 0.0 { self.f / p } else { Rgb::ZERO }
    }
}

/// The spectral MIS of a whole path (as in hero-wavelength rendering): one
/// channel, chosen per path, draws every distance, and the path's
/// throughput is weighted by the balance heuristic over the three
/// channels' densities of the whole path, f / mean_c (product of p_c),
/// instead of per sample. Per sample, the weights of a long path in a
/// strongly chromatic medium multiply into a variance that grows with every
/// event; per path, each channel's weight stays below 3 times its albedo
/// to the power of the events. `r` holds the channels' path densities
/// relative to their mean.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpectralMis {
    /// The channel that samples distances.
    pub channel: usize,
    r: Rgb,
}

impl SpectralMis {
    /// A path's channel chosen by uniform `u`.
    #[must_use]
    pub fn new(u: f32) -> Self {
        SpectralMis { channel: ((u * 3.0) as usize).min(2), r: Rgb::ONE }
    }

    /// The factor a free-flight sample multiplies the path's throughput by,
    /// and the densities it adds to the path.
    pub fn weigh(&mut self, sample: &FreeFlight) -> Rgb {
        let rp = self.r * sample.pdf;
        let mean = rp.element_sum() / 3.0;
        if mean <= 0.0 {
            return Rgb::ZERO;
        }
        self.r = rp / mean;
        sample.f / mean
    }
}

/// A participating medium.
#[derive(Debug, Clone, PartialEq)]
pub enum Medium {
    /// Constant coefficients.
    Homogeneous(Homogeneous),
    /// Coefficients that follow a density grid.
    Grid(Box<GridMedium>),
}

impl Medium {
    /// Its phase function.
    #[must_use]
    pub fn phase(&self) -> HenyeyGreenstein {
        match self {
            Medium::Homogeneous(h) => h.phase,
            Medium::Grid(g) => g.phase,
        }
    }

    /// Where light travelling along `ray` first interacts before `t_max`
    /// (free-flight sampling by `channel`'s density for a homogeneous
    /// medium, spectral delta tracking for a grid), with what it carries.
    pub fn sample_distance(&self, ray: &Ray, t_max: f32, channel: usize, rng: &mut Rng) -> FreeFlight {
        match self {
            Medium::Homogeneous(h) => h.sample_distance(t_max, channel, rng.f32()),
            Medium::Grid(g) => g.sample_distance(ray, t_max, rng),
        }
    }

    /// The fraction of light that crosses `ray` from its origin to `t_max`:
    /// exact for a homogeneous medium, an unbiased estimate (ratio
    /// tracking) for a grid.
    pub fn transmittance(&self, ray: &Ray, t_max: f32, rng: &mut Rng) -> Rgb {
        match self {
            Medium::Homogeneous(h) => h.transmittance(t_max),
            Medium::Grid(g) => g.transmittance(ray, t_max, rng),
        }
    }

    /// The stretch of `ray` before `t_max` where the medium can be dense:
    /// all of it for a homogeneous medium, the part inside a grid's box.
    #[must_use]
    pub fn extent(&self, ray: &Ray, t_max: f32) -> Option<(f32, f32)> {
        match self {
            Medium::Homogeneous(_) => Some((0.0, t_max)),
            Medium::Grid(g) => g.clip(ray, t_max),
        }
    }

    /// The scattering coefficient at `p`.
    #[must_use]
    pub fn sigma_s(&self, p: Vec3) -> Rgb {
        match self {
            Medium::Homogeneous(h) => h.sigma_s,
            Medium::Grid(g) => g.sigma_s * g.density(p),
        }
    }

    /// The extinction coefficient at `p`.
    #[must_use]
    pub fn sigma_t(&self, p: Vec3) -> Rgb {
        match self {
            Medium::Homogeneous(h) => h.sigma_t(),
            Medium::Grid(g) => (g.sigma_a + g.sigma_s) * g.density(p),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::Pass;

    /// Spectral MIS over a whole path is unbiased per channel: a path that
    /// crosses a chromatic slab of thickness L1, scattering in it or not,
    /// and then a second of thickness L2, carries in expectation
    /// e^(-sigma_t (L1 + L2)) (passing both) and sigma_s / sigma_t (1 -
    /// e^(-sigma_t L1)) e^(-sigma_t L2) (scattering in the first, passing
    /// the second). Tolerance: 5 standard errors per channel.
    #[test]
    fn spectral_mis_over_a_path_is_unbiased_per_channel() {
        let h = Homogeneous {
            sigma_a: Rgb::new(0.1, 0.6, 0.05),
            sigma_s: Rgb::new(1.2, 0.2, 2.5),
            phase: HenyeyGreenstein { g: 0.0 },
        };
        let m = Medium::Homogeneous(h);
        let (l1, l2) = (0.7f32, 0.4f32);
        let ray = Ray::new(Vec3::ZERO, Vec3::X);
        let mut rng = Rng::new(51, Pass::Test, 0, 0);
        let n = 400_000;
        let (mut both, mut first) = (vec![Vec::new(); 3], vec![Vec::new(); 3]);
        for _ in 0..n {
            let mut mis = SpectralMis::new(rng.f32());
            let a = m.sample_distance(&ray, l1, mis.channel, &mut rng);
            let wa = mis.weigh(&a);
            let b = m.sample_distance(&ray, l2, mis.channel, &mut rng);
            let wb = mis.weigh(&b);
            for c in 0..3 {
                let passed = if !b.scattered { f64::from(wa[c] * wb[c]) } else { 0.0 };
                both[c].push(if a.scattered { 0.0 } else { passed });
                first[c].push(if a.scattered { passed } else { 0.0 });
            }
        }
        let stats = |v: &[f64]| {
            let mean = v.iter().sum::<f64>() / v.len() as f64;
            let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (v.len() - 1) as f64;
            (mean, (var / v.len() as f64).sqrt())
        };
        for c in 0..3 {
            let (st, ss) = (f64::from(h.sigma_t()[c]), f64::from(h.sigma_s[c]));
            let (l1, l2) = (f64::from(l1), f64::from(l2));
            let expect_both = (-st * (l1 + l2)).exp();
            let expect_first = ss / st * (1.0 - (-st * l1).exp()) * (-st * l2).exp();
            let ((a, sa), (b, sb)) = (stats(&both[c]), stats(&first[c]));
            assert!((a - expect_both).abs() < 5.0 * sa, "channel {c}: passing {a} +- {sa} vs {expect_both}");
            assert!((b - expect_first).abs() < 5.0 * sb, "channel {c}: scattering {b} +- {sb} vs {expect_first}");
        }
    }
}

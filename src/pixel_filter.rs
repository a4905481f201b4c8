//! Pixel filters, as distributions of film positions: each camera sample
//! lands at pixel centre + an offset drawn from the filter's density and
//! counts, with weight 1, toward its own pixel only (filter importance
//! sampling). So every sample's value is independent of its neighbours'
//! (same bits at any thread count, no splatting across tiles), and a
//! filter wider than a pixel blurs as it should, by where samples land.
//!
//! - `box`: uniform over the pixel (offsets in [-1/2, 1/2)^2).
//! - `tent`: the separable triangle of half-width `radius` pixels
//!   (default 1), f(x) = max(0, 1 - |x| / radius) per axis.
//! - `tent-2x2`: smallpt's filter: the pixel split into 2 x 2 subpixels,
//!   one chosen uniformly, then a tent of half-width one subpixel about
//!   its centre: per axis, offsets in [-3/4, 3/4).
//! - `gaussian`: pbrt's, separable, per axis exp(-x^2 / 2 sigma^2) less
//!   its value at the radius, zero beyond it; offsets by inverting its
//!   closed-form distribution (erf) by bisection.

use crate::math::Vec2;

/// A pixel filter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PixelFilter {
    /// Uniform over the pixel.
    Box,
    /// Separable triangle of the given half-width (pixels).
    Tent {
        /// Half-width in pixels (> 0).
        radius: f32,
    },
    /// smallpt's 2 x 2 subpixel tents.
    Tent2x2,
    /// A truncated Gaussian, shifted to reach zero at its radius.
    Gaussian {
        /// Radius in pixels (> 0).
        radius: f32,
        /// Standard deviation in pixels (> 0).
        sigma: f32,
    },
}

/// The error function (Abramowitz and Stegun 7.1.26: within 1.5e-7).
fn erf(x: f64) -> f64 {
    let t = 1.0 / (1.0 + 0.327_591_1 * x.abs());
    let poly =
        t * (0.254_829_592 + t * (-0.284_496_736 + t * (1.421_413_741 + t * (-1.453_152_027 + t * 1.061_405_429))));
    let y = 1.0 - poly * (-x * x).exp();
    if x >= 0.0 { y } else { -y }
}

/// The Gaussian filter along one axis: its value at `x` (unnormalised),
/// and its integral from -radius to `x`. Where sigma is wide against the
/// radius the closed form's two terms nearly cancel, so there the
/// integral is summed from the exponential's series instead (term by
/// term, g = sum over n >= 1 of (-1)^n (x^2n - r^2n) / (n! (2 sigma^2)^n)).
fn gaussian_axis(x: f64, radius: f64, sigma: f64) -> (f64, f64) {
    let (r, a) = (radius, 1.0 / (2.0 * sigma * sigma));
    let floor = (-r * r * a).exp();
    let x = x.clamp(-r, r);
    let value = ((-x * x * a).exp() - floor).max(0.0);
    if r * r * a < 2.0 {
        // Terms fall as (r^2 a)^n / n!: 40 of them leave under 1e-16.
        let (mut sum, mut coef) = (0.0, 1.0);
        let (mut x2n, mut r2n) = (1.0, 1.0);
        for n in 1..40 {
            coef *= -a / f64::from(n);
            x2n *= x * x;
            r2n *= r * r;
            let odd = f64::from(2 * n + 1);
            sum += coef * ((x2n * x + r2n * r) / odd - r2n * (x + r));
        }
        return (value, sum);
    }
    let s2 = sigma * std::f64::consts::SQRT_2;
    let integral = sigma * (std::f64::consts::PI / 2.0).sqrt() * (erf(x / s2) - erf(-r / s2)) - floor * (x + r);
    (value, integral)
}

/// An offset along one axis of the Gaussian filter from a uniform `u`:
/// the inverse of its distribution, by bisection.
fn gaussian_offset(u: f32, radius: f32, sigma: f32) -> f32 {
    let (r, s) = (f64::from(radius), f64::from(sigma));
    let total = gaussian_axis(r, r, s).1;
    let goal = f64::from(u) * total;
    let (mut lo, mut hi) = (-r, r);
    for _ in 0..48 {
        let mid = 0.5 * (lo + hi);
        if gaussian_axis(mid, r, s).1 < goal {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    (0.5 * (lo + hi)) as f32
}

/// A tent offset of half-width 1 from a uniform `u` (inverse CDF).
fn unit_tent(u: f32) -> f32 {
    let r = 2.0 * u;
    if r < 1.0 { r.sqrt() - 1.0 } else { 1.0 - (2.0 - r).sqrt() }
}

impl PixelFilter {
    /// The offset from the pixel centre (pixels) for uniforms `u`.
    #[must_use]
    pub fn offset(self, u: Vec2) -> Vec2 {
        match self {
            PixelFilter::Box => u - Vec2::splat(0.5),
            PixelFilter::Tent { radius } => Vec2::new(unit_tent(u.x), unit_tent(u.y)) * radius,
            PixelFilter::Tent2x2 => {
                // The first half of each uniform picks the subpixel, the
                // rest (rescaled) the tent: one uniform per axis.
                let axis = |u: f32| {
                    let (sub, v) = if u < 0.5 { (-0.25, 2.0 * u) } else { (0.25, 2.0 * u - 1.0) };
                    sub + 0.5 * unit_tent(v.min(1.0 - f32::EPSILON))
                };
                Vec2::new(axis(u.x), axis(u.y))
            }
            PixelFilter::Gaussian { radius, sigma } => {
                Vec2::new(gaussian_offset(u.x, radius, sigma), gaussian_offset(u.y, radius, sigma))
            }
        }
    }

    /// How far from the pixel centre (pixels, along each axis) its
    /// offsets reach.
    #[must_use]
    pub fn radius(self) -> f32 {
        match self {
            PixelFilter::Box => 0.5,
            PixelFilter::Tent { radius } => radius,
            PixelFilter::Tent2x2 => 0.75,
            PixelFilter::Gaussian { radius, .. } => radius,
        }
    }

    /// How far beyond the film's edge (pixels) camera samples reach: a
    /// filter wider than a pixel makes the border pixels look past it.
    #[must_use]
    pub fn reach(self) -> f32 {
        (self.radius() - 0.5).max(0.0)
    }

    /// The filter's density at offset `d` (per pixel^2): what a light
    /// path's contribution landing at `d` from a pixel's centre gives
    /// that pixel.
    #[must_use]
    pub fn density(self, d: Vec2) -> f32 {
        let tent = |x: f32, r: f32| (1.0 - x.abs() / r).max(0.0) / r;
        match self {
            PixelFilter::Box => {
                if d.x.abs() <= 0.5 && d.y.abs() <= 0.5 {
                    1.0
                } else {
                    0.0
                }
            }
            PixelFilter::Tent { radius } => tent(d.x, radius) * tent(d.y, radius),
            PixelFilter::Tent2x2 => {
                let axis = |x: f32| 0.5 * (tent(x + 0.25, 0.5) + tent(x - 0.25, 0.5));
                axis(d.x) * axis(d.y)
            }
            PixelFilter::Gaussian { radius, sigma } => {
                let (r, s) = (f64::from(radius), f64::from(sigma));
                let total = gaussian_axis(r, r, s).1;
                let axis = |x: f32| {
                    if x.abs() > radius { 0.0 } else { gaussian_axis(f64::from(x), r, s).0 / total }
                };
                (axis(d.x) * axis(d.y)) as f32
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::{Pass, Rng};

    #[test]
    fn offsets_follow_each_filters_density() {
        // A histogram of offsets along x (the axes are independent and
        // alike) against the marginal density integrated over each bin:
        // chi-square over 40 bins, p > 1e-4 (Wilson-Hilferty for the
        // quantile: 40 bins give a bound of about 80).
        for filter in [
            PixelFilter::Box,
            PixelFilter::Tent { radius: 1.0 },
            PixelFilter::Tent { radius: 2.0 },
            PixelFilter::Tent2x2,
            PixelFilter::Gaussian { radius: 1.5, sigma: 0.5 },
            PixelFilter::Gaussian { radius: 1.0, sigma: 2.0 },
            PixelFilter::Gaussian { radius: 1.0, sigma: 100.0 },
        ] {
            let extent = filter.radius();
            let (bins, n) = (40usize, 200_000usize);
            let mut counts = vec![0f64; bins];
            let mut rng = Rng::new(1, Pass::Test, 0, 0);
            for _ in 0..n {
                let d = filter.offset(rng.vec2());
                assert!(d.x.abs() <= extent + 1e-6 && d.y.abs() <= extent + 1e-6, "{filter:?}: {d}");
                let b = (((d.x + extent) / (2.0 * extent)) * bins as f32) as usize;
                counts[b.min(bins - 1)] += 1.0;
            }
            let marginal = |x: f32| {
                // Integrate the density over y by the midpoint rule.
                (0..400)
                    .map(|j| filter.density(Vec2::new(x, -extent + 2.0 * extent * (j as f32 + 0.5) / 400.0)))
                    .sum::<f32>()
                    * 2.0
                    * extent
                    / 400.0
            };
            let mut chi2 = 0.0;
            for (b, c) in counts.iter().enumerate() {
                let width = 2.0 * extent / bins as f32;
                let p: f32 =
                    (0..50).map(|k| marginal(-extent + width * (b as f32 + (k as f32 + 0.5) / 50.0))).sum::<f32>()
                        * width
                        / 50.0;
                let e = f64::from(p) * n as f64;
                chi2 += (c - e).powi(2) / e;
            }
            assert!(chi2 < 80.0, "{filter:?}: chi-square {chi2} over {bins} bins");
        }
    }
}

//! Microfacet pieces shared by the glossy models: the normalised Beckmann
//! distribution of half-vectors (roughness m = RMS slope), its importance
//! sampling, and Cook and Torrance's geometric attenuation; the GGX
//! distribution with Smith's masking and visible-normal sampling (rough
//! glass).

use super::{BsdfSample, Lobe, Shading};
use crate::color::{Rgb, luminance};
use crate::math::{Frame, Vec2, Vec3, reflect};
use crate::sampling::{cosine_hemisphere, cosine_hemisphere_pdf};
use std::f32::consts::PI;

/// Beckmann's distribution, normalised so that the integral of D(h) cos
/// theta_h over the hemisphere is 1.
#[derive(Debug, Clone, Copy)]
pub struct Beckmann {
    /// RMS slope of the microfacets.
    pub m: f32,
}

impl Beckmann {
    /// D(h) for a half-vector at cos theta_h from the normal.
    #[must_use]
    pub fn d(&self, cos_h: f32) -> f32 {
        if cos_h <= 0.0 {
            return 0.0;
        }
        let c2 = cos_h * cos_h;
        let tan2 = (1.0 - c2) / c2;
        let m2 = self.m * self.m;
        (-tan2 / m2).exp() / (PI * m2 * c2 * c2)
    }

    /// A half-vector (local, z = normal) with density D(h) cos theta_h.
    #[must_use]
    pub fn sample_h(&self, u: Vec2) -> Vec3 {
        let tan2 = -self.m * self.m * (1.0 - u.x).max(1e-12).ln();
        let cos = 1.0 / (1.0 + tan2).sqrt();
        let sin = (1.0 - cos * cos).max(0.0).sqrt();
        let phi = 2.0 * PI * u.y;
        Vec3::new(sin * phi.cos(), sin * phi.sin(), cos)
    }

    /// Density of [`Self::sample_h`] (solid angle of h).
    #[must_use]
    pub fn pdf_h(&self, cos_h: f32) -> f32 {
        self.d(cos_h) * cos_h.max(0.0)
    }
}

/// The GGX (Trowbridge–Reitz) distribution of microfacet normals,
/// isotropic, with Smith's height-correlated shadowing-masking; pbrt-v4's
/// `roughness` r is alpha = sqrt(r) under its remapping.
#[derive(Debug, Clone, Copy)]
pub struct Ggx {
    /// Width alpha (the RMS slope is alpha / sqrt 2).
    pub alpha: f32,
}

impl Ggx {
    /// D(m) for a local normal m (z up): alpha^2 / (pi cos^4 (alpha^2 +
    /// tan^2)^2).
    #[must_use]
    pub fn d(&self, m: Vec3) -> f32 {
        let c2 = m.z * m.z;
        if m.z <= 0.0 || c2 == 0.0 {
            return 0.0;
        }
        let tan2 = (1.0 - c2).max(0.0) / c2;
        let a2 = self.alpha * self.alpha;
        a2 / (PI * c2 * c2 * (a2 + tan2) * (a2 + tan2))
    }

    /// Smith's Lambda of direction `w` (local).
    fn lambda(&self, w: Vec3) -> f32 {
        let c2 = w.z * w.z;
        if c2 == 0.0 {
            return f32::INFINITY;
        }
        let tan2 = (1.0 - c2).max(0.0) / c2;
        0.5 * ((1.0 + self.alpha * self.alpha * tan2).sqrt() - 1.0)
    }

    /// The fraction of microfacets facing `w` that `w` sees.
    #[must_use]
    pub fn g1(&self, w: Vec3) -> f32 {
        1.0 / (1.0 + self.lambda(w))
    }

    /// Height-correlated masking and shadowing of the pair.
    #[must_use]
    pub fn g(&self, wo: Vec3, wi: Vec3) -> f32 {
        1.0 / (1.0 + self.lambda(wo) + self.lambda(wi))
    }

    /// Density of [`Self::sample_visible`]: G1(wo) max(0, wo.m) D(m) / |cos_o|.
    #[must_use]
    pub fn pdf_visible(&self, wo: Vec3, m: Vec3) -> f32 {
        if wo.z == 0.0 {
            return 0.0;
        }
        self.g1(wo) / wo.z.abs() * self.d(m) * wo.dot(m).abs()
    }

    /// A normal m (z > 0) of the microfacets `wo` sees, in proportion to
    /// their projected area toward it (Heitz 2018: the visible half of a
    /// stretched hemisphere). A `wo` below the surface samples as its
    /// mirror image above.
    #[must_use]
    pub fn sample_visible(&self, wo: Vec3, u: Vec2) -> Vec3 {
        let mut wh = Vec3::new(self.alpha * wo.x, self.alpha * wo.y, wo.z).normalize();
        if wh.z < 0.0 {
            wh = -wh;
        }
        let t1 = if wh.z < 0.99999 { Vec3::Z.cross(wh).normalize() } else { Vec3::X };
        let t2 = wh.cross(t1);
        let (r, phi) = (u.x.sqrt(), 2.0 * PI * u.y);
        let (px, mut py) = (r * phi.cos(), r * phi.sin());
        // Squeeze the disc's far half onto the part of the hemisphere
        // the stretched direction sees.
        let h = (1.0 - px * px).max(0.0).sqrt();
        let s = 0.5 * (1.0 + wh.z);
        py = (1.0 - s) * h + s * py;
        let pz = (1.0 - px * px - py * py).max(0.0).sqrt();
        let nh = t1 * px + t2 * py + wh * pz;
        Vec3::new(self.alpha * nh.x, self.alpha * nh.y, nh.z.max(1e-6)).normalize()
    }
}

/// Cook and Torrance's geometric attenuation (shadowing and masking by
/// V-grooves): min(1, 2 (n.h)(n.v) / (v.h), 2 (n.h)(n.l) / (v.h)).
#[must_use]
pub fn cook_torrance_g(n_h: f32, n_v: f32, n_l: f32, v_h: f32) -> f32 {
    if v_h <= 0.0 {
        return 0.0;
    }
    (2.0 * n_h * n_v / v_h).min(2.0 * n_h * n_l / v_h).clamp(0.0, 1.0)
}

/// A Lambertian lobe plus a glossy lobe sampled through its half-vector:
/// what Cook–Torrance and Ward share. Sampling picks the glossy lobe with
/// probability proportional to the lobes' colours; [`mixture_pdf`] and
/// [`mixture_sample`] do the rest once for both models.
pub(super) trait HalfVectorLobe {
    /// Diffuse reflectance.
    fn albedo(&self) -> Rgb;
    /// The glossy lobe's colour.
    fn specular(&self) -> Rgb;
    /// The local frame (z = `n`) the half-vector density is written in.
    fn frame(&self, n: Vec3) -> Frame;
    /// Density of a local half-vector.
    fn pdf_h(&self, h: Vec3) -> f32;
    /// A local half-vector drawn with density `pdf_h`.
    fn sample_h(&self, u: Vec2) -> Vec3;
    /// f(wo, wi) without the cosine.
    fn eval(&self, sh: &Shading, wo: Vec3, wi: Vec3) -> Rgb;

    /// Probability of sampling the glossy lobe.
    fn glossy_prob(&self) -> f32 {
        let (s, d) = (luminance(self.specular()), luminance(self.albedo()));
        if s + d <= 0.0 { 0.5 } else { s / (s + d) }
    }
}

/// The mixture's solid-angle density of `wi`.
pub(super) fn mixture_pdf(m: &impl HalfVectorLobe, sh: &Shading, wo: Vec3, wi: Vec3) -> f32 {
    if !sh.same_side(wo, wi) {
        return 0.0;
    }
    let n = sh.facing(wo);
    let cos_i = n.dot(wi);
    if cos_i <= 0.0 || n.dot(wo) <= 0.0 {
        return 0.0;
    }
    let p = m.glossy_prob();
    let frame = m.frame(n);
    let glossy = (wo + wi).try_normalize().map_or(0.0, |h| reflected_pdf(m.pdf_h(frame.to_local(h)), wo.dot(h)));
    (1.0 - p) * cosine_hemisphere_pdf(cos_i) + p * glossy
}

/// Sample the mixture: the glossy lobe by its half-vector, else the cosine.
pub(super) fn mixture_sample(
    m: &impl HalfVectorLobe,
    sh: &Shading,
    wo: Vec3,
    u: Vec2,
    u_lobe: f32,
) -> Option<BsdfSample> {
    let n = sh.facing(wo);
    if n.dot(wo) <= 0.0 {
        return None;
    }
    let frame = m.frame(n);
    let (wi, lobe) = if u_lobe < m.glossy_prob() {
        (reflect(wo, frame.to_world(m.sample_h(u))), Lobe::GLOSSY_REFLECTION)
    } else {
        (frame.to_world(cosine_hemisphere(u)), Lobe::DIFFUSE_REFLECTION)
    };
    let pdf = mixture_pdf(m, sh, wo, wi);
    if pdf <= 0.0 {
        return None;
    }
    let weight = m.eval(sh, wo, wi) * (n.dot(wi).abs() / pdf);
    Some(BsdfSample { wi, weight, pdf, lobe, radiance_scale: 1.0 })
}

/// The density of a reflected direction when its half-vector was drawn
/// with density `pdf_h`: pdf_h / (4 |wo . h|).
#[must_use]
pub fn reflected_pdf(pdf_h: f32, wo_dot_h: f32) -> f32 {
    if wo_dot_h.abs() < 1e-12 { 0.0 } else { pdf_h / (4.0 * wo_dot_h.abs()) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn beckmann_is_normalised() {
        // Midpoint rule over theta in [0, pi/2): 2 pi int D cos sin dtheta = 1.
        for m in [0.05f32, 0.1, 0.2, 0.5, 1.0] {
            let d = Beckmann { m };
            let n = 200_000;
            let integral: f64 = (0..n)
                .map(|i| {
                    let t = (f64::from(i) + 0.5) / f64::from(n) * std::f64::consts::FRAC_PI_2;
                    f64::from(d.d(t.cos() as f32)) * t.cos() * t.sin()
                })
                .sum::<f64>()
                * std::f64::consts::FRAC_PI_2
                / f64::from(n)
                * 2.0
                * std::f64::consts::PI;
            assert!((integral - 1.0).abs() < 1e-3, "m = {m}: {integral}");
        }
    }

    #[test]
    fn shadowing_is_a_fraction() {
        assert_eq!(cook_torrance_g(1.0, 1.0, 1.0, 1.0), 1.0);
        let g = cook_torrance_g(0.9, 0.1, 0.8, 0.5);
        assert!(g > 0.0 && g < 1.0);
    }
}

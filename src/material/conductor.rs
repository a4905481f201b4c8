//! Metals: reflection only, by the exact Fresnel equations of a complex
//! index eta + i k per colour channel (so the colour whitens toward
//! grazing angles), from a smooth surface (a delta lobe) or a rough one
//! (GGX microfacets with Smith masking, sampled by visible normals: the
//! microfacet model of pbrt-v4's "conductor").

use super::microfacet::Ggx;
use super::{BsdfSample, Lobe, Shading, fresnel};
use crate::color::Rgb;
use crate::math::{Frame, Vec2, Vec3, reflect};

/// A conductor.
#[derive(Debug, Clone)]
pub struct Conductor {
    /// Real part of the index, per channel.
    pub eta: Rgb,
    /// Extinction, per channel.
    pub k: Rgb,
    /// The microfacets, or `None` for a smooth surface.
    pub dist: Option<Ggx>,
}

/// A complex index (eta, k) with reflectance `r` at normal incidence and
/// an "edge tint" `g` in [0, 1] that sets how it whitens toward grazing
/// (Gulbrandsen 2014's mapping: g = 1 gives the smallest eta, as real
/// metals have; g = 0 a dielectric of k = 0).
#[must_use]
pub fn index_from_reflectance(r: f32, g: f32) -> (f32, f32) {
    let r = r.clamp(0.0, 0.9999);
    let g = g.clamp(0.0, 1.0);
    let sr = r.sqrt();
    let n = g * (1.0 - r) / (1.0 + r) + (1.0 - g) * (1.0 + sr) / (1.0 - sr);
    let k2 = (r * (n + 1.0).powi(2) - (n - 1.0).powi(2)) / (1.0 - r);
    (n, k2.max(0.0).sqrt())
}

impl Conductor {
    /// Reflectance at incidence cosine `cos`.
    #[must_use]
    pub fn fresnel(&self, cos: f32) -> Rgb {
        Rgb::new(
            fresnel::conductor(cos, self.eta.x, self.k.x),
            fresnel::conductor(cos, self.eta.y, self.k.y),
            fresnel::conductor(cos, self.eta.z, self.k.z),
        )
    }

    /// wo and wi in the frame of the side wo lies on, if both lie there.
    fn local(sh: &Shading, wo: Vec3, wi: Vec3) -> Option<(Vec3, Vec3)> {
        if !sh.same_side(wo, wi) {
            return None;
        }
        let frame = Frame::from_normal(sh.facing(wo));
        let (wo, wi) = (frame.to_local(wo), frame.to_local(wi));
        (wo.z > 0.0 && wi.z > 0.0).then_some((wo, wi))
    }

    pub(super) fn eval(&self, sh: &Shading, wo: Vec3, wi: Vec3) -> Rgb {
        let Some(dist) = self.dist else { return Rgb::ZERO };
        let Some((wo, wi)) = Self::local(sh, wo, wi) else { return Rgb::ZERO };
        let Some(m) = (wo + wi).try_normalize() else { return Rgb::ZERO };
        self.fresnel(wo.dot(m)) * (dist.d(m) * dist.g(wo, wi) / (4.0 * wo.z * wi.z))
    }

    pub(super) fn pdf(&self, sh: &Shading, wo: Vec3, wi: Vec3) -> f32 {
        let Some(dist) = self.dist else { return 0.0 };
        let Some((wo, wi)) = Self::local(sh, wo, wi) else { return 0.0 };
        let Some(m) = (wo + wi).try_normalize() else { return 0.0 };
        dist.pdf_visible(wo, m) / (4.0 * wo.dot(m).abs())
    }

    pub(super) fn sample(&self, sh: &Shading, wo: Vec3, u: Vec2) -> Option<BsdfSample> {
        let n = sh.facing(wo);
        let Some(dist) = self.dist else {
            return Some(BsdfSample::mirror(wo, n, self.fresnel(wo.dot(n).abs()), 1.0));
        };
        let frame = Frame::from_normal(n);
        let wo_l = frame.to_local(wo);
        if wo_l.z <= 0.0 {
            return None;
        }
        let m = dist.sample_visible(wo_l, u);
        let wi_l = reflect(wo_l, m);
        if wi_l.z <= 0.0 {
            return None;
        }
        let wi = frame.to_world(wi_l);
        let pdf = self.pdf(sh, wo, wi);
        if pdf <= 0.0 || !pdf.is_finite() {
            return None;
        }
        let f = self.eval(sh, wo, wi);
        Some(BsdfSample { wi, weight: f * (wi_l.z / pdf), pdf, lobe: Lobe::GLOSSY_REFLECTION, radiance_scale: 1.0 })
    }
}

#[cfg(test)]
mod tests {
    use super::super::Material;
    use super::super::test_support::check_all;
    use super::*;

    /// Gold's index in linear sRGB's three bands.
    fn gold(alpha: Option<f32>) -> Conductor {
        Conductor {
            eta: Rgb::new(0.143, 0.374, 1.442),
            k: Rgb::new(3.983, 2.385, 1.603),
            dist: alpha.map(|alpha| Ggx { alpha }),
        }
    }

    #[test]
    fn rough_metal_passes_the_shared_checks() {
        for alpha in [0.15, 0.5] {
            check_all(&Material::Conductor(gold(Some(alpha))), (16, 32));
        }
    }

    #[test]
    fn an_index_from_a_reflectance_reflects_it() {
        for r in [0.05f32, 0.5, 0.95] {
            for g in [0.0f32, 0.5, 1.0] {
                let (n, k) = index_from_reflectance(r, g);
                assert!((fresnel::conductor(1.0, n, k) - r).abs() < 1e-4, "r {r} g {g}: {n} {k}");
            }
        }
        // The edge tint lowers the reflectance near grazing.
        let at = |g| {
            let (n, k) = index_from_reflectance(0.5, g);
            fresnel::conductor(0.2, n, k)
        };
        assert!(at(1.0) > at(0.0), "{} {}", at(1.0), at(0.0));
    }

    #[test]
    fn smooth_metal_reflects_its_fresnel_colour() {
        let g = gold(None);
        let sh = Shading { n: Vec3::Z, ng: Vec3::Z };
        let s = g.sample(&sh, Vec3::Z, Vec2::ZERO).unwrap();
        assert!((s.wi - Vec3::Z).length() < 1e-6 && s.lobe.is_specular());
        let f0 = |eta: f32, k: f32| ((eta - 1.0).powi(2) + k * k) / ((eta + 1.0).powi(2) + k * k);
        assert!((s.weight.x - f0(0.143, 3.983)).abs() < 1e-5 && s.weight.x > s.weight.z);
        // Toward grazing the colour whitens.
        let grazing = g.sample(&sh, Vec3::new(0.995, 0.0, 0.0999).normalize(), Vec2::ZERO).unwrap();
        assert!(grazing.weight.z > s.weight.z + 0.3, "{}", grazing.weight);
    }
}

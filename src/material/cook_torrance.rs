//! Cook–Torrance: a Lambertian lobe plus a microfacet specular lobe,
//!
//! f = albedo / pi + specular D G F / (4 (n.l)(n.v)),
//!
//! with the normalised Beckmann D (roughness = Beckmann m), Cook and
//! Torrance's G, and the exact unpolarised dielectric Fresnel F at the
//! half-vector (index `ior`). Sampling mixes the cosine lobe and Beckmann
//! half-vector sampling, in proportion to the lobes' colours.
//!
//! | key | default | meaning |
//! |---|---|---|
//! | albedo | [0, 0, 0] | diffuse reflectance |
//! | specular | [1, 1, 1] | specular colour |
//! | roughness | 0.2 | Beckmann m |
//! | ior | 1.5 | index of the Fresnel term |

use super::microfacet::{Beckmann, HalfVectorLobe, cook_torrance_g, mixture_pdf, mixture_sample};
use super::{BsdfSample, Shading, fresnel};
use crate::color::Rgb;
use crate::math::{Frame, Vec2, Vec3};
use std::f32::consts::FRAC_1_PI;

/// The Cook–Torrance model.
#[derive(Debug, Clone)]
pub struct CookTorrance {
    /// Diffuse reflectance.
    pub albedo: Rgb,
    /// Specular colour.
    pub specular: Rgb,
    /// Half-vector distribution.
    pub dist: Beckmann,
    /// Index of refraction of the Fresnel term.
    pub ior: f32,
}

impl HalfVectorLobe for CookTorrance {
    fn albedo(&self) -> Rgb {
        self.albedo
    }

    fn specular(&self) -> Rgb {
        self.specular
    }

    fn frame(&self, n: Vec3) -> Frame {
        Frame::from_normal(n)
    }

    fn pdf_h(&self, h: Vec3) -> f32 {
        self.dist.pdf_h(h.z)
    }

    fn sample_h(&self, u: Vec2) -> Vec3 {
        self.dist.sample_h(u)
    }

    fn eval(&self, sh: &Shading, wo: Vec3, wi: Vec3) -> Rgb {
        if !sh.same_side(wo, wi) {
            return Rgb::ZERO;
        }
        let n = sh.facing(wo);
        let (cos_o, cos_i) = (n.dot(wo), n.dot(wi));
        if cos_o <= 0.0 || cos_i <= 0.0 {
            return Rgb::ZERO;
        }
        let Some(h) = (wo + wi).try_normalize() else { return self.albedo * FRAC_1_PI };
        let (n_h, v_h) = (n.dot(h), wo.dot(h));
        let d = self.dist.d(n_h);
        let g = cook_torrance_g(n_h, cos_o, cos_i, v_h);
        let f = fresnel::dielectric(v_h, 1.0, self.ior);
        self.albedo * FRAC_1_PI + self.specular * (d * g * f / (4.0 * cos_i * cos_o))
    }
}

impl CookTorrance {
    pub(super) fn pdf(&self, sh: &Shading, wo: Vec3, wi: Vec3) -> f32 {
        mixture_pdf(self, sh, wo, wi)
    }

    pub(super) fn sample(&self, sh: &Shading, wo: Vec3, u: Vec2, u_lobe: f32) -> Option<BsdfSample> {
        mixture_sample(self, sh, wo, u, u_lobe)
    }
}

#[cfg(test)]
mod tests {
    use super::super::Material;
    use super::super::test_support::check_all;
    use super::*;

    /// A roughness series, pure specular and mixed with a diffuse lobe.
    fn models() -> Vec<Material> {
        [(0.0, 1.0, 0.1), (0.0, 1.0, 0.3), (0.5, 0.5, 0.6), (0.3, 1.0, 1.0)]
            .map(|(a, s, m)| {
                Material::CookTorrance(CookTorrance {
                    albedo: Rgb::splat(a),
                    specular: Rgb::splat(s),
                    dist: Beckmann { m },
                    ior: 1.5,
                })
            })
            .to_vec()
    }

    #[test]
    fn sampling_pdf_reciprocity_and_energy() {
        for m in models() {
            check_all(&m, (20, 40));
        }
    }

    #[test]
    fn fresnel_rises_to_one_at_grazing() {
        let ct = CookTorrance { albedo: Rgb::ZERO, specular: Rgb::ONE, dist: Beckmann { m: 0.2 }, ior: 1.5 };
        let sh = Shading { n: Vec3::Z, ng: Vec3::Z };
        let at = |cos: f32| {
            let w = Vec3::new((1.0 - cos * cos).sqrt(), 0.0, cos);
            let mirror = Vec3::new(-w.x, 0.0, w.z);
            ct.eval(&sh, w, mirror).x * (4.0 * cos * cos) / (ct.dist.d(1.0) * cook_torrance_g(1.0, cos, cos, cos))
        };
        assert!((at(1.0) - 0.04).abs() < 1e-3, "F(0) = {}", at(1.0));
        assert!(at(0.05) > 0.5, "F near grazing = {}", at(0.05));
    }
}

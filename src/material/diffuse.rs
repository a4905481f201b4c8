//! Lambertian reflection: f = albedo / pi on the side light arrives from
//! (two-sided), sampled by the cosine-weighted hemisphere.

use super::{BsdfSample, Lobe, Shading};
use crate::color::Rgb;
use crate::math::{Frame, Vec2, Vec3};
use crate::sampling::{cosine_hemisphere, cosine_hemisphere_pdf};
use std::f32::consts::FRAC_1_PI;

/// A Lambertian reflector.
#[derive(Debug, Clone)]
pub struct Diffuse {
    /// Reflectance in [0, 1] per channel.
    pub albedo: Rgb,
}

impl Diffuse {
    pub(super) fn eval(&self, sh: &Shading, wo: Vec3, wi: Vec3) -> Rgb {
        if sh.same_side(wo, wi) { self.albedo * FRAC_1_PI } else { Rgb::ZERO }
    }

    pub(super) fn pdf(&self, sh: &Shading, wo: Vec3, wi: Vec3) -> f32 {
        if sh.same_side(wo, wi) { cosine_hemisphere_pdf(wi.dot(sh.facing(wo))) } else { 0.0 }
    }

    pub(super) fn sample(&self, sh: &Shading, wo: Vec3, u: Vec2) -> Option<BsdfSample> {
        let n = sh.facing(wo);
        let wi = Frame::from_normal(n).to_world(cosine_hemisphere(u));
        let cos = wi.dot(n);
        // A shading normal far from the geometric one can put wi below the surface.
        if cos <= 0.0 || !sh.same_side(wo, wi) {
            return None;
        }
        Some(BsdfSample {
            wi,
            weight: self.albedo,
            pdf: cosine_hemisphere_pdf(cos),
            lobe: Lobe::DIFFUSE_REFLECTION,
            radiance_scale: 1.0,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_support::*;
    use super::super::*;

    #[test]
    fn sampling_pdf_reciprocity_and_energy() {
        check_all(&Material::Diffuse(Diffuse { albedo: Rgb::new(0.2, 0.5, 0.9) }), (20, 40));
    }
}

//! Smooth glass: a delta reflection lobe and a delta refraction lobe, chosen
//! in proportion to the Fresnel reflectance (exact unpolarised, or Schlick's
//! approximation where a scene asks for it to match a renderer that uses
//! it), so the weight of either is 1 (times the tint for refraction): no
//! energy is lost or made.
//!
//! The front side (normal direction) is outside, index 1; the inside has
//! index `ior`. Radiance is not invariant across refraction (L / eta^2 is):
//! a camera path's refraction weight carries (eta_o / eta_i)^2, the indices
//! on the sides of wo and wi; photons carry flux, which needs no such factor.

use super::{BsdfSample, Lobe, Shading, Transport, fresnel};
use crate::color::Rgb;
use crate::math::Vec3;

/// How a dielectric computes its reflectance.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FresnelModel {
    /// The exact unpolarised Fresnel equations.
    Exact,
    /// Schlick's approximation (smallpt's).
    Schlick,
}

/// A smooth dielectric interface.
#[derive(Debug, Clone)]
pub struct Dielectric {
    /// Index of refraction inside.
    pub ior: f32,
    /// Colour multiplied in at each refraction.
    pub tint: Rgb,
    /// The reflectance formula.
    pub fresnel: FresnelModel,
}

impl Dielectric {
    pub(super) fn sample(&self, sh: &Shading, wo: Vec3, u_lobe: f32, mode: Transport) -> Option<BsdfSample> {
        let entering = wo.dot(sh.ng) >= 0.0;
        let (eta_i, eta_t) = if entering { (1.0, self.ior) } else { (self.ior, 1.0) };
        let n = sh.facing(wo);
        let cos_o = wo.dot(n).max(0.0);
        let f = match self.fresnel {
            FresnelModel::Exact => fresnel::dielectric(cos_o, eta_i, eta_t),
            FresnelModel::Schlick => fresnel::schlick(cos_o, eta_i, eta_t),
        };
        if u_lobe < f {
            return Some(BsdfSample::mirror(wo, n, Rgb::ONE, f));
        }
        // f < 1 here, so Snell gives a direction, except when rounding puts
        // the ray exactly at the critical angle: then it is total internal
        // reflection after all (weight 1, as the lobe pdf is not divided out).
        let Some(wi) = fresnel::refract(wo, n, eta_i / eta_t) else {
            return Some(BsdfSample::mirror(wo, n, Rgb::ONE, 1.0 - f));
        };
        let scale = match mode {
            Transport::Radiance => (eta_i / eta_t) * (eta_i / eta_t),
            Transport::Importance => 1.0,
        };
        Some(BsdfSample {
            wi,
            weight: self.tint * scale,
            pdf: 1.0 - f,
            lobe: Lobe::SPECULAR_TRANSMISSION,
            radiance_scale: scale,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::{Pass, Rng};

    #[test]
    fn lobes_are_chosen_by_fresnel() {
        // At normal incidence 4 % reflect: the reflected fraction of n
        // choices has standard error sqrt(0.04 * 0.96 / n); 5 sigma bound.
        let g = Dielectric { ior: 1.5, tint: Rgb::ONE, fresnel: FresnelModel::Exact };
        let sh = Shading { n: Vec3::Z, ng: Vec3::Z };
        let mut rng = Rng::new(0, Pass::Test, 0, 0);
        let n = 100_000;
        let mut reflected = 0;
        for _ in 0..n {
            let s = g.sample(&sh, Vec3::Z, rng.f32(), Transport::Importance).unwrap();
            if s.wi.z > 0.0 {
                reflected += 1;
            } else {
                assert!((s.wi - -Vec3::Z).length() < 1e-6 && s.weight == Rgb::ONE);
            }
        }
        let frac = f64::from(reflected) / f64::from(n);
        assert!((frac - 0.04).abs() < 5.0 * (0.04 * 0.96 / f64::from(n)).sqrt(), "{frac}");
    }

    #[test]
    fn total_internal_reflection_inside() {
        let g = Dielectric { ior: 1.5, tint: Rgb::ONE, fresnel: FresnelModel::Exact };
        let sh = Shading { n: Vec3::Z, ng: Vec3::Z };
        // Inside (below the surface), 60 degrees from the normal: past critical.
        let wo = Vec3::new(0.866, 0.0, -0.5);
        for u in [0.0, 0.5, 0.999] {
            let s = g.sample(&sh, wo, u, Transport::Radiance).unwrap();
            assert!((s.wi - Vec3::new(-0.866, 0.0, -0.5)).length() < 1e-5, "{:?}", s.wi);
        }
    }

    #[test]
    fn radiance_scales_by_the_squared_index_ratio() {
        let g = Dielectric { ior: 1.5, tint: Rgb::new(1.0, 0.5, 0.25), fresnel: FresnelModel::Exact };
        let sh = Shading { n: Vec3::Z, ng: Vec3::Z };
        let s = g.sample(&sh, Vec3::Z, 0.99, Transport::Radiance).unwrap();
        assert!((s.weight - Rgb::new(1.0, 0.5, 0.25) / 2.25).length() < 1e-6);
    }
}

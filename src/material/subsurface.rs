//! A translucent material: the dipole BSSRDF (Jensen et al. 2001) under a
//! smooth dielectric boundary of relative index eta.
//!
//! Light leaves such a surface two ways. The boundary's Fresnel reflection
//! is a delta lobe, followed by recursion like a mirror of reflectance
//! F(eta, cos theta). The rest enters, diffuses, and leaves elsewhere:
//! L_o(x_o, w_o) = (1/pi) F_t(eta, w_o) sum_i R_d(|x_i - x_o|) E_i A_i, the
//! sum over irradiance sample points (see the `bssrdf` module),
//! whose E_i is Fresnel-weighted irradiance. That term is not a BRDF of
//! the point alone, so `eval` and `pdf` are zero: integrators add it
//! themselves.
//!
//! Photons (Transport::Importance) reflect with probability F; the rest
//! are stored where they enter (for the sample points' irradiance) and
//! leave again from the same point, cosine-distributed with power scaled by
//! the total diffuse reflectance R_d. Moving the exit point by the photon's
//! diffusion distance is left out: it only shifts where light that left a
//! translucent object lands on *other* surfaces by a few mean free paths.

use super::{BsdfSample, Lobe, Shading, fresnel};
use crate::color::Rgb;
use crate::material::dipole::DipoleRgb;
use crate::math::{Frame, Vec2, Vec3};
use crate::sampling::cosine_hemisphere;

/// The subsurface model.
#[derive(Debug, Clone)]
pub struct Subsurface {
    /// The dipole of each colour channel, in scene units.
    pub dipole: DipoleRgb,
    /// Relative index of the boundary.
    pub eta: f32,
    /// The hierarchy's solid-angle error bound.
    pub max_error: f32,
}

impl Subsurface {
    /// Fresnel reflectance of the boundary for light arriving (or leaving)
    /// at `cos` from the normal, from outside.
    #[must_use]
    pub fn reflectance(&self, cos: f32) -> f32 {
        fresnel::dielectric(cos.abs(), 1.0, self.eta)
    }

    /// Fresnel transmittance F_t = 1 - F.
    #[must_use]
    pub fn transmittance(&self, cos: f32) -> f32 {
        1.0 - self.reflectance(cos)
    }

    pub(super) fn sample(&self, sh: &Shading, wo: Vec3, u: Vec2, u_lobe: f32, photon: bool) -> Option<BsdfSample> {
        let n = sh.facing(wo);
        let cos = n.dot(wo);
        if cos <= 0.0 {
            return None;
        }
        let f = self.reflectance(cos);
        if !photon {
            // Camera paths: the specular part only (the diffusion term is
            // added by the integrator).
            return Some(BsdfSample::mirror(wo, n, Rgb::splat(f), 1.0));
        }
        if u_lobe < f {
            return Some(BsdfSample::mirror(wo, n, Rgb::ONE, f));
        }
        let wi = Frame::from_normal(n).to_world(cosine_hemisphere(u));
        let pdf = (1.0 - f) * wi.dot(n) * std::f32::consts::FRAC_1_PI;
        Some(BsdfSample { wi, weight: self.dipole.total(), pdf, lobe: Lobe::DIFFUSE_REFLECTION, radiance_scale: 1.0 })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::material::dipole::preset;
    use crate::sampling::{Pass, Rng};

    fn marble() -> Subsurface {
        let (_, s, a) = preset("marble").unwrap();
        Subsurface { dipole: DipoleRgb::new(*s, *a, 1.3, 1.0).unwrap(), eta: 1.3, max_error: 0.05 }
    }

    #[test]
    fn camera_rays_see_the_fresnel_reflection_only() {
        let m = marble();
        let sh = Shading { n: Vec3::Z, ng: Vec3::Z };
        let wo = Vec3::new(0.6, 0.0, 0.8);
        let s = m.sample(&sh, wo, Vec2::splat(0.5), 0.99, false).unwrap();
        assert!(s.lobe.is_specular() && (s.wi - Vec3::new(-0.6, 0.0, 0.8)).length() < 1e-6);
        assert!((s.weight.x - m.reflectance(0.8)).abs() < 1e-7);
        // Normal incidence: F(0) = ((eta - 1) / (eta + 1))^2.
        assert!((m.reflectance(1.0) - (0.3f32 / 2.3).powi(2)).abs() < 1e-6);
    }

    #[test]
    fn photons_reflect_with_probability_f_and_leave_with_the_total_reflectance() {
        let m = marble();
        let sh = Shading { n: Vec3::Z, ng: Vec3::Z };
        let wo = Vec3::new(0.8, 0.0, 0.6);
        let f = f64::from(m.reflectance(0.6));
        let mut rng = Rng::new(4, Pass::Test, 0, 0);
        let n = 100_000;
        let (mut reflected, mut flux) = (0u32, Rgb::ZERO);
        for _ in 0..n {
            let s = m.sample(&sh, wo, rng.vec2(), rng.f32(), true).unwrap();
            if s.lobe.is_specular() {
                reflected += 1;
                flux += s.weight;
            } else {
                assert!(s.wi.z > 0.0);
                flux += s.weight;
            }
        }
        // The reflected fraction is binomial(n, F): within 5 standard errors.
        let frac = f64::from(reflected) / f64::from(n);
        assert!((frac - f).abs() < 5.0 * (f * (1.0 - f) / f64::from(n)).sqrt(), "{frac} vs {f}");
        // Mean flux out: F + (1 - F) R_d per channel; each photon carries 1
        // or R_d, so the spread is (1 - R_d) times the binomial's.
        let expect = Rgb::splat(f as f32) + m.dipole.total() * (1.0 - f as f32);
        let got = flux / n as f32;
        let spread = (1.0 - m.dipole.total().min_element()) * (f * (1.0 - f) / f64::from(n)).sqrt() as f32;
        assert!(((got - expect).abs().max_element()) < 5.0 * spread + 1e-5, "{got} vs {expect}");
    }
}

//! A translucent material: the dipole BSSRDF (Jensen et al. 2001) under a
//! smooth dielectric boundary of relative index eta.
//!
//! Light leaves such a surface two ways. The boundary's Fresnel reflection
//! is a delta lobe, followed by recursion like a mirror of reflectance
//! F(eta, cos theta). The rest enters, diffuses, and leaves elsewhere:
//! L_o(x_o, w_o) = (1/pi) F_t(eta, w_o) sum_i R_d(|x_i - x_o|) E_i A_i, the
//! sum over irradiance sample points (see [`crate::bssrdf::irradiance`]),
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

use super::{BsdfSample, Shading, fresnel};
use crate::bssrdf::dipole::DipoleRgb;
use crate::color::Rgb;
use crate::math::{Frame, Vec2, Vec3, reflect};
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
            return Some(BsdfSample {
                wi: reflect(wo, n),
                weight: Rgb::splat(f),
                pdf: 1.0,
                delta: true,
                radiance_scale: 1.0,
            });
        }
        if u_lobe < f {
            return Some(BsdfSample { wi: reflect(wo, n), weight: Rgb::ONE, pdf: f, delta: true, radiance_scale: 1.0 });
        }
        let wi = Frame::from_normal(n).to_world(cosine_hemisphere(u));
        let pdf = (1.0 - f) * wi.dot(n) * std::f32::consts::FRAC_1_PI;
        Some(BsdfSample { wi, weight: self.dipole.total(), pdf, delta: false, radiance_scale: 1.0 })
    }
}

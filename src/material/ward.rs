//! Ward's anisotropic model (1992): a Lambertian lobe plus
//!
//! f_s = specular / (4 pi a_x a_y sqrt(cos_i cos_o))
//!       exp(-tan^2 theta_h (cos^2 phi_h / a_x^2 + sin^2 phi_h / a_y^2)),
//!
//! with X the tangent projected onto the surface and Y = N x X. The
//! specular lobe is sampled by the model's own inversion (Walter 2005):
//! phi_h = atan(a_y / a_x tan(2 pi u2)), tan^2 theta_h = -ln u1 /
//! (cos^2 phi_h / a_x^2 + sin^2 phi_h / a_y^2), whose density in h is
//! exp(...) / (pi a_x a_y cos^3 theta_h).
//!
//! | key | default | meaning |
//! |---|---|---|
//! | albedo | [0, 0, 0] | diffuse reflectance |
//! | specular | [0.5, 0.5, 0.5] | specular reflectance |
//! | alpha_x, alpha_y | 0.1, 0.1 | roughness along X and Y |
//! | tangent | [1, 0, 0] | direction of X, projected onto the surface |

use super::microfacet::{HalfVectorLobe, mixture_pdf, mixture_sample};
use super::{BsdfSample, Shading};
use crate::color::Rgb;
use crate::math::{Frame, Vec2, Vec3};
use std::f32::consts::{FRAC_1_PI, PI};

/// The Ward model.
#[derive(Debug, Clone)]
pub struct Ward {
    /// Diffuse reflectance.
    pub albedo: Rgb,
    /// Specular reflectance.
    pub specular: Rgb,
    /// Roughness along X.
    pub alpha_x: f32,
    /// Roughness along Y.
    pub alpha_y: f32,
    /// The tangent before projection (unit).
    pub tangent: Vec3,
}

impl Ward {
    /// The exponent's factor and the h density's common part for local h.
    fn lobe(&self, h: Vec3) -> f32 {
        if h.z <= 0.0 {
            return 0.0;
        }
        let e = ((h.x / self.alpha_x).powi(2) + (h.y / self.alpha_y).powi(2)) / (h.z * h.z);
        (-e).exp()
    }

    pub(super) fn pdf(&self, sh: &Shading, wo: Vec3, wi: Vec3) -> f32 {
        mixture_pdf(self, sh, wo, wi)
    }

    pub(super) fn sample(&self, sh: &Shading, wo: Vec3, u: Vec2, u_lobe: f32) -> Option<BsdfSample> {
        mixture_sample(self, sh, wo, u, u_lobe)
    }
}

impl HalfVectorLobe for Ward {
    fn albedo(&self) -> Rgb {
        self.albedo
    }

    fn specular(&self) -> Rgb {
        self.specular
    }

    /// The local frame (X, Y, N) at a point with normal `n`.
    fn frame(&self, n: Vec3) -> Frame {
        match (self.tangent - n * n.dot(self.tangent)).try_normalize() {
            Some(x) => Frame { x, y: n.cross(x), z: n },
            // Tangent along the normal: any tangent will do.
            None => Frame::from_normal(n),
        }
    }

    fn pdf_h(&self, hl: Vec3) -> f32 {
        if hl.z <= 0.0 { 0.0 } else { self.lobe(hl) / (PI * self.alpha_x * self.alpha_y * hl.z.powi(3)) }
    }

    /// A half-vector (local) by the model's inversion.
    fn sample_h(&self, u: Vec2) -> Vec3 {
        let (ax, ay) = (self.alpha_x, self.alpha_y);
        let a = 2.0 * PI * u.y;
        let phi = (ay * a.sin()).atan2(ax * a.cos());
        let (s, c) = phi.sin_cos();
        let tan2 = -(1.0 - u.x).max(1e-12).ln() / (c * c / (ax * ax) + s * s / (ay * ay));
        let cos = 1.0 / (1.0 + tan2).sqrt();
        let sin = (1.0 - cos * cos).max(0.0).sqrt();
        Vec3::new(sin * c, sin * s, cos)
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
        let hl = self.frame(n).to_local(h);
        let spec = self.lobe(hl) / (4.0 * PI * self.alpha_x * self.alpha_y * (cos_i * cos_o).sqrt());
        self.albedo * FRAC_1_PI + self.specular * spec
    }
}

#[cfg(test)]
mod tests {
    use super::super::Material;
    use super::super::test_support::check_all;
    use super::*;

    /// Isotropic and anisotropic lobes, the tangent along and across.
    fn models() -> Vec<Material> {
        [
            (0.0, 0.5, 0.1, 0.1, Vec3::X),
            (0.0, 0.5, 0.1, 0.35, Vec3::X),
            (0.0, 0.5, 0.1, 0.35, Vec3::Y),
            (0.4, 0.3, 0.5, 0.25, Vec3::new(1.0, 1.0, 0.0).normalize()),
        ]
        .map(|(a, s, ax, ay, t)| {
            Material::Ward(Ward {
                albedo: Rgb::splat(a),
                specular: Rgb::splat(s),
                alpha_x: ax,
                alpha_y: ay,
                tangent: t,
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
    fn the_half_vector_density_integrates_to_one() {
        // int pdf_h(h) dh over the hemisphere = 1, by a midpoint rule.
        let w = Ward { albedo: Rgb::ZERO, specular: Rgb::ONE, alpha_x: 0.1, alpha_y: 0.3, tangent: Vec3::X };
        let (nt, np) = (2000, 400);
        let mut sum = 0.0f64;
        for i in 0..nt {
            let t = (i as f64 + 0.5) / nt as f64 * std::f64::consts::FRAC_PI_2;
            for j in 0..np {
                let p = (j as f64 + 0.5) / np as f64 * 2.0 * std::f64::consts::PI;
                let h = Vec3::new((t.sin() * p.cos()) as f32, (t.sin() * p.sin()) as f32, t.cos() as f32);
                sum += f64::from(w.pdf_h(h)) * t.sin();
            }
        }
        let integral = sum * std::f64::consts::FRAC_PI_2 / nt as f64 * 2.0 * std::f64::consts::PI / np as f64;
        assert!((integral - 1.0).abs() < 2e-3, "{integral}");
    }

    #[test]
    fn the_highlight_stretches_across_the_rougher_axis() {
        // With alpha_y > alpha_x the lobe is wider in the Y-Z plane.
        let w = Ward { albedo: Rgb::ZERO, specular: Rgb::ONE, alpha_x: 0.1, alpha_y: 0.3, tangent: Vec3::X };
        let sh = Shading { n: Vec3::Z, ng: Vec3::Z };
        let tilt = |axis: Vec3| (Vec3::Z + 0.3 * axis).normalize();
        let (along_x, along_y) = (w.eval(&sh, Vec3::Z, tilt(Vec3::X)), w.eval(&sh, Vec3::Z, tilt(Vec3::Y)));
        assert!(along_y.x > 5.0 * along_x.x, "{along_x} vs {along_y}");
    }
}

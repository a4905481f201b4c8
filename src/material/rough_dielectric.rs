//! Rough glass: Walter, Marschner, Li and Torrance's (2007) microfacet
//! model of reflection and refraction through a rough dielectric
//! interface, with the GGX (Trowbridge–Reitz) distribution of normals and
//! the Smith height-correlated shadowing-masking term, sampled by visible
//! normals (Heitz 2018): a microfacet normal m seen from wo, then
//! reflection about it with probability F(wo.m) or refraction through it.
//!
//! As for smooth glass, the front side (normal direction) is outside,
//! index 1, and the inside has index `ior`. `eval` is the BSDF radiance
//! travels by (light arriving along wi leaving along wo); across a
//! refraction it carries the factor (eta_o / eta_i)^2 of the two sides'
//! indices, and light paths, which carry flux, use its adjoint f(wi, wo).
//! Single scattering only: light that would bounce between microfacets is
//! lost (a few per cent at alpha 0.3, more when rougher), as in pbrt-v4.

use super::microfacet::Ggx;
use super::{BsdfSample, Lobe, Shading, Transport, fresnel};
use crate::color::Rgb;
use crate::math::{Frame, Vec2, Vec3, reflect};

/// A rough dielectric interface.
#[derive(Debug, Clone)]
pub struct RoughDielectric {
    /// Index of refraction inside.
    pub ior: f32,
    /// Colour multiplied in at each refraction.
    pub tint: Rgb,
    /// The microfacet normals.
    pub dist: Ggx,
}

/// wo and wi in the shading frame (z the front normal), and the ratio of
/// the index on wi's side to that on wo's (1 for a reflection).
struct Local {
    wo: Vec3,
    wi: Vec3,
    etap: f32,
    reflect: bool,
}

impl RoughDielectric {
    fn local(&self, sh: &Shading, wo: Vec3, wi: Vec3) -> Option<Local> {
        let frame = Frame::from_normal(sh.n);
        let (wo, wi) = (frame.to_local(wo), frame.to_local(wi));
        if wo.z == 0.0 || wi.z == 0.0 {
            return None;
        }
        let reflect = wo.z * wi.z > 0.0;
        let etap = if reflect {
            1.0
        } else if wo.z > 0.0 {
            self.ior
        } else {
            1.0 / self.ior
        };
        Some(Local { wo, wi, etap, reflect })
    }

    /// The generalised half vector of a pair, on the front side, or
    /// `None` for a pair no microfacet joins (back-facing ones).
    fn half(l: &Local) -> Option<Vec3> {
        let m = (l.wi * l.etap + l.wo).try_normalize()?;
        let m = if m.z < 0.0 { -m } else { m };
        // Both directions on the microfacet's sides their macro side says.
        if m.dot(l.wi) * l.wi.z < 0.0 || m.dot(l.wo) * l.wo.z < 0.0 {
            return None;
        }
        Some(m)
    }

    /// Fresnel reflectance at the microfacet for light along `w` (local).
    fn fresnel(&self, w: Vec3, m: Vec3) -> f32 {
        let cos = w.dot(m);
        if cos >= 0.0 { fresnel::dielectric(cos, 1.0, self.ior) } else { fresnel::dielectric(-cos, self.ior, 1.0) }
    }

    /// f(wo, wi) for radiance, without the cosine.
    pub(super) fn eval(&self, sh: &Shading, wo: Vec3, wi: Vec3) -> Rgb {
        let Some(l) = self.local(sh, wo, wi) else { return Rgb::ZERO };
        let Some(m) = Self::half(&l) else { return Rgb::ZERO };
        // Across a refraction the Fresnel term is the same from either
        // side; taken from the outside one (no total internal reflection
        // there), f keeps its reciprocity to rounding even where 1 - F is
        // small.
        let outside = if l.reflect || l.wo.z > 0.0 { l.wo } else { l.wi };
        let f = self.fresnel(outside, m);
        let (d, g) = (self.dist.d(m), self.dist.g(l.wo, l.wi));
        if l.reflect {
            return Rgb::splat(d * g * f / (4.0 * l.wo.z.abs() * l.wi.z.abs()));
        }
        let denom = (l.wi.dot(m) + l.wo.dot(m) / l.etap).powi(2) * l.wi.z.abs() * l.wo.z.abs();
        let ft = d * (1.0 - f) * g * (l.wi.dot(m) * l.wo.dot(m) / denom).abs();
        // Radiance is squeezed by (eta_o / eta_i)^2 across the refraction.
        self.tint * (ft / (l.etap * l.etap))
    }

    /// Density of `sample`'s wi (solid angle).
    pub(super) fn pdf(&self, sh: &Shading, wo: Vec3, wi: Vec3) -> f32 {
        let Some(l) = self.local(sh, wo, wi) else { return 0.0 };
        let Some(m) = Self::half(&l) else { return 0.0 };
        let r = self.fresnel(l.wo, m);
        let pm = self.dist.pdf_visible(l.wo, m);
        if l.reflect {
            pm / (4.0 * l.wo.dot(m).abs()) * r
        } else {
            let denom = (l.wi.dot(m) + l.wo.dot(m) / l.etap).powi(2);
            pm * l.wi.dot(m).abs() / denom * (1.0 - r)
        }
    }

    /// A microfacet normal seen from wo, then reflection (probability F)
    /// or refraction through it.
    pub(super) fn sample(&self, sh: &Shading, wo: Vec3, u: Vec2, u_lobe: f32, mode: Transport) -> Option<BsdfSample> {
        let frame = Frame::from_normal(sh.n);
        let wo_l = frame.to_local(wo);
        if wo_l.z == 0.0 {
            return None;
        }
        let m = self.dist.sample_visible(wo_l, u);
        let r = self.fresnel(wo_l, m);
        let wi_l = if u_lobe < r {
            let wi = reflect(wo_l, m);
            if wi.z * wo_l.z <= 0.0 {
                return None;
            }
            wi
        } else {
            // Refract through m from wo's side of it (the +m side is
            // the outside, index 1); past the critical angle F is 1 and
            // this branch is not taken but for rounding.
            let (n, eta) = if wo_l.dot(m) >= 0.0 { (m, 1.0 / self.ior) } else { (-m, self.ior) };
            let wi = fresnel::refract(wo_l, n, eta)?;
            if wi.z * wo_l.z >= 0.0 {
                return None;
            }
            wi
        };
        let wi = frame.to_world(wi_l);
        let pdf = self.pdf(sh, wo, wi);
        if pdf <= 0.0 || !pdf.is_finite() {
            return None;
        }
        let reflected = wi_l.z * wo_l.z > 0.0;
        let cos = wi_l.z.abs();
        let (f, scale) = match (reflected, mode) {
            (true, _) => (self.eval(sh, wo, wi), 1.0),
            (false, Transport::Radiance) => {
                let etap = if wo_l.z > 0.0 { self.ior } else { 1.0 / self.ior };
                (self.eval(sh, wo, wi), 1.0 / (etap * etap))
            }
            // Flux: the adjoint, f(wi, wo).
            (false, Transport::Importance) => (self.eval(sh, wi, wo), 1.0),
        };
        Some(BsdfSample {
            wi,
            weight: f * (cos / pdf),
            pdf,
            lobe: if reflected { Lobe::GLOSSY_REFLECTION } else { Lobe::GLOSSY_TRANSMISSION },
            radiance_scale: scale,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::super::Material;
    use super::super::test_support::{check_chi_square, check_sample_consistency, tilted};
    use super::*;
    use crate::sampling::{Pass, Rng, uniform_sphere};

    fn glass(alpha: f32) -> Material {
        Material::RoughDielectric(RoughDielectric { ior: 1.5, tint: Rgb::ONE, dist: Ggx { alpha } })
    }

    #[test]
    fn sampling_agrees_with_eval_and_pdf() {
        for alpha in [0.05, 0.3, 0.8] {
            check_sample_consistency(&glass(alpha), &tilted());
        }
        // The refracted lobe bends steeply (its density changes fast
        // toward the horizon): cells fine enough that the 12 x 12
        // midpoint rule integrates the pdf over each to well under the
        // counts' noise.
        for alpha in [0.3, 0.8] {
            check_chi_square(&glass(alpha), &tilted(), (32, 64));
        }
    }

    /// Generalised reciprocity: f(a, b) / eta_a^2 = f(b, a) / eta_b^2,
    /// eta the index on each direction's side.
    #[test]
    fn radiance_reciprocity_carries_the_index_ratio() {
        let m = glass(0.4);
        let sh = tilted();
        let eta = |w: Vec3| if w.dot(sh.n) > 0.0 { 1.0 } else { 1.5f32 };
        let mut rng = Rng::new(5, Pass::Test, 0, 0);
        for _ in 0..2000 {
            let (a, b) = (uniform_sphere(rng.vec2()), uniform_sphere(rng.vec2()));
            let x = m.eval(&sh, a, b) / (eta(a) * eta(a));
            let y = m.eval(&sh, b, a) / (eta(b) * eta(b));
            let scale = x.max(y).max_element();
            assert!((x - y).abs().max_element() <= 1e-4 * scale + 1e-7, "{x} vs {y}");
        }
    }

    /// Energy: from outside, what is reflected plus what is refracted
    /// (as flux) is at most 1 (within 5 standard errors), and nearly 1
    /// for nearly smooth glass, which sends back its Fresnel share. At
    /// alpha 0.3 single scattering loses about 8 % at 72 degrees (light
    /// that would bounce between microfacets): the bound of 15 % only
    /// catches a gross loss.
    #[test]
    fn flux_is_conserved_up_to_the_single_scattering_loss() {
        let sh = tilted();
        let frame = Frame::from_normal(sh.n);
        let mut rng = Rng::new(6, Pass::Test, 0, 0);
        for (alpha, loss) in [(0.02, 0.01), (0.3, 0.15)] {
            let m = glass(alpha);
            for cos in [0.95f32, 0.6, 0.3] {
                let wo = frame.to_world(Vec3::new((1.0 - cos * cos).sqrt(), 0.0, cos));
                let n = 40_000;
                let (mut total, mut back) = (0.0f64, 0.0f64);
                for _ in 0..n {
                    if let Some(s) = m.sample(&sh, wo, rng.vec2(), rng.f32(), Transport::Importance) {
                        total += f64::from(s.weight.x);
                        if s.wi.dot(sh.n) > 0.0 {
                            back += f64::from(s.weight.x);
                        }
                    }
                }
                let (total, back) = (total / f64::from(n), back / f64::from(n));
                // Each weight is at most about 1 (a sample carries
                // F / F or (1 - F) / (1 - F) times G / G1): a standard
                // error of at most 0.5 / sqrt(n).
                assert!(
                    total <= 1.0 + 2.5 / f64::from(n).sqrt() && total > 1.0 - loss,
                    "alpha {alpha}, cos {cos}: {total}"
                );
                if alpha < 0.05 {
                    let f = f64::from(fresnel::dielectric(cos, 1.0, 1.5));
                    assert!((back - f).abs() < 0.01, "alpha {alpha}, cos {cos}: reflected {back} vs Fresnel {f}");
                }
            }
        }
    }
}

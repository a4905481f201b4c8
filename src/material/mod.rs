//! Materials: one `enum Material` with `match` dispatch over the models, each
//! in its own file with `eval`, `sample` and `pdf` side by side.
//!
//! The cosine convention, written once: `eval` returns the BSDF value f
//! alone; callers multiply by |cos theta_i| (against the shading normal).
//! `sample` returns the sampled direction wi, the weight f |cos theta_i| / pdf,
//! the pdf, and whether the lobe is a delta (then pdf is the discrete
//! probability of the lobe and `eval`/`pdf` return zero for it).
//!
//! Directions `wo` and `wi` both point away from the surface.

mod dielectric;
mod diffuse;
pub mod fresnel;
mod mirror;

pub use dielectric::Dielectric;
pub use diffuse::Diffuse;
pub use mirror::Mirror;

use crate::color::Rgb;
use crate::math::{Vec2, Vec3};

/// The local geometry a material sees: unit shading and geometric normals,
/// both on the surface's front side.
#[derive(Debug, Clone, Copy)]
pub struct Shading {
    /// Shading normal (interpolated vertex normal, or the geometric one).
    pub n: Vec3,
    /// Geometric normal.
    pub ng: Vec3,
}

impl Shading {
    /// The shading normal turned to the side `w` lies on (decided by the
    /// geometric normal, so shading normals cannot leak light through).
    #[must_use]
    pub fn facing(&self, w: Vec3) -> Vec3 {
        if w.dot(self.ng) >= 0.0 { self.n } else { -self.n }
    }

    /// Whether `a` and `b` lie on the same side of the surface.
    #[must_use]
    pub fn same_side(&self, a: Vec3, b: Vec3) -> bool {
        (a.dot(self.ng) >= 0.0) == (b.dot(self.ng) >= 0.0)
    }
}

/// What a path carries: radiance (camera paths) or importance (photons).
/// Refraction scales radiance by the squared index ratio but not flux.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Transport {
    /// Camera paths.
    Radiance,
    /// Light paths (photons).
    Importance,
}

/// A sampled scattering direction.
#[derive(Debug, Clone, Copy)]
pub struct BsdfSample {
    /// The sampled direction, away from the surface.
    pub wi: Vec3,
    /// f |cos theta_i| / pdf.
    pub weight: Rgb,
    /// Solid-angle density, or the lobe's probability for a delta lobe.
    pub pdf: f32,
    /// The lobe is a Dirac delta (mirror, smooth glass).
    pub delta: bool,
    /// The factor of `weight` that only rescales radiance across a
    /// refraction ((eta_o / eta_i)^2, else 1). Russian roulette divides it out,
    /// so a path inside glass is not killed for carrying "less" radiance.
    pub radiance_scale: f32,
}

/// A surface's reflectance model.
#[derive(Debug, Clone)]
pub enum Material {
    /// Lambertian.
    Diffuse(Diffuse),
    /// Perfect mirror.
    Mirror(Mirror),
    /// Smooth glass.
    Dielectric(Dielectric),
}

impl Material {
    /// f(wo, wi), without the cosine.
    #[must_use]
    pub fn eval(&self, sh: &Shading, wo: Vec3, wi: Vec3) -> Rgb {
        match self {
            Material::Diffuse(m) => m.eval(sh, wo, wi),
            Material::Mirror(_) | Material::Dielectric(_) => Rgb::ZERO,
        }
    }

    /// Solid-angle density with which `sample` picks `wi` (zero for deltas).
    #[must_use]
    pub fn pdf(&self, sh: &Shading, wo: Vec3, wi: Vec3) -> f32 {
        match self {
            Material::Diffuse(m) => m.pdf(sh, wo, wi),
            Material::Mirror(_) | Material::Dielectric(_) => 0.0,
        }
    }

    /// Sample wi given wo; `u` picks the direction, `u_lobe` the lobe.
    #[must_use]
    pub fn sample(&self, sh: &Shading, wo: Vec3, u: Vec2, u_lobe: f32, mode: Transport) -> Option<BsdfSample> {
        match self {
            Material::Diffuse(m) => m.sample(sh, wo, u),
            Material::Mirror(m) => Some(m.sample(sh, wo)),
            Material::Dielectric(m) => m.sample(sh, wo, u_lobe, mode),
        }
    }

    /// The albedo of a Lambertian material (whose reflected radiance is
    /// albedo / pi times irradiance), else `None`.
    #[must_use]
    pub fn lambert_albedo(&self) -> Option<Rgb> {
        match self {
            Material::Diffuse(d) => Some(d.albedo),
            _ => None,
        }
    }

    /// Whether every lobe is a delta, so light sampling cannot help.
    #[must_use]
    pub fn is_delta(&self) -> bool {
        matches!(self, Material::Mirror(_) | Material::Dielectric(_))
    }
}

#[cfg(test)]
pub(crate) mod test_support {
    //! Checks every model's tests share.
    use super::*;
    use crate::sampling::{Pass, Rng, uniform_sphere};

    /// For random wo and sampled wi: the weight equals eval |cos| / pdf and
    /// pdf agrees with `Material::pdf` (non-delta lobes).
    pub fn check_sample_consistency(m: &Material, sh: &Shading) {
        let mut rng = Rng::new(11, Pass::Test, 0, 0);
        for _ in 0..2000 {
            let wo = uniform_sphere(rng.vec2());
            let Some(s) = m.sample(sh, wo, rng.vec2(), rng.f32(), Transport::Radiance) else {
                continue;
            };
            assert!((s.wi.length() - 1.0).abs() < 1e-4);
            if s.delta {
                continue;
            }
            let pdf = m.pdf(sh, wo, s.wi);
            assert!((pdf - s.pdf).abs() <= 1e-4 * pdf.max(1.0), "pdf {pdf} vs {}", s.pdf);
            let expect = m.eval(sh, wo, s.wi) * s.wi.dot(sh.n).abs() / s.pdf;
            assert!((expect - s.weight).abs().max_element() < 1e-4, "{expect} vs {}", s.weight);
        }
    }

    /// Reciprocity: f(wo, wi) = f(wi, wo).
    pub fn check_reciprocity(m: &Material, sh: &Shading) {
        let mut rng = Rng::new(12, Pass::Test, 0, 0);
        for _ in 0..1000 {
            let (a, b) = (uniform_sphere(rng.vec2()), uniform_sphere(rng.vec2()));
            assert!((m.eval(sh, a, b) - m.eval(sh, b, a)).abs().max_element() < 1e-6);
        }
    }
}

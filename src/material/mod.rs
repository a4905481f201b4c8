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

mod conductor;
mod cook_torrance;
mod dielectric;
mod diffuse;
pub mod dipole;
pub mod fresnel;
pub mod measured;
pub mod microfacet;
mod mirror;
mod rough_dielectric;
mod subsurface;
mod ward;

pub use conductor::{Conductor, index_from_reflectance};
pub use cook_torrance::CookTorrance;
pub use dielectric::{Dielectric, FresnelModel};
pub use diffuse::Diffuse;
pub use measured::Measured;
pub use mirror::Mirror;
pub use rough_dielectric::RoughDielectric;
pub use subsurface::Subsurface;
pub use ward::Ward;

use microfacet::HalfVectorLobe;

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
    /// The lobe sampled: reflection or transmission, and diffuse, glossy
    /// or specular (a Dirac delta: mirror, smooth glass).
    pub lobe: Lobe,
    /// The factor of `weight` that only rescales radiance across a
    /// refraction ((eta_o / eta_i)^2, else 1). Russian roulette divides it out,
    /// so a path inside glass is not killed for carrying "less" radiance.
    pub radiance_scale: f32,
}

/// Lobe flags: which side a sampled direction lies on (reflection or
/// transmission) and how it is spread (diffuse, glossy, or specular, a
/// Dirac delta). A sample carries one side and one spread; a material's
/// [`Material::lobes`] is the union of what it can sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Lobe(u8);

impl Lobe {
    /// Scattered to the side it arrived from.
    pub const REFLECTION: Lobe = Lobe(1);
    /// Scattered through the surface.
    pub const TRANSMISSION: Lobe = Lobe(2);
    /// Spread over the hemisphere (Lambert-like).
    pub const DIFFUSE: Lobe = Lobe(4);
    /// Concentrated about a direction, but with a density.
    pub const GLOSSY: Lobe = Lobe(8);
    /// A Dirac delta: one direction, no density.
    pub const SPECULAR: Lobe = Lobe(16);
    /// Diffuse reflection.
    pub const DIFFUSE_REFLECTION: Lobe = Lobe(1 | 4);
    /// Glossy reflection.
    pub const GLOSSY_REFLECTION: Lobe = Lobe(1 | 8);
    /// Specular (mirror) reflection.
    pub const SPECULAR_REFLECTION: Lobe = Lobe(1 | 16);
    /// Specular transmission (refraction).
    pub const SPECULAR_TRANSMISSION: Lobe = Lobe(2 | 16);
    /// Glossy transmission (refraction through rough glass).
    pub const GLOSSY_TRANSMISSION: Lobe = Lobe(2 | 8);

    /// Whether every flag of `other` is set.
    #[must_use]
    pub fn contains(self, other: Lobe) -> bool {
        self.0 & other.0 == other.0
    }

    /// Whether the lobe is a Dirac delta (no density: light sampling and
    /// MIS cannot find its directions).
    #[must_use]
    pub fn is_specular(self) -> bool {
        self.contains(Lobe::SPECULAR)
    }

    /// Whether no flag is set (no lobe scattered yet).
    #[must_use]
    pub fn is_empty(self) -> bool {
        self.0 == 0
    }
}

impl std::ops::BitOr for Lobe {
    type Output = Lobe;
    fn bitor(self, o: Lobe) -> Lobe {
        Lobe(self.0 | o.0)
    }
}

impl BsdfSample {
    /// A mirror reflection of `wo` about `n` (a delta lobe) of weight
    /// `weight`, chosen with probability `pdf`.
    #[must_use]
    pub fn mirror(wo: Vec3, n: Vec3, weight: Rgb, pdf: f32) -> Self {
        BsdfSample {
            wi: crate::math::reflect(wo, n),
            weight,
            pdf,
            lobe: Lobe::SPECULAR_REFLECTION,
            radiance_scale: 1.0,
        }
    }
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
    /// Rough glass (GGX microfacets).
    RoughDielectric(RoughDielectric),
    /// A metal: complex-index Fresnel, smooth or GGX-rough.
    Conductor(Conductor),
    /// Diffuse plus Cook–Torrance microfacet lobe.
    CookTorrance(CookTorrance),
    /// Diffuse plus Ward's anisotropic lobe.
    Ward(Ward),
    /// A measured isotropic BRDF (MERL format).
    Measured(Box<Measured>),
    /// Translucent: the dipole BSSRDF under a smooth dielectric boundary.
    Subsurface(Box<Subsurface>),
    /// No surface at all: a null boundary that bounds a medium without
    /// scattering. Rays pass it straight (the scene's tracing skips it),
    /// so no integrator ever shades it.
    Interface,
}

/// Glossy lobes narrower than this (Beckmann m, GGX alpha, or Ward's larger alpha) are
/// "sharp": the photon integrator traces them like mirrors (a BSDF-sampled
/// ray plus a shadow ray) instead of estimating them from the photon maps,
/// whose gather radius would blur a highlight that narrow. At m = 0.1 the
/// lobe's half-width is about 6 degrees.
pub const SHARP_ROUGHNESS: f32 = 0.1;

impl Material {
    /// f(wo, wi), without the cosine.
    #[must_use]
    pub fn eval(&self, sh: &Shading, wo: Vec3, wi: Vec3) -> Rgb {
        match self {
            Material::Diffuse(m) => m.eval(sh, wo, wi),
            Material::CookTorrance(m) => m.eval(sh, wo, wi),
            Material::Ward(m) => m.eval(sh, wo, wi),
            Material::Measured(m) => m.eval(sh, wo, wi),
            Material::RoughDielectric(m) => m.eval(sh, wo, wi),
            Material::Conductor(m) => m.eval(sh, wo, wi),
            Material::Mirror(_) | Material::Dielectric(_) | Material::Subsurface(_) | Material::Interface => Rgb::ZERO,
        }
    }

    /// Solid-angle density with which `sample` picks `wi` (zero for deltas).
    #[must_use]
    pub fn pdf(&self, sh: &Shading, wo: Vec3, wi: Vec3) -> f32 {
        match self {
            Material::Diffuse(m) => m.pdf(sh, wo, wi),
            Material::CookTorrance(m) => m.pdf(sh, wo, wi),
            Material::Ward(m) => m.pdf(sh, wo, wi),
            Material::Measured(m) => m.pdf(sh, wo, wi),
            Material::RoughDielectric(m) => m.pdf(sh, wo, wi),
            Material::Conductor(m) => m.pdf(sh, wo, wi),
            Material::Mirror(_) | Material::Dielectric(_) | Material::Subsurface(_) | Material::Interface => 0.0,
        }
    }

    /// Sample wi given wo; `u` picks the direction, `u_lobe` the lobe.
    #[must_use]
    pub fn sample(&self, sh: &Shading, wo: Vec3, u: Vec2, u_lobe: f32, mode: Transport) -> Option<BsdfSample> {
        match self {
            Material::Diffuse(m) => m.sample(sh, wo, u),
            Material::CookTorrance(m) => m.sample(sh, wo, u, u_lobe),
            Material::Ward(m) => m.sample(sh, wo, u, u_lobe),
            Material::Measured(m) => m.sample(sh, wo, u, u_lobe),
            Material::Mirror(m) => Some(m.sample(sh, wo)),
            Material::Dielectric(m) => m.sample(sh, wo, u_lobe, mode),
            Material::RoughDielectric(m) => m.sample(sh, wo, u, u_lobe, mode),
            Material::Conductor(m) => m.sample(sh, wo, u),
            Material::Subsurface(m) => m.sample(sh, wo, u, u_lobe, mode == Transport::Importance),
            Material::Interface => None,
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

    /// Whether a glossy lobe is too sharp for the photon maps (see
    /// [`SHARP_ROUGHNESS`]).
    #[must_use]
    pub fn is_sharp(&self) -> bool {
        match self {
            Material::CookTorrance(m) => m.dist.m < SHARP_ROUGHNESS,
            Material::Ward(m) => m.alpha_x.max(m.alpha_y) < SHARP_ROUGHNESS,
            // Glass of any roughness is traced, as smooth glass is: the
            // maps' density estimates would have to gather through it.
            Material::RoughDielectric(_) => true,
            Material::Conductor(m) => m.dist.is_some_and(|d| d.alpha < SHARP_ROUGHNESS),
            _ => false,
        }
    }

    /// The diffuse albedo a texture may replace (Lambert's, or
    /// cook-torrance's diffuse base), if the model has one.
    #[must_use]
    pub fn albedo(&self) -> Option<Rgb> {
        match self {
            Material::Diffuse(d) => Some(d.albedo),
            Material::CookTorrance(c) => Some(c.albedo),
            _ => None,
        }
    }

    /// This material with its diffuse albedo replaced by `albedo` (held
    /// in [0, 1], so a texture cannot create energy); unchanged if it has
    /// none.
    #[must_use]
    pub fn with_albedo(&self, albedo: Rgb) -> Material {
        let albedo = albedo.clamp(Rgb::ZERO, Rgb::ONE);
        match self {
            Material::Diffuse(_) => Material::Diffuse(Diffuse { albedo }),
            Material::CookTorrance(c) => Material::CookTorrance(CookTorrance { albedo, ..c.clone() }),
            other => other.clone(),
        }
    }

    /// The translucent model, if this is one.
    #[must_use]
    pub fn subsurface(&self) -> Option<&Subsurface> {
        match self {
            Material::Subsurface(m) => Some(m),
            _ => None,
        }
    }

    /// Whether every lobe is a delta, so light sampling cannot help.
    #[must_use]
    pub fn is_delta(&self) -> bool {
        let lobes = self.lobes();
        lobes.is_specular() && !lobes.contains(Lobe::DIFFUSE) && !lobes.contains(Lobe::GLOSSY)
    }

    /// Every lobe `sample` can return.
    #[must_use]
    pub fn lobes(&self) -> Lobe {
        match self {
            Material::Diffuse(_) => Lobe::DIFFUSE_REFLECTION,
            Material::CookTorrance(_) | Material::Ward(_) => Lobe::DIFFUSE_REFLECTION | Lobe::GLOSSY_REFLECTION,
            Material::Measured(_) => Lobe::GLOSSY_REFLECTION,
            Material::Mirror(_) => Lobe::SPECULAR_REFLECTION,
            Material::Dielectric(_) => Lobe::SPECULAR_REFLECTION | Lobe::SPECULAR_TRANSMISSION,
            Material::RoughDielectric(_) => Lobe::GLOSSY_REFLECTION | Lobe::GLOSSY_TRANSMISSION,
            Material::Conductor(m) => {
                if m.dist.is_some() {
                    Lobe::GLOSSY_REFLECTION
                } else {
                    Lobe::SPECULAR_REFLECTION
                }
            }
            Material::Subsurface(_) => Lobe::SPECULAR_REFLECTION | Lobe::DIFFUSE_REFLECTION,
            Material::Interface => Lobe::default(),
        }
    }

    /// Whether it is a null boundary ([`Material::Interface`]).
    #[must_use]
    pub fn is_interface(&self) -> bool {
        matches!(self, Material::Interface)
    }
}

#[cfg(test)]
pub(crate) mod test_support;

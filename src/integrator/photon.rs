//! The photon-map gather pass. Camera rays follow specular surfaces by
//! recursion up to the first non-specular hit x. "Specular" (S below) means
//! a delta lobe (mirror, glass) or a sharp glossy lobe (see
//! [`crate::material::SHARP_ROUGHNESS`]): a highlight that narrow would be
//! blurred by the photon maps' gather disc, so it is ray traced, and the
//! photon pass stores no photon there. The caustic map holds paths through
//! delta surfaces only (L S_delta+ D), so light reaching x by way of a sharp
//! glossy surface is counted by the final-gather rays, which follow such
//! surfaces and add the emission they then meet. Through delta lobes emitters and
//! the background are seen with full weight; at a sharp glossy vertex, in
//! "final" mode, a shadow ray samples direct light and the BSDF-sampled
//! continuation sees emission with the complementary MIS weight (paths
//! L S* E). At x (Lambertian, or glossy rough enough for the maps' full-BRDF
//! estimates):
//!
//! `gather = "direct"`: the global map's radiance estimate gives all light
//! reflected at x, L_r(x, w) = sum f dPhi / (c pi r^2). Paths L (S|D)* D S* E.
//!
//! `gather = "final"` (the default) splits the light arriving at x by the
//! vertex before x, so that each path is counted once:
//! - L x (direct): one shadow ray toward a light chosen by power, weighted
//!   by the power heuristic against BSDF sampling; the BSDF-sampled half is
//!   the final-gather rays that hit an emitter or the background straight
//!   away, with the complementary weight.
//! - L S+ x (caustics): the caustic map's radiance estimate at x.
//! - L ... y S* x, y the last non-delta vertex (indirect): final gathering.
//!   `final_gather_rays` rays drawn from the BSDF at x follow delta surfaces
//!   to their first non-delta hit y, whose reflected radiance toward x comes
//!   from the global map (all light at y), or from the irradiance
//!   precomputed at the global photons when y is Lambertian. What y emits is
//!   not added: seen straight from x it is direct light, seen through delta
//!   surfaces it is a caustic, and both are counted above. Emission met
//!   after a sharp glossy surface is added (no map holds those paths).
//!
//! Translucent surfaces (the dipole BSSRDF) are a delta Fresnel reflection,
//! followed like a mirror, plus diffusion out of the surface, added where
//! the ray meets it: for camera rays, light that entered anywhere on the
//! object, summed over its sample points by the Jensen–Buhler hierarchy
//! ([`crate::bssrdf`]), whose irradiance counts direct light
//! by shadow rays and the rest from the global map's photons that bounced
//! before arriving; for final-gather rays, the same with the irradiance
//! taken as locally uniform (R_d times the nearby mean), an approximation
//! of light seen only after another diffuse bounce.

use super::gather::{GatherPoint, PhotonData, Scratch, final_gather, gather_normal, reflected, walk};
use super::irradiance_cache::IrradianceCache;
use super::{Progress, RayCount, ScatterVertex, Stage, direct_light};
use crate::bssrdf::Translucency;
use crate::color::Rgb;
use crate::error::Result;
use crate::math::Ray;
use crate::photon::{EstimateParams, PhotonMaps, PhotonPassOptions, photon_pass};
use crate::sampler::Sampler;
use crate::scene::Scene;
use crate::settings::{Gather, Settings};

/// The photon integrator: its settings and what [`Self::prepare`] builds
/// before the image (maps, translucency, irradiance cache).
#[derive(Debug)]
pub struct PhotonIntegrator {
    /// Its settings, maps and translucency.
    pub data: PhotonData,
    /// The irradiance cache, when the settings use one.
    pub cache: Option<IrradianceCache>,
}

impl PhotonIntegrator {
    /// Nothing prepared yet.
    #[must_use]
    pub fn new(settings: Settings) -> Self {
        let data = PhotonData { settings, maps: PhotonMaps::default(), translucency: Translucency::default() };
        PhotonIntegrator { data, cache: None }
    }

    /// The photon pass (the global map, and the caustic map when the
    /// gather uses it), the translucency hierarchy over the global map,
    /// and the irradiance cache.
    ///
    /// # Errors
    /// A map or the cache cannot be built.
    pub fn prepare(&mut self, scene: &Scene, progress: &dyn Progress) -> Result<()> {
        let data = &mut self.data;
        let p = &data.settings.photons;
        let (global, caustic) = (p.global, p.caustic_photons_used());
        let volume = if scene.media.is_empty() { 0 } else { p.volume + p.volume_caustic };
        if global + caustic + volume > 0 {
            progress.begin(Stage::Photons, global + caustic + volume);
            let options = PhotonPassOptions::for_settings(p);
            data.maps = photon_pass(scene, &data.settings, global, caustic, options, &|n| progress.advance(n))?;
            progress.end();
        }
        if scene.materials.iter().any(|m| m.subsurface().is_some()) {
            let params = EstimateParams::of(&data.settings.photons);
            data.translucency = Translucency::build(scene, &data.maps.global, &params, data.settings.sampling.seed);
        }
        self.cache = None;
        if self.data.settings.photons.uses_irradiance_cache() {
            self.cache = Some(IrradianceCache::build(scene, &self.data)?);
        }
        Ok(())
    }

    /// Its settings.
    #[must_use]
    pub fn settings(&self) -> &Settings {
        &self.data.settings
    }

    /// Radiance along camera ray `ray` by the gather mode.
    pub fn radiance(
        &self,
        scene: &Scene,
        ray: Ray,
        sampler: &mut Sampler,
        rays: &mut RayCount,
        scratch: &mut Scratch,
    ) -> Rgb {
        let walked = walk(scene, &self.data, ray, sampler, rays);
        let Some(g) = walked.gather else { return walked.l };
        walked.l + g.beta * at_gather_point(scene, self, &g, sampler, rays, scratch)
    }
}

/// The radiance leaving gather point `g` toward the camera.
fn at_gather_point(
    scene: &Scene,
    pi: &PhotonIntegrator,
    g: &GatherPoint,
    sampler: &mut Sampler,
    rays: &mut RayCount,
    scratch: &mut Scratch,
) -> Rgb {
    let photons = &pi.data.settings.photons;
    let params = EstimateParams::of(photons);
    let (hit, wo) = (&g.hit, g.wo);
    let mat = scene.material(hit);
    let mat = &*mat;
    let n = gather_normal(hit, wo);
    if photons.gather == Gather::GlobalEstimate {
        return reflected(&pi.data.maps.global, hit, n, wo, mat, &params, &mut scratch.neighbors);
    }
    let caustics = reflected(&pi.data.maps.caustic, hit, n, wo, mat, &params, &mut scratch.neighbors);
    let n_light = photons.direct_samples;
    let x = ScatterVertex::surface(hit, mat, wo);
    // Lambertian surfaces interpolate the cached irradiance; the shadow rays
    // are then the only estimate of direct light (full weight).
    let cached = match (&pi.cache, mat.lambert_albedo()) {
        (Some(cache), Some(albedo)) => {
            cache.lookup(hit.p, n, &mut scratch.records).map(|e| albedo * std::f32::consts::FRAC_1_PI * e)
        }
        _ => None,
    };
    if let Some(indirect) = cached {
        return direct_light(scene, &x, sampler, rays, n_light, 0) + caustics + indirect;
    }
    let n_gather = photons.final_gather_rays;
    direct_light(scene, &x, sampler, rays, n_light, n_gather)
        + caustics
        + final_gather(scene, &pi.data, hit, wo, mat, sampler, rays, scratch)
}

//! Stochastic progressive photon mapping (Hachisuka and Jensen 2009), in
//! passes: each pass traces camera paths to their visible points (the
//! first surface the maps' estimates can shade, reached through delta and
//! sharp glossy surfaces as the two-pass gather walks them), takes direct
//! light there by a shadow ray and a BSDF sample weighted by the power
//! heuristic, traces a fresh photon pass of its own, and estimates the
//! rest at each visible point from the photons within the pass's radius.
//!
//! The photon map of a pass holds every landing after at least one
//! scattering, caustic and indirect alike (direct light is the shadow
//! rays'). It is kept in a kd-tree for the pass only, then dropped: its
//! memory is that of `photons_per_pass` photons whatever the number of
//! passes, and the lookups from visible points are ordinary fixed-radius
//! queries, which every thread runs on its own pixels, so the image is the
//! same bits at any thread count (splatting photons into a grid of visible
//! points would need atomic float adds, whose order, and so whose bits,
//! depend on the threads).
//!
//! The radius follows one of two schedules ([`RadiusSchedule`]):
//! - global (Knaus and Zwicker 2011): pass i (from 0) gathers with r_i =
//!   r_1 sqrt(prod_(j = 1 .. i) (j + alpha) / (j + 1)), r_1 the initial
//!   radius or [`SPPM_FOOTPRINTS`] pixel footprints at the visible point.
//!   Each pass is then an independent image: the render is their plain
//!   average, and passes rendered on different machines merge exactly.
//! - per-pixel (Hachisuka and Jensen): each pixel keeps its photon count
//!   N, radius r and flux tau; a pass that finds M photons of flux Phi
//!   within r sets N' = N + alpha M, r' = r sqrt(N' / (N + M)), tau' =
//!   (tau + Phi) r'^2 / r^2, and the pixel's indirect radiance is tau /
//!   (passes pi r^2). The statistics couple the passes: such a render
//!   cannot be split.
//!
//! In media, the pass traces its own volume maps, their photons' spheres
//! all of one radius r_v, gathered by the beam estimate. Knaus and
//! Zwicker's schedule keeps each pass's variance growing as (i + 1) / (i +
//! alpha) from the last, so a kernel's radius shrinks as the power of its
//! dimension demands: a point estimate in a volume would take r_v^3 by the
//! ratio r_i^2 / r_1^2, but the beam estimate's kernel is the disc across
//! the ray (each sphere is counted once along the ray, its variance grows
//! as 1 / r_v^2), so r_v^2 shrinks by that ratio, as the surfaces' r^2
//! does. The same sequence holds under both schedules (the beam's radius
//! belongs to a photon, not to a pixel). Single scattering is by shadow
//! rays, as in the two-pass integrator ([`super::volume`]).
//!
//! Every random number of pass i comes from streams keyed by (seed, i):
//! its photons from the pass's own seed ([`pass_seed`]), its camera
//! samples from sample index i of each pixel.

use super::gather::{GatherPoint, PhotonData, gather_normal, walk};
use super::{Prev, RayCount, ScatterVertex, Scratch, direct_light, emission_found};
use crate::bssrdf::Translucency;
use crate::color::Rgb;
use crate::error::Result;
use crate::material::Transport;
use crate::math::Ray;
use crate::photon::progressive_pass;
use crate::sampler::Sampler;
use crate::sampling::mix64;
use crate::scene::{Passed, Scene, spawn};
use crate::settings::{Gather, SPPM_FOOTPRINTS, Settings, VolumeEstimate, radius_ratio_squared};
use std::f32::consts::PI;

pub use crate::settings::RadiusSchedule;

/// The progressive photon-mapping integrator.
#[derive(Debug)]
pub struct SppmIntegrator {
    /// Its settings.
    pub settings: Settings,
}

/// The seed of pass `index`'s photons under scene seed `seed`.
#[must_use]
pub fn pass_seed(seed: u64, index: u32) -> u64 {
    mix64(seed ^ mix64(u64::from(index) ^ 0x5350_504d_5041_5353))
}

impl SppmIntegrator {
    /// The integrator for `scene`.
    ///
    /// # Errors
    /// The scene has a subsurface material (named, with its place in the file).
    pub fn new(scene: &Scene, settings: Settings) -> Result<Self> {
        super::refuse_subsurface(scene, "sppm")?;
        Ok(SppmIntegrator { settings })
    }

    /// Trace pass `index`'s photons: what its camera samples gather from.
    ///
    /// # Errors
    /// A map cannot be built (too many stored photons).
    pub fn begin_pass(&self, scene: &Scene, index: u32) -> Result<SppmPass> {
        let s = &self.settings.sppm;
        let ratio2 = radius_ratio_squared(index, s.alpha);
        // The beam's kernel is 2D: r_v^2 follows the surfaces' ratio.
        let volume_radius = s.initial_volume_radius * (ratio2.sqrt() as f32);
        let mut settings = self.settings.clone();
        settings.sampling.seed = pass_seed(self.settings.sampling.seed, index);
        let p = &mut settings.photons;
        // Sharp glossy vertices on the way to the visible point sample the
        // lights (no photon map holds light arriving through them).
        p.gather = Gather::Final;
        p.volume = s.volume_photons_per_pass;
        p.volume_caustic = s.volume_photons_per_pass;
        p.volume_estimate = VolumeEstimate::Beam;
        p.volume_max_radius = volume_radius;
        let maps = progressive_pass(scene, &settings, s.photons_per_pass, volume_radius, &|_| {})?;
        let data = PhotonData { settings, maps, translucency: Translucency::default() };
        Ok(SppmPass { data, ratio: ratio2.sqrt() as f32 })
    }
}

/// One pass: its photon maps, and its radius as a fraction of the first.
#[derive(Debug)]
pub struct SppmPass {
    data: PhotonData,
    ratio: f32,
}

/// What one camera sample of a pass finds.
#[derive(Debug, Clone, Copy)]
pub struct Visible {
    /// Light found on the way and direct light at the visible point.
    pub l: Rgb,
    /// The visible point, unless the path left the scene or ended first.
    pub point: Option<GatherPoint>,
}

impl SppmPass {
    /// Follow camera ray `ray` to its visible point, adding the light met
    /// on the way and the direct light at the point (a shadow ray and a
    /// BSDF sample, power heuristic).
    pub fn visible(&self, scene: &Scene, ray: Ray, sampler: &mut Sampler, rays: &mut RayCount) -> Visible {
        let walked = walk(scene, &self.data, ray, sampler, rays);
        let Some(g) = walked.gather else { return Visible { l: walked.l, point: None } };
        let direct = direct_at(scene, &g, sampler, rays);
        Visible { l: walked.l + g.beta * direct, point: Some(g) }
    }

    /// The first pass's gather radius at visible point `g`.
    #[must_use]
    pub fn first_radius(&self, scene: &Scene, g: &GatherPoint) -> f32 {
        self.data
            .settings
            .sppm
            .initial_radius
            .unwrap_or_else(|| SPPM_FOOTPRINTS * scene.camera.pixel_footprint(g.distance))
    }

    /// The photons within `radius` of `g`: their flux weighted by the BSDF
    /// and the path's throughput, and how many they are.
    pub fn gather(&self, scene: &Scene, g: &GatherPoint, radius: f32, scratch: &mut Scratch) -> (Rgb, u32) {
        let mat = scene.material(&g.hit);
        let mat = &*mat;
        let n = gather_normal(&g.hit, g.wo);
        let (sum, count) =
            self.data.maps.global.gather_within(g.hit.p, n, radius, &mut scratch.photon.neighbors, |ph| {
                mat.eval(&g.hit.shading, g.wo, ph.from_dir())
            });
        (g.beta * sum, count)
    }

    /// Radiance along camera ray `ray` under the global schedule: the
    /// visible point's light plus the photons within this pass's radius.
    pub fn radiance(
        &self,
        scene: &Scene,
        ray: Ray,
        sampler: &mut Sampler,
        rays: &mut RayCount,
        scratch: &mut Scratch,
    ) -> Rgb {
        let v = self.visible(scene, ray, sampler, rays);
        let Some(g) = v.point else { return v.l };
        let r = self.first_radius(scene, &g) * self.ratio;
        let (flux, _) = self.gather(scene, &g, r, scratch);
        v.l + flux / (PI * r * r)
    }
}

/// Direct light at visible point `g` (throughput not applied): one shadow
/// ray toward a light and one BSDF sample that finds emission, weighted
/// against each other by the power heuristic (a delta lobe's sample
/// takes full weight: no shadow ray finds its light).
fn direct_at(scene: &Scene, g: &GatherPoint, sampler: &mut Sampler, rays: &mut RayCount) -> Rgb {
    let mat = scene.material(&g.hit);
    let mat = &*mat;
    let x = ScatterVertex::surface(&g.hit, mat, g.wo);
    let mut l = direct_light(scene, &x, sampler, rays, 1, 1);
    let (u, u_lobe) = (sampler.get_2d(), sampler.get_1d());
    let Some(s) = mat.sample(&g.hit.shading, g.wo, u, u_lobe, Transport::Radiance) else { return l };
    let mut beta = s.weight;
    let mut rng = if scene.media.is_empty() { None } else { Some(sampler.stream()) };
    rays.total += 1;
    let passed = scene.pass(spawn(&g.hit, s.wi), scene.medium_after(&g.hit, s.wi), |r, end, m| {
        if let Some(rng) = rng.as_mut() {
            beta *= scene.media[m as usize].transmittance(r, end, rng);
        }
        beta != Rgb::ZERO
    });
    let prev = (!s.lobe.is_specular()).then_some(Prev { p: g.hit.p, bsdf: s.pdf, light_samples: 1.0 });
    l += match passed {
        Passed::Surface(hit) => beta * emission_found(scene, Some(&hit), s.wi, prev),
        Passed::Escaped => beta * emission_found(scene, None, s.wi, prev),
        Passed::Stopped => Rgb::ZERO,
    };
    l
}

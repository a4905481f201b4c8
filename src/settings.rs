//! Validated render settings, split by who reads them. The image (size,
//! pixel filter, exposure) belongs to the scene's camera; everything else
//! here belongs to the integrator: which one, its samples and seed, the
//! path-length limits, and the photon-map parameters. The scene loader
//! fills both from the file's `[render]` and `[photons]` tables (the file
//! format keeps its tables; the split is in the code), and the integrator
//! layer owns a [`Settings`]: a [`crate::scene::Scene`] holds none of it.

use crate::pixel_filter::PixelFilter;
use crate::sampler::SamplerKind;

/// `max_depth` of "unlimited": paths end by Russian roulette alone.
pub const UNLIMITED_DEPTH: u32 = u32::MAX;

/// Which integrator renders the image.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum IntegratorKind {
    /// Two-pass photon mapping.
    Photon,
    /// The reference path tracer.
    Path,
}

impl IntegratorKind {
    /// The name used in scene files and on the command line.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            IntegratorKind::Photon => "photon",
            IntegratorKind::Path => "path",
        }
    }
}

/// The image the camera makes: `[render]` width, height, pixel_filter,
/// exposure.
#[derive(Debug, Clone)]
pub struct ImageSettings {
    /// Image width (pixels).
    pub width: u32,
    /// Image height (pixels).
    pub height: u32,
    /// Exposure in stops for 8-bit output.
    pub exposure: f32,
    /// Where camera samples land about their pixel's centre.
    pub pixel_filter: PixelFilter,
}

/// How camera samples are drawn: `[render]` spp, seed, sampler.
#[derive(Debug, Clone, Copy)]
pub struct Sampling {
    /// Samples per pixel.
    pub spp: u32,
    /// Seed of every random stream.
    pub seed: u64,
    /// The camera passes' sample points.
    pub sampler: SamplerKind,
}

/// Everything an integrator reads besides the scene.
#[derive(Debug, Clone)]
pub struct Settings {
    /// Which integrator.
    pub integrator: IntegratorKind,
    /// Camera samples.
    pub sampling: Sampling,
    /// Longest path in scattering events (`[render] max_depth`; camera
    /// paths of the path tracer, light paths of the photon pass).
    pub max_depth: u32,
    /// The photon integrator's parameters.
    pub photons: PhotonSettings,
}

impl Settings {
    /// The highest Russian-roulette survival probability for this depth
    /// limit (see [`crate::sampling::MAX_SURVIVAL_UNLIMITED`]).
    #[must_use]
    pub fn max_survival(&self) -> f32 {
        if self.max_depth == UNLIMITED_DEPTH { crate::sampling::MAX_SURVIVAL_UNLIMITED } else { 1.0 }
    }
}

/// `[photons]` after validation.
#[derive(Debug, Clone)]
pub struct PhotonSettings {
    /// Photons emitted for the global map.
    pub global: u64,
    /// Photons emitted for the caustic map.
    pub caustic: u64,
    /// Photons emitted for the volume map.
    pub volume: u64,
    /// Photons emitted (aimed at specular objects) for the volume caustic map.
    pub volume_caustic: u64,
    /// Photons per radiance estimate.
    pub k: u32,
    /// Largest gather radius.
    pub max_radius: f32,
    /// Kernel of the radiance estimate.
    pub filter: Filter,
    /// How the gather pass uses the maps.
    pub gather: Gather,
    /// Specular surfaces a camera path may cross before its gather point
    /// (`specular_depth`; default `max_depth`).
    pub specular_depth: u32,
    /// Rays per final-gather point.
    pub final_gather_rays: u32,
    /// Specular surfaces each final-gather ray may cross before the
    /// surface whose map estimate it takes (`final_gather_depth`; default
    /// `max_depth`).
    pub final_gather_depth: u32,
    /// Look up precomputed irradiance in final gathering.
    pub precompute_irradiance: bool,
    /// Shadow rays per camera sample at the gather point.
    pub direct_samples: u32,
    /// Interpolate final gathering from irradiance records.
    pub irradiance_cache: bool,
    /// Ward's accuracy a of the irradiance cache.
    pub irradiance_cache_accuracy: f32,
    /// Rays per irradiance record.
    pub irradiance_cache_rays: u32,
    /// Photons per volume estimate (the march's k nearest; the beam
    /// radii's k-th neighbour).
    pub volume_k: u32,
    /// Largest volume gather radius.
    pub volume_max_radius: f32,
    /// How camera rays gather the volume maps.
    pub volume_estimate: VolumeEstimate,
    /// The ray march's step length.
    pub volume_step: f32,
}

/// How rays through media gather the volume photon maps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VolumeEstimate {
    /// The beam radiance estimate (Jarosz, Zwicker and Jensen 2008).
    Beam,
    /// Jensen's ray march of point estimates.
    March,
}

impl PhotonSettings {
    /// Whether final gathering runs through the irradiance cache.
    #[must_use]
    pub fn uses_irradiance_cache(&self) -> bool {
        self.irradiance_cache && self.gather == Gather::Final
    }

    /// Photons the caustic map needs: none when the gather takes all light
    /// from the global map.
    #[must_use]
    pub fn caustic_photons_used(&self) -> u64 {
        if self.gather == Gather::GlobalEstimate { 0 } else { self.caustic }
    }
}

/// Radiance-estimate kernel.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Filter {
    /// Box: every photon weighs the same.
    None,
    /// Jensen's cone filter (k = 1).
    Cone,
    /// Pavicic's Gaussian (alpha 0.918, beta 1.953).
    Gaussian,
}

/// How the gather pass uses the photon maps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Gather {
    /// Direct by shadow rays, caustic map, final gathering of the global map.
    Final,
    /// The global map's radiance estimate at the first non-specular hit.
    GlobalEstimate,
}

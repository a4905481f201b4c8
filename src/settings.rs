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
    /// Stochastic progressive photon mapping.
    Sppm,
    /// Light tracing: light paths connected to the camera.
    Light,
    /// Bidirectional path tracing.
    Bdpt,
    /// Progressive radiosity on patches.
    Radiosity,
}

impl IntegratorKind {
    /// The name used in scene files and on the command line.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            IntegratorKind::Photon => "photon",
            IntegratorKind::Path => "path",
            IntegratorKind::Sppm => "sppm",
            IntegratorKind::Light => "light",
            IntegratorKind::Bdpt => "bdpt",
            IntegratorKind::Radiosity => "radiosity",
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
    /// Progressive photon mapping's parameters.
    pub sppm: SppmSettings,
    /// Radiosity's parameters.
    pub radiosity: RadiositySettings,
}

/// `[radiosity]` after validation.
#[derive(Debug, Clone, PartialEq)]
pub struct RadiositySettings {
    /// Widest patch (scene units).
    pub patch_size: f32,
    /// Most faces shot.
    pub max_shots: u64,
    /// The solve stops when the unshot power falls to this fraction of
    /// the power emitted.
    pub threshold: f64,
    /// Shadow rays per form factor (visibility), and per face toward the
    /// background.
    pub samples: u32,
    /// Elements per side of a face refined where the radiosity changes
    /// fast (1: no refinement).
    pub subdivide: u32,
    /// A face is refined when its luminance and a neighbour's differ by
    /// more than this fraction of the larger.
    pub contrast: f64,
    /// Seed of the solve's random streams (`[render] seed`).
    pub seed: u64,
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

/// `[sppm]` after validation.
#[derive(Debug, Clone, PartialEq)]
pub struct SppmSettings {
    /// Photons emitted per pass for the surface map.
    pub photons_per_pass: u64,
    /// Photons emitted per pass for each volume map (media only).
    pub volume_photons_per_pass: u64,
    /// The fraction of new photons a pass keeps (Knaus and Zwicker's and
    /// Hachisuka and Jensen's alpha), in (0, 1).
    pub alpha: f64,
    /// The first pass's gather radius; `None`: [`SPPM_FOOTPRINTS`] pixel
    /// footprints at each visible point.
    pub initial_radius: Option<f32>,
    /// The first pass's radius of the volume photons' spheres.
    pub initial_volume_radius: f32,
    /// How the radius shrinks from pass to pass.
    pub radius_schedule: RadiusSchedule,
}

/// Pixel footprints in the default first gather radius of progressive
/// photon mapping.
pub const SPPM_FOOTPRINTS: f32 = 3.0;

/// How progressive photon mapping shrinks its gather radius.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RadiusSchedule {
    /// Knaus and Zwicker's global sequence: pass i's radius depends on i
    /// alone, so passes are independent images that merge by averaging.
    Global,
    /// Hachisuka and Jensen's per-pixel statistics (couples the passes).
    PerPixel,
}

impl RadiusSchedule {
    /// The name used in scene files.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            RadiusSchedule::Global => "global",
            RadiusSchedule::PerPixel => "per-pixel",
        }
    }
}

/// Passes of a progressive render: indices `start`, `start + stride`, ...
/// below `end`. A pass is one camera sample per pixel (and, for
/// progressive photon mapping, one photon pass).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PassSet {
    /// The first index.
    pub start: u32,
    /// One past the last index the set may hold.
    pub end: u32,
    /// The step between indices (at least 1).
    pub stride: u32,
}

impl PassSet {
    /// Passes 0 to `n` - 1.
    #[must_use]
    pub fn first(n: u32) -> Self {
        PassSet { start: 0, end: n, stride: 1 }
    }

    /// The indices, in increasing order.
    pub fn indices(self) -> impl Iterator<Item = u32> {
        (self.start..self.end.max(self.start)).step_by(self.stride.max(1) as usize)
    }

    /// How many passes it holds.
    #[must_use]
    pub fn len(self) -> u32 {
        if self.end <= self.start { 0 } else { (self.end - self.start).div_ceil(self.stride.max(1)) }
    }

    /// Whether it holds no pass.
    #[must_use]
    pub fn is_empty(self) -> bool {
        self.len() == 0
    }
}

impl std::fmt::Display for PassSet {
    /// `A..B`, or `A..B:S` for a stride S other than 1.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.stride == 1 {
            write!(f, "{}..{}", self.start, self.end)
        } else {
            write!(f, "{}..{}:{}", self.start, self.end, self.stride)
        }
    }
}

/// Knaus and Zwicker's radius schedule: r_(i+1)^2 / r_i^2 = (i + alpha) /
/// (i + 1) for passes numbered from 1, so pass index `pass` (from 0) has
/// r^2 / r_1^2 = prod_(j = 1 .. pass) (j + alpha) / (j + 1). The product
/// is taken in f64 in a fixed order: IEEE arithmetic rounds each step
/// exactly, so every machine gets the same bits.
#[must_use]
pub fn radius_ratio_squared(pass: u32, alpha: f64) -> f64 {
    let mut r2 = 1.0f64;
    for j in 1..=u64::from(pass) {
        r2 *= (j as f64 + alpha) / (j as f64 + 1.0);
    }
    r2
}

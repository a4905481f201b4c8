//! The integrator layer: every way of rendering a scene, behind one type
//! that owns its settings and runs in three steps. [`Integrator::prepare`]
//! does what comes before the image (the photon pass, the translucency
//! hierarchy, the irradiance cache); [`Integrator::radiance`] estimates
//! one camera sample, and [`crate::render::render`] runs it over the image
//! in [`Integrator::passes`] passes into a film; the film's sums then
//! resolve to the image. The path tracer ([`path`]) and the photon-map
//! gather ([`photon`]) share next-event estimation ([`direct`]), Russian
//! roulette, the camera samples and the ray counters, which live here.

pub mod bdpt;
pub mod direct;
pub mod gather;
pub mod irradiance_cache;
pub mod light;
pub mod path;
pub mod photon;
pub mod radiosity;
pub mod sppm;
pub mod volume;

pub use direct::{Prev, ScatterVertex, direct_light, emission_found, emission_weight, light_sample_from};

use crate::color::Rgb;
use crate::error::{Error, Result};
use crate::math::{Ray, Vec2, Vec3};
use crate::medium::SpectralMis;
use crate::sampler::Sampler;
use crate::sampling::Pass;
use crate::scene::{Hit, Passed, Scene};
use crate::settings::{IntegratorKind, Sampling, Settings};

/// A long step of a render, for progress reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    /// Tracing photons (counted in photons).
    Photons,
    /// Rendering the image (counted in tiles).
    Image,
    /// Shooting radiosity (counted in thousandths of the way to the
    /// threshold).
    Shots,
    /// Refining radiosity at shadow boundaries (counted in elements).
    Elements,
}

/// Who hears of a render's progress (a progress bar, or no one). Called
/// from worker threads.
pub trait Progress: Sync {
    /// A stage of `len` units begins.
    fn begin(&self, _stage: Stage, _len: u64) {}
    /// `n` more units are done.
    fn advance(&self, _n: u64) {}
    /// The stage is over.
    fn end(&self) {}
}

/// No progress reports.
#[derive(Debug, Clone, Copy, Default)]
pub struct Quiet;

impl Progress for Quiet {}

/// Reusable per-thread buffers of the integrators.
#[derive(Debug, Default)]
pub struct Scratch {
    /// The photon gather's buffers.
    pub photon: gather::Scratch,
    /// The bidirectional path tracer's subpaths, splats and strategy
    /// records.
    pub bdpt: bdpt::Scratch,
}

/// An integrator and its settings.
#[derive(Debug)]
pub enum Integrator {
    /// The reference path tracer.
    Path(path::PathTracer),
    /// Two-pass photon mapping.
    Photon(Box<photon::PhotonIntegrator>),
    /// Progressive photon mapping.
    Sppm(sppm::SppmIntegrator),
    /// The light tracer.
    Light(light::LightTracer),
    /// Bidirectional path tracing.
    Bdpt(bdpt::Bdpt),
    /// Radiosity.
    Radiosity(Box<radiosity::RadiosityIntegrator>),
}

impl Integrator {
    /// The integrator `settings` name, for `scene`.
    ///
    /// # Errors
    /// The scene has a material the integrator cannot render (named, with
    /// its place in the file).
    pub fn new(scene: &Scene, settings: Settings) -> Result<Self> {
        match settings.integrator {
            IntegratorKind::Path => {
                refuse_subsurface(scene, "path")?;
                Ok(Integrator::Path(path::PathTracer { settings }))
            }
            IntegratorKind::Photon => Ok(Integrator::Photon(Box::new(photon::PhotonIntegrator::new(settings)))),
            IntegratorKind::Sppm => Ok(Integrator::Sppm(sppm::SppmIntegrator::new(scene, settings)?)),
            IntegratorKind::Light => Ok(Integrator::Light(light::LightTracer::new(scene, settings)?)),
            IntegratorKind::Bdpt => Ok(Integrator::Bdpt(bdpt::Bdpt::new(scene, settings)?)),
            IntegratorKind::Radiosity => {
                Ok(Integrator::Radiosity(Box::new(radiosity::RadiosityIntegrator::new(scene, settings)?)))
            }
        }
    }

    /// Its settings.
    #[must_use]
    pub fn settings(&self) -> &Settings {
        match self {
            Integrator::Path(p) => &p.settings,
            Integrator::Photon(p) => p.settings(),
            Integrator::Sppm(s) => &s.settings,
            Integrator::Light(l) => &l.settings,
            Integrator::Bdpt(b) => &b.settings,
            Integrator::Radiosity(r) => &r.settings,
        }
    }

    /// Everything before the image: the photon pass and what is built on
    /// it (nothing for the path tracer and progressive photon mapping,
    /// whose photons are each pass's). Returns its seconds.
    ///
    /// # Errors
    /// A photon map or the irradiance cache cannot be built.
    pub fn prepare(&mut self, scene: &Scene, progress: &dyn Progress) -> Result<f64> {
        let start = std::time::Instant::now();
        match self {
            Integrator::Path(_) | Integrator::Sppm(_) | Integrator::Light(_) | Integrator::Bdpt(_) => {}
            Integrator::Photon(p) => p.prepare(scene, progress)?,
            Integrator::Radiosity(r) => r.prepare(scene, progress)?,
        }
        Ok(start.elapsed().as_secs_f64())
    }

    /// Passes over the image a full render makes: `spp`, each one camera
    /// sample per pixel (and, for progressive photon mapping, one photon
    /// pass).
    #[must_use]
    pub fn passes(&self) -> u32 {
        self.settings().sampling.spp
    }

    /// What pass `index` is: camera samples, rendered by the integrator
    /// itself or, for progressive photon mapping, with the pass's own
    /// photons (traced here); or, for the light tracer, light paths.
    ///
    /// # Errors
    /// A pass's photon map cannot be built.
    pub fn begin_pass(&self, scene: &Scene, index: u32) -> Result<PassWork<'_>> {
        let camera = |p| Ok(PassWork::CameraSamples(p));
        match self {
            Integrator::Path(p) => camera(PassIntegrator::Path(p)),
            Integrator::Photon(p) => camera(PassIntegrator::Photon(p)),
            Integrator::Sppm(s) => camera(PassIntegrator::Sppm(Box::new(s.begin_pass(scene, index)?))),
            Integrator::Bdpt(b) => camera(PassIntegrator::Bdpt(b)),
            Integrator::Radiosity(r) => camera(PassIntegrator::Radiosity(r)),
            Integrator::Light(l) => Ok(PassWork::LightPaths(l)),
        }
    }
}

/// The work of one pass.
#[derive(Debug)]
pub enum PassWork<'a> {
    /// One camera sample per pixel.
    CameraSamples(PassIntegrator<'a>),
    /// One light path per pixel, splatted ([`light::LightTracer::pass`]).
    LightPaths(&'a light::LightTracer),
}

/// What renders one pass's camera samples.
#[derive(Debug)]
pub enum PassIntegrator<'a> {
    /// The path tracer.
    Path(&'a path::PathTracer),
    /// The two-pass photon integrator, its maps the same for every pass.
    Photon(&'a photon::PhotonIntegrator),
    /// A pass of progressive photon mapping, with its photons.
    Sppm(Box<sppm::SppmPass>),
    /// The bidirectional path tracer, whose camera samples also splat.
    Bdpt(&'a bdpt::Bdpt),
    /// Radiosity's solution, displayed.
    Radiosity(&'a radiosity::RadiosityIntegrator),
}

impl PassIntegrator<'_> {
    /// Radiance along camera ray `ray`, drawing from `sampler` (for
    /// progressive photon mapping, under the global radius schedule; for
    /// bidirectional path tracing, what its light tracing splats goes to
    /// `scratch.bdpt`).
    pub fn radiance(
        &self,
        scene: &Scene,
        ray: Ray,
        sampler: &mut Sampler,
        rays: &mut RayCount,
        scratch: &mut Scratch,
    ) -> Rgb {
        match self {
            PassIntegrator::Path(p) => p.radiance(scene, ray, sampler, rays),
            PassIntegrator::Photon(p) => p.radiance(scene, ray, sampler, rays, &mut scratch.photon),
            PassIntegrator::Sppm(s) => s.radiance(scene, ray, sampler, rays, scratch),
            PassIntegrator::Bdpt(b) => b.radiance(scene, ray, sampler, rays, &mut scratch.bdpt),
            PassIntegrator::Radiosity(r) => r.radiance(scene, ray, sampler, rays),
        }
    }
}

/// Refuse `scene` for the integrator named `name` when it has a subsurface
/// material: the error names the material and its place in the file.
///
/// # Errors
/// The scene has a subsurface material.
pub fn refuse_subsurface(scene: &Scene, name: &str) -> Result<()> {
    match scene.materials.iter().enumerate().find(|(_, m)| m.subsurface().is_some()) {
        Some((i, _)) => {
            let (material, at) = &scene.material_names[i];
            Err(Error::Scene {
                file: scene.file.clone(),
                at: *at,
                msg: format!(
                    "materials.{material}.type: the {name} integrator does not render \"subsurface\" materials \
                     (use integrator = \"photon\")"
                ),
            })
        }
        None => Ok(()),
    }
}

/// Rays traced, for the report.
#[derive(Debug, Clone, Copy, Default)]
pub struct RayCount {
    /// Primary rays.
    pub camera: u64,
    /// Every ray: primary, bounce and shadow.
    pub total: u64,
}

impl std::ops::AddAssign for RayCount {
    fn add_assign(&mut self, o: Self) {
        self.camera += o.camera;
        self.total += o.total;
    }
}

/// Where a camera path's flight along a ray ends ([`fly`]).
#[derive(Debug, Clone, Copy)]
pub enum Flight {
    /// At a surface that scatters.
    Surface(Hit),
    /// Out of the scene.
    Escaped,
    /// At a scattering at this point of this medium.
    Scattered(Vec3, u32),
    /// Absorbed in a medium (the throughput fell to zero).
    Absorbed,
}

/// Follow a camera path's `ray` from `medium` through null boundaries,
/// sampling a free flight along each medium stretch (one channel per path
/// draws it, weighted by `spectral`'s MIS; the draws come from streams of
/// `sampler`), with `beta` taking each stretch's weight.
pub fn fly(
    scene: &Scene,
    ray: Ray,
    medium: Option<u32>,
    spectral: &mut SpectralMis,
    beta: &mut Rgb,
    sampler: &mut Sampler,
) -> Flight {
    let mut scattered_at = None;
    let passed = scene.pass(ray, medium, |r, end, m| {
        let f = scene.media[m as usize].sample_distance(r, end, spectral.channel, &mut sampler.stream());
        *beta *= spectral.weigh(&f);
        if f.scattered {
            scattered_at = Some((r.at(f.t), m));
        }
        !f.scattered && *beta != Rgb::ZERO
    });
    match (passed, scattered_at) {
        (Passed::Surface(hit), _) => Flight::Surface(hit),
        (Passed::Escaped, _) => Flight::Escaped,
        (Passed::Stopped, Some((p, m))) => Flight::Scattered(p, m),
        (Passed::Stopped, None) => Flight::Absorbed,
    }
}

/// Vertices after which camera paths play Russian roulette.
pub const ROULETTE_DEPTH: u32 = 3;

/// Russian roulette for a camera path at `depth` scattering events with
/// throughput `beta`: from [`ROULETTE_DEPTH`] on, it goes on with
/// probability q = min(max channel of beta / eta_scale, `max_survival`)
/// and `beta` is divided by q (unbiased). `eta_scale` is the product of
/// the refraction radiance scales along the path, divided out so that a
/// path inside glass is not killed for carrying "less" radiance;
/// `max_survival` is [`crate::settings::Settings::max_survival`].
/// Returns whether the path goes on.
pub fn roulette(beta: &mut Rgb, eta_scale: f32, depth: u32, max_survival: f32, sampler: &mut Sampler) -> bool {
    if depth < ROULETTE_DEPTH {
        return true;
    }
    let q = (beta.max_element() / eta_scale).min(max_survival);
    if q >= 1.0 {
        return true;
    }
    if sampler.get_1d() >= q {
        return false;
    }
    *beta /= q;
    true
}

/// Camera sample `s` of pixel (x, y): its sampler (in the state the
/// integrators continue from) and its ray, film position drawn by the
/// pixel filter, lens position by the sampler. Every pass over the image
/// that must see the paths a render sees starts here.
#[must_use]
pub fn camera_sample(scene: &Scene, sampling: &Sampling, x: u32, y: u32, s: u32) -> (Sampler, crate::math::Ray) {
    let pixel = u64::from(y) * u64::from(scene.image.width) + u64::from(x);
    let mut sampler = Sampler::new(sampling.sampler, sampling.seed, Pass::Camera as u64, pixel, s);
    let film = Vec2::new(x as f32 + 0.5, y as f32 + 0.5) + scene.image.pixel_filter.offset(sampler.get_2d());
    let ray = scene.camera.ray(film, sampler.get_2d());
    (sampler, ray)
}

/// Sample streams one camera sample spawns (see [`Sampler::child`]).
pub mod streams {
    /// The light samples of a vertex.
    pub const DIRECT: u64 = 1;
    /// The rays of a final gather.
    pub const GATHER: u64 = 2;
    /// The rays of an irradiance-cache record.
    pub const CACHE: u64 = 3;
}

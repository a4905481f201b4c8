//! Rendering: the one entry point every caller uses (the command line,
//! tests, examples, benches). [`render`] prepares the integrator, runs its
//! passes over the image into a [`Film`], and resolves the film. Each pass
//! cuts the image into 16 x 16 tiles that rayon renders in parallel; each
//! camera sample draws from its own random stream (seed, pixel, sample),
//! and tiles are added to the film in tile order, so the image is
//! bit-identical at any thread count. Samples that come out NaN or
//! infinite are dropped (and counted), never written.

pub mod part;
pub mod show;

pub use show::{show_cache, show_photons};

use crate::color::Rgb;
use crate::error::Result;
use crate::film::{Film, FilmTile, Splats};
use crate::integrator::bdpt::StrategyTiles;
use crate::integrator::sppm::SppmPass;
use crate::integrator::{
    Integrator, PassIntegrator, PassWork, Progress, Quiet, RayCount, Scratch, Stage, camera_sample,
};
use crate::math::Ray;
use crate::raster::Image;
use crate::sampler::Sampler;
use crate::scene::Scene;
use crate::settings::{PassSet, RadiusSchedule, Settings};
use glam::DVec3;
use rayon::prelude::*;
use std::time::Instant;

/// Tile edge in pixels.
pub const TILE: u32 = 16;

/// Statistics of one rendered image.
#[derive(Debug, Clone, Copy, Default)]
pub struct RenderStats {
    /// Rays traced.
    pub rays: RayCount,
    /// Samples dropped for being NaN or infinite.
    pub dropped_samples: u64,
}

impl std::ops::AddAssign for RenderStats {
    fn add_assign(&mut self, o: Self) {
        self.rays += o.rays;
        self.dropped_samples += o.dropped_samples;
    }
}

/// A rendered image and what it cost.
#[derive(Debug, Clone)]
pub struct Rendered {
    /// The image: the film resolved.
    pub image: Image,
    /// The film's sums and weights (for adding partial renders).
    pub film: Film,
    /// Counters.
    pub stats: RenderStats,
    /// Seconds preparing (photon pass and what is built on it).
    pub prepare_seconds: f64,
    /// Seconds rendering the passes.
    pub render_seconds: f64,
    /// Passes rendered (one camera sample per pixel each).
    pub passes: u32,
}

/// Number of tiles one pass reports progress in.
#[must_use]
pub fn tile_count(scene: &Scene) -> u64 {
    u64::from(scene.image.width.div_ceil(TILE)) * u64::from(scene.image.height.div_ceil(TILE))
}

/// Render `scene` with `integrator` on the current rayon pool: prepare,
/// every pass, resolve. `progress` hears of each stage.
///
/// # Errors
/// Preparing fails, or the film cannot be allocated.
pub fn render(scene: &Scene, integrator: &mut Integrator, progress: &dyn Progress) -> Result<Rendered> {
    let prepare_seconds = integrator.prepare(scene, progress)?;
    let mut rendered = render_prepared(scene, integrator, progress)?;
    rendered.prepare_seconds = prepare_seconds;
    Ok(rendered)
}

/// Every pass of an integrator already prepared (or given its maps by
/// hand, as tests do), resolved.
///
/// # Errors
/// The film cannot be allocated, or a pass's photons cannot be stored.
pub fn render_prepared(scene: &Scene, integrator: &Integrator, progress: &dyn Progress) -> Result<Rendered> {
    render_passes(scene, integrator, PassSet::first(integrator.passes()), progress)
}

/// The passes `passes` of an integrator already prepared, resolved (the
/// film holds their unnormalised sums, for merging with other passes).
///
/// # Errors
/// As [`render_prepared`].
pub fn render_passes(
    scene: &Scene,
    integrator: &Integrator,
    passes: PassSet,
    progress: &dyn Progress,
) -> Result<Rendered> {
    let mut run = Progressive::new(scene, integrator)?;
    progress.begin(Stage::Image, tile_count(scene) * u64::from(passes.len()));
    for index in passes.indices() {
        run.pass(index, progress)?;
    }
    progress.end();
    run.finish()
}

/// Render `scene` as `settings` say, quietly (tests, examples, benches).
///
/// # Errors
/// The integrator refuses the scene, or rendering fails.
pub fn render_scene(scene: &Scene, settings: &Settings) -> Result<Rendered> {
    let mut integrator = Integrator::new(scene, settings.clone())?;
    render(scene, &mut integrator, &Quiet)
}

/// A render in progress, pass by pass: the caller chooses which passes
/// and when to look at the image (progressive renders write it as they
/// go, and stop on a time limit).
#[derive(Debug)]
pub struct Progressive<'a> {
    scene: &'a Scene,
    integrator: &'a Integrator,
    film: Film,
    /// Progressive photon mapping's per-pixel statistics, when its radius
    /// schedule is per pixel.
    pixels: Option<Vec<PixelStats>>,
    stats: RenderStats,
    passes: u32,
    start: Instant,
    /// Bidirectional path tracing's strategy images, when asked for.
    strategies: Option<StrategyFilms>,
}

/// The strategy images of a bidirectional render: one film per strategy
/// (s, t) of path depth up to `depth`, in the order of
/// [`crate::integrator::bdpt::strategy_index`].
#[derive(Debug)]
pub struct StrategyFilms {
    /// Deepest path recorded.
    pub depth: u32,
    /// The films.
    pub films: Vec<Film>,
}

/// One pixel's statistics under the per-pixel radius schedule (see
/// [`crate::integrator::sppm`]).
#[derive(Debug, Clone, Copy, Default)]
struct PixelStats {
    /// Photons counted so far (N).
    n: f64,
    /// The radius (0 until the pixel's first visible point sets it).
    r: f32,
    /// Flux gathered, rescaled to the current radius (tau).
    tau: DVec3,
}

impl<'a> Progressive<'a> {
    /// No pass yet.
    ///
    /// # Errors
    /// The film (or the per-pixel statistics) cannot be allocated.
    pub fn new(scene: &'a Scene, integrator: &'a Integrator) -> Result<Self> {
        let film = Film::new(scene.image.width, scene.image.height)?;
        let per_pixel =
            matches!(integrator, Integrator::Sppm(s) if s.settings.sppm.radius_schedule == RadiusSchedule::PerPixel);
        let pixels = if per_pixel {
            let n = scene.image.width as usize * scene.image.height as usize;
            let mut stats = Vec::new();
            stats
                .try_reserve_exact(n)
                .map_err(|_| crate::error::Error::OutOfMemory(format!("per-pixel statistics of {n} pixels")))?;
            stats.resize(n, PixelStats::default());
            Some(stats)
        } else {
            None
        };
        Ok(Progressive {
            scene,
            integrator,
            film,
            pixels,
            stats: RenderStats::default(),
            passes: 0,
            start: Instant::now(),
            strategies: None,
        })
    }

    /// The same, recording bidirectional path tracing's strategies (s, t)
    /// of path depths up to `depth`, each in a film of its own (see
    /// [`Self::strategies`]). Other integrators record none.
    ///
    /// # Errors
    /// The films cannot be allocated.
    pub fn with_strategies(mut self, depth: u32) -> Result<Self> {
        if matches!(self.integrator, Integrator::Bdpt(_)) {
            let (w, h) = (self.scene.image.width, self.scene.image.height);
            let films = (0..crate::integrator::bdpt::strategy_count(depth))
                .map(|_| Film::new(w, h))
                .collect::<Result<Vec<_>>>()?;
            self.strategies = Some(StrategyFilms { depth, films });
        }
        Ok(self)
    }

    /// The strategy films, if recorded.
    #[must_use]
    pub fn strategies(&self) -> Option<&StrategyFilms> {
        self.strategies.as_ref()
    }

    /// Render pass `index`: camera sample `index` of every pixel (and its
    /// photons), calling `progress.advance(1)` after each tile.
    ///
    /// # Errors
    /// A pass's photons cannot be stored.
    pub fn pass(&mut self, index: u32, progress: &dyn Progress) -> Result<()> {
        let pass = match self.integrator.begin_pass(self.scene, index)? {
            PassWork::CameraSamples(pass) => pass,
            PassWork::LightPaths(light) => {
                let rays = light.pass(self.scene, index, &mut self.film);
                progress.advance(tile_count(self.scene));
                self.stats += RenderStats { rays, dropped_samples: 0 };
                self.passes += 1;
                return Ok(());
            }
        };
        let stats = match (&pass, &mut self.pixels) {
            (PassIntegrator::Sppm(sppm), Some(pixels)) => {
                per_pixel_pass(self.scene, self.integrator, sppm, index, pixels, &mut self.film, progress)
            }
            _ => {
                render_pass(
                    self.scene,
                    self.integrator,
                    index,
                    (&mut self.film, self.strategies.as_mut()),
                    progress,
                    &|ray, sampler, rays, scratch, _| (pass.radiance(self.scene, ray, sampler, rays, scratch), None),
                )
                .0
            }
        };
        if matches!(pass, PassIntegrator::Bdpt(_)) {
            // One light subpath per camera sample.
            let paths = u64::from(self.scene.image.width) * u64::from(self.scene.image.height);
            self.film.add_light_paths(paths);
            for f in self.strategies.iter_mut().flat_map(|s| s.films.iter_mut()) {
                f.add_light_paths(paths);
            }
        }
        self.stats += stats;
        self.passes += 1;
        Ok(())
    }

    /// Passes rendered.
    #[must_use]
    pub fn passes(&self) -> u32 {
        self.passes
    }

    /// The film's sums so far.
    #[must_use]
    pub fn film(&self) -> &Film {
        &self.film
    }

    /// The image so far.
    ///
    /// # Errors
    /// The image cannot be allocated.
    pub fn image(&self) -> Result<Image> {
        let mut image = self.film.resolve()?;
        if let Some(pixels) = &self.pixels {
            let passes = f64::from(self.passes.max(1));
            for (p, s) in image.pixels.iter_mut().zip(pixels) {
                if s.r > 0.0 {
                    let area = std::f64::consts::PI * f64::from(s.r) * f64::from(s.r);
                    *p += (s.tau / (passes * area)).as_vec3();
                }
            }
        }
        Ok(image)
    }

    /// The finished render.
    ///
    /// # Errors
    /// The image cannot be allocated.
    pub fn finish(self) -> Result<Rendered> {
        let image = self.image()?;
        Ok(Rendered {
            image,
            film: self.film,
            stats: self.stats,
            prepare_seconds: 0.0,
            render_seconds: self.start.elapsed().as_secs_f64(),
            passes: self.passes,
        })
    }
}

/// What a camera sample adds beyond its radiance: under the per-pixel
/// schedule, the flux and count of the photons around its visible point
/// and the radius it gathered with.
type Gathered = Option<(Rgb, u32, f32)>;

/// What a pass's samples gathered, by pixel, in tile order.
type Gathers = Vec<((u32, u32), Gathered)>;

/// A camera sample's value (and what it gathered) from its ray, sampler,
/// counters, buffers and pixel.
type SampleFn<'a> = dyn Fn(Ray, &mut Sampler, &mut RayCount, &mut Scratch, (u32, u32)) -> (Rgb, Gathered) + Sync + 'a;

/// One pass of camera samples (sample index `index` of every pixel) in
/// parallel tiles, each sample's value from `sample`, added to `film` in
/// tile order with what the samples splatted (and, if recorded, each
/// bidirectional strategy's share to its film); `progress.advance(1)`
/// after each tile. Returns the counters and, per pixel in tile order,
/// what the samples gathered.
fn render_pass(
    scene: &Scene,
    integrator: &Integrator,
    index: u32,
    (film, strategies): (&mut Film, Option<&mut StrategyFilms>),
    progress: &dyn Progress,
    sample: &SampleFn<'_>,
) -> (RenderStats, Gathers) {
    let (w, h) = (scene.image.width, scene.image.height);
    let sampling = integrator.settings().sampling;
    let (tx, ty) = (w.div_ceil(TILE), h.div_ceil(TILE));
    let depth = strategies.as_ref().map(|s| s.depth);
    let tiles: Vec<(FilmTile, RenderStats, Gathers, Splats, Option<StrategyTiles>)> = (0..tx * ty)
        .into_par_iter()
        .map(|t| {
            let (x0, y0) = ((t % tx) * TILE, (t / tx) * TILE);
            let (x1, y1) = ((x0 + TILE).min(w), (y0 + TILE).min(h));
            let mut tile = FilmTile::new(x0, y0, x1, y1);
            let mut stats = RenderStats::default();
            let mut scratch = Scratch::default();
            scratch.bdpt.strategies = depth.map(|d| StrategyTiles::new(d, (x0, y0, x1, y1)));
            let mut gathered = Vec::new();
            for (x, y) in tile.pixels() {
                let (mut sampler, ray) = camera_sample(scene, &sampling, x, y, index);
                stats.rays.camera += 1;
                let (l, g) = sample(ray, &mut sampler, &mut stats.rays, &mut scratch, (x, y));
                if l.is_finite() {
                    tile.add_sample(x, y, l, 1.0);
                } else {
                    stats.dropped_samples += 1;
                }
                if g.is_some() {
                    gathered.push(((x, y), g));
                }
                if let Some(record) = &mut scratch.bdpt.strategies {
                    record.finish_sample(x, y);
                }
            }
            progress.advance(1);
            // Only what goes to the films is kept past the tile.
            (tile, stats, gathered, std::mem::take(&mut scratch.bdpt.splats), scratch.bdpt.strategies.take())
        })
        .collect();
    let mut stats = RenderStats::default();
    let mut gathered = Vec::new();
    let mut strategies = strategies;
    for (tile, s, g, splats, record) in tiles {
        film.add_tile(&tile);
        film.add_splats(&splats);
        if let (Some(films), Some(record)) = (strategies.as_deref_mut(), &record) {
            for (f, (t, sp)) in films.films.iter_mut().zip(record.tiles.iter().zip(&record.splats)) {
                f.add_tile(t);
                f.add_splats(sp);
            }
        }
        stats += s;
        gathered.extend(g);
    }
    (stats, gathered)
}

/// One pass of progressive photon mapping under the per-pixel schedule:
/// the film takes the light found up to and at the visible points, and
/// each pixel's statistics the photons around its point.
fn per_pixel_pass(
    scene: &Scene,
    integrator: &Integrator,
    pass: &SppmPass,
    index: u32,
    pixels: &mut [PixelStats],
    film: &mut Film,
    progress: &dyn Progress,
) -> RenderStats {
    let alpha = integrator.settings().sppm.alpha;
    let width = scene.image.width as usize;
    let radii: &[PixelStats] = pixels;
    let (stats, gathered) =
        render_pass(scene, integrator, index, (film, None), progress, &|ray, sampler, rays, scratch, (x, y)| {
            let v = pass.visible(scene, ray, sampler, rays);
            let Some(g) = v.point else { return (v.l, None) };
            let r = match radii[y as usize * width + x as usize].r {
                0.0 => pass.first_radius(scene, &g),
                r => r,
            };
            let (flux, m) = pass.gather(scene, &g, r, scratch);
            (v.l, Some((flux, m, r)))
        });
    for ((x, y), g) in gathered {
        let Some((flux, m, r)) = g else { continue };
        if !flux.is_finite() {
            continue;
        }
        let s = &mut pixels[y as usize * width + x as usize];
        if s.r == 0.0 {
            s.r = r;
        }
        s.tau += flux.as_dvec3();
        if m > 0 {
            let n_new = s.n + alpha * f64::from(m);
            let shrink2 = n_new / (s.n + f64::from(m));
            s.r *= shrink2.sqrt() as f32;
            s.tau *= shrink2;
            s.n = n_new;
        }
    }
    stats
}

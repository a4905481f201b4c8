//! Rendering: the one entry point every caller uses (the command line,
//! tests, examples, benches). [`render`] prepares the integrator, runs its
//! passes over the image into a [`Film`], and resolves the film. Each pass
//! cuts the image into 16 x 16 tiles that rayon renders in parallel; each
//! camera sample draws from its own random stream (seed, pixel, sample),
//! and tiles are added to the film in tile order, so the image is
//! bit-identical at any thread count. Samples that come out NaN or
//! infinite are dropped (and counted), never written.

pub mod show;

pub use show::{show_cache, show_photons};

use crate::error::Result;
use crate::film::{Film, FilmTile};
use crate::integrator::{Integrator, Progress, Quiet, RayCount, Scratch, Stage, camera_sample};
use crate::raster::Image;
use crate::scene::Scene;
use crate::settings::Settings;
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

/// The passes of an integrator already prepared (or given its maps by
/// hand, as tests do), resolved.
///
/// # Errors
/// The film cannot be allocated.
pub fn render_prepared(scene: &Scene, integrator: &Integrator, progress: &dyn Progress) -> Result<Rendered> {
    let start = Instant::now();
    let mut film = Film::new(scene.image.width, scene.image.height)?;
    let mut stats = RenderStats::default();
    for pass in 0..integrator.passes() {
        progress.begin(Stage::Image, tile_count(scene));
        stats += render_pass(scene, integrator, pass, &mut film, progress);
        progress.end();
    }
    let image = film.resolve()?;
    Ok(Rendered { image, film, stats, prepare_seconds: 0.0, render_seconds: start.elapsed().as_secs_f64() })
}

/// Render `scene` as `settings` say, quietly (tests, examples, benches).
///
/// # Errors
/// The integrator refuses the scene, or rendering fails.
pub fn render_scene(scene: &Scene, settings: &Settings) -> Result<Rendered> {
    let mut integrator = Integrator::new(scene, settings.clone())?;
    render(scene, &mut integrator, &Quiet)
}

/// One pass: `spp` samples per pixel (sample indices pass * spp ..), added
/// to `film`, calling `progress.advance(1)` after each tile.
fn render_pass(
    scene: &Scene,
    integrator: &Integrator,
    pass: u32,
    film: &mut Film,
    progress: &dyn Progress,
) -> RenderStats {
    let (w, h) = (scene.image.width, scene.image.height);
    let sampling = integrator.settings().sampling;
    let first = pass * sampling.spp;
    let (tx, ty) = (w.div_ceil(TILE), h.div_ceil(TILE));
    let tiles: Vec<(FilmTile, RenderStats)> = (0..tx * ty)
        .into_par_iter()
        .map(|t| {
            let (x0, y0) = ((t % tx) * TILE, (t / tx) * TILE);
            let mut tile = FilmTile::new(x0, y0, (x0 + TILE).min(w), (y0 + TILE).min(h));
            let mut stats = RenderStats::default();
            let mut scratch = Scratch::default();
            for (x, y) in tile.pixels() {
                for s in first..first + sampling.spp {
                    let (mut sampler, ray) = camera_sample(scene, &sampling, x, y, s);
                    stats.rays.camera += 1;
                    let l = integrator.radiance(scene, ray, &mut sampler, &mut stats.rays, &mut scratch);
                    if l.is_finite() {
                        tile.add_sample(x, y, l, 1.0);
                    } else {
                        stats.dropped_samples += 1;
                    }
                }
            }
            progress.advance(1);
            (tile, stats)
        })
        .collect();
    let mut stats = RenderStats::default();
    for (tile, s) in &tiles {
        film.add_tile(tile);
        stats += *s;
    }
    stats
}

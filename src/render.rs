//! Rendering an image: the film is cut into 16 x 16 tiles that rayon
//! renders in parallel. Each camera sample draws from its own random stream
//! (seed, pixel, sample), and each pixel sums its samples in a fixed order,
//! so the image is bit-identical at any thread count. Samples that come out
//! NaN or infinite are dropped (and counted), never written.

use crate::color::Rgb;
use crate::error::Result;
use crate::film::Film;
use crate::integrator::{RayCount, path};
use crate::math::Vec2;
use crate::sampling::{Pass, Rng};
use crate::scene::Scene;
use rayon::prelude::*;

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

/// A rendered image and what it cost.
#[derive(Debug, Clone)]
pub struct Rendered {
    /// Mean radiance per pixel.
    pub film: Film,
    /// Counters.
    pub stats: RenderStats,
}

/// Number of tiles `render` reports progress in.
#[must_use]
pub fn tile_count(scene: &Scene) -> u64 {
    u64::from(scene.render.width.div_ceil(TILE)) * u64::from(scene.render.height.div_ceil(TILE))
}

/// Render `scene` with its integrator on the current rayon pool, calling
/// `progress(1)` after each tile.
///
/// # Errors
/// When the film cannot be allocated.
pub fn render(scene: &Scene, progress: &(dyn Fn(u64) + Sync)) -> Result<Rendered> {
    let (w, h) = (scene.render.width, scene.render.height);
    let mut film = Film::new(w, h)?;
    let (tx, ty) = (w.div_ceil(TILE), h.div_ceil(TILE));
    let tiles: Vec<(u32, u32, Vec<Rgb>, RenderStats)> = (0..tx * ty)
        .into_par_iter()
        .map(|t| {
            let (x0, y0) = ((t % tx) * TILE, (t / tx) * TILE);
            let (x1, y1) = ((x0 + TILE).min(w), (y0 + TILE).min(h));
            let mut stats = RenderStats::default();
            let mut px = Vec::with_capacity(((x1 - x0) * (y1 - y0)) as usize);
            for y in y0..y1 {
                for x in x0..x1 {
                    px.push(render_pixel(scene, x, y, &mut stats));
                }
            }
            progress(1);
            (x0, y0, px, stats)
        })
        .collect();
    let mut stats = RenderStats::default();
    for (x0, y0, px, s) in tiles {
        let tw = (x0 + TILE).min(w) - x0;
        for (i, p) in px.into_iter().enumerate() {
            let (x, y) = (x0 + i as u32 % tw, y0 + i as u32 / tw);
            film.pixels[(y * w + x) as usize] = p;
        }
        stats.rays += s.rays;
        stats.dropped_samples += s.dropped_samples;
    }
    Ok(Rendered { film, stats })
}

/// The mean of pixel (x, y)'s samples.
fn render_pixel(scene: &Scene, x: u32, y: u32, stats: &mut RenderStats) -> Rgb {
    let pixel = u64::from(y) * u64::from(scene.render.width) + u64::from(x);
    let mut sum = glam::DVec3::ZERO;
    let mut kept = 0u32;
    for s in 0..scene.render.spp {
        let mut rng = Rng::new(scene.render.seed, Pass::Camera, pixel, u64::from(s));
        let film = Vec2::new(x as f32 + rng.f32(), y as f32 + rng.f32());
        let ray = scene.camera.ray(film, rng.vec2());
        stats.rays.camera += 1;
        let l = path::radiance(scene, ray, &mut rng, &mut stats.rays);
        if l.is_finite() {
            sum += l.as_dvec3();
            kept += 1;
        } else {
            stats.dropped_samples += 1;
        }
    }
    if kept == 0 {
        Rgb::ZERO
    } else {
        (sum / f64::from(kept)).as_vec3()
    }
}

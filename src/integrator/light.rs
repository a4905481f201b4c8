//! The light tracer: the adjoint of the path tracer, and bidirectional
//! path tracing's strategies t = 1 alone, unweighted. Each pass traces one
//! light path per pixel (the bidirectional tracer's light subpath: emitted
//! like photons, by the light-path walker, with its Russian roulette and
//! shading-normal correction) and joins every vertex that can scatter
//! toward the camera to a lens point by a shadow ray; the light that
//! vertex sends along the connection, times the camera's importance
//! ([`crate::camera::Camera::connect`]), is splatted onto the pixels the
//! pixel filter spreads it over. The emitting point of an area light is
//! joined too (the light seen straight from the camera). A splat is one
//! light path's contribution; the film averages the splats over every
//! light path traced.
//!
//! What it cannot render, by construction: anything seen through a delta
//! lobe from the camera (a mirror's or glass's image: a connection cannot
//! end on a delta surface), lights of no area seen directly (points,
//! spots), and the background or a directional light seen directly (no
//! light path reaches the camera from infinity). It needs a perspective
//! camera. Caustics on diffuse surfaces, which a path tracer finds only by
//! chance, it renders at once. In a medium around the camera its variance
//! is unbounded: a scattering at distance d from the lens splats 1 / d^2
//! with no cosine to temper it, and the square of that integrated over
//! the volume diverges at the lens (a fog furnace's image means over 16
//! seeds scatter from 1.7 to 4.7 about the exact 2.5); bidirectional
//! path tracing weighs such connections down.
//!
//! Light path i of pass p draws every random number from stream (seed,
//! p * pixels + i), and chunks of paths are splatted in order: the same
//! bits at any thread count.

use super::RayCount;
use super::bdpt::{Emitted, join_lens, light_subpath};
use crate::error::{Error, Result};
use crate::film::{Film, Splats};
use crate::sampling::{Pass, Rng};
use crate::scene::Scene;
use crate::settings::Settings;
use rayon::prelude::*;

/// Light paths traced per parallel work item.
const CHUNK: u64 = 1024;

/// The light tracer and its settings.
#[derive(Debug)]
pub struct LightTracer {
    /// Its settings.
    pub settings: Settings,
}

impl LightTracer {
    /// The light tracer for `scene`.
    ///
    /// # Errors
    /// The scene has a subsurface material, or an orthographic camera.
    pub fn new(scene: &Scene, settings: Settings) -> Result<Self> {
        super::refuse_subsurface(scene, "light")?;
        if scene.camera.is_orthographic() {
            return Err(Error::Scene {
                file: scene.file.clone(),
                at: None,
                msg: "camera.type: the light integrator needs a perspective camera (an orthographic camera's rays \
                      share one direction, which no light path can be connected to)"
                    .into(),
            });
        }
        Ok(LightTracer { settings })
    }

    /// Pass `index`: one light path per pixel, splatted onto `film` in
    /// chunk order. Returns the rays traced.
    pub fn pass(&self, scene: &Scene, index: u32, film: &mut Film) -> RayCount {
        let paths = u64::from(scene.image.width) * u64::from(scene.image.height);
        let first = u64::from(index) * paths;
        let image = &scene.image;
        let chunks: Vec<(Splats, RayCount)> = (0..paths.div_ceil(CHUNK))
            .into_par_iter()
            .map(|c| {
                let (mut splats, mut rays, mut path) = (Splats::default(), RayCount::default(), Vec::new());
                for i in c * CHUNK..((c + 1) * CHUNK).min(paths) {
                    let mut rng = Rng::new(self.settings.sampling.seed, Pass::LightPaths, first + i, 0);
                    rays.camera += 1;
                    let u = Emitted { pick: rng.f32(), pos: rng.vec2(), dir: rng.vec2() };
                    light_subpath::<false>(scene, &self.settings, u, &mut rng, &mut path);
                    for s in 1..=path.len() {
                        let Some(j) = join_lens(scene, &path[..s], &mut rng, &mut rays) else { continue };
                        if let Some(at) = j.film
                            && j.value != crate::color::Rgb::ZERO
                            && j.value.is_finite()
                        {
                            splats.spread(image.pixel_filter, (image.width, image.height), at, j.value);
                        }
                    }
                }
                (splats, rays)
            })
            .collect();
        let mut rays = RayCount::default();
        for (splats, r) in &chunks {
            film.add_splats(splats);
            rays += *r;
        }
        film.add_light_paths(paths);
        rays
    }
}

//! The light tracer: the adjoint of the path tracer. Each pass traces one
//! light path per pixel (emitted like photons, by the light-path walker,
//! with its Russian roulette and shading-normal correction) and connects
//! every vertex that can scatter toward the camera to a lens point by a
//! shadow ray; the light that vertex sends along the connection, times the
//! camera's importance ([`crate::camera::Camera::connect`]), is splatted
//! onto the pixels the pixel filter spreads it over. The emitting point of
//! an area light is connected too (the light seen straight from the
//! camera). A splat is one light path's contribution; the film averages
//! the splats over every light path traced.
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
use crate::color::Rgb;
use crate::error::{Error, Result};
use crate::film::{Film, Splats};
use crate::lightpath::{LightSink, LightVertex, MediumVertex, WalkLimits, adjoint_correction, walk};
use crate::math::{Ray, Vec2, Vec3};
use crate::pixel_filter::PixelFilter;
use crate::sampling::{Pass, Rng};
use crate::scene::{Scene, spawn};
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
        let limits = WalkLimits { max_depth: self.settings.max_depth, max_survival: self.settings.max_survival() };
        let chunks: Vec<(Splats, RayCount)> = (0..paths.div_ceil(CHUNK))
            .into_par_iter()
            .map(|c| {
                let mut sink = CameraSink {
                    scene,
                    max_depth: self.settings.max_depth,
                    splats: Splats::default(),
                    rays: RayCount::default(),
                };
                for i in c * CHUNK..((c + 1) * CHUNK).min(paths) {
                    let mut rng = Rng::new(self.settings.sampling.seed, Pass::LightPaths, first + i, 0);
                    sink.rays.camera += 1;
                    trace_one(scene, limits, &mut rng, &mut sink);
                }
                (sink.splats, sink.rays)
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

/// One light path: its emission connected to the camera where an area
/// light is seen, then its walk.
fn trace_one(scene: &Scene, limits: WalkLimits, rng: &mut Rng, sink: &mut CameraSink) {
    let Some((li, pick)) = scene.pick_light(rng.f32()) else { return };
    let light = &scene.lights[li];
    let (u_pos, u_dir) = (rng.vec2(), rng.vec2());
    let Some(e) = light.sample_le(&scene.light_context(), u_pos, u_dir) else { return };
    let medium = scene.emission_medium(li);
    if let Some((n, le)) = e.seen {
        // The light's point seen from the camera: Le |cos| / (pdf_A p_light).
        let u = rng.vec2();
        if let Some(c) = scene.camera.connect(e.origin, u, film_margin(scene)) {
            let to_camera = (c.lens - e.origin).normalize();
            let cos = n.dot(to_camera);
            if cos > 0.0 {
                let from = e.surface.map_or(crate::math::NO_PRIM, |(s, i)| scene.accel().slot_of(s, i));
                let ray = Ray { from_prim: from, ..Ray::new(e.origin, to_camera) };
                let l = le * (cos / (e.pdf_pos * pick));
                sink.splat(ray, medium, c.lens, c.film, l * c.factor, rng);
            }
        }
    }
    let power = e.power / pick;
    walk(scene, &e, power, medium, limits, rng, sink);
}

/// The walker's sink: each vertex connected to the camera.
struct CameraSink<'a> {
    scene: &'a Scene,
    /// Most scattering events of a path (the connection's vertex counts).
    max_depth: u32,
    splats: Splats,
    rays: RayCount,
}

/// How far off the film a connection may land and still reach a pixel
/// through `scene`'s pixel filter.
fn film_margin(scene: &Scene) -> f32 {
    match scene.image.pixel_filter {
        PixelFilter::Box => 0.0,
        f => f.radius(),
    }
}

impl CameraSink<'_> {
    /// Splat `value` (the connection's light times the camera's factor)
    /// at film position `film` if the shadow ray `ray` (in `medium`) reaches
    /// the lens point: times its transmittance, spread by the pixel filter.
    fn splat(&mut self, ray: Ray, medium: Option<u32>, lens: Vec3, film: Vec2, value: Rgb, rng: &mut Rng) {
        if value == Rgb::ZERO || !value.is_finite() {
            return;
        }
        self.rays.total += 1;
        // Camera rays start `near` from the lens: what lies nearer is not seen.
        let dist = (lens - ray.origin).length() - self.scene.camera.near();
        let tr = self.scene.transmittance(ray, dist, medium, rng);
        if tr == Rgb::ZERO {
            return;
        }
        let value = value * tr;
        let filter = self.scene.image.pixel_filter;
        let (w, h) = (self.scene.image.width as i64, self.scene.image.height as i64);
        let r = filter.radius();
        let (x0, x1) = ((film.x - r - 0.5).floor() as i64, (film.x + r - 0.5).ceil() as i64);
        let (y0, y1) = ((film.y - r - 0.5).floor() as i64, (film.y + r - 0.5).ceil() as i64);
        if filter == PixelFilter::Box {
            // The box: the one pixel the point lies in.
            let (x, y) = (film.x.floor() as i64, film.y.floor() as i64);
            if (0..w).contains(&x) && (0..h).contains(&y) {
                self.splats.splat(x as u32, y as u32, value);
            }
            return;
        }
        for y in y0.max(0)..=y1.min(h - 1) {
            for x in x0.max(0)..=x1.min(w - 1) {
                let d = film - Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
                let weight = filter.density(d);
                if weight > 0.0 {
                    self.splats.splat(x as u32, y as u32, value * weight);
                }
            }
        }
    }
}

impl LightSink for CameraSink<'_> {
    fn vertex(&mut self, v: &LightVertex, rng: &mut Rng) {
        // The connection scatters at the vertex: one event more than the
        // path has made.
        if v.bounces >= self.max_depth {
            return;
        }
        let Some(c) = self.scene.camera.connect(v.hit.p, rng.vec2(), film_margin(self.scene)) else { return };
        let to_camera = (c.lens - v.hit.p).normalize();
        let sh = &v.hit.shading;
        // The light the vertex sends toward the lens: the BSDF (a delta's is
        // zero) with the cosine at the shading normal and the adjoint
        // correction, as the walker weights its own scatterings.
        let f = v.material.eval(sh, to_camera, v.toward_light)
            * (to_camera.dot(sh.n).abs() * adjoint_correction(sh, v.toward_light, to_camera));
        if f == Rgb::ZERO {
            return;
        }
        let ray = spawn(v.hit, to_camera);
        let medium = self.scene.medium_after(v.hit, to_camera);
        self.splat(ray, medium, c.lens, c.film, v.power * f * c.factor, rng);
    }

    fn medium_vertex(&mut self, v: &MediumVertex, rng: &mut Rng) -> bool {
        if let Some(c) = self.scene.camera.connect(v.p, rng.vec2(), film_margin(self.scene)) {
            let to_camera = (c.lens - v.p).normalize();
            // Light travels along -toward_light and leaves toward the camera.
            let phase = self.scene.media[v.medium as usize].phase().p(-v.toward_light.dot(to_camera));
            self.splat(Ray::new(v.p, to_camera), Some(v.medium), c.lens, c.film, v.power * (phase * c.factor), rng);
        }
        true
    }
}

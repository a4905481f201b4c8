//! A loaded, validated scene: shapes with their BVH, materials, lights,
//! camera and the image it makes. Immutable and `Sync`: every pass shares
//! it by reference across threads. How to render it (integrator, samples,
//! photon parameters) is not the scene's: see [`crate::settings`].

pub mod build;
pub mod desc;
mod obj;
mod settings;
mod validate;

pub use build::{Loaded, load, parse};
pub use obj::obj_from_bytes;
pub use settings::{MAX_PHOTONS, Overrides};

use crate::accel::Accel;
use crate::camera::Camera;
use crate::color::Rgb;
use crate::error::Location;
use crate::light::{Light, LightContext};
use crate::material::{Material, Shading};
use crate::math::{Ray, Vec3, spawn_epsilon};
use crate::sampling::Discrete;
use crate::settings::ImageSettings;
use crate::shape::{Bounds, Geometry};
use std::path::PathBuf;

/// A shape: geometry, material, and its light if it emits.
#[derive(Debug, Clone)]
pub struct Shape {
    /// Material index.
    pub material: u32,
    /// Emitted radiance (front side), if an area light.
    pub emission: Option<Rgb>,
    /// Index into [`Scene::lights`] when emissive.
    pub light: Option<u32>,
}

/// Everything about a ray's closest hit that shading needs.
#[derive(Debug, Clone, Copy)]
pub struct Hit {
    /// Distance along the ray.
    pub t: f32,
    /// Position.
    pub p: Vec3,
    /// Normals (front side).
    pub shading: Shading,
    /// The ray arrived on the front side.
    pub front: bool,
    /// Shape index.
    pub shape: u32,
    /// Primitive slot (for spawning rays that leave it).
    pub prim: u32,
}

/// A renderable scene.
#[derive(Debug)]
pub struct Scene {
    /// The scene file it came from.
    pub file: PathBuf,
    /// The image the camera makes.
    pub image: ImageSettings,
    /// Camera.
    pub camera: Camera,
    /// Materials, by index.
    pub materials: Vec<Material>,
    /// Each material's name and where its `type` key stands in the file
    /// (for errors about it).
    pub material_names: Vec<(String, Option<Location>)>,
    /// Shapes, by index.
    pub shapes: Vec<Shape>,
    /// Shape geometry, by index (parallel to `shapes`).
    pub geometry: Vec<Geometry>,
    /// Lights, area lights included.
    pub lights: Vec<Light>,
    /// Index of the background light, if the background is not black.
    pub background_light: Option<u32>,
    /// Radiance of rays that leave the scene.
    pub background: Rgb,
    /// Lights chosen by power (their selection weights).
    pub light_distribution: Discrete,
    /// Axis-aligned bounds of all shapes.
    pub bounds: Bounds,
    /// What the loader found doubtful but could render (the command line
    /// prints each on stderr).
    pub warnings: Vec<String>,
    accel: Accel,
}

impl Scene {
    /// Scene facts lights need.
    #[must_use]
    pub fn light_context(&self) -> LightContext<'_> {
        LightContext {
            shapes: &self.geometry,
            scene_radius: self.bounding_radius(),
            scene_center: self.bounding_center(),
        }
    }

    /// The ray-intersection accelerator.
    #[must_use]
    pub fn accel(&self) -> &Accel {
        &self.accel
    }

    /// Radius of a sphere around the bounds' centre enclosing them.
    #[must_use]
    pub fn bounding_radius(&self) -> f32 {
        0.5 * (self.bounds.1 - self.bounds.0).length()
    }

    /// Centre of the bounds.
    #[must_use]
    pub fn bounding_center(&self) -> Vec3 {
        0.5 * (self.bounds.0 + self.bounds.1)
    }

    /// The closest hit along `ray`.
    #[must_use]
    pub fn intersect(&self, ray: &Ray) -> Option<Hit> {
        let h = self.accel.intersect(ray)?;
        let (shape, index) = self.accel.owner(h.prim);
        let p = ray.at(h.t);
        let (ng, n) = match &self.geometry[shape as usize] {
            Geometry::Sphere(s) => {
                // Normalised: a hit point a few ulps off the surface would
                // otherwise give a normal shorter than 1, a reflection that
                // is not unit length, and an error that grows bounce by bounce.
                let n = ((p - s.center) / s.radius).normalize();
                (n, n)
            }
            Geometry::Quad(q) => (q.normal, q.normal),
            Geometry::Mesh(m) => {
                let ng = m.triangle(index as usize).cross().normalize();
                // Keep the shading normal on the geometric front side.
                let ns =
                    m.shading_normal(index as usize, h.uv).map_or(ng, |ns| if ns.dot(ng) < 0.0 { -ns } else { ns });
                (ng, ns)
            }
        };
        Some(Hit { t: h.t, p, shading: Shading { n, ng }, front: ray.dir.dot(ng) < 0.0, shape, prim: h.prim })
    }

    /// Radiance emitted by the surface at `hit` toward the ray's origin.
    #[must_use]
    pub fn emitted(&self, hit: &Hit) -> Rgb {
        match self.shapes[hit.shape as usize].emission {
            Some(le) if hit.front => le,
            _ => Rgb::ZERO,
        }
    }

    /// The material at `hit`.
    #[must_use]
    pub fn material(&self, hit: &Hit) -> &Material {
        &self.materials[self.shapes[hit.shape as usize].material as usize]
    }

    /// Choose a light by power: (index, probability).
    #[must_use]
    pub fn pick_light(&self, u: f32) -> Option<(usize, f32)> {
        self.light_distribution.sample(u)
    }

    /// Probability that [`Self::pick_light`] returns light `i`.
    #[must_use]
    pub fn light_pick_prob(&self, i: usize) -> f32 {
        self.light_distribution.prob(i)
    }

    /// The fraction of light that travels from `from` toward `wi` over
    /// `dist` unabsorbed: 1 or 0 (blocked) in vacuum. Participating media
    /// will make it a colour.
    ///
    /// The segment stops short of its far end by the rounding error of a
    /// point there ([`spawn_epsilon`] of its coordinates), so the light's own
    /// surface does not block it; a fixed fraction of the length would not
    /// do: for smallpt's light (radius 600) 1e-4 of the distance is 0.06,
    /// enough to see light-sphere points hidden just above the ceiling.
    #[must_use]
    pub fn transmittance(&self, from: &Hit, wi: Vec3, dist: f32) -> Rgb {
        let mut ray = spawn(from, wi);
        ray.t_max = if dist.is_finite() { dist - spawn_epsilon(from.p + wi * dist) } else { f32::INFINITY };
        if ray.t_max > 0.0 && self.accel.occluded(&ray) { Rgb::ZERO } else { Rgb::ONE }
    }
}

/// A ray leaving the surface at `hit` in direction `dir`.
#[must_use]
pub fn spawn(hit: &Hit, dir: Vec3) -> Ray {
    Ray { origin: hit.p, dir, t_max: f32::INFINITY, from_prim: hit.prim }
}

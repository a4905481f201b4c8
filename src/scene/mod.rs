//! A loaded, validated scene: shapes with their BVH, materials, media,
//! lights, camera and the image it makes. Immutable and `Sync`: every pass
//! shares it by reference across threads. How to render it (integrator,
//! samples, photon parameters) is not the scene's: see
//! [`crate::settings`].
//!
//! Where media are: `render.medium` fills all space outside closed
//! shapes, a closed shape (a sphere, a closed mesh) holds its `interior`
//! or vacuum, and an open shape (a quad, an open mesh) lies in the medium
//! around it. The loader works out, once, which medium each side of each
//! surface faces ([`Shape::inside`], [`Shape::outside`]), so a ray that
//! leaves a surface knows its medium from the side it leaves by alone
//! ([`Scene::medium_after`]). Tracing passes straight through null
//! boundaries (the `interface` material) and hands each medium segment on
//! the way to the caller ([`Scene::pass`]).

pub mod build;
pub mod desc;
pub mod mesh;
mod obj;
pub mod pbrt;
pub mod ply;
mod settings;
pub mod subdivision;
mod validate;

pub use build::{Loaded, load, parse};
pub use obj::obj_from_bytes;
pub use settings::{MAX_PHOTONS, MAX_SPP, Overrides};

use crate::accel::Accel;
use crate::camera::Camera;
use crate::color::Rgb;
use crate::error::Location;
use crate::light::{Light, LightContext};
use crate::material::{Material, Shading};
use crate::math::{Ray, Vec2, Vec3, spawn_epsilon};
use crate::medium::Medium;
use crate::sampling::Discrete;
use crate::sampling::Rng;
use crate::settings::ImageSettings;
use crate::shape::{Bounds, Geometry};
use crate::texture::ImageTexture;
use std::borrow::Cow;
use std::path::PathBuf;

/// A shape: geometry, material, and its light if it emits.
#[derive(Debug, Clone)]
pub struct Shape {
    /// Material index.
    pub material: u32,
    /// Emitted radiance (front side), if an area light.
    pub emission: Option<Rgb>,
    /// Whether the emission leaves the back side too.
    pub two_sided: bool,
    /// A tangent-space normal map (a texture index) that tilts the
    /// shading normal.
    pub normal_map: Option<u32>,
    /// Index into [`Scene::lights`] when emissive.
    pub light: Option<u32>,
    /// Whether the surface is closed (a sphere, a closed mesh).
    pub closed: bool,
    /// The sign of the front normal against the outward direction (1 but
    /// for a closed mesh wound inward).
    pub outward: f32,
    /// The medium inside a closed shape (its `interior`; `None`: vacuum);
    /// for an open shape, the medium around it.
    pub inside: Option<u32>,
    /// The medium outside: that of the innermost closed shape holding this
    /// one, or `render.medium`.
    pub outside: Option<u32>,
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
    /// Texture coordinates: a quad's (s, t) along its edges, a sphere's
    /// (phi / 2 pi, 1 - theta / pi) about +z, a mesh's interpolated; zero
    /// on a shape with no texture or normal map, where nothing reads them.
    pub uv: Vec2,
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
    /// Image textures, by index.
    pub textures: Vec<ImageTexture>,
    /// Each material's texture, whose colour replaces its albedo at a hit
    /// (parallel to `materials`).
    pub material_textures: Vec<Option<u32>>,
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
    /// Participating media, by index.
    pub media: Vec<Medium>,
    /// Each medium's name (for reports and errors).
    pub medium_names: Vec<String>,
    /// The medium filling space outside closed shapes (`render.medium`).
    pub medium: Option<u32>,
    /// The medium the camera is in.
    pub camera_medium: Option<u32>,
    /// The medium each light emits into, by light index (empty without
    /// media).
    pub light_media: Vec<Option<u32>>,
    /// Whether any shape is a null boundary (`interface`): tracing then
    /// has surfaces to pass through.
    pub has_interfaces: bool,
    accel: Accel,
}

/// Where a ray passed by [`Scene::pass`] ended.
#[derive(Debug, Clone, Copy)]
pub enum Passed {
    /// At a surface that scatters (its `t` counts from the ray's origin,
    /// across the interfaces passed).
    Surface(Hit),
    /// It left the scene.
    Escaped,
    /// A segment's visitor stopped it in a medium.
    Stopped,
}

/// The fixed direction of the probe rays that find which medium holds a
/// point: off every axis, so it does not run along the edges of boxes
/// built from quads.
const PROBE_DIR: Vec3 = Vec3::new(0.572_705_1, 0.617_914_5, 0.538_606_4);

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
        let geometry = &self.geometry[shape as usize];
        let (ng, n) = match geometry {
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
        // Texture coordinates and tangents only where a texture reads
        // them (most hits need neither).
        let s = &self.shapes[shape as usize];
        if s.normal_map.is_none() && self.material_textures[s.material as usize].is_none() {
            return Some(Hit {
                t: h.t,
                p,
                shading: Shading { n, ng },
                front: ray.dir.dot(ng) < 0.0,
                shape,
                prim: h.prim,
                uv: Vec2::ZERO,
            });
        }
        let (uv, dpdu) = match geometry {
            Geometry::Sphere(_) => {
                let phi = n.y.atan2(n.x).rem_euclid(2.0 * std::f32::consts::PI);
                let uv = Vec2::new(
                    phi / (2.0 * std::f32::consts::PI),
                    1.0 - n.z.clamp(-1.0, 1.0).acos() / std::f32::consts::PI,
                );
                (uv, Vec3::new(-n.y, n.x, 0.0).try_normalize())
            }
            Geometry::Quad(q) => (h.uv, q.u.try_normalize()),
            Geometry::Mesh(m) => (m.texture_uv(index as usize, h.uv), m.dpdu(index as usize)),
        };
        let n = match s.normal_map {
            Some(t) => self.normal_mapped(&self.textures[t as usize], n, ng, uv, dpdu),
            None => n,
        };
        Some(Hit { t: h.t, p, shading: Shading { n, ng }, front: ray.dir.dot(ng) < 0.0, shape, prim: h.prim, uv })
    }

    /// Shading normal `n` (front side, geometric normal `ng`) tilted by
    /// the normal map `map` at texture coordinates `uv`: the texel's
    /// 2 c - 1 in the frame of the tangent dp/du (made perpendicular to
    /// `n`), n x tangent and `n`, as pbrt-v4 reads normal maps. A tilt
    /// past the geometric horizon, or no tangent, keeps `n`.
    fn normal_mapped(&self, map: &ImageTexture, n: Vec3, ng: Vec3, uv: Vec2, dpdu: Option<Vec3>) -> Vec3 {
        let Some(t) = dpdu.and_then(|t| (t - n * t.dot(n)).try_normalize()) else { return n };
        let b = n.cross(t);
        let c = map.eval(uv) * 2.0 - Rgb::ONE;
        match (t * c.x + b * c.y + n * c.z).try_normalize() {
            Some(ns) if ns.dot(ng) > 0.0 => ns,
            _ => n,
        }
    }

    /// Radiance emitted by the surface at `hit` toward the ray's origin.
    #[must_use]
    pub fn emitted(&self, hit: &Hit) -> Rgb {
        let shape = &self.shapes[hit.shape as usize];
        match shape.emission {
            Some(le) if hit.front || shape.two_sided => le,
            _ => Rgb::ZERO,
        }
    }

    /// Radiance of a ray that leaves the scene along `dir`: the
    /// background's or the environment map's.
    #[must_use]
    pub fn background_radiance(&self, dir: Vec3) -> Rgb {
        self.background_light.map_or(Rgb::ZERO, |i| self.lights[i as usize].radiance_from(dir))
    }

    /// The material at `hit`: the shape's, its albedo taken from its
    /// texture at the hit's texture coordinates where it has one.
    #[must_use]
    pub fn material(&self, hit: &Hit) -> Cow<'_, Material> {
        let m = self.shapes[hit.shape as usize].material as usize;
        match self.material_textures[m] {
            Some(t) => Cow::Owned(self.materials[m].with_albedo(self.textures[t as usize].eval(hit.uv))),
            None => Cow::Borrowed(&self.materials[m]),
        }
    }

    /// The mean albedo of material `m` (its texture's mean where it has
    /// one), for methods that see a surface as large patches.
    #[must_use]
    pub fn mean_albedo(&self, m: usize) -> Option<Rgb> {
        let albedo = self.materials[m].albedo()?;
        Some(self.material_textures[m].map_or(albedo, |t| self.textures[t as usize].mean().min(Rgb::ONE)))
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

    /// The medium a ray leaving `hit` in direction `dir` travels in: by
    /// the side of the surface it leaves by.
    #[must_use]
    pub fn medium_after(&self, hit: &Hit, dir: Vec3) -> Option<u32> {
        let s = &self.shapes[hit.shape as usize];
        if s.closed && dir.dot(hit.shading.ng) * s.outward < 0.0 { s.inside } else { s.outside }
    }

    /// Follow `ray`, starting in `medium`, straight through null boundaries
    /// to the first surface that scatters, before `ray.t_max`. Each stretch
    /// inside a medium goes to `segment(ray, end, medium)` first (the
    /// stretch runs from the segment ray's origin to `end` along it); a
    /// visitor that returns false stops the ray there.
    pub fn pass(
        &self,
        mut ray: Ray,
        mut medium: Option<u32>,
        mut segment: impl FnMut(&Ray, f32, u32) -> bool,
    ) -> Passed {
        let mut travelled = 0.0f32;
        loop {
            let found = self.intersect(&ray);
            if let Some(m) = medium {
                let end = found.map_or(ray.t_max, |h| h.t);
                if !segment(&ray, end, m) {
                    return Passed::Stopped;
                }
            }
            let Some(mut hit) = found else { return Passed::Escaped };
            if !self.has_interfaces || !self.material(&hit).is_interface() {
                hit.t += travelled;
                return Passed::Surface(hit);
            }
            medium = self.medium_after(&hit, ray.dir);
            travelled += hit.t;
            ray = Ray { origin: hit.p, dir: ray.dir, t_max: ray.t_max - hit.t, from_prim: hit.prim };
        }
    }

    /// The fraction of light that travels along `ray` (in `medium` at its
    /// origin) over `dist` unabsorbed: 0 where a surface other than a null
    /// boundary blocks it, else the product of the media's transmittances
    /// on the way (exact in homogeneous media, an unbiased estimate by
    /// ratio tracking in grids, drawing from `rng`).
    ///
    /// The segment stops short of its far end by the rounding error of a
    /// point there ([`spawn_epsilon`] of its coordinates), so the light's own
    /// surface does not block it; a fixed fraction of the length would not
    /// do: for smallpt's light (radius 600) 1e-4 of the distance is 0.06,
    /// enough to see light-sphere points hidden just above the ceiling.
    pub fn transmittance(&self, mut ray: Ray, dist: f32, medium: Option<u32>, rng: &mut Rng) -> Rgb {
        ray.t_max = if dist.is_finite() { dist - spawn_epsilon(ray.origin + ray.dir * dist) } else { f32::INFINITY };
        if ray.t_max <= 0.0 {
            return Rgb::ONE;
        }
        if !self.has_interfaces {
            // Nothing to pass through: any hit blocks, and one medium spans the ray.
            if self.accel.occluded(&ray) {
                return Rgb::ZERO;
            }
            return medium.map_or(Rgb::ONE, |m| self.media[m as usize].transmittance(&ray, ray.t_max, rng));
        }
        let mut tr = Rgb::ONE;
        let passed = self.pass(ray, medium, |r, end, m| {
            tr *= self.media[m as usize].transmittance(r, end, rng);
            tr != Rgb::ZERO
        });
        if matches!(passed, Passed::Escaped) { tr } else { Rgb::ZERO }
    }

    /// [`Self::transmittance`] of a shadow ray leaving the surface at
    /// `from` toward `wi`.
    pub fn transmittance_from(&self, from: &Hit, wi: Vec3, dist: f32, rng: &mut Rng) -> Rgb {
        self.transmittance(spawn(from, wi), dist, self.medium_after(from, wi), rng)
    }

    /// The medium at point `p`, ignoring shape `skip`: a probe ray counts
    /// its crossings of each closed shape; the shapes crossed an odd
    /// number of times hold `p`, and the innermost of them is the first
    /// one the probe leaves. Outside them all, `render.medium`. Used once
    /// per shape and for the camera at load time.
    #[must_use]
    pub fn medium_at(&self, p: Vec3, skip: Option<u32>) -> Option<u32> {
        let mut ray = Ray::new(p, PROBE_DIR);
        // (shape, crossings), in the order the probe first meets them.
        let mut crossed: Vec<(u32, u32)> = Vec::new();
        // Bounded, in case coincident surfaces hand the probe back and forth.
        for _ in 0..100_000 {
            let Some(h) = self.accel.intersect(&ray) else { break };
            let (t, shape, prim) = (h.t, self.accel.owner(h.prim).0, h.prim);
            if Some(shape) != skip && self.shapes[shape as usize].closed {
                match crossed.iter_mut().find(|(s, _)| *s == shape) {
                    Some((_, n)) => *n += 1,
                    None => crossed.push((shape, 1)),
                }
            }
            ray = Ray { origin: ray.at(t), dir: PROBE_DIR, t_max: f32::INFINITY, from_prim: prim };
        }
        match crossed.iter().find(|(_, n)| n % 2 == 1) {
            Some(&(shape, _)) => self.shapes[shape as usize].inside,
            None => self.medium,
        }
    }

    /// Work out which medium each side of each surface faces and which the
    /// camera is in (see the module doc); the shapes' `inside` holds their
    /// `interior` on entry.
    pub(crate) fn place_media(&mut self) {
        if self.media.is_empty() {
            return;
        }
        let outside: Vec<Option<u32>> = (0..self.shapes.len())
            .map(|i| {
                let p = self.geometry[i].sample_area(crate::math::Vec2::splat(0.5)).p;
                self.medium_at(p, Some(i as u32))
            })
            .collect();
        for (shape, out) in self.shapes.iter_mut().zip(outside) {
            shape.outside = out;
            if !shape.closed {
                shape.inside = out;
            }
        }
        self.camera_medium = self.medium_at(self.camera.position(), None);
        self.light_media = (0..self.lights.len())
            .map(|i| match &self.lights[i] {
                Light::Area { shape, .. } => {
                    // The front side emits: outward unless a closed mesh
                    // faces in. (A two-sided emitter has the same medium on
                    // both sides: the loader refuses any other.)
                    let s = &self.shapes[*shape as usize];
                    if s.closed && s.outward < 0.0 { s.inside } else { s.outside }
                }
                Light::Point { position, .. } | Light::Spot { position, .. } => self.medium_at(*position, None),
                // From beyond the scene's bounds.
                Light::Directional { .. } | Light::Background { .. } | Light::Environment(_) => self.medium,
            })
            .collect();
    }

    /// The medium light `i` emits into.
    #[must_use]
    pub fn emission_medium(&self, i: usize) -> Option<u32> {
        self.light_media.get(i).copied().flatten()
    }
}

/// A ray leaving the surface at `hit` in direction `dir`.
#[must_use]
pub fn spawn(hit: &Hit, dir: Vec3) -> Ray {
    Ray { origin: hit.p, dir, t_max: f32::INFINITY, from_prim: hit.prim }
}

//! The ray-intersection accelerator: an obvhs compressed wide BVH (CWBVH,
//! eight children per node) over every primitive of the scene.
//!
//! Primitives are stored in BVH leaf order, so the leaf index obvhs hands
//! to the intersection callback is directly the primitive's slot: no
//! indirection, and a leaf's triangles sit next to each other in memory.
//! Triangles carry their intersection data precomputed (a vertex and two
//! edges), so a test reads one 48-byte record.

use crate::math::{NO_PRIM, Ray, Vec2, Vec3, Vec3A};
use crate::shape::{Quad, Sphere, Triangle};
use obvhs::BvhBuildParams;
use obvhs::aabb::Aabb;
use obvhs::cwbvh::CwBvh;

/// One primitive's geometry.
#[derive(Debug, Clone, Copy)]
pub enum PrimGeom {
    /// A mesh triangle.
    Triangle(Triangle),
    /// A sphere.
    Sphere(Sphere),
    /// A parallelogram.
    Quad(Quad),
}

/// A primitive: its geometry plus the shape it belongs to and, for a mesh
/// triangle, the triangle's index in the mesh.
#[derive(Debug, Clone, Copy)]
pub struct Prim {
    /// Geometry.
    pub geom: PrimGeom,
    /// Index of the owning shape.
    pub shape: u32,
    /// Index of the triangle within its mesh (0 for other shapes).
    pub index: u32,
}

impl Prim {
    fn aabb(&self) -> Aabb {
        let (lo, hi) = match self.geom {
            PrimGeom::Triangle(t) => {
                let (a, b, c) = (t.v0, t.v0 + t.e1, t.v0 + t.e2);
                (a.min(b).min(c), a.max(b).max(c))
            }
            PrimGeom::Sphere(s) => (s.center - Vec3::splat(s.radius), s.center + Vec3::splat(s.radius)),
            PrimGeom::Quad(q) => {
                let (a, b, c, d) = (q.origin, q.origin + q.u, q.origin + q.v, q.origin + q.u + q.v);
                (a.min(b).min(c).min(d), a.max(b).max(c).max(d))
            }
        };
        Aabb::new(Vec3A::from(lo), Vec3A::from(hi))
    }

    /// Distance and parametric coordinates of the hit of `ray` in
    /// (`t_min`, `t_max`); `own` says the ray leaves this very primitive.
    #[inline]
    fn intersect(&self, ray: &Ray, t_min: f32, t_max: f32, own: bool) -> Option<(f32, Vec2)> {
        match &self.geom {
            // A ray leaving a plane cannot hit that plane again.
            PrimGeom::Triangle(t) if !own => t.intersect(ray.origin, ray.dir, t_min, t_max),
            PrimGeom::Quad(q) if !own => q.intersect(ray.origin, ray.dir, t_min, t_max),
            PrimGeom::Sphere(s) => s.intersect(ray.origin, ray.dir, t_min, t_max, own).map(|t| (t, Vec2::ZERO)),
            _ => None,
        }
    }
}

/// The closest hit of a ray: distance, primitive slot, parametric coordinates.
#[derive(Debug, Clone, Copy)]
pub struct PrimHit {
    /// Distance along the ray.
    pub t: f32,
    /// Slot of the primitive in [`Accel::prims`].
    pub prim: u32,
    /// Barycentrics (triangle), (s, t) (quad), or zero (sphere).
    pub uv: Vec2,
}

/// A BVH over primitives stored in leaf order.
#[derive(Debug, Clone)]
pub struct Accel {
    bvh: CwBvh,
    prims: Vec<Prim>,
    /// Smallest distance counted as a hit, relative to the origin's magnitude
    /// ([`crate::math::spawn_epsilon`]), for rays leaving a surface.
    eps_scale: f32,
}

impl Accel {
    /// Build the BVH and reorder `prims` into leaf order.
    #[must_use]
    pub fn build(prims: Vec<Prim>) -> Self {
        let aabbs: Vec<Aabb> = prims.iter().map(Prim::aabb).collect();
        let bvh = obvhs::cwbvh::builder::build_cwbvh(
            &aabbs,
            BvhBuildParams::medium_build(),
            &mut std::time::Duration::default(),
        );
        let ordered: Vec<Prim> = bvh.primitive_indices.iter().map(|&i| prims[i as usize]).collect();
        let bvh = CwBvh { primitive_indices: (0..ordered.len() as u32).collect(), ..bvh };
        Accel { bvh, prims: ordered, eps_scale: 1.0 }
    }

    /// The primitives, in leaf order.
    #[must_use]
    pub fn prims(&self) -> &[Prim] {
        &self.prims
    }

    fn t_min(&self, ray: &Ray) -> f32 {
        if ray.from_prim == NO_PRIM { 0.0 } else { self.eps_scale * crate::math::spawn_epsilon(ray.origin) }
    }

    fn obvhs_ray(ray: &Ray, t_min: f32) -> obvhs::ray::Ray {
        obvhs::ray::Ray::new(Vec3A::from(ray.origin), Vec3A::from(ray.dir), t_min, ray.t_max)
    }

    /// The closest hit along `ray`, if any.
    #[must_use]
    pub fn intersect(&self, ray: &Ray) -> Option<PrimHit> {
        let t_min = self.t_min(ray);
        let mut best: Option<PrimHit> = None;
        let mut hit = obvhs::ray::RayHit::none();
        self.bvh.ray_traverse(Self::obvhs_ray(ray, t_min), &mut hit, |r, id| {
            let prim = &self.prims[id];
            match prim.intersect(ray, t_min, r.tmax, id as u32 == ray.from_prim) {
                Some((t, uv)) => {
                    best = Some(PrimHit { t, prim: id as u32, uv });
                    t
                }
                None => f32::INFINITY,
            }
        });
        best
    }

    /// Whether anything lies along `ray` closer than `ray.t_max`.
    #[must_use]
    pub fn occluded(&self, ray: &Ray) -> bool {
        let t_min = self.t_min(ray);
        !self.bvh.ray_traverse_miss(Self::obvhs_ray(ray, t_min), |r, id| {
            let prim = &self.prims[id];
            prim.intersect(ray, t_min, r.tmax, id as u32 == ray.from_prim).map_or(f32::INFINITY, |(t, _)| t)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::{Pass, Rng, uniform_sphere};

    fn brute_force(prims: &[Prim], ray: &Ray) -> Option<f32> {
        prims.iter().filter_map(|p| p.intersect(ray, 0.0, ray.t_max, false).map(|(t, _)| t)).reduce(f32::min)
    }

    #[test]
    fn bvh_agrees_with_brute_force() {
        let mut rng = Rng::new(0, Pass::Test, 0, 0);
        let mut prims = Vec::new();
        for i in 0..500 {
            let c = Vec3::new(rng.f32(), rng.f32(), rng.f32()) * 10.0;
            let a = uniform_sphere(rng.vec2()) * 0.5;
            let b = uniform_sphere(rng.vec2()) * 0.5;
            prims.push(Prim { geom: PrimGeom::Triangle(Triangle::new(c, c + a, c + b)), shape: 0, index: i });
        }
        prims.push(Prim { geom: PrimGeom::Sphere(Sphere { center: Vec3::splat(5.0), radius: 1.0 }), shape: 1, index: 0 });
        let q = Quad::new(Vec3::ZERO, Vec3::X * 10.0, Vec3::Z * 10.0).unwrap();
        prims.push(Prim { geom: PrimGeom::Quad(q), shape: 2, index: 0 });
        let accel = Accel::build(prims.clone());
        for _ in 0..2000 {
            let o = Vec3::new(rng.f32(), rng.f32(), rng.f32()) * 10.0;
            let ray = Ray::new(o, uniform_sphere(rng.vec2()));
            let got = accel.intersect(&ray).map(|h| h.t);
            assert_eq!(got, brute_force(&prims, &ray));
            assert_eq!(accel.occluded(&Ray { t_max: 3.0, ..ray }), got.is_some_and(|t| t < 3.0));
        }
    }
}

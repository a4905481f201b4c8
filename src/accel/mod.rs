//! The ray-intersection accelerator: a four-wide BVH ([`bvh4`], built from
//! obvhs's BVH2) over every primitive of the scene.
//!
//! Primitives are stored in BVH leaf order, so the leaf index the traversal
//! hands to the intersection callback is directly the primitive's slot: no
//! indirection, and a leaf's triangles sit next to each other in memory.
//! Triangles carry their intersection data precomputed (an affine map to
//! the unit triangle), so a test reads one aligned 48-byte record.

pub mod bvh4;

use crate::math::{DVec3, Mat3, NO_PRIM, Ray, Vec2, Vec3, Vec3A};
use crate::shape::{Geometry, Quad, Sphere, Triangle};
use bvh4::Bvh4;
use obvhs::aabb::Aabb;

/// A primitive: a shape, and for a mesh the triangle's index in it (0 for
/// other shapes).
#[derive(Debug, Clone, Copy)]
struct Prim {
    shape: u32,
    index: u32,
}

/// Every primitive of `geometry`, shape by shape (a shape's primitives are
/// consecutive).
fn primitives(geometry: &[Geometry]) -> Vec<Prim> {
    let mut prims = Vec::new();
    for (shape, g) in geometry.iter().enumerate() {
        let shape = shape as u32;
        match g {
            Geometry::Sphere(_) | Geometry::Quad(_) => prims.push(Prim { shape, index: 0 }),
            Geometry::Mesh(m) => prims.extend((0..m.triangles.len() as u32).map(|index| Prim { shape, index })),
        }
    }
    prims
}

/// A primitive's bounds as obvhs wants them.
fn aabb_of(geometry: &[Geometry], p: Prim) -> Aabb {
    let (lo, hi) = match &geometry[p.shape as usize] {
        Geometry::Sphere(s) => s.bounds(),
        Geometry::Quad(q) => q.bounds(),
        Geometry::Mesh(m) => m.triangle(p.index as usize).bounds(),
    };
    Aabb::new(Vec3A::from(lo), Vec3A::from(hi))
}

/// The closest hit of a ray: distance, primitive slot, parametric coordinates.
#[derive(Debug, Clone, Copy)]
pub struct PrimHit {
    /// Distance along the ray.
    pub t: f32,
    /// Slot of the primitive (see [`Accel::owner`]).
    pub prim: u32,
    /// Barycentrics (triangle), (s, t) (quad), or zero (sphere).
    pub uv: Vec2,
}

/// What a BVH slot holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
enum Kind {
    Triangle,
    Sphere,
    Quad,
}

/// The hot data of one slot, one 48-byte record holding everything the
/// intersection test reads.
/// - Triangle: the rows of the linear map taking (e1, e2, e1 x e2) to the
///   unit axes, then v0, so that x -> M (x - v0) takes the triangle to the
///   unit triangle in the z = 0 plane; a test is three dot products with an
///   early exit after the first (the distance). Subtracting v0 first keeps
///   the precision of Möller–Trumbore for origins far from the triangle.
/// - Quad: origin, u, v, and w = (u x v) / |u x v|^2.
/// - Sphere: the exact (f64) centre and radius, each f64 split into the
///   bit patterns of two f32 lanes.
#[derive(Debug, Clone, Copy)]
#[repr(C, align(16))]
struct Slot([f32; 12]);

impl Slot {
    fn triangle(t: &Triangle) -> Self {
        let inv = Mat3::from_cols(t.e1, t.e2, t.cross()).inverse();
        let mut m = [0.0; 12];
        for i in 0..3 {
            m[i * 3..i * 3 + 3].copy_from_slice(&inv.row(i).to_array());
        }
        m[9..12].copy_from_slice(&t.v0.to_array());
        Slot(m)
    }

    fn quad(q: &Quad) -> Self {
        let mut m = [0.0; 12];
        let w = q.u.cross(q.v) / q.u.cross(q.v).length_squared();
        for (i, v) in [q.origin, q.u, q.v, w].iter().enumerate() {
            m[i * 3..i * 3 + 3].copy_from_slice(&v.to_array());
        }
        Slot(m)
    }

    fn sphere(s: &Sphere) -> Self {
        let mut m = [0.0; 12];
        let (c, r) = s.exact();
        for (i, v) in [c.x, c.y, c.z, r].into_iter().enumerate() {
            let bits = v.to_bits();
            m[2 * i] = f32::from_bits(bits as u32);
            m[2 * i + 1] = f32::from_bits((bits >> 32) as u32);
        }
        Slot(m)
    }

    /// The f64 stored in lanes 2i and 2i + 1 by [`Self::sphere`].
    fn f64_at(&self, i: usize) -> f64 {
        f64::from_bits(u64::from(self.0[2 * i].to_bits()) | (u64::from(self.0[2 * i + 1].to_bits()) << 32))
    }

    fn vec(&self, i: usize) -> Vec3 {
        Vec3::new(self.0[i * 3], self.0[i * 3 + 1], self.0[i * 3 + 2])
    }

    /// Quad test: the plane along w, then (s, t) in [0, 1]^2.
    #[inline(always)]
    fn hit_quad(&self, o: Vec3, d: Vec3, t_min: f32, t_max: f32) -> Option<(f32, Vec2)> {
        let (origin, u, v, w) = (self.vec(0), self.vec(1), self.vec(2), self.vec(3));
        let t = w.dot(origin - o) / w.dot(d);
        if !(t > t_min && t < t_max) {
            return None;
        }
        let p = o + t * d - origin;
        let s = w.dot(p.cross(v));
        let r = w.dot(u.cross(p));
        ((0.0..=1.0).contains(&s) && (0.0..=1.0).contains(&r)).then_some((t, Vec2::new(s, r)))
    }

    /// The triangle test on the precomputed map.
    #[inline(always)]
    fn hit_triangle(&self, o: Vec3, d: Vec3, t_min: f32, t_max: f32) -> Option<(f32, Vec2)> {
        let m = &self.0;
        let s = o - Vec3::new(m[9], m[10], m[11]);
        let row = |i: usize, v: Vec3| m[i * 3] * v.x + m[i * 3 + 1] * v.y + m[i * 3 + 2] * v.z;
        let t = -row(2, s) / row(2, d);
        if !(t > t_min && t < t_max) {
            return None;
        }
        let b1 = row(0, s) + t * row(0, d);
        if !(0.0..=1.0).contains(&b1) {
            return None;
        }
        let b2 = row(1, s) + t * row(1, d);
        (b2 >= 0.0 && b1 + b2 <= 1.0).then_some((t, Vec2::new(b1, b2)))
    }
}

/// A BVH over primitives stored in leaf order.
#[derive(Debug, Clone)]
pub struct Accel {
    bvh: Bvh4,
    kinds: Vec<Kind>,
    slots: Vec<Slot>,
    /// (shape, index in mesh) of each slot.
    owners: Vec<(u32, u32)>,
    /// Slot of each input primitive (the inverse of the leaf order).
    slot_of_prim: Vec<u32>,
    /// Index of each shape's first input primitive (shapes' primitives are
    /// consecutive in the input).
    shape_first: Vec<u32>,
}

impl Accel {
    /// Build the BVH over every primitive of `geometry` (spheres, quads,
    /// mesh triangles; shape i's primitives own slot owners (i, index)) and
    /// lay the primitives out in leaf order.
    #[must_use]
    pub fn build(geometry: &[Geometry]) -> Self {
        let prims = primitives(geometry);
        let aabbs: Vec<Aabb> = prims.iter().map(|&p| aabb_of(geometry, p)).collect();
        let bvh = Bvh4::build(&aabbs);
        let mut accel = Accel {
            kinds: Vec::with_capacity(prims.len()),
            slots: Vec::with_capacity(prims.len()),
            owners: Vec::with_capacity(prims.len()),
            slot_of_prim: vec![0; prims.len()],
            shape_first: Vec::new(),
            bvh,
        };
        for (i, p) in prims.iter().enumerate() {
            if p.shape as usize >= accel.shape_first.len() {
                accel.shape_first.resize(p.shape as usize + 1, i as u32);
            }
        }
        for (slot, &i) in accel.bvh.order.iter().enumerate() {
            accel.slot_of_prim[i as usize] = slot as u32;
        }
        for &i in &accel.bvh.order {
            let p = prims[i as usize];
            let (kind, slot) = match &geometry[p.shape as usize] {
                Geometry::Mesh(m) => (Kind::Triangle, Slot::triangle(&m.triangle(p.index as usize))),
                Geometry::Sphere(s) => (Kind::Sphere, Slot::sphere(s)),
                Geometry::Quad(q) => (Kind::Quad, Slot::quad(q)),
            };
            accel.kinds.push(kind);
            accel.slots.push(slot);
            accel.owners.push((p.shape, p.index));
        }
        accel
    }

    /// (shape, triangle index within its mesh) of slot `prim`.
    #[must_use]
    pub fn owner(&self, prim: u32) -> (u32, u32) {
        self.owners[prim as usize]
    }

    /// The slot of primitive `index` (triangle index for meshes, else 0) of `shape`.
    #[must_use]
    pub fn slot_of(&self, shape: u32, index: u32) -> u32 {
        self.slot_of_prim[(self.shape_first[shape as usize] + index) as usize]
    }

    /// Distance and parametric coordinates of the hit of slot `id`;
    /// `own` says the ray leaves this very primitive.
    #[inline(always)]
    fn hit_slot(&self, id: usize, ray: &Ray, t_min: f32, t_max: f32, own: bool) -> Option<(f32, Vec2)> {
        let slot = &self.slots[id];
        match self.kinds[id] {
            // A ray leaving a plane cannot hit that plane again.
            Kind::Triangle if !own => slot.hit_triangle(ray.origin, ray.dir, t_min, t_max),
            Kind::Quad if !own => slot.hit_quad(ray.origin, ray.dir, t_min, t_max),
            Kind::Sphere => {
                let center = DVec3::new(slot.f64_at(0), slot.f64_at(1), slot.f64_at(2));
                Sphere::intersect_exact(center, slot.f64_at(3), ray.origin, ray.dir, t_min, t_max, own)
                    .map(|t| (t, Vec2::ZERO))
            }
            _ => None,
        }
    }

    /// Smallest distance counted as a hit: zero for rays leaving no surface,
    /// a few ulps of the origin's magnitude otherwise (neighbouring
    /// triangles of the one left behind).
    fn t_min(ray: &Ray) -> f32 {
        if ray.from_prim == NO_PRIM { 0.0 } else { crate::math::spawn_epsilon(ray.origin) }
    }

    /// The closest hit along `ray`, if any.
    #[must_use]
    pub fn intersect(&self, ray: &Ray) -> Option<PrimHit> {
        let t_min = Self::t_min(ray);
        let mut best: Option<PrimHit> = None;
        self.bvh.traverse(ray.origin, ray.dir, t_min, ray.t_max, false, |id, t_max| {
            let (t, uv) = self.hit_slot(id, ray, t_min, t_max, id as u32 == ray.from_prim)?;
            best = Some(PrimHit { t, prim: id as u32, uv });
            Some(t)
        });
        best
    }

    /// Whether anything lies along `ray` closer than `ray.t_max`.
    #[must_use]
    pub fn occluded(&self, ray: &Ray) -> bool {
        let t_min = Self::t_min(ray);
        self.bvh.traverse(ray.origin, ray.dir, t_min, ray.t_max, true, |id, t_max| {
            self.hit_slot(id, ray, t_min, t_max, id as u32 == ray.from_prim).map(|(t, _)| t)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::{Pass, Rng, uniform_sphere};

    /// Reference: test every primitive with the shape module's routines.
    fn brute_force(geometry: &[Geometry], ray: &Ray) -> Option<f32> {
        geometry
            .iter()
            .flat_map(|g| match g {
                Geometry::Mesh(m) => (0..m.triangles.len())
                    .filter_map(|i| m.triangle(i).intersect(ray.origin, ray.dir, 0.0, ray.t_max).map(|h| h.0))
                    .collect::<Vec<_>>(),
                Geometry::Quad(q) => {
                    q.intersect(ray.origin, ray.dir, 0.0, ray.t_max).map(|h| h.0).into_iter().collect()
                }
                Geometry::Sphere(s) => s.intersect(ray.origin, ray.dir, 0.0, ray.t_max, false).into_iter().collect(),
            })
            .reduce(f32::min)
    }

    /// A mesh of `n` random small triangles, a sphere and a quad.
    fn random_geometry(rng: &mut Rng, n: u32) -> Vec<Geometry> {
        let mut positions = Vec::new();
        for _ in 0..n {
            let c = Vec3::new(rng.f32(), rng.f32(), rng.f32()) * 10.0;
            let (a, b) = (uniform_sphere(rng.vec2()) * 0.5, uniform_sphere(rng.vec2()) * 0.5);
            positions.extend([c, c + a, c + b]);
        }
        let triangles = (0..n).map(|i| [3 * i, 3 * i + 1, 3 * i + 2]).collect();
        let mut geometry: Vec<Geometry> =
            crate::shape::Mesh::new(positions, Vec::new(), triangles).map(Geometry::Mesh).into_iter().collect();
        geometry.push(Geometry::Sphere(Sphere::new(DVec3::splat(5.0), 1.0)));
        geometry.push(Geometry::Quad(Quad::new(Vec3::ZERO, Vec3::X * 10.0, Vec3::Z * 10.0).unwrap()));
        geometry
    }

    #[test]
    fn bvh_agrees_with_brute_force() {
        let mut rng = Rng::new(0, Pass::Test, 0, 0);
        for n in [0, 1, 5, 2000] {
            let geometry = random_geometry(&mut rng, n);
            let accel = Accel::build(&geometry);
            for _ in 0..2000 {
                let o = Vec3::new(rng.f32(), rng.f32(), rng.f32()) * 10.0;
                let ray = Ray::new(o, uniform_sphere(rng.vec2()));
                let got = accel.intersect(&ray).map(|h| h.t);
                let want = brute_force(&geometry, &ray);
                // The BVH's triangle test (an affine map) and the reference
                // (Möller–Trumbore) round differently: agree to 1e-5 relative.
                match (got, want) {
                    (Some(a), Some(b)) => assert!((a - b).abs() <= 1e-5 * b.max(1.0), "{a} vs {b}"),
                    (a, b) => assert_eq!(a.is_some(), b.is_some(), "{a:?} vs {b:?}"),
                }
                let short = Ray { t_max: 3.0, ..ray };
                assert_eq!(accel.occluded(&short), want.is_some_and(|t| t < 3.0));
            }
        }
    }

    /// Axis-parallel rays whose other components are -0.0 (a reflection
    /// or a light direction can produce them) hit what +0.0 rays hit.
    #[test]
    fn signed_zero_directions_hit_like_positive_zeros() {
        let mut rng = Rng::new(1, Pass::Test, 0, 0);
        let geometry = random_geometry(&mut rng, 500);
        let accel = Accel::build(&geometry);
        for _ in 0..2000 {
            let o = Vec3::new(rng.f32(), rng.f32(), rng.f32()) * 10.0;
            for axis in [Vec3::X, Vec3::Y, Vec3::Z, -Vec3::X, -Vec3::Y, -Vec3::Z] {
                let signed = Vec3::select(axis.cmpeq(Vec3::ZERO), Vec3::splat(-0.0), axis);
                let plain = accel.intersect(&Ray::new(o, axis)).map(|h| h.t);
                assert_eq!(accel.intersect(&Ray::new(o, signed)).map(|h| h.t), plain, "{o} along {signed}");
                match (plain, brute_force(&geometry, &Ray::new(o, axis))) {
                    (Some(a), Some(b)) => assert!((a - b).abs() <= 1e-5 * b.max(1.0), "{a} vs {b}"),
                    (a, b) => assert_eq!(a.is_some(), b.is_some(), "{a:?} vs {b:?}"),
                }
            }
        }
    }
}

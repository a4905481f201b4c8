//! Geometry: spheres, parallelograms ("quads") and triangle meshes, with
//! their ray intersection, surface area and the area (or solid-angle)
//! sampling that area lights need.
//!
//! Intersection routines return only the distance and the parametric
//! coordinates; the full surface record ([`crate::scene::Hit`]) is built once
//! for the closest hit.

use crate::math::{DVec3, Vec2, Vec3};
use crate::sampling;
use std::f32::consts::PI;

/// A sphere; its front side faces outward.
///
/// The centre and radius are kept in f64 as the scene file gave them (the
/// intersection test runs in f64) and rounded to f32 for everything else:
/// smallpt's ceiling, centred at y = -99918.4, would otherwise move by the
/// 0.0016 that f32 rounding at 1e5 costs, and with it the 0.27-high cap of
/// the light that pokes through it.
#[derive(Debug, Clone, Copy)]
pub struct Sphere {
    /// Centre, rounded to f32.
    pub center: Vec3,
    /// Radius (> 0), rounded to f32.
    pub radius: f32,
    /// Centre and radius exactly as given.
    exact: (DVec3, f64),
}

impl Sphere {
    /// Axis-aligned bounds.
    #[must_use]
    pub fn bounds(&self) -> Bounds {
        (self.center - Vec3::splat(self.radius), self.center + Vec3::splat(self.radius))
    }

    /// The sphere of `center` and `radius` (> 0).
    #[must_use]
    pub fn new(center: DVec3, radius: f64) -> Self {
        Sphere { center: center.as_vec3(), radius: radius as f32, exact: (center, radius) }
    }

    /// Centre and radius in f64, as given.
    #[must_use]
    pub fn exact(&self) -> (DVec3, f64) {
        self.exact
    }

    /// Nearest intersection distance in (`t_min`, `t_max`) of the ray
    /// `o + t d` (`d` unit length).
    ///
    /// Computed in f64 from the exact centre and radius, and written to
    /// stay precise for huge spheres seen from close by (smallpt's walls:
    /// radius 1e5 at 100 units): the discriminant is formed from the ray's
    /// distance to the centre, r^2 - l^2 = (r-l)(r+l), rather than from
    /// b^2 - c, and the near root comes from c / q (Haines et al., Ray
    /// Tracing Gems ch. 7), so nothing cancels.
    ///
    /// `on_surface`: the origin lies on this sphere (a ray leaving it). Such
    /// a ray cannot hit the sphere again unless it heads inward, and then
    /// only at the far end of the chord: no epsilon is needed.
    #[must_use]
    pub fn intersect(&self, o: Vec3, d: Vec3, t_min: f32, t_max: f32, on_surface: bool) -> Option<f32> {
        Self::intersect_exact(self.exact.0, self.exact.1, o, d, t_min, t_max, on_surface)
    }

    /// [`Self::intersect`] for a sphere given by its exact centre and radius.
    #[inline]
    #[must_use]
    pub fn intersect_exact(
        center: DVec3,
        r: f64,
        o: Vec3,
        d: Vec3,
        t_min: f32,
        t_max: f32,
        on_surface: bool,
    ) -> Option<f32> {
        // The f32 direction is unit length only to within 1e-7; taken as
        // exact, that error would move every hit by about 1e-7 of its
        // distance, the same way each time, and bounce after bounce inside
        // a sphere the path would drift off it. Solve along the exact unit
        // direction and give t back in units of the given one.
        let (o, d) = (o.as_dvec3(), d.as_dvec3());
        let len = d.length();
        let d = d / len;
        let f = o - center;
        let b = -f.dot(d);
        if on_surface && b <= 0.0 {
            return None;
        }
        let l = (f + b * d).length();
        let disc = (r - l) * (r + l);
        if disc < 0.0 {
            return None;
        }
        let (t_min, t_max) = (f64::from(t_min), f64::from(t_max));
        if on_surface {
            // The far root, solved from the actual origin: an origin a few
            // ulps off the surface does not push the next hit further off
            // (the chord length 2b would, and the error would compound
            // over many internal reflections).
            let t = (b + disc.sqrt()) / len;
            return (t > t_min && t < t_max).then_some(t as f32);
        }
        let fl = f.length();
        let c = (fl - r) * (fl + r);
        let q = b + disc.sqrt().copysign(b);
        if q == 0.0 {
            return None;
        }
        let (t0, t1) = {
            let (a, b) = (c / q / len, q / len);
            if a < b { (a, b) } else { (b, a) }
        };
        let pick = |t: f64| (t > t_min && t < t_max).then_some(t as f32);
        pick(t0).or_else(|| pick(t1))
    }

    /// Surface area.
    #[must_use]
    pub fn area(&self) -> f32 {
        4.0 * PI * self.radius * self.radius
    }
}

/// A parallelogram `origin + s u + t v`, s, t in [0, 1]; front normal
/// normalize(u x v).
#[derive(Debug, Clone, Copy)]
pub struct Quad {
    /// Corner.
    pub origin: Vec3,
    /// First edge.
    pub u: Vec3,
    /// Second edge.
    pub v: Vec3,
    /// Unit front normal.
    pub normal: Vec3,
    /// (u x v) / |u x v|^2: turns a point in the plane into (s, t).
    w: Vec3,
    /// Area.
    pub area: f32,
}

impl Quad {
    /// Axis-aligned bounds.
    #[must_use]
    pub fn bounds(&self) -> Bounds {
        bounds_of_points([self.origin, self.origin + self.u, self.origin + self.v, self.origin + self.u + self.v])
    }

    /// The parallelogram spanned by `u` and `v` at `origin`, or `None` when
    /// its area is zero (or not finite).
    #[must_use]
    pub fn new(origin: Vec3, u: Vec3, v: Vec3) -> Option<Self> {
        let n = u.cross(v);
        let area = n.length();
        if !(area > 0.0 && area.is_finite()) || area < 1e-12 * u.length() * v.length() {
            return None;
        }
        Some(Quad { origin, u, v, normal: n / area, w: n / n.length_squared(), area })
    }

    /// Intersection distance in (`t_min`, `t_max`) and the (s, t) coordinates.
    #[must_use]
    pub fn intersect(&self, o: Vec3, d: Vec3, t_min: f32, t_max: f32) -> Option<(f32, Vec2)> {
        let denom = self.normal.dot(d);
        if denom == 0.0 {
            return None;
        }
        let t = self.normal.dot(self.origin - o) / denom;
        if !(t > t_min && t < t_max) {
            return None;
        }
        let p = o + t * d - self.origin;
        let s = self.w.dot(p.cross(self.v));
        let r = self.w.dot(self.u.cross(p));
        ((0.0..=1.0).contains(&s) && (0.0..=1.0).contains(&r)).then_some((t, Vec2::new(s, r)))
    }

    /// The point at (s, t).
    #[must_use]
    pub fn point(&self, st: Vec2) -> Vec3 {
        self.origin + st.x * self.u + st.y * self.v
    }
}

/// A triangle in the form the intersection test wants: a vertex and two edges.
#[derive(Debug, Clone, Copy)]
pub struct Triangle {
    /// First vertex.
    pub v0: Vec3,
    /// v1 - v0.
    pub e1: Vec3,
    /// v2 - v0.
    pub e2: Vec3,
}

impl Triangle {
    /// Axis-aligned bounds.
    #[must_use]
    pub fn bounds(&self) -> Bounds {
        bounds_of_points([self.v0, self.v0 + self.e1, self.v0 + self.e2])
    }

    /// From three vertices.
    #[must_use]
    pub fn new(a: Vec3, b: Vec3, c: Vec3) -> Self {
        Triangle { v0: a, e1: b - a, e2: c - a }
    }

    /// Möller–Trumbore: distance in (`t_min`, `t_max`) and barycentrics
    /// (b1, b2) of vertices 1 and 2.
    #[inline]
    #[must_use]
    pub fn intersect(&self, o: Vec3, d: Vec3, t_min: f32, t_max: f32) -> Option<(f32, Vec2)> {
        let p = d.cross(self.e2);
        let det = self.e1.dot(p);
        if det == 0.0 {
            return None;
        }
        let inv = 1.0 / det;
        let s = o - self.v0;
        let b1 = s.dot(p) * inv;
        if !(0.0..=1.0).contains(&b1) {
            return None;
        }
        let q = s.cross(self.e1);
        let b2 = d.dot(q) * inv;
        if b2 < 0.0 || b1 + b2 > 1.0 {
            return None;
        }
        let t = self.e2.dot(q) * inv;
        (t > t_min && t < t_max).then_some((t, Vec2::new(b1, b2)))
    }

    /// Unnormalised geometric normal e1 x e2 (counter-clockwise front).
    #[must_use]
    pub fn cross(&self) -> Vec3 {
        self.e1.cross(self.e2)
    }
}

/// A triangle mesh after loading and transforming.
#[derive(Debug, Clone)]
pub struct Mesh {
    /// Vertex positions.
    pub positions: Vec<Vec3>,
    /// Unit vertex normals, one per position, or empty.
    pub normals: Vec<Vec3>,
    /// Vertex indices of each triangle (counter-clockwise front).
    pub triangles: Vec<[u32; 3]>,
    /// Texture coordinates, one per position, or empty.
    pub uvs: Vec<Vec2>,
    /// Cumulative triangle areas, for area sampling.
    area_cdf: Vec<f32>,
}

impl Mesh {
    /// A mesh from its parts; drops triangles of zero area. `None` if no
    /// triangle is left.
    #[must_use]
    pub fn new(positions: Vec<Vec3>, normals: Vec<Vec3>, triangles: Vec<[u32; 3]>) -> Option<Self> {
        let mut mesh = Mesh { positions, normals, triangles: Vec::new(), uvs: Vec::new(), area_cdf: Vec::new() };
        let mut total = 0.0f64;
        for tri in triangles {
            let area = 0.5 * mesh.triangle_of(tri).cross().length();
            if area > 0.0 && area.is_finite() {
                total += f64::from(area);
                mesh.triangles.push(tri);
                mesh.area_cdf.push(total as f32);
            }
        }
        (!mesh.triangles.is_empty()).then_some(mesh)
    }

    fn triangle_of(&self, [a, b, c]: [u32; 3]) -> Triangle {
        let p = |i: u32| self.positions[i as usize];
        Triangle::new(p(a), p(b), p(c))
    }

    /// Whether the mesh is closed and which way it faces: `Some(1.0)` when
    /// every edge is shared by exactly two triangles that run it in
    /// opposite directions (a watertight, consistently wound surface) and
    /// the counter-clockwise fronts face out (positive signed volume),
    /// `Some(-1.0)` when they face in, `None` when it is not closed.
    /// Vertices are matched by position, so a mesh whose faces repeat
    /// their corners (split for normals) counts as closed too.
    #[must_use]
    pub fn closed_orientation(&self) -> Option<f32> {
        use std::collections::HashMap;
        let key = |i: u32| self.positions[i as usize].to_array().map(f32::to_bits);
        let mut edges: HashMap<([u32; 3], [u32; 3]), i32> = HashMap::new();
        for t in &self.triangles {
            for k in 0..3 {
                let (a, b) = (key(t[k]), key(t[(k + 1) % 3]));
                let count = edges.entry((a, b)).or_insert(0);
                *count += 1;
                if *count > 1 {
                    return None;
                }
            }
        }
        if edges.keys().any(|(a, b)| !edges.contains_key(&(*b, *a))) {
            return None;
        }
        let volume: f64 = self
            .triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| self.positions[i as usize].as_dvec3());
                a.dot(b.cross(c))
            })
            .sum();
        Some(if volume >= 0.0 { 1.0 } else { -1.0 })
    }

    /// Triangle `i` in intersection form.
    #[must_use]
    pub fn triangle(&self, i: usize) -> Triangle {
        self.triangle_of(self.triangles[i])
    }

    /// Total surface area.
    #[must_use]
    pub fn area(&self) -> f32 {
        self.area_cdf.last().copied().unwrap_or(0.0)
    }

    /// Shading normal at barycentrics `b` of triangle `i`, if the mesh has
    /// vertex normals.
    #[must_use]
    pub fn shading_normal(&self, i: usize, b: Vec2) -> Option<Vec3> {
        if self.normals.is_empty() {
            return None;
        }
        let [a, bb, c] = self.triangles[i];
        let n = self.normals[a as usize] * (1.0 - b.x - b.y)
            + self.normals[bb as usize] * b.x
            + self.normals[c as usize] * b.y;
        n.try_normalize()
    }

    /// dp/du of triangle `i` in its texture coordinates (the vertices',
    /// or the default ones of [`Self::texture_uv`]); `None` where they
    /// are degenerate.
    #[must_use]
    pub fn dpdu(&self, i: usize) -> Option<Vec3> {
        let [a, b, c] = self.triangles[i];
        let uv = |k: u32, default: Vec2| if self.uvs.is_empty() { default } else { self.uvs[k as usize] };
        let (t0, t1, t2) = (uv(a, Vec2::ZERO), uv(b, Vec2::X), uv(c, Vec2::ONE));
        let p = |k: u32| self.positions[k as usize];
        let (d02, d12) = (t0 - t2, t1 - t2);
        let (p02, p12) = (p(a) - p(c), p(b) - p(c));
        let det = d02.x * d12.y - d02.y * d12.x;
        if det.abs() < 1e-12 {
            return None;
        }
        (d12.y * p02 - d02.y * p12).try_normalize().map(|t| t * det.signum())
    }

    /// The same surface facing the other way: every triangle's winding
    /// reversed and every vertex normal turned.
    pub fn flip(&mut self) {
        for t in &mut self.triangles {
            t.swap(1, 2);
        }
        for n in &mut self.normals {
            *n = -*n;
        }
    }

    /// Texture coordinates at barycentrics `b` of triangle `i`: the
    /// vertices' where the mesh has them, else pbrt's default of (0, 0),
    /// (1, 0) and (1, 1) at the three corners.
    #[must_use]
    pub fn texture_uv(&self, i: usize, b: Vec2) -> Vec2 {
        if self.uvs.is_empty() {
            return Vec2::new(b.x + b.y, b.y);
        }
        let [a, bb, c] = self.triangles[i];
        self.uvs[a as usize] * (1.0 - b.x - b.y) + self.uvs[bb as usize] * b.x + self.uvs[c as usize] * b.y
    }

    /// A point uniformly distributed over the surface: (triangle, barycentrics).
    #[must_use]
    pub fn sample_area(&self, u: Vec2) -> (usize, Vec2) {
        let total = self.area();
        let target = u.x * total;
        let i = self.area_cdf.partition_point(|&c| c <= target).min(self.triangles.len() - 1);
        let lo = if i == 0 { 0.0 } else { self.area_cdf[i - 1] };
        let width = self.area_cdf[i] - lo;
        // Reuse the fraction of u.x inside the chosen triangle's interval.
        let ux = if width > 0.0 { ((target - lo) / width).clamp(0.0, 1.0 - f32::EPSILON) } else { 0.5 };
        (i, sampling::uniform_triangle(Vec2::new(ux, u.y)))
    }
}

/// An axis-aligned box: its lower and upper corners.
pub type Bounds = (Vec3, Vec3);

/// The smallest box holding `points` (an empty box, lower corner above
/// the upper, for none).
fn bounds_of_points(points: impl IntoIterator<Item = Vec3>) -> Bounds {
    points
        .into_iter()
        .fold((Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)), |(lo, hi), p| (lo.min(p), hi.max(p)))
}

/// The smallest box holding both.
#[must_use]
pub fn union(a: Bounds, b: Bounds) -> Bounds {
    (a.0.min(b.0), a.1.max(b.1))
}

/// Any shape's geometry.
#[derive(Debug, Clone)]
pub enum Geometry {
    /// A sphere.
    Sphere(Sphere),
    /// A parallelogram.
    Quad(Quad),
    /// A triangle mesh.
    Mesh(Mesh),
}

/// A point on a surface with its unit front normal.
#[derive(Debug, Clone, Copy)]
pub struct SurfacePoint {
    /// Position.
    pub p: Vec3,
    /// Unit geometric normal (front side).
    pub n: Vec3,
    /// For a mesh, the triangle it lies on (0 otherwise).
    pub index: u32,
}

impl Geometry {
    /// Axis-aligned bounds.
    #[must_use]
    pub fn bounds(&self) -> Bounds {
        match self {
            Geometry::Sphere(s) => s.bounds(),
            Geometry::Quad(q) => q.bounds(),
            Geometry::Mesh(m) => bounds_of_points(m.positions.iter().copied()),
        }
    }

    /// A sphere holding the surface, tight for spheres and quads (their
    /// centre and half their longer diagonal), about the bounds' centre
    /// for meshes: (centre, radius).
    #[must_use]
    pub fn bounding_sphere(&self) -> (Vec3, f32) {
        match self {
            Geometry::Sphere(s) => (s.center, s.radius),
            Geometry::Quad(q) => (q.origin + 0.5 * (q.u + q.v), 0.5 * (q.u + q.v).length().max((q.u - q.v).length())),
            Geometry::Mesh(_) => {
                let (lo, hi) = self.bounds();
                (0.5 * (lo + hi), 0.5 * (hi - lo).length())
            }
        }
    }

    /// Whether the surface bounds a volume, and the sign of its front
    /// normals relative to the outward direction: 1 for a sphere, a
    /// closed mesh's [`Mesh::closed_orientation`], `None` for a quad or an
    /// open mesh.
    #[must_use]
    pub fn closed_orientation(&self) -> Option<f32> {
        match self {
            Geometry::Sphere(_) => Some(1.0),
            Geometry::Quad(_) => None,
            Geometry::Mesh(m) => m.closed_orientation(),
        }
    }

    /// Surface area.
    #[must_use]
    pub fn area(&self) -> f32 {
        match self {
            Geometry::Sphere(s) => s.area(),
            Geometry::Quad(q) => q.area,
            Geometry::Mesh(m) => m.area(),
        }
    }

    /// A point uniformly distributed over the surface (density 1 / area).
    #[must_use]
    pub fn sample_area(&self, u: Vec2) -> SurfacePoint {
        match self {
            Geometry::Sphere(s) => {
                let n = sampling::uniform_sphere(u);
                SurfacePoint { p: s.center + s.radius * n, n, index: 0 }
            }
            Geometry::Quad(q) => SurfacePoint { p: q.point(u), n: q.normal, index: 0 },
            Geometry::Mesh(m) => {
                let (i, b) = m.sample_area(u);
                let t = m.triangle(i);
                SurfacePoint { p: t.v0 + b.x * t.e1 + b.y * t.e2, n: t.cross().normalize(), index: i as u32 }
            }
        }
    }

    /// A point on the surface sampled for lighting the point `x`, with its
    /// density in solid angle at `x`. Spheres seen from outside are sampled
    /// uniformly inside the cone they subtend (much better than by area when
    /// most of the sphere is hidden, as with smallpt's light); the rest by area.
    #[must_use]
    pub fn sample_toward(&self, x: Vec3, u: Vec2) -> Option<(SurfacePoint, f32)> {
        if let Geometry::Sphere(s) = self
            && let Some(one_minus_cos) = sphere_cone(s, x)
        {
            let to_c = s.center - x;
            let dc = to_c.length();
            let axis = to_c / dc;
            let cos_max = 1.0 - one_minus_cos;
            let local = sampling::uniform_cone(u, cos_max);
            let w = crate::math::Frame::from_normal(axis).to_world(local);
            let cos_t = local.z;
            let sin2 = (1.0 - cos_t * cos_t).max(0.0);
            let ds = dc * cos_t - (s.radius * s.radius - dc * dc * sin2).max(0.0).sqrt();
            let p = x + w * ds;
            let n = ((p - s.center) / s.radius).normalize();
            return Some((SurfacePoint { p, n, index: 0 }, 1.0 / (2.0 * PI * one_minus_cos)));
        }
        let sp = self.sample_area(u);
        let pdf = area_to_solid_angle(1.0 / self.area(), x, sp.p, sp.n)?;
        Some((sp, pdf))
    }

    /// The density in solid angle at `x` with which [`Self::sample_toward`]
    /// picks the surface point `p` (normal `n`).
    #[must_use]
    pub fn pdf_toward(&self, x: Vec3, p: Vec3, n: Vec3) -> f32 {
        if let Geometry::Sphere(s) = self
            && let Some(one_minus_cos) = sphere_cone(s, x)
        {
            return 1.0 / (2.0 * PI * one_minus_cos);
        }
        area_to_solid_angle(1.0 / self.area(), x, p, n).unwrap_or(0.0)
    }
}

/// 1 - cos of the half-angle of the cone that sphere `s` subtends at `x`,
/// or `None` if `x` is inside (or on) it. Computed from sin^2 to keep
/// precision for small, distant spheres.
fn sphere_cone(s: &Sphere, x: Vec3) -> Option<f32> {
    let d2 = (s.center - x).length_squared();
    let r2 = s.radius * s.radius;
    if d2 <= r2 * 1.000_01 {
        return None;
    }
    let sin2 = r2 / d2;
    let cos = (1.0 - sin2).max(0.0).sqrt();
    Some(sin2 / (1.0 + cos))
}

/// Convert an area density at `p` (normal `n`) to solid angle at `x`.
fn area_to_solid_angle(pdf_area: f32, x: Vec3, p: Vec3, n: Vec3) -> Option<f32> {
    let d = p - x;
    let dist2 = d.length_squared();
    let cos = n.dot(d).abs() / dist2.sqrt();
    (cos > 0.0 && dist2 > 0.0).then(|| pdf_area * dist2 / cos)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The unit cube [0,1]^3 as 12 triangles, counter-clockwise seen from
    /// outside.
    fn cube() -> Mesh {
        let positions = (0..8).map(|i| Vec3::new((i & 1) as f32, (i >> 1 & 1) as f32, (i >> 2) as f32)).collect();
        // Each face's corners counter-clockwise from outside.
        let faces = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]];
        let triangles = faces.iter().flat_map(|f| [[f[0], f[1], f[2]], [f[0], f[2], f[3]]]).collect();
        Mesh::new(positions, Vec::new(), triangles).unwrap()
    }

    #[test]
    fn closed_meshes_are_told_from_open_ones_and_their_facing_found() {
        let c = cube();
        assert_eq!(c.closed_orientation(), Some(1.0));
        let flipped =
            Mesh::new(c.positions.clone(), Vec::new(), c.triangles.iter().map(|t| [t[0], t[2], t[1]]).collect());
        assert_eq!(flipped.unwrap().closed_orientation(), Some(-1.0));
        let open = Mesh::new(c.positions.clone(), Vec::new(), c.triangles[1..].to_vec()).unwrap();
        assert_eq!(open.closed_orientation(), None);
        // One face wound the wrong way: every edge is shared, but not oppositely.
        let mut bad = c.triangles.clone();
        bad[0] = [bad[0][0], bad[0][2], bad[0][1]];
        assert_eq!(Mesh::new(c.positions.clone(), Vec::new(), bad).unwrap().closed_orientation(), None);
        assert_eq!(Geometry::Sphere(Sphere::new(DVec3::ZERO, 1.0)).closed_orientation(), Some(1.0));
    }

    /// Reference ray-sphere distance in f64 with the textbook formula.
    fn sphere_t_f64(c: [f64; 3], r: f64, o: [f64; 3], d: [f64; 3]) -> f64 {
        let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        let d = [d[0] / n, d[1] / n, d[2] / n];
        let f = [o[0] - c[0], o[1] - c[1], o[2] - c[2]];
        let b = f[0] * d[0] + f[1] * d[1] + f[2] * d[2];
        let cc = f[0] * f[0] + f[1] * f[1] + f[2] * f[2] - r * r;
        let disc = b * b - cc;
        let s = disc.sqrt();
        let t0 = -b - s;
        if t0 > 0.0 { t0 } else { -b + s }
    }

    #[test]
    fn huge_spheres_stay_precise_in_f32() {
        // smallpt's left wall (radius 1e5) seen from inside the room.
        let c = [1e5 + 1.0, 40.8, 81.6];
        let s = Sphere::new(DVec3::from(c), 1e5);
        let o = [50.0, 52.0, 100.0];
        let mut rng = sampling::Rng::new(0, sampling::Pass::Test, 0, 0);
        for _ in 0..1000 {
            let dir = sampling::uniform_sphere(rng.vec2());
            if dir.x > -0.05 {
                continue; // heading away from the wall: hits it only ~2e5 away
            }
            let o32 = Vec3::new(o[0] as f32, o[1] as f32, o[2] as f32);
            let t = s.intersect(o32, dir, 0.0, f32::INFINITY, false).expect("inside the sphere: must hit");
            let reference = sphere_t_f64(c, 1e5, o, [f64::from(dir.x), f64::from(dir.y), f64::from(dir.z)]);
            // In f64 the only errors left are the f32 direction's length
            // (1 +- 1e-7) and the rounding of t to f32: about 1e-5 at t ~ 100,
            // where an f32 test would be off by ulp(1e5) / |cos| ~ 0.008 / |cos|.
            let tol = 1e-6 * (1.0 + reference) / f64::from(dir.x.abs());
            assert!((f64::from(t) - reference).abs() < tol, "t {t} vs {reference}");
        }
    }

    #[test]
    fn spheres_from_outside_inside_and_on_the_surface() {
        let s = Sphere::new(DVec3::ZERO, 1.0);
        assert_eq!(s.intersect(Vec3::new(0.0, 0.0, 3.0), -Vec3::Z, 0.0, f32::INFINITY, false), Some(2.0));
        assert_eq!(s.intersect(Vec3::ZERO, Vec3::X, 0.0, f32::INFINITY, false), Some(1.0));
        assert_eq!(s.intersect(Vec3::new(0.0, 0.0, 3.0), Vec3::Z, 0.0, f32::INFINITY, false), None);
        // Leaving the surface outward never hits; inward hits the far side.
        assert_eq!(s.intersect(Vec3::Z, Vec3::Z, 0.0, f32::INFINITY, true), None);
        assert_eq!(s.intersect(Vec3::Z, -Vec3::Z, 0.0, f32::INFINITY, true), Some(2.0));
    }

    #[test]
    fn quads_hit_inside_and_miss_outside() {
        let q = Quad::new(Vec3::ZERO, Vec3::X * 2.0, Vec3::Y).unwrap();
        assert_eq!(q.normal, Vec3::Z);
        let (t, st) = q.intersect(Vec3::new(1.0, 0.5, 1.0), -Vec3::Z, 0.0, 10.0).unwrap();
        assert!((t - 1.0).abs() < 1e-6 && (st - Vec2::new(0.5, 0.5)).length() < 1e-6);
        assert!(q.intersect(Vec3::new(2.5, 0.5, 1.0), -Vec3::Z, 0.0, 10.0).is_none());
        assert!(Quad::new(Vec3::ZERO, Vec3::X, Vec3::X * 3.0).is_none(), "zero area");
    }

    #[test]
    fn triangles_report_barycentrics() {
        let t = Triangle::new(Vec3::ZERO, Vec3::X, Vec3::Y);
        let (d, b) = t.intersect(Vec3::new(0.25, 0.5, 2.0), -Vec3::Z, 0.0, 10.0).unwrap();
        assert!((d - 2.0).abs() < 1e-6 && (b - Vec2::new(0.25, 0.5)).length() < 1e-6);
        assert!(t.intersect(Vec3::new(0.75, 0.5, 2.0), -Vec3::Z, 0.0, 10.0).is_none());
    }

    #[test]
    fn cone_sampling_density_matches_its_pdf() {
        // Every sampled point lies on the sphere, and pdf_toward agrees.
        let g = Geometry::Sphere(Sphere::new(DVec3::new(0.0, 5.0, 0.0), 1.0));
        let x = Vec3::ZERO;
        let mut rng = sampling::Rng::new(0, sampling::Pass::Test, 0, 0);
        for _ in 0..1000 {
            let (sp, pdf) = g.sample_toward(x, rng.vec2()).unwrap();
            assert!(((sp.p - Vec3::new(0.0, 5.0, 0.0)).length() - 1.0).abs() < 1e-4);
            assert!((g.pdf_toward(x, sp.p, sp.n) - pdf).abs() < 1e-3 * pdf);
            assert!(sp.n.dot(x - sp.p) > -1e-4, "sampled points face x");
        }
    }
}

//! Where the dipole's irradiance is sampled: points spread evenly over
//! every shape of a translucent material, each standing for an area (pass
//! one of Jensen and Buhler 2002, first half).

use crate::material::Shading;
use crate::math::{Vec2, Vec3};
use crate::sampling::{Pass, Rng, uniform_triangle};
use crate::scene::{Hit, Scene};
use crate::shape::{Geometry, SurfacePoint};
use std::f32::consts::PI;

/// At most this many sample points per translucent material: beyond it the
/// spacing grows (a scene unit mistaken for a millimetre would otherwise
/// ask for billions).
pub const MAX_POINTS: usize = 4_000_000;

/// Where to put the sample points of one material: spread evenly over
/// every shape made of it, about one per `spacing^2` of area. Returns each
/// point as a hit (for shadow rays) with the area it stands for.
///
/// "Evenly" matters: the sum over points is a quadrature of R_d, which
/// peaks within a mean free path, so clumps and gaps of random points would
/// show as blotches. Quads get a jittered grid, spheres a jittered grid in
/// (z, phi) (equal areas), meshes a count per triangle of area / spacing^2
/// rounded randomly (each point standing for spacing^2, so the expected
/// total is the mesh's area).
#[must_use]
pub fn spread_points(scene: &Scene, material: u32, spacing: f64, seed: u64) -> Vec<(Hit, f32)> {
    let shapes: Vec<usize> = (0..scene.shapes.len()).filter(|&i| scene.shapes[i].material == material).collect();
    let total_area: f64 = shapes.iter().map(|&i| f64::from(scene.geometry[i].area())).sum();
    let s = spacing.max((total_area / MAX_POINTS as f64).sqrt()) as f32;
    let mut out = Vec::new();
    for &i in &shapes {
        let mut rng = Rng::new(seed, Pass::Subsurface, i as u64, 0);
        let mut push = |sp: SurfacePoint, b: Option<Vec2>, area: f32| out.push((hit_at(scene, i, sp, b), area));
        match &scene.geometry[i] {
            Geometry::Quad(q) => {
                let (nu, nv) = (cells(q.u.length(), s), cells(q.v.length(), s));
                let area = q.area / (nu * nv) as f32;
                for a in 0..nu {
                    for b in 0..nv {
                        let st = Vec2::new((a as f32 + rng.f32()) / nu as f32, (b as f32 + rng.f32()) / nv as f32);
                        push(SurfacePoint { p: q.point(st), n: q.normal, index: 0 }, None, area);
                    }
                }
            }
            Geometry::Sphere(sph) => {
                let (nz, nphi) = (cells(2.0 * sph.radius, s), cells(2.0 * PI * sph.radius, s));
                let area = sph.area() / (nz * nphi) as f32;
                for a in 0..nz {
                    for b in 0..nphi {
                        let z = -1.0 + 2.0 * (a as f32 + rng.f32()) / nz as f32;
                        let phi = 2.0 * PI * (b as f32 + rng.f32()) / nphi as f32;
                        let r = (1.0 - z * z).max(0.0).sqrt();
                        let n = Vec3::new(r * phi.cos(), r * phi.sin(), z);
                        push(SurfacePoint { p: sph.center + sph.radius * n, n, index: 0 }, None, area);
                    }
                }
            }
            Geometry::Mesh(m) => {
                for t in 0..m.triangles.len() {
                    let tri = m.triangle(t);
                    let expected = 0.5 * tri.cross().length() / (s * s);
                    let n = (expected + rng.f32()).floor() as u32;
                    for _ in 0..n {
                        let b = uniform_triangle(rng.vec2());
                        let p = tri.v0 + b.x * tri.e1 + b.y * tri.e2;
                        push(SurfacePoint { p, n: tri.cross().normalize(), index: t as u32 }, Some(b), s * s);
                    }
                }
            }
        }
    }
    out
}

/// Cells of about `s` along a length (at least one).
fn cells(length: f32, s: f32) -> usize {
    ((length / s).ceil() as usize).max(1)
}

/// A surface point of shape `i` as a hit, with the normal interpolated at
/// barycentrics `b` on a mesh triangle.
fn hit_at(scene: &Scene, i: usize, sp: SurfacePoint, b: Option<Vec2>) -> Hit {
    let normal = match (&scene.geometry[i], b) {
        (Geometry::Mesh(m), Some(b)) => m.shading_normal(sp.index as usize, b).unwrap_or(sp.n),
        _ => sp.n,
    };
    let n = if normal.dot(sp.n) >= 0.0 { normal } else { sp.n };
    Hit {
        t: 0.0,
        p: sp.p,
        shading: Shading { n, ng: sp.n },
        front: true,
        shape: i as u32,
        prim: scene.accel().slot_of(i as u32, sp.index),
        // Translucent materials take no texture.
        uv: Vec2::ZERO,
    }
}

//! pbrt's disks and cylinders as triangle meshes, in their object space
//! (z is the axis). Fine enough that the facets do not show at image
//! sizes people render (256 segments around a full turn), with the
//! radius stretched so each mesh has exactly the quadric's area: what an
//! area light emits is its radiance times that area, so a tessellated
//! emitter keeps its power. The winding makes pbrt's outward side (+z
//! for a disk, away from the axis for a cylinder) the front.

use glam::DVec3;
use std::f64::consts::TAU;

/// Segments of a full turn.
const SEGMENTS: f64 = 256.0;

/// Points, triangle indices and (for a cylinder) vertex normals.
pub type Tessellation = (Vec<DVec3>, Vec<i64>, Option<Vec<DVec3>>);

/// The number of segments over `phimax` radians and each one's angle.
fn segments(phimax: f64) -> (usize, f64) {
    let n = (SEGMENTS * phimax / TAU).ceil().max(3.0);
    (n as usize, phimax / n)
}

/// A disk of `radius` at height `z` with a hole of `inner` radius, over
/// `phimax` radians from the +x axis.
#[must_use]
pub fn disk(radius: f64, inner: f64, z: f64, phimax: f64) -> Tessellation {
    let (n, step) = segments(phimax);
    // A sector of angle t keeps its area as a triangle when its radius
    // grows by sqrt(t / sin t).
    let k = (step / step.sin()).sqrt();
    let at = |r: f64, i: usize| {
        let phi = step * i as f64;
        DVec3::new(k * r * phi.cos(), k * r * phi.sin(), z)
    };
    let mut pts = Vec::with_capacity(2 * (n + 1));
    let mut idx = Vec::with_capacity(6 * n);
    if inner > 0.0 {
        for i in 0..=n {
            pts.push(at(radius, i));
            pts.push(at(inner, i));
        }
        for i in 0..n as i64 {
            let (o0, i0, o1, i1) = (2 * i, 2 * i + 1, 2 * i + 2, 2 * i + 3);
            idx.extend([i0, o0, o1, i0, o1, i1]);
        }
    } else {
        pts.push(DVec3::new(0.0, 0.0, z));
        pts.extend((0..=n).map(|i| at(radius, i)));
        for i in 1..=n as i64 {
            idx.extend([0, i, i + 1]);
        }
    }
    (pts, idx, None)
}

/// A cylinder of `radius` about the z axis from `zmin` to `zmax`, over
/// `phimax` radians, with normals pointing away from the axis.
#[must_use]
pub fn cylinder(radius: f64, zmin: f64, zmax: f64, phimax: f64) -> Tessellation {
    let (n, step) = segments(phimax);
    // A chord of angle t is 2 sin(t / 2) r long against the arc's t r.
    let k = (0.5 * step) / (0.5 * step).sin();
    let mut pts = Vec::with_capacity(2 * (n + 1));
    let mut normals = Vec::with_capacity(2 * (n + 1));
    for i in 0..=n {
        let phi = step * i as f64;
        let dir = DVec3::new(phi.cos(), phi.sin(), 0.0);
        for z in [zmin, zmax] {
            pts.push(k * radius * dir + DVec3::new(0.0, 0.0, z));
            normals.push(dir);
        }
    }
    let mut idx = Vec::with_capacity(6 * n);
    for i in 0..n as i64 {
        let (b0, t0, b1, t1) = (2 * i, 2 * i + 1, 2 * i + 2, 2 * i + 3);
        idx.extend([b0, b1, t1, b0, t1, t0]);
    }
    (pts, idx, Some(normals))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// Total area and area-weighted mean normal of the winding.
    fn area_and_normal((pts, idx, _): &Tessellation) -> (f64, DVec3) {
        let mut area = 0.0;
        let mut n = DVec3::ZERO;
        for t in idx.chunks_exact(3) {
            let [a, b, c] = [t[0], t[1], t[2]].map(|i| pts[i as usize]);
            let w = (b - a).cross(c - a);
            area += 0.5 * w.length();
            n += w;
        }
        (area, n)
    }

    #[test]
    fn disks_keep_their_area_and_face_up() {
        let (a, n) = area_and_normal(&disk(2.0, 0.0, 1.0, TAU));
        assert!((a - PI * 4.0).abs() < 1e-9 * a, "{a}");
        assert!(n.normalize().z > 0.999_999);
        let (a, n) = area_and_normal(&disk(2.0, 1.0, 0.0, PI));
        assert!((a - 0.5 * PI * 3.0).abs() < 1e-9 * a, "{a}");
        assert!(n.normalize().z > 0.999_999);
    }

    #[test]
    fn cylinders_keep_their_area_and_face_out() {
        let c = cylinder(0.5, -1.0, 2.0, TAU);
        let (a, _) = area_and_normal(&c);
        assert!((a - 3.0 * 0.5 * TAU).abs() < 1e-9 * a, "{a}");
        let (pts, idx, normals) = &c;
        let normals = normals.as_ref().unwrap();
        for t in idx.chunks_exact(3) {
            let [a, b, c] = [t[0], t[1], t[2]].map(|i| pts[i as usize]);
            let w = (b - a).cross(c - a);
            let centre = (a + b + c) / 3.0;
            assert!(w.dot(DVec3::new(centre.x, centre.y, 0.0)) > 0.0);
            assert!(w.dot(normals[t[0] as usize]) > 0.0);
        }
    }
}

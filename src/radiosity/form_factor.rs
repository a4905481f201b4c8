//! Form factors from a point to a face: Lambert's closed form for the
//! differential area at a receiver's centre toward a polygon (the face's
//! corners, clipped to the receiver's side), times the fraction of shadow
//! rays to stratified points of the face that arrive unblocked.

use super::patches::Face;
use crate::color::Rgb;
use crate::math::{Vec2, Vec3};
use crate::sampling::Rng;
use crate::scene::Scene;

/// The form factor from a differential area at `x` with unit normal `n`
/// to the polygon `corners` (in order around it, planar): Lambert's
/// (1 / 2 pi) |sum over edges of the angle they subtend times n . the
/// unit normal of the plane through x and the edge|, of the part of the
/// polygon in front of x's tangent plane.
#[must_use]
pub fn point_to_polygon(x: Vec3, n: Vec3, corners: &[Vec3]) -> f32 {
    // Clip against the tangent plane n . (p - x) >= 0 (Sutherland-Hodgman).
    let mut clipped: Vec<Vec3> = Vec::with_capacity(corners.len() + 2);
    let height = |p: Vec3| n.dot(p - x);
    for k in 0..corners.len() {
        let (a, b) = (corners[k], corners[(k + 1) % corners.len()]);
        let (ha, hb) = (height(a), height(b));
        if ha >= 0.0 {
            clipped.push(a);
        }
        if (ha >= 0.0) != (hb >= 0.0) {
            clipped.push(a + (b - a) * (ha / (ha - hb)));
        }
    }
    if clipped.len() < 3 {
        return 0.0;
    }
    // In f64, and each edge's angle by atan2: for small or distant
    // polygons the edges' terms nearly cancel, which f32 and acos would
    // lose.
    let n = n.as_dvec3();
    let mut sum = 0.0f64;
    for k in 0..clipped.len() {
        let a = (clipped[k] - x).as_dvec3().normalize_or_zero();
        let b = (clipped[(k + 1) % clipped.len()] - x).as_dvec3().normalize_or_zero();
        let c = a.cross(b);
        let len = c.length();
        if len <= 0.0 {
            continue;
        }
        sum += len.atan2(a.dot(b)) * n.dot(c / len);
    }
    (sum / (2.0 * std::f64::consts::PI)).abs() as f32
}

/// The plane of a (nearly) planar polygon: its corners' centroid and its
/// unit normal by Newell's method, turned to the side of `toward`.
fn polygon_plane(corners: &[Vec3], toward: Vec3) -> (Vec3, Vec3) {
    let centroid = corners.iter().copied().sum::<Vec3>() / corners.len() as f32;
    let mut normal = Vec3::ZERO;
    for k in 0..corners.len() {
        let (a, b) = (corners[k] - centroid, corners[(k + 1) % corners.len()] - centroid);
        normal += a.cross(b);
    }
    let normal = normal.normalize_or_zero();
    (centroid, if normal.dot(toward) < 0.0 { -normal } else { normal })
}

/// The form factor from `receiver`'s centre to `shooter` with visibility:
/// the closed form times the fraction of `samples` shadow rays (a jittered
/// grid over the shooter) that reach it, counting only points in front
/// of the receiver; and the rays cast. Zero when the receiver is behind
/// the shooter.
pub fn from_face(scene: &Scene, receiver: &Face, shooter: &Face, samples: u32, rng: &mut Rng) -> (f32, u64) {
    let x = receiver.center;
    let corners: &[Vec3] = if matches!(shooter.extent, super::patches::Extent::Triangle(_)) {
        &shooter.corners[..3]
    } else {
        &shooter.corners
    };
    // The closed form sees the polygon of the corners: which side of it
    // the receiver is on is its plane's business (a sphere zone's own
    // centre lies off its chord polygon).
    // Points in the shooter's own plane (the other side of the same
    // patch, coplanar neighbours) see nothing of it: a margin of 1e-4 of
    // its width keeps rounding from letting them see it edge-on.
    let (centroid, normal) = polygon_plane(corners, shooter.normal);
    if normal.dot(x - centroid) <= 1e-4 * shooter.area.sqrt() {
        return (0.0, 0);
    }
    let f = point_to_polygon(x, receiver.normal, corners);
    if f <= 0.0 {
        return (0.0, 0);
    }
    let side = (samples as f32).sqrt().ceil() as u32;
    let (mut open, mut tried, mut rays) = (0u32, 0u32, 0u64);
    for k in 0..side * side {
        let u = Vec2::new(((k % side) as f32 + rng.f32()) / side as f32, ((k / side) as f32 + rng.f32()) / side as f32);
        let y = shooter.point(u);
        let d = y - x;
        let dist = d.length();
        if dist <= 0.0 || receiver.normal.dot(d) <= 0.0 {
            continue;
        }
        tried += 1;
        rays += 1;
        let dir = d / dist;
        if scene.transmittance(receiver.ray(dir), dist, None, rng) != Rgb::ZERO {
            open += 1;
        }
    }
    if tried == 0 {
        return (0.0, rays);
    }
    (f * open as f32 / tried as f32, rays)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A differential area on the axis of a square of side 2h at height d,
    /// parallel: four corner rectangles of Howell's catalogue (B-3),
    /// F = (4 / pi) (H / sqrt(1 + H^2)) atan(H / sqrt(1 + H^2)), H = h / d.
    #[test]
    fn a_square_above_a_point() {
        for (h, d) in [(0.5f64, 1.0f64), (2.0, 0.3), (0.1, 5.0), (0.01, 2.0)] {
            let hh = h / d;
            let s = hh / (1.0 + hh * hh).sqrt();
            let exact = 4.0 / std::f64::consts::PI * s * s.atan();
            let (h, d) = (h as f32, d as f32);
            let corners = [Vec3::new(-h, -h, d), Vec3::new(h, -h, d), Vec3::new(h, h, d), Vec3::new(-h, h, d)];
            let f = f64::from(point_to_polygon(Vec3::ZERO, Vec3::Z, &corners));
            assert!((f - exact).abs() < 1e-5 * exact, "{f} vs {exact}");
        }
    }

    /// The mean over a receiver square (a midpoint grid of 128^2 points) of
    /// the point-to-polygon form factor toward `corners`.
    fn area_to_area(o: Vec3, u: Vec3, v: Vec3, n: Vec3, corners: &[Vec3]) -> f64 {
        let k = 128;
        let mut sum = 0.0f64;
        for j in 0..k {
            for i in 0..k {
                let x = o + u * ((i as f32 + 0.5) / k as f32) + v * ((j as f32 + 0.5) / k as f32);
                sum += f64::from(point_to_polygon(x, n, corners));
            }
        }
        sum / f64::from(k * k)
    }

    /// Two parallel unit squares one apart, facing each other, against
    /// the closed form for parallel rectangles (Howell C-11): 0.19982.
    #[test]
    fn parallel_unit_squares() {
        let (x, y) = (1.0f64, 1.0f64);
        let exact = 2.0 / (std::f64::consts::PI * x * y)
            * ((((1.0 + x * x) * (1.0 + y * y)) / (1.0 + x * x + y * y)).sqrt().ln()
                + x * (1.0 + y * y).sqrt() * (x / (1.0 + y * y).sqrt()).atan()
                + y * (1.0 + x * x).sqrt() * (y / (1.0 + x * x).sqrt()).atan()
                - x * x.atan()
                - y * y.atan());
        assert!((exact - 0.19982).abs() < 1e-5, "{exact}");
        let top =
            [Vec3::new(0.0, 0.0, 1.0), Vec3::new(1.0, 0.0, 1.0), Vec3::new(1.0, 1.0, 1.0), Vec3::new(0.0, 1.0, 1.0)];
        let f = area_to_area(Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::Z, &top);
        // The midpoint rule's error on this smooth integrand is O(1/k^2).
        assert!((f - exact).abs() < 1e-4, "{f} vs {exact}");
    }

    /// Two unit squares at right angles sharing an edge (Howell C-14):
    /// 0.20004.
    #[test]
    fn perpendicular_unit_squares_sharing_an_edge() {
        let (w, h) = (1.0f64, 1.0f64);
        let (w2, h2) = (w * w, h * h);
        let log = ((1.0 + w2) * (1.0 + h2) / (1.0 + w2 + h2)).ln()
            + w2 * (w2 * (1.0 + w2 + h2) / ((1.0 + w2) * (w2 + h2))).ln()
            + h2 * (h2 * (1.0 + h2 + w2) / ((1.0 + h2) * (h2 + w2))).ln();
        let exact = (w * (1.0 / w).atan() + h * (1.0 / h).atan() - (h2 + w2).sqrt() * (1.0 / (h2 + w2).sqrt()).atan()
            + 0.25 * log)
            / (std::f64::consts::PI * w);
        assert!((exact - 0.20004).abs() < 1e-5, "{exact}");
        // Receiver: the floor [0,1]^2 at z = 0; the wall x = 0 standing on it.
        let wall =
            [Vec3::new(0.0, 0.0, 0.0), Vec3::new(0.0, 1.0, 0.0), Vec3::new(0.0, 1.0, 1.0), Vec3::new(0.0, 0.0, 1.0)];
        let f = area_to_area(Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::Z, &wall);
        // The integrand grows like log(1 / x) at the shared edge: the
        // midpoint rule's error is then O(log k / k^2), about 1e-3 here.
        assert!((f - exact).abs() < 2e-3, "{f} vs {exact}");
    }

    /// A_1 F_12 = A_2 F_21 for a unit square and a 2 x 0.75 rectangle
    /// above it, offset and facing it (both by the midpoint rule, whose
    /// error here is under 1e-5).
    #[test]
    fn form_factors_are_reciprocal() {
        let square = [Vec3::ZERO, Vec3::X, Vec3::new(1.0, 1.0, 0.0), Vec3::Y];
        let (o, u, v) = (Vec3::new(0.2, 0.1, 1.3), Vec3::new(2.0, 0.0, 0.0), Vec3::new(0.0, 0.75, 0.0));
        let rect = [o, o + v, o + u + v, o + u];
        let f12 = area_to_area(Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::Z, &rect);
        let f21 = area_to_area(o, u, v, -Vec3::Z, &square);
        assert!(f12 > 0.05, "{f12}");
        assert!((f12 - 1.5 * f21).abs() < 1e-5, "A1 F12 = {f12}, A2 F21 = {}", 1.5 * f21);
    }

    #[test]
    fn what_lies_behind_the_tangent_plane_is_clipped() {
        let below = [
            Vec3::new(-1.0, -1.0, -1.0),
            Vec3::new(1.0, -1.0, -1.0),
            Vec3::new(1.0, 1.0, -1.0),
            Vec3::new(-1.0, 1.0, -1.0),
        ];
        assert_eq!(point_to_polygon(Vec3::ZERO, Vec3::Z, &below), 0.0);
        // A square straddling the plane counts its upper half only.
        let straddle = [
            Vec3::new(1.0, -1.0, -1.0),
            Vec3::new(1.0, 1.0, -1.0),
            Vec3::new(1.0, 1.0, 1.0),
            Vec3::new(1.0, -1.0, 1.0),
        ];
        let upper =
            [Vec3::new(1.0, -1.0, 0.0), Vec3::new(1.0, 1.0, 0.0), Vec3::new(1.0, 1.0, 1.0), Vec3::new(1.0, -1.0, 1.0)];
        let (a, b) = (point_to_polygon(Vec3::ZERO, Vec3::Z, &straddle), point_to_polygon(Vec3::ZERO, Vec3::Z, &upper));
        assert!(a > 0.0 && (a - b).abs() < 1e-6, "{a} vs {b}");
    }
}

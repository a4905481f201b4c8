//! Environment maps: the radiance arriving from infinitely far away in
//! each direction, from an image. Two layouts: pbrt-v4's equal-area
//! octahedral square (Clarberg 2008), in which every pixel covers the same
//! solid angle, and the latitude-longitude rectangle (u = phi / 2 pi from
//! +x toward +y, v = theta / pi from +z down), both in the map's own frame
//! (z up), which a rotation places in the world. Each pixel's radiance
//! is constant over it (nearest lookup), so sampling pixels in proportion
//! to luminance times solid angle, then a point uniformly inside the
//! pixel's square of image coordinates, picks each pixel in proportion to
//! its share of the light (exactly proportional to luminance per solid
//! angle in the equal-area layout; in the lat-long one the density varies
//! as 1 / sin theta within a pixel, and the pdf says so).

use crate::color::{Rgb, luminance};
use crate::math::{Mat3, Vec2, Vec3};
use crate::raster::Image;
use crate::sampling::Discrete;
use std::f32::consts::{FRAC_PI_4, PI};

/// How the image covers the sphere of directions.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Layout {
    /// pbrt-v4's equal-area octahedral square.
    EqualArea,
    /// Latitude-longitude: u = phi / 2 pi, v = theta / pi.
    LatLong,
}

/// An environment map with its sampling tables.
#[derive(Clone)]
pub struct EnvironmentMap {
    image: Image,
    layout: Layout,
    /// Map frame to world (a rotation).
    to_world: Mat3,
    /// Rows by their total weight.
    rows: Discrete,
    /// Each row's pixels by weight.
    columns: Vec<Discrete>,
    /// The integral of radiance over the sphere of directions.
    integral: Rgb,
}

/// A summary, not every pixel (scenes are fingerprinted by their lights'
/// descriptions).
impl std::fmt::Debug for EnvironmentMap {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("EnvironmentMap")
            .field("size", &(self.image.width, self.image.height))
            .field("layout", &self.layout)
            .field("to_world", &self.to_world)
            .field("integral", &self.integral)
            .finish_non_exhaustive()
    }
}

/// The unit direction of point `p` of the equal-area square [0, 1]^2.
#[must_use]
pub fn equal_area_to_sphere(p: Vec2) -> Vec3 {
    let (u, v) = (2.0 * p.x - 1.0, 2.0 * p.y - 1.0);
    let (up, vp) = (u.abs(), v.abs());
    // The signed distance from the diagonal |u| + |v| = 1: positive
    // inside it (the upper hemisphere).
    let signed = 1.0 - (up + vp);
    let r = 1.0 - signed.abs();
    let phi = if r == 0.0 { 1.0 } else { (vp - up) / r + 1.0 } * FRAC_PI_4;
    let z = (1.0 - r * r).copysign(signed);
    let (cos_phi, sin_phi) = (phi.cos().copysign(u), phi.sin().copysign(v));
    let s = r * (2.0 - r * r).max(0.0).sqrt();
    Vec3::new(cos_phi * s, sin_phi * s, z)
}

/// The point of the equal-area square for unit direction `d` (the
/// inverse of [`equal_area_to_sphere`]).
#[must_use]
pub fn sphere_to_equal_area(d: Vec3) -> Vec2 {
    let (x, y, z) = (d.x.abs(), d.y.abs(), d.z.abs());
    let r = (1.0 - z).max(0.0).sqrt();
    let (a, b) = (x.max(y), x.min(y));
    let b = if a == 0.0 { 0.0 } else { b / a };
    let mut phi = b.atan() / FRAC_PI_4 * 0.5;
    if x < y {
        phi = 1.0 - phi;
    }
    let mut v = phi * r;
    let mut u = r - v;
    if d.z < 0.0 {
        std::mem::swap(&mut u, &mut v);
        u = 1.0 - u;
        v = 1.0 - v;
    }
    let (u, v) = (u.copysign(d.x), v.copysign(d.y));
    Vec2::new(0.5 * (u + 1.0), 0.5 * (v + 1.0))
}

impl EnvironmentMap {
    /// A map of `image` (linear radiance) laid out as `layout`, its frame
    /// turned into the world by the rotation `to_world`.
    ///
    /// # Errors
    /// An equal-area map that is not square.
    pub fn new(image: Image, layout: Layout, to_world: Mat3) -> Result<Self, String> {
        if layout == Layout::EqualArea && image.width != image.height {
            return Err(format!(
                "an equal-area environment map must be square, not {} x {}",
                image.width, image.height
            ));
        }
        let (w, h) = (image.width as usize, image.height as usize);
        let mut integral = Rgb::ZERO;
        let mut row_weights = Vec::with_capacity(h);
        let mut columns = Vec::with_capacity(h);
        for y in 0..h {
            let omega = pixel_solid_angle(layout, w, h, y);
            let row = &image.pixels[y * w..(y + 1) * w];
            for p in row {
                integral += *p * omega;
            }
            let weights: Vec<f64> = row.iter().map(|p| f64::from(luminance(*p).max(0.0)) * f64::from(omega)).collect();
            row_weights.push(weights.iter().sum::<f64>());
            columns.push(Discrete::new(weights));
        }
        Ok(EnvironmentMap { image, layout, to_world, rows: Discrete::new(row_weights), columns, integral })
    }

    /// The integral of the radiance over all directions.
    #[must_use]
    pub fn integral(&self) -> Rgb {
        self.integral
    }

    /// Image coordinates in [0, 1]^2 (x right, y down) of world
    /// direction `dir`.
    fn uv(&self, dir: Vec3) -> Vec2 {
        let d = self.to_world.transpose() * dir;
        match self.layout {
            Layout::EqualArea => sphere_to_equal_area(d),
            Layout::LatLong => {
                let phi = d.y.atan2(d.x).rem_euclid(2.0 * PI);
                Vec2::new(phi / (2.0 * PI), d.z.clamp(-1.0, 1.0).acos() / PI)
            }
        }
    }

    /// The world direction of image coordinates `uv`.
    fn direction(&self, uv: Vec2) -> Vec3 {
        let local = match self.layout {
            Layout::EqualArea => equal_area_to_sphere(uv),
            Layout::LatLong => {
                let (phi, theta) = (uv.x * 2.0 * PI, uv.y * PI);
                Vec3::new(theta.sin() * phi.cos(), theta.sin() * phi.sin(), theta.cos())
            }
        };
        (self.to_world * local).normalize()
    }

    /// The pixel holding image coordinates `uv`.
    fn pixel(&self, uv: Vec2) -> (usize, usize) {
        let (w, h) = (self.image.width as usize, self.image.height as usize);
        let x = ((uv.x * w as f32) as usize).min(w - 1);
        let y = ((uv.y * h as f32) as usize).min(h - 1);
        (x, y)
    }

    /// Radiance arriving from world direction `dir` (toward the map).
    #[must_use]
    pub fn radiance(&self, dir: Vec3) -> Rgb {
        let (x, y) = self.pixel(self.uv(dir));
        self.image.pixels[y * self.image.width as usize + x]
    }

    /// Solid-angle density with which [`Self::sample`] picks `dir`.
    #[must_use]
    pub fn pdf(&self, dir: Vec3) -> f32 {
        let uv = self.uv(dir);
        let (x, y) = self.pixel(uv);
        self.pdf_at(x, y, uv)
    }

    /// The density at image coordinates `uv` in pixel (x, y).
    fn pdf_at(&self, x: usize, y: usize, uv: Vec2) -> f32 {
        let (w, h) = (self.image.width as usize, self.image.height as usize);
        let p = self.rows.prob(y) * self.columns[y].prob(x);
        let jacobian = match self.layout {
            // Each pixel spans 1 / (w h) of the square, 4 pi / (w h) of
            // the sphere.
            Layout::EqualArea => 4.0 * PI,
            // d omega = 2 pi^2 sin theta du dv.
            Layout::LatLong => 2.0 * PI * PI * (uv.y * PI).sin(),
        };
        if jacobian <= 0.0 { 0.0 } else { p * (w * h) as f32 / jacobian }
    }

    /// A direction toward the map drawn in proportion to luminance, with
    /// its solid-angle density.
    #[must_use]
    pub fn sample(&self, u: Vec2) -> Option<(Vec3, f32)> {
        let (y, _, uy) = self.rows.sample_remapped(u.y)?;
        let (x, _, ux) = self.columns[y].sample_remapped(u.x)?;
        let (w, h) = (self.image.width as f32, self.image.height as f32);
        let uv = Vec2::new((x as f32 + ux) / w, (y as f32 + uy) / h);
        let dir = self.direction(uv);
        // The density of the pixel drawn (looking `dir` up again could
        // land in its neighbour by rounding on a pixel's edge).
        let pdf = self.pdf_at(x, y, uv);
        (pdf > 0.0 && pdf.is_finite()).then_some((dir, pdf))
    }
}

/// The illuminance (luminance of the irradiance) that the upper half of
/// a map of `image` laid out as `layout` gives a surface facing the map's
/// +z, summed over pixel centres.
#[must_use]
pub fn upper_illuminance(image: &Image, layout: Layout) -> f32 {
    let (w, h) = (image.width as usize, image.height as usize);
    let mut e = 0.0f64;
    for y in 0..h {
        let omega = pixel_solid_angle(layout, w, h, y);
        for x in 0..w {
            let centre = Vec2::new((x as f32 + 0.5) / w as f32, (y as f32 + 0.5) / h as f32);
            let cos = match layout {
                Layout::EqualArea => equal_area_to_sphere(centre).z,
                Layout::LatLong => (centre.y * PI).cos(),
            };
            if cos > 0.0 {
                e += f64::from(luminance(image.pixels[y * w + x]) * cos * omega);
            }
        }
    }
    e as f32
}

/// The solid angle of a pixel of row `y` of a `w` x `h` map.
fn pixel_solid_angle(layout: Layout, w: usize, h: usize, y: usize) -> f32 {
    match layout {
        Layout::EqualArea => 4.0 * PI / (w * h) as f32,
        Layout::LatLong => {
            let (t0, t1) = (PI * y as f32 / h as f32, PI * (y + 1) as f32 / h as f32);
            2.0 * PI / w as f32 * (t0.cos() - t1.cos())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::{Pass, Rng};

    fn map(w: u32, h: u32, f: impl Fn(u32, u32) -> Rgb) -> Image {
        let mut image = Image::new(w, h).unwrap();
        for y in 0..h {
            for x in 0..w {
                image.pixels[(y * w + x) as usize] = f(x, y);
            }
        }
        image
    }

    #[test]
    fn the_equal_area_square_and_the_sphere_map_both_ways() {
        let mut rng = Rng::new(1, Pass::Test, 0, 0);
        for _ in 0..10_000 {
            let p = rng.vec2();
            let d = equal_area_to_sphere(p);
            assert!((d.length() - 1.0).abs() < 1e-5, "{d}");
            let q = sphere_to_equal_area(d);
            assert!((p - q).length() < 1e-4, "{p} -> {d} -> {q}");
        }
        // The centre is +z, the corners -z, the edges' midpoints the
        // equator (+x at the right edge, +y at the bottom).
        assert!((equal_area_to_sphere(Vec2::splat(0.5)) - Vec3::Z).length() < 1e-6);
        assert!((equal_area_to_sphere(Vec2::ZERO) + Vec3::Z).length() < 1e-6);
        assert!((equal_area_to_sphere(Vec2::new(1.0, 0.5)) - Vec3::X).length() < 1e-6);
        assert!((equal_area_to_sphere(Vec2::new(0.5, 1.0)) - Vec3::Y).length() < 1e-6);
    }

    #[test]
    fn equal_areas_are_equal_solid_angles() {
        // The fraction of uniformly drawn square points whose direction
        // falls in a cap of half-angle t is the cap's share of the
        // sphere, (1 - cos t) / 2 (binomial, 5 standard deviations).
        let mut rng = Rng::new(2, Pass::Test, 0, 0);
        let n = 100_000;
        for cos_t in [0.9f32, 0.3, -0.5] {
            let inside =
                (0..n).filter(|_| equal_area_to_sphere(rng.vec2()).dot(Vec3::new(0.6, 0.0, 0.8)) > cos_t).count();
            let p = f64::from((1.0 - cos_t) / 2.0);
            let sd = (n as f64 * p * (1.0 - p)).sqrt();
            assert!((inside as f64 - n as f64 * p).abs() < 5.0 * sd, "cos {cos_t}: {inside} of {n}");
        }
    }

    /// For both layouts: the density integrates to 1, samples land where
    /// their density says (a sample's radiance over its density averages
    /// to the map's integral), and a constant map's integral is 4 pi L.
    #[test]
    fn sampling_densities_are_consistent_and_integrate_to_one() {
        let bright =
            |x: u32, y: u32| if (x / 3 + y / 2).is_multiple_of(3) { Rgb::new(5.0, 4.0, 3.0) } else { Rgb::splat(0.2) };
        let turn = Mat3::from_axis_angle(Vec3::new(1.0, 2.0, 0.5).normalize(), 0.7);
        for (layout, w, h) in [(Layout::EqualArea, 16, 16), (Layout::LatLong, 24, 12)] {
            let env = EnvironmentMap::new(map(w, h, bright), layout, turn).unwrap();
            let constant = EnvironmentMap::new(map(w, h, |_, _| Rgb::splat(2.0)), layout, turn).unwrap();
            assert!((constant.integral() - Rgb::splat(8.0 * PI)).abs().max_element() < 1e-3, "{layout:?}");
            let mut rng = Rng::new(3, Pass::Test, 0, 0);
            let n = 200_000;
            // The density over uniform directions integrates to 1.
            let total: f64 = (0..n)
                .map(|_| f64::from(env.pdf(crate::sampling::uniform_sphere(rng.vec2()))) * 4.0 * f64::from(PI))
                .sum::<f64>()
                / f64::from(n);
            assert!((total - 1.0).abs() < 0.02, "{layout:?}: {total}");
            // Importance-sampled estimate of the integral: L / pdf.
            let (mut sum, mut sum2) = (0.0f64, 0.0f64);
            let mut off = 0;
            for _ in 0..n {
                // A draw exactly on a pole of the lat-long map fails.
                let Some((dir, pdf)) = env.sample(rng.vec2()) else { continue };
                // Looked up again, a direction on a pixel's edge may land
                // in the neighbour: rare.
                off += usize::from((env.pdf(dir) - pdf).abs() > 1e-3 * pdf);
                let x = f64::from(luminance(env.radiance(dir)) / pdf);
                sum += x;
                sum2 += x * x;
            }
            assert!(off < n as usize / 1000, "{layout:?}: {off} densities disagree");
            let mean = sum / f64::from(n);
            // Zero, but for rounding, when sampling follows luminance exactly.
            let se = ((sum2 / f64::from(n) - mean * mean).max(0.0) / f64::from(n)).sqrt();
            let want = f64::from(luminance(env.integral()));
            assert!((mean - want).abs() < 5.0 * se + 1e-4 * want, "{layout:?}: {mean} +- {se} vs {want}");
        }
        assert!(EnvironmentMap::new(map(4, 2, |_, _| Rgb::ONE), Layout::EqualArea, Mat3::IDENTITY).is_err());
    }

    #[test]
    fn a_uniform_sky_gives_pi_l_of_illuminance() {
        // E = integral over the upper hemisphere of L cos = pi L.
        for (layout, w, h) in [(Layout::EqualArea, 64, 64), (Layout::LatLong, 128, 64)] {
            let e = upper_illuminance(&map(w, h, |_, _| Rgb::splat(2.0)), layout);
            assert!((e - 2.0 * PI).abs() < 0.01 * 2.0 * PI, "{layout:?}: {e}");
        }
    }
}

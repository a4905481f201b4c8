//! The camera: a pinhole or a thin lens with a vertical field of view, or
//! an orthographic projection of a given width, looking from `position`
//! at `look_at` with `up` roughly up. Rays may start a `near` distance
//! along their unit direction (smallpt starts its camera rays 140 units
//! out, past a wall the eye stands behind).

use crate::math::{Ray, Vec2, Vec3};
use crate::sampling::concentric_disk;

/// A perspective camera (pinhole when `aperture` is 0).
#[derive(Debug, Clone)]
pub struct Camera {
    position: Vec3,
    forward: Vec3,
    right: Vec3,
    up: Vec3,
    /// tan(fov / 2).
    tan_half: f32,
    aspect: f32,
    aperture: f32,
    focus_distance: f32,
    width: f32,
    height: f32,
    /// Distance along each ray's unit direction where it starts.
    near: f32,
    /// For an orthographic camera, the width of the view in scene units
    /// (parallel rays along `forward`); `None`: perspective.
    ortho_width: Option<f32>,
}

impl Camera {
    /// A camera for an image of `width` x `height` pixels. The caller has
    /// checked that `look_at` differs from `position` and `up` is not parallel
    /// to the view direction.
    #[must_use]
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        position: Vec3,
        look_at: Vec3,
        up: Vec3,
        fov_degrees: f32,
        aperture: f32,
        focus_distance: f32,
        width: u32,
        height: u32,
    ) -> Self {
        let forward = (look_at - position).normalize();
        let right = forward.cross(up).normalize();
        let up = right.cross(forward);
        Camera {
            position,
            forward,
            right,
            up,
            tan_half: (fov_degrees.to_radians() * 0.5).tan(),
            aspect: width as f32 / height as f32,
            aperture,
            focus_distance,
            width: width as f32,
            height: height as f32,
            near: 0.0,
            ortho_width: None,
        }
    }

    /// The same camera with its image mirrored left to right (its right
    /// turned to the left: a left-handed camera frame).
    #[must_use]
    pub fn mirrored(self) -> Self {
        Camera { right: -self.right, ..self }
    }

    /// The same camera made orthographic: parallel rays along the view
    /// direction from a film `width` scene units wide (its height follows
    /// the image's aspect), centred on the position.
    #[must_use]
    pub fn orthographic(self, width: f32) -> Self {
        Camera { ortho_width: Some(width), aperture: 0.0, ..self }
    }

    /// The same camera with its rays starting `near` (>= 0) along their
    /// unit direction.
    #[must_use]
    pub fn with_near(self, near: f32) -> Self {
        Camera { near, ..self }
    }

    /// The size of a pixel's footprint at `distance` along a ray: the
    /// angle a pixel subtends at the image centre times the distance, or
    /// an orthographic camera's fixed pixel width.
    #[must_use]
    pub fn pixel_footprint(&self, distance: f32) -> f32 {
        match self.ortho_width {
            Some(w) => w / self.width,
            None => 2.0 * self.tan_half / self.height * distance,
        }
    }

    /// The eye point.
    #[must_use]
    pub fn position(&self) -> Vec3 {
        self.position
    }

    /// The distance along each ray before which it sees nothing.
    #[must_use]
    pub fn near(&self) -> f32 {
        self.near
    }

    /// The ray through continuous film position `film` (pixels, origin at the
    /// top-left corner), with lens sample `lens` in [0,1)^2.
    #[must_use]
    pub fn ray(&self, film: Vec2, lens: Vec2) -> Ray {
        if let Some(w) = self.ortho_width {
            let x = (film.x / self.width - 0.5) * w;
            let y = (0.5 - film.y / self.height) * w / self.aspect;
            let origin = self.position + x * self.right + y * self.up;
            return Ray::new(origin + self.near * self.forward, self.forward);
        }
        let x = (2.0 * film.x / self.width - 1.0) * self.aspect * self.tan_half;
        let y = (1.0 - 2.0 * film.y / self.height) * self.tan_half;
        let d = self.forward + x * self.right + y * self.up;
        let (origin, dir) = if self.aperture <= 0.0 {
            (self.position, d.normalize())
        } else {
            // Thin lens: every ray through the pixel meets on the focus plane.
            let focus = self.position + d * self.focus_distance;
            let l = concentric_disk(lens) * self.aperture;
            let origin = self.position + l.x * self.right + l.y * self.up;
            (origin, (focus - origin).normalize())
        };
        Ray::new(origin + self.near * dir, dir)
    }

    /// Whether it is orthographic (its rays share one direction: no light
    /// path can be connected to it).
    #[must_use]
    pub fn is_orthographic(&self) -> bool {
        self.ortho_width.is_some()
    }

    /// The connection of scene point `p` to the camera, the lens point
    /// drawn from `u` (the eye for a pinhole): where on the film the ray
    /// from `p` through that point lands, the lens point, and the factor
    /// that turns the light leaving `p` toward it into a pixel's
    /// measurement. The camera's importance, normalised so that a camera
    /// sample's pixel value is the radiance averaged over the pixel, is
    /// W_e = n_pixels / (A cos^4 theta) per unit lens area, A the film's
    /// area at unit distance (4 tan^2(fov / 2) aspect) and theta the
    /// angle to the view axis; the connection's geometry adds cos theta /
    /// d^2, and dividing by the lens point's density (1 / lens area)
    /// cancels the lens's area: factor = n_pixels / (A cos^3 theta d^2),
    /// the same for pinhole and thin lens. `None` for an orthographic
    /// camera, behind it, before its near distance, or more than `margin`
    /// pixels off the film (a pixel filter wider than a pixel gives the
    /// border pixels light from beyond the edge, as camera samples there
    /// look beyond it).
    #[must_use]
    pub fn connect(&self, p: Vec3, u: Vec2, margin: f32) -> Option<Connection> {
        if self.ortho_width.is_some() {
            return None;
        }
        let lens = if self.aperture > 0.0 {
            let l = concentric_disk(u) * self.aperture;
            self.position + l.x * self.right + l.y * self.up
        } else {
            self.position
        };
        let v = p - lens;
        let dist = v.length();
        if dist <= self.near {
            return None;
        }
        let (film, cos) = self.film_position(lens, v / dist, margin)?;
        let area = 4.0 * self.tan_half * self.tan_half * self.aspect;
        let factor = self.width * self.height / (area * cos * cos * cos * dist * dist);
        Some(Connection { film, lens, factor })
    }

    /// Where on the film (pixels) the ray leaving lens point `lens` along
    /// unit direction `dir` comes from, and the cosine of its angle to the
    /// view axis; `None` behind the camera or more than `margin` pixels
    /// off the film.
    fn film_position(&self, lens: Vec3, dir: Vec3, margin: f32) -> Option<(Vec2, f32)> {
        let cos = dir.dot(self.forward);
        if cos <= 0.0 {
            return None;
        }
        // The ray crosses the focus plane (a pinhole: the unit plane) where
        // the film position is read.
        let plane = if self.aperture > 0.0 { self.focus_distance } else { 1.0 };
        let on_plane = lens + dir * (plane / cos) - self.position;
        let x = on_plane.dot(self.right) / (plane * self.aspect * self.tan_half);
        let y = on_plane.dot(self.up) / (plane * self.tan_half);
        let film = Vec2::new((x + 1.0) * 0.5 * self.width, (1.0 - y) * 0.5 * self.height);
        let inside = |v: f32, size: f32| v >= -margin && v < size + margin;
        (inside(film.x, self.width) && inside(film.y, self.height)).then_some((film, cos))
    }

    /// The solid-angle density with which camera samples leave lens point
    /// `lens` along unit direction `dir`, taking the film position as
    /// uniform over the film: 1 / (A cos^3 theta), A the film's area at
    /// unit distance, for pinhole and thin lens alike. It is that up to
    /// `margin` pixels beyond the film (where a pixel filter wider than a
    /// pixel makes camera samples reach, so light tracing's strategies
    /// count there too), 0 further off, and 0 for an orthographic camera
    /// (its one direction is a delta).
    #[must_use]
    pub fn pdf_dir(&self, lens: Vec3, dir: Vec3, margin: f32) -> f32 {
        if self.ortho_width.is_some() {
            return 0.0;
        }
        match self.film_position(lens, dir, margin) {
            Some((_, cos)) => 1.0 / (4.0 * self.tan_half * self.tan_half * self.aspect * cos * cos * cos),
            None => 0.0,
        }
    }

    /// Where the point `p` lands on the film (pixels), if in front of the
    /// camera and inside the image. Used to splat photons as dots.
    #[must_use]
    pub fn project(&self, p: Vec3) -> Option<Vec2> {
        let v = p - self.position;
        let z = v.dot(self.forward);
        if z <= 0.0 {
            return None;
        }
        let film = match self.ortho_width {
            Some(w) => Vec2::new(
                (v.dot(self.right) / w + 0.5) * self.width,
                (0.5 - v.dot(self.up) * self.aspect / w) * self.height,
            ),
            None => {
                let x = v.dot(self.right) / (z * self.aspect * self.tan_half);
                let y = v.dot(self.up) / (z * self.tan_half);
                Vec2::new((x + 1.0) * 0.5 * self.width, (1.0 - y) * 0.5 * self.height)
            }
        };
        (film.x >= 0.0 && film.y >= 0.0 && film.x < self.width && film.y < self.height).then_some(film)
    }
}

/// A scene point connected to the camera (see [`Camera::connect`]).
#[derive(Debug, Clone, Copy)]
pub struct Connection {
    /// Where on the film (pixels) the light lands.
    pub film: Vec2,
    /// The lens point (the eye for a pinhole).
    pub lens: Vec3,
    /// Light leaving the point toward `lens`, times this, is its share of
    /// the measurement of the pixel at `film` (per light path traced).
    pub factor: f32,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn centre_ray_looks_at_target_and_projection_inverts_it() {
        let cam = Camera::new(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, Vec3::Y, 40.0, 0.0, 5.0, 200, 100);
        let r = cam.ray(Vec2::new(100.0, 50.0), Vec2::ZERO);
        assert!((r.dir - -Vec3::Z).length() < 1e-6);
        // The top edge of the image is fov/2 above the axis.
        let top = cam.ray(Vec2::new(100.0, 0.0), Vec2::ZERO);
        assert!((top.dir.angle_between(-Vec3::Z).to_degrees() - 20.0).abs() < 1e-3);
        let p = r.at(3.0) + Vec3::new(0.3, 0.2, 0.0);
        let film = cam.project(p).unwrap();
        let back = cam.ray(film, Vec2::ZERO);
        assert!(back.dir.cross((p - back.origin).normalize()).length() < 1e-5);
    }

    /// A mirrored camera sees at film x what the plain one sees at
    /// width - x, and projects back consistently (the light tracer's
    /// splats land where its rays leave).
    #[test]
    fn a_mirrored_camera_swaps_left_and_right() {
        let plain = Camera::new(Vec3::new(0.3, 0.1, 5.0), Vec3::ZERO, Vec3::Y, 40.0, 0.0, 5.0, 200, 100);
        let mirrored = plain.clone().mirrored();
        for film in [Vec2::new(10.0, 20.0), Vec2::new(150.5, 80.0)] {
            let a = mirrored.ray(film, Vec2::ZERO);
            let b = plain.ray(Vec2::new(200.0 - film.x, film.y), Vec2::ZERO);
            assert!((a.dir - b.dir).length() < 1e-6 && (a.origin - b.origin).length() < 1e-6);
            let back = mirrored.project(a.at(2.0)).unwrap();
            assert!((back - film).length() < 1e-3, "{back} vs {film}");
        }
    }

    #[test]
    fn orthographic_rays_are_parallel_and_projection_inverts_them() {
        let cam =
            Camera::new(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, Vec3::Y, 40.0, 0.0, 5.0, 200, 100).orthographic(4.0);
        let corner = cam.ray(Vec2::new(0.0, 0.0), Vec2::ZERO);
        assert_eq!(corner.dir, -Vec3::Z);
        assert!((corner.origin - Vec3::new(-2.0, 1.0, 5.0)).length() < 1e-6);
        let film = Vec2::new(37.5, 80.25);
        let r = cam.ray(film, Vec2::ZERO);
        assert!((cam.project(r.at(3.0)).unwrap() - film).length() < 1e-3);
        assert!((cam.pixel_footprint(100.0) - 0.02).abs() < 1e-7);
    }

    #[test]
    fn connections_land_where_camera_rays_come_from() {
        for aperture in [0.0, 0.3] {
            let cam = Camera::new(Vec3::new(0.5, 0.2, 4.0), Vec3::ZERO, Vec3::Y, 50.0, aperture, 4.0, 120, 80);
            let film = Vec2::new(30.5, 61.25);
            let lens_u = Vec2::new(0.3, 0.8);
            let r = cam.ray(film, lens_u);
            let p = r.at(2.7);
            let c = cam.connect(p, lens_u, 0.0).unwrap();
            assert!((c.film - film).length() < 1e-3, "{aperture}: {} vs {film}", c.film);
            assert!((c.lens - r.origin).length() < 1e-5);
            // At the image centre, on the axis: n_pixels / (A d^2).
            let on_axis = cam.position() + (Vec3::ZERO - cam.position()).normalize() * 3.0;
            let c = cam.connect(on_axis, Vec2::new(0.5, 0.5), 0.0).unwrap();
            let area = 4.0 * (25f32.to_radians().tan()).powi(2) * 1.5;
            assert!((c.factor - 120.0 * 80.0 / (area * 9.0)).abs() < 1e-2 * c.factor, "{}", c.factor);
        }
        let ortho = Camera::new(Vec3::Z, Vec3::ZERO, Vec3::Y, 50.0, 0.0, 1.0, 8, 8).orthographic(2.0);
        assert!(ortho.connect(Vec3::ZERO, Vec2::ZERO, 0.0).is_none());
    }

    #[test]
    fn thin_lens_rays_meet_on_the_focus_plane() {
        let cam = Camera::new(Vec3::ZERO, -Vec3::Z, Vec3::Y, 40.0, 0.5, 4.0, 64, 64);
        let film = Vec2::new(10.0, 20.0);
        let a = cam.ray(film, Vec2::new(0.1, 0.9));
        let b = cam.ray(film, Vec2::new(0.8, 0.3));
        let pa = a.at(4.0 / -a.dir.z * 1.0);
        let pb = b.at(4.0 / -b.dir.z);
        assert!((pa.z - -4.0).abs() < 1e-4 && (pa - pb).length() < 1e-4);
    }
}

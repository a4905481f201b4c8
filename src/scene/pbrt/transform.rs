//! pbrt's transform directives as matrices (f64, column vectors): each
//! directive post-multiplies the current transformation matrix, so the
//! last one written applies to a shape's points first. `LookAt` gives
//! camera-from-world; a `Transform`'s 16 numbers are the matrix read
//! column by column (pbrt transposes the row-major reading).

use glam::{DMat3, DMat4, DVec3, DVec4};

/// `Translate x y z`.
#[must_use]
pub fn translate(d: DVec3) -> DMat4 {
    DMat4::from_translation(d)
}

/// `Scale x y z`.
#[must_use]
pub fn scale(s: DVec3) -> DMat4 {
    DMat4::from_scale(s)
}

/// `Rotate degrees x y z`: about the axis, counter-clockwise looking down
/// it (the right-hand rule); `None` for a zero axis.
#[must_use]
pub fn rotate(degrees: f64, axis: DVec3) -> Option<DMat4> {
    let axis = axis.try_normalize()?;
    Some(DMat4::from_axis_angle(axis, degrees.to_radians()))
}

/// `LookAt eye look up`: camera-from-world, the camera at `eye` looking
/// along +z toward `look`, +y toward `up`, +x = up x dir (pbrt's camera
/// space is left-handed). `None` when `look` is `eye` or `up` is along
/// the view.
#[must_use]
pub fn look_at(eye: DVec3, look: DVec3, up: DVec3) -> Option<DMat4> {
    let dir = (look - eye).try_normalize()?;
    let right = up.try_normalize()?.cross(dir).try_normalize()?;
    let new_up = dir.cross(right);
    let world_from_camera =
        DMat4::from_cols(right.extend(0.0), new_up.extend(0.0), dir.extend(0.0), DVec4::new(eye.x, eye.y, eye.z, 1.0));
    Some(world_from_camera.inverse())
}

/// `Transform [16 numbers]` (or `ConcatTransform`'s matrix): the numbers
/// are the columns in turn.
#[must_use]
pub fn from_numbers(m: &[f64; 16]) -> DMat4 {
    DMat4::from_cols_array(m)
}

/// Whether `m` mirrors (its linear part has a negative determinant).
#[must_use]
pub fn swaps_handedness(m: &DMat4) -> bool {
    DMat3::from_mat4(*m).determinant() < 0.0
}

/// If `m`'s linear part is a rotation (or a mirroring) times one
/// positive scale, that scale (to 1e-5 relative).
#[must_use]
pub fn uniform_scale(m: &DMat4) -> Option<f64> {
    let l = DMat3::from_mat4(*m);
    let (a, b, c) = (l.x_axis, l.y_axis, l.z_axis);
    let s = a.length();
    let close = |x: f64, y: f64| (x - y).abs() <= 1e-5 * s.max(1e-300);
    let orthogonal = close(a.dot(b) / s, 0.0) && close(a.dot(c) / s, 0.0) && close(b.dot(c) / s, 0.0);
    (s > 0.0 && close(b.length(), s) && close(c.length(), s) && orthogonal).then_some(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn look_at_puts_the_eye_at_the_origin_looking_down_z() {
        let (eye, look) = (DVec3::new(1.0, 2.0, 3.0), DVec3::new(1.0, 2.0, 10.0));
        let m = look_at(eye, look, DVec3::Y).unwrap();
        assert!((m.transform_point3(eye)).length() < 1e-12);
        assert!((m.transform_point3(look) - DVec3::new(0.0, 0.0, 7.0)).length() < 1e-12);
        // Up is +y; x = up x dir = y x z = x: the world's +x (left-handed
        // camera seen from a right-handed world).
        assert!((m.transform_vector3(DVec3::Y) - DVec3::Y).length() < 1e-12);
        assert!((m.transform_vector3(DVec3::X) - DVec3::X).length() < 1e-12);
        assert!(look_at(eye, eye, DVec3::Y).is_none() && look_at(eye, look, DVec3::Z).is_none());
    }

    #[test]
    fn transform_numbers_are_columns_and_rotate_is_right_handed() {
        let mut n = [0.0; 16];
        for (i, v) in n.iter_mut().enumerate() {
            *v = i as f64;
        }
        let m = from_numbers(&n);
        // The translation is the last four numbers.
        assert_eq!(m.transform_point3(DVec3::ZERO), DVec3::new(12.0, 13.0, 14.0));
        let r = rotate(90.0, DVec3::Z).unwrap();
        assert!((r.transform_vector3(DVec3::X) - DVec3::Y).length() < 1e-12);
        assert!(swaps_handedness(&scale(DVec3::new(-1.0, 1.0, 1.0))));
        assert_eq!(uniform_scale(&(r * scale(DVec3::splat(2.0)))).map(|s| (s * 1e9).round() / 1e9), Some(2.0));
        assert_eq!(uniform_scale(&scale(DVec3::new(1.0, 2.0, 1.0))), None);
    }
}

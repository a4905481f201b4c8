//! Colour: linear RGB as a glam vector (componentwise arithmetic comes for
//! free), luminance, and the sRGB transfer used when writing 8-bit images.

/// Linear RGB radiance, irradiance, power or reflectance.
pub type Rgb = glam::Vec3;

/// Rec. 709 luminance of a linear RGB colour.
#[must_use]
pub fn luminance(c: Rgb) -> f32 {
    0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z
}

/// The sRGB opto-electronic transfer function, for a value in [0, 1].
#[must_use]
pub fn srgb_encode(linear: f32) -> f32 {
    if linear <= 0.003_130_8 {
        12.92 * linear
    } else {
        1.055 * linear.powf(1.0 / 2.4) - 0.055
    }
}

/// A linear value to an 8-bit sRGB code (clamped, rounded).
#[must_use]
pub fn to_srgb8(linear: f32) -> u8 {
    let v = srgb_encode(linear.clamp(0.0, 1.0));
    (v * 255.0 + 0.5) as u8
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn srgb_endpoints_and_midpoint() {
        assert_eq!(to_srgb8(0.0), 0);
        assert_eq!(to_srgb8(1.0), 255);
        assert_eq!(to_srgb8(7.0), 255);
        // 18 % grey encodes to about 118 in sRGB.
        assert_eq!(to_srgb8(0.18), 118);
        assert!((luminance(Rgb::ONE) - 1.0).abs() < 1e-6);
    }
}

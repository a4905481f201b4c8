//! Image textures: a colour looked up at a surface point's texture
//! coordinates (u, v), as pbrt-v4's "imagemap" does it. The coordinates
//! are scaled and offset (s = uscale u + udelta, t = vscale v + vdelta),
//! t is turned so that v = 1 is the image's top row, and the image is
//! filtered bilinearly between the four texel centres around (s, t),
//! wrapping past the edges by repeating, clamping or going black. The
//! image is linear RGB (8- and 16-bit files are decoded from their
//! encoding when read); the value is scaled, optionally inverted (1 - x)
//! and never negative.

use crate::color::Rgb;
use crate::math::Vec2;
use crate::raster::Image;

/// What a lookup past the image's edges sees.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Wrap {
    /// The image tiles the plane.
    Repeat,
    /// The edge texels extend outward.
    Clamp,
    /// Black outside the image.
    Black,
}

/// An image texture of linear RGB.
#[derive(Debug, Clone)]
pub struct ImageTexture {
    image: Image,
    /// Multiplies every value.
    pub scale: Rgb,
    /// (uscale, vscale).
    pub uv_scale: Vec2,
    /// (udelta, vdelta).
    pub uv_offset: Vec2,
    /// Past the edges.
    pub wrap: Wrap,
    /// Whether the value is 1 minus the scaled texel.
    pub invert: bool,
}

impl ImageTexture {
    /// A texture of `image` with no scale, offset or inversion, repeating.
    #[must_use]
    pub fn new(image: Image) -> Self {
        ImageTexture {
            image,
            scale: Rgb::ONE,
            uv_scale: Vec2::ONE,
            uv_offset: Vec2::ZERO,
            wrap: Wrap::Repeat,
            invert: false,
        }
    }

    /// The texel at integer coordinates (x, y) (y from the top), wrapped.
    fn texel(&self, x: i64, y: i64) -> Rgb {
        let (w, h) = (i64::from(self.image.width), i64::from(self.image.height));
        let (x, y) = match self.wrap {
            Wrap::Repeat => (x.rem_euclid(w), y.rem_euclid(h)),
            Wrap::Clamp => (x.clamp(0, w - 1), y.clamp(0, h - 1)),
            Wrap::Black if x < 0 || y < 0 || x >= w || y >= h => return Rgb::ZERO,
            Wrap::Black => (x, y),
        };
        self.image.get(x as u32, y as u32)
    }

    /// The colour at texture coordinates `uv`.
    #[must_use]
    pub fn eval(&self, uv: Vec2) -> Rgb {
        let st = uv * self.uv_scale + self.uv_offset;
        // Texel centres sit at half-integers: (s w - 1/2, (1 - t) h - 1/2)
        // in texel units, v = 1 at the top row.
        let x = f64::from(st.x) * f64::from(self.image.width) - 0.5;
        let y = (1.0 - f64::from(st.y)) * f64::from(self.image.height) - 0.5;
        if !(x.is_finite() && y.is_finite()) {
            return Rgb::ZERO;
        }
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = ((x - x0) as f32, (y - y0) as f32);
        let (xi, yi) = (x0 as i64, y0 as i64);
        let top = self.texel(xi, yi) * (1.0 - fx) + self.texel(xi + 1, yi) * fx;
        let bottom = self.texel(xi, yi + 1) * (1.0 - fx) + self.texel(xi + 1, yi + 1) * fx;
        self.finish((top * (1.0 - fy) + bottom * fy) * self.scale)
    }

    /// Inversion and the clamp at zero, after the scale.
    fn finish(&self, v: Rgb) -> Rgb {
        let v = if self.invert { Rgb::ONE - v } else { v };
        v.max(Rgb::ZERO)
    }

    /// The mean of the texture's values over one tile of the image (what
    /// a patch much larger than a texel averages to).
    #[must_use]
    pub fn mean(&self) -> Rgb {
        let n = self.image.pixels.len().max(1) as f32;
        let sum = self.image.pixels.iter().fold(Rgb::ZERO, |a, &p| a + p);
        self.finish(sum / n * self.scale)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 2 x 2 image: top row red, green; bottom row blue, white.
    fn quad_image() -> Image {
        let mut image = Image::new(2, 2).unwrap();
        image.pixels = vec![Rgb::new(1.0, 0.0, 0.0), Rgb::new(0.0, 1.0, 0.0), Rgb::new(0.0, 0.0, 1.0), Rgb::ONE];
        image
    }

    #[test]
    fn texel_centres_return_the_texels_and_v_points_up() {
        let t = ImageTexture::new(quad_image());
        // (u, v) = (0.25, 0.75) is the top-left texel's centre.
        assert_eq!(t.eval(Vec2::new(0.25, 0.75)), Rgb::new(1.0, 0.0, 0.0));
        assert_eq!(t.eval(Vec2::new(0.75, 0.75)), Rgb::new(0.0, 1.0, 0.0));
        assert_eq!(t.eval(Vec2::new(0.25, 0.25)), Rgb::new(0.0, 0.0, 1.0));
        assert_eq!(t.eval(Vec2::new(0.75, 0.25)), Rgb::ONE);
    }

    #[test]
    fn values_between_centres_are_bilinear_and_edges_wrap() {
        let mut t = ImageTexture::new(quad_image());
        // The middle: the mean of all four.
        let mid = t.eval(Vec2::splat(0.5));
        assert!((mid - Rgb::new(0.5, 0.5, 0.5)).abs().max_element() < 1e-6, "{mid}");
        // Halfway between the top texels' centres.
        let top = t.eval(Vec2::new(0.5, 0.75));
        assert!((top - Rgb::new(0.5, 0.5, 0.0)).abs().max_element() < 1e-6, "{top}");
        // Repeat: u = 0 lies halfway between the right column and the
        // left one of the next tile.
        let edge = t.eval(Vec2::new(0.0, 0.75));
        assert!((edge - Rgb::new(0.5, 0.5, 0.0)).abs().max_element() < 1e-6, "{edge}");
        assert_eq!(t.eval(Vec2::new(1.25, -0.25)), t.eval(Vec2::new(0.25, 0.75)));
        t.wrap = Wrap::Clamp;
        assert_eq!(t.eval(Vec2::new(-3.0, 0.75)), Rgb::new(1.0, 0.0, 0.0));
        t.wrap = Wrap::Black;
        assert_eq!(t.eval(Vec2::new(-3.0, 0.75)), Rgb::ZERO);
        // Half a texel outside, half of the edge texel is left.
        let half = t.eval(Vec2::new(0.0, 0.75));
        assert!((half - Rgb::new(0.5, 0.0, 0.0)).abs().max_element() < 1e-6, "{half}");
    }

    #[test]
    fn scale_offset_inversion_and_mean() {
        let mut t = ImageTexture::new(quad_image());
        t.uv_scale = Vec2::splat(2.0);
        t.uv_offset = Vec2::new(0.5, 0.0);
        // (s, t) = (2 u + 0.5, 2 v): (-0.125, 0.375) reads the top-left
        // texel's centre (0.25, 0.75).
        assert_eq!(t.eval(Vec2::new(-0.125, 0.375)), Rgb::new(1.0, 0.0, 0.0));
        t.scale = Rgb::splat(0.5);
        t.invert = true;
        // The top-right (green) centre, halved, then inverted.
        let v = t.eval(Vec2::new(0.125, 0.375));
        assert!((v - Rgb::new(1.0, 0.5, 1.0)).abs().max_element() < 1e-6, "{v}");
        assert!((t.mean() - Rgb::splat(0.75)).abs().max_element() < 1e-6, "{}", t.mean());
    }
}

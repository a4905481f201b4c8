//! A finished image: per-pixel radiance, row-major from the top left, and
//! its conversions (block means, 8-bit sRGB). A render accumulates into a
//! [`crate::film::Film`] and resolves to this. Image files are read and
//! written by the `imagefile` module, above this one.

use crate::color::{Rgb, to_srgb8};
use crate::error::{Error, Result};

/// A width x height grid of linear RGB values, row-major from the top left.
#[derive(Debug, Clone, PartialEq)]
pub struct Image {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Pixel values.
    pub pixels: Vec<Rgb>,
}

impl Image {
    /// A black film.
    ///
    /// # Errors
    /// When the memory cannot be had (reported, not aborted on).
    pub fn new(width: u32, height: u32) -> Result<Self> {
        let n = width as usize * height as usize;
        let mut pixels = Vec::new();
        pixels.try_reserve_exact(n).map_err(|_| Error::OutOfMemory(format!("a film of {width} x {height} pixels")))?;
        pixels.resize(n, Rgb::ZERO);
        Ok(Image { width, height, pixels })
    }

    /// Pixel (x, y).
    #[must_use]
    pub fn get(&self, x: u32, y: u32) -> Rgb {
        self.pixels[(y * self.width + x) as usize]
    }

    /// Mean of the pixels in the rectangle [x0, x1) x [y0, y1).
    #[must_use]
    pub fn block_mean(&self, x0: u32, y0: u32, x1: u32, y1: u32) -> Rgb {
        let mut sum = glam::DVec3::ZERO;
        for y in y0..y1 {
            for x in x0..x1 {
                sum += self.get(x, y).as_dvec3();
            }
        }
        (sum / f64::from((x1 - x0) * (y1 - y0))).as_vec3()
    }

    /// 8-bit sRGB bytes (RGB, row-major) after scaling by 2^exposure.
    #[must_use]
    pub fn to_srgb8(&self, exposure: f32) -> Vec<u8> {
        let scale = exposure.exp2();
        self.pixels.iter().flat_map(|p| (*p * scale).to_array().map(to_srgb8)).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn block_means_average_their_pixels() {
        let mut film = Image::new(4, 2).unwrap();
        for (i, p) in film.pixels.iter_mut().enumerate() {
            *p = Rgb::splat(i as f32);
        }
        assert_eq!(film.block_mean(0, 0, 2, 2), Rgb::splat((0.0 + 1.0 + 4.0 + 5.0) / 4.0));
        assert_eq!(film.get(3, 1), Rgb::splat(7.0));
    }
}

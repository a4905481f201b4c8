//! Image error metrics: how far a rendered image is from a reference, in
//! the terms every test, benchmark and README table of this project uses
//! (defined once, in docs/metrics.md, and computed only here).
//!
//! All of them work on luminance, Y = 0.2126 R + 0.7152 G + 0.0722 B:
//! - mean 8x8 block error: the image is cut into 8 x 8-pixel blocks from the
//!   top-left corner (a partial block at the right or bottom edge is left
//!   out); for each block whose reference mean is at least the floor,
//!   |mean(image) / mean(reference) - 1|; the mean over those blocks. It
//!   measures bias and low-frequency error, and little of the pixel noise.
//! - per-pixel relative RMSE: sqrt(mean(((Y - Y_ref) / max(Y_ref, floor))^2))
//!   over the pixels whose reference luminance is at most the light
//!   threshold (pixels that see a light are left out: their error would
//!   swamp the rest).
//! - signed mean error: mean(Y) / mean(Y_ref) - 1 over the whole image.
//! - region mean error: the same over a rectangle, one mean against the
//!   other (not per pixel): how well a region's total is estimated.
//!
//! The floor is [`FLOOR_FRACTION`] of the reference's mean luminance.

use crate::color::luminance;
use crate::error::{Error, Result};
use crate::raster::Image;
use serde::Serialize;

/// Block edge, in pixels.
pub const BLOCK: u32 = 8;

/// The floor, as a fraction of the reference image's mean luminance: blocks
/// whose reference mean is below it are left out of the block error, and
/// per-pixel errors are divided by at least it.
pub const FLOOR_FRACTION: f64 = 0.01;

/// Default light threshold: pixels whose reference luminance exceeds it see
/// a light and are left out of the per-pixel error.
pub const LIGHT_THRESHOLD: f64 = 1.0;

/// A half-open pixel rectangle [x0, x1) x [y0, y1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Region {
    /// Left column.
    pub x0: u32,
    /// Top row.
    pub y0: u32,
    /// One past the right column.
    pub x1: u32,
    /// One past the bottom row.
    pub y1: u32,
}

impl Region {
    /// Parse `x0,y0,x1,y1`.
    ///
    /// # Errors
    /// A message saying what is wrong.
    pub fn parse(spec: &str) -> std::result::Result<Self, String> {
        let v: Vec<u32> = spec
            .split(',')
            .map(|s| s.trim().parse::<u32>().map_err(|_| format!("\"{s}\" is not a pixel coordinate")))
            .collect::<std::result::Result<_, _>>()?;
        match v[..] {
            [x0, y0, x1, y1] if x0 < x1 && y0 < y1 => Ok(Region { x0, y0, x1, y1 }),
            [_, _, _, _] => Err(format!("region {spec}: needs x0 < x1 and y0 < y1")),
            _ => Err(format!("region {spec}: expected four numbers x0,y0,x1,y1")),
        }
    }
}

/// The errors of an image against a reference.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Errors {
    /// Mean relative error of 8 x 8 block means.
    pub mean_block_error: f64,
    /// Blocks counted in it.
    pub blocks: usize,
    /// Root mean square of per-pixel relative errors.
    pub pixel_relative_rmse: f64,
    /// Pixels counted in it.
    pub pixels: usize,
    /// mean(Y) / mean(Y_ref) - 1.
    pub signed_mean_error: f64,
    /// The region's mean(Y) / mean(Y_ref) - 1, when a region was given.
    pub region_mean_error: Option<f64>,
    /// The largest |a - b| / max(|a|, |b|) over every pixel's channels (0
    /// where both are equal, infinite where one is NaN or infinite and the
    /// other differs): whether two renders are the same numbers.
    pub max_relative_difference: f64,
}

/// Luminance of every pixel, in f64.
fn luminances(f: &Image) -> Vec<f64> {
    f.pixels.iter().map(|p| f64::from(luminance(*p))).collect()
}

fn mean(v: impl Iterator<Item = f64>) -> f64 {
    let (sum, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    if n == 0 { 0.0 } else { sum / n as f64 }
}

/// Mean luminance of each 8 x 8 block, row by row.
#[must_use]
pub fn block_means(f: &Image) -> Vec<f64> {
    let y = luminances(f);
    let w = f.width as usize;
    let mut out = Vec::new();
    for by in 0..f.height / BLOCK {
        for bx in 0..f.width / BLOCK {
            let (x0, y0) = ((bx * BLOCK) as usize, (by * BLOCK) as usize);
            let m = mean(
                (y0..y0 + BLOCK as usize).flat_map(|yy| y[yy * w + x0..yy * w + x0 + BLOCK as usize].iter().copied()),
            );
            out.push(m);
        }
    }
    out
}

/// The errors of `image` against `reference` (see the module doc).
/// `light_threshold` is the luminance above which a reference pixel is
/// taken to see a light.
///
/// # Errors
/// The sizes differ, or the region does not lie inside the image.
pub fn compare(image: &Image, reference: &Image, region: Option<Region>, light_threshold: f64) -> Result<Errors> {
    if (image.width, image.height) != (reference.width, reference.height) {
        return Err(Error::Usage(format!(
            "the images differ in size: {} x {} against the reference's {} x {}",
            image.width, image.height, reference.width, reference.height
        )));
    }
    if let Some(r) = region
        && (r.x1 > image.width || r.y1 > image.height)
    {
        return Err(Error::Usage(format!(
            "region {},{},{},{} reaches outside the {} x {} image",
            r.x0, r.y0, r.x1, r.y1, image.width, image.height
        )));
    }
    let (yi, yr) = (luminances(image), luminances(reference));
    let ref_mean = mean(yr.iter().copied());
    let floor = FLOOR_FRACTION * ref_mean;

    let (bi, br) = (block_means(image), block_means(reference));
    let block_rel: Vec<f64> =
        bi.iter().zip(&br).filter(|(_, r)| **r >= floor && **r > 0.0).map(|(i, r)| (i / r - 1.0).abs()).collect();

    let pixel_sq: Vec<f64> = yi
        .iter()
        .zip(&yr)
        .filter(|(_, r)| **r <= light_threshold)
        .map(|(i, r)| ((i - r) / r.max(floor).max(f64::MIN_POSITIVE)).powi(2))
        .collect();

    let region_mean_error = region.map(|r| {
        let w = image.width as usize;
        let pick = |v: &[f64]| {
            mean(
                (r.y0 as usize..r.y1 as usize)
                    .flat_map(|y| v[y * w + r.x0 as usize..y * w + r.x1 as usize].iter().copied()),
            )
        };
        relative(pick(&yi), pick(&yr))
    });

    Ok(Errors {
        mean_block_error: mean(block_rel.iter().copied()),
        blocks: block_rel.len(),
        pixel_relative_rmse: mean(pixel_sq.iter().copied()).sqrt(),
        pixels: pixel_sq.len(),
        signed_mean_error: relative(mean(yi.iter().copied()), ref_mean),
        region_mean_error,
        max_relative_difference: max_relative_difference(image, reference),
    })
}

/// The largest relative difference of two images of the same size, channel
/// by channel (see [`Errors::max_relative_difference`]).
fn max_relative_difference(a: &Image, b: &Image) -> f64 {
    a.pixels
        .iter()
        .zip(&b.pixels)
        .flat_map(|(p, q)| (0..3).map(move |c| (f64::from(p[c]), f64::from(q[c]))))
        .map(|(x, y)| {
            let scale = x.abs().max(y.abs());
            if x == y {
                0.0
            } else if !(x.is_finite() && y.is_finite()) {
                // NaN or an infinity where the other differs: not the same numbers.
                f64::INFINITY
            } else {
                (x - y).abs() / scale
            }
        })
        .fold(0.0, f64::max)
}

/// The mean over pixels of min(Y, `cap`): an image's brightness with the
/// pixels that see a light counted as `cap`, so that a few samples more or
/// less landing on a small bright light do not swing it.
#[must_use]
pub fn clamped_mean_luminance(f: &Image, cap: f64) -> f64 {
    mean(luminances(f).into_iter().map(|y| y.min(cap)))
}

/// a / b - 1, or 0 when both are 0 (and infinite when only b is).
fn relative(a: f64, b: f64) -> f64 {
    if b == 0.0 { if a == 0.0 { 0.0 } else { f64::INFINITY } } else { a / b - 1.0 }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::color::Rgb;

    fn film(w: u32, h: u32, f: impl Fn(u32, u32) -> f32) -> Image {
        let mut film = Image::new(w, h).unwrap();
        for y in 0..h {
            for x in 0..w {
                film.pixels[(y * w + x) as usize] = Rgb::splat(f(x, y));
            }
        }
        film
    }

    #[test]
    fn the_max_relative_difference_sees_every_channel_and_non_finite_values() {
        let a = film(4, 4, |x, y| (x + y) as f32);
        assert_eq!(max_relative_difference(&a, &a), 0.0);
        let mut b = a.clone();
        b.pixels[5].z *= 1.5;
        assert!((max_relative_difference(&a, &b) - 1.0 / 3.0).abs() < 1e-6);
        b.pixels[6].x = f32::NAN;
        assert_eq!(max_relative_difference(&a, &b), f64::INFINITY);
    }

    #[test]
    fn a_uniform_scale_shows_in_every_metric() {
        let reference = film(16, 16, |x, y| 0.1 + 0.01 * (x + y) as f32);
        let image = film(16, 16, |x, y| 1.1 * (0.1 + 0.01 * (x + y) as f32));
        let e = compare(&image, &reference, Some(Region { x0: 0, y0: 0, x1: 4, y1: 4 }), 1.0).unwrap();
        assert_eq!(e.blocks, 4);
        assert_eq!(e.pixels, 256);
        for v in [e.mean_block_error, e.pixel_relative_rmse, e.signed_mean_error, e.region_mean_error.unwrap()] {
            assert!((v - 0.1).abs() < 1e-6, "{e:?}");
        }
    }

    #[test]
    fn noise_that_averages_out_shows_per_pixel_only() {
        // +-20 % in a checkerboard: every block mean is exact.
        let reference = film(16, 8, |_, _| 0.5);
        let image = film(16, 8, |x, y| if (x + y) % 2 == 0 { 0.6 } else { 0.4 });
        let e = compare(&image, &reference, None, 1.0).unwrap();
        assert!(e.mean_block_error < 1e-6 && e.signed_mean_error.abs() < 1e-6);
        assert!((e.pixel_relative_rmse - 0.2).abs() < 1e-6);
    }

    #[test]
    fn dark_blocks_and_lights_are_left_out() {
        // Left block black in the reference, right block bright (a light).
        let reference = film(16, 8, |x, _| if x < 8 { 0.0 } else { 5.0 });
        let image = film(16, 8, |x, _| if x < 8 { 0.01 } else { 5.5 });
        let e = compare(&image, &reference, None, 1.0).unwrap();
        assert_eq!(e.blocks, 1, "the black block is below the floor");
        assert!((e.mean_block_error - 0.1).abs() < 1e-6);
        assert_eq!(e.pixels, 64, "the light's pixels are left out");
    }

    #[test]
    fn mismatched_sizes_and_outside_regions_are_refused() {
        let a = film(8, 8, |_, _| 1.0);
        let b = film(16, 8, |_, _| 1.0);
        assert!(compare(&a, &b, None, 1.0).is_err());
        assert!(compare(&a, &a, Some(Region { x0: 0, y0: 0, x1: 9, y1: 2 }), 1.0).is_err());
        assert!(Region::parse("1,2,3").is_err() && Region::parse("3,0,1,4").is_err());
        assert_eq!(Region::parse("1, 2,3,4").unwrap(), Region { x0: 1, y0: 2, x1: 3, y1: 4 });
    }
}

//! The film: per-pixel mean radiance, and writing it out: `.png` as
//! exposure-scaled, sRGB-encoded 8-bit; `.exr` as linear float RGB. Files are
//! encoded in memory first and then written atomically (temporary file in
//! the same folder, then rename), so a failed or interrupted write never
//! leaves a partial image behind.

use crate::color::{Rgb, to_srgb8};
use crate::error::{Error, Result};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Image formats the renderer writes, chosen by file extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// 8-bit sRGB PNG.
    Png,
    /// Linear float OpenEXR.
    Exr,
}

impl Format {
    /// The format for `path`'s extension.
    ///
    /// # Errors
    /// An extension other than `.png` or `.exr`.
    pub fn of(path: &Path) -> Result<Self> {
        match path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
            Some("png") => Ok(Format::Png),
            Some("exr") => Ok(Format::Exr),
            _ => Err(Error::Output { path: path.to_path_buf(), msg: "unknown image format (use .png or .exr)".into() }),
        }
    }
}

/// A width x height grid of linear RGB values, row-major from the top left.
#[derive(Debug, Clone, PartialEq)]
pub struct Film {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Pixel values.
    pub pixels: Vec<Rgb>,
}

impl Film {
    /// A black film.
    ///
    /// # Errors
    /// When the memory cannot be had (reported, not aborted on).
    pub fn new(width: u32, height: u32) -> Result<Self> {
        let n = width as usize * height as usize;
        let mut pixels = Vec::new();
        pixels
            .try_reserve_exact(n)
            .map_err(|_| Error::Usage(format!("an image of {width} x {height} pixels is too large to allocate")))?;
        pixels.resize(n, Rgb::ZERO);
        Ok(Film { width, height, pixels })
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

    /// Encode in the format of `path`'s extension and write atomically.
    ///
    /// # Errors
    /// Unknown extension, encoding failure, or the file cannot be written.
    pub fn write(&self, path: &Path, exposure: f32) -> Result<()> {
        let bytes = match Format::of(path)? {
            Format::Png => encode_png(self.width, self.height, self.to_srgb8(exposure), path)?,
            Format::Exr => self.encode_exr(path)?,
        };
        write_atomically(path, &bytes)
    }

    fn encode_exr(&self, path: &Path) -> Result<Vec<u8>> {
        use exr::prelude::{Image, SpecificChannels, WritableImage};
        let (w, h) = (self.width as usize, self.height as usize);
        let channels = SpecificChannels::rgb(|pos: exr::math::Vec2<usize>| {
            let p = self.pixels[pos.y() * w + pos.x()];
            (p.x, p.y, p.z)
        });
        let mut buf = std::io::Cursor::new(Vec::new());
        Image::from_channels((w, h), channels)
            .write()
            .to_buffered(&mut buf)
            .map_err(|e| Error::Output { path: path.to_path_buf(), msg: format!("EXR encoding failed: {e}") })?;
        Ok(buf.into_inner())
    }
}

/// Encode 8-bit RGB bytes as PNG in memory.
///
/// # Errors
/// Encoding failure (reported against `path`).
pub fn encode_png(width: u32, height: u32, rgb: Vec<u8>, path: &Path) -> Result<Vec<u8>> {
    let fail = |msg: String| Error::Output { path: path.to_path_buf(), msg };
    let img = image::RgbImage::from_raw(width, height, rgb).ok_or_else(|| fail("pixel buffer size mismatch".into()))?;
    let mut buf = std::io::Cursor::new(Vec::new());
    img.write_to(&mut buf, image::ImageFormat::Png).map_err(|e| fail(format!("PNG encoding failed: {e}")))?;
    Ok(buf.into_inner())
}

fn temp_path(path: &Path) -> PathBuf {
    let name = path.file_name().map_or_else(|| "image".into(), |n| n.to_string_lossy().into_owned());
    path.with_file_name(format!(".{name}.{}.tmp", std::process::id()))
}

/// Write `bytes` to `path` through a temporary file and a rename.
///
/// # Errors
/// The folder is missing or not writable, or the disk is full.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<()> {
    let tmp = temp_path(path);
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    result.map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        Error::Output { path: path.to_path_buf(), msg: e.to_string() }
    })
}

/// Check, before any work is done, that `path` can be written: a known
/// extension, and a folder in which a file can be created. Leaves nothing
/// behind.
///
/// # Errors
/// As for [`Film::write`].
pub fn check_writable(path: &Path) -> Result<()> {
    Format::of(path)?;
    if path.is_dir() {
        return Err(Error::Output { path: path.to_path_buf(), msg: "is a folder".into() });
    }
    let tmp = temp_path(path);
    std::fs::File::create(&tmp).map_err(|e| Error::Output { path: path.to_path_buf(), msg: e.to_string() })?;
    let _ = std::fs::remove_file(&tmp);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn png_and_exr_round_trip() {
        let dir = tempfile::tempdir().unwrap();
        let mut film = Film::new(3, 2).unwrap();
        film.pixels[4] = Rgb::new(0.25, 0.5, 2.0);
        let png = dir.path().join("a.png");
        film.write(&png, 0.0).unwrap();
        let back = image::open(&png).unwrap().to_rgb8();
        assert_eq!(back.get_pixel(1, 1).0, [to_srgb8(0.25), to_srgb8(0.5), 255]);
        let exr_path = dir.path().join("a.exr");
        film.write(&exr_path, 0.0).unwrap();
        let img = exr::prelude::read_first_rgba_layer_from_file(
            &exr_path,
            |res, _| vec![[0f32; 3]; res.width() * res.height()],
            |px: &mut Vec<[f32; 3]>, pos, (r, g, b, _a): (f32, f32, f32, f32)| px[pos.y() * 3 + pos.x()] = [r, g, b],
        )
        .unwrap();
        assert_eq!(img.layer_data.channel_data.pixels[4], [0.25, 0.5, 2.0]);
        // Nothing but the two images is left in the folder.
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
    }

    #[test]
    fn unwritable_paths_are_refused_up_front() {
        assert!(check_writable(Path::new("/nonexistent-folder/x.png")).is_err());
        assert!(check_writable(Path::new("x.jpg")).is_err());
    }
}

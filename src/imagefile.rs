//! Image files, in and out. Written: `.png` as exposure-scaled,
//! sRGB-encoded 8-bit; `.exr` as linear float RGB. Files are encoded in
//! memory first and then written atomically (temporary file in the same
//! folder, then rename), so a failed or interrupted write never leaves a
//! partial image behind. Read (for `photon-render compare`): `.exr` (the
//! first RGB layer), `.pfm` (Portable Float Map, the format many small
//! renderers write), and `.png` (8-bit sRGB, decoded to linear).

use crate::color::Rgb;
use crate::error::{Error, Result};
use crate::raster::Image;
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
        match extension(path).as_deref() {
            Some("png") => Ok(Format::Png),
            Some("exr") => Ok(Format::Exr),
            _ => Err(Error::Output { path: path.to_path_buf(), msg: "unknown image format (use .png or .exr)".into() }),
        }
    }
}

fn extension(path: &Path) -> Option<String> {
    path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase)
}

/// Encode `film` in the format of `path`'s extension and write it atomically.
///
/// # Errors
/// Unknown extension, encoding failure, or the file cannot be written.
pub fn write(film: &Image, path: &Path, exposure: f32) -> Result<()> {
    let bytes = match Format::of(path)? {
        Format::Png => encode_png(film.width, film.height, film.to_srgb8(exposure), path)?,
        Format::Exr => encode_exr(film, path)?,
    };
    write_atomically(path, &bytes)
}

fn encode_exr(film: &Image, path: &Path) -> Result<Vec<u8>> {
    use exr::prelude::{Image, SpecificChannels, WritableImage};
    let (w, h) = (film.width as usize, film.height as usize);
    let channels = SpecificChannels::rgb(|pos: exr::math::Vec2<usize>| {
        let p = film.pixels[pos.y() * w + pos.x()];
        (p.x, p.y, p.z)
    });
    let mut buf = std::io::Cursor::new(Vec::new());
    Image::from_channels((w, h), channels)
        .write()
        .to_buffered(&mut buf)
        .map_err(|e| Error::Output { path: path.to_path_buf(), msg: format!("EXR encoding failed: {e}") })?;
    Ok(buf.into_inner())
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

/// Read an image file as linear RGB.
///
/// # Errors
/// The file is missing, of an unknown kind, or malformed.
pub fn read(path: &Path) -> Result<Image> {
    let fail = |msg: String| Error::Input { path: path.to_path_buf(), msg };
    let bytes = std::fs::read(path).map_err(|e| fail(format!("cannot read ({e})")))?;
    match extension(path).as_deref() {
        Some("exr") => decode_exr(&bytes).map_err(fail),
        Some("pfm") => decode_pfm(&bytes).map_err(fail),
        Some("png") => decode_png(&bytes).map_err(fail),
        _ => Err(fail("unknown image format (use .exr, .pfm or .png)".into())),
    }
}

/// How the integer codes of an 8- or 16-bit image file map to linear
/// values (float files are linear whatever this says).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Encoding {
    /// The sRGB curve.
    Srgb,
    /// Code / maximum code.
    Linear,
    /// (Code / maximum code) ^ gamma.
    Gamma(f32),
}

impl Encoding {
    fn decode(self, x: f32) -> f32 {
        match self {
            Encoding::Srgb => crate::color::srgb_decode(x),
            Encoding::Linear => x,
            Encoding::Gamma(g) => x.powf(g),
        }
    }
}

/// Read a texture's image as linear RGB: EXR and PFM as stored, PNG (8
/// or 16 bits), JPEG and TGA decoded by `encoding`.
///
/// # Errors
/// The file is missing, of an unknown kind, or malformed.
pub fn read_texture(path: &Path, encoding: Encoding) -> Result<Image> {
    let fail = |msg: String| Error::Input { path: path.to_path_buf(), msg };
    let format = match extension(path).as_deref() {
        Some("exr" | "pfm") => return read(path),
        Some("png") => image::ImageFormat::Png,
        Some("jpg" | "jpeg") => image::ImageFormat::Jpeg,
        Some("tga") => image::ImageFormat::Tga,
        _ => return Err(fail("unknown texture format (use .png, .jpg, .tga, .exr or .pfm)".into())),
    };
    let bytes = std::fs::read(path).map_err(|e| fail(format!("cannot read ({e})")))?;
    let img = image::load_from_memory_with_format(&bytes, format)
        .map_err(|e| fail(format!("not a readable {format:?} image ({e})")))?;
    // 16-bit files keep their precision; anything else is read as 8 bits.
    let pixels: Vec<Rgb> = if matches!(
        img.color(),
        image::ColorType::L16 | image::ColorType::La16 | image::ColorType::Rgb16 | image::ColorType::Rgba16
    ) {
        let d = |c: u16| encoding.decode(f32::from(c) / 65535.0);
        img.to_rgb16().pixels().map(|p| Rgb::new(d(p.0[0]), d(p.0[1]), d(p.0[2]))).collect()
    } else {
        let d = |c: u8| encoding.decode(f32::from(c) / 255.0);
        img.to_rgb8().pixels().map(|p| Rgb::new(d(p.0[0]), d(p.0[1]), d(p.0[2]))).collect()
    };
    film_from(img.width() as usize, img.height() as usize, pixels).map_err(fail)
}

/// A film of `w` x `h` from pixels given row by row from the top, refusing
/// sizes the renderer would not allocate.
fn film_from(w: usize, h: usize, pixels: Vec<Rgb>) -> std::result::Result<Image, String> {
    let (w32, h32) = (u32::try_from(w), u32::try_from(h));
    match (w32, h32) {
        (Ok(w), Ok(h)) if w > 0 && h > 0 && pixels.len() == w as usize * h as usize => {
            Ok(Image { width: w, height: h, pixels })
        }
        _ => Err(format!("unusable image size {w} x {h}")),
    }
}

fn decode_exr(bytes: &[u8]) -> std::result::Result<Image, String> {
    use exr::prelude::ReadChannels;
    use exr::prelude::ReadLayers;
    let image = exr::prelude::read()
        .no_deep_data()
        .largest_resolution_level()
        .rgb_channels(
            |res, _| (res.width(), vec![Rgb::ZERO; res.width() * res.height()]),
            |(w, px): &mut (usize, Vec<Rgb>), pos, (r, g, b): (f32, f32, f32)| {
                px[pos.y() * *w + pos.x()] = Rgb::new(r, g, b)
            },
        )
        .first_valid_layer()
        .all_attributes()
        .from_buffered(std::io::Cursor::new(bytes))
        .map_err(|e| format!("not a readable RGB EXR file ({e})"))?;
    let size = image.layer_data.size;
    film_from(size.width(), size.height(), image.layer_data.channel_data.pixels.1)
}

/// Portable Float Map: "PF" (RGB) or "Pf" (grey), width and height, a
/// scale whose sign gives the byte order (negative: little-endian), then
/// rows of f32 from the bottom up.
fn decode_pfm(bytes: &[u8]) -> std::result::Result<Image, String> {
    let mut fields = Vec::new();
    let mut pos = 0;
    while fields.len() < 4 {
        while pos < bytes.len() && bytes[pos].is_ascii_whitespace() {
            pos += 1;
        }
        let start = pos;
        while pos < bytes.len() && !bytes[pos].is_ascii_whitespace() {
            pos += 1;
        }
        if start == pos {
            return Err("truncated PFM header".into());
        }
        fields.push(String::from_utf8_lossy(&bytes[start..pos]).into_owned());
    }
    pos += 1; // the single whitespace byte before the data
    let channels = match fields[0].as_str() {
        "PF" => 3,
        "Pf" => 1,
        other => return Err(format!("not a PFM file (magic \"{other}\")")),
    };
    let dim = |s: &str| s.parse::<usize>().map_err(|_| format!("bad PFM size \"{s}\""));
    let (w, h) = (dim(&fields[1])?, dim(&fields[2])?);
    let scale: f32 = fields[3].parse().map_err(|_| format!("bad PFM scale \"{}\"", fields[3]))?;
    let n = w.checked_mul(h).and_then(|n| n.checked_mul(channels * 4)).ok_or("PFM size overflows")?;
    let data = bytes.get(pos..).filter(|d| d.len() >= n).ok_or("PFM data shorter than its size says")?;
    let value = |i: usize| {
        let b = [data[4 * i], data[4 * i + 1], data[4 * i + 2], data[4 * i + 3]];
        if scale < 0.0 { f32::from_le_bytes(b) } else { f32::from_be_bytes(b) }
    };
    let mut pixels = Vec::with_capacity(w * h);
    for y in (0..h).rev() {
        for x in 0..w {
            let i = (y * w + x) * channels;
            pixels.push(if channels == 3 {
                Rgb::new(value(i), value(i + 1), value(i + 2))
            } else {
                Rgb::splat(value(i))
            });
        }
    }
    film_from(w, h, pixels)
}

fn decode_png(bytes: &[u8]) -> std::result::Result<Image, String> {
    let img = image::load_from_memory_with_format(bytes, image::ImageFormat::Png)
        .map_err(|e| format!("not a readable PNG file ({e})"))?
        .to_rgb8();
    let decode = |c: u8| crate::color::srgb_decode(f32::from(c) / 255.0);
    let pixels = img.pixels().map(|p| Rgb::new(decode(p.0[0]), decode(p.0[1]), decode(p.0[2]))).collect();
    film_from(img.width() as usize, img.height() as usize, pixels)
}

fn temp_path(path: &Path) -> PathBuf {
    let name = path.file_name().map_or_else(|| "image".into(), |n| n.to_string_lossy().into_owned());
    path.with_file_name(format!(".{name}.{}.tmp", std::process::id()))
}

/// Write `bytes` to `path` through a temporary file and a rename.
///
/// # Errors
/// The write fails (disk full, I/O error, or a folder that vanished since
/// [`check_writable`] looked at it): an I/O failure, not a usage error.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<()> {
    let tmp = temp_path(path);
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    result.map_err(|source| {
        let _ = std::fs::remove_file(&tmp);
        Error::Io { path: path.to_path_buf(), source }
    })
}

/// Check, before any work is done, that `path` can be written: a known
/// extension, and a folder in which a file can be created. Leaves nothing
/// behind.
///
/// # Errors
/// As for [`write`], as a usage error (the user named the path).
pub fn check_writable(path: &Path) -> Result<()> {
    Format::of(path)?;
    check_creatable(path)
}

/// Check that a file can be created at `path` (whatever its extension).
///
/// # Errors
/// The folder is missing or not writable, or `path` is a folder.
pub fn check_creatable(path: &Path) -> Result<()> {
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
    use crate::color::to_srgb8;

    #[test]
    fn png_and_exr_round_trip() {
        let dir = tempfile::tempdir().unwrap();
        let mut film = Image::new(3, 2).unwrap();
        film.pixels[4] = Rgb::new(0.25, 0.5, 2.0);
        let png = dir.path().join("a.png");
        write(&film, &png, 0.0).unwrap();
        let back = image::open(&png).unwrap().to_rgb8();
        assert_eq!(back.get_pixel(1, 1).0, [to_srgb8(0.25), to_srgb8(0.5), 255]);
        let exr_path = dir.path().join("a.exr");
        write(&film, &exr_path, 0.0).unwrap();
        assert_eq!(read(&exr_path).unwrap(), film);
        // PNG reads back within 8-bit sRGB quantisation (clamped at 1).
        let p = read(&png).unwrap().pixels[4];
        assert!((p - Rgb::new(0.25, 0.5, 1.0)).abs().max_element() < 0.01, "{p}");
        // Nothing but the two images is left in the folder.
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
    }

    #[test]
    fn pfm_in_both_byte_orders_bottom_row_first() {
        let dir = tempfile::tempdir().unwrap();
        for (scale, le) in [("-1.0", true), ("1.0", false)] {
            let mut bytes = format!("PF\n2 2\n{scale}\n").into_bytes();
            // Bottom row (0, 1), then top row (2, 3), one grey value each.
            for v in [0.0f32, 1.0, 2.0, 3.0] {
                for _ in 0..3 {
                    bytes.extend_from_slice(&if le { v.to_le_bytes() } else { v.to_be_bytes() });
                }
            }
            let path = dir.path().join("a.pfm");
            std::fs::write(&path, &bytes).unwrap();
            let f = read(&path).unwrap();
            assert_eq!(f.pixels.iter().map(|p| p.x).collect::<Vec<_>>(), vec![2.0, 3.0, 0.0, 1.0]);
            std::fs::write(&path, &bytes[..bytes.len() - 1]).unwrap();
            assert!(read(&path).is_err(), "truncated data");
        }
    }

    #[test]
    fn unwritable_paths_are_refused_up_front() {
        assert!(check_writable(Path::new("/nonexistent-folder/x.png")).is_err());
        assert!(check_writable(Path::new("x.jpg")).is_err());
    }
}

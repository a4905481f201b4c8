//! Contact sheets: the images of a photon-count sequence side by side, each
//! labelled with its count in digits drawn from a built-in 5 x 7 bitmap font
//! (no font file needed).

use crate::error::{Error, Result};
use crate::imagefile::{encode_png, write_atomically};
use crate::raster::Image;
use std::path::Path;

/// Glyphs of '0'..='9', one row of 5 bits per byte, top to bottom.
const DIGITS: [[u8; 7]; 10] = [
    [0b01110, 0b10001, 0b10011, 0b10101, 0b11001, 0b10001, 0b01110],
    [0b00100, 0b01100, 0b00100, 0b00100, 0b00100, 0b00100, 0b01110],
    [0b01110, 0b10001, 0b00001, 0b00010, 0b00100, 0b01000, 0b11111],
    [0b11111, 0b00010, 0b00100, 0b00010, 0b00001, 0b10001, 0b01110],
    [0b00010, 0b00110, 0b01010, 0b10010, 0b11111, 0b00010, 0b00010],
    [0b11111, 0b10000, 0b11110, 0b00001, 0b00001, 0b10001, 0b01110],
    [0b00110, 0b01000, 0b10000, 0b11110, 0b10001, 0b10001, 0b01110],
    [0b11111, 0b00001, 0b00010, 0b00100, 0b01000, 0b01000, 0b01000],
    [0b01110, 0b10001, 0b10001, 0b01110, 0b10001, 0b10001, 0b01110],
    [0b01110, 0b10001, 0b10001, 0b01111, 0b00001, 0b00010, 0b01100],
];

/// Pixels per font dot.
const SCALE: u32 = 2;
/// Gap between images, and margin around the label.
const GAP: u32 = 4;
/// Height of the label strip under each image.
const STRIP: u32 = 7 * SCALE + 2 * GAP;

/// Largest contact sheet written, in pixels (2^28, as for a film).
pub const MAX_SHEET_PIXELS: u64 = 1 << 28;

/// The size of the sheet of `n` images of `w` x `h`.
///
/// # Errors
/// The sheet would exceed [`MAX_SHEET_PIXELS`] (or u32 on either axis).
pub fn sheet_size(n: u64, w: u32, h: u32) -> std::result::Result<(u32, u32), String> {
    let width = n.checked_mul(u64::from(w)).and_then(|x| x.checked_add((n + 1) * u64::from(GAP)));
    let height = u64::from(h) + 2 * u64::from(GAP) + u64::from(STRIP);
    match width {
        Some(width) if width.saturating_mul(height) <= MAX_SHEET_PIXELS => {
            Ok((u32::try_from(width).map_err(|_| "too wide".to_string())?, height as u32))
        }
        _ => Err(format!(
            "a contact sheet of {n} images of {w} x {h} pixels would exceed {MAX_SHEET_PIXELS} pixels; \
             render fewer images or smaller ones"
        )),
    }
}

/// An 8-bit RGB canvas.
struct Canvas {
    width: u32,
    height: u32,
    rgb: Vec<u8>,
}

impl Canvas {
    fn put(&mut self, x: u32, y: u32, c: [u8; 3]) {
        if x < self.width && y < self.height {
            let i = (y as usize * self.width as usize + x as usize) * 3;
            self.rgb[i..i + 3].copy_from_slice(&c);
        }
    }

    /// Draw the digits of `text` (other characters are skipped) with the
    /// top-left corner at (x, y).
    fn text(&mut self, text: &str, x: u32, y: u32) {
        for (i, d) in text.chars().filter_map(|c| c.to_digit(10)).enumerate() {
            let x0 = x + i as u32 * 6 * SCALE;
            for (row, bits) in DIGITS[d as usize].iter().enumerate() {
                for col in 0..5 {
                    if bits & (0b10000 >> col) != 0 {
                        for dy in 0..SCALE {
                            for dx in 0..SCALE {
                                self.put(x0 + col * SCALE + dx, y + row as u32 * SCALE + dy, [255; 3]);
                            }
                        }
                    }
                }
            }
        }
    }
}

/// Width in pixels of `digits` digits.
fn text_width(digits: usize) -> u32 {
    (digits as u32 * 6).saturating_sub(1) * SCALE
}

/// Lay `images` (film, label) side by side with their labels centred
/// beneath, and write the sheet as PNG at `path`.
///
/// # Errors
/// The sheet is too large, or cannot be allocated, encoded or written.
pub fn write_sheet(path: &Path, images: &[(&Image, String)], exposure: f32) -> Result<()> {
    let (w, h) = images.first().map_or((1, 1), |(f, _)| (f.width, f.height));
    let (width, height) =
        sheet_size(images.len() as u64, w, h).map_err(|msg| Error::Output { path: path.to_path_buf(), msg })?;
    let bytes = width as usize * height as usize * 3;
    let mut rgb = Vec::new();
    rgb.try_reserve_exact(bytes).map_err(|_| Error::OutOfMemory(format!("a contact sheet of {width} x {height}")))?;
    rgb.resize(bytes, 24);
    let mut canvas = Canvas { width, height, rgb };
    for (i, (film, label)) in images.iter().enumerate() {
        let x0 = GAP + i as u32 * (w + GAP);
        let srgb = film.to_srgb8(exposure);
        for y in 0..film.height.min(h) {
            for x in 0..film.width.min(w) {
                let j = (y as usize * film.width as usize + x as usize) * 3;
                canvas.put(x0 + x, GAP + y, [srgb[j], srgb[j + 1], srgb[j + 2]]);
            }
        }
        let tw = text_width(label.chars().filter(char::is_ascii_digit).count());
        canvas.text(label, x0 + w.saturating_sub(tw) / 2, h + 2 * GAP + GAP);
    }
    let bytes = encode_png(canvas.width, canvas.height, canvas.rgb, path)?;
    write_atomically(path, &bytes)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::color::Rgb;

    #[test]
    fn sheet_holds_every_image_and_its_label() {
        let dir = tempfile::tempdir().unwrap();
        let mut a = Image::new(20, 10).unwrap();
        a.pixels.fill(Rgb::ONE);
        let b = Image::new(20, 10).unwrap();
        let path = dir.path().join("s-sheet.png");
        write_sheet(&path, &[(&a, "200".into()), (&b, "400".into())], 0.0).unwrap();
        let img = image::open(&path).unwrap().to_rgb8();
        assert_eq!(img.width(), 2 * 20 + 3 * GAP);
        assert_eq!(img.height(), 10 + 2 * GAP + STRIP);
        // First image white, second black.
        assert_eq!(img.get_pixel(GAP + 5, GAP + 5).0, [255; 3]);
        assert_eq!(img.get_pixel(2 * GAP + 20 + 5, GAP + 5).0, [0; 3]);
        // Some label pixels are lit under each image.
        let lit =
            |x0: u32| (x0..x0 + 20).any(|x| (10 + 2 * GAP..img.height()).any(|y| img.get_pixel(x, y).0 == [255; 3]));
        assert!(lit(GAP) && lit(2 * GAP + 20));
    }

    #[test]
    fn sheets_too_large_are_refused_not_wrapped() {
        // 1000 images of 1920 x 1080: 2 G pixels, more than u32 arithmetic holds.
        assert!(sheet_size(1000, 1920, 1080).is_err());
        assert!(sheet_size(u64::MAX / 2, 1920, 1080).is_err());
        assert_eq!(sheet_size(2, 20, 10).unwrap(), (2 * 20 + 3 * GAP, 10 + 2 * GAP + STRIP));
    }
}

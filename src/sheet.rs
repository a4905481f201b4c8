//! Contact sheets: the images of a photon-count sequence side by side, each
//! labelled with its count, or bidirectional path tracing's strategy
//! images in rows by path depth, each labelled "s,t"; the labels are drawn
//! from a built-in 5 x 7 bitmap font of digits, "s", "t" and "," (no font
//! file needed).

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

/// Glyphs of the letters labels use besides digits.
const LETTERS: [(char, [u8; 7]); 3] = [
    ('s', [0b00000, 0b00000, 0b01111, 0b10000, 0b01110, 0b00001, 0b11110]),
    ('t', [0b01000, 0b01000, 0b11110, 0b01000, 0b01000, 0b01001, 0b00110]),
    (',', [0b00000, 0b00000, 0b00000, 0b00000, 0b00110, 0b00100, 0b01000]),
];

/// The glyph of `c`, if the font has one.
fn glyph(c: char) -> Option<&'static [u8; 7]> {
    match c.to_digit(10) {
        Some(d) => Some(&DIGITS[d as usize]),
        None => LETTERS.iter().find(|(l, _)| *l == c).map(|(_, g)| g),
    }
}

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

    /// Draw `text` (characters the font lacks are skipped) with the
    /// top-left corner at (x, y).
    fn text(&mut self, text: &str, x: u32, y: u32) {
        for (i, g) in text.chars().filter_map(glyph).enumerate() {
            let x0 = x + i as u32 * 6 * SCALE;
            for (row, bits) in g.iter().enumerate() {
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

/// Width in pixels of `text` as drawn.
fn text_width(text: &str) -> u32 {
    (text.chars().filter_map(glyph).count() as u32 * 6).saturating_sub(1) * SCALE
}

/// Lay `images` (film, label) side by side with their labels centred
/// beneath, and write the sheet as PNG at `path`.
///
/// # Errors
/// The sheet is too large, or cannot be allocated, encoded or written.
pub fn write_sheet(path: &Path, images: &[(&Image, String)], exposure: f32) -> Result<()> {
    write_rows(path, &[images.to_vec()], exposure)
}

/// Lay out `rows` of images (image, label), one row under another, each
/// row from the left and its labels beneath, and write the sheet as PNG at
/// `path`; every image has the first one's size.
///
/// # Errors
/// The sheet is too large, or cannot be allocated, encoded or written.
pub fn write_rows(path: &Path, rows: &[Vec<(&Image, String)>], exposure: f32) -> Result<()> {
    let (w, h) = rows.iter().flatten().next().map_or((1, 1), |(f, _)| (f.width, f.height));
    let widest = rows.iter().map(Vec::len).max().unwrap_or(1) as u64;
    let (width, row_height) =
        sheet_size(widest, w, h).map_err(|msg| Error::Output { path: path.to_path_buf(), msg })?;
    let height = u64::from(row_height) * rows.len().max(1) as u64;
    if u64::from(width) * height > MAX_SHEET_PIXELS {
        return Err(Error::Output {
            path: path.to_path_buf(),
            msg: format!("a sheet of {width} x {height} pixels would exceed {MAX_SHEET_PIXELS} pixels"),
        });
    }
    let height = height as u32;
    let bytes = width as usize * height as usize * 3;
    let mut rgb = Vec::new();
    rgb.try_reserve_exact(bytes).map_err(|_| Error::OutOfMemory(format!("a contact sheet of {width} x {height}")))?;
    rgb.resize(bytes, 24);
    let mut canvas = Canvas { width, height, rgb };
    for (r, row) in rows.iter().enumerate() {
        let y0 = r as u32 * row_height;
        for (i, (film, label)) in row.iter().enumerate() {
            let x0 = GAP + i as u32 * (w + GAP);
            let srgb = film.to_srgb8(exposure);
            for y in 0..film.height.min(h) {
                for x in 0..film.width.min(w) {
                    let j = (y as usize * film.width as usize + x as usize) * 3;
                    canvas.put(x0 + x, y0 + GAP + y, [srgb[j], srgb[j + 1], srgb[j + 2]]);
                }
            }
            canvas.text(label, x0 + w.saturating_sub(text_width(label)) / 2, y0 + h + 2 * GAP + GAP);
        }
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
    fn rows_stack_and_letters_are_drawn() {
        let dir = tempfile::tempdir().unwrap();
        let a = Image::new(40, 10).unwrap();
        let path = dir.path().join("rows.png");
        let rows = vec![vec![(&a, "0,2".to_string())], vec![(&a, "s1,t2".into()), (&a, "2,1".into())]];
        write_rows(&path, &rows, 0.0).unwrap();
        let img = image::open(&path).unwrap().to_rgb8();
        assert_eq!(img.width(), 2 * 40 + 3 * GAP);
        assert_eq!(img.height(), 2 * (10 + 2 * GAP + STRIP));
        // Label pixels under each image there is, none where the first row
        // has no second image.
        let row = 10 + 2 * GAP + STRIP;
        let lit = |x0: u32, y0: u32| (x0..x0 + 40).any(|x| (y0..y0 + STRIP).any(|y| img.get_pixel(x, y).0 == [255; 3]));
        assert!(lit(GAP, 10 + 2 * GAP) && lit(GAP, row + 10 + 2 * GAP) && lit(2 * GAP + 40, row + 10 + 2 * GAP));
        assert!(!lit(2 * GAP + 40, 10 + 2 * GAP));
        assert_eq!(text_width("s,t"), (3 * 6 - 1) * SCALE);
        assert_eq!(text_width("x"), 0);
    }

    #[test]
    fn sheets_too_large_are_refused_not_wrapped() {
        // 1000 images of 1920 x 1080: 2 G pixels, more than u32 arithmetic holds.
        assert!(sheet_size(1000, 1920, 1080).is_err());
        assert!(sheet_size(u64::MAX / 2, 1920, 1080).is_err());
        assert_eq!(sheet_size(2, 20, 10).unwrap(), (2 * 20 + 3 * GAP, 10 + 2 * GAP + STRIP));
    }
}

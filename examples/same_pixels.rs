//! Compare two folders of images pixel by pixel: every image in BEFORE
//! must have a namesake in AFTER whose decoded values agree to 1e-6
//! relative (a change of summation order may move the last bits; anything
//! more is a changed image). Prints one line per image and exits 1 if any
//! differs. Used by scripts/same-pixels.sh.

use photon_render::imagefile;
use photon_render::raster::Image;
use std::path::Path;
use std::process::ExitCode;

/// Relative tolerance per channel.
const TOLERANCE: f32 = 1e-6;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().collect();
    let [_, before, after] = args.as_slice() else {
        eprintln!("usage: same_pixels BEFORE-DIR AFTER-DIR");
        return ExitCode::from(2);
    };
    let mut names: Vec<_> = match std::fs::read_dir(before) {
        Ok(dir) => dir.filter_map(|e| e.ok().map(|e| e.file_name())).collect(),
        Err(e) => {
            eprintln!("same_pixels: {before}: {e}");
            return ExitCode::from(2);
        }
    };
    names.sort();
    let mut changed = 0;
    for name in names {
        let (a, b) = (Path::new(before).join(&name), Path::new(after).join(&name));
        match (imagefile::read(&a), imagefile::read(&b)) {
            (Ok(a), Ok(b)) if a.width == b.width && a.height == b.height => {
                let (worst, count) = difference(&a, &b);
                let verdict = if count == 0 { "same" } else { "CHANGED" };
                println!(
                    "{verdict:8} {:40} worst relative difference {worst:.3e}, {count} pixels over",
                    name.to_string_lossy()
                );
                changed += usize::from(count > 0);
            }
            (Ok(_), Ok(_)) => {
                println!("CHANGED  {:40} sizes differ", name.to_string_lossy());
                changed += 1;
            }
            (Err(e), _) | (_, Err(e)) => {
                println!("CHANGED  {:40} {e}", name.to_string_lossy());
                changed += 1;
            }
        }
    }
    if changed == 0 { ExitCode::SUCCESS } else { ExitCode::FAILURE }
}

/// The largest relative difference of any channel, and the pixels whose
/// difference exceeds [`TOLERANCE`].
fn difference(a: &Image, b: &Image) -> (f32, usize) {
    let mut worst = 0.0f32;
    let mut over = 0;
    for (p, q) in a.pixels.iter().zip(&b.pixels) {
        let d = (*p - *q).abs();
        let scale = p.abs().max(q.abs());
        let rel = (0..3).map(|c| if d[c] == 0.0 { 0.0 } else { d[c] / scale[c] }).fold(0.0f32, f32::max);
        worst = worst.max(rel);
        over += usize::from(rel > TOLERANCE);
    }
    (worst, over)
}

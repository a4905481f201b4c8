//! Photon-count sequences for the command line (`--photons 200..1000`):
//! parsing the count specification and naming the images of a sequence.
//!
//! - `N`: one count.
//! - `A..B`: A, 2A, 4A, ... below B, then B (`200..1000` is 200, 400, 800, 1000).
//! - `A..B:S`: A, A+S, A+2S, ... up to B, then B if the steps miss it.
//! - `A,B,C`: exactly these.

use std::path::{Path, PathBuf};

/// Longest sequence accepted (a typo like `1..1000000000:1` should not
/// start a billion renders).
pub const MAX_IMAGES: usize = 1000;

/// Parse a photon-count specification.
///
/// # Errors
/// A message saying what is wrong with `spec`.
pub fn parse_counts(spec: &str) -> Result<Vec<u64>, String> {
    let num = |s: &str| s.trim().parse::<u64>().map_err(|_| format!("\"{s}\" is not a photon count"));
    let counts = if let Some((a, rest)) = spec.split_once("..") {
        let (b, step) = match rest.split_once(':') {
            Some((b, s)) => (num(b)?, Some(num(s)?)),
            None => (num(rest)?, None),
        };
        let a = num(a)?;
        if a == 0 || b < a {
            return Err(format!("range {spec}: needs 1 <= A <= B"));
        }
        let mut v = Vec::new();
        let mut x = a;
        while x < b && v.len() <= MAX_IMAGES {
            v.push(x);
            x = match step {
                Some(0) => return Err(format!("range {spec}: the step must be at least 1")),
                Some(s) => x.saturating_add(s),
                None => x.saturating_mul(2),
            };
        }
        v.push(b);
        v
    } else if spec.contains(',') {
        spec.split(',').map(num).collect::<Result<Vec<_>, _>>()?
    } else {
        vec![num(spec)?]
    };
    if counts.len() > MAX_IMAGES {
        return Err(format!("{spec}: more than {MAX_IMAGES} images"));
    }
    Ok(counts)
}

/// The image of count `count` for output `out`: `OUT-STEM-NNNNNNN.EXT`
/// (count zero-padded to 7 digits), beside `out`.
#[must_use]
pub fn numbered(out: &Path, count: u64) -> PathBuf {
    let stem = out.file_stem().map_or_else(String::new, |s| s.to_string_lossy().into_owned());
    let ext = out.extension().map_or_else(String::new, |e| format!(".{}", e.to_string_lossy()));
    out.with_file_name(format!("{stem}-{count:07}{ext}"))
}

/// The contact sheet for output `out`: `OUT-STEM-sheet.png`, beside `out`.
#[must_use]
pub fn sheet_path(out: &Path) -> PathBuf {
    let stem = out.file_stem().map_or_else(String::new, |s| s.to_string_lossy().into_owned());
    out.with_file_name(format!("{stem}-sheet.png"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_spec_forms() {
        assert_eq!(parse_counts("200..1000").unwrap(), vec![200, 400, 800, 1000]);
        assert_eq!(parse_counts("200..1000:200").unwrap(), vec![200, 400, 600, 800, 1000]);
        assert_eq!(parse_counts("200..1000:300").unwrap(), vec![200, 500, 800, 1000]);
        assert_eq!(parse_counts("5,50,500").unwrap(), vec![5, 50, 500]);
        assert_eq!(parse_counts("1000").unwrap(), vec![1000]);
        assert_eq!(parse_counts("7..7").unwrap(), vec![7]);
        for bad in ["", "x", "10..5", "0..5", "1..10:0", "1,,2", "1..1000000:1", "-3"] {
            assert!(parse_counts(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn names_of_a_sequence() {
        assert_eq!(numbered(Path::new("out/cc.png"), 200), PathBuf::from("out/cc-0000200.png"));
        assert_eq!(numbered(Path::new("cc.exr"), 1_000_000), PathBuf::from("cc-1000000.exr"));
        assert_eq!(sheet_path(Path::new("out/cc.exr")), PathBuf::from("out/cc-sheet.png"));
    }
}

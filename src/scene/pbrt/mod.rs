//! Reading pbrt-v4 scene files: [`parser`] turns the text (and what it
//! includes) into located directives, [`convert`] maps them, with the
//! graphics state pbrt keeps, onto this renderer's scene description,
//! which is then built and validated as a TOML scene is. A pbrt file
//! therefore renders exactly as the TOML scene `photon-render convert`
//! writes for it. [`spectrum`] holds pbrt's colour conventions and
//! [`transform`] its matrices; [`params`] reads parameter lists by type.

pub mod convert;
pub mod params;
pub mod parser;
pub mod quadric;
pub mod spectrum;
pub mod transform;

pub use convert::Converted;

use super::desc::{MaterialDesc, SceneDesc, ShapeDesc};
use crate::error::{Error, Result};
use std::path::{Component, Path, PathBuf};

/// Whether `path` names a pbrt scene (by its extension).
#[must_use]
pub fn is_pbrt(path: &Path) -> bool {
    path.extension().is_some_and(|e| e.eq_ignore_ascii_case("pbrt"))
}

/// Read and convert the pbrt scene at `path`; files it names are left
/// relative to its folder.
///
/// # Errors
/// The file cannot be read, or its text cannot be converted (located).
pub fn read(path: &Path, lenient: bool) -> Result<Converted> {
    convert_text(path, &super::build::read_scene(path)?, lenient)
}

/// [`read`] of the text `text` of the file at `path` (the files it
/// includes are read).
///
/// # Errors
/// As [`read`].
pub fn convert_text(path: &Path, text: &str, lenient: bool) -> Result<Converted> {
    let directives = parser::parse_file(path, text)?;
    convert::convert(&directives, path.parent().unwrap_or(Path::new("")), lenient)
}

/// The TOML text of a converted scene, headed by comments saying where
/// it came from and what the conversion changed.
///
/// # Errors
/// The description cannot be written as TOML (a bug: every value it
/// holds has a TOML form).
pub fn to_toml(converted: &Converted, source: &Path) -> Result<String> {
    let body = toml::to_string(&converted.desc).map_err(|e| Error::Scene {
        file: source.to_path_buf(),
        at: None,
        msg: format!("cannot write the converted scene as TOML: {e}"),
    })?;
    let mut text = format!("# Converted from {} by photon-render convert.\n", source.display());
    if converted.changes.is_empty() {
        text.push_str("# Nothing was changed or left out.\n");
    } else {
        text.push_str("# What the conversion changed or left out:\n");
        for c in &converted.changes {
            text.push_str(&format!("#   {c}\n"));
        }
    }
    text.push('\n');
    text.push_str(&body);
    Ok(text)
}

/// Rewrite the file names of `desc` (relative to `from`) relative to
/// `to`, so a scene written into `to` names the same files.
pub fn rebase(desc: &mut SceneDesc, from: &Path, to: &Path) {
    let fix = |file: &mut String| {
        let absolute = absolute(&from.join(&*file));
        *file = relative(&absolute, &absolute_dir(to)).to_string_lossy().into_owned();
    };
    for m in desc.materials.values_mut() {
        if let MaterialDesc::Measured { file } = m {
            fix(file);
        }
    }
    for s in &mut desc.shapes {
        if let ShapeDesc::Mesh { file, .. } = s {
            fix(file);
        }
    }
}

fn absolute_dir(dir: &Path) -> PathBuf {
    absolute(if dir.as_os_str().is_empty() { Path::new(".") } else { dir })
}

/// `p` made absolute against the working folder, `.` and `..` folded.
fn absolute(p: &Path) -> PathBuf {
    let full = if p.is_absolute() { p.to_path_buf() } else { std::env::current_dir().unwrap_or_default().join(p) };
    let mut out = PathBuf::new();
    for c in full.components() {
        match c {
            Component::ParentDir => {
                out.pop();
            }
            Component::CurDir => {}
            other => out.push(other),
        }
    }
    out
}

/// `target` relative to the folder `base` (both absolute).
fn relative(target: &Path, base: &Path) -> PathBuf {
    let (t, b): (Vec<_>, Vec<_>) = (target.components().collect(), base.components().collect());
    let common = t.iter().zip(&b).take_while(|(x, y)| x == y).count();
    let mut out = PathBuf::new();
    for _ in common..b.len() {
        out.push("..");
    }
    for c in &t[common..] {
        out.push(c);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relative_paths_climb_and_descend() {
        let up = Path::new("..").join("meshes").join("c.obj");
        assert_eq!(relative(Path::new("/top/meshes/c.obj"), Path::new("/top/scenes")), up);
        assert_eq!(relative(Path::new("/top/meshes/c.obj"), Path::new("/top/meshes")), Path::new("c.obj"));
        assert_eq!(absolute(Path::new("/a/./b/../c")), Path::new("/a/c"));
    }
}

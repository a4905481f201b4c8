//! `photon-render convert`: a pbrt-v4 scene written as the TOML scene it
//! renders as (rendering either gives the same pixels), with what the
//! conversion changed listed in the file's head and on stderr. The scene
//! is built before it is written, so a file that would not render is
//! refused and nothing is written.

use super::args::ConvertCli;
use photon_render::error::{Error, Result};
use photon_render::imagefile::write_atomically;
use photon_render::scene::{self, Overrides, pbrt};
use std::path::Path;

/// Convert `cli.scene` into `cli.output`.
///
/// # Errors
/// The scene is not pbrt, cannot be read or converted, or the output
/// cannot be written.
pub fn convert(cli: &ConvertCli) -> Result<()> {
    if !pbrt::is_pbrt(&cli.scene) {
        return Err(Error::Usage(format!("{}: convert reads pbrt-v4 scenes (.pbrt)", cli.scene.display())));
    }
    if cli.output.extension().and_then(|e| e.to_str()) != Some("toml") {
        return Err(Error::Output { path: cli.output.clone(), msg: "the converted scene is a .toml file".into() });
    }
    // Built first: what would not render is refused before anything is written.
    let overrides = Overrides { lenient: cli.lenient, ..Overrides::default() };
    let loaded = scene::build::load_pbrt(&cli.scene, &overrides)?;
    let mut converted = pbrt::read(&cli.scene, cli.lenient)?;
    let from = cli.scene.parent().unwrap_or(Path::new(""));
    let to = cli.output.parent().unwrap_or(Path::new(""));
    pbrt::rebase(&mut converted.desc, from, to);
    let text = pbrt::to_toml(&converted, &cli.scene)?;
    write_atomically(&cli.output, text.as_bytes())?;
    // The conversion's changes and what building found (meshes' normals
    // repaired, polygons fanned).
    for w in &loaded.scene.warnings {
        eprintln!("photon-render: warning: {w}");
    }
    if !cli.quiet {
        eprintln!("photon-render: note: wrote {}", cli.output.display());
    }
    Ok(())
}

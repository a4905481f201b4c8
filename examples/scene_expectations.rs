//! Regenerates tests/data/scene-means.csv, the expectation tests/scenes.rs
//! holds every shipped scene to: each scene rendered with its own
//! integrator and photon counts at the test's small size, once per seed
//! for seeds 1..=SEEDS, and the mean and the spread (sample standard
//! deviation across seeds) of the image's mean luminance with pixels
//! clamped at 1 (`metrics::clamped_mean_luminance`: lights count as 1).
//!
//! cargo run --release --example scene_expectations [SCENE.toml...]
//!
//! With scene file names, only those scenes' lines are rewritten (the
//! others are kept as they are).
//!
//! Run it after any change that should change what a scene looks like
//! (a scene file, a fix of an estimator's bias) and say why in the commit.

use photon_render::metrics::clamped_mean_luminance;
use photon_render::scene::{Overrides, load};
use std::fmt::Write as _;
use std::path::Path;

/// The test's image: small, few samples (see tests/scenes.rs).
pub const WIDTH: u32 = 24;
/// Height of the test's image.
pub const HEIGHT: u32 = 18;
/// Samples per pixel of the test's image.
pub const SPP: u32 = 4;
/// Seeds averaged for the expectation (the test renders seed 0).
const SEEDS: u64 = 16;

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut paths: Vec<_> = std::fs::read_dir(root.join("scenes"))
        .expect("scenes/")
        .map(|e| e.expect("scenes/ entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    paths.sort();
    let only: Vec<String> = std::env::args().skip(1).collect();
    let old = std::fs::read_to_string(root.join("tests/data/scene-means.csv")).unwrap_or_default();
    let mut csv = String::from("# scene,width,height,spp,seeds,mean_clamped_luminance,sd_across_seeds\n");
    csv += "# written by: cargo run --release --example scene_expectations\n";
    for path in &paths {
        let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        if !only.is_empty() && !only.contains(&name) {
            if let Some(line) = old.lines().find(|l| l.split(',').next() == Some(name.as_str())) {
                csv += line;
                csv.push('\n');
            }
            continue;
        }
        let means: Vec<f64> = (1..=SEEDS)
            .map(|seed| {
                let o = Overrides {
                    width: Some(WIDTH),
                    height: Some(HEIGHT),
                    spp: Some(SPP),
                    seed: Some(seed),
                    ..Overrides::default()
                };
                let loaded = load(path, &o).unwrap_or_else(|e| panic!("{e}"));
                let image = photon_render::render::render_scene(&loaded.scene, &loaded.settings)
                    .unwrap_or_else(|e| panic!("{e}"))
                    .image;
                clamped_mean_luminance(&image, 1.0)
            })
            .collect();
        let n = means.len() as f64;
        let mean = means.iter().sum::<f64>() / n;
        let sd = (means.iter().map(|m| (m - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
        eprintln!("{name}: mean {mean:.6}, sd {sd:.6}");
        let _ = writeln!(csv, "{name},{WIDTH},{HEIGHT},{SPP},{SEEDS},{mean:.8},{sd:.8}");
    }
    std::fs::write(root.join("tests/data/scene-means.csv"), csv).expect("write tests/data/scene-means.csv");
}

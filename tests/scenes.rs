//! Every shipped scene (scenes/) and every conformance scene
//! (../shared/scenes/) loads and renders a tiny image with finite pixels.

mod common;
use photon_render::scene::{Overrides, load};

#[test]
fn every_scene_loads_and_renders_tiny() {
    let mut count = 0;
    for dir in [common::root().join("scenes"), common::shared().join("scenes")] {
        let mut paths: Vec<_> = std::fs::read_dir(&dir)
            .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == "toml"))
            .collect();
        paths.sort();
        for path in paths {
            let o = Overrides { width: Some(12), height: Some(10), spp: Some(1), ..Overrides::default() };
            let scene = load(&path, &o).unwrap_or_else(|e| panic!("{e}"));
            let film = common::render(&scene, 2);
            assert!(film.pixels.iter().all(|p| p.is_finite() && p.min_element() >= 0.0), "{}", path.display());
            assert!(film.pixels.iter().any(|p| p.max_element() > 0.0), "{} renders black", path.display());
            count += 1;
        }
    }
    assert!(count >= 6, "found only {count} scenes");
}

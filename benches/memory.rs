//! Memory and phase times of the photon pass (not a criterion bench:
//! criterion cannot measure memory). For each photon count, a child
//! process runs the default photon pass of scenes/cornell-caustics.toml
//! (global and caustic maps, irradiance precomputed at one in four global
//! photons) and reports, per stored photon: the maps' bytes by their
//! layout, the growth of the resident set once the pass is done, and the
//! growth of the peak resident set (the pass's working memory); and the
//! seconds of tracing, tree building and irradiance precomputation.
//!
//! cargo bench --bench memory

use photon_render::photon::{PhotonPassOptions, photon_pass};
use photon_render::scene::{Overrides, load};
use std::path::Path;
use std::process::Command;

/// A field of /proc/self/status, in kB.
fn status_kb(field: &str) -> u64 {
    let text = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    text.lines()
        .find(|l| l.starts_with(field))
        .and_then(|l| l.split_whitespace().nth(1))
        .and_then(|v| v.parse().ok())
        .unwrap_or(0)
}

fn child(global: u64, caustic: u64) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/cornell-caustics.toml");
    let loaded = load(&path, &Overrides::default()).expect("scene");
    let (scene, settings) = (&loaded.scene, &loaded.settings);
    let (rss0, peak0) = (status_kb("VmRSS:"), status_kb("VmHWM:"));
    let start = std::time::Instant::now();
    let maps =
        photon_pass(scene, settings, global, caustic, PhotonPassOptions::for_settings(&settings.photons), &|_| {})
            .expect("pass");
    let seconds = start.elapsed().as_secs_f64();
    let (rss1, peak1) = (status_kb("VmRSS:"), status_kb("VmHWM:"));
    let stored = (maps.global.len() + maps.caustic.len()) as f64;
    let layout = (maps.global.bytes() + maps.caustic.bytes()) as f64;
    let cache = maps.irradiance.bytes() as f64;
    println!(
        "{global:>8} global + {caustic:>8} caustic emitted: {stored:>9.0} stored | maps {:.1} B/photon by layout, \
         irradiance cache {:.1} B/photon | resident +{:.1} B/photon, peak +{:.1} B/photon | pass {seconds:.2} s: \
         global tree {:.2} s, caustic tree {:.2} s, irradiance {:.2} s ({} points)",
        layout / stored,
        cache / stored,
        (rss1.saturating_sub(rss0) * 1024) as f64 / stored,
        (peak1.saturating_sub(peak0.max(rss0)) * 1024) as f64 / stored,
        maps.global.build_seconds,
        maps.caustic.build_seconds,
        maps.irradiance.build_seconds,
        maps.irradiance.len(),
    );
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if let Some(i) = args.iter().position(|a| a == "--child") {
        let n = |j: usize| args.get(i + j).and_then(|v| v.parse().ok()).unwrap_or(0);
        child(n(1), n(2));
        return;
    }
    if args.iter().any(|a| a == "--list") {
        return; // cargo bench --list
    }
    let exe = std::env::current_exe().expect("own path");
    for (global, caustic) in [(200_000u64, 1_000_000u64), (1_000_000, 5_000_000), (4_000_000, 20_000_000)] {
        let out = Command::new(&exe).args(["--child", &global.to_string(), &caustic.to_string()]).output();
        match out {
            Ok(o) => print!("{}", String::from_utf8_lossy(&o.stdout)),
            Err(e) => eprintln!("cannot run the child: {e}"),
        }
    }
}

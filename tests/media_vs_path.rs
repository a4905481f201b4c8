//! The photon integrator in media against the path tracer, on the shipped
//! media scenes (sphere-in-fog: thin fog, a volumetric caustic; smoke: a
//! density grid), 64 x 64, block by block (8 x 8 pixels).
//!
//! Ignored by default (minutes of photon passes); scripts/media-references.sh
//! renders the path-traced references (two independent halves, so their
//! noise is measured) into tests/data/ and runs it.
//!
//! The photon estimate is biased by its kernels, so its blocks cannot be
//! held to noise alone. The allowance is measured, not picked: the scene is
//! rendered at its photon counts n and at 4n; at a fixed k the squared
//! radii, and with them the leading bias, fall as 1 / n, so (4 P_4n - P_n)
//! / 3 is the extrapolated bias-free image and |P_n - P_4n| 4 / 3 the bias
//! of P_n. Each block of P_n must lie within z (the Bonferroni bound over
//! the blocks) times the combined noise (each image's from its own two
//! seeds) plus that bias; the report prints the mean block error.

mod common;
use common::z_bound;
use photon_render::imagefile;
use photon_render::metrics::block_means;
use photon_render::scene::{Overrides, load};

fn photon_blocks(name: &str, seed: u64, scale: u64) -> Vec<f64> {
    let path = common::shipped(&format!("{name}.toml"));
    let base = load(&path, &Overrides::default()).unwrap_or_else(|e| panic!("{e}"));
    let p = &base.settings.photons;
    let o = Overrides {
        width: Some(64),
        height: Some(64),
        seed: Some(seed),
        global_photons: Some(p.global * scale),
        caustic_photons: Some(p.caustic * scale),
        ..Overrides::default()
    };
    let mut loaded = load(&path, &o).unwrap_or_else(|e| panic!("{e}"));
    loaded.settings.photons.volume = p.volume * scale;
    loaded.settings.photons.volume_caustic = p.volume_caustic * scale;
    block_means(&common::render(&loaded, 2))
}

fn reference_blocks(name: &str, seed: u64) -> Vec<f64> {
    let file = common::root().join(format!("tests/data/{name}-path-64-{seed}.exr"));
    let image = imagefile::read(&file)
        .unwrap_or_else(|e| panic!("{e}: render the references with scripts/media-references.sh"));
    block_means(&image)
}

fn check(name: &str) {
    let (r1, r2) = (reference_blocks(name, 1), reference_blocks(name, 2));
    let (p1, p2) = (photon_blocks(name, 1, 1), photon_blocks(name, 2, 1));
    let q = photon_blocks(name, 3, 4);
    let n = r1.len();
    let z = z_bound(n);
    let mut errors = Vec::new();
    let mut failures = Vec::new();
    for i in 0..n {
        let reference = 0.5 * (r1[i] + r2[i]);
        let photon = 0.5 * (p1[i] + p2[i]);
        // Each mean of two has variance (a - b)^2 / 4.
        let noise = (((r1[i] - r2[i]).powi(2) + (p1[i] - p2[i]).powi(2)) / 4.0).sqrt();
        let bias = (photon - q[i]).abs() * 4.0 / 3.0;
        let error = (photon - reference).abs();
        errors.push(error / reference.max(1e-6));
        if error > z * noise + bias {
            failures.push(format!("block {i}: {photon:.5} vs {reference:.5} (noise {noise:.5}, bias {bias:.5})"));
        }
    }
    let mean_error = errors.iter().sum::<f64>() / n as f64;
    println!("{name}: mean 8x8 block error {:.2} % over {n} blocks", 100.0 * mean_error);
    assert!(failures.is_empty(), "{name}: {} blocks outside noise and bias:\n{}", failures.len(), failures.join("\n"));
}

#[test]
#[ignore = "minutes of photon passes; run by scripts/media-references.sh"]
fn sphere_in_fog_agrees_with_the_path_tracer() {
    check("sphere-in-fog");
}

#[test]
#[ignore = "minutes of photon passes; run by scripts/media-references.sh"]
fn smoke_agrees_with_the_path_tracer() {
    check("smoke");
}

//! The two-pass photon-map renderer measured against the path tracer:
//! cornell-box block by block, the same box with glossy (Cook-Torrance and
//! Ward) spheres, the caustic under cornell-caustics' glass sphere,
//! precomputed irradiance against full final gathering, and bit-identical
//! images at any thread count.

mod common;
use common::{render, z_bound};
use photon_render::film::Film;
use photon_render::scene::{Overrides, Scene, load};

fn shared_scene(name: &str, o: Overrides) -> Scene {
    load(&common::shared().join("scenes").join(name), &o).unwrap_or_else(|e| panic!("{e}"))
}

fn sized(w: u32, spp: u32, integrator: &str, seed: u64) -> Overrides {
    Overrides {
        width: Some(w),
        height: Some(w),
        spp: Some(spp),
        integrator: Some(integrator.into()),
        seed: Some(seed),
        ..Overrides::default()
    }
}

/// Luminance-like channel sum of each 8 x 8 block.
fn blocks(f: &Film) -> Vec<f64> {
    let mut v = Vec::new();
    for by in 0..f.height / 8 {
        for bx in 0..f.width / 8 {
            let m = f.block_mean(bx * 8, by * 8, bx * 8 + 8, by * 8 + 8);
            v.push(f64::from(m.x + m.y + m.z));
        }
    }
    v
}

/// Pooled relative noise of one image's 8 x 8 blocks, from two independent
/// renders `a` and `b` (var(a - b) = 2 sigma^2), over the blocks `lit`.
fn block_noise(a: &[f64], b: &[f64], reference: &[f64], lit: &[usize]) -> f64 {
    (lit.iter().map(|&i| ((a[i] - b[i]) / reference[i]).powi(2)).sum::<f64>() / (2.0 * lit.len() as f64)).sqrt()
}

/// Mean and worst relative block error of the photon map (the mean of two
/// independent renders) against the path tracer (likewise), over the
/// blocks that see a lit scene, and the bound a block may reach: both
/// means' own noise (measured from each pair's difference, Bonferroni over
/// the blocks) plus a bias budget of `bias`.
fn block_errors(photon: [&Film; 2], path: [&Film; 2], bias: f64) -> (f64, f64, f64) {
    let (pa, pb) = (blocks(photon[0]), blocks(photon[1]));
    let (a, b) = (blocks(path[0]), blocks(path[1]));
    let reference: Vec<f64> = a.iter().zip(&b).map(|(x, y)| 0.5 * (x + y)).collect();
    let pm: Vec<f64> = pa.iter().zip(&pb).map(|(x, y)| 0.5 * (x + y)).collect();
    // Blocks that see the room, not the black opening.
    let lit: Vec<usize> = (0..reference.len()).filter(|&i| reference[i] > 0.02).collect();
    let (path_sigma, photon_sigma) = (block_noise(&a, &b, &reference, &lit), block_noise(&pa, &pb, &reference, &lit));
    // Each mean of two has sigma / sqrt 2; the difference of the means adds
    // their variances.
    let diff_sigma = ((path_sigma.powi(2) + photon_sigma.powi(2)) / 2.0).sqrt();
    let rel: Vec<f64> = lit.iter().map(|&i| pm[i] / reference[i] - 1.0).collect();
    let mean_abs = rel.iter().map(|r| r.abs()).sum::<f64>() / rel.len() as f64;
    let worst = rel.iter().fold(0.0f64, |m, r| m.max(r.abs()));
    let bound = z_bound(lit.len()) * diff_sigma + bias;
    eprintln!(
        "{} lit blocks, block noise: path {path_sigma:.4}, photon {photon_sigma:.4}; \
         photon mean |error| {mean_abs:.4}, worst {worst:.4}, bound {bound:.4}",
        lit.len()
    );
    (mean_abs, worst, bound)
}

#[test]
fn cornell_box_matches_the_path_tracer() {
    let w = 64;
    // Two independent renders of each: their difference measures the noise.
    let photon_a = render(&shared_scene("cornell-box.toml", sized(w, 16, "photon", 0)), 2);
    let photon_b = render(&shared_scene("cornell-box.toml", sized(w, 16, "photon", 3)), 2);
    let path_a = render(&shared_scene("cornell-box.toml", sized(w, 512, "path", 1)), 2);
    let path_b = render(&shared_scene("cornell-box.toml", sized(w, 512, "path", 2)), 2);
    // Bias budget: the 2 % average, tripled for the blocks at the room's
    // corners, where the gather disc overhangs.
    let (mean_abs, worst, bound) = block_errors([&photon_a, &photon_b], [&path_a, &path_b], 0.06);
    // The bound: 2 % on average over blocks.
    assert!(mean_abs < 0.02, "mean block error {mean_abs}");
    assert!(worst < bound, "worst block {worst} vs bound {bound}");
}

/// cornell-caustics with its spheres made glossy: a rough Cook-Torrance
/// sphere (estimated from the maps with its full BRDF) and a sharp
/// anisotropic Ward sphere (traced, with shadow rays).
fn glossy_cornell(integrator: &str, spp: u32, seed: u64) -> Scene {
    let text = std::fs::read_to_string(common::shared().join("scenes/cornell-caustics.toml")).unwrap();
    let text = text
        .replace(
            "type = \"mirror\"\nreflectance = [1, 1, 1]",
            "type = \"cook-torrance\"\nalbedo = [0.2, 0.25, 0.6]\nspecular = [1, 1, 1]\nroughness = 0.3",
        )
        .replace(
            "type = \"dielectric\"\nior = 1.5",
            "type = \"ward\"\nalbedo = [0.5, 0.35, 0.1]\nspecular = [0.4, 0.4, 0.4]\nalpha_x = 0.04\nalpha_y = 0.08\ntangent = [0, 1, 0]",
        )
        .replace("integrator = \"photon\"", &format!("integrator = \"{integrator}\""))
        .replace("spp = 16", &format!("spp = {spp}\nseed = {seed}"))
        .replace("width = 256", "width = 64")
        .replace("height = 256", "height = 64");
    assert!(text.contains("cook-torrance") && text.contains("ward"));
    common::scene(&text)
}

#[test]
fn glossy_cornell_box_matches_the_path_tracer() {
    let photon_a = render(&glossy_cornell("photon", 16, 0), 2);
    let photon_b = render(&glossy_cornell("photon", 16, 3), 2);
    let path_a = render(&glossy_cornell("path", 512, 1), 2);
    let path_b = render(&glossy_cornell("path", 512, 2), 2);
    // The same bias budget as the plain box.
    let (mean_abs, worst, bound) = block_errors([&photon_a, &photon_b], [&path_a, &path_b], 0.06);
    // The bound: 3 % on average over blocks.
    assert!(mean_abs < 0.03, "mean block error {mean_abs}");
    assert!(worst < bound, "worst block {worst} vs bound {bound}");
}

/// cornell-caustics with the camera moved close to the caustic the glass
/// sphere focuses on the floor (around (0.53, -1, 0.30)).
fn caustic_closeup(integrator: &str, spp: u32, seed: u64) -> Scene {
    let text = std::fs::read_to_string(common::shared().join("scenes/cornell-caustics.toml")).unwrap();
    let text = text
        .replace("position = [0, 0, 3.9]", "position = [0.53, -0.2, 0.9]")
        .replace("look_at = [0, 0, 0]", "look_at = [0.53, -1, 0.3]")
        .replace("fov = 39.3077", "fov = 20")
        .replace("integrator = \"photon\"", &format!("integrator = \"{integrator}\""))
        .replace("spp = 16", &format!("spp = {spp}\nseed = {seed}"))
        .replace("width = 256", "width = 32")
        .replace("height = 256", "height = 32");
    common::scene(&text)
}

#[test]
fn caustic_matches_the_path_tracer() {
    let photon = render(&caustic_closeup("photon", 16, 0), 2);
    let path = render(&caustic_closeup("path", 4096, 1), 2);
    // The caustic: the pixels the path tracer sees brighter than twice the
    // median of the view (the surrounding shadowed floor).
    let mut sorted: Vec<f32> = path.pixels.iter().map(|p| p.x + p.y + p.z).collect();
    sorted.sort_by(f32::total_cmp);
    let median = sorted[sorted.len() / 2];
    let region: Vec<usize> = (0..path.pixels.len())
        .filter(|&i| {
            let p = path.pixels[i];
            p.x + p.y + p.z > 2.0 * median
        })
        .collect();
    let sum = |f: &Film| region.iter().map(|&i| f64::from(f.pixels[i].x + f.pixels[i].y + f.pixels[i].z)).sum::<f64>();
    let (pm, pt) = (sum(&photon), sum(&path));
    eprintln!("caustic: {} pixels, photon {pm:.4}, path {pt:.4}, ratio {:.4}", region.len(), pm / pt);
    assert!(region.len() > 20, "the close-up shows the caustic");
    assert!((pm / pt - 1.0).abs() < 0.05, "caustic mean: photon {pm} vs path {pt}");
}

#[test]
fn precomputed_irradiance_barely_changes_the_image() {
    let text = std::fs::read_to_string(common::shared().join("scenes/cornell-box.toml")).unwrap();
    let small = text.replace("width = 256", "width = 64").replace("height = 256", "height = 64");
    let with = render(&common::scene(&small), 2);
    let without = render(
        &common::scene(
            &small.replace("final_gather_rays = 16", "final_gather_rays = 16\nprecompute_irradiance = false"),
        ),
        2,
    );
    let (a, b) = (blocks(&with), blocks(&without));
    let lit: Vec<usize> = (0..a.len()).filter(|&i| b[i] > 0.02).collect();
    let mean_abs = lit.iter().map(|&i| (a[i] / b[i] - 1.0).abs()).sum::<f64>() / lit.len() as f64;
    eprintln!("precomputed irradiance: mean block change {mean_abs:.4}");
    assert!(mean_abs < 0.02, "mean block change {mean_abs}");
}

#[test]
fn photon_images_are_identical_at_any_thread_count() {
    let s = shared_scene(
        "cornell-caustics.toml",
        Overrides {
            width: Some(40),
            height: Some(32),
            spp: Some(2),
            global_photons: Some(20_000),
            caustic_photons: Some(50_000),
            ..Overrides::default()
        },
    );
    let (a, b) = (render(&s, 1), render(&s, 2));
    assert!(
        a.pixels.iter().zip(&b.pixels).all(|(x, y)| x.to_array().map(f32::to_bits) == y.to_array().map(f32::to_bits))
    );
}

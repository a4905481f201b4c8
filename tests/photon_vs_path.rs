//! The two-pass photon-map renderer measured against the path tracer:
//! cornell-box block by block, the same box with glossy (Cook-Torrance and
//! Ward) spheres, the caustic under cornell-caustics' glass sphere,
//! precomputed irradiance against full final gathering, and bit-identical
//! images at any thread count.
//!
//! A photon map is biased by its gather radius, so it cannot be compared
//! with the unbiased path tracer within noise alone. At a fixed k the
//! squared radius, and with it the leading term of the bias, falls as
//! 1 / n with the photons n, so two renders at n and 4n photons give the
//! bias-free extrapolation X = (4 P_4n - P_n) / 3 (Richardson), up to
//! terms in 1 / n^2. X must agree with the path tracer within the noise of
//! both, measured from independent renders (two seeds each; the squared
//! difference of two renders is twice their variance), pooled over the
//! values or the value's own where that is larger. What the
//! extrapolation removes, P_n - X, is the bias of the default settings,
//! reported and bounded on average.

mod common;
use common::{render, z_bound};
use photon_render::metrics::block_means;
use photon_render::raster::Image;
use photon_render::scene::{Loaded, Overrides, load};

fn shipped_scene(name: &str, o: Overrides) -> Loaded {
    load(&common::shipped(name), &o).unwrap_or_else(|e| panic!("{e}"))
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

/// Two independent renders of one configuration, reduced to the values
/// compared (block means, or one region's mean).
struct Pair {
    a: Vec<f64>,
    b: Vec<f64>,
}

impl Pair {
    fn new(a: Vec<f64>, b: Vec<f64>) -> Self {
        Pair { a, b }
    }

    fn mean(&self, i: usize) -> f64 {
        0.5 * (self.a[i] + self.b[i])
    }

    /// Relative variance of the mean of the pair at value `i`, relative to
    /// `reference`, from this value's own pair: var(a - b) = 2 sigma^2, and
    /// the mean of two has sigma^2 / 2. One degree of freedom only.
    fn own_rel_var_of_mean(&self, i: usize, reference: &[f64]) -> f64 {
        ((self.a[i] - self.b[i]) / reference[i]).powi(2) / 4.0
    }

    /// The same pooled over `which`: many degrees of freedom, but the
    /// average of values whose noise differs (a block seeing a glossy
    /// highlight is far noisier than one on a wall).
    fn rel_var_of_mean(&self, which: &[usize], reference: &[f64]) -> f64 {
        which.iter().map(|&i| self.own_rel_var_of_mean(i, reference)).sum::<f64>() / which.len() as f64
    }

    /// The variance a value is tested with: the pooled one, or the value's
    /// own where that is larger. The pooled variance alone understates a
    /// noisy value's and fails it for noise; its own alone is often far
    /// too small by chance (one degree of freedom). The larger of the two
    /// can only widen a bound, never tighten it below the pooled one.
    fn test_rel_var(&self, i: usize, pooled: f64, reference: &[f64]) -> f64 {
        pooled.max(self.own_rel_var_of_mean(i, reference))
    }
}

/// The outcome of a Richardson comparison.
struct Comparison {
    /// Mean |P_n / R - 1| over the compared values: the defaults' error.
    mean_error: f64,
    /// Mean |X / R - 1|.
    mean_extrapolated_error: f64,
    /// |X / R - 1| of the value furthest outside its own noise (largest
    /// error over standard deviation), and the bound it must stay under.
    worst: f64,
    bound: f64,
}

/// Compare photon renders at n and 4n photons (`p1`, `p4`) with path
/// renders (`path`) over the values `which` (see the module doc).
fn richardson(p1: &Pair, p4: &Pair, path: &Pair, which: &[usize]) -> Comparison {
    let reference: Vec<f64> = (0..path.a.len()).map(|i| path.mean(i)).collect();
    let (v1, v4, vr) = (
        p1.rel_var_of_mean(which, &reference),
        p4.rel_var_of_mean(which, &reference),
        path.rel_var_of_mean(which, &reference),
    );
    // var((4 P4 - P1) / 3) = (16 var P4 + var P1) / 9, plus the reference's.
    let z = z_bound(which.len());
    let (mut err, mut xerr) = (0.0, 0.0);
    let (mut worst, mut worst_at, mut bound, mut worst_ratio) = (0.0, 0, 0.0, -1.0);
    for &i in which {
        let x = (4.0 * p4.mean(i) - p1.mean(i)) / 3.0;
        err += (p1.mean(i) / reference[i] - 1.0).abs();
        let e = (x / reference[i] - 1.0).abs();
        xerr += e;
        let sigma = ((16.0 * p4.test_rel_var(i, v4, &reference) + p1.test_rel_var(i, v1, &reference)) / 9.0
            + path.test_rel_var(i, vr, &reference))
        .sqrt();
        // The value furthest outside its own bound is the one reported.
        if e / sigma > worst_ratio {
            (worst, worst_at, bound, worst_ratio) = (e, i, z * sigma, e / sigma);
        }
    }
    let i = worst_at;
    eprintln!(
        "worst value {i}: photon n {:.5} {:.5}, 4n {:.5} {:.5}, path {:.5} {:.5}",
        p1.a[i], p1.b[i], p4.a[i], p4.b[i], path.a[i], path.b[i]
    );
    let n = which.len() as f64;
    let c = Comparison { mean_error: err / n, mean_extrapolated_error: xerr / n, worst, bound };
    eprintln!(
        "{} values; noise of the mean of two: photon n {:.4}, 4n {:.4}, path {:.4}; defaults' mean error {:.4}, \
         extrapolated mean {:.4}, worst {:.4} (bound {:.4})",
        which.len(),
        v1.sqrt(),
        v4.sqrt(),
        vr.sqrt(),
        c.mean_error,
        c.mean_extrapolated_error,
        c.worst,
        c.bound
    );
    c
}

/// The blocks that see the lit room (reference mean above 1 % of the
/// image's), as metrics::compare counts them.
fn lit_blocks(path: &Pair) -> Vec<usize> {
    let mean = path.a.iter().sum::<f64>() / path.a.len() as f64;
    (0..path.a.len()).filter(|&i| path.mean(i) > 0.01 * mean).collect()
}

fn blocks_of(f: &Image) -> Vec<f64> {
    block_means(f)
}

#[test]
fn cornell_box_converges_to_the_path_tracer() {
    let w = 64;
    let photons = |n: u64, seed: u64| {
        let o = Overrides { global_photons: Some(n), ..sized(w, 16, "photon", seed) };
        blocks_of(&render(&shipped_scene("cornell-box.toml", o), 2))
    };
    let path = |seed| blocks_of(&render(&shipped_scene("cornell-box.toml", sized(w, 512, "path", seed)), 2));
    let n = 200_000; // the scene's default
    let p1 = Pair::new(photons(n, 0), photons(n, 3));
    let p4 = Pair::new(photons(4 * n, 5), photons(4 * n, 6));
    let reference = Pair::new(path(1), path(2));
    let c = richardson(&p1, &p4, &reference, &lit_blocks(&reference));
    assert!(c.worst < c.bound, "worst extrapolated block {} vs bound {}", c.worst, c.bound);
    // The defaults' accuracy, as the README states it: under 2 % mean
    // block error at 64^2 and 16 spp.
    assert!(c.mean_error < 0.02, "mean block error {}", c.mean_error);
}

/// cornell-caustics with its spheres made glossy: a rough Cook-Torrance
/// sphere (estimated from the maps with its full BRDF) and a sharp
/// anisotropic Ward sphere (traced, with shadow rays).
fn glossy_cornell(integrator: &str, spp: u32, seed: u64, photons: u64) -> Loaded {
    let text = std::fs::read_to_string(common::shipped("cornell-caustics.toml")).unwrap();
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
        .replace("global = 200000", &format!("global = {photons}"))
        .replace("width = 256", "width = 64")
        .replace("height = 256", "height = 64");
    assert!(text.contains("cook-torrance") && text.contains("ward") && text.contains(&format!("global = {photons}")));
    common::scene(&text)
}

#[test]
fn glossy_cornell_box_converges_to_the_path_tracer() {
    let n = 200_000;
    let photons = |n, seed| blocks_of(&render(&glossy_cornell("photon", 16, seed, n), 2));
    let path = |seed| blocks_of(&render(&glossy_cornell("path", 512, seed, n), 2));
    let p1 = Pair::new(photons(n, 0), photons(n, 3));
    let p4 = Pair::new(photons(4 * n, 5), photons(4 * n, 6));
    let reference = Pair::new(path(1), path(2));
    let c = richardson(&p1, &p4, &reference, &lit_blocks(&reference));
    assert!(c.worst < c.bound, "worst extrapolated block {} vs bound {}", c.worst, c.bound);
    assert!(c.mean_error < 0.03, "mean block error {}", c.mean_error);
}

/// cornell-caustics with the camera moved close to the caustic the glass
/// sphere focuses on the floor (around (0.53, -1, 0.30)).
fn caustic_closeup(integrator: &str, spp: u32, seed: u64, caustic: u64) -> Loaded {
    let text = std::fs::read_to_string(common::shipped("cornell-caustics.toml")).unwrap();
    let text = text
        .replace("position = [0, 0, 3.9]", "position = [0.53, -0.2, 0.9]")
        .replace("look_at = [0, 0, 0]", "look_at = [0.53, -1, 0.3]")
        .replace("fov = 39.3077", "fov = 20")
        .replace("integrator = \"photon\"", &format!("integrator = \"{integrator}\""))
        .replace("spp = 16", &format!("spp = {spp}\nseed = {seed}"))
        .replace("caustic = 1000000", &format!("caustic = {caustic}"))
        .replace("width = 256", "width = 32")
        .replace("height = 256", "height = 32");
    assert!(text.contains(&format!("caustic = {caustic}")));
    common::scene(&text)
}

fn channel_sum(f: &Image, region: &[usize]) -> f64 {
    region.iter().map(|&i| f64::from(f.pixels[i].x + f.pixels[i].y + f.pixels[i].z)).sum()
}

#[test]
fn caustic_converges_to_the_path_tracer() {
    let path_a = render(&caustic_closeup("path", 4096, 1, 0), 2);
    let path_b = render(&caustic_closeup("path", 4096, 2, 0), 2);
    // The caustic: the pixels the path tracer sees brighter than twice the
    // median of the view (the surrounding shadowed floor).
    let mean: Vec<f32> = path_a.pixels.iter().zip(&path_b.pixels).map(|(a, b)| 0.5 * (a + b).element_sum()).collect();
    let mut sorted = mean.clone();
    sorted.sort_by(f32::total_cmp);
    let median = sorted[sorted.len() / 2];
    let region: Vec<usize> = (0..mean.len()).filter(|&i| mean[i] > 2.0 * median).collect();
    assert!(region.len() > 20, "the close-up shows the caustic ({} pixels)", region.len());
    let photon = |n, seed| vec![channel_sum(&render(&caustic_closeup("photon", 16, seed, n), 2), &region)];
    let n = 1_000_000; // the scene's default
    let p1 = Pair::new(photon(n, 0), photon(n, 3));
    let p4 = Pair::new(photon(4 * n, 5), photon(4 * n, 6));
    let reference = Pair::new(vec![channel_sum(&path_a, &region)], vec![channel_sum(&path_b, &region)]);
    // One value, so its noise is the pair's alone (no pooling): a crude
    // estimate from one difference, which is why z_bound is taken as for
    // 20 comparisons (a Student-t with one degree of freedom has far
    // heavier tails than the normal; 20 makes the normal bound 5.4 sigma).
    let c = richardson(&p1, &p4, &reference, &[0]);
    let bound = c.bound / z_bound(1) * z_bound(20);
    assert!(c.worst < bound, "caustic mean, extrapolated: error {} vs bound {bound}", c.worst);
}

#[test]
fn precomputed_irradiance_changes_the_image_by_less_than_its_noise() {
    // The same render (same seed: the same photons, the same gather rays)
    // with and without the precomputed irradiance differs only in what
    // final-gather rays read at their hits: the nearest precomputed point's
    // irradiance instead of a full estimate there. Two seeds give two such
    // differences; over blocks, their mean must be within the noise of
    // the mean (z sigma, sigma from the spread of the differences), which
    // a systematic change of the image would not be.
    let text = std::fs::read_to_string(common::shipped("cornell-box.toml")).unwrap();
    let small = text.replace("width = 256", "width = 64").replace("height = 256", "height = 64");
    let with_seed = |seed: u64, precompute: bool, global: u64| {
        let t = small.replace(
            "final_gather_rays = 16",
            &format!("final_gather_rays = 16\nprecompute_irradiance = {precompute}"),
        );
        let t = t
            .replace("max_depth = 64", &format!("max_depth = 64\nseed = {seed}"))
            .replace("global = 200000", &format!("global = {global}"));
        blocks_of(&render(&common::scene(&t), 2))
    };
    let g = 200_000; // the scene's default
    let diffs: Vec<Vec<f64>> = (0..4)
        .map(|seed| {
            let (a, b) = (with_seed(seed, true, g), with_seed(seed, false, g));
            a.iter().zip(&b).map(|(x, y)| x / y - 1.0).collect()
        })
        .collect();
    let reference = with_seed(9, false, g);
    let mean_ref = reference.iter().sum::<f64>() / reference.len() as f64;
    let lit: Vec<usize> = (0..reference.len()).filter(|&i| reference[i] > 0.01 * mean_ref).collect();
    // Per seed, the mean relative change over the lit blocks.
    let means: Vec<f64> = diffs.iter().map(|d| lit.iter().map(|&i| d[i]).sum::<f64>() / lit.len() as f64).collect();
    let (m, sd) = common::mean_std(&means);
    let se = sd / (means.len() as f64).sqrt();
    eprintln!("precomputed irradiance: mean block change {m:.5} per seed {means:?} (standard error {se:.5})");
    // Four seeds: a t distribution with 3 degrees of freedom, whose
    // two-sided 1e-4 quantile is 28.0.
    assert!(m.abs() < 28.0 * se, "mean block change {m} vs its standard error {se}");
}

#[test]
fn photon_images_are_identical_at_any_thread_count() {
    let s = shipped_scene(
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

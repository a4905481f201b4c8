//! Photon maps against closed forms: the radiance estimate at points under
//! a point light and a directional light, the white furnace, flux
//! conservation of the photon pass, consistency as photons grow, and the
//! projection maps' unbiasedness. Tolerances come from the estimator's noise
//! (about 1/sqrt(k) per estimate) and from its bias (which shrinks as
//! photons grow); each comment says how.

mod common;
use common::{mean_std, scene, z_bound};
use photon_render::color::{Rgb, luminance};
use photon_render::math::Vec3;
use photon_render::photon::{EstimateParams, PhotonMaps, PhotonPassOptions, photon_pass};
use photon_render::scene::{Filter, Scene};
use std::f64::consts::PI;

fn maps(s: &Scene, global: u64, caustic: u64, options: PhotonPassOptions) -> PhotonMaps {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
    pool.install(|| photon_pass(s, global, caustic, options, &|_| {}))
}

/// A 20 x 20 diffuse quad at z = 0 (albedo 0.5) under a point light at
/// height `h`; nothing else, so every photon's first hit is on the quad and
/// later bounces escape.
fn point_light_scene(h: f32, k: u32) -> Scene {
    scene(&format!(
        r#"
[render]
width = 32
height = 32
spp = 4
max_depth = 5
[camera]
position = [0, 0, 3]
look_at = [0, 0, 0]
fov = 30
[photons]
gather = "direct"
k = {k}
max_radius = 1.0
[materials.m]
type = "diffuse"
albedo = [0.5, 0.5, 0.5]
[[shapes]]
type = "quad"
origin = [-10, -10, 0]
edge_u = [20, 0, 0]
edge_v = [0, 20, 0]
material = "m"
[[lights]]
type = "point"
position = [0, 0, {h}]
intensity = [1, 1, 1]
"#
    ))
}

/// Exact reflected radiance of the quad under the point light of intensity 1.
fn point_light_exact(h: f64, x: f64, y: f64) -> f64 {
    let d2 = x * x + y * y + h * h;
    0.5 / PI * h / d2.sqrt() / d2
}

/// Radiance estimates of the global map at `points` (diffuse quad, normal +z).
fn estimates(s: &Scene, m: &PhotonMaps, points: &[(f32, f32)], filter: Filter, disc: bool) -> Vec<f64> {
    let params = EstimateParams { k: s.photons.k as usize, max_radius: s.photons.max_radius, filter, disc };
    let mut scratch = Vec::new();
    let albedo_over_pi = 0.5 / std::f32::consts::PI;
    points
        .iter()
        .map(|&(x, y)| {
            let e =
                m.global.estimate(Vec3::new(x, y, 0.0), Vec3::Z, &params, &mut scratch, |_| Rgb::splat(albedo_over_pi));
            f64::from(e.y)
        })
        .collect()
}

/// Points on a grid of `n` x `n` over [-a, a]^2.
fn grid(n: usize, a: f32) -> Vec<(f32, f32)> {
    (0..n * n)
        .map(|i| (-a + 2.0 * a * ((i % n) as f32 + 0.5) / n as f32, -a + 2.0 * a * ((i / n) as f32 + 0.5) / n as f32))
        .collect()
}

#[test]
fn point_light_estimate_is_accurate() {
    let h = 1.0;
    let s = point_light_scene(h, 100);
    let m = maps(&s, 1_000_000, 0, PhotonPassOptions::default());
    // 400 points over [-1.2, 1.2]^2: 0.12 apart, more than two gather radii
    // (r ~ 0.04 here), so their errors are nearly independent.
    let pts = grid(20, 1.2);
    let est = estimates(&s, &m, &pts, Filter::None, true);
    let rel: Vec<f64> =
        est.iter().zip(&pts).map(|(e, &(x, y))| e / point_light_exact(h.into(), x.into(), y.into()) - 1.0).collect();
    let (bias, spread) = mean_std(&rel);
    // Bias: below 2 %, as the issue asks; the mean of 400 errors of spread
    // ~0.1 has a standard error of 0.5 %, so noise cannot hide a 2 % bias.
    assert!(bias.abs() < 0.02, "bias {bias}");
    // Spread: the box estimate counts k - 1 = 99 photons, Poisson-like:
    // relative std 1/sqrt(k - 2) ~ 0.101. The sample std of 400 values has a
    // relative standard error of 1/sqrt(800) = 3.5 %; allow 5 sigma.
    let expect = 1.0 / 98f64.sqrt();
    assert!((spread / expect - 1.0).abs() < 5.0 * (1.0 / 800f64).sqrt(), "spread {spread} vs {expect}");
}

#[test]
fn point_light_image_blocks_agree() {
    let h = 1.0;
    let s = point_light_scene(h, 100);
    let m = maps(&s, 1_000_000, 0, PhotonPassOptions::default());
    let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
    let film = pool.install(|| photon_render::render::render(&s, &m, &|_| {})).unwrap().film;
    // The camera sees [-0.80, 0.80]^2 of the quad (h 3, fov 30).
    let half = 3.0 * (15f64.to_radians()).tan();
    let px = 2.0 * half / 32.0;
    for by in 0..4 {
        for bx in 0..4 {
            let got = f64::from(film.block_mean(bx * 8, by * 8, bx * 8 + 8, by * 8 + 8).y);
            // Exact block average by a fine midpoint rule.
            let mut exact = 0.0;
            for j in 0..64 {
                for i in 0..64 {
                    let x = -half + px * (f64::from(bx * 8) + (f64::from(i) + 0.5) / 8.0);
                    let y = half - px * (f64::from(by * 8) + (f64::from(j) + 0.5) / 8.0);
                    exact += point_light_exact(h.into(), x, y) / 4096.0;
                }
            }
            // A block spans 0.4 x 0.4 units, about 50 gather areas: its mean
            // has noise ~0.1/sqrt(50) = 1.4 %; the issue's 3 % bound is 2 sigma
            // plus the < 1 % bias found above.
            assert!((got / exact - 1.0).abs() < 0.03, "block ({bx},{by}): {got} vs {exact}");
        }
    }
}

#[test]
fn more_photons_lower_the_bias_at_fixed_k() {
    // Under a point light at height h the irradiance peaks at the foot; the
    // estimate averages it over the gather disc, biasing it low by
    // 1 - (2 h^2 / r^2)(1 - h / sqrt(h^2 + r^2)), and r / h = sqrt(4 k / n)
    // whatever h. With k = 400: 8000 photons give r / h ~ 0.45 and a -13 %
    // bias; 32000 halve r and give -3.5 %. The noise stays at 1/sqrt(k) = 5 %
    // a point (k is fixed), ~2 % over the 25 points near the foot: far
    // below the 9 % drop in bias.
    let h = 0.3;
    let s = point_light_scene(h as f32, 400);
    let pts = grid(5, 0.09);
    let error = |n: u64| {
        let m = maps(&s, n, 0, PhotonPassOptions::default());
        let est = estimates(&s, &m, &pts, Filter::None, true);
        let rel: Vec<f64> =
            est.iter().zip(&pts).map(|(e, &(x, y))| e / point_light_exact(h, x.into(), y.into()) - 1.0).collect();
        mean_std(&rel).0.abs()
    };
    let (coarse, fine) = (error(8_000), error(32_000));
    assert!(coarse > 0.08, "the coarse map should show the blur bias: {coarse}");
    assert!(fine < coarse, "4x photons: |bias| {coarse} -> {fine}");
}

/// A floor (z = 0, 4 x 4) meeting a wall (x = 2) along its edge, both lit
/// by a directional light at 45 degrees (irradiance E = 1 on a surface
/// facing it, so E cos 45 on each). `max_depth = 0` keeps only the photons'
/// first hits, so the floor's answer is direct light alone.
fn corner_scene() -> Scene {
    scene(
        r#"
[render]
max_depth = 0
width = 8
height = 8
[camera]
position = [0, -5, 3]
look_at = [0, 0, 0]
[photons]
k = 100
max_radius = 0.5
[materials.m]
type = "diffuse"
albedo = [0.5, 0.5, 0.5]
[[shapes]]
type = "quad"
origin = [-2, -2, 0]
edge_u = [4, 0, 0]
edge_v = [0, 4, 0]
material = "m"
[[shapes]]
type = "quad"
origin = [2, -2, 0]
edge_u = [0, 4, 0]
edge_v = [0, 0, 4]
material = "m"
[[lights]]
type = "directional"
direction = [1, 0, -1]
irradiance = [1, 1, 1]
"#,
    )
}

#[test]
fn directional_light_is_uniform_and_the_disc_cuts_corner_leaks() {
    let s = corner_scene();
    let m = maps(&s, 400_000, 0, PhotonPassOptions::default());
    let exact = 0.5 / PI * std::f64::consts::FRAC_1_SQRT_2;
    // Interior of the floor, away from every border by > 2 gather radii.
    let inner = grid(12, 1.5);
    let est = estimates(&s, &m, &inner, Filter::None, true);
    let rel: Vec<f64> = est.iter().map(|e| e / exact - 1.0).collect();
    let (bias, spread) = mean_std(&rel);
    // Uniform irradiance: no blur bias; the mean of 144 estimates of spread
    // ~0.1 has standard error 0.8 %: 5 sigma.
    assert!(bias.abs() < 5.0 * spread / 12.0, "interior bias {bias} (spread {spread})");
    // Along the corner (within one gather radius of the wall), the sphere
    // gathers the wall's photons, which arrive from the wall's side: those
    // are rejected by the direction test only if behind the floor, so the
    // wall leaks in; the disc rejects them.
    let near_wall: Vec<(f32, f32)> =
        (0..40).map(|i| (1.99 - 0.002 * (i % 4) as f32, -1.5 + 0.075 * (i / 4) as f32)).collect();
    let err = |disc| {
        let e = estimates(&s, &m, &near_wall, Filter::None, disc);
        e.iter().map(|v| (v / exact - 1.0).abs()).sum::<f64>() / e.len() as f64
    };
    let (sphere, disc) = (err(false), err(true));
    assert!(disc < sphere, "corner error: sphere {sphere}, disc {disc}");
}

/// A closed box whose six faces all emit Le and reflect with albedo rho.
fn furnace(rho: f64, le: f64, extra: &str) -> Scene {
    let faces = common::furnace_faces(le);
    scene(&format!(
        r#"
[render]
width = 16
height = 16
spp = 1
max_depth = 60
[camera]
position = [0.1, 0.2, 0.3]
look_at = [1, 0.5, -1]
fov = 90
[photons]
gather = "direct"
global = 300000
k = 200
{extra}
[materials.m]
type = "diffuse"
albedo = [{rho}, {rho}, {rho}]
{faces}"#
    ))
}

#[test]
fn furnace_box_by_photons() {
    let (rho, le) = (0.5, 0.5);
    let s = furnace(rho, le, "");
    let m = maps(&s, s.photons.global, 0, PhotonPassOptions::default());
    let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
    let film = pool.install(|| photon_render::render::render(&s, &m, &|_| {})).unwrap().film;
    let exact = le / (1.0 - rho);
    let v: Vec<f64> = film.pixels.iter().map(|p| f64::from(p.y)).collect();
    let (mean, sd) = mean_std(&v);
    // Each pixel is Le plus one estimate of spread ~ 1/sqrt(k) of its
    // reflected part; estimates share photons across neighbouring pixels, so
    // take the standard error from only the 16 independent 4 x 4 blocks'
    // worth: sd / 4, and 5 sigma. Corners and edges of the box underestimate
    // (the disc overhangs the face), which the tolerance must also allow:
    // the affected area is within r of an edge, here under 10 % of the view,
    // losing at most half the reflected part there.
    let edge_bias = 0.1 * 0.5 * (exact - le);
    assert!((mean - exact).abs() < 5.0 * sd / 4.0 + edge_bias, "mean {mean} vs {exact} (sd {sd})");
}

#[test]
fn photon_flux_is_conserved() {
    let (rho, le) = (0.5f64, 0.5f64);
    let s = furnace(rho, le, "");
    let n = 200_000u64;
    let m = maps(&s, n, 0, PhotonPassOptions::default());
    // Emitted: pi Le A over six faces of area 4.
    let emitted = PI * le * 24.0;
    let first: f64 =
        m.global.photons().iter().filter(|p| p.bounces() == 0).map(|p| f64::from(luminance(p.flux()))).sum();
    // In a closed box every photon lands: the sum is exact but for RGBE
    // dithering, whose relative noise per photon is < 1/128 (std < 1/256):
    // over n photons, < 1/(256 sqrt(n)); 5 sigma.
    let tol = 5.0 / (256.0 * (n as f64).sqrt());
    assert!((first / emitted - 1.0).abs() < tol, "first hits {first} vs emitted {emitted}");
    // All stored photons: Phi (1 + rho + rho^2 + ...) = Phi / (1 - rho),
    // truncated at 61 events (negligible). Russian roulette with survival
    // rho makes each photon's stored count geometric, of variance
    // rho / (1 - rho)^2: the total's relative standard error is sqrt(rho / n).
    let total: f64 = m.global.photons().iter().map(|p| f64::from(luminance(p.flux()))).sum();
    let expect = emitted / (1.0 - rho);
    let se = (rho / n as f64).sqrt();
    assert!((total / expect - 1.0).abs() < z_bound(1) * se, "stored {total} vs {expect} (se {se})");
}

#[test]
fn projection_maps_keep_the_caustic_flux() {
    let s = photon_render::scene::load(&common::shared().join("scenes/cornell-caustics.toml"), &Default::default())
        .unwrap();
    let flux = |projection_maps: bool, n: u64| {
        let m = maps(&s, 0, n, PhotonPassOptions { projection_maps, ..PhotonPassOptions::default() });
        let per: Vec<f64> = m.caustic.photons().iter().map(|p| f64::from(luminance(p.flux()))).collect();
        (per.iter().sum::<f64>(), per.len(), m.caustic.photons().len())
    };
    let (aimed, aimed_count, _) = flux(true, 200_000);
    let (blind, blind_count, _) = flux(false, 1_000_000);
    // Both are unbiased estimates of the total L S+ D flux; each is a sum of
    // n iid photon contributions, so its relative standard error is about
    // 1 / sqrt(count of photons stored) times the spread of their powers
    // (photon powers vary little here: allow a factor of 2).
    let se = 2.0 * ((1.0 / aimed_count as f64) + (1.0 / blind_count as f64)).sqrt();
    assert!((aimed / blind - 1.0).abs() < 5.0 * se, "aimed {aimed} vs blind {blind} (se {se})");
    // And aiming pays: 5x fewer photons emitted, more stored.
    assert!(aimed_count > blind_count / 2, "{aimed_count} aimed vs {blind_count} blind");
}

#[test]
fn photon_maps_are_identical_at_any_thread_count() {
    let s = photon_render::scene::load(&common::shared().join("scenes/cornell-caustics.toml"), &Default::default())
        .unwrap();
    let run = |threads| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| photon_pass(&s, 20_000, 50_000, PhotonPassOptions::default(), &|_| {}))
    };
    let (a, b) = (run(1), run(2));
    assert_eq!(a.global.photons(), b.global.photons());
    assert_eq!(a.caustic.photons(), b.caustic.photons());
    assert!(!a.caustic.is_empty() && !a.global.is_empty());
}

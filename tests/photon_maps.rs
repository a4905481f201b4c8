//! Photon maps against closed forms: the radiance estimate at points under
//! a point light and a directional light, the white furnace, flux
//! conservation of the photon pass, consistency as photons grow, and the
//! projection maps' unbiasedness. Tolerances come from the estimator's noise
//! (about 1/sqrt(k) per estimate) and from its bias (which shrinks as
//! photons grow); each comment says how.

mod common;
use common::{mean_std, scene, z_bound};
use photon_render::color::{Rgb, luminance};
use photon_render::integrator::photon::PhotonIntegrator;
use photon_render::integrator::{Integrator, Quiet};
use photon_render::math::Vec3;
use photon_render::photon::{EstimateParams, PhotonMaps, PhotonPassOptions, photon_pass};
use photon_render::raster::Image;
use photon_render::scene::Loaded;
use photon_render::settings::Filter;
use std::f64::consts::PI;

fn maps(s: &Loaded, global: u64, caustic: u64, options: PhotonPassOptions) -> PhotonMaps {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
    pool.install(|| photon_pass(&s.scene, &s.settings, global, caustic, options, &|_| {})).unwrap()
}

/// Render with the photon integrator gathering from `maps` (built by hand,
/// with counts and options of the test's choosing).
fn render_with(s: &Loaded, maps: PhotonMaps) -> Image {
    let mut pi = PhotonIntegrator::new(s.settings.clone());
    pi.data.maps = maps;
    let integrator = Integrator::Photon(Box::new(pi));
    let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
    pool.install(|| photon_render::render::render_prepared(&s.scene, &integrator, &Quiet)).unwrap().image
}

/// A 20 x 20 diffuse quad at z = 0 (albedo 0.5) under a point light at
/// height `h`; nothing else, so every photon's first hit is on the quad and
/// later bounces escape.
fn point_light_scene(h: f32, k: u32) -> Loaded {
    point_light_scene_seeded(h, k, 0)
}

/// [`point_light_scene`] with its photons drawn from seed `seed`.
fn point_light_scene_seeded(h: f32, k: u32, seed: u64) -> Loaded {
    scene(&format!(
        r#"
[render]
width = 32
height = 32
spp = 4
max_depth = 5
seed = {seed}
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
fn estimates(s: &Loaded, m: &PhotonMaps, points: &[(f32, f32)], filter: Filter, disc: bool) -> Vec<f64> {
    let params =
        EstimateParams { k: s.settings.photons.k as usize, max_radius: s.settings.photons.max_radius, filter, disc };
    let mut scratch = photon_render::photon::Neighbors::default();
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
    // Bias: the k - 1 count makes the box estimate unbiased for a uniform
    // density, and the blur of the peak is of order r^2 / h^2 ~ 4e-4 here
    // (see the closed form below): the mean of the 400 errors must be zero
    // within z standard errors (their spread / sqrt 400, about 0.5 %).
    let se = spread / (rel.len() as f64).sqrt();
    assert!(bias.abs() < z_bound(1) * se, "bias {bias} vs standard error {se}");
    // Spread: the box estimate counts k - 1 = 99 photons, Poisson-like:
    // relative std 1/sqrt(k - 2) ~ 0.101. The sample std of 400 values has a
    // relative standard error of 1/sqrt(800) = 3.5 %; allow 5 sigma.
    let expect = 1.0 / 98f64.sqrt();
    assert!((spread / expect - 1.0).abs() < 5.0 * (1.0 / 800f64).sqrt(), "spread {spread} vs {expect}");
}

#[test]
fn point_light_image_blocks_agree() {
    let h = 1.0;
    let films: Vec<_> = [1, 2]
        .iter()
        .map(|&seed| {
            let s = point_light_scene_seeded(h as f32, 100, seed);
            let m = maps(&s, 1_000_000, 0, PhotonPassOptions::default());
            render_with(&s, m)
        })
        .collect();
    // The camera sees [-0.80, 0.80]^2 of the quad (h 3, fov 30).
    let half = 3.0 * (15f64.to_radians()).tan();
    let px = 2.0 * half / 32.0;
    let mut errors = Vec::new();
    for by in 0..4 {
        for bx in 0..4 {
            let block =
                |f: &photon_render::raster::Image| f64::from(f.block_mean(bx * 8, by * 8, bx * 8 + 8, by * 8 + 8).y);
            let got = [block(&films[0]), block(&films[1])];
            // Exact block average by a fine midpoint rule.
            let mut exact = 0.0;
            for j in 0..64 {
                for i in 0..64 {
                    let x = -half + px * (f64::from(bx * 8) + (f64::from(i) + 0.5) / 8.0);
                    let y = half - px * (f64::from(by * 8) + (f64::from(j) + 0.5) / 8.0);
                    exact += point_light_exact(h, x, y) / 4096.0;
                }
            }
            errors.push([got[0] / exact - 1.0, got[1] / exact - 1.0]);
        }
    }
    // Each block's noise from the two seeds (var(a - b) = 2 sigma^2, pooled
    // over the blocks); the mean of the two must be within z of exact, the
    // blur bias (r^2 / h^2 ~ 4e-4) being far below that.
    let sigma = (errors.iter().map(|e| (e[0] - e[1]).powi(2)).sum::<f64>() / (2.0 * errors.len() as f64)).sqrt();
    let bound = z_bound(errors.len()) * sigma / 2f64.sqrt();
    for (i, e) in errors.iter().enumerate() {
        let err = 0.5 * (e[0] + e[1]);
        assert!(err.abs() < bound, "block {i}: error {err} vs bound {bound} (noise {sigma} a render)");
    }
    eprintln!("point light blocks: noise {sigma:.4} a render, bound {bound:.4}");
}

#[test]
fn the_blur_bias_follows_its_closed_form_as_photons_grow() {
    // At the foot of a point light at height h the irradiance peaks, and
    // the box estimate averages it over the gather disc of radius r:
    // E_disc / E(0) = (2 h^2 / r^2)(1 - h / sqrt(h^2 + r^2)). With n photons
    // emitted, the expected count within r is (n / 2)(1 - h / sqrt(h^2 + r^2))
    // (the solid angle the disc subtends over 4 pi); setting it to k gives
    // r, and then E_disc / E(0) = 4 k / (n r^2 / h^2). At k = 400 that is a
    // -14.8 % bias for 8,000 photons and -3.7 % for 32,000: the bias falls
    // about 4x with 4x photons, as the r^2 ~ k / n scaling says.
    //
    // Each seed's estimate at the foot has relative noise about
    // 1 / sqrt(k) = 5 %; the mean over 64 seeds has ~0.6 %, measured from
    // the seeds' own spread, and must lie within z of the prediction.
    let (h, k) = (0.3f64, 400u32);
    let predicted = |n: f64| {
        let c = 1.0 - 2.0 * f64::from(k) / n;
        let r2_h2 = 1.0 / (c * c) - 1.0;
        2.0 / r2_h2 * (2.0 * f64::from(k) / n) - 1.0
    };
    let seeds = 64;
    for n in [8_000u64, 32_000] {
        let errors: Vec<f64> = (0..seeds)
            .map(|seed| {
                let s = point_light_scene_seeded(h as f32, k, seed);
                let m = maps(&s, n, 0, PhotonPassOptions::default());
                estimates(&s, &m, &[(0.0, 0.0)], Filter::None, true)[0] / point_light_exact(h, 0.0, 0.0) - 1.0
            })
            .collect();
        let (mean, sd) = mean_std(&errors);
        let se = sd / f64::from(seeds as u32).sqrt();
        let expect = predicted(n as f64);
        eprintln!("{n} photons: bias {mean:.4} +- {se:.4}, predicted {expect:.4}");
        assert!((mean - expect).abs() < z_bound(2) * se, "{n} photons: bias {mean} vs predicted {expect} (se {se})");
    }
}

/// A floor (z = 0, 4 x 4) meeting a wall (x = 2) along its edge, both lit
/// by a directional light at 45 degrees (irradiance E = 1 on a surface
/// facing it, so E cos 45 on each). `max_depth = 0` keeps only the photons'
/// first hits, so the floor's answer is direct light alone.
fn corner_scene() -> Loaded {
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
fn furnace(rho: f64, le: f64, extra: &str) -> Loaded {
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
    let m = maps(&s, s.settings.photons.global, 0, PhotonPassOptions::default());
    let film = render_with(&s, m);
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
    let s = photon_render::scene::load(&common::shipped("cornell-caustics.toml"), &Default::default()).unwrap();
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
    let s = photon_render::scene::load(&common::shipped("cornell-caustics.toml"), &Default::default()).unwrap();
    let run = |threads| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            photon_pass(&s.scene, &s.settings, 20_000, 50_000, PhotonPassOptions::default(), &|_| {}).unwrap()
        })
    };
    let (a, b) = (run(1), run(2));
    assert_eq!(a.global.photons(), b.global.photons());
    assert_eq!(a.caustic.photons(), b.caustic.photons());
    assert!(!a.caustic.is_empty() && !a.global.is_empty());
}

//! Participating media against closed forms: single scattering in an
//! index-matched cube seen orthographically (homogeneous and as a grid),
//! a point light seen through a thin medium, and the furnace with a
//! medium inside. Tolerances come from the renders' own spread (see
//! `common::z_bound`).

mod common;

use common::{mean_std, render, scene, z_bound};
use photon_render::math::Vec3;
use photon_render::medium::DensityGrid;
use std::f64::consts::PI;

/// Henyey–Greenstein at 90 degrees: (1 - g^2) / (4 pi (1 + g^2)^(3/2)).
fn hg_90(g: f64) -> f64 {
    (1.0 - g * g) / (4.0 * PI * (1.0 + g * g).powf(1.5))
}

const SIGMA_A: [f64; 3] = [0.2, 0.5, 0.1];
const SIGMA_S: [f64; 3] = [0.6, 0.3, 1.0];
const G: f64 = 0.4;
const E: f64 = 2.0;

/// The cube [-1,1]^3 with a null boundary holding medium "fog", lit from
/// above by a directional light along -y, seen along -z by an
/// orthographic camera 1.8 units wide, one scattering event at most.
fn single_scattering_scene(integrator: &str, medium: &str) -> String {
    format!(
        r#"
[render]
integrator = "{integrator}"
width = 24
height = 24
spp = 256
max_depth = 1
[camera]
type = "orthographic"
width = 1.8
position = [0, 0, 5]
look_at = [0, 0, 0]
[materials.boundary]
type = "interface"
{medium}
[[shapes]]
type = "mesh"
file = "../scenes/cube.obj"
material = "boundary"
interior = "fog"
[[lights]]
type = "directional"
direction = [0, -1, 0]
irradiance = [{E}, {E}, {E}]
"#
    )
}

/// L(x, y) = sigma_s p(90 deg) E e^(-sigma_t (1 - y)) (1 - e^(-2 sigma_t)) / sigma_t
/// per channel; rows of the image share y, so each row's mean is tested
/// against it with the spread of its pixels.
fn check_single_scattering(text: &str) {
    let s = scene(text);
    let img = render(&s, 2);
    let (w, h) = (img.width as usize, img.height as usize);
    let rows = h * 3;
    for j in 0..h {
        let y = 0.9 - (j as f64 + 0.5) * 1.8 / h as f64;
        for c in 0..3 {
            let st = SIGMA_A[c] + SIGMA_S[c];
            let exact = SIGMA_S[c] * hg_90(G) * E * (-st * (1.0 - y)).exp() * (1.0 - (-2.0 * st).exp()) / st;
            let row: Vec<f64> = (0..w).map(|i| f64::from(img.get(i as u32, j as u32)[c])).collect();
            let (mean, sd) = mean_std(&row);
            // The exponential's curvature across a pixel row biases the
            // row's mean by under 1e-3 relative.
            let tol = z_bound(rows) * sd / (w as f64).sqrt() + 1e-3 * exact;
            assert!((mean - exact).abs() < tol, "row {j} channel {c}: {mean} vs {exact} +- {tol}");
        }
    }
}

const HOMOGENEOUS: &str =
    "[media.fog]\ntype = \"homogeneous\"\nsigma_a = [0.2, 0.5, 0.1]\nsigma_s = [0.6, 0.3, 1.0]\ng = 0.4\n";

#[test]
fn single_scattering_in_a_homogeneous_cube_is_the_closed_form() {
    check_single_scattering(&single_scattering_scene("path", HOMOGENEOUS));
}

/// The photon integrator takes single scattering from shadow rays along
/// the camera ray (no volume photon is stored at one event): the same
/// closed form.
#[test]
fn photon_single_scattering_in_a_homogeneous_cube_is_the_closed_form() {
    let text =
        single_scattering_scene("photon", HOMOGENEOUS) + "[photons]\nglobal = 1000\ncaustic = 0\nvolume = 1000\n";
    check_single_scattering(&text);
}

/// The same cube filled by a grid of constant density 1 (2 x 2 x 2
/// vertices at its corners): delta tracking for the camera rays and ratio
/// tracking for the shadow rays give the same closed form.
#[test]
fn single_scattering_in_a_grid_cube_is_the_closed_form() {
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR"));
    let file = dir.join("constant.vol");
    let grid = DensityGrid { res: [2, 2, 2], data: vec![1.0; 8], bounds: (Vec3::splat(-1.0), Vec3::splat(1.0)) };
    std::fs::write(&file, grid.to_vol_bytes()).unwrap();
    let medium = format!(
        "[media.fog]\ntype = \"grid\"\nfile = \"{}\"\nsigma_a = [0.2, 0.5, 0.1]\nsigma_s = [0.6, 0.3, 1.0]\ng = 0.4\n",
        file.display()
    );
    check_single_scattering(&single_scattering_scene("path", &medium));
}

/// The single-scattering radiance along a ray that starts `t0` before its
/// closest point to a point light of intensity `i`, at distance `h`, in a
/// medium of scattering `ss` and extinction `st` (isotropic phase): in the
/// angle theta of the scattering point seen from the light, s - t0 = h tan
/// theta, L = ss i / (4 pi h) integral from -atan(t0 / h) to pi/2 of
/// e^(-st (t0 + h tan theta + h sec theta)) d theta, by the midpoint rule.
/// Without extinction it is ss i (pi/2 + atan(t0 / h)) / (4 pi h).
fn point_light_line(ss: f64, st: f64, i: f64, h: f64, t0: f64) -> f64 {
    let (a, b) = (-(t0 / h).atan(), PI / 2.0);
    let n = 4000;
    let step = (b - a) / f64::from(n);
    let sum: f64 = (0..n)
        .map(|k| {
            let th = a + (f64::from(k) + 0.5) * step;
            (-st * (t0 + h * th.tan() + h / th.cos())).exp()
        })
        .sum();
    ss * i / (4.0 * PI * h) * sum * step
}

#[test]
fn the_line_integral_reduces_to_the_thin_medium_closed_form() {
    for (h, t0) in [(0.5f64, 2.0f64), (1.0, 0.3), (2.0, 50.0)] {
        let closed = 0.3 * 5.0 * (PI / 2.0 + (t0 / h).atan()) / (4.0 * PI * h);
        let line = point_light_line(0.3, 0.0, 5.0, h, t0);
        assert!((line - closed).abs() < 1e-6 * closed, "{line} vs {closed}");
    }
}

/// A point light in a thin fog filling all space, seen by an orthographic
/// camera whose rays start t0 = 2 before their closest point and go on for
/// ever: each pixel is the line integral above, averaged over the pixel
/// (4 x 4 points). The residuals' spread gives the tolerance.
#[test]
fn a_point_light_in_thin_fog_is_the_line_integral() {
    let (ss, st, i, t0) = (0.05f64, 0.06f64, 10.0f64, 2.0f64);
    let s = scene(&format!(
        r#"
[render]
integrator = "path"
width = 8
height = 8
spp = 4096
max_depth = 1
medium = "fog"
[camera]
type = "orthographic"
width = 0.25
position = [1.125, 0, {t0}]
look_at = [1.125, 0, 0]
[media.fog]
type = "homogeneous"
sigma_a = [0.01, 0.01, 0.01]
sigma_s = [{ss}, {ss}, {ss}]
[materials.black]
type = "diffuse"
albedo = [0, 0, 0]
[[shapes]]
type = "sphere"
center = [0, 100, 0]
radius = 0.01
material = "black"
[[lights]]
type = "point"
position = [0, 0, 0]
intensity = [{i}, {i}, {i}]
"#
    ));
    let img = render(&s, 2);
    let mut residuals = Vec::new();
    let mut refs = Vec::new();
    for py in 0..8u32 {
        for px in 0..8u32 {
            let mut reference = 0.0;
            for k in 0..16 {
                let x = 1.0 + (f64::from(px) + (f64::from(k % 4) + 0.5) / 4.0) * 0.25 / 8.0;
                let y = 0.125 - (f64::from(py) + (f64::from(k / 4) + 0.5) / 4.0) * 0.25 / 8.0;
                reference += point_light_line(ss, st, i, (x * x + y * y).sqrt(), t0) / 16.0;
            }
            residuals.push(f64::from(img.get(px, py).y) - reference);
            refs.push(reference);
        }
    }
    let (mean, sd) = mean_std(&residuals);
    let scale = refs.iter().sum::<f64>() / refs.len() as f64;
    assert!(mean.abs() < z_bound(1) * sd / 8.0, "mean residual {mean} (sd {sd}) on a mean of {scale}");
    assert!(sd < 0.05 * scale, "pixels too noisy to test: sd {sd} on {scale}");
    for (k, r) in residuals.iter().enumerate() {
        assert!(r.abs() < z_bound(64) * sd, "pixel {k}: residual {r} (sd {sd})");
    }
}

/// The furnace with a medium: a non-absorbing, forward-scattering fog
/// fills a closed box whose faces emit Le = 1 and reflect with albedo a;
/// scattering in the fog only redirects light, so the radiance is still
/// 1 / (1 - a) everywhere.
fn furnace_full_of_fog(integrator: &str, spp: u32, extra: &str, seed: u64) -> (Vec<[f64; 3]>, f64) {
    let a = 0.6f64;
    let faces = common::furnace_faces(1.0);
    let s = scene(&format!(
        r#"
[render]
integrator = "{integrator}"
width = 24
height = 24
spp = {spp}
seed = {seed}
max_depth = "unlimited"
medium = "fog"
[camera]
position = [0.1, 0.2, 0.3]
look_at = [1, 0.5, -1]
fov = 90
[media.fog]
type = "homogeneous"
sigma_a = [0, 0, 0]
sigma_s = [1.5, 0.7, 3.0]
g = 0.6
[materials.m]
type = "diffuse"
albedo = [{a}, {a}, {a}]
{extra}
{faces}"#
    ));
    let img = render(&s, 2);
    let pixels = img.pixels.iter().map(|p| [0, 1, 2].map(|c| f64::from(p[c]))).collect();
    (pixels, 1.0 / (1.0 - a))
}

#[test]
fn a_furnace_full_of_fog_stays_a_furnace() {
    let (pixels, exact) = furnace_full_of_fog("path", 32, "", 0);
    for c in 0..3 {
        let values: Vec<f64> = pixels.iter().map(|p| p[c]).collect();
        let (mean, sd) = mean_std(&values);
        let tol = z_bound(3) * sd / (values.len() as f64).sqrt();
        assert!((mean - exact).abs() < tol, "channel {c}: {mean} vs {exact} +- {tol}");
    }
}

/// The photon integrator in the same furnace: the light scattered more
/// than once in the fog comes from the volume map, the walls' from the
/// global map by final gathering. The photon maps' noise is shared by all
/// pixels of an image, so the spread comes from six renders with their own
/// seeds (the mean of each image); the allowance for the maps' kernel
/// shortfall at the box's edges and corners is 2 % (the fog-free box
/// renders 1.3 % low).
#[test]
fn a_furnace_full_of_fog_stays_a_furnace_for_the_photon_integrator() {
    let means: Vec<[f64; 3]> = (0..6)
        .map(|seed| {
            let photons =
                "[photons]\nglobal = 20000\ncaustic = 0\nvolume = 20000\nvolume_k = 20\nfinal_gather_rays = 16\n";
            let (pixels, _) = furnace_full_of_fog("photon", 2, photons, seed);
            [0, 1, 2].map(|c| pixels.iter().map(|p| p[c]).sum::<f64>() / pixels.len() as f64)
        })
        .collect();
    let exact = 1.0 / (1.0 - 0.6);
    for c in 0..3 {
        let values: Vec<f64> = means.iter().map(|m| m[c]).collect();
        let (mean, sd) = mean_std(&values);
        let tol = z_bound(3) * sd / (values.len() as f64).sqrt() + 0.02 * exact;
        assert!((mean - exact).abs() < tol, "channel {c}: {mean} vs {exact} +- {tol} (image means {values:?})");
    }
}

/// The media scenes give the same bits at 1 and 2 threads, photon
/// integrator and path tracer (the photon counts cut to a tenth, and the
/// image to 24 x 24, to keep it quick).
#[test]
fn media_scenes_are_identical_at_any_thread_count() {
    for name in ["sphere-in-fog.toml", "smoke.toml"] {
        for integrator in ["photon", "path"] {
            let path = common::shipped(name);
            let base = photon_render::scene::load(&path, &Default::default()).unwrap();
            let p = &base.settings.photons;
            let o = photon_render::scene::Overrides {
                width: Some(24),
                height: Some(24),
                spp: Some(2),
                integrator: Some(integrator.into()),
                global_photons: Some(p.global / 10),
                caustic_photons: Some(p.caustic / 10),
                ..Default::default()
            };
            let mut loaded = photon_render::scene::load(&path, &o).unwrap();
            loaded.settings.photons.volume = p.volume / 10;
            loaded.settings.photons.volume_caustic = p.volume_caustic / 10;
            let (one, two) = (render(&loaded, 1), render(&loaded, 2));
            assert!(one.pixels.iter().any(|p| p.max_element() > 0.0), "{name} {integrator}: black");
            assert_eq!(one.pixels, two.pixels, "{name} {integrator}: 1 and 2 threads differ");
        }
    }
}

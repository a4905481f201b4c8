//! Helpers shared by the integration tests: scenes from inline TOML,
//! rendering on a pool of a given size, and the statistics the tolerances
//! are derived from.
#![allow(dead_code)]

use photon_render::raster::Image;
use photon_render::scene::{self, Loaded, Overrides};
use std::path::{Path, PathBuf};

/// A scene and its settings from TOML text (relative files resolve
/// against `tests/`).
pub fn scene(text: &str) -> Loaded {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/inline.toml");
    scene::parse(&path, text, &Overrides::default()).unwrap_or_else(|e| panic!("{e}"))
}

/// Render as the file says, on a rayon pool of `threads` threads (through
/// the renderer's one entry point, photon pass included).
pub fn render(loaded: &Loaded, threads: usize) -> Image {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| photon_render::render::render_scene(&loaded.scene, &loaded.settings))
        .unwrap_or_else(|e| panic!("{e}"))
        .image
}

/// The project root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A shipped scene file, by name (`scenes/NAME`).
pub fn shipped(name: &str) -> PathBuf {
    root().join("scenes").join(name)
}

/// Mean and sample standard deviation of one channel's values.
pub fn mean_std(values: &[f64]) -> (f64, f64) {
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let var = values.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / (n - 1.0);
    (mean, var.sqrt())
}

/// One-sided normal quantile for a two-sided false-alarm probability of
/// 1e-6 shared (Bonferroni) over `tests` comparisons: roughly 4.9 for one,
/// 5.6 for a hundred. (Acklam-free: Chernoff bound, conservative.)
pub fn z_bound(tests: usize) -> f64 {
    let alpha = 1e-6 / tests as f64;
    // P(|Z| > z) <= exp(-z^2 / 2) gives z = sqrt(2 ln(1/alpha)).
    (2.0 * (1.0 / alpha).ln()).sqrt()
}

/// The six inward-facing faces of the box [-1, 1]^3 (u x v points into the
/// box) as `[[shapes]]` of material "m", each emitting `le`.
pub fn furnace_faces(le: f64) -> String {
    let mut faces = String::new();
    for (o, u, v) in [
        ("[-1,-1,-1]", "[2,0,0]", "[0,2,0]"),
        ("[-1,-1,1]", "[0,2,0]", "[2,0,0]"),
        ("[-1,-1,-1]", "[0,0,2]", "[2,0,0]"),
        ("[-1,1,-1]", "[2,0,0]", "[0,0,2]"),
        ("[-1,-1,-1]", "[0,2,0]", "[0,0,2]"),
        ("[1,-1,-1]", "[0,0,2]", "[0,2,0]"),
    ] {
        faces += &format!(
            "[[shapes]]\ntype = \"quad\"\norigin = {o}\nedge_u = {u}\nedge_v = {v}\nmaterial = \"m\"\nemission = [{le}, {le}, {le}]\n"
        );
    }
    faces
}

/// Camera inside a closed diffuse sphere of radius 1 and albedo 0.5, lit by
/// a point light of intensity pi at its centre, rendered by `integrator`
/// at 16 x 16 with `spp` and `seed` (`extra`: more tables): every surface
/// point receives E = pi / R^2 directly and reflects L = rho (E / pi + L),
/// so L = rho / (1 - rho) = 1 everywhere.
pub fn lit_sphere(integrator: &str, spp: u32, seed: u64, extra: &str) -> Loaded {
    scene(&format!(
        r#"
[render]
integrator = "{integrator}"
width = 16
height = 16
spp = {spp}
seed = {seed}
max_depth = 100
[camera]
position = [0.2, -0.1, 0.3]
look_at = [1, 0.3, -0.5]
fov = 80
{extra}
[materials.m]
type = "diffuse"
albedo = [0.5, 0.5, 0.5]
[[shapes]]
type = "sphere"
center = [0, 0, 0]
radius = 1
material = "m"
[[lights]]
type = "point"
position = [0, 0, 0]
intensity = [3.14159265, 3.14159265, 3.14159265]
"#
    ))
}

/// The white furnace (a closed box whose faces emit `le` and reflect with
/// albedo `rho`, radiance le / (1 - rho) everywhere) rendered by
/// `integrator` at `size` x `size` with `spp` and `seed`.
pub fn furnace_box(integrator: &str, size: u32, spp: u32, seed: u64, le: f64, rho: f64) -> Loaded {
    scene(&furnace_text(integrator, size, spp, seed, le, rho))
}

/// The scene text of [`furnace_box`], for tests that add to it.
pub fn furnace_text(integrator: &str, size: u32, spp: u32, seed: u64, le: f64, rho: f64) -> String {
    let faces = furnace_faces(le);
    format!(
        r#"
[render]
integrator = "{integrator}"
width = {size}
height = {size}
spp = {spp}
seed = {seed}
max_depth = 200
[camera]
position = [0.1, 0.2, 0.3]
look_at = [1, 0.5, -1]
fov = 90
[materials.m]
type = "diffuse"
albedo = [{rho}, {rho}, {rho}]
{faces}"#
    )
}

/// Two-sided 1e-6 quantile of Student's t with 15 degrees of freedom (by
/// numerical integration of its density): the tolerance, in standard
/// errors, of a mean of 16 independent renders.
pub const T15: f64 = 7.9;

/// The mean over an image's pixels of their second channel.
pub fn mean_y(image: &Image) -> f64 {
    image.pixels.iter().map(|p| f64::from(p.y)).sum::<f64>() / image.pixels.len() as f64
}

/// The means of 16 independent renders (`render_seed` of seeds 0 to 15)
/// against `exact`, within [`T15`] standard errors; the standard error
/// must also be under 2 % of `exact`, small enough for the check to mean
/// something.
pub fn check_mean(what: &str, exact: f64, render_seed: impl Fn(u64) -> Image) {
    let means: Vec<f64> = (0..16).map(|seed| mean_y(&render_seed(seed))).collect();
    let (mean, std) = mean_std(&means);
    let se = std / 4.0;
    assert!((mean - exact).abs() < T15 * se, "{what}: {mean} +- {se}, expected {exact}");
    assert!(se > 0.0 && se < 0.02 * exact, "{what}: standard error {se}");
}

//! A measured (MERL) material loaded from a file through the scene format:
//! a Lambertian BRDF written in the MERL layout (path relative to the
//! scene) renders like the diffuse material of the same albedo, under the
//! path tracer and the photon map.

mod common;
use photon_render::material::measured::encode;
use photon_render::scene::{Overrides, load};

/// A quad under a point light, made of `material` (TOML lines).
fn scene_text(material: &str, integrator: &str) -> String {
    format!(
        r#"
[render]
integrator = "{integrator}"
width = 24
height = 24
spp = 64
max_depth = 3

[camera]
position = [0, 3, 0.01]
look_at = [0, 0, 0]
fov = 40

[photons]
global = 50000
caustic = 0
k = 50
final_gather_rays = 8

[materials.m]
{material}

[[shapes]]
type = "quad"
origin = [-2, 0, 2]
edge_u = [4, 0, 0]
edge_v = [0, 0, -4]
material = "m"

[[lights]]
type = "point"
position = [0.5, 2, 0.3]
intensity = [5, 5, 5]
"#
    )
}

#[test]
fn a_lambertian_merl_file_renders_like_diffuse() {
    let dir = tempfile::tempdir().unwrap();
    let albedo = 0.6f32;
    let bytes = encode([16, 16, 32], |_, _| photon_render::color::Rgb::splat(albedo / std::f32::consts::PI));
    std::fs::write(dir.path().join("grey.binary"), bytes).unwrap();
    for integrator in ["path", "photon"] {
        let render = |material: &str| {
            let path = dir.path().join("scene.toml");
            std::fs::write(&path, scene_text(material, integrator)).unwrap();
            let scene = load(&path, &Overrides::default()).unwrap_or_else(|e| panic!("{e}"));
            common::render(&scene, 2)
        };
        let measured = render("type = \"measured\"\nfile = \"grey.binary\"");
        let diffuse = render(&format!("type = \"diffuse\"\nalbedo = [{albedo}, {albedo}, {albedo}]"));
        // A lone quad under a point light: all light is direct, found by the
        // same shadow rays for both materials, so the images can differ only
        // by f, the table's value against albedo / pi: equal up to f32
        // rounding once the MERL red, green and blue scales are undone.
        for c in 0..3 {
            let mean = |f: &photon_render::raster::Image| {
                f.pixels.iter().map(|p| f64::from(p[c])).sum::<f64>() / f.pixels.len() as f64
            };
            let (m, d) = (mean(&measured), mean(&diffuse));
            eprintln!("{integrator}[{c}]: measured {m:.5}, diffuse {d:.5}");
            assert!((m / d - 1.0).abs() < 1e-4, "{integrator}[{c}]: measured {m} vs diffuse {d}");
        }
    }
}

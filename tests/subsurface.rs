//! The dipole BSSRDF in a render: a thick, wide translucent slab lit at
//! normal incidence by a directional light of irradiance E and seen from
//! straight above shows L = (1 - F(0))^2 R_d E / pi per channel (Jensen
//! 2001's semi-infinite medium), the same bits at any thread count, and
//! the path integrator refuses such scenes rather than render them wrong.

mod common;
use common::render;
use photon_render::material::dipole::{DipoleRgb, preset};

/// A 200 x 200 mm slab of `material` (1 scene unit = 1 mm), its top face
/// at y = 0; the camera 40 mm above looks straight down at a 7 mm patch
/// in the middle, 25 diffusion lengths or more from every edge.
fn slab(material: &str, integrator: &str) -> String {
    slab_seeded(material, integrator, 0)
}

/// [`slab`] with every random stream drawn from seed `seed`.
fn slab_seeded(material: &str, integrator: &str, seed: u64) -> String {
    format!(
        r#"
[render]
integrator = "{integrator}"
width = 8
height = 8
spp = 2
max_depth = 4
seed = {seed}

[camera]
position = [0, 40, 0]
look_at = [0, 0, 0]
up = [0, 0, -1]
fov = 10

[photons]
global = 20000
caustic = 0
k = 50
final_gather_rays = 4

[materials.slab]
type = "subsurface"
preset = "{material}"

[[shapes]]
type = "quad"
origin = [-100, 0, 100]
edge_u = [200, 0, 0]
edge_v = [0, 0, -200]
material = "slab"

[[lights]]
type = "directional"
direction = [0, -1, 0]
irradiance = [2, 2, 2]
"#
    )
}

#[test]
fn a_lit_slab_shows_the_closed_form_radiance() {
    // The direct light is exact (a directional light at normal incidence,
    // found by shadow rays), so what remains is the quadrature of R_d over
    // the jittered grid of sample points and the photons' indirect share,
    // both random (measured from two seeds: var(a - b) = 2 sigma^2, pooled
    // over the three channels), and the hierarchy's approximation of the
    // sum, bounded by 1 % (the bssrdf unit test against the brute-force
    // sum: worst 0.90 % at max_error 0.05).
    let z = common::z_bound(6);
    for name in ["Skin1", "Ketchup"] {
        let films = [1, 2].map(|seed| render(&common::scene(&slab_seeded(name, "photon", seed)), 2));
        let (_, s, a) = preset(name).unwrap();
        let dipole = DipoleRgb::new(*s, *a, 1.3, 1.0).unwrap();
        let f0 = ((1.3f64 - 1.0) / (1.3 + 1.0)).powi(2);
        let mean = |f: &photon_render::raster::Image, c: usize| {
            f.pixels.iter().map(|p| f64::from(p[c])).sum::<f64>() / f.pixels.len() as f64
        };
        let rel: Vec<[f64; 2]> = (0..3)
            .map(|c| {
                let expect = (1.0 - f0).powi(2) * dipole.0[c].total() * 2.0 / std::f64::consts::PI;
                [mean(&films[0], c) / expect - 1.0, mean(&films[1], c) / expect - 1.0]
            })
            .collect();
        let sigma = (rel.iter().map(|r| (r[0] - r[1]).powi(2)).sum::<f64>() / (2.0 * 3.0)).sqrt();
        for (c, r) in rel.iter().enumerate() {
            let err = 0.5 * (r[0] + r[1]);
            let bound = z * sigma / 2f64.sqrt() + 0.01;
            eprintln!("{name}[{c}]: relative error {err:.4} (noise {sigma:.4} a render), bound {bound:.4}");
            assert!(err.abs() < bound, "{name}[{c}]: error {err} vs bound {bound}");
        }
    }
}

#[test]
fn the_path_integrator_refuses_subsurface_materials() {
    let text = slab("Marble", "path");
    let path = common::root().join("tests/inline.toml");
    let loaded = photon_render::scene::parse(&path, &text, &Default::default()).unwrap();
    // The scene is valid; the path integrator refuses it, at the material's line.
    let err = photon_render::integrator::Integrator::new(&loaded.scene, loaded.settings).unwrap_err().to_string();
    assert!(err.contains("inline.toml:") && err.contains("subsurface"), "{err}");
}

#[test]
fn translucent_images_are_identical_at_any_thread_count() {
    let s = common::scene(&slab("Skin2", "photon"));
    let (a, b) = (render(&s, 1), render(&s, 2));
    assert!(
        a.pixels.iter().zip(&b.pixels).all(|(x, y)| x.to_array().map(f32::to_bits) == y.to_array().map(f32::to_bits))
    );
}

//! The light tracer against closed forms and the path tracer: radiance 1
//! inside a sphere lit from its centre, the white furnace (the emitters
//! seen straight from the camera), the same bits at any thread count, and
//! cornell-box (no mirror or glass in view) block by block against the
//! path tracer. The plane under a point light, pixel by pixel, is in
//! tests/analytic.rs.

mod common;
use common::{check_mean, mean_std, render};

#[test]
fn a_sphere_lit_from_its_centre_has_radiance_one() {
    check_mean("lit sphere", 1.0, |seed| render(&common::lit_sphere("light", 16, seed, ""), 2));
}

/// The white furnace: a closed box whose faces all emit Le and reflect with
/// albedo rho, radiance Le / (1 - rho) everywhere; the light tracer sees
/// the emission itself through its connections of the lights' points.
#[test]
fn the_furnace_is_le_over_one_minus_rho() {
    let (le, rho) = (0.5f64, 0.7f64);
    check_mean("furnace", le / (1.0 - rho), |seed| render(&common::furnace_box("light", 16, 8, seed, le, rho), 2));
}

#[test]
fn the_same_bits_at_any_thread_count() {
    let s = common::lit_sphere("light", 2, 9, "");
    assert_eq!(render(&s, 1), render(&s, 2));
}

/// cornell-box (diffuse, no mirror or glass: the light tracer sees all of
/// it) at 32 x 32, with a tent pixel filter (the light tracer splats
/// through it, border pixels included) and max_depth = 2 (a connection is
/// a path's last event: one more and the light tracer would be brighter):
/// every 8 x 8 block's mean over 16 light-traced renders against its mean
/// over 16 path-traced ones, within the bound for their difference:
/// Welch's t with about 30 degrees of freedom at 1e-6 shared over the 16
/// blocks, 7.1 standard errors (numerical integration of the t density),
/// each side's error from its own spread.
#[test]
fn cornell_box_matches_the_path_tracer_block_by_block() {
    let path = common::shipped("cornell-box.toml");
    let text =
        std::fs::read_to_string(&path).unwrap().replace("max_depth = 64", "max_depth = 2\npixel_filter = \"tent\"");
    assert!(text.contains("pixel_filter = \"tent\""));
    let renders = |integrator: &str, spp: u32| -> Vec<Vec<f64>> {
        (0..16)
            .map(|seed| {
                let o = photon_render::scene::Overrides {
                    width: Some(32),
                    height: Some(32),
                    spp: Some(spp),
                    seed: Some(seed),
                    integrator: Some(integrator.into()),
                    ..Default::default()
                };
                let loaded = photon_render::scene::parse(&path, &text, &o).unwrap();
                photon_render::metrics::block_means(&render(&loaded, 2))
            })
            .collect()
    };
    let (light, path) = (renders("light", 64), renders("path", 64));
    for b in 0..light[0].len() {
        let l: Vec<f64> = light.iter().map(|r| r[b]).collect();
        let p: Vec<f64> = path.iter().map(|r| r[b]).collect();
        let ((ml, sl), (mp, sp)) = (mean_std(&l), mean_std(&p));
        let se = ((sl * sl + sp * sp) / 16.0).sqrt();
        assert!((ml - mp).abs() < 7.1 * se, "block {b}: light {ml} vs path {mp} (se {se})");
    }
}

/// A two-sided emitter filling the view, seen from its back: the light
/// tracer, whose only path to the camera is the emitter's own point,
/// must find radiance Le there (each photon picks a side; its connection
/// to the lens must count whichever side faces the lens).
#[test]
fn a_two_sided_emitter_seen_from_its_back_has_its_radiance() {
    let le = 2.0;
    check_mean("two-sided emitter, back", le, |seed| {
        let loaded = common::scene(&format!(
            r#"
[render]
integrator = "light"
width = 8
height = 8
spp = 256
seed = {seed}
[camera]
position = [0, 0, -1]
look_at = [0, 0, 0]
fov = 40
[materials.m]
type = "diffuse"
albedo = [0, 0, 0]
[[shapes]]
type = "quad"
origin = [-2, -2, 0]
edge_u = [4, 0, 0]
edge_v = [0, 4, 0]
material = "m"
emission = [{le}, {le}, {le}]
two_sided = true
"#
        ));
        render(&loaded, 2)
    });
}

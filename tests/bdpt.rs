//! Bidirectional path tracing against closed forms and the path tracer:
//! radiance 1 inside a sphere lit from its centre (path tracer and bdpt;
//! the light tracer's is in tests/light.rs), the white furnace, the same
//! bits at any thread count, the strategy images summing to the image, and
//! every shipped scene the path tracer can render (no translucency, no
//! caustics from point or spot lights) block by block against it.

mod common;
use common::{check_mean, mean_std, mean_y, render};
use photon_render::integrator::{Integrator, Quiet};
use photon_render::render::Progressive;
use photon_render::scene::{Overrides, parse};

#[test]
fn a_sphere_lit_from_its_centre_has_radiance_one() {
    for integrator in ["path", "bdpt"] {
        check_mean(integrator, 1.0, |seed| render(&common::lit_sphere(integrator, 8, seed, ""), 2));
    }
}

/// The white furnace: a closed box whose faces all emit Le and reflect
/// with albedo rho, radiance Le / (1 - rho) everywhere.
#[test]
fn the_furnace_is_le_over_one_minus_rho() {
    let (le, rho) = (0.5f64, 0.7f64);
    check_mean("furnace", le / (1.0 - rho), |seed| render(&common::furnace_box("bdpt", 16, 4, seed, le, rho), 2));
}

#[test]
fn the_same_bits_at_any_thread_count() {
    // cornell-caustics: glass and a mirror, every kind of strategy, splats.
    let o = Overrides {
        width: Some(24),
        height: Some(18),
        spp: Some(2),
        integrator: Some("bdpt".into()),
        ..Default::default()
    };
    let loaded = photon_render::scene::load(&common::shipped("cornell-caustics.toml"), &o).unwrap();
    assert_eq!(render(&loaded, 1), render(&loaded, 2));
}

/// The strategy images (s, t) of depths up to 3, added, are the image of
/// a render with max_depth 3, to float rounding, splats included; and the
/// strategies are all there: every one of them adds light somewhere.
#[test]
fn the_strategy_images_sum_to_the_image() {
    let o = Overrides {
        width: Some(24),
        height: Some(18),
        spp: Some(4),
        integrator: Some("bdpt".into()),
        ..Default::default()
    };
    let path = common::shipped("cornell-box.toml");
    let text = std::fs::read_to_string(&path).unwrap().replace("max_depth = 64", "max_depth = 3");
    let loaded = parse(&path, &text, &o).unwrap();
    assert_eq!(loaded.settings.max_depth, 3);
    let integrator = Integrator::new(&loaded.scene, loaded.settings.clone()).unwrap();
    let mut run = Progressive::new(&loaded.scene, &integrator).unwrap().with_strategies(3).unwrap();
    for i in 0..4 {
        run.pass(i, &Quiet).unwrap();
    }
    let image = run.image().unwrap();
    let strategies = run.strategies().unwrap();
    assert_eq!(strategies.films.len(), 2 + 3 + 4 + 5);
    let images: Vec<_> = strategies.films.iter().map(|f| f.resolve().unwrap()).collect();
    for (k, im) in images.iter().enumerate() {
        let (s, t) = photon_render::integrator::bdpt::strategy_of(k);
        assert!(mean_y(im) > 0.0, "strategy ({s}, {t}) adds nothing");
    }
    for (i, p) in image.pixels.iter().enumerate() {
        let sum: f64 = images.iter().map(|im| f64::from(im.pixels[i].y)).sum();
        assert!((sum - f64::from(p.y)).abs() <= 1e-5 * f64::from(p.y).max(1e-3), "pixel {i}: {sum} vs {}", p.y);
    }
}

/// Every 8 x 8 block's mean over 16 renders of shipped scene `name` at
/// 32 x 24 by `integrator` with `spp`.
fn block_means(name: &str, integrator: &str, spp: u32) -> Vec<Vec<f64>> {
    let path = common::shipped(name);
    let text = std::fs::read_to_string(&path).unwrap();
    (0..16)
        .map(|seed| {
            let o = Overrides {
                width: Some(32),
                height: Some(24),
                spp: Some(spp),
                seed: Some(seed),
                integrator: Some(integrator.into()),
                ..Default::default()
            };
            let loaded = parse(&path, &text, &o).unwrap();
            photon_render::metrics::block_means(&render(&loaded, 2))
        })
        .collect()
}

/// Blocks in each scene compared.
const COMPARED: usize = 12;

/// Two integrators agree on every block of `name` within the bound for
/// their difference: Student's t at 1e-6 shared over all the blocks
/// compared (Bonferroni over 12 blocks of the 11 comparisons below), each
/// side's error from its own spread over its 16 renders. With 15 degrees
/// of freedom (the fewest Welch's test can have with 16 renders a side)
/// the quantile is 11.5 standard errors (numerical integration of the t
/// density).
fn agree(name: &str, a: (&str, u32), b: (&str, u32)) {
    let (x, y) = (block_means(name, a.0, a.1), block_means(name, b.0, b.1));
    assert_eq!(x[0].len(), COMPARED);
    for k in 0..x[0].len() {
        let xs: Vec<f64> = x.iter().map(|r| r[k]).collect();
        let ys: Vec<f64> = y.iter().map(|r| r[k]).collect();
        let ((mx, sx), (my, sy)) = (mean_std(&xs), mean_std(&ys));
        let se = ((sx * sx + sy * sy) / 16.0).sqrt();
        assert!((mx - my).abs() <= 11.5 * se, "{name} block {k}: {} {mx} vs {} {my} (se {se})", a.0, b.0);
    }
}

#[test]
fn shipped_scenes_match_the_path_tracer() {
    for name in [
        "bunny.toml",
        "cornell-box.toml",
        "cornell-caustics.toml",
        "indirect-room.toml",
        "materials.toml",
        "smallpt.toml",
        "smoke.toml",
        "sphere-in-fog.toml",
    ] {
        agree(name, ("bdpt", 8), ("path", 16));
    }
}

/// The light tracer where the camera sees no mirror or glass.
#[test]
fn the_light_tracer_matches_the_path_tracer_where_nothing_seen_is_specular() {
    for name in ["bunny.toml", "materials.toml", "smoke.toml"] {
        agree(name, ("light", 32), ("path", 16));
    }
}

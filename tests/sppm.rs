//! Progressive photon mapping: a closed form under both radius schedules,
//! the same bits at any thread count, partial renders that merge into
//! exactly the render of all their passes (and the merges refused), and
//! the rate at which the variance of a caustic falls with passes.

mod common;
use common::{mean_std, shipped};
use photon_render::integrator::{Integrator, Quiet};
use photon_render::raster::Image;
use photon_render::render::part::{PartInfo, merge, read_part, write_part};
use photon_render::render::{Progressive, render_passes, render_scene};
use photon_render::scene::{Loaded, Overrides};
use photon_render::settings::{PassSet, RadiusSchedule};

/// Two-sided 1e-6 quantile of Student's t with 31 degrees of freedom (by
/// numerical integration of its density): the tolerance, in standard
/// errors, of a mean of 32 independent renders.
const T31: f64 = 6.07;

/// The sphere lit from its centre ([`common::lit_sphere`]) under sppm.
/// The photons' density is uniform and a sphere's cap of chord r has area
/// pi r^2 exactly, so the estimate has no kernel bias at any radius: each
/// render's mean is 1 up to its noise.
fn lit_sphere(schedule: &str, seed: u64) -> Loaded {
    common::lit_sphere(
        "sppm",
        8,
        seed,
        &format!("[sppm]\nphotons_per_pass = 4000\nradius_schedule = \"{schedule}\"\ninitial_radius = 0.15\n"),
    )
}

fn mean_luminance(image: &Image) -> f64 {
    image.pixels.iter().map(|p| f64::from(photon_render::color::luminance(*p))).sum::<f64>() / image.pixels.len() as f64
}

#[test]
fn a_sphere_lit_from_its_centre_has_radiance_one_under_both_schedules() {
    for schedule in ["global", "per-pixel"] {
        // Independent renders: pixels of one render share its photons, so
        // their spread says nothing of the noise of its mean.
        let means: Vec<f64> = (0..32)
            .map(|seed| {
                let s = lit_sphere(schedule, seed);
                mean_luminance(&render_scene(&s.scene, &s.settings).unwrap().image)
            })
            .collect();
        let (mean, std) = mean_std(&means);
        let se = std / (means.len() as f64).sqrt();
        assert!((mean - 1.0).abs() < T31 * se, "{schedule}: mean radiance {mean} +- {se}, expected 1");
        // Truncation at 100 bounces loses 0.5^100: nothing. The noise must
        // be real noise, not zero (a constant image would pass any mean).
        assert!(se > 0.0 && se < 0.02, "{schedule}: standard error {se}");
    }
}

/// The global schedule's variance, pass by pass, against its exact
/// prediction. Inside the sphere lit from its centre, direct light is the
/// same at every visible point (a point light at the centre of curvature)
/// and the photon density is uniform, so a pixel's only noise is the count
/// of photons in its disc: pass i's estimate has variance proportional to
/// 1 / (pi r_i^2), and the mean of N independent passes
/// Var_N / Var_1 = (1 / N^2) sum_(i < N) r_1^2 / r_i^2 exactly, whatever
/// the constant. The variance of each pixel is taken over 32 independent
/// renders and averaged over the pixels; its standard error comes from a
/// bootstrap over the renders (200 resamples), and the tolerance is 5 of
/// them. At N = 64 the same data must also tell the schedule from a fixed
/// radius, whose ratio would be 1 / N: the test can fail.
#[test]
fn the_per_pixel_variance_follows_the_global_schedule() {
    let runs = 32usize;
    let checkpoints = [1u32, 4, 16, 64];
    // values[k][run][pixel] at checkpoint k.
    let mut values: Vec<Vec<Vec<f64>>> = vec![Vec::new(); checkpoints.len()];
    let mut alpha = 0.0;
    for seed in 0..runs {
        let loaded = lit_sphere("global", 1000 + seed as u64);
        alpha = loaded.settings.sppm.alpha;
        let integrator = Integrator::new(&loaded.scene, loaded.settings.clone()).unwrap();
        let mut run = Progressive::new(&loaded.scene, &integrator).unwrap();
        for pass in 0..64 {
            run.pass(pass, &Quiet).unwrap();
            if let Some(k) = checkpoints.iter().position(|&c| c == pass + 1) {
                values[k].push(run.image().unwrap().pixels.iter().map(|p| f64::from(p.y)).collect());
            }
        }
    }
    let mean_variance = |k: usize, pick: &[usize]| -> f64 {
        let px = values[k][0].len();
        (0..px)
            .map(|i| {
                let v: Vec<f64> = pick.iter().map(|&r| values[k][r][i]).collect();
                mean_std(&v).1.powi(2)
            })
            .sum::<f64>()
            / px as f64
    };
    let all: Vec<usize> = (0..runs).collect();
    let mut rng = photon_render::sampling::Rng::new(5, photon_render::sampling::Pass::Test, 0, 0);
    let resamples: Vec<Vec<usize>> =
        (0..200).map(|_| (0..runs).map(|_| rng.below(runs as u32) as usize).collect()).collect();
    for k in 1..checkpoints.len() {
        let n = checkpoints[k];
        let predicted = (0..n).map(|i| 1.0 / photon_render::settings::radius_ratio_squared(i, alpha)).sum::<f64>()
            / f64::from(n * n);
        let measured = mean_variance(k, &all) / mean_variance(0, &all);
        let boot: Vec<f64> = resamples.iter().map(|r| mean_variance(k, r) / mean_variance(0, r)).collect();
        let se = mean_std(&boot).1;
        assert!(
            (measured - predicted).abs() < 5.0 * se,
            "N = {n}: variance ratio {measured:.4} +- {se:.4}, predicted {predicted:.4}"
        );
        eprintln!("N = {n}: variance ratio {measured:.4} +- {se:.4}, predicted {predicted:.4}");
        if k == checkpoints.len() - 1 {
            let fixed = 1.0 / f64::from(n);
            assert!(
                (predicted - fixed).abs() > 5.0 * se,
                "N = {n}: cannot tell {predicted:.4} from {fixed:.4} (se {se:.4})"
            );
        }
    }
}

/// A small render of cornell-caustics by `integrator`.
fn small_caustics(integrator: &str, seed: u64) -> Loaded {
    let o = Overrides {
        width: Some(24),
        height: Some(24),
        integrator: Some(integrator.into()),
        seed: Some(seed),
        ..Overrides::default()
    };
    let mut loaded = photon_render::scene::load(&shipped("cornell-caustics.toml"), &o).unwrap();
    loaded.settings.sppm.photons_per_pass = 5000;
    loaded
}

fn passes(loaded: &Loaded, set: PassSet) -> photon_render::render::Rendered {
    let integrator = Integrator::new(&loaded.scene, loaded.settings.clone()).unwrap();
    render_passes(&loaded.scene, &integrator, set, &Quiet).unwrap()
}

#[test]
fn the_same_bits_at_any_thread_count_under_both_schedules() {
    for schedule in [RadiusSchedule::Global, RadiusSchedule::PerPixel] {
        let mut loaded = small_caustics("sppm", 3);
        loaded.settings.sppm.radius_schedule = schedule;
        let run = |threads| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| passes(&loaded, PassSet::first(3)).image)
        };
        assert_eq!(run(1), run(2), "{schedule:?}");
    }
}

fn part_of(dir: &std::path::Path, name: &str, loaded: &Loaded, set: PassSet) -> std::path::PathBuf {
    let path = dir.join(name);
    let rendered = passes(loaded, set);
    let info = PartInfo::new(&loaded.settings, &loaded.scene.image, loaded.source_hash, set);
    write_part(&path, &rendered.film, &info).unwrap();
    path
}

fn max_relative_difference(a: &Image, b: &Image) -> f64 {
    photon_render::metrics::compare(a, b, None, 1.0).unwrap().max_relative_difference
}

#[test]
fn parts_merge_into_the_render_of_all_their_passes() {
    let dir = tempfile::tempdir().unwrap();
    for integrator in ["sppm", "path"] {
        let loaded = small_caustics(integrator, 5);
        let whole = passes(&loaded, PassSet::first(4)).image;
        let blocked = [PassSet { start: 0, end: 2, stride: 1 }, PassSet { start: 2, end: 4, stride: 1 }];
        let interleaved = [PassSet { start: 1, end: 4, stride: 2 }, PassSet { start: 0, end: 4, stride: 2 }];
        for (k, sets) in [blocked, interleaved].iter().enumerate() {
            let parts: Vec<_> = sets
                .iter()
                .enumerate()
                .map(|(i, set)| {
                    read_part(&part_of(dir.path(), &format!("{integrator}-{k}-{i}.exr"), &loaded, *set)).unwrap()
                })
                .collect();
            let (film, n) = merge(parts).unwrap();
            assert_eq!(n, 4);
            let merged = film.resolve().unwrap();
            let d = max_relative_difference(&merged, &whole);
            // f64 sums in another grouping, rounded to f32 pixels.
            assert!(d <= 1e-6, "{integrator} {sets:?}: differs from one render by {d}");
            assert!(mean_luminance(&merged) > 0.0);
        }
    }
    // The path tracer's passes are its samples: passes 0..4 are the render at 4 spp.
    let mut loaded = small_caustics("path", 5);
    let four = passes(&loaded, PassSet::first(4)).image;
    loaded.settings.sampling.spp = 4;
    assert!(max_relative_difference(&render_scene(&loaded.scene, &loaded.settings).unwrap().image, &four) <= 1e-6);
}

#[test]
fn merges_of_parts_that_do_not_belong_together_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let loaded = small_caustics("sppm", 5);
    let set = |start, end| PassSet { start, end, stride: 1 };
    let a = part_of(dir.path(), "a.exr", &loaded, set(0, 2));
    let overlapping = part_of(dir.path(), "b.exr", &loaded, set(1, 3));
    let other_seed = part_of(dir.path(), "c.exr", &small_caustics("sppm", 6), set(2, 4));
    let mut other_scene = small_caustics("sppm", 5);
    other_scene.source_hash ^= 1;
    let other_scene = part_of(dir.path(), "d.exr", &other_scene, set(2, 4));
    for (b, why) in [(overlapping, "holds pass 1"), (other_seed, "other settings"), (other_scene, "another scene")] {
        let err = merge(vec![read_part(&a).unwrap(), read_part(&b).unwrap()]).unwrap_err().to_string();
        assert!(err.contains(why) && !err.contains('\n'), "{err}");
    }
    // Per-pixel statistics are refused when writing a part and when merging one.
    let mut per_pixel = small_caustics("sppm", 5);
    per_pixel.settings.sppm.radius_schedule = RadiusSchedule::PerPixel;
    let info = PartInfo::new(&per_pixel.settings, &per_pixel.scene.image, per_pixel.source_hash, set(2, 4));
    let film = passes(&per_pixel, set(2, 4)).film;
    let err = write_part(&dir.path().join("e.exr"), &film, &info).unwrap_err().to_string();
    assert!(err.contains("per-pixel"), "{err}");
    assert!(!dir.path().join("e.exr").exists());
}

/// The caustic's variance falls with passes at the rate the global schedule
/// predicts. Pass i's radius follows r_i^2 ~ i^(alpha - 1), so its
/// estimate's variance grows as 1 / r_i^2 ~ i^(1 - alpha), and the mean of N
/// passes has variance (1 / N^2) sum_(i <= N) i^(1 - alpha) ~ N^(-alpha):
/// N^(-2/3). The camera samples' own noise (direct light, the pixel's
/// area) falls as N^(-1), so the region mean's variance, a sum of the two,
/// has a log-log slope between -1 and -2/3. The variance at each N is
/// taken over R = 24 independent renders (never against a reference, whose
/// own noise would flatten the fit); each log-variance then has standard
/// deviation sqrt(2 / (R - 1)) (the chi-square's), and the least-squares
/// slope over log N the same divided by the spread of log N (the renders
/// are read at N = 1, 2, ..., 64 as they progress, so the seven points are
/// correlated; positively, which narrows the slope's spread). The bound is
/// that range widened by 4 of those standard deviations.
#[test]
fn the_caustics_variance_falls_as_the_global_schedule_predicts() {
    let runs = 24;
    let checkpoints: Vec<u32> = (0..7).map(|k| 1 << k).collect();
    let mut images: Vec<Vec<Image>> = vec![Vec::new(); checkpoints.len()];
    for seed in 0..runs {
        let loaded = small_caustics("sppm", 100 + seed);
        let integrator = Integrator::new(&loaded.scene, loaded.settings.clone()).unwrap();
        let mut run = Progressive::new(&loaded.scene, &integrator).unwrap();
        for pass in 0..64 {
            run.pass(pass, &Quiet).unwrap();
            if let Some(k) = checkpoints.iter().position(|&c| c == pass + 1) {
                images[k].push(run.image().unwrap());
            }
        }
    }
    // The caustic: pixels of the 64-pass mean well above the median.
    let last = &images[checkpoints.len() - 1];
    let n_px = last[0].pixels.len();
    let mean_px: Vec<f64> =
        (0..n_px).map(|i| last.iter().map(|im| f64::from(im.pixels[i].y)).sum::<f64>() / runs as f64).collect();
    let mut sorted = mean_px.clone();
    sorted.sort_by(f64::total_cmp);
    let median = sorted[n_px / 2];
    let region: Vec<usize> = (0..n_px).filter(|&i| mean_px[i] > 2.5 * median && mean_px[i] < 50.0 * median).collect();
    assert!(region.len() >= 3, "the caustic is found ({} pixels)", region.len());
    let (xs, ys): (Vec<f64>, Vec<f64>) = checkpoints
        .iter()
        .zip(&images)
        .map(|(&n, ims)| {
            let means: Vec<f64> =
                ims.iter().map(|im| region.iter().map(|&i| f64::from(im.pixels[i].y)).sum::<f64>()).collect();
            let (_, std) = mean_std(&means);
            (f64::from(n).ln(), (std * std).ln())
        })
        .unzip();
    let (mx, my) = (xs.iter().sum::<f64>() / 7.0, ys.iter().sum::<f64>() / 7.0);
    let sxx: f64 = xs.iter().map(|x| (x - mx).powi(2)).sum();
    let slope = xs.iter().zip(&ys).map(|(x, y)| (x - mx) * (y - my)).sum::<f64>() / sxx;
    let sigma = (2.0 / f64::from(runs as u32 - 1)).sqrt() / sxx.sqrt();
    assert!(
        slope > -1.0 - 4.0 * sigma && slope < -2.0 / 3.0 + 4.0 * sigma,
        "variance slope {slope:.3} (+- {sigma:.3}), expected between -1 and -2/3"
    );
}

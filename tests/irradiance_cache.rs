//! The irradiance cache against the gather it replaces: at camera gather
//! points on cornell-box, the interpolated indirect irradiance must agree
//! with a fine gather of the same point (the same rays a record takes, many
//! more of them) within the error Ward's accuracy a stands for.
//!
//! Ward's split-sphere model makes a the largest relative change of
//! irradiance a record may be carried across (w > 1 / a), and the
//! gradients remove its first-order part, so at a served point the
//! interpolation error is at most about a E, plus the noise of the records
//! (a few hundred rays each) and of the fine gather. The test measures, over
//! points spread over the image, the relative error of each against the
//! fine gather and bounds the median by a / 2, the 90th percentile by a and
//! the worst by 2 a,
//! after removing the noise both carry (measured: each point's fine gather
//! is taken twice with independent rays; their difference gives its noise).

mod common;
use photon_render::integrator::Quiet;
use photon_render::integrator::irradiance_cache::{CacheSettings, IrradianceCache, gather as cache_gather};
use photon_render::integrator::photon::PhotonIntegrator;
use photon_render::integrator::{RayCount, camera_sample, gather};
use photon_render::photon::Neighbors;
use photon_render::sampler::{Sampler, SamplerKind};
use photon_render::scene::{Overrides, load};

#[test]
fn interpolation_agrees_with_a_fine_gather_within_the_accuracy() {
    let o = Overrides { width: Some(64), height: Some(64), ..Overrides::default() };
    let loaded = load(&common::shipped("cornell-box.toml"), &o).unwrap();
    let (scene, mut settings) = (loaded.scene, loaded.settings);
    let a = settings.photons.irradiance_cache_accuracy;
    // The global map alone: the cache interpolates indirect light.
    settings.photons.caustic = 0;
    let mut pi = PhotonIntegrator::new(settings);
    pi.prepare(&scene, &Quiet).unwrap();
    let cache: &IrradianceCache = pi.cache.as_ref().expect("the scene uses an irradiance cache");
    let fine_rays = 4096;
    let settings = CacheSettings { accuracy: a, rays: fine_rays };
    let (mut errors, mut noise) = (Vec::new(), Vec::new());
    let mut served = 0;
    let mut found = Vec::new();
    let mut scratch = Neighbors::default();
    for y in (3..64).step_by(6) {
        for x in (3..64).step_by(6) {
            let (mut sampler, ray) = camera_sample(&scene, &pi.data.settings.sampling, x, y, 0);
            let mut rays = RayCount::default();
            let Some(g) = gather::walk(&scene, &pi.data, ray, &mut sampler, &mut rays).gather else { continue };
            if scene.material(&g.hit).lambert_albedo().is_none() {
                continue;
            }
            let n = gather::gather_normal(&g.hit, g.wo);
            let Some(e) = cache.lookup(g.hit.p, n, &mut found) else { continue };
            served += 1;
            let mut fine = |stream: u64| {
                let s = Sampler::new(SamplerKind::Independent, 99, stream, u64::from(y * 64 + x), 0);
                cache_gather(&scene, &pi.data, &g.hit, n, 0.0, &settings, s, &mut rays, &mut scratch).e.y
            };
            let (f1, f2) = (fine(1), fine(2));
            let reference = 0.5 * (f1 + f2);
            if reference <= 0.0 {
                continue;
            }
            errors.push(((e.y - reference) / reference).abs());
            // The mean of two has half the variance of one; |f1 - f2| / 2
            // has the standard deviation of that mean, up to sqrt(2 / pi).
            noise.push(((f1 - f2) / reference).abs() / 2.0);
        }
    }
    assert!(served > 80, "the cache serves most points ({served} served)");
    errors.sort_by(f32::total_cmp);
    noise.sort_by(f32::total_cmp);
    let pct = |v: &[f32], q: f32| v[((v.len() - 1) as f32 * q) as usize];
    let (median, p90, worst) = (pct(&errors, 0.5), pct(&errors, 0.9), pct(&errors, 1.0));
    let fine_noise = pct(&noise, 0.9);
    eprintln!(
        "{} points served: relative error median {median:.4}, 90th percentile {p90:.4}, worst {worst:.4}; \
         fine-gather noise (90th percentile) {fine_noise:.4}; a = {a}",
        errors.len()
    );
    assert!(fine_noise < 0.25 * a, "the fine gather must be much finer than the bound: {fine_noise}");
    assert!(median < 0.5 * a + fine_noise, "median relative error {median} vs a / 2 = {}", 0.5 * a);
    assert!(p90 < a + fine_noise, "90th percentile {p90} vs a = {a}");
    // No point at all may be off by more than twice the model's bound: one
    // that is was served across an occluder (a record reaching past the
    // light hung under the ceiling was off by 13x).
    assert!(worst < 2.0 * a + fine_noise, "worst relative error {worst} vs 2 a = {}", 2.0 * a);
}

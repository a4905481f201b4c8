//! Participating media: the volume photon pass's storage rate, and one
//! camera ray's volume-map gather by the beam estimate against Jensen's
//! ray march, on the shipped scenes' own maps.
//!
//! cargo bench --bench media
//!
//! - `volume-pass/SCENE`: the volume passes alone (the scene's volume and
//!   volume-caustic photons traced and both maps built); throughput in
//!   photons emitted.
//! - `gather/SCENE/beam` and `gather/SCENE/march`: the volume estimate
//!   along 256 camera rays through the image's centre column, each
//!   through the whole medium stretch to the surface behind (throughput in
//!   rays). The march takes the scene's `volume_step`.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use photon_render::color::Rgb;
use photon_render::math::Vec2;
use photon_render::photon::volume::VolumeMap;
use photon_render::photon::{Neighbors, PhotonPassOptions, photon_pass};
use photon_render::scene::{Loaded, Overrides, load};
use photon_render::settings::VolumeEstimate;
use std::hint::black_box;
use std::path::Path;

fn scene(name: &str) -> Loaded {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes").join(name);
    load(&path, &Overrides::default()).expect("shipped scene")
}

fn config() -> Criterion {
    Criterion::default().sample_size(10).measurement_time(std::time::Duration::from_secs(20))
}

fn volume_pass(c: &mut Criterion) {
    let mut g = c.benchmark_group("volume-pass");
    for name in ["sphere-in-fog.toml", "smoke.toml"] {
        let l = scene(name);
        let p = &l.settings.photons;
        g.throughput(Throughput::Elements(p.volume + p.volume_caustic));
        g.bench_function(name.trim_end_matches(".toml"), |b| {
            b.iter(|| {
                let maps =
                    photon_pass(&l.scene, &l.settings, 0, 0, PhotonPassOptions::default(), &|_| {}).expect("maps");
                black_box(maps.volume.len() + maps.volume_caustic.len())
            });
        });
    }
    g.finish();
}

fn gather(c: &mut Criterion) {
    let mut g = c.benchmark_group("gather");
    for name in ["sphere-in-fog.toml", "smoke.toml"] {
        let mut l = scene(name);
        for estimate in [VolumeEstimate::Beam, VolumeEstimate::March] {
            l.settings.photons.volume_estimate = estimate;
            let maps = photon_pass(&l.scene, &l.settings, 0, 0, PhotonPassOptions::default(), &|_| {}).expect("maps");
            let s = &l.scene;
            // The medium stretches of 256 camera rays down the centre column.
            let mut stretches = Vec::new();
            for i in 0..256 {
                let film = Vec2::new(0.5 * s.image.width as f32, (i as f32 + 0.5) / 256.0 * s.image.height as f32);
                let ray = s.camera.ray(film, Vec2::splat(0.5));
                s.pass(ray, s.camera_medium, |r, end, m| {
                    stretches.push((*r, end, m));
                    true
                });
            }
            let p = l.settings.photons.clone();
            let label = if estimate == VolumeEstimate::Beam { "beam" } else { "march" };
            g.throughput(Throughput::Elements(256));
            g.bench_function(format!("{}/{label}", name.trim_end_matches(".toml")), |b| {
                let mut scratch = Neighbors::default();
                b.iter(|| {
                    let mut sum = Rgb::ZERO;
                    for (r, end, m) in &stretches {
                        let medium = &s.media[*m as usize];
                        let phase = medium.phase();
                        let maps: [&VolumeMap; 2] = [&maps.volume, &maps.volume_caustic];
                        for map in maps {
                            sum += match estimate {
                                VolumeEstimate::Beam => {
                                    let sigma_t = medium.sigma_t(r.origin);
                                    map.beam(r, *end, phase, |t| (-sigma_t * t).exp())
                                }
                                VolumeEstimate::March => {
                                    let reach = end.min(20.0);
                                    let mut acc = Rgb::ZERO;
                                    let mut t = 0.5 * p.volume_step;
                                    while t < reach {
                                        acc += map.point(
                                            r.at(t),
                                            -r.dir,
                                            phase,
                                            p.volume_k as usize,
                                            p.volume_max_radius,
                                            &mut scratch,
                                        ) * p.volume_step;
                                        t += p.volume_step;
                                    }
                                    acc
                                }
                            };
                        }
                    }
                    black_box(sum)
                });
            });
        }
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = config();
    targets = volume_pass, gather
}
criterion_main!(benches);

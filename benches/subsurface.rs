//! The Jensen–Buhler evaluation on scenes/marble-bunny.toml (one thread):
//! spreading the sample points over the bunny, computing their irradiance
//! (shadow rays plus the global photon map), building the octree, and the
//! dipole sum per shading point by the hierarchy and by brute force over
//! every point, so the speed-up comes from one run.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use photon_render::bssrdf::irradiance::irradiance_at;
use photon_render::bssrdf::octree::{Octree, SamplePoint};
use photon_render::bssrdf::points::spread_points;
use photon_render::photon::EstimateParams;
use photon_render::photon::{PhotonPassOptions, photon_pass};
use photon_render::sampling::{Pass, Rng};
use photon_render::scene::{Overrides, load};
use std::hint::black_box;
use std::path::Path;

fn subsurface(c: &mut Criterion) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/marble-bunny.toml");
    let loaded = load(&path, &Overrides::default()).unwrap();
    let (scene, settings) = (&loaded.scene, &loaded.settings);
    let material = scene.materials.iter().position(|m| m.subsurface().is_some()).unwrap();
    let ss = scene.materials[material].subsurface().unwrap().clone();
    let spacing = ss.dipole.shortest_mean_free_path();
    let maps = photon_pass(scene, settings, settings.photons.global, 0, PhotonPassOptions::default(), &|_| {}).unwrap();
    let params = EstimateParams::of(&settings.photons);
    let spread = spread_points(scene, material as u32, spacing, 0);
    eprintln!("marble-bunny: {} sample points, spacing {spacing:.3e} units", spread.len());

    let mut g = c.benchmark_group("subsurface");
    g.sample_size(10);
    g.throughput(Throughput::Elements(spread.len() as u64));
    g.bench_function("spread-points/marble-bunny", |b| {
        b.iter(|| spread_points(scene, material as u32, spacing, 0).len());
    });
    let sub: Vec<_> = spread.iter().step_by(64).collect();
    g.throughput(Throughput::Elements(sub.len() as u64));
    g.bench_function("point-irradiance/marble-bunny", |b| {
        b.iter(|| {
            let mut scratch = photon_render::photon::Neighbors::default();
            let mut rng = Rng::new(0, Pass::Test, 0, 0);
            sub.iter()
                .map(|(h, _)| irradiance_at(scene, &maps.global, &ss, h, &params, &mut rng, &mut scratch).x)
                .sum::<f32>()
        });
    });
    let mut scratch = photon_render::photon::Neighbors::default();
    let mut rng = Rng::new(0, Pass::Test, 0, 0);
    let points: Vec<SamplePoint> = spread
        .iter()
        .map(|(h, a)| SamplePoint {
            p: h.p,
            area: *a,
            e: irradiance_at(scene, &maps.global, &ss, h, &params, &mut rng, &mut scratch),
        })
        .collect();
    g.throughput(Throughput::Elements(points.len() as u64));
    g.bench_function("octree-build/marble-bunny", |b| b.iter(|| Octree::build(points.clone()).node_count()));
    let tree = Octree::build(points);
    // Shading points: every 997th sample point (spread over the bunny).
    let xs: Vec<_> = tree.points().iter().step_by(997).map(|p| p.p).collect();
    let cutoff = (25.0 * ss.dipole.diffusion_length()) as f32;
    g.throughput(Throughput::Elements(xs.len() as u64));
    g.bench_function("dipole-sum/marble-bunny/hierarchy", |b| {
        b.iter(|| xs.iter().map(|&x| tree.exitance(black_box(x), &ss.dipole, ss.max_error, cutoff).x).sum::<f32>());
    });
    let few = &xs[..xs.len().min(20)];
    g.throughput(Throughput::Elements(few.len() as u64));
    g.bench_function("dipole-sum/marble-bunny/brute-force", |b| {
        b.iter(|| few.iter().map(|&x| tree.exitance_brute_force(black_box(x), &ss.dipole).x).sum::<f32>());
    });
    g.finish();
}

criterion_group!(benches, subsurface);
criterion_main!(benches);

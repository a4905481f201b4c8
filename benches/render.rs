//! Ray-casting and path-tracing throughput.
//!
//! - closest hit on the bunny (27,864 triangles) and on cornell-box, for
//!   incoherent rays: random origins inside the bounds, random directions;
//! - path-traced samples per second on cornell-box and smallpt (one
//!   thread), beside a plain double-precision, no-BVH, emission-only path
//!   tracer of the smallpt scene written here as the baseline.

use criterion::{BatchSize, Criterion, Throughput, criterion_group, criterion_main};
use photon_render::accel::Accel;
use photon_render::integrator::irradiance_cache::IrradianceCache;
use photon_render::integrator::path::PathTracer;
use photon_render::integrator::photon::PhotonIntegrator;
use photon_render::integrator::{Integrator, Quiet, RayCount};
use photon_render::math::{Ray, Vec2, Vec3};
use photon_render::photon::EstimateParams;
use photon_render::photon::{PhotonPassOptions, photon_pass};
use photon_render::render::render_prepared;
use photon_render::sampler::Sampler;
use photon_render::sampling::{Pass, Rng, uniform_sphere};
use photon_render::scene::{Loaded, Overrides, load};
use photon_render::shape::Geometry;
use std::hint::black_box;
use std::path::Path;

fn scene(name: &str) -> Loaded {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes").join(name);
    load(&path, &Overrides::default()).unwrap()
}

/// Incoherent rays: random origins inside `lo..hi`, random directions.
fn random_rays_in(lo: Vec3, hi: Vec3, n: usize, seed: u64) -> Vec<Ray> {
    let mut rng = Rng::new(seed, Pass::Test, 0, 0);
    (0..n)
        .map(|_| {
            let t = Vec3::new(rng.f32(), rng.f32(), rng.f32());
            Ray::new(lo + (hi - lo) * t, uniform_sphere(rng.vec2()))
        })
        .collect()
}

fn closest_hit(c: &mut Criterion) {
    let mut g = c.benchmark_group("closest_hit");
    // The bunny mesh alone: our accelerator (BVH4 over obvhs's BVH2, affine
    // triangle test) beside obvhs's CWBVH with its own triangle test.
    let s = scene("bunny.toml").scene;
    let Geometry::Mesh(mesh) = &s.geometry[0] else { panic!("bunny.toml: shape 0 is the bunny") };

    let (lo, hi) = mesh.positions.iter().fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(l, h), p| (l.min(*p), h.max(*p)));
    let rays = random_rays_in(lo, hi, 100_000, 2);
    g.throughput(Throughput::Elements(rays.len() as u64));
    let accel = Accel::build(&[Geometry::Mesh(mesh.clone())]);
    g.bench_function("bunny", |b| b.iter(|| rays.iter().filter(|r| accel.intersect(black_box(r)).is_some()).count()));
    let tris: Vec<obvhs::triangle::Triangle> = (0..mesh.triangles.len())
        .map(|i| {
            let t = mesh.triangle(i);
            obvhs::triangle::Triangle { v0: t.v0.into(), v1: (t.v0 + t.e1).into(), v2: (t.v0 + t.e2).into() }
        })
        .collect();
    let cw = obvhs::cwbvh::builder::build_cwbvh_from_tris(
        &tris,
        obvhs::BvhBuildParams::medium_build(),
        &mut std::time::Duration::default(),
    );
    let ordered: Vec<_> = cw.primitive_indices.iter().map(|&i| tris[i as usize]).collect();
    g.bench_function("bunny-obvhs-cwbvh", |b| {
        b.iter(|| {
            rays.iter()
                .filter(|r| {
                    let ray = obvhs::ray::Ray::new_inf(r.origin.into(), r.dir.into());
                    let mut hit = obvhs::ray::RayHit::none();
                    cw.ray_traverse(ray, &mut hit, |ray, id| ordered[id].intersect(ray))
                })
                .count()
        });
    });
    let s = scene("cornell-box.toml").scene;
    let rays = random_rays_in(s.bounds.0, s.bounds.1, 100_000, 1);
    g.bench_function("cornell-box", |b| {
        b.iter(|| rays.iter().filter(|r| s.accel().intersect(black_box(r)).is_some()).count())
    });
    g.finish();
}

fn path_samples(c: &mut Criterion) {
    let mut g = c.benchmark_group("path_samples");
    g.sample_size(10);
    for name in ["cornell-box.toml", "smallpt.toml"] {
        let Loaded { scene: s, settings, .. } = scene(name);
        let tracer = PathTracer { settings };
        let n = 20_000u64;
        g.throughput(Throughput::Elements(n));
        g.bench_function(name.trim_end_matches(".toml"), |b| {
            b.iter_batched(
                || (),
                |()| {
                    let mut rays = RayCount::default();
                    let mut sum = Vec3::ZERO;
                    for i in 0..n {
                        let mut sampler = Sampler::new(tracer.settings.sampling.sampler, 0, Pass::Camera as u64, i, 0);
                        let u = sampler.get_2d();
                        let film = Vec2::new(u.x * s.image.width as f32, u.y * s.image.height as f32);
                        sum += tracer.radiance(&s, s.camera.ray(film, sampler.get_2d()), &mut sampler, &mut rays);
                    }
                    sum
                },
                BatchSize::SmallInput,
            );
        });
    }
    g.bench_function("smallpt-baseline-f64-no-bvh", |b| {
        let n = 20_000u64;
        b.iter(|| (0..n).map(baseline::radiance_sample).sum::<f64>());
    });
    g.finish();
}

/// A plain smallpt-style path tracer of the smallpt scene: f64, spheres
/// tested one by one, no light sampling (paths count emission they hit),
/// Russian roulette by the max colour component after depth 5, Schlick
/// Fresnel. Written for this comparison; it returns luminance only.
mod baseline {
    type V = [f64; 3];
    fn add(a: V, b: V) -> V {
        [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
    }
    fn sub(a: V, b: V) -> V {
        [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
    }
    fn mul(a: V, s: f64) -> V {
        [a[0] * s, a[1] * s, a[2] * s]
    }
    fn had(a: V, b: V) -> V {
        [a[0] * b[0], a[1] * b[1], a[2] * b[2]]
    }
    fn dot(a: V, b: V) -> f64 {
        a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
    }
    fn norm(a: V) -> V {
        mul(a, 1.0 / dot(a, a).sqrt())
    }
    fn cross(a: V, b: V) -> V {
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    }
    #[derive(Clone, Copy)]
    enum Kind {
        Diffuse,
        Mirror,
        Glass,
    }
    struct Ball {
        r: f64,
        c: V,
        e: V,
        col: V,
        kind: Kind,
    }
    const fn ball(r: f64, c: V, e: V, col: V, kind: Kind) -> Ball {
        Ball { r, c, e, col, kind }
    }
    const BALLS: [Ball; 9] = [
        ball(1e5, [1e5 + 1.0, 40.8, 81.6], [0.0; 3], [0.75, 0.25, 0.25], Kind::Diffuse),
        ball(1e5, [-1e5 + 99.0, 40.8, 81.6], [0.0; 3], [0.25, 0.25, 0.75], Kind::Diffuse),
        ball(1e5, [50.0, 40.8, 1e5], [0.0; 3], [0.75; 3], Kind::Diffuse),
        ball(1e5, [50.0, 40.8, -1e5 + 170.0], [0.0; 3], [0.0; 3], Kind::Diffuse),
        ball(1e5, [50.0, 1e5, 81.6], [0.0; 3], [0.75; 3], Kind::Diffuse),
        ball(1e5, [50.0, -1e5 + 81.6, 81.6], [0.0; 3], [0.75; 3], Kind::Diffuse),
        ball(16.5, [27.0, 16.5, 47.0], [0.0; 3], [0.999; 3], Kind::Mirror),
        ball(16.5, [73.0, 16.5, 78.0], [0.0; 3], [0.999; 3], Kind::Glass),
        ball(600.0, [50.0, 681.6 - 0.27, 81.6], [12.0; 3], [0.0; 3], Kind::Diffuse),
    ];
    fn hit(o: V, d: V) -> Option<(f64, usize)> {
        let mut best: Option<(f64, usize)> = None;
        for (i, b) in BALLS.iter().enumerate() {
            let op = sub(b.c, o);
            let bb = dot(op, d);
            let det = bb * bb - dot(op, op) + b.r * b.r;
            if det < 0.0 {
                continue;
            }
            let s = det.sqrt();
            let t = if bb - s > 1e-4 {
                bb - s
            } else if bb + s > 1e-4 {
                bb + s
            } else {
                continue;
            };
            if best.is_none_or(|(bt, _)| t < bt) {
                best = Some((t, i));
            }
        }
        best
    }
    /// One camera path through a pseudo-random pixel.
    pub fn radiance_sample(i: u64) -> f64 {
        let mut rng = photon_render::sampling::Rng::new(9, photon_render::sampling::Pass::Test, i, 0);
        let mut u = || f64::from(rng.f32());
        let cam_o = [50.0, 52.0, 295.6];
        let cam_d = norm([0.0, -0.042612, -1.0]);
        let cx = [1024.0 * 0.5135 / 768.0, 0.0, 0.0];
        let cy = mul(norm(cross(cx, cam_d)), 0.5135);
        let d = norm(add(add(mul(cx, u() - 0.5), mul(cy, u() - 0.5)), cam_d));
        let (mut o, mut d) = (add(cam_o, mul(d, 140.0)), d);
        let (mut l, mut f) = ([0.0; 3], [1.0; 3]);
        for depth in 0.. {
            let Some((t, id)) = hit(o, d) else { break };
            let b = &BALLS[id];
            let x = add(o, mul(d, t));
            let n = norm(sub(x, b.c));
            let nl = if dot(n, d) < 0.0 { n } else { mul(n, -1.0) };
            l = add(l, had(f, b.e));
            let mut col = b.col;
            let p = col[0].max(col[1]).max(col[2]);
            if depth > 5 {
                if u() < p && depth < 64 {
                    col = mul(col, 1.0 / p);
                } else {
                    break;
                }
            }
            f = had(f, col);
            o = x;
            match b.kind {
                Kind::Diffuse => {
                    let (r1, r2) = (2.0 * std::f64::consts::PI * u(), u());
                    let r2s = r2.sqrt();
                    let w = nl;
                    let a = if w[0].abs() > 0.1 { [0.0, 1.0, 0.0] } else { [1.0, 0.0, 0.0] };
                    let uu = norm(cross(a, w));
                    let v = cross(w, uu);
                    d = norm(add(add(mul(uu, r1.cos() * r2s), mul(v, r1.sin() * r2s)), mul(w, (1.0 - r2).sqrt())));
                }
                Kind::Mirror => d = sub(d, mul(n, 2.0 * dot(n, d))),
                Kind::Glass => {
                    let refl = sub(d, mul(n, 2.0 * dot(n, d)));
                    let into = dot(n, nl) > 0.0;
                    let (nc, nt) = (1.0, 1.5);
                    let nnt = if into { nc / nt } else { nt / nc };
                    let ddn = dot(d, nl);
                    let cos2t = 1.0 - nnt * nnt * (1.0 - ddn * ddn);
                    if cos2t < 0.0 {
                        d = refl;
                        continue;
                    }
                    let sign = if into { 1.0 } else { -1.0 };
                    let tdir = norm(sub(mul(d, nnt), mul(n, sign * (ddn * nnt + cos2t.sqrt()))));
                    let (a, bb) = (nt - nc, nt + nc);
                    let r0 = a * a / (bb * bb);
                    let c = 1.0 - if into { -ddn } else { dot(tdir, n) };
                    let re = r0 + (1.0 - r0) * c.powi(5);
                    let p = 0.25 + 0.5 * re;
                    if u() < p {
                        f = mul(f, re / p);
                        d = refl;
                    } else {
                        f = mul(f, (1.0 - re) / (1.0 - p));
                        d = tdir;
                    }
                }
            }
        }
        0.2126 * l[0] + 0.7152 * l[1] + 0.0722 * l[2]
    }
}

/// The photon integrator on cornell-caustics, 2 threads: the photon pass
/// (stored photons per second: 200k global + 1M caustic emitted), with and
/// without the irradiance precomputation it includes by default, and the
/// gather pass (camera samples per second at 64 x 64, 16 spp), with and
/// without precomputed irradiance.
fn photon_integrator(c: &mut Criterion) {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
    let Loaded { scene: s, settings, .. } = scene("cornell-caustics.toml");
    let (global, caustic) = (settings.photons.global, settings.photons.caustic);
    let mut g = c.benchmark_group("photon");
    g.sample_size(10);
    let options = PhotonPassOptions::for_settings(&settings.photons);
    let stored = {
        let m = pool.install(|| photon_pass(&s, &settings, global, caustic, options, &|_| {})).unwrap();
        (m.global.len() + m.caustic.len()) as u64
    };
    g.throughput(Throughput::Elements(stored));
    g.bench_function("photon-pass/cornell-caustics/2-threads", |b| {
        b.iter(|| pool.install(|| photon_pass(&s, &settings, global, caustic, options, &|_| {})).unwrap().global.len());
    });
    // Tracing and map building alone, without the irradiance precomputation.
    let trace_only = PhotonPassOptions { precompute_irradiance: None, ..options };
    g.bench_function("photon-pass/cornell-caustics/2-threads/no-precompute", |b| {
        b.iter(|| {
            pool.install(|| photon_pass(&s, &settings, global, caustic, trace_only, &|_| {})).unwrap().global.len()
        });
    });
    let small = Overrides { width: Some(64), height: Some(64), ..Overrides::default() };
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/cornell-caustics.toml");
    let Loaded { scene: s, settings, .. } = load(&path, &small).unwrap();
    g.throughput(Throughput::Elements(u64::from(64 * 64 * settings.sampling.spp)));
    for precompute in [true, false] {
        let opts = PhotonPassOptions {
            precompute_irradiance: precompute.then(|| EstimateParams::of(&settings.photons)),
            ..options
        };
        let mut pi = PhotonIntegrator::new(settings.clone());
        pi.data.maps = pool.install(|| photon_pass(&s, &settings, global, caustic, opts, &|_| {})).unwrap();
        let mut integrator = Integrator::Photon(Box::new(pi));
        let name = if precompute {
            "gather/cornell-caustics/precomputed-irradiance"
        } else {
            "gather/cornell-caustics/full-estimates"
        };
        // Each iteration builds the irradiance cache and renders, as a
        // render after its photon pass does.
        g.bench_function(name, |b| {
            b.iter(|| {
                pool.install(|| {
                    if let Integrator::Photon(p) = &mut integrator {
                        p.cache = None;
                        p.cache = Some(IrradianceCache::build(&s, &p.data).unwrap());
                    }
                    render_prepared(&s, &integrator, &Quiet).unwrap().stats.rays.total
                })
            });
        });
    }
    g.finish();
}

criterion_group!(benches, closest_hit, path_samples, photon_integrator);
criterion_main!(benches);

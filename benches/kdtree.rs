//! Photon-map queries: build, k-nearest (k = 50, 100, 200) and radius
//! queries on 100k, 1M and 4M photons, spread uniformly in a cube or over
//! Cornell-box walls with a caustic blob, with queries in random or
//! coherent (Morton) order, on 1 thread (the bench's own) and 2 (a rayon
//! pool); beside brute force (100k)
//! and a uniform hash grid, so ratios come from one run; and the full
//! radiance estimate (query + payload decode + BRDF).

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use photon_render::color::Rgb;
use photon_render::math::Vec3;
use photon_render::photon::{EstimateParams, Neighbors, Photon, PhotonMap};
use photon_render::sampling::{Pass, Rng, uniform_sphere};
use photon_render::settings::Filter;
use rayon::prelude::*;
use std::time::Duration;

const QUERIES: usize = 10_000;

#[derive(Clone, Copy)]
enum Spread {
    Cube,
    Walls,
}

impl Spread {
    fn name(self) -> &'static str {
        match self {
            Spread::Cube => "cube",
            Spread::Walls => "walls",
        }
    }

    /// A point and its surface normal (walls) or a random normal (cube).
    fn sample(self, rng: &mut Rng) -> (Vec3, Vec3) {
        match self {
            Spread::Cube => (Vec3::new(rng.f32(), rng.f32(), rng.f32()) * 2.0 - 1.0, uniform_sphere(rng.vec2())),
            Spread::Walls => {
                // 20 % in a caustic blob on the floor (sigma 0.05), the rest
                // uniform over the five walls of the [-1, 1]^3 room.
                if rng.f32() < 0.2 {
                    let g = photon_render::sampling::concentric_disk(rng.vec2()) * 0.1;
                    return (Vec3::new(0.45 + g.x, -1.0, 0.25 + g.y), Vec3::Y);
                }
                let (a, b) = (rng.f32() * 2.0 - 1.0, rng.f32() * 2.0 - 1.0);
                match rng.below(5) {
                    0 => (Vec3::new(a, -1.0, b), Vec3::Y),
                    1 => (Vec3::new(a, 1.0, b), -Vec3::Y),
                    2 => (Vec3::new(a, b, -1.0), Vec3::Z),
                    3 => (Vec3::new(-1.0, a, b), Vec3::X),
                    _ => (Vec3::new(1.0, a, b), -Vec3::X),
                }
            }
        }
    }
}

fn photons(spread: Spread, n: usize) -> Vec<Photon> {
    let mut rng = Rng::new(1, Pass::Test, n as u64, 0);
    (0..n)
        .map(|_| {
            let (p, nrm) = spread.sample(&mut rng);
            Photon::new(p, nrm, Rgb::splat(1e-6), [0.5; 3], 0)
        })
        .collect()
}

/// Morton key of a point of [-1, 1]^3, 10 bits per axis.
fn morton_key(p: Vec3) -> u32 {
    let spread = |v: f32| {
        let mut x = (((v + 1.0) * 0.5).clamp(0.0, 1.0) * 1023.0) as u32;
        x = (x | x << 16) & 0x0300_00ff;
        x = (x | x << 8) & 0x0300_f00f;
        x = (x | x << 4) & 0x030c_30c3;
        (x | x << 2) & 0x0924_9249
    };
    spread(p.x) | spread(p.y) << 1 | spread(p.z) << 2
}

/// Query points with normals: random order, or sorted along a Morton curve.
fn queries(spread: Spread, coherent: bool) -> Vec<(Vec3, Vec3)> {
    let mut rng = Rng::new(2, Pass::Test, 0, 0);
    let mut q: Vec<(Vec3, Vec3)> = (0..QUERIES).map(|_| spread.sample(&mut rng)).collect();
    if coherent {
        q.sort_by_key(|(p, _)| morton_key(*p));
    }
    q
}

/// The baseline: photons bucketed in a uniform grid of cells of about the
/// k-nearest radius; a query scans rings of cells outward until the k-th
/// distance is inside the scanned cube.
struct HashGrid {
    lo: Vec3,
    cell: f32,
    dims: [usize; 3],
    starts: Vec<u32>,
    points: Vec<Vec3>,
}

impl HashGrid {
    fn new(pts: &[Vec3], cell: f32) -> Self {
        let lo = pts.iter().fold(Vec3::INFINITY, |l, p| l.min(*p));
        let hi = pts.iter().fold(Vec3::NEG_INFINITY, |h, p| h.max(*p));
        let d = ((hi - lo) / cell).ceil().max(Vec3::ONE);
        let dims = [d.x as usize, d.y as usize, d.z as usize];
        let mut g = HashGrid { lo, cell, dims, starts: vec![0; dims[0] * dims[1] * dims[2] + 1], points: Vec::new() };
        let ids: Vec<usize> = pts.iter().map(|p| g.cell_of(*p)).collect();
        for &c in &ids {
            g.starts[c + 1] += 1;
        }
        for i in 1..g.starts.len() {
            g.starts[i] += g.starts[i - 1];
        }
        let mut fill = g.starts.clone();
        g.points = vec![Vec3::ZERO; pts.len()];
        for (p, &c) in pts.iter().zip(&ids) {
            g.points[fill[c] as usize] = *p;
            fill[c] += 1;
        }
        g
    }

    fn coords(&self, p: Vec3) -> [usize; 3] {
        let c = ((p - self.lo) / self.cell).floor().max(Vec3::ZERO);
        [
            (c.x as usize).min(self.dims[0] - 1),
            (c.y as usize).min(self.dims[1] - 1),
            (c.z as usize).min(self.dims[2] - 1),
        ]
    }

    fn cell_of(&self, p: Vec3) -> usize {
        let [x, y, z] = self.coords(p);
        (z * self.dims[1] + y) * self.dims[0] + x
    }

    /// Squared distance to the k-th nearest point.
    fn knn(&self, x: Vec3, k: usize, heap: &mut Vec<f32>) -> f32 {
        heap.clear();
        let c = self.coords(x);
        for ring in 0.. {
            let lo: Vec<usize> = (0..3).map(|a| c[a].saturating_sub(ring)).collect();
            let hi: Vec<usize> = (0..3).map(|a| (c[a] + ring).min(self.dims[a] - 1)).collect();
            for z in lo[2]..=hi[2] {
                for y in lo[1]..=hi[1] {
                    for xx in lo[0]..=hi[0] {
                        let on_shell = [xx, y, z].iter().zip(&c).any(|(v, cc)| v.abs_diff(*cc) == ring);
                        if !on_shell {
                            continue;
                        }
                        let id = (z * self.dims[1] + y) * self.dims[0] + xx;
                        for p in &self.points[self.starts[id] as usize..self.starts[id + 1] as usize] {
                            heap.push((*p - x).length_squared());
                        }
                    }
                }
            }
            if heap.len() >= k {
                heap.select_nth_unstable_by(k - 1, f32::total_cmp);
                let kth = heap[k - 1];
                heap.truncate(k);
                // Everything within `ring` cells of the query's cell is seen.
                let covered = ring as f32 * self.cell;
                if kth <= covered * covered {
                    return kth;
                }
            }
            if lo.iter().all(|&v| v == 0) && (0..3).all(|a| hi[a] == self.dims[a] - 1) {
                return heap.iter().copied().fold(0.0, f32::max);
            }
        }
        unreachable!()
    }
}

fn config() -> Criterion {
    Criterion::default()
        .sample_size(10)
        .measurement_time(Duration::from_secs(2))
        .warm_up_time(Duration::from_millis(500))
}

fn build(c: &mut Criterion) {
    let mut g = c.benchmark_group("build");
    g.sample_size(10);
    for spread in [Spread::Cube, Spread::Walls] {
        for n in [100_000, 1_000_000, 4_000_000] {
            let ph = photons(spread, n);
            g.throughput(Throughput::Elements(n as u64));
            g.bench_with_input(BenchmarkId::new(spread.name(), n), &ph, |b, ph| {
                b.iter(|| PhotonMap::build(ph.clone(), n as u64).unwrap().len());
            });
        }
    }
    g.finish();
}

fn knn_queries(c: &mut Criterion) {
    let two = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
    let mut g = c.benchmark_group("knn");
    g.throughput(Throughput::Elements(QUERIES as u64));
    for spread in [Spread::Cube, Spread::Walls] {
        for n in [100_000, 1_000_000, 4_000_000] {
            let map = PhotonMap::build(photons(spread, n), n as u64).unwrap();
            for coherent in [false, true] {
                let q = queries(spread, coherent);
                let order = if coherent { "coherent" } else { "random" };
                let ks: &[usize] = if n == 1_000_000 && coherent { &[50, 100, 200] } else { &[50] };
                for &k in ks {
                    let id = format!("{}/{n}/{order}/k{k}", spread.name());
                    g.bench_function(id, |b| {
                        let mut out = Neighbors::default();
                        b.iter(|| {
                            q.iter()
                                .map(|(x, _)| {
                                    map.nearest(*x, k, f32::INFINITY, &mut out);
                                    out.len()
                                })
                                .sum::<usize>()
                        });
                    });
                }
                if n == 1_000_000 && coherent {
                    g.bench_function(format!("{}/{n}/{order}/k50/2-threads", spread.name()), |b| {
                        b.iter(|| {
                            two.install(|| {
                                q.par_chunks(256)
                                    .map_init(Neighbors::default, |out: &mut Neighbors, chunk| {
                                        chunk
                                            .iter()
                                            .map(|(x, _)| {
                                                map.nearest(*x, 50, f32::INFINITY, out);
                                                out.len()
                                            })
                                            .sum::<usize>()
                                    })
                                    .sum::<usize>()
                            })
                        });
                    });
                    // Radius query sized to find ~50 photons on average.
                    let r2 = radius2_for(&map, &q, 50);
                    g.bench_function(format!("{}/{n}/{order}/radius50", spread.name()), |b| {
                        let mut out = Neighbors::default();
                        b.iter(|| {
                            q.iter()
                                .map(|(x, _)| {
                                    map.within(*x, r2, &mut out);
                                    out.len()
                                })
                                .sum::<usize>()
                        });
                    });
                    // The full radiance estimate: query + decode + Lambert BRDF.
                    let params = EstimateParams { k: 50, max_radius: f32::INFINITY, filter: Filter::Cone, disc: true };
                    let f = Rgb::splat(0.5 / std::f32::consts::PI);
                    g.bench_function(format!("{}/{n}/{order}/k50/estimate", spread.name()), |b| {
                        let mut out = Neighbors::default();
                        b.iter(|| q.iter().map(|(x, n)| map.estimate(*x, *n, &params, &mut out, |_| f).x).sum::<f32>());
                    });
                    // The hash-grid baseline, cells of about the k = 50 radius.
                    let pts: Vec<Vec3> = map.photons().iter().map(Photon::pos).collect();
                    let grid = HashGrid::new(&pts, r2.sqrt());
                    g.bench_function(format!("{}/{n}/{order}/k50/hash-grid", spread.name()), |b| {
                        let mut heap = Vec::new();
                        b.iter(|| q.iter().map(|(x, _)| grid.knn(*x, 50, &mut heap)).sum::<f32>());
                    });
                }
                if n == 100_000 && !coherent {
                    let pts: Vec<Vec3> = map.photons().iter().map(Photon::pos).collect();
                    let few = &q[..100];
                    g.throughput(Throughput::Elements(few.len() as u64));
                    g.bench_function(format!("{}/{n}/{order}/k50/brute-force", spread.name()), |b| {
                        let mut d = Vec::with_capacity(pts.len());
                        b.iter(|| {
                            few.iter()
                                .map(|(x, _)| {
                                    d.clear();
                                    d.extend(pts.iter().map(|p| (*p - *x).length_squared()));
                                    *d.select_nth_unstable_by(49, f32::total_cmp).1
                                })
                                .sum::<f32>()
                        });
                    });
                    g.throughput(Throughput::Elements(QUERIES as u64));
                }
            }
        }
    }
    g.finish();
}

/// Squared radius within which `map` holds `k` photons around the average query.
fn radius2_for(map: &PhotonMap, q: &[(Vec3, Vec3)], k: usize) -> f32 {
    let mut out = Neighbors::default();
    let mut sum = 0.0;
    for (x, _) in q.iter().take(200) {
        map.nearest(*x, k, f32::INFINITY, &mut out);
        sum += out.iter().map(|n| n.d2).fold(0.0, f32::max);
    }
    sum / 200.0
}

criterion_group! {
    name = benches;
    config = config();
    targets = build, knn_queries
}
criterion_main!(benches);

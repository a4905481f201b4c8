//! A photon map: a kiddo kd-tree (immutable layout, Eytzinger stems, arena
//! leaves of 4) over the photons' positions, whose items are the rest of
//! each photon's record ([`PhotonData`], 8 bytes), so a photon costs its
//! position and its data once, in the leaf that a query reads anyway:
//! about 25 bytes in all, against 20 for the record alone. k-nearest and
//! radius queries, and the radiance estimate
//!
//! L(x, w) = sum_p f(x, w_p, w) dPhi_p w_p / (c pi r^2)
//!
//! with the box ("none"), cone or Gaussian filter, each normalised (c is the
//! filter's integral over the unit disc divided by pi) so that a uniform
//! photon density gives the same answer whatever the filter.
//!
//! Choices made here, and why:
//! - r is the distance to the k-th nearest photon (capped by `max_radius`).
//!   That photon only defines the radius and is not summed: the count inside
//!   the open disc, (k - 1) / (pi r^2), is the unbiased density estimate for
//!   uniformly scattered photons, where k / (pi r^2) overestimates by k/(k-1).
//!   (The cone and Gaussian filters give it zero weight anyway.)
//! - Photons arriving from behind the surface are rejected.
//! - Disc gathering: photons farther than a quarter of r from the tangent
//!   plane are rejected, so a corner does not gather the photons of the
//!   perpendicular wall (the sphere is compressed into a disc; a quarter of
//!   r keeps curved surfaces of radius >= 2r whole).
//! - The tree is built in parallel (kiddo's construction partitions on the
//!   current rayon pool); the build is deterministic, so the same photons
//!   give the same tree at any thread count.

use super::record::{Photon, PhotonData};
use crate::color::Rgb;
use crate::math::Vec3;
use crate::settings::{Filter, PhotonSettings};
use kiddo::leaf_strategy::VecOfArenas;
use kiddo::{Eytzinger, KdTree, SquaredEuclidean};
use rayon::prelude::*;
use std::f32::consts::PI;
use std::num::NonZero;

/// Points per leaf: measured on 1M photons on the Cornell walls, coherent
/// queries, 4 per leaf answered k = 50 at 1.5x the speed of kiddo's
/// default 32 (photons lie on surfaces, where small leaves prune best).
const LEAF: usize = 4;

/// A kd-tree over positions with items of type `T` in its leaves.
pub type Tree<T> = KdTree<f32, T, Eytzinger, VecOfArenas<f32, T, 3, LEAF>, 3, LEAF>;

/// The photon map's tree: photon data at photon positions.
pub type PhotonTree = Tree<PhotonData>;

/// Half-thickness of the gather disc, as a fraction of the radius.
pub const DISC_THICKNESS: f32 = 0.25;

/// Jensen's Gaussian filter constants (Pavicic).
const GAUSS_ALPHA: f32 = 0.918;
const GAUSS_BETA: f32 = 1.953;

/// A photon found by a query: its position, data and squared distance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Neighbor {
    /// Where it landed.
    pub pos: Vec3,
    /// The rest of its record.
    pub data: PhotonData,
    /// Squared distance to the query point.
    pub d2: f32,
}

impl Neighbor {
    /// A total order: nearest first, ties broken by the record and then
    /// the position, so no two distinct photons compare equal.
    fn canonical(a: &Neighbor, b: &Neighbor) -> std::cmp::Ordering {
        let bits = |p: Vec3| p.to_array().map(f32::to_bits);
        a.d2.total_cmp(&b.d2).then(a.data.cmp(&b.data)).then_with(|| bits(a.pos).cmp(&bits(b.pos)))
    }
}

/// A query's result buffer, reused from one query to the next (one per
/// thread), and the k-th distance of its last k-nearest query, which the
/// next starts from (see [`PhotonMap::nearest`]).
#[derive(Debug, Clone, Default)]
pub struct Neighbors {
    list: Vec<Neighbor>,
    hint: f32,
}

impl std::ops::Deref for Neighbors {
    type Target = [Neighbor];

    fn deref(&self) -> &[Neighbor] {
        &self.list
    }
}

/// How to form a density estimate.
#[derive(Debug, Clone, Copy)]
pub struct EstimateParams {
    /// Photons per estimate (>= 1).
    pub k: usize,
    /// Largest gather radius.
    pub max_radius: f32,
    /// Kernel.
    pub filter: Filter,
    /// Reject photons far from the tangent plane.
    pub disc: bool,
}

/// Photons in a kd-tree.
#[derive(Debug, Default)]
pub struct PhotonMap {
    tree: Option<PhotonTree>,
    /// Photons emitted to build it.
    pub emitted: u64,
    /// Seconds to build the tree.
    pub build_seconds: f64,
}

/// Most photons one map may store (kiddo's construction indexes with u32).
pub const MAX_STORED: usize = u32::MAX as usize;

/// Build a tree over `source`, each entry's position from `pos` and item
/// from `item` (none for an empty source), in parallel.
///
/// # Errors
/// kiddo's build failure, as a message.
pub fn build_tree<X: Sync, T: Copy + std::fmt::Debug + Default + Send + Sync + 'static>(
    source: &[X],
    pos: impl Fn(&X) -> [f32; 3] + Sync,
    item: impl Fn(usize, &X) -> T,
) -> Result<Option<Tree<T>>, String> {
    if source.is_empty() {
        return Ok(None);
    }
    Tree::new_from_source_parallel(source, |x, dim| pos(x)[dim], item)
        .map(Some)
        .map_err(|e| format!("the kd-tree cannot be built ({e})"))
}

/// Cells per axis of the Morton curve (21 bits each, in a u64).
const MORTON_CELLS: f32 = 2_097_151.0;

/// Sort `items` along a Morton curve through their positions (`pos`), in
/// parallel; equal keys keep their order, so the result is deterministic.
pub fn morton_order<T: Send + Sync>(items: &mut [T], pos: impl Fn(&T) -> Vec3 + Sync) {
    let (lo, hi) = items
        .par_iter()
        .map(|t| (pos(t), pos(t)))
        .reduce(|| (Vec3::INFINITY, Vec3::NEG_INFINITY), |a, b| (a.0.min(b.0), a.1.max(b.1)));
    let scale = Vec3::splat(MORTON_CELLS) / (hi - lo).max(Vec3::splat(1e-30));
    items.par_sort_by_cached_key(|t| morton(((pos(t) - lo) * scale).clamp(Vec3::ZERO, Vec3::splat(MORTON_CELLS))));
}

/// Morton key of a point given in cells (0 to [`MORTON_CELLS`] per axis).
fn morton(q: Vec3) -> u64 {
    fn spread(v: u32) -> u64 {
        let mut x = u64::from(v) & 0x1f_ffff;
        x = (x | x << 32) & 0x1f_0000_0000_ffff;
        x = (x | x << 16) & 0x1f_0000_ff00_00ff;
        x = (x | x << 8) & 0x100f_00f0_0f00_f00f;
        x = (x | x << 4) & 0x10c3_0c30_c30c_30c3;
        (x | x << 2) & 0x1249_2492_4924_9249
    }
    spread(q.x as u32) | spread(q.y as u32) << 1 | spread(q.z as u32) << 2
}

impl EstimateParams {
    /// The estimate the `[photons]` settings ask for (disc gathering on).
    #[must_use]
    pub fn of(settings: &PhotonSettings) -> Self {
        EstimateParams { k: settings.k as usize, max_radius: settings.max_radius, filter: settings.filter, disc: true }
    }
}

impl PhotonMap {
    /// The map of `photons` (consumed: the tree takes over their data).
    ///
    /// # Errors
    /// More than [`MAX_STORED`] photons, or the tree cannot be built: a
    /// message naming the cause.
    pub fn build(mut photons: Vec<Photon>, emitted: u64) -> Result<Self, String> {
        if photons.len() > MAX_STORED {
            return Err(format!("{} photons stored, more than the {MAX_STORED} a map can index", photons.len()));
        }
        let start = std::time::Instant::now();
        // In Morton order the tree builds in half the time (its partitions
        // walk memory in order) and its leaves come out in spatial order.
        let (lo, hi) = photons
            .par_iter()
            .map(|p| (p.pos(), p.pos()))
            .reduce(|| (Vec3::INFINITY, Vec3::NEG_INFINITY), |a, b| (a.0.min(b.0), a.1.max(b.1)));
        let scale = Vec3::splat(MORTON_CELLS) / (hi - lo).max(Vec3::splat(1e-30));
        photons
            .par_sort_by_cached_key(|p| morton(((p.pos() - lo) * scale).clamp(Vec3::ZERO, Vec3::splat(MORTON_CELLS))));
        let tree = build_tree(&photons, |p| p.position, |_, p| p.data)?;
        drop(photons);
        Ok(PhotonMap { tree, emitted, build_seconds: start.elapsed().as_secs_f64() })
    }

    /// Every stored photon, in the tree's order.
    #[must_use]
    pub fn photons(&self) -> Vec<Photon> {
        self.tree
            .as_ref()
            .map_or_else(Vec::new, |t| t.iter().map(|(data, position)| Photon { position, data }).collect())
    }

    /// Number of stored photons.
    #[must_use]
    pub fn len(&self) -> usize {
        self.tree.as_ref().map_or(0, KdTree::size)
    }

    /// Whether no photon is stored.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Memory held, by the layout: per photon its position (12 bytes) and
    /// data (8); per leaf its extent (16) and its stem's split value (4).
    #[must_use]
    pub fn bytes(&self) -> u64 {
        self.tree.as_ref().map_or(0, |t| (t.size() * 20 + t.leaf_count() * 20) as u64)
    }

    /// The (up to) `k` photons nearest `x` within squared distance `max_d2`,
    /// in no particular order, into `out` (cleared first).
    ///
    /// kiddo's k-nearest search does not return positions (asked to, it
    /// scans every photon within `max_d2`), but its radius search does. So
    /// the k nearest come from a radius search out to a guess: 1.2 times
    /// the k-th distance of the buffer's previous query (gathers move
    /// little from one query to the next), widened by the density seen
    /// until it holds k, then cut to the k nearest. The guess changes only
    /// how much is read, never which photons are returned. A buffer with
    /// no previous query asks kiddo's k-nearest search for the distance.
    pub fn nearest(&self, x: Vec3, k: usize, max_d2: f32, out: &mut Neighbors) {
        out.list.clear();
        let (Some(tree), Some(kk)) = (&self.tree, NonZero::new(k)) else { return };
        let q = x.to_array();
        let mut r2 = if out.hint > 0.0 {
            (out.hint * 1.44).min(max_d2)
        } else {
            let found = tree.query(&q).nearest_n::<SquaredEuclidean<f32>>(kk).within(max_d2).unsorted().execute();
            match found.iter().map(|r| r.distance).reduce(f32::max) {
                // Fewer than k within reach: all of them are the answer.
                Some(_) if found.len() < k => max_d2,
                Some(d2) => d2,
                None => return,
            }
        };
        loop {
            out.list.clear();
            tree.query(&q).within::<SquaredEuclidean<f32>>(r2).unsorted().with_points().visit(|r| {
                out.list.push(Neighbor { pos: Vec3::from(r.point), data: r.item, d2: r.distance });
            });
            let found = out.list.len();
            if found >= k || r2 >= max_d2 {
                break;
            }
            // Grow by the shortfall (counts grow as r^2 on surfaces), at
            // least 1.5x and at most 4x in area.
            let grow = if found == 0 { 4.0 } else { (1.2 * k as f32 / found as f32).clamp(1.5, 4.0) };
            // A zero guess (every photon found sits exactly at x) cannot
            // grow by a factor: go straight to the maximum radius.
            r2 = if r2 > 0.0 { (r2 * grow).min(max_d2) } else { max_d2 };
        }
        // Keep the k nearest, in a canonical order: which photons a search
        // visits, and in what order, depends on the guess, which depends on
        // the buffer's previous query, which depends on how the work was
        // split among threads; the estimate's float sum must not.
        if out.list.len() > k {
            out.list.select_nth_unstable_by(k - 1, Neighbor::canonical);
            out.list.truncate(k);
        }
        out.list.sort_unstable_by(Neighbor::canonical);
        if out.list.len() == k {
            out.hint = out.list.iter().map(|nb| nb.d2).fold(0.0, f32::max);
        }
    }

    /// Every photon within squared distance `d2` of `x`, into `out` (cleared first).
    pub fn within(&self, x: Vec3, d2: f32, out: &mut Neighbors) {
        out.list.clear();
        let Some(tree) = &self.tree else { return };
        tree.query(&x.to_array()).within::<SquaredEuclidean<f32>>(d2).unsorted().with_points().visit(|r| {
            out.list.push(Neighbor { pos: Vec3::from(r.point), data: r.item, d2: r.distance });
        });
        out.list.sort_unstable_by(Neighbor::canonical);
    }

    /// The density estimate at surface point `x` with unit normal `n` (on
    /// the side photons must come from): sum of `weigh(photon)` dPhi w_p /
    /// (c pi r^2). `weigh` is the BRDF for radiance, 1 for irradiance.
    pub fn estimate(
        &self,
        x: Vec3,
        n: Vec3,
        params: &EstimateParams,
        scratch: &mut Neighbors,
        weigh: impl FnMut(&PhotonData) -> Rgb,
    ) -> Rgb {
        let max_d2 = params.max_radius * params.max_radius;
        self.nearest(x, params.k, max_d2, scratch);
        estimate_from(x, n, params, scratch, weigh)
    }

    /// The fixed-radius gather of progressive photon mapping at surface
    /// point `x` with unit normal `n` (on the side photons must come
    /// from): the sum of `weigh(photon)` dPhi over the photons within
    /// `radius` that arrive from that side and lie within the disc's
    /// thickness, and how many they are (the density is the sum over pi
    /// radius^2; a box kernel, as the per-pixel statistics assume).
    pub fn gather_within(
        &self,
        x: Vec3,
        n: Vec3,
        radius: f32,
        scratch: &mut Neighbors,
        mut weigh: impl FnMut(&PhotonData) -> Rgb,
    ) -> (Rgb, u32) {
        self.within(x, radius * radius, scratch);
        let (mut sum, mut count) = (Rgb::ZERO, 0);
        for nb in scratch.iter() {
            if nb.data.from_dir().dot(n) <= 0.0 || (nb.pos - x).dot(n).abs() > DISC_THICKNESS * radius {
                continue;
            }
            sum += weigh(&nb.data) * nb.data.flux();
            count += 1;
        }
        (sum, count)
    }

    /// [`Self::estimate`] over the photons that `keep` accepts, which are
    /// a fraction `fraction` of all (in expectation): the k nearest kept
    /// photons, their flux divided by `fraction`.
    #[allow(clippy::too_many_arguments)]
    pub fn estimate_among(
        &self,
        x: Vec3,
        n: Vec3,
        params: &EstimateParams,
        scratch: &mut Neighbors,
        keep: impl Fn(&PhotonData) -> bool,
        fraction: f32,
        weigh: impl FnMut(&PhotonData) -> Rgb,
    ) -> Rgb {
        let max_d2 = params.max_radius * params.max_radius;
        // Ask for enough neighbours that k are kept; if too few are, ask
        // again for twice as many, until the maximum radius holds them all.
        let mut want = ((params.k as f32 / fraction.max(0.05)) * 1.25) as usize + 8;
        loop {
            self.nearest(x, want, max_d2, scratch);
            let found = scratch.len();
            scratch.list.retain(|nb| keep(&nb.data));
            if scratch.len() >= params.k || found < want {
                break;
            }
            want *= 2;
        }
        // Still in canonical order, nearest first: the k nearest kept.
        scratch.list.truncate(params.k);
        estimate_from(x, n, params, scratch, weigh) / fraction
    }
}

/// The squared gather radius of the neighbours `found` of a k-nearest
/// query, and the index of the photon that defines it and is left out of
/// the sum (see the module doc): with k found, the farthest; with fewer,
/// the maximum radius and none left out (`usize::MAX`).
#[must_use]
pub fn gather_radius(found: &[Neighbor], k: usize, max_d2: f32) -> (f32, usize) {
    if found.len() < k {
        return (max_d2, usize::MAX);
    }
    let far = found.iter().enumerate().max_by(|a, b| a.1.d2.total_cmp(&b.1.d2));
    far.map_or((max_d2, usize::MAX), |(i, nb)| (nb.d2, i))
}

/// The estimate from the neighbours `found` of `x` (at most k).
fn estimate_from(
    x: Vec3,
    n: Vec3,
    params: &EstimateParams,
    found: &[Neighbor],
    mut weigh: impl FnMut(&PhotonData) -> Rgb,
) -> Rgb {
    let max_d2 = params.max_radius * params.max_radius;
    if found.is_empty() {
        return Rgb::ZERO;
    }
    // With k found, the farthest defines r and is left out (see the module doc).
    let (r2, skip) = gather_radius(found, params.k, max_d2);
    if r2 <= 0.0 {
        return Rgb::ZERO;
    }
    let r = r2.sqrt();
    let mut sum = Rgb::ZERO;
    for (i, nb) in found.iter().enumerate() {
        if i == skip || nb.data.from_dir().dot(n) <= 0.0 {
            continue;
        }
        if params.disc && (nb.pos - x).dot(n).abs() > DISC_THICKNESS * r {
            continue;
        }
        let w = filter_weight(params.filter, nb.d2, r2);
        sum += weigh(&nb.data) * nb.data.flux() * w;
    }
    sum / (filter_norm(params.filter) * PI * r2)
}

/// Weight of a photon at squared distance `d2` in a gather of radius^2 `r2`.
#[must_use]
pub fn filter_weight(filter: Filter, d2: f32, r2: f32) -> f32 {
    match filter {
        Filter::None => 1.0,
        Filter::Cone => (1.0 - (d2 / r2).sqrt()).max(0.0),
        Filter::Gaussian => {
            let e = 1.0 - (-GAUSS_BETA).exp();
            GAUSS_ALPHA * (1.0 - (1.0 - (-GAUSS_BETA * d2 / (2.0 * r2)).exp()) / e)
        }
    }
}

/// The filter's integral over the disc of radius r, divided by pi r^2.
#[must_use]
pub fn filter_norm(filter: Filter) -> f32 {
    match filter {
        Filter::None => 1.0,
        // Integral of (1 - rho / r) over the disc: pi r^2 / 3.
        Filter::Cone => 1.0 / 3.0,
        // With u = rho^2 / r^2: alpha (1 - (1 - (2/beta)(1 - e^(-beta/2))) / (1 - e^(-beta))).
        Filter::Gaussian => {
            let e = 1.0 - (-GAUSS_BETA).exp();
            GAUSS_ALPHA * (1.0 - (1.0 - 2.0 / GAUSS_BETA * (1.0 - (-GAUSS_BETA / 2.0).exp())) / e)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::{Pass, Rng};

    fn photons_at(points: &[Vec3], power: Rgb) -> Vec<Photon> {
        points.iter().map(|p| Photon::new(*p, Vec3::Z, power, [0.5; 3], 0)).collect()
    }

    fn brute_nearest(pts: &[Vec3], x: Vec3, k: usize, max_d2: f32) -> Vec<f32> {
        let mut d: Vec<f32> = pts.iter().map(|p| (*p - x).length_squared()).filter(|&d| d <= max_d2).collect();
        d.sort_by(f32::total_cmp);
        d.truncate(k);
        d
    }

    #[test]
    fn queries_match_brute_force_on_random_and_planar_points() {
        let mut rng = Rng::new(0, Pass::Test, 0, 0);
        let cube: Vec<Vec3> = (0..5000).map(|_| Vec3::new(rng.f32(), rng.f32(), rng.f32())).collect();
        // Planar: every photon on z = 0 exactly (a wall), the case the
        // mutable tree cannot hold.
        let plane: Vec<Vec3> = (0..5000).map(|_| Vec3::new(rng.f32(), rng.f32(), 0.0)).collect();
        for pts in [cube, plane] {
            let map = PhotonMap::build(photons_at(&pts, Rgb::ONE), pts.len() as u64).unwrap();
            let stored: Vec<Vec3> = map.photons().iter().map(Photon::pos).collect();
            assert_eq!(stored.len(), pts.len());
            let mut out = Neighbors::default();
            for _ in 0..200 {
                let x = Vec3::new(rng.f32(), rng.f32(), rng.f32() * 0.1);
                for (k, r2) in [(1, 1.0), (50, 1.0), (100, 0.001)] {
                    map.nearest(x, k, r2, &mut out);
                    let mut got: Vec<f32> = out.iter().map(|n| n.d2).collect();
                    got.sort_by(f32::total_cmp);
                    assert_eq!(got, brute_nearest(&stored, x, k, r2));
                    for n in out.iter() {
                        assert_eq!(n.d2, (n.pos - x).length_squared(), "position and distance agree");
                    }
                }
                map.within(x, 0.002, &mut out);
                let mut got: Vec<f32> = out.iter().map(|n| n.d2).collect();
                got.sort_by(f32::total_cmp);
                assert_eq!(got, brute_nearest(&stored, x, usize::MAX, 0.002));
            }
        }
    }

    #[test]
    fn sparse_maps_return_what_they_have() {
        // Fewer photons within reach than asked for, the query sitting
        // exactly on one of them (precomputed irradiance asks at photon
        // positions): the search must end with all of them, whether or not
        // the buffer holds a previous query's radius.
        let pts = [Vec3::ZERO, Vec3::new(0.3, 0.0, 0.0), Vec3::new(5.0, 0.0, 0.0)];
        let map = PhotonMap::build(photons_at(&pts, Rgb::ONE), 3).unwrap();
        let mut out = Neighbors::default();
        for _ in 0..2 {
            map.nearest(Vec3::ZERO, 10, 0.01, &mut out);
            assert_eq!(out.len(), 1, "only the photon at the query point is within reach");
            map.nearest(Vec3::ZERO, 10, 1.0, &mut out);
            assert_eq!(out.len(), 2);
            map.nearest(Vec3::ZERO, 2, 100.0, &mut out);
            assert_eq!(out.len(), 2, "k of three");
        }
    }

    #[test]
    fn filters_agree_on_a_uniform_density() {
        // Photons of flux phi scattered uniformly over the unit square: the
        // irradiance estimate is N phi / 1 everywhere inside. Compare each
        // filter's mean over 400 interior points with the exact value; the
        // tolerance is 5 standard errors of that mean (from the points'
        // own spread, about 1/sqrt(k) each, correlated little since the
        // points are farther apart than two gather radii).
        let n = 200_000;
        let phi = 1e-3f32;
        let mut rng = Rng::new(4, Pass::Test, 0, 0);
        let pts: Vec<Vec3> = (0..n).map(|_| Vec3::new(rng.f32(), rng.f32(), 0.0)).collect();
        let map = PhotonMap::build(photons_at(&pts, Rgb::splat(phi)), n as u64).unwrap();
        let exact = f64::from(phi) * n as f64;
        for filter in [Filter::None, Filter::Cone, Filter::Gaussian] {
            let params = EstimateParams { k: 100, max_radius: 0.1, filter, disc: true };
            let mut scratch = Neighbors::default();
            let vals: Vec<f64> = (0..20)
                .flat_map(|i| (0..20).map(move |j| (i, j)))
                .map(|(i, j)| {
                    let x = Vec3::new(0.1 + 0.04 * i as f32, 0.1 + 0.04 * j as f32, 0.0);
                    f64::from(map.estimate(x, Vec3::Z, &params, &mut scratch, |_| Rgb::ONE).x)
                })
                .collect();
            let mean = vals.iter().sum::<f64>() / vals.len() as f64;
            let sd = (vals.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (vals.len() - 1) as f64).sqrt();
            let se = sd / (vals.len() as f64).sqrt();
            assert!((mean - exact).abs() < 5.0 * se, "{filter:?}: {mean} vs {exact} (se {se})");
            // The per-point spread is the density estimate's: about 1/sqrt(k).
            assert!(sd / exact < 0.2, "{filter:?}: relative spread {}", sd / exact);
        }
    }

    #[test]
    fn photons_from_behind_are_rejected() {
        let pts: Vec<Vec3> = (0..100).map(|i| Vec3::new(i as f32 * 0.01, 0.0, 0.0)).collect();
        let back: Vec<Photon> = pts.iter().map(|p| Photon::new(*p, -Vec3::Z, Rgb::ONE, [0.5; 3], 0)).collect();
        let map = PhotonMap::build(back, 100).unwrap();
        let params = EstimateParams { k: 10, max_radius: 1.0, filter: Filter::None, disc: false };
        assert_eq!(map.estimate(Vec3::ZERO, Vec3::Z, &params, &mut Neighbors::default(), |_| Rgb::ONE), Rgb::ZERO);
        assert!(map.estimate(Vec3::ZERO, -Vec3::Z, &params, &mut Neighbors::default(), |_| Rgb::ONE).x > 0.0);
    }

    #[test]
    fn filter_norms_are_the_discs_integrals() {
        // Midpoint rule over the unit disc in rho.
        for f in [Filter::None, Filter::Cone, Filter::Gaussian] {
            let m = 100_000;
            let integral: f64 = (0..m)
                .map(|i| {
                    let rho = (f64::from(i) + 0.5) / f64::from(m);
                    f64::from(filter_weight(f, (rho * rho) as f32, 1.0)) * 2.0 * rho / f64::from(m)
                })
                .sum();
            assert!((integral - f64::from(filter_norm(f))).abs() < 1e-5, "{f:?}: {integral}");
        }
    }
}

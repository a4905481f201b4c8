//! Irradiance caching for final gathering (Ward, Rubinstein and Clear
//! 1988) with irradiance gradients (Ward and Heckbert 1992).
//!
//! Indirect irradiance on Lambertian surfaces changes slowly, so instead
//! of a final gather at every camera sample it is gathered at sparse
//! records, each with hundreds of rays over a stratified hemisphere, and
//! interpolated between them. A record i at x_i (normal n_i) holds the
//! irradiance E_i, its gradients with respect to translation and rotation,
//! and a validity radius R_i. At a point x (normal n) each record weighs
//!
//!   w_i = 1 / (|x - x_i| / R_i + sqrt(1 - n . n_i))
//!
//! and those with w_i > 1 / a (a: the accuracy) are averaged:
//!
//!   E(x) = sum w_i (E_i + (n_i x n) . grad_r E_i + (x - x_i) . grad_t E_i) / sum w_i.
//!
//! R_i is the distance of the nearest surface the record's rays met (on
//! the Cornell box the harmonic mean distance Ward used let records on the
//! ceiling reach past the light hung just below it: per-pixel error 4.5 %
//! against 4.3 %), cut to E_i / |grad_t E_i| where irradiance changes fast
//! (the gradient would otherwise extrapolate beyond its reach), and
//! clamped so that the record's reach a R_i lies between [`MIN_FOOTPRINTS`]
//! pixel footprints at x (below that a record would serve less than a
//! pixel and the cache would hold more records than the image pixels) and
//! [`MAX_GATHER_RADII`] times the photon maps' largest gather radius.
//!
//! Placement runs over pixel grids, coarse to fine (16, 8, 4, 2 and 1
//! pixels apart). A point no record serves gets one. A point records
//! serve is checked: a cheap gather of its own ([`CHECK_RAYS`] rays) that
//! disagrees with the interpolation by more than a factor
//! [`CHECK_FACTOR`] gives the point a record too (a record's rays can miss
//! a thin occluder beside it). Afterwards neighbour clamping (Křivánek et
//! al. 2006) cuts each record's radius to a neighbour's plus the distance
//! between them, so the records placed beside an occluder stop the ones
//! that missed it from serving past it. Camera samples no record serves
//! (edges inside a pixel) gather for themselves.
//!
//! What a record's rays carry is the indirect light of final gathering
//! (the gather pass's own gather-ray walk): at the first non-specular
//! surface y a ray reaches (through mirrors and glass, and sharp glossy
//! lobes), the radiance reflected toward x as the photon maps estimate it,
//! plus light met by way of sharp glossy surfaces; not what y emits seen
//! straight or through delta surfaces (direct light and caustics are
//! counted at x by shadow rays and the caustic map).
//!
//! The records are the same at any thread count: each is gathered from
//! its own random stream (keyed by the scene seed and the point's pixel
//! and sample), and records enter the cache level by level in a fixed
//! order (see [`IrradianceCache::insert`]).

use super::gather::{GatherRay, PhotonData, trace_gather_ray};
use super::streams;
use super::{RayCount, camera_sample};
use crate::color::{Rgb, luminance};
use crate::error::{Error, Result};
use crate::math::{Frame, Vec3};
use crate::photon::map::{Tree, build_tree};
use crate::photon::{EstimateParams, Neighbors};
use crate::sampler::{Sampler, SamplerKind};
use crate::scene::{Hit, Scene};
use kiddo::SquaredEuclidean;
use rayon::prelude::*;
use std::f32::consts::PI;

/// The smallest reach of a record, in pixel footprints at the record.
pub const MIN_FOOTPRINTS: f32 = 1.0;

/// The largest reach of a record, in multiples of the photon maps' largest
/// gather radius (`[photons] max_radius`): final-gather rays see the maps
/// blurred at about that radius, so irradiance can be taken as smooth over
/// some of them, not over a whole room.
pub const MAX_GATHER_RADII: f32 = 16.0;

/// One cached irradiance value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Record {
    /// Position.
    pub p: Vec3,
    /// Unit normal (the side the rays went to).
    pub n: Vec3,
    /// Indirect irradiance.
    pub e: Rgb,
    /// Validity radius.
    pub r: f32,
    /// Translational gradient, one vector per colour channel.
    pub grad_t: [Vec3; 3],
    /// Rotational gradient, one vector per colour channel.
    pub grad_r: [Vec3; 3],
}

impl Record {
    /// Ward's weight of this record at `p` with normal `n` (0 if the
    /// record lies in front of `p`, where it would see a different
    /// hemisphere).
    #[must_use]
    pub fn weight(&self, p: Vec3, n: Vec3) -> f32 {
        let d = p - self.p;
        // "In front": the record sits above p's tangent plane by more than
        // a hundredth of its radius.
        if d.dot(self.n + n) < -0.02 * self.r {
            return 0.0;
        }
        let cos = n.dot(self.n).min(1.0);
        if cos <= 0.0 {
            return 0.0;
        }
        let denom = d.length() / self.r + (1.0 - cos).max(0.0).sqrt();
        if denom <= 0.0 { f32::INFINITY } else { 1.0 / denom }
    }

    /// The record's irradiance carried to `p`, `n` by its gradients.
    #[must_use]
    pub fn extrapolate(&self, p: Vec3, n: Vec3) -> Rgb {
        let d = p - self.p;
        let axis = self.n.cross(n);
        let mut e = self.e;
        for c in 0..3 {
            e[c] += axis.dot(self.grad_r[c]) + d.dot(self.grad_t[c]);
        }
        // A gradient can overshoot below zero: irradiance cannot.
        e.max(Rgb::ZERO)
    }
}

/// The radiance and distance each cell of a stratified hemisphere saw:
/// the input of [`from_cells`], `m` rings in cos^2 theta by `n` sectors in
/// phi, row j = ring.
#[derive(Debug, Clone)]
pub struct Cells {
    /// Rings (polar divisions).
    pub m: usize,
    /// Sectors (azimuthal divisions).
    pub n: usize,
    /// Radiance per cell, index j * n + k.
    pub l: Vec<Rgb>,
    /// Distance to the surface the cell's ray hit (infinite: none).
    pub dist: Vec<f32>,
}

impl Cells {
    /// Rings and sectors for about `rays` rays, sectors about data times the
    /// rings (Ward's proportion, cells of equal extent in theta and phi).
    #[must_use]
    pub fn layout(rays: u32) -> (usize, usize) {
        let m = ((rays as f32 / PI).sqrt().round() as usize).max(2);
        let n = ((rays as f32 / m as f32).round() as usize).max(3);
        (m, n)
    }

    /// The local direction (z up) of cell (j, k) with jitter `u` in [0, 1)^2.
    #[must_use]
    pub fn direction(&self, j: usize, k: usize, u: (f32, f32)) -> Vec3 {
        let sin2 = (j as f32 + u.0) / self.m as f32;
        let (s, c) = (sin2.sqrt(), (1.0 - sin2).max(0.0).sqrt());
        let phi = 2.0 * PI * (k as f32 + u.1) / self.n as f32;
        Vec3::new(s * phi.cos(), s * phi.sin(), c)
    }
}

/// Irradiance, gradients (in the local frame: z is the normal) and the
/// distance of the nearest surface from a gathered hemisphere (Ward and
/// Heckbert).
#[must_use]
pub fn from_cells(cells: &Cells) -> (Rgb, [Vec3; 3], [Vec3; 3], f32) {
    let (m, n) = (cells.m, cells.n);
    let at = |j: usize, k: usize| cells.l[j * n + k];
    let dist = |j: usize, k: usize| cells.dist[j * n + k];
    let theta = |x: f32| (x / m as f32).sqrt().asin();
    let sector = |phi: f32| Vec3::new(phi.cos(), phi.sin(), 0.0);
    let mut e = Rgb::ZERO;
    let mut grad_r = [Vec3::ZERO; 3];
    let mut grad_t = [Vec3::ZERO; 3];
    let mut nearest = f32::INFINITY;
    for k in 0..n {
        let phi_c = 2.0 * PI * (k as f32 + 0.5) / n as f32;
        let phi_lo = 2.0 * PI * k as f32 / n as f32;
        let (u_k, v_c, v_lo) = (sector(phi_c), sector(phi_c + 0.5 * PI), sector(phi_lo + 0.5 * PI));
        let mut rot = Rgb::ZERO;
        let mut across_rings = Rgb::ZERO;
        let mut across_sectors = Rgb::ZERO;
        for j in 0..m {
            let l = at(j, k);
            e += l;
            nearest = nearest.min(dist(j, k));
            // Tipping the normal by a toward a tangent t changes E by
            // a integral of L (w . t) dw, and each cell's solid angle is its
            // projected share data / (M N) over cos theta: tan theta per cell.
            let t_c = theta(j as f32 + 0.5);
            rot += l * t_c.tan();
            if j > 0 {
                // The boundary with the ring inside, at theta_j-: moving x
                // by d toward sector k turns a surface point at distance r
                // by d cos theta / r in theta, which sweeps sin theta cos^2
                // theta (d / r) of the projected disc per radian of phi.
                let t_lo = theta(j as f32);
                let r = dist(j, k).min(dist(j - 1, k));
                across_rings += (l - at(j - 1, k)) * (t_lo.sin() * t_lo.cos() * t_lo.cos() / r);
            }
            // The boundary with the previous sector, at phi_k-: moving x by
            // d across it turns a surface point at distance r by d / (r sin
            // theta), which sweeps (d / r)(sin theta+ - sin theta-) of the
            // projected disc within the ring.
            let (t_lo, t_hi) = (theta(j as f32), theta(j as f32 + 1.0));
            let prev = (k + n - 1) % n;
            let r = dist(j, k).min(dist(j, prev));
            across_sectors += (l - at(j, prev)) * ((t_hi.sin() - t_lo.sin()) / r);
        }
        for c in 0..3 {
            grad_r[c] += v_c * rot[c];
            grad_t[c] += u_k * (across_rings[c] * 2.0 * PI / n as f32) + v_lo * across_sectors[c];
        }
    }
    let scale = PI / (m * n) as f32;
    for g in &mut grad_r {
        *g *= scale;
    }
    (e * scale, grad_t, grad_r, nearest)
}

/// How records are made and used: `[photons] irradiance_cache_*`.
#[derive(Debug, Clone, Copy)]
pub struct CacheSettings {
    /// Ward's accuracy a: records serve where w > 1 / a.
    pub accuracy: f32,
    /// Rays per record.
    pub rays: u32,
}

/// The stratified hemisphere of `count` rays about `frame`'s normal at
/// `hit`, each cell's indirect radiance and first-hit distance.
#[allow(clippy::too_many_arguments)]
fn gather_cells(
    scene: &Scene,
    data: &PhotonData,
    hit: &Hit,
    frame: &Frame,
    count: u32,
    sampler: &mut Sampler,
    rays: &mut RayCount,
    scratch: &mut Neighbors,
) -> Cells {
    let (m, k) = Cells::layout(count);
    let mut cells = Cells { m, n: k, l: vec![Rgb::ZERO; m * k], dist: vec![f32::INFINITY; m * k] };
    let params = EstimateParams::of(&data.settings.photons);
    for j in 0..m {
        for s in 0..k {
            let wi = frame.to_world(cells.direction(j, s, (sampler.get_1d(), sampler.get_1d())));
            // Indirect light only: the camera pass has direct light in full
            // by shadow rays where it uses the cache.
            let ray = GatherRay { from: hit, wi, beta: Rgb::ONE, eta_scale: 1.0, direct: None };
            let found = trace_gather_ray(scene, data, &ray, &params, sampler, rays, scratch);
            cells.l[j * k + s] = found.l;
            cells.dist[j * k + s] = found.first_hit;
        }
    }
    cells
}

/// The indirect irradiance at `hit` (normal `n`) from `count` stratified rays.
#[allow(clippy::too_many_arguments)]
fn gather_irradiance(
    scene: &Scene,
    data: &PhotonData,
    hit: &Hit,
    n: Vec3,
    count: u32,
    sampler: &mut Sampler,
    rays: &mut RayCount,
    scratch: &mut Neighbors,
) -> Rgb {
    from_cells(&gather_cells(scene, data, hit, &Frame::from_normal(n), count, sampler, rays, scratch)).0
}

/// Gather a record at `hit` (normal `n`, on the side the camera saw),
/// `footprint` the size of a pixel there. `sampler` jitters the strata.
#[allow(clippy::too_many_arguments)]
pub fn gather(
    scene: &Scene,
    data: &PhotonData,
    hit: &Hit,
    n: Vec3,
    footprint: f32,
    settings: &CacheSettings,
    mut sampler: Sampler,
    rays: &mut RayCount,
    scratch: &mut Neighbors,
) -> Record {
    let frame = Frame::from_normal(n);
    let cells = gather_cells(scene, data, hit, &frame, settings.rays, &mut sampler, rays, scratch);
    let (e, grad_t_local, grad_r_local, nearest) = from_cells(&cells);
    let to_world = |g: [Vec3; 3]| g.map(|v| frame.to_world(v));
    let (grad_t, grad_r) = (to_world(grad_t_local), to_world(grad_r_local));
    // Where irradiance changes fast, the gradient only holds so far.
    let y = luminance(e);
    let slope = Vec3::new(
        luminance(Rgb::new(grad_t[0].x, grad_t[1].x, grad_t[2].x)),
        luminance(Rgb::new(grad_t[0].y, grad_t[1].y, grad_t[2].y)),
        luminance(Rgb::new(grad_t[0].z, grad_t[1].z, grad_t[2].z)),
    )
    .length();
    let by_gradient = if slope > 0.0 { y / slope } else { f32::INFINITY };
    // The clamps bound a record's reach, a R: what it serves on the image.
    let a = settings.accuracy;
    let max_r = MAX_GATHER_RADII * data.settings.photons.max_radius / a;
    let min_r = (MIN_FOOTPRINTS * footprint / a).min(max_r);
    let r = nearest.min(by_gradient).clamp(min_r, max_r);
    // Where the clamp widened R past E / |grad_t E|, scale the gradient
    // down so that over the reach it still changes E by at most a E: a
    // gradient measured beside an occluder must not be carried past it.
    let grad_t = if r * slope > y && slope > 0.0 { grad_t.map(|g| g * (y / (r * slope))) } else { grad_t };
    Record { p: hit.p, n, e, r, grad_t, grad_r }
}

/// Records of one range of reach, and a tree over their positions.
#[derive(Debug)]
struct ReachClass {
    /// The largest reach a R_i of a record in the class.
    reach: f32,
    /// Indices of the class's records (items of the tree).
    tree: Option<Tree<u32>>,
}

/// Records, in classes of reach within a factor of two of one another, so
/// that a lookup asks each class's tree for records within that class's
/// reach only (one far-reaching record does not make every lookup visit
/// all records within its reach).
#[derive(Debug, Default)]
pub struct IrradianceCache {
    records: Vec<Record>,
    classes: Vec<ReachClass>,
    accuracy: f32,
}

/// A record computed for a placement point, and whether it must go in
/// even where others serve (its point failed their check).
#[derive(Debug)]
pub struct Candidate {
    /// The record.
    pub record: Record,
    /// Whether the records serving its point disagreed with its check.
    pub forced: bool,
}

/// Records clamp each other's reach when their normals agree this well.
const NEIGHBOUR_NORMALS: f32 = 0.9;

/// Per-thread buffers of the placement pass.
#[derive(Default)]
struct PlaceScratch {
    neighbors: Neighbors,
    found: Vec<(u32, f32)>,
}

/// Pixel grid steps of the placement levels, coarse to fine, down to one
/// point per pixel. A camera sample no record serves (an edge within a
/// pixel) gathers for itself at render time.
const LEVELS: [u32; 5] = [16, 8, 4, 2, 1];

/// Rays of the cheap gather that checks a served point's interpolated
/// irradiance (see [`IrradianceCache::candidates`]).
pub const CHECK_RAYS: u32 = 32;

/// How far a check may disagree with the interpolation (a factor either
/// way) before the point gets its own record. A 32-ray estimate of the
/// smooth indirect light of a room is rarely off by a factor of two; an
/// interpolation across an occluder the record's rays missed is off by
/// far more (the ceiling above a light hung just below it: 13x).
pub const CHECK_FACTOR: f32 = 2.0;

impl IrradianceCache {
    /// Place and gather the records a render of `scene` needs: first at the
    /// gather points of the pixels' centres on grids of 16, 8, 4, 2 and 1
    /// pixels, then at those of every camera sample the render will take
    /// (the same paths: [`super::gather::walk`] from [`super::camera_sample`]),
    /// so that no point the render shades is left without a record. At
    /// each level, points that records of the levels before serve are
    /// skipped, the others gathered in parallel, and the new records
    /// inserted in pixel order (see [`Self::insert`]).
    ///
    /// # Errors
    /// The records' tree cannot be built.
    pub fn build(scene: &Scene, data: &PhotonData) -> Result<Self> {
        let settings = CacheSettings {
            accuracy: data.settings.photons.irradiance_cache_accuracy,
            rays: data.settings.photons.irradiance_cache_rays,
        };
        let fail =
            |msg: String| Error::Scene { file: scene.file.clone(), at: None, msg: format!("irradiance cache: {msg}") };
        let mut cache = IrradianceCache::new(settings.accuracy);
        let (w, h) = (scene.image.width, scene.image.height);
        for (level, &step) in LEVELS.iter().enumerate() {
            let half = step / 2;
            let points: Vec<(u32, u32, u32)> = (0..h.div_ceil(step))
                .flat_map(|j| (0..w.div_ceil(step)).map(move |i| (i * step + half, j * step + half, 0)))
                .filter(|&(x, y, _)| x < w && y < h)
                .collect();
            let candidates = cache.candidates(scene, data, &points, level as u64, &settings);
            cache.insert(candidates).map_err(fail)?;
        }
        cache.clamp_by_neighbours().map_err(fail)?;
        Ok(cache)
    }

    /// Records for those of `points` (pixel x, y and camera sample) whose
    /// gather point is Lambertian and not yet served, in the points' order.
    fn candidates(
        &self,
        scene: &Scene,
        data: &PhotonData,
        points: &[(u32, u32, u32)],
        level: u64,
        settings: &CacheSettings,
    ) -> Vec<Candidate> {
        points
            .par_iter()
            .map_init(PlaceScratch::default, |scratch, &(x, y, s)| {
                let (mut sampler, ray) = camera_sample(scene, &data.settings.sampling, x, y, s);
                let mut rays = RayCount::default();
                let g = super::gather::walk(scene, data, ray, &mut sampler, &mut rays).gather?;
                scene.material(&g.hit).lambert_albedo()?;
                let n = super::gather::gather_normal(&g.hit, g.wo);
                let pixel = u64::from(y) * u64::from(scene.image.width) + u64::from(x);
                // Each record its own stream, keyed by where it was placed.
                let key = pixel | level << 40;
                let sampler =
                    Sampler::new(SamplerKind::Independent, data.settings.sampling.seed, streams::CACHE, key, s);
                let footprint = scene.camera.pixel_footprint(g.distance);
                let mut forced = false;
                if let Some(interpolated) = self.lookup(g.hit.p, n, &mut scratch.found) {
                    // Served: check the interpolation with a cheap gather of
                    // its own (a record's rays can miss a thin occluder
                    // between it and here).
                    let mut check_sampler = sampler.child(streams::CACHE, 1, 0);
                    let e = gather_irradiance(
                        scene,
                        data,
                        &g.hit,
                        n,
                        CHECK_RAYS,
                        &mut check_sampler,
                        &mut rays,
                        &mut scratch.neighbors,
                    );
                    let (yi, yc) = (luminance(interpolated), luminance(e));
                    if yc * CHECK_FACTOR >= yi && yi * CHECK_FACTOR >= yc {
                        return None;
                    }
                    forced = true;
                }
                let record =
                    gather(scene, data, &g.hit, n, footprint, settings, sampler, &mut rays, &mut scratch.neighbors);
                Some(Candidate { record, forced })
            })
            .flatten()
            .collect()
    }

    /// An empty cache of accuracy `accuracy`.
    #[must_use]
    pub fn new(accuracy: f32) -> Self {
        IrradianceCache { records: Vec::new(), classes: Vec::new(), accuracy }
    }

    /// The records.
    #[must_use]
    pub fn records(&self) -> &[Record] {
        &self.records
    }

    /// The records whose weight at `p`, `n` exceeds 1 / a, with their
    /// weights, into `out`.
    fn serving(&self, p: Vec3, n: Vec3, out: &mut Vec<(u32, f32)>) {
        out.clear();
        let min_w = 1.0 / self.accuracy;
        for class in &self.classes {
            let Some(tree) = &class.tree else { continue };
            tree.query(&p.to_array()).within::<SquaredEuclidean<f32>>(class.reach * class.reach).unsorted().visit(
                |r| {
                    let w = self.records[r.item as usize].weight(p, n);
                    if w > min_w {
                        out.push((r.item, w));
                    }
                },
            );
        }
    }

    /// The interpolated irradiance at `p`, `n`, or `None` where no record
    /// serves.
    #[must_use]
    pub fn lookup(&self, p: Vec3, n: Vec3, found: &mut Vec<(u32, f32)>) -> Option<Rgb> {
        self.serving(p, n, found);
        if found.is_empty() {
            return None;
        }
        // Sum in record order: the same records give the same bits.
        found.sort_unstable_by_key(|(i, _)| *i);
        let (mut sum, mut wsum) = (Rgb::ZERO, 0.0f32);
        for &(i, w) in found.iter() {
            let w = w.min(1e6);
            sum += self.records[i as usize].extrapolate(p, n) * w;
            wsum += w;
        }
        Some(sum / wsum)
    }

    /// Whether some record serves `p`, `n`.
    #[must_use]
    pub fn covers(&self, p: Vec3, n: Vec3, found: &mut Vec<(u32, f32)>) -> bool {
        self.serving(p, n, found);
        !found.is_empty()
    }

    /// Add `candidates` in their order, each unless a record already in
    /// the cache, or added before it here, serves its position (so a
    /// level's records do not pile up where they overlap), then rebuild
    /// the tree. The order is the caller's fixed order: the result does not
    /// depend on how the candidates were computed.
    pub fn insert(&mut self, candidates: Vec<Candidate>) -> std::result::Result<(), String> {
        let min_w = 1.0 / self.accuracy;
        let first_new = self.records.len();
        let mut found = Vec::new();
        for Candidate { record: c, forced } in candidates {
            // The new records are few: test them directly. A forced record
            // goes in whatever serves it (what serves it is wrong there).
            let by_new = self.records[first_new..].iter().any(|r| r.weight(c.p, c.n) > min_w);
            if !forced && (by_new || self.covers(c.p, c.n, &mut found)) {
                continue;
            }
            self.records.push(c);
        }
        self.classify()
    }

    /// Křivánek et al.'s neighbour clamping: no record reaches further
    /// than a neighbour's reach plus the distance to it, R_i <= R_j +
    /// |x_i - x_j| (among records facing the same way). A record whose rays
    /// missed a thin occluder near it is cut back by the records placed
    /// beside the occluder, so it no longer serves past it. One pass over
    /// the original radii gives the closure (the triangle inequality).
    pub fn clamp_by_neighbours(&mut self) -> std::result::Result<(), String> {
        let all: Vec<u32> = (0..self.records.len() as u32).collect();
        let Some(tree) = build_tree(&all, |&i| self.records[i as usize].p.to_array(), |_, &i| i)? else {
            return Ok(());
        };
        let records = &self.records;
        let clamped: Vec<f32> = records
            .par_iter()
            .map(|ri| {
                let mut r = ri.r;
                tree.query(&ri.p.to_array()).within::<SquaredEuclidean<f32>>(ri.r * ri.r).unsorted().visit(|q| {
                    let rj = &records[q.item as usize];
                    if rj.n.dot(ri.n) > NEIGHBOUR_NORMALS {
                        r = r.min(rj.r + q.distance.sqrt());
                    }
                });
                r
            })
            .collect();
        for (rec, r) in self.records.iter_mut().zip(clamped) {
            rec.r = r;
        }
        self.classify()
    }

    /// Sort the records into classes of reach (powers of two) and build
    /// their trees.
    fn classify(&mut self) -> std::result::Result<(), String> {
        let class_of = |r: &Record| (self.accuracy * r.r).log2().ceil() as i32;
        let mut keys: Vec<i32> = self.records.iter().map(class_of).collect();
        keys.sort_unstable();
        keys.dedup();
        self.classes = keys
            .into_iter()
            .map(|key| {
                let members: Vec<u32> =
                    (0..self.records.len() as u32).filter(|&i| class_of(&self.records[i as usize]) == key).collect();
                let reach = members.iter().map(|&i| self.accuracy * self.records[i as usize].r).fold(0.0, f32::max);
                let tree = build_tree(&members, |&i| self.records[i as usize].p.to_array(), |_, &i| i)?;
                Ok(ReachClass { reach, tree })
            })
            .collect::<std::result::Result<_, String>>()?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::{Pass, Rng};

    /// A synthetic hemisphere seen from (0, y, 0) with normal `n`: a plane
    /// z = 1 emitting 1 where its y coordinate is positive and 0 elsewhere
    /// (a half-lit ceiling), gathered over `rays` strata.
    fn half_lit_ceiling(y: f32, n: Vec3, rays: u32, rng: &mut Rng) -> (Rgb, [Vec3; 3], [Vec3; 3]) {
        let (m, k) = Cells::layout(rays);
        let mut cells = Cells { m, n: k, l: vec![Rgb::ZERO; m * k], dist: vec![f32::INFINITY; m * k] };
        let frame = Frame::from_normal(n);
        for j in 0..m {
            for s in 0..k {
                let w = frame.to_world(cells.direction(j, s, (rng.f32(), rng.f32())));
                if w.z > 0.0 {
                    let t = 1.0 / w.z;
                    let lit = y + t * w.y > 0.0;
                    cells.l[j * k + s] = if lit { Rgb::ONE } else { Rgb::ZERO };
                    cells.dist[j * k + s] = t;
                }
            }
        }
        let (e, gt, gr, _) = from_cells(&cells);
        (e, gt.map(|v| frame.to_world(v)), gr.map(|v| frame.to_world(v)))
    }

    #[test]
    fn a_uniform_sky_gives_pi_and_no_gradient() {
        let (m, n) = Cells::layout(400);
        let cells = Cells { m, n, l: vec![Rgb::ONE; m * n], dist: vec![2.0; m * n] };
        let (e, gt, gr, nearest) = from_cells(&cells);
        assert!((e.x - PI).abs() < 1e-4, "{e}");
        assert!(gt.iter().all(|g| g.length() < 1e-4) && nearest == 2.0);
        // The rotation gradient of a uniform sky is zero too (by symmetry).
        assert!(gr.iter().all(|g| g.length() < 1e-3), "{gr:?}");
    }

    #[test]
    fn gradients_match_the_closed_form_of_a_half_lit_ceiling() {
        // Under a ceiling at height h lit beyond a straight edge, at a
        // distance y from the edge's foot, E = (data / 2)(1 + y / sqrt(y^2 +
        // h^2)) (the form factor of a half-plane), so dE/dy = (data / 2) h^2 /
        // (y^2 + h^2)^(3/2) and dE/dx = 0 along the edge. A 512-ray record's
        // gradients must give them within 5 % of dE/dy (the strata's
        // discretisation; noise is small at this count).
        let mut rng = Rng::new(5, Pass::Test, 0, 0);
        let (y, h) = (0.3f32, 1.0f32);
        let (e0, gt, gr) = half_lit_ceiling(y, Vec3::Z, 512, &mut rng);
        let e_exact = 0.5 * PI * (1.0 + y / (y * y + h * h).sqrt());
        let slope = 0.5 * PI * h * h / (y * y + h * h).powf(1.5);
        assert!((e0.x / e_exact - 1.0).abs() < 0.01, "E {} vs {e_exact}", e0.x);
        assert!((gt[0].y / slope - 1.0).abs() < 0.05, "dE/dy {} vs {slope}", gt[0].y);
        assert!(gt[0].x.abs() < 0.05 * slope, "dE/dx {}", gt[0].x);
        // Tipping the normal toward the lit side by 0.15 rad: against the
        // change of a finely gathered irradiance (16,384 strata), within
        // 10 % (the tipped hemisphere's first-order change only).
        let fine = |n: Vec3, rng: &mut Rng| half_lit_ceiling(y, n, 16_384, rng).0.x;
        let n1 = Vec3::new(0.0, 0.15f32.sin(), 0.15f32.cos());
        let change = fine(n1, &mut rng) - fine(Vec3::Z, &mut rng);
        let predicted = Vec3::Z.cross(n1).dot(gr[0]);
        assert!(change > 0.1, "the test should see a change: {change}");
        assert!((predicted - change).abs() < 0.1 * change, "rotation: {predicted} vs {change}");
    }

    #[test]
    fn weights_fall_with_distance_and_turning_and_vanish_in_front() {
        let r =
            Record { p: Vec3::ZERO, n: Vec3::Z, e: Rgb::ONE, r: 1.0, grad_t: [Vec3::ZERO; 3], grad_r: [Vec3::ZERO; 3] };
        assert!(r.weight(Vec3::new(0.1, 0.0, 0.0), Vec3::Z) > r.weight(Vec3::new(0.2, 0.0, 0.0), Vec3::Z));
        let tilted = Vec3::new(0.2, 0.0, 1.0).normalize();
        assert!(r.weight(Vec3::new(0.1, 0.0, 0.0), tilted) < r.weight(Vec3::new(0.1, 0.0, 0.0), Vec3::Z));
        // A point below the record's plane (the record in front of it).
        assert_eq!(r.weight(Vec3::new(0.1, 0.0, -0.5), Vec3::Z), 0.0);
        assert_eq!(r.weight(Vec3::new(0.1, 0.0, 0.0), -Vec3::Z), 0.0);
    }

    #[test]
    fn insertion_skips_served_candidates_in_order() {
        let rec = |x: f32| Record {
            p: Vec3::new(x, 0.0, 0.0),
            n: Vec3::Z,
            e: Rgb::splat(x),
            r: 1.0,
            grad_t: [Vec3::ZERO; 3],
            grad_r: [Vec3::ZERO; 3],
        };
        let c = |x: f32| Candidate { record: rec(x), forced: false };
        let mut cache = IrradianceCache::new(0.5);
        cache.insert(vec![c(0.0), c(0.1), c(5.0)]).unwrap();
        assert_eq!(cache.records().len(), 2, "the second lies within the first's reach");
        cache.insert(vec![c(5.2), c(9.0)]).unwrap();
        assert_eq!(cache.records().len(), 3);
        let mut found = Vec::new();
        let e = cache.lookup(Vec3::new(0.05, 0.0, 0.0), Vec3::Z, &mut found).unwrap();
        assert_eq!(e, Rgb::ZERO, "only the record at 0 serves there");
        assert!(cache.lookup(Vec3::new(3.0, 0.0, 0.0), Vec3::Z, &mut found).is_none());
        // A forced candidate goes in where others serve.
        cache.insert(vec![Candidate { record: rec(0.2), forced: true }]).unwrap();
        assert_eq!(cache.records().len(), 4);
    }

    #[test]
    fn neighbours_clamp_reaches_by_distance() {
        let rec = |x: f32, r: f32, n: Vec3| Record {
            p: Vec3::new(x, 0.0, 0.0),
            n,
            e: Rgb::ONE,
            r,
            grad_t: [Vec3::ZERO; 3],
            grad_r: [Vec3::ZERO; 3],
        };
        let mut cache = IrradianceCache::new(0.5);
        let records = [rec(0.0, 10.0, Vec3::Z), rec(1.0, 0.5, Vec3::Z), rec(3.0, 0.1, -Vec3::Z)];
        cache.insert(records.into_iter().map(|record| Candidate { record, forced: true }).collect()).unwrap();
        cache.clamp_by_neighbours().unwrap();
        let r: Vec<f32> = cache.records().iter().map(|r| r.r).collect();
        // 10 -> 0.5 + 1 by its neighbour at 1; the one facing the other way
        // (at 3, reach 0.1) clamps nothing; the small ones keep theirs.
        assert_eq!(r, vec![1.5, 0.5, 0.1]);
    }
}

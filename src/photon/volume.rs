//! The volume photon maps (Jensen and Christensen 1998): photons stored
//! where light paths scatter inside media, and their two radiance
//! estimates along a camera ray.
//!
//! - The point estimate at x (Jensen's ray march evaluates it step by
//!   step): sum over the k nearest photons of p(w_p, w) dPhi_p / ((4/3) pi
//!   r^3), r the k-th photon's distance and that photon left out (the
//!   (k - 1) numerator of the surface estimate, unbiased for uniformly
//!   scattered photons). Photons are stored at scattering events with
//!   their power after the event's survival test, so their density is
//!   sigma_s times the fluence and the sum estimates the in-scattered
//!   radiance sigma_s integral p L_i: no division by sigma_s.
//! - The beam estimate (Jarosz, Zwicker and Jensen 2008): every photon is a
//!   sphere of its own radius (the distance to its k-th nearest neighbour,
//!   capped by the maximum radius) and the ray collects each sphere it
//!   crosses, p dPhi_p T(t_p) / (pi r_p^2) with t_p the photon's projection
//!   on the ray: the ray-marched estimate's limit of infinitely small
//!   steps, with no steps. The spheres sit in a bounding volume hierarchy
//!   over the photons in Morton order (leaves of four, a node's box the
//!   union of its spheres'), which a ray query walks.
//!
//! Every map keeps its photons in the kd-tree of the surface maps (about
//! 25 bytes each) for point estimates (the march, and the one-point
//! estimate of final-gather rays); a map for the beam adds 24 bytes per
//! photon (the 20-byte record and its radius) and its share of the
//! hierarchy (32-byte nodes, about one per two photons): about 65 bytes
//! per photon in all.

use super::map::{Neighbors, PhotonMap, gather_radius, morton_order};
use super::record::Photon;
use crate::color::Rgb;
use crate::math::{Ray, Vec3};
use crate::medium::HenyeyGreenstein;
use crate::settings::VolumeEstimate;
use rayon::prelude::*;
use std::f32::consts::PI;

/// Photons per hierarchy leaf.
const LEAF: usize = 4;

/// A photon stored in a medium with its beam radius.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C)]
pub struct VolumePhoton {
    /// The record.
    pub photon: Photon,
    /// Its sphere's radius.
    pub radius: f32,
}

const _: () = assert!(std::mem::size_of::<VolumePhoton>() == 24);

/// How the beam estimate sizes each photon's sphere.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BeamRadii {
    /// The distance to the photon's k-th nearest neighbour, at most `max`
    /// (the photon integrator).
    Nearest {
        /// The neighbour whose distance is the radius.
        k: usize,
        /// The largest radius.
        max: f32,
    },
    /// One radius for every photon (progressive photon mapping's pass radius).
    Fixed(f32),
}

/// A node of the sphere hierarchy: its box, and either its photons
/// (`count` > 0: photons `first..first + count`) or its children (`count`
/// = 0: the left child follows it, the right one is node `first`).
#[derive(Debug, Clone, Copy)]
#[repr(C)]
struct Node {
    lo: [f32; 3],
    hi: [f32; 3],
    first: u32,
    count: u32,
}

const _: () = assert!(std::mem::size_of::<Node>() == 32);

/// A volume photon map.
#[derive(Debug, Default)]
pub struct VolumeMap {
    /// For the march: the photons in a kd-tree.
    points: PhotonMap,
    /// For the beam: the photons with their radii, in hierarchy order.
    spheres: Vec<VolumePhoton>,
    nodes: Vec<Node>,
    /// Photons emitted to build it.
    pub emitted: u64,
    /// Seconds to build it.
    pub build_seconds: f64,
}

impl VolumeMap {
    /// The map of `photons` for `estimate`, its beam radii as `radii` say.
    ///
    /// # Errors
    /// The kd-tree cannot be built: its message.
    pub fn build(
        photons: Vec<Photon>,
        emitted: u64,
        estimate: VolumeEstimate,
        radii: BeamRadii,
    ) -> Result<Self, String> {
        let start = std::time::Instant::now();
        let points = PhotonMap::build(photons, emitted)?;
        let mut map = VolumeMap { emitted, ..VolumeMap::default() };
        match estimate {
            VolumeEstimate::March => {}
            VolumeEstimate::Beam => {
                let mut spheres: Vec<VolumePhoton> = match radii {
                    BeamRadii::Fixed(radius) => {
                        points.photons().into_iter().map(|photon| VolumePhoton { photon, radius }).collect()
                    }
                    BeamRadii::Nearest { k, max } => points
                        .photons()
                        .par_iter()
                        .map_init(Neighbors::default, |scratch, p| {
                            // k + 1: the photon finds itself first.
                            points.nearest(p.pos(), k + 1, max * max, scratch);
                            let r2 = if scratch.len() > k {
                                scratch.iter().map(|nb| nb.d2).fold(0.0, f32::max)
                            } else {
                                max * max
                            };
                            VolumePhoton { photon: *p, radius: r2.sqrt().clamp(max * 1e-3, max) }
                        })
                        .collect(),
                };
                morton_order(&mut spheres, |s| s.photon.pos());
                map.nodes = Vec::with_capacity(spheres.len() / 2 + 1);
                if !spheres.is_empty() {
                    build_nodes(&spheres, 0, spheres.len(), &mut map.nodes);
                }
                map.spheres = spheres;
            }
        }
        map.points = points;
        map.build_seconds = start.elapsed().as_secs_f64();
        Ok(map)
    }

    /// Photons stored.
    #[must_use]
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Whether no photon is stored.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Memory held (see the module doc).
    #[must_use]
    pub fn bytes(&self) -> u64 {
        self.points.bytes() + (self.spheres.len() * 24 + self.nodes.len() * 32) as u64
    }

    /// Every stored photon.
    #[must_use]
    pub fn photons(&self) -> Vec<Photon> {
        self.points.photons()
    }

    /// The beam estimate along `ray` from its origin to `t_max` (the
    /// light `ray`'s origin receives): for each photon sphere the ray
    /// crosses, phase times flux times `transmittance(t_p)` over pi r^2,
    /// summed in the hierarchy's order (fixed: the same bits every run).
    pub fn beam(
        &self,
        ray: &Ray,
        t_max: f32,
        phase: HenyeyGreenstein,
        mut transmittance: impl FnMut(f32) -> Rgb,
    ) -> Rgb {
        let mut sum = Rgb::ZERO;
        if self.nodes.is_empty() {
            return sum;
        }
        let inv = ray.dir.map(|d| if d.abs() < 1e-30 { 1e-30f32.copysign(d) } else { d }).recip();
        let mut stack = [0u32; 64];
        let mut top = 1;
        while top > 0 {
            top -= 1;
            let node = &self.nodes[stack[top] as usize];
            let t0 = (Vec3::from(node.lo) - ray.origin) * inv;
            let t1 = (Vec3::from(node.hi) - ray.origin) * inv;
            let enter = t0.min(t1).max_element().max(0.0);
            let exit = t0.max(t1).min_element().min(t_max);
            if enter > exit {
                continue;
            }
            if node.count > 0 {
                for s in &self.spheres[node.first as usize..(node.first + node.count) as usize] {
                    let v = s.photon.pos() - ray.origin;
                    let t = v.dot(ray.dir);
                    if t < 0.0 || t > t_max {
                        continue;
                    }
                    let r2 = s.radius * s.radius;
                    if v.length_squared() - t * t >= r2 {
                        continue;
                    }
                    // Light travels along -from; it leaves toward -ray.dir.
                    let f = phase.p(s.photon.from_dir().dot(ray.dir));
                    sum += s.photon.flux() * transmittance(t) * (f / (PI * r2));
                }
            } else if top + 2 <= stack.len() {
                let here = stack[top] + 1;
                stack[top] = node.first;
                stack[top + 1] = here;
                top += 2;
            }
        }
        sum
    }

    /// The point estimate at `x` of the radiance scattered toward `wo`
    /// (see the module doc), from the `k` nearest within `max_radius`;
    /// needs a map built for the march.
    pub fn point(
        &self,
        x: Vec3,
        wo: Vec3,
        phase: HenyeyGreenstein,
        k: usize,
        max_radius: f32,
        scratch: &mut Neighbors,
    ) -> Rgb {
        let max_d2 = max_radius * max_radius;
        self.points.nearest(x, k, max_d2, scratch);
        if scratch.is_empty() {
            return Rgb::ZERO;
        }
        let (r2, skip) = gather_radius(scratch, k, max_d2);
        if r2 <= 0.0 {
            return Rgb::ZERO;
        }
        let mut sum = Rgb::ZERO;
        for (i, nb) in scratch.iter().enumerate() {
            if i != skip {
                // Light travels along -from and leaves toward wo.
                sum += nb.data.flux() * phase.p(-nb.data.from_dir().dot(wo));
            }
        }
        sum / (4.0 / 3.0 * PI * r2 * r2.sqrt())
    }
}

/// Build the hierarchy over `spheres[lo..hi]` (in Morton order, so halves
/// are compact), appending nodes depth first; returns the node's index.
fn build_nodes(spheres: &[VolumePhoton], lo: usize, hi: usize, nodes: &mut Vec<Node>) -> u32 {
    let (mut a, mut b) = (Vec3::INFINITY, Vec3::NEG_INFINITY);
    for s in &spheres[lo..hi] {
        a = a.min(s.photon.pos() - Vec3::splat(s.radius));
        b = b.max(s.photon.pos() + Vec3::splat(s.radius));
    }
    let index = nodes.len() as u32;
    nodes.push(Node { lo: a.to_array(), hi: b.to_array(), first: lo as u32, count: (hi - lo) as u32 });
    if hi - lo > LEAF {
        let mid = lo + (hi - lo) / 2;
        build_nodes(spheres, lo, mid, nodes);
        let right = build_nodes(spheres, mid, hi, nodes);
        nodes[index as usize].first = right;
        nodes[index as usize].count = 0;
    }
    index
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::{Pass, Rng, uniform_sphere};

    /// Photons of an isotropic point source of power `phi` in an infinite
    /// medium, stored (power unchanged) at their first scattering event:
    /// free paths of rate sigma_t, kept as scatterings with probability
    /// the albedo, directions from the source.
    fn first_scatterings(n: u32, phi: f32, sigma_s: f32, sigma_t: f32) -> Vec<Photon> {
        let mut rng = Rng::new(31, Pass::Test, 0, 0);
        let mut out = Vec::new();
        for _ in 0..n {
            let d = uniform_sphere(rng.vec2());
            let t = -(1.0 - rng.f32()).ln() / sigma_t;
            if rng.f32() < sigma_s / sigma_t {
                out.push(Photon::new(d * t, -d, Rgb::splat(phi / n as f32), [0.5; 3], 1));
            }
        }
        out
    }

    /// The closed form: at distance rho, the estimate's expected
    /// value is sigma_s Phi e^(-sigma_t rho) / (16 pi^2 rho^2) (isotropic
    /// phase). Averaged over points on the sphere of radius rho (each
    /// point's estimate is correlated with its neighbours', so the spread
    /// is taken over well-separated points), within 5 standard errors plus
    /// the kernel's second-order bias, (r / rho)^2 relative at most.
    #[test]
    fn the_point_estimate_matches_a_point_source_in_an_infinite_medium() {
        let (phi, ss, st) = (4.0f32, 0.6f32, 1.0f32);
        let photons = first_scatterings(600_000, phi, ss, st);
        let map = VolumeMap::build(photons, 600_000, VolumeEstimate::March, BeamRadii::Fixed(1.0)).unwrap();
        let iso = HenyeyGreenstein { g: 0.0 };
        let mut scratch = Neighbors::default();
        let mut rng = Rng::new(32, Pass::Test, 0, 0);
        let k = 100;
        for rho in [0.5f32, 1.0] {
            let expect = f64::from(ss * phi * (-st * rho).exp() / (16.0 * PI * PI * rho * rho));
            let mut values = Vec::new();
            let mut radius = 0.0f32;
            for _ in 0..200 {
                let x = uniform_sphere(rng.vec2()) * rho;
                values.push(f64::from(map.point(x, Vec3::X, iso, k, 1.0, &mut scratch).x));
                radius = radius.max(scratch.iter().map(|nb| nb.d2).fold(0.0, f32::max).sqrt());
            }
            let mean = values.iter().sum::<f64>() / values.len() as f64;
            let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (values.len() - 1) as f64;
            let se = (var / values.len() as f64).sqrt();
            let bias = f64::from(radius / rho).powi(2) * expect;
            assert!(radius < 0.3 * rho, "kernel radius {radius} too wide at rho {rho}");
            assert!((mean - expect).abs() < 5.0 * se + bias, "rho {rho}: {mean} +- {se} (bias {bias}) vs {expect}");
        }
    }

    /// The beam estimate equals the point estimate integrated along the
    /// ray, in expectation: for a ray through the same point source's
    /// photons (no extinction along the ray, T = 1), the beam sum against
    /// the line integral of the closed form, sigma_s Phi / (16 pi^2)
    /// integral e^(-sigma_t rho(t)) / rho(t)^2 dt, by the midpoint rule.
    #[test]
    fn the_beam_estimate_integrates_the_density_along_the_ray() {
        let (phi, ss, st) = (4.0f32, 0.6f32, 1.0f32);
        let photons = first_scatterings(600_000, phi, ss, st);
        let map =
            VolumeMap::build(photons, 600_000, VolumeEstimate::Beam, BeamRadii::Nearest { k: 50, max: 0.5 }).unwrap();
        assert!(map.bytes() >= 24 * map.len() as u64);
        let iso = HenyeyGreenstein { g: 0.0 };
        let mut values = Vec::new();
        let mut rng = Rng::new(33, Pass::Test, 0, 0);
        // Rays at distance h = 0.8 from the source, from t = -2 to 2 about
        // the closest point, in random directions.
        let h = 0.8f32;
        for _ in 0..200 {
            let d = uniform_sphere(rng.vec2());
            let side = crate::math::Frame::from_normal(d).to_world(Vec3::X) * h;
            let ray = Ray::new(side - 2.0 * d, d);
            values.push(f64::from(map.beam(&ray, 4.0, iso, |_| Rgb::ONE).x));
        }
        let n = 4000;
        let expect: f64 = (0..n)
            .map(|i| {
                let t = -2.0 + 4.0 * (f64::from(i) + 0.5) / f64::from(n);
                let rho2 = t * t + f64::from(h * h);
                f64::from(ss * phi) / (16.0 * std::f64::consts::PI.powi(2)) * (-f64::from(st) * rho2.sqrt()).exp()
                    / rho2
                    * 4.0
                    / f64::from(n)
            })
            .sum();
        let mean = values.iter().sum::<f64>() / values.len() as f64;
        let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (values.len() - 1) as f64;
        let se = (var / values.len() as f64).sqrt();
        // Kernel bias: radii about 0.1 at rho = 0.8 blur by (0.1 / 0.8)^2.
        let bias = 0.02 * expect;
        assert!((mean - expect).abs() < 5.0 * se + bias, "{mean} +- {se} vs {expect}");
    }
}

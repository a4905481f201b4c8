//! The photon integrator inside media (Jensen and Christensen 1998, with
//! the beam radiance estimate of Jarosz, Zwicker and Jensen 2008): what a
//! stretch of a camera or final-gather ray through a medium adds on its
//! way to the surface behind it, split by the last event before the ray so
//! each light path is counted once:
//!
//! - the transmittance to the surface (exact in homogeneous media, ratio
//!   tracking in grids), which scales everything found beyond;
//! - single scattering, L V: one shadow ray from a point sampled along the
//!   stretch, equiangularly toward the chosen light when it is a point or
//!   spot light (Kulla and Fajardo 2012: the density follows the 1/d^2
//!   falloff, so the fog's glow around a bulb has no fireflies), else by
//!   the extinction: truncated to the stretch in a homogeneous medium,
//!   where delta tracking collides in a grid;
//! - multiple scattering and volumetric caustics, everything else: the
//!   volume map and the volume caustic map (disjoint by construction, see
//!   [`crate::photon::trace`]), by the beam estimate or Jensen's ray march
//!   of point estimates at jittered steps of `volume_step` along camera
//!   rays, and by one point estimate per stretch along final-gather rays
//!   ([`VolumeGather`]).
//!
//! The beam estimate needs the transmittance to each photon's projection
//! on the ray: exact in a homogeneous medium; in a grid, the midpoint rule
//! on the density over 64 steps of the box, a deterministic curve shared
//! by every photon on the ray (its error falls as the square of the step).

use super::{RayCount, ScatterVertex, light_sample_from};
use crate::color::Rgb;
use crate::light::Light;
use crate::math::{Ray, Vec3};
use crate::medium::Medium;
use crate::photon::{Neighbors, PhotonMaps};
use crate::sampler::Sampler;
use crate::scene::Scene;
use crate::settings::{PhotonSettings, VolumeEstimate};
use std::f32::consts::FRAC_PI_2;

/// Steps of the transmittance curve through a grid for the beam estimate.
const GRID_STEPS: usize = 64;

/// What a stretch through a medium adds.
#[derive(Debug, Clone, Copy)]
pub struct Stretch {
    /// Radiance scattered toward the ray's origin along it.
    pub l: Rgb,
    /// The fraction of light from its far end that reaches its origin.
    pub transmittance: Rgb,
}

/// How a stretch gathers the volume maps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VolumeGather {
    /// As `volume_estimate` says (camera rays).
    Full,
    /// One point estimate at a uniformly chosen point of the stretch, times
    /// its length: unbiased over the stretch, and one k-nearest query in
    /// place of a beam query that may meet thousands of photon spheres
    /// (final-gather rays, many per pixel, each seen only after a diffuse
    /// bounce).
    OnePoint,
}

/// The stretch of `ray` from its origin to `end` inside medium `m`, with
/// the volume maps of `maps` gathered as `p` and `how` say.
#[allow(clippy::too_many_arguments)]
pub fn stretch(
    scene: &Scene,
    maps: &PhotonMaps,
    p: &PhotonSettings,
    ray: &Ray,
    end: f32,
    m: u32,
    how: VolumeGather,
    sampler: &mut Sampler,
    rays: &mut RayCount,
) -> Stretch {
    let medium = &scene.media[m as usize];
    let mut rng = sampler.stream();
    let transmittance = medium.transmittance(ray, end, &mut rng);
    let Some((a, b)) = medium.extent(ray, end) else { return Stretch { l: Rgb::ZERO, transmittance } };
    let mut l = single_scattering(scene, ray, (a, b), m, sampler, rays, &mut rng);
    if maps.volume.is_empty() && maps.volume_caustic.is_empty() {
        return Stretch { l, transmittance };
    }
    let curve = Transmittances::along(medium, ray, (a, b));
    let phase = medium.phase();
    // Photons lie inside the scene's bounds (or within a radius of them):
    // an endless stretch is marched only to there.
    let reach = b.min(exit_distance(scene, ray) + p.volume_max_radius);
    let point = |t: f32, scratch: &mut Neighbors| {
        let x = ray.at(t);
        let mut found = Rgb::ZERO;
        for map in [&maps.volume, &maps.volume_caustic] {
            found += map.point(x, -ray.dir, phase, p.volume_k as usize, p.volume_max_radius, scratch);
        }
        found * curve.at(t)
    };
    match (how, p.volume_estimate) {
        (VolumeGather::OnePoint, _) => {
            if reach > a {
                let t = a + sampler.get_1d() * (reach - a);
                l += point(t, &mut Neighbors::default()) * (reach - a);
            }
        }
        (VolumeGather::Full, VolumeEstimate::Beam) => {
            for map in [&maps.volume, &maps.volume_caustic] {
                l += map.beam(ray, end, phase, |t| curve.at(t));
            }
        }
        (VolumeGather::Full, VolumeEstimate::March) => {
            let mut scratch = Neighbors::default();
            let jitter = sampler.get_1d();
            let steps = ((reach - a) / p.volume_step).ceil().max(0.0) as u64;
            for i in 0..steps {
                let t = a + (i as f32 + jitter) * p.volume_step;
                if t >= reach {
                    break;
                }
                l += point(t, &mut scratch) * p.volume_step;
            }
        }
    }
    Stretch { l, transmittance }
}

/// Single scattering along `ray` over `[a, b]` in medium `m`: one shadow
/// ray from one sampled point (see the module doc).
fn single_scattering(
    scene: &Scene,
    ray: &Ray,
    (a, b): (f32, f32),
    m: u32,
    sampler: &mut Sampler,
    rays: &mut RayCount,
    rng: &mut crate::sampling::Rng,
) -> Rgb {
    let (u_pick, u_t, u_light) = (sampler.get_1d(), sampler.get_1d(), sampler.get_2d());
    let Some((i, pick)) = scene.pick_light(u_pick) else { return Rgb::ZERO };
    let medium = &scene.media[m as usize];
    let sample = match &scene.lights[i] {
        Light::Point { position, .. } | Light::Spot { position, .. } => equiangular(ray, *position, a, b, u_t),
        _ => None,
    };
    // The point and the factor that turns the light arriving there into
    // the radiance toward the ray's origin.
    let (x, factor) = match (sample, medium) {
        (Some((t, pdf)), _) => {
            let x = ray.at(t);
            (x, medium.sigma_s(x) * medium.transmittance(ray, t, rng) / pdf)
        }
        // In a grid, where delta tracking collides: the density's own
        // distribution, so the plume's thin edges and empty corners of
        // the box cost no samples (its weight holds sigma_s and the
        // transmittance; passing without a collision adds nothing).
        (None, Medium::Grid(_)) => {
            let f = medium.sample_distance(ray, b, 0, rng);
            if !f.scattered {
                return Rgb::ZERO;
            }
            (ray.at(f.t), f.weight())
        }
        (None, Medium::Homogeneous(h)) => {
            let Some((t, pdf)) = along_extinction(h.sigma_t().element_sum() / 3.0, a, b, u_t) else {
                return Rgb::ZERO;
            };
            let x = ray.at(t);
            (x, medium.sigma_s(x) * medium.transmittance(ray, t, rng) / pdf)
        }
    };
    if factor == Rgb::ZERO {
        return Rgb::ZERO;
    }
    let v = ScatterVertex::in_medium(scene, x, -ray.dir, m);
    factor * light_sample_from(scene, &v, i, pick, u_light, sampler, rays, 1.0, 0.0)
}

/// Equiangular sampling of a distance in `[a, b]` along `ray` toward the
/// point `light`: density h / ((theta_b - theta_a) (h^2 + (t - delta)^2)),
/// delta the distance to the closest point and h the light's distance
/// from the ray. `None` when the light lies on the ray's line.
fn equiangular(ray: &Ray, light: Vec3, a: f32, b: f32, u: f32) -> Option<(f32, f32)> {
    let delta = (light - ray.origin).dot(ray.dir);
    let h = (ray.origin + ray.dir * delta - light).length();
    if h <= 1e-6 * (1.0 + delta.abs()) {
        return None;
    }
    let theta_a = ((a - delta) / h).atan();
    let theta_b = if b.is_finite() { ((b - delta) / h).atan() } else { FRAC_PI_2 };
    let span = theta_b - theta_a;
    if span <= 0.0 {
        return None;
    }
    let t = (delta + h * (theta_a + u * span).tan()).clamp(a, b);
    let d = t - delta;
    Some((t, h / (span * (h * h + d * d))))
}

/// A distance in `[a, b]` by an extinction `sigma` (a homogeneous
/// medium's mean sigma_t): its exponential truncated to the stretch
/// (uniform if it is 0 and the stretch finite).
fn along_extinction(sigma: f32, a: f32, b: f32, u: f32) -> Option<(f32, f32)> {
    if sigma > 0.0 {
        let mass = if b.is_finite() { 1.0 - (-sigma * (b - a)).exp() } else { 1.0 };
        let t = (a - (1.0 - u * mass).ln() / sigma).min(b);
        return Some((t, sigma * (-sigma * (t - a)).exp() / mass));
    }
    (b.is_finite() && b > a).then(|| (a + u * (b - a), 1.0 / (b - a)))
}

/// How far `ray` runs before it leaves the scene's bounds.
fn exit_distance(scene: &Scene, ray: &Ray) -> f32 {
    let inv = ray.dir.recip();
    let t0 = (scene.bounds.0 - ray.origin) * inv;
    let t1 = (scene.bounds.1 - ray.origin) * inv;
    t0.max(t1).min_element().max(0.0)
}

/// The transmittance from a ray's origin to many distances along it.
enum Transmittances {
    /// e^(-sigma_t t).
    Exact(Rgb),
    /// Optical depth at the ends of `GRID_STEPS` equal steps from `a`.
    Table { a: f32, step: f32, depth: Vec<Rgb> },
}

impl Transmittances {
    fn along(medium: &Medium, ray: &Ray, (a, b): (f32, f32)) -> Self {
        match medium {
            Medium::Homogeneous(h) => Transmittances::Exact(h.sigma_t()),
            Medium::Grid(_) => {
                let step = (b - a) / GRID_STEPS as f32;
                let mut depth = Vec::with_capacity(GRID_STEPS + 1);
                let mut sum = Rgb::ZERO;
                depth.push(sum);
                for i in 0..GRID_STEPS {
                    sum += medium.sigma_t(ray.at(a + (i as f32 + 0.5) * step)) * step;
                    depth.push(sum);
                }
                Transmittances::Table { a, step, depth }
            }
        }
    }

    fn at(&self, t: f32) -> Rgb {
        match self {
            Transmittances::Exact(sigma_t) => (-*sigma_t * t).exp(),
            Transmittances::Table { a, step, depth } => {
                let x = ((t - a) / step).clamp(0.0, GRID_STEPS as f32);
                let i = (x as usize).min(GRID_STEPS - 1);
                let f = x - i as f32;
                (-(depth[i] * (1.0 - f) + depth[i + 1] * f)).exp()
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Equiangular sampling's density integrates to 1 over its interval
    /// and its samples follow it (the mean of 1 / pdf is the length).
    #[test]
    fn equiangular_density_is_normalised() {
        let ray = Ray::new(Vec3::new(0.0, 0.0, 0.0), Vec3::X);
        let light = Vec3::new(1.5, 0.7, 0.0);
        let (a, b) = (0.25f32, 4.0f32);
        let n = 100_000;
        let mut inv_sum = 0.0f64;
        for i in 0..n {
            let u = (i as f32 + 0.5) / n as f32;
            let (t, pdf) = equiangular(&ray, light, a, b, u).unwrap();
            assert!((a..=b).contains(&t));
            inv_sum += 1.0 / f64::from(pdf);
        }
        let length = inv_sum / f64::from(n);
        assert!((length - f64::from(b - a)).abs() < 1e-3, "{length}");
        // Straight at the light: no equiangular sample.
        assert!(equiangular(&ray, Vec3::new(2.0, 0.0, 0.0), a, b, 0.5).is_none());
    }

    #[test]
    fn truncated_exponential_density_is_normalised() {
        for (a, b) in [(0.0f32, 2.0f32), (1.0, f32::INFINITY)] {
            let n = 100_000;
            // E[g(t) / pdf(t)] = integral of g: with g = e^(-t), the integral is e^-a - e^-b.
            let mut sum = 0.0f64;
            for i in 0..n {
                let (t, pdf) = along_extinction(0.8, a, b, (i as f32 + 0.5) / n as f32).unwrap();
                sum += f64::from((-t).exp() / pdf);
            }
            let expect = f64::from((-a).exp() - if b.is_finite() { (-b).exp() } else { 0.0 });
            assert!(
                (sum / f64::from(n) - expect).abs() < 1e-3 * expect,
                "{a}..{b}: {} vs {expect}",
                sum / f64::from(n)
            );
        }
    }
}

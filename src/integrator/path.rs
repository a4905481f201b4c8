//! The reference path tracer: unbiased, and the ground truth every
//! photon-map image is measured against.
//!
//! At each non-delta vertex, one shadow ray toward a light chosen by power
//! (next-event estimation) and one BSDF-sampled continuation; emission that
//! the continuation finds is weighted against the shadow ray by the power
//! heuristic, so each light path is counted once. Delta lobes (mirror,
//! glass) are followed exactly and see emission with full weight. After
//! three bounces, Russian roulette by throughput. `max_depth` counts
//! scattering events: a path with d events contributes for d <= max_depth.
//!
//! In media the path samples its free flight along each segment (delta
//! tracking in grids; in chromatic media by one channel per path, with the
//! spectral MIS of [`SpectralMis`]); where it scatters, the medium point is a vertex like
//! a surface one: a shadow ray with the phase function (its transmittance
//! by ratio tracking through grids), a phase-sampled continuation, and the
//! same MIS weights. Null boundaries are passed without counting as events.

use super::{Flight, Prev, RayCount, ScatterVertex, direct_light, emission_found, fly, roulette};
use crate::color::Rgb;
use crate::material::Transport;
use crate::math::Ray;
use crate::medium::SpectralMis;
use crate::sampler::Sampler;
use crate::scene::{Scene, spawn};
use crate::settings::Settings;

/// The path tracer and its settings.
#[derive(Debug, Clone)]
pub struct PathTracer {
    /// Its settings (`max_depth`, samples, seed).
    pub settings: Settings,
}

impl PathTracer {
    /// Radiance arriving along `ray` (a camera ray).
    pub fn radiance(&self, scene: &Scene, ray: Ray, sampler: &mut Sampler, rays: &mut RayCount) -> Rgb {
        radiance(scene, &self.settings, ray, sampler, rays)
    }
}

/// Radiance arriving along `ray` (a camera ray).
fn radiance(scene: &Scene, settings: &Settings, mut ray: Ray, sampler: &mut Sampler, rays: &mut RayCount) -> Rgb {
    let mut l = Rgb::ZERO;
    let mut beta = Rgb::ONE;
    // Where the last non-delta scattering happened and its BSDF pdf; `None`
    // after the camera or a delta lobe (then emission takes full weight).
    let mut prev: Option<Prev> = None;
    // Product of the refraction radiance scales along the path.
    let mut eta_scale = 1.0f32;
    let mut depth = 0;
    let mut medium = scene.camera_medium;
    // Drawn only where media exist (a vacuum scene keeps its dimensions).
    let mut spectral = SpectralMis::new(if scene.media.is_empty() { 0.0 } else { sampler.get_1d() });
    loop {
        rays.total += 1;
        let found = match fly(scene, ray, medium, &mut spectral, &mut beta, sampler) {
            Flight::Surface(hit) => Some(hit),
            Flight::Escaped => None,
            Flight::Absorbed => break,
            Flight::Scattered(p, m) => {
                if depth == settings.max_depth {
                    break;
                }
                depth += 1;
                let v = ScatterVertex::in_medium(scene, p, -ray.dir, m);
                l += beta * direct_light(scene, &v, sampler, rays, 1, 1);
                let (wi, pdf) = scene.media[m as usize].phase().sample(ray.dir, sampler.get_2d());
                prev = Some(Prev { p, bsdf: pdf, light_samples: 1.0 });
                ray = Ray::new(p, wi);
                medium = Some(m);
                if !roulette(&mut beta, eta_scale, depth, settings.max_survival(), sampler) {
                    break;
                }
                continue;
            }
        };
        l += beta * emission_found(scene, found.as_ref(), ray.dir, prev);
        let Some(hit) = found else { break };
        if depth == settings.max_depth {
            break;
        }
        depth += 1;

        let wo = -ray.dir;
        let mat = scene.material(&hit);
        let mat = &*mat;
        if !mat.is_delta() {
            l += beta * direct_light(scene, &ScatterVertex::surface(&hit, mat, wo), sampler, rays, 1, 1);
        }
        let (u, u_lobe) = (sampler.get_2d(), sampler.get_1d());
        let Some(s) = mat.sample(&hit.shading, wo, u, u_lobe, Transport::Radiance) else {
            break;
        };
        beta *= s.weight;
        eta_scale *= s.radiance_scale;
        prev = (!s.lobe.is_specular()).then_some(Prev { p: hit.p, bsdf: s.pdf, light_samples: 1.0 });
        medium = scene.medium_after(&hit, s.wi);
        ray = spawn(&hit, s.wi);

        if !roulette(&mut beta, eta_scale, depth, settings.max_survival(), sampler) || beta == Rgb::ZERO {
            break;
        }
    }
    l
}

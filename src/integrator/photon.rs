//! The photon-map gather pass.
//!
//! `gather = "direct"`: camera rays follow mirrors and glass (delta lobes)
//! by recursion; at the first non-specular hit x the global map's radiance
//! estimate gives all reflected light, L_r(x, w) = sum f dPhi / (c pi r^2),
//! plus whatever x emits. Path classes: L D E and L (S|D)* D S* E through the
//! estimate, L S* E by following the speculars to an emitter or the
//! background. Nothing is counted twice, since the only estimate is at the
//! path's first diffuse vertex.

use super::RayCount;
use crate::color::Rgb;
use crate::material::Transport;
use crate::math::Ray;
use crate::photon::{EstimateParams, Neighbor, PhotonMaps};
use crate::sampling::Rng;
use crate::scene::{Scene, spawn};

/// Reusable per-thread buffers of the gather pass.
#[derive(Debug, Default)]
pub struct Scratch {
    neighbors: Vec<Neighbor>,
}

/// The estimate parameters of the scene's `[photons]` table.
#[must_use]
pub fn estimate_params(scene: &Scene) -> EstimateParams {
    let p = &scene.photons;
    EstimateParams { k: p.k as usize, max_radius: p.max_radius, filter: p.filter, disc: true }
}

/// Radiance along camera ray `ray` by the global map at the first diffuse hit.
pub fn radiance_direct(
    scene: &Scene,
    maps: &PhotonMaps,
    mut ray: Ray,
    rng: &mut Rng,
    rays: &mut RayCount,
    scratch: &mut Scratch,
) -> Rgb {
    let params = estimate_params(scene);
    let mut l = Rgb::ZERO;
    let mut beta = Rgb::ONE;
    for depth in 0..=scene.render.max_depth {
        rays.total += 1;
        let Some(hit) = scene.intersect(&ray) else {
            return l + beta * scene.background;
        };
        l += beta * scene.emitted(&hit);
        let mat = scene.material(&hit);
        let wo = -ray.dir;
        if !mat.is_delta() {
            let n = hit.shading.ng * hit.shading.ng.dot(wo).signum();
            let est = maps
                .global
                .estimate(hit.p, n, &params, &mut scratch.neighbors, |ph| mat.eval(&hit.shading, wo, ph.from_dir()));
            return l + beta * est;
        }
        if depth == scene.render.max_depth {
            break;
        }
        let (u, u_lobe) = (rng.vec2(), rng.f32());
        let Some(s) = mat.sample(&hit.shading, wo, u, u_lobe, Transport::Radiance) else { break };
        beta *= s.weight;
        ray = spawn(&hit, s.wi);
    }
    l
}

//! Next-event estimation with multiple importance sampling, shared by
//! every integrator: shadow rays toward lights chosen by power from a
//! scattering vertex, and the MIS weight of emission that a BSDF-sampled
//! ray finds instead. A vertex is anything that scatters light toward a
//! direction: a surface with its BSDF, or a medium point with its phase
//! function ([`ScatterVertex`]).

use super::{RayCount, streams};
use crate::color::Rgb;
use crate::material::Material;
use crate::math::{Ray, Vec2, Vec3};
use crate::medium::HenyeyGreenstein;
use crate::sampler::Sampler;
use crate::sampling::{Rng, power_heuristic};
use crate::scene::{Hit, Scene, spawn};

/// A point that scatters light toward `wo`: what direct lighting needs.
#[derive(Debug, Clone, Copy)]
pub enum ScatterVertex<'a> {
    /// A surface point and its material.
    Surface {
        /// The hit.
        hit: &'a Hit,
        /// Its material.
        material: &'a Material,
        /// The direction light leaves toward (back along the path).
        wo: Vec3,
    },
    /// A point inside a medium.
    Medium {
        /// Its position.
        p: Vec3,
        /// The direction light leaves toward (back along the path).
        wo: Vec3,
        /// The medium's phase function.
        phase: HenyeyGreenstein,
        /// The medium's index in the scene.
        medium: u32,
    },
}

impl ScatterVertex<'_> {
    /// A surface vertex.
    #[must_use]
    pub fn surface<'a>(hit: &'a Hit, material: &'a Material, wo: Vec3) -> ScatterVertex<'a> {
        ScatterVertex::Surface { hit, material, wo }
    }

    /// A vertex in medium `medium` of `scene` at `p`.
    #[must_use]
    pub fn in_medium(scene: &Scene, p: Vec3, wo: Vec3, medium: u32) -> ScatterVertex<'static> {
        ScatterVertex::Medium { p, wo, phase: scene.media[medium as usize].phase(), medium }
    }

    /// Its position.
    #[must_use]
    pub fn position(&self) -> Vec3 {
        match self {
            ScatterVertex::Surface { hit, .. } => hit.p,
            ScatterVertex::Medium { p, .. } => *p,
        }
    }

    /// A shadow ray leaving toward `wi`, and the medium it starts in.
    #[must_use]
    pub fn shadow_ray(&self, scene: &Scene, wi: Vec3) -> (Ray, Option<u32>) {
        match self {
            ScatterVertex::Surface { hit, .. } => (spawn(hit, wi), scene.medium_after(hit, wi)),
            ScatterVertex::Medium { p, medium, .. } => (Ray::new(*p, wi), Some(*medium)),
        }
    }

    /// The scattering function toward `wi` and the cosine factor it is
    /// multiplied by (|wi . Ns| for a BSDF; 1 for a phase function, whose
    /// angle lies between the light's travel, -wi, and `wo`).
    #[must_use]
    pub fn eval(&self, wi: Vec3) -> (Rgb, f32) {
        match self {
            ScatterVertex::Surface { hit, material, wo } => {
                (material.eval(&hit.shading, *wo, wi), wi.dot(hit.shading.n).abs())
            }
            ScatterVertex::Medium { wo, phase, .. } => (Rgb::splat(phase.p(-wi.dot(*wo))), 1.0),
        }
    }

    /// The solid-angle density with which the vertex's own sampling picks
    /// `wi`.
    #[must_use]
    pub fn pdf(&self, wi: Vec3) -> f32 {
        match self {
            ScatterVertex::Surface { hit, material, wo } => material.pdf(&hit.shading, *wo, wi),
            ScatterVertex::Medium { wo, phase, .. } => phase.p(-wi.dot(*wo)),
        }
    }
}

/// The vertex a BSDF-sampled ray left, for weighting the emission the ray
/// finds against that vertex's light samples (multiple importance
/// sampling, power heuristic with sample counts).
#[derive(Debug, Clone, Copy)]
pub struct Prev {
    /// The vertex's position.
    pub p: Vec3,
    /// The BSDF's solid-angle density of the ray, times the BSDF samples
    /// drawn at the vertex.
    pub bsdf: f32,
    /// The light samples drawn at the vertex.
    pub light_samples: f32,
}

/// Direct light at `hit` toward `wo` from `light_samples` shadow rays, each
/// toward a light chosen by power and stratified over the lights and their
/// surfaces (a child sequence of `sampler`). Each is weighted by the power
/// heuristic against the `bsdf_samples` BSDF samples drawn at the same
/// vertex that can find the same light (0: none, full weight); delta
/// lights take weight 1 (BSDF sampling cannot find them).
#[allow(clippy::too_many_arguments)]
pub fn direct_light(
    scene: &Scene,
    v: &ScatterVertex,
    sampler: &mut Sampler,
    rays: &mut RayCount,
    light_samples: u32,
    bsdf_samples: u32,
) -> Rgb {
    if light_samples == 1 {
        return light_sample(scene, v, sampler, rays, 1.0, bsdf_samples as f32);
    }
    let mut sum = Rgb::ZERO;
    for j in 0..light_samples {
        let mut child = sampler.child(streams::DIRECT, light_samples, j);
        sum += light_sample(scene, v, &mut child, rays, light_samples as f32, bsdf_samples as f32);
    }
    sum / light_samples as f32
}

/// One shadow-ray estimate of direct light (see [`direct_light`]).
#[allow(clippy::too_many_arguments)]
fn light_sample(
    scene: &Scene,
    v: &ScatterVertex,
    sampler: &mut Sampler,
    rays: &mut RayCount,
    n_light: f32,
    n_bsdf: f32,
) -> Rgb {
    let u_pick = sampler.get_1d();
    let u = sampler.get_2d();
    let Some((i, pick)) = scene.pick_light(u_pick) else {
        return Rgb::ZERO;
    };
    light_sample_from(scene, v, i, pick, u, sampler, rays, n_light, n_bsdf)
}

/// One shadow-ray estimate of the light from light `i`, chosen with
/// probability `pick`, with the sample `u` on it (the MIS weight as in
/// [`direct_light`]).
#[allow(clippy::too_many_arguments)]
pub fn light_sample_from(
    scene: &Scene,
    v: &ScatterVertex,
    i: usize,
    pick: f32,
    u: Vec2,
    sampler: &mut Sampler,
    rays: &mut RayCount,
    n_light: f32,
    n_bsdf: f32,
) -> Rgb {
    let light = &scene.lights[i];
    let Some(ls) = light.sample_li(&scene.light_context(), v.position(), u) else {
        return Rgb::ZERO;
    };
    let (f, cos) = v.eval(ls.wi);
    if f == Rgb::ZERO {
        return Rgb::ZERO;
    }
    rays.total += 1;
    let (ray, medium) = v.shadow_ray(scene, ls.wi);
    // Only media draw random numbers here (ratio tracking); a scene
    // without them keeps its sampler's dimensions as they were.
    let mut rng = if scene.media.is_empty() { Rng::from_key(0, 0) } else { sampler.stream() };
    let tr = scene.transmittance(ray, ls.dist, medium, &mut rng);
    if tr == Rgb::ZERO {
        return Rgb::ZERO;
    }
    let pdf = pick * ls.pdf;
    let weight = if ls.delta || n_bsdf == 0.0 { 1.0 } else { power_heuristic(n_light * pdf, n_bsdf * v.pdf(ls.wi)) };
    f * ls.li * tr * (cos * weight / pdf)
}

/// Emission a BSDF-sampled ray along `dir` finds: what `hit` emits toward
/// the ray, or the background or environment when the ray missed (`hit`
/// is `None`), weighted against the light samples of the vertex the ray
/// left, `prev`; `None` after the camera or a delta lobe, whose rays no
/// shadow ray competes with (full weight).
#[must_use]
pub fn emission_found(scene: &Scene, hit: Option<&Hit>, dir: Vec3, prev: Option<Prev>) -> Rgb {
    let (le, light, p, n) = match hit {
        // A light at infinity is found by its direction.
        None => (scene.background_radiance(dir), scene.background_light, dir, Vec3::ZERO),
        Some(h) => (scene.emitted(h), scene.shapes[h.shape as usize].light, h.p, h.shading.ng),
    };
    if le == Rgb::ZERO {
        return Rgb::ZERO;
    }
    match (prev, light) {
        (Some(prev), Some(li)) => le * emission_weight(scene, li, &prev, p, n),
        _ => le,
    }
}

/// The MIS weight of emission found by BSDF sampling from `prev` on light
/// `light`, at point `p` with normal `n` (for a light at infinity, `p` is
/// the direction toward it and `n` is ignored).
#[must_use]
pub fn emission_weight(scene: &Scene, light: u32, prev: &Prev, p: Vec3, n: Vec3) -> f32 {
    let l = &scene.lights[light as usize];
    let light_pdf = scene.light_pick_prob(light as usize) * l.pdf_li(&scene.light_context(), prev.p, p, n);
    power_heuristic(prev.bsdf, prev.light_samples * light_pdf)
}

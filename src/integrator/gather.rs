//! The photon integrator's gathering: a camera path walked through
//! specular surfaces to its gather point ([`walk`]), and final-gather rays
//! traced to the surface whose photon estimate they take
//! ([`trace_gather_ray`], [`final_gather`]), reading the maps and the
//! translucency hierarchy ([`PhotonData`]). The path classes each part
//! covers are written out in [`super::photon`]; the irradiance cache and
//! the gather point's shading are built on these.

use super::volume::VolumeGather;
use super::{Prev, RayCount, ScatterVertex, direct_light, emission_found, roulette, streams};
use crate::bssrdf::Translucency;
use crate::color::Rgb;
use crate::material::{Material, Transport};
use crate::math::{Ray, Vec3};
use crate::photon::{EstimateParams, Neighbors, PhotonMaps, SurfaceClass, surface_class};
use crate::sampler::Sampler;
use crate::scene::{Hit, Passed, Scene, spawn};
use crate::settings::{Gather, Settings};

/// What the photon integrator gathers from: its settings, the photon maps
/// and the translucency hierarchy, all built before the image.
#[derive(Debug)]
pub struct PhotonData {
    /// The integrator's settings.
    pub settings: Settings,
    /// The photon maps.
    pub maps: PhotonMaps,
    /// The subsurface sample points and their octrees (empty without
    /// translucent materials).
    pub translucency: Translucency,
}

/// Reusable per-thread buffers of the gather pass.
#[derive(Debug, Default)]
pub struct Scratch {
    pub(super) neighbors: Neighbors,
    pub(super) records: Vec<(u32, f32)>,
}

/// Where a camera path meets its first non-specular surface x: the light
/// found on the way there and what x needs to be shaded.
#[derive(Debug, Clone, Copy)]
pub struct GatherPoint {
    /// The hit at x.
    pub hit: Hit,
    /// The direction back along the path.
    pub wo: Vec3,
    /// The path's throughput up to x.
    pub beta: Rgb,
    /// The path's length from the camera to x (for pixel footprints).
    pub distance: f32,
}

/// A camera path walked to its gather point.
#[derive(Debug, Clone, Copy)]
pub struct Walk {
    /// Light found on the way (emitters seen, direct light at sharp glossy
    /// vertices, diffusion out of translucent surfaces).
    pub l: Rgb,
    /// The gather point, unless the path left the scene or ended first.
    pub gather: Option<GatherPoint>,
}

/// Follow camera ray `ray` through specular surfaces to its first
/// non-specular hit (see the module doc), drawing from `sampler` exactly
/// as a render does: the cache's placement pass walks the same paths.
pub fn walk(scene: &Scene, data: &PhotonData, mut ray: Ray, sampler: &mut Sampler, rays: &mut RayCount) -> Walk {
    let settings = &data.settings;
    let depth_limit = settings.photons.specular_depth;
    let final_gather_on = settings.photons.gather == Gather::Final;
    let mut l = Rgb::ZERO;
    let mut beta = Rgb::ONE;
    let mut distance = 0.0f32;
    // The last sharp glossy vertex and its BSDF pdf, when its direct light
    // was sampled (see `emission_found`); `None` after the camera or a delta.
    let mut prev: Option<Prev> = None;
    let mut eta_scale = 1.0f32;
    let mut medium = scene.camera_medium;
    for depth in 0..=depth_limit {
        rays.total += 1;
        let Some(found) = pass_media(scene, data, ray, medium, VolumeGather::Full, &mut l, &mut beta, sampler, rays)
        else {
            break;
        };
        l += beta * emission_found(scene, found.as_ref(), ray.dir, prev);
        let Some(hit) = found else { break };
        distance += hit.t;
        let mat = scene.material(&hit);
        let mat = &*mat;
        let wo = -ray.dir;
        let class = surface_class(mat);
        match class {
            // Diffusion out of a translucent surface; its Fresnel reflection
            // follows below as a delta lobe.
            SurfaceClass::Translucent => l += beta * data.translucency.radiance(scene, &hit, wo),
            SurfaceClass::Estimated => return Walk { l, gather: Some(GatherPoint { hit, wo, beta, distance }) },
            SurfaceClass::Delta | SurfaceClass::SharpGlossy => {}
        }
        // A sharp glossy vertex: direct light by a shadow ray (in "direct"
        // mode the maps' own rule holds: light only by BSDF sampling).
        let sample_lights = final_gather_on && class.samples_lights();
        if sample_lights {
            l += beta * direct_light(scene, &ScatterVertex::surface(&hit, mat, wo), sampler, rays, 1, 1);
        }
        if depth == depth_limit {
            break;
        }
        let (u, u_lobe) = (sampler.get_2d(), sampler.get_1d());
        let Some(s) = mat.sample(&hit.shading, wo, u, u_lobe, Transport::Radiance) else { break };
        beta *= s.weight;
        eta_scale *= s.radiance_scale;
        if !roulette(&mut beta, eta_scale, depth + 1, settings.max_survival(), sampler) {
            break;
        }
        prev = (sample_lights && !s.lobe.is_specular()).then_some(Prev { p: hit.p, bsdf: s.pdf, light_samples: 1.0 });
        medium = scene.medium_after(&hit, s.wi);
        ray = spawn(&hit, s.wi);
    }
    Walk { l, gather: None }
}

/// Trace `ray` (in `medium`) to the next surface that scatters, adding
/// to `l` what each stretch through a medium scatters toward the ray's
/// origin and scaling `beta` by its transmittance (see [`super::volume`]).
/// `Some(hit)` or `Some(None)` (it left the scene); `None`: nothing gets
/// through.
#[allow(clippy::too_many_arguments)]
fn pass_media(
    scene: &Scene,
    data: &PhotonData,
    ray: Ray,
    medium: Option<u32>,
    how: VolumeGather,
    l: &mut Rgb,
    beta: &mut Rgb,
    sampler: &mut Sampler,
    rays: &mut RayCount,
) -> Option<Option<Hit>> {
    let passed = scene.pass(ray, medium, |r, end, m| {
        let s = super::volume::stretch(scene, &data.maps, &data.settings.photons, r, end, m, how, sampler, rays);
        *l += *beta * s.l;
        *beta *= s.transmittance;
        *beta != Rgb::ZERO
    });
    match passed {
        Passed::Surface(hit) => Some(Some(hit)),
        Passed::Escaped => Some(None),
        Passed::Stopped => None,
    }
}

/// The normal at `hit` on the side `wo` lies on, by the geometric normal
/// (the side photons must arrive from to count).
#[must_use]
pub fn gather_normal(hit: &Hit, wo: Vec3) -> Vec3 {
    hit.shading.ng * hit.shading.ng.dot(wo).signum()
}

/// Radiance reflected at `hit` toward `wo` by the estimate of `map`.
pub(super) fn reflected(
    map: &crate::photon::PhotonMap,
    hit: &Hit,
    n: Vec3,
    wo: Vec3,
    mat: &Material,
    params: &EstimateParams,
    scratch: &mut Neighbors,
) -> Rgb {
    map.estimate(hit.p, n, params, scratch, |ph| mat.eval(&hit.shading, wo, ph.from_dir()))
}

/// What a final-gather ray finds at surface `y`, arriving along `-wy`.
#[derive(Debug, Clone, Copy)]
pub struct Found {
    /// The radiance leaving `y` toward the ray's origin, as the maps
    /// estimate it (what `y` emits excluded: see the module doc).
    pub l: Rgb,
    /// Whether the ray ends at `y` (false: `y` is specular and the ray goes
    /// on by its BSDF).
    pub done: bool,
}

/// The radiance a final-gather ray finds leaving `y` toward `wy`: the
/// global map's estimate at a non-specular `y` (the precomputed irradiance
/// where `y` is Lambertian), the diffusion out of a translucent `y` (whose
/// Fresnel reflection the ray then follows), nothing at a specular `y`.
pub fn found_at(
    scene: &Scene,
    data: &PhotonData,
    y: &Hit,
    wy: Vec3,
    params: &EstimateParams,
    scratch: &mut Neighbors,
) -> Found {
    let ymat = scene.material(y);
    let ymat = &*ymat;
    match surface_class(ymat) {
        SurfaceClass::Translucent => return Found { l: data.translucency.radiance_local(scene, y, wy), done: false },
        SurfaceClass::Delta | SurfaceClass::SharpGlossy => return Found { l: Rgb::ZERO, done: false },
        SurfaceClass::Estimated => {}
    }
    let ny = gather_normal(y, wy);
    let max_d2 = params.max_radius * params.max_radius;
    let cached = match ymat.lambert_albedo() {
        Some(albedo) if !data.maps.irradiance.is_empty() => {
            data.maps.irradiance.lookup(y.p, ny, max_d2).map(|e| albedo * std::f32::consts::FRAC_1_PI * e)
        }
        _ => None,
    };
    let l = match cached {
        Some(l) => l,
        None => reflected(&data.maps.global, y, ny, wy, ymat, params, scratch),
    };
    Found { l, done: true }
}

/// Indirect light at `hit` by final gathering, plus the BSDF-sampled half
/// of direct light (see the module doc).
#[allow(clippy::too_many_arguments)]
pub(super) fn final_gather(
    scene: &Scene,
    data: &PhotonData,
    hit: &Hit,
    wo: Vec3,
    mat: &Material,
    sampler: &mut Sampler,
    rays: &mut RayCount,
    scratch: &mut Scratch,
) -> Rgb {
    let params = EstimateParams::of(&data.settings.photons);
    let n_rays = data.settings.photons.final_gather_rays;
    let mut sum = Rgb::ZERO;
    for j in 0..n_rays {
        // Each ray's own sequence: the gather's directions are stratified
        // among themselves and across the pixel's samples.
        let mut ray_sampler = sampler.child(streams::GATHER, n_rays, j);
        let (u, u_lobe) = (ray_sampler.get_2d(), ray_sampler.get_1d());
        let Some(s) = mat.sample(&hit.shading, wo, u, u_lobe, Transport::Radiance) else { continue };
        // Emission straight from x is the BSDF-sampled half of direct light.
        let light_samples = data.settings.photons.direct_samples as f32;
        let direct = (!s.lobe.is_specular()).then_some(Prev { p: hit.p, bsdf: n_rays as f32 * s.pdf, light_samples });
        let ray = GatherRay { from: hit, wi: s.wi, beta: s.weight, eta_scale: s.radiance_scale, direct };
        sum += trace_gather_ray(scene, data, &ray, &params, &mut ray_sampler, rays, &mut scratch.neighbors).l;
    }
    sum / n_rays as f32
}

/// A gather ray leaving `from` along `wi`, its throughput so far.
pub struct GatherRay<'a> {
    /// The gather point the ray leaves.
    pub from: &'a Hit,
    /// Its direction.
    pub wi: Vec3,
    /// Throughput: the BSDF weight of the first direction (1 for an
    /// irradiance ray).
    pub beta: Rgb,
    /// The radiance scale refractions so far applied (for roulette).
    pub eta_scale: f32,
    /// `Some`: emission met straight away is direct light, counted with
    /// this MIS weight against shadow rays from `from`; `None`: not counted
    /// (the caller has direct light in full by shadow rays).
    pub direct: Option<Prev>,
}

/// What a gather ray brings back.
pub struct Gathered {
    /// The radiance it carries to its origin, throughput applied.
    pub l: Rgb,
    /// Distance to the first surface it met (infinite: none).
    pub first_hit: f32,
}

/// Follow a gather ray through specular surfaces to its first
/// non-specular hit y and return what it finds there (the maps' estimate,
/// see [`found_at`]), plus, at every sharp glossy surface crossed on the
/// way, direct light by a shadow ray and emission met by the BSDF
/// continuation with the complementary weight (no photon map holds light
/// arriving by way of a glossy surface; emission met through delta surfaces
/// alone is the caustic map's).
pub fn trace_gather_ray(
    scene: &Scene,
    data: &PhotonData,
    gr: &GatherRay,
    params: &EstimateParams,
    sampler: &mut Sampler,
    rays: &mut RayCount,
    scratch: &mut Neighbors,
) -> Gathered {
    let mut ray = spawn(gr.from, gr.wi);
    let (mut beta, mut eta_scale) = (gr.beta, gr.eta_scale);
    let mut out = Gathered { l: Rgb::ZERO, first_hit: f32::INFINITY };
    let mut through_glossy = false;
    // The last glossy vertex's BSDF pdf when it sampled lights (else
    // emission after it has full weight: after a delta nothing else finds it).
    let mut glossy_prev: Option<Prev> = None;
    let depth_limit = data.settings.photons.final_gather_depth;
    let mut medium = scene.medium_after(gr.from, gr.wi);
    for crossed in 0..=depth_limit {
        rays.total += 1;
        let Some(found) =
            pass_media(scene, data, ray, medium, VolumeGather::OnePoint, &mut out.l, &mut beta, sampler, rays)
        else {
            break;
        };
        if crossed == 0 {
            if let Some(prev) = gr.direct {
                out.l += beta * emission_found(scene, found.as_ref(), ray.dir, Some(prev));
            }
        } else if through_glossy {
            out.l += beta * emission_found(scene, found.as_ref(), ray.dir, glossy_prev);
        }
        let Some(y) = found else { break };
        if crossed == 0 {
            out.first_hit = y.t;
        }
        let wy = -ray.dir;
        let at_y = found_at(scene, data, &y, wy, params, scratch);
        out.l += beta * at_y.l;
        if at_y.done {
            break;
        }
        let ymat = scene.material(&y);
        let ymat = &*ymat;
        let sample_lights = surface_class(ymat).samples_lights();
        if sample_lights {
            out.l += beta * direct_light(scene, &ScatterVertex::surface(&y, ymat, wy), sampler, rays, 1, 1);
        }
        if crossed == depth_limit {
            break;
        }
        let (u, u_lobe) = (sampler.get_2d(), sampler.get_1d());
        let Some(sy) = ymat.sample(&y.shading, wy, u, u_lobe, Transport::Radiance) else { break };
        through_glossy |= !sy.lobe.is_specular();
        glossy_prev =
            (sample_lights && !sy.lobe.is_specular()).then_some(Prev { p: y.p, bsdf: sy.pdf, light_samples: 1.0 });
        beta *= sy.weight;
        eta_scale *= sy.radiance_scale;
        if !roulette(&mut beta, eta_scale, crossed + 2, data.settings.max_survival(), sampler) {
            break;
        }
        medium = scene.medium_after(&y, sy.wi);
        ray = spawn(&y, sy.wi);
    }
    out
}

//! The photon pass: photons leave the lights (chosen in proportion to
//! power), bounce through the scene, and are stored where they land on
//! non-specular surfaces.
//!
//! - Each photon starts with Phi_light / (n p_light), p_light its light's
//!   choice probability (so Phi_total / n when lights are chosen by power).
//! - Photons follow light paths of [`crate::lightpath::walk`] (its
//!   Russian roulette and shading-normal correction); a [`MapSink`] decides
//!   what each map keeps. Mirrors, glass and sharp glossy surfaces reflect
//!   or refract photons and never store them (see
//!   [`super::class::surface_class`]); diffuse and rough glossy surfaces
//!   store them.
//! - The global map keeps every diffuse hit (paths L (S|D)* D); the caustic
//!   map keeps the first diffuse hit after one or more specular bounces
//!   (L S+ D) and stops at the first non-delta scattering. Translucent
//!   surfaces store photons (for their sample points' irradiance) and then
//!   reflect them (a delta lobe, still "specular") or re-emit them. The
//!   caustic pass aims its photons at specular objects through projection
//!   maps.
//! - In media, photons scatter by the walker's free flights. The surface
//!   passes go on through media (a caustic path ends at its first medium
//!   scattering: L S+ V is no surface caustic). The volume pass stores
//!   photons where they scatter: every event but a path's first straight
//!   from the light (single scattering comes from shadow rays) and the
//!   L S+ V ones in the volume map; the volume caustic pass, aimed at
//!   specular objects like the caustic pass, keeps only the L S+ V events
//!   (the first scattering after specular bounces only) and ends there.
//! - A pass of progressive photon mapping ([`progressive_pass`]) keeps
//!   one surface map of every landing after at least one scattering
//!   (global and caustic paths together; direct light is the shadow
//!   rays'), and volume maps whose photons' spheres share the pass's radius.
//! - Photon i of map m draws every random number from its own stream
//!   (seed, m, i), and chunks are concatenated in order: the maps are
//!   identical at any thread count.

use super::class::surface_class;
use super::irradiance::{IrradianceCache, IrradiancePoint};
use super::map::{EstimateParams, MAX_STORED, PhotonMap};
use super::projection::{ProjectionMap, Restricts, Target};
use super::record::{CAUSTIC, IRRADIANCE_POINT, Photon};
use super::volume::{BeamRadii, VolumeMap};
use crate::color::Rgb;
use crate::error::{Error, Result};
use crate::light::Emission;
use crate::lightpath::{LightSink, LightVertex, MediumVertex, Scattered, WalkLimits, walk};
use crate::sampling::{Discrete, Pass, Rng};
use crate::scene::Scene;
use crate::settings::{Gather, PhotonSettings, Settings};
use rayon::prelude::*;

/// Photons traced per parallel work item.
const CHUNK: u64 = 4096;

/// Switches of the photon pass.
#[derive(Debug, Clone, Copy)]
pub struct PhotonPassOptions {
    /// Aim caustic photons with projection maps (otherwise emit them like
    /// global photons and keep only the L S+ D ones).
    pub projection_maps: bool,
    /// Precompute irradiance at one in four global photons (with these
    /// estimate parameters) for final gathering.
    pub precompute_irradiance: Option<EstimateParams>,
}

impl Default for PhotonPassOptions {
    fn default() -> Self {
        PhotonPassOptions { projection_maps: true, precompute_irradiance: None }
    }
}

impl PhotonPassOptions {
    /// The options a photon-map render with `photons` needs: projection
    /// maps, and precomputed irradiance when final gathering will use it.
    #[must_use]
    pub fn for_settings(photons: &PhotonSettings) -> Self {
        let wanted = photons.gather == Gather::Final && photons.precompute_irradiance;
        PhotonPassOptions {
            precompute_irradiance: wanted.then(|| EstimateParams::of(photons)),
            ..PhotonPassOptions::default()
        }
    }
}

/// One photon in four also becomes an irradiance point (Christensen
/// suggests every 4th to 8th).
pub const IRRADIANCE_EVERY: f32 = 0.25;

/// The maps of one scene.
#[derive(Debug, Default)]
pub struct PhotonMaps {
    /// Every diffuse hit.
    pub global: PhotonMap,
    /// L S+ D hits.
    pub caustic: PhotonMap,
    /// Irradiance precomputed at one in four global photons (empty unless
    /// requested).
    pub irradiance: IrradianceCache,
    /// Scatterings in media after a diffuse, glossy or medium event.
    pub volume: VolumeMap,
    /// L S+ V scatterings in media.
    pub volume_caustic: VolumeMap,
    /// Wall-clock seconds of the whole pass (tracing and building).
    pub seconds: f64,
}

/// Which map a photon is traced for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum MapKind {
    Global,
    Caustic,
    /// Every landing but those straight from the light (progressive
    /// photon mapping's one surface map: direct light is by shadow rays).
    Indirect,
    /// Every medium scattering but the first straight from the light and
    /// the L S+ V ones.
    Volume,
    /// Those of them after a surface scattering (the rest come from
    /// [`MapKind::VolumeDirect`]).
    VolumeAfterSurface,
    /// Those of them before any surface scattering, the photons aimed at
    /// the media; the path ends at its first surface scattering.
    VolumeDirect,
    VolumeCaustic,
}

/// Run the photon pass: `global` and `caustic` photons emitted, with the
/// seed and depth limit of `settings`. Calls `progress(n)` as photons are
/// traced.
///
/// # Errors
/// A map cannot be built (too many stored photons, or no memory for them):
/// the error names the scene, the map and the key to change.
pub fn photon_pass(
    scene: &Scene,
    settings: &Settings,
    global: u64,
    caustic: u64,
    options: PhotonPassOptions,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<PhotonMaps> {
    let start = std::time::Instant::now();
    let fail = |map: &str, msg: String| too_many_stored(scene, "photons", map, &msg);
    let (photons, points) = trace_many(scene, settings, global, &Aim::everywhere(scene), MapKind::Global, progress)
        .map_err(|m| fail("global", m))?;
    let global_map = PhotonMap::build(photons, global).map_err(|m| fail("global", m))?;
    let irradiance = match options.precompute_irradiance {
        Some(params) => {
            IrradianceCache::build(&global_map, points, &params, IRRADIANCE_EVERY).map_err(|m| fail("global", m))?
        }
        None => IrradianceCache::default(),
    };
    let aim = if options.projection_maps { Aim::at_specular(scene) } else { Aim::everywhere(scene) };
    let (photons, _) =
        trace_many(scene, settings, caustic, &aim, MapKind::Caustic, progress).map_err(|m| fail("caustic", m))?;
    let caustic_map = PhotonMap::build(photons, caustic).map_err(|m| fail("caustic", m))?;
    let radii = BeamRadii::Nearest { k: settings.photons.volume_k as usize, max: settings.photons.volume_max_radius };
    let (volume_map, volume_caustic) = volume_pass(scene, settings, radii, progress).map_err(|m| fail("volume", m))?;
    Ok(PhotonMaps {
        global: global_map,
        caustic: caustic_map,
        irradiance,
        volume: volume_map,
        volume_caustic,
        seconds: start.elapsed().as_secs_f64(),
    })
}

/// The error of a map that cannot be built, naming the scene and the key
/// `table.key` that sets its photon count.
fn too_many_stored(scene: &Scene, table: &str, key: &str, msg: &str) -> Error {
    Error::Scene {
        file: scene.file.clone(),
        at: None,
        msg: format!("{table}.{key}: {msg} (lower [{table}] {key} or [render] max_depth)"),
    }
}

/// One pass of progressive photon mapping: `photons` emitted for a
/// surface map of every landing after at least one scattering (global and
/// caustic paths alike; direct light is the shadow rays'), and, in scenes
/// with media, the volume maps of `settings`' `[photons]` counts with
/// every photon's sphere of radius `volume_radius`. The caller gives each
/// pass its own seed in `settings`.
///
/// # Errors
/// As [`photon_pass`].
pub fn progressive_pass(
    scene: &Scene,
    settings: &Settings,
    photons: u64,
    volume_radius: f32,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<PhotonMaps> {
    let start = std::time::Instant::now();
    let fail = |key: &str, msg: String| too_many_stored(scene, "sppm", key, &msg);
    let (stored, _) = trace_many(scene, settings, photons, &Aim::everywhere(scene), MapKind::Indirect, progress)
        .map_err(|m| fail("photons_per_pass", m))?;
    let global = PhotonMap::build(stored, photons).map_err(|m| fail("photons_per_pass", m))?;
    let (volume, volume_caustic) = volume_pass(scene, settings, BeamRadii::Fixed(volume_radius), progress)
        .map_err(|m| fail("volume_photons_per_pass", m))?;
    Ok(PhotonMaps { global, volume, volume_caustic, seconds: start.elapsed().as_secs_f64(), ..PhotonMaps::default() })
}

/// The volume passes (none without media): `[photons] volume` photons
/// emitted for the volume map, and `volume_caustic` photons aimed at
/// specular objects (by the caustic pass's projection maps) for the
/// volume caustic map, each built for the gather's estimate with beam
/// radii as `radii` say.
///
/// When every medium fills a closed shape (no `render.medium`), most
/// photons of a light that floods the scene (the sun) would never reach
/// one. The volume map's paths are then split by whether they met a
/// surface before their first scattering in a medium: those that did come
/// from `volume` photons emitted everywhere, those that did not (light
/// straight into the medium, scattered there again and again) from
/// `volume` more photons aimed at the media's bounding spheres by
/// projection maps. The two classes are disjoint and each pass is
/// unbiased for its own, so one map holds both.
fn volume_pass(
    scene: &Scene,
    settings: &Settings,
    radii: BeamRadii,
    progress: &(dyn Fn(u64) + Sync),
) -> std::result::Result<(VolumeMap, VolumeMap), String> {
    if scene.media.is_empty() {
        return Ok((VolumeMap::default(), VolumeMap::default()));
    }
    let p = &settings.photons;
    let build = |photons, n| VolumeMap::build(photons, n, p.volume_estimate, radii);
    let targets = if scene.medium.is_none() { medium_targets(scene) } else { Vec::new() };
    let volume_passes = if targets.is_empty() {
        vec![(MapKind::Volume, Aim::everywhere(scene))]
    } else {
        vec![
            (MapKind::VolumeAfterSurface, Aim::everywhere(scene)),
            (MapKind::VolumeDirect, Aim::toward(scene, &targets)),
        ]
    };
    let mut volume = Vec::new();
    for (kind, aim) in &volume_passes {
        if p.volume > 0 {
            let traced = trace_chunks(scene, settings, p.volume, aim, *kind, progress);
            volume.extend(concat(traced.iter().map(|c| c.volume.as_slice()))?);
        }
    }
    let volume = if p.volume > 0 { build(volume, p.volume)? } else { VolumeMap::default() };
    let caustic = if p.volume_caustic > 0 {
        let traced =
            trace_chunks(scene, settings, p.volume_caustic, &Aim::at_specular(scene), MapKind::VolumeCaustic, progress);
        build(concat(traced.iter().map(|c| c.volume.as_slice()))?, p.volume_caustic)?
    } else {
        VolumeMap::default()
    };
    Ok((volume, caustic))
}

/// How photons leave the lights: each light's choice probability and, for
/// the caustic pass, its projection map.
struct Aim {
    lights: Discrete,
    maps: Vec<Option<ProjectionMap>>,
}

impl Aim {
    /// Lights by power, no projection.
    fn everywhere(scene: &Scene) -> Self {
        Aim { lights: scene.light_distribution.clone(), maps: vec![None; scene.lights.len()] }
    }

    /// Lights by power times the fraction of their emission aimed at
    /// specular shapes.
    fn at_specular(scene: &Scene) -> Self {
        // No specular shape: no photon can follow L S+ D.
        Self::toward(scene, &specular_targets(scene))
    }

    /// Lights by power times the fraction of their emission aimed at
    /// `targets` (none: no photon is emitted).
    fn toward(scene: &Scene, targets: &[Target]) -> Self {
        let ctx = scene.light_context();
        if targets.is_empty() {
            return Aim { lights: Discrete::default(), maps: vec![None; scene.lights.len()] };
        }
        let maps: Vec<Option<ProjectionMap>> =
            scene.lights.iter().map(|l| ProjectionMap::build(l, &ctx, targets)).collect();
        let weights = scene
            .lights
            .iter()
            .zip(&maps)
            .map(|(l, m)| f64::from(l.selection_weight(&ctx) * m.as_ref().map_or(1.0, |m| m.fraction)));
        Aim { lights: Discrete::new(weights), maps }
    }
}

/// Bounding spheres of the closed shapes that hold a medium.
fn medium_targets(scene: &Scene) -> Vec<Target> {
    scene
        .shapes
        .iter()
        .zip(&scene.geometry)
        .filter(|(s, _)| s.closed && s.inside.is_some())
        .map(|(_, g)| g.bounding_sphere())
        .collect()
}

/// Bounding spheres of every shape photons do not land on (delta, sharp
/// glossy).
fn specular_targets(scene: &Scene) -> Vec<Target> {
    scene
        .shapes
        .iter()
        .zip(&scene.geometry)
        .filter(|(s, _)| !surface_class(&scene.materials[s.material as usize]).stores_photons())
        .map(|(_, g)| g.bounding_sphere())
        .collect()
}

/// Trace `n` photons: the stored records and, for the global map, the
/// irradiance points picked among them.
///
/// # Errors
/// More photons stored than a map can index, or no memory to gather them.
fn trace_many(
    scene: &Scene,
    settings: &Settings,
    n: u64,
    aim: &Aim,
    kind: MapKind,
    progress: &(dyn Fn(u64) + Sync),
) -> std::result::Result<(Vec<Photon>, Vec<IrradiancePoint>), String> {
    let chunks = trace_chunks(scene, settings, n, aim, kind, progress);
    let photons = concat(chunks.iter().map(|c| c.photons.as_slice()))?;
    let points = concat(chunks.iter().map(|c| c.points.as_slice()))?;
    Ok((photons, points))
}

/// Trace `n` photons for `kind` in parallel chunks: what each chunk stored,
/// in order.
fn trace_chunks(
    scene: &Scene,
    settings: &Settings,
    n: u64,
    aim: &Aim,
    kind: MapKind,
    progress: &(dyn Fn(u64) + Sync),
) -> Vec<Stored> {
    let pass = match kind {
        MapKind::Global | MapKind::Indirect => Pass::GlobalPhotons,
        MapKind::Caustic => Pass::CausticPhotons,
        MapKind::Volume | MapKind::VolumeAfterSurface => Pass::VolumePhotons,
        MapKind::VolumeDirect => Pass::VolumeDirectPhotons,
        MapKind::VolumeCaustic => Pass::VolumeCausticPhotons,
    };
    let limits = WalkLimits { max_depth: settings.max_depth, max_survival: settings.max_survival() };
    (0..n.div_ceil(CHUNK))
        .into_par_iter()
        .map(|c| {
            let mut sink = MapSink { kind, stored: Stored::default() };
            let (lo, hi) = (c * CHUNK, ((c + 1) * CHUNK).min(n));
            for i in lo..hi {
                let mut rng = Rng::new(settings.sampling.seed, pass, i, 0);
                if let Some((light, e, power)) = emit(scene, aim, n, &mut rng) {
                    walk(scene, &e, power, scene.emission_medium(light), limits, &mut rng, &mut sink);
                }
            }
            progress(hi - lo);
            sink.stored
        })
        .collect()
}

/// The parts, one after the other, in a vector allocated fallibly and
/// holding at most [`MAX_STORED`] items.
fn concat<'a, T: Copy + 'a>(parts: impl Iterator<Item = &'a [T]> + Clone) -> std::result::Result<Vec<T>, String> {
    let n: usize = parts.clone().map(<[T]>::len).sum();
    if n > MAX_STORED {
        return Err(format!("{n} photons stored, more than the {MAX_STORED} a map can index"));
    }
    let mut out = Vec::new();
    out.try_reserve_exact(n).map_err(|_| format!("no memory for {n} stored photons"))?;
    for p in parts {
        out.extend_from_slice(p);
    }
    Ok(out)
}

/// What a chunk of photons left behind.
#[derive(Default)]
struct Stored {
    photons: Vec<Photon>,
    points: Vec<IrradiancePoint>,
    volume: Vec<Photon>,
}

/// Emit one of `n` photons: its light's index, the emission and the
/// photon's flux.
fn emit(scene: &Scene, aim: &Aim, n: u64, rng: &mut Rng) -> Option<(usize, Emission, Rgb)> {
    let (li, p) = aim.lights.sample(rng.f32())?;
    let light = &scene.lights[li];
    let ctx = scene.light_context();
    let (mut u_pos, mut u_dir) = (rng.vec2(), rng.vec2());
    let mut scale = 1.0;
    let mut restricted = None;
    if let Some(map) = &aim.maps[li] {
        let u = map.sample(rng)?;
        match map.restricts {
            Restricts::Direction => u_dir = u,
            Restricts::Position => u_pos = u,
        }
        scale = map.fraction;
        restricted = Some(map.restricts);
    }
    let mut e = light.sample_le(&ctx, u_pos, u_dir)?;
    // A projection map draws from its marked cells only: the density of
    // what it restricts rises by 1 / fraction.
    match restricted {
        Some(Restricts::Direction) => e.pdf_dir /= scale,
        Some(Restricts::Position) => e.pdf_pos /= scale,
        None => {}
    }
    let power = e.power * (scale / (n as f32 * p));
    Some((li, e, power))
}

/// The photon maps' sink: the global map keeps every photon landing on a
/// surface that stores photons (paths L (S|D)* D), the caustic map the
/// first such landing after one or more specular bounces (L S+ D), and a
/// caustic path ends at its first non-delta scattering (a translucent
/// surface's Fresnel reflection is a delta: it goes on).
struct MapSink {
    kind: MapKind,
    stored: Stored,
}

impl MapSink {
    /// Whether the sink fills a volume map.
    fn is_volume(&self) -> bool {
        matches!(
            self.kind,
            MapKind::Volume | MapKind::VolumeAfterSurface | MapKind::VolumeDirect | MapKind::VolumeCaustic
        )
    }

    /// Keep the photon of medium scattering `v` in the volume list.
    fn store_volume(&mut self, v: &MediumVertex, flags: u16, rng: &mut Rng) {
        let dither = [rng.f32(), rng.f32(), rng.f32()];
        let flags = (v.bounces.min(255) as u16) | flags;
        self.stored.volume.push(Photon::new(v.p, v.toward_light, v.power, dither, flags));
    }
}

impl LightSink for MapSink {
    fn vertex(&mut self, v: &LightVertex, rng: &mut Rng) {
        if self.is_volume() || !surface_class(v.material).stores_photons() {
            return;
        }
        let caustic = v.only_specular && v.bounces > 0;
        if (self.kind == MapKind::Caustic && !caustic) || (self.kind == MapKind::Indirect && v.bounces == 0) {
            return;
        }
        let mut flags = (v.bounces.min(255) as u16) | if caustic { CAUSTIC } else { 0 };
        let dither = [rng.f32(), rng.f32(), rng.f32()];
        if self.kind == MapKind::Global && rng.f32() < IRRADIANCE_EVERY {
            let ng = v.hit.shading.ng;
            self.stored.points.push(IrradiancePoint { p: v.hit.p, n: ng * ng.dot(v.toward_light).signum() });
            flags |= IRRADIANCE_POINT;
        }
        self.stored.photons.push(Photon::new(v.hit.p, v.toward_light, v.power, dither, flags));
    }

    fn scattered(&mut self, s: &Scattered) -> bool {
        match self.kind {
            MapKind::Caustic | MapKind::VolumeCaustic => s.lobe.is_specular(),
            MapKind::VolumeDirect => false,
            MapKind::Global | MapKind::Indirect | MapKind::Volume | MapKind::VolumeAfterSurface => true,
        }
    }

    fn medium_vertex(&mut self, v: &MediumVertex, rng: &mut Rng) -> bool {
        match self.kind {
            MapKind::Global | MapKind::Indirect => true,
            MapKind::Caustic => false,
            // Every scattering but a path's first straight from the light
            // and the L S+ V ones (the volume caustic pass's).
            MapKind::Volume | MapKind::VolumeAfterSurface | MapKind::VolumeDirect => {
                let class = match self.kind {
                    MapKind::VolumeAfterSurface => v.after_surface,
                    MapKind::VolumeDirect => !v.after_surface,
                    _ => true,
                };
                if v.bounces > 0 && !v.only_specular && class {
                    self.store_volume(v, 0, rng);
                }
                true
            }
            // The first scattering after specular bounces only, and no further.
            MapKind::VolumeCaustic => {
                if v.bounces > 0 && v.only_specular {
                    self.store_volume(v, CAUSTIC, rng);
                }
                false
            }
        }
    }
}

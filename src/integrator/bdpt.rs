//! Bidirectional path tracing (Veach 1997, chapter 10). Each camera sample
//! builds a camera subpath (from the lens, by the materials' and phase
//! functions' sampling, as the path tracer does) and a light subpath (by
//! the light-path walker, with its Russian roulette and shading-normal
//! correction), then joins every prefix of one to every prefix of the
//! other: the strategy (s, t) uses s light vertices and t camera vertices.
//!
//! - s = 0: the camera subpath found an emitter (or left the scene under a
//!   bright background) by itself.
//! - s = 1: a light point sampled toward the camera vertex, a shadow ray
//!   (next-event estimation).
//! - t = 1: a light vertex joined to a lens point through the camera's
//!   importance ([`crate::camera::Camera::connect`]), splatted onto the
//!   film where it lands; (1, 1) is an area light seen from the camera.
//! - otherwise a shadow ray between the two subpaths' last vertices.
//!
//! A path of s + t vertices has s + t - 2 scattering events; every
//! strategy for it at most `max_depth` contributes, weighted by the power
//! heuristic over all the strategies that could have made it. The weight
//! needs each vertex's density as either subpath would sample it (in area
//! measure): every vertex stores the density its own subpath gave it
//! (`pdf_fwd`) and the one the other direction would (`pdf_rev`), and a
//! strategy's weight is a product of their ratios along the path (Veach's
//! recursive form; no path is walked again), with the four densities next
//! to the connection worked out anew. Delta lobes and delta lights get
//! zero weight in the strategies that cannot sample them: a specular
//! vertex cannot be joined, a point light cannot be hit. Free-flight
//! densities in media and Russian roulette are left out of the weights
//! (as pbrt does): the weights still sum to one over the strategies of
//! each path, so the estimate stays unbiased.
//!
//! Each camera sample draws its light subpath and its connections from a
//! stream of its own sampler: the same bits at any thread count, splats
//! included (tiles add theirs to the film in order).

use super::{Flight, RayCount, fly, roulette};
use crate::color::Rgb;
use crate::error::Result;
use crate::film::{FilmTile, Splats};
use crate::lightpath::{LightSink, LightVertex, MediumVertex, Scattered, WalkLimits, adjoint_correction, walk};
use crate::material::Transport;
use crate::math::{Ray, Vec2, Vec3};
use crate::medium::SpectralMis;
use crate::sampler::Sampler;
use crate::sampling::Rng;
use crate::scene::{Hit, Scene, spawn};
use crate::settings::Settings;

/// The bidirectional path tracer and its settings.
#[derive(Debug)]
pub struct Bdpt {
    /// Its settings.
    pub settings: Settings,
}

/// What a subpath vertex is.
#[derive(Debug, Clone, Copy)]
enum Kind {
    /// The camera's lens point.
    Camera,
    /// A point on light `i` (for a light at infinity, its direction).
    Light(u32),
    /// A surface point.
    Surface(Hit),
    /// A scattering inside medium `m`.
    Medium(u32),
}

/// A vertex of a camera or light subpath.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Vertex {
    kind: Kind,
    /// Position; for a light at infinity, the unit direction toward it.
    p: Vec3,
    /// The normal that densities are converted with (surfaces and area
    /// lights); zero where there is none (media, points, the lens).
    n: Vec3,
    /// Camera subpaths: the radiance weight from the lens up to here.
    /// Light subpaths: the power arriving here (at the light's own point,
    /// its emitted radiance over the point's density, for the area light
    /// seen straight from the camera).
    beta: Rgb,
    /// Area density with which its own subpath sampled it.
    pdf_fwd: f32,
    /// Area density with which the other subpath's direction would.
    pdf_rev: f32,
    /// It scatters by delta lobes only (no connection can end on it).
    delta: bool,
    /// A light at infinity (`p` a direction).
    infinite: bool,
}

impl Vertex {
    fn new(kind: Kind, p: Vec3, n: Vec3, beta: Rgb) -> Self {
        Vertex { kind, p, n, beta, pdf_fwd: 0.0, pdf_rev: 0.0, delta: false, infinite: false }
    }

    /// The unit direction from this vertex toward `o`.
    fn toward(&self, o: &Vertex) -> Vec3 {
        if o.infinite {
            o.p
        } else if self.infinite {
            -self.p
        } else {
            (o.p - self.p).normalize_or_zero()
        }
    }

    /// A solid-angle density `pdf` of a direction leaving this vertex,
    /// as an area density at `to` (unchanged for a light at infinity).
    fn area_density(&self, pdf: f32, to: &Vertex) -> f32 {
        if to.infinite {
            return pdf;
        }
        let d = to.p - self.p;
        let d2 = d.length_squared();
        if d2 == 0.0 {
            return 0.0;
        }
        let cos = if to.n == Vec3::ZERO { 1.0 } else { to.n.dot(d).abs() / d2.sqrt() };
        pdf * cos / d2
    }

    /// The light it lies on, if any: a light's own vertex, or a surface
    /// that emits.
    fn emitter(&self, scene: &Scene) -> Option<u32> {
        match self.kind {
            Kind::Light(i) => Some(i),
            Kind::Surface(hit) => scene.shapes[hit.shape as usize].light,
            _ => None,
        }
    }

    /// Whether a connection can end on it: it scatters (or is a light's
    /// or the lens's point) and not only by deltas.
    fn connectible(&self) -> bool {
        !self.delta && !self.infinite
    }
}

/// Strategies (s, t) of path depths 0 to `depth`.
#[must_use]
pub fn strategy_count(depth: u32) -> usize {
    let d = depth as usize + 1;
    d * (d + 3) / 2
}

/// The index of strategy (s, t) among [`strategy_count`]'s: by depth
/// s + t - 2, then by s.
#[must_use]
pub fn strategy_index(s: usize, t: usize) -> usize {
    let d = s + t - 2;
    d * (d + 3) / 2 + s
}

/// The strategy (s, t) of index `i` (the inverse of [`strategy_index`]).
#[must_use]
pub fn strategy_of(i: usize) -> (usize, usize) {
    let mut d = 0;
    while strategy_index(0, d + 3) <= i {
        d += 1;
    }
    let s = i - strategy_index(0, d + 2);
    (s, d + 2 - s)
}

/// Each strategy's share of the samples of one tile, for the strategy
/// images: camera-side contributions in one film tile per strategy, light
/// tracing's (t = 1) in one list of splats per strategy.
#[derive(Debug)]
pub struct StrategyTiles {
    /// Deepest path recorded.
    pub depth: u32,
    /// Per strategy, its camera samples' contributions.
    pub tiles: Vec<FilmTile>,
    /// Per strategy, its splats.
    pub splats: Vec<Splats>,
    /// The current sample's camera-side contribution, by strategy.
    current: Vec<Rgb>,
}

impl StrategyTiles {
    /// Empty tiles over [x0, x1) x [y0, y1) for paths up to `depth`.
    #[must_use]
    pub fn new(depth: u32, (x0, y0, x1, y1): (u32, u32, u32, u32)) -> Self {
        let n = strategy_count(depth);
        StrategyTiles {
            depth,
            tiles: (0..n).map(|_| FilmTile::new(x0, y0, x1, y1)).collect(),
            splats: (0..n).map(|_| Splats::default()).collect(),
            current: vec![Rgb::ZERO; n],
        }
    }

    /// The sample of pixel (x, y) is done: every strategy's tile takes it,
    /// with weight 1 and its contribution (0 for most).
    pub fn finish_sample(&mut self, x: u32, y: u32) {
        for (tile, v) in self.tiles.iter_mut().zip(&mut self.current) {
            tile.add_sample(x, y, *v, 1.0);
            *v = Rgb::ZERO;
        }
    }
}

/// Per-tile buffers of the bidirectional path tracer.
#[derive(Debug, Default)]
pub struct Scratch {
    camera: Vec<Vertex>,
    light: Vec<Vertex>,
    /// The light-tracing strategies' splats (t = 1), for the film.
    pub splats: Splats,
    /// Each strategy's contributions, when strategy images are asked for.
    pub strategies: Option<StrategyTiles>,
}

/// A strategy's connection, before its weight.
pub(crate) struct Joined {
    /// Its contribution.
    pub(crate) value: Rgb,
    /// Where a t = 1 strategy lands on the film.
    pub(crate) film: Option<Vec2>,
    /// The endpoint sampled for it (s = 1: the light point; t = 1: the
    /// lens point), standing in for the subpath's own.
    sampled: Option<Vertex>,
}

impl Bdpt {
    /// The bidirectional path tracer for `scene`.
    ///
    /// # Errors
    /// The scene has a subsurface material.
    pub fn new(scene: &Scene, settings: Settings) -> Result<Self> {
        super::refuse_subsurface(scene, "bdpt")?;
        Ok(Bdpt { settings })
    }

    /// The camera sample along `ray`: what the strategies with t >= 2 give
    /// its pixel is returned; the t = 1 strategies' light is splatted into
    /// `scratch.splats` (and, with strategy images, each strategy's share
    /// recorded in `scratch.strategies`).
    pub fn radiance(
        &self,
        scene: &Scene,
        ray: Ray,
        sampler: &mut Sampler,
        rays: &mut RayCount,
        scratch: &mut Scratch,
    ) -> Rgb {
        let mut camera = std::mem::take(&mut scratch.camera);
        let mut light = std::mem::take(&mut scratch.light);
        // The light subpath's emission and the first vertex's light sample
        // come from the sampler's first dimensions after the camera ray's,
        // so a pixel's passes stratify them as they do their camera rays.
        let emission = Emitted { pick: sampler.get_1d(), pos: sampler.get_2d(), dir: sampler.get_2d() };
        let first_light = (sampler.get_1d(), sampler.get_2d());
        self.camera_subpath(scene, ray, sampler, rays, &mut camera);
        let mut rng = sampler.stream();
        light_subpath::<true>(scene, &self.settings, emission, &mut rng, &mut light);
        let max_depth = self.settings.max_depth as usize;
        let mut l = Rgb::ZERO;
        for t in 1..=camera.len() {
            for s in 0..=light.len() {
                if s + t < 2 || s + t - 2 > max_depth {
                    continue;
                }
                let Some(j) = join(scene, &light[..s], &camera[..t], first_light, &mut rng, rays) else { continue };
                if j.value == Rgb::ZERO || !j.value.is_finite() {
                    continue;
                }
                // Nearly coincident vertices can overflow a density ratio.
                let weight = mis_weight(scene, &light[..s], &camera[..t], j.sampled.as_ref());
                let value = j.value * weight;
                if !(weight > 0.0 && value.is_finite()) {
                    continue;
                }
                let record = scratch.strategies.as_mut().filter(|r| s + t - 2 <= r.depth as usize);
                match j.film {
                    Some(film) => {
                        let image = &scene.image;
                        let size = (image.width, image.height);
                        scratch.splats.spread(image.pixel_filter, size, film, value);
                        if let Some(r) = record {
                            r.splats[strategy_index(s, t)].spread(image.pixel_filter, size, film, value);
                        }
                    }
                    None => {
                        l += value;
                        if let Some(r) = record {
                            r.current[strategy_index(s, t)] += value;
                        }
                    }
                }
            }
        }
        scratch.camera = camera;
        scratch.light = light;
        l
    }

    /// The camera subpath of the camera ray `ray`: the lens point, then
    /// the vertices its sampling finds, at most `max_depth` + 1 of them
    /// (one more than the scatterings a path may make: the last is only
    /// looked at), ending at a light at infinity if it escapes under a
    /// bright background.
    fn camera_subpath(
        &self,
        scene: &Scene,
        mut ray: Ray,
        sampler: &mut Sampler,
        rays: &mut RayCount,
        path: &mut Vec<Vertex>,
    ) {
        path.clear();
        let max = (self.settings.max_depth as usize).saturating_add(2);
        let camera = &scene.camera;
        let lens = ray.origin - ray.dir * camera.near();
        let mut start = Vertex::new(Kind::Camera, lens, Vec3::ZERO, Rgb::ONE);
        start.delta = camera.is_orthographic();
        path.push(start);
        let mut pdf_dir = camera.pdf_dir(lens, ray.dir, scene.image.pixel_filter.reach());
        let mut beta = Rgb::ONE;
        let mut eta_scale = 1.0f32;
        let mut medium = scene.camera_medium;
        let mut spectral = SpectralMis::new(if scene.media.is_empty() { 0.0 } else { sampler.get_1d() });
        while path.len() < max {
            rays.total += 1;
            let flight = fly(scene, ray, medium, &mut spectral, &mut beta, sampler);
            let prev = path[path.len() - 1];
            // The sampled direction's density, and the density of the
            // reverse direction (toward `prev`).
            let (pdf, pdf_back) = match flight {
                Flight::Absorbed => break,
                Flight::Escaped => {
                    if let Some(i) = scene.background_light {
                        let mut v = Vertex::new(Kind::Light(i), ray.dir, Vec3::ZERO, beta);
                        v.infinite = true;
                        v.pdf_fwd = pdf_dir;
                        path.push(v);
                    }
                    break;
                }
                Flight::Scattered(p, m) => {
                    let mut v = Vertex::new(Kind::Medium(m), p, Vec3::ZERO, beta);
                    v.pdf_fwd = prev.area_density(pdf_dir, &v);
                    path.push(v);
                    if path.len() == max {
                        break;
                    }
                    let (wi, pdf) = scene.media[m as usize].phase().sample(ray.dir, sampler.get_2d());
                    medium = Some(m);
                    ray = Ray::new(p, wi);
                    // A phase function is symmetric: the reverse direction has the same density.
                    (pdf, pdf)
                }
                Flight::Surface(hit) => {
                    let material = scene.material(&hit);
                    let material = &*material;
                    let mut v = Vertex::new(Kind::Surface(hit), hit.p, hit.shading.ng, beta);
                    v.delta = material.is_delta();
                    v.pdf_fwd = prev.area_density(pdf_dir, &v);
                    path.push(v);
                    if path.len() == max {
                        break;
                    }
                    let wo = -ray.dir;
                    let (u, u_lobe) = (sampler.get_2d(), sampler.get_1d());
                    let Some(s) = material.sample(&hit.shading, wo, u, u_lobe, Transport::Radiance) else { break };
                    beta *= s.weight;
                    eta_scale *= s.radiance_scale;
                    medium = scene.medium_after(&hit, s.wi);
                    ray = spawn(&hit, s.wi);
                    if s.lobe.is_specular() { (0.0, 0.0) } else { (s.pdf, material.pdf(&hit.shading, s.wi, wo)) }
                }
            };
            let n = path.len();
            path[n - 2].pdf_rev = path[n - 1].area_density(pdf_back, &path[n - 2]);
            pdf_dir = pdf;
            if !roulette(&mut beta, eta_scale, (n - 1) as u32, self.settings.max_survival(), sampler)
                || beta == Rgb::ZERO
            {
                break;
            }
        }
    }
}

/// The uniforms that choose a light subpath's emission.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Emitted {
    /// Picks the light.
    pub(crate) pick: f32,
    /// Picks the point on it.
    pub(crate) pos: Vec2,
    /// Picks the direction.
    pub(crate) dir: Vec2,
}

/// The light subpath of one light path: a light chosen by power (by
/// `u.pick`), its point (by `u.pos`) and direction (`u.dir`), then the walker's vertices, at most `max_depth` of them (with
/// the light's point, one more than a path may scatter at: the last is
/// joined to the lens). Every other random number comes from `rng`. With
/// `DENSITIES` false the vertices' densities are left out (0): the light
/// tracer weighs nothing.
pub(crate) fn light_subpath<const DENSITIES: bool>(
    scene: &Scene,
    settings: &Settings,
    u: Emitted,
    rng: &mut Rng,
    path: &mut Vec<Vertex>,
) {
    path.clear();
    let Some((i, pick)) = scene.pick_light(u.pick) else { return };
    let light = &scene.lights[i];
    let Some(e) = light.sample_le(&scene.light_context(), u.pos, u.dir) else { return };
    let infinite = light.is_infinite();
    let (p, n) = if infinite { (-e.dir, Vec3::ZERO) } else { (e.origin, e.seen.map_or(Vec3::ZERO, |(n, _)| n)) };
    // Only an area light's point is seen by the camera (strategy (1, 1)).
    let beta = e.seen.map_or(Rgb::ZERO, |(_, le)| le / (e.pdf_pos * pick));
    let mut v = Vertex::new(Kind::Light(i as u32), p, n, beta);
    v.infinite = infinite;
    v.pdf_fwd = pick * if infinite { e.pdf_dir } else { e.pdf_pos };
    path.push(v);
    let max = (settings.max_depth as usize).saturating_add(1);
    let limits = WalkLimits { max_depth: settings.max_depth, max_survival: settings.max_survival() };
    // From a light at infinity the first point is chosen on the emission
    // disc: its area density is the disc's, projected.
    let first_pdf = infinite.then_some(e.pdf_pos);
    let mut sink = LightSubpath::<DENSITIES> { scene, path, max, first_pdf };
    walk(scene, &e, e.power / pick, scene.emission_medium(i), limits, rng, &mut sink);
}

/// The walker's sink that records the light subpath (with its vertices'
/// densities when `DENSITIES`).
struct LightSubpath<'a, const DENSITIES: bool> {
    scene: &'a Scene,
    path: &'a mut Vec<Vertex>,
    /// Most vertices, the light's included.
    max: usize,
    /// For a light at infinity, the emission disc's area density.
    first_pdf: Option<f32>,
}

impl<const DENSITIES: bool> LightSubpath<'_, DENSITIES> {
    /// Record `v`, whose own density the walker gave as `pdf_fwd`, and the
    /// reverse density of the vertex two back, now that the direction out
    /// of the one between is known.
    fn push(&mut self, mut v: Vertex, pdf_fwd: f32) {
        v.pdf_fwd = match self.first_pdf {
            Some(pdf) if self.path.len() == 1 => {
                let light = &self.path[0];
                pdf * if v.n == Vec3::ZERO { 1.0 } else { v.n.dot(light.p).abs() }
            }
            _ => pdf_fwd,
        };
        self.path.push(v);
        let k = self.path.len() - 1;
        if DENSITIES && k >= 2 {
            let rev = pdf(self.scene, &self.path[k - 1], Some(&self.path[k]), &self.path[k - 2]);
            self.path[k - 2].pdf_rev = rev;
        }
    }
}

impl<const DENSITIES: bool> LightSink for LightSubpath<'_, DENSITIES> {
    const NEEDS_DENSITIES: bool = DENSITIES;

    fn vertex(&mut self, v: &LightVertex, _rng: &mut Rng) {
        if self.path.len() >= self.max {
            return;
        }
        let mut vertex = Vertex::new(Kind::Surface(*v.hit), v.hit.p, v.hit.shading.ng, v.power);
        vertex.delta = v.material.is_delta();
        self.push(vertex, v.pdf_fwd);
    }

    fn scattered(&mut self, _s: &Scattered) -> bool {
        self.path.len() < self.max
    }

    fn medium_vertex(&mut self, v: &MediumVertex, _rng: &mut Rng) -> bool {
        if self.path.len() >= self.max {
            return false;
        }
        self.push(Vertex::new(Kind::Medium(v.medium), v.p, Vec3::ZERO, v.power), v.pdf_fwd);
        self.path.len() < self.max
    }
}

/// The area density with which vertex `v`, reached from `prev`, samples
/// `next` (camera: its ray directions; a light's point: its emission;
/// surfaces: the BSDF; media: the phase function).
fn pdf(scene: &Scene, v: &Vertex, prev: Option<&Vertex>, next: &Vertex) -> f32 {
    let dir = v.toward(next);
    let solid_angle = match v.kind {
        Kind::Camera => scene.camera.pdf_dir(v.p, dir, scene.image.pixel_filter.reach()),
        Kind::Light(i) => return pdf_light(scene, v, i, next),
        Kind::Surface(hit) => match prev {
            Some(prev) => scene.material(&hit).pdf(&hit.shading, v.toward(prev), dir),
            None => 0.0,
        },
        Kind::Medium(m) => match prev {
            Some(prev) => scene.media[m as usize].phase().p(-dir.dot(v.toward(prev))),
            None => 0.0,
        },
    };
    v.area_density(solid_angle, next)
}

/// The area density with which light `i`'s emission from `v` (a point on
/// it, or its direction at infinity) reaches `next`.
fn pdf_light(scene: &Scene, v: &Vertex, i: u32, next: &Vertex) -> f32 {
    let light = &scene.lights[i as usize];
    let ctx = scene.light_context();
    if v.infinite {
        // Parallel rays from the emission disc: its density, projected.
        let (pos, _) = light.emission_pdf(&ctx, Vec3::ZERO, -v.p);
        let cos = if next.n == Vec3::ZERO { 1.0 } else { next.n.dot(v.p).abs() };
        return pos * cos;
    }
    let (_, dir) = light.emission_pdf(&ctx, v.n, v.toward(next));
    v.area_density(dir, next)
}

/// The density with which the light subpath starts at `v` on light `i`:
/// the light's choice times its point's area density (for a light at
/// infinity, its direction's solid-angle density).
fn pdf_light_origin(scene: &Scene, v: &Vertex, i: u32) -> f32 {
    let light = &scene.lights[i as usize];
    let (pos, dir) = light.emission_pdf(&scene.light_context(), v.n, -v.p);
    scene.light_pick_prob(i as usize) * if v.infinite { dir } else { pos }
}

/// What `v`, reached along its subpath from `prev`, sends toward `dir`:
/// the BSDF times the cosine at the shading normal (on light subpaths,
/// with the adjoint correction the walker applies to its own scatterings),
/// or the phase function in a medium.
fn scatter(scene: &Scene, v: &Vertex, prev: &Vertex, dir: Vec3, transport: Transport) -> Rgb {
    let back = v.toward(prev);
    match v.kind {
        Kind::Surface(hit) => {
            let (m, sh) = (scene.material(&hit), &hit.shading);
            match transport {
                Transport::Radiance => m.eval(sh, back, dir) * dir.dot(sh.n).abs(),
                Transport::Importance => {
                    m.eval(sh, dir, back) * (dir.dot(sh.n).abs() * adjoint_correction(sh, back, dir))
                }
            }
        }
        Kind::Medium(m) => Rgb::splat(scene.media[m as usize].phase().p(-dir.dot(back))),
        Kind::Camera | Kind::Light(_) => Rgb::ZERO,
    }
}

/// The fraction of light that travels from vertex `v` along unit `dir`
/// over `dist` (a shadow ray, through media and null boundaries).
fn transmittance(scene: &Scene, v: &Vertex, dir: Vec3, dist: f32, rng: &mut Rng, rays: &mut RayCount) -> Rgb {
    rays.total += 1;
    let (ray, medium) = match v.kind {
        Kind::Surface(hit) => (spawn(&hit, dir), scene.medium_after(&hit, dir)),
        Kind::Medium(m) => (Ray::new(v.p, dir), Some(m)),
        Kind::Camera => (Ray::new(v.p, dir), scene.camera_medium),
        Kind::Light(i) => (Ray::new(v.p, dir), scene.emission_medium(i as usize)),
    };
    scene.transmittance(ray, dist, medium, rng)
}

/// Strategy (s, t): the last of the `light` vertices joined to the last
/// of the `camera` ones (or the endpoint one side samples anew), before
/// its MIS weight; `None` where it cannot make a path.
///
/// `first_light` chooses the light and its point for s = 1 at the first
/// camera vertex (t = 2) from the sampler's stratified dimensions; every
/// other draw comes from `rng`.
fn join(
    scene: &Scene,
    light: &[Vertex],
    camera: &[Vertex],
    first_light: (f32, Vec2),
    rng: &mut Rng,
    rays: &mut RayCount,
) -> Option<Joined> {
    let (s, t) = (light.len(), camera.len());
    let joined = |value, film, sampled| Some(Joined { value, film, sampled });
    if s == 0 {
        // The camera subpath found an emitter itself.
        let pt = &camera[t - 1];
        pt.emitter(scene)?;
        let le = match pt.kind {
            Kind::Surface(hit) => scene.emitted(&hit),
            // A light at infinity: its vertex holds the direction toward it.
            Kind::Light(_) => scene.background_radiance(pt.p),
            _ => Rgb::ZERO,
        };
        return joined(pt.beta * le, None, None);
    }
    if t == 1 {
        return join_lens(scene, light, rng, rays);
    }
    let pt = &camera[t - 1];
    if !pt.connectible() || matches!(pt.kind, Kind::Light(_)) {
        return None;
    }
    if s == 1 {
        // A light point sampled toward the camera vertex.
        let (u_pick, u) = if t == 2 { first_light } else { (rng.f32(), rng.vec2()) };
        let (i, pick) = scene.pick_light(u_pick)?;
        let light_i = &scene.lights[i];
        let ls = light_i.sample_li(&scene.light_context(), pt.p, u)?;
        let f = scatter(scene, pt, &camera[t - 2], ls.wi, Transport::Radiance);
        if f == Rgb::ZERO {
            return None;
        }
        let mut sampled = if light_i.is_infinite() {
            let mut v = Vertex::new(Kind::Light(i as u32), ls.wi, Vec3::ZERO, Rgb::ZERO);
            v.infinite = true;
            v
        } else {
            Vertex::new(Kind::Light(i as u32), pt.p + ls.wi * ls.dist, ls.n, Rgb::ZERO)
        };
        sampled.pdf_fwd = pdf_light_origin(scene, &sampled, i as u32);
        let tr = transmittance(scene, pt, ls.wi, ls.dist, rng, rays);
        return joined(pt.beta * f * ls.li * tr / (ls.pdf * pick), None, Some(sampled));
    }
    // A shadow ray between the subpaths' last vertices.
    let qs = &light[s - 1];
    if !qs.connectible() {
        return None;
    }
    let d = qs.p - pt.p;
    let dist2 = d.length_squared();
    if dist2 == 0.0 {
        return None;
    }
    let dist = dist2.sqrt();
    let dir = d / dist;
    let f = scatter(scene, pt, &camera[t - 2], dir, Transport::Radiance)
        * scatter(scene, qs, &light[s - 2], -dir, Transport::Importance);
    if f == Rgb::ZERO {
        return None;
    }
    let tr = transmittance(scene, pt, dir, dist, rng, rays);
    joined(pt.beta * qs.beta * f * tr / dist2, None, None)
}

/// Strategy (s, 1): the last of the `light` vertices joined to a lens
/// point drawn from `rng`, through the camera's importance, before its
/// MIS weight: its contribution to the pixel measurement where it lands
/// on the film (one light path's, for the film's average over them).
/// `None` where the vertex cannot be joined or is not seen.
pub(crate) fn join_lens(scene: &Scene, light: &[Vertex], rng: &mut Rng, rays: &mut RayCount) -> Option<Joined> {
    let s = light.len();
    let qs = &light[s - 1];
    if !qs.connectible() {
        return None;
    }
    let c = scene.camera.connect(qs.p, rng.vec2(), scene.image.pixel_filter.reach())?;
    let lens = Vertex::new(Kind::Camera, c.lens, Vec3::ZERO, Rgb::ONE);
    let dir = qs.toward(&lens);
    let f = match qs.kind {
        // The light's own point: its radiance leaves by the front side,
        // or by either side of a two-sided emitter (whose vertex weight
        // does not carry the choice of the side its photon left by).
        Kind::Light(i) => {
            let cos = qs.n.dot(dir);
            let two_sided = matches!(scene.lights[i as usize], crate::light::Light::Area { two_sided: true, .. });
            Rgb::splat(if two_sided { cos.abs() } else { cos.max(0.0) })
        }
        _ => scatter(scene, qs, &light[s - 2], dir, Transport::Importance),
    };
    if f == Rgb::ZERO {
        return None;
    }
    // From where camera rays start, `near` out from the lens, to the
    // vertex (the far end of a shadow ray is spared its own surface).
    let near = scene.camera.near();
    let start = Vertex::new(Kind::Camera, c.lens - dir * near, Vec3::ZERO, Rgb::ONE);
    let tr = transmittance(scene, &start, -dir, (qs.p - c.lens).length() - near, rng, rays);
    Some(Joined { value: qs.beta * f * tr * c.factor, film: Some(c.film), sampled: Some(lens) })
}

/// The power-heuristic weight of strategy (s, t) = (`light.len()`,
/// `camera.len()`) for the path it made, `sampled` standing in for the
/// light's point (s = 1) or the lens point (t = 1): one over one plus the
/// squared ratios of every other strategy's density to this one's, each
/// ratio a product of reverse over forward densities stepping away from
/// the connection.
fn mis_weight(scene: &Scene, light: &[Vertex], camera: &[Vertex], sampled: Option<&Vertex>) -> f32 {
    let (s, t) = (light.len(), camera.len());
    let lv = |i: usize| -> &Vertex { if s == 1 && t > 1 && i == 0 { sampled.unwrap_or(&light[0]) } else { &light[i] } };
    let cv = |i: usize| -> &Vertex { if t == 1 && i == 0 { sampled.unwrap_or(&camera[0]) } else { &camera[i] } };
    // A zero density after a delta stands for the delta's own (one
    // direction, probability 1 on both sides of the ratio); a zero that
    // is not a delta's (a spot's cone, a light's back, a lobe that cannot
    // reach) means the other strategy cannot make the path at all.
    let remap = |x: f32| if x == 0.0 { 1.0 } else { x };
    // The densities next to the connection, as the other side samples them.
    let (qs, pt) = (s.checked_sub(1).map(lv), cv(t - 1));
    let pt_rev = match (qs, t) {
        (_, 1) => 0.0,
        (Some(qs), _) => pdf(scene, qs, s.checked_sub(2).map(lv), pt),
        (None, _) => pt.emitter(scene).map_or(0.0, |i| pdf_light_origin(scene, pt, i)),
    };
    let pt_prev_rev = if t >= 3 {
        match qs {
            Some(qs) => pdf(scene, pt, Some(qs), cv(t - 2)),
            None => pt.emitter(scene).map_or(0.0, |i| pdf_light(scene, pt, i, cv(t - 2))),
        }
    } else {
        0.0
    };
    let qs_rev = qs.map_or(0.0, |qs| pdf(scene, pt, t.checked_sub(2).map(cv), qs));
    let qs_prev_rev = if s >= 2 { qs.map_or(0.0, |qs| pdf(scene, qs, Some(pt), lv(s - 2))) } else { 0.0 };

    let mut sum = 0.0f32;
    let mut ri = 1.0f32;
    for i in (1..t).rev() {
        let rev = if i == t - 1 {
            pt_rev
        } else if i == t - 2 {
            pt_prev_rev
        } else {
            cv(i).pdf_rev
        };
        // Vertex i is sampled from i + 1 by the other side (from the
        // connection's endpoints, which are never deltas, for i >= t - 2).
        let rev = if rev == 0.0 && i + 2 < t && cv(i + 1).delta { 1.0 } else { rev };
        ri *= rev / remap(cv(i).pdf_fwd);
        let delta = i != t - 1 && cv(i).delta;
        // A light at infinity cannot be joined to the lens (t = 1).
        let unseen = i == 1 && cv(1).infinite;
        if !delta && !cv(i - 1).delta && !unseen {
            sum += ri * ri;
        }
    }
    let delta_light = s > 0 && lv(0).emitter(scene).is_some_and(|i| scene.lights[i as usize].is_delta());
    let mut ri = 1.0f32;
    for i in (0..s).rev() {
        let rev = if i == s - 1 {
            qs_rev
        } else if i + 2 == s {
            qs_prev_rev
        } else {
            lv(i).pdf_rev
        };
        let rev = if rev == 0.0 && i + 2 < s && lv(i + 1).delta { 1.0 } else { rev };
        ri *= rev / remap(lv(i).pdf_fwd);
        let delta = i != s - 1 && lv(i).delta;
        let delta_before = if i > 0 { lv(i - 1).delta } else { delta_light };
        if !delta && !delta_before {
            sum += ri * ri;
        }
    }
    1.0 / (1.0 + sum)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::Pass;

    #[test]
    fn strategies_are_numbered_by_depth_then_s() {
        assert_eq!(strategy_count(0), 2);
        assert_eq!(strategy_count(5), 27);
        let mut k = 0;
        for d in 0..8usize {
            for s in 0..=d + 1 {
                let t = d + 2 - s;
                assert_eq!(strategy_index(s, t), k);
                assert_eq!(strategy_of(k), (s, t));
                k += 1;
            }
        }
    }

    /// The densities the weights use for a light's emission are those its
    /// sampling reports, for every kind of light (an area quad and sphere,
    /// a two-sided quad, a point, a spot, a sun and the background).
    #[test]
    fn emission_densities_match_the_lights_sampling() {
        let text = r#"
[camera]
position = [0, 0, 5]
look_at = [0, 0, 0]
[render]
background = [0.2, 0.2, 0.2]
[materials.m]
type = "diffuse"
albedo = [0.5, 0.5, 0.5]
[[shapes]]
type = "quad"
origin = [-1, -1, 2]
edge_u = [2, 0, 0]
edge_v = [0, 2, 0]
material = "m"
emission = [1, 1, 1]
[[shapes]]
type = "sphere"
center = [0, 3, 0]
radius = 0.5
material = "m"
emission = [2, 2, 2]
[[shapes]]
type = "quad"
origin = [2, -1, 2]
edge_u = [1, 0, 0]
edge_v = [0, 1, 0]
material = "m"
emission = [1, 1, 1]
two_sided = true
[[lights]]
type = "point"
position = [0, 0, 2]
intensity = [1, 1, 1]
[[lights]]
type = "spot"
position = [0, 1, 2]
look_at = [0, 1, 0]
intensity = [1, 1, 1]
[[lights]]
type = "directional"
direction = [0, -1, -1]
irradiance = [1, 1, 1]
"#;
        let loaded = crate::scene::parse(std::path::Path::new("inline.toml"), text, &Default::default()).unwrap();
        let scene = &loaded.scene;
        let ctx = scene.light_context();
        assert_eq!(scene.lights.len(), 7, "{:?}", scene.lights);
        let mut rng = Rng::new(1, Pass::Test, 0, 0);
        for light in &scene.lights {
            for _ in 0..100 {
                let Some(e) = light.sample_le(&ctx, rng.vec2(), rng.vec2()) else { continue };
                let n = e.seen.map_or(Vec3::ZERO, |(n, _)| n);
                let (pos, dir) = light.emission_pdf(&ctx, n, e.dir);
                assert!((pos - e.pdf_pos).abs() <= 1e-5 * e.pdf_pos, "{light:?}: {pos} vs {}", e.pdf_pos);
                assert!((dir - e.pdf_dir).abs() <= 1e-5 * e.pdf_dir.max(1e-6), "{light:?}: {dir} vs {}", e.pdf_dir);
            }
        }
    }
}

//! The light-path walker: one light path from an emission through the
//! scene, scattered by the materials' sampling, each vertex reported to a
//! [`LightSink`] that decides what to keep (the photon maps are one sink,
//! progressive photon mapping's another, bidirectional path tracing's
//! light subpaths, which the light tracer shares, a third). The walker owns what every light path shares: Russian
//! roulette, the depth limit, the vertices' densities, and the one
//! correction light-carried quantities need at shading normals.
//!
//! In participating media the walker samples each segment's free flight
//! (delta tracking in grids; one channel per path draws the distances in
//! chromatic media, with the spectral MIS of [`SpectralMis`]) and reports
//! a scattering there to the sink as a [`MediumVertex`], then continues by
//! the phase function. A scattering is an event like a bounce: the walk
//! makes at most `max_depth` of them. A photon that scatters goes on with
//! the probability that keeps its mean power (the albedo in a grey medium,
//! where its power then stays unchanged; in a chromatic one the mean of
//! its channels weighted by the free flight over their plain mean), and
//! each channel is scaled by its weight over that probability. Null
//! boundaries are passed without counting.
//!
//! Shading normals make a BSDF non-symmetric for light paths (Veach 1997,
//! section 5.3). With this project's weight convention, f |wi . Ns| / pdf,
//! a light path scattered at a vertex from `toward_light` (the direction
//! back along the path, toward where the light came from) into `onward`
//! (the sampled direction it goes on in) carries the weight times
//! |toward_light . Ns| |onward . Ng| / (|toward_light . Ng| |onward . Ns|);
//! see [`adjoint_correction`]. Where shading and geometric normals agree
//! (spheres, quads, flat meshes) the factor is 1 and is skipped.

use crate::color::{Rgb, luminance};
use crate::light::Emission;
use crate::material::{Lobe, Material, Shading, Transport};
use crate::math::{NO_PRIM, Ray, Vec3};
use crate::medium::SpectralMis;
use crate::sampling::Rng;
use crate::scene::{Hit, Passed, Scene, spawn};

/// A light path meeting a surface.
#[derive(Debug, Clone, Copy)]
pub struct LightVertex<'a> {
    /// The hit.
    pub hit: &'a Hit,
    /// Its material.
    pub material: &'a Material,
    /// Unit direction back along the path (toward the light).
    pub toward_light: Vec3,
    /// The power (flux) arriving, for the photon the path stands for.
    pub power: Rgb,
    /// Scattering events before this vertex (0: straight from the light).
    pub bounces: u32,
    /// Every lobe the path scattered by before this vertex.
    pub history: Lobe,
    /// Whether every scattering before this vertex was specular (a delta).
    pub only_specular: bool,
    /// Area density with which the previous vertex's sampling chose this
    /// point: by the light's emission direction for the first vertex, by
    /// the BSDF for the rest; 0 after a delta (a specular lobe, a distant
    /// light's one direction), which no other strategy can sample. From a
    /// light at infinity the first vertex's is the direction's density
    /// over the squared distance from the emission disc, which means
    /// nothing: such a sink works it out from the disc's density.
    pub pdf_fwd: f32,
}

/// A light path scattering inside a medium.
#[derive(Debug, Clone, Copy)]
pub struct MediumVertex {
    /// Where.
    pub p: Vec3,
    /// Unit direction back along the path (toward the light).
    pub toward_light: Vec3,
    /// The power (flux) the path carries on from here: after the
    /// scattering's survival test (so the stored photons' density is that
    /// of scattering events, sigma_s times the fluence).
    pub power: Rgb,
    /// Scattering events before this one (0: straight from the light).
    pub bounces: u32,
    /// Whether every scattering before this one was specular.
    pub only_specular: bool,
    /// Whether any scattering before this one was at a surface.
    pub after_surface: bool,
    /// The medium's index in the scene.
    pub medium: u32,
    /// Volume density (per unit solid angle over distance squared, no
    /// cosine) with which the previous vertex's direction chose this
    /// point, leaving out the free flight's density along the ray; 0
    /// after a delta, and when the sink reads no densities.
    pub pdf_fwd: f32,
}

/// A light path's scattering at a vertex, after the BSDF was sampled.
#[derive(Debug, Clone, Copy)]
pub struct Scattered {
    /// The sampled lobe.
    pub lobe: Lobe,
    /// Solid-angle density of the sampled direction (the lobe probability
    /// for a delta).
    pub pdf_fwd: f32,
}

/// What a light path's vertices are reported to.
pub trait LightSink {
    /// Whether the sink reads the vertices' densities (`pdf_fwd`); a sink
    /// that does not (the photon maps) is reported 0 for them.
    const NEEDS_DENSITIES: bool = false;

    /// The path meets a surface. `rng` is the path's stream: what the sink
    /// draws from it comes between the walker's draws, in a fixed order.
    fn vertex(&mut self, v: &LightVertex, rng: &mut Rng);

    /// The path scattered at the vertex last reported; return false to end
    /// it there.
    fn scattered(&mut self, _s: &Scattered) -> bool {
        true
    }

    /// The path scattered in a medium; return false to end it there.
    fn medium_vertex(&mut self, _v: &MediumVertex, _rng: &mut Rng) -> bool {
        true
    }
}

/// Limits of a walk.
#[derive(Debug, Clone, Copy)]
pub struct WalkLimits {
    /// Most scattering events (`max_depth`).
    pub max_depth: u32,
    /// Highest survival probability of Russian roulette.
    pub max_survival: f32,
}

/// Walk the light path that leaves a light as `e` carrying `power`, in
/// `medium` where it starts, reporting each surface vertex and each
/// medium scattering to `sink`. Every random number comes from `rng`.
/// Russian roulette keeps the path with probability P = the max channel
/// of the sampled weight (capped by `max_survival`) and scales its power
/// by weight / P, so a surviving path's power stays comparable.
pub fn walk<S: LightSink>(
    scene: &Scene,
    e: &Emission,
    mut power: Rgb,
    medium: Option<u32>,
    limits: WalkLimits,
    rng: &mut Rng,
    sink: &mut S,
) {
    let from_prim = e.surface.map_or(NO_PRIM, |(shape, index)| scene.accel().slot_of(shape, index));
    let mut ray = Ray { origin: e.origin, dir: e.dir, t_max: f32::INFINITY, from_prim };
    let mut medium = medium;
    let mut bounces = 0u32;
    let mut history = Lobe::default();
    let mut only_specular = true;
    let mut pdf_dir = e.pdf_dir;
    // Drawn only where media exist (a vacuum scene keeps its streams).
    let mut spectral = SpectralMis::new(if scene.media.is_empty() { 0.0 } else { rng.f32() });
    loop {
        let mut scattered_at = None;
        let passed = scene.pass(ray, medium, |r, end, m| {
            let f = scene.media[m as usize].sample_distance(r, end, spectral.channel, rng);
            let weight = spectral.weigh(&f);
            if f.scattered {
                scattered_at = Some((r.at(f.t), m, weight));
                return false;
            }
            power *= weight;
            power != Rgb::ZERO
        });
        let hit = match passed {
            Passed::Surface(hit) => hit,
            Passed::Escaped => return,
            Passed::Stopped => {
                let Some((p, m, weight)) = scattered_at else { return };
                // The event would be one more than max_depth allows.
                if bounces >= limits.max_depth {
                    return;
                }
                // Scatter with the probability that keeps the photon's mean
                // power: the albedo in a grey medium (its power unchanged),
                // the mean of the weighted channels over the mean of the
                // channels in a chromatic one (so no channel's power can
                // run away). Capped like surface roulette: with "unlimited"
                // depth a photon lost in endless non-absorbing fog still ends.
                let before = power.element_sum();
                let survive = if before > 0.0 { (power * weight).element_sum() / before } else { 0.0 };
                let survive = survive.min(limits.max_survival);
                if survive <= 0.0 || rng.f32() >= survive {
                    return;
                }
                power *= weight / survive;
                let after_surface = !history.is_empty();
                let pdf_fwd = if S::NEEDS_DENSITIES { pdf_dir / (p - ray.origin).length_squared() } else { 0.0 };
                let v = MediumVertex {
                    p,
                    toward_light: -ray.dir,
                    power,
                    bounces,
                    only_specular,
                    after_surface,
                    medium: m,
                    pdf_fwd,
                };
                if !sink.medium_vertex(&v, rng) {
                    return;
                }
                bounces += 1;
                only_specular = false;
                let (wi, pdf) = scene.media[m as usize].phase().sample(ray.dir, rng.vec2());
                pdf_dir = pdf;
                ray = Ray::new(p, wi);
                medium = Some(m);
                continue;
            }
        };
        let material = scene.material(&hit);
        let material = &*material;
        let toward_light = -ray.dir;
        let pdf_fwd =
            if S::NEEDS_DENSITIES { pdf_dir * toward_light.dot(hit.shading.ng).abs() / (hit.t * hit.t) } else { 0.0 };
        sink.vertex(
            &LightVertex { hit: &hit, material, toward_light, power, bounces, history, only_specular, pdf_fwd },
            rng,
        );
        if bounces >= limits.max_depth {
            return;
        }
        bounces += 1;
        let (u, u_lobe) = (rng.vec2(), rng.f32());
        let Some(s) = material.sample(&hit.shading, toward_light, u, u_lobe, Transport::Importance) else { return };
        if !sink.scattered(&Scattered { lobe: s.lobe, pdf_fwd: s.pdf }) {
            return;
        }
        history = history | s.lobe;
        only_specular &= s.lobe.is_specular();
        let weight = s.weight * adjoint_correction(&hit.shading, toward_light, s.wi);
        let survive = weight.max_element().min(limits.max_survival);
        if survive <= 0.0 || rng.f32() >= survive {
            return;
        }
        power *= weight / survive;
        if luminance(power) <= 0.0 {
            return;
        }
        pdf_dir = if s.lobe.is_specular() { 0.0 } else { s.pdf };
        medium = scene.medium_after(&hit, s.wi);
        ray = spawn(&hit, s.wi);
    }
}

/// The factor that turns a BSDF sample's weight (f |onward . Ns| / pdf)
/// into the adjoint BSDF's, for light scattered from `toward_light` into
/// `onward` (see the module doc): |toward_light . Ns| |onward . Ng| /
/// (|toward_light . Ng| |onward . Ns|); 1 where the normals agree, 0 where
/// light would graze the true surface.
#[must_use]
pub fn adjoint_correction(sh: &Shading, toward_light: Vec3, onward: Vec3) -> f32 {
    if sh.n == sh.ng {
        return 1.0;
    }
    let den = toward_light.dot(sh.ng).abs() * onward.dot(sh.n).abs();
    if den == 0.0 {
        return 0.0;
    }
    toward_light.dot(sh.n).abs() * onward.dot(sh.ng).abs() / den
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::material::Diffuse;
    use crate::sampling::{Pass, uniform_sphere};

    /// A white Lambertian surface whose shading normal is tilted 22
    /// degrees off its geometric normal +z.
    fn tilted_lambert() -> (Shading, Material) {
        let sh = Shading { n: Vec3::new(0.4, 0.0, 1.0).normalize(), ng: Vec3::Z };
        (sh, Material::Diffuse(Diffuse { albedo: Rgb::ONE }))
    }

    /// Lambertian scattering with a tilted shading normal: the adjoint
    /// correction makes light transport reciprocal. The flux carried from
    /// direction a into direction b by a light path (weight times
    /// correction, averaged over b by the sampling density) must equal the
    /// radiance a camera path carries back, f |a . Ns| per unit projected
    /// solid angle at b: the adjoint BSDF f*(b <- a) |b . Ng| equals
    /// f(a, b) |a . Ns| |b . Ng| / |a . Ng|.
    #[test]
    fn adjoint_weight_is_the_transposed_bsdf() {
        let (sh, m) = tilted_lambert();
        let (ns, ng) = (sh.n, sh.ng);
        let toward_light = Vec3::new(-0.6, 0.3, 0.5).normalize();
        let mut rng = Rng::new(5, Pass::Test, 0, 0);
        for _ in 0..1000 {
            let Some(s) = m.sample(&sh, toward_light, rng.vec2(), rng.f32(), Transport::Importance) else { continue };
            let w = s.weight.x * adjoint_correction(&sh, toward_light, s.wi);
            // Veach (1997) eq. 5.18: the adjoint weight is f(wi, wo) |wo . Ns| |wi . Ng| / (|wo . Ng| pdf).
            let f = m.eval(&sh, s.wi, toward_light).x;
            let expect = f * toward_light.dot(ns).abs() * s.wi.dot(ng).abs() / (toward_light.dot(ng).abs() * s.pdf);
            assert!((w - expect).abs() <= 1e-5 * expect.max(1e-3), "{w} vs {expect}");
        }
    }

    /// The flux a collimated beam from `a` scatters through the true
    /// (geometric) surface into the directions the BSDF samples, counted two
    /// ways: by light paths (power per unit geometric area |a . Ng|, times
    /// the mean corrected weight) and by camera paths (radiance
    /// f(b, a) |a . Ns| leaving into b, integrated against |b . Ng| by
    /// uniform sphere sampling of b, over the b the BSDF's sampling
    /// reaches: Lambert's cosine lobe about Ns misses a sliver of the
    /// geometric hemisphere). They agree only with the correction.
    /// Tolerance: 5 combined standard errors.
    #[test]
    fn light_and_camera_paths_carry_the_same_flux_at_shading_normals() {
        let (sh, m) = tilted_lambert();
        let (ns, ng) = (sh.n, sh.ng);
        let a = Vec3::new(-0.6, 0.3, 0.5).normalize();
        let mut rng = Rng::new(6, Pass::Test, 0, 0);
        let n = 200_000;
        let stats = |v: &[f64]| {
            let mean = v.iter().sum::<f64>() / v.len() as f64;
            let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (v.len() - 1) as f64;
            (mean, (var / v.len() as f64).sqrt())
        };
        let light: Vec<f64> = (0..n)
            .map(|_| {
                m.sample(&sh, a, rng.vec2(), rng.f32(), Transport::Importance)
                    .map_or(0.0, |s| f64::from(a.dot(ng).abs() * s.weight.x * adjoint_correction(&sh, a, s.wi)))
            })
            .collect();
        let camera: Vec<f64> = (0..n)
            .map(|_| {
                let b = uniform_sphere(rng.vec2());
                if m.pdf(&sh, a, b) <= 0.0 {
                    return 0.0;
                }
                let f = m.eval(&sh, b, a).x;
                f64::from(f * a.dot(ns).abs() * b.dot(ng).abs() * 4.0 * std::f32::consts::PI)
            })
            .collect();
        let ((l, sl), (c, sc)) = (stats(&light), stats(&camera));
        assert!((l - c).abs() < 5.0 * (sl * sl + sc * sc).sqrt(), "light paths {l} +- {sl}, camera paths {c} +- {sc}");
        // Without the correction the two differ clearly.
        let plain: Vec<f64> = (0..n)
            .map(|_| {
                m.sample(&sh, a, rng.vec2(), rng.f32(), Transport::Importance)
                    .map_or(0.0, |s| f64::from(a.dot(ng).abs() * s.weight.x))
            })
            .collect();
        let (p, sp) = stats(&plain);
        assert!((p - c).abs() > 5.0 * (sp * sp + sc * sc).sqrt(), "uncorrected {p} should differ from {c}");
    }

    /// The first vertex's density: a point light of uniform directions at
    /// height h over a plane gives (1 / 4 pi) cos / d^2 at the hit.
    #[test]
    fn first_vertex_density_is_the_lights_in_area_measure() {
        let text = r#"
[camera]
position = [0, 0, 5]
look_at = [0, 0, 0]
[materials.m]
type = "diffuse"
albedo = [0.5, 0.5, 0.5]
[[shapes]]
type = "quad"
origin = [-50, -50, 0]
edge_u = [100, 0, 0]
edge_v = [0, 100, 0]
material = "m"
[[lights]]
type = "point"
position = [0, 0, 2]
intensity = [1, 1, 1]
"#;
        let loaded = crate::scene::parse(std::path::Path::new("inline.toml"), text, &Default::default()).unwrap();
        let scene = &loaded.scene;
        struct First(Vec<(Vec3, f32)>);
        impl LightSink for First {
            const NEEDS_DENSITIES: bool = true;

            fn vertex(&mut self, v: &LightVertex, _rng: &mut Rng) {
                if v.bounces == 0 {
                    self.0.push((v.hit.p, v.pdf_fwd));
                }
            }
            fn scattered(&mut self, _s: &Scattered) -> bool {
                false
            }
        }
        let mut sink = First(Vec::new());
        let limits = WalkLimits { max_depth: 5, max_survival: 1.0 };
        let ctx = scene.light_context();
        for i in 0..200 {
            let mut rng = Rng::new(3, Pass::Test, i, 0);
            let e = scene.lights[0].sample_le(&ctx, rng.vec2(), rng.vec2()).unwrap();
            walk(scene, &e, e.power, None, limits, &mut rng, &mut sink);
        }
        assert!(sink.0.len() > 50, "{} photons reached the plane", sink.0.len());
        for (p, pdf) in &sink.0 {
            let d2 = (*p - Vec3::new(0.0, 0.0, 2.0)).length_squared();
            let expect = 2.0 / d2.sqrt() / d2 / (4.0 * std::f32::consts::PI);
            assert!((pdf - expect).abs() <= 1e-4 * expect, "{pdf} vs {expect} at {p}");
        }
    }

    #[test]
    fn agreeing_normals_need_no_correction() {
        let sh = Shading { n: Vec3::Z, ng: Vec3::Z };
        assert_eq!(adjoint_correction(&sh, Vec3::new(0.3, 0.1, 0.9).normalize(), Vec3::new(-0.5, 0.2, 0.7)), 1.0);
    }
}

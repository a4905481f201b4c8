//! Lights: emissive shapes (area lights), point, spot and directional
//! lights, and the uniform background. Each can be sampled toward a point
//! (for shadow rays, `sample_li`) and reports its total power (to choose
//! lights in proportion to it).

use crate::color::{Rgb, luminance};
use crate::environment::EnvironmentMap;
use crate::math::{Frame, Vec2, Vec3};
use crate::sampling;
use crate::shape::Geometry;
use std::f32::consts::PI;
use std::sync::Arc;

/// One light source.
#[derive(Debug, Clone)]
pub enum Light {
    /// Shape `shape` emits radiance `emission` from its front side (and
    /// its back when `two_sided`).
    Area {
        /// Index of the emitting shape.
        shape: u32,
        /// Emitted radiance.
        emission: Rgb,
        /// Whether the back side emits too.
        two_sided: bool,
    },
    /// Isotropic point light of intensity `intensity` (W/sr).
    Point {
        /// Position.
        position: Vec3,
        /// Radiant intensity.
        intensity: Rgb,
    },
    /// Point light limited to a cone with a smooth falloff.
    Spot {
        /// Position.
        position: Vec3,
        /// Unit cone axis.
        axis: Vec3,
        /// Radiant intensity on the axis.
        intensity: Rgb,
        /// Cosine of the cone's half-angle.
        cos_total: f32,
        /// Cosine of the half-angle where the falloff starts.
        cos_start: f32,
    },
    /// Distant light travelling along `dir`.
    Directional {
        /// Unit direction of travel.
        dir: Vec3,
        /// Irradiance on a surface facing the light.
        irradiance: Rgb,
    },
    /// Uniform environment of radiance `radiance`.
    Background {
        /// Radiance of every direction.
        radiance: Rgb,
    },
    /// Radiance from every direction out of an image.
    Environment(Arc<EnvironmentMap>),
}

/// Light arriving at a point from a sampled point or direction of a light.
#[derive(Debug, Clone, Copy)]
pub struct LightSample {
    /// Unit direction from the shaded point toward the light.
    pub wi: Vec3,
    /// Distance to the light point (infinite for distant lights).
    pub dist: f32,
    /// Incident radiance (area, background) or irradiance-like Li for delta
    /// lights, before dividing by `pdf`.
    pub li: Rgb,
    /// Solid-angle density of the sample, or 1 for delta lights.
    pub pdf: f32,
    /// A point or directional light: no other strategy can find it.
    pub delta: bool,
    /// The front normal at the sampled point of an area light (zero for
    /// the other lights).
    pub n: Vec3,
}

/// A photon leaving a light: where, which way, and its flux before the
/// division by the number of photons (and the light's pick probability).
#[derive(Debug, Clone, Copy)]
pub struct Emission {
    /// Start point.
    pub origin: Vec3,
    /// Unit direction of travel.
    pub dir: Vec3,
    /// Flux carried (W), as if this were the only photon.
    pub power: Rgb,
    /// The emitting surface (shape, triangle index) for area lights, so the
    /// photon's ray can leave it without hitting it.
    pub surface: Option<(u32, u32)>,
    /// For area lights, the front normal at the origin and the radiance it
    /// emits (what a camera sees of the point); `None` for lights no
    /// camera can see (points, spots, directions, the background).
    pub seen: Option<(Vec3, Rgb)>,
    /// Area density of the origin (1 for a point light's single point;
    /// over the emission disc for distant lights and the background).
    pub pdf_pos: f32,
    /// Solid-angle density of the direction given the origin (0 for a
    /// distant light's single direction, a delta).
    pub pdf_dir: f32,
}

/// Scene-wide facts lights need: shapes (for area lights) and the bounding
/// sphere (for distant lights).
#[derive(Debug, Clone, Copy)]
pub struct LightContext<'a> {
    /// Every shape's geometry, indexed by shape.
    pub shapes: &'a [Geometry],
    /// Radius of the scene's bounding sphere.
    pub scene_radius: f32,
    /// Centre of the scene's bounding sphere.
    pub scene_center: Vec3,
}

impl Light {
    /// Spot falloff: 1 inside the inner cone, 0 outside the outer, a smooth
    /// step in cos theta between them.
    #[must_use]
    pub fn spot_falloff(cos: f32, cos_total: f32, cos_start: f32) -> f32 {
        if cos >= cos_start {
            1.0
        } else if cos <= cos_total {
            0.0
        } else {
            let t = (cos - cos_total) / (cos_start - cos_total);
            t * t * (3.0 - 2.0 * t)
        }
    }

    /// Total emitted power (W).
    #[must_use]
    pub fn power(&self, ctx: &LightContext) -> Rgb {
        match self {
            Light::Area { shape, emission, two_sided } => {
                let sides = if *two_sided { 2.0 } else { 1.0 };
                sides * PI * *emission * ctx.shapes[*shape as usize].area()
            }
            Light::Point { intensity, .. } => 4.0 * PI * *intensity,
            // The smooth step in cos theta integrates to one half of its
            // width, so the power is exact.
            Light::Spot { intensity, cos_total, cos_start, .. } => {
                2.0 * PI * (1.0 - 0.5 * (cos_start + cos_total)) * *intensity
            }
            Light::Directional { irradiance, .. } => PI * ctx.scene_radius * ctx.scene_radius * *irradiance,
            // Flux into the bounding sphere: pi L per unit area over 4 pi R^2.
            Light::Background { radiance } => 4.0 * PI * PI * ctx.scene_radius * ctx.scene_radius * *radiance,
            // pi R^2 through the disc facing each direction.
            Light::Environment(map) => PI * ctx.scene_radius * ctx.scene_radius * map.integral(),
        }
    }

    /// Radiance arriving from direction `dir` of a light at infinity (the
    /// background or an environment map; zero for the others, whose
    /// directions no ray finds).
    #[must_use]
    pub fn radiance_from(&self, dir: Vec3) -> Rgb {
        match self {
            Light::Background { radiance } => *radiance,
            Light::Environment(map) => map.radiance(dir),
            _ => Rgb::ZERO,
        }
    }

    /// Scalar power used for choosing lights.
    #[must_use]
    pub fn selection_weight(&self, ctx: &LightContext) -> f32 {
        luminance(self.power(ctx)).max(0.0)
    }

    /// Sample light arriving at point `x`.
    #[must_use]
    pub fn sample_li(&self, ctx: &LightContext, x: Vec3, u: Vec2) -> Option<LightSample> {
        match self {
            Light::Area { shape, emission, two_sided } => {
                let (sp, pdf) = ctx.shapes[*shape as usize].sample_toward(x, u)?;
                let d = sp.p - x;
                let dist = d.length();
                let wi = d / dist;
                let cos = sp.n.dot(wi);
                // Emission leaves the front side (both, two-sided); the
                // normal reported is the emitting side's.
                let n = if cos < 0.0 { sp.n } else { -sp.n };
                if (cos >= 0.0 && !*two_sided) || cos == 0.0 || pdf <= 0.0 || !pdf.is_finite() {
                    return None;
                }
                Some(LightSample { wi, dist, li: *emission, pdf, delta: false, n })
            }
            Light::Point { position, intensity } => {
                let d = *position - x;
                let dist2 = d.length_squared();
                let dist = dist2.sqrt();
                Some(LightSample { wi: d / dist, dist, li: *intensity / dist2, pdf: 1.0, delta: true, n: Vec3::ZERO })
            }
            Light::Spot { position, axis, intensity, cos_total, cos_start } => {
                let d = *position - x;
                let dist2 = d.length_squared();
                let dist = dist2.sqrt();
                let wi = d / dist;
                let fall = Self::spot_falloff((-wi).dot(*axis), *cos_total, *cos_start);
                (fall > 0.0).then(|| LightSample {
                    wi,
                    dist,
                    li: *intensity * fall / dist2,
                    pdf: 1.0,
                    delta: true,
                    n: Vec3::ZERO,
                })
            }
            Light::Directional { dir, irradiance } => Some(LightSample {
                wi: -*dir,
                dist: f32::INFINITY,
                li: *irradiance,
                pdf: 1.0,
                delta: true,
                n: Vec3::ZERO,
            }),
            Light::Background { radiance } => Some(LightSample {
                wi: sampling::uniform_sphere(u),
                dist: f32::INFINITY,
                li: *radiance,
                pdf: sampling::UNIFORM_SPHERE_PDF,
                delta: false,
                n: Vec3::ZERO,
            }),
            Light::Environment(map) => {
                let (wi, pdf) = map.sample(u)?;
                Some(LightSample { wi, dist: f32::INFINITY, li: map.radiance(wi), pdf, delta: false, n: Vec3::ZERO })
            }
        }
    }

    /// The emission direction for primary sample `u` of the lights whose
    /// direction distribution is fixed in space (point, spot, and quad area
    /// lights, whose normal is constant), else `None`. Projection maps mark
    /// cells of this `u` square.
    #[must_use]
    pub fn emission_dir(&self, ctx: &LightContext, u: Vec2) -> Option<Vec3> {
        match self {
            Light::Point { .. } => Some(sampling::uniform_sphere(u)),
            Light::Spot { axis, cos_total, .. } => {
                Some(Frame::from_normal(*axis).to_world(sampling::uniform_cone(u, *cos_total)))
            }
            Light::Area { shape, two_sided: false, .. } => match &ctx.shapes[*shape as usize] {
                Geometry::Quad(q) => Some(Frame::from_normal(q.normal).to_world(sampling::cosine_hemisphere(u))),
                _ => None,
            },
            Light::Area { two_sided: true, .. }
            | Light::Directional { .. }
            | Light::Background { .. }
            | Light::Environment(_) => None,
        }
    }

    /// The disc distant lights emit from: centre, unit normal (the direction
    /// of travel), radius. Photon origins are `center + radius * disk(u)`.
    #[must_use]
    pub fn emission_disc(ctx: &LightContext, dir: Vec3) -> (Vec3, Vec3, f32) {
        (ctx.scene_center - dir * ctx.scene_radius, dir, ctx.scene_radius)
    }

    /// Emit a photon: `u_pos` picks the start point, `u_dir` the direction.
    #[must_use]
    pub fn sample_le(&self, ctx: &LightContext, u_pos: Vec2, u_dir: Vec2) -> Option<Emission> {
        let disc_point = |dir: Vec3| {
            let (c, n, r) = Self::emission_disc(ctx, dir);
            let f = Frame::from_normal(n);
            let d = sampling::concentric_disk(u_pos) * r;
            c + f.x * d.x + f.y * d.y
        };
        match self {
            Light::Area { shape, emission, two_sided } => {
                let g = &ctx.shapes[*shape as usize];
                let sp = g.sample_area(u_pos);
                // A two-sided emitter picks its side by halves of u_dir.x
                // (each side then has half the direction density).
                let (n, u_dir, sides) = match *two_sided {
                    false => (sp.n, u_dir, 1.0),
                    true if u_dir.x < 0.5 => (sp.n, Vec2::new(2.0 * u_dir.x, u_dir.y), 2.0),
                    true => (-sp.n, Vec2::new((2.0 * u_dir.x - 1.0).min(1.0 - f32::EPSILON), u_dir.y), 2.0),
                };
                // Cosine-weighted about the emitting normal: Le cos /
                // (pdf_A pdf_w) = Le pi A per side.
                let dir = match self.emission_dir(ctx, u_dir) {
                    Some(d) => d,
                    None => Frame::from_normal(n).to_world(sampling::cosine_hemisphere(u_dir)),
                };
                Some(Emission {
                    origin: sp.p,
                    dir,
                    power: *emission * (sides * PI * g.area()),
                    surface: Some((*shape, sp.index)),
                    seen: Some((n, *emission)),
                    pdf_pos: 1.0 / g.area(),
                    pdf_dir: sampling::cosine_hemisphere_pdf(dir.dot(n)) / sides,
                })
            }
            Light::Point { position, intensity } => Some(Emission {
                origin: *position,
                dir: sampling::uniform_sphere(u_dir),
                power: 4.0 * PI * *intensity,
                surface: None,
                seen: None,
                pdf_pos: 1.0,
                pdf_dir: sampling::UNIFORM_SPHERE_PDF,
            }),
            Light::Spot { position, axis, intensity, cos_total, cos_start } => {
                let dir = Frame::from_normal(*axis).to_world(sampling::uniform_cone(u_dir, *cos_total));
                let fall = Self::spot_falloff(dir.dot(*axis), *cos_total, *cos_start);
                let power = *intensity * fall * (2.0 * PI * (1.0 - cos_total));
                let pdf_dir = sampling::uniform_cone_pdf(*cos_total);
                (fall > 0.0).then_some(Emission {
                    origin: *position,
                    dir,
                    power,
                    surface: None,
                    seen: None,
                    pdf_pos: 1.0,
                    pdf_dir,
                })
            }
            Light::Directional { dir, irradiance } => Some(Emission {
                origin: disc_point(*dir),
                dir: *dir,
                power: *irradiance * PI * ctx.scene_radius * ctx.scene_radius,
                surface: None,
                seen: None,
                pdf_pos: 1.0 / (PI * ctx.scene_radius * ctx.scene_radius),
                pdf_dir: 0.0,
            }),
            Light::Background { radiance } => {
                let dir = sampling::uniform_sphere(u_dir);
                let area = PI * ctx.scene_radius * ctx.scene_radius;
                Some(Emission {
                    origin: disc_point(dir),
                    dir,
                    power: *radiance * area * 4.0 * PI,
                    surface: None,
                    seen: None,
                    pdf_pos: 1.0 / area,
                    pdf_dir: sampling::UNIFORM_SPHERE_PDF,
                })
            }
            Light::Environment(map) => {
                // A direction toward the map by its luminance; the photon
                // travels back along it from the disc facing it.
                let (toward, pdf) = map.sample(u_dir)?;
                let dir = -toward;
                let area = PI * ctx.scene_radius * ctx.scene_radius;
                Some(Emission {
                    origin: disc_point(dir),
                    dir,
                    power: map.radiance(toward) * (area / pdf),
                    surface: None,
                    seen: None,
                    pdf_pos: 1.0 / area,
                    pdf_dir: pdf,
                })
            }
        }
    }

    /// The densities with which [`Self::sample_le`] emits along unit
    /// direction `dir` from a point of normal `n` on the light (ignored but
    /// for area lights): (area density of the point, solid-angle density
    /// of the direction), as its [`Emission`] reports them. For distant
    /// lights and the background the point lies on the emission disc; a
    /// directional light's one direction has density 0 (a delta).
    #[must_use]
    pub fn emission_pdf(&self, ctx: &LightContext, n: Vec3, dir: Vec3) -> (f32, f32) {
        let disc = 1.0 / (PI * ctx.scene_radius * ctx.scene_radius);
        match self {
            Light::Area { shape, two_sided, .. } => {
                let g = &ctx.shapes[*shape as usize];
                if *two_sided {
                    // Either side, half the time each (`n` is either).
                    return (1.0 / g.area(), 0.5 * sampling::cosine_hemisphere_pdf(dir.dot(n).abs()));
                }
                // Quads emit about their fixed normal, the others about the point's.
                let axis = match g {
                    Geometry::Quad(q) => q.normal,
                    _ => n,
                };
                (1.0 / g.area(), sampling::cosine_hemisphere_pdf(dir.dot(axis)))
            }
            Light::Point { .. } => (1.0, sampling::UNIFORM_SPHERE_PDF),
            Light::Spot { axis, cos_total, .. } => {
                (1.0, if dir.dot(*axis) >= *cos_total { sampling::uniform_cone_pdf(*cos_total) } else { 0.0 })
            }
            Light::Directional { .. } => (disc, 0.0),
            Light::Background { .. } => (disc, sampling::UNIFORM_SPHERE_PDF),
            Light::Environment(map) => (disc, map.pdf(-dir)),
        }
    }

    /// Whether the light is a point or a single direction, which no ray
    /// can find by chance.
    #[must_use]
    pub fn is_delta(&self) -> bool {
        matches!(self, Light::Point { .. } | Light::Spot { .. } | Light::Directional { .. })
    }

    /// Whether it lies at infinity (a direction, not a place).
    #[must_use]
    pub fn is_infinite(&self) -> bool {
        matches!(self, Light::Directional { .. } | Light::Background { .. } | Light::Environment(_))
    }

    /// Solid-angle density with which `sample_li` at `x` would pick the
    /// direction reaching point `p` (normal `n`) on this light; for the
    /// lights at infinity `p` is the unit direction toward the light.
    #[must_use]
    pub fn pdf_li(&self, ctx: &LightContext, x: Vec3, p: Vec3, n: Vec3) -> f32 {
        match self {
            Light::Area { shape, .. } => ctx.shapes[*shape as usize].pdf_toward(x, p, n),
            Light::Background { .. } => sampling::UNIFORM_SPHERE_PDF,
            Light::Environment(map) => map.pdf(p),
            _ => 0.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::{Pass, Rng};
    use crate::shape::Quad;

    /// Irradiance at height `h` above the centre of a Lambertian square
    /// of half-side `a` and radiance `l`, facing it: four times the
    /// corner-aligned parallel-rectangle form factor
    /// F = (1 / 2 pi) [X atan(Y) + ...] with A = B = a / h, times pi l.
    fn square_irradiance(l: f64, a: f64, h: f64) -> f64 {
        let t = a / h;
        let s = (1.0 + t * t).sqrt();
        let corner = (2.0 * (t / s) * (t / s).atan()) / (2.0 * std::f64::consts::PI);
        4.0 * std::f64::consts::PI * l * corner
    }

    /// Monte Carlo irradiance at `x` (normal `n`) from `light` by
    /// `sample_li`: the mean and its standard error.
    fn irradiance(light: &Light, ctx: &LightContext, x: Vec3, n: Vec3, samples: usize) -> (f64, f64) {
        let mut rng = Rng::new(3, Pass::Test, 0, 0);
        let (mut sum, mut sum2) = (0.0f64, 0.0f64);
        for _ in 0..samples {
            let e =
                light.sample_li(ctx, x, rng.vec2()).map_or(0.0, |s| f64::from(s.li.x * s.wi.dot(n).max(0.0) / s.pdf));
            sum += e;
            sum2 += e * e;
        }
        let mean = sum / samples as f64;
        (mean, ((sum2 / samples as f64 - mean * mean) / samples as f64).sqrt())
    }

    #[test]
    fn two_sided_area_lights_light_both_sides_with_their_closed_form() {
        let quad = Quad::new(Vec3::new(-1.0, -1.0, 0.0), Vec3::new(2.0, 0.0, 0.0), Vec3::new(0.0, 2.0, 0.0)).unwrap();
        let shapes = [Geometry::Quad(quad)];
        let ctx = LightContext { shapes: &shapes, scene_radius: 3.0, scene_center: Vec3::ZERO };
        let both = Light::Area { shape: 0, emission: Rgb::splat(2.0), two_sided: true };
        let front = Light::Area { shape: 0, emission: Rgb::splat(2.0), two_sided: false };
        let want = square_irradiance(2.0, 1.0, 0.5);
        // 5 standard errors: the estimate's own spread decides.
        for (z, n) in [(0.5, -Vec3::Z), (-0.5, Vec3::Z)] {
            let (e, se) = irradiance(&both, &ctx, Vec3::new(0.0, 0.0, z), n, 100_000);
            assert!((e - want).abs() < 5.0 * se, "z {z}: {e} +- {se} vs {want}");
        }
        let (above, _) = irradiance(&front, &ctx, Vec3::new(0.0, 0.0, 0.5), -Vec3::Z, 1000);
        let (below, _) = irradiance(&front, &ctx, Vec3::new(0.0, 0.0, -0.5), Vec3::Z, 1000);
        assert!(above > 0.0 && below == 0.0);
        // Power: pi L A per side, and photons leave each side half the time
        // carrying the whole light's power, with densities that agree.
        assert!((both.power(&ctx).x - 2.0 * front.power(&ctx).x).abs() < 1e-4);
        let mut rng = Rng::new(4, Pass::Test, 0, 0);
        let m = 20_000;
        let mut down = 0usize;
        for _ in 0..m {
            let e = both.sample_le(&ctx, rng.vec2(), rng.vec2()).unwrap();
            assert!((e.power.x - both.power(&ctx).x).abs() < 1e-3);
            let (n, le) = e.seen.unwrap();
            assert!(e.dir.dot(n) > 0.0 && le.x == 2.0);
            let (pos, dir) = both.emission_pdf(&ctx, n, e.dir);
            assert!((pos - e.pdf_pos).abs() < 1e-6 && (dir - e.pdf_dir).abs() <= 1e-5 * dir, "{dir} {}", e.pdf_dir);
            down += usize::from(e.dir.z < 0.0);
        }
        // Binomial(m, 1/2): 5 standard deviations.
        let sd = (m as f64 * 0.25).sqrt();
        assert!((down as f64 - 0.5 * m as f64).abs() < 5.0 * sd, "{down} of {m}");
    }

    #[test]
    fn spot_power_matches_numerical_integral() {
        let (ct, cs) = (30f32.to_radians().cos(), 25f32.to_radians().cos());
        let light =
            Light::Spot { position: Vec3::ZERO, axis: Vec3::Z, intensity: Rgb::ONE, cos_total: ct, cos_start: cs };
        let ctx = LightContext { shapes: &[], scene_radius: 1.0, scene_center: Vec3::ZERO };
        // Midpoint rule over cos theta: 2 pi * integral of falloff d(cos).
        let n = 100_000;
        let integral: f64 = (0..n)
            .map(|i| {
                let c = -1.0 + 2.0 * (f64::from(i) + 0.5) / f64::from(n);
                f64::from(Light::spot_falloff(c as f32, ct, cs)) * 2.0 / f64::from(n)
            })
            .sum::<f64>()
            * 2.0
            * std::f64::consts::PI;
        assert!((f64::from(light.power(&ctx).x) - integral).abs() < 1e-4 * integral);
    }
}

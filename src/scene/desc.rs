//! The scene file of SCENE_FORMAT.md (version 1) as plain serde data.
//!
//! These types mirror the file one to one: names are not yet resolved and
//! values not yet validated (that is [`super::build`]'s job, which can then
//! point at the offending key). Every table denies unknown keys, so a typo is
//! an error rather than a silently ignored setting.

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// A vector or point in scene units.
pub type V3 = [f32; 3];

/// The whole scene file.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SceneDesc {
    /// `[render]`.
    #[serde(default)]
    pub render: RenderDesc,
    /// `[camera]`.
    pub camera: CameraDesc,
    /// `[photons]`.
    #[serde(default)]
    pub photons: PhotonsDesc,
    /// `[sppm]`.
    #[serde(default)]
    pub sppm: SppmDesc,
    /// `[radiosity]`.
    #[serde(default)]
    pub radiosity: RadiosityDesc,
    /// `[materials.NAME]`.
    #[serde(default)]
    pub materials: BTreeMap<String, MaterialDesc>,
    /// `[textures.NAME]`.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub textures: BTreeMap<String, TextureDesc>,
    /// `[media.NAME]`.
    #[serde(default)]
    pub media: BTreeMap<String, MediumDesc>,
    /// `[[shapes]]`.
    #[serde(default)]
    pub shapes: Vec<ShapeDesc>,
    /// `[[lights]]`.
    #[serde(default)]
    pub lights: Vec<LightDesc>,
}

/// `[render]`: every key has a default; command-line flags override them.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct RenderDesc {
    /// "photon" or "path".
    pub integrator: String,
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Camera samples per pixel.
    pub spp: u32,
    /// Longest path, in scattering events, or "unlimited".
    pub max_depth: MaxDepthDesc,
    /// Seed of every random stream.
    pub seed: u64,
    /// Stops applied before writing 8-bit images.
    pub exposure: f32,
    /// Radiance of rays that leave the scene.
    pub background: V3,
    /// Medium filling all space outside closed shapes.
    pub medium: Option<String>,
    /// "box", "tent", "tent-2x2" or "gaussian".
    pub pixel_filter: String,
    /// Half-width of the tent filter, or the Gaussian's radius, in pixels.
    pub pixel_filter_radius: Option<f32>,
    /// Standard deviation of the Gaussian filter, in pixels.
    pub pixel_filter_sigma: Option<f32>,
    /// "sobol" or "independent".
    pub sampler: String,
}

impl Default for RenderDesc {
    fn default() -> Self {
        RenderDesc {
            integrator: "photon".into(),
            width: 512,
            height: 512,
            spp: 16,
            max_depth: MaxDepthDesc::Events(10),
            seed: 0,
            exposure: 0.0,
            background: [0.0; 3],
            medium: None,
            pixel_filter: "box".into(),
            pixel_filter_radius: None,
            pixel_filter_sigma: None,
            sampler: "sobol".into(),
        }
    }
}

/// `max_depth`: a count of scattering events, or the word "unlimited"
/// (Russian roulette alone ends paths).
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(untagged)]
pub enum MaxDepthDesc {
    /// At most this many scattering events.
    Events(i64),
    /// A word; only "unlimited" is valid.
    Word(String),
}

/// `[camera]`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct CameraDesc {
    /// Eye point.
    pub position: V3,
    /// Point at the image centre.
    pub look_at: V3,
    /// Up direction.
    #[serde(default = "default_up")]
    pub up: V3,
    /// Vertical field of view in degrees.
    #[serde(default = "default_fov")]
    pub fov: f32,
    /// Lens radius; 0 is a pinhole.
    #[serde(default)]
    pub aperture: f32,
    /// Distance of the plane in focus (default |look_at - position|).
    pub focus_distance: Option<f32>,
    /// Camera rays start this far along their unit direction (default 0).
    #[serde(default)]
    pub near: f32,
    /// "perspective" (the default) or "orthographic".
    pub r#type: Option<String>,
    /// An orthographic camera's view width in scene units.
    pub width: Option<f32>,
    /// Mirror the image left to right (a left-handed camera, as pbrt's
    /// `LookAt` makes without a mirroring `Scale`).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub mirror: bool,
}

fn default_up() -> V3 {
    [0.0, 1.0, 0.0]
}
fn default_fov() -> f32 {
    40.0
}

/// `[photons]`: photon-mapping settings.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct PhotonsDesc {
    /// Photons emitted for the global map.
    pub global: u64,
    /// Photons emitted for the caustic map.
    pub caustic: u64,
    /// Photons emitted for the volume map.
    pub volume: u64,
    /// Photons emitted for the volume caustic map (default: `volume`).
    pub volume_caustic: Option<u64>,
    /// Photons gathered per radiance estimate.
    pub k: u32,
    /// Largest gather radius (default 2 % of the scene's bounding-box diagonal).
    pub max_radius: Option<f32>,
    /// "none", "cone" or "gaussian".
    pub filter: String,
    /// "final" or "direct".
    pub gather: String,
    /// Hemisphere rays per final-gather point.
    pub final_gather_rays: u32,
    /// Specular surfaces a camera path crosses before its gather point
    /// (default: `[render] max_depth`).
    pub specular_depth: Option<MaxDepthDesc>,
    /// Specular surfaces each final-gather ray crosses before the surface
    /// whose estimate it takes (default: `[render] max_depth`).
    pub final_gather_depth: Option<MaxDepthDesc>,
    /// Final-gather rays look up precomputed irradiance.
    pub precompute_irradiance: bool,
    /// Shadow rays per camera sample at the gather point.
    pub direct_samples: u32,
    /// Interpolate final gathering from irradiance records.
    pub irradiance_cache: bool,
    /// Ward's accuracy a of the irradiance cache.
    pub irradiance_cache_accuracy: f32,
    /// Rays per irradiance record.
    pub irradiance_cache_rays: u32,
    /// Photons per volume estimate.
    pub volume_k: u32,
    /// Largest volume gather radius (default 5 % of the bounding-box diagonal).
    pub volume_max_radius: Option<f32>,
    /// "beam" or "march".
    pub volume_estimate: String,
    /// The march's step (default half the largest volume radius).
    pub volume_step: Option<f32>,
}

impl Default for PhotonsDesc {
    fn default() -> Self {
        PhotonsDesc {
            global: 100_000,
            caustic: 100_000,
            volume: 0,
            volume_caustic: None,
            k: 100,
            max_radius: None,
            filter: "cone".into(),
            gather: "final".into(),
            final_gather_rays: 64,
            specular_depth: None,
            final_gather_depth: None,
            precompute_irradiance: true,
            direct_samples: 1,
            irradiance_cache: true,
            irradiance_cache_accuracy: 0.2,
            irradiance_cache_rays: 512,
            volume_k: 50,
            volume_max_radius: None,
            volume_estimate: "beam".into(),
            volume_step: None,
        }
    }
}

/// `[sppm]`: progressive photon mapping's settings.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct SppmDesc {
    /// Photons emitted per pass for the surface map.
    pub photons_per_pass: u64,
    /// Photons emitted per pass for each volume map (default: `photons_per_pass`).
    pub volume_photons_per_pass: Option<u64>,
    /// The fraction of new photons kept, in (0, 1).
    pub alpha: f64,
    /// The first pass's gather radius (default: a few pixel footprints).
    pub initial_radius: Option<f32>,
    /// The first pass's volume photon radius (default 1 % of the
    /// bounding-box diagonal).
    pub initial_volume_radius: Option<f32>,
    /// "global" or "per-pixel".
    pub radius_schedule: String,
}

impl Default for SppmDesc {
    fn default() -> Self {
        SppmDesc {
            photons_per_pass: 100_000,
            volume_photons_per_pass: None,
            alpha: 2.0 / 3.0,
            initial_radius: None,
            initial_volume_radius: None,
            radius_schedule: "global".into(),
        }
    }
}

/// `[radiosity]`: the radiosity solve's settings.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct RadiosityDesc {
    /// Widest patch (default: a sixteenth of the bounding-box diagonal).
    pub patch_size: Option<f32>,
    /// Most faces shot.
    pub max_shots: u64,
    /// Unshot power, as a fraction of the emitted power, that ends the solve.
    pub threshold: f64,
    /// Shadow rays per form factor.
    pub samples: u32,
    /// Elements per side of a face refined at a shadow boundary (1: none).
    pub subdivide: u32,
    /// Luminance contrast with a neighbouring face that refines a face.
    pub contrast: f64,
}

impl Default for RadiosityDesc {
    fn default() -> Self {
        RadiosityDesc {
            patch_size: None,
            max_shots: 100_000,
            threshold: 0.01,
            samples: 16,
            subdivide: 3,
            contrast: 0.2,
        }
    }
}

/// `[materials.NAME]`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(tag = "type", deny_unknown_fields, rename_all = "kebab-case")]
pub enum MaterialDesc {
    /// Lambertian.
    Diffuse {
        /// Reflectance.
        #[serde(default = "grey80")]
        albedo: V3,
        /// A texture from `[textures]` whose colour replaces `albedo`.
        texture: Option<String>,
    },
    /// Perfect specular reflection.
    Mirror {
        /// Reflectance.
        #[serde(default = "white")]
        reflectance: V3,
    },
    /// A metal: complex-index Fresnel reflection, smooth or rough.
    Conductor {
        /// Real part of the index per channel (with `k`).
        eta: Option<V3>,
        /// Extinction per channel (with `eta`).
        k: Option<V3>,
        /// Or: the reflectance at normal incidence, from which an index
        /// is made.
        reflectance: Option<V3>,
        /// GGX alpha (0: smooth).
        #[serde(default)]
        roughness: f32,
    },
    /// Smooth glass.
    Dielectric {
        /// Index of refraction.
        #[serde(default = "ior15")]
        ior: f32,
        /// Transmission tint.
        #[serde(default = "white")]
        tint: V3,
        /// "exact" or "schlick".
        #[serde(default = "exact")]
        fresnel: String,
        /// GGX alpha of rough glass (0: smooth).
        #[serde(default, skip_serializing_if = "is_zero")]
        roughness: f32,
    },
    /// Diffuse + Cook–Torrance microfacet lobe.
    CookTorrance {
        /// Diffuse reflectance.
        #[serde(default)]
        albedo: V3,
        /// Specular colour.
        #[serde(default = "white")]
        specular: V3,
        /// Beckmann m.
        #[serde(default = "roughness02")]
        roughness: f32,
        /// Index of refraction of the Fresnel term.
        #[serde(default = "ior15")]
        ior: f32,
        /// A texture from `[textures]` whose colour replaces `albedo`.
        texture: Option<String>,
    },
    /// Ward 1992 anisotropic lobe.
    Ward {
        /// Diffuse reflectance.
        #[serde(default)]
        albedo: V3,
        /// Specular reflectance.
        #[serde(default = "grey50")]
        specular: V3,
        /// Roughness along the tangent.
        #[serde(default = "alpha01")]
        alpha_x: f32,
        /// Roughness across the tangent.
        #[serde(default = "alpha01")]
        alpha_y: f32,
        /// Tangent direction, projected onto the surface.
        #[serde(default = "x_axis")]
        tangent: V3,
    },
    /// Measured isotropic BRDF (MERL binary format).
    Measured {
        /// Path relative to the scene file.
        file: String,
    },
    /// BSSRDF dipole under a smooth dielectric boundary.
    Subsurface {
        /// A row of the measured table.
        preset: Option<String>,
        /// Reduced scattering coefficient, mm^-1 per channel.
        sigma_s_prime: Option<V3>,
        /// Absorption coefficient, mm^-1 per channel.
        sigma_a: Option<V3>,
        /// Relative index of refraction.
        #[serde(default = "eta13")]
        eta: f32,
        /// Millimetres per scene unit.
        #[serde(default = "one")]
        mm_per_unit: f32,
        /// Hierarchy error bound.
        #[serde(default = "max_error005")]
        max_error: f32,
    },
    /// No surface: a null boundary of a medium.
    Interface {},
}

/// `[media.NAME]`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(tag = "type", deny_unknown_fields, rename_all = "kebab-case")]
pub enum MediumDesc {
    /// Constant coefficients, Henyey–Greenstein phase.
    Homogeneous {
        /// Absorption per scene unit.
        sigma_a: V3,
        /// Scattering per scene unit.
        sigma_s: V3,
        /// Mean cosine of the phase function.
        #[serde(default)]
        g: f32,
    },
    /// A density grid from a `.vol` file, times the coefficients.
    Grid {
        /// Path relative to the scene file.
        file: String,
        /// Absorption per scene unit at density 1.
        sigma_a: V3,
        /// Scattering per scene unit at density 1.
        sigma_s: V3,
        /// Mean cosine of the phase function.
        #[serde(default)]
        g: f32,
        /// Uniform or per-axis scale of the file's box.
        #[serde(default)]
        scale: ScaleDesc,
        /// Rotation about an axis.
        rotate: Option<RotateDesc>,
        /// Translation.
        #[serde(default)]
        translate: V3,
    },
}

/// `[textures.NAME]`: an image looked up at a surface's texture
/// coordinates.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TextureDesc {
    /// The image file (PNG, JPEG, TGA, EXR or PFM), relative to the scene file.
    pub file: String,
    /// Multiplies every value.
    #[serde(default = "white")]
    pub scale: V3,
    /// s = uscale u + udelta.
    #[serde(default = "one")]
    pub uscale: f32,
    /// t = vscale v + vdelta.
    #[serde(default = "one")]
    pub vscale: f32,
    /// Offset of s.
    #[serde(default)]
    pub udelta: f32,
    /// Offset of t.
    #[serde(default)]
    pub vdelta: f32,
    /// "repeat", "clamp" or "black": what lies past the image's edges.
    #[serde(default = "repeat")]
    pub wrap: String,
    /// "srgb", "linear" or "gamma G": how 8- and 16-bit codes become
    /// linear values (float images are linear).
    #[serde(default = "srgb")]
    pub encoding: String,
    /// The value is 1 minus the scaled texel.
    #[serde(default)]
    pub invert: bool,
}

impl TextureDesc {
    /// The image `file` with every other key at its default.
    #[must_use]
    pub fn of_file(file: String) -> Self {
        TextureDesc {
            file,
            scale: white(),
            uscale: 1.0,
            vscale: 1.0,
            udelta: 0.0,
            vdelta: 0.0,
            wrap: repeat(),
            encoding: srgb(),
            invert: false,
        }
    }
}

fn repeat() -> String {
    "repeat".into()
}

fn srgb() -> String {
    "srgb".into()
}

/// `[[shapes]]`. The common keys (`material`, `emission`, `interior`) are
/// spelled out in each variant because serde cannot deny unknown keys
/// across a flattened struct.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(tag = "type", deny_unknown_fields, rename_all = "kebab-case")]
pub enum ShapeDesc {
    /// A sphere, front side outward.
    Sphere {
        /// Centre (f64: kept exact for the intersection test).
        center: [f64; 3],
        /// Radius (f64, likewise).
        radius: f64,
        /// Material name.
        material: String,
        /// Emitted radiance (front side).
        emission: Option<V3>,
        /// Whether the emission leaves both sides.
        #[serde(default, skip_serializing_if = "std::ops::Not::not")]
        two_sided: bool,
        /// A tangent-space normal map from `[textures]`.
        normal_map: Option<String>,
        /// Medium inside.
        interior: Option<String>,
    },
    /// A parallelogram.
    Quad {
        /// Corner.
        origin: V3,
        /// First edge.
        edge_u: V3,
        /// Second edge.
        edge_v: V3,
        /// Material name.
        material: String,
        /// Emitted radiance (front side).
        emission: Option<V3>,
        /// Whether the emission leaves both sides.
        #[serde(default, skip_serializing_if = "std::ops::Not::not")]
        two_sided: bool,
        /// A tangent-space normal map from `[textures]`.
        normal_map: Option<String>,
        /// Medium inside.
        interior: Option<String>,
    },
    /// A Wavefront OBJ triangle mesh.
    Mesh {
        /// Path relative to the scene file.
        file: String,
        /// Uniform or per-axis scale.
        #[serde(default)]
        scale: ScaleDesc,
        /// Rotation about an axis.
        rotate: Option<RotateDesc>,
        /// Translation.
        #[serde(default)]
        translate: V3,
        /// A general placement, applied after scale, rotate and translate.
        transform: Option<Matrix>,
        /// Turn the front side (every triangle's winding reversed).
        #[serde(default, skip_serializing_if = "std::ops::Not::not")]
        flip: bool,
        /// Material name.
        material: String,
        /// Emitted radiance (front side).
        emission: Option<V3>,
        /// Whether the emission leaves both sides.
        #[serde(default, skip_serializing_if = "std::ops::Not::not")]
        two_sided: bool,
        /// A tangent-space normal map from `[textures]`.
        normal_map: Option<String>,
        /// Medium inside.
        interior: Option<String>,
    },
    /// A triangle mesh written out in the scene.
    Triangles {
        /// Vertex positions.
        positions: Vec<V3>,
        /// Three vertex indices (0-based) per triangle, counter-clockwise
        /// seen from the front.
        indices: Vec<u32>,
        /// Vertex normals (one per position), for smooth shading.
        normals: Option<Vec<V3>>,
        /// Texture coordinates (one per position).
        uvs: Option<Vec<[f32; 2]>>,
        /// Loop subdivision levels: the triangles are a control mesh,
        /// refined this many times and moved to the smooth limit surface
        /// (whose normals replace `normals`).
        subdivision: Option<u32>,
        /// A placement of the positions.
        transform: Option<Matrix>,
        /// Material name.
        material: String,
        /// Emitted radiance (front side).
        emission: Option<V3>,
        /// Whether the emission leaves both sides.
        #[serde(default, skip_serializing_if = "std::ops::Not::not")]
        two_sided: bool,
        /// A tangent-space normal map from `[textures]`.
        normal_map: Option<String>,
        /// Medium inside.
        interior: Option<String>,
    },
}

/// A 4x4 matrix, row by row (points are columns: p' = M p, the last row
/// 0 0 0 1).
pub type Matrix = [[f32; 4]; 4];

impl ShapeDesc {
    /// The keys every shape has: material, emission, interior.
    #[must_use]
    pub fn common(&self) -> (&str, Option<V3>, Option<&str>) {
        match self {
            ShapeDesc::Sphere { material, emission, interior, .. }
            | ShapeDesc::Quad { material, emission, interior, .. }
            | ShapeDesc::Mesh { material, emission, interior, .. }
            | ShapeDesc::Triangles { material, emission, interior, .. } => (material, *emission, interior.as_deref()),
        }
    }

    /// The texture of its normal map, if it has one.
    #[must_use]
    pub fn normal_map(&self) -> Option<&str> {
        match self {
            ShapeDesc::Sphere { normal_map, .. }
            | ShapeDesc::Quad { normal_map, .. }
            | ShapeDesc::Mesh { normal_map, .. }
            | ShapeDesc::Triangles { normal_map, .. } => normal_map.as_deref(),
        }
    }

    /// Whether its emission leaves both sides.
    #[must_use]
    pub fn two_sided(&self) -> bool {
        match self {
            ShapeDesc::Sphere { two_sided, .. }
            | ShapeDesc::Quad { two_sided, .. }
            | ShapeDesc::Mesh { two_sided, .. }
            | ShapeDesc::Triangles { two_sided, .. } => *two_sided,
        }
    }
}

/// A mesh's scale: one number or one per axis.
#[derive(Debug, Clone, Copy, Deserialize, Serialize)]
#[serde(untagged)]
pub enum ScaleDesc {
    /// The same on every axis.
    Uniform(f32),
    /// Per axis.
    PerAxis(V3),
}

impl Default for ScaleDesc {
    fn default() -> Self {
        ScaleDesc::Uniform(1.0)
    }
}

impl ScaleDesc {
    /// The per-axis factors.
    #[must_use]
    pub fn factors(self) -> V3 {
        match self {
            ScaleDesc::Uniform(s) => [s; 3],
            ScaleDesc::PerAxis(v) => v,
        }
    }
}

/// A rotation of `degrees` about `axis`.
#[derive(Debug, Clone, Copy, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RotateDesc {
    /// Rotation axis (any length but zero).
    pub axis: V3,
    /// Angle in degrees (right-hand rule).
    pub degrees: f32,
}

/// `[[lights]]`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(tag = "type", deny_unknown_fields, rename_all = "kebab-case")]
pub enum LightDesc {
    /// Isotropic point light.
    Point {
        /// Position.
        position: V3,
        /// Radiant intensity, W/sr.
        intensity: V3,
    },
    /// Point light limited to a cone.
    Spot {
        /// Position.
        position: V3,
        /// Point on the axis.
        look_at: V3,
        /// Radiant intensity on the axis, W/sr.
        intensity: V3,
        /// Half-angle of the cone, degrees.
        #[serde(default = "cone30")]
        cone_angle: f32,
        /// Half-angle where the falloff starts, degrees.
        #[serde(default = "falloff25")]
        falloff_start: f32,
    },
    /// Distant light.
    Directional {
        /// Direction of travel.
        direction: V3,
        /// Irradiance on a surface facing it, W/m^2.
        irradiance: V3,
    },
    /// Radiance from every direction out of an image, in place of the
    /// background.
    Environment {
        /// The image (EXR, PFM or PNG), relative to the scene file.
        file: String,
        /// "equal-area" (pbrt-v4's octahedral square) or "lat-long".
        #[serde(default = "lat_long")]
        layout: String,
        /// Multiplies the image's radiance.
        #[serde(default = "white")]
        scale: V3,
        /// If given, the scale is multiplied further so that a surface
        /// facing the map's +z receives this illuminance (the luminance of
        /// its irradiance) from the upper half of the map.
        illuminance: Option<f32>,
        /// Turns the map's frame (z up) into the world.
        rotate: Option<RotateDesc>,
        /// A general placement of the map's frame after `rotate` (a
        /// rotation or mirror; its translation is ignored).
        transform: Option<Matrix>,
    },
}

fn is_zero(x: &f32) -> bool {
    *x == 0.0
}

fn lat_long() -> String {
    "lat-long".into()
}

fn grey80() -> V3 {
    [0.8; 3]
}
fn grey50() -> V3 {
    [0.5; 3]
}
fn white() -> V3 {
    [1.0; 3]
}
fn x_axis() -> V3 {
    [1.0, 0.0, 0.0]
}
fn exact() -> String {
    "exact".into()
}
fn ior15() -> f32 {
    1.5
}
fn eta13() -> f32 {
    1.3
}
fn roughness02() -> f32 {
    0.2
}
fn alpha01() -> f32 {
    0.1
}
fn one() -> f32 {
    1.0
}
fn max_error005() -> f32 {
    0.05
}
fn cone30() -> f32 {
    30.0
}
fn falloff25() -> f32 {
    25.0
}

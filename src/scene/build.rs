//! From scene file to [`Scene`]: parse (serde + toml), apply command-line
//! overrides, validate every value, resolve names, load meshes, build the
//! BVH.
//!
//! Every error names the scene file and, where the value has one, the line
//! and column of the offending key: parse errors carry toml's span, and
//! validation errors carry the key's path (`shapes[3].radius`), which is
//! looked up in toml's spanned document tree.

use super::desc::{
    CameraDesc, LightDesc, MaterialDesc, Matrix, MediumDesc, RotateDesc, ScaleDesc, SceneDesc, ShapeDesc, TextureDesc,
    V3,
};
use super::mesh::{self, MeshParts};
use super::obj::load_obj;
use super::settings::{
    Overrides, apply_overrides, photon_settings, radiosity_settings, render_settings, sppm_settings,
};
use super::subdivision;
use super::validate::{Ctx, Key, locate, refine_unknown_key};
use super::{Scene, Shape};
use crate::accel::Accel;
use crate::camera::Camera;
use crate::environment::{self, EnvironmentMap, Layout};
use crate::error::{Error, Location, Result};
use crate::imagefile::{self, Encoding};
use crate::light::{Light, LightContext};
use crate::material::dipole::{self, DipoleRgb};
use crate::material::microfacet::{Beckmann, Ggx};
use crate::material::{
    Conductor, CookTorrance, Dielectric, Diffuse, FresnelModel, Material, Measured, Mirror, RoughDielectric,
    Subsurface, Ward,
};
use crate::math::{Mat3, Mat4, Vec2, Vec3};
use crate::medium::{DensityGrid, GridMedium, HenyeyGreenstein, Homogeneous, Medium};
use crate::sampling::Discrete;
use crate::settings::{ImageSettings, IntegratorKind, Settings};
use crate::shape::{Geometry, Quad, Sphere};
use crate::texture::{ImageTexture, Wrap};
use std::collections::BTreeMap;
use std::path::Path;
use toml::de::DeTable;

/// Load, validate and build the scene at `path`.
///
/// # Errors
/// Any problem with the file or what it names, with its location.
pub fn load(path: &Path, overrides: &Overrides) -> Result<Loaded> {
    if super::pbrt::is_pbrt(path) {
        return load_pbrt(path, overrides);
    }
    parse(path, &read_scene(path)?, overrides)
}

/// The text of the scene file at `path`.
///
/// # Errors
/// It cannot be read (named).
pub fn read_scene(path: &Path) -> Result<String> {
    std::fs::read_to_string(path).map_err(|e| Error::Scene {
        file: path.to_path_buf(),
        at: None,
        msg: format!("cannot read scene: {e}"),
    })
}

/// Load a pbrt-v4 scene: converted to the TOML scene `photon-render
/// convert` would write (so both render the same pixels), then built as
/// any; what the conversion changed becomes the scene's warnings, and
/// the Film's file name the default output.
///
/// # Errors
/// As [`super::pbrt::read`], or a converted value the scene refuses
/// (named by its key; the converted text has no lines to point at).
pub fn load_pbrt(path: &Path, overrides: &Overrides) -> Result<Loaded> {
    parse_pbrt(path, &read_scene(path)?, overrides)
}

/// [`load_pbrt`] of the text `pbrt` of the file at `path`.
///
/// # Errors
/// As [`load_pbrt`].
pub fn parse_pbrt(path: &Path, pbrt: &str, overrides: &Overrides) -> Result<Loaded> {
    let converted = super::pbrt::convert_text(path, pbrt, overrides.lenient)?;
    let text = super::pbrt::to_toml(&converted, path)?;
    let mut loaded = parse(path, &text, overrides).map_err(|e| match e {
        Error::Scene { file, msg, .. } => Error::Scene { file, at: None, msg: format!("as converted: {msg}") },
        other => other,
    })?;
    loaded.scene.warnings.splice(0..0, converted.changes);
    loaded.default_output = converted.output.map(std::path::PathBuf::from);
    Ok(loaded)
}

/// Build a scene from its text; `path` names it in errors and anchors
/// relative file names.
///
/// # Errors
/// Any problem with the text or the files it names.
pub fn parse(path: &Path, text: &str, overrides: &Overrides) -> Result<Loaded> {
    let mut desc: SceneDesc = toml::from_str(text).map_err(|e| {
        let msg = e.message().trim().to_string();
        let offset = e.span().map(|s| refine_unknown_key(text, s.start, &msg).unwrap_or(s.start));
        Error::Scene { file: path.to_path_buf(), at: offset.map(|o| Location::from_offset(text, o)), msg }
    })?;
    let overridden = apply_overrides(&mut desc, overrides);
    let ctx = Ctx { file: path, text, doc: DeTable::parse(text).ok(), overridden };
    let dir = path.parent().unwrap_or(Path::new("."));
    let files: Vec<_> = referenced_files(&desc).into_iter().map(|f| dir.join(f)).collect();
    let mut loaded = build(&ctx, desc, dir)?;
    // Every referenced file was read once already: reading it again
    // cannot fail but for a race, which the hash then reports as a change.
    let mut hash = SourceHash::default();
    hash.add(text.as_bytes());
    for f in &files {
        hash.add(&std::fs::read(f).unwrap_or_default());
    }
    loaded.source_hash = hash.0;
    Ok(loaded)
}

/// The files a scene names (meshes, grids, measured materials, textures), relative
/// to its folder, in the file's order.
fn referenced_files(desc: &SceneDesc) -> Vec<&str> {
    let mut files = Vec::new();
    for m in desc.media.values() {
        if let MediumDesc::Grid { file, .. } = m {
            files.push(file.as_str());
        }
    }
    for m in desc.materials.values() {
        if let MaterialDesc::Measured { file } = m {
            files.push(file.as_str());
        }
    }
    for t in desc.textures.values() {
        files.push(t.file.as_str());
    }
    for s in &desc.shapes {
        if let ShapeDesc::Mesh { file, .. } = s {
            files.push(file.as_str());
        }
    }
    files
}

/// FNV-1a over the scene's text and files, each ended by its length (so
/// that bytes cannot move from one file to the next unseen): a stable
/// 64-bit fingerprint, the same on every machine and build.
#[derive(Debug)]
struct SourceHash(u64);

impl Default for SourceHash {
    fn default() -> Self {
        SourceHash(0xcbf2_9ce4_8422_2325)
    }
}

impl SourceHash {
    fn add(&mut self, bytes: &[u8]) {
        for &b in bytes.iter().chain(&(bytes.len() as u64).to_le_bytes()) {
            self.0 = (self.0 ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
}

/// A scene file's contents: the scene, and the settings of the integrator
/// that renders it.
#[derive(Debug)]
pub struct Loaded {
    /// The scene.
    pub scene: Scene,
    /// How the file asks for it to be rendered.
    pub settings: Settings,
    /// A fingerprint of the scene file's text and of every file it names
    /// (what partial renders must share to be merged).
    pub source_hash: u64,
    /// Where the file asks its image to be written, if it does (a pbrt
    /// Film's "filename").
    pub default_output: Option<std::path::PathBuf>,
}

fn build(ctx: &Ctx, desc: SceneDesc, dir: &Path) -> Result<Loaded> {
    let render = render_settings(ctx, &desc.render)?;
    let media = media(ctx, &desc.media, dir)?;
    let media_by_name: BTreeMap<&str, u32> =
        desc.media.keys().enumerate().map(|(i, k)| (k.as_str(), i as u32)).collect();
    let medium = match &desc.render.medium {
        Some(name) => Some(*media_by_name.get(name.as_str()).ok_or_else(|| {
            ctx.err(&[Key::Name("render"), Key::Name("medium")], format!("unknown medium \"{name}\""))
        })?),
        None => None,
    };
    let materials_by_name = materials(ctx, &desc.materials)?;
    let materials = material_list(ctx, &desc.materials, dir)?;
    let textures = texture_list(ctx, &desc.textures, dir)?;
    let material_textures = material_textures(ctx, &desc.materials, &desc.textures)?;
    if desc.shapes.is_empty() {
        return Err(ctx.err(&[], "the scene has no [[shapes]]: at least one is required"));
    }

    let mut warnings = Vec::new();
    let names = Names {
        materials: &materials_by_name,
        materials_list: &materials,
        media: &media_by_name,
        textures: &desc.textures,
    };
    let (shapes, geometry, mut lights) = shape_list(ctx, &desc.shapes, &names, dir, &mut warnings)?;
    let bounds = geometry
        .iter()
        .map(Geometry::bounds)
        .fold((Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)), crate::shape::union);

    let (background, background_light) = add_lights(ctx, &desc, &mut lights, dir)?;
    if let Some(m) = medium
        && matches!(media[m as usize], Medium::Homogeneous(_))
    {
        let leaves = if background_light.is_some() {
            Some("the background")
        } else {
            lights.iter().any(|l| matches!(l, Light::Directional { .. })).then_some("a directional light")
        };
        if let Some(what) = leaves {
            return Err(ctx.err(
                &[Key::Name("render"), Key::Name("medium")],
                format!(
                    "a homogeneous medium filling all space absorbs every ray that leaves the scene, so {what} \
                     could light nothing: enclose the scene (a closed shape whose interior is the medium) or \
                     remove {what}"
                ),
            ));
        }
    }
    let camera = camera(ctx, &desc.camera, &render.image)?;
    let photons = photon_settings(ctx, &desc.photons, bounds, render.max_depth)?;
    if !media.is_empty() && render.integrator == IntegratorKind::Photon && photons.volume + photons.volume_caustic == 0
    {
        warnings.push(format!(
            "{}: the scene has media but [photons] volume = 0: the photon integrator renders their single \
             scattering only (set volume to a photon count for the rest)",
            ctx.file.display()
        ));
    }

    let scene_radius = 0.5 * (bounds.1 - bounds.0).length();
    let lctx = LightContext { shapes: &geometry, scene_radius, scene_center: 0.5 * (bounds.0 + bounds.1) };
    let light_distribution = Discrete::new(lights.iter().map(|l| f64::from(l.selection_weight(&lctx))));
    if light_distribution.is_empty() {
        warnings.push(format!(
            "{}: the scene has no light (no shape with emission, no [[lights]], a black background): \
             the image will be black",
            ctx.file.display()
        ));
    }

    let accel = Accel::build(&geometry);
    let has_interfaces = shapes.iter().any(|sh| materials[sh.material as usize].is_interface());
    let mut scene = Scene {
        file: ctx.file.to_path_buf(),
        image: render.image,
        camera,
        materials,
        textures,
        material_textures,
        material_names: desc.materials.keys().map(|name| (name.clone(), material_location(ctx, name))).collect(),
        shapes,
        geometry,
        lights,
        background_light,
        background,
        light_distribution,
        bounds,
        warnings,
        media,
        medium_names: desc.media.keys().cloned().collect(),
        medium,
        camera_medium: medium,
        light_media: Vec::new(),
        has_interfaces,
        accel,
    };
    scene.place_media();
    // One medium per light: a two-sided emitter must face the same
    // medium from both sides.
    for (i, shape) in scene.shapes.iter().enumerate() {
        if shape.two_sided && shape.closed && shape.inside != shape.outside {
            return Err(ctx.err(
                &[Key::Name("shapes"), Key::Index(i), Key::Name("two_sided")],
                "a two-sided emitter must have the same medium inside and out",
            ));
        }
    }
    let sppm = sppm_settings(ctx, &desc.sppm, scene.bounds)?;
    let radiosity = radiosity_settings(ctx, &desc.radiosity, scene.bounds, render.sampling.seed)?;
    let settings = Settings {
        integrator: render.integrator,
        sampling: render.sampling,
        max_depth: render.max_depth,
        photons,
        sppm,
        radiosity,
    };
    Ok(Loaded { scene, settings, source_hash: 0, default_output: None })
}

/// Append the `[[lights]]` and the background light (when it is not
/// black) to `lights`; returns the background and its light's index.
fn add_lights(
    ctx: &Ctx,
    desc: &SceneDesc,
    lights: &mut Vec<Light>,
    dir: &Path,
) -> Result<(crate::color::Rgb, Option<u32>)> {
    let first = lights.len();
    for (i, ld) in desc.lights.iter().enumerate() {
        lights.push(light(ctx, i, ld, dir)?);
    }
    let background = ctx.color(&[Key::Name("render"), Key::Name("background")], desc.render.background)?;
    let maps: Vec<usize> = desc
        .lights
        .iter()
        .enumerate()
        .filter(|(_, l)| matches!(l, LightDesc::Environment { .. }))
        .map(|(i, _)| i)
        .collect();
    if let Some(&second) = maps.get(1) {
        return Err(ctx.err(&[Key::Name("lights"), Key::Index(second)], "a scene has at most one environment light"));
    }
    if let Some(&i) = maps.first() {
        if background.max_element() > 0.0 {
            return Err(ctx.err(
                &[Key::Name("render"), Key::Name("background")],
                format!("must be black when lights[{i}] is an environment (it takes the background's place)"),
            ));
        }
        return Ok((background, Some((first + i) as u32)));
    }
    let background_light = (background.max_element() > 0.0).then(|| {
        lights.push(Light::Background { radiance: background });
        (lights.len() - 1) as u32
    });
    Ok((background, background_light))
}

/// Where material `name`'s `type` key stands in the file.
fn material_location(ctx: &Ctx, name: &str) -> Option<Location> {
    let at =
        ctx.doc.as_ref().and_then(|doc| locate(doc, &[Key::Name("materials"), Key::Name(name), Key::Name("type")]));
    at.map(|o| Location::from_offset(ctx.text, o))
}

/// What shapes name: materials and media, by name.
struct Names<'a> {
    materials: &'a BTreeMap<String, u32>,
    materials_list: &'a [Material],
    media: &'a BTreeMap<&'a str, u32>,
    textures: &'a BTreeMap<String, TextureDesc>,
}

/// The shapes with their materials and interiors resolved and their
/// geometry loaded, and the area lights of the emissive ones (in shape
/// order). Which medium lies outside each is worked out later, from the
/// built scene ([`Scene::place_media`]).
fn shape_list(
    ctx: &Ctx,
    descs: &[ShapeDesc],
    names: &Names,
    dir: &Path,
    warnings: &mut Vec<String>,
) -> Result<(Vec<Shape>, Vec<Geometry>, Vec<Light>)> {
    let mut shapes = Vec::with_capacity(descs.len());
    let mut geometry = Vec::with_capacity(descs.len());
    let mut lights = Vec::new();
    for (i, sd) in descs.iter().enumerate() {
        let at = |key| [Key::Name("shapes"), Key::Index(i), Key::Name(key)];
        let (material, emission, interior) = sd.common();
        let material = *names
            .materials
            .get(material)
            .ok_or_else(|| ctx.err(&at("material"), format!("unknown material \"{material}\"")))?;
        let emission = emission.map(|e| ctx.color(&at("emission"), e)).transpose()?.filter(|e| e.max_element() > 0.0);
        if emission.is_some() && names.materials_list[material as usize].is_interface() {
            return Err(ctx.err(&at("emission"), "an interface is no surface and cannot emit"));
        }
        let light = emission.map(|e| {
            lights.push(Light::Area { shape: i as u32, emission: e, two_sided: sd.two_sided() });
            (lights.len() - 1) as u32
        });
        let g = shape_geometry(ctx, i, sd, dir, warnings)?;
        let orientation = g.closed_orientation();
        let inside = match interior {
            Some(name) => {
                let m = *names
                    .media
                    .get(name)
                    .ok_or_else(|| ctx.err(&at("interior"), format!("unknown medium \"{name}\"")))?;
                if orientation.is_none() {
                    let what = if matches!(g, Geometry::Quad(_)) { "a quad" } else { "this mesh (not watertight)" };
                    return Err(ctx.err(
                        &at("interior"),
                        format!("{what} is not closed: only spheres and closed meshes hold a medium"),
                    ));
                }
                Some(m)
            }
            None => None,
        };
        geometry.push(g);
        let normal_map = match sd.normal_map() {
            Some(t) => Some(
                names
                    .textures
                    .keys()
                    .position(|k| k == t)
                    .ok_or_else(|| ctx.err(&at("normal_map"), format!("unknown texture \"{t}\"")))?
                    as u32,
            ),
            None => None,
        };
        shapes.push(Shape {
            material,
            emission,
            two_sided: sd.two_sided() && emission.is_some(),
            normal_map,
            light,
            closed: orientation.is_some(),
            outward: orientation.unwrap_or(1.0),
            inside,
            outside: None,
        });
    }
    Ok((shapes, geometry, lights))
}

/// The media, in name order.
fn media(ctx: &Ctx, descs: &BTreeMap<String, MediumDesc>, dir: &Path) -> Result<Vec<Medium>> {
    descs
        .iter()
        .map(|(name, d)| {
            let prefix = [Key::Name("media"), Key::Name(name.as_str())];
            let at = |key| [Key::Name("media"), Key::Name(name.as_str()), Key::Name(key)];
            let phase = |g: f32| -> Result<HenyeyGreenstein> {
                let g = ctx.finite(&at("g"), g)?;
                if g.abs() >= 1.0 {
                    return Err(ctx.err(&at("g"), format!("must lie strictly between -1 and 1, not {g}")));
                }
                Ok(HenyeyGreenstein { g })
            };
            Ok(match d {
                MediumDesc::Homogeneous { sigma_a, sigma_s, g } => Medium::Homogeneous(Homogeneous {
                    sigma_a: ctx.color(&at("sigma_a"), *sigma_a)?,
                    sigma_s: ctx.color(&at("sigma_s"), *sigma_s)?,
                    phase: phase(*g)?,
                }),
                MediumDesc::Grid { file, sigma_a, sigma_s, g, scale, rotate, translate } => {
                    let path = dir.join(file);
                    let bytes = std::fs::read(&path)
                        .map_err(|e| ctx.err(&at("file"), format!("{}: cannot read ({e})", path.display())))?;
                    let grid = DensityGrid::from_vol_bytes(&bytes)
                        .map_err(|msg| ctx.err(&at("file"), format!("{}: {msg}", path.display())))?;
                    let (transform, _) = placement(ctx, &prefix, *scale, rotate.as_ref(), *translate)?;
                    Medium::Grid(Box::new(GridMedium::new(
                        grid,
                        ctx.color(&at("sigma_a"), *sigma_a)?,
                        ctx.color(&at("sigma_s"), *sigma_s)?,
                        phase(*g)?,
                        transform,
                    )))
                }
            })
        })
        .collect()
}

/// The transform of `scale`, then `rotate`, then `translate` under the
/// table at `prefix` (a mesh, a grid): the point transform and its linear
/// part.
fn placement(
    ctx: &Ctx,
    prefix: &[Key],
    scale: ScaleDesc,
    rotate: Option<&RotateDesc>,
    translate: V3,
) -> Result<(Mat4, Mat3)> {
    let at = |key| {
        let mut path = prefix.to_vec();
        path.push(Key::Name(key));
        path
    };
    let s = ctx.vec3(&at("scale"), scale.factors())?;
    if s.abs().min_element() == 0.0 {
        return Err(ctx.err(&at("scale"), "scale factors must be non-zero"));
    }
    let rot = match rotate {
        Some(r) => {
            let mut axis_at = at("rotate");
            axis_at.push(Key::Name("axis"));
            let axis = ctx.direction(&axis_at, r.axis)?;
            let deg = ctx.finite(&at("rotate"), r.degrees)?;
            Mat3::from_axis_angle(axis, deg.to_radians())
        }
        None => Mat3::IDENTITY,
    };
    let t = ctx.vec3(&at("translate"), translate)?;
    let linear = rot * Mat3::from_diagonal(s);
    Ok((Mat4::from_translation(t) * Mat4::from_mat3(linear), linear))
}

fn camera(ctx: &Ctx, c: &CameraDesc, r: &ImageSettings) -> Result<Camera> {
    let at = |key| [Key::Name("camera"), Key::Name(key)];
    let position = ctx.vec3(&at("position"), c.position)?;
    let look_at = ctx.vec3(&at("look_at"), c.look_at)?;
    let view = (look_at - position)
        .try_normalize()
        .ok_or_else(|| ctx.err(&at("look_at"), "must differ from the camera position"))?;
    let up = ctx.direction(&at("up"), c.up)?;
    if view.cross(up).length() < 1e-4 {
        return Err(ctx.err(&at("up"), "must not be parallel to the view direction"));
    }
    let fov = ctx.finite(&at("fov"), c.fov)?;
    if !(fov > 0.0 && fov < 180.0) {
        return Err(ctx.err(&at("fov"), format!("must lie strictly between 0 and 180 degrees, not {fov}")));
    }
    let aperture = ctx.finite(&at("aperture"), c.aperture)?;
    if aperture < 0.0 {
        return Err(ctx.err(&at("aperture"), format!("must be >= 0, not {aperture}")));
    }
    let focus = match c.focus_distance {
        Some(f) => ctx.positive(&at("focus_distance"), f)?,
        None => (look_at - position).length(),
    };
    let near = ctx.finite(&at("near"), c.near)?;
    if near < 0.0 {
        return Err(ctx.err(&at("near"), format!("must be >= 0, not {near}")));
    }
    let camera = Camera::new(position, look_at, up, fov, aperture, focus, r.width, r.height).with_near(near);
    let camera = if c.mirror { camera.mirrored() } else { camera };
    match c.r#type.as_deref().unwrap_or("perspective") {
        "perspective" => {
            if c.width.is_some() {
                return Err(ctx.err(&at("width"), "only an orthographic camera has a width"));
            }
            Ok(camera)
        }
        "orthographic" => {
            let Some(width) = c.width else {
                return Err(ctx.err(&at("type"), "an orthographic camera needs its view width (width = ...)"));
            };
            if aperture > 0.0 {
                return Err(ctx.err(&at("aperture"), "an orthographic camera has no lens (aperture must be 0)"));
            }
            Ok(camera.orthographic(ctx.positive(&at("width"), width)?))
        }
        other => {
            Err(ctx.err(&at("type"), format!("unknown camera type \"{other}\" (\"perspective\" or \"orthographic\")")))
        }
    }
}

/// Material indices by name (in file order of the sorted map).
fn materials(ctx: &Ctx, descs: &BTreeMap<String, MaterialDesc>) -> Result<BTreeMap<String, u32>> {
    if descs.is_empty() {
        return Err(ctx.err(&[], "the scene has no [materials.NAME]: at least one is required"));
    }
    Ok(descs.keys().enumerate().map(|(i, k)| (k.clone(), i as u32)).collect())
}

/// The materials, in the order of [`materials`]' indices.
/// The `[textures]` in name order, their images read.
fn texture_list(ctx: &Ctx, descs: &BTreeMap<String, TextureDesc>, dir: &Path) -> Result<Vec<ImageTexture>> {
    descs
        .iter()
        .map(|(name, d)| {
            let at = |key| [Key::Name("textures"), Key::Name(name.as_str()), Key::Name(key)];
            let encoding = match d.encoding.as_str() {
                "srgb" => Encoding::Srgb,
                "linear" => Encoding::Linear,
                other => match other.strip_prefix("gamma").map(|g| g.trim().parse::<f32>()) {
                    Some(Ok(g)) if g > 0.0 && g.is_finite() => Encoding::Gamma(g),
                    _ => {
                        return Err(ctx.err(
                            &at("encoding"),
                            format!("must be \"srgb\", \"linear\" or \"gamma G\" with G > 0, not \"{other}\""),
                        ));
                    }
                },
            };
            let wrap = ctx.one_of(
                &at("wrap"),
                &d.wrap,
                &[("repeat", Wrap::Repeat), ("clamp", Wrap::Clamp), ("black", Wrap::Black)],
                &[],
            )?;
            let path = dir.join(&d.file);
            let image = imagefile::read_texture(&path, encoding).map_err(|e| ctx.err(&at("file"), e.to_string()))?;
            let mut t = ImageTexture::new(image);
            t.scale = ctx.color(&at("scale"), d.scale)?;
            t.uv_scale = Vec2::new(ctx.finite(&at("uscale"), d.uscale)?, ctx.finite(&at("vscale"), d.vscale)?);
            t.uv_offset = Vec2::new(ctx.finite(&at("udelta"), d.udelta)?, ctx.finite(&at("vdelta"), d.vdelta)?);
            t.wrap = wrap;
            t.invert = d.invert;
            Ok(t)
        })
        .collect()
}

/// Each material's texture (by index into the `[textures]` in name
/// order), for the materials that have an albedo to replace.
fn material_textures(
    ctx: &Ctx,
    descs: &BTreeMap<String, MaterialDesc>,
    textures: &BTreeMap<String, TextureDesc>,
) -> Result<Vec<Option<u32>>> {
    descs
        .iter()
        .map(|(name, d)| {
            let (MaterialDesc::Diffuse { texture, .. } | MaterialDesc::CookTorrance { texture, .. }) = d else {
                return Ok(None);
            };
            let Some(t) = texture else { return Ok(None) };
            let at = [Key::Name("materials"), Key::Name(name.as_str()), Key::Name("texture")];
            let index =
                textures.keys().position(|k| k == t).ok_or_else(|| ctx.err(&at, format!("unknown texture \"{t}\"")))?;
            Ok(Some(index as u32))
        })
        .collect()
}

fn material_list(ctx: &Ctx, descs: &BTreeMap<String, MaterialDesc>, dir: &Path) -> Result<Vec<Material>> {
    descs
        .iter()
        .map(|(name, d)| {
            let at = |key| [Key::Name("materials"), Key::Name(name.as_str()), Key::Name(key)];
            Ok(match d {
                MaterialDesc::Diffuse { albedo, .. } => {
                    Material::Diffuse(Diffuse { albedo: ctx.reflectance(&at("albedo"), *albedo)? })
                }
                MaterialDesc::Mirror { reflectance } => {
                    Material::Mirror(Mirror { reflectance: ctx.reflectance(&at("reflectance"), *reflectance)? })
                }
                MaterialDesc::Conductor { eta, k, reflectance, roughness } => {
                    let (eta, k) = match (eta, k, reflectance) {
                        (Some(eta), Some(k), None) => (ctx.color(&at("eta"), *eta)?, ctx.color(&at("k"), *k)?),
                        (None, None, Some(r)) => {
                            // pbrt-v4's rule: eta 1 and the k that
                            // reflects r at normal incidence.
                            let r = ctx.reflectance(&at("reflectance"), *r)?.min(crate::color::Rgb::splat(0.9999));
                            let k = r.map(|x| 2.0 * (x / (1.0 - x)).sqrt());
                            (crate::color::Rgb::ONE, k)
                        }
                        _ => {
                            return Err(ctx.err(
                                &[Key::Name("materials"), Key::Name(name.as_str())],
                                "a conductor takes `eta` and `k`, or `reflectance`",
                            ));
                        }
                    };
                    if eta.min_element() <= 0.0 {
                        return Err(ctx.err(&at("eta"), "must be > 0 per channel"));
                    }
                    let roughness = ctx.finite(&at("roughness"), *roughness)?;
                    if roughness != 0.0 && !(1e-3..=1.0).contains(&roughness) {
                        return Err(
                            ctx.err(&at("roughness"), format!("must be 0 (smooth) or in [0.001, 1], not {roughness}"))
                        );
                    }
                    Material::Conductor(Conductor {
                        eta,
                        k,
                        dist: (roughness > 0.0).then_some(Ggx { alpha: roughness }),
                    })
                }
                MaterialDesc::Dielectric { ior, tint, fresnel, roughness } => {
                    let ior = ctx.positive(&at("ior"), *ior)?;
                    let tint = ctx.reflectance(&at("tint"), *tint)?;
                    let fresnel = ctx.one_of(
                        &at("fresnel"),
                        fresnel,
                        &[("exact", FresnelModel::Exact), ("schlick", FresnelModel::Schlick)],
                        &[],
                    )?;
                    let roughness = ctx.finite(&at("roughness"), *roughness)?;
                    // At index 1 the interface bends nothing: pbrt-v4 too
                    // takes it as smooth glass, which light passes straight.
                    if roughness == 0.0 || ior == 1.0 {
                        Material::Dielectric(Dielectric { ior, tint, fresnel })
                    } else {
                        if !(1e-3..=1.0).contains(&roughness) {
                            return Err(ctx.err(
                                &at("roughness"),
                                format!("must be 0 (smooth) or in [0.001, 1], not {roughness}"),
                            ));
                        }
                        if fresnel != FresnelModel::Exact {
                            return Err(ctx.err(&at("fresnel"), "rough glass takes the exact Fresnel reflectance only"));
                        }
                        Material::RoughDielectric(RoughDielectric { ior, tint, dist: Ggx { alpha: roughness } })
                    }
                }
                MaterialDesc::CookTorrance { albedo, specular, roughness, ior, .. } => {
                    Material::CookTorrance(CookTorrance {
                        albedo: ctx.reflectance(&at("albedo"), *albedo)?,
                        specular: ctx.reflectance(&at("specular"), *specular)?,
                        dist: Beckmann { m: ctx.roughness(&at("roughness"), *roughness)? },
                        ior: ctx.positive(&at("ior"), *ior)?,
                    })
                }
                MaterialDesc::Ward { albedo, specular, alpha_x, alpha_y, tangent } => Material::Ward(Ward {
                    albedo: ctx.reflectance(&at("albedo"), *albedo)?,
                    specular: ctx.reflectance(&at("specular"), *specular)?,
                    alpha_x: ctx.roughness(&at("alpha_x"), *alpha_x)?,
                    alpha_y: ctx.roughness(&at("alpha_y"), *alpha_y)?,
                    tangent: ctx.direction(&at("tangent"), *tangent)?,
                }),
                MaterialDesc::Measured { file } => measured(ctx, name, file, dir)?,
                MaterialDesc::Subsurface { .. } => subsurface(ctx, name, d)?,
                MaterialDesc::Interface {} => Material::Interface,
            })
        })
        .collect()
}

/// A measured material: its MERL file, read relative to the scene.
fn measured(ctx: &Ctx, name: &str, file: &str, dir: &Path) -> Result<Material> {
    let at = |key| [Key::Name("materials"), Key::Name(name), Key::Name(key)];
    let path = dir.join(file);
    let bytes =
        std::fs::read(&path).map_err(|e| ctx.err(&at("file"), format!("{}: cannot read ({e})", path.display())))?;
    let m = Measured::from_bytes(&bytes).map_err(|msg| ctx.err(&at("file"), format!("{}: {msg}", path.display())))?;
    Ok(Material::Measured(Box::new(m)))
}

/// A subsurface material: its coefficients from a preset or given, its
/// boundary and its hierarchy's error bound.
fn subsurface(ctx: &Ctx, name: &str, d: &MaterialDesc) -> Result<Material> {
    let MaterialDesc::Subsurface { preset, sigma_s_prime, sigma_a, eta, mm_per_unit, max_error } = d else {
        return Err(ctx.err(&[Key::Name("materials"), Key::Name(name)], "not a subsurface material"));
    };
    let at = |key| [Key::Name("materials"), Key::Name(name), Key::Name(key)];
    let row = match preset {
        Some(name) => Some(dipole::preset(name).ok_or_else(|| {
            let names: Vec<&str> = dipole::PRESETS.iter().map(|p| p.0).collect();
            ctx.err(&at("preset"), format!("unknown preset \"{name}\" (one of {})", names.join(", ")))
        })?),
        None => None,
    };
    let coefficient = |key: &'static str, given: Option<V3>, from_preset: Option<[f64; 3]>| match (given, from_preset) {
        (Some(v), _) => {
            let c = ctx.color(&at(key), v)?;
            if c.min_element() <= 0.0 {
                return Err(ctx.err(&at(key), format!("must be positive per channel, not {v:?}")));
            }
            Ok(c.to_array().map(f64::from))
        }
        (None, Some(p)) => Ok(p),
        (None, None) => Err(ctx.err(&at("type"), format!("a subsurface material needs a preset or {key}"))),
    };
    let s = coefficient("sigma_s_prime", *sigma_s_prime, row.map(|r| r.1))?;
    let a = coefficient("sigma_a", *sigma_a, row.map(|r| r.2))?;
    let eta = ctx.finite(&at("eta"), *eta)?;
    if eta <= 1.0 {
        return Err(ctx.err(&at("eta"), format!("must exceed 1 (a denser medium inside), not {eta}")));
    }
    let mm = ctx.positive(&at("mm_per_unit"), *mm_per_unit)?;
    let max_error = ctx.positive(&at("max_error"), *max_error)?;
    let dipole = DipoleRgb::new(s, a, f64::from(eta), f64::from(mm)).map_err(|msg| ctx.err(&at("type"), msg))?;
    Ok(Material::Subsurface(Box::new(Subsurface { dipole, eta, max_error })))
}

fn shape_geometry(ctx: &Ctx, i: usize, sd: &ShapeDesc, dir: &Path, warnings: &mut Vec<String>) -> Result<Geometry> {
    let at = |key| [Key::Name("shapes"), Key::Index(i), Key::Name(key)];
    Ok(match sd {
        ShapeDesc::Sphere { center, radius, .. } => {
            let center = ctx.dvec3(&at("center"), *center)?;
            let radius = ctx.positive64(&at("radius"), *radius)?;
            Geometry::Sphere(Sphere::new(center, radius))
        }
        ShapeDesc::Quad { origin, edge_u, edge_v, .. } => {
            let o = ctx.vec3(&at("origin"), *origin)?;
            let u = ctx.vec3(&at("edge_u"), *edge_u)?;
            let v = ctx.vec3(&at("edge_v"), *edge_v)?;
            Geometry::Quad(Quad::new(o, u, v).ok_or_else(|| {
                ctx.err(
                    &[Key::Name("shapes"), Key::Index(i)],
                    "quad has zero area (edge_u and edge_v are parallel or zero)",
                )
            })?)
        }
        ShapeDesc::Mesh { file, scale, rotate, translate, transform, flip, .. } => {
            let (m, linear) =
                placement(ctx, &[Key::Name("shapes"), Key::Index(i)], *scale, rotate.as_ref(), *translate)?;
            let (m, linear) = general(ctx, &at("transform"), transform.as_ref(), m, linear)?;
            let path = dir.join(file);
            let is_ply = path.extension().is_some_and(|e| e.eq_ignore_ascii_case("ply"));
            let (mut mesh, bad) = if is_ply {
                let (mesh, bad, fanned) = super::ply::load_ply(&path, m, linear)
                    .map_err(|msg| ctx.err(&at("file"), format!("{}: {msg}", path.display())))?;
                if fanned > 0 {
                    warnings.push(format!(
                        "{}: {fanned} faces of more than four vertices, cut into triangles fanned from their first",
                        path.display()
                    ));
                }
                (mesh, bad)
            } else {
                load_obj(&path, m, linear).map_err(|msg| ctx.err(&at("file"), format!("{}: {msg}", path.display())))?
            };
            if bad > 0 {
                warnings.push(format!(
                    "{}: {bad} vertex normals cannot be normalised; each is replaced by the mean of its faces' normals",
                    path.display()
                ));
            }
            if *flip {
                mesh.flip();
            }
            Geometry::Mesh(mesh)
        }
        ShapeDesc::Triangles { positions, indices, normals, uvs, subdivision, transform, .. } => {
            let (m, linear) = general(ctx, &at("transform"), transform.as_ref(), Mat4::IDENTITY, Mat3::IDENTITY)?;
            if indices.len() % 3 != 0 {
                return Err(ctx.err(&at("indices"), format!("{} indices are not whole triangles", indices.len())));
            }
            let normals = normals.as_deref().unwrap_or_default();
            if !normals.is_empty() && normals.len() != positions.len() {
                return Err(ctx.err(
                    &at("normals"),
                    format!("{} normals for {} positions (one each, or none)", normals.len(), positions.len()),
                ));
            }
            let uvs = uvs.as_deref().unwrap_or_default();
            if !uvs.is_empty() && uvs.len() != positions.len() {
                return Err(ctx.err(
                    &at("uvs"),
                    format!("{} texture coordinates for {} positions (one each, or none)", uvs.len(), positions.len()),
                ));
            }
            let parts = MeshParts {
                positions: positions.iter().map(|&p| Vec3::from(p)).collect(),
                normals: normals.iter().map(|&n| Vec3::from(n)).collect(),
                triangles: indices.chunks_exact(3).map(|t| [t[0], t[1], t[2]]).collect(),
                uvs: uvs.iter().map(|&uv| Vec2::from(uv)).collect(),
            };
            let parts = match subdivision {
                Some(levels) => {
                    if !parts.normals.is_empty() || !parts.uvs.is_empty() {
                        warnings.push(format!(
                            "shapes[{i}]: a subdivision surface has its own normals and no texture coordinates \
                             (the ones given are not used)"
                        ));
                    }
                    subdivision::loop_subdivide(&parts, *levels).map_err(|msg| ctx.err(&at("subdivision"), msg))?
                }
                None => parts,
            };
            let (mesh, bad) = mesh::place(parts, m, linear).map_err(|msg| ctx.err(&at("indices"), msg))?;
            if bad > 0 {
                warnings.push(format!(
                    "shapes[{i}]: {bad} vertex normals cannot be normalised; each is replaced by the mean of its faces' normals"
                ));
            }
            Geometry::Mesh(mesh)
        }
    })
}

/// `placed` (and its linear part) followed by the general `transform`, if
/// any (row by row; the last row must be 0 0 0 1 and the rest invertible).
fn general(ctx: &Ctx, at: &[Key], transform: Option<&Matrix>, placed: Mat4, linear: Mat3) -> Result<(Mat4, Mat3)> {
    let Some(rows) = transform else { return Ok((placed, linear)) };
    if rows.iter().flatten().any(|v| !v.is_finite()) {
        return Err(ctx.err(at, "every element must be a finite number"));
    }
    if rows[3] != [0.0, 0.0, 0.0, 1.0] {
        return Err(ctx.err(at, "the last row must be [0, 0, 0, 1] (no projective transforms)"));
    }
    let m = Mat4::from_cols_array_2d(rows).transpose();
    let l = Mat3::from_mat4(m);
    // Singular relative to the columns' own lengths (a tiny but even
    // scale is fine).
    if l.determinant().abs() <= 1e-6 * l.x_axis.length() * l.y_axis.length() * l.z_axis.length() {
        return Err(ctx.err(at, "the matrix is singular (it flattens the shape)"));
    }
    Ok((m * placed, l * linear))
}

fn light(ctx: &Ctx, i: usize, ld: &LightDesc, dir: &Path) -> Result<Light> {
    let at = |key| [Key::Name("lights"), Key::Index(i), Key::Name(key)];
    Ok(match ld {
        LightDesc::Point { position, intensity } => Light::Point {
            position: ctx.vec3(&at("position"), *position)?,
            intensity: ctx.color(&at("intensity"), *intensity)?,
        },
        LightDesc::Spot { position, look_at, intensity, cone_angle, falloff_start } => {
            let p = ctx.vec3(&at("position"), *position)?;
            let axis = (ctx.vec3(&at("look_at"), *look_at)? - p)
                .try_normalize()
                .ok_or_else(|| ctx.err(&at("look_at"), "must differ from the light position"))?;
            let cone = ctx.finite(&at("cone_angle"), *cone_angle)?;
            if !(cone > 0.0 && cone <= 180.0) {
                return Err(ctx.err(&at("cone_angle"), format!("must lie in (0, 180] degrees, not {cone}")));
            }
            let start = ctx.finite(&at("falloff_start"), *falloff_start)?;
            if !(0.0..=cone).contains(&start) {
                return Err(
                    ctx.err(&at("falloff_start"), format!("must lie in [0, cone_angle = {cone}] degrees, not {start}"))
                );
            }
            Light::Spot {
                position: p,
                axis,
                intensity: ctx.color(&at("intensity"), *intensity)?,
                cos_total: cone.to_radians().cos(),
                cos_start: start.to_radians().cos(),
            }
        }
        LightDesc::Directional { direction, irradiance } => Light::Directional {
            dir: ctx.direction(&at("direction"), *direction)?,
            irradiance: ctx.color(&at("irradiance"), *irradiance)?,
        },
        LightDesc::Environment { file, layout, scale, illuminance, rotate, transform } => {
            environment_light(ctx, i, (file, layout, *scale, *illuminance), rotate.as_ref(), transform.as_ref(), dir)?
        }
    })
}

/// An environment light: the image read, scaled (to an illuminance when
/// one is asked for), and its frame placed by a rotation or mirror.
fn environment_light(
    ctx: &Ctx,
    i: usize,
    (file, layout, scale, illuminance): (&str, &str, V3, Option<f32>),
    rotate: Option<&RotateDesc>,
    transform: Option<&Matrix>,
    dir: &Path,
) -> Result<Light> {
    let prefix = [Key::Name("lights"), Key::Index(i)];
    let at = |key| [Key::Name("lights"), Key::Index(i), Key::Name(key)];
    let layout =
        ctx.one_of(&at("layout"), layout, &[("equal-area", Layout::EqualArea), ("lat-long", Layout::LatLong)], &[])?;
    let path = dir.join(file);
    let mut image = imagefile::read(&path).map_err(|e| ctx.err(&at("file"), e.to_string()))?;
    if let Some(k) = image.pixels.iter().position(|p| !p.is_finite()) {
        let w = image.width as usize;
        return Err(ctx.err(&at("file"), format!("{}: pixel ({}, {}) is not finite", path.display(), k % w, k / w)));
    }
    let (_, linear) = placement(ctx, &prefix, ScaleDesc::default(), rotate, [0.0; 3])?;
    let (_, linear) = general(ctx, &at("transform"), transform, Mat4::from_mat3(linear), linear)?;
    // A rotation or mirror, up to one overall scale (pbrt files often
    // carry one): solid angles stay as they are.
    let s = linear.determinant().abs().cbrt();
    let to_world = linear * (1.0 / s);
    if (to_world.transpose() * to_world - Mat3::IDENTITY).to_cols_array().iter().any(|e| e.abs() > 1e-3) {
        return Err(ctx.err(&at("transform"), "must be a rotation or a mirror (it would stretch the map's directions)"));
    }
    let mut scale = ctx.color(&at("scale"), scale)?;
    for p in &mut image.pixels {
        *p = p.max(crate::color::Rgb::ZERO);
    }
    // The illuminance is the image's own (before `scale`), as pbrt-v4
    // measures it: the two multiply.
    if let Some(e) = illuminance {
        let e = ctx.positive(&at("illuminance"), e)?;
        let up = environment::upper_illuminance(&image, layout);
        if up <= 0.0 {
            return Err(ctx.err(&at("illuminance"), "the map's upper half is black: no scale reaches it"));
        }
        scale *= e / up;
    }
    for p in &mut image.pixels {
        *p *= scale;
    }
    if image.pixels.iter().any(|p| !p.is_finite()) {
        return Err(ctx.err(&at("scale"), "the scaled map has radiance too large to represent"));
    }
    let map = EnvironmentMap::new(image, layout, to_world)
        .map_err(|e| ctx.err(&at("file"), format!("{}: {e}", path.display())))?;
    Ok(Light::Environment(std::sync::Arc::new(map)))
}

//! pbrt-v4 directives into this renderer's scene description: the
//! graphics state (transform, orientation, material, area light, media,
//! `Attribute` defaults) pushed and popped by `AttributeBegin` /
//! `AttributeEnd`, named coordinate systems, named materials, media and
//! constant textures, object instances flattened, and each camera, light,
//! shape and material mapped to its equivalent here with pbrt-v4's
//! radiometric conventions (see `spectrum.rs`, and the scale and power
//! rules beside each light). What has no equivalent is refused with its
//! location, or, when reading leniently, replaced by a stated substitute
//! and listed in [`Converted::changes`].

use super::params::Params;
use super::parser::{Arg, Directive, Loc, Param, one_line};
use super::quadric;
use super::spectrum::{self, Kind, Spectrum};
use super::transform;
use crate::error::Result;
use crate::scene::desc::{
    CameraDesc, LightDesc, MaterialDesc, MaxDepthDesc, MediumDesc, PhotonsDesc, RadiosityDesc, RenderDesc, ScaleDesc,
    SceneDesc, ShapeDesc, SppmDesc, TextureDesc, V3,
};
use crate::scene::mesh::MeshParts;
use crate::scene::subdivision::{MAX_LEVELS, loop_subdivide};
use glam::{DMat3, DMat4, DVec3};
use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};

/// A pbrt scene converted.
#[derive(Debug, Clone)]
pub struct Converted {
    /// The scene, as a TOML scene file would describe it.
    pub desc: SceneDesc,
    /// What the conversion approximated, substituted or left out, one line
    /// each (empty when it is exact).
    pub changes: Vec<String>,
    /// The Film's "filename", if it names one.
    pub output: Option<String>,
}

/// An area light as `AreaLightSource "diffuse"` left it.
#[derive(Debug, Clone)]
struct AreaLight {
    /// Radiance, `scale` applied (linear sRGB).
    l: DVec3,
    /// pbrt's `power`, if given (W).
    power: Option<f64>,
    /// Whether both sides emit.
    two_sided: bool,
    /// Where it was declared.
    loc: Loc,
}

/// The graphics state `AttributeBegin` saves.
#[derive(Debug, Clone)]
struct State {
    ctm: DMat4,
    reverse: bool,
    /// Our name of the current material.
    material: String,
    area: Option<AreaLight>,
    inside: String,
    outside: String,
    /// `Attribute` defaults, by kind ("shape", "light", ...).
    defaults: BTreeMap<String, Vec<Param>>,
    /// While `ActiveTransform EndTime` holds, transforms change nothing
    /// (the start transform is the one rendered).
    end_time_only: bool,
}

/// A shape inside `ObjectBegin`, kept to be placed by each instance.
#[derive(Debug, Clone)]
struct Stored {
    directive: Directive,
    state: State,
}

/// What `Camera`, `Film`, `Sampler`, `Integrator` and `PixelFilter` said.
#[derive(Debug, Default)]
struct Options {
    camera: Option<Directive>,
    camera_ctm: DMat4,
    camera_medium: String,
    film: Option<Directive>,
    sampler: Option<Directive>,
    integrator: Option<Directive>,
    filter: Option<Directive>,
}

struct Converter {
    /// The top-level file's folder: file names in the description are
    /// relative to it.
    root: PathBuf,
    lenient: bool,
    changes: Vec<String>,
    /// Kinds of things already listed as changed (each listed once).
    listed: BTreeMap<String, usize>,
    state: State,
    stack: Vec<(State, Loc, Nest)>,
    named_cs: HashMap<String, DMat4>,
    options: Options,
    in_world: bool,
    materials: BTreeMap<String, MaterialDesc>,
    /// pbrt material names to ours.
    named_materials: HashMap<String, String>,
    /// Every MakeNamedMaterial by name (the first of each), for a
    /// NamedMaterial that comes before its definition.
    later_materials: HashMap<String, Directive>,
    /// Names converted at such a NamedMaterial, whose definition is then
    /// passed over.
    made_early: std::collections::HashSet<String>,
    /// Our materials' normal maps (our texture names).
    material_normal_maps: HashMap<String, String>,
    /// Where the last constant infinite light was given.
    background_loc: Option<Loc>,
    /// Our image textures, by our name.
    textures: BTreeMap<String, TextureDesc>,
    /// pbrt's image textures (spectrum "imagemap", and "scale" of one by
    /// a constant) by pbrt's name: ours.
    image_textures: HashMap<String, String>,
    /// Constant spectrum textures (linear sRGB) and float textures.
    spectrum_textures: HashMap<String, DVec3>,
    float_textures: HashMap<String, f64>,
    media: BTreeMap<String, MediumDesc>,
    shapes: Vec<ShapeDesc>,
    lights: Vec<LightDesc>,
    background: DVec3,
    objects: HashMap<String, Vec<Stored>>,
    /// The object being defined, and its shapes so far.
    defining: Option<(String, Vec<Stored>)>,
    /// pbrt's medium names to ours (`None`: left out, as vacuum).
    medium_names: HashMap<String, Option<String>>,
    /// `Option "seed"`.
    seed: Option<u64>,
}

/// What an entry of the attribute stack was opened by.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Nest {
    Attribute,
    Object,
}

/// The default material: pbrt's `diffuse` of reflectance 0.5.
const DEFAULT_MATERIAL: &str = "default";

/// Convert `directives`, read from a file in the folder `root`.
///
/// # Errors
/// Anything without an equivalent here (unless `lenient`), a malformed
/// value, or a state error (an `AttributeEnd` without its `Begin`),
/// located.
pub fn convert(directives: &[Directive], root: &Path, lenient: bool) -> Result<Converted> {
    let state = State {
        ctm: DMat4::IDENTITY,
        reverse: false,
        material: DEFAULT_MATERIAL.into(),
        area: None,
        inside: String::new(),
        outside: String::new(),
        defaults: BTreeMap::new(),
        end_time_only: false,
    };
    let mut c = Converter {
        root: root.to_path_buf(),
        lenient,
        changes: Vec::new(),
        listed: BTreeMap::new(),
        state,
        stack: Vec::new(),
        named_cs: HashMap::new(),
        options: Options { camera_ctm: DMat4::IDENTITY, ..Options::default() },
        in_world: false,
        materials: BTreeMap::new(),
        named_materials: HashMap::new(),
        later_materials: HashMap::new(),
        made_early: std::collections::HashSet::new(),
        background_loc: None,
        material_normal_maps: HashMap::new(),
        textures: BTreeMap::new(),
        image_textures: HashMap::new(),
        spectrum_textures: HashMap::new(),
        float_textures: HashMap::new(),
        media: BTreeMap::new(),
        shapes: Vec::new(),
        lights: Vec::new(),
        background: DVec3::ZERO,
        objects: HashMap::new(),
        defining: None,
        medium_names: HashMap::new(),
        seed: None,
    };
    c.materials.insert(DEFAULT_MATERIAL.into(), MaterialDesc::Diffuse { albedo: [0.5; 3], texture: None });
    for d in directives.iter().filter(|d| d.name == "MakeNamedMaterial") {
        c.later_materials.entry(str_arg(d, 0).to_string()).or_insert_with(|| d.clone());
    }
    for d in directives {
        c.directive(d)?;
    }
    if let Some((_, begin, nest)) = c.stack.last() {
        let what = if *nest == Nest::Object { "ObjectBegin" } else { "AttributeBegin" };
        return Err(begin.err(format!("this {what} is never closed")));
    }
    c.finish()
}

fn str_arg(d: &Directive, i: usize) -> &str {
    match d.args.get(i) {
        Some(Arg::Str(s)) => s,
        _ => "",
    }
}

fn numbers<const N: usize>(d: &Directive) -> [f64; N] {
    let mut out = [0.0; N];
    for (o, a) in out.iter_mut().zip(&d.args) {
        if let Arg::Number(x) = a {
            *o = *x;
        }
    }
    out
}

fn v3(v: DVec3) -> V3 {
    [v.x as f32, v.y as f32, v.z as f32]
}

/// A triangle mesh as a pbrt shape gives it, in its object space.
struct TriangleSource {
    /// Points.
    pts: Vec<DVec3>,
    /// Three per triangle.
    indices: Vec<i64>,
    /// One per point, if given.
    normals: Option<Vec<DVec3>>,
    /// Texture coordinates, one per point, if given.
    uvs: Option<Vec<[f64; 2]>>,
    /// Loop subdivision levels, for "loopsubdiv".
    subdivision: Option<u32>,
}

impl TriangleSource {
    fn plain(pts: Vec<DVec3>, indices: Vec<i64>, normals: Option<Vec<DVec3>>) -> Self {
        TriangleSource { pts, indices, normals, uvs: None, subdivision: None }
    }
}

/// Whether a shape of the state with `emission` emits from both sides.
fn two_sided(state: &State, emission: Option<V3>) -> bool {
    emission.is_some() && state.area.as_ref().is_some_and(|a| a.two_sided)
}

/// Linear sRGB of a light's spectrum, normalised as pbrt-v4's lights do
/// before their scale: rgb as given, anything else to luminance 1.
fn illuminant_rgb(s: &Spectrum, loc: &Loc, what: &str) -> Result<DVec3> {
    Ok(match s {
        Spectrum::Rgb(rgb) => *rgb,
        Spectrum::Blackbody(t) => spectrum::blackbody_rgb(*t),
        // A flat spectrum is the equal-energy white, of luminance 1.
        Spectrum::Constant(_) => {
            let rgb = spectrum::samples_rgb(&[(360.0, 1.0), (830.0, 1.0)], Kind::Illuminant);
            rgb / (0.212_672_9 * rgb.x + 0.715_152_2 * rgb.y + 0.072_175 * rgb.z)
        }
        Spectrum::Samples(samples) => {
            let rgb = spectrum::samples_rgb(samples, Kind::Illuminant);
            let y = 0.2126 * rgb.x + 0.7152 * rgb.y + 0.0722 * rgb.z;
            if y > 0.0 { rgb / y } else { DVec3::ZERO }
        }
        // The colour space's own white; illuminant A is by definition a
        // blackbody at 2856 K.
        Spectrum::Named(name) if name == "stdillum-D65" => DVec3::ONE,
        Spectrum::Named(name) if name == "stdillum-A" => spectrum::blackbody_rgb(2856.0),
        Spectrum::Named(name) => {
            return Err(
                loc.err(format!("{what}: the illuminant {name:?} is not known here (stdillum-D65, stdillum-A)"))
            );
        }
        Spectrum::Texture(_) => return Err(loc.err(format!("{what}: a light's spectrum cannot be a texture"))),
    })
}

impl Converter {
    /// A file named `rel` in the file of `loc`, found as pbrt finds it,
    /// as the description names it (relative to the top-level folder).
    fn file_ref(&self, loc: &Loc, rel: &str) -> String {
        let here = loc.file.parent().unwrap_or(Path::new("."));
        let found = super::parser::resolve(rel, here, &self.root);
        let base = super::absolute(if self.root.as_os_str().is_empty() { Path::new(".") } else { &self.root });
        super::relative(&super::absolute(&found), &base).to_string_lossy().into_owned()
    }

    /// A spectrum parameter, with a file name read as its samples: pbrt
    /// takes a spectrum's string as one of its built-in names ("metal-Au-eta"),
    /// or else as a file of wavelength-value pairs.
    fn spectrum<'a>(&self, p: &Params<'a>, name: &str) -> Result<Option<(Spectrum, &'a Loc)>> {
        let Some((s, loc)) = p.spectrum(name)? else { return Ok(None) };
        let Spectrum::Named(n) = &s else { return Ok(Some((s, loc))) };
        if !n.contains('.') && !n.contains('/') {
            return Ok(Some((s, loc)));
        }
        let here = loc.file.parent().unwrap_or(Path::new("."));
        let path = super::parser::resolve(n, here, &self.root);
        let text = std::fs::read_to_string(&path).map_err(|e| {
            loc.err(format!("{}: parameter \"{name}\": cannot read the spectrum file {} ({e})", p.what, path.display()))
        })?;
        let pairs = spectrum::parse_spd(&text)
            .map_err(|e| loc.err(format!("{}: parameter \"{name}\": {}: {e}", p.what, path.display())))?;
        Ok(Some((Spectrum::Samples(pairs), loc)))
    }

    /// Refuse `msg` at `loc`, or (lenient) list it under `kind` once and go on.
    fn unsupported(&mut self, loc: &Loc, kind: &str, msg: String) -> Result<()> {
        if !self.lenient {
            return Err(loc.err(format!("{msg} (--lenient renders without it)")));
        }
        let n = self.listed.entry(kind.to_string()).or_insert(0);
        *n += 1;
        if *n == 1 {
            self.changes.push(one_line(&format!("{}:{}:{}: {msg}", loc.file.display(), loc.at.line, loc.at.col)));
        }
        Ok(())
    }

    /// List an approximation that is always made (not an error).
    fn approximate(&mut self, kind: &str, loc: &Loc, msg: String) {
        let n = self.listed.entry(kind.to_string()).or_insert(0);
        *n += 1;
        if *n == 1 {
            self.changes.push(one_line(&format!("{}:{}:{}: {msg}", loc.file.display(), loc.at.line, loc.at.col)));
        }
    }

    /// Report the parameters `p` did not read.
    fn unused(&mut self, p: &Params) -> Result<()> {
        for param in p.unused() {
            let msg = format!("{}: parameter \"{} {}\" is not supported", p.what, param.ty, param.name);
            self.unsupported(&param.loc, &format!("{} {}", p.what, param.name), msg)?;
        }
        Ok(())
    }

    /// The `Attribute` defaults for things of `kind`.
    fn defaults(&self, kind: &str) -> Vec<Param> {
        self.state.defaults.get(kind).cloned().unwrap_or_default()
    }

    fn world_only(&self, d: &Directive) -> Result<()> {
        if self.in_world { Ok(()) } else { Err(d.loc.err(format!("{} before WorldBegin", d.name))) }
    }

    fn options_only(&self, d: &Directive) -> Result<()> {
        if self.in_world {
            Err(d.loc.err(format!("{} after WorldBegin (it belongs before it)", d.name)))
        } else {
            Ok(())
        }
    }

    fn concat(&mut self, m: DMat4) {
        if !self.state.end_time_only {
            self.state.ctm *= m;
        }
    }

    fn directive(&mut self, d: &Directive) -> Result<()> {
        match d.name.as_str() {
            "Identity" if !self.state.end_time_only => self.state.ctm = DMat4::IDENTITY,
            "Identity" => {}
            "Translate" => self.concat(transform::translate(DVec3::from(numbers::<3>(d)))),
            "Scale" => self.concat(transform::scale(DVec3::from(numbers::<3>(d)))),
            "Rotate" => {
                let [deg, x, y, z] = numbers::<4>(d);
                let m =
                    transform::rotate(deg, DVec3::new(x, y, z)).ok_or_else(|| d.loc.err("Rotate: the axis is zero"))?;
                self.concat(m);
            }
            "LookAt" => {
                let n = numbers::<9>(d);
                let m = transform::look_at(
                    DVec3::new(n[0], n[1], n[2]),
                    DVec3::new(n[3], n[4], n[5]),
                    DVec3::new(n[6], n[7], n[8]),
                )
                .ok_or_else(|| d.loc.err("LookAt: the eye is the point looked at, or up is along the view"))?;
                self.concat(m);
            }
            "Transform" | "ConcatTransform" => {
                let m = transform::from_numbers(&numbers::<16>(d));
                if m.determinant() == 0.0 {
                    return Err(d.loc.err(format!("{}: the matrix is singular", d.name)));
                }
                if d.name == "Transform" {
                    if !self.state.end_time_only {
                        self.state.ctm = m;
                    }
                } else {
                    self.concat(m);
                }
            }
            "CoordinateSystem" => {
                self.named_cs.insert(str_arg(d, 0).to_string(), self.state.ctm);
            }
            "CoordSysTransform" => {
                let name = str_arg(d, 0);
                match self.named_cs.get(name) {
                    Some(m) => self.state.ctm = *m,
                    None => return Err(d.loc.err(format!("CoordSysTransform: no coordinate system \"{name}\""))),
                }
            }
            "TransformTimes" | "ActiveTransform" => {
                // Motion: the start transform is the one kept.
                let word = str_arg(d, 0);
                if d.name == "ActiveTransform" && !["StartTime", "EndTime", "All"].contains(&word) {
                    return Err(d.loc.err(format!("ActiveTransform {word}: StartTime, EndTime or All")));
                }
                self.state.end_time_only = word == "EndTime";
                let msg = format!("{}: motion blur is not rendered (the start transform is used)", d.name);
                self.unsupported(&d.loc, "motion", msg)?;
            }
            "ReverseOrientation" => self.state.reverse = !self.state.reverse,
            "AttributeBegin" | "TransformBegin" => {
                self.stack.push((self.state.clone(), d.loc.clone(), Nest::Attribute))
            }
            "AttributeEnd" | "TransformEnd" => match self.stack.pop() {
                Some((state, _, Nest::Attribute)) => self.state = state,
                Some((_, begin, Nest::Object)) => {
                    return Err(d.loc.err(format!(
                        "{} closes the ObjectBegin at line {} (an ObjectEnd is missing)",
                        d.name, begin.at.line
                    )));
                }
                None => return Err(d.loc.err(format!("{} without its {}", d.name, d.name.replace("End", "Begin")))),
            },
            "Attribute" => {
                let target = str_arg(d, 0);
                if !["shape", "light", "material", "medium", "texture"].contains(&target) {
                    return Err(d.loc.err(format!(
                        "Attribute \"{target}\": the target is \"shape\", \"light\", \"material\", \"medium\" or \"texture\""
                    )));
                }
                let list = self.state.defaults.entry(target.to_string()).or_default();
                list.retain(|p| !d.params.iter().any(|q| q.name == p.name));
                list.extend(d.params.iter().cloned());
            }
            "Option" => {
                // "name" or "type name", then its value.
                let name = str_arg(d, 0).split_whitespace().last().unwrap_or_default().to_string();
                let value = str_arg(d, 1).to_string();
                if name == "seed" {
                    self.seed = Some(
                        value.parse().map_err(|_| d.loc.err(format!("Option \"seed\": {value:?} is not a seed")))?,
                    );
                } else {
                    let msg = format!("Option {name:?} is not applied");
                    self.unsupported(&d.loc, &format!("Option {name}"), msg)?;
                }
            }
            "ColorSpace" => {
                let name = str_arg(d, 0);
                if !name.eq_ignore_ascii_case("srgb") {
                    self.unsupported(
                        &d.loc,
                        "ColorSpace",
                        format!("ColorSpace \"{name}\": rgb values are read as sRGB"),
                    )?;
                }
            }
            "Camera" => {
                self.options_only(d)?;
                self.options.camera = Some(d.clone());
                self.options.camera_ctm = self.state.ctm;
                self.options.camera_medium = self.state.outside.clone();
                self.named_cs.insert("camera".into(), self.state.ctm.inverse());
            }
            "Film" => {
                self.options_only(d)?;
                self.options.film = Some(d.clone());
            }
            "Sampler" => {
                self.options_only(d)?;
                self.options.sampler = Some(d.clone());
            }
            "Integrator" => {
                self.options_only(d)?;
                self.options.integrator = Some(d.clone());
            }
            "PixelFilter" => {
                self.options_only(d)?;
                self.options.filter = Some(d.clone());
            }
            "Accelerator" => self.options_only(d)?,
            "WorldBegin" => {
                self.options_only(d)?;
                self.in_world = true;
                self.state.ctm = DMat4::IDENTITY;
                self.state.end_time_only = false;
                self.named_cs.insert("world".into(), DMat4::IDENTITY);
            }
            "WorldEnd" => {}
            "MakeNamedMaterial" => {
                let name = str_arg(d, 0).to_string();
                // Converted already where a NamedMaterial used it first.
                if self.made_early.remove(&name) {
                    return Ok(());
                }
                if self.named_materials.contains_key(&name) {
                    return Err(d.loc.err(format!("MakeNamedMaterial: \"{name}\" is defined twice")));
                }
                let defaults = self.defaults("material");
                let p = Params::new(format!("MakeNamedMaterial \"{name}\""), d.loc.clone(), &d.params, &defaults);
                if !p.has("type") {
                    return Err(d.loc.err(format!("MakeNamedMaterial \"{name}\": no \"string type\"")));
                }
                let ty = p.string("type", "")?;
                let ours = self.material(&ty, &p, Some(&name))?;
                self.unused(&p)?;
                self.named_materials.insert(name, ours);
            }
            "Material" => {
                let ty = str_arg(d, 0).to_string();
                let defaults = self.defaults("material");
                let p = Params::new(format!("Material \"{ty}\""), d.loc.clone(), &d.params, &defaults);
                let ours = self.material(&ty, &p, None)?;
                self.unused(&p)?;
                self.state.material = ours;
            }
            "NamedMaterial" => {
                let name = str_arg(d, 0);
                if !self.named_materials.contains_key(name)
                    && let Some(later) = self.later_materials.remove(name)
                {
                    // pbrt-v4 makes its named materials after reading the
                    // whole file, so one may be used before it is defined:
                    // it is converted here, with the textures defined so far.
                    self.directive(&later)?;
                    self.made_early.insert(name.to_string());
                }
                match self.named_materials.get(name) {
                    Some(ours) => self.state.material = ours.clone(),
                    None => {
                        return Err(d.loc.err(format!("NamedMaterial: no material \"{name}\" (MakeNamedMaterial)")));
                    }
                }
            }
            "Texture" => self.texture(d)?,
            "MakeNamedMedium" => self.medium(d)?,
            "MediumInterface" => {
                let inside = str_arg(d, 0).to_string();
                let outside = if d.args.len() > 1 { str_arg(d, 1).to_string() } else { inside.clone() };
                let ours = |m: &str| -> Result<String> {
                    if m.is_empty() {
                        return Ok(String::new());
                    }
                    match self.medium_names.get(m) {
                        Some(name) => Ok(name.clone().unwrap_or_default()),
                        None => Err(d.loc.err(format!("MediumInterface: no medium {m:?} (MakeNamedMedium)"))),
                    }
                };
                self.state.inside = ours(&inside)?;
                self.state.outside = ours(&outside)?;
            }
            "LightSource" => {
                self.world_only(d)?;
                self.light(d)?;
            }
            "AreaLightSource" => {
                self.world_only(d)?;
                self.area_light(d)?;
            }
            "Shape" => {
                self.world_only(d)?;
                if self.defining.is_some() {
                    let mut state = self.state.clone();
                    if let Some(area) = state.area.take() {
                        // As pbrt-v4: no area lights in instanced objects.
                        self.approximate(
                            "instanced emitter",
                            &area.loc,
                            "AreaLightSource inside ObjectBegin: instances do not emit (as in pbrt-v4)".into(),
                        );
                    }
                    if let Some((_, shapes)) = &mut self.defining {
                        shapes.push(Stored { directive: d.clone(), state });
                    }
                } else {
                    let state = self.state.clone();
                    self.shape(d, &state)?;
                }
            }
            "ObjectBegin" => {
                self.world_only(d)?;
                if self.defining.is_some() {
                    return Err(d.loc.err("ObjectBegin inside another ObjectBegin"));
                }
                let name = str_arg(d, 0).to_string();
                if self.objects.contains_key(&name) {
                    return Err(d.loc.err(format!("ObjectBegin: \"{name}\" is defined twice")));
                }
                self.stack.push((self.state.clone(), d.loc.clone(), Nest::Object));
                self.defining = Some((name, Vec::new()));
            }
            "ObjectEnd" => {
                if self.stack.last().is_some_and(|e| e.2 == Nest::Attribute) {
                    return Err(d
                        .loc
                        .err("ObjectEnd inside an AttributeBegin of its object (an AttributeEnd is missing)"));
                }
                let Some((name, shapes)) = self.defining.take() else {
                    return Err(d.loc.err("ObjectEnd without its ObjectBegin"));
                };
                self.objects.insert(name, shapes);
                if let Some((state, _, _)) = self.stack.pop() {
                    self.state = state;
                }
            }
            "ObjectInstance" => {
                self.world_only(d)?;
                if self.defining.is_some() {
                    return Err(d.loc.err("ObjectInstance inside ObjectBegin"));
                }
                let name = str_arg(d, 0);
                let Some(shapes) = self.objects.get(name).cloned() else {
                    return Err(d.loc.err(format!("ObjectInstance: no object \"{name}\" (ObjectBegin)")));
                };
                for s in shapes {
                    let state = State { ctm: self.state.ctm * s.state.ctm, ..s.state };
                    self.shape(&s.directive, &state)?;
                }
            }
            other => return Err(d.loc.err(format!("unknown directive \"{other}\""))),
        }
        Ok(())
    }

    /// A reflectance parameter: rgb, a spectrum, a constant, or a
    /// constant texture, as linear sRGB; `default` when absent.
    fn reflectance(&mut self, p: &Params, name: &str, default: DVec3) -> Result<DVec3> {
        let Some((s, loc)) = self.spectrum(p, name)? else { return Ok(default) };
        Ok(match s {
            Spectrum::Rgb(rgb) => rgb,
            Spectrum::Constant(x) => DVec3::splat(x),
            Spectrum::Samples(samples) => spectrum::samples_rgb(&samples, Kind::Unbounded),
            Spectrum::Blackbody(_) => {
                return Err(loc.err(format!("{}: parameter \"{name}\": a blackbody is not a reflectance", p.what)));
            }
            Spectrum::Named(n) => {
                return Err(loc.err(format!("{}: parameter \"{name}\": no reflectance is named \"{n}\"", p.what)));
            }
            Spectrum::Texture(t) => match (self.spectrum_textures.get(&t), self.float_textures.get(&t)) {
                (Some(rgb), _) => *rgb,
                (None, Some(x)) => DVec3::splat(*x),
                (None, None) => {
                    let msg = format!("{}: parameter \"{name}\": texture \"{t}\" is not a constant one", p.what);
                    self.unsupported(loc, "texture", msg)?;
                    default
                }
            },
        })
    }

    /// A reflectance parameter that may be an image texture: the colour
    /// (`default` for a texture) and our texture's name, if it is one.
    fn albedo(&mut self, p: &Params, name: &str, default: DVec3) -> Result<(DVec3, Option<String>)> {
        if let Some((Spectrum::Texture(t), _)) = self.spectrum(p, name)?
            && let Some(ours) = self.image_textures.get(&t)
        {
            return Ok((default, Some(ours.clone())));
        }
        Ok((self.reflectance(p, name, default)?, None))
    }

    /// A float parameter that may be a float texture.
    fn float_or_texture(&mut self, p: &Params, name: &str, default: f64) -> Result<f64> {
        match self.spectrum(p, name)? {
            None => Ok(default),
            Some((Spectrum::Constant(x), _)) => Ok(x),
            Some((Spectrum::Texture(t), loc)) => match self.float_textures.get(&t) {
                Some(x) => Ok(*x),
                None => {
                    let msg = format!("{}: parameter \"{name}\": float texture \"{t}\" is not a constant one", p.what);
                    self.unsupported(loc, "texture", msg)?;
                    Ok(default)
                }
            },
            Some((_, loc)) => {
                Err(loc.err(format!("{}: parameter \"{name}\" must be a float or a float texture", p.what)))
            }
        }
    }

    /// An index of refraction: a float, or a named glass (its index at
    /// 550 nm: no dispersion here).
    fn eta(&mut self, p: &Params, name: &str) -> Result<f64> {
        match self.spectrum(p, name)? {
            None => Ok(1.5),
            Some((Spectrum::Constant(x), _)) => Ok(x),
            Some((Spectrum::Named(n), loc)) => {
                let eta =
                    spectrum::named_ior(&n).ok_or_else(|| loc.err(format!("{}: unknown glass \"{n}\"", p.what)))?;
                self.approximate(
                    "dispersion",
                    loc,
                    format!("{}: \"{n}\" taken at 550 nm (eta {eta}; no dispersion)", p.what),
                );
                Ok(eta)
            }
            Some((Spectrum::Samples(v), loc)) => {
                let eta = spectrum::sample_at(&v, 550.0);
                if eta.is_nan() || eta <= 0.0 {
                    return Err(loc.err(format!("{}: parameter \"{name}\": no index at 550 nm", p.what)));
                }
                self.approximate(
                    "dispersion",
                    loc,
                    format!("{}: a sampled index taken at 550 nm (eta {eta}; no dispersion)", p.what),
                );
                Ok(eta)
            }
            Some((Spectrum::Texture(t), loc)) => match self.float_textures.get(&t) {
                Some(x) => Ok(*x),
                None => {
                    Err(loc.err(format!("{}: parameter \"{name}\": texture \"{t}\" is not a constant one", p.what)))
                }
            },
            Some((_, loc)) => {
                Err(loc.err(format!("{}: parameter \"{name}\" must be a float or a named glass", p.what)))
            }
        }
    }

    /// pbrt's roughness parameters as one alpha (`remaproughness`: alpha =
    /// sqrt(roughness)); `None` when effectively smooth (alpha < 1e-3).
    fn alpha(&mut self, p: &Params, prefix: &str) -> Result<Option<f64>> {
        let r = self.float_or_texture(p, &format!("{prefix}roughness"), 0.0)?;
        let u = self.float_or_texture(p, &format!("{prefix}uroughness"), r)?;
        let v = self.float_or_texture(p, &format!("{prefix}vroughness"), r)?;
        let remap = p.bool("remaproughness", true)?;
        let to_alpha = |x: f64| if remap { x.max(0.0).sqrt() } else { x };
        let (au, av) = (to_alpha(u), to_alpha(v));
        if (au - av).abs() > 1e-6 {
            self.approximate(
                "anisotropic",
                &p.loc,
                format!("{}: anisotropic roughness ({au}, {av}) taken as its mean", p.what),
            );
        }
        let a = 0.5 * (au + av);
        Ok((a >= 1e-3).then_some(a))
    }

    /// Add a material of pbrt type `ty`; returns our name of it.
    fn material(&mut self, ty: &str, p: &Params, name: Option<&str>) -> Result<String> {
        let what = p.what.clone();
        // A normal map: an image read as linear, tilting the shading
        // normals of the shapes that use this material.
        let normal_map = match p.string("normalmap", "")? {
            file if file.is_empty() => None,
            file => {
                let desc =
                    TextureDesc { encoding: "linear".into(), ..TextureDesc::of_file(self.file_ref(&p.loc, &file)) };
                let key = format!("normalmap {file}");
                self.add_texture(key.clone(), desc);
                self.image_textures.get(&key).cloned()
            }
        };
        let desc = match ty {
            "diffuse" => {
                let (albedo, texture) = self.albedo(p, "reflectance", DVec3::splat(0.5))?;
                // A sampled spectrum's rounding may overshoot 1 a little.
                let albedo = if albedo.max_element() <= 1.001 { albedo.min(DVec3::ONE) } else { albedo };
                MaterialDesc::Diffuse { albedo: v3(albedo), texture }
            }
            "dielectric" | "thindielectric" => {
                let ior = self.eta(p, "eta")? as f32;
                if ty == "thindielectric" {
                    self.unsupported(&p.loc, ty, format!("{what}: a thin dielectric is rendered as a solid one"))?;
                }
                let roughness = self.alpha(p, "")?.map_or(0.0, |a| a.clamp(1e-3, 1.0) as f32);
                let tint = self.reflectance(p, "tint", DVec3::ONE)?;
                MaterialDesc::Dielectric { ior, tint: v3(tint), fresnel: "exact".into(), roughness }
            }
            "conductor" => {
                let (eta, k) = self.conductor_index(p, "")?;
                let roughness = self.alpha(p, "")?.map_or(0.0, |a| a.clamp(1e-3, 1.0) as f32);
                MaterialDesc::Conductor { eta: Some(v3(eta)), k: Some(v3(k)), reflectance: None, roughness }
            }
            "coateddiffuse" => {
                let (albedo, texture) = self.albedo(p, "reflectance", DVec3::splat(0.5))?;
                let alpha = self.alpha(p, "")?.unwrap_or(1e-3);
                let ior = self.eta(p, "eta")? as f32;
                for ignored in ["thickness", "albedo", "g", "maxdepth", "nsamples"] {
                    p.ignore(ignored);
                }
                self.approximate(
                    "coateddiffuse",
                    &p.loc,
                    format!("{what}: coateddiffuse mapped to cook-torrance (our closest: a diffuse base under a glossy lobe)"),
                );
                MaterialDesc::CookTorrance {
                    albedo: v3(albedo),
                    specular: [1.0; 3],
                    roughness: alpha.clamp(1e-3, 1.0) as f32,
                    ior: ior.max(1.0001),
                    texture,
                }
            }
            "coatedconductor" => {
                // A clear coat of index eta over the conductor: at normal
                // incidence the coat reflects F_c and passes (1 - F_c)^2 of
                // what the metal reflects (one round trip), so one glossy
                // lobe of F_c + (1 - F_c)^2 F0, as rough as the rougher of
                // the two.
                let (n, k) = self.conductor_index(p, "conductor.")?;
                let eta = self.eta(p, "interface.eta")?;
                // The metal lies under the coat: its index relative to it.
                let (n, k) = (n / eta, k / eta);
                let f0 = DVec3::new(
                    spectrum::conductor_f0(n.x, k.x),
                    spectrum::conductor_f0(n.y, k.y),
                    spectrum::conductor_f0(n.z, k.z),
                );
                let fc = ((eta - 1.0) / (eta + 1.0)).powi(2);
                let specular = DVec3::splat(fc) + (1.0 - fc) * (1.0 - fc) * f0;
                let a = self.alpha(p, "interface.")?.unwrap_or(0.0).max(self.alpha(p, "conductor.")?.unwrap_or(0.0));
                for ignored in ["thickness", "albedo", "g", "maxdepth", "nsamples"] {
                    p.ignore(ignored);
                }
                self.approximate(
                    "coatedconductor",
                    &p.loc,
                    format!(
                        "{what}: coatedconductor as one conductor of the coat's and the metal's reflectance at \
                         normal incidence, as rough as the rougher"
                    ),
                );
                let roughness = if a < 1e-3 { 0.0 } else { a.clamp(1e-3, 1.0) as f32 };
                let specular = specular.clamp(DVec3::ZERO, DVec3::splat(0.9999));
                MaterialDesc::Conductor { eta: None, k: None, reflectance: Some(v3(specular)), roughness }
            }
            "mix" => {
                // pbrt picks one of the two per shading point with
                // probability `amount` for the second; here the likelier.
                let names = p.strings("materials")?.unwrap_or_default();
                let amount = self.float_or_texture(p, "amount", 0.5)?;
                let [a, b] = names.as_slice() else {
                    return Err(p.loc.err(format!("{what}: \"materials\" must name two materials")));
                };
                let pick = if amount > 0.5 { b } else { a };
                let ours = self
                    .named_materials
                    .get(pick)
                    .cloned()
                    .ok_or_else(|| p.loc.err(format!("{what}: no material named \"{pick}\"")))?;
                let msg = format!("{what}: a mix of \"{a}\" and \"{b}\" (amount {amount}) rendered as \"{pick}\"");
                self.unsupported(&p.loc, "mix", msg)?;
                self.unused(p)?;
                return Ok(ours);
            }
            "diffusetransmission" => {
                let albedo = self.reflectance(p, "reflectance", DVec3::splat(0.25))?;
                let msg = format!("{what}: diffuse transmission is not rendered (its reflectance only)");
                self.unsupported(&p.loc, "diffusetransmission", msg)?;
                p.ignore_all();
                MaterialDesc::Diffuse { albedo: v3(albedo.min(DVec3::ONE)), texture: None }
            }
            "measured" => {
                let file = p.string("filename", "")?;
                if !file.ends_with(".binary") {
                    let msg =
                        format!("{what}: \"{file}\" is not a MERL .binary file (the only measured data read here)");
                    self.unsupported(&p.loc, "measured", msg)?;
                    MaterialDesc::Diffuse { albedo: [0.5; 3], texture: None }
                } else {
                    MaterialDesc::Measured { file: self.file_ref(&p.loc, &file) }
                }
            }
            "interface" | "" | "none" => MaterialDesc::Interface {},
            other => {
                let msg = format!("{what}: material \"{other}\" has no equivalent here (rendered grey diffuse)");
                self.unsupported(&p.loc, other, msg)?;
                p.ignore_all();
                MaterialDesc::Diffuse { albedo: [0.5; 3], texture: None }
            }
        };
        // A material with a normal map is its own (an identical one
        // without it must not share its name).
        let ours = self.add_material(if normal_map.is_some() { Some(name.unwrap_or("material")) } else { name }, desc);
        if let Some(t) = normal_map {
            self.material_normal_maps.insert(ours.clone(), t);
        }
        Ok(ours)
    }

    /// A conductor's complex index in RGB from `{prefix}eta` and
    /// `{prefix}k` (named metals, numbers, rgb, or spectra, whose RGB index
    /// is fitted to their reflectance at normal incidence and at cos 0.2;
    /// copper by default), or from `{prefix}reflectance` as pbrt-v4 makes
    /// one (eta 1 and the k that reflects it at normal incidence).
    fn conductor_index(&mut self, p: &Params, prefix: &str) -> Result<(DVec3, DVec3)> {
        // coatedconductor names its metal's reflectance plainly.
        let reflectance =
            if prefix == "conductor." { "reflectance".to_string() } else { format!("{prefix}reflectance") };
        if p.has(&reflectance) {
            if p.has(&format!("{prefix}eta")) || p.has(&format!("{prefix}k")) {
                return Err(p.loc.err(format!("{}: \"{reflectance}\" with \"{prefix}eta\" or \"{prefix}k\"", p.what)));
            }
            let r = self.reflectance(p, &reflectance, DVec3::ONE)?;
            let r = r.clamp(DVec3::ZERO, DVec3::splat(0.9999));
            return Ok((DVec3::ONE, (r / (DVec3::ONE - r)).map(f64::sqrt) * 2.0));
        }
        let eta = self.spectrum(p, &format!("{prefix}eta"))?;
        let k = self.spectrum(p, &format!("{prefix}k"))?;
        let metal = |s: &Option<(Spectrum, &Loc)>, suffix: &str| match s {
            Some((Spectrum::Named(n), _)) => {
                n.strip_prefix("metal-").and_then(|m| m.strip_suffix(suffix)).map(String::from)
            }
            None => Some("Cu".into()),
            _ => None,
        };
        if let (Some(a), Some(b)) = (metal(&eta, "-eta"), metal(&k, "-k"))
            && a == b
        {
            return spectrum::metal_index(&a)
                .ok_or_else(|| p.loc.err(format!("{}: no metal \"{a}\" known here", p.what)));
        }
        match (&eta, &k) {
            (Some((Spectrum::Constant(e), _)), Some((Spectrum::Constant(kk), _))) => {
                Ok((DVec3::splat(*e), DVec3::splat(*kk)))
            }
            (
                Some((e @ (Spectrum::Samples(_) | Spectrum::Constant(_)), _)),
                Some((kk @ (Spectrum::Samples(_) | Spectrum::Constant(_)), _)),
            ) => {
                let pairs = |s: &Spectrum| match s {
                    Spectrum::Samples(v) => v.clone(),
                    Spectrum::Constant(x) => vec![(360.0, *x), (830.0, *x)],
                    _ => Vec::new(),
                };
                let (e, kk) = (pairs(e), pairs(kk));
                // A saturated metal (gold) lies a little outside sRGB: its
                // red is held below 1.
                let hold = |v: DVec3| v.clamp(DVec3::ZERO, DVec3::splat(0.9999));
                let f0 = hold(spectrum::sampled_conductor_f0(&e, &kk));
                let edge = hold(spectrum::sampled_conductor_reflectance(&e, &kk, 0.2));
                Ok(spectrum::index_fitting(f0, edge))
            }
            (Some((Spectrum::Rgb(e), _)), Some((Spectrum::Rgb(kk), _))) => Ok((*e, *kk)),
            _ => Err(p.loc.err(format!(
                "{}: \"eta\" and \"k\" must name the same metal (metal-Cu, -Au, -Ag, -Al), or be numbers or spectra",
                p.what
            ))),
        }
    }

    /// Add `desc` under `name` (or a new name), sharing an identical
    /// anonymous one.
    fn add_material(&mut self, name: Option<&str>, desc: MaterialDesc) -> String {
        let key = |d: &MaterialDesc| format!("{d:?}");
        if name.is_none()
            && let Some((existing, _)) = self.materials.iter().find(|(_, d)| key(d) == key(&desc))
        {
            return existing.clone();
        }
        let base = name.map_or_else(|| format!("material-{}", self.materials.len()), sanitize);
        let mut ours = base.clone();
        let mut n = 2;
        while self.materials.contains_key(&ours) {
            ours = format!("{base}-{n}");
            n += 1;
        }
        self.materials.insert(ours.clone(), desc);
        ours
    }

    fn texture(&mut self, d: &Directive) -> Result<()> {
        let (name, kind, class) = (str_arg(d, 0).to_string(), str_arg(d, 1), str_arg(d, 2).to_string());
        let defaults = self.defaults("texture");
        let p = Params::new(format!("Texture \"{name}\""), d.loc.clone(), &d.params, &defaults);
        // A name defined again means the new texture from here on.
        self.image_textures.remove(&name);
        match (kind, class.as_str()) {
            ("spectrum" | "color", "constant") => {
                let v = self.reflectance(&p, "value", DVec3::ONE)?;
                self.spectrum_textures.insert(name, v);
            }
            ("float", "constant") => {
                let v = p.float("value", 1.0)?;
                self.float_textures.insert(name, v);
            }
            ("spectrum" | "color", "imagemap") => {
                let file = p.string("filename", "")?;
                if file.is_empty() {
                    return Err(d.loc.err(format!("Texture \"{name}\": no \"string filename\"")));
                }
                let mapping = p.string("mapping", "uv")?;
                if mapping != "uv" {
                    let msg = format!("Texture \"{name}\": mapping \"{mapping}\" is not read here (uv used)");
                    self.unsupported(&d.loc, "texture mapping", msg)?;
                }
                let wrap = p.string("wrap", "repeat")?;
                let wrap = match wrap.as_str() {
                    "repeat" | "clamp" | "black" => wrap,
                    "octahedralsphere" => {
                        self.unsupported(
                            &d.loc,
                            "octahedral wrap",
                            format!("Texture \"{name}\": wrap \"{wrap}\" as \"repeat\""),
                        )?;
                        "repeat".into()
                    }
                    other => return Err(d.loc.err(format!("Texture \"{name}\": unknown wrap \"{other}\""))),
                };
                // pbrt's default: sRGB for a PNG, linear for anything else.
                let png = file.to_ascii_lowercase().ends_with(".png");
                let encoding = p.string("encoding", if png { "sRGB" } else { "linear" })?;
                let encoding = match encoding.as_str() {
                    "sRGB" => "srgb".to_string(),
                    "linear" => "linear".to_string(),
                    g if g.starts_with("gamma ") => g.to_string(),
                    other => return Err(d.loc.err(format!("Texture \"{name}\": unknown encoding \"{other}\""))),
                };
                let filter = p.string("filter", "bilinear")?;
                if filter != "bilinear" {
                    self.approximate(
                        "texture filter",
                        &d.loc,
                        format!("Texture \"{name}\": filter \"{filter}\" taken as bilinear (no mip-mapping here)"),
                    );
                }
                p.ignore("maxanisotropy");
                let desc = TextureDesc {
                    file: self.file_ref(&d.loc, &file),
                    scale: [p.float("scale", 1.0)? as f32; 3],
                    uscale: p.float("uscale", 1.0)? as f32,
                    vscale: p.float("vscale", 1.0)? as f32,
                    udelta: p.float("udelta", 0.0)? as f32,
                    vdelta: p.float("vdelta", 0.0)? as f32,
                    wrap,
                    encoding,
                    invert: p.bool("invert", false)?,
                };
                self.add_texture(name, desc);
            }
            ("spectrum" | "color", "scale") => {
                let image = match self.spectrum(&p, "tex")? {
                    Some((Spectrum::Texture(t), _)) => {
                        self.image_textures.get(&t).and_then(|ours| self.textures.get(ours)).cloned()
                    }
                    _ => None,
                };
                let s = self.float_or_texture(&p, "scale", 1.0)?;
                if let Some(mut desc) = image {
                    // An image scaled by a constant is that image, scaled.
                    desc.scale = desc.scale.map(|c| c * s as f32);
                    self.add_texture(name, desc);
                } else {
                    let t = self.reflectance(&p, "tex", DVec3::ONE)?;
                    self.spectrum_textures.insert(name, t * s);
                }
            }
            ("float", "scale") => {
                let t = self.float_or_texture(&p, "tex", 1.0)?;
                let s = self.float_or_texture(&p, "scale", 1.0)?;
                self.float_textures.insert(name, t * s);
            }
            ("spectrum" | "color", "mix") => {
                let a = self.reflectance(&p, "tex1", DVec3::ZERO)?;
                let b = self.reflectance(&p, "tex2", DVec3::ONE)?;
                let t = self.float_or_texture(&p, "amount", 0.5)?;
                self.spectrum_textures.insert(name, a * (1.0 - t) + b * t);
            }
            ("float", "mix") => {
                let a = self.float_or_texture(&p, "tex1", 0.0)?;
                let b = self.float_or_texture(&p, "tex2", 1.0)?;
                let t = self.float_or_texture(&p, "amount", 0.5)?;
                self.float_textures.insert(name, a * (1.0 - t) + b * t);
            }
            ("spectrum" | "color" | "float", other) => {
                let msg = format!(
                    "Texture \"{name}\": class \"{other}\" is not read here (materials using it take their default)"
                );
                self.unsupported(&d.loc, &format!("texture {other}"), msg)?;
                p.ignore_all();
                return Ok(());
            }
            (other, _) => {
                return Err(d.loc.err(format!("Texture \"{name}\": type \"{other}\" (\"spectrum\" or \"float\")")));
            }
        }
        self.unused(&p)
    }

    /// Add `desc` as our texture for pbrt's texture `name` (a later
    /// definition of the name takes over, as in pbrt).
    fn add_texture(&mut self, name: String, desc: TextureDesc) {
        let base = sanitize(&name);
        let mut ours = base.clone();
        let mut n = 2;
        while self.textures.contains_key(&ours) {
            ours = format!("{base}-{n}");
            n += 1;
        }
        self.textures.insert(ours.clone(), desc);
        self.spectrum_textures.remove(&name);
        self.image_textures.insert(name, ours);
    }

    fn medium(&mut self, d: &Directive) -> Result<()> {
        let name = str_arg(d, 0).to_string();
        let defaults = self.defaults("medium");
        let p = Params::new(format!("MakeNamedMedium \"{name}\""), d.loc.clone(), &d.params, &defaults);
        let ty = p.string("type", "")?;
        if self.medium_names.contains_key(&name) {
            return Err(d.loc.err(format!("MakeNamedMedium: {name:?} is defined twice")));
        }
        if ty != "homogeneous" {
            let msg = format!("MakeNamedMedium {name:?}: medium type {ty:?} is not read here (left out: vacuum)");
            self.unsupported(&d.loc, &format!("medium {ty}"), msg)?;
            p.ignore_all();
            self.medium_names.insert(name, None);
            return Ok(());
        }
        if p.has("preset") {
            let msg = format!("MakeNamedMedium \"{name}\": presets are not read here (sigma_a, sigma_s used)");
            self.unsupported(&d.loc, "medium preset", msg)?;
            p.string("preset", "")?;
        }
        let sigma_a = self.reflectance(&p, "sigma_a", DVec3::ONE)?;
        let sigma_s = self.reflectance(&p, "sigma_s", DVec3::ONE)?;
        let scale = p.float("scale", 1.0)?;
        let g = p.float("g", 0.0)?;
        if let Some((le, loc)) = self.spectrum(&p, "Le")?
            && illuminant_rgb(&le, loc, &p.what)? != DVec3::ZERO
            && p.float("Lescale", 1.0)? != 0.0
        {
            self.unsupported(
                loc,
                "emitting medium",
                format!("MakeNamedMedium \"{name}\": an emitting medium (its Le is left out)"),
            )?;
        }
        p.float("Lescale", 1.0)?;
        self.unused(&p)?;
        // Named as pbrt names it, as far as a TOML key allows.
        let mut ours = sanitize(&name);
        while self.media.contains_key(&ours) {
            ours.push('_');
        }
        self.media.insert(
            ours.clone(),
            MediumDesc::Homogeneous { sigma_a: v3(sigma_a * scale), sigma_s: v3(sigma_s * scale), g: g as f32 },
        );
        self.medium_names.insert(name, Some(ours));
        Ok(())
    }

    fn light(&mut self, d: &Directive) -> Result<()> {
        let ty = str_arg(d, 0).to_string();
        let defaults = self.defaults("light");
        let p = Params::new(format!("LightSource \"{ty}\""), d.loc.clone(), &d.params, &defaults);
        let scale = p.float("scale", 1.0)?;
        let m = self.state.ctm;
        match ty.as_str() {
            "point" => {
                let rgb = self.light_rgb(&p, "I")?;
                let power = p.float("power", -1.0)?;
                let k = if power > 0.0 { power / (4.0 * std::f64::consts::PI) } else { 1.0 };
                let from = p.triple("from", &["point3"], DVec3::ZERO)?;
                self.lights
                    .push(LightDesc::Point { position: v3(m.transform_point3(from)), intensity: v3(rgb * scale * k) });
            }
            "spot" => {
                let rgb = self.light_rgb(&p, "I")?;
                let from = p.triple("from", &["point3"], DVec3::ZERO)?;
                let to = p.triple("to", &["point3"], DVec3::Z)?;
                let cone = p.float("coneangle", 30.0)?;
                let delta = p.float("conedeltaangle", 5.0)?;
                let power = p.float("power", -1.0)?;
                // pbrt takes cos(cone - delta): past zero the angle folds back.
                let start = (cone - delta).abs().min(cone);
                let (cos_end, cos_start) = (cone.to_radians().cos(), start.to_radians().cos());
                let k = if power > 0.0 {
                    power / (2.0 * std::f64::consts::PI * ((1.0 - cos_start) + (cos_start - cos_end) / 2.0))
                } else {
                    1.0
                };
                let position = m.transform_point3(from);
                let axis = m.transform_vector3(to - from);
                if axis.length() == 0.0 {
                    return Err(d.loc.err("LightSource \"spot\": \"from\" and \"to\" are one point"));
                }
                self.lights.push(LightDesc::Spot {
                    position: v3(position),
                    look_at: v3(position + axis),
                    intensity: v3(rgb * scale * k),
                    cone_angle: cone as f32,
                    falloff_start: start as f32,
                });
            }
            "distant" => {
                let rgb = self.light_rgb(&p, "L")?;
                let from = p.triple("from", &["point3"], DVec3::ZERO)?;
                let to = p.triple("to", &["point3"], DVec3::Z)?;
                let e = p.float("illuminance", -1.0)?;
                let k = if e > 0.0 { e } else { 1.0 };
                if m.transform_vector3(to - from).length() == 0.0 {
                    return Err(d.loc.err("LightSource \"distant\": \"from\" and \"to\" are one point"));
                }
                self.lights.push(LightDesc::Directional {
                    direction: v3(m.transform_vector3(to - from)),
                    irradiance: v3(rgb * scale * k),
                });
            }
            "infinite" => {
                if p.has("filename") {
                    let file = p.string("filename", "")?;
                    if p.has("L") {
                        return Err(d.loc.err("LightSource \"infinite\": both \"L\" and \"filename\""));
                    }
                    let e = p.float("illuminance", -1.0)?;
                    if p.has("portal") {
                        p.triples("portal", &["point3"])?;
                        self.approximate(
                            "portal",
                            &d.loc,
                            "LightSource \"infinite\": the portal only guides pbrt's sampling (not used)".into(),
                        );
                    }
                    if self.lights.iter().any(|l| matches!(l, LightDesc::Environment { .. })) {
                        let msg = "LightSource \"infinite\": a second environment image (left out)".to_string();
                        self.unsupported(&d.loc, "second environment", msg)?;
                        return self.unused(&p);
                    }
                    // pbrt looks the map up at the direction taken back
                    // through the light's transform: its frame's rotation
                    // (or mirror) is the transform's.
                    self.lights.push(LightDesc::Environment {
                        file: self.file_ref(&d.loc, &file),
                        layout: "equal-area".into(),
                        scale: [scale as f32; 3],
                        // pbrt-v4 measures a map's illuminance with 2 pi / N
                        // of solid angle a pixel where 4 pi / N is each
                        // one's: its maps come out at twice the illuminance
                        // asked for, which is what is asked for here.
                        illuminance: (e > 0.0).then_some(2.0 * e as f32),
                        rotate: None,
                        transform: Some(matrix_rows(&m)),
                    });
                    return self.unused(&p);
                }
                let rgb = self.light_rgb(&p, "L")?;
                let e = p.float("illuminance", -1.0)?;
                let k = if e > 0.0 { e / std::f64::consts::PI } else { 1.0 };
                if p.has("portal") {
                    p.triples("portal", &["point3"])?;
                }
                self.background += rgb * scale * k;
                self.background_loc = Some(d.loc.clone());
            }
            other => {
                let msg = format!("LightSource \"{other}\" has no equivalent here (left out)");
                self.unsupported(&d.loc, &format!("light {other}"), msg)?;
                p.ignore_all();
                return Ok(());
            }
        }
        self.unused(&p)
    }

    /// A light's spectrum `name` as pbrt-v4 normalises it (the colour
    /// space's illuminant, white, when absent).
    fn light_rgb(&mut self, p: &Params, name: &str) -> Result<DVec3> {
        match self.spectrum(p, name)? {
            None => Ok(DVec3::ONE),
            Some((s, loc)) => illuminant_rgb(&s, loc, &p.what),
        }
    }

    fn area_light(&mut self, d: &Directive) -> Result<()> {
        let ty = str_arg(d, 0).to_string();
        let defaults = self.defaults("light");
        let p = Params::new(format!("AreaLightSource \"{ty}\""), d.loc.clone(), &d.params, &defaults);
        if ty != "diffuse" {
            return Err(d.loc.err(format!("AreaLightSource \"{ty}\": only \"diffuse\" exists")));
        }
        if p.has("filename") {
            p.string("filename", "")?;
            self.unsupported(
                &d.loc,
                "emission image",
                "AreaLightSource: an image of emission is not read here (L used)".into(),
            )?;
        }
        let rgb = self.light_rgb(&p, "L")?;
        let scale = p.float("scale", 1.0)?;
        let power = p.float("power", -1.0)?;
        let two_sided = p.bool("twosided", false)?;
        self.unused(&p)?;
        self.state.area =
            Some(AreaLight { l: rgb * scale, power: (power > 0.0).then_some(power), two_sided, loc: d.loc.clone() });
        Ok(())
    }

    /// Emission for a shape whose pieces (triangles or patches, in the
    /// world; a sphere's in its own space, as pbrt-v4 measures quadrics)
    /// have `areas`.
    fn emission(&mut self, state: &State, areas: &[f64]) -> Option<V3> {
        let area = state.area.as_ref()?;
        if matches!(self.materials.get(&state.material), Some(MaterialDesc::Interface {})) {
            let loc = area.loc.clone();
            self.approximate(
                "interface emitter",
                &loc,
                "AreaLightSource on an interface material: it does not emit (as in pbrt-v4)".into(),
            );
            return None;
        }
        let Some(power) = area.power else { return Some(v3(area.l)) };
        // pbrt-v4 makes one light per triangle or patch, each emitting
        // `power` over its own area.
        let mean = areas.iter().sum::<f64>() / areas.len().max(1) as f64;
        if mean.is_nan() || mean <= 0.0 {
            return None;
        }
        if areas.iter().any(|a| (a - mean).abs() > 1e-4 * mean) {
            let loc = area.loc.clone();
            self.approximate(
                "power",
                &loc,
                "AreaLightSource \"power\" on pieces of unequal area: pbrt gives each piece the power; here each \
                 emits the power over the mean area"
                    .into(),
            );
        }
        // A two-sided piece spreads the power over both its sides.
        let sides = if area.two_sided { 2.0 } else { 1.0 };
        Some(v3(area.l * power / (sides * std::f64::consts::PI * mean)))
    }

    fn shape(&mut self, d: &Directive, state: &State) -> Result<()> {
        let ty = str_arg(d, 0).to_string();
        // The Attribute defaults where the shape was written (an
        // instance's where its object was defined).
        let defaults = state.defaults.get("shape").cloned().unwrap_or_default();
        let p = Params::new(format!("Shape \"{ty}\""), d.loc.clone(), &d.params, &defaults);
        let material = state.material.clone();
        // A medium inside only where the interface changes medium.
        let interior = (!state.inside.is_empty() && state.inside != state.outside).then(|| state.inside.clone());
        if state.inside != state.outside && !state.outside.is_empty() && state.outside != self.options.camera_medium {
            self.approximate(
                "outside medium",
                &d.loc,
                format!("Shape \"{ty}\": its outside medium \"{}\" is taken as the medium around it", state.outside),
            );
        }
        if p.has("alpha") {
            let a = self.float_or_texture(&p, "alpha", 1.0)?;
            if a < 1.0 {
                self.unsupported(&d.loc, "alpha", format!("Shape \"{ty}\": alpha is not rendered (opaque)"))?;
            }
        }
        let m = state.ctm;
        let flip = state.reverse ^ transform::swaps_handedness(&m);
        match ty.as_str() {
            "sphere" => {
                let r = p.float("radius", 1.0)?;
                let (zmin, zmax, phimax) = (p.float("zmin", -r)?, p.float("zmax", r)?, p.float("phimax", 360.0)?);
                if zmin > -r || zmax < r || phimax < 360.0 {
                    self.unsupported(
                        &d.loc,
                        "partial sphere",
                        "Shape \"sphere\": a partial sphere is rendered whole".to_string(),
                    )?;
                }
                let Some(s) = transform::uniform_scale(&m) else {
                    return Err(d
                        .loc
                        .err("Shape \"sphere\": under a non-uniform scale (an ellipsoid has no equivalent here)"));
                };
                if flip && state.area.as_ref().is_some_and(|a| !a.two_sided) {
                    let msg = "Shape \"sphere\": an emitter facing inward (it emits outward here)".into();
                    self.unsupported(&d.loc, "inward sphere", msg)?;
                }
                // A sphere here has no frame of its own: texture
                // coordinates and normal-map tangents go about the world's z.
                let turned = (DMat3::from_mat4(m) / s - DMat3::IDENTITY).to_cols_array().iter().any(|x| x.abs() > 1e-6);
                let textured = matches!(
                    self.materials.get(&material),
                    Some(
                        MaterialDesc::Diffuse { texture: Some(_), .. }
                            | MaterialDesc::CookTorrance { texture: Some(_), .. }
                    )
                ) || self.material_normal_maps.contains_key(&material);
                if turned && textured {
                    self.approximate(
                        "turned sphere",
                        &d.loc,
                        "Shape \"sphere\": its rotation is not applied to its texture (coordinates about the world's z)"
                            .into(),
                    );
                }
                let emission = self.emission(state, &[4.0 * std::f64::consts::PI * r * r]);
                let c = m.transform_point3(DVec3::ZERO);
                self.shapes.push(ShapeDesc::Sphere {
                    normal_map: self.material_normal_maps.get(&material).cloned(),
                    center: c.to_array(),
                    radius: r.abs() * s,
                    material,
                    emission,
                    two_sided: two_sided(state, emission),
                    interior,
                });
            }
            "trianglemesh" => {
                let pts =
                    p.triples("P", &["point3"])?.ok_or_else(|| d.loc.err("Shape \"trianglemesh\": no \"point3 P\""))?;
                let indices = match p.ints("indices")? {
                    Some(i) => i,
                    None if pts.len() == 3 => vec![0, 1, 2],
                    None => return Err(d.loc.err("Shape \"trianglemesh\": no \"integer indices\" (and not 3 points)")),
                };
                let normals = p.triples("N", &["normal3"])?;
                let uvs = p.pairs("uv")?;
                // Tangents and face indices matter only to what is not
                // read here (anisotropy, per-face textures).
                for ignored in ["S", "faceIndices"] {
                    p.ignore(ignored);
                }
                let source = TriangleSource { uvs, ..TriangleSource::plain(pts, indices, normals) };
                self.triangles(d, &ty, state, source, None, material, interior)?;
            }
            "loopsubdiv" => {
                let pts =
                    p.triples("P", &["point3"])?.ok_or_else(|| d.loc.err("Shape \"loopsubdiv\": no \"point3 P\""))?;
                let indices =
                    p.ints("indices")?.ok_or_else(|| d.loc.err("Shape \"loopsubdiv\": no \"integer indices\""))?;
                let levels = p.int("levels", 3)?;
                let levels = u32::try_from(levels)
                    .ok()
                    .filter(|&l| l <= MAX_LEVELS)
                    .ok_or_else(|| d.loc.err(format!("Shape \"loopsubdiv\": {levels} levels (0 to {MAX_LEVELS})")))?;
                let source = TriangleSource { subdivision: Some(levels), ..TriangleSource::plain(pts, indices, None) };
                self.triangles(d, &ty, state, source, None, material, interior)?;
            }
            "disk" | "cylinder" => {
                let radius = p.float("radius", 1.0)?;
                let phimax = p.float("phimax", 360.0)?.clamp(0.0, 360.0).to_radians();
                if phimax <= 0.0 {
                    return Err(d.loc.err(format!("Shape \"{ty}\": phimax must be above 0")));
                }
                let (mesh, area) = if ty == "disk" {
                    let inner = p.float("innerradius", 0.0)?;
                    let z = p.float("height", 0.0)?;
                    if !(radius > 0.0 && (0.0..radius).contains(&inner)) {
                        return Err(d.loc.err(format!("Shape \"disk\": radius {radius}, innerradius {inner}")));
                    }
                    (quadric::disk(radius, inner, z, phimax), 0.5 * phimax * (radius * radius - inner * inner))
                } else {
                    let (zmin, zmax) = (p.float("zmin", -1.0)?, p.float("zmax", 1.0)?);
                    let (zmin, zmax) = (zmin.min(zmax), zmin.max(zmax));
                    if !(radius > 0.0 && zmax > zmin) {
                        return Err(d.loc.err(format!("Shape \"cylinder\": radius {radius}, z {zmin} to {zmax}")));
                    }
                    (quadric::cylinder(radius, zmin, zmax, phimax), (zmax - zmin) * radius * phimax)
                };
                let (pts, indices, normals) = mesh;
                // pbrt-v4 measures a quadric's area in its object space.
                let source = TriangleSource::plain(pts, indices, normals);
                self.triangles(d, &ty, state, source, Some(&[area]), material, interior)?;
            }
            "bilinearmesh" => {
                let pts =
                    p.triples("P", &["point3"])?.ok_or_else(|| d.loc.err("Shape \"bilinearmesh\": no \"point3 P\""))?;
                let indices = match p.ints("indices")? {
                    Some(i) => i,
                    None if pts.len() == 4 => vec![0, 1, 2, 3],
                    None => return Err(d.loc.err("Shape \"bilinearmesh\": no \"integer indices\" (and not 4 points)")),
                };
                if !indices.len().is_multiple_of(4) {
                    return Err(d
                        .loc
                        .err(format!("Shape \"bilinearmesh\": {} indices are not whole patches", indices.len())));
                }
                let normals = p.triples("N", &["normal3"])?;
                for ignored in ["uv", "faceIndices"] {
                    p.ignore(ignored);
                }
                // Planar parallelograms without normals become quads;
                // anything else two triangles per patch.
                let get = |i: i64| -> Result<DVec3> {
                    usize::try_from(i).ok().and_then(|i| pts.get(i).copied()).ok_or_else(|| {
                        d.loc.err(format!("Shape \"bilinearmesh\": index {i} past its {} points", pts.len()))
                    })
                };
                let mut tris = Vec::new();
                let mut all_quads = normals.is_none();
                let mut quads = Vec::new();
                for q in indices.chunks_exact(4) {
                    let [p00, p10, p01, p11] = [get(q[0])?, get(q[1])?, get(q[2])?, get(q[3])?];
                    let gap = (p10 + p01 - p00 - p11).length();
                    let size = (p10 - p00).length().max((p01 - p00).length());
                    if gap > 1e-6 * size {
                        all_quads = false;
                    }
                    quads.push([p00, p10, p01, p11]);
                    tris.extend([q[0], q[1], q[3], q[0], q[3], q[2]]);
                }
                // Each patch's area in the world (two triangles' for one
                // that is not flat).
                let world = |p: DVec3| m.transform_point3(p);
                let areas: Vec<f64> = quads
                    .iter()
                    .map(|q| {
                        let [a, b, c, e] = q.map(world);
                        0.5 * ((b - a).cross(e - a).length() + (e - a).cross(c - a).length())
                    })
                    .collect();
                if all_quads {
                    let emission = self.emission(state, &areas);
                    for [p00, p10, p01, _] in quads {
                        let (o, mut u, mut v) =
                            (m.transform_point3(p00), m.transform_vector3(p10 - p00), m.transform_vector3(p01 - p00));
                        // Our quad's front is u x v in the world; pbrt's
                        // is that, turned by a mirroring transform and
                        // by ReverseOrientation.
                        if flip {
                            std::mem::swap(&mut u, &mut v);
                        }
                        self.shapes.push(ShapeDesc::Quad {
                            normal_map: self.material_normal_maps.get(&material).cloned(),
                            origin: v3(o),
                            edge_u: v3(u),
                            edge_v: v3(v),
                            material: material.clone(),
                            emission,
                            two_sided: two_sided(state, emission),
                            interior: interior.clone(),
                        });
                    }
                } else {
                    self.approximate(
                        "bilinear",
                        &d.loc,
                        "Shape \"bilinearmesh\": patches that are not flat parallelograms (or have normals) are cut into two triangles each".into(),
                    );
                    let source = TriangleSource::plain(pts, tris, normals);
                    self.triangles(d, &ty, state, source, Some(&areas), material, interior)?;
                }
            }
            "plymesh" => {
                let file = p.string("filename", "")?;
                if file.is_empty() {
                    return Err(d.loc.err("Shape \"plymesh\": no \"string filename\""));
                }
                if p.has("displacement") {
                    p.ignore("displacement");
                    self.unsupported(&d.loc, "displacement", "Shape \"plymesh\": displacement is not applied".into())?;
                }
                p.ignore("edgelength");
                let path = self.file_ref(&d.loc, &file);
                // pbrt's `power` needs the triangles' areas in the world.
                let areas = if state.area.as_ref().is_some_and(|a| a.power.is_some()) {
                    let full = self.root.join(&path);
                    let bytes = std::fs::read(&full)
                        .map_err(|e| d.loc.err(format!("Shape \"plymesh\": cannot read {} ({e})", full.display())))?;
                    let (parts, _) = super::super::ply::parts_from_bytes(&bytes)
                        .map_err(|e| d.loc.err(format!("Shape \"plymesh\": {}: {e}", full.display())))?;
                    parts
                        .triangles
                        .iter()
                        .filter_map(|t| {
                            let [a, b, c] =
                                t.map(|i| parts.positions.get(i as usize).map(|p| m.transform_point3(p.as_dvec3())));
                            Some(0.5 * (b? - a?).cross(c? - a?).length())
                        })
                        .collect()
                } else {
                    vec![1.0]
                };
                let emission = self.emission(state, &areas);
                let identity = m == DMat4::IDENTITY;
                self.shapes.push(ShapeDesc::Mesh {
                    normal_map: self.material_normal_maps.get(&material).cloned(),
                    file: path,
                    scale: ScaleDesc::default(),
                    rotate: None,
                    translate: [0.0; 3],
                    transform: (!identity).then(|| matrix_rows(&m)),
                    flip: state.reverse,
                    material,
                    emission,
                    two_sided: two_sided(state, emission),
                    interior,
                });
            }
            other => {
                let msg = format!("Shape \"{other}\" is not read here (left out)");
                self.unsupported(&d.loc, &format!("shape {other}"), msg)?;
                p.ignore_all();
                return Ok(());
            }
        }
        self.unused(&p)
    }

    /// A triangle mesh of object-space points, indices and normals placed
    /// by the state's transform, its winding set so that our front is
    /// pbrt's emitting side; `pieces`: the areas of the pieces pbrt
    /// makes lights of, when they are not the triangles.
    #[allow(clippy::too_many_arguments)]
    fn triangles(
        &mut self,
        d: &Directive,
        ty: &str,
        state: &State,
        source: TriangleSource,
        pieces: Option<&[f64]>,
        material: String,
        interior: Option<String>,
    ) -> Result<()> {
        let TriangleSource { pts, indices, normals, uvs, subdivision } = source;
        if !indices.len().is_multiple_of(3) {
            return Err(d.loc.err(format!("Shape \"{ty}\": {} indices are not whole triangles", indices.len())));
        }
        if let Some(uv) = &uvs
            && uv.len() != pts.len()
        {
            return Err(d.loc.err(format!("Shape \"{ty}\": {} uv pairs for {} points", uv.len(), pts.len())));
        }
        if let Some(n) = &normals
            && n.len() != pts.len()
        {
            return Err(d.loc.err(format!("Shape \"{ty}\": {} normals for {} points", n.len(), pts.len())));
        }
        let mut out = Vec::with_capacity(indices.len());
        let mut areas = Vec::with_capacity(indices.len() / 3);
        for t in indices.chunks_exact(3) {
            let mut tri = [0u32; 3];
            for (k, &i) in t.iter().enumerate() {
                tri[k] = u32::try_from(i)
                    .ok()
                    .filter(|&i| (i as usize) < pts.len())
                    .ok_or_else(|| d.loc.err(format!("Shape \"{ty}\": index {i} past its {} points", pts.len())))?;
            }
            let [a, b, c] = tri.map(|i| pts[i as usize]);
            let w = (b - a).cross(c - a);
            let [wa, wb, wc] = [a, b, c].map(|p| state.ctm.transform_point3(p));
            areas.push(0.5 * (wb - wa).cross(wc - wa).length());
            // pbrt's front: the winding's (in object space; a mirroring
            // transform is kept by the mesh placement), or the normals'
            // side where the mesh has them; ReverseOrientation turns it.
            let mut front = true;
            if let Some(n) = &normals {
                front = w.dot(tri.iter().map(|&i| n[i as usize]).sum::<DVec3>()) >= 0.0;
            }
            if state.reverse {
                front = !front;
            }
            out.extend(if front { tri } else { [tri[0], tri[2], tri[1]] });
        }
        if areas.iter().all(|&a| a == 0.0) {
            self.approximate("degenerate", &d.loc, format!("Shape {ty:?}: no triangle of non-zero area (left out)"));
            return Ok(());
        }
        // pbrt makes a light of each triangle of the refined mesh.
        if let Some(levels) = subdivision
            && state.area.as_ref().is_some_and(|a| a.power.is_some())
        {
            let parts = MeshParts {
                positions: pts.iter().map(|p| p.as_vec3()).collect(),
                normals: Vec::new(),
                triangles: out.chunks_exact(3).map(|t| [t[0], t[1], t[2]]).collect(),
                uvs: Vec::new(),
            };
            let fine = loop_subdivide(&parts, levels).map_err(|e| d.loc.err(format!("Shape \"{ty}\": {e}")))?;
            areas = fine
                .triangles
                .iter()
                .map(|t| {
                    let [a, b, c] = t.map(|i| state.ctm.transform_point3(fine.positions[i as usize].as_dvec3()));
                    0.5 * (b - a).cross(c - a).length()
                })
                .collect();
        }
        let emission = self.emission(state, pieces.unwrap_or(&areas));
        let rows = matrix_rows(&state.ctm);
        let identity = state.ctm == DMat4::IDENTITY;
        let mut normals = normals.map(|n| n.into_iter().map(v3).collect::<Vec<_>>());
        if state.reverse
            && let Some(n) = &mut normals
        {
            for v in n.iter_mut() {
                *v = v.map(|x| -x);
            }
        }
        self.shapes.push(ShapeDesc::Triangles {
            normal_map: self.material_normal_maps.get(&material).cloned(),
            positions: pts.into_iter().map(v3).collect(),
            indices: out,
            normals,
            uvs: uvs.map(|v| v.into_iter().map(|[u, w]| [u as f32, w as f32]).collect()),
            subdivision,
            transform: (!identity).then_some(rows),
            material,
            emission,
            two_sided: two_sided(state, emission),
            interior,
        });
        Ok(())
    }

    fn finish(mut self) -> Result<Converted> {
        if let Some(loc) = self.background_loc.clone()
            && self.lights.iter().any(|l| matches!(l, LightDesc::Environment { .. }))
        {
            let msg =
                "LightSource \"infinite\": a constant one with an image one (the constant is left out)".to_string();
            self.unsupported(&loc, "constant with environment", msg)?;
            self.background = DVec3::ZERO;
        }
        let o = std::mem::take(&mut self.options);
        let mut render = RenderDesc {
            integrator: "path".into(),
            width: 1280,
            height: 720,
            spp: 16,
            max_depth: MaxDepthDesc::Events(5),
            background: v3(self.background),
            medium: (!o.camera_medium.is_empty()).then(|| o.camera_medium.clone()),
            pixel_filter: "gaussian".into(),
            pixel_filter_radius: Some(1.5),
            ..RenderDesc::default()
        };
        if let Some(seed) = self.seed {
            render.seed = seed;
        }
        let mut sppm = SppmDesc::default();
        let mut output = None;
        if let Some(d) = &o.film {
            let ty = str_arg(d, 0).to_string();
            let defaults = self.defaults("film");
            let p = Params::new(format!("Film \"{ty}\""), d.loc.clone(), &d.params, &defaults);
            if ty != "rgb" {
                self.approximate("film", &d.loc, format!("Film \"{ty}\" written as an rgb film"));
            }
            render.width = self.count(&p, "xresolution", 1280)?;
            render.height = self.count(&p, "yresolution", 720)?;
            if p.has("filename") {
                output = Some(p.string("filename", "")?);
            }
            if p.has("maxcomponentvalue") || p.has("iso") || p.has("whitebalance") {
                self.approximate(
                    "film",
                    &d.loc,
                    format!("Film \"{ty}\": iso, white balance and clamping are not applied"),
                );
            }
            for ignored in ["diagonal", "savefp16", "maxcomponentvalue", "iso", "whitebalance"] {
                p.ignore(ignored);
            }
            if p.has("sensor") && p.string("sensor", "cie1931")? != "cie1931" {
                self.approximate(
                    "film sensor",
                    &d.loc,
                    format!("Film \"{ty}\": a camera sensor is not modelled (CIE 1931)"),
                );
            }
            if p.has("cropwindow") || p.has("pixelbounds") {
                p.ignore("cropwindow");
                p.ignore("pixelbounds");
                self.unsupported(
                    &d.loc,
                    "crop",
                    format!("Film \"{ty}\": a crop window is not applied (the whole image)"),
                )?;
            }
            self.unused(&p)?;
        }
        if let Some(d) = &o.sampler {
            let ty = str_arg(d, 0).to_string();
            let defaults = self.defaults("sampler");
            let p = Params::new(format!("Sampler \"{ty}\""), d.loc.clone(), &d.params, &defaults);
            render.spp = match ty.as_str() {
                "stratified" => {
                    let (x, y) = (self.count(&p, "xsamples", 4)?, self.count(&p, "ysamples", 4)?);
                    p.bool("jitter", true)?;
                    x.checked_mul(y).ok_or_else(|| d.loc.err("Sampler \"stratified\": too many samples"))?
                }
                _ => self.count(&p, "pixelsamples", 16)?,
            };
            render.sampler = if ty == "independent" { "independent".into() } else { "sobol".into() };
            if !["independent", "zsobol", "sobol", "paddedsobol", "halton", "pmj02bn", "stratified"]
                .contains(&ty.as_str())
            {
                return Err(d.loc.err(format!("Sampler \"{ty}\": no such sampler")));
            }
            if let Some(seed) = p.ints("seed")? {
                render.seed = seed[0].max(0) as u64;
            }
            p.string("randomization", "")?;
            self.unused(&p)?;
        }
        if let Some(d) = &o.integrator {
            let ty = str_arg(d, 0).to_string();
            let defaults = self.defaults("integrator");
            let p = Params::new(format!("Integrator \"{ty}\""), d.loc.clone(), &d.params, &defaults);
            let depth = p.int("maxdepth", 5)?;
            if !(0..=1000).contains(&depth) {
                return Err(d.loc.err(format!("Integrator {ty:?}: maxdepth {depth} (0 to 1000 here)")));
            }
            render.max_depth = MaxDepthDesc::Events(depth);
            render.integrator = match ty.as_str() {
                "volpath" | "path" | "simplepath" | "simplevolpath" => "path".into(),
                "bdpt" => "bdpt".into(),
                "lightpath" => "light".into(),
                "sppm" => {
                    let photons = p.int("photonsperiteration", -1)?;
                    sppm.photons_per_pass =
                        if photons > 0 { photons as u64 } else { u64::from(render.width) * u64::from(render.height) };
                    let radius = p.float("radius", 1.0)?;
                    sppm.initial_radius = Some(radius as f32);
                    "sppm".into()
                }
                other => {
                    let msg = format!("Integrator \"{other}\" has no equivalent here (rendered by the path tracer)");
                    self.unsupported(&d.loc, "integrator", msg)?;
                    p.ignore_all();
                    "path".into()
                }
            };
            for harmless in ["regularize"] {
                if p.has(harmless) && p.bool(harmless, false)? {
                    self.approximate("regularize", &d.loc, format!("Integrator \"{ty}\": regularize is not applied"));
                }
            }
            if p.has("lightsampler") {
                p.string("lightsampler", "bvh")?;
            }
            p.ints("seed")?;
            self.unused(&p)?;
        }
        if let Some(d) = &o.filter {
            let ty = str_arg(d, 0).to_string();
            let defaults = self.defaults("filter");
            let p = Params::new(format!("PixelFilter \"{ty}\""), d.loc.clone(), &d.params, &defaults);
            let radius = |p: &Params, default: f64| -> Result<f64> {
                let x = p.float("xradius", default)?;
                let y = p.float("yradius", default)?;
                if (x - y).abs() > 1e-9 {
                    return Err(p.loc.err(format!("{}: xradius and yradius differ (one radius here)", p.what)));
                }
                if !(x > 0.0 && x <= 16.0) {
                    return Err(p.loc.err(format!("{}: radius {x} (0 to 16 pixels here)", p.what)));
                }
                Ok(x)
            };
            match ty.as_str() {
                "box" => {
                    let r = radius(&p, 0.5)?;
                    render.pixel_filter = "box".into();
                    render.pixel_filter_radius = None;
                    if (r - 0.5).abs() > 1e-9 {
                        self.unsupported(&d.loc, "box radius", format!("PixelFilter \"box\": radius {r} (0.5 here)"))?;
                    }
                }
                "triangle" => {
                    render.pixel_filter = "tent".into();
                    render.pixel_filter_radius = Some(radius(&p, 2.0)? as f32);
                }
                "gaussian" => {
                    render.pixel_filter = "gaussian".into();
                    render.pixel_filter_radius = Some(radius(&p, 1.5)? as f32);
                    render.pixel_filter_sigma = Some(p.float("sigma", 0.5)? as f32);
                }
                other => {
                    let msg = format!("PixelFilter \"{other}\" has no equivalent here (a Gaussian of radius 1.5)");
                    self.unsupported(&d.loc, "filter", msg)?;
                    p.ignore_all();
                }
            }
            self.unused(&p)?;
        }
        if render.pixel_filter == "gaussian" && render.pixel_filter_sigma.is_none() {
            render.pixel_filter_sigma = Some(0.5);
        }
        let camera = self.camera(&o, &render)?;
        if self.shapes.is_empty() {
            self.changes.push("the scene has no shapes this renderer reads".into());
        }
        let desc = SceneDesc {
            render,
            camera,
            photons: PhotonsDesc::default(),
            sppm,
            radiosity: RadiosityDesc::default(),
            materials: self.materials,
            textures: self.textures,
            media: self.media,
            shapes: self.shapes,
            lights: self.lights,
        };
        Ok(Converted { desc, changes: self.changes, output })
    }

    fn count(&self, p: &Params, name: &str, default: i64) -> Result<u32> {
        let n = p.int(name, default)?;
        u32::try_from(n)
            .ok()
            .filter(|&n| n > 0)
            .ok_or_else(|| p.loc.err(format!("{}: \"{name}\" must be positive, not {n}", p.what)))
    }

    fn camera(&mut self, o: &Options, render: &RenderDesc) -> Result<CameraDesc> {
        // Camera space: +x image right, +y up, +z forward (left-handed).
        let linear = glam::DMat3::from_mat4(o.camera_ctm);
        if linear.determinant() == 0.0 {
            let loc = o.camera.as_ref().map(|d| d.loc.clone());
            if let Some(loc) = loc {
                return Err(loc.err("Camera: its transform is singular"));
            }
        }
        let world = o.camera_ctm.inverse();
        if let Some(d) = &o.camera
            && transform::uniform_scale(&world).is_none_or(|s| (s - 1.0).abs() > 1e-4)
        {
            let msg = "Camera: its transform scales or shears the view (taken without it)".to_string();
            self.unsupported(&d.loc, "camera scale", msg)?;
        }
        let eye = world.transform_point3(DVec3::ZERO);
        let forward = world.transform_vector3(DVec3::Z).normalize_or_zero();
        let up = world.transform_vector3(DVec3::Y).normalize_or_zero();
        let right = world.transform_vector3(DVec3::X);
        // Ours is right = forward x up; pbrt's is the matrix's +x.
        let mirror = right.dot(forward.cross(up)) < 0.0;
        let mut camera = CameraDesc {
            position: v3(eye),
            look_at: v3(eye + forward),
            up: v3(up),
            fov: 90.0,
            aperture: 0.0,
            focus_distance: None,
            near: 0.0,
            r#type: None,
            width: None,
            mirror,
        };
        let Some(d) = &o.camera else { return Ok(camera) };
        let ty = str_arg(d, 0).to_string();
        let defaults = self.defaults("camera");
        let p = Params::new(format!("Camera \"{ty}\""), d.loc.clone(), &d.params, &defaults);
        let (w, h) = (f64::from(render.width), f64::from(render.height));
        let aspect = p.float("frameaspectratio", w / h)?;
        if (aspect - w / h).abs() > 1e-6 * aspect {
            self.unsupported(
                &d.loc,
                "frameaspectratio",
                format!("Camera \"{ty}\": a frame aspect ratio other than the image's"),
            )?;
        }
        if p.has("screenwindow") {
            p.floats("screenwindow")?;
            self.unsupported(&d.loc, "screenwindow", format!("Camera \"{ty}\": a screen window is not applied"))?;
        }
        let (open, close) = (p.float("shutteropen", 0.0)?, p.float("shutterclose", 1.0)?);
        if (close - open - 1.0).abs() > 1e-9 {
            self.unsupported(
                &d.loc,
                "shutter",
                format!("Camera \"{ty}\": a shutter open for {} (pbrt scales the image by it; not here)", close - open),
            )?;
        }
        match ty.as_str() {
            "perspective" => {
                let fov = p.float("fov", 90.0)?;
                if !(fov > 0.0 && fov < 180.0) {
                    return Err(d.loc.err(format!("Camera \"perspective\": fov {fov}")));
                }
                // pbrt's fov spans the shorter side; ours the height.
                camera.fov = if w >= h {
                    fov as f32
                } else {
                    (2.0 * ((fov.to_radians() / 2.0).tan() * h / w).atan()).to_degrees() as f32
                };
                camera.aperture = p.float("lensradius", 0.0)? as f32;
                camera.focus_distance = Some(p.float("focaldistance", 1e6)? as f32);
            }
            "orthographic" => {
                // The screen window spans [-1, 1] on the shorter side.
                camera.r#type = Some("orthographic".into());
                camera.width = Some(if w >= h { 2.0 * w / h } else { 2.0 } as f32);
                if p.float("lensradius", 0.0)? > 0.0 {
                    self.unsupported(&d.loc, "ortho lens", "Camera \"orthographic\": a lens (a pinhole here)".into())?;
                }
                p.float("focaldistance", 1e6)?;
            }
            other => {
                let msg = format!("Camera \"{other}\" has no equivalent here (a perspective camera of fov 90)");
                self.unsupported(&d.loc, "camera", msg)?;
                p.ignore_all();
            }
        }
        self.unused(&p)?;
        Ok(camera)
    }
}

/// `m` row by row, as the scene format writes a matrix.
fn matrix_rows(m: &DMat4) -> crate::scene::desc::Matrix {
    m.transpose().to_cols_array_2d().map(|r| r.map(|x| x as f32))
}

/// A pbrt name as a TOML table key and material name: letters, digits,
/// '-' and '_' kept, anything else '_'.
fn sanitize(name: &str) -> String {
    let s: String =
        name.chars().map(|c| if c.is_ascii_alphanumeric() || c == '-' || c == '_' { c } else { '_' }).collect();
    if s.is_empty() { "unnamed".into() } else { s }
}

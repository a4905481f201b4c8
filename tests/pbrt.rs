//! pbrt-v4 scenes: the Cornell box written in pbrt's format renders like
//! scenes/cornell-box.toml; `convert` writes TOML scenes that render the
//! same pixels as the .pbrt files; pbrt's conventions (light scale and
//! power, blackbody luminance, spot cones, camera handedness and fov,
//! transforms, instancing, orientation, Attribute defaults) land as pbrt
//! defines them; bad input is one located line and exit status 2, and
//! `--lenient` renders with one warning per kind of thing it left out.
//! The parser's own tests (every directive and parameter type, nested
//! includes, the tokenizer's errors) are beside it in
//! `src/scene/pbrt/parser.rs`.

mod common;
use common::render;
use photon_render::metrics::{LIGHT_THRESHOLD, compare};
use photon_render::scene::desc::{CameraDesc, LightDesc, MaterialDesc, SceneDesc, ShapeDesc};
use photon_render::scene::{Overrides, build, pbrt};
use std::f64::consts::PI;
use std::path::Path;
use std::process::Command;

fn exe() -> Command {
    Command::new(env!("CARGO_BIN_EXE_photon-render"))
}

/// The scene description of pbrt text (world directives after a
/// default camera when `world` is true), read in a folder of its own.
fn desc(text: &str) -> SceneDesc {
    try_desc(text, false).unwrap_or_else(|e| panic!("{e}"))
}

fn try_desc(text: &str, lenient: bool) -> Result<SceneDesc, String> {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("t.pbrt");
    pbrt::convert_text(&path, text, lenient).map(|c| c.desc).map_err(|e| e.to_string())
}

fn close(a: f32, b: f64, what: &str) {
    assert!((f64::from(a) - b).abs() <= 1e-5 * b.abs().max(1.0), "{what}: {a} vs {b}");
}

/// At 64 x 64 and 16 spp with the path tracer: against the TOML scene of
/// the same seed the pbrt file's image differs only where triangles and
/// quads meet the same rays a hair differently (measured 1e-7; allowed
/// 1e-5 mean block error and signed error); against another seed, by no
/// more than one independent pair of TOML renders (seeds 3 and 4)
/// differ, within 1.5 times (the mean of 64 blocks' errors varies by
/// about 13 % between pairs of renders, so 1.5 is some four standard
/// deviations of their ratio).
#[test]
fn the_pbrt_cornell_box_renders_like_the_toml_one() {
    let o = |seed| Overrides {
        width: Some(64),
        height: Some(64),
        spp: Some(16),
        seed: Some(seed),
        integrator: Some("path".into()),
        ..Overrides::default()
    };
    let pbrt_scene = |seed| build::load(&common::root().join("scenes/pbrt/cornell-box.pbrt"), &o(seed)).unwrap();
    let toml_scene = |seed| build::load(&common::shipped("cornell-box.toml"), &o(seed)).unwrap();
    let (p1, t1, t2) = (render(&pbrt_scene(1), 2), render(&toml_scene(1), 2), render(&toml_scene(2), 2));
    let (t3, t4) = (render(&toml_scene(3), 2), render(&toml_scene(4), 2));
    let same = compare(&p1, &t1, None, LIGHT_THRESHOLD).unwrap();
    let across = compare(&p1, &t2, None, LIGHT_THRESHOLD).unwrap().mean_block_error;
    let noise = compare(&t3, &t4, None, LIGHT_THRESHOLD).unwrap().mean_block_error;
    eprintln!(
        "pbrt vs toml cornell box: same seed {} (signed {}), other seed {across}, toml against itself {noise}",
        same.mean_block_error, same.signed_mean_error
    );
    assert!(same.mean_block_error < 1e-5 && same.signed_mean_error.abs() < 1e-5, "{same:?}");
    assert!(across < 1.5 * noise, "{across} vs the toml scene's own {noise}");
}

/// `photon-render convert` of each shipped pbrt scene writes a TOML scene
/// (into another folder, its files named from there) that renders the
/// same pixels as the .pbrt, to 1e-6.
#[test]
fn convert_writes_scenes_that_render_the_same_pixels() {
    let out = tempfile::tempdir().unwrap();
    for name in ["cornell-box", "glass-caustic", "fog-box"] {
        let source = common::root().join(format!("scenes/pbrt/{name}.pbrt"));
        let target = out.path().join(format!("{name}.toml"));
        let status = exe().arg("convert").arg(&source).arg("-o").arg(&target).arg("--quiet").output().unwrap();
        assert!(status.status.success(), "{}", String::from_utf8_lossy(&status.stderr));
        let o = Overrides { width: Some(24), height: Some(16), spp: Some(2), ..Overrides::default() };
        let a = render(&build::load(&source, &o).unwrap(), 2);
        let b = render(&build::load(&target, &o).unwrap(), 2);
        assert_eq!(a.pixels.len(), b.pixels.len());
        for (p, q) in a.pixels.iter().zip(&b.pixels) {
            assert!((*p - *q).abs().max_element() <= 1e-6 * p.abs().max_element().max(1.0), "{name}: {p} vs {q}");
        }
        let text = std::fs::read_to_string(&target).unwrap();
        assert!(text.starts_with("# Converted from"), "{name}");
    }
}

/// Lights as pbrt-v4 makes them: rgb times scale; `power` over 4 pi for a
/// point light, over the cone's solid-angle measure for a spot, over
/// pi times the area for an area light; a blackbody of luminance 1;
/// distant light travelling from "from" to "to" through the transform;
/// a constant infinite light as the background.
#[test]
fn lights_follow_pbrt_v4s_scale_and_power() {
    let d = desc(
        "WorldBegin\n\
         LightSource \"point\" \"rgb I\" [1 2 3] \"float scale\" 2 \"point3 from\" [1 0 0]\n\
         AttributeBegin Translate 0 5 0\n\
           LightSource \"point\" \"rgb I\" [1 1 1] \"float power\" 100\n\
         AttributeEnd\n\
         LightSource \"spot\" \"rgb I\" [1 1 1] \"float power\" 10 \"float coneangle\" 40 \"float conedeltaangle\" 10\n\
         LightSource \"distant\" \"point3 from\" [0 0 0] \"point3 to\" [0 0 1] \"rgb L\" [2 2 2] \"float scale\" 1.5\n\
         LightSource \"infinite\" \"rgb L\" [0.1 0.2 0.3]\n\
         LightSource \"point\" \"blackbody I\" 3000 \"float scale\" 5\n\
         AttributeBegin\n\
           AreaLightSource \"diffuse\" \"rgb L\" [1 1 1] \"float power\" 20\n\
           Shape \"bilinearmesh\" \"point3 P\" [0 0 0  2 0 0  0 0 1  2 0 1]\n\
         AttributeEnd\n",
    );
    let LightDesc::Point { position, intensity } = &d.lights[0] else { panic!() };
    assert_eq!((*position, *intensity), ([1.0, 0.0, 0.0], [2.0, 4.0, 6.0]));
    let LightDesc::Point { position, intensity } = &d.lights[1] else { panic!() };
    assert_eq!(*position, [0.0, 5.0, 0.0]);
    close(intensity[0], 100.0 / (4.0 * PI), "point power");
    let LightDesc::Spot { intensity, cone_angle, falloff_start, .. } = &d.lights[2] else { panic!() };
    let (end, start) = (40f64.to_radians().cos(), 30f64.to_radians().cos());
    close(intensity[0], 10.0 / (2.0 * PI * ((1.0 - start) + (start - end) / 2.0)), "spot power");
    assert_eq!((*cone_angle, *falloff_start), (40.0, 30.0));
    let LightDesc::Directional { direction, irradiance } = &d.lights[3] else { panic!() };
    assert_eq!((*direction, *irradiance), ([0.0, 0.0, 1.0], [3.0, 3.0, 3.0]));
    assert_eq!(d.render.background, [0.1, 0.2, 0.3]);
    let LightDesc::Point { intensity, .. } = &d.lights[4] else { panic!() };
    // Y of linear sRGB (the XYZ matrix's second row).
    let y = 0.212_672_9 * intensity[0] + 0.715_152_2 * intensity[1] + 0.072_175 * intensity[2];
    close(y, 5.0, "blackbody luminance times scale");
    assert!(intensity[0] > intensity[2], "3000 K is red: {intensity:?}");
    let ShapeDesc::Quad { emission: Some(l), .. } = d.shapes.last().unwrap() else { panic!("{:?}", d.shapes) };
    close(l[0], 20.0 / (PI * 2.0), "area power");
}

fn camera(text: &str, w: u32, h: u32) -> CameraDesc {
    desc(&format!("Film \"rgb\" \"integer xresolution\" {w} \"integer yresolution\" {h}\n{text}\nWorldBegin\n")).camera
}

/// pbrt's camera space is left-handed: a plain LookAt sees the world
/// mirrored next to a right-handed camera (forward x up to the right),
/// and a `Scale -1 1 1` before it undoes that; the fov spans the
/// shorter side of the image; the camera's coordinate system is named.
#[test]
fn cameras_are_oriented_and_framed_as_pbrt_frames_them() {
    let plain = camera("LookAt 1 2 3  0 0 0  0 1 0\nCamera \"perspective\" \"float fov\" 50", 200, 100);
    assert!(plain.mirror);
    assert_eq!(plain.position, [1.0, 2.0, 3.0]);
    let dir = glam::Vec3::from(plain.look_at) - glam::Vec3::from(plain.position);
    assert!((dir.normalize() + glam::Vec3::new(1.0, 2.0, 3.0).normalize()).length() < 1e-6);
    close(plain.fov, 50.0, "landscape: vertical fov");
    let flipped = camera("Scale -1 1 1\nLookAt 1 2 3  0 0 0  0 1 0\nCamera \"perspective\" \"float fov\" 50", 100, 200);
    assert!(!flipped.mirror);
    close(flipped.fov, 2.0 * (25f64.to_radians().tan() * 2.0).atan().to_degrees(), "portrait: fov across");
    let lens = camera("Camera \"perspective\" \"float lensradius\" 0.1 \"float focaldistance\" 3", 10, 10);
    assert_eq!((lens.aperture, lens.focus_distance), (0.1, Some(3.0)));
    // CoordSysTransform "camera" puts a light at the eye.
    let d = desc(
        "LookAt 0 0 5  0 0 0  0 1 0\nCamera \"perspective\"\nWorldBegin\n\
         AttributeBegin CoordSysTransform \"camera\" LightSource \"point\" AttributeEnd\n",
    );
    let LightDesc::Point { position, .. } = &d.lights[0] else { panic!() };
    assert!((glam::Vec3::from(*position) - glam::Vec3::new(0.0, 0.0, 5.0)).length() < 1e-5, "{position:?}");
}

/// Transforms compose as pbrt composes them (each post-multiplies; a
/// Transform's numbers are its columns); objects are instanced with the
/// instance's transform after the definition's; ReverseOrientation and
/// mirroring transforms turn which side of a surface is its front;
/// Attribute "shape" sets defaults.
#[test]
fn transforms_instances_orientation_and_defaults() {
    let d = desc(
        "WorldBegin\n\
         AttributeBegin Translate 1 0 0 Scale 2 2 2 Shape \"sphere\" \"float radius\" 0.5 AttributeEnd\n\
         AttributeBegin Transform [1 0 0 0  0 1 0 0  0 0 1 0  0 3 0 1] ConcatTransform [2 0 0 0  0 2 0 0  0 0 2 0  0 0 0 1]\n\
           Shape \"sphere\" AttributeEnd\n\
         ObjectBegin \"ball\" Translate 0 0 1 Shape \"sphere\" ObjectEnd\n\
         AttributeBegin Translate 5 0 0 ObjectInstance \"ball\" AttributeEnd\n\
         Attribute \"shape\" \"float radius\" 0.25\n\
         Shape \"sphere\"\n\
         AttributeBegin ReverseOrientation\n\
           Shape \"trianglemesh\" \"point3 P\" [0 0 0  1 0 0  0 1 0] \"integer indices\" [0 1 2]\n\
         AttributeEnd\n\
         Shape \"trianglemesh\" \"point3 P\" [0 0 0  1 0 0  0 1 0] \"integer indices\" [0 1 2]\n\
         AttributeBegin Scale -1 1 1 Shape \"bilinearmesh\" \"point3 P\" [0 0 0  1 0 0  0 1 0  1 1 0] AttributeEnd\n",
    );
    let spheres: Vec<([f64; 3], f64)> = d
        .shapes
        .iter()
        .filter_map(|s| if let ShapeDesc::Sphere { center, radius, .. } = s { Some((*center, *radius)) } else { None })
        .collect();
    assert_eq!(
        spheres,
        [([1.0, 0.0, 0.0], 1.0), ([0.0, 3.0, 0.0], 2.0), ([5.0, 0.0, 1.0], 1.0), ([0.0, 0.0, 0.0], 0.25)]
    );
    let tris: Vec<&Vec<u32>> = d
        .shapes
        .iter()
        .filter_map(|s| if let ShapeDesc::Triangles { indices, .. } = s { Some(indices) } else { None })
        .collect();
    assert_eq!(tris, [&vec![0, 2, 1], &vec![0, 1, 2]], "ReverseOrientation turns the winding");
    let Some(ShapeDesc::Quad { edge_u, edge_v, .. }) = d.shapes.last() else { panic!() };
    // Mirrored in x: pbrt's front stays +z (the object's, turned by the
    // mirror and back), so ours is u x v = +z.
    let n = glam::Vec3::from(*edge_u).cross(glam::Vec3::from(*edge_v));
    assert!(n.z > 0.0, "u {edge_u:?} v {edge_v:?}");
}

/// Materials map to their closest equivalents: diffuse, smooth
/// dielectric (a named glass at 550 nm), smooth and rough conductors
/// (named metals by their RGB index; a reflectance as pbrt-v4 makes an
/// index of it, eta 1 and k = 2 sqrt(r / (1 - r)); roughness remapped to
/// alpha = sqrt),
/// coateddiffuse as cook-torrance (listed as a change), interface, and a
/// medium inside a shape.
#[test]
fn materials_and_media_map_to_their_equivalents() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("m.pbrt");
    let text = "WorldBegin\n\
         MakeNamedMedium \"fog\" \"string type\" \"homogeneous\" \"rgb sigma_a\" [1 1 1] \"rgb sigma_s\" [2 2 2] \"float scale\" 0.5\n\
         MakeNamedMaterial \"a\" \"string type\" \"diffuse\" \"rgb reflectance\" [0.1 0.2 0.3]\n\
         MakeNamedMaterial \"b\" \"string type\" \"dielectric\" \"spectrum eta\" \"glass-BK7\"\n\
         MakeNamedMaterial \"c\" \"string type\" \"conductor\" \"spectrum eta\" \"metal-Au-eta\" \"spectrum k\" \"metal-Au-k\"\n\
         MakeNamedMaterial \"d\" \"string type\" \"conductor\" \"rgb reflectance\" [0.9 0.5 0.1] \"float roughness\" 0.04\n\
         MakeNamedMaterial \"e\" \"string type\" \"coateddiffuse\" \"rgb reflectance\" [0.5 0.5 0.5] \"float roughness\" 0.01\n\
         NamedMaterial \"a\"\n\
         AttributeBegin MediumInterface \"fog\" \"\" Material \"interface\" Shape \"sphere\" AttributeEnd\n";
    let c = pbrt::convert_text(&path, text, false).unwrap();
    let m = &c.desc.materials;
    assert!(matches!(m["a"], MaterialDesc::Diffuse { albedo: [0.1, 0.2, 0.3], texture: None }));
    let MaterialDesc::Dielectric { ior, .. } = m["b"] else { panic!() };
    close(ior, 1.5185, "BK7 at 550 nm");
    let MaterialDesc::Conductor { eta: Some(eta), k: Some(k), roughness: 0.0, .. } = m["c"] else {
        panic!("{:?}", m["c"])
    };
    assert_eq!((eta, k), ([0.143, 0.374, 1.442], [3.983, 2.385, 1.603]));
    let MaterialDesc::Conductor { eta: Some(eta), k: Some(k), roughness, .. } = m["d"] else { panic!() };
    // F0 = k^2 / (4 + k^2) with eta 1 gives back the reflectance.
    for (c, r) in [0.9f32, 0.5, 0.1].iter().enumerate() {
        assert!(eta[c] == 1.0 && (k[c] * k[c] / (4.0 + k[c] * k[c]) - r).abs() < 1e-5, "{k:?}");
    }
    close(roughness, 0.2, "alpha = sqrt(0.04)");
    assert!(matches!(m["e"], MaterialDesc::CookTorrance { .. }));
    assert!(c.changes.iter().any(|l| l.contains("coateddiffuse")), "{:?}", c.changes);
    let ShapeDesc::Sphere { material, interior, .. } = &c.desc.shapes[0] else { panic!() };
    assert!(matches!(m[material.as_str()], MaterialDesc::Interface {}));
    assert_eq!(interior.as_deref(), Some("fog"));
    let photon_render::scene::desc::MediumDesc::Homogeneous { sigma_a, sigma_s, .. } = &c.desc.media["fog"] else {
        panic!()
    };
    assert_eq!((*sigma_a, *sigma_s), ([0.5; 3], [1.0; 3]));
}

/// Bad input: one line naming the file, line and column (or the
/// directive), exit status 2, and no image written.
#[test]
fn bad_input_is_one_located_line_and_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let cases: &[(&str, &str, &str)] = &[
        ("unterminated", "WorldBegin\nShape \"sphere\" \"string name\" \"abc\n", "2:30: unterminated string"),
        ("directive", "WorldBegin\nFrobnicate 1 2\n", "2:1: unknown directive \"Frobnicate\""),
        (
            "type",
            "WorldBegin\nShape \"sphere\" \"string radius\" \"abc\"\n",
            "2:16: Shape \"sphere\": parameter \"radius\" must be a float",
        ),
        ("include", "WorldBegin\nInclude \"nowhere.pbrt\"\n", "2:1: Include \"nowhere.pbrt\": cannot read"),
        (
            "attribute",
            "WorldBegin\nAttributeBegin\nAttributeEnd\nAttributeEnd\n",
            "4:1: AttributeEnd without its AttributeBegin",
        ),
        ("unknown", "WorldBegin\nShape \"curve\"\n", "2:1: Shape \"curve\" is not read here"),
        (
            "param",
            "WorldBegin\nShape \"sphere\" \"float wobble\" 2\n",
            "2:16: Shape \"sphere\": parameter \"float wobble\" is not supported",
        ),
        ("order", "WorldBegin\nCamera \"perspective\"\n", "2:1: Camera after WorldBegin"),
        ("material", "WorldBegin\nNamedMaterial \"nope\"\n", "2:1: NamedMaterial: no material \"nope\""),
        ("unclosed", "WorldBegin\nAttributeBegin\nShape \"sphere\"\n", "2:1: this AttributeBegin is never closed"),
        (
            "nesting",
            "WorldBegin\nObjectBegin \"o\"\nAttributeEnd\n",
            "3:1: AttributeEnd closes the ObjectBegin at line 2",
        ),
        (
            "twice",
            "WorldBegin\nShape \"sphere\" \"float radius\" [1 2]\n",
            "2:1: Shape \"sphere\": parameter \"radius\" needs one value",
        ),
    ];
    for (name, text, says) in cases {
        let path = dir.path().join(format!("{name}.pbrt"));
        std::fs::write(&path, text).unwrap();
        let image = dir.path().join(format!("{name}.png"));
        let out = exe().arg(&path).arg("-o").arg(&image).arg("--quiet").output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{name}: {stderr}");
        assert_eq!(stderr.lines().count(), 1, "{name}: {stderr}");
        assert!(stderr.contains(&format!("{name}.pbrt:{says}")), "{name}: {stderr}");
        assert!(!image.exists(), "{name}: an image was written");
    }
}

/// `--lenient` renders what the strict reader refuses, with a stated
/// substitute and one warning per kind of thing left out, however many
/// times it occurs.
#[test]
fn lenient_reading_warns_once_per_kind() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("lenient.pbrt");
    std::fs::write(
        &path,
        "Film \"rgb\" \"integer xresolution\" 8 \"integer yresolution\" 8\nWorldBegin\n\
         LightSource \"point\" \"point3 from\" [0 0 -2]\n\
         Shape \"curve\"\nShape \"curve\" \"float width\" 2\nMaterial \"hair\"\nShape \"sphere\" \"float wobble\" 1\n",
    )
    .unwrap();
    let strict = exe().arg(&path).arg("-o").arg(dir.path().join("a.png")).arg("--quiet").output().unwrap();
    assert_eq!(strict.status.code(), Some(2));
    let out =
        exe().arg(&path).arg("-o").arg(dir.path().join("b.png")).arg("--quiet").arg("--lenient").output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    let warnings: Vec<&str> = stderr.lines().filter(|l| l.contains("warning")).collect();
    assert_eq!(warnings.len(), 3, "curve, hair, wobble: {stderr}");
    assert!(dir.path().join("b.png").exists());
}

/// With no -o, the image goes where the Film's "filename" says.
#[test]
fn the_film_names_the_default_output() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("film.pbrt");
    std::fs::write(
        &path,
        "Film \"rgb\" \"integer xresolution\" 4 \"integer yresolution\" 4 \"string filename\" \"named.png\"\n\
         Sampler \"independent\" \"integer pixelsamples\" 1\nWorldBegin\nShape \"sphere\"\n",
    )
    .unwrap();
    let out = exe().current_dir(dir.path()).arg(&path).arg("--quiet").output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(dir.path().join("named.png").exists());
    assert!(Path::new(&dir.path().join("named.png")).metadata().unwrap().len() > 0);
}

/// A truncated PLY file named by a plymesh: exit 2, one line naming the
/// PLY file, no image.
#[test]
fn a_truncated_ply_file_is_one_line_and_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let ply = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n\
               element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n";
    std::fs::write(dir.path().join("cut.ply"), ply).unwrap();
    let path = dir.path().join("cut.pbrt");
    std::fs::write(&path, "WorldBegin\nShape \"plymesh\" \"string filename\" \"cut.ply\"\n").unwrap();
    let image = dir.path().join("cut.png");
    let out = exe().arg(&path).arg("-o").arg(&image).arg("--quiet").output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(stderr.contains("cut.ply") && stderr.contains("cannot be read"), "{stderr}");
    assert!(!image.exists());
}

/// A plymesh is read in place (its file named relative to a converted
/// scene written elsewhere), placed by the transform, and renders as
/// the same triangles written inline.
#[test]
fn ply_meshes_render_as_the_same_triangles_inline() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir(dir.path().join("meshes")).unwrap();
    let ply = "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n\
               element face 1\nproperty list uchar int vertex_indices\nend_header\n\
               -1 -1 0\n1 -1 0\n1 1 0\n-1 1 0\n4 0 1 2 3\n";
    std::fs::write(dir.path().join("meshes/square.ply"), ply).unwrap();
    let head = "Film \"rgb\" \"integer xresolution\" 16 \"integer yresolution\" 16\nSampler \"independent\" \"integer pixelsamples\" 4\n\
                LookAt 0 0 5  0 0 0  0 1 0\nCamera \"perspective\" \"float fov\" 40\nWorldBegin\n\
                LightSource \"point\" \"point3 from\" [0 0 3] \"rgb I\" [5 5 5]\nTranslate 0.2 0 0\n";
    let by_ply = format!("{head}Shape \"plymesh\" \"string filename\" \"meshes/square.ply\"\n");
    let inline = format!(
        "{head}Shape \"trianglemesh\" \"point3 P\" [-1 -1 0  1 -1 0  1 1 0  -1 1 0] \"integer indices\" [0 1 2  0 2 3]\n"
    );
    std::fs::write(dir.path().join("ply.pbrt"), by_ply).unwrap();
    std::fs::write(dir.path().join("inline.pbrt"), inline).unwrap();
    let o = Overrides::default();
    let a = render(&build::load(&dir.path().join("ply.pbrt"), &o).unwrap(), 2);
    let b = render(&build::load(&dir.path().join("inline.pbrt"), &o).unwrap(), 2);
    assert!(a.pixels.iter().any(|p| p.y > 0.0));
    assert_eq!(a.pixels, b.pixels);
    let out = dir.path().join("elsewhere");
    std::fs::create_dir(&out).unwrap();
    let target = out.join("ply.toml");
    let status =
        exe().arg("convert").arg(dir.path().join("ply.pbrt")).arg("-o").arg(&target).arg("--quiet").output().unwrap();
    assert!(status.status.success(), "{}", String::from_utf8_lossy(&status.stderr));
    let text = std::fs::read_to_string(&target).unwrap();
    // Named from the converted scene's folder: up one, into meshes/.
    let rel = ["..", "meshes", "square.ply"].join("/");
    assert!(text.contains(&format!("file = \"{rel}\"")), "{text}");
    assert_eq!(render(&build::load(&target, &o).unwrap(), 2).pixels, a.pixels);
}

/// What pbrt-v4 does at the edges: a repeated parameter's last value
/// counts; `Option` and `ActiveTransform` parse; media with dotted names
/// are found; an area light's `power` spreads over the transformed area;
/// instanced and interface shapes do not emit; a candle's blackbody
/// (outside sRGB) is clipped, not refused.
#[test]
fn pbrt_edge_cases() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("e.pbrt");
    let text = "Option \"bool disablepixeljitter\" true\nOption \"seed\" 7\n\
         ActiveTransform EndTime\nTranslate 100 0 0\nActiveTransform All\n\
         WorldBegin\n\
         MakeNamedMedium \"fog.001\" \"string type\" \"homogeneous\" \"rgb sigma_a\" [1 1 1] \"rgb sigma_s\" [1 1 1]\n\
         AttributeBegin MediumInterface \"fog.001\" \"\" Material \"interface\" Shape \"sphere\" \"float radius\" 1 \"float radius\" 2 AttributeEnd\n\
         AttributeBegin Scale 2 2 2\n\
           AreaLightSource \"diffuse\" \"rgb L\" [1 1 1] \"float power\" 10\n\
           Shape \"trianglemesh\" \"point3 P\" [0 0 0  1 0 0  0 1 0] \"integer indices\" [0 1 2]\n\
           ObjectBegin \"lamp\" Shape \"sphere\" ObjectEnd\n\
         AttributeEnd\n\
         ObjectInstance \"lamp\"\n\
         LightSource \"point\" \"blackbody I\" 1800\n";
    let c = pbrt::convert_text(&path, text, true).unwrap();
    let d = &c.desc;
    assert_eq!(d.render.seed, 7);
    let ShapeDesc::Sphere { radius, interior, emission, .. } = &d.shapes[0] else { panic!("{:?}", d.shapes) };
    assert_eq!((*radius, interior.as_deref(), *emission), (2.0, Some("fog_001"), None));
    let ShapeDesc::Triangles { emission: Some(l), .. } = &d.shapes[1] else { panic!("{:?}", d.shapes[1]) };
    // The triangle's area in the world: 0.5 x 2 x 2 = 2.
    close(l[0], 10.0 / (PI * 2.0), "power over the world area");
    let ShapeDesc::Sphere { emission, .. } = &d.shapes[2] else { panic!() };
    assert_eq!(*emission, None, "instances do not emit");
    let LightDesc::Point { intensity, .. } = &d.lights[0] else { panic!() };
    assert!(intensity.iter().all(|&c| c >= 0.0) && intensity[0] > intensity[1], "{intensity:?}");
    assert!(c.changes.iter().any(|l| l.contains("disablepixeljitter")), "{:?}", c.changes);
    // The EndTime translate moved nothing.
    assert_eq!(d.camera.position, [0.0, 0.0, 0.0]);
}

/// `ActiveTransform EndTime` lasts to its AttributeEnd and is reset at
/// WorldBegin, as pbrt keeps it in the graphics state; a tiny (but
/// invertible) scale is not taken for a singular one.
#[test]
fn motion_flags_end_with_their_attribute_and_tiny_scales_load() {
    // Strict reading refuses ActiveTransform (motion is not rendered).
    let strict = try_desc("AttributeBegin ActiveTransform EndTime AttributeEnd\nWorldBegin\n", false);
    assert!(strict.unwrap_err().contains("motion blur"));
    let lenient = try_desc(
        "AttributeBegin ActiveTransform EndTime AttributeEnd\nWorldBegin\nTranslate 5 0 0\nLightSource \"point\"\n",
        true,
    )
    .unwrap();
    let LightDesc::Point { position, .. } = &lenient.lights[0] else { panic!() };
    assert_eq!(*position, [5.0, 0.0, 0.0]);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("tiny.pbrt");
    let text = "WorldBegin\nLightSource \"point\" \"point3 from\" [0 0 1]\nScale 1e-4 1e-4 1e-4\n\
                Shape \"trianglemesh\" \"point3 P\" [0 0 0  1 0 0  0 1 0] \"integer indices\" [0 1 2]\n";
    build::parse_pbrt(&path, text, &Overrides::default()).unwrap();
}

/// The winding-weighted normal and total area of a converted triangle
/// shape, in the world.
fn triangles_area_normal(shape: &ShapeDesc) -> (f64, [f64; 3]) {
    let ShapeDesc::Triangles { positions, indices, transform, .. } = shape else { panic!("{shape:?}") };
    let m =
        transform.unwrap_or([[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]]);
    let world = |p: [f32; 3]| -> [f64; 3] {
        let mut out = [0.0; 3];
        for (r, o) in out.iter_mut().enumerate() {
            *o = (0..3).map(|c| f64::from(m[r][c]) * f64::from(p[c])).sum::<f64>() + f64::from(m[r][3]);
        }
        out
    };
    let (mut area, mut n) = (0.0, [0.0f64; 3]);
    for t in indices.chunks_exact(3) {
        let [a, b, c] = [t[0], t[1], t[2]].map(|i| world(positions[i as usize]));
        let (u, v) = ([b[0] - a[0], b[1] - a[1], b[2] - a[2]], [c[0] - a[0], c[1] - a[1], c[2] - a[2]]);
        let w = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]];
        area += 0.5 * (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt();
        for k in 0..3 {
            n[k] += w[k];
        }
    }
    (area, n)
}

/// Disks and cylinders become triangle meshes of the quadric's exact
/// area (so an emitter keeps its power), facing pbrt's way (a disk's +z,
/// turned by ReverseOrientation; a cylinder's outside); `power` divides
/// by pi times pbrt's object-space area, and by two more for a two-sided
/// emitter; loopsubdiv keeps its control mesh and levels, and the scene
/// refines it (4^levels triangles).
#[test]
fn disks_cylinders_subdivision_surfaces_and_two_sided_emitters() {
    let d = desc(
        "WorldBegin\n\
         AttributeBegin Translate 0 0 5 ReverseOrientation\n\
           AreaLightSource \"diffuse\" \"rgb L\" [1 1 1] \"float power\" 100\n\
           Shape \"disk\" \"float radius\" 2\n\
         AttributeEnd\n\
         AttributeBegin Scale 2 2 2\n\
           AreaLightSource \"diffuse\" \"rgb L\" [1 1 1] \"float power\" 100 \"bool twosided\" true\n\
           Shape \"cylinder\" \"float radius\" 0.5 \"float zmin\" 0 \"float zmax\" 3\n\
         AttributeEnd\n\
         Shape \"disk\" \"float radius\" 1 \"float innerradius\" 0.5 \"float phimax\" 180 \"float height\" 1\n\
         Shape \"loopsubdiv\" \"integer levels\" 3 \"point3 P\" [1 1 1  -1 -1 1  -1 1 -1  1 -1 -1]\n\
           \"integer indices\" [0 1 2  0 3 1  0 2 3  1 3 2]\n",
    );
    let (area, n) = triangles_area_normal(&d.shapes[0]);
    assert!((area - PI * 4.0).abs() < 1e-4 * area, "disk area {area}");
    assert!(n[2] < 0.0 && n[0].abs() < 1e-6 * area && n[1].abs() < 1e-6 * area, "reversed disk faces down: {n:?}");
    let ShapeDesc::Triangles { emission: Some(l), two_sided: false, .. } = &d.shapes[0] else { panic!() };
    close(l[0], 100.0 / (PI * PI * 4.0), "disk power over pi times its area");
    // The cylinder: area 2 pi r h in its own space (pbrt's measure), four
    // times that in the world; two-sided, so power / (2 pi A).
    let (area, _) = triangles_area_normal(&d.shapes[1]);
    assert!((area - 4.0 * 0.5 * 3.0 * 2.0 * PI).abs() < 1e-4 * area, "cylinder area {area}");
    let ShapeDesc::Triangles { emission: Some(l), two_sided: true, normals: Some(_), .. } = &d.shapes[1] else {
        panic!("{:?}", d.shapes[1])
    };
    close(l[0], 100.0 / (2.0 * PI * 0.5 * 3.0 * 2.0 * PI), "two-sided cylinder power");
    // Half an annulus: (pi / 2)(1 - 1/4).
    let (area, n) = triangles_area_normal(&d.shapes[2]);
    assert!((area - 0.5 * PI * 0.75).abs() < 1e-4 * area && n[2] > 0.0, "half annulus {area} {n:?}");
    let ShapeDesc::Triangles { subdivision: Some(3), indices, .. } = &d.shapes[3] else { panic!("{:?}", d.shapes[3]) };
    assert_eq!(indices.len(), 12);
    // Built: the tetrahedron refined three times, and two-sided emission
    // carried to the light.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("s.pbrt");
    std::fs::write(
        &path,
        "WorldBegin\nAreaLightSource \"diffuse\" \"bool twosided\" true\n\
         Shape \"loopsubdiv\" \"integer levels\" 3 \"point3 P\" [1 1 1  -1 -1 1  -1 1 -1  1 -1 -1]\n\
         \"integer indices\" [0 1 2  0 3 1  0 2 3  1 3 2]\n",
    )
    .unwrap();
    let loaded = build::load(&path, &Overrides::default()).unwrap();
    let photon_render::shape::Geometry::Mesh(mesh) = &loaded.scene.geometry[0] else { panic!() };
    assert_eq!(mesh.triangles.len(), 4 * 64);
    assert!(loaded.scene.shapes[0].two_sided);
    // Too many levels is a located error.
    let e = try_desc("WorldBegin\nShape \"loopsubdiv\" \"integer levels\" 12 \"point3 P\" [0 0 0 1 0 0 0 1 0] \"integer indices\" [0 1 2]\n", false)
        .unwrap_err();
    assert!(e.contains("t.pbrt:2:") && e.contains("levels"), "{e}");
}

/// A spectrum named by a file is read from it (wavelength-value pairs,
/// `#` comments): a conductor's eta and k give its F0 per wavelength, so
/// a gold-like pair reflects red over blue; a file that is not pairs of
/// numbers is a located error naming the file.
#[test]
fn spectra_are_read_from_files() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("eta.spd"), "# eta\n400 1.5\n500 0.9\n600 0.25\n700 0.16\n").unwrap();
    std::fs::write(dir.path().join("k.spd"), "400 1.9 500 1.9 600 3.0 700 4.0\n").unwrap();
    std::fs::write(dir.path().join("bad.spd"), "400 1.9 500\n").unwrap();
    let path = dir.path().join("t.pbrt");
    let text = "WorldBegin\nMaterial \"conductor\" \"spectrum eta\" \"eta.spd\" \"spectrum k\" \"k.spd\"\n\
                Shape \"sphere\"\n";
    let c = pbrt::convert_text(&path, text, false).unwrap();
    let (eta, k) = c
        .desc
        .materials
        .values()
        .find_map(
            |m| if let MaterialDesc::Conductor { eta: Some(e), k: Some(k), .. } = m { Some((*e, *k)) } else { None },
        )
        .unwrap_or_else(|| panic!("{:?}", c.desc.materials));
    let f0: Vec<f32> =
        (0..3).map(|i| ((eta[i] - 1.0).powi(2) + k[i] * k[i]) / ((eta[i] + 1.0).powi(2) + k[i] * k[i])).collect();
    assert!(f0[0] > f0[1] && f0[1] > f0[2], "{f0:?}");
    let bad = text.replace("k.spd", "bad.spd");
    let e = pbrt::convert_text(&path, &bad, false).unwrap_err().to_string();
    assert!(e.contains("t.pbrt:2:") && e.contains("bad.spd") && e.contains("pairs"), "{e}");
}

/// Image textures: "imagemap" becomes a `[textures]` entry with its
/// parameters (pbrt's default encoding: sRGB for a PNG, linear for
/// anything else), a "scale" of one by a constant scales it, "texture
/// reflectance" of a diffuse (or coateddiffuse) material names it, and a
/// trianglemesh's "uv" are carried to its `uvs`. An unknown wrap is a
/// located error; another mapping than uv is refused.
#[test]
fn image_textures_and_texture_coordinates_are_carried() {
    let d = desc(
        "WorldBegin\n\
         Texture \"grid\" \"spectrum\" \"imagemap\" \"string filename\" \"lines.png\" \"float uscale\" 2 \"float vdelta\" 0.5\n\
           \"string wrap\" \"clamp\" \"bool invert\" true\n\
         Texture \"sgrid\" \"spectrum\" \"scale\" \"float scale\" 0.5 \"texture tex\" \"grid\"\n\
         Texture \"hdr\" \"spectrum\" \"imagemap\" \"string filename\" \"sky.exr\"\n\
         Material \"diffuse\" \"texture reflectance\" \"sgrid\"\n\
         Shape \"trianglemesh\" \"point2 uv\" [0 0 5 0 5 5 0 5] \"integer indices\" [0 1 2 2 3 0]\n\
           \"point3 P\" [-1 -1 0 1 -1 0 1 1 0 -1 1 0]\n\
         Material \"coateddiffuse\" \"texture reflectance\" \"hdr\"\n\
         Shape \"sphere\"\n",
    );
    let grid = &d.textures["grid"];
    assert_eq!((grid.uscale, grid.vscale, grid.udelta, grid.vdelta), (2.0, 1.0, 0.0, 0.5));
    assert_eq!((grid.wrap.as_str(), grid.encoding.as_str(), grid.invert), ("clamp", "srgb", true));
    assert!(grid.file.ends_with("lines.png"));
    assert_eq!(d.textures["sgrid"].scale, [0.5; 3]);
    assert_eq!(d.textures["hdr"].encoding, "linear");
    let ShapeDesc::Triangles { uvs: Some(uvs), material, .. } = &d.shapes[0] else { panic!("{:?}", d.shapes[0]) };
    assert_eq!(uvs[2], [5.0, 5.0]);
    let MaterialDesc::Diffuse { texture: Some(t), .. } = &d.materials[material] else { panic!("{:?}", d.materials) };
    assert_eq!(t, "sgrid");
    let ShapeDesc::Sphere { material, .. } = &d.shapes[1] else { panic!() };
    assert!(matches!(&d.materials[material], MaterialDesc::CookTorrance { texture: Some(t), .. } if t == "hdr"));
    let e = try_desc("WorldBegin\nTexture \"a\" \"spectrum\" \"imagemap\" \"string filename\" \"a.png\" \"string wrap\" \"mirror\"\n", false)
        .unwrap_err();
    assert!(e.contains("t.pbrt:2:") && e.contains("wrap"), "{e}");
    let e = try_desc("WorldBegin\nTexture \"a\" \"spectrum\" \"imagemap\" \"string filename\" \"a.png\" \"string mapping\" \"spherical\"\n", false)
        .unwrap_err();
    assert!(e.contains("mapping") && e.contains("--lenient"), "{e}");
}

/// An image "infinite" light becomes an "environment" light: pbrt-v4's
/// equal-area layout, the transform at the directive, `scale` and
/// `illuminance`; with a constant one as well it is refused (lenient:
/// the constant is left out). Rough glass keeps its roughness as GGX
/// alpha (the square root under `remaproughness`, as given without).
#[test]
fn environment_maps_and_rough_glass_are_carried() {
    let d = desc(
        "WorldBegin\n\
         AttributeBegin Rotate -90 1 0 0\n\
           LightSource \"infinite\" \"string filename\" \"sky.exr\" \"float scale\" 1.4 \"float illuminance\" 3\n\
         AttributeEnd\n\
         Material \"dielectric\" \"float roughness\" 0.04\n\
         Shape \"sphere\"\n\
         Material \"dielectric\" \"float roughness\" 0.2 \"bool remaproughness\" false\n\
         Shape \"sphere\" \"float radius\" 2\n",
    );
    let LightDesc::Environment { file, layout, scale, illuminance, transform: Some(m), .. } = &d.lights[0] else {
        panic!("{:?}", d.lights)
    };
    assert!(file.ends_with("sky.exr"));
    // pbrt-v4 renders its maps at twice the illuminance asked for.
    assert_eq!((layout.as_str(), *scale, *illuminance), ("equal-area", [1.4f32; 3], Some(6.0)));
    // Rotate -90 about x takes the map's +z to the world's +y.
    let up = [m[0][2], m[1][2], m[2][2]];
    assert!((up[1] - 1.0).abs() < 1e-6 && up[0].abs() < 1e-6 && up[2].abs() < 1e-6, "{m:?}");
    let roughness: Vec<f32> = d
        .shapes
        .iter()
        .map(|s| match s {
            ShapeDesc::Sphere { material, .. } => match &d.materials[material] {
                MaterialDesc::Dielectric { roughness, .. } => *roughness,
                other => panic!("{other:?}"),
            },
            other => panic!("{other:?}"),
        })
        .collect();
    assert!((roughness[0] - 0.2).abs() < 1e-6 && (roughness[1] - 0.2).abs() < 1e-6, "{roughness:?}");
    let both = "WorldBegin\nLightSource \"infinite\" \"rgb L\" [1 1 1]\nLightSource \"infinite\" \"string filename\" \"sky.exr\"\n";
    let e = try_desc(both, false).unwrap_err();
    assert!(e.contains("t.pbrt:2:") && e.contains("constant"), "{e}");
    let lenient = try_desc(both, true).unwrap();
    assert_eq!(lenient.render.background, [0.0; 3]);
}

/// A NamedMaterial may come before its MakeNamedMaterial, as pbrt-v4
/// makes its named materials after reading the whole file; the later
/// definition is then passed over, and one defined twice is still an
/// error.
#[test]
fn named_materials_may_be_used_before_their_definition() {
    let d = desc(
        "WorldBegin\nNamedMaterial \"late\"\nShape \"sphere\"\n\
         MakeNamedMaterial \"late\" \"string type\" \"diffuse\" \"rgb reflectance\" [0.1 0.2 0.3]\n",
    );
    let ShapeDesc::Sphere { material, .. } = &d.shapes[0] else { panic!() };
    assert!(
        matches!(d.materials[material], MaterialDesc::Diffuse { albedo: [0.1, 0.2, 0.3], .. }),
        "{:?}",
        d.materials
    );
    let twice = "WorldBegin\nNamedMaterial \"late\"\n\
         MakeNamedMaterial \"late\" \"string type\" \"diffuse\"\nMakeNamedMaterial \"late\" \"string type\" \"diffuse\"\n";
    let e = try_desc(twice, false).unwrap_err();
    assert!(e.contains("t.pbrt:4:") && e.contains("twice"), "{e}");
}

/// ReverseOrientation on a PLY mesh turns its front side (`flip`), and a
/// flipped mesh's triangles face the other way once built.
#[test]
fn reversed_ply_meshes_are_flipped() {
    let d = desc(
        "WorldBegin\nAttributeBegin ReverseOrientation Shape \"plymesh\" \"string filename\" \"m.ply\" AttributeEnd\n",
    );
    assert!(matches!(d.shapes[0], ShapeDesc::Mesh { flip: true, .. }), "{:?}", d.shapes[0]);
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("t.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    let scene = |flip: bool| {
        let text = format!(
            "[camera]\nposition = [0, 0, 3]\nlook_at = [0, 0, 0]\n[materials.m]\ntype = \"diffuse\"\n\
             [[shapes]]\ntype = \"mesh\"\nfile = \"t.obj\"\nflip = {flip}\nmaterial = \"m\"\nemission = [1, 1, 1]\n"
        );
        photon_render::scene::parse(&dir.path().join("s.toml"), &text, &Overrides::default()).unwrap()
    };
    let normal = |flip| {
        let loaded = scene(flip);
        let photon_render::shape::Geometry::Mesh(m) = &loaded.scene.geometry[0] else { panic!() };
        m.triangle(0).cross().z
    };
    assert!(normal(false) > 0.0 && normal(true) < 0.0);
}

/// A material's "normalmap" becomes a linear `[textures]` image named as
/// the `normal_map` of its shapes; the same material without one stays
/// apart from it.
#[test]
fn normal_maps_follow_their_material_to_its_shapes() {
    let d = desc(
        "WorldBegin\nMaterial \"diffuse\" \"string normalmap\" \"n.png\"\nShape \"sphere\"\n\
         Material \"diffuse\"\nShape \"sphere\" \"float radius\" 2\n",
    );
    let ShapeDesc::Sphere { normal_map: Some(t), material: with, .. } = &d.shapes[0] else { panic!("{:?}", d.shapes) };
    assert_eq!(d.textures[t].encoding, "linear");
    assert!(d.textures[t].file.ends_with("n.png"));
    let ShapeDesc::Sphere { normal_map: None, material: without, .. } = &d.shapes[1] else { panic!() };
    assert_ne!(with, without);
}

//! Bad input never crashes the loader: thousands of random mutations of
//! every shipped scene go through it, and each comes back either as a
//! scene or as a scene error naming the file (with a line inside it when
//! it has one); random and mutated bytes go through the OBJ, MERL and
//! PLY readers, which return a mesh, a BRDF or a message. A panic anywhere
//! fails the test with the input that caused it. One scene in
//! `RENDER_EVERY` that loads is also rendered, tiny, which must not panic
//! either. The shipped pbrt-v4 scenes (and the files they include) go
//! through the pbrt reader the same way, strictly and leniently. The
//! mutator is seeded: a failure reproduces.
//!
//! The case counts are sized to run in about 80 s on a 2-core machine.

mod common;
use photon_render::error::Error;
use photon_render::math::{Mat3, Mat4};
use photon_render::sampling::{Pass, Rng};
use photon_render::scene::{Overrides, build};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::Path;

/// Mutated scenes per shipped scene.
const CASES_PER_SCENE: u64 = 1500;
/// Of the mutated scenes that load, one in this many is rendered.
const RENDER_EVERY: u64 = 40;
/// Mutated OBJ and MERL inputs each.
const BYTE_CASES: u64 = 3000;

/// A tetrahedron with normals: stands in for the scenes' meshes, so that
/// each case loads in microseconds.
const SMALL_OBJ: &str = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nvn 0 0 -1\nvn 1 0 0\nvn 0 1 0\nvn 0 0 1\n\
f 1//1 3//3 2//2\nf 1//1 2//2 4//4\nf 1//1 4//4 3//3\nf 2//2 3//3 4//4\n";

/// A PLY file of a quad and a triangle with normals.
const SMALL_PLY: &str = "ply\nformat ascii 1.0\nelement vertex 5\nproperty float x\nproperty float y\nproperty float z\n\
property float nx\nproperty float ny\nproperty float nz\nelement face 2\nproperty list uchar int vertex_indices\n\
end_header\n0 0 0 0 0 1\n1 0 0 0 0 1\n1 1 0 0 0 1\n0 1 0 0 0 1\n0 0 1 0 0 1\n4 0 1 2 3\n3 0 1 4\n";

const NUMBERS: &[&str] = &[
    "0",
    "-1",
    "1",
    "0.5",
    "-0.0",
    "1e39",
    "-1e39",
    "1e-45",
    "1e308",
    "nan",
    "inf",
    "-inf",
    "4000000000",
    "4294967296",
    "9223372036854775807",
    "-9223372036854775808",
    "65536",
    "1e5",
    "3.4e38",
    "1000000000",
    "2",
];
const STRINGS: &[&str] = &[
    "\"\"",
    "\"unlimited\"",
    "\"nope\"",
    "\"sphere\"",
    "\"quad\"",
    "\"mesh\"",
    "\"diffuse\"",
    "\"mirror\"",
    "\"dielectric\"",
    "\"cook-torrance\"",
    "\"ward\"",
    "\"measured\"",
    "\"subsurface\"",
    "\"point\"",
    "\"spot\"",
    "\"directional\"",
    "\"photon\"",
    "\"path\"",
    "\"sppm\"",
    "\"cone\"",
    "\"gaussian\"",
    "\"none\"",
    "\"final\"",
    "\"direct\"",
    "\"homogeneous\"",
    "\"marble\"",
    "\"bunny.obj\"",
    "\"/dev/null\"",
    "\"missing.obj\"",
    "\"m\"",
];
const LINES: &[&str] = &[
    "k = 4000000000",
    "k = 10000",
    "max_depth = \"unlimited\"",
    "max_depth = 1000",
    "spp = 16777216",
    "final_gather_rays = 65536",
    "near = -1",
    "near = 1e30",
    "interior = \"fog\"",
    "emission = [1e30, 1, 1]",
    "emission = [-1, 0, 0]",
    "radius = 1e-40",
    "scale = [0, 1, 1]",
    "rotate = { axis = [0, 0, 0], degrees = 90 }",
    "[media.fog]",
    "type = \"homogeneous\"",
    "[[shapes]]",
    "[[lights]]",
    "[materials.x]",
    "global = 0",
    "caustic = 0",
    "max_radius = 0",
    "width = 0",
    "preset = \"skin1\"",
    "mm_per_unit = 1e-30",
];

/// Byte offsets of number-like tokens in `text`.
fn tokens(text: &str, start: impl Fn(u8) -> bool, part: impl Fn(u8) -> bool) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        if start(b[i]) {
            let s = i;
            i += 1;
            while i < b.len() && part(b[i]) {
                i += 1;
            }
            out.push((s, i));
        } else {
            i += 1;
        }
    }
    out
}

fn pick<'a>(rng: &mut Rng, options: &[&'a str]) -> &'a str {
    options[rng.below(options.len() as u32) as usize]
}

/// One random edit of `text`.
fn mutate(text: &str, rng: &mut Rng) -> String {
    let lines: Vec<&str> = text.lines().collect();
    let line = |rng: &mut Rng| rng.below(lines.len().max(1) as u32) as usize;
    match rng.below(9) {
        0 | 1 => {
            let nums =
                tokens(text, |c| c.is_ascii_digit() || c == b'-', |c| c.is_ascii_alphanumeric() || b".-+".contains(&c));
            match nums.get(rng.below(nums.len().max(1) as u32) as usize) {
                Some(&(s, e)) => format!("{}{}{}", &text[..s], pick(rng, NUMBERS), &text[e..]),
                None => text.to_string(),
            }
        }
        2 => {
            let strs = tokens(text, |c| c == b'"', |c| c != b'"' && c != b'\n');
            match strs.get(rng.below(strs.len().max(1) as u32) as usize) {
                Some(&(s, e)) => format!("{}{}{}", &text[..s], pick(rng, STRINGS), &text[(e + 1).min(text.len())..]),
                None => text.to_string(),
            }
        }
        3 => {
            let i = line(rng);
            lines.iter().enumerate().filter(|(j, _)| *j != i).map(|(_, l)| *l).collect::<Vec<_>>().join("\n")
        }
        4 => {
            let i = line(rng);
            let mut v = lines.clone();
            if let Some(l) = lines.get(i) {
                v.insert(i, l);
            }
            v.join("\n")
        }
        5 => {
            let (i, j) = (line(rng), line(rng));
            let mut v = lines.clone();
            if i < v.len() && j < v.len() {
                v.swap(i, j);
            }
            v.join("\n")
        }
        6 => {
            let i = line(rng);
            let mut v = lines.clone();
            v.insert(i.min(v.len()), pick(rng, LINES));
            v.join("\n")
        }
        7 => {
            // A byte edit at a character boundary.
            let mut s = text.to_string();
            let at = s.floor_char_boundary(rng.below(s.len().max(1) as u32) as usize);
            if rng.below(2) == 0 && at < s.len() {
                s.remove(at);
            } else {
                let c = pick(rng, &["[", "]", "{", "}", "=", "\"", ",", ".", "\n", "#", "-", "e", "'"]);
                s.insert_str(at, c);
            }
            s
        }
        _ => {
            // A vector loses or gains a component.
            let arrays = tokens(text, |c| c == b'[', |c| c != b']' && c != b'\n');
            match arrays.get(rng.below(arrays.len().max(1) as u32) as usize) {
                Some(&(s, e)) if e < text.len() => {
                    let inner = &text[s + 1..e];
                    let edited = if rng.below(2) == 0 {
                        inner.rsplit_once(',').map_or(String::new(), |(a, _)| a.to_string())
                    } else {
                        format!("{inner}, 1")
                    };
                    format!("{}[{edited}{}", &text[..s], &text[e..])
                }
                _ => text.to_string(),
            }
        }
    }
}

fn shipped_scenes() -> Vec<std::path::PathBuf> {
    let mut paths: Vec<_> = std::fs::read_dir(common::root().join("scenes"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    paths.sort();
    paths
}

#[test]
fn mutated_scenes_load_or_fail_with_a_located_error() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("bunny.obj"), SMALL_OBJ).unwrap();
    let (mut loaded, mut rendered) = (0u64, 0u64);
    for (si, original) in shipped_scenes().iter().enumerate() {
        let text = std::fs::read_to_string(original).unwrap();
        let path = dir.path().join(original.file_name().unwrap());
        for case in 0..CASES_PER_SCENE {
            let mut rng = Rng::new(si as u64, Pass::Test, case, 0);
            let mut mutated = text.clone();
            for _ in 0..=rng.below(3) {
                mutated = mutate(&mutated, &mut rng);
            }
            let result = catch_unwind(AssertUnwindSafe(|| build::parse(&path, &mutated, &Overrides::default())));
            let Ok(result) = result else {
                panic!("the loader panicked on this mutation of {}:\n{mutated}", original.display())
            };
            match result {
                Ok(scene) => {
                    loaded += 1;
                    if loaded % RENDER_EVERY == 0 {
                        rendered += 1;
                        render_tiny(&path, &mutated);
                        drop(scene);
                    }
                }
                Err(Error::Scene { file, at, msg }) => {
                    assert_eq!(file, path, "{msg}");
                    assert!(!msg.is_empty());
                    if let Some(at) = at {
                        assert!(at.line >= 1 && at.line <= mutated.lines().count() + 1, "line {} of {msg}", at.line);
                    }
                }
                Err(e) => panic!("not a scene error: {e}\nfor:\n{mutated}"),
            }
        }
    }
    eprintln!("{loaded} mutated scenes loaded, {rendered} rendered");
    assert!(loaded > 100 && rendered > 10, "the mutations should not all be fatal");
}

#[test]
fn mutated_pbrt_scenes_load_or_fail_with_a_located_error() {
    let source = common::root().join("scenes/pbrt");
    let mut scenes: Vec<_> = std::fs::read_dir(&source)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "pbrt"))
        .collect();
    scenes.sort();
    let dir = tempfile::tempdir().unwrap();
    let (mut loaded, mut rendered) = (0u64, 0u64);
    for (si, original) in scenes.iter().enumerate() {
        let text = std::fs::read_to_string(original).unwrap();
        let path = dir.path().join(original.file_name().unwrap());
        for case in 0..CASES_PER_SCENE {
            // The included files, fresh, or one of them mutated too.
            let mut rng = Rng::new(100 + si as u64, Pass::Test, case, 0);
            for other in &scenes {
                let mut t = std::fs::read_to_string(other).unwrap();
                if other != original && rng.below(4) == 0 {
                    t = mutate(&t, &mut rng);
                }
                std::fs::write(dir.path().join(other.file_name().unwrap()), t).unwrap();
            }
            let mut mutated = text.clone();
            for _ in 0..=rng.below(3) {
                mutated = mutate(&mutated, &mut rng);
            }
            let o = Overrides { lenient: rng.below(2) == 0, ..Overrides::default() };
            let result = catch_unwind(AssertUnwindSafe(|| build::parse_pbrt(&path, &mutated, &o)));
            let Ok(result) = result else {
                panic!("the pbrt reader panicked on this mutation of {}:\n{mutated}", original.display())
            };
            match result {
                Ok(_) => {
                    loaded += 1;
                    if loaded % RENDER_EVERY == 0 {
                        rendered += 1;
                        let tiny = Overrides { width: Some(4), height: Some(3), spp: Some(1), ..o.clone() };
                        let outcome = catch_unwind(AssertUnwindSafe(|| {
                            let scene = build::parse_pbrt(&path, &mutated, &tiny)?;
                            photon_render::render::render_scene(&scene.scene, &scene.settings).map(|_| ())
                        }));
                        assert!(outcome.is_ok(), "rendering panicked on:\n{mutated}");
                    }
                }
                Err(Error::Scene { file, at, msg }) => {
                    assert!(file.starts_with(dir.path()), "{}: {msg}", file.display());
                    assert!(!msg.is_empty() && !msg.contains('\n'), "{msg}");
                    if let Some(at) = at {
                        assert!(at.line >= 1, "line {} of {msg}", at.line);
                    }
                }
                Err(e) => panic!("not a scene error: {e}\nfor:\n{mutated}"),
            }
        }
    }
    eprintln!("{loaded} mutated pbrt scenes loaded, {rendered} rendered");
    assert!(loaded > 100 && rendered > 10, "the mutations should not all be fatal");
}

/// Render a scene that loaded, shrunk to a few pixels and photons: it may
/// fail (with an error), never panic.
fn render_tiny(path: &Path, text: &str) {
    let o = Overrides {
        width: Some(4),
        height: Some(3),
        spp: Some(1),
        global_photons: Some(500),
        caustic_photons: Some(500),
        ..Overrides::default()
    };
    let outcome = catch_unwind(AssertUnwindSafe(|| {
        let scene = build::parse(path, text, &o)?;
        photon_render::render::render_scene(&scene.scene, &scene.settings).map(|_| ())
    }));
    assert!(outcome.is_ok(), "rendering panicked on:\n{text}");
}

#[test]
fn mutated_and_random_bytes_never_crash_the_obj_merl_and_ply_readers() {
    let obj = std::fs::read(common::root().join("scenes/bunny.obj")).unwrap();
    // The first few hundred lines: vertices, normals and faces.
    let head: Vec<u8> = obj.split(|&b| b == b'\n').take(400).flat_map(|l| l.iter().copied().chain([b'\n'])).collect();
    let merl = small_merl();
    let ply = SMALL_PLY.as_bytes().to_vec();
    for case in 0..BYTE_CASES {
        let mut rng = Rng::new(99, Pass::Test, case, 0);
        for (kind, base) in [("OBJ", &head), ("MERL", &merl), ("PLY", &ply)] {
            let mut bytes = base.clone();
            match rng.below(4) {
                0 => bytes = (0..rng.below(4096)).map(|_| rng.below(256) as u8).collect(),
                1 => bytes.truncate(rng.below(bytes.len() as u32 + 1) as usize),
                _ => {
                    for _ in 0..=rng.below(16) {
                        let i = rng.below(bytes.len().max(1) as u32) as usize;
                        if let Some(b) = bytes.get_mut(i) {
                            *b = rng.below(256) as u8;
                        }
                    }
                }
            }
            let ok = catch_unwind(AssertUnwindSafe(|| {
                if kind == "OBJ" {
                    let _ = photon_render::scene::obj_from_bytes(&bytes, Mat4::IDENTITY, Mat3::IDENTITY);
                } else if kind == "PLY" {
                    let _ = photon_render::scene::ply::ply_from_bytes(&bytes, Mat4::IDENTITY, Mat3::IDENTITY);
                } else {
                    let _ = photon_render::material::Measured::from_bytes(&bytes);
                }
            }));
            assert!(ok.is_ok(), "the {kind} reader panicked on case {case}");
        }
    }
}

/// A valid MERL file of 2 x 3 x 4 bins, values 0.5 / scale.
fn small_merl() -> Vec<u8> {
    let mut b = Vec::new();
    for d in [2i32, 3, 4] {
        b.extend_from_slice(&d.to_le_bytes());
    }
    for _ in 0..3 * 24 {
        b.extend_from_slice(&0.001f64.to_le_bytes());
    }
    b
}

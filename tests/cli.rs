//! The command line as a user meets it: bad input of every kind gives one
//! clear line naming the file (and line and column where there is one),
//! exit status 2, and no output file; good input renders identical bits at
//! any thread count.

mod common;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_photon-render");

const GOOD: &str = r#"[render]
integrator = "path"
width = 8
height = 8
spp = 1
[camera]
position = [0, 0, 3]
look_at = [0, 0, 0]
[materials.m]
type = "diffuse"
[[shapes]]
type = "sphere"
center = [0, 0, 0]
radius = 1
material = "m"
[[lights]]
type = "point"
position = [0, 2, 2]
intensity = [1, 1, 1]
"#;

struct Run {
    code: i32,
    stderr: String,
}

fn run(dir: &Path, args: &[&str]) -> Run {
    let mut child =
        Command::new(BIN).args(args).current_dir(dir).stdout(Stdio::null()).stderr(Stdio::piped()).spawn().unwrap();
    // Read stderr as it comes, so a chatty run cannot fill the pipe and stall.
    let mut pipe = child.stderr.take().unwrap();
    let reader = std::thread::spawn(move || {
        let mut text = Vec::new();
        std::io::Read::read_to_end(&mut pipe, &mut text).unwrap();
        text
    });
    // Every run here takes seconds; one that hangs fails the test instead
    // of stalling the whole suite.
    let started = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if started.elapsed() > Duration::from_secs(300) {
            child.kill().unwrap();
            panic!("photon-render {args:?} ran for more than 300 s");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let stderr = reader.join().unwrap();
    Run { code: status.code().unwrap_or(-1), stderr: String::from_utf8_lossy(&stderr).into_owned() }
}

/// Files in `dir` other than the scene files the test wrote.
fn images_in(dir: &Path) -> Vec<PathBuf> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| !matches!(p.extension().and_then(|e| e.to_str()), Some("toml" | "obj" | "vol")))
        .collect()
}

/// Write `scene` as bad.toml (plus `extra` files), run the renderer on it
/// with `args`, and check: exit 2, one line on stderr containing every
/// string of `expect`, no image or temporary file left behind.
fn rejects(scene: &str, extra: &[(&str, &str)], args: &[&str], expect: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("bad.toml"), scene).unwrap();
    for (name, text) in extra {
        std::fs::write(dir.path().join(name), text).unwrap();
    }
    let mut all = vec!["bad.toml", "-o", "out.png", "--quiet"];
    all.extend_from_slice(args);
    let r = run(dir.path(), &all);
    assert_eq!(r.code, 2, "exit status for {expect:?}; stderr: {}", r.stderr);
    assert_eq!(r.stderr.trim_end().lines().count(), 1, "one line: {}", r.stderr);
    assert!(!r.stderr.contains("panicked"), "{}", r.stderr);
    for e in expect {
        assert!(r.stderr.contains(e), "expected {e:?} in: {}", r.stderr);
    }
    assert!(images_in(dir.path()).is_empty(), "left behind: {:?}", images_in(dir.path()));
}

fn replace(from: &str, to: &str) -> String {
    assert!(GOOD.contains(from), "{from}");
    GOOD.replacen(from, to, 1)
}

#[test]
fn the_good_scene_renders() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("good.toml"), GOOD).unwrap();
    let r = run(dir.path(), &["good.toml", "--quiet"]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert!(dir.path().join("good.png").exists(), "default output is SCENE-STEM.png");
}

#[test]
fn malformed_toml() {
    rejects(&replace("[camera]", "[camera"), &[], &[], &["bad.toml:6:"]);
}

#[test]
fn unknown_key() {
    rejects(&replace("radius = 1", "radius = 1\nradiuss = 2"), &[], &[], &["bad.toml:15:1", "radiuss"]);
}

#[test]
fn unknown_material() {
    rejects(
        &replace("material = \"m\"", "material = \"chrome\""),
        &[],
        &[],
        &["bad.toml:15:12", "unknown material \"chrome\""],
    );
}

#[test]
fn missing_obj() {
    let s = replace("type = \"sphere\"\ncenter = [0, 0, 0]\nradius = 1", "type = \"mesh\"\nfile = \"nope.obj\"");
    rejects(&s, &[], &[], &["bad.toml:13:8", "nope.obj", "cannot open"]);
}

#[test]
fn corrupt_obj() {
    let s = replace("type = \"sphere\"\ncenter = [0, 0, 0]\nradius = 1", "type = \"mesh\"\nfile = \"junk.obj\"");
    rejects(&s, &[("junk.obj", "v 0 0 zero\nv 1 0 0\nf 1 2 3\n")], &[], &["bad.toml:13:8", "junk.obj"]);
    rejects(&s, &[("junk.obj", "v 0 0 0\nv 1 0 0\nf 1 2 7\n")], &[], &["bad.toml:13:8", "junk.obj"]);
}

#[test]
fn nan_and_negative_radius() {
    rejects(&replace("radius = 1", "radius = nan"), &[], &[], &["bad.toml:14:10", "finite"]);
    rejects(&replace("radius = 1", "radius = -1"), &[], &[], &["bad.toml:14:10", "positive"]);
    rejects(&replace("position = [0, 0, 3]", "position = [0, inf, 3]"), &[], &[], &["bad.toml:7:12", "finite"]);
}

#[test]
fn zero_area_quad() {
    let s = replace(
        "type = \"sphere\"\ncenter = [0, 0, 0]\nradius = 1",
        "type = \"quad\"\norigin = [0, 0, 0]\nedge_u = [1, 0, 0]\nedge_v = [2, 0, 0]",
    );
    rejects(&s, &[], &[], &["bad.toml:11:1", "zero area"]);
}

#[test]
fn zero_spp_in_scene_and_on_the_command_line() {
    rejects(&replace("spp = 1", "spp = 0"), &[], &[], &["bad.toml:5:7", "spp"]);
    rejects(GOOD, &[], &["--spp", "0"], &["--spp"]);
}

#[test]
fn image_too_large() {
    let s = replace("width = 8\nheight = 8", "width = 1000000\nheight = 1000000");
    rejects(&s, &[], &[], &["bad.toml:3:9", "too large"]);
    rejects(GOOD, &[], &["--width", "1000000", "--height", "1000000"], &["--width", "too large"]);
}

#[test]
fn unknown_and_unsupported_integrators() {
    rejects(&replace("integrator = \"path\"", "integrator = \"magic\""), &[], &[], &["bad.toml:2:14", "magic"]);
    // Radiosity refuses, by name and place, a material it cannot solve,
    // and its own flags belong to it alone.
    let glossy = replace("integrator = \"path\"", "integrator = \"radiosity\"").replacen(
        "type = \"diffuse\"",
        "type = \"cook-torrance\"\nroughness = 0.3",
        1,
    );
    rejects(&glossy, &[], &[], &["bad.toml:", "materials.m.type", "cook-torrance"]);
    rejects(GOOD, &[], &["--show-patches"], &["--show-patches", "radiosity"]);
    rejects(GOOD, &[], &["--integrator", "radiosity", "--load-solution", "none.radiosity"], &["none.radiosity"]);
    rejects(GOOD, &[], &["--integrator", "magic"], &["magic"]);
}

#[test]
fn unsupported_features_are_rejected_not_ignored() {
    let s = replace("type = \"diffuse\"", "type = \"subsurface\"");
    rejects(&s, &[], &[], &["bad.toml:10:", "needs a preset"]);
    let s = replace("type = \"diffuse\"", "type = \"subsurface\"\npreset = \"jade\"");
    rejects(&s, &[], &[], &["bad.toml:11:", "unknown preset \"jade\""]);
    let s = replace("type = \"diffuse\"", "type = \"subsurface\"\npreset = \"marble\"\neta = 0.9");
    rejects(&s, &[], &[], &["bad.toml:12:", "eta"]);
    let s = replace("type = \"diffuse\"", "type = \"measured\"\nfile = \"absent.binary\"");
    rejects(&s, &[], &[], &["bad.toml:11:", "absent.binary"]);
    let s = replace("type = \"diffuse\"", "type = \"cook-torrance\"\nroughness = -0.2");
    rejects(&s, &[], &[], &["bad.toml:11:", "roughness"]);
    let s = replace("material = \"m\"", "material = \"m\"\ninterior = \"fog\"");
    rejects(&s, &[], &[], &["bad.toml:16:12", "unknown medium \"fog\""]);
}

/// Media: an interior on a shape that is not closed, a homogeneous fog
/// filling a scene lit by a directional light, and grid files that are
/// not what they claim each fail with one located line.
#[test]
fn bad_media_are_refused_with_their_place() {
    let fog = "[media.fog]\ntype = \"homogeneous\"\nsigma_a = [0.1, 0.1, 0.1]\nsigma_s = [0.5, 0.5, 0.5]\n";
    let quad = GOOD.replace(
        "type = \"sphere\"\ncenter = [0, 0, 0]\nradius = 1\nmaterial = \"m\"",
        "type = \"quad\"\norigin = [0, 0, 0]\nedge_u = [1, 0, 0]\nedge_v = [0, 1, 0]\nmaterial = \"m\"\ninterior = \"fog\"",
    ) + fog;
    rejects(&quad, &[], &[], &["bad.toml:17:12", "a quad is not closed"]);
    let sun = GOOD.replace("[render]", "[render]\nmedium = \"fog\"").replace(
        "type = \"point\"\nposition = [0, 2, 2]\nintensity = [1, 1, 1]",
        "type = \"directional\"\ndirection = [0, -1, 0]\nirradiance = [1, 1, 1]",
    ) + fog;
    rejects(&sun, &[], &[], &["bad.toml:2:10", "a directional light could light nothing"]);
    let grid = |file: &str| {
        GOOD.replace("material = \"m\"", "material = \"m\"\ninterior = \"smoke\"")
            + &format!("[media.smoke]\ntype = \"grid\"\nfile = \"{file}\"\nsigma_a = [1, 1, 1]\nsigma_s = [1, 1, 1]\n")
    };
    rejects(&grid("absent.vol"), &[], &[], &["bad.toml:23:8", "absent.vol", "cannot read"]);
    rejects(&grid("short.vol"), &[("short.vol", "VOL")], &[], &["bad.toml:23:8", "short.vol", "48-byte header"]);
    let mut header = b"VOL\x03".to_vec();
    for v in [1i32, 2, 2, 2, 1] {
        header.extend_from_slice(&v.to_le_bytes());
    }
    for v in [0f32, 0.0, 0.0, 1.0, 1.0, 1.0] {
        header.extend_from_slice(&v.to_le_bytes());
    }
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("bad.toml"), grid("cut.vol")).unwrap();
    std::fs::write(dir.path().join("cut.vol"), &header).unwrap();
    let r = run(dir.path(), &["bad.toml", "-o", "out.png", "--quiet"]);
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(r.stderr.contains("bad.toml:23:8") && r.stderr.contains("needs 80 bytes; the file has 48"), "{}", r.stderr);
    assert!(images_in(dir.path()).is_empty());
}

#[test]
fn unwritable_output() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("good.toml"), GOOD).unwrap();
    for out in ["no-such-folder/x.png", "x.jpg"] {
        let r = run(dir.path(), &["good.toml", "-o", out, "--quiet"]);
        assert_eq!(r.code, 2, "{}", r.stderr);
        assert_eq!(r.stderr.trim_end().lines().count(), 1, "{}", r.stderr);
        assert!(r.stderr.contains(out), "{}", r.stderr);
    }
    assert!(images_in(dir.path()).is_empty());
}

#[test]
fn missing_scene_file() {
    let dir = tempfile::tempdir().unwrap();
    let r = run(dir.path(), &["absent.toml", "--quiet"]);
    assert_eq!(r.code, 2);
    assert!(r.stderr.contains("absent.toml"), "{}", r.stderr);
}

#[test]
fn same_bits_at_one_and_two_threads() {
    let dir = tempfile::tempdir().unwrap();
    let scene = common::shipped("cornell-caustics.toml");
    let scene = scene.to_str().unwrap();
    let mut bytes = Vec::new();
    for threads in ["1", "2"] {
        let out = format!("t{threads}.exr");
        let r = run(
            dir.path(),
            &[
                scene,
                "--integrator",
                "path",
                "--width",
                "48",
                "--height",
                "40",
                "--spp",
                "4",
                "--threads",
                threads,
                "-o",
                &out,
                "--quiet",
            ],
        );
        assert_eq!(r.code, 0, "{}", r.stderr);
        bytes.push(std::fs::read(dir.path().join(out)).unwrap());
    }
    assert_eq!(bytes[0], bytes[1]);
}

#[test]
fn report_lists_the_image() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("good.toml"), GOOD).unwrap();
    let r = run(
        dir.path(),
        &["good.toml", "-o", "a.png", "-o", "a.exr", "--report", "r.json", "--quiet", "--threads", "1"],
    );
    assert_eq!(r.code, 0, "{}", r.stderr);
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(dir.path().join("r.json")).unwrap()).unwrap();
    let img = &v["images"][0];
    for key in
        ["scene", "integrator", "width", "height", "spp", "seed", "threads", "outputs", "seconds", "rays", "photons"]
    {
        assert!(!img[key].is_null(), "missing {key}");
    }
    assert_eq!(img["width"], 8);
    assert_eq!(img["threads"], 1);
    assert_eq!(img["rays"]["camera"], 64);
    assert_eq!(img["outputs"].as_array().unwrap().len(), 2);
    for key in ["load", "render", "total"] {
        assert!(img["seconds"][key].as_f64().is_some(), "seconds.{key}");
    }
}

#[test]
fn photon_sequences_write_numbered_images_and_a_sheet() {
    let dir = tempfile::tempdir().unwrap();
    let scene = common::root().join("scenes/caustic-sequence.toml");
    let scene = scene.to_str().unwrap();
    let r = run(
        dir.path(),
        &[
            scene,
            "--photons",
            "200..1000",
            "--width",
            "24",
            "--height",
            "16",
            "--spp",
            "1",
            "-o",
            "cs.png",
            "-o",
            "cs.exr",
            "--report",
            "r.json",
            "--quiet",
        ],
    );
    assert_eq!(r.code, 0, "{}", r.stderr);
    for n in ["0000200", "0000400", "0000800", "0001000"] {
        for ext in ["png", "exr"] {
            assert!(dir.path().join(format!("cs-{n}.{ext}")).exists(), "cs-{n}.{ext}");
        }
    }
    let sheet = image::open(dir.path().join("cs-sheet.png")).unwrap();
    assert!(sheet.width() > 4 * 24 && sheet.height() > 16, "four images side by side with labels");
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(dir.path().join("r.json")).unwrap()).unwrap();
    let images = v["images"].as_array().unwrap();
    assert_eq!(images.len(), 4);
    assert_eq!(images[2]["photons"]["caustic"]["emitted"], 800);
    assert_eq!(images[2]["photons"]["global"]["emitted"], 800);
}

#[test]
fn bdpt_strategies_write_an_image_each_and_a_sheet() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("good.toml"), GOOD).unwrap();
    let args = ["good.toml", "--integrator", "bdpt", "--width", "16", "--height", "12", "--spp", "2", "--quiet"];
    let r = run(dir.path(), &[&args[..], &["--bdpt-strategies", "st", "--strategy-depth", "2"]].concat());
    assert_eq!(r.code, 0, "{}", r.stderr);
    for (s, t) in [(0, 2), (1, 1), (0, 3), (1, 2), (2, 1), (0, 4), (1, 3), (2, 2), (3, 1)] {
        assert!(dir.path().join(format!("st/s{s}-t{t}.exr")).exists(), "s{s}-t{t}.exr");
    }
    let sheet = image::open(dir.path().join("st/strategies.png")).unwrap();
    assert!(sheet.width() > 4 * 16 && sheet.height() > 3 * 12, "rows of up to four images with labels");
    assert!(dir.path().join("good.png").exists());
    // Refused in one line, with nothing written: another integrator, a
    // folder that cannot be made.
    rejects(GOOD, &[], &["--bdpt-strategies", "st"], &["--bdpt-strategies", "bdpt"]);
    rejects(GOOD, &[], &["--integrator", "bdpt", "--bdpt-strategies", "no/such/st"], &["no/such/st"]);
}

#[test]
fn radiosity_solutions_are_saved_and_rendered_again() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("good.toml"), GOOD).unwrap();
    let base = ["good.toml", "--integrator", "radiosity", "--width", "16", "--height", "12", "--spp", "1", "--quiet"];
    let r = run(
        dir.path(),
        &[&base[..], &["--save-solution", "s.radiosity", "-o", "a.exr", "--report", "r.json"]].concat(),
    );
    assert_eq!(r.code, 0, "{}", r.stderr);
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(dir.path().join("r.json")).unwrap()).unwrap();
    assert!(v["images"][0]["radiosity"]["faces"].as_u64().unwrap() > 0);
    assert!(v["images"][0]["radiosity"]["shots"].as_u64().unwrap() > 0);
    let r = run(dir.path(), &[&base[..], &["--load-solution", "s.radiosity", "-o", "b.exr"]].concat());
    assert_eq!(r.code, 0, "{}", r.stderr);
    let read = |name: &str| photon_render::imagefile::read(&dir.path().join(name)).unwrap();
    assert_eq!(read("a.exr"), read("b.exr"));
    let r = run(dir.path(), &[&base[..], &["--show-patches", "-o", "p.png"]].concat());
    assert_eq!(r.code, 0, "{}", r.stderr);
}

#[test]
fn bad_photon_counts() {
    rejects(GOOD, &[], &["--photons", "10..5"], &["--photons"]);
    rejects(GOOD, &[], &["--caustic-photons", "many"], &["--caustic-photons"]);
    rejects(GOOD, &[], &["--photons", "1..8", "--global-photons", "1,2"], &["sequence"]);
}

#[test]
fn out_of_range_settings_are_refused_before_any_allocation() {
    // k = 4e9 once aborted the process allocating 32 GB for neighbours.
    let photon = replace("integrator = \"path\"", "integrator = \"photon\"");
    rejects(&format!("{photon}[photons]\nk = 4000000000\n"), &[], &[], &["bad.toml:", "photons.k", "10000"]);
    rejects(&format!("{photon}[photons]\nfinal_gather_rays = 100000\n"), &[], &[], &["final_gather_rays"]);
    rejects(&replace("spp = 1", "spp = 4000000000"), &[], &[], &["bad.toml:5:7", "spp"]);
    rejects(&replace("spp = 1", "spp = 1\nmax_depth = 1001"), &[], &[], &["bad.toml:6:13", "max_depth"]);
    rejects(&replace("spp = 1", "spp = 1\nmax_depth = \"forever\""), &[], &[], &["max_depth", "unlimited"]);
    rejects(GOOD, &[], &["--k", "10001"], &["--k"]);
}

#[test]
fn an_oversized_contact_sheet_is_refused_up_front() {
    // 1000 images of 1920 x 1080 would be a sheet of 2 G pixels.
    rejects(GOOD, &[], &["--photons", "1..1000:1", "--width", "1920", "--height", "1080"], &["sheet", "exceed"]);
}

#[test]
fn warnings_for_a_dark_scene_and_repaired_normals() {
    let dir = tempfile::tempdir().unwrap();
    let dark = GOOD.split("[[lights]]").next().unwrap().to_string();
    std::fs::write(dir.path().join("dark.toml"), &dark).unwrap();
    let r = run(dir.path(), &["dark.toml", "--quiet"]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert!(r.stderr.contains("warning") && r.stderr.contains("no light"), "{}", r.stderr);

    // One vertex normal of zero length among valid ones.
    let obj = "v -1 -1 0\nv 1 -1 0\nv 0 1 0\nvn 0 0 1\nvn 0 0 0\nvn 0 0 1\nf 1//1 2//2 3//3\n";
    std::fs::write(dir.path().join("tri.obj"), obj).unwrap();
    let s = replace("type = \"sphere\"\ncenter = [0, 0, 0]\nradius = 1", "type = \"mesh\"\nfile = \"tri.obj\"");
    std::fs::write(dir.path().join("tri.toml"), s).unwrap();
    let r = run(dir.path(), &["tri.toml", "--quiet"]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert!(r.stderr.contains("tri.obj") && r.stderr.contains("normals"), "{}", r.stderr);
}

#[test]
fn compare_prints_the_metrics_and_refuses_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("good.toml"), GOOD).unwrap();
    for (seed, out) in [("1", "a.exr"), ("2", "b.exr")] {
        let r = run(dir.path(), &["good.toml", "--seed", seed, "--spp", "4", "-o", out, "--quiet"]);
        assert_eq!(r.code, 0, "{}", r.stderr);
    }
    let out = Command::new(BIN).args(["compare", "a.exr", "b.exr", "--json"]).current_dir(dir.path()).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(v["mean_block_error"].as_f64().unwrap() > 0.0, "two seeds differ: {v}");
    assert!(v["region_mean_error"].is_null());
    let out = Command::new(BIN)
        .args(["compare", "a.exr", "a.exr", "--region", "0,0,4,4"])
        .current_dir(dir.path())
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("mean 8x8 block error") && text.contains("region mean error"), "{text}");
    assert!(text.contains(" 0.000 %"), "an image against itself: {text}");

    let r = run(dir.path(), &["compare", "a.exr", "absent.exr"]);
    assert_eq!(r.code, 2);
    assert!(r.stderr.contains("absent.exr") && r.stderr.trim_end().lines().count() == 1, "{}", r.stderr);
    let r = run(dir.path(), &["good.toml", "--width", "16", "-o", "wide.exr", "--quiet"]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let r = run(dir.path(), &["compare", "a.exr", "wide.exr"]);
    assert_eq!(r.code, 2);
    assert!(r.stderr.contains("differ in size"), "{}", r.stderr);
    let r = run(dir.path(), &["compare", "a.exr", "b.exr", "--region", "0,0,99,2"]);
    assert_eq!(r.code, 2);
    assert!(r.stderr.contains("outside"), "{}", r.stderr);
}

/// `--show-photons volume` draws the volume maps' photons, seen through
/// the smoke's null boundary: a picture with dots, exit 0.
#[test]
fn show_photons_draws_the_volume_maps() {
    let dir = tempfile::tempdir().unwrap();
    let scene = common::shipped("smoke.toml");
    let args = [scene.to_str().unwrap(), "--show-photons", "volume", "--width", "48", "--height", "48", "-o", "v.exr"];
    let r = run(dir.path(), &[&args[..], &["--quiet"]].concat());
    assert_eq!(r.code, 0, "{}", r.stderr);
    let image = photon_render::imagefile::read(&dir.path().join("v.exr")).unwrap();
    let lit = image.pixels.iter().filter(|p| p.max_element() > 0.0).count();
    assert!(lit > 20, "only {lit} photon dots");
}

#[test]
fn bad_sppm_settings_and_pass_ranges_are_refused() {
    let sppm = replace("integrator = \"path\"", "integrator = \"sppm\"");
    rejects(&format!("{sppm}[sppm]\nalpha = 1.0\n"), &[], &[], &["bad.toml:21:9", "sppm.alpha", "between 0 and 1"]);
    rejects(&format!("{sppm}[sppm]\nradius_schedule = \"local\"\n"), &[], &[], &["bad.toml:21:", "local"]);
    rejects(GOOD, &[], &["--pass-range", "4..2"], &["--pass-range", "holds no pass"]);
    rejects(GOOD, &[], &["--pass-range", "0..2"], &["--pass-range", ".exr"]);
    rejects(GOOD, &[], &["--pass-range", "0..4:2", "--pass-stride", "2"], &["stride", "give one"]);
    rejects(&sppm, &[], &["--caustic-photons", "1000"], &["--caustic-photons", "--photons"]);
    let per_pixel = format!("{sppm}[sppm]\nradius_schedule = \"per-pixel\"\n");
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("pp.toml"), per_pixel).unwrap();
    let r = run(dir.path(), &["pp.toml", "--pass-range", "0..2", "-o", "part.exr", "--quiet"]);
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(r.stderr.contains("per-pixel") && r.stderr.trim_end().lines().count() == 1, "{}", r.stderr);
    assert!(images_in(dir.path()).is_empty());
}

#[test]
fn parts_merge_on_the_command_line_and_bad_merges_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let sppm = replace("integrator = \"path\"", "integrator = \"sppm\"");
    std::fs::write(dir.path().join("s.toml"), &sppm).unwrap();
    std::fs::write(dir.path().join("other.toml"), sppm.replace("[0, 2, 2]", "[0, 2, 1]")).unwrap();
    for (scene, range, out) in [
        ("s.toml", "0..2", "a.exr"),
        ("s.toml", "2..4", "b.exr"),
        ("s.toml", "1..3", "c.exr"),
        ("s.toml", "0..4", "all.exr"),
        ("other.toml", "4..6", "d.exr"),
    ] {
        let r = run(dir.path(), &[scene, "--pass-range", range, "-o", out, "--quiet"]);
        assert_eq!(r.code, 0, "{}", r.stderr);
    }
    assert_eq!(run(dir.path(), &["merge", "a.exr", "b.exr", "-o", "ab.exr", "--quiet"]).code, 0);
    assert_eq!(run(dir.path(), &["merge", "all.exr", "-o", "whole.exr", "--quiet"]).code, 0);
    let a = photon_render::imagefile::read(&dir.path().join("ab.exr")).unwrap();
    let b = photon_render::imagefile::read(&dir.path().join("whole.exr")).unwrap();
    assert!(photon_render::metrics::compare(&a, &b, None, 1.0).unwrap().max_relative_difference <= 1e-6);
    for (parts, expect) in [
        (vec!["a.exr", "c.exr"], "holds pass 1"),
        (vec!["a.exr", "d.exr"], "another scene"),
        (vec!["a.exr", "missing.exr"], "missing.exr"),
        (vec!["a.exr", "s.toml"], "s.toml"),
    ] {
        let mut args = vec!["merge"];
        args.extend(parts);
        args.extend(["-o", "bad.png"]);
        let r = run(dir.path(), &args);
        assert_eq!(r.code, 2, "{expect}: {}", r.stderr);
        assert!(r.stderr.contains(expect) && r.stderr.trim_end().lines().count() == 1, "{}", r.stderr);
        assert!(!dir.path().join("bad.png").exists());
    }
}

#[test]
fn a_progressive_render_logs_its_convergence_and_stops_at_its_time_limit() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("s.toml"), replace("integrator = \"path\"", "integrator = \"sppm\"")).unwrap();
    let ok = |args: &[&str]| {
        let r = run(dir.path(), args);
        assert_eq!(r.code, 0, "{args:?}: {}", r.stderr);
    };
    ok(&["s.toml", "--passes", "32", "-o", "ref.exr", "--quiet"]);
    ok(&[
        "s.toml",
        "--passes",
        "6",
        "--write-every",
        "2",
        "--reference",
        "ref.exr",
        "--region",
        "0,0,4,4",
        "-o",
        "r.exr",
        "--quiet",
    ]);
    let csv = std::fs::read_to_string(dir.path().join("r-convergence.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().collect();
    assert_eq!(rows[0], "passes,photons,seconds,relative_mse,mean_block_error,region_mean_error");
    let passes: Vec<&str> = rows[1..].iter().map(|r| r.split(',').next().unwrap()).collect();
    assert_eq!(passes, ["2", "4", "6"]);
    assert!(rows[1..].iter().all(|r| r.split(',').count() == 6 && !r.ends_with(',')), "{csv}");
    assert!(photon_render::imagefile::read(&dir.path().join("r-convergence.png")).is_ok());
    // A time limit stops after the pass that crosses it: one pass here.
    ok(&["s.toml", "--passes", "1000000", "--time-limit", "0.001", "--report", "t.json", "-o", "t.exr", "--quiet"]);
    let report = std::fs::read_to_string(dir.path().join("t.json")).unwrap();
    assert!(report.contains("\"passes\": 1,"), "{report}");
    rejects(GOOD, &[], &["--time-limit", "0"], &["--time-limit", "positive"]);
    // A reference of another size, or a region outside it, is refused before any pass.
    ok(&["s.toml", "--width", "4", "--height", "4", "-o", "small.exr", "--quiet"]);
    for (args, expect) in [
        (vec!["--reference", "small.exr"], "a 4 x 4 reference for a 8 x 8 render"),
        (vec!["--reference", "ref.exr", "--region", "0,0,9,9"], "outside"),
    ] {
        let mut all = vec!["s.toml", "-o", "late.exr", "--quiet"];
        all.extend(args);
        let r = run(dir.path(), &all);
        assert_eq!(r.code, 2, "{}", r.stderr);
        assert!(r.stderr.contains(expect) && r.stderr.trim_end().lines().count() == 1, "{}", r.stderr);
        assert!(!dir.path().join("late.exr").exists());
    }
}

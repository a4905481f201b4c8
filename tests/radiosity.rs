//! Radiosity against closed forms and the path tracer: the white furnace
//! (a closed box whose faces emit Le with albedo rho shows Le / (1 - rho)),
//! energy kept in a closed box (what the faces absorb is what was emitted,
//! less the unshot remainder), a stored solution re-rendering a second
//! camera to the same pixels as a solve, the refusals, and cornell-box
//! against the path tracer at three patch sizes. The form factors' closed
//! forms are beside them (`src/radiosity/form_factor.rs`).

mod common;
use common::render;
use photon_render::integrator::{Integrator, Quiet};
use photon_render::math::{Ray, Vec2, Vec3};
use photon_render::radiosity::Solution;
use photon_render::radiosity::patches::Extent;
use photon_render::scene::{Overrides, parse};
use photon_render::scene::{Passed, Scene};

/// The white furnace of tests/common by radiosity, with patches no wider
/// than `patch` and the solve run down to `threshold` unshot.
fn furnace(rho: f64, le: f64, patch: f32, threshold: f64) -> photon_render::scene::Loaded {
    let mut loaded = common::furnace_box("radiosity", 16, 1, 0, le, rho);
    loaded.settings.radiosity.patch_size = patch;
    loaded.settings.radiosity.threshold = threshold;
    loaded
}

/// Radiance Le / (1 - rho) everywhere, within what the solve leaves out:
/// the closed-form form factors from a point to the faces of a closed
/// polyhedron partition its hemisphere, so they sum to 1 up to rounding
/// (the energy balance below), and the solve stops with 0.1 % of the
/// power unshot, which is missing from a face by at most that over
/// 1 - rho: 0.2 % at rho = 0.5, 0.3 % with rounding.
#[test]
fn the_furnace_is_le_over_one_minus_rho() {
    let (rho, le) = (0.5, 0.5);
    let loaded = furnace(rho, le, 0.25, 1e-3);
    let image = render(&loaded, 2);
    let exact = le / (1.0 - rho);
    let worst = image.pixels.iter().map(|p| (f64::from(p.y) - exact).abs() / exact).fold(0.0, f64::max);
    eprintln!("furnace: worst relative error {worst}");
    for p in &image.pixels {
        assert!((f64::from(p.y) - exact).abs() < 0.003 * exact, "{} vs {exact}", p.y);
    }
}

/// In a closed box no power leaves: the faces absorb what was emitted,
/// less what is still unshot, to the rounding of the form factors'
/// closed form (which partitions the hemisphere: 1e-4 after 4,000
/// shots of f32 sums).
#[test]
fn a_closed_box_keeps_its_energy() {
    let loaded = furnace(0.7, 1.0, 0.25, 1e-3);
    let s = Solution::solve(&loaded.scene, &loaded.settings.radiosity, &|_| {}).unwrap();
    let st = s.stats;
    let balance = (st.absorbed + st.unshot_fraction * st.emitted) / st.emitted;
    eprintln!("closed box: absorbed + unshot = {balance} of emitted, {st:?}");
    assert!((balance - 1.0).abs() < 1e-4, "absorbed + unshot = {balance} of emitted ({st:?})");
    assert!(st.unshot_fraction <= 1e-3 && st.shots > 0);
}

/// A solution saved and loaded renders another camera of the same scene
/// to the same pixels as a solve of that scene.
#[test]
fn a_stored_solution_renders_another_camera() {
    let path = common::shipped("cornell-box.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let o = Overrides {
        width: Some(24),
        height: Some(24),
        spp: Some(1),
        integrator: Some("radiosity".into()),
        ..Default::default()
    };
    let mut loaded = parse(&path, &text, &o).unwrap();
    loaded.settings.radiosity.patch_size *= 2.0;
    let solved = Solution::solve(&loaded.scene, &loaded.settings.radiosity, &|_| {}).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("cornell.radiosity");
    solved.save(&file).unwrap();
    // The same scene seen from elsewhere.
    let moved = text.replace("position = [0, 0, 3.9]", "position = [0.4, 0.3, 3.5]");
    assert_ne!(moved, text);
    let mut other = parse(&path, &moved, &o).unwrap();
    other.settings.radiosity.patch_size = loaded.settings.radiosity.patch_size;
    let mut a = Integrator::new(&other.scene, other.settings.clone()).unwrap();
    let Integrator::Radiosity(r) = &mut a else { panic!() };
    r.load_from = Some(file.clone());
    a.prepare(&other.scene, &Quiet).unwrap();
    let loaded_image = photon_render::render::render_prepared(&other.scene, &a, &Quiet).unwrap().image;
    let mut b = Integrator::new(&other.scene, other.settings.clone()).unwrap();
    b.prepare(&other.scene, &Quiet).unwrap();
    let solved_image = photon_render::render::render_prepared(&other.scene, &b, &Quiet).unwrap().image;
    assert_eq!(loaded_image, solved_image);
    // Another scene's surfaces are refused.
    let changed = text.replace("albedo = [0.885809, 0.698859, 0.666422]", "albedo = [0.5, 0.5, 0.5]");
    assert_ne!(changed, text);
    let changed = parse(&path, &changed, &o).unwrap();
    let mut settings = changed.settings.radiosity.clone();
    settings.patch_size = loaded.settings.radiosity.patch_size;
    let e = Solution::load(&changed.scene, &settings, &file).unwrap_err().to_string();
    assert!(e.contains("other surfaces"), "{e}");
}

/// cornell-box at 64 x 64 against the path tracer (512 spp): the mean
/// 8x8 block error of plain patches (no refinement) falls as they
/// shrink, and at the finest size is under 3 % plus the path tracer's
/// own block error (from a second render of another seed: their
/// difference over sqrt 2); and refining the default patches at shadow
/// boundaries brings the image closer than the same patches plain, by
/// more than that noise.
#[test]
fn cornell_box_converges_to_the_path_tracer_as_patches_shrink() {
    let path = common::shipped("cornell-box.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let at = |integrator: &str, spp: u32, seed: u64| {
        let o = Overrides {
            width: Some(64),
            height: Some(64),
            spp: Some(spp),
            seed: Some(seed),
            integrator: Some(integrator.into()),
            ..Default::default()
        };
        parse(&path, &text, &o).unwrap()
    };
    let reference = render(&at("path", 512, 1), 2);
    let second = render(&at("path", 512, 2), 2);
    let error = |image: &photon_render::raster::Image| {
        photon_render::metrics::compare(image, &reference, None, photon_render::metrics::LIGHT_THRESHOLD)
            .unwrap()
            .mean_block_error
    };
    let noise = error(&second) / 2f64.sqrt();
    let mut errors = Vec::new();
    for scale in [4.0f32, 2.0, 1.0] {
        let mut loaded = at("radiosity", 4, 0);
        loaded.settings.radiosity.patch_size *= scale / 2.0;
        loaded.settings.radiosity.subdivide = 1;
        errors.push(error(&render(&loaded, 2)));
    }
    let refined = error(&render(&at("radiosity", 4, 0), 2));
    eprintln!(
        "cornell-box block errors, plain patches at 2x, 1x, 1/2x the default size: {errors:?}; refined at 1x: \
         {refined}; path noise {noise}"
    );
    assert!(errors[0] > errors[1] && errors[1] > errors[2], "block errors {errors:?}");
    assert!(errors[2] < 0.03 + noise, "block error {} at the finest size (path noise {noise})", errors[2]);
    assert!(refined + noise < errors[1], "refined {refined} vs plain {} (path noise {noise})", errors[1]);
}

#[test]
fn the_same_bits_at_any_thread_count() {
    let o = Overrides {
        width: Some(16),
        height: Some(16),
        spp: Some(1),
        integrator: Some("radiosity".into()),
        ..Default::default()
    };
    let mut loaded = photon_render::scene::load(&common::shipped("cornell-box.toml"), &o).unwrap();
    loaded.settings.radiosity.patch_size *= 2.0;
    assert_eq!(render(&loaded, 1), render(&loaded, 2));
}

/// Inside a closed diffuse sphere (albedo 0.5) lit by a point light of
/// intensity pi at its centre, radiance is 1 everywhere. The zones enter
/// the form factors as their chord polygons, so each inside face's form
/// factors toward the others sum to 1 only within some delta, measured
/// here; radiosities solving B = rho E + rho F B then lie within
/// rho delta / (1 - rho (1 + delta)) of exact, plus the 1e-4 left unshot
/// over 1 - rho.
#[test]
fn a_sphere_lit_from_its_centre_has_radiance_one() {
    let loaded = common::lit_sphere("radiosity", 1, 0, "[radiosity]\nthreshold = 1e-4");
    let solved = Solution::solve(&loaded.scene, &loaded.settings.radiosity, &|_| {}).unwrap();
    let faces = &solved.patches.faces;
    // The inside faces are those whose normal points at the centre.
    let inside: Vec<usize> = (0..faces.len()).filter(|&i| faces[i].normal.dot(faces[i].center) < 0.0).collect();
    assert_eq!(inside.len() * 2, faces.len());
    let delta = inside
        .iter()
        .map(|&i| {
            let sum: f64 = inside
                .iter()
                .filter(|&&j| j != i)
                .map(|&j| {
                    let (f, _) = photon_render::radiosity::form_factor::from_face(
                        &loaded.scene,
                        &faces[i],
                        &faces[j],
                        1,
                        &mut photon_render::sampling::Rng::new(0, photon_render::sampling::Pass::Test, 0, 0),
                    );
                    f64::from(f)
                })
                .sum();
            (sum - 1.0).abs()
        })
        .fold(0.0, f64::max);
    let rho = 0.5;
    let tolerance = rho * delta / (1.0 - rho * (1.0 + delta)) + 1e-4 / (1.0 - rho) + 1e-3;
    eprintln!("lit sphere: form-factor rows within {delta} of 1, tolerance {tolerance}");
    assert!(delta < 0.1, "form-factor rows {delta} from 1");
    let image = render(&loaded, 2);
    for p in &image.pixels {
        assert!((f64::from(p.y) - 1.0).abs() < tolerance, "{} vs 1 (tolerance {tolerance})", p.y);
    }
}

/// A floor quad of albedo rho under a point light of intensity I at
/// height h, nothing else: each element's radiosity is rho I h / d^3 at
/// its own centre (no interreflection), so the refinement at the bright
/// foot of the light gathers exactly that, and the camera sees it.
#[test]
fn refined_elements_gather_the_closed_form_at_their_centres() {
    let (rho, intensity, h) = (0.5f32, 2.0f32, 0.4f32);
    let loaded = common::scene(&format!(
        r#"
[render]
integrator = "radiosity"
width = 16
height = 16
[camera]
position = [0, -3, 2]
look_at = [0, 0, 0]
[radiosity]
patch_size = 0.5
subdivide = 4
contrast = 0.2
[materials.m]
type = "diffuse"
albedo = [{rho}, {rho}, {rho}]
[[shapes]]
type = "quad"
origin = [-2, -2, 0]
edge_u = [4, 0, 0]
edge_v = [0, 4, 0]
material = "m"
[[lights]]
type = "point"
position = [0.1, 0.2, {h}]
intensity = [{intensity}, {intensity}, {intensity}]
"#
    ));
    let solved = Solution::solve(&loaded.scene, &loaded.settings.radiosity, &|_| {}).unwrap();
    let r = &solved.refinement;
    // Under a light this low, neighbouring faces differ by more than 20 %
    // across the whole floor's top (64 faces); its unlit back is not
    // refined.
    assert_eq!(r.faces.len(), 64, "faces refined");
    let light = Vec3::new(0.1, 0.2, h);
    let mut checked = 0;
    for &f in &r.faces {
        let face = &solved.patches.faces[f as usize];
        let elements = r.of(f as usize).unwrap();
        for b in 0..r.m {
            for a in 0..r.m {
                let e = face.part(a, b, r.m).unwrap();
                let d = light - e.center;
                let exact = if face.normal.z > 0.0 { rho * intensity * h / d.length().powi(3) } else { 0.0 };
                let got = elements[(a + r.m * b) as usize].x;
                assert!(
                    (got - exact).abs() <= 1e-5 * exact.max(1e-3),
                    "element ({a}, {b}) of face {f}: {got} vs {exact}"
                );
                // The camera sees B / pi there (the fine grid's cell centre).
                if face.normal.z > 0.0 {
                    let (face, at) = hit_face(&loaded.scene, &solved, e.center + Vec3::Z, -Vec3::Z);
                    let seen = solved.radiance(face, at).x * std::f32::consts::PI;
                    assert!((seen - got).abs() <= 1e-4 * got, "seen {seen} vs element {got}");
                }
                checked += 1;
            }
        }
    }
    eprintln!("{} faces refined, {checked} elements at the closed form", r.faces.len());
}

/// The face a ray from `from` along `dir` lands on, and where on it.
fn hit_face(scene: &Scene, solved: &Solution, from: Vec3, dir: Vec3) -> (usize, Vec2) {
    let Passed::Surface(hit) = scene.pass(Ray::new(from, dir), None, |_, _, _| true) else { panic!("missed") };
    solved.patches.face_at(scene, &hit).expect("a face")
}

/// A radiosity scene of the OBJ text `obj` (material albedo 0.5, patches
/// of 0.3) under a point light at `light`, seen from `eye` (the solve
/// does not depend on it), solved.
fn solved_mesh(obj: &str, eye: [f32; 3], light: [f32; 3]) -> (photon_render::scene::Loaded, Solution) {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("m.obj"), obj).unwrap();
    let text = format!(
        "[render]\nintegrator = \"radiosity\"\n[camera]\nposition = {eye:?}\nlook_at = [0, 0, 0]\n\
         [radiosity]\npatch_size = 0.3\n[materials.m]\ntype = \"diffuse\"\nalbedo = [0.5, 0.5, 0.5]\n\
         [[shapes]]\ntype = \"mesh\"\nfile = \"m.obj\"\nmaterial = \"m\"\n\
         [[lights]]\ntype = \"point\"\nposition = {light:?}\nintensity = [1, 1, 1]\n",
    );
    let loaded = parse(&dir.path().join("m.toml"), &text, &Overrides::default()).unwrap();
    let solved = Solution::solve(&loaded.scene, &loaded.settings.radiosity, &|_| {}).unwrap();
    (loaded, solved)
}

/// Radiance a hair either side of `p` (on the plane z = 0, seen from
/// above) across the direction `across` is closer than the flat faces'
/// own step there; the two faces found.
fn assert_continuous_across(scene: &Scene, solved: &Solution, p: Vec3, across: Vec3) -> (usize, usize) {
    let across = across.normalize() * 1e-4;
    let (fa, aa) = hit_face(scene, solved, p + across + Vec3::Z, -Vec3::Z);
    let (fb, ab) = hit_face(scene, solved, p - across + Vec3::Z, -Vec3::Z);
    let (la, lb) = (solved.radiance(fa, aa).x, solved.radiance(fb, ab).x);
    let step = (solved.b[fa].x - solved.b[fb].x).abs() / std::f32::consts::PI;
    eprintln!("at {p}: faces {fa} and {fb}, radiance {la} and {lb}, flat step {step}");
    assert!((la - lb).abs() < 0.05 * step.max(1e-6) + 1e-6, "{la} vs {lb} across faces {fa}, {fb} (flat step {step})");
    (fa, fb)
}

/// A mesh floor (two triangles, each cut into sub-triangles) under a
/// point light: every camera hit finds the sub-triangle that holds it
/// (its barycentrics rebuild the point), and the Gouraud display is
/// continuous across the sub-triangles' edges (y = -0.4 is one: the
/// lower triangle's edges are cut in 10) and the triangles' shared
/// diagonal: two points a hair apart on either side see radiance closer
/// than the flat faces' own step there.
#[test]
fn mesh_faces_are_found_and_shaded_smoothly() {
    let floor = "v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nf 1 2 3\nf 1 3 4\n";
    let (loaded, solved) = solved_mesh(floor, [0.0, -3.0, 2.0], [0.3, -0.2, 0.5]);
    let scene = &loaded.scene;
    let mut rng = photon_render::sampling::Rng::new(1, photon_render::sampling::Pass::Test, 0, 0);
    for _ in 0..500 {
        let p = Vec3::new(rng.f32() * 1.98 - 0.99, rng.f32() * 1.98 - 0.99, 0.0);
        let (face, at) = hit_face(scene, &solved, p + Vec3::Z, -Vec3::Z);
        let Extent::Triangle([a, b, c]) = solved.patches.faces[face].extent else { panic!("not a triangle") };
        assert!(at.x >= 0.0 && at.y >= 0.0 && at.x + at.y <= 1.0 + 1e-5, "barycentrics {at}");
        let rebuilt = a + (b - a) * at.x + (c - a) * at.y;
        assert!((rebuilt - p).length() < 1e-4, "face {face} holds {rebuilt}, not {p}");
        assert!(solved.patches.faces[face].normal.z > 0.0, "the top side");
    }
    // Across the diagonal x = y, and across a sub-triangle edge.
    for (p, across) in [(Vec3::new(0.2, 0.2, 0.0), Vec3::new(1.0, -1.0, 0.0)), (Vec3::new(0.5, -0.4, 0.0), Vec3::Y)] {
        let (fa, fb) = assert_continuous_across(scene, &solved, p, across);
        assert_ne!(fa, fb);
    }
}

/// A sphere lit from one side, seen across phi = 0 (the seam of its
/// zones' grid): points a hair either side land on the first and the
/// last column of zones, and the radiance there agrees (the
/// interpolation wraps), though the faces' own radiosities differ.
#[test]
fn a_sphere_is_continuous_across_its_seam() {
    let loaded = common::scene(
        r#"
[render]
integrator = "radiosity"
[camera]
position = [4, 0, 0]
look_at = [0, 0, 0]
[radiosity]
patch_size = 0.3
subdivide = 1
[materials.m]
type = "diffuse"
albedo = [0.5, 0.5, 0.5]
[[shapes]]
type = "sphere"
center = [0, 0, 0]
radius = 1
material = "m"
[[lights]]
type = "point"
position = [2, 2, 0.5]
intensity = [5, 5, 5]
"#,
    );
    let scene = &loaded.scene;
    let solved = Solution::solve(scene, &loaded.settings.radiosity, &|_| {}).unwrap();
    for z in [-0.5f32, 0.0, 0.3] {
        let on = |phi: f32| {
            let r = (1.0 - z * z).sqrt();
            let p = Vec3::new(r * phi.cos(), r * phi.sin(), z);
            hit_face(scene, &solved, 3.0 * p, -p)
        };
        let ((fa, aa), (fb, ab)) = (on(1e-4), on(-1e-4));
        let (ca, cb) = (solved.patches.cell(fa).unwrap(), solved.patches.cell(fb).unwrap());
        assert_eq!((ca.j, cb.j), (0, ca.nv - 1), "columns either side of the seam");
        let (la, lb) = (solved.radiance(fa, aa).x, solved.radiance(fb, ab).x);
        let step = (solved.b[fa].x - solved.b[fb].x).abs() / std::f32::consts::PI;
        eprintln!("z {z}: radiance {la} and {lb}, flat step {step}");
        assert!(step > 0.0 && (la - lb).abs() < 0.05 * step, "{la} vs {lb} (flat step {step})");
    }
}

/// Two mesh triangles of very different sizes sharing an edge: the
/// mesh is cut evenly, so their lattice points meet along it and the
/// Gouraud display is continuous across it (a jump there would be the
/// flat faces' own step).
#[test]
fn unequal_mesh_triangles_shade_continuously_across_their_edge() {
    let two = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 3 3 0\nf 1 2 3\nf 2 4 3\n";
    let (loaded, solved) = solved_mesh(two, [1.0, 1.0, 5.0], [0.2, 0.3, 0.4]);
    for t in [0.3f32, 0.5, 0.8] {
        assert_continuous_across(&loaded.scene, &solved, Vec3::new(1.0 - t, t, 0.0), Vec3::new(1.0, 1.0, 0.0));
    }
}

//! Known-answer tests of the path tracer (and of the light tracer, its
//! adjoint): each renders a scene whose radiance has a closed form and
//! checks the image against it, with a tolerance derived from the
//! estimator's noise.

mod common;
use common::{mean_std, render, scene, z_bound};
use std::f64::consts::PI;

/// A diffuse quad under a point light, seen straight from above: each
/// pixel must equal the average of albedo/pi * I cos(theta) / d^2 over the
/// pixel's footprint (the only light path is camera -> quad -> light).
struct LitQuad;

impl LitQuad {
    const ALBEDO: f64 = 0.6;
    const INTENSITY: f64 = 2.0;
    const H: f64 = 3.0;
    const LIGHT: [f64; 3] = [0.3, 0.2, 1.0];
    const SIZE: u32 = 32;
    const FOV: f64 = 30.0;

    fn scene(integrator: &str, spp: u32, seed: u64) -> photon_render::scene::Loaded {
        let (a, i, l, w) = (Self::ALBEDO, Self::INTENSITY, Self::LIGHT, Self::SIZE);
        scene(&format!(
            r#"
[render]
integrator = "{integrator}"
width = {w}
height = {w}
spp = {spp}
seed = {seed}
max_depth = 4
[camera]
position = [0, 0, {h}]
look_at = [0, 0, 0]
fov = {fov}
[materials.m]
type = "diffuse"
albedo = [{a}, {a}, {a}]
[[shapes]]
type = "quad"
origin = [-2, -2, 0]
edge_u = [4, 0, 0]
edge_v = [0, 4, 0]
material = "m"
[[lights]]
type = "point"
position = [{}, {}, {}]
intensity = [{i}, {i}, {i}]
"#,
            l[0],
            l[1],
            l[2],
            h = Self::H,
            fov = Self::FOV
        ))
    }

    /// Pixel (px, py)'s exact value (its footprint's average, by a 16 x 16
    /// midpoint rule) and the integrand's range over the footprint.
    fn exact(px: u32, py: u32) -> (f64, f64, f64) {
        let l = Self::LIGHT;
        let radiance = |x: f64, y: f64| {
            let d = [l[0] - x, l[1] - y, l[2]];
            let d2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
            Self::ALBEDO / PI * Self::INTENSITY * (l[2] / d2.sqrt()) / d2
        };
        // The camera looks straight down, so film (fx, fy) lands on the plane
        // at h tan(fov/2) ((2 fx / W - 1) aspect, 1 - 2 fy / H): an affine map.
        let tan_half = (Self::FOV.to_radians() / 2.0).tan();
        let n = f64::from(Self::SIZE);
        let plane =
            |fx: f64, fy: f64| (Self::H * tan_half * (2.0 * fx / n - 1.0), Self::H * tan_half * (1.0 - 2.0 * fy / n));
        let (mut sum, mut lo, mut hi) = (0.0, f64::MAX, f64::MIN);
        for j in 0..16 {
            for i in 0..16 {
                let (x, y) =
                    plane(f64::from(px) + (f64::from(i) + 0.5) / 16.0, f64::from(py) + (f64::from(j) + 0.5) / 16.0);
                let v = radiance(x, y);
                sum += v;
                lo = lo.min(v);
                hi = hi.max(v);
            }
        }
        (sum / 256.0, lo, hi)
    }
}

#[test]
fn point_light_on_diffuse_quad() {
    let spp = 16;
    let film = render(&LitQuad::scene("path", spp, 0), 2);
    let z = z_bound((LitQuad::SIZE * LitQuad::SIZE) as usize);
    for py in 0..LitQuad::SIZE {
        for px in 0..LitQuad::SIZE {
            let (mean, lo, hi) = LitQuad::exact(px, py);
            // Uniform samples over the footprint: std <= range / sqrt(12)
            // per sample (bounded by a uniform spread), over spp samples.
            // Plus f32 rounding (1e-5 relative) and the midpoint rule's error
            // (second order, far below the range over 16).
            let sigma = (hi - lo) / (12.0 * f64::from(spp)).sqrt();
            let tol = z * sigma + (hi - lo) / 16.0 + 1e-5 * mean;
            let got = f64::from(film.get(px, py).x);
            assert!((got - mean).abs() <= tol, "pixel ({px}, {py}): {got} vs {mean} +- {tol}");
        }
    }
}

/// The light tracer on the same quad: its splats through the camera's
/// importance must give every pixel the same closed form. A pixel's noise
/// is the count of light paths landing in its footprint, so the tolerance
/// comes from 16 independent renders (seeds): the image's mean within
/// Student's t bound for 15 degrees of freedom at 1e-6 (7.9 standard
/// errors), and each pixel's mean within the same bound shared over the
/// 1,024 pixels (13.4, both by numerical integration of the t density)
/// plus the midpoint rule's error.
#[test]
fn point_light_on_diffuse_quad_by_light_tracing() {
    let runs: Vec<photon_render::raster::Image> =
        (0..16).map(|seed| render(&LitQuad::scene("light", 256, seed), 2)).collect();
    let n = LitQuad::SIZE;
    let mut exact_sum = 0.0;
    for py in 0..n {
        for px in 0..n {
            let (exact, lo, hi) = LitQuad::exact(px, py);
            exact_sum += exact;
            let values: Vec<f64> = runs.iter().map(|f| f64::from(f.get(px, py).x)).collect();
            let (mean, std) = mean_std(&values);
            let se = std / 4.0;
            assert!(se > 0.0, "pixel ({px}, {py}) has no noise");
            let tol = 13.4 * se + (hi - lo) / 16.0 + 1e-5 * exact;
            assert!((mean - exact).abs() <= tol, "pixel ({px}, {py}): {mean} +- {se} vs {exact}");
        }
    }
    let exact = exact_sum / f64::from(n * n);
    let means: Vec<f64> =
        runs.iter().map(|f| f.pixels.iter().map(|p| f64::from(p.x)).sum::<f64>() / f64::from(n * n)).collect();
    let (mean, std) = mean_std(&means);
    let se = std / 4.0;
    assert!((mean - exact).abs() <= 7.9 * se, "image mean {mean} +- {se} vs {exact}");
    assert!(se < 0.01 * exact, "standard error {se} of {exact}");
}

/// The white furnace: a closed box whose faces all emit Le and reflect with
/// albedo rho. Radiance is Le / (1 - rho) everywhere.
#[test]
fn furnace_box() {
    let (le, rho) = (0.5f64, 0.7f64);
    let s = common::furnace_box("path", 32, 16, 0, le, rho);
    let film = render(&s, 2);
    let exact = le / (1.0 - rho);
    // Truncation at max_depth loses rho^(201) Le / (1 - rho): negligible.
    let values: Vec<f64> = film.pixels.iter().map(|p| f64::from(p.y)).collect();
    let (mean, std) = mean_std(&values);
    let se = std / (values.len() as f64).sqrt();
    assert!((mean - exact).abs() < z_bound(1) * se, "mean {mean} vs {exact} (se {se})");
    // Every 8 x 8 block, from its own spread.
    for by in 0..4 {
        for bx in 0..4 {
            let block: Vec<f64> = (0..64).map(|i| f64::from(film.get(bx * 8 + i % 8, by * 8 + i / 8).y)).collect();
            let (m, sd) = mean_std(&block);
            let tol = z_bound(16) * sd / 8.0;
            assert!((m - exact).abs() < tol, "block ({bx},{by}): {m} vs {exact} +- {tol}");
        }
    }
}

/// The furnace with a two-sided emitter inside it: a quad that emits Le
/// and reflects rho from both sides adds surface to the furnace but
/// changes no radiance, Le / (1 - rho) everywhere. The camera sees the
/// quad's back, and every integrator that can follow emitters both ways
/// must find its back side's emission (a one-sided quad would show as a
/// darker patch, and would darken the box around it).
#[test]
fn a_two_sided_emitter_in_the_furnace_changes_nothing() {
    let (le, rho) = (0.5f64, 0.7f64);
    let inner = format!(
        "[[shapes]]\ntype = \"quad\"\norigin = [0.6, -0.8, -0.8]\nedge_u = [0, 1.6, 0]\nedge_v = [0, 0, 1.2]\n\
         material = \"m\"\nemission = [{le}, {le}, {le}]\ntwo_sided = true\n"
    );
    for (integrator, spp) in [("path", 8), ("bdpt", 4), ("light", 8)] {
        common::check_mean(&format!("{integrator}, two-sided emitter"), le / (1.0 - rho), |seed| {
            render(&common::scene(&(common::furnace_text(integrator, 16, spp, seed, le, rho) + &inner)), 2)
        });
    }
}

/// A glass sphere in a uniform white environment (no other light) renders
/// as the environment: Fresnel reflection and refraction conserve energy,
/// and the radiance scaling on entering and leaving cancels.
#[test]
fn glass_sphere_in_white_background_is_invisible() {
    let s = scene(
        r#"
[render]
integrator = "path"
width = 32
height = 32
spp = 16
max_depth = 1000
background = [1, 1, 1]
[camera]
position = [0, 0, 3]
look_at = [0, 0, 0]
fov = 45
[materials.glass]
type = "dielectric"
ior = 1.5
[[shapes]]
type = "sphere"
center = [0, 0, 0]
radius = 1
material = "glass"
"#,
    );
    let film = render(&s, 2);
    // Every path returns exactly 1: each interface picks reflection or
    // refraction with its Fresnel probability (weight 1), the radiance scale
    // (1/1.5^2 in, 1.5^2 out) cancels, and Russian roulette divides it out.
    // Only a path still inside after 1000 bounces would lose energy. Inside
    // a sphere every bounce meets the surface at the angle the ray entered
    // with, whose reflectance F equals the outside one (reciprocity): a
    // path stays in for n bounces with probability F^n, which is not small
    // for rays grazing the silhouette (F = 0.9 at 89.2 degrees: 0.9^64 =
    // 1e-3), but F^1000 > 1e-9 needs F > 0.9999, incidence within 0.01
    // degrees of grazing: a fraction 3e-8 of the sphere's disc. So the only
    // tolerance is f32 rounding of the weights (a few ulps per bounce).
    let mut hit_sphere = 0;
    for (i, p) in film.pixels.iter().enumerate() {
        assert!((p.x - 1.0).abs() < 1e-4 && (p.y - 1.0).abs() < 1e-4, "pixel {i}: {p}");
        if p.x != 1.0 {
            hit_sphere += 1;
        }
    }
    // The sphere fills most of the view (rounding shows where it is), so the
    // test would catch a sphere that darkened or brightened the background.
    assert!(hit_sphere > film.pixels.len() / 4, "only {hit_sphere} pixels touched the sphere");
}

/// A ray reflecting inside a sphere keeps meeting it at the radius: the
/// hit normal is unit length even when the hit point is a few ulps off the
/// surface, so the error of one bounce does not feed the next (it once
/// drifted inward by 1e-4 after 8 bounces, and by 0.1 after 12).
#[test]
fn reflections_inside_a_sphere_stay_on_it() {
    let s = scene(
        r#"
[camera]
position = [0, 0, 0.5]
look_at = [0, 0, 0]
[materials.m]
type = "mirror"
[[shapes]]
type = "sphere"
center = [0.1, -0.2, 0.3]
radius = 1.7
material = "m"
"#,
    );
    let center = photon_render::math::Vec3::new(0.1, -0.2, 0.3);
    let mut ray = photon_render::math::Ray::new(
        photon_render::math::Vec3::new(0.3, 0.1, 0.2),
        photon_render::math::Vec3::new(0.6, 0.7, -0.4).normalize(),
    );
    for bounce in 0..2000 {
        let hit = s.scene.intersect(&ray).expect("inside a closed sphere every ray hits");
        let r = (hit.p - center).length();
        assert!((r - 1.7).abs() < 1e-5, "bounce {bounce}: radius {r}");
        let n = hit.shading.n;
        assert!((n.length() - 1.0).abs() < 1e-6);
        let wi = photon_render::math::reflect(-ray.dir, if n.dot(ray.dir) > 0.0 { -n } else { n });
        ray = photon_render::scene::spawn(&hit, wi);
    }
}

/// A textured quad filling the view under a white background shows its
/// texture: the only light is the background, nothing else is in the
/// scene, so a diffuse point reflects exactly its albedo, and each 4 x 4
/// block's mean over 16 renders must match the texture averaged over
/// the block's footprint (the quad is perpendicular to the view, so
/// pixels map linearly to its (s, t): s to the right, t up), within
/// Student's t of the renders' spread. A texture turned, mirrored or
/// shifted by a texel fails by far more.
#[test]
fn a_textured_quad_shows_its_texture() {
    use photon_render::color::Rgb;
    use photon_render::imagefile::{self, Encoding};
    use photon_render::math::Vec2;
    use photon_render::raster::Image;
    use photon_render::texture::{ImageTexture, Wrap};
    let dir = tempfile::tempdir().unwrap();
    let mut texels = Image::new(3, 2).unwrap();
    texels.pixels = vec![
        Rgb::new(0.8, 0.1, 0.1),
        Rgb::new(0.1, 0.8, 0.1),
        Rgb::new(0.1, 0.1, 0.8),
        Rgb::new(0.6, 0.6, 0.1),
        Rgb::new(0.1, 0.6, 0.6),
        Rgb::new(0.5, 0.5, 0.5),
    ];
    let file = dir.path().join("t.png");
    imagefile::write(&texels, &file, 0.0).unwrap();
    let mut texture = ImageTexture::new(imagefile::read_texture(&file, Encoding::Srgb).unwrap());
    texture.wrap = Wrap::Clamp;
    let size = 16u32;
    let fov = 2.0 * 0.5f64.atan().to_degrees();
    let text = |seed: u64| {
        format!(
            r#"
[render]
integrator = "path"
width = {size}
height = {size}
spp = 4
seed = {seed}
background = [1, 1, 1]
[camera]
position = [0, 0, 1]
look_at = [0, 0, 0]
fov = {fov}
[textures.t]
file = "t.png"
wrap = "clamp"
[materials.m]
type = "diffuse"
texture = "t"
[[shapes]]
type = "quad"
origin = [-0.5, -0.5, 0]
edge_u = [1, 0, 0]
edge_v = [0, 1, 0]
material = "m"
"#
        )
    };
    let renders: Vec<Image> = (0..16)
        .map(|seed| {
            let path = dir.path().join("s.toml");
            let loaded = photon_render::scene::parse(&path, &text(seed), &Default::default()).unwrap();
            render(&loaded, 2)
        })
        .collect();
    let block = 4u32;
    for by in 0..size / block {
        for bx in 0..size / block {
            // The texture's mean over the block, from 8 x 8 points a pixel.
            let mut want = Rgb::ZERO;
            let n = block * 8;
            for j in 0..n {
                for i in 0..n {
                    let s = (f64::from(bx * block) + (f64::from(i) + 0.5) / 8.0) / f64::from(size);
                    let t = 1.0 - (f64::from(by * block) + (f64::from(j) + 0.5) / 8.0) / f64::from(size);
                    want += texture.eval(Vec2::new(s as f32, t as f32));
                }
            }
            let want = want / (n * n) as f32;
            for c in 0..3 {
                let means: Vec<f64> = renders
                    .iter()
                    .map(|r| f64::from(r.block_mean(bx * block, by * block, (bx + 1) * block, (by + 1) * block)[c]))
                    .collect();
                let (mean, std) = mean_std(&means);
                let se = std / 4.0;
                let exact = f64::from(want[c]);
                assert!(
                    (mean - exact).abs() < common::T15 * se + 1e-6,
                    "block ({bx}, {by}) channel {c}: {mean} +- {se} vs {exact}"
                );
                assert!(se < 0.02 * exact, "block ({bx}, {by}): standard error {se} of {exact}");
            }
        }
    }
}

/// A diffuse quad under an environment map: it sees the upper half of
/// the map and nothing else, so its radiance is rho / pi times the
/// irradiance E = integral of L cos over that half, here summed exactly
/// over the map's pixels (each constant over its solid angle, integrated
/// on a fine grid). The map is latitude-longitude with a bright "sun"
/// patch (importance sampling must find it), and its frame is turned so
/// its zenith is the scene's +y (the quad faces +y). Path, bdpt, photon
/// and light-tracer images against the closed form, each from 16
/// independent renders.
#[test]
fn a_quad_under_an_environment_map_reflects_its_upper_half() {
    use photon_render::color::Rgb;
    use photon_render::raster::Image;
    let dir = tempfile::tempdir().unwrap();
    let (w, h) = (32u32, 16u32);
    let mut sky = Image::new(w, h).unwrap();
    for y in 0..h {
        for x in 0..w {
            let sun = (5..8).contains(&x) && (3..5).contains(&y);
            sky.pixels[(y * w + x) as usize] =
                if sun { Rgb::new(40.0, 30.0, 20.0) } else { Rgb::new(0.2, 0.3, 0.3 + 0.02 * y as f32) };
        }
    }
    photon_render::imagefile::write(&sky, &dir.path().join("sky.exr"), 0.0).unwrap();
    // E in the map's frame (z up): each pixel's radiance times the
    // integral of cos theta over its upper part, on a 64 x 64 grid.
    let mut e = [0.0f64; 3];
    for y in 0..h {
        for x in 0..w {
            let l = sky.pixels[(y * w + x) as usize];
            let n = 64;
            let mut weight = 0.0f64;
            for j in 0..n {
                let theta = PI * (f64::from(y) + (f64::from(j) + 0.5) / f64::from(n)) / f64::from(h);
                // d omega = sin theta d theta d phi over the pixel's width.
                let cell = (PI / f64::from(h) / f64::from(n)) * (2.0 * PI / f64::from(w));
                weight += theta.cos().max(0.0) * theta.sin() * cell;
            }
            for c in 0..3 {
                e[c] += f64::from(l[c]) * weight;
            }
        }
    }
    let rho = 0.6;
    let want = rho / PI * e[1];
    for (integrator, spp) in [("path", 4), ("bdpt", 2), ("photon", 4), ("light", 1024)] {
        let text = |seed: u64| {
            format!(
                r#"
[render]
integrator = "{integrator}"
width = 8
height = 8
spp = {spp}
seed = {seed}
[photons]
global = 20000
[camera]
position = [0, 2, 0.01]
look_at = [0, 0, 0]
fov = 30
[materials.m]
type = "diffuse"
albedo = [{rho}, {rho}, {rho}]
[[shapes]]
type = "quad"
origin = [-3, 0, 3]
edge_u = [6, 0, 0]
edge_v = [0, 0, -6]
material = "m"
[[lights]]
type = "environment"
file = "sky.exr"
rotate = {{ axis = [1, 0, 0], degrees = -90 }}
"#
            )
        };
        common::check_mean(&format!("{integrator} under the map"), want, |seed| {
            let loaded =
                photon_render::scene::parse(&dir.path().join("s.toml"), &text(seed), &Default::default()).unwrap();
            render(&loaded, 2)
        });
    }
}

/// A normal map tilts the shading normal: a diffuse quad (tangent along
/// its edge_u, +x) whose map holds one texel, the normal tilted 40
/// degrees toward +x, under a directional light from 30 degrees toward
/// +x, reflects rho / pi E cos(10 degrees), the only light path there
/// is (so every pixel is that, to rounding). Turned the wrong way the
/// tilt would give cos(70 degrees).
#[test]
fn a_normal_map_tilts_the_shading_normal() {
    use photon_render::color::Rgb;
    use photon_render::raster::Image;
    let dir = tempfile::tempdir().unwrap();
    let (tilt, sun) = (40f64.to_radians(), 30f64.to_radians());
    let mut map = Image::new(1, 1).unwrap();
    map.pixels[0] = Rgb::new((0.5 + 0.5 * tilt.sin()) as f32, 0.5, (0.5 + 0.5 * tilt.cos()) as f32);
    photon_render::imagefile::write(&map, &dir.path().join("n.exr"), 0.0).unwrap();
    let (rho, e) = (0.5, 2.0);
    let text = format!(
        r#"
[render]
integrator = "path"
width = 8
height = 8
spp = 1
[camera]
position = [0, 0, 2]
look_at = [0, 0, 0]
fov = 20
[textures.n]
file = "n.exr"
encoding = "linear"
[materials.m]
type = "diffuse"
albedo = [{rho}, {rho}, {rho}]
[[shapes]]
type = "quad"
origin = [-1, -1, 0]
edge_u = [2, 0, 0]
edge_v = [0, 2, 0]
material = "m"
normal_map = "n"
[[lights]]
type = "directional"
direction = [{}, 0, {}]
irradiance = [{e}, {e}, {e}]
"#,
        -sun.sin(),
        -sun.cos()
    );
    let loaded = photon_render::scene::parse(&dir.path().join("s.toml"), &text, &Default::default()).unwrap();
    let image = render(&loaded, 2);
    let want = rho / PI * e * (tilt - sun).cos();
    for p in &image.pixels {
        assert!((f64::from(p.y) - want).abs() < 1e-4 * want, "{} vs {want}", p.y);
    }
}

/// Rough glass of index 1 bends nothing: a sphere of it under a white
/// background is invisible (pbrt-v4, too, takes index-1 glass as smooth).
#[test]
fn index_one_rough_glass_is_invisible() {
    let s = scene(
        r#"
[render]
integrator = "path"
width = 8
height = 8
spp = 2
background = [1, 1, 1]
[camera]
position = [0, 0, 3]
look_at = [0, 0, 0]
fov = 30
[materials.g]
type = "dielectric"
ior = 1.0
roughness = 0.3
[[shapes]]
type = "sphere"
center = [0, 0, 0]
radius = 1
material = "g"
"#,
    );
    for p in &render(&s, 2).pixels {
        assert!((p.y - 1.0).abs() < 1e-5, "{p}");
    }
}

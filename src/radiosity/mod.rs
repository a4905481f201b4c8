//! Radiosity (Goral et al. 1984; progressive refinement after Cohen,
//! Chen, Wallace and Greenberg 1988) for the diffuse part of a scene:
//! its surfaces cut into patches, each side of a patch a face with its
//! own radiosity B, solved by shooting: the face with the most unshot
//! power sends it to every face that sees it, by the form factor from
//! each receiver's centre to the shooter (Lambert's closed form for a
//! polygon, clipped to the receiver's hemisphere) times the fraction of
//! shadow rays to stratified points of the shooter that arrive. Point,
//! spot and directional lights and the background shoot once, first,
//! into every face; emissive shapes start with their exitance (pi Le)
//! unshot. Faces at shadow boundaries are then refined into elements
//! that gather the shot light at their own centres ([`refine`]), and the
//! camera sees the result interpolated ([`display`]). The solution holds
//! no camera: any view renders from it.
//!
//! Light that reaches diffuse surfaces through mirrors or glass (a
//! caustic) is not in a radiosity solution: specular surfaces only block
//! the shooting. They are ray-traced when the solution is displayed.

pub mod display;
pub mod form_factor;
pub mod patches;
pub mod refine;

pub use display::Display;
pub use patches::{Face, Patches};
pub use refine::Refinement;

use crate::color::{Rgb, luminance};
use crate::error::{Error, Result};
use crate::light::Light;
use crate::math::Vec2;
use crate::sampling::{Pass, Rng, cosine_hemisphere};
use crate::scene::Scene;
use crate::settings::RadiositySettings;
use rayon::prelude::*;
use std::path::Path;

/// A solved (or partly solved) radiosity system.
#[derive(Debug, Clone)]
pub struct Solution {
    /// The faces and where they lie.
    pub patches: Patches,
    /// Radiosity of each face (W / m^2 leaving it).
    pub b: Vec<Rgb>,
    /// Radiosity not yet shot, per face.
    pub unshot: Vec<Rgb>,
    /// The elements of the faces refined at shadow boundaries.
    pub refinement: Refinement,
    /// How the camera sees `b` and the elements.
    pub display: Display,
    /// What the solve did.
    pub stats: SolveStats,
}

/// A step of a solve, for progress reports.
#[derive(Debug, Clone, Copy)]
pub enum Step {
    /// A face has shot; this fraction of the emitted power is unshot.
    Shot(f64),
    /// Refinement begins, of this many elements.
    Refining(u64),
    /// One element has gathered.
    Element,
}

/// What a solve did, for the report.
#[derive(Debug, Clone, Copy, Default)]
pub struct SolveStats {
    /// Faces shot.
    pub shots: u64,
    /// Shadow rays cast.
    pub rays: u64,
    /// Power emitted into the faces (W): the emitters' and what the lights
    /// deliver to the faces.
    pub emitted: f64,
    /// Power absorbed by the faces so far (W).
    pub absorbed: f64,
    /// Unshot power left over emitted power.
    pub unshot_fraction: f64,
    /// Faces refined into elements.
    pub refined: u64,
    /// Elements they were refined into.
    pub elements: u64,
    /// Seconds solving.
    pub seconds: f64,
}

impl Solution {
    /// Solve `scene`'s radiosity under `settings` and refine it, telling
    /// `progress` of each step.
    ///
    /// # Errors
    /// The scene holds something radiosity cannot render (named).
    pub fn solve(scene: &Scene, settings: &RadiositySettings, progress: &(dyn Fn(Step) + Sync)) -> Result<Self> {
        let start = std::time::Instant::now();
        let patches = Patches::build(scene, settings.patch_size)?;
        let n = patches.faces.len();
        let mut b: Vec<Rgb> = patches.faces.iter().map(|f| f.emission).collect();
        let mut unshot = b.clone();
        let mut stats = SolveStats::default();
        for f in &patches.faces {
            stats.emitted += f64::from(luminance(f.emission)) * f64::from(f.area);
        }
        // The lights that are not shapes shoot first, once.
        for (li, light) in scene.lights.iter().enumerate() {
            if matches!(light, Light::Area { .. }) {
                continue;
            }
            let arriving: Vec<(Rgb, u64)> = (0..n)
                .into_par_iter()
                .map(|j| {
                    let mut rng = Rng::new(settings.seed, Pass::Radiosity, j as u64, li as u64 + 1);
                    irradiance_from(scene, light, &patches.faces[j], settings.samples, &mut rng)
                })
                .collect();
            for (j, (e, rays)) in arriving.into_iter().enumerate() {
                // A point light on a face's very centre has no finite irradiance there.
                if !e.is_finite() {
                    continue;
                }
                let f = &patches.faces[j];
                let gained = f.rho * e;
                b[j] += gained;
                unshot[j] += gained;
                stats.emitted += f64::from(luminance(e)) * f64::from(f.area);
                stats.absorbed += f64::from(luminance(e - gained)) * f64::from(f.area);
                stats.rays += rays;
            }
        }
        let power = |j: usize, u: &[Rgb]| f64::from(luminance(u[j])) * f64::from(patches.faces[j].area);
        while let Some(i) = (0..n).max_by(|&a, &c| power(a, &unshot).total_cmp(&power(c, &unshot))) {
            let left: f64 = (0..n).map(|j| power(j, &unshot)).sum();
            stats.unshot_fraction = if stats.emitted > 0.0 { left / stats.emitted } else { 0.0 };
            if stats.shots >= settings.max_shots || stats.unshot_fraction <= settings.threshold || left <= 0.0 {
                break;
            }
            let shot = std::mem::take(&mut unshot[i]);
            let shooter = &patches.faces[i];
            let received: Vec<(f32, u64)> = (0..n)
                .into_par_iter()
                .map(|j| {
                    if j == i {
                        return (0.0, 0);
                    }
                    let mut rng = Rng::new(settings.seed, Pass::Radiosity, j as u64, stats.shots.wrapping_add(1 << 32));
                    form_factor::from_face(scene, &patches.faces[j], shooter, settings.samples, &mut rng)
                })
                .collect();
            for (j, (ff, rays)) in received.into_iter().enumerate() {
                stats.rays += rays;
                if ff <= 0.0 {
                    continue;
                }
                let f = &patches.faces[j];
                let e = shot * ff;
                let gained = f.rho * e;
                b[j] += gained;
                unshot[j] += gained;
                stats.absorbed += f64::from(luminance(e - gained)) * f64::from(f.area);
            }
            stats.shots += 1;
            progress(Step::Shot(stats.unshot_fraction));
        }
        let (refinement, rays) = refine::refine(scene, &patches, &b, &unshot, settings, progress);
        stats.rays += rays;
        stats.refined = refinement.faces.len() as u64;
        stats.elements = refinement.values.len() as u64;
        stats.seconds = start.elapsed().as_secs_f64();
        let display = Display::new(&patches, &b, &refinement);
        Ok(Solution { patches, b, unshot, refinement, display, stats })
    }

    /// Radiance leaving face `face` toward the camera at `at` (parameters
    /// on a grid, barycentrics on a mesh face, as [`Patches::face_at`]
    /// gives them): B / pi, interpolated as [`Display`] does.
    #[must_use]
    pub fn radiance(&self, face: usize, at: Vec2) -> Rgb {
        self.display.radiosity(&self.patches, &self.b, &self.refinement, face, at) / std::f32::consts::PI
    }

    /// Whether `at` on face `face` lies on the edge of a face or element.
    #[must_use]
    pub fn near_edge(&self, face: usize, at: Vec2) -> bool {
        self.display.near_edge(&self.patches, face, at, self.refinement.m)
    }

    /// Write the solution to `path`: a header line with the faces' count
    /// and fingerprint and the refinement's size, then each face's
    /// radiosity as three little-endian f32, then each refined face's
    /// index (a little-endian u32) and its elements' radiosity.
    ///
    /// # Errors
    /// The file cannot be written.
    pub fn save(&self, path: &Path) -> Result<()> {
        let mut bytes = format!(
            "photon-render radiosity solution v2 faces {} fingerprint {:016x} refined {} subdivide {}\n",
            self.b.len(),
            self.patches.fingerprint,
            self.refinement.faces.len(),
            self.refinement.m
        )
        .into_bytes();
        let mut put = |v: &Rgb| {
            for c in [v.x, v.y, v.z] {
                bytes.extend_from_slice(&c.to_le_bytes());
            }
        };
        self.b.iter().for_each(&mut put);
        let mm = (self.refinement.m * self.refinement.m) as usize;
        for (k, &f) in self.refinement.faces.iter().enumerate() {
            bytes.extend_from_slice(&f.to_le_bytes());
            for v in &self.refinement.values[k * mm..(k + 1) * mm] {
                for c in [v.x, v.y, v.z] {
                    bytes.extend_from_slice(&c.to_le_bytes());
                }
            }
        }
        crate::imagefile::write_atomically(path, &bytes)
    }

    /// Read a solution that [`Self::save`] wrote for `scene`'s surfaces
    /// under `settings` (the camera may differ).
    ///
    /// # Errors
    /// The file cannot be read, is not a solution, or was solved for other
    /// surfaces or another patch size.
    pub fn load(scene: &Scene, settings: &RadiositySettings, path: &Path) -> Result<Self> {
        let bad = |msg: String| Error::Input { path: path.to_path_buf(), msg };
        let bytes = std::fs::read(path).map_err(|e| bad(e.to_string()))?;
        let end = bytes
            .iter()
            .position(|&c| c == b'\n')
            .ok_or_else(|| bad("not a radiosity solution (no header line)".into()))?;
        let header = std::str::from_utf8(&bytes[..end]).map_err(|_| bad("not a radiosity solution".into()))?;
        let words: Vec<&str> = header.split(' ').collect();
        let [
            "photon-render",
            "radiosity",
            "solution",
            "v2",
            "faces",
            faces,
            "fingerprint",
            print,
            "refined",
            refined,
            "subdivide",
            m,
        ] = words[..]
        else {
            return Err(bad(format!("not a radiosity solution of this version: {header:?}")));
        };
        let patches = Patches::build(scene, settings.patch_size)?;
        let count = |what: &str, text: &str| text.parse::<usize>().map_err(|_| bad(format!("bad {what} {text:?}")));
        let (faces, refined, m) =
            (count("face count", faces)?, count("refined count", refined)?, count("subdivide", m)?);
        if faces != patches.faces.len() || print != format!("{:016x}", patches.fingerprint) {
            return Err(bad(format!(
                "solved for other surfaces or another patch_size ({faces} faces, fingerprint {print}; this scene has {} faces, fingerprint {:016x})",
                patches.faces.len(),
                patches.fingerprint
            )));
        }
        if !(1..=16).contains(&m) || refined > faces {
            return Err(bad(format!("{refined} faces refined {m} x {m} does not fit {faces} faces")));
        }
        let data = &bytes[end + 1..];
        let expected = faces * 12 + refined * (4 + m * m * 12);
        if data.len() != expected {
            return Err(bad(format!("{} bytes of radiosity for {faces} faces (expected {expected})", data.len())));
        }
        let word = |k: usize| [data[4 * k], data[4 * k + 1], data[4 * k + 2], data[4 * k + 3]];
        let rgb = |k: usize| {
            Rgb::new(f32::from_le_bytes(word(k)), f32::from_le_bytes(word(k + 1)), f32::from_le_bytes(word(k + 2)))
        };
        let b: Vec<Rgb> = (0..faces).map(|j| rgb(3 * j)).collect();
        let mut refinement = Refinement { m: m as u32, faces: Vec::with_capacity(refined), values: Vec::new() };
        let mut k = 3 * faces;
        for _ in 0..refined {
            let f = u32::from_le_bytes(word(k));
            if f as usize >= faces
                || refinement.faces.last().is_some_and(|&last| last >= f)
                || patches.cell(f as usize).is_none()
            {
                return Err(bad(format!("refined face {f} is out of order or not a grid face")));
            }
            refinement.faces.push(f);
            refinement.values.extend((0..m * m).map(|e| rgb(k + 1 + 3 * e)));
            k += 1 + 3 * m * m;
        }
        if b.iter().chain(&refinement.values).any(|v| !v.is_finite() || v.min_element() < 0.0) {
            return Err(bad("a radiosity that is negative or not finite".into()));
        }
        let display = Display::new(&patches, &b, &refinement);
        Ok(Solution { unshot: vec![Rgb::ZERO; faces], patches, b, refinement, display, stats: SolveStats::default() })
    }
}

/// The irradiance `light` (a point, spot, directional light or the
/// background) gives the centre of `face`, and the shadow rays it took
/// (the background: `samples` cosine-weighted rays over the face's side).
fn irradiance_from(scene: &Scene, light: &Light, face: &Face, samples: u32, rng: &mut Rng) -> (Rgb, u64) {
    let ctx = scene.light_context();
    if matches!(light, Light::Background { .. } | Light::Environment(_)) {
        let frame = crate::math::Frame::from_normal(face.normal);
        let mut open = Rgb::ZERO;
        for _ in 0..samples {
            let wi = frame.to_world(cosine_hemisphere(rng.vec2()));
            if scene.transmittance(face.ray(wi), f32::INFINITY, None, rng) != Rgb::ZERO {
                open += light.radiance_from(wi);
            }
        }
        // E = pi times the cosine-weighted mean radiance of the open sky.
        return (open * (std::f32::consts::PI / samples as f32), u64::from(samples));
    }
    let Some(ls) = light.sample_li(&ctx, face.center, Vec2::ZERO) else { return (Rgb::ZERO, 0) };
    let cos = ls.wi.dot(face.normal);
    if cos <= 0.0 {
        return (Rgb::ZERO, 0);
    }
    let tr = scene.transmittance(face.ray(ls.wi), ls.dist, None, rng);
    (ls.li * tr * cos, 1)
}

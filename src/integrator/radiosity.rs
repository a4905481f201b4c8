//! The radiosity integrator: a two-pass method in the sense of Wallace,
//! Cohen and Greenberg (1987). `prepare` solves the scene's radiosity
//! (or reads a stored solution); each camera sample then follows its ray
//! through mirrors and glass (exactly, as delta lobes) to the first
//! diffuse surface and returns the radiance its solution gives there,
//! B / pi interpolated across the face. Light that reached diffuse
//! surfaces through mirrors or glass is not in the solution (the caustic
//! is missing), and point, spot and directional lights are not seen
//! directly.

use super::{Progress, RayCount, Stage};
use crate::color::Rgb;
use crate::error::Result;
use crate::material::Transport;
use crate::math::Ray;
use crate::radiosity::{Patches, Solution, Step};
use crate::sampler::Sampler;
use crate::scene::{Passed, Scene, spawn};
use crate::settings::Settings;
use std::path::PathBuf;

/// The radiosity integrator, its settings and its solution.
#[derive(Debug)]
pub struct RadiosityIntegrator {
    /// Its settings.
    pub settings: Settings,
    /// The solution, once prepared.
    pub solution: Option<Solution>,
    /// Read the solution from here instead of solving.
    pub load_from: Option<PathBuf>,
    /// Draw the faces' edges over the solution.
    pub show_patches: bool,
}

impl RadiosityIntegrator {
    /// The integrator for `scene`, refusing what radiosity cannot render.
    ///
    /// # Errors
    /// A glossy, measured or translucent material (named), or media.
    pub fn new(scene: &Scene, settings: Settings) -> Result<Self> {
        Patches::build(scene, settings.radiosity.patch_size)?;
        Ok(RadiosityIntegrator { settings, solution: None, load_from: None, show_patches: false })
    }

    /// Solve (progress in shots), or read the stored solution.
    ///
    /// # Errors
    /// The stored solution cannot be read or is another scene's.
    pub fn prepare(&mut self, scene: &Scene, progress: &dyn Progress) -> Result<()> {
        let settings = &self.settings.radiosity;
        self.solution = Some(match &self.load_from {
            Some(path) => Solution::load(scene, settings, path)?,
            None => {
                // The shots' bar runs in thousandths of the way, on a log
                // scale, from all the power unshot to the threshold.
                progress.begin(Stage::Shots, 1000);
                let done = std::sync::atomic::AtomicU64::new(0);
                let goal = settings.threshold.max(1e-12).ln();
                let solution = Solution::solve(scene, settings, &|step| match step {
                    Step::Shot(unshot) => {
                        let now = ((unshot.max(1e-300).ln() / goal).clamp(0.0, 1.0) * 1000.0) as u64;
                        let before = done.fetch_max(now, std::sync::atomic::Ordering::Relaxed);
                        if now > before {
                            progress.advance(now - before);
                        }
                    }
                    Step::Refining(elements) => {
                        progress.end();
                        progress.begin(Stage::Elements, elements);
                    }
                    Step::Element => progress.advance(1),
                })?;
                progress.end();
                solution
            }
        });
        Ok(())
    }

    /// Radiance along camera ray `ray`.
    pub fn radiance(&self, scene: &Scene, mut ray: Ray, sampler: &mut Sampler, rays: &mut RayCount) -> Rgb {
        let Some(solution) = &self.solution else { return Rgb::ZERO };
        let mut beta = Rgb::ONE;
        let mut l = Rgb::ZERO;
        for _ in 0..=self.settings.max_depth.min(1000) {
            rays.total += 1;
            let hit = match scene.pass(ray, None, |_, _, _| true) {
                Passed::Surface(hit) => hit,
                Passed::Escaped => return l + beta * scene.background_radiance(ray.dir),
                Passed::Stopped => return l,
            };
            if let Some((face, st)) = solution.patches.face_at(scene, &hit) {
                if self.show_patches && solution.near_edge(face, st) {
                    return l;
                }
                return l + beta * textured(scene, &hit, solution.radiance(face, st));
            }
            // A mirror or glass: followed as its delta lobes sample it.
            l += beta * scene.emitted(&hit);
            let material = scene.material(&hit);
            let material = &*material;
            let Some(s) =
                material.sample(&hit.shading, -ray.dir, sampler.get_2d(), sampler.get_1d(), Transport::Radiance)
            else {
                return l;
            };
            beta *= s.weight;
            if beta == Rgb::ZERO {
                return l;
            }
            ray = spawn(&hit, s.wi);
        }
        l
    }
}

/// Radiance `l` of a patch at `hit`, with its texture's detail put back:
/// the solution sees a textured surface at its texture's mean albedo, so
/// the reflected part (all but the emission) is scaled by the texel's
/// albedo over that mean.
fn textured(scene: &Scene, hit: &crate::scene::Hit, l: Rgb) -> Rgb {
    let m = scene.shapes[hit.shape as usize].material as usize;
    if scene.material_textures[m].is_none() {
        return l;
    }
    let (Some(mean), Some(texel)) = (scene.mean_albedo(m), scene.material(hit).albedo()) else { return l };
    let ratio = Rgb::new(
        if mean.x > 0.0 { texel.x / mean.x } else { 0.0 },
        if mean.y > 0.0 { texel.y / mean.y } else { 0.0 },
        if mean.z > 0.0 { texel.z / mean.z } else { 0.0 },
    );
    let le = scene.emitted(hit);
    le + (l - le) * ratio
}

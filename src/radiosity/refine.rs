//! Adaptive subdivision where the radiosity changes fast, after Cohen,
//! Greenberg, Immel and Brock (1986): once the patches are solved, a grid
//! face whose luminance differs from a neighbour's on the same side by
//! more than `contrast` of the larger (a shadow's edge, the bright foot
//! of a lamp) is cut into m x m elements, and each element gathers at its
//! own centre what every face has shot (its shot radiosity times the
//! same form factor the shooting uses, visibility included) and what the
//! point, spot and directional lights and the background give it. The
//! elements receive and do not shoot: the patches' solution stands, and
//! the elements resolve it finely where the eye would see the coarse
//! grid. Mesh faces are not refined.

use super::form_factor;
use super::patches::Patches;
use super::{Step, irradiance_from};
use crate::color::{Rgb, luminance};
use crate::light::Light;
use crate::sampling::{Pass, Rng};
use crate::scene::Scene;
use crate::settings::RadiositySettings;
use rayon::prelude::*;

/// The elements of the refined faces.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Refinement {
    /// Elements per side of a refined face.
    pub m: u32,
    /// The refined faces, in increasing order.
    pub faces: Vec<u32>,
    /// Each refined face's m^2 elements' radiosity in turn, element
    /// (a, b) (a along the face's first parameter) at a + m b.
    pub values: Vec<Rgb>,
}

impl Refinement {
    /// The elements' radiosity of face `face`, if it is refined.
    #[must_use]
    pub fn of(&self, face: usize) -> Option<&[Rgb]> {
        let k = self.faces.binary_search(&(face as u32)).ok()?;
        let mm = (self.m * self.m) as usize;
        Some(&self.values[k * mm..(k + 1) * mm])
    }
}

/// The grid faces to refine: those whose luminance differs from a
/// neighbour's by more than `contrast` of the larger, leaving out pairs
/// that are both darker than a millionth of the brightest face.
#[must_use]
pub fn marked(patches: &Patches, b: &[Rgb], contrast: f64) -> Vec<u32> {
    let lum: Vec<f64> = b.iter().map(|&v| f64::from(luminance(v))).collect();
    let floor = 1e-6 * lum.iter().copied().fold(0.0, f64::max);
    (0..b.len())
        .filter(|&f| {
            patches.neighbours(f).into_iter().any(|n| {
                let (hi, lo) = (lum[f].max(lum[n]), lum[f].min(lum[n]));
                hi > floor && hi - lo > contrast * hi
            })
        })
        .map(|f| f as u32)
        .collect()
}

/// Refine the faces of `patches` that [`marked`] picks, given the solved
/// radiosity `b` and what is left `unshot`, telling `progress` of each
/// element; with the shadow rays cast.
#[must_use]
pub fn refine(
    scene: &Scene,
    patches: &Patches,
    b: &[Rgb],
    unshot: &[Rgb],
    settings: &RadiositySettings,
    progress: &(dyn Fn(Step) + Sync),
) -> (Refinement, u64) {
    let m = settings.subdivide;
    let faces = if m > 1 { marked(patches, b, settings.contrast) } else { Vec::new() };
    progress(Step::Refining((faces.len() * (m * m) as usize) as u64));
    let shot: Vec<Rgb> = b.iter().zip(unshot).map(|(&b, &u)| (b - u).max(Rgb::ZERO)).collect();
    let mm = (m * m) as usize;
    let gathered: Vec<(Rgb, u64)> = (0..faces.len() * mm)
        .into_par_iter()
        .map(|k| {
            let f = faces[k / mm] as usize;
            let e = (k % mm) as u32;
            let face = &patches.faces[f];
            let Some(element) = face.part(e % m, e / m, m) else { return (b[f], 0) };
            let mut rng = Rng::new(settings.seed, Pass::Radiosity, k as u64, 1 << 48);
            let (mut irradiance, mut rays) = (Rgb::ZERO, 0);
            for light in &scene.lights {
                if matches!(light, Light::Area { .. }) {
                    continue;
                }
                let (e, r) = irradiance_from(scene, light, &element, settings.samples, &mut rng);
                rays += r;
                if e.is_finite() {
                    irradiance += e;
                }
            }
            for (j, shooter) in patches.faces.iter().enumerate() {
                if j == f || shot[j] == Rgb::ZERO {
                    continue;
                }
                let (ff, r) = form_factor::from_face(scene, &element, shooter, settings.samples, &mut rng);
                rays += r;
                irradiance += shot[j] * ff;
            }
            progress(Step::Element);
            (face.emission + face.rho * irradiance, rays)
        })
        .collect();
    let rays = gathered.iter().map(|g| g.1).sum();
    (Refinement { m, faces, values: gathered.into_iter().map(|g| g.0).collect() }, rays)
}

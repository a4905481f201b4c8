//! The translucency of a whole scene: per translucent material, sample
//! points with their irradiance and the octree over them, built once after
//! the photon pass; and the radiance diffusing out of a translucent
//! surface, (1/pi) F_t(w_o) M(x).

use super::irradiance::irradiance_at;
use super::octree::{Octree, SamplePoint};
use super::points::spread_points;
use crate::color::Rgb;
use crate::material::Subsurface;
use crate::math::Vec3;
use crate::photon::{EstimateParams, Neighbors, PhotonMap};
use crate::sampling::{Pass, Rng};
use crate::scene::{Hit, Scene};
use rayon::prelude::*;

/// The hierarchy of every translucent material of a scene, by material.
#[derive(Debug, Clone, Default)]
pub struct Translucency {
    /// Per material index: its octree (empty for other materials).
    pub trees: Vec<Octree>,
    /// Seconds spent on points and trees.
    pub seconds: f64,
}

impl Translucency {
    /// Spread points over every translucent material's shapes, compute
    /// their irradiance (in parallel, each point from its own random
    /// stream of `seed`) and build the octrees.
    #[must_use]
    pub fn build(scene: &Scene, global: &PhotonMap, params: &EstimateParams, seed: u64) -> Self {
        let start = std::time::Instant::now();
        let trees = scene
            .materials
            .iter()
            .enumerate()
            .map(|(m, mat)| {
                let Some(ss) = mat.subsurface() else { return Octree::default() };
                let spread = spread_points(scene, m as u32, ss.dipole.shortest_mean_free_path(), seed);
                let points: Vec<SamplePoint> = spread
                    .par_iter()
                    .enumerate()
                    .map_init(Neighbors::default, |scratch, (i, (hit, area))| {
                        let mut rng = Rng::new(seed, Pass::Subsurface, u64::MAX - m as u64, i as u64);
                        let e = irradiance_at(scene, global, ss, hit, params, &mut rng, scratch);
                        SamplePoint { p: hit.p, area: *area, e }
                    })
                    .collect();
                Octree::build(points)
            })
            .collect();
        Translucency { trees, seconds: start.elapsed().as_secs_f64() }
    }

    /// Radiance leaving `hit` toward `wo` by diffusion:
    /// (1/pi) F_t(w_o) M(x), M by the hierarchy.
    #[must_use]
    pub fn radiance(&self, scene: &Scene, hit: &Hit, wo: Vec3) -> Rgb {
        self.leaving(scene, hit, wo, |ss, tree| {
            let cutoff = (25.0 * ss.dipole.diffusion_length()) as f32;
            tree.exitance(hit.p, &ss.dipole, ss.max_error, cutoff)
        })
    }

    /// The same with M approximated as if the irradiance around x were
    /// uniform, M = R_d E (the total diffuse reflectance times the mean
    /// irradiance of the nearest octree leaf): for light that reaches the
    /// camera only after one more diffuse bounce (final-gather rays), where
    /// the full sum would cost a hierarchy walk per gather ray and its
    /// detail is averaged away by the bounce anyway.
    #[must_use]
    pub fn radiance_local(&self, scene: &Scene, hit: &Hit, wo: Vec3) -> Rgb {
        self.leaving(scene, hit, wo, |ss, tree| ss.dipole.total() * tree.local_irradiance(hit.p))
    }

    fn leaving(&self, scene: &Scene, hit: &Hit, wo: Vec3, m: impl Fn(&Subsurface, &Octree) -> Rgb) -> Rgb {
        let material = scene.shapes[hit.shape as usize].material as usize;
        let (Some(ss), Some(tree)) = (scene.materials[material].subsurface(), self.trees.get(material)) else {
            return Rgb::ZERO;
        };
        let cos = wo.dot(hit.shading.n);
        if cos <= 0.0 {
            return Rgb::ZERO;
        }
        m(ss, tree) * (ss.transmittance(cos) * std::f32::consts::FRAC_1_PI)
    }
}

//! Precomputed irradiance for final gathering (Christensen 1999): at a
//! subset of the global photons (one in four, chosen in the photon pass)
//! the global map's irradiance estimate is computed once, with the surface
//! normal there. A final-gather ray that lands on a Lambertian surface then
//! looks up the nearest precomputed point whose normal matches, one cheap
//! nearest-neighbour query instead of a k-photon estimate.

use super::map::{EstimateParams, PhotonMap};
use crate::color::Rgb;
use crate::math::Vec3;
use kiddo::{ImmutableKdTree, SquaredEuclidean};
use rayon::prelude::*;
use std::num::NonZero;

/// Candidates examined per lookup for a matching normal.
const CANDIDATES: usize = 6;
/// Normals match when their cosine exceeds this (about 25 degrees).
const NORMAL_MATCH: f32 = 0.9;

/// A point where irradiance is precomputed: position and the unit normal
/// on the side the photon arrived from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IrradiancePoint {
    /// Position (a stored photon's).
    pub p: Vec3,
    /// Unit normal, on the lit side.
    pub n: Vec3,
}

/// Irradiance at a set of points, searchable by position.
#[derive(Debug, Default)]
pub struct IrradianceCache {
    tree: Option<ImmutableKdTree<f32, 3>>,
    normals: Vec<Vec3>,
    values: Vec<Rgb>,
    /// Seconds spent estimating and building.
    pub build_seconds: f64,
}

impl IrradianceCache {
    /// Estimate the irradiance of `map` at every point (in parallel).
    #[must_use]
    pub fn build(map: &PhotonMap, points: &[IrradiancePoint], params: &EstimateParams) -> Self {
        let start = std::time::Instant::now();
        let values: Vec<Rgb> = points
            .par_iter()
            .map_init(Vec::new, |scratch, pt| map.estimate(pt.p, pt.n, params, scratch, |_| Rgb::ONE))
            .collect();
        let coords: Vec<[f32; 3]> = points.iter().map(|pt| pt.p.to_array()).collect();
        let tree = if coords.is_empty() { None } else { ImmutableKdTree::new_from_slice(&coords).ok() };
        IrradianceCache {
            tree,
            normals: points.iter().map(|pt| pt.n).collect(),
            values,
            build_seconds: start.elapsed().as_secs_f64(),
        }
    }

    /// Number of points.
    #[must_use]
    pub fn len(&self) -> usize {
        self.values.len()
    }

    /// Whether there is no point.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }

    /// Bytes held: per point a position and index in the tree (16), a normal
    /// (12) and an irradiance (12).
    #[must_use]
    pub fn bytes(&self) -> u64 {
        self.values.len() as u64 * 40
    }

    /// Irradiance of the nearest point within `max_d2` whose normal matches
    /// `n`, if any.
    #[must_use]
    pub fn lookup(&self, p: Vec3, n: Vec3, max_d2: f32) -> Option<Rgb> {
        let tree = self.tree.as_ref()?;
        // Usually the nearest point matches: one cheap nearest-one query.
        let nearest = tree.query(&p.to_array()).nearest_one::<SquaredEuclidean<f32>>().execute();
        if nearest.distance > max_d2 {
            return None;
        }
        if self.normals[nearest.item as usize].dot(n) > NORMAL_MATCH {
            return Some(self.values[nearest.item as usize]);
        }
        let k = NonZero::new(CANDIDATES)?;
        let found = tree.query(&p.to_array()).nearest_n::<SquaredEuclidean<f32>>(k).within(max_d2).execute();
        // `found` is sorted by distance: the first match is the nearest.
        found.iter().find(|r| self.normals[r.item as usize].dot(n) > NORMAL_MATCH).map(|r| self.values[r.item as usize])
    }
}

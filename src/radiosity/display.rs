//! What the camera sees of a solution: B / pi at a point of a face,
//! interpolated so that patch edges do not show. On quads and spheres,
//! bilinear between face centres; where faces were refined, on a grid m
//! times finer whose cells take the elements' radiosity in refined faces
//! and the coarse interpolation elsewhere (so refined and plain faces
//! meet without a step). On meshes, Gouraud: each face's corners take the
//! area-weighted mean radiosity of the faces that meet there on the same
//! shape and side (normals within 45 degrees), interpolated by
//! barycentrics, so the shading runs smoothly across triangles.

use super::patches::{Extent, Patches, bilinear};
use super::refine::Refinement;
use crate::color::Rgb;
use crate::math::{Vec2, Vec3};
use crate::photon::map::build_tree;
use kiddo::SquaredEuclidean;

/// The interpolation data of a solution.
#[derive(Debug, Clone)]
pub struct Display {
    /// Per shape, whether it has refined faces (and so is shown on the
    /// finer grid).
    fine: Vec<bool>,
    /// Per face, its corners' radiosity (mesh faces only; empty without
    /// meshes).
    corners: Vec<[Rgb; 3]>,
    /// Per face, whether it is refined.
    refined: Vec<bool>,
}

impl Display {
    /// The display of radiosity `b` on `patches`, refined by `refinement`.
    #[must_use]
    pub fn new(patches: &Patches, b: &[Rgb], refinement: &Refinement) -> Self {
        let mut refined = vec![false; b.len()];
        let shapes = patches.faces.iter().map(|f| f.shape as usize + 1).max().unwrap_or(0);
        let mut fine = vec![false; shapes];
        for &f in &refinement.faces {
            refined[f as usize] = true;
            fine[patches.faces[f as usize].shape as usize] = true;
        }
        Display { fine, corners: mesh_corners(patches, b), refined }
    }

    /// Radiosity at `at` of face `face` (grid parameters on a grid,
    /// barycentrics on a mesh face). On a shape with refined faces, the
    /// cells of the finer grid are made as they are read (an element's
    /// radiosity, or the coarse interpolation at the cell's centre), so
    /// memory stays that of the elements.
    #[must_use]
    pub fn radiosity(&self, patches: &Patches, b: &[Rgb], refinement: &Refinement, face: usize, at: Vec2) -> Rgb {
        let Some(c) = patches.cell(face) else {
            let Some(k) = self.corners.get(face) else { return b[face] };
            return k[0] * (1.0 - at.x - at.y) + k[1] * at.x + k[2] * at.y;
        };
        if !self.fine[patches.faces[face].shape as usize] {
            return patches.interpolate(b, face, at);
        }
        let m = refinement.m;
        let (fu, fv) = (c.nu * m, c.nv * m);
        let side = if c.back { c.first + c.nu * c.nv } else { c.first };
        bilinear(fu, fv, c.wrap, at, |ii, jj| {
            let face = (side + (jj / m) * c.nu + ii / m) as usize;
            match refinement.of(face) {
                Some(elements) => elements[((ii % m) + m * (jj % m)) as usize],
                None => {
                    let st = Vec2::new((ii as f32 + 0.5) / fu as f32, (jj as f32 + 0.5) / fv as f32);
                    patches.interpolate(b, face, st)
                }
            }
        })
    }

    /// Whether `at` on face `face` lies within 4 % of the width of its
    /// face (or of its element, if refined) from an edge: to draw them.
    #[must_use]
    pub fn near_edge(&self, patches: &Patches, face: usize, at: Vec2, m: u32) -> bool {
        let near = |f: f32| !(0.04..=0.96).contains(&f);
        let Some(c) = patches.cell(face) else {
            let w = 1.0 - at.x - at.y;
            return w.min(at.x).min(at.y) < 0.04;
        };
        let k = if self.refined[face] { m } else { 1 } as f32;
        near((at.x * c.nu as f32 * k).fract()) || near((at.y * c.nv as f32 * k).fract())
    }
}

/// Gouraud corner values of every mesh face (empty without meshes).
fn mesh_corners(patches: &Patches, b: &[Rgb]) -> Vec<[Rgb; 3]> {
    let mut points = Vec::new();
    for (f, face) in patches.faces.iter().enumerate() {
        if let Extent::Triangle(t) = face.extent {
            for (c, p) in t.iter().enumerate() {
                points.push(((f * 3 + c) as u32, p.to_array()));
            }
        }
    }
    let Ok(Some(tree)) = build_tree(&points, |p| p.1, |_, p| p.0) else { return Vec::new() };
    let mut corners = vec![[Rgb::ZERO; 3]; b.len()];
    for &(k, p) in &points {
        let (f, c) = ((k / 3) as usize, (k % 3) as usize);
        let face = &patches.faces[f];
        // A thousandth of the face's width joins corners that rounding
        // puts apart (and far from the origin, rounding's own reach).
        let r = (1e-3 * face.area.sqrt()).max(1e-6 * Vec3::from(p).abs().max_element());
        let (mut sum, mut weight) = (Rgb::ZERO, 0.0);
        tree.query(&p).within::<SquaredEuclidean<f32>>(r * r).unsorted().visit(|n| {
            let other = &patches.faces[(n.item / 3) as usize];
            if other.shape == face.shape && other.normal.dot(face.normal) > std::f32::consts::FRAC_1_SQRT_2 {
                sum += b[(n.item / 3) as usize] * other.area;
                weight += other.area;
            }
        });
        corners[f][c] = if weight > 0.0 { sum / weight } else { b[f] };
    }
    corners
}

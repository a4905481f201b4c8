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
use crate::math::Vec2;
use crate::photon::map::build_tree;
use kiddo::SquaredEuclidean;

/// A grid shape's values on the finer grid of its refined faces.
#[derive(Debug, Clone)]
struct FineGrid {
    /// Cells per face along each side.
    m: u32,
    /// Both sides' cells, front first, row by row.
    values: Vec<Rgb>,
}

/// The interpolation data of a solution.
#[derive(Debug, Clone)]
pub struct Display {
    /// Per shape, the fine grid of a grid shape with refined faces.
    fine: Vec<Option<FineGrid>>,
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
        for &f in &refinement.faces {
            refined[f as usize] = true;
        }
        let shapes = patches.faces.iter().map(|f| f.shape as usize + 1).max().unwrap_or(0);
        let mut fine: Vec<Option<FineGrid>> = vec![None; shapes];
        let m = refinement.m;
        for &f in &refinement.faces {
            let f = f as usize;
            let shape = patches.faces[f].shape as usize;
            if fine[shape].is_some() {
                continue;
            }
            let Some(c) = patches.cell(f) else { continue };
            let (fu, fv) = (c.nu * m, c.nv * m);
            let mut values = Vec::with_capacity(2 * (fu * fv) as usize);
            for side in [c.first, c.first + c.nu * c.nv] {
                for jj in 0..fv {
                    for ii in 0..fu {
                        let face = (side + (jj / m) * c.nu + ii / m) as usize;
                        values.push(match refinement.of(face) {
                            Some(elements) => elements[((ii % m) + m * (jj % m)) as usize],
                            None => {
                                let st = Vec2::new((ii as f32 + 0.5) / fu as f32, (jj as f32 + 0.5) / fv as f32);
                                patches.interpolate(b, face, st)
                            }
                        });
                    }
                }
            }
            fine[shape] = Some(FineGrid { m, values });
        }
        Display { fine, corners: mesh_corners(patches, b), refined }
    }

    /// Radiosity at `at` of face `face` (grid parameters on a grid,
    /// barycentrics on a mesh face).
    #[must_use]
    pub fn radiosity(&self, patches: &Patches, b: &[Rgb], face: usize, at: Vec2) -> Rgb {
        let Some(c) = patches.cell(face) else {
            let Some(k) = self.corners.get(face) else { return b[face] };
            return k[0] * (1.0 - at.x - at.y) + k[1] * at.x + k[2] * at.y;
        };
        match &self.fine[patches.faces[face].shape as usize] {
            Some(g) => {
                let (fu, fv) = (c.nu * g.m, c.nv * g.m);
                let side = if c.back { (fu * fv) as usize } else { 0 };
                bilinear(fu, fv, c.wrap, at, |i, j| g.values[side + (j * fu + i) as usize])
            }
            None => patches.interpolate(b, face, at),
        }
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
        // puts apart.
        let r = 1e-3 * face.area.sqrt();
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

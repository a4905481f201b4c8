//! Triangle meshes from vertex lists (an OBJ file's, a PLY file's, or
//! written inline in the scene): placed in the scene by a transform,
//! the front side kept where the source put it, vertex normals kept
//! where every vertex has one and repaired where one is unusable.

use crate::math::{Mat3, Mat4, Vec2, Vec3};
use crate::shape::Mesh;

/// A mesh as its source lists it: positions, optional vertex normals and
/// texture coordinates (one per position, or none), and three vertex
/// indices per triangle (counter-clockwise seen from the front).
#[derive(Debug, Clone, Default)]
pub struct MeshParts {
    /// Vertex positions.
    pub positions: Vec<Vec3>,
    /// Vertex normals: one per position, or empty.
    pub normals: Vec<Vec3>,
    /// Triangles' vertex indices.
    pub triangles: Vec<[u32; 3]>,
    /// Texture coordinates: one per position, or empty.
    pub uvs: Vec<Vec2>,
}

/// Place `parts` by `m` (normals by the inverse transpose of its linear
/// part `linear`). The second value counts vertex normals that could not
/// be normalised (zero or not finite): each is replaced by the
/// area-weighted mean of the face normals around its vertex, so one bad
/// normal does not cost the mesh its smooth shading.
///
/// # Errors
/// A position that is not finite, an index past the vertices, or no
/// triangle of non-zero area: a message saying which.
pub fn place(parts: MeshParts, m: Mat4, linear: Mat3) -> Result<(Mesh, usize), String> {
    let n = parts.positions.len();
    if u32::try_from(n).is_err() {
        return Err("more vertices than a mesh may hold".into());
    }
    let mut positions = Vec::with_capacity(n);
    for p in parts.positions {
        let v = m.transform_point3(p);
        if !v.is_finite() {
            return Err("vertex position is not a finite number".into());
        }
        positions.push(v);
    }
    let mut normals = Vec::new();
    if parts.normals.len() == n {
        let normal_m = linear.inverse().transpose();
        normals = parts.normals.iter().map(|&v| (normal_m * v).try_normalize().unwrap_or(Vec3::ZERO)).collect();
    }
    // A mirroring transform flips the winding; swap two vertices to keep
    // the front side where the source put it.
    let flip = linear.determinant() < 0.0;
    let mut triangles = Vec::with_capacity(parts.triangles.len());
    for [a, b, c] in parts.triangles {
        if [a, b, c].iter().any(|&i| i as usize >= n) {
            return Err("a triangle refers to a vertex that does not exist".into());
        }
        triangles.push(if flip { [a, c, b] } else { [a, b, c] });
    }
    let bad = repair_normals(&positions, &mut normals, &triangles);
    let mut mesh =
        Mesh::new(positions, normals, triangles).ok_or_else(|| "no triangle of non-zero area".to_string())?;
    if parts.uvs.len() == n {
        if parts.uvs.iter().any(|uv| !uv.is_finite()) {
            return Err("a texture coordinate is not a finite number".into());
        }
        mesh.uvs = parts.uvs;
    }
    Ok((mesh, bad))
}

/// Replace every zero normal by the area-weighted mean of its faces'
/// normals (the geometric normal where that too is zero); returns how many.
fn repair_normals(positions: &[Vec3], normals: &mut [Vec3], triangles: &[[u32; 3]]) -> usize {
    let bad = normals.iter().filter(|n| **n == Vec3::ZERO).count();
    if bad == 0 {
        return 0;
    }
    let mut sums = vec![Vec3::ZERO; normals.len()];
    for t in triangles {
        let [a, b, c] = t.map(|i| positions[i as usize]);
        // Twice the area times the unit normal.
        let n = (b - a).cross(c - a);
        for &i in t {
            sums[i as usize] += n;
        }
    }
    for (n, sum) in normals.iter_mut().zip(sums) {
        if *n == Vec3::ZERO {
            *n = sum.try_normalize().unwrap_or(Vec3::Z);
        }
    }
    bad
}

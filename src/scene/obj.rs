//! Wavefront OBJ meshes (through `tobj`): triangulated, transformed into
//! the scene, with vertex normals kept where the file has them and
//! repaired where they are unusable.

use crate::math::{Mat3, Mat4, Vec3};
use crate::shape::Mesh;
use std::path::Path;

/// Read a Wavefront OBJ, triangulated, transformed by `m` (normals by the
/// inverse transpose of its linear part). The second value counts vertex
/// normals that could not be normalised (zero or not finite): each is
/// replaced by the area-weighted mean of the face normals around its
/// vertex, so one bad normal does not cost the mesh its smooth shading.
pub(super) fn load_obj(path: &Path, m: Mat4, linear: Mat3) -> std::result::Result<(Mesh, usize), String> {
    let bytes = std::fs::read(path).map_err(|e| format!("cannot open the OBJ file ({e})"))?;
    obj_from_bytes(&bytes, m, linear)
}

/// [`load_obj`] on the file's bytes (materials are not read).
///
/// # Errors
/// The bytes are not a usable OBJ mesh: a message saying why.
pub fn obj_from_bytes(bytes: &[u8], m: Mat4, linear: Mat3) -> std::result::Result<(Mesh, usize), String> {
    let opts = tobj::LoadOptions { single_index: true, triangulate: true, ignore_points: true, ignore_lines: true };
    let mut reader = std::io::BufReader::new(bytes);
    let (models, _materials) = tobj::load_obj_buf(&mut reader, &opts, |_| Err(tobj::LoadError::OpenFileFailed))
        .map_err(|e| format!("not a valid OBJ file ({e})"))?;
    let normal_m = linear.inverse().transpose();
    // A mirroring transform flips the winding; swap two vertices to keep
    // the front side where the file put it.
    let flip = linear.determinant() < 0.0;
    let (mut positions, mut normals, mut triangles) = (Vec::new(), Vec::new(), Vec::new());
    let mut all_have_normals = true;
    for model in &models {
        let mesh = &model.mesh;
        let base = u32::try_from(positions.len()).map_err(|_| "more vertices than a mesh may hold".to_string())?;
        let nverts = mesh.positions.len() / 3;
        for p in mesh.positions.chunks_exact(3) {
            let v = m.transform_point3(Vec3::new(p[0], p[1], p[2]));
            if !v.is_finite() {
                return Err("vertex position is not a finite number".into());
            }
            positions.push(v);
        }
        if mesh.normals.len() == mesh.positions.len() && !mesh.normals.is_empty() {
            for n in mesh.normals.chunks_exact(3) {
                normals.push((normal_m * Vec3::new(n[0], n[1], n[2])).try_normalize().unwrap_or(Vec3::ZERO));
            }
        } else {
            all_have_normals = false;
        }
        for tri in mesh.indices.chunks_exact(3) {
            if tri.iter().any(|&i| i as usize >= nverts) {
                return Err("face refers to a vertex that does not exist".into());
            }
            let [a, b, c] = [tri[0] + base, tri[1] + base, tri[2] + base];
            triangles.push(if flip { [a, c, b] } else { [a, b, c] });
        }
    }
    if !all_have_normals {
        normals.clear();
    }
    let bad = repair_normals(&positions, &mut normals, &triangles);
    let mesh = Mesh::new(positions, normals, triangles)
        .ok_or_else(|| "the OBJ file has no triangle of non-zero area".to_string())?;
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

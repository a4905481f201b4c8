//! Wavefront OBJ meshes (through `tobj`): triangulated, then placed as
//! every mesh is (`mesh.rs`).

use super::mesh::{MeshParts, place};
use crate::math::{Mat3, Mat4, Vec2, Vec3};
use crate::shape::Mesh;
use std::path::Path;

/// Read a Wavefront OBJ, triangulated, placed by `m` (see
/// [`place`], which also says what the second value counts).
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
    let mut parts = MeshParts::default();
    let mut all_have_normals = true;
    let mut all_have_uvs = true;
    for model in &models {
        let mesh = &model.mesh;
        let base =
            u32::try_from(parts.positions.len()).map_err(|_| "more vertices than a mesh may hold".to_string())?;
        let nverts = mesh.positions.len() / 3;
        parts.positions.extend(mesh.positions.chunks_exact(3).map(|p| Vec3::new(p[0], p[1], p[2])));
        if mesh.normals.len() == mesh.positions.len() && !mesh.normals.is_empty() {
            parts.normals.extend(mesh.normals.chunks_exact(3).map(|n| Vec3::new(n[0], n[1], n[2])));
        } else {
            all_have_normals = false;
        }
        if mesh.texcoords.len() == 2 * nverts && nverts > 0 {
            parts.uvs.extend(mesh.texcoords.chunks_exact(2).map(|t| Vec2::new(t[0], t[1])));
        } else {
            all_have_uvs = false;
        }
        for tri in mesh.indices.chunks_exact(3) {
            if tri.iter().any(|&i| i as usize >= nverts) {
                return Err("face refers to a vertex that does not exist".into());
            }
            parts.triangles.push([tri[0] + base, tri[1] + base, tri[2] + base]);
        }
    }
    if !all_have_normals {
        parts.normals.clear();
    }
    if !all_have_uvs {
        parts.uvs.clear();
    }
    place(parts, m, linear).map_err(|e| if e.starts_with("no triangle") { format!("the OBJ file has {e}") } else { e })
}

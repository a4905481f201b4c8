//! PLY meshes (Stanford's polygon format, ASCII or binary, through
//! `ply-rs-bw`): vertex positions and, where every vertex has them,
//! normals; faces of three vertices as they are, of four split along
//! their first diagonal, of more fanned from their first vertex (pbrt,
//! whose scenes carry most PLY files, skips those). Then placed as every
//! mesh is (`mesh.rs`).

use super::mesh::{MeshParts, place};
use crate::math::{Mat3, Mat4, Vec2, Vec3};
use crate::shape::Mesh;
use ply_rs_bw::parser::{Parser, Reader};
use ply_rs_bw::ply::{Property, PropertyAccess, PropertyAccessResult};
use std::path::Path;

/// A vertex as the file gives it.
#[derive(Debug, Default)]
struct Vertex {
    p: [f32; 3],
    n: [f32; 3],
    /// Which of nx, ny, nz were given (bits 0 to 2).
    has_n: u8,
    uv: [f32; 2],
    /// Which of the texture coordinates were given (bits 0 and 1).
    has_uv: u8,
}

impl PropertyAccess for Vertex {
    fn new() -> Self {
        Vertex::default()
    }

    fn set_property(&mut self, key: &str, property: Property) -> PropertyAccessResult {
        let Some(v) = property.to_f32_lossy() else { return PropertyAccessResult::Ignored };
        match key {
            "x" => self.p[0] = v,
            "y" => self.p[1] = v,
            "z" => self.p[2] = v,
            "nx" => (self.n[0], self.has_n) = (v, self.has_n | 1),
            "ny" => (self.n[1], self.has_n) = (v, self.has_n | 2),
            "nz" => (self.n[2], self.has_n) = (v, self.has_n | 4),
            // The names PLY writers give texture coordinates.
            "u" | "s" | "texture_u" | "texture_s" => (self.uv[0], self.has_uv) = (v, self.has_uv | 1),
            "v" | "t" | "texture_v" | "texture_t" => (self.uv[1], self.has_uv) = (v, self.has_uv | 2),
            _ => return PropertyAccessResult::Ignored,
        }
        PropertyAccessResult::Set
    }
}

/// A face's vertex indices (`None` for a negative index).
#[derive(Debug, Default)]
struct Face {
    indices: Option<Vec<u32>>,
}

impl PropertyAccess for Face {
    fn new() -> Self {
        Face::default()
    }

    fn set_property(&mut self, key: &str, property: Property) -> PropertyAccessResult {
        if key != "vertex_indices" && key != "vertex_index" {
            return PropertyAccessResult::Ignored;
        }
        let all = |v: Vec<i64>| v.into_iter().map(|i| u32::try_from(i).ok()).collect::<Option<Vec<u32>>>();
        self.indices = match property {
            Property::ListChar(v) => all(v.into_iter().map(i64::from).collect()),
            Property::ListUChar(v) => all(v.into_iter().map(i64::from).collect()),
            Property::ListShort(v) => all(v.into_iter().map(i64::from).collect()),
            Property::ListUShort(v) => all(v.into_iter().map(i64::from).collect()),
            Property::ListInt(v) => all(v.into_iter().map(i64::from).collect()),
            Property::ListUInt(v) => all(v.into_iter().map(i64::from).collect()),
            _ => return PropertyAccessResult::Ignored,
        };
        PropertyAccessResult::Set
    }
}

/// Any other element: read past.
struct Skipped;

impl PropertyAccess for Skipped {
    fn new() -> Self {
        Skipped
    }
}

/// The vertices and triangles of a PLY file's bytes, in its own space;
/// with how many faces of more than four vertices were fanned.
///
/// # Errors
/// The bytes are not a PLY mesh (a malformed header, a payload that ends
/// early, a negative index, no vertex element): a message saying why.
pub fn parts_from_bytes(bytes: &[u8]) -> Result<(MeshParts, usize), String> {
    let mut reader = Reader::new(std::io::BufReader::new(bytes));
    let vertex_parser = Parser::<Vertex>::new();
    let header = vertex_parser.read_header(&mut reader).map_err(|e| format!("not a valid PLY file ({e})"))?;
    let (mut vertices, mut faces) = (None, Vec::new());
    for element in header.elements.values() {
        let what = |e| format!("the PLY file's \"{}\" elements cannot be read ({e})", element.name);
        match element.name.as_str() {
            "vertex" => {
                vertices = Some(vertex_parser.read_payload_for_element(&mut reader, element, &header).map_err(what)?)
            }
            "face" => {
                faces = Parser::<Face>::new().read_payload_for_element(&mut reader, element, &header).map_err(what)?
            }
            _ => {
                Parser::<Skipped>::new().read_payload_for_element(&mut reader, element, &header).map_err(what)?;
            }
        }
    }
    let vertices = vertices.ok_or_else(|| "the PLY file has no vertex element".to_string())?;
    let mut parts = MeshParts { positions: vertices.iter().map(|v| Vec3::from(v.p)).collect(), ..MeshParts::default() };
    if vertices.iter().all(|v| v.has_n == 7) {
        parts.normals = vertices.iter().map(|v| Vec3::from(v.n)).collect();
    }
    if vertices.iter().all(|v| v.has_uv == 3) {
        parts.uvs = vertices.iter().map(|v| Vec2::from(v.uv)).collect();
    }
    let mut fanned = 0;
    for f in faces {
        let indices = f.indices.ok_or_else(|| "a PLY face has a negative vertex index".to_string())?;
        if indices.len() > 4 {
            fanned += 1;
        }
        for k in 2..indices.len() {
            parts.triangles.push([indices[0], indices[k - 1], indices[k]]);
        }
    }
    Ok((parts, fanned))
}

/// Read a PLY mesh, placed by `m` (see [`place`], which also says what
/// the second value counts); the third counts the faces fanned.
///
/// # Errors
/// The file cannot be read or is not a usable PLY mesh: a message why.
pub(super) fn load_ply(path: &Path, m: Mat4, linear: Mat3) -> Result<(Mesh, usize, usize), String> {
    let bytes = std::fs::read(path).map_err(|e| format!("cannot open the PLY file ({e})"))?;
    ply_from_bytes(&bytes, m, linear)
}

/// [`load_ply`] on the file's bytes.
///
/// # Errors
/// As [`load_ply`].
pub fn ply_from_bytes(bytes: &[u8], m: Mat4, linear: Mat3) -> Result<(Mesh, usize, usize), String> {
    let (parts, fanned) = parts_from_bytes(bytes)?;
    let (mesh, bad) = place(parts, m, linear)
        .map_err(|e| if e.starts_with("no triangle") { format!("the PLY file has {e}") } else { e })?;
    Ok((mesh, bad, fanned))
}

#[cfg(test)]
mod tests {
    use super::*;

    const SQUARE: &str = "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n\
        property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n\
        0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n";

    #[test]
    fn a_quad_is_two_triangles_and_a_truncated_file_is_an_error() {
        let (mesh, bad, fanned) = ply_from_bytes(SQUARE.as_bytes(), Mat4::IDENTITY, Mat3::IDENTITY).unwrap();
        assert_eq!((mesh.triangles.len(), bad, fanned), (2, 0, 0));
        assert_eq!(mesh.triangles, [[0, 1, 2], [0, 2, 3]]);
        let cut = &SQUARE[..SQUARE.len() - 6];
        let e = ply_from_bytes(cut.as_bytes(), Mat4::IDENTITY, Mat3::IDENTITY).unwrap_err();
        assert!(e.contains("cannot be read"), "{e}");
        let e = ply_from_bytes(b"plx\n", Mat4::IDENTITY, Mat3::IDENTITY).unwrap_err();
        assert!(e.contains("not a valid PLY"), "{e}");
        let past = SQUARE.replace("4 0 1 2 3", "3 0 1 9");
        let e = ply_from_bytes(past.as_bytes(), Mat4::IDENTITY, Mat3::IDENTITY).unwrap_err();
        assert!(e.contains("does not exist"), "{e}");
    }

    #[test]
    fn binary_files_with_normals_read_alike() {
        let mut bytes = b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n\
            property float z\nproperty float nx\nproperty float ny\nproperty float nz\nelement face 1\n\
            property list uchar uint vertex_indices\nend_header\n"
            .to_vec();
        for p in [[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]] {
            for v in p.iter().chain(&[0.0, 0.0, 1.0]) {
                bytes.extend_from_slice(&v.to_le_bytes());
            }
        }
        bytes.push(3);
        for i in [0u32, 1, 2] {
            bytes.extend_from_slice(&i.to_le_bytes());
        }
        let (mesh, _, _) = ply_from_bytes(&bytes, Mat4::IDENTITY, Mat3::IDENTITY).unwrap();
        assert_eq!(mesh.triangles.len(), 1);
        assert_eq!(mesh.normals, [Vec3::Z; 3]);
    }
}

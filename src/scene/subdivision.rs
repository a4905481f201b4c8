//! Loop subdivision surfaces: a triangle control mesh refined `levels`
//! times by Loop's rules (1987), then every vertex moved to its limit
//! position, so a coarse cage renders as the smooth surface it stands
//! for. Boundaries and creases (edges with other than two faces) follow
//! the cubic B-spline rules along the boundary; a vertex where the
//! boundary does not pass through cleanly (a corner, a non-manifold
//! fan) stays where it is. Vertex normals come from the final mesh's
//! faces around each vertex (area-weighted), which at two or more levels
//! is the limit surface's normal to within the shading's needs.

use super::mesh::MeshParts;
use crate::math::Vec3;
use std::collections::HashMap;

/// The most levels accepted: each level multiplies the triangles by 4.
pub const MAX_LEVELS: u32 = 8;

/// The most triangles a subdivided mesh may reach.
const MAX_TRIANGLES: usize = 1 << 24;

/// `parts` (positions and triangles; its normals and texture coordinates
/// are dropped) refined
/// `levels` times and pushed to the limit surface, with vertex normals.
///
/// # Errors
/// Too many levels or triangles, or an index past the vertices.
pub fn loop_subdivide(parts: &MeshParts, levels: u32) -> Result<MeshParts, String> {
    if levels > MAX_LEVELS {
        return Err(format!("{levels} subdivision levels (at most {MAX_LEVELS})"));
    }
    if parts.triangles.len().saturating_mul(1 << (2 * levels)) > MAX_TRIANGLES {
        return Err(format!(
            "{} triangles subdivided {levels} times would pass {MAX_TRIANGLES} triangles",
            parts.triangles.len()
        ));
    }
    let n = parts.positions.len();
    if parts.triangles.iter().flatten().any(|&i| i as usize >= n) {
        return Err("a triangle refers to a vertex that does not exist".into());
    }
    let mut positions = parts.positions.clone();
    let mut triangles = parts.triangles.clone();
    for _ in 0..levels {
        (positions, triangles) = refine(&positions, &triangles);
    }
    let topology = Topology::of(positions.len(), &triangles);
    let limit: Vec<Vec3> = (0..positions.len()).map(|v| topology.limit(v, &positions)).collect();
    let normals = vertex_normals(&limit, &triangles);
    Ok(MeshParts { positions: limit, normals, triangles, uvs: Vec::new() })
}

/// An edge's two ends, smaller index first.
fn edge(a: u32, b: u32) -> (u32, u32) {
    if a < b { (a, b) } else { (b, a) }
}

/// What Loop's masks need to know about a mesh: each edge's opposite
/// vertices (one per face on it) and each vertex's neighbours.
struct Topology {
    /// Per edge: the vertices opposite it in its faces.
    opposite: HashMap<(u32, u32), Vec<u32>>,
    /// Per vertex: its neighbours, in first-seen order (for determinism).
    neighbours: Vec<Vec<u32>>,
}

impl Topology {
    fn of(vertices: usize, triangles: &[[u32; 3]]) -> Self {
        let mut opposite: HashMap<(u32, u32), Vec<u32>> = HashMap::new();
        let mut neighbours = vec![Vec::new(); vertices];
        for &[a, b, c] in triangles {
            for (p, q, r) in [(a, b, c), (b, c, a), (c, a, b)] {
                opposite.entry(edge(p, q)).or_default().push(r);
                for (x, y) in [(p, q), (q, p)] {
                    let list: &mut Vec<u32> = &mut neighbours[x as usize];
                    if !list.contains(&y) {
                        list.push(y);
                    }
                }
            }
        }
        Topology { opposite, neighbours }
    }

    /// Whether the edge is a smooth interior one (exactly two faces).
    fn interior(&self, a: u32, b: u32) -> bool {
        self.opposite.get(&edge(a, b)).is_some_and(|o| o.len() == 2)
    }

    /// A vertex's neighbours across boundary or crease edges, or `None`
    /// for an interior vertex.
    fn boundary(&self, v: usize) -> Option<Vec<u32>> {
        let ends: Vec<u32> = self.neighbours[v].iter().copied().filter(|&w| !self.interior(v as u32, w)).collect();
        (!ends.is_empty() || self.neighbours[v].is_empty()).then_some(ends)
    }

    /// Vertex `v` moved by the refinement mask.
    fn refined(&self, v: usize, p: &[Vec3]) -> Vec3 {
        match self.boundary(v) {
            Some(ends) if ends.len() == 2 => 0.75 * p[v] + 0.125 * (p[ends[0] as usize] + p[ends[1] as usize]),
            Some(_) => p[v],
            None => {
                let n = self.neighbours[v].len();
                let beta = beta(n);
                (1.0 - n as f32 * beta) * p[v] + beta * self.sum(v, p)
            }
        }
    }

    /// Vertex `v` moved to the limit surface.
    fn limit(&self, v: usize, p: &[Vec3]) -> Vec3 {
        match self.boundary(v) {
            // The cubic B-spline's limit mask (1/6, 2/3, 1/6), the
            // eigenvector of the boundary refinement (1/8, 3/4, 1/8).
            Some(ends) if ends.len() == 2 => {
                (2.0 / 3.0) * p[v] + (1.0 / 6.0) * (p[ends[0] as usize] + p[ends[1] as usize])
            }
            Some(_) => p[v],
            None => {
                let n = self.neighbours[v].len();
                let gamma = 1.0 / (n as f32 + 3.0 / (8.0 * beta(n)));
                (1.0 - n as f32 * gamma) * p[v] + gamma * self.sum(v, p)
            }
        }
    }

    fn sum(&self, v: usize, p: &[Vec3]) -> Vec3 {
        self.neighbours[v].iter().map(|&w| p[w as usize]).sum()
    }
}

/// Loop's weight of each neighbour of an interior vertex of valence `n`
/// (Warren's simplification: 3/16 for valence 3, 3/(8n) otherwise).
fn beta(n: usize) -> f32 {
    if n == 3 { 3.0 / 16.0 } else { 3.0 / (8.0 * n as f32) }
}

/// One level: every vertex moved by its mask, a new vertex on every edge,
/// each triangle cut into four (the same winding).
fn refine(p: &[Vec3], triangles: &[[u32; 3]]) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let topology = Topology::of(p.len(), triangles);
    let mut out: Vec<Vec3> = (0..p.len()).map(|v| topology.refined(v, p)).collect();
    let mut edge_vertex: HashMap<(u32, u32), u32> = HashMap::with_capacity(topology.opposite.len());
    let mut split = |a: u32, b: u32, out: &mut Vec<Vec3>| -> u32 {
        *edge_vertex.entry(edge(a, b)).or_insert_with(|| {
            let ends = p[a as usize] + p[b as usize];
            let pos = match topology.opposite.get(&edge(a, b)).map(Vec::as_slice) {
                Some(&[c, d]) => 0.375 * ends + 0.125 * (p[c as usize] + p[d as usize]),
                _ => 0.5 * ends,
            };
            out.push(pos);
            (out.len() - 1) as u32
        })
    };
    let mut faces = Vec::with_capacity(triangles.len() * 4);
    for &[a, b, c] in triangles {
        let (ab, bc, ca) = (split(a, b, &mut out), split(b, c, &mut out), split(c, a, &mut out));
        faces.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
    }
    (out, faces)
}

/// Area-weighted vertex normals, on the side the winding makes the front.
fn vertex_normals(p: &[Vec3], triangles: &[[u32; 3]]) -> Vec<Vec3> {
    let mut sums = vec![Vec3::ZERO; p.len()];
    for t in triangles {
        let [a, b, c] = t.map(|i| p[i as usize]);
        let n = (b - a).cross(c - a);
        for &i in t {
            sums[i as usize] += n;
        }
    }
    // A vertex on no face of area keeps a zero normal, which the mesh
    // placement repairs from its faces.
    sums.into_iter().map(|s| s.try_normalize().unwrap_or(Vec3::ZERO)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parts(positions: Vec<Vec3>, triangles: Vec<[u32; 3]>) -> MeshParts {
        MeshParts { positions, normals: Vec::new(), triangles, uvs: Vec::new() }
    }

    /// The regular icosahedron on the unit sphere.
    fn icosahedron() -> MeshParts {
        let t = (1.0 + 5f32.sqrt()) / 2.0;
        let v = [
            [-1.0, t, 0.0],
            [1.0, t, 0.0],
            [-1.0, -t, 0.0],
            [1.0, -t, 0.0],
            [0.0, -1.0, t],
            [0.0, 1.0, t],
            [0.0, -1.0, -t],
            [0.0, 1.0, -t],
            [t, 0.0, -1.0],
            [t, 0.0, 1.0],
            [-t, 0.0, -1.0],
            [-t, 0.0, 1.0],
        ];
        let f = [
            [0, 11, 5],
            [0, 5, 1],
            [0, 1, 7],
            [0, 7, 10],
            [0, 10, 11],
            [1, 5, 9],
            [5, 11, 4],
            [11, 10, 2],
            [10, 7, 6],
            [7, 1, 8],
            [3, 9, 4],
            [3, 4, 2],
            [3, 2, 6],
            [3, 6, 8],
            [3, 8, 9],
            [4, 9, 5],
            [2, 4, 11],
            [6, 2, 10],
            [8, 6, 7],
            [9, 8, 1],
        ];
        parts(v.iter().map(|&a| Vec3::from(a).normalize()).collect(), f.to_vec())
    }

    #[test]
    fn counts_follow_the_four_to_one_split() {
        let ico = icosahedron();
        let s = loop_subdivide(&ico, 2).unwrap();
        assert_eq!(s.triangles.len(), 20 * 16);
        // Euler: V - E + F = 2 for the closed result (E = 3F/2).
        assert_eq!(s.positions.len() as i64 - 3 * 320 / 2 + 320, 2);
        assert_eq!(s.normals.len(), s.positions.len());
    }

    #[test]
    fn a_symmetric_cage_gives_a_round_surface_facing_out() {
        // Every vertex of the subdivided icosahedron lies at nearly the
        // same distance from the centre (the limit of a regular cage is
        // close to, though not exactly, a sphere), and its normal points
        // outward along the radius.
        let s = loop_subdivide(&icosahedron(), 3).unwrap();
        let r: Vec<f32> = s.positions.iter().map(|p| p.length()).collect();
        let (lo, hi) = r.iter().fold((f32::MAX, 0f32), |(a, b), &x| (a.min(x), b.max(x)));
        assert!(hi / lo < 1.04, "radii {lo}..{hi}");
        // Loop surfaces shrink a convex cage.
        assert!(hi < 1.0);
        for (p, n) in s.positions.iter().zip(&s.normals) {
            assert!(n.dot(p.normalize()) > 0.99, "{p} {n}");
        }
    }

    #[test]
    fn the_limit_masks_agree_with_refining_further() {
        // Refinement keeps old vertices at their indices, so a vertex of
        // the once-refined cage is also a vertex of the four-times-refined
        // one, and both must push it to the same limit point: this checks
        // the limit weights (valence 5 and 6 here) against the refinement
        // weights they are derived from.
        let once = loop_subdivide(&icosahedron(), 1).unwrap();
        let more = loop_subdivide(&icosahedron(), 4).unwrap();
        for (a, b) in once.positions.iter().zip(&more.positions) {
            assert!((*a - *b).length() < 1e-5, "{a} {b}");
        }
        // And on a boundary: a strip of triangles.
        let strip = parts(
            (0..8).map(|i| Vec3::new(i as f32 / 2.0, (i % 2) as f32, ((i * i) % 5) as f32 * 0.1)).collect(),
            (0..6).map(|i| if i % 2 == 0 { [i, i + 1, i + 2] } else { [i, i + 2, i + 1] }).collect(),
        );
        let once = loop_subdivide(&strip, 1).unwrap();
        let more = loop_subdivide(&strip, 5).unwrap();
        for (a, b) in once.positions.iter().zip(&more.positions) {
            assert!((*a - *b).length() < 1e-5, "{a} {b}");
        }
    }

    #[test]
    fn a_plane_stays_a_plane_and_linear_data_is_reproduced() {
        // A 4 x 4 grid of triangles in z = 2x + 3y: every rule is an
        // affine combination, so every new point lies in the plane, and
        // the normals are the plane's.
        let mut positions = Vec::new();
        for j in 0..5 {
            for i in 0..5 {
                let (x, y) = (i as f32, j as f32 + 0.3 * i as f32);
                positions.push(Vec3::new(x, y, 2.0 * x + 3.0 * y));
            }
        }
        let mut triangles = Vec::new();
        for j in 0..4u32 {
            for i in 0..4u32 {
                let a = j * 5 + i;
                triangles.push([a, a + 1, a + 6]);
                triangles.push([a, a + 6, a + 5]);
            }
        }
        let s = loop_subdivide(&parts(positions, triangles), 2).unwrap();
        let plane = Vec3::new(2.0, 3.0, -1.0).normalize();
        for (p, n) in s.positions.iter().zip(&s.normals) {
            assert!((2.0 * p.x + 3.0 * p.y - p.z).abs() < 1e-4, "{p}");
            assert!(n.dot(plane).abs() > 0.9999, "{n}");
        }
    }

    #[test]
    fn boundaries_follow_the_curve_rules_and_corners_stay() {
        // One triangle: every vertex is on the boundary with two boundary
        // neighbours, so the limit of a corner is 2/3 of it plus 1/6 of
        // each neighbour (the cubic B-spline's).
        let tri = parts(vec![Vec3::ZERO, Vec3::X, Vec3::Y], vec![[0, 1, 2]]);
        let s = loop_subdivide(&tri, 0).unwrap();
        assert!((s.positions[0] - Vec3::new(1.0, 1.0, 0.0) / 6.0).length() < 1e-6, "{}", s.positions[0]);
        // A fan of two triangles meeting at a vertex with three boundary
        // edges around it (a bow tie) keeps that vertex fixed.
        let bow = parts(
            vec![Vec3::ZERO, Vec3::X, Vec3::new(1.0, 1.0, 0.0), -Vec3::X, Vec3::new(-1.0, -1.0, 0.0)],
            vec![[0, 1, 2], [0, 3, 4]],
        );
        let s = loop_subdivide(&bow, 2).unwrap();
        assert_eq!(s.positions[0], Vec3::ZERO);
    }

    #[test]
    fn same_input_same_bits_and_bad_input_refused() {
        let a = loop_subdivide(&icosahedron(), 2).unwrap();
        let b = loop_subdivide(&icosahedron(), 2).unwrap();
        assert_eq!(a.positions, b.positions);
        assert_eq!(a.triangles, b.triangles);
        assert!(loop_subdivide(&icosahedron(), MAX_LEVELS + 1).is_err());
        assert!(loop_subdivide(&parts(vec![Vec3::ZERO], vec![[0, 1, 2]]), 1).is_err());
    }
}

//! The octree over a material's sample points (pass two of Jensen and
//! Buhler 2002): nodes keep their points' total area, total E A and
//! E-weighted centroid, so that M(x) = sum_i R_d(|x - x_i|) E_i A_i can
//! count a far node (area / distance^2 below `max_error`, the distance to
//! the nearest point of its box) as a single point at its centroid.

use crate::color::{Rgb, luminance};
use crate::material::dipole::DipoleRgb;
use crate::math::Vec3;

/// Points per octree leaf.
const LEAF: usize = 8;

/// One irradiance sample point.
#[derive(Debug, Clone, Copy)]
pub struct SamplePoint {
    /// Position.
    pub p: Vec3,
    /// The area it stands for.
    pub area: f32,
    /// Fresnel-weighted irradiance.
    pub e: Rgb,
}

/// An octree node: its box, and the sums its points contribute.
#[derive(Debug, Clone, Copy)]
struct Node {
    lo: Vec3,
    hi: Vec3,
    /// E-weighted centroid (area-weighted where E is zero).
    centroid: Vec3,
    /// Total area.
    area: f32,
    /// Sum of E A.
    power: Rgb,
    /// Leaf: first point and count. Inner: first child node and count.
    first: u32,
    count: u32,
    leaf: bool,
}

/// Sample points of one material and the octree over them.
#[derive(Debug, Clone, Default)]
pub struct Octree {
    nodes: Vec<Node>,
    points: Vec<SamplePoint>,
}

impl Octree {
    /// Build over `points`.
    #[must_use]
    pub fn build(mut points: Vec<SamplePoint>) -> Self {
        let mut nodes = Vec::new();
        if !points.is_empty() {
            nodes.push(leaf_node(&points, 0));
            split(&mut nodes, &mut points, 0, 0);
        }
        Octree { nodes, points }
    }

    /// The sample points (in octree order).
    #[must_use]
    pub fn points(&self) -> &[SamplePoint] {
        &self.points
    }

    /// Number of nodes.
    #[must_use]
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    /// Diffuse exitance M(x) = sum R_d(|x - x_i|) E_i A_i by the hierarchy:
    /// a node stands for its points, at their centroid, when its area over
    /// the squared distance from x to its box is below `max_error`.
    /// Nodes farther than `cutoff` from x (where R_d has fallen below
    /// f32's resolution of the sum) are skipped.
    #[must_use]
    pub fn exitance(&self, x: Vec3, dipole: &DipoleRgb, max_error: f32, cutoff: f32) -> Rgb {
        let mut sum = Rgb::ZERO;
        if self.nodes.is_empty() {
            return sum;
        }
        let cutoff2 = cutoff * cutoff;
        // Depth <= 40 with at most 7 siblings waiting per level.
        let mut stack = [0u32; 512];
        let mut top = 1;
        while top > 0 {
            top -= 1;
            let node = &self.nodes[stack[top] as usize];
            let nearest = x.clamp(node.lo, node.hi);
            let gap2 = (x - nearest).length_squared();
            if gap2 > cutoff2 {
                continue;
            }
            // The solid angle bound: the node's area over the squared
            // distance to its nearest point (an upper bound on what it
            // subtends; the centroid's distance would let a node just beside
            // x count as one point).
            if node.area < max_error * gap2 {
                sum += dipole.rd((x - node.centroid).length()) * node.power;
                continue;
            }
            if node.leaf {
                let pts = &self.points[node.first as usize..(node.first + node.count) as usize];
                for p in pts {
                    sum += dipole.rd((x - p.p).length()) * p.e * p.area;
                }
                continue;
            }
            for c in node.first..node.first + node.count {
                stack[top] = c;
                top += 1;
            }
        }
        sum
    }

    /// The mean irradiance E of the leaf nearest x (descending through the
    /// child whose box is nearest at each level).
    #[must_use]
    pub fn local_irradiance(&self, x: Vec3) -> Rgb {
        let Some(mut node) = self.nodes.first() else { return Rgb::ZERO };
        while !node.leaf {
            let children = &self.nodes[node.first as usize..(node.first + node.count) as usize];
            let gap = |n: &Node| (x - x.clamp(n.lo, n.hi)).length_squared();
            node = children.iter().min_by(|a, b| gap(a).total_cmp(&gap(b))).unwrap_or(node);
        }
        node.power / node.area.max(f32::MIN_POSITIVE)
    }

    /// The same sum over every point, for tests and benches.
    #[must_use]
    pub fn exitance_brute_force(&self, x: Vec3, dipole: &DipoleRgb) -> Rgb {
        self.points.iter().map(|p| dipole.rd((x - p.p).length()) * p.e * p.area).sum()
    }
}

/// A leaf over `points` (which start at index `first` of the whole array).
fn leaf_node(points: &[SamplePoint], first: usize) -> Node {
    let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
    let (mut area, mut power, mut weighted, mut w_sum, mut area_weighted) =
        (0.0f32, Rgb::ZERO, Vec3::ZERO, 0.0f32, Vec3::ZERO);
    for p in points {
        lo = lo.min(p.p);
        hi = hi.max(p.p);
        area += p.area;
        power += p.e * p.area;
        let w = luminance(p.e).max(0.0) * p.area;
        weighted += p.p * w;
        w_sum += w;
        area_weighted += p.p * p.area;
    }
    let centroid = if w_sum > 0.0 { weighted / w_sum } else { area_weighted / area.max(f32::MIN_POSITIVE) };
    Node { lo, hi, centroid, area, power, first: first as u32, count: points.len() as u32, leaf: true }
}

/// Split node `index` (a leaf over its points) into up to eight children
/// by the octants of its box's centre, recursively.
fn split(nodes: &mut Vec<Node>, points: &mut [SamplePoint], index: usize, depth: u32) {
    let node = nodes[index];
    if node.count as usize <= LEAF || depth >= 40 || (node.hi - node.lo).max_element() <= 0.0 {
        return;
    }
    let (first, count) = (node.first as usize, node.count as usize);
    let mid = 0.5 * (node.lo + node.hi);
    let octant = |p: &SamplePoint| {
        usize::from(p.p.x > mid.x) | usize::from(p.p.y > mid.y) << 1 | usize::from(p.p.z > mid.z) << 2
    };
    let slice = &mut points[first..first + count];
    slice.sort_by_key(octant);
    let mut ranges = Vec::with_capacity(8);
    let mut start = 0;
    while start < count {
        let o = octant(&slice[start]);
        let end = start + slice[start..].partition_point(|p| octant(p) == o);
        ranges.push((first + start, first + end));
        start = end;
    }
    let child0 = nodes.len();
    for &(a, b) in &ranges {
        nodes.push(leaf_node(&points[a..b], a));
    }
    nodes[index].leaf = false;
    nodes[index].first = child0 as u32;
    nodes[index].count = ranges.len() as u32;
    for c in 0..ranges.len() {
        split(nodes, points, child0 + c, depth + 1);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::material::dipole::preset;
    use crate::sampling::{Pass, Rng};

    /// Points on a bumpy sheet with varying irradiance.
    fn cloud(n: usize) -> Vec<SamplePoint> {
        let mut rng = Rng::new(1, Pass::Test, 0, 0);
        (0..n)
            .map(|_| {
                let (x, z) = (rng.f32() * 100.0 - 50.0, rng.f32() * 100.0 - 50.0);
                let p = Vec3::new(x, 3.0 * (x * 0.1).sin() * (z * 0.07).cos(), z);
                let e = Rgb::new(1.0 + (x * 0.05).sin(), 0.5 + 0.4 * (z * 0.1).cos(), 0.8) * (1.0 + 0.5 * rng.f32());
                SamplePoint { p, area: 100.0 * 100.0 / n as f32, e }
            })
            .collect()
    }

    #[test]
    fn the_hierarchy_agrees_with_the_brute_force_sum() {
        let (_, s, a) = preset("skin1").unwrap();
        let dipole = DipoleRgb::new(*s, *a, 1.3, 1.0).unwrap();
        let tree = Octree::build(cloud(60_000));
        let mut rng = Rng::new(2, Pass::Test, 0, 0);
        let mut worst = 0.0f32;
        for _ in 0..200 {
            // Shade at sample points (as on a rendered surface).
            let x = tree.points()[(rng.f32() * tree.points().len() as f32) as usize].p;
            let (h, b) = (tree.exitance(x, &dipole, 0.05, f32::INFINITY), tree.exitance_brute_force(x, &dipole));
            worst = worst.max(((h - b) / b).abs().max_element());
        }
        eprintln!("hierarchy vs brute force: worst relative difference {worst}");
        assert!(worst < 0.01, "worst relative difference {worst}");
    }

    #[test]
    fn node_sums_are_their_points_sums() {
        let pts = cloud(5000);
        let tree = Octree::build(pts.clone());
        let root = tree.nodes[0];
        let area: f32 = pts.iter().map(|p| p.area).sum();
        let power: Rgb = pts.iter().map(|p| p.e * p.area).sum();
        assert!((root.area / area - 1.0).abs() < 1e-4);
        assert!(((root.power - power) / power).abs().max_element() < 1e-4);
        // Every point sits in exactly one leaf.
        let in_leaves: u32 = tree.nodes.iter().filter(|n| n.leaf).map(|n| n.count).sum();
        assert_eq!(in_leaves as usize, pts.len());
    }
}

//! A four-wide BVH with SIMD box tests and nearest-first traversal, built
//! by collapsing obvhs's BVH2 (PLOC clustering plus reinsertion, which gives
//! trees of high quality quickly).
//!
//! Each node holds its four children's boxes as structure-of-arrays `Vec4`s,
//! so one set of SIMD operations tests all four; hit children are visited
//! nearest first, and a child whose entry distance is beyond the closest
//! hit found so far is skipped when popped. On the incoherent-ray bench
//! this traverses faster than obvhs's CWBVH (see benches/render.rs).

use glam::Vec4;
use obvhs::BvhBuildParams;
use obvhs::aabb::Aabb;
use obvhs::bvh2::Bvh2;

/// A child reference: an inner node index, or a leaf (first primitive,
/// count) when the top bit is set, or empty.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Child(u32);

const LEAF: u32 = 1 << 31;
const COUNT_BITS: u32 = 4;
const EMPTY: Child = Child(u32::MAX);

impl Child {
    fn leaf(first: u32, count: u32) -> Self {
        debug_assert!(count > 0 && count < (1 << COUNT_BITS) && first < (1 << (31 - COUNT_BITS)));
        Child(LEAF | (first << COUNT_BITS) | count)
    }
    fn is_leaf(self) -> bool {
        self.0 & LEAF != 0
    }
    fn leaf_range(self) -> std::ops::Range<u32> {
        let first = (self.0 & !LEAF) >> COUNT_BITS;
        first..first + (self.0 & ((1 << COUNT_BITS) - 1))
    }
}

/// Four children's boxes (min x, y, z, max x, y, z; lane i = child i).
#[derive(Debug, Clone, Copy)]
/// Aligned to a cache line: a node is exactly two lines.
#[repr(C, align(64))]
struct Node {
    bounds: [Vec4; 6],
    children: [Child; 4],
}

/// Per-ray constants of the slab test.
struct RayPre {
    org: [Vec4; 3],
    inv: [Vec4; 3],
    /// Which of `bounds` is the near plane on each axis (0..3 or 3..6).
    near: [usize; 3],
}

impl RayPre {
    fn new(o: glam::Vec3, d: glam::Vec3) -> Self {
        let inv = |x: f32| {
            // Keep the slab test finite for axis-parallel rays.
            let x = if x.abs() < 1e-30 { 1e-30f32.copysign(x) } else { x };
            Vec4::splat(1.0 / x)
        };
        RayPre {
            org: [Vec4::splat(o.x), Vec4::splat(o.y), Vec4::splat(o.z)],
            inv: [inv(d.x), inv(d.y), inv(d.z)],
            // By the sign bit, as `inv` keeps it: a direction component of
            // -0.0 has a negative reciprocal, so its near plane is the max one.
            near: [
                usize::from(d.x.is_sign_negative()) * 3,
                usize::from(d.y.is_sign_negative()) * 3 + 1,
                usize::from(d.z.is_sign_negative()) * 3 + 2,
            ],
        }
    }

    /// Entry distances of the four children, and which are hit in [t_min, t_max].
    #[inline(always)]
    fn test(&self, n: &Node, t_min: f32, t_max: f32) -> (Vec4, u32) {
        let slab = |axis: usize| {
            let near = (n.bounds[self.near[axis]] - self.org[axis]) * self.inv[axis];
            let far_i = (self.near[axis] + 3) % 6;
            let far = (n.bounds[far_i] - self.org[axis]) * self.inv[axis];
            (near, far)
        };
        let (nx, fx) = slab(0);
        let (ny, fy) = slab(1);
        let (nz, fz) = slab(2);
        let enter = nx.max(ny).max(nz).max(Vec4::splat(t_min));
        let exit = fx.min(fy).min(fz).min(Vec4::splat(t_max));
        (enter, enter.cmple(exit).bitmask())
    }
}

/// The tree. Primitive slots are numbered in leaf order ([`Bvh4::order`]).
#[derive(Debug, Clone)]
pub struct Bvh4 {
    nodes: Vec<Node>,
    /// Deepest stack a traversal can need: 3 per level plus one.
    stack_len: usize,
    /// Original index of the primitive in each slot.
    pub order: Vec<u32>,
}

impl Bvh4 {
    /// Build over primitive bounding boxes.
    #[must_use]
    pub fn build(aabbs: &[Aabb]) -> Self {
        let params = BvhBuildParams { max_prims_per_leaf: 2, ..BvhBuildParams::very_slow_build() };
        let bvh2 = obvhs::bvh2::builder::build_bvh2(aabbs, params, &mut std::time::Duration::default());
        let mut out = Bvh4 { nodes: Vec::new(), stack_len: 1, order: Vec::with_capacity(aabbs.len()) };
        if aabbs.is_empty() {
            return out;
        }
        let root = &bvh2.nodes[0];
        if root.is_leaf() {
            // A root leaf still needs a node around it.
            let child = out.leaf(&bvh2, 0);
            out.nodes.push(Node { bounds: boxes(&[*root.aabb()]), children: [child, EMPTY, EMPTY, EMPTY] });
        } else {
            let depth = out.inner(&bvh2, 0).1;
            out.stack_len = 3 * depth + 1;
        }
        out
    }

    fn leaf(&mut self, bvh2: &Bvh2, id: usize) -> Child {
        let n = &bvh2.nodes[id];
        let first = self.order.len() as u32;
        let prims = &bvh2.primitive_indices[n.first_index as usize..(n.first_index + n.prim_count) as usize];
        self.order.extend_from_slice(prims);
        Child::leaf(first, n.prim_count)
    }

    /// Convert inner BVH2 node `id` (and its subtree); returns its index
    /// and the subtree's depth in nodes.
    fn inner(&mut self, bvh2: &Bvh2, id: usize) -> (u32, usize) {
        // Open the largest inner child until there are four children.
        let first = bvh2.nodes[id].first_index as usize;
        let mut kids = vec![first, first + 1];
        while kids.len() < 4 {
            let Some((pos, _)) = kids
                .iter()
                .enumerate()
                .filter(|(_, k)| !bvh2.nodes[**k].is_leaf())
                .map(|(i, k)| (i, bvh2.nodes[*k].aabb().half_area()))
                .max_by(|a, b| a.1.total_cmp(&b.1))
            else {
                break;
            };
            let k = kids.swap_remove(pos);
            let f = bvh2.nodes[k].first_index as usize;
            kids.extend([f, f + 1]);
        }
        let index = self.nodes.len();
        let aabbs: Vec<Aabb> = kids.iter().map(|k| *bvh2.nodes[*k].aabb()).collect();
        self.nodes.push(Node { bounds: boxes(&aabbs), children: [EMPTY; 4] });
        let mut depth = 1;
        for (slot, k) in kids.into_iter().enumerate() {
            let child = if bvh2.nodes[k].is_leaf() {
                self.leaf(bvh2, k)
            } else {
                let (c, d) = self.inner(bvh2, k);
                depth = depth.max(d + 1);
                Child(c)
            };
            self.nodes[index].children[slot] = child;
        }
        (index as u32, depth)
    }

    /// Visit leaves along the ray nearest first; `hit(slot, t_max)` returns
    /// the distance of a hit closer than `t_max` (which then shrinks), or
    /// `None`. With `any_hit`, stop at the first hit. Returns whether any hit.
    #[inline(always)]
    pub fn traverse(
        &self,
        o: glam::Vec3,
        d: glam::Vec3,
        t_min: f32,
        mut t_max: f32,
        any_hit: bool,
        mut hit: impl FnMut(usize, f32) -> Option<f32>,
    ) -> bool {
        if self.nodes.is_empty() {
            return false;
        }
        let pre = RayPre::new(o, d);
        // A fixed stack covers every tree of depth <= 85; deeper trees
        // (never seen in practice) take a heap stack.
        let mut small = [(0u32, 0f32); 256];
        let mut big;
        let stack: &mut [(u32, f32)] = if self.stack_len <= small.len() {
            &mut small
        } else {
            big = vec![(0u32, 0f32); self.stack_len];
            &mut big
        };
        let mut sp = 1usize;
        stack[0] = (0, t_min);
        let mut found = false;
        while sp > 0 {
            sp -= 1;
            let (c, enter) = stack[sp];
            if enter > t_max {
                continue;
            }
            let c = Child(c);
            if c.is_leaf() {
                for slot in c.leaf_range() {
                    if let Some(th) = hit(slot as usize, t_max) {
                        found = true;
                        if any_hit {
                            return true;
                        }
                        t_max = th;
                    }
                }
                continue;
            }
            let node = &self.nodes[c.0 as usize];
            let (t, mask) = pre.test(node, t_min, t_max);
            if mask == 0 {
                continue;
            }
            let ts = t.to_array();
            // Push the hit children farthest first, so the nearest pops first.
            let mut pending = [(EMPTY, 0f32); 4];
            let mut np = 0;
            for (i, (&child, &te)) in node.children.iter().zip(&ts).enumerate() {
                if mask & (1 << i) != 0 {
                    pending[np] = (child, te);
                    np += 1;
                }
            }
            for i in 1..np {
                let mut j = i;
                while j > 0 && pending[j - 1].1 < pending[j].1 {
                    pending.swap(j - 1, j);
                    j -= 1;
                }
            }
            for &(c, te) in &pending[..np] {
                stack[sp] = (c.0, te);
                sp += 1;
            }
        }
        found
    }
}

/// Four boxes in structure-of-arrays form; missing lanes are empty boxes
/// (min = +inf, max = -inf), which no ray hits.
fn boxes(aabbs: &[Aabb]) -> [Vec4; 6] {
    let mut b = [
        Vec4::splat(f32::INFINITY),
        Vec4::splat(f32::INFINITY),
        Vec4::splat(f32::INFINITY),
        Vec4::splat(f32::NEG_INFINITY),
        Vec4::splat(f32::NEG_INFINITY),
        Vec4::splat(f32::NEG_INFINITY),
    ];
    for (i, a) in aabbs.iter().enumerate() {
        for axis in 0..3 {
            b[axis][i] = a.min[axis];
            b[axis + 3][i] = a.max[axis];
        }
    }
    b
}

//! The compressed wide BVH layout (CWBVH: Ylitie, Karras and Laine,
//! "Efficient Incoherent Ray Traversal on GPUs Through Compressed Wide
//! BVHs", HPG 2017) shared with `shaders/shared/cwbvh.wgsl`: [`CwbvhNode`]
//! (80 bytes, five vec4 rows) over the same [`BvhTriangle`] records as the
//! BVH2, in leaf order, and [`validate_cwbvh`].
//!
//! A node holds up to eight children. Their boxes are quantized to 8 bits
//! per plane on a grid with origin `p` and a power-of-two step per axis
//! (`e`, stored as a biased float exponent). The record is byte for byte
//! obvhs's `CwBvhNode`, so its builder's topology and child order
//! (octant-based, for near-to-far traversal) are kept; the boxes are
//! requantized by `rayorder-accel` so that every dequantized plane,
//! computed exactly as the traversals compute it ([`CwbvhNode::child_box`]:
//! `p + step * q` in f32, where `step * q` is exact), lies outside the
//! child's exact box. The traversals then run the BVH2's Ize-robust slab
//! test ([`super::ray_box`]) on that box, so the wide layout is exactly as
//! conservative as the binary one.
//!
//! Child slot `i`'s `child_meta[i]`:
//! - `0`: empty;
//! - `0b001_11xxx` with `xxx = i` (that is `(24 + i) | 0x20`): an inner
//!   node, `imask` bit `i` set; it is node `child_base + (number of inner
//!   slots below i)`;
//! - `ccc_ooooo`: a leaf of 1 to 3 triangles (`ccc` unary: `001`, `011`,
//!   `111`) from triangle `prim_base + ooooo` (`ooooo < 24`).

use super::layout::BvhTriangle;
use super::validate::{BvhLayoutError, BvhShape};
use bytemuck::{Pod, Zeroable};
use glam::Vec3;

/// Children per node.
pub const CWBVH_WIDTH: usize = 8;

/// Largest quantized plane (8 bits per plane).
pub const CWBVH_Q_MAX: u32 = 255;

/// Depth limit of a CWBVH (root = 1), and the entries of its traversal
/// stack (at most one node group per level below the root). Wide trees
/// are shallow (the built-in scenes' are 8 to 10 deep; a balanced tree of
/// 2^31 triangles in leaves of three is 11), and a short stack pays: the
/// GPU traversal holds its `CWBVH_STACK_SIZE - 1` entries in registers,
/// every one shifted on each push and pop (`shaders/shared/cwbvh.wgsl`;
/// a private array instead is stored and loaded lane by lane on lavapipe,
/// and was zero-filled on every invocation). A deeper PLOC tree falls back
/// to the object-median builder (`rayorder-accel`).
pub const CWBVH_STACK_SIZE: usize = 20;

/// Most triangles in one leaf child (the 3-bit unary count of `child_meta`).
pub const CWBVH_MAX_LEAF: u32 = 3;

/// A compressed wide BVH node (80 bytes, five vec4 rows), mirrored in
/// `shaders/shared/cwbvh.wgsl` (size and offsets checked by
/// `crates/gpu/tests/bindings_reflection.rs`); see the module docs.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Pod, Zeroable)]
pub struct CwbvhNode {
    /// Grid origin (the node's box minimum), as f32 bits.
    pub p: [u32; 3],
    /// Grid step per axis as a biased f32 exponent: step = `2^(e - 127)`
    /// (`f32::from_bits(e << 23)`), `e >= 1`.
    pub e: [u8; 3],
    /// Bit `i`: child `i` is an inner node.
    pub imask: u8,
    /// Node index of the first inner child (the inner children are
    /// consecutive, in slot order).
    pub child_base: u32,
    /// Triangle index that leaf offsets count from.
    pub prim_base: u32,
    /// Per slot: empty, inner or leaf (module docs).
    pub child_meta: [u8; 8],
    /// Quantized child minimum x per slot.
    pub q_lo_x: [u8; 8],
    /// Quantized child maximum x per slot.
    pub q_hi_x: [u8; 8],
    /// Quantized child minimum y per slot.
    pub q_lo_y: [u8; 8],
    /// Quantized child maximum y per slot.
    pub q_hi_y: [u8; 8],
    /// Quantized child minimum z per slot.
    pub q_lo_z: [u8; 8],
    /// Quantized child maximum z per slot.
    pub q_hi_z: [u8; 8],
}
const _: () = assert!(std::mem::size_of::<CwbvhNode>() == 80);

/// What one child slot of a [`CwbvhNode`] is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CwbvhChild {
    /// No child.
    Empty,
    /// An inner node at this index.
    Inner(u32),
    /// A leaf of `count` triangles from `first`.
    Leaf {
        /// First triangle.
        first: u32,
        /// Triangles (1 to [`CWBVH_MAX_LEAF`]).
        count: u32,
    },
}

/// The f32 grid step of a biased exponent byte.
#[inline(always)]
pub fn cwbvh_step(e: u8) -> f32 {
    f32::from_bits((e as u32) << 23)
}

/// A dequantized plane, `p + step * q`, exactly as both traversals compute
/// it: `step * q` is exact (a power of two times an 8-bit integer, no
/// overflow for the steps a builder picks), so the result is one rounding
/// of the exact plane whether or not a driver fuses it into an fma.
#[inline(always)]
pub fn cwbvh_plane(p: f32, step: f32, q: u8) -> f32 {
    p + step * q as f32
}

impl CwbvhNode {
    /// The grid origin.
    pub fn origin(&self) -> Vec3 {
        Vec3::new(f32::from_bits(self.p[0]), f32::from_bits(self.p[1]), f32::from_bits(self.p[2]))
    }

    /// The grid step per axis.
    pub fn steps(&self) -> Vec3 {
        Vec3::new(cwbvh_step(self.e[0]), cwbvh_step(self.e[1]), cwbvh_step(self.e[2]))
    }

    /// The dequantized box `(lo, hi)` of slot `i` (`i < 8`), as the
    /// traversals test it.
    #[inline(always)]
    pub fn child_box(&self, i: usize) -> (Vec3, Vec3) {
        let p = self.origin();
        let s = self.steps();
        let lo = Vec3::new(
            cwbvh_plane(p.x, s.x, self.q_lo_x[i]),
            cwbvh_plane(p.y, s.y, self.q_lo_y[i]),
            cwbvh_plane(p.z, s.z, self.q_lo_z[i]),
        );
        let hi = Vec3::new(
            cwbvh_plane(p.x, s.x, self.q_hi_x[i]),
            cwbvh_plane(p.y, s.y, self.q_hi_y[i]),
            cwbvh_plane(p.z, s.z, self.q_hi_z[i]),
        );
        (lo, hi)
    }

    /// What slot `i` (`i < 8`) holds, decoded from `child_meta` and `imask`
    /// (no range checks: see [`validate_cwbvh`]).
    pub fn child(&self, i: usize) -> CwbvhChild {
        let meta = self.child_meta[i];
        if meta == 0 {
            CwbvhChild::Empty
        } else if self.imask & (1 << i) != 0 {
            let below = (self.imask as u32 & ((1u32 << i) - 1)).count_ones();
            CwbvhChild::Inner(self.child_base + below)
        } else {
            CwbvhChild::Leaf { first: self.prim_base + (meta & 0x1f) as u32, count: (meta >> 5).count_ones() }
        }
    }
}

fn contains(lo: Vec3, hi: Vec3, inner_lo: Vec3, inner_hi: Vec3) -> bool {
    lo.cmple(inner_lo).all() && inner_hi.cmple(hi).all()
}

/// Checks that `nodes` and `triangles` form a CWBVH the traversals accept:
/// a tree rooted at node 0 with every node reachable once, well-formed
/// `child_meta` (module docs) agreeing with `imask`, leaf ranges inside
/// `triangles`, nonzero grid exponents, every dequantized child box
/// ([`CwbvhNode::child_box`]) containing its child's exact box (the union
/// of its triangles' vertex boxes), and depth at most [`CWBVH_STACK_SIZE`]. In
/// [`BvhShape`], `leaves` counts leaf slots and `max_leaf_size` the
/// largest. Never panics; linear in the layout's size.
pub fn validate_cwbvh(nodes: &[CwbvhNode], triangles: &[BvhTriangle]) -> Result<BvhShape, BvhLayoutError> {
    if nodes.is_empty() {
        return Err(BvhLayoutError::NoNodes);
    }
    let mut seen = vec![false; nodes.len()];
    seen[0] = true;
    let mut shape = BvhShape::default();
    let mut preorder: Vec<u32> = Vec::with_capacity(nodes.len());
    let mut stack: Vec<(u32, u32)> = vec![(0, 1)];
    while let Some((index, depth)) = stack.pop() {
        preorder.push(index);
        shape.nodes += 1;
        shape.max_depth = shape.max_depth.max(depth);
        if depth > CWBVH_STACK_SIZE as u32 {
            return Err(BvhLayoutError::TooDeep { depth, limit: CWBVH_STACK_SIZE as u32 });
        }
        let node = &nodes[index as usize];
        if node.e.contains(&0) {
            return Err(BvhLayoutError::BadMeta { node: index, slot: 0 });
        }
        for i in 0..CWBVH_WIDTH {
            let meta = node.child_meta[i];
            let inner_bit = node.imask & (1 << i) != 0;
            let bad = || BvhLayoutError::BadMeta { node: index, slot: i as u32 };
            if inner_bit != (meta == (24 + i as u8) | 0x20) {
                return Err(bad());
            }
            match node.child(i) {
                CwbvhChild::Empty => {}
                CwbvhChild::Leaf { first, count } => {
                    let unary = meta >> 5;
                    if !matches!(unary, 0b001 | 0b011 | 0b111) || (meta & 0x1f) >= 24 {
                        return Err(bad());
                    }
                    let end = first as usize + count as usize;
                    if end > triangles.len() {
                        return Err(BvhLayoutError::LeafOutOfRange {
                            node: index,
                            slot: i as u32,
                            first,
                            count,
                            len: triangles.len(),
                        });
                    }
                    shape.leaves += 1;
                    shape.leaf_triangles += count as usize;
                    shape.max_leaf_size = shape.max_leaf_size.max(count);
                }
                CwbvhChild::Inner(child) => {
                    if child == 0 || child as usize >= nodes.len() {
                        return Err(BvhLayoutError::ChildOutOfRange {
                            node: index,
                            slot: i as u32,
                            child,
                            len: nodes.len(),
                        });
                    }
                    if std::mem::replace(&mut seen[child as usize], true) {
                        return Err(BvhLayoutError::NodeReused { node: child });
                    }
                    stack.push((child, depth + 1));
                }
            }
        }
    }
    if shape.nodes != nodes.len() {
        return Err(BvhLayoutError::Unreachable { unreachable: nodes.len() - shape.nodes, len: nodes.len() });
    }
    // Children after parents in `preorder`: a reverse sweep has every
    // child's exact box before its parent needs it.
    let mut exact = vec![(Vec3::INFINITY, Vec3::NEG_INFINITY); nodes.len()];
    for &index in preorder.iter().rev() {
        let node = &nodes[index as usize];
        let mut union = (Vec3::INFINITY, Vec3::NEG_INFINITY);
        for i in 0..CWBVH_WIDTH {
            let (lo, hi) = match node.child(i) {
                CwbvhChild::Empty => continue,
                CwbvhChild::Inner(child) => exact[child as usize],
                CwbvhChild::Leaf { first, count } => {
                    let mut b = (Vec3::INFINITY, Vec3::NEG_INFINITY);
                    for t in &triangles[first as usize..(first + count) as usize] {
                        for v in t.vertices() {
                            b = (b.0.min(v), b.1.max(v));
                        }
                    }
                    b
                }
            };
            let (qlo, qhi) = node.child_box(i);
            if !contains(qlo, qhi, lo, hi) {
                return Err(BvhLayoutError::NotConservative { node: index, slot: i as u32 });
            }
            union = (union.0.min(lo), union.1.max(hi));
        }
        exact[index as usize] = union;
    }
    Ok(shape)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cwbvh_node_is_80_bytes() {
        assert_eq!(std::mem::size_of::<CwbvhNode>(), 80);
        assert_eq!(std::mem::align_of::<CwbvhNode>(), 4);
    }

    #[test]
    fn cwbvh_child_decoding() {
        let mut n = CwbvhNode { child_base: 10, prim_base: 100, ..Default::default() };
        n.imask = 0b0000_0110;
        n.child_meta = [0b0110_0000, 25 | 0x20, 26 | 0x20, 0, 0b0010_0010, 0, 0, 0b1110_0011];
        assert_eq!(n.child(0), CwbvhChild::Leaf { first: 100, count: 2 });
        assert_eq!(n.child(1), CwbvhChild::Inner(10));
        assert_eq!(n.child(2), CwbvhChild::Inner(11));
        assert_eq!(n.child(3), CwbvhChild::Empty);
        assert_eq!(n.child(4), CwbvhChild::Leaf { first: 102, count: 1 });
        assert_eq!(n.child(7), CwbvhChild::Leaf { first: 103, count: 3 });
    }
}

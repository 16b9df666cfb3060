//! The flat BVH layout shared with the GPU trace passes (the records of
//! `shaders/shared/bvh.wgsl`, bound in the order `nodes` then `triangles`):
//! [`BvhNode`], its unpacked [`BvhSlot`], [`BvhTriangle`], and the constants
//! of the layout. See the [`super`] module docs for what a slot may be.

use super::intersect::{intersect_triangle, intersect_watertight, WatertightRay};
use bytemuck::{Pod, Zeroable};
use glam::Vec3;

/// Entries of the fixed-size traversal stack. A layout deeper than this
/// (counting inner nodes, root = depth 1) is rejected by
/// [`validate`](super::validate), and the builder (`rayorder-accel`) never
/// produces one: with depth `<= STACK_SIZE` the stack holds at most
/// `STACK_SIZE - 1` entries.
pub const STACK_SIZE: usize = 64;

/// `child` of an empty slot.
pub const INVALID: u32 = u32::MAX;

/// A BVH2 node holding both children's boxes (64 bytes, four vec4 rows).
///
/// Mirrored in `shaders/shared/bvh.wgsl` (size and offsets checked by
/// `crates/gpu/tests/bindings_reflection.rs`). Slot `i` is
/// `(lo_i, child_i, hi_i, count_i)`; see the module docs for what a slot
/// may be.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct BvhNode {
    /// Minimum corner of child 0's box.
    pub lo0: [f32; 3],
    /// Child 0: node index (inner), first triangle (leaf) or [`INVALID`] (empty).
    pub child0: u32,
    /// Maximum corner of child 0's box.
    pub hi0: [f32; 3],
    /// Child 0's triangle count; 0 for an inner or empty slot.
    pub count0: u32,
    /// Minimum corner of child 1's box.
    pub lo1: [f32; 3],
    /// Child 1: node index (inner), first triangle (leaf) or [`INVALID`] (empty).
    pub child1: u32,
    /// Maximum corner of child 1's box.
    pub hi1: [f32; 3],
    /// Child 1's triangle count; 0 for an inner or empty slot.
    pub count1: u32,
}
const _: () = assert!(std::mem::size_of::<BvhNode>() == 64);

/// One child slot of a [`BvhNode`], unpacked.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BvhSlot {
    /// Minimum corner of the box.
    pub lo: Vec3,
    /// Maximum corner of the box.
    pub hi: Vec3,
    /// Node index, first triangle, or [`INVALID`].
    pub child: u32,
    /// Triangle count (0: inner or empty).
    pub count: u32,
}

impl BvhSlot {
    /// The empty slot: inverted box, `child = INVALID`, `count = 0`.
    pub const EMPTY: BvhSlot = BvhSlot { lo: Vec3::INFINITY, hi: Vec3::NEG_INFINITY, child: INVALID, count: 0 };

    /// A leaf slot of `count` triangles from `first`.
    pub fn leaf(lo: Vec3, hi: Vec3, first: u32, count: u32) -> Self {
        BvhSlot { lo, hi, child: first, count }
    }

    /// An inner slot pointing at node `node`.
    pub fn inner(lo: Vec3, hi: Vec3, node: u32) -> Self {
        BvhSlot { lo, hi, child: node, count: 0 }
    }

    /// Whether this slot is a leaf.
    pub fn is_leaf(&self) -> bool {
        self.count > 0
    }

    /// Whether this slot is empty.
    pub fn is_empty(&self) -> bool {
        self.count == 0 && self.child == INVALID
    }

    /// Whether this slot points at an inner node.
    pub fn is_inner(&self) -> bool {
        self.count == 0 && self.child != INVALID
    }
}

impl BvhNode {
    /// A node with both slots empty.
    pub const EMPTY: BvhNode = BvhNode {
        lo0: [f32::INFINITY; 3],
        child0: INVALID,
        hi0: [f32::NEG_INFINITY; 3],
        count0: 0,
        lo1: [f32::INFINITY; 3],
        child1: INVALID,
        hi1: [f32::NEG_INFINITY; 3],
        count1: 0,
    };

    /// A node from its two slots.
    pub fn new(slot0: BvhSlot, slot1: BvhSlot) -> Self {
        let mut node = BvhNode::EMPTY;
        node.set_slot(0, slot0);
        node.set_slot(1, slot1);
        node
    }

    /// Slot `i` (0 or 1; any other value reads slot 1).
    pub fn slot(&self, i: usize) -> BvhSlot {
        if i == 0 {
            BvhSlot {
                lo: Vec3::from_array(self.lo0),
                hi: Vec3::from_array(self.hi0),
                child: self.child0,
                count: self.count0,
            }
        } else {
            BvhSlot {
                lo: Vec3::from_array(self.lo1),
                hi: Vec3::from_array(self.hi1),
                child: self.child1,
                count: self.count1,
            }
        }
    }

    /// Writes slot `i` (0 or 1; any other value writes slot 1).
    pub fn set_slot(&mut self, i: usize, slot: BvhSlot) {
        if i == 0 {
            self.lo0 = slot.lo.to_array();
            self.hi0 = slot.hi.to_array();
            self.child0 = slot.child;
            self.count0 = slot.count;
        } else {
            self.lo1 = slot.lo.to_array();
            self.hi1 = slot.hi.to_array();
            self.child1 = slot.child;
            self.count1 = slot.count;
        }
    }
}

/// A triangle in BVH leaf order (48 bytes, three vec4 rows), mirrored in
/// `shaders/shared/bvh.wgsl` (size and offsets checked by
/// `crates/gpu/tests/bindings_reflection.rs`).
///
/// The vertices are the scene's, bit for bit, so that the hit point
/// `P = (1 - u - v) v0 + u v1 + v v2` of spec section 3 can be computed
/// from the hit's barycentrics.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct BvhTriangle {
    /// Vertex `v0`.
    pub v0: [f32; 3],
    /// Original (scene) index of the triangle.
    pub prim: u32,
    /// Vertex `v1`.
    pub v1: [f32; 3],
    /// Padding (0).
    pub _pad1: u32,
    /// Vertex `v2`.
    pub v2: [f32; 3],
    /// Padding (0).
    pub _pad2: u32,
}
const _: () = assert!(std::mem::size_of::<BvhTriangle>() == 48);

impl BvhTriangle {
    /// A triangle with original index `prim`.
    pub fn new(v0: Vec3, v1: Vec3, v2: Vec3, prim: u32) -> Self {
        BvhTriangle { v0: v0.to_array(), prim, v1: v1.to_array(), _pad1: 0, v2: v2.to_array(), _pad2: 0 }
    }

    /// The vertices `[v0, v1, v2]`.
    pub fn vertices(&self) -> [Vec3; 3] {
        [Vec3::from_array(self.v0), Vec3::from_array(self.v1), Vec3::from_array(self.v2)]
    }

    /// [`intersect_watertight`] with this triangle's vertices.
    #[inline(always)]
    pub fn intersect_watertight(&self, ray: &WatertightRay) -> Option<(f32, f32, f32)> {
        intersect_watertight(Vec3::from_array(self.v0), Vec3::from_array(self.v1), Vec3::from_array(self.v2), ray)
    }

    /// [`intersect_triangle`] (Möller-Trumbore) with this triangle's vertices.
    #[inline(always)]
    pub fn intersect(&self, origin: Vec3, dir: Vec3) -> Option<(f32, f32, f32)> {
        intersect_triangle(Vec3::from_array(self.v0), Vec3::from_array(self.v1), Vec3::from_array(self.v2), origin, dir)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn bvh_layout_sizes() {
        assert_eq!(std::mem::size_of::<BvhNode>(), 64);
        assert_eq!(std::mem::size_of::<BvhTriangle>(), 48);
        assert_eq!(std::mem::align_of::<BvhNode>(), 4);
    }
}

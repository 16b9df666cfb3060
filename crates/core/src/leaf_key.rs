//! The BVH-leaf key (extension E11 of `docs/spec-extensions.md`; issue 13's
//! key zoo, the paper's future work, section 6): the origin part of an AO
//! ray's key is the BVH leaf that holds its primary hit's triangle, not a
//! cell of a grid over the origins' box.
//!
//! Why: every AO ray of a hit point starts on the hit triangle, so the
//! leaf that holds that triangle is where the ray's traversal ends up
//! first; rays that start in one leaf, or in leaves that are neighbours in
//! the tree, visit nearly the same nodes. A grid cell can hold surfaces of
//! unrelated subtrees (a wall and the floor beside it); a leaf cannot.
//!
//! **The leaf id.** The layout's triangles are in leaf order and each
//! leaf is a contiguous range of them, the leaves in the tree's
//! depth-first order. A leaf's id is the position of its first triangle
//! in that order ([`leaf_table`]: scene triangle -> id), so rays from one
//! leaf share an id, and leaves that are near in the tree are near in the
//! key. The id depends on the BVH layout the frame traces (`--bvh`): the
//! two layouts give different orders, each the same on both backends, and
//! the same image (the order never changes the image).
//!
//! **The keys**, direction from the octahedral map ([`octahedral16`],
//! exact integers on every device):
//! - `leaf-32`: `(id >> s) << 8 | oct >> 24`, the id's top 24 bits over
//!   the octahedral Morton code's top 8 (a 16 x 16 direction grid); `s`
//!   ([`leaf_shift`]) is 0 up to 2^24 triangles and otherwise drops the
//!   id's bits past 24.
//! - `leaf-64`: `id << 32 | oct`, the exact id over the full 32-bit
//!   octahedral code.

use crate::bvh::{BvhRef, CwbvhChild};
use crate::key_zoo::octahedral16;
use crate::keys::morton2;
use glam::Vec3;

/// Id bits of the 32-bit leaf key.
pub const LEAF_ID_BITS: u32 = 24;

/// For each scene triangle `0..scene_triangles`, the id of the leaf that
/// holds it in `bvh` (the position of the leaf's first triangle in leaf
/// order; see the module docs). A triangle no leaf holds (none, for the
/// builders of `rayorder-accel`) gets 0. Linear in the layout's size;
/// never panics (slots pointing past the triangles are skipped).
pub fn leaf_table(bvh: BvhRef<'_>, scene_triangles: usize) -> Vec<u32> {
    let mut table = vec![0u32; scene_triangles];
    let triangles = bvh.triangles();
    let mut mark = |first: u32, count: u32| {
        let end = (first as usize).saturating_add(count as usize).min(triangles.len());
        for tri in triangles.get(first as usize..end).unwrap_or(&[]) {
            if let Some(t) = table.get_mut(tri.prim as usize) {
                *t = first;
            }
        }
    };
    match bvh {
        BvhRef::Bvh2 { nodes, .. } => {
            for node in nodes {
                for i in 0..2 {
                    let s = node.slot(i);
                    if s.count > 0 {
                        mark(s.child, s.count);
                    }
                }
            }
        }
        BvhRef::Cwbvh { nodes, .. } => {
            for node in nodes {
                for i in 0..8 {
                    if let CwbvhChild::Leaf { first, count } = node.child(i) {
                        mark(first, count);
                    }
                }
            }
        }
    }
    table
}

/// The shift `s` of the 32-bit key's id for `ids` possible ids (the
/// layout's triangle count): 0 up to 2^24, else the bits of `ids - 1`
/// past 24. `hit_keys.wgsl` computes it from `arrayLength` of the table.
pub fn leaf_shift(ids: u32) -> u32 {
    if ids <= 1 << LEAF_ID_BITS {
        0
    } else {
        (32 - (ids - 1).leading_zeros()) - LEAF_ID_BITS
    }
}

/// The 32-bit octahedral Morton code of `d` (the `octahedral-32` key).
fn octahedral32(d: Vec3) -> u32 {
    let (u, v) = octahedral16(d);
    morton2(u, v)
}

/// The 32-bit leaf key of a ray of direction `d` from leaf `id`, `shift`
/// from [`leaf_shift`] (module docs).
pub fn leaf_key32(id: u32, shift: u32, d: Vec3) -> u32 {
    ((id >> shift) << (32 - LEAF_ID_BITS)) | (octahedral32(d) >> LEAF_ID_BITS)
}

/// The 64-bit leaf key of a ray of direction `d` from leaf `id` (module docs).
pub fn leaf_key64(id: u32, d: Vec3) -> u64 {
    ((id as u64) << 32) | octahedral32(d) as u64
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bvh::{BvhNode, BvhTriangle, CwbvhNode, INVALID};

    #[test]
    fn keys_by_hand() {
        // +z is the octahedral centre: code 0xc000_0000, top byte 0xc0.
        assert_eq!(leaf_key32(0, 0, Vec3::Z), 0xc0);
        assert_eq!(leaf_key32(5, 0, Vec3::Z), (5 << 8) | 0xc0);
        assert_eq!(leaf_key64(5, Vec3::Z), (5u64 << 32) | 0xc000_0000);
        // -z with every sign bit set is the corner (0, 0).
        assert_eq!(leaf_key32(1, 0, Vec3::new(-0.0, -0.0, -1.0)), 1 << 8);
        // The largest id of 2^24 triangles fills the top 24 bits.
        assert_eq!(leaf_key32((1 << 24) - 1, 0, Vec3::new(-0.0, -0.0, -1.0)), 0xffff_ff00);
        // The leaf decides first: a later leaf sorts after every direction.
        assert!(leaf_key32(2, 0, Vec3::new(-0.0, -0.0, -1.0)) > leaf_key32(1, 0, Vec3::X));
        assert!(leaf_key64(2, Vec3::new(-0.0, -0.0, -1.0)) > leaf_key64(1, Vec3::X));
    }

    #[test]
    fn shifts_keep_24_bits() {
        for (ids, s) in
            [(0, 0), (1, 0), (1 << 24, 0), ((1 << 24) + 1, 1), (1 << 25, 1), ((1 << 25) + 1, 2), (u32::MAX, 8)]
        {
            assert_eq!(leaf_shift(ids), s, "{ids}");
            if ids > 0 {
                assert!(((ids - 1) >> s) < 1 << LEAF_ID_BITS, "{ids}");
            }
        }
    }

    fn tri(prim: u32) -> BvhTriangle {
        BvhTriangle::new(Vec3::ZERO, Vec3::X, Vec3::Y, prim)
    }

    #[test]
    fn bvh2_leaves_share_their_first_triangle() {
        // Root: leaf of triangles 0..2 and an inner node 1 with leaves 2..3, 3..5.
        let mut root = BvhNode::EMPTY;
        (root.child0, root.count0, root.child1, root.count1) = (0, 2, 1, 0);
        let mut inner = BvhNode::EMPTY;
        (inner.child0, inner.count0, inner.child1, inner.count1) = (2, 1, 3, 2);
        let triangles = [tri(4), tri(0), tri(2), tri(1), tri(3)];
        let table = leaf_table(BvhRef::Bvh2 { nodes: &[root, inner], triangles: &triangles }, 6);
        // Scene triangle 5 is in no leaf: 0.
        assert_eq!(table, vec![0, 3, 2, 3, 0, 0]);
        // Slots past the triangles are skipped, never a panic.
        let mut bad = BvhNode::EMPTY;
        (bad.child0, bad.count0, bad.child1) = (u32::MAX - 1, 7, INVALID);
        assert_eq!(leaf_table(BvhRef::Bvh2 { nodes: &[bad], triangles: &triangles }, 2), vec![0, 0]);
    }

    #[test]
    fn cwbvh_leaves_share_their_first_triangle() {
        // One node: slot 0 a leaf of 2 triangles at offset 0, slot 3 a leaf
        // of 3 at offset 2 (meta: unary count in bits 5..8, offset in 0..5).
        let mut node = CwbvhNode { prim_base: 0, ..Default::default() };
        node.child_meta[0] = 0b011 << 5;
        node.child_meta[3] = (0b111 << 5) | 2;
        let triangles = [tri(1), tri(0), tri(4), tri(2), tri(3)];
        let table = leaf_table(BvhRef::Cwbvh { nodes: &[node], triangles: &triangles }, 5);
        assert_eq!(table, vec![0, 0, 2, 2, 2]);
    }
}

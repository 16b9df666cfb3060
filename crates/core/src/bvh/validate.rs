//! Validation of a layout before it is traced or uploaded: [`validate`]
//! checks what the traversal (`traverse`, and the WGSL loop of
//! `shaders/shared/bvh.wgsl`) relies on without checking it per ray, and
//! reports its [`BvhShape`] or a [`BvhLayoutError`].

use super::layout::{BvhNode, BvhSlot, BvhTriangle, STACK_SIZE};
use glam::Vec3;
use thiserror::Error;

/// Shape of a valid layout, as [`validate`] measured it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct BvhShape {
    /// Nodes (all reachable from the root).
    pub nodes: usize,
    /// Leaf slots.
    pub leaves: usize,
    /// Sum of leaf triangle counts.
    pub leaf_triangles: usize,
    /// Largest leaf.
    pub max_leaf_size: u32,
    /// Depth of the deepest node, root = 1 (the node fetches needed to reach
    /// the deepest leaf).
    pub max_depth: u32,
}

/// What is wrong with a layout.
#[derive(Clone, Debug, PartialEq, Eq, Error)]
pub enum BvhLayoutError {
    /// No nodes.
    #[error("the BVH has no nodes")]
    NoNodes,
    /// An inner slot points past the node buffer, or at the root.
    #[error("node {node} slot {slot}: child node {child} out of range 1..{len}")]
    ChildOutOfRange {
        /// Node index.
        node: u32,
        /// Slot (0 or 1).
        slot: u32,
        /// The bad child index.
        child: u32,
        /// Node count.
        len: usize,
    },
    /// A node is the child of two slots (the layout is not a tree).
    #[error("node {node} is referenced more than once")]
    NodeReused {
        /// Node index.
        node: u32,
    },
    /// Some nodes are unreachable from the root.
    #[error("{unreachable} of {len} nodes are unreachable from the root")]
    Unreachable {
        /// How many.
        unreachable: usize,
        /// Node count.
        len: usize,
    },
    /// A leaf's triangle range runs past the triangle buffer.
    #[error("node {node} slot {slot}: leaf triangles {first}..{first}+{count} out of range ..{len}")]
    LeafOutOfRange {
        /// Node index.
        node: u32,
        /// Slot (0 or 1).
        slot: u32,
        /// First triangle.
        first: u32,
        /// Triangle count.
        count: u32,
        /// Triangle count of the buffer.
        len: usize,
    },
    /// An empty slot whose box is not the inverted `(+inf, -inf)` box.
    #[error("node {node} slot {slot}: empty slot without the inverted box")]
    BadEmptySlot {
        /// Node index.
        node: u32,
        /// Slot (0 or 1).
        slot: u32,
    },
    /// A slot's box does not contain what it bounds (its triangles, or its
    /// child node's two boxes).
    #[error("node {node} slot {slot}: box does not contain its contents")]
    NotConservative {
        /// Node index.
        node: u32,
        /// Slot (0 or 1).
        slot: u32,
    },
    /// A wide node's slot whose `child_meta` is malformed or disagrees with
    /// `imask`, or a zero grid exponent (reported as slot 0).
    #[error("wide node {node} slot {slot}: malformed child_meta, imask or grid exponent")]
    BadMeta {
        /// Node index.
        node: u32,
        /// Slot (0 to 7).
        slot: u32,
    },
    /// Deeper than the traversal stack allows.
    #[error("BVH depth {depth} exceeds the traversal limit {limit}")]
    TooDeep {
        /// Depth reached (root = 1); the check stops at `limit + 1`.
        depth: u32,
        /// [`STACK_SIZE`].
        limit: u32,
    },
}

fn contains(outer: &BvhSlot, lo: Vec3, hi: Vec3) -> bool {
    outer.lo.cmple(lo).all() && hi.cmple(outer.hi).all()
}

/// Checks that `nodes` and `triangles` form a layout the traversals accept:
/// a tree rooted at node 0 in which every node is reachable, leaf ranges
/// inside `triangles`, empty slots with the inverted box, every box
/// containing what it bounds, and depth at most [`STACK_SIZE`]. Never
/// panics; runs in time linear in the layout's size.
pub fn validate(nodes: &[BvhNode], triangles: &[BvhTriangle]) -> Result<BvhShape, BvhLayoutError> {
    if nodes.is_empty() {
        return Err(BvhLayoutError::NoNodes);
    }
    let mut seen = vec![false; nodes.len()];
    seen[0] = true;
    let mut shape = BvhShape::default();
    // (node, depth) pairs; depth is bounded, so this stack is too.
    let mut stack: Vec<(u32, u32)> = vec![(0, 1)];
    while let Some((index, depth)) = stack.pop() {
        shape.nodes += 1;
        shape.max_depth = shape.max_depth.max(depth);
        if depth > STACK_SIZE as u32 {
            return Err(BvhLayoutError::TooDeep { depth, limit: STACK_SIZE as u32 });
        }
        let node = &nodes[index as usize];
        for i in 0..2 {
            let slot = node.slot(i);
            let slot_no = i as u32;
            if slot.is_leaf() {
                let end = slot.child as usize + slot.count as usize;
                if end > triangles.len() {
                    return Err(BvhLayoutError::LeafOutOfRange {
                        node: index,
                        slot: slot_no,
                        first: slot.child,
                        count: slot.count,
                        len: triangles.len(),
                    });
                }
                for tri in &triangles[slot.child as usize..end] {
                    let [a, b, c] = tri.vertices();
                    if !contains(&slot, a.min(b).min(c), a.max(b).max(c)) {
                        return Err(BvhLayoutError::NotConservative { node: index, slot: slot_no });
                    }
                }
                shape.leaves += 1;
                shape.leaf_triangles += slot.count as usize;
                shape.max_leaf_size = shape.max_leaf_size.max(slot.count);
            } else if slot.is_empty() {
                if slot.lo != Vec3::INFINITY || slot.hi != Vec3::NEG_INFINITY {
                    return Err(BvhLayoutError::BadEmptySlot { node: index, slot: slot_no });
                }
            } else {
                let child = slot.child;
                if child == 0 || child as usize >= nodes.len() {
                    return Err(BvhLayoutError::ChildOutOfRange {
                        node: index,
                        slot: slot_no,
                        child,
                        len: nodes.len(),
                    });
                }
                if seen[child as usize] {
                    return Err(BvhLayoutError::NodeReused { node: child });
                }
                seen[child as usize] = true;
                let c = &nodes[child as usize];
                for j in 0..2 {
                    let inner = c.slot(j);
                    if !inner.is_empty() && !contains(&slot, inner.lo, inner.hi) {
                        return Err(BvhLayoutError::NotConservative { node: index, slot: slot_no });
                    }
                }
                stack.push((child, depth + 1));
            }
        }
    }
    if shape.nodes != nodes.len() {
        return Err(BvhLayoutError::Unreachable { unreachable: nodes.len() - shape.nodes, len: nodes.len() });
    }
    Ok(shape)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bvh::testing::{leaf_of, tri};
    #[test]
    fn bvh_validate_rejects() {
        let tris = vec![tri([0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], 0)];
        let good = leaf_of(&tris, 0, 1);
        assert_eq!(validate(&[], &tris), Err(BvhLayoutError::NoNodes));
        let mut bad = good;
        bad.count = 2;
        assert!(matches!(
            validate(&[BvhNode::new(bad, BvhSlot::EMPTY)], &tris),
            Err(BvhLayoutError::LeafOutOfRange { .. })
        ));
        let mut small = good;
        small.hi.x = 0.5;
        assert!(matches!(
            validate(&[BvhNode::new(small, BvhSlot::EMPTY)], &tris),
            Err(BvhLayoutError::NotConservative { .. })
        ));
        let mut empty = BvhSlot::EMPTY;
        empty.lo = Vec3::ZERO;
        assert!(matches!(validate(&[BvhNode::new(good, empty)], &tris), Err(BvhLayoutError::BadEmptySlot { .. })));
        let to_root = BvhSlot::inner(good.lo, good.hi, 0);
        assert!(matches!(validate(&[BvhNode::new(good, to_root)], &tris), Err(BvhLayoutError::ChildOutOfRange { .. })));
        let leafy = BvhNode::new(good, BvhSlot::EMPTY);
        let twice = BvhSlot::inner(good.lo, good.hi, 1);
        assert!(matches!(
            validate(&[BvhNode::new(twice, twice), leafy], &tris),
            Err(BvhLayoutError::NodeReused { .. })
        ));
        assert!(matches!(
            validate(&[BvhNode::new(good, BvhSlot::EMPTY), leafy], &tris),
            Err(BvhLayoutError::Unreachable { .. })
        ));
        // A chain deeper than the stack.
        let mut chain = Vec::new();
        for i in 0..=STACK_SIZE as u32 {
            chain.push(BvhNode::new(good, BvhSlot::inner(good.lo, good.hi, i + 1)));
        }
        chain.push(leafy);
        assert!(matches!(validate(&chain, &tris), Err(BvhLayoutError::TooDeep { .. })));
        chain.truncate(STACK_SIZE - 1);
        chain.push(leafy);
        assert_eq!(validate(&chain, &tris).unwrap().max_depth, STACK_SIZE as u32);
    }
}

//! The binary layout ([`Bvh`]): obvhs's PLOC `Bvh2` (or the median tree)
//! converted into [`rayorder_core::bvh`]'s two-box nodes, boxes refitted
//! from the vertices.

use crate::build::{build_median, build_params, check_positions, obvhs_triangles, AccelError, Builder, BvhStats};
use glam::{Vec3, Vec3A};
use obvhs::aabb::Aabb;
use obvhs::bvh2::node::Bvh2Node;
use obvhs::bvh2::Bvh2;
use rayorder_core::bvh::{
    self as core_bvh, BvhLayoutError, BvhNode, BvhRef, BvhSlot, BvhTriangle, Query, TraceResult, STACK_SIZE,
};
use rayorder_scene::Scene;
use std::time::{Duration, Instant};

/// A BVH in the flat layout of [`rayorder_core::bvh`], ready for upload:
/// [`Bvh::nodes`] and [`Bvh::triangles`] are the two storage buffers of the
/// trace passes, in binding order.
#[derive(Clone, Debug)]
pub struct Bvh {
    nodes: Vec<BvhNode>,
    triangles: Vec<BvhTriangle>,
    stats: BvhStats,
}

impl Bvh {
    /// Builds the BVH of `scene`'s triangles with [`Builder::Ploc`]
    /// (falling back to [`Builder::Median`] if too deep). Triangle `i` of
    /// the scene is reported as `prim = i`.
    pub fn build(scene: &Scene) -> Result<Bvh, AccelError> {
        let positions: Vec<[Vec3; 3]> = scene.triangles.iter().map(|t| t.positions).collect();
        Bvh::build_from_positions(&positions, Builder::Ploc)
    }

    /// Builds a BVH over triangles given by their corners with the chosen
    /// builder; triangle `i` is reported as `prim = i`. Degenerate (zero
    /// area) triangles are allowed and never hit; non-finite ones are an
    /// error.
    pub fn build_from_positions(positions: &[[Vec3; 3]], builder: Builder) -> Result<Bvh, AccelError> {
        let start = Instant::now();
        check_positions(positions)?;
        let (tree, builder, fell_back) = match builder {
            Builder::Ploc => {
                let bvh2 = build_ploc(positions);
                match convert(&bvh2, positions) {
                    Ok(tree) => (tree, Builder::Ploc, false),
                    Err(AccelError::TooDeep { .. }) => {
                        (convert(&build_median(positions), positions)?, Builder::Median, true)
                    }
                    Err(e) => return Err(e),
                }
            }
            Builder::Median => (convert(&build_median(positions), positions)?, Builder::Median, false),
        };
        let (nodes, triangles) = tree;
        let shape = core_bvh::validate(&nodes, &triangles)?;
        let stats =
            BvhStats::measured(BvhRef::Bvh2 { nodes: &nodes, triangles: &triangles }, shape, builder, fell_back, start);
        Ok(Bvh { nodes, triangles, stats })
    }

    /// The node buffer; the root is node 0.
    pub fn nodes(&self) -> &[BvhNode] {
        &self.nodes
    }

    /// The triangle buffer, in leaf order (`prim` = scene index).
    pub fn triangles(&self) -> &[BvhTriangle] {
        &self.triangles
    }

    /// Figures about the build.
    pub fn stats(&self) -> &BvhStats {
        &self.stats
    }

    /// Traces `query` (closest hit over `t in (0, inf)`, spec section 2, or
    /// any hit in `(0, t_max]`, spec section 4, counted or not, with either
    /// intersector) through this BVH; see [`rayorder_core::bvh::traverse`].
    pub fn traverse(&self, query: &Query) -> TraceResult {
        core_bvh::traverse(&self.nodes, &self.triangles, query)
    }

    /// Both buffers, borrowed.
    pub fn view(&self) -> BvhRef<'_> {
        BvhRef::Bvh2 { nodes: &self.nodes, triangles: &self.triangles }
    }
}

/// obvhs PLOC build with [`build_params`].
fn build_ploc(positions: &[[Vec3; 3]]) -> Bvh2 {
    let tris = obvhs_triangles(positions);
    let mut core_time = Duration::default();
    obvhs::bvh2::builder::build_bvh2_from_tris(&tris, build_params(), &mut core_time)
}

fn tri_aabb(p: &[Vec3; 3]) -> Aabb {
    let [a, b, c] = p.map(Vec3A::from);
    Aabb::new(a.min(b).min(c), a.max(b).max(c))
}

/// The flat layout of a `Bvh2`: nodes (root 0; the two children of a node
/// allocated next to each other) and triangles in leaf order. Boxes are
/// refitted from the vertices. Fails with [`AccelError::TooDeep`] past
/// [`STACK_SIZE`] (which also stops on a malformed, cyclic input) and with
/// [`AccelError::Layout`] on an index out of range.
fn convert(bvh2: &Bvh2, positions: &[[Vec3; 3]]) -> Result<(Vec<BvhNode>, Vec<BvhTriangle>), AccelError> {
    let malformed = || AccelError::Layout(BvhLayoutError::NoNodes);
    let src = &bvh2.nodes;
    let root = src.first().ok_or_else(malformed)?;
    let mut nodes: Vec<BvhNode> = Vec::with_capacity(src.len() / 2 + 1);
    let mut triangles: Vec<BvhTriangle> = Vec::with_capacity(positions.len());

    // Appends a leaf's triangles; returns the slot's (first, count).
    let emit_leaf = |leaf: &Bvh2Node, triangles: &mut Vec<BvhTriangle>| -> Result<(u32, u32), AccelError> {
        let first = triangles.len();
        let range = leaf.first_index as usize..leaf.first_index as usize + leaf.prim_count as usize;
        for &prim in bvh2.primitive_indices.get(range).ok_or_else(malformed)? {
            let [a, b, c] = *positions.get(prim as usize).ok_or_else(malformed)?;
            triangles.push(BvhTriangle::new(a, b, c, prim));
        }
        Ok((first as u32, leaf.prim_count))
    };

    if root.is_leaf() {
        let (first, count) = emit_leaf(root, &mut triangles)?;
        nodes.push(BvhNode::new(BvhSlot::leaf(Vec3::ZERO, Vec3::ZERO, first, count), BvhSlot::EMPTY));
    } else {
        nodes.push(BvhNode::EMPTY);
        // (source node, destination node, depth of the destination).
        let mut stack: Vec<(usize, usize, usize)> = vec![(0, 0, 1)];
        while let Some((s, d, depth)) = stack.pop() {
            if depth > STACK_SIZE {
                return Err(AccelError::TooDeep { limit: STACK_SIZE });
            }
            let first_child = src[s].first_index as usize;
            for slot in 0..2 {
                let ci = first_child + slot;
                let child = src.get(ci).ok_or_else(malformed)?;
                let new_slot = if child.is_leaf() {
                    let (first, count) = emit_leaf(child, &mut triangles)?;
                    BvhSlot::leaf(Vec3::ZERO, Vec3::ZERO, first, count)
                } else {
                    let index = nodes.len();
                    nodes.push(BvhNode::EMPTY);
                    stack.push((ci, index, depth + 1));
                    BvhSlot::inner(Vec3::ZERO, Vec3::ZERO, index as u32)
                };
                nodes[d].set_slot(slot, new_slot);
            }
        }
    }
    if triangles.len() != positions.len() {
        return Err(malformed());
    }

    // Refit: every inner child has a larger index than its parent, so a
    // reverse sweep sees children first.
    for i in (0..nodes.len()).rev() {
        for slot_index in 0..2 {
            let mut slot = nodes[i].slot(slot_index);
            if slot.is_leaf() {
                let mut lo = Vec3::INFINITY;
                let mut hi = Vec3::NEG_INFINITY;
                for t in &triangles[slot.child as usize..(slot.child + slot.count) as usize] {
                    let b = tri_aabb(&t.vertices());
                    lo = lo.min(b.min.into());
                    hi = hi.max(b.max.into());
                }
                slot.lo = lo;
                slot.hi = hi;
            } else if slot.is_inner() {
                let child = &nodes[slot.child as usize];
                let (a, b) = (child.slot(0), child.slot(1));
                slot.lo = a.lo.min(b.lo);
                slot.hi = a.hi.max(b.hi);
            } else {
                continue;
            }
            nodes[i].set_slot(slot_index, slot);
        }
    }
    Ok((nodes, triangles))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_builder_is_balanced() {
        let n = 1000usize;
        let positions: Vec<[Vec3; 3]> = (0..n)
            .map(|i| {
                let x = i as f32;
                [Vec3::new(x, 0.0, 0.0), Vec3::new(x + 0.5, 0.0, 0.0), Vec3::new(x, 1.0, 0.0)]
            })
            .collect();
        let bvh = Bvh::build_from_positions(&positions, Builder::Median).unwrap();
        // ceil(log2(1000 / 4)) + 1 = 9.
        assert!(bvh.stats().max_depth <= 9, "{:?}", bvh.stats());
        assert_eq!(bvh.stats().builder, Builder::Median);
    }
}

//! # rayorder-accel
//!
//! The scene's BVH: built with [obvhs](https://github.com/DGriffin91/obvhs)
//! (PLOC, Meister and Bittner 2018, with parallel reinsertion and SAH leaf
//! collapsing), then converted into the flat, GPU-ready layout of
//! [`rayorder_core::bvh`] (two-box [`BvhNode`]s, [`BvhTriangle`]s in leaf
//! order). Traversal is core's, so the CPU renderer and the CPU twins of the
//! GPU trace passes run the very same code.
//!
//! Two layouts ([`SceneBvh`], chosen by [`BvhLayout`]): the binary
//! [`Bvh`] and the compressed wide [`Cwbvh`] (obvhs's CWBVH topology,
//! boxes requantized outward from the exact triangle boxes). What is kept
//! is only the flat layout; obvhs's trees are dropped after the conversion.
//!
//! Boxes are not copied from obvhs: they are refitted from the triangles'
//! vertices (exact `min`/`max`, no rounding), so every box contains its
//! triangles bit for bit, and [`rayorder_core::bvh::validate`] checks the
//! result before it is returned. Spatial pre-splits are off: obvhs clips a
//! split triangle's boxes at interpolated edge points, which is not
//! conservative, and each split fragment would duplicate the triangle.

#![warn(missing_docs)]

mod cwbvh;
mod scene_bvh;

pub use cwbvh::Cwbvh;
pub use scene_bvh::SceneBvh;

use glam::{Vec3, Vec3A};
use obvhs::aabb::Aabb;
use obvhs::bvh2::node::Bvh2Node;
use obvhs::bvh2::Bvh2;
use obvhs::ploc::{PlocSearchDistance, SortPrecision};
use obvhs::BvhBuildParams;
use rayorder_core::bvh::{
    self as core_bvh, BvhLayoutError, BvhNode, BvhRef, BvhSlot, BvhTriangle, Query, TraceResult, STACK_SIZE,
};
pub use rayorder_core::settings::BvhLayout;
use rayorder_scene::Scene;
use std::time::{Duration, Instant};
use thiserror::Error;

/// The most triangles a BVH may hold: obvhs's tree has `2n - 1` nodes
/// indexed by `u32`, and `u32::MAX` is [`rayorder_core::layout::PrimaryHit::MISS`].
pub const MAX_TRIANGLES: usize = (1 << 31) - 1;

/// Most triangles per leaf (the SAH collapse decides below this).
pub const MAX_LEAF_SIZE: u32 = 8;

/// The leaf size of the median-split fallback builder.
const MEDIAN_LEAF_SIZE: usize = 4;

/// Why a BVH could not be built.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum AccelError {
    /// The scene has no triangles.
    #[error("cannot build a BVH over an empty scene")]
    EmptyScene,
    /// More triangles than [`MAX_TRIANGLES`].
    #[error("{count} triangles exceed the BVH limit of {max}")]
    TooManyTriangles {
        /// Triangles given.
        count: usize,
        /// [`MAX_TRIANGLES`].
        max: usize,
    },
    /// A vertex coordinate is NaN or infinite (a `Scene` built by its
    /// loaders never has one; spec section 1).
    #[error("triangle {index} has a non-finite vertex")]
    NonFinite {
        /// Scene index of the triangle.
        index: usize,
    },
    /// The tree is deeper than the traversal stack, even with the
    /// median-split fallback.
    #[error("BVH depth exceeds the traversal stack limit of {limit}")]
    TooDeep {
        /// [`STACK_SIZE`].
        limit: usize,
    },
    /// The converted layout failed validation (a bug, reported rather than
    /// traced).
    #[error("BVH layout is invalid: {0}")]
    Layout(#[from] BvhLayoutError),
}

/// Which builder made a BVH.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Builder {
    /// obvhs PLOC with reinsertion and SAH leaf collapse ([`build_params`]).
    Ploc,
    /// Object-median split on the largest centroid axis: balanced, so its
    /// depth is at most `ceil(log2(n / 4)) + 1`. Used when PLOC's tree is
    /// deeper than [`STACK_SIZE`] (pathological inputs, such as triangles
    /// at exponentially growing distances).
    Median,
}

/// Figures about a built BVH.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BvhStats {
    /// Triangles (the scene's; each appears once in leaf order).
    pub triangles: usize,
    /// Nodes (each holds two child boxes).
    pub nodes: usize,
    /// Leaves.
    pub leaves: usize,
    /// Largest leaf, in triangles.
    pub max_leaf_size: u32,
    /// Depth of the deepest node, root = 1 (at most [`STACK_SIZE`]).
    pub max_depth: u32,
    /// The builder whose tree was kept.
    pub builder: Builder,
    /// Whether PLOC was tried and its tree was too deep, so the median
    /// builder's was kept.
    pub fell_back: bool,
    /// Wall time of the whole build (builder, conversion, refit,
    /// validation), milliseconds.
    pub build_ms: f64,
    /// The layout.
    pub layout: BvhLayout,
    /// Bytes of the node buffer.
    pub node_bytes: u64,
    /// Bytes of the triangle buffer.
    pub triangle_bytes: u64,
}

impl BvhStats {
    /// Bytes of both buffers.
    pub fn bytes(&self) -> u64 {
        self.node_bytes + self.triangle_bytes
    }
}

/// The obvhs parameters of [`Builder::Ploc`]: the `slow_build` preset
/// (search distance 24, 20 % reinsertion, 128-bit Morton codes) without
/// spatial pre-splits (see the crate docs), leaves of at most
/// [`MAX_LEAF_SIZE`] triangles.
pub const fn build_params() -> BvhBuildParams {
    BvhBuildParams {
        pre_split: false,
        ploc_search_distance: PlocSearchDistance::High,
        search_depth_threshold: 2,
        reinsertion_batch_ratio: 0.2,
        post_collapse_reinsertion_batch_ratio_multiplier: 2.0,
        sort_precision: SortPrecision::U128,
        max_prims_per_leaf: MAX_LEAF_SIZE,
        collapse_traversal_cost: 3.0,
    }
}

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
        let stats = BvhStats {
            triangles: triangles.len(),
            nodes: shape.nodes,
            leaves: shape.leaves,
            max_leaf_size: shape.max_leaf_size,
            max_depth: shape.max_depth,
            builder,
            fell_back,
            build_ms: start.elapsed().as_secs_f64() * 1e3,
            layout: BvhLayout::Bvh2,
            node_bytes: std::mem::size_of_val(nodes.as_slice()) as u64,
            triangle_bytes: std::mem::size_of_val(triangles.as_slice()) as u64,
        };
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

/// The input checks every builder shares: at least one triangle, at most
/// [`MAX_TRIANGLES`], finite vertices.
fn check_positions(positions: &[[Vec3; 3]]) -> Result<(), AccelError> {
    if positions.is_empty() {
        return Err(AccelError::EmptyScene);
    }
    if positions.len() > MAX_TRIANGLES {
        return Err(AccelError::TooManyTriangles { count: positions.len(), max: MAX_TRIANGLES });
    }
    if let Some(index) = positions.iter().position(|p| !p.iter().all(|v| v.is_finite())) {
        return Err(AccelError::NonFinite { index });
    }
    Ok(())
}

/// The triangles as obvhs takes them.
fn obvhs_triangles(positions: &[[Vec3; 3]]) -> Vec<obvhs::triangle::Triangle> {
    positions
        .iter()
        .map(|[a, b, c]| obvhs::triangle::Triangle { v0: Vec3A::from(*a), v1: Vec3A::from(*b), v2: Vec3A::from(*c) })
        .collect()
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

/// Object-median builder, in obvhs's `Bvh2` form (node 0 the root, the
/// children of an inner node at `first_index` and `first_index + 1`,
/// leaves indexing `primitive_indices`) so that it shares the conversion.
/// Boxes are left empty: the conversion refits them.
fn build_median(positions: &[[Vec3; 3]]) -> Bvh2 {
    build_median_with_leaf(positions, MEDIAN_LEAF_SIZE)
}

/// [`build_median`] with leaves of at most `leaf_size` triangles.
fn build_median_with_leaf(positions: &[[Vec3; 3]], leaf_size: usize) -> Bvh2 {
    let centroids: Vec<Vec3> = positions.iter().map(|[a, b, c]| (*a + *b + *c) / 3.0).collect();
    let mut indices: Vec<u32> = (0..positions.len() as u32).collect();
    let mut nodes = vec![Bvh2Node::default()];
    // (node, start, end) over `indices`.
    let mut work = vec![(0usize, 0usize, indices.len())];
    while let Some((node, start, end)) = work.pop() {
        let count = end - start;
        if count <= leaf_size.max(1) {
            nodes[node] = Bvh2Node::new(Aabb::empty(), count as u32, start as u32);
            continue;
        }
        let range = &mut indices[start..end];
        let mut lo = Vec3::INFINITY;
        let mut hi = Vec3::NEG_INFINITY;
        for &i in range.iter() {
            lo = lo.min(centroids[i as usize]);
            hi = hi.max(centroids[i as usize]);
        }
        let extent = hi - lo;
        let axis = if extent.x >= extent.y && extent.x >= extent.z {
            0
        } else if extent.y >= extent.z {
            1
        } else {
            2
        };
        let mid = count / 2;
        range.select_nth_unstable_by(mid, |&a, &b| {
            centroids[a as usize][axis].total_cmp(&centroids[b as usize][axis]).then(a.cmp(&b))
        });
        let first = nodes.len();
        nodes.push(Bvh2Node::default());
        nodes.push(Bvh2Node::default());
        nodes[node] = Bvh2Node::new(Aabb::empty(), 0, first as u32);
        work.push((first, start, start + mid));
        work.push((first + 1, start + mid, end));
    }
    Bvh2 { nodes, primitive_indices: indices, ..Default::default() }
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

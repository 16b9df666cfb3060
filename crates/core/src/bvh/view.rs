//! [`BvhRef`]: a borrowed BVH of either layout, as the CPU twins of the
//! trace passes read it (the node buffer, then the triangle buffer: the
//! passes' binding order), with the one [`BvhRef::traverse`].

use super::cwbvh::CwbvhNode;
use super::cwbvh_traverse::traverse_cwbvh;
use super::layout::{BvhNode, BvhTriangle};
use super::traverse::{traverse, Query, TraceResult};
use crate::settings::BvhLayout;

/// A BVH of either layout, borrowed: the `bvh_nodes` and `bvh_tris`
/// buffers of the trace passes.
#[derive(Clone, Copy, Debug)]
pub enum BvhRef<'a> {
    /// The binary layout ([`BvhNode`]s).
    Bvh2 {
        /// Nodes; the root is node 0.
        nodes: &'a [BvhNode],
        /// Triangles in leaf order.
        triangles: &'a [BvhTriangle],
    },
    /// The compressed wide layout ([`CwbvhNode`]s).
    Cwbvh {
        /// Nodes; the root is node 0.
        nodes: &'a [CwbvhNode],
        /// Triangles in leaf order.
        triangles: &'a [BvhTriangle],
    },
}

impl<'a> BvhRef<'a> {
    /// Which layout this is.
    pub fn layout(&self) -> BvhLayout {
        match self {
            BvhRef::Bvh2 { .. } => BvhLayout::Bvh2,
            BvhRef::Cwbvh { .. } => BvhLayout::Cwbvh,
        }
    }

    /// The triangles, in leaf order.
    pub fn triangles(&self) -> &'a [BvhTriangle] {
        match *self {
            BvhRef::Bvh2 { triangles, .. } | BvhRef::Cwbvh { triangles, .. } => triangles,
        }
    }

    /// The node buffer's bytes (what is uploaded as `bvh_nodes`).
    pub fn node_bytes(&self) -> &'a [u8] {
        match *self {
            BvhRef::Bvh2 { nodes, .. } => bytemuck::cast_slice(nodes),
            BvhRef::Cwbvh { nodes, .. } => bytemuck::cast_slice(nodes),
        }
    }

    /// Number of nodes.
    pub fn node_count(&self) -> usize {
        match self {
            BvhRef::Bvh2 { nodes, .. } => nodes.len(),
            BvhRef::Cwbvh { nodes, .. } => nodes.len(),
        }
    }

    /// Traces `query` with this layout's traversal ([`traverse`] or
    /// [`traverse_cwbvh`]; the same contract, and the same hit).
    #[inline]
    pub fn traverse(&self, query: &Query) -> TraceResult {
        match *self {
            BvhRef::Bvh2 { nodes, triangles } => traverse(nodes, triangles, query),
            BvhRef::Cwbvh { nodes, triangles } => traverse_cwbvh(nodes, triangles, query),
        }
    }
}

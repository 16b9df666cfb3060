//! The flat BVH layout shared with the GPU trace passes, the two
//! ray-triangle tests (watertight, the default, and Möller-Trumbore, the
//! paper's), the one traversal [`traverse`] answering closest-hit and any-hit
//! [`Query`]s (the CPU twin of the trace passes), and [`validate`].
//!
//! Mirrored by `shaders/shared/bvh.wgsl`: the WGSL passes read the same two
//! buffers, `bvh_nodes` then `bvh_tris`, with the same record layout (rows
//! of 16 bytes, read as vec4; sizes and offsets checked by
//! `crates/gpu/tests/bindings_reflection.rs`), and follow the same traversal
//! steps (keep those in sync), so that a test can hold one against the other.
//!
//! # Layout
//! - [`BvhNode`]: a binary node that stores the boxes of *both* children
//!   (Aila and Laine, "Understanding the Efficiency of Ray Traversal on
//!   GPUs", 2009), so that one 64-byte fetch lets a thread test two boxes.
//!   Each child slot is one of
//!   - a leaf: `count > 0`, `child` = index of its first triangle in the
//!     triangle buffer, `count` triangles from there;
//!   - an inner node: `count == 0`, `child` = its index in the node buffer;
//!   - empty: `count == 0`, `child == INVALID`, box inverted
//!     (`lo = +inf`, `hi = -inf`), which no finite ray enters (see
//!     [`ray_box`]). Only the root of a one-leaf tree has an empty slot.
//!
//!   The root is node 0.
//! - [`BvhTriangle`]: the vertices exactly as the scene has them, plus the
//!   original scene index, in leaf order.
//!
//! # Contract (spec sections 2 and 4)
//! - Closest hit: over `t in (0, inf)`, both faces, no culling (spec 2).
//! - Any hit: on either face inside `(0, t_max]` (spec 4).
//!
//! Nothing here uses an absolute epsilon: the determinant is compared with 0
//! exactly, and the only widening is Ize's relative one of the box exit
//! distance, so a scene scaled by `1e-4` traces like the original.
//!
//! # Intersectors
//! [`Intersector::Watertight`] (the default, [`intersect_watertight`]) never
//! lets a ray pass between two triangles that share an edge or a vertex, and
//! with its tie rule a ray exactly through a shared edge or vertex of a
//! closed mesh hits exactly one of the triangles there.
//! [`Intersector::MollerTrumbore`] ([`intersect_triangle`]) is the paper's
//! test: its edge tests are not consistent between neighbours, so a ray
//! near a shared edge can miss both triangles. `docs/ROBUSTNESS.md` has the
//! measurements. A [`Query`] names the one to use.
//!
//! [`Intersector::Watertight`]: crate::settings::Intersector::Watertight
//! [`Intersector::MollerTrumbore`]: crate::settings::Intersector::MollerTrumbore
//!
//! # Files
//! - `layout.rs`: the records ([`BvhNode`], [`BvhSlot`], [`BvhTriangle`]) and
//!   the constants [`STACK_SIZE`], [`INVALID`];
//! - `intersect.rs`: [`intersect_watertight`], [`intersect_triangle`],
//!   [`exact_diff_sign`], [`ray_box`] and the prepared rays;
//! - `traverse.rs`: [`traverse`] and its [`Query`], [`TraceResult`];
//! - `validate.rs`: [`validate`], [`BvhShape`], [`BvhLayoutError`];
//! - `cwbvh.rs`: the compressed wide layout ([`CwbvhNode`]) and
//!   [`validate_cwbvh`]; `cwbvh_traverse.rs`: its traversal
//!   [`traverse_cwbvh`] (twin of `shaders/shared/cwbvh.wgsl`);
//! - `view.rs`: [`BvhRef`], either layout borrowed, with one `traverse`.
//!
//! Everything is re-exported here: the paths are `rayorder_core::bvh::NAME`.

mod cwbvh;
mod cwbvh_traverse;
mod intersect;
mod layout;
mod traverse;
mod validate;
mod view;

pub use cwbvh::{
    cwbvh_plane, cwbvh_step, validate_cwbvh, CwbvhChild, CwbvhNode, CWBVH_MAX_LEAF, CWBVH_Q_MAX, CWBVH_STACK_SIZE,
    CWBVH_WIDTH,
};
pub use cwbvh_traverse::{cwbvh_node_hits, cwbvh_octant, traverse_cwbvh};
pub use intersect::{
    exact_diff_sign, intersect_triangle, intersect_watertight, ray_box, SlabRay, WatertightRay, BOUND_PAD, FAR_PAD,
};
pub use layout::{BvhNode, BvhSlot, BvhTriangle, INVALID, STACK_SIZE};
pub use traverse::{traverse, HitKind, Query, TraceResult, TraversalCounts};
pub use validate::{validate, BvhLayoutError, BvhShape};
pub use view::BvhRef;

/// Layout builders shared by the unit tests of the files above.
#[cfg(test)]
mod testing {
    use super::{BvhSlot, BvhTriangle};
    use glam::Vec3;

    pub(super) fn tri(v0: [f32; 3], v1: [f32; 3], v2: [f32; 3], prim: u32) -> BvhTriangle {
        BvhTriangle::new(Vec3::from_array(v0), Vec3::from_array(v1), Vec3::from_array(v2), prim)
    }

    pub(super) fn leaf_of(tris: &[BvhTriangle], first: u32, count: u32) -> BvhSlot {
        let mut lo = Vec3::INFINITY;
        let mut hi = Vec3::NEG_INFINITY;
        for t in &tris[first as usize..(first + count) as usize] {
            for v in t.vertices() {
                lo = lo.min(v);
                hi = hi.max(v);
            }
        }
        BvhSlot::leaf(lo, hi, first, count)
    }
}

//! What every builder shares: the errors ([`AccelError`]), the builders
//! ([`Builder`]), the build figures ([`BvhStats`]), obvhs's parameters
//! ([`build_params`]), the input checks and the object-median tree.

use glam::{Vec3, Vec3A};
use obvhs::aabb::Aabb;
use obvhs::bvh2::node::Bvh2Node;
use obvhs::bvh2::Bvh2;
use obvhs::ploc::{PlocSearchDistance, SortPrecision};
use obvhs::BvhBuildParams;
use rayorder_core::bvh::{BvhLayoutError, BvhRef, BvhShape};
use rayorder_core::settings::BvhLayout;
use std::time::Instant;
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
        /// [`STACK_SIZE`](rayorder_core::bvh::STACK_SIZE).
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
    /// deeper than [`STACK_SIZE`](rayorder_core::bvh::STACK_SIZE) (pathological inputs, such as triangles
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
    /// Depth of the deepest node, root = 1 (at most [`STACK_SIZE`](rayorder_core::bvh::STACK_SIZE)).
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
    /// The figures of a validated layout (`shape`, from its validation)
    /// built by `builder` since `start`.
    pub(crate) fn measured(
        view: BvhRef<'_>,
        shape: BvhShape,
        builder: Builder,
        fell_back: bool,
        start: Instant,
    ) -> Self {
        BvhStats {
            triangles: view.triangles().len(),
            nodes: shape.nodes,
            leaves: shape.leaves,
            max_leaf_size: shape.max_leaf_size,
            max_depth: shape.max_depth,
            builder,
            fell_back,
            build_ms: start.elapsed().as_secs_f64() * 1e3,
            layout: view.layout(),
            node_bytes: view.node_bytes().len() as u64,
            triangle_bytes: std::mem::size_of_val(view.triangles()) as u64,
        }
    }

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

/// The input checks every builder shares: at least one triangle, at most
/// [`MAX_TRIANGLES`], finite vertices.
pub(crate) fn check_positions(positions: &[[Vec3; 3]]) -> Result<(), AccelError> {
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
pub(crate) fn obvhs_triangles(positions: &[[Vec3; 3]]) -> Vec<obvhs::triangle::Triangle> {
    positions
        .iter()
        .map(|[a, b, c]| obvhs::triangle::Triangle { v0: Vec3A::from(*a), v1: Vec3A::from(*b), v2: Vec3A::from(*c) })
        .collect()
}

/// Object-median builder, in obvhs's `Bvh2` form (node 0 the root, the
/// children of an inner node at `first_index` and `first_index + 1`,
/// leaves indexing `primitive_indices`) so that it shares the conversion.
/// Boxes are left empty: the conversion refits them.
pub(crate) fn build_median(positions: &[[Vec3; 3]]) -> Bvh2 {
    build_median_with_leaf(positions, MEDIAN_LEAF_SIZE)
}

/// [`build_median`] with leaves of at most `leaf_size` triangles.
pub(crate) fn build_median_with_leaf(positions: &[[Vec3; 3]], leaf_size: usize) -> Bvh2 {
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

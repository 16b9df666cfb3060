//! The compressed wide BVH ([`Cwbvh`]): obvhs builds the tree
//! (`build_cwbvh_from_tris`: PLOC with reinsertion, then its BVH2-to-BVH8
//! conversion with octant-ordered child slots, leaves of at most three
//! triangles), and this module keeps its topology and requantizes every
//! node's child boxes from the exact boxes of the triangles, so that each
//! dequantized plane, computed as the traversals compute it, lies outside
//! the exact child box (obvhs quantizes from float boxes with rounded
//! arithmetic, which can cut a plane inside by an ulp).

use crate::build::{
    build_median_with_leaf, build_params, check_positions, obvhs_triangles, AccelError, Builder, BvhStats,
};
use glam::{Vec3, Vec3A};
use obvhs::aabb::Aabb;
use obvhs::bvh2::reinsertion::ReinsertionOptimizer;
use obvhs::bvh2::Bvh2;
use obvhs::cwbvh::bvh2_to_cwbvh::bvh2_to_cwbvh;
use obvhs::cwbvh::CwBvh;
use obvhs::ploc::PlocBuilder;
use rayorder_core::bvh::{
    cwbvh_plane, cwbvh_step, validate_cwbvh, BvhLayoutError, BvhRef, BvhTriangle, CwbvhChild, CwbvhNode, Query,
    TraceResult, CWBVH_MAX_LEAF, CWBVH_Q_MAX, CWBVH_STACK_SIZE, CWBVH_WIDTH,
};
use std::time::Instant;

/// A CWBVH ready for upload: [`Cwbvh::nodes`] then [`Cwbvh::triangles`],
/// the two storage buffers of the wide trace passes.
#[derive(Clone, Debug)]
pub struct Cwbvh {
    nodes: Vec<CwbvhNode>,
    triangles: Vec<BvhTriangle>,
    stats: BvhStats,
}

impl Cwbvh {
    /// Builds the CWBVH of triangles given by their corners with the chosen
    /// builder (PLOC falls back to the object-median split when its tree is
    /// deeper than [`CWBVH_STACK_SIZE`]); triangle `i` is reported as `prim = i`.
    /// The same errors as [`crate::Bvh::build_from_positions`].
    pub fn build_from_positions(positions: &[[Vec3; 3]], builder: Builder) -> Result<Cwbvh, AccelError> {
        let start = Instant::now();
        check_positions(positions)?;
        let (tree, builder, fell_back) = match builder {
            // A PLOC tree that is too deep, or that obvhs cannot convert,
            // falls back to the balanced median tree.
            Builder::Ploc => match build_ploc_cwbvh(positions).and_then(|c| flatten(&c, positions)) {
                Ok(tree) => (tree, Builder::Ploc, false),
                Err(_) => (flatten(&median_cwbvh(positions)?, positions)?, Builder::Median, true),
            },
            Builder::Median => (flatten(&median_cwbvh(positions)?, positions)?, Builder::Median, false),
        };
        let (nodes, triangles) = tree;
        let shape = validate_cwbvh(&nodes, &triangles)?;
        let stats = BvhStats::measured(
            BvhRef::Cwbvh { nodes: &nodes, triangles: &triangles },
            shape,
            builder,
            fell_back,
            start,
        );
        Ok(Cwbvh { nodes, triangles, stats })
    }

    /// The node buffer; the root is node 0.
    pub fn nodes(&self) -> &[CwbvhNode] {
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

    /// Both buffers, borrowed.
    pub fn view(&self) -> BvhRef<'_> {
        BvhRef::Cwbvh { nodes: &self.nodes, triangles: &self.triangles }
    }

    /// Traces `query` ([`rayorder_core::bvh::traverse_cwbvh`]).
    pub fn traverse(&self, query: &Query) -> TraceResult {
        self.view().traverse(query)
    }
}

/// obvhs's CWBVH build ([`crate::build_params`], which its builder clamps
/// to leaves of at most three triangles), on [`scaled`] positions.
fn build_ploc_cwbvh(positions: &[[Vec3; 3]]) -> Result<CwBvh, AccelError> {
    let tris = obvhs_triangles(&scaled(positions));
    // obvhs's `build_cwbvh_from_tris` without its debug-build validation
    // (which asserts a depth below 32 rather than report it; `flatten`
    // checks the depth and the caller falls back).
    let params = build_params();
    guarded(|| {
        let mut bvh2 = PlocBuilder::with_capacity(tris.len()).build(
            params.ploc_search_distance,
            &tris,
            (0..tris.len() as u32).collect::<Vec<_>>(),
            params.sort_precision,
            params.search_depth_threshold,
        );
        ReinsertionOptimizer::default().run(&mut bvh2, params.reinsertion_batch_ratio, None);
        bvh2_to_cwbvh(&bvh2, params.max_prims_per_leaf.clamp(1, CWBVH_MAX_LEAF), true, false)
    })
}

/// The object-median tree (leaves of one triangle, boxes refitted) converted
/// to a CWBVH by obvhs, on [`scaled`] positions.
fn median_cwbvh(positions: &[[Vec3; 3]]) -> Result<CwBvh, AccelError> {
    let scaled = scaled(positions);
    let mut bvh2: Bvh2 = build_median_with_leaf(&scaled, 1);
    refit(&mut bvh2, &scaled);
    guarded(|| bvh2_to_cwbvh(&bvh2, CWBVH_MAX_LEAF, true, false))
}

/// The positions times a power of two that brings the largest coordinate
/// magnitude into `[1, 2)`: exact (up to underflow of coordinates far
/// below the largest), and the tree obvhs builds depends only on ratios.
/// obvhs's BVH8 conversion computes SAH costs from f32 surface areas,
/// which overflow to infinity for scenes past about 1e19 (every cost ties
/// at infinity and the conversion fails) and vanish for tiny ones; the
/// topology is built on the scaled copy and flattened with the originals.
fn scaled(positions: &[[Vec3; 3]]) -> Vec<[Vec3; 3]> {
    let largest = positions.iter().flatten().fold(0.0f32, |m, v| m.max(v.abs().max_element()));
    if !(largest > 0.0 && largest.is_finite()) {
        return positions.to_vec();
    }
    let exponent = largest.log2().floor() as i32;
    // 2^-exponent in two steps, each a normal power of two.
    let half = exponent / 2;
    let (a, b) = (2f32.powi(-half), 2f32.powi(half - exponent));
    positions.iter().map(|t| t.map(|v| v * a * b)).collect()
}

/// Runs an obvhs conversion, turning a panic (an assertion on input it
/// does not handle) into an error, so that the caller can fall back.
fn guarded(build: impl FnOnce() -> CwBvh) -> Result<CwBvh, AccelError> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(build))
        .map_err(|_| AccelError::Layout(BvhLayoutError::NoNodes))
}

/// Fills the boxes of a `Bvh2` whose children follow their parents.
fn refit(bvh2: &mut Bvh2, positions: &[[Vec3; 3]]) {
    for i in (0..bvh2.nodes.len()).rev() {
        let node = bvh2.nodes[i];
        let mut aabb = Aabb::empty();
        if node.is_leaf() {
            for k in node.first_index..node.first_index + node.prim_count {
                let prim = bvh2.primitive_indices[k as usize] as usize;
                for v in positions[prim] {
                    aabb.extend(Vec3A::from(v));
                }
            }
        } else {
            let a = bvh2.nodes[node.first_index as usize].aabb;
            let b = bvh2.nodes[node.first_index as usize + 1].aabb;
            aabb = a.union(&b);
        }
        bvh2.nodes[i].aabb = aabb;
    }
}

/// obvhs's CWBVH as [`CwbvhNode`]s (its records byte for byte, boxes
/// requantized by [`quantize`]) and the triangles in leaf order. Fails on
/// a malformed tree or one deeper than [`CWBVH_STACK_SIZE`].
fn flatten(cwbvh: &CwBvh, positions: &[[Vec3; 3]]) -> Result<(Vec<CwbvhNode>, Vec<BvhTriangle>), AccelError> {
    let malformed = || AccelError::Layout(BvhLayoutError::NoNodes);
    if cwbvh.nodes.is_empty() || cwbvh.primitive_indices.len() != positions.len() {
        return Err(malformed());
    }
    let mut nodes: Vec<CwbvhNode> = bytemuck::cast_slice(&cwbvh.nodes).to_vec();
    let mut triangles = Vec::with_capacity(positions.len());
    for &prim in &cwbvh.primitive_indices {
        let [a, b, c] = *positions.get(prim as usize).ok_or_else(malformed)?;
        triangles.push(BvhTriangle::new(a, b, c, prim));
    }
    // Preorder with depths (validating the indices on the way), so that a
    // reverse sweep meets every child before its parent.
    let mut order: Vec<u32> = Vec::with_capacity(nodes.len());
    let mut stack = vec![(0u32, 1usize)];
    while let Some((index, depth)) = stack.pop() {
        if depth > CWBVH_STACK_SIZE {
            return Err(AccelError::TooDeep { limit: CWBVH_STACK_SIZE });
        }
        if order.len() >= nodes.len() {
            return Err(malformed());
        }
        order.push(index);
        let node = nodes.get(index as usize).ok_or_else(malformed)?;
        for i in 0..CWBVH_WIDTH {
            match node.child(i) {
                CwbvhChild::Inner(child) if (child as usize) < nodes.len() && child != 0 => {
                    stack.push((child, depth + 1))
                }
                CwbvhChild::Inner(_) => return Err(malformed()),
                CwbvhChild::Leaf { first, count } if (first + count) as usize > triangles.len() => {
                    return Err(malformed())
                }
                _ => {}
            }
        }
    }
    let mut exact = vec![(Vec3::INFINITY, Vec3::NEG_INFINITY); nodes.len()];
    for &index in order.iter().rev() {
        let node = nodes[index as usize];
        let mut boxes = [None; CWBVH_WIDTH];
        for (i, slot) in boxes.iter_mut().enumerate() {
            *slot = match node.child(i) {
                CwbvhChild::Empty => None,
                CwbvhChild::Inner(child) => Some(exact[child as usize]),
                CwbvhChild::Leaf { first, count } => {
                    let mut b = (Vec3::INFINITY, Vec3::NEG_INFINITY);
                    for t in &triangles[first as usize..(first + count) as usize] {
                        for v in t.vertices() {
                            b = (b.0.min(v), b.1.max(v));
                        }
                    }
                    Some(b)
                }
            };
        }
        let union =
            boxes.iter().flatten().fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |u, b| (u.0.min(b.0), u.1.max(b.1)));
        exact[index as usize] = union;
        quantize(&mut nodes[index as usize], &boxes);
    }
    Ok((nodes, triangles))
}

/// The grid step exponent of one axis: the smallest biased exponent `e >=
/// 1` whose 255 steps from `p` reach `hi` in f32 (`cwbvh_plane`).
fn axis_exponent(p: f32, hi: f32) -> u8 {
    let need = (hi as f64 - p as f64) / CWBVH_Q_MAX as f64;
    let mut e: i32 = if need > 0.0 { (need.log2().ceil() as i32 + 127).clamp(1, 254) } else { 1 };
    while e < 254 && cwbvh_plane(p, cwbvh_step(e as u8), CWBVH_Q_MAX as u8) < hi {
        e += 1;
    }
    while e > 1 && cwbvh_plane(p, cwbvh_step(e as u8 - 1), CWBVH_Q_MAX as u8) >= hi {
        e -= 1;
    }
    e as u8
}

/// The largest `q` with `plane(q) <= lo` (`outward = false`) or the
/// smallest with `plane(q) >= hi` (`outward = true`), `q` in `0..=255`.
fn quantize_plane(p: f32, step: f32, x: f32, round_up: bool) -> u8 {
    let plane = |q: u32| cwbvh_plane(p, step, q as u8);
    let estimate = (x as f64 - p as f64) / step as f64;
    let mut q = if round_up { estimate.ceil() } else { estimate.floor() }.clamp(0.0, CWBVH_Q_MAX as f64) as u32;
    if round_up {
        while q < CWBVH_Q_MAX && plane(q) < x {
            q += 1;
        }
        while q > 0 && plane(q - 1) >= x {
            q -= 1;
        }
    } else {
        while q > 0 && plane(q) > x {
            q -= 1;
        }
        while q < CWBVH_Q_MAX && plane(q + 1) <= x {
            q += 1;
        }
    }
    q as u8
}

/// Sets `node`'s grid (origin = the union's minimum, per-axis exponents)
/// and the quantized planes of its non-empty slots from their exact
/// boxes, rounded outward; empty slots get all-zero planes (their
/// `child_meta` of 0 keeps them out of every hit mask).
fn quantize(node: &mut CwbvhNode, boxes: &[Option<(Vec3, Vec3)>; CWBVH_WIDTH]) {
    let mut lo = Vec3::INFINITY;
    let mut hi = Vec3::NEG_INFINITY;
    for (blo, bhi) in boxes.iter().flatten() {
        lo = lo.min(*blo);
        hi = hi.max(*bhi);
    }
    if lo.x > hi.x {
        // No children (never produced by a builder); a zero box.
        lo = Vec3::ZERO;
        hi = Vec3::ZERO;
    }
    node.p = [lo.x.to_bits(), lo.y.to_bits(), lo.z.to_bits()];
    node.e = [axis_exponent(lo.x, hi.x), axis_exponent(lo.y, hi.y), axis_exponent(lo.z, hi.z)];
    let steps = node.steps();
    for (i, b) in boxes.iter().enumerate() {
        let Some((blo, bhi)) = b else {
            node.q_lo_x[i] = 0;
            node.q_hi_x[i] = 0;
            node.q_lo_y[i] = 0;
            node.q_hi_y[i] = 0;
            node.q_lo_z[i] = 0;
            node.q_hi_z[i] = 0;
            continue;
        };
        node.q_lo_x[i] = quantize_plane(lo.x, steps.x, blo.x, false);
        node.q_hi_x[i] = quantize_plane(lo.x, steps.x, bhi.x, true);
        node.q_lo_y[i] = quantize_plane(lo.y, steps.y, blo.y, false);
        node.q_hi_y[i] = quantize_plane(lo.y, steps.y, bhi.y, true);
        node.q_lo_z[i] = quantize_plane(lo.z, steps.z, blo.z, false);
        node.q_hi_z[i] = quantize_plane(lo.z, steps.z, bhi.z, true);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn planes_round_outward() {
        for &(p, lo, hi) in &[(0.0f32, 0.1f32, 0.3f32), (-1e6, -5.0, 1e5), (1e-3, 1.1e-3, 2e-3), (3.0, 3.0, 3.0)] {
            let e = axis_exponent(p, hi);
            let s = cwbvh_step(e);
            let ql = quantize_plane(p, s, lo, false);
            let qh = quantize_plane(p, s, hi, true);
            assert!(cwbvh_plane(p, s, ql) <= lo, "{p} {lo}");
            assert!(cwbvh_plane(p, s, qh) >= hi, "{p} {hi}");
        }
    }
}

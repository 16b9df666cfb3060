//! [`traverse_cwbvh`], the CPU twin of `bvh_traverse` in
//! `shaders/shared/cwbvh.wgsl` (the loop `closest_hit.wgsl` and
//! `any_hit.wgsl` run when the scene's layout is the CWBVH): the same
//! [`Query`], the same [`TraceResult`] and, step for step, the same loop,
//! so that the GPU gives the same bits and, counted, the same node count.
//!
//! The traversal is Ylitie et al.'s (HPG 2017, section 4), as obvhs's
//! `traverse!` macro runs it: a *node group* `(child_base, mask)` holds the
//! hit inner children of one node in mask bits 24..31, at bit
//! `24 + (slot ^ octant)`, so that taking the highest bit first visits the
//! children in the order the builder arranged for the ray's octant (near
//! to far); a *triangle group* `(prim_base, mask)` holds the hit leaf
//! triangles in bits 0..23. The stack holds compressed node groups, one per
//! level at most.

use super::cwbvh::{CwbvhNode, CWBVH_STACK_SIZE, CWBVH_WIDTH};
use super::intersect::{ray_box, SlabRay, WatertightRay, BOUND_PAD};
use super::layout::BvhTriangle;
use super::traverse::{closer, run_query, Query, TraceResult, TraversalCounts, Walk};
use crate::layout::PrimaryHit;
use glam::Vec3;

/// The octant code of the traversal order, from the slab ray's per-axis
/// sign (`inv_dir`'s sign bit, so `-0` counts as negative, as the box
/// test's near plane does): 4, 2, 1 for a non-negative x, y, z. This is
/// obvhs's `oct_inv4` (one byte of it); it only orders children, it never
/// decides a hit.
#[inline(always)]
pub fn cwbvh_octant(ray: &SlabRay) -> u32 {
    (if ray.negative[0] { 0 } else { 4 })
        | (if ray.negative[1] { 0 } else { 2 })
        | (if ray.negative[2] { 0 } else { 1 })
}

/// The hit mask of `node` for the interval `[0, bound]` (obvhs's
/// `intersect_ray`): for each non-empty slot whose dequantized box the
/// Ize-robust slab test enters, an inner child sets bit
/// `24 + (slot ^ octant)` and a leaf its triangles' bits
/// `offset .. offset + count`.
#[inline(always)]
pub fn cwbvh_node_hits(node: &CwbvhNode, ray: &SlabRay, octant: u32, bound: f32) -> u32 {
    let mut mask = 0u32;
    for i in 0..CWBVH_WIDTH {
        let meta = node.child_meta[i] as u32;
        if meta == 0 {
            continue;
        }
        let (lo, hi) = node.child_box(i);
        if ray_box(lo, hi, ray, 0.0, bound).is_none() {
            continue;
        }
        if node.imask & (1 << i) != 0 {
            mask |= 1 << (24 + (i as u32 ^ octant));
        } else {
            // Unary count (1, 3 or 7) shifted to the leaf's offset.
            mask |= (meta >> 5) << (meta & 0x1f);
        }
    }
    mask
}

/// Traces `query` through the CWBVH `nodes`, `triangles` (the CPU twin of
/// the wide trace passes; module docs). Same contract as
/// [`super::traverse`]: closest hit over `(0, inf)` with a tie in `t`
/// broken by the lower scene triangle index (render contract section 2),
/// or the first hit found in `(0, t_max]`; a non-finite ray, an empty
/// interval or an empty `nodes` is a miss. Panics if the layout indexes out
/// of range or is deeper than [`CWBVH_STACK_SIZE`] (see
/// [`super::validate_cwbvh`]).
pub fn traverse_cwbvh(nodes: &[CwbvhNode], triangles: &[BvhTriangle], query: &Query) -> TraceResult {
    run_query(&CwbvhWalk(nodes, triangles), query)
}

/// The wide layout's buffers, for [`run_query`].
struct CwbvhWalk<'a>(&'a [CwbvhNode], &'a [BvhTriangle]);

impl Walk for CwbvhWalk<'_> {
    #[inline(always)]
    fn walk<const ANY: bool, const WT: bool, const COUNT: bool>(
        &self,
        origin: Vec3,
        dir: Vec3,
        t_max: f32,
        counts: &mut TraversalCounts,
    ) -> PrimaryHit {
        walk::<ANY, WT, COUNT>(self.0, self.1, origin, dir, t_max, counts)
    }
}

/// The loop of [`traverse_cwbvh`] ([`Walk`]).
#[inline(always)]
fn walk<const ANY: bool, const WT: bool, const COUNT: bool>(
    nodes: &[CwbvhNode],
    triangles: &[BvhTriangle],
    origin: Vec3,
    dir: Vec3,
    t_max: f32,
    counts: &mut TraversalCounts,
) -> PrimaryHit {
    let mut best = PrimaryHit::NONE;
    if nodes.is_empty() || !origin.is_finite() || !dir.is_finite() {
        return best;
    }
    if ANY {
        if t_max.is_nan() || t_max <= 0.0 {
            return best;
        }
    } else {
        best.t = t_max;
    }
    // The end of the interval boxes are tested against: the best t so far
    // (closest) or t_max (any), widened by BOUND_PAD.
    let mut bound = t_max * BOUND_PAD;
    let ray = SlabRay::new(origin, dir);
    let wt_ray = WatertightRay::new(origin, dir);
    let octant = cwbvh_octant(&ray);
    let mut stack = [[0u32; 2]; CWBVH_STACK_SIZE];
    let mut sp = 0usize;
    // The root as a group of one: base 0, bit 31 (whose slot, 7 ^ octant,
    // has no inner slots below it in the empty imask, so index 0).
    let mut group = [0u32, 0x8000_0000];
    loop {
        // Visit the next node of the group (highest bit first).
        let bit = 31 - group[1].leading_zeros();
        let hits_imask = group[1];
        group[1] &= !(1u32 << bit);
        if group[1] & 0xff00_0000 != 0 {
            stack[sp] = group;
            sp += 1;
        }
        let slot = (bit - 24) ^ octant;
        let below = (hits_imask & !(u32::MAX << slot)).count_ones();
        let node = &nodes[(group[0] + below) as usize];
        if COUNT {
            counts.node_visits += 1;
        }
        let mask = cwbvh_node_hits(node, &ray, octant, bound);
        group = [node.child_base, (mask & 0xff00_0000) | node.imask as u32];
        let mut tri_mask = mask & 0x00ff_ffff;
        while tri_mask != 0 {
            let b = 31 - tri_mask.leading_zeros();
            tri_mask &= !(1u32 << b);
            let tri = &triangles[(node.prim_base + b) as usize];
            if COUNT {
                counts.triangle_tests += 1;
            }
            let hit = if WT { tri.intersect_watertight(&wt_ray) } else { tri.intersect(origin, dir) };
            if let Some((t, u, v)) = hit {
                if ANY {
                    if t > 0.0 && t <= t_max {
                        return PrimaryHit { t, u, v, prim: tri.prim };
                    }
                } else if closer(t, tri.prim, &best, t_max) {
                    best = PrimaryHit { t, u, v, prim: tri.prim };
                    bound = t * BOUND_PAD;
                }
            }
        }
        if group[1] & 0xff00_0000 == 0 {
            if sp == 0 {
                break;
            }
            sp -= 1;
            group = stack[sp];
        }
    }
    best
}

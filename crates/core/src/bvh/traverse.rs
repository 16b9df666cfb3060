//! The one BVH traversal, [`traverse`], the CPU twin of the loop in
//! `shaders/shared/bvh.wgsl` that `shaders/closest_hit.wgsl` and
//! `shaders/any_hit.wgsl` run over the buffers `nodes` then `triangles`
//! (their binding order). A [`Query`] says which hit it looks for (closest,
//! spec section 2, or any inside `(0, t_max]`, spec section 4), whether the
//! work is counted (paper section 4: the traversal work a ray order saves)
//! and which [`Intersector`] tests the triangles.

use super::intersect::{ray_box, SlabRay, WatertightRay, BOUND_PAD};
use super::layout::{BvhNode, BvhTriangle, STACK_SIZE};
use crate::layout::PrimaryHit;
use crate::settings::Intersector;
use glam::Vec3;

/// Work done by one traversal, for comparing ray orders (paper section 4):
/// node fetches (each tests two boxes) and ray-triangle tests.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct TraversalCounts {
    /// Nodes fetched (each fetch tests both child boxes).
    pub node_visits: u32,
    /// Ray-triangle intersection tests.
    pub triangle_tests: u32,
}

impl std::ops::AddAssign for TraversalCounts {
    fn add_assign(&mut self, rhs: Self) {
        self.node_visits += rhs.node_visits;
        self.triangle_tests += rhs.triangle_tests;
    }
}

/// Which hit a [`Query`] looks for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum HitKind {
    /// The closest hit over `t in (0, inf)`, both faces, no culling (spec
    /// section 2). Among triangles at the very same `t`, the one with the
    /// lower scene index wins (render contract section 2), whatever the
    /// layout and the traversal order.
    Closest,
    /// Any hit, either face, for some `t in (0, t_max]` (spec section 4);
    /// the traversal stops at the first one. An empty interval (`t_max <=
    /// 0` or NaN, e.g. the `t_max = 0` of a sample below the surface) hits
    /// nothing: counting such a sample as occluded is the caller's job.
    Any {
        /// End of the closed interval `(0, t_max]`.
        t_max: f32,
    },
}

/// What [`traverse`] traces: the ray `origin + t dir` (`dir` need not be
/// unit length), the hit it looks for, whether it counts its work, and the
/// ray-triangle test.
///
/// Build one with [`Query::closest`] or [`Query::any`] (watertight, not
/// counted) and adjust it with [`Query::counted`] and
/// [`Query::with_intersector`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Query {
    /// Ray origin.
    pub origin: Vec3,
    /// Ray direction.
    pub dir: Vec3,
    /// Closest or any hit.
    pub kind: HitKind,
    /// Whether [`TraceResult::counts`] is filled in. An uncounted query runs
    /// a copy of the loop without the counters (a const generic), so it pays
    /// nothing for them.
    pub counted: bool,
    /// The ray-triangle test (the shader's `TraceParams.intersector`).
    pub intersector: Intersector,
}

impl Query {
    /// The closest hit of `origin + t dir` ([`HitKind::Closest`]), with the
    /// default [`Intersector`] (watertight), not counted.
    pub fn closest(origin: Vec3, dir: Vec3) -> Self {
        Query { origin, dir, kind: HitKind::Closest, counted: false, intersector: Intersector::default() }
    }

    /// Any hit of `origin + t dir` in `(0, t_max]` ([`HitKind::Any`]), with
    /// the default [`Intersector`] (watertight), not counted.
    pub fn any(origin: Vec3, dir: Vec3, t_max: f32) -> Self {
        Query { origin, dir, kind: HitKind::Any { t_max }, counted: false, intersector: Intersector::default() }
    }

    /// This query, counting its work into [`TraceResult::counts`].
    pub fn counted(self) -> Self {
        Query { counted: true, ..self }
    }

    /// This query with the given [`Intersector`].
    pub fn with_intersector(self, intersector: Intersector) -> Self {
        Query { intersector, ..self }
    }
}

/// What [`traverse`] found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TraceResult {
    /// The hit's `t`, barycentrics and the triangle's *original* index, or
    /// [`PrimaryHit::NONE`]. For [`HitKind::Closest`] the closest hit; for
    /// [`HitKind::Any`] the first hit found in `(0, t_max]`, which depends
    /// on the traversal order and is not necessarily the closest.
    pub hit: PrimaryHit,
    /// The work done when the query was [`Query::counted`]; all zero
    /// otherwise.
    pub counts: TraversalCounts,
}

impl TraceResult {
    /// Whether something was hit (for [`HitKind::Any`]: the ray is occluded).
    pub fn is_hit(&self) -> bool {
        self.hit.is_hit()
    }
}

/// Traces `query` through the layout `nodes`, `triangles` (the CPU twin of
/// the trace passes; module docs).
///
/// Per node: test both child boxes against `[0, t_best]` (closest hit) or
/// `[0, t_max]` (any hit) with the Ize-robust slab test [`ray_box`]; visit
/// the hit children near first (by entry distance, child 0 on a tie); a
/// leaf child is intersected at once, an inner one is descended into, the
/// far one pushed when both are inner. After a near leaf shortened
/// `t_best`, the far child is culled if it starts beyond it. Any hit stops
/// at the first hit in `(0, t_max]`.
///
/// `nodes` and `triangles` must form a valid layout (see
/// [`super::validate`]); an empty `nodes` is a miss, and so is a ray with a
/// non-finite component. Panics if the layout indexes out of range or is
/// deeper than [`STACK_SIZE`].
pub fn traverse(nodes: &[BvhNode], triangles: &[BvhTriangle], query: &Query) -> TraceResult {
    run_query(&Bvh2Walk(nodes, triangles), query)
}

/// A layout's traversal loop, monomorphised per (kind, intersector,
/// counted): `ANY` stops at the first hit in `(0, t_max]`, `WT` selects the
/// watertight test, `COUNT` keeps the counters (without it they are
/// compiled out).
pub(super) trait Walk {
    /// Traces `origin + t dir` over `(0, t_max]` (any) or `(0, t_max)` (closest).
    fn walk<const ANY: bool, const WT: bool, const COUNT: bool>(
        &self,
        origin: Vec3,
        dir: Vec3,
        t_max: f32,
        counts: &mut TraversalCounts,
    ) -> PrimaryHit;
}

/// Runs `query` with the loop of `layout` that matches it: one
/// monomorphised loop per (kind, intersector, counted), so that the
/// branches on them are resolved at compile time, as in the shader's
/// separate entries, and an uncounted loop has no counters.
pub(super) fn run_query<W: Walk>(layout: &W, query: &Query) -> TraceResult {
    let mut counts = TraversalCounts::default();
    let (any, t_max) = match query.kind {
        HitKind::Closest => (false, f32::INFINITY),
        HitKind::Any { t_max } => (true, t_max),
    };
    let wt = query.intersector == Intersector::Watertight;
    let (o, d, c) = (query.origin, query.dir, &mut counts);
    let hit = match (any, wt, query.counted) {
        (false, true, true) => layout.walk::<false, true, true>(o, d, t_max, c),
        (false, true, false) => layout.walk::<false, true, false>(o, d, t_max, c),
        (false, false, true) => layout.walk::<false, false, true>(o, d, t_max, c),
        (false, false, false) => layout.walk::<false, false, false>(o, d, t_max, c),
        (true, true, true) => layout.walk::<true, true, true>(o, d, t_max, c),
        (true, true, false) => layout.walk::<true, true, false>(o, d, t_max, c),
        (true, false, true) => layout.walk::<true, false, true>(o, d, t_max, c),
        (true, false, false) => layout.walk::<true, false, false>(o, d, t_max, c),
    };
    TraceResult { hit, counts }
}

/// Whether a closest-hit candidate at `t` (triangle `prim`) replaces `best`:
/// inside `(0, t_max)` and nearer, or as near with the lower scene index
/// (render contract section 2), so the hit does not depend on the layout
/// or the traversal order.
#[inline(always)]
pub(super) fn closer(t: f32, prim: u32, best: &PrimaryHit, t_max: f32) -> bool {
    t > 0.0 && t < t_max && (t < best.t || (t == best.t && prim < best.prim))
}

/// The binary layout's buffers, for [`run_query`].
struct Bvh2Walk<'a>(&'a [BvhNode], &'a [BvhTriangle]);

impl Walk for Bvh2Walk<'_> {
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

/// The stack-based loop of [`traverse`]. `ANY` stops at the first hit in
/// `(0, t_max]`; `WT` selects [`super::intersect_watertight`] over
/// [`super::intersect_triangle`]; `COUNT` updates `counts` (without it the
/// counters are compiled out).
#[inline(always)]
fn walk<const ANY: bool, const WT: bool, const COUNT: bool>(
    nodes: &[BvhNode],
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
    // The box interval's end: t_best for closest hit, t_max for any hit.
    // The end of the interval boxes are tested against: the best t so far
    // (closest) or t_max (any), widened by BOUND_PAD.
    let mut bound = t_max * BOUND_PAD;
    let ray = SlabRay::new(origin, dir);
    let wt_ray = WatertightRay::new(origin, dir);
    let mut stack = [0u32; STACK_SIZE];
    let mut sp = 0usize;
    let mut node_index = 0u32;
    loop {
        let node = &nodes[node_index as usize];
        if COUNT {
            counts.node_visits += 1;
        }
        let d0 = ray_box(Vec3::from_array(node.lo0), Vec3::from_array(node.hi0), &ray, 0.0, bound);
        let d1 = ray_box(Vec3::from_array(node.lo1), Vec3::from_array(node.hi1), &ray, 0.0, bound);
        // The entered children as (child, count, entry), near first (child 0 on a tie).
        let c0 = (node.child0, node.count0);
        let c1 = (node.child1, node.count1);
        let (ordered, n_entered) = match (d0, d1) {
            (Some(a), Some(b)) if b < a => ([(c1, b), (c0, a)], 2),
            (Some(a), Some(b)) => ([(c0, a), (c1, b)], 2),
            (Some(a), None) => ([(c0, a), (c1, a)], 1),
            (None, Some(b)) => ([(c1, b), (c0, b)], 1),
            (None, None) => ([(c0, 0.0), (c1, 0.0)], 0),
        };
        let mut next = [0u32; 2];
        let mut n_next = 0usize;
        for &((child, count), entry) in &ordered[..n_entered] {
            // Re-checks the far child after a near leaf shortened `bound`
            // (neither is NaN: `entry` starts from 0, `bound` from t_max).
            if entry > bound {
                continue;
            }
            if count > 0 {
                let first = child as usize;
                for tri in &triangles[first..first + count as usize] {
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
            } else {
                next[n_next] = child;
                n_next += 1;
            }
        }
        match n_next {
            0 => {
                if sp == 0 {
                    break;
                }
                sp -= 1;
                node_index = stack[sp];
            }
            1 => node_index = next[0],
            _ => {
                stack[sp] = next[1];
                sp += 1;
                node_index = next[0];
            }
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bvh::testing::{leaf_of, tri};
    use crate::bvh::{validate, BvhShape, BvhSlot};

    fn closest_hit(nodes: &[BvhNode], tris: &[BvhTriangle], origin: Vec3, dir: Vec3) -> PrimaryHit {
        traverse(nodes, tris, &Query::closest(origin, dir)).hit
    }

    fn any_hit(nodes: &[BvhNode], tris: &[BvhTriangle], origin: Vec3, dir: Vec3, t_max: f32) -> bool {
        traverse(nodes, tris, &Query::any(origin, dir, t_max)).is_hit()
    }

    /// Four triangles in a hand-built two-level layout, and a one-leaf root.
    #[test]
    fn bvh_traversal_hand_built() {
        let tris = vec![
            tri([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], 7),
            tri([0.0, 0.0, 1.0], [1.0, 0.0, 1.0], [0.0, 1.0, 1.0], 3),
            tri([5.0, 0.0, 0.0], [6.0, 0.0, 0.0], [5.0, 1.0, 0.0], 1),
            tri([5.0, 0.0, 2.0], [6.0, 0.0, 2.0], [5.0, 1.0, 2.0], 0),
        ];
        let a = leaf_of(&tris, 0, 2);
        let b = leaf_of(&tris, 2, 1);
        let c = leaf_of(&tris, 3, 1);
        let right = BvhNode::new(b, c);
        let right_slot = BvhSlot::inner(b.lo.min(c.lo), b.hi.max(c.hi), 1);
        let nodes = vec![BvhNode::new(a, right_slot), right];
        let shape = validate(&nodes, &tris).unwrap();
        assert_eq!(shape, BvhShape { nodes: 2, leaves: 3, leaf_triangles: 4, max_leaf_size: 2, max_depth: 2 });

        let down = -Vec3::Z;
        let h = closest_hit(&nodes, &tris, Vec3::new(0.25, 0.25, 5.0), down);
        assert_eq!((h.t, h.prim), (4.0, 3));
        let h = closest_hit(&nodes, &tris, Vec3::new(5.25, 0.25, 5.0), down);
        assert_eq!((h.t, h.prim), (3.0, 0));
        let h = closest_hit(&nodes, &tris, Vec3::new(5.25, 0.25, 1.0), down);
        assert_eq!((h.t, h.prim, h.u, h.v), (1.0, 1, 0.25, 0.25));
        assert_eq!(closest_hit(&nodes, &tris, Vec3::new(3.0, 0.25, 5.0), down), PrimaryHit::NONE);
        // Origin on a triangle: t = 0 is outside (0, inf).
        let h = closest_hit(&nodes, &tris, Vec3::new(0.25, 0.25, 1.0), down);
        assert_eq!((h.t, h.prim), (1.0, 7));

        // Any hit: (0, t_max] is closed at t_max.
        let o = Vec3::new(0.25, 0.25, 5.0);
        assert!(any_hit(&nodes, &tris, o, down, 4.0));
        assert!(!any_hit(&nodes, &tris, o, down, 3.999_999_8));
        assert!(!any_hit(&nodes, &tris, o, down, 0.0));
        assert!(!any_hit(&nodes, &tris, o, down, f32::NAN));
        let r = traverse(&nodes, &tris, &Query::any(o, down, f32::INFINITY).counted());
        let (hit, counts) = (r.is_hit(), r.counts);
        assert!(hit);
        assert!(counts.node_visits >= 1 && counts.triangle_tests >= 1);
        let counts = traverse(&nodes, &tris, &Query::closest(Vec3::new(3.0, 0.25, 5.0), down).counted()).counts;
        assert_eq!(counts, TraversalCounts { node_visits: 1, triangle_tests: 0 });

        // One leaf at the root, the other slot empty.
        let one = vec![tris[0]];
        let nodes = vec![BvhNode::new(leaf_of(&one, 0, 1), BvhSlot::EMPTY)];
        assert_eq!(validate(&nodes, &one).unwrap().max_depth, 1);
        let h = closest_hit(&nodes, &one, Vec3::new(0.25, 0.25, -1.0), Vec3::new(0.0, -0.0, 1.0));
        assert_eq!((h.t, h.prim), (1.0, 7));
        assert!(!closest_hit(&nodes, &one, Vec3::new(0.25, 0.25, -1.0), Vec3::new(0.0, -0.0, -1.0)).is_hit());
        // Non-finite rays miss.
        assert!(!closest_hit(&nodes, &one, Vec3::splat(f32::NAN), Vec3::Z).is_hit());
        assert!(!any_hit(&nodes, &one, Vec3::ZERO, Vec3::new(f32::INFINITY, 0.0, 0.0), 1.0));
        // A zero direction hits nothing (det = 0) and terminates.
        assert!(!closest_hit(&nodes, &one, Vec3::new(0.25, 0.25, 0.0), Vec3::ZERO).is_hit());
        assert!(!any_hit(&nodes, &one, Vec3::new(0.25, 0.25, 0.0), Vec3::ZERO, 1.0));
        // No nodes: a miss.
        assert!(!closest_hit(&[], &[], Vec3::ZERO, Vec3::Z).is_hit());
    }

    /// Counting and the intersector change nothing but the counts: the same
    /// hit, bit for bit, counted or not; an uncounted query reports zeros.
    #[test]
    fn bvh_traversal_query_variants_agree() {
        let tris = vec![
            tri([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], 7),
            tri([0.0, 0.0, 1.0], [1.0, 0.0, 1.0], [0.0, 1.0, 1.0], 3),
        ];
        let nodes = vec![BvhNode::new(leaf_of(&tris, 0, 1), leaf_of(&tris, 1, 1))];
        for intersector in Intersector::ALL {
            for q in [
                Query::closest(Vec3::new(0.25, 0.25, 5.0), -Vec3::Z),
                Query::any(Vec3::new(0.25, 0.25, 5.0), -Vec3::Z, 4.5),
                Query::any(Vec3::new(0.25, 0.25, 5.0), -Vec3::Z, 1.0),
            ] {
                let q = q.with_intersector(intersector);
                let plain = traverse(&nodes, &tris, &q);
                let counted = traverse(&nodes, &tris, &q.counted());
                assert_eq!(plain.counts, TraversalCounts::default());
                assert_eq!(plain.hit.t.to_bits(), counted.hit.t.to_bits());
                assert_eq!(
                    (plain.hit.u.to_bits(), plain.hit.v.to_bits()),
                    (counted.hit.u.to_bits(), counted.hit.v.to_bits())
                );
                assert_eq!(plain.hit.prim, counted.hit.prim);
                assert!(counted.counts.node_visits >= 1);
            }
        }
    }
}

//! How well an order groups AO rays for lockstep (SIMD) traversal: the
//! measure behind "how well each key orders the rays" of the key-precision
//! study (issue 4; paper section 3: coherent rays visit the same nodes).
//!
//! A GPU runs a subgroup of `lanes` consecutive rays of the traced order in
//! lockstep: the group takes as many traversal steps as its slowest lane
//! (one step = one node fetch of the BVH2 loop of [`crate::bvh::traverse`]
//! for a counted any-hit [`crate::bvh::Query`], the same loop the WGSL
//! `any_hit` pass runs), and a lane whose ray has finished idles. So for a group with
//! per-ray steps `s_i`, the share of active lanes is `sum s_i / (lanes *
//! max s_i)`. This model is exact for that loop when the subgroup is the
//! unit of scheduling (lavapipe: 8 lanes; NVIDIA: 32), and it is measured
//! here on the CPU twin, so it needs no subgroup support from the device.
//! Slots with `t_max = 0` (samples below the surface) take 0 steps but
//! still occupy a lane, as they do on the GPU.

use crate::bvh::{BvhRef, Query};
use crate::layout::AoRay;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Lockstep statistics of a ray order (see the module docs).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct LockstepStats {
    /// Lanes per subgroup of the model.
    pub lanes: u32,
    /// Ray slots traced (cast or not).
    pub slots: u64,
    /// Rays cast (`t_max > 0`).
    pub rays_cast: u64,
    /// Mean BVH nodes fetched per cast ray (order-independent: a check).
    pub nodes_per_ray: f64,
    /// Mean triangle tests per cast ray.
    pub triangle_tests_per_ray: f64,
    /// Mean share of active lanes per lockstep traversal step:
    /// `sum of steps / sum over groups of lanes * max steps`, in `[0, 1]`.
    pub active_lane_share: f64,
    /// Lockstep steps per cast ray: `sum over groups of lanes * max steps`
    /// over the rays cast (what the device pays per ray, idle lanes included).
    pub lockstep_nodes_per_ray: f64,
}

/// [`LockstepStats`] of tracing `rays` in the given order with subgroups of
/// `lanes` consecutive rays, for each entry of `lanes` (clamped to at
/// least 1). The rays are traversed once; the groupings reuse the counts.
pub fn lockstep_stats(bvh: BvhRef<'_>, rays: &[AoRay], lanes: &[u32]) -> Vec<LockstepStats> {
    // Per slot: nodes fetched (0 for a slot that casts no ray) and triangle tests.
    let counts: Vec<(u32, u32)> = rays
        .par_iter()
        .map(|r| {
            if !r.is_cast() {
                return (0, 0);
            }
            let c = bvh.traverse(&Query::any(r.origin(), r.dir(), r.t_max).counted()).counts;
            (c.node_visits, c.triangle_tests)
        })
        .collect();
    let cast = rays.iter().filter(|r| r.is_cast()).count() as u64;
    let steps: u64 = counts.iter().map(|c| c.0 as u64).sum();
    let tests: u64 = counts.iter().map(|c| c.1 as u64).sum();
    let per_ray = |x: u64| if cast == 0 { 0.0 } else { x as f64 / cast as f64 };
    lanes
        .iter()
        .map(|&lanes| {
            let lanes = lanes.max(1);
            let lockstep: u64 = counts
                .chunks(lanes as usize)
                .map(|g| g.iter().map(|c| c.0 as u64).max().unwrap_or(0) * lanes as u64)
                .sum();
            LockstepStats {
                lanes,
                slots: rays.len() as u64,
                rays_cast: cast,
                nodes_per_ray: per_ray(steps),
                triangle_tests_per_ray: per_ray(tests),
                active_lane_share: if lockstep == 0 { 1.0 } else { steps as f64 / lockstep as f64 },
                lockstep_nodes_per_ray: per_ray(lockstep),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bvh::{BvhNode, BvhTriangle};
    use glam::Vec3;

    fn one_box() -> (Vec<BvhNode>, Vec<BvhTriangle>) {
        use crate::bvh::BvhSlot;
        let tri = BvhTriangle::new(Vec3::new(-1.0, -1.0, 1.0), Vec3::new(1.0, -1.0, 1.0), Vec3::new(0.0, 1.0, 1.0), 0);
        let slot = BvhSlot::leaf(Vec3::new(-1.0, -1.0, 1.0), Vec3::new(1.0, 1.0, 1.0), 0, 1);
        (vec![BvhNode::new(slot, BvhSlot::EMPTY)], vec![tri])
    }

    #[test]
    fn identical_rays_keep_every_lane_busy_and_missing_slots_idle() {
        let (nodes, tris) = one_box();
        let ray = AoRay { origin: [0.0; 3], t_max: 5.0, dir: [0.0, 0.0, 1.0], hit: 0 };
        let stats = lockstep_stats(BvhRef::Bvh2 { nodes: &nodes, triangles: &tris }, &[ray; 16], &[8])[0];
        assert_eq!(stats.rays_cast, 16);
        assert_eq!(stats.active_lane_share, 1.0);
        assert_eq!(stats.nodes_per_ray, 1.0);
        // Half of each group not cast: half of the lanes idle.
        let mut mixed = vec![ray; 16];
        for r in mixed.iter_mut().skip(4).take(4) {
            r.t_max = 0.0;
        }
        for r in mixed.iter_mut().skip(12) {
            r.t_max = 0.0;
        }
        let stats = lockstep_stats(BvhRef::Bvh2 { nodes: &nodes, triangles: &tris }, &mixed, &[8, 16]);
        assert_eq!(stats[0].active_lane_share, stats[1].active_lane_share);
        let stats = stats[0];
        assert_eq!(stats.rays_cast, 8);
        assert_eq!(stats.active_lane_share, 0.5);
        assert_eq!(stats.lockstep_nodes_per_ray, 2.0);
    }
}

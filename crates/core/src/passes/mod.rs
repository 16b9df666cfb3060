//! CPU twins of the frame's GPU passes (paper Figure 5: primary rays,
//! closest hit, AO ray generation, reordering, AO traversal, shading).
//!
//! Each function has the name of its WGSL pass under `shaders/` and takes
//! its inputs in binding order, outputs last. The twins are
//! data-parallel with rayon so that the CPU reference renderer built from
//! them renders a 1024 x 1024 x 16 frame in seconds; their results do not
//! depend on the thread count.
//!
//! The passes of the effects a scene may call for (`docs/spec-extensions.md`)
//! are here too: [`shadow_rays`] (traced by [`any_hit`]), [`texture_fetch`]
//! and [`shade_lit`]; which passes a frame runs is its
//! [`crate::schedule::Schedule`].
//!
//! A dynamic order's AO set runs the fused passes: [`hit_aabb`] (and, with
//! the quantile origin grid, [`origin_histogram`]) and the
//! `hit_keys_*` keys (the rays made in registers from the hit frame),
//! [`any_hit_sorted`] (the trace reading its rays through the permutation)
//! and [`ao_accumulate_sorted`]; see `crate::schedule`.
//!
//! The reordering passes (keys, scans, RLE, sorts, gather) are in
//! [`crate::keys`], [`crate::scan`], [`crate::rle`], [`crate::sort`],
//! [`crate::csd`] and [`crate::order`].
//!
//! One file per WGSL pass (as `vello_shaders/src/cpu/` does), named after
//! it; each file's functions are re-exported here, so the paths
//! `rayorder_core::passes::NAME` do not depend on the file.

mod any_hit;
mod ao_accumulate;
mod ao_ray_gen;
mod closest_hit;
mod coherent_gen;
mod compact_hits;
mod gather_rays;
mod hit_aabb;
mod hit_keys;
mod hit_points;
mod origin_histogram;
mod primary_rays;
mod shade;
mod shade_lit;
mod shadow_rays;
mod texture_fetch;
mod tile_sort;

/// Items per rayon task: large enough to amortise scheduling.
const CHUNK: usize = 4096;

pub use any_hit::{any_hit, any_hit_sorted, any_hit_with, CAST, OCCLUDED};
pub use ao_accumulate::{ao_accumulate, ao_accumulate_sorted};
pub use ao_ray_gen::{ao_ray, ao_ray_gen, ao_ray_gen_k_major, ao_ray_gen_slots};
pub use closest_hit::{closest_hit, closest_hit_with};
pub use coherent_gen::coherent_gen;
pub use compact_hits::compact_hits;
pub use gather_rays::gather_rays;
pub use hit_aabb::{hit_aabb, hit_origin};
pub use hit_keys::{
    hit_keys_hash192, hit_keys_hash32, hit_keys_hash64, hit_keys_leaf32, hit_keys_leaf64, hit_keys_split32,
    hit_keys_zoo32, hit_keys_zoo64, LeafInputs,
};
pub use hit_points::hit_points;
pub use origin_histogram::origin_histogram;
pub use primary_rays::primary_rays;
pub use shade::{encode_rgb8, shade};
pub use shade_lit::shade_lit;
pub use shadow_rays::{shadow_gather, shadow_rays, shadow_scatter};
pub use texture_fetch::texture_fetch;
pub use tile_sort::{tile_sort, TILE_SORT_BINS, TILE_SORT_SHIFT, TILE_SORT_SLOTS};

/// Seeded inputs for the twins' own tests.
#[cfg(test)]
pub(crate) mod tests_support {
    use crate::layout::HitPoint;
    use glam::Vec3;

    /// `n` hit points from seed `seed` (splitmix64): positions near and
    /// far from the origin (both branches of the origin offset), unit
    /// normals, shading normals tilted off the geometric one.
    pub(crate) fn random_points(n: usize, seed: u64) -> Vec<HitPoint> {
        let mut state = seed;
        let mut next = move || {
            state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = state;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            z ^ (z >> 31)
        };
        let mut f = move || ((next() >> 40) as f32 / (1u64 << 24) as f32) * 2.0 - 1.0;
        (0..n)
            .map(|i| {
                let scale = if i % 4 == 0 { 0.05 } else { 100.0 };
                let position = Vec3::new(f(), f(), f()) * scale;
                let ng = Vec3::new(f(), f(), f() + 1e-3).normalize_or(Vec3::Z);
                let ns = (ng + Vec3::new(f(), f(), f()) * 0.5).normalize_or(ng);
                let ns = if ns.dot(ng) < 0.0 { -ns } else { ns };
                HitPoint {
                    position: position.to_array(),
                    pixel: (f().to_bits()) ^ i as u32,
                    geometric_normal: ng.to_array(),
                    material: 0,
                    shading_normal: ns.to_array(),
                    cos_view: 1.0,
                }
            })
            .collect()
    }
}

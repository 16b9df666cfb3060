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
//! [`crate::plan::PassPlan`].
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
mod compact_hits;
mod gather_rays;
mod hit_points;
mod primary_rays;
mod shade;
mod shade_lit;
mod shadow_rays;
mod texture_fetch;

/// Items per rayon task: large enough to amortise scheduling.
const CHUNK: usize = 4096;

pub use any_hit::{any_hit, any_hit_with};
pub use ao_accumulate::ao_accumulate;
pub use ao_ray_gen::{ao_ray, ao_ray_gen, ao_ray_gen_k_major, ao_ray_gen_slots};
pub use closest_hit::{closest_hit, closest_hit_with};
pub use compact_hits::compact_hits;
pub use gather_rays::gather_rays;
pub use hit_points::hit_points;
pub use primary_rays::primary_rays;
pub use shade::{encode_rgb8, shade};
pub use shade_lit::shade_lit;
pub use shadow_rays::{shadow_gather, shadow_rays, shadow_scatter};
pub use texture_fetch::texture_fetch;

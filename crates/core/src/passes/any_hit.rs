//! The CPU twin of `shaders/any_hit.wgsl`: AO any-hit traversal (spec section
//! 4), entry `linear`.
//!
//! Inputs are read in the shader's binding order, outputs last.

use super::CHUNK;
use crate::bvh::{BvhRef, Query};
use crate::layout::AoRay;
use crate::settings::Intersector;
use rayon::prelude::*;

/// `any_hit`: for each ray in the order given, whether anything is hit on
/// either face inside `(0, t_max]` (spec section 4). A ray with
/// `t_max = 0` is not traversed and reported occluded (it is a sample
/// below the surface, which counts as occluded). Uses the default
/// [`Intersector`] (watertight).
pub fn any_hit(bvh: BvhRef<'_>, rays: &[AoRay], occluded: &mut [u32]) {
    any_hit_with(bvh, rays, occluded, Intersector::default())
}

/// [`any_hit`] with the given [`Intersector`].
pub fn any_hit_with(bvh: BvhRef<'_>, rays: &[AoRay], occluded: &mut [u32], intersector: Intersector) {
    occluded.par_chunks_mut(CHUNK).zip(rays.par_chunks(CHUNK)).for_each(|(occ, rays)| {
        for (o, ray) in occ.iter_mut().zip(rays) {
            *o = if ray.is_cast() {
                let query = Query::any(ray.origin(), ray.dir(), ray.t_max).with_intersector(intersector);
                bvh.traverse(&query).is_hit() as u32
            } else {
                1
            };
        }
    });
}

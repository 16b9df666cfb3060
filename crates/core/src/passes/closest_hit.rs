//! The CPU twin of `shaders/closest_hit.wgsl`: the closest hit of the primary
//! rays (spec section 2).
//!
//! Inputs are read in the shader's binding order, outputs last.

use super::CHUNK;
use crate::bvh::{BvhRef, Query};
use crate::layout::{AoRay, PrimaryHit};
use crate::settings::Intersector;
use rayon::prelude::*;

/// `closest_hit`: the closest hit of each ray over `t in (0, inf)`, both
/// faces (spec section 2), with the default [`Intersector`] (watertight).
pub fn closest_hit(bvh: BvhRef<'_>, rays: &[AoRay], hits: &mut [PrimaryHit]) {
    closest_hit_with(bvh, rays, hits, Intersector::default())
}

/// [`closest_hit`] with the given [`Intersector`] (the shader's
/// `TraceParams.intersector`).
pub fn closest_hit_with(bvh: BvhRef<'_>, rays: &[AoRay], hits: &mut [PrimaryHit], intersector: Intersector) {
    hits.par_chunks_mut(CHUNK).zip(rays.par_chunks(CHUNK)).for_each(|(hits, rays)| {
        for (hit, ray) in hits.iter_mut().zip(rays) {
            *hit = bvh.traverse(&Query::closest(ray.origin(), ray.dir()).with_intersector(intersector)).hit;
        }
    });
}

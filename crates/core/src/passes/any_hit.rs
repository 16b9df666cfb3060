//! The CPU twin of `shaders/any_hit.wgsl`: AO any-hit traversal (spec section
//! 4), entries `linear` ([`any_hit`]) and `sorted` ([`any_hit_sorted`]).
//!
//! Inputs are read in the shader's binding order, outputs last.

use super::CHUNK;
use crate::bvh::{BvhRef, Query};
use crate::layout::{AoParams, AoRay, HitPoint};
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

/// Bit 0 of an [`any_hit_sorted`] code: the ray is occluded (or not cast).
pub const OCCLUDED: u32 = 1;
/// Bit 1 of an [`any_hit_sorted`] code: the ray was cast (`t_max > 0`; the
/// report's `ao_rays`).
pub const CAST: u32 = 2;

/// `any_hit` (entry `sorted`): the trace of a sorted batch reading its rays
/// through the permutation. Position `i` traces slot `perm[first + i]`
/// (hit `slot / N`, sample `slot % N`), whose ray it makes in registers
/// with [`ao_ray`](super::ao_ray) from the hit frame and the Halton table (the same
/// bits as `ao_ray_gen`; no gathered copy of the rays exists), and writes
/// `occluded[i]` = [`OCCLUDED`] if hit (or below the surface) plus
/// [`CAST`] if the ray was cast, so that `ao_accumulate`'s `sorted` entry
/// needs neither the ray nor its record (spec section 4). `occluded.len()`
/// positions are traced.
///
/// # Panics
/// If `perm` is shorter than `first + occluded.len()` or a slot is out of range.
#[allow(clippy::too_many_arguments)]
pub fn any_hit_sorted(
    bvh: BvhRef<'_>,
    ao: &AoParams,
    first: usize,
    halton: &[[f32; 2]],
    points: &[HitPoint],
    perm: &[u32],
    occluded: &mut [u32],
    intersector: Intersector,
) {
    let n = ao.spp as usize;
    if n == 0 {
        return;
    }
    let perm = &perm[first..first + occluded.len()];
    occluded.par_chunks_mut(CHUNK).zip(perm.par_chunks(CHUNK)).for_each(|(occ, perm)| {
        for (o, &slot) in occ.iter_mut().zip(perm) {
            let (h, k) = (slot as usize / n, slot as usize % n);
            let ray = super::ao_ray(ao, halton[k], &points[h], h as u32);
            *o = if ray.is_cast() {
                let query = Query::any(ray.origin(), ray.dir(), ray.t_max).with_intersector(intersector);
                CAST | bvh.traverse(&query).is_hit() as u32
            } else {
                OCCLUDED
            };
        }
    });
}

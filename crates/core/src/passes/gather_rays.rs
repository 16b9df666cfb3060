//! The CPU twin of `shaders/gather_rays.wgsl`: the gather of the AO rays into
//! a sorted order (spec section 7).
//!
//! Inputs are read in the shader's binding order, outputs last.

use super::{ao_ray, CHUNK};
use crate::layout::{AoParams, AoRay, HitPoint};
use rayon::prelude::*;

/// `gather_rays`: one trace batch of a sorted order, `rays[i]` = the ray of
/// slot `perm[first + i]`, regenerated from the hit points and the Halton
/// table with [`ao_ray`] (so it equals [`crate::order::gather`] of the
/// [`ao_ray_gen`](super::ao_ray_gen) output). The GPU regenerates rather
/// than reads because a whole frame's ray records can exceed one storage
/// binding.
///
/// # Panics
/// If `perm` is shorter than `first + rays.len()` or a slot is out of range.
pub fn gather_rays(
    params: &AoParams,
    first: usize,
    halton: &[[f32; 2]],
    points: &[HitPoint],
    perm: &[u32],
    rays: &mut [AoRay],
) {
    let n = params.spp as usize;
    if n == 0 {
        return;
    }
    let perm = &perm[first..first + rays.len()];
    rays.par_chunks_mut(CHUNK).zip(perm.par_chunks(CHUNK)).for_each(|(rays, perm)| {
        for (ray, &slot) in rays.iter_mut().zip(perm) {
            let (h, k) = (slot as usize / n, slot as usize % n);
            *ray = ao_ray(params, halton[k], &points[h], h as u32);
        }
    });
}

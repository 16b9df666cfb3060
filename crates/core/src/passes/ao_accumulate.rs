//! The CPU twin of `shaders/ao_accumulate.wgsl`: AO accumulation (spec
//! section 4), entries `main` ([`ao_accumulate`]) and `sorted`
//! ([`ao_accumulate_sorted`]).
//!
//! Inputs are read in the shader's binding order, outputs last.

use crate::layout::AoRay;

/// `ao_accumulate`: the number of unoccluded samples of each hit pixel,
/// summed over the traced rays in whatever order they were traced (an
/// integer count, so the result does not depend on the order; spec
/// section 4).
pub fn ao_accumulate(rays: &[AoRay], occluded: &[u32], visible: &mut [u32]) {
    visible.iter_mut().for_each(|v| *v = 0);
    for (ray, &o) in rays.iter().zip(occluded) {
        if o == 0 {
            visible[ray.hit as usize] += 1;
        }
    }
}

/// `ao_accumulate` (entry `sorted`): adds the unoccluded samples of a
/// sorted batch traced by [`any_hit_sorted`](super::any_hit_sorted) to
/// `visible` (not cleared: batches add up, as on the GPU) and returns the
/// rays cast. Position `i` is slot `perm[first + i]` of hit `slot / N`;
/// `occluded[i]` is its code ([`super::OCCLUDED`], [`super::CAST`]), so no
/// ray record is read. `occluded.len()` positions are counted.
///
/// # Panics
/// If `perm` is shorter than `first + occluded.len()` or a hit is out of range.
pub fn ao_accumulate_sorted(spp: u32, first: usize, perm: &[u32], occluded: &[u32], visible: &mut [u32]) -> u64 {
    if spp == 0 {
        return 0;
    }
    let mut cast = 0;
    for (&slot, &code) in perm[first..first + occluded.len()].iter().zip(occluded) {
        if code & super::OCCLUDED == 0 {
            visible[(slot / spp) as usize] += 1;
        }
        cast += (code & super::CAST != 0) as u64;
    }
    cast
}

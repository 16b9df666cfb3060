//! The CPU twin of `shaders/ao_accumulate.wgsl`: AO accumulation (spec
//! section 4).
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

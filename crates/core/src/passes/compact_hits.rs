//! The CPU twin of `shaders/compact_hits.wgsl`: compaction of the hit pixels
//! (spec section 6).
//!
//! Inputs are read in the shader's binding order, outputs last. The
//! shader's two entries around the exclusive scan (`flags` and `scatter`)
//! are one function here, which returns the hit count the scan leaves
//! in the GPU's buffer.

use crate::layout::PrimaryHit;
use rayon::prelude::*;

/// `compact_hits`: the list of hit pixels in pixel order and, per pixel,
/// its index in that list (`u32::MAX` for background). Background pixels
/// spawn no AO rays (spec section 6). Written as the GPU does it: head
/// flags, an exclusive scan, a scatter. Returns the number of hit pixels.
pub fn compact_hits(hits: &[PrimaryHit], hit_of_pixel: &mut [u32], hit_pixels: &mut Vec<u32>) -> u32 {
    let flags: Vec<u32> = hits.par_iter().map(|h| h.is_hit() as u32).collect();
    let mut offsets = vec![0u32; flags.len()];
    let count = crate::scan::exclusive_scan(&flags, &mut offsets);
    hit_pixels.clear();
    hit_pixels.resize(count as usize, 0);
    for (p, (&f, &o)) in flags.iter().zip(&offsets).enumerate() {
        if f != 0 {
            hit_pixels[o as usize] = p as u32;
            hit_of_pixel[p] = o;
        } else {
            hit_of_pixel[p] = u32::MAX;
        }
    }
    count
}

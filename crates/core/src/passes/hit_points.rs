//! The CPU twin of `shaders/hit_points.wgsl`: the hit-point frame of every
//! hit pixel (spec section 3).
//!
//! Inputs are read in the shader's binding order, outputs last.

use super::CHUNK;
use crate::frame::hit_point;
use crate::layout::{AoRay, HitPoint, PrimaryHit, SurfaceTriangle};
use rayon::prelude::*;

/// `hit_points`: the frame of every hit pixel (spec section 3). The
/// point's `pixel` is the frame pixel index its primary ray carries
/// (`hit`; extension E6), so a tile samples as the whole frame does.
pub fn hit_points(
    surface: &[SurfaceTriangle],
    primary_hits: &[PrimaryHit],
    primary_rays: &[AoRay],
    hit_pixels: &[u32],
    points: &mut [HitPoint],
) {
    points.par_chunks_mut(CHUNK).zip(hit_pixels.par_chunks(CHUNK)).for_each(|(points, pixels)| {
        for (point, &p) in points.iter_mut().zip(pixels) {
            let hit = &primary_hits[p as usize];
            let tri = &surface[hit.prim as usize];
            let ray = &primary_rays[p as usize];
            *point = hit_point(tri, hit, ray.dir(), ray.hit);
        }
    });
}

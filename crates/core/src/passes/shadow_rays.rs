//! The CPU twin of `shaders/shadow_rays.wgsl`: shadow-ray generation
//! (extension E2, `docs/spec-extensions.md`), entries `main`
//! ([`shadow_rays`]), `gather` ([`shadow_gather`]) and `scatter`
//! ([`shadow_scatter`]).
//!
//! Inputs are read in the shader's binding order, outputs last.

use super::CHUNK;
use crate::layout::{AoRay, HitPoint};
use crate::light::{shadow_ray, GpuLight, ShadowParams};
use rayon::prelude::*;

/// `shadow_rays`: the shadow rays of slots `params.first ..
/// params.first + rays.len()` (spec extension E2): slot `s` is hit `h` and
/// light `l` as [`ShadowParams::split`] says, and its ray is
/// [`crate::light::shadow_ray`], with `hit = s`.
pub fn shadow_rays(params: &ShadowParams, lights: &[GpuLight], points: &[HitPoint], rays: &mut [AoRay]) {
    rays.par_chunks_mut(CHUNK).enumerate().for_each(|(c, chunk)| {
        for (i, ray) in chunk.iter_mut().enumerate() {
            let slot = params.first + (c * CHUNK + i) as u32;
            let (h, l) = params.split(slot);
            *ray = shadow_ray(&lights[l as usize], &points[h as usize], slot);
        }
    });
}

/// `shadow_rays` entry `gather`: `rays[i]` = the shadow ray of slot
/// `perm[params.first + i]`, `i < rays.len()`, regenerated from the lights
/// and hit points as [`shadow_rays`] makes it (so the same bits), for the
/// dynamic orders (extension E2). Equal to [`crate::order::gather`] of the
/// [`shadow_rays`] output.
pub fn shadow_gather(
    params: &ShadowParams,
    lights: &[GpuLight],
    points: &[HitPoint],
    perm: &[u32],
    rays: &mut [AoRay],
) {
    let first = params.first as usize;
    rays.par_chunks_mut(CHUNK).enumerate().for_each(|(c, chunk)| {
        for (i, ray) in chunk.iter_mut().enumerate() {
            let slot = perm[first + c * CHUNK + i];
            let (h, l) = params.split(slot);
            *ray = shadow_ray(&lights[l as usize], &points[h as usize], slot);
        }
    });
}

/// `shadow_rays` entry `scatter`: the occlusion flag of each traced shadow
/// ray back to its slot, `occluded[rays[i].hit] = flags[i]` (the rays of a
/// dynamic order are traced sorted; shading reads the flags by slot).
/// Slots are distinct, so the writes do not race.
pub fn shadow_scatter(rays: &[AoRay], flags: &[u32], occluded: &mut [u32]) {
    for (ray, &flag) in rays.iter().zip(flags) {
        if let Some(o) = occluded.get_mut(ray.hit as usize) {
            *o = flag;
        }
    }
}

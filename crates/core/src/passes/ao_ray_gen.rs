//! The CPU twin of `shaders/ao_ray_gen.wgsl`: AO ray generation (spec section
//! 4), entries `slot_major` and `k_major`.
//!
//! Inputs are read in the shader's binding order, outputs last; [`ao_ray`] is
//! the per-ray step that `gather_rays` shares.

use super::CHUNK;
use crate::layout::{AoParams, AoRay, HitPoint};
use crate::sampling::{cosine_hemisphere, offset_ray_origin, onb_duff, sample_point, to_world};
use glam::Vec3;
use rayon::prelude::*;

/// The AO ray of sample `k` (Halton point `halton`) at hit point `point`
/// (spec section 4): cosine-weighted direction in the Duff frame around
/// `ns`, origin offset along `ng` (Wächter-Binder), interval `(0, R]`; a
/// direction with `dot(d, ng) <= 0` casts no ray (`t_max = 0`).
pub fn ao_ray(params: &AoParams, halton: [f32; 2], point: &HitPoint, hit: u32) -> AoRay {
    let ns = Vec3::from_array(point.shading_normal);
    let ng = Vec3::from_array(point.geometric_normal);
    let (b1, b2) = onb_duff(ns);
    let u = sample_point(halton, point.pixel, params.scramble != 0);
    let dir = to_world(cosine_hemisphere(u), b1, b2, ns);
    let origin = offset_ray_origin(Vec3::from_array(point.position), ng);
    let t_max = if dir.dot(ng) > 0.0 { params.radius } else { 0.0 };
    AoRay { origin: origin.to_array(), t_max, dir: dir.to_array(), hit }
}

/// `ao_ray_gen`: `N` AO rays per hit pixel, slot `h * N + k` (the
/// `static-1d` order).
pub fn ao_ray_gen(params: &AoParams, halton: &[[f32; 2]], points: &[HitPoint], rays: &mut [AoRay]) {
    let n = params.spp as usize;
    if n == 0 {
        return;
    }
    rays.par_chunks_mut(n * 256).enumerate().for_each(|(c, chunk)| {
        for (i, ray) in chunk.iter_mut().enumerate() {
            let slot = c * n * 256 + i;
            let (h, k) = (slot / n, slot % n);
            *ray = ao_ray(params, halton[k], &points[h], h as u32);
        }
    });
}

/// `ao_ray_gen` (entry `slot_major`) on one batch: `rays[i]` = the ray of
/// slot `first + i` of the `h * N + k` layout, `i < rays.len()`. With
/// `first = 0` and every slot it is [`ao_ray_gen`].
///
/// # Panics
/// If a slot is past `points.len() * N`.
pub fn ao_ray_gen_slots(params: &AoParams, first: usize, halton: &[[f32; 2]], points: &[HitPoint], rays: &mut [AoRay]) {
    let n = params.spp as usize;
    if n == 0 {
        return;
    }
    rays.par_chunks_mut(CHUNK).enumerate().for_each(|(c, chunk)| {
        for (i, ray) in chunk.iter_mut().enumerate() {
            let slot = first + c * CHUNK + i;
            let (h, k) = (slot / n, slot % n);
            *ray = ao_ray(params, halton[k], &points[h], h as u32);
        }
    });
}

/// `ao_ray_gen` (entry `k_major`): the rays of samples `k0..k0 + k_count`
/// (`k_count = rays.len() / hit_count`) of every hit point, laid out
/// `rays[k_local * hit_count + h]`, the layout the `static-3d` any-hit grid
/// reads (spec section 7).
///
/// # Panics
/// If `k0 + k_count > halton.len()`.
pub fn ao_ray_gen_k_major(params: &AoParams, k0: usize, halton: &[[f32; 2]], points: &[HitPoint], rays: &mut [AoRay]) {
    let hits = points.len();
    if hits == 0 {
        return;
    }
    rays.par_chunks_mut(CHUNK).enumerate().for_each(|(c, chunk)| {
        for (i, ray) in chunk.iter_mut().enumerate() {
            let j = c * CHUNK + i;
            let (h, k) = (j % hits, k0 + j / hits);
            *ray = ao_ray(params, halton[k], &points[h], h as u32);
        }
    });
}

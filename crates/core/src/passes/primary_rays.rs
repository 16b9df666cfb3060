//! The CPU twin of `shaders/primary_rays.wgsl`: primary ray generation (spec
//! section 2).
//!
//! Inputs are read in the shader's binding order, outputs last.

use super::CHUNK;
use crate::camera::CameraBasis;
use crate::layout::AoRay;
use rayon::prelude::*;

/// `primary_rays`: one ray per pixel through its centre (spec section 2),
/// `rays[p]` for `p = y * width + x`, with `t_max = inf` and `hit = p`.
pub fn primary_rays(camera: &CameraBasis, rays: &mut [AoRay]) {
    let width = camera.width.max(1) as usize;
    rays.par_chunks_mut(CHUNK).enumerate().for_each(|(c, chunk)| {
        for (i, ray) in chunk.iter_mut().enumerate() {
            let p = c * CHUNK + i;
            let (x, y) = ((p % width) as u32, (p / width) as u32);
            *ray = AoRay {
                origin: camera.eye.to_array(),
                t_max: f32::INFINITY,
                dir: camera.primary_dir(x, y).to_array(),
                hit: p as u32,
            };
        }
    });
}

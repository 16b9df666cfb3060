//! The CPU twin of `shaders/primary_rays.wgsl`: primary ray generation (spec
//! section 2).
//!
//! Inputs are read in the shader's binding order, outputs last.

use super::CHUNK;
use crate::camera::CameraBasis;
use crate::layout::AoRay;
use crate::tile::TileRect;
use rayon::prelude::*;

/// `primary_rays`: one ray per pixel of `tile` through its centre (spec
/// section 2), `rays[p]` for the tile's pixel `p = ty * tile.width + tx`,
/// frame pixel `(x, y) = (tile.x + tx, tile.y + ty)`, with `t_max = inf`
/// and `hit` = the frame pixel index `y * width + x` (extension E6:
/// a tile's pixels keep their frame coordinates, and the hit point carries
/// the frame index to the sampling of section 4).
pub fn primary_rays(camera: &CameraBasis, tile: &TileRect, rays: &mut [AoRay]) {
    let tile_width = tile.width.max(1) as usize;
    rays.par_chunks_mut(CHUNK).enumerate().for_each(|(c, chunk)| {
        for (i, ray) in chunk.iter_mut().enumerate() {
            let p = c * CHUNK + i;
            let (x, y) = (tile.x + (p % tile_width) as u32, tile.y + (p / tile_width) as u32);
            *ray = AoRay {
                origin: camera.eye.to_array(),
                t_max: f32::INFINITY,
                dir: camera.primary_dir(x, y).to_array(),
                hit: y * camera.width + x,
            };
        }
    });
}

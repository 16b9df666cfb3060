//! The CPU twin of `shaders/shade.wgsl`: shading (spec sections 4, 5).
//!
//! Inputs are read in the shader's binding order, outputs last, except
//! `background` (in the shader's `Shade` uniform, binding 1), which
//! [`shade`] has always taken after `albedo`. [`encode_rgb8`] is here too:
//! the host's 8-bit sRGB encoding of the pass's output (spec section 5),
//! which the shader leaves to the host.

use crate::layout::{AoParams, HitPoint};
use crate::shade::{dot_normal, encode_srgb8};
use rayon::prelude::*;

/// `shade`: the AO image (`ao = visible / N`, 1 for background and for
/// `N = 0`) and the shaded colour (`albedo * max(0, dot(ns, -dir)) * ao`,
/// background colour elsewhere), as linear RGB (spec sections 4, 5).
#[allow(clippy::too_many_arguments)]
pub fn shade(
    params: &AoParams,
    albedo: &[[f32; 3]],
    background: [f32; 3],
    points: &[HitPoint],
    visible: &[u32],
    hit_of_pixel: &[u32],
    ao_image: &mut [f32],
    rgb: &mut [[f32; 3]],
) {
    ao_image.par_iter_mut().zip(rgb.par_iter_mut()).enumerate().for_each(|(p, (ao, color))| {
        let h = hit_of_pixel[p];
        if h == u32::MAX {
            *ao = 1.0;
            *color = background;
        } else {
            let point = &points[h as usize];
            *ao = if params.spp == 0 { 1.0 } else { visible[h as usize] as f32 / params.spp as f32 };
            let a = albedo.get(point.material as usize).copied().unwrap_or([0.8; 3]);
            *color = dot_normal(a, point.cos_view, *ao);
        }
    });
}

/// Encodes a linear RGB image as 8-bit sRGB RGB bytes (spec section 5).
pub fn encode_rgb8(rgb: &[[f32; 3]]) -> Vec<u8> {
    rgb.par_iter().flat_map_iter(|c| c.map(encode_srgb8)).collect()
}

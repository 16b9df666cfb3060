//! The CPU twin of `shaders/shade_lit.wgsl`: shading with lights or textures
//! (extension E3, `docs/spec-extensions.md`).
//!
//! Inputs are read in the shader's binding order, outputs last; the
//! shader's one `albedo` binding is `hit_albedo` when `shade.textured`,
//! else `albedo` (per material), so the twin takes both.

use crate::layout::{AoParams, HitPoint};
use crate::light::{light_at, GpuLight, ShadeLitParams, ShadowParams};
use crate::sampling::offset_ray_origin;
use crate::shade::dot_normal;
use glam::Vec3;
use rayon::prelude::*;

/// `shade_lit`: the AO image and the shaded colour of a frame with lights
/// or textures (spec extension E3). Per hit pixel `h` with albedo `a`
/// (`hit_albedo[h]` when `shade.textured`, else the material's):
/// without lights `a * cos_view * ao` (the spec's dot-normal shading);
/// with lights `a * (sum_l e_l max(0, ns . wi_l) V_l / pi + ambient * ao)`,
/// `V_l = 1 - shadow_occluded[slot(h, l)]`. Background and AO as
/// [`shade`](super::shade).
#[allow(clippy::too_many_arguments)]
pub fn shade_lit(
    params: &AoParams,
    shade: &ShadeLitParams,
    shadow: &ShadowParams,
    albedo: &[[f32; 3]],
    hit_albedo: &[[f32; 4]],
    lights: &[GpuLight],
    points: &[HitPoint],
    visible: &[u32],
    shadow_occluded: &[u32],
    hit_of_pixel: &[u32],
    ao_image: &mut [f32],
    rgb: &mut [[f32; 3]],
) {
    ao_image.par_iter_mut().zip(rgb.par_iter_mut()).enumerate().for_each(|(p, (ao, color))| {
        let h = hit_of_pixel[p];
        if h == u32::MAX {
            *ao = 1.0;
            *color = shade.background;
            return;
        }
        let point = &points[h as usize];
        *ao = if params.spp == 0 { 1.0 } else { visible[h as usize] as f32 / params.spp as f32 };
        let a = if shade.textured != 0 {
            let t = hit_albedo[h as usize];
            [t[0], t[1], t[2]]
        } else {
            albedo.get(point.material as usize).copied().unwrap_or([0.8; 3])
        };
        if shadow.light_count == 0 {
            *color = dot_normal(a, point.cos_view, *ao);
            return;
        }
        let ns = Vec3::from_array(point.shading_normal);
        let origin = offset_ray_origin(Vec3::from_array(point.position), Vec3::from_array(point.geometric_normal));
        let mut sum = Vec3::ZERO;
        for (l, light) in lights.iter().enumerate().take(shadow.light_count as usize) {
            if shadow_occluded[shadow.slot(h, l as u32) as usize] != 0 {
                continue;
            }
            let (wi, _, e) = light_at(light, origin);
            sum += e * ns.dot(wi).max(0.0);
        }
        let s = sum * std::f32::consts::FRAC_1_PI + Vec3::splat(shade.ambient * *ao);
        *color = [a[0] * s.x, a[1] * s.y, a[2] * s.z];
    });
}

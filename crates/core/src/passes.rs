//! CPU twins of the frame's GPU passes (paper Figure 5: primary rays,
//! closest hit, AO ray generation, reordering, AO traversal, shading).
//!
//! Each function has the name of its WGSL pass under `shaders/` and takes
//! its inputs in binding order, outputs last. The twins are
//! data-parallel with rayon so that the CPU reference renderer built from
//! them renders a 1024 x 1024 x 16 frame in seconds; their results do not
//! depend on the thread count.
//!
//! The passes of the effects a scene may call for (`docs/spec-extensions.md`)
//! are here too: [`shadow_rays`] (traced by [`any_hit`]), [`texture_fetch`]
//! and [`shade_lit`]; which passes a frame runs is its
//! [`crate::plan::PassPlan`].
//!
//! The reordering passes (keys, scans, RLE, sorts, gather) are in
//! [`crate::keys`], [`crate::scan`], [`crate::rle`], [`crate::sort`],
//! [`crate::csd`] and [`crate::order`].

use crate::bvh::{self, BvhNode, BvhTriangle};
use crate::camera::CameraBasis;
use crate::frame::hit_point;
use crate::layout::{AoParams, AoRay, HitPoint, PrimaryHit, SurfaceTriangle};
use crate::light::{light_at, shadow_ray, GpuLight, ShadeLitParams, ShadowParams};
use crate::sampling::{cosine_hemisphere, offset_ray_origin, onb_duff, sample_point, to_world};
use crate::settings::Intersector;
use crate::shade::{dot_normal, encode_srgb8};
use crate::texture::{sample_bilinear, TexMaterial, TextureInfo, TriangleUv};
use glam::Vec3;
use rayon::prelude::*;

/// Items per rayon task: large enough to amortise scheduling.
const CHUNK: usize = 4096;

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

/// `closest_hit`: the closest hit of each ray over `t in (0, inf)`, both
/// faces (spec section 2), with the default [`Intersector`] (watertight).
pub fn closest_hit(nodes: &[BvhNode], tris: &[BvhTriangle], rays: &[AoRay], hits: &mut [PrimaryHit]) {
    closest_hit_with(nodes, tris, rays, hits, Intersector::default())
}

/// [`closest_hit`] with the given [`Intersector`] (the shader's
/// `TraceParams.intersector`).
pub fn closest_hit_with(
    nodes: &[BvhNode],
    tris: &[BvhTriangle],
    rays: &[AoRay],
    hits: &mut [PrimaryHit],
    intersector: Intersector,
) {
    hits.par_chunks_mut(CHUNK).zip(rays.par_chunks(CHUNK)).for_each(|(hits, rays)| {
        for (hit, ray) in hits.iter_mut().zip(rays) {
            *hit = bvh::closest_hit_with(nodes, tris, ray.origin(), ray.dir(), intersector);
        }
    });
}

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

/// `hit_points`: the frame of every hit pixel (spec section 3).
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
            *point = hit_point(tri, hit, primary_rays[p as usize].dir(), p);
        }
    });
}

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

/// `gather_rays`: one trace batch of a sorted order, `rays[i]` = the ray of
/// slot `perm[first + i]`, regenerated from the hit points and the Halton
/// table with [`ao_ray`] (so it equals [`crate::order::gather`] of the
/// [`ao_ray_gen`] output). The GPU regenerates rather than reads because a
/// whole frame's ray records can exceed one storage binding.
///
/// # Panics
/// If `perm` is shorter than `first + rays.len()` or a slot is out of range.
pub fn gather_rays(
    params: &AoParams,
    first: usize,
    halton: &[[f32; 2]],
    points: &[HitPoint],
    perm: &[u32],
    rays: &mut [AoRay],
) {
    let n = params.spp as usize;
    if n == 0 {
        return;
    }
    let perm = &perm[first..first + rays.len()];
    rays.par_chunks_mut(CHUNK).zip(perm.par_chunks(CHUNK)).for_each(|(rays, perm)| {
        for (ray, &slot) in rays.iter_mut().zip(perm) {
            let (h, k) = (slot as usize / n, slot as usize % n);
            *ray = ao_ray(params, halton[k], &points[h], h as u32);
        }
    });
}

/// `any_hit`: for each ray in the order given, whether anything is hit on
/// either face inside `(0, t_max]` (spec section 4). A ray with
/// `t_max = 0` is not traversed and reported occluded (it is a sample
/// below the surface, which counts as occluded). Uses the default
/// [`Intersector`] (watertight).
pub fn any_hit(nodes: &[BvhNode], tris: &[BvhTriangle], rays: &[AoRay], occluded: &mut [u32]) {
    any_hit_with(nodes, tris, rays, occluded, Intersector::default())
}

/// [`any_hit`] with the given [`Intersector`].
pub fn any_hit_with(
    nodes: &[BvhNode],
    tris: &[BvhTriangle],
    rays: &[AoRay],
    occluded: &mut [u32],
    intersector: Intersector,
) {
    occluded.par_chunks_mut(CHUNK).zip(rays.par_chunks(CHUNK)).for_each(|(occ, rays)| {
        for (o, ray) in occ.iter_mut().zip(rays) {
            *o = if ray.is_cast() {
                bvh::any_hit_with(nodes, tris, ray.origin(), ray.dir(), ray.t_max, intersector) as u32
            } else {
                1
            };
        }
    });
}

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

/// `texture_fetch`: the albedo of every hit pixel `h < albedo.len()` (spec
/// extension E4): the material's base colour times the bilinear sample of
/// its base-colour texture at the hit's UV, or the base colour alone when
/// the material has no texture or the triangle no UVs (0.8 grey past the
/// material table). Returns the texels read, 4 per sample.
#[allow(clippy::too_many_arguments)]
pub fn texture_fetch(
    materials: &[TexMaterial],
    textures: &[TextureInfo],
    texels: &[u32],
    lut: &[f32; 256],
    uvs: &[TriangleUv],
    primary_hits: &[PrimaryHit],
    hit_pixels: &[u32],
    points: &[HitPoint],
    albedo: &mut [[f32; 4]],
) -> u64 {
    albedo
        .par_chunks_mut(CHUNK)
        .enumerate()
        .map(|(c, chunk)| {
            let mut fetched = 0u64;
            for (i, out) in chunk.iter_mut().enumerate() {
                let h = c * CHUNK + i;
                let point = &points[h];
                let Some(m) = materials.get(point.material as usize) else {
                    *out = [0.8, 0.8, 0.8, 0.0];
                    continue;
                };
                let hit = &primary_hits[hit_pixels[h] as usize];
                let tri = uvs.get(hit.prim as usize).copied().unwrap_or_default();
                let b = m.base_color;
                *out = [b[0], b[1], b[2], 0.0];
                if let (Some(tex), 1) = (textures.get(m.texture as usize), tri.has_uvs) {
                    let w0 = 1.0 - hit.u - hit.v;
                    let uv = [
                        w0 * tri.uv0[0] + hit.u * tri.uv1[0] + hit.v * tri.uv2[0],
                        w0 * tri.uv0[1] + hit.u * tri.uv1[1] + hit.v * tri.uv2[1],
                    ];
                    let t = sample_bilinear(tex, texels, lut, uv);
                    *out = [b[0] * t[0], b[1] * t[1], b[2] * t[2], 0.0];
                    fetched += 4;
                }
            }
            fetched
        })
        .sum()
}

/// `shade_lit`: the AO image and the shaded colour of a frame with lights
/// or textures (spec extension E3). Per hit pixel `h` with albedo `a`
/// (`hit_albedo[h]` when `shade.textured`, else the material's):
/// without lights `a * cos_view * ao` (the spec's dot-normal shading);
/// with lights `a * (sum_l e_l max(0, ns . wi_l) V_l / pi + ambient * ao)`,
/// `V_l = 1 - shadow_occluded[slot(h, l)]`. Background and AO as
/// [`shade`].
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

//! The CPU twin of `shaders/texture_fetch.wgsl`: the base-colour texture
//! fetch (extension E4, `docs/spec-extensions.md`).
//!
//! Inputs are read in the shader's binding order, outputs last; the
//! shader's `tables` binding holds `materials` then `textures`.

use super::CHUNK;
use crate::layout::{HitPoint, PrimaryHit};
use crate::texture::{sample_bilinear, TexMaterial, TextureInfo, TriangleUv};
use rayon::prelude::*;

/// `texture_fetch`: the albedo of every hit pixel `h < albedo.len()` (spec
/// extension E4): the material's base colour times the bilinear sample of
/// its base-colour texture at the hit's UV, or the base colour alone when
/// the material has no texture or the triangle no UVs (0.8 grey past the
/// material table). Returns the texels read, 4 per sample.
#[allow(clippy::too_many_arguments)]
pub fn texture_fetch(
    lut: &[f32; 256],
    materials: &[TexMaterial],
    textures: &[TextureInfo],
    texels: &[u32],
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

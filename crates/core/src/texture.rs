//! Base-colour textures (spec extension E4): the records of the
//! `texture_fetch` pass, the sRGB decode table and bilinear sampling with
//! repeat wrapping.
//!
//! Every texture of a scene lives in one atlas of packed RGBA8 texels
//! (`r | g << 8 | b << 16 | a << 24`, row 0 at the top), one storage
//! buffer, so the pass needs no texture arrays or samplers. Texels are
//! sRGB-encoded, as glTF and OBJ/MTL define base-colour images; they are
//! decoded through a 256-entry table computed on the host (the same bits
//! on CPU and GPU) and filtered in linear space.

use bytemuck::{Pod, Zeroable};

/// `texture` of a material without a texture.
pub const NO_TEXTURE: u32 = u32::MAX;

/// A material as `texture_fetch` reads it, mirrored in `shaders/texture_fetch.wgsl`
/// (size and offsets checked by `crates/gpu/tests/bindings_reflection.rs`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct TexMaterial {
    /// Linear RGB base colour (multiplies the texture, glTF's `baseColorFactor` rule).
    pub base_color: [f32; 3],
    /// Index into the texture table, or [`NO_TEXTURE`].
    pub texture: u32,
}
const _: () = assert!(std::mem::size_of::<TexMaterial>() == 16);

/// Where a texture lies in the atlas, mirrored in `shaders/texture_fetch.wgsl`
/// (size and offsets checked by `crates/gpu/tests/bindings_reflection.rs`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Pod, Zeroable)]
pub struct TextureInfo {
    /// First texel in the atlas.
    pub offset: u32,
    /// Width in texels (at least 1).
    pub width: u32,
    /// Height in texels (at least 1).
    pub height: u32,
    /// Padding.
    pub _pad: u32,
}
const _: () = assert!(std::mem::size_of::<TextureInfo>() == 16);

/// The corner UVs of a scene triangle, in scene order, mirrored in
/// `shaders/texture_fetch.wgsl` (size and offsets checked by
/// `crates/gpu/tests/bindings_reflection.rs`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct TriangleUv {
    /// UV of corner 0 (`(0, 0)` at the image's top left).
    pub uv0: [f32; 2],
    /// UV of corner 1.
    pub uv1: [f32; 2],
    /// UV of corner 2.
    pub uv2: [f32; 2],
    /// 1 when the triangle has UVs.
    pub has_uvs: u32,
    /// Padding.
    pub _pad: u32,
}
const _: () = assert!(std::mem::size_of::<TriangleUv>() == 32);

/// sRGB to linear (IEC 61966-2-1) of each 8-bit value `i / 255`.
pub fn srgb_decode_table() -> [f32; 256] {
    let mut t = [0f32; 256];
    for (i, v) in t.iter_mut().enumerate() {
        let c = i as f64 / 255.0;
        *v = if c <= 0.04045 { c / 12.92 } else { ((c + 0.055) / 1.055).powf(2.4) } as f32;
    }
    t
}

/// Packs RGBA8 bytes into atlas words.
pub fn pack_rgba8(rgba: &[u8]) -> Vec<u32> {
    rgba.chunks_exact(4).map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect()
}

/// `i mod n` in `0..n` for any `i` (repeat wrapping).
fn wrap(i: i32, n: i32) -> u32 {
    let m = i % n;
    (if m < 0 { m + n } else { m }) as u32
}

/// A coordinate the sampler accepts: NaN, infinite and huge values map to
/// 0 so that the texel index stays an exact integer (same rule on the GPU).
fn sane(x: f32) -> f32 {
    if x.abs() < 1.0e7 {
        x
    } else {
        0.0
    }
}

/// Bilinear sample of texture `tex` at `uv` with repeat wrapping, texel
/// centres at half-integers, decoded to linear RGB before filtering (spec
/// extension E4).
pub fn sample_bilinear(tex: &TextureInfo, texels: &[u32], lut: &[f32; 256], uv: [f32; 2]) -> [f32; 3] {
    let (w, h) = (tex.width.max(1) as i32, tex.height.max(1) as i32);
    let u = sane(uv[0]);
    let v = sane(uv[1]);
    let fx = (u - u.floor()) * w as f32 - 0.5;
    let fy = (v - v.floor()) * h as f32 - 0.5;
    let (x0, y0) = (fx.floor(), fy.floor());
    let (tx, ty) = (fx - x0, fy - y0);
    let (xi, yi) = (x0 as i32, y0 as i32);
    let xs = [wrap(xi, w), wrap(xi + 1, w)];
    let ys = [wrap(yi, h), wrap(yi + 1, h)];
    let texel = |x: u32, y: u32| -> [f32; 3] {
        let i = tex.offset as usize + (y as usize) * (w as usize) + x as usize;
        let t = texels.get(i).copied().unwrap_or(0);
        [lut[(t & 255) as usize], lut[((t >> 8) & 255) as usize], lut[((t >> 16) & 255) as usize]]
    };
    let (c00, c10, c01, c11) = (texel(xs[0], ys[0]), texel(xs[1], ys[0]), texel(xs[0], ys[1]), texel(xs[1], ys[1]));
    let mut out = [0f32; 3];
    for i in 0..3 {
        let top = c00[i] * (1.0 - tx) + c10[i] * tx;
        let bottom = c01[i] * (1.0 - tx) + c11[i] * tx;
        out[i] = top * (1.0 - ty) + bottom * ty;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decode_table_endpoints() {
        let t = srgb_decode_table();
        assert_eq!((t[0], t[255]), (0.0, 1.0));
        assert!((t[188] - 0.5).abs() < 0.003);
    }

    #[test]
    fn bilinear_repeats_and_hits_texel_centres() {
        // 2 x 1 texture: black, white.
        let texels = pack_rgba8(&[0, 0, 0, 255, 255, 255, 255, 255]);
        let tex = TextureInfo { offset: 0, width: 2, height: 1, _pad: 0 };
        let lut = srgb_decode_table();
        assert_eq!(sample_bilinear(&tex, &texels, &lut, [0.25, 0.5]), [0.0; 3]);
        assert_eq!(sample_bilinear(&tex, &texels, &lut, [0.75, 0.5]), [1.0; 3]);
        // u = 0: halfway between the last texel (wrapped) and the first.
        assert_eq!(sample_bilinear(&tex, &texels, &lut, [0.0, 0.5]), [0.5; 3]);
        assert_eq!(sample_bilinear(&tex, &texels, &lut, [1.25, -3.5]), [0.0; 3]);
        assert_eq!(sample_bilinear(&tex, &texels, &lut, [f32::NAN, 0.5]), [0.5; 3]);
    }
}

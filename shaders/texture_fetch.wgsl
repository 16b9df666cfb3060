// requires: shared/dispatch.wgsl shared/rays.wgsl
// Base-colour texture fetch (docs/spec-extensions.md E4). CPU twin:
// `rayorder_core::passes::texture_fetch`.
//
// Per hit pixel h < params.count: the albedo is the material's base colour
// times the bilinear sample (repeat wrapping, texel centres at
// half-integers, sRGB decoded through a host-made table before filtering)
// of its texture at the hit's UV; the base colour alone for a material
// without a texture or a triangle without UVs; 0.8 grey past the material
// table. Texels live in one atlas of packed RGBA8 words
// (r | g << 8 | b << 16 | a << 24). 4 texels per sample are added to
// counters[0] (one atomic per group), for the report's texel_fetches.
//
// Eight storage bindings, the WebGPU default per stage: the 1 KiB sRGB
// table is a uniform (every lane reads the same few entries), and the
// material and texture tables share one binding of 16-byte rows,
// `tables`: rows 0..params.materials are TexMaterials, the next
// params.textures rows TextureInfos.

// Mirrors `crates/gpu/src/passes/effects.rs` (TextureParams); this struct
// and the three below have their sizes and offsets checked by
// `crates/gpu/tests/bindings_reflection.rs`.
struct TextureParams {
    count: u32,
    materials: u32,
    textures: u32,
    pad0: u32,
}

// Mirror `crates/core/src/texture.rs` (TexMaterial, TextureInfo, TriangleUv).
struct TexMaterial {
    base_color: vec3<f32>,
    texture: u32,
}

struct TextureInfo {
    offset: u32,
    width: u32,
    height: u32,
    pad0: u32,
}

struct TriangleUv {
    uv0: vec2<f32>,
    uv1: vec2<f32>,
    uv2: vec2<f32>,
    has_uvs: u32,
    pad0: u32,
}

@group(0) @binding(0) var<uniform> params: TextureParams;
@group(0) @binding(1) var<uniform> lut: array<vec4<f32>, 64>;
@group(0) @binding(2) var<storage, read> tables: array<vec4<u32>>;
@group(0) @binding(3) var<storage, read> texels: array<u32>;
@group(0) @binding(4) var<storage, read> uvs: array<TriangleUv>;
@group(0) @binding(5) var<storage, read> primary_hits: array<PrimaryHit>;
@group(0) @binding(6) var<storage, read> hit_pixels: array<u32>;
@group(0) @binding(7) var<storage, read> points: array<HitPoint>;
@group(0) @binding(8) var<storage, read_write> albedo: array<vec4<f32>>;
@group(0) @binding(9) var<storage, read_write> counters: array<atomic<u32>>;

var<workgroup> fetched_in_group: atomic<u32>;

// i mod n in 0..n.
fn wrap(i: i32, n: i32) -> u32 {
    let m = i % n;
    return u32(select(m, m + n, m < 0));
}

// NaN, infinite and huge coordinates map to 0 (`texture::sane`).
fn sane(x: f32) -> f32 {
    return select(0.0, x, abs(x) < 1.0e7);
}

// Material m of `tables`.
fn material(m: u32) -> TexMaterial {
    let row = tables[m];
    return TexMaterial(bitcast<vec3<f32>>(row.xyz), row.w);
}

// Texture i of `tables` (after the materials).
fn texture_info(i: u32) -> TextureInfo {
    let row = tables[params.materials + i];
    return TextureInfo(row.x, row.y, row.z, row.w);
}

// Entry i < 256 of the sRGB decode table.
fn decode(i: u32) -> f32 {
    return lut[i >> 2u][i & 3u];
}

fn texel(tex: TextureInfo, x: u32, y: u32) -> vec3<f32> {
    let t = texels[tex.offset + y * tex.width + x];
    return vec3<f32>(decode(t & 255u), decode((t >> 8u) & 255u), decode((t >> 16u) & 255u));
}

// `texture::sample_bilinear`.
fn sample_bilinear(tex: TextureInfo, uv: vec2<f32>) -> vec3<f32> {
    let w = i32(max(tex.width, 1u));
    let h = i32(max(tex.height, 1u));
    let u = sane(uv.x);
    let v = sane(uv.y);
    let fx = (u - floor(u)) * f32(w) - 0.5;
    let fy = (v - floor(v)) * f32(h) - 0.5;
    let x0 = floor(fx);
    let y0 = floor(fy);
    let tx = fx - x0;
    let ty = fy - y0;
    let xi = i32(x0);
    let yi = i32(y0);
    let xa = wrap(xi, w);
    let xb = wrap(xi + 1, w);
    let ya = wrap(yi, h);
    let yb = wrap(yi + 1, h);
    let top = texel(tex, xa, ya) * (1.0 - tx) + texel(tex, xb, ya) * tx;
    let bottom = texel(tex, xa, yb) * (1.0 - tx) + texel(tex, xb, yb) * tx;
    return top * (1.0 - ty) + bottom * ty;
}

@compute @workgroup_size(256)
fn main(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
        @builtin(local_invocation_index) li: u32) {
    if (li == 0u) {
        atomicStore(&fetched_in_group, 0u);
    }
    workgroupBarrier();
    let h = linear_group(wg, nwg) * 256u + li;
    if (h < params.count) {
        let point = points[h];
        var out = vec4<f32>(0.8, 0.8, 0.8, 0.0);
        if (point.material < params.materials) {
            let m = material(point.material);
            let hit = primary_hits[hit_pixels[h]];
            let tri = uvs[hit.prim];
            out = vec4<f32>(m.base_color, 0.0);
            if (m.texture < params.textures && tri.has_uvs == 1u) {
                let w0 = 1.0 - hit.u - hit.v;
                let uv = vec2<f32>(w0 * tri.uv0.x + hit.u * tri.uv1.x + hit.v * tri.uv2.x,
                                   w0 * tri.uv0.y + hit.u * tri.uv1.y + hit.v * tri.uv2.y);
                let t = sample_bilinear(texture_info(m.texture), uv);
                out = vec4<f32>(m.base_color * t, 0.0);
                atomicAdd(&fetched_in_group, 4u);
            }
        }
        albedo[h] = out;
    }
    workgroupBarrier();
    if (li == 0u) {
        let n = atomicLoad(&fetched_in_group);
        if (n != 0u) {
            atomicAdd(&counters[0], n);
        }
    }
}

// requires: shared/dispatch.wgsl shared/rays.wgsl shared/ratio.wgsl
// Shading (spec sections 4, 5). CPU twin: `rayorder_core::passes::shade`.
//
// Per pixel p: background (hit_of_pixel[p] == 0xffffffff): ao = 1, colour =
// background; hit pixel h: ao = visible[h] / N (1 when N = 0), colour =
// albedo * (cos_view * ao), albedo = the material's base colour or 0.8 grey
// past the material table. Output: the AO image (f32 per pixel) and linear
// RGB (3 f32 per pixel). The 8-bit sRGB encoding of the PNG stays on the
// host (`rayorder_core::passes::encode_rgb8`), as an output format step.
//
// visible / N is computed by integer long division, rounded once to nearest
// even, so it is bit-identical to the CPU's IEEE f32 division (WGSL allows
// 2.5 ulp for `/`).

// Mirrors `crates/gpu/src/passes/frame.rs` (ShadeUniform); size and
// offsets checked by `crates/gpu/tests/bindings_reflection.rs`.
struct ShadeUniform {
    background: vec3<f32>,
    pixels: u32,
    materials: u32,
    pad0: u32,
    pad1: u32,
    pad2: u32,
}

@group(0) @binding(0) var<uniform> params: AoParams;
@group(0) @binding(1) var<uniform> shade_params: ShadeUniform;
@group(0) @binding(2) var<storage, read> albedo: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read> points: array<HitPoint>;
@group(0) @binding(4) var<storage, read> visible: array<u32>;
@group(0) @binding(5) var<storage, read> hit_of_pixel: array<u32>;
@group(0) @binding(6) var<storage, read_write> ao_image: array<f32>;
@group(0) @binding(7) var<storage, read_write> rgb: array<f32>;

@compute @workgroup_size(256)
fn main(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
        @builtin(local_invocation_index) li: u32) {
    let p = linear_group(wg, nwg) * 256u + li;
    if (p >= shade_params.pixels) {
        return;
    }
    let h = hit_of_pixel[p];
    var ao = 1.0;
    var color = shade_params.background;
    if (h != MISS) {
        let point = points[h];
        if (params.spp != 0u) {
            ao = ratio(visible[h], params.spp);
        }
        var a = vec3<f32>(0.8, 0.8, 0.8);
        if (point.material < shade_params.materials) {
            a = albedo[point.material].xyz;
        }
        let s = point.cos_view * ao;
        color = vec3<f32>(a.x * s, a.y * s, a.z * s);
    }
    ao_image[p] = ao;
    rgb[3u * p] = color.x;
    rgb[3u * p + 1u] = color.y;
    rgb[3u * p + 2u] = color.z;
}

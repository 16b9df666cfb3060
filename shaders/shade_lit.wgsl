// requires: shared/dispatch.wgsl shared/rays.wgsl shared/sampling.wgsl shared/lights.wgsl shared/ratio.wgsl
// Shading with lights or textures (docs/spec-extensions.md E3). CPU twin:
// `rayorder_core::passes::shade_lit`. Runs instead of shade.wgsl when the
// scene declares lights or texture_fetch ran; shade.wgsl is the spec's
// pass and stays as it is.
//
// Per pixel p: background as shade.wgsl; hit pixel h with albedo a
// (albedo[h], texture_fetch's output, when shade.textured, else the
// material's albedo[m], 0.8 grey past
// the table), ao = visible[h] / N (1 when N = 0):
// - no lights: a * (cos_view * ao), the spec's dot-normal shading;
// - lights: a * (sum_l e_l max(0, dot(ns, wi_l)) V_l / pi + ambient * ao),
//   V_l = 1 - shadow_occluded[slot(h, l)], with wi_l and e_l from
//   `light_at` at the shadow rays' origin (the same bits as shadow_rays).

// Mirrors `crates/core/src/light.rs` (ShadeLitParams); size and offsets
// checked by `crates/gpu/tests/bindings_reflection.rs`.
struct ShadeLitParams {
    background: vec3<f32>,
    pixels: u32,
    materials: u32,
    textured: u32,
    ambient: f32,
    pad0: u32,
}

const INV_PI: f32 = 0.318309886183790671538;

@group(0) @binding(0) var<uniform> params: AoParams;
@group(0) @binding(1) var<uniform> shade: ShadeLitParams;
@group(0) @binding(2) var<uniform> shadow: ShadowParams;
// `albedo` is per hit pixel (texture_fetch's output) when shade.textured,
// else per material: one binding for both keeps the pass at eight storage
// bindings, the WebGPU default per stage.
@group(0) @binding(3) var<storage, read> albedo: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read> lights: array<GpuLight>;
@group(0) @binding(5) var<storage, read> points: array<HitPoint>;
@group(0) @binding(6) var<storage, read> visible: array<u32>;
@group(0) @binding(7) var<storage, read> shadow_occluded: array<u32>;
@group(0) @binding(8) var<storage, read> hit_of_pixel: array<u32>;
@group(0) @binding(9) var<storage, read_write> ao_image: array<f32>;
@group(0) @binding(10) var<storage, read_write> rgb: array<f32>;

@compute @workgroup_size(256)
fn main(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
        @builtin(local_invocation_index) li: u32) {
    let p = linear_group(wg, nwg) * 256u + li;
    if (p >= shade.pixels) {
        return;
    }
    let h = hit_of_pixel[p];
    var ao = 1.0;
    var color = shade.background;
    if (h != MISS) {
        let point = points[h];
        if (params.spp != 0u) {
            ao = ratio(visible[h], params.spp);
        }
        var a = vec3<f32>(0.8, 0.8, 0.8);
        if (shade.textured != 0u) {
            a = albedo[h].xyz;
        } else if (point.material < shade.materials) {
            a = albedo[point.material].xyz;
        }
        if (shadow.light_count == 0u) {
            let s = point.cos_view * ao;
            color = vec3<f32>(a.x * s, a.y * s, a.z * s);
        } else {
            let ns = point.shading_normal;
            let origin = offset_ray_origin(point.position, point.geometric_normal);
            var sum = vec3<f32>(0.0);
            for (var l = 0u; l < shadow.light_count; l = l + 1u) {
                if (shadow_occluded[shadow_slot(shadow, h, l)] == 0u) {
                    let s = light_at(lights[l], origin);
                    sum = sum + s.e * max(dot(ns, s.wi), 0.0);
                }
            }
            let s = sum * INV_PI + vec3<f32>(shade.ambient * ao);
            color = vec3<f32>(a.x * s.x, a.y * s.y, a.z * s.z);
        }
    }
    ao_image[p] = ao;
    rgb[3u * p] = color.x;
    rgb[3u * p + 1u] = color.y;
    rgb[3u * p + 2u] = color.z;
}

// requires: shared/dispatch.wgsl shared/rays.wgsl shared/sampling.wgsl shared/range.wgsl
// Gather of the AO rays into a sorted order (spec section 7), one trace
// batch per dispatch. CPU twin: `rayorder_core::passes::gather_rays`, equal
// to `rayorder_core::order::gather` of the `ao_ray_gen` output.
//
// rays[i] = the ray of slot perm[range.first + i], i < range.count.
//
// The ray is REGENERATED from the hit points and the Halton table (the
// same `ao_ray` as `ao_ray_gen.wgsl`, so the same bits) instead of being
// read from a whole-frame ray buffer: a 1024 x 1024 x 16 frame's ray
// records are 537 MB, past the 128 MiB storage binding of lavapipe (and
// of many GPUs), while its hit points (48 B per hit pixel) and its
// permutation (4 B per slot) fit.

@group(0) @binding(0) var<uniform> params: AoParams;
@group(0) @binding(1) var<uniform> range: Range;
@group(0) @binding(2) var<storage, read> halton: array<vec2<f32>>;
@group(0) @binding(3) var<storage, read> points: array<HitPoint>;
@group(0) @binding(4) var<storage, read> perm: array<u32>;
@group(0) @binding(5) var<storage, read_write> rays: array<AoRay>;

@compute @workgroup_size(256)
fn main(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
        @builtin(local_invocation_index) li: u32) {
    let i = linear_group(wg, nwg) * 256u + li;
    if (i >= range.count) {
        return;
    }
    let slot = perm[range.first + i];
    let h = slot / params.spp;
    let k = slot % params.spp;
    rays[i] = ao_ray(params, halton[k], points[h], h);
}

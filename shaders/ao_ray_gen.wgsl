// requires: shared/dispatch.wgsl shared/rays.wgsl shared/sampling.wgsl shared/range.wgsl
// AO ray generation (spec section 4), one batch of rays per dispatch.
// CPU twins: `rayorder_core::passes::ao_ray_gen_slots` (entry `slot_major`;
// with first = 0 and every slot, `passes::ao_ray_gen`) and
// `rayorder_core::passes::ao_ray_gen_k_major` (entry `k_major`).
//
// - `slot_major`: rays[i] = the ray of slot s = range.first + i, i <
//   range.count, of the static-1d layout s = h * N + k.
// - `k_major`: rays for samples k in [range.first, range.first +
//   range.count) laid out rays[k_local * hit_count + h], the layout the
//   static-3d any-hit grid reads.
//
// The Halton points come from a table computed on the host, so CPU and GPU
// use the same bits. A sample below the geometric surface keeps its slot
// with t_max = 0.

@group(0) @binding(0) var<uniform> params: AoParams;
@group(0) @binding(1) var<uniform> range: Range;
@group(0) @binding(2) var<storage, read> halton: array<vec2<f32>>;
@group(0) @binding(3) var<storage, read> points: array<HitPoint>;
@group(0) @binding(4) var<storage, read_write> rays: array<AoRay>;

@compute @workgroup_size(256)
fn slot_major(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
              @builtin(local_invocation_index) li: u32) {
    let i = linear_group(wg, nwg) * 256u + li;
    if (i >= range.count) {
        return;
    }
    let slot = range.first + i;
    let h = slot / params.spp;
    let k = slot % params.spp;
    rays[i] = ao_ray(params, halton[k], points[h], h);
}

@compute @workgroup_size(256)
fn k_major(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
           @builtin(local_invocation_index) li: u32) {
    let i = linear_group(wg, nwg) * 256u + li;
    if (i >= range.count * params.hit_count) {
        return;
    }
    let h = i % params.hit_count;
    let k = range.first + i / params.hit_count;
    rays[i] = ao_ray(params, halton[k], points[h], h);
}

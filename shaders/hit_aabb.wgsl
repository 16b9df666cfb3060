// requires: shared/dispatch.wgsl shared/rays.wgsl shared/sampling.wgsl shared/keys.wgsl shared/aabb.wgsl
// The AABB of the AO ray origins computed from the hit points (spec
// section 7), the AABB pass of a dynamic order's AO rays: every AO ray of
// hit h has the origin offset_ray_origin(position, geometric_normal)
// (`ao_ray`), cast or not, so the AABB of all slots' origins is the AABB of
// one origin per hit: one reduction over the hits (693K on The City at
// 1024 x 1024) instead of over the rays (11M), with the same bits (min and
// max are exact). Accumulated into aabb[0..6] as `ray_aabb.wgsl` does.
// CPU twin: `rayorder_core::passes::hit_aabb`.

@group(0) @binding(0) var<uniform> batch: KeyBatch;
@group(0) @binding(1) var<storage, read> points: array<HitPoint>;
@group(0) @binding(2) var<storage, read_write> aabb: array<atomic<u32>, 6>;

// Bindings 0..2: batch (count = hit points), points, aabb.
@compute @workgroup_size(256)
fn reduce(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
          @builtin(local_invocation_index) li: u32) {
    aabb_group_init(li);
    let start = min(linear_group(wg, nwg) * (AABB_WG * AABB_ITEMS) + li, batch.count);
    let end = min(linear_group(wg, nwg) * (AABB_WG * AABB_ITEMS) + AABB_WG * AABB_ITEMS, batch.count);
    var lo = vec3<f32>(bitcast<f32>(0x7f800000u));
    var hi = -lo;
    for (var i = start; i < end; i += AABB_WG) {
        let p = points[i];
        let o = offset_ray_origin(p.position, p.geometric_normal);
        lo = min(lo, o);
        hi = max(hi, o);
    }
    aabb_group_add(li, start < end, lo, hi);
}

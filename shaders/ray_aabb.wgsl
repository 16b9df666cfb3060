// requires: shared/dispatch.wgsl shared/rays.wgsl shared/keys.wgsl shared/aabb.wgsl
// The ray AABB (spec section 7): min and max of the AO ray origins of a
// batch of ray records (the shadow rays; a dynamic order's AO rays use
// `hit_aabb.wgsl`), accumulated into aabb[0..6] = (min x, y, z, max x, y, z) as
// order-preserving uint images of the floats (atomicMin / atomicMax), so
// that batches accumulate. CPU twin: `rayorder_core::keys::ray_aabb`; host
// side `crates/gpu/src/passes/keys.rs` (RayAabb), which decodes the result.
//
// NaN origins are not supported (the ray generation never writes them).

@group(0) @binding(0) var<uniform> batch: KeyBatch;
@group(0) @binding(1) var<storage, read_write> rays: array<AoRay>;
@group(0) @binding(2) var<storage, read_write> aabb: array<atomic<u32>, 6>;

// Bindings 0..2: batch, rays, aabb.
@compute @workgroup_size(256)
fn reduce(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
          @builtin(local_invocation_index) li: u32) {
    aabb_group_init(li);
    let start = min(linear_group(wg, nwg) * (AABB_WG * AABB_ITEMS) + li, batch.count);
    let end = min(linear_group(wg, nwg) * (AABB_WG * AABB_ITEMS) + AABB_WG * AABB_ITEMS, batch.count);
    var lo = vec3<f32>(bitcast<f32>(0x7f800000u));
    var hi = -lo;
    for (var i = start; i < end; i += AABB_WG) {
        let o = rays[i].origin;
        lo = min(lo, o);
        hi = max(hi, o);
    }
    aabb_group_add(li, start < end, lo, hi);
}

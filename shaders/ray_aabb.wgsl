// requires: shared/dispatch.wgsl shared/rays.wgsl shared/keys.wgsl
// The ray AABB (spec section 7): min and max of the AO ray origins of a
// batch, accumulated into aabb[0..6] = (min x, y, z, max x, y, z) as
// order-preserving uint images of the floats (atomicMin / atomicMax), so
// that batches accumulate. CPU twin: `rayorder_core::keys::ray_aabb`; host
// side `crates/gpu/src/passes/keys.rs` (RayAabb), which decodes the result.
//
// NaN origins are not supported (the ray generation never writes them).

const AABB_WG: u32 = 256u;
const AABB_ITEMS: u32 = 16u;

@group(0) @binding(0) var<uniform> batch: KeyBatch;
@group(0) @binding(1) var<storage, read_write> rays: array<AoRay>;
@group(0) @binding(2) var<storage, read_write> aabb: array<atomic<u32>, 6>;

var<workgroup> wg_box: array<atomic<u32>, 6>;

// Monotonic: a < b (floats, no NaN) iff key(a) < key(b) (uints).
fn float_key(x: f32) -> u32 {
    let b = bitcast<u32>(x);
    return select(b ^ 0x80000000u, ~b, (b >> 31u) != 0u);
}

// Bindings 0..2: batch, rays, aabb.
@compute @workgroup_size(256)
fn reduce(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
          @builtin(local_invocation_index) li: u32) {
    if (li < 3u) {
        atomicStore(&wg_box[li], 0xff800000u); // key(+inf)
    } else if (li < 6u) {
        atomicStore(&wg_box[li], 0x007fffffu); // key(-inf)
    }
    workgroupBarrier();
    let start = min(linear_group(wg, nwg) * (AABB_WG * AABB_ITEMS) + li, batch.count);
    let end = min(linear_group(wg, nwg) * (AABB_WG * AABB_ITEMS) + AABB_WG * AABB_ITEMS, batch.count);
    var lo = vec3<f32>(bitcast<f32>(0x7f800000u));
    var hi = -lo;
    for (var i = start; i < end; i += AABB_WG) {
        let o = rays[i].origin;
        lo = min(lo, o);
        hi = max(hi, o);
    }
    if (start < end) {
        atomicMin(&wg_box[0], float_key(lo.x));
        atomicMin(&wg_box[1], float_key(lo.y));
        atomicMin(&wg_box[2], float_key(lo.z));
        atomicMax(&wg_box[3], float_key(hi.x));
        atomicMax(&wg_box[4], float_key(hi.y));
        atomicMax(&wg_box[5], float_key(hi.z));
    }
    workgroupBarrier();
    if (li < 3u) {
        atomicMin(&aabb[li], atomicLoad(&wg_box[li]));
    } else if (li < 6u) {
        atomicMax(&aabb[li], atomicLoad(&wg_box[li]));
    }
}

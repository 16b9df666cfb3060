// The AABB reduction of `ray_aabb.wgsl` and `hit_aabb.wgsl` (spec section
// 7): each work group reduces AABB_WG x AABB_ITEMS points in registers,
// then into a workgroup box, then into the frame's accumulator `aabb`
// (declared by the pass) as order-preserving uint images of the floats
// (atomicMin / atomicMax), so that dispatches accumulate. Host side:
// `crates/gpu/src/passes/keys.rs` (RayAabb, HitAabb), which decodes the
// result. NaN coordinates are not supported (the passes never read them).

const AABB_WG: u32 = 256u;
const AABB_ITEMS: u32 = 16u;

var<workgroup> wg_box: array<atomic<u32>, 6>;

// Monotonic: a < b (floats, no NaN) iff key(a) < key(b) (uints).
fn float_key(x: f32) -> u32 {
    let b = bitcast<u32>(x);
    return select(b ^ 0x80000000u, ~b, (b >> 31u) != 0u);
}

// Empties the workgroup box (every invocation calls it, then a barrier).
fn aabb_group_init(li: u32) {
    if (li < 3u) {
        atomicStore(&wg_box[li], 0xff800000u); // key(+inf)
    } else if (li < 6u) {
        atomicStore(&wg_box[li], 0x007fffffu); // key(-inf)
    }
    workgroupBarrier();
}

// Adds an invocation's box (when `any`) to the workgroup box, then the
// workgroup box to `aabb` (every invocation calls it).
fn aabb_group_add(li: u32, any: bool, lo: vec3<f32>, hi: vec3<f32>) {
    if (any) {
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

// requires: shared/dispatch.wgsl shared/rays.wgsl shared/trace.wgsl shared/bvh.wgsl
// Closest hit of the primary rays (spec section 2: t in (0, inf), both
// faces, no culling). CPU twin: `rayorder_core::passes::closest_hit`.
//
// Bindings: 0 nodes, 1 triangles (shared/bvh.wgsl), 2 params, 3 rays,
// 4 hits. Thread i traces rays[i] for i < params.count and writes hits[i]:
// t, barycentrics and the triangle's original index (BvhTriangle.prim), or
// prim = MISS with t = inf, u = v = 0. The ray's own t_max is ignored, as by
// the twin: a primary ray's interval is (0, inf).

@group(0) @binding(2) var<uniform> params: TraceParams;
@group(0) @binding(3) var<storage, read> rays: array<AoRay>;
@group(0) @binding(4) var<storage, read_write> hits: array<PrimaryHit>;

const CLOSEST_HIT_WORKGROUP: u32 = 128u;

@compute @workgroup_size(128)
fn main(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
        @builtin(local_invocation_index) li: u32) {
    let i = linear_group(wg, nwg) * CLOSEST_HIT_WORKGROUP + li;
    if (i >= params.count) {
        return;
    }
    let ray = rays[i];
    let r = bvh_traverse(ray.origin, ray.dir, bitcast<f32>(BVH_INF_BITS), false, params.intersector);
    hits[i] = PrimaryHit(r.t, r.u, r.v, r.prim);
}

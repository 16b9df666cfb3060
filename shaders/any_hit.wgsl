// requires: shared/dispatch.wgsl shared/rays.wgsl shared/trace.wgsl shared/bvh.wgsl
// AO any-hit traversal (spec section 4: any hit on either face inside
// (0, t_max] occludes; a sample below the surface, t_max == 0, casts no
// ray and counts as occluded). CPU twin: `rayorder_core::passes::any_hit`.
//
// Bindings: 0 nodes, 1 triangles (shared/bvh.wgsl), 2 params, 3 rays,
// 4 occluded, then 5: hit_of_pixel (grid_3d) or node_visits
// (linear_counted). Every entry point calls `trace_slot`, one traversal.
//
// - `linear`: the paper's static-1d dispatch (spec 7): 1-D work groups of
//   WORKGROUP_SIZE threads (128 unless the pipeline overrides it, for the
//   paper's Figure 3 sweep of trace time against work-group size), thread
//   i tracing rays[i] for i < params.count.
// - `grid_3d`: the paper's static-3d order (spec 7): work groups of
//   8 x 16 x 1 over (x, y, k_local) for a batch holding samples k in
//   [k0, k0 + k_count); thread (x, y, k_local) finds the hit pixel
//   h = hit_of_pixel[y * width + x] (MISS: background, no ray) and traces
//   slot k_local * hit_count + h of the batch.
// - `linear_counted`: `linear` that also writes the nodes fetched per ray
//   (the node_visits of `rayorder_core::bvh::traverse` for a counted
//   any-hit query; 0 for a ray not traced), for comparing ray orders (paper
//   section 4).

override WORKGROUP_SIZE: u32 = 128u;

@group(0) @binding(2) var<uniform> params: TraceParams;
@group(0) @binding(3) var<storage, read> rays: array<AoRay>;
@group(0) @binding(4) var<storage, read_write> occluded: array<u32>;
@group(0) @binding(5) var<storage, read> hit_of_pixel: array<u32>;
@group(0) @binding(5) var<storage, read_write> node_visits: array<u32>;

// Traces rays[slot]: returns (occluded, node visits).
fn trace_slot(slot: u32) -> vec2<u32> {
    let ray = rays[slot];
    // `!(t_max > 0)` rather than `t_max == 0`, as the twin's `is_cast`: a
    // NaN or negative t_max is an empty interval, counted occluded too.
    if (!(ray.t_max > 0.0)) {
        return vec2<u32>(1u, 0u);
    }
    let r = bvh_traverse(ray.origin, ray.dir, ray.t_max, true, params.intersector);
    return vec2<u32>(u32(r.prim != MISS), r.node_visits);
}

@compute @workgroup_size(WORKGROUP_SIZE)
fn linear(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
          @builtin(local_invocation_index) li: u32) {
    let i = linear_group(wg, nwg) * WORKGROUP_SIZE + li;
    if (i >= params.count) {
        return;
    }
    occluded[i] = trace_slot(i).x;
}

@compute @workgroup_size(8, 16, 1)
fn grid_3d(@builtin(global_invocation_id) gid: vec3<u32>) {
    if (gid.x >= params.width || gid.y >= params.height || gid.z >= params.k_count) {
        return;
    }
    let hit = hit_of_pixel[gid.y * params.width + gid.x];
    // MISS: a background pixel casts no AO ray (spec section 6). The
    // second test keeps a malformed map from indexing past the batch.
    if (hit == MISS || hit >= params.hit_count) {
        return;
    }
    let slot = gid.z * params.hit_count + hit;
    occluded[slot] = trace_slot(slot).x;
}

@compute @workgroup_size(WORKGROUP_SIZE)
fn linear_counted(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
                  @builtin(local_invocation_index) li: u32) {
    let i = linear_group(wg, nwg) * WORKGROUP_SIZE + li;
    if (i >= params.count) {
        return;
    }
    let r = trace_slot(i);
    occluded[i] = r.x;
    node_visits[i] = r.y;
}

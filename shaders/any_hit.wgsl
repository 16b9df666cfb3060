// requires: shared/dispatch.wgsl shared/rays.wgsl shared/sampling.wgsl shared/range.wgsl shared/trace.wgsl shared/bvh.wgsl
// AO any-hit traversal (spec section 4: any hit on either face inside
// (0, t_max] occludes; a sample below the surface, t_max == 0, casts no
// ray and counts as occluded). CPU twin: `rayorder_core::passes::any_hit`.
//
// Bindings: 0 nodes, 1 triangles (shared/bvh.wgsl), 2 params, 3 rays,
// 4 occluded, then 5: hit_of_pixel (grid_3d) or node_visits
// (linear_counted); `sorted` reads no rays but 6 ao, 7 range, 8 halton,
// 9 points, 10 perm. Every entry point calls `trace_ray`, one traversal.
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
// - `sorted`: a dynamic order's trace (spec section 7), reading its rays
//   through the permutation: thread i < range.count takes slot s =
//   perm[range.first + i] and makes its ray in registers with `ao_ray`
//   (hit s / N, sample s % N; the same bits as `ao_ray_gen`), so no
//   gathered copy of the rays is written or read. It writes the code
//   occluded[i] = occluded bit (1; also for a sample below the surface) |
//   cast bit (2), which `ao_accumulate.wgsl:sorted` reads with the
//   permutation, so the accumulation reads no ray record either. CPU twin:
//   `rayorder_core::passes::any_hit_sorted`.

override WORKGROUP_SIZE: u32 = 128u;

@group(0) @binding(2) var<uniform> params: TraceParams;
@group(0) @binding(3) var<storage, read> rays: array<AoRay>;
@group(0) @binding(4) var<storage, read_write> occluded: array<u32>;
@group(0) @binding(5) var<storage, read> hit_of_pixel: array<u32>;
@group(0) @binding(5) var<storage, read_write> node_visits: array<u32>;

// Traces `ray`: returns (occluded, node visits).
fn trace_ray(ray: AoRay) -> vec2<u32> {
    // `!(t_max > 0)` rather than `t_max == 0`, as the twin's `is_cast`: a
    // NaN or negative t_max is an empty interval, counted occluded too.
    if (!(ray.t_max > 0.0)) {
        return vec2<u32>(1u, 0u);
    }
    let r = bvh_traverse(ray.origin, ray.dir, ray.t_max, true, params.intersector);
    return vec2<u32>(u32(r.prim != MISS), r.node_visits);
}

// Traces rays[slot]: returns (occluded, node visits).
fn trace_slot(slot: u32) -> vec2<u32> {
    return trace_ray(rays[slot]);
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

@group(0) @binding(6) var<uniform> ao: AoParams;
@group(0) @binding(7) var<uniform> range: Range;
@group(0) @binding(8) var<storage, read> halton: array<vec2<f32>>;
// The hit points as 16-byte rows (a HitPoint is 3): llvmpipe loads a
// per-lane address lane by lane, so three row loads are cheaper than one
// load per struct field.
@group(0) @binding(9) var<storage, read> points: array<vec4<f32>>;
@group(0) @binding(10) var<storage, read> perm: array<u32>;

// Hit point `h` from its three rows.
fn load_point(h: u32) -> HitPoint {
    return hit_point_of_rows(points[3u * h], points[3u * h + 1u], points[3u * h + 2u]);
}

@compute @workgroup_size(WORKGROUP_SIZE)
fn sorted(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
          @builtin(local_invocation_index) li: u32) {
    let i = linear_group(wg, nwg) * WORKGROUP_SIZE + li;
    if (i >= range.count) {
        return;
    }
    let hk = slot_hit_sample(perm[range.first + i], ao.spp);
    let h = hk.x;
    let made = ao_ray(ao, halton[hk.y], load_point(h), h);
    // The ray as `ao_ray_gen` stores it: `range.pad0` is 0 (the host
    // writes it so), and the XOR keeps the driver from fusing the ray's
    // last operations into the traversal's first ones (see
    // `hit_keys.wgsl:opaque3`), so the trace sees the bits of a ray read
    // from memory.
    let z = vec3<u32>(range.pad0);
    let origin = bitcast<vec3<f32>>(bitcast<vec3<u32>>(made.origin) ^ z);
    let dir = bitcast<vec3<f32>>(bitcast<vec3<u32>>(made.dir) ^ z);
    let t_max = bitcast<f32>(bitcast<u32>(made.t_max) ^ range.pad0);
    let ray = AoRay(origin, t_max, dir, h);
    // Bit 1: cast (t_max > 0, the report's ao_rays); bit 0: occluded.
    occluded[i] = trace_ray(ray).x | select(0u, 2u, ray.t_max > 0.0);
}

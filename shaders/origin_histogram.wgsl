// requires: shared/dispatch.wgsl shared/rays.wgsl shared/sampling.wgsl shared/keys.wgsl shared/key_hash.wgsl
// The histogram of the AO ray origins over their box (extension E10, the
// quantile origin grid): per axis, how many hit points' origins
// offset_ray_origin(position, geometric_normal) fall in each of 1024 even
// bins of translate_box's coordinate (bin min(2^20 - 1, floor(t 2^20)) >>
// 10), accumulated into histogram[a * 1024 + bin]. One origin per hit, as
// `hit_aabb.wgsl`: every AO ray of a hit has the hit's origin. The host
// turns the counts into the grid's table
// (rayorder_core::origin_grid::OriginGridTable::from_histogram).
// CPU twin: `rayorder_core::passes::origin_histogram`.
//
// Each work group counts HIST_ITEMS x 256 hits in work-group memory (3 x
// 1024 counters, 12 KiB) and adds its non-zero counters to the global
// histogram: one global atomic per occupied bin and group instead of three
// per hit (a frame's origins crowd into few bins).

const HIST_BINS: u32 = 1024u;
const HIST_ITEMS: u32 = 16u;

@group(0) @binding(2) var<uniform> batch: KeyBatch;
@group(0) @binding(13) var<storage, read> points: array<vec4<f32>>;
@group(0) @binding(14) var<storage, read_write> histogram: array<atomic<u32>, 3072>;

var<workgroup> counts: array<atomic<u32>, 3072>;

// The bin of box coordinate t.
fn hist_bin(t: f32) -> u32 {
    return min(u32(max(t * 1048576.0, 0.0)), 1048575u) >> 10u;
}

// Bindings 0, 2, 13, 14: params (the box; its grid unused), batch (count
// = hit points, offset = first hit; pad0 = 0), points, histogram.
@compute @workgroup_size(256)
fn build(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
         @builtin(local_invocation_index) li: u32) {
    for (var i = li; i < 3u * HIST_BINS; i += 256u) {
        atomicStore(&counts[i], 0u);
    }
    workgroupBarrier();
    let base = linear_group(wg, nwg) * (256u * HIST_ITEMS);
    for (var k = 0u; k < HIST_ITEMS; k++) {
        let i = base + k * 256u + li;
        if (i < batch.count) {
            let h = batch.offset + i;
            let p = hit_point_of_rows(points[3u * h], points[3u * h + 1u], points[3u * h + 2u]);
            // Through an integer operation (pad0 is 0): the origin's last
            // operations are never fused with translate_box's.
            let o = bitcast<vec3<f32>>(bitcast<vec3<u32>>(offset_ray_origin(p.position, p.geometric_normal))
                ^ vec3<u32>(batch.pad0));
            let t = translate_box(o);
            atomicAdd(&counts[hist_bin(t.x)], 1u);
            atomicAdd(&counts[HIST_BINS + hist_bin(t.y)], 1u);
            atomicAdd(&counts[2u * HIST_BINS + hist_bin(t.z)], 1u);
        }
    }
    workgroupBarrier();
    for (var i = li; i < 3u * HIST_BINS; i += 256u) {
        let c = atomicLoad(&counts[i]);
        if (c != 0u) {
            atomicAdd(&histogram[i], c);
        }
    }
}

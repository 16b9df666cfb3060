// requires: shared/dispatch.wgsl shared/rays.wgsl shared/range.wgsl
// AO accumulation (spec section 4), one traced batch per dispatch. CPU
// twin: `rayorder_core::passes::ao_accumulate` (which clears `visible`
// first; on the GPU the pipeline clears it once per frame and every batch
// adds to it).
//
// For i < range.count: visible[rays[i].hit] += 1 when occluded[i] == 0.
// Integer counts, so the result does not depend on the order in which the
// rays were traced. Also counts the cast rays (t_max > 0) of the batch into
// counters[0] (one atomic per work group), for the report's `ao_rays`.

@group(0) @binding(0) var<uniform> range: Range;
@group(0) @binding(1) var<storage, read> rays: array<AoRay>;
@group(0) @binding(2) var<storage, read> occluded: array<u32>;
@group(0) @binding(3) var<storage, read_write> visible: array<atomic<u32>>;
@group(0) @binding(4) var<storage, read_write> counters: array<atomic<u32>>;

var<workgroup> cast_in_group: atomic<u32>;

@compute @workgroup_size(256)
fn main(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
        @builtin(local_invocation_index) li: u32) {
    if (li == 0u) {
        atomicStore(&cast_in_group, 0u);
    }
    workgroupBarrier();
    let i = linear_group(wg, nwg) * 256u + li;
    if (i < range.count) {
        let ray = rays[i];
        if (occluded[i] == 0u) {
            atomicAdd(&visible[ray.hit], 1u);
        }
        if (ray.t_max > 0.0) {
            atomicAdd(&cast_in_group, 1u);
        }
    }
    workgroupBarrier();
    if (li == 0u) {
        let n = atomicLoad(&cast_in_group);
        if (n != 0u) {
            atomicAdd(&counters[0], n);
        }
    }
}

// requires: shared/dispatch.wgsl shared/rays.wgsl shared/range.wgsl
// AO accumulation (spec section 4), one traced batch per dispatch. CPU
// twin of `main`: `rayorder_core::passes::ao_accumulate` (which clears `visible`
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

@group(0) @binding(5) var<uniform> ao: AoParams;
@group(0) @binding(6) var<storage, read> perm: array<u32>;

// Entry `sorted`, after `any_hit.wgsl:sorted` (CPU twin:
// `rayorder_core::passes::ao_accumulate_sorted`): position i < range.count
// is slot perm[range.first + i] of hit slot / N, and occluded[i] its code
// (bit 0 occluded, bit 1 cast), so no ray record is read.
// Bindings: 0 range, 2 occluded, 3 visible, 4 counters, 5 ao, 6 perm.
@compute @workgroup_size(256)
fn sorted(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
          @builtin(local_invocation_index) li: u32) {
    if (li == 0u) {
        atomicStore(&cast_in_group, 0u);
    }
    workgroupBarrier();
    let i = linear_group(wg, nwg) * 256u + li;
    if (i < range.count) {
        let code = occluded[i];
        if ((code & 1u) == 0u) {
            atomicAdd(&visible[slot_hit_sample(perm[range.first + i], ao.spp).x], 1u);
        }
        if ((code & 2u) != 0u) {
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

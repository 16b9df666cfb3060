// requires: shared/dispatch.wgsl shared/rays.wgsl shared/sampling.wgsl shared/lights.wgsl
// Shadow-ray generation (docs/spec-extensions.md E2), one batch per
// dispatch. CPU twin: `rayorder_core::passes::shadow_rays`.
//
// rays[i] = the shadow ray of slot s = params.first + i, i < params.count;
// slot s is hit h and light l as `shadow_split` says (light-major for
// static-3d, pixel-major otherwise), and the ray's `hit` field is s. The
// rays cast (t_max > 0) are added to counters[0], one atomic per group.
// The rays are traced by any_hit.wgsl (entry `linear`), as AO rays are.
//
// The dynamic orders (hash32, hash192, csd32) sort the shadow rays by their
// own keys (keys.wgsl over the `main` output) and trace them sorted:
// entry `gather` regenerates rays[i] = the ray of slot perm[first + i] (the
// same bits as `main`; the frame's shadow rays need not fit one binding),
// and entry `scatter` puts each traced ray's flag back at its slot,
// occluded[rays[i].hit] = flags[i]. CPU twins: `rayorder_core::passes::
// shadow_gather` and `shadow_scatter`.

@group(0) @binding(0) var<uniform> params: ShadowParams;
@group(0) @binding(1) var<storage, read> lights: array<GpuLight>;
@group(0) @binding(2) var<storage, read> points: array<HitPoint>;
@group(0) @binding(3) var<storage, read_write> rays: array<AoRay>;
@group(0) @binding(4) var<storage, read_write> counters: array<atomic<u32>>;

// Entry `gather`: the sorted slot order (a permutation of the slots).
@group(0) @binding(5) var<storage, read> perm: array<u32>;
// Entry `scatter`: the flags of the traced batch, and every slot's flag.
@group(0) @binding(6) var<storage, read> flags: array<u32>;
@group(0) @binding(7) var<storage, read_write> occluded: array<u32>;

var<workgroup> cast_in_group: atomic<u32>;

@compute @workgroup_size(256)
fn main(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
        @builtin(local_invocation_index) li: u32) {
    if (li == 0u) {
        atomicStore(&cast_in_group, 0u);
    }
    workgroupBarrier();
    let i = linear_group(wg, nwg) * 256u + li;
    if (i < params.count) {
        let slot = params.first + i;
        let hl = shadow_split(params, slot);
        let ray = shadow_ray(lights[hl.y], points[hl.x], slot);
        rays[i] = ray;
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

// Bindings 0, 1, 2, 3, 5.
@compute @workgroup_size(256)
fn gather(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
          @builtin(local_invocation_index) li: u32) {
    let i = linear_group(wg, nwg) * 256u + li;
    if (i >= params.count) {
        return;
    }
    let slot = perm[params.first + i];
    let hl = shadow_split(params, slot);
    rays[i] = shadow_ray(lights[hl.y], points[hl.x], slot);
}

// Bindings 0, 3, 6, 7. Slots are distinct: no two lanes write one flag.
@compute @workgroup_size(256)
fn scatter(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
           @builtin(local_invocation_index) li: u32) {
    let i = linear_group(wg, nwg) * 256u + li;
    if (i >= params.count) {
        return;
    }
    let slot = rays[i].hit;
    if (slot < arrayLength(&occluded)) {
        occluded[slot] = flags[i];
    }
}

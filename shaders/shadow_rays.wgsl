// requires: shared/dispatch.wgsl shared/rays.wgsl shared/sampling.wgsl shared/lights.wgsl
// Shadow-ray generation (docs/spec-extensions.md E2), one batch per
// dispatch. CPU twin: `rayorder_core::passes::shadow_rays`.
//
// rays[i] = the shadow ray of slot s = params.first + i, i < params.count;
// slot s is hit h and light l as `shadow_split` says (light-major for
// static-3d, pixel-major otherwise), and the ray's `hit` field is s. The
// rays cast (t_max > 0) are added to counters[0], one atomic per group.
// The rays are traced by any_hit.wgsl (entry `linear`), as AO rays are.

@group(0) @binding(0) var<uniform> params: ShadowParams;
@group(0) @binding(1) var<storage, read> lights: array<GpuLight>;
@group(0) @binding(2) var<storage, read> points: array<HitPoint>;
@group(0) @binding(3) var<storage, read_write> rays: array<AoRay>;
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

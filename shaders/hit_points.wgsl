// requires: shared/dispatch.wgsl shared/rays.wgsl shared/range.wgsl
// The hit-point frame of every hit pixel (spec section 3). CPU twin:
// `rayorder_core::passes::hit_points` (`rayorder_core::frame::hit_point`
// per point).
//
// - P = (1 - u - v) v0 + u v1 + v v2 from the barycentrics;
// - ng = normalize(cross(v1 - v0, v2 - v0)), flipped when dot(ng, dir) > 0;
// - ns the normalised barycentric blend of the raw corner normals when the
//   triangle has them (a blend of zero or non-finite length falls back to
//   ng), else ng; flipped when dot(ns, ng) < 0;
// - cos_view = max(0, dot(ns, -dir));
// - pixel = the primary ray's hit field, the frame pixel index.

const F32_MAX: f32 = 3.40282347e38;

@group(0) @binding(0) var<uniform> range: Range;
@group(0) @binding(1) var<storage, read> surface: array<SurfaceTriangle>;
@group(0) @binding(2) var<storage, read> primary_hits: array<PrimaryHit>;
@group(0) @binding(3) var<storage, read> primary_rays: array<AoRay>;
@group(0) @binding(4) var<storage, read> hit_pixels: array<u32>;
@group(0) @binding(5) var<storage, read_write> points: array<HitPoint>;

@compute @workgroup_size(256)
fn main(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
        @builtin(local_invocation_index) li: u32) {
    let i = linear_group(wg, nwg) * 256u + li;
    if (i >= range.count) {
        return;
    }
    let p = hit_pixels[i];
    let hit = primary_hits[p];
    let tri = surface[hit.prim];
    let ray = primary_rays[p];
    let dir = ray.dir;
    let w = 1.0 - hit.u - hit.v;
    let position = w * tri.v0 + hit.u * tri.v1 + hit.v * tri.v2;
    // normalize and length written out as the CPU twin computes them
    // (glam: v * (1 / sqrt(x*x + y*y + z*z))), not with the built-ins, whose
    // lowering may approximate the reciprocal square root.
    let c = cross(tri.v1 - tri.v0, tri.v2 - tri.v0);
    var ng = c * (1.0 / sqrt(c.x * c.x + c.y * c.y + c.z * c.z));
    if (dot(ng, dir) > 0.0) {
        ng = -ng;
    }
    var ns = ng;
    if (tri.has_normals != 0u) {
        let blend = w * tri.n0 + hit.u * tri.n1 + hit.v * tri.n2;
        let len = sqrt(blend.x * blend.x + blend.y * blend.y + blend.z * blend.z);
        // len > 0 and finite (NaN fails both comparisons).
        if (len > 0.0 && len <= F32_MAX) {
            ns = blend / len;
        }
    }
    if (dot(ns, ng) < 0.0) {
        ns = -ns;
    }
    // The frame pixel index the primary ray carries (extension E6).
    points[i] = HitPoint(position, ray.hit, ng, tri.material, ns, max(dot(ns, -dir), 0.0));
}

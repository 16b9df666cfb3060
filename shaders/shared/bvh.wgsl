// The flat BVH layout and the traversal shared by the trace passes
// (`closest_hit.wgsl`, `any_hit.wgsl`).
//
// Keep in sync with `crates/core/src/bvh.rs`: the same two buffers in
// binding order (nodes, then triangles), the same records (rows of 16
// bytes), and the same traversal steps as `rayorder_core::bvh::traverse`
// (near child first, child 0 on a tie; the far child re-checked against
// the shortened bound), so that a GPU result equals its CPU twin's bit for
// bit wherever the driver contracts no multiply-add differently (spec 5a).
//
// Contract (spec sections 2 and 4): closest hit over t in (0, inf), both
// faces; any hit on either face inside (0, t_max].
//
// The buffers are bound as arrays of vec4 and a record is read as whole
// rows (4 vec4 loads per node, 3 per triangle): lavapipe issues loads lane
// by lane, so fewer and wider loads are faster than one per struct field.

// A BVH2 node holding both children's boxes (64 bytes). Keep in sync with
// `rayorder_core::bvh::BvhNode`. Slot i is (lo_i, child_i, hi_i, count_i):
// a leaf (count > 0, child = first triangle), an inner node (count == 0,
// child = node index) or empty (count == 0, child == BVH_INVALID, inverted
// box, never entered by a finite ray). The root is node 0.
struct BvhNode {
    lo0: vec3<f32>,
    child0: u32,
    hi0: vec3<f32>,
    count0: u32,
    lo1: vec3<f32>,
    child1: u32,
    hi1: vec3<f32>,
    count1: u32,
}

// A triangle in leaf order (48 bytes): the scene's vertices bit for bit
// and the original (scene) index. Keep in sync with
// `rayorder_core::bvh::BvhTriangle`.
struct BvhTriangle {
    v0: vec3<f32>,
    prim: u32,
    v1: vec3<f32>,
    pad1: u32,
    v2: vec3<f32>,
    pad2: u32,
}

// `child` of an empty slot (`rayorder_core::bvh::INVALID`).
const BVH_INVALID: u32 = 0xffffffffu;

// Entries of the traversal stack (`rayorder_core::bvh::STACK_SIZE`). A
// validated layout is at most this deep (root = depth 1), so the stack
// holds at most BVH_STACK_SIZE - 1 entries.
const BVH_STACK_SIZE: u32 = 64u;

// Stack entries kept in registers (s0..s3 in `bvh_traverse`).
const BVH_REG_STACK: u32 = 4u;

// `rayorder_core::bvh::FAR_PAD`: 1 + 2 ulp(1) = 1 + 2^-22 (exact in f32),
// Ize's widening of a box's exit distance ("Robust BVH Ray Traversal",
// JCGT 2013).
const BVH_FAR_PAD: f32 = 1.0000002384185791015625;

// +inf (WGSL has no infinity literal).
const BVH_INF_BITS: u32 = 0x7f800000u;

@group(0) @binding(0) var<storage, read> bvh_nodes: array<vec4<f32>>;
@group(0) @binding(1) var<storage, read> bvh_tris: array<vec4<f32>>;

// Node `i` as 4 vec4 loads.
fn bvh_load_node(i: u32) -> BvhNode {
    let b = i * 4u;
    let r0 = bvh_nodes[b];
    let r1 = bvh_nodes[b + 1u];
    let r2 = bvh_nodes[b + 2u];
    let r3 = bvh_nodes[b + 3u];
    return BvhNode(r0.xyz, bitcast<u32>(r0.w), r1.xyz, bitcast<u32>(r1.w),
                   r2.xyz, bitcast<u32>(r2.w), r3.xyz, bitcast<u32>(r3.w));
}

// Triangle `i` as 3 vec4 loads.
fn bvh_load_triangle(i: u32) -> BvhTriangle {
    let b = i * 3u;
    let r0 = bvh_tris[b];
    let r1 = bvh_tris[b + 1u];
    let r2 = bvh_tris[b + 2u];
    return BvhTriangle(r0.xyz, bitcast<u32>(r0.w), r1.xyz, bitcast<u32>(r1.w), r2.xyz, bitcast<u32>(r2.w));
}

// Whether every component is finite (exponent bits not all set), tested on
// the bits so that no compiler assumption about NaN can fold it away.
fn bvh_finite3(x: vec3<f32>) -> bool {
    return all((bitcast<vec3<u32>>(x) & vec3<u32>(BVH_INF_BITS)) != vec3<u32>(BVH_INF_BITS));
}

// glam's `Vec3::cross` and `Vec3::dot`, term for term in the same order
// (WGSL's built-ins leave the order to the driver).
fn bvh_cross(a: vec3<f32>, b: vec3<f32>) -> vec3<f32> {
    return vec3<f32>(a.y * b.z - b.y * a.z, a.z * b.x - b.z * a.x, a.x * b.y - b.x * a.y);
}

fn bvh_dot(a: vec3<f32>, b: vec3<f32>) -> f32 {
    return a.x * b.x + a.y * b.y + a.z * b.z;
}

// Möller-Trumbore (1997; the paper's section 5) without culling, as
// `rayorder_core::bvh::intersect_triangle`: det compared with 0 exactly (no
// epsilon), inclusive edges (u >= 0, v >= 0, u + v <= 1, so a ray through
// a shared edge hits both triangles), any NaN a miss. Returns (t, u, v);
// t = -1 on a miss, which every caller's `t > 0` rejects. t itself is not
// range-checked.
fn bvh_intersect(tri: BvhTriangle, origin: vec3<f32>, dir: vec3<f32>) -> vec3<f32> {
    let e1 = tri.v1 - tri.v0;
    let e2 = tri.v2 - tri.v0;
    let p = bvh_cross(dir, e2);
    let det = bvh_dot(e1, p);
    let inv_det = 1.0 / det;
    let s = origin - tri.v0;
    let u = bvh_dot(s, p) * inv_det;
    let q = bvh_cross(s, e1);
    let v = bvh_dot(dir, q) * inv_det;
    let t = bvh_dot(e2, q) * inv_det;
    // Non-short-circuit `&`: one mask, no branches. Comparisons with NaN are false.
    let inside = (det != 0.0) & (u >= 0.0) & (u <= 1.0) & (v >= 0.0) & (u + v <= 1.0);
    return vec3<f32>(select(-1.0, t, inside), u, v);
}

// A ray prepared for slab tests (`rayorder_core::bvh::SlabRay`): inv_dir =
// 1 / dir per axis (a +0 or -0 component gives +inf or -inf) and, per axis,
// whether the ray enters through the box's hi plane (sign bit of inv_dir).
struct BvhSlabRay {
    origin: vec3<f32>,
    inv_dir: vec3<f32>,
    negative: vec3<bool>,
}

fn bvh_slab_ray(origin: vec3<f32>, dir: vec3<f32>) -> BvhSlabRay {
    let inv_dir = vec3<f32>(1.0) / dir;
    let negative = (bitcast<vec3<u32>>(inv_dir) & vec3<u32>(0x80000000u)) != vec3<u32>(0u);
    return BvhSlabRay(origin, inv_dir, negative);
}

// max(acc, t) and min(acc, t) that keep `acc` when t is NaN, written as
// explicit selects (WGSL's min and max leave NaN unspecified).
fn bvh_max_keep(acc: f32, t: f32) -> f32 {
    return select(acc, t, t > acc);
}

fn bvh_min_keep(acc: f32, t: f32) -> f32 {
    return select(acc, t, t < acc);
}

// Robust slab test (Williams et al. 2005; Ize 2013), as
// `rayorder_core::bvh::ray_box`, against the closed interval
// [t_min, t_max] with t_min >= 0: the near plane of each axis chosen by the
// sign of inv_dir (an inverted, empty box gives near = +inf), NaN plane
// distances (0 * inf) ignored, the exit distance of each axis times
// BVH_FAR_PAD. Returns the entry distance max(t_min, near) >= 0 when the
// interval meets the box, else -1.
fn bvh_ray_box(lo: vec3<f32>, hi: vec3<f32>, ray: BvhSlabRay, t_min: f32, t_max: f32) -> f32 {
    let n = select(lo, hi, ray.negative);
    let f = select(hi, lo, ray.negative);
    let tn = (n - ray.origin) * ray.inv_dir;
    let tf = (f - ray.origin) * ray.inv_dir * BVH_FAR_PAD;
    let near = bvh_max_keep(bvh_max_keep(bvh_max_keep(t_min, tn.x), tn.y), tn.z);
    let far = bvh_min_keep(bvh_min_keep(bvh_min_keep(t_max, tf.x), tf.y), tf.z);
    return select(-1.0, near, near <= far);
}

// What a traversal found, and the work it did
// (`rayorder_core::bvh::TraversalCounts`: node fetches, triangle tests).
struct BvhTrace {
    t: f32,
    u: f32,
    v: f32,
    prim: u32,
    node_visits: u32,
    triangle_tests: u32,
}

// The stack traversal of `rayorder_core::bvh::traverse`, step for step.
// `any_hit` false: closest hit over (0, t_max) (t_max = inf for primary
// rays). `any_hit` true: stops at the first hit in (0, t_max]; an empty
// interval (t_max <= 0 or NaN) hits nothing. A ray with a non-finite
// component hits nothing. `prim` is MISS (0xffffffff) when nothing was hit;
// a miss keeps t = t_max (closest) or inf (any), u = v = 0.
//
// Per node: test both child boxes against [0, bound] (bound = best t so
// far, or t_max); visit the entered children near first (child 0 on a
// tie); a leaf child is intersected at once, an inner one is descended
// into, the far one pushed when both are inner; the far child is skipped
// if a near leaf shortened the bound past its entry.
//
// Every call site passes a literal `any_hit`, and the driver inlines and
// specialises the function. The node and triangle indices come from a
// layout checked by `rayorder_core::bvh::validate` (in range, a tree, at
// most BVH_STACK_SIZE deep), so the loop ends and the stack never overflows.
fn bvh_traverse(origin: vec3<f32>, dir: vec3<f32>, t_max: f32, any_hit: bool) -> BvhTrace {
    var best = BvhTrace(bitcast<f32>(BVH_INF_BITS), 0.0, 0.0, 0xffffffffu, 0u, 0u);
    if (!bvh_finite3(origin) || !bvh_finite3(dir)) {
        return best;
    }
    if (any_hit) {
        if (!(t_max > 0.0)) {
            return best;
        }
    } else {
        best.t = t_max;
    }
    var bound = t_max;
    let ray = bvh_slab_ray(origin, dir);
    // The stack's top BVH_REG_STACK entries live in registers (s0 = top):
    // a variable-indexed private array is slow on SIMD-on-CPU drivers
    // (lavapipe keeps it in memory and stores lane by lane) and costs
    // local memory traffic on GPUs, while AO rays rarely stack more than a
    // few nodes. Deeper entries spill to `stack`: logical entry e (0 =
    // bottom) sits in stack[e] once it is BVH_REG_STACK or more below the
    // top. The order of pushes and pops is the twin's, unchanged.
    var stack: array<u32, BVH_STACK_SIZE>;
    var sp = 0u;
    var s0 = 0u;
    var s1 = 0u;
    var s2 = 0u;
    var s3 = 0u;
    var node_index = 0u;
    loop {
        let node = bvh_load_node(node_index);
        best.node_visits += 1u;
        let d0 = bvh_ray_box(node.lo0, node.hi0, ray, 0.0, bound);
        let d1 = bvh_ray_box(node.lo1, node.hi1, ray, 0.0, bound);
        let h0 = d0 >= 0.0;
        let h1 = d1 >= 0.0;
        // Child 1 goes first when it alone is entered, or both are and it is nearer.
        let swap = h1 & (!h0 | (d1 < d0));
        let near_child = select(node.child0, node.child1, swap);
        let near_count = select(node.count0, node.count1, swap);
        let far_child = select(node.child1, node.child0, swap);
        let far_count = select(node.count1, node.count0, swap);
        let far_entry = select(d1, d0, swap);
        let entered = u32(h0) + u32(h1);
        var next0 = 0u;
        var next1 = 0u;
        var n_next = 0u;
        for (var j = 0u; j < entered; j += 1u) {
            let child = select(near_child, far_child, j == 1u);
            let count = select(near_count, far_count, j == 1u);
            // The near child's entry is <= the bound it was tested against;
            // the far one is re-checked after a near leaf shortened it.
            if (j == 1u && far_entry > bound) {
                continue;
            }
            if (count > 0u) {
                let end = child + count;
                for (var i = child; i < end; i += 1u) {
                    let tri = bvh_load_triangle(i);
                    best.triangle_tests += 1u;
                    let h = bvh_intersect(tri, origin, dir);
                    if (any_hit) {
                        if (h.x > 0.0 && h.x <= t_max) {
                            best.t = h.x;
                            best.u = h.y;
                            best.v = h.z;
                            best.prim = tri.prim;
                            return best;
                        }
                    } else if (h.x > 0.0 && h.x < best.t) {
                        best.t = h.x;
                        best.u = h.y;
                        best.v = h.z;
                        best.prim = tri.prim;
                        bound = h.x;
                    }
                }
            } else {
                if (n_next == 0u) {
                    next0 = child;
                } else {
                    next1 = child;
                }
                n_next += 1u;
            }
        }
        if (n_next == 0u) {
            if (sp == 0u) {
                break;
            }
            node_index = s0;
            s0 = s1;
            s1 = s2;
            s2 = s3;
            if (sp > BVH_REG_STACK) {
                s3 = stack[sp - BVH_REG_STACK - 1u];
            }
            sp -= 1u;
        } else if (n_next == 1u) {
            node_index = next0;
        } else {
            if (sp >= BVH_REG_STACK) {
                stack[sp - BVH_REG_STACK] = s3;
            }
            s3 = s2;
            s2 = s1;
            s1 = s0;
            s0 = next1;
            sp += 1u;
            node_index = next0;
        }
    }
    return best;
}

// The uniform of the trace passes. Keep in sync with
// `crates/gpu/src/passes/trace.rs` (TraceParams). `count`: rays of a 1-D
// dispatch; the rest describe the static-3d grid of `any_hit.wgsl:grid_3d`.
struct TraceParams {
    count: u32,
    width: u32,
    height: u32,
    hit_count: u32,
    k0: u32,
    k_count: u32,
    pad0: u32,
    pad1: u32,
}

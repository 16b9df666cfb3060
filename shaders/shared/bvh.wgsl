// The binary BVH layout and its traversal (`bvh_traverse`), one of the two
// layout files a trace pass compiles against (the other is
// shared/cwbvh.wgsl; what both share is in shared/trace.wgsl, which must
// come first). Mirrors `crates/core/src/bvh/` (layout.rs, traverse.rs):
// node buffer at binding 0 (declared in `crates/gpu/src/passes/trace.rs`)
// and the same traversal steps as `rayorder_core::bvh::traverse` (near
// child first, child 0 on a tie; the far child re-checked against the
// shortened bound).

// A BVH2 node holding both children's boxes (64 bytes), mirroring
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

// `child` of an empty slot (`rayorder_core::bvh::INVALID`).
const BVH_INVALID: u32 = 0xffffffffu;

@group(0) @binding(0) var<storage, read> bvh_nodes: array<vec4<f32>>;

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

// The stack traversal of `rayorder_core::bvh::traverse`, step for step.
// `intersector`: BVH_WATERTIGHT (`intersect_watertight`, the default) or
// BVH_MOLLER_TRUMBORE (`intersect_triangle`).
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
fn bvh_traverse(origin: vec3<f32>, dir: vec3<f32>, t_max: f32, any_hit: bool, intersector: u32) -> BvhTrace {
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
    // The end of the interval boxes are culled against: the best t so far
    // (closest) or t_max (any), widened by BVH_BOUND_PAD.
    var bound = t_max * BVH_BOUND_PAD;
    let ray = bvh_slab_ray(origin, dir);
    let wt_ray = bvh_wt_ray(origin, dir);
    // Uniform across the dispatch (a TraceParams field), so this branch
    // never diverges.
    let watertight = intersector == BVH_WATERTIGHT;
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
                    var h: vec3<f32>;
                    if (watertight) {
                        h = bvh_intersect_watertight(tri, wt_ray);
                    } else {
                        h = bvh_intersect(tri, origin, dir);
                    }
                    if (any_hit) {
                        if (h.x > 0.0 && h.x <= t_max) {
                            best.t = h.x;
                            best.u = h.y;
                            best.v = h.z;
                            best.prim = tri.prim;
                            return best;
                        }
                    } else if (h.x > 0.0 && h.x < t_max && (h.x < best.t || (h.x == best.t && tri.prim < best.prim))) {
                        // A tie in t goes to the lower scene index (contract section 2).
                        best.t = h.x;
                        best.u = h.y;
                        best.v = h.z;
                        best.prim = tri.prim;
                        bound = h.x * BVH_BOUND_PAD;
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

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
// most `rayorder_core::bvh::STACK_SIZE` = 64 deep, root = depth 1), so the
// loop ends and the stack, 63 entries, never overflows.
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
    // The stack, 63 entries, lives in registers s0
    // (top) to s62, shifted on every push and pop: no private array. On a
    // SIMD-on-CPU driver (lavapipe) a variable-indexed private array is
    // stored and loaded lane by lane, and a branch's body runs whether or
    // not a lane takes it, so a spill to an array behind `sp >= 4` cost
    // every push and pop a scattered store and a gathered load, while the
    // shifts are whole-vector selects: this pass runs 1.10-1.21x faster
    // than with 4 registers and the array
    // (docs/trace-variants/register-stack.txt). The order of pushes and
    // pops is the twin's, unchanged.
    var sp = 0u;
    var s0 = 0u;
    var s1 = 0u;
    var s2 = 0u;
    var s3 = 0u;
    var s4 = 0u;
    var s5 = 0u;
    var s6 = 0u;
    var s7 = 0u;
    var s8 = 0u;
    var s9 = 0u;
    var s10 = 0u;
    var s11 = 0u;
    var s12 = 0u;
    var s13 = 0u;
    var s14 = 0u;
    var s15 = 0u;
    var s16 = 0u;
    var s17 = 0u;
    var s18 = 0u;
    var s19 = 0u;
    var s20 = 0u;
    var s21 = 0u;
    var s22 = 0u;
    var s23 = 0u;
    var s24 = 0u;
    var s25 = 0u;
    var s26 = 0u;
    var s27 = 0u;
    var s28 = 0u;
    var s29 = 0u;
    var s30 = 0u;
    var s31 = 0u;
    var s32 = 0u;
    var s33 = 0u;
    var s34 = 0u;
    var s35 = 0u;
    var s36 = 0u;
    var s37 = 0u;
    var s38 = 0u;
    var s39 = 0u;
    var s40 = 0u;
    var s41 = 0u;
    var s42 = 0u;
    var s43 = 0u;
    var s44 = 0u;
    var s45 = 0u;
    var s46 = 0u;
    var s47 = 0u;
    var s48 = 0u;
    var s49 = 0u;
    var s50 = 0u;
    var s51 = 0u;
    var s52 = 0u;
    var s53 = 0u;
    var s54 = 0u;
    var s55 = 0u;
    var s56 = 0u;
    var s57 = 0u;
    var s58 = 0u;
    var s59 = 0u;
    var s60 = 0u;
    var s61 = 0u;
    var s62 = 0u;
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
            s3 = s4;
            s4 = s5;
            s5 = s6;
            s6 = s7;
            s7 = s8;
            s8 = s9;
            s9 = s10;
            s10 = s11;
            s11 = s12;
            s12 = s13;
            s13 = s14;
            s14 = s15;
            s15 = s16;
            s16 = s17;
            s17 = s18;
            s18 = s19;
            s19 = s20;
            s20 = s21;
            s21 = s22;
            s22 = s23;
            s23 = s24;
            s24 = s25;
            s25 = s26;
            s26 = s27;
            s27 = s28;
            s28 = s29;
            s29 = s30;
            s30 = s31;
            s31 = s32;
            s32 = s33;
            s33 = s34;
            s34 = s35;
            s35 = s36;
            s36 = s37;
            s37 = s38;
            s38 = s39;
            s39 = s40;
            s40 = s41;
            s41 = s42;
            s42 = s43;
            s43 = s44;
            s44 = s45;
            s45 = s46;
            s46 = s47;
            s47 = s48;
            s48 = s49;
            s49 = s50;
            s50 = s51;
            s51 = s52;
            s52 = s53;
            s53 = s54;
            s54 = s55;
            s55 = s56;
            s56 = s57;
            s57 = s58;
            s58 = s59;
            s59 = s60;
            s60 = s61;
            s61 = s62;
            sp -= 1u;
        } else if (n_next == 1u) {
            node_index = next0;
        } else {
            s62 = s61;
            s61 = s60;
            s60 = s59;
            s59 = s58;
            s58 = s57;
            s57 = s56;
            s56 = s55;
            s55 = s54;
            s54 = s53;
            s53 = s52;
            s52 = s51;
            s51 = s50;
            s50 = s49;
            s49 = s48;
            s48 = s47;
            s47 = s46;
            s46 = s45;
            s45 = s44;
            s44 = s43;
            s43 = s42;
            s42 = s41;
            s41 = s40;
            s40 = s39;
            s39 = s38;
            s38 = s37;
            s37 = s36;
            s36 = s35;
            s35 = s34;
            s34 = s33;
            s33 = s32;
            s32 = s31;
            s31 = s30;
            s30 = s29;
            s29 = s28;
            s28 = s27;
            s27 = s26;
            s26 = s25;
            s25 = s24;
            s24 = s23;
            s23 = s22;
            s22 = s21;
            s21 = s20;
            s20 = s19;
            s19 = s18;
            s18 = s17;
            s17 = s16;
            s16 = s15;
            s15 = s14;
            s14 = s13;
            s13 = s12;
            s12 = s11;
            s11 = s10;
            s10 = s9;
            s9 = s8;
            s8 = s7;
            s7 = s6;
            s6 = s5;
            s5 = s4;
            s4 = s3;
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

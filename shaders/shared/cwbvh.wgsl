// The compressed wide BVH layout (CWBVH: Ylitie, Karras and Laine,
// "Efficient Incoherent Ray Traversal on GPUs Through Compressed Wide
// BVHs", HPG 2017) and its traversal (`bvh_traverse`), one of the two
// layout files a trace pass compiles against (the other is
// shared/bvh.wgsl; shared/trace.wgsl, which must come first, holds what
// both share). Mirrors `crates/core/src/bvh/cwbvh.rs` (the record) and
// `crates/core/src/bvh/cwbvh_traverse.rs` (`traverse_cwbvh`, the CPU twin,
// step for step: the same hits and, counted, the same node count).

// A node is 80 bytes, five rows of vec4<u32> (`rayorder_core::bvh::CwbvhNode`):
//   r0: p.x, p.y, p.z (f32 bits), e.x | e.y << 8 | e.z << 16 | imask << 24
//   r1: child_base, prim_base, child_meta[0..4], child_meta[4..8]
//   r2: q_lo_x[0..4], q_lo_x[4..8], q_hi_x[0..4], q_hi_x[4..8]
//   r3, r4: the same for y and z
// (byte j of a word is slot 4 * word + j). The root is node 0.
@group(0) @binding(0) var<storage, read> bvh_nodes: array<vec4<u32>>;

// The four quantized planes of one word (byte j = slot 4 * half + j) as floats.
fn cwbvh_bytes(w: u32) -> vec4<f32> {
    return vec4<f32>((vec4<u32>(w) >> vec4<u32>(0u, 8u, 16u, 24u)) & vec4<u32>(0xffu));
}

// `bvh_max_keep` and `bvh_min_keep` on four lanes: NaN distances ignored.
fn cwbvh_max_keep4(acc: vec4<f32>, t: vec4<f32>) -> vec4<f32> {
    return select(acc, t, t > acc);
}

fn cwbvh_min_keep4(acc: vec4<f32>, t: vec4<f32>) -> vec4<f32> {
    return select(acc, t, t < acc);
}

// The slab distances of one axis for four children: the near and far
// dequantized planes (`CwbvhNode::child_box`: p + step * q, where step * q
// is exact, so a fused multiply-add rounds the same), then `bvh_ray_box`'s
// (plane - origin) * inv_dir, the far one times BVH_FAR_PAD.
fn cwbvh_axis(near_q: u32, far_q: u32, p: f32, step: f32, o: f32, inv: f32) -> array<vec4<f32>, 2> {
    let n = vec4<f32>(p) + vec4<f32>(step) * cwbvh_bytes(near_q);
    let f = vec4<f32>(p) + vec4<f32>(step) * cwbvh_bytes(far_q);
    return array<vec4<f32>, 2>((n - vec4<f32>(o)) * inv, (f - vec4<f32>(o)) * inv * BVH_FAR_PAD);
}

// The hit bits of the four slots 4 * half .. 4 * half + 3
// (`cwbvh_node_hits`, on four lanes without branches): each entered
// non-empty slot's inner bit 24 + (slot ^ octant) or its leaf's triangle
// bits offset .. offset + count (the unary count, 1, 3 or 7, shifted).
// `lo` and `hi` are the slots' q_lo and q_hi words per axis; the box test is
// `bvh_ray_box(lo, hi, ray, 0, bound)` term for term, so each lane's
// decision is the CPU twin's bit for bit.
fn cwbvh_half_hits(half: u32, metas: u32, lo: vec3<u32>, hi: vec3<u32>, imask: u32, p: vec3<f32>,
                   step: vec3<f32>, ray: BvhSlabRay, octant: u32, bound: f32) -> u32 {
    let nq = select(lo, hi, ray.negative);
    let fq = select(hi, lo, ray.negative);
    let x = cwbvh_axis(nq.x, fq.x, p.x, step.x, ray.origin.x, ray.inv_dir.x);
    let y = cwbvh_axis(nq.y, fq.y, p.y, step.y, ray.origin.y, ray.inv_dir.y);
    let z = cwbvh_axis(nq.z, fq.z, p.z, step.z, ray.origin.z, ray.inv_dir.z);
    let near = cwbvh_max_keep4(cwbvh_max_keep4(cwbvh_max_keep4(vec4<f32>(0.0), x[0]), y[0]), z[0]);
    let far = cwbvh_min_keep4(cwbvh_min_keep4(cwbvh_min_keep4(vec4<f32>(bound), x[1]), y[1]), z[1]);
    let m4 = (vec4<u32>(metas) >> vec4<u32>(0u, 8u, 16u, 24u)) & vec4<u32>(0xffu);
    let live = (near <= far) & (m4 != vec4<u32>(0u));
    let slots = vec4<u32>(4u * half) + vec4<u32>(0u, 1u, 2u, 3u);
    let inner = (vec4<u32>(imask) & (vec4<u32>(1u) << slots)) != vec4<u32>(0u);
    let bits = select((m4 >> vec4<u32>(5u)) << (m4 & vec4<u32>(0x1fu)),
                      vec4<u32>(1u) << (vec4<u32>(24u) + (slots ^ vec4<u32>(octant))), inner);
    let b4 = select(vec4<u32>(0u), bits, live);
    return b4.x | b4.y | b4.z | b4.w;
}

// The traversal of `rayorder_core::bvh::traverse_cwbvh`, step for step;
// same signature and contract as shared/bvh.wgsl's `bvh_traverse`:
// closest hit over (0, t_max) (a tie in t to the lower scene index) or,
// with `any_hit`, the first hit in (0, t_max]; an empty interval or a
// non-finite ray hits nothing; `prim` is MISS (0xffffffff) on a miss.
//
// A node group (base, mask) holds the entered inner children of one node
// in mask bits 24..31 at 24 + (slot ^ octant), highest first: the order the
// builder arranged for the ray's octant, near to far. The node's entered
// leaf triangles (bits 0..23 of its hit mask) are tested at once. The
// stack holds the rest of each group, at most one per level below the
// root's: 19 entries (`rayorder_core::bvh::CWBVH_STACK_SIZE` - 1, the
// depth limit of a validated CWBVH less the root), all in registers s0 (top) to
// s18, shifted on every push and pop. No private array: on a SIMD-on-CPU
// driver (llvmpipe) a variable-indexed private array is stored and loaded
// lane by lane, and a branch's body runs whether or not a lane takes it,
// so a spill to an array behind `sp >= 4` cost every push and pop a
// scattered store and a gathered load: 1.18-1.39x of the pass against 19
// shifted registers (docs/trace-variants/register-stack.txt), whose shifts
// are whole-vector selects. The layout was checked by
// `rayorder_core::bvh::validate_cwbvh` (indices in range, a tree at most
// 20 deep, the root at depth 1), so the loop ends and the
// stack holds.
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
    var bound = t_max * BVH_BOUND_PAD;
    let ray = bvh_slab_ray(origin, dir);
    let wt_ray = bvh_wt_ray(origin, dir);
    let watertight = intersector == BVH_WATERTIGHT;
    // `cwbvh_octant`: 4, 2, 1 for a non-negative x, y, z (sign of inv_dir).
    let octant = select(4u, 0u, ray.negative.x) | select(2u, 0u, ray.negative.y) | select(1u, 0u, ray.negative.z);
    var sp = 0u;
    var s0 = vec2<u32>(0u);
    var s1 = vec2<u32>(0u);
    var s2 = vec2<u32>(0u);
    var s3 = vec2<u32>(0u);
    var s4 = vec2<u32>(0u);
    var s5 = vec2<u32>(0u);
    var s6 = vec2<u32>(0u);
    var s7 = vec2<u32>(0u);
    var s8 = vec2<u32>(0u);
    var s9 = vec2<u32>(0u);
    var s10 = vec2<u32>(0u);
    var s11 = vec2<u32>(0u);
    var s12 = vec2<u32>(0u);
    var s13 = vec2<u32>(0u);
    var s14 = vec2<u32>(0u);
    var s15 = vec2<u32>(0u);
    var s16 = vec2<u32>(0u);
    var s17 = vec2<u32>(0u);
    var s18 = vec2<u32>(0u);
    // The root as a group of one (base 0, bit 31).
    var group = vec2<u32>(0u, 0x80000000u);
    loop {
        let bit = firstLeadingBit(group.y);
        let hits_imask = group.y;
        group.y &= ~(1u << bit);
        if ((group.y & 0xff000000u) != 0u) {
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
            s0 = group;
            sp += 1u;
        }
        let slot = (bit - 24u) ^ octant;
        let node_index = group.x + countOneBits(hits_imask & ~(0xffffffffu << slot));
        let b = node_index * 5u;
        let r0 = bvh_nodes[b];
        let r1 = bvh_nodes[b + 1u];
        let r2 = bvh_nodes[b + 2u];
        let r3 = bvh_nodes[b + 3u];
        let r4 = bvh_nodes[b + 4u];
        best.node_visits += 1u;
        let p = bitcast<vec3<f32>>(r0.xyz);
        let e = (vec3<u32>(r0.w) >> vec3<u32>(0u, 8u, 16u)) & vec3<u32>(0xffu);
        let step = bitcast<vec3<f32>>(e << vec3<u32>(23u));
        let imask = r0.w >> 24u;
        let mask = cwbvh_half_hits(0u, r1.z, vec3<u32>(r2.x, r3.x, r4.x), vec3<u32>(r2.z, r3.z, r4.z), imask, p,
                                   step, ray, octant, bound)
                 | cwbvh_half_hits(1u, r1.w, vec3<u32>(r2.y, r3.y, r4.y), vec3<u32>(r2.w, r3.w, r4.w), imask, p,
                                   step, ray, octant, bound);
        group = vec2<u32>(r1.x, (mask & 0xff000000u) | imask);
        var tri_mask = mask & 0x00ffffffu;
        while (tri_mask != 0u) {
            let t_bit = firstLeadingBit(tri_mask);
            tri_mask &= ~(1u << t_bit);
            let tri = bvh_load_triangle(r1.y + t_bit);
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
                best.t = h.x;
                best.u = h.y;
                best.v = h.z;
                best.prim = tri.prim;
                bound = h.x * BVH_BOUND_PAD;
            }
        }
        if ((group.y & 0xff000000u) == 0u) {
            if (sp == 0u) {
                break;
            }
            group = s0;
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
            sp -= 1u;
        }
    }
    return best;
}

// What both BVH layouts share (shared/bvh.wgsl, the binary layout, and
// shared/cwbvh.wgsl, the compressed wide one): the triangle records and
// their buffer (binding 1), the two ray-triangle tests, the robust slab
// test, the traversal's result and the trace passes' uniform. A trace pass
// requires this file and one layout file; the layout file defines the
// node buffer (binding 0) and `bvh_traverse` with one signature, so the
// same pass compiles against either (`crates/gpu/src/passes/trace.rs`).
//
// Mirrors `crates/core/src/bvh/` (layout.rs, intersect.rs): the same
// records (rows of 16 bytes; sizes and offsets checked by
// `crates/gpu/tests/bindings_reflection.rs`) and the same float
// operations in the same order, so that a GPU result equals its CPU
// twin's bit for bit wherever the driver contracts no multiply-add
// differently (spec 5a).
//
// Contract (spec sections 2 and 4): closest hit over t in (0, inf), both
// faces, a tie in t going to the lower scene triangle index; any hit on
// either face inside (0, t_max].
//
// The buffers are bound as arrays of vec4 and a record is read as whole
// rows: lavapipe issues loads lane by lane, so fewer and wider loads are
// faster than one per struct field.

// A triangle in leaf order (48 bytes): the scene's vertices bit for bit
// and the original (scene) index, mirroring
// `rayorder_core::bvh::BvhTriangle`.
struct BvhTriangle {
    v0: vec3<f32>,
    prim: u32,
    v1: vec3<f32>,
    pad1: u32,
    v2: vec3<f32>,
    pad2: u32,
}

// `rayorder_core::bvh::FAR_PAD`: 1 + 2 ulp(1) = 1 + 2^-22 (exact in f32),
// Ize's widening of a box's exit distance ("Robust BVH Ray Traversal",
// JCGT 2013).
const BVH_FAR_PAD: f32 = 1.0000002384185791015625;

// `rayorder_core::bvh::BOUND_PAD`: 1 + 2^-12 (exact in f32), the widening
// of the interval end that boxes are culled against (the best t, or t_max),
// so that a triangle whose t rounds to the bound is never culled by its
// box's own rounding, and both layouts return the same hit.
const BVH_BOUND_PAD: f32 = 1.000244140625;

// +inf (WGSL has no infinity literal).
const BVH_INF_BITS: u32 = 0x7f800000u;

@group(0) @binding(1) var<storage, read> bvh_tris: array<vec4<f32>>;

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

// --- Watertight intersection (Woop, Benthin and Wald, "Watertight
// Ray/Triangle Intersection", JCGT 2(1), 2013), the default intersector.
// Keep in sync with `rayorder_core::bvh::{WatertightRay, exact_diff_sign,
// edge_sign, intersect_watertight}`: every float operation below is the
// CPU twin's, in the same order, so both give the same bits.

// `TraceParams.intersector` (`rayorder_core::settings::Intersector::shader_id`).
const BVH_WATERTIGHT: u32 = 0u;
const BVH_MOLLER_TRUMBORE: u32 = 1u;

// A ray prepared for the watertight test (`WatertightRay`): the axis kz of
// the largest |dir| component (the lowest axis on a tie), kx and ky
// (swapped when dir[kz] < 0 to keep the winding), and the shear
// (dir[kx] / dir[kz], dir[ky] / dir[kz], 1 / dir[kz]).
struct BvhWtRay {
    origin: vec3<f32>,
    axes: vec3<u32>,
    shear: vec3<f32>,
}

fn bvh_wt_ray(origin: vec3<f32>, dir: vec3<f32>) -> BvhWtRay {
    let a = abs(dir);
    var kz = 0u;
    if (a.y > a[kz]) {
        kz = 1u;
    }
    if (a.z > a[kz]) {
        kz = 2u;
    }
    var kx = select(kz + 1u, 0u, kz == 2u);
    var ky = select(kx + 1u, 0u, kx == 2u);
    if (dir[kz] < 0.0) {
        let k = kx;
        kx = ky;
        ky = k;
    }
    let dz = dir[kz];
    return BvhWtRay(origin, vec3<u32>(kx, ky, kz), vec3<f32>(dir[kx] / dz, dir[ky] / dz, 1.0 / dz));
}

// (24-bit significand, biased exponent >= 1) of a finite x: |x| = m 2^(e - 150).
fn bvh_split(x: f32) -> vec2<u32> {
    let bits = bitcast<u32>(x);
    let e = (bits >> 23u) & 0xffu;
    let m = bits & 0x7fffffu;
    return select(vec2<u32>(m | 0x800000u, e), vec2<u32>(m, 1u), e == 0u);
}

// The 48-bit product of two 24-bit integers as (hi, lo) words, from 16-bit
// limbs (WGSL has no u64): every partial product fits a u32.
fn bvh_mul24(x: u32, y: u32) -> vec2<u32> {
    let x0 = x & 0xffffu;
    let x1 = x >> 16u;
    let y0 = y & 0xffffu;
    let y1 = y >> 16u;
    let p00 = x0 * y0;
    let mid = x0 * y1 + x1 * y0;
    let lo = p00 + (mid << 16u);
    let carry = select(0u, 1u, lo < p00);
    return vec2<u32>(x1 * y1 + (mid >> 16u) + carry, lo);
}

// Bit length of a nonzero (hi, lo) value.
fn bvh_bitlen(p: vec2<u32>) -> i32 {
    return select(32 - i32(countLeadingZeros(p.y)), 64 - i32(countLeadingZeros(p.x)), p.x != 0u);
}

// (hi, lo) << s for s in 0..48 (WGSL takes shift counts modulo 32, hence the cases).
fn bvh_shl(p: vec2<u32>, s: u32) -> vec2<u32> {
    if (s == 0u) {
        return p;
    }
    if (s >= 32u) {
        return vec2<u32>(p.y << (s - 32u), 0u);
    }
    return vec2<u32>((p.x << s) | (p.y >> (32u - s)), p.y << s);
}

// Sign of a - b for (hi, lo) values.
fn bvh_cmp64(a: vec2<u32>, b: vec2<u32>) -> i32 {
    if (a.x != b.x) {
        return select(-1, 1, a.x > b.x);
    }
    if (a.y != b.y) {
        return select(-1, 1, a.y > b.y);
    }
    return 0;
}

// Sign of x * y from the bits: 0 when a significand is 0.
fn bvh_prod_sign(x: f32, y: f32, mx: u32, my: u32) -> i32 {
    if (mx == 0u || my == 0u) {
        return 0;
    }
    let neg = ((bitcast<u32>(x) ^ bitcast<u32>(y)) & 0x80000000u) != 0u;
    return select(1, -1, neg);
}

// The exact sign of a * b - c * d for finite a, b, c, d
// (`rayorder_core::bvh::exact_diff_sign`): the paper's double-precision
// fall-back, done on integer significands (WGSL has no portable f64).
fn bvh_exact_diff_sign(a: f32, b: f32, c: f32, d: f32) -> i32 {
    let sa = bvh_split(a);
    let sb = bvh_split(b);
    let sc = bvh_split(c);
    let sd = bvh_split(d);
    let s1 = bvh_prod_sign(a, b, sa.x, sb.x);
    let s2 = bvh_prod_sign(c, d, sc.x, sd.x);
    if (s1 != s2) {
        return select(-1, 1, s1 > s2);
    }
    if (s1 == 0) {
        return 0;
    }
    let p1 = bvh_mul24(sa.x, sb.x);
    let p2 = bvh_mul24(sc.x, sd.x);
    let e1 = i32(sa.y) + i32(sb.y);
    let e2 = i32(sc.y) + i32(sd.y);
    let l1 = bvh_bitlen(p1) + e1;
    let l2 = bvh_bitlen(p2) + e2;
    var ord = 0;
    if (l1 != l2) {
        ord = select(-1, 1, l1 > l2);
    } else if (e1 >= e2) {
        ord = bvh_cmp64(bvh_shl(p1, u32(e1 - e2)), p2);
    } else {
        ord = bvh_cmp64(p1, bvh_shl(p2, u32(e2 - e1)));
    }
    return s1 * ord;
}

fn bvh_fsign(x: f32) -> i32 {
    return select(0, 1, x > 0.0) - select(0, 1, x < 0.0);
}

// The signs of the three edge functions (u, v, w), each `edge_sign` of
// the CPU twin: the float sign when e != 0 (never the wrong sign: rounding
// is monotonic); else the exact sign; else the tie rule, the sign at the
// ray moved by (dx, dy), dy >> dx > 0 (dy_coef's sign, or dx_coef's when
// that is 0): the same move for every triangle, so a ray through a shared
// edge or vertex of a closed mesh lands in exactly one. NaN gives 0 (a
// miss). Edge (e, x1, y1, x2, y2, dy_coef, dx_coef): u (u, cx, by, cy, bx,
// bx - cx, cy - by), v (v, ax, cy, ay, cx, cx - ax, ay - cy), w (w, bx, ay,
// by, ax, ax - bx, by - ay).
//
// The edges whose float value is exactly 0 are resolved in a loop, one
// exact sign per pass, rather than by a branch per edge: a SIMD-on-CPU
// driver (llvmpipe) runs a branch's body whether or not a lane takes it,
// and only a loop's back edge skips work, so three branches cost three
// exact signs on every triangle test (the BVH2 pass 1.4-1.5x slower;
// docs/BENCHMARKS.md) while the loop costs one, and more only when some
// lane's ray passes through a vertex. Every sign is the twin's: the same
// float operations on the same operands, selected rather than recomputed.
fn bvh_edge_signs(u: f32, v: f32, w: f32, ax: f32, ay: f32, bx: f32, by: f32, cx: f32, cy: f32) -> vec3<i32> {
    var signs = vec3<i32>(bvh_fsign(u), bvh_fsign(v), bvh_fsign(w));
    var zero = select(0u, 1u, u == 0.0) | select(0u, 2u, v == 0.0) | select(0u, 4u, w == 0.0);
    loop {
        if (zero == 0u) {
            break;
        }
        let k = firstTrailingBit(zero);
        let on_u = k == 0u;
        let on_v = k == 1u;
        let x1 = select(select(bx, ax, on_v), cx, on_u);
        let y1 = select(select(ay, cy, on_v), by, on_u);
        let x2 = select(select(by, ay, on_v), cy, on_u);
        let y2 = select(select(ax, cx, on_v), bx, on_u);
        let dy_coef = select(select(ax - bx, cx - ax, on_v), bx - cx, on_u);
        let dx_coef = select(select(by - ay, ay - cy, on_v), cy - by, on_u);
        let exact = bvh_exact_diff_sign(x1, y1, x2, y2);
        let sign = select(bvh_fsign(select(dx_coef, dy_coef, dy_coef != 0.0)), exact, exact != 0);
        signs = select(signs, vec3<i32>(sign), vec3<bool>(on_u, on_v, k == 2u));
        zero &= zero - 1u;
    }
    return signs;
}

// Watertight test without culling (`intersect_watertight`): returns
// (t, u, v) with u weighing v1 and v weighing v2, t = -1 on a miss (which
// every caller's t > 0 rejects); t itself is not range-checked.
fn bvh_intersect_watertight(tri: BvhTriangle, ray: BvhWtRay) -> vec3<f32> {
    let kx = ray.axes.x;
    let ky = ray.axes.y;
    let kz = ray.axes.z;
    let sh = ray.shear;
    let a = tri.v0 - ray.origin;
    let b = tri.v1 - ray.origin;
    let c = tri.v2 - ray.origin;
    let ax = a[kx] - sh.x * a[kz];
    let ay = a[ky] - sh.y * a[kz];
    let bx = b[kx] - sh.x * b[kz];
    let by = b[ky] - sh.y * b[kz];
    let cx = c[kx] - sh.x * c[kz];
    let cy = c[ky] - sh.y * c[kz];
    let u = cx * by - cy * bx;
    let v = ax * cy - ay * cx;
    let w = bx * ay - by * ax;
    let signs = bvh_edge_signs(u, v, w, ax, ay, bx, by, cx, cy);
    let su = signs.x;
    let sv = signs.y;
    let sw = signs.z;
    let det = u + v + w;
    if (su == 0 || su != sv || su != sw || det == 0.0) {
        return vec3<f32>(-1.0, 0.0, 0.0);
    }
    let az = sh.z * a[kz];
    let bz = sh.z * b[kz];
    let cz = sh.z * c[kz];
    let t = u * az + v * bz + w * cz;
    let rcp = 1.0 / det;
    return vec3<f32>(t * rcp, v * rcp, w * rcp);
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

// The uniform of the trace passes, mirroring
// `crates/gpu/src/passes/trace.rs` (TraceParams; size and offsets checked
// by `crates/gpu/tests/bindings_reflection.rs`). `count`: rays of a 1-D
// dispatch; `intersector` the triangle test (BVH_WATERTIGHT or
// BVH_MOLLER_TRUMBORE); the rest describe the static-3d grid of
// `any_hit.wgsl:grid_3d`.
struct TraceParams {
    count: u32,
    width: u32,
    height: u32,
    hit_count: u32,
    k0: u32,
    k_count: u32,
    intersector: u32,
    pad1: u32,
}

//! The flat BVH layout shared with the GPU trace passes, the two
//! ray-triangle tests (watertight, the default, and Möller-Trumbore, the
//! paper's), and the closest-hit and any-hit traversals (the CPU twins of
//! the trace passes).
//!
//! Mirrored by `shaders/shared/bvh.wgsl`: the WGSL passes read the same two
//! buffers, `bvh_nodes` then `bvh_tris`, with the same record layout (rows
//! of 16 bytes, read as vec4; sizes and offsets checked by
//! `crates/gpu/tests/bindings_reflection.rs`), and follow the same traversal
//! steps (keep those in sync), so that a test can hold one against the other.
//!
//! # Layout
//! - [`BvhNode`]: a binary node that stores the boxes of *both* children
//!   (Aila and Laine, "Understanding the Efficiency of Ray Traversal on
//!   GPUs", 2009), so that one 64-byte fetch lets a thread test two boxes.
//!   Each child slot is one of
//!   - a leaf: `count > 0`, `child` = index of its first triangle in the
//!     triangle buffer, `count` triangles from there;
//!   - an inner node: `count == 0`, `child` = its index in the node buffer;
//!   - empty: `count == 0`, `child == INVALID`, box inverted
//!     (`lo = +inf`, `hi = -inf`), which no finite ray enters (see
//!     [`ray_box`]). Only the root of a one-leaf tree has an empty slot.
//!
//!   The root is node 0.
//! - [`BvhTriangle`]: the vertices exactly as the scene has them, plus the
//!   original scene index, in leaf order.
//!
//! # Contract (spec sections 2 and 4)
//! - Closest hit: over `t in (0, inf)`, both faces, no culling (spec 2).
//! - Any hit: on either face inside `(0, t_max]` (spec 4).
//!
//! Nothing here uses an absolute epsilon: the determinant is compared with 0
//! exactly, and the only widening is Ize's relative one of the box exit
//! distance, so a scene scaled by `1e-4` traces like the original.
//!
//! # Intersectors
//! [`Intersector::Watertight`] (the default, [`intersect_watertight`]) never
//! lets a ray pass between two triangles that share an edge or a vertex, and
//! with its tie rule a ray exactly through a shared edge or vertex of a
//! closed mesh hits exactly one of the triangles there.
//! [`Intersector::MollerTrumbore`] ([`intersect_triangle`]) is the paper's
//! test: its edge tests are not consistent between neighbours, so a ray
//! near a shared edge can miss both triangles. `docs/ROBUSTNESS.md` has the
//! measurements.

use crate::layout::PrimaryHit;
use crate::settings::Intersector;
use bytemuck::{Pod, Zeroable};
use glam::Vec3;
use thiserror::Error;

/// Entries of the fixed-size traversal stack. A layout deeper than this
/// (counting inner nodes, root = depth 1) is rejected by [`validate`], and
/// the builder (`rayorder-accel`) never produces one: with depth `<=
/// STACK_SIZE` the stack holds at most `STACK_SIZE - 1` entries.
pub const STACK_SIZE: usize = 64;

/// `child` of an empty slot.
pub const INVALID: u32 = u32::MAX;

/// Factor applied to a box's exit distance: `1 + 2 ulp(1)`, Ize's "2-ulp
/// solution" (Thiago Ize, "Robust BVH Ray Traversal", JCGT 2(2), 2013), so
/// that rounding in the slab test never lets a ray slip between boxes.
pub const FAR_PAD: f32 = 1.0 + 2.0 * f32::EPSILON;

/// A BVH2 node holding both children's boxes (64 bytes, four vec4 rows).
///
/// Mirrored in `shaders/shared/bvh.wgsl` (size and offsets checked by
/// `crates/gpu/tests/bindings_reflection.rs`). Slot `i` is
/// `(lo_i, child_i, hi_i, count_i)`; see the module docs for what a slot
/// may be.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct BvhNode {
    /// Minimum corner of child 0's box.
    pub lo0: [f32; 3],
    /// Child 0: node index (inner), first triangle (leaf) or [`INVALID`] (empty).
    pub child0: u32,
    /// Maximum corner of child 0's box.
    pub hi0: [f32; 3],
    /// Child 0's triangle count; 0 for an inner or empty slot.
    pub count0: u32,
    /// Minimum corner of child 1's box.
    pub lo1: [f32; 3],
    /// Child 1: node index (inner), first triangle (leaf) or [`INVALID`] (empty).
    pub child1: u32,
    /// Maximum corner of child 1's box.
    pub hi1: [f32; 3],
    /// Child 1's triangle count; 0 for an inner or empty slot.
    pub count1: u32,
}
const _: () = assert!(std::mem::size_of::<BvhNode>() == 64);

/// One child slot of a [`BvhNode`], unpacked.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BvhSlot {
    /// Minimum corner of the box.
    pub lo: Vec3,
    /// Maximum corner of the box.
    pub hi: Vec3,
    /// Node index, first triangle, or [`INVALID`].
    pub child: u32,
    /// Triangle count (0: inner or empty).
    pub count: u32,
}

impl BvhSlot {
    /// The empty slot: inverted box, `child = INVALID`, `count = 0`.
    pub const EMPTY: BvhSlot = BvhSlot { lo: Vec3::INFINITY, hi: Vec3::NEG_INFINITY, child: INVALID, count: 0 };

    /// A leaf slot of `count` triangles from `first`.
    pub fn leaf(lo: Vec3, hi: Vec3, first: u32, count: u32) -> Self {
        BvhSlot { lo, hi, child: first, count }
    }

    /// An inner slot pointing at node `node`.
    pub fn inner(lo: Vec3, hi: Vec3, node: u32) -> Self {
        BvhSlot { lo, hi, child: node, count: 0 }
    }

    /// Whether this slot is a leaf.
    pub fn is_leaf(&self) -> bool {
        self.count > 0
    }

    /// Whether this slot is empty.
    pub fn is_empty(&self) -> bool {
        self.count == 0 && self.child == INVALID
    }

    /// Whether this slot points at an inner node.
    pub fn is_inner(&self) -> bool {
        self.count == 0 && self.child != INVALID
    }
}

impl BvhNode {
    /// A node with both slots empty.
    pub const EMPTY: BvhNode = BvhNode {
        lo0: [f32::INFINITY; 3],
        child0: INVALID,
        hi0: [f32::NEG_INFINITY; 3],
        count0: 0,
        lo1: [f32::INFINITY; 3],
        child1: INVALID,
        hi1: [f32::NEG_INFINITY; 3],
        count1: 0,
    };

    /// A node from its two slots.
    pub fn new(slot0: BvhSlot, slot1: BvhSlot) -> Self {
        let mut node = BvhNode::EMPTY;
        node.set_slot(0, slot0);
        node.set_slot(1, slot1);
        node
    }

    /// Slot `i` (0 or 1; any other value reads slot 1).
    pub fn slot(&self, i: usize) -> BvhSlot {
        if i == 0 {
            BvhSlot {
                lo: Vec3::from_array(self.lo0),
                hi: Vec3::from_array(self.hi0),
                child: self.child0,
                count: self.count0,
            }
        } else {
            BvhSlot {
                lo: Vec3::from_array(self.lo1),
                hi: Vec3::from_array(self.hi1),
                child: self.child1,
                count: self.count1,
            }
        }
    }

    /// Writes slot `i` (0 or 1; any other value writes slot 1).
    pub fn set_slot(&mut self, i: usize, slot: BvhSlot) {
        if i == 0 {
            self.lo0 = slot.lo.to_array();
            self.hi0 = slot.hi.to_array();
            self.child0 = slot.child;
            self.count0 = slot.count;
        } else {
            self.lo1 = slot.lo.to_array();
            self.hi1 = slot.hi.to_array();
            self.child1 = slot.child;
            self.count1 = slot.count;
        }
    }
}

/// A triangle in BVH leaf order (48 bytes, three vec4 rows), mirrored in
/// `shaders/shared/bvh.wgsl` (size and offsets checked by
/// `crates/gpu/tests/bindings_reflection.rs`).
///
/// The vertices are the scene's, bit for bit, so that the hit point
/// `P = (1 - u - v) v0 + u v1 + v v2` of spec section 3 can be computed
/// from the hit's barycentrics.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct BvhTriangle {
    /// Vertex `v0`.
    pub v0: [f32; 3],
    /// Original (scene) index of the triangle.
    pub prim: u32,
    /// Vertex `v1`.
    pub v1: [f32; 3],
    /// Padding (0).
    pub _pad1: u32,
    /// Vertex `v2`.
    pub v2: [f32; 3],
    /// Padding (0).
    pub _pad2: u32,
}
const _: () = assert!(std::mem::size_of::<BvhTriangle>() == 48);

impl BvhTriangle {
    /// A triangle with original index `prim`.
    pub fn new(v0: Vec3, v1: Vec3, v2: Vec3, prim: u32) -> Self {
        BvhTriangle { v0: v0.to_array(), prim, v1: v1.to_array(), _pad1: 0, v2: v2.to_array(), _pad2: 0 }
    }

    /// The vertices `[v0, v1, v2]`.
    pub fn vertices(&self) -> [Vec3; 3] {
        [Vec3::from_array(self.v0), Vec3::from_array(self.v1), Vec3::from_array(self.v2)]
    }

    /// [`intersect_watertight`] with this triangle's vertices.
    #[inline(always)]
    pub fn intersect_watertight(&self, ray: &WatertightRay) -> Option<(f32, f32, f32)> {
        intersect_watertight(Vec3::from_array(self.v0), Vec3::from_array(self.v1), Vec3::from_array(self.v2), ray)
    }

    /// [`intersect_triangle`] (Möller-Trumbore) with this triangle's vertices.
    #[inline(always)]
    pub fn intersect(&self, origin: Vec3, dir: Vec3) -> Option<(f32, f32, f32)> {
        intersect_triangle(Vec3::from_array(self.v0), Vec3::from_array(self.v1), Vec3::from_array(self.v2), origin, dir)
    }
}

/// Möller-Trumbore ray-triangle intersection (Möller and Trumbore, "Fast,
/// Minimum Storage Ray/Triangle Intersection", 1997; the paper's section 5
/// uses it), without back-face culling.
///
/// Returns `(t, u, v)` for a ray `origin + t dir` that meets the triangle's
/// plane inside the closed triangle: `u >= 0`, `v >= 0`, `u + v <= 1`
/// (inclusive, so a ray through an edge shared by two triangles hits both),
/// where `u` weighs `v1` and `v` weighs `v2`. `t` is *not* range-checked:
/// the caller applies its interval (`t > 0` and `t < t_best`, or
/// `t <= t_max`). The determinant is compared with 0 exactly, not with an
/// epsilon: both faces count (spec sections 2 and 4) and scale must not
/// matter. Any NaN along the way (non-finite input) makes it a miss.
#[inline(always)]
pub fn intersect_triangle(v0: Vec3, v1: Vec3, v2: Vec3, origin: Vec3, dir: Vec3) -> Option<(f32, f32, f32)> {
    let e1 = v1 - v0;
    let e2 = v2 - v0;
    let p = dir.cross(e2);
    let det = e1.dot(p);
    if det == 0.0 {
        return None;
    }
    let inv_det = 1.0 / det;
    let s = origin - v0;
    let u = s.dot(p) * inv_det;
    // Written so that NaN fails the test.
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = s.cross(e1);
    let v = dir.dot(q) * inv_det;
    if !(v >= 0.0 && u + v <= 1.0) {
        return None;
    }
    let t = e2.dot(q) * inv_det;
    Some((t, u, v))
}

/// A ray prepared for [`intersect_watertight`] (Woop, Benthin and Wald,
/// "Watertight Ray/Triangle Intersection", JCGT 2(1), 2013, section 3):
/// the axis `kz` where `|dir|` is largest (the lowest axis on a tie), the
/// other two `kx`, `ky` (swapped when `dir[kz] < 0`, so that the winding of
/// a triangle is kept), and the shear `(Sx, Sy, Sz) = (dir[kx] / dir[kz],
/// dir[ky] / dir[kz], 1 / dir[kz])` that maps the ray to the `+z` axis.
///
/// Keep in sync with `bvh_wt_ray` in `shaders/shared/bvh.wgsl`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WatertightRay {
    /// Ray origin.
    pub origin: Vec3,
    /// `[kx, ky, kz]`.
    pub axes: [usize; 3],
    /// `(Sx, Sy, Sz)`.
    pub shear: Vec3,
}

impl WatertightRay {
    /// Prepares `origin + t dir`. A zero `dir` gives a non-finite shear,
    /// which makes every test a miss.
    #[inline(always)]
    pub fn new(origin: Vec3, dir: Vec3) -> Self {
        let a = dir.abs();
        // Strict `>`: ties go to the lower axis, as in the shader.
        let mut kz = 0usize;
        if a.y > a[kz] {
            kz = 1;
        }
        if a.z > a[kz] {
            kz = 2;
        }
        let mut kx = if kz == 2 { 0 } else { kz + 1 };
        let mut ky = if kx == 2 { 0 } else { kx + 1 };
        if dir[kz] < 0.0 {
            std::mem::swap(&mut kx, &mut ky);
        }
        let dz = dir[kz];
        let shear = Vec3::new(dir[kx] / dz, dir[ky] / dz, 1.0 / dz);
        WatertightRay { origin, axes: [kx, ky, kz], shear }
    }
}

/// The 24-bit significand and the biased exponent (at least 1) of a finite
/// `x`, so that `|x| = m * 2^(e - 150)` exactly (subnormals included).
#[inline(always)]
fn split_f32(x: f32) -> (u64, i32) {
    let bits = x.to_bits();
    let e = ((bits >> 23) & 0xff) as i32;
    let m = (bits & 0x7f_ffff) as u64;
    if e == 0 {
        (m, 1)
    } else {
        (m | 0x80_0000, e)
    }
}

/// The exact sign (-1, 0 or 1) of `a * b - c * d` for finite `a, b, c, d`,
/// computed on the integer significands, with no rounding.
///
/// This is the paper's fall-back "in double precision" of a zero edge
/// function (Woop et al. 2013, section 3.3), which is exact there because
/// the product of two floats fits a double. WGSL has no portable `f64`, so
/// both the CPU and the shader use integers instead (the shader with
/// 16-bit limbs, `bvh_exact_diff_sign`), and give the same answer by
/// construction.
pub fn exact_diff_sign(a: f32, b: f32, c: f32, d: f32) -> i32 {
    let (ma, ea) = split_f32(a);
    let (mb, eb) = split_f32(b);
    let (mc, ec) = split_f32(c);
    let (md, ed) = split_f32(d);
    let sign = |x: f32, y: f32, mx: u64, my: u64| -> i32 {
        if mx == 0 || my == 0 {
            0
        } else if x.is_sign_negative() != y.is_sign_negative() {
            -1
        } else {
            1
        }
    };
    let s1 = sign(a, b, ma, mb);
    let s2 = sign(c, d, mc, md);
    if s1 != s2 {
        return if s1 > s2 { 1 } else { -1 };
    }
    if s1 == 0 {
        return 0;
    }
    // |a b| = p1 * 2^e1 and |c d| = p2 * 2^e2 (up to a common factor).
    let (p1, e1) = (ma * mb, ea + eb);
    let (p2, e2) = (mc * md, ec + ed);
    let l1 = (64 - p1.leading_zeros()) as i32 + e1;
    let l2 = (64 - p2.leading_zeros()) as i32 + e2;
    let ord = if l1 != l2 {
        l1.cmp(&l2)
    } else if e1 >= e2 {
        // Same leading bit: the shift is the difference of bit lengths (< 48).
        (p1 << (e1 - e2)).cmp(&p2)
    } else {
        p1.cmp(&(p2 << (e2 - e1)))
    };
    s1 * ord as i32
}

/// The sign of an edge function `e = x1 * y1 - x2 * y2` (Woop et al.'s
/// `U`, `V` or `W`): its float sign when it is not 0; otherwise the exact
/// sign; when that is 0 too (the ray passes exactly through the edge's line
/// in the sheared 2-D space), the sign at the ray moved by an infinitesimal
/// `(dx, dy)` with `dy >> dx > 0`: that of `dy_coef`, or of `dx_coef` when
/// it is 0. The tie rule is the rasteriser's top-left rule written as a
/// perturbation: every triangle sees the same moved ray, so a ray through a
/// shared edge or vertex of a closed mesh lands in exactly one triangle.
/// The two coefficients are float differences of sheared vertex
/// coordinates, whose sign is exact. NaN gives 0 (a miss).
#[inline(always)]
fn edge_sign(e: f32, x1: f32, y1: f32, x2: f32, y2: f32, dy_coef: f32, dx_coef: f32) -> i32 {
    if e != 0.0 {
        return (e > 0.0) as i32 - (e < 0.0) as i32;
    }
    let s = exact_diff_sign(x1, y1, x2, y2);
    if s != 0 {
        return s;
    }
    let c = if dy_coef != 0.0 { dy_coef } else { dx_coef };
    (c > 0.0) as i32 - (c < 0.0) as i32
}

/// Watertight ray-triangle intersection (Woop, Benthin and Wald 2013),
/// without back-face culling, with the exact fall-back of
/// [`exact_diff_sign`] and the tie rule of `edge_sign` in place of the
/// paper's double precision and inclusive edges.
///
/// Returns `(t, u, v)` like [`intersect_triangle`] (`u` weighs `v1`, `v`
/// weighs `v2`; `t` not range-checked) when the sheared edge functions
/// `U`, `V`, `W` have one sign and `det = U + V + W != 0`. Every step is a
/// float operation in the order of `bvh_intersect_watertight` in
/// `shaders/shared/bvh.wgsl` (keep in sync), so the shader gives the same
/// bits.
#[inline(always)]
pub fn intersect_watertight(v0: Vec3, v1: Vec3, v2: Vec3, ray: &WatertightRay) -> Option<(f32, f32, f32)> {
    let [kx, ky, kz] = ray.axes;
    let sh = ray.shear;
    let a = v0 - ray.origin;
    let b = v1 - ray.origin;
    let c = v2 - ray.origin;
    // Shear and scale the vertices (section 3.2).
    let ax = a[kx] - sh.x * a[kz];
    let ay = a[ky] - sh.y * a[kz];
    let bx = b[kx] - sh.x * b[kz];
    let by = b[ky] - sh.y * b[kz];
    let cx = c[kx] - sh.x * c[kz];
    let cy = c[ky] - sh.y * c[kz];
    // Scaled barycentrics: 2-D edge functions (section 3.3).
    let u = cx * by - cy * bx;
    let v = ax * cy - ay * cx;
    let w = bx * ay - by * ax;
    let su = edge_sign(u, cx, by, cy, bx, bx - cx, cy - by);
    let sv = edge_sign(v, ax, cy, ay, cx, cx - ax, ay - cy);
    let sw = edge_sign(w, bx, ay, by, ax, ax - bx, by - ay);
    if su == 0 || su != sv || su != sw {
        return None;
    }
    let det = u + v + w;
    if det == 0.0 {
        return None;
    }
    let az = sh.z * a[kz];
    let bz = sh.z * b[kz];
    let cz = sh.z * c[kz];
    let t = u * az + v * bz + w * cz;
    let rcp = 1.0 / det;
    Some((t * rcp, v * rcp, w * rcp))
}

/// A ray prepared for slab tests: origin, `inv_dir = 1 / dir` per axis (so
/// a `+0` or `-0` component gives `+inf` or `-inf`), and for each axis
/// whether the near plane is the box's `hi` (the sign bit of `inv_dir`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SlabRay {
    /// Ray origin.
    pub origin: Vec3,
    /// `1 / dir`, per axis.
    pub inv_dir: Vec3,
    /// Per axis: `inv_dir` has its sign bit set (the ray enters through `hi`).
    pub negative: [bool; 3],
}

impl SlabRay {
    /// Prepares `origin + t dir`.
    #[inline(always)]
    pub fn new(origin: Vec3, dir: Vec3) -> Self {
        let inv_dir = Vec3::ONE / dir;
        let negative = [inv_dir.x.is_sign_negative(), inv_dir.y.is_sign_negative(), inv_dir.z.is_sign_negative()];
        SlabRay { origin, inv_dir, negative }
    }
}

/// `max(acc, t)` that keeps `acc` when `t` is NaN (one `maxss` on x86;
/// WGSL's `max` leaves NaN unspecified, so the shader needs the same select).
#[inline(always)]
fn max_keep(acc: f32, t: f32) -> f32 {
    if t > acc {
        t
    } else {
        acc
    }
}

/// `min(acc, t)` that keeps `acc` when `t` is NaN.
#[inline(always)]
fn min_keep(acc: f32, t: f32) -> f32 {
    if t < acc {
        t
    } else {
        acc
    }
}

/// Robust ray-box slab test (Williams et al., "An Efficient and Robust
/// Ray-Box Intersection Algorithm", 2005; Ize 2013) against the closed
/// interval `[t_min, t_max]`. Returns the entry distance `max(t_min, near)`
/// when the ray's interval meets the box.
///
/// - Per axis, the near plane is chosen by the sign of `inv_dir` (not by a
///   min/max of the two plane distances), so an inverted (empty) box gives
///   `near = +inf` and is never entered by a finite ray.
/// - `0 * inf` (a ray parallel to a slab, lying exactly in its plane) gives
///   NaN, which the running max/min ignore (they keep the accumulated
///   bound, which starts from `t_min`/`t_max`): that axis then does not
///   limit the interval, the conservative answer for a closed box.
///   `t_min` and `t_max` must not be NaN.
/// - The exit distance of each axis is multiplied by [`FAR_PAD`] (Ize's
///   2-ulp widening) before it is compared.
///
/// The interval test is inclusive, so flat boxes (a leaf of axis-aligned
/// triangles) are entered.
#[inline(always)]
pub fn ray_box(lo: Vec3, hi: Vec3, ray: &SlabRay, t_min: f32, t_max: f32) -> Option<f32> {
    let (nx, fx) = if ray.negative[0] { (hi.x, lo.x) } else { (lo.x, hi.x) };
    let (ny, fy) = if ray.negative[1] { (hi.y, lo.y) } else { (lo.y, hi.y) };
    let (nz, fz) = if ray.negative[2] { (hi.z, lo.z) } else { (lo.z, hi.z) };
    let o = ray.origin;
    let inv = ray.inv_dir;
    let near = max_keep(max_keep(max_keep(t_min, (nx - o.x) * inv.x), (ny - o.y) * inv.y), (nz - o.z) * inv.z);
    let far = min_keep(
        min_keep(min_keep(t_max, (fx - o.x) * inv.x * FAR_PAD), (fy - o.y) * inv.y * FAR_PAD),
        (fz - o.z) * inv.z * FAR_PAD,
    );
    if near <= far {
        Some(near)
    } else {
        None
    }
}

/// Work done by one traversal, for comparing ray orders (paper section 4):
/// node fetches (each tests two boxes) and ray-triangle tests.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct TraversalCounts {
    /// Nodes fetched (each fetch tests both child boxes).
    pub node_visits: u32,
    /// Ray-triangle intersection tests.
    pub triangle_tests: u32,
}

impl std::ops::AddAssign for TraversalCounts {
    fn add_assign(&mut self, rhs: Self) {
        self.node_visits += rhs.node_visits;
        self.triangle_tests += rhs.triangle_tests;
    }
}

/// Closest hit of `origin + t dir` over `t in (0, inf)`, both faces, no
/// culling (spec section 2), with the default [`Intersector`]
/// (watertight). Returns the hit's `t`, barycentrics and the triangle's
/// *original* index, or [`PrimaryHit::NONE`]. `dir` need not be unit
/// length. Among triangles at the very same `t`, the first one met in
/// traversal order wins.
///
/// The twin of the primary trace pass. `nodes` and `triangles` must form a
/// valid layout (see [`validate`]); an empty `nodes` is a miss, and so is a
/// ray with a non-finite component. Panics if the layout indexes out of
/// range or is deeper than [`STACK_SIZE`].
pub fn closest_hit(nodes: &[BvhNode], triangles: &[BvhTriangle], origin: Vec3, dir: Vec3) -> PrimaryHit {
    closest_hit_counted_with(nodes, triangles, origin, dir, Intersector::default()).0
}

/// [`closest_hit`] with the given [`Intersector`].
pub fn closest_hit_with(
    nodes: &[BvhNode],
    triangles: &[BvhTriangle],
    origin: Vec3,
    dir: Vec3,
    intersector: Intersector,
) -> PrimaryHit {
    closest_hit_counted_with(nodes, triangles, origin, dir, intersector).0
}

/// [`closest_hit`] that also reports the work it did.
pub fn closest_hit_counted(
    nodes: &[BvhNode],
    triangles: &[BvhTriangle],
    origin: Vec3,
    dir: Vec3,
) -> (PrimaryHit, TraversalCounts) {
    closest_hit_counted_with(nodes, triangles, origin, dir, Intersector::default())
}

/// [`closest_hit_with`] that also reports the work it did.
pub fn closest_hit_counted_with(
    nodes: &[BvhNode],
    triangles: &[BvhTriangle],
    origin: Vec3,
    dir: Vec3,
    intersector: Intersector,
) -> (PrimaryHit, TraversalCounts) {
    let mut counts = TraversalCounts::default();
    let hit = match intersector {
        Intersector::Watertight => traverse::<false, true>(nodes, triangles, origin, dir, f32::INFINITY, &mut counts),
        Intersector::MollerTrumbore => {
            traverse::<false, false>(nodes, triangles, origin, dir, f32::INFINITY, &mut counts)
        }
    };
    (hit, counts)
}

/// Whether `origin + t dir` hits any triangle, either face, for some
/// `t in (0, t_max]` (spec section 4), with the default [`Intersector`]
/// (watertight). Stops at the first such hit. An empty interval
/// (`t_max <= 0` or NaN, e.g. the `t_max = 0` of a sample below the
/// surface) hits nothing: counting such a sample as occluded is the
/// caller's job.
///
/// The twin of the AO trace pass; the same layout requirements and panics as
/// [`closest_hit`].
pub fn any_hit(nodes: &[BvhNode], triangles: &[BvhTriangle], origin: Vec3, dir: Vec3, t_max: f32) -> bool {
    any_hit_counted_with(nodes, triangles, origin, dir, t_max, Intersector::default()).0
}

/// [`any_hit`] with the given [`Intersector`].
pub fn any_hit_with(
    nodes: &[BvhNode],
    triangles: &[BvhTriangle],
    origin: Vec3,
    dir: Vec3,
    t_max: f32,
    intersector: Intersector,
) -> bool {
    any_hit_counted_with(nodes, triangles, origin, dir, t_max, intersector).0
}

/// [`any_hit`] that also reports the work it did.
pub fn any_hit_counted(
    nodes: &[BvhNode],
    triangles: &[BvhTriangle],
    origin: Vec3,
    dir: Vec3,
    t_max: f32,
) -> (bool, TraversalCounts) {
    any_hit_counted_with(nodes, triangles, origin, dir, t_max, Intersector::default())
}

/// [`any_hit_with`] that also reports the work it did.
pub fn any_hit_counted_with(
    nodes: &[BvhNode],
    triangles: &[BvhTriangle],
    origin: Vec3,
    dir: Vec3,
    t_max: f32,
    intersector: Intersector,
) -> (bool, TraversalCounts) {
    let mut counts = TraversalCounts::default();
    let hit = match intersector {
        Intersector::Watertight => traverse::<true, true>(nodes, triangles, origin, dir, t_max, &mut counts),
        Intersector::MollerTrumbore => traverse::<true, false>(nodes, triangles, origin, dir, t_max, &mut counts),
    };
    (hit.is_hit(), counts)
}

/// Stack-based traversal shared by both queries.
///
/// Per node: test both child boxes against `[0, t_best]` (closest hit) or
/// `[0, t_max]` (any hit); visit the hit children near first (by entry
/// distance, child 0 on a tie); a leaf child is intersected at once, an
/// inner one is descended into, the far one pushed when both are inner.
/// After a near leaf shortened `t_best`, the far child is culled if it
/// starts beyond it. `ANY` stops at the first hit in `(0, t_max]`. `WT`
/// selects [`intersect_watertight`] over [`intersect_triangle`].
#[inline(always)]
fn traverse<const ANY: bool, const WT: bool>(
    nodes: &[BvhNode],
    triangles: &[BvhTriangle],
    origin: Vec3,
    dir: Vec3,
    t_max: f32,
    counts: &mut TraversalCounts,
) -> PrimaryHit {
    let mut best = PrimaryHit::NONE;
    if nodes.is_empty() || !origin.is_finite() || !dir.is_finite() {
        return best;
    }
    if ANY {
        if t_max.is_nan() || t_max <= 0.0 {
            return best;
        }
    } else {
        best.t = t_max;
    }
    // The box interval's end: t_best for closest hit, t_max for any hit.
    let mut bound = t_max;
    let ray = SlabRay::new(origin, dir);
    let wt_ray = WatertightRay::new(origin, dir);
    let mut stack = [0u32; STACK_SIZE];
    let mut sp = 0usize;
    let mut node_index = 0u32;
    loop {
        let node = &nodes[node_index as usize];
        counts.node_visits += 1;
        let d0 = ray_box(Vec3::from_array(node.lo0), Vec3::from_array(node.hi0), &ray, 0.0, bound);
        let d1 = ray_box(Vec3::from_array(node.lo1), Vec3::from_array(node.hi1), &ray, 0.0, bound);
        // The entered children as (child, count, entry), near first (child 0 on a tie).
        let c0 = (node.child0, node.count0);
        let c1 = (node.child1, node.count1);
        let (ordered, n_entered) = match (d0, d1) {
            (Some(a), Some(b)) if b < a => ([(c1, b), (c0, a)], 2),
            (Some(a), Some(b)) => ([(c0, a), (c1, b)], 2),
            (Some(a), None) => ([(c0, a), (c1, a)], 1),
            (None, Some(b)) => ([(c1, b), (c0, b)], 1),
            (None, None) => ([(c0, 0.0), (c1, 0.0)], 0),
        };
        let mut next = [0u32; 2];
        let mut n_next = 0usize;
        for &((child, count), entry) in &ordered[..n_entered] {
            // Re-checks the far child after a near leaf shortened `bound`
            // (neither is NaN: `entry` starts from 0, `bound` from t_max).
            if entry > bound {
                continue;
            }
            if count > 0 {
                let first = child as usize;
                for tri in &triangles[first..first + count as usize] {
                    counts.triangle_tests += 1;
                    let hit = if WT { tri.intersect_watertight(&wt_ray) } else { tri.intersect(origin, dir) };
                    if let Some((t, u, v)) = hit {
                        if ANY {
                            if t > 0.0 && t <= t_max {
                                return PrimaryHit { t, u, v, prim: tri.prim };
                            }
                        } else if t > 0.0 && t < best.t {
                            best = PrimaryHit { t, u, v, prim: tri.prim };
                            bound = t;
                        }
                    }
                }
            } else {
                next[n_next] = child;
                n_next += 1;
            }
        }
        match n_next {
            0 => {
                if sp == 0 {
                    break;
                }
                sp -= 1;
                node_index = stack[sp];
            }
            1 => node_index = next[0],
            _ => {
                stack[sp] = next[1];
                sp += 1;
                node_index = next[0];
            }
        }
    }
    best
}

/// Shape of a valid layout, as [`validate`] measured it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct BvhShape {
    /// Nodes (all reachable from the root).
    pub nodes: usize,
    /// Leaf slots.
    pub leaves: usize,
    /// Sum of leaf triangle counts.
    pub leaf_triangles: usize,
    /// Largest leaf.
    pub max_leaf_size: u32,
    /// Depth of the deepest node, root = 1 (the node fetches needed to reach
    /// the deepest leaf).
    pub max_depth: u32,
}

/// What is wrong with a layout.
#[derive(Clone, Debug, PartialEq, Eq, Error)]
pub enum BvhLayoutError {
    /// No nodes.
    #[error("the BVH has no nodes")]
    NoNodes,
    /// An inner slot points past the node buffer, or at the root.
    #[error("node {node} slot {slot}: child node {child} out of range 1..{len}")]
    ChildOutOfRange {
        /// Node index.
        node: u32,
        /// Slot (0 or 1).
        slot: u32,
        /// The bad child index.
        child: u32,
        /// Node count.
        len: usize,
    },
    /// A node is the child of two slots (the layout is not a tree).
    #[error("node {node} is referenced more than once")]
    NodeReused {
        /// Node index.
        node: u32,
    },
    /// Some nodes are unreachable from the root.
    #[error("{unreachable} of {len} nodes are unreachable from the root")]
    Unreachable {
        /// How many.
        unreachable: usize,
        /// Node count.
        len: usize,
    },
    /// A leaf's triangle range runs past the triangle buffer.
    #[error("node {node} slot {slot}: leaf triangles {first}..{first}+{count} out of range ..{len}")]
    LeafOutOfRange {
        /// Node index.
        node: u32,
        /// Slot (0 or 1).
        slot: u32,
        /// First triangle.
        first: u32,
        /// Triangle count.
        count: u32,
        /// Triangle count of the buffer.
        len: usize,
    },
    /// An empty slot whose box is not the inverted `(+inf, -inf)` box.
    #[error("node {node} slot {slot}: empty slot without the inverted box")]
    BadEmptySlot {
        /// Node index.
        node: u32,
        /// Slot (0 or 1).
        slot: u32,
    },
    /// A slot's box does not contain what it bounds (its triangles, or its
    /// child node's two boxes).
    #[error("node {node} slot {slot}: box does not contain its contents")]
    NotConservative {
        /// Node index.
        node: u32,
        /// Slot (0 or 1).
        slot: u32,
    },
    /// Deeper than the traversal stack allows.
    #[error("BVH depth {depth} exceeds the traversal limit {limit}")]
    TooDeep {
        /// Depth reached (root = 1); the check stops at `limit + 1`.
        depth: u32,
        /// [`STACK_SIZE`].
        limit: u32,
    },
}

fn contains(outer: &BvhSlot, lo: Vec3, hi: Vec3) -> bool {
    outer.lo.cmple(lo).all() && hi.cmple(outer.hi).all()
}

/// Checks that `nodes` and `triangles` form a layout the traversals accept:
/// a tree rooted at node 0 in which every node is reachable, leaf ranges
/// inside `triangles`, empty slots with the inverted box, every box
/// containing what it bounds, and depth at most [`STACK_SIZE`]. Never
/// panics; runs in time linear in the layout's size.
pub fn validate(nodes: &[BvhNode], triangles: &[BvhTriangle]) -> Result<BvhShape, BvhLayoutError> {
    if nodes.is_empty() {
        return Err(BvhLayoutError::NoNodes);
    }
    let mut seen = vec![false; nodes.len()];
    seen[0] = true;
    let mut shape = BvhShape::default();
    // (node, depth) pairs; depth is bounded, so this stack is too.
    let mut stack: Vec<(u32, u32)> = vec![(0, 1)];
    while let Some((index, depth)) = stack.pop() {
        shape.nodes += 1;
        shape.max_depth = shape.max_depth.max(depth);
        if depth > STACK_SIZE as u32 {
            return Err(BvhLayoutError::TooDeep { depth, limit: STACK_SIZE as u32 });
        }
        let node = &nodes[index as usize];
        for i in 0..2 {
            let slot = node.slot(i);
            let slot_no = i as u32;
            if slot.is_leaf() {
                let end = slot.child as usize + slot.count as usize;
                if end > triangles.len() {
                    return Err(BvhLayoutError::LeafOutOfRange {
                        node: index,
                        slot: slot_no,
                        first: slot.child,
                        count: slot.count,
                        len: triangles.len(),
                    });
                }
                for tri in &triangles[slot.child as usize..end] {
                    let [a, b, c] = tri.vertices();
                    if !contains(&slot, a.min(b).min(c), a.max(b).max(c)) {
                        return Err(BvhLayoutError::NotConservative { node: index, slot: slot_no });
                    }
                }
                shape.leaves += 1;
                shape.leaf_triangles += slot.count as usize;
                shape.max_leaf_size = shape.max_leaf_size.max(slot.count);
            } else if slot.is_empty() {
                if slot.lo != Vec3::INFINITY || slot.hi != Vec3::NEG_INFINITY {
                    return Err(BvhLayoutError::BadEmptySlot { node: index, slot: slot_no });
                }
            } else {
                let child = slot.child;
                if child == 0 || child as usize >= nodes.len() {
                    return Err(BvhLayoutError::ChildOutOfRange {
                        node: index,
                        slot: slot_no,
                        child,
                        len: nodes.len(),
                    });
                }
                if seen[child as usize] {
                    return Err(BvhLayoutError::NodeReused { node: child });
                }
                seen[child as usize] = true;
                let c = &nodes[child as usize];
                for j in 0..2 {
                    let inner = c.slot(j);
                    if !inner.is_empty() && !contains(&slot, inner.lo, inner.hi) {
                        return Err(BvhLayoutError::NotConservative { node: index, slot: slot_no });
                    }
                }
                stack.push((child, depth + 1));
            }
        }
    }
    if shape.nodes != nodes.len() {
        return Err(BvhLayoutError::Unreachable { unreachable: nodes.len() - shape.nodes, len: nodes.len() });
    }
    Ok(shape)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tri(v0: [f32; 3], v1: [f32; 3], v2: [f32; 3], prim: u32) -> BvhTriangle {
        BvhTriangle::new(Vec3::from_array(v0), Vec3::from_array(v1), Vec3::from_array(v2), prim)
    }

    fn leaf_of(tris: &[BvhTriangle], first: u32, count: u32) -> BvhSlot {
        let mut lo = Vec3::INFINITY;
        let mut hi = Vec3::NEG_INFINITY;
        for t in &tris[first as usize..(first + count) as usize] {
            for v in t.vertices() {
                lo = lo.min(v);
                hi = hi.max(v);
            }
        }
        BvhSlot::leaf(lo, hi, first, count)
    }

    #[test]
    fn bvh_layout_sizes() {
        assert_eq!(std::mem::size_of::<BvhNode>(), 64);
        assert_eq!(std::mem::size_of::<BvhTriangle>(), 48);
        assert_eq!(std::mem::align_of::<BvhNode>(), 4);
    }

    #[test]
    fn bvh_moller_trumbore_both_faces_and_edges() {
        let (v0, v1, v2) = (Vec3::ZERO, Vec3::X, Vec3::Y);
        // Front and back face.
        let (t, u, v) = intersect_triangle(v0, v1, v2, Vec3::new(0.25, 0.25, 1.0), -Vec3::Z).unwrap();
        assert_eq!((t, u, v), (1.0, 0.25, 0.25));
        let (t, ..) = intersect_triangle(v0, v1, v2, Vec3::new(0.25, 0.25, -2.0), Vec3::Z).unwrap();
        assert_eq!(t, 2.0);
        // Edges and corners are inside (inclusive tests).
        for p in [[0.0, 0.5], [0.5, 0.0], [0.5, 0.5], [0.0, 0.0], [1.0, 0.0], [0.0, 1.0]] {
            let o = Vec3::new(p[0], p[1], 1.0);
            assert!(intersect_triangle(v0, v1, v2, o, -Vec3::Z).is_some(), "{p:?}");
        }
        // Outside.
        assert!(intersect_triangle(v0, v1, v2, Vec3::new(0.6, 0.6, 1.0), -Vec3::Z).is_none());
        assert!(intersect_triangle(v0, v1, v2, Vec3::new(-1e-7, 0.5, 1.0), -Vec3::Z).is_none());
        // Parallel: det exactly 0.
        assert!(intersect_triangle(v0, v1, v2, Vec3::new(-1.0, 0.25, 0.0), Vec3::X).is_none());
        // Tiny scale still hits (no absolute epsilon).
        let s = 1e-4_f32;
        let hit = intersect_triangle(v0 * s, v1 * s, v2 * s, Vec3::new(0.25, 0.25, 1.0) * s, -Vec3::Z);
        assert!(hit.is_some());
        // NaN is a miss.
        assert!(intersect_triangle(v0, v1, v2, Vec3::splat(f32::NAN), -Vec3::Z).is_none());
    }

    #[test]
    fn bvh_ray_box_signed_zero_and_empty() {
        let lo = Vec3::ZERO;
        let hi = Vec3::ONE;
        // Axis-aligned rays with +0 and -0 components, inside the slab.
        for dir in [Vec3::new(1.0, 0.0, 0.0), Vec3::new(1.0, -0.0, -0.0), Vec3::new(-1.0, 0.0, -0.0)] {
            let o = Vec3::new(if dir.x > 0.0 { -1.0 } else { 2.0 }, 0.5, 0.5);
            assert_eq!(ray_box(lo, hi, &SlabRay::new(o, dir), 0.0, f32::INFINITY), Some(1.0), "{dir:?}");
            // Outside the slab of a zero axis.
            let o2 = Vec3::new(o.x, 1.5, 0.5);
            assert_eq!(ray_box(lo, hi, &SlabRay::new(o2, dir), 0.0, f32::INFINITY), None);
        }
        // Origin exactly on a face plane, parallel to it (0 * inf = NaN is ignored).
        for dir in [Vec3::new(1.0, 0.0, 0.0), Vec3::new(1.0, -0.0, 0.0)] {
            let o = Vec3::new(-1.0, 1.0, 0.0);
            assert_eq!(ray_box(lo, hi, &SlabRay::new(o, dir), 0.0, f32::INFINITY), Some(1.0));
        }
        // Flat box.
        let flat_hi = Vec3::new(1.0, 1.0, 0.0);
        let r = SlabRay::new(Vec3::new(0.5, 0.5, 1.0), Vec3::new(0.0, 0.0, -1.0));
        assert_eq!(ray_box(lo, flat_hi, &r, 0.0, f32::INFINITY), Some(1.0));
        // The empty box is never entered.
        for dir in [Vec3::X, -Vec3::X, Vec3::new(0.0, -0.0, 1.0), Vec3::new(-0.0, 0.0, -1.0), Vec3::ONE] {
            for o in [Vec3::ZERO, Vec3::splat(1e30), Vec3::splat(-3.0)] {
                let r = SlabRay::new(o, dir);
                assert_eq!(ray_box(Vec3::INFINITY, Vec3::NEG_INFINITY, &r, 0.0, f32::INFINITY), None);
            }
        }
        // Interval bounds: box behind or past t_max.
        let r = SlabRay::new(Vec3::new(0.5, 0.5, 3.0), Vec3::Z);
        assert_eq!(ray_box(lo, hi, &r, 0.0, f32::INFINITY), None);
        let r = SlabRay::new(Vec3::new(0.5, 0.5, 3.0), -Vec3::Z);
        assert_eq!(ray_box(lo, hi, &r, 0.0, 1.5), None);
        assert_eq!(ray_box(lo, hi, &r, 0.0, 2.0), Some(2.0));
    }

    /// Four triangles in a hand-built two-level layout, and a one-leaf root.
    #[test]
    fn bvh_traversal_hand_built() {
        let tris = vec![
            tri([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], 7),
            tri([0.0, 0.0, 1.0], [1.0, 0.0, 1.0], [0.0, 1.0, 1.0], 3),
            tri([5.0, 0.0, 0.0], [6.0, 0.0, 0.0], [5.0, 1.0, 0.0], 1),
            tri([5.0, 0.0, 2.0], [6.0, 0.0, 2.0], [5.0, 1.0, 2.0], 0),
        ];
        let a = leaf_of(&tris, 0, 2);
        let b = leaf_of(&tris, 2, 1);
        let c = leaf_of(&tris, 3, 1);
        let right = BvhNode::new(b, c);
        let right_slot = BvhSlot::inner(b.lo.min(c.lo), b.hi.max(c.hi), 1);
        let nodes = vec![BvhNode::new(a, right_slot), right];
        let shape = validate(&nodes, &tris).unwrap();
        assert_eq!(shape, BvhShape { nodes: 2, leaves: 3, leaf_triangles: 4, max_leaf_size: 2, max_depth: 2 });

        let down = -Vec3::Z;
        let h = closest_hit(&nodes, &tris, Vec3::new(0.25, 0.25, 5.0), down);
        assert_eq!((h.t, h.prim), (4.0, 3));
        let h = closest_hit(&nodes, &tris, Vec3::new(5.25, 0.25, 5.0), down);
        assert_eq!((h.t, h.prim), (3.0, 0));
        let h = closest_hit(&nodes, &tris, Vec3::new(5.25, 0.25, 1.0), down);
        assert_eq!((h.t, h.prim, h.u, h.v), (1.0, 1, 0.25, 0.25));
        assert_eq!(closest_hit(&nodes, &tris, Vec3::new(3.0, 0.25, 5.0), down), PrimaryHit::NONE);
        // Origin on a triangle: t = 0 is outside (0, inf).
        let h = closest_hit(&nodes, &tris, Vec3::new(0.25, 0.25, 1.0), down);
        assert_eq!((h.t, h.prim), (1.0, 7));

        // Any hit: (0, t_max] is closed at t_max.
        let o = Vec3::new(0.25, 0.25, 5.0);
        assert!(any_hit(&nodes, &tris, o, down, 4.0));
        assert!(!any_hit(&nodes, &tris, o, down, 3.999_999_8));
        assert!(!any_hit(&nodes, &tris, o, down, 0.0));
        assert!(!any_hit(&nodes, &tris, o, down, f32::NAN));
        let (hit, counts) = any_hit_counted(&nodes, &tris, o, down, f32::INFINITY);
        assert!(hit);
        assert!(counts.node_visits >= 1 && counts.triangle_tests >= 1);
        let (_, counts) = closest_hit_counted(&nodes, &tris, Vec3::new(3.0, 0.25, 5.0), down);
        assert_eq!(counts, TraversalCounts { node_visits: 1, triangle_tests: 0 });

        // One leaf at the root, the other slot empty.
        let one = vec![tris[0]];
        let nodes = vec![BvhNode::new(leaf_of(&one, 0, 1), BvhSlot::EMPTY)];
        assert_eq!(validate(&nodes, &one).unwrap().max_depth, 1);
        let h = closest_hit(&nodes, &one, Vec3::new(0.25, 0.25, -1.0), Vec3::new(0.0, -0.0, 1.0));
        assert_eq!((h.t, h.prim), (1.0, 7));
        assert!(!closest_hit(&nodes, &one, Vec3::new(0.25, 0.25, -1.0), Vec3::new(0.0, -0.0, -1.0)).is_hit());
        // Non-finite rays miss.
        assert!(!closest_hit(&nodes, &one, Vec3::splat(f32::NAN), Vec3::Z).is_hit());
        assert!(!any_hit(&nodes, &one, Vec3::ZERO, Vec3::new(f32::INFINITY, 0.0, 0.0), 1.0));
        // A zero direction hits nothing (det = 0) and terminates.
        assert!(!closest_hit(&nodes, &one, Vec3::new(0.25, 0.25, 0.0), Vec3::ZERO).is_hit());
        assert!(!any_hit(&nodes, &one, Vec3::new(0.25, 0.25, 0.0), Vec3::ZERO, 1.0));
        // No nodes: a miss.
        assert!(!closest_hit(&[], &[], Vec3::ZERO, Vec3::Z).is_hit());
    }

    #[test]
    fn bvh_validate_rejects() {
        let tris = vec![tri([0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], 0)];
        let good = leaf_of(&tris, 0, 1);
        assert_eq!(validate(&[], &tris), Err(BvhLayoutError::NoNodes));
        let mut bad = good;
        bad.count = 2;
        assert!(matches!(
            validate(&[BvhNode::new(bad, BvhSlot::EMPTY)], &tris),
            Err(BvhLayoutError::LeafOutOfRange { .. })
        ));
        let mut small = good;
        small.hi.x = 0.5;
        assert!(matches!(
            validate(&[BvhNode::new(small, BvhSlot::EMPTY)], &tris),
            Err(BvhLayoutError::NotConservative { .. })
        ));
        let mut empty = BvhSlot::EMPTY;
        empty.lo = Vec3::ZERO;
        assert!(matches!(validate(&[BvhNode::new(good, empty)], &tris), Err(BvhLayoutError::BadEmptySlot { .. })));
        let to_root = BvhSlot::inner(good.lo, good.hi, 0);
        assert!(matches!(validate(&[BvhNode::new(good, to_root)], &tris), Err(BvhLayoutError::ChildOutOfRange { .. })));
        let leafy = BvhNode::new(good, BvhSlot::EMPTY);
        let twice = BvhSlot::inner(good.lo, good.hi, 1);
        assert!(matches!(
            validate(&[BvhNode::new(twice, twice), leafy], &tris),
            Err(BvhLayoutError::NodeReused { .. })
        ));
        assert!(matches!(
            validate(&[BvhNode::new(good, BvhSlot::EMPTY), leafy], &tris),
            Err(BvhLayoutError::Unreachable { .. })
        ));
        // A chain deeper than the stack.
        let mut chain = Vec::new();
        for i in 0..=STACK_SIZE as u32 {
            chain.push(BvhNode::new(good, BvhSlot::inner(good.lo, good.hi, i + 1)));
        }
        chain.push(leafy);
        assert!(matches!(validate(&chain, &tris), Err(BvhLayoutError::TooDeep { .. })));
        chain.truncate(STACK_SIZE - 1);
        chain.push(leafy);
        assert_eq!(validate(&chain, &tris).unwrap().max_depth, STACK_SIZE as u32);
    }
}

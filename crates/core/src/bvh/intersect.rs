//! The ray-primitive tests of the traversal: the two ray-triangle tests
//! ([`intersect_watertight`], the default, and [`intersect_triangle`],
//! Möller-Trumbore, the paper's), the exact sign [`exact_diff_sign`] behind
//! the watertight test's fall-back, and the robust slab test [`ray_box`]
//! with its prepared [`SlabRay`]. Keep in sync with `shaders/shared/bvh.wgsl`
//! (same float operations in the same order, so the shader gives the same
//! bits).

use glam::Vec3;

/// Factor applied to a box's exit distance: `1 + 2 ulp(1)`, Ize's "2-ulp
/// solution" (Thiago Ize, "Robust BVH Ray Traversal", JCGT 2(2), 2013), so
/// that rounding in the slab test never lets a ray slip between boxes.
pub const FAR_PAD: f32 = 1.0 + 2.0 * f32::EPSILON;

/// Factor applied to the end of the interval boxes are culled against
/// (the best `t` so far for a closest hit, `t_max` for an any hit):
/// `1 + 2^-12`, exact in f32. A triangle's computed `t` and its box's
/// computed entry distance round differently (a triangle lying in its
/// box's face plane gives entry distances an ulp past its `t`), so an
/// unpadded bound can cull the box of a triangle that would have won by
/// an ulp or tied; which boxes that happens to depends on the layout. With
/// the pad, every triangle whose `t` rounds to at most the bound is
/// tested, so both layouts return the same hit (render contract section
/// 2). Acceptance is unchanged (`t < best`, or `t <= t_max`): the pad only
/// visits a few more boxes.
pub const BOUND_PAD: f32 = 1.0 + 1.0 / 4096.0;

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

#[cfg(test)]
mod tests {
    use super::*;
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
}

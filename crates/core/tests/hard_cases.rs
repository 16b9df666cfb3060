//! Numerically hard cases of the core math (issue 5): the watertight
//! intersector's exact sign and tie rule, signed zeros, grazing rays, the
//! ONB at and near the poles, and keys on the faces of the ray AABB and of
//! flat AABBs. Seeded inputs; exact equality for integers and signs, stated
//! tolerances for floats.

use rayorder_core::bvh::{exact_diff_sign, intersect_triangle, intersect_watertight, WatertightRay};
use rayorder_core::keys::{key192_components, key32, morton3, translate, KeyParams};
use rayorder_core::sampling::onb_duff;
use rayorder_core::Vec3;

/// SplitMix64.
struct Rng(u64);

impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    fn unit(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32
    }

    /// A finite float with a random sign, significand and exponent in
    /// `2^-60 .. 2^60` (so that products stay far from overflow), or a
    /// signed zero or a subnormal now and then.
    fn float(&mut self) -> f32 {
        let r = self.next_u64();
        match r % 16 {
            0 => 0.0,
            1 => -0.0,
            2 => f32::from_bits((r >> 8) as u32 & 0x807f_ffff), // subnormal or zero
            _ => {
                let sign = ((r >> 4) & 1) as u32;
                let exp = 127 - 60 + ((r >> 5) % 121) as u32;
                f32::from_bits(sign << 31 | exp << 23 | ((r >> 16) as u32 & 0x7f_ffff))
            }
        }
    }
}

/// The sign of `a b - c d` in f64, exact: products of two f32 fit an f64,
/// and a correctly rounded difference keeps its sign (0 only when equal).
fn sign_f64(a: f32, b: f32, c: f32, d: f32) -> i32 {
    let x = a as f64 * b as f64 - c as f64 * d as f64;
    (x > 0.0) as i32 - (x < 0.0) as i32
}

#[test]
fn exact_diff_sign_matches_the_f64_definition() {
    let mut rng = Rng(0x5151);
    for i in 0..200_000 {
        let (a, b, c, d) = (rng.float(), rng.float(), rng.float(), rng.float());
        assert_eq!(exact_diff_sign(a, b, c, d), sign_f64(a, b, c, d), "case {i}: {a:e} {b:e} {c:e} {d:e}");
        // The products rounded to f32 are equal but the exact ones are
        // not: neighbours in the last bit, the case the fall-back is for.
        let a1 = f32::from_bits(a.to_bits() ^ 1);
        assert_eq!(exact_diff_sign(a, b, a1, b), sign_f64(a, b, a1, b), "case {i} (1 ulp)");
        // Swapped operands: exactly antisymmetric, equal products give 0.
        assert_eq!(exact_diff_sign(c, d, a, b), -exact_diff_sign(a, b, c, d));
        assert_eq!(exact_diff_sign(a, b, b, a), 0);
    }
    // Hand-made: 3 * 5 vs 15 * 1 and friends, exponents far apart.
    assert_eq!(exact_diff_sign(3.0, 5.0, 15.0, 1.0), 0);
    assert_eq!(exact_diff_sign(3.0, 5.0, 15.0, 1.000_000_1), -1);
    assert_eq!(exact_diff_sign(1e-30, 1e30, 1.0, 1.0), sign_f64(1e-30, 1e30, 1.0, 1.0));
    assert_eq!(exact_diff_sign(-0.0, 5.0, 0.0, -7.0), 0);
    assert_eq!(exact_diff_sign(f32::MIN_POSITIVE / 8.0, 1.0, 0.0, 3.0), 1);
    assert_eq!(exact_diff_sign(-2.0, 3.0, -6.0, 1.0), 0);
    assert_eq!(exact_diff_sign(-2.0, 3.0, 6.0, -1.0), 0);
    assert_eq!(exact_diff_sign(-2.0, 3.0, 1.0, 1.0), -1);
}

fn wt(v: [Vec3; 3], o: Vec3, d: Vec3) -> Option<(f32, f32, f32)> {
    intersect_watertight(v[0], v[1], v[2], &WatertightRay::new(o, d))
}

/// A fan of `n` triangles around `c` in the plane `z = 0`, alternating
/// windings (both faces count, spec 2) — a closed neighbourhood of `c`.
fn fan(c: Vec3, n: usize) -> Vec<[Vec3; 3]> {
    let p = |i: usize| {
        let a = std::f32::consts::TAU * (i % n) as f32 / n as f32;
        c + Vec3::new(a.cos(), a.sin(), 0.0)
    };
    (0..n).map(|i| if i % 2 == 0 { [c, p(i), p(i + 1)] } else { [p(i + 1), p(i), c] }).collect()
}

#[test]
fn watertight_hits_a_shared_edge_or_vertex_exactly_once() {
    // A square split along its diagonal: every ray through the diagonal
    // (exactly representable points, axis-aligned and tilted directions).
    let q = [Vec3::ZERO, Vec3::new(1.0, 0.0, 0.0), Vec3::new(1.0, 1.0, 0.0), Vec3::new(0.0, 1.0, 0.0)];
    let tris = [[q[0], q[1], q[2]], [q[0], q[2], q[3]]];
    let dirs = [-Vec3::Z, Vec3::new(0.0, -0.0, -1.0), Vec3::new(0.3, -0.2, -1.0), Vec3::new(-0.5, 0.25, 1.0)];
    let mut rng = Rng(7);
    for k in 0..=1024 {
        let s = k as f32 / 1024.0;
        for d in dirs {
            let p = Vec3::new(s, s, 0.0);
            let o = p - d * 2.0;
            let hits = tris.iter().filter(|t| wt(**t, o, d).is_some()).count();
            // Corners (s = 0 or 1) are vertices of the square's boundary:
            // there the ray may leave the open mesh, inside it must not.
            if k != 0 && k != 1024 {
                assert_eq!(hits, 1, "diagonal point {s} dir {d:?}");
            }
        }
        // Random points near the edge, within a few ulps.
        let e = rng.unit() * 4e-7 - 2e-7;
        let p = Vec3::new(s, s + e, 0.0);
        let hits = tris.iter().filter(|t| wt(**t, p + Vec3::Z, -Vec3::Z).is_some()).count();
        if k != 0 && k != 1024 {
            assert_eq!(hits, 1, "near-diagonal point ({s}, {}) ", s + e);
        }
    }
    // A vertex shared by fans of 6 and 7 triangles, rays straight at it.
    for n in [6, 7, 8] {
        for c in [Vec3::ZERO, Vec3::new(0.1, -0.3, 0.0), Vec3::new(1e3, 1e3, 0.0)] {
            let tris = fan(c, n);
            for d in dirs {
                let hits = tris.iter().filter(|t| wt(**t, c - d, d).is_some()).count();
                assert_eq!(hits, 1, "fan {n} at {c:?} dir {d:?}");
            }
        }
    }
}

#[test]
fn signed_zero_directions_give_finite_hits() {
    let tri = [Vec3::new(-1.0, -1.0, 0.0), Vec3::new(2.0, -1.0, 0.0), Vec3::new(-1.0, 2.0, 0.0)];
    for d in [
        Vec3::new(0.0, 0.0, -1.0),
        Vec3::new(-0.0, 0.0, -1.0),
        Vec3::new(0.0, -0.0, -1.0),
        Vec3::new(-0.0, -0.0, -1.0),
        Vec3::new(0.0, 0.0, 1.0),
        Vec3::new(-0.0, -0.0, 1.0),
    ] {
        let o = Vec3::new(0.0, 0.0, -d.z);
        let ray = WatertightRay::new(o, d);
        assert!(ray.shear.is_finite(), "{d:?}");
        assert_eq!(ray.axes[2], 2);
        let (t, u, v) = intersect_watertight(tri[0], tri[1], tri[2], &ray).expect("hit");
        assert_eq!(t, 1.0, "{d:?}");
        assert!(u.is_finite() && v.is_finite() && u >= 0.0 && v >= 0.0 && u + v <= 1.0);
        let mt = intersect_triangle(tri[0], tri[1], tri[2], o, d).expect("MT hit");
        assert_eq!(mt.0, 1.0);
    }
    // Parallel to the plane, in it: a miss, never NaN.
    for d in [Vec3::X, Vec3::new(1.0, -0.0, 0.0), Vec3::new(-1.0, 0.0, -0.0)] {
        assert_eq!(wt(tri, Vec3::new(-5.0, 0.0, 0.0), d), None);
    }
    // A zero direction: a miss.
    assert_eq!(wt(tri, Vec3::new(0.0, 0.0, 1.0), Vec3::ZERO), None);
    assert_eq!(wt(tri, Vec3::new(0.0, 0.0, 1.0), Vec3::new(-0.0, 0.0, -0.0)), None);
}

#[test]
fn rays_grazing_a_plane_at_1e6_radians() {
    // A large triangle in z = 0; rays descend toward it at 1e-6 rad from a
    // height h, meeting it at distance h / sin(1e-6).
    let tri = [Vec3::new(-1e4, -1e4, 0.0), Vec3::new(1e4, -1e4, 0.0), Vec3::new(0.0, 1e4, 0.0)];
    let a = 1e-6f64;
    for h in [1e-3f32, 1e-4, 2e-3] {
        for phi in [0.0f64, 0.7, 2.0, -2.5] {
            let d = Vec3::new((a.cos() * phi.cos()) as f32, (a.cos() * phi.sin()) as f32, -(a.sin() as f32));
            let o = Vec3::new(0.0, 0.0, h);
            let want = h as f64 / a.sin() / d.length() as f64;
            let (t, ..) = wt(tri, o, d).unwrap_or_else(|| panic!("h {h} phi {phi}: watertight missed"));
            assert!(((t as f64 - want) / want).abs() < 1e-5, "h {h} phi {phi}: t {t} vs {want}");
            let (t_mt, ..) = intersect_triangle(tri[0], tri[1], tri[2], o, d).expect("MT hit");
            assert!(((t_mt as f64 - want) / want).abs() < 1e-5);
            // Rising at 1e-6 rad from above: never meets the plane.
            let up = Vec3::new(d.x, d.y, -d.z);
            assert!(wt(tri, o, up).is_none_or(|(t, ..)| t <= 0.0), "h {h}: rising ray hit");
        }
    }
}

#[test]
fn onb_at_and_within_1e7_of_the_poles() {
    let mut normals = vec![Vec3::Z, -Vec3::Z, Vec3::new(0.0, 0.0, -0.0), Vec3::new(-0.0, -0.0, 1.0)];
    for s in [1.0f32, -1.0] {
        for (x, y) in
            [(1e-7, 0.0), (0.0, 1e-7), (-1e-7, 1e-7), (1e-7, -1e-7), (-0.0, -1e-7), (1e-8, 3e-8), (7e-8, 7e-8)]
        {
            normals.push(Vec3::new(x, y, s).normalize());
        }
    }
    for n in normals {
        // onb_duff's contract: unit n; the -0 z is the south pole's sign.
        let n = if n.z == 0.0 && n.x == 0.0 && n.y == 0.0 { Vec3::new(0.0, 0.0, -1.0) } else { n };
        let (b1, b2) = onb_duff(n);
        assert!(b1.is_finite() && b2.is_finite(), "{n:?}");
        for (a, b) in [(b1, b2), (b1, n), (b2, n)] {
            assert!(a.dot(b).abs() < 1e-6, "{n:?}: dot {}", a.dot(b));
        }
        for v in [b1, b2] {
            assert!((v.length() - 1.0).abs() < 1e-6, "{n:?}");
        }
        assert!((b1.cross(b2) - n).length() < 1e-5, "{n:?}: right-handed");
    }
}

#[test]
fn keys_on_every_face_of_the_ray_aabb() {
    let (min, max) = (Vec3::new(-1.0, 2.0, -8.0), Vec3::new(3.0, 6.0, 8.0));
    let p = KeyParams::from_aabb(min, max);
    let mid = (min + max) * 0.5;
    for axis in 0..3 {
        for (face, want) in [(min, 0u32), (max, 255)] {
            let mut o = mid;
            o[axis] = face[axis];
            let mut q = [128u32; 3];
            q[axis] = want;
            assert_eq!(key32(&p, o, Vec3::Z) & 0xff_ffff, morton3(q[0], q[1], q[2]), "axis {axis} face {want}");
            let c = key192_components(&p, o, Vec3::Z);
            assert_eq!(c[axis], if want == 0 { 0 } else { (1 << 24) - 1 }, "axis {axis}");
            let t = translate(&p, o);
            assert_eq!(t[axis], if want == 0 { 0.0 } else { 1.0 });
        }
    }
}

#[test]
fn keys_of_flat_aabbs() {
    // Zero extent on one axis and on all three (every ray from one point).
    let point = Vec3::new(0.5, -2.0, 3.0);
    for (min, max, flat) in [
        (Vec3::new(-1.0, -2.0, 0.0), Vec3::new(1.0, -2.0, 4.0), [false, true, false]),
        (point, point, [true, true, true]),
    ] {
        let p = KeyParams::from_aabb(min, max);
        for (i, &f) in flat.iter().enumerate() {
            assert_eq!(p.inv_extent[i] == 0.0, f, "axis {i}");
        }
        for o in [min, max, (min + max) * 0.5] {
            let t = translate(&p, o);
            for (i, &f) in flat.iter().enumerate() {
                if f {
                    assert_eq!(t[i], 0.0);
                }
            }
            // Directions at theta 0 and pi and phi +-pi: defined, in range.
            for d in [Vec3::Z, -Vec3::Z, Vec3::new(-1.0, 0.0, 0.0), Vec3::new(-1.0, -0.0, 0.0)] {
                let k = key32(&p, o, d);
                let c = key192_components(&p, o, d);
                if flat == [true, true, true] {
                    assert_eq!(k & 0xff_ffff, 0, "all-flat AABB: no origin bits");
                    assert_eq!(&c[..3], &[0, 0, 0]);
                }
                assert!(c[3..].iter().all(|&x| x < (1 << 21)), "{c:?}");
            }
        }
    }
    // theta 0 / pi and phi +pi / -pi give different keys (the bins of the
    // spec's edges: phi +pi is bin 15, -pi bin 0).
    let p = KeyParams::from_aabb(Vec3::ZERO, Vec3::ONE);
    assert_ne!(key32(&p, Vec3::ZERO, Vec3::Z), key32(&p, Vec3::ZERO, -Vec3::Z));
    assert_ne!(key32(&p, Vec3::ZERO, Vec3::new(-1.0, 0.0, 0.0)), key32(&p, Vec3::ZERO, Vec3::new(-1.0, -0.0, 0.0)));
}

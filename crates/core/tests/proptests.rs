//! Property tests (proptest, seeded by its own persistence) of the
//! watertight intersector against simple definitions: the exact sign
//! against f64 arithmetic, both faces alike, and a ray through a quad's
//! shared diagonal landing in exactly one of its two triangles. The keys,
//! scans, RLE, sorts and csd have theirs in `proptest_reorder.rs`.

use proptest::prelude::*;
use rayorder_core::bvh::{exact_diff_sign, intersect_watertight, WatertightRay};
use rayorder_core::Vec3;

/// Finite floats of every magnitude whose pairwise products stay finite.
fn finite() -> impl Strategy<Value = f32> {
    prop_oneof![
        Just(0.0f32),
        Just(-0.0f32),
        -1e18f32..1e18f32,
        -1.0f32..1.0f32,
        any::<f32>().prop_filter("finite, below 1e18", |x| x.is_finite() && x.abs() < 1e18),
    ]
}

fn sign_f64(a: f32, b: f32, c: f32, d: f32) -> i32 {
    let x = a as f64 * b as f64 - c as f64 * d as f64;
    (x > 0.0) as i32 - (x < 0.0) as i32
}

fn point() -> impl Strategy<Value = Vec3> {
    (-10.0f32..10.0, -10.0f32..10.0, -10.0f32..10.0).prop_map(|(x, y, z)| Vec3::new(x, y, z))
}

proptest! {
    #[test]
    fn exact_sign_is_the_sign_of_the_exact_difference(a in finite(), b in finite(), c in finite(), d in finite()) {
        prop_assert_eq!(exact_diff_sign(a, b, c, d), sign_f64(a, b, c, d));
        prop_assert_eq!(exact_diff_sign(c, d, a, b), -sign_f64(a, b, c, d));
    }

    #[test]
    fn both_faces_give_the_same_hit(v0 in point(), v1 in point(), v2 in point(), o in point(), d in point()) {
        let ray = WatertightRay::new(o, d);
        let front = intersect_watertight(v0, v1, v2, &ray);
        let back = intersect_watertight(v0, v2, v1, &ray);
        // The same hit or miss (the edge signs are exactly negated); the
        // sums det = U + V + W and T run in another order, so t, u and v
        // agree within rounding (4 ulps relative, 1e-6 absolute).
        prop_assert_eq!(front.is_some(), back.is_some());
        if let (Some(f), Some(b)) = (front, back) {
            let close = |x: f32, y: f32| (x - y).abs() <= 4.8e-7 * x.abs().max(y.abs()) + 1e-6;
            prop_assert!(close(f.0, b.0) && close(f.1, b.2) && close(f.2, b.1), "{:?} vs {:?}", f, b);
        }
        if let Some((t, u, v)) = front {
            prop_assert!(t.is_finite() && u >= 0.0 && v >= 0.0 && u + v <= 1.0 + 1e-6, "{t} {u} {v}");
        }
    }

    #[test]
    fn a_ray_through_a_shared_edge_hits_one_triangle(
        a in point(), b in point(), c in point(), e in point(), s in 0.001f32..0.999, o in point()
    ) {
        // Triangles (a, b, c) and (b, a, e) share the edge a-b; the ray
        // aims at a point of the edge from o. When c and e lie on opposite
        // sides of the edge as seen from o, the two triangles cover the
        // edge's neighbourhood and the ray must hit exactly one; on the same
        // side (a fold seen edge-on), none or both may.
        let p = a + (b - a) * s;
        let d = p - o;
        let ray = WatertightRay::new(o, d);
        let n = (b - a).cross(d);
        let (sc, se) = (n.dot(c - a), n.dot(e - a));
        prop_assume!(n.length() > 1e-3 && sc.abs() > 1e-3 * n.length() && se.abs() > 1e-3 * n.length());
                let t1 = intersect_watertight(a, b, c, &ray);
        let t2 = intersect_watertight(b, a, e, &ray);
        if sc * se < 0.0 {
            prop_assert_eq!(t1.is_some() as u32 + t2.is_some() as u32, 1, "{:?} {:?}", t1, t2);
        }
    }
}

//! BVH traversal against brute force on procedural meshes, both builders,
//! at several scales.

mod common;

use common::*;
use glam::Vec3;
use rayorder_accel::{Builder, BvhLayout, SceneBvh};
use rayorder_core::bvh::Query;

fn meshes() -> Vec<(&'static str, Vec<Tri>)> {
    let mut rng = Rng::new(0x5eed);
    vec![
        ("single", single()),
        ("two", two()),
        ("duplicates", duplicates()),
        ("soup-10", soup(&mut rng, 10)),
        ("soup-300", soup(&mut rng, 300)),
        ("soup-3000", soup(&mut rng, 3000)),
        ("grid-40", grid(40)),
        ("cube-shell-8", cube_shell(8)),
        ("sphere-24x48", sphere(24, 48)),
    ]
}

/// (scale, offset): unit, tiny (1e-4), large, and far from the origin.
const PLACEMENTS: [(f32, [f32; 3]); 4] =
    [(1.0, [0.0; 3]), (1e-4, [0.0; 3]), (1e4, [0.0, 0.0, 0.0]), (1.0, [1000.0, -250.0, 30.0])];

fn run(builder: Builder, rays: usize) {
    for (name, base) in meshes() {
        for (p, (scale, offset)) in PLACEMENTS.iter().enumerate() {
            let tris = transform(&base, *scale, Vec3::from_array(*offset));
            let bvh2 = SceneBvh::build_from_positions(&tris, builder, BvhLayout::Bvh2).unwrap();
            for layout in BvhLayout::ALL {
                let bvh = SceneBvh::build_from_positions(&tris, builder, layout).unwrap();
                let stats = bvh.stats();
                assert_eq!(stats.triangles, tris.len());
                let label = format!("{name} x{scale} +{offset:?} {builder:?} {layout}");
                same_closest_hits(&label, &bvh, &bvh2, &tris, rays, 1000 + p as u64);
                let seen = check(&label, &bvh, &tris, rays, 1000 + p as u64);
                println!(
                "{label}: {} tris, {} nodes, depth {}, {} rays, {} hits, {} ties, {} any-hit queries ({} hit), {} rounding cases ({} differ, {} of them closest hits)",
                tris.len(),
                stats.nodes,
                stats.max_depth,
                seen.rays,
                seen.hits,
                seen.ties,
                seen.any_queries,
                seen.any_hits,
                seen.rounding_cases,
                seen.rounding_differences,
                seen.closest_differences
            );
                assert!(seen.hits > 0, "{label}: no ray hit anything");
            }
        }
    }
}

/// Closest hits do not depend on the layout (render contract section 2:
/// a tie in t goes to the lower triangle index, and boxes are culled
/// against a padded bound): the same t, triangle and barycentrics, bit for
/// bit, from both layouts, on every ray whose hits all enter their own
/// exact box (brute force). The others are rounding cases, where the
/// intersector reports a hit that its own box test rejects (an origin
/// within an ulp of the triangle's plane), and either answer is right.
fn same_closest_hits(label: &str, a: &SceneBvh, b: &SceneBvh, tris: &[Tri], count: usize, seed: u64) {
    let mut rng = Rng::new(seed ^ 0xabcd);
    let mut rounding = 0;
    for (r, (origin, dir)) in rays(&mut rng, tris, count).into_iter().enumerate() {
        if brute_hits(tris, origin, dir).iter().any(|h| !h.enters_box) {
            rounding += 1;
            continue;
        }
        let q = Query::closest(origin, dir);
        let (x, y) = (a.traverse(&q).hit, b.traverse(&q).hit);
        assert_eq!(
            (x.t.to_bits(), x.u.to_bits(), x.v.to_bits(), x.prim),
            (y.t.to_bits(), y.u.to_bits(), y.v.to_bits(), y.prim),
            "{label} ray {r}: {x:?} vs bvh2 {y:?}"
        );
    }
    assert!(rounding * 2 <= count, "{label}: {rounding} of {count} rays are rounding cases");
}

#[test]
fn ploc_matches_brute_force() {
    run(Builder::Ploc, 3000);
}

#[test]
fn median_matches_brute_force() {
    run(Builder::Median, 1000);
}

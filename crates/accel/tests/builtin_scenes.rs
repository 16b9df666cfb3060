//! Every built-in scene: the BVH builds, keeps its invariants, and agrees
//! with brute force on seeded rays.

mod common;

use common::*;
use rayorder_accel::{BvhLayout, SceneBvh};
use rayorder_core::bvh::{validate, validate_cwbvh, BvhRef};
use rayorder_scene::builtin;

#[test]
fn builtin_scenes_match_brute_force() {
    let mut failures = Vec::new();
    for name in builtin::NAMES {
        let scene = match builtin::build(name) {
            Ok(scene) => scene,
            Err(e) => {
                failures.push(format!("builtin:{name}: {e}"));
                continue;
            }
        };
        let positions: Vec<Tri> = scene.triangles.iter().map(|t| t.positions).collect();
        for layout in BvhLayout::ALL {
            let bvh = SceneBvh::build(&scene, layout).unwrap();
            // The layout the builder returns passes its validation
            // (which includes: every box contains its child's exact box).
            match bvh.view() {
                BvhRef::Bvh2 { nodes, triangles } => validate(nodes, triangles).map(|_| ()),
                BvhRef::Cwbvh { nodes, triangles } => validate_cwbvh(nodes, triangles).map(|_| ()),
            }
            .unwrap();
            assert_eq!(bvh.stats().triangles, positions.len());
            // Brute force costs triangles x rays: keep it near 1e8 tests.
            let rays = (100_000_000 / positions.len()).clamp(64, 2000);
            let seen = check(&format!("builtin:{name} {layout}"), &bvh, &positions, rays, 42);
            println!("builtin:{name} {layout}: {:?} {seen:?}", bvh.stats());
        }
    }
    assert!(failures.is_empty(), "built-in scenes that did not build: {failures:?}");
}

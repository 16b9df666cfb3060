//! Every built-in scene: the BVH builds, keeps its invariants, and agrees
//! with brute force on seeded rays.

mod common;

use common::*;
use rayorder_accel::Bvh;
use rayorder_core::bvh::validate;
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
        let bvh = Bvh::build(&scene).unwrap();
        validate(bvh.nodes(), bvh.triangles()).unwrap();
        assert_eq!(bvh.stats().triangles, positions.len());
        // Brute force costs triangles x rays: keep it near 1e8 tests.
        let rays = (100_000_000 / positions.len()).clamp(64, 2000);
        let seen = check(&format!("builtin:{name}"), &bvh, &positions, rays, 42);
        println!("builtin:{name}: {:?} {seen:?}", bvh.stats());
    }
    assert!(failures.is_empty(), "built-in scenes that did not build: {failures:?}");
}

//! Building: errors, the layout's invariants, stats, and the depth fallback.

mod common;

use common::*;
use glam::Vec3;
use rayorder_accel::{AccelError, Builder, Bvh, BvhLayout, SceneBvh, MAX_LEAF_SIZE};
use rayorder_core::bvh::{validate, BvhSlot, Query, STACK_SIZE};
use rayorder_scene::{Scene, Triangle};

/// Every invariant a built BVH promises, for `positions` in scene order.
fn check_layout(bvh: &Bvh, positions: &[Tri]) {
    let stats = bvh.stats();
    let shape = validate(bvh.nodes(), bvh.triangles()).unwrap();
    assert_eq!(stats.nodes, bvh.nodes().len());
    assert_eq!(stats.nodes, shape.nodes);
    assert_eq!(stats.leaves, shape.leaves);
    assert_eq!(stats.max_depth, shape.max_depth);
    assert_eq!(stats.max_leaf_size, shape.max_leaf_size);
    assert!(stats.max_depth as usize <= STACK_SIZE);
    assert!(stats.max_leaf_size >= 1 && stats.max_leaf_size <= MAX_LEAF_SIZE);
    assert_eq!(stats.triangles, positions.len());
    assert_eq!(shape.leaf_triangles, positions.len());
    // Each scene triangle exactly once, vertices bit for bit.
    let mut seen = vec![false; positions.len()];
    for tri in bvh.triangles() {
        let p = tri.prim as usize;
        assert!(!seen[p], "triangle {p} twice");
        seen[p] = true;
        let want = positions[p].map(|v| v.to_array().map(f32::to_bits));
        let got = tri.vertices().map(|v| v.to_array().map(f32::to_bits));
        assert_eq!(got, want);
        assert_eq!((tri._pad1, tri._pad2), (0, 0));
    }
    // Leaves tile the triangle buffer (each triangle in exactly one leaf).
    let mut covered = vec![0u8; positions.len()];
    for node in bvh.nodes() {
        for i in 0..2 {
            let s = node.slot(i);
            if s.is_leaf() {
                for c in &mut covered[s.child as usize..(s.child + s.count) as usize] {
                    *c += 1;
                }
            }
        }
    }
    assert!(covered.iter().all(|&c| c == 1));
    // Bytes for upload.
    assert_eq!(bytemuck::cast_slice::<_, u8>(bvh.nodes()).len(), 64 * bvh.nodes().len());
    assert_eq!(bytemuck::cast_slice::<_, u8>(bvh.triangles()).len(), 48 * bvh.triangles().len());
}

#[test]
fn empty_scene_is_an_error() {
    assert_eq!(Bvh::build(&Scene::default()).unwrap_err(), AccelError::EmptyScene);
    for builder in [Builder::Ploc, Builder::Median] {
        assert_eq!(Bvh::build_from_positions(&[], builder).unwrap_err(), AccelError::EmptyScene);
    }
}

#[test]
fn non_finite_vertex_is_an_error() {
    let mut tris = two();
    tris.push([Vec3::ZERO, Vec3::new(f32::NAN, 0.0, 0.0), Vec3::ONE]);
    assert_eq!(Bvh::build_from_positions(&tris, Builder::Ploc).unwrap_err(), AccelError::NonFinite { index: 2 });
    tris[2][1].x = f32::INFINITY;
    assert_eq!(Bvh::build_from_positions(&tris, Builder::Median).unwrap_err(), AccelError::NonFinite { index: 2 });
}

#[test]
fn single_triangle_is_a_root_leaf() {
    for builder in [Builder::Ploc, Builder::Median] {
        let tris = single();
        let bvh = Bvh::build_from_positions(&tris, builder).unwrap();
        check_layout(&bvh, &tris);
        assert_eq!(bvh.nodes().len(), 1);
        let root = bvh.nodes()[0];
        assert_eq!(root.slot(0).count, 1);
        assert_eq!(root.slot(1), BvhSlot::EMPTY);
        let stats = bvh.stats();
        assert_eq!((stats.leaves, stats.max_depth, stats.triangles), (1, 1, 1));
        let hit = bvh.traverse(&Query::closest(Vec3::new(0.2, 0.2, 5.0), Vec3::new(0.0, -0.0, -1.0))).hit;
        assert_eq!(hit.prim, 0);
    }
}

#[test]
fn layout_invariants_across_sizes() {
    let mut rng = Rng::new(7);
    for n in [1usize, 2, 3, 8, 9, 17, 100, 1000, 20_000] {
        let tris = soup(&mut rng, n);
        for builder in [Builder::Ploc, Builder::Median] {
            let bvh = Bvh::build_from_positions(&tris, builder).unwrap();
            check_layout(&bvh, &tris);
            assert_eq!(bvh.stats().builder, builder);
            assert!(!bvh.stats().fell_back);
        }
    }
    for tris in [grid(30), cube_shell(6), sphere(16, 32), duplicates()] {
        let bvh = Bvh::build_from_positions(&tris, Builder::Ploc).unwrap();
        check_layout(&bvh, &tris);
    }
}

#[test]
fn build_from_scene_reports_scene_indices() {
    let mut rng = Rng::new(11);
    let mut tris: Vec<Triangle> = soup(&mut rng, 500).into_iter().map(|[a, b, c]| Triangle::new(a, b, c)).collect();
    // A degenerate triangle: the scene drops it before the BVH sees it.
    tris.insert(3, Triangle::new(Vec3::ZERO, Vec3::ZERO, Vec3::ONE));
    let scene = Scene::from_triangles("soup", "test", tris, Vec::new()).unwrap();
    let positions: Vec<Tri> = scene.triangles.iter().map(|t| t.positions).collect();
    let bvh = Bvh::build(&scene).unwrap();
    check_layout(&bvh, &positions);
    assert_eq!(bvh.stats().builder, Builder::Ploc);
    for layout in BvhLayout::ALL {
        let bvh = SceneBvh::build(&scene, layout).unwrap();
        assert_eq!((bvh.layout(), bvh.stats().layout), (layout, layout));
        assert_eq!(bvh.stats().builder, Builder::Ploc);
        let seen = check(&format!("scene soup, {layout}"), &bvh, &positions, 500, 3);
        assert!(seen.hits > 0, "{layout}");
    }
}

/// Triangles at exponentially growing distances: agglomerative clustering
/// chains them, deeper than the stack, and the build falls back to the
/// median builder.
#[test]
fn too_deep_falls_back_to_median() {
    let tris = exponential_chain();
    let bvh = Bvh::build_from_positions(&tris, Builder::Ploc).unwrap();
    check_layout(&bvh, &tris);
    println!("exponential chain: {:?}", bvh.stats());
    assert!(bvh.stats().fell_back, "PLOC built depth {} (expected > {STACK_SIZE})", bvh.stats().max_depth);
    assert_eq!(bvh.stats().builder, Builder::Median);
    check("exponential chain", &SceneBvh::Bvh2(bvh), &tris, 2000, 5);
}

/// Triangles at exponentially growing distances, 120 of them.
fn exponential_chain() -> Vec<Tri> {
    let mut tris = Vec::new();
    let mut x = 1.0f32;
    for _ in 0..120 {
        let s = x * 0.01;
        tris.push([Vec3::new(x, 0.0, 0.0), Vec3::new(x + s, 0.0, 0.0), Vec3::new(x, s, s)]);
        x *= 1.9;
    }
    tris
}

/// The same chain in the wide layout: built (within the stack) and traced
/// like brute force.
#[test]
fn too_deep_chain_in_the_wide_layout() {
    let tris = exponential_chain();
    let bvh = SceneBvh::build_from_positions(&tris, Builder::Ploc, BvhLayout::Cwbvh).unwrap();
    assert!(bvh.stats().max_depth as usize <= STACK_SIZE, "{:?}", bvh.stats());
    check("exponential chain, cwbvh", &bvh, &tris, 2000, 5);
}

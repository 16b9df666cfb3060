//! The wide layout's own invariants: every dequantized child box contains
//! the child's exact box (checked by `validate_cwbvh`, which must also
//! catch a box shrunk by one quantization step), malformed records are
//! refused, and huge and tiny scenes build (obvhs's conversion works on
//! power-of-two-scaled positions).

mod common;

use common::*;
use glam::Vec3;
use rayorder_accel::{Builder, BvhLayout, SceneBvh};
use rayorder_core::bvh::{validate_cwbvh, BvhLayoutError, BvhRef, CwbvhChild, CwbvhNode};

fn wide(tris: &[Tri]) -> (Vec<CwbvhNode>, Vec<rayorder_core::bvh::BvhTriangle>) {
    match SceneBvh::build_from_positions(tris, Builder::Ploc, BvhLayout::Cwbvh).unwrap().view() {
        BvhRef::Cwbvh { nodes, triangles } => (nodes.to_vec(), triangles.to_vec()),
        BvhRef::Bvh2 { .. } => unreachable!("asked for the wide layout"),
    }
}

/// Shrinking any plane of any child by one step makes the layout
/// non-conservative, unless that plane was not tight (the exact box does
/// not touch the shrunk plane), which the check then accepts.
#[test]
fn a_box_shrunk_by_one_step_is_caught() {
    let mut rng = Rng::new(11);
    let tris = soup(&mut rng, 2000);
    let (nodes, triangles) = wide(&tris);
    validate_cwbvh(&nodes, &triangles).unwrap();
    let mut caught = 0;
    for n in 0..nodes.len().min(40) {
        for slot in 0..8 {
            if nodes[n].child(slot) == CwbvhChild::Empty {
                continue;
            }
            let mut bad = nodes.clone();
            let node = &mut bad[n];
            if node.q_hi_x[slot] == 0 || node.q_hi_x[slot] <= node.q_lo_x[slot] {
                continue;
            }
            node.q_hi_x[slot] -= 1;
            if let Err(e) = validate_cwbvh(&bad, &triangles) {
                assert!(matches!(e, BvhLayoutError::NotConservative { .. }), "{e}");
                caught += 1;
            }
        }
    }
    // The builder rounds every plane to the tightest step outward, so
    // nearly every shrunk plane cuts into its child.
    assert!(caught > 20, "only {caught} shrunk boxes caught");
}

#[test]
fn malformed_records_are_refused() {
    let tris = grid(6);
    let (nodes, triangles) = wide(&tris);
    assert_eq!(validate_cwbvh(&[], &triangles), Err(BvhLayoutError::NoNodes));
    // An inner bit without an inner meta.
    let mut bad = nodes.clone();
    let (n, slot) = (0..nodes.len())
        .flat_map(|n| (0..8).map(move |i| (n, i)))
        .find(|&(n, i)| matches!(nodes[n].child(i), CwbvhChild::Leaf { .. }))
        .unwrap();
    bad[n].imask |= 1 << slot;
    assert!(matches!(validate_cwbvh(&bad, &triangles), Err(BvhLayoutError::BadMeta { .. })));
    // A leaf past the triangle buffer.
    let short = &triangles[..triangles.len() - 1];
    assert!(matches!(validate_cwbvh(&nodes, short), Err(BvhLayoutError::LeafOutOfRange { .. })));
    // A zero grid exponent.
    let mut bad = nodes.clone();
    bad[0].e[1] = 0;
    assert!(matches!(validate_cwbvh(&bad, &triangles), Err(BvhLayoutError::BadMeta { .. })));
}

/// Huge (up to 1e30) and tiny (down to 1e-30) placements build without
/// falling back (obvhs's conversion runs on power-of-two-scaled positions)
/// and validate; where the triangle tests' products stay in range (1e-15
/// to 1e15 here) they trace like brute force.
#[test]
fn huge_and_tiny_scenes_build() {
    let mut rng = Rng::new(5);
    let base = soup(&mut rng, 300);
    for scale in [1e30f32, 1e15, 1e-15, 1e-30] {
        let tris = transform(&base, scale, Vec3::ZERO);
        let bvh = SceneBvh::build_from_positions(&tris, Builder::Ploc, BvhLayout::Cwbvh).unwrap();
        assert!(!bvh.stats().fell_back, "x{scale}: {:?}", bvh.stats());
        if let BvhRef::Cwbvh { nodes, triangles } = bvh.view() {
            validate_cwbvh(nodes, triangles).unwrap();
        }
        if (1e-16..1e16).contains(&scale) {
            let seen = check(&format!("soup x{scale} cwbvh"), &bvh, &tris, 500, 9);
            assert!(seen.hits > 0, "x{scale}");
        }
    }
}

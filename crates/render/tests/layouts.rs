//! The BVH layouts of one CPU `Renderer` (issue 11): frames of either
//! layout from one renderer, the layout not yet used built when a frame
//! first asks for it and kept, the report naming the layout with its
//! nodes, bytes and build time, and the same image from both.

use rayorder_core::settings::{BvhLayout, FrameSettings, Order};
use rayorder_render::Renderer;

#[test]
fn the_layout_a_frame_asks_for_is_built_once_and_kept() {
    let scene = rayorder_scene::builtin::build("forest").unwrap();
    let camera = scene.camera_or_framed();
    let cpu = Renderer::new(&scene).unwrap();
    assert_eq!(cpu.built_layouts(), [BvhLayout::default()]);
    let s = FrameSettings { width: 48, height: 36, spp: 4, scramble: true, ..Default::default() };
    let wide = cpu.render(&camera, &s).unwrap();
    assert_eq!(cpu.built_layouts(), [BvhLayout::Cwbvh], "the default frame builds nothing more");
    let mut build_ms = None;
    for order in Order::ALL {
        let f = cpu.render(&camera, &FrameSettings { order, bvh: BvhLayout::Bvh2, ..s }).unwrap();
        assert_eq!(cpu.built_layouts(), BvhLayout::ALL, "{order}");
        let stats = cpu.bvh(BvhLayout::Bvh2).unwrap().stats();
        let r = &f.report;
        assert_eq!((r.bvh.as_str(), r.bvh_nodes, r.bvh_bytes), ("bvh2", stats.nodes as u64, stats.bytes()));
        assert_eq!(*build_ms.get_or_insert(r.bvh_build_ms), r.bvh_build_ms, "{order}: rebuilt");
        assert_eq!(r.ao_checksum, wide.report.ao_checksum, "{order}: bvh2 gives another image");
        assert_eq!(f.rgb, wide.rgb, "{order}");
    }
    let stats = cpu.bvh(BvhLayout::Cwbvh).unwrap().stats();
    let r = &wide.report;
    assert_eq!((r.bvh.as_str(), r.bvh_nodes, r.bvh_bytes), ("cwbvh", stats.nodes as u64, stats.bytes()));
    assert_eq!(r.bvh_bytes, stats.node_bytes + stats.triangle_bytes);
    assert_eq!(stats.triangle_bytes, scene.triangles.len() as u64 * 48);
    // Made for the binary layout, a renderer builds only that one for its frames.
    let bvh2 = Renderer::with_layout(&scene, BvhLayout::Bvh2).unwrap();
    let f = bvh2.render(&camera, &FrameSettings { bvh: BvhLayout::Bvh2, ..s }).unwrap();
    assert_eq!((bvh2.built_layouts(), f.report.ao_checksum.as_str()), (vec![BvhLayout::Bvh2], r.ao_checksum.as_str()));
}

#[test]
fn lockstep_statistics_use_the_frames_layout() {
    let scene = rayorder_scene::builtin::build("corner").unwrap();
    let camera = scene.camera_or_framed();
    let cpu = Renderer::new(&scene).unwrap();
    let s = FrameSettings { width: 24, height: 16, spp: 2, order: Order::Hash32, ..Default::default() };
    let mut per_layout = Vec::new();
    for bvh in BvhLayout::ALL {
        let (stats, frame) = cpu.lockstep_stats(&camera, &FrameSettings { bvh, ..s }, &[8]).unwrap();
        assert_eq!(frame.report.bvh, bvh.name());
        per_layout.push(stats[0]);
    }
    // The same rays are cast; the node counts are each layout's own.
    assert_eq!(per_layout[0].rays_cast, per_layout[1].rays_cast);
    assert_ne!(per_layout[0].nodes_per_ray, per_layout[1].nodes_per_ray, "both counted the same tree?");
}

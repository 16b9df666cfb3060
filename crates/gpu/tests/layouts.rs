//! The BVH layouts of one `GpuRenderer` (issue 11): a renderer made for a
//! scene renders frames of either layout, building, uploading and warming
//! up the one it has not used yet when a frame first asks for it, then
//! keeping it; the report names the layout with its nodes, bytes and build
//! time; and a BVH larger than one storage binding is refused, for each
//! layout, before it is allocated, naming the buffer, its bytes and the
//! limit. Without an adapter these fail unless `RAYORDER_SKIP_GPU=1`.

use rayorder_accel::SceneBvh;
use rayorder_core::settings::{BvhLayout, FrameSettings, Order};
use rayorder_gpu::context::test_context;
use rayorder_gpu::{GpuError, GpuRenderer};

fn small(order: Order, bvh: BvhLayout) -> FrameSettings {
    FrameSettings { width: 40, height: 30, spp: 4, scramble: true, order, bvh, ..Default::default() }
}

#[test]
fn the_layout_a_frame_asks_for_is_built_once_and_kept() {
    let Some(ctx) = test_context() else { return };
    let scene = rayorder_scene::builtin::build("city").unwrap();
    let camera = scene.camera_or_framed();
    let gpu = GpuRenderer::new(&ctx, &scene).unwrap();
    assert_eq!(gpu.built_layouts(), [BvhLayout::default()], "new builds the default layout only");
    let first = gpu.render(&camera, &small(Order::Static1d, BvhLayout::Cwbvh)).unwrap();
    assert_eq!(gpu.built_layouts(), [BvhLayout::Cwbvh]);
    let mut build_ms = None;
    for order in [Order::Static1d, Order::Static3d, Order::Hash32] {
        let f = gpu.render(&camera, &small(order, BvhLayout::Bvh2)).unwrap();
        assert_eq!(gpu.built_layouts(), BvhLayout::ALL, "{order}: both layouts kept");
        let stats = gpu.bvh_stats(BvhLayout::Bvh2).expect("bvh2 uploaded");
        let r = &f.report;
        assert_eq!(r.bvh, "bvh2");
        assert_eq!((r.bvh_nodes, r.bvh_bytes), (stats.nodes as u64, stats.bytes()), "{order}");
        assert_eq!(r.bvh_bytes, stats.node_bytes + stats.triangle_bytes);
        assert_eq!(stats.node_bytes, stats.nodes as u64 * 64, "BVH2 nodes are 64 bytes");
        // Built once: every frame reports the same build.
        assert_eq!(*build_ms.get_or_insert(r.bvh_build_ms), r.bvh_build_ms, "{order}: rebuilt");
        assert_eq!(r.ao_checksum, first.report.ao_checksum, "{order}: bvh2 gives another image");
    }
    let stats = gpu.bvh_stats(BvhLayout::Cwbvh).unwrap();
    let r = &first.report;
    assert_eq!((r.bvh.as_str(), r.bvh_nodes, r.bvh_bytes), ("cwbvh", stats.nodes as u64, stats.bytes()));
    assert_eq!(stats.node_bytes, stats.nodes as u64 * 80, "CWBVH nodes are 80 bytes");
    assert_eq!(r.bvh_build_ms, stats.build_ms);
    // A renderer made for the other layout builds that one first.
    let bvh2 = GpuRenderer::with_layout(&ctx, &scene, BvhLayout::Bvh2).unwrap();
    assert_eq!(bvh2.built_layouts(), [BvhLayout::Bvh2]);
    let f = bvh2.render(&camera, &small(Order::Hash192, BvhLayout::Bvh2)).unwrap();
    assert_eq!((f.report.bvh.as_str(), f.report.ao_checksum.as_str()), ("bvh2", first.report.ao_checksum.as_str()));
    assert_eq!(bvh2.built_layouts(), [BvhLayout::Bvh2]);
}

#[test]
fn the_any_hit_work_group_size_applies_to_every_layout() {
    let Some(ctx) = test_context() else { return };
    let scene = rayorder_scene::builtin::build("corner").unwrap();
    let camera = scene.camera_or_framed();
    let mut gpu = GpuRenderer::new(&ctx, &scene).unwrap();
    let want = gpu.render(&camera, &small(Order::Static1d, BvhLayout::Cwbvh)).unwrap().report.ao_checksum;
    // Set before the second layout exists: it is built with the new size.
    gpu.set_any_hit_workgroup_size(64).unwrap();
    assert_eq!(gpu.any_hit_workgroup_size(), 64);
    for bvh in BvhLayout::ALL {
        let f = gpu.render(&camera, &small(Order::Static1d, bvh)).unwrap();
        assert_eq!(f.report.ao_checksum, want, "{bvh} with work groups of 64");
    }
    // Set with both built: both rebuilt.
    gpu.set_any_hit_workgroup_size(256).unwrap();
    for bvh in BvhLayout::ALL {
        let f = gpu.render(&camera, &small(Order::Hash32, bvh)).unwrap();
        assert_eq!(f.report.ao_checksum, want, "{bvh} with work groups of 256");
    }
    // A size the device refuses changes nothing.
    let max = ctx.limits.max_compute_invocations_per_workgroup;
    assert!(gpu.set_any_hit_workgroup_size(max + 1).is_err());
    assert_eq!(gpu.any_hit_workgroup_size(), 256);
}

/// A device whose storage bindings hold at most `bytes`.
fn with_binding_limit(bytes: u64) -> Option<rayorder_gpu::GpuContext> {
    let mut ctx = test_context()?;
    ctx.limits.max_storage_buffer_binding_size = bytes;
    Some(ctx)
}

#[test]
fn a_bvh_past_one_storage_binding_is_refused_for_each_layout() {
    if test_context().is_none() {
        return;
    }
    let scene = rayorder_scene::builtin::build("armadillo").unwrap();
    for layout in BvhLayout::ALL {
        let stats = *SceneBvh::build(&scene, layout).unwrap().stats();
        // The node buffer is checked first, then the triangle buffer (the
        // larger one: 48 bytes per triangle).
        assert!(stats.node_bytes < stats.triangle_bytes, "{layout}: {stats:?}");
        let cases = [("node", stats.node_bytes, stats.nodes), ("triangle", stats.triangle_bytes, stats.triangles)];
        for (buffer, bytes, records) in cases {
            let limit = bytes - 1;
            let ctx = with_binding_limit(limit).unwrap();
            match GpuRenderer::with_layout(&ctx, &scene, layout) {
                Err(GpuError::Limits(msg)) => {
                    // The layout, the buffer, its bytes and the limit.
                    for part in [format!("{layout} BVH"), format!("{buffer} buffer"), format!("{bytes} bytes")] {
                        assert!(msg.contains(&part), "{layout} {buffer}: no `{part}` in: {msg}");
                    }
                    assert!(msg.contains(&format!("({records} records)")), "{msg}");
                    assert!(msg.contains(&format!("{limit} bytes")), "{layout} {buffer}: no limit in: {msg}");
                }
                Err(e) => panic!("{layout} {buffer}: expected a Limits error, got {e}"),
                Ok(_) => panic!("{layout} {buffer}: a {bytes}-byte buffer bound past a {limit}-byte limit"),
            }
        }
    }
}

/// A lost device before a layout's first frame: that frame fails with the
/// device fault, before anything of the layout is built.
#[test]
fn a_lost_device_ends_a_new_layouts_first_frame_with_an_error() {
    if test_context().is_none() {
        return;
    }
    let ctx = rayorder_gpu::GpuContext::new().expect("a second device on the same adapter");
    let scene = rayorder_scene::builtin::build("corner").unwrap();
    let gpu = GpuRenderer::new(&ctx, &scene).unwrap();
    ctx.device.destroy();
    let err = gpu.render(&scene.camera_or_framed(), &small(Order::Static1d, BvhLayout::Bvh2)).err();
    assert!(err.as_ref().is_some_and(|e| e.is_device_fault()), "{err:?}");
    assert_eq!(gpu.built_layouts(), [BvhLayout::Cwbvh]);
}

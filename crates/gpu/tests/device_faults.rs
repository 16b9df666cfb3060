//! Device faults (issue 5): a lost device ends a frame with an error, not a
//! panic or a hang, and a frame larger than the device's memory is refused
//! before its buffers are made. Each test makes its own device (the lost
//! one must not be the shared `test_context`); without an adapter they
//! fail unless `RAYORDER_SKIP_GPU=1`, like every GPU test.

use rayorder_core::layout::AoRay;
use rayorder_core::settings::FrameSettings;
use rayorder_gpu::context::test_context;
use rayorder_gpu::kernel::{read_buffer, storage, storage_init, uniform, PassTimer};
use rayorder_gpu::passes::primary::{PrimaryRays, PrimaryRaysBuffers};
use rayorder_gpu::{GpuContext, GpuError, GpuRenderer};

/// A fresh device, or `None` where `test_context` skips.
fn own_context() -> Option<GpuContext> {
    test_context()?;
    Some(GpuContext::new().expect("a second device on the same adapter"))
}

#[test]
fn a_lost_device_ends_the_frame_with_an_error() {
    let Some(ctx) = own_context() else { return };
    let scene = rayorder_scene::builtin::build("corner").unwrap();
    let gpu = GpuRenderer::new(&ctx, &scene).unwrap();
    let camera = scene.camera_or_framed();
    let s = FrameSettings { width: 24, height: 16, spp: 2, ..Default::default() };
    assert!(gpu.render(&camera, &s).is_ok());
    ctx.device.destroy();
    for _ in 0..2 {
        let err = gpu.render(&camera, &s).expect_err("a frame on a lost device");
        assert!(err.is_device_fault(), "{err}");
        assert!(matches!(err, GpuError::DeviceLost { .. }), "{err}");
    }
    assert!(ctx.lost().is_some_and(|r| r.contains("Destroyed")));
}

#[test]
fn passes_and_readbacks_on_a_lost_device_return_errors() {
    let Some(ctx) = own_context() else { return };
    ctx.device.destroy();
    // Buffers made on a lost device (create_buffer_init would panic here).
    let data = storage_init(&ctx, "data", &[1u32, 2, 3]);
    let _u = uniform(&ctx, "params", &[7u32; 4]);
    let rays = storage(&ctx, "rays", 64 * std::mem::size_of::<AoRay>() as u64);
    let scene = rayorder_scene::builtin::build("plane").unwrap();
    let basis = scene.camera_or_framed().basis(8, 8).unwrap();
    if let Ok(primary) = PrimaryRays::new(&ctx) {
        let mut timer = PassTimer::new(&ctx);
        let tile = rayorder_core::tile::TileRect::whole(8, 8);
        primary.record(&ctx, &mut timer, (&basis, &tile), PrimaryRaysBuffers { rays: &rays });
        let _ = timer.finish();
    }
    let err = read_buffer::<u32>(&ctx, &data, 3).expect_err("a readback on a lost device");
    assert!(err.is_device_fault(), "{err}");
}

#[test]
fn a_frame_past_the_memory_budget_is_tiled_to_fit_and_a_budget_below_one_tile_is_refused() {
    let Some(ctx) = test_context() else { return };
    let scene = rayorder_scene::builtin::build("corner").unwrap();
    let camera = scene.camera_or_framed();
    let s = FrameSettings { width: 512, height: 512, spp: 4, ..Default::default() };
    let whole = GpuRenderer::new(&ctx, &scene).unwrap().render(&camera, &s).unwrap();
    assert_eq!(whole.report.tiling.tiles, 1);
    // 512 x 512 pixels need 512 * 512 * 76 bytes in stage 1 alone: past an
    // 8 MiB device, so the frame is tiled to fit what the scene leaves.
    let small = ctx.clone().with_memory_budget(8 << 20, "the test's 8 MiB");
    let gpu = GpuRenderer::new(&small, &scene).unwrap();
    let tiled = gpu.render(&camera, &s).unwrap();
    let t = &tiled.report.tiling;
    assert!(t.tiles > 1 && t.peak_frame_bytes <= 8 << 20 && t.memory_budget < 8 << 20, "{t:?}");
    assert!(t.reason.contains("device memory"), "{}", t.reason);
    assert_eq!(tiled.report.ao_checksum, whole.report.ao_checksum);
    // A dynamic order with many samples: 512 AO slots of 96 bytes a pixel
    // even in a 16 x 16 tile (12.6 MB), refused with the numbers.
    let many = FrameSettings { width: 128, height: 96, spp: 512, order: rayorder_core::settings::Order::Hash192, ..s };
    let Err(err) = gpu.render(&camera, &many) else { panic!("no tile fits the 8 MiB device") };
    assert!(err.to_string().contains("below the smallest tile") && err.to_string().contains("12605440"), "{err}");
    // A device with less than a 16 x 16 tile's need once the scene is in:
    // refused before any pass, with the numbers.
    let tiny = ctx.with_memory_budget(16 << 10, "the test's 16 KiB");
    let gpu = GpuRenderer::new(&tiny, &scene).unwrap();
    let Err(err) = gpu.render(&camera, &s) else { panic!("a 16 x 16 tile needs more than 16 KiB") };
    let msg = err.to_string();
    assert!(matches!(err, GpuError::Limits(_)) && !err.is_device_fault(), "{msg}");
    assert!(msg.contains("below the smallest tile"), "{msg}");
}

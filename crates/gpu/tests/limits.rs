//! WebGPU default limits (issue 14 item 2): a device requested with
//! wgpu's default limits (8 storage buffers per stage, 128 MiB per
//! storage binding, 16 KiB of work-group memory, 256 invocations per work
//! group, 65,535 groups per dimension) renders the paper's frame size,
//! 1024 x 1024 x 16, with the checksum of the adapter's own limits, in a
//! dynamic order (hash32: keys, a radix sort of 16.7M pairs, gather).
//! `.ci/run` also runs the whole-frame tests (`frames`, `tiles`,
//! `effects`, ...) with `RAYORDER_LIMITS=webgpu`, so that every pass is
//! created under those limits.
//!
//! The AO is an integer count over N: the checksums must be equal.

use rayorder_core::settings::{FrameSettings, Order};
use rayorder_gpu::context::test_context;
use rayorder_gpu::{DeviceLimits, GpuContext, GpuRenderer};

#[test]
fn webgpu_default_limits_render_1024x1024x16_with_the_adapter_limits_checksum() {
    // Fails under CI without an adapter, skips only with RAYORDER_SKIP_GPU=1.
    if test_context().is_none() {
        return;
    }
    let scene = rayorder_scene::builtin::build("box-inside").unwrap();
    let camera = scene.camera_or_framed();
    let mut checksums = Vec::new();
    for limits in [DeviceLimits::Adapter, DeviceLimits::Webgpu] {
        let ctx = GpuContext::with_limits(limits).unwrap();
        if limits == DeviceLimits::Webgpu {
            let l = &ctx.limits;
            assert_eq!(l.max_storage_buffers_per_shader_stage, 8);
            assert_eq!(l.max_compute_workgroup_storage_size, 16 << 10);
            assert_eq!(l.max_compute_invocations_per_workgroup, 256);
            assert_eq!(l.max_storage_buffer_binding_size, 128 << 20);
        }
        let renderer = GpuRenderer::new(&ctx, &scene).unwrap();
        let settings = FrameSettings { width: 1024, height: 1024, spp: 16, order: Order::Hash32, ..Default::default() };
        let frame = renderer.render(&camera, &settings).unwrap();
        assert_eq!(frame.report.ao_rays + frame.report.ao_samples_below_surface, frame.report.hit_pixels * 16);
        eprintln!(
            "{} limits, hash32: {} tiles, checksum {}, {:.0} ms",
            limits.name(),
            frame.report.tiling.tiles,
            frame.report.ao_checksum,
            frame.report.total_ms
        );
        checksums.push(frame.report.ao_checksum);
    }
    assert_eq!(checksums[0], checksums[1], "adapter limits vs WebGPU limits");
}

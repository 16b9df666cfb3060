//! The scene loader's warnings (for example glTF point and line
//! primitives, which have no surface and are skipped) reach the frame
//! report's `warnings` on both backends.

use rayorder::core::settings::FrameSettings;
use rayorder::gpu::context::test_context;
use rayorder::gpu::GpuRenderer;
use rayorder::render::Renderer;

#[test]
fn loader_warnings_are_reported_by_both_backends() {
    let mut scene = rayorder::scene::builtin::build("corner").unwrap();
    let warnings = vec!["1 x primitives of mode Lines skipped".to_string()];
    scene.report.warnings = warnings.clone();
    let camera = scene.camera_or_framed();
    let settings = FrameSettings { width: 8, height: 8, spp: 1, ..Default::default() };
    let cpu = Renderer::new(&scene).unwrap().render(&camera, &settings).unwrap();
    assert_eq!(cpu.report.warnings, warnings);
    if let Some(ctx) = test_context() {
        let gpu = GpuRenderer::new(&ctx, &scene).unwrap().render(&camera, &settings).unwrap();
        assert_eq!(gpu.report.warnings, warnings);
    }
    // A scene without warnings reports none.
    let plain = rayorder::scene::builtin::build("corner").unwrap();
    let frame = Renderer::new(&plain).unwrap().render(&camera, &settings).unwrap();
    assert!(frame.report.warnings.is_empty());
}

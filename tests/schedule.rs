//! One schedule for both renderers (issue 10): on every built-in scene x
//! order x (lights on / off) x (textures on / off) x (N = 0 / N > 0), on
//! the CPU and the GPU, the passes a frame executes, in order, are the
//! `run` steps of the plan that `rayorder render --plan` prints for it, and
//! the report's `plan` and `skipped_passes` are that plan. Batches forced
//! small run the same passes with the same image. The BVH layout changes
//! no pass: the frames alternate between the layouts (and the forced
//! batches run both).

use rayorder::core::light::Light;
use rayorder::core::settings::{BvhLayout, FrameSettings, Order, SortAlgorithm};
use rayorder::gpu::context::test_context;
use rayorder::gpu::GpuRenderer;
use rayorder::render::{Frame, Renderer};
use rayorder::scene::Scene;

const SCENES: &[&str] = &["corner", "box-inside", "plane", "city", "forest", "armadillo", "lit-room"];

/// `scene` without lights, or with lights: its own, or else one point
/// light above it.
fn with_lights(scene: &Scene, on: bool) -> Scene {
    let mut s = scene.clone();
    if !on {
        s.lights.clear();
    } else if s.lights.is_empty() {
        let b = s.bounds();
        s.lights.push(Light::point(b.center() + glam::Vec3::Y * b.diagonal(), 10.0, [1.0, 1.0, 1.0]));
    }
    s
}

fn executed(frame: &Frame) -> Vec<String> {
    frame.report.passes.iter().map(|p| p.name.clone()).collect()
}

fn check(frame: &Frame, scene: &Scene, settings: &FrameSettings, what: &str) {
    assert_eq!(frame.report.bvh, settings.bvh.name(), "{what}: the report's layout");
    let plan = rayorder::render::plan(scene, settings).unwrap();
    assert_eq!(executed(frame), plan.run_names(), "{what}: executed passes are not the plan's run steps");
    let planned: Vec<(String, bool)> = frame.report.plan.iter().map(|p| (p.name.clone(), p.run)).collect();
    let printed: Vec<(String, bool)> = plan.planned().into_iter().map(|p| (p.name, p.run)).collect();
    assert_eq!(planned, printed, "{what}: the report's plan is not the printed plan");
    let skipped: Vec<String> = frame.report.skipped_passes.iter().map(|p| p.name.clone()).collect();
    let plan_skipped: Vec<String> = plan.skipped().into_iter().map(|p| p.name).collect();
    assert_eq!(skipped, plan_skipped, "{what}");
    // The text `--plan` prints lists the same passes, run and skipped.
    let text = plan.to_text();
    let lines: Vec<(bool, String)> = text
        .lines()
        .map(|l| (l.starts_with("run"), l.split_whitespace().nth(1).unwrap_or_default().to_string()))
        .collect();
    assert_eq!(lines.len(), frame.report.plan.len(), "{what}");
    for ((run, name), p) in lines.iter().zip(&frame.report.plan) {
        assert_eq!((*run, name.as_str()), (p.run, p.name.as_str()), "{what}");
    }
}

#[test]
fn every_builtin_order_and_effect_executes_exactly_its_plan_on_both_backends() {
    let ctx = test_context();
    for &name in SCENES {
        let base = rayorder::scene::builtin::build(name).unwrap();
        for lights in [false, true] {
            let scene = with_lights(&base, lights);
            let camera = scene.camera_or_framed();
            let cpu = Renderer::new(&scene).unwrap();
            let gpu = ctx.as_ref().map(|ctx| GpuRenderer::new(ctx, &scene).unwrap());
            let mut frames = 0usize;
            for order in Order::ALL {
                for textures in [false, true] {
                    for spp in [0, 3] {
                        let bvh = BvhLayout::ALL[frames % BvhLayout::ALL.len()];
                        frames += 1;
                        let settings =
                            FrameSettings { width: 24, height: 16, spp, order, textures, bvh, ..Default::default() };
                        let what = format!("{name} lights {lights} {order} textures {textures} spp {spp} {bvh}");
                        let c = cpu.render(&camera, &settings).unwrap();
                        check(&c, &scene, &settings, &format!("cpu {what}"));
                        if let Some(gpu) = &gpu {
                            let g = gpu.render(&camera, &settings).unwrap();
                            check(&g, &scene, &settings, &format!("gpu {what}"));
                            assert_eq!(executed(&g), executed(&c), "{what}: the backends ran different passes");
                        }
                    }
                }
            }
        }
    }
}

/// Batches of 7 rays on both renderers (many batches, a partial last one):
/// the same passes as one batch, and the same image.
#[test]
fn forced_small_batches_run_the_same_passes_with_the_same_image() {
    let ctx = test_context();
    for &name in &["corner", "lit-room"] {
        let scene = rayorder::scene::builtin::build(name).unwrap();
        let camera = scene.camera_or_framed();
        let cpu = Renderer::new(&scene).unwrap();
        let cpu_small = Renderer::new(&scene).unwrap().with_max_batch_rays(7);
        let gpu = ctx.as_ref().map(|ctx| GpuRenderer::new(ctx, &scene).unwrap().with_max_batch_rays(7));
        for order in Order::ALL {
            for (sort, bvh) in SortAlgorithm::ALL.into_iter().flat_map(|s| BvhLayout::ALL.map(|l| (s, l))) {
                let settings = FrameSettings { width: 20, height: 14, spp: 3, order, sort, bvh, ..Default::default() };
                let what = format!("{name} {order} {sort} {bvh}");
                let one = cpu.render(&camera, &settings).unwrap();
                let many = cpu_small.render(&camera, &settings).unwrap();
                assert_eq!(executed(&one), executed(&many), "{what}");
                assert_eq!(one.report.ao_checksum, many.report.ao_checksum, "{what}");
                assert_eq!(one.rgb, many.rgb, "{what}");
                assert_eq!(one.report.ao_rays, many.report.ao_rays, "{what}");
                assert_eq!(one.report.shadow_rays_cast, many.report.shadow_rays_cast, "{what}");
                if let Some(gpu) = &gpu {
                    let g = gpu.render(&camera, &settings).unwrap();
                    assert_eq!(executed(&g), executed(&one), "{what}");
                    assert_eq!(g.report.ao_checksum, one.report.ao_checksum, "{what}");
                    assert_eq!(g.report.ao_rays, one.report.ao_rays, "{what}");
                }
            }
        }
    }
}

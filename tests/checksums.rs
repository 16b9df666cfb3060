//! Pinned AO checksums: every built-in scene x order x sort x backend x
//! BVH layout, scrambled and not, at one small size. The table was recorded from the
//! code before the frame layer became one schedule (issue 10) and guards
//! every later change to the frame layer: an AO image is an integer count
//! per pixel (render contract section 4), so any change to what is traced
//! shows here bit for bit.
//!
//! The checksums of the two backends are pinned separately: the GPU and
//! the CPU agree up to float ties (contract section 5a), not bit for bit.
//! The BVH layouts are not: every frame is rendered with each layout
//! (`BvhLayout::ALL`), and both must give the one pinned checksum (closest
//! hit ties go to the lower triangle index, so the layouts find the same
//! hits; the values were recorded with the binary BVH, before the wide one
//! existed, and did not change).
//! Set `RAYORDER_PRINT_CHECKSUMS=1` to print the table instead of checking
//! it (after a deliberate change to the images, with the reason in the
//! commit).

use rayorder::core::settings::{BvhLayout, FrameSettings, Order, SortAlgorithm};
use rayorder::gpu::context::test_context;
use rayorder::gpu::GpuRenderer;
use rayorder::render::Renderer;

const SCENES: &[&str] = &["corner", "box-inside", "plane", "city", "forest", "armadillo", "lit-room"];

/// (scene, scrambled, backend, checksum), recorded at 48 x 32 x 4 spp.
const PINNED: &[(&str, bool, &str, &str)] = &[
    ("corner", false, "cpu", "f9cfc2e57414a965"),
    ("corner", false, "gpu", "f9cfc2e57414a965"),
    ("corner", true, "cpu", "8e0dd4051c21bd92"),
    ("corner", true, "gpu", "8e0dd4051c21bd92"),
    ("box-inside", false, "cpu", "df2c587b00ef4ff5"),
    ("box-inside", false, "gpu", "df2c587b00ef4ff5"),
    ("box-inside", true, "cpu", "f33f74d4fa2bb552"),
    ("box-inside", true, "gpu", "f33f74d4fa2bb552"),
    ("plane", false, "cpu", "3f44fc6c31411325"),
    ("plane", false, "gpu", "3f44fc6c31411325"),
    ("plane", true, "cpu", "3f44fc6c31411325"),
    ("plane", true, "gpu", "3f44fc6c31411325"),
    ("city", false, "cpu", "68966cacb5252c6b"),
    ("city", false, "gpu", "68966cacb5252c6b"),
    ("city", true, "cpu", "ab4d65a3a1d0b94b"),
    ("city", true, "gpu", "ab4d65a3a1d0b94b"),
    ("forest", false, "cpu", "7b7a9758e701bb4b"),
    ("forest", false, "gpu", "7b7a9758e701bb4b"),
    ("forest", true, "cpu", "4ecdc5fa49d2d8ab"),
    ("forest", true, "gpu", "4ecdc5fa49d2d8ab"),
    ("armadillo", false, "cpu", "82cfc8a3f0520725"),
    ("armadillo", false, "gpu", "82cfc8a3f0520725"),
    ("armadillo", true, "cpu", "8dc555443e35dee5"),
    ("armadillo", true, "gpu", "8dc555443e35dee5"),
    ("lit-room", false, "cpu", "1174b13506458fe5"),
    ("lit-room", false, "gpu", "1174b13506458fe5"),
    ("lit-room", true, "cpu", "9e8a118e577563f5"),
    ("lit-room", true, "gpu", "9e8a118e577563f5"),
];

fn combos() -> Vec<(Order, SortAlgorithm, BvhLayout)> {
    let mut out = Vec::new();
    for order in Order::ALL {
        let sorts: &[SortAlgorithm] = if order.is_dynamic() { &SortAlgorithm::ALL } else { &[SortAlgorithm::Radix] };
        for &sort in sorts {
            out.extend(BvhLayout::ALL.map(|bvh| (order, sort, bvh)));
        }
    }
    out
}

fn settings(order: Order, sort: SortAlgorithm, bvh: BvhLayout, scramble: bool) -> FrameSettings {
    FrameSettings { width: 48, height: 32, spp: 4, scramble, order, sort, bvh, ..Default::default() }
}

#[test]
fn every_builtin_order_sort_and_backend_keeps_its_pinned_checksum() {
    let print = std::env::var_os("RAYORDER_PRINT_CHECKSUMS").is_some();
    let ctx = test_context();
    let mut failures = Vec::new();
    for &name in SCENES {
        let scene = rayorder::scene::builtin::build(name).unwrap();
        let camera = scene.camera_or_framed();
        let cpu = Renderer::new(&scene).unwrap();
        let gpu = ctx.as_ref().map(|ctx| GpuRenderer::new(ctx, &scene).unwrap());
        for scramble in [false, true] {
            let mut seen: Vec<(&str, String)> = Vec::new();
            for (order, sort, bvh) in combos() {
                let s = settings(order, sort, bvh, scramble);
                let mut frames = vec![("cpu", cpu.render(&camera, &s).unwrap().report)];
                if let Some(gpu) = &gpu {
                    frames.push(("gpu", gpu.render(&camera, &s).unwrap().report));
                }
                for (backend, report) in frames {
                    assert_eq!(report.bvh, bvh.name(), "{name} {backend}: the frame traversed another layout");
                    let sum = report.ao_checksum;
                    match seen.iter().find(|(b, _)| *b == backend) {
                        Some((_, first)) if *first != sum => failures.push(format!(
                            "{name} scramble={scramble} {backend} {order} {sort} {bvh}: {sum} != {first}"
                        )),
                        Some(_) => {}
                        None => seen.push((backend, sum.clone())),
                    }
                    if print {
                        continue;
                    }
                    match PINNED.iter().find(|p| p.0 == name && p.1 == scramble && p.2 == backend) {
                        Some(p) if p.3 != sum => failures.push(format!(
                            "{name} scramble={scramble} {backend} {order} {sort} {bvh}: {sum}, pinned {}",
                            p.3
                        )),
                        Some(_) => {}
                        None => failures.push(format!("{name} scramble={scramble} {backend}: no pinned checksum")),
                    }
                }
            }
            if print {
                for (backend, sum) in &seen {
                    println!("    ({name:?}, {scramble}, {backend:?}, {sum:?}),");
                }
            }
        }
    }
    assert!(failures.is_empty(), "{} checksum failures:\n{}", failures.len(), failures.join("\n"));
}

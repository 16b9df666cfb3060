//! Whole frames of the GPU pipeline (`GpuRenderer`) on the built-in
//! scenes, against the CPU reference renderer (`rayorder_render::Renderer`)
//! and against itself across orders, sorts, BVH layouts and batch sizes
//! (the layouts find the same hits, so they give the same image). Run on lavapipe
//! in CI; without an adapter they fail unless `RAYORDER_SKIP_GPU=1`.
//!
//! Tolerances (spec section 5a): GPU and CPU AO may differ where a float
//! decides a grazing hit, so at most 0.1% of the pixels may differ, each by
//! exactly 1/N; between orders, sorts and batch sizes of the GPU the AO is
//! an integer count over N and must be identical (same checksum).

use rayorder_core::settings::{BvhLayout, FrameSettings, Order, SortAlgorithm};
use rayorder_gpu::context::test_context;
use rayorder_gpu::GpuRenderer;
use rayorder_render::{Frame, Renderer};
use rayorder_scene::Scene;
use std::collections::HashMap;
use std::sync::{Mutex, OnceLock};

const SCENES: &[&str] = &["corner", "box-inside", "plane", "city", "forest", "armadillo"];

fn scene(name: &str) -> &'static Scene {
    static SCENES: OnceLock<Mutex<HashMap<String, &'static Scene>>> = OnceLock::new();
    let mut map = SCENES.get_or_init(Default::default).lock().unwrap();
    map.entry(name.to_string()).or_insert_with(|| Box::leak(Box::new(rayorder_scene::builtin::build(name).unwrap())))
}

/// One renderer per scene, shared by the tests (each `new` warms up every kernel).
fn gpu(name: &str) -> Option<&'static GpuRenderer> {
    let ctx = test_context()?;
    static GPUS: OnceLock<Mutex<HashMap<String, &'static GpuRenderer>>> = OnceLock::new();
    let scene = scene(name);
    let mut map = GPUS.get_or_init(Default::default).lock().unwrap();
    Some(map.entry(name.to_string()).or_insert_with(|| Box::leak(Box::new(GpuRenderer::new(&ctx, scene).unwrap()))))
}

fn settings(order: Order, sort: SortAlgorithm, scramble: bool) -> FrameSettings {
    FrameSettings { width: 128, height: 96, spp: 8, scramble, order, sort, ..Default::default() }
}

/// GPU against CPU: at most 0.1% of pixels differ, each by exactly 1/N.
fn assert_close_to_cpu(gpu: &Frame, cpu: &Frame, what: &str) {
    assert_eq!(gpu.ao.len(), cpu.ao.len());
    let n = gpu.report.spp.max(1) as f32;
    let mut differ = 0;
    for (p, (g, c)) in gpu.ao.iter().zip(&cpu.ao).enumerate() {
        if g != c {
            differ += 1;
            assert_eq!((g - c).abs(), 1.0 / n, "{what}: pixel {p} AO {g} vs {c}");
        }
    }
    assert!(differ * 1000 <= gpu.ao.len(), "{what}: {differ} of {} pixels differ", gpu.ao.len());
    // Shading: where the AO agrees, the colour within float rounding of
    // cos_view, except at a few pixels whose primary ray lands on another
    // triangle of a shared edge (at most 0.1% too).
    let mut shaded_differ = 0;
    for ((g, c), (ga, ca)) in gpu.rgb.iter().zip(&cpu.rgb).zip(gpu.ao.iter().zip(&cpu.ao)) {
        if ga == ca && (0..3).any(|i| (g[i] - c[i]).abs() > 1e-5) {
            shaded_differ += 1;
        }
    }
    assert!(shaded_differ * 1000 <= gpu.rgb.len(), "{what}: {shaded_differ} pixels' colours differ");
    let (gh, ch) = (gpu.report.hit_pixels as i64, cpu.report.hit_pixels as i64);
    assert!((gh - ch).abs() * 1000 <= ch.max(1000), "{what}: {gh} vs {ch} hit pixels");
}

fn names(frame: &Frame) -> (Vec<String>, Vec<String>) {
    (
        frame.report.passes.iter().map(|p| p.name.clone()).collect(),
        frame.report.skipped_passes.iter().map(|p| p.name.clone()).collect(),
    )
}

#[test]
fn gpu_ao_matches_the_cpu_renderer_on_every_builtin_scene() {
    if test_context().is_none() {
        return;
    }
    for &name in SCENES {
        let scene = scene(name);
        let gpu = gpu(name).unwrap();
        let cpu = Renderer::new(scene).unwrap();
        let camera = scene.camera_or_framed();
        // The paper's Möller-Trumbore intersector on both backends: the GPU
        // frame within the contract's float tolerance of the CPU's (spec
        // 5a), in a static and a dynamic order, scrambled and not.
        for (order, scramble) in [(Order::Static1d, false), (Order::Hash32, true)] {
            let s = FrameSettings {
                intersector: rayorder_core::settings::Intersector::MollerTrumbore,
                ..settings(order, SortAlgorithm::Radix, scramble)
            };
            let (g, c) = (gpu.render(&camera, &s).unwrap(), cpu.render(&camera, &s).unwrap());
            assert_eq!((g.report.intersector.as_str(), c.report.intersector.as_str()), ("mt", "mt"));
            assert_close_to_cpu(&g, &c, &format!("{name} mt {order} scramble={scramble}"));
        }
        for scramble in [false, true] {
            // Each backend in another layout, the other way round when scrambled.
            let (gpu_bvh, cpu_bvh) =
                if scramble { (BvhLayout::Bvh2, BvhLayout::Cwbvh) } else { (BvhLayout::Cwbvh, BvhLayout::Bvh2) };
            let s = settings(Order::Static1d, SortAlgorithm::Radix, scramble);
            let g = gpu.render(&camera, &FrameSettings { bvh: gpu_bvh, ..s }).unwrap();
            let c = cpu.render(&camera, &FrameSettings { bvh: cpu_bvh, ..s }).unwrap();
            let what = format!("{name} scramble={scramble} gpu {gpu_bvh} cpu {cpu_bvh}");
            assert_eq!((g.report.bvh.as_str(), c.report.bvh.as_str()), (gpu_bvh.name(), cpu_bvh.name()));
            assert_close_to_cpu(&g, &c, &what);
            // The same report shape as the CPU's.
            assert_eq!(names(&g), names(&c), "{what}: passes and skipped passes");
            let r = &g.report;
            assert_eq!((r.backend.as_str(), r.sort_scope.as_str()), ("gpu", "frame"));
            assert!(r.adapter.as_ref().is_some_and(|a| !a.name.is_empty()), "{what}: adapter");
            assert_eq!(r.ao_checksum, rayorder_core::report::ao_checksum(&g.ao));
            assert_eq!(r.ao_rays + r.ao_samples_below_surface, r.hit_pixels * 8, "{what}: slots");
            let cast_diff = (r.ao_rays as i64 - c.report.ao_rays as i64).abs();
            assert!(
                cast_diff * 1000 <= c.report.ao_rays.max(1000) as i64,
                "{what}: {} vs {} AO rays",
                r.ao_rays,
                c.report.ao_rays
            );
            // The trace pass traced every cast ray (counts, not timings).
            let any_hit = r.passes.iter().find(|p| p.name == "any_hit").expect("any_hit ran");
            assert_eq!(any_hit.items, r.ao_rays, "{what}: rays traced");
            assert!((r.ao_mean - c.report.ao_mean).abs() < 1e-3, "{what}: AO mean");
        }
    }
}

#[test]
fn every_order_sort_and_layout_gives_the_same_ao() {
    if test_context().is_none() {
        return;
    }
    for &name in SCENES {
        let scene = scene(name);
        let gpu = gpu(name).unwrap();
        let camera = scene.camera_or_framed();
        for scramble in [false, true] {
            let base = gpu.render(&camera, &settings(Order::Static1d, SortAlgorithm::Radix, scramble)).unwrap();
            for order in Order::ALL {
                // The sorts alternate the layouts (the other way round
                // when scrambled): every order is traced with each layout.
                for (i, sort) in SortAlgorithm::ALL.into_iter().enumerate() {
                    let bvh = BvhLayout::ALL[(i + scramble as usize) % BvhLayout::ALL.len()];
                    let f = gpu.render(&camera, &FrameSettings { bvh, ..settings(order, sort, scramble) }).unwrap();
                    let what = format!("{name} scramble={scramble} {order} {sort} {bvh}");
                    assert_eq!(f.report.ao_checksum, base.report.ao_checksum, "{what}");
                    assert_eq!(f.report.ao_rays, base.report.ao_rays, "{what}: AO rays");
                    let (passes, skipped) = names(&f);
                    let has = |n: &str| passes.iter().any(|p| p == n);
                    assert!(has("any_hit") && has("ao_accumulate") && has("shade"), "{what}: {passes:?}");
                    match order {
                        Order::Static1d | Order::Static3d => {
                            assert!(skipped.iter().any(|s| s == "sort") && !has("gather"), "{what}: {skipped:?}")
                        }
                        // A dynamic order keys from the hit frame and traces
                        // through the permutation: no ray generation, ray
                        // AABB, ray keys or gather runs, and the report says so.
                        Order::Hash32 | Order::Hash192 => {
                            assert!(has("hit_aabb") && has(&format!("sort_{sort}")), "{what}: {passes:?}");
                            assert!(f.report.reorder_ms.sort.is_some() && f.report.reorder_ms.keys.is_some());
                        }
                        Order::Csd32 => {
                            for p in ["hit_aabb", "hit_keys_hash32", "csd_compress", &format!("csd_sort_{sort}")] {
                                assert!(has(p), "{what}: no {p} in {passes:?}");
                            }
                            assert!(has("csd_decompress") && f.report.reorder_ms.csd_phases.is_some());
                        }
                        // Extension E8: the octahedral keys, one tile sort,
                        // no global sort whatever the sort setting.
                        Order::TileSort => {
                            assert!(has("hit_keys_hash32") && has("tile_sort"), "{what}: {passes:?}");
                            assert!(!passes.iter().any(|p| p.starts_with("sort_")), "{what}: {passes:?}");
                            assert!(f.report.reorder_ms.sort.is_some() && f.report.sort_passes.is_none());
                        }
                        // Issue 13: the tile sort's permutation made with the
                        // rays, in one pass: no origin box, keys or sort.
                        Order::CoherentGen => {
                            assert!(has("coherent_gen"), "{what}: {passes:?}");
                            for p in ["hit_aabb", "hit_keys_hash32", "tile_sort"] {
                                assert!(!has(p) && skipped.iter().any(|s| s == p), "{what}: {p} in {passes:?}");
                            }
                            assert!(f.report.reorder_ms.sort.is_some() && f.report.sort_passes.is_none());
                        }
                    }
                    if order.is_dynamic() {
                        for p in ["ao_ray_gen", "ray_aabb"] {
                            assert!(!has(p) && skipped.iter().any(|s| s == p), "{what}: {p} in {passes:?}");
                        }
                        assert!(has("gather") && f.report.reorder_ms.gather.is_some(), "{what}: {passes:?}");
                    }
                }
            }
        }
    }
}

#[test]
fn no_samples_gives_ao_one_and_casts_no_ao_rays() {
    if test_context().is_none() {
        return;
    }
    let gpu = gpu("city").unwrap();
    let camera = scene("city").camera_or_framed();
    for order in Order::ALL {
        let s = FrameSettings { spp: 0, ..settings(order, SortAlgorithm::Radix, true) };
        let f = gpu.render(&camera, &s).unwrap();
        assert!(f.ao.iter().all(|&a| a == 1.0), "{order}");
        assert_eq!((f.report.ao_rays, f.report.ao_samples_below_surface), (0, 0));
        let (passes, skipped) = names(&f);
        assert!(!passes.iter().any(|p| p == "any_hit" || p == "ao_ray_gen"), "{order}: {passes:?}");
        assert!(skipped.iter().any(|p| p == "any_hit"), "{order}: {skipped:?}");
        assert!(f.report.hit_pixels > 0);
    }
}

#[test]
fn small_batches_give_the_same_ao_as_one_batch() {
    let Some(ctx) = test_context() else { return };
    let scene = scene("city");
    let camera = scene.camera_or_framed();
    let one = gpu("city").unwrap();
    // 4,099 rays per batch: many batches, the last one short, batch edges
    // inside a pixel's samples.
    let small = GpuRenderer::new(&ctx, scene).unwrap().with_max_batch_rays(4099);
    for order in Order::ALL {
        let s = settings(order, SortAlgorithm::Radix, true);
        let a = one.render(&camera, &s).unwrap();
        let b = small.render(&camera, &s).unwrap();
        assert!(a.report.hit_pixels * 8 > 4 * 4099, "the frame must need several batches");
        assert_eq!(b.report.ao_checksum, a.report.ao_checksum, "{order}");
        assert_eq!(b.report.ao_rays, a.report.ao_rays, "{order}");
    }
}

#[test]
fn a_frame_past_one_storage_binding_of_rays_is_batched() {
    if test_context().is_none() {
        return;
    }
    let scene = scene("corner");
    let camera = scene.camera_or_framed();
    let gpu = gpu("corner").unwrap();
    let s = FrameSettings { width: 640, height: 480, spp: 32, ..settings(Order::Static1d, SortAlgorithm::Radix, true) };
    let base = gpu.render(&camera, &s).unwrap();
    let slots = base.report.hit_pixels * 32;
    assert!(slots > gpu.max_batch_rays() as u64, "{slots} slots fit one batch of {}", gpu.max_batch_rays());
    let cpu = Renderer::new(scene).unwrap().render(&camera, &s).unwrap();
    assert_close_to_cpu(&base, &cpu, "corner 640x480x32");
    for order in [Order::Static3d, Order::Hash32] {
        let f = gpu.render(&camera, &FrameSettings { order, ..s }).unwrap();
        assert_eq!(f.report.ao_checksum, base.report.ao_checksum, "{order}");
    }
}

/// Timings of a 1024 x 1024 x 16 `city` frame per order (not a check; run
/// with `cargo test -p rayorder-gpu --test frames -- --ignored --nocapture`).
#[test]
#[ignore]
fn city_1024_timings() {
    if test_context().is_none() {
        return;
    }
    let gpu = gpu("city").unwrap();
    let camera = scene("city").camera_or_framed();
    let orders: Vec<Order> = match std::env::var("ORDERS") {
        Ok(list) => list.split(',').filter_map(|o| o.parse().ok()).collect(),
        Err(_) => Order::ALL.to_vec(),
    };
    let sort = std::env::var("SORT").ok().and_then(|s| s.parse().ok()).unwrap_or(SortAlgorithm::Radix);
    for order in orders {
        let s = FrameSettings { width: 1024, height: 1024, spp: 16, order, sort, ..Default::default() };
        let f = gpu.render(&camera, &s).unwrap();
        let r = &f.report;
        println!(
            "{order} ({sort}): total {:.0} ms, trace {:.0} ms ({:.2} Mrays/s), reorder {:.0} ms, checksum {}",
            r.total_ms, r.trace_ms, r.ao_mrays_per_s, r.reorder_ms.total, r.ao_checksum
        );
        for p in &r.passes {
            println!("    {:<20} {:>9.1} ms {:>10} items", p.name, p.ms, p.items);
        }
    }
}

#[test]
fn every_study_key_gives_the_same_ao_and_is_reported() {
    if test_context().is_none() {
        return;
    }
    use rayorder_core::settings::SortKey;
    let name = SCENES[0];
    let scene = scene(name);
    let gpu = gpu(name).unwrap();
    let camera = scene.camera_or_framed();
    let base = gpu.render(&camera, &settings(Order::Static1d, SortAlgorithm::Radix, true)).unwrap();
    // The study's splits and extension E7's family keys.
    for key in SortKey::STUDY.into_iter().chain(SortKey::FAMILIES) {
        for (order, sort) in [
            (Order::Hash32, SortAlgorithm::Radix),
            (Order::Hash32, SortAlgorithm::Bitonic),
            (Order::Csd32, SortAlgorithm::Radix),
        ] {
            let s = FrameSettings { key, ..settings(order, sort, true) };
            if key.is_wide() && order == Order::Csd32 {
                assert!(gpu.render(&camera, &s).is_err(), "csd32 must refuse the 64-bit key");
                continue;
            }
            let f = gpu.render(&camera, &s).unwrap();
            assert_eq!(f.report.ao_checksum, base.report.ao_checksum, "{name} {order} {sort} key {key}");
            assert_eq!(f.report.key, key.name());
        }
    }
}

/// `sort_passes`: the digit passes the radix sorts ran, the digits that
/// vary in the frame's keys. The hash orders sort the same keys on both
/// backends, so the counts are equal; 1..=4 per 32-bit sort; none for the
/// static orders and the bitonic sort.
#[test]
fn sort_passes_are_reported_and_equal_on_both_backends() {
    if test_context().is_none() {
        return;
    }
    for name in ["city", "plane"] {
        let scene = scene(name);
        let gpu = gpu(name).unwrap();
        let cpu = Renderer::new(scene).unwrap();
        let camera = scene.camera_or_framed();
        for order in Order::ALL {
            for sort in SortAlgorithm::ALL {
                let s = settings(order, sort, true);
                let (g, c) = (gpu.render(&camera, &s).unwrap(), cpu.render(&camera, &s).unwrap());
                let what = format!("{name} {order} {sort}");
                let (gp, cp) = (g.report.sort_passes, c.report.sort_passes);
                if !order.is_dynamic() || sort == SortAlgorithm::Bitonic || order.is_tiled() {
                    assert_eq!((gp, cp), (None, None), "{what}");
                    continue;
                }
                let (gp, cp) = (gp.unwrap_or(99), cp.unwrap_or(99));
                match order {
                    // The GPU pads the blocks with 0xffffffff keys.
                    Order::Csd32 => assert!(gp <= 4 && cp <= gp, "{what}: {gp} vs {cp}"),
                    Order::Hash192 => assert!(gp == cp && gp <= 20, "{what}: {gp} vs {cp}"),
                    _ => assert!(gp == cp && (1..=4).contains(&gp), "{what}: {gp} vs {cp}"),
                }
            }
        }
    }
}

/// A dynamic order's fused trace (`with_fused_trace`: the trace reads its
/// AO rays through the permutation, no gather, no AO ray records) gives
/// the same image, rays cast and traced order as the gathered trace, on
/// both backends, in one batch and past one batch.
#[test]
fn the_fused_trace_gives_the_same_frame_and_order() {
    let Some(ctx) = test_context() else { return };
    for name in ["city", "lit-room"] {
        let scene = scene(name);
        let camera = scene.camera_or_framed();
        let fused_gpu = GpuRenderer::new(&ctx, scene).unwrap().with_max_batch_rays(700).with_fused_trace(true).unwrap();
        let cpu = Renderer::new(scene).unwrap();
        let fused_cpu = Renderer::new(scene).unwrap().with_max_batch_rays(700).with_fused_trace(true);
        for order in [Order::Hash32, Order::Hash192, Order::Csd32] {
            let s = FrameSettings { order_digest: true, ..settings(order, SortAlgorithm::Radix, true) };
            let base = cpu.render(&camera, &s).unwrap();
            for f in [fused_gpu.render(&camera, &s).unwrap(), fused_cpu.render(&camera, &s).unwrap()] {
                let what = format!("{name} {order} {}", f.report.backend);
                assert_eq!(f.report.ao_checksum, base.report.ao_checksum, "{what}");
                assert_eq!(f.report.ao_rays, base.report.ao_rays, "{what}: AO rays");
                assert_eq!(f.report.order_digest, base.report.order_digest, "{what}: traced order");
                let (passes, skipped) = names(&f);
                assert!(!passes.iter().any(|p| p == "gather" || p == "ao_ray_gen"), "{what}: {passes:?}");
                assert!(skipped.iter().any(|p| p == "gather") && f.report.reorder_ms.gather.is_none(), "{what}");
            }
        }
    }
}

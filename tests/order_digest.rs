//! The order actually traced, observed (issue 16): `order_digest` and
//! `shadow_order_digest` are FNV-1a 64 digests of the ray slots in the
//! order the trace steps consumed them. The AO image cannot show a broken
//! reorder (it is order-invariant by design), so these tests hold the
//! digests instead: on every built-in x order x sort, scrambled and not,
//! in one batch and past one batch,
//!
//! - the CPU and the GPU trace the same order (same digests), so the
//!   bench's lockstep statistics, computed from the CPU renderer's traced
//!   rays, describe the order the GPU traced;
//! - `static-1d` traces the slots in order (the digest of `0, 1, 2, ...`);
//! - the orders with different permutations give different digests, and
//!   the two sorts (and `hash32` and `csd32`, stable sorts by the same key)
//!   the same;
//! - batching does not change the order, nor does the BVH layout (the
//!   batched CPU frames and the GPU frames alternate between the layouts
//!   and must match the one-batch CPU frame of the default layout).

use rayorder::core::schedule::digest::OrderDigest;
use rayorder::core::settings::{BvhLayout, FrameSettings, Order, SortAlgorithm};
use rayorder::gpu::context::test_context;
use rayorder::gpu::GpuRenderer;
use rayorder::render::{Frame, Renderer};
use std::collections::HashMap;

const SCENES: &[&str] = &["corner", "box-inside", "plane", "city", "forest", "armadillo", "lit-room"];

fn digests(f: &Frame) -> (Option<String>, Option<String>) {
    (f.report.order_digest.clone(), f.report.shadow_order_digest.clone())
}

#[test]
fn both_backends_trace_the_same_order_and_different_orders_differ() {
    let ctx = test_context();
    for &name in SCENES {
        let scene = rayorder::scene::builtin::build(name).unwrap();
        let camera = scene.camera_or_framed();
        let cpu = Renderer::new(&scene).unwrap();
        let cpu_batched = Renderer::new(&scene).unwrap().with_max_batch_rays(500);
        let gpu = ctx.as_ref().map(|ctx| GpuRenderer::new(ctx, &scene).unwrap().with_max_batch_rays(500));
        for scramble in [false, true] {
            let mut by_order: HashMap<(Order, SortAlgorithm), (Option<String>, Option<String>)> = HashMap::new();
            for order in Order::ALL {
                for (i, sort) in SortAlgorithm::ALL.into_iter().enumerate() {
                    let s = FrameSettings {
                        width: 40,
                        height: 30,
                        spp: 4,
                        scramble,
                        order,
                        sort,
                        order_digest: true,
                        ..Default::default()
                    };
                    let what = format!("{name} {order} {sort} scramble {scramble}");
                    let one = cpu.render(&camera, &s).unwrap();
                    let (ao, shadow) = digests(&one);
                    let ao = ao.unwrap_or_else(|| panic!("{what}: no order digest"));
                    assert_eq!(shadow.is_some(), !scene.lights.is_empty(), "{what}: shadow digest");
                    // The other frames alternate the layouts.
                    let layout = |k: usize| BvhLayout::ALL[(i + k + scramble as usize) % BvhLayout::ALL.len()];
                    let s_batched = FrameSettings { bvh: layout(1), ..s };
                    let batched = cpu_batched.render(&camera, &s_batched).unwrap();
                    assert_eq!(digests(&batched), digests(&one), "{what}: batches, {}", layout(1));
                    if let Some(gpu) = &gpu {
                        let g = gpu.render(&camera, &FrameSettings { bvh: layout(0), ..s }).unwrap();
                        assert_eq!(digests(&g), digests(&one), "{what}: GPU and CPU traced different orders");
                    }
                    if order == Order::Static1d {
                        let slots = one.report.hit_pixels as u32 * s.spp;
                        assert_eq!(ao, OrderDigest::of(0..slots).hex(), "{what}: static-1d is slot order");
                    }
                    by_order.insert((order, sort), (Some(ao), shadow));
                }
            }
            let d = |o: Order, s: SortAlgorithm| by_order[&(o, s)].clone();
            for order in Order::ALL {
                assert_eq!(d(order, SortAlgorithm::Radix), d(order, SortAlgorithm::Bitonic), "{name}: {order} sorts");
            }
            assert_eq!(d(Order::Hash32, SortAlgorithm::Radix), d(Order::Csd32, SortAlgorithm::Radix), "{name}");
            // `coherent-gen` makes `tile-sort`'s permutation in one pass (its
            // shadow rays are tile-sorted as under `tile-sort`).
            let (tiled, generated) =
                (d(Order::TileSort, SortAlgorithm::Radix), d(Order::CoherentGen, SortAlgorithm::Radix));
            assert_eq!(generated, tiled, "{name} scramble {scramble}: coherent-gen is not tile-sort's order");
            let distinct = [Order::Static1d, Order::Static3d, Order::Hash32, Order::Hash192];
            for (i, a) in distinct.iter().enumerate() {
                for b in &distinct[i + 1..] {
                    let (da, db) = (d(*a, SortAlgorithm::Radix), d(*b, SortAlgorithm::Radix));
                    assert_ne!(da.0, db.0, "{name} scramble {scramble}: {a} and {b} traced the same AO order");
                    if da.1.is_some() {
                        assert_ne!(da.1, db.1, "{name}: {a} and {b} traced the same shadow order");
                    }
                }
            }
        }
    }
}

/// Off by default: no digest, and no readback for it.
#[test]
fn digests_are_reported_only_when_asked_for() {
    let scene = rayorder::scene::builtin::build("lit-room").unwrap();
    let s = FrameSettings { width: 16, height: 12, spp: 2, order: Order::Hash32, ..Default::default() };
    let f = Renderer::new(&scene).unwrap().render(&scene.camera_or_framed(), &s).unwrap();
    assert_eq!(digests(&f), (None, None));
    let none = FrameSettings { spp: 0, order_digest: true, ..s };
    let f = Renderer::new(&scene).unwrap().render(&scene.camera_or_framed(), &none).unwrap();
    assert_eq!(f.report.order_digest, None, "N = 0 traces no AO ray");
    assert!(f.report.shadow_order_digest.is_some());
}

/// `--order auto` (extension E9) traces exactly the order it chose, on
/// both backends, and both backends choose the same order from the same
/// model (the probe runs the same CPU twins on the same BVH).
#[test]
fn auto_traces_the_order_it_chose_and_both_backends_choose_alike() {
    use rayorder::core::auto;
    let ctx = test_context();
    for &name in &["corner", "city", "forest", "lit-room"] {
        let scene = rayorder::scene::builtin::build(name).unwrap();
        let camera = scene.camera_or_framed();
        let cpu = Renderer::new(&scene).unwrap();
        let gpu = ctx.as_ref().map(|ctx| GpuRenderer::new(ctx, &scene).unwrap());
        for scramble in [false, true] {
            let s = FrameSettings { width: 40, height: 30, spp: 4, scramble, order_digest: true, ..Default::default() };
            // The built-in GPU model on both backends: the same prices, the same choice.
            let model = auto::resolve(None, "gpu", "any");
            let what = format!("{name} scramble {scramble}");
            let a = cpu.render_auto(&camera, &s, &model).unwrap();
            let chosen = a.report.auto.as_ref().unwrap().chosen;
            let fixed = cpu.render(&camera, &FrameSettings { order: chosen, order_digest: true, ..s }).unwrap();
            assert_eq!(digests(&a), digests(&fixed), "{what}: auto did not trace {chosen}");
            assert_eq!(a.report.ao_checksum, fixed.report.ao_checksum, "{what}");
            if let Some(gpu) = &gpu {
                let g = gpu.render_auto(&camera, &s, &model).unwrap();
                let g_auto = g.report.auto.as_ref().unwrap();
                assert_eq!(g_auto.chosen, chosen, "{what}: the GPU renderer chose another order");
                assert_eq!(g_auto.candidates, a.report.auto.as_ref().unwrap().candidates, "{what}: other predictions");
                assert_eq!(digests(&g), digests(&a), "{what}: GPU and CPU auto traced different orders");
                assert_eq!(g.report.ao_checksum, a.report.ao_checksum, "{what}");
            }
        }
    }
}

/// The quantile origin grid (extension E10) changes which rays share a
/// key cell, so the order, never the image: on both backends the same
/// order (the histogram and the table are exact), the AO checksum of the
/// box grid, and on some scene an order other than the box grid's. It
/// runs only where a key with an origin part sorts the frame.
#[test]
fn the_quantile_grid_traces_one_order_on_both_backends_and_keeps_the_image() {
    use rayorder::core::key_zoo::KeyFamily;
    use rayorder::core::settings::{OriginGrid, SortKey};
    let ctx = test_context();
    let keyed = [
        (Order::Hash32, SortKey::SPEC),
        (Order::Hash192, SortKey::SPEC),
        (Order::Csd32, SortKey::SPEC),
        (Order::Hash32, SortKey::Key64),
        (Order::Hash32, SortKey::Family { family: KeyFamily::TwoPoint, wide: false }),
        (Order::Hash32, SortKey::Family { family: KeyFamily::Origin, wide: true }),
    ];
    let mut changed = 0;
    for &name in SCENES {
        let scene = rayorder::scene::builtin::build(name).unwrap();
        let camera = scene.camera_or_framed();
        let cpu = Renderer::new(&scene).unwrap();
        let gpu = ctx.as_ref().map(|ctx| GpuRenderer::new(ctx, &scene).unwrap().with_max_batch_rays(500));
        for (order, key) in keyed {
            let s = FrameSettings {
                width: 40,
                height: 30,
                spp: 4,
                scramble: true,
                order,
                key,
                order_digest: true,
                ..Default::default()
            };
            let q = FrameSettings { origin_grid: OriginGrid::Quantile, ..s };
            let what = format!("{name} {order} {key}");
            let boxed = cpu.render(&camera, &s).unwrap();
            let quantile = cpu.render(&camera, &q).unwrap();
            assert_eq!(quantile.report.origin_grid, "quantile", "{what}");
            assert_eq!(boxed.report.origin_grid, "box", "{what}");
            assert!(quantile.report.plan.iter().any(|p| p.name == "origin_histogram" && p.run), "{what}: plan");
            assert!(boxed.report.skipped_passes.iter().any(|p| p.name == "origin_histogram"), "{what}: skipped");
            assert_eq!(quantile.report.ao_checksum, boxed.report.ao_checksum, "{what}: the image changed");
            changed += (digests(&quantile) != digests(&boxed)) as usize;
            if let Some(gpu) = &gpu {
                let g = gpu.render(&camera, &q).unwrap();
                assert_eq!(digests(&g), digests(&quantile), "{what}: GPU and CPU traced different orders");
                assert_eq!(g.report.ao_checksum, boxed.report.ao_checksum, "{what}: GPU image");
            }
        }
        // Asked for where no key has an origin part: not run, and said so.
        for (order, key) in [
            (Order::Static1d, SortKey::SPEC),
            (Order::TileSort, SortKey::SPEC),
            (Order::Hash32, SortKey::Family { family: KeyFamily::Octant, wide: false }),
        ] {
            let s = FrameSettings {
                width: 16,
                height: 12,
                spp: 2,
                order,
                key,
                origin_grid: OriginGrid::Quantile,
                ..Default::default()
            };
            let f = cpu.render(&camera, &s).unwrap();
            assert_eq!(f.report.origin_grid, "box", "{name} {order} {key}");
            assert!(!f.report.passes.iter().any(|p| p.name == "origin_histogram"), "{name} {order} {key}");
        }
    }
    assert!(changed > 0, "the quantile grid changed no order on any scene");
}

/// The BVH-leaf keys (extension E11): on every built-in, scrambled, for
/// each layout, the CPU and the GPU trace one order (AO and shadow rays),
/// the image is `static-1d`'s, `hash32` and `csd32` (stable sorts by the
/// same 32-bit key) trace the same order (`csd32` and `leaf-64` on the
/// default layout), and on some scene the leaf
/// order differs from the spec key's and between the two layouts (the
/// leaf ids are the traced layout's).
#[test]
fn leaf_keys_trace_one_order_on_both_backends_per_layout_and_keep_the_image() {
    use rayorder::core::settings::SortKey;
    let ctx = test_context();
    let (mut from_spec, mut by_layout) = (0, 0);
    for &name in SCENES {
        let scene = rayorder::scene::builtin::build(name).unwrap();
        let camera = scene.camera_or_framed();
        let cpu = Renderer::new(&scene).unwrap();
        let gpu = ctx.as_ref().map(|ctx| GpuRenderer::new(ctx, &scene).unwrap().with_max_batch_rays(500));
        let s =
            FrameSettings { width: 40, height: 30, spp: 4, scramble: true, order_digest: true, ..Default::default() };
        let base = cpu.render(&camera, &s).unwrap();
        let spec = cpu.render(&camera, &FrameSettings { order: Order::Hash32, ..s }).unwrap();
        let mut per_layout = Vec::new();
        for bvh in BvhLayout::ALL {
            let mut leaf32 = None;
            // csd32 and the 64-bit key on the default layout only (CI's time).
            let keyed: &[(Order, SortKey)] = if bvh == BvhLayout::default() {
                &[
                    (Order::Hash32, SortKey::Leaf { wide: false }),
                    (Order::Csd32, SortKey::Leaf { wide: false }),
                    (Order::Hash32, SortKey::Leaf { wide: true }),
                ]
            } else {
                &[(Order::Hash32, SortKey::Leaf { wide: false })]
            };
            for &(order, key) in keyed {
                let what = format!("{name} {bvh} {order} {key}");
                let l = FrameSettings { order, key, bvh, ..s };
                let f = cpu.render(&camera, &l).unwrap();
                assert_eq!(f.report.ao_checksum, base.report.ao_checksum, "{what}: the image changed");
                assert!(f.report.plan.iter().any(|p| p.name == "hit_keys_hash32" && p.run) || key.is_wide(), "{what}");
                if let Some(gpu) = &gpu {
                    let g = gpu.render(&camera, &l).unwrap();
                    assert_eq!(digests(&g), digests(&f), "{what}: GPU and CPU traced different orders");
                    assert_eq!(g.report.ao_checksum, base.report.ao_checksum, "{what}: GPU image");
                }
                if key == (SortKey::Leaf { wide: false }) {
                    match &leaf32 {
                        None => leaf32 = Some(digests(&f)),
                        Some(d) => assert_eq!(&digests(&f), d, "{what}: csd32 and hash32 traced different orders"),
                    }
                    from_spec += (digests(&f) != digests(&spec)) as usize;
                }
            }
            per_layout.extend(leaf32);
        }
        by_layout += (per_layout[0] != per_layout[1]) as usize;
        // `hash192` has its own key: a leaf key asked for changes nothing.
        let h = FrameSettings { order: Order::Hash192, ..s };
        let h_leaf = FrameSettings { key: SortKey::Leaf { wide: false }, ..h };
        let want = digests(&cpu.render(&camera, &h).unwrap());
        assert_eq!(digests(&cpu.render(&camera, &h_leaf).unwrap()), want, "{name}: hash192 with leaf-32");
        if let Some(gpu) = &gpu {
            assert_eq!(digests(&gpu.render(&camera, &h_leaf).unwrap()), want, "{name}: GPU hash192 with leaf-32");
        }
        // `auto` with a leaf key: its probe sorts rays as records, by the
        // spec key of the width, and the frame by the leaf key.
        let model = rayorder::core::auto::resolve(None, "gpu", "any");
        let a = FrameSettings { key: SortKey::Leaf { wide: false }, ..s };
        let chosen = cpu.render_auto(&camera, &a, &model).unwrap();
        assert_eq!(chosen.report.ao_checksum, base.report.ao_checksum, "{name}: auto with leaf-32");
    }
    assert!(from_spec > 0, "the leaf key traced the spec key's order on every scene");
    assert!(by_layout > 0, "the two layouts gave the same leaf order on every scene");
}

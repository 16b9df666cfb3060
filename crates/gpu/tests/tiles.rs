//! Tiled frames (extension E6, docs/spec-extensions.md) on both renderers: a frame
//! rendered tile by tile, each tile through every stage, gives the AO
//! image of the untiled frame bit for bit (AO is an integer count per
//! pixel, and a tile's pixels keep their frame coordinates), on every
//! built-in scene, order and scramble setting, with tiles forced small (odd
//! sizes, one pixel wide, one row each); a frame past one storage binding
//! is tiled and equals the CPU reference; and tile plans that cannot be met
//! are refused before any pass runs.

use rayorder_core::schedule::engine::TileProgress;
use rayorder_core::settings::{FrameSettings, Order, SortAlgorithm};
use rayorder_core::tile::{TileRect, TileSize};
use rayorder_gpu::context::test_context;
use rayorder_gpu::{GpuError, GpuRenderer};
use rayorder_render::{Frame, Renderer};
use rayorder_scene::Scene;
use std::cell::Cell;

const W: u32 = 20;
const H: u32 = 14;

/// The forced tile shapes: odd sizes, one pixel wide, a tile per row.
const SHAPES: [TileSize; 3] =
    [TileSize { width: 7, height: 5 }, TileSize { width: 1, height: H }, TileSize { width: W, height: 1 }];

fn settings(order: Order, scramble: bool, textures: bool) -> FrameSettings {
    FrameSettings { width: W, height: H, spp: 4, scramble, order, textures, order_digest: true, ..Default::default() }
}

/// The frame's AO bits and everything that must not change with the tiles.
fn same_frame(tiled: &Frame, whole: &Frame, what: &str) {
    assert_eq!(tiled.report.ao_checksum, whole.report.ao_checksum, "{what}: AO checksum");
    assert_eq!(tiled.ao, whole.ao, "{what}: AO image");
    assert_eq!(tiled.rgb, whole.rgb, "{what}: RGB image");
    let (t, w) = (&tiled.report, &whole.report);
    assert_eq!(
        (t.hit_pixels, t.ao_rays, t.shadow_rays_cast, t.texel_fetches),
        (w.hit_pixels, w.ao_rays, w.shadow_rays_cast, w.texel_fetches),
        "{what}: counters"
    );
    assert_eq!(t.sort_scope, if t.tiling.tiles > 1 { "tile" } else { "frame" }, "{what}");
}

fn gpu_renderer(scene: &Scene) -> Option<GpuRenderer> {
    let ctx = test_context()?;
    Some(GpuRenderer::new(&ctx, scene).unwrap())
}

#[test]
fn tiled_frames_equal_untiled_frames_on_every_builtin_order_and_scramble() {
    let Some(_) = test_context() else { return };
    for &name in rayorder_scene::builtin::NAMES {
        let scene = rayorder_scene::builtin::build(name).unwrap();
        let camera = scene.camera_or_framed();
        let gpu = gpu_renderer(&scene).unwrap();
        let cpu = Renderer::new(&scene).unwrap();
        let textures = name == "lit-room";
        for order in Order::ALL {
            for scramble in [false, true] {
                let s = settings(order, scramble, textures);
                let whole = gpu.render(&camera, &s).unwrap();
                assert_eq!((whole.report.tiling.tiles, whole.report.sort_scope.as_str()), (1, "frame"));
                let c_whole = cpu.render(&camera, &s).unwrap();
                for tile in SHAPES {
                    let tiled_settings = FrameSettings { tile: Some(tile), ..s };
                    let what = format!("{name} {order} scramble {scramble} tile {tile}");
                    let g = gpu.render(&camera, &tiled_settings).unwrap();
                    same_frame(&g, &whole, &format!("gpu {what}"));
                    assert_eq!(g.report.tiling.tile, [tile.width, tile.height]);
                    assert_eq!(g.report.tiling.tiles as usize, TileRect::whole(W, H).split(tile).len());
                    let c = cpu.render(&camera, &tiled_settings).unwrap();
                    same_frame(&c, &c_whole, &format!("cpu {what}"));
                    // Both renderers tile alike and trace each tile in the
                    // same order.
                    assert_eq!(g.report.order_digest, c.report.order_digest, "{what}: order digests");
                    assert_eq!(g.report.shadow_order_digest, c.report.shadow_order_digest, "{what}");
                }
            }
        }
    }
}

#[test]
fn every_tile_shape_gives_the_untiled_frame_for_every_order_and_sort() {
    let Some(_) = test_context() else { return };
    let scene = rayorder_scene::builtin::build("corner").unwrap();
    let camera = scene.camera_or_framed();
    let gpu = gpu_renderer(&scene).unwrap();
    for order in Order::ALL {
        let sorts: &[SortAlgorithm] = if order.is_dynamic() { &SortAlgorithm::ALL } else { &[SortAlgorithm::Radix] };
        for &sort in sorts {
            let s = FrameSettings { sort, ..settings(order, true, false) };
            let whole = gpu.render(&camera, &s).unwrap();
            for tile in SHAPES.into_iter().chain([TileSize { width: 3, height: 3 }, TileSize { width: 64, height: 64 }])
            {
                let f = gpu.render(&camera, &FrameSettings { tile: Some(tile), ..s }).unwrap();
                same_frame(&f, &whole, &format!("{order} {sort} tile {tile}"));
            }
        }
    }
}

#[test]
fn a_frame_past_one_binding_is_tiled_and_equals_the_cpu_reference() {
    let Some(ctx) = test_context() else { return };
    let scene = rayorder_scene::builtin::build("city").unwrap();
    let camera = scene.camera_or_framed();
    // A 64 KiB binding: the 96 x 64 frame's hit points (48 bytes each) and
    // sort keys no longer fit one, so the frame is tiled.
    let small = GpuRenderer::new(&ctx, &scene).unwrap().with_max_binding_bytes(64 << 10);
    let cpu = Renderer::new(&scene).unwrap();
    for order in [Order::Static1d, Order::Static3d, Order::Hash32, Order::Csd32] {
        let s = FrameSettings { width: 96, height: 64, spp: 8, order, ..Default::default() };
        let seen = Cell::new(0usize);
        let progress = |p: TileProgress| {
            assert_eq!(p.done, seen.get() + 1);
            seen.set(p.done);
        };
        let tiled = small.render_with_progress(&camera, &s, Some(&progress)).unwrap();
        let t = &tiled.report.tiling;
        assert!(t.tiles > 1, "{order}: {t:?}");
        assert!(t.reason.contains("more than one storage binding"), "{}", t.reason);
        assert_eq!((seen.get(), tiled.report.sort_scope.as_str()), (t.tiles as usize, "tile"));
        let reference = cpu.render(&camera, &s).unwrap();
        assert_eq!(reference.report.tiling.tiles, 1);
        // GPU against CPU: float ties only (spec section 5a).
        let n = s.spp as f32;
        let differ = tiled.ao.iter().zip(&reference.ao).filter(|(g, c)| g != c).count();
        assert!(tiled.ao.iter().zip(&reference.ao).all(|(g, c)| g == c || (g - c).abs() == 1.0 / n), "{order}");
        assert!(differ * 1000 <= tiled.ao.len(), "{order}: {differ} pixels differ from the CPU reference");
        // A small forced budget tiles the CPU renderer too, to the same image.
        let budget = FrameSettings { memory_budget: Some(300 << 10), ..s };
        let c = cpu.render(&camera, &budget).unwrap();
        assert!(c.report.tiling.tiles > 1 && c.report.tiling.peak_frame_bytes <= 300 << 10);
        assert_eq!(c.report.ao_checksum, reference.report.ao_checksum, "{order}: CPU tiled by the budget");
    }
}

#[test]
fn a_region_renders_the_frames_pixels_of_that_rectangle() {
    let Some(_) = test_context() else { return };
    let scene = rayorder_scene::builtin::build("lit-room").unwrap();
    let camera = scene.camera_or_framed();
    let gpu = gpu_renderer(&scene).unwrap();
    let s = settings(Order::Hash32, true, true);
    let whole = gpu.render(&camera, &s).unwrap();
    let rects = [
        TileRect { x: 0, y: 0, width: 9, height: 14 },
        TileRect { x: 9, y: 0, width: 11, height: 6 },
        TileRect { x: 9, y: 6, width: 11, height: 8 },
    ];
    let mut merged = vec![f32::NAN; (W * H) as usize];
    for rect in rects {
        let f = gpu
            .render(&camera, &FrameSettings { region: Some(rect), tile: Some(TileSize { width: 4, height: 4 }), ..s })
            .unwrap();
        assert_eq!((f.width, f.height, f.region), (rect.width, rect.height, rect));
        assert_eq!(f.report.tiling.region, [rect.x, rect.y, rect.width, rect.height]);
        rect.copy_into(&f.ao, &TileRect::whole(W, H), &mut merged);
    }
    assert_eq!(merged, whole.ao);
}

#[test]
fn tile_plans_that_cannot_be_met_are_refused_before_any_pass() {
    let Some(_) = test_context() else { return };
    let scene = rayorder_scene::builtin::build("plane").unwrap();
    let camera = scene.camera_or_framed();
    let gpu = gpu_renderer(&scene).unwrap();
    let cpu = Renderer::new(&scene).unwrap();
    let base = FrameSettings { width: 16384, height: 16384, spp: 1, ..Default::default() };
    // A forced tile past one binding: 16384 x 16384 primary rays are 8 GiB.
    let forced = FrameSettings { tile: Some(TileSize { width: 16384, height: 16384 }), ..base };
    match gpu.render(&camera, &forced) {
        Err(GpuError::Limits(msg)) => assert!(msg.contains("primary rays") && msg.contains("8589934592"), "{msg}"),
        other => panic!("expected a Limits error, got {:?}", other.map(|f| f.report)),
    }
    // A budget below the smallest tile's need, on both renderers.
    let tiny = FrameSettings { memory_budget: Some(1024), ..base };
    match gpu.render(&camera, &tiny) {
        Err(GpuError::Limits(msg)) => assert!(msg.contains("below the smallest tile"), "{msg}"),
        other => panic!("expected a Limits error, got {:?}", other.map(|f| f.report)),
    }
    assert!(cpu.render(&camera, &tiny).unwrap_err().to_string().contains("below the smallest tile"));
    // A zero tile, a region outside the frame, a zero budget: settings errors.
    for bad in [
        FrameSettings { tile: Some(TileSize { width: 0, height: 4 }), ..base },
        FrameSettings { region: Some(TileRect { x: 16000, y: 0, width: 385, height: 1 }), ..base },
        FrameSettings { region: Some(TileRect { x: 0, y: 0, width: 0, height: 1 }), ..base },
        FrameSettings { memory_budget: Some(0), ..base },
    ] {
        assert!(matches!(gpu.render(&camera, &bad), Err(GpuError::Settings(_))), "{bad:?}");
        assert!(cpu.render(&camera, &bad).is_err());
    }
}

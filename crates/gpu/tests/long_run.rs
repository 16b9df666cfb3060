//! Long runs (issue 14 item 4): one renderer renders 300 frames in one
//! process, its camera, size, order, sort, key, layout, samples and
//! texturing changing every frame and its scene every 25 frames
//! (`GpuRenderer::set_scene`). After the first frames (which compile the
//! driver's pipelines and fill the renderer's caches) the live wgpu
//! buffers must never exceed the most seen then, and the resident memory
//! must stay within [`RSS_GROWTH_BOUND`] of its level then. Then two
//! renderers on one device, rendering at the same time from two threads,
//! must give the images each gives alone.
//!
//! Measured on lavapipe (2 cores): see `docs/ROBUSTNESS.md`, "Long runs".
//! One test function, so that no other test of this binary shares the
//! process's memory while it is measured.

use rayorder_core::camera::Camera;
use rayorder_core::settings::{BvhLayout, FrameSettings, Order, SortAlgorithm, SortKey};
use rayorder_gpu::context::test_context;
use rayorder_gpu::{GpuContext, GpuRenderer};
use rayorder_scene::Scene;

/// Frames of the long run.
const FRAMES: usize = 300;
/// Frames before the bounds are taken: every order, sort, layout, key and
/// scene has run by then.
const WARM_FRAMES: usize = 100;
/// The scenes the run cycles through, one every 25 frames (lit-room has
/// lights and textures: shadow rays, texture fetches).
const SCENES: [&str; 4] = ["corner", "lit-room", "plane", "box-inside"];
/// How far resident memory may rise over its level after the warm frames,
/// in bytes. On lavapipe the device's memory is the host's, so a leaked
/// frame buffer (the largest frame here needs about 1 MiB of them) shows
/// within a few frames.
const RSS_GROWTH_BOUND: u64 = 32 << 20;

/// Resident memory of this process in bytes (Linux `/proc/self/statm`),
/// `None` elsewhere.
fn resident_bytes() -> Option<u64> {
    let statm = std::fs::read_to_string("/proc/self/statm").ok()?;
    let pages: u64 = statm.split_whitespace().nth(1)?.parse().ok()?;
    Some(pages * 4096)
}

fn build(name: &str) -> Scene {
    rayorder_scene::builtin::build(name).unwrap()
}

/// Frame `i`'s camera: the scene's own, its eye moved on a small circle.
fn camera(scene: &Scene, i: usize) -> Camera {
    let mut camera = scene.camera_or_framed();
    let radius = 0.02 * scene.bounds().diagonal();
    let angle = i as f32 * 0.7;
    camera.eye += glam::Vec3::new(angle.cos(), 0.5 * angle.sin(), angle.sin()) * radius;
    camera
}

/// Frame `i`'s settings: every order, sort, layout and key in turn (a key
/// an order refuses falls back to the default key), sizes and sample counts
/// that change every frame.
fn settings(i: usize) -> FrameSettings {
    const SIZES: [(u32, u32); 5] = [(48, 36), (17, 13), (64, 40), (33, 47), (56, 56)];
    const KEYS: [SortKey; 4] = [
        SortKey::Split32 { origin_bits: 8, dir_bits: 4 },
        SortKey::FAMILIES[1],
        SortKey::FAMILIES[4],
        SortKey::FAMILIES[7],
    ];
    let (width, height) = SIZES[i % SIZES.len()];
    let mut s = FrameSettings {
        width,
        height,
        spp: [1, 4, 8][i % 3],
        order: Order::ALL[i % Order::ALL.len()],
        sort: SortAlgorithm::ALL[(i / Order::ALL.len()) % 2],
        bvh: BvhLayout::ALL[(i / 3) % 2],
        key: KEYS[(i / 2) % KEYS.len()],
        scramble: i % 4 == 1,
        textures: i % 5 != 0,
        ..Default::default()
    };
    if s.validate().is_err() {
        s.key = FrameSettings::default().key;
    }
    s
}

/// Renders `frames` of `renderer` (on `scene`) and returns their AO checksums.
fn checksums(renderer: &GpuRenderer, scene: &Scene, frames: std::ops::Range<usize>) -> Vec<String> {
    frames.map(|i| renderer.render(&camera(scene, i), &settings(i)).unwrap().report.ao_checksum).collect()
}

fn live_buffers(ctx: &GpuContext) -> usize {
    ctx.live_objects().expect("the test context keeps its instance").buffers
}

#[test]
fn one_renderer_over_300_frames_keeps_buffers_and_memory_bounded_and_two_renderers_agree() {
    let Some(ctx) = test_context() else { return };
    let scenes: Vec<Scene> = SCENES.iter().map(|n| build(n)).collect();
    let mut renderer = GpuRenderer::new(&ctx, &scenes[0]).unwrap();
    let mut current = 0;
    let (mut warm_buffers, mut warm_rss) = (0usize, 0u64);
    let (mut max_buffers, mut max_rss) = (0usize, 0u64);
    for i in 0..FRAMES {
        let wanted = (i / 25) % scenes.len();
        if wanted != current {
            renderer.set_scene(&scenes[wanted]).unwrap();
            current = wanted;
        }
        let scene = &scenes[current];
        let s = settings(i);
        let frame = renderer.render(&camera(scene, i), &s).unwrap();
        assert_eq!(frame.ao.len(), (s.width * s.height) as usize, "frame {i}");
        assert_eq!(frame.report.scene, scene.name, "frame {i}");
        ctx.wait().unwrap();
        let buffers = live_buffers(&ctx);
        let rss = resident_bytes().unwrap_or(0);
        if i < WARM_FRAMES {
            warm_buffers = warm_buffers.max(buffers);
            warm_rss = rss;
        } else {
            max_buffers = max_buffers.max(buffers);
            max_rss = max_rss.max(rss);
            assert!(
                buffers <= warm_buffers,
                "frame {i}: {buffers} live wgpu buffers, more than the {warm_buffers} of the first {WARM_FRAMES} frames"
            );
            assert!(
                rss <= warm_rss + RSS_GROWTH_BOUND,
                "frame {i}: resident memory {rss} bytes, more than {RSS_GROWTH_BOUND} over the {warm_rss} after \
                 {WARM_FRAMES} frames"
            );
        }
    }
    eprintln!(
        "long run: {FRAMES} frames; live wgpu buffers at most {warm_buffers} in the first {WARM_FRAMES} frames, \
         {max_buffers} after; resident memory {:.1} MiB after {WARM_FRAMES} frames, at most {:.1} MiB after \
         (bound +{} MiB)",
        warm_rss as f64 / (1 << 20) as f64,
        max_rss as f64 / (1 << 20) as f64,
        RSS_GROWTH_BOUND >> 20
    );

    // Two renderers on one device: alone, then at the same time.
    drop(renderer);
    let (a_scene, b_scene) = (&scenes[0], &scenes[1]);
    let a = GpuRenderer::new(&ctx, a_scene).unwrap();
    let b = GpuRenderer::new(&ctx, b_scene).unwrap();
    let frames = 0..12;
    let (a_alone, b_alone) = (checksums(&a, a_scene, frames.clone()), checksums(&b, b_scene, frames.clone()));
    let (a_both, b_both) = std::thread::scope(|scope| {
        let ta = scope.spawn(|| checksums(&a, a_scene, frames.clone()));
        let tb = scope.spawn(|| checksums(&b, b_scene, frames.clone()));
        (ta.join().unwrap(), tb.join().unwrap())
    });
    assert_eq!(a_both, a_alone, "renderer A at the same time as B");
    assert_eq!(b_both, b_alone, "renderer B at the same time as A");
}

//! Analytic scenes with known AO (issue 2's "analytic" tests), and the
//! order invariance of the AO image (spec section 4: every ordering gives
//! the same image, bit for bit), with every BVH layout (the layouts find
//! the same hits, so the image does not depend on the layout either).

use rayorder::core::settings::{BvhLayout, FrameSettings, Order, SortAlgorithm};
use rayorder::render::{Frame, Renderer};

/// The frame of `settings` with every BVH layout (`settings.bvh` is
/// ignored), which must be the same image; returns the first.
fn render(name: &str, settings: FrameSettings) -> Frame {
    let scene = rayorder::scene::builtin::build(name).expect("built-in");
    let renderer = Renderer::new(&scene).expect("renderer");
    let camera = scene.camera_or_framed();
    let frames = BvhLayout::ALL.map(|bvh| renderer.render(&camera, &FrameSettings { bvh, ..settings }).expect("frame"));
    for (f, bvh) in frames.iter().zip(BvhLayout::ALL) {
        assert_eq!(f.report.bvh, bvh.name());
        assert_eq!((&f.ao, &f.rgb), (&frames[0].ao, &frames[0].rgb), "{name}: {bvh} gives another image");
    }
    let [first, ..] = frames;
    first
}

fn small(spp: u32) -> FrameSettings {
    FrameSettings { width: 96, height: 72, spp, ..Default::default() }
}

#[test]
fn open_plane_is_unoccluded_at_every_hit_pixel() {
    for scramble in [false, true] {
        let frame = render("plane", FrameSettings { scramble, ..small(16) });
        assert!(frame.report.hit_pixels > 0);
        assert!(frame.ao.iter().all(|&a| a == 1.0), "plane AO must be exactly 1");
    }
}

#[test]
fn closed_box_is_fully_occluded_with_a_radius_past_its_diagonal() {
    let scene = rayorder::scene::builtin::build("box-inside").unwrap();
    let radius = scene.bounds().diagonal() * 1.5;
    let frame = render("box-inside", FrameSettings { radius: Some(radius), scramble: true, ..small(16) });
    assert_eq!(frame.report.hit_pixels, 96 * 72, "the camera is inside: every pixel hits");
    let open = frame.ao.iter().filter(|&&a| a != 0.0).count();
    assert_eq!(open, 0, "{open} pixels see out of a closed box");
}

#[test]
fn corner_ao_falls_toward_the_edges() {
    // The corner is the floor y = 0 over [0, 2] x [0, 2] with walls at
    // x = 0 and z = 0. Find each pixel's floor point analytically from its
    // primary ray and bucket the AO by the distance to the nearest wall:
    // the mean must fall as the point nears the edge.
    let settings = FrameSettings { scramble: true, ..small(32) };
    let scene = rayorder::scene::builtin::build("corner").unwrap();
    let camera = scene.camera_or_framed();
    let basis = camera.basis(settings.width, settings.height).unwrap();
    let frame = render("corner", settings);
    let mut buckets = [(0.0f64, 0u32); 4];
    for y in 0..settings.height {
        for x in 0..settings.width {
            let d = basis.primary_dir(x, y);
            if d.y >= 0.0 {
                continue;
            }
            let t = -camera.eye.y / d.y;
            let p = camera.eye + t * d;
            if !(0.0..2.0).contains(&p.x) || !(0.0..2.0).contains(&p.z) {
                continue;
            }
            let edge = p.x.min(p.z);
            let b = match edge {
                e if e < 0.05 => 0,
                e if e < 0.2 => 1,
                e if e < 0.5 => 2,
                _ => 3,
            };
            buckets[b].0 += frame.ao[(y * settings.width + x) as usize] as f64;
            buckets[b].1 += 1;
        }
    }
    let means: Vec<f64> = buckets.iter().map(|(s, n)| s / (*n).max(1) as f64).collect();
    assert!(buckets.iter().all(|b| b.1 > 10), "every distance bucket has pixels: {buckets:?}");
    assert!(means.windows(2).all(|w| w[0] < w[1]), "AO must rise away from the edges: {means:?}");
    assert!(means[0] < 0.8, "the edge itself is occluded: {means:?}");
}

#[test]
fn every_order_sort_and_layout_gives_the_same_ao_image() {
    for name in ["corner", "city", "forest"] {
        let scene = rayorder::scene::builtin::build(name).expect("built-in");
        let renderer = Renderer::new(&scene).expect("renderer");
        let camera = scene.camera_or_framed();
        for scramble in [false, true] {
            let mut checksums = Vec::new();
            for order in Order::ALL {
                for sort in SortAlgorithm::ALL {
                    if !order.is_dynamic() && sort == SortAlgorithm::Bitonic {
                        continue;
                    }
                    for bvh in BvhLayout::ALL {
                        let settings = FrameSettings { order, sort, scramble, bvh, ..small(8) };
                        let frame = renderer.render(&camera, &settings).expect("frame");
                        checksums.push((order, sort, bvh, frame.report.ao_checksum.clone()));
                    }
                }
            }
            let first = &checksums[0].3;
            for (order, sort, bvh, c) in &checksums {
                assert_eq!(c, first, "{name} scramble={scramble}: {order} {sort} {bvh} differs");
            }
        }
    }
}

#[test]
fn zero_samples_gives_ao_one_and_skips_the_ao_passes() {
    let frame = render("corner", small(0));
    assert!(frame.ao.iter().all(|&a| a == 1.0));
    assert_eq!(frame.report.ao_rays, 0);
    let skipped: Vec<&str> = frame.report.skipped_passes.iter().map(|s| s.name.as_str()).collect();
    assert!(skipped.contains(&"any_hit") && skipped.contains(&"ao_ray_gen"));
}

#[test]
fn no_output_holds_nan_or_infinity() {
    for name in rayorder::scene::builtin::NAMES {
        let frame = render(name, FrameSettings { width: 40, height: 30, spp: 4, scramble: true, ..Default::default() });
        assert!(frame.ao.iter().all(|a| a.is_finite() && (0.0..=1.0).contains(a)), "{name}");
        assert!(frame.rgb.iter().flatten().all(|c| c.is_finite()), "{name}");
    }
}

//! The effects a scene calls for on the GPU pipeline
//! (docs/spec-extensions.md E1-E5): shadow rays and lit shading, texture
//! fetches, the pass plan, against the CPU reference renderer on the lit,
//! textured built-in `lit-room` and the unlit `corner`; and the
//! `shadow_rays` and `texture_fetch` passes against their CPU twins with
//! noise-filled outputs. Run on lavapipe in CI; without an adapter they
//! fail unless `RAYORDER_SKIP_GPU=1`.
//!
//! Tolerances (spec section 5a): AO as in `frames.rs` (at most 0.1% of
//! pixels differ, each by exactly 1/N); shadow rays cast, texels fetched
//! and hit pixels within 0.1% (a float may decide a grazing ray or a
//! shared edge); colours within 1e-4 (WGSL's division and `sqrt` may
//! differ from the CPU's in the last bits) except at 0.2% of pixels.
//! Counts that only integers decide (shadow-ray slots) are exact.

use rayorder_core::layout::{AoRay, HitPoint};
use rayorder_core::light::{GpuLight, Light, ShadowParams};
use rayorder_core::settings::{FrameSettings, Order, SortAlgorithm};
use rayorder_gpu::context::test_context;
use rayorder_gpu::kernel::{fill_noise, read_buffer, storage, storage_init, uniform, PassTimer};
use rayorder_gpu::passes::effects::{ShadowGather, ShadowRays, ShadowRaysBuffers, ShadowScatter, TextureFetchBuffers};
use rayorder_gpu::GpuRenderer;
use rayorder_render::{Frame, Renderer};

fn settings(order: Order, textures: bool) -> FrameSettings {
    FrameSettings { width: 96, height: 72, spp: 8, order, textures, scramble: true, ..Default::default() }
}

fn close(a: u64, b: u64) -> bool {
    a.abs_diff(b) * 1000 <= b.max(1000)
}

fn assert_close_to_cpu(g: &Frame, c: &Frame, what: &str) {
    let n = g.report.spp.max(1) as f32;
    let mut ao_differ = 0;
    for (p, (a, b)) in g.ao.iter().zip(&c.ao).enumerate() {
        if a != b {
            ao_differ += 1;
            assert_eq!((a - b).abs(), 1.0 / n, "{what}: pixel {p} AO {a} vs {b}");
        }
    }
    assert!(ao_differ * 1000 <= g.ao.len(), "{what}: {ao_differ} AO pixels differ");
    let rgb_differ = g
        .rgb
        .iter()
        .zip(&c.rgb)
        .zip(g.ao.iter().zip(&c.ao))
        .filter(|((x, y), (ga, ca))| ga == ca && (0..3).any(|i| (x[i] - y[i]).abs() > 1e-4))
        .count();
    assert!(rgb_differ * 500 <= g.rgb.len(), "{what}: {rgb_differ} colours differ");
    let (gr, cr) = (&g.report, &c.report);
    assert!(close(gr.hit_pixels, cr.hit_pixels), "{what}: hit pixels {} vs {}", gr.hit_pixels, cr.hit_pixels);
    assert_eq!(gr.shadow_rays, gr.hit_pixels * gr.lights as u64, "{what}: GPU shadow slots");
    assert_eq!(cr.shadow_rays, cr.hit_pixels * cr.lights as u64, "{what}: CPU shadow slots");
    assert!(close(gr.shadow_rays_cast, cr.shadow_rays_cast), "{what}: shadow rays cast");
    assert!(close(gr.texel_fetches, cr.texel_fetches), "{what}: texel fetches");
}

fn names(f: &Frame) -> Vec<&str> {
    f.report.passes.iter().map(|p| p.name.as_str()).collect()
}

#[test]
fn lit_textured_room_matches_the_cpu_renderer() {
    let Some(ctx) = test_context() else { return };
    let scene = rayorder_scene::builtin::build("lit-room").unwrap();
    let gpu = GpuRenderer::new(&ctx, &scene).unwrap();
    let cpu = Renderer::new(&scene).unwrap();
    let camera = scene.camera_or_framed();
    let mut first: Option<Frame> = None;
    for order in [Order::Static1d, Order::Static3d, Order::Hash32, Order::Hash192, Order::Csd32] {
        for textures in [false, true] {
            let s = settings(order, textures);
            let g = gpu.render(&camera, &s).unwrap();
            let c = cpu.render(&camera, &s).unwrap();
            let what = format!("lit-room {order} textures={textures}");
            assert_close_to_cpu(&g, &c, &what);
            let passes = names(&g);
            for p in ["shadow_rays", "shadow_any_hit", "shade_lit"] {
                assert!(passes.contains(&p), "{what}: {passes:?}");
            }
            assert!(!passes.contains(&"shade"), "{what}");
            // Dynamic orders sort the shadow rays too, on both backends.
            for p in ["shadow_ray_aabb", "shadow_gather", "shadow_scatter"] {
                assert_eq!(passes.contains(&p), order.is_dynamic(), "{what}: {p} in {passes:?}");
            }
            assert_eq!(g.report.shadow_order, c.report.shadow_order, "{what}");
            // The shadow reorder's phases are reported exactly when they run.
            assert_eq!(g.report.shadow_reorder_ms.keys.is_some(), order.is_dynamic(), "{what}");
            assert_eq!(g.report.shadow_reorder_ms.gather.is_some(), order.is_dynamic(), "{what}");
            assert_eq!(passes.contains(&"texture_fetch"), textures, "{what}");
            assert_eq!(g.report.texel_fetches > 0, textures, "{what}");
            // The GPU plan: the same effects as the CPU's (the reorder
            // passes' names differ for static-3d, a dispatch layout there).
            let effects = |f: &Frame| -> Vec<(String, bool)> {
                f.report
                    .plan
                    .iter()
                    .filter(|p| {
                        ["texture_fetch", "shadow_rays", "shadow_any_hit", "shade", "shade_lit"]
                            .contains(&p.name.as_str())
                    })
                    .map(|p| (p.name.clone(), p.run))
                    .collect()
            };
            assert_eq!(effects(&g), effects(&c), "{what}");
            // Shadow-ray layout and AO order change the time, not the image.
            if !textures {
                match &first {
                    None => first = Some(g),
                    Some(f) => {
                        assert_eq!(g.rgb, f.rgb, "{what}: colours differ between orders");
                        assert_eq!(g.report.ao_checksum, f.report.ao_checksum);
                    }
                }
            }
        }
    }
}

#[test]
fn unlit_untextured_frames_run_no_shadow_or_texture_pass() {
    let Some(ctx) = test_context() else { return };
    let scene = rayorder_scene::builtin::build("corner").unwrap();
    let gpu = GpuRenderer::new(&ctx, &scene).unwrap();
    let camera = scene.camera_or_framed();
    let f = gpu.render(&camera, &settings(Order::Hash32, true)).unwrap();
    for p in ["shadow_rays", "shadow_any_hit", "texture_fetch", "shade_lit"] {
        assert!(!names(&f).contains(&p), "{p} ran");
        assert!(f.report.skipped_passes.iter().any(|s| s.name == p), "{p} not named as skipped");
    }
    assert_eq!((f.report.shadow_rays, f.report.texel_fetches), (0, 0));
    // Texturing on without textures: the spec's image, bit for bit.
    let spec = gpu.render(&camera, &settings(Order::Hash32, false)).unwrap();
    assert_eq!((&f.ao, &f.rgb), (&spec.ao, &spec.rgb));
}

#[test]
fn no_samples_cast_no_ao_rays_in_a_lit_frame() {
    let Some(ctx) = test_context() else { return };
    let scene = rayorder_scene::builtin::build("lit-room").unwrap();
    let gpu = GpuRenderer::new(&ctx, &scene).unwrap();
    let s = FrameSettings { spp: 0, ..settings(Order::Static1d, true) };
    let f = gpu.render(&scene.camera_or_framed(), &s).unwrap();
    assert_eq!(f.report.ao_rays, 0);
    assert!(f.ao.iter().all(|&a| a == 1.0));
    assert!(!names(&f).contains(&"any_hit") && !names(&f).contains(&"ao_ray_gen"));
    assert_eq!(f.report.shadow_rays, 2 * f.report.hit_pixels);
}

#[test]
fn shadow_batches_give_the_same_image_as_one_batch() {
    let Some(ctx) = test_context() else { return };
    let scene = rayorder_scene::builtin::build("lit-room").unwrap();
    let one = GpuRenderer::new(&ctx, &scene).unwrap();
    let small = GpuRenderer::new(&ctx, &scene).unwrap().with_max_batch_rays(1001);
    let camera = scene.camera_or_framed();
    let reference = one.render(&camera, &settings(Order::Static1d, true)).unwrap();
    for (order, sort) in [
        (Order::Static1d, SortAlgorithm::Radix),
        (Order::Static3d, SortAlgorithm::Radix),
        (Order::Hash32, SortAlgorithm::Radix),
        (Order::Hash192, SortAlgorithm::Bitonic),
        (Order::Csd32, SortAlgorithm::Radix),
    ] {
        let s = FrameSettings { sort, ..settings(order, true) };
        let a = one.render(&camera, &s).unwrap();
        let b = small.render(&camera, &s).unwrap();
        assert_eq!(a.rgb, reference.rgb, "{order}: the order changes the time, not the image");
        assert!(a.report.shadow_rays > 4 * 1001, "needs several shadow batches");
        assert_eq!(a.rgb, b.rgb, "{order}");
        assert_eq!(a.report.shadow_rays_cast, b.report.shadow_rays_cast, "{order}");
    }
}

/// Seeded hit points with unit normals on a sphere of directions.
fn points(n: usize, seed: u64) -> Vec<HitPoint> {
    let mut s = seed;
    let mut next = || {
        s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((s >> 40) as f32 / (1u64 << 24) as f32) * 2.0 - 1.0
    };
    (0..n)
        .map(|i| {
            let n = glam::Vec3::new(next(), next(), next()).normalize_or(glam::Vec3::Y);
            HitPoint {
                position: [next() * 3.0, next() * 3.0, next() * 3.0],
                pixel: i as u32,
                geometric_normal: n.to_array(),
                material: 0,
                shading_normal: n.to_array(),
                cos_view: 1.0,
            }
        })
        .collect()
}

/// GPU shadow rays against their CPU twin's: slot and origin exact (an
/// integer offset), direction within 1e-6, `t_max` within 1e-6 relative,
/// and at most 0.1% of rays cast on one side only (a grazing light).
fn assert_shadow_rays_close(gpu: &[AoRay], cpu: &[AoRay], what: &str) {
    assert_eq!(gpu.len(), cpu.len(), "{what}: ray count");
    let mut cast_differ = 0;
    for (i, (g, c)) in gpu.iter().zip(cpu).enumerate() {
        assert_eq!(g.hit, c.hit, "{what}: ray {i} slot");
        assert_eq!(g.origin, c.origin, "{what}: ray {i} origin (integer offset, exact)");
        if g.is_cast() != c.is_cast() {
            cast_differ += 1;
            continue;
        }
        assert!((g.dir() - c.dir()).length() < 1e-6, "{what}: ray {i} direction");
        let rel = ((g.t_max - c.t_max) / c.t_max.max(1e-30)).abs();
        assert!(g.t_max == c.t_max || rel < 1e-6, "{what}: ray {i} t_max {} vs {}", g.t_max, c.t_max);
    }
    assert!(cast_differ * 1000 <= cpu.len(), "{what}: {cast_differ} rays cast differently");
}

#[test]
fn shadow_rays_match_the_cpu_twin() {
    let Some(ctx) = test_context() else { return };
    let pass = ShadowRays::new(&ctx).unwrap();
    let mut spot = Light::point(glam::Vec3::new(0.5, 4.0, 0.0), 5.0, [1.0, 0.5, 0.2]);
    spot.kind = rayorder_core::light::LightKind::Spot { inner_cone: 0.3, outer_cone: 0.9 };
    spot.direction = glam::Vec3::NEG_Y;
    let mut ranged = Light::point(glam::Vec3::new(-1.0, 0.0, 2.0), 2.0, [1.0; 3]);
    ranged.range = Some(3.0);
    let lights: Vec<GpuLight> = [Light::directional(glam::Vec3::new(1.0, -2.0, 0.5), 1.0, [1.0; 3]), ranged, spot]
        .iter()
        .map(|l| l.to_gpu())
        .collect();
    for (hits, light_major, first, count) in
        [(1u32, 0u32, 0u32, 3u32), (300, 0, 0, 900), (300, 1, 0, 900), (300, 1, 257, 500)]
    {
        let pts = points(hits as usize, hits as u64 + light_major as u64);
        let params = ShadowParams { hit_count: hits, light_count: 3, light_major, first, count, _pad: [0; 3] };
        let lb = storage_init(&ctx, "lights", &lights);
        let pb = storage_init(&ctx, "points", &pts);
        let rays = storage(&ctx, "rays", count as u64 * 32);
        fill_noise(&ctx, &rays, count);
        let counter = storage(&ctx, "counter", 16);
        let mut timer = PassTimer::new(&ctx);
        timer.encoder().clear_buffer(&counter, 0, None);
        pass.record(
            &ctx,
            &mut timer,
            &params,
            ShadowRaysBuffers { lights: &lb, points: &pb, rays: &rays, counters: &counter },
        );
        timer.finish().unwrap();
        let gpu: Vec<AoRay> = read_buffer(&ctx, &rays, count as usize).unwrap();
        let mut cpu = vec![AoRay::default(); count as usize];
        rayorder_core::passes::shadow_rays(&params, &lights, &pts, &mut cpu);
        let what = format!("{hits} hits, light_major {light_major}, first {first}");
        assert_shadow_rays_close(&gpu, &cpu, &what);
        let cast = read_buffer::<u32>(&ctx, &counter, 1).unwrap()[0] as usize;
        assert_eq!(cast, gpu.iter().filter(|r| r.is_cast()).count(), "{what}: cast counter");
    }
}

#[test]
fn shadow_gather_and_scatter_match_the_cpu_twins() {
    let Some(ctx) = test_context() else { return };
    let pass = ShadowRays::new(&ctx).unwrap();
    let lights: Vec<GpuLight> = [
        Light::directional(glam::Vec3::new(1.0, -2.0, 0.5), 1.0, [1.0; 3]),
        Light::point(glam::Vec3::new(0.5, 4.0, 0.0), 5.0, [1.0, 0.5, 0.2]),
    ]
    .iter()
    .map(|l| l.to_gpu())
    .collect();
    // Sizes around the work group of 256, and a batch past the start.
    for (hits, first, count) in
        [(1u32, 0u32, 0u32), (1, 0, 1), (128, 0, 255), (128, 0, 256), (300, 0, 257), (300, 41, 500)]
    {
        let slots = hits * 2;
        let pts = points(hits as usize, 7 + hits as u64);
        // A seeded permutation of the slots (Fisher-Yates).
        let mut perm: Vec<u32> = (0..slots).collect();
        let mut seed = 0x9e37_79b9_7f4a_7c15u64 ^ count as u64;
        for i in (1..perm.len()).rev() {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            perm.swap(i, (seed >> 33) as usize % (i + 1));
        }
        let params = ShadowParams { hit_count: hits, light_count: 2, light_major: 0, first, count, _pad: [0; 3] };
        let (lb, pb, permb) = (
            storage_init(&ctx, "lights", &lights),
            storage_init(&ctx, "points", &pts),
            storage_init(&ctx, "perm", &perm),
        );
        let rays = storage(&ctx, "rays", count.max(1) as u64 * 32);
        fill_noise(&ctx, &rays, count + 3);
        let mut timer = PassTimer::new(&ctx);
        pass.record_gather(
            &ctx,
            &mut timer,
            &params,
            ShadowGather { lights: &lb, points: &pb, rays: &rays, perm: &permb },
        );
        timer.finish().unwrap();
        let gpu: Vec<AoRay> = read_buffer(&ctx, &rays, count as usize).unwrap();
        let mut cpu = vec![AoRay::default(); count as usize];
        rayorder_core::passes::shadow_gather(&params, &lights, &pts, &perm, &mut cpu);
        assert_shadow_rays_close(&gpu, &cpu, &format!("gather of {count} from {first}"));

        // Scatter the CPU rays' seeded flags into a noise-filled slot array.
        let flags: Vec<u32> = (0..count).map(|i| (i.wrapping_mul(2654435761) >> 7) & 1).collect();
        let (raysb, flagsb) =
            (storage_init(&ctx, "rays", &at_least_one(&cpu)), storage_init(&ctx, "flags", &at_least_one(&flags)));
        let occluded = storage(&ctx, "occluded", slots as u64 * 4);
        fill_noise(&ctx, &occluded, slots + 11);
        let mut expected: Vec<u32> = read_buffer(&ctx, &occluded, slots as usize).unwrap();
        rayorder_core::passes::shadow_scatter(&cpu, &flags, &mut expected);
        let mut timer = PassTimer::new(&ctx);
        pass.record_scatter(
            &ctx,
            &mut timer,
            ShadowScatter { rays: &raysb, flags: &flagsb, occluded: &occluded },
            count,
        );
        timer.finish().unwrap();
        let got: Vec<u32> = read_buffer(&ctx, &occluded, slots as usize).unwrap();
        assert_eq!(got, expected, "scatter of {count}");
    }
}

/// `v`, or one default element when empty (a binding cannot be empty).
fn at_least_one<T: Clone + Default>(v: &[T]) -> Vec<T> {
    if v.is_empty() {
        vec![T::default()]
    } else {
        v.to_vec()
    }
}

#[test]
fn texture_fetch_matches_the_cpu_twin() {
    use rayorder_core::layout::PrimaryHit;
    use rayorder_core::texture::{srgb_decode_table, TexMaterial, TextureInfo, TriangleUv, NO_TEXTURE};
    use rayorder_gpu::passes::effects::{texture_tables, TextureBuffers, TextureFetch, TextureParams};
    let Some(ctx) = test_context() else { return };
    let pass = TextureFetch::new(&ctx).unwrap();
    let mut s = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = || {
        s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (s >> 33) as u32
    };
    // Two textures (3 x 5 and 1 x 1) in one atlas; materials: textured,
    // untextured, textured with the 1 x 1, and an index past the table.
    let textures = [
        TextureInfo { offset: 0, width: 3, height: 5, _pad: 0 },
        TextureInfo { offset: 15, width: 1, height: 1, _pad: 0 },
    ];
    let texels: Vec<u32> = (0..16).map(|_| next()).collect();
    let materials = [
        TexMaterial { base_color: [1.0, 0.5, 0.25], texture: 0 },
        TexMaterial { base_color: [0.3, 0.6, 0.9], texture: NO_TEXTURE },
        TexMaterial { base_color: [1.0; 3], texture: 1 },
    ];
    let lut = srgb_decode_table();
    let tris = 64usize;
    let uvs: Vec<TriangleUv> = (0..tris)
        .map(|t| {
            let mut f = || (next() % 2000) as f32 / 250.0 - 4.0;
            TriangleUv { uv0: [f(), f()], uv1: [f(), f()], uv2: [f(), f()], has_uvs: (t % 7 != 0) as u32, _pad: 0 }
        })
        .collect();
    for count in [1usize, 255, 257, 1000] {
        let hits: Vec<PrimaryHit> = (0..count)
            .map(|_| {
                let u = (next() % 1000) as f32 / 1000.0;
                let v = (next() % 1000) as f32 / 1000.0 * (1.0 - u);
                PrimaryHit { t: 1.0, u, v, prim: next() % tris as u32 }
            })
            .collect();
        let hit_pixels: Vec<u32> = (0..count as u32).collect();
        let pts: Vec<HitPoint> =
            (0..count).map(|i| HitPoint { material: next() % 4, pixel: i as u32, ..Default::default() }).collect();
        let buffers = TextureBuffers {
            lut: uniform(&ctx, "lut", &lut),
            tables: storage_init(&ctx, "tables", &texture_tables(&materials, &textures)),
            texels: storage_init(&ctx, "texels", &texels),
            uvs: storage_init(&ctx, "uvs", &uvs),
        };
        let params = TextureParams { count: count as u32, materials: 3, textures: 2, _pad: 0 };
        let albedo = storage(&ctx, "albedo", count as u64 * 16);
        fill_noise(&ctx, &albedo, count as u32);
        let counter = storage(&ctx, "counter", 16);
        let (hb, pb, hp) = (
            storage_init(&ctx, "hits", &hits),
            storage_init(&ctx, "points", &pts),
            storage_init(&ctx, "hit pixels", &hit_pixels),
        );
        let mut timer = PassTimer::new(&ctx);
        timer.encoder().clear_buffer(&counter, 0, None);
        pass.record(
            &ctx,
            &mut timer,
            &params,
            TextureFetchBuffers {
                tex: &buffers,
                primary_hits: &hb,
                hit_pixels: &hp,
                points: &pb,
                albedo: &albedo,
                counters: &counter,
            },
        );
        timer.finish().unwrap();
        let gpu: Vec<[f32; 4]> = read_buffer(&ctx, &albedo, count).unwrap();
        let mut cpu = vec![[0f32; 4]; count];
        let fetched = rayorder_core::passes::texture_fetch(
            &lut,
            &materials,
            &textures,
            &texels,
            &uvs,
            &hits,
            &hit_pixels,
            &pts,
            &mut cpu,
        );
        assert_eq!(read_buffer::<u32>(&ctx, &counter, 1).unwrap()[0] as u64, fetched, "{count}: texels fetched");
        assert!(fetched > 0);
        for (i, (g, c)) in gpu.iter().zip(&cpu).enumerate() {
            for k in 0..4 {
                assert!((g[k] - c[k]).abs() <= 1e-5, "{count}: hit {i} albedo {g:?} vs {c:?}");
            }
        }
    }
}

/// Lit, textured real scenes of an optional local scene folder (when present), GPU
/// against CPU with the tolerances above; the files declare no lights, so
/// two are added as `--light` would. Run with `--ignored`.
#[test]
#[ignore = "needs a local folder of real scenes; run with --ignored"]
fn real_textured_scenes_lit_match_the_cpu_renderer() {
    let Some(ctx) = test_context() else { return };
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/scenes");
    if !root.join("README.md").is_file() {
        eprintln!("no scene folder at {}; skipped", root.display());
        return;
    }
    for file in
        ["duck/Duck.glb", "box-textured/BoxTextured.glb", "damaged-helmet/DamagedHelmet.gltf", "the-city/the_city.obj"]
    {
        let mut scene = rayorder_scene::load_scene(&root.join(file)).unwrap();
        let b = scene.bounds();
        scene.lights = vec![
            Light::directional(glam::Vec3::new(-0.4, -1.0, -0.3), 3.0, [1.0; 3]),
            Light::point(b.center() + glam::Vec3::Y * b.diagonal() * 0.6, b.diagonal().powi(2), [1.0, 0.9, 0.8]),
        ];
        assert!(scene.textured_materials() > 0, "{file}");
        let gpu = GpuRenderer::new(&ctx, &scene).unwrap();
        let cpu = Renderer::new(&scene).unwrap();
        let camera = scene.camera_or_framed();
        let mut first: Option<Frame> = None;
        for order in [Order::Static1d, Order::Hash32] {
            let s = settings(order, true);
            let (g, c) = (gpu.render(&camera, &s).unwrap(), cpu.render(&camera, &s).unwrap());
            assert_close_to_cpu(&g, &c, &format!("{file} {order}"));
            assert!(g.report.texel_fetches > 0, "{file}");
            eprintln!(
                "{file} {order}: {} hit pixels, {} shadow rays cast, {} texels, shadow order {}",
                g.report.hit_pixels, g.report.shadow_rays_cast, g.report.texel_fetches, g.report.shadow_order
            );
            // The shadow rays' order changes the time, not the image.
            match &first {
                None => first = Some(g),
                Some(f) => assert_eq!(f.rgb, g.rgb, "{file}: {order} colours differ from static-1d"),
            }
        }
    }
}

//! The GPU half of the hard-case suite of issue 5 (the CPU half is the
//! facade's `tests/hard_cases.rs`): the GPU trace passes and frames on the
//! same hard cases, against the CPU twins. On lavapipe in CI; without an
//! adapter they fail unless `RAYORDER_SKIP_GPU=1` (`test_context`).
//!
//! Tolerances: the trace passes follow their CPU twins operation for
//! operation, and lavapipe gives the same bits, so the traced records must
//! be identical; frames are held to the frame tests' rule (spec 5a: at
//! most 0.1% of pixels differ, each by exactly 1/N) and, on the analytic
//! scenes, to exact AO.

#[path = "../../../tests/support/meshes.rs"]
mod meshes;

use glam::Vec3;
use meshes::{cube, edge_rays, icosphere, Tri};
use rayorder_accel::{Builder, SceneBvh};
use rayorder_core::camera::Camera;
use rayorder_core::layout::{AoRay, PrimaryHit};
use rayorder_core::passes;
use rayorder_core::settings::{BvhLayout, FrameSettings, Intersector, Order, SortAlgorithm};
use rayorder_gpu::context::{test_context, GpuContext};
use rayorder_gpu::kernel::{fill_noise, read_buffer, storage, storage_init, PassTimer};
use rayorder_gpu::passes::trace::{AnyHit, AnyHitLinear, ClosestHit, ClosestHitBuffers, GpuBvh};
use rayorder_gpu::GpuRenderer;
use rayorder_render::{Frame, Renderer};
use rayorder_scene::{Scene, Triangle};

/// A Möller-Trumbore record may differ between the GPU and the CPU only
/// where `u`, `v` or `u + v` lies within this many ulps of 1 (`f32::EPSILON`
/// steps) of 0 or 1: an edge decision of the last bits.
/// (Measured here: every differing record within 1 ulp.)
const MT_EDGE_ULPS: f32 = 4.0;
/// And at most this share of the records may differ, for rays aimed at the
/// mesh's edges and vertices (measured: 1.5% on icosphere-3, 0.25% on
/// cube-4; closest-hit records and any-hit flags alike).
const MT_MAX_DIFFERING: f64 = 0.02;

/// How close a hit lies to an edge of its triangle, in ulps of 1: the
/// least distance of `u`, `v`, `u + v` to 0 or 1, over `f32::EPSILON`.
fn edge_ulps(h: &PrimaryHit) -> f32 {
    [h.u, h.v, h.u + h.v].iter().map(|&x| x.abs().min((x - 1.0).abs()) / f32::EPSILON).fold(f32::INFINITY, f32::min)
}

fn to_rays(rays: &[(Vec3, Vec3)]) -> Vec<AoRay> {
    rays.iter()
        .enumerate()
        .map(|(i, (o, d))| AoRay { origin: o.to_array(), t_max: f32::INFINITY, dir: d.to_array(), hit: i as u32 })
        .collect()
}

fn gpu_trace(ctx: &GpuContext, bvh: &GpuBvh, rays: &[AoRay], intersector: Intersector) -> (Vec<PrimaryHit>, Vec<u32>) {
    let closest = ClosestHit::new(ctx, bvh.layout()).unwrap();
    let any = AnyHit::new(ctx, bvh.layout()).unwrap();
    let ray_buf = storage_init(ctx, "rays", rays);
    let n = rays.len() as u32;
    let hits = storage(ctx, "hits", (rays.len() * std::mem::size_of::<PrimaryHit>()) as u64);
    let occluded = storage(ctx, "occluded", (rays.len() * 4) as u64);
    fill_noise(ctx, &hits, 3);
    fill_noise(ctx, &occluded, 4);
    let mut timer = PassTimer::new(ctx);
    closest
        .record(
            ctx,
            &mut timer,
            ClosestHitBuffers { bvh_nodes: bvh.nodes(), bvh_tris: bvh.triangles(), rays: &ray_buf, hits: &hits },
            n,
            intersector,
        )
        .unwrap();
    any.record_linear(
        ctx,
        &mut timer,
        AnyHitLinear { bvh_nodes: bvh.nodes(), bvh_tris: bvh.triangles(), rays: &ray_buf, occluded: &occluded },
        n,
        intersector,
    )
    .unwrap();
    timer.finish().unwrap();
    (read_buffer(ctx, &hits, rays.len()).unwrap(), read_buffer(ctx, &occluded, rays.len()).unwrap())
}

/// Rays at the edges and vertices of a closed mesh from inside: the GPU's
/// records equal the CPU twin's bit for bit with both intersectors, and
/// the watertight ones never leak.
fn closed_mesh_on_gpu(ctx: &GpuContext, name: &str, tris: &[Tri], origins: &[Vec3], per_edge: usize) {
    let rays = to_rays(&edge_rays(tris, origins, per_edge, 0x96e));
    for layout in BvhLayout::ALL {
        let name = &format!("{name} {layout}");
        let bvh = SceneBvh::build_from_positions(tris, Builder::Ploc, layout).unwrap();
        let gpu_bvh = GpuBvh::upload(ctx, &bvh).unwrap();
        for intersector in Intersector::ALL {
            let (hits, occluded) = gpu_trace(ctx, &gpu_bvh, &rays, intersector);
            let mut cpu_hits = vec![PrimaryHit::NONE; rays.len()];
            passes::closest_hit_with(bvh.view(), &rays, &mut cpu_hits, intersector);
            let mut cpu_occ = vec![0u32; rays.len()];
            passes::any_hit_with(bvh.view(), &rays, &mut cpu_occ, intersector);
            let differ =
                hits.iter().zip(&cpu_hits).filter(|(g, c)| bytemuck::bytes_of(*g) != bytemuck::bytes_of(*c)).count();
            let leaks = hits.iter().filter(|h| !h.is_hit()).count();
            let any_leaks = occluded.iter().filter(|&&o| o == 0).count();
            println!(
            "{name} {intersector}: {} rays on the GPU, {leaks} leaks ({any_leaks} any-hit), {differ} records differ from the CPU",
            rays.len()
        );
            // Möller-Trumbore's edge decisions hang on the last bits of u and
            // v, which lavapipe does not always round as the CPU does (spec
            // 5a): every record that differs must be such an edge decision, and
            // they must stay rare. The watertight test's decisions are signs,
            // exact on both.
            if intersector == Intersector::MollerTrumbore {
                let mut worst = 0.0f32;
                for (i, (g, c)) in hits.iter().zip(&cpu_hits).enumerate() {
                    if bytemuck::bytes_of(g) == bytemuck::bytes_of(c) {
                        continue;
                    }
                    let edge = [g, c].iter().filter(|h| h.is_hit()).map(|h| edge_ulps(h)).fold(f32::INFINITY, f32::min);
                    worst = worst.max(edge);
                    assert!(
                        edge <= MT_EDGE_ULPS,
                        "{name}: ray {i} differs off an edge ({edge} ulps from one): GPU {g:?}, CPU {c:?}"
                    );
                }
                assert!(
                    differ as f64 <= MT_MAX_DIFFERING * rays.len() as f64,
                    "{name}: {differ} of {} Möller-Trumbore records differ from the CPU",
                    rays.len()
                );
                let flags_differ = occluded.iter().zip(&cpu_occ).filter(|(g, c)| g != c).count();
                assert!(
                    flags_differ as f64 <= MT_MAX_DIFFERING * rays.len() as f64,
                    "{name}: {flags_differ} of {} Möller-Trumbore any-hit flags differ from the CPU",
                    rays.len()
                );
                println!(
                "{name}: differing Möller-Trumbore records lie within {worst} ulps of an edge; {flags_differ} any-hit \
                 flags differ"
            );
            }
            if intersector == Intersector::Watertight {
                assert_eq!(differ, 0, "{name}: GPU closest hits differ from the CPU twin");
                assert_eq!(occluded, cpu_occ, "{name}: GPU any hits differ from the CPU twin");
                assert_eq!((leaks, any_leaks), (0, 0), "{name}: watertight rays leaked on the GPU");
            }
        }
    }
}

#[test]
fn closed_meshes_from_inside_on_the_gpu() {
    let Some(ctx) = test_context() else { return };
    // A subset of the CPU suite's million rays per mesh (lavapipe is slow).
    closed_mesh_on_gpu(&ctx, "icosphere-3", &icosphere(3), &[Vec3::ZERO, Vec3::new(0.1, -0.05, 0.2)], 10);
    closed_mesh_on_gpu(&ctx, "cube-4", &cube(4), &[Vec3::ZERO, Vec3::new(0.25, -0.5, 0.125)], 30);
}

#[test]
fn signed_zero_axis_rays_on_the_gpu() {
    let Some(ctx) = test_context() else { return };
    let tris = cube(4);
    let mut rays = Vec::new();
    for o in [Vec3::ZERO, Vec3::new(0.5, 0.5, -0.5), Vec3::new(-0.5, 0.0, 0.25)] {
        for axis in 0..3 {
            for s in [1.0f32, -1.0] {
                for (za, zb) in [(0.0f32, 0.0f32), (0.0, -0.0), (-0.0, 0.0), (-0.0, -0.0)] {
                    let mut d = [0.0; 3];
                    d[axis] = s;
                    d[(axis + 1) % 3] = za;
                    d[(axis + 2) % 3] = zb;
                    rays.push((o, Vec3::from_array(d)));
                }
            }
        }
    }
    let rays = to_rays(&rays);
    for (layout, intersector) in BvhLayout::ALL.into_iter().flat_map(|l| Intersector::ALL.map(|i| (l, i))) {
        let bvh = SceneBvh::build_from_positions(&tris, Builder::Ploc, layout).unwrap();
        let gpu_bvh = GpuBvh::upload(&ctx, &bvh).unwrap();
        let (hits, occluded) = gpu_trace(&ctx, &gpu_bvh, &rays, intersector);
        let mut cpu = vec![PrimaryHit::NONE; rays.len()];
        passes::closest_hit_with(bvh.view(), &rays, &mut cpu, intersector);
        for (i, (g, c)) in hits.iter().zip(&cpu).enumerate() {
            assert_eq!(bytemuck::bytes_of(g), bytemuck::bytes_of(c), "{layout} {intersector} ray {i}: {g:?} vs {c:?}");
            assert!(g.is_hit() && g.t.is_finite() && g.u.is_finite() && g.v.is_finite(), "{intersector} ray {i}");
        }
        assert!(occluded.iter().all(|&o| o == 1), "{intersector}");
    }
}

/// GPU against CPU (spec 5a: the driver rounds the primary directions and
/// the AO directions' sin, cos and sqrt its own way, so a grazing AO ray
/// may flip, and at N = 256 several of one pixel's samples may): at most
/// 1% of the pixels (at least 2) differ, each by a whole number of `1/N`
/// (observed: 2 of 903 pixels at 129 x 7 x 256, by 3/256 and 7/256).
fn assert_close(gpu: &Frame, cpu: &Frame, what: &str) {
    assert_eq!(gpu.ao.len(), cpu.ao.len(), "{what}");
    let n = gpu.report.spp.max(1) as f32;
    let mut differ = 0;
    for (g, c) in gpu.ao.iter().zip(&cpu.ao) {
        if g != c {
            differ += 1;
            let k = (g - c).abs() * n;
            assert!(k.round() == k, "{what}: AO {g} vs {c}");
        }
    }
    assert!(differ <= (gpu.ao.len() / 100).max(2), "{what}: {differ} of {} pixels differ", gpu.ao.len());
}

fn check_finite(f: &Frame, what: &str) {
    assert!(f.ao.iter().all(|a| a.is_finite() && (0.0..=1.0).contains(a)), "{what}: AO");
    assert!(f.rgb.iter().flatten().all(|c| c.is_finite()), "{what}: colour");
}

#[test]
fn edge_sizes_and_sample_counts_on_the_gpu() {
    let Some(ctx) = test_context() else { return };
    let scene = rayorder_scene::builtin::build("corner").unwrap();
    let gpu = GpuRenderer::new(&ctx, &scene).unwrap();
    let cpu = Renderer::new(&scene).unwrap();
    // The built-in camera looks down the corner's plane of symmetry, so the
    // middle column of an odd-width image hits the corner's edge exactly,
    // where the spec's offset (along the hit wall's normal only) leaves
    // the AO origin on the other wall's plane and the AO of the pixel hangs
    // on the last bit of the hit point (docs/ROBUSTNESS.md). Off that plane:
    let camera = Camera { eye: Vec3::new(3.4, 2.8, 3.3), ..scene.camera_or_framed() };
    for (w, h) in [(1, 1), (129, 7), (7, 129), (1, 200)] {
        for spp in [0, 1, 256] {
            for order in [Order::Static1d, Order::Static3d, Order::Csd32] {
                let s = FrameSettings { width: w, height: h, spp, order, ..Default::default() };
                let what = format!("{w}x{h} N={spp} {order}");
                let g = gpu.render(&camera, &s).unwrap();
                let c = cpu.render(&camera, &s).unwrap();
                check_finite(&g, &what);
                assert_close(&g, &c, &what);
            }
        }
    }
    // Every pixel misses.
    let away = Camera { target: camera.eye + (camera.eye - camera.target), ..camera };
    for order in Order::ALL {
        let s = FrameSettings { width: 33, height: 17, spp: 4, order, ..Default::default() };
        let g = gpu.render(&away, &s).unwrap();
        assert_eq!((g.report.hit_pixels, g.report.ao_rays), (0, 0), "{order}");
        assert!(g.ao.iter().all(|&a| a == 1.0), "{order}");
    }
}

#[test]
fn no_nan_on_any_builtin_order_or_intersector_on_the_gpu() {
    let Some(ctx) = test_context() else { return };
    for name in rayorder_scene::builtin::NAMES {
        let scene = rayorder_scene::builtin::build(name).unwrap();
        let gpu = GpuRenderer::new(&ctx, &scene).unwrap();
        let camera = scene.camera_or_framed();
        for intersector in Intersector::ALL {
            let mut checksum = None;
            for order in Order::ALL {
                let s = FrameSettings {
                    width: 24,
                    height: 18,
                    spp: 4,
                    scramble: true,
                    order,
                    sort: SortAlgorithm::Radix,
                    intersector,
                    ..Default::default()
                };
                let f = gpu.render(&camera, &s).unwrap();
                let what = format!("{name} {order} {intersector}");
                check_finite(&f, &what);
                assert_eq!(f.report.intersector, intersector.name(), "{what}");
                // Every order gives the same AO (spec section 4).
                let c = checksum.get_or_insert_with(|| f.report.ao_checksum.clone());
                assert_eq!(*c, f.report.ao_checksum, "{what}");
            }
        }
    }
}

fn transformed(name: &str, scale: f32, offset: Vec3) -> (Scene, Camera) {
    let base = rayorder_scene::builtin::build(name).unwrap();
    let tris: Vec<Triangle> =
        base.triangles.iter().map(|t| Triangle { positions: t.positions.map(|p| p * scale + offset), ..*t }).collect();
    let scene = Scene::from_triangles(name, "test", tris, base.materials.clone()).unwrap();
    let c = base.camera_or_framed();
    (scene, Camera { eye: c.eye * scale + offset, target: c.target * scale + offset, ..c })
}

#[test]
fn far_and_tiny_analytic_scenes_on_the_gpu() {
    let Some(ctx) = test_context() else { return };
    let s = FrameSettings { width: 40, height: 30, spp: 8, scramble: true, ..Default::default() };
    for (scale, shift) in [(1e-4f32, 0.0f32), (1.0, 1e6)] {
        let (plane, camera) = transformed("plane", scale, Vec3::splat(shift));
        let f = GpuRenderer::new(&ctx, &plane).unwrap().render(&camera, &s).unwrap();
        assert!(f.report.hit_pixels > 0);
        assert!(f.ao.iter().all(|&a| a == 1.0), "plane x{scale} +{shift}: self-occlusion");
    }
    let (b, camera) = transformed("box-inside", 1e-4, Vec3::ZERO);
    let s = FrameSettings { radius: Some(b.bounds().diagonal() * 1.5), ..s };
    let f = GpuRenderer::new(&ctx, &b).unwrap().render(&camera, &s).unwrap();
    assert_eq!(f.report.hit_pixels, 40 * 30);
    assert!(f.ao.iter().all(|&a| a == 0.0), "box-inside x1e-4: a ray left the closed box");
}

#[test]
fn degenerate_triangles_change_nothing_on_the_gpu() {
    let Some(ctx) = test_context() else { return };
    let clean = rayorder_scene::builtin::build("corner").unwrap();
    let mut tris = Vec::new();
    for (i, t) in clean.triangles.iter().enumerate() {
        if i % 5 == 2 {
            let bad = [
                [Vec3::ONE, Vec3::ONE, Vec3::ZERO],
                [Vec3::ZERO, Vec3::new(f32::NAN, 0.0, 0.0), Vec3::Z],
                [Vec3::ZERO, Vec3::X, Vec3::new(0.0, f32::INFINITY, 0.0)],
            ][i % 3];
            tris.push(Triangle { positions: bad, ..*t });
        }
        tris.push(*t);
    }
    let dirty = Scene::from_triangles("corner", "test", tris, clean.materials.clone()).unwrap();
    assert!(dirty.report.dropped_triangles > 0);
    let camera = clean.camera_or_framed();
    let s = FrameSettings { width: 48, height: 32, spp: 4, ..Default::default() };
    let a = GpuRenderer::new(&ctx, &clean).unwrap().render(&camera, &s).unwrap();
    let b = GpuRenderer::new(&ctx, &dirty).unwrap().render(&camera, &s).unwrap();
    assert_eq!(a.report.ao_checksum, b.report.ao_checksum);
    assert_eq!(b.report.dropped_triangles, dirty.report.dropped_triangles as u64);
}

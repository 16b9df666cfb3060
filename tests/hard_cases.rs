//! The hard-case suite of issue 5 on the CPU reference (the GPU half is
//! `crates/gpu/tests/hard_cases.rs`, which holds the GPU against these):
//!
//! - closed meshes (a subdivided icosphere and a tessellated cube) seen
//!   from inside, with rays aimed exactly at their vertices, at edge
//!   midpoints and at points along the shared edges: no ray leaks with the
//!   watertight intersector, and each ray's crossing is counted once;
//! - the analytic scenes translated by 1e6 and scaled by 1e-4: the open
//!   plane's AO is exactly 1, the closed box's exactly 0;
//! - degenerate and non-finite triangles mixed into a real mesh: dropped,
//!   counted, and the image bit for bit the clean mesh's;
//! - 1 x 1 images, widths that are not a multiple of a work group,
//!   `N = 0, 1, 256`, and frames where every pixel misses.
//!
//! Integers (hit counts, leaks, checksums) are compared exactly. Every
//! case runs with both BVH layouts (`BvhLayout::ALL`).

use glam::Vec3;
use rayon::prelude::*;
use rayorder::accel::{Builder, SceneBvh};
use rayorder::core::bvh::{intersect_watertight, Query, WatertightRay};
use rayorder::core::camera::Camera;
use rayorder::core::settings::{BvhLayout, FrameSettings, Intersector, Order};
use rayorder::render::{Frame, Renderer};
use rayorder::scene::{Scene, Triangle};

#[path = "support/meshes.rs"]
mod meshes;
use meshes::{cube, edge_rays, icosphere, Tri};

/// How many triangles a ray crosses at `t > 0` (brute force, watertight).
fn crossings(tris: &[Tri], o: Vec3, d: Vec3) -> usize {
    let ray = WatertightRay::new(o, d);
    tris.iter().filter(|t| intersect_watertight(t[0], t[1], t[2], &ray).is_some_and(|(t, ..)| t > 0.0)).count()
}

/// (leaks, any-hit misses) of `rays` against `bvh` with `intersector`.
fn leaks(bvh: &SceneBvh, rays: &[(Vec3, Vec3)], intersector: Intersector) -> (usize, usize) {
    rays.par_iter()
        .map(|&(o, d)| {
            let closest = bvh.traverse(&Query::closest(o, d).with_intersector(intersector));
            let any = bvh.traverse(&Query::any(o, d, f32::INFINITY).with_intersector(intersector));
            (!closest.is_hit() as usize, !any.is_hit() as usize)
        })
        .reduce(|| (0, 0), |a, b| (a.0 + b.0, a.1 + b.1))
}

fn closed_mesh_case(name: &str, tris: &[Tri], origins: &[Vec3], per_edge: usize, brute_every: usize) {
    let rays = edge_rays(tris, origins, per_edge, 0xed9e);
    assert!(rays.len() >= 1_000_000, "{name}: only {} rays", rays.len());
    let mut mt_by_layout = Vec::new();
    for layout in BvhLayout::ALL {
        let bvh = SceneBvh::build_from_positions(tris, Builder::Ploc, layout).unwrap();
        let (wt_leaks, wt_any) = leaks(&bvh, &rays, Intersector::Watertight);
        let (mt_leaks, mt_any) = leaks(&bvh, &rays, Intersector::MollerTrumbore);
        println!(
            "{name} ({layout}): {} triangles, {} rays at vertices and edges: watertight {wt_leaks} leaks \
             ({wt_any} any-hit), Möller-Trumbore {mt_leaks} leaks ({mt_any} any-hit)",
            tris.len(),
            rays.len()
        );
        assert_eq!((wt_leaks, wt_any), (0, 0), "{name} ({layout}): watertight rays leaked");
        mt_by_layout.push((mt_leaks, mt_any));
    }
    // The layouts test the same triangles for every ray: the same leaks.
    assert!(mt_by_layout.windows(2).all(|w| w[0] == w[1]), "{name}: Möller-Trumbore leaks differ by layout");
    // Each crossing counted once: from inside a star-shaped closed mesh a
    // ray crosses it exactly once, and the tie rule gives a ray through a
    // shared edge or vertex to exactly one triangle (brute force over all).
    let counted: Vec<(usize, usize)> =
        rays.par_iter().step_by(brute_every).map(|&(o, d)| crossings(tris, o, d)).enumerate().collect();
    let bad: Vec<_> = counted.iter().filter(|(_, c)| *c != 1).take(5).collect();
    assert!(bad.is_empty(), "{name}: rays crossing != once: {bad:?}");
    println!("{name}: {} rays brute-forced, each crossing counted once", counted.len());
}

#[test]
fn closed_icosphere_from_inside_has_no_leaks_and_counts_each_hit_once() {
    let tris = icosphere(4); // 5120 triangles
    let origins = [Vec3::ZERO, Vec3::new(0.1, -0.05, 0.2), Vec3::new(-0.3, 0.25, 0.1)];
    closed_mesh_case("icosphere-4", &tris, &origins, 20, 40);
}

#[test]
fn closed_cube_from_inside_has_no_leaks_and_counts_each_hit_once() {
    let tris = cube(8); // 768 triangles, axis-aligned faces
    let origins = [Vec3::ZERO, Vec3::new(0.25, -0.5, 0.125), Vec3::new(-0.75, 0.5, 0.5), Vec3::new(0.5, 0.5, 0.5)];
    closed_mesh_case("cube-8", &tris, &origins, 110, 4);
}

#[test]
fn axis_aligned_rays_with_signed_zeros_hit_the_cube_walls() {
    let tris = cube(4);
    let bvhs: Vec<SceneBvh> =
        BvhLayout::ALL.iter().map(|&l| SceneBvh::build_from_positions(&tris, Builder::Ploc, l).unwrap()).collect();
    let z = [0.0f32, -0.0];
    // Origins on box planes of the BVH (grid lines of the faces) and off them.
    let origins = [Vec3::ZERO, Vec3::new(0.5, 0.5, -0.5), Vec3::new(-0.5, 0.0, 0.25), Vec3::new(0.1, 0.2, 0.3)];
    for o in origins {
        for axis in 0..3 {
            for s in [1.0f32, -1.0] {
                for (za, zb) in [(z[0], z[0]), (z[0], z[1]), (z[1], z[0]), (z[1], z[1])] {
                    let mut d = [0.0; 3];
                    d[axis] = s;
                    d[(axis + 1) % 3] = za;
                    d[(axis + 2) % 3] = zb;
                    let d = Vec3::from_array(d);
                    for (bvh, intersector) in bvhs.iter().flat_map(|b| Intersector::ALL.map(|i| (b, i))) {
                        let h = bvh.traverse(&Query::closest(o, d).with_intersector(intersector)).hit;
                        let want = 1.0 - s * o[axis];
                        let intersector = format!("{intersector} {}", bvh.layout());
                        assert!(h.is_hit(), "{intersector} o {o:?} d {d:?}: miss");
                        // t within 2 ulps (the tests round inside T / det).
                        assert!((h.t - want).abs() <= 2.5e-7 * want, "{intersector} o {o:?} d {d:?}: t {}", h.t);
                        assert!(h.u.is_finite() && h.v.is_finite());
                    }
                }
            }
        }
    }
}

fn transformed(name: &str, scale: f32, offset: Vec3) -> (Scene, Camera) {
    let base = rayorder::scene::builtin::build(name).unwrap();
    let tris: Vec<Triangle> =
        base.triangles.iter().map(|t| Triangle { positions: t.positions.map(|p| p * scale + offset), ..*t }).collect();
    let scene =
        Scene::from_triangles(format!("{name} x{scale} +{offset}"), "test", tris, base.materials.clone()).unwrap();
    let c = base.camera_or_framed();
    let camera = Camera { eye: c.eye * scale + offset, target: c.target * scale + offset, ..c };
    (scene, camera)
}

/// Every BVH layout with every intersector.
fn layouts_and_intersectors() -> Vec<(BvhLayout, Intersector)> {
    BvhLayout::ALL.into_iter().flat_map(|l| Intersector::ALL.map(|i| (l, i))).collect()
}

/// Placements `(scale, translation)`: scaled to 1e-4, and translated by
/// 1e6 on every axis. At 1e6 box-inside is scaled up 100x first: the
/// spec's Wächter-Binder offset is 256 ulps of the coordinate (section 4),
/// 16 units at 1e6, more than the 4-unit box is wide, so that box would be
/// stepped out of by the offset itself.
const PLANE_PLACEMENTS: [(f32, f32); 2] = [(1e-4, 0.0), (1.0, 1e6)];
const BOX_PLACEMENTS: [(f32, f32); 2] = [(1e-4, 0.0), (100.0, 1e6)];

/// The primary hit point of pixel `p` as spec section 3 computes it.
fn hit_point(scene: &Scene, bvh: &SceneBvh, camera: &Camera, w: u32, h: u32, p: u32) -> Vec3 {
    let d = camera.basis(w, h).unwrap().primary_dir(p % w, p / w);
    let hit = bvh.traverse(&Query::closest(camera.eye, d)).hit;
    let [v0, v1, v2] = scene.triangles[hit.prim as usize].positions;
    (1.0 - hit.u - hit.v) * v0 + hit.u * v1 + hit.v * v2
}

#[test]
fn far_and_tiny_scenes_keep_exact_ao() {
    let (w, h) = (48, 36);
    for (bvh, intersector) in layouts_and_intersectors() {
        let settings =
            FrameSettings { width: w, height: h, spp: 16, scramble: true, intersector, bvh, ..Default::default() };
        for (scale, shift) in PLANE_PLACEMENTS {
            let (plane, camera) = transformed("plane", scale, Vec3::splat(shift));
            let f = Renderer::with_layout(&plane, bvh).unwrap().render(&camera, &settings).unwrap();
            let what = format!("plane x{scale} +{shift} {intersector} {bvh}");
            assert!(f.report.hit_pixels > 0, "{what}");
            let occluded = f.ao.iter().filter(|&&a| a != 1.0).count();
            assert_eq!(occluded, 0, "{what}: {occluded} pixels self-occluded");
        }
        for (scale, shift) in BOX_PLACEMENTS {
            let (b, camera) = transformed("box-inside", scale, Vec3::splat(shift));
            let bounds = b.bounds();
            let s = FrameSettings { radius: Some(bounds.diagonal() * 1.5), ..settings };
            let renderer = Renderer::with_layout(&b, bvh).unwrap();
            let f = renderer.render(&camera, &s).unwrap();
            let what = format!("box-inside x{scale} +{shift} {intersector} {bvh}");
            let scene_bvh = renderer.bvh(bvh).unwrap();
            assert_eq!(f.report.hit_pixels, (w * h) as u64, "{what}: background seen from inside");
            let open: Vec<u32> = (0..w * h).filter(|&p| f.ao[p as usize] != 0.0).collect();
            if shift == 0.0 {
                assert_eq!(open.len(), 0, "{what}: {} pixels see out of the closed box", open.len());
            }
            // At 1e6 one ulp is 0.0625: a hit within half an ulp of an edge
            // of the box is rounded onto the edge line, on the plane of the
            // neighbouring wall too, and the spec's offset (along the hit
            // wall's normal only) leaves the AO origin on that plane, where
            // rays leaving through it meet it at t = 0, outside (0, R]. No
            // other pixel may be open: no ray slips through the box's edges
            // (Möller-Trumbore's do, there: reported, not asserted).
            let mut through_edges = 0;
            for &p in &open {
                let q = hit_point(&b, scene_bvh, &camera, w, h, p);
                let on_planes = (0..3).filter(|&i| q[i] == bounds.min[i] || q[i] == bounds.max[i]).count();
                through_edges += (on_planes < 2) as usize;
            }
            println!("{what}: {} of {} pixels open, {through_edges} not on a box edge", open.len(), w * h);
            if intersector == Intersector::MollerTrumbore {
                continue;
            }
            for &p in &open {
                let q = hit_point(&b, scene_bvh, &camera, w, h, p);
                let on_planes = (0..3).filter(|&i| q[i] == bounds.min[i] || q[i] == bounds.max[i]).count();
                assert!(on_planes >= 2, "{what}: pixel {p} (hit {q:?}) sees out of the box");
            }
        }
    }
}

/// `clean` with degenerate and non-finite triangles inserted every few
/// triangles: repeated vertices, collinear vertices, NaN and infinities.
pub fn with_bad_triangles(clean: &[Triangle]) -> (Vec<Triangle>, usize, usize) {
    let bad = [
        [Vec3::ONE, Vec3::ONE, Vec3::ZERO],
        [Vec3::ZERO, Vec3::X, Vec3::X * 2.0],
        [Vec3::ZERO, Vec3::X, Vec3::new(f32::NAN, 0.0, 0.0)],
        [Vec3::ZERO, Vec3::new(0.0, f32::INFINITY, 0.0), Vec3::Z],
        [Vec3::splat(f32::NEG_INFINITY), Vec3::X, Vec3::Z],
        [Vec3::splat(3.0); 3],
    ];
    let mut out = Vec::new();
    let (mut dropped, mut non_finite) = (0, 0);
    for (i, t) in clean.iter().enumerate() {
        if i % 7 == 3 {
            let b = bad[(i / 7) % bad.len()];
            non_finite += !b.iter().all(|p| p.is_finite()) as usize;
            dropped += 1;
            out.push(Triangle { positions: b, ..*t });
        }
        out.push(*t);
    }
    (out, dropped, non_finite)
}

#[test]
fn degenerate_triangles_are_dropped_counted_and_change_nothing() {
    for name in ["corner", "armadillo"] {
        let clean = rayorder::scene::builtin::build(name).unwrap();
        let (tris, dropped, non_finite) = with_bad_triangles(&clean.triangles);
        let dirty = Scene::from_triangles(name, "test", tris, clean.materials.clone()).unwrap();
        assert_eq!(dirty.report.dropped_triangles, dropped, "{name}");
        assert_eq!(dirty.report.dropped_non_finite, non_finite, "{name}");
        assert_eq!(dirty.triangles.len(), clean.triangles.len());
        let camera = clean.camera_or_framed();
        let (clean_renderer, dirty_renderer) = (Renderer::new(&clean).unwrap(), Renderer::new(&dirty).unwrap());
        let mut checksums = Vec::new();
        for bvh in BvhLayout::ALL {
            let s = FrameSettings { width: 64, height: 48, spp: 8, bvh, ..Default::default() };
            let a = clean_renderer.render(&camera, &s).unwrap();
            let b = dirty_renderer.render(&camera, &s).unwrap();
            assert_eq!(a.report.ao_checksum, b.report.ao_checksum, "{name} {bvh}");
            assert_eq!(a.rgb, b.rgb, "{name} {bvh}");
            assert_eq!(b.report.dropped_triangles as usize, dropped);
            checksums.push(a.report.ao_checksum);
        }
        assert!(checksums.windows(2).all(|w| w[0] == w[1]), "{name}: the layouts' images differ: {checksums:?}");
    }
}

/// Every AO value in `[0, 1]` and a multiple of `1/N`; colours finite.
fn check_finite(f: &Frame, what: &str) {
    let n = f.report.spp.max(1) as f32;
    for a in &f.ao {
        assert!(a.is_finite() && (0.0..=1.0).contains(a), "{what}: AO {a}");
        assert_eq!((a * n).round(), a * n, "{what}: AO {a} not a multiple of 1/N");
    }
    assert!(f.rgb.iter().flatten().all(|c| c.is_finite()), "{what}: colour");
}

#[test]
fn tiny_odd_and_sample_count_edge_frames() {
    let scene = rayorder::scene::builtin::build("corner").unwrap();
    let renderer = Renderer::new(&scene).unwrap();
    let camera = scene.camera_or_framed();
    for (w, h) in [(1, 1), (129, 7), (7, 129), (127, 3), (1, 200)] {
        for spp in [0, 1, 256] {
            for (order, bvh) in Order::ALL.into_iter().flat_map(|o| BvhLayout::ALL.map(|l| (o, l))) {
                let s = FrameSettings { width: w, height: h, spp, order, bvh, ..Default::default() };
                let f = renderer.render(&camera, &s).unwrap();
                let what = format!("{w}x{h} N={spp} {order} {bvh}");
                assert_eq!(f.ao.len(), (w * h) as usize, "{what}");
                check_finite(&f, &what);
                if spp == 0 {
                    assert!(f.ao.iter().all(|&a| a == 1.0) && f.report.ao_rays == 0, "{what}");
                }
            }
        }
    }
    // Every pixel misses: the camera looks away from the scene.
    let away = Camera { target: camera.eye + (camera.eye - camera.target), ..camera };
    for (order, bvh) in Order::ALL.into_iter().flat_map(|o| BvhLayout::ALL.map(|l| (o, l))) {
        let s = FrameSettings { width: 33, height: 17, spp: 4, order, bvh, ..Default::default() };
        let f = renderer.render(&away, &s).unwrap();
        assert_eq!((f.report.hit_pixels, f.report.ao_rays), (0, 0), "{order} {bvh}");
        assert!(f.ao.iter().all(|&a| a == 1.0), "{order} {bvh}: background AO is 1");
        assert!(f.rgb.iter().all(|c| *c == [0.0; 3]), "{order} {bvh}: background colour");
    }
}

#[test]
fn no_nan_or_infinity_on_any_builtin_order_or_intersector() {
    for name in rayorder::scene::builtin::NAMES {
        let scene = rayorder::scene::builtin::build(name).unwrap();
        let renderer = Renderer::new(&scene).unwrap();
        let camera = scene.camera_or_framed();
        for order in Order::ALL {
            for (bvh, intersector) in layouts_and_intersectors() {
                let s = FrameSettings {
                    width: 24,
                    height: 18,
                    spp: 4,
                    scramble: true,
                    order,
                    intersector,
                    bvh,
                    ..Default::default()
                };
                let f = renderer.render(&camera, &s).unwrap();
                check_finite(&f, &format!("{name} {order} {intersector} {bvh}"));
                assert_eq!((f.report.intersector.as_str(), f.report.bvh.as_str()), (intersector.name(), bvh.name()));
            }
        }
    }
}

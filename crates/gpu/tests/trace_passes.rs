//! The trace passes (`closest_hit.wgsl`, `any_hit.wgsl`) against their CPU
//! twins in `rayorder_core::passes`, on the built-in scenes, on lavapipe in
//! CI. Inputs are seeded; output buffers are filled with noise first.
//!
//! Floats decide the results, and the spec (section 5a) does not fix FMA
//! contraction, so a driver may flip a float tie or a grazing hit: each
//! comparison allows at most 1 mismatch in 100,000 rays (none below
//! 100,000 rays) and states its float tolerances.

use glam::Vec3;
use rayorder_accel::SceneBvh;
use rayorder_core::bvh::{cwbvh_node_hits, cwbvh_octant, CwbvhNode, Query, SlabRay};
use rayorder_core::layout::{AoParams, AoRay, HitPoint, PrimaryHit};
use rayorder_core::passes;
use rayorder_core::sampling::halton_table;
use rayorder_core::settings::{BvhLayout, Intersector};
use rayorder_gpu::context::{test_context, GpuContext};
use rayorder_gpu::kernel::{fill_noise, read_buffer, storage, storage_init, PassTimer};
use rayorder_gpu::passes::trace::{
    AnyHit, AnyHitGrid3d, AnyHitLinear, AnyHitLinearCounted, ClosestHit, ClosestHitBuffers, GpuBvh, Grid3d,
};
use rayorder_scene::Scene;

/// Ray batch sizes around the work group (128), and a large batch.
const SIZES: &[usize] = &[0, 1, 127, 128, 129, 10_000];
const LARGE: usize = 1_000_000;
const SCENES: &[&str] = &["city", "armadillo", "box-inside", "corner"];

/// Mismatches allowed among `n` rays: 1 in 100,000.
fn allowed(n: usize) -> usize {
    n / 100_000
}

/// A seeded xorshift generator.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u32 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 32) as u32
    }
    fn unit(&mut self) -> f32 {
        (self.next() >> 8) as f32 / (1u32 << 24) as f32
    }
    fn dir(&mut self) -> Vec3 {
        loop {
            let v = Vec3::new(self.unit(), self.unit(), self.unit()) * 2.0 - 1.0;
            let l = v.length_squared();
            if l > 1e-4 && l <= 1.0 {
                return v / l.sqrt();
            }
        }
    }
}

/// `n` seeded rays in and around the scene's bounds: random directions,
/// every 16th axis-aligned (with signed zeros, exercising the slab test's
/// infinities), every 7th aimed at a random triangle's centroid (so most
/// rays hit something).
fn random_rays(scene: &Scene, n: usize, seed: u64) -> Vec<AoRay> {
    let b = scene.bounds();
    let ext = b.max - b.min;
    let mut rng = Rng(seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1);
    (0..n)
        .map(|i| {
            let o = b.min - ext * 0.1 + Vec3::new(rng.unit(), rng.unit(), rng.unit()) * ext * 1.2;
            let dir = if i % 16 == 5 {
                let axis = rng.next() % 6;
                let s = if axis >= 3 { -1.0 } else { 1.0 };
                let z = if rng.next() % 2 == 0 { 0.0 } else { -0.0 };
                let mut d = [z; 3];
                d[(axis % 3) as usize] = s;
                Vec3::from_array(d)
            } else if i % 7 == 3 {
                let t = &scene.triangles[rng.next() as usize % scene.triangles.len()];
                let c = (t.positions[0] + t.positions[1] + t.positions[2]) / 3.0;
                (c - o).normalize_or(Vec3::Z)
            } else {
                rng.dir()
            };
            AoRay { origin: o.to_array(), t_max: f32::INFINITY, dir: dir.to_array(), hit: i as u32 }
        })
        .collect()
}

/// A frame of the CPU pipeline: primary rays, closest hit, compaction,
/// hit points and AO rays (`spp` per hit pixel, slot `h * spp + k`,
/// radius `0.1 * diag`), as `rayorder_render` chains the twins.
struct Frame {
    width: u32,
    height: u32,
    spp: u32,
    hit_of_pixel: Vec<u32>,
    hit_count: u32,
    ao_rays: Vec<AoRay>,
}

fn cpu_frame(scene: &Scene, bvh: &SceneBvh, width: u32, height: u32, spp: u32) -> Frame {
    let basis = scene.camera_or_framed().basis(width, height).unwrap();
    let pixels = (width * height) as usize;
    let mut rays = vec![AoRay::default(); pixels];
    passes::primary_rays(&basis, &rayorder_core::tile::TileRect::whole(basis.width, basis.height), &mut rays);
    let mut hits = vec![PrimaryHit::NONE; pixels];
    passes::closest_hit(bvh.view(), &rays, &mut hits);
    let mut hit_of_pixel = vec![0u32; pixels];
    let mut hit_pixels = Vec::new();
    let hit_count = passes::compact_hits(&hits, &mut hit_of_pixel, &mut hit_pixels);
    let surface = rayorder_scene::records::surface_triangles(scene);
    let mut points = vec![HitPoint::default(); hit_count as usize];
    passes::hit_points(&surface, &hits, &rays, &hit_pixels, &mut points);
    let params = AoParams { spp, scramble: 1, radius: 0.1 * scene.bounds().diagonal(), hit_count };
    let mut ao_rays = vec![AoRay::default(); hit_count as usize * spp as usize];
    passes::ao_ray_gen(&params, &halton_table(spp), &points, &mut ao_rays);
    Frame { width, height, spp, hit_of_pixel, hit_count, ao_rays }
}

/// `n` AO rays from `frame` (repeated cyclically past its end), with every
/// 101st given `t_max = 0` (a sample below the surface) and every 997th a
/// negative or NaN `t_max` (an empty interval: occluded, as the twin says).
fn ao_batch(frame: &Frame, n: usize) -> Vec<AoRay> {
    (0..n)
        .map(|i| {
            let mut r = frame.ao_rays[i % frame.ao_rays.len()];
            if i % 101 == 50 {
                r.t_max = 0.0;
            } else if i % 997 == 3 {
                r.t_max = if i % 2 == 0 { -1.0 } else { f32::NAN };
            }
            r
        })
        .collect()
}

struct Setup {
    scene: Scene,
    bvh: SceneBvh,
    gpu_bvh: GpuBvh,
}

fn setup(ctx: &GpuContext, name: &str, layout: BvhLayout) -> Setup {
    let scene = rayorder_scene::builtin::build(name).unwrap();
    let bvh = SceneBvh::build(&scene, layout).unwrap();
    let gpu_bvh = GpuBvh::upload(ctx, &bvh).unwrap();
    Setup { scene, bvh, gpu_bvh }
}

fn gpu_closest(
    ctx: &GpuContext,
    pass: &ClosestHit,
    bvh: &GpuBvh,
    rays: &[AoRay],
    seed: u32,
    wt: Intersector,
) -> Vec<PrimaryHit> {
    let ray_buf = storage_init(ctx, "rays", rays);
    let hits = storage(ctx, "hits", (rays.len() * std::mem::size_of::<PrimaryHit>()) as u64);
    fill_noise(ctx, &hits, seed);
    let mut timer = PassTimer::new(ctx);
    let (nodes, tris) = (bvh.nodes(), bvh.triangles());
    pass.record(
        ctx,
        &mut timer,
        ClosestHitBuffers { bvh_nodes: nodes, bvh_tris: tris, rays: &ray_buf, hits: &hits },
        rays.len() as u32,
        wt,
    )
    .unwrap();
    let times = timer.finish().unwrap();
    assert_eq!(times[0].0, "closest_hit");
    read_buffer(ctx, &hits, rays.len()).unwrap()
}

fn gpu_any_linear(
    ctx: &GpuContext,
    pass: &AnyHit,
    bvh: &GpuBvh,
    rays: &[AoRay],
    seed: u32,
    wt: Intersector,
) -> Vec<u32> {
    let ray_buf = storage_init(ctx, "rays", rays);
    let occluded = storage(ctx, "occluded", (rays.len() * 4) as u64);
    fill_noise(ctx, &occluded, seed);
    let mut timer = PassTimer::new(ctx);
    pass.record_linear(
        ctx,
        &mut timer,
        AnyHitLinear { bvh_nodes: bvh.nodes(), bvh_tris: bvh.triangles(), rays: &ray_buf, occluded: &occluded },
        rays.len() as u32,
        wt,
    )
    .unwrap();
    let times = timer.finish().unwrap();
    assert_eq!(times[0].0, "any_hit");
    read_buffer(ctx, &occluded, rays.len()).unwrap()
}

fn rel(a: f32, b: f32) -> f32 {
    if a == b {
        0.0
    } else {
        (a - b).abs() / a.abs().max(b.abs())
    }
}

/// Compares GPU and CPU closest hits; returns (mismatched prims, bit-identical records).
fn check_closest(what: &str, gpu: &[PrimaryHit], cpu: &[PrimaryHit]) -> (usize, usize) {
    assert_eq!(gpu.len(), cpu.len());
    let mut mismatches = 0;
    let mut identical = 0;
    for (i, (g, c)) in gpu.iter().zip(cpu).enumerate() {
        if bytemuck::bytes_of(g) == bytemuck::bytes_of(c) {
            identical += 1;
            continue;
        }
        if g.prim != c.prim {
            mismatches += 1;
            // A float tie: both hit, at the same distance.
            assert!(g.is_hit() && c.is_hit(), "{what} ray {i}: GPU {g:?} vs CPU {c:?}");
            assert!(rel(g.t, c.t) <= 1e-5, "{what} ray {i}: tie with different t: GPU {g:?} vs CPU {c:?}");
            continue;
        }
        if !c.is_hit() {
            assert_eq!(bytemuck::bytes_of(g), bytemuck::bytes_of(c), "{what} ray {i}: miss record differs");
            continue;
        }
        assert!(rel(g.t, c.t) <= 1e-5, "{what} ray {i}: t differs: GPU {g:?} vs CPU {c:?}");
        assert!((g.u - c.u).abs() <= 1e-5 && (g.v - c.v).abs() <= 1e-5, "{what} ray {i}: GPU {g:?} vs CPU {c:?}");
    }
    assert!(mismatches <= allowed(gpu.len()), "{what}: {mismatches} of {} prims differ", gpu.len());
    (mismatches, identical)
}

fn count_diff(gpu: &[u32], cpu: &[u32]) -> usize {
    assert_eq!(gpu.len(), cpu.len());
    gpu.iter().zip(cpu).filter(|(g, c)| g != c).count()
}

#[test]
fn closest_hit_matches_the_cpu_twin() {
    let Some(ctx) = test_context() else { return };
    for layout in BvhLayout::ALL {
        let pass = ClosestHit::new(&ctx, layout).unwrap();
        for wt in Intersector::ALL {
            for (si, &name) in SCENES.iter().enumerate() {
                let s = setup(&ctx, name, layout);
                let name = &format!("{name} {layout} {wt}");
                let mut hit_total = 0;
                for (ni, &n) in SIZES.iter().enumerate() {
                    let rays = random_rays(&s.scene, n, (si * 100 + ni) as u64 + 1);
                    let gpu = gpu_closest(&ctx, &pass, &s.gpu_bvh, &rays, n as u32 + 7, wt);
                    let mut cpu = vec![PrimaryHit::NONE; n];
                    passes::closest_hit_with(s.bvh.view(), &rays, &mut cpu, wt);
                    let (mismatches, identical) = check_closest(&format!("{name} random {n}"), &gpu, &cpu);
                    hit_total += cpu.iter().filter(|h| h.is_hit()).count();
                    println!("{name}: {n} random rays: {identical} bit-identical, {mismatches} prim mismatches");
                }
                assert!(hit_total > 0, "{name}: the random rays hit nothing; the test is vacuous");
                // Real primary rays: a 97 x 61 image (not a multiple of the work group).
                let basis = s.scene.camera_or_framed().basis(97, 61).unwrap();
                let mut rays = vec![AoRay::default(); 97 * 61];
                passes::primary_rays(
                    &basis,
                    &rayorder_core::tile::TileRect::whole(basis.width, basis.height),
                    &mut rays,
                );
                let gpu = gpu_closest(&ctx, &pass, &s.gpu_bvh, &rays, 99, wt);
                let mut cpu = vec![PrimaryHit::NONE; rays.len()];
                passes::closest_hit_with(s.bvh.view(), &rays, &mut cpu, wt);
                check_closest(&format!("{name} primary"), &gpu, &cpu);
            }
        }
    }
}

/// The most node groups the CWBVH traversal of `rays` (every entered
/// node, no hits: an upper bound) stacks: the twin's group logic with an
/// explicit stack, for the deep-tree test to show that it is not vacuous.
fn cwbvh_max_stack(nodes: &[CwbvhNode], rays: &[AoRay]) -> usize {
    let mut deepest = 0;
    for r in rays {
        let ray = SlabRay::new(r.origin(), r.dir());
        let octant = cwbvh_octant(&ray);
        let (mut stack, mut group) = (Vec::new(), [0u32, 0x8000_0000]);
        loop {
            let bit = 31 - group[1].leading_zeros();
            let hits_imask = group[1];
            group[1] &= !(1u32 << bit);
            if group[1] & 0xff00_0000 != 0 {
                stack.push(group);
                deepest = deepest.max(stack.len());
            }
            let below = (hits_imask & !(u32::MAX << ((bit - 24) ^ octant))).count_ones();
            let node = &nodes[(group[0] + below) as usize];
            let mask = cwbvh_node_hits(node, &ray, octant, f32::INFINITY);
            group = [node.child_base, (mask & 0xff00_0000) | node.imask as u32];
            if group[1] & 0xff00_0000 == 0 {
                match stack.pop() {
                    Some(g) => group = g,
                    None => break,
                }
            }
        }
    }
    deepest
}

/// A deep chain: `clusters` clusters of 4 triangles across the x axis at
/// distances growing 1.7x each from 1e-9 (so the intersectors' products,
/// area times distance, stay finite and normal up to the last, about 1e-9 x
/// 1.7^clusters), cluster `covered` also covered across its whole box by two
/// triangles, and a backstop triangle past the last. Returns the corners,
/// the cover's triangle indices, and rays in threes: along the axis from
/// the near end (the first cluster's hit) and from the far end (the
/// backstop's), and grazing: through every cluster's box where y and z are
/// 0.9 of its half-size, beside its triangles, to the covered cluster. On
/// its way down the tree a grazing ray stacks the far clusters at nearly
/// every level, so its hit comes off the bottom of the stack.
fn deep_chain(clusters: usize, covered: usize) -> (Vec<[Vec3; 3]>, Vec<u32>, Vec<AoRay>) {
    let (mut corners, mut cover) = (Vec::new(), Vec::new());
    let mut x = 1e-9f32;
    for k in 0..clusters {
        let s = x * 0.01;
        for j in 0..4 {
            let xj = x + s * j as f32 / 4.0;
            corners.push([Vec3::new(xj, -s, -s), Vec3::new(xj, s, -s), Vec3::new(xj + s * 0.1, 0.0, s)]);
        }
        if k == covered {
            let xc = x + s * 0.5;
            let [a, b, c, d] = [(-s, -s), (s, -s), (s, s), (-s, s)].map(|(y, z)| Vec3::new(xc, y, z));
            cover.extend([corners.len() as u32, corners.len() as u32 + 1]);
            corners.extend([[a, b, c], [a, c, d]]);
        }
        x *= 1.7;
    }
    corners.push([Vec3::new(x, -0.1 * x, -0.1 * x), Vec3::new(x, 0.1 * x, -0.1 * x), Vec3::new(x, 0.0, 0.1 * x)]);
    let mut rng = Rng(91);
    let rays = (0..4096u32)
        .map(|i| {
            let jitter = |rng: &mut Rng| Vec3::new(0.0, rng.unit() - 0.5, rng.unit() - 0.5) * 1e-4;
            let (origin, dir) = match i % 3 {
                0 => (Vec3::new(0.5e-9, 0.0, 0.0), Vec3::X),
                1 => (Vec3::new(2.0 * x, 0.0, 0.0), -Vec3::X),
                _ => (Vec3::new(0.5e-9, 0.0045e-9, 0.0045e-9), Vec3::new(1.0, 0.009, 0.009)),
            };
            let dir = (dir.normalize() + jitter(&mut rng)).normalize();
            AoRay { origin: origin.to_array(), t_max: f32::INFINITY, dir: dir.to_array(), hit: i }
        })
        .collect();
    (corners, cover, rays)
}

/// Deep trees (`deep_chain`): 85 clusters give a CWBVH 18 deep whose
/// grazing rays stack 17 groups, their hit among the oldest (a CWBVH
/// traversal that kept 8 registers without a spill fails here); 30 give a
/// BVH2 30 deep (at 85 its builder falls back to the median split). The
/// GPU gives the twin's hits and flags, both intersectors.
#[test]
fn deep_trees_match_the_cpu_twin() {
    let Some(ctx) = test_context() else { return };
    for (layout, clusters, covered, min_depth) in [(BvhLayout::Cwbvh, 85, 70, 18), (BvhLayout::Bvh2, 30, 15, 30)] {
        let (corners, cover, rays) = deep_chain(clusters, covered);
        let bvh = SceneBvh::build_from_positions(&corners, rayorder_accel::Builder::Ploc, layout).unwrap();
        let depth = bvh.stats().max_depth;
        assert!(depth >= min_depth, "{layout}: only {depth} deep; the test is vacuous");
        if let SceneBvh::Cwbvh(c) = &bvh {
            let grazing: Vec<AoRay> = rays.iter().skip(2).step_by(3).copied().collect();
            let stacked = cwbvh_max_stack(c.nodes(), &grazing);
            assert!(stacked >= 16, "the rays stack only {stacked} groups (depth {depth}); the test is vacuous");
            println!("the grazing rays stack up to {stacked} groups");
        }
        let gpu_bvh = GpuBvh::upload(&ctx, &bvh).unwrap();
        let (closest, any) = (ClosestHit::new(&ctx, layout).unwrap(), AnyHit::new(&ctx, layout).unwrap());
        for wt in Intersector::ALL {
            let what = format!("deep chain {layout} {wt} (depth {depth})");
            let gpu = gpu_closest(&ctx, &closest, &gpu_bvh, &rays, 13, wt);
            let mut cpu = vec![PrimaryHit::NONE; rays.len()];
            passes::closest_hit_with(bvh.view(), &rays, &mut cpu, wt);
            let (mismatches, identical) = check_closest(&what, &gpu, &cpu);
            let hits = cpu.iter().filter(|h| h.is_hit()).count();
            let covered = cpu.iter().skip(2).step_by(3).filter(|h| cover.contains(&h.prim)).count();
            let grazing = rays.len().div_ceil(3) - 1;
            assert!(hits == rays.len() && covered == grazing, "{what}: {hits} hits, {covered} covered");
            let gpu = gpu_any_linear(&ctx, &any, &gpu_bvh, &rays, 17, wt);
            let mut flags = vec![0u32; rays.len()];
            passes::any_hit_with(bvh.view(), &rays, &mut flags, wt);
            assert_eq!(count_diff(&gpu, &flags), 0, "{what}: any-hit flags differ");
            println!("{what}: {hits} hits, {identical} of {} bit-identical, {mismatches} prims differ", rays.len());
        }
    }
}

#[test]
fn closest_hit_large_batch() {
    let Some(ctx) = test_context() else { return };
    for layout in BvhLayout::ALL {
        let pass = ClosestHit::new(&ctx, layout).unwrap();
        let s = setup(&ctx, "city", layout);
        let rays = random_rays(&s.scene, LARGE, 4242);
        let gpu = gpu_closest(&ctx, &pass, &s.gpu_bvh, &rays, 5, Intersector::default());
        let mut cpu = vec![PrimaryHit::NONE; LARGE];
        passes::closest_hit(s.bvh.view(), &rays, &mut cpu);
        let (mismatches, identical) = check_closest("city random 1M", &gpu, &cpu);
        println!("city {layout}: {LARGE} random rays: {identical} bit-identical, {mismatches} prim mismatches");
    }
}

#[test]
fn any_hit_matches_the_cpu_twin() {
    let Some(ctx) = test_context() else { return };
    for layout in BvhLayout::ALL {
        let pass = AnyHit::new(&ctx, layout).unwrap();
        for wt in Intersector::ALL {
            for &name in SCENES {
                let s = setup(&ctx, name, layout);
                let name = &format!("{name} {layout} {wt}");
                let frame = cpu_frame(&s.scene, &s.bvh, 64, 48, 8);
                assert!(frame.hit_count > 0, "{name}: no hit pixels");
                for &n in SIZES {
                    let rays = ao_batch(&frame, n);
                    let gpu = gpu_any_linear(&ctx, &pass, &s.gpu_bvh, &rays, n as u32 + 3, wt);
                    let mut cpu = vec![0u32; n];
                    passes::any_hit_with(s.bvh.view(), &rays, &mut cpu, wt);
                    let diff = count_diff(&gpu, &cpu);
                    assert!(gpu.iter().all(|&o| o <= 1), "{name} {n}: flags must be 0 or 1");
                    for (i, r) in rays.iter().enumerate() {
                        if !r.is_cast() {
                            assert_eq!(gpu[i], 1, "{name} {n}: ray {i} with t_max {} must be occluded", r.t_max);
                        }
                    }
                    assert!(diff <= allowed(n), "{name} {n} AO rays: {diff} flags differ");
                    let occ = cpu.iter().filter(|&&o| o == 1).count();
                    println!("{name}: {n} AO rays, {occ} occluded, {diff} differ");
                }
                // Random rays with a random finite t_max, for the (0, t_max] end.
                let diag = s.scene.bounds().diagonal();
                let mut rng = Rng(77);
                let mut rays = random_rays(&s.scene, 10_000, 31);
                for r in &mut rays {
                    r.t_max = rng.unit() * diag;
                }
                let gpu = gpu_any_linear(&ctx, &pass, &s.gpu_bvh, &rays, 1, wt);
                let mut cpu = vec![0u32; rays.len()];
                passes::any_hit_with(s.bvh.view(), &rays, &mut cpu, wt);
                assert!(count_diff(&gpu, &cpu) <= allowed(rays.len()), "{name}: random any-hit rays differ");
            }
        }
    }
}

#[test]
fn any_hit_large_batch() {
    let Some(ctx) = test_context() else { return };
    for layout in BvhLayout::ALL {
        let pass = AnyHit::new(&ctx, layout).unwrap();
        let s = setup(&ctx, "city", layout);
        let frame = cpu_frame(&s.scene, &s.bvh, 320, 240, 16);
        let rays = ao_batch(&frame, LARGE);
        let gpu = gpu_any_linear(&ctx, &pass, &s.gpu_bvh, &rays, 9, Intersector::default());
        let mut cpu = vec![0u32; LARGE];
        passes::any_hit(s.bvh.view(), &rays, &mut cpu);
        let diff = count_diff(&gpu, &cpu);
        println!("city {layout}: {LARGE} AO rays, {diff} flags differ");
        assert!(diff <= allowed(LARGE), "{diff} of {LARGE} flags differ");
    }
}

/// A batch of exactly one storage binding of rays (`max_binding_bytes / 32`,
/// 4,194,304 on lavapipe), the most one dispatch may trace: flags equal
/// the CPU twin's, for both layouts.
#[test]
fn any_hit_at_the_binding_limit() {
    let Some(ctx) = test_context() else { return };
    let n = (ctx.max_binding_bytes() / std::mem::size_of::<AoRay>() as u64).min(1 << 23) as usize;
    for layout in BvhLayout::ALL {
        let pass = AnyHit::new(&ctx, layout).unwrap();
        let s = setup(&ctx, "forest", layout);
        let frame = cpu_frame(&s.scene, &s.bvh, 160, 120, 16);
        let rays = ao_batch(&frame, n);
        let gpu = gpu_any_linear(&ctx, &pass, &s.gpu_bvh, &rays, 21, Intersector::default());
        let mut cpu = vec![0u32; n];
        passes::any_hit(s.bvh.view(), &rays, &mut cpu);
        let diff = count_diff(&gpu, &cpu);
        println!("forest {layout}: {n} AO rays at the binding limit, {diff} flags differ");
        assert!(diff <= allowed(n), "{layout}: {diff} of {n} flags differ");
    }
}

/// `linear_counted` writes the same flags as `linear`, and the node visits
/// of `rayorder_core::bvh::traverse` (a counted any-hit `Query`).
#[test]
fn any_hit_counted_matches_any_hit_counted() {
    let Some(ctx) = test_context() else { return };
    for layout in BvhLayout::ALL {
        let pass = AnyHit::new(&ctx, layout).unwrap();
        for &name in &["city", "armadillo"] {
            let s = setup(&ctx, name, layout);
            let name = &format!("{name} {layout}");
            let frame = cpu_frame(&s.scene, &s.bvh, 64, 48, 8);
            let rays = ao_batch(&frame, 10_000);
            let n = rays.len();
            let linear = gpu_any_linear(&ctx, &pass, &s.gpu_bvh, &rays, 4, Intersector::default());
            let ray_buf = storage_init(&ctx, "rays", &rays);
            let occluded = storage(&ctx, "occluded", (n * 4) as u64);
            let visits = storage(&ctx, "visits", (n * 4) as u64);
            fill_noise(&ctx, &occluded, 1);
            fill_noise(&ctx, &visits, 2);
            let mut timer = PassTimer::new(&ctx);
            pass.record_linear_counted(
                &ctx,
                &mut timer,
                AnyHitLinearCounted {
                    bvh_nodes: s.gpu_bvh.nodes(),
                    bvh_tris: s.gpu_bvh.triangles(),
                    rays: &ray_buf,
                    occluded: &occluded,
                    node_visits: &visits,
                },
                n as u32,
                Intersector::default(),
            )
            .unwrap();
            timer.finish().unwrap();
            let occ: Vec<u32> = read_buffer(&ctx, &occluded, n).unwrap();
            let vis: Vec<u32> = read_buffer(&ctx, &visits, n).unwrap();
            assert_eq!(occ, linear, "{name}: linear_counted and linear flags differ");
            let cpu: Vec<u32> = rays
                .iter()
                .map(|r| {
                    if r.t_max > 0.0 {
                        s.bvh.traverse(&Query::any(r.origin(), r.dir(), r.t_max).counted()).counts.node_visits
                    } else {
                        0
                    }
                })
                .collect();
            let diff = count_diff(&vis, &cpu);
            println!(
                "{name}: node visits differ for {diff} of {n} rays; total {}",
                vis.iter().map(|&v| v as u64).sum::<u64>()
            );
            assert!(diff <= allowed(n), "{name}: node visits differ for {diff} of {n} rays");
        }
    }
}

/// `grid_3d` (static-3d) writes, slot for slot, what `linear` writes for
/// the same batch, and both match the CPU twin.
#[test]
fn grid_3d_matches_linear() {
    let Some(ctx) = test_context() else { return };
    for layout in BvhLayout::ALL {
        let pass = AnyHit::new(&ctx, layout).unwrap();
        for &name in &["city", "box-inside", "corner"] {
            let s = setup(&ctx, name, layout);
            let name = &format!("{name} {layout}");
            // An image that is not a multiple of the 8 x 16 work group.
            let frame = cpu_frame(&s.scene, &s.bvh, 61, 37, 8);
            let (hc, spp) = (frame.hit_count as usize, frame.spp as usize);
            let map = storage_init(&ctx, "hit_of_pixel", &frame.hit_of_pixel);
            for (k0, k_count) in [(0usize, 5usize), (5, 3), (0, 8), (7, 1)] {
                // The batch, k-major: slot k_local * hit_count + h holds sample k0 + k_local of hit h.
                let mut batch = vec![AoRay::default(); k_count * hc];
                for kl in 0..k_count {
                    for h in 0..hc {
                        batch[kl * hc + h] = frame.ao_rays[h * spp + k0 + kl];
                    }
                }
                for (i, r) in batch.iter_mut().enumerate() {
                    if i % 89 == 11 {
                        r.t_max = 0.0;
                    }
                }
                let ray_buf = storage_init(&ctx, "rays", &batch);
                let occluded = storage(&ctx, "occluded", (batch.len() * 4) as u64);
                fill_noise(&ctx, &occluded, k0 as u32 * 10 + k_count as u32);
                let mut timer = PassTimer::new(&ctx);
                pass.record_grid_3d(
                    &ctx,
                    &mut timer,
                    AnyHitGrid3d {
                        bvh_nodes: s.gpu_bvh.nodes(),
                        bvh_tris: s.gpu_bvh.triangles(),
                        rays: &ray_buf,
                        occluded: &occluded,
                        hit_of_pixel: &map,
                    },
                    Grid3d {
                        width: frame.width,
                        height: frame.height,
                        hit_count: frame.hit_count,
                        k0: k0 as u32,
                        k_count: k_count as u32,
                    },
                    Intersector::default(),
                )
                .unwrap();
                let times = timer.finish().unwrap();
                assert_eq!(times[0].0, "any_hit");
                let grid: Vec<u32> = read_buffer(&ctx, &occluded, batch.len()).unwrap();
                let linear = gpu_any_linear(&ctx, &pass, &s.gpu_bvh, &batch, 3, Intersector::default());
                assert_eq!(grid, linear, "{name} k0 {k0} k_count {k_count}: grid_3d and linear differ");
                let mut cpu = vec![0u32; batch.len()];
                passes::any_hit(s.bvh.view(), &batch, &mut cpu);
                let diff = count_diff(&grid, &cpu);
                assert!(diff <= allowed(batch.len()), "{name}: {diff} flags differ from the CPU twin");
            }
        }
    }
}

/// The 1-D work-group size override gives the same flags at every size of
/// the paper's Figure 3 sweep.
#[test]
fn any_hit_workgroup_sizes_agree() {
    let Some(ctx) = test_context() else { return };
    for layout in BvhLayout::ALL {
        let wt = Intersector::default();
        let s = setup(&ctx, "armadillo", layout);
        let frame = cpu_frame(&s.scene, &s.bvh, 48, 32, 4);
        let rays = ao_batch(&frame, 5_000);
        let reference = gpu_any_linear(&ctx, &AnyHit::new(&ctx, layout).unwrap(), &s.gpu_bvh, &rays, 1, wt);
        // 512 only where the device allows it (not under RAYORDER_LIMITS=webgpu).
        let max = ctx.limits.max_compute_invocations_per_workgroup;
        for size in [32, 64, 256, 512].into_iter().filter(|&s| s <= max) {
            let pass = AnyHit::with_workgroup_size(&ctx, size, layout).unwrap();
            assert_eq!(pass.workgroup_size(), size);
            assert_eq!(
                gpu_any_linear(&ctx, &pass, &s.gpu_bvh, &rays, size, wt),
                reference,
                "{layout} work-group size {size}"
            );
        }
        assert!(AnyHit::with_workgroup_size(&ctx, 0, layout).is_err());
        assert!(AnyHit::with_workgroup_size(&ctx, 1 << 20, layout).is_err());
    }
}

/// Undersized buffers are an error, not a dispatch.
#[test]
fn undersized_buffers_are_rejected() {
    let Some(ctx) = test_context() else { return };
    let s = setup(&ctx, "corner", BvhLayout::Bvh2);
    let rays = storage(&ctx, "rays", 32 * 10);
    let out = storage(&ctx, "out", 16 * 10);
    let mut timer = PassTimer::new(&ctx);
    let closest = ClosestHit::new(&ctx, BvhLayout::Bvh2).unwrap();
    let (nodes, tris, wt) = (s.gpu_bvh.nodes(), s.gpu_bvh.triangles(), Intersector::default());
    assert!(closest
        .record(
            &ctx,
            &mut timer,
            ClosestHitBuffers { bvh_nodes: nodes, bvh_tris: tris, rays: &rays, hits: &out },
            11,
            wt
        )
        .is_err());
    let any = AnyHit::new(&ctx, BvhLayout::Bvh2).unwrap();
    assert!(any
        .record_linear(
            &ctx,
            &mut timer,
            AnyHitLinear { bvh_nodes: nodes, bvh_tris: tris, rays: &rays, occluded: &out },
            41,
            wt
        )
        .is_err());
    timer.finish().unwrap();
    assert_eq!(s.gpu_bvh.node_count(), s.bvh.view().node_count());
    assert_eq!(s.gpu_bvh.triangle_count(), s.bvh.triangles().len());
}

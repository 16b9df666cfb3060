//! The frame passes of `rayorder_gpu::passes::frame` against their CPU
//! twins in `rayorder_core::passes`, on lavapipe in CI. Inputs are seeded;
//! output buffers are filled with noise before each pass, so that no pass
//! relies on zeroed memory. Integer outputs must be equal; float outputs
//! are held to the tolerances stated at each comparison.

use bytemuck::Pod;
use glam::Vec3;
use rayorder_core::layout::{AoParams, AoRay, HitPoint, PrimaryHit, SurfaceTriangle};
use rayorder_core::passes;
use rayorder_core::sampling::halton_table;
use rayorder_gpu::context::{test_context, GpuContext};
use rayorder_gpu::kernel::{fill_noise, read_buffer, storage, storage_init, PassTimer};
use rayorder_gpu::passes::frame::{
    AoAccumulate, AoAccumulateBuffers, AoRayGen, AoRayGenBuffers, CompactHits, CompactHitsFlags, CompactHitsScatter,
    GatherRays, GatherRaysBuffers, HitPoints, HitPointsBuffers, Shade, ShadeBuffers, ShadeInputs,
};
use rayorder_gpu::passes::scan::{ExclusiveScan, ScanBuffers};

/// Item counts around the work group (256), and a large one.
const SIZES: &[usize] = &[0, 1, 255, 256, 257, (1 << 20) + 3];

/// A small seeded generator (splitmix64).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    fn u32(&mut self) -> u32 {
        (self.next() >> 32) as u32
    }
    fn below(&mut self, n: u32) -> u32 {
        (((self.next() >> 32) * n as u64) >> 32) as u32
    }
    fn f32(&mut self) -> f32 {
        (self.next() >> 40) as f32 / (1u64 << 24) as f32
    }
    fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.f32()
    }
    fn unit(&mut self) -> Vec3 {
        loop {
            let v = Vec3::new(self.range(-1.0, 1.0), self.range(-1.0, 1.0), self.range(-1.0, 1.0));
            let l = v.length();
            if l > 0.1 && l <= 1.0 {
                return v / l;
            }
        }
    }
}

fn bytes<T>(n: usize) -> u64 {
    (n * std::mem::size_of::<T>()) as u64
}

/// A buffer holding `data`, padded to at least one item (a binding of an
/// array of `T` must hold one).
fn init<T: Pod + Default>(ctx: &GpuContext, label: &str, data: &[T]) -> wgpu::Buffer {
    if data.is_empty() {
        storage_init(ctx, label, &[T::default()])
    } else {
        storage_init(ctx, label, data)
    }
}

/// An output buffer of `n` items of `T` (at least one), filled with noise.
fn noisy<T>(ctx: &GpuContext, label: &str, n: usize, seed: u32) -> wgpu::Buffer {
    let b = storage(ctx, label, bytes::<T>(n.max(1)));
    fill_noise(ctx, &b, seed);
    b
}

/// `|a - b| <= tol * max(1, |b|)` per component.
fn close(a: [f32; 3], b: [f32; 3], tol: f32) -> bool {
    a.iter().zip(&b).all(|(x, y)| (x - y).abs() <= tol * y.abs().max(1.0))
}

fn ulps(a: f32, b: f32) -> u32 {
    (a.to_bits() as i32).wrapping_sub(b.to_bits() as i32).unsigned_abs()
}

fn random_hits(rng: &mut Rng, n: usize) -> Vec<PrimaryHit> {
    (0..n)
        .map(|_| {
            if rng.below(3) == 0 {
                PrimaryHit::NONE
            } else {
                PrimaryHit { t: rng.f32(), u: rng.f32(), v: rng.f32(), prim: rng.below(1000) }
            }
        })
        .collect()
}

#[test]
fn compact_hits_matches_the_cpu_twin() {
    let Some(ctx) = test_context() else { return };
    let pass = CompactHits::new(&ctx).unwrap();
    let scan = ExclusiveScan::new(&ctx).unwrap();
    let mut rng = Rng(1);
    for &n in SIZES {
        let hits = random_hits(&mut rng, n);
        let hits_buf = init(&ctx, "hits", &hits);
        let flags = noisy::<u32>(&ctx, "flags", n, 1);
        let total = noisy::<u32>(&ctx, "total", 1, 2);
        let hit_pixels = noisy::<u32>(&ctx, "hit_pixels", n, 3);
        let hit_of_pixel = noisy::<u32>(&ctx, "hit_of_pixel", n, 4);
        let mut timer = PassTimer::new(&ctx);
        pass.record_flags(&ctx, &mut timer, CompactHitsFlags { hits: &hits_buf, flags: &flags }, n as u32);
        scan.record(&ctx, &mut timer, ScanBuffers { input: &flags, output: &flags, total: &total }, n as u32);
        pass.record_scatter(
            &ctx,
            &mut timer,
            CompactHitsScatter {
                hits: &hits_buf,
                offsets: &flags,
                hit_pixels: &hit_pixels,
                hit_of_pixel: &hit_of_pixel,
            },
            n as u32,
        );
        timer.finish().unwrap();

        let mut cpu_map = vec![0u32; n];
        let mut cpu_list = Vec::new();
        let count = passes::compact_hits(&hits, &mut cpu_map, &mut cpu_list);
        let gpu_total: Vec<u32> = read_buffer(&ctx, &total, 1).unwrap();
        assert_eq!(gpu_total[0], count, "n={n}: hit count");
        let gpu_list: Vec<u32> = read_buffer(&ctx, &hit_pixels, count as usize).unwrap();
        let gpu_map: Vec<u32> = read_buffer(&ctx, &hit_of_pixel, n).unwrap();
        assert_eq!(gpu_list, cpu_list, "n={n}: hit pixel list");
        assert_eq!(gpu_map, cpu_map, "n={n}: hit map");
    }
}

/// Triangles with and without normals, random corners (some far from the
/// origin), some with zero corner normals (the `ng` fallback).
fn random_surface(rng: &mut Rng, n: usize) -> Vec<SurfaceTriangle> {
    (0..n)
        .map(|i| {
            let c = Vec3::new(rng.range(-50.0, 50.0), rng.range(-50.0, 50.0), rng.range(-50.0, 50.0));
            let v = |rng: &mut Rng| (c + rng.unit() * rng.range(0.1, 3.0)).to_array();
            let (n0, n1, n2) = (rng.unit(), rng.unit(), rng.unit());
            let (n0, n1, n2) = if i % 7 == 0 { (n0 * 0.0, n1 * 0.0, n2 * 0.0) } else { (n0, n1, n2) };
            SurfaceTriangle {
                v0: v(rng),
                material: rng.below(5),
                v1: v(rng),
                has_normals: (i % 3 != 0) as u32,
                v2: v(rng),
                n0: n0.to_array(),
                n1: n1.to_array(),
                n2: n2.to_array(),
                ..Default::default()
            }
        })
        .collect()
}

#[test]
fn hit_points_match_the_cpu_twin() {
    let Some(ctx) = test_context() else { return };
    let pass = HitPoints::new(&ctx).unwrap();
    let mut rng = Rng(2);
    let surface = random_surface(&mut rng, 999);
    let surface_buf = init(&ctx, "surface", &surface);
    for &count in SIZES {
        // Twice as many pixels as hits; the hit pixels a random sorted subset.
        let pixels = 2 * count + 1;
        let mut hit_pixels: Vec<u32> = (0..pixels as u32).filter(|p| p % 2 == 1).collect();
        hit_pixels.truncate(count);
        let mut hits = vec![PrimaryHit::NONE; pixels];
        let mut rays = vec![AoRay::default(); pixels];
        for p in 0..pixels {
            let (u, v) = (rng.f32(), rng.f32());
            let (u, v) = if u + v > 1.0 { (1.0 - u, 1.0 - v) } else { (u, v) };
            let i = if p % 5 == 0 { 7 * rng.below(100) } else { rng.below(surface.len() as u32) };
            hits[p] = PrimaryHit { t: 1.0, u, v, prim: i };
            rays[p] = AoRay { origin: [0.0; 3], t_max: f32::INFINITY, dir: rng.unit().to_array(), hit: p as u32 };
        }
        let points = noisy::<HitPoint>(&ctx, "points", count, 5);
        let mut timer = PassTimer::new(&ctx);
        pass.record(
            &ctx,
            &mut timer,
            HitPointsBuffers {
                surface: &surface_buf,
                primary_hits: &init(&ctx, "hits", &hits),
                primary_rays: &init(&ctx, "rays", &rays),
                hit_pixels: &init(&ctx, "hit_pixels", &hit_pixels),
                points: &points,
            },
            count as u32,
        );
        timer.finish().unwrap();
        let gpu: Vec<HitPoint> = read_buffer(&ctx, &points, count).unwrap();
        let mut cpu = vec![HitPoint::default(); count];
        passes::hit_points(&surface, &hits, &rays, &hit_pixels, &mut cpu);
        let mut flips = 0;
        for (i, (g, c)) in gpu.iter().zip(&cpu).enumerate() {
            assert_eq!((g.pixel, g.material), (c.pixel, c.material), "count={count} point {i}");
            // P = w v0 + u v1 + v v2 may be contracted into FMAs: 1e-6 relative.
            assert!(close(g.position, c.position, 1e-6), "count={count} point {i}: {g:?} vs {c:?}");
            // Normals: WGSL normalize/length may differ in the last bits.
            let ng_ok = close(g.geometric_normal, c.geometric_normal, 1e-6);
            let ns_ok = close(g.shading_normal, c.shading_normal, 1e-6);
            if !(ng_ok && ns_ok) {
                // A flip decided by a dot product within rounding of 0.
                let dir = rays[c.pixel as usize].dir();
                let ng = Vec3::from_array(c.geometric_normal);
                let ns = Vec3::from_array(c.shading_normal);
                assert!(ng.dot(dir).abs() < 1e-5 || ns.dot(ng).abs() < 1e-5, "count={count} point {i}: {g:?} vs {c:?}");
                flips += 1;
                continue;
            }
            assert!((g.cos_view - c.cos_view).abs() <= 1e-6, "count={count} point {i}: {g:?} vs {c:?}");
        }
        assert!(flips <= 1 + count / 10_000, "count={count}: {flips} normal flips differ");
    }
}

/// Hit points far from and near the origin (both branches of the
/// Wächter-Binder offset), shading normals tilted off `ng` (so that some
/// samples fall below the surface), normals at the poles of the Duff ONB.
fn random_points(rng: &mut Rng, n: usize) -> Vec<HitPoint> {
    (0..n)
        .map(|i| {
            let scale = if i % 4 == 0 { 0.05 } else { 100.0 };
            let position = Vec3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0)) * scale;
            let ng = match i % 11 {
                0 => Vec3::Z,
                1 => -Vec3::Z,
                _ => rng.unit(),
            };
            let ns = if i % 2 == 0 { ng } else { (ng + rng.unit() * 0.6).normalize() };
            let ns = if ns.dot(ng) < 0.0 { -ns } else { ns };
            HitPoint {
                position: position.to_array(),
                pixel: rng.u32(),
                geometric_normal: ng.to_array(),
                material: 0,
                shading_normal: ns.to_array(),
                cos_view: 1.0,
            }
        })
        .collect()
}

/// Compares generated rays: `hit` exact; origins exact except the float
/// branch of the offset (`p + n / 65536`, which a driver may contract: 1
/// ulp); directions within 1e-6 (WGSL `sin`/`cos`/`sqrt` on the driver);
/// `t_max` exact except where `dot(d, ng)` is within 1e-5 of 0.
fn assert_rays_match(gpu: &[AoRay], cpu: &[AoRay], points: &[HitPoint], what: &str) {
    assert_eq!(gpu.len(), cpu.len());
    for (i, (g, c)) in gpu.iter().zip(cpu).enumerate() {
        assert_eq!(g.hit, c.hit, "{what} ray {i}");
        for a in 0..3 {
            assert!(ulps(g.origin[a], c.origin[a]) <= 1, "{what} ray {i}: origin {:?} vs {:?}", g.origin, c.origin);
        }
        assert!(close(g.dir, c.dir, 1e-6), "{what} ray {i}: dir {:?} vs {:?}", g.dir, c.dir);
        if g.t_max != c.t_max {
            let ng = Vec3::from_array(points[c.hit as usize].geometric_normal);
            assert!(c.dir().dot(ng).abs() < 1e-5, "{what} ray {i}: t_max {} vs {}", g.t_max, c.t_max);
        }
    }
}

#[test]
fn ao_ray_gen_slot_major_matches_the_cpu_twin() {
    let Some(ctx) = test_context() else { return };
    let pass = AoRayGen::new(&ctx).unwrap();
    let mut rng = Rng(3);
    for spp in [1u32, 3, 16] {
        let halton = halton_table(spp);
        let halton_buf = init(&ctx, "halton", &halton);
        for scramble in [false, true] {
            for &slots in SIZES {
                let hits = slots.div_ceil(spp as usize) + 2;
                let points = random_points(&mut rng, hits);
                let points_buf = init(&ctx, "points", &points);
                let params = AoParams { spp, scramble: scramble as u32, radius: 2.5, hit_count: hits as u32 };
                // The whole frame against `ao_ray_gen`, and a batch from an offset.
                let mut all = vec![AoRay::default(); hits * spp as usize];
                passes::ao_ray_gen(&params, &halton, &points, &mut all);
                for first in [0usize, spp as usize + 1] {
                    let count = slots.min(all.len() - first);
                    let rays = noisy::<AoRay>(&ctx, "rays", count, 6);
                    let mut timer = PassTimer::new(&ctx);
                    pass.record_slots(
                        &ctx,
                        &mut timer,
                        &params,
                        AoRayGenBuffers { halton: &halton_buf, points: &points_buf, rays: &rays },
                        first as u32,
                        count as u32,
                    );
                    timer.finish().unwrap();
                    let gpu: Vec<AoRay> = read_buffer(&ctx, &rays, count).unwrap();
                    let mut cpu = vec![AoRay::default(); count];
                    passes::ao_ray_gen_slots(&params, first, &halton, &points, &mut cpu);
                    assert_eq!(cpu, all[first..first + count], "twins disagree");
                    let what = format!("spp={spp} scramble={scramble} slots={slots} first={first}");
                    assert_rays_match(&gpu, &cpu, &points, &what);
                }
            }
        }
    }
}

#[test]
fn ao_ray_gen_k_major_matches_the_cpu_twin() {
    let Some(ctx) = test_context() else { return };
    let pass = AoRayGen::new(&ctx).unwrap();
    let mut rng = Rng(4);
    let spp = 16u32;
    let halton = halton_table(spp);
    let halton_buf = init(&ctx, "halton", &halton);
    for &hits in &[1usize, 255, 256, 257, 70_001] {
        let points = random_points(&mut rng, hits);
        let points_buf = init(&ctx, "points", &points);
        for (k0, k_count) in [(0u32, 1u32), (0, 16), (5, 3), (15, 1)] {
            let params = AoParams { spp, scramble: 1, radius: 1.0, hit_count: hits as u32 };
            let n = hits * k_count as usize;
            let rays = noisy::<AoRay>(&ctx, "rays", n, 7);
            let mut timer = PassTimer::new(&ctx);
            pass.record_k_major(
                &ctx,
                &mut timer,
                &params,
                AoRayGenBuffers { halton: &halton_buf, points: &points_buf, rays: &rays },
                k0,
                k_count,
            );
            timer.finish().unwrap();
            let gpu: Vec<AoRay> = read_buffer(&ctx, &rays, n).unwrap();
            let mut cpu = vec![AoRay::default(); n];
            passes::ao_ray_gen_k_major(&params, k0 as usize, &halton, &points, &mut cpu);
            // The k-major layout holds the slot-major rays: rays[kl * hits + h] = slot h * N + k0 + kl.
            let mut slot_major = vec![AoRay::default(); hits * spp as usize];
            passes::ao_ray_gen(&params, &halton, &points, &mut slot_major);
            for (j, r) in cpu.iter().enumerate() {
                let (h, k) = (j % hits, k0 as usize + j / hits);
                assert_eq!(*r, slot_major[h * spp as usize + k]);
            }
            assert_rays_match(&gpu, &cpu, &points, &format!("hits={hits} k0={k0} k_count={k_count}"));
        }
    }
}

#[test]
fn gather_rays_matches_the_cpu_twin_and_the_gather_of_ao_ray_gen() {
    let Some(ctx) = test_context() else { return };
    let pass = GatherRays::new(&ctx).unwrap();
    let mut rng = Rng(5);
    let spp = 8u32;
    let halton = halton_table(spp);
    let halton_buf = init(&ctx, "halton", &halton);
    for &slots in SIZES {
        let hits = slots.div_ceil(spp as usize).max(1);
        let points = random_points(&mut rng, hits);
        let n = hits * spp as usize;
        let params = AoParams { spp, scramble: 1, radius: 3.0, hit_count: hits as u32 };
        // A random permutation of the slots (Fisher-Yates).
        let mut perm: Vec<u32> = (0..n as u32).collect();
        for i in (1..n).rev() {
            perm.swap(i, rng.below(i as u32 + 1) as usize);
        }
        // On the CPU: the twin equals the gather of the generated rays, exactly.
        let mut all = vec![AoRay::default(); n];
        passes::ao_ray_gen(&params, &halton, &points, &mut all);
        let mut gathered = vec![AoRay::default(); n];
        rayorder_core::order::gather(&all, &perm, &mut gathered);
        let mut twin = vec![AoRay::default(); n];
        passes::gather_rays(&params, 0, &halton, &points, &perm, &mut twin);
        assert_eq!(twin, gathered, "slots={slots}: gather_rays twin vs order::gather");

        let points_buf = init(&ctx, "points", &points);
        let perm_buf = init(&ctx, "perm", &perm);
        // Batches of the sorted order, the last one short.
        let batch = (slots / 3).max(1);
        let mut first = 0;
        while first < slots.min(n) {
            let count = batch.min(slots - first);
            let rays = noisy::<AoRay>(&ctx, "rays", count, 8);
            let mut timer = PassTimer::new(&ctx);
            pass.record(
                &ctx,
                &mut timer,
                &params,
                GatherRaysBuffers { halton: &halton_buf, points: &points_buf, perm: &perm_buf, rays: &rays },
                first as u32,
                count as u32,
            );
            timer.finish().unwrap();
            let gpu: Vec<AoRay> = read_buffer(&ctx, &rays, count).unwrap();
            let mut cpu = vec![AoRay::default(); count];
            passes::gather_rays(&params, first, &halton, &points, &perm, &mut cpu);
            assert_eq!(cpu, gathered[first..first + count]);
            assert_rays_match(&gpu, &cpu, &points, &format!("slots={slots} first={first}"));
            first += count;
        }
    }
}

#[test]
fn ao_accumulate_matches_the_cpu_twin() {
    let Some(ctx) = test_context() else { return };
    let pass = AoAccumulate::new(&ctx).unwrap();
    let mut rng = Rng(6);
    for &n in SIZES {
        let hits = (n / 7).max(1);
        let rays: Vec<AoRay> = (0..n)
            .map(|_| AoRay {
                origin: [0.0; 3],
                t_max: if rng.below(4) == 0 { 0.0 } else { 1.0 },
                dir: [0.0, 0.0, 1.0],
                hit: rng.below(hits as u32),
            })
            .collect();
        let occluded: Vec<u32> = rays.iter().map(|r| if r.is_cast() { rng.below(2) } else { 1 }).collect();
        let rays_buf = init(&ctx, "rays", &rays);
        let occ_buf = init(&ctx, "occluded", &occluded);
        let visible = noisy::<u32>(&ctx, "visible", hits, 9);
        let counters = noisy::<u32>(&ctx, "counters", 4, 10);
        // One batch, and the same rays in two batches added up.
        for split in [n, n / 2] {
            let mut timer = PassTimer::new(&ctx);
            pass.clear(&mut timer, &visible, &counters);
            if split == n {
                pass.record(
                    &ctx,
                    &mut timer,
                    AoAccumulateBuffers { rays: &rays_buf, occluded: &occ_buf, visible: &visible, counters: &counters },
                    n as u32,
                );
            } else {
                let (r0, r1) = rays.split_at(split);
                let (o0, o1) = occluded.split_at(split);
                for (r, o) in [(r0, o0), (r1, o1)] {
                    let rb = init(&ctx, "rays", r);
                    let ob = init(&ctx, "occluded", o);
                    pass.record(
                        &ctx,
                        &mut timer,
                        AoAccumulateBuffers { rays: &rb, occluded: &ob, visible: &visible, counters: &counters },
                        r.len() as u32,
                    );
                }
            }
            timer.finish().unwrap();
            let gpu: Vec<u32> = read_buffer(&ctx, &visible, hits).unwrap();
            let cast: Vec<u32> = read_buffer(&ctx, &counters, 1).unwrap();
            let mut cpu = vec![0u32; hits];
            passes::ao_accumulate(&rays, &occluded, &mut cpu);
            assert_eq!(gpu, cpu, "n={n} split={split}");
            assert_eq!(cast[0] as usize, rays.iter().filter(|r| r.is_cast()).count(), "n={n}: cast rays");
        }
    }
}

#[test]
fn shade_matches_the_cpu_twin_bit_for_bit() {
    let Some(ctx) = test_context() else { return };
    let pass = Shade::new(&ctx).unwrap();
    let mut rng = Rng(7);
    let albedo: Vec<[f32; 3]> = (0..4).map(|_| [rng.f32(), rng.f32(), rng.f32()]).collect();
    let albedo4: Vec<[f32; 4]> = albedo.iter().map(|a| [a[0], a[1], a[2], 0.0]).collect();
    let albedo_buf = init(&ctx, "albedo", &albedo4);
    for spp in [0u32, 1, 3, 8, 7, 4096] {
        for &pixels in SIZES {
            let hits = random_hits(&mut rng, pixels);
            let mut hit_of_pixel = vec![0u32; pixels];
            let mut hit_pixels = Vec::new();
            let count = passes::compact_hits(&hits, &mut hit_of_pixel, &mut hit_pixels) as usize;
            let mut points = random_points(&mut rng, count);
            for p in &mut points {
                p.material = rng.below(6); // 4 and 5 are past the table: 0.8 grey
                p.cos_view = rng.f32();
            }
            let visible: Vec<u32> = (0..count).map(|_| rng.below(spp + 1)).collect();
            let params = AoParams { spp, scramble: 0, radius: 1.0, hit_count: count as u32 };
            let background = [0.25, 0.5, 0.125];
            let ao = noisy::<f32>(&ctx, "ao", pixels, 11);
            let rgb = noisy::<[f32; 3]>(&ctx, "rgb", pixels, 12);
            let inputs = ShadeInputs { params, background, materials: albedo.len() as u32, pixels: pixels as u32 };
            let mut timer = PassTimer::new(&ctx);
            pass.record(
                &ctx,
                &mut timer,
                &inputs,
                ShadeBuffers {
                    albedo: &albedo_buf,
                    points: &init(&ctx, "points", &points),
                    visible: &init(&ctx, "visible", &visible),
                    hit_of_pixel: &init(&ctx, "hit_of_pixel", &hit_of_pixel),
                    ao_image: &ao,
                    rgb: &rgb,
                },
            );
            timer.finish().unwrap();
            let gpu_ao: Vec<f32> = read_buffer(&ctx, &ao, pixels).unwrap();
            let gpu_rgb: Vec<[f32; 3]> = read_buffer(&ctx, &rgb, pixels).unwrap();
            let mut cpu_ao = vec![0f32; pixels];
            let mut cpu_rgb = vec![[0f32; 3]; pixels];
            passes::shade(&params, &albedo, background, &points, &visible, &hit_of_pixel, &mut cpu_ao, &mut cpu_rgb);
            // visible / N by exact integer division on the GPU, products only: bit for bit.
            for p in 0..pixels {
                assert_eq!(gpu_ao[p].to_bits(), cpu_ao[p].to_bits(), "spp={spp} pixels={pixels} p={p}");
                assert_eq!(gpu_rgb[p].map(f32::to_bits), cpu_rgb[p].map(f32::to_bits), "spp={spp} p={p}");
            }
        }
    }
}

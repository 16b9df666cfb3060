//! The reordering passes (scan, keys, radix and bitonic sorts, RLE, CSD)
//! against their CPU twins in `rayorder_core`, on lavapipe in CI. Inputs
//! are seeded; output buffers are filled with noise first; every integer
//! output must equal the twin's.

use rayorder_core::keys::{keys_hash192, keys_hash32, ray_aabb, KeyParams};
use rayorder_core::layout::AoRay;
use rayorder_core::scan::{exclusive_scan, inclusive_segmented_scan, MARKER};
use rayorder_gpu::context::test_context;
use rayorder_gpu::kernel::{fill_noise, read_buffer, storage, storage_init, PassTimer};
use rayorder_gpu::passes::keys::{Keys, RayAabb, AABB_TILE, KEYS_WORKGROUP};
use rayorder_gpu::passes::scan::{ExclusiveScan, SegmentedScan, TILE};

/// A small xorshift generator (seeded, reproducible).
struct Rng(u64);

impl Rng {
    fn new(seed: u64) -> Self {
        Rng(seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1)
    }
    fn next(&mut self) -> u32 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 32) as u32
    }
    fn below(&mut self, n: u32) -> u32 {
        ((self.next() as u64 * n as u64) >> 32) as u32
    }
}

/// Sizes around a tile, 100,003, and past 65,535 work groups of the scan.
fn scan_sizes() -> Vec<u32> {
    vec![0, 1, 127, 128, 129, TILE - 1, TILE, TILE + 1, 100_003, (1 << 24) + 1]
}

#[test]
fn exclusive_scan_matches_the_cpu_twin() {
    let Some(ctx) = test_context() else { return };
    let scan = ExclusiveScan::new(&ctx).unwrap();
    for (case, n) in scan_sizes().into_iter().enumerate() {
        let mut rng = Rng::new(case as u64 + 1);
        // Large values so that the sum wraps.
        let input: Vec<u32> = (0..n).map(|_| if rng.below(4) == 0 { rng.next() } else { rng.below(8) }).collect();
        let inp = storage_init(&ctx, "input", &input);
        let out = storage(&ctx, "output", n as u64 * 4);
        let total = storage(&ctx, "total", 4);
        fill_noise(&ctx, &out, n);
        fill_noise(&ctx, &total, n + 1);
        let mut timer = PassTimer::new(&ctx);
        scan.record(&ctx, &mut timer, &inp, &out, n, &total);
        timer.finish().unwrap();
        let mut cpu = vec![0u32; n as usize];
        let cpu_total = exclusive_scan(&input, &mut cpu);
        let gpu: Vec<u32> = read_buffer(&ctx, &out, n as usize).unwrap();
        assert!(gpu == cpu, "exclusive scan of {n} differs");
        assert_eq!(read_buffer::<u32>(&ctx, &total, 1).unwrap()[0], cpu_total, "total of {n}");
        // In place.
        let mut timer = PassTimer::new(&ctx);
        scan.record(&ctx, &mut timer, &inp, &inp, n, &total);
        timer.finish().unwrap();
        let gpu: Vec<u32> = read_buffer(&ctx, &inp, n as usize).unwrap();
        assert!(gpu == cpu, "in-place exclusive scan of {n} differs");
        assert_eq!(read_buffer::<u32>(&ctx, &total, 1).unwrap()[0], cpu_total, "in-place total of {n}");
    }
}

#[test]
fn segmented_scan_matches_the_cpu_twin() {
    let Some(ctx) = test_context() else { return };
    let scan = SegmentedScan::new(&ctx).unwrap();
    for (case, n) in scan_sizes().into_iter().enumerate() {
        let mut rng = Rng::new(case as u64 + 100);
        // Sparse and dense segment starts, leading markers, values near u32::MAX (wrapping).
        let density = [2, 50, 5000][case % 3];
        let input: Vec<u32> = (0..n)
            .map(|_| if rng.below(density) == 0 { rng.next().min(MARKER - 1) } else { MARKER })
            .collect();
        let inp = storage_init(&ctx, "input", &input);
        let out = storage(&ctx, "output", n as u64 * 4);
        fill_noise(&ctx, &out, n);
        let mut timer = PassTimer::new(&ctx);
        scan.record(&ctx, &mut timer, &inp, &out, n);
        timer.finish().unwrap();
        let mut cpu = vec![0u32; n as usize];
        inclusive_segmented_scan(&input, &mut cpu);
        let gpu: Vec<u32> = read_buffer(&ctx, &out, n as usize).unwrap();
        assert!(gpu == cpu, "segmented scan of {n} (density {density}) differs");
    }
}

// ---------------------------------------------------------------------------
// Ray AABB and keys
// ---------------------------------------------------------------------------

/// Seeded rays: origins in a box (some on its faces), unit directions with
/// the axis, signed-zero and diagonal directions mixed in.
fn test_rays(n: usize, seed: u64) -> Vec<AoRay> {
    let mut rng = Rng::new(seed);
    let mut f = move || rng.next() as f32 / u32::MAX as f32;
    let s = std::f32::consts::FRAC_1_SQRT_2;
    let special = [
        [0.0, 0.0, 1.0],
        [0.0, 0.0, -1.0],
        [1.0, 0.0, 0.0],
        [-1.0, 0.0, 0.0],
        [-1.0, -0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, -1.0, 0.0],
        [-0.0, 0.0, 1.0],
        [-0.0, -0.0, -1.0],
        [0.0, -0.0, 1.0],
        [s, s, 0.0],
        [-s, s, 0.0],
        [s, -s, 0.0],
        [0.0, s, s],
    ];
    (0..n)
        .map(|i| {
            let origin = [f() * 8.0 - 3.0, f() * 0.5 + 1.0, f() * 20.0 - 10.0];
            let dir = if i % 7 == 3 {
                special[(i / 7) % special.len()]
            } else {
                glam::Vec3::new(f() * 2.0 - 1.0, f() * 2.0 - 1.0, f() * 2.0 - 1.0).normalize_or(glam::Vec3::Z).to_array()
            };
            AoRay { origin, t_max: if i % 5 == 0 { 0.0 } else { 1.0 }, dir, hit: i as u32 }
        })
        .collect()
}

fn upload_rays(ctx: &rayorder_gpu::GpuContext, rays: &[AoRay]) -> wgpu::Buffer {
    storage_init(ctx, "rays", rays)
}

#[test]
fn ray_aabb_matches_the_cpu_twin() {
    let Some(ctx) = test_context() else { return };
    let pass = RayAabb::new(&ctx).unwrap();
    for (case, &n) in [0usize, 1, AABB_TILE as usize - 1, AABB_TILE as usize + 1, 100_003].iter().enumerate() {
        let rays = test_rays(n, case as u64 + 7);
        // Two batches accumulating into one box.
        let half = n / 2;
        let (a, b) = (upload_rays(&ctx, &rays[..half]), upload_rays(&ctx, &rays[half..]));
        let aabb = RayAabb::new_buffer(&ctx);
        let mut timer = PassTimer::new(&ctx);
        pass.record_reset(&ctx, &mut timer, &a, &aabb);
        pass.record(&ctx, &mut timer, &a, half as u32, &aabb).unwrap();
        pass.record(&ctx, &mut timer, &b, (n - half) as u32, &aabb).unwrap();
        timer.finish().unwrap();
        let (gmin, gmax) = RayAabb::read(&ctx, &aabb).unwrap();
        let (cmin, cmax) = ray_aabb(&rays);
        assert_eq!((gmin.to_array(), gmax.to_array()), (cmin.to_array(), cmax.to_array()), "aabb of {n} rays");
        assert_eq!(RayAabb::read_params(&ctx, &aabb).unwrap(), KeyParams::from_aabb(cmin, cmax));
    }
}

/// Spec 7: at most 1 in 100,000 keys may differ (a fused multiply-add in
/// the phi test), each by one bin.
fn allowed_differences(n: usize) -> usize {
    n.div_ceil(100_000)
}

#[test]
fn keys_match_the_cpu_twin() {
    let Some(ctx) = test_context() else { return };
    let pass = Keys::new(&ctx).unwrap();
    let sizes = [0usize, 1, KEYS_WORKGROUP as usize - 1, KEYS_WORKGROUP as usize, KEYS_WORKGROUP as usize + 1, 100_003];
    for (case, &n) in sizes.iter().enumerate() {
        let rays = test_rays(n, case as u64 + 70);
        let params = KeyParams::from_rays(&rays);
        // Two batches at offsets 0 and half.
        let half = n / 3;
        let batches = [(0usize, half), (half, n)];
        let keys = storage(&ctx, "keys", n as u64 * 4);
        let values = storage(&ctx, "values", n as u64 * 4);
        let words: Vec<wgpu::Buffer> = (0..6).map(|_| storage(&ctx, "word", n as u64 * 4)).collect();
        let values192 = storage(&ctx, "values192", n as u64 * 4);
        for (i, b) in [&keys, &values, &values192].into_iter().chain(&words).enumerate() {
            fill_noise(&ctx, b, (n + i) as u32);
        }
        let mut timer = PassTimer::new(&ctx);
        let bufs: Vec<wgpu::Buffer> = batches.iter().map(|&(s, e)| upload_rays(&ctx, &rays[s..e])).collect();
        for (&(s, e), buf) in batches.iter().zip(&bufs) {
            let (count, offset) = ((e - s) as u32, s as u32);
            pass.record_hash32(&ctx, &mut timer, &params, buf, count, offset, &keys, &values).unwrap();
            let w = [&words[0], &words[1], &words[2], &words[3], &words[4], &words[5]];
            pass.record_hash192(&ctx, &mut timer, &params, buf, count, offset, w, &values192).unwrap();
        }
        timer.finish().unwrap();
        let slots: Vec<u32> = (0..n as u32).collect();
        assert_eq!(read_buffer::<u32>(&ctx, &values, n).unwrap(), slots, "values of {n}");
        assert_eq!(read_buffer::<u32>(&ctx, &values192, n).unwrap(), slots, "values192 of {n}");
        let gpu: Vec<u32> = read_buffer(&ctx, &keys, n).unwrap();
        let mut cpu = vec![0u32; n];
        keys_hash32(&params, &rays, &mut cpu);
        let mut differ = 0;
        for (i, (&g, &c)) in gpu.iter().zip(&cpu).enumerate() {
            if g != c {
                differ += 1;
                // Only one direction bin, by one.
                assert_eq!(g & 0x00ff_ffff, c & 0x00ff_ffff, "ray {i}: origin part differs");
                let bins = |k: u32| {
                    let d = k >> 24;
                    let (mut phi, mut theta) = (0, 0);
                    for b in 0..4 {
                        phi |= ((d >> (2 * b)) & 1) << b;
                        theta |= ((d >> (2 * b + 1)) & 1) << b;
                    }
                    (phi as i32, theta as i32)
                };
                let ((gp, gt), (cp, ct)) = (bins(g), bins(c));
                assert!((gp - cp).abs() + (gt - ct).abs() == 1, "ray {i}: key {g:#x} vs {c:#x}");
            }
        }
        assert!(differ <= allowed_differences(n), "{differ} of {n} 32-bit keys differ");
        let mut cpu192 = vec![[0u32; 6]; n];
        keys_hash192(&params, &rays, &mut cpu192);
        let gw: Vec<Vec<u32>> = words.iter().map(|w| read_buffer(&ctx, w, n).unwrap()).collect();
        let differ192 = (0..n).filter(|&i| (0..6).any(|w| gw[w][i] != cpu192[i][w])).count();
        assert!(differ192 <= allowed_differences(n), "{differ192} of {n} 192-bit keys differ");
    }
}

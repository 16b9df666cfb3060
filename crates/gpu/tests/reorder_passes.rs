//! The reordering passes (scan, keys, radix and bitonic sorts, RLE, CSD)
//! against their CPU twins in `rayorder_core`, on lavapipe in CI. Inputs
//! are seeded; output buffers are filled with noise first; every integer
//! output must equal the twin's.

use rayorder_core::csd::compress_sort_decompress;
use rayorder_core::key_zoo::{keys_zoo32, keys_zoo64};
use rayorder_core::keys::{keys_hash192, keys_hash32, keys_hash64, keys_split32, ray_aabb, KeyParams, KeySplit};
use rayorder_core::layout::AoRay;
use rayorder_core::order::{hash192_order, hash32_order};
use rayorder_core::rle::{rle_compress, rle_head_flags};
use rayorder_core::scan::{exclusive_scan, inclusive_segmented_scan, MARKER};
use rayorder_core::settings::{SortAlgorithm, SortKey};
use rayorder_core::sort::{radix_sort_pairs192, radix_sort_pairs32};
use rayorder_gpu::context::test_context;
use rayorder_gpu::kernel::{fill_noise, read_buffer, storage, storage_init, PassTimer};
use rayorder_gpu::passes::bitonic::{BitonicSort, LOCAL_TILE};
use rayorder_gpu::passes::keys::{KeySlots, Keys, Keys192, Keys32, RayAabb, RayAabbBuffers, AABB_TILE, KEYS_WORKGROUP};
use rayorder_gpu::passes::reorder::GpuReorder;
use rayorder_gpu::passes::rle::{Rle, RleBuffers};
use rayorder_gpu::passes::scan::{ExclusiveScan, ScanBuffers, SegmentedScan, SegmentedScanBuffers, TILE};
use rayorder_gpu::passes::{SortPairs192, SortPairs32};

mod support;
use support::Rng;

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
        scan.record(&ctx, &mut timer, ScanBuffers { input: &inp, output: &out, total: &total }, n);
        timer.finish().unwrap();
        let mut cpu = vec![0u32; n as usize];
        let cpu_total = exclusive_scan(&input, &mut cpu);
        let gpu: Vec<u32> = read_buffer(&ctx, &out, n as usize).unwrap();
        assert!(gpu == cpu, "exclusive scan of {n} differs");
        assert_eq!(read_buffer::<u32>(&ctx, &total, 1).unwrap()[0], cpu_total, "total of {n}");
        // In place.
        let mut timer = PassTimer::new(&ctx);
        scan.record(&ctx, &mut timer, ScanBuffers { input: &inp, output: &inp, total: &total }, n);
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
        let input: Vec<u32> =
            (0..n).map(|_| if rng.below(density) == 0 { rng.next().min(MARKER - 1) } else { MARKER }).collect();
        let inp = storage_init(&ctx, "input", &input);
        let out = storage(&ctx, "output", n as u64 * 4);
        fill_noise(&ctx, &out, n);
        let mut timer = PassTimer::new(&ctx);
        scan.record(&ctx, &mut timer, SegmentedScanBuffers { input: &inp, output: &out }, n);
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
                glam::Vec3::new(f() * 2.0 - 1.0, f() * 2.0 - 1.0, f() * 2.0 - 1.0)
                    .normalize_or(glam::Vec3::Z)
                    .to_array()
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
        fill_noise(&ctx, &aabb, n as u32);
        pass.record_reset(&mut timer, &aabb);
        pass.record(&ctx, &mut timer, RayAabbBuffers { rays: &a, aabb: &aabb }, half as u32).unwrap();
        pass.record(&ctx, &mut timer, RayAabbBuffers { rays: &b, aabb: &aabb }, (n - half) as u32).unwrap();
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
            pass.record_hash32(
                &ctx,
                &mut timer,
                &params,
                Keys32 { rays: buf, keys: &keys, values: &values },
                KeySlots { count, offset },
            )
            .unwrap();
            let w = [&words[0], &words[1], &words[2], &words[3], &words[4], &words[5]];
            pass.record_hash192(
                &ctx,
                &mut timer,
                &params,
                Keys192 { rays: buf, words: w, values: &values192 },
                KeySlots { count, offset },
            )
            .unwrap();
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

#[test]
fn split_and_64_bit_keys_match_the_cpu_twins() {
    let Some(ctx) = test_context() else { return };
    let pass = Keys::new(&ctx).unwrap();
    let wg = KEYS_WORKGROUP as usize;
    for (case, &n) in [0usize, 1, wg - 1, wg, wg + 1, 100_003].iter().enumerate() {
        let rays = test_rays(n, case as u64 + 170);
        let params = KeyParams::from_rays(&rays);
        for key in SortKey::STUDY {
            let keys = storage(&ctx, "keys", n as u64 * 4);
            let values = storage(&ctx, "values", n as u64 * 4);
            let words: Vec<wgpu::Buffer> = (0..6).map(|_| storage(&ctx, "word", n as u64 * 4)).collect();
            for (i, b) in [&keys, &values].into_iter().chain(&words).enumerate() {
                fill_noise(&ctx, b, (n + i) as u32);
            }
            let mut timer = PassTimer::new(&ctx);
            let w = [&words[0], &words[1], &words[2], &words[3], &words[4], &words[5]];
            // Two batches, at offsets 0 and n / 3.
            let third = n / 3;
            for (s, e) in [(0, third), (third, n)] {
                let sub = upload_rays(&ctx, &rays[s..e]);
                let (count, offset) = ((e - s) as u32, s as u32);
                match key {
                    SortKey::Key64 => pass.record_hash64(
                        &ctx,
                        &mut timer,
                        &params,
                        Keys192 { rays: &sub, words: w, values: &values },
                        KeySlots { count, offset },
                    ),
                    _ => pass.record_split32(
                        &ctx,
                        &mut timer,
                        &params,
                        key,
                        Keys32 { rays: &sub, keys: &keys, values: &values },
                        KeySlots { count, offset },
                    ),
                }
                .unwrap();
            }
            timer.finish().unwrap();
            let slots: Vec<u32> = (0..n as u32).collect();
            assert_eq!(read_buffer::<u32>(&ctx, &values, n).unwrap(), slots, "values of {n}, key {key}");
            let differ = match key {
                SortKey::Key64 => {
                    let mut cpu = vec![0u64; n];
                    keys_hash64(&params, &rays, &mut cpu);
                    let gw: Vec<Vec<u32>> = words.iter().map(|w| read_buffer(&ctx, w, n).unwrap()).collect();
                    for (wi, word) in gw.iter().enumerate().skip(2) {
                        assert!(word.iter().all(|&x| x == 0), "word {wi} of the 64-bit key must be zero");
                    }
                    (0..n).filter(|&i| (gw[0][i] as u64 | (gw[1][i] as u64) << 32) != cpu[i]).count()
                }
                SortKey::Split32 { origin_bits, dir_bits } => {
                    let split = KeySplit::new(origin_bits as u32, dir_bits as u32).unwrap();
                    let mut cpu = vec![0u32; n];
                    keys_split32(&params, &split, &rays, &mut cpu);
                    let gpu: Vec<u32> = read_buffer(&ctx, &keys, n).unwrap();
                    gpu.iter().zip(&cpu).filter(|(g, c)| g != c).count()
                }
                SortKey::Family { .. } | SortKey::Leaf { .. } => {
                    unreachable!("the study's split keys hold no family or leaf key")
                }
            };
            assert!(differ <= allowed_differences(n), "{differ} of {n} keys {key} differ");
        }
    }
}

/// Extension E7's family keys (`keys.wgsl:zoo32`, `zoo64`) against
/// `rayorder_core::key_zoo`, exactly: they use integer and exactly rounded
/// float operations only. Rays on the box faces, axis and signed-zero
/// directions (`test_rays`), and end points inside and outside the box.
#[test]
fn family_keys_match_the_cpu_twins_exactly() {
    let Some(ctx) = test_context() else { return };
    let pass = Keys::new(&ctx).unwrap();
    let wg = KEYS_WORKGROUP as usize;
    for (case, &n) in [0usize, 1, wg - 1, wg, wg + 1, 100_003].iter().enumerate() {
        let mut rays = test_rays(n, case as u64 + 190);
        for (i, r) in rays.iter_mut().enumerate() {
            if i % 3 == 1 {
                r.t_max = 0.37 * (i % 11) as f32;
            }
        }
        let params = KeyParams::from_rays(&rays);
        for key in SortKey::FAMILIES {
            let SortKey::Family { family, wide } = key else { unreachable!() };
            let keys = storage(&ctx, "keys", n as u64 * 4);
            let values = storage(&ctx, "values", n as u64 * 4);
            let words: Vec<wgpu::Buffer> = (0..6).map(|_| storage(&ctx, "word", n as u64 * 4)).collect();
            for (i, b) in [&keys, &values].into_iter().chain(&words).enumerate() {
                fill_noise(&ctx, b, (n + i) as u32 + 77);
            }
            let mut timer = PassTimer::new(&ctx);
            let w = [&words[0], &words[1], &words[2], &words[3], &words[4], &words[5]];
            let third = n / 3;
            for (s, e) in [(0, third), (third, n)] {
                let sub = upload_rays(&ctx, &rays[s..e]);
                let slots = KeySlots { count: (e - s) as u32, offset: s as u32 };
                if wide {
                    let b = Keys192 { rays: &sub, words: w, values: &values };
                    pass.record_zoo64(&ctx, &mut timer, &params, key, b, slots).unwrap();
                } else {
                    let b = Keys32 { rays: &sub, keys: &keys, values: &values };
                    pass.record_zoo32(&ctx, &mut timer, &params, key, b, slots).unwrap();
                }
            }
            timer.finish().unwrap();
            let slots: Vec<u32> = (0..n as u32).collect();
            assert_eq!(read_buffer::<u32>(&ctx, &values, n).unwrap(), slots, "values of {n}, key {key}");
            if wide {
                let mut cpu = vec![0u64; n];
                keys_zoo64(&params, family, &rays, &mut cpu);
                let gw: Vec<Vec<u32>> = words.iter().map(|w| read_buffer(&ctx, w, n).unwrap()).collect();
                for (wi, word) in gw.iter().enumerate().skip(2) {
                    assert!(word.iter().all(|&x| x == 0), "word {wi} of key {key} must be zero");
                }
                let gpu: Vec<u64> = (0..n).map(|i| gw[0][i] as u64 | (gw[1][i] as u64) << 32).collect();
                assert_eq!(gpu, cpu, "{n} rays, key {key}");
            } else {
                let mut cpu = vec![0u32; n];
                keys_zoo32(&params, family, &rays, &mut cpu);
                assert_eq!(read_buffer::<u32>(&ctx, &keys, n).unwrap(), cpu, "{n} rays, key {key}");
            }
        }
        // The wrong width for an entry is refused, not run.
        let (keys, values) = (storage(&ctx, "keys", 4), storage(&ctx, "values", 4));
        let sub = upload_rays(&ctx, &rays[..n.min(1)]);
        let mut timer = PassTimer::new(&ctx);
        let wide = SortKey::FAMILIES[1];
        let b = Keys32 { rays: &sub, keys: &keys, values: &values };
        assert!(pass.record_zoo32(&ctx, &mut timer, &params, wide, b, KeySlots { count: 0, offset: 0 }).is_err());
    }
}

// ---------------------------------------------------------------------------
// Sorts
// ---------------------------------------------------------------------------

/// Seeded keys: `kind` 0 full random, 1 few distinct values (many equal
/// keys), 2 random low 12 bits only (constant upper digits).
fn test_keys(n: usize, seed: u64, kind: usize) -> Vec<u32> {
    let mut rng = Rng::new(seed);
    (0..n)
        .map(|_| match kind {
            0 => rng.next(),
            1 => rng.below(5).wrapping_mul(0x0101_0101),
            _ => rng.below(4096),
        })
        .collect()
}

fn cpu_radix32(keys: &[u32]) -> (Vec<u32>, Vec<u32>) {
    let mut k = keys.to_vec();
    let mut v: Vec<u32> = (0..keys.len() as u32).collect();
    radix_sort_pairs32(&mut k, &mut v);
    (k, v)
}

fn gpu_sort32(
    ctx: &rayorder_gpu::GpuContext,
    keys: &[u32],
    sort: impl FnOnce(&mut PassTimer<'_>, &wgpu::Buffer, &wgpu::Buffer),
) -> (Vec<u32>, Vec<u32>) {
    let n = keys.len();
    let kb = storage_init(ctx, "keys", keys);
    let values: Vec<u32> = (0..n as u32).collect();
    let vb = storage_init(ctx, "values", &values);
    let mut timer = PassTimer::new(ctx);
    sort(&mut timer, &kb, &vb);
    timer.finish().unwrap();
    (read_buffer(ctx, &kb, n).unwrap(), read_buffer(ctx, &vb, n).unwrap())
}

fn test_keys192(n: usize, seed: u64) -> Vec<[u32; 6]> {
    let rays = test_rays(n, seed);
    let params = KeyParams::from_rays(&rays);
    let mut keys = vec![[0u32; 6]; n];
    keys_hash192(&params, &rays, &mut keys);
    // Many equal keys: repeat some.
    for i in (0..n).step_by(3) {
        keys[i] = keys[i / 7];
    }
    keys
}

fn upload_words(ctx: &rayorder_gpu::GpuContext, keys: &[[u32; 6]]) -> Vec<wgpu::Buffer> {
    (0..6).map(|w| storage_init(ctx, "word", &keys.iter().map(|k| k[w]).collect::<Vec<u32>>())).collect()
}

fn words6(w: &[wgpu::Buffer]) -> [&wgpu::Buffer; 6] {
    [&w[0], &w[1], &w[2], &w[3], &w[4], &w[5]]
}

#[test]
fn bitonic_sort32_equals_the_radix_sort() {
    let Some(ctx) = test_context() else { return };
    let bitonic = BitonicSort::new(&ctx).unwrap();
    let t = LOCAL_TILE as usize;
    for (case, &n) in [0, 1, 2, t - 1, t, t + 1, 100_003].iter().enumerate() {
        for kind in 0..3 {
            let keys = test_keys(n, (case * 3 + kind + 500) as u64, kind);
            let gpu = gpu_sort32(&ctx, &keys, |timer, k, v| {
                bitonic.sort_pairs32(&ctx, timer, SortPairs32 { keys: k, values: v }, n as u32).unwrap()
            });
            let cpu = cpu_radix32(&keys);
            assert!(gpu.1 == cpu.1, "bitonic permutation of {n} (kind {kind}) differs from the radix sort's");
            assert!(gpu.0 == cpu.0, "bitonic keys of {n} (kind {kind}) differ");
        }
    }
}

#[test]
fn bitonic_sort192_equals_the_radix_sort() {
    let Some(ctx) = test_context() else { return };
    let bitonic = BitonicSort::new(&ctx).unwrap();
    for (case, &n) in [0usize, 1, 255, 257, 20_011].iter().enumerate() {
        let keys = test_keys192(n, case as u64 + 55);
        let words = upload_words(&ctx, &keys);
        let values: Vec<u32> = (0..n as u32).collect();
        let vb = storage_init(&ctx, "values", &values);
        let mut timer = PassTimer::new(&ctx);
        bitonic.sort_pairs192(&ctx, &mut timer, SortPairs192 { words: words6(&words), values: &vb }, n as u32).unwrap();
        timer.finish().unwrap();
        let gpu: Vec<u32> = read_buffer(&ctx, &vb, n).unwrap();
        let mut ck = keys.clone();
        let mut cv = values.clone();
        radix_sort_pairs192(&mut ck, &mut cv);
        assert!(gpu == cv, "bitonic192 permutation of {n} differs from the radix sort's");
        let w0: Vec<u32> = read_buffer(&ctx, &words[0], n).unwrap();
        assert!(w0 == ck.iter().map(|k| k[0]).collect::<Vec<_>>(), "bitonic192 word 0 of {n}");
    }
}

// ---------------------------------------------------------------------------
// RLE, CSD, orders
// ---------------------------------------------------------------------------

/// Keys with runs of equal adjacent keys (random run lengths), mixed with
/// `test_keys` kinds.
fn run_keys(n: usize, seed: u64, kind: usize) -> Vec<u32> {
    if kind < 3 {
        return test_keys(n, seed, kind);
    }
    let mut rng = Rng::new(seed);
    let mut out = Vec::with_capacity(n);
    while out.len() < n {
        let k = rng.below(64) * 0x0102_0408;
        let len = 1 + rng.below(40) as usize;
        out.extend(std::iter::repeat_n(k, len.min(n - out.len())));
    }
    out
}

const RLE_SIZES: [usize; 7] = [0, 1, 255, 256, 257, 4097, 100_003];

#[test]
fn rle_blocks_match_the_cpu_twin() {
    let Some(ctx) = test_context() else { return };
    let rle = Rle::new(&ctx).unwrap();
    for (case, &n) in RLE_SIZES.iter().enumerate() {
        for kind in 0..4 {
            let keys = run_keys(n, (case * 4 + kind) as u64 + 900, kind);
            let kb = storage_init(&ctx, "keys", &keys);
            let out = RleBuffers::new(&ctx, n as u32);
            for (i, b) in
                [&out.flags, &out.block_ids, &out.starts, &out.sizes, &out.keys, &out.count].iter().enumerate()
            {
                fill_noise(&ctx, b, (n * 7 + i) as u32);
            }
            let mut timer = PassTimer::new(&ctx);
            rle.record(&ctx, &mut timer, &kb, n as u32, &out).unwrap();
            timer.finish().unwrap();
            let cpu = rle_compress(&keys);
            let gpu = out.read_blocks(&ctx).unwrap();
            assert!(gpu == cpu, "rle blocks of {n} keys (kind {kind}) differ");
            let mut flags = vec![0u32; n];
            rle_head_flags(&keys, &mut flags);
            assert!(read_buffer::<u32>(&ctx, &out.flags, n).unwrap() == flags, "head flags of {n}");
        }
    }
}

#[test]
fn csd_permutation_matches_the_cpu_twin() {
    let Some(ctx) = test_context() else { return };
    let reorder = GpuReorder::new(&ctx).unwrap();
    for (case, &n) in RLE_SIZES.iter().enumerate() {
        for kind in 0..4 {
            let keys = run_keys(n, (case * 4 + kind) as u64 + 1900, kind);
            for sort in SortAlgorithm::ALL {
                let kb = storage_init(&ctx, "keys", &keys);
                let vb = storage_init(&ctx, "values", &(0..n as u32).collect::<Vec<_>>());
                let mut timer = PassTimer::new(&ctx);
                let perm = reorder
                    .order_csd32(&ctx, &mut timer, SortPairs32 { keys: &kb, values: &vb }, n as u32, sort)
                    .unwrap()
                    .perm;
                let labels: Vec<String> = timer.finish().unwrap().into_iter().map(|(l, _, _)| l).collect();
                // Each phase's passes under their own kernels' labels (the
                // frame report names the phases from the schedule's steps).
                if n > 1 {
                    let sort_label =
                        format!("{}_sort32", if sort == SortAlgorithm::Radix { "radix" } else { "bitonic" });
                    for l in ["rle", &format!("csd_sort_{}_pad", sort.name()), &sort_label, "csd_decompress"] {
                        assert!(labels.iter().any(|x| x == l), "timer label {l} missing: {labels:?}");
                    }
                }
                let gpu: Vec<u32> = read_buffer(&ctx, &perm, n).unwrap();
                let cpu = compress_sort_decompress(&keys, sort);
                assert!(gpu == cpu, "csd permutation of {n} (kind {kind}, {sort}) differs");
            }
        }
    }
}

#[test]
fn orders_match_the_cpu_twins() {
    let Some(ctx) = test_context() else { return };
    let reorder = GpuReorder::new(&ctx).unwrap();
    for (case, &n) in [0usize, 1, 257, 100_003].iter().enumerate() {
        let rays = test_rays(n, case as u64 + 3000);
        let params = KeyParams::from_rays(&rays);
        let mut k32 = vec![0u32; n];
        keys_hash32(&params, &rays, &mut k32);
        let mut k192 = vec![[0u32; 6]; n];
        keys_hash192(&params, &rays, &mut k192);
        let slots: Vec<u32> = (0..n as u32).collect();
        for sort in SortAlgorithm::ALL {
            let kb = storage_init(&ctx, "keys", &k32);
            let vb = storage_init(&ctx, "values", &slots);
            let mut timer = PassTimer::new(&ctx);
            let perm = reorder
                .order_hash32(&ctx, &mut timer, SortPairs32 { keys: &kb, values: &vb }, n as u32, sort)
                .unwrap()
                .perm;
            timer.finish().unwrap();
            assert!(read_buffer::<u32>(&ctx, &perm, n).unwrap() == hash32_order(&k32, sort), "hash32 {n} {sort}");

            let words = upload_words(&ctx, &k192);
            let vb = storage_init(&ctx, "values", &slots);
            let mut timer = PassTimer::new(&ctx);
            let perm = reorder
                .order_hash192(&ctx, &mut timer, SortPairs192 { words: words6(&words), values: &vb }, n as u32, sort)
                .unwrap()
                .perm;
            timer.finish().unwrap();
            assert!(read_buffer::<u32>(&ctx, &perm, n).unwrap() == hash192_order(&k192, sort), "hash192 {n} {sort}");
        }
    }
}

/// `tile_sort.wgsl` (extension E8) against its CPU twin, bit for bit: a
/// tile of one slot, odd and ragged tiles, one full tile (2,048) and one
/// past it, and 2,049 tiles of a frame's worth of keys; random keys and
/// keys of one bin (every tile already in order), over a noisy output.
#[test]
fn tile_sort_matches_the_cpu_twin() {
    use rayorder_core::passes::{tile_sort, TILE_SORT_SLOTS};
    use rayorder_gpu::passes::tile_sort::{TileSort, TileSortBuffers};
    let Some(ctx) = test_context() else { return };
    let pass = TileSort::new(&ctx).unwrap();
    let t = TILE_SORT_SLOTS;
    for (case, &n) in [0usize, 1, 7, t - 1, t, t + 1, 100_003, 2049 * t + 3].iter().enumerate() {
        for kind in [0usize, 1] {
            let keys: Vec<u32> = match kind {
                0 => test_keys(n, case as u64 + 400, 0),
                _ => vec![5 << 28; n],
            };
            let key_buf = storage_init(&ctx, "keys", &keys);
            let values = storage(&ctx, "values", n.max(1) as u64 * 4);
            fill_noise(&ctx, &values, case as u32 + 3);
            let mut timer = PassTimer::new(&ctx);
            pass.record(&ctx, &mut timer, TileSortBuffers { keys: &key_buf, values: &values }, n as u32).unwrap();
            timer.finish().unwrap();
            let mut cpu = vec![0u32; n];
            tile_sort(&keys, &mut cpu);
            assert_eq!(read_buffer::<u32>(&ctx, &values, n).unwrap(), cpu, "{n} keys, kind {kind}");
        }
    }
    // A count past the buffers is refused.
    let small = storage(&ctx, "small", 16);
    let mut timer = PassTimer::new(&ctx);
    assert!(pass.record(&ctx, &mut timer, TileSortBuffers { keys: &small, values: &small }, 5).is_err());
}

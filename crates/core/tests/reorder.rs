//! Tests of the ray-reordering algorithms (spec section 7, paper sections
//! 3.2 and 3.3): keys, scans, run-length encoding, sorts,
//! compress-sort-decompress and the five orders.
//!
//! Table-driven sizes, seeded random inputs, exact equality for integers.

use rayorder_core::csd::{compress_sort_decompress, csd_compress, csd_decompress, csd_sort};
use rayorder_core::key_zoo::{keys_zoo32, keys_zoo64, KeyFamily};
use rayorder_core::keys::*;
use rayorder_core::layout::AoRay;
use rayorder_core::order::*;
use rayorder_core::rle::*;
use rayorder_core::scan::*;
use rayorder_core::settings::{Order, SortAlgorithm};
use rayorder_core::sort::*;
use rayorder_core::Vec3;

const SIZES: [usize; 7] = [0, 1, 127, 128, 129, 1000, 100_003];

/// SplitMix64.
struct Rng(u64);
impl Rng {
    fn new(seed: u64) -> Self {
        Rng(seed)
    }
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    fn u32(&mut self) -> u32 {
        (self.next_u64() >> 32) as u32
    }
    fn below(&mut self, n: u32) -> u32 {
        ((self.u32() as u64 * n as u64) >> 32) as u32
    }
    /// Uniform in [0, 1).
    fn f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    fn f32_in(&mut self, lo: f32, hi: f32) -> f32 {
        (lo as f64 + (hi as f64 - lo as f64) * self.f64()) as f32
    }
    /// A unit direction, uniform on the sphere, normalised in f32.
    fn dir(&mut self) -> Vec3 {
        let z = 2.0 * self.f64() - 1.0;
        let phi = 2.0 * std::f64::consts::PI * self.f64();
        let r = (1.0 - z * z).max(0.0).sqrt();
        Vec3::new((r * phi.cos()) as f32, (r * phi.sin()) as f32, z as f32).normalize()
    }
}

/// Keys of `n` elements drawn from `distinct` values (0 = full range).
fn random_keys(rng: &mut Rng, n: usize, distinct: u32) -> Vec<u32> {
    (0..n).map(|_| if distinct == 0 { rng.u32() } else { rng.below(distinct).wrapping_mul(0x9e37_79b9) }).collect()
}

/// Key distributions: full range, few distinct, all equal, sorted, reversed, runs.
fn key_cases(n: usize, seed: u64) -> Vec<(&'static str, Vec<u32>)> {
    let mut rng = Rng::new(seed);
    let mut runs = Vec::with_capacity(n);
    while runs.len() < n {
        let k = rng.below(50);
        let len = 1 + rng.below(20) as usize;
        runs.extend(std::iter::repeat_n(k, len.min(n - runs.len())));
    }
    vec![
        ("random", random_keys(&mut rng, n, 0)),
        ("few", random_keys(&mut rng, n, 5)),
        ("equal", vec![0xdead_beef; n]),
        ("sorted", (0..n as u32).collect()),
        ("reversed", (0..n as u32).rev().collect()),
        ("runs", runs),
        ("top-byte", (0..n).map(|_| rng.u32() & 0xff00_0000).collect()),
    ]
}

fn stable_perm32(keys: &[u32]) -> Vec<u32> {
    let mut idx: Vec<u32> = (0..keys.len() as u32).collect();
    idx.sort_by_key(|&i| keys[i as usize]);
    idx
}

fn stable_perm192(keys: &[[u32; 6]]) -> Vec<u32> {
    let mut idx: Vec<u32> = (0..keys.len() as u32).collect();
    idx.sort_by(|&a, &b| key192_cmp(&keys[a as usize], &keys[b as usize]));
    idx
}

fn is_permutation(perm: &[u32], n: usize) -> bool {
    if perm.len() != n {
        return false;
    }
    let mut seen = vec![false; n];
    for &p in perm {
        if p as usize >= n || seen[p as usize] {
            return false;
        }
        seen[p as usize] = true;
    }
    true
}

fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap()
}

// ---------------------------------------------------------------------------
// Scans
// ---------------------------------------------------------------------------

#[test]
fn scans_match_sequential_definitions() {
    for &n in &SIZES {
        let mut rng = Rng::new(n as u64 + 1);
        for big in [false, true] {
            let input: Vec<u32> = (0..n).map(|_| if big { rng.u32() } else { rng.below(4) }).collect();
            let mut expect_ex = vec![0u32; n];
            let mut expect_in = vec![0u32; n];
            let mut sum = 0u32;
            for i in 0..n {
                expect_ex[i] = sum;
                sum = sum.wrapping_add(input[i]);
                expect_in[i] = sum;
            }
            let mut out = vec![7u32; n];
            assert_eq!(exclusive_scan(&input, &mut out), sum, "n={n}");
            assert_eq!(out, expect_ex, "exclusive n={n}");
            let mut out2 = vec![7u32; n];
            for threads in [1, 2, 3] {
                let total = pool(threads).install(|| par_exclusive_scan(&input, &mut out2));
                assert_eq!(total, sum);
                assert_eq!(out2, expect_ex, "par exclusive n={n} threads={threads}");
            }
            let mut inplace = input.clone();
            assert_eq!(exclusive_scan_in_place(&mut inplace), sum);
            assert_eq!(inplace, expect_ex);
            assert_eq!(inclusive_scan(&input, &mut out), sum);
            assert_eq!(out, expect_in, "inclusive n={n}");
        }
    }
}

#[test]
fn segmented_scan_matches_definition() {
    for &n in &SIZES {
        let mut rng = Rng::new(1000 + n as u64);
        for marker_share in [0u32, 50, 90, 100] {
            let h: Vec<u32> =
                (0..n).map(|_| if rng.below(100) < marker_share { MARKER } else { rng.below(1 << 30) }).collect();
            let mut expect = vec![0u32; n];
            for i in 0..n {
                expect[i] = if h[i] != MARKER {
                    h[i]
                } else if i == 0 {
                    1
                } else {
                    expect[i - 1].wrapping_add(1)
                };
            }
            let mut out = vec![0u32; n];
            inclusive_segmented_scan(&h, &mut out);
            assert_eq!(out, expect, "n={n} share={marker_share}");
            let mut inplace = h.clone();
            inclusive_segmented_scan_in_place(&mut inplace);
            assert_eq!(inplace, expect);
            for threads in [2, 3] {
                let mut par = vec![0u32; n];
                pool(threads).install(|| par_inclusive_segmented_scan(&h, &mut par));
                assert_eq!(par, expect, "par n={n} share={marker_share}");
            }
            // The operator form used by a tree scan.
            let mut acc = (false, 0u32);
            for i in 0..n {
                acc = segmented_combine(acc, if h[i] != MARKER { (true, h[i]) } else { (false, 1) });
                assert_eq!(acc.1, expect[i]);
            }
        }
    }
}

// ---------------------------------------------------------------------------
// RLE
// ---------------------------------------------------------------------------

fn naive_runs(keys: &[u32]) -> RleBlocks {
    let mut b = RleBlocks::default();
    let mut i = 0;
    while i < keys.len() {
        let mut j = i + 1;
        while j < keys.len() && keys[j] == keys[i] {
            j += 1;
        }
        b.start.push(i as u32);
        b.size.push((j - i) as u32);
        b.key.push(keys[i]);
        i = j;
    }
    b
}

#[test]
fn rle_matches_naive_runs() {
    for &n in &SIZES {
        for (name, keys) in key_cases(n, 77 + n as u64) {
            let blocks = rle_compress(&keys);
            assert_eq!(blocks, naive_runs(&keys), "{name} n={n}");
            assert_eq!(blocks.decode(), keys);
            assert_eq!(blocks.ray_count(), n);
            // The passes one by one.
            let mut flags = vec![0u32; n];
            rle_head_flags(&keys, &mut flags);
            for i in 0..n {
                assert_eq!(flags[i], (i == 0 || keys[i] != keys[i - 1]) as u32);
            }
            let mut ids = vec![0u32; n];
            let count = exclusive_scan(&flags, &mut ids) as usize;
            assert_eq!(count, blocks.len());
            let (mut s, mut z, mut k) = (vec![0; count], vec![0; count], vec![0; count]);
            rle_emit_blocks(&keys, &flags, &ids, &mut s, &mut z, &mut k);
            assert_eq!((s, z, k), (blocks.start.clone(), blocks.size.clone(), blocks.key.clone()));
        }
    }
}

// ---------------------------------------------------------------------------
// Sorts
// ---------------------------------------------------------------------------

#[test]
fn sorts32_equal_stable_sort() {
    for &n in &SIZES {
        for (name, keys) in key_cases(n, 5 + n as u64) {
            let expect_perm = stable_perm32(&keys);
            let expect_keys: Vec<u32> = expect_perm.iter().map(|&i| keys[i as usize]).collect();
            type Sort = fn(&mut [u32], &mut [u32]);
            let sorts: [(&str, Sort); 4] = [
                ("radix", radix_sort_pairs32),
                ("par_radix", par_radix_sort_pairs32),
                ("bitonic", bitonic_sort_pairs32),
                ("radix-generic", radix_sort_pairs::<u32>),
            ];
            for (sname, sort) in sorts {
                for threads in [1, 2, 3] {
                    if threads > 1 && !sname.starts_with("par") && sname != "bitonic" {
                        continue;
                    }
                    let mut k = keys.clone();
                    let mut v: Vec<u32> = (0..n as u32).collect();
                    pool(threads).install(|| sort(&mut k, &mut v));
                    assert_eq!(v, expect_perm, "{sname} {name} n={n} threads={threads}");
                    assert_eq!(k, expect_keys, "{sname} {name} n={n}");
                }
            }
            for alg in SortAlgorithm::ALL {
                let mut k = keys.clone();
                let mut v: Vec<u32> = (0..n as u32).collect();
                sort_pairs32(&mut k, &mut v, alg);
                assert_eq!(v, expect_perm);
            }
        }
    }
}

#[test]
fn radix_sort_carries_arbitrary_values() {
    // Values that are not indices ride along with their keys; stability
    // keeps equal keys in input order.
    let mut rng = Rng::new(9);
    let n = 100_003;
    let keys = random_keys(&mut rng, n, 300);
    let values: Vec<u32> = (0..n).map(|_| rng.u32()).collect();
    let perm = stable_perm32(&keys);
    let expect_v: Vec<u32> = perm.iter().map(|&i| values[i as usize]).collect();
    for sort in [radix_sort_pairs32 as fn(&mut [u32], &mut [u32]), par_radix_sort_pairs32] {
        let (mut k, mut v) = (keys.clone(), values.clone());
        pool(2).install(|| sort(&mut k, &mut v));
        assert_eq!(v, expect_v);
    }
}

#[test]
fn par_radix_large_inputs_take_the_msd_path() {
    // Above the in-cache size (2^17) the parallel sort scatters on the top
    // live digit first and recurses into the buckets; skewed inputs make a
    // bucket too large for the cache.
    let mut rng = Rng::new(4242);
    for n in [131_073usize, 300_007, 1_500_001] {
        let mut cases = key_cases(n, n as u64);
        cases.push((
            "skewed",
            (0..n).map(|_| if rng.below(10) < 9 { rng.u32() & 0x00ff_ffff } else { rng.u32() }).collect(),
        ));
        cases.push(("low-bytes", (0..n).map(|_| rng.u32() & 0x0000_ffff).collect()));
        cases.push(("middle", (0..n).map(|_| rng.u32() & 0x00ff_ff00).collect()));
        for (name, keys) in cases {
            let expect = stable_perm32(&keys);
            for threads in [1, 2, 4] {
                let mut k = keys.clone();
                let mut v: Vec<u32> = (0..n as u32).collect();
                pool(threads).install(|| par_radix_sort_pairs32(&mut k, &mut v));
                assert_eq!(v, expect, "{name} n={n} threads={threads}");
            }
        }
        // 192-bit spec keys (constant word 5 and upper word 4) and 64-bit keys.
        let keys = keys192_cases(n, 9).swap_remove(4).1;
        let expect = stable_perm192(&keys);
        let mut k = keys.clone();
        let mut v: Vec<u32> = (0..n as u32).collect();
        pool(2).install(|| par_radix_sort_pairs192(&mut k, &mut v));
        assert_eq!(v, expect, "192 n={n}");
        let keys: Vec<u64> = (0..n).map(|_| rng.next_u64() >> 20).collect();
        let mut expect: Vec<u32> = (0..n as u32).collect();
        expect.sort_by_key(|&i| keys[i as usize]);
        let mut k = keys.clone();
        let mut v: Vec<u32> = (0..n as u32).collect();
        pool(2).install(|| par_radix_sort_pairs64(&mut k, &mut v));
        assert_eq!(v, expect, "64 n={n}");
    }
}

fn keys192_cases(n: usize, seed: u64) -> Vec<(&'static str, Vec<[u32; 6]>)> {
    let mut rng = Rng::new(seed);
    let palette: Vec<[u32; 6]> =
        (0..7).map(|_| [rng.u32(), rng.u32(), rng.u32(), rng.u32(), rng.u32() & 0xffff, 0]).collect();
    let params = KeyParams::from_aabb(Vec3::ZERO, Vec3::ONE);
    vec![
        ("random", (0..n).map(|_| [rng.u32(), rng.u32(), rng.u32(), rng.u32(), rng.u32(), rng.u32()]).collect()),
        ("palette", (0..n).map(|_| palette[rng.below(7) as usize]).collect()),
        ("one-word", (0..n).map(|_| [0, 0, rng.below(3), 0, 0, 0]).collect()),
        ("equal", vec![[1, 2, 3, 4, 5, 6]; n]),
        (
            "spec",
            (0..n)
                .map(|_| {
                    let o = Vec3::new(rng.f32_in(0.0, 1.0), rng.f32_in(0.0, 1.0), rng.f32_in(0.0, 1.0));
                    key192(&params, o, rng.dir())
                })
                .collect(),
        ),
    ]
}

#[test]
fn sorts192_equal_stable_sort() {
    for &n in &SIZES {
        for (name, keys) in keys192_cases(n, 31 + n as u64) {
            let expect = stable_perm192(&keys);
            type Sort = fn(&mut [[u32; 6]], &mut [u32]);
            let sorts: [(&str, Sort); 3] = [
                ("radix", radix_sort_pairs192),
                ("par_radix", par_radix_sort_pairs192),
                ("bitonic", bitonic_sort_pairs192),
            ];
            for (sname, sort) in sorts {
                let mut k = keys.clone();
                let mut v: Vec<u32> = (0..n as u32).collect();
                pool(2).install(|| sort(&mut k, &mut v));
                assert_eq!(v, expect, "{sname} {name} n={n}");
                let ek: Vec<[u32; 6]> = expect.iter().map(|&i| keys[i as usize]).collect();
                assert_eq!(k, ek);
            }
        }
    }
}

#[test]
fn sorts64_equal_stable_sort() {
    for &n in &SIZES {
        let mut rng = Rng::new(64 + n as u64);
        let keys: Vec<u64> = (0..n).map(|_| rng.next_u64() >> (rng.below(64))).collect();
        let mut expect: Vec<u32> = (0..n as u32).collect();
        expect.sort_by_key(|&i| keys[i as usize]);
        for sort in [radix_sort_pairs64 as fn(&mut [u64], &mut [u32]), par_radix_sort_pairs64] {
            let mut k = keys.clone();
            let mut v: Vec<u32> = (0..n as u32).collect();
            pool(2).install(|| sort(&mut k, &mut v));
            assert_eq!(v, expect, "n={n}");
        }
    }
}

#[test]
fn bitonic_network_steps_sort_any_power_of_two() {
    let mut rng = Rng::new(3);
    for log in 0..12 {
        let m = 1usize << log;
        let mut data: Vec<u64> = (0..m).map(|_| rng.next_u64() % 17).collect();
        let mut expect = data.clone();
        expect.sort();
        for (k, j) in bitonic_steps(m) {
            bitonic_step(&mut data, k, j);
        }
        assert_eq!(data, expect, "m={m}");
        assert_eq!(bitonic_steps(m).count(), (log * (log + 1) / 2) as usize);
    }
    // The parallel step paths (2j above and below a task's size).
    let m = 1 << 17;
    let mut data: Vec<u64> = (0..m).map(|_| rng.next_u64()).collect();
    let mut expect = data.clone();
    expect.sort();
    pool(3).install(|| {
        for (k, j) in bitonic_steps(m) {
            bitonic_step(&mut data, k, j);
        }
    });
    assert_eq!(data, expect);
}

// ---------------------------------------------------------------------------
// Compress-sort-decompress
// ---------------------------------------------------------------------------

#[test]
fn csd_equals_stable_sort() {
    for &n in &SIZES {
        for (name, keys) in key_cases(n, 11 + n as u64) {
            let expect = stable_perm32(&keys);
            for alg in SortAlgorithm::ALL {
                let perm = pool(2).install(|| compress_sort_decompress(&keys, alg));
                assert_eq!(perm, expect, "{alg} {name} n={n}");
                // The phases separately.
                let blocks = csd_compress(&keys);
                let sorted = csd_sort(&blocks, alg);
                assert!(is_permutation(&sorted.block, blocks.len()));
                assert!(sorted.key.windows(2).all(|w| w[0] <= w[1]));
                assert_eq!(csd_decompress(&blocks, &sorted.block), expect);
                assert_eq!(csd_order(&keys, alg), expect);
                assert_eq!(hash32_order(&keys, alg), expect);
            }
        }
    }
}

// ---------------------------------------------------------------------------
// Orders
// ---------------------------------------------------------------------------

fn random_hit_map(rng: &mut Rng, w: u32, h: u32, hit_share: u32) -> Vec<u32> {
    let mut hits = 0;
    (0..w * h)
        .map(|_| {
            if rng.below(100) < hit_share {
                hits += 1;
                hits - 1
            } else {
                u32::MAX
            }
        })
        .collect()
}

/// The `static-3d` order by its definition: every thread of every work
/// group in dispatch order.
fn static_3d_brute(w: u32, h: u32, spp: u32, hit_of_pixel: &[u32]) -> Vec<u32> {
    let mut out = Vec::new();
    let (gw, gh) = (w.div_ceil(8), h.div_ceil(16));
    for gz in 0..spp {
        for gy in 0..gh {
            for gx in 0..gw {
                for ly in 0..16 {
                    for lx in 0..8 {
                        let (x, y) = (gx * 8 + lx, gy * 16 + ly);
                        if x < w && y < h && hit_of_pixel[(y * w + x) as usize] != u32::MAX {
                            out.push(hit_of_pixel[(y * w + x) as usize] * spp + gz);
                        }
                    }
                }
            }
        }
    }
    out
}

#[test]
fn static_3d_is_the_dispatch_order_and_a_permutation() {
    let mut rng = Rng::new(42);
    for (w, h) in [(1, 1), (7, 3), (8, 16), (9, 17), (33, 20), (64, 64), (100, 37)] {
        for spp in [0, 1, 3, 16] {
            for share in [0, 40, 100] {
                let map = random_hit_map(&mut rng, w, h, share);
                let hits = map.iter().filter(|&&m| m != u32::MAX).count();
                let perm = static_3d_order(w, h, spp, &map).unwrap();
                assert!(is_permutation(&perm, hits * spp as usize), "{w}x{h} spp={spp}");
                assert_eq!(perm, static_3d_brute(w, h, spp, &map));
            }
        }
    }
    assert_eq!(static_1d_order(5), [0, 1, 2, 3, 4]);
}

#[test]
fn hit_map_errors() {
    assert!(matches!(static_3d_order(2, 2, 1, &[0, 1, 2]), Err(OrderError::HitMapSize { got: 3, .. })));
    assert!(matches!(
        static_3d_order(2, 1, 1, &[1, 0]),
        Err(OrderError::HitMapOrder { pixel: 0, got: 1, expected: 0 })
    ));
    assert_eq!(hit_count(3, 1, &[u32::MAX, 0, 1]), Ok(2));
    assert!(matches!(slot_count(1 << 20, 1 << 13), Err(OrderError::TooManySlots { .. })));
    let rays = vec![AoRay::default(); 3];
    assert!(matches!(
        order_rays(Order::Hash32, SortAlgorithm::Radix, &rays, 2, 1, 2, &[0, 1]),
        Err(OrderError::RayCount { got: 3, hits: 2, spp: 2 })
    ));
}

/// A frame's worth of fake rays: each hit pixel has an origin on a surface
/// patch, and its N samples share it; some samples are below the surface.
fn fake_frame(rng: &mut Rng, w: u32, h: u32, spp: u32) -> (Vec<u32>, Vec<AoRay>) {
    let map = random_hit_map(rng, w, h, 70);
    let mut rays = Vec::new();
    let mut hit = 0;
    for p in 0..w * h {
        if map[p as usize] == u32::MAX {
            continue;
        }
        let (x, y) = ((p % w) as f32, (p / w) as f32);
        let origin = [x * 0.01, y * 0.01, (x * 0.3).sin() * 0.05];
        for _ in 0..spp {
            let d = rng.dir();
            let t_max = if rng.below(10) == 0 { 0.0 } else { 0.5 };
            rays.push(AoRay { origin, t_max, dir: d.to_array(), hit });
        }
        hit += 1;
    }
    (map, rays)
}

#[test]
fn order_rays_gives_permutations_and_agrees_across_sorts() {
    let mut rng = Rng::new(2024);
    for (w, h, spp) in [(1, 1, 1), (5, 4, 3), (37, 23, 8), (64, 48, 16)] {
        let (map, rays) = fake_frame(&mut rng, w, h, spp);
        let n = rays.len();
        let params = KeyParams::from_rays(&rays);
        let mut k32 = vec![0u32; n];
        keys_hash32(&params, &rays, &mut k32);
        let mut k192 = vec![[0u32; 6]; n];
        keys_hash192(&params, &rays, &mut k192);
        for order in Order::ALL {
            let mut perms = Vec::new();
            for alg in SortAlgorithm::ALL {
                let r = order_rays(order, alg, &rays, w, h, spp, &map).unwrap();
                assert!(is_permutation(&r.perm, n), "{order} {alg}");
                perms.push(r.perm);
            }
            assert_eq!(perms[0], perms[1], "{order}: radix and bitonic differ");
            let expect = match order {
                Order::Static1d => static_1d_order(n),
                Order::Static3d => static_3d_order(w, h, spp, &map).unwrap(),
                Order::Hash32 | Order::Csd32 => stable_perm32(&k32),
                Order::Hash192 => stable_perm192(&k192),
                // `coherent-gen` makes the same permutation in one pass.
                Order::TileSort | Order::CoherentGen => {
                    // Stable by (tile of 2,048 slots, top 4 bits of the octahedral key).
                    let mut oct = vec![0u32; n];
                    keys_zoo32(&params, KeyFamily::Octahedral, &rays, &mut oct);
                    let mut perm: Vec<u32> = (0..n as u32).collect();
                    perm.sort_by_key(|&s| (s / 2048, oct[s as usize] >> 28));
                    perm
                }
            };
            assert_eq!(perms[0], expect, "{order}");
        }
        let perm = stable_perm32(&k32);
        let mut out = vec![AoRay::default(); n];
        gather(&rays, &perm, &mut out);
        for i in 0..n {
            assert_eq!(out[i], rays[perm[i] as usize]);
        }
    }
}

// ---------------------------------------------------------------------------
// Keys: hand-worked values
// ---------------------------------------------------------------------------

fn bins(d: Vec3) -> (u32, u32) {
    (theta_bin16(d), phi_bin16(d))
}

#[test]
fn direction_bins_of_special_directions() {
    let s = std::f32::consts::FRAC_1_SQRT_2;
    // (direction, theta bin, phi bin), by exact math with an edge in the upper bin.
    let cases: &[([f32; 3], u32, u32)] = &[
        ([0.0, 0.0, 1.0], 0, 8),      // theta 0; atan2(+0, +0) = +0 -> (0 + pi)/(2pi)*16 = 8
        ([0.0, 0.0, -1.0], 15, 8),    // theta pi -> min(15, 16) = 15
        ([-0.0, 0.0, 1.0], 0, 15),    // atan2(+0, -0) = +pi -> min(15, 16)
        ([-0.0, -0.0, 1.0], 0, 0),    // atan2(-0, -0) = -pi -> 0
        ([0.0, -0.0, -1.0], 15, 8),   // atan2(-0, +0) = -0 -> 8
        ([1.0, 0.0, 0.0], 8, 8),      // theta pi/2 -> 8 (edge 8, cos = 0 exactly)
        ([1.0, -0.0, 0.0], 8, 8),     // atan2(-0, 1) = -0 -> 8
        ([-1.0, 0.0, 0.0], 8, 15),    // phi = +pi -> 15
        ([-1.0, -0.0, 0.0], 8, 0),    // phi = -pi -> 0
        ([0.0, 1.0, 0.0], 8, 12),     // phi = pi/2 -> 1.5pi/2pi*16 = 12
        ([0.0, -1.0, 0.0], 8, 4),     // phi = -pi/2 -> 0.5pi/2pi*16 = 4
        ([-0.0, -1.0, -0.0], 8, 4),   // signs of zeros do not matter off the y = 0 line
        ([s, s, 0.0], 8, 10),         // phi = pi/4 exactly (x == y) -> 10
        ([-s, s, 0.0], 8, 14),        // 3pi/4 -> 14
        ([-s, -s, 0.0], 8, 2),        // -3pi/4 -> 2
        ([s, -s, 0.0], 8, 6),         // -pi/4 -> 6
        ([0.0, s, s], 4, 12),         // z = f32(cos pi/4) = edge 4 exactly -> 4
        ([0.0, -s, -s], 12, 4),       // z = -f32(cos pi/4) = edge 12 -> 12
        ([0.0, 0.0, 0.0], 8, 8),      // degenerate: z = 0 -> 8, atan2(0, 0) = 0 -> 8
        ([-1.0, 1e-30, 0.0], 8, 15),  // phi = pi - 1e-30
        ([-1.0, -1e-30, 0.0], 8, 0),  // phi = -pi + 1e-30
        ([1.0, 1e-30, 0.0], 8, 8),    // phi = +1e-30
        ([1.0, -1e-30, 0.0], 8, 7),   // phi = -1e-30: bin 7 (the f32 reference rounds phi + pi to pi: 8)
        ([1e-30, 1e-30, 1.0], 0, 10), // tiny x = y near the pole: phi = pi/4
        ([0.0, 0.0, 1.5], 0, 8),      // |z| > 1 is clamped by the reference
        ([0.0, 0.0, -1.5], 15, 8),
    ];
    for &(d, theta, phi) in cases {
        let d = Vec3::from_array(d);
        assert_eq!(bins(d), (theta, phi), "{d:?}");
        // The generic functions at 16 bins and the table type agree.
        assert_eq!((theta_bin(d, 16), phi_bin(d, 16)), (theta, phi));
        let t = DirBins::new(16).unwrap();
        assert_eq!((t.theta_bin(d), t.phi_bin(d)), (theta, phi));
    }
    // The directions off the edges agree with the f32 reference.
    for d in [[0.0, 0.0, 1.0], [0.0, 0.0, -1.0], [-1.0, 0.0, 0.0], [-1.0, -0.0, 0.0], [1.0, 0.0, 0.0]] {
        let d = Vec3::from_array(d);
        assert_eq!(phi_bin_reference(d, 16), phi_bin16(d), "{d:?}");
        assert_eq!(theta_bin_reference(d, 16), theta_bin16(d), "{d:?}");
    }
    // NaN: theta 0 (no comparison holds).
    assert_eq!(theta_bin16(Vec3::new(0.0, 0.0, f32::NAN)), 0);
}

#[test]
fn key32_hand_worked() {
    // AABB [0,0,0]-[2,4,8]: inv_extent = (0.5, 0.25, 0.125), exact.
    let p = KeyParams::from_aabb(Vec3::ZERO, Vec3::new(2.0, 4.0, 8.0));
    assert_eq!(p.inv_extent, [0.5, 0.25, 0.125]);
    let s = std::f32::consts::FRAC_1_SQRT_2;

    // o = (1,1,1): t = (0.5, 0.25, 0.125), q = (128, 64, 32)
    //   x bit 7 -> key bit 21, y bit 6 -> 19, z bit 5 -> 17: 0x2A0000
    // d = +z: theta 0, phi 8 = 0b1000 -> phi bit 3 -> key bit 24 + 6 = 30
    assert_eq!(key32(&p, Vec3::ONE, Vec3::Z), 0x402A_0000);

    // o = max: q = 255 per axis -> 0xFFFFFF
    // d = (-1, +0, 0): theta 8 (bit 3 -> key bit 31), phi 15 (bits 24, 26, 28, 30)
    //   upper byte 0x80 | 0x55 = 0xD5
    assert_eq!(key32(&p, Vec3::new(2.0, 4.0, 8.0), Vec3::new(-1.0, 0.0, 0.0)), 0xD5FF_FFFF);

    // o = min: origin 0. d = -y: theta 8 -> bit 31, phi 4 = 0b0100 -> bit 24 + 4 = 28
    assert_eq!(key32(&p, Vec3::ZERO, Vec3::new(0.0, -1.0, 0.0)), 0x9000_0000);

    // o = (0.25, 1.5, 5): t = (0.125, 0.375, 0.625), q = (32, 96, 160)
    //   x 32 = bit 5 -> 15; y 96 = bits 5, 6 -> 16, 19; z 160 = bits 5, 7 -> 17, 23
    //   origin = 0x8000 + 0x10000 + 0x20000 + 0x80000 + 0x800000 = 0x8B8000
    // d = (s, s, 0): theta 8 = 0b1000, phi 10 = 0b1010
    //   phi bit 1 -> 26, phi bit 3 -> 30, theta bit 3 -> 31: 0xC4000000
    assert_eq!(key32(&p, Vec3::new(0.25, 1.5, 5.0), Vec3::new(s, s, 0.0)), 0xC48B_8000);

    // Below the AABB and above it clamp to the faces.
    assert_eq!(key32(&p, Vec3::splat(-5.0), Vec3::Z) & 0xFF_FFFF, 0);
    assert_eq!(key32(&p, Vec3::splat(50.0), Vec3::Z) & 0xFF_FFFF, 0xFF_FFFF);
    // The reference agrees on all of these.
    for (o, d) in [
        (Vec3::ONE, Vec3::Z),
        (Vec3::new(2.0, 4.0, 8.0), Vec3::new(-1.0, 0.0, 0.0)),
        (Vec3::new(0.25, 1.5, 5.0), Vec3::new(0.6, 0.0, 0.8)),
    ] {
        assert_eq!(key32(&p, o, d), key32_reference(Vec3::ZERO, Vec3::new(2.0, 4.0, 8.0), o, d));
    }
}

#[test]
fn origin_faces_and_flat_axes() {
    let (min, max) = (Vec3::new(-1.0, 2.0, 3.0), Vec3::new(1.5, 2.0, 7.0)); // y has zero extent
    let p = KeyParams::from_aabb(min, max);
    assert_eq!(p.inv_extent[1], 0.0);
    assert_eq!(translate(&p, min), [0.0, 0.0, 0.0]);
    assert_eq!(translate(&p, max), [1.0, 0.0, 1.0]);
    assert_eq!(translate(&p, Vec3::new(1.5, 100.0, 7.0)), [1.0, 0.0, 1.0]);
    assert_eq!(translate(&p, Vec3::new(f32::NAN, f32::INFINITY, 3.0)), [0.0, 0.0, 0.0]);
    // 32-bit: min face -> 0 per axis, max face -> 255 (x, z) and 0 (flat y).
    let k = key32(&p, max, Vec3::Z) & 0xFF_FFFF;
    assert_eq!(k, morton3(255, 0, 255));
    assert_eq!(key32(&p, min, Vec3::Z) & 0xFF_FFFF, 0);
    // 192-bit: max face -> 2^24 - 1.
    let c = key192_components(&p, max, Vec3::Z);
    assert_eq!(&c[..3], &[(1 << 24) - 1, 0, (1 << 24) - 1]);
    // Direction components: -1 -> 0, +1 -> 2^21 - 1 (clamped), 0 -> 2^20.
    let c = key192_components(&p, min, Vec3::new(-1.0, 0.0, 1.0));
    assert_eq!(&c[3..], &[0, 1 << 20, (1 << 21) - 1]);
    // Degenerate and non-finite AABBs.
    let p = KeyParams::from_aabb(Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
    assert_eq!(p.inv_extent, [0.0; 3]);
    let p = KeyParams::from_aabb(Vec3::ZERO, Vec3::new(f32::MAX, 1e-45, 1.0));
    assert_eq!(p.inv_extent, [1.0 / f32::MAX, 0.0, 1.0]); // 1/1e-45 overflows -> 0
    assert_eq!(ray_aabb(&[]), (Vec3::INFINITY, Vec3::NEG_INFINITY));
}

#[test]
fn ray_aabb_covers_all_slots() {
    let mut rng = Rng::new(8);
    for &n in &SIZES[1..] {
        let rays: Vec<AoRay> = (0..n)
            .map(|i| AoRay {
                origin: [rng.f32_in(-3.0, 3.0), rng.f32_in(0.0, 1.0), rng.f32_in(-9.0, -8.0)],
                t_max: if i % 3 == 0 { 0.0 } else { 1.0 },
                dir: [0.0, 0.0, 1.0],
                hit: 0,
            })
            .collect();
        let (lo, hi) = ray_aabb(&rays);
        let mut elo = [f32::INFINITY; 3];
        let mut ehi = [f32::NEG_INFINITY; 3];
        for r in &rays {
            for a in 0..3 {
                elo[a] = elo[a].min(r.origin[a]);
                ehi[a] = ehi[a].max(r.origin[a]);
            }
        }
        assert_eq!((lo.to_array(), hi.to_array()), (elo, ehi));
    }
}

#[test]
fn key192_hand_worked() {
    let p = KeyParams::from_aabb(Vec3::ZERO, Vec3::ONE);
    // o = (0.5, 0, 0): x = 0.5 * 2^24 = 2^23 -> bit 23 of component 0
    //   -> global bit 6 * 23 = 138 -> word 4, bit 10 = 0x400.
    // d = (-1, -1, -1): (d + 1) / 2 = 0 -> direction components 0.
    assert_eq!(key192(&p, Vec3::new(0.5, 0.0, 0.0), Vec3::splat(-1.0)), [0, 0, 0, 0, 0x400, 0]);
    // d = +x: component 3 = 2^21 clamped to 2^21 - 1 (bits 0..21 set)
    //   -> global bits 3 + 6i, i = 0..21: word 0 bits 3, 9, 15, 21, 27 = 0x08208208,
    //   word 1 bits 1, 7, 13, 19, 25, 31 = 0x82082082, word 2 bits 5, 11, 17, 23, 29 = 0x20820820,
    //   word 3 bits 3, 9, 15, 21, 27 = 0x08208208 (i = 16..21).
    // d.y = d.z = 0 -> 0.5 * 2^21 = 2^20: bit 20 of components 4, 5 -> global 124, 125
    //   -> word 3 bits 28, 29 = 0x30000000.
    let expect = [0x0820_8208, 0x8208_2082, 0x2082_0820, 0x3820_8208, 0x400, 0];
    assert_eq!(key192(&p, Vec3::new(0.5, 0.0, 0.0), Vec3::X), expect);
    assert_eq!(collect_bits6_reference(&key192_components(&p, Vec3::new(0.5, 0.0, 0.0), Vec3::X)), expect);
    // o = max: all 24 bits of components 0..3 and d = -z: component 5 = 0, x = y = 2^20.
    let k = key192(&p, Vec3::ONE, -Vec3::Z);
    let c = [(1 << 24) - 1, (1 << 24) - 1, (1 << 24) - 1, 1 << 20, 1 << 20, 0];
    assert_eq!(k, collect_bits6_reference(&c));
    assert_eq!(k[5], 0);
    assert_eq!(k[4] >> 13, 0);
    // Ordering: word 5 most significant.
    use std::cmp::Ordering::*;
    assert_eq!(key192_cmp(&[u32::MAX, 0, 0, 0, 0, 0], &[0, 0, 0, 0, 0, 1]), Less);
    assert_eq!(key192_cmp(&[0, 2, 0, 0, 0, 0], &[u32::MAX, 1, 0, 0, 0, 0]), Greater);
    assert_eq!(key192_cmp(&[1; 6], &[1; 6]), Equal);
}

#[test]
fn collect_bits_matches_the_paper_loop() {
    let mut rng = Rng::new(192);
    for _ in 0..100_000 {
        let c = [rng.u32(), rng.u32(), rng.u32(), rng.u32(), rng.u32(), rng.u32()];
        assert_eq!(collect_bits6(&c), collect_bits6_reference(&c));
        let c = [rng.below(1 << 24), rng.below(1 << 24), rng.below(1 << 24), rng.below(1 << 21), rng.below(1 << 21), 0];
        assert_eq!(collect_bits6(&c), collect_bits6_reference(&c));
    }
    for i in 0..32 {
        for comp in 0..6 {
            let mut c = [0u32; 6];
            c[comp] = 1 << i;
            let g = comp + 6 * i;
            let mut expect = [0u32; 6];
            expect[g >> 5] = 1 << (g & 31);
            assert_eq!(collect_bits6(&c), expect, "component {comp} bit {i}");
        }
    }
}

#[test]
fn interleave_u64() {
    let mut rng = Rng::new(1);
    for _ in 0..10_000 {
        let v = rng.next_u64() & 0x1f_ffff;
        let mut s = 0u64;
        for i in 0..21 {
            s |= ((v >> i) & 1) << (3 * i);
        }
        assert_eq!(part1by2_u64(v), s);
        let v = rng.u32() & 0xffff;
        let mut s = 0u32;
        for i in 0..16 {
            s |= ((v >> i) & 1) << (2 * i);
        }
        assert_eq!(part1by1_u32(v), s);
    }
}

// ---------------------------------------------------------------------------
// Keys against the reference formulas
// ---------------------------------------------------------------------------

/// Distance of `x` to the nearest integer.
fn edge_distance(x: f64) -> f64 {
    (x - x.round()).abs()
}

fn theta_exact(d: Vec3) -> f64 {
    (d.z as f64).clamp(-1.0, 1.0).acos() / std::f64::consts::PI
}

fn phi_exact(d: Vec3) -> f64 {
    ((d.y as f64).atan2(d.x as f64) + std::f64::consts::PI) / (2.0 * std::f64::consts::PI)
}

#[test]
fn key32_matches_reference_on_random_rays() {
    let mut rng = Rng::new(0x5eed);
    let (min, max) = (Vec3::new(-3.7, 0.25, -100.0), Vec3::new(12.1, 0.75, 250.5));
    let p = KeyParams::from_aabb(min, max);
    let n = 1_000_000;
    let mut mismatches = 0;
    let mut by_field = [0u32; 5];
    for _ in 0..n {
        let o = Vec3::new(rng.f32_in(min.x, max.x), rng.f32_in(min.y, max.y), rng.f32_in(min.z, max.z));
        let d = rng.dir();
        let (a, b) = (key32(&p, o, d), key32_reference(min, max, o, d));
        if a == b {
            continue;
        }
        mismatches += 1;
        // Exactly one field differs, by one, and it lies within rounding of an edge.
        let field = |k: u32, f: usize| -> u32 {
            let mut v = 0;
            if f < 3 {
                for i in 0..8 {
                    v |= ((k >> (3 * i + f)) & 1) << i;
                }
            } else {
                for i in 0..4 {
                    v |= ((k >> (24 + 2 * i + (f - 3))) & 1) << i;
                }
            }
            v
        };
        let diff: Vec<usize> = (0..5).filter(|&f| field(a, f) != field(b, f)).collect();
        assert_eq!(diff.len(), 1, "{o:?} {d:?}: {a:08x} vs {b:08x}");
        let f = diff[0];
        by_field[f] += 1;
        assert_eq!(field(a, f).abs_diff(field(b, f)), 1);
        let x = match f {
            0..=2 => {
                let (o, lo, hi) = (o.to_array()[f] as f64, min.to_array()[f] as f64, max.to_array()[f] as f64);
                (o - lo) / (hi - lo) * 256.0
            }
            3 => phi_exact(d) * 16.0,
            _ => theta_exact(d) * 16.0,
        };
        assert!(edge_distance(x) < 1e-4, "field {f} of {o:?} {d:?} is {x}, not near an edge");
    }
    eprintln!("key32 vs reference: {mismatches} of {n} differ (by field x, y, z, phi, theta: {by_field:?})");
    // The differences come from the division of the reference against the
    // multiply by the host's reciprocal (about 1e-5 of the rays per axis of
    // non-power-of-two extent); the direction bins agree here.
    assert!(mismatches <= 30, "{mismatches} mismatches");
    assert!(by_field[3] + by_field[4] <= 2, "direction mismatches {by_field:?}");
}

#[test]
fn direction_bins_match_exact_math_except_on_edges() {
    // Against f64 acos/atan2 (far more accurate than the f32 reference):
    // every difference is one bin and within 1e-5 of an edge.
    let mut rng = Rng::new(77);
    for bins in [1u32, 2, 4, 16, 64, 256] {
        let t = DirBins::new(bins).unwrap();
        let n = if bins == 16 { 4_000_000 } else { 300_000 };
        let mut off = 0;
        for i in 0..n {
            let d = if i % 4 == 3 {
                // Directions on phi edges and theta edges, rounded to f32.
                let j = rng.below(bins.max(1)) as f64;
                let a = -std::f64::consts::PI + 2.0 * std::f64::consts::PI * j / bins as f64;
                let th = std::f64::consts::PI * rng.below(bins + 1) as f64 / bins as f64;
                Vec3::new((th.sin() * a.cos()) as f32, (th.sin() * a.sin()) as f32, th.cos() as f32)
            } else {
                rng.dir()
            };
            let on_edge = i % 4 == 3;
            let (th, ph) = (t.theta_bin(d), t.phi_bin(d));
            assert!(th < bins && ph < bins);
            if bins == 16 {
                assert_eq!((th, ph), bins_of(d));
            }
            let te = theta_exact(d) * bins as f64;
            let pe = phi_exact(d) * bins as f64;
            let (te_bin, pe_bin) = ((te.floor() as u32).min(bins - 1), (pe.floor() as u32).min(bins - 1));
            if th != te_bin {
                off += !on_edge as u32;
                assert_eq!(th.abs_diff(te_bin), 1, "theta {d:?} bins {bins}");
                // Within rounding of the f32 edge constant, in z (theta is
                // ill-conditioned in z near the poles).
                let edge_z = (std::f64::consts::PI * te.round() / bins as f64).cos();
                assert!((d.z as f64 - edge_z).abs() < 1e-7, "theta {d:?} {te}");
            }
            if ph != pe_bin {
                off += !on_edge as u32;
                assert_eq!(ph.abs_diff(pe_bin), 1, "phi {d:?} bins {bins}");
                assert!(edge_distance(pe) < 1e-5, "phi {d:?} {pe}");
            }
        }
        eprintln!("{bins} bins: {off} of {} random directions differ from f64 math (on edges)", n - n / 4);
    }
}

fn bins_of(d: Vec3) -> (u32, u32) {
    (theta_bin16(d), phi_bin16(d))
}

#[test]
fn direction_bins_match_f32_reference() {
    // The spec's literal f32 formulas: a handful of edge cases differ.
    let mut rng = Rng::new(78);
    let n = 2_000_000;
    let mut off = 0;
    for _ in 0..n {
        let d = rng.dir();
        let (th, ph) = bins_of(d);
        let (rt, rp) = (theta_bin_reference(d, 16), phi_bin_reference(d, 16));
        if (th, ph) != (rt, rp) {
            off += 1;
            assert!(th.abs_diff(rt) + ph.abs_diff(rp) == 1, "{d:?}");
            assert!(edge_distance(theta_exact(d) * 16.0).min(edge_distance(phi_exact(d) * 16.0)) < 1e-4);
        }
    }
    eprintln!("direction bins vs f32 reference: {off} of {n} differ");
    assert!(off <= 20);
}

#[test]
fn split_and_wide_keys() {
    let mut rng = Rng::new(5);
    let (min, max) = (Vec3::new(-1.0, -2.0, -3.0), Vec3::new(1.0, 2.0, 3.0));
    let p = KeyParams::from_aabb(min, max);
    let spec = KeySplit::spec();
    let other = KeySplit::new(10, 1).unwrap();
    let b256 = DirBins::new(256).unwrap();
    for _ in 0..20_000 {
        let o = Vec3::new(rng.f32_in(-1.0, 1.0), rng.f32_in(-2.0, 2.0), rng.f32_in(-3.0, 3.0));
        let d = rng.dir();
        let k = key32(&p, o, d);
        assert_eq!(spec.key(&p, o, d), k);
        assert_eq!(key_split32(&p, o, d, 8, 4), k);
        // (10, 1): 30 origin bits, phi sign-half in bit 30, theta hemisphere in bit 31.
        let t = translate(&p, o);
        let k10 = other.key(&p, o, d);
        assert_eq!(k10 & 0x3fff_ffff, morton3(quantize(t[0], 10), quantize(t[1], 10), quantize(t[2], 10)));
        assert_eq!(k10 >> 30, morton2(phi_bin16(d) / 8, theta_bin16(d) / 8));
        // (0, 0): every key 0.
        assert_eq!(key_split32(&p, o, d, 0, 0), 0);
        // 64-bit key: 16-bit axes and 256 bins.
        let k64 = key64_with(&p, &b256, o, d);
        let q = |a: usize| part1by2_u64(quantize(t[a], 16) as u64);
        assert_eq!(k64 & ((1 << 48) - 1), q(0) | q(1) << 1 | q(2) << 2);
        assert_eq!((k64 >> 48) as u32, morton2(b256.phi_bin(d), b256.theta_bin(d)));
        // Coarser bins are the high bits of finer ones (edges nest), except on edges.
        assert_eq!(b256.theta_bin(d) / 16, theta_bin16(d));
    }
    assert!(matches!(KeySplit::new(8, 5), Err(KeyError::SplitTooWide { .. })));
    assert!(matches!(KeySplit::new(11, 0), Err(KeyError::SplitTooWide { .. })));
    assert!(KeySplit::new(0, 16).is_ok());
    assert!(matches!(DirBins::new(12), Err(KeyError::BadBinCount(12))));
    assert!(matches!(DirBins::new(0), Err(KeyError::BadBinCount(0))));
    let rays: Vec<AoRay> = (0..1000)
        .map(|_| AoRay { origin: [rng.f32_in(-1.0, 1.0), 0.0, 0.0], t_max: 1.0, dir: rng.dir().to_array(), hit: 0 })
        .collect();
    let mut a = vec![0u32; 1000];
    let mut b = vec![0u32; 1000];
    keys_hash32(&p, &rays, &mut a);
    keys_split32(&p, &spec, &rays, &mut b);
    assert_eq!(a, b);
    let mut w = vec![0u64; 1000];
    keys_hash64(&p, &rays, &mut w);
    for (r, &k) in rays.iter().zip(&w) {
        assert_eq!(k, key64(&p, r.origin(), r.dir()));
    }
    let mut w192 = vec![[0u32; 6]; 1000];
    keys_hash192(&p, &rays, &mut w192);
    for (r, k) in rays.iter().zip(&w192) {
        assert_eq!(*k, key192(&p, r.origin(), r.dir()));
    }
}

// ---------------------------------------------------------------------------
// Timing (not asserted): cargo test --release -p rayorder-core --test reorder -- --ignored --nocapture
// ---------------------------------------------------------------------------

#[test]
#[ignore = "timing; run in release with --ignored --nocapture"]
fn time_radix_sorts_16m() {
    let n = 1 << 24; // 16.7M pairs
    let mut rng = Rng::new(16);
    let keys: Vec<u32> = (0..n).map(|_| rng.u32()).collect();
    let values: Vec<u32> = (0..n as u32).collect();
    let reference = stable_perm32(&keys);
    // Process CPU time (user + system, all threads) from /proc, ms; 0 where unavailable.
    let cpu_ms = || -> f64 {
        let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
        let f: Vec<f64> =
            stat.rsplit(')').next().unwrap_or("").split_whitespace().map(|x| x.parse().unwrap_or(0.0)).collect();
        if f.len() > 12 {
            (f[11] + f[12]) * 10.0 // clock ticks of 10 ms
        } else {
            0.0
        }
    };
    let time = |name: &str, threads: usize, sort: fn(&mut [u32], &mut [u32]), rounds: usize| {
        let pool = pool(threads);
        let (mut best, mut best_cpu) = (f64::MAX, f64::MAX);
        for _ in 0..rounds {
            let (mut k, mut v) = (keys.clone(), values.clone());
            let (t, c) = (std::time::Instant::now(), cpu_ms());
            pool.install(|| sort(&mut k, &mut v));
            best = best.min(t.elapsed().as_secs_f64() * 1e3);
            best_cpu = best_cpu.min(cpu_ms() - c);
            assert_eq!(v, reference);
        }
        println!("{name:24} {threads} thread(s), {n} random pairs: best of {rounds} {best:8.1} ms wall, {best_cpu:6.0} ms cpu");
    };
    time("radix_sort_pairs32", 1, radix_sort_pairs32, 5);
    time("par_radix_sort_pairs32", 1, par_radix_sort_pairs32, 5);
    time("par_radix_sort_pairs32", 2, par_radix_sort_pairs32, 5);
    time("par_radix_sort_pairs32", 4, par_radix_sort_pairs32, 5);
    let mut scratch = RadixScratch::new();
    let pool2 = pool(2);
    let mut best = f64::MAX;
    for _ in 0..5 {
        let (mut k, mut v) = (keys.clone(), values.clone());
        let t = std::time::Instant::now();
        pool2.install(|| par_radix_sort_pairs_with(&mut k, &mut v, &mut scratch));
        best = best.min(t.elapsed().as_secs_f64() * 1e3);
        assert_eq!(v, reference);
    }
    println!("par_radix_sort_pairs_with 2 thread(s), warm scratch: best of 5 {best:8.1} ms wall");
    time("bitonic_sort_pairs32", 2, bitonic_sort_pairs32, 1);
}

#[test]
fn study_keys_order_by_their_key_with_both_sorts() {
    use rayorder_core::settings::SortKey;
    let mut rng = Rng::new(77);
    for (w, h, spp) in [(1, 1, 1), (37, 23, 8)] {
        let (map, rays) = fake_frame(&mut rng, w, h, spp);
        let n = rays.len();
        let params = KeyParams::from_rays(&rays);
        for key in SortKey::STUDY.into_iter().chain(SortKey::FAMILIES) {
            let expect = match key {
                SortKey::Family { family, wide: true } => {
                    let mut k = vec![0u64; n];
                    keys_zoo64(&params, family, &rays, &mut k);
                    let mut perm: Vec<u32> = (0..n as u32).collect();
                    perm.sort_by_key(|&i| k[i as usize]);
                    perm
                }
                SortKey::Family { family, wide: false } => {
                    let mut k = vec![0u32; n];
                    keys_zoo32(&params, family, &rays, &mut k);
                    stable_perm32(&k)
                }
                SortKey::Key64 => {
                    let mut k = vec![0u64; n];
                    keys_hash64(&params, &rays, &mut k);
                    let mut perm: Vec<u32> = (0..n as u32).collect();
                    perm.sort_by_key(|&i| k[i as usize]);
                    perm
                }
                SortKey::Split32 { origin_bits, dir_bits } => {
                    let split = KeySplit::new(origin_bits as u32, dir_bits as u32).unwrap();
                    let mut k = vec![0u32; n];
                    keys_split32(&params, &split, &rays, &mut k);
                    stable_perm32(&k)
                }
                SortKey::Leaf { .. } => unreachable!("the study and the families hold no leaf key"),
            };
            for alg in SortAlgorithm::ALL {
                let r = order_rays_keyed(Order::Hash32, alg, key, &rays, w, h, spp, &map).unwrap();
                assert_eq!(r.perm, expect, "hash32 {alg} key {key}");
                let csd = order_rays_keyed(Order::Csd32, alg, key, &rays, w, h, spp, &map);
                if key.is_wide() {
                    assert!(csd.is_err(), "csd32 must refuse the 64-bit key {key}");
                } else {
                    assert_eq!(csd.unwrap().perm, expect, "csd32 {alg} key {key}");
                }
            }
        }
    }
}

#[test]
fn sort_key_names_round_trip_and_bad_splits_are_refused() {
    use rayorder_core::settings::SortKey;
    for key in SortKey::STUDY.into_iter().chain(SortKey::FAMILIES).chain(SortKey::LEAVES) {
        assert_eq!(key.name().parse::<SortKey>().unwrap(), key);
    }
    assert_eq!(SortKey::LEAVES.map(|k| k.name()), ["leaf-32", "leaf-64"]);
    // Rays alone carry no leaf: the orders that read the key refuse it.
    let mut rng = Rng::new(5);
    let (map, rays) = fake_frame(&mut rng, 5, 4, 2);
    for key in SortKey::LEAVES {
        for order in [Order::Hash32, Order::Csd32] {
            let r = order_rays_keyed(order, SortAlgorithm::Radix, key, &rays, 5, 4, 2, &map);
            assert!(r.is_err(), "{order} {key}");
        }
        assert!(order_rays_keyed(Order::Static1d, SortAlgorithm::Radix, key, &rays, 5, 4, 2, &map).is_ok());
    }
    assert_eq!(SortKey::SPEC.name(), "24+8");
    assert_eq!(SortKey::FAMILIES[7].name(), "two-point-64");
    let bad_names = ["", "24", "25+8", "24+7", "33+0", "12+20", "30+4", "x+y", "64+0"];
    let bad_families = ["octant-64", "octahedral-64", "two-point-16", "two-point", "origin-", "-32", "leaf-16", "leaf"];
    for bad in bad_names.into_iter().chain(bad_families) {
        assert!(bad.parse::<SortKey>().is_err(), "{bad} must be refused");
    }
}

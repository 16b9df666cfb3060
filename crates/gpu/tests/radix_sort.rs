//! The GPU radix sort (`shaders/radix_sort.wgsl`) against its CPU twins
//! `rayorder_core::sort::radix_sort_pairs32` / `radix_sort_pairs192`, on
//! lavapipe in CI (and again there at subgroup widths 4 and 16, see
//! `.ci/run`): key distributions x sizes, the permutation (so stability:
//! equal keys keep their index order) and the keys must equal the twin's
//! exactly, the digit passes that ran must be the digits that vary, the
//! buffers' elements past `n` are left alone, and the sort's scratch is
//! filled with noise first, so no pass relies on zeroed memory.

use rayorder_core::sort::{radix_passes, radix_sort_pairs192, radix_sort_pairs32};
use rayorder_gpu::context::test_context;
use rayorder_gpu::kernel::{read_buffer, storage, storage_init, PassTimer};
use rayorder_gpu::passes::radix::{RadixSort, SPEC192_WORDS, WG};
use rayorder_gpu::passes::{SortPairs192, SortPairs32};
use rayorder_gpu::GpuContext;

mod support;
use support::Rng;

/// The key distributions of the table.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Keys {
    Random,
    AllEqual,
    Sorted,
    Reversed,
    FewDistinct,
    OneVaryingBit,
    /// Every key the same non-zero word: every digit constant.
    AllDigitsConstant,
    /// Random keys whose low 8 bits are one constant.
    LowByteConstant,
    /// Random low 12 bits (two upper digits constant).
    Low12Bits,
}

const ALL_KEYS: [Keys; 9] = [
    Keys::Random,
    Keys::AllEqual,
    Keys::Sorted,
    Keys::Reversed,
    Keys::FewDistinct,
    Keys::OneVaryingBit,
    Keys::AllDigitsConstant,
    Keys::LowByteConstant,
    Keys::Low12Bits,
];

fn make_keys(kind: Keys, n: usize, seed: u64) -> Vec<u32> {
    let mut rng = Rng::new(seed);
    let mut keys: Vec<u32> = (0..n)
        .map(|_| match kind {
            Keys::Random | Keys::Sorted | Keys::Reversed => rng.next(),
            Keys::AllEqual => 0,
            Keys::FewDistinct => rng.below(5).wrapping_mul(0x0101_0101),
            Keys::OneVaryingBit => 0x5a00_0000 | ((rng.next() & 1) << 19),
            Keys::AllDigitsConstant => 0xdead_beef,
            Keys::LowByteConstant => (rng.next() & !0xff) | 0x2a,
            Keys::Low12Bits => rng.below(4096),
        })
        .collect();
    match kind {
        Keys::Sorted => keys.sort_unstable(),
        Keys::Reversed => keys.sort_unstable_by(|a, b| b.cmp(a)),
        _ => {}
    }
    keys
}

/// Random payloads (so stability is checked against values that are not
/// the index), or the identity.
fn make_values(n: usize, seed: u64) -> Vec<u32> {
    let mut rng = Rng::new(seed ^ 0x55);
    (0..n).map(|i| if seed % 2 == 0 { i as u32 } else { rng.next() }).collect()
}

fn cpu_sort32(keys: &[u32], values: &[u32]) -> (Vec<u32>, Vec<u32>) {
    let (mut k, mut v) = (keys.to_vec(), values.to_vec());
    radix_sort_pairs32(&mut k, &mut v);
    (k, v)
}

/// Noise words (the sentinels past `n` and the scratch fill).
fn noise(n: usize, seed: u32) -> Vec<u32> {
    let mut rng = Rng::new(seed as u64 ^ 0xabcd);
    (0..n).map(|_| rng.next()).collect()
}

/// Sorts `(keys, values)` on the GPU in buffers of `n + pad` elements
/// whose `pad` elements past `n` are noise, and checks those are left as
/// they were; returns the sorted pairs and the digit passes that ran.
fn gpu_sort32(
    ctx: &GpuContext,
    radix: &RadixSort,
    keys: &[u32],
    values: &[u32],
    pad: usize,
) -> (Vec<u32>, Vec<u32>, u32) {
    let n = keys.len();
    let tail = noise(pad, n as u32);
    let with_tail = |v: &[u32]| [v, &tail[..]].concat();
    let kb = storage_init(ctx, "keys", &with_tail(keys));
    let vb = storage_init(ctx, "values", &with_tail(values));
    radix.fill_scratch_noise(ctx, n as u32, n as u32 ^ 0x77);
    let mut timer = PassTimer::new(ctx);
    let passes = radix.sort_pairs32(ctx, &mut timer, SortPairs32 { keys: &kb, values: &vb }, n as u32).unwrap();
    timer.finish().unwrap();
    let k: Vec<u32> = read_buffer(ctx, &kb, n + pad).unwrap();
    let v: Vec<u32> = read_buffer(ctx, &vb, n + pad).unwrap();
    assert!(k[n..] == tail[..] && v[n..] == tail[..], "the sort of {n} pairs wrote past n");
    (k[..n].to_vec(), v[..n].to_vec(), passes.read(ctx).unwrap())
}

fn check32(ctx: &GpuContext, radix: &RadixSort, kind: Keys, n: usize, seed: u64, pad: usize) {
    let keys = make_keys(kind, n, seed);
    let values = make_values(n, seed);
    let (gk, gv, passes) = gpu_sort32(ctx, radix, &keys, &values, pad);
    let (ck, cv) = cpu_sort32(&keys, &values);
    let shown = |v: &[u32]| if v.len() <= 16 { format!("{v:x?}") } else { String::new() };
    assert!(
        gv == cv,
        "radix permutation of {n} {kind:?} keys (pad {pad}) differs from the CPU sort's {} {} (keys {})",
        shown(&gv),
        shown(&cv),
        shown(&keys)
    );
    assert!(gk == ck, "radix keys of {n} {kind:?} keys (pad {pad}) differ from the CPU sort's");
    assert_eq!(passes, radix_passes(&keys), "digit passes run for {n} {kind:?} keys");
}

#[test]
fn radix_sort32_matches_the_cpu_twin_for_every_distribution_and_size() {
    let Some(ctx) = test_context() else { return };
    let radix = RadixSort::new(&ctx).unwrap();
    let t = radix.tile() as usize;
    let sizes = [0, 1, 2, 3, 5, WG as usize - 1, WG as usize, WG as usize + 1, t - 1, t, t + 1, 100_003];
    for (case, &n) in sizes.iter().enumerate() {
        for (k, &kind) in ALL_KEYS.iter().enumerate() {
            // Pads 0 (exact buffers: the copy path when n is not a multiple
            // of 4) and 7 (whole vec4s: sorted where they are).
            for pad in [0, 7] {
                check32(&ctx, &radix, kind, n, (case * 16 + k) as u64, pad);
            }
        }
    }
}

#[test]
fn radix_sort32_of_2_pow_24_plus_1_pairs() {
    let Some(ctx) = test_context() else { return };
    let radix = RadixSort::new(&ctx).unwrap();
    for (seed, kind) in [(1, Keys::Random), (2, Keys::LowByteConstant)] {
        check32(&ctx, &radix, kind, (1 << 24) + 1, seed, 3);
    }
}

#[test]
fn radix_sort32_past_65535_work_groups() {
    let Some(ctx) = test_context() else { return };
    // The smallest tiles (8 lanes x 8 pairs): 65,537 work groups per sweep,
    // so the sweeps' indirect dispatches are 2-D grids.
    let radix = RadixSort::with_run(&ctx, 1).unwrap();
    let n = radix.tile() as usize * 65_536 + 1;
    for (seed, kind) in [(3, Keys::Random), (4, Keys::Low12Bits)] {
        check32(&ctx, &radix, kind, n, seed, 1);
    }
}

#[test]
fn radix_sort32_runs_stay_stable_with_tiny_tiles() {
    let Some(ctx) = test_context() else { return };
    // 64-pair tiles: many tiles per digit, lane counts still stored.
    let radix = RadixSort::with_run(&ctx, 8).unwrap();
    for (case, &n) in [63usize, 64, 65, 1000, 4099].iter().enumerate() {
        for (k, &kind) in ALL_KEYS.iter().enumerate() {
            check32(&ctx, &radix, kind, n, (case * 16 + k + 500) as u64, 2);
        }
    }
}

/// 192-bit keys whose words vary differently: word 0 random, word 1 few
/// distinct values, word 2 one varying bit, words 3 and 5 constant, word 4
/// random low 12 bits.
fn make_keys192(n: usize, seed: u64) -> Vec<[u32; 6]> {
    let mut rng = Rng::new(seed);
    (0..n)
        .map(|_| {
            [rng.next(), rng.below(3).wrapping_mul(0x0101_0101), (rng.next() & 1) << 7, 0x1234_5678, rng.below(4096), 0]
        })
        .collect()
}

fn words_of(keys: &[[u32; 6]], w: usize) -> Vec<u32> {
    keys.iter().map(|k| k[w]).collect()
}

#[test]
fn radix_sort192_matches_the_cpu_twin() {
    let Some(ctx) = test_context() else { return };
    let radix = RadixSort::new(&ctx).unwrap();
    let t = radix.tile() as usize;
    for (case, &n) in [0usize, 1, 2, 5, t - 1, t + 1, 70_001].iter().enumerate() {
        let keys = make_keys192(n, case as u64 + 40);
        let bufs: Vec<wgpu::Buffer> = (0..6).map(|w| storage_init(&ctx, "word", &words_of(&keys, w))).collect();
        let values = make_values(n, case as u64);
        let vb = storage_init(&ctx, "values", &values);
        radix.fill_scratch_noise(&ctx, n as u32, 9);
        let mut timer = PassTimer::new(&ctx);
        let words = [&bufs[0], &bufs[1], &bufs[2], &bufs[3], &bufs[4], &bufs[5]];
        let passes = radix
            .sort_pairs192(&ctx, &mut timer, SortPairs192 { words, values: &vb }, n as u32, &SPEC192_WORDS)
            .unwrap();
        timer.finish().unwrap();
        let gpu: Vec<u32> = read_buffer(&ctx, &vb, n).unwrap();
        let (mut ck, mut cv) = (keys.clone(), values.clone());
        radix_sort_pairs192(&mut ck, &mut cv);
        assert!(gpu == cv, "radix192 permutation of {n} differs from the CPU sort's");
        let expected: u32 = SPEC192_WORDS.iter().map(|&w| radix_passes(&words_of(&keys, w))).sum();
        assert_eq!(passes.read(&ctx).unwrap(), expected, "digit passes of the 192-bit sort of {n}");
        for (w, b) in bufs.iter().enumerate() {
            let back: Vec<u32> = read_buffer(&ctx, b, n).unwrap();
            assert!(back == words_of(&keys, w), "the 192-bit sort of {n} wrote key word {w}");
        }
    }
}

#[test]
fn radix_sort_refuses_buffers_too_small() {
    let Some(ctx) = test_context() else { return };
    let radix = RadixSort::new(&ctx).unwrap();
    let small = storage(&ctx, "small", 16);
    let mut timer = PassTimer::new(&ctx);
    let r = radix.sort_pairs32(&ctx, &mut timer, SortPairs32 { keys: &small, values: &small }, 100);
    assert!(r.is_err(), "a 16-byte buffer cannot hold 100 pairs");
}

/// `.ci/run` reruns these tests with `LP_NATIVE_VECTOR_WIDTH=128` and
/// `=512`: on lavapipe that must give subgroups of 4 and 16 lanes (8 by
/// default), or those runs would not test what they claim.
#[test]
fn lavapipe_runs_the_subgroup_width_ci_asks_for() {
    let Some(ctx) = test_context() else { return };
    let (lo, hi) = (ctx.info.subgroup_min_size, ctx.info.subgroup_max_size);
    eprintln!("{}: subgroup sizes {lo}..={hi}", ctx.adapter_description());
    let width = std::env::var("LP_NATIVE_VECTOR_WIDTH").ok().and_then(|w| w.parse::<u32>().ok());
    if let (Some(width), true) = (width, ctx.info.name.contains("llvmpipe")) {
        assert_eq!((lo, hi), (width / 32, width / 32), "LP_NATIVE_VECTOR_WIDTH={width}");
    }
}

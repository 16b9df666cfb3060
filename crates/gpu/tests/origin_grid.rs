//! The quantile origin grid (extension E10) on the device: the
//! `origin_histogram` pass against its CPU twin, and the keys of
//! `hit_keys.wgsl` under the quantile grid against theirs. Inputs are
//! seeded, outputs filled with noise first; the histogram is exact, the
//! keys as exact as `fused_passes.rs` holds them under the box grid.

mod hit_frame;

use hit_frame::{init, key_outputs, key_words, noisy, random_points};
use rayorder_core::key_zoo::KeyFamily;
use rayorder_core::keys::{KeyParams, KeySplit, GRID_QUANTILE};
use rayorder_core::layout::{AoParams, AoRay};
use rayorder_core::origin_grid::{OriginGridTable, GRID_BINS, GRID_HISTOGRAM_LEN};
use rayorder_core::passes;
use rayorder_core::sampling::halton_table;
use rayorder_core::schedule::KeyKind;
use rayorder_core::settings::SortKey;
use rayorder_gpu::context::test_context;
use rayorder_gpu::kernel::{read_buffer, storage_init, PassTimer};
use rayorder_gpu::passes::hit_keys::{HaltonUniform, HitKeyInputs, HitKeys};
use rayorder_gpu::passes::keys::KeySlots;
use rayorder_gpu::passes::origin_histogram::{OriginHistogram, OriginHistogramBuffers};

/// Hit points a work group of `origin_histogram` counts.
const TILE: usize = 256 * 16;

#[test]
fn origin_histogram_matches_the_cpu_twin() {
    let Some(ctx) = test_context() else { return };
    let pass = OriginHistogram::new(&ctx).unwrap();
    for (case, &hits) in [0usize, 1, 255, 256, 257, TILE - 1, TILE, TILE + 1, 100_003].iter().enumerate() {
        let points = random_points(hits, case as u64 + 31);
        let (lo, hi) = passes::hit_aabb(&points);
        let params = KeyParams::from_aabb(lo, hi);
        let histogram = noisy(&ctx, "histogram", GRID_HISTOGRAM_LEN, case as u32 + 3);
        let buf = init(&ctx, "points", &points);
        let mut timer = PassTimer::new(&ctx);
        let b = OriginHistogramBuffers { points: &buf, histogram: &histogram };
        pass.record(&ctx, &mut timer, &params, b, hits as u32).unwrap();
        timer.finish().unwrap();
        let gpu = OriginHistogram::read(&ctx, &histogram).unwrap();
        let cpu = passes::origin_histogram(&params, &points);
        assert_eq!(gpu, cpu, "{hits} hit points");
        for a in 0..3 {
            assert_eq!(gpu[a * GRID_BINS..(a + 1) * GRID_BINS].iter().sum::<u32>() as usize, hits, "axis {a}");
        }
    }
}

#[test]
fn quantile_grid_keys_match_the_cpu_twins() {
    let Some(ctx) = test_context() else { return };
    let hit_keys = HitKeys::new(&ctx).unwrap();
    let spp = 16u32;
    let halton = halton_table(spp);
    let halton_buf = HaltonUniform::buffer(&ctx, &halton).unwrap();
    let origin_keys = [
        (KeyKind::Hash32, SortKey::SPEC),
        (KeyKind::Hash32, SortKey::Split32 { origin_bits: 10, dir_bits: 1 }),
        (KeyKind::Hash64, SortKey::Key64),
        (KeyKind::Hash192, SortKey::SPEC),
        (KeyKind::Hash32, SortKey::Family { family: KeyFamily::Origin, wide: false }),
        (KeyKind::Hash64, SortKey::Family { family: KeyFamily::Origin, wide: true }),
        (KeyKind::Hash32, SortKey::Family { family: KeyFamily::TwoPoint, wide: false }),
    ];
    for (case, &slots) in [1usize, 16 * 255, 16 * 256 + 1, 100_003].iter().enumerate() {
        let hits = slots.div_ceil(spp as usize);
        let points = random_points(hits, case as u64 + 40);
        let points_buf = storage_init(&ctx, "points", &points);
        let ao = AoParams { spp, scramble: 1, radius: 2.0, hit_count: hits as u32 };
        let (lo, hi) = passes::hit_aabb(&points);
        let boxed = KeyParams::from_aabb(lo, hi);
        let params = boxed.with_quantile_grid(&passes::origin_histogram(&boxed, &points));
        assert_eq!(params.grid, GRID_QUANTILE);
        assert_ne!(params.grid_table, OriginGridTable::identity(), "seeded points are not spread evenly");
        // The twins agree with the keys of the generated rays.
        let mut rays = vec![AoRay::default(); hits * spp as usize];
        passes::ao_ray_gen(&ao, &halton, &points, &mut rays);
        for &(kind, key) in &origin_keys {
            let what = format!("{kind:?} {key} slots={slots}");
            let (words, values) = key_outputs(&ctx, kind != KeyKind::Hash32, slots);
            let out = key_words(&words);
            let inputs = HitKeyInputs { ao: &ao, halton: &halton_buf, points: &points_buf, leaf: None };
            let mut timer = PassTimer::new(&ctx);
            let s = KeySlots { count: slots as u32, offset: 0 };
            hit_keys.record(&ctx, &mut timer, &params, (kind, key), inputs, out, &values, s).unwrap();
            timer.finish().unwrap();
            let gw: Vec<Vec<u32>> = words.iter().map(|w| read_buffer(&ctx, w, slots).unwrap()).collect();
            // The origin part of every key: exact (origins have the CPU's
            // bits and the grid's map is integer arithmetic). Directions may
            // differ in a last bit (driver sin/cos, spec 5a), so only the
            // origin bits are compared, and whole keys at most 1 in 2,000.
            let (gpu, cpu, origin_mask): (Vec<u64>, Vec<u64>, u64) = match (kind, key) {
                (KeyKind::Hash192, _) => {
                    let mut twin = vec![[0u32; 6]; slots];
                    passes::hit_keys_hash192(&params, 0, &ao, &halton, &points, &mut twin);
                    // Word 0: origin components at bits 6b, 6b+1, 6b+2.
                    let mask = (0..32).filter(|g| g % 6 < 3).fold(0u64, |m, g| m | 1 << g);
                    (gw[0].iter().map(|&w| w as u64).collect(), twin.iter().map(|k| k[0] as u64).collect(), mask)
                }
                (KeyKind::Hash64, SortKey::Family { family, .. }) => {
                    let mut twin = vec![0u64; slots];
                    passes::hit_keys_zoo64(&params, family, 0, &ao, &halton, &points, &mut twin);
                    ((0..slots).map(|i| gw[0][i] as u64 | (gw[1][i] as u64) << 32).collect(), twin, u64::MAX)
                }
                (KeyKind::Hash64, _) => {
                    let mut twin = vec![0u64; slots];
                    passes::hit_keys_hash64(&params, 0, &ao, &halton, &points, &mut twin);
                    // 16 bits an origin axis, interleaved in the low 48 bits.
                    ((0..slots).map(|i| gw[0][i] as u64 | (gw[1][i] as u64) << 32).collect(), twin, (1 << 48) - 1)
                }
                (_, SortKey::Family { family, .. }) => {
                    let mut twin = vec![0u32; slots];
                    passes::hit_keys_zoo32(&params, family, 0, &ao, &halton, &points, &mut twin);
                    // Two-point: the origin's components 0..2 of the 6-D code.
                    let six = (0..30).filter(|g| g % 6 < 3).fold(0u64, |m, g| m | 1 << g);
                    let mask = if family == KeyFamily::TwoPoint { six } else { u64::MAX };
                    (gw[0].iter().map(|&w| w as u64).collect(), twin.iter().map(|&k| k as u64).collect(), mask)
                }
                (_, SortKey::Split32 { origin_bits, .. }) => {
                    let mut twin = vec![0u32; slots];
                    if key == SortKey::SPEC {
                        passes::hit_keys_hash32(&params, 0, &ao, &halton, &points, &mut twin);
                    } else {
                        let split = KeySplit::new(origin_bits as u32, 1).unwrap();
                        passes::hit_keys_split32(&params, &split, 0, &ao, &halton, &points, &mut twin);
                    }
                    let mask = (1u64 << (3 * origin_bits as u32)) - 1;
                    (gw[0].iter().map(|&w| w as u64).collect(), twin.iter().map(|&k| k as u64).collect(), mask)
                }
                _ => unreachable!(),
            };
            for i in 0..slots {
                assert_eq!(gpu[i] & origin_mask, cpu[i] & origin_mask, "{what}: slot {i} origin bits");
            }
            // (The 192-bit key's 21-bit directions differ far more often:
            // `fused_passes.rs` holds them to the unfused GPU path.)
            let differ = gpu.iter().zip(&cpu).filter(|(g, c)| g != c).count();
            assert!(
                kind == KeyKind::Hash192 || differ <= slots.div_ceil(2_000),
                "{what}: {differ} of {slots} keys differ"
            );
        }
    }
}

//! The BVH-leaf keys (extension E11) on the device: `hit_keys.wgsl`'s
//! `leaf32` and `leaf64` against their CPU twins
//! (`rayorder_core::passes::hit_keys_leaf32`, `_leaf64`) on seeded hit
//! frames, outputs filled with noise first. The leaf id part of every key
//! is exact (integer loads); the direction part is the octahedral code of
//! a direction made with the driver's sin and cos, so whole keys are held
//! to the bound `fused_passes.rs` uses (1 in 2,000 may differ in a bit).

mod hit_frame;

use hit_frame::{init, key_outputs, key_words, random_points, Rng};
use rayorder_core::keys::KeyParams;
use rayorder_core::layout::{AoParams, PrimaryHit};
use rayorder_core::leaf_key::leaf_shift;
use rayorder_core::passes::{self, LeafInputs};
use rayorder_core::sampling::halton_table;
use rayorder_core::schedule::KeyKind;
use rayorder_core::settings::SortKey;
use rayorder_gpu::context::test_context;
use rayorder_gpu::kernel::{read_buffer, PassTimer};
use rayorder_gpu::passes::hit_keys::{HaltonUniform, HitKeyInputs, HitKeys, LeafBuffers};
use rayorder_gpu::passes::keys::KeySlots;

/// A seeded hit frame: hit `h` on a distinct pixel of a frame twice its
/// size, each pixel's primary hit on a random triangle, each of
/// `triangles` triangles in a random leaf id below `ids`.
fn hit_frame(hits: usize, triangles: usize, ids: u32, seed: u64) -> (Vec<u32>, Vec<PrimaryHit>, Vec<u32>) {
    let mut rng = Rng(seed);
    let pixels = 2 * hits + 1;
    let hit_pixels: Vec<u32> = (0..hits as u32).map(|h| (2 * h + (h % 2)) % pixels as u32).collect();
    let primary: Vec<PrimaryHit> =
        (0..pixels).map(|_| PrimaryHit { t: 1.0, u: 0.25, v: 0.25, prim: rng.below(triangles as u32) }).collect();
    let table: Vec<u32> = (0..triangles).map(|_| rng.below(ids)).collect();
    (hit_pixels, primary, table)
}

#[test]
fn leaf_keys_match_the_cpu_twins() {
    let Some(ctx) = test_context() else { return };
    let hit_keys = HitKeys::new(&ctx).unwrap();
    let spp = 16u32;
    let halton = halton_table(spp);
    let halton_buf = HaltonUniform::buffer(&ctx, &halton).unwrap();
    // (slots, triangles, leaf ids): around one work group of hits (256)
    // and, last, a table past 2^24 entries, so the 32-bit key's ids shift.
    let cases: [(usize, usize, u32); 6] = [
        (0, 7, 7),
        (1, 1, 1),
        (16 * 255, 1000, 900),
        (16 * 256 + 1, 5000, 5000),
        (100_003, 70_001, 60_000),
        (20_000, (1 << 24) + 5, (1 << 24) + 5),
    ];
    for (case, &(slots, triangles, ids)) in cases.iter().enumerate() {
        let hits = slots.div_ceil(spp as usize);
        let points = random_points(hits, case as u64 + 70);
        let points_buf = init(&ctx, "points", &points);
        let (hit_pixels, primary, table) = hit_frame(hits, triangles, ids, case as u64 + 5);
        let bufs = [
            init(&ctx, "hit pixels", &hit_pixels),
            init(&ctx, "primary hits", &primary),
            init(&ctx, "leaf table", &table),
        ];
        let leaf = LeafBuffers { hit_pixels: &bufs[0], hits: &bufs[1], leaf_table: &bufs[2] };
        let twin_leaf = LeafInputs { hit_pixels: &hit_pixels, hits: &primary, leaf_table: &table };
        let ao = AoParams { spp, scramble: (case % 2) as u32, radius: 2.0, hit_count: hits as u32 };
        // The leaf keys read no key parameters; any are bound.
        let params = KeyParams::from_aabb(glam::Vec3::ZERO, glam::Vec3::ONE);
        let shift = leaf_shift(triangles as u32);
        assert_eq!(shift, u32::from(triangles > 1 << 24), "case {case}");
        for (kind, key) in
            [(KeyKind::Hash32, SortKey::Leaf { wide: false }), (KeyKind::Hash64, SortKey::Leaf { wide: true })]
        {
            let what = format!("{key} slots={slots} triangles={triangles}");
            let wide = kind == KeyKind::Hash64;
            let (words, values) = key_outputs(&ctx, wide, slots);
            let inputs = HitKeyInputs { ao: &ao, halton: &halton_buf, points: &points_buf, leaf: Some(leaf) };
            let mut timer = PassTimer::new(&ctx);
            let s = KeySlots { count: slots as u32, offset: 0 };
            hit_keys.record(&ctx, &mut timer, &params, (kind, key), inputs, key_words(&words), &values, s).unwrap();
            timer.finish().unwrap();
            if slots == 0 {
                continue;
            }
            let gw: Vec<Vec<u32>> = words.iter().map(|w| read_buffer(&ctx, w, slots).unwrap()).collect();
            let (gpu, cpu, id_mask): (Vec<u64>, Vec<u64>, u64) = if wide {
                let mut twin = vec![0u64; slots];
                passes::hit_keys_leaf64(0, &ao, &halton, &points, twin_leaf, &mut twin);
                for (w, word) in gw.iter().enumerate().skip(2) {
                    assert!(word.iter().all(|&x| x == 0), "{what}: word {w} of a 64-bit key must be zero");
                }
                ((0..slots).map(|i| gw[0][i] as u64 | (gw[1][i] as u64) << 32).collect(), twin, !0u64 << 32)
            } else {
                let mut twin = vec![0u32; slots];
                passes::hit_keys_leaf32(0, &ao, &halton, &points, twin_leaf, &mut twin);
                (gw[0].iter().map(|&w| w as u64).collect(), twin.iter().map(|&k| k as u64).collect(), 0xffff_ff00)
            };
            for i in 0..slots {
                assert_eq!(gpu[i] & id_mask, cpu[i] & id_mask, "{what}: slot {i} leaf id bits");
            }
            let differ = gpu.iter().zip(&cpu).filter(|(g, c)| g != c).count();
            assert!(differ <= slots.div_ceil(2_000), "{what}: {differ} keys differ");
            let slot_ids: Vec<u32> = (0..slots as u32).collect();
            assert_eq!(read_buffer::<u32>(&ctx, &values, slots).unwrap(), slot_ids, "{what}: values");
        }
    }
}

#[test]
fn leaf_keys_need_the_hit_frame() {
    let Some(ctx) = test_context() else { return };
    let hit_keys = HitKeys::new(&ctx).unwrap();
    let halton = halton_table(4);
    let halton_buf = HaltonUniform::buffer(&ctx, &halton).unwrap();
    let points = random_points(4, 1);
    let points_buf = init(&ctx, "points", &points);
    let ao = AoParams { spp: 4, scramble: 0, radius: 1.0, hit_count: 4 };
    let params = KeyParams::from_aabb(glam::Vec3::ZERO, glam::Vec3::ONE);
    let (words, values) = key_outputs(&ctx, false, 16);
    let inputs = HitKeyInputs { ao: &ao, halton: &halton_buf, points: &points_buf, leaf: None };
    let mut timer = PassTimer::new(&ctx);
    let s = KeySlots { count: 16, offset: 0 };
    let key = (KeyKind::Hash32, SortKey::Leaf { wide: false });
    assert!(hit_keys.record(&ctx, &mut timer, &params, key, inputs, key_words(&words), &values, s).is_err());
    // The 64-bit leaf key in one word is refused too.
    let key = (KeyKind::Hash32, SortKey::Leaf { wide: true });
    assert!(hit_keys.record(&ctx, &mut timer, &params, key, inputs, key_words(&words), &values, s).is_err());
    timer.finish().unwrap();
}

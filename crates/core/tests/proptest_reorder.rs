//! Property tests of the reordering algorithms (spec section 7, paper
//! sections 3.2 and 3.3).

use proptest::prelude::*;
use rayorder_core::csd::compress_sort_decompress;
use rayorder_core::keys::*;
use rayorder_core::rle::rle_compress;
use rayorder_core::scan::*;
use rayorder_core::settings::SortAlgorithm;
use rayorder_core::sort::*;
use rayorder_core::Vec3;

fn stable_perm32(keys: &[u32]) -> Vec<u32> {
    let mut idx: Vec<u32> = (0..keys.len() as u32).collect();
    idx.sort_by_key(|&i| keys[i as usize]);
    idx
}

/// Keys with many repeats and runs: small alphabets or full range.
fn keys_strategy() -> impl Strategy<Value = Vec<u32>> {
    prop_oneof![
        prop::collection::vec(0u32..4, 0..600),
        prop::collection::vec(any::<u32>(), 0..600),
        prop::collection::vec((0u32..3, 1usize..9), 0..80)
            .prop_map(|runs| runs.into_iter().flat_map(|(k, n)| std::iter::repeat_n(k << 28, n)).collect()),
    ]
}

fn finite_component() -> impl Strategy<Value = f32> {
    -1.0e3f32..1.0e3
}

fn dir_strategy() -> impl Strategy<Value = Vec3> {
    (-1.0f32..1.0, -1.0f32..1.0, -1.0f32..1.0)
        .prop_filter("non-degenerate", |(x, y, z)| x * x + y * y + z * z > 1e-6)
        .prop_map(|(x, y, z)| Vec3::new(x, y, z).normalize())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn bins_in_range(d in dir_strategy(), log in 0u32..9) {
        let b = 1u32 << log;
        let t = DirBins::new(b).unwrap();
        prop_assert!(t.theta_bin(d) < b);
        prop_assert!(t.phi_bin(d) < b);
        prop_assert!(theta_bin16(d) < 16 && phi_bin16(d) < 16);
    }

    #[test]
    fn bins_in_range_for_any_floats(x in any::<f32>(), y in any::<f32>(), z in any::<f32>()) {
        let d = Vec3::new(x, y, z);
        prop_assert!(theta_bin16(d) < 16 && phi_bin16(d) < 16);
        let p = KeyParams::from_aabb(Vec3::splat(-1.0), Vec3::splat(1.0));
        let t = translate(&p, d);
        prop_assert!(t.iter().all(|v| (0.0..=1.0).contains(v)));
        let c = key192_components(&p, d, d);
        prop_assert!(c[..3].iter().all(|&q| q < 1 << 24) && c[3..].iter().all(|&q| q < 1 << 21));
    }

    #[test]
    fn key32_monotone_in_each_origin_axis(
        lo in (finite_component(), finite_component(), finite_component()),
        ext in (0.0f32..100.0, 0.0f32..100.0, 0.0f32..100.0),
        o in (finite_component(), finite_component(), finite_component()),
        step in 0.0f32..50.0,
        axis in 0usize..3,
        d in dir_strategy(),
    ) {
        let min = Vec3::new(lo.0, lo.1, lo.2);
        let max = min + Vec3::new(ext.0, ext.1, ext.2);
        let p = KeyParams::from_aabb(min, max);
        let o = Vec3::new(o.0, o.1, o.2);
        let mut o2 = o;
        o2[axis] += step;
        prop_assert!(key32(&p, o2, d) >= key32(&p, o, d));
        // The direction bits do not depend on the origin.
        prop_assert_eq!(key32(&p, o2, d) >> 24, key32(&p, o, d) >> 24);
        // The 192-bit components are monotone too.
        prop_assert!(key192_components(&p, o2, d)[axis] >= key192_components(&p, o, d)[axis]);
    }

    #[test]
    fn scans_match_definitions(v in prop::collection::vec(any::<u32>(), 0..700)) {
        let n = v.len();
        let mut ex = vec![0u32; n];
        let total = exclusive_scan(&v, &mut ex);
        let mut s = 0u32;
        for i in 0..n {
            prop_assert_eq!(ex[i], s);
            s = s.wrapping_add(v[i]);
        }
        prop_assert_eq!(total, s);
        let mut par = vec![0u32; n];
        prop_assert_eq!(par_exclusive_scan(&v, &mut par), total);
        prop_assert_eq!(par, ex);
    }

    #[test]
    fn segmented_scan_fills_runs(starts in prop::collection::vec((0u32..1_000_000, 1usize..20), 1..50)) {
        // H of a decompression: a start followed by markers; the scan fills start, start + 1, ...
        let mut h = Vec::new();
        let mut expect = Vec::new();
        for &(s, len) in &starts {
            h.push(s);
            h.extend(std::iter::repeat_n(MARKER, len - 1));
            expect.extend(s..s + len as u32);
        }
        let mut out = vec![0u32; h.len()];
        inclusive_segmented_scan(&h, &mut out);
        prop_assert_eq!(out, expect);
    }

    #[test]
    fn rle_roundtrip(keys in keys_strategy()) {
        let b = rle_compress(&keys);
        prop_assert_eq!(b.decode(), keys.clone());
        prop_assert!(b.size.iter().all(|&s| s >= 1));
        prop_assert!(b.key.windows(2).all(|w| w[0] != w[1]));
        for i in 0..b.len() {
            prop_assert_eq!(keys[b.start[i] as usize], b.key[i]);
        }
    }

    #[test]
    fn sorts_are_stable_sorts(keys in keys_strategy()) {
        let n = keys.len();
        let expect = stable_perm32(&keys);
        for sort in [radix_sort_pairs32 as fn(&mut [u32], &mut [u32]), par_radix_sort_pairs32, bitonic_sort_pairs32] {
            let mut k = keys.clone();
            let mut v: Vec<u32> = (0..n as u32).collect();
            sort(&mut k, &mut v);
            prop_assert!(k.windows(2).all(|w| w[0] <= w[1]));
            prop_assert_eq!(&v, &expect);
        }
    }

    #[test]
    fn sorts192_are_stable_sorts(keys in prop::collection::vec(prop::array::uniform6(0u32..3), 0..300)) {
        let n = keys.len();
        let mut expect: Vec<u32> = (0..n as u32).collect();
        expect.sort_by(|&a, &b| key192_cmp(&keys[a as usize], &keys[b as usize]));
        for sort in [radix_sort_pairs192 as fn(&mut [[u32; 6]], &mut [u32]), bitonic_sort_pairs192] {
            let mut k = keys.clone();
            let mut v: Vec<u32> = (0..n as u32).collect();
            sort(&mut k, &mut v);
            prop_assert_eq!(&v, &expect);
        }
    }

    #[test]
    fn csd_is_a_stable_sort(keys in keys_strategy()) {
        let expect = stable_perm32(&keys);
        for alg in SortAlgorithm::ALL {
            prop_assert_eq!(compress_sort_decompress(&keys, alg), expect.clone());
        }
    }
}

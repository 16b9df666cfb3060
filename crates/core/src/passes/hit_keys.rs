//! The CPU twin of `shaders/hit_keys.wgsl`: the sort keys of AO ray slots
//! (spec section 7) computed where the ray is made, from the hit frame.
//!
//! Inputs are read in the shader's binding order (`params`, `batch`'s
//! first slot, `ao`, `halton`, `points`), outputs last. Each slot `s =
//! first + i` builds its ray in registers with [`ao_ray`] (hit `s / N`,
//! sample `s % N`; the same function as `ao_ray_gen` and the sorted trace,
//! so the same bits) and keys it with the functions of [`crate::keys`]:
//! `hit_keys_X(.., first, .., keys)` equals `keys_X` of the rays
//! `ao_ray_gen` writes for those slots, exactly. No ray record is written
//! or read, so a dynamic order keys the whole frame in one pass (4 bytes a
//! slot a word) instead of generating 48-byte rays batch by batch.

use super::{ao_ray, CHUNK};
use crate::key_zoo::{zoo_key32, zoo_key64, KeyFamily};
use crate::keys::{key192, key32, key64_with, DirBins, KeyParams, KeySplit};
use crate::layout::{AoParams, AoRay, HitPoint};
use rayon::prelude::*;

/// Calls `f(ray, out)` for the ray of each slot `first + i` and `out[i]`.
fn for_each_slot<T: Send>(
    ao: &AoParams,
    first: usize,
    halton: &[[f32; 2]],
    points: &[HitPoint],
    out: &mut [T],
    f: impl Fn(&AoRay, &mut T) + Sync,
) {
    let n = ao.spp as usize;
    if n == 0 {
        return;
    }
    out.par_chunks_mut(CHUNK).enumerate().for_each(|(c, chunk)| {
        for (i, o) in chunk.iter_mut().enumerate() {
            let slot = first + c * CHUNK + i;
            let (h, k) = (slot / n, slot % n);
            f(&ao_ray(ao, halton[k], &points[h], h as u32), o);
        }
    });
}

/// `hit_keys` (entry `hash32`): `keys[i]` = the spec's 32-bit key
/// ([`key32`]) of the AO ray of slot `first + i`.
///
/// # Panics
/// If a slot is past `points.len() * N` or its sample past `halton`.
pub fn hit_keys_hash32(
    params: &KeyParams,
    first: usize,
    ao: &AoParams,
    halton: &[[f32; 2]],
    points: &[HitPoint],
    keys: &mut [u32],
) {
    for_each_slot(ao, first, halton, points, keys, |r, k| *k = key32(params, r.origin(), r.dir()));
}

/// `hit_keys` (entry `hash_split32`): [`KeySplit::key`] of the AO ray of
/// slot `first + i`.
///
/// # Panics
/// As [`hit_keys_hash32`].
pub fn hit_keys_split32(
    params: &KeyParams,
    split: &KeySplit,
    first: usize,
    ao: &AoParams,
    halton: &[[f32; 2]],
    points: &[HitPoint],
    keys: &mut [u32],
) {
    for_each_slot(ao, first, halton, points, keys, |r, k| *k = split.key(params, r.origin(), r.dir()));
}

/// `hit_keys` (entry `hash64`): the 64-bit key ([`key64_with`], 256 bins)
/// of the AO ray of slot `first + i`.
///
/// # Panics
/// As [`hit_keys_hash32`].
pub fn hit_keys_hash64(
    params: &KeyParams,
    first: usize,
    ao: &AoParams,
    halton: &[[f32; 2]],
    points: &[HitPoint],
    keys: &mut [u64],
) {
    let Ok(bins) = DirBins::new(256) else { return };
    for_each_slot(ao, first, halton, points, keys, |r, k| *k = key64_with(params, &bins, r.origin(), r.dir()));
}

/// `hit_keys` (entry `zoo32`): the 32-bit key of `family` ([`zoo_key32`],
/// extension E7) of the AO ray of slot `first + i`.
///
/// # Panics
/// As [`hit_keys_hash32`].
pub fn hit_keys_zoo32(
    params: &KeyParams,
    family: KeyFamily,
    first: usize,
    ao: &AoParams,
    halton: &[[f32; 2]],
    points: &[HitPoint],
    keys: &mut [u32],
) {
    for_each_slot(ao, first, halton, points, keys, |r, k| *k = zoo_key32(params, family, r.origin(), r.dir(), r.t_max));
}

/// `hit_keys` (entry `zoo64`): the 64-bit key of `family` ([`zoo_key64`],
/// extension E7) of the AO ray of slot `first + i`.
///
/// # Panics
/// As [`hit_keys_hash32`].
pub fn hit_keys_zoo64(
    params: &KeyParams,
    family: KeyFamily,
    first: usize,
    ao: &AoParams,
    halton: &[[f32; 2]],
    points: &[HitPoint],
    keys: &mut [u64],
) {
    for_each_slot(ao, first, halton, points, keys, |r, k| *k = zoo_key64(params, family, r.origin(), r.dir(), r.t_max));
}

/// `hit_keys` (entry `hash192`): the 192-bit key ([`key192`]) of the AO
/// ray of slot `first + i`, word 0 least significant.
///
/// # Panics
/// As [`hit_keys_hash32`].
pub fn hit_keys_hash192(
    params: &KeyParams,
    first: usize,
    ao: &AoParams,
    halton: &[[f32; 2]],
    points: &[HitPoint],
    keys: &mut [[u32; 6]],
) {
    for_each_slot(ao, first, halton, points, keys, |r, k| *k = key192(params, r.origin(), r.dir()));
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::key_zoo::{keys_zoo32, keys_zoo64};
    use crate::keys::{keys_hash192, keys_hash32, keys_hash64, keys_split32};
    use crate::passes::{ao_ray_gen, tests_support::random_points};
    use crate::sampling::halton_table;

    #[test]
    fn equal_the_keys_of_the_generated_rays() {
        for (case, &hits) in [1usize, 255, 257, 5_003].iter().enumerate() {
            let points = random_points(hits, case as u64 + 11);
            for spp in [1u32, 16] {
                let ao = AoParams { spp, scramble: (case % 2) as u32, radius: 1.5, hit_count: hits as u32 };
                let halton = halton_table(spp);
                let slots = hits * spp as usize;
                let mut rays = vec![AoRay::default(); slots];
                ao_ray_gen(&ao, &halton, &points, &mut rays);
                let params = KeyParams::from_rays(&rays);
                for first in [0usize, slots / 3] {
                    let rays = &rays[first..];
                    let what = format!("hits={hits} spp={spp} first={first}");
                    let (mut a, mut b) = (vec![0u32; rays.len()], vec![1u32; rays.len()]);
                    keys_hash32(&params, rays, &mut a);
                    hit_keys_hash32(&params, first, &ao, &halton, &points, &mut b);
                    assert_eq!(a, b, "hash32 {what}");
                    let split = KeySplit::new(6, 7).unwrap();
                    keys_split32(&params, &split, rays, &mut a);
                    hit_keys_split32(&params, &split, first, &ao, &halton, &points, &mut b);
                    assert_eq!(a, b, "split32 {what}");
                    let (mut a, mut b) = (vec![0u64; rays.len()], vec![1u64; rays.len()]);
                    keys_hash64(&params, rays, &mut a);
                    hit_keys_hash64(&params, first, &ao, &halton, &points, &mut b);
                    assert_eq!(a, b, "hash64 {what}");
                    let (mut a, mut b) = (vec![[0u32; 6]; rays.len()], vec![[1u32; 6]; rays.len()]);
                    keys_hash192(&params, rays, &mut a);
                    hit_keys_hash192(&params, first, &ao, &halton, &points, &mut b);
                    assert_eq!(a, b, "hash192 {what}");
                    for family in KeyFamily::ALL {
                        let (mut a, mut b) = (vec![0u32; rays.len()], vec![1u32; rays.len()]);
                        keys_zoo32(&params, family, rays, &mut a);
                        hit_keys_zoo32(&params, family, first, &ao, &halton, &points, &mut b);
                        assert_eq!(a, b, "{family}-32 {what}");
                        let (mut a, mut b) = (vec![0u64; rays.len()], vec![1u64; rays.len()]);
                        keys_zoo64(&params, family, rays, &mut a);
                        hit_keys_zoo64(&params, family, first, &ao, &halton, &points, &mut b);
                        assert_eq!(a, b, "{family}-64 {what}");
                    }
                }
            }
        }
    }
}

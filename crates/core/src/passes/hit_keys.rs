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
use crate::layout::{AoParams, AoRay, HitPoint, PrimaryHit};
use crate::leaf_key::{leaf_key32, leaf_key64, leaf_shift};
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

/// What the BVH-leaf key (extension E11, [`crate::leaf_key`]) reads of the
/// hit frame, in binding order: `hit_pixels` (hit -> pixel), the primary
/// `hits` (pixel -> scene triangle) and the traced layout's `leaf_table`
/// ([`crate::leaf_key::leaf_table`]: scene triangle -> leaf id).
#[derive(Clone, Copy, Debug)]
pub struct LeafInputs<'a> {
    /// The frame's hit pixels (`compact_hits`' output).
    pub hit_pixels: &'a [u32],
    /// The frame's primary hits, by pixel.
    pub hits: &'a [PrimaryHit],
    /// The leaf id of every scene triangle in the traced layout.
    pub leaf_table: &'a [u32],
}

impl LeafInputs<'_> {
    /// The leaf id of hit `h`'s triangle; 0 where an index is out of range
    /// (never, for a frame's own buffers; the shader's loads are clamped).
    fn leaf_of(&self, h: u32) -> u32 {
        let pixel = self.hit_pixels.get(h as usize).copied().unwrap_or(0);
        let prim = self.hits.get(pixel as usize).map_or(0, |hit| hit.prim);
        self.leaf_table.get(prim as usize).copied().unwrap_or(0)
    }
}

/// `hit_keys` (entry `leaf32`): the 32-bit BVH-leaf key ([`leaf_key32`],
/// extension E11) of the AO ray of slot `first + i`: the leaf of the
/// ray's hit over its octahedral direction.
///
/// # Panics
/// As [`hit_keys_hash32`].
pub fn hit_keys_leaf32(
    first: usize,
    ao: &AoParams,
    halton: &[[f32; 2]],
    points: &[HitPoint],
    leaf: LeafInputs<'_>,
    keys: &mut [u32],
) {
    let shift = leaf_shift(leaf.leaf_table.len() as u32);
    for_each_slot(ao, first, halton, points, keys, |r, k| *k = leaf_key32(leaf.leaf_of(r.hit), shift, r.dir()));
}

/// `hit_keys` (entry `leaf64`): the 64-bit BVH-leaf key ([`leaf_key64`],
/// extension E11) of the AO ray of slot `first + i`.
///
/// # Panics
/// As [`hit_keys_hash32`].
pub fn hit_keys_leaf64(
    first: usize,
    ao: &AoParams,
    halton: &[[f32; 2]],
    points: &[HitPoint],
    leaf: LeafInputs<'_>,
    keys: &mut [u64],
) {
    for_each_slot(ao, first, halton, points, keys, |r, k| *k = leaf_key64(leaf.leaf_of(r.hit), r.dir()));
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
                    // The leaf key: hit h on pixel 2h + 1, whose triangle is
                    // h % 7, in leaf 10 (h % 7).
                    let hit_pixels: Vec<u32> = (0..hits as u32).map(|h| 2 * h + 1).collect();
                    let primary: Vec<PrimaryHit> = (0..2 * hits as u32 + 1)
                        .map(|p| PrimaryHit { t: 1.0, u: 0.0, v: 0.0, prim: (p / 2) % 7 })
                        .collect();
                    let table: Vec<u32> = (0..7).map(|t| 10 * t).collect();
                    let leaf = LeafInputs { hit_pixels: &hit_pixels, hits: &primary, leaf_table: &table };
                    let (mut a, mut b) = (vec![0u32; rays.len()], vec![0u64; rays.len()]);
                    hit_keys_leaf32(first, &ao, &halton, &points, leaf, &mut a);
                    hit_keys_leaf64(first, &ao, &halton, &points, leaf, &mut b);
                    for (i, r) in rays.iter().enumerate() {
                        let id = 10 * (r.hit % 7);
                        assert_eq!(a[i], leaf_key32(id, 0, r.dir()), "leaf-32 {what} slot {i}");
                        assert_eq!(b[i], leaf_key64(id, r.dir()), "leaf-64 {what} slot {i}");
                    }
                }
            }
        }
    }
}

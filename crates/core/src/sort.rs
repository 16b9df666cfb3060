//! Key-value sorts of the dynamic orders (spec section 7, paper sections
//! 3.2 and 3.3.2): stable LSD radix sort and bitonic sort, for 32-bit,
//! 64-bit and 192-bit keys with `u32` payloads (ray slots or block indices).
//!
//! * Radix: least-significant-digit first, 8-bit digits (4 passes for
//!   32-bit keys, 8 for 64-bit, 24 for 192-bit keys: word 0 first, low byte
//!   first). A pass whose digit is the same for every key is skipped (it
//!   would be the identity), which drops the all-zero word 5 and the upper
//!   half of word 4 of the spec's 192-bit keys. Each pass is stable, so
//!   equal keys keep their input order.
//! * Bitonic: the classic network of `(k, j)` compare-exchange steps
//!   ([`bitonic_step`], one GPU dispatch per step) on the lexicographic pair
//!   `(key, value)`, after padding to a power of two with `(MAX key, MAX
//!   value)` sentinels (they sort last and are cut off). With distinct values
//!   (ray or block indices) the pairs are distinct, so the order is unique
//!   and equals the stable radix sort's (spec section 7).
//!
//! * Parallel radix ([`par_radix_sort_pairs`], the CPU baseline for the GPU
//!   sort): the same permutation as the LSD sort, computed cache-first: a
//!   parallel stable scatter on the most significant non-constant digit
//!   into 256 buckets, then LSD passes over the remaining digits inside each
//!   bucket (in parallel, in cache).
//!
//! Keys and values are separate slices, sorted together; inputs hold at
//! most `u32::MAX` pairs.

use crate::keys::key192_cmp;
use crate::scan::exclusive_scan_in_place;
use crate::settings::SortAlgorithm;
use rayon::prelude::*;
use std::cmp::Ordering;

/// A key that the LSD radix sort can take apart into 8-bit digits.
pub trait RadixKey: Copy + Send + Sync + bytemuck::Zeroable {
    /// Number of 8-bit digits.
    const DIGITS: usize;
    /// Digit `pass` (0 = least significant).
    fn digit(&self, pass: usize) -> usize;
}

impl RadixKey for u32 {
    const DIGITS: usize = 4;
    #[inline(always)]
    fn digit(&self, pass: usize) -> usize {
        ((*self >> (8 * pass)) & 0xff) as usize
    }
}

impl RadixKey for u64 {
    const DIGITS: usize = 8;
    #[inline(always)]
    fn digit(&self, pass: usize) -> usize {
        ((*self >> (8 * pass)) & 0xff) as usize
    }
}

/// 192-bit keys, word 0 least significant (spec section 7).
impl RadixKey for [u32; 6] {
    const DIGITS: usize = 24;
    #[inline(always)]
    fn digit(&self, pass: usize) -> usize {
        ((self[pass / 4] >> (8 * (pass % 4))) & 0xff) as usize
    }
}

fn check_pairs<K>(keys: &[K], values: &[u32], what: &str) {
    assert_eq!(keys.len(), values.len(), "{what}: one value per key");
    assert!(u32::try_from(keys.len()).is_ok(), "{what}: at most u32::MAX pairs");
}

/// Stable LSD radix sort of `(keys[i], values[i])` by key, sequential.
///
/// # Panics
/// If the lengths differ or exceed `u32::MAX`.
pub fn radix_sort_pairs<K: RadixKey>(keys: &mut [K], values: &mut [u32]) {
    check_pairs(keys, values, "radix_sort_pairs");
    let n = keys.len();
    if n < 2 {
        return;
    }
    // The digit histograms do not depend on the order: all in one read.
    let mut hist = vec![[0u32; 256]; K::DIGITS];
    for k in keys.iter() {
        for (p, h) in hist.iter_mut().enumerate() {
            h[k.digit(p)] += 1;
        }
    }
    let mut tmp_k: Vec<K> = vec![K::zeroed(); n];
    let mut tmp_v = vec![0u32; n];
    let mut in_tmp = false;
    for (p, h) in hist.iter_mut().enumerate() {
        if h.iter().any(|&c| c as usize == n) {
            continue; // every key has the same digit: the pass is the identity
        }
        exclusive_scan_in_place(h);
        let (sk, sv, dk, dv): (&[K], &[u32], &mut [K], &mut [u32]) = if in_tmp {
            (&tmp_k[..], &tmp_v[..], &mut *keys, &mut *values)
        } else {
            (&*keys, &*values, &mut tmp_k[..], &mut tmp_v[..])
        };
        for (k, &v) in sk.iter().zip(sv) {
            let d = k.digit(p);
            let o = h[d] as usize;
            dk[o] = *k;
            dv[o] = v;
            h[d] += 1;
        }
        in_tmp = !in_tmp;
    }
    if in_tmp {
        keys.copy_from_slice(&tmp_k);
        values.copy_from_slice(&tmp_v);
    }
}

/// The digit passes an LSD radix sort of `keys` runs: the digits that are
/// not the same in every key (a pass over a digit every key shares is the
/// identity and is skipped, here and on the GPU). 0 for fewer than 2 keys.
/// The GPU sort finds the same digits from the OR of the keys and of their
/// complements (`shaders/radix_sort.wgsl`, `varying_bits` and `plan`); this
/// is the report's `sort_passes` on the CPU backend.
pub fn radix_passes<K: RadixKey>(keys: &[K]) -> u32 {
    let Some(first) = keys.first() else { return 0 };
    // One pass over the keys, stopping once every digit has varied.
    let mut varying = vec![false; K::DIGITS];
    let mut count = 0;
    for k in keys {
        for (p, v) in varying.iter_mut().enumerate() {
            if !*v && k.digit(p) != first.digit(p) {
                *v = true;
                count += 1;
            }
        }
        if count == K::DIGITS {
            break;
        }
    }
    count as u32
}

/// Stable LSD radix sort of 32-bit keys with `u32` values (4 passes).
pub fn radix_sort_pairs32(keys: &mut [u32], values: &mut [u32]) {
    radix_sort_pairs(keys, values)
}

/// Stable LSD radix sort of 64-bit keys with `u32` values (8 passes).
pub fn radix_sort_pairs64(keys: &mut [u64], values: &mut [u32]) {
    radix_sort_pairs(keys, values)
}

/// Stable LSD radix sort of 192-bit keys (`[u32; 6]`, word 0 least
/// significant) with `u32` values: passes over words 0..6, skipping
/// constant digits (all-zero words).
pub fn radix_sort_pairs192(keys: &mut [[u32; 6]], values: &mut [u32]) {
    radix_sort_pairs(keys, values)
}

/// A pointer that rayon tasks may share; each task writes disjoint
/// positions.
#[derive(Clone, Copy)]
struct SharedMut<T>(*mut T);
unsafe impl<T: Send> Send for SharedMut<T> {}
unsafe impl<T: Send> Sync for SharedMut<T> {}
impl<T> SharedMut<T> {
    /// A method (not a field access) so that closures capture the whole
    /// wrapper, not the raw pointer.
    #[inline(always)]
    fn ptr(self) -> *mut T {
        self.0
    }
}

/// Below this many pairs the parallel sort runs the sequential one.
const PAR_MIN: usize = 1 << 16;
/// Buckets up to this many pairs are finished by an LSD sort in cache (two
/// buffers of 32-bit pairs: 2 MiB).
const LSD_MAX: usize = 1 << 17;
/// Pairs per task of the parallel histogram and scatter.
const SCATTER_CHUNK: usize = 1 << 18;

/// The histograms of the digits `passes` of `keys` (one tight loop per
/// digit: cheaper than one loop over several tables when `keys` is in cache).
fn digit_hists<K: RadixKey>(keys: &[K], passes: &[usize]) -> Vec<[u32; 256]> {
    passes
        .iter()
        .map(|&p| {
            let mut h = [0u32; 256];
            for k in keys {
                h[k.digit(p)] += 1;
            }
            h
        })
        .collect()
}

/// The histograms of the digits `passes` of `keys` in one read (for keys
/// in memory).
fn digit_hists_one_read<K: RadixKey>(keys: &[K], passes: &[usize]) -> Vec<[u32; 256]> {
    let mut h = vec![[0u32; 256]; passes.len()];
    for k in keys {
        for (hp, &p) in h.iter_mut().zip(passes) {
            hp[k.digit(p)] += 1;
        }
    }
    h
}

/// Whether every key has the same digit (the histogram has a single bin).
fn is_constant(h: &[u32; 256], n: usize) -> bool {
    h.iter().any(|&c| c as usize == n)
}

/// LSD passes over the digits `passes[i]` for `i` in `live`, whose global
/// histograms are `hists[i]`, ping-ponging between x (holding the data) and
/// y; the result ends in y if `into_y`, else in x.
#[allow(clippy::too_many_arguments)]
fn lsd_in_cache<K: RadixKey>(
    xk: &mut [K],
    xv: &mut [u32],
    yk: &mut [K],
    yv: &mut [u32],
    passes: &[usize],
    live: &[usize],
    hists: &mut [[u32; 256]],
    into_y: bool,
) {
    let n = xk.len();
    assert!(xv.len() == n && yk.len() == n && yv.len() == n, "lsd_in_cache: buffers of one length");
    let mut in_y = false;
    for &i in live {
        let p = passes[i];
        let off = &mut hists[i];
        exclusive_scan_in_place(off);
        let (sk, sv, dk, dv): (&[K], &[u32], &mut [K], &mut [u32]) =
            if in_y { (&*yk, &*yv, &mut *xk, &mut *xv) } else { (&*xk, &*xv, &mut *yk, &mut *yv) };
        for (k, &v) in sk.iter().zip(sv) {
            let d = k.digit(p);
            let o = off[d] as usize;
            // SAFETY: `off` is the exclusive scan of the histogram of exactly
            // these keys, so every o is below the length of dk and dv.
            unsafe {
                *dk.get_unchecked_mut(o) = *k;
                *dv.get_unchecked_mut(o) = v;
            }
            off[d] += 1;
        }
        in_y = !in_y;
    }
    if in_y != into_y {
        if in_y {
            xk.copy_from_slice(yk);
            xv.copy_from_slice(yv);
        } else {
            yk.copy_from_slice(xk);
            yv.copy_from_slice(xv);
        }
    }
}

/// Sorts the pairs in x by the digits `passes` (least significant first),
/// with y as scratch of the same length; the result ends in y if `into_y`,
/// else in x. Most significant live digit first as a stable (parallel)
/// scatter x -> y into 256 buckets, then every bucket recursively (in
/// parallel) with the buffers swapped; buckets of at most [`LSD_MAX`] pairs
/// are finished by LSD passes in cache. Every step is a stable counting
/// sort on one digit, and the buckets of a digit are contiguous, so the
/// result equals the LSD sort's.
fn msd_then_lsd<K: RadixKey>(
    xk: &mut [K],
    xv: &mut [u32],
    yk: &mut [K],
    yv: &mut [u32],
    passes: &[usize],
    into_y: bool,
) {
    let n = xk.len();
    // The unsafe scatter below relies on this.
    assert!(xv.len() == n && yk.len() == n && yv.len() == n, "msd_then_lsd: buffers of one length");
    let copy_if = |xk: &mut [K], xv: &mut [u32], yk: &mut [K], yv: &mut [u32]| {
        if into_y {
            yk.copy_from_slice(xk);
            yv.copy_from_slice(xv);
        }
    };
    if n < 2 || passes.is_empty() {
        return copy_if(xk, xv, yk, yv);
    }
    if n <= LSD_MAX {
        let mut hists = digit_hists(xk, passes);
        let live: Vec<usize> = (0..passes.len()).filter(|&i| !is_constant(&hists[i], n)).collect();
        return lsd_in_cache(xk, xv, yk, yv, passes, &live, &mut hists, into_y);
    }
    // The most significant non-constant digit, with per-chunk histograms:
    // first the top digit alone (one read from memory), and only if that is
    // constant all the others in one read.
    let per_chunk = |ps: &[usize]| -> Vec<Vec<[u32; 256]>> {
        xk.par_chunks(SCATTER_CHUNK).map(|c| digit_hists_one_read(c, ps)).collect()
    };
    let sum = |chunked: &[Vec<[u32; 256]>], i: usize| {
        let mut g = [0u32; 256];
        for c in chunked {
            for (a, b) in g.iter_mut().zip(&c[i]) {
                *a += b;
            }
        }
        g
    };
    let last = passes.len() - 1;
    let mut chunked = per_chunk(&passes[last..]);
    let mut top_global = sum(&chunked, 0);
    let mut top = last;
    let mut top_slot = 0;
    if is_constant(&top_global, n) {
        chunked = per_chunk(&passes[..last]);
        let Some(i) = (0..last).rev().find(|&i| !is_constant(&sum(&chunked, i), n)) else {
            return copy_if(xk, xv, yk, yv);
        };
        top = i;
        top_slot = i;
        top_global = sum(&chunked, i);
    }
    let lower = &passes[..top];
    // Stable scatter x -> y on the top digit: offsets digit-major, chunk-minor.
    let p = passes[top];
    let mut running = 0u32;
    let mut offsets: Vec<[u32; 256]> = vec![[0u32; 256]; chunked.len()];
    for d in 0..256 {
        for (o, h) in offsets.iter_mut().zip(&chunked) {
            o[d] = running;
            running += h[top_slot][d];
        }
    }
    drop(chunked);
    let out_k = SharedMut(yk.as_mut_ptr());
    let out_v = SharedMut(yv.as_mut_ptr());
    xk.par_chunks(SCATTER_CHUNK).zip(xv.par_chunks(SCATTER_CHUNK)).zip(offsets.into_par_iter()).for_each(
        |((ck, cv), mut off)| {
            let (ok, ov) = (out_k.ptr(), out_v.ptr());
            for (k, &v) in ck.iter().zip(cv) {
                let d = k.digit(p);
                let o = off[d] as usize;
                // SAFETY: the offsets of (digit, chunk) partition 0..n into
                // disjoint ranges sized by the chunk histograms, each written
                // by one task only, so o < n and no two writes alias.
                unsafe {
                    ok.add(o).write(*k);
                    ov.add(o).write(v);
                }
                off[d] += 1;
            }
        },
    );
    // The buckets, now in y; sorted on the lower digits back into x or y.
    let mut buckets = Vec::with_capacity(256);
    let (mut yk, mut yv, mut xk, mut xv) = (yk, yv, xk, xv);
    for &count in top_global.iter() {
        let c = count as usize;
        let (a, b) = std::mem::take(&mut yk).split_at_mut(c);
        yk = b;
        let (av, bv) = std::mem::take(&mut yv).split_at_mut(c);
        yv = bv;
        let (xa, xb) = std::mem::take(&mut xk).split_at_mut(c);
        xk = xb;
        let (xav, xbv) = std::mem::take(&mut xv).split_at_mut(c);
        xv = xbv;
        if c > 0 {
            buckets.push((a, av, xa, xav));
        }
    }
    buckets.into_par_iter().for_each(|(yk, yv, xk, xv)| msd_then_lsd(yk, yv, xk, xv, lower, !into_y));
}

/// Multithreaded stable radix sort (rayon) with 8-bit digits, the same
/// result as [`radix_sort_pairs`]: the CPU baseline for the GPU sort.
///
/// Not the GPU's pass structure: to stay out of memory, it scatters on the
/// most significant non-constant digit first (a parallel stable counting
/// sort by chunks: histogram per chunk, offsets by digit then chunk,
/// scatter per chunk), then sorts the 256 buckets in parallel, each by LSD
/// passes over the remaining digits in cache (recursing the same way on a
/// bucket too large for the cache). Every step is a stable counting sort,
/// so equal keys keep their input order.
///
/// # Panics
/// If the lengths differ or exceed `u32::MAX`.
pub fn par_radix_sort_pairs<K: RadixKey>(keys: &mut [K], values: &mut [u32]) {
    par_radix_sort_pairs_with(keys, values, &mut RadixScratch::new())
}

/// Scratch buffers of [`par_radix_sort_pairs_with`], kept between calls so
/// that a sort of a frame's keys does not page in fresh memory every time
/// (for 16.7M 32-bit pairs that is 128 MiB).
#[derive(Clone, Debug, Default)]
pub struct RadixScratch<K> {
    keys: Vec<K>,
    values: Vec<u32>,
}

impl<K: RadixKey> RadixScratch<K> {
    /// Empty scratch; it grows to the largest input sorted with it.
    pub fn new() -> Self {
        RadixScratch { keys: Vec::new(), values: Vec::new() }
    }
}

/// [`par_radix_sort_pairs`] with caller-kept scratch buffers.
///
/// # Panics
/// If the lengths differ or exceed `u32::MAX`.
pub fn par_radix_sort_pairs_with<K: RadixKey>(keys: &mut [K], values: &mut [u32], scratch: &mut RadixScratch<K>) {
    check_pairs(keys, values, "par_radix_sort_pairs");
    let n = keys.len();
    if n < PAR_MIN {
        return radix_sort_pairs(keys, values);
    }
    if scratch.keys.len() < n {
        scratch.keys.resize(n, K::zeroed());
        scratch.values.resize(n, 0);
    }
    let passes: Vec<usize> = (0..K::DIGITS).collect();
    msd_then_lsd(keys, values, &mut scratch.keys[..n], &mut scratch.values[..n], &passes, false);
}

/// Multithreaded [`radix_sort_pairs32`] (same permutation): the CPU baseline
/// for the GPU radix sort.
pub fn par_radix_sort_pairs32(keys: &mut [u32], values: &mut [u32]) {
    par_radix_sort_pairs(keys, values)
}

/// Multithreaded [`radix_sort_pairs64`].
pub fn par_radix_sort_pairs64(keys: &mut [u64], values: &mut [u32]) {
    par_radix_sort_pairs(keys, values)
}

/// Multithreaded [`radix_sort_pairs192`].
pub fn par_radix_sort_pairs192(keys: &mut [[u32; 6]], values: &mut [u32]) {
    par_radix_sort_pairs(keys, values)
}

// ---------------------------------------------------------------------------
// Bitonic
// ---------------------------------------------------------------------------

/// The `(k, j)` steps of the bitonic network on `m` elements (a power of
/// two): `k = 2, 4, ..., m`, and for each `k`, `j = k/2, k/4, ..., 1`. One
/// GPU dispatch per step. Empty for `m < 2`.
pub fn bitonic_steps(m: usize) -> impl Iterator<Item = (usize, usize)> {
    let log = if m < 2 { 0 } else { m.trailing_zeros() };
    (1..=log).flat_map(|lk| (0..lk).rev().map(move |lj| (1usize << lk, 1usize << lj)))
}

#[inline(always)]
fn compare_exchange<T: Copy + Ord>(lo: &mut [T], hi: &mut [T], ascending: bool) {
    for (a, b) in lo.iter_mut().zip(hi.iter_mut()) {
        let (x, y) = (*a, *b);
        let (mn, mx) = if y < x { (y, x) } else { (x, y) };
        if ascending {
            *a = mn;
            *b = mx;
        } else {
            *a = mx;
            *b = mn;
        }
    }
}

/// Step `(k, j)` of the network on `data`, whose element 0 has global index
/// `base` (a multiple of `2 j`) and whose length is a multiple of `2 j`.
fn bitonic_step_range<T: Copy + Ord>(data: &mut [T], base: usize, k: usize, j: usize) {
    for (c, block) in data.chunks_mut(2 * j).enumerate() {
        let ascending = ((base + c * 2 * j) & k) == 0;
        let (lo, hi) = block.split_at_mut(j);
        compare_exchange(lo, hi, ascending);
    }
}

/// Elements per rayon task of the parallel bitonic steps.
const BITONIC_TASK: usize = 1 << 14;

/// CPU twin of one bitonic dispatch, step `(k, j)`: for every `i` with bit
/// `j` clear and `l = i | j`, order `(data[i], data[l])` ascending when `i &
/// k == 0`, else descending. `data.len()` must be a power of two, `k` a
/// power of two in `2..=len`, `j` a power of two below `k`.
///
/// # Panics
/// If the sizes break these rules.
pub fn bitonic_step<T: Copy + Ord + Send>(data: &mut [T], k: usize, j: usize) {
    let m = data.len();
    assert!(m.is_power_of_two(), "bitonic_step: length {m} is not a power of two");
    assert!(k.is_power_of_two() && (2..=m).contains(&k), "bitonic_step: bad k {k}");
    assert!(j.is_power_of_two() && j < k, "bitonic_step: bad j {j}");
    if m < 2 * BITONIC_TASK {
        bitonic_step_range(data, 0, k, j);
    } else if 2 * j <= BITONIC_TASK {
        data.par_chunks_mut(BITONIC_TASK).enumerate().for_each(|(c, d)| bitonic_step_range(d, c * BITONIC_TASK, k, j));
    } else {
        data.par_chunks_mut(2 * j).enumerate().for_each(|(c, block)| {
            let ascending = ((c * 2 * j) & k) == 0;
            let (lo, hi) = block.split_at_mut(j);
            lo.par_chunks_mut(BITONIC_TASK)
                .zip(hi.par_chunks_mut(BITONIC_TASK))
                .for_each(|(l, h)| compare_exchange(l, h, ascending));
        });
    }
}

/// Bitonic sort of `data` (any length): pads to a power of two with
/// `sentinel` (which must compare `>=` every element), runs every step of
/// [`bitonic_steps`], and cuts the padding off.
pub fn bitonic_sort_padded<T: Copy + Ord + Send>(data: &mut [T], sentinel: T) {
    let n = data.len();
    if n < 2 {
        return;
    }
    let m = n.next_power_of_two();
    let mut buf = Vec::with_capacity(m);
    buf.extend_from_slice(data);
    buf.resize(m, sentinel);
    for (k, j) in bitonic_steps(m) {
        bitonic_step(&mut buf, k, j);
    }
    data.copy_from_slice(&buf[..n]);
}

/// Bitonic sort of `(keys[i], values[i])` comparing `(key, value)`
/// lexicographically (packed as `key << 32 | value`), padded with `(MAX,
/// MAX)`. With `values` = original indices it yields the stable radix sort's
/// permutation.
///
/// # Panics
/// If the lengths differ or exceed `u32::MAX`.
pub fn bitonic_sort_pairs32(keys: &mut [u32], values: &mut [u32]) {
    check_pairs(keys, values, "bitonic_sort_pairs32");
    let mut packed: Vec<u64> = keys.iter().zip(values.iter()).map(|(&k, &v)| ((k as u64) << 32) | v as u64).collect();
    bitonic_sort_padded(&mut packed, u64::MAX);
    for ((k, v), p) in keys.iter_mut().zip(values.iter_mut()).zip(&packed) {
        *k = (p >> 32) as u32;
        *v = *p as u32;
    }
}

/// A 192-bit key with its value, ordered by `(key as 192-bit integer, value)`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Pair192 {
    /// The key, word 0 least significant.
    pub key: [u32; 6],
    /// The payload.
    pub value: u32,
}

impl Ord for Pair192 {
    fn cmp(&self, other: &Self) -> Ordering {
        key192_cmp(&self.key, &other.key).then(self.value.cmp(&other.value))
    }
}

impl PartialOrd for Pair192 {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

/// Bitonic sort of 192-bit keys with values, comparing `(key, value)`,
/// padded with `([MAX; 6], MAX)`.
///
/// # Panics
/// If the lengths differ or exceed `u32::MAX`.
pub fn bitonic_sort_pairs192(keys: &mut [[u32; 6]], values: &mut [u32]) {
    check_pairs(keys, values, "bitonic_sort_pairs192");
    let mut pairs: Vec<Pair192> = keys.iter().zip(values.iter()).map(|(&key, &value)| Pair192 { key, value }).collect();
    bitonic_sort_padded(&mut pairs, Pair192 { key: [u32::MAX; 6], value: u32::MAX });
    for ((k, v), p) in keys.iter_mut().zip(values.iter_mut()).zip(&pairs) {
        *k = p.key;
        *v = p.value;
    }
}

/// Sorts 32-bit pairs with `alg` (radix: the multithreaded radix sort).
pub fn sort_pairs32(keys: &mut [u32], values: &mut [u32], alg: SortAlgorithm) {
    match alg {
        SortAlgorithm::Radix => par_radix_sort_pairs32(keys, values),
        SortAlgorithm::Bitonic => bitonic_sort_pairs32(keys, values),
    }
}

/// Sorts 192-bit pairs with `alg` (radix: the multithreaded radix sort).
pub fn sort_pairs192(keys: &mut [[u32; 6]], values: &mut [u32], alg: SortAlgorithm) {
    match alg {
        SortAlgorithm::Radix => par_radix_sort_pairs192(keys, values),
        SortAlgorithm::Bitonic => bitonic_sort_pairs192(keys, values),
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn radix_passes_are_the_digits_that_vary() {
        assert_eq!(super::radix_passes::<u32>(&[]), 0);
        assert_eq!(super::radix_passes(&[0xdead_beef_u32]), 0);
        assert_eq!(super::radix_passes(&[7u32, 7, 7]), 0);
        assert_eq!(super::radix_passes(&[0x0100u32, 0x0200, 0x0100]), 1);
        assert_eq!(super::radix_passes(&[0x2a_u32, 0xffff_ff2a]), 3);
        assert_eq!(super::radix_passes(&[1u32, 0x8000_0000]), 2);
        let wide = [[1u32, 0, 5, 0, 0, 0], [2, 0, 5, 0, 0x100, 0]];
        assert_eq!(super::radix_passes(&wide), 2);
    }

    use super::*;

    #[test]
    fn steps_of_8() {
        let s: Vec<_> = bitonic_steps(8).collect();
        assert_eq!(s, [(2, 1), (4, 2), (4, 1), (8, 4), (8, 2), (8, 1)]);
        assert_eq!(bitonic_steps(1).count(), 0);
        assert_eq!(bitonic_steps(0).count(), 0);
    }

    #[test]
    fn small_sorts() {
        let mut k = [3u32, 1, 3, 0, 1];
        let mut v = [0u32, 1, 2, 3, 4];
        radix_sort_pairs32(&mut k, &mut v);
        assert_eq!(k, [0, 1, 1, 3, 3]);
        assert_eq!(v, [3, 1, 4, 0, 2]);
        let mut k = [3u32, 1, 3, 0, 1];
        let mut v = [0u32, 1, 2, 3, 4];
        bitonic_sort_pairs32(&mut k, &mut v);
        assert_eq!(k, [0, 1, 1, 3, 3]);
        assert_eq!(v, [3, 1, 4, 0, 2]);
    }
}

//! Compress-sort-decompress (spec section 7, paper section 3.3, after
//! Garanzha and Loop 2010), on the 32-bit keys of the `static-1d` slots.
//!
//! 1. Compress ([`csd_compress`], paper 3.3.1): run-length blocks of equal
//!    adjacent keys: head flags, exclusive scan, block start/size/key
//!    ([`crate::rle`]).
//! 2. Sort ([`csd_sort`], paper 3.3.2): the pairs `(block key, block index)`
//!    sorted by key with the radix or the bitonic sort. The block index as
//!    the value makes equal keys keep their block order (stable; the
//!    bitonic sort compares `(key, index)`), so the result equals a stable
//!    sort of the rays by key.
//! 3. Decompress ([`csd_decompress`], paper 3.3.3): `O[i]` = size of the
//!    `i`-th sorted block ([`csd_gather_sizes`]), exclusive scan of `O` →
//!    where each block starts in the output; `H = [MARKER; n]`, `H[O[i]] =`
//!    start of the `i`-th sorted block ([`csd_scatter_starts`]); the
//!    inclusive segmented scan of `H` ([`inclusive_segmented_scan`]) fills
//!    each block's run `start, start + 1, ...`: `perm[i]` is the slot traced
//!    `i`-th.

use crate::rle::{rle_compress, RleBlocks};
use crate::scan::{exclusive_scan, inclusive_segmented_scan, MARKER};
use crate::settings::SortAlgorithm;
use crate::sort::sort_pairs32;
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// The sorted blocks: `key[i]` is the key of the `i`-th block in sorted
/// order and `block[i]` its index in [`RleBlocks`].
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct SortedBlocks {
    /// Block keys in sorted order.
    pub key: Vec<u32>,
    /// Block indices in sorted order.
    pub block: Vec<u32>,
}

/// Wall time of the three phases, milliseconds (paper Figure 4).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct CsdTimings {
    /// Run-length encoding.
    pub compress_ms: f64,
    /// Sorting the blocks.
    pub sort_ms: f64,
    /// Decompression into the ray permutation.
    pub decompress_ms: f64,
}

/// Phase 1: run-length blocks of `keys` (paper 3.3.1).
pub fn csd_compress(keys: &[u32]) -> RleBlocks {
    rle_compress(keys)
}

/// Phase 2: the blocks sorted by key, block index as the value (paper
/// 3.3.2), with the radix or the bitonic sort.
pub fn csd_sort(blocks: &RleBlocks, sort: SortAlgorithm) -> SortedBlocks {
    let mut key = blocks.key.clone();
    let mut block: Vec<u32> = (0..blocks.len() as u32).collect();
    sort_pairs32(&mut key, &mut block, sort);
    SortedBlocks { key, block }
}

/// CPU twin of the size gather of decompression: `o[i] =
/// sizes[order[i]]` (the paper's `O`, before its scan).
///
/// # Panics
/// If `o.len() != order.len()` or an index is out of range.
pub fn csd_gather_sizes(sizes: &[u32], order: &[u32], o: &mut [u32]) {
    assert_eq!(order.len(), o.len(), "csd_gather_sizes: one size per sorted block");
    for (dst, &b) in o.iter_mut().zip(order) {
        *dst = sizes[b as usize];
    }
}

/// CPU twin of the start scatter of decompression: `h[offsets[i]] =
/// starts[order[i]]` for every sorted block `i` (`h` filled with
/// [`MARKER`] beforehand).
///
/// # Panics
/// If `offsets.len() != order.len()` or an index is out of range.
pub fn csd_scatter_starts(starts: &[u32], order: &[u32], offsets: &[u32], h: &mut [u32]) {
    assert_eq!(order.len(), offsets.len(), "csd_scatter_starts: one offset per sorted block");
    for (&b, &off) in order.iter().zip(offsets) {
        h[off as usize] = starts[b as usize];
    }
}

/// Phase 3: the ray permutation from the blocks in sorted order `order`
/// (paper 3.3.3): sizes gathered in sorted order, exclusive scan (output
/// offsets; the total is the ray count), `H = [MARKER; n]`, starts
/// scattered to the offsets, inclusive segmented scan of `H`.
///
/// # Panics
/// If `order` is not a permutation of the block indices (then the result
/// would not be a permutation).
pub fn csd_decompress(blocks: &RleBlocks, order: &[u32]) -> Vec<u32> {
    assert_eq!(order.len(), blocks.len(), "csd_decompress: one sorted entry per block");
    let mut o = vec![0u32; order.len()];
    csd_gather_sizes(&blocks.size, order, &mut o);
    let mut offsets = vec![0u32; order.len()];
    let n = exclusive_scan(&o, &mut offsets) as usize;
    let mut h = vec![MARKER; n];
    csd_scatter_starts(&blocks.start, order, &offsets, &mut h);
    let mut perm = vec![0u32; n];
    inclusive_segmented_scan(&h, &mut perm);
    perm
}

/// Compress-sort-decompress of `keys` (spec section 7, paper 3.3): the
/// permutation of ray slots, `perm[i]` = slot traced `i`-th. Equal to the
/// stable sort of the slots by key.
pub fn compress_sort_decompress(keys: &[u32], sort: SortAlgorithm) -> Vec<u32> {
    compress_sort_decompress_timed(keys, sort).0
}

/// [`compress_sort_decompress`] with the wall time of each phase.
pub fn compress_sort_decompress_timed(keys: &[u32], sort: SortAlgorithm) -> (Vec<u32>, CsdTimings) {
    let t0 = Instant::now();
    let blocks = csd_compress(keys);
    let t1 = Instant::now();
    let sorted = csd_sort(&blocks, sort);
    let t2 = Instant::now();
    let perm = csd_decompress(&blocks, &sorted.block);
    let t3 = Instant::now();
    let ms = |a: Instant, b: Instant| (b - a).as_secs_f64() * 1e3;
    (perm, CsdTimings { compress_ms: ms(t0, t1), sort_ms: ms(t1, t2), decompress_ms: ms(t2, t3) })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn worked_example() {
        // keys  5 5 3 3 3 5 9
        // blocks (start,size,key): (0,2,5) (2,3,3) (5,1,5) (6,1,9)
        // sorted by key, stable: block 1 (3), block 0 (5), block 2 (5), block 3 (9)
        // O = [3, 2, 1, 1], offsets = [0, 3, 5, 6]
        // H = [2, M, M, 0, M, 5, 6] -> perm = [2, 3, 4, 0, 1, 5, 6]
        let keys = [5, 5, 3, 3, 3, 5, 9];
        for sort in SortAlgorithm::ALL {
            let blocks = csd_compress(&keys);
            let sorted = csd_sort(&blocks, sort);
            assert_eq!(sorted.block, [1, 0, 2, 3]);
            assert_eq!(sorted.key, [3, 5, 5, 9]);
            assert_eq!(csd_decompress(&blocks, &sorted.block), [2, 3, 4, 0, 1, 5, 6]);
        }
        assert!(compress_sort_decompress(&[], SortAlgorithm::Radix).is_empty());
    }
}

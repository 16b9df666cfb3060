//! Run-length encoding of keys: the compression phase of
//! compress-sort-decompress (spec section 7, paper section 3.3.1), as the
//! GPU does it:
//!
//! 1. [`rle_head_flags`]: `flags[i] = 1` where a run starts (`i == 0` or
//!    `keys[i] != keys[i - 1]`), else 0 (the paper's `H` array; the paper
//!    only says "differs from the previous ray", we make ray 0 a head so that
//!    every ray belongs to a block).
//! 2. [`exclusive_scan`] of the flags: the block index of every head, and
//!    the block count as the total.
//! 3. [`rle_emit_heads`]: every head `i` of block `b` writes `start[b] = i`
//!    and `key[b] = keys[i]`.
//! 4. [`rle_block_sizes`]: `size[b] = start[b + 1] - start[b]`, with `n` as
//!    the start after the last block (the paper's "size at position i is
//!    computed via `H[i+1]-H[i]`" on the start positions). It is a pass of its
//!    own because a head cannot see the next block's start before step 3
//!    has finished.
//!
//! [`rle_emit_blocks`] runs steps 3 and 4; [`rle_compress`] runs all four.
//! Ray positions are `u32` (at most `u32::MAX` rays).

use crate::scan::exclusive_scan;

/// Run-length blocks of equal adjacent keys (paper section 3.3.1).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct RleBlocks {
    /// Position of the block's first ray in the input.
    pub start: Vec<u32>,
    /// Number of rays in the block (at least 1).
    pub size: Vec<u32>,
    /// The key shared by the block's rays.
    pub key: Vec<u32>,
}

impl RleBlocks {
    /// Number of blocks.
    pub fn len(&self) -> usize {
        self.start.len()
    }

    /// Whether there are no blocks (no rays).
    pub fn is_empty(&self) -> bool {
        self.start.is_empty()
    }

    /// Number of rays encoded (the sum of the sizes).
    pub fn ray_count(&self) -> usize {
        self.size.iter().map(|&s| s as usize).sum()
    }

    /// Expands the blocks back into the key sequence.
    pub fn decode(&self) -> Vec<u32> {
        let mut out = Vec::with_capacity(self.ray_count());
        for (&k, &s) in self.key.iter().zip(&self.size) {
            out.extend(std::iter::repeat_n(k, s as usize));
        }
        out
    }
}

/// CPU twin of the head-flag pass: `flags[i] = 1` if `i == 0` or `keys[i] !=
/// keys[i - 1]`, else 0.
///
/// # Panics
/// If `flags.len() != keys.len()`.
pub fn rle_head_flags(keys: &[u32], flags: &mut [u32]) {
    assert_eq!(keys.len(), flags.len(), "rle_head_flags: one flag per key");
    for (i, f) in flags.iter_mut().enumerate() {
        *f = (i == 0 || keys[i] != keys[i - 1]) as u32;
    }
}

/// CPU twin of the head-emission pass: for every head `i` (`flags[i] == 1`)
/// with block index `b = block_ids[i]` (the exclusive scan of the flags),
/// `starts[b] = i` and `block_keys[b] = keys[i]`. `starts` and `block_keys`
/// have the block count's length.
///
/// # Panics
/// If the lengths disagree or a block index is out of range.
pub fn rle_emit_heads(keys: &[u32], flags: &[u32], block_ids: &[u32], starts: &mut [u32], block_keys: &mut [u32]) {
    assert_eq!(keys.len(), flags.len(), "rle_emit_heads: one flag per key");
    assert_eq!(keys.len(), block_ids.len(), "rle_emit_heads: one block id per key");
    assert_eq!(starts.len(), block_keys.len(), "rle_emit_heads: one start and one key per block");
    for i in 0..keys.len() {
        if flags[i] != 0 {
            let b = block_ids[i] as usize;
            starts[b] = i as u32;
            block_keys[b] = keys[i];
        }
    }
}

/// CPU twin of the block-size pass: `sizes[b] = starts[b + 1] - starts[b]`,
/// `sizes[last] = n - starts[last]`.
///
/// # Panics
/// If `sizes.len() != starts.len()`.
pub fn rle_block_sizes(starts: &[u32], n: u32, sizes: &mut [u32]) {
    assert_eq!(starts.len(), sizes.len(), "rle_block_sizes: one size per block");
    for b in 0..starts.len() {
        let end = if b + 1 < starts.len() { starts[b + 1] } else { n };
        sizes[b] = end.wrapping_sub(starts[b]);
    }
}

/// Block emission (paper section 3.3.1): [`rle_emit_heads`] then
/// [`rle_block_sizes`] with `n = keys.len()`. `starts`, `sizes` and
/// `block_keys` have the block count's length (the flags' scan total).
///
/// # Panics
/// If the lengths disagree.
pub fn rle_emit_blocks(
    keys: &[u32],
    flags: &[u32],
    block_ids: &[u32],
    starts: &mut [u32],
    sizes: &mut [u32],
    block_keys: &mut [u32],
) {
    rle_emit_heads(keys, flags, block_ids, starts, block_keys);
    rle_block_sizes(starts, keys.len() as u32, sizes);
}

/// Run-length encodes `keys`: head flags, exclusive scan, block emission.
///
/// # Panics
/// If `keys.len() > u32::MAX`.
pub fn rle_compress(keys: &[u32]) -> RleBlocks {
    assert!(u32::try_from(keys.len()).is_ok(), "rle_compress: at most u32::MAX rays");
    let n = keys.len();
    let mut flags = vec![0u32; n];
    rle_head_flags(keys, &mut flags);
    let mut block_ids = vec![0u32; n];
    let count = exclusive_scan(&flags, &mut block_ids) as usize;
    let mut blocks = RleBlocks { start: vec![0; count], size: vec![0; count], key: vec![0; count] };
    rle_emit_blocks(keys, &flags, &block_ids, &mut blocks.start, &mut blocks.size, &mut blocks.key);
    blocks
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn small() {
        let keys = [5, 5, 3, 3, 3, 5, 9];
        let b = rle_compress(&keys);
        assert_eq!(b.start, [0, 2, 5, 6]);
        assert_eq!(b.size, [2, 3, 1, 1]);
        assert_eq!(b.key, [5, 3, 5, 9]);
        assert_eq!(b.decode(), keys);
        assert!(rle_compress(&[]).is_empty());
    }
}

//! The CPU twin of `shaders/tile_sort.wgsl`: the `tile-sort` order
//! (extension E8 of `docs/spec-extensions.md`; issue 13's "orders that need
//! no global sort").
//!
//! The slots are cut into tiles of [`TILE_SORT_SLOTS`] consecutive slots
//! (the last one shorter); within each tile the slots are put in a stable
//! counting-sort order of their bin, `keys[s] >>` [`TILE_SORT_SHIFT`] (the
//! top 4 bits of the octahedral key: a 4 x 4 grid of direction cells over
//! the octahedral map). `perm[i]` is the slot traced `i`-th. A tile never
//! leaves its range, so the GPU pass sorts each tile in one work group's
//! memory, in one dispatch, with no synchronisation between groups: the
//! Direct3D 12 real-time AO sample's tile-local sort, without its global
//! pass.
//!
//! With the `static-1d` slot numbering (`h * N + k`, hits in pixel order)
//! a tile of 2,048 slots is 128 consecutive hit pixels at 16 samples, a
//! strip of about one row of a 128-pixel-wide region: the rays that a
//! static order would have traced together, regrouped by direction.

use rayon::prelude::*;

/// Slots per tile: 128 threads of 16 slots each (the GPU pass's work
/// group), whose bin counts (16 bins x 128 threads x 4 bytes = 8 KiB) fit
/// the WebGPU default of 16 KiB of work-group memory.
pub const TILE_SORT_SLOTS: usize = 2048;
/// Bins of the counting sort.
pub const TILE_SORT_BINS: u32 = 16;
/// The bin of a slot is its key shifted right by this.
pub const TILE_SORT_SHIFT: u32 = 28;

/// `tile_sort` (entry `sort_tiles`): `perm[t * T + i]` for every tile `t`
/// of `T =` [`TILE_SORT_SLOTS`] slots of `keys` is the `i`-th slot of the
/// tile in the stable order of `keys[s] >>` [`TILE_SORT_SHIFT`].
///
/// # Panics
/// If `perm` is shorter than `keys`.
pub fn tile_sort(keys: &[u32], perm: &mut [u32]) {
    let perm = &mut perm[..keys.len()];
    perm.par_chunks_mut(TILE_SORT_SLOTS).zip(keys.par_chunks(TILE_SORT_SLOTS)).enumerate().for_each(
        |(t, (out, tile))| {
            let base = (t * TILE_SORT_SLOTS) as u32;
            let mut offset = [0u32; TILE_SORT_BINS as usize];
            for &k in tile {
                offset[(k >> TILE_SORT_SHIFT) as usize] += 1;
            }
            let mut run = 0;
            for o in &mut offset {
                let c = *o;
                *o = run;
                run += c;
            }
            for (i, &k) in tile.iter().enumerate() {
                let b = (k >> TILE_SORT_SHIFT) as usize;
                out[offset[b] as usize] = base + i as u32;
                offset[b] += 1;
            }
        },
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_tile_is_a_stable_sort_of_its_bins() {
        for n in [0usize, 1, 7, 2047, 2048, 2049, 10_001] {
            let keys: Vec<u32> = (0..n as u32).map(|i| i.wrapping_mul(2_654_435_761).rotate_left(i % 7)).collect();
            let mut perm = vec![u32::MAX; n];
            tile_sort(&keys, &mut perm);
            for (t, (out, tile)) in perm.chunks(TILE_SORT_SLOTS).zip(keys.chunks(TILE_SORT_SLOTS)).enumerate() {
                let base = (t * TILE_SORT_SLOTS) as u32;
                let mut expect: Vec<u32> = (base..base + tile.len() as u32).collect();
                expect.sort_by_key(|&s| keys[s as usize] >> TILE_SORT_SHIFT);
                assert_eq!(out, &expect[..], "n={n} tile {t}");
            }
        }
    }

    #[test]
    fn by_hand() {
        // Bins 3, 1, 3, 0 -> slots 3, 1, 0, 2.
        let keys = [3 << 28, 1 << 28, (3 << 28) | 5, 7];
        let mut perm = [0; 4];
        tile_sort(&keys, &mut perm);
        assert_eq!(perm, [3, 1, 0, 2]);
    }
}

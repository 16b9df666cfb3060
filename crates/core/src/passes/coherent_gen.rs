//! The CPU twin of `shaders/coherent_gen.wgsl`: the `coherent-gen` order
//! (issue 13 item 2, "orders that need no global sort"): the AO rays are
//! generated straight into `tile-sort`'s order.
//!
//! `tile-sort` runs three passes before the trace: the origins' box
//! (`hit_aabb`, read back by the host), a key per slot (`hit_keys`, 4
//! bytes a slot written) and the tile sort reading those keys back. Its
//! bins need none of that: a bin is the top 4 bits of the octahedral key
//! of the ray's direction alone. So `coherent_gen` makes each slot's ray
//! in registers from the hit frame (the same `ao_ray` as `ao_ray_gen` and
//! `hit_keys`), takes its bin, and places the slot in its tile's stable
//! counting order in work-group memory, in one dispatch: no key buffer, no
//! origin box, no host round trip. The permutation is `tile-sort`'s, bit
//! for bit ([`crate::passes::tile_sort`] of the octahedral keys of
//! [`crate::passes::hit_keys_zoo32`]), which this twin computes exactly so.

use super::hit_keys::hit_keys_zoo32;
use super::tile_sort::tile_sort;
use crate::key_zoo::KeyFamily;
use crate::keys::KeyParams;
use crate::layout::{AoParams, HitPoint};

/// `coherent_gen` (entry `generate`): `perm[t * T + i]` for every tile `t`
/// of `T =` [`super::TILE_SORT_SLOTS`] of the frame's `perm.len()` AO ray
/// slots is the tile's `i`-th slot in the stable order of its ray's
/// direction bin (`tile-sort`'s bins: the octahedral key's top 4 bits).
/// Inputs in binding order: `ao`, `halton`, `points`; `perm` last.
///
/// # Panics
/// If a slot is past `points.len() * ao.spp` or its sample past `halton`.
pub fn coherent_gen(ao: &AoParams, halton: &[[f32; 2]], points: &[HitPoint], perm: &mut [u32]) {
    // The octahedral key reads no origin: any box gives the same bits.
    let params = KeyParams::default();
    let mut keys = vec![0u32; perm.len()];
    hit_keys_zoo32(&params, KeyFamily::Octahedral, 0, ao, halton, points, &mut keys);
    tile_sort(&keys, perm);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::passes::tests_support::random_points;
    use crate::passes::{ao_ray, TILE_SORT_SHIFT, TILE_SORT_SLOTS};
    use crate::sampling::halton_table;

    /// Every tile holds its own slots, each once, in bin order, and
    /// within a bin in slot order.
    #[test]
    fn each_tile_is_its_slots_in_stable_direction_bin_order() {
        for (hits, spp) in [(0usize, 16u32), (1, 1), (127, 16), (128, 16), (129, 16), (700, 3)] {
            let points = random_points(hits, 7 + hits as u64);
            let halton = halton_table(spp);
            let ao = AoParams { spp, scramble: 0, radius: 0.5, hit_count: hits as u32 };
            let n = hits * spp as usize;
            let mut perm = vec![u32::MAX; n];
            coherent_gen(&ao, &halton, &points, &mut perm);
            let bin = |s: u32| {
                let (h, k) = (s as usize / spp as usize, s as usize % spp as usize);
                let r = ao_ray(&ao, halton[k], &points[h], h as u32);
                crate::key_zoo::zoo_key32(&KeyParams::default(), KeyFamily::Octahedral, r.origin(), r.dir(), r.t_max)
                    >> TILE_SORT_SHIFT
            };
            for (t, tile) in perm.chunks(TILE_SORT_SLOTS).enumerate() {
                let base = (t * TILE_SORT_SLOTS) as u32;
                let mut want: Vec<u32> = (base..base + tile.len() as u32).collect();
                want.sort_by_key(|&s| bin(s));
                assert_eq!(tile, &want[..], "{hits} hits x {spp} spp, tile {t}");
            }
        }
    }
}

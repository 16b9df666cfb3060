//! The order a frame's trace passes consumed, as a 64-bit digest (the
//! report's `order_digest` and `shadow_order_digest`): FNV-1a 64 over the
//! little-endian `u32` slot ids of the rays in the order the trace steps
//! traced them, batch after batch.
//!
//! Slot ids are canonical, whatever the layout a ray set is traced in: an
//! AO ray of hit `h` and sample `k` is `h * N + k` (so `static-1d`'s
//! digest is that of `0, 1, 2, ...` and `static-3d`'s k-major batches map
//! back to it), a shadow ray of hit `h` and light `l` is `h * L + l`. Two
//! orders with the same permutation of slots (e.g. `hash32` and `csd32`,
//! which sort by the same key, stably) give the same digest; any other
//! difference in what is traced when changes it. Both backends compute it
//! from what their trace steps consumed: the CPU from its traced batches,
//! the GPU from the permutation read back from the device.

use crate::schedule::RaySet;
use crate::settings::Order;

/// How a frame lays a ray set out for its trace steps, to map a traced
/// batch back to canonical slots ([`OrderDigest::push_batch`]).
#[derive(Clone, Copy, Debug)]
pub struct TracedLayout<'a> {
    /// The frame's order.
    pub order: Order,
    /// Hit pixels.
    pub hits: u32,
    /// Rays per hit pixel: `N` for AO rays, the light count for shadow rays.
    pub per_hit: u32,
    /// A dynamic order's permutation of the set: canonical slots in traced
    /// order (empty for the static orders).
    pub perm: &'a [u32],
    /// `static-3d`: the hit indices in (x, y) tile order (empty otherwise).
    pub grid: &'a [u32],
}

/// FNV-1a 64 over slot ids, pushed in traced order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct OrderDigest(u64);

impl Default for OrderDigest {
    fn default() -> Self {
        OrderDigest(0xcbf2_9ce4_8422_2325)
    }
}

impl OrderDigest {
    /// Adds the next traced slot.
    pub fn push(&mut self, slot: u32) {
        for b in slot.to_le_bytes() {
            self.0 ^= b as u64;
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }

    /// Adds the next traced slots, in order.
    pub fn extend(&mut self, slots: impl IntoIterator<Item = u32>) {
        for s in slots {
            self.push(s);
        }
    }

    /// Adds the canonical slots of the trace batch `first .. first + count`
    /// of `set` (slots, or samples for `static-3d`'s AO batches), in the
    /// order the batch is traced.
    pub fn push_batch(&mut self, set: RaySet, layout: &TracedLayout<'_>, first: u32, count: u32) {
        let end = first + count;
        match (set, layout.order) {
            (_, order) if order.is_dynamic() => self.extend(layout.perm[first as usize..end as usize].iter().copied()),
            (RaySet::Ao, Order::Static3d) => self.extend(static_3d_slots(layout.grid, layout.per_hit, first, count)),
            (RaySet::Ao, _) => self.extend(first..end),
            (RaySet::Shadow, order) => self.extend(
                (first..end).map(|s| canonical_shadow_slot(s, layout.hits, layout.per_hit, order == Order::Static3d)),
            ),
        }
    }

    /// The digest of `slots`, in order.
    pub fn of(slots: impl IntoIterator<Item = u32>) -> Self {
        let mut d = OrderDigest::default();
        d.extend(slots);
        d
    }

    /// The digest as 16 hex digits (the report's form).
    pub fn hex(&self) -> String {
        format!("{:016x}", self.0)
    }
}

/// The canonical AO slots a `static-3d` batch traces: per sample `k` of
/// `k0 .. k0 + k_count`, the hit pixels in the (x, y) work-group tile order
/// `grid` (hit indices, as `order::static_3d_order` with one sample gives
/// them), each as `h * spp + k`.
fn static_3d_slots(grid: &[u32], spp: u32, k0: u32, k_count: u32) -> impl Iterator<Item = u32> + '_ {
    (k0..k0 + k_count).flat_map(move |k| grid.iter().map(move |&h| h * spp + k))
}

/// The canonical shadow slot (`h * lights + l`) of layout slot `slot` of a
/// frame with `hits` hit pixels: light-major layouts (`static-3d`) hold
/// `l * hits + h` there, pixel-major ones the canonical id itself.
fn canonical_shadow_slot(slot: u32, hits: u32, lights: u32, light_major: bool) -> u32 {
    if light_major && hits > 0 {
        let (l, h) = (slot / hits, slot % hits);
        h * lights + l
    } else {
        slot
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn digests_follow_the_order_and_the_canonical_slots() {
        assert_eq!(OrderDigest::default().hex(), "cbf29ce484222325");
        assert_ne!(OrderDigest::of([0, 1]), OrderDigest::of([1, 0]));
        // 2 hits x 2 samples, grid order (1, 0): k = 0 then 1.
        let slots: Vec<u32> = static_3d_slots(&[1, 0], 2, 0, 2).collect();
        assert_eq!(slots, [2, 0, 3, 1]);
        // 3 hits x 2 lights, light-major slot 4 = light 1, hit 1 = canonical 3.
        assert_eq!(canonical_shadow_slot(4, 3, 2, true), 3);
        assert_eq!(canonical_shadow_slot(4, 3, 2, false), 4);
    }
}

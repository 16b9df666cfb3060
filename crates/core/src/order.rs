//! The five ray orders of spec section 7, and extension E8's `tile-sort`, as permutations of ray slots
//! (paper section 3).
//!
//! Slots: the AO ray of hit `h` (index into the compacted list of hit
//! pixels, numbered in pixel order) and sample `k` lives at slot `h * N + k`
//! (the `static-1d` order). An order is a permutation `perm` of all slots
//! (those of samples below the surface, `t_max = 0`, included; the trace
//! pass skips them): the renderer traces `rays[perm[0]], rays[perm[1]],
//! ...`, and [`gather`] is the CPU twin of the pass that reorders the rays.
//!
//! | order | permutation |
//! | --- | --- |
//! | `static-1d` | identity ([`static_1d_order`]); the pass runs 1-D work groups of [`STATIC_1D_GROUP`] |
//! | `static-3d` | the `(x, y, k)` dispatch order of 8 x 16 x 1 work groups ([`static_3d_order`]) |
//! | `hash32` | stable sort of the slots by the 32-bit key ([`hash32_order`]) |
//! | `hash192` | stable sort by the 192-bit key ([`hash192_order`]) |
//! | `csd32` | 32-bit keys through compress-sort-decompress ([`csd_order`]) |
//! | `tile-sort` | each tile of 2,048 slots in the stable order of its 4-bit direction bins ([`crate::passes::tile_sort`], extension E8) |
//! | `coherent-gen` | the `tile-sort` permutation, made in the pass that makes the rays ([`crate::passes::coherent_gen`]) |
//!
//! The dynamic orders are stable: equal keys keep their `static-1d` order,
//! with the radix sort and with the bitonic sort (which compares `(key,
//! slot)`), so both algorithms give the same permutation.

use crate::csd::compress_sort_decompress_timed;
use crate::key_zoo::{keys_zoo32, keys_zoo64, KeyFamily};
use crate::keys::{keys_hash192, keys_hash32, keys_hash64, keys_split32, ray_aabb, KeyParams, KeySplit};
use crate::layout::AoRay;
use crate::passes::tile_sort;
use crate::settings::{Order, SortAlgorithm, SortKey};
use crate::sort::{sort_pairs192, sort_pairs32};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// Work-group size of the `static-1d` trace pass.
pub const STATIC_1D_GROUP: u32 = 128;
/// Work-group size `(x, y, k)` of the `static-3d` trace pass.
pub const STATIC_3D_GROUP: [u32; 3] = [8, 16, 1];

/// Inputs that do not describe a frame's ray slots.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum OrderError {
    /// The hit map does not have one entry per pixel.
    #[error("hit map has {got} entries for a {width}x{height} image")]
    HitMapSize {
        /// Image width.
        width: u32,
        /// Image height.
        height: u32,
        /// Entries given.
        got: usize,
    },
    /// A hit map entry is not the pixel's index in the compacted hit list.
    #[error("hit map entry of pixel {pixel} is {got}; expected {expected} (hits numbered in pixel order) or u32::MAX")]
    HitMapOrder {
        /// The pixel.
        pixel: usize,
        /// Its entry.
        got: u32,
        /// The number of hit pixels before it.
        expected: u32,
    },
    /// The ray count is not `hits * N`.
    #[error("{got} rays for {hits} hit pixels x {spp} samples")]
    RayCount {
        /// Rays given.
        got: usize,
        /// Hit pixels.
        hits: u32,
        /// Samples per pixel.
        spp: u32,
    },
    /// A sort key this order cannot use (see [`SortKey`]).
    #[error("order {order} cannot sort by key {key}")]
    Key {
        /// The order.
        order: &'static str,
        /// The key's name.
        key: String,
    },
    /// `hits * N` does not fit the `u32` slot indices.
    #[error("{hits} hit pixels x {spp} samples do not fit u32 ray slots")]
    TooManySlots {
        /// Hit pixels.
        hits: u32,
        /// Samples per pixel.
        spp: u32,
    },
}

/// Checks a hit map (`hit_of_pixel[p]` = index of pixel `p` in the
/// compacted hit list, `u32::MAX` for background, hits numbered in pixel
/// order) and returns the number of hit pixels.
pub fn hit_count(width: u32, height: u32, hit_of_pixel: &[u32]) -> Result<u32, OrderError> {
    if hit_of_pixel.len() as u64 != width as u64 * height as u64 {
        return Err(OrderError::HitMapSize { width, height, got: hit_of_pixel.len() });
    }
    let mut hits = 0u32;
    for (pixel, &h) in hit_of_pixel.iter().enumerate() {
        if h == u32::MAX {
            continue;
        }
        if h != hits {
            return Err(OrderError::HitMapOrder { pixel, got: h, expected: hits });
        }
        hits += 1;
    }
    Ok(hits)
}

/// `hits * spp` as a slot count, if it fits `u32`.
pub fn slot_count(hits: u32, spp: u32) -> Result<usize, OrderError> {
    hits.checked_mul(spp).map(|n| n as usize).ok_or(OrderError::TooManySlots { hits, spp })
}

/// `static-1d`: the identity on `n` slots (pixel-major, `h * N + k`).
pub fn static_1d_order(n: usize) -> Vec<u32> {
    (0..n as u32).collect()
}

/// `static-3d` (spec section 7, paper section 3.1): the slots in the order
/// in which a dispatch of `ceil(W/8) x ceil(H/16) x N` work groups of 8 x 16
/// x 1 threads over `(x, y, k)` visits them, work groups in dispatch order
/// (`gx` fastest, then `gy`, then `gz = k`), threads within a group `lx`
/// fastest, then `ly`. Thread `(x = 8 gx + lx, y = 16 gy + ly, k = gz)`
/// contributes slot `hit_of_pixel[y W + x] * N + k` when `x < W`, `y < H` and
/// the pixel was hit.
pub fn static_3d_order(width: u32, height: u32, spp: u32, hit_of_pixel: &[u32]) -> Result<Vec<u32>, OrderError> {
    let hits = hit_count(width, height, hit_of_pixel)?;
    let n = slot_count(hits, spp)?;
    let [sx, sy, _] = STATIC_3D_GROUP;
    let (gw, gh) = (width.div_ceil(sx), height.div_ceil(sy));
    let (w, h) = (width as usize, height as usize);
    let mut perm = Vec::with_capacity(n);
    for k in 0..spp {
        for gy in 0..gh {
            for gx in 0..gw {
                for ly in 0..sy {
                    let y = (gy * sy + ly) as usize;
                    if y >= h {
                        break;
                    }
                    let row = &hit_of_pixel[y * w..(y + 1) * w];
                    for lx in 0..sx {
                        let x = (gx * sx + lx) as usize;
                        if x >= w {
                            break;
                        }
                        let hit = row[x];
                        if hit != u32::MAX {
                            perm.push(hit * spp + k);
                        }
                    }
                }
            }
        }
    }
    debug_assert_eq!(perm.len(), n);
    Ok(perm)
}

/// `hash32`: the slots stably sorted by their 32-bit keys (pairs `(key,
/// slot)` through the radix or the bitonic sort).
pub fn hash32_order(keys: &[u32], sort: SortAlgorithm) -> Vec<u32> {
    let mut k = keys.to_vec();
    let mut perm = static_1d_order(keys.len());
    sort_pairs32(&mut k, &mut perm, sort);
    perm
}

/// `hash192`: the slots stably sorted by their 192-bit keys.
pub fn hash192_order(keys: &[[u32; 6]], sort: SortAlgorithm) -> Vec<u32> {
    let mut k = keys.to_vec();
    let mut perm = static_1d_order(keys.len());
    sort_pairs192(&mut k, &mut perm, sort);
    perm
}

/// `csd32`: the 32-bit keys through compress-sort-decompress (paper
/// section 3.3); the same permutation as [`hash32_order`].
pub fn csd_order(keys: &[u32], sort: SortAlgorithm) -> Vec<u32> {
    compress_sort_decompress_timed(keys, sort).0
}

/// CPU twin of the gather pass: `out[i] = rays[perm[i]]`.
///
/// # Panics
/// If `out.len() != perm.len()` or an index is out of range.
pub fn gather(rays: &[AoRay], perm: &[u32], out: &mut [AoRay]) {
    assert_eq!(perm.len(), out.len(), "gather: one output per permutation entry");
    out.par_chunks_mut(1 << 14).zip(perm.par_chunks(1 << 14)).for_each(|(out, perm)| {
        for (o, &p) in out.iter_mut().zip(perm) {
            *o = rays[p as usize];
        }
    });
}

/// Wall time of the ordering phases, milliseconds. Phases an order does
/// not run are 0.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct OrderTimings {
    /// The ray-AABB reduction.
    pub aabb_ms: f64,
    /// The key pass.
    pub keys_ms: f64,
    /// Run-length encoding (`csd32`).
    pub compress_ms: f64,
    /// The sort (of the rays, or of the blocks for `csd32`).
    pub sort_ms: f64,
    /// Decompression (`csd32`).
    pub decompress_ms: f64,
    /// Everything, building the `static-*` permutations included.
    pub total_ms: f64,
}

/// An order of a frame's AO rays.
#[derive(Clone, Debug, PartialEq)]
pub struct OrderedRays {
    /// `perm[i]` = the slot traced `i`-th.
    pub perm: Vec<u32>,
    /// Time spent on each phase.
    pub timings: OrderTimings,
}

/// Orders the AO rays of a frame (spec section 7): `rays` in slot order
/// (`hit * spp + k`), `hit_of_pixel` the compacted hit index of each pixel
/// (`u32::MAX` for background). The dynamic orders key every slot relative
/// to the AABB of all slot origins ([`ray_aabb`]).
pub fn order_rays(
    order: Order,
    sort: SortAlgorithm,
    rays: &[AoRay],
    width: u32,
    height: u32,
    spp: u32,
    hit_of_pixel: &[u32],
) -> Result<OrderedRays, OrderError> {
    order_rays_keyed(order, sort, SortKey::SPEC, rays, width, height, spp, hit_of_pixel)
}

/// [`order_rays`] with the key `hash32` and `csd32` sort by (see
/// [`SortKey`]; [`order_rays`] uses the spec's key). Other 32-bit splits
/// key through [`KeySplit`]; the 64-bit key ([`keys_hash64`]) sorts as the
/// two low words of a 192-bit key with the others zero (the same
/// permutation as a 64-bit stable sort, and the GPU's layout); the family
/// keys of extension E7 ([`SortKey::Family`]) key through
/// [`crate::key_zoo`], their 64-bit forms as the 64-bit key. The
/// BVH-leaf keys ([`SortKey::Leaf`]) need the hit frame and a BVH, which
/// rays alone do not carry: refused ([`OrderError::Key`]) for the orders
/// that read the key; the frame engine makes them.
#[allow(clippy::too_many_arguments)]
pub fn order_rays_keyed(
    order: Order,
    sort: SortAlgorithm,
    key: SortKey,
    rays: &[AoRay],
    width: u32,
    height: u32,
    spp: u32,
    hit_of_pixel: &[u32],
) -> Result<OrderedRays, OrderError> {
    let start = Instant::now();
    let key_error = || OrderError::Key { order: order.name(), key: key.name() };
    // A leaf key (extension E11) needs the hit frame and a BVH, which ray
    // records do not carry: the frame engine makes it (`hit_keys`).
    let leaf = matches!(key, SortKey::Leaf { .. }) && matches!(order, Order::Hash32 | Order::Csd32);
    if key.validate().is_err() || (key.is_wide() && order == Order::Csd32) || leaf {
        return Err(key_error());
    }
    let hits = hit_count(width, height, hit_of_pixel)?;
    let n = slot_count(hits, spp)?;
    if rays.len() != n {
        return Err(OrderError::RayCount { got: rays.len(), hits, spp });
    }
    let ms = |a: Instant| a.elapsed().as_secs_f64() * 1e3;
    let mut t = OrderTimings::default();
    let keyed = |t: &mut OrderTimings| {
        let t0 = Instant::now();
        let (min, max) = ray_aabb(rays);
        let params = KeyParams::from_aabb(min, max);
        t.aabb_ms = ms(t0);
        params
    };
    let perm = match order {
        Order::Static1d => static_1d_order(n),
        Order::Static3d => static_3d_order(width, height, spp, hit_of_pixel)?,
        Order::Hash32 if key.is_wide() => {
            let params = keyed(&mut t);
            let t0 = Instant::now();
            let mut k64 = vec![0u64; n];
            match key {
                SortKey::Family { family, .. } => keys_zoo64(&params, family, rays, &mut k64),
                _ => keys_hash64(&params, rays, &mut k64),
            }
            let keys: Vec<[u32; 6]> = k64.iter().map(|&k| [k as u32, (k >> 32) as u32, 0, 0, 0, 0]).collect();
            t.keys_ms = ms(t0);
            let t0 = Instant::now();
            let perm = hash192_order(&keys, sort);
            t.sort_ms = ms(t0);
            perm
        }
        Order::Hash32 | Order::Csd32 => {
            let params = keyed(&mut t);
            let t0 = Instant::now();
            let mut keys = vec![0u32; n];
            match key {
                SortKey::Split32 { origin_bits, dir_bits } if key != SortKey::SPEC => {
                    let split = KeySplit::new(origin_bits as u32, dir_bits as u32).map_err(|_| key_error())?;
                    keys_split32(&params, &split, rays, &mut keys);
                }
                SortKey::Family { family, .. } => keys_zoo32(&params, family, rays, &mut keys),
                _ => keys_hash32(&params, rays, &mut keys),
            }
            t.keys_ms = ms(t0);
            if order == Order::Hash32 {
                let t0 = Instant::now();
                let perm = hash32_order(&keys, sort);
                t.sort_ms = ms(t0);
                perm
            } else {
                let (perm, c) = compress_sort_decompress_timed(&keys, sort);
                t.compress_ms = c.compress_ms;
                t.sort_ms = c.sort_ms;
                t.decompress_ms = c.decompress_ms;
                perm
            }
        }
        // The same permutation: `coherent-gen` only makes it in one pass.
        Order::TileSort | Order::CoherentGen => {
            let params = keyed(&mut t);
            let t0 = Instant::now();
            let mut keys = vec![0u32; n];
            keys_zoo32(&params, KeyFamily::Octahedral, rays, &mut keys);
            t.keys_ms = ms(t0);
            let t0 = Instant::now();
            let mut perm = vec![0u32; n];
            tile_sort(&keys, &mut perm);
            t.sort_ms = ms(t0);
            perm
        }
        Order::Hash192 => {
            let params = keyed(&mut t);
            let t0 = Instant::now();
            let mut keys = vec![[0u32; 6]; n];
            keys_hash192(&params, rays, &mut keys);
            t.keys_ms = ms(t0);
            let t0 = Instant::now();
            let perm = hash192_order(&keys, sort);
            t.sort_ms = ms(t0);
            perm
        }
    };
    t.total_ms = ms(start);
    Ok(OrderedRays { perm, timings: t })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn static_3d_small() {
        // 9 x 2 image, all hit, N = 2: groups (gx=0: x 0..8), (gx=1: x 8), per k.
        let hit: Vec<u32> = (0..18).collect();
        let perm = static_3d_order(9, 2, 2, &hit).unwrap();
        let mut expect = Vec::new();
        for k in 0..2 {
            for y in 0..2 {
                for x in 0..8 {
                    expect.push((y * 9 + x) * 2 + k);
                }
            }
            for y in 0..2 {
                expect.push((y * 9 + 8) * 2 + k);
            }
        }
        assert_eq!(perm, expect);
    }
}

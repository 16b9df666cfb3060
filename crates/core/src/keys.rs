//! Ray keys: the 32-bit and 192-bit hashes of spec section 7 (paper
//! section 3.2, Algorithm 1), the ray AABB they are relative to, and the
//! CPU twins of the key passes (`ray_aabb`, `keys_hash32`, `keys_hash192`).
//!
//! # What the spec fixes and how it is computed here
//!
//! Spec section 7 is normative: keys must be identical between a CPU twin
//! and its GPU pass, so nothing here uses division, `acos` or `atan2`
//! (WGSL allows 2.5 ulp for division and looser bounds for the
//! transcendentals):
//!
//! * `translate(o) = clamp((o - aabb.min) * inv_extent, 0, 1)` per axis, with
//!   `inv_extent = 1 / (aabb.max - aabb.min)` computed once on the host
//!   ([`KeyParams::from_aabb`]) and passed to the pass; an axis of zero (or
//!   non-finite) extent gets `inv_extent = 0`, so it maps to 0.
//! * The theta bin counts the f32 constants `cos(pi i / 16)`, `i = 1..=15`
//!   ([`COS_THETA_EDGES`]) that are `>= d.z`.
//! * The phi bin comes from the signs of `d.y cos(a_j) - d.x sin(a_j)` for
//!   the sector edges `a_j = -pi + 2 pi j / 16` ([`PHI_EDGE_COS`],
//!   [`PHI_EDGE_SIN`]); see [`phi_bin16`] for the derivation and the
//!   signed-zero cases that follow IEEE `atan2`.
//!
//! These select the same bins as the literal formulas of the spec
//! ([`key32_reference`]) except within rounding of a bin edge.
//!
//! # Edge constants
//!
//! The constants are the f32 roundings of the exact values `cos(pi i / B)`,
//! computed in f64 after reducing the angle to the first octant by symmetry
//! and rounded once to f32 ([`cos_pi_frac`]). The reduction makes the values
//! at multiples of `pi / 2` exact: `cos(pi * 8 / 16)` is `0.0`, not the
//! `6.1e-17` that a naive `(PI / 2.0).cos()` gives (the only difference from
//! the naive f64 rounding, at theta edge 8 and phi edges 4 and 12). The GPU
//! receives the same f32 values (keep `shaders/shared/keys.wgsl` in sync).
//!
//! # Bit layout of the 32-bit key
//!
//! * bits 0..24: the three origin axes quantised to 8 bits
//!   (`min(255, floor(t * 256))`), Morton-interleaved with x in the lowest
//!   bit: bit `3 i` = `x_i`, `3 i + 1` = `y_i`, `3 i + 2` = `z_i`.
//! * bits 24..32: the phi and theta bins (4 bits each), interleaved with phi
//!   as the lower bit of each pair: bit `24 + 2 i` = `phi_i`,
//!   `24 + 2 i + 1` = `theta_i`. This is the paper's
//!   `HASH2(d_x, d_y) << 24` with `d_x` the phi part and `d_y` the theta part,
//!   `HASH2` interleaving like `HASH3` (first argument lowest).
//!
//! # The 192-bit key
//!
//! Origin axes `t * 2^24` truncated and clamped to `2^24 - 1`, direction
//! components `(d + 1) * 0.5 * 2^21` truncated and clamped to `[0, 2^21 - 1]`,
//! the six components interleaved bit by bit as the paper's `COLLECTBITS`:
//! bit `i` of component `c` (`c` = 0, 1, 2 origin x, y, z; 3, 4, 5 direction
//! x, y, z) lands at global bit `g = c + 6 i`, word `g >> 5`, bit `g & 31`.
//! Keys are `[u32; 6]`, word 0 least significant, compared as a 192-bit
//! unsigned integer ([`key192_cmp`]). Word 5 is always 0 and word 4 uses only
//! its bits 0..=12 (bit `2 + 6 * 23 = 140` is the highest that can be set).
//!
//! # The ray AABB
//!
//! `aabb_rays` is the AABB of the origins of all ray slots, including the
//! slots of samples below the surface (`t_max = 0`): every slot of a hit
//! pixel carries that pixel's offset origin (the ray generation pass writes
//! it for every sample), so including them changes nothing and spares the
//! reduction a branch.

use crate::layout::AoRay;
use crate::origin_grid::{OriginGridTable, GRID_ROWS};
use bytemuck::{Pod, Zeroable};
use glam::Vec3;
use rayon::prelude::*;
use std::cmp::Ordering;

/// Rays per rayon task in the key passes.
const CHUNK: usize = 1 << 14;

/// The uniform of the key passes (spec section 7): the ray AABB's minimum
/// and the reciprocal of its extent, computed once on the host, and the
/// origin grid (extension E10: the box's even grid, or the quantile grid
/// of [`crate::origin_grid`] with its table).
///
/// Mirrored in `shaders/shared/keys.wgsl` (size and offsets checked by
/// `crates/gpu/tests/bindings_reflection.rs`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct KeyParams {
    /// `aabb_rays.min`.
    pub aabb_min: [f32; 3],
    /// The origin grid: [`GRID_BOX`] (spec section 7) or [`GRID_QUANTILE`]
    /// (`grid_table` maps each axis's box coordinate first).
    pub grid: u32,
    /// `1 / (aabb_rays.max - aabb_rays.min)` per axis; 0 for an axis of zero
    /// or non-finite extent.
    pub inv_extent: [f32; 3],
    /// Padding to a 16-byte row.
    pub _pad1: u32,
    /// The quantile grid's table (read only when `grid` is
    /// [`GRID_QUANTILE`]; zero otherwise).
    pub grid_table: OriginGridTable,
}
const _: () = assert!(std::mem::size_of::<KeyParams>() == 32 + 16 * GRID_ROWS);

/// [`KeyParams::grid`] of the box's even grid (spec section 7).
pub const GRID_BOX: u32 = 0;
/// [`KeyParams::grid`] of the quantile grid (extension E10).
pub const GRID_QUANTILE: u32 = 1;

impl KeyParams {
    /// The parameters for the AABB `[min, max]`: `inv_extent = 1 / (max -
    /// min)` per axis (f32), replaced by 0 where the extent is not greater
    /// than 0 or the reciprocal is not finite (a flat axis maps to 0, spec
    /// section 7); the box grid.
    pub fn from_aabb(min: Vec3, max: Vec3) -> Self {
        let ext = max - min;
        let inv = |e: f32| {
            if e > 0.0 {
                let r = 1.0 / e;
                if r.is_finite() {
                    return r;
                }
            }
            0.0
        };
        KeyParams {
            aabb_min: min.to_array(),
            grid: GRID_BOX,
            inv_extent: [inv(ext.x), inv(ext.y), inv(ext.z)],
            _pad1: 0,
            grid_table: OriginGridTable::default(),
        }
    }

    /// [`KeyParams::from_aabb`] of [`ray_aabb`]`(rays)`.
    pub fn from_rays(rays: &[AoRay]) -> Self {
        let (min, max) = ray_aabb(rays);
        KeyParams::from_aabb(min, max)
    }

    /// These parameters with the quantile grid of the origin histogram
    /// `counts` (extension E10; [`OriginGridTable::from_histogram`]; the
    /// counts of `origin_histogram` over these parameters' box).
    pub fn with_quantile_grid(self, counts: &[u32]) -> Self {
        KeyParams { grid: GRID_QUANTILE, grid_table: OriginGridTable::from_histogram(counts), ..self }
    }
}

/// Errors of the configurable keys.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum KeyError {
    /// A direction bin count that is not a power of two in `1..=65536`.
    #[error("direction bin count {0} is not a power of two in 1..=65536")]
    BadBinCount(u32),
    /// A split whose bits do not fit the key.
    #[error("key split of {origin_bits} bits per origin axis and {dir_bits} bits per angle does not fit 32 bits")]
    SplitTooWide {
        /// Bits per origin axis.
        origin_bits: u32,
        /// Bits per direction angle.
        dir_bits: u32,
    },
}

// ---------------------------------------------------------------------------
// AABB and translate
// ---------------------------------------------------------------------------

/// CPU twin of the ray-AABB reduction: the AABB `(min, max)` of the origins
/// of all ray slots, `t_max = 0` slots included (see the module docs).
///
/// An empty slice gives the reduction's identity `(+inf, -inf)`, for which
/// [`KeyParams::from_aabb`] yields `inv_extent = 0`. NaN coordinates are
/// ignored (`f32::min`/`max` semantics; WGSL leaves that undefined, the ray
/// generation never produces them).
pub fn ray_aabb(rays: &[AoRay]) -> (Vec3, Vec3) {
    let fold = |(lo, hi): ([f32; 3], [f32; 3]), r: &AoRay| {
        let mut lo = lo;
        let mut hi = hi;
        for a in 0..3 {
            lo[a] = lo[a].min(r.origin[a]);
            hi[a] = hi[a].max(r.origin[a]);
        }
        (lo, hi)
    };
    let merge = |(alo, ahi): ([f32; 3], [f32; 3]), (blo, bhi): ([f32; 3], [f32; 3])| {
        let mut lo = alo;
        let mut hi = ahi;
        for a in 0..3 {
            lo[a] = lo[a].min(blo[a]);
            hi[a] = hi[a].max(bhi[a]);
        }
        (lo, hi)
    };
    let identity = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
    let (lo, hi) = rays.par_chunks(CHUNK).map(|c| c.iter().fold(identity, fold)).reduce(|| identity, merge);
    (Vec3::from_array(lo), Vec3::from_array(hi))
}

/// `translate(o) = clamp((o - aabb.min) * inv_extent, 0, 1)` per axis (spec
/// section 7: a multiply by the host's `inv_extent`, not a division; an axis
/// of zero extent maps to 0), then, with the quantile grid (extension E10),
/// each axis through [`OriginGridTable::map`]. NaN (e.g. `inf * 0`) maps
/// to 0.
#[inline]
pub fn translate(params: &KeyParams, o: Vec3) -> [f32; 3] {
    let t = translate_box(params, o);
    if params.grid == GRID_BOX {
        return t;
    }
    [params.grid_table.map(0, t[0]), params.grid_table.map(1, t[1]), params.grid_table.map(2, t[2])]
}

/// The origin's place in the box, `clamp((o - aabb.min) * inv_extent, 0,
/// 1)` per axis (spec section 7), whatever the grid: the coordinate the
/// origin histogram bins and the quantile grid maps.
#[inline]
pub fn translate_box(params: &KeyParams, o: Vec3) -> [f32; 3] {
    let o = o.to_array();
    let mut t = [0.0f32; 3];
    for a in 0..3 {
        let v = (o[a] - params.aabb_min[a]) * params.inv_extent[a];
        // Written so that NaN (and -0) gives 0: `clamp` would keep NaN.
        t[a] = if v > 0.0 { v.min(1.0) } else { 0.0 };
    }
    t
}

/// `min(2^bits - 1, floor(t * 2^bits))` for `t` in `[0, 1]` (the scaling by
/// a power of two is exact; NaN or negative gives 0). `bits <= 24`.
#[inline]
pub fn quantize(t: f32, bits: u32) -> u32 {
    debug_assert!(bits <= 24);
    let scale = (1u32 << bits) as f32;
    ((t * scale) as u32).min((1u32 << bits) - 1)
}

// ---------------------------------------------------------------------------
// Direction bins
// ---------------------------------------------------------------------------

/// Direction bins per angle of the spec's 32-bit key.
pub const DIR_BINS: u32 = 16;

/// `cos(pi i / 16)` for `i = 1..=15` (index `i - 1`), f32: the theta edges.
/// Equal to [`DirBins::new`]`(16)`'s table (tested).
pub const COS_THETA_EDGES: [f32; 15] = [
    0.980_785_25,
    0.923_879_5,
    0.831_469_6,
    0.707_106_77,
    0.555_570_24,
    0.382_683_43,
    0.195_090_32,
    0.0,
    -0.195_090_32,
    -0.382_683_43,
    -0.555_570_24,
    -0.707_106_77,
    -0.831_469_6,
    -0.923_879_5,
    -0.980_785_25,
];

/// `cos(a_j)` for the phi sector edges `a_j = -pi + 2 pi j / 16`,
/// `j = 1..=15` (index `j - 1`), f32.
pub const PHI_EDGE_COS: [f32; 15] = [
    -0.923_879_5,
    -0.707_106_77,
    -0.382_683_43,
    0.0,
    0.382_683_43,
    0.707_106_77,
    0.923_879_5,
    1.0,
    0.923_879_5,
    0.707_106_77,
    0.382_683_43,
    0.0,
    -0.382_683_43,
    -0.707_106_77,
    -0.923_879_5,
];

/// `sin(a_j)` for the phi sector edges `a_j = -pi + 2 pi j / 16`,
/// `j = 1..=15` (index `j - 1`), f32.
pub const PHI_EDGE_SIN: [f32; 15] = [
    -0.382_683_43,
    -0.707_106_77,
    -0.923_879_5,
    -1.0,
    -0.923_879_5,
    -0.707_106_77,
    -0.382_683_43,
    0.0,
    0.382_683_43,
    0.707_106_77,
    0.923_879_5,
    1.0,
    0.923_879_5,
    0.707_106_77,
    0.382_683_43,
];

/// `cos(pi * num / den)` in f64, with the angle first reduced by symmetry to
/// `[0, pi/4]` so that multiples of `pi/2` come out exact (0, 1, -1).
/// `den > 0`.
pub fn cos_pi_frac(num: i64, den: i64) -> f64 {
    debug_assert!(den > 0);
    // cos is even and 2pi-periodic (2pi = 2 den).
    let mut n = num.rem_euclid(2 * den);
    if n > den {
        n = 2 * den - n; // cos(2pi - x) = cos(x)
    }
    if n == 0 {
        return 1.0;
    }
    if n == den {
        return -1.0;
    }
    if 2 * n == den {
        return 0.0;
    }
    if 2 * n > den {
        return -cos_pi_frac(den - n, den); // cos(pi - x) = -cos(x)
    }
    if 4 * n > den {
        // cos(x) = sin(pi/2 - x), pi/2 - pi n/den = pi (den - 2n) / (2 den)
        return (std::f64::consts::PI * (den - 2 * n) as f64 / (2 * den) as f64).sin();
    }
    (std::f64::consts::PI * n as f64 / den as f64).cos()
}

/// `sin(pi * num / den) = cos(pi * (2 num - den) / (2 den))`, see [`cos_pi_frac`].
pub fn sin_pi_frac(num: i64, den: i64) -> f64 {
    cos_pi_frac(2 * num - den, 2 * den)
}

/// Edge tables of the direction bins for any power-of-two bin count `B`
/// (the configurable keys of [`KeySplit`] and [`key64`]; `B = 16` gives the
/// constants above).
#[derive(Clone, Debug, PartialEq)]
pub struct DirBins {
    bins: u32,
    /// `cos(pi i / B)`, `i = 1..B`.
    cos_theta: Vec<f32>,
    /// `cos(a_j)`, `a_j = -pi + 2 pi j / B`, `j = 1..B`.
    phi_cos: Vec<f32>,
    /// `sin(a_j)`.
    phi_sin: Vec<f32>,
}

impl DirBins {
    /// The tables for `bins` bins per angle, a power of two in `1..=65536`.
    pub fn new(bins: u32) -> Result<Self, KeyError> {
        if !bins.is_power_of_two() || bins > 65536 {
            return Err(KeyError::BadBinCount(bins));
        }
        let b = bins as i64;
        let cos_theta = (1..b).map(|i| cos_pi_frac(i, b) as f32).collect();
        let phi_cos = (1..b).map(|j| cos_pi_frac(2 * j - b, b) as f32).collect();
        let phi_sin = (1..b).map(|j| sin_pi_frac(2 * j - b, b) as f32).collect();
        Ok(DirBins { bins, cos_theta, phi_cos, phi_sin })
    }

    /// Bins per angle.
    pub fn bins(&self) -> u32 {
        self.bins
    }

    /// The theta edges `cos(pi i / B)`, `i = 1..B` (index `i - 1`).
    pub fn cos_theta_edges(&self) -> &[f32] {
        &self.cos_theta
    }

    /// The phi edges `(cos a_j, sin a_j)`, `j = 1..B` (index `j - 1`).
    pub fn phi_edges(&self) -> (&[f32], &[f32]) {
        (&self.phi_cos, &self.phi_sin)
    }

    /// Theta bin of `d`: the number of edges `cos(pi i / B) >= d.z`, see
    /// [`theta_bin16`]. O(B).
    #[inline]
    pub fn theta_bin(&self, d: Vec3) -> u32 {
        theta_count(d.z, &self.cos_theta)
    }

    /// Phi bin of `d`, see [`phi_bin16`]. O(B).
    #[inline]
    pub fn phi_bin(&self, d: Vec3) -> u32 {
        phi_count(d, self.bins, &self.phi_cos, &self.phi_sin)
    }
}

#[inline]
fn theta_count(z: f32, cos_edges: &[f32]) -> u32 {
    cos_edges.iter().map(|&c| (z <= c) as u32).sum()
}

#[inline]
fn phi_count(d: Vec3, bins: u32, cos_a: &[f32], sin_a: &[f32]) -> u32 {
    if bins == 1 {
        return 0;
    }
    let half = (bins / 2) as usize;
    let (x, y) = (d.x, d.y);
    let cross_nonneg = |j: usize| ((y * cos_a[j - 1] - x * sin_a[j - 1]) >= 0.0) as u32;
    if y > 0.0 {
        // phi in (0, pi): edges a_j <= 0 (j <= half) all below phi.
        half as u32 + (half + 1..bins as usize).map(cross_nonneg).sum::<u32>()
    } else if y < 0.0 {
        // phi in (-pi, 0): edges a_j >= 0 (j >= half) all above phi.
        (1..half).map(cross_nonneg).sum::<u32>()
    } else if x > 0.0 || (x == 0.0 && x.is_sign_positive()) {
        // y = +-0, x > 0 or x = +0: atan2 = +-0, bin B/2.
        half as u32
    } else if y.is_sign_negative() {
        // y = -0, x < 0 or x = -0: atan2 = -pi, bin 0. (Also y NaN with sign bit set.)
        0
    } else {
        // y = +0, x < 0 or x = -0: atan2 = +pi, bin B - 1 (the min of the spec).
        bins - 1
    }
}

/// The spec's theta bin (16 bins) without `acos` (spec section 7): the
/// number of `i` in `1..=15` with `d.z <= cos(pi i / 16)`
/// ([`COS_THETA_EDGES`]).
///
/// `theta >= pi i / 16` exactly when `d.z <= cos(pi i / 16)` (cos decreases on
/// `[0, pi]`), so the count is `min(15, floor(acos(clamp(d.z, -1, 1)) / pi *
/// 16))` except within rounding of an edge; `d.z = 1` gives 0, `d.z = -1`
/// gives 15, `d.z = 0` gives 8 (exactly on edge 8, like exact math), NaN
/// gives 0.
#[inline]
pub fn theta_bin16(d: Vec3) -> u32 {
    theta_count(d.z, &COS_THETA_EDGES)
}

/// The spec's phi bin (16 bins) without `atan2` (spec section 7).
///
/// The reference is `phi = atan2(d.y, d.x)` in `[-pi, pi]` (IEEE signed-zero
/// semantics) and `bin = min(15, floor((phi + pi) / (2 pi) * 16))`, i.e. the
/// number of sector edges `a_j = -pi + 2 pi j / 16`, `j = 1..=15`, with
/// `a_j <= phi`. For two angles in an open half-turn, `a_j <= phi` exactly
/// when `sin(phi - a_j) >= 0`, and `|d_xy| sin(phi - a_j) = d.y cos(a_j) -
/// d.x sin(a_j) = cross_j`. Hence:
///
/// * `d.y > 0` (`phi` in `(0, pi)`): the edges `j <= 8` (`a_j <= 0`) are all
///   below `phi`, and for `j` in `9..=15` (`a_j` in `(0, pi)`) the sign of
///   `cross_j` decides: `bin = 8 + #{j in 9..=15 : cross_j >= 0}`.
/// * `d.y < 0` (`phi` in `(-pi, 0)`): the edges `j >= 8` are all above:
///   `bin = #{j in 1..=7 : cross_j >= 0}`.
/// * `d.y = +-0`: as `atan2`: `d.x > 0` or `d.x = +0` gives `phi = +-0`, bin
///   8; `d.x < 0` or `d.x = -0` gives `phi = +pi` (bin 15) when `d.y = +0`,
///   `-pi` (bin 0) when `d.y = -0`.
///
/// A NaN `d.y` falls in the last two cases by its sign bit (undefined in
/// the spec). Checked against the f32 and f64 `atan2` formulas on millions
/// of random directions and on the axis and diagonal directions in the tests.
#[inline]
pub fn phi_bin16(d: Vec3) -> u32 {
    phi_count(d, DIR_BINS, &PHI_EDGE_COS, &PHI_EDGE_SIN)
}

/// Theta bin of `d` for `bins` bins (a power of two); `bins = 16` uses the
/// spec's constants, other counts build their table on each call (use
/// [`DirBins`] in loops).
///
/// # Panics
/// If `bins` is not a power of two in `1..=65536`.
pub fn theta_bin(d: Vec3, bins: u32) -> u32 {
    if bins == DIR_BINS {
        return theta_bin16(d);
    }
    match DirBins::new(bins) {
        Ok(t) => t.theta_bin(d),
        Err(e) => panic!("{e}"),
    }
}

/// Phi bin of `d` for `bins` bins (a power of two); see [`theta_bin`].
///
/// # Panics
/// If `bins` is not a power of two in `1..=65536`.
pub fn phi_bin(d: Vec3, bins: u32) -> u32 {
    if bins == DIR_BINS {
        return phi_bin16(d);
    }
    match DirBins::new(bins) {
        Ok(t) => t.phi_bin(d),
        Err(e) => panic!("{e}"),
    }
}

/// The spec's literal theta bin: `min(B - 1, floor(acos(clamp(d.z, -1, 1)) /
/// pi * B))` in f32 (for tests; not bit-stable across implementations).
pub fn theta_bin_reference(d: Vec3, bins: u32) -> u32 {
    let theta = d.z.clamp(-1.0, 1.0).acos();
    ((theta / std::f32::consts::PI * bins as f32).floor() as u32).min(bins - 1)
}

/// The spec's literal phi bin: `min(B - 1, floor((atan2(d.y, d.x) + pi) /
/// (2 pi) * B))` in f32 (for tests).
pub fn phi_bin_reference(d: Vec3, bins: u32) -> u32 {
    let phi = d.y.atan2(d.x);
    (((phi + std::f32::consts::PI) / (2.0 * std::f32::consts::PI) * bins as f32).floor() as u32).min(bins - 1)
}

// ---------------------------------------------------------------------------
// Bit interleaving
// ---------------------------------------------------------------------------

/// Spreads the low 10 bits of `x` to every third bit (bit `i` -> `3 i`).
#[inline]
pub fn part1by2_u32(x: u32) -> u32 {
    let mut x = x & 0x3ff;
    x = (x | (x << 16)) & 0x0300_00ff;
    x = (x | (x << 8)) & 0x0300_f00f;
    x = (x | (x << 4)) & 0x030c_30c3;
    x = (x | (x << 2)) & 0x0924_9249;
    x
}

/// Spreads the low 21 bits of `x` to every third bit of a u64.
#[inline]
pub fn part1by2_u64(x: u64) -> u64 {
    let mut x = x & 0x1f_ffff;
    x = (x | (x << 32)) & 0x001f_0000_0000_ffff;
    x = (x | (x << 16)) & 0x001f_0000_ff00_00ff;
    x = (x | (x << 8)) & 0x100f_00f0_0f00_f00f;
    x = (x | (x << 4)) & 0x10c3_0c30_c30c_30c3;
    x = (x | (x << 2)) & 0x1249_2492_4924_9249;
    x
}

/// Spreads the low 16 bits of `x` to every other bit (bit `i` -> `2 i`).
#[inline]
pub fn part1by1_u32(x: u32) -> u32 {
    let mut x = x & 0xffff;
    x = (x | (x << 8)) & 0x00ff_00ff;
    x = (x | (x << 4)) & 0x0f0f_0f0f;
    x = (x | (x << 2)) & 0x3333_3333;
    x = (x | (x << 1)) & 0x5555_5555;
    x
}

/// The paper's `HASH3`: Morton code of three 10-bit values, `x` lowest.
#[inline]
pub fn morton3(x: u32, y: u32, z: u32) -> u32 {
    part1by2_u32(x) | (part1by2_u32(y) << 1) | (part1by2_u32(z) << 2)
}

/// The paper's `HASH2`: Morton code of two 16-bit values, `x` lowest.
#[inline]
pub fn morton2(x: u32, y: u32) -> u32 {
    part1by1_u32(x) | (part1by1_u32(y) << 1)
}

// ---------------------------------------------------------------------------
// 32-bit keys
// ---------------------------------------------------------------------------

/// The spec's 32-bit key (section 7) of a ray with origin `o` and direction
/// `d`: `morton3(q_x, q_y, q_z) | morton2(phi_bin, theta_bin) << 24`, with
/// `q = min(255, floor(translate(o) * 256))` and the 16-bin direction bins
/// of [`phi_bin16`] and [`theta_bin16`].
#[inline]
pub fn key32(params: &KeyParams, o: Vec3, d: Vec3) -> u32 {
    let t = translate(params, o);
    let origin = morton3(quantize(t[0], 8), quantize(t[1], 8), quantize(t[2], 8));
    origin | (morton2(phi_bin16(d), theta_bin16(d)) << 24)
}

/// The spec's 32-bit key with the literal formulas: `translate` as a
/// division (`0` on an axis of zero extent), `acos` and `atan2` in f32. For
/// tests: it selects the same bins as [`key32`] except within rounding of
/// an edge.
pub fn key32_reference(aabb_min: Vec3, aabb_max: Vec3, o: Vec3, d: Vec3) -> u32 {
    let (mn, mx, o) = (aabb_min.to_array(), aabb_max.to_array(), o.to_array());
    let mut q = [0u32; 3];
    for a in 0..3 {
        let ext = mx[a] - mn[a];
        let t = if ext == 0.0 { 0.0 } else { ((o[a] - mn[a]) / ext).clamp(0.0, 1.0) };
        q[a] = ((t * 256.0).floor() as u32).min(255);
    }
    let origin = morton3(q[0], q[1], q[2]);
    origin | (morton2(phi_bin_reference(d, 16), theta_bin_reference(d, 16)) << 24)
}

/// A configurable split of a 32-bit key: `origin_bits` per origin axis
/// (Morton-interleaved in the low `3 * origin_bits` bits) and `dir_bits`
/// per angle (`2^dir_bits` bins, phi and theta interleaved, phi lower, from
/// bit `3 * origin_bits`). The spec's key is `(8, 4)`.
#[derive(Clone, Debug, PartialEq)]
pub struct KeySplit {
    origin_bits: u32,
    dir_bits: u32,
    bins: DirBins,
}

impl KeySplit {
    /// The split `(origin_bits, dir_bits)`; requires `3 * origin_bits + 2 *
    /// dir_bits <= 32` (hence `origin_bits <= 10`, `dir_bits <= 16`).
    pub fn new(origin_bits: u32, dir_bits: u32) -> Result<Self, KeyError> {
        if origin_bits > 10 || dir_bits > 16 || 3 * origin_bits + 2 * dir_bits > 32 {
            return Err(KeyError::SplitTooWide { origin_bits, dir_bits });
        }
        Ok(KeySplit { origin_bits, dir_bits, bins: DirBins::new(1 << dir_bits)? })
    }

    /// The spec's split, `(8, 4)`.
    pub fn spec() -> Self {
        KeySplit { origin_bits: 8, dir_bits: 4, bins: DirBins::new(DIR_BINS).expect("16 is a power of two") }
    }

    /// Bits per origin axis.
    pub fn origin_bits(&self) -> u32 {
        self.origin_bits
    }

    /// Bits per direction angle.
    pub fn dir_bits(&self) -> u32 {
        self.dir_bits
    }

    /// The key of a ray.
    #[inline]
    pub fn key(&self, params: &KeyParams, o: Vec3, d: Vec3) -> u32 {
        let t = translate(params, o);
        let ob = self.origin_bits;
        let origin = morton3(quantize(t[0], ob), quantize(t[1], ob), quantize(t[2], ob));
        if self.dir_bits == 0 {
            return origin;
        }
        // 3 ob + 2 db <= 32 and db >= 1 imply 3 ob <= 30: the shift is < 32.
        origin | (morton2(self.bins.phi_bin(d), self.bins.theta_bin(d)) << (3 * ob))
    }
}

/// A 32-bit key with `origin_bits_per_axis` bits per origin axis and
/// `dir_bits_per_angle` bits per direction angle (see [`KeySplit`]); `(8, 4)`
/// equals [`key32`]. Builds the edge tables on each call: use
/// [`KeySplit::key`] or [`keys_split32`] for many rays.
///
/// # Panics
/// If `3 * origin_bits_per_axis + 2 * dir_bits_per_angle > 32`.
pub fn key_split32(params: &KeyParams, o: Vec3, d: Vec3, origin_bits_per_axis: u32, dir_bits_per_angle: u32) -> u32 {
    match KeySplit::new(origin_bits_per_axis, dir_bits_per_angle) {
        Ok(s) => s.key(params, o, d),
        Err(e) => panic!("{e}"),
    }
}

/// CPU twin of the 32-bit key pass (spec section 7): `keys[i] =
/// key32(params, rays[i].origin, rays[i].dir)` for every slot, `t_max = 0`
/// slots included.
///
/// # Panics
/// If `keys.len() != rays.len()`.
pub fn keys_hash32(params: &KeyParams, rays: &[AoRay], keys: &mut [u32]) {
    assert_eq!(rays.len(), keys.len(), "keys_hash32: one key per ray slot");
    keys.par_chunks_mut(CHUNK).zip(rays.par_chunks(CHUNK)).for_each(|(keys, rays)| {
        for (k, r) in keys.iter_mut().zip(rays) {
            *k = key32(params, r.origin(), r.dir());
        }
    });
}

/// [`KeySplit::key`] for every slot.
///
/// # Panics
/// If `keys.len() != rays.len()`.
pub fn keys_split32(params: &KeyParams, split: &KeySplit, rays: &[AoRay], keys: &mut [u32]) {
    assert_eq!(rays.len(), keys.len(), "keys_split32: one key per ray slot");
    keys.par_chunks_mut(CHUNK).zip(rays.par_chunks(CHUNK)).for_each(|(keys, rays)| {
        for (k, r) in keys.iter_mut().zip(rays) {
            *k = split.key(params, r.origin(), r.dir());
        }
    });
}

// ---------------------------------------------------------------------------
// 64-bit key
// ---------------------------------------------------------------------------

/// A 64-bit key for precision comparisons (not in the spec): 16 bits per
/// origin axis Morton-interleaved in bits 0..48 (x lowest), 8 bits (256
/// bins) per angle interleaved (phi lower) in bits 48..64. On the GPU it is
/// `[lo, hi] = [k as u32, (k >> 32) as u32]`. `bins` must be
/// [`DirBins::new`]`(256)`.
#[inline]
pub fn key64_with(params: &KeyParams, bins: &DirBins, o: Vec3, d: Vec3) -> u64 {
    debug_assert_eq!(bins.bins(), 256);
    let t = translate(params, o);
    let q = |a: usize| part1by2_u64(quantize(t[a], 16) as u64);
    let origin = q(0) | (q(1) << 1) | (q(2) << 2);
    origin | ((morton2(bins.phi_bin(d), bins.theta_bin(d)) as u64) << 48)
}

/// [`key64_with`], building the 256-bin tables on each call (use
/// [`keys_hash64`] for many rays).
pub fn key64(params: &KeyParams, o: Vec3, d: Vec3) -> u64 {
    let bins = DirBins::new(256).expect("256 is a power of two");
    key64_with(params, &bins, o, d)
}

/// The 64-bit key of every slot.
///
/// # Panics
/// If `keys.len() != rays.len()`.
pub fn keys_hash64(params: &KeyParams, rays: &[AoRay], keys: &mut [u64]) {
    assert_eq!(rays.len(), keys.len(), "keys_hash64: one key per ray slot");
    let bins = DirBins::new(256).expect("256 is a power of two");
    keys.par_chunks_mut(CHUNK).zip(rays.par_chunks(CHUNK)).for_each(|(keys, rays)| {
        for (k, r) in keys.iter_mut().zip(rays) {
            *k = key64_with(params, &bins, r.origin(), r.dir());
        }
    });
}

// ---------------------------------------------------------------------------
// 192-bit key
// ---------------------------------------------------------------------------

/// Bits per origin component of the 192-bit key.
pub const KEY192_ORIGIN_BITS: u32 = 24;
/// Bits per direction component of the 192-bit key.
pub const KEY192_DIR_BITS: u32 = 21;

/// `SPREAD6[b]`: bit `i` of the byte `b` moved to bit `6 i`.
const SPREAD6: [u64; 256] = {
    let mut t = [0u64; 256];
    let mut b = 0;
    while b < 256 {
        let mut i = 0;
        while i < 8 {
            t[b] |= (((b >> i) & 1) as u64) << (6 * i);
            i += 1;
        }
        b += 1;
    }
    t
};

/// Bit `i` of a 16-bit value moved to bit `6 i` (bits 0..91).
#[inline]
fn spread6_16(x: u32) -> u128 {
    SPREAD6[(x & 0xff) as usize] as u128 | ((SPREAD6[((x >> 8) & 0xff) as usize] as u128) << 48)
}

/// The six quantised components of the 192-bit key: origin `t * 2^24`
/// truncated, clamped to `2^24 - 1`; direction `(d + 1) * 0.5 * 2^21`
/// truncated, clamped to `[0, 2^21 - 1]` (NaN gives 0).
#[inline]
pub fn key192_components(params: &KeyParams, o: Vec3, d: Vec3) -> [u32; 6] {
    let t = translate(params, o);
    let d = d.to_array();
    let qd = |v: f32| quantize((v + 1.0) * 0.5, KEY192_DIR_BITS);
    [
        quantize(t[0], KEY192_ORIGIN_BITS),
        quantize(t[1], KEY192_ORIGIN_BITS),
        quantize(t[2], KEY192_ORIGIN_BITS),
        qd(d[0]),
        qd(d[1]),
        qd(d[2]),
    ]
}

/// Interleaves six components as the paper's `COLLECTBITS`: bit `i` of
/// component `c` lands at global bit `c + 6 i` (word `>> 5`, bit `& 31`).
///
/// Since `6 * 16 = 96` bits are three whole words, bits 0..16 of every
/// component fill words 0..3 and bits 16..32 fill words 3..6 with the same
/// in-word positions; each half is a table spread.
#[inline]
pub fn collect_bits6(c: &[u32; 6]) -> [u32; 6] {
    let mut lo = 0u128;
    let mut hi = 0u128;
    for (i, &v) in c.iter().enumerate() {
        lo |= spread6_16(v & 0xffff) << i;
        hi |= spread6_16(v >> 16) << i;
    }
    [lo as u32, (lo >> 32) as u32, (lo >> 64) as u32, hi as u32, (hi >> 32) as u32, (hi >> 64) as u32]
}

/// The paper's `COLLECTBITS` loop, literally (for tests of
/// [`collect_bits6`]).
pub fn collect_bits6_reference(c: &[u32; 6]) -> [u32; 6] {
    let mut hash = [0u32; 6];
    for (idx, &x) in c.iter().enumerate() {
        for i in 0..32 {
            let g = idx + i * 6;
            hash[g >> 5] |= ((x >> i) & 1) << (g & 31);
        }
    }
    hash
}

/// The spec's 192-bit key (section 7; paper `HASHKEY192`).
#[inline]
pub fn key192(params: &KeyParams, o: Vec3, d: Vec3) -> [u32; 6] {
    collect_bits6(&key192_components(params, o, d))
}

/// Orders 192-bit keys as unsigned integers, word 5 most significant.
#[inline]
pub fn key192_cmp(a: &[u32; 6], b: &[u32; 6]) -> Ordering {
    a.iter().rev().cmp(b.iter().rev())
}

/// CPU twin of the 192-bit key pass: `keys[i] = key192(params, rays[i])`.
///
/// # Panics
/// If `keys.len() != rays.len()`.
pub fn keys_hash192(params: &KeyParams, rays: &[AoRay], keys: &mut [[u32; 6]]) {
    assert_eq!(rays.len(), keys.len(), "keys_hash192: one key per ray slot");
    keys.par_chunks_mut(CHUNK).zip(rays.par_chunks(CHUNK)).for_each(|(keys, rays)| {
        for (k, r) in keys.iter_mut().zip(rays) {
            *k = key192(params, r.origin(), r.dir());
        }
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constants_match_tables() {
        let t = DirBins::new(16).unwrap();
        assert_eq!(t.cos_theta_edges(), &COS_THETA_EDGES[..]);
        assert_eq!(t.phi_edges().0, &PHI_EDGE_COS[..]);
        assert_eq!(t.phi_edges().1, &PHI_EDGE_SIN[..]);
        // Against the naive f64 rounding: only the cos(pi/2) entries differ (exact 0).
        for i in 1..16 {
            let naive = (std::f64::consts::PI * i as f64 / 16.0).cos() as f32;
            if i == 8 {
                assert_eq!(COS_THETA_EDGES[i - 1], 0.0);
            } else {
                assert_eq!(COS_THETA_EDGES[i - 1], naive, "theta edge {i}");
            }
            let a = -std::f64::consts::PI + 2.0 * std::f64::consts::PI * i as f64 / 16.0;
            if i != 4 && i != 12 {
                assert_eq!(PHI_EDGE_COS[i - 1], a.cos() as f32, "phi cos {i}");
            }
            assert_eq!(PHI_EDGE_SIN[i - 1], a.sin() as f32, "phi sin {i}");
        }
    }

    #[test]
    fn interleave_helpers() {
        assert_eq!(part1by2_u32(0x3ff), 0x0924_9249);
        assert_eq!(part1by2_u64(0x1f_ffff), 0x1249_2492_4924_9249);
        assert_eq!(part1by1_u32(0xffff), 0x5555_5555);
        for v in [0u32, 1, 2, 3, 0x155, 0x2aa, 0x3ff] {
            let mut s = 0;
            for i in 0..10 {
                s |= ((v >> i) & 1) << (3 * i);
            }
            assert_eq!(part1by2_u32(v), s);
        }
    }
}

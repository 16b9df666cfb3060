//! The quantile origin grid (extension E10 of `docs/spec-extensions.md`;
//! issue 13 item 3, the paper's future work): the origin part of every
//! key placed by the frame's own distribution of AO ray origins instead
//! of evenly over their box.
//!
//! Spec section 7 quantizes `translate(o)`, the origin's place in the
//! box of all origins, on an even grid. A frame's origins are rarely
//! spread evenly over that box: a city's are mostly on the ground and on
//! facades, a forest's under the canopy. Evenly placed cells then put
//! most rays into a few cells and leave most cells empty, so the key
//! separates the rays least where they are densest.
//!
//! With the quantile grid, each axis's coordinate goes through that
//! axis's empirical distribution function before it is quantized
//! (histogram equalization, a monotone map of `[0, 1]` onto itself): the
//! cell edges of a key with `b` bits an axis sit at the `j / 2^b`
//! quantiles of the origins on that axis. A key stays a function of the
//! ray alone, so the sort and the image are as with the box grid; only
//! which rays share a cell changes.
//!
//! # How it is computed, exactly
//!
//! Everything after `translate` is integer arithmetic, so the GPU
//! (`shaders/shared/key_hash.wgsl`, `translate`) and the CPU give the same
//! bits:
//! 1. `origin_histogram` (a pass; CPU twin
//!    [`crate::passes::origin_histogram`]) counts one origin per hit point
//!    (every AO ray of a hit has that hit's origin, so per-hit counts are
//!    per-ray counts divided by `N`) into [`GRID_BINS`] even bins an axis
//!    of the box coordinate: bin [`grid_bin`]`(t)`.
//! 2. The host turns the counts into a table ([`OriginGridTable::from_histogram`]):
//!    `L[b] = floor(C[b] 2^22 / n)` for `b = 0..=1024`, with `C[b]` the
//!    origins in bins below `b` and `n` all of them (u64 arithmetic), so
//!    `L[0] = 0`, `L[1024] = 2^22`. An axis with no origins gets the
//!    identity `L[b] = b 2^12`.
//! 3. A key maps the box coordinate `t` of each axis ([`OriginGridTable::map`]):
//!    `q = min(2^20 - 1, floor(t 2^20))`, bin `b = q >> 10`, `f = q & 1023`,
//!    `v = L[b] + ((L[b + 1] - L[b]) f >> 10)` (at most `2^22 (2^10 - 1)`,
//!    inside u32), and `v 2^-22` (exact in f32) is the coordinate the key
//!    quantizes. The table is linear inside each bin.
//!
//! The mapped coordinate has 22 bits: a key with more bits an axis (the
//! 192-bit key's 24) sees its lowest bits of the origin at 0.

use bytemuck::{Pod, Zeroable};
use std::fmt;

/// Even bins an axis of the origin histogram.
pub const GRID_BINS: usize = 1024;

/// Bits of the box coordinate the table reads: 10 for the bin, 10 for the
/// place inside it.
pub const GRID_FINE_BITS: u32 = 20;

/// Bits of the mapped coordinate: the table's values are in `0..=2^22`.
pub const GRID_VALUE_BITS: u32 = 22;

/// Entries of one axis's table (`L[0] ..= L[1024]`).
pub const GRID_AXIS_ENTRIES: usize = GRID_BINS + 1;

/// 16-byte rows of the table (`3 x 1025` entries, one spare), as the
/// uniform's `array<vec4<u32>, 769>`.
pub const GRID_ROWS: usize = (3 * GRID_AXIS_ENTRIES).div_ceil(4);

/// Counts of the origin histogram: `3 x GRID_BINS`, axis `a`'s bin `b` at
/// `a * GRID_BINS + b`.
pub const GRID_HISTOGRAM_LEN: usize = 3 * GRID_BINS;

/// The box coordinate `t` in `[0, 1]` at [`GRID_FINE_BITS`] bits: `min(2^20
/// - 1, floor(t 2^20))` (the scaling is exact; NaN and negative give 0).
#[inline]
fn fine(t: f32) -> u32 {
    ((t * (1u32 << GRID_FINE_BITS) as f32) as u32).min((1u32 << GRID_FINE_BITS) - 1)
}

/// The histogram bin of the box coordinate `t`: `fine(t) >> 10`, in
/// `0..GRID_BINS` (the bin [`OriginGridTable::map`] reads for `t`).
#[inline]
pub fn grid_bin(t: f32) -> u32 {
    fine(t) >> (GRID_FINE_BITS - 10)
}

/// The table of the quantile grid, three axes of [`GRID_AXIS_ENTRIES`]
/// values in 16-byte rows: entry `i = a * 1025 + b` at `rows[i >> 2][i &
/// 3]`. Part of [`crate::keys::KeyParams`], the key passes' uniform
/// (`grid_table` in `shaders/shared/keys.wgsl`).
#[repr(C)]
#[derive(Clone, Copy, PartialEq, Eq, Pod, Zeroable)]
pub struct OriginGridTable {
    /// The entries, four to a row.
    pub rows: [[u32; 4]; GRID_ROWS],
}

impl Default for OriginGridTable {
    fn default() -> Self {
        Zeroable::zeroed()
    }
}

impl fmt::Debug for OriginGridTable {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        // 3,075 numbers say nothing in a message: the quartiles say what
        // the grid does.
        let q = |a: usize| [256, 512, 768].map(|b| self.entry(a, b));
        write!(f, "OriginGridTable {{ quartile values: x {:?}, y {:?}, z {:?} }}", q(0), q(1), q(2))
    }
}

impl OriginGridTable {
    /// Entry `b` (`0..=1024`) of axis `a`'s table.
    #[inline]
    pub fn entry(&self, axis: usize, b: usize) -> u32 {
        let i = axis * GRID_AXIS_ENTRIES + b;
        self.rows[i >> 2][i & 3]
    }

    fn set(&mut self, axis: usize, b: usize, v: u32) {
        let i = axis * GRID_AXIS_ENTRIES + b;
        self.rows[i >> 2][i & 3] = v;
    }

    /// The table of the identity map (every axis `L[b] = b 2^12`): the box
    /// grid at 20 bits.
    pub fn identity() -> Self {
        let mut t = OriginGridTable::default();
        for a in 0..3 {
            for b in 0..GRID_AXIS_ENTRIES {
                t.set(a, b, (b as u32) << (GRID_VALUE_BITS - 10));
            }
        }
        t
    }

    /// The table of the origin histogram `counts` ([`GRID_HISTOGRAM_LEN`]
    /// counts, axis-major; missing counts read as 0): `L[b] = floor(C[b]
    /// 2^22 / n)` per axis (module docs), the identity for an axis without
    /// origins.
    pub fn from_histogram(counts: &[u32]) -> Self {
        let mut t = OriginGridTable::default();
        for a in 0..3 {
            let count = |b: usize| counts.get(a * GRID_BINS + b).copied().unwrap_or(0) as u64;
            let n: u64 = (0..GRID_BINS).map(count).sum();
            let mut below = 0u64;
            for b in 0..GRID_AXIS_ENTRIES {
                let v = (below << GRID_VALUE_BITS).checked_div(n).unwrap_or((b as u64) << (GRID_VALUE_BITS - 10));
                t.set(a, b, v as u32);
                if b < GRID_BINS {
                    below += count(b);
                }
            }
        }
        t
    }

    /// The mapped coordinate of the box coordinate `t` on axis `axis`
    /// (module docs, step 3): in `[0, 1]`, monotone in `t`.
    #[inline]
    pub fn map(&self, axis: usize, t: f32) -> f32 {
        let q = fine(t);
        let (b, f) = ((q >> 10) as usize, q & 1023);
        let (lo, hi) = (self.entry(axis, b), self.entry(axis, b + 1));
        // hi >= lo for a table from `from_histogram`; a hand-made table
        // that is not monotone wraps rather than panics.
        let v = lo.wrapping_add(hi.wrapping_sub(lo).wrapping_mul(f) >> 10);
        v as f32 * (1.0 / (1u32 << GRID_VALUE_BITS) as f32)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bins_and_the_identity_map() {
        assert_eq!(grid_bin(0.0), 0);
        assert_eq!(grid_bin(1.0), 1023);
        assert_eq!(grid_bin(0.5), 512);
        assert_eq!(grid_bin(f32::NAN), 0);
        let id = OriginGridTable::identity();
        // The identity quantizes t to 20 bits and no further.
        for t in [0.0f32, 0.25, 0.5, 0.123_456_7, 0.999_999, 1.0] {
            let q = fine(t) as f32 / (1u32 << 20) as f32;
            assert_eq!(id.map(1, t), q, "t={t}");
        }
    }

    #[test]
    fn an_empty_axis_gets_the_identity() {
        assert_eq!(OriginGridTable::from_histogram(&[]), OriginGridTable::identity());
        let mut counts = vec![0u32; GRID_HISTOGRAM_LEN];
        counts[5] = 7; // x only
        let t = OriginGridTable::from_histogram(&counts);
        let id = OriginGridTable::identity();
        for b in 0..GRID_AXIS_ENTRIES {
            assert_eq!(t.entry(1, b), id.entry(1, b));
            assert_eq!(t.entry(2, b), id.entry(2, b));
        }
    }

    #[test]
    fn hand_worked_tables() {
        // x: all origins in bin 5; y: half in bin 0, half in bin 1023; z:
        // one in every bin (the identity).
        let mut counts = vec![0u32; GRID_HISTOGRAM_LEN];
        counts[5] = 10;
        counts[GRID_BINS] = 3;
        counts[GRID_BINS + 1023] = 3;
        for b in 0..GRID_BINS {
            counts[2 * GRID_BINS + b] = 1;
        }
        let t = OriginGridTable::from_histogram(&counts);
        let one = 1u32 << 22;
        assert_eq!((t.entry(0, 0), t.entry(0, 5), t.entry(0, 6), t.entry(0, 1024)), (0, 0, one, one));
        assert_eq!((t.entry(1, 0), t.entry(1, 1), t.entry(1, 1023), t.entry(1, 1024)), (0, one / 2, one / 2, one));
        for b in 0..GRID_AXIS_ENTRIES {
            assert_eq!(t.entry(2, b), (b as u32) << 12);
        }
        // Bin 5 of x spans the whole range: its middle maps to 1/2, and
        // everything below bin 5 to 0, above bin 6 to 1.
        assert_eq!(t.map(0, 5.5 / 1024.0), 0.5);
        assert_eq!(t.map(0, 1.0 / 1024.0), 0.0);
        assert_eq!(t.map(0, 0.9), 1.0);
        // y: the empty middle maps to 1/2.
        assert_eq!(t.map(1, 0.3), 0.5);
        assert_eq!(t.map(1, 0.7), 0.5);
    }

    #[test]
    fn the_map_is_monotone_and_in_the_unit_interval() {
        // Skewed counts, seeded by a Weyl sequence: 0, 1, 64, 729 or 4096.
        let counts: Vec<u32> =
            (0..GRID_HISTOGRAM_LEN as u64).map(|i| ((i.wrapping_mul(0x9e37_79b9) >> 7) % 5).pow(6) as u32).collect();
        let t = OriginGridTable::from_histogram(&counts);
        for a in 0..3 {
            let mut last = 0.0f32;
            for i in 0..=4096 {
                let v = t.map(a, i as f32 / 4096.0);
                assert!((0.0..=1.0).contains(&v) && v >= last, "axis {a} step {i}: {v} after {last}");
                last = v;
            }
            assert_eq!(t.map(a, 0.0), 0.0);
        }
    }
}

//! `reorder`: the dynamic orders of spec section 7 on the GPU, from the
//! whole-frame keys to the permutation `perm` (`perm[i]` = the slot traced
//! `i`-th). CPU twins: [`rayorder_core::order::hash32_order`],
//! [`rayorder_core::order::hash192_order`],
//! [`rayorder_core::order::csd_order`] (same permutations; the stable radix
//! and the `(key, slot)` bitonic sort agree).
//!
//! The `values` passed in are the slot ids the key pass wrote
//! (`values[i] = i`). The functions consume their inputs: keys and values
//! may be left permuted or overwritten, and the returned buffer may be
//! `values` itself.
//!
//! Timer labels: `hash32` / `hash192`: one entry, `"radix_sort32"`,
//! `"radix_sort192"`, `"bitonic_sort32"` or `"bitonic_sort192"` (the sort
//! alone); `csd32`: `"rle"` (compress), `"csd_sort_{radix,bitonic}_pad"`
//! and `"{radix,bitonic}_sort32"` (sort), `"csd_decompress"`. These are the
//! kernels' debug labels only: a frame's report names its passes from the
//! schedule's steps (`rayorder_core::schedule::Pass::name`).

use crate::context::{GpuContext, GpuError};
use crate::kernel::PassTimer;
use crate::passes::bitonic::BitonicSort;
use crate::passes::csd::Csd;
use crate::passes::radix::{RadixPasses, RadixSort, SPEC192_WORDS};
use crate::passes::{SortPairs192, SortPairs32};
use rayorder_core::settings::SortAlgorithm;

/// A dynamic order's result: the permutation and the digit passes its radix
/// sorts ran (none for the bitonic sort), read back after the commands run.
pub struct Ordered {
    /// `perm[i]` = the slot traced `i`-th.
    pub perm: wgpu::Buffer,
    /// The sorts' digit passes (the report's `sort_passes`).
    pub passes: RadixPasses,
}

/// The compiled reordering passes.
pub struct GpuReorder {
    /// The radix sort.
    pub radix: RadixSort,
    /// The bitonic sort.
    pub bitonic: BitonicSort,
    /// Compress-sort-decompress.
    pub csd: Csd,
}

impl GpuReorder {
    /// Compiles every reordering pass.
    pub fn new(ctx: &GpuContext) -> Result<Self, GpuError> {
        Ok(GpuReorder { radix: RadixSort::new(ctx)?, bitonic: BitonicSort::new(ctx)?, csd: Csd::new(ctx)? })
    }

    /// `hash32`: the slots stably sorted by their 32-bit keys (`keys[0..n]`
    /// with the slot ids `values[0..n]`); both are sorted in place and
    /// `values` (a handle to it) is returned as the permutation.
    pub fn order_hash32(
        &self,
        ctx: &GpuContext,
        timer: &mut PassTimer<'_>,
        b: SortPairs32<'_>,
        n: u32,
        sort: SortAlgorithm,
    ) -> Result<Ordered, GpuError> {
        let values = b.values;
        let passes = match sort {
            SortAlgorithm::Radix => self.radix.sort_pairs32(ctx, timer, b, n)?,
            SortAlgorithm::Bitonic => {
                self.bitonic.sort_pairs32(ctx, timer, b, n)?;
                RadixPasses::default()
            }
        };
        Ok(Ordered { perm: values.clone(), passes })
    }

    /// `hash192`: the slots stably sorted by their 192-bit keys (six word
    /// buffers, word 0 least significant; the radix sort uses words 0..=4,
    /// word 5 being always 0 for the spec's keys). `values` is permuted in
    /// place and returned; the bitonic sort also sorts the words in place.
    pub fn order_hash192(
        &self,
        ctx: &GpuContext,
        timer: &mut PassTimer<'_>,
        b: SortPairs192<'_>,
        n: u32,
        sort: SortAlgorithm,
    ) -> Result<Ordered, GpuError> {
        self.order_words(ctx, timer, b, n, sort, &SPEC192_WORDS)
    }

    /// `hash32` with the 64-bit key: words 0 and 1 of the 192-bit layout
    /// (words 2..5 zero): the radix sort uses words 0 and 1 only, the
    /// bitonic sort compares all six. `values` is permuted in place and
    /// returned.
    pub fn order_hash64(
        &self,
        ctx: &GpuContext,
        timer: &mut PassTimer<'_>,
        b: SortPairs192<'_>,
        n: u32,
        sort: SortAlgorithm,
    ) -> Result<Ordered, GpuError> {
        self.order_words(ctx, timer, b, n, sort, &[0, 1])
    }

    /// The multi-word orders: the radix sort passes over `radix_words`
    /// (the words that can be non-zero), the bitonic sort compares all six.
    fn order_words(
        &self,
        ctx: &GpuContext,
        timer: &mut PassTimer<'_>,
        b: SortPairs192<'_>,
        n: u32,
        sort: SortAlgorithm,
        radix_words: &[usize],
    ) -> Result<Ordered, GpuError> {
        let values = b.values;
        let passes = match sort {
            SortAlgorithm::Radix => self.radix.sort_pairs192(ctx, timer, b, n, radix_words)?,
            SortAlgorithm::Bitonic => {
                self.bitonic.sort_pairs192(ctx, timer, b, n)?;
                RadixPasses::default()
            }
        };
        Ok(Ordered { perm: values.clone(), passes })
    }

    /// `csd32`: the 32-bit keys through compress-sort-decompress; returns a
    /// new permutation buffer (`values` is not used: the permutation comes
    /// from the block starts; it is taken for symmetry with the other
    /// orders). `b.keys` is not modified.
    pub fn order_csd32(
        &self,
        ctx: &GpuContext,
        timer: &mut PassTimer<'_>,
        b: SortPairs32<'_>,
        n: u32,
        sort: SortAlgorithm,
    ) -> Result<Ordered, GpuError> {
        let blocks = self.csd.compress(ctx, timer, b.keys, n)?;
        let sorted = self.csd.sort(ctx, timer, &blocks, sort, &self.radix, &self.bitonic)?;
        let perm = self.csd.decompress(ctx, timer, &blocks, &sorted)?;
        Ok(Ordered { perm, passes: sorted.passes })
    }
}

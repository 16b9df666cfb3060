//! `csd`: compress-sort-decompress (paper 3.3) on the GPU. CPU twins:
//! [`rayorder_core::csd::csd_compress`], [`rayorder_core::csd::csd_sort`],
//! [`rayorder_core::csd::csd_gather_sizes`],
//! [`rayorder_core::csd::csd_scatter_starts`],
//! [`rayorder_core::csd::csd_decompress`] (together
//! [`rayorder_core::csd::compress_sort_decompress`]).
//!
//! Three timer entries, the shares of the paper's Figure 4:
//!
//! 1. `"csd_compress"`: [`Rle`] (head flags, scan, blocks; the block count
//!    stays on the GPU).
//! 2. `"csd_sort_radix"` / `"csd_sort_bitonic"`: the pairs `(block key,
//!    block index)` sorted by key. Without a readback of the block count
//!    the sort runs over all `n` entries, the `n - count` entries past the
//!    blocks padded with `(MAX, index)` (`pad_blocks`), which sort after
//!    every real block with both algorithms; the first `count` sorted
//!    entries are the blocks' sorted order. (Trade-off: no host sync inside
//!    the caller's timer, at the price of sorting `n` rather than `count`
//!    pairs; the recorded PassTimer cannot be submitted midway by a pass.)
//! 3. `"csd_decompress"`: `o[i] = size[order[i]]` (0 past the count),
//!    exclusive scan -> offsets, `H` filled with MARKER, `H[offsets[i]] =
//!    start[order[i]]`, inclusive segmented scan of `H` -> the permutation.

use crate::bindings::{read, read_write, uniform as uniform_binding, KernelDecl};
use crate::context::{GpuContext, GpuError};
use crate::kernel::{storage, uniform, Kernel, PassTimer};
use crate::passes::bitonic::BitonicSort;
use crate::passes::radix::{RadixPasses, RadixSort};
use crate::passes::rle::{Rle, RleBuffers, RleParams, WORKGROUP};
use crate::passes::scan::{ExclusiveScan, SegmentedScan};
use crate::passes::SortPairs32;
use rayorder_core::settings::SortAlgorithm;

/// The block arrays after the sort: `keys[i]`, `order[i]` = key and index of
/// the `i`-th block in sorted order (first `count` entries; then padding).
pub struct SortedBlocks {
    /// Sorted block keys (`n` entries).
    pub keys: wgpu::Buffer,
    /// Sorted block indices (`n` entries).
    pub order: wgpu::Buffer,
    /// The digit passes the radix sort of the blocks ran (none for bitonic).
    pub passes: RadixPasses,
}

/// `csd.wgsl:gather_sizes`.
pub const GATHER_SIZES: KernelDecl = KernelDecl {
    file: "csd.wgsl",
    entry: "gather_sizes",
    bindings: &[
        uniform_binding(0, "params"),
        read(1, "count"),
        read(2, "order"),
        read(3, "sizes"),
        read_write(4, "sorted_sizes"),
    ],
};

/// `csd.wgsl:fill_marker`.
pub const FILL_MARKER: KernelDecl = KernelDecl {
    file: "csd.wgsl",
    entry: "fill_marker",
    bindings: &[uniform_binding(0, "params"), read_write(7, "h")],
};

/// `csd.wgsl:scatter_starts`.
pub const SCATTER_STARTS: KernelDecl = KernelDecl {
    file: "csd.wgsl",
    entry: "scatter_starts",
    bindings: &[
        uniform_binding(0, "params"),
        read(1, "count"),
        read(2, "order"),
        read(5, "starts"),
        read(6, "offsets"),
        read_write(7, "h"),
    ],
};

/// The kernels of this module.
pub const KERNELS: &[&KernelDecl] = &[&GATHER_SIZES, &FILL_MARKER, &SCATTER_STARTS];

/// The compiled CSD passes.
pub struct Csd {
    rle: Rle,
    gather_sizes: Kernel,
    fill_marker: Kernel,
    scatter_starts: Kernel,
    scan: ExclusiveScan,
    segmented: SegmentedScan,
}

impl Csd {
    /// Compiles the passes.
    pub fn new(ctx: &GpuContext) -> Result<Self, GpuError> {
        Ok(Csd {
            rle: Rle::new(ctx)?,
            gather_sizes: Kernel::new(ctx, &GATHER_SIZES)?,
            fill_marker: Kernel::new(ctx, &FILL_MARKER)?,
            scatter_starts: Kernel::new(ctx, &SCATTER_STARTS)?,
            scan: ExclusiveScan::new(ctx)?,
            segmented: SegmentedScan::new(ctx)?,
        })
    }

    /// Phase 1 (`"csd_compress"`): the run-length blocks of `keys[0..n]`.
    pub fn compress(
        &self,
        ctx: &GpuContext,
        timer: &mut PassTimer<'_>,
        keys: &wgpu::Buffer,
        n: u32,
    ) -> Result<RleBuffers, GpuError> {
        let out = RleBuffers::new(ctx, n);
        self.rle.record(ctx, timer, keys, n, &out)?;
        Ok(out)
    }

    /// Phase 2 (`"csd_sort_radix"` / `"csd_sort_bitonic"`): the blocks
    /// sorted by key with block indices as values (see the module docs for
    /// the padding). The block keys of `blocks` are left as they were.
    pub fn sort(
        &self,
        ctx: &GpuContext,
        timer: &mut PassTimer<'_>,
        blocks: &RleBuffers,
        sort: SortAlgorithm,
        radix: &RadixSort,
        bitonic: &BitonicSort,
    ) -> Result<SortedBlocks, GpuError> {
        let n = blocks.n;
        let keys = storage(ctx, "csd sorted block keys", n as u64 * 4);
        let order = storage(ctx, "csd sorted block order", n as u64 * 4);
        let label = format!("csd_sort_{}", sort.name());
        if n == 0 {
            return Ok(SortedBlocks { keys, order, passes: RadixPasses::default() });
        }
        timer.encoder().copy_buffer_to_buffer(&blocks.keys, 0, &keys, 0, n as u64 * 4);
        let u = uniform(ctx, "csd params", &RleParams { n, _pad: [0; 3] });
        let pad = self.rle.pad_blocks.bind(
            ctx,
            &[
                ("params", (&u).into()),
                ("count", (&blocks.count).into()),
                ("block_keys", (&keys).into()),
                ("block_values", (&order).into()),
            ],
        )?;
        timer.pass(&format!("{label}_pad"), n as u64, |pass| {
            self.rle.pad_blocks.dispatch(pass, &pad, n.div_ceil(WORKGROUP))
        });
        let passes = match sort {
            SortAlgorithm::Radix => radix.sort_pairs32(ctx, timer, SortPairs32 { keys: &keys, values: &order }, n)?,
            SortAlgorithm::Bitonic => {
                bitonic.sort_pairs32(ctx, timer, SortPairs32 { keys: &keys, values: &order }, n)?;
                RadixPasses::default()
            }
        };
        Ok(SortedBlocks { keys, order, passes })
    }

    /// Phase 3 (`"csd_decompress"`): the ray permutation (`n` entries,
    /// `perm[i]` = slot traced `i`-th) from the blocks in sorted order.
    pub fn decompress(
        &self,
        ctx: &GpuContext,
        timer: &mut PassTimer<'_>,
        blocks: &RleBuffers,
        sorted: &SortedBlocks,
    ) -> Result<wgpu::Buffer, GpuError> {
        let n = blocks.n;
        let perm = storage(ctx, "csd permutation", n as u64 * 4);
        if n == 0 {
            return Ok(perm);
        }
        let o = storage(ctx, "csd sizes in sorted order", n as u64 * 4);
        let h = storage(ctx, "csd H", n as u64 * 4);
        let total = storage(ctx, "csd total", 4);
        let u = uniform(ctx, "csd params", &RleParams { n, _pad: [0; 3] });
        let groups = n.div_ceil(WORKGROUP);
        let gather = self.gather_sizes.bind(
            ctx,
            &[
                ("params", (&u).into()),
                ("count", (&blocks.count).into()),
                ("order", (&sorted.order).into()),
                ("sizes", (&blocks.sizes).into()),
                ("sorted_sizes", (&o).into()),
            ],
        )?;
        // The sizes in sorted order become their offsets, in place.
        let scan = self.scan.plan(ctx, &o, &o, n, Some(&total))?;
        let fill = self.fill_marker.bind(ctx, &[("params", (&u).into()), ("h", (&h).into())])?;
        let scatter = self.scatter_starts.bind(
            ctx,
            &[
                ("params", (&u).into()),
                ("count", (&blocks.count).into()),
                ("order", (&sorted.order).into()),
                ("starts", (&blocks.starts).into()),
                ("offsets", (&o).into()),
                ("h", (&h).into()),
            ],
        )?;
        let seg = self.segmented.plan(ctx, &h, &perm, n)?;
        timer.pass("csd_decompress", n as u64, |pass| {
            self.gather_sizes.dispatch(pass, &gather, groups);
            scan.dispatch(pass);
            self.fill_marker.dispatch(pass, &fill, groups);
            self.scatter_starts.dispatch(pass, &scatter, groups);
            seg.dispatch(pass);
        });
        Ok(perm)
    }
}

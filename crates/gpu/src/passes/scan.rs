//! `scan`: prefix scans of `u32` (reduce-then-scan, any size). CPU twins:
//! [`rayorder_core::scan::exclusive_scan`] and
//! [`rayorder_core::scan::inclusive_segmented_scan`].
//!
//! Both run `shaders/scan.wgsl`: a tile of [`TILE`] elements per work group
//! (128 threads x 32 contiguous items each), `reduce` writing one total per
//! tile, the tile totals scanned recursively (level `k + 1` has
//! `ceil(n_k / TILE)` elements; 2^25 elements take three levels), then
//! `scan_tiles` scanning every tile from its carry. The segmented scan is
//! the same structure with `max` as the operator on the lifted values `i + 1`
//! (segment starts) and 0 (markers): see the shader's header.
//!
//! Each `record` is one compute pass (one timer entry) of `2 * levels - 1`
//! dispatches; the small level buffers are allocated per call.

use crate::bindings::{read_write, uniform as uniform_binding, KernelDecl};
use crate::context::{GpuContext, GpuError};
use crate::kernel::{defer, storage, uniform, Arg, Kernel, PassTimer};
use bytemuck::{Pod, Zeroable};

/// Elements per work group of `scan.wgsl` (`WG * ITEMS`).
pub const TILE: u32 = 4096;

/// `scan.wgsl:reduce` (`dst`: one total per tile).
pub const REDUCE: KernelDecl = KernelDecl {
    file: "scan.wgsl",
    entry: "reduce",
    bindings: &[uniform_binding(0, "params"), read_write(1, "src"), read_write(2, "dst")],
};

/// `scan.wgsl:scan_tiles`.
pub const SCAN_TILES: KernelDecl = KernelDecl {
    file: "scan.wgsl",
    entry: "scan_tiles",
    bindings: &[
        uniform_binding(0, "params"),
        read_write(1, "src"),
        read_write(2, "dst"),
        read_write(3, "carry"),
        read_write(4, "total"),
    ],
};

/// The kernels of this module.
pub const KERNELS: &[&KernelDecl] = &[&REDUCE, &SCAN_TILES];

/// The per-level uniform, mirrored by `ScanParams` in `shaders/scan.wgsl`
/// (size and offsets checked by `crates/gpu/tests/bindings_reflection.rs`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Pod, Zeroable)]
pub struct ScanParams {
    /// Elements at this level.
    pub count: u32,
    /// Tiles (work groups) at this level.
    pub tiles: u32,
    /// 1: each tile starts from `carry[tile]`.
    pub has_carry: u32,
    /// 1: the (single) tile writes the grand total to `total[0]`.
    pub write_total: u32,
}

/// Recorded dispatches of one scan, to be replayed inside a compute pass
/// that the caller owns (the radix sort scans its histograms this way).
pub struct ScanPlan<'a> {
    steps: Vec<(&'a Kernel, wgpu::BindGroup, u32)>,
    /// Buffers the plan's bind groups use (kept alive with it).
    _buffers: Vec<wgpu::Buffer>,
}

impl<'a> ScanPlan<'a> {
    /// Records the plan's dispatches into `pass`.
    pub fn dispatch(&self, pass: &mut wgpu::ComputePass<'_>) {
        for (kernel, bind, groups) in &self.steps {
            kernel.dispatch(pass, bind, *groups);
        }
    }

    /// The dispatches and the buffers they use (to merge into a longer plan).
    pub fn into_parts(self) -> (Vec<(&'a Kernel, wgpu::BindGroup, u32)>, Vec<wgpu::Buffer>) {
        (self.steps, self._buffers)
    }

    /// Whether the plan has no dispatch (count 0).
    pub fn is_empty(&self) -> bool {
        self.steps.is_empty()
    }
}

/// The kernels of one scan flavour: level 0 and the upper levels.
struct Flavour {
    reduce0: Kernel,
    scan0: Kernel,
    reduce: Kernel,
    scan: Kernel,
}

fn levels_of(count: u32) -> Vec<u32> {
    let mut levels = vec![count];
    while *levels.last().unwrap_or(&0) > TILE {
        let n = levels[levels.len() - 1];
        levels.push(n.div_ceil(TILE));
    }
    levels
}

impl Flavour {
    /// The plan for scanning `count` elements of `input` into `output`
    /// (the grand total into `total`, when given).
    fn plan<'a>(
        &'a self,
        ctx: &GpuContext,
        input: &wgpu::Buffer,
        output: &wgpu::Buffer,
        count: u32,
        total: Option<&wgpu::Buffer>,
    ) -> Result<ScanPlan<'a>, GpuError> {
        let mut steps = Vec::new();
        let mut buffers = Vec::new();
        if count == 0 {
            return Ok(ScanPlan { steps, _buffers: buffers });
        }
        let levels = levels_of(count);
        let dummy = storage(ctx, "scan dummy", 16);
        // sums[k] holds level k's elements for k >= 1 (index 0 unused).
        let sums: Vec<Option<wgpu::Buffer>> = levels
            .iter()
            .enumerate()
            .map(|(k, &n)| (k > 0).then(|| storage(ctx, "scan level", n as u64 * 4)))
            .collect();
        let src = |k: usize| -> &wgpu::Buffer { sums[k].as_ref().unwrap_or(input) };
        let dst = |k: usize| -> &wgpu::Buffer { sums[k].as_ref().unwrap_or(output) };
        let top = levels.len() - 1;
        for k in 0..top {
            let p = ScanParams { count: levels[k], tiles: levels[k + 1], has_carry: 0, write_total: 0 };
            let u = uniform(ctx, "scan params", &p);
            let kernel = if k == 0 { &self.reduce0 } else { &self.reduce };
            let next = sums[k + 1].as_ref().unwrap_or(&dummy);
            let bind = kernel.bind(ctx, &[("params", (&u).into()), ("src", src(k).into()), ("dst", next.into())])?;
            steps.push((kernel, bind, levels[k + 1]));
            buffers.push(u);
        }
        for k in (0..=top).rev() {
            let tiles = levels[k].div_ceil(TILE);
            let p = ScanParams {
                count: levels[k],
                tiles,
                has_carry: (k < top) as u32,
                write_total: (k == top && total.is_some()) as u32,
            };
            let u = uniform(ctx, "scan params", &p);
            let kernel = if k == 0 { &self.scan0 } else { &self.scan };
            let carry = if k < top { sums[k + 1].as_ref().unwrap_or(&dummy) } else { &dummy };
            let tot = if k == top { total.unwrap_or(&dummy) } else { &dummy };
            let args: [(&str, Arg<'_>); 5] = [
                ("params", (&u).into()),
                ("src", src(k).into()),
                ("dst", dst(k).into()),
                ("carry", carry.into()),
                ("total", tot.into()),
            ];
            steps.push((kernel, kernel.bind(ctx, &args)?, tiles));
            buffers.push(u);
        }
        buffers.extend(sums.into_iter().flatten());
        buffers.push(dummy);
        Ok(ScanPlan { steps, _buffers: buffers })
    }
}

/// Exclusive prefix sum of `u32` (wrapping): `output[i] = input[0] + ... +
/// input[i - 1]`, the grand total in `total[0]`. Twin:
/// [`rayorder_core::scan::exclusive_scan`].
pub struct ExclusiveScan {
    flavour: Flavour,
}

/// The buffers of [`ExclusiveScan::record`], by binding name.
pub struct ScanBuffers<'a> {
    /// `input`: the `u32`s to scan.
    pub input: &'a wgpu::Buffer,
    /// `output`: the scan, written (may be `input`: in place).
    pub output: &'a wgpu::Buffer,
    /// `total`: the grand total in its first 4 bytes, written (a buffer
    /// other than `input` and `output`).
    pub total: &'a wgpu::Buffer,
}

impl ExclusiveScan {
    /// Compiles the pass.
    pub fn new(ctx: &GpuContext) -> Result<Self, GpuError> {
        let k = |decl: &'static KernelDecl| Kernel::with_constants(ctx, decl, &[("OP", 0.0), ("SEGMENTED", 0.0)]);
        Ok(ExclusiveScan {
            flavour: Flavour {
                reduce0: k(&REDUCE)?,
                scan0: k(&SCAN_TILES)?,
                reduce: k(&REDUCE)?,
                scan: k(&SCAN_TILES)?,
            },
        })
    }

    /// Records the scan of the first `count` elements of `input` into the
    /// first `count` of `output` (any count, 0 included: then only
    /// `total[0] = 0` is written), and the grand total (wrapping) into the
    /// first 4 bytes of `total`. One timer entry, `"scan"`.
    ///
    /// `input` and `output` may be the same buffer (in place): every thread
    /// reads each of its elements before writing it, and no other thread
    /// touches them. `total` must be a different buffer.
    pub fn record(&self, ctx: &GpuContext, timer: &mut PassTimer<'_>, b: ScanBuffers<'_>, count: u32) {
        let ScanBuffers { input, output, total } = b;
        if count == 0 {
            timer.encoder().clear_buffer(total, 0, Some(4));
            return;
        }
        match self.plan(ctx, input, output, count, Some(total)) {
            Ok(plan) => timer.pass("scan", count as u64, |pass| plan.dispatch(pass)),
            Err(e) => defer(ctx, Err(e)),
        }
    }

    /// The dispatches of [`ExclusiveScan::record`] for replay inside the
    /// caller's compute pass (count 0 gives an empty plan that writes
    /// nothing, not even the total). Fails only on a binding error.
    pub fn plan<'a>(
        &'a self,
        ctx: &GpuContext,
        input: &wgpu::Buffer,
        output: &wgpu::Buffer,
        count: u32,
        total: Option<&wgpu::Buffer>,
    ) -> Result<ScanPlan<'a>, GpuError> {
        self.flavour.plan(ctx, input, output, count, total)
    }
}

/// The inclusive segmented scan of the paper's decompression (3.3.3) with
/// the [`rayorder_core::scan::MARKER`] convention: `output[i] = input[i]` if
/// it is not `MARKER`, else `output[i - 1] + 1` (wrapping; markers before the
/// first start count `1, 2, ...`). Twin:
/// [`rayorder_core::scan::inclusive_segmented_scan`].
pub struct SegmentedScan {
    flavour: Flavour,
}

/// The buffers of [`SegmentedScan::record`], by binding name.
pub struct SegmentedScanBuffers<'a> {
    /// `input`: the `u32`s to scan.
    pub input: &'a wgpu::Buffer,
    /// `output`: the scan, written (a buffer other than `input`).
    pub output: &'a wgpu::Buffer,
}

impl SegmentedScan {
    /// Compiles the pass.
    pub fn new(ctx: &GpuContext) -> Result<Self, GpuError> {
        let k =
            |decl: &'static KernelDecl, seg: f64| Kernel::with_constants(ctx, decl, &[("OP", 1.0), ("SEGMENTED", seg)]);
        Ok(SegmentedScan {
            flavour: Flavour {
                reduce0: k(&REDUCE, 1.0)?,
                scan0: k(&SCAN_TILES, 1.0)?,
                reduce: k(&REDUCE, 0.0)?,
                scan: k(&SCAN_TILES, 0.0)?,
            },
        })
    }

    /// Records the segmented scan of the first `count` elements of `input`
    /// into `output`. `input` and `output` must be different buffers (a run
    /// reads the start value of its segment, which may lie in another
    /// thread's run). One timer entry, `"segmented_scan"`.
    pub fn record(&self, ctx: &GpuContext, timer: &mut PassTimer<'_>, b: SegmentedScanBuffers<'_>, count: u32) {
        let SegmentedScanBuffers { input, output } = b;
        if count == 0 {
            return;
        }
        match self.plan(ctx, input, output, count) {
            Ok(plan) => timer.pass("segmented_scan", count as u64, |pass| plan.dispatch(pass)),
            Err(e) => defer(ctx, Err(e)),
        }
    }

    /// The dispatches of [`SegmentedScan::record`] for the caller's pass
    /// (fails only on a binding error).
    pub fn plan<'a>(
        &'a self,
        ctx: &GpuContext,
        input: &wgpu::Buffer,
        output: &wgpu::Buffer,
        count: u32,
    ) -> Result<ScanPlan<'a>, GpuError> {
        self.flavour.plan(ctx, input, output, count, None)
    }
}

//! `origin_histogram`: the histogram of the AO ray origins over their box,
//! one origin per hit point, from which the host makes the quantile origin
//! grid's table (extension E10; `rayorder_core::origin_grid`). It runs
//! after `hit_aabb` (its box is the key parameters the host read back) and
//! before the keys, and only when the frame's keys use the quantile grid
//! (`FrameSettings::quantile_grid`). CPU twin:
//! [`rayorder_core::passes::origin_histogram`].

use super::keys::KeyBatch;
use crate::bindings::{read, read_write, uniform as uniform_binding, KernelDecl};
use crate::context::{GpuContext, GpuError};
use crate::kernel::{read_buffer, storage, Arg, Kernel, PassTimer};
use rayorder_core::keys::KeyParams;
use rayorder_core::layout::HitPoint;
use rayorder_core::origin_grid::GRID_HISTOGRAM_LEN;

/// `origin_histogram.wgsl:build`.
pub const ORIGIN_HISTOGRAM: KernelDecl = KernelDecl {
    file: "origin_histogram.wgsl",
    entry: "build",
    bindings: &[
        uniform_binding(0, "params"),
        uniform_binding(2, "batch"),
        read(13, "points"),
        read_write(14, "histogram"),
    ],
};

/// The kernels of this module.
pub const KERNELS: &[&KernelDecl] = &[&ORIGIN_HISTOGRAM];

/// Hit points a work group counts (`256 x HIST_ITEMS` in the shader).
const HISTOGRAM_TILE: u32 = 256 * 16;

/// The origin histogram pass.
pub struct OriginHistogram {
    build: Kernel,
}

/// The buffers of `origin_histogram`, by binding name.
pub struct OriginHistogramBuffers<'a> {
    /// `points`: the frame's `HitPoint`s.
    pub points: &'a wgpu::Buffer,
    /// `histogram`: the [`GRID_HISTOGRAM_LEN`] x `u32` accumulator
    /// ([`OriginHistogram::new_buffer`]).
    pub histogram: &'a wgpu::Buffer,
}

impl OriginHistogram {
    /// Compiles the pass.
    pub fn new(ctx: &GpuContext) -> Result<Self, GpuError> {
        Ok(OriginHistogram { build: Kernel::new(ctx, &ORIGIN_HISTOGRAM)? })
    }

    /// An accumulator of [`GRID_HISTOGRAM_LEN`] counts (uninitialised:
    /// [`OriginHistogram::record`] clears it).
    pub fn new_buffer(ctx: &GpuContext) -> wgpu::Buffer {
        storage(ctx, "origin histogram", (GRID_HISTOGRAM_LEN * 4) as u64)
    }

    /// Records a clear of `histogram` and the count of the AO ray origins
    /// of `points[0..count]` over the box of `params`. Timer label
    /// `origin_histogram`.
    pub fn record(
        &self,
        ctx: &GpuContext,
        timer: &mut PassTimer<'_>,
        params: &KeyParams,
        b: OriginHistogramBuffers<'_>,
        count: u32,
    ) -> Result<(), GpuError> {
        let OriginHistogramBuffers { points, histogram } = b;
        let bytes = count as u64 * std::mem::size_of::<HitPoint>() as u64;
        if bytes > points.size() {
            return Err(GpuError::Limits(format!(
                "origin_histogram: {count} hit points do not fit {} bytes",
                points.size()
            )));
        }
        if histogram.size() < (GRID_HISTOGRAM_LEN * 4) as u64 {
            return Err(GpuError::Limits("origin_histogram: the histogram buffer is too small".into()));
        }
        timer.encoder().clear_buffer(histogram, 0, None);
        if count == 0 {
            return Ok(());
        }
        let batch = KeyBatch { count, offset: 0, _pad: [0; 2] };
        let args = [
            ("params", Arg::uniform(params)),
            ("batch", Arg::uniform(&batch)),
            ("points", points.into()),
            ("histogram", histogram.into()),
        ];
        self.build.record(ctx, timer, "origin_histogram", count as u64, HISTOGRAM_TILE, &args)
    }

    /// Waits for the submitted work and reads the [`GRID_HISTOGRAM_LEN`]
    /// counts.
    pub fn read(ctx: &GpuContext, histogram: &wgpu::Buffer) -> Result<Vec<u32>, GpuError> {
        read_buffer(ctx, histogram, GRID_HISTOGRAM_LEN)
    }
}

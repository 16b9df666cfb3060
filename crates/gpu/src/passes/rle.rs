//! `rle`: run-length encoding of 32-bit keys, the compression phase of
//! compress-sort-decompress (paper 3.3.1). CPU twins:
//! [`rayorder_core::rle::rle_head_flags`], the exclusive scan,
//! [`rayorder_core::rle::rle_emit_heads`],
//! [`rayorder_core::rle::rle_block_sizes`] (together
//! [`rayorder_core::rle::rle_compress`]).
//!
//! The block count is written to a 4-byte GPU buffer (the scan's total) and
//! never read back by these passes: the later passes dispatch over `n` and
//! read it there. [`RleBuffers::read_blocks`] reads everything back (tests).

use crate::bindings::{read, read_write, uniform as uniform_binding, KernelDecl};
use crate::context::{GpuContext, GpuError};
use crate::kernel::{read_buffer, storage, uniform, Kernel, PassTimer};
use crate::passes::scan::ExclusiveScan;
use bytemuck::{Pod, Zeroable};
use rayorder_core::rle::RleBlocks;

/// Work-group size of `rle.wgsl` (one item per thread).
pub const WORKGROUP: u32 = 256;

/// `rle.wgsl:head_flags`.
pub const HEAD_FLAGS: KernelDecl = KernelDecl {
    file: "rle.wgsl",
    entry: "head_flags",
    bindings: &[uniform_binding(0, "params"), read(1, "keys"), read_write(2, "flags")],
};

/// `rle.wgsl:emit_heads`.
pub const EMIT_HEADS: KernelDecl = KernelDecl {
    file: "rle.wgsl",
    entry: "emit_heads",
    bindings: &[
        uniform_binding(0, "params"),
        read(1, "keys"),
        read_write(2, "flags"),
        read(3, "block_ids"),
        read_write(4, "starts"),
        read_write(5, "block_keys"),
    ],
};

/// `rle.wgsl:block_sizes`.
pub const BLOCK_SIZES: KernelDecl = KernelDecl {
    file: "rle.wgsl",
    entry: "block_sizes",
    bindings: &[uniform_binding(0, "params"), read_write(4, "starts"), read(6, "count"), read_write(7, "sizes")],
};

/// `rle.wgsl:pad_blocks` (for csd's block sort).
pub const PAD_BLOCKS: KernelDecl = KernelDecl {
    file: "rle.wgsl",
    entry: "pad_blocks",
    bindings: &[
        uniform_binding(0, "params"),
        read_write(5, "block_keys"),
        read(6, "count"),
        read_write(8, "block_values"),
    ],
};

/// The kernels of this module.
pub const KERNELS: &[&KernelDecl] = &[&HEAD_FLAGS, &EMIT_HEADS, &BLOCK_SIZES, &PAD_BLOCKS];

/// The uniform of `rle.wgsl` and `csd.wgsl`, mirrored by `RleParams` in
/// `shaders/shared/rle.wgsl` (size and offsets checked by
/// `crates/gpu/tests/bindings_reflection.rs`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Pod, Zeroable)]
pub struct RleParams {
    /// Keys (rays), or entries of the padded block arrays.
    pub n: u32,
    /// Padding.
    pub _pad: [u32; 3],
}

/// The outputs of [`Rle::record`], each with room for `n` entries (the
/// block count is at most `n`).
pub struct RleBuffers {
    /// Capacity (entries).
    pub n: u32,
    /// Head flags (the paper's `H`).
    pub flags: wgpu::Buffer,
    /// Exclusive scan of the flags: the block of every head.
    pub block_ids: wgpu::Buffer,
    /// `start[b]`: position of block `b`'s first key.
    pub starts: wgpu::Buffer,
    /// `size[b]`.
    pub sizes: wgpu::Buffer,
    /// `key[b]`.
    pub keys: wgpu::Buffer,
    /// The block count (4 bytes).
    pub count: wgpu::Buffer,
}

impl RleBuffers {
    /// Buffers for up to `n` keys.
    pub fn new(ctx: &GpuContext, n: u32) -> Self {
        let b = |l: &str| storage(ctx, l, n as u64 * 4);
        RleBuffers {
            n,
            flags: b("rle flags"),
            block_ids: b("rle block ids"),
            starts: b("rle starts"),
            sizes: b("rle sizes"),
            keys: b("rle block keys"),
            count: storage(ctx, "rle block count", 4),
        }
    }

    /// Reads the blocks back (waits for submitted work).
    pub fn read_blocks(&self, ctx: &GpuContext) -> Result<RleBlocks, GpuError> {
        let count = read_buffer::<u32>(ctx, &self.count, 1)?[0] as usize;
        Ok(RleBlocks {
            start: read_buffer(ctx, &self.starts, count)?,
            size: read_buffer(ctx, &self.sizes, count)?,
            key: read_buffer(ctx, &self.keys, count)?,
        })
    }
}

/// The compiled RLE passes.
pub struct Rle {
    head_flags: Kernel,
    emit_heads: Kernel,
    block_sizes: Kernel,
    pub(crate) pad_blocks: Kernel,
    scan: ExclusiveScan,
}

impl Rle {
    /// Compiles the passes.
    pub fn new(ctx: &GpuContext) -> Result<Self, GpuError> {
        Ok(Rle {
            head_flags: Kernel::new(ctx, &HEAD_FLAGS)?,
            emit_heads: Kernel::new(ctx, &EMIT_HEADS)?,
            block_sizes: Kernel::new(ctx, &BLOCK_SIZES)?,
            pad_blocks: Kernel::new(ctx, &PAD_BLOCKS)?,
            scan: ExclusiveScan::new(ctx)?,
        })
    }

    /// Records the run-length encoding of `keys[0..n]` into `out` (head
    /// flags, exclusive scan of the flags, block emission, block sizes).
    /// One timer entry, `"rle"`.
    pub fn record(
        &self,
        ctx: &GpuContext,
        timer: &mut PassTimer<'_>,
        keys: &wgpu::Buffer,
        n: u32,
        out: &RleBuffers,
    ) -> Result<(), GpuError> {
        if out.n < n || keys.size() < n as u64 * 4 {
            return Err(GpuError::Limits(format!("rle of {n} keys: buffers for {} entries", out.n)));
        }
        if n == 0 {
            timer.encoder().clear_buffer(&out.count, 0, Some(4));
            return Ok(());
        }
        let u = uniform(ctx, "rle params", &RleParams { n, _pad: [0; 3] });
        let groups = n.div_ceil(WORKGROUP);
        let flags = self
            .head_flags
            .bind(ctx, &[("params", (&u).into()), ("keys", keys.into()), ("flags", (&out.flags).into())])?;
        let scan = self.scan.plan(ctx, &out.flags, &out.block_ids, n, Some(&out.count))?;
        let emit = self.emit_heads.bind(
            ctx,
            &[
                ("params", (&u).into()),
                ("keys", keys.into()),
                ("flags", (&out.flags).into()),
                ("block_ids", (&out.block_ids).into()),
                ("starts", (&out.starts).into()),
                ("block_keys", (&out.keys).into()),
            ],
        )?;
        let sizes = self.block_sizes.bind(
            ctx,
            &[
                ("params", (&u).into()),
                ("starts", (&out.starts).into()),
                ("count", (&out.count).into()),
                ("sizes", (&out.sizes).into()),
            ],
        )?;
        timer.pass("rle", n as u64, |pass| {
            self.head_flags.dispatch(pass, &flags, groups);
            scan.dispatch(pass);
            self.emit_heads.dispatch(pass, &emit, groups);
            self.block_sizes.dispatch(pass, &sizes, groups);
        });
        Ok(())
    }
}

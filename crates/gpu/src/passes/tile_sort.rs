//! `tile_sort.wgsl`: the `tile-sort` order (extension E8), a counting sort
//! of each tile of [`TILE_SORT_SLOTS`] slots by its 4-bit direction bin in
//! one work group's memory, one dispatch for the whole permutation. CPU
//! twin: [`rayorder_core::passes::tile_sort`].

use super::keys::check_slots;
use crate::bindings::{read, read_write, uniform as uniform_binding, KernelDecl};
use crate::context::{GpuContext, GpuError};
use crate::kernel::{Arg, Kernel, PassTimer};
use bytemuck::{Pod, Zeroable};
use rayorder_core::passes::TILE_SORT_SLOTS;

/// `tile_sort.wgsl:sort_tiles`.
pub const SORT_TILES: KernelDecl = KernelDecl {
    file: "tile_sort.wgsl",
    entry: "sort_tiles",
    bindings: &[uniform_binding(0, "params"), read(1, "keys"), read_write(2, "values")],
};

/// The kernels of this module.
pub const KERNELS: &[&KernelDecl] = &[&SORT_TILES];

/// The uniform of `tile_sort.wgsl`, mirrored by `TileSortParams` there
/// (size and offsets checked by `crates/gpu/tests/bindings_reflection.rs`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Pod, Zeroable)]
pub struct TileSortParams {
    /// Slots to order.
    pub count: u32,
    /// Padding to 16 bytes.
    pub _pad: [u32; 3],
}

/// The buffers of `tile_sort`, by binding name.
pub struct TileSortBuffers<'a> {
    /// `keys`: one 32-bit key per slot (the octahedral key of extension E7).
    pub keys: &'a wgpu::Buffer,
    /// `values`: the permutation, written (`values[i]` = the slot traced
    /// `i`-th); nothing in it is read, so it may be the key pass's values.
    pub values: &'a wgpu::Buffer,
}

/// The compiled `tile-sort` pass.
pub struct TileSort {
    sort_tiles: Kernel,
}

impl TileSort {
    /// Compiles the pass.
    pub fn new(ctx: &GpuContext) -> Result<Self, GpuError> {
        Ok(TileSort { sort_tiles: Kernel::new(ctx, &SORT_TILES)? })
    }

    /// Records the permutation of slots `0..count` into `values`. Timer
    /// label `tile_sort`.
    pub fn record(
        &self,
        ctx: &GpuContext,
        timer: &mut PassTimer<'_>,
        b: TileSortBuffers<'_>,
        count: u32,
    ) -> Result<(), GpuError> {
        let TileSortBuffers { keys, values } = b;
        check_slots(keys, count as u64, "tile_sort: keys")?;
        check_slots(values, count as u64, "tile_sort: values")?;
        if count == 0 {
            return Ok(());
        }
        let params = TileSortParams { count, _pad: [0; 3] };
        let args = [("params", Arg::uniform(&params)), ("keys", keys.into()), ("values", values.into())];
        self.sort_tiles.record(ctx, timer, "tile_sort", count as u64, TILE_SORT_SLOTS as u32, &args)
    }
}

//! `coherent_gen.wgsl`: the `coherent-gen` order (issue 13 item 2), the
//! AO rays of each tile of [`TILE_SORT_SLOTS`] slots made in registers
//! from the hit frame and placed by their 4-bit direction bin (the
//! `tile-sort` permutation) in one dispatch, with no key buffer and no
//! origin box. CPU twin: [`rayorder_core::passes::coherent_gen`].

use super::keys::check_slots;
use crate::bindings::{read, read_write, uniform as uniform_binding, KernelDecl};
use crate::context::{GpuContext, GpuError};
use crate::kernel::{Arg, Kernel, PassTimer};
use bytemuck::{Pod, Zeroable};
use rayorder_core::layout::{AoParams, HitPoint};
use rayorder_core::passes::TILE_SORT_SLOTS;

/// `coherent_gen.wgsl:generate`.
pub const GENERATE: KernelDecl = KernelDecl {
    file: "coherent_gen.wgsl",
    entry: "generate",
    bindings: &[
        uniform_binding(0, "params"),
        uniform_binding(1, "ao"),
        uniform_binding(2, "halton"),
        read(3, "points"),
        read_write(4, "values"),
    ],
};

/// The kernels of this module.
pub const KERNELS: &[&KernelDecl] = &[&GENERATE];

/// The uniform of `coherent_gen.wgsl`, mirrored by `CoherentGenParams`
/// there (size and offsets checked by `crates/gpu/tests/bindings_reflection.rs`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Pod, Zeroable)]
pub struct CoherentGenParams {
    /// AO ray slots to order (hits times samples).
    pub count: u32,
    /// 0: an integer the shader's compiler cannot see through, which
    /// keeps the bin from fusing with the ray's last operations.
    pub salt: u32,
    /// Padding to 16 bytes.
    pub _pad: [u32; 2],
}

/// The buffers of `coherent_gen`, by binding name.
pub struct CoherentGenBuffers<'a> {
    /// `halton`: the Halton table as a [`super::hit_keys::HaltonUniform`] buffer.
    pub halton: &'a wgpu::Buffer,
    /// `points`: the frame's `HitPoint`s.
    pub points: &'a wgpu::Buffer,
    /// `values`: the permutation, written (`values[i]` = the slot traced
    /// `i`-th); nothing in it is read.
    pub values: &'a wgpu::Buffer,
}

/// The compiled `coherent-gen` pass.
pub struct CoherentGen {
    generate: Kernel,
}

impl CoherentGen {
    /// Compiles the pass.
    pub fn new(ctx: &GpuContext) -> Result<Self, GpuError> {
        Ok(CoherentGen { generate: Kernel::new(ctx, &GENERATE)? })
    }

    /// Records the permutation of the `count` AO ray slots of `ao`'s hits
    /// (`count` = hits x `ao.spp`) into `values`. Timer label `coherent_gen`.
    pub fn record(
        &self,
        ctx: &GpuContext,
        timer: &mut PassTimer<'_>,
        ao: &AoParams,
        b: CoherentGenBuffers<'_>,
        count: u32,
    ) -> Result<(), GpuError> {
        let CoherentGenBuffers { halton, points, values } = b;
        check_slots(values, count as u64, "coherent_gen: values")?;
        if count == 0 {
            return Ok(());
        }
        let hits = (count as u64).div_ceil(ao.spp.max(1) as u64);
        if ao.spp == 0 || hits * std::mem::size_of::<HitPoint>() as u64 > points.size() {
            return Err(GpuError::Limits(format!(
                "coherent_gen: {count} slots at {} samples need more hit points than {} bytes hold",
                ao.spp,
                points.size()
            )));
        }
        let params = CoherentGenParams { count, salt: 0, _pad: [0; 2] };
        let args = [
            ("params", Arg::uniform(&params)),
            ("ao", Arg::uniform(ao)),
            ("halton", halton.into()),
            ("points", points.into()),
            ("values", values.into()),
        ];
        self.generate.record(ctx, timer, "coherent_gen", count as u64, TILE_SORT_SLOTS as u32, &args)
    }
}

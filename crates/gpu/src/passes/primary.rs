//! `primary_rays`: one ray per pixel (spec section 2). CPU twin:
//! [`rayorder_core::passes::primary_rays`].

use crate::bindings::{read_write, uniform, KernelDecl};
use crate::context::{GpuContext, GpuError};
use crate::kernel::{defer, Arg, Kernel, PassTimer};
use bytemuck::{Pod, Zeroable};
use rayorder_core::camera::CameraBasis;
use rayorder_core::tile::TileRect;

/// The camera uniform, mirrored by `CameraUniform` in `shaders/primary_rays.wgsl`
/// (size and offsets checked by `crates/gpu/tests/bindings_reflection.rs`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct CameraUniform {
    /// Eye.
    pub eye: [f32; 3],
    /// Image width.
    pub width: u32,
    /// Forward.
    pub forward: [f32; 3],
    /// Image height.
    pub height: u32,
    /// Right.
    pub right: [f32; 3],
    /// `tan(vfov / 2)`.
    pub tan_half_fov: f32,
    /// Up.
    pub up: [f32; 3],
    /// `width / height`.
    pub aspect: f32,
    /// First column of the tile.
    pub tile_x: u32,
    /// First row of the tile.
    pub tile_y: u32,
    /// Columns of the tile.
    pub tile_width: u32,
    /// Rows of the tile.
    pub tile_height: u32,
}
const _: () = assert!(std::mem::size_of::<CameraUniform>() == 80);

impl CameraUniform {
    /// The uniform of the frame `b` frames, for the pixels of `tile`.
    pub fn new(b: &CameraBasis, tile: &TileRect) -> Self {
        CameraUniform {
            eye: b.eye.to_array(),
            width: b.width,
            forward: b.forward.to_array(),
            height: b.height,
            right: b.right.to_array(),
            tan_half_fov: b.tan_half_fov,
            up: b.up.to_array(),
            aspect: b.aspect,
            tile_x: tile.x,
            tile_y: tile.y,
            tile_width: tile.width,
            tile_height: tile.height,
        }
    }
}

/// `primary_rays.wgsl:main`.
pub const PRIMARY_RAYS: KernelDecl =
    KernelDecl { file: "primary_rays.wgsl", entry: "main", bindings: &[uniform(0, "camera"), read_write(1, "rays")] };

/// The kernels of this module.
pub const KERNELS: &[&KernelDecl] = &[&PRIMARY_RAYS];

/// The compiled `primary_rays` pass.
pub struct PrimaryRays {
    kernel: Kernel,
}

/// The buffers of `primary_rays`, by binding name.
pub struct PrimaryRaysBuffers<'a> {
    /// `rays`: one `AoRay` per pixel, written.
    pub rays: &'a wgpu::Buffer,
}

impl PrimaryRays {
    /// Work-group size of `primary_rays.wgsl`.
    pub const WORKGROUP: u32 = 256;

    /// Compiles the pass.
    pub fn new(ctx: &GpuContext) -> Result<Self, GpuError> {
        Ok(PrimaryRays { kernel: Kernel::new(ctx, &PRIMARY_RAYS)? })
    }

    /// Records the pass: writes one [`rayorder_core::layout::AoRay`] per
    /// pixel of `tile` (frame coordinates) into `rays`.
    pub fn record(
        &self,
        ctx: &GpuContext,
        timer: &mut PassTimer<'_>,
        (camera, tile): (&CameraBasis, &TileRect),
        b: PrimaryRaysBuffers<'_>,
    ) {
        let PrimaryRaysBuffers { rays } = b;
        let cam = CameraUniform::new(camera, tile);
        let pixels = tile.pixels();
        let args = [("camera", Arg::uniform(&cam)), ("rays", rays.into())];
        defer(ctx, self.kernel.record(ctx, timer, "primary_rays", pixels, Self::WORKGROUP, &args));
    }
}

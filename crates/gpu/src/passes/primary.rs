//! `primary_rays`: one ray per pixel (spec section 2). CPU twin:
//! [`rayorder_core::passes::primary_rays`].

use crate::context::{GpuContext, GpuError};
use crate::kernel::{uniform, Kernel, PassTimer};
use bytemuck::{Pod, Zeroable};
use rayorder_core::camera::CameraBasis;

/// The camera uniform. Keep in sync with `shaders/primary_rays.wgsl` (`Camera`).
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
}
const _: () = assert!(std::mem::size_of::<CameraUniform>() == 64);

impl From<&CameraBasis> for CameraUniform {
    fn from(b: &CameraBasis) -> Self {
        CameraUniform {
            eye: b.eye.to_array(),
            width: b.width,
            forward: b.forward.to_array(),
            height: b.height,
            right: b.right.to_array(),
            tan_half_fov: b.tan_half_fov,
            up: b.up.to_array(),
            aspect: b.aspect,
        }
    }
}

/// The compiled `primary_rays` pass.
pub struct PrimaryRays {
    kernel: Kernel,
}

impl PrimaryRays {
    /// Work-group size of `primary_rays.wgsl`.
    pub const WORKGROUP: u32 = 256;

    /// Compiles the pass.
    pub fn new(ctx: &GpuContext) -> Result<Self, GpuError> {
        Ok(PrimaryRays { kernel: Kernel::new(ctx, "primary_rays.wgsl", "main")? })
    }

    /// Records the pass: writes `width * height` [`rayorder_core::layout::AoRay`]s into `rays`.
    pub fn record(&self, ctx: &GpuContext, timer: &mut PassTimer<'_>, camera: &CameraBasis, rays: &wgpu::Buffer) {
        let cam = uniform(ctx, "camera", &CameraUniform::from(camera));
        let bind = self.kernel.bind(ctx, &[&cam, rays]);
        let pixels = camera.width * camera.height;
        timer.pass("primary_rays", pixels as u64, |pass| {
            self.kernel.dispatch(pass, &bind, pixels.div_ceil(Self::WORKGROUP))
        });
    }
}

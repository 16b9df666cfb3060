//! A scene on the device as a frame's steps read it: the BVH, the
//! per-triangle and per-material buffers, the lights and textures, and
//! every compiled pass. The renderer owns one; each frame's GPU backend
//! borrows it.

use crate::context::{GpuContext, GpuError};
use crate::passes::effects::{ShadeLit, ShadowRays, TextureBuffers, TextureFetch};
use crate::passes::frame::{AoAccumulate, AoRayGen, CompactHits, GatherRays, HitPoints, Shade};
use crate::passes::keys::{Keys, RayAabb};
use crate::passes::primary::PrimaryRays;
use crate::passes::reorder::GpuReorder;
use crate::passes::scan::ExclusiveScan;
use crate::passes::trace::{AnyHit, ClosestHit, GpuBvh};

/// Every compiled pass of a frame.
pub(crate) struct Kernels {
    pub(crate) primary: PrimaryRays,
    pub(crate) closest: ClosestHit,
    pub(crate) compact: CompactHits,
    pub(crate) scan: ExclusiveScan,
    pub(crate) hit_points: HitPoints,
    pub(crate) ray_gen: AoRayGen,
    pub(crate) gather: GatherRays,
    pub(crate) any_hit: AnyHit,
    pub(crate) accumulate: AoAccumulate,
    pub(crate) shade: Shade,
    pub(crate) aabb: RayAabb,
    pub(crate) keys: Keys,
    pub(crate) reorder: GpuReorder,
    pub(crate) shadow_rays: ShadowRays,
    pub(crate) texture_fetch: TextureFetch,
    pub(crate) shade_lit: ShadeLit,
}

/// The scene's buffers on the device, and the passes.
pub(crate) struct DeviceScene {
    pub(crate) bvh: GpuBvh,
    pub(crate) surface: wgpu::Buffer,
    pub(crate) albedo: wgpu::Buffer,
    /// Entries of `albedo` that are real materials.
    pub(crate) materials: u32,
    /// The scene's lights (one dummy record when it has none).
    pub(crate) lights: wgpu::Buffer,
    /// Lights the scene declares.
    pub(crate) light_count: u32,
    /// The scene's textures, materials and UVs (docs/spec-extensions.md E4).
    pub(crate) textures: TextureBuffers,
    /// Material and texture table sizes of `textures`.
    pub(crate) texture_counts: (u32, u32),
    pub(crate) k: Kernels,
}

impl DeviceScene {
    /// Bytes of the scene's buffers (BVH, surface triangles, albedo), which
    /// a frame's budget check adds to the frame's own.
    pub(crate) fn resident_bytes(&self) -> u64 {
        self.bvh.nodes().size() + self.bvh.triangles().size() + self.surface.size() + self.albedo.size()
    }
}

/// Refuses a buffer larger than one storage binding.
pub(crate) fn check_binding(ctx: &GpuContext, label: &str, bytes: u64) -> Result<(), GpuError> {
    let limit = ctx.max_binding_bytes();
    if bytes > limit {
        return Err(GpuError::Limits(format!(
            "frame too large for this device: the {label} buffer needs {bytes} bytes, more than one storage \
             binding allows ({limit} bytes)"
        )));
    }
    Ok(())
}

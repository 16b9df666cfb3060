//! A scene on the device as a frame's steps read it: the BVH of each
//! layout a frame has asked for (with its two trace passes), the
//! per-triangle and per-material buffers, the lights and textures, and
//! every other compiled pass. The renderer owns one; each frame's GPU
//! backend borrows it.

use crate::context::{GpuContext, GpuError};
use crate::passes::effects::{ShadeLit, ShadowRays, TextureBuffers, TextureFetch};
use crate::passes::frame::{AoAccumulate, AoRayGen, CompactHits, GatherRays, HitPoints, Shade};
use crate::passes::hit_keys::{HitAabb, HitKeys};
use crate::passes::keys::{Keys, RayAabb};
use crate::passes::primary::PrimaryRays;
use crate::passes::reorder::GpuReorder;
use crate::passes::scan::ExclusiveScan;
use crate::passes::tile_sort::TileSort;
use crate::passes::trace::{AnyHit, ClosestHit, GpuBvh};
use rayorder_accel::BvhStats;
use rayorder_core::settings::BvhLayout;
use std::sync::OnceLock;

/// Every compiled pass of a frame but the trace passes, which are
/// compiled per BVH layout ([`DeviceBvh`]).
pub(crate) struct Kernels {
    pub(crate) primary: PrimaryRays,
    pub(crate) compact: CompactHits,
    pub(crate) scan: ExclusiveScan,
    pub(crate) hit_points: HitPoints,
    pub(crate) ray_gen: AoRayGen,
    pub(crate) gather: GatherRays,
    pub(crate) accumulate: AoAccumulate,
    pub(crate) shade: Shade,
    pub(crate) aabb: RayAabb,
    pub(crate) hit_aabb: HitAabb,
    pub(crate) keys: Keys,
    pub(crate) hit_keys: HitKeys,
    pub(crate) reorder: GpuReorder,
    pub(crate) tile_sort: TileSort,
    pub(crate) shadow_rays: ShadowRays,
    pub(crate) texture_fetch: TextureFetch,
    pub(crate) shade_lit: ShadeLit,
}

/// One BVH layout on the device: its node and triangle buffers, the two
/// trace passes compiled for it, and the figures of its build.
pub(crate) struct DeviceBvh {
    pub(crate) bvh: GpuBvh,
    pub(crate) closest: ClosestHit,
    pub(crate) any_hit: AnyHit,
    pub(crate) stats: BvhStats,
}

/// The scene's buffers on the device, and the passes.
pub(crate) struct DeviceScene {
    /// One entry per layout, in [`BvhLayout::ALL`] order: set once a
    /// frame (or the renderer's constructor) has asked for the layout.
    pub(crate) layouts: [OnceLock<DeviceBvh>; 2],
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
    /// Bytes of the scene's buffers (every uploaded BVH, surface
    /// triangles, albedo), which a frame's budget check adds to the frame's own.
    pub(crate) fn resident_bytes(&self) -> u64 {
        let bvhs: u64 = self
            .layouts
            .iter()
            .filter_map(OnceLock::get)
            .map(|l| l.bvh.nodes().size() + l.bvh.triangles().size())
            .sum();
        bvhs + self.surface.size() + self.albedo.size()
    }

    /// The device BVH of `layout`, if it has been uploaded.
    pub(crate) fn layout(&self, layout: BvhLayout) -> Option<&DeviceBvh> {
        self.layouts[layout_index(layout)].get()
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

/// The slot of `layout` in [`DeviceScene::layouts`] ([`BvhLayout::ALL`] order).
pub(crate) fn layout_index(layout: BvhLayout) -> usize {
    BvhLayout::ALL.iter().position(|&l| l == layout).unwrap_or(0)
}

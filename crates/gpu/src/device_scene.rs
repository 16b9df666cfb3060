//! A scene on the device as a frame's steps read it: the BVH of each
//! layout a frame has asked for (with its two trace passes), the
//! per-triangle and per-material buffers, the lights and textures, and
//! every other compiled pass. The renderer owns one; each frame's GPU
//! backend borrows it.

use crate::context::{GpuContext, GpuError};
use crate::kernel::{storage_init, uniform};
use crate::passes::coherent_gen::CoherentGen;
use crate::passes::effects::{texture_tables, ShadeLit, ShadowRays, TextureBuffers, TextureFetch};
use crate::passes::frame::{AoAccumulate, AoRayGen, CompactHits, GatherRays, HitPoints, Shade};
use crate::passes::hit_keys::{HitAabb, HitKeys};
use crate::passes::keys::{Keys, RayAabb};
use crate::passes::origin_histogram::OriginHistogram;
use crate::passes::primary::PrimaryRays;
use crate::passes::reorder::GpuReorder;
use crate::passes::scan::ExclusiveScan;
use crate::passes::tile_sort::TileSort;
use crate::passes::trace::{AnyHit, ClosestHit, GpuBvh};
use rayorder_accel::BvhStats;
use rayorder_core::leaf_key::leaf_table;
use rayorder_core::settings::BvhLayout;
use rayorder_core::texture::srgb_decode_table;
use rayorder_scene::records::{gpu_lights, surface_triangles, texture_atlas, triangle_uvs};
use rayorder_scene::Scene;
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
    pub(crate) origin_histogram: OriginHistogram,
    pub(crate) keys: Keys,
    pub(crate) hit_keys: HitKeys,
    pub(crate) reorder: GpuReorder,
    pub(crate) tile_sort: TileSort,
    pub(crate) coherent_gen: CoherentGen,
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
    /// The host's copy of the BVH, for `--order auto`'s probe (its CPU
    /// traversal counts what the device's trace fetches).
    pub(crate) host: rayorder_accel::SceneBvh,
    /// Triangles of the scene (the BVH holds each once).
    pub(crate) scene_triangles: usize,
    /// The BVH-leaf keys' table (extension E11), uploaded on a leaf-key
    /// frame's first use: no other frame pays its 4 bytes a triangle.
    pub(crate) leaf_table: OnceLock<wgpu::Buffer>,
}

impl DeviceBvh {
    /// The leaf id of every scene triangle in this layout
    /// ([`rayorder_core::leaf_key::leaf_table`]), uploaded on first use
    /// (refused before allocation past one storage binding).
    pub(crate) fn leaf_table(&self, ctx: &GpuContext) -> Result<&wgpu::Buffer, GpuError> {
        if let Some(b) = self.leaf_table.get() {
            return Ok(b);
        }
        let table = at_least_one(leaf_table(self.host.view(), self.scene_triangles));
        check_binding(ctx, "leaf table", table.len() as u64 * 4)?;
        Ok(self.leaf_table.get_or_init(|| storage_init(ctx, "leaf table", &table)))
    }
}

/// The scene's buffers on the device, and the passes.
pub(crate) struct DeviceScene {
    /// One entry per layout, in [`BvhLayout::ALL`] order: set once a
    /// frame (or the renderer's constructor) has asked for the layout.
    pub(crate) layouts: [OnceLock<DeviceBvh>; 2],
    /// The scene's triangles, materials, lights and textures.
    pub(crate) data: SceneData,
    pub(crate) k: Kernels,
}

/// A scene's buffers besides its BVHs: what
/// [`GpuRenderer::set_scene`](crate::GpuRenderer::set_scene) replaces.
pub(crate) struct SceneData {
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
}

impl Kernels {
    /// Compiles every pass but the trace passes.
    pub(crate) fn new(ctx: &GpuContext) -> Result<Self, GpuError> {
        Ok(Kernels {
            primary: PrimaryRays::new(ctx)?,
            compact: CompactHits::new(ctx)?,
            scan: ExclusiveScan::new(ctx)?,
            hit_points: HitPoints::new(ctx)?,
            ray_gen: AoRayGen::new(ctx)?,
            gather: GatherRays::new(ctx)?,
            accumulate: AoAccumulate::new(ctx)?,
            shade: Shade::new(ctx)?,
            aabb: RayAabb::new(ctx)?,
            hit_aabb: HitAabb::new(ctx)?,
            origin_histogram: OriginHistogram::new(ctx)?,
            keys: Keys::new(ctx)?,
            hit_keys: HitKeys::new(ctx)?,
            reorder: GpuReorder::new(ctx)?,
            tile_sort: TileSort::new(ctx)?,
            coherent_gen: CoherentGen::new(ctx)?,
            shadow_rays: ShadowRays::new(ctx)?,
            texture_fetch: TextureFetch::new(ctx)?,
            shade_lit: ShadeLit::new(ctx)?,
        })
    }
}

impl SceneData {
    /// Uploads `scene`'s triangles, materials, lights and textures, each
    /// checked against one storage binding first; every bound array holds
    /// at least one record (wgpu's minimum binding size).
    pub(crate) fn upload(ctx: &GpuContext, scene: &Scene) -> Result<Self, GpuError> {
        let surface = surface_triangles(scene);
        // Texturing is off (spec section 5): the base colour is the albedo.
        let albedo: Vec<[f32; 4]> =
            scene.materials.iter().map(|m| [m.base_color[0], m.base_color[1], m.base_color[2], 0.0]).collect();
        let materials = albedo.len() as u32;
        let albedo = if albedo.is_empty() { vec![[0.8, 0.8, 0.8, 0.0]] } else { albedo };
        check_binding(ctx, "surface triangles", surface.len() as u64 * 96)?;
        let lights = gpu_lights(scene)?;
        let light_count = scene.lights.len() as u32;
        let atlas = texture_atlas(scene);
        check_binding(ctx, "texture atlas", atlas.texels.len() as u64 * 4)?;
        let texture_counts = (atlas.materials.len() as u32, atlas.textures.len() as u32);
        let uvs = triangle_uvs(scene);
        check_binding(ctx, "triangle UVs", uvs.len() as u64 * 32)?;
        let tables = texture_tables(&atlas.materials, &atlas.textures);
        check_binding(ctx, "texture tables", tables.len() as u64 * 16)?;
        let textures = TextureBuffers {
            lut: uniform(ctx, "sRGB decode table", &srgb_decode_table()),
            tables: storage_init(ctx, "texture tables", &at_least_one(tables)),
            texels: storage_init(ctx, "texture atlas", &at_least_one(atlas.texels)),
            uvs: storage_init(ctx, "triangle UVs", &at_least_one(uvs)),
        };
        Ok(SceneData {
            surface: storage_init(ctx, "surface", &at_least_one(surface)),
            albedo: storage_init(ctx, "albedo", &albedo),
            materials,
            lights: storage_init(ctx, "lights", &at_least_one(lights)),
            light_count,
            textures,
            texture_counts,
        })
    }
}

/// `v`, or one default record when it is empty.
pub(crate) fn at_least_one<T: Default>(mut v: Vec<T>) -> Vec<T> {
    if v.is_empty() {
        v.push(T::default());
    }
    v
}

impl DeviceScene {
    /// Bytes of the scene's buffers (every uploaded BVH, surface
    /// triangles, albedo), which a frame's budget check adds to the frame's own.
    pub(crate) fn resident_bytes(&self) -> u64 {
        let bvhs: u64 = self
            .layouts
            .iter()
            .filter_map(OnceLock::get)
            .map(|l| l.bvh.nodes().size() + l.bvh.triangles().size() + l.leaf_table.get().map_or(0, |b| b.size()))
            .sum();
        bvhs + self.data.surface.size() + self.data.albedo.size()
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

//! The passes of the effects a scene may call for (docs/spec-extensions.md):
//! `shadow_rays` (E2; traced by [`crate::passes::trace::AnyHit`]'s linear
//! entry, as AO rays are), `texture_fetch` (E4) and `shade_lit` (E3). CPU
//! twins of the same names in [`rayorder_core::passes`], inputs in binding
//! order.

use crate::bindings::{read, read_write, uniform, KernelDecl};
use crate::context::GpuContext;
use crate::context::GpuError;
use crate::kernel::{defer, Arg, Kernel, PassTimer};
use crate::passes::frame::WORKGROUP;
use bytemuck::{Pod, Zeroable};
use rayorder_core::layout::AoParams;
use rayorder_core::light::{ShadeLitParams, ShadowParams};
use rayorder_core::texture::{TexMaterial, TextureInfo};

/// `shadow_rays.wgsl:main`.
pub const SHADOW_RAYS: KernelDecl = KernelDecl {
    file: "shadow_rays.wgsl",
    entry: "main",
    bindings: &[
        uniform(0, "params"),
        read(1, "lights"),
        read(2, "points"),
        read_write(3, "rays"),
        read_write(4, "counters"),
    ],
};

/// `shadow_rays.wgsl:gather`.
pub const SHADOW_GATHER: KernelDecl = KernelDecl {
    file: "shadow_rays.wgsl",
    entry: "gather",
    bindings: &[uniform(0, "params"), read(1, "lights"), read(2, "points"), read_write(3, "rays"), read(5, "perm")],
};

/// `shadow_rays.wgsl:scatter`.
pub const SHADOW_SCATTER: KernelDecl = KernelDecl {
    file: "shadow_rays.wgsl",
    entry: "scatter",
    bindings: &[uniform(0, "params"), read_write(3, "rays"), read(6, "flags"), read_write(7, "occluded")],
};

/// `texture_fetch.wgsl:main`.
pub const TEXTURE_FETCH: KernelDecl = KernelDecl {
    file: "texture_fetch.wgsl",
    entry: "main",
    bindings: &[
        uniform(0, "params"),
        uniform(1, "lut"),
        read(2, "tables"),
        read(3, "texels"),
        read(4, "uvs"),
        read(5, "primary_hits"),
        read(6, "hit_pixels"),
        read(7, "points"),
        read_write(8, "albedo"),
        read_write(9, "counters"),
    ],
};

/// `shade_lit.wgsl:main`.
pub const SHADE_LIT: KernelDecl = KernelDecl {
    file: "shade_lit.wgsl",
    entry: "main",
    bindings: &[
        uniform(0, "params"),
        uniform(1, "shade"),
        uniform(2, "shadow"),
        read(3, "albedo"),
        read(4, "lights"),
        read(5, "points"),
        read(6, "visible"),
        read(7, "shadow_occluded"),
        read(8, "hit_of_pixel"),
        read_write(9, "ao_image"),
        read_write(10, "rgb"),
    ],
};

/// The kernels of this module.
pub const KERNELS: &[&KernelDecl] = &[&SHADOW_RAYS, &SHADOW_GATHER, &SHADOW_SCATTER, &TEXTURE_FETCH, &SHADE_LIT];

/// `shadow_rays.wgsl`: the shadow rays of one batch of slots. CPU twin:
/// [`rayorder_core::passes::shadow_rays`].
/// Its entries `gather` and `scatter` serve the dynamic orders, which trace
/// the shadow rays sorted by their own keys.
pub struct ShadowRays {
    kernel: Kernel,
    gather: Kernel,
    scatter: Kernel,
}

/// The buffers of `shadow_rays` (entry `gather`), by binding name.
pub struct ShadowGather<'a> {
    /// `lights`: the `GpuLight`s.
    pub lights: &'a wgpu::Buffer,
    /// `points`: the `HitPoint`s.
    pub points: &'a wgpu::Buffer,
    /// `rays`: the batch's shadow `AoRay`s, written.
    pub rays: &'a wgpu::Buffer,
    /// `perm`: the sorted slot order.
    pub perm: &'a wgpu::Buffer,
}

/// The buffers of `shadow_rays` (entry `scatter`), by binding name.
pub struct ShadowScatter<'a> {
    /// `rays`: the batch's traced shadow `AoRay`s.
    pub rays: &'a wgpu::Buffer,
    /// `flags`: their `u32` occluded flags.
    pub flags: &'a wgpu::Buffer,
    /// `occluded`: the occluded flag of every shadow-ray slot, written.
    pub occluded: &'a wgpu::Buffer,
}

/// The buffers of `shadow_rays` (entry `main`), by binding name.
pub struct ShadowRaysBuffers<'a> {
    /// `lights`: the `GpuLight`s.
    pub lights: &'a wgpu::Buffer,
    /// `points`: the `HitPoint`s.
    pub points: &'a wgpu::Buffer,
    /// `rays`: the batch's shadow `AoRay`s, written.
    pub rays: &'a wgpu::Buffer,
    /// `counters`: `counters[0]` counts the rays cast.
    pub counters: &'a wgpu::Buffer,
}

impl ShadowRays {
    /// Compiles the pass.
    pub fn new(ctx: &GpuContext) -> Result<Self, GpuError> {
        Ok(ShadowRays {
            kernel: Kernel::new(ctx, &SHADOW_RAYS)?,
            gather: Kernel::new(ctx, &SHADOW_GATHER)?,
            scatter: Kernel::new(ctx, &SHADOW_SCATTER)?,
        })
    }

    /// Records `rays[i]` = the shadow ray of slot `perm[params.first + i]`,
    /// `i < params.count` (entry `gather`; timer label `shadow_gather`).
    /// CPU twin: [`rayorder_core::passes::shadow_gather`].
    pub fn record_gather(
        &self,
        ctx: &GpuContext,
        timer: &mut PassTimer<'_>,
        params: &ShadowParams,
        b: ShadowGather<'_>,
    ) {
        let ShadowGather { lights, points, rays, perm } = b;
        let args = [
            ("params", Arg::uniform(params)),
            ("lights", lights.into()),
            ("points", points.into()),
            ("rays", rays.into()),
            ("perm", perm.into()),
        ];
        defer(ctx, self.gather.record(ctx, timer, "shadow_gather", params.count as u64, WORKGROUP, &args));
    }

    /// Records `occluded[rays[i].hit] = flags[i]`, `i < count` (entry
    /// `scatter`; timer label `shadow_scatter`). CPU twin:
    /// [`rayorder_core::passes::shadow_scatter`].
    pub fn record_scatter(&self, ctx: &GpuContext, timer: &mut PassTimer<'_>, b: ShadowScatter<'_>, count: u32) {
        let ShadowScatter { rays, flags, occluded } = b;
        let params = ShadowParams { count, ..ShadowParams::default() };
        let args = [
            ("params", Arg::uniform(&params)),
            ("rays", rays.into()),
            ("flags", flags.into()),
            ("occluded", occluded.into()),
        ];
        defer(ctx, self.scatter.record(ctx, timer, "shadow_scatter", count as u64, WORKGROUP, &args));
    }

    /// Records `rays[i]` = the shadow ray of slot `params.first + i`,
    /// `i < params.count` (`GpuLight`s, `HitPoint`s), adding the rays cast
    /// to `counters[0]`.
    pub fn record(&self, ctx: &GpuContext, timer: &mut PassTimer<'_>, params: &ShadowParams, b: ShadowRaysBuffers<'_>) {
        let ShadowRaysBuffers { lights, points, rays, counters } = b;
        let args = [
            ("params", Arg::uniform(params)),
            ("lights", lights.into()),
            ("points", points.into()),
            ("rays", rays.into()),
            ("counters", counters.into()),
        ];
        defer(ctx, self.kernel.record(ctx, timer, "shadow_rays", params.count as u64, WORKGROUP, &args));
    }
}

/// The constants of `texture_fetch`, mirrored by `TextureParams` in
/// `shaders/texture_fetch.wgsl` (size and offsets checked by
/// `crates/gpu/tests/bindings_reflection.rs`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Pod, Zeroable)]
pub struct TextureParams {
    /// Hit pixels.
    pub count: u32,
    /// Entries of the material table.
    pub materials: u32,
    /// Entries of the texture table.
    pub textures: u32,
    /// Padding.
    pub _pad: u32,
}
const _: () = assert!(std::mem::size_of::<TextureParams>() == 16);

/// The buffers of a scene's textures (`rayorder_scene::records::TextureAtlas` on the device).
pub struct TextureBuffers {
    /// The 256-entry sRGB decode table, a uniform buffer (binding `lut`).
    pub lut: wgpu::Buffer,
    /// Binding `tables`: a `TexMaterial` per material, then a
    /// `TextureInfo` per texture, both 16-byte rows ([`texture_tables`]);
    /// one shared binding keeps the pass within the WebGPU default of 8
    /// storage buffers per stage.
    pub tables: wgpu::Buffer,
    /// Packed RGBA8 texels (one dummy when none).
    pub texels: wgpu::Buffer,
    /// `TriangleUv` per scene triangle.
    pub uvs: wgpu::Buffer,
}

/// The rows of `texture_fetch`'s `tables` binding: `materials` then
/// `textures`, 16 bytes each (row `materials.len() + i` is texture `i`).
pub fn texture_tables(materials: &[TexMaterial], textures: &[TextureInfo]) -> Vec<[u32; 4]> {
    let rows = materials.iter().map(|m| bytemuck::cast::<TexMaterial, [u32; 4]>(*m));
    rows.chain(textures.iter().map(|t| bytemuck::cast::<TextureInfo, [u32; 4]>(*t))).collect()
}

/// `texture_fetch.wgsl`: the albedo of every hit pixel. CPU twin:
/// [`rayorder_core::passes::texture_fetch`].
pub struct TextureFetch {
    kernel: Kernel,
}

/// The buffers of `texture_fetch`, by binding name.
pub struct TextureFetchBuffers<'a> {
    /// `lut`, `tables`, `texels`, `uvs`: the scene's textures.
    pub tex: &'a TextureBuffers,
    /// `primary_hits`: the `PrimaryHit` of every pixel.
    pub primary_hits: &'a wgpu::Buffer,
    /// `hit_pixels`: the hit pixel list.
    pub hit_pixels: &'a wgpu::Buffer,
    /// `points`: the `HitPoint`s.
    pub points: &'a wgpu::Buffer,
    /// `albedo`: `[f32; 4]` per hit pixel, written.
    pub albedo: &'a wgpu::Buffer,
    /// `counters`: `counters[0]` counts the texels read.
    pub counters: &'a wgpu::Buffer,
}

impl TextureFetch {
    /// Compiles the pass.
    pub fn new(ctx: &GpuContext) -> Result<Self, GpuError> {
        Ok(TextureFetch { kernel: Kernel::new(ctx, &TEXTURE_FETCH)? })
    }

    /// Records `albedo[h]` for `h < params.count`, adding the texels read to `counters[0]`.
    pub fn record(
        &self,
        ctx: &GpuContext,
        timer: &mut PassTimer<'_>,
        params: &TextureParams,
        b: TextureFetchBuffers<'_>,
    ) {
        let TextureFetchBuffers { tex, primary_hits, hit_pixels, points, albedo, counters } = b;
        let args = [
            ("params", Arg::uniform(params)),
            ("lut", (&tex.lut).into()),
            ("tables", (&tex.tables).into()),
            ("texels", (&tex.texels).into()),
            ("uvs", (&tex.uvs).into()),
            ("primary_hits", primary_hits.into()),
            ("hit_pixels", hit_pixels.into()),
            ("points", points.into()),
            ("albedo", albedo.into()),
            ("counters", counters.into()),
        ];
        defer(ctx, self.kernel.record(ctx, timer, "texture_fetch", params.count as u64, WORKGROUP, &args));
    }
}

/// `shade_lit.wgsl`: the AO image and linear RGB of a frame with lights or
/// textures. CPU twin: [`rayorder_core::passes::shade_lit`].
pub struct ShadeLit {
    kernel: Kernel,
}

/// The buffers `shade_lit` reads besides the constants (named as its
/// bindings, [`SHADE_LIT`]).
pub struct ShadeLitBuffers<'a> {
    /// `[f32; 4]` per hit pixel (`texture_fetch`'s output) when
    /// `ShadeLitParams::textured`, else `[f32; 4]` per material.
    pub albedo: &'a wgpu::Buffer,
    /// `GpuLight`s (one dummy when none).
    pub lights: &'a wgpu::Buffer,
    /// `HitPoint`s.
    pub points: &'a wgpu::Buffer,
    /// Unoccluded AO samples per hit pixel.
    pub visible: &'a wgpu::Buffer,
    /// Occluded flag per shadow-ray slot.
    pub shadow_occluded: &'a wgpu::Buffer,
    /// Hit index per pixel.
    pub hit_of_pixel: &'a wgpu::Buffer,
    /// Output: AO per pixel.
    pub ao: &'a wgpu::Buffer,
    /// Output: 3 f32 per pixel.
    pub rgb: &'a wgpu::Buffer,
}

impl ShadeLit {
    /// Compiles the pass.
    pub fn new(ctx: &GpuContext) -> Result<Self, GpuError> {
        Ok(ShadeLit { kernel: Kernel::new(ctx, &SHADE_LIT)? })
    }

    /// Records the pass over `shade.pixels` pixels.
    pub fn record(
        &self,
        ctx: &GpuContext,
        timer: &mut PassTimer<'_>,
        params: &AoParams,
        shade: &ShadeLitParams,
        shadow: &ShadowParams,
        b: &ShadeLitBuffers<'_>,
    ) {
        let args = [
            ("params", Arg::uniform(params)),
            ("shade", Arg::uniform(shade)),
            ("shadow", Arg::uniform(shadow)),
            ("albedo", b.albedo.into()),
            ("lights", b.lights.into()),
            ("points", b.points.into()),
            ("visible", b.visible.into()),
            ("shadow_occluded", b.shadow_occluded.into()),
            ("hit_of_pixel", b.hit_of_pixel.into()),
            ("ao_image", b.ao.into()),
            ("rgb", b.rgb.into()),
        ];
        defer(ctx, self.kernel.record(ctx, timer, "shade_lit", shade.pixels as u64, WORKGROUP, &args));
    }
}

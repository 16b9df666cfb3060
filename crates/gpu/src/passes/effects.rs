//! The passes of the effects a scene may call for (docs/spec-extensions.md):
//! `shadow_rays` (E2; traced by [`crate::passes::trace::AnyHit`]'s linear
//! entry, as AO rays are), `texture_fetch` (E4) and `shade_lit` (E3). CPU
//! twins of the same names in [`rayorder_core::passes`], inputs in binding
//! order.

use crate::context::GpuContext;
use crate::context::GpuError;
use crate::kernel::{uniform, Kernel, PassTimer};
use crate::passes::frame::WORKGROUP;
use bytemuck::{Pod, Zeroable};
use rayorder_core::layout::AoParams;
use rayorder_core::light::{ShadeLitParams, ShadowParams};

fn groups(items: u64) -> u32 {
    items.div_ceil(WORKGROUP as u64) as u32
}

/// `shadow_rays.wgsl`: the shadow rays of one batch of slots. CPU twin:
/// [`rayorder_core::passes::shadow_rays`].
/// Its entries `gather` and `scatter` serve the dynamic orders, which trace
/// the shadow rays sorted by their own keys.
pub struct ShadowRays {
    kernel: Kernel,
    gather: Kernel,
    scatter: Kernel,
}

impl ShadowRays {
    /// Compiles the pass.
    pub fn new(ctx: &GpuContext) -> Result<Self, GpuError> {
        Ok(ShadowRays {
            kernel: Kernel::new(ctx, "shadow_rays.wgsl", "main")?,
            gather: Kernel::new(ctx, "shadow_rays.wgsl", "gather")?,
            scatter: Kernel::new(ctx, "shadow_rays.wgsl", "scatter")?,
        })
    }

    /// Records `rays[i]` = the shadow ray of slot `perm[params.first + i]`,
    /// `i < params.count` (entry `gather`; timer label `shadow_gather`).
    /// CPU twin: [`rayorder_core::passes::shadow_gather`].
    #[allow(clippy::too_many_arguments)]
    pub fn record_gather(
        &self,
        ctx: &GpuContext,
        timer: &mut PassTimer<'_>,
        params: &ShadowParams,
        lights: &wgpu::Buffer,
        points: &wgpu::Buffer,
        perm: &wgpu::Buffer,
        rays: &wgpu::Buffer,
    ) {
        let p = uniform(ctx, "shadow params", params);
        let bind = self.gather.bind_at(ctx, &[(0, &p), (1, lights), (2, points), (3, rays), (5, perm)]);
        let items = params.count as u64;
        timer.pass("shadow_gather", items, |pass| self.gather.dispatch(pass, &bind, groups(items)));
    }

    /// Records `occluded[rays[i].hit] = flags[i]`, `i < count` (entry
    /// `scatter`; timer label `shadow_scatter`). CPU twin:
    /// [`rayorder_core::passes::shadow_scatter`].
    pub fn record_scatter(
        &self,
        ctx: &GpuContext,
        timer: &mut PassTimer<'_>,
        count: u32,
        rays: &wgpu::Buffer,
        flags: &wgpu::Buffer,
        occluded: &wgpu::Buffer,
    ) {
        let params = ShadowParams { count, ..ShadowParams::default() };
        let p = uniform(ctx, "shadow params", &params);
        let bind = self.scatter.bind_at(ctx, &[(0, &p), (3, rays), (6, flags), (7, occluded)]);
        let items = count as u64;
        timer.pass("shadow_scatter", items, |pass| self.scatter.dispatch(pass, &bind, groups(items)));
    }

    /// Records `rays[i]` = the shadow ray of slot `params.first + i`,
    /// `i < params.count` (`GpuLight`s, `HitPoint`s), adding the rays cast
    /// to `counters[0]`.
    #[allow(clippy::too_many_arguments)]
    pub fn record(
        &self,
        ctx: &GpuContext,
        timer: &mut PassTimer<'_>,
        params: &ShadowParams,
        lights: &wgpu::Buffer,
        points: &wgpu::Buffer,
        rays: &wgpu::Buffer,
        counters: &wgpu::Buffer,
    ) {
        let p = uniform(ctx, "shadow params", params);
        let bind = self.kernel.bind(ctx, &[&p, lights, points, rays, counters]);
        let items = params.count as u64;
        timer.pass("shadow_rays", items, |pass| self.kernel.dispatch(pass, &bind, groups(items)));
    }
}

/// The constants of `texture_fetch`. Keep in sync with `TextureParams` in
/// `shaders/texture_fetch.wgsl`.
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
    /// `TexMaterial` per material.
    pub materials: wgpu::Buffer,
    /// `TextureInfo` per texture (one dummy when none).
    pub textures: wgpu::Buffer,
    /// Packed RGBA8 texels (one dummy when none).
    pub texels: wgpu::Buffer,
    /// The 256-entry sRGB decode table.
    pub lut: wgpu::Buffer,
    /// `TriangleUv` per scene triangle.
    pub uvs: wgpu::Buffer,
}

/// `texture_fetch.wgsl`: the albedo of every hit pixel. CPU twin:
/// [`rayorder_core::passes::texture_fetch`].
pub struct TextureFetch {
    kernel: Kernel,
}

impl TextureFetch {
    /// Compiles the pass.
    pub fn new(ctx: &GpuContext) -> Result<Self, GpuError> {
        Ok(TextureFetch { kernel: Kernel::new(ctx, "texture_fetch.wgsl", "main")? })
    }

    /// Records `albedo[h]` for `h < params.count`, adding the texels read to `counters[0]`.
    #[allow(clippy::too_many_arguments)]
    pub fn record(
        &self,
        ctx: &GpuContext,
        timer: &mut PassTimer<'_>,
        params: &TextureParams,
        tex: &TextureBuffers,
        primary_hits: &wgpu::Buffer,
        hit_pixels: &wgpu::Buffer,
        points: &wgpu::Buffer,
        albedo: &wgpu::Buffer,
        counters: &wgpu::Buffer,
    ) {
        let p = uniform(ctx, "texture params", params);
        let bind = self.kernel.bind(
            ctx,
            &[
                &p,
                &tex.materials,
                &tex.textures,
                &tex.texels,
                &tex.lut,
                &tex.uvs,
                primary_hits,
                hit_pixels,
                points,
                albedo,
                counters,
            ],
        );
        let items = params.count as u64;
        timer.pass("texture_fetch", items, |pass| self.kernel.dispatch(pass, &bind, groups(items)));
    }
}

/// `shade_lit.wgsl`: the AO image and linear RGB of a frame with lights or
/// textures. CPU twin: [`rayorder_core::passes::shade_lit`].
pub struct ShadeLit {
    kernel: Kernel,
}

/// The buffers `shade_lit` reads besides the constants, in binding order.
pub struct ShadeLitBuffers<'a> {
    /// `[f32; 4]` per material.
    pub albedo: &'a wgpu::Buffer,
    /// `[f32; 4]` per hit pixel (`texture_fetch`'s output; any buffer when not textured).
    pub hit_albedo: &'a wgpu::Buffer,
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
        Ok(ShadeLit { kernel: Kernel::new(ctx, "shade_lit.wgsl", "main")? })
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
        let p = uniform(ctx, "ao params", params);
        let s = uniform(ctx, "shade_lit params", shade);
        let sh = uniform(ctx, "shadow params", shadow);
        let bind = self.kernel.bind(
            ctx,
            &[
                &p,
                &s,
                &sh,
                b.albedo,
                b.hit_albedo,
                b.lights,
                b.points,
                b.visible,
                b.shadow_occluded,
                b.hit_of_pixel,
                b.ao,
                b.rgb,
            ],
        );
        let pixels = shade.pixels as u64;
        timer.pass("shade_lit", pixels, |pass| self.kernel.dispatch(pass, &bind, groups(pixels)));
    }
}

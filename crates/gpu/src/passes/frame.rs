//! The frame passes around the trace and the reordering (paper Figure 5):
//! `compact_hits`, `hit_points`, `ao_ray_gen`, `gather_rays`,
//! `ao_accumulate` and `shade`, each with a CPU twin of the same name in
//! [`rayorder_core::passes`] that reads its inputs in binding order.
//!
//! Every pass is 1-D with work groups of [`WORKGROUP`] threads (linearised
//! over a 2-D grid past 65,535 groups, see [`crate::kernel::dispatch_size`])
//! and takes its item count in a [`RangeUniform`], so that buffers may be
//! larger than the items they hold; a buffer bound as an array must hold at
//! least one item even when the count is 0 (wgpu's minimum binding size).
//!
//! Batching: a frame's AO rays are generated, traced and accumulated in
//! batches of at most one storage binding's worth of rays. For the sorted
//! orders the trace batch is built by `gather_rays`, which regenerates the
//! ray of each sorted slot from the hit points and the Halton table instead
//! of reading a whole-frame ray buffer (a 1024 x 1024 x 16 frame's ray
//! records are 537 MB, past lavapipe's 128 MiB binding).

use crate::bindings::{read, read_write, uniform, KernelDecl};
use crate::context::{GpuContext, GpuError};
use crate::kernel::{defer, Arg, Kernel, PassTimer};
use bytemuck::{Pod, Zeroable};
use rayorder_core::layout::AoParams;

/// Work-group size of every pass in this module.
pub const WORKGROUP: u32 = 256;

/// The item range of a pass, mirrored by `Range` in
/// `shaders/shared/range.wgsl` (size and offsets checked by
/// `crates/gpu/tests/bindings_reflection.rs`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Pod, Zeroable)]
pub struct RangeUniform {
    /// First item (slot, sample or sorted position) of the batch; unused by
    /// passes that always start at 0.
    pub first: u32,
    /// Items in the batch.
    pub count: u32,
    /// Padding.
    pub _pad0: u32,
    /// Padding.
    pub _pad1: u32,
}

impl RangeUniform {
    /// `count` items from `first`.
    pub fn new(first: u32, count: u32) -> Self {
        RangeUniform { first, count, _pad0: 0, _pad1: 0 }
    }
}

/// The shading constants, mirrored by `ShadeUniform` in `shaders/shade.wgsl`
/// (size and offsets checked by `crates/gpu/tests/bindings_reflection.rs`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct ShadeUniform {
    /// Background colour, linear RGB.
    pub background: [f32; 3],
    /// Pixels to shade.
    pub pixels: u32,
    /// Entries of the albedo table (materials past it get 0.8 grey).
    pub materials: u32,
    /// Padding.
    pub _pad: [u32; 3],
}
const _: () = assert!(std::mem::size_of::<ShadeUniform>() == 32);

/// `compact_hits.wgsl:flags`.
pub const COMPACT_FLAGS: KernelDecl = KernelDecl {
    file: "compact_hits.wgsl",
    entry: "flags",
    bindings: &[uniform(0, "range"), read(1, "hits"), read_write(2, "words")],
};

/// `compact_hits.wgsl:scatter` (`words` holds the offsets).
pub const COMPACT_SCATTER: KernelDecl = KernelDecl {
    file: "compact_hits.wgsl",
    entry: "scatter",
    bindings: &[
        uniform(0, "range"),
        read(1, "hits"),
        read_write(2, "words"),
        read_write(3, "hit_pixels"),
        read_write(4, "hit_of_pixel"),
    ],
};

/// `hit_points.wgsl:main`.
pub const HIT_POINTS: KernelDecl = KernelDecl {
    file: "hit_points.wgsl",
    entry: "main",
    bindings: &[
        uniform(0, "range"),
        read(1, "surface"),
        read(2, "primary_hits"),
        read(3, "primary_rays"),
        read(4, "hit_pixels"),
        read_write(5, "points"),
    ],
};

/// The bindings of both `ao_ray_gen.wgsl` entries.
const AO_RAY_GEN_BINDINGS: &[crate::bindings::Binding] =
    &[uniform(0, "params"), uniform(1, "range"), read(2, "halton"), read(3, "points"), read_write(4, "rays")];

/// `ao_ray_gen.wgsl:slot_major`.
pub const AO_RAY_GEN_SLOTS: KernelDecl =
    KernelDecl { file: "ao_ray_gen.wgsl", entry: "slot_major", bindings: AO_RAY_GEN_BINDINGS };

/// `ao_ray_gen.wgsl:k_major`.
pub const AO_RAY_GEN_K_MAJOR: KernelDecl =
    KernelDecl { file: "ao_ray_gen.wgsl", entry: "k_major", bindings: AO_RAY_GEN_BINDINGS };

/// `gather_rays.wgsl:main`.
pub const GATHER_RAYS: KernelDecl = KernelDecl {
    file: "gather_rays.wgsl",
    entry: "main",
    bindings: &[
        uniform(0, "params"),
        uniform(1, "range"),
        read(2, "halton"),
        read(3, "points"),
        read(4, "perm"),
        read_write(5, "rays"),
    ],
};

/// `ao_accumulate.wgsl:main`.
pub const AO_ACCUMULATE: KernelDecl = KernelDecl {
    file: "ao_accumulate.wgsl",
    entry: "main",
    bindings: &[
        uniform(0, "range"),
        read(1, "rays"),
        read(2, "occluded"),
        read_write(3, "visible"),
        read_write(4, "counters"),
    ],
};

/// `shade.wgsl:main`.
pub const SHADE: KernelDecl = KernelDecl {
    file: "shade.wgsl",
    entry: "main",
    bindings: &[
        uniform(0, "params"),
        uniform(1, "shade_params"),
        read(2, "albedo"),
        read(3, "points"),
        read(4, "visible"),
        read(5, "hit_of_pixel"),
        read_write(6, "ao_image"),
        read_write(7, "rgb"),
    ],
};

/// The kernels of this module.
pub const KERNELS: &[&KernelDecl] = &[
    &COMPACT_FLAGS,
    &COMPACT_SCATTER,
    &HIT_POINTS,
    &AO_RAY_GEN_SLOTS,
    &AO_RAY_GEN_K_MAJOR,
    &GATHER_RAYS,
    &AO_ACCUMULATE,
    &SHADE,
];

/// `compact_hits.wgsl`: head flags, then (after an exclusive scan of the
/// flags, `passes::scan::ExclusiveScan`) the scatter into the list of hit
/// pixels in pixel order and the per-pixel hit map (`u32::MAX` for
/// background). CPU twin: [`rayorder_core::passes::compact_hits`].
pub struct CompactHits {
    flags: Kernel,
    scatter: Kernel,
}

impl CompactHits {
    /// Compiles both entries.
    pub fn new(ctx: &GpuContext) -> Result<Self, GpuError> {
        Ok(CompactHits { flags: Kernel::new(ctx, &COMPACT_FLAGS)?, scatter: Kernel::new(ctx, &COMPACT_SCATTER)? })
    }

    /// Records `flags[p] = hits[p] is a hit` for `p < pixels`.
    pub fn record_flags(
        &self,
        ctx: &GpuContext,
        timer: &mut PassTimer<'_>,
        hits: &wgpu::Buffer,
        flags: &wgpu::Buffer,
        pixels: u32,
    ) {
        let range = RangeUniform::new(0, pixels);
        let args = [("range", Arg::uniform(&range)), ("hits", hits.into()), ("words", flags.into())];
        defer(ctx, self.flags.record(ctx, timer, "compact_hits_flags", pixels as u64, WORKGROUP, &args));
    }

    /// Records the scatter: `offsets` is the exclusive scan of the flags.
    #[allow(clippy::too_many_arguments)]
    pub fn record_scatter(
        &self,
        ctx: &GpuContext,
        timer: &mut PassTimer<'_>,
        hits: &wgpu::Buffer,
        offsets: &wgpu::Buffer,
        hit_pixels: &wgpu::Buffer,
        hit_of_pixel: &wgpu::Buffer,
        pixels: u32,
    ) {
        let range = RangeUniform::new(0, pixels);
        let args = [
            ("range", Arg::uniform(&range)),
            ("hits", hits.into()),
            ("words", offsets.into()),
            ("hit_pixels", hit_pixels.into()),
            ("hit_of_pixel", hit_of_pixel.into()),
        ];
        defer(ctx, self.scatter.record(ctx, timer, "compact_hits_scatter", pixels as u64, WORKGROUP, &args));
    }
}

/// `hit_points.wgsl`: the frame of every hit pixel (spec section 3). CPU
/// twin: [`rayorder_core::passes::hit_points`].
pub struct HitPoints {
    kernel: Kernel,
}

impl HitPoints {
    /// Compiles the pass.
    pub fn new(ctx: &GpuContext) -> Result<Self, GpuError> {
        Ok(HitPoints { kernel: Kernel::new(ctx, &HIT_POINTS)? })
    }

    /// Records `points[i]` for `i < hit_count` (`SurfaceTriangle`s in scene
    /// order, `PrimaryHit`s and primary `AoRay`s per pixel, the hit pixel list).
    #[allow(clippy::too_many_arguments)]
    pub fn record(
        &self,
        ctx: &GpuContext,
        timer: &mut PassTimer<'_>,
        surface: &wgpu::Buffer,
        primary_hits: &wgpu::Buffer,
        primary_rays: &wgpu::Buffer,
        hit_pixels: &wgpu::Buffer,
        points: &wgpu::Buffer,
        hit_count: u32,
    ) {
        let range = RangeUniform::new(0, hit_count);
        let args = [
            ("range", Arg::uniform(&range)),
            ("surface", surface.into()),
            ("primary_hits", primary_hits.into()),
            ("primary_rays", primary_rays.into()),
            ("hit_pixels", hit_pixels.into()),
            ("points", points.into()),
        ];
        defer(ctx, self.kernel.record(ctx, timer, "hit_points", hit_count as u64, WORKGROUP, &args));
    }
}

/// `ao_ray_gen.wgsl`: AO rays of one batch (spec section 4). CPU twins:
/// [`rayorder_core::passes::ao_ray_gen_slots`] (slot-major) and
/// [`rayorder_core::passes::ao_ray_gen_k_major`].
pub struct AoRayGen {
    slot_major: Kernel,
    k_major: Kernel,
}

impl AoRayGen {
    /// Compiles both entries.
    pub fn new(ctx: &GpuContext) -> Result<Self, GpuError> {
        Ok(AoRayGen {
            slot_major: Kernel::new(ctx, &AO_RAY_GEN_SLOTS)?,
            k_major: Kernel::new(ctx, &AO_RAY_GEN_K_MAJOR)?,
        })
    }

    /// Records `rays[i]` = the ray of slot `first + i` (`h * N + k`),
    /// `i < count`. `halton` holds `N` `[f32; 2]` points
    /// (`rayorder_core::sampling::halton_table`), `points` the `HitPoint`s.
    #[allow(clippy::too_many_arguments)]
    pub fn record_slots(
        &self,
        ctx: &GpuContext,
        timer: &mut PassTimer<'_>,
        params: &AoParams,
        halton: &wgpu::Buffer,
        points: &wgpu::Buffer,
        rays: &wgpu::Buffer,
        first: u32,
        count: u32,
    ) {
        let range = RangeUniform::new(first, count);
        let args = ray_gen_args(params, &range, halton, points, rays);
        defer(ctx, self.slot_major.record(ctx, timer, "ao_ray_gen", count as u64, WORKGROUP, &args));
    }

    /// Records the rays of samples `k0..k0 + k_count` of every hit point,
    /// `rays[k_local * hit_count + h]` (`params.hit_count` hits).
    #[allow(clippy::too_many_arguments)]
    pub fn record_k_major(
        &self,
        ctx: &GpuContext,
        timer: &mut PassTimer<'_>,
        params: &AoParams,
        halton: &wgpu::Buffer,
        points: &wgpu::Buffer,
        rays: &wgpu::Buffer,
        k0: u32,
        k_count: u32,
    ) {
        let range = RangeUniform::new(k0, k_count);
        let args = ray_gen_args(params, &range, halton, points, rays);
        let items = k_count as u64 * params.hit_count as u64;
        defer(ctx, self.k_major.record(ctx, timer, "ao_ray_gen", items, WORKGROUP, &args));
    }
}

/// The bindings of both `ao_ray_gen` entries by name.
fn ray_gen_args<'a>(
    params: &'a AoParams,
    range: &'a RangeUniform,
    halton: &'a wgpu::Buffer,
    points: &'a wgpu::Buffer,
    rays: &'a wgpu::Buffer,
) -> [(&'static str, Arg<'a>); 5] {
    [
        ("params", Arg::uniform(params)),
        ("range", Arg::uniform(range)),
        ("halton", halton.into()),
        ("points", points.into()),
        ("rays", rays.into()),
    ]
}

/// `gather_rays.wgsl`: one trace batch of a sorted order, regenerated from
/// the hit points (see the module docs). CPU twin:
/// [`rayorder_core::passes::gather_rays`].
pub struct GatherRays {
    kernel: Kernel,
}

impl GatherRays {
    /// Compiles the pass.
    pub fn new(ctx: &GpuContext) -> Result<Self, GpuError> {
        Ok(GatherRays { kernel: Kernel::new(ctx, &GATHER_RAYS)? })
    }

    /// Records `rays[i]` = the ray of slot `perm[first + i]`, `i < count`.
    #[allow(clippy::too_many_arguments)]
    pub fn record(
        &self,
        ctx: &GpuContext,
        timer: &mut PassTimer<'_>,
        params: &AoParams,
        halton: &wgpu::Buffer,
        points: &wgpu::Buffer,
        perm: &wgpu::Buffer,
        rays: &wgpu::Buffer,
        first: u32,
        count: u32,
    ) {
        let range = RangeUniform::new(first, count);
        let args = [
            ("params", Arg::uniform(params)),
            ("range", Arg::uniform(&range)),
            ("halton", halton.into()),
            ("points", points.into()),
            ("perm", perm.into()),
            ("rays", rays.into()),
        ];
        defer(ctx, self.kernel.record(ctx, timer, "gather_rays", count as u64, WORKGROUP, &args));
    }
}

/// `ao_accumulate.wgsl`: `visible[ray.hit] += 1` for each unoccluded ray of
/// a traced batch, and the batch's cast rays (`t_max > 0`) added to
/// `counters[0]`. CPU twin: [`rayorder_core::passes::ao_accumulate`]
/// (which clears `visible` first; here [`AoAccumulate::clear`] does, once
/// per frame).
pub struct AoAccumulate {
    kernel: Kernel,
}

impl AoAccumulate {
    /// Compiles the pass.
    pub fn new(ctx: &GpuContext) -> Result<Self, GpuError> {
        Ok(AoAccumulate { kernel: Kernel::new(ctx, &AO_ACCUMULATE)? })
    }

    /// Records the clearing of the counts and counters to 0.
    pub fn clear(&self, timer: &mut PassTimer<'_>, visible: &wgpu::Buffer, counters: &wgpu::Buffer) {
        let encoder = timer.encoder();
        encoder.clear_buffer(visible, 0, None);
        encoder.clear_buffer(counters, 0, None);
    }

    /// Records the accumulation of `count` traced rays and their flags.
    #[allow(clippy::too_many_arguments)]
    pub fn record(
        &self,
        ctx: &GpuContext,
        timer: &mut PassTimer<'_>,
        rays: &wgpu::Buffer,
        occluded: &wgpu::Buffer,
        visible: &wgpu::Buffer,
        counters: &wgpu::Buffer,
        count: u32,
    ) {
        let range = RangeUniform::new(0, count);
        let args = [
            ("range", Arg::uniform(&range)),
            ("rays", rays.into()),
            ("occluded", occluded.into()),
            ("visible", visible.into()),
            ("counters", counters.into()),
        ];
        defer(ctx, self.kernel.record(ctx, timer, "ao_accumulate", count as u64, WORKGROUP, &args));
    }
}

/// `shade.wgsl`: the AO image and the linear RGB image (spec sections 4,
/// 5). CPU twin: [`rayorder_core::passes::shade`]. The 8-bit sRGB encoding
/// stays on the host ([`rayorder_core::passes::encode_rgb8`]).
pub struct Shade {
    kernel: Kernel,
}

/// The per-frame inputs of [`Shade::record`] that are not buffers.
#[derive(Clone, Copy, Debug)]
pub struct ShadeInputs {
    /// Samples, radius, scramble, hit count.
    pub params: AoParams,
    /// Background colour, linear RGB.
    pub background: [f32; 3],
    /// Entries of the albedo buffer.
    pub materials: u32,
    /// Pixels to shade.
    pub pixels: u32,
}

impl Shade {
    /// Compiles the pass.
    pub fn new(ctx: &GpuContext) -> Result<Self, GpuError> {
        Ok(Shade { kernel: Kernel::new(ctx, &SHADE)? })
    }

    /// Records the pass. `albedo` holds `[f32; 4]` per material (RGB, then
    /// padding); `ao` one f32 and `rgb` three f32 per pixel.
    #[allow(clippy::too_many_arguments)]
    pub fn record(
        &self,
        ctx: &GpuContext,
        timer: &mut PassTimer<'_>,
        inputs: &ShadeInputs,
        albedo: &wgpu::Buffer,
        points: &wgpu::Buffer,
        visible: &wgpu::Buffer,
        hit_of_pixel: &wgpu::Buffer,
        ao: &wgpu::Buffer,
        rgb: &wgpu::Buffer,
    ) {
        let s = ShadeUniform {
            background: inputs.background,
            pixels: inputs.pixels,
            materials: inputs.materials,
            _pad: [0; 3],
        };
        let args = [
            ("params", Arg::uniform(&inputs.params)),
            ("shade_params", Arg::uniform(&s)),
            ("albedo", albedo.into()),
            ("points", points.into()),
            ("visible", visible.into()),
            ("hit_of_pixel", hit_of_pixel.into()),
            ("ao_image", ao.into()),
            ("rgb", rgb.into()),
        ];
        defer(ctx, self.kernel.record(ctx, timer, "shade", inputs.pixels as u64, WORKGROUP, &args));
    }
}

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
//! batches of at most one storage binding's worth of rays. The sorted
//! orders make no ray records: the trace (`any_hit.wgsl:sorted`) makes the
//! ray of each sorted slot from the hit points and the Halton table, and
//! `ao_accumulate`'s `sorted` entry reads the trace's codes through the
//! permutation (a 1024 x 1024 x 16 frame's ray records are 537 MB, past
//! lavapipe's 128 MiB binding). `gather_rays` regenerates sorted rays as
//! records, for tests and tools that inspect them.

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
    /// Padding, always 0 ([`RangeUniform::new`]): `any_hit.wgsl:sorted`
    /// XORs the ray with it to keep the driver from fusing the ray's
    /// arithmetic into the traversal's.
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

/// `ao_accumulate.wgsl:sorted` (after `any_hit.wgsl:sorted`: no ray records).
pub const AO_ACCUMULATE_SORTED: KernelDecl = KernelDecl {
    file: "ao_accumulate.wgsl",
    entry: "sorted",
    bindings: &[
        uniform(0, "range"),
        read(2, "occluded"),
        read_write(3, "visible"),
        read_write(4, "counters"),
        uniform(5, "ao"),
        read(6, "perm"),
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
    &AO_ACCUMULATE_SORTED,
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

/// The buffers of `compact_hits` (entry `flags`), by binding name.
pub struct CompactHitsFlags<'a> {
    /// `hits`: the [`rayorder_core::layout::PrimaryHit`] of every pixel.
    pub hits: &'a wgpu::Buffer,
    /// `words`: one `u32` flag per pixel (1 = hit).
    pub flags: &'a wgpu::Buffer,
}

/// The buffers of `compact_hits` (entry `scatter`), by binding name.
pub struct CompactHitsScatter<'a> {
    /// `hits`: the [`rayorder_core::layout::PrimaryHit`] of every pixel.
    pub hits: &'a wgpu::Buffer,
    /// `words`: the exclusive scan of the flags.
    pub offsets: &'a wgpu::Buffer,
    /// `hit_pixels`: the hit pixels in pixel order.
    pub hit_pixels: &'a wgpu::Buffer,
    /// `hit_of_pixel`: the hit index of every pixel (`u32::MAX`: background).
    pub hit_of_pixel: &'a wgpu::Buffer,
}

impl CompactHits {
    /// Compiles both entries.
    pub fn new(ctx: &GpuContext) -> Result<Self, GpuError> {
        Ok(CompactHits { flags: Kernel::new(ctx, &COMPACT_FLAGS)?, scatter: Kernel::new(ctx, &COMPACT_SCATTER)? })
    }

    /// Records `flags[p] = hits[p] is a hit` for `p < pixels`.
    pub fn record_flags(&self, ctx: &GpuContext, timer: &mut PassTimer<'_>, b: CompactHitsFlags<'_>, pixels: u32) {
        let CompactHitsFlags { hits, flags } = b;
        let range = RangeUniform::new(0, pixels);
        let args = [("range", Arg::uniform(&range)), ("hits", hits.into()), ("words", flags.into())];
        defer(ctx, self.flags.record(ctx, timer, "compact_hits_flags", pixels as u64, WORKGROUP, &args));
    }

    /// Records the scatter: `offsets` is the exclusive scan of the flags.
    pub fn record_scatter(&self, ctx: &GpuContext, timer: &mut PassTimer<'_>, b: CompactHitsScatter<'_>, pixels: u32) {
        let CompactHitsScatter { hits, offsets, hit_pixels, hit_of_pixel } = b;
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

/// The buffers of `hit_points`, by binding name.
pub struct HitPointsBuffers<'a> {
    /// `surface`: the `SurfaceTriangle`s in scene order.
    pub surface: &'a wgpu::Buffer,
    /// `primary_hits`: the `PrimaryHit` of every pixel.
    pub primary_hits: &'a wgpu::Buffer,
    /// `primary_rays`: the primary `AoRay` of every pixel.
    pub primary_rays: &'a wgpu::Buffer,
    /// `hit_pixels`: the hit pixel list.
    pub hit_pixels: &'a wgpu::Buffer,
    /// `points`: the `HitPoint`s written.
    pub points: &'a wgpu::Buffer,
}

impl HitPoints {
    /// Compiles the pass.
    pub fn new(ctx: &GpuContext) -> Result<Self, GpuError> {
        Ok(HitPoints { kernel: Kernel::new(ctx, &HIT_POINTS)? })
    }

    /// Records `points[i]` for `i < hit_count` (`SurfaceTriangle`s in scene
    /// order, `PrimaryHit`s and primary `AoRay`s per pixel, the hit pixel list).
    pub fn record(&self, ctx: &GpuContext, timer: &mut PassTimer<'_>, b: HitPointsBuffers<'_>, hit_count: u32) {
        let HitPointsBuffers { surface, primary_hits, primary_rays, hit_pixels, points } = b;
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

/// The buffers of both `ao_ray_gen` entries (`slots`, `k_major`), by
/// binding name.
pub struct AoRayGenBuffers<'a> {
    /// `halton`: `N` `[f32; 2]` points.
    pub halton: &'a wgpu::Buffer,
    /// `points`: the `HitPoint`s.
    pub points: &'a wgpu::Buffer,
    /// `rays`: the `AoRay`s written.
    pub rays: &'a wgpu::Buffer,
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
    pub fn record_slots(
        &self,
        ctx: &GpuContext,
        timer: &mut PassTimer<'_>,
        params: &AoParams,
        b: AoRayGenBuffers<'_>,
        first: u32,
        count: u32,
    ) {
        let range = RangeUniform::new(first, count);
        let args = ray_gen_args(params, &range, b);
        defer(ctx, self.slot_major.record(ctx, timer, "ao_ray_gen", count as u64, WORKGROUP, &args));
    }

    /// Records the rays of samples `k0..k0 + k_count` of every hit point,
    /// `rays[k_local * hit_count + h]` (`params.hit_count` hits).
    pub fn record_k_major(
        &self,
        ctx: &GpuContext,
        timer: &mut PassTimer<'_>,
        params: &AoParams,
        b: AoRayGenBuffers<'_>,
        k0: u32,
        k_count: u32,
    ) {
        let range = RangeUniform::new(k0, k_count);
        let args = ray_gen_args(params, &range, b);
        let items = k_count as u64 * params.hit_count as u64;
        defer(ctx, self.k_major.record(ctx, timer, "ao_ray_gen", items, WORKGROUP, &args));
    }
}

/// The bindings of both `ao_ray_gen` entries by name.
fn ray_gen_args<'a>(
    params: &'a AoParams,
    range: &'a RangeUniform,
    b: AoRayGenBuffers<'a>,
) -> [(&'static str, Arg<'a>); 5] {
    let AoRayGenBuffers { halton, points, rays } = b;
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

/// The buffers of `gather_rays`, by binding name.
pub struct GatherRaysBuffers<'a> {
    /// `halton`: `N` `[f32; 2]` points.
    pub halton: &'a wgpu::Buffer,
    /// `points`: the `HitPoint`s.
    pub points: &'a wgpu::Buffer,
    /// `perm`: the sorted slot order.
    pub perm: &'a wgpu::Buffer,
    /// `rays`: the batch's `AoRay`s written.
    pub rays: &'a wgpu::Buffer,
}

impl GatherRays {
    /// Compiles the pass.
    pub fn new(ctx: &GpuContext) -> Result<Self, GpuError> {
        Ok(GatherRays { kernel: Kernel::new(ctx, &GATHER_RAYS)? })
    }

    /// Records `rays[i]` = the ray of slot `perm[first + i]`, `i < count`.
    pub fn record(
        &self,
        ctx: &GpuContext,
        timer: &mut PassTimer<'_>,
        params: &AoParams,
        b: GatherRaysBuffers<'_>,
        first: u32,
        count: u32,
    ) {
        let GatherRaysBuffers { halton, points, perm, rays } = b;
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
    sorted: Kernel,
}

/// The buffers of `ao_accumulate` (entry `sorted`), by binding name.
pub struct AoAccumulateSorted<'a> {
    /// `occluded`: the codes `any_hit.wgsl:sorted` wrote (bit 0 occluded,
    /// bit 1 cast), one per position of the batch.
    pub occluded: &'a wgpu::Buffer,
    /// `visible`: the unoccluded count of every hit point.
    pub visible: &'a wgpu::Buffer,
    /// `counters`: `counters[0]` counts the cast rays.
    pub counters: &'a wgpu::Buffer,
    /// `perm`: the frame's permutation (position to slot).
    pub perm: &'a wgpu::Buffer,
}

/// The buffers of `ao_accumulate`, by binding name.
pub struct AoAccumulateBuffers<'a> {
    /// `rays`: the batch's traced `AoRay`s.
    pub rays: &'a wgpu::Buffer,
    /// `occluded`: their `u32` flags (1 = occluded).
    pub occluded: &'a wgpu::Buffer,
    /// `visible`: the unoccluded count of every hit point.
    pub visible: &'a wgpu::Buffer,
    /// `counters`: `counters[0]` counts the cast rays.
    pub counters: &'a wgpu::Buffer,
}

impl AoAccumulate {
    /// Compiles the pass.
    pub fn new(ctx: &GpuContext) -> Result<Self, GpuError> {
        Ok(AoAccumulate { kernel: Kernel::new(ctx, &AO_ACCUMULATE)?, sorted: Kernel::new(ctx, &AO_ACCUMULATE_SORTED)? })
    }

    /// Records the clearing of the counts and counters to 0.
    pub fn clear(&self, timer: &mut PassTimer<'_>, visible: &wgpu::Buffer, counters: &wgpu::Buffer) {
        let encoder = timer.encoder();
        encoder.clear_buffer(visible, 0, None);
        encoder.clear_buffer(counters, 0, None);
    }

    /// Records the accumulation of `count` traced rays and their flags.
    pub fn record(&self, ctx: &GpuContext, timer: &mut PassTimer<'_>, b: AoAccumulateBuffers<'_>, count: u32) {
        let AoAccumulateBuffers { rays, occluded, visible, counters } = b;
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

    /// Records entry `sorted` (timer label `ao_accumulate`) for positions
    /// `first .. first + count` of a sorted frame: position `first + i` is
    /// slot `perm[first + i]` of hit `slot / N`, `occluded[i]` its code.
    /// CPU twin: [`rayorder_core::passes::ao_accumulate_sorted`].
    pub fn record_sorted(
        &self,
        ctx: &GpuContext,
        timer: &mut PassTimer<'_>,
        params: &AoParams,
        b: AoAccumulateSorted<'_>,
        first: u32,
        count: u32,
    ) {
        let AoAccumulateSorted { occluded, visible, counters, perm } = b;
        let range = RangeUniform::new(first, count);
        let args = [
            ("range", Arg::uniform(&range)),
            ("occluded", occluded.into()),
            ("visible", visible.into()),
            ("counters", counters.into()),
            ("ao", Arg::uniform(params)),
            ("perm", perm.into()),
        ];
        defer(ctx, self.sorted.record(ctx, timer, "ao_accumulate", count as u64, WORKGROUP, &args));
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

/// The buffers of `shade`, by binding name.
pub struct ShadeBuffers<'a> {
    /// `albedo`: `[f32; 4]` per material (RGB, then padding).
    pub albedo: &'a wgpu::Buffer,
    /// `points`: the `HitPoint`s.
    pub points: &'a wgpu::Buffer,
    /// `visible`: the unoccluded count of every hit point.
    pub visible: &'a wgpu::Buffer,
    /// `hit_of_pixel`: the hit index of every pixel (`u32::MAX`: background).
    pub hit_of_pixel: &'a wgpu::Buffer,
    /// `ao_image`: one f32 per pixel, written.
    pub ao_image: &'a wgpu::Buffer,
    /// `rgb`: three f32 per pixel, written.
    pub rgb: &'a wgpu::Buffer,
}

impl Shade {
    /// Compiles the pass.
    pub fn new(ctx: &GpuContext) -> Result<Self, GpuError> {
        Ok(Shade { kernel: Kernel::new(ctx, &SHADE)? })
    }

    /// Records the pass. `albedo` holds `[f32; 4]` per material (RGB, then
    /// padding); `ao` one f32 and `rgb` three f32 per pixel.
    pub fn record(&self, ctx: &GpuContext, timer: &mut PassTimer<'_>, inputs: &ShadeInputs, b: ShadeBuffers<'_>) {
        let ShadeBuffers { albedo, points, visible, hit_of_pixel, ao_image, rgb } = b;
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
            ("ao_image", ao_image.into()),
            ("rgb", rgb.into()),
        ];
        defer(ctx, self.kernel.record(ctx, timer, "shade", inputs.pixels as u64, WORKGROUP, &args));
    }
}

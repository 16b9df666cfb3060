//! The trace passes: `closest_hit` for primary rays (spec section 2) and
//! `any_hit` for AO rays (spec section 4), over either BVH layout of
//! [`rayorder_core::bvh`] ([`BvhLayout`]: the compressed wide BVH, the
//! default, or the binary one) uploaded as a [`GpuBvh`]. Each pass is
//! compiled for one layout: its WGSL requires `shared/trace.wgsl` and
//! `shared/bvh.wgsl`, and the wide variant swaps the latter for
//! `shared/cwbvh.wgsl` ([`layout_swaps`]). CPU twins:
//! [`rayorder_core::passes::closest_hit`] and
//! [`rayorder_core::passes::any_hit`]; the WGSL follows the layout's
//! traversal (`rayorder_core::bvh::traverse` or `traverse_cwbvh`) step for
//! step, so results agree bit for bit except where the driver contracts a
//! multiply-add differently (spec section 5a).
//!
//! Bindings: [`KERNELS`] (the BVH's `bvh_nodes` and `bvh_tris` at 0 and 1,
//! declared by `shaders/shared/bvh.wgsl`, then `params`, `rays` and the
//! outputs).
//!
//! # Performance on lavapipe (Mesa 22.3, measured with `examples/trace_speed.rs`)
//! llvmpipe runs 8 lanes per SIMD group and turns each storage load whose
//! address differs per lane into a loop over the lanes with a bounds check
//! per dword (its own robust buffer access), so node and triangle loads
//! dominate: the shaders read a node as 4 vec4 rows and a triangle as 3.
//! Measured and rejected: a shader module without wgpu's runtime checks
//! (`create_shader_module_trusted`: no gain, the driver's checks remain,
//! so no `unsafe` here); traversal stacks of 24, 32 and 64 entries (no
//! difference); fetching the BVH from `rgba32uint` textures (slower).

use crate::bindings::{read, read_write, uniform, KernelDecl};
use crate::context::{GpuContext, GpuError};
use crate::kernel::{storage_init, Arg, Kernel, PassTimer, MAX_GROUPS_PER_DIM};
use crate::passes::frame::RangeUniform;
use bytemuck::{Pod, Zeroable};
use rayorder_core::bvh::{CWBVH_STACK_SIZE, STACK_SIZE};
use rayorder_core::layout::{AoParams, AoRay, PrimaryHit};
use rayorder_core::settings::{BvhLayout, Intersector};

/// The shared-file swaps that compile a trace pass for `layout`: the
/// passes require `shared/bvh.wgsl` (the binary layout); the wide layout
/// replaces it with `shared/cwbvh.wgsl`, which declares the same node
/// binding and the same `bvh_traverse`.
pub fn layout_swaps(layout: BvhLayout) -> &'static [(&'static str, &'static str)] {
    match layout {
        BvhLayout::Bvh2 => &[],
        BvhLayout::Cwbvh => &[("shared/bvh.wgsl", "shared/cwbvh.wgsl")],
    }
}

/// The uniform of the trace passes, mirrored by `TraceParams` in
/// `shaders/shared/trace.wgsl` (size and offsets checked by
/// `crates/gpu/tests/bindings_reflection.rs`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Pod, Zeroable)]
pub struct TraceParams {
    /// Rays of a 1-D dispatch (`closest_hit`, `any_hit:linear`).
    pub count: u32,
    /// Image width (`grid_3d`).
    pub width: u32,
    /// Image height (`grid_3d`).
    pub height: u32,
    /// Hit pixels of the frame (`grid_3d`): the batch's slot stride per sample.
    pub hit_count: u32,
    /// First sample of the batch (`grid_3d`).
    pub k0: u32,
    /// Samples in the batch (`grid_3d`).
    pub k_count: u32,
    /// The triangle test: [`Intersector::shader_id`] (0, the default, is
    /// watertight). A uniform rather than a pipeline-overridable constant:
    /// one compiled pipeline per entry point serves both tests, so a frame
    /// can pick either without compiling or warming up a second set, and
    /// the branch is the same for every invocation of a dispatch (it never
    /// diverges).
    pub intersector: u32,
    /// Padding.
    pub _pad1: u32,
}
const _: () = assert!(std::mem::size_of::<TraceParams>() == 32);

/// The bindings every trace entry point starts with (`shared/bvh.wgsl`'s
/// BVH buffers, the uniform and the rays).
macro_rules! trace_bindings {
    ($($extra:expr),*) => {
        &[read(0, "bvh_nodes"), read(1, "bvh_tris"), uniform(2, "params"), read(3, "rays"), $($extra),*]
    };
}

/// `closest_hit.wgsl:main`.
pub const CLOSEST_HIT: KernelDecl =
    KernelDecl { file: "closest_hit.wgsl", entry: "main", bindings: trace_bindings!(read_write(4, "hits")) };

/// `any_hit.wgsl:linear`.
pub const ANY_HIT_LINEAR: KernelDecl =
    KernelDecl { file: "any_hit.wgsl", entry: "linear", bindings: trace_bindings!(read_write(4, "occluded")) };

/// `any_hit.wgsl:linear_counted`.
pub const ANY_HIT_LINEAR_COUNTED: KernelDecl = KernelDecl {
    file: "any_hit.wgsl",
    entry: "linear_counted",
    bindings: trace_bindings!(read_write(4, "occluded"), read_write(5, "node_visits")),
};

/// `any_hit.wgsl:grid_3d`.
pub const ANY_HIT_GRID_3D: KernelDecl = KernelDecl {
    file: "any_hit.wgsl",
    entry: "grid_3d",
    bindings: trace_bindings!(read_write(4, "occluded"), read(5, "hit_of_pixel")),
};

/// `any_hit.wgsl:sorted`: a dynamic order's trace, reading its rays
/// through the permutation (no `rays` binding).
pub const ANY_HIT_SORTED: KernelDecl = KernelDecl {
    file: "any_hit.wgsl",
    entry: "sorted",
    bindings: &[
        read(0, "bvh_nodes"),
        read(1, "bvh_tris"),
        uniform(2, "params"),
        read_write(4, "occluded"),
        uniform(6, "ao"),
        uniform(7, "range"),
        read(8, "halton"),
        read(9, "points"),
        read(10, "perm"),
    ],
};

/// The kernels of this module.
pub const KERNELS: &[&KernelDecl] =
    &[&CLOSEST_HIT, &ANY_HIT_LINEAR, &ANY_HIT_LINEAR_COUNTED, &ANY_HIT_GRID_3D, &ANY_HIT_SORTED];

/// A BVH on the device: the node and triangle buffers of the trace passes
/// (bindings 0 and 1), uploaded from a [`rayorder_accel::SceneBvh`] of
/// either layout, which its builder has validated (indices in range, a
/// tree, at most [`STACK_SIZE`] (BVH2) or [`CWBVH_STACK_SIZE`] deep, which the shaders' fixed stack relies
/// on). Trace it with passes compiled for the same [`BvhLayout`].
pub struct GpuBvh {
    nodes: wgpu::Buffer,
    triangles: wgpu::Buffer,
    node_count: usize,
    triangle_count: usize,
    max_depth: u32,
    layout: BvhLayout,
}

impl GpuBvh {
    /// Uploads `bvh`. Fails with [`GpuError::Limits`], before allocating,
    /// when the node or the triangle buffer is larger than the device's
    /// largest storage binding.
    pub fn upload(ctx: &GpuContext, bvh: &rayorder_accel::SceneBvh) -> Result<GpuBvh, GpuError> {
        let max = ctx.max_binding_bytes();
        let view = bvh.view();
        let check = |what: &str, count: usize, bytes: usize| {
            let bytes = bytes as u64;
            if bytes > max {
                Err(GpuError::Limits(format!(
                    "the {} BVH's {what} buffer is {bytes} bytes ({count} records), more than the device's largest \
                     storage binding of {max} bytes",
                    bvh.layout()
                )))
            } else {
                Ok(())
            }
        };
        let triangles = view.triangles();
        check("node", view.node_count(), view.node_bytes().len())?;
        check("triangle", triangles.len(), std::mem::size_of_val(triangles))?;
        let depth = bvh.stats().max_depth;
        let limit = match bvh.layout() {
            BvhLayout::Bvh2 => STACK_SIZE,
            BvhLayout::Cwbvh => CWBVH_STACK_SIZE,
        };
        if depth as usize > limit {
            // Unreachable for a built BVH (validated); kept so the shaders' stack bound is checked here too.
            return Err(GpuError::Limits(format!("the BVH is {depth} deep, more than the trace stack of {limit}")));
        }
        Ok(GpuBvh {
            nodes: storage_init(ctx, "bvh nodes", view.node_bytes()),
            triangles: storage_init(ctx, "bvh triangles", triangles),
            node_count: view.node_count(),
            triangle_count: triangles.len(),
            max_depth: depth,
            layout: bvh.layout(),
        })
    }

    /// The node buffer (binding 0).
    pub fn nodes(&self) -> &wgpu::Buffer {
        &self.nodes
    }

    /// The triangle buffer (`BvhTriangle`s in leaf order; binding 1).
    pub fn triangles(&self) -> &wgpu::Buffer {
        &self.triangles
    }

    /// Number of nodes.
    pub fn node_count(&self) -> usize {
        self.node_count
    }

    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.triangle_count
    }

    /// Depth of the deepest node (root = 1).
    pub fn max_depth(&self) -> u32 {
        self.max_depth
    }

    /// The layout of the buffers.
    pub fn layout(&self) -> BvhLayout {
        self.layout
    }
}

/// Checks that `buffer` holds `count` records of `size` bytes.
fn check_len(what: &str, buffer: &wgpu::Buffer, count: u64, size: usize) -> Result<(), GpuError> {
    let need = count * size as u64;
    if buffer.size() < need {
        return Err(GpuError::Limits(format!(
            "{what} buffer of {} bytes is too small for {count} records of {size} B ({need} bytes)",
            buffer.size()
        )));
    }
    Ok(())
}

/// The `static-3d` grid of one [`AnyHit::record_grid_3d`] batch.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Grid3d {
    /// Image width.
    pub width: u32,
    /// Image height.
    pub height: u32,
    /// Hit pixels of the frame (the batch's slot stride per sample).
    pub hit_count: u32,
    /// First sample of the batch.
    pub k0: u32,
    /// Samples in the batch.
    pub k_count: u32,
}

/// The buffers of `closest_hit`, by binding name.
pub struct ClosestHitBuffers<'a> {
    /// `bvh_nodes`: a [`GpuBvh`]'s nodes.
    pub bvh_nodes: &'a wgpu::Buffer,
    /// `bvh_tris`: a [`GpuBvh`]'s triangles.
    pub bvh_tris: &'a wgpu::Buffer,
    /// `rays`: the [`AoRay`]s to trace.
    pub rays: &'a wgpu::Buffer,
    /// `hits`: the [`PrimaryHit`]s written.
    pub hits: &'a wgpu::Buffer,
}

/// The compiled `closest_hit` pass (`shaders/closest_hit.wgsl`).
pub struct ClosestHit {
    kernel: Kernel,
    layout: BvhLayout,
}

impl ClosestHit {
    /// Work-group size of `closest_hit.wgsl`.
    pub const WORKGROUP: u32 = 128;

    /// Compiles the pass for BVHs of `layout`.
    pub fn new(ctx: &GpuContext, layout: BvhLayout) -> Result<Self, GpuError> {
        Ok(ClosestHit { kernel: Kernel::with_swaps(ctx, &CLOSEST_HIT, &[], layout_swaps(layout))?, layout })
    }

    /// The layout the pass traverses.
    pub fn layout(&self) -> BvhLayout {
        self.layout
    }

    /// Records the pass (timer label `"closest_hit"`): for `i < count`,
    /// `hits[i]` = the closest hit of `rays[i]` ([`AoRay`]s; their
    /// `t_max` is ignored, the interval is `(0, inf)`) as a
    /// [`PrimaryHit`] with the triangle's original index, or
    /// [`PrimaryHit::NONE`], with `intersector` (twin:
    /// [`rayorder_core::passes::closest_hit_with`]). `nodes` and `tris` are
    /// a [`GpuBvh`]'s buffers. Fails when `rays` or `hits` is smaller than
    /// `count` records.
    pub fn record(
        &self,
        ctx: &GpuContext,
        timer: &mut PassTimer<'_>,
        b: ClosestHitBuffers<'_>,
        count: u32,
        intersector: Intersector,
    ) -> Result<(), GpuError> {
        let ClosestHitBuffers { bvh_nodes, bvh_tris, rays, hits } = b;
        check_len("closest_hit: hits", hits, count as u64, std::mem::size_of::<PrimaryHit>())?;
        let pass = ("closest_hit", &self.kernel, Self::WORKGROUP);
        record_1d(ctx, timer, pass, [bvh_nodes, bvh_tris, rays], &[("hits", hits)], count, intersector)
    }
}

/// Records a 1-D trace dispatch of `count` rays (`closest_hit` and
/// `any_hit`'s `linear` entries): the BVH (`[bvh_nodes, bvh_tris, rays]`
/// in `inputs`), `params` and `rays`, then the named `outputs`. Checks the ray buffer (the caller checks its outputs);
/// `count = 0` records an empty timer entry (an empty ray buffer may be
/// too small to bind).
fn record_1d(
    ctx: &GpuContext,
    timer: &mut PassTimer<'_>,
    (label, kernel, workgroup): (&str, &Kernel, u32),
    [nodes, tris, rays]: [&wgpu::Buffer; 3],
    outputs: &[(&str, &wgpu::Buffer)],
    count: u32,
    intersector: Intersector,
) -> Result<(), GpuError> {
    check_len(&format!("{label}: rays"), rays, count as u64, std::mem::size_of::<AoRay>())?;
    if count == 0 {
        timer.pass(label, 0, |_| {});
        return Ok(());
    }
    let params = TraceParams { count, intersector: intersector.shader_id(), ..Default::default() };
    let mut args = vec![
        ("bvh_nodes", nodes.into()),
        ("bvh_tris", tris.into()),
        ("params", Arg::uniform(&params)),
        ("rays", rays.into()),
    ];
    args.extend(outputs.iter().map(|&(name, b)| (name, Arg::from(b))));
    kernel.record(ctx, timer, label, count as u64, workgroup, &args)
}

/// The compiled `any_hit` pass (`shaders/any_hit.wgsl`): AO visibility,
/// `occluded[slot] = 1` when the ray hits a triangle (either face) inside
/// `(0, t_max]`, and for a ray with `t_max = 0` (a sample below the
/// surface, counted occluded without traversal; spec section 4).
pub struct AnyHit {
    linear: Kernel,
    grid: Kernel,
    counted: Kernel,
    sorted: Kernel,
    workgroup: u32,
    layout: BvhLayout,
}

/// The buffers of `any_hit` (entry `linear`), by binding name.
pub struct AnyHitLinear<'a> {
    /// `bvh_nodes`: a [`GpuBvh`]'s nodes.
    pub bvh_nodes: &'a wgpu::Buffer,
    /// `bvh_tris`: a [`GpuBvh`]'s triangles.
    pub bvh_tris: &'a wgpu::Buffer,
    /// `rays`: the [`AoRay`]s to trace.
    pub rays: &'a wgpu::Buffer,
    /// `occluded`: one `u32` per ray written (1 = occluded).
    pub occluded: &'a wgpu::Buffer,
}

/// The buffers of `any_hit` (entry `sorted`), by binding name.
pub struct AnyHitSorted<'a> {
    /// `bvh_nodes`: a [`GpuBvh`]'s nodes.
    pub bvh_nodes: &'a wgpu::Buffer,
    /// `bvh_tris`: a [`GpuBvh`]'s triangles.
    pub bvh_tris: &'a wgpu::Buffer,
    /// `occluded`: one `u32` code per position written (bit 0 occluded, bit 1 cast).
    pub occluded: &'a wgpu::Buffer,
    /// `halton`: the frame's Halton points (`[f32; 2]` per sample).
    pub halton: &'a wgpu::Buffer,
    /// `points`: the frame's [`rayorder_core::layout::HitPoint`]s.
    pub points: &'a wgpu::Buffer,
    /// `perm`: the frame's permutation (position to slot).
    pub perm: &'a wgpu::Buffer,
}

/// The buffers of `any_hit` (entry `linear_counted`), by binding name.
pub struct AnyHitLinearCounted<'a> {
    /// `bvh_nodes`: a [`GpuBvh`]'s nodes.
    pub bvh_nodes: &'a wgpu::Buffer,
    /// `bvh_tris`: a [`GpuBvh`]'s triangles.
    pub bvh_tris: &'a wgpu::Buffer,
    /// `rays`: the [`AoRay`]s to trace.
    pub rays: &'a wgpu::Buffer,
    /// `occluded`: one `u32` per ray written (1 = occluded).
    pub occluded: &'a wgpu::Buffer,
    /// `node_visits`: one `u32` per ray written (nodes fetched).
    pub node_visits: &'a wgpu::Buffer,
}

/// The buffers of `any_hit` (entry `grid_3d`), by binding name.
pub struct AnyHitGrid3d<'a> {
    /// `bvh_nodes`: a [`GpuBvh`]'s nodes.
    pub bvh_nodes: &'a wgpu::Buffer,
    /// `bvh_tris`: a [`GpuBvh`]'s triangles.
    pub bvh_tris: &'a wgpu::Buffer,
    /// `rays`: the batch's [`AoRay`]s, slot `k_local * hit_count + h`.
    pub rays: &'a wgpu::Buffer,
    /// `occluded`: one `u32` per slot written (1 = occluded).
    pub occluded: &'a wgpu::Buffer,
    /// `hit_of_pixel`: the hit index of every pixel (`u32::MAX`: background).
    pub hit_of_pixel: &'a wgpu::Buffer,
}

impl AnyHit {
    /// The `static-1d` work-group size (spec section 7, the paper's 128).
    pub const WORKGROUP: u32 = 128;
    /// Work group of `grid_3d` (spec section 7: 8 x 16 x 1).
    pub const GRID_WORKGROUP: [u32; 3] = [8, 16, 1];

    /// Compiles the pass for BVHs of `layout`, with 1-D work groups of
    /// [`AnyHit::WORKGROUP`].
    pub fn new(ctx: &GpuContext, layout: BvhLayout) -> Result<Self, GpuError> {
        Self::with_workgroup_size(ctx, Self::WORKGROUP, layout)
    }

    /// The layout the pass traverses.
    pub fn layout(&self) -> BvhLayout {
        self.layout
    }

    /// Compiles the pass with 1-D work groups of `size` threads for
    /// `linear` and `linear_counted` (the WGSL override `WORKGROUP_SIZE`),
    /// for the paper's Figure 3 sweep (trace time against work-group size,
    /// 32 to 512). Fails when the device allows no such work group.
    pub fn with_workgroup_size(ctx: &GpuContext, size: u32, layout: BvhLayout) -> Result<Self, GpuError> {
        let max = ctx.limits.max_compute_invocations_per_workgroup.min(ctx.limits.max_compute_workgroup_size_x);
        if size == 0 || size > max {
            return Err(GpuError::Limits(format!("any_hit: work-group size {size} is outside 1..={max}")));
        }
        let constants = [("WORKGROUP_SIZE", size as f64)];
        let swaps = layout_swaps(layout);
        Ok(AnyHit {
            linear: Kernel::with_swaps(ctx, &ANY_HIT_LINEAR, &constants, swaps)?,
            grid: Kernel::with_swaps(ctx, &ANY_HIT_GRID_3D, &[], swaps)?,
            counted: Kernel::with_swaps(ctx, &ANY_HIT_LINEAR_COUNTED, &constants, swaps)?,
            sorted: Kernel::with_swaps(ctx, &ANY_HIT_SORTED, &constants, swaps)?,
            workgroup: size,
            layout,
        })
    }

    /// Records `sorted` (timer label `"any_hit"`), a dynamic order's trace
    /// of sorted positions `first .. first + count`: thread `i` traces slot
    /// `perm[first + i]`, its ray made in registers from `points` and
    /// `halton` with `ao_ray` (hit `slot / N`, sample `slot % N`; no ray
    /// record is read), and writes `occluded[i]` = bit 0 occluded (or below
    /// the surface) | bit 1 cast ([`rayorder_core::passes::OCCLUDED`],
    /// [`rayorder_core::passes::CAST`]). Twin:
    /// [`rayorder_core::passes::any_hit_sorted`]. Fails when `occluded` or
    /// `perm` is too small.
    pub fn record_sorted(
        &self,
        ctx: &GpuContext,
        timer: &mut PassTimer<'_>,
        b: AnyHitSorted<'_>,
        (ao, first, count): (&AoParams, u32, u32),
        intersector: Intersector,
    ) -> Result<(), GpuError> {
        let AnyHitSorted { bvh_nodes, bvh_tris, occluded, halton, points, perm } = b;
        check_len("any_hit: occluded", occluded, count as u64, 4)?;
        check_len("any_hit: perm", perm, first as u64 + count as u64, 4)?;
        if count == 0 {
            timer.pass("any_hit", 0, |_| {});
            return Ok(());
        }
        let params = TraceParams { count, intersector: intersector.shader_id(), ..Default::default() };
        let range = RangeUniform::new(first, count);
        let args = [
            ("bvh_nodes", bvh_nodes.into()),
            ("bvh_tris", bvh_tris.into()),
            ("params", Arg::uniform(&params)),
            ("occluded", occluded.into()),
            ("ao", Arg::uniform(ao)),
            ("range", Arg::uniform(&range)),
            ("halton", halton.into()),
            ("points", points.into()),
            ("perm", perm.into()),
        ];
        self.sorted.record(ctx, timer, "any_hit", count as u64, self.workgroup, &args)
    }

    /// The 1-D work-group size of `linear`.
    pub fn workgroup_size(&self) -> u32 {
        self.workgroup
    }

    /// Records `linear` (timer label `"any_hit"`; the `static-1d` dispatch
    /// when `rays` are in slot order): `occluded[i]` (a `u32`, 1 =
    /// occluded) for `rays[i]`, `i < count`, with `intersector` (twin:
    /// [`rayorder_core::passes::any_hit_with`]). Fails when `rays` or
    /// `occluded` is smaller than `count` records.
    pub fn record_linear(
        &self,
        ctx: &GpuContext,
        timer: &mut PassTimer<'_>,
        b: AnyHitLinear<'_>,
        count: u32,
        intersector: Intersector,
    ) -> Result<(), GpuError> {
        let AnyHitLinear { bvh_nodes, bvh_tris, rays, occluded } = b;
        check_len("any_hit: occluded", occluded, count as u64, 4)?;
        let pass = ("any_hit", &self.linear, self.workgroup);
        record_1d(ctx, timer, pass, [bvh_nodes, bvh_tris, rays], &[("occluded", occluded)], count, intersector)
    }

    /// [`AnyHit::record_linear`] that also writes `node_visits[i]`, the
    /// nodes fetched for `rays[i]` (0 for a ray not traced), exactly as
    /// [`rayorder_core::bvh::traverse`] counts them for a counted any-hit
    /// [`rayorder_core::bvh::Query`] (paper section 4: the traversal work a
    /// ray order saves). Timer label `"any_hit"`.
    pub fn record_linear_counted(
        &self,
        ctx: &GpuContext,
        timer: &mut PassTimer<'_>,
        b: AnyHitLinearCounted<'_>,
        count: u32,
        intersector: Intersector,
    ) -> Result<(), GpuError> {
        let AnyHitLinearCounted { bvh_nodes, bvh_tris, rays, occluded, node_visits } = b;
        check_len("any_hit: occluded", occluded, count as u64, 4)?;
        check_len("any_hit: node_visits", node_visits, count as u64, 4)?;
        let pass = ("any_hit", &self.counted, self.workgroup);
        let outputs = [("occluded", occluded), ("node_visits", node_visits)];
        record_1d(ctx, timer, pass, [bvh_nodes, bvh_tris, rays], &outputs, count, intersector)
    }

    /// Records `grid_3d` (timer label `"any_hit"`), the paper's
    /// `static-3d` dispatch (spec section 7): work groups of 8 x 16 x 1
    /// over `(x, y, k_local)`, `x < width`, `y < height`, `k_local <
    /// k_count`, for a batch holding samples `k0 .. k0 + k_count` (`grid`).
    /// Thread `(x, y, k_local)` reads `h = hit_of_pixel[y * width + x]`
    /// (`u32::MAX`: background, nothing to do) and writes
    /// `occluded[k_local * hit_count + h]` for `rays[k_local * hit_count + h]`.
    /// Slots of background pixels are not written. Fails when a buffer is
    /// too small or the grid exceeds 65,535 work groups in a dimension.
    pub fn record_grid_3d(
        &self,
        ctx: &GpuContext,
        timer: &mut PassTimer<'_>,
        b: AnyHitGrid3d<'_>,
        grid: Grid3d,
        intersector: Intersector,
    ) -> Result<(), GpuError> {
        let AnyHitGrid3d { bvh_nodes: nodes, bvh_tris: tris, rays, occluded, hit_of_pixel } = b;
        let Grid3d { width, height, hit_count, k0, k_count } = grid;
        let slots = hit_count as u64 * k_count as u64;
        check_len("any_hit: hit_of_pixel", hit_of_pixel, width as u64 * height as u64, 4)?;
        check_len("any_hit: rays", rays, slots, std::mem::size_of::<AoRay>())?;
        check_len("any_hit: occluded", occluded, slots, 4)?;
        let [gx, gy, _] = Self::GRID_WORKGROUP;
        let groups = [width.div_ceil(gx), height.div_ceil(gy), k_count];
        if groups.iter().any(|&g| g > MAX_GROUPS_PER_DIM) {
            return Err(GpuError::Limits(format!(
                "any_hit: a static-3d grid of {groups:?} work groups exceeds {MAX_GROUPS_PER_DIM} per dimension"
            )));
        }
        if slots == 0 || width == 0 || height == 0 {
            timer.pass("any_hit", 0, |_| {});
            return Ok(());
        }
        let params = TraceParams {
            count: 0,
            width,
            height,
            hit_count,
            k0,
            k_count,
            intersector: intersector.shader_id(),
            ..Default::default()
        };
        let bind = self.grid.bind(
            ctx,
            &[
                ("bvh_nodes", nodes.into()),
                ("bvh_tris", tris.into()),
                ("params", Arg::uniform(&params)),
                ("rays", rays.into()),
                ("occluded", occluded.into()),
                ("hit_of_pixel", hit_of_pixel.into()),
            ],
        )?;
        timer.pass("any_hit", slots, |pass| self.grid.dispatch_3d(pass, &bind, groups));
        Ok(())
    }
}

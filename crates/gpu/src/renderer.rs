//! The staged GPU pipeline of the paper's Figure 5: [`GpuRenderer`], a
//! scene on the device ready to render frames.
//!
//! A frame is the schedule of `rayorder_core::schedule` run by its one
//! engine (`rayorder_core::schedule::engine::execute`) on the GPU backend
//! (`backend.rs`): every step a WGSL compute pass (or a few
//! dispatches of one), batched as the schedule says. The CPU reference
//! renderer (`rayorder-render`) runs the same schedule on the passes' CPU
//! twins.
//!
//! A renderer traces frames of either BVH layout (`FrameSettings::bvh`):
//! the layout it was made with is built, uploaded and warmed up by the
//! constructor; the other the first time a frame asks for it (before that
//! frame starts, so neither the build nor the trace passes' first-dispatch
//! compilation is in its timings), and both are kept.
//!
//! A frame whose buffers (the schedule's `FrameSizes`) exceed one storage
//! binding is refused with [`GpuError::Limits`] naming the buffer, its
//! size and the limit; nothing is truncated. Pass times come from
//! [`crate::kernel::PassTimer`] (timestamp queries when the device has
//! them, else wall time around each pass), summed per pass over batches.

use crate::backend::GpuBackend;
use crate::context::{GpuContext, GpuError};
use crate::device_scene::{layout_index, DeviceBvh, DeviceScene, Kernels, SceneData};
use crate::passes::trace::{AnyHit, ClosestHit, GpuBvh};
use glam::Vec3;
use rayorder_accel::{Builder, SceneBvh};
use rayorder_core::auto::{self, AutoChoice, CostModel, Probe, ResolvedModel};
use rayorder_core::camera::Camera;
use rayorder_core::layout::{AoRay, SurfaceTriangle};
use rayorder_core::report::FrameReport;
use rayorder_core::schedule::engine::{execute, Frame, FrameJob, RendererInfo, TileProgress};
use rayorder_core::schedule::tiles::TileLimits;
use rayorder_core::schedule::SceneInfo;
use rayorder_core::settings::{BvhLayout, FrameSettings, Order, SortAlgorithm};
use rayorder_scene::records::{scene_info, surface_triangles};
use rayorder_scene::Scene;

const RAY_BYTES: u64 = std::mem::size_of::<AoRay>() as u64;

/// A scene on the GPU, ready to render frames with every stage on the device.
///
/// ```no_run
/// use rayorder_core::settings::{FrameSettings, Order};
/// use rayorder_gpu::{GpuContext, GpuRenderer};
///
/// let ctx = GpuContext::new()?;
/// let scene = rayorder_scene::open("builtin:city")?;
/// let mut renderer = GpuRenderer::new(&ctx, &scene)?;
/// let settings = FrameSettings { width: 256, height: 256, spp: 16, order: Order::Hash32, ..Default::default() };
/// let frame = renderer.render(&scene.camera_or_framed(), &settings)?;
/// println!("{} AO rays, {:.1} AO Mrays/s", frame.report.ao_rays, frame.report.ao_mrays_per_s);
/// // Another scene, the same compiled passes.
/// let forest = rayorder_scene::open("builtin:forest")?;
/// renderer.set_scene(&forest)?;
/// let frame = renderer.render(&forest.camera_or_framed(), &settings)?;
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub struct GpuRenderer {
    ctx: GpuContext,
    /// What the renderer keeps of its scene besides the device buffers.
    facts: SceneFacts,
    /// The `any_hit` work-group size of the 1-D orders, for every layout.
    any_hit_workgroup: u32,
    /// The scene's buffers and every compiled pass.
    scene: DeviceScene,
    max_batch_rays: u32,
    /// The largest storage binding a tile's buffers may each need (the
    /// device's, or a test's smaller one).
    max_binding_bytes: u64,
    /// A dynamic order's trace reads its AO rays through the permutation.
    fused_trace: bool,
}

/// The host-side facts of a renderer's scene: for the report, the AO
/// radius, the schedule, later BVH layouts and warm-up frames.
struct SceneFacts {
    name: String,
    /// The scene loader's warnings, for the report.
    warnings: Vec<String>,
    triangles: u64,
    dropped_triangles: u64,
    diagonal: f32,
    /// The scene's triangles, for the BVH of a layout built later.
    positions: Vec<[Vec3; 3]>,
    /// What the frame schedule needs to know of the scene.
    info: SceneInfo,
    /// The hit-point pass's triangles, for `--order auto`'s probe.
    surface: Vec<SurfaceTriangle>,
    /// The scene's camera, for warm-up frames.
    warm_camera: Camera,
}

impl SceneFacts {
    fn of(scene: &Scene) -> Self {
        SceneFacts {
            name: scene.name.clone(),
            warnings: scene.report.warnings.clone(),
            triangles: scene.triangles.len() as u64,
            dropped_triangles: scene.report.dropped_triangles as u64,
            diagonal: scene.bounds().diagonal(),
            positions: scene.triangles.iter().map(|t| t.positions).collect(),
            info: scene_info(scene),
            surface: surface_triangles(scene),
            warm_camera: scene.camera_or_framed(),
        }
    }
}

impl GpuRenderer {
    /// Builds the BVH of `scene` in the default layout
    /// ([`BvhLayout::default`]; see [`GpuRenderer::with_layout`]).
    pub fn new(ctx: &GpuContext, scene: &Scene) -> Result<Self, GpuError> {
        Self::with_layout(ctx, scene, BvhLayout::default())
    }

    /// Builds the BVH of `scene` in `layout` (with `rayorder_accel`),
    /// uploads it with the scene's triangles and materials, compiles every
    /// kernel and runs a tiny warm-up frame of every order and sort, so
    /// that the driver's first-dispatch compilation is not in a timed
    /// frame. Frames of the other layout build, upload and warm up theirs
    /// when they first ask for it. A scene the BVH builder refuses (empty,
    /// too many triangles) is a [`GpuError::Accel`]; a BVH whose node or
    /// triangle buffer exceeds one storage binding is refused with
    /// [`GpuError::Limits`] (the buffer, its bytes and the limit) before
    /// it is allocated.
    pub fn with_layout(ctx: &GpuContext, scene: &Scene, layout: BvhLayout) -> Result<Self, GpuError> {
        let facts = SceneFacts::of(scene);
        let first = build_layout(ctx, &facts.positions, layout, AnyHit::WORKGROUP)?;
        let data = SceneData::upload(ctx, scene)?;
        let device_scene = DeviceScene { layouts: Default::default(), data, k: Kernels::new(ctx)? };
        let _ = device_scene.layouts[layout_index(layout)].set(first);
        let limits = tile_limits(ctx);
        let renderer = GpuRenderer {
            ctx: ctx.clone(),
            facts,
            any_hit_workgroup: AnyHit::WORKGROUP,
            scene: device_scene,
            max_batch_rays: limits.max_batch_rays,
            max_binding_bytes: limits.max_binding_bytes,
            fused_trace: false,
        };
        // Uploads run outside a frame's error scopes: surface their errors.
        ctx.check_errors("the scene upload")?;
        renderer.warm_up(layout, &Order::ALL)?;
        Ok(renderer)
    }

    /// Replaces the renderer's scene with `scene`, keeping every compiled
    /// pass (no shader compiles again, no warm-up frame runs) and the
    /// settings of the `with_*` and `set_*` methods: the BVH of every
    /// layout uploaded so far is built for `scene` and uploaded with its
    /// triangles, materials, lights and textures, and the old scene's
    /// buffers are dropped (wgpu frees them once submitted work is done
    /// with them). The next frames render `scene`. Errors as
    /// [`GpuRenderer::with_layout`]; on an error the renderer keeps its
    /// old scene.
    pub fn set_scene(&mut self, scene: &Scene) -> Result<(), GpuError> {
        let facts = SceneFacts::of(scene);
        let mut bvhs = Vec::new();
        for layout in self.built_layouts() {
            bvhs.push((layout, upload_bvh(&self.ctx, &facts.positions, layout)?));
        }
        let data = SceneData::upload(&self.ctx, scene)?;
        self.ctx.check_errors("the scene upload")?;
        for (layout, (bvh, host)) in bvhs {
            if let Some(l) = self.scene.layouts[layout_index(layout)].get_mut() {
                l.bvh = bvh;
                l.stats = *host.stats();
                l.host = host;
            }
        }
        self.scene.data = data;
        self.facts = facts;
        Ok(())
    }

    /// Traces a dynamic order's AO rays through the permutation when `on`
    /// (`any_hit` and `ao_accumulate`'s sorted entries: no `gather`, no AO
    /// ray records; see `rayorder_core::schedule::Schedule::build_with`),
    /// warming those entries up for every uploaded layout. Off by default:
    /// on lavapipe the gather and the plain trace are faster
    /// (`docs/BENCHMARKS.md`).
    pub fn with_fused_trace(mut self, on: bool) -> Result<Self, GpuError> {
        self.fused_trace = on;
        for layout in self.built_layouts() {
            self.warm_up(layout, &[Order::Hash32])?;
        }
        Ok(self)
    }

    /// Whether a dynamic order's trace reads through the permutation.
    pub fn fused_trace(&self) -> bool {
        self.fused_trace
    }

    /// For tests: traces at most `rays` AO rays per batch (at least 1; a
    /// `static-3d` batch still holds at least one sample of every hit
    /// pixel), so that small frames run the batching path.
    #[doc(hidden)]
    pub fn with_max_batch_rays(mut self, rays: u32) -> Self {
        self.max_batch_rays = rays.max(1);
        self
    }

    /// For tests: plans tiles as if one storage binding held at most
    /// `bytes` (and traces at most `bytes / 32` rays per batch), so that a
    /// small frame is "past one binding" and runs the tiled path.
    #[doc(hidden)]
    pub fn with_max_binding_bytes(mut self, bytes: u64) -> Self {
        self.max_binding_bytes = bytes.clamp(RAY_BYTES, self.ctx.max_binding_bytes());
        self.max_batch_rays = self.max_batch_rays.min((self.max_binding_bytes / RAY_BYTES) as u32).max(1);
        self
    }

    /// Rebuilds the `any_hit` pass of the 1-D orders (`static-1d` and the
    /// sorted orders) with `size` threads per work group (default
    /// [`AnyHit::WORKGROUP`], the paper's 128), for the paper's Figure 3
    /// (trace time against work-group size), for every BVH layout: those
    /// already uploaded now (each warmed up so the next frame's timing does
    /// not include its compilation), the others when they are built.
    /// `static-3d` keeps its 8 x 16 x 1 layout.
    pub fn set_any_hit_workgroup_size(&mut self, size: u32) -> Result<(), GpuError> {
        if size == self.any_hit_workgroup {
            return Ok(());
        }
        // Compile every layout's pass before replacing any, so that a
        // refused size leaves the renderer as it was.
        let mut rebuilt = Vec::new();
        for layout in BvhLayout::ALL {
            if self.scene.layout(layout).is_some() {
                rebuilt.push((layout, AnyHit::with_workgroup_size(&self.ctx, size, layout)?));
            }
        }
        self.any_hit_workgroup = size;
        for (layout, pass) in rebuilt {
            if let Some(l) = self.scene.layouts[layout_index(layout)].get_mut() {
                l.any_hit = pass;
            }
            // `linear` and `sorted` take the work-group size.
            self.warm_up(layout, &[Order::Static1d, Order::Hash32])?;
        }
        Ok(())
    }

    /// The `any_hit` work-group size of the 1-D orders.
    pub fn any_hit_workgroup_size(&self) -> u32 {
        self.any_hit_workgroup
    }

    /// The layouts uploaded so far (the constructor's, and each a frame has asked for).
    pub fn built_layouts(&self) -> Vec<BvhLayout> {
        BvhLayout::ALL.into_iter().filter(|&l| self.scene.layout(l).is_some()).collect()
    }

    /// Figures about the build of `layout`'s BVH (nodes, bytes, build
    /// time), once it has been uploaded.
    pub fn bvh_stats(&self, layout: BvhLayout) -> Option<&rayorder_accel::BvhStats> {
        self.scene.layout(layout).map(|l| &l.stats)
    }

    /// The device BVH of `layout`: built, uploaded, its trace passes
    /// compiled and warmed up first if no frame has used it yet.
    fn device_bvh(&self, layout: BvhLayout) -> Result<&DeviceBvh, GpuError> {
        let cell = &self.scene.layouts[layout_index(layout)];
        if let Some(l) = cell.get() {
            return Ok(l);
        }
        let built = build_layout(&self.ctx, &self.facts.positions, layout, self.any_hit_workgroup)?;
        self.ctx.check_errors("the BVH upload")?;
        let _ = cell.set(built);
        // The trace passes' entry points: closest_hit and any_hit's linear
        // (static-1d, shadow rays), grid_3d (static-3d) and sorted (the
        // dynamic orders); the other passes are shared by the layouts and
        // warm already.
        self.warm_up(layout, &[Order::Static1d, Order::Static3d, Order::Hash32])?;
        cell.get().ok_or_else(|| GpuError::Limits(format!("internal: the {layout} BVH was not kept")))
    }

    /// The most AO rays per trace batch.
    pub fn max_batch_rays(&self) -> u32 {
        self.max_batch_rays
    }

    /// The device context.
    pub fn context(&self) -> &GpuContext {
        &self.ctx
    }

    /// Renders 8 x 8 x 1 spp frames of `layout` in each of `orders` with
    /// every sort (both scramble settings share kernels), so every
    /// pipeline those frames use has run once.
    fn warm_up(&self, layout: BvhLayout, orders: &[Order]) -> Result<(), GpuError> {
        for &order in orders {
            let sorts: &[SortAlgorithm] =
                if order.is_dynamic() { &SortAlgorithm::ALL } else { &[SortAlgorithm::Radix] };
            for &sort in sorts {
                // Textures on: a textured scene's texture_fetch warms up too.
                let settings = FrameSettings {
                    width: 8,
                    height: 8,
                    spp: 1,
                    order,
                    sort,
                    bvh: layout,
                    textures: true,
                    ..Default::default()
                };
                self.render(&self.facts.warm_camera, &settings)?;
            }
        }
        Ok(())
    }

    /// Renders one frame as the spec describes, every stage on the GPU,
    /// tracing the AO rays in `settings.order`. The AO image is the CPU
    /// reference's up to floating-point ties (spec section 5a), and the same
    /// for every order and sort, bit for bit (integer counts).
    ///
    /// Errors: [`GpuError::Settings`] for settings outside the stated limits,
    /// [`GpuError::Camera`] for a camera that cannot make rays,
    /// [`GpuError::Limits`] for a frame whose buffers exceed one
    /// storage binding (the message names the buffer, its bytes and the
    /// limit); [`GpuError::Device`] for a validation or out-of-memory error
    /// raised by wgpu during the frame; [`GpuError::Map`] for a failed readback.
    ///
    /// Device faults end the frame with an error, never a hang or a
    /// partial image (the caller writes files only from an `Ok` frame):
    /// [`GpuError::DeviceLost`] when the device-lost callback fired (checked
    /// before the frame, after every wait and at the end),
    /// [`GpuError::OutOfMemory`] when wgpu's out-of-memory scope caught an
    /// allocation, [`GpuError::Timeout`] when a wait passed the context's
    /// timeout; [`GpuError::is_device_fault`] tells these apart. A frame
    /// whose buffers would exceed the context's memory budget
    /// ([`GpuContext::memory_budget`]) is refused with [`GpuError::Limits`]
    /// before its buffers are made, with the bytes it needs and has.
    ///
    /// The first frame of a layout the renderer has not uploaded builds,
    /// uploads and warms it up before the frame starts (a
    /// [`GpuError::Accel`] or [`GpuError::Limits`] from there is this
    /// frame's error).
    pub fn render(&self, camera: &Camera, settings: &FrameSettings) -> Result<Frame, GpuError> {
        self.render_with_progress(camera, settings, None)
    }

    /// Renders one frame as [`GpuRenderer::render`] does, but leaves its
    /// AO on the device: the AO term of every pixel of the frame's region
    /// (`settings.region`, else the whole frame) is copied into `ao`, one
    /// `f32` per pixel, row-major from byte 0 (`p = y * width + x`), and
    /// nothing is read back. `ao` is the host's buffer on this renderer's
    /// device ([`GpuContext::from_device`]) with at least
    /// `BufferUsages::COPY_DST` (add `STORAGE` to read it in a compute
    /// pass) and [`AO_VALUE_BYTES`](crate::AO_VALUE_BYTES) bytes a pixel.
    /// The copy is submitted on the renderer's queue before this returns,
    /// so the host's next submission on that queue sees the AO.
    ///
    /// Returns the frame's report; it has no AO mean or checksum, since
    /// no image was read (`ao_mean` NaN, `ao_checksum`
    /// [`AO_ON_DEVICE`](crate::AO_ON_DEVICE)); the shaded image is not
    /// kept. Errors as [`GpuRenderer::render`], and [`GpuError::Target`]
    /// for a buffer too small or without `COPY_DST`, before any pass runs.
    pub fn render_to_buffer(
        &self,
        camera: &Camera,
        settings: &FrameSettings,
        ao: &wgpu::Buffer,
    ) -> Result<FrameReport, GpuError> {
        Ok(self.render_checked(camera, settings, None, Some(ao))?.report)
    }

    /// [`GpuRenderer::render`], calling `progress` after each tile (a frame
    /// larger than one binding or the memory budget is rendered in tiles;
    /// extension E6). A tile plan that cannot be met (a forced
    /// `FrameSettings::tile` too large, a budget below the smallest tile)
    /// is [`GpuError::Limits`] before any pass runs.
    pub fn render_with_progress(
        &self,
        camera: &Camera,
        settings: &FrameSettings,
        progress: Option<&dyn Fn(TileProgress)>,
    ) -> Result<Frame, GpuError> {
        self.render_checked(camera, settings, progress, None)
    }

    /// Renders one frame in the order `--order auto` chooses (extension
    /// E9; `settings.order` is ignored): [`GpuRenderer::choose_order`],
    /// then [`GpuRenderer::render`] in the chosen order, so the image is
    /// that order's, bit for bit. The report's `auto` says what was
    /// chosen, why, and the predicted against the measured cost; the
    /// probe's time is in `reorder_ms.probe` and the totals. `model` is
    /// [`rayorder_core::auto::resolve`]'s (a file's, or the built-in one).
    pub fn render_auto(
        &self,
        camera: &Camera,
        settings: &FrameSettings,
        model: &ResolvedModel,
    ) -> Result<Frame, GpuError> {
        let (probe, choice) = self.choose_order(camera, settings, &model.model)?;
        let mut frame = self.render(camera, &FrameSettings { order: choice.order, ..*settings })?;
        auto::attach(&mut frame.report, choice, &probe, model);
        Ok(frame)
    }

    /// `--order auto`'s probe of the frame (on the host: the CPU twins of
    /// the frame's head on a few windows, and a counted traversal of the
    /// layout's BVH with `model.lanes`-wide subgroups) and the order it
    /// chooses with `model`. Errors as [`GpuRenderer::render`] for bad
    /// settings or camera, before any work.
    pub fn choose_order(
        &self,
        camera: &Camera,
        settings: &FrameSettings,
        model: &CostModel,
    ) -> Result<(Probe, AutoChoice), GpuError> {
        let trace = self.device_bvh(settings.bvh)?;
        let facts = &self.facts;
        Ok(auto::choose_order(trace.host.view(), &facts.surface, facts.diagonal, camera, settings, model)?)
    }

    /// A frame inside error scopes, its AO read back or, with `ao_target`,
    /// copied there on the device.
    fn render_checked(
        &self,
        camera: &Camera,
        settings: &FrameSettings,
        progress: Option<&dyn Fn(TileProgress)>,
        ao_target: Option<&wgpu::Buffer>,
    ) -> Result<Frame, GpuError> {
        settings.validate()?;
        if let Some(target) = ao_target {
            crate::device_image::check_target(target, &settings.region())?;
        }
        let device = &self.ctx.device;
        // A poll runs pending callbacks, the device-lost one among them.
        let _ = device.poll(wgpu::PollType::Poll);
        self.ctx.check_lost("the start of a frame")?;
        let trace = self.device_bvh(settings.bvh)?;
        let oom = device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let validation = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let result = self.render_frame(camera, settings, trace, progress, ao_target);
        let v = pollster::block_on(validation.pop());
        let o = pollster::block_on(oom.pop());
        // A lost device explains every other error of the frame.
        self.ctx.check_lost("a frame")?;
        if let Some(e) = o {
            return Err(GpuError::OutOfMemory { during: "a frame".into(), message: e.to_string() });
        }
        if let Some(e) = v {
            return Err(GpuError::Device { during: "a frame".into(), message: e.to_string() });
        }
        result
    }

    fn render_frame(
        &self,
        camera: &Camera,
        settings: &FrameSettings,
        trace: &DeviceBvh,
        progress: Option<&dyn Fn(TileProgress)>,
        ao_target: Option<&wgpu::Buffer>,
    ) -> Result<Frame, GpuError> {
        // `settings` were validated by `render_checked`, the only caller.
        let basis = camera.basis(settings.width, settings.height)?;
        let radius = settings.radius_for(self.facts.diagonal);
        if !(radius.is_finite() && radius > 0.0) {
            return Err(GpuError::Limits(format!("AO radius {radius} must be finite and greater than 0")));
        }
        let ctx = &self.ctx;
        let info = RendererInfo {
            scene: self.facts.name.clone(),
            triangles: self.facts.triangles,
            dropped_triangles: self.facts.dropped_triangles,
            bvh: trace.bvh.layout(),
            bvh_nodes: trace.stats.nodes as u64,
            bvh_bytes: trace.stats.bytes(),
            bvh_build_ms: trace.stats.build_ms,
            backend: "gpu",
            adapter: Some(ctx.adapter_report()),
            warnings: self.facts.warnings.clone(),
        };
        let job = FrameJob {
            settings,
            camera,
            radius,
            scene: self.facts.info,
            max_batch_rays: self.max_batch_rays,
            max_binding_bytes: self.max_binding_bytes,
            // What the device has left once the scene's buffers are made.
            device_memory: ctx.memory_budget().map(|(b, _)| b.saturating_sub(self.scene.resident_bytes())),
            progress,
            fused_trace: self.fused_trace,
            info: &info,
            images_on_device: ao_target.is_some(),
        };
        let mut backend = GpuBackend::new(&self.ctx, &self.scene, trace, settings, basis, radius, ao_target);
        execute(&mut backend, &job)
    }
}

/// What bounds a tile on `ctx`'s device, as a [`GpuRenderer`] made on it
/// plans its frames' tiles (one storage binding per buffer, a trace batch
/// of one binding of rays): for planning a frame before the renderer
/// exists (`rayorder render` refuses a tile that cannot fit before any
/// work). The device memory is the context's budget
/// ([`GpuContext::memory_budget`]); a renderer subtracts its scene's
/// buffers from it.
pub fn tile_limits(ctx: &GpuContext) -> TileLimits {
    let max_binding_bytes = ctx.max_binding_bytes();
    let max_batch_rays = (max_binding_bytes / RAY_BYTES).clamp(1, u32::MAX as u64) as u32;
    let device_memory = ctx.memory_budget().map(|(bytes, _)| bytes);
    TileLimits { max_binding_bytes, max_batch_rays, fused_trace: false, device_memory }
}

/// `positions`' BVH in `layout`, uploaded (refused before allocation when
/// a buffer exceeds one storage binding), with its trace passes compiled
/// (`any_hit` with 1-D work groups of `workgroup`).
fn build_layout(
    ctx: &GpuContext,
    positions: &[[Vec3; 3]],
    layout: BvhLayout,
    workgroup: u32,
) -> Result<DeviceBvh, GpuError> {
    let (bvh, host) = upload_bvh(ctx, positions, layout)?;
    Ok(DeviceBvh {
        bvh,
        closest: ClosestHit::new(ctx, layout)?,
        any_hit: AnyHit::with_workgroup_size(ctx, workgroup, layout)?,
        stats: *host.stats(),
        host,
        scene_triangles: positions.len(),
        leaf_table: std::sync::OnceLock::new(),
    })
}

/// The BVH of `positions` in `layout`, built and uploaded, with its build's figures.
fn upload_bvh(ctx: &GpuContext, positions: &[[Vec3; 3]], layout: BvhLayout) -> Result<(GpuBvh, SceneBvh), GpuError> {
    let bvh = SceneBvh::build_from_positions(positions, Builder::Ploc, layout)?;
    Ok((GpuBvh::upload(ctx, &bvh)?, bvh))
}

//! The staged GPU pipeline of the paper's Figure 5: [`GpuRenderer`].
//!
//! Every stage of a frame runs on the GPU, as WGSL compute passes:
//!
//! 1. `primary_rays` -> `closest_hit` -> `compact_hits` (flags, exclusive
//!    scan, scatter; the hit count is read back, 4 bytes, to size the
//!    per-hit buffers) -> `hit_points`;
//! 2. when `N > 0` and some pixel was hit, the AO rays in batches of at most
//!    one storage binding's worth of rays (`max_binding_bytes / 32`,
//!    4,194,304 on lavapipe):
//!    - `static-1d`: per batch of slots, `ao_ray_gen` (slot-major) ->
//!      `any_hit` (linear, 1-D groups of 128) -> `ao_accumulate`;
//!    - `static-3d`: per batch of samples `k`, `ao_ray_gen` (k-major) ->
//!      `any_hit` (`grid_3d`, 8 x 16 x 1 groups over `(x, y, k)`) ->
//!      `ao_accumulate`. A batch holds at least one sample slice (all hit
//!      pixels for one `k`);
//!    - `hash32`, `hash192`, `csd32`: per batch, `ao_ray_gen` (slot-major) ->
//!      `ray_aabb`; the AABB is read back (24 bytes) to build
//!      `KeyParams` on the host with the CPU's exact bits; per batch
//!      `ao_ray_gen` -> keys into whole-frame key buffers (regenerating the
//!      rays when the frame has more than one batch); the sort (or
//!      compress-sort-decompress) over the whole frame (`sort_scope:
//!      "frame"`) gives the permutation; per trace batch `gather_rays` ->
//!      `any_hit` (linear) -> `ao_accumulate`. `gather_rays` regenerates the
//!      ray of each sorted slot from the hit points and the Halton table
//!      rather than reading a whole-frame ray buffer: a 1024 x 1024 x 16
//!      frame's ray records are 537 MB, past lavapipe's 128 MiB binding;
//! 3. `shade` -> readback of the AO image and the linear RGB image. The
//!    8-bit sRGB encoding of the PNG stays on the host
//!    ([`rayorder_render::Frame::rgb8`]).
//!
//! A frame whose whole-frame buffers (per pixel, per hit, per slot) exceed
//! one storage binding is refused with [`GpuError::Limits`] naming the
//! buffer, its size and the limit; nothing is truncated.
//!
//! Pass times come from [`PassTimer`] (timestamp queries when the device
//! has them, else wall time around each pass); the report's passes have the
//! CPU reference renderer's names (`compact_hits` sums its flag, scan and
//! scatter dispatches, `gather` is `gather_rays`, a sort's many dispatches
//! are summed under `sort_{radix,bitonic}`), summed over batches.

use crate::context::{GpuContext, GpuError};
use crate::kernel::{read_buffer, storage, storage_init, PassTimer};
use crate::passes::effects::{ShadeLit, ShadeLitBuffers, ShadowRays, TextureBuffers, TextureFetch, TextureParams};
use crate::passes::frame::{AoAccumulate, AoRayGen, CompactHits, GatherRays, HitPoints, Shade, ShadeInputs};
use crate::passes::keys::{Keys, RayAabb};
use crate::passes::primary::PrimaryRays;
use crate::passes::reorder::GpuReorder;
use crate::passes::scan::ExclusiveScan;
use crate::passes::trace::{AnyHit, ClosestHit, GpuBvh, Grid3d};
use rayorder_accel::Bvh;
use rayorder_core::camera::Camera;
use rayorder_core::layout::{AoParams, AoRay, HitPoint, PrimaryHit, SurfaceTriangle};
use rayorder_core::light::{GpuLight, ShadeLitParams, ShadowParams, AMBIENT};
use rayorder_core::plan::{PassPlan, PlanScene};
use rayorder_core::report::{self, ao_checksum, AdapterReport, FrameReport, PassReport, ReorderTimes};
use rayorder_core::sampling::halton_table;
use rayorder_core::settings::{FrameSettings, Intersector, Order, SortAlgorithm, SortKey};
use rayorder_core::texture::srgb_decode_table;
use rayorder_render::{gpu_lights, plan_scene, surface_triangles, texture_atlas, triangle_uvs, Frame};
use rayorder_scene::Scene;
use std::time::Instant;

const RAY_BYTES: u64 = std::mem::size_of::<AoRay>() as u64;

/// A scene on the GPU, ready to render frames with every stage on the device.
pub struct GpuRenderer {
    ctx: GpuContext,
    scene_name: String,
    triangles: u64,
    dropped_triangles: u64,
    diagonal: f32,
    bvh_build_ms: f64,
    bvh: GpuBvh,
    surface: wgpu::Buffer,
    albedo: wgpu::Buffer,
    materials: u32,
    max_batch_rays: u32,
    /// The scene's lights (one dummy record when it has none).
    lights: wgpu::Buffer,
    /// The scene's textures, materials and UVs (docs/spec-extensions.md E4).
    textures: TextureBuffers,
    /// Material and texture table sizes of `textures`.
    texture_counts: (u32, u32),
    /// What the pass plan needs to know of the scene.
    plan_scene: PlanScene,
    k: Kernels,
    /// The scene's camera, for warm-up frames.
    warm_camera: Camera,
}

struct Kernels {
    primary: PrimaryRays,
    closest: ClosestHit,
    compact: CompactHits,
    scan: ExclusiveScan,
    hit_points: HitPoints,
    ray_gen: AoRayGen,
    gather: GatherRays,
    any_hit: AnyHit,
    accumulate: AoAccumulate,
    shade: Shade,
    aabb: RayAabb,
    keys: Keys,
    reorder: GpuReorder,
    shadow_rays: ShadowRays,
    texture_fetch: TextureFetch,
    shade_lit: ShadeLit,
}

/// The passes that ran, with per-name sums (the skipped ones are the
/// frame's [`PassPlan`]'s).
#[derive(Default)]
struct Log {
    passes: Vec<PassReport>,
}

impl Log {
    fn add(&mut self, name: &str, ms: f64, items: u64) {
        match self.passes.iter_mut().find(|p| p.name == name) {
            Some(p) => {
                p.ms += ms;
                p.items += items;
            }
            None => self.passes.push(PassReport { name: name.to_string(), ms, items }),
        }
    }

    /// Adds a finished timer's entries, each under `rename(label)`.
    fn absorb(&mut self, entries: Vec<(String, f64, u64)>, rename: impl Fn(&str) -> String) {
        for (label, ms, items) in entries {
            self.add(&rename(&label), ms, items);
        }
    }

    fn set_items(&mut self, name: &str, items: u64) {
        if let Some(p) = self.passes.iter_mut().find(|p| p.name == name) {
            p.items = items;
        }
    }

    fn ms(&self, name: &str) -> f64 {
        self.passes.iter().filter(|p| p.name == name).map(|p| p.ms).sum()
    }
}

fn same(label: &str) -> String {
    label.to_string()
}

/// What a frame needs besides the renderer: sizes and per-frame buffers.
struct FrameBuffers {
    params: AoParams,
    halton: wgpu::Buffer,
    points: wgpu::Buffer,
    hit_of_pixel: wgpu::Buffer,
    visible: wgpu::Buffer,
    counters: wgpu::Buffer,
    width: u32,
    height: u32,
    intersector: Intersector,
}

impl GpuRenderer {
    /// Builds the BVH of `scene` (with `rayorder_accel`), uploads it with
    /// the scene's triangles and materials, compiles every kernel and runs
    /// a tiny warm-up frame of every order and sort, so that the driver's
    /// first-dispatch compilation is not in a timed frame. A scene the BVH
    /// builder refuses (empty, too many triangles) is a [`GpuError::Accel`].
    pub fn new(ctx: &GpuContext, scene: &Scene) -> Result<Self, GpuError> {
        let bvh = Bvh::build(scene)?;
        let surface = surface_triangles(scene);
        // Texturing is off (spec section 5): the base colour is the albedo.
        let albedo: Vec<[f32; 4]> =
            scene.materials.iter().map(|m| [m.base_color[0], m.base_color[1], m.base_color[2], 0.0]).collect();
        let materials = albedo.len() as u32;
        let albedo = if albedo.is_empty() { vec![[0.8, 0.8, 0.8, 0.0]] } else { albedo };
        let surface_buf = if surface.is_empty() {
            storage_init(ctx, "surface", &[SurfaceTriangle::default()])
        } else {
            check_binding(ctx, "surface triangles", surface.len() as u64 * 96)?;
            storage_init(ctx, "surface", &surface)
        };
        let k = Kernels {
            primary: PrimaryRays::new(ctx)?,
            closest: ClosestHit::new(ctx)?,
            compact: CompactHits::new(ctx)?,
            scan: ExclusiveScan::new(ctx)?,
            hit_points: HitPoints::new(ctx)?,
            ray_gen: AoRayGen::new(ctx)?,
            gather: GatherRays::new(ctx)?,
            any_hit: AnyHit::new(ctx)?,
            accumulate: AoAccumulate::new(ctx)?,
            shade: Shade::new(ctx)?,
            aabb: RayAabb::new(ctx)?,
            keys: Keys::new(ctx)?,
            reorder: GpuReorder::new(ctx)?,
            shadow_rays: ShadowRays::new(ctx)?,
            texture_fetch: TextureFetch::new(ctx)?,
            shade_lit: ShadeLit::new(ctx)?,
        };
        let lights = gpu_lights(scene)?;
        let lights = if lights.is_empty() { vec![GpuLight::default()] } else { lights };
        let atlas = texture_atlas(scene);
        check_binding(ctx, "texture atlas", atlas.texels.len() as u64 * 4)?;
        let texture_counts = (atlas.materials.len() as u32, atlas.textures.len() as u32);
        let uvs = triangle_uvs(scene);
        check_binding(ctx, "triangle UVs", uvs.len() as u64 * 32)?;
        // Every bound array holds at least one record (wgpu's minimum binding size).
        let textures = TextureBuffers {
            materials: storage_init(ctx, "texture materials", &at_least_one(atlas.materials)),
            textures: storage_init(ctx, "texture table", &at_least_one(atlas.textures)),
            texels: storage_init(ctx, "texture atlas", &at_least_one(atlas.texels)),
            lut: storage_init(ctx, "sRGB decode table", &srgb_decode_table()),
            uvs: storage_init(ctx, "triangle UVs", &at_least_one(uvs)),
        };
        let renderer = GpuRenderer {
            ctx: ctx.clone(),
            scene_name: scene.name.clone(),
            triangles: scene.triangles.len() as u64,
            dropped_triangles: scene.report.dropped_triangles as u64,
            diagonal: scene.bounds().diagonal(),
            bvh_build_ms: bvh.stats().build_ms,
            bvh: GpuBvh::upload(ctx, &bvh)?,
            surface: surface_buf,
            albedo: storage_init(ctx, "albedo", &albedo),
            materials,
            max_batch_rays: (ctx.max_binding_bytes() / RAY_BYTES).min(u32::MAX as u64) as u32,
            lights: storage_init(ctx, "lights", &lights),
            textures,
            texture_counts,
            plan_scene: plan_scene(scene, true),
            k,
            warm_camera: scene.camera_or_framed(),
        };
        // Uploads run outside a frame's error scopes: surface their errors.
        ctx.check_errors("the scene upload")?;
        renderer.warm_up(&renderer.warm_camera)?;
        Ok(renderer)
    }

    /// For tests: traces at most `rays` AO rays per batch (at least 1; a
    /// `static-3d` batch still holds at least one sample of every hit
    /// pixel), so that small frames run the batching path.
    #[doc(hidden)]
    pub fn with_max_batch_rays(mut self, rays: u32) -> Self {
        self.max_batch_rays = rays.max(1);
        self
    }

    /// Rebuilds the `any_hit` pass of the 1-D orders (`static-1d` and the
    /// sorted orders) with `size` threads per work group (default
    /// [`AnyHit::WORKGROUP`], the paper's 128), for the paper's Figure 3
    /// (trace time against work-group size); warms the new pipeline up so
    /// the next frame's timing does not include its compilation. `static-3d`
    /// keeps its 8 x 16 x 1 layout.
    pub fn set_any_hit_workgroup_size(&mut self, size: u32) -> Result<(), GpuError> {
        if size == self.k.any_hit.workgroup_size() {
            return Ok(());
        }
        self.k.any_hit = AnyHit::with_workgroup_size(&self.ctx, size)?;
        let probe = FrameSettings { width: 8, height: 8, spp: 1, ..Default::default() };
        self.render(&self.warm_camera, &probe).map(|_| ())
    }

    /// The `any_hit` work-group size of the 1-D orders.
    pub fn any_hit_workgroup_size(&self) -> u32 {
        self.k.any_hit.workgroup_size()
    }

    /// The most AO rays per trace batch.
    pub fn max_batch_rays(&self) -> u32 {
        self.max_batch_rays
    }

    /// The device context.
    pub fn context(&self) -> &GpuContext {
        &self.ctx
    }

    /// Renders 8 x 8 x 1 spp frames of every order and sort (both
    /// scramble settings share kernels), so every pipeline has run once.
    fn warm_up(&self, camera: &Camera) -> Result<(), GpuError> {
        for order in Order::ALL {
            let sorts: &[SortAlgorithm] =
                if order.is_dynamic() { &SortAlgorithm::ALL } else { &[SortAlgorithm::Radix] };
            for &sort in sorts {
                // Textures on: a textured scene's texture_fetch warms up too.
                let settings =
                    FrameSettings { width: 8, height: 8, spp: 1, order, sort, textures: true, ..Default::default() };
                self.render(camera, &settings)?;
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
    pub fn render(&self, camera: &Camera, settings: &FrameSettings) -> Result<Frame, GpuError> {
        let device = &self.ctx.device;
        // A poll runs pending callbacks, the device-lost one among them.
        let _ = device.poll(wgpu::PollType::Poll);
        self.ctx.check_lost("the start of a frame")?;
        let oom = device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let validation = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let result = self.render_frame(camera, settings);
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

    /// Refuses a frame stage whose buffers need more than the context's
    /// memory budget, before they are made (`what` names the stage).
    fn check_memory(&self, what: &str, parts: &[(&str, u64)]) -> Result<(), GpuError> {
        let Some((budget, source)) = self.ctx.memory_budget() else { return Ok(()) };
        let need: u64 = parts.iter().map(|p| p.1).sum::<u64>() + self.resident_bytes();
        if need > budget {
            let list: Vec<String> = parts.iter().map(|(n, b)| format!("{n} {b}")).collect();
            return Err(GpuError::Limits(format!(
                "frame too large for this device's memory: {what} needs {need} bytes ({}, plus {} bytes of scene \
                 buffers), more than the {budget} bytes available ({source})",
                list.join(", "),
                self.resident_bytes()
            )));
        }
        Ok(())
    }

    /// Bytes of the scene's buffers (BVH, surface triangles, albedo).
    fn resident_bytes(&self) -> u64 {
        self.bvh.nodes().size() + self.bvh.triangles().size() + self.surface.size() + self.albedo.size()
    }

    fn render_frame(&self, camera: &Camera, settings: &FrameSettings) -> Result<Frame, GpuError> {
        let ctx = &self.ctx;
        settings.validate()?;
        let basis = camera.basis(settings.width, settings.height)?;
        let (width, height, spp) = (settings.width, settings.height, settings.spp);
        let radius = settings.radius_for(self.diagonal);
        if !(radius.is_finite() && radius > 0.0) {
            return Err(GpuError::Limits(format!("AO radius {radius} must be finite and greater than 0")));
        }
        let pixels64 = width as u64 * height as u64;
        let pixels = u32::try_from(pixels64)
            .map_err(|_| GpuError::Limits(format!("{width}x{height} pixels do not fit u32 pixel indices")))?;
        let start = Instant::now();
        let mut log = Log::default();
        // Stage 1's buffers, per pixel: ray 32, hit 16, flag/offset 4,
        // hit list 4, hit map 4, AO 4, RGB 12 (the allocations below).
        self.check_memory("stage 1 (primary rays and hits)", &[("per-pixel buffers", pixels64 * 76)])?;

        // Stage 1: primary rays, closest hit, compaction.
        let rays = self.buffer("primary rays", pixels64, RAY_BYTES)?;
        let hits = self.buffer("primary hits", pixels64, std::mem::size_of::<PrimaryHit>() as u64)?;
        let offsets = self.buffer("hit flags and offsets", pixels64, 4)?;
        let hit_pixels = self.buffer("hit pixel list", pixels64, 4)?;
        let hit_of_pixel = self.buffer("hit map", pixels64, 4)?;
        let ao = self.buffer("AO image", pixels64, 4)?;
        let rgb = self.buffer("RGB image", pixels64, 12)?;
        let total = storage(ctx, "hit count", 16);
        let mut timer = PassTimer::new(ctx);
        self.k.primary.record(ctx, &mut timer, &basis, &rays);
        self.k.closest.record(
            ctx,
            &mut timer,
            self.bvh.nodes(),
            self.bvh.triangles(),
            &rays,
            pixels,
            &hits,
            settings.intersector,
        )?;
        self.k.compact.record_flags(ctx, &mut timer, &hits, &offsets, pixels);
        self.k.scan.record(ctx, &mut timer, &offsets, &offsets, pixels, &total);
        self.k.compact.record_scatter(ctx, &mut timer, &hits, &offsets, &hit_pixels, &hit_of_pixel, pixels);
        log.absorb(timer.finish()?, |l| match l {
            "compact_hits_flags" | "compact_hits_scatter" | "scan" => "compact_hits".into(),
            _ => l.into(),
        });
        log.set_items("compact_hits", pixels64);
        let hit_count = read_buffer::<u32>(ctx, &total, 1)?.first().copied().unwrap_or(0);
        drop(offsets);
        // The plan once the hit pixels are known (spec section 6).
        let plan = PassPlan::build(settings, self.plan_scene, Some(hit_count as u64));

        // Stage 2 and 3: what stays of stage 1 (hit map, AO, RGB: 20 B a
        // pixel), the hit points, and the AO stage's largest buffers.
        let slots64 = hit_count as u64 * spp as u64;
        let batch64 = slots64.min(self.max_batch_rays as u64);
        let sort_bytes = match settings.order {
            // values, keys (one or six words), the sort's double buffers and
            // the permutation; csd's blocks fit in the same.
            Order::Hash192 => slots64 * (4 + 24 + 28 + 4),
            Order::Hash32 | Order::Csd32 => slots64 * (4 + 4 + 8 + 4 + 12),
            Order::Static1d | Order::Static3d => 0,
        };
        self.check_memory(
            "the AO stage",
            &[
                ("per-pixel images", pixels64 * 20),
                ("hit points", hit_count as u64 * (std::mem::size_of::<HitPoint>() as u64 + 4)),
                ("hit albedo", hit_count as u64 * 16),
                ("AO ray batch", batch64 * (RAY_BYTES + 4)),
                ("sort buffers", sort_bytes),
            ],
        )?;

        // Stage 2: hit points, texture fetch.
        let points = self.buffer("hit points", hit_count as u64, std::mem::size_of::<HitPoint>() as u64)?;
        let hit_albedo = self.buffer("hit albedo", hit_count as u64, 16)?;
        let texture_counter = storage(ctx, "texel counter", 16);
        let mut timer = PassTimer::new(ctx);
        if plan.runs("hit_points") {
            self.k.hit_points.record(ctx, &mut timer, &self.surface, &hits, &rays, &hit_pixels, &points, hit_count);
        }
        if plan.runs("texture_fetch") {
            timer.encoder().clear_buffer(&texture_counter, 0, None);
            let tp = TextureParams {
                count: hit_count,
                materials: self.texture_counts.0,
                textures: self.texture_counts.1,
                _pad: 0,
            };
            let k = &self.k.texture_fetch;
            k.record(ctx, &mut timer, &tp, &self.textures, &hits, &hit_pixels, &points, &hit_albedo, &texture_counter);
        }
        let visible = self.buffer("visible counts", hit_count as u64, 4)?;
        let counters = storage(ctx, "counters", 16);
        self.k.accumulate.clear(&mut timer, &visible, &counters);
        log.absorb(timer.finish()?, same);
        drop((rays, hits, hit_pixels));

        // Stage 3: AO rays.
        let params = AoParams { spp, scramble: settings.scramble as u32, radius, hit_count };
        let slots = hit_count as u64 * spp as u64;
        if slots > u32::MAX as u64 {
            return Err(GpuError::Limits(format!(
                "{hit_count} hit pixels x {spp} samples = {slots} ray slots do not fit u32 slot indices"
            )));
        }
        let halton = halton_table(spp.max(1));
        let fb = FrameBuffers {
            params,
            halton: storage_init(ctx, "halton", &halton),
            points,
            hit_of_pixel,
            visible,
            counters,
            width,
            height,
            intersector: settings.intersector,
        };
        let mut reorder_ms = ReorderTimes::default();
        if report::ao_skip_reason(spp, hit_count as u64).is_none() {
            match settings.order {
                Order::Static1d => self.trace_static_1d(&fb, &mut log)?,
                Order::Static3d => self.trace_static_3d(&fb, &mut log)?,
                order => {
                    self.trace_sorted(&fb, RaySet::Ao, order, settings.sort, settings.key, &mut log, &mut reorder_ms)?
                }
            }
        }

        // Stage 3b: shadow rays (docs/spec-extensions.md E2).
        let light_count = self.plan_scene.lights;
        let shadow_slots = hit_count as u64 * light_count as u64;
        if shadow_slots > u32::MAX as u64 {
            return Err(GpuError::Limits(format!(
                "{hit_count} hit pixels x {light_count} lights = {shadow_slots} shadow rays do not fit u32 slot indices"
            )));
        }
        let shadow = ShadowParams {
            hit_count,
            light_count,
            light_major: (settings.order == Order::Static3d) as u32,
            first: 0,
            count: shadow_slots as u32,
            _pad: [0; 3],
        };
        let shadow_occluded = self.buffer("shadow occluded flags", shadow_slots, 4)?;
        let mut shadow_reorder_ms = ReorderTimes::default();
        let shadow_cast = if plan.runs("shadow_rays") {
            self.trace_shadows(&fb, &shadow, settings, &shadow_occluded, &mut log, &mut shadow_reorder_ms)?
        } else {
            0
        };

        // Stage 4: shading and readback.
        let mut timer = PassTimer::new(ctx);
        if plan.runs("shade_lit") {
            let shade = ShadeLitParams {
                background: settings.background,
                pixels,
                materials: self.materials,
                textured: plan.runs("texture_fetch") as u32,
                ambient: AMBIENT,
                _pad: 0,
            };
            let buffers = ShadeLitBuffers {
                albedo: &self.albedo,
                hit_albedo: &hit_albedo,
                lights: &self.lights,
                points: &fb.points,
                visible: &fb.visible,
                shadow_occluded: &shadow_occluded,
                hit_of_pixel: &fb.hit_of_pixel,
                ao: &ao,
                rgb: &rgb,
            };
            self.k.shade_lit.record(ctx, &mut timer, &params, &shade, &shadow, &buffers);
        } else {
            let inputs = ShadeInputs { params, background: settings.background, materials: self.materials, pixels };
            self.k.shade.record(
                ctx,
                &mut timer,
                &inputs,
                &self.albedo,
                &fb.points,
                &fb.visible,
                &fb.hit_of_pixel,
                &ao,
                &rgb,
            );
        }
        log.absorb(timer.finish()?, same);
        let ao_image: Vec<f32> = read_buffer(ctx, &ao, pixels as usize)?;
        let rgb_image: Vec<[f32; 3]> = read_buffer(ctx, &rgb, pixels as usize)?;
        let ao_rays_cast = if slots > 0 { read_buffer::<u32>(ctx, &fb.counters, 1)?[0] as u64 } else { 0 };
        let texel_fetches =
            if plan.runs("texture_fetch") { read_buffer::<u32>(ctx, &texture_counter, 1)?[0] as u64 } else { 0 };
        let total_ms = start.elapsed().as_secs_f64() * 1e3;

        log.set_items("any_hit", ao_rays_cast);
        let trace_ms = log.ms("any_hit");
        let ao_mean = if pixels == 0 { 0.0 } else { ao_image.iter().map(|&a| a as f64).sum::<f64>() / pixels as f64 };
        let report = FrameReport {
            scene: self.scene_name.clone(),
            triangles: self.triangles,
            dropped_triangles: self.dropped_triangles,
            width,
            height,
            spp,
            radius,
            scramble: settings.scramble,
            order: settings.order.name().to_string(),
            sort: settings.sort.name().to_string(),
            intersector: settings.intersector.name().to_string(),
            key: settings.key.name(),
            backend: "gpu".to_string(),
            adapter: Some(AdapterReport {
                name: ctx.info.name.clone(),
                driver: format!("{} {}", ctx.info.driver, ctx.info.driver_info).trim().to_string(),
                backend: format!("{:?}", ctx.info.backend),
            }),
            sort_scope: "frame".to_string(),
            camera: *camera,
            primary_rays: pixels64,
            ao_rays: ao_rays_cast,
            ao_samples_below_surface: slots - ao_rays_cast,
            hit_pixels: hit_count as u64,
            bvh_build_ms: self.bvh_build_ms,
            passes: log.passes,
            skipped_passes: plan.skipped(),
            reorder_ms,
            trace_ms,
            total_ms,
            ao_mrays_per_s: if trace_ms > 0.0 { ao_rays_cast as f64 / (trace_ms * 1e3) } else { 0.0 },
            ao_mean,
            ao_checksum: ao_checksum(&ao_image),
            lights: light_count,
            shadow_rays: if plan.runs("shadow_rays") { shadow_slots } else { 0 },
            shadow_rays_cast: shadow_cast,
            shadow_order: rayorder_core::plan::shadow_order(settings, plan.runs("shadow_rays")),
            shadow_reorder_ms,
            textures: settings.textures,
            texel_fetches,
            plan: plan.passes,
        };
        Ok(Frame { width, height, ao: ao_image, rgb: rgb_image, report })
    }

    /// A storage buffer of `count` items of `item` bytes (at least one
    /// item), refused when it exceeds one storage binding.
    fn buffer(&self, label: &str, count: u64, item: u64) -> Result<wgpu::Buffer, GpuError> {
        let bytes = count * item;
        check_binding(&self.ctx, label, bytes)?;
        Ok(storage(&self.ctx, label, bytes.max(item)))
    }

    /// Rays per batch for `slots` slots.
    fn batch(&self, slots: u32) -> u32 {
        self.max_batch_rays.min(slots).max(1)
    }

    /// `static-1d`: per batch of slots, generate, trace, accumulate.
    fn trace_static_1d(&self, fb: &FrameBuffers, log: &mut Log) -> Result<(), GpuError> {
        let ctx = &self.ctx;
        let slots = fb.params.hit_count * fb.params.spp;
        let batch = self.batch(slots);
        let rays = self.buffer("AO ray batch", batch as u64, RAY_BYTES)?;
        let occluded = self.buffer("occluded flags", batch as u64, 4)?;
        let mut first = 0u32;
        while first < slots {
            let count = batch.min(slots - first);
            let mut timer = PassTimer::new(ctx);
            self.k.ray_gen.record_slots(ctx, &mut timer, &fb.params, &fb.halton, &fb.points, &rays, first, count);
            self.trace_batch(&mut timer, fb, &rays, &occluded, count)?;
            log.absorb(timer.finish()?, same);
            first += count;
        }
        Ok(())
    }

    /// The shadow rays of every hit pixel and light (docs/spec-extensions.md
    /// E2) in batches of at most one binding of rays: per batch
    /// `shadow_rays` -> `any_hit` (linear, reported as `shadow_any_hit`),
    /// the flags landing in `occluded` at the batch's slots; the dynamic
    /// orders sort the shadow rays by their own keys first
    /// ([`GpuRenderer::trace_sorted`]). Returns the rays cast.
    fn trace_shadows(
        &self,
        fb: &FrameBuffers,
        shadow: &ShadowParams,
        settings: &FrameSettings,
        occluded: &wgpu::Buffer,
        log: &mut Log,
        times: &mut ReorderTimes,
    ) -> Result<u64, GpuError> {
        let ctx = &self.ctx;
        if settings.order.is_dynamic() {
            let counter = storage(ctx, "shadow ray counter", 16);
            let set = RaySet::Shadow { shadow, occluded, counter: &counter };
            self.trace_sorted(fb, set, settings.order, settings.sort, settings.key, log, times)?;
            let cast = read_buffer::<u32>(ctx, &counter, 1)?[0] as u64;
            log.set_items("shadow_any_hit", cast);
            return Ok(cast);
        }
        let slots = shadow.count;
        let batch = self.batch(slots);
        let rays = self.buffer("shadow ray batch", batch as u64, RAY_BYTES)?;
        let single = batch >= slots;
        let batch_flags = if single { None } else { Some(self.buffer("shadow flag batch", batch as u64, 4)?) };
        let counter = storage(ctx, "shadow ray counter", 16);
        let mut first = 0u32;
        while first < slots {
            let count = batch.min(slots - first);
            let params = ShadowParams { first, count, ..*shadow };
            let mut timer = PassTimer::new(ctx);
            if first == 0 {
                timer.encoder().clear_buffer(&counter, 0, None);
            }
            self.k.shadow_rays.record(ctx, &mut timer, &params, &self.lights, &fb.points, &rays, &counter);
            let flags = batch_flags.as_ref().unwrap_or(occluded);
            self.k.any_hit.record_linear(
                ctx,
                &mut timer,
                self.bvh.nodes(),
                self.bvh.triangles(),
                &rays,
                count,
                flags,
                fb.intersector,
            )?;
            if let Some(b) = &batch_flags {
                timer.encoder().copy_buffer_to_buffer(b, 0, occluded, first as u64 * 4, count as u64 * 4);
            }
            log.absorb(timer.finish()?, |l| if l == "any_hit" { "shadow_any_hit".into() } else { l.into() });
            first += count;
        }
        let cast = read_buffer::<u32>(ctx, &counter, 1)?[0] as u64;
        log.set_items("shadow_any_hit", cast);
        Ok(cast)
    }

    /// `any_hit` (linear) and `ao_accumulate` of one batch.
    fn trace_batch(
        &self,
        timer: &mut PassTimer<'_>,
        fb: &FrameBuffers,
        rays: &wgpu::Buffer,
        occluded: &wgpu::Buffer,
        count: u32,
    ) -> Result<(), GpuError> {
        let ctx = &self.ctx;
        let (nodes, tris) = (self.bvh.nodes(), self.bvh.triangles());
        self.k.any_hit.record_linear(ctx, timer, nodes, tris, rays, count, occluded, fb.intersector)?;
        self.k.accumulate.record(ctx, timer, rays, occluded, &fb.visible, &fb.counters, count);
        Ok(())
    }

    /// `static-3d`: per batch of samples, k-major generation, the 8 x 16 x 1
    /// grid trace, accumulation.
    fn trace_static_3d(&self, fb: &FrameBuffers, log: &mut Log) -> Result<(), GpuError> {
        let ctx = &self.ctx;
        let (hits, spp) = (fb.params.hit_count, fb.params.spp);
        let k_batch = (self.max_batch_rays / hits).clamp(1, spp);
        let batch = hits as u64 * k_batch as u64;
        let rays = self.buffer("AO ray batch", batch, RAY_BYTES)?;
        let occluded = self.buffer("occluded flags", batch, 4)?;
        let mut k0 = 0u32;
        while k0 < spp {
            let k_count = k_batch.min(spp - k0);
            let count = hits * k_count;
            let mut timer = PassTimer::new(ctx);
            self.k.ray_gen.record_k_major(ctx, &mut timer, &fb.params, &fb.halton, &fb.points, &rays, k0, k_count);
            let grid = Grid3d { width: fb.width, height: fb.height, hit_count: hits, k0, k_count };
            self.k.any_hit.record_grid_3d(
                ctx,
                &mut timer,
                self.bvh.nodes(),
                self.bvh.triangles(),
                &fb.hit_of_pixel,
                &rays,
                &occluded,
                grid,
                fb.intersector,
            )?;
            self.k.accumulate.record(ctx, &mut timer, &rays, &occluded, &fb.visible, &fb.counters, count);
            log.absorb(timer.finish()?, same);
            k0 += k_count;
        }
        Ok(())
    }

    /// `hash32`, `hash192`, `csd32`: keys of every slot of `set`, a
    /// whole-frame sort, then per trace batch gather (regenerate), trace,
    /// and accumulate (AO rays) or scatter the flags to their slots (shadow
    /// rays). Pass names of the shadow set start with `shadow_`.
    #[allow(clippy::too_many_arguments)]
    fn trace_sorted(
        &self,
        fb: &FrameBuffers,
        set: RaySet<'_>,
        order: Order,
        sort: SortAlgorithm,
        key: SortKey,
        log: &mut Log,
        times: &mut ReorderTimes,
    ) -> Result<(), GpuError> {
        let ctx = &self.ctx;
        let (slots, prefix) = match set {
            RaySet::Ao => (fb.params.hit_count * fb.params.spp, ""),
            RaySet::Shadow { shadow, .. } => (shadow.count, "shadow_"),
        };
        // Kernel labels under the set's pass names.
        let rename = |l: &str| -> String {
            match (set, l) {
                (RaySet::Ao, "gather_rays") => "gather".into(),
                (RaySet::Ao, _) => l.into(),
                (RaySet::Shadow { .. }, _) if l.starts_with("shadow_") => l.into(),
                (RaySet::Shadow { .. }, _) => format!("shadow_{l}"),
            }
        };
        let batch = self.batch(slots);
        let rays_label = if prefix.is_empty() { "AO ray batch" } else { "shadow ray batch" };
        let rays = self.buffer(rays_label, batch as u64, RAY_BYTES)?;
        let single_batch = batch >= slots;
        // Writes the rays of slots `first .. first + count` (slot order).
        let generate = |timer: &mut PassTimer<'_>, first: u32, count: u32| match set {
            RaySet::Ao => {
                self.k.ray_gen.record_slots(ctx, timer, &fb.params, &fb.halton, &fb.points, &rays, first, count)
            }
            RaySet::Shadow { shadow, counter, .. } => {
                if first == 0 {
                    timer.encoder().clear_buffer(counter, 0, None);
                }
                let params = ShadowParams { first, count, ..*shadow };
                self.k.shadow_rays.record(ctx, timer, &params, &self.lights, &fb.points, &rays, counter)
            }
        };

        // The ray AABB over every batch, then the one readback.
        let aabb = RayAabb::new_buffer(ctx);
        let mut first = 0u32;
        while first < slots {
            let count = batch.min(slots - first);
            let mut timer = PassTimer::new(ctx);
            generate(&mut timer, first, count);
            self.k.aabb.record(ctx, &mut timer, &rays, count, &aabb)?;
            log.absorb(timer.finish()?, rename);
            first += count;
        }
        let key_params = RayAabb::read_params(ctx, &aabb)?;

        // Whole-frame keys (and the slot ids the sort carries).
        // The 64-bit key of `hash32` (the key-precision study) uses the
        // 192-bit word layout, words 2..5 zero.
        let key64 = order == Order::Hash32 && key == SortKey::Key64;
        let wide = order == Order::Hash192 || key64;
        let key_name = match (order, key64) {
            (Order::Hash192, _) => "keys_hash192",
            (_, true) => "keys_hash64",
            _ => "keys_hash32",
        };
        let values = self.buffer(&format!("{prefix}sort values (slot ids)"), slots as u64, 4)?;
        let words: Vec<wgpu::Buffer> = if wide {
            (0..6)
                .map(|w| self.buffer(&format!("{prefix}192-bit key word {w}"), slots as u64, 4))
                .collect::<Result<_, _>>()?
        } else {
            vec![self.buffer(&format!("{prefix}32-bit keys"), slots as u64, 4)?]
        };
        let mut first = 0u32;
        while first < slots {
            let count = batch.min(slots - first);
            let mut timer = PassTimer::new(ctx);
            if !single_batch {
                generate(&mut timer, first, count);
            }
            if wide {
                let w = [&words[0], &words[1], &words[2], &words[3], &words[4], &words[5]];
                if key64 {
                    self.k.keys.record_hash64(ctx, &mut timer, &key_params, &rays, count, first, w, &values)?;
                } else {
                    self.k.keys.record_hash192(ctx, &mut timer, &key_params, &rays, count, first, w, &values)?;
                }
            } else {
                let keys = &words[0];
                self.k.keys.record_split32(ctx, &mut timer, &key_params, key, &rays, count, first, keys, &values)?;
            }
            log.absorb(timer.finish()?, rename);
            first += count;
        }

        // The whole-frame sort.
        let mut timer = PassTimer::new(ctx);
        let perm = match order {
            Order::Hash192 => {
                let w = [&words[0], &words[1], &words[2], &words[3], &words[4], &words[5]];
                self.k.reorder.order_hash192(ctx, &mut timer, w, &values, slots, sort)?
            }
            Order::Csd32 => self.k.reorder.order_csd32(ctx, &mut timer, &words[0], &values, slots, sort)?,
            _ if key64 => {
                let w = [&words[0], &words[1], &words[2], &words[3], &words[4], &words[5]];
                self.k.reorder.order_hash64(ctx, &mut timer, w, &values, slots, sort)?
            }
            _ => self.k.reorder.order_hash32(ctx, &mut timer, &words[0], &values, slots, sort)?,
        };
        let sort_entries = timer.finish()?;
        let sort_name = format!("{prefix}sort_{}", sort.name());
        match order {
            Order::Csd32 => {
                let csd_sort = format!("csd_sort_{}", sort.name());
                log.absorb(sort_entries, |l| format!("{prefix}{}", csd_phase(l, &csd_sort)));
                let names = ["csd_compress", csd_sort.as_str(), "csd_decompress"].map(|n| format!("{prefix}{n}"));
                for name in &names {
                    log.set_items(name, slots as u64);
                }
                let phases = names.each_ref().map(|n| log.ms(n));
                times.csd = Some(phases.iter().sum());
                times.csd_phases = Some(phases);
            }
            _ => {
                log.absorb(sort_entries, |_| sort_name.clone());
                log.set_items(&sort_name, slots as u64);
                times.sort = Some(log.ms(&sort_name));
            }
        }
        drop(words);
        drop(values);
        times.keys = Some(log.ms(&format!("{prefix}ray_aabb")) + log.ms(&format!("{prefix}{key_name}")));

        // Trace batches in the sorted order.
        let flags = self.buffer(&format!("{prefix}occluded flags"), batch as u64, 4)?;
        let mut first = 0u32;
        while first < slots {
            let count = batch.min(slots - first);
            let mut timer = PassTimer::new(ctx);
            match set {
                RaySet::Ao => {
                    let (params, halton, points) = (&fb.params, &fb.halton, &fb.points);
                    self.k.gather.record(ctx, &mut timer, params, halton, points, &perm, &rays, first, count);
                    self.trace_batch(&mut timer, fb, &rays, &flags, count)?;
                }
                RaySet::Shadow { shadow, occluded, .. } => {
                    let params = ShadowParams { first, count, ..*shadow };
                    let (lights, points) = (&self.lights, &fb.points);
                    self.k.shadow_rays.record_gather(ctx, &mut timer, &params, lights, points, &perm, &rays);
                    let (nodes, tris) = (self.bvh.nodes(), self.bvh.triangles());
                    let k = &self.k.any_hit;
                    k.record_linear(ctx, &mut timer, nodes, tris, &rays, count, &flags, fb.intersector)?;
                    self.k.shadow_rays.record_scatter(ctx, &mut timer, count, &rays, &flags, occluded);
                }
            }
            log.absorb(timer.finish()?, rename);
            first += count;
        }
        times.gather = Some(log.ms(&format!("{prefix}gather")));
        times.total = times.keys.unwrap_or(0.0)
            + times.sort.unwrap_or(0.0)
            + times.csd.unwrap_or(0.0)
            + times.gather.unwrap_or(0.0);
        Ok(())
    }
}

/// The rays a sorted trace orders (`GpuRenderer::trace_sorted`).
#[derive(Clone, Copy)]
enum RaySet<'a> {
    /// The AO rays (slot `h * N + k`), accumulated into `visible`.
    Ao,
    /// The shadow rays (extension E2, pixel-major slots), their flags
    /// scattered into `occluded` by slot; `counter[0]` counts the rays cast.
    Shadow { shadow: &'a ShadowParams, occluded: &'a wgpu::Buffer, counter: &'a wgpu::Buffer },
}

/// The csd phase a label of `GpuReorder::order_csd32` belongs to
/// (`csd_compress`, `csd_sort_*` and its `_pad`, `csd_decompress`).
fn csd_phase(label: &str, csd_sort: &str) -> String {
    match label {
        "csd_compress" | "csd_decompress" => label.to_string(),
        _ => csd_sort.to_string(),
    }
}

/// `v`, or one default record when it is empty.
fn at_least_one<T: Default>(mut v: Vec<T>) -> Vec<T> {
    if v.is_empty() {
        v.push(T::default());
    }
    v
}

/// Refuses a buffer larger than one storage binding.
fn check_binding(ctx: &GpuContext, label: &str, bytes: u64) -> Result<(), GpuError> {
    let limit = ctx.max_binding_bytes();
    if bytes > limit {
        return Err(GpuError::Limits(format!(
            "frame too large for this device: the {label} buffer needs {bytes} bytes, more than one storage \
             binding allows ({limit} bytes)"
        )));
    }
    Ok(())
}

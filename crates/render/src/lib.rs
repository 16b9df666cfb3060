//! # rayorder-render
//!
//! The CPU reference frame renderer of the render spec. It runs the same
//! staged pipeline as the GPU (paper Figure 5) from the CPU twins in
//! [`rayorder_core::passes`]: primary rays, closest hit, compaction of hit
//! pixels, hit frames, AO ray generation, reordering in the chosen order,
//! any-hit AO traversal of the rays *in that order*, accumulation and
//! shading. Each pass is timed, and the frame's [`report::FrameReport`] lists what
//! ran and what was skipped.
//!
//! ```
//! use rayorder_core::settings::{FrameSettings, Order};
//! use rayorder_render::Renderer;
//!
//! let scene = rayorder_scene::builtin::build("corner").unwrap();
//! let renderer = Renderer::new(&scene).unwrap();
//! let settings = FrameSettings { width: 32, height: 24, spp: 4, order: Order::Hash32, ..Default::default() };
//! let frame = renderer.render(&scene.camera_or_framed(), &settings).unwrap();
//! assert_eq!(frame.ao.len(), 32 * 24);
//! println!("AO mean {}", frame.report.ao_mean);
//! ```

#![warn(missing_docs)]

mod backend;
mod destination;
pub mod output;

use backend::CpuBackend;
use rayorder_accel::SceneBvh;
use rayorder_core::auto::{self, AutoChoice, CostModel, Probe, ResolvedModel};
use rayorder_core::camera::{Camera, CameraError};
use rayorder_core::coherence::{lockstep_stats, LockstepStats};
use rayorder_core::layout::{AoRay, SurfaceTriangle};
use rayorder_core::light::{GpuLight, LightError};
use rayorder_core::schedule::engine::{execute, FrameJob, RendererInfo, TileProgress};
use rayorder_core::schedule::tiles::TileLimits;
use rayorder_core::schedule::{Schedule, ScheduleError};
use rayorder_core::settings::{BvhLayout, FrameSettings, SettingsError};
use rayorder_core::texture::TriangleUv;
use rayorder_scene::records::{gpu_lights, scene_info, surface_triangles, texture_atlas, triangle_uvs, TextureAtlas};
use rayorder_scene::Scene;
use std::sync::OnceLock;

pub use rayorder_core::report;
pub use rayorder_core::schedule::engine::Frame;
/// The scene records both renderers read (moved to `rayorder_scene::records`).
pub use rayorder_scene::records;

/// The most rays per trace batch by default: one 128 MiB binding of
/// 32-byte rays, the GPU pipeline's batch on lavapipe and WebGPU's limits,
/// so that both renderers plan the same tiles and batches for a frame.
pub const DEFAULT_BATCH_RAYS: u32 = (128 << 20) / 32;

/// What bounds a tile of the CPU renderer (its default batch, no binding
/// limit; the memory budget is the settings'): for planning a frame's
/// tiles before the renderer exists.
pub fn tile_limits() -> TileLimits {
    TileLimits {
        max_binding_bytes: u64::MAX,
        max_batch_rays: DEFAULT_BATCH_RAYS,
        fused_trace: false,
        device_memory: None,
    }
}

/// Why a frame could not be rendered.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// The settings are outside the stated limits.
    #[error(transparent)]
    Settings(#[from] SettingsError),
    /// The camera cannot produce rays.
    #[error(transparent)]
    Camera(#[from] CameraError),
    /// The BVH could not be built.
    #[error(transparent)]
    Accel(#[from] rayorder_accel::AccelError),
    /// The ray order could not be built.
    #[error(transparent)]
    Order(#[from] rayorder_core::order::OrderError),
    /// A light of the scene is malformed (extension E1).
    #[error(transparent)]
    Light(#[from] LightError),
    /// `--order auto`'s probe of the frame failed (extension E9).
    #[error(transparent)]
    Probe(#[from] rayorder_core::auto::ProbeError),
    /// The frame has more pixels or ray slots than `u32` indices address.
    #[error("frame too large: {0}")]
    Schedule(#[from] ScheduleError),
}

/// A scene prepared for rendering: its BVH and the per-triangle data of
/// the hit-point and shading passes.
///
/// A renderer renders frames of either BVH layout (`FrameSettings::bvh`):
/// the layout it was made with is built by the constructor, the other the
/// first time a frame asks for it (outside the frame's timings), and both
/// are kept.
pub struct Renderer<'a> {
    scene: &'a Scene,
    /// One BVH per layout, in [`BvhLayout::ALL`] order, built on first use
    /// (boxed, like `effects`).
    bvhs: Box<[OnceLock<SceneBvh>; 2]>,
    /// Each layout's BVH-leaf table (extension E11), made on a leaf-key
    /// frame's first use and kept, as the GPU renderer keeps its upload.
    leaf_tables: Box<[OnceLock<Vec<u32>>; 2]>,
    surface: Vec<SurfaceTriangle>,
    albedo: Vec<[f32; 3]>,
    /// Boxed so that a `Renderer` stays small beside a boxed GPU renderer.
    effects: Box<Effects>,
    max_batch_rays: u32,
    /// A dynamic order's trace reads its AO rays through the permutation.
    fused_trace: bool,
}

/// The scene data of the passes of docs/spec-extensions.md.
struct Effects {
    lights: Vec<GpuLight>,
    textures: TextureAtlas,
    uvs: Vec<TriangleUv>,
}

/// The schedule of a frame of `scene` with `settings`, before any pass
/// runs: its plan is what `rayorder render --plan` prints, and the passes
/// a frame runs are its plan's `run` entries, in order, on either backend.
pub fn plan(scene: &Scene, settings: &FrameSettings) -> Result<Schedule, ScheduleError> {
    Schedule::build(settings, scene_info(scene), None, u32::MAX)
}

impl<'a> Renderer<'a> {
    /// Builds the default layout's BVH ([`BvhLayout::default`]) and the
    /// per-triangle buffers of `scene`.
    pub fn new(scene: &'a Scene) -> Result<Self, RenderError> {
        Self::with_layout(scene, BvhLayout::default())
    }

    /// [`Renderer::new`] building `layout`'s BVH first (frames of the
    /// other layout build theirs when they first ask for it). A scene the
    /// BVH builder refuses (empty, too many triangles) is a
    /// [`RenderError::Accel`].
    pub fn with_layout(scene: &'a Scene, layout: BvhLayout) -> Result<Self, RenderError> {
        let bvhs: Box<[OnceLock<SceneBvh>; 2]> = Box::default();
        let _ = bvhs[layout_index(layout)].set(SceneBvh::build(scene, layout)?);
        let surface = surface_triangles(scene);
        // Texturing is not part of the spec's default (section 5): the
        // base colour alone is the albedo.
        let albedo = scene.materials.iter().map(|m| m.base_color).collect();
        let lights = gpu_lights(scene)?;
        let effects = Box::new(Effects { lights, textures: texture_atlas(scene), uvs: triangle_uvs(scene) });
        Ok(Renderer {
            scene,
            bvhs,
            leaf_tables: Box::default(),
            surface,
            albedo,
            effects,
            max_batch_rays: DEFAULT_BATCH_RAYS,
            fused_trace: false,
        })
    }

    /// For tests: traces at most `rays` rays per batch (at least 1), as the
    /// GPU pipeline does at one storage binding, so that both renderers run
    /// the same batched schedule.
    #[doc(hidden)]
    pub fn with_max_batch_rays(mut self, rays: u32) -> Self {
        self.max_batch_rays = rays.max(1);
        self
    }

    /// Traces a dynamic order's AO rays through the permutation (`any_hit`
    /// and `ao_accumulate`'s sorted entries, no `gather`; see
    /// [`rayorder_core::schedule::Schedule::build_with`]) when `on`; off by
    /// default, as on the GPU renderer.
    pub fn with_fused_trace(mut self, on: bool) -> Self {
        self.fused_trace = on;
        self
    }

    /// The BVH of `layout`, built now if no frame has used it yet.
    pub fn bvh(&self, layout: BvhLayout) -> Result<&SceneBvh, RenderError> {
        let cell = &self.bvhs[layout_index(layout)];
        if let Some(bvh) = cell.get() {
            return Ok(bvh);
        }
        let built = SceneBvh::build(self.scene, layout)?;
        Ok(cell.get_or_init(|| built))
    }

    /// The leaf id of every scene triangle in `bvh`, one of this
    /// renderer's BVHs ([`rayorder_core::leaf_key::leaf_table`]), made on
    /// first use: a tiled frame's key steps, one a tile, share it.
    pub(crate) fn leaf_table(&self, bvh: rayorder_core::bvh::BvhRef<'_>) -> &[u32] {
        self.leaf_tables[layout_index(bvh.layout())]
            .get_or_init(|| rayorder_core::leaf_key::leaf_table(bvh, self.scene.triangles.len()))
    }

    /// The layouts whose BVH is built.
    pub fn built_layouts(&self) -> Vec<BvhLayout> {
        BvhLayout::ALL.into_iter().filter(|&l| self.bvhs[layout_index(l)].get().is_some()).collect()
    }

    /// Renders one frame as the spec describes, tracing the AO rays in
    /// `settings.order`.
    pub fn render(&self, camera: &Camera, settings: &FrameSettings) -> Result<Frame, RenderError> {
        self.render_inspecting(camera, settings, None, None)
    }

    /// [`Renderer::render`], calling `progress` after each tile (a frame
    /// larger than the memory budget is rendered in tiles; extension
    /// E6).
    pub fn render_with_progress(
        &self,
        camera: &Camera,
        settings: &FrameSettings,
        progress: Option<&dyn Fn(TileProgress)>,
    ) -> Result<Frame, RenderError> {
        self.render_inspecting(camera, settings, None, progress)
    }

    /// Renders one frame in the order `--order auto` chooses (extension
    /// E9; `settings.order` is ignored), as the GPU renderer's
    /// `render_auto` does: [`Renderer::choose_order`], then
    /// [`Renderer::render`] in the chosen order, its report's `auto` and
    /// `reorder_ms.probe` filled in.
    pub fn render_auto(
        &self,
        camera: &Camera,
        settings: &FrameSettings,
        model: &ResolvedModel,
    ) -> Result<Frame, RenderError> {
        let (probe, choice) = self.choose_order(camera, settings, &model.model)?;
        let mut frame = self.render(camera, &FrameSettings { order: choice.order, ..*settings })?;
        auto::attach(&mut frame.report, choice, &probe, model);
        Ok(frame)
    }

    /// `--order auto`'s probe of the frame (the CPU twins of the frame's
    /// head on a few windows, a counted traversal of the layout's BVH with
    /// `model.lanes`-wide subgroups) and the order it chooses with `model`.
    pub fn choose_order(
        &self,
        camera: &Camera,
        settings: &FrameSettings,
        model: &CostModel,
    ) -> Result<(Probe, AutoChoice), RenderError> {
        let bvh = self.bvh(settings.bvh)?;
        let diagonal = self.scene.bounds().diagonal();
        Ok(auto::choose_order(bvh.view(), &self.surface, diagonal, camera, settings, model)?)
    }

    /// The [`LockstepStats`] of the frame's AO rays in `settings.order`
    /// traced by subgroups of each of `lanes` rays (the key-precision study
    /// of `rayorder bench`), and the frame. The statistics come from a
    /// second, counting traversal of the same rays in the order the frame's
    /// trace steps traced them: the pass timings exclude it, the frame's
    /// `total_ms` does not. Empty when the frame makes no AO ray.
    pub fn lockstep_stats(
        &self,
        camera: &Camera,
        settings: &FrameSettings,
        lanes: &[u32],
    ) -> Result<(Vec<LockstepStats>, Frame), RenderError> {
        let mut traced: Vec<AoRay> = Vec::new();
        let frame = self.render_inspecting(camera, settings, Some(&mut |rays| traced.extend_from_slice(rays)), None)?;
        let bvh = self.bvh(settings.bvh)?.view();
        let stats = if traced.is_empty() { Vec::new() } else { lockstep_stats(bvh, &traced, lanes) };
        Ok((stats, frame))
    }

    /// [`Renderer::render`], handing each trace batch's AO rays, in traced
    /// order, to `inspect` (if any).
    fn render_inspecting(
        &self,
        camera: &Camera,
        settings: &FrameSettings,
        inspect: Option<backend::Inspector<'_>>,
        progress: Option<&dyn Fn(TileProgress)>,
    ) -> Result<Frame, RenderError> {
        settings.validate()?;
        let basis = camera.basis(settings.width, settings.height)?;
        let radius = settings.radius_for(self.scene.bounds().diagonal());
        if !(radius.is_finite() && radius > 0.0) {
            return Err(SettingsError::BadRadius(radius).into());
        }
        // The layout's BVH, built before the frame (and its timings) starts.
        let bvh = self.bvh(settings.bvh)?;
        let stats = bvh.stats();
        let info = RendererInfo {
            scene: self.scene.name.clone(),
            triangles: self.scene.triangles.len() as u64,
            dropped_triangles: self.scene.report.dropped_triangles as u64,
            bvh: bvh.layout(),
            bvh_nodes: stats.nodes as u64,
            bvh_bytes: stats.bytes(),
            bvh_build_ms: stats.build_ms,
            backend: "cpu",
            adapter: None,
            warnings: self.scene.report.warnings.clone(),
        };
        let job = FrameJob {
            settings,
            camera,
            radius,
            scene: scene_info(self.scene),
            max_batch_rays: self.max_batch_rays,
            // Host memory has no binding limit; the budget bounds the tiles.
            max_binding_bytes: u64::MAX,
            device_memory: None,
            progress,
            fused_trace: self.fused_trace,
            info: &info,
            images_on_device: false,
        };
        let mut backend = CpuBackend::new(self, bvh.view(), settings, basis, radius, inspect);
        execute(&mut backend, &job)
    }
}

/// The slot of `layout` in a renderer's per-layout array ([`BvhLayout::ALL`] order).
fn layout_index(layout: BvhLayout) -> usize {
    BvhLayout::ALL.iter().position(|&l| l == layout).unwrap_or(0)
}

//! # rayorder-render
//!
//! The CPU reference frame renderer of the render spec. It runs the same
//! staged pipeline as the GPU (paper Figure 5) from the CPU twins in
//! [`rayorder_core::passes`]: primary rays, closest hit, compaction of hit
//! pixels, hit frames, AO ray generation, reordering in the chosen order,
//! any-hit AO traversal of the rays *in that order*, accumulation and
//! shading. Each pass is timed, and the frame's [`FrameReport`] lists what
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

pub mod output;
mod reorder;

use rayorder_accel::Bvh;
use rayorder_core::camera::{Camera, CameraError};
use rayorder_core::coherence::{lockstep_stats, LockstepStats};
use rayorder_core::layout::{AoParams, AoRay, HitPoint, PrimaryHit, SurfaceTriangle};
use rayorder_core::light::{GpuLight, LightError, ShadeLitParams, ShadowParams, AMBIENT};
use rayorder_core::passes;
use rayorder_core::plan::{PassPlan, PlanScene};
use rayorder_core::report::{ao_checksum, FrameReport, PassReport};
use rayorder_core::sampling::halton_table;
use rayorder_core::settings::Order;
use rayorder_core::settings::{FrameSettings, SettingsError};
use rayorder_core::texture::{pack_rgba8, srgb_decode_table, TexMaterial, TextureInfo, TriangleUv, NO_TEXTURE};
use rayorder_scene::Scene;
use std::time::Instant;

pub use rayorder_core::report;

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
    /// The frame's buffers would not fit in memory on this machine's
    /// address space (the slot count overflows).
    #[error("frame too large: {hits} hit pixels x {spp} samples overflows the ray buffer index")]
    TooManyRays {
        /// Hit pixels.
        hits: u64,
        /// Samples per pixel.
        spp: u32,
    },
}

/// A rendered frame: the AO image, the shaded image and the report.
#[derive(Clone, Debug)]
pub struct Frame {
    /// Image width.
    pub width: u32,
    /// Image height.
    pub height: u32,
    /// The AO term per pixel, `p = y * width + x` (spec section 4).
    pub ao: Vec<f32>,
    /// Shaded colour per pixel, linear RGB (spec section 5).
    pub rgb: Vec<[f32; 3]>,
    /// What ran, how long it took, and the checksum.
    pub report: FrameReport,
}

impl Frame {
    /// The shaded image as 8-bit sRGB RGB bytes (spec section 5).
    pub fn rgb8(&self) -> Vec<u8> {
        passes::encode_rgb8(&self.rgb)
    }
}

/// A scene prepared for rendering: its BVH and the per-triangle data of
/// the hit-point and shading passes.
pub struct Renderer<'a> {
    scene: &'a Scene,
    bvh: Bvh,
    surface: Vec<SurfaceTriangle>,
    albedo: Vec<[f32; 3]>,
    /// Boxed so that a `Renderer` stays small beside a boxed GPU renderer.
    effects: Box<Effects>,
}

/// The scene data of the passes of docs/spec-extensions.md.
struct Effects {
    lights: Vec<GpuLight>,
    textures: TextureAtlas,
    uvs: Vec<TriangleUv>,
}

/// Collects pass timings as the frame runs; the skipped passes come from
/// the frame's [`PassPlan`].
#[derive(Default)]
struct PassLog {
    passes: Vec<PassReport>,
}

impl PassLog {
    fn run<T>(&mut self, name: &str, items: u64, f: impl FnOnce() -> T) -> (T, f64) {
        let start = Instant::now();
        let out = f();
        let ms = start.elapsed().as_secs_f64() * 1e3;
        self.passes.push(PassReport { name: name.to_string(), ms, items });
        (out, ms)
    }
}

/// A scene's base-colour textures as the `texture_fetch` pass reads them
/// (extension E4): per material its base colour and texture index, per
/// texture its place in one atlas of packed RGBA8 texels.
#[derive(Clone, Debug, Default)]
pub struct TextureAtlas {
    /// One per scene material.
    pub materials: Vec<TexMaterial>,
    /// One per scene texture.
    pub textures: Vec<TextureInfo>,
    /// Every texture's texels, packed `r | g << 8 | b << 16 | a << 24`.
    pub texels: Vec<u32>,
}

/// The texture atlas of `scene`. A texture whose byte count does not match
/// its size, or a material's texture index past the list, is treated as no
/// texture.
pub fn texture_atlas(scene: &Scene) -> TextureAtlas {
    let mut atlas = TextureAtlas::default();
    let mut valid = Vec::with_capacity(scene.textures.len());
    for t in &scene.textures {
        let ok = t.width > 0 && t.height > 0 && t.rgba8.len() as u64 == t.width as u64 * t.height as u64 * 4;
        valid.push(ok);
        atlas.textures.push(TextureInfo {
            offset: atlas.texels.len() as u32,
            width: t.width.max(1),
            height: t.height.max(1),
            _pad: 0,
        });
        if ok {
            atlas.texels.extend(pack_rgba8(&t.rgba8));
        } else {
            atlas.texels.extend(std::iter::repeat_n(u32::MAX, (t.width.max(1) * t.height.max(1)) as usize));
        }
    }
    atlas.materials = scene
        .materials
        .iter()
        .map(|m| TexMaterial {
            base_color: m.base_color,
            texture: m.base_color_texture.filter(|&t| valid.get(t as usize) == Some(&true)).unwrap_or(NO_TEXTURE),
        })
        .collect();
    atlas
}

/// The corner UVs of every scene triangle, in scene order.
pub fn triangle_uvs(scene: &Scene) -> Vec<TriangleUv> {
    scene
        .triangles
        .iter()
        .map(|t| match t.uvs {
            Some(uv) => {
                TriangleUv { uv0: uv[0].to_array(), uv1: uv[1].to_array(), uv2: uv[2].to_array(), has_uvs: 1, _pad: 0 }
            }
            None => TriangleUv::default(),
        })
        .collect()
}

/// The scene's lights as the passes read them, each checked first.
pub fn gpu_lights(scene: &Scene) -> Result<Vec<GpuLight>, LightError> {
    scene.lights.iter().map(|l| l.validate().map(|()| l.to_gpu())).collect()
}

/// What the pass plan needs to know of `scene` (extension E5).
pub fn plan_scene(scene: &Scene, gpu: bool) -> PlanScene {
    PlanScene { lights: scene.lights.len() as u32, textured_materials: scene.textured_materials(), gpu }
}

/// The pass plan of a frame of `scene` with `settings`, before any pass
/// runs (what `rayorder render --plan` prints).
pub fn plan(scene: &Scene, settings: &FrameSettings, gpu: bool) -> PassPlan {
    PassPlan::build(settings, plan_scene(scene, gpu), None)
}

/// The scene triangles in the layout the hit-point pass reads.
pub fn surface_triangles(scene: &Scene) -> Vec<SurfaceTriangle> {
    scene
        .triangles
        .iter()
        .map(|t| {
            let n = t.normals.unwrap_or([glam::Vec3::ZERO; 3]);
            SurfaceTriangle {
                v0: t.positions[0].to_array(),
                material: t.material,
                v1: t.positions[1].to_array(),
                has_normals: t.normals.is_some() as u32,
                v2: t.positions[2].to_array(),
                n0: n[0].to_array(),
                n1: n[1].to_array(),
                n2: n[2].to_array(),
                ..Default::default()
            }
        })
        .collect()
}

impl<'a> Renderer<'a> {
    /// Builds the BVH and the per-triangle buffers of `scene`.
    pub fn new(scene: &'a Scene) -> Result<Self, RenderError> {
        let bvh = Bvh::build(scene)?;
        let surface = surface_triangles(scene);
        // Texturing is not part of the spec's default (section 5): the
        // base colour alone is the albedo.
        let albedo = scene.materials.iter().map(|m| m.base_color).collect();
        let lights = gpu_lights(scene)?;
        let effects = Box::new(Effects { lights, textures: texture_atlas(scene), uvs: triangle_uvs(scene) });
        Ok(Renderer { scene, bvh, surface, albedo, effects })
    }

    /// The BVH.
    pub fn bvh(&self) -> &Bvh {
        &self.bvh
    }

    /// Renders one frame as the spec describes, tracing the AO rays in
    /// `settings.order`.
    pub fn render(&self, camera: &Camera, settings: &FrameSettings) -> Result<Frame, RenderError> {
        self.render_inspecting(camera, settings, &mut |_| {})
    }

    /// The [`LockstepStats`] of the frame's AO rays in `settings.order`
    /// traced by subgroups of each of `lanes` rays (the key-precision study
    /// of `rayorder bench`), and the frame. The statistics come from a
    /// second, counting traversal of the same rays: the pass timings
    /// exclude it, the frame's `total_ms` does not. Empty when the frame
    /// makes no AO ray.
    pub fn lockstep_stats(
        &self,
        camera: &Camera,
        settings: &FrameSettings,
        lanes: &[u32],
    ) -> Result<(Vec<LockstepStats>, Frame), RenderError> {
        let mut stats = Vec::new();
        let frame = self.render_inspecting(camera, settings, &mut |rays| {
            stats = lockstep_stats(self.bvh.nodes(), self.bvh.triangles(), rays, lanes)
        })?;
        Ok((stats, frame))
    }

    /// [`Renderer::render`], handing the AO rays in traced order to
    /// `inspect` (not called when no AO ray is made).
    fn render_inspecting(
        &self,
        camera: &Camera,
        settings: &FrameSettings,
        inspect: &mut dyn FnMut(&[AoRay]),
    ) -> Result<Frame, RenderError> {
        settings.validate()?;
        let basis = camera.basis(settings.width, settings.height)?;
        let (width, height, spp) = (settings.width, settings.height, settings.spp);
        let pixels = width as usize * height as usize;
        let radius = settings.radius_for(self.scene.bounds().diagonal());
        if !(radius.is_finite() && radius > 0.0) {
            return Err(SettingsError::BadRadius(radius).into());
        }
        let mut log = PassLog::default();
        let frame_start = Instant::now();
        let plan_scene = plan_scene(self.scene, false);

        let mut rays = vec![AoRay::default(); pixels];
        log.run("primary_rays", pixels as u64, || passes::primary_rays(&basis, &mut rays));
        let mut hits = vec![PrimaryHit::NONE; pixels];
        log.run("closest_hit", pixels as u64, || {
            passes::closest_hit_with(self.bvh.nodes(), self.bvh.triangles(), &rays, &mut hits, settings.intersector)
        });
        let mut hit_of_pixel = vec![0u32; pixels];
        let mut hit_pixels = Vec::new();
        let (hit_count, _) =
            log.run("compact_hits", pixels as u64, || passes::compact_hits(&hits, &mut hit_of_pixel, &mut hit_pixels));
        let hit_count = hit_count as usize;
        // The plan once the hit pixels are known (spec section 6).
        let plan = PassPlan::build(settings, plan_scene, Some(hit_count as u64));
        let mut points = vec![HitPoint::default(); hit_count];
        if plan.runs("hit_points") {
            log.run("hit_points", hit_count as u64, || {
                passes::hit_points(&self.surface, &hits, &rays, &hit_pixels, &mut points)
            });
        }
        let mut hit_albedo = vec![[0f32; 4]; hit_count];
        let mut texel_fetches = 0;
        if plan.runs("texture_fetch") {
            let lut = srgb_decode_table();
            let t = &self.effects.textures;
            (texel_fetches, _) = log.run("texture_fetch", hit_count as u64, || {
                passes::texture_fetch(
                    &t.materials,
                    &t.textures,
                    &t.texels,
                    &lut,
                    &self.effects.uvs,
                    &hits,
                    &hit_pixels,
                    &points,
                    &mut hit_albedo,
                )
            });
        }
        drop(hits);

        let params = AoParams { spp, scramble: settings.scramble as u32, radius, hit_count: hit_count as u32 };
        let slots = (hit_count as u64).checked_mul(spp as u64).filter(|&s| s <= u32::MAX as u64);
        let slots = slots.ok_or(RenderError::TooManyRays { hits: hit_count as u64, spp })? as usize;
        let mut visible = vec![0u32; hit_count];
        let mut reorder_ms = report::ReorderTimes::default();
        let mut trace_ms = 0.0;
        let mut ao_rays_cast = 0u64;
        if report::ao_skip_reason(spp, hit_count as u64).is_none() {
            let halton = halton_table(spp);
            let mut ao_rays = vec![AoRay::default(); slots];
            log.run("ao_ray_gen", slots as u64, || passes::ao_ray_gen(&params, &halton, &points, &mut ao_rays));
            ao_rays_cast = ao_rays.iter().filter(|r| r.is_cast()).count() as u64;
            let ordered =
                reorder::reorder(settings, "", &ao_rays, spp, width, height, &hit_of_pixel, &mut log, &mut reorder_ms)?;
            let traced = ordered.as_deref().unwrap_or(&ao_rays);
            inspect(traced);
            let mut occluded = vec![0u32; slots];
            let (_, ms) = log.run("any_hit", ao_rays_cast, || {
                passes::any_hit_with(
                    self.bvh.nodes(),
                    self.bvh.triangles(),
                    traced,
                    &mut occluded,
                    settings.intersector,
                )
            });
            trace_ms = ms;
            log.run("ao_accumulate", slots as u64, || passes::ao_accumulate(traced, &occluded, &mut visible));
        }

        // Shadow rays (extension E2): one per light per hit pixel.
        let light_count = self.effects.lights.len() as u32;
        let shadow_slots = hit_count as u64 * light_count as u64;
        if shadow_slots > u32::MAX as u64 {
            return Err(RenderError::TooManyRays { hits: hit_count as u64, spp: light_count });
        }
        let shadow = ShadowParams {
            hit_count: hit_count as u32,
            light_count,
            light_major: (settings.order == Order::Static3d) as u32,
            first: 0,
            count: shadow_slots as u32,
            _pad: [0; 3],
        };
        let mut shadow_occluded = vec![1u32; shadow_slots as usize];
        let mut shadow_cast = 0u64;
        let mut shadow_reorder_ms = report::ReorderTimes::default();
        if plan.runs("shadow_rays") {
            let mut shadow_rays = vec![AoRay::default(); shadow_slots as usize];
            log.run("shadow_rays", shadow_slots, || {
                passes::shadow_rays(&shadow, &self.effects.lights, &points, &mut shadow_rays)
            });
            shadow_cast = shadow_rays.iter().filter(|r| r.is_cast()).count() as u64;
            // Dynamic orders sort the shadow rays by their own keys; the
            // static ones are the slot layout itself (`ShadowParams`).
            let sorted = if settings.order.is_dynamic() {
                reorder::reorder(
                    settings,
                    "shadow_",
                    &shadow_rays,
                    light_count,
                    width,
                    height,
                    &hit_of_pixel,
                    &mut log,
                    &mut shadow_reorder_ms,
                )?
            } else {
                None
            };
            let traced = sorted.as_deref().unwrap_or(&shadow_rays);
            let mut flags = vec![1u32; traced.len()];
            log.run("shadow_any_hit", shadow_cast, || {
                passes::any_hit_with(self.bvh.nodes(), self.bvh.triangles(), traced, &mut flags, settings.intersector)
            });
            if sorted.is_some() {
                log.run("shadow_scatter", shadow_slots, || {
                    passes::shadow_scatter(traced, &flags, &mut shadow_occluded)
                });
            } else {
                shadow_occluded = flags;
            }
        }

        let mut ao = vec![0f32; pixels];
        let mut rgb = vec![[0f32; 3]; pixels];
        if plan.runs("shade_lit") {
            let shade = ShadeLitParams {
                background: settings.background,
                pixels: pixels as u32,
                materials: self.albedo.len() as u32,
                textured: plan.runs("texture_fetch") as u32,
                ambient: AMBIENT,
                _pad: 0,
            };
            log.run("shade_lit", pixels as u64, || {
                passes::shade_lit(
                    &params,
                    &shade,
                    &shadow,
                    &self.albedo,
                    &hit_albedo,
                    &self.effects.lights,
                    &points,
                    &visible,
                    &shadow_occluded,
                    &hit_of_pixel,
                    &mut ao,
                    &mut rgb,
                )
            });
        } else {
            log.run("shade", pixels as u64, || {
                passes::shade(
                    &params,
                    &self.albedo,
                    settings.background,
                    &points,
                    &visible,
                    &hit_of_pixel,
                    &mut ao,
                    &mut rgb,
                )
            });
        }
        let total_ms = frame_start.elapsed().as_secs_f64() * 1e3;

        let below = if spp == 0 { 0 } else { slots as u64 - ao_rays_cast };
        let ao_mean = if pixels == 0 { 0.0 } else { ao.iter().map(|&a| a as f64).sum::<f64>() / pixels as f64 };
        let report = FrameReport {
            scene: self.scene.name.clone(),
            triangles: self.scene.triangles.len() as u64,
            dropped_triangles: self.scene.report.dropped_triangles as u64,
            width,
            height,
            spp,
            radius,
            scramble: settings.scramble,
            order: settings.order.name().to_string(),
            sort: settings.sort.name().to_string(),
            intersector: settings.intersector.name().to_string(),
            key: settings.key.name(),
            backend: "cpu".to_string(),
            adapter: None,
            sort_scope: "frame".to_string(),
            camera: *camera,
            primary_rays: pixels as u64,
            ao_rays: ao_rays_cast,
            ao_samples_below_surface: below,
            hit_pixels: hit_count as u64,
            bvh_build_ms: self.bvh.stats().build_ms,
            passes: log.passes,
            skipped_passes: plan.skipped(),
            reorder_ms,
            trace_ms,
            total_ms,
            ao_mrays_per_s: if trace_ms > 0.0 { ao_rays_cast as f64 / (trace_ms * 1e3) } else { 0.0 },
            ao_mean,
            ao_checksum: ao_checksum(&ao),
            lights: light_count,
            shadow_rays: if plan.runs("shadow_rays") { shadow_slots } else { 0 },
            shadow_rays_cast: shadow_cast,
            shadow_order: rayorder_core::plan::shadow_order(settings, plan.runs("shadow_rays")),
            shadow_reorder_ms,
            textures: settings.textures,
            texel_fetches,
            plan: plan.passes,
        };
        Ok(Frame { width, height, ao, rgb, report })
    }
}

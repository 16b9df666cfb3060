//! The one engine that runs a frame's [`Schedule`] on a [`Backend`]: the
//! GPU pipeline (`rayorder-gpu`) and the CPU reference renderer
//! (`rayorder-render`) implement the backend; the order of the passes,
//! the batching, the pass log and the [`FrameReport`] are written here
//! once.

use crate::camera::Camera;
use crate::passes;
use crate::report::{ao_checksum, AdapterReport, FrameReport, PassReport, ReorderTimes, TilingReport};
use crate::schedule::digest::OrderDigest;
use crate::schedule::tiles::{plan_tiles, TileLimits};
use crate::schedule::{shadow_order, Pass, Phase, RaySet, SceneInfo, Schedule, ScheduleError, Step};
use crate::settings::{BvhLayout, FrameSettings, OriginGrid, SortAlgorithm};
use crate::tile::TileRect;
use std::time::Instant;

/// A counter a backend reads back after the steps that write it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Counter {
    /// Pixels whose primary ray hit the scene (after `compact_hits`).
    HitPixels,
    /// AO rays cast (samples above the surface; after the AO stage).
    AoRaysCast,
    /// Shadow rays cast (after the shadow stage).
    ShadowRaysCast,
    /// Texels read by `texture_fetch`.
    TexelFetches,
    /// Digit passes the radix sorts of the frame ran (after the AO and
    /// shadow stages): the digits that vary in the keys each sorted.
    SortPasses,
}

/// A frame's AO image and linear RGB image, `p = y * width + x`.
pub type Images = (Vec<f32>, Vec<[f32; 3]>);

/// What runs the steps of a schedule: the GPU pipeline or the CPU
/// reference renderer.
pub trait Backend {
    /// The backend's error; schedule errors convert into it.
    type Error: From<ScheduleError>;

    /// Starts `tile` (frame coordinates): drops every buffer and all
    /// state of the previous tile, except the order digests, which go on
    /// over the tiles in the order they run. The steps that follow render
    /// the tile's pixels alone.
    fn begin_tile(&mut self, tile: &TileRect) -> Result<(), Self::Error>;

    /// Enters `phase`: frees the buffers no longer live and makes those
    /// that start in it, as `schedule.sizes` lists them (refusing what
    /// exceeds the device's limits before any is made).
    fn prepare(&mut self, phase: Phase, schedule: &Schedule) -> Result<(), Self::Error>;

    /// Runs (or records) one step.
    fn run(&mut self, step: &Step, schedule: &Schedule) -> Result<(), Self::Error>;

    /// Finishes every step run or recorded so far; returns the time of
    /// each, `(step id, ms)` (GPU timestamps, or wall time).
    fn submit(&mut self) -> Result<Vec<(usize, f64)>, Self::Error>;

    /// Reads a counter (after [`Backend::submit`]).
    fn read(&mut self, counter: Counter) -> Result<u64, Self::Error>;

    /// The current tile's AO image and linear RGB image, `p = y * width + x`
    /// within the tile; two empty images when the job's
    /// [`FrameJob::images_on_device`] is set and the backend put the AO
    /// where the caller asked on its device.
    fn images(&mut self) -> Result<Images, Self::Error>;

    /// The digests of the order the trace steps consumed, AO rays then
    /// shadow rays (`None` where the set was not traced or
    /// `FrameSettings::order_digest` is off); see [`super::digest`].
    fn order_digests(&mut self) -> Result<[Option<OrderDigest>; 2], Self::Error>;
}

/// A rendered frame: the AO image, the shaded image and the report.
#[derive(Clone, Debug)]
pub struct Frame {
    /// Image width: the frame's, or its region's (`--tile-rect`).
    pub width: u32,
    /// Image height: the frame's, or its region's.
    pub height: u32,
    /// The rectangle of the frame the images hold (the whole frame unless
    /// `FrameSettings::region` is set).
    pub region: TileRect,
    /// The AO term per pixel, `p = y * width + x` (contract section 4).
    pub ao: Vec<f32>,
    /// Shaded colour per pixel, linear RGB (contract section 5).
    pub rgb: Vec<[f32; 3]>,
    /// What ran, how long it took, and the checksum.
    pub report: FrameReport,
}

impl Frame {
    /// The shaded image as 8-bit sRGB RGB bytes (contract section 5).
    pub fn rgb8(&self) -> Vec<u8> {
        passes::encode_rgb8(&self.rgb)
    }
}

/// What the report says of the renderer and the scene.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RendererInfo {
    /// Scene name or path.
    pub scene: String,
    /// Triangles kept.
    pub triangles: u64,
    /// Triangles dropped at load as degenerate (contract section 1).
    pub dropped_triangles: u64,
    /// The BVH layout the frame traverses.
    pub bvh: BvhLayout,
    /// Nodes of that BVH.
    pub bvh_nodes: u64,
    /// Bytes of that BVH's node and triangle buffers.
    pub bvh_bytes: u64,
    /// Build time of that BVH in milliseconds.
    pub bvh_build_ms: f64,
    /// `cpu` or `gpu`.
    pub backend: &'static str,
    /// The GPU adapter (`gpu` only).
    pub adapter: Option<AdapterReport>,
    /// The scene loader's warnings.
    pub warnings: Vec<String>,
}

/// One frame to run: settings, camera, scene facts, batch size.
#[derive(Clone, Copy)]
pub struct FrameJob<'a> {
    /// The settings (already validated by the renderer).
    pub settings: &'a FrameSettings,
    /// The camera.
    pub camera: &'a Camera,
    /// The AO radius in use (contract section 4).
    pub radius: f32,
    /// What the schedule needs of the scene.
    pub scene: SceneInfo,
    /// The most rays per trace batch.
    pub max_batch_rays: u32,
    /// The largest storage binding of the renderer in bytes (`u64::MAX`
    /// where there is none): a tile's buffers must each fit one.
    pub max_binding_bytes: u64,
    /// The device memory left for frame buffers, where known (the tiles
    /// fit the smaller of it and the settings' budget).
    pub device_memory: Option<u64>,
    /// Called after each tile (per-tile progress; `None`: nobody asks).
    pub progress: Option<&'a dyn Fn(TileProgress)>,
    /// A dynamic order's trace reads its AO rays through the permutation
    /// (see [`Schedule::build_with`]).
    pub fused_trace: bool,
    /// Renderer and scene facts for the report.
    pub info: &'a RendererInfo,
    /// The backend leaves the AO image on its device (a GPU renderer's
    /// `render_to_buffer`): [`Backend::images`] returns two empty images,
    /// the frame's `ao` and `rgb` are empty, and the report has no AO
    /// mean or checksum (`ao_mean` NaN, `ao_checksum` [`AO_ON_DEVICE`]).
    pub images_on_device: bool,
}

/// The report's `ao_checksum` of a frame whose AO stayed on the device
/// ([`FrameJob::images_on_device`]): no image was read, so none is hashed.
pub const AO_ON_DEVICE: &str = "on-device";

/// A tile done, for a progress display.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TileProgress {
    /// Tiles done so far.
    pub done: usize,
    /// Tiles of the frame.
    pub total: usize,
    /// The tile just done.
    pub tile: TileRect,
    /// AO rays cast so far.
    pub ao_rays: u64,
}

/// The passes that ran, with per-name sums, in the order they first ran.
#[derive(Default)]
struct PassLog {
    passes: Vec<PassReport>,
}

impl PassLog {
    fn add(&mut self, name: &str, ms: f64, items: u64) {
        match self.passes.iter_mut().find(|p| p.name == name) {
            Some(p) => {
                p.ms += ms;
                p.items += items;
            }
            None => self.passes.push(PassReport { name: name.to_string(), ms, items }),
        }
    }

    fn ms(&self, pass: Pass) -> Option<f64> {
        let name = pass.name();
        self.passes.iter().find(|p| p.name == name).map(|p| p.ms)
    }

    fn set_items(&mut self, pass: Pass, items: u64) {
        let name = pass.name();
        if let Some(p) = self.passes.iter_mut().find(|p| p.name == name) {
            p.items = items;
        }
    }
}

/// Runs the steps of `phase` of `schedule`, submitting
/// at each batch end, into `log`.
fn run_phase<B: Backend>(
    backend: &mut B,
    schedule: &Schedule,
    phase: Phase,
    log: &mut PassLog,
) -> Result<(), B::Error> {
    backend.prepare(phase, schedule)?;
    let mut pending = false;
    for step in schedule.steps.iter().filter(|s| s.phase == phase) {
        // Log every step, so names appear in the order the steps run.
        log.add(&step.pass.name(), 0.0, step.items);
        backend.run(step, schedule)?;
        pending = true;
        if step.ends_batch {
            add_times(log, schedule, backend.submit()?);
            pending = false;
        }
    }
    if pending {
        add_times(log, schedule, backend.submit()?);
    }
    Ok(())
}

fn add_times(log: &mut PassLog, schedule: &Schedule, times: Vec<(usize, f64)>) {
    for (id, ms) in times {
        if let Some(step) = schedule.steps.get(id) {
            log.add(&step.pass.name(), ms, 0);
        }
    }
}

/// Where a ray set's reordering time went (the report's `reorder_ms`).
fn reorder_times(log: &PassLog, schedule: &Schedule, set: RaySet) -> ReorderTimes {
    let mut t = ReorderTimes::default();
    let sorted = schedule.plan.iter().any(|p| {
        p.run
            && (matches!(p.pass, Pass::Sort(s, Some(_)) | Pass::CsdCompress(s) | Pass::TileSort(s) if s == set)
                || (set == RaySet::Ao && p.pass == Pass::CoherentGen))
    });
    if !sorted {
        return t;
    }
    let sort = schedule.plan.iter().find_map(|p| match p.pass {
        Pass::Sort(s, Some(alg)) | Pass::CsdSort(s, alg) if s == set => Some(alg),
        _ => None,
    });
    // The AO set of a dynamic order keys from the hit frame (hit_aabb,
    // origin_histogram with the quantile grid, hit_keys); a set that has ray records keys its rays (ray_aabb, keys).
    let (aabb, key) = (Pass::RayAabb(set), Pass::Keys(set, Some(schedule.key)));
    let key_passes = match set {
        RaySet::Ao => vec![Pass::HitAabb, Pass::OriginHistogram, Pass::HitKeys(schedule.key), aabb, key],
        RaySet::Shadow => vec![aabb, key],
    };
    let keys: f64 = key_passes.into_iter().filter_map(|p| log.ms(p)).sum();
    t.keys = Some(keys);
    if schedule.runs(Pass::TileSort(set)) {
        // The tile sort is the order's sort (extension E8).
        t.sort = log.ms(Pass::TileSort(set));
    }
    if set == RaySet::Ao && schedule.runs(Pass::CoherentGen) {
        // Keys and sort in one pass: all of it counts as the sort (no
        // key pass ran, so `keys` above is 0).
        t.sort = log.ms(Pass::CoherentGen);
    }
    if let Some(alg) = sort {
        if schedule.runs(Pass::CsdCompress(set)) {
            let phases = [
                log.ms(Pass::CsdCompress(set)).unwrap_or(0.0),
                log.ms(Pass::CsdSort(set, alg)).unwrap_or(0.0),
                log.ms(Pass::CsdDecompress(set)).unwrap_or(0.0),
            ];
            t.csd = Some(phases.iter().sum());
            t.csd_phases = Some(phases);
        } else {
            t.sort = log.ms(Pass::Sort(set, Some(alg)));
        }
    }
    // `None` where the gather is fused into the trace (the AO set).
    t.gather = log.ms(Pass::Gather(set));
    t.total = t.keys.unwrap_or(0.0) + t.sort.unwrap_or(0.0) + t.csd.unwrap_or(0.0) + t.gather.unwrap_or(0.0);
    t
}

/// What a frame's counters add up to over its tiles.
#[derive(Default)]
struct Totals {
    hits: u64,
    ao_rays: u64,
    shadow_rays_cast: u64,
    texel_fetches: u64,
    sort_passes: Option<u64>,
}

/// Runs one tile on `backend`: the head of its schedule, its hit-pixel
/// count, the schedule of the rest, every phase and its counters; returns
/// the tile's AO and RGB images.
fn run_tile<B: Backend>(
    backend: &mut B,
    job: &FrameJob<'_>,
    tile: TileRect,
    log: &mut PassLog,
    totals: &mut Totals,
) -> Result<Images, B::Error> {
    let settings = job.settings;
    backend.begin_tile(&tile)?;
    let head = Schedule::build_tile(settings, tile, job.scene, None, job.max_batch_rays, job.fused_trace)?;
    run_phase(backend, &head, Phase::Head, log)?;
    let hits = backend.read(Counter::HitPixels)?;
    // The schedule once the hit pixels are known (contract section 6).
    let schedule = Schedule::build_tile(settings, tile, job.scene, Some(hits), job.max_batch_rays, job.fused_trace)?;
    for phase in &Phase::ALL[1..] {
        run_phase(backend, &schedule, *phase, log)?;
    }
    totals.hits += hits;
    if schedule.runs(Pass::AnyHit(RaySet::Ao)) {
        totals.ao_rays += backend.read(Counter::AoRaysCast)?;
    }
    if schedule.runs(Pass::ShadowRays) {
        totals.shadow_rays_cast += backend.read(Counter::ShadowRaysCast)?;
    }
    if schedule.runs(Pass::TextureFetch) {
        totals.texel_fetches += backend.read(Counter::TexelFetches)?;
    }
    let radix = SortAlgorithm::Radix;
    let radix_runs = [RaySet::Ao, RaySet::Shadow]
        .into_iter()
        .any(|set| schedule.runs(Pass::Sort(set, Some(radix))) || schedule.runs(Pass::CsdSort(set, radix)));
    if radix_runs {
        *totals.sort_passes.get_or_insert(0) += backend.read(Counter::SortPasses)?;
    }
    backend.images()
}

/// Runs one frame on `backend`: plans its tiles (one, the whole frame,
/// when it fits; extension E6), runs each tile through every stage
/// and places its pixels in the frame's images; then the
/// report.
pub fn execute<B: Backend>(backend: &mut B, job: &FrameJob<'_>) -> Result<Frame, B::Error> {
    let settings = job.settings;
    let start = Instant::now();
    let limits = TileLimits {
        max_binding_bytes: job.max_binding_bytes,
        device_memory: job.device_memory,
        max_batch_rays: job.max_batch_rays,
        fused_trace: job.fused_trace,
    };
    let tiles = plan_tiles(settings, job.scene, &limits)?;
    let region = tiles.region;
    let mut log = PassLog::default();
    let mut totals = Totals::default();
    let image_pixels = if job.images_on_device { 0 } else { region.pixels() as usize };
    let mut ao = vec![0.0f32; image_pixels];
    let mut rgb = vec![[0.0f32; 3]; image_pixels];
    for (i, &tile) in tiles.tiles.iter().enumerate() {
        let (tile_ao, tile_rgb) = run_tile(backend, job, tile, &mut log, &mut totals)?;
        tile.copy_into(&tile_ao, &region, &mut ao);
        tile.copy_into(&tile_rgb, &region, &mut rgb);
        if let Some(progress) = job.progress {
            progress(TileProgress { done: i + 1, total: tiles.tiles.len(), tile, ao_rays: totals.ao_rays });
        }
    }
    let [ao_digest, shadow_digest] = backend.order_digests()?;
    let total_ms = start.elapsed().as_secs_f64() * 1e3;
    // The plan of the report: what ran in any tile (a pass is skipped for
    // hits only where no tile had a hit pixel).
    let hits = totals.hits;
    let schedule = Schedule::build_tile(settings, region, job.scene, Some(hits.min(1)), 1, job.fused_trace)?;
    let ao_runs = schedule.runs(Pass::AnyHit(RaySet::Ao));
    let shadows_run = schedule.runs(Pass::ShadowRays);
    let ao_rays = totals.ao_rays;
    log.set_items(Pass::AnyHit(RaySet::Ao), ao_rays);
    log.set_items(Pass::AnyHit(RaySet::Shadow), totals.shadow_rays_cast);
    let trace_ms = log.ms(Pass::AnyHit(RaySet::Ao)).unwrap_or(0.0);
    let (width, height) = (settings.width, settings.height);
    let pixels = region.pixels();
    let slots = if ao_runs { hits * settings.spp as u64 } else { 0 };
    let ao_mean = match (job.images_on_device, pixels) {
        (true, _) => f64::NAN,
        (false, 0) => 0.0,
        (false, _) => ao.iter().map(|&a| a as f64).sum::<f64>() / pixels as f64,
    };
    let info = job.info;
    let tiling = TilingReport {
        region: [region.x, region.y, region.width, region.height],
        tile: [tiles.tile.width, tiles.tile.height],
        tiles: tiles.tiles.len() as u32,
        forced: tiles.forced,
        memory_budget: tiles.budget,
        peak_frame_bytes: tiles.peak_bytes,
        reason: tiles.reason.clone(),
    };
    let report = FrameReport {
        scene: info.scene.clone(),
        triangles: info.triangles,
        dropped_triangles: info.dropped_triangles,
        width,
        height,
        spp: settings.spp,
        radius: job.radius,
        scramble: settings.scramble,
        order: settings.order.name().to_string(),
        sort: settings.sort.name().to_string(),
        intersector: settings.intersector.name().to_string(),
        key: settings.key.name(),
        origin_grid: if settings.quantile_grid() { OriginGrid::Quantile } else { OriginGrid::Box }.name().into(),
        backend: info.backend.to_string(),
        adapter: info.adapter.clone(),
        sort_scope: tiles.scope(settings).to_string(),
        tiling,
        camera: *job.camera,
        primary_rays: pixels,
        ao_rays,
        ao_samples_below_surface: slots.saturating_sub(ao_rays),
        hit_pixels: hits,
        bvh: info.bvh.name().to_string(),
        bvh_nodes: info.bvh_nodes,
        bvh_bytes: info.bvh_bytes,
        bvh_build_ms: info.bvh_build_ms,
        reorder_ms: reorder_times(&log, &schedule, RaySet::Ao),
        shadow_reorder_ms: reorder_times(&log, &schedule, RaySet::Shadow),
        passes: log.passes,
        skipped_passes: schedule.skipped(),
        trace_ms,
        total_ms,
        ao_mrays_per_s: if trace_ms > 0.0 { ao_rays as f64 / (trace_ms * 1e3) } else { 0.0 },
        ao_mean,
        ao_checksum: if job.images_on_device { AO_ON_DEVICE.to_string() } else { ao_checksum(&ao) },
        lights: job.scene.lights,
        shadow_rays: if shadows_run { hits * job.scene.lights as u64 } else { 0 },
        shadow_rays_cast: totals.shadow_rays_cast,
        shadow_order: shadow_order(settings, shadows_run),
        textures: settings.textures,
        texel_fetches: totals.texel_fetches,
        sort_passes: totals.sort_passes.map(|p| p.min(u32::MAX as u64) as u32),
        warnings: info.warnings.clone(),
        order_digest: ao_digest.map(|d| d.hex()),
        shadow_order_digest: shadow_digest.map(|d| d.hex()),
        plan: schedule.planned(),
        auto: None,
    };
    Ok(Frame { width: region.width, height: region.height, region, ao, rgb, report })
}

//! The GPU backend of the frame engine: each step of the schedule
//! (`rayorder_core::schedule`) records its WGSL pass; the steps of one
//! batch share a command encoder and are submitted together at the batch's
//! end (the engine's [`Backend::submit`]). Buffers are made from the
//! schedule's `FrameSizes`, phase by phase, after the memory budget and the
//! per-binding limit have been checked against the same sizes.

use crate::context::{GpuContext, GpuError};
use crate::device_image;
use crate::device_scene::{check_binding, DeviceBvh, DeviceScene};
use crate::kernel::{read_buffer, storage, storage_init, PassTimer};
use crate::passes::coherent_gen::CoherentGenBuffers;
use crate::passes::csd::SortedBlocks;
use crate::passes::effects::{
    ShadeLitBuffers, ShadowGather, ShadowRaysBuffers, ShadowScatter, TextureFetchBuffers, TextureParams,
};
use crate::passes::frame::{
    AoAccumulateBuffers, AoAccumulateSorted, AoRayGenBuffers, CompactHitsFlags, CompactHitsScatter, GatherRaysBuffers,
    HitPointsBuffers, ShadeBuffers, ShadeInputs,
};
use crate::passes::hit_keys::{HaltonUniform, HitAabbBuffers, HitKeyInputs, KeyWords, LeafBuffers};
use crate::passes::keys::{KeySlots, Keys192, Keys32, RayAabb, RayAabbBuffers};
use crate::passes::origin_histogram::{OriginHistogram, OriginHistogramBuffers};
use crate::passes::primary::PrimaryRaysBuffers;
use crate::passes::radix::RadixPasses;
use crate::passes::rle::RleBuffers;
use crate::passes::scan::ScanBuffers;
use crate::passes::tile_sort::TileSortBuffers;
use crate::passes::trace::{AnyHitGrid3d, AnyHitLinear, AnyHitSorted, ClosestHitBuffers, Grid3d};
use crate::passes::{SortPairs192, SortPairs32};
use rayorder_core::camera::CameraBasis;
use rayorder_core::keys::{KeyParams, GRID_BOX};
use rayorder_core::layout::AoParams;
use rayorder_core::light::{ShadeLitParams, ShadowParams, AMBIENT};
use rayorder_core::order::static_3d_order;
use rayorder_core::sampling::halton_table;
use rayorder_core::schedule::digest::{OrderDigest, TracedLayout};
use rayorder_core::schedule::engine::{Backend, Counter, Images};
use rayorder_core::schedule::sizes::BufferSize;
use rayorder_core::schedule::{self, FrameBuffer, KeyKind, Pass, Phase, RaySet, Schedule, ScheduleError, Step};
use rayorder_core::settings::{FrameSettings, Order, SortKey};
use rayorder_core::tile::TileRect;
use std::collections::HashMap;

impl From<ScheduleError> for GpuError {
    fn from(e: ScheduleError) -> Self {
        GpuError::Limits(e.to_string())
    }
}

/// The reordering state of one ray set on the device.
#[derive(Default)]
struct SortState {
    aabb: Option<wgpu::Buffer>,
    /// The origin histogram of the quantile grid (extension E10).
    histogram: Option<wgpu::Buffer>,
    params: Option<KeyParams>,
    blocks: Option<RleBuffers>,
    sorted: Option<SortedBlocks>,
    perm: Option<wgpu::Buffer>,
}

/// What a step made that later steps read.
enum Made {
    Nothing,
    /// A permutation, with the digit passes of the radix sort that made it.
    Perm(RaySet, wgpu::Buffer, RadixPasses),
    Blocks(RaySet, RleBuffers),
    Sorted(RaySet, SortedBlocks),
}

/// A frame on the device.
pub(crate) struct GpuBackend<'r> {
    r: &'r DeviceScene,
    /// The frame's BVH layout and its trace passes.
    trace: &'r DeviceBvh,
    ctx: &'r GpuContext,
    settings: FrameSettings,
    basis: CameraBasis,
    /// The tile the steps render (frame coordinates).
    tile: TileRect,
    params: AoParams,
    buffers: HashMap<FrameBuffer, wgpu::Buffer>,
    halton: Option<wgpu::Buffer>,
    /// The Halton table as the uniform of `hit_keys` (dynamic orders).
    halton_uniform: Option<wgpu::Buffer>,
    /// Hit count, AO counters (rays cast), texels read, shadow rays cast.
    hit_total: wgpu::Buffer,
    counters: wgpu::Buffer,
    texel_counter: wgpu::Buffer,
    shadow_counter: wgpu::Buffer,
    ao_sort: SortState,
    shadow_sort: SortState,
    /// The digit passes of this frame's radix sorts (`sort_passes`).
    sort_passes: RadixPasses,
    timer: Option<PassTimer<'r>>,
    /// `(step id, first timer entry, end)` of the steps in `timer`.
    recorded: Vec<(usize, usize, usize)>,
    /// The traced order of the AO and the shadow rays (when asked for),
    /// with the permutations and the `static-3d` tile order read back.
    digests: [Option<OrderDigest>; 2],
    perms: [Option<Vec<u32>>; 2],
    grid: Option<Vec<u32>>,
    /// The host's buffer the AO is copied into instead of read back
    /// (`GpuRenderer::render_to_buffer`).
    ao_target: Option<&'r wgpu::Buffer>,
}

impl<'r> GpuBackend<'r> {
    pub(crate) fn new(
        ctx: &'r GpuContext,
        r: &'r DeviceScene,
        trace: &'r DeviceBvh,
        settings: &FrameSettings,
        basis: CameraBasis,
        radius: f32,
        ao_target: Option<&'r wgpu::Buffer>,
    ) -> Self {
        GpuBackend {
            r,
            trace,
            ctx,
            settings: *settings,
            basis,
            tile: settings.region(),
            params: AoParams { spp: settings.spp, scramble: settings.scramble as u32, radius, hit_count: 0 },
            buffers: HashMap::new(),
            halton: None,
            halton_uniform: None,
            hit_total: storage(ctx, "hit count", 16),
            counters: storage(ctx, "counters", 16),
            texel_counter: storage(ctx, "texel counter", 16),
            shadow_counter: storage(ctx, "shadow ray counter", 16),
            ao_sort: SortState::default(),
            sort_passes: RadixPasses::default(),
            shadow_sort: SortState::default(),
            timer: None,
            recorded: Vec::new(),
            digests: [None, None],
            perms: [None, None],
            grid: None,
            ao_target,
        }
    }

    fn timer(&mut self) -> &mut PassTimer<'r> {
        let ctx = self.ctx;
        self.timer.get_or_insert_with(|| PassTimer::new(ctx))
    }

    /// The frame buffer `b`, which the schedule must have sized.
    fn buf(&self, b: FrameBuffer) -> Result<&wgpu::Buffer, GpuError> {
        self.buffers
            .get(&b)
            .ok_or_else(|| GpuError::Limits(format!("internal: the {} buffer is not in this frame's sizes", b.label())))
    }

    fn shadow_params(&self, first: u32, count: u32) -> ShadowParams {
        schedule::shadow_params(&self.settings, self.params.hit_count, self.r.data.light_count, first, count)
    }

    fn sort_state(&mut self, set: RaySet) -> &mut SortState {
        match set {
            RaySet::Ao => &mut self.ao_sort,
            RaySet::Shadow => &mut self.shadow_sort,
        }
    }

    /// Refuses `phases` when their largest live set of buffers, plus the
    /// scene's, passes the context's memory budget.
    fn check_memory(&self, schedule: &Schedule, phases: &[Phase]) -> Result<(), GpuError> {
        let Some((budget, source)) = self.ctx.memory_budget() else { return Ok(()) };
        let Some((phase, frame)) = schedule.sizes.peak(phases) else { return Ok(()) };
        let resident = self.r.resident_bytes();
        let need = frame + resident;
        if need > budget {
            let list: Vec<String> =
                schedule.sizes.live_in(phase).map(|b| format!("{} {}", b.buffer.label(), b.bytes())).collect();
            return Err(GpuError::Limits(format!(
                "frame too large for this device's memory: {} needs {need} bytes ({frame} bytes of frame buffers: \
                 {}; plus {resident} bytes of scene buffers), more than the {budget} bytes available ({source})",
                phase.name(),
                list.join(", ")
            )));
        }
        Ok(())
    }

    /// A frame buffer of `size` (its binding limit checked by `prepare`,
    /// for every new buffer of the phase before any is made).
    fn make(&self, size: &BufferSize) -> wgpu::Buffer {
        storage(self.ctx, &size.buffer.label(), size.bytes().max(size.item_bytes))
    }

    fn record(&mut self, step: &Step, schedule: &Schedule) -> Result<(), GpuError> {
        use FrameBuffer as B;
        let (first, count) = (step.span.first, step.span.count);
        let ctx = self.ctx;
        let r = self.r;
        let k = &r.k;
        let trace = self.trace;
        let (bvh_nodes, bvh_tris) = (trace.bvh.nodes(), trace.bvh.triangles());
        let intersector = self.settings.intersector;
        let pixels = schedule.sizes.items(B::AoImage) as u32;
        let hits = self.params.hit_count;
        let params = self.params;
        // A dynamic order without a gather traces through the permutation.
        let fused = self.settings.order.is_dynamic() && !schedule.runs(Pass::Gather(RaySet::Ao));
        let mut timer = self.timer.take().unwrap_or_else(|| PassTimer::new(ctx));
        let t = &mut timer;
        let result = (|| -> Result<Made, GpuError> {
            match step.pass {
                Pass::PrimaryRays => {
                    let rays = self.buf(B::PrimaryRays)?;
                    k.primary.record(ctx, t, (&self.basis, &self.tile), PrimaryRaysBuffers { rays })
                }
                Pass::ClosestHit => {
                    let (rays, hits) = (self.buf(B::PrimaryRays)?, self.buf(B::PrimaryHits)?);
                    let b = ClosestHitBuffers { bvh_nodes, bvh_tris, rays, hits };
                    trace.closest.record(ctx, t, b, pixels, intersector)?
                }
                Pass::CompactHits => {
                    let (hits, offsets) = (self.buf(B::PrimaryHits)?, self.buf(B::HitOffsets)?);
                    k.compact.record_flags(ctx, t, CompactHitsFlags { hits, flags: offsets }, pixels);
                    let scan = ScanBuffers { input: offsets, output: offsets, total: &self.hit_total };
                    k.scan.record(ctx, t, scan, pixels);
                    let (hit_pixels, hit_of_pixel) = (self.buf(B::HitPixels)?, self.buf(B::HitOfPixel)?);
                    let b = CompactHitsScatter { hits, offsets, hit_pixels, hit_of_pixel };
                    k.compact.record_scatter(ctx, t, b, pixels);
                }
                Pass::HitPoints => {
                    let (primary_hits, primary_rays) = (self.buf(B::PrimaryHits)?, self.buf(B::PrimaryRays)?);
                    let (hit_pixels, points) = (self.buf(B::HitPixels)?, self.buf(B::HitPoints)?);
                    let b =
                        HitPointsBuffers { surface: &r.data.surface, primary_hits, primary_rays, hit_pixels, points };
                    k.hit_points.record(ctx, t, b, hits);
                }
                Pass::TextureFetch => {
                    t.encoder().clear_buffer(&self.texel_counter, 0, None);
                    let (materials, textures) = r.data.texture_counts;
                    let tp = TextureParams { count: hits, materials, textures, _pad: 0 };
                    let (primary_hits, hit_pixels) = (self.buf(B::PrimaryHits)?, self.buf(B::HitPixels)?);
                    let (points, albedo) = (self.buf(B::HitPoints)?, self.buf(B::HitAlbedo)?);
                    let (tex, counters) = (&r.data.textures, &self.texel_counter);
                    let b = TextureFetchBuffers { tex, primary_hits, hit_pixels, points, albedo, counters };
                    k.texture_fetch.record(ctx, t, &tp, b);
                }
                Pass::AoRayGen => {
                    let halton =
                        self.halton.as_ref().ok_or_else(|| GpuError::Limits("internal: no Halton table".into()))?;
                    let (points, rays) = (self.buf(B::HitPoints)?, self.buf(B::RayBatch(RaySet::Ao))?);
                    let b = AoRayGenBuffers { halton, points, rays };
                    if self.settings.order == Order::Static3d {
                        k.ray_gen.record_k_major(ctx, t, &params, b, first, count);
                    } else {
                        k.ray_gen.record_slots(ctx, t, &params, b, first, count);
                    }
                }
                Pass::ShadowRays => {
                    if first == 0 {
                        t.encoder().clear_buffer(&self.shadow_counter, 0, None);
                    }
                    let sp = self.shadow_params(first, count);
                    let (points, rays) = (self.buf(B::HitPoints)?, self.buf(B::RayBatch(RaySet::Shadow))?);
                    let b = ShadowRaysBuffers { lights: &r.data.lights, points, rays, counters: &self.shadow_counter };
                    k.shadow_rays.record(ctx, t, &sp, b);
                }
                Pass::RayAabb(set) => {
                    let rays = self.buf(B::RayBatch(set))?;
                    let state = match set {
                        RaySet::Ao => &self.ao_sort,
                        RaySet::Shadow => &self.shadow_sort,
                    };
                    let aabb =
                        state.aabb.as_ref().ok_or_else(|| GpuError::Limits("internal: no AABB buffer".into()))?;
                    k.aabb.record(ctx, t, RayAabbBuffers { rays, aabb }, count)?;
                }
                Pass::HitAabb => {
                    let aabb = self
                        .ao_sort
                        .aabb
                        .as_ref()
                        .ok_or_else(|| GpuError::Limits("internal: no AABB buffer".into()))?;
                    k.hit_aabb.record(ctx, t, HitAabbBuffers { points: self.buf(B::HitPoints)?, aabb }, count)?;
                }
                Pass::OriginHistogram => {
                    let kp = self
                        .ao_sort
                        .params
                        .ok_or_else(|| GpuError::Limits("internal: histogram before the AABB".into()))?;
                    let histogram = self
                        .ao_sort
                        .histogram
                        .as_ref()
                        .ok_or_else(|| GpuError::Limits("internal: no origin histogram buffer".into()))?;
                    let b = OriginHistogramBuffers { points: self.buf(B::HitPoints)?, histogram };
                    k.origin_histogram.record(ctx, t, &kp, b, count)?;
                }
                Pass::HitKeys(kind) => {
                    let kp =
                        self.ao_sort.params.ok_or_else(|| GpuError::Limits("internal: keys before the AABB".into()))?;
                    let halton = self
                        .halton_uniform
                        .as_ref()
                        .ok_or_else(|| GpuError::Limits("internal: no Halton uniform".into()))?;
                    // A leaf key reads the hit frame and the traced layout's
                    // table (extension E11); `hash192` keeps its own key.
                    let leaf = if self.settings.leaf_key() {
                        Some(LeafBuffers {
                            hit_pixels: self.buf(B::HitPixels)?,
                            hits: self.buf(B::PrimaryHits)?,
                            leaf_table: self.trace.leaf_table(ctx)?,
                        })
                    } else {
                        None
                    };
                    let inputs = HitKeyInputs { ao: &params, halton, points: self.buf(B::HitPoints)?, leaf };
                    let words = match kind {
                        KeyKind::Hash32 => KeyWords::One(self.buf(B::SortKeyWord(RaySet::Ao, 0))?),
                        _ => KeyWords::Six(self.words(RaySet::Ao)?),
                    };
                    let values = self.buf(B::SortValues(RaySet::Ao))?;
                    let slots = KeySlots { count, offset: first };
                    k.hit_keys.record(ctx, t, &kp, (kind, self.settings.sort_key()), inputs, words, values, slots)?;
                }
                Pass::Keys(set, kind) => {
                    let state = match set {
                        RaySet::Ao => &self.ao_sort,
                        RaySet::Shadow => &self.shadow_sort,
                    };
                    let kp = state.params.ok_or_else(|| GpuError::Limits("internal: keys before the AABB".into()))?;
                    let (rays, values) = (self.buf(B::RayBatch(set))?, self.buf(B::SortValues(set))?);
                    let slots = KeySlots { count, offset: first };
                    match kind {
                        Some(KeyKind::Hash192) | Some(KeyKind::Hash64) => {
                            let w = self.words(set)?;
                            let key = self.settings.sort_key().record_key();
                            if kind == Some(KeyKind::Hash64) && matches!(key, SortKey::Family { .. }) {
                                k.keys.record_zoo64(ctx, t, &kp, key, Keys192 { rays, words: w, values }, slots)?;
                            } else if kind == Some(KeyKind::Hash64) {
                                k.keys.record_hash64(ctx, t, &kp, Keys192 { rays, words: w, values }, slots)?;
                            } else {
                                k.keys.record_hash192(ctx, t, &kp, Keys192 { rays, words: w, values }, slots)?;
                            }
                        }
                        _ => {
                            let keys = self.buf(B::SortKeyWord(set, 0))?;
                            let b = Keys32 { rays, keys, values };
                            match self.settings.sort_key().record_key() {
                                key @ SortKey::Family { .. } => k.keys.record_zoo32(ctx, t, &kp, key, b, slots)?,
                                key => k.keys.record_split32(ctx, t, &kp, key, b, slots)?,
                            }
                        }
                    }
                }
                Pass::Sort(set, Some(alg)) => {
                    let values = self.buf(B::SortValues(set))?;
                    let ordered = match schedule.key {
                        KeyKind::Hash192 => {
                            let b = SortPairs192 { words: self.words(set)?, values };
                            k.reorder.order_hash192(ctx, t, b, count, alg)?
                        }
                        KeyKind::Hash64 => {
                            let b = SortPairs192 { words: self.words(set)?, values };
                            k.reorder.order_hash64(ctx, t, b, count, alg)?
                        }
                        KeyKind::Hash32 => {
                            let keys = self.buf(B::SortKeyWord(set, 0))?;
                            k.reorder.order_hash32(ctx, t, SortPairs32 { keys, values }, count, alg)?
                        }
                    };
                    return Ok(Made::Perm(set, ordered.perm, ordered.passes));
                }
                Pass::CoherentGen => {
                    let halton = self
                        .halton_uniform
                        .as_ref()
                        .ok_or_else(|| GpuError::Limits("internal: no Halton uniform".into()))?;
                    let (points, values) = (self.buf(B::HitPoints)?, self.buf(B::SortValues(RaySet::Ao))?);
                    k.coherent_gen.record(ctx, t, &params, CoherentGenBuffers { halton, points, values }, count)?;
                    return Ok(Made::Perm(RaySet::Ao, values.clone(), RadixPasses::default()));
                }
                Pass::TileSort(set) => {
                    let (keys, values) = (self.buf(B::SortKeyWord(set, 0))?, self.buf(B::SortValues(set))?);
                    k.tile_sort.record(ctx, t, TileSortBuffers { keys, values }, count)?;
                    return Ok(Made::Perm(set, values.clone(), RadixPasses::default()));
                }
                Pass::CsdCompress(set) => {
                    let blocks = k.reorder.csd.compress(ctx, t, self.buf(B::SortKeyWord(set, 0))?, count)?;
                    return Ok(Made::Blocks(set, blocks));
                }
                Pass::CsdSort(set, alg) => {
                    let state = match set {
                        RaySet::Ao => &self.ao_sort,
                        RaySet::Shadow => &self.shadow_sort,
                    };
                    let blocks =
                        state.blocks.as_ref().ok_or_else(|| GpuError::Limits("internal: no c.s.d. blocks".into()))?;
                    let sorted = k.reorder.csd.sort(ctx, t, blocks, alg, &k.reorder.radix, &k.reorder.bitonic)?;
                    return Ok(Made::Sorted(set, sorted));
                }
                Pass::CsdDecompress(set) => {
                    let state = match set {
                        RaySet::Ao => &self.ao_sort,
                        RaySet::Shadow => &self.shadow_sort,
                    };
                    let (Some(blocks), Some(sorted)) = (&state.blocks, &state.sorted) else {
                        return Err(GpuError::Limits("internal: c.s.d. decompress before its sort".into()));
                    };
                    let perm = k.reorder.csd.decompress(ctx, t, blocks, sorted)?;
                    return Ok(Made::Perm(set, perm, RadixPasses::default()));
                }
                Pass::Gather(set) => {
                    let state = match set {
                        RaySet::Ao => &self.ao_sort,
                        RaySet::Shadow => &self.shadow_sort,
                    };
                    let perm = state
                        .perm
                        .as_ref()
                        .ok_or_else(|| GpuError::Limits("internal: gather before the sort".into()))?;
                    let (points, rays) = (self.buf(B::HitPoints)?, self.buf(B::RayBatch(set))?);
                    match set {
                        RaySet::Ao => {
                            let halton = self
                                .halton
                                .as_ref()
                                .ok_or_else(|| GpuError::Limits("internal: no Halton table".into()))?;
                            let b = GatherRaysBuffers { halton, points, perm, rays };
                            k.gather.record(ctx, t, &params, b, first, count);
                        }
                        RaySet::Shadow => {
                            let sp = self.shadow_params(first, count);
                            let b = ShadowGather { lights: &r.data.lights, points, rays, perm };
                            k.shadow_rays.record_gather(ctx, t, &sp, b);
                        }
                    }
                }
                Pass::AnyHit(RaySet::Ao) if fused => {
                    let (halton, perm) = (self.halton.as_ref(), self.ao_sort.perm.as_ref());
                    let (Some(halton), Some(perm)) = (halton, perm) else {
                        return Err(GpuError::Limits("internal: a sorted trace before the sort".into()));
                    };
                    let (points, occluded) = (self.buf(B::HitPoints)?, self.buf(B::FlagBatch(RaySet::Ao))?);
                    let b = AnyHitSorted { bvh_nodes, bvh_tris, occluded, halton, points, perm };
                    trace.any_hit.record_sorted(ctx, t, b, (&params, first, count), intersector)?;
                }
                Pass::AnyHit(RaySet::Ao) => {
                    let (rays, occluded) = (self.buf(B::RayBatch(RaySet::Ao))?, self.buf(B::FlagBatch(RaySet::Ao))?);
                    if self.settings.order == Order::Static3d {
                        // The work-group grid covers the tile (extension E6).
                        let grid = Grid3d {
                            width: self.tile.width,
                            height: self.tile.height,
                            hit_count: hits,
                            k0: first,
                            k_count: count,
                        };
                        let hit_of_pixel = self.buf(B::HitOfPixel)?;
                        let b = AnyHitGrid3d { bvh_nodes, bvh_tris, rays, occluded, hit_of_pixel };
                        trace.any_hit.record_grid_3d(ctx, t, b, grid, intersector)?;
                    } else {
                        let b = AnyHitLinear { bvh_nodes, bvh_tris, rays, occluded };
                        trace.any_hit.record_linear(ctx, t, b, count, intersector)?;
                    }
                }
                Pass::AnyHit(RaySet::Shadow) => {
                    let rays = self.buf(B::RayBatch(RaySet::Shadow))?;
                    let occluded = self.buf(B::ShadowOccluded)?;
                    let slots = schedule.sizes.items(B::ShadowOccluded);
                    let direct = !self.settings.order.is_dynamic() && first == 0 && count as u64 == slots;
                    // A static layout's flags land at their slots: directly
                    // when one batch holds every slot, else copied there.
                    let flags = if direct { occluded } else { self.buf(B::FlagBatch(RaySet::Shadow))? };
                    let b = AnyHitLinear { bvh_nodes, bvh_tris, rays, occluded: flags };
                    trace.any_hit.record_linear(ctx, t, b, count, intersector)?;
                    if !direct && !self.settings.order.is_dynamic() {
                        t.encoder().copy_buffer_to_buffer(flags, 0, occluded, first as u64 * 4, count as u64 * 4);
                    }
                }
                Pass::AoAccumulate if fused => {
                    let perm = self
                        .ao_sort
                        .perm
                        .as_ref()
                        .ok_or_else(|| GpuError::Limits("internal: accumulation before the sort".into()))?;
                    let b = AoAccumulateSorted {
                        occluded: self.buf(B::FlagBatch(RaySet::Ao))?,
                        visible: self.buf(B::Visible)?,
                        counters: &self.counters,
                        perm,
                    };
                    k.accumulate.record_sorted(ctx, t, &params, b, first, count);
                }
                Pass::AoAccumulate => {
                    let rays_in_batch = match self.settings.order {
                        Order::Static3d => hits * count,
                        _ => count,
                    };
                    let (rays, occluded) = (self.buf(B::RayBatch(RaySet::Ao))?, self.buf(B::FlagBatch(RaySet::Ao))?);
                    let b = AoAccumulateBuffers {
                        rays,
                        occluded,
                        visible: self.buf(B::Visible)?,
                        counters: &self.counters,
                    };
                    k.accumulate.record(ctx, t, b, rays_in_batch);
                }
                Pass::ShadowScatter => {
                    let rays = self.buf(B::RayBatch(RaySet::Shadow))?;
                    let flags = self.buf(B::FlagBatch(RaySet::Shadow))?;
                    let b = ShadowScatter { rays, flags, occluded: self.buf(B::ShadowOccluded)? };
                    k.shadow_rays.record_scatter(ctx, t, b, count);
                }
                Pass::Shade => {
                    let inputs = ShadeInputs {
                        params,
                        background: self.settings.background,
                        materials: r.data.materials,
                        pixels,
                    };
                    let (points, visible) = (self.buf(B::HitPoints)?, self.buf(B::Visible)?);
                    let (hit_of_pixel, ao_image) = (self.buf(B::HitOfPixel)?, self.buf(B::AoImage)?);
                    let (albedo, rgb) = (&r.data.albedo, self.buf(B::RgbImage)?);
                    let b = ShadeBuffers { albedo, points, visible, hit_of_pixel, ao_image, rgb };
                    k.shade.record(ctx, t, &inputs, b);
                }
                Pass::ShadeLit => {
                    let shade = ShadeLitParams {
                        background: self.settings.background,
                        pixels,
                        materials: r.data.materials,
                        textured: schedule.runs(Pass::TextureFetch) as u32,
                        ambient: AMBIENT,
                        _pad: 0,
                    };
                    let slots = schedule.sizes.items(B::ShadowOccluded) as u32;
                    let shadow = self.shadow_params(0, slots);
                    // Without shadow rays the flags are never read; a
                    // one-record stand-in binds.
                    let no_shadows;
                    let shadow_occluded = match self.buffers.get(&B::ShadowOccluded) {
                        Some(b) => b,
                        None => {
                            no_shadows = storage(ctx, "shadow occluded flags", 16);
                            &no_shadows
                        }
                    };
                    // One `albedo` binding: per hit pixel when textured, else per material.
                    let albedo = if shade.textured != 0 { self.buf(B::HitAlbedo)? } else { &r.data.albedo };
                    let buffers = ShadeLitBuffers {
                        albedo,
                        lights: &r.data.lights,
                        points: self.buf(B::HitPoints)?,
                        visible: self.buf(B::Visible)?,
                        shadow_occluded,
                        hit_of_pixel: self.buf(B::HitOfPixel)?,
                        ao: self.buf(B::AoImage)?,
                        rgb: self.buf(B::RgbImage)?,
                    };
                    k.shade_lit.record(ctx, t, &params, &shade, &shadow, &buffers);
                }
                // Group names of skipped plan entries never run.
                Pass::Reorder | Pass::Sort(_, None) => {}
            }
            Ok(Made::Nothing)
        })();
        self.timer = Some(timer);
        match result? {
            Made::Nothing => {}
            Made::Perm(set, perm, passes) => {
                self.sort_passes.merge(passes);
                self.sort_state(set).perm = Some(perm);
            }
            Made::Blocks(set, blocks) => self.sort_state(set).blocks = Some(blocks),
            Made::Sorted(set, sorted) => {
                self.sort_passes.merge(sorted.passes.clone());
                self.sort_state(set).sorted = Some(sorted);
            }
        }
        Ok(())
    }

    /// Adds the canonical slots of the batch `first .. first + count` of
    /// `set` to its digest, in the order the batch is traced: a dynamic
    /// order's from its permutation, read back from the device once per
    /// set; `static-3d`'s from the tile order of the device's hit map.
    fn digest_traced(&mut self, set: RaySet, first: u32, count: u32, schedule: &Schedule) -> Result<(), GpuError> {
        let dynamic = self.settings.order.is_dynamic();
        let static_3d = self.settings.order == Order::Static3d;
        if dynamic && self.perms[set as usize].is_none() {
            let state = match set {
                RaySet::Ao => &self.ao_sort,
                RaySet::Shadow => &self.shadow_sort,
            };
            let perm = state.perm.as_ref().ok_or_else(|| GpuError::Limits("internal: trace before the sort".into()))?;
            let n = schedule.sizes.items(FrameBuffer::SortValues(set)) as usize;
            self.perms[set as usize] = Some(read_buffer(self.ctx, perm, n)?);
        }
        if static_3d && set == RaySet::Ao && self.grid.is_none() {
            let map: Vec<u32> = read_buffer(
                self.ctx,
                self.buf(FrameBuffer::HitOfPixel)?,
                schedule.sizes.items(FrameBuffer::HitOfPixel) as usize,
            )?;
            let (w, h) = (self.tile.width, self.tile.height);
            let grid = static_3d_order(w, h, 1, &map).map_err(|e| GpuError::Limits(format!("internal: {e}")))?;
            self.grid = Some(grid);
        }
        let layout = TracedLayout {
            order: self.settings.order,
            hits: self.params.hit_count,
            per_hit: if set == RaySet::Ao { self.params.spp } else { self.r.data.light_count },
            perm: self.perms[set as usize].as_deref().unwrap_or_default(),
            grid: self.grid.as_deref().unwrap_or_default(),
        };
        self.digests[set as usize].get_or_insert_with(OrderDigest::default).push_batch(set, &layout, first, count);
        Ok(())
    }

    /// The six key-word buffers of a wide key.
    fn words(&self, set: RaySet) -> Result<[&wgpu::Buffer; 6], GpuError> {
        let w = |i: u8| self.buf(FrameBuffer::SortKeyWord(set, i));
        Ok([w(0)?, w(1)?, w(2)?, w(3)?, w(4)?, w(5)?])
    }
}

impl Backend for GpuBackend<'_> {
    type Error = GpuError;

    fn begin_tile(&mut self, tile: &TileRect) -> Result<(), GpuError> {
        // Everything of the last tile goes but the order digests; the
        // counters are cleared by the passes that write them.
        self.tile = *tile;
        self.buffers.clear();
        self.halton = None;
        self.halton_uniform = None;
        self.ao_sort = SortState::default();
        self.shadow_sort = SortState::default();
        self.sort_passes = RadixPasses::default();
        self.perms = [None, None];
        self.grid = None;
        self.params.hit_count = 0;
        Ok(())
    }

    fn prepare(&mut self, phase: Phase, schedule: &Schedule) -> Result<(), GpuError> {
        let sizes = &schedule.sizes;
        match phase {
            // Stage 1 is checked alone; once the hit count is known, every
            // later phase is checked before any of its buffers is made.
            Phase::Head => self.check_memory(schedule, &[Phase::Head])?,
            Phase::Hits => self.check_memory(schedule, &Phase::ALL[1..])?,
            _ => {}
        }
        // Free what is dead, then make what starts here (every size is
        // checked against the binding limit first).
        self.buffers.retain(|b, _| sizes.get(*b).is_some_and(|s| s.lives_in(phase)));
        let new: Vec<&BufferSize> = sizes
            .live_in(phase)
            .filter(|s| !self.buffers.contains_key(&s.buffer) && !matches!(s.buffer, FrameBuffer::SortScratch(_)))
            .collect();
        for size in &new {
            check_binding(self.ctx, &size.buffer.label(), size.bytes())?;
        }
        for size in new {
            let buffer = self.make(size);
            self.buffers.insert(size.buffer, buffer);
        }
        match phase {
            Phase::Hits => {
                let hits = schedule.hits.unwrap_or(0);
                self.params.hit_count = hits as u32;
                let visible = self.buf(FrameBuffer::Visible)?.clone();
                let counters = self.counters.clone();
                self.r.k.accumulate.clear(self.timer(), &visible, &counters);
            }
            Phase::Ao if sizes.get(FrameBuffer::FlagBatch(RaySet::Ao)).is_some() => {
                let table = halton_table(self.settings.spp.max(1));
                self.halton = Some(storage_init(self.ctx, "halton", &table));
                self.ao_sort = SortState::default();
                if self.settings.order.is_dynamic() {
                    self.ao_sort.aabb = Some(RayAabb::new_buffer(self.ctx));
                    if self.settings.quantile_grid() {
                        self.ao_sort.histogram = Some(OriginHistogram::new_buffer(self.ctx));
                    }
                    self.halton_uniform = Some(HaltonUniform::buffer(self.ctx, &table)?);
                }
            }
            Phase::Shadows => {
                self.ao_sort = SortState::default();
                if self.settings.order.is_dynamic() {
                    self.shadow_sort.aabb = Some(RayAabb::new_buffer(self.ctx));
                }
            }
            Phase::Shade => self.shadow_sort = SortState::default(),
            _ => {}
        }
        Ok(())
    }

    fn run(&mut self, step: &Step, schedule: &Schedule) -> Result<(), GpuError> {
        // The key pass needs the AABB on the host (its `KeyParams` are
        // built with the CPU's exact bits); the engine has submitted the
        // AABB batches before the first key batch.
        let keyed = match step.pass {
            Pass::Keys(set, _) => Some(set),
            Pass::HitKeys(_) | Pass::OriginHistogram => Some(RaySet::Ao),
            _ => None,
        };
        if let Some(set) = keyed {
            let state = match set {
                RaySet::Ao => &self.ao_sort,
                RaySet::Shadow => &self.shadow_sort,
            };
            if state.params.is_none() {
                let aabb = state.aabb.as_ref().ok_or_else(|| GpuError::Limits("internal: no AABB buffer".into()))?;
                let params = RayAabb::read_params(self.ctx, aabb)?;
                self.sort_state(set).params = Some(params);
            }
        }
        // The quantile grid's table is made on the host from the counts
        // (extension E10); the engine has submitted the histogram.
        if let (Pass::HitKeys(_), Some(histogram)) = (step.pass, self.ao_sort.histogram.as_ref()) {
            if let Some(params) = self.ao_sort.params.filter(|p| p.grid == GRID_BOX) {
                let counts = OriginHistogram::read(self.ctx, histogram)?;
                self.ao_sort.params = Some(params.with_quantile_grid(&counts));
            }
        }
        if let (Pass::AnyHit(set), true) = (step.pass, self.settings.order_digest) {
            self.digest_traced(set, step.span.first, step.span.count, schedule)?;
        }
        let start = self.timer.as_ref().map_or(0, PassTimer::len);
        self.record(step, schedule)?;
        let end = self.timer.as_ref().map_or(0, PassTimer::len);
        self.recorded.push((step.id, start, end));
        Ok(())
    }

    fn submit(&mut self) -> Result<Vec<(usize, f64)>, GpuError> {
        let entries = match self.timer.take() {
            Some(timer) => timer.finish()?,
            None => Vec::new(),
        };
        Ok(std::mem::take(&mut self.recorded)
            .into_iter()
            .map(|(id, a, b)| (id, entries.get(a..b).map_or(0.0, |e| e.iter().map(|(_, ms, _)| ms).sum())))
            .collect())
    }

    fn read(&mut self, counter: Counter) -> Result<u64, GpuError> {
        let buffer = match counter {
            // Read back from the plans the sorts wrote on the GPU.
            Counter::SortPasses => return Ok(self.sort_passes.read(self.ctx)? as u64),
            Counter::HitPixels => &self.hit_total,
            Counter::AoRaysCast => &self.counters,
            Counter::ShadowRaysCast => &self.shadow_counter,
            Counter::TexelFetches => &self.texel_counter,
        };
        Ok(read_buffer::<u32>(self.ctx, buffer, 1)?.first().copied().unwrap_or(0) as u64)
    }

    fn order_digests(&mut self) -> Result<[Option<OrderDigest>; 2], GpuError> {
        Ok(self.digests)
    }

    fn images(&mut self) -> Result<Images, GpuError> {
        if let Some(target) = self.ao_target {
            let region = self.settings.region();
            device_image::copy_tile(self.ctx, self.buf(FrameBuffer::AoImage)?, &self.tile, &region, target);
            return Ok((Vec::new(), Vec::new()));
        }
        let pixels = self.tile.pixels() as usize;
        let ao = read_buffer(self.ctx, self.buf(FrameBuffer::AoImage)?, pixels)?;
        let rgb = read_buffer(self.ctx, self.buf(FrameBuffer::RgbImage)?, pixels)?;
        Ok((ao, rgb))
    }
}

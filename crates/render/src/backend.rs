//! The CPU backend of the frame engine: each step of the schedule
//! ([`rayorder_core::schedule`]) runs as the CPU twin of its pass
//! ([`rayorder_core::passes`] and the reordering modules), on the same
//! spans and batches as the GPU pipeline.

use crate::{RenderError, Renderer};
use glam::Vec3;
use rayorder_core::bvh::BvhRef;
use rayorder_core::camera::CameraBasis;
use rayorder_core::csd::{csd_compress, csd_decompress, csd_sort, SortedBlocks};
use rayorder_core::key_zoo::{keys_zoo32, keys_zoo64};
use rayorder_core::keys::{keys_hash192, keys_hash32, keys_hash64, keys_split32, ray_aabb, KeyParams, KeySplit};
use rayorder_core::layout::{AoParams, AoRay, HitPoint, PrimaryHit};
use rayorder_core::light::{ShadeLitParams, ShadowParams, AMBIENT};
use rayorder_core::order::{hash192_order, hash32_order, static_3d_order, OrderError};
use rayorder_core::passes::{self, LeafInputs};
use rayorder_core::rle::RleBlocks;
use rayorder_core::schedule::digest::{OrderDigest, TracedLayout};
use rayorder_core::schedule::engine::{Backend, Counter, Images};
use rayorder_core::schedule::{self, FrameBuffer, KeyKind, Pass, Phase, RaySet, Schedule, Step};
use rayorder_core::settings::{FrameSettings, Order, SortAlgorithm, SortKey};
use rayorder_core::sort::radix_passes;
use rayorder_core::texture::srgb_decode_table;
use rayorder_core::tile::TileRect;
use std::time::Instant;

/// What looks at each trace batch's AO rays, in traced order.
pub(crate) type Inspector<'a> = &'a mut dyn FnMut(&[AoRay]);

/// The reordering state of one ray set (dynamic orders).
#[derive(Default)]
struct SortState {
    aabb: Option<(Vec3, Vec3)>,
    params: Option<KeyParams>,
    keys32: Vec<u32>,
    keys192: Vec<[u32; 6]>,
    blocks: Option<RleBlocks>,
    sorted: Option<SortedBlocks>,
    perm: Vec<u32>,
}

/// One ray set's trace buffers.
#[derive(Default)]
struct RayBatch {
    rays: Vec<AoRay>,
    flags: Vec<u32>,
    cast: u64,
    sort: SortState,
}

/// A frame on the CPU: the renderer's scene data and the frame's buffers.
pub(crate) struct CpuBackend<'r, 'i> {
    r: &'r Renderer<'r>,
    /// The BVH of the frame's layout.
    bvh: BvhRef<'r>,
    settings: FrameSettings,
    basis: CameraBasis,
    /// The tile the steps render (frame coordinates).
    tile: TileRect,
    params: AoParams,
    halton: Vec<[f32; 2]>,
    /// Hands each trace batch's AO rays, in traced order, to the caller
    /// (`None`: nobody looks, and a sorted trace makes no ray records).
    inspect: Option<Inspector<'i>>,
    rays: Vec<AoRay>,
    hits: Vec<PrimaryHit>,
    hit_of_pixel: Vec<u32>,
    hit_pixels: Vec<u32>,
    points: Vec<HitPoint>,
    hit_albedo: Vec<[f32; 4]>,
    texel_fetches: u64,
    /// Digit passes the radix sorts ran (`radix_passes` of what each sorted).
    sort_passes: u64,
    visible: Vec<u32>,
    ao_set: RayBatch,
    shadow_set: RayBatch,
    shadow_occluded: Vec<u32>,
    /// `static-3d`: hit indices in the (x, y) work-group tile order.
    grid: Vec<u32>,
    ao: Vec<f32>,
    rgb: Vec<[f32; 3]>,
    times: Vec<(usize, f64)>,
    /// The traced order of the AO and the shadow rays (when asked for).
    digests: [Option<OrderDigest>; 2],
}

impl<'r, 'i> CpuBackend<'r, 'i> {
    pub(crate) fn new(
        r: &'r Renderer<'r>,
        bvh: BvhRef<'r>,
        settings: &FrameSettings,
        basis: CameraBasis,
        radius: f32,
        inspect: Option<Inspector<'i>>,
    ) -> Self {
        let params = AoParams { spp: settings.spp, scramble: settings.scramble as u32, radius, hit_count: 0 };
        CpuBackend {
            r,
            bvh,
            settings: *settings,
            basis,
            tile: settings.region(),
            params,
            halton: Vec::new(),
            inspect,
            rays: Vec::new(),
            hits: Vec::new(),
            hit_of_pixel: Vec::new(),
            hit_pixels: Vec::new(),
            points: Vec::new(),
            hit_albedo: Vec::new(),
            texel_fetches: 0,
            sort_passes: 0,
            visible: Vec::new(),
            ao_set: RayBatch::default(),
            shadow_set: RayBatch::default(),
            shadow_occluded: Vec::new(),
            grid: Vec::new(),
            ao: Vec::new(),
            rgb: Vec::new(),
            times: Vec::new(),
            digests: [None, None],
        }
    }

    fn hit_count(&self) -> u32 {
        self.params.hit_count
    }

    fn shadow_params(&self, first: u32, count: u32) -> ShadowParams {
        schedule::shadow_params(&self.settings, self.params.hit_count, self.r.effects.lights.len() as u32, first, count)
    }

    fn set(&mut self, set: RaySet) -> &mut RayBatch {
        match set {
            RaySet::Ao => &mut self.ao_set,
            RaySet::Shadow => &mut self.shadow_set,
        }
    }

    /// Adds the canonical slots of the batch `first .. first + count` of
    /// `set` to its digest, in the order the batch is traced.
    fn digest_traced(&mut self, set: RaySet, first: u32, count: u32) {
        let (batch, per_hit) = match set {
            RaySet::Ao => (&self.ao_set, self.params.spp),
            RaySet::Shadow => (&self.shadow_set, self.r.effects.lights.len() as u32),
        };
        let layout = TracedLayout {
            order: self.settings.order,
            hits: self.params.hit_count,
            per_hit,
            perm: &batch.sort.perm,
            grid: &self.grid,
        };
        self.digests[set as usize].get_or_insert_with(OrderDigest::default).push_batch(set, &layout, first, count);
    }

    fn run_step(&mut self, step: &Step, schedule: &Schedule) -> Result<(), RenderError> {
        let (first, count) = (step.span.first as usize, step.span.count as usize);
        let r = self.r;
        let bvh = self.bvh;
        let intersector = self.settings.intersector;
        // A dynamic order without a gather traces through the permutation.
        let fused = self.settings.order.is_dynamic() && !schedule.runs(Pass::Gather(RaySet::Ao));
        match step.pass {
            Pass::PrimaryRays => passes::primary_rays(&self.basis, &self.tile, &mut self.rays),
            Pass::ClosestHit => passes::closest_hit_with(bvh, &self.rays, &mut self.hits, intersector),
            Pass::CompactHits => {
                self.params.hit_count = passes::compact_hits(&self.hits, &mut self.hit_of_pixel, &mut self.hit_pixels);
            }
            Pass::HitPoints => {
                passes::hit_points(&r.surface, &self.hits, &self.rays, &self.hit_pixels, &mut self.points)
            }
            Pass::TextureFetch => {
                let t = &r.effects.textures;
                self.texel_fetches = passes::texture_fetch(
                    &srgb_decode_table(),
                    &t.materials,
                    &t.textures,
                    &t.texels,
                    &r.effects.uvs,
                    &self.hits,
                    &self.hit_pixels,
                    &self.points,
                    &mut self.hit_albedo,
                ) as u64;
            }
            Pass::AoRayGen => {
                let rays = &mut self.ao_set.rays;
                if self.settings.order == Order::Static3d {
                    let n = self.params.hit_count as usize * count;
                    passes::ao_ray_gen_k_major(&self.params, first, &self.halton, &self.points, &mut rays[..n]);
                } else {
                    passes::ao_ray_gen_slots(&self.params, first, &self.halton, &self.points, &mut rays[..count]);
                }
            }
            Pass::ShadowRays => {
                let params = self.shadow_params(first as u32, count as u32);
                let lights = &r.effects.lights;
                passes::shadow_rays(&params, lights, &self.points, &mut self.shadow_set.rays[..count]);
            }
            Pass::RayAabb(set) => {
                let b = self.set(set);
                let (lo, hi) = ray_aabb(&b.rays[..count]);
                b.sort.aabb = Some(match b.sort.aabb {
                    Some((l, h)) => (l.min(lo), h.max(hi)),
                    None => (lo, hi),
                });
            }
            Pass::HitAabb => self.ao_set.sort.aabb = Some(passes::hit_aabb(&self.points[..count])),
            Pass::OriginHistogram => {
                let b = &mut self.ao_set;
                let (lo, hi) = b.sort.aabb.unwrap_or((Vec3::INFINITY, Vec3::NEG_INFINITY));
                let params = KeyParams::from_aabb(lo, hi);
                let counts = passes::origin_histogram(&params, &self.points[..count]);
                b.sort.params = Some(params.with_quantile_grid(&counts));
            }
            Pass::HitKeys(kind) => {
                let key = self.settings.sort_key();
                let order = self.settings.order;
                let (ao, halton, points) = (&self.params, &self.halton, &self.points);
                let b = &mut self.ao_set;
                let (lo, hi) = b.sort.aabb.unwrap_or((Vec3::INFINITY, Vec3::NEG_INFINITY));
                let params = *b.sort.params.get_or_insert_with(|| KeyParams::from_aabb(lo, hi));
                // The leaf key's table is the traced layout's (extension E11);
                // `hash192` keeps its own key.
                let table = if self.settings.leaf_key() { r.leaf_table(self.bvh) } else { &[] };
                let leaf = LeafInputs { hit_pixels: &self.hit_pixels, hits: &self.hits, leaf_table: table };
                match kind {
                    KeyKind::Hash192 => {
                        let out = &mut b.sort.keys192[first..first + count];
                        passes::hit_keys_hash192(&params, first, ao, halton, points, out);
                    }
                    KeyKind::Hash64 => {
                        let mut k64 = vec![0u64; count];
                        match key {
                            SortKey::Leaf { .. } => passes::hit_keys_leaf64(first, ao, halton, points, leaf, &mut k64),
                            SortKey::Family { family, .. } => {
                                passes::hit_keys_zoo64(&params, family, first, ao, halton, points, &mut k64)
                            }
                            _ => passes::hit_keys_hash64(&params, first, ao, halton, points, &mut k64),
                        }
                        for (w, k) in b.sort.keys192[first..first + count].iter_mut().zip(k64) {
                            *w = [k as u32, (k >> 32) as u32, 0, 0, 0, 0];
                        }
                    }
                    KeyKind::Hash32 => {
                        let out = &mut b.sort.keys32[first..first + count];
                        match key {
                            SortKey::Split32 { origin_bits, dir_bits } if key != SortKey::SPEC => {
                                let split = KeySplit::new(origin_bits as u32, dir_bits as u32)
                                    .map_err(|_| OrderError::Key { order: order.name(), key: key.name() })?;
                                passes::hit_keys_split32(&params, &split, first, ao, halton, points, out);
                            }
                            SortKey::Family { family, .. } => {
                                passes::hit_keys_zoo32(&params, family, first, ao, halton, points, out)
                            }
                            SortKey::Leaf { .. } => passes::hit_keys_leaf32(first, ao, halton, points, leaf, out),
                            _ => passes::hit_keys_hash32(&params, first, ao, halton, points, out),
                        }
                    }
                }
            }
            Pass::Keys(set, kind) => {
                let key = self.settings.sort_key().record_key();
                let order = self.settings.order;
                let b = self.set(set);
                let (lo, hi) = b.sort.aabb.unwrap_or((Vec3::INFINITY, Vec3::NEG_INFINITY));
                let params = *b.sort.params.get_or_insert_with(|| KeyParams::from_aabb(lo, hi));
                let rays = &b.rays[..count];
                match kind {
                    Some(KeyKind::Hash192) => keys_hash192(&params, rays, &mut b.sort.keys192[first..first + count]),
                    Some(KeyKind::Hash64) => {
                        let mut k64 = vec![0u64; count];
                        match key {
                            SortKey::Family { family, .. } => keys_zoo64(&params, family, rays, &mut k64),
                            _ => keys_hash64(&params, rays, &mut k64),
                        }
                        for (w, k) in b.sort.keys192[first..first + count].iter_mut().zip(k64) {
                            *w = [k as u32, (k >> 32) as u32, 0, 0, 0, 0];
                        }
                    }
                    _ => {
                        let out = &mut b.sort.keys32[first..first + count];
                        match key {
                            SortKey::Split32 { origin_bits, dir_bits } if key != SortKey::SPEC => {
                                let split = KeySplit::new(origin_bits as u32, dir_bits as u32)
                                    .map_err(|_| OrderError::Key { order: order.name(), key: key.name() })?;
                                keys_split32(&params, &split, rays, out);
                            }
                            SortKey::Family { family, .. } => keys_zoo32(&params, family, rays, out),
                            _ => keys_hash32(&params, rays, out),
                        }
                    }
                }
            }
            Pass::Sort(set, Some(alg)) => {
                let wide = schedule.key.is_wide();
                let b = self.set(set);
                let passes = match (alg, wide) {
                    (SortAlgorithm::Bitonic, _) => 0,
                    (_, true) => radix_passes(&b.sort.keys192),
                    (_, false) => radix_passes(&b.sort.keys32),
                };
                self.sort_passes += passes as u64;
                let b = self.set(set);
                b.sort.perm =
                    if wide { hash192_order(&b.sort.keys192, alg) } else { hash32_order(&b.sort.keys32, alg) };
            }
            Pass::CoherentGen => {
                let b = &mut self.ao_set;
                let mut perm = vec![0u32; count];
                passes::coherent_gen(&self.params, &self.halton, &self.points, &mut perm);
                b.sort.perm = perm;
            }
            Pass::TileSort(set) => {
                let b = self.set(set);
                let mut perm = vec![0u32; b.sort.keys32.len()];
                passes::tile_sort(&b.sort.keys32, &mut perm);
                b.sort.perm = perm;
            }
            Pass::CsdCompress(set) => {
                let b = self.set(set);
                b.sort.blocks = Some(csd_compress(&b.sort.keys32));
            }
            Pass::CsdSort(set, alg) => {
                let b = self.set(set);
                if let (SortAlgorithm::Radix, Some(blocks)) = (alg, &b.sort.blocks) {
                    let passes = radix_passes(&blocks.key);
                    self.sort_passes += passes as u64;
                }
                let b = self.set(set);
                b.sort.sorted = b.sort.blocks.as_ref().map(|blocks| csd_sort(blocks, alg));
            }
            Pass::CsdDecompress(set) => {
                let b = self.set(set);
                if let (Some(blocks), Some(sorted)) = (&b.sort.blocks, &b.sort.sorted) {
                    b.sort.perm = csd_decompress(blocks, &sorted.block);
                }
            }
            Pass::Gather(RaySet::Ao) => {
                let b = &mut self.ao_set;
                passes::gather_rays(
                    &self.params,
                    first,
                    &self.halton,
                    &self.points,
                    &b.sort.perm,
                    &mut b.rays[..count],
                );
            }
            Pass::Gather(RaySet::Shadow) => {
                let params = self.shadow_params(first as u32, count as u32);
                let b = &mut self.shadow_set;
                passes::shadow_gather(&params, &r.effects.lights, &self.points, &b.sort.perm, &mut b.rays[..count]);
            }
            Pass::AnyHit(RaySet::Ao) if fused => {
                if self.settings.order_digest {
                    self.digest_traced(RaySet::Ao, first as u32, count as u32);
                }
                let b = &mut self.ao_set;
                if let Some(inspect) = self.inspect.as_mut() {
                    // Only for an inspecting caller: the batch's rays as
                    // the trace makes them (the same `ao_ray`).
                    let mut rays = vec![AoRay::default(); count];
                    passes::gather_rays(&self.params, first, &self.halton, &self.points, &b.sort.perm, &mut rays);
                    inspect(&rays);
                }
                let (ao, halton, points) = (&self.params, &self.halton, &self.points);
                let flags = &mut b.flags[..count];
                passes::any_hit_sorted(bvh, ao, first, halton, points, &b.sort.perm, flags, intersector);
            }
            Pass::AnyHit(set) => {
                let rays_in_batch = match (set, self.settings.order) {
                    (RaySet::Ao, Order::Static3d) => self.params.hit_count as usize * count,
                    _ => count,
                };
                if set == RaySet::Ao && self.settings.order == Order::Static3d {
                    // The (x, y, k) grid: per sample of the batch, the hit
                    // pixels in 8 x 16 tile order (contract section 7).
                    let hits = self.params.hit_count as usize;
                    let b = &mut self.ao_set;
                    let k_major: Vec<AoRay> = b.rays[..rays_in_batch].to_vec();
                    for k in 0..count {
                        for (i, &h) in self.grid.iter().enumerate() {
                            b.rays[k * hits + i] = k_major[k * hits + h as usize];
                        }
                    }
                }
                if self.settings.order_digest {
                    self.digest_traced(set, first as u32, count as u32);
                }
                let b = match set {
                    RaySet::Ao => &mut self.ao_set,
                    RaySet::Shadow => &mut self.shadow_set,
                };
                let rays = &b.rays[..rays_in_batch];
                if let (RaySet::Ao, Some(inspect)) = (set, self.inspect.as_mut()) {
                    inspect(rays);
                }
                passes::any_hit_with(bvh, rays, &mut b.flags[..rays_in_batch], intersector);
                b.cast += rays.iter().filter(|ray| ray.is_cast()).count() as u64;
                if set == RaySet::Shadow && !self.settings.order.is_dynamic() {
                    self.shadow_occluded[first..first + count].copy_from_slice(&b.flags[..count]);
                }
            }
            Pass::AoAccumulate if fused => {
                let b = &mut self.ao_set;
                let spp = self.params.spp;
                b.cast += passes::ao_accumulate_sorted(spp, first, &b.sort.perm, &b.flags[..count], &mut self.visible);
            }
            Pass::AoAccumulate => {
                let rays_in_batch = match self.settings.order {
                    Order::Static3d => self.params.hit_count as usize * count,
                    _ => count,
                };
                let b = &self.ao_set;
                let mut batch_visible = vec![0u32; self.visible.len()];
                passes::ao_accumulate(&b.rays[..rays_in_batch], &b.flags[..rays_in_batch], &mut batch_visible);
                for (v, add) in self.visible.iter_mut().zip(batch_visible) {
                    *v += add;
                }
            }
            Pass::ShadowScatter => {
                let b = &self.shadow_set;
                passes::shadow_scatter(&b.rays[..count], &b.flags[..count], &mut self.shadow_occluded);
            }
            Pass::Shade => passes::shade(
                &self.params,
                &r.albedo,
                self.settings.background,
                &self.points,
                &self.visible,
                &self.hit_of_pixel,
                &mut self.ao,
                &mut self.rgb,
            ),
            Pass::ShadeLit => {
                let shade = ShadeLitParams {
                    background: self.settings.background,
                    pixels: self.ao.len() as u32,
                    materials: r.albedo.len() as u32,
                    textured: schedule.runs(Pass::TextureFetch) as u32,
                    ambient: AMBIENT,
                    _pad: 0,
                };
                let shadow = self.shadow_params(0, self.shadow_occluded.len() as u32);
                passes::shade_lit(
                    &self.params,
                    &shade,
                    &shadow,
                    &r.albedo,
                    &self.hit_albedo,
                    &r.effects.lights,
                    &self.points,
                    &self.visible,
                    &self.shadow_occluded,
                    &self.hit_of_pixel,
                    &mut self.ao,
                    &mut self.rgb,
                );
            }
            // Group names of skipped plan entries never run.
            Pass::Reorder | Pass::Sort(_, None) => {}
        }
        Ok(())
    }
}

impl Backend for CpuBackend<'_, '_> {
    type Error = RenderError;

    fn begin_tile(&mut self, tile: &TileRect) -> Result<(), RenderError> {
        // A fresh frame state for the tile, keeping the inspector and the
        // order digests (they go on over the tiles).
        let inspect = self.inspect.take();
        let digests = self.digests;
        *self = CpuBackend::new(self.r, self.bvh, &self.settings, self.basis, self.params.radius, inspect);
        self.tile = *tile;
        self.digests = digests;
        Ok(())
    }

    fn prepare(&mut self, phase: Phase, schedule: &Schedule) -> Result<(), RenderError> {
        let sizes = &schedule.sizes;
        let n = |b: FrameBuffer| sizes.items(b) as usize;
        match phase {
            Phase::Head => {
                self.rays = vec![AoRay::default(); n(FrameBuffer::PrimaryRays)];
                self.hits = vec![PrimaryHit::NONE; n(FrameBuffer::PrimaryHits)];
                self.hit_of_pixel = vec![0; n(FrameBuffer::HitOfPixel)];
                self.ao = vec![0.0; n(FrameBuffer::AoImage)];
                self.rgb = vec![[0.0; 3]; n(FrameBuffer::RgbImage)];
            }
            Phase::Hits => {
                self.points = vec![HitPoint::default(); n(FrameBuffer::HitPoints)];
                self.hit_albedo = vec![[0.0; 4]; n(FrameBuffer::HitAlbedo)];
                self.visible = vec![0; n(FrameBuffer::Visible)];
            }
            Phase::Ao => {
                // The primary rays and hits end with the hit stage (the
                // hits, with the hit pixels, live on for a leaf key).
                self.rays = Vec::new();
                if !schedule.sizes.get(FrameBuffer::PrimaryHits).is_some_and(|b| b.lives_in(Phase::Ao)) {
                    self.hits = Vec::new();
                }
                self.halton = rayorder_core::sampling::halton_table(self.settings.spp);
                if self.settings.order == Order::Static3d {
                    let hits = self.hit_count();
                    // The work-group grid covers the tile (extension E6).
                    let (w, h) = (self.tile.width, self.tile.height);
                    self.grid = static_3d_order(w, h, 1, &self.hit_of_pixel)?;
                    debug_assert_eq!(self.grid.len(), hits as usize);
                }
                self.ao_set = ray_set(schedule, RaySet::Ao);
            }
            Phase::Shadows => {
                self.hits = Vec::new();
                self.ao_set = RayBatch { cast: self.ao_set.cast, ..RayBatch::default() };
                self.shadow_set = ray_set(schedule, RaySet::Shadow);
                self.shadow_occluded = vec![1; n(FrameBuffer::ShadowOccluded)];
            }
            Phase::Shade => self.shadow_set = RayBatch { cast: self.shadow_set.cast, ..RayBatch::default() },
        }
        Ok(())
    }

    fn run(&mut self, step: &Step, schedule: &Schedule) -> Result<(), RenderError> {
        let start = Instant::now();
        self.run_step(step, schedule)?;
        self.times.push((step.id, start.elapsed().as_secs_f64() * 1e3));
        Ok(())
    }

    fn submit(&mut self) -> Result<Vec<(usize, f64)>, RenderError> {
        Ok(std::mem::take(&mut self.times))
    }

    fn read(&mut self, counter: Counter) -> Result<u64, RenderError> {
        Ok(match counter {
            Counter::HitPixels => self.hit_count() as u64,
            Counter::AoRaysCast => self.ao_set.cast,
            Counter::ShadowRaysCast => self.shadow_set.cast,
            Counter::TexelFetches => self.texel_fetches,
            Counter::SortPasses => self.sort_passes,
        })
    }

    fn images(&mut self) -> Result<Images, RenderError> {
        Ok((std::mem::take(&mut self.ao), std::mem::take(&mut self.rgb)))
    }

    fn order_digests(&mut self) -> Result<[Option<OrderDigest>; 2], RenderError> {
        Ok(self.digests)
    }
}

/// The buffers of one ray set, sized by the schedule.
fn ray_set(schedule: &Schedule, set: RaySet) -> RayBatch {
    let sizes = &schedule.sizes;
    let batch = sizes.items(FrameBuffer::RayBatch(set)) as usize;
    let flag_batch = sizes.items(FrameBuffer::FlagBatch(set)) as usize;
    let slots = sizes.items(FrameBuffer::SortValues(set)) as usize;
    let wide = schedule.key.is_wide();
    let sort = SortState {
        keys32: if wide { Vec::new() } else { vec![0; slots] },
        keys192: if wide { vec![[0; 6]; slots] } else { Vec::new() },
        ..Default::default()
    };
    RayBatch { rays: vec![AoRay::default(); batch], flags: vec![1; flag_batch], cast: 0, sort }
}

//! The frame schedule: one list of steps per frame, built once from the
//! scene and the settings and executed by both renderers (render contract
//! section 6, extension E5).
//!
//! A frame is scheduled twice: before the primary rays (`hits = None`:
//! the plan assumes hit pixels and the steps are the head only, what
//! `rayorder render --plan` prints) and again once the hit pixels are
//! counted, when every step is known with its batch. The plan
//! ([`Schedule::plan`]) names every pass, run or skipped, with its reason;
//! the steps ([`Schedule::steps`]) are what runs, in order, batches
//! expanded. [`engine::execute`] runs them on a [`engine::Backend`] (the
//! GPU pipeline or the CPU reference renderer), so the sequence of passes,
//! the batching and the report are written once, here. The model is
//! vello's `Recording`, one recording run by one engine on GPU or CPU
//! shaders.
//!
//! Batching: a ray set (AO or shadow rays) is traced in batches of at most
//! `max_batch_rays` rays (one storage binding of ray records on the GPU).
//! The dynamic orders key every slot of the set and sort the whole set at
//! once (`sort_scope: "frame"`). Their AO rays are made where they are
//! used, from the hit frame (contract sections 4, 7): the key pass
//! (`hit_keys`, after `hit_aabb` over the hit points) makes each ray in
//! registers, and `gather` makes each trace batch's sorted rays, so
//! `ao_ray_gen`, `ray_aabb` and `keys` are skipped as fused. With
//! [`Schedule::build_with`]'s `fused_trace` no AO ray record exists at
//! all: the trace (`any_hit`'s sorted entry, reading slot
//! `perm[first + i]`) makes its rays and `ao_accumulate`'s sorted entry
//! reads the trace's codes through the permutation (no `gather`). The shadow rays are generated per batch, keyed, sorted
//! and regenerated in sorted order (`gather`). `static-3d` batches by
//! samples `k` (every hit pixel of a sample in one batch).

pub mod digest;
pub mod engine;
pub mod pass;
pub mod sizes;
pub mod tiles;

pub use pass::{KeyKind, Pass, RaySet};
pub use sizes::{FrameBuffer, FrameSizes, Phase, SizeInput};

use crate::light::ShadowParams;
use crate::report::{PlannedPass, SkippedPass};
use crate::settings::{FrameSettings, Order, OriginGrid};
use crate::tile::TileRect;

/// The span of items a step covers: slots `first .. first + count` of its
/// ray set (samples `first .. first + count` for `static-3d`'s AO batches),
/// or everything (`first = 0`, `count` = all items).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Span {
    /// First item (slot, or sample `k` for a `static-3d` AO batch).
    pub first: u32,
    /// Items in the span.
    pub count: u32,
}

/// One step of a frame: a pass over a span.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Step {
    /// Its position in [`Schedule::steps`].
    pub id: usize,
    /// The pass.
    pub pass: Pass,
    /// The items it covers.
    pub span: Span,
    /// The items the report counts for it (pixels, hits, rays).
    pub items: u64,
    /// The frame phase it runs in (buffer lifetimes).
    pub phase: Phase,
    /// Whether it ends a batch: the engine submits the recorded work there.
    pub ends_batch: bool,
}

/// What the schedule needs to know of the scene (extension E5).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct SceneInfo {
    /// Lights the scene declares (extension E1).
    pub lights: u32,
    /// Materials with a base-colour texture that some triangle uses.
    pub textured_materials: u32,
}

/// One entry of the plan: a pass, whether it runs, and why.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PlanEntry {
    /// The pass.
    pub pass: Pass,
    /// Whether it runs.
    pub run: bool,
    /// What it is for, or why the frame does not call for it.
    pub reason: String,
}

/// A frame's schedule (see the module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct Schedule {
    /// Every pass, run or skipped, in order.
    pub plan: Vec<PlanEntry>,
    /// The steps that run, in order, batches expanded (the head only
    /// before the hit pixels are counted).
    pub steps: Vec<Step>,
    /// The frame's buffers.
    pub sizes: FrameSizes,
    /// The key a dynamic order sorts by.
    pub key: KeyKind,
    /// Hit pixels (`None` before compaction).
    pub hits: Option<u64>,
    /// The pixels it renders: the whole frame, or one tile of it (frame
    /// coordinates; extension E6).
    pub tile: TileRect,
}

/// A frame the schedule cannot index.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ScheduleError {
    /// More slots than `u32` slot indices address.
    #[error("{hits} hit pixels x {per_hit} {what} = {slots} ray slots do not fit u32 slot indices")]
    TooManySlots {
        /// Hit pixels.
        hits: u64,
        /// Rays per hit pixel.
        per_hit: u32,
        /// `samples` or `lights`.
        what: &'static str,
        /// The product.
        slots: u64,
    },
    /// More pixels than `u32` pixel indices address.
    #[error("{width}x{height} pixels do not fit u32 pixel indices")]
    TooManyPixels {
        /// Image width.
        width: u32,
        /// Image height.
        height: u32,
    },
    /// A tile larger than the limits: a forced tile (`--tile`) whose
    /// buffers exceed the budget or one binding, or a budget that holds no
    /// tile of the smallest size the renderer chooses.
    #[error("{0}")]
    Tile(String),
}

/// Why a frame with `spp` samples and `hit_pixels` hit pixels runs no AO
/// pass, or `None` when it has AO work (contract section 6: no AO rays
/// when `N = 0`, none for background pixels).
pub fn ao_skip_reason(spp: u32, hit_pixels: u64) -> Option<&'static str> {
    if spp == 0 {
        Some("N = 0: no AO samples (spec section 6)")
    } else if hit_pixels == 0 {
        Some("no hit pixels: background pixels cast no AO rays (spec section 6)")
    } else {
        None
    }
}

/// The order a frame traces its shadow rays in (the report's
/// `shadow_order`): `none` without shadow rays, `pixel-major` for
/// `static-1d`, `light-major` for `static-3d`, else the dynamic order and
/// its sort, e.g. `hash32 (radix)`.
pub fn shadow_order(settings: &FrameSettings, shadows_run: bool) -> String {
    match settings.order {
        _ if !shadows_run => "none".to_string(),
        Order::Static1d => "pixel-major".to_string(),
        Order::Static3d => "light-major".to_string(),
        order => format!("{} ({})", order.name(), settings.sort.name()),
    }
}

/// The shadow-ray parameters of slots `first .. first + count` of a frame
/// with `hits` hit pixels and `lights` lights (extension E2): light-major
/// slots for `static-3d`, pixel-major for every other order.
pub fn shadow_params(settings: &FrameSettings, hits: u32, lights: u32, first: u32, count: u32) -> ShadowParams {
    ShadowParams {
        hit_count: hits,
        light_count: lights,
        light_major: (settings.order == Order::Static3d) as u32,
        first,
        count,
        _pad: [0; 3],
    }
}

/// The key `settings` sort by.
pub fn key_kind(settings: &FrameSettings) -> KeyKind {
    match (settings.order, settings.key) {
        (Order::Hash192, _) => KeyKind::Hash192,
        (Order::Hash32, key) if key.is_wide() => KeyKind::Hash64,
        // `tile-sort` bins by the 32-bit octahedral key (`sort_key`).
        _ => KeyKind::Hash32,
    }
}

impl Schedule {
    /// Schedules a frame of a scene described by `scene` with `settings`.
    /// `hits` is the number of hit pixels once known (`None` before the
    /// primary rays: the plan assumes hits, the steps are the head only);
    /// `max_batch_rays` the most rays per trace batch (at least 1).
    pub fn build(
        settings: &FrameSettings,
        scene: SceneInfo,
        hits: Option<u64>,
        max_batch_rays: u32,
    ) -> Result<Schedule, ScheduleError> {
        Self::build_with(settings, scene, hits, max_batch_rays, false)
    }

    /// [`Schedule::build`], choosing how a dynamic order traces its AO rays.
    /// `fused_trace`: the trace reads its rays through the permutation
    /// (`any_hit`'s sorted entry makes each ray, `ao_accumulate`'s sorted
    /// entry reads its codes; no gather, no AO ray records). Otherwise
    /// `gather` makes each batch's sorted rays from the hit frame and the
    /// trace reads them: on lavapipe the faster of the two, since the
    /// scattered hit-point reads cost more inside the trace, where they
    /// compete with the BVH for the caches (`docs/BENCHMARKS.md`). Either way
    /// the keys come from the hit frame (`hit_aabb`, `hit_keys`).
    pub fn build_with(
        settings: &FrameSettings,
        scene: SceneInfo,
        hits: Option<u64>,
        max_batch_rays: u32,
        fused_trace: bool,
    ) -> Result<Schedule, ScheduleError> {
        Self::build_tile(settings, settings.region(), scene, hits, max_batch_rays, fused_trace)
    }

    /// [`Schedule::build_with`] for the pixels of `tile` alone (frame
    /// coordinates): every buffer holds the tile's pixels, hits and rays,
    /// and a dynamic order sorts the tile's rays (`sort_scope: "tile"`).
    pub fn build_tile(
        settings: &FrameSettings,
        tile: TileRect,
        scene: SceneInfo,
        hits: Option<u64>,
        max_batch_rays: u32,
        fused_trace: bool,
    ) -> Result<Schedule, ScheduleError> {
        let (width, height) = (tile.width, tile.height);
        let pixels = tile.pixels();
        if pixels > u32::MAX as u64 {
            return Err(ScheduleError::TooManyPixels { width, height });
        }
        let max_batch = max_batch_rays.max(1) as u64;
        let key = key_kind(settings);
        let mut b = Builder { plan: Vec::new(), steps: Vec::new(), phase: Phase::Head };
        let no_hits = hits == Some(0);
        let whole = |n: u64| Span { first: 0, count: n as u32 };

        // Stage 1: one ray per pixel, closest hit, compaction.
        b.run(Pass::PrimaryRays, "one ray per pixel (spec section 2)");
        b.step(Pass::PrimaryRays, whole(pixels), pixels, false);
        let bvh = settings.bvh;
        b.run(Pass::ClosestHit, &format!("closest hit of every primary ray, {bvh} BVH (spec section 2)"));
        b.step(Pass::ClosestHit, whole(pixels), pixels, false);
        b.run(Pass::CompactHits, "list of hit pixels: only they spawn AO and shadow rays (spec section 6)");
        b.step(Pass::CompactHits, whole(pixels), pixels, true);
        let h = hits.unwrap_or(0);

        // Stage 2: hit points, textures (extension E4).
        b.phase = Phase::Hits;
        if no_hits {
            b.skip(Pass::HitPoints, "no primary ray hit the scene");
        } else {
            b.run(Pass::HitPoints, "shading frame of every hit pixel (spec section 3)");
            b.step(Pass::HitPoints, whole(h), h, false);
        }
        let texture_reason = if !settings.textures {
            Some("texturing is off: albedo is the material base colour (spec section 5)".to_string())
        } else if scene.textured_materials == 0 {
            Some("no material has a base-colour texture: no texel fetches (spec section 6)".to_string())
        } else if no_hits {
            Some("no hit pixels: nothing to texture".to_string())
        } else {
            None
        };
        let textured = texture_reason.is_none();
        match texture_reason {
            Some(r) => b.skip(Pass::TextureFetch, &r),
            None => {
                let why = format!("{} textured materials, bilinear, repeat (extension E4)", scene.textured_materials);
                b.run(Pass::TextureFetch, &why);
                b.step(Pass::TextureFetch, whole(h), h, false);
            }
        }
        b.end_batch();

        // Stage 3: AO rays (contract section 4), batched.
        b.phase = Phase::Ao;
        let spp = settings.spp;
        let ao_slots = slots(h, spp, "samples")?;
        let ao_skip = ao_skip_reason(spp, hits.unwrap_or(1));
        let ao_runs = ao_skip.is_none();
        let mut ao_batch = max_batch.min(ao_slots.max(1));
        if let Some(reason) = ao_skip {
            for pass in [Pass::AoRayGen, Pass::Reorder, Pass::AnyHit(RaySet::Ao), Pass::AoAccumulate] {
                b.skip(pass, reason);
            }
        } else {
            let dynamic = settings.order.is_dynamic();
            match settings.order {
                Order::Static1d | Order::Static3d => {
                    b.run(Pass::AoRayGen, &format!("{spp} AO rays per hit pixel (spec section 4)"));
                    let reason = if settings.order == Order::Static1d {
                        "order static-1d traces the rays in slot order: no reordering"
                    } else {
                        "order static-3d is a dispatch layout: any_hit traces an (x, y, k) grid of 8 x 16 x 1 \
                         work groups over k-major ray batches; no keys, sort or gather"
                    };
                    for pass in [
                        Pass::RayAabb(RaySet::Ao),
                        Pass::Keys(RaySet::Ao, None),
                        Pass::Sort(RaySet::Ao, None),
                        Pass::Gather(RaySet::Ao),
                    ] {
                        b.skip(pass, reason);
                    }
                }
                order => {
                    let trace = if fused_trace { "any_hit for the trace" } else { "gather for the trace" };
                    let order_pass = if order == Order::CoherentGen {
                        "coherent_gen for the order"
                    } else {
                        "hit_keys for the keys"
                    };
                    b.skip(
                        Pass::AoRayGen,
                        &format!(
                            "fused: order {order} makes each of the {spp} AO rays per hit pixel where it is used, from \
                             its hit frame ({order_pass}, {trace}; spec section 4)"
                        ),
                    );
                    b.plan_sorted_ao(order, settings, key, fused_trace);
                }
            }
            let trace = if dynamic && fused_trace {
                format!(
                    "any-hit traversal of the AO rays in sorted order, {bvh} BVH: position i traces slot perm[first + \
                     i], its ray regenerated in the pass (fused gather; spec sections 4, 7)"
                )
            } else {
                format!("any-hit traversal of the AO rays, {bvh} BVH (spec section 4)")
            };
            b.run(Pass::AnyHit(RaySet::Ao), &trace);
            let accumulate = if dynamic && fused_trace {
                "unoccluded samples per hit pixel (spec section 4), from the trace's occluded and cast bits and the \
                 permutation: no ray records"
            } else {
                "unoccluded samples per hit pixel (spec section 4)"
            };
            b.run(Pass::AoAccumulate, accumulate);
            if hits.is_some() {
                match settings.order {
                    Order::Static1d => {
                        for span in spans(ao_slots, ao_batch) {
                            b.step(Pass::AoRayGen, span, span.count as u64, false);
                            b.step(Pass::AnyHit(RaySet::Ao), span, span.count as u64, false);
                            b.step(Pass::AoAccumulate, span, span.count as u64, true);
                        }
                    }
                    Order::Static3d => {
                        // A batch holds whole samples: every hit pixel of k.
                        let k_batch = (max_batch / h.max(1)).clamp(1, spp as u64);
                        ao_batch = h * k_batch;
                        for span in spans(spp as u64, k_batch) {
                            let rays = h * span.count as u64;
                            b.step(Pass::AoRayGen, span, rays, false);
                            b.step(Pass::AnyHit(RaySet::Ao), span, rays, false);
                            b.step(Pass::AoAccumulate, span, rays, true);
                        }
                    }
                    order => b.steps_sorted_ao(order, settings, key, (h, ao_slots, ao_batch), fused_trace),
                }
            }
        }

        // Stage 3b: shadow rays (extension E2).
        b.phase = Phase::Shadows;
        let lights = scene.lights;
        let shadow_slots = slots(h, lights, "lights")?;
        let shadow_batch = max_batch.min(shadow_slots.max(1));
        let shadow_reason = if lights == 0 {
            Some("the scene declares no lights: no shadow rays (spec section 6)")
        } else if no_hits {
            Some("no hit pixels: no shadow rays")
        } else {
            None
        };
        let shadows_run = shadow_reason.is_none();
        match shadow_reason {
            Some(r) => {
                b.skip(Pass::ShadowRays, r);
                b.skip(Pass::AnyHit(RaySet::Shadow), r);
            }
            None => {
                let layout = match settings.order {
                    Order::Static3d => "light-major (static-3d)".to_string(),
                    Order::Static1d => "pixel-major".to_string(),
                    order => format!("pixel-major, traced in {order} order"),
                };
                let why = format!("one shadow ray per light per hit pixel, {lights} lights, {layout} (extension E2)");
                b.run(Pass::ShadowRays, &why);
                let dynamic = settings.order.is_dynamic();
                // The frame's order applies to shadow rays too: the static
                // ones as the slot layout ("applicable to shadow rays",
                // paper 3.1), the dynamic ones as a sort of the shadow rays
                // by their own keys (extension E2).
                if dynamic {
                    b.plan_sorted(RaySet::Shadow, settings.order, settings, key);
                }
                let reason = format!("any-hit traversal of the shadow rays, {bvh} BVH (extension E2)");
                b.run(Pass::AnyHit(RaySet::Shadow), &reason);
                if dynamic {
                    b.run(Pass::ShadowScatter, "occlusion flags back to their (hit pixel, light) slots");
                }
                if hits.is_some() {
                    if dynamic {
                        b.steps_sorted(RaySet::Shadow, settings.order, settings, key, shadow_slots, shadow_batch);
                    } else {
                        for span in spans(shadow_slots, shadow_batch) {
                            b.step(Pass::ShadowRays, span, span.count as u64, false);
                            b.step(Pass::AnyHit(RaySet::Shadow), span, span.count as u64, true);
                        }
                    }
                }
            }
        }

        // Stage 4: shading, the contract's pass when neither lights nor
        // textures apply.
        b.phase = Phase::Shade;
        let lit = lights > 0;
        if lit || textured {
            b.skip(Pass::Shade, "lights or textures: shade_lit shades the frame");
            let what = match (lit, textured) {
                (true, true) => "lights with shadows, AO-weighted ambient, textured albedo (extension E3)",
                (true, false) => "lights with shadows and AO-weighted ambient (extension E3)",
                _ => "dot-normal shading with textured albedo (spec section 5, extension E4)",
            };
            b.run(Pass::ShadeLit, what);
            b.step(Pass::ShadeLit, whole(pixels), pixels, true);
        } else {
            b.run(Pass::Shade, "dot-normal shading (spec section 5)");
            b.step(Pass::Shade, whole(pixels), pixels, true);
            b.skip(Pass::ShadeLit, "no lights and no textures: the spec's dot-normal shading");
        }

        if hits.is_none() {
            b.steps.retain(|s| s.phase == Phase::Head);
        }
        let sizes = FrameSizes::new(&SizeInput {
            pixels,
            hits,
            spp: if ao_runs { spp } else { 0 },
            lights: if shadows_run { lights } else { 0 },
            order: settings.order,
            key,
            ao_batch,
            shadow_batch,
            ao_ray_records: !(settings.order.is_dynamic() && fused_trace),
            leaf_key: ao_runs && settings.leaf_key(),
        });
        Ok(Schedule { plan: b.plan, steps: b.steps, sizes, key, hits, tile })
    }

    /// Whether the plan runs `pass`.
    pub fn runs(&self, pass: Pass) -> bool {
        self.plan.iter().any(|p| p.pass == pass && p.run)
    }

    /// The plan as the report writes it (`plan`).
    pub fn planned(&self) -> Vec<PlannedPass> {
        self.plan
            .iter()
            .map(|p| PlannedPass { name: p.pass.name().into_owned(), run: p.run, reason: p.reason.clone() })
            .collect()
    }

    /// The skipped passes with their reasons, in plan order (the report's
    /// `skipped_passes`).
    pub fn skipped(&self) -> Vec<SkippedPass> {
        self.plan
            .iter()
            .filter(|p| !p.run)
            .map(|p| SkippedPass { name: p.pass.name().into_owned(), reason: p.reason.clone() })
            .collect()
    }

    /// The names of the passes that run, in order (each once).
    pub fn run_names(&self) -> Vec<String> {
        self.plan.iter().filter(|p| p.run).map(|p| p.pass.name().into_owned()).collect()
    }

    /// The plan as text, one pass a line: `run   NAME  reason` or
    /// `skip  NAME  reason` (what `rayorder render --plan` prints).
    pub fn to_text(&self) -> String {
        let names: Vec<String> = self.plan.iter().map(|p| p.pass.name().into_owned()).collect();
        let width = names.iter().map(String::len).max().unwrap_or(0);
        let mut out = String::new();
        for (p, name) in self.plan.iter().zip(&names) {
            let tag = if p.run { "run " } else { "skip" };
            out.push_str(&format!("{tag}  {name:<width$}  {}\n", p.reason));
        }
        out
    }
}

/// `hits * per_hit`, refused past `u32` slot indices.
fn slots(hits: u64, per_hit: u32, what: &'static str) -> Result<u64, ScheduleError> {
    let slots = hits * per_hit as u64;
    if slots > u32::MAX as u64 {
        return Err(ScheduleError::TooManySlots { hits, per_hit, what, slots });
    }
    Ok(slots)
}

/// `0..n` in spans of at most `batch`.
fn spans(n: u64, batch: u64) -> impl Iterator<Item = Span> {
    let batch = batch.max(1);
    (0..n.div_ceil(batch)).map(move |i| {
        let first = i * batch;
        Span { first: first as u32, count: batch.min(n - first) as u32 }
    })
}

struct Builder {
    plan: Vec<PlanEntry>,
    steps: Vec<Step>,
    phase: Phase,
}

impl Builder {
    fn run(&mut self, pass: Pass, reason: &str) {
        self.plan.push(PlanEntry { pass, run: true, reason: reason.to_string() });
    }

    fn skip(&mut self, pass: Pass, reason: &str) {
        self.plan.push(PlanEntry { pass, run: false, reason: reason.to_string() });
    }

    fn step(&mut self, pass: Pass, span: Span, items: u64, ends_batch: bool) {
        let id = self.steps.len();
        self.steps.push(Step { id, pass, span, items, phase: self.phase, ends_batch });
    }

    fn end_batch(&mut self) {
        if let Some(last) = self.steps.last_mut() {
            last.ends_batch = true;
        }
    }

    /// The plan entries of a dynamic order over `set`.
    fn plan_sorted(&mut self, set: RaySet, order: Order, settings: &FrameSettings, key: KeyKind) {
        let rays = match set {
            RaySet::Ao => "AO ray",
            RaySet::Shadow => "shadow ray",
        };
        self.run(Pass::RayAabb(set), &format!("AABB of the {rays} origins (spec section 7)"));
        self.run(Pass::Keys(set, Some(key)), &format!("{rays} keys (spec section 7)"));
        self.plan_sort(set, order, settings);
        self.run(Pass::Gather(set), &format!("{rays}s into the sorted order"));
    }

    /// The plan entries of a dynamic order over the AO rays: the keys made
    /// from the hit frame (`hit_aabb`, `hit_keys`), the sort, and the
    /// gather (or, with `fused_trace`, none: the trace reads through the
    /// permutation).
    fn plan_sorted_ao(&mut self, order: Order, settings: &FrameSettings, key: KeyKind, fused_trace: bool) {
        if order == Order::CoherentGen {
            let binned = "fused away: coherent_gen bins by direction alone, no origin box";
            self.skip(Pass::HitAabb, binned);
            self.skip(Pass::RayAabb(RaySet::Ao), binned);
            let fused = "fused into coherent_gen: each ray's bin is made with the ray, no key buffer";
            self.skip(Pass::HitKeys(key), fused);
            self.skip(Pass::Keys(RaySet::Ao, Some(key)), fused);
            self.skip(Pass::TileSort(RaySet::Ao), fused);
            self.run(
                Pass::CoherentGen,
                "AO rays of each tile of 2,048 slots made from the hit frame and placed by a 4-bit direction bin in \
                 work-group memory: no keys, no sort (issue 13)",
            );
        } else {
            self.run(
                Pass::HitAabb,
                "AABB of the AO ray origins, from the hit points: an origin depends only on its hit (spec section 7)",
            );
            self.skip(
                Pass::RayAabb(RaySet::Ao),
                "fused into hit_aabb: one origin per hit pixel instead of one per ray, no ray records",
            );
            if settings.quantile_grid() {
                self.run(
                    Pass::OriginHistogram,
                    "histogram of the AO ray origins over their box, from the hit points: the quantile origin grid \
                     (extension E10)",
                );
            } else if settings.origin_grid == OriginGrid::Quantile {
                self.skip(Pass::OriginHistogram, &format!("key {} has no origin part", settings.sort_key()));
            } else {
                self.skip(Pass::OriginHistogram, "box origin grid (spec section 7; --origin-grid quantile places it)");
            }
            let keys = Pass::HitKeys(key);
            self.run(keys, "keys of every AO ray slot, each ray made in registers from its hit frame (spec section 7)");
            self.skip(Pass::Keys(RaySet::Ao, Some(key)), &format!("fused into {keys}: no ray records written or read"));
            self.plan_sort(RaySet::Ao, order, settings);
        }
        if fused_trace {
            self.skip(
                Pass::Gather(RaySet::Ao),
                "fused into any_hit: the trace reads slot perm[first + i] and regenerates its ray, no gathered copy",
            );
        } else {
            self.run(
                Pass::Gather(RaySet::Ao),
                "AO rays of each batch in sorted order, made from the hit frame (the ray generation of this order)",
            );
        }
    }

    /// The steps of a dynamic order over the AO rays (`hits`, `slots`,
    /// `batch`): the AABB of the hit points' ray origins, the keys of all
    /// slots in one step, one sort of the whole set, then per batch the
    /// gather (unless `fused_trace`), the trace and the accumulation.
    fn steps_sorted_ao(
        &mut self,
        order: Order,
        settings: &FrameSettings,
        key: KeyKind,
        (hits, slots, batch): (u64, u64, u64),
        fused_trace: bool,
    ) {
        let all = Span { first: 0, count: slots as u32 };
        if order == Order::CoherentGen {
            self.step(Pass::CoherentGen, all, slots, true);
        } else {
            // The key pass needs the AABB on the host: a batch ends here.
            self.step(Pass::HitAabb, Span { first: 0, count: hits as u32 }, hits, true);
            if settings.quantile_grid() {
                // The table is made on the host from the counts: a batch ends here.
                self.step(Pass::OriginHistogram, Span { first: 0, count: hits as u32 }, hits, true);
            }
            self.step(Pass::HitKeys(key), all, slots, true);
            self.steps_sort(RaySet::Ao, order, settings, slots);
        }
        for span in spans(slots, batch) {
            if !fused_trace {
                self.step(Pass::Gather(RaySet::Ao), span, span.count as u64, false);
            }
            self.step(Pass::AnyHit(RaySet::Ao), span, span.count as u64, false);
            self.step(Pass::AoAccumulate, span, span.count as u64, true);
        }
    }

    /// The sort steps of a dynamic order over all `slots` of `set`.
    fn steps_sort(&mut self, set: RaySet, order: Order, settings: &FrameSettings, slots: u64) {
        let all = Span { first: 0, count: slots as u32 };
        // `coherent-gen`'s shadow rays are records: they take the tile sort.
        if order.is_tiled() {
            self.step(Pass::TileSort(set), all, slots, true);
        } else if order == Order::Csd32 {
            self.step(Pass::CsdCompress(set), all, slots, false);
            self.step(Pass::CsdSort(set, settings.sort), all, slots, false);
            self.step(Pass::CsdDecompress(set), all, slots, true);
        } else {
            self.step(Pass::Sort(set, Some(settings.sort)), all, slots, true);
        }
    }

    /// The plan entries of the sort of a dynamic order over `set`.
    fn plan_sort(&mut self, set: RaySet, order: Order, settings: &FrameSettings) {
        let sort = settings.sort;
        if order.is_tiled() {
            self.run(
                Pass::TileSort(set),
                "counting sort of each tile of 2,048 slots by a 4-bit direction bin in work-group memory: no global \
                 sort (extension E8)",
            );
        } else if order == Order::Csd32 {
            self.run(Pass::CsdCompress(set), "run-length blocks of equal keys (paper 3.3)");
            self.run(Pass::CsdSort(set, sort), "sort of the blocks (paper 3.3)");
            self.run(Pass::CsdDecompress(set), "blocks back to rays (paper 3.3)");
        } else {
            self.run(Pass::Sort(set, Some(sort)), "stable sort of the keys (spec section 7)");
        }
    }

    /// The steps of a dynamic order over `set`: the origins' AABB over
    /// every batch, the keys of every slot (regenerating the rays when the
    /// set has more than one batch), one sort of the whole set, then per
    /// batch the sorted rays regenerated, traced, and accumulated (AO) or
    /// scattered to their slots (shadows).
    fn steps_sorted(
        &mut self,
        set: RaySet,
        order: Order,
        settings: &FrameSettings,
        key: KeyKind,
        slots: u64,
        batch: u64,
    ) {
        let generate = match set {
            RaySet::Ao => Pass::AoRayGen,
            RaySet::Shadow => Pass::ShadowRays,
        };
        let batches: Vec<Span> = spans(slots, batch).collect();
        for &span in &batches {
            self.step(generate, span, span.count as u64, false);
            self.step(Pass::RayAabb(set), span, span.count as u64, true);
        }
        for &span in &batches {
            if batches.len() > 1 {
                self.step(generate, span, span.count as u64, false);
            }
            self.step(Pass::Keys(set, Some(key)), span, span.count as u64, true);
        }
        self.steps_sort(set, order, settings, slots);
        let last = match set {
            RaySet::Ao => Pass::AoAccumulate,
            RaySet::Shadow => Pass::ShadowScatter,
        };
        for &span in &batches {
            self.step(Pass::Gather(set), span, span.count as u64, false);
            self.step(Pass::AnyHit(set), span, span.count as u64, false);
            self.step(last, span, span.count as u64, true);
        }
    }
}

#[cfg(test)]
mod tests;

//! The probe of `--order auto` (extension E9): a cheap measure of how each
//! order would group a frame's AO rays, taken on a sample of the frame
//! before any pass of the frame runs.
//!
//! The sample is a few windows of the frame at its own resolution (not a
//! smaller frame): the static orders group neighbouring pixels and
//! samples, and `tile-sort` groups 128 consecutive hit pixels, so only
//! full-resolution windows keep the neighbourhoods they rely on. The
//! windows go where the scene is: of a grid of candidates over the region,
//! those whose few scout primary rays hit are eligible, and the probe
//! takes its windows evenly among them (a centred model in empty sky
//! would otherwise be missed); the scout rays over the whole grid give
//! the frame's hit share, which the windows would overstate. Each
//! window runs the CPU twins of the head of the frame (primary rays,
//! closest hit, compaction, hit frames, AO ray generation, all at the
//! frame's settings), every ray is traversed once with counts (the
//! frame's BVH layout and intersector), and each candidate order's
//! permutation of the window's slots is grouped into subgroups of `lanes`
//! consecutive slots: the lockstep model of [`crate::coherence`] (a
//! subgroup takes as many steps as its slowest lane). A window's sort
//! sees only that window's rays, so it finds fewer like rays than the
//! frame's sort does; the cost model's per-order trace coefficient is
//! calibrated against the same probe, so that bias is in the coefficient
//! (see [`super::CostModel::calibrate`]).

use crate::bvh::{BvhRef, Query};
use crate::camera::CameraBasis;
use crate::layout::{AoParams, AoRay, HitPoint, PrimaryHit, SurfaceTriangle};
use crate::order::{order_rays_keyed, OrderError};
use crate::passes::{ao_ray_gen, closest_hit_with, compact_hits, hit_points, primary_rays};
use crate::sampling::halton_table;
use crate::settings::{FrameSettings, Order, SortAlgorithm, SortKey};
use crate::tile::TileRect;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// Width of a probe window: one `tile-sort` tile of 2,048 slots is 128 hit
/// pixels at 16 spp, one row of this window.
pub const PROBE_WINDOW_WIDTH: u32 = 128;
/// Height of a probe window: one row of `static-3d`'s 8 x 16 groups.
pub const PROBE_WINDOW_HEIGHT: u32 = 16;
/// The most windows a probe takes (18,432 pixels: 295k slots at 16 spp).
pub const PROBE_MAX_WINDOWS: usize = 9;
/// The probe samples about one hit pixel in this many of the region (at least
/// one window, at most [`PROBE_MAX_WINDOWS`]): 8 windows of a 1024 x 1024
/// frame that hits everywhere, 2 of a 512 x 512 one, so that the probe's cost stays a small
/// share of the frame's (on lavapipe a window costs 20-55 ms on 2 cores).
pub const PROBE_PIXEL_SHARE: u64 = 64;
/// The candidate windows' grid, columns x rows at most: the windows are
/// taken among the candidates that see the scene.
pub const PROBE_CANDIDATES: (u32, u32) = (8, 16);
/// Primary rays per candidate, along its middle row, that tell whether it
/// sees the scene (and, over all candidates, the frame's hit share).
pub const PROBE_SCOUT_RAYS: u32 = 4;

/// What one candidate order does to the probe's rays.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OrderProbe {
    /// The order.
    pub order: Order,
    /// Lockstep steps per slot: over the probe's subgroups of `lanes`
    /// consecutive slots of the order, `lanes * max steps` summed, over
    /// the slots (what the device pays per slot, idle lanes included).
    pub lockstep_steps_per_slot: f64,
    /// Share of active lanes per lockstep step, in `[0, 1]`.
    pub active_lane_share: f64,
}

/// The probe of a frame: its sample and each candidate order's lockstep
/// figures.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Probe {
    /// The windows sampled.
    pub windows: Vec<TileRect>,
    /// Lanes per subgroup of the model.
    pub lanes: u32,
    /// Pixels sampled.
    pub pixels: u64,
    /// Of them, pixels whose primary ray hit.
    pub hit_pixels: u64,
    /// Scout rays traced to place the windows, over the whole region.
    pub scout_rays: u64,
    /// Of them, rays that hit: `scout_hits / scout_rays` is the frame's
    /// estimated hit share (the windows, placed where the scene is, would
    /// overstate it).
    pub scout_hits: u64,
    /// AO ray slots of the sample (`hit_pixels * spp`).
    pub slots: u64,
    /// Slots that cast a ray (`t_max > 0`).
    pub rays_cast: u64,
    /// Mean nodes fetched per cast ray (order-independent).
    pub nodes_per_ray: f64,
    /// Each candidate order, in the order asked for.
    pub orders: Vec<OrderProbe>,
    /// Wall time of the probe, milliseconds.
    pub ms: f64,
}

impl Probe {
    /// The frame's estimated share of pixels that hit: the scout rays'
    /// (0 when none was traced).
    pub fn hit_share(&self) -> f64 {
        if self.scout_rays == 0 {
            0.0
        } else {
            self.scout_hits as f64 / self.scout_rays as f64
        }
    }

    /// The figures of `order`, if it was probed.
    pub fn order(&self, order: Order) -> Option<&OrderProbe> {
        self.orders.iter().find(|o| o.order == order)
    }
}

/// How many windows a probe of `region` takes when a share `hit_share` of
/// its pixels hit: about one hit pixel in [`PROBE_PIXEL_SHARE`] (the
/// windows sit where the scene is, so they are mostly hits), in windows of
/// [`PROBE_WINDOW_WIDTH`] x [`PROBE_WINDOW_HEIGHT`] (clipped to the
/// region), at least 1 and at most [`PROBE_MAX_WINDOWS`]. Sized by hits,
/// not pixels: the probe's cost is its AO rays', and a small object in a
/// large frame would otherwise be probed at a larger share of its rays.
pub fn probe_window_count(region: TileRect, hit_share: f64) -> usize {
    let (w, h) = (PROBE_WINDOW_WIDTH.min(region.width), PROBE_WINDOW_HEIGHT.min(region.height));
    let window_pixels = (w as f64 * h as f64).max(1.0);
    let hits = region.pixels() as f64 * hit_share.clamp(0.0, 1.0);
    let windows = (hits / PROBE_PIXEL_SHARE as f64 / window_pixels).ceil();
    windows.clamp(1.0, PROBE_MAX_WINDOWS as f64) as usize
}

/// The candidate windows of `region`: a grid of at most
/// [`PROBE_CANDIDATES`] windows spread evenly from edge to edge, row by
/// row (overlapping where the region is narrow: a sample, not a
/// partition). Empty for an empty region.
pub fn probe_candidates(region: TileRect) -> Vec<TileRect> {
    if region.width == 0 || region.height == 0 {
        return Vec::new();
    }
    let (w, h) = (PROBE_WINDOW_WIDTH.min(region.width), PROBE_WINDOW_HEIGHT.min(region.height));
    let along = |extent: u32, size: u32, most: u32| -> Vec<u32> {
        let n = extent.div_ceil(size).min(most);
        if n <= 1 {
            return vec![0];
        }
        let span = (extent - size) as u64;
        (0..n as u64).map(|i| (i * span / (n as u64 - 1)) as u32).collect()
    };
    let mut windows = Vec::new();
    for y in along(region.height, h, PROBE_CANDIDATES.1) {
        for x in along(region.width, w, PROBE_CANDIDATES.0) {
            windows.push(TileRect { x: region.x + x, y: region.y + y, width: w, height: h });
        }
    }
    windows
}

/// `wanted` of `eligible`, evenly: the middle one of each of `wanted`
/// equal runs (all of them when there are no more than `wanted`).
pub fn pick_evenly(eligible: &[TileRect], wanted: usize) -> Vec<TileRect> {
    if eligible.len() <= wanted {
        return eligible.to_vec();
    }
    (0..wanted).map(|i| eligible[(2 * i + 1) * eligible.len() / (2 * wanted)]).collect()
}

/// The scout rays of each candidate (the pixels of its middle row at
/// `(2i + 1) / 8` of its width), traced for closest hits: per candidate,
/// how many hit.
fn scout(input: &ProbeInput<'_>, candidates: &[TileRect]) -> Vec<u32> {
    let pixels: Vec<(u32, u32)> = candidates
        .iter()
        .flat_map(|c| {
            (0..PROBE_SCOUT_RAYS)
                .map(move |i| (c.x + (2 * i + 1) * c.width / (2 * PROBE_SCOUT_RAYS), c.y + c.height / 2))
        })
        .collect();
    let rays: Vec<AoRay> = pixels
        .iter()
        .map(|&(x, y)| AoRay {
            origin: input.basis.eye.to_array(),
            t_max: f32::INFINITY,
            dir: input.basis.primary_dir(x, y).to_array(),
            hit: y * input.basis.width + x,
        })
        .collect();
    let mut hits = vec![PrimaryHit::default(); rays.len()];
    closest_hit_with(input.bvh, &rays, &mut hits, input.settings.intersector);
    hits.chunks(PROBE_SCOUT_RAYS as usize).map(|c| c.iter().filter(|h| h.is_hit()).count() as u32).collect()
}

/// The scene and frame a probe samples.
#[derive(Clone, Copy, Debug)]
pub struct ProbeInput<'a> {
    /// The BVH the frame's trace traverses (its layout's counts).
    pub bvh: BvhRef<'a>,
    /// The scene's surface triangles (the hit-point pass's input).
    pub surface: &'a [SurfaceTriangle],
    /// The frame's camera basis.
    pub basis: &'a CameraBasis,
    /// The frame's settings (size, region, spp, scramble, intersector,
    /// key; the order is the probe's to vary).
    pub settings: &'a FrameSettings,
    /// The frame's AO radius.
    pub radius: f32,
    /// Lanes per subgroup of the lockstep model (the device's subgroup
    /// width; at least 1).
    pub lanes: u32,
}

/// The key a probed order sorts by: the frame's key where the order can
/// use it, else the spec's (a 64-bit key is `hash32`'s only). The probe's
/// rays are records, which carry no BVH leaf: a leaf key (extension E11)
/// probes as the spec key of its width ([`SortKey::record_key`]), whose
/// lockstep figures it matches within 0.2 points on the measured scenes
/// (docs/BENCHMARKS.md).
fn probe_key(order: Order, key: SortKey) -> SortKey {
    let key = key.record_key();
    if key.is_wide() && order == Order::Csd32 {
        SortKey::SPEC
    } else {
        key
    }
}

/// Probes `candidates` (see the module docs): of the region's
/// [`probe_candidates`], those whose scout rays hit the scene, and of
/// them [`probe_window_count`] taken evenly ([`pick_evenly`]); the hit
/// share is the scout rays' over every candidate. The sorts run with the
/// radix sort whatever the frame's sort: both algorithms give the same
/// stable permutation.
pub fn probe(input: &ProbeInput<'_>, candidates: &[Order]) -> Result<Probe, OrderError> {
    // Its own thread pool, ended before the frame starts: on lavapipe the
    // device's threads share the host's cores, and a frame traced right
    // after the global pool's probe measured 5-25% slower (any_hit,
    // armadillo 1024 x 1024 x 16) than with no probe; with the probe on
    // one thread, or on a pool that is gone, it did not.
    let threads = rayon::current_num_threads();
    match rayon::ThreadPoolBuilder::new().num_threads(threads).build() {
        Ok(pool) => pool.install(|| probe_here(input, candidates)),
        Err(_) => probe_here(input, candidates),
    }
}

/// [`probe`] on the current thread pool.
fn probe_here(input: &ProbeInput<'_>, candidates: &[Order]) -> Result<Probe, OrderError> {
    let start = Instant::now();
    let settings = input.settings;
    let lanes = input.lanes.max(1) as usize;
    let region = settings.region();
    let windows_all = probe_candidates(region);
    let scouted = scout(input, &windows_all);
    let seeing: Vec<TileRect> =
        windows_all.iter().zip(&scouted).filter(|(_, &hits)| hits > 0).map(|(w, _)| *w).collect();
    let scout_rays = scouted.len() as u64 * PROBE_SCOUT_RAYS as u64;
    let scout_hits: u64 = scouted.iter().map(|&h| h as u64).sum();
    let hit_share = if scout_rays == 0 { 0.0 } else { scout_hits as f64 / scout_rays as f64 };
    let windows = pick_evenly(&seeing, probe_window_count(region, hit_share));
    let halton = halton_table(settings.spp);
    // Per order: sum of lockstep steps and of steps over the windows.
    let mut lockstep = vec![0u64; candidates.len()];
    let mut out = Probe { windows: windows.clone(), lanes: lanes as u32, scout_rays, scout_hits, ..Default::default() };
    let mut steps_total = 0u64;
    for window in &windows {
        let pixels = (window.width * window.height) as usize;
        let mut prim = vec![AoRay::default(); pixels];
        primary_rays(input.basis, window, &mut prim);
        let mut hits = vec![PrimaryHit::default(); pixels];
        closest_hit_with(input.bvh, &prim, &mut hits, settings.intersector);
        let mut hit_of_pixel = vec![0u32; pixels];
        let mut hit_pixels = Vec::new();
        let hit_count = compact_hits(&hits, &mut hit_of_pixel, &mut hit_pixels);
        let mut points = vec![HitPoint::default(); hit_count as usize];
        hit_points(input.surface, &hits, &prim, &hit_pixels, &mut points);
        let params =
            AoParams { spp: settings.spp, scramble: settings.scramble as u32, radius: input.radius, hit_count };
        let slots = hit_count as usize * settings.spp as usize;
        let mut rays = vec![AoRay::default(); slots];
        ao_ray_gen(&params, &halton, &points, &mut rays);
        // Each slot's traversal steps, once: a ray's count does not depend on the order.
        let steps: Vec<u32> = rays
            .par_iter()
            .map(|r| {
                if !r.is_cast() {
                    return 0;
                }
                let query = Query::any(r.origin(), r.dir(), r.t_max).counted().with_intersector(settings.intersector);
                input.bvh.traverse(&query).counts.node_visits
            })
            .collect();
        out.pixels += pixels as u64;
        out.hit_pixels += hit_count as u64;
        out.slots += slots as u64;
        out.rays_cast += rays.iter().filter(|r| r.is_cast()).count() as u64;
        steps_total += steps.iter().map(|&s| s as u64).sum::<u64>();
        for (i, &order) in candidates.iter().enumerate() {
            let key = probe_key(order, settings.key);
            let ordered = order_rays_keyed(
                order,
                SortAlgorithm::Radix,
                key,
                &rays,
                window.width,
                window.height,
                settings.spp,
                &hit_of_pixel,
            )?;
            lockstep[i] += ordered
                .perm
                .chunks(lanes)
                .map(|g| g.iter().map(|&s| steps[s as usize] as u64).max().unwrap_or(0) * lanes as u64)
                .sum::<u64>();
        }
    }
    out.nodes_per_ray = if out.rays_cast == 0 { 0.0 } else { steps_total as f64 / out.rays_cast as f64 };
    out.orders = candidates
        .iter()
        .zip(&lockstep)
        .map(|(&order, &l)| OrderProbe {
            order,
            lockstep_steps_per_slot: if out.slots == 0 { 0.0 } else { l as f64 / out.slots as f64 },
            active_lane_share: if l == 0 { 1.0 } else { steps_total as f64 / l as f64 },
        })
        .collect();
    out.ms = start.elapsed().as_secs_f64() * 1e3;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn candidates_cover_small_regions_once_and_spread_over_large_ones() {
        assert!(probe_candidates(TileRect::whole(0, 5)).is_empty());
        assert_eq!(probe_candidates(TileRect::whole(1, 1)), vec![TileRect { x: 0, y: 0, width: 1, height: 1 }]);
        assert_eq!(probe_candidates(TileRect::whole(100, 10)), vec![TileRect::whole(100, 10)]);
        let c = probe_candidates(TileRect::whole(1024, 1024));
        assert_eq!(c.len(), 8 * 16);
        assert_eq!(c[0], TileRect { x: 0, y: 0, width: 128, height: 16 });
        assert_eq!(c[7], TileRect { x: 896, y: 0, width: 128, height: 16 });
        assert_eq!(c[127], TileRect { x: 896, y: 1008, width: 128, height: 16 });
        // Inside a region; two columns where two windows cover the width.
        let r = TileRect { x: 10, y: 20, width: 200, height: 16 };
        let two =
            [TileRect { x: 10, y: 20, width: 128, height: 16 }, TileRect { x: 82, y: 20, width: 128, height: 16 }];
        assert_eq!(probe_candidates(r), two);
        // One hit pixel in 64: 8 windows at 1024 x 1024 all hit, 2 at 512 x 512 or with a quarter
        // hit, 9 at most, 1 at least.
        let count = |w, h, share| probe_window_count(TileRect::whole(w, h), share);
        assert_eq!((count(1024, 1024, 1.0), count(512, 512, 1.0), count(1024, 1024, 0.25)), (8, 2, 2));
        assert_eq!((count(4096, 4096, 1.0), count(8, 8, 1.0), count(0, 0, 1.0), count(64, 64, 0.0)), (9, 1, 1, 1));
    }

    #[test]
    fn windows_are_picked_evenly_among_those_that_see_the_scene() {
        let w = |i: u32| TileRect { x: i, y: 0, width: 1, height: 1 };
        let eligible: Vec<TileRect> = (0..10).map(w).collect();
        assert_eq!(pick_evenly(&eligible, 2), vec![w(2), w(7)]);
        assert_eq!(pick_evenly(&eligible, 1), vec![w(5)]);
        assert_eq!(pick_evenly(&eligible[..3], 8), eligible[..3].to_vec());
        assert!(pick_evenly(&[], 3).is_empty());
    }

    #[test]
    fn a_leaf_key_probes_as_the_spec_key_of_its_width() {
        let (leaf32, leaf64) = (SortKey::Leaf { wide: false }, SortKey::Leaf { wide: true });
        assert_eq!(probe_key(Order::Hash32, leaf32), SortKey::SPEC);
        assert_eq!(probe_key(Order::Hash32, leaf64), SortKey::Key64);
        assert_eq!(probe_key(Order::Csd32, leaf64), SortKey::SPEC);
        assert_eq!(probe_key(Order::Csd32, SortKey::Key64), SortKey::SPEC);
    }
}

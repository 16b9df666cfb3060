//! The tile plan of a frame (extension E6, docs/spec-extensions.md): which pixel
//! tiles the engine renders, one after the other, each through every
//! stage. Both renderers plan with this one function, from the frame's
//! worst case (every pixel of a tile hit) as [`super::FrameSizes`] sizes
//! it: a tile fits when every buffer the renderer binds whole fits one
//! storage binding and the buffers live at its peak phase fit the memory
//! budget ([`FrameSettings::memory_budget`]).
//!
//! Unless `--tile` sets it, the tile is the whole frame (or `--tile-rect`
//! region) when that fits, else the region's larger side is halved
//! (rounded up to a multiple of 16, so that `static-3d`'s 8 x 16 work
//! groups stay whole) until a tile fits; a budget that holds no 16 x 16
//! tile is refused before any pass runs.

use super::{Phase, SceneInfo, Schedule, ScheduleError};
use crate::schedule::FrameBuffer;
use crate::settings::FrameSettings;
use crate::tile::{TileRect, TileSize};

/// The smallest side of a tile the planner chooses (a forced tile may be
/// smaller).
pub const MIN_TILE_SIDE: u32 = 16;

/// What bounds a tile on the renderer that plans it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TileLimits {
    /// The largest storage binding in bytes (`u64::MAX`: no such limit).
    pub max_binding_bytes: u64,
    /// The most rays per trace batch (the renderer's).
    pub max_batch_rays: u32,
    /// Whether a dynamic order traces through the permutation.
    pub fused_trace: bool,
    /// The device memory left for frame buffers once the scene's are
    /// made, in bytes, where the renderer knows it (a GPU context's
    /// memory budget): the tiles fit the smaller of it and the settings'
    /// budget.
    pub device_memory: Option<u64>,
}

/// The tiles of a frame.
#[derive(Clone, Debug, PartialEq)]
pub struct TilePlan {
    /// The pixels rendered: the frame, or `--tile-rect`'s rectangle.
    pub region: TileRect,
    /// The tile size (the edge tiles are cut at the region's edge).
    pub tile: TileSize,
    /// The tiles, row by row, left to right.
    pub tiles: Vec<TileRect>,
    /// Whether `--tile` set the size.
    pub forced: bool,
    /// The memory budget the tiles were planned for, in bytes.
    pub budget: u64,
    /// The peak bytes of one tile's frame buffers, worst case (every pixel hit).
    pub peak_bytes: u64,
    /// Why this tile size, in words.
    pub reason: String,
}

impl TilePlan {
    /// `frame` when the one tile is the whole frame, else `tile`: what a
    /// dynamic order sorts at once (the report's `sort_scope`).
    pub fn scope(&self, settings: &FrameSettings) -> &'static str {
        if self.tiles.len() == 1 && self.region == TileRect::whole(settings.width, settings.height) {
            "frame"
        } else {
            "tile"
        }
    }
}

/// What a tile of one size needs: its peak bytes, or why it cannot be
/// scheduled at all, and the first buffer past one binding.
struct Need {
    peak: u64,
    too_large: Option<String>,
}

fn need(settings: &FrameSettings, scene: SceneInfo, limits: &TileLimits, size: TileSize) -> Need {
    let rect = TileRect { x: 0, y: 0, width: size.width, height: size.height };
    let px = rect.pixels();
    let schedule =
        match Schedule::build_tile(settings, rect, scene, Some(px), limits.max_batch_rays, limits.fused_trace) {
            Ok(s) => s,
            Err(e) => return Need { peak: u64::MAX, too_large: Some(e.to_string()) },
        };
    let sizes = &schedule.sizes;
    // Ray and flag batches are bounded by the batch (sized by the renderer
    // to one binding); the sort's scratch is several arrays of 4 bytes a
    // slot, each the size of the sort values, which are checked.
    let bound = |b: &FrameBuffer| {
        !matches!(b, FrameBuffer::RayBatch(_) | FrameBuffer::FlagBatch(_) | FrameBuffer::SortScratch(_))
    };
    let too_large = sizes.buffers.iter().find(|b| bound(&b.buffer) && b.bytes() > limits.max_binding_bytes).map(|b| {
        format!(
            "its {} buffer needs {} bytes, more than one storage binding allows ({} bytes)",
            b.buffer.label(),
            b.bytes(),
            limits.max_binding_bytes
        )
    });
    let peak = sizes.peak(&Phase::ALL).map_or(0, |(_, b)| b);
    Need { peak, too_large }
}

/// The tile plan of a frame with `settings` of a scene described by
/// `scene` on a renderer bound by `limits` (see the module docs).
/// Errors ([`ScheduleError::Tile`]) name the tile, what it needs and the
/// limit: a forced tile that does not fit, or a budget below the
/// smallest tile's need.
pub fn plan_tiles(settings: &FrameSettings, scene: SceneInfo, limits: &TileLimits) -> Result<TilePlan, ScheduleError> {
    let region = settings.region();
    let budget = match limits.device_memory {
        Some(device) => device.min(settings.memory_budget()),
        None => settings.memory_budget(),
    };
    let device = if budget < settings.memory_budget() { " (the device memory left after the scene)" } else { "" };
    let fits = |n: &Need| n.too_large.is_none() && n.peak <= budget;
    let over = |n: &Need| match &n.too_large {
        Some(why) => why.clone(),
        None => format!("its buffers peak at {} bytes, more than the memory budget of {budget} bytes{device}", n.peak),
    };
    let plan = |tile: TileSize, forced: bool, peak: u64, reason: String| TilePlan {
        region,
        tile,
        tiles: region.split(tile),
        forced,
        budget,
        peak_bytes: peak,
        reason,
    };
    if let Some(forced) = settings.tile {
        let tile = TileSize { width: forced.width.min(region.width), height: forced.height.min(region.height) };
        let n = need(settings, scene, limits, tile);
        if !fits(&n) {
            return Err(ScheduleError::Tile(format!(
                "the {forced} tile does not fit: {} (worst case, every pixel hit); choose a smaller --tile or a \
                 larger --memory-budget",
                over(&n)
            )));
        }
        return Ok(plan(tile, true, n.peak, format!("set by --tile {forced}")));
    }
    let mut tile = region.size();
    let whole = need(settings, scene, limits, tile);
    if fits(&whole) {
        let reason = format!(
            "the whole region fits: its buffers peak at {} bytes (worst case), within the budget of {budget} bytes",
            whole.peak
        );
        return Ok(plan(tile, false, whole.peak, reason));
    }
    let halve = |side: u32| (side.div_ceil(2).div_ceil(MIN_TILE_SIDE) * MIN_TILE_SIDE).max(MIN_TILE_SIDE);
    loop {
        let shrink_width = tile.width >= tile.height && tile.width > MIN_TILE_SIDE;
        if shrink_width {
            tile.width = halve(tile.width).min(tile.width);
        } else if tile.height > MIN_TILE_SIDE {
            tile.height = halve(tile.height).min(tile.height);
        } else if tile.width > MIN_TILE_SIDE {
            tile.width = halve(tile.width).min(tile.width);
        } else {
            let n = need(settings, scene, limits, tile);
            return Err(ScheduleError::Tile(format!(
                "the memory budget of {budget} bytes is below the smallest tile's need: a {tile} tile needs {} bytes \
                 (worst case, every pixel hit){}",
                n.peak,
                n.too_large.map(|w| format!("; {w}")).unwrap_or_default()
            )));
        }
        let n = need(settings, scene, limits, tile);
        if fits(&n) {
            let reason = format!(
                "the whole region does not fit ({}); {tile} tiles peak at {} bytes (worst case)",
                over(&whole),
                n.peak
            );
            return Ok(plan(tile, false, n.peak, reason));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::settings::Order;

    const LAVAPIPE: TileLimits =
        TileLimits { max_binding_bytes: 128 << 20, max_batch_rays: 1 << 22, fused_trace: false, device_memory: None };

    fn settings(width: u32, height: u32) -> FrameSettings {
        FrameSettings { width, height, spp: 16, order: Order::Hash32, ..Default::default() }
    }

    #[test]
    fn a_frame_that_fits_is_one_tile_and_larger_ones_are_tiled_within_the_limits() {
        let scene = SceneInfo::default();
        let one = plan_tiles(&settings(1024, 1024), scene, &LAVAPIPE).unwrap();
        assert_eq!((one.tiles.len(), one.scope(&settings(1024, 1024))), (1, "frame"));
        for (w, h) in [(2048, 2048), (3840, 2160), (7680, 4320)] {
            let s = settings(w, h);
            let p = plan_tiles(&s, scene, &LAVAPIPE).unwrap();
            assert!(p.tiles.len() > 1 && p.peak_bytes <= s.memory_budget(), "{w}x{h}: {p:?}");
            assert_eq!(p.tiles.iter().map(TileRect::pixels).sum::<u64>(), w as u64 * h as u64);
            assert_eq!((p.tile.width % MIN_TILE_SIDE, p.tile.height % MIN_TILE_SIDE), (0, 0));
            assert_eq!(p.scope(&s), "tile");
        }
    }

    #[test]
    fn forced_tiles_and_regions_are_kept_and_bad_budgets_refused() {
        let scene = SceneInfo::default();
        let mut s = settings(100, 50);
        s.tile = Some(TileSize { width: 1, height: 50 });
        let p = plan_tiles(&s, scene, &LAVAPIPE).unwrap();
        assert_eq!((p.tiles.len(), p.forced), (100, true));
        s.tile = Some(TileSize { width: 1000, height: 1000 });
        assert_eq!(plan_tiles(&s, scene, &LAVAPIPE).unwrap().tiles, vec![TileRect::whole(100, 50)]);
        s.memory_budget = Some(1000);
        assert!(matches!(plan_tiles(&s, scene, &LAVAPIPE), Err(ScheduleError::Tile(_))));
        s.tile = None;
        let e = plan_tiles(&s, scene, &LAVAPIPE).unwrap_err().to_string();
        assert!(e.contains("below the smallest tile"), "{e}");
        s.memory_budget = Some(400_000);
        let p = plan_tiles(&s, scene, &LAVAPIPE).unwrap();
        assert!(p.tiles.len() > 1 && p.peak_bytes <= 400_000);
        s.region = Some(TileRect { x: 10, y: 5, width: 7, height: 9 });
        s.memory_budget = None;
        let p = plan_tiles(&s, scene, &LAVAPIPE).unwrap();
        assert_eq!((p.tiles.clone(), p.scope(&s)), (vec![TileRect { x: 10, y: 5, width: 7, height: 9 }], "tile"));
    }

    #[test]
    fn a_small_binding_limit_tiles_a_frame_whose_budget_would_hold_it() {
        let limits = TileLimits { max_binding_bytes: 1 << 16, ..LAVAPIPE };
        let p = plan_tiles(&settings(256, 256), SceneInfo::default(), &limits).unwrap();
        assert!(p.tiles.len() > 1);
        assert!(p.reason.contains("more than one storage binding"), "{}", p.reason);
        // Device memory below the budget bounds the tiles too.
        let device = TileLimits { device_memory: Some(1 << 20), ..LAVAPIPE };
        let p = plan_tiles(&settings(256, 256), SceneInfo::default(), &device).unwrap();
        assert!(p.tiles.len() > 1 && p.peak_bytes <= 1 << 20 && p.budget == 1 << 20);
    }
}

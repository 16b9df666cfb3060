//! The run report of a frame (spec section 8), written as JSON by the CLI.

use crate::camera::Camera;
use serde::Serialize;

/// One pass that ran: its time and how many items it processed.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PassReport {
    /// The pass name (the WGSL file's stem, or the CPU twin's name).
    pub name: String,
    /// Time in milliseconds (GPU timestamps where the adapter has them,
    /// wall time otherwise).
    pub ms: f64,
    /// Items processed (pixels, rays, keys, blocks).
    pub items: u64,
}

/// One pass of the frame's plan: whether it runs, and why (or why not)
/// (the report's `plan`; `rayorder_core::schedule` makes it).
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct PlannedPass {
    /// The pass name, as the report's `passes` writes it.
    pub name: String,
    /// Whether the pass runs.
    pub run: bool,
    /// What the pass is for, or why the frame does not call for it.
    pub reason: String,
}

/// One pass that did not run, and why (spec section 6).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SkippedPass {
    /// The pass name.
    pub name: String,
    /// Why the scene and settings do not call for it.
    pub reason: String,
}

/// Where reordering time went, in milliseconds (absent phases are `None`).
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct ReorderTimes {
    /// Ray AABB reduction and key generation (`hit_aabb` + `hit_keys_*`
    /// for a dynamic order's AO rays, `ray_aabb` + `keys_*` for shadow rays).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub keys: Option<f64>,
    /// Sorting (hash32, hash192), or building the static-3d permutation.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sort: Option<f64>,
    /// Compress-sort-decompress as a whole (csd32).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub csd: Option<f64>,
    /// The csd phases: compress (RLE), sort of blocks, decompress (paper Figure 4).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub csd_phases: Option<[f64; 3]>,
    /// Gathering rays into the traced order (`None` for a dynamic order's
    /// AO rays: their trace reads through the permutation, no gather runs).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gather: Option<f64>,
    /// The probe of `--order auto` (extension E9), when the frame's order
    /// was chosen by it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub probe: Option<f64>,
    /// Sum of the above.
    pub total: f64,
}

/// The GPU adapter a frame ran on.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct AdapterReport {
    /// Adapter name (e.g. `llvmpipe (LLVM 19.1.7, 256 bits)`).
    pub name: String,
    /// Driver name and version.
    pub driver: String,
    /// Backend (`Vulkan`, `Metal`, ...).
    pub backend: String,
}

/// The report of one rendered frame.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FrameReport {
    /// Scene name or path.
    pub scene: String,
    /// Triangles kept.
    pub triangles: u64,
    /// Triangles dropped at load as degenerate (spec section 1).
    pub dropped_triangles: u64,
    /// Image width.
    pub width: u32,
    /// Image height.
    pub height: u32,
    /// AO samples per hit pixel.
    pub spp: u32,
    /// AO radius used.
    pub radius: f32,
    /// Cranley-Patterson scrambling on or off.
    pub scramble: bool,
    /// Ray order name.
    pub order: String,
    /// Sort algorithm name.
    pub sort: String,
    /// Ray/triangle test of both trace passes (`watertight` or `mt`).
    pub intersector: String,
    /// The key of `hash32` / `csd32` (`24+8` is the spec's; see
    /// `settings::SortKey`). Written for every order.
    #[serde(default)]
    pub key: String,
    /// Where the key's origin cells lay: `box` (spec section 7) or
    /// `quantile` (extension E10; `settings::OriginGrid`). `box` where the
    /// frame sorted by no key with an origin part, whatever was asked.
    #[serde(default)]
    pub origin_grid: String,
    /// `cpu` or `gpu`.
    pub backend: String,
    /// The GPU adapter (`gpu` backend only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub adapter: Option<AdapterReport>,
    /// What a dynamic order sorted at once: `frame` (every AO ray of the
    /// frame) or `tile` (the rays of one tile; see `tiling`).
    pub sort_scope: String,
    /// How the frame was cut into tiles (extension E6).
    pub tiling: TilingReport,
    /// Camera used.
    pub camera: Camera,
    /// Primary rays cast (one per pixel).
    pub primary_rays: u64,
    /// AO rays cast (samples above the surface of hit pixels).
    pub ao_rays: u64,
    /// AO samples below the surface (counted occluded, not cast).
    pub ao_samples_below_surface: u64,
    /// Pixels whose primary ray hit the scene.
    pub hit_pixels: u64,
    /// The BVH layout both trace passes traversed (`cwbvh` or `bvh2`;
    /// `settings::BvhLayout`).
    pub bvh: String,
    /// Nodes of that BVH.
    pub bvh_nodes: u64,
    /// Bytes of that BVH: its node buffer plus its triangle buffer (what
    /// the GPU holds resident for it).
    pub bvh_bytes: u64,
    /// Build time of that BVH in milliseconds (measured once, when the
    /// renderer first built the layout; not part of `total_ms`).
    pub bvh_build_ms: f64,
    /// Every pass that ran, in order.
    pub passes: Vec<PassReport>,
    /// Every pass that did not run, with the reason.
    pub skipped_passes: Vec<SkippedPass>,
    /// Reordering time by phase.
    pub reorder_ms: ReorderTimes,
    /// AO ray traversal alone.
    pub trace_ms: f64,
    /// The whole frame, from primary rays to shading (not loading or BVH build).
    pub total_ms: f64,
    /// AO rays per second during `trace_ms`, in millions.
    pub ao_mrays_per_s: f64,
    /// Mean of the AO image (NaN, written `null`, when the AO stayed on
    /// the device: `GpuRenderer::render_to_buffer`).
    pub ao_mean: f64,
    /// FNV-1a 64-bit hash of the AO image's little-endian f32 bytes, as 16
    /// hex digits (`on-device` when the AO stayed on the device).
    pub ao_checksum: String,
    /// Lights the scene declares (extension E1).
    #[serde(default)]
    pub lights: u32,
    /// Shadow-ray slots: one per light per hit pixel (extension E2).
    #[serde(default)]
    pub shadow_rays: u64,
    /// Of those, the rays traced (the rest face away from their light or
    /// get nothing from it, and count as shadowed).
    #[serde(default)]
    pub shadow_rays_cast: u64,
    /// The order the shadow rays were traced in: `pixel-major`
    /// (`static-1d`), `light-major` (`static-3d`), the dynamic order's name
    /// (sorted by the shadow rays' own keys), or `none` without shadow rays.
    #[serde(default)]
    pub shadow_order: String,
    /// Where the shadow rays' reordering time went (dynamic orders only).
    #[serde(default)]
    pub shadow_reorder_ms: ReorderTimes,
    /// Whether texturing was on (extension E4).
    #[serde(default)]
    pub textures: bool,
    /// Texels read by `texture_fetch` (4 per bilinear sample).
    #[serde(default)]
    pub texel_fetches: u64,
    /// Digit passes (8-bit) the frame's radix sorts ran, AO and shadow rays
    /// together: a sort runs only the digits that vary in its keys (4 for
    /// 32-bit keys whose every byte varies, fewer when some byte is the same
    /// in every key; for `csd32`, the digits of the block keys, on the GPU
    /// with its `0xffffffff` padding). `null` when no radix sort ran
    /// (static orders, bitonic sort).
    #[serde(default)]
    pub sort_passes: Option<u32>,
    /// FNV-1a 64 of the AO ray slots (`h * N + k`) in the order the trace
    /// consumed them, 16 hex digits; `null` unless
    /// `FrameSettings::order_digest` (`--order-digest`) is on and AO rays
    /// were traced. Equal on both backends for the same frame.
    #[serde(default)]
    pub order_digest: Option<String>,
    /// The same for the shadow rays (slots `h * L + l`).
    #[serde(default)]
    pub shadow_order_digest: Option<String>,
    /// What the scene loader skipped or changed, for the user (e.g. glTF
    /// point and line primitives, which have no surface).
    #[serde(default)]
    pub warnings: Vec<String>,
    /// The frame's pass plan: every pass, whether it ran and why
    /// (extension E5). Its skipped entries are `skipped_passes`.
    #[serde(default)]
    pub plan: Vec<PlannedPass>,
    /// What `--order auto` chose and why (extension E9); absent when the
    /// order was given.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub auto: Option<crate::auto::AutoReport>,
}

/// How a frame was cut into pixel tiles (the report's `tiling`).
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize)]
pub struct TilingReport {
    /// The rectangle rendered, `[x, y, width, height]`: the frame, or `--tile-rect`'s.
    pub region: [u32; 4],
    /// The tile size, `[width, height]` (edge tiles are cut at the region's edge).
    pub tile: [u32; 2],
    /// Tiles rendered.
    pub tiles: u32,
    /// Whether `--tile` set the size.
    pub forced: bool,
    /// The memory budget of one tile's frame buffers, in bytes.
    pub memory_budget: u64,
    /// The peak bytes of one tile's frame buffers, worst case (every pixel hit).
    pub peak_frame_bytes: u64,
    /// Why this tile size.
    pub reason: String,
}

/// FNV-1a 64 over the little-endian bytes of `values`: the `ao_checksum`
/// of the report. Equal images give equal checksums; bit-identical AO is
/// what the spec requires of every order (section 4).
pub fn ao_checksum(values: &[f32]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for v in values {
        for b in v.to_le_bytes() {
            h ^= b as u64;
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    format!("{h:016x}")
}

#[cfg(test)]
mod tests {
    #[test]
    fn checksum_of_nothing_is_the_offset_basis() {
        assert_eq!(super::ao_checksum(&[]), "cbf29ce484222325");
        assert_ne!(super::ao_checksum(&[1.0]), super::ao_checksum(&[0.5]));
    }
}

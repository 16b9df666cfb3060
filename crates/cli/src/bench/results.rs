//! What a bench run measured, as serialized to results.json: per scene its
//! Table 1 cells and studies, the settings, and where the run's time went.
//! Plain data that the Table 1 and output modules read.

use serde::Serialize;
use std::collections::BTreeMap;

use super::stats::Samples;
use super::studies::{EffectsRow, KeyRow, SamplesStudy, WorkgroupPoint};

/// Everything measured for one scene, order, sort and BVH layout.
#[derive(Clone, Debug, Serialize)]
pub(super) struct CellResult {
    pub(super) order: String,
    /// `radix`, `bitonic`, or `none` for the static orders.
    pub(super) sort: String,
    /// The BVH layout both trace passes traversed (`cwbvh`, `bvh2`).
    pub(super) bvh: String,
    /// Its nodes, bytes (node + triangle buffers) and build time.
    pub(super) bvh_nodes: u64,
    pub(super) bvh_bytes: u64,
    pub(super) bvh_build_ms: f64,
    /// Render time: `trace_ms` (the `any_hit` pass) + `ao_accumulate` +
    /// `shade`. Like the paper's "render time" it excludes reordering;
    /// primary rays and hit compaction are excluded too (the same for every order).
    pub(super) render_ms: Samples,
    /// AO ray traversal alone (`trace_ms`).
    pub(super) trace_ms: Samples,
    /// `shade` + `ao_accumulate`.
    pub(super) shade_ms: Samples,
    /// Reordering (`reorder_ms.total`: keys, sort or csd, gather).
    pub(super) reorder_ms: Samples,
    /// The whole frame (`total_ms`).
    pub(super) total_ms: Samples,
    /// Median of every pass the frames ran, by name.
    pub(super) pass_median_ms: BTreeMap<String, f64>,
    pub(super) ao_rays: u64,
    pub(super) hit_pixels: u64,
    /// AO rays per second during the median trace time, in millions.
    pub(super) mrays_per_s: f64,
    pub(super) ao_checksum: String,
}

#[derive(Clone, Debug, Serialize)]
pub(super) struct SceneResult {
    pub(super) scene: String,
    /// The BVH layout of Table 1's cells and of the studies (the first of
    /// `settings.bvh`); `cells` holds the other layouts' trace cells too.
    pub(super) bvh: String,
    /// File-name stem of the scene's images.
    pub(super) label: String,
    pub(super) triangles: u64,
    pub(super) radius: f32,
    pub(super) renderer_build_ms: f64,
    /// The camera every frame of the scene used.
    pub(super) camera: rayorder_core::camera::Camera,
    pub(super) ao_image: String,
    pub(super) png_image: String,
    pub(super) cells: Vec<CellResult>,
    /// Figure 3 (GPU backend; absent with `--table-only`).
    pub(super) workgroup_sweep: Option<Vec<WorkgroupPoint>>,
    /// Subgroup widths of the lockstep statistics (the adapter's first).
    pub(super) lanes: Vec<u32>,
    /// The key-precision study (empty with `--table-only`).
    pub(super) keys: Vec<KeyRow>,
    /// The samples study (absent with `--table-only`).
    pub(super) samples: Option<SamplesStudy>,
}

#[derive(Clone, Debug, Serialize)]
pub(super) struct BenchSettings {
    pub(super) width: u32,
    pub(super) height: u32,
    pub(super) spp: u32,
    pub(super) scramble: bool,
    pub(super) runs: u32,
    /// Timed runs of the studies (figure 3, key precision, samples,
    /// effects): `runs`, or 1 with `--quick` unless `--runs` is given.
    pub(super) study_runs: u32,
    pub(super) warm_up_runs: u32,
    pub(super) backend: String,
    pub(super) quick: bool,
    /// The BVH layouts measured; the first is Table 1's and the studies'.
    pub(super) bvh: Vec<String>,
}

#[derive(Clone, Debug, Serialize)]
pub(super) struct BenchResults {
    pub(super) adapter: String,
    pub(super) settings: BenchSettings,
    /// What each time means.
    pub(super) definitions: BTreeMap<&'static str, &'static str>,
    pub(super) scenes: Vec<SceneResult>,
    /// Wall time of each phase of this bench run, seconds, summed over the
    /// scenes: where the run's own time went.
    pub(super) phase_s: BTreeMap<&'static str, f64>,
    /// The effects study (lights, shadows, textures, `N = 0`): empty with
    /// `--table-only`.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub(super) effects: Vec<EffectsRow>,
}

/// The `definitions` of results.json: what each time means.
pub(super) fn definitions() -> BTreeMap<&'static str, &'static str> {
    BTreeMap::from([
        ("render_ms", "trace_ms (any_hit) + ao_accumulate + shade; excludes reordering, as the paper's render time"),
        ("trace_ms", "the any_hit pass: AO ray traversal"),
        ("bvh", "the BVH layout both trace passes traversed; Table 1 and the studies use the first of settings.bvh"),
        ("mrays_per_s", "AO rays cast per second of the median trace_ms, millions"),
        ("shade_ms", "ao_accumulate + shade"),
        ("reorder_ms", "reorder_ms.total of the frame report: keys, sort or csd, gather"),
        ("total_ms", "the whole frame from primary rays to shading"),
        ("median", "median of the timed runs (one warm-up run before them is not counted)"),
    ])
}

/// The Table 1 cell of `scene` with this order and sort (in the scene's
/// Table 1 layout), if it ran.
pub(super) fn cell<'a>(scene: &'a SceneResult, order: &str, sort: &str) -> Option<&'a CellResult> {
    layout_cell(scene, order, sort, &scene.bvh)
}

/// The cell of `scene` with this order, sort and BVH layout, if it ran.
pub(super) fn layout_cell<'a>(scene: &'a SceneResult, order: &str, sort: &str, bvh: &str) -> Option<&'a CellResult> {
    scene.cells.iter().find(|c| c.order == order && c.sort == sort && c.bvh == bvh)
}

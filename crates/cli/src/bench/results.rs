//! What a bench run measured, as serialized to results.json: per scene its
//! Table 1 cells and studies, the settings, and where the run's time went.
//! Plain data that the Table 1 and output modules read.

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

use super::estimate::CellEstimate;
use super::stats::Samples;
use super::studies::{EffectsRow, KeyRow, SamplesStudy, WorkgroupPoint};
use rayorder_core::auto::Probe;

/// Everything measured for one scene, order, sort and BVH layout.
#[derive(Clone, Debug, Serialize, Deserialize)]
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
    /// Set on a cell estimated rather than measured at the run's size
    /// (the default run's bitonic cells above `estimate::ESTIMATE_KEYS`
    /// keys): how. Absent on a measured cell.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) estimate: Option<CellEstimate>,
}

impl SceneResult {
    /// The scene's round cell of `order` and `sort` (Table 1's layout),
    /// where the interleaved rounds timed it.
    pub(super) fn round(&self, order: &str, sort: &str) -> Option<&RoundCell> {
        self.rounds.iter().find(|r| r.order == order && r.sort == sort)
    }
}

impl CellResult {
    /// Reorder + render, the medians' sum: what a user pays for the cell's
    /// frame (Table 1's `reorder + render` rows).
    pub(super) fn reorder_render_ms(&self) -> f64 {
        self.render_ms.median + self.reorder_ms.median
    }
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub(super) struct SceneResult {
    pub(super) scene: String,
    /// The BVH layout of Table 1's cells and of the studies (the first of
    /// `settings.bvh`); `cells` holds the other layouts' trace cells too.
    pub(super) bvh: String,
    /// File-name stem of the scene's images.
    pub(super) label: String,
    /// Whether its frames rotate each pixel's samples (spec section 4).
    #[serde(default)]
    pub(super) scramble: bool,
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
    /// `--order auto`'s probe of Table 1's frame in each layout, for the
    /// cost model's calibration (`auto_cell`).
    #[serde(default)]
    pub(super) probes: Vec<LayoutProbe>,
    /// Table 1's cells but the bitonic ones timed again in interleaved rounds
    /// ([`RoundCell`]; empty in a results.json written before them).
    #[serde(default)]
    pub(super) rounds: Vec<RoundCell>,
    /// Table 1's `auto` row.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) auto: Option<AutoCell>,
}

/// A scene's probe in one BVH layout, at Table 1's settings.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(super) struct LayoutProbe {
    pub(super) bvh: String,
    pub(super) probe: Probe,
}

/// Table 1's `auto` row of a scene.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(super) struct AutoCell {
    /// Its frames' medians (`order` and `sort` "auto"; `reorder_ms`
    /// includes the probe).
    pub(super) cell: CellResult,
    /// The order chosen in the first timed run, and why.
    pub(super) chosen: String,
    pub(super) reason: String,
    /// The chosen order's predicted reorder + trace, and what the first
    /// timed frame measured of them (without the probe), ms.
    pub(super) predicted_ms: f64,
    pub(super) measured_ms: f64,
    pub(super) probe_ms: f64,
    /// The scenes whose cells calibrated the model it used.
    pub(super) calibrated_on: Vec<String>,
    /// `auto` against Table 1's best fixed order and `static-1d`, their
    /// frames interleaved (absent in a results.json written before it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) paired: Option<AutoPaired>,
}

/// `auto`, the best fixed order of the scene's interleaved rounds
/// ([`RoundCell`]) and `static-1d`, each frame reorder + render (as
/// Table 1's last rows), measured in rounds of one frame of each, every
/// round in the opposite order of the last. Table 1's cells are minutes
/// apart and this machine drifts by more than the 5% that issue 13 bounds
/// `auto` by; within a round the three frames see the same load, so the
/// per-round ratios compare the orders, not the drift.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(super) struct AutoPaired {
    /// The round cell with the lowest median (Table 1's cell with the
    /// lowest reorder + render in results written before the rounds): its
    /// order and sort.
    pub(super) best_order: String,
    pub(super) best_sort: String,
    /// Reorder + render per round, ms: `auto` (its probe included), the
    /// best fixed order and `static-1d` (the same frames where that is
    /// the best).
    pub(super) auto_ms: Samples,
    pub(super) best_ms: Samples,
    pub(super) static1d_ms: Samples,
    /// Per round, best / auto and static-1d / auto (speed-ups of `auto`:
    /// below 1 it was slower), with their medians; ratios, not ms.
    pub(super) vs_best: Samples,
    pub(super) vs_static1d: Samples,
    /// The order `auto` chose in each round.
    pub(super) chose: Vec<String>,
}

/// One of Table 1's cells timed again in the scene's interleaved rounds:
/// one frame of each round cell per round, every round in the opposite
/// order of the last. A single frame of a cell has measured 40% off its
/// rounds' median on this machine (load drifts over the minutes between
/// cells); within a round the frames see the same load. The rounds time
/// every order with its radix (or its own) sort (`table1::TRACE_ORDERS`): every
/// order `auto` may choose is then priced from the rounds (an order
/// priced from its single frame was chosen on its outlier). The bitonic
/// cells (10-20x slower here, the paper's comparison) keep their Table 1
/// frames.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(super) struct RoundCell {
    pub(super) order: String,
    /// As [`CellResult::sort`].
    pub(super) sort: String,
    /// Reorder + render per round, ms.
    pub(super) ms: Samples,
    /// Reordering and the AO trace per round, ms (as
    /// [`CellResult::reorder_ms`] and [`CellResult::trace_ms`]): what the
    /// cost model calibrates from where a scene has rounds.
    pub(super) reorder_ms: Samples,
    pub(super) trace_ms: Samples,
    /// Per round, `static-1d`'s reorder + render over this cell's (its
    /// speed-up against `static-1d` in the same round), with the median.
    pub(super) vs_static1d: Samples,
}

/// Which frames a bench run measures (issue 13 item 5): a production AO
/// renderer rotates each pixel's samples (`--scramble`, spec section 4), so
/// the scrambled frame is the headline, and the unscrambled one, the
/// paper's, is measured beside it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub(super) enum ScrambleMode {
    /// Each scene scrambled, then unscrambled (its label `-unscrambled`);
    /// the studies on the scrambled frame. The default.
    Both,
    /// Scrambled frames only (`--scramble`).
    Scrambled,
    /// Unscrambled frames only (`--unscrambled`).
    Unscrambled,
}

impl ScrambleMode {
    /// Whether each entry of a scene is scrambled, in the order measured.
    pub(super) fn variants(self) -> &'static [bool] {
        match self {
            ScrambleMode::Both => &[true, false],
            ScrambleMode::Scrambled => &[true],
            ScrambleMode::Unscrambled => &[false],
        }
    }

    /// The words a caption adds after the samples per pixel.
    pub(super) fn caption(self) -> &'static str {
        match self {
            ScrambleMode::Both => ", scrambled (columns `-unscrambled`: unscrambled)",
            ScrambleMode::Scrambled => ", scrambled",
            ScrambleMode::Unscrambled => ", unscrambled",
        }
    }
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub(super) struct BenchSettings {
    pub(super) width: u32,
    pub(super) height: u32,
    pub(super) spp: u32,
    /// The frames of Table 1: `both` (each scene scrambled, the headline,
    /// then unscrambled), `scrambled` or `unscrambled`.
    pub(super) scramble: ScrambleMode,
    pub(super) runs: u32,
    /// Timed runs of the studies (figure 3, key precision, samples,
    /// effects): `runs`, or 1 with `--quick` unless `--runs` is given.
    pub(super) study_runs: u32,
    /// Timed rounds of the key study, its rows interleaved round by round,
    /// and of the interleaved rounds of Table 1 and `auto` (`AutoPaired`):
    /// 3 in a default run, else `study_runs`.
    pub(super) key_rounds: u32,
    pub(super) warm_up_runs: u32,
    pub(super) backend: String,
    /// The device limits requested (`adapter` or `webgpu`; `none` on the
    /// CPU backend).
    pub(super) limits: String,
    pub(super) quick: bool,
    /// The BVH layouts measured; the first is Table 1's and the studies'.
    pub(super) bvh: Vec<String>,
    /// The `--scene` values, in the order they are measured.
    pub(super) scenes: Vec<String>,
    /// `--full`: every cell measured at the run's size, the studies too.
    pub(super) full: bool,
    /// The frame of the studies (figure 3, key precision, effects): the
    /// run's, or without `--full` at most 256 x 256 pixels of its aspect.
    pub(super) study_width: u32,
    pub(super) study_height: u32,
    /// Where the bitonic cells were measured to be estimated (width,
    /// height); absent when every cell is measured at the run's size.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) bitonic_estimated_at: Option<[u32; 2]>,
    /// The frame of each Table 1 cell's warm-up (width, height) where it
    /// is smaller than the run's; absent when the warm-up is full size.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) warm_up_at: Option<[u32; 2]>,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub(super) struct BenchResults {
    /// The `rayorder` version that measured (`--resume` refuses another's).
    pub(super) version: String,
    pub(super) adapter: String,
    /// False while the run is under way (results.json is rewritten after
    /// every cell, so that an interrupted run keeps what it measured).
    pub(super) complete: bool,
    /// When and on how loaded a machine the run went.
    pub(super) run: RunInfo,
    pub(super) settings: BenchSettings,
    /// What each time means.
    pub(super) definitions: BTreeMap<String, String>,
    pub(super) scenes: Vec<SceneResult>,
    /// Wall time of each phase of this bench run, seconds, summed over the
    /// scenes (and over the sessions of a resumed run): where the run's
    /// own time went.
    pub(super) phase_s: BTreeMap<String, f64>,
    /// The effects study (lights, shadows, textures, `N = 0`): empty with
    /// `--table-only`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub(super) effects: Vec<EffectsRow>,
    /// The adapter a cost model of this run is tied to
    /// (`rayorder_core::auto::adapter_identity`).
    #[serde(default)]
    pub(super) cost_model_adapter: String,
}

/// When a run went and how busy the machine was: the numbers of a
/// loaded machine are slower, and a reader should know.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(super) struct RunInfo {
    /// Start of the run, UTC (`YYYY-MM-DD HH:MM:SS UTC`).
    pub(super) started_utc: String,
    /// Starts of the sessions that continued it (`--resume`), UTC.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub(super) resumed_utc: Vec<String>,
    /// Logical CPUs of the host.
    pub(super) cpus: usize,
    /// The host's 1, 5 and 15-minute load averages at the start of the run
    /// and when it last wrote results.json (absent where the system does
    /// not report them).
    pub(super) load_at_start: Option<[f64; 3]>,
    pub(super) load_at_end: Option<[f64; 3]>,
}

/// The `definitions` of results.json: what each time means.
pub(super) fn definitions() -> BTreeMap<String, String> {
    let pairs: BTreeMap<&str, &str> = BTreeMap::from([
        ("render_ms", "trace_ms (any_hit) + ao_accumulate + shade; excludes reordering, as the paper's render time"),
        ("trace_ms", "the any_hit pass: AO ray traversal"),
        ("bvh", "the BVH layout both trace passes traversed; Table 1 and the studies use the first of settings.bvh"),
        ("mrays_per_s", "AO rays cast per second of the median trace_ms, millions"),
        ("shade_ms", "ao_accumulate + shade"),
        ("reorder_ms", "reorder_ms.total of the frame report: keys, sort or csd, gather"),
        ("total_ms", "the whole frame from primary rays to shading"),
        ("median", "median of the timed runs (one warm-up run before them is not counted)"),
    ]);
    pairs.into_iter().map(|(k, v)| (k.to_string(), v.to_string())).collect()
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

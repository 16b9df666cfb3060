//! The studies of `rayorder bench` beyond Table 1 (issue 4): the paper's
//! Figure 3 (trace time against work-group size), and what accuracy costs
//! in time: key precision against reorder, trace and lockstep coherence,
//! and samples per pixel against image error.

use anyhow::{bail, Result};
use indicatif::ProgressBar;
use rayorder_core::camera::Camera;
use rayorder_core::coherence::LockstepStats;
use rayorder_core::key_zoo::KeyFamily;
use rayorder_core::report::FrameReport;
use rayorder_core::settings::{FrameSettings, Order, OriginGrid, SortAlgorithm, SortKey};
use rayorder_render::Renderer;
use serde::{Deserialize, Serialize};

use super::backends::{timed_frames, Backends};
use super::format::fmt_ms;
use super::stats::{f64_or_nan, median, Samples};

/// Work-group sizes of Figure 3 (paper: 32 to 512 threads).
pub(super) const WORKGROUP_SIZES: [u32; 5] = [32, 64, 128, 256, 512];
/// Samples per pixel of the error study.
pub(super) const SAMPLE_COUNTS: [u32; 7] = [1, 2, 4, 8, 16, 32, 64];
/// Samples per pixel of the error study's reference image.
pub(super) const REFERENCE_SPP: u32 = 1024;
/// Subgroup widths the lockstep model always reports besides the
/// adapter's own: NVIDIA's 32 (and AMD RDNA's), so that a run on lavapipe
/// (8) also says what a GPU's wider subgroups would see.
pub(super) const MODEL_LANES: [u32; 2] = [8, 32];

/// One point of Figure 3.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(super) struct WorkgroupPoint {
    /// Threads per work group of the `any_hit` pass.
    pub(super) workgroup_size: u32,
    /// AO traversal time.
    pub(super) trace_ms: Samples,
    /// AO rays per second at the median, millions.
    pub(super) mrays_per_s: f64,
}

/// Figure 3: `static-1d` trace time per work-group size. `None` for a
/// backend without work groups (the CPU renderer).
pub(super) fn workgroup_sweep(
    renderer: &mut Backends<'_>,
    camera: &Camera,
    base: &FrameSettings,
    runs: u32,
    bar: &ProgressBar,
) -> Result<Option<Vec<WorkgroupPoint>>> {
    let Backends::Gpu(gpu) = renderer else { return Ok(None) };
    let default = gpu.any_hit_workgroup_size();
    let max = gpu.context().limits.max_compute_invocations_per_workgroup;
    let settings = FrameSettings { order: Order::Static1d, ..*base };
    let mut points = Vec::new();
    for size in WORKGROUP_SIZES.into_iter().filter(|&s| s <= max) {
        bar.set_message(format!("figure 3: work groups of {size}"));
        if let Backends::Gpu(gpu) = renderer {
            gpu.set_any_hit_workgroup_size(size)?;
        }
        let (_, reports) = timed_frames(renderer, camera, &settings, runs, bar)?;
        let trace_ms = Samples::of(&reports, |r| r.trace_ms);
        let rays = reports.first().map_or(0, |r| r.ao_rays);
        let mrays_per_s = if trace_ms.median > 0.0 { rays as f64 / (trace_ms.median * 1e3) } else { 0.0 };
        points.push(WorkgroupPoint { workgroup_size: size, trace_ms, mrays_per_s });
    }
    if let Backends::Gpu(gpu) = renderer {
        gpu.set_any_hit_workgroup_size(default)?;
    }
    Ok(Some(points))
}

/// One row of the key-precision study.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(super) struct KeyRow {
    /// `O+D` (origin and direction bits) of a 32-bit key, `64`, `192`, or
    /// `none` for the static orders (rows for comparison).
    pub(super) key: String,
    /// The order the row ran.
    pub(super) order: String,
    /// Where the key's origin cells lay: `box` or `quantile` (extension
    /// E10). `box` in results written before it existed.
    #[serde(default = "box_grid")]
    pub(super) origin_grid: String,
    /// Key bits.
    pub(super) bits: u32,
    /// Reordering (keys + radix sort + gather).
    pub(super) reorder_ms: Samples,
    /// AO traversal.
    pub(super) trace_ms: Samples,
    /// reorder + trace.
    pub(super) reorder_plus_trace_ms: f64,
    /// The whole frame.
    pub(super) total_ms: Samples,
    /// Lockstep coherence of the traced order, one entry per subgroup
    /// width (see `rayorder_core::coherence`).
    pub(super) lockstep: Vec<LockstepStats>,
}

fn box_grid() -> String {
    OriginGrid::Box.name().to_string()
}

impl KeyRow {
    /// The row's name in charts and tables: the order for the static rows
    /// and the tiled orders, the key otherwise, with `quantile` after a key
    /// on the quantile origin grid.
    pub(super) fn label(&self) -> String {
        match (self.key.as_str(), self.origin_grid.as_str()) {
            ("none", _) => self.order.clone(),
            (key, "quantile") => format!("key {key} quantile"),
            (key, _) => format!("key {key}"),
        }
    }
}

/// The keys the study also runs on the quantile origin grid (extension
/// E10, issue 13 item 3), each beside its box-grid row: the spec's key, the
/// finest origin split, origin-only and two-point keys at 32 bits, the
/// 64-bit key, and (the `hash192` order) the 192-bit key.
const QUANTILE_KEYS: [(Order, SortKey); 6] = [
    (Order::Hash32, SortKey::SPEC),
    (Order::Hash32, SortKey::Split32 { origin_bits: 10, dir_bits: 1 }),
    (Order::Hash32, SortKey::Family { family: KeyFamily::Origin, wide: false }),
    (Order::Hash32, SortKey::Family { family: KeyFamily::TwoPoint, wide: false }),
    (Order::Hash32, SortKey::Key64),
    (Order::Hash192, SortKey::SPEC),
];

/// The key-precision study rows of a scene: the static orders, every
/// [`SortKey::STUDY`], [`SortKey::FAMILIES`] and [`SortKey::LEAVES`] key with `hash32`, `hash192`, the [`QUANTILE_KEYS`]
/// on the quantile origin grid, and the tiled orders, all sorted by
/// radix. Times from `renderer`; lockstep statistics from the CPU twin
/// traversal of the same ordered rays (`cpu`), for `lanes`. Every row must
/// give the AO image of `checksum` (Table 1's, when the study's frame is
/// Table 1's), else of its first row.
#[allow(clippy::too_many_arguments)]
pub(super) fn key_study(
    renderer: &Backends<'_>,
    cpu: &Renderer<'_>,
    camera: &Camera,
    base: &FrameSettings,
    runs: u32,
    lanes: &[u32],
    checksum: Option<&str>,
    bar: &ProgressBar,
) -> Result<Vec<KeyRow>> {
    let mut checksum = checksum.map(str::to_string);
    let configs = key_configs();
    // A warm-up round first (each configuration's first frame JIT-compiles
    // its passes and gives the checksum; the CPU twin's lockstep counts),
    // then `runs` timed rounds over every configuration, each round in the
    // opposite direction of the last: on a shared machine load comes and
    // goes over minutes, and configurations timed back to back one after
    // another would each see a different machine (a row run in a busy
    // minute looked up to 2x slower than one with the same lockstep
    // counts). Interleaved, a drift hits every row alike and cancels in
    // the medians; [`KeyRow`]'s samples are in round order.
    let settings: Vec<FrameSettings> = configs
        .iter()
        .map(|&(_, order, key, _, origin_grid)| FrameSettings {
            order,
            key,
            origin_grid,
            sort: SortAlgorithm::Radix,
            ..*base
        })
        .collect();
    let mut lockstep = Vec::with_capacity(configs.len());
    for ((name, order, _, _, origin_grid), settings) in configs.iter().zip(&settings) {
        bar.set_message(format!("key precision: {} ({name}, {origin_grid} grid), warm-up", order.name()));
        let frame = renderer.render(camera, settings)?;
        bar.inc(1);
        let want = checksum.get_or_insert_with(|| frame.report.ao_checksum.clone());
        if frame.report.ao_checksum != *want {
            bail!(
                "key {name} ({}) gives AO checksum {}, not {want}: an order must not change the image",
                order.name(),
                frame.report.ao_checksum
            );
        }
        lockstep.push(cpu.lockstep_stats(camera, settings, lanes)?.0);
        bar.inc(1);
    }
    let mut reports: Vec<Vec<FrameReport>> = vec![Vec::with_capacity(runs as usize); configs.len()];
    for round in 0..runs {
        let mut indices: Vec<usize> = (0..configs.len()).collect();
        if round % 2 == 1 {
            indices.reverse();
        }
        for i in indices {
            let (name, order, ..) = &configs[i];
            bar.set_message(format!("key precision: {} ({name}), round {} of {runs}", order.name(), round + 1));
            reports[i].push(renderer.render(camera, &settings[i])?.report);
            bar.inc(1);
        }
    }
    let mut rows = Vec::with_capacity(configs.len());
    for (((name, order, _, bits, origin_grid), reports), lockstep) in configs.into_iter().zip(reports).zip(lockstep) {
        rows.push(KeyRow {
            key: name,
            order: order.name().to_string(),
            origin_grid: origin_grid.name().to_string(),
            bits,
            reorder_plus_trace_ms: median(&reports.iter().map(|r| r.reorder_ms.total + r.trace_ms).collect::<Vec<_>>()),
            reorder_ms: Samples::of(&reports, |r| r.reorder_ms.total),
            trace_ms: Samples::of(&reports, |r| r.trace_ms),
            total_ms: Samples::of(&reports, |r| r.total_ms),
            lockstep,
        });
    }
    Ok(rows)
}

/// One row of the key study: its key's name, order, key, key bits and
/// origin grid.
type KeyConfig = (String, Order, SortKey, u32, OriginGrid);

/// The key study's rows, in table order: the static orders, the paper's
/// splits, extension E7's key families and E11's BVH-leaf keys (issue
/// 13) with `hash32`, the 192-bit key, the [`QUANTILE_KEYS`] on the
/// quantile grid (E10), and the tiled orders (E8).
fn key_configs() -> Vec<KeyConfig> {
    let boxed = OriginGrid::Box;
    let mut configs: Vec<KeyConfig> = vec![
        ("none".into(), Order::Static1d, SortKey::SPEC, 0, boxed),
        ("none".into(), Order::Static3d, SortKey::SPEC, 0, boxed),
    ];
    for key in SortKey::STUDY.into_iter().chain(SortKey::FAMILIES).chain(SortKey::LEAVES) {
        configs.push((key.name(), Order::Hash32, key, key.bits(), boxed));
    }
    configs.push(("192".into(), Order::Hash192, SortKey::SPEC, 192, boxed));
    for (order, key) in QUANTILE_KEYS {
        let (name, bits) = if order == Order::Hash192 { ("192".into(), 192) } else { (key.name(), key.bits()) };
        configs.push((name, order, key, bits, OriginGrid::Quantile));
    }
    // 4-bit direction bins, sorted within tiles of slots, and the same
    // bins made with the rays (issue 13 item 2).
    configs.push(("none".into(), Order::TileSort, SortKey::TILE_SORT, 4, boxed));
    configs.push(("none".into(), Order::CoherentGen, SortKey::TILE_SORT, 4, boxed));
    configs
}

/// Frames the key study renders per scene (for the progress bar): its
/// rows times the runs plus a warm-up, plus one CPU frame each.
pub(super) fn key_study_frames(runs: u32) -> u64 {
    key_configs().len() as u64 * (runs as u64 + 2)
}

/// The key study's `static-1d` row, the baseline of its gains and noise.
pub(super) fn static_1d_row(keys: &[KeyRow]) -> Option<&KeyRow> {
    keys.iter().find(|k| k.order == "static-1d")
}

/// How the key study timed its rows (`studies::key_study`): a warm-up
/// round, then rounds over every row, alternating direction.
pub(super) fn key_study_runs(runs: u32) -> String {
    if runs == 1 {
        "one timed round over every row after a warm-up round".to_string()
    } else {
        format!("median of {runs} timed rounds over every row, each in the opposite order of the last, after a warm-up round")
    }
}

/// The run-to-run noise the key study saw: its `static-1d` row's trace
/// across rounds (each round measures it once), as the spread
/// max / min - 1. `None` with fewer than two rounds.
pub(super) fn key_study_noise(keys: &[KeyRow]) -> Option<String> {
    let row = static_1d_row(keys)?;
    let t = &row.trace_ms.samples;
    if t.len() < 2 {
        return None;
    }
    let (lo, hi) = t.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), &v| (lo.min(v), hi.max(v)));
    // A zero or NaN time (a frame with no AO ray) gives no spread.
    if lo.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) || !hi.is_finite() {
        return None;
    }
    Some(format!(
        "Noise: `static-1d`'s trace took {} to {} over the rounds (a spread of {:.0}%); a difference between two rows smaller than that is within this run's noise.",
        fmt_ms(lo),
        fmt_ms(hi),
        100.0 * (hi / lo - 1.0)
    ))
}

/// One point of the samples study.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(super) struct SamplesPoint {
    /// Samples per pixel.
    pub(super) spp: u32,
    /// Root mean square difference to the reference AO image over all pixels.
    #[serde(deserialize_with = "f64_or_nan")]
    pub(super) rmse: f64,
    /// The whole frame.
    pub(super) total_ms: Samples,
    /// AO traversal.
    pub(super) trace_ms: Samples,
    /// AO rays cast.
    pub(super) ao_rays: u64,
}

/// The samples-against-error study of one scene.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(super) struct SamplesStudy {
    /// Image width.
    pub(super) width: u32,
    /// Image height.
    pub(super) height: u32,
    /// The reference's samples per pixel.
    pub(super) reference_spp: u32,
    /// The reference frame's time.
    pub(super) reference_total_ms: f64,
    /// The order every frame used (the image does not depend on it).
    pub(super) order: String,
    /// Always true: the points are Cranley-Patterson rotated per pixel, so
    /// the error is noise rather than the structured aliasing of one shared
    /// Halton set.
    pub(super) scrambled: bool,
    /// One point per sample count.
    pub(super) points: Vec<SamplesPoint>,
}

/// Root mean square difference of two images of the same size.
pub(super) fn rmse(a: &[f32], b: &[f32]) -> f64 {
    if a.is_empty() || a.len() != b.len() {
        return f64::NAN;
    }
    let sum: f64 = a.iter().zip(b).map(|(x, y)| (*x as f64 - *y as f64).powi(2)).sum();
    (sum / a.len() as f64).sqrt()
}

/// Samples per pixel against RMSE to a [`REFERENCE_SPP`] reference, all
/// scrambled, `static-3d`, at `side x side` pixels.
pub(super) fn samples_study(
    renderer: &Backends<'_>,
    camera: &Camera,
    base: &FrameSettings,
    side: u32,
    runs: u32,
    bar: &ProgressBar,
) -> Result<SamplesStudy> {
    let settings = FrameSettings { width: side, height: side, scramble: true, order: Order::Static3d, ..*base };
    bar.set_message(format!("samples: reference at {REFERENCE_SPP} spp"));
    let reference = renderer.render(camera, &FrameSettings { spp: REFERENCE_SPP, ..settings })?;
    bar.inc(1);
    let mut points = Vec::new();
    for spp in SAMPLE_COUNTS {
        bar.set_message(format!("samples: {spp} spp"));
        let (frame, reports) = timed_frames(renderer, camera, &FrameSettings { spp, ..settings }, runs, bar)?;
        points.push(SamplesPoint {
            spp,
            rmse: rmse(&frame.ao, &reference.ao),
            total_ms: Samples::of(&reports, |r| r.total_ms),
            trace_ms: Samples::of(&reports, |r| r.trace_ms),
            ao_rays: frame.report.ao_rays,
        });
    }
    Ok(SamplesStudy {
        width: side,
        height: side,
        reference_spp: REFERENCE_SPP,
        reference_total_ms: reference.report.total_ms,
        order: settings.order.name().to_string(),
        scrambled: true,
        points,
    })
}

/// Frames the samples study renders per scene (for the progress bar).
pub(super) fn samples_study_frames(runs: u32) -> u64 {
    1 + SAMPLE_COUNTS.len() as u64 * (runs as u64 + 1)
}

/// The built-in scene of the effects study: two lights, textured materials.
pub(super) const EFFECTS_SCENE: &str = "builtin:lit-room";

/// One frame configuration of the effects study (issue 6: a frame costs
/// only what its scene and settings call for).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(super) struct EffectsRow {
    /// What the frame renders, e.g. `lit-room, N = 0`.
    pub(super) frame: String,
    /// The scene.
    pub(super) scene: String,
    /// AO samples per pixel.
    pub(super) spp: u32,
    /// The frame's order (its shadow rays follow it).
    pub(super) order: String,
    /// Whether texturing was on.
    pub(super) textures: bool,
    /// Passes that ran, and passes the plan skipped.
    pub(super) passes_run: usize,
    /// The skipped passes' names.
    pub(super) skipped: Vec<String>,
    /// AO stage: `ao_ray_gen`, the AO reordering, `any_hit`, `ao_accumulate`.
    pub(super) ao_ms: Samples,
    /// Every `shadow_*` pass (generation, reordering, trace, scatter).
    pub(super) shadow_ms: Samples,
    /// Of that, the shadow rays' reordering (`shadow_reorder_ms.total`).
    pub(super) shadow_reorder_ms: Samples,
    /// `texture_fetch`.
    pub(super) texture_ms: Samples,
    /// The whole frame.
    pub(super) total_ms: Samples,
    /// Shadow rays traced, and texels read, in the first frame.
    pub(super) shadow_rays_cast: u64,
    /// Texels read.
    pub(super) texel_fetches: u64,
}

/// The AO stage's time in a report: its passes and the AO reordering.
fn ao_stage_ms(r: &FrameReport) -> f64 {
    let passes = r
        .passes
        .iter()
        .filter(|p| ["ao_ray_gen", "any_hit", "ao_accumulate"].contains(&p.name.as_str()))
        .fold(0.0, |a, p| a + p.ms);
    passes + r.reorder_ms.total
}

/// The frame configurations of the effects study, on the lit, textured
/// built-in scene and the unlit `corner`: what each effect costs, and that
/// what a frame does not call for costs nothing (no AO with `N = 0`, no
/// shadow pass without lights, no texel without texturing).
pub(super) fn effects_study(
    lit: &Backends<'_>,
    unlit: &Backends<'_>,
    camera: &Camera,
    unlit_camera: &Camera,
    base: &FrameSettings,
    runs: u32,
    bar: &ProgressBar,
) -> Result<Vec<EffectsRow>> {
    let spp = base.spp;
    let s = |spp: u32, order: Order, textures: bool| FrameSettings { spp, order, textures, ..*base };
    let configs = [
        ("lit-room, N = 0 (lights only)", true, s(0, Order::Static1d, false)),
        ("lit-room, static-1d", true, s(spp, Order::Static1d, false)),
        ("lit-room, static-3d", true, s(spp, Order::Static3d, false)),
        ("lit-room, hash32 (shadow rays sorted too)", true, s(spp, Order::Hash32, false)),
        ("lit-room, static-1d, textures", true, s(spp, Order::Static1d, true)),
        ("corner (no lights), static-1d, textures on", false, s(spp, Order::Static1d, true)),
    ];
    let mut rows = Vec::new();
    for (frame, is_lit, settings) in configs {
        bar.set_message(format!("effects: {frame}"));
        let (renderer, cam, scene) = if is_lit { (lit, camera, "lit-room") } else { (unlit, unlit_camera, "corner") };
        let (first, reports) = timed_frames(renderer, cam, &settings, runs, bar)?;
        let r = &first.report;
        // `fold` from +0: an empty f64 `sum` is -0.
        let shadow =
            |r: &FrameReport| r.passes.iter().filter(|p| p.name.starts_with("shadow_")).fold(0.0, |a, p| a + p.ms);
        let texture =
            |r: &FrameReport| r.passes.iter().filter(|p| p.name == "texture_fetch").fold(0.0, |a, p| a + p.ms);
        rows.push(EffectsRow {
            frame: frame.to_string(),
            scene: scene.to_string(),
            spp: settings.spp,
            order: settings.order.name().to_string(),
            textures: settings.textures,
            passes_run: r.passes.len(),
            skipped: r.skipped_passes.iter().map(|p| p.name.clone()).collect(),
            ao_ms: Samples::of(&reports, ao_stage_ms),
            shadow_ms: Samples::of(&reports, shadow),
            shadow_reorder_ms: Samples::of(&reports, |r| r.shadow_reorder_ms.total),
            texture_ms: Samples::of(&reports, texture),
            total_ms: Samples::of(&reports, |r| r.total_ms),
            shadow_rays_cast: r.shadow_rays_cast,
            texel_fetches: r.texel_fetches,
        });
    }
    Ok(rows)
}

/// Frames the effects study renders (for the progress bar).
pub(super) fn effects_study_frames(runs: u32) -> u64 {
    6 * (runs as u64 + 1)
}

#[cfg(test)]
mod tests {
    #[test]
    fn rmse_of_known_images() {
        assert_eq!(super::rmse(&[0.0, 1.0], &[0.0, 1.0]), 0.0);
        assert!((super::rmse(&[0.0, 0.0], &[1.0, 1.0]) - 1.0).abs() < 1e-12);
        assert!(super::rmse(&[0.0], &[]).is_nan());
    }

    fn row(key: &str, order: &str, trace: &[f64]) -> super::KeyRow {
        let samples = || super::Samples::new(trace.to_vec());
        super::KeyRow {
            key: key.into(),
            order: order.into(),
            origin_grid: "box".into(),
            bits: 0,
            reorder_ms: samples(),
            trace_ms: samples(),
            reorder_plus_trace_ms: 0.0,
            total_ms: samples(),
            lockstep: Vec::new(),
        }
    }

    #[test]
    fn the_key_study_noise_is_static_1d_spread_over_rounds() {
        let keys = [row("none", "static-3d", &[1.0, 9.0]), row("none", "static-1d", &[100.0, 125.0, 110.0])];
        let note = super::key_study_noise(&keys).unwrap();
        assert!(note.contains("a spread of 25%"), "{note}");
        // One round, or no static-1d row: nothing to say.
        assert!(super::key_study_noise(&[row("none", "static-1d", &[100.0])]).is_none());
        assert!(super::key_study_noise(&[row("24+8", "hash32", &[1.0, 2.0])]).is_none());
        assert!(super::key_study_runs(1).starts_with("one timed round"));
        assert!(super::key_study_runs(3).starts_with("median of 3 timed rounds"));
    }
}

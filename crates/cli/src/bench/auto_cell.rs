//! `--order auto` in the bench (extension E9; issue 13 items 4 and 5): each
//! scene's probe per BVH layout, the cost model calibrated from Table 1's
//! measured cells and those probes (written as `cost_model.json`, for
//! `rayorder render --order auto --cost-model`), and Table 1's `auto` row:
//! each scene's `auto` frames priced with the model of the scenes measured
//! so far, this one included (so the first scene's model is its own
//! cells': the row shows what a calibrated model picks, not a prediction
//! for an unseen scene).

use anyhow::{bail, Context, Result};
use rayorder_core::auto::{CalibrationSample, CostModel, ResolvedModel};
use rayorder_core::camera::Camera;
use rayorder_core::settings::{BvhLayout, FrameSettings, Order, SortAlgorithm};

use super::backends::Backends;
use super::results::{AutoCell, BenchResults, LayoutProbe, SceneResult};
use super::table1::summarize_as;

/// The file of the calibrated model in the output folder.
pub(super) const COST_MODEL_FILE: &str = "cost_model.json";

/// The probe of every layout of `layouts` for a frame of `base` (the
/// probe does not depend on the order), with `lanes`-wide subgroups.
pub(super) fn probes(
    renderer: &Backends<'_>,
    camera: &Camera,
    base: &FrameSettings,
    layouts: &[BvhLayout],
    lanes: u32,
) -> Result<Vec<LayoutProbe>> {
    let unpriced = CostModel::empty(lanes);
    layouts
        .iter()
        .map(|&bvh| {
            let (probe, _) = renderer.choose_order(camera, &FrameSettings { bvh, ..*base }, &unpriced)?;
            Ok(LayoutProbe { bvh: bvh.name().to_string(), probe })
        })
        .collect()
}

/// The calibration samples of a scene: each measured (not estimated)
/// cell with its layout's probe.
fn samples(sc: &SceneResult, spp: u32) -> Vec<CalibrationSample> {
    sc.cells
        .iter()
        .filter(|c| c.estimate.is_none())
        .filter_map(|c| {
            let order: Order = c.order.parse().ok()?;
            let bvh: BvhLayout = c.bvh.parse().ok()?;
            let sort = if order.uses_sort_setting() { Some(c.sort.parse::<SortAlgorithm>().ok()?) } else { None };
            let probe = &sc.probes.iter().find(|p| p.bvh == c.bvh)?.probe;
            Some(CalibrationSample {
                order,
                sort,
                bvh,
                slots: c.hit_pixels * spp as u64,
                reorder_ms: c.reorder_ms.median,
                trace_ms: c.trace_ms.median,
                lockstep_steps_per_slot: probe.order(order)?.lockstep_steps_per_slot,
            })
        })
        .collect()
}

/// The model calibrated from the first `scenes` scenes of `bench`.
pub(super) fn model(bench: &BenchResults, scenes: usize) -> CostModel {
    let st = &bench.settings;
    let used = &bench.scenes[..scenes.min(bench.scenes.len())];
    let samples: Vec<CalibrationSample> = used.iter().flat_map(|sc| samples(sc, st.spp)).collect();
    let lanes = used.iter().find_map(|sc| sc.probes.first()).map_or(8, |p| p.probe.lanes);
    let made_by = format!(
        "rayorder bench {} ({} x {}, {} spp{}, {} timed run(s) per cell; scenes {}), started {}",
        bench.version,
        st.width,
        st.height,
        st.spp,
        st.scramble.caption(),
        st.runs,
        used.iter().map(|sc| sc.label.as_str()).collect::<Vec<_>>().join(", "),
        bench.run.started_utc
    );
    CostModel::calibrate(&bench.cost_model_adapter, lanes, &made_by, &samples)
}

/// The model of the whole run as `cost_model.json` holds it.
pub(super) fn model_json(bench: &BenchResults) -> String {
    model(bench, bench.scenes.len()).to_json() + "\n"
}

/// Renders a scene's `auto` cell as `table1::run_cell` renders a fixed
/// one (a warm-up, at `warm_up` pixels where given, then `runs` timed
/// frames, each checked against `reference`), with the model of
/// `calibrated_on`.
#[allow(clippy::too_many_arguments)]
pub(super) fn run_auto(
    renderer: &Backends<'_>,
    camera: &Camera,
    base: &FrameSettings,
    model: CostModel,
    calibrated_on: Vec<String>,
    runs: u32,
    warm_up: Option<(u32, u32)>,
    spec: &str,
    reference: &Option<(String, String)>,
) -> Result<AutoCell> {
    let model = ResolvedModel { model, source: "this run's Table 1 cells".into(), warning: None };
    let describe = || format!("rendering {spec} with order auto");
    let warm = FrameSettings {
        width: warm_up.map_or(base.width, |w| w.0),
        height: warm_up.map_or(base.height, |w| w.1),
        ..*base
    };
    renderer.render_auto(camera, &warm, &model).with_context(describe)?;
    let mut reports = Vec::new();
    for run in 1..=runs.max(1) {
        let frame = renderer.render_auto(camera, base, &model).with_context(describe)?;
        if let Some((want, first)) = reference {
            if *want != frame.report.ao_checksum {
                bail!(
                    "{spec}: AO checksum {} of auto (chose {}), run {run} differs from {want} of {first}: every order must \
                     give the same AO image",
                    frame.report.ao_checksum,
                    frame.report.order
                );
            }
        }
        reports.push(frame.report);
    }
    let first = &reports[0];
    let Some(auto) = first.auto.clone() else { bail!("{spec}: an auto frame's report has no `auto`") };
    Ok(AutoCell {
        cell: summarize_as("auto", "auto", base.bvh.name(), &reports),
        chosen: auto.chosen.name().to_string(),
        reason: auto.reason,
        predicted_ms: auto.predicted_ms,
        measured_ms: auto.measured_ms,
        probe_ms: auto.probe.ms,
        calibrated_on,
    })
}

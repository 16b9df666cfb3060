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
use rayorder_core::report::FrameReport;
use rayorder_core::settings::{BvhLayout, FrameSettings, Order, SortAlgorithm};

use super::backends::Backends;
use super::results::{AutoCell, AutoPaired, BenchResults, CellResult, LayoutProbe, RoundCell, SceneResult};
use super::stats::{render_ms, Samples};
use super::table1::{summarize_as, TRACE_ORDERS};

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
/// cell with its layout's probe, its reorder and trace the medians of the
/// scene's interleaved rounds where it was timed in them (less drift than
/// the cell's own frames), else the cell's.
fn samples(sc: &SceneResult, spp: u32) -> Vec<CalibrationSample> {
    sc.cells
        .iter()
        .filter(|c| c.estimate.is_none())
        .filter_map(|c| {
            let order: Order = c.order.parse().ok()?;
            let bvh: BvhLayout = c.bvh.parse().ok()?;
            let sort = if order.uses_sort_setting() { Some(c.sort.parse::<SortAlgorithm>().ok()?) } else { None };
            let probe = &sc.probes.iter().find(|p| p.bvh == c.bvh)?.probe;
            let round = (c.bvh == sc.bvh).then(|| sc.round(&c.order, &c.sort)).flatten();
            let (reorder_ms, trace_ms) = match round {
                Some(r) => (r.reorder_ms.median, r.trace_ms.median),
                None => (c.reorder_ms.median, c.trace_ms.median),
            };
            Some(CalibrationSample {
                order,
                sort,
                bvh,
                slots: c.hit_pixels * spp as u64,
                reorder_ms,
                trace_ms,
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

/// The model of the first `scenes` scenes of `bench` as `auto` frames use
/// it (Table 1's `auto` row and its interleaved check).
pub(super) fn resolved_model(bench: &BenchResults, scenes: usize) -> ResolvedModel {
    ResolvedModel { model: model(bench, scenes), source: "this run's Table 1 cells".into(), warning: None }
}

/// Fails unless `report`'s AO image is `reference`'s (the checksum and
/// what gave it), naming the frame as `what`: every order must give the
/// same image.
fn check_image(spec: &str, reference: &Option<(String, String)>, report: &FrameReport, what: &str) -> Result<()> {
    match reference {
        Some((want, first)) if *want != report.ao_checksum => bail!(
            "{spec}: AO checksum {} of {what} differs from {want} of {first}: every order must give the same AO image",
            report.ao_checksum
        ),
        _ => Ok(()),
    }
}

/// The model of the whole run as `cost_model.json` holds it.
pub(super) fn model_json(bench: &BenchResults) -> String {
    model(bench, bench.scenes.len()).to_json() + "\n"
}

/// Renders a scene's `auto` cell as `table1::run_cell` renders a fixed
/// one (a warm-up, at `warm_up` pixels where given, then `runs` timed
/// frames, each checked against `reference`), with `model`, calibrated
/// on the scenes `calibrated_on`.
#[allow(clippy::too_many_arguments)]
pub(super) fn run_auto(
    renderer: &Backends<'_>,
    camera: &Camera,
    base: &FrameSettings,
    model: &ResolvedModel,
    calibrated_on: Vec<String>,
    runs: u32,
    warm_up: Option<(u32, u32)>,
    spec: &str,
    reference: &Option<(String, String)>,
) -> Result<AutoCell> {
    let describe = || format!("rendering {spec} with order auto");
    let warm = FrameSettings {
        width: warm_up.map_or(base.width, |w| w.0),
        height: warm_up.map_or(base.height, |w| w.1),
        ..*base
    };
    renderer.render_auto(camera, &warm, model).with_context(describe)?;
    let mut reports = Vec::new();
    for run in 1..=runs.max(1) {
        let frame = renderer.render_auto(camera, base, model).with_context(describe)?;
        check_image(spec, reference, &frame.report, &format!("auto (chose {}), run {run}", frame.report.order))?;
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
        paired: None,
    })
}

/// Reorder + render of a frame, ms: Table 1's `reorder + render` (the
/// probe is part of an `auto` frame's reorder time).
fn reorder_render_ms(report: &FrameReport) -> f64 {
    render_ms(report) + report.reorder_ms.total
}

/// The frame settings of Table 1's cell (`order`, `sort`) on `base`.
fn cell_settings(order: &str, sort: &str, base: &FrameSettings, spec: &str) -> Result<FrameSettings> {
    let order: Order = order.parse().map_err(|e| anyhow::anyhow!("{spec}: Table 1's cell {order}: {e}"))?;
    // `tile-sort` and `coherent-gen` have their own sort ("tile"), the
    // static orders none: their frames ignore the setting.
    let sort = if order.uses_sort_setting() {
        sort.parse::<SortAlgorithm>().map_err(|e| anyhow::anyhow!("{spec}: Table 1's sort {sort}: {e}"))?
    } else {
        SortAlgorithm::Radix
    };
    Ok(FrameSettings { order, sort, ..*base })
}

/// Renders `frames` (each a frame's settings, or `None` for an `auto`
/// frame with `model`) in `rounds` rounds, each round in the opposite
/// order of the last, every frame checked against `reference`: per frame,
/// its reports in round order.
#[allow(clippy::too_many_arguments)]
fn interleaved(
    renderer: &Backends<'_>,
    camera: &Camera,
    base: &FrameSettings,
    model: Option<&ResolvedModel>,
    frames: &[Option<FrameSettings>],
    rounds: u32,
    spec: &str,
    reference: &Option<(String, String)>,
) -> Result<Vec<Vec<FrameReport>>> {
    let mut reports = vec![Vec::new(); frames.len()];
    for round in 0..rounds.max(1) {
        let mut order: Vec<usize> = (0..frames.len()).collect();
        if round % 2 == 1 {
            order.reverse();
        }
        for which in order {
            let context = || format!("rendering {spec}: interleaved round {}", round + 1);
            let frame = match (&frames[which], model) {
                (Some(settings), _) => renderer.render(camera, settings).with_context(context)?,
                (None, Some(model)) => renderer.render_auto(camera, base, model).with_context(context)?,
                (None, None) => bail!("{spec}: an auto frame in the interleaved rounds needs a cost model"),
            };
            check_image(
                spec,
                reference,
                &frame.report,
                &format!("the interleaved round's {} frame", frame.report.order),
            )?;
            reports[which].push(frame.report);
        }
    }
    Ok(reports)
}

/// Per round, `num`'s value over `den`'s.
fn ratios(num: &[f64], den: &[f64]) -> Samples {
    Samples::new(num.iter().zip(den).map(|(n, d)| n / d).collect())
}

/// Table 1's measured cells of `sc` in its layout that are among
/// [`TRACE_ORDERS`], timed again in `rounds` interleaved rounds (see
/// [`RoundCell`]), every frame checked against `reference`. Empty when
/// `static-1d`, the rounds' reference, was not measured.
#[allow(clippy::too_many_arguments)]
pub(super) fn run_rounds(
    renderer: &Backends<'_>,
    camera: &Camera,
    base: &FrameSettings,
    sc: &SceneResult,
    rounds: u32,
    spec: &str,
    reference: &Option<(String, String)>,
) -> Result<Vec<RoundCell>> {
    let cells: Vec<&CellResult> = TRACE_ORDERS
        .iter()
        .filter_map(|&(order, sort)| {
            sc.cells.iter().find(|c| c.estimate.is_none() && c.bvh == sc.bvh && c.order == order && c.sort == sort)
        })
        .collect();
    if cells.first().is_none_or(|c| c.order != Order::Static1d.name()) {
        return Ok(Vec::new());
    }
    let frames: Vec<Option<FrameSettings>> =
        cells.iter().map(|c| cell_settings(&c.order, &c.sort, base, spec).map(Some)).collect::<Result<_>>()?;
    let reports = interleaved(renderer, camera, base, None, &frames, rounds, spec, reference)?;
    let ms: Vec<Vec<f64>> = reports.iter().map(|r| r.iter().map(reorder_render_ms).collect()).collect();
    Ok(cells
        .iter()
        .zip(reports.iter().zip(&ms))
        .map(|(c, (reports, own))| RoundCell {
            order: c.order.clone(),
            sort: c.sort.clone(),
            ms: Samples::new(own.clone()),
            reorder_ms: Samples::new(reports.iter().map(|r| r.reorder_ms.total).collect()),
            trace_ms: Samples::new(reports.iter().map(|r| r.trace_ms).collect()),
            vs_static1d: ratios(&ms[0], own),
        })
        .collect())
}

/// The best fixed order of `sc`: the round cell with the lowest median
/// (a tie keeps Table 1's order), or without rounds Table 1's measured
/// cell of its layout with the lowest reorder + render. Its order and sort.
pub(super) fn best_fixed(sc: &SceneResult) -> Option<(String, String)> {
    let from_rounds = sc.rounds.iter().min_by(|a, b| a.ms.median.total_cmp(&b.ms.median));
    if let Some(r) = from_rounds {
        return Some((r.order.clone(), r.sort.clone()));
    }
    sc.cells
        .iter()
        .filter(|c| c.estimate.is_none() && c.bvh == sc.bvh && c.reorder_render_ms().is_finite())
        .min_by(|a, b| a.reorder_render_ms().total_cmp(&b.reorder_render_ms()))
        .map(|c| (c.order.clone(), c.sort.clone()))
}

/// `auto` against the best fixed order of `sc` ([`best_fixed`]) and
/// against `static-1d`, in `rounds` rounds of one frame each (two where
/// the best is `static-1d`), each round in the opposite order of the
/// last, every frame checked against `reference`; `auto` uses `model`
/// (its row's). `None` when the scene has no measured cell.
#[allow(clippy::too_many_arguments)]
pub(super) fn run_paired(
    renderer: &Backends<'_>,
    camera: &Camera,
    base: &FrameSettings,
    model: &ResolvedModel,
    sc: &SceneResult,
    rounds: u32,
    spec: &str,
    reference: &Option<(String, String)>,
) -> Result<Option<AutoPaired>> {
    let Some((best_order, best_sort)) = best_fixed(sc) else { return Ok(None) };
    let static1d = cell_settings(Order::Static1d.name(), "none", base, spec)?;
    let best_is_static1d = best_order == Order::Static1d.name();
    let mut frames = vec![Some(static1d), None];
    if !best_is_static1d {
        frames.insert(1, Some(cell_settings(&best_order, &best_sort, base, spec)?));
    }
    let reports = interleaved(renderer, camera, base, Some(model), &frames, rounds, spec, reference)?;
    let ms: Vec<Vec<f64>> = reports.iter().map(|r| r.iter().map(reorder_render_ms).collect()).collect();
    let (static1d_ms, auto_ms) = (&ms[0], &ms[frames.len() - 1]);
    let best_ms = if best_is_static1d { static1d_ms } else { &ms[1] };
    Ok(Some(AutoPaired {
        best_order,
        best_sort,
        vs_best: ratios(best_ms, auto_ms),
        vs_static1d: ratios(static1d_ms, auto_ms),
        auto_ms: Samples::new(auto_ms.clone()),
        best_ms: Samples::new(best_ms.clone()),
        static1d_ms: Samples::new(static1d_ms.clone()),
        chose: reports[frames.len() - 1].iter().map(|r| r.order.clone()).collect(),
    }))
}

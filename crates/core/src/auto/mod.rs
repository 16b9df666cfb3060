//! `--order auto` (extension E9; issue 13 item 4): per frame, the order
//! that minimizes predicted reorder + trace time.
//!
//! Three steps, each its own piece:
//! 1. [`probe`]: on a few full-resolution windows of the frame, the CPU
//!    twins make the frame's AO rays and the lockstep model of
//!    [`crate::coherence`] gives each candidate order's lockstep steps per
//!    slot (how well the order keeps a subgroup's lanes busy).
//! 2. [`CostModel`]: per adapter, order, sort and BVH layout, nanoseconds of
//!    reordering per slot and of tracing per lockstep step, calibrated by
//!    `rayorder bench` from its Table 1 cells (a file), or built in.
//! 3. [`choose`]: each priced candidate's predicted cost, the cheapest
//!    taken; a dynamic order must beat the best static order by
//!    [`AUTO_MARGIN`], so that a misprediction costs little where the gain
//!    is small (sorting is paid in full, its gain only predicted).
//!
//! The renderers' `render_auto` run the probe, choose, render the frame in
//! the chosen order and [`attach`] the choice to its report: the frame
//! is exactly the chosen fixed order's (the same image, bit for bit), and
//! its report says what was chosen, why, and the predicted against the
//! measured cost.

mod model;
mod probe;

pub use model::{
    adapter_identity, resolve, CalibrationSample, CostEntry, CostModel, CostModelError, ResolvedModel,
    COST_MODEL_FORMAT,
};
pub use probe::{
    pick_evenly, probe, probe_candidates, probe_window_count, OrderProbe, Probe, ProbeInput, PROBE_CANDIDATES,
    PROBE_MAX_WINDOWS, PROBE_PIXEL_SHARE, PROBE_SCOUT_RAYS, PROBE_WINDOW_HEIGHT, PROBE_WINDOW_WIDTH,
};

use crate::bvh::BvhRef;
use crate::camera::{Camera, CameraError};
use crate::layout::SurfaceTriangle;
use crate::order::OrderError;
use crate::report::FrameReport;
use crate::settings::{FrameSettings, Order, SettingsError};
use serde::Serialize;

/// How much cheaper (a share of its predicted cost) a dynamic order must
/// be predicted than the best static order to be chosen over it.
pub const AUTO_MARGIN: f64 = 0.04;

/// The orders `auto` may choose for `settings`: every order whose settings
/// validate (a 64-bit key leaves out `csd32`).
pub fn candidates(settings: &FrameSettings) -> Vec<Order> {
    Order::ALL.into_iter().filter(|&order| FrameSettings { order, ..*settings }.validate().is_ok()).collect()
}

/// One candidate's prediction for the frame.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AutoCandidate {
    /// The order.
    pub order: Order,
    /// Predicted reordering, ms.
    pub predicted_reorder_ms: f64,
    /// Predicted AO trace, ms.
    pub predicted_trace_ms: f64,
    /// Their sum.
    pub predicted_ms: f64,
    /// The probe's lockstep steps per slot for the order.
    pub lockstep_steps_per_slot: f64,
    /// The probe's share of active lanes for the order.
    pub active_lane_share: f64,
}

/// What [`choose`] decided.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AutoChoice {
    /// The order to render.
    pub order: Order,
    /// Why, in a sentence.
    pub reason: String,
    /// The frame's expected AO slots: its pixels x the probe's hit share x spp.
    pub expected_slots: f64,
    /// Every priced candidate, cheapest first.
    pub candidates: Vec<AutoCandidate>,
    /// Candidates the model has no entry for.
    pub unpriced: Vec<Order>,
}

impl AutoChoice {
    /// The chosen order's prediction (`None` when nothing was priced).
    pub fn chosen(&self) -> Option<&AutoCandidate> {
        self.candidates.iter().find(|c| c.order == self.order)
    }
}

/// Prices every probed order with `model` for a frame of `settings` (see
/// the module docs) and picks one. Nothing priced, or a probe with no AO
/// slot, gives `static-1d`, which needs no reordering.
pub fn choose(model: &CostModel, probe: &Probe, settings: &FrameSettings) -> AutoChoice {
    let expected_slots = settings.region().pixels() as f64 * probe.hit_share() * settings.spp as f64;
    let mut candidates = Vec::new();
    let mut unpriced = Vec::new();
    for p in &probe.orders {
        let Some(e) = model.entry(p.order, settings.sort, settings.bvh) else {
            unpriced.push(p.order);
            continue;
        };
        let reorder = expected_slots * e.reorder_ns_per_slot * 1e-6;
        let trace = expected_slots * p.lockstep_steps_per_slot * e.trace_ns_per_step * 1e-6;
        candidates.push(AutoCandidate {
            order: p.order,
            predicted_reorder_ms: reorder,
            predicted_trace_ms: trace,
            predicted_ms: reorder + trace,
            lockstep_steps_per_slot: p.lockstep_steps_per_slot,
            active_lane_share: p.active_lane_share,
        });
    }
    // Cheapest first; equal predictions keep the spec's table order.
    candidates.sort_by(|a, b| a.predicted_ms.total_cmp(&b.predicted_ms));
    let pick = |order: Order, reason: String| AutoChoice {
        order,
        reason,
        expected_slots,
        candidates: candidates.clone(),
        unpriced: unpriced.clone(),
    };
    if probe.slots == 0 {
        return pick(Order::Static1d, "the probe found no AO ray to order: static-1d, which reorders nothing".into());
    }
    let Some(best) = candidates.first() else {
        return pick(Order::Static1d, "the cost model prices no candidate: static-1d, which reorders nothing".into());
    };
    let best_static = candidates.iter().find(|c| !c.order.is_dynamic());
    let runner_up = |chosen: Order| {
        candidates
            .iter()
            .find(|c| c.order != chosen)
            .map_or(String::new(), |c| format!("; next {} at {:.1} ms", c.order, c.predicted_ms))
    };
    match best_static {
        Some(s) if best.order.is_dynamic() && best.predicted_ms > s.predicted_ms * (1.0 - AUTO_MARGIN) => pick(
            s.order,
            format!(
                "{} predicted {:.1} ms, {} {:.1} ms: less than {:.0}% cheaper than the best static order, so {}",
                best.order,
                best.predicted_ms,
                s.order,
                s.predicted_ms,
                100.0 * AUTO_MARGIN,
                s.order
            ),
        ),
        _ => {
            let versus = match best_static {
                Some(s) if s.order != best.order => {
                    format!(
                        ", {:.0}% under {} ({:.1} ms)",
                        100.0 * (1.0 - best.predicted_ms / s.predicted_ms),
                        s.order,
                        s.predicted_ms
                    )
                }
                _ => String::new(),
            };
            pick(
                best.order,
                format!(
                    "cheapest predicted: {} at {:.1} ms (reorder {:.1} + trace {:.1}){versus}{}",
                    best.order,
                    best.predicted_ms,
                    best.predicted_reorder_ms,
                    best.predicted_trace_ms,
                    runner_up(best.order)
                ),
            )
        }
    }
}

/// Why a frame could not be probed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ProbeError {
    /// The settings are outside the stated limits.
    #[error(transparent)]
    Settings(#[from] SettingsError),
    /// The camera cannot produce rays.
    #[error(transparent)]
    Camera(#[from] CameraError),
    /// A window's slots could not be ordered.
    #[error(transparent)]
    Order(#[from] OrderError),
}

/// What both renderers' `choose_order` do: checks `settings` (their order
/// aside), probes every candidate of the frame of `camera` on the scene
/// (its BVH in the frame's layout, its surface triangles, its bounding-box
/// diagonal for the default AO radius) with `model.lanes`-wide subgroups,
/// and chooses with `model`.
pub fn choose_order(
    bvh: BvhRef<'_>,
    surface: &[SurfaceTriangle],
    scene_diagonal: f32,
    camera: &Camera,
    settings: &FrameSettings,
    model: &CostModel,
) -> Result<(Probe, AutoChoice), ProbeError> {
    let settings = FrameSettings { order: Order::Static1d, ..*settings };
    settings.validate()?;
    let basis = camera.basis(settings.width, settings.height)?;
    let radius = settings.radius_for(scene_diagonal);
    let input = ProbeInput { bvh, surface, basis: &basis, settings: &settings, radius, lanes: model.lanes };
    let probe = probe(&input, &candidates(&settings))?;
    let choice = choose(model, &probe, &settings);
    Ok((probe, choice))
}

/// The probe as the report gives it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ProbeReport {
    /// Windows sampled.
    pub windows: u32,
    /// Pixels sampled.
    pub pixels: u64,
    /// Slots of the sample.
    pub slots: u64,
    /// Lanes of the lockstep model.
    pub lanes: u32,
    /// Mean nodes per cast ray of the sample.
    pub nodes_per_ray: f64,
    /// Its wall time, ms (in the frame's `reorder_ms.probe`).
    pub ms: f64,
}

/// The report's `auto`: what `--order auto` chose for the frame, why, and
/// how the prediction compares with what the frame measured.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AutoReport {
    /// The order chosen (the report's `order`).
    pub chosen: Order,
    /// Why.
    pub reason: String,
    /// Where the cost model came from (`file PATH`, `built-in (gpu)`).
    pub cost_model: String,
    /// Why a given cost-model file was not used.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cost_model_warning: Option<String>,
    /// The chosen order's predicted reorder + trace, ms.
    pub predicted_ms: f64,
    /// The frame's measured reorder (without the probe) + trace, ms.
    pub measured_ms: f64,
    /// The probe.
    pub probe: ProbeReport,
    /// The frame's expected AO slots ([`AutoChoice::expected_slots`]).
    pub expected_slots: f64,
    /// Every priced candidate, cheapest first.
    pub candidates: Vec<AutoCandidate>,
    /// Candidates the model has no entry for.
    pub unpriced: Vec<Order>,
}

/// Writes the choice into the report of the frame rendered in its order:
/// `auto`, and the probe's time in `reorder_ms` (`probe` and `total`) and
/// `total_ms`, since the frame paid for it.
pub fn attach(report: &mut FrameReport, choice: AutoChoice, probe: &Probe, model: &ResolvedModel) {
    let measured_ms = report.reorder_ms.total + report.trace_ms;
    report.reorder_ms.probe = Some(probe.ms);
    report.reorder_ms.total += probe.ms;
    report.total_ms += probe.ms;
    report.auto = Some(AutoReport {
        chosen: choice.order,
        predicted_ms: choice.chosen().map_or(f64::NAN, |c| c.predicted_ms),
        measured_ms,
        reason: choice.reason,
        cost_model: model.source.clone(),
        cost_model_warning: model.warning.clone(),
        probe: ProbeReport {
            windows: probe.windows.len() as u32,
            pixels: probe.pixels,
            slots: probe.slots,
            lanes: probe.lanes,
            nodes_per_ray: probe.nodes_per_ray,
            ms: probe.ms,
        },
        expected_slots: choice.expected_slots,
        candidates: choice.candidates,
        unpriced: choice.unpriced,
    });
}

#[cfg(test)]
mod tests;

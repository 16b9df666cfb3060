//! The renderer of a bench run, GPU or CPU, and its timed frames (one
//! warm-up, then the timed runs) that Table 1 and the studies share.

use anyhow::{Context, Result};
use indicatif::ProgressBar;
use rayorder_core::auto::{AutoChoice, CostModel, Probe, ResolvedModel};
use rayorder_core::camera::Camera;
use rayorder_core::report::FrameReport;
use rayorder_core::settings::{BvhLayout, FrameSettings};
use rayorder_gpu::{GpuContext, GpuRenderer};
use rayorder_render::{Frame, Renderer};
use rayorder_scene::Scene;

/// The renderer of a bench run.
pub(super) enum Backends<'a> {
    Gpu(Box<GpuRenderer>),
    Cpu(Renderer<'a>),
}

impl<'a> Backends<'a> {
    /// A renderer of `scene` with `layout`'s BVH built (the other layouts
    /// are built by their first frame): on the GPU context, or the CPU
    /// renderer without one.
    pub(super) fn new(ctx: Option<&GpuContext>, scene: &'a Scene, layout: BvhLayout) -> Result<Backends<'a>> {
        Ok(match ctx {
            Some(ctx) => Backends::Gpu(Box::new(GpuRenderer::with_layout(ctx, scene, layout)?)),
            None => Backends::Cpu(Renderer::with_layout(scene, layout)?),
        })
    }

    /// A frame in the order `--order auto` chooses with `model`.
    pub(super) fn render_auto(
        &self,
        camera: &Camera,
        settings: &FrameSettings,
        model: &ResolvedModel,
    ) -> Result<Frame> {
        Ok(match self {
            Backends::Gpu(r) => r.render_auto(camera, settings, model)?,
            Backends::Cpu(r) => r.render_auto(camera, settings, model)?,
        })
    }

    /// `--order auto`'s probe of a frame and the order `model` chooses.
    pub(super) fn choose_order(
        &self,
        camera: &Camera,
        settings: &FrameSettings,
        model: &CostModel,
    ) -> Result<(Probe, AutoChoice)> {
        Ok(match self {
            Backends::Gpu(r) => r.choose_order(camera, settings, model)?,
            Backends::Cpu(r) => r.choose_order(camera, settings, model)?,
        })
    }

    pub(super) fn render(&self, camera: &Camera, settings: &FrameSettings) -> Result<Frame> {
        Ok(match self {
            Backends::Gpu(r) => r.render(camera, settings)?,
            Backends::Cpu(r) => r.render(camera, settings)?,
        })
    }
}

/// Renders one warm-up frame and `runs` timed frames; returns the first
/// frame and the timed frames' reports.
pub(super) fn timed_frames(
    renderer: &Backends<'_>,
    camera: &Camera,
    settings: &FrameSettings,
    runs: u32,
    bar: &ProgressBar,
) -> Result<(Frame, Vec<FrameReport>)> {
    let mut first = None;
    let mut reports = Vec::new();
    for run in 0..=runs {
        let frame = renderer.render(camera, settings)?;
        bar.inc(1);
        if run > 0 {
            reports.push(frame.report.clone());
        }
        if first.is_none() {
            first = Some(frame);
        }
    }
    Ok((first.context("no frame rendered")?, reports))
}

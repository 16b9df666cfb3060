//! A bench run's plan: its settings resolved from the flags (`--quick`'s
//! and `--full`'s defaults), results.json's `settings`, and the steps the
//! run measures in order, for the progress bar and `--resume`.

use anyhow::{bail, Result};
use rayorder_core::settings::{BvhLayout, FrameSettings};

use super::estimate;
use super::progress::Step;
use super::results::{BenchSettings, ScrambleMode};
use super::scene_spec::unique_labels;
use super::studies;
use super::table1::CellKey;
use super::BenchArgs;
use crate::args::{requested_limits, Backend};

/// The scenes of the paper's Table 1 (stand-ins of Serpentine City, Fairy Forest, Armadillo).
const DEFAULT_SCENES: [&str; 3] = ["builtin:city", "builtin:forest", "builtin:armadillo"];
/// Timed rounds of the key study in a default run (no `--runs`, no
/// `--quick`): its rows are interleaved round by round, and three rounds
/// give each row a median that a passing load burst does not decide.
pub(super) const KEY_ROUNDS: u32 = 3;

/// `--quick`: image side, samples per pixel and timed runs.
const QUICK: (u32, u32, u32) = (128, 4, 3);
/// Image side of the samples study (its 1024-spp reference costs 1024 rays
/// per pixel): full run and `--quick`.
const SAMPLES_SIDE: (u32, u32) = (256, 32);

/// A step of the run, for the progress bar and for finding it again.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum StepId {
    /// Scene, index into `Bench::cells`.
    Cell(usize, usize),
    Workgroups(usize),
    Keys(usize),
    Samples(usize),
    Effects,
}

/// Pixels of the studies' frame without `--full`.
const STUDY_PIXELS: u64 = 256 * 256;

/// The studies' frame for a `width x height` run without `--full`: the
/// run's, or at most [`STUDY_PIXELS`] of its aspect.
fn study_size(width: u32, height: u32) -> (u32, u32) {
    let pixels = u64::from(width) * u64::from(height);
    if pixels <= STUDY_PIXELS {
        return (width, height);
    }
    let f = (STUDY_PIXELS as f64 / pixels as f64).sqrt();
    (((f64::from(width) * f) as u32).max(1), ((f64::from(height) * f) as u32).max(1))
}

/// A bench run's settings, resolved from the flags: `--quick`'s defaults
/// where a flag is not given.
pub(super) struct Plan {
    /// The scene of each entry: a scene is measured once per frame of
    /// `scramble` (scrambled first).
    pub(super) scenes: Vec<String>,
    /// File-name stems of the entries' images, one per entry.
    pub(super) labels: Vec<String>,
    /// Whether each entry's frames are scrambled.
    pub(super) scrambled: Vec<bool>,
    /// Whether each entry runs the studies: a scene's first entry.
    pub(super) studied: Vec<bool>,
    pub(super) scramble: ScrambleMode,
    /// The frame of the first entry; [`Plan::base_of`] is each entry's.
    pub(super) base: FrameSettings,
    /// The layouts measured, without repeats; `base.bvh` is the first.
    pub(super) layouts: Vec<BvhLayout>,
    pub(super) runs: u32,
    pub(super) study_runs: u32,
    /// Timed rounds of the key study and of the interleaved rounds of
    /// Table 1's cells and `auto` ([`KEY_ROUNDS`] unless `--runs` or
    /// `--quick` says otherwise).
    pub(super) key_rounds: u32,
    /// Not `--table-only`.
    pub(super) studies: bool,
    pub(super) samples_side: u32,
    /// The frame of the studies (`base` at their size).
    pub(super) study: FrameSettings,
    /// Without `--full`, where the bitonic cells are measured to be
    /// estimated (`estimate::reduced_size`).
    pub(super) estimate_at: Option<(u32, u32)>,
    /// Without `--full`, the frame of each cell's warm-up where it is
    /// smaller than the run's (the studies' size): the warm-up compiles
    /// the order's pipelines and builds the layout, which do not depend
    /// on the frame's size, and every frame makes its own buffers, so a
    /// full-size warm-up only costs time (issue 15 item 3).
    pub(super) warm_up_at: Option<(u32, u32)>,
}

impl Plan {
    pub(super) fn new(args: &BenchArgs) -> Result<Plan> {
        // `--full` times the paper's 5 runs; the default run one (its
        // budget, issue 15 item 3: on lavapipe a 1024 x 1024 x 16 frame of
        // the forest traces for about 20 s, and this machine drifts by 2-12%
        // between two cells of one permutation measured minutes apart, which
        // a median of three frames of one cell does not remove).
        let (qside, qspp, qruns) = if args.quick {
            QUICK
        } else if args.full {
            (1024, 16, 5)
        } else {
            (1024, 16, 1)
        };
        let width = args.width.unwrap_or(qside);
        let height = args.height.unwrap_or(qside);
        let spp = args.spp.unwrap_or(qspp);
        let runs = args.runs.unwrap_or(qruns);
        if runs == 0 {
            bail!("--runs must be at least 1");
        }
        // `--quick` times the studies once each (after the warm-up): they are
        // a preview there, and Table 1 keeps its medians.
        let study_runs = if args.quick && args.runs.is_none() { 1 } else { runs };
        // The key study compares some 30 rows whose differences are often a
        // few percent, so without `--runs` it takes the median of
        // KEY_ROUNDS interleaved rounds (`studies::key_study`), not one.
        let key_rounds = if args.runs.is_none() && !args.quick { KEY_ROUNDS } else { study_runs };
        let given: Vec<String> = if args.scenes.is_empty() {
            DEFAULT_SCENES.iter().map(|s| s.to_string()).collect()
        } else {
            args.scenes.clone()
        };
        let scramble = if args.scramble {
            ScrambleMode::Scrambled
        } else if args.unscrambled {
            ScrambleMode::Unscrambled
        } else {
            ScrambleMode::Both
        };
        let (mut scenes, mut labels, mut scrambled, mut studied) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for (spec, label) in given.iter().zip(unique_labels(&given)) {
            for (k, &s) in scramble.variants().iter().enumerate() {
                scenes.push(spec.clone());
                // The headline (scrambled) entry keeps the scene's label.
                labels.push(if scramble == ScrambleMode::Both && !s {
                    format!("{label}-unscrambled")
                } else {
                    label.clone()
                });
                scrambled.push(s);
                studied.push(k == 0);
            }
        }
        // The default run measures the default layout alone (the trace
        // table's other rows double its time); `--quick`, `--full` and
        // `--bvh` measure both or those given.
        let default_layouts: &[BvhLayout] =
            if args.quick || args.full { &BvhLayout::ALL[..] } else { &BvhLayout::ALL[..1] };
        let mut layouts: Vec<BvhLayout> = Vec::new();
        for &l in if args.bvh.is_empty() { default_layouts } else { &args.bvh[..] } {
            if !layouts.contains(&l) {
                layouts.push(l);
            }
        }
        let bvh = layouts.first().copied().unwrap_or_default();
        let first = scramble.variants()[0];
        let base = FrameSettings { width, height, spp, scramble: first, bvh, ..Default::default() };
        base.validate()?;
        let samples_side = if args.quick { SAMPLES_SIDE.1 } else { SAMPLES_SIDE.0 };
        let (study_width, study_height) = if args.full { (width, height) } else { study_size(width, height) };
        let study = FrameSettings { width: study_width, height: study_height, ..base };
        let estimate_at = if args.full { None } else { estimate::reduced_size(width, height, spp) };
        let smaller = (study.width, study.height) != (width, height);
        let warm_up_at = (!args.full && smaller).then_some((study.width, study.height));
        Ok(Plan {
            scenes,
            labels,
            scrambled,
            studied,
            scramble,
            base,
            layouts,
            runs,
            study_runs,
            key_rounds,
            studies: !args.table_only,
            samples_side,
            study,
            estimate_at,
            warm_up_at,
        })
    }

    /// The steps of the run in the order they run (each scene's Table 1
    /// cells and studies, then the effects), for the progress bar: its
    /// frames and AO rays; the work-group sweep only with a GPU's
    /// `max_workgroup`.
    pub(super) fn steps(&self, cells: &[CellKey], max_workgroup: Option<u32>) -> (Vec<Step>, Vec<StepId>) {
        let base = &self.base;
        let rays = |w: u32, h: u32, spp: u32| f64::from(w) * f64::from(h) * f64::from(spp.max(1));
        let frame_rays = rays(base.width, base.height, base.spp);
        let study_rays = rays(self.study.width, self.study.height, base.spp);
        let (runs, study_runs) = (u64::from(self.runs), u64::from(self.study_runs));
        let mut steps = Vec::new();
        let mut ids = Vec::new();
        let mut add = |id: StepId, name: String, kind: String, frames: u64, work: f64| {
            ids.push(id);
            steps.push(Step { name, kind, frames, work });
        };
        let warm_up_rays = self.warm_up_at.map_or(frame_rays, |(w, h)| rays(w, h, base.spp));
        for (i, label) in self.labels.iter().enumerate() {
            for (j, cell) in cells.iter().enumerate() {
                let name = format!("{label}: {}", cell.describe());
                match self.estimated(*cell) {
                    Some((w, h)) => {
                        let frames = runs + 1;
                        let (name, kind) =
                            (format!("{name} at {w} x {h}, to estimate"), format!("{} small", cell.kind()));
                        add(StepId::Cell(i, j), name, kind, frames, rays(w, h, base.spp) * frames as f64);
                    }
                    None => {
                        let work = warm_up_rays + frame_rays * runs as f64;
                        add(StepId::Cell(i, j), name, cell.kind(), runs + 1, work);
                    }
                }
            }
            if !self.studies || !self.studied[i] {
                continue;
            }
            if let Some(max) = max_workgroup {
                let sizes = studies::WORKGROUP_SIZES.iter().filter(|&&s| s <= max).count() as u64;
                let frames = sizes * (study_runs + 1);
                let name = format!("{label}: figure 3 (work-group sizes)");
                add(StepId::Workgroups(i), name, "figure 3".into(), frames, study_rays * frames as f64);
            }
            let frames = studies::key_study_frames(self.key_rounds);
            let name = format!("{label}: key precision");
            add(StepId::Keys(i), name, "key precision".into(), frames, study_rays * frames as f64);
            let side = self.samples_side;
            let spp: f64 = studies::SAMPLE_COUNTS.iter().map(|&n| rays(side, side, n)).sum();
            let work = rays(side, side, studies::REFERENCE_SPP) + spp * (study_runs + 1) as f64;
            let frames = studies::samples_study_frames(self.study_runs);
            add(StepId::Samples(i), format!("{label}: samples"), "samples".into(), frames, work);
        }
        if self.studies {
            let frames = studies::effects_study_frames(self.study_runs);
            add(StepId::Effects, "effects".into(), "effects".into(), frames, study_rays * frames as f64);
        }
        (steps, ids)
    }

    /// Entry `index`'s Table 1 frame: [`Plan::base`] scrambled or not.
    pub(super) fn base_of(&self, index: usize) -> FrameSettings {
        FrameSettings { scramble: self.scrambled.get(index).copied().unwrap_or(self.base.scramble), ..self.base }
    }

    /// Entry `index`'s studies' frame: [`Plan::study`] scrambled or not.
    pub(super) fn study_of(&self, index: usize) -> FrameSettings {
        FrameSettings { scramble: self.scrambled.get(index).copied().unwrap_or(self.study.scramble), ..self.study }
    }

    /// Where `cell` is measured to be estimated; `None` for a cell
    /// measured at the run's size.
    pub(super) fn estimated(&self, cell: CellKey) -> Option<(u32, u32)> {
        self.estimate_at.filter(|_| cell.is_bitonic())
    }

    /// The `settings` of results.json (an error for a bad `RAYORDER_LIMITS`).
    pub(super) fn settings(&self, args: &BenchArgs) -> Result<BenchSettings> {
        Ok(BenchSettings {
            width: self.base.width,
            height: self.base.height,
            spp: self.base.spp,
            scramble: self.scramble,
            runs: self.runs,
            study_runs: self.study_runs,
            key_rounds: self.key_rounds,
            warm_up_runs: 1,
            backend: match args.backend {
                Backend::Gpu => "gpu".into(),
                Backend::Cpu => "cpu".into(),
            },
            limits: requested_limits(args.backend, args.limits)?.map_or("none", |l| l.name()).into(),
            quick: args.quick,
            bvh: self.layouts.iter().map(|l| l.name().to_string()).collect(),
            // The scenes given, once each (`scramble` says which frames of each).
            scenes: self.scenes.iter().step_by(self.scramble.variants().len()).cloned().collect(),
            full: args.full,
            study_width: self.study.width,
            study_height: self.study.height,
            bitonic_estimated_at: self.estimate_at.map(|(w, h)| [w, h]),
            warm_up_at: self.warm_up_at.map(|(w, h)| [w, h]),
        })
    }
}

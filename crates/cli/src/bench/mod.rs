//! `rayorder bench`: the paper's Table 1 (render and reorder times of every
//! ray order and sort, per scene), its Figures 3, 4 and 6, and what accuracy
//! costs in time (key precision, samples per pixel), with every measured
//! number as JSON and CSV and the charts as PNG.
//!
//! Per scene the renderer is built once (one GPU context for all scenes),
//! then every cell — `static-1d`, `static-3d` (sort irrelevant: run once),
//! and `hash32`, `hash192`, `csd32` with radix and with bitonic sort — renders
//! one warm-up frame and `K` timed frames of the same settings; the tables
//! report medians of the `K` samples. Those cells and the studies trace the
//! first BVH layout of `--bvh` (default: `cwbvh`, then `bvh2`); each other
//! layout adds one cell per order (radix sort), for the trace table's AO
//! Mrays/s per order and layout. The studies (`studies`) follow the same
//! rule.
//!
//! Modules, each using only those above it: `stats` (medians, `Samples`)
//! and `format` (numbers in the tables); `backends` (the renderer, timed
//! frames) and `scene_spec` (`--scene` values); `studies`; `results` (the
//! results.json data); `table1`; `outputs` (files, charts, stdout). This
//! module holds the flags and runs the steps in order.

mod backends;
mod format;
mod outputs;
mod pareto;
mod results;
mod scene_spec;
mod stats;
mod studies;
mod table1;

use anyhow::{bail, Context, Result};
use clap::Args;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rayorder_core::camera::Camera;
use rayorder_core::settings::{BvhLayout, FrameSettings};
use rayorder_gpu::GpuContext;
use rayorder_render::{output, Frame, Renderer};
use rayorder_scene::Scene;
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::Instant;

use self::backends::Backends;
use self::results::{BenchResults, BenchSettings, SceneResult};
use self::scene_spec::{split_scene_spec, unique_labels};
use self::studies::{EffectsRow, KeyRow, SamplesStudy, WorkgroupPoint};
use self::table1::CellKey;
use crate::args::{Backend, CameraArgs};

/// The scenes of the paper's Table 1 (stand-ins of Serpentine City, Fairy Forest, Armadillo).
const DEFAULT_SCENES: [&str; 3] = ["builtin:city", "builtin:forest", "builtin:armadillo"];
/// `--quick`: image side, samples per pixel and timed runs.
const QUICK: (u32, u32, u32) = (128, 4, 3);
/// Image side of the samples study (its 1024-spp reference costs 1024 rays
/// per pixel): full run and `--quick`.
const SAMPLES_SIDE: (u32, u32) = (256, 32);

#[derive(Args, Debug)]
pub struct BenchArgs {
    /// Scene file or `builtin:NAME`; repeatable (default: builtin:city, builtin:forest,
    /// builtin:armadillo). A camera for this scene alone may follow a `#`:
    /// `PATH#eye=x,y,z;target=x,y,z;up=x,y,z;vfov=DEG` (any subset; it overrides --eye etc.).
    #[arg(long = "scene")]
    scenes: Vec<String>,
    /// Image width in pixels (default 1024; 192 with --quick).
    #[arg(long)]
    width: Option<u32>,
    /// Image height in pixels (default 1024; 192 with --quick).
    #[arg(long)]
    height: Option<u32>,
    /// AO samples per hit pixel (default 16; 4 with --quick).
    #[arg(long)]
    spp: Option<u32>,
    /// Timed runs K after one warm-up run; the median is reported (default 5; 3 with --quick).
    #[arg(long)]
    runs: Option<u32>,
    /// Cranley-Patterson rotation of the Halton points per pixel.
    #[arg(long)]
    scramble: bool,
    /// A small benchmark: 128 x 128, 4 spp, 3 timed runs for Table 1 and one for the studies, samples study at
    /// 32 x 32 (explicit flags still win).
    #[arg(long)]
    quick: bool,
    /// Camera for every scene (default: each scene's own camera or framing).
    #[command(flatten)]
    camera: CameraArgs,
    /// Skip the studies (Figure 3, key precision, samples): Table 1 and Figures 4 and 6 only.
    #[arg(long)]
    table_only: bool,
    /// Where the frames run.
    #[arg(long, value_enum, default_value = "gpu")]
    backend: Backend,
    /// BVH layouts to measure, comma-separated or repeated: cwbvh, bvh2 (default: both, cwbvh first).
    /// Table 1 and the studies trace the first; every layout gets one cell per order in the trace
    /// table (AO Mrays/s per order and layout, in table1.md).
    #[arg(long = "bvh", value_delimiter = ',')]
    bvh: Vec<BvhLayout>,
    /// Output folder: table1.md, accuracy.md, results.json, results.csv (+ keys, samples,
    /// workgroups CSVs), the charts (fig3_workgroup, fig4_csd_phases, fig6_times, keys_times,
    /// keys_lanes, samples_error .png), `{scene}-ao.exr`, `{scene}.png`.
    #[arg(long, default_value = "bench-out")]
    out: PathBuf,
}

/// A bench run's settings, resolved from the flags: `--quick`'s defaults
/// where a flag is not given.
struct Plan {
    scenes: Vec<String>,
    /// File-name stems of the scenes' images, one per scene.
    labels: Vec<String>,
    base: FrameSettings,
    /// The layouts measured, without repeats; `base.bvh` is the first.
    layouts: Vec<BvhLayout>,
    runs: u32,
    study_runs: u32,
    /// Not `--table-only`.
    studies: bool,
    samples_side: u32,
}

impl Plan {
    fn new(args: &BenchArgs) -> Result<Plan> {
        let (qside, qspp, qruns) = if args.quick { QUICK } else { (1024, 16, 5) };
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
        let scenes: Vec<String> = if args.scenes.is_empty() {
            DEFAULT_SCENES.iter().map(|s| s.to_string()).collect()
        } else {
            args.scenes.clone()
        };
        let labels = unique_labels(&scenes);
        let mut layouts: Vec<BvhLayout> = Vec::new();
        for &l in if args.bvh.is_empty() { &BvhLayout::ALL[..] } else { &args.bvh[..] } {
            if !layouts.contains(&l) {
                layouts.push(l);
            }
        }
        let bvh = layouts.first().copied().unwrap_or_default();
        let base = FrameSettings { width, height, spp, scramble: args.scramble, bvh, ..Default::default() };
        base.validate()?;
        let samples_side = if args.quick { SAMPLES_SIDE.1 } else { SAMPLES_SIDE.0 };
        Ok(Plan { scenes, labels, base, layouts, runs, study_runs, studies: !args.table_only, samples_side })
    }

    /// Frames the run renders, for the progress bar: `cells` per scene,
    /// the studies, and the work-group sweep only on the `gpu`.
    fn frames(&self, cells: usize, gpu: bool) -> u64 {
        let runs = self.study_runs;
        let mut per_scene = cells as u64 * (self.runs as u64 + 1);
        if self.studies {
            per_scene += studies::key_study_frames(runs) + studies::samples_study_frames(runs);
            if gpu {
                per_scene += studies::WORKGROUP_SIZES.len() as u64 * (runs as u64 + 1);
            }
        }
        let effects = if self.studies { studies::effects_study_frames(runs) } else { 0 };
        per_scene * self.scenes.len() as u64 + effects
    }

    /// The `settings` of results.json.
    fn settings(&self, args: &BenchArgs) -> BenchSettings {
        BenchSettings {
            width: self.base.width,
            height: self.base.height,
            spp: self.base.spp,
            scramble: args.scramble,
            runs: self.runs,
            study_runs: self.study_runs,
            warm_up_runs: 1,
            backend: match args.backend {
                Backend::Gpu => "gpu".into(),
                Backend::Cpu => "cpu".into(),
            },
            quick: args.quick,
            bvh: self.layouts.iter().map(|l| l.name().to_string()).collect(),
        }
    }
}

/// Wall time of each phase of the run, seconds, summed over the scenes.
struct PhaseClock {
    phase_s: BTreeMap<&'static str, f64>,
    clock: Instant,
}

impl PhaseClock {
    fn start() -> PhaseClock {
        PhaseClock { phase_s: BTreeMap::new(), clock: Instant::now() }
    }

    /// Adds the time since the last lap (or the start) to `phase`.
    fn lap(&mut self, phase: &'static str) {
        *self.phase_s.entry(phase).or_default() += self.clock.elapsed().as_secs_f64();
        self.clock = Instant::now();
    }
}

/// Lockstep widths: the adapter's subgroup first, then the model's.
fn lockstep_lanes(ctx: Option<&GpuContext>) -> Vec<u32> {
    let mut lanes: Vec<u32> = ctx.map(|c| c.info.subgroup_min_size).filter(|&l| l > 0).into_iter().collect();
    lanes.extend(studies::MODEL_LANES.iter().filter(|l| !lanes.contains(l)).collect::<Vec<_>>());
    lanes
}

/// The progress bar of `frames` frames, on stderr.
fn progress_bar(frames: u64) -> Result<ProgressBar> {
    let bar = ProgressBar::with_draw_target(Some(frames), ProgressDrawTarget::stderr());
    bar.set_style(
        ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {pos}/{len} frames  {msg}")
            .context("progress bar template")?
            .progress_chars("=> "),
    );
    Ok(bar)
}

/// What every scene of a run shares.
struct Bench<'a> {
    args: &'a BenchArgs,
    plan: &'a Plan,
    /// `None` on the CPU backend.
    ctx: Option<&'a GpuContext>,
    cells: Vec<CellKey>,
    lanes: Vec<u32>,
    bar: ProgressBar,
}

/// The studies of one scene: Figure 3, key precision, samples.
type SceneStudies = (Option<Vec<WorkgroupPoint>>, Vec<KeyRow>, Option<SamplesStudy>);

impl Bench<'_> {
    /// One scene: its camera and renderer, Table 1's cells, the studies,
    /// and its images (`{label}-ao.exr`, `{label}.png`).
    fn scene(&self, spec: &str, label: &str, clock: &mut PhaseClock) -> Result<SceneResult> {
        let (plan, bar) = (self.plan, &self.bar);
        bar.set_message(format!("{label}: loading"));
        let (path, own) = split_scene_spec(spec)?;
        let scene = rayorder_scene::open(&path).with_context(|| format!("loading scene {path}"))?;
        // The scene's own `#` camera wins over --eye etc., both over the scene's camera.
        let camera = own.over(self.args.camera.over(scene.camera_or_framed()));
        camera.basis(plan.base.width, plan.base.height).context("invalid camera")?;
        bar.set_message(format!("{label}: building the renderer"));
        let started = Instant::now();
        let mut renderer = Backends::new(self.ctx, &scene, plan.base.bvh)?;
        let renderer_build_ms = started.elapsed().as_secs_f64() * 1e3;
        clock.lap("scenes, renderers, images");

        let (cells, frame) =
            table1::run_cells(&renderer, &camera, &plan.base, &self.cells, plan.runs, spec, label, bar)?;
        clock.lap("table 1");
        let (workgroup_sweep, keys, samples) = if plan.studies {
            self.scene_studies(&mut renderer, &scene, &camera, &frame, spec, label, clock)?
        } else {
            (None, Vec::new(), None)
        };
        let out = &self.args.out;
        let ao_image = format!("{label}-ao.exr");
        let png_image = format!("{label}.png");
        output::write_exr_y(&out.join(&ao_image), frame.width, frame.height, &frame.ao)?;
        output::write_png_rgb8(&out.join(&png_image), frame.width, frame.height, &frame.rgb8())?;
        Ok(SceneResult {
            scene: spec.to_string(),
            bvh: plan.base.bvh.name().to_string(),
            label: label.to_string(),
            triangles: frame.report.triangles,
            radius: frame.report.radius,
            renderer_build_ms,
            camera,
            ao_image,
            png_image,
            cells,
            workgroup_sweep,
            lanes: self.lanes.clone(),
            keys,
            samples,
        })
    }

    /// Figure 3, key precision and samples on one scene; `frame` is its
    /// Table 1 image, whose checksum every key must reproduce.
    #[allow(clippy::too_many_arguments)]
    fn scene_studies(
        &self,
        renderer: &mut Backends<'_>,
        scene: &Scene,
        camera: &Camera,
        frame: &Frame,
        spec: &str,
        label: &str,
        clock: &mut PhaseClock,
    ) -> Result<SceneStudies> {
        let (plan, bar) = (self.plan, &self.bar);
        let (base, runs) = (&plan.base, plan.study_runs);
        let workgroup_sweep =
            studies::workgroup_sweep(renderer, camera, base, runs, bar).with_context(|| format!("{spec}: figure 3"))?;
        clock.lap("figure 3");
        bar.set_message(format!("{label}: CPU twin for the lockstep statistics"));
        let cpu = Renderer::with_layout(scene, base.bvh)?;
        let checksum = frame.report.ao_checksum.clone();
        let keys = studies::key_study(renderer, &cpu, camera, base, runs, &self.lanes, &checksum, bar)
            .with_context(|| format!("{spec}: key precision"))?;
        clock.lap("key precision");
        let samples = studies::samples_study(renderer, camera, base, plan.samples_side, runs, bar)
            .with_context(|| format!("{spec}: samples"))?;
        clock.lap("samples");
        Ok((workgroup_sweep, keys, Some(samples)))
    }

    /// The effects study: once per bench, on built-in scenes.
    fn effects(&self, clock: &mut PhaseClock) -> Result<Vec<EffectsRow>> {
        self.bar.set_message("effects: building the renderers");
        let lit_scene = rayorder_scene::open(studies::EFFECTS_SCENE)?;
        let unlit_scene = rayorder_scene::open("builtin:corner")?;
        let bvh = self.plan.base.bvh;
        let (lit, unlit) = (Backends::new(self.ctx, &lit_scene, bvh)?, Backends::new(self.ctx, &unlit_scene, bvh)?);
        let (camera, unlit_camera) = (lit_scene.camera_or_framed(), unlit_scene.camera_or_framed());
        let effects = studies::effects_study(
            &lit,
            &unlit,
            &camera,
            &unlit_camera,
            &self.plan.base,
            self.plan.study_runs,
            &self.bar,
        )
        .context("effects study")?;
        clock.lap("effects");
        Ok(effects)
    }
}

pub fn run(args: BenchArgs) -> Result<()> {
    let plan = Plan::new(&args)?;
    // The folder and every file the run will write are checked before any
    // frame is measured, so that a bad --out fails at once, not after the
    // benchmark (issue 14 item 6).
    output::prepare_folder(&args.out).context("--out")?;
    for name in outputs::file_names(&plan.labels, plan.studies) {
        output::check_writable(&args.out.join(name)).context("--out")?;
    }
    let ctx = match args.backend {
        Backend::Gpu => Some(GpuContext::new()?),
        Backend::Cpu => None,
    };
    let adapter = ctx.as_ref().map_or_else(|| "cpu reference renderer".to_string(), |c| c.adapter_description());
    eprintln!("adapter: {adapter}");

    let cells = CellKey::all(&plan.layouts);
    let bar = progress_bar(plan.frames(cells.len(), ctx.is_some()))?;
    let bench = Bench { args: &args, plan: &plan, ctx: ctx.as_ref(), cells, lanes: lockstep_lanes(ctx.as_ref()), bar };
    let mut clock = PhaseClock::start();
    let mut scenes = Vec::new();
    for (spec, label) in plan.scenes.iter().zip(&plan.labels) {
        scenes.push(bench.scene(spec, label, &mut clock)?);
    }
    let effects = if plan.studies { bench.effects(&mut clock)? } else { Vec::new() };
    bench.bar.finish_and_clear();

    let results = BenchResults {
        adapter,
        settings: plan.settings(&args),
        definitions: results::definitions(),
        scenes,
        phase_s: clock.phase_s,
        effects,
    };
    outputs::write_results(&results, &args.out, plan.studies)
}

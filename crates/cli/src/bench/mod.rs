//! `rayorder bench`: the paper's Table 1 (render and reorder times of every
//! ray order and sort, per scene), its Figures 3, 4 and 6, and what accuracy
//! costs in time (key precision, samples per pixel), with every measured
//! number as JSON and CSV and the charts as PNG.
//!
//! Per scene the renderer is built once (one GPU context for all scenes),
//! then every cell — `static-1d`, `static-3d` (sort irrelevant: run once),
//! `hash32`, `hash192`, `csd32` with radix and with bitonic sort,
//! `tile-sort` and `coherent-gen` — renders one warm-up frame and `K` timed
//! frames of the same settings; the tables report medians of the `K`
//! samples. Those cells and the studies trace the first BVH layout of
//! `--bvh`; each other layout adds one cell per order (radix sort), for the
//! trace table's AO Mrays/s per order and layout. The studies (`studies`)
//! follow the same rule, except the key study, whose 30-odd rows differ by
//! a few percent: it warms every row up first, then times rounds over all
//! of them, each round in the opposite order of the last, so that a
//! machine's load drift hits every row alike (3 rounds unless `--runs` or
//! `--quick` sets them), and states the run's noise (`static-1d`'s spread
//! over the rounds). After a scene's cells, the cells but the bitonic ones
//! (`table1::TRACE_ORDERS`) are timed again in such rounds
//! (`auto_cell::run_rounds`): a single frame of a cell has measured 40%
//! off its rounds' median on this machine, so Table 1's rounds rows, the
//! best fixed order, the cost model (`auto`'s row and `cost_model.json`)
//! and the summary use the rounds' medians. Then `auto`'s row, and `auto`
//! against the best fixed order and `static-1d` in rounds of their own
//! (`auto_cell::run_paired`).
//!
//! `--full` is the paper's protocol: both layouts, 5 timed runs after a
//! full-size warm-up, every cell and study at the run's size (hours on
//! lavapipe). The default run fits a budget (issue 15 item 3): one timed
//! run (`--runs K` for medians), each cell's warm-up at the studies' size
//! (it compiles pipelines and builds the layout, which do not depend on
//! the size; every frame makes its own buffers), `cwbvh` alone, a bitonic
//! cell above 2^20 AO rays measured at a smaller frame and its sort scaled
//! (`estimate`, marked in every table), and the studies at most 256 x 256
//! pixels. On lavapipe (2 cores) it took 13 min 15 s (2026-12-21, idle).
//!
//! results.json is rewritten (atomically) after every cell and study, so
//! that an interrupted run keeps what it measured and `--resume DIR`
//! continues it; the other files and index.html, the page of the whole
//! run, are written at the end.
//!
//! Modules, each using only those above it: `stats` (medians, `Samples`)
//! and `format` (numbers in the tables); `backends` (the renderer, timed
//! frames) and `scene_spec` (`--scene` values); `studies`; `estimate`;
//! `results` (the results.json data) and `run_info` (date, load); `table1`; `resume`
//! (reading back a folder); `auto_cell` (the probes, the cost model and
//! Table 1's `auto` row); `progress` (the bar and its time left); `plan`
//! (the settings resolved from the flags, and the steps);
//! `pareto`, `html` (index.html) and `outputs` (files, charts, stdout).
//! This module holds the flags and runs the steps in order.

mod auto_cell;
mod backends;
mod estimate;
mod format;
mod html;
mod outputs;
mod pareto;
mod plan;
mod progress;
mod results;
mod resume;
mod run_info;
mod scene_spec;
mod stats;
mod studies;
mod table1;

use anyhow::{bail, Context, Result};
use clap::Args;
use indicatif::ProgressBar;
use rayorder_core::camera::Camera;
use rayorder_core::settings::{BvhLayout, FrameSettings, Order};
use rayorder_gpu::GpuContext;
use rayorder_render::{output, Frame, Renderer};
use rayorder_scene::Scene;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use self::backends::Backends;
use self::plan::{Plan, StepId};
use self::progress::Progress;
use self::results::{BenchResults, BenchSettings, SceneResult};
use self::scene_spec::split_scene_spec;
use self::table1::CellKey;
use crate::args::{open_gpu, Backend, CameraArgs, Limits};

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
    /// Timed runs K after one warm-up run; the median is reported (default 1; 5 with --full; 3 with
    /// --quick). The key study times K rounds over its rows, interleaved, and so do Table 1's cells
    /// but the bitonic ones, and the check of `auto` against the best of them and static-1d
    /// (default 3; 1 with --quick).
    #[arg(long)]
    runs: Option<u32>,
    /// Scrambled frames only (Cranley-Patterson rotation of the Halton points per pixel). Default:
    /// each scene scrambled (the headline, as production AO renders) and then unscrambled (the
    /// paper's frame, labelled `-unscrambled`), the studies on the scrambled frame.
    #[arg(long, conflicts_with = "unscrambled")]
    scramble: bool,
    /// Unscrambled frames only (one Halton point set shared by every pixel, as in the paper).
    #[arg(long)]
    unscrambled: bool,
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
    /// Device limits to request: adapter (its own) or webgpu (the WebGPU
    /// defaults, as a browser gives). Default: RAYORDER_LIMITS, else adapter.
    #[arg(long, value_enum)]
    limits: Option<Limits>,
    /// BVH layouts to measure, comma-separated or repeated: cwbvh, bvh2 (default: cwbvh; both, cwbvh
    /// first, with --quick or --full).
    /// Table 1 and the studies trace the first; every layout gets one cell per order in the trace
    /// table (AO Mrays/s per order and layout, in table1.md).
    #[arg(long = "bvh", value_delimiter = ',')]
    bvh: Vec<BvhLayout>,
    /// Output folder: index.html (the page of the whole run: open it), table1.md, accuracy.md,
    /// results.json (rewritten after every cell, for --resume), results.csv (+ keys, samples,
    /// workgroups CSVs), the charts (fig3_workgroup, fig4_csd_phases, fig6_times, keys_times,
    /// keys_lanes, samples_error .png), `{scene}-ao.exr`, `{scene}.png`, and cost_model.json (the cost
    /// model of `render --order auto --cost-model`, calibrated from this run's Table 1 cells).
    #[arg(long, default_value = "bench-out")]
    out: PathBuf,
    /// Continue the interrupted run in DIR (instead of --out): the cells in its results.json are
    /// kept, the rest measured. Give the settings it was started with; a folder of other settings,
    /// another adapter or another version is refused, saying what differs.
    #[arg(long, value_name = "DIR", conflicts_with = "out")]
    resume: Option<PathBuf>,
    /// Measure every cell of both layouts at the run's size with full-size warm-ups, 5 timed runs and
    /// the studies at the run's size too (the paper's protocol; hours at the default size on
    /// lavapipe, where a GPU bitonic frame of 16.7M keys takes minutes). Without it: 1 timed run
    /// (--runs K for medians); each cell's warm-up at the studies' size; the cwbvh layout alone
    /// (--bvh cwbvh,bvh2 adds the other); a bitonic cell above 2^20 AO rays measured at a smaller
    /// frame and its sort scaled by n log2(n)^2 (marked "(est.)"); the studies at most 256 x 256.
    #[arg(long)]
    full: bool,
    /// When done, print index.html's path and open it where a desktop opener (xdg-open with a
    /// display, macOS open) exists.
    #[arg(long)]
    open: bool,
}

/// Wall time of each phase of the run, seconds: laps added to results.json's
/// `phase_s` (summed over the scenes and the sessions of a resumed run).
struct PhaseClock {
    clock: Instant,
}

impl PhaseClock {
    fn start() -> PhaseClock {
        PhaseClock { clock: Instant::now() }
    }

    /// Adds the time since the last lap (or the start) to `phase` of `phase_s`.
    fn lap(&mut self, phase: &str, phase_s: &mut BTreeMap<String, f64>) {
        *phase_s.entry(phase.to_string()).or_default() += self.clock.elapsed().as_secs_f64();
        self.clock = Instant::now();
    }
}

/// Lockstep widths: the adapter's subgroup first, then the model's.
fn lockstep_lanes(ctx: Option<&GpuContext>) -> Vec<u32> {
    let mut lanes: Vec<u32> = ctx.map(|c| c.info.subgroup_min_size).filter(|&l| l > 0).into_iter().collect();
    lanes.extend(studies::MODEL_LANES.iter().filter(|l| !lanes.contains(l)).collect::<Vec<_>>());
    lanes
}

/// The environment variable that makes a run hang after that many cells
/// measured (and saved): the CLI tests kill it there, as an interrupt.
const HANG_AFTER_CELLS: &str = "RAYORDER_BENCH_HANG_AFTER_CELLS";

/// What every scene of a run shares.
struct Bench<'a> {
    args: &'a BenchArgs,
    plan: &'a Plan,
    out: &'a Path,
    /// `None` on the CPU backend.
    ctx: Option<&'a GpuContext>,
    cells: Vec<CellKey>,
    lanes: Vec<u32>,
    steps: Vec<StepId>,
    progress: Progress,
    /// Cells measured in this session, for [`HANG_AFTER_CELLS`].
    measured: std::cell::Cell<u32>,
    hang_after: Option<u32>,
}

impl Bench<'_> {
    fn step(&self, id: StepId) -> usize {
        self.steps.iter().position(|&s| s == id).unwrap_or(usize::MAX)
    }

    fn bar(&self) -> &ProgressBar {
        self.progress.bar()
    }

    /// Records the time since the last lap under `phase` and writes
    /// results.json as it stands, so that an interrupt keeps it.
    fn save(&self, results: &mut BenchResults, clock: &mut PhaseClock, phase: &str) -> Result<()> {
        clock.lap(phase, &mut results.phase_s);
        results.run.load_at_end = run_info::load_average();
        outputs::write_checkpoint(results, self.out)
    }

    /// One scene: its camera and renderer, Table 1's cells, the studies,
    /// and its images (`{label}-ao.exr`, `{label}.png`); what results
    /// already hold (a resumed run) is not measured again.
    fn scene(&self, index: usize, results: &mut BenchResults, clock: &mut PhaseClock) -> Result<()> {
        let (plan, bar) = (self.plan, self.bar());
        let (spec, label) = (&plan.scenes[index], &plan.labels[index]);
        let base = plan.base_of(index);
        let stored = results.scenes.get(index);
        let cells_left: Vec<(usize, CellKey)> = self
            .cells
            .iter()
            .copied()
            .enumerate()
            .filter(|(j, _)| !self.is_done(results, StepId::Cell(index, *j)))
            .collect();
        let studies_left = plan.studies
            && plan.studied[index]
            && [StepId::Workgroups(index), StepId::Keys(index), StepId::Samples(index)]
                .into_iter()
                .any(|id| self.steps.contains(&id) && !self.is_done(results, id));
        let images = [format!("{label}-ao.exr"), format!("{label}.png")];
        let images_missing = images.iter().any(|f| !self.out.join(f).is_file());
        let auto_left = stored.is_none_or(|sc| {
            sc.probes.is_empty() || sc.rounds.is_empty() || sc.auto.as_ref().is_none_or(|a| a.paired.is_none())
        });
        if cells_left.is_empty() && !studies_left && !images_missing && !auto_left {
            return Ok(());
        }

        bar.set_message(format!("{label}: loading"));
        let (path, own) = split_scene_spec(spec)?;
        let scene = rayorder_scene::open(&path).with_context(|| format!("loading scene {path}"))?;
        // The scene's own `#` camera wins over --eye etc., both over the scene's camera.
        let camera = own.over(self.args.camera.over(scene.camera_or_framed()));
        camera.basis(base.width, base.height).context("invalid camera")?;
        if let Some(sc) = stored {
            if sc.camera != camera {
                bail!(
                    "--resume: {label} was measured with the camera {:?}, this run's is {camera:?}: \
                     resume with the camera flags it was started with",
                    sc.camera
                );
            }
        }
        bar.set_message(format!("{label}: building the renderer"));
        let started = Instant::now();
        let mut renderer = Backends::new(self.ctx, &scene, base.bvh)?;
        let renderer_build_ms = started.elapsed().as_secs_f64() * 1e3;
        clock.lap("scenes, renderers, images", &mut results.phase_s);

        // Every cell must give the AO image of those measured before it.
        let mut reference = stored
            .and_then(|sc| sc.cells.first())
            .map(|c| (c.ao_checksum.clone(), format!("{} ({}, {}), measured before", c.order, c.sort, c.bvh)));
        // The estimated cells' smaller frames give another image.
        let mut small_reference = None;
        let mut image: Option<Frame> = None;
        for (j, cell) in cells_left {
            self.progress.begin(self.step(StepId::Cell(index, j)));
            let (result, frame) = match plan.estimated(cell) {
                None => {
                    let (runs, warm_up) = (plan.runs, plan.warm_up_at);
                    table1::run_cell(&renderer, &camera, &base, cell, runs, warm_up, spec, &mut reference, bar)?
                }
                Some((width, height)) => {
                    let small = FrameSettings { width, height, ..base };
                    let (measured, frame) = table1::run_cell(
                        &renderer,
                        &camera,
                        &small,
                        cell,
                        plan.runs,
                        None,
                        spec,
                        &mut small_reference,
                        bar,
                    )?;
                    let radix = cell.with_radix();
                    let Some(radix) =
                        results.scenes.get(index).and_then(|sc| sc.cells.iter().find(|r| radix.matches(r)))
                    else {
                        bail!("{label}: {} is estimated from {}, which has not run", cell.describe(), radix.describe());
                    };
                    (estimate::estimate(&measured, radix, (width, height)), frame)
                }
            };
            if results.scenes.len() == index {
                results.scenes.push(SceneResult {
                    scene: spec.to_string(),
                    bvh: base.bvh.name().to_string(),
                    label: label.to_string(),
                    scramble: base.scramble,
                    triangles: frame.report.triangles,
                    radius: frame.report.radius,
                    renderer_build_ms,
                    camera,
                    ao_image: images[0].clone(),
                    png_image: images[1].clone(),
                    cells: Vec::new(),
                    workgroup_sweep: None,
                    lanes: self.lanes.clone(),
                    keys: Vec::new(),
                    samples: None,
                    probes: Vec::new(),
                    rounds: Vec::new(),
                    auto: None,
                });
            }
            let measured_here = result.estimate.is_none();
            results.scenes[index].cells.push(result);
            // Table 1's order of cells, whatever order a resumed run measured them in.
            results.scenes[index].cells.sort_by_key(|r| self.cells.iter().position(|c| c.matches(r)));
            if image.is_none() && measured_here {
                image = Some(frame);
            }
            self.save(results, clock, "table 1")?;
            self.cell_saved();
        }
        if image.is_none() && images_missing {
            // Interrupted between its last cell and its images.
            let settings = FrameSettings { order: Order::Static1d, ..base };
            image = Some(renderer.render(&camera, &settings)?);
        }
        if let Some(frame) = image {
            output::write_exr_y(&self.out.join(&images[0]), frame.width, frame.height, &frame.ao)?;
            output::write_png_rgb8(&self.out.join(&images[1]), frame.width, frame.height, &frame.rgb8())?;
            clock.lap("scenes, renderers, images", &mut results.phase_s);
        }
        self.scene_auto(index, &renderer, &camera, results, clock, &reference)?;
        if plan.studies && plan.studied[index] {
            self.scene_studies(index, &mut renderer, &scene, &camera, results, clock)?;
        }
        Ok(())
    }

    /// `--order auto` on one scene (extension E9): the probe of each
    /// layout, for the cost model, then Table 1's `auto` row with the
    /// model of the scenes measured so far, its image checked against
    /// `reference` (the scene's cells').
    fn scene_auto(
        &self,
        index: usize,
        renderer: &Backends<'_>,
        camera: &Camera,
        results: &mut BenchResults,
        clock: &mut PhaseClock,
        reference: &Option<(String, String)>,
    ) -> Result<()> {
        let (plan, bar) = (self.plan, self.bar());
        let (spec, label) = (&plan.scenes[index], &plan.labels[index]);
        let base = plan.base_of(index);
        let Some(sc) = results.scenes.get(index) else { return Ok(()) };
        if sc.probes.is_empty() {
            bar.set_message(format!("{label}: probing the orders for the cost model"));
            let lanes = self.lanes.first().copied().unwrap_or(8);
            let probes = auto_cell::probes(renderer, camera, &base, &plan.layouts, lanes)
                .with_context(|| format!("{spec}: the probe of --order auto"))?;
            results.scenes[index].probes = probes;
        }
        if results.scenes[index].rounds.is_empty() {
            bar.set_message(format!("{label}: Table 1's cells in interleaved rounds"));
            let sc = &results.scenes[index];
            let rounds = auto_cell::run_rounds(renderer, camera, &base, sc, plan.key_rounds, spec, reference)?;
            results.scenes[index].rounds = rounds;
            self.save(results, clock, "table 1")?;
        }
        // The model of the scenes measured so far, this one's cells included
        // (their rounds' medians where timed in them): the `auto` row's and
        // its interleaved check's.
        let model = auto_cell::resolved_model(results, index + 1);
        if results.scenes[index].auto.is_none() {
            bar.set_message(format!("{label}: auto"));
            let calibrated_on = results.scenes[..=index].iter().map(|sc| sc.label.clone()).collect();
            let (runs, warm_up) = (plan.runs, plan.warm_up_at);
            let auto =
                auto_cell::run_auto(renderer, camera, &base, &model, calibrated_on, runs, warm_up, spec, reference)?;
            results.scenes[index].auto = Some(auto);
            self.save(results, clock, "table 1")?;
        }
        let sc = &results.scenes[index];
        if sc.auto.as_ref().is_some_and(|a| a.paired.is_none()) {
            bar.set_message(format!("{label}: auto against the best fixed order, interleaved"));
            let rounds = plan.key_rounds;
            let paired = auto_cell::run_paired(renderer, camera, &base, &model, sc, rounds, spec, reference)?;
            if let Some(auto) = results.scenes[index].auto.as_mut() {
                auto.paired = paired;
            }
        }
        self.save(results, clock, "table 1")
    }

    /// Whether `results` hold step `id` already (a resumed run's).
    fn is_done(&self, results: &BenchResults, id: StepId) -> bool {
        let scene = |i: usize| results.scenes.get(i);
        match id {
            StepId::Cell(i, j) => {
                let Some(cell) = self.cells.get(j) else { return false };
                scene(i).is_some_and(|sc| sc.cells.iter().any(|r| cell.matches(r)))
            }
            StepId::Workgroups(i) => scene(i).is_some_and(|sc| sc.workgroup_sweep.is_some()),
            StepId::Keys(i) => scene(i).is_some_and(|sc| !sc.keys.is_empty()),
            StepId::Samples(i) => scene(i).is_some_and(|sc| sc.samples.is_some()),
            StepId::Effects => !results.effects.is_empty(),
        }
    }

    /// A cell was measured and saved: hangs there under [`HANG_AFTER_CELLS`].
    fn cell_saved(&self) {
        self.measured.set(self.measured.get() + 1);
        if self.hang_after == Some(self.measured.get()) {
            eprintln!("{HANG_AFTER_CELLS}: hanging after {} cells, as asked", self.measured.get());
            loop {
                std::thread::sleep(std::time::Duration::from_secs(3600));
            }
        }
    }

    /// Figure 3, key precision and samples on one scene, those its results
    /// do not hold yet; every key must reproduce the scene's AO checksum.
    fn scene_studies(
        &self,
        index: usize,
        renderer: &mut Backends<'_>,
        scene: &Scene,
        camera: &Camera,
        results: &mut BenchResults,
        clock: &mut PhaseClock,
    ) -> Result<()> {
        let (plan, bar) = (self.plan, self.bar());
        let (study, runs) = (plan.study_of(index), plan.study_runs);
        let base = &study;
        let spec = &plan.scenes[index];
        let sc = &results.scenes[index];
        // Table 1's image is the keys' where the study's frame is Table 1's.
        let same_frame = (base.width, base.height) == (plan.base.width, plan.base.height);
        let checksum = sc.cells.first().map(|c| c.ao_checksum.clone()).filter(|_| same_frame);
        if self.ctx.is_some() && sc.workgroup_sweep.is_none() {
            self.progress.begin(self.step(StepId::Workgroups(index)));
            let sweep = studies::workgroup_sweep(renderer, camera, base, runs, bar)
                .with_context(|| format!("{spec}: figure 3"))?;
            results.scenes[index].workgroup_sweep = sweep;
            self.save(results, clock, "figure 3")?;
        } else if self.ctx.is_none() {
            // No work groups on the CPU: the phase is there, and empty.
            clock.lap("figure 3", &mut results.phase_s);
        }
        if results.scenes[index].keys.is_empty() {
            self.progress.begin(self.step(StepId::Keys(index)));
            bar.set_message(format!("{}: CPU twin for the lockstep statistics", plan.labels[index]));
            let cpu = Renderer::with_layout(scene, base.bvh)?;
            let rounds = plan.key_rounds;
            let keys = studies::key_study(renderer, &cpu, camera, base, rounds, &self.lanes, checksum.as_deref(), bar)
                .with_context(|| format!("{spec}: key precision"))?;
            results.scenes[index].keys = keys;
            self.save(results, clock, "key precision")?;
        }
        if results.scenes[index].samples.is_none() {
            self.progress.begin(self.step(StepId::Samples(index)));
            let samples = studies::samples_study(renderer, camera, base, plan.samples_side, runs, bar)
                .with_context(|| format!("{spec}: samples"))?;
            results.scenes[index].samples = Some(samples);
            self.save(results, clock, "samples")?;
        }
        Ok(())
    }

    /// The effects study: once per bench, on built-in scenes.
    fn effects(&self, results: &mut BenchResults, clock: &mut PhaseClock) -> Result<()> {
        if self.is_done(results, StepId::Effects) {
            return Ok(());
        }
        self.progress.begin(self.step(StepId::Effects));
        self.bar().set_message("effects: building the renderers");
        let lit_scene = rayorder_scene::open(studies::EFFECTS_SCENE)?;
        let unlit_scene = rayorder_scene::open("builtin:corner")?;
        let bvh = self.plan.base.bvh;
        let (lit, unlit) = (Backends::new(self.ctx, &lit_scene, bvh)?, Backends::new(self.ctx, &unlit_scene, bvh)?);
        let (camera, unlit_camera) = (lit_scene.camera_or_framed(), unlit_scene.camera_or_framed());
        results.effects = studies::effects_study(
            &lit,
            &unlit,
            &camera,
            &unlit_camera,
            &self.plan.study,
            self.plan.study_runs,
            self.bar(),
        )
        .context("effects study")?;
        self.save(results, clock, "effects")
    }

    /// Every step the results do not hold yet.
    fn measure(&self, results: &mut BenchResults) -> Result<()> {
        // What a resumed run holds counts as done from the start, so that
        // the bar and its time left are of what is left.
        for (index, &id) in self.steps.iter().enumerate() {
            if self.is_done(results, id) {
                self.progress.skip(index);
            }
        }
        let mut clock = PhaseClock::start();
        for index in 0..self.plan.scenes.len() {
            self.scene(index, results, &mut clock)?;
        }
        if self.plan.studies {
            self.effects(results, &mut clock)?;
        }
        self.progress.finish();
        Ok(())
    }
}

/// The results a run starts from: those of `--resume`'s folder, checked
/// against this run, or none measured yet.
fn starting_results(
    previous: Option<BenchResults>,
    settings: BenchSettings,
    adapter: String,
    plan: &Plan,
    cells: &[CellKey],
    out: &Path,
) -> Result<BenchResults> {
    let version = env!("CARGO_PKG_VERSION");
    let Some(mut previous) = previous else {
        return Ok(BenchResults {
            version: version.to_string(),
            adapter,
            complete: false,
            run: run_info::at_start(),
            settings,
            definitions: results::definitions(),
            scenes: Vec::new(),
            phase_s: BTreeMap::new(),
            effects: Vec::new(),
            cost_model_adapter: String::new(),
        });
    };
    resume::check_setup(&previous, version, &settings, &adapter, out)?;
    resume::check_contents(&previous, &plan.scenes, &plan.labels, cells)?;
    if previous.complete {
        eprintln!("{}: the run is complete; writing its files again", out.display());
    } else {
        let cells: usize = previous.scenes.iter().map(|sc| sc.cells.len()).sum();
        eprintln!("{}: resuming after {cells} measured cells", out.display());
        previous.run.resumed_utc.push(run_info::now_utc());
    }
    Ok(previous)
}

pub fn run(args: BenchArgs) -> Result<()> {
    let plan = Plan::new(&args)?;
    let out = args.resume.clone().unwrap_or_else(|| args.out.clone());
    let settings = plan.settings(&args)?;
    // A folder that cannot be resumed is refused before anything opens.
    let previous = args.resume.as_deref().map(resume::load).transpose()?;
    // The folder and every file the run will write are checked before any
    // frame is measured, so that a bad --out fails at once, not after the
    // benchmark (issue 14 item 6).
    let flag = if args.resume.is_some() { "--resume" } else { "--out" };
    output::prepare_folder(&out).context(flag)?;
    let names = outputs::file_names(&plan.labels, plan.studies);
    for name in &names {
        output::check_writable(&out.join(name)).context(flag)?;
    }
    outputs::remove_stale_temporaries(&out, &names);
    let ctx = open_gpu(args.backend, args.limits)?;
    let adapter = ctx.as_ref().map_or_else(|| "cpu reference renderer".to_string(), |c| c.adapter_description());
    eprintln!("adapter: {adapter}");

    let cells = CellKey::all(&plan.layouts);
    let mut results = starting_results(previous, settings, adapter, &plan, &cells, &out)?;
    results.cost_model_adapter = match &ctx {
        Some(ctx) => rayorder_core::auto::adapter_identity("gpu", Some(&ctx.adapter_report())),
        None => rayorder_core::auto::adapter_identity("cpu", None),
    };
    if !results.complete {
        let max_workgroup = ctx.as_ref().map(|c| c.limits.max_compute_invocations_per_workgroup);
        let (steps, ids) = plan.steps(&cells, max_workgroup);
        let hang_after = std::env::var(HANG_AFTER_CELLS).ok().and_then(|v| v.parse().ok());
        // The folder's results.json says at once that a run is under way
        // there (and no longer holds another run's results).
        outputs::write_checkpoint(&results, &out)?;
        let bench = Bench {
            args: &args,
            plan: &plan,
            out: &out,
            ctx: ctx.as_ref(),
            cells,
            lanes: lockstep_lanes(ctx.as_ref()),
            steps: ids,
            progress: Progress::new(steps)?,
            measured: std::cell::Cell::new(0),
            hang_after,
        };
        bench.measure(&mut results).map_err(|e| {
            bench.progress.finish();
            e.context(format!(
                "the bench stopped; what it measured is in {0}/results.json, and \
                 `rayorder bench --resume {0}` with the same settings continues it",
                out.display()
            ))
        })?;
        results.complete = true;
        results.run.load_at_end = run_info::load_average();
    }
    let page = outputs::write_results(&results, &out, plan.studies)?;
    if args.open {
        html::open_page(&page);
    }
    Ok(())
}

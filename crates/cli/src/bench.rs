//! `rayorder bench`: the paper's Table 1 (render and reorder times of every
//! ray order and sort, per scene), its Figures 3, 4 and 6, and what accuracy
//! costs in time (key precision, samples per pixel), with every measured
//! number as JSON and CSV and the charts as PNG.
//!
//! Per scene the renderer is built once (one GPU context for all scenes),
//! then every cell — `static-1d`, `static-3d` (sort irrelevant: run once),
//! and `hash32`, `hash192`, `csd32` with radix and with bitonic sort — renders
//! one warm-up frame and `K` timed frames of the same settings; the tables
//! report medians of the `K` samples. The studies (`crate::studies`) follow
//! the same rule.

use anyhow::{bail, Context, Result};
use clap::Args;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rayorder_core::report::FrameReport;
use rayorder_core::settings::{FrameSettings, Order, SortAlgorithm};
use rayorder_gpu::{GpuContext, GpuRenderer};
use rayorder_render::{output, Frame, Renderer};
use serde::Serialize;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use crate::charts::{self, Bars, Lines};
use crate::studies::{self, EffectsRow, KeyRow, SamplesStudy, WorkgroupPoint};
use crate::{Backend, CameraArgs};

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
    /// 32 x 32 (explicit flags still win; about 35 s on lavapipe here).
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
    /// Output folder: table1.md, accuracy.md, results.json, results.csv (+ keys, samples,
    /// workgroups CSVs), the charts (fig3_workgroup, fig4_csd_phases, fig6_times, keys_times,
    /// keys_lanes, samples_error .png), `{scene}-ao.exr`, `{scene}.png`.
    #[arg(long, default_value = "bench-out")]
    out: PathBuf,
}

/// One benchmarked configuration: an order and, for the dynamic orders, a sort.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct CellKey {
    order: Order,
    /// `None` for the static orders, which sort nothing.
    sort: Option<SortAlgorithm>,
}

impl CellKey {
    fn all() -> Vec<CellKey> {
        let mut cells = Vec::new();
        for order in Order::ALL {
            if order.is_dynamic() {
                for sort in [SortAlgorithm::Radix, SortAlgorithm::Bitonic] {
                    cells.push(CellKey { order, sort: Some(sort) });
                }
            } else {
                cells.push(CellKey { order, sort: None });
            }
        }
        cells
    }

    fn sort_name(self) -> &'static str {
        self.sort.map_or("none", SortAlgorithm::name)
    }
}

/// Median and every sample of one quantity, in milliseconds.
#[derive(Clone, Debug, Serialize)]
pub(crate) struct Samples {
    /// The median of `samples`.
    pub(crate) median: f64,
    /// Every timed run.
    pub(crate) samples: Vec<f64>,
}

impl Samples {
    pub(crate) fn new(samples: Vec<f64>) -> Samples {
        Samples { median: median(&samples), samples }
    }
}

/// Everything measured for one scene, order and sort.
#[derive(Clone, Debug, Serialize)]
struct CellResult {
    order: String,
    /// `radix`, `bitonic`, or `none` for the static orders.
    sort: String,
    /// Render time: `trace_ms` (the `any_hit` pass) + `ao_accumulate` +
    /// `shade`. Like the paper's "render time" it excludes reordering;
    /// primary rays and hit compaction are excluded too (the same for every order).
    render_ms: Samples,
    /// AO ray traversal alone (`trace_ms`).
    trace_ms: Samples,
    /// `shade` + `ao_accumulate`.
    shade_ms: Samples,
    /// Reordering (`reorder_ms.total`: keys, sort or csd, gather).
    reorder_ms: Samples,
    /// The whole frame (`total_ms`).
    total_ms: Samples,
    /// Median of every pass the frames ran, by name.
    pass_median_ms: BTreeMap<String, f64>,
    ao_rays: u64,
    hit_pixels: u64,
    /// AO rays per second during the median trace time, in millions.
    mrays_per_s: f64,
    ao_checksum: String,
}

#[derive(Clone, Debug, Serialize)]
struct SceneResult {
    scene: String,
    /// File-name stem of the scene's images.
    label: String,
    triangles: u64,
    radius: f32,
    renderer_build_ms: f64,
    /// The camera every frame of the scene used.
    camera: rayorder_core::camera::Camera,
    ao_image: String,
    png_image: String,
    cells: Vec<CellResult>,
    /// Figure 3 (GPU backend; absent with `--table-only`).
    workgroup_sweep: Option<Vec<WorkgroupPoint>>,
    /// Subgroup widths of the lockstep statistics (the adapter's first).
    lanes: Vec<u32>,
    /// The key-precision study (empty with `--table-only`).
    keys: Vec<KeyRow>,
    /// The samples study (absent with `--table-only`).
    samples: Option<SamplesStudy>,
}

#[derive(Clone, Debug, Serialize)]
struct BenchSettings {
    width: u32,
    height: u32,
    spp: u32,
    scramble: bool,
    runs: u32,
    /// Timed runs of the studies (figure 3, key precision, samples,
    /// effects): `runs`, or 1 with `--quick` unless `--runs` is given.
    study_runs: u32,
    warm_up_runs: u32,
    backend: String,
    quick: bool,
}

#[derive(Clone, Debug, Serialize)]
struct BenchResults {
    adapter: String,
    settings: BenchSettings,
    /// What each time means.
    definitions: BTreeMap<&'static str, &'static str>,
    scenes: Vec<SceneResult>,
    /// Wall time of each phase of this bench run, seconds, summed over the
    /// scenes: where the run's own time went.
    phase_s: BTreeMap<&'static str, f64>,
    /// The effects study (lights, shadows, textures, `N = 0`): empty with
    /// `--table-only`.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    effects: Vec<EffectsRow>,
}

pub(crate) fn median(values: &[f64]) -> f64 {
    if values.is_empty() {
        return f64::NAN;
    }
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn pass_ms(report: &FrameReport, name: &str) -> f64 {
    report.passes.iter().filter(|p| p.name == name).map(|p| p.ms).sum()
}

/// The render time of a frame (see [`CellResult::render_ms`]).
fn render_ms(report: &FrameReport) -> f64 {
    report.trace_ms + shade_ms(report)
}

fn shade_ms(report: &FrameReport) -> f64 {
    pass_ms(report, "shade") + pass_ms(report, "ao_accumulate")
}

/// A camera given with one `--scene` (`PATH#eye=..;target=..;up=..;vfov=..`).
#[derive(Debug, Default, PartialEq)]
struct SceneCamera {
    eye: Option<glam::Vec3>,
    target: Option<glam::Vec3>,
    up: Option<glam::Vec3>,
    vfov: Option<f32>,
}

/// Splits a `--scene` value into the path and its own camera (see
/// [`BenchArgs`]). A `#` not followed by `key=value` pairs is part of the path.
fn split_scene_spec(spec: &str) -> Result<(String, SceneCamera)> {
    let Some((path, cam)) = spec.rsplit_once('#').filter(|(_, c)| c.contains('=')) else {
        return Ok((spec.to_string(), SceneCamera::default()));
    };
    let mut out = SceneCamera::default();
    for item in cam.split(';').map(str::trim).filter(|i| !i.is_empty()) {
        let (key, value) = item.split_once('=').with_context(|| format!("`{item}` in {spec}: expected key=value"))?;
        let vec = || crate::parse_vec3(value).map_err(|e| anyhow::anyhow!("{key} in {spec}: {e}"));
        match key.trim() {
            "eye" => out.eye = Some(vec()?),
            "target" => out.target = Some(vec()?),
            "up" => out.up = Some(vec()?),
            "vfov" => {
                let v: f32 =
                    value.trim().parse().with_context(|| format!("vfov in {spec}: `{value}` is not a number"))?;
                if !(v.is_finite() && v > 0.0 && v < 180.0) {
                    bail!("vfov in {spec}: {v} is outside (0, 180) degrees");
                }
                out.vfov = Some(v);
            }
            other => bail!("`{other}` in {spec}: the camera keys are eye, target, up, vfov"),
        }
    }
    Ok((path.to_string(), out))
}

/// A file-name stem for a scene: the built-in's name, or the file stem.
fn scene_label(spec: &str) -> String {
    let spec = split_scene_spec(spec).map_or_else(|_| spec.to_string(), |(path, _)| path);
    let spec = spec.as_str();
    let raw = spec
        .strip_prefix("builtin:")
        .map(str::to_string)
        .unwrap_or_else(|| Path::new(spec).file_stem().map_or(spec.to_string(), |s| s.to_string_lossy().into_owned()));
    let label: String =
        raw.chars().map(|c| if c.is_ascii_alphanumeric() || c == '-' || c == '_' { c } else { '_' }).collect();
    if label.is_empty() {
        "scene".to_string()
    } else {
        label
    }
}

/// The renderer of a bench run.
pub(crate) enum Backends<'a> {
    Gpu(Box<GpuRenderer>),
    Cpu(Renderer<'a>),
}

impl Backends<'_> {
    pub(crate) fn render(&self, camera: &rayorder_core::camera::Camera, settings: &FrameSettings) -> Result<Frame> {
        Ok(match self {
            Backends::Gpu(r) => r.render(camera, settings)?,
            Backends::Cpu(r) => r.render(camera, settings)?,
        })
    }
}

pub fn run(args: BenchArgs) -> Result<()> {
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
    let mut labels: Vec<String> = Vec::new();
    for spec in &scenes {
        let mut label = scene_label(spec);
        let base = label.clone();
        let mut i = 2;
        while labels.contains(&label) {
            label = format!("{base}-{i}");
            i += 1;
        }
        labels.push(label);
    }
    let base_settings = FrameSettings { width, height, spp, scramble: args.scramble, ..Default::default() };
    base_settings.validate()?;

    std::fs::create_dir_all(&args.out).with_context(|| format!("creating {}", args.out.display()))?;
    let ctx = match args.backend {
        Backend::Gpu => Some(GpuContext::new()?),
        Backend::Cpu => None,
    };
    let adapter = ctx.as_ref().map_or_else(|| "cpu reference renderer".to_string(), |c| c.adapter_description());
    eprintln!("adapter: {adapter}");

    let cells = CellKey::all();
    let studies = !args.table_only;
    let samples_side = if args.quick { SAMPLES_SIDE.1 } else { SAMPLES_SIDE.0 };
    // Lockstep widths: the adapter's subgroup first, then the model's.
    let mut lanes: Vec<u32> = ctx.as_ref().map(|c| c.info.subgroup_min_size).filter(|&l| l > 0).into_iter().collect();
    lanes.extend(studies::MODEL_LANES.iter().filter(|l| !lanes.contains(l)).collect::<Vec<_>>());
    let mut frames_per_scene = cells.len() as u64 * (runs as u64 + 1);
    if studies {
        frames_per_scene += studies::key_study_frames(study_runs) + studies::samples_study_frames(study_runs);
        if ctx.is_some() {
            frames_per_scene += studies::WORKGROUP_SIZES.len() as u64 * (study_runs as u64 + 1);
        }
    }
    let effects_frames = if studies { studies::effects_study_frames(study_runs) } else { 0 };
    let bar = ProgressBar::with_draw_target(
        Some(frames_per_scene * scenes.len() as u64 + effects_frames),
        ProgressDrawTarget::stderr(),
    );
    bar.set_style(
        ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {pos}/{len} frames  {msg}")
            .context("progress bar template")?
            .progress_chars("=> "),
    );

    let mut phase_s: BTreeMap<&'static str, f64> = BTreeMap::new();
    let mut clock = Instant::now();
    // Adds the time since the last call to `phase`.
    let mut lap = |phase: &'static str| {
        *phase_s.entry(phase).or_default() += clock.elapsed().as_secs_f64();
        clock = Instant::now();
    };
    let mut results = Vec::new();
    for (spec, label) in scenes.iter().zip(&labels) {
        bar.set_message(format!("{label}: loading"));
        let (path, own) = split_scene_spec(spec)?;
        let scene = rayorder_scene::open(&path).with_context(|| format!("loading scene {path}"))?;
        let framed = scene.camera_or_framed();
        let camera = rayorder_core::camera::Camera {
            eye: own.eye.or(args.camera.eye).unwrap_or(framed.eye),
            target: own.target.or(args.camera.target).unwrap_or(framed.target),
            up: own.up.or(args.camera.up).unwrap_or(framed.up),
            vfov_deg: own.vfov.or(args.camera.vfov).unwrap_or(framed.vfov_deg),
        };
        camera.basis(width, height).context("invalid camera")?;
        bar.set_message(format!("{label}: building the renderer"));
        let started = Instant::now();
        let mut renderer = match &ctx {
            Some(ctx) => Backends::Gpu(Box::new(GpuRenderer::new(ctx, &scene)?)),
            None => Backends::Cpu(Renderer::new(&scene)?),
        };
        let renderer_build_ms = started.elapsed().as_secs_f64() * 1e3;
        lap("scenes, renderers, images");

        let mut cell_results = Vec::new();
        let mut first_frame: Option<Frame> = None;
        let mut reference: Option<(String, String)> = None;
        for cell in &cells {
            bar.set_message(format!("{label}: {} ({})", cell.order, cell.sort_name()));
            let settings =
                FrameSettings { order: cell.order, sort: cell.sort.unwrap_or(SortAlgorithm::Radix), ..base_settings };
            let mut reports = Vec::new();
            for run in 0..=runs {
                let frame = renderer.render(&camera, &settings).with_context(|| {
                    format!("rendering {spec} with order {} and sort {}", cell.order, cell.sort_name())
                })?;
                bar.inc(1);
                let checksum = frame.report.ao_checksum.clone();
                let what = format!("{} ({}), run {run}", cell.order, cell.sort_name());
                match &reference {
                    None => reference = Some((checksum, what)),
                    Some((want, first)) if *want != checksum => {
                        bail!("{spec}: AO checksum {checksum} of {what} differs from {want} of {first}: every order must give the same AO image")
                    }
                    Some(_) => {}
                }
                if run > 0 {
                    reports.push(frame.report.clone());
                }
                if first_frame.is_none() {
                    first_frame = Some(frame);
                }
            }
            cell_results.push(summarize(*cell, &reports));
        }
        let frame = first_frame.context("no frame rendered")?;
        lap("table 1");
        let (mut workgroup_sweep, mut keys, mut samples) = (None, Vec::new(), None);
        if studies {
            workgroup_sweep = studies::workgroup_sweep(&mut renderer, &camera, &base_settings, study_runs, &bar)
                .with_context(|| format!("{spec}: figure 3"))?;
            lap("figure 3");
            bar.set_message(format!("{label}: CPU twin for the lockstep statistics"));
            let cpu = Renderer::new(&scene)?;
            let checksum = frame.report.ao_checksum.clone();
            keys = studies::key_study(&renderer, &cpu, &camera, &base_settings, study_runs, &lanes, &checksum, &bar)
                .with_context(|| format!("{spec}: key precision"))?;
            lap("key precision");
            samples = Some(
                studies::samples_study(&renderer, &camera, &base_settings, samples_side, study_runs, &bar)
                    .with_context(|| format!("{spec}: samples"))?,
            );
            lap("samples");
        }
        let ao_image = format!("{label}-ao.exr");
        let png_image = format!("{label}.png");
        output::write_exr_y(&args.out.join(&ao_image), frame.width, frame.height, &frame.ao)?;
        output::write_png_rgb8(&args.out.join(&png_image), frame.width, frame.height, &frame.rgb8())?;
        results.push(SceneResult {
            scene: spec.clone(),
            label: label.clone(),
            triangles: frame.report.triangles,
            radius: frame.report.radius,
            renderer_build_ms,
            camera,
            ao_image,
            png_image,
            cells: cell_results,
            workgroup_sweep,
            lanes: lanes.clone(),
            keys,
            samples,
        });
    }
    // The effects study: once per bench, on built-in scenes.
    let mut effects = Vec::new();
    if studies {
        bar.set_message("effects: building the renderers");
        let lit_scene = rayorder_scene::open(studies::EFFECTS_SCENE)?;
        let unlit_scene = rayorder_scene::open("builtin:corner")?;
        let (lit, unlit) = match &ctx {
            Some(ctx) => (
                Backends::Gpu(Box::new(GpuRenderer::new(ctx, &lit_scene)?)),
                Backends::Gpu(Box::new(GpuRenderer::new(ctx, &unlit_scene)?)),
            ),
            None => (Backends::Cpu(Renderer::new(&lit_scene)?), Backends::Cpu(Renderer::new(&unlit_scene)?)),
        };
        let (camera, unlit_camera) = (lit_scene.camera_or_framed(), unlit_scene.camera_or_framed());
        effects = studies::effects_study(&lit, &unlit, &camera, &unlit_camera, &base_settings, study_runs, &bar)
            .context("effects study")?;
        lap("effects");
    }
    bar.finish_and_clear();

    let definitions = BTreeMap::from([
        ("render_ms", "trace_ms (any_hit) + ao_accumulate + shade; excludes reordering, as the paper's render time"),
        ("trace_ms", "the any_hit pass: AO ray traversal"),
        ("shade_ms", "ao_accumulate + shade"),
        ("reorder_ms", "reorder_ms.total of the frame report: keys, sort or csd, gather"),
        ("total_ms", "the whole frame from primary rays to shading"),
        ("median", "median of the timed runs (one warm-up run before them is not counted)"),
    ]);
    let bench = BenchResults {
        adapter,
        settings: BenchSettings {
            width,
            height,
            spp,
            scramble: args.scramble,
            runs,
            study_runs,
            warm_up_runs: 1,
            backend: match args.backend {
                Backend::Gpu => "gpu".into(),
                Backend::Cpu => "cpu".into(),
            },
            quick: args.quick,
        },
        definitions,
        scenes: results,
        phase_s,
        effects,
    };
    let table = table1(&bench);
    let accuracy = accuracy_md(&bench) + &effects_md(&bench);
    output::write_bytes(&args.out.join("table1.md"), table.as_bytes())?;
    output::write_bytes(&args.out.join("results.json"), &serde_json::to_vec_pretty(&bench)?)?;
    output::write_bytes(&args.out.join("results.csv"), csv(&bench).as_bytes())?;
    if studies {
        output::write_bytes(&args.out.join("accuracy.md"), accuracy.as_bytes())?;
        output::write_bytes(&args.out.join("keys.csv"), keys_csv(&bench).as_bytes())?;
        output::write_bytes(&args.out.join("samples.csv"), samples_csv(&bench).as_bytes())?;
        output::write_bytes(&args.out.join("workgroups.csv"), workgroups_csv(&bench).as_bytes())?;
        output::write_bytes(&args.out.join("effects.csv"), effects_csv(&bench).as_bytes())?;
        output::write_bytes(&args.out.join("effects.md"), effects_md(&bench).as_bytes())?;
    }
    let written = write_charts(&bench, &args.out)?;
    output::write_bytes(&args.out.join("summary.md"), summary_md(&bench).as_bytes())?;
    print!("{table}");
    if studies {
        print!("\n{accuracy}");
    }
    eprintln!(
        "wrote table1.md, results.json, results.csv{}, the charts ({}) and the scene images to {}",
        if studies {
            ", accuracy.md, keys.csv, samples.csv, workgroups.csv, effects.md, effects.csv, summary.md"
        } else {
            ", summary.md"
        },
        written.join(", "),
        args.out.display()
    );
    Ok(())
}

/// The median of a pass over a cell's runs (0 when it did not run).
fn cell_pass(c: &CellResult, name: &str) -> f64 {
    c.pass_median_ms.get(name).copied().unwrap_or(0.0)
}

/// Writes every chart the results have data for; returns their file names.
fn write_charts(bench: &BenchResults, out: &Path) -> Result<Vec<String>> {
    let mut written = Vec::new();
    let scenes = &bench.scenes;
    let labels: Vec<String> = scenes.iter().map(|s| s.label.clone()).collect();
    let st = &bench.settings;
    let size = format!("{}x{}, {} spp", st.width, st.height, st.spp);

    // Figure 6: render and reorder time per order and scene.
    let orders =
        [("static-1d", "none"), ("static-3d", "none"), ("hash32", "radix"), ("hash192", "radix"), ("csd32", "radix")];
    let values = scenes
        .iter()
        .map(|sc| {
            orders
                .iter()
                .map(|(o, so)| {
                    cell(sc, o, so).map_or(vec![f64::NAN; 2], |c| vec![c.render_ms.median, c.reorder_ms.median])
                })
                .collect()
        })
        .collect();
    let title = format!("Figure 6: render (solid) + reorder (light) per order, radix ({size})");
    charts::bars(
        &out.join("fig6_times.png"),
        &Bars {
            title: &title,
            y_desc: "milliseconds",
            groups: labels.clone(),
            bars: orders.iter().map(|(o, _)| o.to_string()).collect(),
            segments: vec!["render".into(), "reorder".into()],
            values,
            color_by_bar: true,
        },
    )?;
    written.push("fig6_times.png".to_string());

    // Figure 4: share of compress, sort and decompress in csd time.
    let sorts = ["radix", "bitonic"];
    let values = scenes
        .iter()
        .map(|sc| {
            sorts
                .iter()
                .map(|so| {
                    let Some(c) = cell(sc, "csd32", so) else { return vec![f64::NAN; 3] };
                    let parts = [
                        cell_pass(c, "csd_compress"),
                        cell_pass(c, &format!("csd_sort_{so}")),
                        cell_pass(c, "csd_decompress"),
                    ];
                    let total: f64 = parts.iter().sum();
                    parts.iter().map(|p| if total > 0.0 { 100.0 * p / total } else { f64::NAN }).collect()
                })
                .collect()
        })
        .collect();
    let title = format!("Figure 4: csd32 time shares, left bar radix, right bitonic ({size})");
    charts::bars(
        &out.join("fig4_csd_phases.png"),
        &Bars {
            title: &title,
            y_desc: "percent of csd time",
            groups: labels.clone(),
            bars: sorts.iter().map(|s| s.to_string()).collect(),
            segments: vec!["compress".into(), "sort".into(), "decompress".into()],
            values,
            color_by_bar: false,
        },
    )?;
    written.push("fig4_csd_phases.png".to_string());

    // Figure 3: trace time against work-group size.
    let series: Vec<(String, Vec<(f64, f64)>)> = scenes
        .iter()
        .filter_map(|sc| {
            let points = sc.workgroup_sweep.as_ref()?;
            Some((sc.label.clone(), points.iter().map(|p| (p.workgroup_size as f64, p.trace_ms.median)).collect()))
        })
        .collect();
    if !series.is_empty() {
        let title = format!("Figure 3: static-1d trace time against work-group size ({size})");
        charts::lines(
            &out.join("fig3_workgroup.png"),
            &Lines {
                title: &title,
                x_desc: "threads per work group",
                y_desc: "trace ms",
                log_x: true,
                log_y: false,
                series,
            },
        )?;
        written.push("fig3_workgroup.png".to_string());
    }

    // Key precision: reorder + trace per key, and lockstep lane share.
    if scenes.iter().any(|sc| !sc.keys.is_empty()) {
        let names: Vec<String> = scenes
            .iter()
            .find(|sc| !sc.keys.is_empty())
            .map(|sc| sc.keys.iter().map(key_label).collect())
            .unwrap_or_default();
        let values = scenes
            .iter()
            .map(|sc| sc.keys.iter().map(|k| vec![k.trace_ms.median, k.reorder_ms.median]).collect())
            .collect();
        let title = format!("Key precision: trace (solid) + reorder (light), radix ({size})");
        charts::bars(
            &out.join("keys_times.png"),
            &Bars {
                title: &title,
                y_desc: "milliseconds",
                groups: labels.clone(),
                bars: names.clone(),
                segments: vec!["trace".into(), "reorder".into()],
                values,
                color_by_bar: true,
            },
        )?;
        written.push("keys_times.png".to_string());
        let lanes = scenes.first().and_then(|sc| sc.lanes.first().copied()).unwrap_or(8);
        let values = scenes
            .iter()
            .map(|sc| {
                sc.keys
                    .iter()
                    .map(|k| vec![k.lockstep.first().map_or(f64::NAN, |l| 100.0 * l.active_lane_share)])
                    .collect()
            })
            .collect();
        let title = format!("Active lanes per lockstep step, {lanes}-wide subgroups ({size})");
        charts::bars(
            &out.join("keys_lanes.png"),
            &Bars {
                title: &title,
                y_desc: "percent of lanes active",
                groups: labels.clone(),
                bars: names,
                segments: vec!["active".into()],
                values,
                color_by_bar: true,
            },
        )?;
        written.push("keys_lanes.png".to_string());
    }

    // Samples against error, and error against time.
    let with_samples: Vec<(&SceneResult, &SamplesStudy)> =
        scenes.iter().filter_map(|sc| sc.samples.as_ref().map(|s| (sc, s))).collect();
    if let Some((_, first)) = with_samples.first() {
        let by_spp = with_samples
            .iter()
            .map(|(sc, s)| (sc.label.clone(), s.points.iter().map(|p| (p.spp as f64, p.rmse)).collect()))
            .collect();
        let by_time = with_samples
            .iter()
            .map(|(sc, s)| (sc.label.clone(), s.points.iter().map(|p| (p.total_ms.median, p.rmse)).collect()))
            .collect();
        let left_title = format!("RMSE to {} spp ({}x{}, scrambled)", first.reference_spp, first.width, first.height);
        charts::lines_pair(
            &out.join("samples_error.png"),
            &Lines {
                title: &left_title,
                x_desc: "samples per pixel",
                y_desc: "RMSE of AO",
                log_x: true,
                log_y: true,
                series: by_spp,
            },
            &Lines {
                title: "RMSE against frame time",
                x_desc: "frame ms",
                y_desc: "RMSE of AO",
                log_x: true,
                log_y: true,
                series: by_time,
            },
        )?;
        written.push("samples_error.png".to_string());
    }
    Ok(written)
}

/// What the results show, in a few sentences computed from the medians
/// (the README's Results section quotes them): the best render-only and
/// reorder + render speedups against `static-1d`, and what the keys do to
/// lockstep coherence.
fn summary_md(bench: &BenchResults) -> String {
    let mut s = String::new();
    let mut best_render: Option<(f64, String, String)> = None;
    let mut best_both: Option<(f64, String, String)> = None;
    let mut worst_both: Option<(f64, String, String)> = None;
    for sc in &bench.scenes {
        let Some(base) = cell(sc, "static-1d", "none") else { continue };
        for c in sc.cells.iter().filter(|c| c.order != "static-1d") {
            let r = base.render_ms.median / c.render_ms.median;
            let b = (base.render_ms.median + base.reorder_ms.median) / (c.render_ms.median + c.reorder_ms.median);
            let what = if c.sort == "none" { c.order.clone() } else { format!("{} ({})", c.order, c.sort) };
            if r.is_finite() && best_render.as_ref().is_none_or(|x| r > x.0) {
                best_render = Some((r, what.clone(), sc.label.clone()));
            }
            if b.is_finite() && best_both.as_ref().is_none_or(|x| b > x.0) {
                best_both = Some((b, what.clone(), sc.label.clone()));
            }
            if b.is_finite() && worst_both.as_ref().is_none_or(|x| b < x.0) {
                worst_both = Some((b, what, sc.label.clone()));
            }
        }
    }
    if let (Some(r), Some(b), Some(w)) = (best_render, best_both, worst_both) {
        let _ = write!(
            s,
            "Against `static-1d`, the best render-only speedup is {:.2}x ({} on {}); counting the reordering \
             as a user pays it, the best is {:.2}x ({} on {}) and the worst {:.2}x ({} on {}), so on this adapter \
             a reorder pays only where its sort costs less than the trace time it saves.",
            r.0, r.1, r.2, b.0, b.1, b.2, w.0, w.1, w.2
        );
    }
    let mut lanes_line = Vec::new();
    let mut finer_gain = Vec::new();
    for sc in &bench.scenes {
        let share = |key: &str, order: &str| {
            sc.keys
                .iter()
                .find(|k| k.key == key && k.order == order)
                .and_then(|k| k.lockstep.first())
                .map(|l| (100.0 * l.active_lane_share, l.lanes))
        };
        if let (Some(a), Some(b), Some(c)) =
            (share("none", "static-1d"), share("24+8", "hash32"), share("192", "hash192"))
        {
            lanes_line.push(format!(
                "{}: {:.0}% of {}-wide lanes active in static-1d order, {:.0}% with the 24+8 key, {:.0}% with the 192-bit key",
                sc.label, a.0, a.1, b.0, c.0
            ));
            finer_gain.push(c.0 - b.0);
        }
    }
    if !lanes_line.is_empty() {
        let gain = finer_gain.iter().sum::<f64>() / finer_gain.len() as f64;
        let verdict = if gain < 2.0 {
            format!("the 192-bit key adds sort time for {gain:+.1} points of active lanes on average")
        } else {
            format!("the 192-bit key buys {gain:+.1} points of active lanes on average at its higher sort time")
        };
        let _ = write!(s, " Sorting by key raises lockstep coherence ({}); {verdict}.", lanes_line.join("; "));
    }
    s.push('\n');
    s
}

/// A key row's name in charts and tables: the order for the static rows,
/// the key otherwise.
fn key_label(k: &KeyRow) -> String {
    if k.key == "none" {
        k.order.clone()
    } else {
        format!("key {}", k.key)
    }
}

/// The accuracy tables as Markdown: key precision and samples, per scene.
fn accuracy_md(bench: &BenchResults) -> String {
    let mut s = String::new();
    let st = &bench.settings;
    for sc in &bench.scenes {
        if !sc.keys.is_empty() {
            let _ = writeln!(
                s,
                "**Key precision, {}** ({} x {}, {} spp{}, radix sort, {}; lockstep model: subgroups of {} lanes)\n",
                sc.label,
                st.width,
                st.height,
                st.spp,
                if st.scramble { ", scrambled" } else { "" },
                timed_runs(st.study_runs),
                sc.lanes.iter().map(|l| l.to_string()).collect::<Vec<_>>().join(" / ")
            );
            let lane_cols: String =
                sc.lanes.iter().map(|l| format!(" active lanes ({l}) | steps/ray ({l}) |")).collect();
            let _ = writeln!(s, "| key | order | reorder | trace | reorder + trace | frame | nodes/ray |{lane_cols}");
            let _ = writeln!(s, "|---|---|---:|---:|---:|---:|---:|{}", "---:|---:|".repeat(sc.lanes.len()));
            for k in &sc.keys {
                let lanes: String = k
                    .lockstep
                    .iter()
                    .map(|l| format!(" {:.1}% | {:.1} |", 100.0 * l.active_lane_share, l.lockstep_nodes_per_ray))
                    .collect();
                let _ = writeln!(
                    s,
                    "| {} | {} | {} | {} | {} | {} | {:.1} |{lanes}",
                    k.key,
                    k.order,
                    fmt_ms(k.reorder_ms.median),
                    fmt_ms(k.trace_ms.median),
                    fmt_ms(k.reorder_plus_trace_ms),
                    fmt_ms(k.total_ms.median),
                    k.lockstep.first().map_or(f64::NAN, |l| l.nodes_per_ray),
                );
            }
            s.push('\n');
        }
        if let Some(sm) = &sc.samples {
            let _ = writeln!(
                s,
                "**Samples against error, {}** ({} x {}, scrambled, {}; RMSE over all pixels to a {}-spp reference that took {}; {})\n",
                sc.label,
                sm.width,
                sm.height,
                sm.order,
                sm.reference_spp,
                fmt_ms(sm.reference_total_ms),
                timed_runs(st.study_runs)
            );
            let _ = writeln!(s, "| spp | RMSE | frame | trace | AO rays |");
            let _ = writeln!(s, "|---:|---:|---:|---:|---:|");
            for p in &sm.points {
                let _ = writeln!(
                    s,
                    "| {} | {:.5} | {} | {} | {} |",
                    p.spp,
                    p.rmse,
                    fmt_ms(p.total_ms.median),
                    fmt_ms(p.trace_ms.median),
                    p.ao_rays
                );
            }
            s.push('\n');
        }
    }
    s
}

/// `median of K runs`, or `one timed run` (the studies under `--quick`).
fn timed_runs(runs: u32) -> String {
    if runs == 1 {
        "one timed run".to_string()
    } else {
        format!("median of {runs} runs")
    }
}

/// The effects study as a Markdown table (part of accuracy.md and stdout).
fn effects_md(bench: &BenchResults) -> String {
    let mut s = String::new();
    if bench.effects.is_empty() {
        return s;
    }
    let st = &bench.settings;
    let _ = writeln!(
        s,
        "**Effects: a frame costs what its scene calls for** (built-in lit-room: 2 lights, textured; {} x {}, {} spp unless N = 0; {}; AO = ao_ray_gen + AO reorder + any_hit + ao_accumulate, shadows = every shadow_* pass)\n",
        st.width,
        st.height,
        st.spp,
        timed_runs(st.study_runs)
    );
    let _ = writeln!(s, "| frame | passes run | AO | shadows | of which shadow reorder | texture fetch | frame | shadow rays | texels | skipped |");
    let _ = writeln!(s, "|---|---:|---:|---:|---:|---:|---:|---:|---:|---|");
    // A phase that did not run shows as "none", not as a time.
    let time = |ms: f64| if ms == 0.0 { "none".to_string() } else { fmt_ms(ms) };
    for e in &bench.effects {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            e.frame,
            e.passes_run,
            time(e.ao_ms.median),
            time(e.shadow_ms.median),
            time(e.shadow_reorder_ms.median),
            time(e.texture_ms.median),
            fmt_ms(e.total_ms.median),
            e.shadow_rays_cast,
            e.texel_fetches,
            e.skipped.join(", ")
        );
    }
    s.push('\n');
    s
}

fn effects_csv(bench: &BenchResults) -> String {
    let mut s = String::from(
        "frame,scene,spp,order,textures,passes_run,ao_ms,shadow_ms,shadow_reorder_ms,texture_ms,total_ms,shadow_rays_cast,texel_fetches,skipped\n",
    );
    for e in &bench.effects {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{:.4},{:.4},{:.4},{:.4},{:.4},{},{},{}",
            csv_field(&e.frame),
            e.scene,
            e.spp,
            e.order,
            e.textures,
            e.passes_run,
            e.ao_ms.median,
            e.shadow_ms.median,
            e.shadow_reorder_ms.median,
            e.texture_ms.median,
            e.total_ms.median,
            e.shadow_rays_cast,
            e.texel_fetches,
            csv_field(&e.skipped.join(" "))
        );
    }
    s
}

fn keys_csv(bench: &BenchResults) -> String {
    let mut s = String::from(
        "scene,key,order,bits,reorder_ms,trace_ms,reorder_plus_trace_ms,total_ms,lanes,nodes_per_ray,active_lane_share,lockstep_nodes_per_ray\n",
    );
    for sc in &bench.scenes {
        for k in &sc.keys {
            for l in &k.lockstep {
                let _ = writeln!(
                    s,
                    "{},{},{},{},{},{},{},{},{},{},{},{}",
                    csv_field(&sc.scene),
                    k.key,
                    k.order,
                    k.bits,
                    k.reorder_ms.median,
                    k.trace_ms.median,
                    k.reorder_plus_trace_ms,
                    k.total_ms.median,
                    l.lanes,
                    l.nodes_per_ray,
                    l.active_lane_share,
                    l.lockstep_nodes_per_ray
                );
            }
        }
    }
    s
}

fn samples_csv(bench: &BenchResults) -> String {
    let mut s = String::from("scene,width,height,spp,rmse,total_ms,trace_ms,ao_rays,reference_spp\n");
    for sc in &bench.scenes {
        if let Some(sm) = &sc.samples {
            for p in &sm.points {
                let _ = writeln!(
                    s,
                    "{},{},{},{},{},{},{},{},{}",
                    csv_field(&sc.scene),
                    sm.width,
                    sm.height,
                    p.spp,
                    p.rmse,
                    p.total_ms.median,
                    p.trace_ms.median,
                    p.ao_rays,
                    sm.reference_spp
                );
            }
        }
    }
    s
}

fn workgroups_csv(bench: &BenchResults) -> String {
    let mut s = String::from("scene,workgroup_size,trace_ms,mrays_per_s\n");
    for sc in &bench.scenes {
        for p in sc.workgroup_sweep.iter().flatten() {
            let _ =
                writeln!(s, "{},{},{},{}", csv_field(&sc.scene), p.workgroup_size, p.trace_ms.median, p.mrays_per_s);
        }
    }
    s
}

fn summarize(cell: CellKey, reports: &[FrameReport]) -> CellResult {
    let collect = |f: &dyn Fn(&FrameReport) -> f64| Samples::new(reports.iter().map(f).collect());
    let mut names: Vec<String> = Vec::new();
    for r in reports {
        for p in &r.passes {
            if !names.contains(&p.name) {
                names.push(p.name.clone());
            }
        }
    }
    let pass_median_ms = names
        .into_iter()
        .map(|n| {
            let m = median(&reports.iter().map(|r| pass_ms(r, &n)).collect::<Vec<_>>());
            (n, m)
        })
        .collect();
    let trace = collect(&|r| r.trace_ms);
    let first = &reports[0];
    let mrays_per_s = if trace.median > 0.0 { first.ao_rays as f64 / (trace.median * 1e3) } else { 0.0 };
    CellResult {
        order: cell.order.name().to_string(),
        sort: cell.sort_name().to_string(),
        render_ms: collect(&render_ms),
        shade_ms: collect(&shade_ms),
        reorder_ms: collect(&|r| r.reorder_ms.total),
        total_ms: collect(&|r| r.total_ms),
        trace_ms: trace,
        pass_median_ms,
        ao_rays: first.ao_rays,
        hit_pixels: first.hit_pixels,
        mrays_per_s,
        ao_checksum: first.ao_checksum.clone(),
    }
}

fn cell<'a>(scene: &'a SceneResult, order: &str, sort: &str) -> Option<&'a CellResult> {
    scene.cells.iter().find(|c| c.order == order && c.sort == sort)
}

fn fmt_ms(ms: f64) -> String {
    if !ms.is_finite() {
        "n/a".into()
    } else if ms >= 100.0 {
        format!("{ms:.0} ms")
    } else if ms >= 10.0 {
        format!("{ms:.1} ms")
    } else if ms >= 1.0 {
        format!("{ms:.2} ms")
    } else {
        format!("{ms:.3} ms")
    }
}

fn fmt_speedup(base: f64, other: f64) -> String {
    if other > 0.0 && base.is_finite() && other.is_finite() {
        format!("{:.2}x", base / other)
    } else {
        "n/a".into()
    }
}

/// The paper's Table 1 as Markdown: render times, reorder times, and
/// speedups against `static-1d` (render only, as the paper reports, and
/// reorder + render). Dynamic orders' render times are those of the radix
/// cells (both sorts give the same permutation).
fn table1(bench: &BenchResults) -> String {
    let scenes = &bench.scenes;
    let mut s = String::new();
    s.push_str("| |");
    for sc in scenes {
        let _ = write!(s, " {} ({:.2} KTriangles) |", sc.label, sc.triangles as f64 / 1e3);
    }
    s.push_str("\n|---|");
    for _ in scenes {
        s.push_str("---:|");
    }
    s.push('\n');
    let mut row = |label: &str, value: &dyn Fn(&SceneResult) -> String| {
        let _ = write!(s, "| {label} |");
        for sc in scenes {
            let _ = write!(s, " {} |", value(sc));
        }
        s.push('\n');
    };
    let get = |sc: &SceneResult, order: &str, sort: &str, f: fn(&CellResult) -> f64| {
        cell(sc, order, sort).map_or(f64::NAN, f)
    };
    let render = |c: &CellResult| c.render_ms.median;
    let reorder = |c: &CellResult| c.reorder_ms.median;
    let both = |c: &CellResult| c.render_ms.median + c.reorder_ms.median;

    row("**render time**", &|_| String::new());
    let renders = [
        ("static-1d", "none", "static 1D (static-1d)"),
        ("static-3d", "none", "static 3D (static-3d)"),
        ("hash32", "radix", "dynamic 32-bit (hash32)"),
        ("hash192", "radix", "dynamic 192-bit (hash192)"),
        ("csd32", "radix", "c.s.d. 32-bit (csd32)"),
    ];
    for (order, sort, label) in renders {
        row(label, &|sc| fmt_ms(get(sc, order, sort, render)));
    }
    row("**reorder time**", &|_| String::new());
    for (order, label) in [("hash192", "sort 192-bit"), ("hash32", "sort 32-bit"), ("csd32", "c.s.d. 32-bit")] {
        for sort in ["bitonic", "radix"] {
            row(&format!("{label}, {sort}"), &|sc| fmt_ms(get(sc, order, sort, reorder)));
        }
    }
    row("**speedup vs static-1d, render only**", &|_| String::new());
    for (order, sort, _) in &renders[1..] {
        row(&format!("render: {order}"), &|sc| {
            fmt_speedup(get(sc, "static-1d", "none", render), get(sc, order, sort, render))
        });
    }
    row("**speedup vs static-1d, reorder + render**", &|_| String::new());
    let mut combos = vec![("static-3d", "none")];
    for order in ["hash32", "hash192", "csd32"] {
        combos.push((order, "radix"));
        combos.push((order, "bitonic"));
    }
    for (order, sort) in combos {
        let label = if sort == "none" {
            format!("reorder + render: {order}")
        } else {
            format!("reorder + render: {order} ({sort})")
        };
        row(&label, &|sc| fmt_speedup(get(sc, "static-1d", "none", both), get(sc, order, sort, both)));
    }
    let st = &bench.settings;
    let _ = write!(
        s,
        "\nTable 1. Median of {} timed runs (after 1 warm-up run), {} x {} pixels, {} spp{}, backend {} on {}. \
         Render time = trace (any_hit) + ao_accumulate + shade, without reordering; \
         reorder time = keys + sort or c.s.d. + gather.\n",
        st.runs,
        st.width,
        st.height,
        st.spp,
        if st.scramble { ", scrambled" } else { "" },
        st.backend,
        bench.adapter
    );
    s
}

fn csv(bench: &BenchResults) -> String {
    let mut s = String::from(
        "scene,order,sort,render_ms,trace_ms,shade_ms,reorder_ms,total_ms,ao_rays,hit_pixels,mrays_per_s,ao_checksum\n",
    );
    for sc in &bench.scenes {
        for c in &sc.cells {
            let _ = writeln!(
                s,
                "{},{},{},{},{},{},{},{},{},{},{},{}",
                csv_field(&sc.scene),
                c.order,
                c.sort,
                c.render_ms.median,
                c.trace_ms.median,
                c.shade_ms.median,
                c.reorder_ms.median,
                c.total_ms.median,
                c.ao_rays,
                c.hit_pixels,
                c.mrays_per_s,
                c.ao_checksum
            );
        }
    }
    s
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn median_of_odd_and_even_counts() {
        assert_eq!(super::median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(super::median(&[4.0, 1.0, 2.0, 3.0]), 2.5);
    }

    #[test]
    fn scene_specs_carry_their_own_camera() {
        use super::{split_scene_spec, SceneCamera};
        let (path, cam) = split_scene_spec("a/sibenik.obj#eye=-17,-11,0;target=0,-8,0;vfov=60").unwrap();
        assert_eq!(path, "a/sibenik.obj");
        assert_eq!(cam.eye, Some(glam::Vec3::new(-17.0, -11.0, 0.0)));
        assert_eq!(cam.target, Some(glam::Vec3::new(0.0, -8.0, 0.0)));
        assert_eq!((cam.up, cam.vfov), (None, Some(60.0)));
        assert_eq!(split_scene_spec("builtin:city").unwrap(), ("builtin:city".to_string(), SceneCamera::default()));
        assert_eq!(split_scene_spec("odd#name.obj").unwrap().0, "odd#name.obj");
        for bad in ["x.obj#eye=1,2", "x.obj#fov=3", "x.obj#vfov=200", "x.obj#eye=a,b,c"] {
            assert!(split_scene_spec(bad).is_err(), "{bad}");
        }
        assert_eq!(super::scene_label("a/sibenik.obj#vfov=60"), "sibenik");
    }

    #[test]
    fn scene_labels_are_file_safe() {
        assert_eq!(super::scene_label("builtin:city"), "city");
        assert_eq!(super::scene_label("/a/b/my scene.obj"), "my_scene");
    }
}

//! `rayorder bench`: the paper's Table 1 (render and reorder times of every
//! ray order and sort, per scene), with every measured number as JSON and CSV.
//!
//! Per scene the renderer is built once (one GPU context for all scenes),
//! then every cell — `static-1d`, `static-3d` (sort irrelevant: run once),
//! and `hash32`, `hash192`, `csd32` with radix and with bitonic sort — renders
//! one warm-up frame and `K` timed frames of the same settings; the tables
//! report medians of the `K` samples.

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

use crate::Backend;

/// The scenes of the paper's Table 1 (stand-ins of Serpentine City, Fairy Forest, Armadillo).
const DEFAULT_SCENES: [&str; 3] = ["builtin:city", "builtin:forest", "builtin:armadillo"];
/// `--quick`: image side, samples per pixel and timed runs.
const QUICK: (u32, u32, u32) = (192, 4, 3);

#[derive(Args, Debug)]
pub struct BenchArgs {
    /// Scene file or `builtin:NAME`; repeatable (default: builtin:city, builtin:forest, builtin:armadillo).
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
    /// A small benchmark: 192 x 192, 4 spp, 3 runs (explicit flags still win).
    #[arg(long)]
    quick: bool,
    /// Where the frames run.
    #[arg(long, value_enum, default_value = "gpu")]
    backend: Backend,
    /// Output folder: table1.md, results.json, results.csv, `{scene}-ao.exr`, `{scene}.png`.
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
struct Samples {
    median: f64,
    samples: Vec<f64>,
}

impl Samples {
    fn new(samples: Vec<f64>) -> Samples {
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
    ao_image: String,
    png_image: String,
    cells: Vec<CellResult>,
}

#[derive(Clone, Debug, Serialize)]
struct BenchSettings {
    width: u32,
    height: u32,
    spp: u32,
    scramble: bool,
    runs: u32,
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
}

fn median(values: &[f64]) -> f64 {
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

/// A file-name stem for a scene: the built-in's name, or the file stem.
fn scene_label(spec: &str) -> String {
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

enum Backends<'a> {
    Gpu(Box<GpuRenderer>),
    Cpu(Renderer<'a>),
}

impl Backends<'_> {
    fn render(&self, camera: &rayorder_core::camera::Camera, settings: &FrameSettings) -> Result<Frame> {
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
    let frames_per_scene = cells.len() as u64 * (runs as u64 + 1);
    let bar = ProgressBar::with_draw_target(Some(frames_per_scene * scenes.len() as u64), ProgressDrawTarget::stderr());
    bar.set_style(
        ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {pos}/{len} frames  {msg}")
            .context("progress bar template")?
            .progress_chars("=> "),
    );

    let mut results = Vec::new();
    for (spec, label) in scenes.iter().zip(&labels) {
        bar.set_message(format!("{label}: loading"));
        let scene = rayorder_scene::open(spec).with_context(|| format!("loading scene {spec}"))?;
        let camera = scene.camera_or_framed();
        camera.basis(width, height).context("invalid camera")?;
        bar.set_message(format!("{label}: building the renderer"));
        let started = Instant::now();
        let renderer = match &ctx {
            Some(ctx) => Backends::Gpu(Box::new(GpuRenderer::new(ctx, &scene)?)),
            None => Backends::Cpu(Renderer::new(&scene)?),
        };
        let renderer_build_ms = started.elapsed().as_secs_f64() * 1e3;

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
            ao_image,
            png_image,
            cells: cell_results,
        });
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
            warm_up_runs: 1,
            backend: match args.backend {
                Backend::Gpu => "gpu".into(),
                Backend::Cpu => "cpu".into(),
            },
            quick: args.quick,
        },
        definitions,
        scenes: results,
    };
    let table = table1(&bench);
    output::write_bytes(&args.out.join("table1.md"), table.as_bytes())?;
    output::write_bytes(&args.out.join("results.json"), &serde_json::to_vec_pretty(&bench)?)?;
    output::write_bytes(&args.out.join("results.csv"), csv(&bench).as_bytes())?;
    print!("{table}");
    eprintln!("wrote table1.md, results.json, results.csv and the scene images to {}", args.out.display());
    Ok(())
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
    fn scene_labels_are_file_safe() {
        assert_eq!(super::scene_label("builtin:city"), "city");
        assert_eq!(super::scene_label("/a/b/my scene.obj"), "my_scene");
    }
}

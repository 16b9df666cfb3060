//! `rayorder`: render ambient occlusion with reordered rays, list and
//! export the built-in scenes.

use anyhow::{bail, Context, Result};
use clap::{Args, Parser, Subcommand};
use rayorder_core::light::Light;
use rayorder_core::settings::{BvhLayout, FrameSettings, Intersector, Order, OriginGrid, SortAlgorithm, SortKey};
use rayorder_gpu::{GpuError, GpuRenderer};
use rayorder_render::output::{self, OutputTarget};
use rayorder_render::Renderer;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

mod args;
mod bench;
mod charts;
mod parse;

use args::{open_gpu, Backend, CameraArgs, Limits};
use parse::{parse_bytes, parse_light, parse_order, parse_tile_rect, parse_tile_size, OrderChoice};
use rayorder_core::auto::{self, ResolvedModel};
use rayorder_core::schedule::engine::TileProgress;
use rayorder_core::schedule::tiles::{plan_tiles, TilePlan};
use rayorder_core::tile::{TileRect, TileSize};
use std::io::IsTerminal;

/// Ray-cast ambient occlusion with ray reordering (Costa, Pereira, Jorge).
#[derive(Parser, Debug)]
#[command(name = "rayorder", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// Exit status of a failed run: bad input, settings or files (and a frame
/// refused before it started, e.g. larger than the device).
const EXIT_ERROR: u8 = 1;
/// Exit status when the GPU failed during the frame: device lost, out of
/// memory, hung past the timeout, or a readback that could not complete.
/// No output file is written then.
const EXIT_DEVICE_FAULT: u8 = 3;

const RENDER_AFTER_HELP: &str = "Exit status: 0 success; 1 bad input, settings or output (including a frame \
refused before it started because it needs more than the device has: the message gives the bytes); 2 bad \
command line; 3 the GPU failed during the frame (device lost, out of memory, no progress within \
RAYORDER_GPU_TIMEOUT_S seconds, default 600), and no output file was written.

Environment: RAYORDER_GPU_MEMORY_MB sets the device memory a frame may use (default: the host's available \
memory on a CPU adapter such as lavapipe, else unknown); RAYORDER_GPU_TIMEOUT_S the wait before a GPU is called \
hung; RAYORDER_FAULT=device-lost loses the device before the frame (to test the exit status).";

#[derive(Subcommand, Debug)]
enum Command {
    /// Render one frame: AO as a one-channel EXR, shaded image as PNG, a JSON report.
    #[command(after_help = RENDER_AFTER_HELP)]
    Render(RenderArgs),
    /// List the built-in scenes, or export one as OBJ.
    Scenes(ScenesArgs),
    /// Benchmark every ray order and sort: the paper's Table 1 and figures, key precision and
    /// samples against time, with JSON, CSV and PNG results.
    Bench(bench::BenchArgs),
    /// Compare two AO images (one-channel EXRs) pixel by pixel: how many
    /// differ, and whether each differs by exactly 1/N (a float tie, spec 5a).
    CompareAo(CompareArgs),
    /// Assemble the AO EXRs of `render --tile-rect ... --out-ao` into the
    /// frame's AO EXR (each tile where its data window says), checking
    /// that they cover the frame exactly once.
    MergeTiles(MergeArgs),
}

#[derive(Args, Debug)]
struct RenderArgs {
    /// Scene file (.obj, .ply, .gltf, .glb) or `builtin:NAME` (see `rayorder scenes`).
    #[arg(long, default_value = "builtin:city")]
    scene: String,
    /// Image width in pixels.
    #[arg(long, default_value_t = 1024)]
    width: u32,
    /// Image height in pixels.
    #[arg(long, default_value_t = 1024)]
    height: u32,
    /// AO samples per hit pixel.
    #[arg(long, default_value_t = 16)]
    spp: u32,
    /// AO radius (default: 0.1 x the scene's bounding-box diagonal).
    #[arg(long, allow_hyphen_values = true)]
    radius: Option<f32>,
    #[command(flatten)]
    camera: CameraArgs,
    /// Cranley-Patterson rotation of the Halton points per pixel.
    #[arg(long)]
    scramble: bool,
    /// Ray order: static-1d, static-3d, hash32, hash192, csd32, tile-sort (extension E8), coherent-gen
    /// (tile-sort's order made with the rays, in one pass), or auto (extension E9: the order a probe of
    /// the frame and the cost model predict cheapest, reorder + trace; the report's `auto` says why).
    #[arg(long, default_value = "static-1d", value_parser = parse_order)]
    order: OrderChoice,
    /// The cost model of `--order auto`: the `cost_model.json` that `rayorder bench` writes, made on
    /// this adapter. Default: RAYORDER_COST_MODEL, else the built-in model. A file that is missing,
    /// unreadable, malformed or made on another adapter gives a warning and the built-in model.
    #[arg(long)]
    cost_model: Option<PathBuf>,
    /// Sort of the dynamic orders: radix or bitonic.
    #[arg(long, default_value = "radix")]
    sort: SortAlgorithm,
    /// Ray/triangle test of both trace passes: watertight (Woop, Benthin
    /// and Wald 2013; no ray slips between triangles sharing an edge) or mt
    /// (Möller-Trumbore, the paper's). See docs/ROBUSTNESS.md.
    #[arg(long, default_value = "watertight")]
    intersector: Intersector,
    /// Key of hash32 and csd32: the spec's `24+8` (origin + direction bits), another 32-bit
    /// split `O+D` (O a multiple of 3, D even, at most 8 bits per angle), `64` (hash32 only), or
    /// a key family (docs/spec-extensions.md E7): origin-32, origin-64, octant-32, octahedral-32,
    /// origin-dir-32, origin-dir-64, two-point-32, two-point-64, or the BVH-leaf keys (E11:
    /// the primary hit's leaf in the traced layout over the direction) leaf-32, leaf-64 (the -64
    /// forms hash32 only).
    #[arg(long, default_value = "24+8")]
    key: SortKey,
    /// Where the key's origin cells lie (docs/spec-extensions.md E10): box (even over the AO ray
    /// origins' box, the spec's) or quantile (at each axis's quantiles of the frame's origins, from
    /// an origin_histogram pass). Keys with an origin part only; the image is the same.
    #[arg(long, default_value = "box")]
    origin_grid: OriginGrid,
    /// BVH layout both trace passes traverse: cwbvh (compressed wide BVH,
    /// eight children per 80-byte node) or bvh2 (binary, 64-byte nodes).
    /// Both give the same image; they differ in speed and memory.
    #[arg(long, default_value = "cwbvh")]
    bvh: BvhLayout,
    /// Where the frame runs.
    #[arg(long, value_enum, default_value = "gpu")]
    backend: Backend,
    /// Device limits to request: adapter (its own) or webgpu (the WebGPU
    /// defaults, as a browser gives). Default: RAYORDER_LIMITS, else adapter.
    #[arg(long, value_enum)]
    limits: Option<Limits>,
    /// Write the AO term as a one-channel (Y) float EXR (`-`: standard output).
    #[arg(long)]
    out_ao: Option<PathBuf>,
    /// Write the shaded image as an 8-bit sRGB PNG (`-`: standard output).
    #[arg(long)]
    out_png: Option<PathBuf>,
    /// Write the run report as JSON (`-`: standard output, which then holds
    /// the JSON alone: every other message goes to stderr).
    #[arg(long)]
    report: Option<PathBuf>,
    /// Add a light (repeatable; added to the scene's own glTF lights):
    /// `directional:DX,DY,DZ[:INTENSITY[:R,G,B]]` (the direction the light travels, intensity in lux),
    /// `point:X,Y,Z[:INTENSITY[:R,G,B[:RANGE]]]` (candela),
    /// `spot:X,Y,Z:DX,DY,DZ[:INTENSITY[:R,G,B[:INNER,OUTER]]]` (cone angles in degrees, default 0,45).
    /// Intensity defaults to 1, colour to white (glTF KHR_lights_punctual defaults).
    #[arg(long = "light", value_parser = parse_light, allow_hyphen_values = true)]
    lights: Vec<Light>,
    /// Sample base-colour textures (glTF baseColorTexture, MTL map_Kd); off by default (spec section 5).
    #[arg(long)]
    textures: bool,
    /// Read OBJ material libraries and textures that resolve (symlinks
    /// followed) outside the scene file's folder; by default they are not
    /// read, with a warning, and the default material is used.
    #[arg(long)]
    allow_outside_paths: bool,
    /// Report the order the trace consumed as `order_digest` and
    /// `shadow_order_digest` (FNV-1a 64 of the traced slots; the GPU reads
    /// its permutation back for it).
    #[arg(long)]
    order_digest: bool,
    /// Print the frame's pass plan (what runs and what is skipped, and why) on standard output and exit
    /// without rendering (no output file is written; the output paths are still checked).
    #[arg(long)]
    plan: bool,
    /// Tile size `WxH`: the frame is rendered tile by tile, each through
    /// every stage (default: the whole frame when it fits one storage
    /// binding and the memory budget, else tiles chosen to fit).
    #[arg(long, value_parser = parse_tile_size, allow_hyphen_values = true)]
    tile: Option<TileSize>,
    /// The memory one tile's frame buffers may use at their peak, worst
    /// case: bytes, or with K, M, G (powers of 1024), e.g. 512M. Default 1G.
    #[arg(long, value_parser = parse_bytes, allow_hyphen_values = true)]
    memory_budget: Option<u64>,
    /// Render only the rectangle `X,Y,W,H` of the frame (one job of a
    /// distributed render): the outputs are its size, `--out-ao` an EXR
    /// whose data window is the rectangle; `rayorder merge-tiles` joins them.
    #[arg(long, value_parser = parse_tile_rect, allow_hyphen_values = true)]
    tile_rect: Option<TileRect>,
    /// No per-tile progress on stderr (it is shown only when stderr is a
    /// terminal and the frame has more than one tile).
    #[arg(long)]
    quiet: bool,
}

#[derive(Args, Debug)]
struct MergeArgs {
    /// The tile EXRs (channel Y, each with its data window in one frame).
    #[arg(required = true)]
    tiles: Vec<PathBuf>,
    /// The merged AO EXR (`-`: standard output; the summary line then goes to stderr).
    #[arg(long)]
    out: PathBuf,
}

#[derive(Args, Debug)]
struct CompareArgs {
    /// First AO image (EXR, channel Y).
    a: PathBuf,
    /// Second AO image.
    b: PathBuf,
    /// Samples per pixel both were rendered with (to check differences of 1/N).
    #[arg(long)]
    spp: u32,
}

#[derive(Args, Debug)]
struct ScenesArgs {
    /// Export the built-in NAME as an OBJ file with normals: `--export NAME FILE.obj`.
    #[arg(long, num_args = 2, value_names = ["NAME", "FILE"])]
    export: Option<Vec<String>>,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Render(args) => render(args),
        Command::Scenes(args) => scenes(args),
        Command::Bench(args) => bench::run(args),
        Command::CompareAo(args) => compare_ao(args),
        Command::MergeTiles(args) => merge_tiles(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            let device_fault = e.chain().any(|c| c.downcast_ref::<GpuError>().is_some_and(GpuError::is_device_fault));
            ExitCode::from(if device_fault { EXIT_DEVICE_FAULT } else { EXIT_ERROR })
        }
    }
}

/// Checks every output a command will write, before any work (loading,
/// rendering), so that a path that cannot be written fails the run at once
/// with a message naming the flag and the path: each must be writable
/// ([`output::check_writable`]), at most one may be standard output, and
/// no two may be the same regular file (the second would replace the
/// first). Returns each output's target, in order.
fn check_outputs(outputs: &[(&str, Option<&Path>)]) -> Result<Vec<Option<OutputTarget>>> {
    let mut targets: Vec<Option<OutputTarget>> = Vec::new();
    for (i, &(flag, path)) in outputs.iter().enumerate() {
        let Some(path) = path else {
            targets.push(None);
            continue;
        };
        let target = output::check_writable(path).with_context(|| flag.to_string())?;
        let earlier = targets.iter().position(|t| {
            t.as_ref().is_some_and(|t| {
                matches!((t, &target), (OutputTarget::Stdout, OutputTarget::Stdout))
                    || matches!((t, &target), (OutputTarget::Regular { final_path: a }, OutputTarget::Regular { final_path: b }) if a == b)
            })
        });
        if let Some(j) = earlier {
            let what = match &target {
                OutputTarget::Regular { final_path } => final_path.display().to_string(),
                _ => "standard output".to_string(),
            };
            bail!("{} and {} both write {what}", outputs[j].0, outputs[i].0);
        }
        targets.push(Some(target));
    }
    Ok(targets)
}

fn render(args: RenderArgs) -> Result<()> {
    check_outputs(&[
        ("--out-ao", args.out_ao.as_deref()),
        ("--out-png", args.out_png.as_deref()),
        ("--report", args.report.as_deref()),
    ])?;
    let options = rayorder_scene::LoadOptions { allow_outside_paths: args.allow_outside_paths };
    let mut scene =
        rayorder_scene::open_with(&args.scene, &options).with_context(|| format!("loading scene {}", args.scene))?;
    scene.lights.extend(args.lights.iter().copied());
    // What the loader skipped or changed (e.g. glTF line primitives); the
    // report lists the same under `warnings`.
    for w in &scene.report.warnings {
        eprintln!("warning: {}: {w}", args.scene);
    }
    let camera = args.camera.over(scene.camera_or_framed());
    let settings = FrameSettings {
        width: args.width,
        height: args.height,
        spp: args.spp,
        radius: args.radius,
        scramble: args.scramble,
        // `auto` renders the chosen order; the probe needs a fixed one.
        order: match args.order {
            OrderChoice::Fixed(order) => order,
            OrderChoice::Auto => Order::Static1d,
        },
        sort: args.sort,
        intersector: args.intersector,
        key: args.key,
        origin_grid: args.origin_grid,
        bvh: args.bvh,
        textures: args.textures,
        order_digest: args.order_digest,
        tile: args.tile,
        memory_budget: args.memory_budget,
        region: args.tile_rect,
        ..Default::default()
    };
    settings.validate()?;
    camera.basis(args.width, args.height).context("invalid camera")?;
    // The tiles, planned before any work, as the renderer will plan them:
    // a tile that cannot fit is refused here (extension E6).
    let ctx = open_gpu(args.backend, args.limits)?;
    let limits = match &ctx {
        Some(ctx) => rayorder_gpu::tile_limits(ctx),
        None => rayorder_render::tile_limits(),
    };
    let tiles = plan_tiles(&settings, rayorder_scene::records::scene_info(&scene), &limits)?;
    let auto_model = (args.order == OrderChoice::Auto).then(|| {
        let model = auto_cost_model(args.cost_model.as_deref(), ctx.as_ref().filter(|_| args.backend == Backend::Gpu));
        if let Some(w) = &model.warning {
            eprintln!("warning: {w}");
        }
        model
    });
    if args.plan {
        let mut settings = settings;
        if let Some(model) = &auto_model {
            // The plan of the order `auto` chooses (the probe runs on the host, as in a frame).
            let (_, choice) =
                Renderer::with_layout(&scene, settings.bvh)?.choose_order(&camera, &settings, &model.model)?;
            println!("auto: {} ({}; cost model {})", choice.order, choice.reason, model.source);
            settings.order = choice.order;
        }
        let plan = rayorder_render::plan(&scene, &settings)?;
        println!(
            "{}: {} lights, {} textured materials, textures {}, order {}, {} spp, bvh {}, backend {:?}",
            scene.name,
            scene.lights.len(),
            scene.textured_materials(),
            if args.textures { "on" } else { "off" },
            settings.order,
            settings.spp,
            settings.bvh,
            args.backend
        );
        print!("{}", plan.to_text());
        println!("tiles: {}", describe_tiles(&tiles));
        return Ok(());
    }
    // The renderer plans again with what its scene leaves of the device's
    // memory: the report's `tiling` is what ran.
    eprintln!("tiles: {}", describe_tiles(&tiles));
    let bar = tile_progress_bar(&tiles, args.quiet);
    let on_tile = |p: TileProgress| {
        if let Some(bar) = &bar {
            bar.set_length(p.total as u64);
            bar.set_position(p.done as u64);
            bar.set_message(format!("tile {} done, {} AO rays so far", p.tile, p.ao_rays));
        }
    };
    let progress: Option<&dyn Fn(TileProgress)> = bar.as_ref().map(|_| &on_tile as &dyn Fn(TileProgress));
    let frame = match (args.backend, ctx) {
        (Backend::Cpu, _) | (Backend::Gpu, None) => {
            let renderer = Renderer::with_layout(&scene, settings.bvh)?;
            match &auto_model {
                Some(model) => renderer.render_auto(&camera, &settings, model)?,
                None => renderer.render_with_progress(&camera, &settings, progress)?,
            }
        }
        (Backend::Gpu, Some(ctx)) => {
            eprintln!("adapter: {}", ctx.adapter_description());
            eprintln!("limits: {}", args::describe_limits(&ctx));
            let renderer = GpuRenderer::with_layout(&ctx, &scene, settings.bvh)?;
            if std::env::var("RAYORDER_FAULT").is_ok_and(|f| f == "device-lost") {
                // Fault injection for the exit-status test: what a driver
                // reset between frames looks like to the renderer.
                ctx.device.destroy();
            }
            match &auto_model {
                Some(model) => renderer.render_auto(&camera, &settings, model)?,
                None => renderer.render_with_progress(&camera, &settings, progress)?,
            }
        }
    };
    if let Some(bar) = &bar {
        bar.finish_and_clear();
    }
    let r = &frame.report;
    // The origin grid is named only where it is not the spec's.
    let grid = if r.origin_grid == "quantile" { ", quantile origin grid" } else { "" };
    eprintln!(
        "{}: {} triangles, {}x{} x {} spp, order {} ({}{grid}), intersector {}, {} hit pixels, {} AO rays",
        r.scene, r.triangles, r.width, r.height, r.spp, r.order, r.sort, r.intersector, r.hit_pixels, r.ao_rays
    );
    eprintln!(
        "bvh {}: {} nodes, {} bytes (nodes + triangles), built in {:.1} ms",
        r.bvh, r.bvh_nodes, r.bvh_bytes, r.bvh_build_ms
    );
    eprintln!(
        "reorder {:.1} ms, trace {:.1} ms ({:.2} AO Mrays/s), frame {:.1} ms; AO mean {:.4}, checksum {}",
        r.reorder_ms.total, r.trace_ms, r.ao_mrays_per_s, r.total_ms, r.ao_mean, r.ao_checksum
    );
    if let Some(a) = &r.auto {
        eprintln!(
            "auto: chose {} ({}); predicted {:.1} ms, measured {:.1} ms (reorder + trace); probe {:.1} ms on {} slots",
            a.chosen, a.reason, a.predicted_ms, a.measured_ms, a.probe.ms, a.probe.slots
        );
    }
    if r.lights > 0 || r.textures {
        eprintln!(
            "{} lights: {} shadow rays ({} cast); textures {}: {} texels fetched",
            r.lights,
            r.shadow_rays,
            r.shadow_rays_cast,
            if r.textures { "on" } else { "off" },
            r.texel_fetches
        );
    }
    if let Some(path) = &args.out_ao {
        output::write_exr_y_tile(path, (settings.width, settings.height), frame.region, &frame.ao)?;
    }
    if let Some(path) = &args.out_png {
        output::write_png_rgb8(path, frame.width, frame.height, &frame.rgb8())?;
    }
    if let Some(path) = &args.report {
        let json = serde_json::to_vec_pretty(&frame.report)?;
        output::write_bytes(path, &json)?;
    }
    Ok(())
}

/// The cost model of `--order auto` for a frame on `ctx`'s adapter (the
/// CPU backend without one): the file of `--cost-model`, else of
/// RAYORDER_COST_MODEL, else none (the built-in model). A file that cannot
/// be used gives the built-in model and a warning (`resolve`).
fn auto_cost_model(path: Option<&Path>, ctx: Option<&rayorder_gpu::GpuContext>) -> ResolvedModel {
    let from_env = std::env::var_os("RAYORDER_COST_MODEL").map(PathBuf::from);
    let path = path.map(Path::to_path_buf).or(from_env);
    let (backend, adapter) = match ctx {
        Some(ctx) => ("gpu", auto::adapter_identity("gpu", Some(&ctx.adapter_report()))),
        None => ("cpu", auto::adapter_identity("cpu", None)),
    };
    let shown = path.as_ref().map(|p| p.display().to_string());
    let file = path
        .as_ref()
        .zip(shown.as_deref())
        .map(|(p, shown)| (shown, std::fs::read_to_string(p).map_err(|e| e.to_string())));
    auto::resolve(file, backend, &adapter)
}

/// The tile plan in one line.
fn describe_tiles(tiles: &TilePlan) -> String {
    format!(
        "{} of {} over {} ({}; memory budget {} bytes)",
        tiles.tiles.len(),
        tiles.tile,
        tiles.region,
        tiles.reason,
        tiles.budget
    )
}

/// A per-tile progress bar on stderr, when it is a terminal, the frame has
/// more than one tile and `--quiet` is not given.
fn tile_progress_bar(tiles: &TilePlan, quiet: bool) -> Option<indicatif::ProgressBar> {
    if quiet || tiles.tiles.len() < 2 || !std::io::stderr().is_terminal() {
        return None;
    }
    let bar = indicatif::ProgressBar::with_draw_target(
        Some(tiles.tiles.len() as u64),
        indicatif::ProgressDrawTarget::stderr(),
    );
    let style =
        indicatif::ProgressStyle::with_template("{elapsed_precise} [{bar:30}] {pos}/{len} tiles, eta {eta} {msg}")
            .map(|s| s.progress_chars("=> "));
    if let Ok(style) = style {
        bar.set_style(style);
    }
    Some(bar)
}

fn merge_tiles(args: MergeArgs) -> Result<()> {
    let to_stdout = check_outputs(&[("--out", Some(&args.out))])?.first() == Some(&Some(OutputTarget::Stdout));
    let mut frame: Option<(u32, u32)> = None;
    let mut ao: Vec<f32> = Vec::new();
    let mut covered: Vec<bool> = Vec::new();
    for path in &args.tiles {
        let tile = output::read_exr_y_tile(path)?;
        let (w, h) = *frame.get_or_insert(tile.frame);
        if tile.frame != (w, h) {
            bail!("{}: its frame is {}x{}, the first tile's {w}x{h}", path.display(), tile.frame.0, tile.frame.1);
        }
        if ao.is_empty() {
            ao = vec![0.0; w as usize * h as usize];
            covered = vec![false; w as usize * h as usize];
        }
        // The rectangle's rows of the coverage map (it lies inside the
        // frame: `read_exr_y_tile` checks it).
        let (x, width, stride) = (tile.rect.x as usize, tile.rect.width as usize, w as usize);
        let rows = tile.rect.y as usize..(tile.rect.y + tile.rect.height) as usize;
        if rows.clone().any(|y| covered[y * stride + x..][..width].contains(&true)) {
            bail!("{}: its tile {} overlaps a tile given before", path.display(), tile.rect);
        }
        for y in rows {
            covered[y * stride + x..][..width].fill(true);
        }
        tile.rect.copy_into(&tile.values, &TileRect::whole(w, h), &mut ao);
    }
    let Some((w, h)) = frame else { bail!("no tiles given") };
    let missing = covered.iter().filter(|c| !**c).count();
    if missing > 0 {
        let first = covered.iter().position(|c| !*c).unwrap_or(0) as u32;
        bail!(
            "the tiles leave {missing} of the frame's {} pixels uncovered (the first at ({}, {}))",
            covered.len(),
            first % w,
            first / w
        );
    }
    output::write_exr_y(&args.out, w, h, &ao)?;
    let summary = format!(
        "merged {} tiles into {}x{}: {}; ao checksum {}",
        args.tiles.len(),
        w,
        h,
        args.out.display(),
        rayorder_core::report::ao_checksum(&ao)
    );
    // Standard output holds the EXR alone when it is the output.
    if to_stdout {
        eprintln!("{summary}");
    } else {
        println!("{summary}");
    }
    Ok(())
}

fn compare_ao(args: CompareArgs) -> Result<()> {
    let (wa, ha, a) = output::read_exr_y(&args.a)?;
    let (wb, hb, b) = output::read_exr_y(&args.b)?;
    if (wa, ha) != (wb, hb) {
        bail!("sizes differ: {wa}x{ha} against {wb}x{hb}");
    }
    let step = if args.spp == 0 { 0.0 } else { 1.0 / args.spp as f32 };
    let differing: Vec<f32> = a.iter().zip(&b).filter(|(x, y)| x != y).map(|(x, y)| (x - y).abs()).collect();
    let ties = differing.iter().filter(|d| (**d - step).abs() < 1e-6).count();
    for (p, (x, y)) in a.iter().zip(&b).enumerate().filter(|(_, (x, y))| x != y).take(20) {
        eprintln!("  pixel ({}, {}): {x} against {y}", p as u32 % wa, p as u32 / wa);
    }
    let share = differing.len() as f64 / a.len().max(1) as f64;
    println!(
        "{} of {} pixels differ ({:.4}%); {} of them by exactly 1/N; largest difference {}",
        differing.len(),
        a.len(),
        share * 100.0,
        ties,
        differing.iter().copied().fold(0.0f32, f32::max)
    );
    if ties != differing.len() || share > 0.001 {
        bail!("the images differ by more than float ties (at most 0.1% of pixels, each by 1/N)");
    }
    Ok(())
}

fn scenes(args: ScenesArgs) -> Result<()> {
    if let Some(export) = args.export {
        let [name, file] = export.as_slice() else { bail!("--export takes NAME FILE") };
        check_outputs(&[("--export", Some(Path::new(file)))])?;
        let scene = rayorder_scene::builtin::build(name)?;
        let mut bytes = Vec::new();
        rayorder_scene::export::write_obj(&scene, &mut bytes)?;
        output::write_bytes(&PathBuf::from(file), &bytes)?;
        eprintln!("wrote {} ({} triangles)", file, scene.triangles.len());
        return Ok(());
    }
    println!("{:<11} {:>9}  {:<58}  description", "name", "triangles", "camera: eye -> target, vfov");
    for info in rayorder_scene::builtin::list() {
        let scene = rayorder_scene::builtin::build(info.name)?;
        let c = info.camera;
        let camera = format!(
            "({:.2},{:.2},{:.2}) -> ({:.2},{:.2},{:.2}), {:.0} deg",
            c.eye.x, c.eye.y, c.eye.z, c.target.x, c.target.y, c.target.z, c.vfov_deg
        );
        println!("{:<11} {:>9}  {:<58}  {}", info.name, scene.triangles.len(), camera, info.description);
    }
    Ok(())
}

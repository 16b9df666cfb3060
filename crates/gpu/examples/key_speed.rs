//! Sort keys and origin grids against `static-1d`, on the GPU renderer, in
//! one run: per scene and key, the reorder, trace and reorder + trace
//! times (medians of `--reps` frames after a warm-up, the configurations
//! alternating frame by frame), and the lockstep share of active lanes of
//! the traced order (the CPU twin's traversal of the same ordered rays, 8
//! lanes: lavapipe's width). By default it measures the quantile origin
//! grid (extension E10, issue 13 item 3) against the box grid, each key on
//! both; `--keys` measures other `hash32` keys (e.g. the BVH-leaf keys of
//! E11) on the box grid, beside the spec's key.
//!
//! ```text
//! cargo run --release -p rayorder-gpu --example key_speed -- \
//!     [WIDTH HEIGHT SPP] [--scene SPEC]... [--reps N] [--unscrambled] [--keys K,K,..]
//! ```
//!
//! Defaults: 1024 x 1024 x 16, scrambled, 3 reps, on `builtin:city` and
//! `builtin:forest` (a `--scene` is anything `rayorder_scene::open` takes,
//! framed by its own or the default camera). `static-1d` is the baseline
//! row; every frame must give its AO checksum. The `vs box` column is a
//! quantile row against its key's box row, `vs 24+8` a `--keys` row
//! against the spec key's.

use rayorder_core::key_zoo::KeyFamily;
use rayorder_core::report::FrameReport;
use rayorder_core::settings::{FrameSettings, Order, OriginGrid, SortKey};
use rayorder_gpu::{GpuContext, GpuRenderer};
use rayorder_render::Renderer;

/// The keyed orders compared, each on both grids.
const KEYED: [(Order, SortKey); 4] = [
    (Order::Hash32, SortKey::SPEC),
    (Order::Hash32, SortKey::Split32 { origin_bits: 10, dir_bits: 1 }),
    (Order::Hash32, SortKey::Family { family: KeyFamily::TwoPoint, wide: false }),
    (Order::Hash192, SortKey::SPEC),
];

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    if v.is_empty() {
        f64::NAN
    } else {
        v[v.len() / 2]
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (mut scenes, mut nums, mut reps, mut scramble) = (Vec::new(), Vec::new(), 3usize, true);
    let mut keys: Option<Vec<SortKey>> = None;
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--scene" => scenes.push(it.next().ok_or("--scene needs a value")?.clone()),
            "--reps" => reps = it.next().ok_or("--reps needs a value")?.parse()?,
            "--unscrambled" => scramble = false,
            "--keys" => {
                let list = it.next().ok_or("--keys needs a value")?;
                keys = Some(
                    list.split(',')
                        .map(|k| k.parse::<SortKey>().map_err(|e| e.to_string()))
                        .collect::<Result<_, _>>()?,
                );
            }
            _ => nums.push(a.parse::<u32>()?),
        }
    }
    let (width, height, spp) = match nums[..] {
        [] => (1024, 1024, 16),
        [w, h, s] => (w, h, s),
        _ => return Err("give WIDTH HEIGHT SPP or nothing".into()),
    };
    if scenes.is_empty() {
        scenes = vec!["builtin:city".into(), "builtin:forest".into()];
    }
    let ctx = GpuContext::new()?;
    println!("adapter: {}", ctx.adapter_report().name);
    println!("{width} x {height} x {spp}, scrambled {scramble}, medians of {reps}");
    let versus = if keys.is_some() { "vs 24+8" } else { "vs box" };
    println!("| scene | order | key | grid | reorder ms | trace ms | reorder + trace ms | {versus} | vs static-1d | active lanes (8) |");
    println!("| --- | --- | --- | --- | ---: | ---: | ---: | ---: | ---: | ---: |");
    for spec in &scenes {
        let scene = rayorder_scene::open(spec)?;
        let camera = scene.camera_or_framed();
        let gpu = GpuRenderer::new(&ctx, &scene)?;
        let cpu = Renderer::new(&scene)?;
        let base = FrameSettings { width, height, spp, scramble, ..Default::default() };
        let mut configs = vec![(Order::Static1d, SortKey::SPEC, OriginGrid::Box)];
        match &keys {
            // The spec's key first: the other rows' reference.
            Some(keys) => configs.extend(
                std::iter::once(SortKey::SPEC)
                    .chain(keys.iter().copied().filter(|&k| k != SortKey::SPEC))
                    .map(|k| (Order::Hash32, k, OriginGrid::Box)),
            ),
            None => {
                for (order, key) in KEYED {
                    configs.extend(OriginGrid::ALL.map(|g| (order, key, g)));
                }
            }
        }
        let settings: Vec<FrameSettings> = configs
            .iter()
            .map(|&(order, key, origin_grid)| FrameSettings { order, key, origin_grid, ..base })
            .collect();
        // A warm-up of each (the first dispatch of a pipeline JIT-compiles),
        // then the configurations in turn, `reps` times.
        let mut reports: Vec<Vec<FrameReport>> = vec![Vec::new(); settings.len()];
        let checksum = gpu.render(&camera, &settings[0])?.report.ao_checksum;
        for s in &settings[1..] {
            gpu.render(&camera, s)?;
        }
        for _ in 0..reps {
            for (i, s) in settings.iter().enumerate() {
                let f = gpu.render(&camera, s)?;
                if f.report.ao_checksum != checksum {
                    return Err(format!(
                        "{spec} {:?}: AO checksum {} is not {checksum}",
                        configs[i], f.report.ao_checksum
                    )
                    .into());
                }
                reports[i].push(f.report);
            }
        }
        let both = |r: &[FrameReport]| median(r.iter().map(|r| r.reorder_ms.total + r.trace_ms).collect());
        let static_ms = both(&reports[0]);
        for (i, &(order, key, grid)) in configs.iter().enumerate() {
            let r = &reports[i];
            let ms = both(r);
            let reference = match (&keys, grid) {
                (Some(_), _) if i > 0 => both(&reports[1]),
                (None, OriginGrid::Quantile) => both(&reports[i - 1]),
                _ => ms,
            };
            let (lockstep, _) = cpu.lockstep_stats(&camera, &settings[i], &[8])?;
            let lanes = lockstep.first().map_or(f64::NAN, |l| 100.0 * l.active_lane_share);
            let key_name = if order.is_dynamic() { key.name() } else { "-".into() };
            println!(
                "| {spec} | {order} | {key_name} | {grid} | {:.0} | {:.0} | {ms:.0} | {:.3}x | {:.3}x | {lanes:.1}% |",
                median(r.iter().map(|r| r.reorder_ms.total).collect()),
                median(r.iter().map(|r| r.trace_ms).collect()),
                reference / ms,
                static_ms / ms,
            );
        }
    }
    Ok(())
}

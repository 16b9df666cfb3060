//! Shader variants of `any_hit:linear` against the pass as committed, on
//! the same AO rays in one process, in slot order and in `hash32` order
//! (sorted on the CPU, so the sort's cost is left out): what a change to
//! the trace kernel, or a ray order, is worth on this adapter.
//!
//! ```text
//! cargo run --release -p rayorder-gpu --example trace_variants -- \
//!     WIDTH HEIGHT SPP REPS LAYOUTS [--variants FILE] SCENE...
//! ```
//!
//! `LAYOUTS` is `cwbvh`, `bvh2` or `cwbvh,bvh2`; a `SCENE` is anything
//! `rayorder_scene::open` takes (`builtin:city`, a file), framed by its own
//! camera. The rays are the frame's AO rays made by the CPU twins
//! (unscrambled, then scrambled), at most 4M of them (one binding). A
//! variant is the composed shader (`any_hit.wgsl` with the layout's shared
//! files) with text substitutions, from `FILE`:
//!
//! ```text
//! == NAME
//! -- from
//! text of the composed shader
//! -- to
//! its replacement
//! -- end
//! ```
//!
//! (one or more from/to pairs per variant; every `from` must occur). A
//! variant named `NAME [cwbvh]` or `NAME [bvh2]` applies to that layout's
//! shader only, so one file can hold variants of both. A
//! substitution may read `params.pad1`, which is 0 here, to add work the
//! compiler cannot remove (the cost of a part, measured by doing it twice).
//! Every variant runs once as a warm-up (the JIT compile), then `REPS`
//! rounds, each round over all variants, alternating direction; the
//! figures are medians of the wall time of one dispatch (submit to idle)
//! and the speed-up against the committed pass, with each variant's
//! occluded count (a cost-only variant must keep the committed count).

#[path = "shared/ao_rays.rs"]
mod ao_rays;

use rayorder_accel::SceneBvh;
use rayorder_core::keys::{keys_hash32, KeyParams};
use rayorder_core::layout::AoRay;
use rayorder_core::settings::BvhLayout;
use rayorder_gpu::kernel::{dispatch_size, read_buffer, storage, storage_init, uniform};
use rayorder_gpu::passes::trace::{layout_swaps, GpuBvh};
use rayorder_gpu::{shader, GpuContext};
use std::error::Error;
use std::time::Instant;

/// Rays per run: 4M AO rays of 32 bytes = 128 MiB, one storage binding.
const MAX_RAYS: usize = 1 << 22;

/// `any_hit:linear`'s work-group size (its `WORKGROUP_SIZE` default).
const WORKGROUP: u32 = 128;

type Variant = (String, Vec<(String, String)>);

/// The committed pass ("base") and the variants of `text` (see the module docs).
fn parse_variants(text: &str) -> Result<Vec<Variant>, Box<dyn Error>> {
    let mut out = vec![("base".to_string(), Vec::new())];
    for block in format!("\n{text}").split("\n== ").skip(1) {
        let (name, rest) = block.split_once('\n').unwrap_or((block, ""));
        let mut subs = Vec::new();
        for pair in format!("\n{rest}").split("\n-- from\n").skip(1) {
            let (from, to) =
                pair.split_once("\n-- to\n").ok_or_else(|| format!("{name}: a `-- from` without `-- to`"))?;
            let to = to.split("\n-- end").next().unwrap_or(to);
            subs.push((from.to_string(), to.to_string()));
        }
        out.push((name.trim().to_string(), subs));
    }
    Ok(out)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// `rays` in the order of their `hash32` keys (spec section 5), stable.
fn hash32_order(rays: &[AoRay]) -> Vec<AoRay> {
    let params = KeyParams::from_rays(rays);
    let mut keys = vec![0u32; rays.len()];
    keys_hash32(&params, rays, &mut keys);
    let mut index: Vec<usize> = (0..rays.len()).collect();
    index.sort_by_key(|&i| keys[i]);
    index.iter().map(|&i| rays[i]).collect()
}

/// What a ray set's dispatches bind: the rays, the flags every variant
/// overwrites, and the uniform.
struct RaySet {
    rays: wgpu::Buffer,
    occluded: wgpu::Buffer,
    params: wgpu::Buffer,
    n: u32,
}

impl RaySet {
    fn new(ctx: &GpuContext, rays: &[AoRay]) -> RaySet {
        let n = rays.len() as u32;
        RaySet {
            rays: storage_init(ctx, "rays", rays),
            occluded: storage(ctx, "occluded", u64::from(n.max(1)) * 4),
            // TraceParams: count, then zeros (pad1 = 0 is what variants may read).
            params: uniform(ctx, "trace params", &[n, 0u32, 0, 0, 0, 0, 0, 0]),
            n,
        }
    }

    /// `pipeline`'s bind group over this set (bindings 0-4 of `any_hit:linear`).
    fn bind(&self, ctx: &GpuContext, pipeline: &wgpu::ComputePipeline, bvh: &GpuBvh) -> wgpu::BindGroup {
        let entries = [bvh.nodes(), bvh.triangles(), &self.params, &self.rays, &self.occluded]
            .iter()
            .enumerate()
            .map(|(i, b)| wgpu::BindGroupEntry { binding: i as u32, resource: b.as_entire_binding() })
            .collect::<Vec<_>>();
        ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("trace variant"),
            layout: &pipeline.get_bind_group_layout(0),
            entries: &entries,
        })
    }

    /// One dispatch of `pipeline` over the set: the wall ms (submit to idle).
    fn trace(
        &self,
        ctx: &GpuContext,
        pipeline: &wgpu::ComputePipeline,
        bind: &wgpu::BindGroup,
    ) -> Result<f64, Box<dyn Error>> {
        let (x, y) = dispatch_size(self.n.div_ceil(WORKGROUP));
        let mut encoder = ctx.device.create_command_encoder(&Default::default());
        {
            let mut pass = encoder.begin_compute_pass(&Default::default());
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, bind, &[]);
            pass.dispatch_workgroups(x, y, 1);
        }
        let start = Instant::now();
        ctx.queue.submit([encoder.finish()]);
        ctx.wait()?;
        let ms = start.elapsed().as_secs_f64() * 1e3;
        ctx.check_errors("a trace variant")?;
        Ok(ms)
    }

    /// The occluded rays of the last dispatch.
    fn occluded(&self, ctx: &GpuContext) -> Result<usize, Box<dyn Error>> {
        let flags: Vec<u32> = read_buffer(ctx, &self.occluded, self.n as usize)?;
        Ok(flags.iter().filter(|&&f| f != 0).count())
    }
}

fn main() -> Result<(), Box<dyn Error>> {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let mut variants_text = String::new();
    if let Some(i) = args.iter().position(|a| a == "--variants") {
        let path = args.get(i + 1).ok_or("--variants needs a file")?.clone();
        variants_text = std::fs::read_to_string(&path).map_err(|e| format!("{path}: {e}"))?;
        args.drain(i..i + 2);
    }
    let usage = "usage: trace_variants WIDTH HEIGHT SPP REPS LAYOUTS [--variants FILE] SCENE...";
    if args.len() < 6 {
        return Err(usage.into());
    }
    let size = (args[0].parse()?, args[1].parse()?, args[2].parse()?);
    let reps: usize = args[3].parse::<usize>()?.max(1);
    let layouts: Vec<BvhLayout> = args[4].split(',').map(str::parse::<BvhLayout>).collect::<Result<_, _>>()?;
    let variants = parse_variants(&variants_text)?;
    let ctx = GpuContext::new()?;
    println!("adapter: {}; {}x{}x{}, medians of {reps}", ctx.adapter_description(), size.0, size.1, size.2);
    for spec in &args[5..] {
        let scene = rayorder_scene::open(spec)?;
        let camera = scene.camera_or_framed();
        for &layout in &layouts {
            let bvh = SceneBvh::build(&scene, layout)?;
            let gpu_bvh = GpuBvh::upload(&ctx, &bvh)?;
            let committed = shader::compose_with("any_hit.wgsl", layout_swaps(layout))?.text;
            let mut pipelines = Vec::new();
            let mut names = Vec::new();
            for (name, subs) in &variants {
                // `NAME [LAYOUT]`: a variant of that layout's shader only.
                let name = match name.strip_suffix(']').and_then(|n| n.rsplit_once(" [")) {
                    Some((_, only)) if only != layout.name() => continue,
                    Some((bare, _)) => bare,
                    None => name.as_str(),
                };
                let mut text = committed.clone();
                for (from, to) in subs {
                    if !text.contains(from.as_str()) {
                        return Err(format!("variant {name}: text not found in the composed shader:\n{from}").into());
                    }
                    text = text.replace(from.as_str(), to);
                }
                names.push(name);
                let module = ctx.device.create_shader_module(wgpu::ShaderModuleDescriptor {
                    label: Some(name),
                    source: wgpu::ShaderSource::Wgsl(text.into()),
                });
                let pipeline = ctx.device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                    label: Some(name),
                    layout: None,
                    module: &module,
                    entry_point: Some("linear"),
                    compilation_options: Default::default(),
                    cache: None,
                });
                ctx.check_errors(&format!("compiling variant {name}"))?;
                pipelines.push(pipeline);
            }
            for scramble in [false, true] {
                let mut slot_order = ao_rays::ao_rays(&scene, &camera, &bvh, size, scramble)?;
                slot_order.truncate(MAX_RAYS);
                let sorted = hash32_order(&slot_order);
                for (order, rays) in [("slot", &slot_order), ("hash32", &sorted)] {
                    let set = RaySet::new(&ctx, rays);
                    let binds: Vec<wgpu::BindGroup> = pipelines.iter().map(|p| set.bind(&ctx, p, &gpu_bvh)).collect();
                    // The warm-up (JIT compile) of each variant, and its flags.
                    let mut occluded = Vec::new();
                    for (p, bind) in pipelines.iter().zip(&binds) {
                        set.trace(&ctx, p, bind)?;
                        occluded.push(set.occluded(&ctx)?);
                    }
                    let mut times = vec![Vec::new(); pipelines.len()];
                    for round in 0..reps {
                        let mut order_of_round: Vec<usize> = (0..pipelines.len()).collect();
                        if round % 2 == 1 {
                            order_of_round.reverse();
                        }
                        for i in order_of_round {
                            times[i].push(set.trace(&ctx, &pipelines[i], &binds[i])?);
                        }
                    }
                    let base = median(times[0].clone());
                    for (i, name) in names.iter().enumerate() {
                        let ms = median(times[i].clone());
                        println!(
                            "{spec} {} {} {order:6} {name:16} {ms:8.1} ms  {:5.2}x  occluded {}",
                            layout.name(),
                            if scramble { "scrambled  " } else { "unscrambled" },
                            base / ms,
                            occluded[i],
                        );
                    }
                }
            }
        }
    }
    Ok(())
}

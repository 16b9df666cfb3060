//! Trace speed of the GPU passes against their CPU twins.
//!
//! ```text
//! cargo run --release -p rayorder-gpu --example trace_speed [-- WIDTH HEIGHT SPP [--sweep]]
//! ```
//!
//! For the city and armadillo scenes at 512 x 512 x 16 (by default): the
//! frame's AO rays are made by the CPU twins (primary rays, closest hit,
//! compaction, hit points, AO ray generation), then traced by
//! `any_hit:linear` in the `static-1d` order and in the `hash32` order
//! (sorted and gathered on the CPU; spec section 7), and by the CPU twin
//! `rayorder_core::passes::any_hit`. Each pipeline is warmed up once first
//! (the first dispatch JIT-compiles the shader). Mrays/s counts the rays
//! cast (`t_max > 0`), as the run report does. The ray set is split into
//! batches of at most 4M rays (128 MiB, one storage binding). `--sweep`
//! also times `static-1d` at work-group sizes 32 to 512 (the paper's
//! Figure 3). Besides wall (timestamp) time, each line gives the rate
//! implied by the process's CPU time spread over all cores, a steadier
//! figure on a machine shared with other work.

use rayorder_accel::Bvh;
use rayorder_core::layout::{AoParams, AoRay, HitPoint, PrimaryHit};
use rayorder_core::order::{gather, order_rays};
use rayorder_core::passes;
use rayorder_core::sampling::halton_table;
use rayorder_core::settings::{Intersector, Order, SortAlgorithm};
use rayorder_gpu::kernel::{storage, storage_init, PassTimer};
use rayorder_gpu::passes::trace::{AnyHit, AnyHitLinear, ClosestHit, ClosestHitBuffers, GpuBvh};
use rayorder_gpu::{GpuContext, GpuError};
use std::time::Instant;

/// Rays per batch: 4M AO rays of 32 bytes = 128 MiB, one storage binding.
const BATCH: usize = 1 << 22;
/// Timed repetitions per measurement (the best is reported).
const REPS: usize = 3;

/// Ray batches on the device.
struct Batches {
    rays: Vec<(wgpu::Buffer, u32)>,
    occluded: wgpu::Buffer,
}

fn upload(ctx: &GpuContext, rays: &[AoRay]) -> Batches {
    let rays_b = rays.chunks(BATCH).map(|c| (storage_init(ctx, "rays", c), c.len() as u32)).collect();
    let occluded = storage(ctx, "occluded", (rays.len().min(BATCH) * 4) as u64);
    Batches { rays: rays_b, occluded }
}

/// CPU time of this process (all threads) in ms, from `/proc/self/stat`
/// (Linux; `None` elsewhere). On a machine shared with other work, CPU
/// time divided by the core count estimates the time on idle cores, which
/// wall time does not: lavapipe and the CPU twin both run on every core.
fn cpu_ms() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    let fields: Vec<&str> = stat.get(stat.rfind(')')? + 2..)?.split_whitespace().collect();
    let ticks: f64 = fields.get(11)?.parse::<f64>().ok()? + fields.get(12)?.parse::<f64>().ok()?;
    Some(ticks * 10.0) // USER_HZ = 100 on Linux
}

/// Best (wall or timestamp ms, CPU ms) of tracing all batches with `pass`.
fn time_any_hit(ctx: &GpuContext, pass: &AnyHit, bvh: &GpuBvh, b: &Batches) -> Result<(f64, f64), GpuError> {
    let mut best = f64::INFINITY;
    let mut best_cpu = f64::INFINITY;
    for rep in 0..=REPS {
        let mut total = 0.0;
        let cpu0 = cpu_ms();
        for (rays, count) in &b.rays {
            let mut timer = PassTimer::new(ctx);
            let wt = Intersector::default();
            pass.record_linear(
                ctx,
                &mut timer,
                AnyHitLinear { bvh_nodes: bvh.nodes(), bvh_tris: bvh.triangles(), rays, occluded: &b.occluded },
                *count,
                wt,
            )?;
            total += timer.finish()?.iter().map(|p| p.1).sum::<f64>();
        }
        // Repetition 0 is the warm-up (JIT compilation of the pipeline).
        if rep > 0 {
            best = best.min(total);
            best_cpu = best_cpu.min(cpu_ms().zip(cpu0).map_or(f64::NAN, |(b, a)| b - a));
        }
    }
    Ok((best, best_cpu))
}

/// Times `f` as (wall ms, CPU ms).
fn time_cpu(f: impl FnOnce()) -> (f64, f64) {
    let cpu0 = cpu_ms();
    let start = Instant::now();
    f();
    (start.elapsed().as_secs_f64() * 1e3, cpu_ms().zip(cpu0).map_or(f64::NAN, |(b, a)| b - a))
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let sweep = args.iter().any(|a| a == "--sweep");
    let nums: Vec<u32> = args.iter().filter_map(|a| a.parse().ok()).collect();
    let (width, height, spp) = match nums[..] {
        [w, h, n, ..] => (w, h, n),
        _ => (512, 512, 16),
    };
    let ctx = GpuContext::new()?;
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get()) as f64;
    println!("adapter: {} (timestamps: {})", ctx.adapter_description(), ctx.features.timestamps);
    let closest = ClosestHit::new(&ctx)?;
    let any = AnyHit::new(&ctx)?;
    for name in ["city", "armadillo"] {
        let scene = rayorder_scene::builtin::build(name)?;
        let bvh = Bvh::build(&scene)?;
        let gpu_bvh = GpuBvh::upload(&ctx, &bvh)?;
        let st = bvh.stats();
        println!(
            "\n{name}: {} triangles, {} nodes, depth {}, {width}x{height}x{spp}",
            st.triangles, st.nodes, st.max_depth
        );

        // The frame on the CPU, timing the CPU closest hit.
        let basis = scene.camera_or_framed().basis(width, height)?;
        let pixels = (width * height) as usize;
        let mut prim = vec![AoRay::default(); pixels];
        passes::primary_rays(&basis, &mut prim);
        let mut hits = vec![PrimaryHit::NONE; pixels];
        let start = Instant::now();
        passes::closest_hit(bvh.nodes(), bvh.triangles(), &prim, &mut hits);
        let cpu_closest_ms = start.elapsed().as_secs_f64() * 1e3;
        let mut hit_of_pixel = vec![0u32; pixels];
        let mut hit_pixels = Vec::new();
        let hit_count = passes::compact_hits(&hits, &mut hit_of_pixel, &mut hit_pixels);
        let mut points = vec![HitPoint::default(); hit_count as usize];
        passes::hit_points(&rayorder_scene::records::surface_triangles(&scene), &hits, &prim, &hit_pixels, &mut points);
        let params = AoParams { spp, scramble: 1, radius: 0.1 * scene.bounds().diagonal(), hit_count };
        let mut rays = vec![AoRay::default(); hit_count as usize * spp as usize];
        passes::ao_ray_gen(&params, &halton_table(spp), &points, &mut rays);
        let cast = rays.iter().filter(|r| r.is_cast()).count();
        let ordered = order_rays(Order::Hash32, SortAlgorithm::Radix, &rays, width, height, spp, &hit_of_pixel)?;
        let mut sorted = vec![AoRay::default(); rays.len()];
        gather(&rays, &ordered.perm, &mut sorted);
        println!("{hit_count} hit pixels, {} AO slots, {cast} rays cast", rays.len());

        // GPU closest hit of the primary rays.
        let prim_buf = storage_init(&ctx, "primary rays", &prim);
        let hits_buf = storage(&ctx, "hits", (pixels * 16) as u64);
        let mut closest_ms = f64::INFINITY;
        for rep in 0..=REPS {
            let mut timer = PassTimer::new(&ctx);
            closest.record(
                &ctx,
                &mut timer,
                ClosestHitBuffers {
                    bvh_nodes: gpu_bvh.nodes(),
                    bvh_tris: gpu_bvh.triangles(),
                    rays: &prim_buf,
                    hits: &hits_buf,
                },
                pixels as u32,
                Intersector::default(),
            )?;
            let ms = timer.finish()?[0].1;
            if rep > 0 {
                closest_ms = closest_ms.min(ms);
            }
        }
        let mr = |n: usize, ms: f64| n as f64 / (ms * 1e3);
        println!(
            "closest_hit  GPU {:8.1} ms {:6.2} Mrays/s | CPU {:8.1} ms {:6.2} Mrays/s",
            closest_ms,
            mr(pixels, closest_ms),
            cpu_closest_ms,
            mr(pixels, cpu_closest_ms)
        );

        // GPU any hit, static-1d and hash32.
        let b1 = upload(&ctx, &rays);
        let b2 = upload(&ctx, &sorted);
        let static_ms = time_any_hit(&ctx, &any, &gpu_bvh, &b1)?;
        let sorted_ms = time_any_hit(&ctx, &any, &gpu_bvh, &b2)?;
        drop(b2);

        // The CPU twin, both orders.
        let mut occ = vec![0u32; rays.len()];
        let cpu_static = time_cpu(|| passes::any_hit(bvh.nodes(), bvh.triangles(), &rays, &mut occ));
        let cpu_sorted = time_cpu(|| passes::any_hit(bvh.nodes(), bvh.triangles(), &sorted, &mut occ));
        let line = |label: &str, gpu: (f64, f64), cpu: (f64, f64)| {
            println!(
                "any_hit {label:9}  GPU {:8.1} ms {:6.2} Mrays/s ({:5.2} by CPU time) | CPU {:8.1} ms {:6.2} Mrays/s \
                 ({:5.2} by CPU time)",
                gpu.0,
                mr(cast, gpu.0),
                mr(cast, gpu.1 / cores),
                cpu.0,
                mr(cast, cpu.0),
                mr(cast, cpu.1 / cores)
            )
        };
        line("static-1d", static_ms, cpu_static);
        line("hash32", sorted_ms, cpu_sorted);

        if sweep {
            for size in [32, 64, 128, 256, 512] {
                let pass = AnyHit::with_workgroup_size(&ctx, size)?;
                let (ms, cpu) = time_any_hit(&ctx, &pass, &gpu_bvh, &b1)?;
                println!(
                    "  static-1d work group {size:3}: {ms:8.1} ms {:6.2} Mrays/s ({:5.2} by CPU time)",
                    mr(cast, ms),
                    mr(cast, cpu / cores)
                );
            }
        }
    }
    Ok(())
}

//! Trace speed of the GPU any-hit pass per BVH layout, against the pass's
//! CPU twin and against obvhs's own CPU CWBVH traversal, on the same rays
//! in the same run (issue 11's benchmark).
//!
//! ```text
//! cargo run --release -p rayorder-gpu --example trace_speed -- \
//!     [WIDTH HEIGHT SPP] [--scene SPEC[@ex,ey,ez,tx,ty,tz,vfov]]... [--reps N] [--sweep]
//! ```
//!
//! Defaults: 1024 x 1024 x 16 on `builtin:city` and `builtin:forest`. A
//! `--scene` is anything `rayorder_scene::open` takes (`builtin:NAME` or a
//! file), optionally with a camera (eye, target, up = +y, vertical fov).
//! For each scene the frame's AO rays are made by the CPU twins (primary
//! rays, closest hit, compaction, hit points, AO ray generation), once
//! unscrambled and once scrambled (Cranley-Patterson, spec section 4), and
//! traced in the `static-1d` order (slot order) by:
//! - `any_hit:linear` on the GPU, once per layout (CWBVH and BVH2);
//! - the pass's CPU twin `rayorder_core::passes::any_hit` (rayon, all
//!   cores), per layout;
//! - obvhs's own CWBVH traversal (`CwBvh::ray_traverse_miss`, obvhs's
//!   SIMD node test and Möller-Trumbore, rayon over all cores) on a CWBVH
//!   obvhs builds with the same parameters.
//!
//! Mrays/s counts the rays cast (`t_max > 0`), as the run report does; the
//! GPU figure is the median of `--reps` timed runs (default 5) after one
//! warm-up (the first dispatch JIT-compiles), with the CPU runs in between,
//! so that load on a shared machine hits all of them alike. Ray batches
//! hold at most 4M rays (128 MiB, one storage binding). `--sweep` also
//! times `static-1d` at work-group sizes 32 to 512 (the paper's Figure 3).

#[path = "shared/ao_rays.rs"]
mod ao_rays;

use glam::{Vec3, Vec3A};
use rayon::prelude::*;
use rayorder_accel::SceneBvh;
use rayorder_core::camera::Camera;
use rayorder_core::layout::AoRay;
use rayorder_core::passes;
use rayorder_core::settings::{BvhLayout, Intersector};
use rayorder_gpu::kernel::{storage, storage_init, PassTimer};
use rayorder_gpu::passes::trace::{AnyHit, AnyHitLinear, GpuBvh};
use rayorder_gpu::{GpuContext, GpuError};
use rayorder_scene::Scene;
use std::time::Instant;

/// Rays per batch: 4M AO rays of 32 bytes = 128 MiB, one storage binding.
const BATCH: usize = 1 << 22;

/// Ray batches on the device.
struct Batches {
    rays: Vec<(wgpu::Buffer, u32)>,
    occluded: Vec<wgpu::Buffer>,
}

fn upload(ctx: &GpuContext, rays: &[AoRay]) -> Batches {
    let chunks: Vec<&[AoRay]> = rays.chunks(BATCH).collect();
    Batches {
        rays: chunks.iter().map(|c| (storage_init(ctx, "rays", c), c.len() as u32)).collect(),
        occluded: chunks.iter().map(|c| storage(ctx, "occluded", (c.len() * 4) as u64)).collect(),
    }
}

/// Milliseconds of one pass over all batches (timestamps), and the flags.
fn gpu_any_hit(ctx: &GpuContext, pass: &AnyHit, bvh: &GpuBvh, b: &Batches) -> Result<f64, GpuError> {
    let mut total = 0.0;
    for ((rays, count), occluded) in b.rays.iter().zip(&b.occluded) {
        let mut timer = PassTimer::new(ctx);
        pass.record_linear(
            ctx,
            &mut timer,
            AnyHitLinear { bvh_nodes: bvh.nodes(), bvh_tris: bvh.triangles(), rays, occluded },
            *count,
            intersector(),
        )?;
        total += timer.finish()?.iter().map(|p| p.1).sum::<f64>();
    }
    Ok(total)
}

/// The triangle test: watertight, or Möller-Trumbore with `RAYORDER_MT=1`.
fn intersector() -> Intersector {
    if std::env::var("RAYORDER_MT").is_ok_and(|v| v == "1") {
        Intersector::MollerTrumbore
    } else {
        Intersector::Watertight
    }
}

fn occluded_count(ctx: &GpuContext, b: &Batches) -> Result<usize, GpuError> {
    let mut n = 0;
    for ((_, count), occ) in b.rays.iter().zip(&b.occluded) {
        let flags: Vec<u32> = rayorder_gpu::kernel::read_buffer(ctx, occ, *count as usize)?;
        n += flags.iter().filter(|&&f| f != 0).count();
    }
    Ok(n)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn wall_ms(f: impl FnOnce()) -> f64 {
    let start = Instant::now();
    f();
    start.elapsed().as_secs_f64() * 1e3
}

/// obvhs's CWBVH over the scene's triangles, and its any-hit traversal of
/// `rays` (rayon, all cores): the number of occluded rays.
struct ObvhsRef {
    bvh: obvhs::cwbvh::CwBvh,
    tris: Vec<obvhs::triangle::Triangle>,
}

impl ObvhsRef {
    fn build(scene: &Scene) -> Self {
        let tris: Vec<obvhs::triangle::Triangle> = scene
            .triangles
            .iter()
            .map(|t| obvhs::triangle::Triangle {
                v0: Vec3A::from(t.positions[0]),
                v1: Vec3A::from(t.positions[1]),
                v2: Vec3A::from(t.positions[2]),
            })
            .collect();
        let mut time = std::time::Duration::default();
        let bvh = obvhs::cwbvh::builder::build_cwbvh_from_tris(&tris, rayorder_accel::build_params(), &mut time);
        ObvhsRef { bvh, tris }
    }

    fn occluded(&self, rays: &[AoRay]) -> usize {
        rays.par_iter()
            .filter(|r| {
                if !r.is_cast() {
                    return true;
                }
                let ray = obvhs::ray::Ray::new(Vec3A::from(r.origin()), Vec3A::from(r.dir()), 0.0, r.t_max);
                !self.bvh.ray_traverse_miss(ray, |ray, id| {
                    let t = self.tris[self.bvh.primitive_indices[id] as usize].intersect(ray);
                    // obvhs returns inf on a miss; the interval is (0, t_max].
                    if t > 0.0 && t <= ray.tmax {
                        t
                    } else {
                        f32::INFINITY
                    }
                })
            })
            .count()
    }
}

/// `SPEC[@ex,ey,ez,tx,ty,tz,vfov]`.
fn parse_scene(arg: &str) -> Result<(Scene, Camera), Box<dyn std::error::Error>> {
    let (spec, cam) = match arg.split_once('@') {
        Some((s, c)) => (s, Some(c)),
        None => (arg, None),
    };
    let scene = rayorder_scene::open(spec)?;
    let camera = match cam {
        None => scene.camera_or_framed(),
        Some(c) => {
            let v: Vec<f32> = c.split(',').map(str::parse).collect::<Result<_, _>>()?;
            if v.len() != 7 {
                return Err(format!("camera {c}: want ex,ey,ez,tx,ty,tz,vfov").into());
            }
            Camera {
                eye: Vec3::new(v[0], v[1], v[2]),
                target: Vec3::new(v[3], v[4], v[5]),
                up: Vec3::Y,
                vfov_deg: v[6],
            }
        }
    };
    Ok((scene, camera))
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let sweep = args.iter().any(|a| a == "--sweep");
    let mut scenes = Vec::new();
    let mut reps = 5usize;
    let mut nums = Vec::new();
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--scene" => scenes.push(it.next().ok_or("--scene needs a value")?.clone()),
            "--reps" => reps = it.next().ok_or("--reps needs a value")?.parse()?,
            "--sweep" => {}
            _ => nums.push(a.parse::<u32>()?),
        }
    }
    if scenes.is_empty() {
        scenes = vec!["builtin:city".into(), "builtin:forest".into()];
    }
    let size = match nums[..] {
        [w, h, n, ..] => (w, h, n),
        _ => (1024, 1024, 16),
    };
    let reps = reps.max(1);
    let ctx = GpuContext::new()?;
    println!("adapter: {} (timestamps: {})", ctx.adapter_description(), ctx.features.timestamps);
    println!("{}x{}x{}, static-1d, {}, medians of {reps}", size.0, size.1, size.2, intersector());
    let kernels: Vec<(BvhLayout, AnyHit)> =
        BvhLayout::ALL.iter().map(|&l| AnyHit::new(&ctx, l).map(|k| (l, k))).collect::<Result<_, _>>()?;
    for spec in &scenes {
        let (scene, camera) = parse_scene(spec)?;
        let bvhs: Vec<SceneBvh> =
            BvhLayout::ALL.iter().map(|&l| SceneBvh::build(&scene, l)).collect::<Result<_, _>>()?;
        let gpu_bvhs: Vec<GpuBvh> = bvhs.iter().map(|b| GpuBvh::upload(&ctx, b)).collect::<Result<_, _>>()?;
        let reference = ObvhsRef::build(&scene);
        println!("\n{spec}: {} triangles", scene.triangles.len());
        for b in &bvhs {
            let st = b.stats();
            println!(
                "  {:5}: {} nodes, depth {}, {:.1} MB ({:.1} MB nodes), build {:.0} ms",
                st.layout.name(),
                st.nodes,
                st.max_depth,
                st.bytes() as f64 / 1e6,
                st.node_bytes as f64 / 1e6,
                st.build_ms
            );
        }
        for scramble in [false, true] {
            let rays = ao_rays::ao_rays(&scene, &camera, &bvhs[0], size, scramble)?;
            let cast = rays.iter().filter(|r| r.is_cast()).count();
            let batches = upload(&ctx, &rays);
            let mr = |ms: f64| cast as f64 / (ms * 1e3);
            let label = if scramble { "scrambled" } else { "unscrambled" };
            println!("  {label}: {} AO slots, {cast} rays cast", rays.len());
            // Warm-up (JIT) of each layout's pass.
            for ((_, k), g) in kernels.iter().zip(&gpu_bvhs) {
                gpu_any_hit(&ctx, k, g, &batches)?;
            }
            let mut gpu = vec![Vec::new(); kernels.len()];
            let mut twin = vec![Vec::new(); kernels.len()];
            let mut ob = Vec::new();
            let mut flags = vec![0u32; rays.len()];
            let mut ob_occluded = 0;
            for _ in 0..reps {
                for (i, ((_, k), g)) in kernels.iter().zip(&gpu_bvhs).enumerate() {
                    gpu[i].push(gpu_any_hit(&ctx, k, g, &batches)?);
                    twin[i].push(wall_ms(|| passes::any_hit_with(bvhs[i].view(), &rays, &mut flags, intersector())));
                }
                ob.push(wall_ms(|| ob_occluded = reference.occluded(&rays)));
            }
            let twin_occluded = flags.iter().filter(|&&f| f != 0).count();
            let gpu_ms: Vec<f64> = gpu.into_iter().map(median).collect();
            let twin_ms: Vec<f64> = twin.into_iter().map(median).collect();
            let ob_ms = median(ob);
            for (i, (layout, k)) in kernels.iter().enumerate() {
                gpu_any_hit(&ctx, k, &gpu_bvhs[i], &batches)?;
                let occ = occluded_count(&ctx, &batches)?;
                println!(
                    "    {:5} GPU {:8.1} ms {:6.2} Mrays/s | CPU twin {:8.1} ms {:6.2} Mrays/s | occluded {occ}",
                    layout.name(),
                    gpu_ms[i],
                    mr(gpu_ms[i]),
                    twin_ms[i],
                    mr(twin_ms[i])
                );
            }
            println!(
                "    obvhs CPU CWBVH {:8.1} ms {:6.2} Mrays/s (occluded {ob_occluded}; twin {twin_occluded})",
                ob_ms,
                mr(ob_ms)
            );
            println!(
                "    ratios: GPU cwbvh / GPU bvh2 {:.2}x, GPU cwbvh / CPU twin cwbvh {:.2}x, GPU cwbvh / obvhs {:.2}x",
                gpu_ms[1] / gpu_ms[0],
                twin_ms[0] / gpu_ms[0],
                ob_ms / gpu_ms[0]
            );
            if sweep {
                for (layout, g) in BvhLayout::ALL.iter().zip(&gpu_bvhs) {
                    for wg in [32, 64, 128, 256, 512] {
                        let pass = AnyHit::with_workgroup_size(&ctx, wg, *layout)?;
                        gpu_any_hit(&ctx, &pass, g, &batches)?;
                        let ms =
                            median((0..reps).map(|_| gpu_any_hit(&ctx, &pass, g, &batches)).collect::<Result<_, _>>()?);
                        println!(
                            "    {:5} static-1d work group {wg:3}: {ms:8.1} ms {:6.2} Mrays/s",
                            layout.name(),
                            mr(ms)
                        );
                    }
                }
            }
        }
    }
    Ok(())
}

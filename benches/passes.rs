//! Criterion benchmarks of every GPU pass against its CPU twin:
//! `cargo bench -p rayorder --bench passes` (see `docs/BENCHMARKS.md`).
//!
//! Each benchmark group is one pass (`keys_hash32`, `radix_sort32`, ...);
//! its functions are `gpu` (the WGSL pass) and `cpu` (the twin in
//! `rayorder_core`; `cpu_par` where the core has a separate parallel
//! version), its parameter the item count, with `Throughput::Elements` set.
//!
//! - Sizes: 1M and 16M items by default; `RAYORDER_BENCH_QUICK=1` gives
//!   64K and 1M with shorter measurements; criterion's test mode (`cargo
//!   test --benches`, which runs each benchmark once) uses 64K only.
//! - GPU times are the GPU work only: inputs are uploaded once, outside the
//!   timed closure, and each iteration reports the sum of the
//!   [`PassTimer`] entries of the pass (timestamp queries when the adapter
//!   has them, else the wall time around each pass's submit and wait).
//!   Sorts overwrite their inputs, so each iteration first restores them by
//!   a buffer-to-buffer copy in a separate, untimed submission.
//! - Inputs are deterministic: the AO rays of a `city` frame (the built-in
//!   Serpentine City stand-in, 16 samples per hit pixel, `static-1d` slot
//!   order) and their keys, and the frame's primary rays for closest hit.
//! - Without a GPU adapter only the CPU twins run (with a printed note),
//!   unless `CI` is set: then a missing adapter fails the run, as the GPU
//!   tests do.

use criterion::{BenchmarkGroup, BenchmarkId, Criterion, SamplingMode, Throughput};
use rayorder::accel::SceneBvh;
use rayorder::core::csd::compress_sort_decompress;
use rayorder::core::keys::{keys_hash192, keys_hash32, ray_aabb, KeyParams};
use rayorder::core::layout::{AoParams, AoRay, HitPoint, PrimaryHit};
use rayorder::core::passes;
use rayorder::core::rle::rle_compress;
use rayorder::core::sampling::halton_table;
use rayorder::core::scan::{exclusive_scan, par_exclusive_scan};
use rayorder::core::settings::{BvhLayout, SortAlgorithm};
use rayorder::core::sort::{
    bitonic_sort_pairs32, par_radix_sort_pairs192, par_radix_sort_pairs32, radix_sort_pairs192, radix_sort_pairs32,
};
use rayorder::gpu::kernel::{storage, storage_init, PassTimer};
use rayorder::gpu::passes::bitonic::BitonicSort;
use rayorder::gpu::passes::keys::{KeySlots, Keys, Keys192, Keys32, RayAabb, RayAabbBuffers};
use rayorder::gpu::passes::radix::{RadixSort, SPEC192_WORDS};
use rayorder::gpu::passes::reorder::GpuReorder;
use rayorder::gpu::passes::rle::{Rle, RleBuffers};
use rayorder::gpu::passes::scan::{ExclusiveScan, ScanBuffers};
use rayorder::gpu::passes::{SortPairs192, SortPairs32};
use rayorder::gpu::{GpuContext, GpuError};
use std::collections::HashMap;
use std::time::{Duration, Instant};

#[path = "passes/trace.rs"]
mod trace;
use trace::bench_trace;

/// Rays per storage binding: 4M rays of 32 bytes = 128 MiB, lavapipe's
/// binding limit, so larger ray sets are uploaded and traced in batches
/// (as the renderer does).
const BATCH: usize = 1 << 22;

/// Samples per hit pixel of the benchmark frames (the paper's 16).
const SPP: u32 = 16;

/// 16M items, from which bitonic sort is skipped unless asked for.
const BIG: usize = 1 << 24;

/// What this run measures, from the environment and the command line.
struct Config {
    /// Item counts (powers of 4, so that primary rays form a square).
    sizes: Vec<usize>,
    /// `RAYORDER_BENCH_QUICK` is set (or criterion's test mode).
    quick: bool,
    /// Bitonic sort at 16M: on lavapipe one GPU sort of 16M pairs takes
    /// 28-51 s (README), so even criterion's minimum of 10 samples plus a
    /// warm-up is 5-9 minutes, a third of the budget of the whole run.
    /// Skipped with a note unless `RAYORDER_BENCH_BITONIC_16M=1`.
    bitonic_16m: bool,
}

impl Config {
    /// The run's settings from `RAYORDER_BENCH_QUICK`,
    /// `RAYORDER_BENCH_BITONIC_16M` and criterion's mode (`--bench`).
    fn from_env() -> Self {
        let set = |v: &str| std::env::var(v).is_ok_and(|s| !s.is_empty() && s != "0");
        // Criterion runs each benchmark once, untimed, when the binary is
        // started without `--bench` (`cargo test --benches`): the smallest
        // size keeps that a smoke test.
        let args: Vec<String> = std::env::args().collect();
        let test_mode = !args.iter().any(|a| a == "--bench") || args.iter().any(|a| a == "--test");
        let quick = set("RAYORDER_BENCH_QUICK");
        let sizes = if test_mode {
            vec![1 << 16]
        } else if quick {
            vec![1 << 16, 1 << 20]
        } else {
            vec![1 << 20, BIG]
        };
        Config { sizes, quick: quick || test_mode, bitonic_16m: set("RAYORDER_BENCH_BITONIC_16M") }
    }
}

/// `64K`, `1M`, `16M`.
fn size_label(n: usize) -> String {
    if n >= 1 << 20 {
        format!("{}M", n >> 20)
    } else {
        format!("{}K", n >> 10)
    }
}

/// The GPU context, or `None` (after a note) when there is no adapter and
/// `CI` is unset. Under CI the GPU benchmarks must run, so this panics.
fn open_gpu() -> Option<GpuContext> {
    match GpuContext::new() {
        Ok(ctx) => {
            eprintln!("GPU adapter: {} (timestamps: {})", ctx.adapter_description(), ctx.features.timestamps);
            Some(ctx)
        }
        Err(e) if std::env::var_os("CI").is_some() => panic!("CI is set and no GPU adapter is available: {e}"),
        Err(e) => {
            eprintln!("no GPU adapter: {e}\nGPU benchmarks skipped; only the CPU twins run.");
            None
        }
    }
}

/// The sum of the timer's pass times for the work `record` records (one
/// submission, waited for).
fn gpu_time(ctx: &GpuContext, record: impl FnOnce(&mut PassTimer<'_>) -> Result<(), GpuError>) -> Duration {
    let mut timer = PassTimer::new(ctx);
    record(&mut timer).expect("recording a benchmarked pass failed");
    let times = timer.finish().expect("running a benchmarked pass failed");
    Duration::from_secs_f64(times.iter().map(|(_, ms, _)| ms).sum::<f64>() / 1e3)
}

/// Copies each `(source, destination)` pair (`bytes` each) in its own
/// submission and waits: restores a sort's input outside the timed work.
fn restore(ctx: &GpuContext, pairs: &[(&wgpu::Buffer, &wgpu::Buffer)], bytes: u64) {
    let mut encoder = ctx.device.create_command_encoder(&Default::default());
    for (src, dst) in pairs {
        encoder.copy_buffer_to_buffer(src, 0, dst, 0, bytes);
    }
    ctx.queue.submit([encoder.finish()]);
    ctx.wait().expect("restoring a sort's input failed");
}

/// `iters` runs of `run`, each returning its GPU time.
fn sum_iters(iters: u64, mut run: impl FnMut() -> Duration) -> Duration {
    (0..iters).map(|_| run()).sum()
}

/// `iters` runs of `run` on the wall clock, each on a fresh input from an
/// untimed `setup` (dropped untimed too).
fn wall_iters<S>(iters: u64, mut setup: impl FnMut() -> S, mut run: impl FnMut(&mut S)) -> Duration {
    let mut total = Duration::ZERO;
    for _ in 0..iters {
        let mut input = setup();
        let start = Instant::now();
        run(&mut input);
        total += start.elapsed();
        drop(input);
    }
    total
}

/// `xorshift` values (seeded; for the scan input).
fn noise(n: usize, seed: u64) -> Vec<u32> {
    let mut state = seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1;
    (0..n)
        .map(|_| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 32) as u32
        })
        .collect()
}

/// The city scene and its BVH in every layout (built once, on first use).
struct City {
    /// The scene.
    scene: rayorder::scene::Scene,
    /// Its BVHs, in [`BvhLayout::ALL`] order.
    bvhs: Vec<SceneBvh>,
}

impl City {
    /// Builds the scene and its BVHs (internal invariants: the built-in
    /// scene is valid, so failures are bugs).
    fn build() -> Self {
        let scene = rayorder::scene::builtin::build("city").expect("the built-in city scene builds");
        let bvhs = BvhLayout::ALL.iter().map(|&l| SceneBvh::build(&scene, l).expect("the city BVH builds")).collect();
        City { scene, bvhs }
    }

    /// The BVH of `layout`.
    fn bvh(&self, layout: BvhLayout) -> &SceneBvh {
        self.bvhs.iter().find(|b| b.layout() == layout).expect("every layout is built")
    }

    /// The primary rays of a `side` x `side` frame of the scene's camera.
    fn primary_rays(&self, side: u32) -> Vec<AoRay> {
        let basis = self.scene.camera_or_framed().basis(side, side).expect("the city camera makes rays");
        let mut rays = vec![AoRay::default(); (side * side) as usize];
        passes::primary_rays(&basis, &rayorder::core::tile::TileRect::whole(side, side), &mut rays);
        rays
    }

    /// The AO rays of a square frame at `SPP` samples, as the CPU twins of
    /// the frame passes make them, in slot (`static-1d`) order.
    fn ao_rays(&self, side: u32) -> Vec<AoRay> {
        let prim = self.primary_rays(side);
        let mut hits = vec![PrimaryHit::NONE; prim.len()];
        passes::closest_hit(self.bvh(BvhLayout::default()).view(), &prim, &mut hits);
        let mut hit_of_pixel = vec![0u32; prim.len()];
        let mut hit_pixels = Vec::new();
        let hit_count = passes::compact_hits(&hits, &mut hit_of_pixel, &mut hit_pixels);
        let mut points = vec![HitPoint::default(); hit_count as usize];
        let surface = rayorder::scene::records::surface_triangles(&self.scene);
        passes::hit_points(&surface, &hits, &prim, &hit_pixels, &mut points);
        let params = AoParams { spp: SPP, scramble: 0, radius: 0.1 * self.scene.bounds().diagonal(), hit_count };
        let mut rays = vec![AoRay::default(); hit_count as usize * SPP as usize];
        passes::ao_ray_gen(&params, &halton_table(SPP), &points, &mut rays);
        rays
    }
}

/// `n` AO ray slots and their keys.
struct AoSet {
    /// The slots' rays.
    rays: Vec<AoRay>,
    /// Key parameters from the rays' AABB.
    params: KeyParams,
    /// hash32 keys.
    keys32: Vec<u32>,
    /// hash192 keys (made on first use: 400 MB at 16M).
    keys192: Option<Vec<[u32; 6]>>,
}

/// Inputs shared by the benchmarks, made on first use (so that a
/// criterion filter skips their cost) and kept for the run.
#[derive(Default)]
struct Data {
    /// The city scene.
    city: Option<City>,
    /// AO ray sets by slot count.
    ao: HashMap<usize, AoSet>,
}

impl Data {
    /// The city scene, built on first use.
    fn city(&mut self) -> &City {
        self.city.get_or_insert_with(City::build)
    }

    /// The first `n` AO ray slots of the smallest square city frame (a
    /// multiple of 16 pixels wide) with at least `n` of them.
    fn ao(&mut self, n: usize) -> &mut AoSet {
        if !self.ao.contains_key(&n) {
            let city = self.city();
            let mut side = (((n / SPP as usize) as f64).sqrt().ceil() as u32).next_multiple_of(16);
            let mut rays = city.ao_rays(side);
            while rays.len() < n {
                side = ((side as f64 * 1.2) as u32).next_multiple_of(16);
                rays = city.ao_rays(side);
            }
            rays.truncate(n);
            let params = KeyParams::from_rays(&rays);
            let mut keys32 = vec![0u32; n];
            keys_hash32(&params, &rays, &mut keys32);
            self.ao.insert(n, AoSet { rays, params, keys32, keys192: None });
        }
        self.ao.get_mut(&n).expect("inserted above")
    }

    /// The 192-bit keys of [`Data::ao`]`(n)`.
    fn keys192(&mut self, n: usize) -> &[[u32; 6]] {
        let set = self.ao(n);
        set.keys192.get_or_insert_with(|| {
            let mut k = vec![[0u32; 6]; n];
            keys_hash192(&set.params, &set.rays, &mut k);
            k
        })
    }
}

/// Uploads `rays` in batches of at most one binding: `(buffer, count)`.
fn upload_batches(ctx: &GpuContext, rays: &[AoRay]) -> Vec<(wgpu::Buffer, u32)> {
    rays.chunks(BATCH).map(|c| (storage_init(ctx, "bench rays", c), c.len() as u32)).collect()
}

/// The batches' first slots.
fn batch_offsets(batches: &[(wgpu::Buffer, u32)]) -> impl Iterator<Item = (&wgpu::Buffer, u32, u32)> {
    batches.iter().scan(0u32, |offset, (b, count)| {
        let first = *offset;
        *offset += count;
        Some((b, *count, first))
    })
}

/// Criterion with the run's sample count and times, which criterion's own
/// command-line options (`--sample-size`, `--measurement-time`, ...) and
/// filters then override.
fn criterion(cfg: &Config) -> Criterion {
    let (warm_up, measure) = if cfg.quick {
        (Duration::from_millis(300), Duration::from_secs(1))
    } else {
        (Duration::from_secs(1), Duration::from_secs(3))
    };
    Criterion::default().sample_size(10).warm_up_time(warm_up).measurement_time(measure).configure_from_args()
}

/// A group named `name`.
fn group<'a>(c: &'a mut Criterion, name: &str) -> BenchmarkGroup<'a, criterion::measurement::WallTime> {
    let mut g = c.benchmark_group(name);
    // Flat sampling: the same iteration count per sample, so a pass that
    // takes seconds runs sample_size times, not 1 + 2 + ... + 10 times.
    g.sampling_mode(SamplingMode::Flat);
    g
}

/// Key generation, hash32 and hash192 (`keys.wgsl` against
/// `rayorder_core::keys::keys_hash32` / `keys_hash192`), and the ray AABB
/// reduction the keys need (`ray_aabb.wgsl` against `keys::ray_aabb`).
fn bench_keys(c: &mut Criterion, cfg: &Config, gpu: Option<&GpuContext>, data: &mut Data) {
    let mut keys_pass = None;
    let mut aabb_pass = None;
    for &n in &cfg.sizes {
        let label = size_label(n);
        // Criterion calls each benchmark's closure once per sample: inputs
        // and outputs live outside it, made on the first call.
        let mut rays_gpu = None;
        let mut acc = None;

        let mut g = group(c, "ray_aabb");
        g.throughput(Throughput::Elements(n as u64));
        if let Some(ctx) = gpu {
            g.bench_function(BenchmarkId::new("gpu", &label), |b| {
                let pass = aabb_pass.get_or_insert_with(|| RayAabb::new(ctx).expect("ray_aabb compiles"));
                let batches = rays_gpu.get_or_insert_with(|| upload_batches(ctx, &data.ao(n).rays));
                let acc = &*acc.get_or_insert_with(|| RayAabb::new_buffer(ctx));
                b.iter_custom(|iters| {
                    sum_iters(iters, || {
                        gpu_time(ctx, |t| {
                            pass.record_reset(t, acc);
                            for (rays, count) in batches.iter() {
                                pass.record(ctx, t, RayAabbBuffers { rays, aabb: acc }, *count)?;
                            }
                            Ok(())
                        })
                    })
                })
            });
        }
        g.bench_function(BenchmarkId::new("cpu", &label), |b| {
            let rays = &data.ao(n).rays;
            b.iter(|| ray_aabb(rays))
        });
        g.finish();

        for wide in [false, true] {
            let mut outputs = None;
            let mut cpu_keys32 = None;
            let mut cpu_keys192 = None;
            let mut g = group(c, if wide { "keys_hash192" } else { "keys_hash32" });
            g.throughput(Throughput::Elements(n as u64));
            if let Some(ctx) = gpu {
                g.bench_function(BenchmarkId::new("gpu", &label), |b| {
                    let pass = keys_pass.get_or_insert_with(|| Keys::new(ctx).expect("keys compiles"));
                    let set = data.ao(n);
                    let params = set.params;
                    let batches = rays_gpu.get_or_insert_with(|| upload_batches(ctx, &set.rays));
                    let (words, values) = &*outputs.get_or_insert_with(|| {
                        let words: Vec<wgpu::Buffer> =
                            (0..if wide { 6 } else { 1 }).map(|_| storage(ctx, "bench keys", n as u64 * 4)).collect();
                        (words, storage(ctx, "bench values", n as u64 * 4))
                    });
                    b.iter_custom(|iters| {
                        sum_iters(iters, || {
                            gpu_time(ctx, |t| {
                                for (rays, count, offset) in batch_offsets(batches) {
                                    if wide {
                                        let w = [&words[0], &words[1], &words[2], &words[3], &words[4], &words[5]];
                                        let (b, slots) =
                                            (Keys192 { rays, words: w, values }, KeySlots { count, offset });
                                        pass.record_hash192(ctx, t, &params, b, slots)?;
                                    } else {
                                        let b = Keys32 { rays, keys: &words[0], values };
                                        pass.record_hash32(ctx, t, &params, b, KeySlots { count, offset })?;
                                    }
                                }
                                Ok(())
                            })
                        })
                    })
                });
            }
            g.bench_function(BenchmarkId::new("cpu", &label), |b| {
                let set = data.ao(n);
                if wide {
                    let keys = cpu_keys192.get_or_insert_with(|| vec![[1u32; 6]; n]);
                    b.iter(|| keys_hash192(&set.params, &set.rays, keys))
                } else {
                    let keys = cpu_keys32.get_or_insert_with(|| vec![1u32; n]);
                    b.iter(|| keys_hash32(&set.params, &set.rays, keys))
                }
            });
            g.finish();
        }
    }
}

/// Exclusive scan of `u32` (`scan.wgsl` against
/// `rayorder_core::scan::exclusive_scan` and `par_exclusive_scan`), on
/// seeded values below 8 with one in four full-range (the sums wrap).
fn bench_scan(c: &mut Criterion, cfg: &Config, gpu: Option<&GpuContext>) {
    let mut pass = None;
    for &n in &cfg.sizes {
        let label = size_label(n);
        let input: Vec<u32> = noise(n, n as u64).into_iter().map(|x| if x % 4 == 0 { x } else { x % 8 }).collect();
        let mut bufs = None;
        let mut g = group(c, "exclusive_scan");
        g.throughput(Throughput::Elements(n as u64));
        if let Some(ctx) = gpu {
            g.bench_function(BenchmarkId::new("gpu", &label), |b| {
                let pass = pass.get_or_insert_with(|| ExclusiveScan::new(ctx).expect("scan compiles"));
                let (inp, out, total) = &*bufs.get_or_insert_with(|| {
                    (
                        storage_init(ctx, "bench scan input", &input),
                        storage(ctx, "bench scan output", n as u64 * 4),
                        storage(ctx, "bench scan total", 4),
                    )
                });
                b.iter_custom(|iters| {
                    sum_iters(iters, || {
                        gpu_time(ctx, |t| {
                            pass.record(ctx, t, ScanBuffers { input: inp, output: out, total }, n as u32);
                            Ok(())
                        })
                    })
                })
            });
        }
        // Non-zero, so that the output's pages are mapped before timing.
        let mut out = vec![1u32; n];
        g.bench_function(BenchmarkId::new("cpu", &label), |b| b.iter(|| exclusive_scan(&input, &mut out)));
        g.bench_function(BenchmarkId::new("cpu_par", &label), |b| b.iter(|| par_exclusive_scan(&input, &mut out)));
        g.finish();
    }
}

/// Run-length encoding of the frame's 32-bit keys in slot order
/// (`rle.wgsl` against `rayorder_core::rle::rle_compress`), then the whole
/// compress-sort-decompress with radix sort (`csd.wgsl` and the radix
/// sort against `rayorder_core::csd::compress_sort_decompress`).
fn bench_rle_csd(c: &mut Criterion, cfg: &Config, gpu: Option<&GpuContext>, data: &mut Data) {
    let mut rle_pass = None;
    let mut reorder = None;
    for &n in &cfg.sizes {
        let label = size_label(n);
        let mut keys_gpu = None;
        let mut rle_out = None;
        let mut csd_values = None;

        let mut g = group(c, "rle");
        g.throughput(Throughput::Elements(n as u64));
        if let Some(ctx) = gpu {
            g.bench_function(BenchmarkId::new("gpu", &label), |b| {
                let pass = rle_pass.get_or_insert_with(|| Rle::new(ctx).expect("rle compiles"));
                let keys = keys_gpu.get_or_insert_with(|| storage_init(ctx, "bench keys", &data.ao(n).keys32));
                let out = &*rle_out.get_or_insert_with(|| RleBuffers::new(ctx, n as u32));
                b.iter_custom(|iters| sum_iters(iters, || gpu_time(ctx, |t| pass.record(ctx, t, keys, n as u32, out))))
            });
        }
        g.bench_function(BenchmarkId::new("cpu", &label), |b| {
            let keys = &data.ao(n).keys32;
            b.iter(|| rle_compress(keys))
        });
        g.finish();

        let mut g = group(c, "csd32_radix");
        g.throughput(Throughput::Elements(n as u64));
        if let Some(ctx) = gpu {
            g.bench_function(BenchmarkId::new("gpu", &label), |b| {
                let reorder = reorder.get_or_insert_with(|| GpuReorder::new(ctx).expect("reorder passes compile"));
                let keys = keys_gpu.get_or_insert_with(|| storage_init(ctx, "bench keys", &data.ao(n).keys32));
                let values = &*csd_values.get_or_insert_with(|| storage(ctx, "bench values (unused by csd)", 16));
                // order_csd32 leaves the keys as they were: no restore.
                b.iter_custom(|iters| {
                    sum_iters(iters, || {
                        gpu_time(ctx, |t| {
                            let b = SortPairs32 { keys, values };
                            reorder.order_csd32(ctx, t, b, n as u32, SortAlgorithm::Radix).map(drop)
                        })
                    })
                })
            });
        }
        g.bench_function(BenchmarkId::new("cpu", &label), |b| {
            let keys = &data.ao(n).keys32;
            b.iter(|| compress_sort_decompress(keys, SortAlgorithm::Radix))
        });
        g.finish();
    }
}

/// Which sort a sort benchmark runs.
#[derive(Clone, Copy, PartialEq)]
enum Sort {
    /// Radix sort of (32-bit key, slot) pairs.
    Radix32,
    /// Radix sort of (192-bit key, slot) pairs.
    Radix192,
    /// Bitonic sort of (32-bit key, slot) pairs.
    Bitonic32,
    /// Radix sort of random 32-bit keys (every digit varies: 4 passes).
    Radix32Random,
    /// Radix sort of random 32-bit keys whose low 8 bits are constant (the
    /// GPU sort skips that digit: 3 passes).
    Radix32Low8Constant,
}

/// Seeded random 32-bit keys (xorshift), the low byte set to 0x2a when
/// `low8_constant`.
fn random_keys32(n: usize, low8_constant: bool) -> Vec<u32> {
    let mut state = 0x2545_f491_4f6c_dd1du64;
    (0..n)
        .map(|_| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let k = (state >> 32) as u32;
            if low8_constant {
                (k & !0xff) | 0x2a
            } else {
                k
            }
        })
        .collect()
}

/// The 32-bit keys a sort benchmark sorts: the frame's AO keys, or
/// random keys.
fn keys32_for(sort: Sort, data: &mut Data, n: usize) -> Vec<u32> {
    match sort {
        Sort::Radix32Random => random_keys32(n, false),
        Sort::Radix32Low8Constant => random_keys32(n, true),
        _ => data.ao(n).keys32.clone(),
    }
}

/// Radix sort of `(32-bit key, slot)` and `(192-bit key, slot)` pairs and
/// bitonic sort of 32-bit pairs (`radix_sort.wgsl`, `bitonic_sort.wgsl`
/// against `rayorder_core::sort`), on the frame's keys with slot ids, and
/// the radix sort of random keys (`radix_sort32_random`) and of random keys
/// whose low byte is constant (`radix_sort32_low8const`, one digit skipped).
fn bench_sorts(c: &mut Criterion, cfg: &Config, gpu: Option<&GpuContext>, data: &mut Data) {
    let mut radix = None;
    let mut bitonic = None;
    for sort in [Sort::Radix32, Sort::Radix192, Sort::Bitonic32, Sort::Radix32Random, Sort::Radix32Low8Constant] {
        let name = match sort {
            Sort::Radix32 => "radix_sort32",
            Sort::Radix192 => "radix_sort192",
            Sort::Bitonic32 => "bitonic_sort32",
            Sort::Radix32Random => "radix_sort32_random",
            Sort::Radix32Low8Constant => "radix_sort32_low8const",
        };
        for &n in &cfg.sizes {
            if sort == Sort::Bitonic32 && n >= BIG && !cfg.bitonic_16m {
                eprintln!(
                    "note: {name} at {} skipped (tens of seconds per GPU sort on lavapipe); \
                     RAYORDER_BENCH_BITONIC_16M=1 runs it",
                    size_label(n)
                );
                continue;
            }
            let label = size_label(n);
            let slots: Vec<u32> = (0..n as u32).collect();
            let mut bufs = None;
            let mut g = group(c, name);
            g.throughput(Throughput::Elements(n as u64));
            if let Some(ctx) = gpu {
                g.bench_function(BenchmarkId::new("gpu", &label), |b| {
                    let bytes = n as u64 * 4;
                    // Pristine inputs (key words, then the slot ids) and the
                    // working copies each iteration sorts.
                    let (pristine, work) = &*bufs.get_or_insert_with(|| {
                        let pristine: Vec<wgpu::Buffer> = if sort == Sort::Radix192 {
                            let k = data.keys192(n);
                            let mut v: Vec<wgpu::Buffer> = (0..6)
                                .map(|w| {
                                    let word: Vec<u32> = k.iter().map(|key| key[w]).collect();
                                    storage_init(ctx, "bench key word", &word)
                                })
                                .collect();
                            v.push(storage_init(ctx, "bench slots", &slots));
                            v
                        } else {
                            vec![
                                storage_init(ctx, "bench keys", &keys32_for(sort, data, n)),
                                storage_init(ctx, "bench slots", &slots),
                            ]
                        };
                        let work: Vec<wgpu::Buffer> =
                            pristine.iter().map(|_| storage(ctx, "bench sort working copy", bytes)).collect();
                        (pristine, work)
                    });
                    let pairs: Vec<(&wgpu::Buffer, &wgpu::Buffer)> = pristine.iter().zip(work).collect();
                    let radix = radix.get_or_insert_with(|| RadixSort::new(ctx).expect("radix sort compiles"));
                    let bitonic = bitonic.get_or_insert_with(|| BitonicSort::new(ctx).expect("bitonic sort compiles"));
                    b.iter_custom(|iters| {
                        sum_iters(iters, || {
                            restore(ctx, &pairs, bytes);
                            let pairs32 = || SortPairs32 { keys: &work[0], values: &work[1] };
                            gpu_time(ctx, |t| match sort {
                                Sort::Radix32 | Sort::Radix32Random | Sort::Radix32Low8Constant => {
                                    radix.sort_pairs32(ctx, t, pairs32(), n as u32).map(|_| ())
                                }
                                Sort::Bitonic32 => bitonic.sort_pairs32(ctx, t, pairs32(), n as u32),
                                Sort::Radix192 => {
                                    let w = [&work[0], &work[1], &work[2], &work[3], &work[4], &work[5]];
                                    let b = SortPairs192 { words: w, values: &work[6] };
                                    radix.sort_pairs192(ctx, t, b, n as u32, &SPEC192_WORDS).map(|_| ())
                                }
                            })
                        })
                    })
                });
            }
            let variants: &[(&str, bool)] = match sort {
                Sort::Bitonic32 => &[("cpu", false)],
                _ => &[("cpu", false), ("cpu_par", true)],
            };
            for &(id, par) in variants {
                g.bench_function(BenchmarkId::new(id, &label), |b| {
                    if sort == Sort::Radix192 {
                        let keys = data.keys192(n);
                        b.iter_custom(|iters| {
                            wall_iters(
                                iters,
                                || (keys.to_vec(), slots.clone()),
                                |(k, v)| {
                                    if par {
                                        par_radix_sort_pairs192(k, v)
                                    } else {
                                        radix_sort_pairs192(k, v)
                                    }
                                },
                            )
                        })
                    } else {
                        let keys = &keys32_for(sort, data, n);
                        b.iter_custom(|iters| {
                            wall_iters(
                                iters,
                                || (keys.clone(), slots.clone()),
                                |(k, v)| match (sort, par) {
                                    (Sort::Bitonic32, _) => bitonic_sort_pairs32(k, v),
                                    (_, true) => par_radix_sort_pairs32(k, v),
                                    _ => radix_sort_pairs32(k, v),
                                },
                            )
                        })
                    }
                });
            }
            g.finish();
        }
    }
}

/// Runs every group in pipeline order (criterion's filters pick among
/// them; inputs are made only for the benchmarks that run).
fn main() {
    let cfg = Config::from_env();
    let mut c = criterion(&cfg);
    let gpu = open_gpu();
    let gpu = gpu.as_ref();
    let mut data = Data::default();
    bench_keys(&mut c, &cfg, gpu, &mut data);
    bench_scan(&mut c, &cfg, gpu);
    bench_rle_csd(&mut c, &cfg, gpu, &mut data);
    bench_sorts(&mut c, &cfg, gpu, &mut data);
    bench_trace(&mut c, &cfg, gpu, &mut data);
    c.final_summary();
}

//! The GPU sorts against the CPU sorts on the same keys, in one run:
//! `cargo run --release -p rayorder-gpu --example sort_speed [n]`
//! (n defaults to 16,777,216 pairs).
//!
//! Cases, each against its CPU counterpart (rayon, all threads):
//! * `random32`: random 32-bit keys, `(key, index)` pairs; GPU radix vs
//!   `par_radix_sort_pairs32`.
//! * `low8const32`: the same keys with the low 8 bits one constant (the
//!   GPU sort skips that digit).
//! * `random32_unchecked`: `random32` with the sweeps built without
//!   shader runtime bounds checks (`RadixSort::with_options(.., false)`).
//! * `hash192`: the spec's 192-bit keys of random rays, GPU radix vs
//!   `par_radix_sort_pairs192`.
//! * `csd32`: compress-sort-decompress of the 32-bit keys of the same
//!   rays, GPU vs `compress_sort_decompress` (radix).
//! * `bitonic32` (unless `SKIP_BITONIC` is set): the GPU bitonic sort of
//!   the random keys, one run.
//!
//! GPU times are the timer's (timestamp queries when the device has them),
//! after one warm-up run; CPU times are wall times. Each case runs `RUNS`
//! times (default 5) alternating GPU and CPU, and the ratio is of the
//! medians, so load on a shared machine hits both sides. `CASES` (comma
//! separated) picks cases. Every GPU result is checked against the CPU's.

use rayorder_core::csd::compress_sort_decompress;
use rayorder_core::keys::{keys_hash192, keys_hash32, KeyParams};
use rayorder_core::layout::AoRay;
use rayorder_core::settings::SortAlgorithm;
use rayorder_core::sort::{par_radix_sort_pairs192, par_radix_sort_pairs32};
use rayorder_gpu::kernel::{read_buffer, storage_init, PassTimer};
use rayorder_gpu::passes::bitonic::BitonicSort;
use rayorder_gpu::passes::radix::{RadixSort, RUN};
use rayorder_gpu::passes::reorder::GpuReorder;
use rayorder_gpu::passes::{SortPairs192, SortPairs32};
use rayorder_gpu::GpuContext;
use std::time::Instant;

type Res<T> = Result<T, Box<dyn std::error::Error>>;

struct XorShift(u64);

impl XorShift {
    fn next(&mut self) -> u32 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 32) as u32
    }
    fn unit(&mut self) -> f32 {
        (self.next() >> 8) as f32 / (1u32 << 24) as f32
    }
}

/// Random rays in the unit box with random unit directions.
fn random_rays(n: usize, rng: &mut XorShift) -> Vec<AoRay> {
    (0..n)
        .map(|i| {
            let z = 2.0 * rng.unit() - 1.0;
            let phi = std::f32::consts::TAU * rng.unit();
            let s = (1.0 - z * z).max(0.0).sqrt();
            AoRay {
                origin: [rng.unit(), rng.unit(), rng.unit()],
                t_max: 1.0,
                dir: [s * phi.cos(), s * phi.sin(), z],
                hit: i as u32 / 16,
            }
        })
        .collect()
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// One GPU run: (GPU ms by the timer, the permutation, digit passes).
type GpuRun<'a> = Box<dyn Fn() -> Res<(f64, Vec<u32>, u32)> + 'a>;
/// One CPU run: (wall ms, the permutation).
type CpuRun<'a> = Box<dyn Fn() -> (f64, Vec<u32>) + 'a>;

fn main() -> Res<()> {
    let n: usize = std::env::args().nth(1).map(|a| a.parse()).transpose()?.unwrap_or(1 << 24);
    let runs: usize = std::env::var("RUNS").ok().and_then(|r| r.parse().ok()).unwrap_or(5).max(1);
    let cases: Option<Vec<String>> =
        std::env::var("CASES").ok().map(|c| c.split(',').map(|s| s.trim().to_string()).collect());
    let wanted = |c: &str| cases.as_ref().is_none_or(|l| l.iter().any(|x| x == c));
    let ctx = GpuContext::new()?;
    println!("device: {}; {n} pairs; medians of {runs}, GPU and CPU alternating", ctx.adapter_description());
    let mut rng = XorShift(0x2545_f491_4f6c_dd1d);
    let random: Vec<u32> = (0..n).map(|_| rng.next()).collect();
    let low8: Vec<u32> = random.iter().map(|k| (k & !0xff) | 0x2a).collect();
    let rays = random_rays(n, &mut rng);
    let params = KeyParams::from_rays(&rays);
    let mut k32 = vec![0u32; n];
    keys_hash32(&params, &rays, &mut k32);
    let mut k192 = vec![[0u32; 6]; n];
    keys_hash192(&params, &rays, &mut k192);
    drop(rays);
    let iota: Vec<u32> = (0..n as u32).collect();
    let reorder = GpuReorder::new(&ctx)?;
    let unchecked = RadixSort::with_options(&ctx, RUN, false)?;
    let ctx = &ctx;
    let reorder = &reorder;
    let unchecked = &unchecked;

    let gpu32 = |radix: &'static str, data: &[u32]| -> GpuRun<'_> {
        let data = data.to_vec();
        let iota = iota.clone();
        let radix = if radix == "unchecked" { unchecked } else { &reorder.radix };
        Box::new(move || {
            let kb = storage_init(ctx, "keys", &data);
            let vb = storage_init(ctx, "values", &iota);
            let mut timer = PassTimer::new(ctx);
            let passes = radix.sort_pairs32(ctx, &mut timer, SortPairs32 { keys: &kb, values: &vb }, n as u32)?;
            let gpu = timer.finish()?.iter().map(|(_, ms, _)| ms).sum();
            let passes = passes.read(ctx)?;
            Ok((gpu, read_buffer(ctx, &vb, n)?, passes))
        })
    };
    let cpu32 = |data: &[u32]| -> CpuRun<'_> {
        let data = data.to_vec();
        let iota = iota.clone();
        Box::new(move || {
            let (mut k, mut v) = (data.clone(), iota.clone());
            let t = Instant::now();
            par_radix_sort_pairs32(&mut k, &mut v);
            (t.elapsed().as_secs_f64() * 1e3, v)
        })
    };
    let mut table: Vec<(&str, GpuRun<'_>, CpuRun<'_>)> = vec![
        ("random32", gpu32("checked", &random), cpu32(&random)),
        ("random32_unchecked", gpu32("unchecked", &random), cpu32(&random)),
        ("low8const32", gpu32("checked", &low8), cpu32(&low8)),
    ];
    table.push((
        "hash192",
        Box::new(|| {
            let words: Vec<wgpu::Buffer> =
                (0..6).map(|w| storage_init(ctx, "word", &k192.iter().map(|k| k[w]).collect::<Vec<u32>>())).collect();
            let vb = storage_init(ctx, "values", &iota);
            let mut timer = PassTimer::new(ctx);
            let w = [&words[0], &words[1], &words[2], &words[3], &words[4], &words[5]];
            let b = SortPairs192 { words: w, values: &vb };
            let perm = reorder.order_hash192(ctx, &mut timer, b, n as u32, SortAlgorithm::Radix)?;
            let gpu = timer.finish()?.iter().map(|(_, ms, _)| ms).sum();
            Ok((gpu, read_buffer(ctx, &perm.perm, n)?, perm.passes.read(ctx)?))
        }),
        Box::new(|| {
            let (mut k, mut v) = (k192.clone(), iota.clone());
            let t = Instant::now();
            par_radix_sort_pairs192(&mut k, &mut v);
            (t.elapsed().as_secs_f64() * 1e3, v)
        }),
    ));
    table.push((
        "csd32",
        Box::new(|| {
            let kb = storage_init(ctx, "keys", &k32);
            let vb = storage_init(ctx, "values", &iota);
            let mut timer = PassTimer::new(ctx);
            let b = SortPairs32 { keys: &kb, values: &vb };
            let perm = reorder.order_csd32(ctx, &mut timer, b, n as u32, SortAlgorithm::Radix)?;
            let gpu = timer.finish()?.iter().map(|(_, ms, _)| ms).sum();
            Ok((gpu, read_buffer(ctx, &perm.perm, n)?, perm.passes.read(ctx)?))
        }),
        Box::new(|| {
            let t = Instant::now();
            let perm = compress_sort_decompress(&k32, SortAlgorithm::Radix);
            (t.elapsed().as_secs_f64() * 1e3, perm)
        }),
    ));
    for (name, gpu, cpu) in &table {
        if !wanted(name) {
            continue;
        }
        gpu()?; // warm-up (pipelines JIT-compile on their first dispatch)
        let (mut gpus, mut cpus, mut same, mut passes) = (Vec::new(), Vec::new(), true, 0);
        for _ in 0..runs {
            let (g, perm, p) = gpu()?;
            let (c, cpu_perm) = cpu();
            same &= perm == cpu_perm;
            passes = p;
            gpus.push(g);
            cpus.push(c);
        }
        let (g, c) = (median(&mut gpus), median(&mut cpus));
        let ok = if same { "same permutation as the CPU" } else { "PERMUTATION DIFFERS" };
        println!("{name:18} GPU {g:8.1} ms  CPU {c:8.1} ms  {:5.2}x  sort_passes {passes:2}  {ok}", g / c);
    }
    if std::env::var_os("SKIP_BITONIC").is_none() && wanted("bitonic32") {
        let bitonic = BitonicSort::new(ctx)?;
        let run = || -> Res<f64> {
            let kb = storage_init(ctx, "keys", &random);
            let vb = storage_init(ctx, "values", &iota);
            let mut timer = PassTimer::new(ctx);
            bitonic.sort_pairs32(ctx, &mut timer, SortPairs32 { keys: &kb, values: &vb }, n as u32)?;
            Ok(timer.finish()?.iter().map(|(_, ms, _)| ms).sum())
        };
        run()?;
        println!("bitonic32    GPU {:8.1} ms (one run)", run()?);
    }
    Ok(())
}

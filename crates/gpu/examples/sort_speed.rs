//! GPU radix and bitonic sorts against the CPU radix sorts on 16,777,216
//! random `(key, index)` pairs, in the same run:
//! `cargo run --release -p rayorder-gpu --example sort_speed [n]`.
//!
//! GPU times are the timer's (timestamp queries when the device has them),
//! after one warm-up run of each sort; CPU times are wall times. The radix
//! sorts run `RUNS` times (default 5) alternating GPU and CPU, and the
//! ratio is of the medians, so load on a shared machine hits both sides.

use rayorder_core::sort::{par_radix_sort_pairs32, radix_sort_pairs32};
use rayorder_gpu::kernel::{read_buffer, storage_init, PassTimer};
use rayorder_gpu::passes::bitonic::BitonicSort;
use rayorder_gpu::passes::radix::RadixSort;
use rayorder_gpu::passes::SortPairs32;
use rayorder_gpu::GpuContext;
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let n: usize = std::env::args().nth(1).map(|a| a.parse()).transpose()?.unwrap_or(1 << 24);
    let ctx = GpuContext::new()?;
    println!("device: {}; {n} pairs", ctx.adapter_description());
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let keys: Vec<u32> = (0..n)
        .map(|_| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 32) as u32
        })
        .collect();
    let values: Vec<u32> = (0..n as u32).collect();

    let mut cpu_k = keys.clone();
    let mut cpu_v = values.clone();
    let t = Instant::now();
    par_radix_sort_pairs32(&mut cpu_k, &mut cpu_v);
    let cpu_par_ms = t.elapsed().as_secs_f64() * 1e3;
    let (mut k2, mut v2) = (keys.clone(), values.clone());
    let t = Instant::now();
    par_radix_sort_pairs32(&mut k2, &mut v2);
    let cpu_par_ms = cpu_par_ms.min(t.elapsed().as_secs_f64() * 1e3);
    let (mut k2, mut v2) = (keys.clone(), values.clone());
    let t = Instant::now();
    radix_sort_pairs32(&mut k2, &mut v2);
    let cpu_seq_ms = t.elapsed().as_secs_f64() * 1e3;

    // RADIX_RUN overrides the items per lane (tuning).
    let run = std::env::var("RADIX_RUN").ok().and_then(|r| r.parse().ok()).unwrap_or(rayorder_gpu::passes::radix::RUN);
    let radix = RadixSort::with_run(&ctx, run)?;
    let radix_unchecked = RadixSort::with_options(&ctx, run, false)?;
    let bitonic = BitonicSort::new(&ctx)?;
    let run_gpu = |which: &str| -> Result<(f64, f64, Vec<u32>), Box<dyn std::error::Error>> {
        let kb = storage_init(&ctx, "keys", &keys);
        let vb = storage_init(&ctx, "values", &values);
        let mut timer = PassTimer::new(&ctx);
        let t = Instant::now();
        match which {
            "radix" => radix.sort_pairs32(&ctx, &mut timer, SortPairs32 { keys: &kb, values: &vb }, n as u32)?,
            "radix-nobc" => {
                radix_unchecked.sort_pairs32(&ctx, &mut timer, SortPairs32 { keys: &kb, values: &vb }, n as u32)?
            }
            _ => bitonic.sort_pairs32(&ctx, &mut timer, SortPairs32 { keys: &kb, values: &vb }, n as u32)?,
        }
        let times = timer.finish()?;
        let wall = t.elapsed().as_secs_f64() * 1e3;
        let gpu: f64 = times.iter().map(|(_, ms, _)| ms).sum();
        Ok((gpu, wall, read_buffer(&ctx, &vb, n)?))
    };
    let skip_bitonic = std::env::var_os("SKIP_BITONIC").is_some();
    let runs: usize = std::env::var("RUNS").ok().and_then(|r| r.parse().ok()).unwrap_or(5).max(1);
    // radix-nobc: the same sort without shader bounds checks (for comparison).
    for which in ["radix", "radix-nobc", "bitonic"] {
        if which == "bitonic" && skip_bitonic {
            continue;
        }
        run_gpu(which)?; // warm-up
        let runs = if which == "bitonic" { 1 } else { runs };
        let (mut gpus, mut walls, mut cpus) = (Vec::new(), Vec::new(), Vec::new());
        let mut same = true;
        for _ in 0..runs {
            let (gpu, wall, perm) = run_gpu(which)?;
            same &= perm == cpu_v;
            gpus.push(gpu);
            walls.push(wall);
            let (mut k2, mut v2) = (keys.clone(), values.clone());
            let t = Instant::now();
            par_radix_sort_pairs32(&mut k2, &mut v2);
            cpus.push(t.elapsed().as_secs_f64() * 1e3);
        }
        let (gpu, wall, cpu) = (median(&mut gpus), median(&mut walls), median(&mut cpus));
        let ok = if same { "same permutation as the CPU" } else { "PERMUTATION DIFFERS" };
        println!(
            "GPU {which:8}: {gpu:9.1} ms (timer), {wall:9.1} ms wall; {:5.2}x CPU par radix ({cpu:.1} ms), medians of {runs}; {ok}",
            gpu / cpu
        );
    }
    println!("CPU par_radix_sort_pairs32: {cpu_par_ms:9.1} ms (best of 2 before the GPU runs)");
    println!("CPU radix_sort_pairs32:     {cpu_seq_ms:9.1} ms");
    Ok(())
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

//! The trace benchmarks of `benches/passes.rs`: closest hit and any hit
//! over the city BVH in every layout ([`BvhLayout::ALL`]), each group's
//! functions `gpu_<layout>` and `cpu_<layout>` (e.g. `gpu_cwbvh`,
//! `cpu_bvh2`).

use super::{gpu_time, group, size_label, sum_iters, upload_batches, Config, Data, BATCH};
use criterion::{BenchmarkId, Criterion, Throughput};
use rayorder::core::layout::PrimaryHit;
use rayorder::core::passes;
use rayorder::core::settings::{BvhLayout, Intersector};
use rayorder::gpu::kernel::storage;
use rayorder::gpu::passes::trace::{AnyHit, AnyHitLinear, ClosestHit, ClosestHitBuffers, GpuBvh};
use rayorder::gpu::GpuContext;

/// One layout's compiled passes and uploaded BVH (made on first use).
#[derive(Default)]
struct LayoutPasses {
    closest: Option<ClosestHit>,
    any: Option<AnyHit>,
    bvh: Option<GpuBvh>,
}

/// Closest hit of the primary rays of a square city frame with `n` pixels
/// and any hit of the frame's `n` AO ray slots in `static-1d` order
/// (`closest_hit.wgsl`, `any_hit.wgsl:linear` against
/// `rayorder_core::passes::closest_hit` / `any_hit`), per BVH layout.
/// Slots with `t_max = 0` (samples below the surface) count among the `n`
/// elements.
pub(super) fn bench_trace(c: &mut Criterion, cfg: &Config, gpu: Option<&GpuContext>, data: &mut Data) {
    let mut per_layout: Vec<LayoutPasses> = BvhLayout::ALL.iter().map(|_| LayoutPasses::default()).collect();
    for &n in &cfg.sizes {
        let label = size_label(n);
        let side = (n as f64).sqrt() as u32;
        let mut prim = None;
        let mut bufs = None;
        let mut cpu_hits = None;

        let mut g = group(c, "closest_hit");
        g.throughput(Throughput::Elements(n as u64));
        for (layout, passes_of) in BvhLayout::ALL.into_iter().zip(per_layout.iter_mut()) {
            if let Some(ctx) = gpu {
                g.bench_function(BenchmarkId::new(format!("gpu_{layout}"), &label), |b| {
                    let pass = passes_of
                        .closest
                        .get_or_insert_with(|| ClosestHit::new(ctx, layout).expect("closest_hit compiles"));
                    let city = data.city();
                    let bvh = passes_of
                        .bvh
                        .get_or_insert_with(|| GpuBvh::upload(ctx, city.bvh(layout)).expect("the BVH uploads"));
                    let rays = prim.get_or_insert_with(|| city.primary_rays(side));
                    let (batches, hits) = &*bufs.get_or_insert_with(|| {
                        let hit_bytes = n.min(BATCH) * std::mem::size_of::<PrimaryHit>();
                        (upload_batches(ctx, rays), storage(ctx, "bench hits", hit_bytes as u64))
                    });
                    b.iter_custom(|iters| {
                        sum_iters(iters, || {
                            gpu_time(ctx, |t| {
                                for (rays, count) in batches {
                                    let (bvh_nodes, bvh_tris) = (bvh.nodes(), bvh.triangles());
                                    let b = ClosestHitBuffers { bvh_nodes, bvh_tris, rays, hits };
                                    pass.record(ctx, t, b, *count, Intersector::default())?;
                                }
                                Ok(())
                            })
                        })
                    })
                });
            }
            g.bench_function(BenchmarkId::new(format!("cpu_{layout}"), &label), |b| {
                let city = data.city();
                let rays = prim.get_or_insert_with(|| city.primary_rays(side));
                let hits = cpu_hits.get_or_insert_with(|| vec![PrimaryHit::NONE; n]);
                let bvh = city.bvh(layout).view();
                b.iter(|| passes::closest_hit(bvh, rays, hits))
            });
        }
        g.finish();
        // The primary rays and their GPU copies are not needed past here.
        drop((prim, bufs, cpu_hits));
        let mut bufs = None;
        let mut cpu_occluded = None;

        let mut g = group(c, "any_hit");
        g.throughput(Throughput::Elements(n as u64));
        for (layout, passes_of) in BvhLayout::ALL.into_iter().zip(per_layout.iter_mut()) {
            if let Some(ctx) = gpu {
                g.bench_function(BenchmarkId::new(format!("gpu_{layout}"), &label), |b| {
                    let pass = passes_of.any.get_or_insert_with(|| AnyHit::new(ctx, layout).expect("any_hit compiles"));
                    let bvh = passes_of
                        .bvh
                        .get_or_insert_with(|| GpuBvh::upload(ctx, data.city().bvh(layout)).expect("the BVH uploads"));
                    let (batches, occluded) = &*bufs.get_or_insert_with(|| {
                        let bytes = (n.min(BATCH) * 4) as u64;
                        (upload_batches(ctx, &data.ao(n).rays), storage(ctx, "bench occluded", bytes))
                    });
                    b.iter_custom(|iters| {
                        sum_iters(iters, || {
                            gpu_time(ctx, |t| {
                                for (rays, count) in batches {
                                    let (bvh_nodes, bvh_tris) = (bvh.nodes(), bvh.triangles());
                                    let b = AnyHitLinear { bvh_nodes, bvh_tris, rays, occluded };
                                    pass.record_linear(ctx, t, b, *count, Intersector::default())?;
                                }
                                Ok(())
                            })
                        })
                    })
                });
            }
            g.bench_function(BenchmarkId::new(format!("cpu_{layout}"), &label), |b| {
                data.ao(n);
                let set = &data.ao[&n];
                let city = data.city.as_ref().expect("made with the AO rays");
                let occluded = cpu_occluded.get_or_insert_with(|| vec![2u32; n]);
                let bvh = city.bvh(layout).view();
                b.iter(|| passes::any_hit(bvh, &set.rays, occluded))
            });
        }
        g.finish();
    }
}

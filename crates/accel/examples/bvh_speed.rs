//! Build time and single-thread CPU traversal speed on a 350K-triangle
//! sphere. Run in release:
//!
//! ```text
//! cargo run --release -p rayorder-accel --example bvh_speed [TRIANGLES]
//! ```

use glam::Vec3;
use rayorder_accel::{Builder, Bvh};
use rayorder_core::bvh::Query;
use std::hint::black_box;
use std::time::Instant;

/// SplitMix64.
struct Rng(u64);

impl Rng {
    fn f32(&mut self) -> f32 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 40) as f32 / (1u64 << 24) as f32
    }
    fn unit(&mut self) -> Vec3 {
        loop {
            let v = Vec3::new(self.f32(), self.f32(), self.f32()) * 2.0 - Vec3::ONE;
            let l = v.length_squared();
            if l > 1e-4 && l <= 1.0 {
                return v / l.sqrt();
            }
        }
    }
}

// The test suite's mesh generators (the same latitude-longitude sphere).
#[path = "../tests/common/mod.rs"]
mod common;

/// A latitude-longitude unit sphere of `2 * n * (n - 1)` triangles.
fn sphere(n: usize) -> Vec<[Vec3; 3]> {
    common::sphere(n, n)
}

fn main() {
    let target: usize = std::env::args().nth(1).and_then(|s| s.parse().ok()).unwrap_or(350_000);
    let n = ((target as f64 / 2.0).sqrt().round() as usize).max(2);
    let tris = sphere(n);
    println!("sphere: {} triangles, rayon threads: {}", tris.len(), rayon::current_num_threads());

    let mut bvh = None;
    for run in 0..3 {
        let start = Instant::now();
        let built = Bvh::build_from_positions(&tris, Builder::Ploc).expect("build");
        let wall = start.elapsed().as_secs_f64() * 1e3;
        println!("build {run}: {wall:.1} ms wall, stats {:?}", built.stats());
        bvh = Some(built);
    }
    let bvh = bvh.expect("built");
    let median = Bvh::build_from_positions(&tris, Builder::Median).expect("median build");
    println!("median builder: {:?}", median.stats());

    let diag = (Vec3::splat(2.0)).length();
    let count = 1_000_000;
    let mut rng = Rng(1);
    // Origins uniform in the bounding box, uniform directions.
    let rays: Vec<(Vec3, Vec3)> =
        (0..count).map(|_| (Vec3::new(rng.f32(), rng.f32(), rng.f32()) * 2.0 - Vec3::ONE, rng.unit())).collect();

    for (label, b) in [("ploc", &bvh), ("median", &median)] {
        for (kind, t_max) in [("any-hit t_max = 0.1 diag", 0.1 * diag), ("any-hit t_max = inf", f32::INFINITY)] {
            let start = Instant::now();
            let mut hits = 0usize;
            for (o, d) in &rays {
                hits += b.traverse(&Query::any(black_box(*o), black_box(*d), t_max)).is_hit() as usize;
            }
            let s = start.elapsed().as_secs_f64();
            let mut visits = (0u64, 0u64);
            for (o, d) in rays.iter().take(100_000) {
                let c = b.traverse(&Query::any(*o, *d, t_max).counted()).counts;
                visits.0 += c.node_visits as u64;
                visits.1 += c.triangle_tests as u64;
            }
            println!(
                "{label} {kind}: {:.2} Mrays/s single-thread ({hits} of {count} hit, {:.1} nodes/ray, {:.1} triangles/ray)",
                count as f64 / s / 1e6,
                visits.0 as f64 / 100_000.0,
                visits.1 as f64 / 100_000.0
            );
        }
        let start = Instant::now();
        let mut hits = 0usize;
        for (o, d) in &rays {
            hits += b.traverse(&Query::closest(black_box(*o), black_box(*d))).is_hit() as usize;
        }
        let s = start.elapsed().as_secs_f64();
        let mut visits = (0u64, 0u64);
        for (o, d) in rays.iter().take(100_000) {
            let c = b.traverse(&Query::closest(*o, *d).counted()).counts;
            visits.0 += c.node_visits as u64;
            visits.1 += c.triangle_tests as u64;
        }
        println!(
            "{label} closest hit: {:.2} Mrays/s single-thread ({hits} of {count} hit, {:.1} nodes/ray, {:.1} triangles/ray)",
            count as f64 / s / 1e6,
            visits.0 as f64 / 100_000.0,
            visits.1 as f64 / 100_000.0
        );
    }
}

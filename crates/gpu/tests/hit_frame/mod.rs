//! Seeded hit points and buffers for the tests of the passes that read the
//! hit frame (`fused_passes.rs`, `origin_grid.rs`). Each file uses part of
//! it.
#![allow(dead_code)]

use glam::Vec3;
use rayorder_core::layout::HitPoint;
use rayorder_gpu::context::GpuContext;
use rayorder_gpu::kernel::{fill_noise, storage, storage_init};
use rayorder_gpu::passes::hit_keys::KeyWords;

/// A seeded generator (splitmix64).
pub struct Rng(pub u64);

impl Rng {
    pub fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    pub fn below(&mut self, n: u32) -> u32 {
        (((self.next() >> 32) * n as u64) >> 32) as u32
    }
    pub fn f(&mut self) -> f32 {
        (self.next() >> 40) as f32 / (1u64 << 24) as f32 * 2.0 - 1.0
    }
}

/// Hit points near and far from the origin (both branches of the origin
/// offset), normals at the Duff frame's poles, shading normals tilted off
/// the geometric one (samples below the surface).
pub fn random_points(n: usize, seed: u64) -> Vec<HitPoint> {
    let mut rng = Rng(seed);
    (0..n)
        .map(|i| {
            let scale = if i % 4 == 0 { 0.05 } else { 100.0 };
            let position = Vec3::new(rng.f(), rng.f(), rng.f()) * scale;
            let ng = match i % 11 {
                0 => Vec3::Z,
                1 => -Vec3::Z,
                _ => Vec3::new(rng.f(), rng.f(), rng.f() + 1e-3).normalize_or(Vec3::Z),
            };
            let ns = (ng + Vec3::new(rng.f(), rng.f(), rng.f()) * 0.6).normalize_or(ng);
            let ns = if ns.dot(ng) < 0.0 { -ns } else { ns };
            HitPoint {
                position: position.to_array(),
                pixel: rng.next() as u32,
                geometric_normal: ng.to_array(),
                material: 0,
                shading_normal: ns.to_array(),
                cos_view: 1.0,
            }
        })
        .collect()
}

/// A buffer holding `data`, at least one item.
pub fn init<T: bytemuck::Pod + Default>(ctx: &GpuContext, label: &str, data: &[T]) -> wgpu::Buffer {
    if data.is_empty() {
        storage_init(ctx, label, &[T::default()])
    } else {
        storage_init(ctx, label, data)
    }
}

/// `n` `u32`s (at least one) of noise.
pub fn noisy(ctx: &GpuContext, label: &str, n: usize, seed: u32) -> wgpu::Buffer {
    let b = storage(ctx, label, (n.max(1) * 4) as u64);
    fill_noise(ctx, &b, seed);
    b
}

/// The outputs of a key pass over `slots` slots, filled with noise: one
/// key word (or six, `wide`) and the values.
pub fn key_outputs(ctx: &GpuContext, wide: bool, slots: usize) -> (Vec<wgpu::Buffer>, wgpu::Buffer) {
    let words = (0..if wide { 6 } else { 1 }).map(|w| noisy(ctx, "word", slots, w + 1)).collect();
    (words, noisy(ctx, "values", slots, 9))
}

/// `words` (one or six) as a key pass binds them.
pub fn key_words(w: &[wgpu::Buffer]) -> KeyWords<'_> {
    if w.len() == 6 {
        KeyWords::Six([&w[0], &w[1], &w[2], &w[3], &w[4], &w[5]])
    } else {
        KeyWords::One(&w[0])
    }
}

//! Every GPU pass against its CPU twin in `rayorder_core`, on lavapipe in
//! CI. Inputs are seeded; output buffers are filled with noise before the
//! pass so that no pass relies on zeroed memory. Integer outputs must be
//! equal; float outputs within stated tolerances.

use rayorder_core::camera::Camera;
use rayorder_core::layout::AoRay;
use rayorder_core::tile::TileRect;
use rayorder_gpu::context::test_context;
use rayorder_gpu::kernel::{fill_noise, read_buffer, storage, PassTimer};
use rayorder_gpu::passes::primary::{PrimaryRays, PrimaryRaysBuffers};

/// Image sizes around the work group (256), up to a ray buffer of exactly
/// one 128 MiB storage binding (2048 x 2048 x 32 bytes).
const SIZES: &[(u32, u32)] = &[(1, 1), (255, 1), (16, 16), (257, 1), (37, 29), (2048, 2048)];

#[test]
fn primary_rays_match_the_cpu_twin() {
    let Some(ctx) = test_context() else { return };
    let pass = PrimaryRays::new(&ctx).unwrap();
    let camera =
        Camera { eye: glam::Vec3::new(1.0, 2.0, 3.0), target: glam::Vec3::ZERO, up: glam::Vec3::Y, vfov_deg: 50.0 };
    // The whole frame, and a tile inside it (extension E6): the
    // tile's rays are the frame's rays of its pixels.
    let tiles = |w: u32, h: u32| {
        let mut t = vec![TileRect::whole(w, h)];
        if w > 2 && h > 2 {
            t.push(TileRect { x: w / 3, y: h / 2, width: w - w / 3 - 1, height: h - h / 2 });
        }
        t
    };
    for &(w, h) in SIZES {
        for tile in tiles(w, h) {
            let basis = camera.basis(w, h).unwrap();
            let n = tile.pixels() as usize;
            let rays = storage(&ctx, "rays", (n * std::mem::size_of::<AoRay>()) as u64);
            fill_noise(&ctx, &rays, w ^ h);
            let mut timer = PassTimer::new(&ctx);
            pass.record(&ctx, &mut timer, (&basis, &tile), PrimaryRaysBuffers { rays: &rays });
            timer.finish().unwrap();
            let gpu: Vec<AoRay> = read_buffer(&ctx, &rays, n).unwrap();
            let mut cpu = vec![AoRay::default(); n];
            rayorder_core::passes::primary_rays(&basis, &tile, &mut cpu);
            let exact = gpu.iter().zip(&cpu).filter(|(g, c)| g.dir == c.dir).count();
            eprintln!("{w}x{h}, tile {tile}: {exact} of {n} directions bit-identical");
            for (i, (g, c)) in gpu.iter().zip(&cpu).enumerate() {
                let (x, y) = (tile.x + i as u32 % tile.width, tile.y + i as u32 / tile.width);
                assert_eq!((g.hit, c.hit), (y * w + x, y * w + x), "{w}x{h} ray {i}: the frame pixel index");
                assert_eq!(g.origin, c.origin);
                assert!(g.t_max.is_infinite());
                // Directions: a few ulps (WGSL's normalize may differ in the last bits).
                let d = (g.dir() - c.dir()).length();
                assert!(d < 4e-7, "{w}x{h} ray {i}: direction differs by {d}");
            }
        }
    }
}

//! The frame's AO rays made by the CPU twins (primary rays, closest hit,
//! compaction, hit points, AO ray generation; spec sections 3-4), shared
//! by the trace examples so that each traces the same rays.

use rayorder_accel::SceneBvh;
use rayorder_core::camera::Camera;
use rayorder_core::layout::{AoParams, AoRay, HitPoint, PrimaryHit};
use rayorder_core::passes;
use rayorder_core::sampling::halton_table;
use rayorder_scene::Scene;

/// The AO rays of `scene` seen from `camera` at `(width, height, spp)`,
/// scrambled (Cranley-Patterson) or not, in slot order, the radius 0.1 of
/// the scene's diagonal.
pub fn ao_rays(
    scene: &Scene,
    camera: &Camera,
    bvh: &SceneBvh,
    size: (u32, u32, u32),
    scramble: bool,
) -> Result<Vec<AoRay>, Box<dyn std::error::Error>> {
    let (width, height, spp) = size;
    let basis = camera.basis(width, height)?;
    let pixels = (width * height) as usize;
    let mut prim = vec![AoRay::default(); pixels];
    passes::primary_rays(&basis, &rayorder_core::tile::TileRect::whole(basis.width, basis.height), &mut prim);
    let mut hits = vec![PrimaryHit::NONE; pixels];
    passes::closest_hit(bvh.view(), &prim, &mut hits);
    let mut hit_of_pixel = vec![0u32; pixels];
    let mut hit_pixels = Vec::new();
    let hit_count = passes::compact_hits(&hits, &mut hit_of_pixel, &mut hit_pixels);
    let mut points = vec![HitPoint::default(); hit_count as usize];
    passes::hit_points(&rayorder_scene::records::surface_triangles(scene), &hits, &prim, &hit_pixels, &mut points);
    let params = AoParams { spp, scramble: scramble as u32, radius: 0.1 * scene.bounds().diagonal(), hit_count };
    let mut rays = vec![AoRay::default(); hit_count as usize * spp as usize];
    passes::ao_ray_gen(&params, &halton_table(spp), &points, &mut rays);
    Ok(rays)
}

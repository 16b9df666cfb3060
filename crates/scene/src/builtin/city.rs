//! `city`: a stand-in for the paper's Serpentine City (Costa et al.,
//! section 5 and figure 2; 138.63 K triangles): blocks and towers on a
//! ground plane, seen from above at an angle, with much empty sky. The paper
//! notes that in this scene "a lot of the screen space is an empty
//! background" and that the geometry is made of closed shapes, so AO rays
//! are fairly coherent; both properties are what this scene reproduces.
//!
//! Layout: a street grid of square blocks on a ground plane. Each block is
//! a raised sidewalk slab cut into lots by random guillotine splits; each
//! lot holds one building whose height falls off with distance from the
//! downtown centre. Buildings are boxes with tessellated facades (one quad
//! per window bay and storey, which is where most triangles go), some with
//! setbacks, some towers on podiums with spires, low houses with gabled
//! roofs, and rooftop boxes (plant rooms, tanks).

use super::geom::{steps, Mesh};
use super::rng::Pcg32;
use crate::{Material, Scene, SceneError};
use glam::Vec3;
use rayorder_core::camera::Camera;

/// Blocks per side of the street grid.
const BLOCKS: i32 = 8;
/// Side of a block (sidewalk slab), metres.
const BLOCK: f32 = 52.0;
/// Street width between blocks, metres.
const STREET: f32 = 14.0;
/// Storey height, metres: one facade cell row per storey.
const STOREY: f32 = 3.6;
/// Window bay width, metres: one facade cell column per bay.
const BAY: f32 = 4.25;
/// Sidewalk slab height, metres.
const CURB: f32 = 0.25;

const M_STREET: u32 = 0;
const M_SIDEWALK: u32 = 1;
const M_ROOF: u32 = 2;
/// Facade materials start here (several, picked per building).
const M_FACADE: u32 = 3;
const FACADES: u32 = 5;

fn materials() -> Vec<Material> {
    let m = |name: &str, c: [f32; 3]| Material { name: name.into(), base_color: c, base_color_texture: None };
    vec![
        m("street", [0.18, 0.18, 0.19]),
        m("sidewalk", [0.55, 0.54, 0.52]),
        m("roof", [0.35, 0.34, 0.33]),
        m("concrete", [0.70, 0.69, 0.66]),
        m("brick", [0.55, 0.30, 0.22]),
        m("glass", [0.32, 0.42, 0.52]),
        m("sandstone", [0.76, 0.66, 0.50]),
        m("white-stucco", [0.85, 0.84, 0.80]),
    ]
}

/// Half the width of the whole city (blocks and streets), metres.
fn half_extent() -> f32 {
    (BLOCKS as f32 * BLOCK + (BLOCKS - 1) as f32 * STREET) * 0.5
}

/// The default camera: elevated and oblique, from the south-east corner,
/// looking a little below the city centre so the skyline sits in the middle
/// of the frame and the upper part is sky.
pub(crate) fn camera() -> Camera {
    let h = half_extent();
    Camera {
        eye: Vec3::new(1.25 * h, 0.62 * h, 1.55 * h),
        target: Vec3::new(-0.05 * h, 0.02 * h, -0.05 * h),
        up: Vec3::Y,
        vfov_deg: 45.0,
    }
}

/// A box building with a window-grid facade: cells sized to storeys and bays.
fn facade_box(mesh: &mut Mesh, min: Vec3, max: Vec3, material: u32) {
    let size = max - min;
    let nx = (size.x / BAY).round().max(1.0) as u32;
    let nz = (size.z / BAY).round().max(1.0) as u32;
    let ny = (size.y / STOREY).round().max(1.0) as u32;
    mesh.grid_box(min, max, [nx, ny, nz], false, material);
}

/// A few rooftop boxes (plant rooms, water tanks) on a flat roof.
fn rooftop(mesh: &mut Mesh, rng: &mut Pcg32, min: Vec3, max: Vec3) {
    let size = max - min;
    if size.x < 6.0 || size.z < 6.0 {
        return;
    }
    for _ in 0..rng.range_u32(0, 3) {
        let w = rng.range(1.5, (size.x * 0.3).min(6.0));
        let d = rng.range(1.5, (size.z * 0.3).min(6.0));
        let x = rng.range(min.x + 1.0, max.x - 1.0 - w);
        let z = rng.range(min.z + 1.0, max.z - 1.0 - d);
        let h = rng.range(1.5, 4.0);
        mesh.cuboid(Vec3::new(x, max.y, z), Vec3::new(x + w, max.y + h, z + d), false, M_ROOF);
    }
}

/// A gabled roof over the box `min..max` (ridge along the longer side).
fn gable(mesh: &mut Mesh, min: Vec3, max: Vec3, rise: f32) {
    let y0 = max.y;
    let y1 = max.y + rise;
    if max.x - min.x >= max.z - min.z {
        let zm = (min.z + max.z) * 0.5;
        let xs = steps(min.x, max.x, ((max.x - min.x) / BAY).round().max(1.0) as u32);
        for w in xs.windows(2) {
            let (xa, xb) = (w[0], w[1]);
            mesh.quad(
                Vec3::new(xa, y0, max.z),
                Vec3::new(xb, y0, max.z),
                Vec3::new(xb, y1, zm),
                Vec3::new(xa, y1, zm),
                M_ROOF,
            );
            mesh.quad(
                Vec3::new(xb, y0, min.z),
                Vec3::new(xa, y0, min.z),
                Vec3::new(xa, y1, zm),
                Vec3::new(xb, y1, zm),
                M_ROOF,
            );
        }
        mesh.tri(Vec3::new(max.x, y0, max.z), Vec3::new(max.x, y0, min.z), Vec3::new(max.x, y1, zm), M_ROOF);
        mesh.tri(Vec3::new(min.x, y0, min.z), Vec3::new(min.x, y0, max.z), Vec3::new(min.x, y1, zm), M_ROOF);
    } else {
        let xm = (min.x + max.x) * 0.5;
        let zs = steps(min.z, max.z, ((max.z - min.z) / BAY).round().max(1.0) as u32);
        for w in zs.windows(2) {
            let (za, zb) = (w[0], w[1]);
            mesh.quad(
                Vec3::new(max.x, y0, zb),
                Vec3::new(max.x, y0, za),
                Vec3::new(xm, y1, za),
                Vec3::new(xm, y1, zb),
                M_ROOF,
            );
            mesh.quad(
                Vec3::new(min.x, y0, za),
                Vec3::new(min.x, y0, zb),
                Vec3::new(xm, y1, zb),
                Vec3::new(xm, y1, za),
                M_ROOF,
            );
        }
        mesh.tri(Vec3::new(min.x, y0, max.z), Vec3::new(max.x, y0, max.z), Vec3::new(xm, y1, max.z), M_ROOF);
        mesh.tri(Vec3::new(max.x, y0, min.z), Vec3::new(min.x, y0, min.z), Vec3::new(xm, y1, min.z), M_ROOF);
    }
}

/// One building on the lot `min..max` (xz; `min.y` is the slab top),
/// `height` metres tall.
fn building(mesh: &mut Mesh, rng: &mut Pcg32, min: Vec3, max: Vec3, height: f32) {
    let facade = M_FACADE + rng.range_u32(0, FACADES - 1);
    let y0 = min.y;
    let size = max - min;
    if height < 13.0 && rng.chance(0.6) {
        // A low house: a box and a gabled roof.
        let top = Vec3::new(max.x, y0 + height, max.z);
        facade_box(mesh, min, top, facade);
        gable(mesh, min, top, rng.range(2.0, 4.5));
    } else if height > 55.0 && size.x > 18.0 && size.z > 18.0 {
        // A tower on a podium, crowned with a spire or a plant room.
        let podium = STOREY * rng.range_u32(2, 4) as f32;
        facade_box(mesh, min, Vec3::new(max.x, y0 + podium, max.z), facade);
        let inset = Vec3::new(size.x * rng.range(0.12, 0.25), 0.0, size.z * rng.range(0.12, 0.25));
        let tmin = Vec3::new(min.x + inset.x, y0 + podium, min.z + inset.z);
        let tmax = Vec3::new(max.x - inset.x, y0 + height, max.z - inset.z);
        let tower = M_FACADE + 2; // glass
        facade_box(mesh, tmin, tmax, tower);
        let c = (tmin + tmax) * 0.5;
        if rng.chance(0.5) {
            let r = (tmax.x - tmin.x).min(tmax.z - tmin.z) * 0.3;
            mesh.cone(Vec3::new(c.x, tmax.y, c.z), Vec3::new(c.x, tmax.y + height * 0.25, c.z), r, 4, M_ROOF);
        } else {
            let s = (tmax - tmin) * 0.3;
            mesh.cuboid(
                Vec3::new(c.x - s.x, tmax.y, c.z - s.z),
                Vec3::new(c.x + s.x, tmax.y + 5.0, c.z + s.z),
                false,
                M_ROOF,
            );
        }
    } else {
        // A block with up to two setbacks.
        let tiers = if height > 25.0 { rng.range_u32(1, 3) } else { 1 };
        let mut lo = min;
        let mut hi = Vec3::new(max.x, y0, max.z);
        let mut remaining = height;
        for t in 0..tiers {
            let last = t + 1 == tiers;
            let h = if last { remaining } else { (remaining * rng.range(0.45, 0.7)).max(STOREY) };
            hi.y = lo.y + h;
            facade_box(mesh, lo, hi, facade);
            remaining -= h;
            if last || remaining < STOREY {
                rooftop(mesh, rng, lo, hi);
                break;
            }
            let s = hi - lo;
            let dx = s.x * rng.range(0.08, 0.2);
            let dz = s.z * rng.range(0.08, 0.2);
            lo = Vec3::new(lo.x + dx, hi.y, lo.z + dz);
            hi = Vec3::new(hi.x - dx, hi.y, hi.z - dz);
        }
    }
}

/// Splits the lot `min..max` (xz) into smaller lots by random guillotine
/// cuts, so that footprints vary.
fn split_lots(rng: &mut Pcg32, min: [f32; 2], max: [f32; 2], depth: u32, out: &mut Vec<([f32; 2], [f32; 2])>) {
    let w = max[0] - min[0];
    let d = max[1] - min[1];
    if depth == 0 || (w < 16.0 && d < 16.0) {
        out.push((min, max));
        return;
    }
    let axis = if w > d * 1.3 {
        0
    } else if d > w * 1.3 {
        1
    } else {
        rng.range_u32(0, 1) as usize
    };
    let cut = min[axis] + (max[axis] - min[axis]) * rng.range(0.35, 0.65);
    let mut a_max = max;
    a_max[axis] = cut;
    let mut b_min = min;
    b_min[axis] = cut;
    split_lots(rng, min, a_max, depth - 1, out);
    split_lots(rng, b_min, max, depth - 1, out);
}

/// Builds the scene.
pub(crate) fn build() -> Result<Scene, SceneError> {
    let mut rng = Pcg32::new(0x5e7e_171e, 1);
    let mut mesh = Mesh::default();
    let h = half_extent();

    // Ground: the streets and a margin around the outer blocks wide enough
    // that the default camera sees ground, not background, at the bottom of
    // the frame; a coarse grid so no triangle is huge next to the buildings.
    let g = h * 1.5;
    let gs = steps(-g, g, 16);
    for k in 0..16 {
        for i in 0..16 {
            let (xa, xb, za, zb) = (gs[i], gs[i + 1], gs[k], gs[k + 1]);
            mesh.quad(
                Vec3::new(xa, 0.0, zb),
                Vec3::new(xb, 0.0, zb),
                Vec3::new(xb, 0.0, za),
                Vec3::new(xa, 0.0, za),
                M_STREET,
            );
        }
    }

    let centre_falloff = h * 0.55;
    for bz in 0..BLOCKS {
        for bx in 0..BLOCKS {
            let x0 = -h + bx as f32 * (BLOCK + STREET);
            let z0 = -h + bz as f32 * (BLOCK + STREET);
            mesh.cuboid(Vec3::new(x0, 0.0, z0), Vec3::new(x0 + BLOCK, CURB, z0 + BLOCK), false, M_SIDEWALK);
            let centre = Vec3::new(x0 + BLOCK * 0.5, 0.0, z0 + BLOCK * 0.5);
            // Downtown is off-centre, so the skyline is not symmetric.
            let dist = (centre - Vec3::new(-0.15 * h, 0.0, -0.1 * h)).length() / centre_falloff;
            let mean = 12.0 + 110.0 * (-dist * dist).exp();
            let mut lots = Vec::new();
            let margin = 2.5;
            split_lots(&mut rng, [x0 + margin, z0 + margin], [x0 + BLOCK - margin, z0 + BLOCK - margin], 3, &mut lots);
            for (lmin, lmax) in lots {
                if rng.chance(0.07) {
                    continue; // an empty lot (a courtyard or car park)
                }
                // Gaps between neighbouring buildings.
                let gap = rng.range(0.8, 2.0);
                let min = Vec3::new(lmin[0] + gap, CURB, lmin[1] + gap);
                let max = Vec3::new(lmax[0] - gap, CURB, lmax[1] - gap);
                if max.x - min.x < 4.0 || max.z - min.z < 4.0 {
                    continue;
                }
                let height = (mean * rng.range(0.5, 1.5)).max(STOREY * 2.0);
                building(&mut mesh, &mut rng, min, max, height);
            }
        }
    }

    let mut scene = Scene::from_triangles("city", "builtin:city", mesh.tris, materials())?;
    scene.camera = Some(camera());
    Ok(scene)
}

//! Small analytic scenes whose AO is known in closed form, for checking a
//! renderer against the spec (`docs/render-contract.md` section 4) rather than against
//! another renderer.
//!
//! - `plane`: an open, flat square and nothing else. Every AO ray leaves
//!   the plane upward (the spec casts no ray below the geometric surface),
//!   so nothing can occlude it: AO is exactly 1 at every hit pixel.
//! - `box-inside`: a closed box seen from inside. Every AO ray hits a wall
//!   within the box diagonal, so with a radius past the diagonal AO is
//!   exactly 0 at every pixel, and every pixel is a hit.
//! - `corner`: a floor and two walls meeting at right angles; AO falls off
//!   toward the edges and is lowest in the three-way corner.

use super::geom::{steps, Mesh};
use crate::{Material, Scene, SceneError};
use glam::Vec3;
use rayorder_core::camera::Camera;

/// Half the side of the `plane` square (it lies in `y = 0`).
pub(crate) const PLANE_HALF: f32 = 1.0;
/// Grid cells per side of the `plane` square (several triangles, so a BVH
/// over it has more than one leaf).
const PLANE_CELLS: u32 = 4;
/// The `box-inside` box.
pub(crate) const BOX_MIN: Vec3 = Vec3::new(-2.0, 0.0, -1.5);
/// The `box-inside` box.
pub(crate) const BOX_MAX: Vec3 = Vec3::new(2.0, 2.5, 1.5);
/// Side of the `corner` floor and walls.
pub(crate) const CORNER_SIDE: f32 = 2.0;

fn material(name: &str, c: [f32; 3]) -> Material {
    Material { name: name.into(), base_color: c, base_color_texture: None }
}

/// `plane` camera: above and in front of the square, looking down at its
/// centre at about 40 degrees, so the square covers the middle and lower
/// part of the frame with background around its far corners.
pub(crate) fn plane_camera() -> Camera {
    Camera { eye: Vec3::new(0.0, 1.4, 1.7), target: Vec3::new(0.0, 0.0, -0.3), up: Vec3::Y, vfov_deg: 45.0 }
}

/// `box-inside` camera: inside the box near one lower corner, looking
/// toward the opposite upper corner, so that every pixel sees a wall, the
/// floor or the ceiling.
pub(crate) fn box_camera() -> Camera {
    Camera { eye: Vec3::new(1.2, 0.9, 0.8), target: Vec3::new(-2.0, 1.9, -1.5), up: Vec3::Y, vfov_deg: 70.0 }
}

/// `corner` camera: outside, in front of and above the open side, looking
/// into the corner where the three faces meet.
pub(crate) fn corner_camera() -> Camera {
    Camera { eye: Vec3::new(3.4, 2.8, 3.4), target: Vec3::new(0.8, 0.6, 0.8), up: Vec3::Y, vfov_deg: 45.0 }
}

/// Builds `plane`.
pub(crate) fn plane() -> Result<Scene, SceneError> {
    let mut mesh = Mesh::default();
    let s = steps(-PLANE_HALF, PLANE_HALF, PLANE_CELLS);
    for k in 0..PLANE_CELLS as usize {
        for i in 0..PLANE_CELLS as usize {
            let (xa, xb, za, zb) = (s[i], s[i + 1], s[k], s[k + 1]);
            mesh.quad(
                Vec3::new(xa, 0.0, zb),
                Vec3::new(xb, 0.0, zb),
                Vec3::new(xb, 0.0, za),
                Vec3::new(xa, 0.0, za),
                0,
            );
        }
    }
    let mut scene = Scene::from_triangles("plane", "builtin:plane", mesh.tris, vec![material("plane", [0.8; 3])])?;
    scene.camera = Some(plane_camera());
    Ok(scene)
}

/// Builds `box-inside`: 12 triangles, two per face, every shared edge made
/// of the same corner values so that the box is closed.
pub(crate) fn box_inside() -> Result<Scene, SceneError> {
    let mut mesh = Mesh::default();
    // Floor, walls and ceiling in different colours so a shaded image shows
    // which face is which.
    let (lo, hi) = (BOX_MIN, BOX_MAX);
    let c = |x: bool, y: bool, z: bool| {
        Vec3::new(if x { hi.x } else { lo.x }, if y { hi.y } else { lo.y }, if z { hi.z } else { lo.z })
    };
    // Wound so that the front faces point into the box (where the camera is).
    mesh.quad(c(false, false, false), c(false, false, true), c(true, false, true), c(true, false, false), 0); // floor
    mesh.quad(c(false, true, false), c(true, true, false), c(true, true, true), c(false, true, true), 1); // ceiling
    mesh.quad(c(false, false, false), c(true, false, false), c(true, true, false), c(false, true, false), 2); // back z-
    mesh.quad(c(false, false, true), c(false, true, true), c(true, true, true), c(true, false, true), 2); // front z+
    mesh.quad(c(false, false, false), c(false, true, false), c(false, true, true), c(false, false, true), 3); // left x-
    mesh.quad(c(true, false, false), c(true, false, true), c(true, true, true), c(true, true, false), 3); // right x+
    let materials = vec![
        material("floor", [0.60, 0.55, 0.50]),
        material("ceiling", [0.85, 0.85, 0.85]),
        material("wall-z", [0.70, 0.45, 0.40]),
        material("wall-x", [0.40, 0.50, 0.70]),
    ];
    let mut scene = Scene::from_triangles("box-inside", "builtin:box-inside", mesh.tris, materials)?;
    scene.camera = Some(box_camera());
    Ok(scene)
}

/// Builds `corner`: the floor `y = 0` over `[0, 2] x [0, 2]` and the walls
/// `x = 0` and `z = 0` over the same span, two triangles each.
pub(crate) fn corner() -> Result<Scene, SceneError> {
    let mut mesh = Mesh::default();
    let s = CORNER_SIDE;
    // Front faces toward the open octant (+x, +y, +z), where the camera is.
    mesh.quad(Vec3::ZERO, Vec3::new(0.0, 0.0, s), Vec3::new(s, 0.0, s), Vec3::new(s, 0.0, 0.0), 0); // floor
    mesh.quad(Vec3::ZERO, Vec3::new(0.0, s, 0.0), Vec3::new(0.0, s, s), Vec3::new(0.0, 0.0, s), 1); // wall x = 0
    mesh.quad(Vec3::ZERO, Vec3::new(s, 0.0, 0.0), Vec3::new(s, s, 0.0), Vec3::new(0.0, s, 0.0), 2); // wall z = 0
    let materials = vec![
        material("floor", [0.75, 0.72, 0.65]),
        material("wall-x", [0.55, 0.65, 0.80]),
        material("wall-z", [0.80, 0.60, 0.55]),
    ];
    let mut scene = Scene::from_triangles("corner", "builtin:corner", mesh.tris, materials)?;
    scene.camera = Some(corner_camera());
    Ok(scene)
}

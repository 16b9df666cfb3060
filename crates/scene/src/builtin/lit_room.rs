//! `lit-room`: a small lit and textured scene (spec extensions E1-E4), so
//! that shadow rays, lit shading and texture fetches run without files.
//!
//! An open room (floor, back wall, left wall) with a box and a pillar on
//! the floor, lit by a directional "sun" from the upper right and a point
//! light under the ceiling line, so each object casts two shadows. The
//! floor carries a procedural 8 x 8 checker texture (sRGB bytes) repeated
//! 4 x 4 times over it (UVs from 0 to 4, which exercises repeat wrapping);
//! the back wall has a 2 x 2 texture stretched once. Everything else is
//! untextured.

use super::geom::Mesh;
use crate::{Light, Material, Scene, SceneError, Texture, Triangle};
use glam::{Vec2, Vec3};
use rayorder_core::camera::Camera;

/// Floor half-side (the floor is `[-H, H] x [-H, H]` at `y = 0`).
const HALF: f32 = 2.0;
/// Wall height.
const WALL: f32 = 2.0;
/// Checker texture side in texels.
const CHECKER: u32 = 8;

/// The default camera: in front of the room, looking into the corner.
pub(crate) fn camera() -> Camera {
    Camera { eye: Vec3::new(2.6, 2.4, 4.6), target: Vec3::new(-0.3, 0.4, -0.5), up: Vec3::Y, vfov_deg: 45.0 }
}

/// The two lights: a directional sun and a point light.
pub(crate) fn lights() -> Vec<Light> {
    let mut point = Light::point(Vec3::new(-0.8, 1.7, 0.9), 3.0, [1.0, 0.85, 0.7]);
    point.range = Some(8.0);
    vec![Light::directional(Vec3::new(-0.5, -1.0, -0.35), 2.5, [1.0, 1.0, 0.95]), point]
}

/// A quad with per-corner UVs, split as `Mesh::quad` splits.
fn quad_uv(mesh: &mut Mesh, p: [Vec3; 4], uv: [Vec2; 4], material: u32) {
    for (a, b, c) in [(0, 1, 2), (0, 2, 3)] {
        mesh.tris.push(Triangle {
            positions: [p[a], p[b], p[c]],
            normals: None,
            uvs: Some([uv[a], uv[b], uv[c]]),
            material,
        });
    }
}

/// An 8 x 8 checker of two sRGB colours.
fn checker() -> Texture {
    let (light, dark) = ([230u8, 220, 200, 255], [60u8, 70, 110, 255]);
    let mut rgba8 = Vec::with_capacity((CHECKER * CHECKER * 4) as usize);
    for y in 0..CHECKER {
        for x in 0..CHECKER {
            rgba8.extend_from_slice(if (x + y) % 2 == 0 { &light } else { &dark });
        }
    }
    Texture { name: "checker (procedural)".into(), width: CHECKER, height: CHECKER, rgba8 }
}

/// A 2 x 2 texture of four colours, stretched over the back wall.
fn quadrants() -> Texture {
    let rgba8 = [200u8, 80, 60, 255, 80, 160, 90, 255, 70, 110, 200, 255, 220, 200, 80, 255].to_vec();
    Texture { name: "quadrants (procedural)".into(), width: 2, height: 2, rgba8 }
}

/// Builds `lit-room`.
pub(crate) fn build() -> Result<Scene, SceneError> {
    let mut mesh = Mesh::default();
    let (h, w) = (HALF, WALL);
    let uv = |u: f32, v: f32| Vec2::new(u, v);
    // Floor, facing +y, UVs 0..4 (4 x 4 checker repeats).
    quad_uv(
        &mut mesh,
        [Vec3::new(-h, 0.0, -h), Vec3::new(-h, 0.0, h), Vec3::new(h, 0.0, h), Vec3::new(h, 0.0, -h)],
        [uv(0.0, 0.0), uv(0.0, 4.0), uv(4.0, 4.0), uv(4.0, 0.0)],
        0,
    );
    // Back wall z = -h, facing +z, the 2 x 2 texture once.
    quad_uv(
        &mut mesh,
        [Vec3::new(-h, 0.0, -h), Vec3::new(h, 0.0, -h), Vec3::new(h, w, -h), Vec3::new(-h, w, -h)],
        [uv(0.0, 1.0), uv(1.0, 1.0), uv(1.0, 0.0), uv(0.0, 0.0)],
        1,
    );
    // Left wall x = -h, facing +x, untextured.
    mesh.quad(Vec3::new(-h, 0.0, -h), Vec3::new(-h, w, -h), Vec3::new(-h, w, h), Vec3::new(-h, 0.0, h), 2);
    // A box and a pillar, untextured.
    mesh.cuboid(Vec3::new(-0.2, 0.0, -0.6), Vec3::new(0.6, 0.8, 0.2), false, 3);
    mesh.cuboid(Vec3::new(-1.2, 0.0, -1.3), Vec3::new(-0.9, 1.4, -1.0), false, 4);
    let materials = vec![
        Material { name: "floor (checker)".into(), base_color: [1.0; 3], base_color_texture: Some(0) },
        Material { name: "back wall (textured)".into(), base_color: [0.9; 3], base_color_texture: Some(1) },
        Material { name: "left wall".into(), base_color: [0.7, 0.7, 0.75], base_color_texture: None },
        Material { name: "box".into(), base_color: [0.8, 0.45, 0.3], base_color_texture: None },
        Material { name: "pillar".into(), base_color: [0.5, 0.7, 0.5], base_color_texture: None },
    ];
    let mut scene = Scene::from_triangles("lit-room", "builtin:lit-room", mesh.tris, materials)?;
    scene.textures = vec![checker(), quadrants()];
    scene.lights = lights();
    scene.camera = Some(camera());
    Ok(scene)
}

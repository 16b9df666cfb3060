//! `forest`: a stand-in for the paper's Fairy Forest (Costa et al.,
//! section 5 and figure 2; 173.98 K triangles). The paper singles this scene
//! out as the one that gains most from ray reordering because "geometry
//! covers the whole screen space" (every pixel casts AO rays) and it is not
//! a manifold: thin foliage makes AO rays incoherent. This scene reproduces
//! both: a gently undulating ground with grass tufts and many trees whose
//! crowns are clouds of small, randomly oriented, double-sided leaf quads
//! (two triangles, no thickness), seen from inside the forest looking
//! down-range so that no pixel sees the sky.

use super::geom::{steps, Mesh};
use super::rng::Pcg32;
use crate::{Material, Scene, SceneError};
use glam::{Quat, Vec3};
use rayorder_core::camera::Camera;

/// Half the side of the square ground, metres.
pub(crate) const GROUND_HALF: f32 = 70.0;
/// Ground grid cells per side.
const GROUND_CELLS: u32 = 100;
/// Spacing of the jittered grid the trees are placed on, metres.
const TREE_SPACING: f32 = 8.0;
/// Trees are kept this far (xz) from the eye so the lens is never inside a crown.
const EYE_CLEARANCE: f32 = 5.5;
/// Grass tufts (two crossed quads each).
const TUFTS: u32 = 2500;

const M_GROUND: u32 = 0;
const M_BARK: u32 = 1;
const M_LEAF: u32 = 2;
const M_LEAF_DARK: u32 = 3;
const M_GRASS: u32 = 4;

fn materials() -> Vec<Material> {
    let m = |name: &str, c: [f32; 3]| Material { name: name.into(), base_color: c, base_color_texture: None };
    vec![
        m("ground", [0.28, 0.22, 0.13]),
        m("bark", [0.30, 0.21, 0.13]),
        m("leaf", [0.22, 0.48, 0.14]),
        m("leaf-dark", [0.12, 0.33, 0.10]),
        m("grass", [0.32, 0.58, 0.18]),
    ]
}

/// Ground height at `(x, z)`: a few low-frequency sinusoids, at most about
/// 1.4 m either way. Smooth so that per-vertex normals are well defined.
pub(crate) fn ground_height(x: f32, z: f32) -> f32 {
    0.7 * (0.071 * x + 0.4).sin() * (0.083 * z - 0.2).cos()
        + 0.45 * (0.13 * x + 0.17 * z + 1.3).sin()
        + 0.2 * (0.29 * x - 0.23 * z + 0.5).sin()
}

/// The ground normal at `(x, z)` from the analytic gradient of [`ground_height`].
fn ground_normal(x: f32, z: f32) -> Vec3 {
    let dx = 0.7 * 0.071 * (0.071 * x + 0.4).cos() * (0.083 * z - 0.2).cos()
        + 0.45 * 0.13 * (0.13 * x + 0.17 * z + 1.3).cos()
        + 0.2 * 0.29 * (0.29 * x - 0.23 * z + 0.5).cos();
    let dz = -0.7 * 0.083 * (0.071 * x + 0.4).sin() * (0.083 * z - 0.2).sin()
        + 0.45 * 0.17 * (0.13 * x + 0.17 * z + 1.3).cos()
        - 0.2 * 0.23 * (0.29 * x - 0.23 * z + 0.5).cos();
    Vec3::new(-dx, 1.0, -dz).normalize()
}

/// The eye of the default camera.
fn eye() -> Vec3 {
    Vec3::new(2.0, ground_height(2.0, 45.0) + 7.5, 45.0)
}

/// The default camera: standing in the forest at about crown height,
/// looking down-range and downward by more than half the field of view, so
/// that even the top row of pixels looks below the horizon and every pixel
/// ends on leaves, trunks, grass or ground (no sky, as in the paper's view).
/// The ground reaches past where the frame's corner rays meet it for a 4:3
/// or 1:1 frame (the tests check this).
pub(crate) fn camera() -> Camera {
    let eye = eye();
    let pitch = 30.0_f32.to_radians();
    let yaw = 0.12_f32; // a little to the left of straight down -z
    let dir = Vec3::new(-yaw.sin() * pitch.cos(), -pitch.sin(), -yaw.cos() * pitch.cos());
    Camera { eye, target: eye + dir * 10.0, up: Vec3::Y, vfov_deg: 50.0 }
}

/// One leaf: a small double-sided quad (two triangles, no thickness) at
/// `centre`, randomly oriented.
fn leaf(mesh: &mut Mesh, rng: &mut Pcg32, centre: Vec3, size: f32, material: u32) {
    let normal = rng.unit_vector();
    let (u, v) = normal.any_orthonormal_pair();
    let ang = rng.range(0.0, std::f32::consts::TAU);
    let rot = Quat::from_axis_angle(normal, ang);
    let (u, v) = (rot * u * size * 0.5, rot * v * size * rng.range(0.3, 0.5));
    // A rhombus (a diamond-shaped leaf): tip, side, base, side; the width
    // is 30-50 % of the length.
    mesh.quad(centre + u, centre + v, centre - u, centre - v, material);
}

/// A cluster of `count` leaves in an ellipsoid of radii `radii` at `centre`.
fn crown(mesh: &mut Mesh, rng: &mut Pcg32, centre: Vec3, radii: Vec3, count: u32) {
    for _ in 0..count {
        // Uniform in the ball, then pushed toward the shell (a length L
        // becomes L^0.7), where real foliage is densest.
        let p = rng.in_unit_ball();
        let p = p * p.length().powf(-0.3).min(4.0);
        let material = if rng.chance(0.35) { M_LEAF_DARK } else { M_LEAF };
        let size = rng.range(0.35, 0.65);
        leaf(mesh, rng, centre + p * radii, size, material);
    }
}

/// One tree rooted at `base`: a leaning, tapered trunk, a few branches, and
/// leaf clusters at the branch tips and around the top of the trunk.
fn tree(mesh: &mut Mesh, rng: &mut Pcg32, base: Vec3) {
    let height = rng.range(5.5, 9.0);
    let radius = rng.range(0.16, 0.32);
    let lean = Vec3::new(rng.range(-0.08, 0.08), 1.0, rng.range(-0.08, 0.08)).normalize();
    let top = base + lean * height;
    // Start the trunk a little under the ground so that it never floats
    // above a dip of the terrain.
    let root = base - Vec3::Y * 0.3;
    let mid = base + lean * (height * 0.55) + Vec3::new(rng.range(-0.2, 0.2), 0.0, rng.range(-0.2, 0.2));
    let seam = rng.range(0.0, 1.0);
    mesh.frustum(root, mid, radius * 1.15, radius * 0.7, 7, 3, seam, M_BARK);
    mesh.frustum(mid, top, radius * 0.7, radius * 0.25, 6, 2, seam, M_BARK);

    let crown_r = rng.range(2.8, 3.8);
    crown(mesh, rng, top - lean * 1.2, Vec3::new(crown_r, crown_r * 0.7, crown_r), 150);
    let branches = rng.range_u32(3, 5);
    let phase = rng.range(0.0, std::f32::consts::TAU);
    for b in 0..branches {
        let t = rng.range(0.35, 0.7);
        let start = base + lean * (height * t);
        let ang = phase + std::f32::consts::TAU * (b as f32 + rng.range(-0.25, 0.25)) / branches as f32;
        let out = Vec3::new(ang.cos(), rng.range(0.5, 1.1), ang.sin()).normalize();
        let len = rng.range(1.6, 2.8) * (1.2 - t * 0.5);
        let tip = start + out * len;
        let br = radius * 0.35;
        mesh.cone(start - out * br, tip, br, 5, M_BARK);
        let r = rng.range(1.0, 1.6);
        crown(mesh, rng, tip + out * 0.3, Vec3::new(r, r * 0.8, r), 28);
    }
}

/// Two crossed vertical quads, a grass tuft, standing on the ground.
fn tuft(mesh: &mut Mesh, rng: &mut Pcg32, x: f32, z: f32) {
    let y = ground_height(x, z) - 0.05;
    let h = rng.range(0.25, 0.6);
    let w = rng.range(0.15, 0.3);
    let ang = rng.range(0.0, std::f32::consts::PI);
    for k in 0..2 {
        let a = ang + k as f32 * std::f32::consts::FRAC_PI_2;
        let d = Vec3::new(a.cos(), 0.0, a.sin()) * w;
        let lean = Vec3::new(rng.range(-0.1, 0.1), 0.0, rng.range(-0.1, 0.1));
        let b = Vec3::new(x, y, z);
        let top = b + Vec3::Y * h + lean;
        mesh.quad(b - d, b + d, top + d * 0.6, top - d * 0.6, M_GRASS);
    }
}

/// Builds the scene.
pub(crate) fn build() -> Result<Scene, SceneError> {
    let mut rng = Pcg32::new(0xfa1e_f0e5, 2);
    let mut mesh = Mesh::default();

    // Ground: a heightfield grid with analytic smooth normals.
    let gs = steps(-GROUND_HALF, GROUND_HALF, GROUND_CELLS);
    let point = |i: usize, k: usize| {
        let (x, z) = (gs[i], gs[k]);
        (Vec3::new(x, ground_height(x, z), z), ground_normal(x, z))
    };
    for k in 0..GROUND_CELLS as usize {
        for i in 0..GROUND_CELLS as usize {
            let (p00, n00) = point(i, k);
            let (p10, n10) = point(i + 1, k);
            let (p11, n11) = point(i + 1, k + 1);
            let (p01, n01) = point(i, k + 1);
            mesh.quad_n([p01, p11, p10, p00], [n01, n11, n10, n00], M_GROUND);
        }
    }

    // Trees on a jittered grid, some cells left empty (clearings).
    let eye = eye();
    let cells = (2.0 * GROUND_HALF / TREE_SPACING) as i32;
    for cz in 0..cells {
        for cx in 0..cells {
            let x = -GROUND_HALF + (cx as f32 + rng.range(0.15, 0.85)) * TREE_SPACING;
            let z = -GROUND_HALF + (cz as f32 + rng.range(0.15, 0.85)) * TREE_SPACING;
            let keep = rng.chance(0.8);
            if !keep || (Vec3::new(x - eye.x, 0.0, z - eye.z)).length() < EYE_CLEARANCE {
                continue;
            }
            tree(&mut mesh, &mut rng, Vec3::new(x, ground_height(x, z), z));
        }
    }

    // Grass tufts, uniformly scattered (kept off the eye's spot).
    let mut placed = 0;
    while placed < TUFTS {
        let x = rng.range(-GROUND_HALF + 1.0, GROUND_HALF - 1.0);
        let z = rng.range(-GROUND_HALF + 1.0, GROUND_HALF - 1.0);
        if (Vec3::new(x - eye.x, 0.0, z - eye.z)).length() < 1.0 {
            continue;
        }
        tuft(&mut mesh, &mut rng, x, z);
        placed += 1;
    }

    let mut scene = Scene::from_triangles("forest", "builtin:forest", mesh.tris, materials())?;
    scene.camera = Some(camera());
    Ok(scene)
}

//! `armadillo`: a stand-in for the Stanford Armadillo of the paper (Costa
//! et al., section 5 and figure 2; 345,944 triangles): one closed,
//! manifold, bumpy body in the middle of an otherwise empty frame. The
//! paper notes that for this scene "a lot of the screen space is an empty
//! background" and that it is a manifold, which makes its AO rays
//! comparatively coherent.
//!
//! The body is an icosphere subdivided 7 times (20 * 4^7 = 327,680
//! triangles, 163,842 shared vertices), displaced radially by a smooth
//! deterministic function (a few broad lobes for head, arms and legs plus
//! sinusoidal bumps for a knobbly skin) and stretched into an upright body.
//! Radial displacement of a sphere with a positive radius keeps the surface
//! an embedded sphere, so the mesh stays closed, manifold and free of
//! self-intersections; the per-vertex normals are area-weighted averages of
//! the displaced faces.

use crate::{Material, Scene, SceneError, Triangle};
use glam::Vec3;
use rayorder_core::camera::Camera;
use std::collections::HashMap;

/// Subdivision levels of the icosphere.
const LEVELS: u32 = 7;
/// Axis stretch applied after displacement: an upright, slightly flattened body.
const STRETCH: Vec3 = Vec3::new(0.85, 1.1, 0.75);

/// Lobes `(direction, amplitude, width)` of the radial displacement: broad
/// Gaussian-like swellings on the unit sphere that read as a head with
/// ears and a snout, arms, legs and a tail. `width` is in units of
/// `1 - cos(angle)` from the lobe's direction.
const LOBES: [([f32; 3], f32, f32); 10] = [
    ([0.0, 1.0, 0.2], 0.35, 0.06),     // head
    ([0.0, 0.7, 1.0], 0.30, 0.02),     // snout
    ([0.35, 1.0, -0.1], 0.35, 0.008),  // right ear
    ([-0.35, 1.0, -0.1], 0.35, 0.008), // left ear
    ([1.0, 0.25, 0.45], 0.55, 0.025),  // right arm
    ([-1.0, 0.25, 0.45], 0.55, 0.025), // left arm
    ([0.5, -1.0, 0.2], 0.55, 0.03),    // right leg
    ([-0.5, -1.0, 0.2], 0.55, 0.03),   // left leg
    ([0.0, -0.6, -1.0], 0.50, 0.012),  // tail
    ([0.0, 0.1, 1.0], 0.10, 0.15),     // belly
];

/// The radius of the body along the unit direction `d`. Always at least
/// `1 - 0.06 - 0.05 - 0.03 = 0.86` (the negative parts of the bumps), so
/// positive.
fn radius(d: Vec3) -> f32 {
    let mut r = 1.0;
    for (c, amp, width) in LOBES {
        let c = Vec3::from(c).normalize();
        // 1 - cos(angle) is 0 at the lobe centre and grows to 2 opposite.
        let t = (1.0 - d.dot(c)) / width;
        r += amp * (-t * t).exp();
    }
    // A knobbly skin: products of sinusoids at a few frequencies.
    r += 0.06 * (7.0 * d.x + 0.3).sin() * (6.0 * d.y).sin() * (7.0 * d.z + 1.1).sin();
    r += 0.05 * (13.0 * d.x).sin() * (11.0 * d.y + 0.7).sin() * (12.0 * d.z).sin();
    r += 0.03 * (23.0 * d.x + 1.9).sin() * (21.0 * d.y).sin() * (25.0 * d.z + 0.4).sin();
    r
}

/// The default camera: a three-quarter front view at eye level, the body
/// filling the height of a 1:1 or 4:3 frame with background around it.
pub(crate) fn camera() -> Camera {
    Camera { eye: Vec3::new(2.3, 0.9, 4.6), target: Vec3::new(0.0, 0.0, 0.0), up: Vec3::Y, vfov_deg: 40.0 }
}

/// The indexed icosphere: unit-length vertices and counter-clockwise
/// (outward) triangles, `20 * 4^levels` of them. Midpoints are shared
/// through an edge table, so the mesh is watertight.
pub(crate) fn icosphere(levels: u32) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let t = (1.0 + 5.0_f32.sqrt()) * 0.5;
    let mut verts: Vec<Vec3> = [
        [-1.0, t, 0.0],
        [1.0, t, 0.0],
        [-1.0, -t, 0.0],
        [1.0, -t, 0.0],
        [0.0, -1.0, t],
        [0.0, 1.0, t],
        [0.0, -1.0, -t],
        [0.0, 1.0, -t],
        [t, 0.0, -1.0],
        [t, 0.0, 1.0],
        [-t, 0.0, -1.0],
        [-t, 0.0, 1.0],
    ]
    .iter()
    .map(|&p| Vec3::from(p).normalize())
    .collect();
    let mut faces: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..levels {
        // The table is only looked up, never iterated, so its hashing order
        // cannot affect the (sequential) vertex numbering.
        let mut mid: HashMap<(u32, u32), u32> = HashMap::with_capacity(faces.len() * 3 / 2);
        let mut next = Vec::with_capacity(faces.len() * 4);
        let mut midpoint = |a: u32, b: u32, verts: &mut Vec<Vec3>| {
            let key = (a.min(b), a.max(b));
            *mid.entry(key).or_insert_with(|| {
                let (pa, pb) = (verts[key.0 as usize], verts[key.1 as usize]);
                verts.push(((pa + pb) * 0.5).normalize());
                (verts.len() - 1) as u32
            })
        };
        for [a, b, c] in faces {
            let ab = midpoint(a, b, &mut verts);
            let bc = midpoint(b, c, &mut verts);
            let ca = midpoint(c, a, &mut verts);
            next.extend_from_slice(&[[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        faces = next;
    }
    (verts, faces)
}

/// Builds the scene.
pub(crate) fn build() -> Result<Scene, SceneError> {
    let (dirs, faces) = icosphere(LEVELS);
    let positions: Vec<Vec3> = dirs.iter().map(|&d| d * radius(d) * STRETCH).collect();
    // Area-weighted vertex normals: the unnormalised face normal has length
    // twice the face area. Summed sequentially in face order (deterministic).
    let mut normals = vec![Vec3::ZERO; positions.len()];
    for &[a, b, c] in &faces {
        let (pa, pb, pc) = (positions[a as usize], positions[b as usize], positions[c as usize]);
        let n = (pb - pa).cross(pc - pa);
        normals[a as usize] += n;
        normals[b as usize] += n;
        normals[c as usize] += n;
    }
    for n in &mut normals {
        *n = n.normalize_or(Vec3::Y);
    }
    let tris = faces
        .iter()
        .map(|&[a, b, c]| {
            let (a, b, c) = (a as usize, b as usize, c as usize);
            Triangle {
                positions: [positions[a], positions[b], positions[c]],
                normals: Some([normals[a], normals[b], normals[c]]),
                uvs: None,
                material: 0,
            }
        })
        .collect();
    let material = Material { name: "skin".into(), base_color: [0.72, 0.64, 0.52], base_color_texture: None };
    let mut scene = Scene::from_triangles("armadillo", "builtin:armadillo", tris, vec![material])?;
    scene.camera = Some(camera());
    Ok(scene)
}

//! Closed test meshes and rays aimed at their edges and vertices, shared by
//! the hard-case suites of the facade (`tests/hard_cases.rs`) and of the GPU
//! crate (`crates/gpu/tests/hard_cases.rs`, through `#[path]`).

#![allow(dead_code)]

use glam::Vec3;

/// A triangle by its three corners.
pub type Tri = [Vec3; 3];

/// An icosphere: the icosahedron subdivided `levels` times, vertices on
/// the unit sphere, shared vertices bit-identical (indexed), outward winding.
pub fn icosphere(levels: u32) -> Vec<Tri> {
    let t = (1.0 + 5f32.sqrt()) / 2.0;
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
    .map(|v| Vec3::from_array(*v).normalize())
    .collect();
    let mut faces: Vec<[usize; 3]> = vec![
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
        let mut mid = std::collections::HashMap::new();
        let mut midpoint = |a: usize, b: usize, verts: &mut Vec<Vec3>| {
            *mid.entry((a.min(b), a.max(b))).or_insert_with(|| {
                verts.push(((verts[a] + verts[b]) * 0.5).normalize());
                verts.len() - 1
            })
        };
        let mut next = Vec::with_capacity(faces.len() * 4);
        for [a, b, c] in faces {
            let (ab, bc, ca) = (midpoint(a, b, &mut verts), midpoint(b, c, &mut verts), midpoint(c, a, &mut verts));
            next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        faces = next;
    }
    faces.iter().map(|f| f.map(|i| verts[i])).collect()
}

/// The cube `[-1, 1]^3`, each face a `k x k` grid of quads split along a
/// diagonal: every vertex exactly representable, axis-aligned faces.
pub fn cube(k: usize) -> Vec<Tri> {
    let s = |i: usize| -1.0 + 2.0 * i as f32 / k as f32;
    let mut tris = Vec::new();
    for axis in 0..3 {
        for side in [-1.0f32, 1.0] {
            let p = |i: usize, j: usize| {
                let mut v = [0.0; 3];
                v[axis] = side;
                v[(axis + 1) % 3] = s(i);
                v[(axis + 2) % 3] = s(j);
                Vec3::from_array(v)
            };
            for i in 0..k {
                for j in 0..k {
                    tris.push([p(i, j), p(i + 1, j), p(i + 1, j + 1)]);
                    tris.push([p(i, j), p(i + 1, j + 1), p(i, j + 1)]);
                }
            }
        }
    }
    tris
}

/// SplitMix64, for seeded points along edges.
pub struct Rng(pub u64);

impl Rng {
    /// A uniform float in `[0, 1)`.
    pub fn unit(&mut self) -> f32 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 40) as f32 / (1u64 << 24) as f32
    }
}

/// Rays from `origins` aimed at every vertex, every edge midpoint and
/// `per_edge` seeded points along every edge (the f32 lerp, so within
/// rounding of the edge), until at least `min_rays`.
pub fn edge_rays(tris: &[Tri], origins: &[Vec3], per_edge: usize, seed: u64) -> Vec<(Vec3, Vec3)> {
    let mut rng = Rng(seed);
    let mut targets = Vec::new();
    for t in tris {
        for e in 0..3 {
            let (a, b) = (t[e], t[(e + 1) % 3]);
            targets.push(a);
            targets.push((a + b) * 0.5);
            for _ in 0..per_edge {
                targets.push(a + (b - a) * rng.unit());
            }
        }
    }
    let mut rays = Vec::with_capacity(targets.len() * origins.len());
    for &o in origins {
        for &p in &targets {
            rays.push((o, p - o));
        }
    }
    rays
}

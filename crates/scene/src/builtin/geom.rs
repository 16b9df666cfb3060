//! Small mesh-building helpers shared by the procedural scenes.
//!
//! Everything here appends world-space [`Triangle`]s to a [`Mesh`]. Where two
//! faces share an edge, both compute its vertices from the same per-axis
//! coordinate arrays, so shared vertices are bit-identical and a ray cannot
//! slip through a crack between them (beyond what Möller-Trumbore allows).

use crate::Triangle;
use glam::Vec3;

/// A growing triangle list.
#[derive(Default)]
pub(crate) struct Mesh {
    /// The triangles so far.
    pub(crate) tris: Vec<Triangle>,
}

/// `n + 1` coordinates from `a` to `b` in `n` equal steps, with both ends
/// exact (so that neighbouring faces built from the same ends agree).
pub(crate) fn steps(a: f32, b: f32, n: u32) -> Vec<f32> {
    let n = n.max(1);
    (0..=n).map(|i| if i == n { b } else { a + (b - a) * (i as f32 / n as f32) }).collect()
}

impl Mesh {
    /// One flat triangle.
    pub(crate) fn tri(&mut self, a: Vec3, b: Vec3, c: Vec3, material: u32) {
        self.tris.push(Triangle { positions: [a, b, c], normals: None, uvs: None, material });
    }

    /// One triangle with per-corner normals.
    pub(crate) fn tri_n(&mut self, p: [Vec3; 3], n: [Vec3; 3], material: u32) {
        self.tris.push(Triangle { positions: p, normals: Some(n), uvs: None, material });
    }

    /// A flat quad `a b c d` (counter-clockwise seen from the front) as the
    /// two triangles `(a, b, c)` and `(a, c, d)`, the OBJ fan order.
    pub(crate) fn quad(&mut self, a: Vec3, b: Vec3, c: Vec3, d: Vec3, material: u32) {
        self.tri(a, b, c, material);
        self.tri(a, c, d, material);
    }

    /// A quad with per-corner normals, split like [`Mesh::quad`].
    pub(crate) fn quad_n(&mut self, p: [Vec3; 4], n: [Vec3; 4], material: u32) {
        self.tri_n([p[0], p[1], p[2]], [n[0], n[1], n[2]], material);
        self.tri_n([p[0], p[2], p[3]], [n[0], n[2], n[3]], material);
    }

    /// An axis-aligned box from `min` to `max`, each face tessellated into a
    /// grid of `nx x ny x nz` cells (one cell per window bay and storey on a
    /// facade), faces wound outward. The bottom face is left out when
    /// `bottom` is false (a building standing on the ground never shows it).
    /// Edges shared by two faces use the same coordinates on both.
    pub(crate) fn grid_box(&mut self, min: Vec3, max: Vec3, cells: [u32; 3], bottom: bool, material: u32) {
        let xs = steps(min.x, max.x, cells[0]);
        let ys = steps(min.y, max.y, cells[1]);
        let zs = steps(min.z, max.z, cells[2]);
        let (x0, x1, y0, y1, z0, z1) = (min.x, max.x, min.y, max.y, min.z, max.z);
        for j in 0..ys.len() - 1 {
            let (ya, yb) = (ys[j], ys[j + 1]);
            for i in 0..xs.len() - 1 {
                let (xa, xb) = (xs[i], xs[i + 1]);
                // Front (+z) and back (-z).
                self.quad(
                    Vec3::new(xa, ya, z1),
                    Vec3::new(xb, ya, z1),
                    Vec3::new(xb, yb, z1),
                    Vec3::new(xa, yb, z1),
                    material,
                );
                self.quad(
                    Vec3::new(xb, ya, z0),
                    Vec3::new(xa, ya, z0),
                    Vec3::new(xa, yb, z0),
                    Vec3::new(xb, yb, z0),
                    material,
                );
            }
            for k in 0..zs.len() - 1 {
                let (za, zb) = (zs[k], zs[k + 1]);
                // Right (+x) and left (-x).
                self.quad(
                    Vec3::new(x1, ya, zb),
                    Vec3::new(x1, ya, za),
                    Vec3::new(x1, yb, za),
                    Vec3::new(x1, yb, zb),
                    material,
                );
                self.quad(
                    Vec3::new(x0, ya, za),
                    Vec3::new(x0, ya, zb),
                    Vec3::new(x0, yb, zb),
                    Vec3::new(x0, yb, za),
                    material,
                );
            }
        }
        for k in 0..zs.len() - 1 {
            let (za, zb) = (zs[k], zs[k + 1]);
            for i in 0..xs.len() - 1 {
                let (xa, xb) = (xs[i], xs[i + 1]);
                // Top (+y).
                self.quad(
                    Vec3::new(xa, y1, zb),
                    Vec3::new(xb, y1, zb),
                    Vec3::new(xb, y1, za),
                    Vec3::new(xa, y1, za),
                    material,
                );
                if bottom {
                    self.quad(
                        Vec3::new(xa, y0, za),
                        Vec3::new(xb, y0, za),
                        Vec3::new(xb, y0, zb),
                        Vec3::new(xa, y0, zb),
                        material,
                    );
                }
            }
        }
    }

    /// A plain box (one cell per face).
    pub(crate) fn cuboid(&mut self, min: Vec3, max: Vec3, bottom: bool, material: u32) {
        self.grid_box(min, max, [1, 1, 1], bottom, material);
    }

    /// An open frustum (tapered prism or cylinder) around the segment
    /// `a -> b`: `sides` around, `segments` along, radius `ra` at `a` and
    /// `rb` at `b`, with smooth per-vertex normals (a bark-like round
    /// trunk), no caps. `seam` rotates the first side.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn frustum(
        &mut self,
        a: Vec3,
        b: Vec3,
        ra: f32,
        rb: f32,
        sides: u32,
        segments: u32,
        seam: f32,
        material: u32,
    ) {
        let axis = (b - a).normalize();
        let (u, v) = axis.any_orthonormal_pair();
        let len = (b - a).length();
        // Normal tilt of a cone: the side leans by atan((ra - rb) / len).
        let slope = (ra - rb) / len;
        let ring = |t: f32, k: u32| {
            let ang = seam + std::f32::consts::TAU * (k % sides) as f32 / sides as f32;
            let radial = u * ang.cos() + v * ang.sin();
            let r = ra + (rb - ra) * t;
            (a + (b - a) * t + radial * r, (radial + axis * slope).normalize())
        };
        for s in 0..segments {
            let t0 = s as f32 / segments as f32;
            let t1 = if s + 1 == segments { 1.0 } else { (s + 1) as f32 / segments as f32 };
            for k in 0..sides {
                let (p00, n00) = ring(t0, k);
                let (p01, n01) = ring(t0, k + 1);
                let (p11, n11) = ring(t1, k + 1);
                let (p10, n10) = ring(t1, k);
                self.quad_n([p00, p01, p11, p10], [n00, n01, n11, n10], material);
            }
        }
    }

    /// An open cone from a ring of radius `r` around `a` to the apex `b`
    /// (a branch tip or a spire), `sides` flat triangles.
    pub(crate) fn cone(&mut self, a: Vec3, b: Vec3, r: f32, sides: u32, material: u32) {
        let axis = (b - a).normalize();
        let (u, v) = axis.any_orthonormal_pair();
        for k in 0..sides {
            let a0 = std::f32::consts::TAU * k as f32 / sides as f32;
            let a1 = std::f32::consts::TAU * ((k + 1) % sides) as f32 / sides as f32;
            let p0 = a + (u * a0.cos() + v * a0.sin()) * r;
            let p1 = a + (u * a1.cos() + v * a1.sin()) * r;
            self.tri(p0, p1, b, material);
        }
    }
}

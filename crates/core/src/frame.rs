//! The hit-point frame of spec section 3.

use crate::layout::{HitPoint, PrimaryHit, SurfaceTriangle};
use glam::Vec3;

/// The frame of the hit `hit` of a primary ray with direction `dir` on
/// triangle `tri`, at pixel `pixel` (spec section 3):
/// - `P = (1 - u - v) v0 + u v1 + v v2` from the barycentrics;
/// - `ng = normalize(cross(v1 - v0, v2 - v0))`, flipped when `dot(ng, dir) > 0`;
/// - `ns` the normalised barycentric blend of the raw corner normals when
///   the triangle has them, else `ng`; flipped when `dot(ns, ng) < 0`.
///   A blend of zero length (opposite corner normals) falls back to `ng`:
///   the spec is silent there, and `ng` is the only direction left.
/// - `cos_view = max(0, dot(ns, -dir))` for dot-normal shading (section 5).
pub fn hit_point(tri: &SurfaceTriangle, hit: &PrimaryHit, dir: Vec3, pixel: u32) -> HitPoint {
    let v0 = Vec3::from_array(tri.v0);
    let v1 = Vec3::from_array(tri.v1);
    let v2 = Vec3::from_array(tri.v2);
    let w = 1.0 - hit.u - hit.v;
    let position = w * v0 + hit.u * v1 + hit.v * v2;
    let mut ng = (v1 - v0).cross(v2 - v0).normalize();
    if ng.dot(dir) > 0.0 {
        ng = -ng;
    }
    let mut ns = ng;
    if tri.has_normals != 0 {
        let blend = w * Vec3::from_array(tri.n0) + hit.u * Vec3::from_array(tri.n1) + hit.v * Vec3::from_array(tri.n2);
        let len = blend.length();
        if len > 0.0 && len.is_finite() {
            ns = blend / len;
        }
    }
    if ns.dot(ng) < 0.0 {
        ns = -ns;
    }
    HitPoint {
        position: position.to_array(),
        pixel,
        geometric_normal: ng.to_array(),
        material: tri.material,
        shading_normal: ns.to_array(),
        cos_view: ns.dot(-dir).max(0.0),
    }
}

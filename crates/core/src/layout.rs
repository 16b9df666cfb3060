//! Records shared between the GPU passes and their CPU twins.
//!
//! Mirrored by the structs of the same names in `shaders/shared/rays.wgsl`
//! (sizes and field offsets checked against naga by
//! `crates/gpu/tests/bindings_reflection.rs`): every struct here is `#[repr(C)]`,
//! `Pod`, made of 16-byte rows so that a shader reads it with vec4 loads,
//! and its size is asserted below.

use bytemuck::{Pod, Zeroable};
use glam::Vec3;

/// One AO ray (spec section 4), mirrored in `shaders/shared/rays.wgsl`.
///
/// A sample whose direction lies below the geometric surface casts no ray
/// and counts as occluded (spec section 4); its record keeps the slot with
/// `t_max = 0`, so that slots stay at `hit * N + k` and the AO accumulation
/// tells it apart from a traced ray.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct AoRay {
    /// Offset origin (Wächter-Binder), world space.
    pub origin: [f32; 3],
    /// End of the interval `(0, t_max]`; `R` for a cast ray, 0 for a sample below the surface.
    pub t_max: f32,
    /// Unit direction, world space.
    pub dir: [f32; 3],
    /// Index of the hit pixel in the compacted hit list that spawned this ray.
    pub hit: u32,
}
const _: () = assert!(std::mem::size_of::<AoRay>() == 32);

impl AoRay {
    /// Origin as a vector.
    pub fn origin(&self) -> Vec3 {
        Vec3::from_array(self.origin)
    }
    /// Direction as a vector.
    pub fn dir(&self) -> Vec3 {
        Vec3::from_array(self.dir)
    }
    /// Whether the spec casts this ray (its sample lies above the surface).
    pub fn is_cast(&self) -> bool {
        self.t_max > 0.0
    }
}

/// The closest hit of a primary ray, mirrored in `shaders/shared/rays.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct PrimaryHit {
    /// Hit distance along the ray; meaningless when `prim == MISS`.
    pub t: f32,
    /// Barycentric `u` (weight of `v1`).
    pub u: f32,
    /// Barycentric `v` (weight of `v2`).
    pub v: f32,
    /// Original (scene) index of the hit triangle, or [`PrimaryHit::MISS`].
    pub prim: u32,
}
const _: () = assert!(std::mem::size_of::<PrimaryHit>() == 16);

impl PrimaryHit {
    /// `prim` of a ray that hit nothing.
    pub const MISS: u32 = u32::MAX;
    /// A miss record.
    pub const NONE: PrimaryHit = PrimaryHit { t: f32::INFINITY, u: 0.0, v: 0.0, prim: PrimaryHit::MISS };
    /// Whether the ray hit a triangle.
    pub fn is_hit(&self) -> bool {
        self.prim != PrimaryHit::MISS
    }
}

/// The shading frame of a hit pixel (spec section 3), the input of AO ray
/// generation and shading, mirrored in `shaders/shared/rays.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct HitPoint {
    /// Hit point `P` from barycentrics.
    pub position: [f32; 3],
    /// Pixel index `p = y * width + x`.
    pub pixel: u32,
    /// Geometric normal, facing the incoming ray.
    pub geometric_normal: [f32; 3],
    /// Material index of the hit triangle.
    pub material: u32,
    /// Shading normal, on the geometric normal's side.
    pub shading_normal: [f32; 3],
    /// `max(0, dot(ns, -dir))`, the dot-normal shading factor (spec section 5).
    pub cos_view: f32,
}
const _: () = assert!(std::mem::size_of::<HitPoint>() == 48);

/// A scene triangle as the hit-point pass reads it, in scene order
/// (indexed by `PrimaryHit::prim`): corner positions exactly as loaded
/// (spec section 3 computes `P` from them), raw corner normals, material.
/// Mirrored in `shaders/shared/rays.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct SurfaceTriangle {
    /// Corner 0.
    pub v0: [f32; 3],
    /// Material index.
    pub material: u32,
    /// Corner 1.
    pub v1: [f32; 3],
    /// 1 when all three corners have a normal, else 0.
    pub has_normals: u32,
    /// Corner 2.
    pub v2: [f32; 3],
    /// Padding.
    pub _pad0: u32,
    /// Normal at corner 0 (raw, as loaded).
    pub n0: [f32; 3],
    /// Padding.
    pub _pad1: u32,
    /// Normal at corner 1.
    pub n1: [f32; 3],
    /// Padding.
    pub _pad2: u32,
    /// Normal at corner 2.
    pub n2: [f32; 3],
    /// Padding.
    pub _pad3: u32,
}
const _: () = assert!(std::mem::size_of::<SurfaceTriangle>() == 96);

/// Per-frame constants of the AO ray generation and shading passes,
/// mirrored in `shaders/shared/rays.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct AoParams {
    /// Samples per hit pixel `N`.
    pub spp: u32,
    /// 1 when Cranley-Patterson scrambling is on.
    pub scramble: u32,
    /// AO radius `R`.
    pub radius: f32,
    /// Number of hit pixels.
    pub hit_count: u32,
}
const _: () = assert!(std::mem::size_of::<AoParams>() == 16);

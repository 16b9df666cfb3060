//! Punctual lights and their shadow rays (`docs/spec-extensions.md`,
//! sections E1-E3; glTF `KHR_lights_punctual`).
//!
//! A [`Light`] is what a scene declares; [`GpuLight`] is the record the
//! `shadow_rays` and `shade_lit` passes read, with the direction
//! normalised and the spot cone's cosines folded into a scale and an
//! offset on the host, so that no pass computes a cosine (WGSL's `cos` has
//! no fixed precision).

use crate::layout::{AoRay, HitPoint};
use crate::sampling::offset_ray_origin;
use bytemuck::{Pod, Zeroable};
use glam::Vec3;
use serde::Serialize;

/// The kind of a punctual light (glTF `KHR_lights_punctual` `type`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum LightKind {
    /// Parallel light along [`Light::direction`]; `intensity` in lux.
    Directional,
    /// Light from [`Light::position`] in every direction; `intensity` in candela.
    Point,
    /// A point light limited to a cone around [`Light::direction`].
    Spot {
        /// Angle from the axis where the falloff starts, radians (glTF default 0).
        inner_cone: f32,
        /// Angle from the axis where the light ends, radians (glTF default pi/4).
        outer_cone: f32,
    },
}

/// A punctual light in world space (spec extension E1).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Light {
    /// Directional, point or spot.
    pub kind: LightKind,
    /// World position (point and spot; ignored for directional).
    pub position: Vec3,
    /// Direction the light travels (directional and spot; the node's -Z in
    /// glTF). Need not be unit length; must not be zero for those kinds.
    pub direction: Vec3,
    /// Linear RGB colour (glTF default white).
    pub color: [f32; 3],
    /// Intensity: lux (directional) or candela (point, spot); glTF default 1.
    pub intensity: f32,
    /// Distance past which the light has no effect (point, spot); `None`
    /// is infinite.
    pub range: Option<f32>,
}

impl Light {
    /// A directional light travelling along `direction`.
    pub fn directional(direction: Vec3, intensity: f32, color: [f32; 3]) -> Light {
        Light { kind: LightKind::Directional, position: Vec3::ZERO, direction, color, intensity, range: None }
    }

    /// A point light at `position`.
    pub fn point(position: Vec3, intensity: f32, color: [f32; 3]) -> Light {
        Light { kind: LightKind::Point, position, direction: Vec3::NEG_Z, color, intensity, range: None }
    }

    /// Checks that every number is finite, the intensity and colour are not
    /// negative, the range (if any) is positive, a directional or spot light
    /// has a non-zero direction and a spot's cones satisfy
    /// `0 <= inner < outer <= pi/2` (glTF's rule).
    pub fn validate(&self) -> Result<(), LightError> {
        let finite = self.position.is_finite()
            && self.direction.is_finite()
            && self.color.iter().all(|c| c.is_finite())
            && self.intensity.is_finite();
        if !finite {
            return Err(LightError::NonFinite);
        }
        if self.intensity < 0.0 || self.color.iter().any(|&c| c < 0.0) {
            return Err(LightError::Negative);
        }
        if let Some(r) = self.range {
            if !(r.is_finite() && r > 0.0) {
                return Err(LightError::BadRange(r));
            }
        }
        let needs_direction = !matches!(self.kind, LightKind::Point);
        if needs_direction && self.direction.length() <= 0.0 {
            return Err(LightError::ZeroDirection);
        }
        if let LightKind::Spot { inner_cone, outer_cone } = self.kind {
            let ok = inner_cone.is_finite()
                && outer_cone.is_finite()
                && inner_cone >= 0.0
                && inner_cone < outer_cone
                && outer_cone <= std::f32::consts::FRAC_PI_2 + 1e-6;
            if !ok {
                return Err(LightError::BadCone { inner: inner_cone, outer: outer_cone });
            }
        }
        Ok(())
    }

    /// The record the passes read (spec extension E1).
    pub fn to_gpu(&self) -> GpuLight {
        let kind = match self.kind {
            LightKind::Directional => GpuLight::DIRECTIONAL,
            LightKind::Point => GpuLight::POINT,
            LightKind::Spot { .. } => GpuLight::SPOT,
        };
        let (spot_scale, spot_offset) = match self.kind {
            LightKind::Spot { inner_cone, outer_cone } => {
                // glTF KHR_lights_punctual, "Inner and Outer Cone Angles".
                let (ci, co) = (inner_cone.cos(), outer_cone.cos());
                let scale = 1.0 / (ci - co).max(0.001);
                (scale, -co * scale)
            }
            _ => (0.0, 1.0),
        };
        let c = self.color;
        let i = self.intensity;
        GpuLight {
            position: self.position.to_array(),
            kind,
            direction: self.direction.normalize_or_zero().to_array(),
            range: self.range.unwrap_or(0.0),
            radiance: [c[0] * i, c[1] * i, c[2] * i],
            spot_scale,
            spot_offset,
            _pad: [0; 3],
        }
    }
}

/// A light that no renderer can honour.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LightError {
    /// A coordinate, colour or intensity is NaN or infinite.
    #[error("light has a non-finite position, direction, colour or intensity")]
    NonFinite,
    /// A negative intensity or colour component.
    #[error("light intensity and colour must not be negative")]
    Negative,
    /// A range that is not a positive finite number.
    #[error("light range {0} must be finite and greater than 0")]
    BadRange(f32),
    /// A directional or spot light with a zero direction.
    #[error("directional and spot lights need a non-zero direction")]
    ZeroDirection,
    /// Spot cones outside `0 <= inner < outer <= pi/2`.
    #[error("spot cone angles inner {inner} and outer {outer} must satisfy 0 <= inner < outer <= pi/2 (radians)")]
    BadCone {
        /// Inner cone angle.
        inner: f32,
        /// Outer cone angle.
        outer: f32,
    },
}

/// One light as the passes read it, mirrored in `shaders/shared/lights.wgsl`
/// (size and offsets checked by `crates/gpu/tests/bindings_reflection.rs`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuLight {
    /// World position (point, spot).
    pub position: [f32; 3],
    /// [`GpuLight::DIRECTIONAL`], [`GpuLight::POINT`] or [`GpuLight::SPOT`].
    pub kind: u32,
    /// Unit direction the light travels (directional, spot).
    pub direction: [f32; 3],
    /// Range, or 0 for infinite.
    pub range: f32,
    /// `color * intensity`.
    pub radiance: [f32; 3],
    /// Spot falloff `1 / max(0.001, cos(inner) - cos(outer))`.
    pub spot_scale: f32,
    /// Spot falloff `-cos(outer) * spot_scale`.
    pub spot_offset: f32,
    /// Padding.
    pub _pad: [u32; 3],
}
const _: () = assert!(std::mem::size_of::<GpuLight>() == 64);

impl GpuLight {
    /// `kind` of a directional light.
    pub const DIRECTIONAL: u32 = 0;
    /// `kind` of a point light.
    pub const POINT: u32 = 1;
    /// `kind` of a spot light.
    pub const SPOT: u32 = 2;
}

/// The constants of the `shadow_rays` and `shade_lit` passes, mirrored in
/// `shaders/shared/lights.wgsl` (size and offsets checked by
/// `crates/gpu/tests/bindings_reflection.rs`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct ShadowParams {
    /// Hit pixels `H`.
    pub hit_count: u32,
    /// Lights `L`.
    pub light_count: u32,
    /// 1: slot `l * H + h` (light-major, the `static-3d` layout); 0: slot
    /// `h * L + l` (pixel-major, every other order).
    pub light_major: u32,
    /// First slot of the batch (`shadow_rays`).
    pub first: u32,
    /// Slots in the batch (`shadow_rays`).
    pub count: u32,
    /// Padding.
    pub _pad: [u32; 3],
}
const _: () = assert!(std::mem::size_of::<ShadowParams>() == 32);

impl ShadowParams {
    /// `(h, l)` of shadow-ray slot `slot`.
    pub fn split(&self, slot: u32) -> (u32, u32) {
        let (hits, lights) = (self.hit_count.max(1), self.light_count.max(1));
        if self.light_major != 0 {
            (slot % hits, slot / hits)
        } else {
            (slot / lights, slot % lights)
        }
    }

    /// The slot of hit `h` and light `l`.
    pub fn slot(&self, h: u32, l: u32) -> u32 {
        if self.light_major != 0 {
            l * self.hit_count + h
        } else {
            h * self.light_count + l
        }
    }
}

/// The constants of `shade_lit` besides [`ShadowParams`], mirrored in
/// `shaders/shade_lit.wgsl` (size and offsets checked by
/// `crates/gpu/tests/bindings_reflection.rs`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct ShadeLitParams {
    /// Background colour, linear RGB.
    pub background: [f32; 3],
    /// Pixels to shade.
    pub pixels: u32,
    /// Entries of the material albedo table (0.8 grey past it).
    pub materials: u32,
    /// 1: the albedo is `texture_fetch`'s per-hit albedo.
    pub textured: u32,
    /// The ambient term's weight (extension E3; [`AMBIENT`]).
    pub ambient: f32,
    /// Padding.
    pub _pad: u32,
}
const _: () = assert!(std::mem::size_of::<ShadeLitParams>() == 32);

/// The default weight of the AO-weighted ambient term of lit shading
/// (spec extension E3).
pub const AMBIENT: f32 = 0.2;

/// What light `light` delivers at a shadow-ray origin `origin` (spec
/// extension E2): the unit direction to the light `wi`, the end of the
/// shadow ray's interval (`f32::MAX` for a directional light, else the
/// distance to the light), and the irradiance at normal incidence `e`
/// (`radiance` times distance, range and cone attenuation; zero outside
/// the range or the cone).
pub fn light_at(light: &GpuLight, origin: Vec3) -> (Vec3, f32, Vec3) {
    let radiance = Vec3::from_array(light.radiance);
    let axis = Vec3::from_array(light.direction);
    if light.kind == GpuLight::DIRECTIONAL {
        return (-axis, f32::MAX, radiance);
    }
    let d = Vec3::from_array(light.position) - origin;
    let dist2 = d.dot(d);
    let dist = dist2.sqrt();
    if dist.is_nan() || dist <= 0.0 {
        return (Vec3::Z, 0.0, Vec3::ZERO);
    }
    let wi = d / dist;
    let mut att = 1.0 / dist2;
    if light.range > 0.0 {
        // glTF's recommended window: clamp(1 - (d / range)^4, 0, 1).
        let r = dist / light.range;
        let r2 = r * r;
        att *= (1.0 - r2 * r2).clamp(0.0, 1.0);
    }
    if light.kind == GpuLight::SPOT {
        let cd = axis.dot(-wi);
        let s = (cd * light.spot_scale + light.spot_offset).clamp(0.0, 1.0);
        att *= s * s;
    }
    (wi, dist, radiance * att)
}

/// The shadow ray of hit point `point` and light `light` (spec extension
/// E2): from the AO rays' Wächter-Binder origin along `ng` toward the
/// light, interval `(0, t]`; no ray (`t_max = 0`, counted shadowed) when
/// the light is below the geometric or the shading surface or delivers
/// nothing there. `hit` is the ray's slot.
pub fn shadow_ray(light: &GpuLight, point: &HitPoint, slot: u32) -> AoRay {
    let ng = Vec3::from_array(point.geometric_normal);
    let ns = Vec3::from_array(point.shading_normal);
    let origin = offset_ray_origin(Vec3::from_array(point.position), ng);
    let (wi, t, e) = light_at(light, origin);
    let lit = wi.dot(ng) > 0.0 && wi.dot(ns) > 0.0 && e.max_element() > 0.0;
    AoRay { origin: origin.to_array(), t_max: if lit { t } else { 0.0 }, dir: wi.to_array(), hit: slot }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spot_cone_falls_off_between_inner_and_outer() {
        let spot = Light {
            kind: LightKind::Spot { inner_cone: 0.2, outer_cone: 0.4 },
            position: Vec3::new(0.0, 1.0, 0.0),
            direction: Vec3::NEG_Y,
            color: [1.0; 3],
            intensity: 1.0,
            range: None,
        };
        spot.validate().unwrap();
        let g = spot.to_gpu();
        let on_axis = light_at(&g, Vec3::ZERO).2;
        assert!((on_axis.x - 1.0).abs() < 1e-6, "{on_axis}");
        let outside = light_at(&g, Vec3::new(1.0, 0.0, 0.0)).2;
        assert_eq!(outside, Vec3::ZERO);
        let bad = Light { kind: LightKind::Spot { inner_cone: 0.5, outer_cone: 0.4 }, ..spot };
        assert!(bad.validate().is_err());
    }

    #[test]
    fn range_window_ends_the_light() {
        let mut p = Light::point(Vec3::ZERO, 4.0, [1.0; 3]);
        p.range = Some(2.0);
        let g = p.to_gpu();
        assert_eq!(light_at(&g, Vec3::new(3.0, 0.0, 0.0)).2, Vec3::ZERO);
        let (wi, t, e) = light_at(&g, Vec3::new(1.0, 0.0, 0.0));
        assert_eq!((wi, t), (Vec3::NEG_X, 1.0));
        assert!((e.x - 4.0 * (1.0 - 1.0 / 16.0)).abs() < 1e-6);
    }
}

//! Pinhole camera and primary rays (spec section 2).

use glam::Vec3;
use serde::{Deserialize, Serialize};

/// A pinhole camera as the spec defines it (section 2).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Camera {
    /// Eye position in world space.
    pub eye: Vec3,
    /// Point the camera looks at.
    pub target: Vec3,
    /// Up vector (need not be orthogonal to the view direction).
    pub up: Vec3,
    /// Vertical field of view in degrees.
    pub vfov_deg: f32,
}

/// Why a camera cannot produce rays.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CameraError {
    /// A component is NaN or infinite.
    #[error("camera has a non-finite {0}")]
    NonFinite(&'static str),
    /// `eye == target`: no view direction.
    #[error("camera eye and target coincide")]
    EyeAtTarget,
    /// `up` is parallel to the view direction, so no right vector exists.
    #[error("camera up vector is parallel to the view direction")]
    UpParallel,
    /// The field of view must lie in (0, 180) degrees.
    #[error("vertical field of view {0} is outside (0, 180) degrees")]
    BadFov(f32),
}

/// The camera basis and scale factors of spec section 2, computed once per
/// frame: `f`, `r`, `u`, `t = tan(vfov/2)` and the aspect ratio `a`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraBasis {
    /// The eye (ray origin).
    pub eye: Vec3,
    /// Forward: `normalize(target - eye)`.
    pub forward: Vec3,
    /// Right: `normalize(cross(f, up))`.
    pub right: Vec3,
    /// Up: `cross(r, f)`.
    pub up: Vec3,
    /// `tan(vfov / 2)`.
    pub tan_half_fov: f32,
    /// `width / height`.
    pub aspect: f32,
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
}

impl Camera {
    /// Checks the camera and computes the basis for a `width x height` image.
    pub fn basis(&self, width: u32, height: u32) -> Result<CameraBasis, CameraError> {
        if !self.eye.is_finite() {
            return Err(CameraError::NonFinite("eye"));
        }
        if !self.target.is_finite() {
            return Err(CameraError::NonFinite("target"));
        }
        if !self.up.is_finite() {
            return Err(CameraError::NonFinite("up"));
        }
        if !(self.vfov_deg > 0.0 && self.vfov_deg < 180.0) {
            return Err(CameraError::BadFov(self.vfov_deg));
        }
        let view = self.target - self.eye;
        if view.length_squared() == 0.0 || !view.length_squared().is_finite() {
            return Err(CameraError::EyeAtTarget);
        }
        let forward = view.normalize();
        let side = forward.cross(self.up);
        if side.length_squared() == 0.0 || !side.is_finite() {
            return Err(CameraError::UpParallel);
        }
        let right = side.normalize();
        let up = right.cross(forward);
        Ok(CameraBasis {
            eye: self.eye,
            forward,
            right,
            up,
            tan_half_fov: (self.vfov_deg.to_radians() * 0.5).tan(),
            aspect: width as f32 / height.max(1) as f32,
            width,
            height,
        })
    }
}

impl CameraBasis {
    /// The direction of the primary ray through the centre of pixel
    /// `(x, y)`, `y = 0` at the top (spec section 2):
    /// `sx = ((x + 0.5)/width * 2 - 1) * t * a`,
    /// `sy = (1 - (y + 0.5)/height * 2) * t`,
    /// `dir = normalize(f + sx*r + sy*u)`.
    pub fn primary_dir(&self, x: u32, y: u32) -> Vec3 {
        let sx = ((x as f32 + 0.5) / self.width as f32 * 2.0 - 1.0) * self.tan_half_fov * self.aspect;
        let sy = (1.0 - (y as f32 + 0.5) / self.height as f32 * 2.0) * self.tan_half_fov;
        (self.forward + sx * self.right + sy * self.up).normalize()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn centre_pixel_looks_forward() {
        let cam = Camera { eye: Vec3::ZERO, target: Vec3::new(0.0, 0.0, -5.0), up: Vec3::Y, vfov_deg: 60.0 };
        let b = cam.basis(3, 3).unwrap();
        let d = b.primary_dir(1, 1);
        assert!((d - Vec3::new(0.0, 0.0, -1.0)).length() < 1e-6);
        // y = 0 is the top row: its ray points up.
        assert!(b.primary_dir(1, 0).y > 0.0);
        // x = 0 is the left column: its ray points left (-x for this camera).
        assert!(b.primary_dir(0, 1).x < 0.0);
    }

    #[test]
    fn bad_cameras_are_errors() {
        let ok = Camera { eye: Vec3::ZERO, target: Vec3::X, up: Vec3::Y, vfov_deg: 45.0 };
        assert_eq!(Camera { target: Vec3::ZERO, ..ok }.basis(4, 4), Err(CameraError::EyeAtTarget));
        assert_eq!(Camera { up: Vec3::X, ..ok }.basis(4, 4), Err(CameraError::UpParallel));
        assert_eq!(Camera { vfov_deg: 180.0, ..ok }.basis(4, 4), Err(CameraError::BadFov(180.0)));
        assert!(matches!(Camera { eye: Vec3::NAN, ..ok }.basis(4, 4), Err(CameraError::NonFinite(_))));
    }
}

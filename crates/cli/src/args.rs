//! Command-line types shared by the subcommands: where the frames run, and
//! the camera flags with the one function that lays them over a scene's
//! camera (`render`, and `bench` for every scene and each `--scene PATH#..`).

use clap::{Args, ValueEnum};
use glam::Vec3;
use rayorder_core::camera::Camera;

use crate::parse::parse_vec3;

#[derive(Copy, Clone, Debug, PartialEq, Eq, ValueEnum)]
pub enum Backend {
    /// The staged WGSL pipeline on wgpu (lavapipe where there is no GPU).
    Gpu,
    /// The CPU reference renderer.
    Cpu,
}

// Kept without a struct doc comment, as before the move: clap may take one
// as the help text of the command the struct is flattened into.
#[derive(Args, Clone, Copy, Debug, Default, PartialEq)]
pub struct CameraArgs {
    /// Camera position `x,y,z` (default: the scene's camera, or an automatic framing).
    #[arg(long, value_parser = parse_vec3, allow_hyphen_values = true)]
    pub eye: Option<Vec3>,
    /// Point looked at, `x,y,z`.
    #[arg(long, value_parser = parse_vec3, allow_hyphen_values = true)]
    pub target: Option<Vec3>,
    /// Up vector, `x,y,z`.
    #[arg(long, value_parser = parse_vec3, allow_hyphen_values = true)]
    pub up: Option<Vec3>,
    /// Vertical field of view in degrees.
    #[arg(long)]
    pub vfov: Option<f32>,
}

impl CameraArgs {
    /// `base` with each value given here in place of its own (the others
    /// kept). Layers compose: `inner.over(outer.over(base))` lets `inner`
    /// win over `outer`, and both over `base`.
    pub fn over(&self, base: Camera) -> Camera {
        Camera {
            eye: self.eye.unwrap_or(base.eye),
            target: self.target.unwrap_or(base.target),
            up: self.up.unwrap_or(base.up),
            vfov_deg: self.vfov.unwrap_or(base.vfov_deg),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::CameraArgs;
    use glam::Vec3;
    use rayorder_core::camera::Camera;

    #[test]
    fn given_values_override_the_base_camera_and_inner_layers_win() {
        let base = Camera { eye: Vec3::ZERO, target: Vec3::X, up: Vec3::Y, vfov_deg: 45.0 };
        assert_eq!(CameraArgs::default().over(base), base);
        let outer = CameraArgs { eye: Some(Vec3::Z), vfov: Some(30.0), ..Default::default() };
        let inner = CameraArgs { vfov: Some(60.0), ..Default::default() };
        let cam = inner.over(outer.over(base));
        assert_eq!((cam.eye, cam.target, cam.up, cam.vfov_deg), (Vec3::Z, Vec3::X, Vec3::Y, 60.0));
    }
}

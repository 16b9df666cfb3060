//! Command-line types shared by the subcommands: where the frames run, and
//! the camera flags with the one function that lays them over a scene's
//! camera (`render`, and `bench` for every scene and each `--scene PATH#..`).

use clap::{Args, ValueEnum};
use glam::Vec3;
use rayorder_core::camera::Camera;
use rayorder_gpu::{DeviceLimits, GpuContext};

use crate::parse::parse_vec3;

#[derive(Copy, Clone, Debug, PartialEq, Eq, ValueEnum)]
pub enum Backend {
    /// The staged WGSL pipeline on wgpu (lavapipe where there is no GPU).
    Gpu,
    /// The CPU reference renderer.
    Cpu,
}

/// The device limits `--limits` requests.
#[derive(Copy, Clone, Debug, PartialEq, Eq, ValueEnum)]
pub enum Limits {
    /// The adapter's own limits.
    Adapter,
    /// wgpu's defaults, the WebGPU defaults (8 storage buffers per stage,
    /// 16 KiB of work-group memory, 256 invocations, 128 MiB bindings).
    Webgpu,
}

/// The limits a GPU run requests (`None` on the CPU backend): those
/// `--limits` names, else those `RAYORDER_LIMITS` names, else the adapter's.
pub fn requested_limits(backend: Backend, limits: Option<Limits>) -> anyhow::Result<Option<DeviceLimits>> {
    Ok(match (backend, limits) {
        (Backend::Cpu, _) => None,
        (Backend::Gpu, Some(Limits::Adapter)) => Some(DeviceLimits::Adapter),
        (Backend::Gpu, Some(Limits::Webgpu)) => Some(DeviceLimits::Webgpu),
        (Backend::Gpu, None) => Some(DeviceLimits::from_env()?),
    })
}

/// The GPU context for `backend` (`None` on the CPU backend), with
/// [`requested_limits`].
pub fn open_gpu(backend: Backend, limits: Option<Limits>) -> anyhow::Result<Option<GpuContext>> {
    match requested_limits(backend, limits)? {
        Some(limits) => Ok(Some(GpuContext::with_limits(limits)?)),
        None => Ok(None),
    }
}

/// The limits a run's device has, for its log line: the ones WebGPU's
/// defaults bound.
pub fn describe_limits(ctx: &GpuContext) -> String {
    let l = &ctx.limits;
    format!(
        "{} storage buffers per stage, {} KiB of work-group memory, {} invocations per work group, {} MiB per \
         storage binding",
        l.max_storage_buffers_per_shader_stage,
        l.max_compute_workgroup_storage_size >> 10,
        l.max_compute_invocations_per_workgroup,
        l.max_storage_buffer_binding_size >> 20
    )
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

//! # rayorder-gpu
//!
//! The paper's staged pipeline (its Figure 5) as WGSL compute passes run
//! by wgpu: one WGSL file per pass under `shaders/`, each with a CPU twin
//! of the same name in `rayorder_core` that reads its inputs in binding
//! order, so that a test can compare them.

#![warn(missing_docs)]

mod backend;
pub mod bindings;
pub mod context;
mod device_image;
mod device_scene;
pub mod kernel;
pub mod passes;
pub mod renderer;
pub mod shader;

pub use context::{DeviceLimits, GpuContext, GpuError, GpuFeatures, LiveObjects};
pub use device_image::AO_VALUE_BYTES;
pub use rayorder_core::schedule::engine::Frame;
pub use rayorder_core::schedule::engine::AO_ON_DEVICE;
pub use renderer::{tile_limits, GpuRenderer};

//! # rayorder-gpu
//!
//! The paper's staged pipeline (its Figure 5) as WGSL compute passes run
//! by wgpu: one WGSL file per pass under `shaders/`, each with a CPU twin
//! of the same name in `rayorder_core` that reads its inputs in binding
//! order, so that a test can compare them.

#![warn(missing_docs)]

pub mod bindings;
pub mod context;
pub mod kernel;
pub mod passes;
pub mod pipeline;
pub mod shader;

pub use context::{GpuContext, GpuError, GpuFeatures};
pub use pipeline::GpuRenderer;

//! # rayorder
//!
//! Ray reordering for ray-cast ambient occlusion, after Costa, Pereira and
//! Jorge, "Ray Reordering Techniques for GPU Ray-Cast Ambient Occlusion".
//! This facade crate re-exports the workspace's crates so that a user needs
//! one dependency:
//!
//! - [`core`]: the render contract's math and algorithms (camera, sampling,
//!   keys, scans, RLE, sorts, orders) and the CPU twins of the passes;
//! - [`scene`]: the [`scene::Scene`] type, OBJ/PLY/glTF loaders, built-in scenes;
//! - [`accel`]: the BVH (built with obvhs) in its GPU-ready layout;
//! - [`render`]: the CPU reference frame renderer;
//! - [`gpu`]: the staged pipeline as WGSL compute passes on wgpu.

#![warn(missing_docs)]

pub use rayorder_accel as accel;
pub use rayorder_core as core;
pub use rayorder_gpu as gpu;
pub use rayorder_render as render;
pub use rayorder_scene as scene;

/// The README's examples, compiled and run as doc tests.
#[doc = include_str!("../README.md")]
#[cfg(doctest)]
pub struct ReadmeDoctests;

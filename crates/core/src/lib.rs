//! # rayorder-core
//!
//! The render contract (`docs/render-contract.md`, version 1.1) as plain Rust: camera and
//! primary rays, the hit-point frame, Halton sampling, the Duff orthonormal
//! basis, cosine mapping, the Wächter-Binder offset, the 32-bit and 192-bit
//! ray keys, scans, run-length encoding, stable radix and bitonic sorts,
//! compress-sort-decompress and the five ray orders.
//!
//! Nothing here touches a GPU or a file: the GPU passes of `rayorder-gpu`
//! have their CPU twins here, with the same names, reading their inputs in
//! binding order, so that a test can hold one against the other.
//!
//! # Example
//!
//! ```
//! use glam::Vec3;
//! use rayorder_core::camera::Camera;
//! use rayorder_core::settings::{FrameSettings, Order};
//!
//! // The camera of contract section 2: the centre pixel looks at the target.
//! let camera = Camera { eye: Vec3::new(0.0, 0.0, 5.0), target: Vec3::ZERO, up: Vec3::Y, vfov_deg: 45.0 };
//! let basis = camera.basis(65, 65).unwrap();
//! assert!((basis.primary_dir(32, 32) - Vec3::new(0.0, 0.0, -1.0)).length() < 1e-6);
//! // Settings are checked before any work.
//! let settings = FrameSettings { width: 64, height: 48, spp: 16, order: Order::Csd32, ..Default::default() };
//! assert!(settings.validate().is_ok());
//! assert!(FrameSettings { width: 0, ..settings }.validate().is_err());
//! ```

#![warn(missing_docs)]

pub mod auto;
pub mod bvh;
pub mod camera;
pub mod coherence;
pub mod csd;
pub mod frame;
pub mod key_zoo;
pub mod keys;
pub mod layout;
pub mod leaf_key;
pub mod light;
pub mod order;
pub mod origin_grid;
pub mod passes;
pub mod report;
pub mod rle;
pub mod sampling;
pub mod scan;
pub mod schedule;
pub mod settings;
pub mod shade;
pub mod sort;
pub mod texture;
pub mod tile;

pub use glam::{Vec2, Vec3};

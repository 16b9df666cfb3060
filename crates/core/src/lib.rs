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

#![warn(missing_docs)]

pub mod bvh;
pub mod camera;
pub mod coherence;
pub mod csd;
pub mod frame;
pub mod key_zoo;
pub mod keys;
pub mod layout;
pub mod light;
pub mod order;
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

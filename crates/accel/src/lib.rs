//! # rayorder-accel
//!
//! The scene's BVH: built with [obvhs](https://github.com/DGriffin91/obvhs)
//! (PLOC, Meister and Bittner 2018, with parallel reinsertion and SAH leaf
//! collapsing), then converted into the flat, GPU-ready layout of
//! [`rayorder_core::bvh`] (two-box [`BvhNode`](rayorder_core::bvh::BvhNode)s, [`BvhTriangle`](rayorder_core::bvh::BvhTriangle)s in leaf
//! order). Traversal is core's, so the CPU renderer and the CPU twins of the
//! GPU trace passes run the very same code.
//!
//! Two layouts ([`SceneBvh`], chosen by [`BvhLayout`]): the binary
//! [`Bvh`] and the compressed wide [`Cwbvh`] (obvhs's CWBVH topology,
//! boxes requantized outward from the exact triangle boxes). What is kept
//! is only the flat layout; obvhs's trees are dropped after the conversion.
//!
//! Boxes are not copied from obvhs: they are refitted from the triangles'
//! vertices (exact `min`/`max`, no rounding), so every box contains its
//! triangles bit for bit, and [`rayorder_core::bvh::validate`] checks the
//! result before it is returned. Spatial pre-splits are off: obvhs clips a
//! split triangle's boxes at interpolated edge points, which is not
//! conservative, and each split fragment would duplicate the triangle.
//!
//! # Files
//! - `build.rs`: errors, builders, [`BvhStats`], [`build_params`], the
//!   input checks and the object-median tree every layout shares;
//! - `bvh2.rs`: the binary layout, [`Bvh`];
//! - `cwbvh.rs`: the compressed wide layout, [`Cwbvh`];
//! - `scene_bvh.rs`: [`SceneBvh`], either one.
//!
//! # Example
//!
//! ```
//! use rayorder_accel::SceneBvh;
//! use rayorder_core::settings::BvhLayout;
//!
//! let scene = rayorder_scene::open("builtin:corner").unwrap();
//! let bvh = SceneBvh::build(&scene, BvhLayout::Cwbvh).unwrap();
//! assert_eq!(bvh.stats().triangles, scene.triangles.len());
//! // Every triangle once, in leaf order, as the trace passes read them.
//! assert_eq!(bvh.triangles().len(), scene.triangles.len());
//! ```

#![warn(missing_docs)]

mod build;
mod bvh2;
mod cwbvh;
mod scene_bvh;

pub use build::{build_params, AccelError, Builder, BvhStats, MAX_LEAF_SIZE, MAX_TRIANGLES};
pub use bvh2::Bvh;
pub use cwbvh::Cwbvh;
pub use rayorder_core::settings::BvhLayout;
pub use scene_bvh::SceneBvh;

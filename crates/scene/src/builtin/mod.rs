//! Built-in procedural scenes, generated in code so that the program, its
//! tests and its benchmarks run without any scene file (`builtin:NAME`).
//!
//! Three stand in for the paper's test scenes (Costa et al., section 5,
//! figure 2), each in the same size class and with the property the paper
//! says matters for ray reordering:
//!
//! | name | stands in for | paper triangles | property |
//! | --- | --- | --- | --- |
//! | `city` | Serpentine City | 138.63 K | closed shapes, much empty background |
//! | `forest` | Fairy Forest | 173.98 K | thin non-manifold foliage, geometry in every pixel |
//! | `armadillo` | Armadillo | 345.94 K | one closed manifold body, much background |
//!
//! Three more are small analytic scenes with known AO (`plane`: AO 1
//! everywhere; `box-inside`: AO 0 everywhere with a radius past the box
//! diagonal; `corner`: AO darkening toward the edges), and `lit-room` is a
//! small scene with two lights and textured materials for the extensions
//! of `docs/spec-extensions.md`.
//!
//! Every scene is deterministic: its own seeded PCG32 (module `rng`), drawn
//! sequentially on one thread, and no hash-map iteration or parallel
//! reduction feeds the geometry. Every scene has a default camera.

use crate::{Scene, SceneError};
use rayorder_core::camera::Camera;
use serde::Serialize;

mod analytic;
mod armadillo;
mod city;
mod forest;
mod geom;
mod lit_room;
mod rng;

/// Names of the built-in scenes, as `builtin:NAME` takes them.
pub const NAMES: &[&str] = &["city", "forest", "armadillo", "plane", "box-inside", "corner", "lit-room"];

/// What the `rayorder scenes` listing shows for one built-in scene (the
/// triangle count needs a build, so it is not here).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BuiltinInfo {
    /// The name `builtin:NAME` takes.
    pub name: &'static str,
    /// One line saying what the scene is.
    pub description: &'static str,
    /// The camera the built scene carries in [`Scene::camera`].
    pub camera: Camera,
}

/// One-line descriptions, in [`NAMES`] order.
const DESCRIPTIONS: [&str; 7] = [
    "city blocks and towers on a ground plane, much empty sky (stands in for the paper's Serpentine City, ~139K tris)",
    "trees with thin non-manifold foliage filling the whole frame (stands in for the paper's Fairy Forest, ~174K tris)",
    "one closed, manifold, bumpy body (stands in for the paper's Armadillo, ~346K tris)",
    "an open flat square seen from above; AO is exactly 1 at every hit pixel",
    "a closed box seen from inside; AO is exactly 0 everywhere with a radius past the box diagonal",
    "a floor and two walls meeting at right angles; AO darkens toward the edges",
    "a room with a box and a pillar, two lights (sun and point) and checker-textured floor (lights, shadows, textures)",
];

/// The default camera of the built-in `name`, without building it.
fn camera_of(name: &str) -> Option<Camera> {
    Some(match name {
        "city" => city::camera(),
        "forest" => forest::camera(),
        "armadillo" => armadillo::camera(),
        "plane" => analytic::plane_camera(),
        "box-inside" => analytic::box_camera(),
        "corner" => analytic::corner_camera(),
        "lit-room" => lit_room::camera(),
        _ => return None,
    })
}

/// The built-in scenes with their descriptions and default cameras, in
/// [`NAMES`] order.
pub fn list() -> Vec<BuiltinInfo> {
    NAMES
        .iter()
        .zip(DESCRIPTIONS)
        .filter_map(|(&name, description)| Some(BuiltinInfo { name, description, camera: camera_of(name)? }))
        .collect()
}

/// Builds the built-in scene `name` (one of [`NAMES`]). Its
/// [`Scene::camera`] is set and its report's source is `builtin:NAME`.
/// An unknown name is [`SceneError::UnknownBuiltin`], listing the known ones.
pub fn build(name: &str) -> Result<Scene, SceneError> {
    match name {
        "city" => city::build(),
        "forest" => forest::build(),
        "armadillo" => armadillo::build(),
        "plane" => analytic::plane(),
        "box-inside" => analytic::box_inside(),
        "corner" => analytic::corner(),
        "lit-room" => lit_room::build(),
        _ => Err(SceneError::UnknownBuiltin { name: name.to_string(), known: NAMES.join(", ") }),
    }
}

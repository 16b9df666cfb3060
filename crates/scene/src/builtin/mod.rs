//! Built-in procedural scenes (being written).

use crate::{Scene, SceneError};

/// Names of the built-in scenes, as `builtin:NAME` takes them.
pub const NAMES: &[&str] = &["city", "forest", "armadillo", "plane", "box-inside", "corner"];

/// Builds the built-in scene `name`.
pub fn build(name: &str) -> Result<Scene, SceneError> {
    Err(SceneError::UnknownBuiltin { name: name.to_string(), known: NAMES.join(", ") })
}

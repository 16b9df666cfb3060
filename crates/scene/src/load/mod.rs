//! Scene loaders: OBJ + MTL (`tobj`), binary and ASCII PLY (`ply-rs`), glTF
//! 2.0 `.gltf`/`.glb` (`gltf`). Each returns a [`Scene`] or a typed
//! [`SceneError`]; none panics on what a file supplies.

use crate::Scene;
use std::path::{Path, PathBuf};

/// Why a scene could not be loaded. Every variant names the file; variants
/// that can point inside it say where (a line, an accessor, an element).
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    /// The file does not exist or cannot be read.
    #[error("{}: cannot read: {source}", file.display())]
    Io {
        /// The file.
        file: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// The extension is not one of `.obj`, `.ply`, `.gltf`, `.glb`.
    #[error("{}: unknown scene format `{extension}` (expected .obj, .ply, .gltf or .glb)", file.display())]
    UnknownFormat {
        /// The file.
        file: PathBuf,
        /// Its extension (may be empty).
        extension: String,
    },
    /// The file does not parse.
    #[error("{}: {location}: parse error: {message}", file.display())]
    Parse {
        /// The file.
        file: PathBuf,
        /// Where: `line 12`, `header`, `accessor 3`, ...
        location: String,
        /// What the parser said.
        message: String,
    },
    /// An index (vertex, accessor, buffer, material) points past its array.
    #[error("{}: {location}: index {index} out of range (length {len})", file.display())]
    IndexOutOfRange {
        /// The file.
        file: PathBuf,
        /// Where.
        location: String,
        /// The index.
        index: u64,
        /// The array's length.
        len: u64,
    },
    /// A normal, UV, transform or colour is NaN or infinite. (Non-finite
    /// vertex positions are not an error: spec section 1 drops such
    /// triangles as degenerate and counts them.)
    #[error("{}: {location}: non-finite {what}", file.display())]
    NonFinite {
        /// The file.
        file: PathBuf,
        /// Where.
        location: String,
        /// What was not finite.
        what: String,
    },
    /// No triangle is left after dropping degenerate ones.
    #[error("{}: the scene is empty ({dropped} degenerate triangles dropped, none kept)", file.display())]
    Empty {
        /// The file.
        file: PathBuf,
        /// Triangles dropped.
        dropped: usize,
    },
    /// A glTF buffer or image URI points outside the scene's folder (or is
    /// an absolute path, or a scheme other than `data:`); refused.
    #[error("{}: URI `{uri}` points outside the scene's folder; refused", file.display())]
    UriOutsideScene {
        /// The file.
        file: PathBuf,
        /// The URI as written.
        uri: String,
    },
    /// A declared size is past this project's stated limit; nothing of that
    /// size was allocated.
    #[error("{}: {location}: declared {what} {declared} exceeds the limit of {limit}", file.display())]
    TooLarge {
        /// The file.
        file: PathBuf,
        /// Where.
        location: String,
        /// What (vertices, triangles, bytes, texels).
        what: String,
        /// The size the file declares.
        declared: u64,
        /// The limit.
        limit: u64,
    },
    /// The file uses a feature this loader does not support.
    #[error("{}: {location}: unsupported: {what}", file.display())]
    Unsupported {
        /// The file.
        file: PathBuf,
        /// Where.
        location: String,
        /// What.
        what: String,
    },
    /// `builtin:NAME` with an unknown name.
    #[error("unknown built-in scene `{name}`; known: {known}")]
    UnknownBuiltin {
        /// The name given.
        name: String,
        /// The known names, comma-separated.
        known: String,
    },
}

/// Loads a scene file, choosing the loader by extension (case-insensitive).
pub fn load_scene(path: &Path) -> Result<Scene, SceneError> {
    let _ = path;
    Err(SceneError::Unsupported { file: path.to_path_buf(), location: "loader".into(), what: "not yet written".into() })
}

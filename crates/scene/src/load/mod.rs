//! Scene loaders: OBJ + MTL (`tobj` for the MTL), binary and ASCII PLY
//! (`ply-rs`), glTF 2.0 `.gltf`/`.glb` (`gltf`). Each returns a [`Scene`] or
//! a typed [`SceneError`]; none panics on what a file supplies.
//!
//! Common rules (spec section 1): every loader produces world-space
//! triangles, fans polygons as `(a,b,c), (a,c,d), ...`, and hands them to
//! [`Scene::from_triangles`], which drops degenerate triangles (NaN or
//! infinite positions included) with counts in the report. Non-finite
//! normals, texture coordinates, transforms and colours are errors
//! ([`SceneError::NonFinite`]).
//!
//! Texture coordinates follow the glTF convention in every loader: `(0, 0)`
//! is the top-left corner of the image (texel row 0, see [`Texture`]). OBJ
//! and PLY store `v` upwards, so their loaders store `1 - v`.
//!
//! Sizes a file declares are checked against [`MAX_VERTICES`],
//! [`MAX_TRIANGLES`], [`MAX_BYTES`] and [`MAX_TEXTURE_SIDE`] before anything
//! of that size is allocated.

use crate::{Material, Scene, Texture, Triangle, MAX_BYTES, MAX_TEXTURE_SIDE, MAX_TRIANGLES, MAX_VERTICES};
use rayorder_core::camera::Camera;
use std::io::{Cursor, Read};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};

mod gltf;
mod obj;
mod ply;

pub use self::gltf::load_gltf;
pub use self::obj::{load_obj, load_obj_with};
pub use self::ply::load_ply;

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

/// Loads a scene file, choosing the loader by extension (case-insensitive):
/// `.obj` ([`load_obj`]), `.ply` ([`load_ply`]), `.gltf` and `.glb`
/// ([`load_gltf`]).
///
/// An unknown extension is [`SceneError::UnknownFormat`] (checked before the
/// file is touched); a missing file is [`SceneError::Io`].
pub fn load_scene(path: &Path) -> Result<Scene, SceneError> {
    load_scene_with(path, &LoadOptions::default())
}

/// How the loaders treat the files a scene names (OBJ `mtllib` and
/// `map_Kd`, glTF buffer and image URIs).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LoadOptions {
    /// Read an OBJ's material libraries and textures even where they
    /// resolve (symlinks followed) outside the scene file's folder. Off by
    /// default: such a file is not read, the render goes on with the
    /// default material, and a warning names the path. glTF URIs outside
    /// the folder always refuse the scene ([`SceneError::UriOutsideScene`]).
    pub allow_outside_paths: bool,
}

/// [`load_scene`] with the given [`LoadOptions`].
pub fn load_scene_with(path: &Path, options: &LoadOptions) -> Result<Scene, SceneError> {
    let extension = path.extension().map(|e| e.to_string_lossy().to_ascii_lowercase()).unwrap_or_default();
    match extension.as_str() {
        "obj" => self::obj::load_obj_with(path, options),
        "ply" => load_ply(path),
        "gltf" | "glb" => load_gltf(path),
        _ => Err(SceneError::UnknownFormat { file: path.to_path_buf(), extension }),
    }
}

/// Whether `target`, with every symlink resolved, lies inside the folder
/// `dir` (also resolved). A target that does not exist counts as inside:
/// reading it fails, and that failure is reported as what it is.
pub(crate) fn resolves_inside(dir: &Path, target: &Path) -> bool {
    let Ok(target) = std::fs::canonicalize(target) else { return true };
    let dir = if dir.as_os_str().is_empty() { Path::new(".") } else { dir };
    match std::fs::canonicalize(dir) {
        Ok(dir) => target.starts_with(dir),
        Err(_) => false,
    }
}

/// Reads a whole file, refusing one larger than [`MAX_BYTES`] before
/// reading it (the size comes from the file's metadata, and the read is
/// capped in case the file grows meanwhile).
pub(crate) fn read_limited(path: &Path) -> Result<Vec<u8>, SceneError> {
    let io_err = |source| SceneError::Io { file: path.to_path_buf(), source };
    let meta = std::fs::metadata(path).map_err(io_err)?;
    let too_large = |declared| SceneError::TooLarge {
        file: path.to_path_buf(),
        location: "file".into(),
        what: "bytes".into(),
        declared,
        limit: MAX_BYTES,
    };
    if meta.len() > MAX_BYTES {
        return Err(too_large(meta.len()));
    }
    let file = std::fs::File::open(path).map_err(io_err)?;
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    file.take(MAX_BYTES + 1).read_to_end(&mut bytes).map_err(io_err)?;
    if bytes.len() as u64 > MAX_BYTES {
        return Err(too_large(bytes.len() as u64));
    }
    Ok(bytes)
}

/// Runs a third-party parser, turning a panic inside it into
/// [`SceneError::Parse`] at `location`.
pub(crate) fn no_panic<T>(
    file: &Path,
    location: &str,
    f: impl FnOnce() -> Result<T, SceneError>,
) -> Result<T, SceneError> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(result) => result,
        Err(payload) => {
            let what = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            Err(SceneError::Parse {
                file: file.to_path_buf(),
                location: location.into(),
                message: format!("the parser failed on malformed input: {what}"),
            })
        }
    }
}

/// Decodes an encoded image (PNG or JPEG) to RGBA8.
///
/// A side past [`MAX_TEXTURE_SIDE`] is [`SceneError::TooLarge`], checked from
/// the image header before decoding. An image that cannot be decoded is not
/// an error of the scene: the result is `Ok(Err(reason))` and the caller
/// keeps the material untextured with a warning.
pub(crate) fn decode_texture(
    bytes: &[u8],
    name: String,
    file: &Path,
    location: &str,
) -> Result<Result<Texture, String>, SceneError> {
    let reader = match image::ImageReader::new(Cursor::new(bytes)).with_guessed_format() {
        Ok(r) => r,
        Err(e) => return Ok(Err(e.to_string())),
    };
    if reader.format().is_none() {
        return Ok(Err("unknown image format".into()));
    }
    let (width, height) = match no_panic(file, location, || Ok(reader.into_dimensions())) {
        Ok(Ok(dims)) => dims,
        Ok(Err(e)) => return Ok(Err(e.to_string())),
        Err(e) => return Ok(Err(e.to_string())),
    };
    if width > MAX_TEXTURE_SIDE || height > MAX_TEXTURE_SIDE {
        return Err(SceneError::TooLarge {
            file: file.to_path_buf(),
            location: location.into(),
            what: "texels per side".into(),
            declared: u64::from(width.max(height)),
            limit: u64::from(MAX_TEXTURE_SIDE),
        });
    }
    let decoded = no_panic(file, location, || {
        let mut reader = match image::ImageReader::new(Cursor::new(bytes)).with_guessed_format() {
            Ok(r) => r,
            Err(e) => return Ok(Err(e.to_string())),
        };
        let mut limits = image::Limits::default();
        limits.max_image_width = Some(MAX_TEXTURE_SIDE);
        limits.max_image_height = Some(MAX_TEXTURE_SIDE);
        // Room for the decoded image and its RGBA8 copy at the largest side.
        limits.max_alloc = Some(2 * 4 * u64::from(MAX_TEXTURE_SIDE) * u64::from(MAX_TEXTURE_SIDE));
        reader.limits(limits);
        Ok(reader.decode().map_err(|e| e.to_string()))
    });
    let image = match decoded {
        Ok(Ok(image)) => image,
        Ok(Err(e)) => return Ok(Err(e)),
        Err(e) => return Ok(Err(e.to_string())),
    };
    let rgba = image.to_rgba8();
    let (width, height) = rgba.dimensions();
    Ok(Ok(Texture { name, width, height, rgba8: rgba.into_raw() }))
}

/// What a loader hands over to [`finish`].
pub(crate) struct Loaded {
    /// Triangles before dropping degenerate ones.
    pub triangles: Vec<Triangle>,
    /// Materials; may be empty (a default one is added).
    pub materials: Vec<Material>,
    /// Decoded textures.
    pub textures: Vec<Texture>,
    /// The file's own camera, if any.
    pub camera: Option<Camera>,
    /// The file's lights (glTF `KHR_lights_punctual`).
    pub lights: Vec<crate::Light>,
    /// Polygons with more than three corners that were fanned.
    pub fanned_polygons: usize,
    /// Notes for the report.
    pub warnings: Vec<String>,
}

/// Builds the scene through [`Scene::from_triangles`] (which drops
/// degenerate triangles, spec section 1) and fills in the rest.
pub(crate) fn finish(path: &Path, loaded: Loaded) -> Result<Scene, SceneError> {
    let name = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let mut scene = Scene::from_triangles(name, path.display().to_string(), loaded.triangles, loaded.materials)?;
    scene.textures = loaded.textures;
    scene.camera = loaded.camera;
    scene.lights = loaded.lights;
    scene.report.fanned_polygons = loaded.fanned_polygons;
    scene.report.warnings = loaded.warnings;
    Ok(scene)
}

/// Checks that the triangle count stays within [`MAX_TRIANGLES`].
pub(crate) fn check_triangle_count(file: &Path, location: &str, count: u64) -> Result<(), SceneError> {
    if count > MAX_TRIANGLES as u64 {
        return Err(SceneError::TooLarge {
            file: file.to_path_buf(),
            location: location.into(),
            what: "triangles".into(),
            declared: count,
            limit: MAX_TRIANGLES as u64,
        });
    }
    Ok(())
}

/// Checks that a vertex count stays within [`MAX_VERTICES`].
pub(crate) fn check_vertex_count(file: &Path, location: &str, count: u64) -> Result<(), SceneError> {
    if count > MAX_VERTICES as u64 {
        return Err(SceneError::TooLarge {
            file: file.to_path_buf(),
            location: location.into(),
            what: "vertices".into(),
            declared: count,
            limit: MAX_VERTICES as u64,
        });
    }
    Ok(())
}

/// The `v` coordinate in the glTF convention (see the module docs) from an
/// OBJ or PLY one.
pub(crate) fn flip_v(v: f32) -> f32 {
    1.0 - v
}

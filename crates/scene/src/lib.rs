//! # rayorder-scene
//!
//! The [`Scene`] type every renderer reads (spec section 1), its loaders
//! (OBJ + MTL, binary and ASCII PLY, glTF 2.0 `.gltf`/`.glb`) and the
//! built-in procedural scenes that let the program and its tests run without
//! any file.
//!
//! Loading never panics on what a file supplies: every problem is a
//! [`SceneError`] that names the file and, where it applies, the line or
//! accessor.

#![warn(missing_docs)]

use glam::{Vec2, Vec3};
use rayorder_core::camera::Camera;
use serde::Serialize;
use std::path::{Path, PathBuf};

pub mod builtin;
pub mod export;
pub mod load;
pub mod records;

pub use load::{load_scene, load_scene_with, LoadOptions, SceneError};
pub use rayorder_core::light::{Light, LightKind};

/// The most triangles a scene may have (after fanning polygons). Checked
/// before allocating from a size a file declares.
pub const MAX_TRIANGLES: usize = 1 << 26;
/// The most vertices a file may declare.
pub const MAX_VERTICES: usize = 1 << 27;
/// The largest buffer, image or file a loader reads, in bytes (1 GiB).
pub const MAX_BYTES: u64 = 1 << 30;
/// The largest texture side accepted, in texels.
pub const MAX_TEXTURE_SIDE: u32 = 16_384;

/// One world-space triangle with its optional per-vertex attributes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Triangle {
    /// Corner positions `v0, v1, v2`, world space (node transforms applied).
    pub positions: [Vec3; 3],
    /// Raw per-corner normals, when all three corners have one (spec section 3).
    pub normals: Option<[Vec3; 3]>,
    /// Per-corner texture coordinates, when all three corners have one, with
    /// `(0, 0)` at the top-left of the image (glTF's convention; OBJ and PLY
    /// `v` are flipped to `1 - v` at load), matching [`Texture`]'s row 0 at
    /// the top.
    pub uvs: Option<[Vec2; 3]>,
    /// Index into [`Scene::materials`].
    pub material: u32,
}

impl Triangle {
    /// A triangle with no normals or UVs, material 0.
    pub fn new(v0: Vec3, v1: Vec3, v2: Vec3) -> Self {
        Triangle { positions: [v0, v1, v2], normals: None, uvs: None, material: 0 }
    }

    /// Whether the spec drops this triangle: the f32 length of
    /// `cross(v1 - v0, v2 - v0)` is not greater than 0 or not finite
    /// (spec section 1; NaN or infinite coordinates included).
    pub fn is_degenerate(&self) -> bool {
        let [v0, v1, v2] = self.positions;
        let len = (v1 - v0).cross(v2 - v0).length();
        !(len > 0.0 && len.is_finite())
    }
}

/// A material: base colour and an optional base colour texture.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Material {
    /// Name from the file (may be empty).
    pub name: String,
    /// Linear RGB base colour (OBJ `Kd`, glTF `baseColorFactor`); default 0.8 grey.
    pub base_color: [f32; 3],
    /// Index into [`Scene::textures`] of the base colour texture, if any.
    pub base_color_texture: Option<u32>,
}

impl Default for Material {
    fn default() -> Self {
        Material { name: String::new(), base_color: [0.8; 3], base_color_texture: None }
    }
}

/// A decoded base colour texture, RGBA8 with sRGB-encoded colour as the
/// formats define it.
#[derive(Clone, Debug, PartialEq)]
pub struct Texture {
    /// Where it came from (file name, or `embedded #i`).
    pub name: String,
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
    /// `width * height * 4` bytes, row 0 at the top.
    pub rgba8: Vec<u8>,
}

/// What a loader did: counts that a run report carries.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct LoadReport {
    /// The file (or `builtin:NAME`).
    pub source: String,
    /// Triangles read before dropping (after fanning polygons).
    pub input_triangles: usize,
    /// Triangles dropped as degenerate (spec section 1), non-finite ones included.
    pub dropped_triangles: usize,
    /// Of the dropped, those with a NaN or infinite coordinate.
    pub dropped_non_finite: usize,
    /// Polygons with more than three corners that were fanned.
    pub fanned_polygons: usize,
    /// Notes for the user (unsupported features skipped, and so on).
    pub warnings: Vec<String>,
}

/// A scene: world-space triangles, materials, textures and an optional camera.
#[derive(Clone, Debug, Default)]
pub struct Scene {
    /// Display name.
    pub name: String,
    /// Kept triangles; none is degenerate.
    pub triangles: Vec<Triangle>,
    /// Materials; every triangle's `material` indexes here. Never empty.
    pub materials: Vec<Material>,
    /// Decoded textures referenced by materials.
    pub textures: Vec<Texture>,
    /// The scene's own camera (a built-in's default, a glTF camera), if any.
    pub camera: Option<Camera>,
    /// Punctual lights in world space (glTF `KHR_lights_punctual`, a
    /// built-in's, or `--light` on the command line; extension E1). Empty:
    /// the spec's unlit dot-normal shading.
    pub lights: Vec<Light>,
    /// What loading did.
    pub report: LoadReport,
}

/// An axis-aligned box.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Bounds {
    /// Minimum corner.
    pub min: Vec3,
    /// Maximum corner.
    pub max: Vec3,
}

impl Bounds {
    /// `diag = |max - min|` (spec section 1).
    pub fn diagonal(&self) -> f32 {
        (self.max - self.min).length()
    }
    /// Centre of the box.
    pub fn center(&self) -> Vec3 {
        (self.min + self.max) * 0.5
    }
}

impl Scene {
    /// Builds a scene from triangles, dropping degenerate ones with counts
    /// in the report (spec section 1). `materials` gets a default material
    /// when empty; material indices past the end are an error.
    pub fn from_triangles(
        name: impl Into<String>,
        source: impl Into<String>,
        triangles: Vec<Triangle>,
        mut materials: Vec<Material>,
    ) -> Result<Scene, SceneError> {
        let source = source.into();
        if materials.is_empty() {
            materials.push(Material::default());
        }
        let mut report = LoadReport { source: source.clone(), input_triangles: triangles.len(), ..Default::default() };
        let mut kept = Vec::with_capacity(triangles.len());
        for tri in triangles {
            if tri.material as usize >= materials.len() {
                return Err(SceneError::IndexOutOfRange {
                    file: PathBuf::from(&source),
                    location: "material index".into(),
                    index: tri.material as u64,
                    len: materials.len() as u64,
                });
            }
            if tri.is_degenerate() {
                report.dropped_triangles += 1;
                if !tri.positions.iter().all(|p| p.is_finite()) {
                    report.dropped_non_finite += 1;
                }
            } else {
                kept.push(tri);
            }
        }
        if kept.is_empty() {
            return Err(SceneError::Empty { file: PathBuf::from(&source), dropped: report.dropped_triangles });
        }
        Ok(Scene {
            name: name.into(),
            triangles: kept,
            materials,
            textures: Vec::new(),
            camera: None,
            lights: Vec::new(),
            report,
        })
    }

    /// The AABB `B` of the kept triangles' vertices (spec section 1).
    pub fn bounds(&self) -> Bounds {
        let mut min = Vec3::splat(f32::INFINITY);
        let mut max = Vec3::splat(f32::NEG_INFINITY);
        for t in &self.triangles {
            for p in t.positions {
                min = min.min(p);
                max = max.max(p);
            }
        }
        if self.triangles.is_empty() {
            min = Vec3::ZERO;
            max = Vec3::ZERO;
        }
        Bounds { min, max }
    }

    /// The scene's camera, or one that frames the bounds: looking at the
    /// centre from the direction `(1, 0.6, 1.4)` (a three-quarter view from
    /// above, +Y up), far enough that the bounding sphere fits a 40 degree
    /// vertical field of view. This choice is ours; the spec is silent.
    pub fn camera_or_framed(&self) -> Camera {
        self.camera.unwrap_or_else(|| frame_bounds(self.bounds()))
    }

    /// Materials with a base-colour texture that some triangle uses.
    pub fn textured_materials(&self) -> u32 {
        let mut used = vec![false; self.materials.len()];
        for t in &self.triangles {
            if let Some(u) = used.get_mut(t.material as usize) {
                *u = true;
            }
        }
        let textured = |(i, m): (usize, &Material)| {
            used[i] && m.base_color_texture.is_some_and(|t| (t as usize) < self.textures.len())
        };
        self.materials.iter().enumerate().filter(|&im| textured(im)).count() as u32
    }
}

/// A camera framing `bounds` as [`Scene::camera_or_framed`] describes.
pub fn frame_bounds(bounds: Bounds) -> Camera {
    let vfov_deg = 40.0_f32;
    let center = bounds.center();
    let radius = (bounds.diagonal() * 0.5).max(1e-6);
    let distance = radius / (vfov_deg.to_radians() * 0.5).sin();
    let dir = Vec3::new(1.0, 0.6, 1.4).normalize();
    Camera { eye: center + dir * distance, target: center, up: Vec3::Y, vfov_deg }
}

/// Loads `builtin:NAME` or a file path.
///
/// ```
/// let scene = rayorder_scene::open("builtin:corner").unwrap();
/// assert!(!scene.triangles.is_empty());
/// let camera = scene.camera_or_framed();
/// assert!(camera.basis(64, 48).is_ok());
/// // A missing file is an error, not a panic.
/// assert!(rayorder_scene::open("no/such/file.obj").is_err());
/// ```
pub fn open(spec: &str) -> Result<Scene, SceneError> {
    open_with(spec, &LoadOptions::default())
}

/// [`open`] with the given [`LoadOptions`] (for files).
pub fn open_with(spec: &str, options: &LoadOptions) -> Result<Scene, SceneError> {
    if let Some(name) = spec.strip_prefix("builtin:") {
        builtin::build(name)
    } else {
        load_scene_with(Path::new(spec), options)
    }
}

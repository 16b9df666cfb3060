//! glTF 2.0, `.gltf` (JSON) and `.glb` (binary), through the `gltf` crate's
//! document model, with buffers, images and accessors read here so that
//! every URI is checked before anything is read and every size and index is
//! checked before use.
//!
//! - The default scene's node tree is walked (all scenes' when there is no
//!   default; all parentless nodes when there are no scenes), node
//!   transforms accumulated; positions go to world space, normals through
//!   the inverse transpose of the 3x3 part (not renormalised: the renderer
//!   normalises the blend, spec section 3). No winding flip: the spec has no
//!   culling (section 2).
//! - Every primitive of mode TRIANGLES, TRIANGLE_STRIP or TRIANGLE_FAN is
//!   loaded (strips and fans expanded with the glTF winding), indexed or not
//!   (spec section 1); points and lines are skipped with a warning.
//! - URIs: `data:` URIs are decoded; any other scheme, an absolute path, or
//!   a relative path whose normalised form leaves the scene's folder is
//!   refused ([`SceneError::UriOutsideScene`]). All buffer and image URIs
//!   are checked before any of them is read.
//! - The first node (in traversal order) with a perspective camera gives
//!   the scene's camera: eye at the node's world translation, looking along
//!   its -Z, up its +Y, vertical field of view from `yfov`.

use super::{check_triangle_count, check_vertex_count, decode_texture, finish, read_limited, Loaded};
use crate::{Material, Scene, SceneError, Texture, Triangle, MAX_BYTES};
use ::gltf as gl;
use gl::accessor::{DataType, Dimensions};
use gl::json::Value;
use gl::mesh::{Mode, Semantic};
use glam::{Mat3, Mat4, Vec2, Vec3};
use rayorder_core::camera::Camera;
use std::borrow::Cow;
use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};
use std::rc::Rc;

/// Loads a `.gltf` or `.glb` file (detected by the `glTF` magic, not the
/// extension).
pub fn load_gltf(path: &Path) -> Result<Scene, SceneError> {
    let bytes = read_limited(path)?;
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let (json, blob) = if bytes.starts_with(b"glTF") { split_glb(path, &bytes)? } else { (&bytes[..], None) };
    let json = trim_json(json);
    let root: gl::json::Root = gl::json::deserialize::from_slice(json).map_err(|e| SceneError::Parse {
        file: path.to_path_buf(),
        location: format!("JSON line {}, column {}", e.line(), e.column()),
        message: e.to_string(),
    })?;
    let doc = validate(path, json, root)?;

    // Every URI is checked before any is read.
    let mut buffer_sources = Vec::new();
    for buffer in doc.buffers() {
        let location = format!("buffer {}", buffer.index());
        let declared = buffer.length() as u64;
        if declared > MAX_BYTES {
            return Err(SceneError::TooLarge {
                file: path.to_path_buf(),
                location,
                what: "bytes".into(),
                declared,
                limit: MAX_BYTES,
            });
        }
        buffer_sources.push(match buffer.source() {
            gl::buffer::Source::Bin => None,
            gl::buffer::Source::Uri(uri) => Some(check_uri(path, &dir, uri)?),
        });
    }
    let mut image_sources = Vec::new();
    for image in doc.images() {
        image_sources.push(match image.source() {
            gl::image::Source::View { .. } => None,
            gl::image::Source::Uri { uri, .. } => Some((check_uri(path, &dir, uri)?, uri.to_string())),
        });
    }

    let mut buffers: Vec<Cow<'_, [u8]>> = Vec::with_capacity(buffer_sources.len());
    for (buffer, source) in doc.buffers().zip(&buffer_sources) {
        let location = format!("buffer {}", buffer.index());
        let data = match source {
            None => Cow::Borrowed(blob.ok_or_else(|| SceneError::Parse {
                file: path.to_path_buf(),
                location: location.clone(),
                message: "refers to the GLB binary chunk, which this file does not have".into(),
            })?),
            Some(resolved) => Cow::Owned(read_resolved(path, &location, resolved)?),
        };
        if (data.len() as u64) < buffer.length() as u64 {
            return Err(SceneError::Parse {
                file: path.to_path_buf(),
                location,
                message: format!("holds {} bytes, byteLength is {}", data.len(), buffer.length()),
            });
        }
        buffers.push(data);
    }

    let mut loader = Loader {
        file: path,
        doc: &doc,
        buffers: &buffers,
        triangles: Vec::new(),
        camera: None,
        lights: Vec::new(),
        cache: HashMap::new(),
        notes: BTreeMap::new(),
        warnings: Vec::new(),
        used_materials: vec![false; doc.materials().len() + 1],
    };
    loader.walk()?;
    let Loader { triangles, camera, lights, notes, mut warnings, used_materials, .. } = loader;

    // Materials: the file's, then a default one for primitives without a
    // material, when any.
    let mut textures: Vec<Texture> = Vec::new();
    let mut texture_of_image: HashMap<usize, Option<u32>> = HashMap::new();
    let mut materials = Vec::with_capacity(doc.materials().len() + 1);
    for (i, m) in doc.materials().enumerate() {
        let location = format!("material {i}");
        let pbr = m.pbr_metallic_roughness();
        let [r, g, b, _] = pbr.base_color_factor();
        if !(r.is_finite() && g.is_finite() && b.is_finite()) {
            return Err(SceneError::NonFinite { file: path.to_path_buf(), location, what: "baseColorFactor".into() });
        }
        let mut base_color_texture = None;
        if let (true, Some(info)) = (used_materials[i], pbr.base_color_texture()) {
            let image = info.texture().source();
            let index = image.index();
            base_color_texture = match texture_of_image.get(&index) {
                Some(&t) => t,
                None => {
                    let t = load_image(
                        path,
                        &buffers,
                        &image,
                        image_sources.get(index).and_then(|s| s.as_ref()),
                        &mut textures,
                        &mut warnings,
                    )?;
                    texture_of_image.insert(index, t);
                    t
                }
            };
        }
        materials.push(Material {
            name: m.name().unwrap_or_default().to_string(),
            base_color: [r, g, b],
            base_color_texture,
        });
    }
    let default_index = doc.materials().len();
    // With no glTF materials the default index is 0, and
    // Scene::from_triangles adds the default material there itself.
    if used_materials[default_index] && !materials.is_empty() {
        materials.push(Material::default());
    }

    for (note, count) in notes {
        warnings.push(format!("{count} x {note}"));
    }
    finish(path, Loaded { triangles, materials, textures, camera, lights, fanned_polygons: 0, warnings })
}

/// Validates the document with `gl::json`'s checks (every index in range,
/// every enum known, every required extension supported), which the
/// `gltf` wrappers rely on. The POSITION accessor's `min`/`max`, which glTF
/// requires but this loader does not use, may be missing.
fn validate(file: &Path, json: &[u8], root: gl::json::Root) -> Result<gl::Document, SceneError> {
    use gl::json::validation::{Checked, Validate};
    // The validator indexes the POSITION accessor without a check; check it
    // first so that a bad index is an error, not a panic.
    for (m, mesh) in root.meshes.iter().enumerate() {
        for (p, primitive) in mesh.primitives.iter().enumerate() {
            if let Some(index) = primitive.attributes.get(&Checked::Valid(Semantic::Positions)) {
                if index.value() >= root.accessors.len() {
                    return Err(SceneError::IndexOutOfRange {
                        file: file.to_path_buf(),
                        location: format!("meshes[{m}].primitives[{p}].attributes[\"POSITION\"]"),
                        index: index.value() as u64,
                        len: root.accessors.len() as u64,
                    });
                }
            }
        }
    }
    let errors = super::no_panic(file, "document", || {
        let mut errors = Vec::new();
        root.validate(&root, gl::json::Path::new, &mut |path, error| errors.push((path(), error)));
        Ok(errors)
    })?;
    let errors: Vec<_> = errors
        .into_iter()
        .filter(|(path, _)| {
            let p = path.as_str();
            !(p.ends_with("attributes[\"POSITION\"].min") || p.ends_with("attributes[\"POSITION\"].max"))
        })
        .collect();
    if !errors.is_empty() {
        return Err(validation_error(file, json, &errors));
    }
    Ok(gl::Document::from_json_without_validation(root))
}

/// Strips the padding some writers leave after the JSON (spaces are fine
/// for serde; NUL bytes are not).
fn trim_json(json: &[u8]) -> &[u8] {
    let end = json.iter().rposition(|&b| b != 0).map(|i| i + 1).unwrap_or(0);
    &json[..end]
}

/// Splits a GLB container into its JSON chunk and optional BIN chunk.
fn split_glb<'a>(file: &Path, bytes: &'a [u8]) -> Result<(&'a [u8], Option<&'a [u8]>), SceneError> {
    let err = |message: String| SceneError::Parse { file: file.to_path_buf(), location: "GLB header".into(), message };
    let u32_at =
        |at: usize| -> Option<u32> { bytes.get(at..at + 4).map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]])) };
    let version = u32_at(4).ok_or_else(|| err("truncated header".into()))?;
    if version != 2 {
        return Err(SceneError::Unsupported {
            file: file.to_path_buf(),
            location: "GLB header".into(),
            what: format!("binary glTF version {version}"),
        });
    }
    let length = u32_at(8).ok_or_else(|| err("truncated header".into()))? as usize;
    if length < 12 || length > bytes.len() {
        return Err(err(format!("declared length {length} does not fit the file's {} bytes", bytes.len())));
    }
    let mut pos = 12usize;
    let mut json = None;
    let mut bin = None;
    while pos + 8 <= length {
        let chunk_len = u32_at(pos).ok_or_else(|| err("truncated chunk".into()))? as usize;
        let chunk_type = u32_at(pos + 4).ok_or_else(|| err("truncated chunk".into()))?;
        let start = pos + 8;
        let end = start
            .checked_add(chunk_len)
            .filter(|&e| e <= length)
            .ok_or_else(|| err(format!("chunk at byte {pos} of length {chunk_len} runs past the end")))?;
        match chunk_type {
            0x4E4F_534A if json.is_none() => json = Some(&bytes[start..end]),
            0x004E_4942 if json.is_some() && bin.is_none() => bin = Some(&bytes[start..end]),
            _ if json.is_none() => return Err(err("the first chunk is not JSON".into())),
            _ => {} // Unknown chunks are ignored (glTF 2.0, 4.4.3).
        }
        pos = end;
    }
    let json = json.ok_or_else(|| err("no JSON chunk".into()))?;
    Ok((json, bin))
}

/// Where a URI's bytes come from, once it is known to be allowed.
enum Resolved<'u> {
    /// A `data:` URI: its payload (after the comma) and whether it is base64.
    Data { payload: &'u str, base64: bool },
    /// A file inside the scene's folder.
    File(PathBuf),
}

/// Checks a buffer or image URI: `data:` is allowed; any other scheme, an
/// absolute path, or a relative path that leaves the scene's folder after
/// normalisation is refused.
fn check_uri<'u>(file: &Path, dir: &Path, uri: &'u str) -> Result<Resolved<'u>, SceneError> {
    let refuse = || SceneError::UriOutsideScene { file: file.to_path_buf(), uri: uri.to_string() };
    let parse = |message: &str| SceneError::Parse {
        file: file.to_path_buf(),
        location: format!("URI `{}`", shorten(uri)),
        message: message.to_string(),
    };
    if let Some(scheme_len) = scheme_length(uri) {
        if !uri[..scheme_len].eq_ignore_ascii_case("data") {
            return Err(refuse());
        }
        let rest = &uri[scheme_len + 1..];
        let comma = rest.find(',').ok_or_else(|| parse("data URI without a comma"))?;
        let base64 = rest[..comma].to_ascii_lowercase().ends_with(";base64");
        return Ok(Resolved::Data { payload: &rest[comma + 1..], base64 });
    }
    // A relative reference: drop any query or fragment, percent-decode.
    let raw = uri.split(['?', '#']).next().unwrap_or("");
    let decoded = percent_decode(raw).ok_or_else(|| parse("bad percent-encoding"))?;
    let decoded = String::from_utf8(decoded).map_err(|_| parse("percent-decoded path is not UTF-8"))?;
    if decoded.is_empty() {
        return Err(parse("empty URI"));
    }
    let decoded = decoded.replace('\\', "/");
    if decoded.starts_with('/') || decoded.contains(':') || decoded.contains('\0') {
        return Err(refuse());
    }
    let mut parts: Vec<&str> = Vec::new();
    for segment in decoded.split('/') {
        match segment {
            "" | "." => {}
            ".." => {
                if parts.pop().is_none() {
                    return Err(refuse());
                }
            }
            s => parts.push(s),
        }
    }
    if parts.is_empty() {
        return Err(parse("URI names no file"));
    }
    let mut path = dir.to_path_buf();
    path.extend(parts);
    // Lexically inside; a symlink inside the folder may still lead out.
    if !super::resolves_inside(dir, &path) {
        return Err(refuse());
    }
    Ok(Resolved::File(path))
}

/// The length of the URI's scheme (RFC 3986: a letter, then letters, digits,
/// `+`, `-`, `.`, then `:` before any `/`, `?` or `#`), if it has one.
fn scheme_length(uri: &str) -> Option<usize> {
    let colon = uri.find(':')?;
    let scheme = &uri[..colon];
    let mut chars = scheme.chars();
    let first = chars.next()?;
    (first.is_ascii_alphabetic() && chars.all(|c| c.is_ascii_alphanumeric() || matches!(c, '+' | '-' | '.')))
        .then_some(colon)
}

fn percent_decode(s: &str) -> Option<Vec<u8>> {
    let bytes = s.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = bytes.get(i + 1..i + 3)?;
            let hex = std::str::from_utf8(hex).ok()?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    Some(out)
}

/// Decodes standard or URL-safe base64; padding optional, ASCII whitespace
/// skipped.
fn base64_decode(s: &str) -> Option<Vec<u8>> {
    let mut out = Vec::with_capacity(s.len() / 4 * 3 + 3);
    let mut acc: u32 = 0;
    let mut bits = 0u32;
    let mut padding = false;
    for &c in s.as_bytes() {
        let v = match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' | b'-' => 62,
            b'/' | b'_' => 63,
            b'=' => {
                padding = true;
                continue;
            }
            b' ' | b'\t' | b'\r' | b'\n' => continue,
            _ => return None,
        };
        if padding {
            return None; // data after padding
        }
        acc = (acc << 6) | u32::from(v);
        bits += 6;
        if bits >= 8 {
            bits -= 8;
            out.push((acc >> bits) as u8);
            acc &= (1 << bits) - 1;
        }
    }
    Some(out)
}

fn shorten(uri: &str) -> String {
    if uri.len() > 60 {
        let cut = (0..=60).rev().find(|&i| uri.is_char_boundary(i)).unwrap_or(0);
        format!("{}...", &uri[..cut])
    } else {
        uri.to_string()
    }
}

/// Reads the bytes of an allowed URI.
fn read_resolved(file: &Path, location: &str, resolved: &Resolved<'_>) -> Result<Vec<u8>, SceneError> {
    match resolved {
        Resolved::File(p) => read_limited(p),
        Resolved::Data { payload, base64 } => {
            let data = if *base64 { base64_decode(payload) } else { percent_decode(payload) };
            data.ok_or_else(|| SceneError::Parse {
                file: file.to_path_buf(),
                location: location.to_string(),
                message: "bad data URI payload".into(),
            })
        }
    }
}

/// Decodes one image for a base colour texture. A missing or undecodable
/// image is a warning (`Ok(None)`), a side past the limit an error.
fn load_image(
    file: &Path,
    buffers: &[Cow<'_, [u8]>],
    image: &gl::Image<'_>,
    source: Option<&(Resolved<'_>, String)>,
    textures: &mut Vec<Texture>,
    warnings: &mut Vec<String>,
) -> Result<Option<u32>, SceneError> {
    let location = format!("image {}", image.index());
    let (bytes, name): (Cow<'_, [u8]>, String) = match (image.source(), source) {
        (gl::image::Source::View { view, .. }, _) => {
            (Cow::Borrowed(view_slice(file, buffers, &view)?), format!("embedded #{}", image.index()))
        }
        (gl::image::Source::Uri { .. }, Some((resolved, uri))) => {
            let name = match resolved {
                Resolved::File(p) => p.display().to_string(),
                Resolved::Data { .. } => format!("embedded #{}", image.index()),
            };
            match read_resolved(file, &location, resolved) {
                Ok(b) => (Cow::Owned(b), name),
                Err(SceneError::Io { source, .. }) => {
                    warnings.push(format!("{location}: `{}` not read ({source}); untextured", shorten(uri)));
                    return Ok(None);
                }
                Err(e) => return Err(e),
            }
        }
        (gl::image::Source::Uri { .. }, None) => return Ok(None),
    };
    match decode_texture(&bytes, name.clone(), file, &location)? {
        Ok(texture) => {
            textures.push(texture);
            Ok(Some(textures.len() as u32 - 1))
        }
        Err(reason) => {
            warnings.push(format!("{location}: {name} not decoded ({reason}); untextured"));
            Ok(None)
        }
    }
}

/// The bytes of a buffer view, bounds-checked.
fn view_slice<'b>(
    file: &Path,
    buffers: &'b [Cow<'_, [u8]>],
    view: &gl::buffer::View<'_>,
) -> Result<&'b [u8], SceneError> {
    let buffer = buffers.get(view.buffer().index()).ok_or_else(|| SceneError::IndexOutOfRange {
        file: file.to_path_buf(),
        location: format!("bufferView {}", view.index()),
        index: view.buffer().index() as u64,
        len: buffers.len() as u64,
    })?;
    let start = view.offset();
    view.offset().checked_add(view.length()).and_then(|end| buffer.get(start..end)).ok_or_else(|| SceneError::Parse {
        file: file.to_path_buf(),
        location: format!("bufferView {}", view.index()),
        message: format!(
            "bytes {}..+{} run past the end of buffer {} ({} bytes)",
            start,
            view.length(),
            view.buffer().index(),
            buffer.len()
        ),
    })
}

/// A primitive's attributes in the primitive's own space.
struct PrimData {
    positions: Vec<Vec3>,
    normals: Option<Vec<Vec3>>,
    uvs: Option<Vec<Vec2>>,
    /// Triangles as index triples into the attributes.
    triangles: Vec<[u32; 3]>,
}

struct Loader<'a, 'b> {
    file: &'a Path,
    doc: &'a gl::Document,
    buffers: &'a [Cow<'b, [u8]>],
    triangles: Vec<Triangle>,
    camera: Option<Camera>,
    /// `KHR_lights_punctual` lights of the nodes walked, world space.
    lights: Vec<crate::Light>,
    cache: HashMap<(usize, usize), Rc<PrimData>>,
    /// Aggregated notes: text -> count.
    notes: BTreeMap<String, usize>,
    warnings: Vec<String>,
    /// Per glTF material, then the default one (last).
    used_materials: Vec<bool>,
}

impl Loader<'_, '_> {
    fn walk(&mut self) -> Result<(), SceneError> {
        let node_count = self.doc.nodes().len();
        let root_lists: Vec<Vec<usize>> = match self.doc.default_scene() {
            Some(scene) => vec![scene.nodes().map(|n| n.index()).collect()],
            None if self.doc.scenes().len() > 0 => {
                self.doc.scenes().map(|s| s.nodes().map(|n| n.index()).collect()).collect()
            }
            None => {
                let mut has_parent = vec![false; node_count];
                for node in self.doc.nodes() {
                    for child in node.children() {
                        has_parent[child.index()] = true;
                    }
                }
                self.warnings.push("the file has no scene; all parentless nodes are loaded".into());
                (0..node_count).filter(|&i| !has_parent[i]).map(|i| vec![i]).collect()
            }
        };
        let nodes: Vec<gl::Node<'_>> = self.doc.nodes().collect();
        for roots in root_lists {
            let mut visited = vec![false; node_count];
            let mut stack: Vec<(usize, Mat4)> = roots.iter().rev().map(|&r| (r, Mat4::IDENTITY)).collect();
            while let Some((index, parent)) = stack.pop() {
                let node = nodes.get(index).ok_or_else(|| SceneError::IndexOutOfRange {
                    file: self.file.to_path_buf(),
                    location: "node hierarchy".into(),
                    index: index as u64,
                    len: node_count as u64,
                })?;
                if std::mem::replace(&mut visited[index], true) {
                    return Err(SceneError::Parse {
                        file: self.file.to_path_buf(),
                        location: format!("node {index}"),
                        message: "reached twice: the node hierarchy has a cycle or a node with two parents".into(),
                    });
                }
                let world = parent * self.local_matrix(node)?;
                if !world.is_finite() {
                    return Err(SceneError::NonFinite {
                        file: self.file.to_path_buf(),
                        location: format!("node {index}"),
                        what: "world transform (accumulated)".into(),
                    });
                }
                if self.camera.is_none() {
                    if let Some(camera) = node.camera() {
                        self.camera(index, &camera, world)?;
                    }
                }
                self.light(index, world)?;
                if let Some(mesh) = node.mesh() {
                    if node.skin().is_some() {
                        *self
                            .notes
                            .entry("skinned meshes loaded unskinned, with their node transform".into())
                            .or_default() += 1;
                    }
                    for primitive in mesh.primitives() {
                        self.primitive(&mesh, &primitive, world)?;
                    }
                }
                for child in node.children().collect::<Vec<_>>().into_iter().rev() {
                    stack.push((child.index(), world));
                }
            }
        }
        Ok(())
    }

    fn local_matrix(&self, node: &gl::Node<'_>) -> Result<Mat4, SceneError> {
        let finite = match node.transform() {
            gl::scene::Transform::Matrix { matrix } => matrix.iter().flatten().all(|v| v.is_finite()),
            gl::scene::Transform::Decomposed { translation, rotation, scale } => {
                translation.iter().chain(&rotation).chain(&scale).all(|v| v.is_finite())
            }
        };
        let m = Mat4::from_cols_array_2d(&node.transform().matrix());
        if !finite || !m.is_finite() {
            return Err(SceneError::NonFinite {
                file: self.file.to_path_buf(),
                location: format!("node {}", node.index()),
                what: "transform".into(),
            });
        }
        Ok(m)
    }

    /// The `KHR_lights_punctual` light of node `node`, if any, placed by
    /// the node's world transform: position its translation, direction its
    /// -Z (glTF: lights point along the node's -Z). Read from the JSON with
    /// the index checked, rather than through `Node::light`, which panics
    /// on a bad index.
    fn light(&mut self, node: usize, world: Mat4) -> Result<(), SceneError> {
        use gl::khr_lights_punctual::Kind;
        let json = self.doc.as_json();
        let Some(index) = json
            .nodes
            .get(node)
            .and_then(|n| n.extensions.as_ref())
            .and_then(|e| e.khr_lights_punctual.as_ref())
            .map(|l| l.light.value())
        else {
            return Ok(());
        };
        let location = format!("node {node} KHR_lights_punctual light {index}");
        let Some(light) = self.doc.lights().and_then(|mut lights| lights.nth(index)) else {
            return Err(SceneError::IndexOutOfRange {
                file: self.file.to_path_buf(),
                location,
                index: index as u64,
                len: self.doc.lights().map(|l| l.count()).unwrap_or(0) as u64,
            });
        };
        let kind = match light.kind() {
            Kind::Directional => crate::LightKind::Directional,
            Kind::Point => crate::LightKind::Point,
            Kind::Spot { inner_cone_angle, outer_cone_angle } => {
                crate::LightKind::Spot { inner_cone: inner_cone_angle, outer_cone: outer_cone_angle }
            }
        };
        let l = crate::Light {
            kind,
            position: world.transform_point3(Vec3::ZERO),
            direction: world.transform_vector3(Vec3::NEG_Z).normalize_or_zero(),
            color: light.color(),
            intensity: light.intensity(),
            range: light.range(),
        };
        l.validate().map_err(|e| SceneError::Parse {
            file: self.file.to_path_buf(),
            location,
            message: e.to_string(),
        })?;
        self.lights.push(l);
        Ok(())
    }

    fn camera(&mut self, node: usize, camera: &gl::Camera<'_>, world: Mat4) -> Result<(), SceneError> {
        let gl::camera::Projection::Perspective(p) = camera.projection() else {
            *self.notes.entry("orthographic cameras ignored".into()).or_default() += 1;
            return Ok(());
        };
        let yfov = p.yfov();
        if !yfov.is_finite() {
            return Err(SceneError::NonFinite {
                file: self.file.to_path_buf(),
                location: format!("camera {}", camera.index()),
                what: "yfov".into(),
            });
        }
        let (_, rotation, eye) = world.to_scale_rotation_translation();
        let forward = rotation * Vec3::NEG_Z;
        let up = rotation * Vec3::Y;
        let vfov_deg = yfov.to_degrees();
        if !(eye.is_finite() && forward.is_finite() && up.is_finite() && vfov_deg > 0.0 && vfov_deg < 180.0) {
            self.warnings.push(format!("camera of node {node} ignored: degenerate transform or field of view"));
            return Ok(());
        }
        self.camera = Some(Camera { eye, target: eye + forward, up, vfov_deg });
        Ok(())
    }

    fn primitive(&mut self, mesh: &gl::Mesh<'_>, primitive: &gl::Primitive<'_>, world: Mat4) -> Result<(), SceneError> {
        // Spec section 1: every triangle primitive (TRIANGLES, and strips
        // and fans expanded to triangles); points and lines have no surface.
        if !matches!(primitive.mode(), Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan) {
            let note = format!(
                "primitives of mode {:?} skipped (points and lines have no surface; triangles, strips and fans are \
                 loaded)",
                primitive.mode()
            );
            *self.notes.entry(note).or_default() += 1;
            return Ok(());
        }
        let material = match primitive.material().index() {
            Some(i) => i,
            None => self.doc.materials().len(),
        };
        let key = (mesh.index(), primitive.index());
        let data = match self.cache.get(&key) {
            Some(d) => Rc::clone(d),
            None => {
                let Some(d) = self.read_primitive(mesh, primitive)? else { return Ok(()) };
                let d = Rc::new(d);
                self.cache.insert(key, Rc::clone(&d));
                d
            }
        };
        check_triangle_count(
            self.file,
            &format!("mesh {} primitive {}", mesh.index(), primitive.index()),
            (self.triangles.len() + data.triangles.len()) as u64,
        )?;
        if let Some(used) = self.used_materials.get_mut(material) {
            *used = true;
        }
        let m3 = Mat3::from_mat4(world);
        let det = m3.determinant();
        let normal_matrix = (det != 0.0 && det.is_finite()).then(|| m3.inverse().transpose());
        let positions: Vec<Vec3> = data.positions.iter().map(|&p| world.transform_point3(p)).collect();
        let normals: Option<Vec<Vec3>> =
            data.normals.as_ref().zip(normal_matrix).map(|(ns, nm)| ns.iter().map(|&n| nm * n).collect());
        self.triangles.reserve(data.triangles.len());
        for &[a, b, c] in &data.triangles {
            let ids = [a as usize, b as usize, c as usize];
            self.triangles.push(Triangle {
                positions: ids.map(|i| positions[i]),
                normals: normals.as_ref().map(|ns| ids.map(|i| ns[i])),
                uvs: data.uvs.as_ref().map(|uvs| ids.map(|i| uvs[i])),
                material: material as u32,
            });
        }
        Ok(())
    }

    /// Reads a primitive's attributes and triangles; `None` (with a note)
    /// when it has no positions.
    fn read_primitive(
        &mut self,
        mesh: &gl::Mesh<'_>,
        primitive: &gl::Primitive<'_>,
    ) -> Result<Option<PrimData>, SceneError> {
        let where_ = format!("mesh {} primitive {}", mesh.index(), primitive.index());
        let Some(pos_acc) = primitive.get(&Semantic::Positions) else {
            *self.notes.entry("primitives without POSITION skipped".into()).or_default() += 1;
            return Ok(None);
        };
        let loc = |acc: &gl::Accessor<'_>, what: &str| format!("accessor {} ({what} of {where_})", acc.index());
        let n = pos_acc.count();
        check_vertex_count(self.file, &loc(&pos_acc, "POSITION"), n as u64)?;
        expect_type(self.file, &pos_acc, &loc(&pos_acc, "POSITION"), Dimensions::Vec3, &[DataType::F32])?;
        let raw = self.read_floats(&pos_acc, &loc(&pos_acc, "POSITION"))?;
        // Non-finite positions are kept: spec section 1 drops such
        // triangles as degenerate and counts them.
        let positions: Vec<Vec3> = raw.chunks_exact(3).map(Vec3::from_slice).collect();

        let normals = match primitive.get(&Semantic::Normals) {
            None => None,
            Some(acc) => {
                let l = loc(&acc, "NORMAL");
                expect_count(self.file, &acc, &l, n)?;
                expect_type(self.file, &acc, &l, Dimensions::Vec3, &[DataType::F32])?;
                let raw = self.read_floats(&acc, &l)?;
                if !raw.iter().all(|v| v.is_finite()) {
                    return Err(SceneError::NonFinite {
                        file: self.file.to_path_buf(),
                        location: l,
                        what: "normal".into(),
                    });
                }
                Some(raw.chunks_exact(3).map(Vec3::from_slice).collect())
            }
        };

        let uv_set =
            primitive.material().pbr_metallic_roughness().base_color_texture().map(|t| t.tex_coord()).unwrap_or(0);
        let uvs = match primitive.get(&Semantic::TexCoords(uv_set)) {
            None => None,
            Some(acc) => {
                let l = loc(&acc, &format!("TEXCOORD_{uv_set}"));
                expect_count(self.file, &acc, &l, n)?;
                expect_type(self.file, &acc, &l, Dimensions::Vec2, &[DataType::F32, DataType::U8, DataType::U16])?;
                let raw = self.read_floats(&acc, &l)?;
                if !raw.iter().all(|v| v.is_finite()) {
                    return Err(SceneError::NonFinite {
                        file: self.file.to_path_buf(),
                        location: l,
                        what: "texture coordinate".into(),
                    });
                }
                Some(raw.chunks_exact(2).map(Vec2::from_slice).collect())
            }
        };

        // The primitive's vertex sequence: its indices, or 0..n; its
        // triangle count is checked before anything is read.
        let mode = primitive.mode();
        let triangle_count = |entries: usize| match mode {
            Mode::Triangles => entries / 3,
            _ => entries.saturating_sub(2),
        } as u64;
        let sequence: Vec<u32> = match primitive.indices() {
            Some(acc) => {
                let l = loc(&acc, "indices");
                check_triangle_count(self.file, &l, triangle_count(acc.count()))?;
                expect_type(self.file, &acc, &l, Dimensions::Scalar, &[DataType::U8, DataType::U16, DataType::U32])?;
                let indices = self.read_indices(&acc, &l)?;
                if let Some(&bad) = indices.iter().find(|&&i| i as usize >= n) {
                    return Err(SceneError::IndexOutOfRange {
                        file: self.file.to_path_buf(),
                        location: l,
                        index: u64::from(bad),
                        len: n as u64,
                    });
                }
                indices
            }
            None => {
                check_triangle_count(self.file, &where_, triangle_count(n))?;
                (0..n as u32).collect()
            }
        };
        let list = if primitive.indices().is_some() { "index lists" } else { "vertex lists" };
        let triangles = triangles_of(mode, &sequence);
        if mode == Mode::Triangles && sequence.len() % 3 != 0 {
            let note = format!("{list} whose length is not a multiple of 3 (extra entries ignored)");
            *self.notes.entry(note).or_default() += 1;
        }
        if mode != Mode::Triangles && !sequence.is_empty() && sequence.len() < 3 {
            *self.notes.entry(format!("strips or fans of fewer than 3 {list} entries (no triangle)")).or_default() += 1;
        }
        Ok(Some(PrimData { positions, normals, uvs, triangles }))
    }

    /// The accessor's elements, tightly packed (`count * element size`
    /// bytes), sparse substitution applied. The caller has checked `count`.
    fn accessor_bytes(&self, acc: &gl::Accessor<'_>, location: &str) -> Result<Vec<u8>, SceneError> {
        let parse = |message: String| SceneError::Parse {
            file: self.file.to_path_buf(),
            location: location.to_string(),
            message,
        };
        let count = acc.count();
        let elem = acc.size();
        let total = count.checked_mul(elem).filter(|&t| t as u64 <= MAX_BYTES).ok_or_else(|| SceneError::TooLarge {
            file: self.file.to_path_buf(),
            location: location.to_string(),
            what: "bytes".into(),
            declared: (count as u64).saturating_mul(elem as u64),
            limit: MAX_BYTES,
        })?;
        let mut out = vec![0u8; total];
        if let Some(view) = acc.view() {
            let data = view_slice(self.file, self.buffers, &view)?;
            let stride = view.stride().unwrap_or(elem);
            if stride < elem {
                return Err(parse(format!("byteStride {stride} is smaller than the element size {elem}")));
            }
            if count > 0 {
                let end = stride
                    .checked_mul(count - 1)
                    .and_then(|s| s.checked_add(acc.offset()))
                    .and_then(|s| s.checked_add(elem))
                    .filter(|&e| e <= data.len());
                if end.is_none() {
                    return Err(parse(format!(
                        "{count} elements at offset {} with stride {stride} run past the end of bufferView {} ({} bytes)",
                        acc.offset(),
                        view.index(),
                        data.len()
                    )));
                }
            }
            for (i, chunk) in out.chunks_exact_mut(elem).enumerate() {
                let s = acc.offset() + i * stride;
                chunk.copy_from_slice(&data[s..s + elem]);
            }
        }
        if let Some(sparse) = acc.sparse() {
            let n = sparse.count();
            if n > count {
                return Err(parse(format!("sparse count {n} exceeds the accessor count {count}")));
            }
            let indices = sparse.indices();
            let index_size = match indices.index_type() {
                gl::accessor::sparse::IndexType::U8 => 1,
                gl::accessor::sparse::IndexType::U16 => 2,
                gl::accessor::sparse::IndexType::U32 => 4,
            };
            let index_data = view_slice(self.file, self.buffers, &indices.view())?;
            let index_bytes = indices
                .offset()
                .checked_add(n * index_size)
                .and_then(|end| index_data.get(indices.offset()..end))
                .ok_or_else(|| parse("sparse indices run past the end of their bufferView".into()))?;
            let values = sparse.values();
            let value_data = view_slice(self.file, self.buffers, &values.view())?;
            let value_bytes = values
                .offset()
                .checked_add(n * elem)
                .and_then(|end| value_data.get(values.offset()..end))
                .ok_or_else(|| parse("sparse values run past the end of their bufferView".into()))?;
            for (j, raw) in index_bytes.chunks_exact(index_size).enumerate() {
                let index = match raw {
                    [a] => u32::from(*a),
                    [a, b] => u32::from(u16::from_le_bytes([*a, *b])),
                    [a, b, c, d] => u32::from_le_bytes([*a, *b, *c, *d]),
                    _ => 0,
                } as usize;
                if index >= count {
                    return Err(SceneError::IndexOutOfRange {
                        file: self.file.to_path_buf(),
                        location: format!("{location}: sparse index {j}"),
                        index: index as u64,
                        len: count as u64,
                    });
                }
                out[index * elem..(index + 1) * elem].copy_from_slice(&value_bytes[j * elem..(j + 1) * elem]);
            }
        }
        Ok(out)
    }

    /// Float components (normalised integers mapped to `[0, 1]` or `[-1, 1]`).
    fn read_floats(&self, acc: &gl::Accessor<'_>, location: &str) -> Result<Vec<f32>, SceneError> {
        let bytes = self.accessor_bytes(acc, location)?;
        let normalized = acc.normalized();
        Ok(match acc.data_type() {
            DataType::F32 => bytes.chunks_exact(4).map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]])).collect(),
            DataType::U8 => {
                bytes.iter().map(|&b| if normalized { f32::from(b) / 255.0 } else { f32::from(b) }).collect()
            }
            DataType::I8 => bytes
                .iter()
                .map(|&b| {
                    let v = f32::from(b as i8);
                    if normalized {
                        (v / 127.0).max(-1.0)
                    } else {
                        v
                    }
                })
                .collect(),
            DataType::U16 => bytes
                .chunks_exact(2)
                .map(|b| {
                    let v = f32::from(u16::from_le_bytes([b[0], b[1]]));
                    if normalized {
                        v / 65535.0
                    } else {
                        v
                    }
                })
                .collect(),
            DataType::I16 => bytes
                .chunks_exact(2)
                .map(|b| {
                    let v = f32::from(i16::from_le_bytes([b[0], b[1]]));
                    if normalized {
                        (v / 32767.0).max(-1.0)
                    } else {
                        v
                    }
                })
                .collect(),
            DataType::U32 => {
                bytes.chunks_exact(4).map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f32).collect()
            }
        })
    }

    fn read_indices(&self, acc: &gl::Accessor<'_>, location: &str) -> Result<Vec<u32>, SceneError> {
        let bytes = self.accessor_bytes(acc, location)?;
        Ok(match acc.data_type() {
            DataType::U8 | DataType::I8 => bytes.iter().map(|&b| u32::from(b)).collect(),
            DataType::U16 | DataType::I16 => {
                bytes.chunks_exact(2).map(|b| u32::from(u16::from_le_bytes([b[0], b[1]]))).collect()
            }
            DataType::U32 | DataType::F32 => {
                bytes.chunks_exact(4).map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]])).collect()
            }
        })
    }
}

fn expect_type(
    file: &Path,
    acc: &gl::Accessor<'_>,
    location: &str,
    dims: Dimensions,
    types: &[DataType],
) -> Result<(), SceneError> {
    if acc.dimensions() != dims || !types.contains(&acc.data_type()) {
        return Err(SceneError::Unsupported {
            file: file.to_path_buf(),
            location: location.to_string(),
            what: format!(
                "accessor of type {:?} {:?} (expected {dims:?} of {types:?}; KHR_mesh_quantization is not supported)",
                acc.dimensions(),
                acc.data_type()
            ),
        });
    }
    Ok(())
}

fn expect_count(file: &Path, acc: &gl::Accessor<'_>, location: &str, n: usize) -> Result<(), SceneError> {
    if acc.count() != n {
        return Err(SceneError::Parse {
            file: file.to_path_buf(),
            location: location.to_string(),
            message: format!("has {} elements, POSITION has {n}", acc.count()),
        });
    }
    Ok(())
}

/// Turns the first glTF validation error into a [`SceneError`]; a reference
/// past its array becomes [`SceneError::IndexOutOfRange`] with the value and
/// the array's length read back from the JSON.
fn validation_error(file: &Path, json: &[u8], errors: &[(gl::json::Path, gl::json::validation::Error)]) -> SceneError {
    use gl::json::validation::Error as V;
    let Some((path, error)) = errors.first() else {
        return SceneError::Parse { file: file.to_path_buf(), location: "document".into(), message: "invalid".into() };
    };
    let location = path.as_str().to_string();
    let more = if errors.len() > 1 { format!(" (and {} more problems)", errors.len() - 1) } else { String::new() };
    match error {
        V::IndexOutOfBounds => {
            let value: Option<Value> = gl::json::deserialize::from_slice(json).ok();
            let index = value.as_ref().and_then(|v| json_at(v, &location)).and_then(Value::as_u64).unwrap_or(u64::MAX);
            let len = value
                .as_ref()
                .and_then(|v| collection_of(&location).and_then(|c| v.get(c)))
                .and_then(Value::as_array)
                .map(|a| a.len() as u64)
                .unwrap_or(0);
            SceneError::IndexOutOfRange { file: file.to_path_buf(), location, index, len }
        }
        V::Unsupported => SceneError::Unsupported { file: file.to_path_buf(), location, what: format!("value{more}") },
        V::Missing => SceneError::Parse { file: file.to_path_buf(), location, message: format!("missing{more}") },
        V::Invalid => SceneError::Parse { file: file.to_path_buf(), location, message: format!("invalid value{more}") },
        V::Oversize => SceneError::Parse { file: file.to_path_buf(), location, message: format!("oversize{more}") },
    }
}

/// The triangles of a primitive of `mode` over its vertex `sequence`
/// (glTF 2.0, section 3.7.2.1 "Topology Types"): TRIANGLES takes each
/// triple (a trailing partial triple is ignored); TRIANGLE_STRIP makes
/// triangle `i` of `{v_i, v_{i+(1+i%2)}, v_{i+(2-i%2)}}`, so every triangle
/// keeps the strip's winding; TRIANGLE_FAN makes triangle `i` of
/// `{v_{i+1}, v_{i+2}, v_0}`. Other modes have no triangles.
pub(crate) fn triangles_of(mode: Mode, sequence: &[u32]) -> Vec<[u32; 3]> {
    let v = sequence;
    match mode {
        Mode::Triangles => v.chunks_exact(3).map(|t| [t[0], t[1], t[2]]).collect(),
        Mode::TriangleStrip => {
            (0..v.len().saturating_sub(2)).map(|i| [v[i], v[i + 1 + i % 2], v[i + 2 - i % 2]]).collect()
        }
        Mode::TriangleFan => (0..v.len().saturating_sub(2)).map(|i| [v[i + 1], v[i + 2], v[0]]).collect(),
        _ => Vec::new(),
    }
}

/// The value at a glTF JSON path such as `meshes[0].primitives[1].material`
/// or `meshes[0].primitives[0].attributes["POSITION"]`.
fn json_at<'v>(root: &'v Value, path: &str) -> Option<&'v Value> {
    let mut value = root;
    let mut rest = path.split(" = ").next().unwrap_or(path);
    while !rest.is_empty() {
        if let Some(r) = rest.strip_prefix('.') {
            rest = r;
        } else if let Some(r) = rest.strip_prefix("[\"") {
            let end = r.find("\"]")?;
            value = value.get(&r[..end])?;
            rest = &r[end + 2..];
        } else if let Some(r) = rest.strip_prefix('[') {
            let end = r.find(']')?;
            value = value.get(r[..end].parse::<usize>().ok()?)?;
            rest = &r[end + 1..];
        } else {
            let end = rest.find(['.', '[']).unwrap_or(rest.len());
            value = value.get(&rest[..end])?;
            rest = &rest[end..];
        }
    }
    Some(value)
}

/// The top-level array a reference field points into, from the path's last
/// field name.
fn collection_of(path: &str) -> Option<&'static str> {
    let path = path.split(" = ").next().unwrap_or(path);
    let field = path.rsplit('.').next()?.split('[').next()?;
    Some(match field {
        "bufferView" => "bufferViews",
        "buffer" => "buffers",
        "node" | "children" | "joints" | "skeleton" | "nodes" => "nodes",
        "input" | "output" | "indices" | "attributes" | "targets" | "inverseBindMatrices" => "accessors",
        "index" => "textures",
        "material" => "materials",
        "camera" => "cameras",
        "mesh" => "meshes",
        "skin" => "skins",
        "scene" => "scenes",
        "source" => "images",
        "sampler" if !path.starts_with("animations") => "samplers",
        _ => return None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_round_trip() {
        assert_eq!(base64_decode("aGVsbG8=").as_deref(), Some(&b"hello"[..]));
        assert_eq!(base64_decode("aGVsbG8").as_deref(), Some(&b"hello"[..]));
        assert_eq!(base64_decode("AAEC/w==").as_deref(), Some(&[0u8, 1, 2, 255][..]));
        assert!(base64_decode("a*b").is_none());
    }

    #[test]
    fn uri_checks() {
        let dir = Path::new("/scene");
        let f = Path::new("/scene/a.gltf");
        assert!(matches!(check_uri(f, dir, "a%20b.bin"), Ok(Resolved::File(p)) if p == Path::new("/scene/a b.bin")));
        assert!(matches!(check_uri(f, dir, "x/../b.bin"), Ok(Resolved::File(p)) if p == Path::new("/scene/b.bin")));
        for bad in ["../secret.bin", "/etc/passwd", "file:///etc/passwd", "http://x/y", "x/../../y", "%2E%2E/y", "C:/x"]
        {
            assert!(matches!(check_uri(f, dir, bad), Err(SceneError::UriOutsideScene { .. })), "{bad}");
        }
        assert!(matches!(check_uri(f, dir, "data:application/octet-stream;base64,AAAA"), Ok(Resolved::Data { .. })));
    }

    #[test]
    fn json_paths() {
        let v: Value = gl::json::deserialize::from_slice(
            br#"{"meshes":[{"primitives":[{"attributes":{"POSITION":7},"material":3}]}],"materials":[{}]}"#,
        )
        .unwrap();
        assert_eq!(json_at(&v, "meshes[0].primitives[0].material").and_then(Value::as_u64), Some(3));
        assert_eq!(json_at(&v, "meshes[0].primitives[0].attributes[\"POSITION\"]").and_then(Value::as_u64), Some(7));
        assert_eq!(collection_of("meshes[0].primitives[0].material"), Some("materials"));
        assert_eq!(collection_of("meshes[0].primitives[0].attributes[\"POSITION\"]"), Some("accessors"));
    }
}

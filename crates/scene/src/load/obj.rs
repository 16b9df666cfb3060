//! Wavefront OBJ geometry (own line parser, so that every error names its
//! line) with MTL materials parsed by `tobj`.
//!
//! Supported: `v x y z [w]` (optional `w` divides, extra colour values are
//! ignored), `vt u [v [w]]`, `vn x y z`, `f` with `v`, `v/vt`, `v//vn` and
//! `v/vt/vn` corners and absolute or negative (relative) indices, `usemtl`,
//! `mtllib`. Points and lines (`p`, `l`), groups, smoothing groups and other
//! statements are ignored. Polygons are fanned as `(a,b,c), (a,c,d), ...`
//! (spec section 1); faces with fewer than three corners are skipped with a
//! warning. Absolute indices are checked after the whole file is read, so a
//! face may name a vertex defined later.

use super::{
    check_triangle_count, check_vertex_count, decode_texture, finish, flip_v, no_panic, read_limited, resolves_inside,
    LoadOptions, Loaded,
};
use crate::{Material, Scene, SceneError, Texture, Triangle};
use glam::{Vec2, Vec3};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// Marks a corner without a texture coordinate or normal.
const NONE: u32 = u32::MAX;

/// One `f` statement: its corners are `corners[start..start + len]`.
struct Face {
    start: u32,
    len: u32,
    line: u32,
    /// Index into `Parser::material_names`, or [`NONE`] before any `usemtl`.
    material: u32,
}

/// Parsing state.
#[derive(Default)]
struct Parser {
    positions: Vec<Vec3>,
    texcoords: Vec<Vec2>,
    normals: Vec<Vec3>,
    /// `[v, vt, vn]`, zero-based; `vt`/`vn` may be [`NONE`].
    corners: Vec<[u32; 3]>,
    faces: Vec<Face>,
    triangle_count: u64,
    /// Material names in order of first `usemtl`.
    material_names: Vec<String>,
    material_lookup: HashMap<String, u32>,
    current_material: u32,
    /// Materials from the MTL files, in order.
    mtl_materials: Vec<(tobj::Material, PathBuf)>,
    mtl_by_name: HashMap<String, usize>,
    short_faces: usize,
    points_and_lines: usize,
    warnings: Vec<String>,
    /// The OBJ file's folder: material libraries and textures must resolve
    /// inside it unless `allow_outside_paths`.
    scene_dir: PathBuf,
    allow_outside_paths: bool,
}

/// Loads an OBJ file and the MTL files it names (spec section 1).
///
/// A missing MTL file is a warning in the report and leaves the default
/// material (0.8 grey); so is a texture (`map_Kd`, relative to the MTL
/// file's folder) that is missing or cannot be decoded. A material's base
/// colour is its `Kd` when declared, else 0.8 grey.
pub fn load_obj(path: &Path) -> Result<Scene, SceneError> {
    load_obj_with(path, &LoadOptions::default())
}

/// [`load_obj`] with the given [`LoadOptions`]: a material library or
/// texture that resolves (symlinks followed) outside the OBJ file's folder
/// is not read unless `allow_outside_paths`; a warning names it.
pub fn load_obj_with(path: &Path, options: &LoadOptions) -> Result<Scene, SceneError> {
    let bytes = read_limited(path)?;
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let mut p = Parser {
        current_material: NONE,
        scene_dir: dir.clone(),
        allow_outside_paths: options.allow_outside_paths,
        ..Default::default()
    };
    for (i, raw) in bytes.split(|&b| b == b'\n').enumerate() {
        let line_no = i + 1;
        let raw = raw.strip_suffix(b"\r").unwrap_or(raw);
        if raw.contains(&0) {
            return Err(parse_err(path, line_no, "binary data (not a text OBJ file)"));
        }
        let text = String::from_utf8_lossy(raw);
        p.line(path, &dir, line_no, &text)?;
    }
    p.build(path)
}

fn parse_err(file: &Path, line: usize, message: impl Into<String>) -> SceneError {
    SceneError::Parse { file: file.to_path_buf(), location: format!("line {line}"), message: message.into() }
}

fn parse_f32(file: &Path, line: usize, token: Option<&str>, what: &str) -> Result<f32, SceneError> {
    let token = token.ok_or_else(|| parse_err(file, line, format!("missing {what}")))?;
    token.parse::<f32>().map_err(|_| parse_err(file, line, format!("`{token}` is not a number ({what})")))
}

impl Parser {
    fn line(&mut self, file: &Path, dir: &Path, line_no: usize, text: &str) -> Result<(), SceneError> {
        // `#` starts a comment anywhere on a line.
        let text = text.split('#').next().unwrap_or("").trim();
        let mut words = text.split_whitespace();
        let Some(keyword) = words.next() else { return Ok(()) };
        let rest = text[keyword.len()..].trim();
        match keyword {
            "v" => {
                check_vertex_count(file, &format!("line {line_no}"), self.positions.len() as u64 + 1)?;
                let tokens: Vec<&str> = words.collect();
                let x = parse_f32(file, line_no, tokens.first().copied(), "x coordinate")?;
                let y = parse_f32(file, line_no, tokens.get(1).copied(), "y coordinate")?;
                let z = parse_f32(file, line_no, tokens.get(2).copied(), "z coordinate")?;
                let mut v = Vec3::new(x, y, z);
                if tokens.len() == 4 {
                    let w = parse_f32(file, line_no, tokens.get(3).copied(), "w coordinate")?;
                    if w == 0.0 {
                        return Err(parse_err(file, line_no, "vertex weight w is 0"));
                    }
                    v /= w;
                }
                // Non-finite positions are kept: spec section 1 drops such
                // triangles as degenerate and counts them.
                self.positions.push(v);
            }
            "vt" => {
                check_vertex_count(file, &format!("line {line_no}"), self.texcoords.len() as u64 + 1)?;
                let u = parse_f32(file, line_no, words.next(), "u coordinate")?;
                let v = match words.next() {
                    Some(t) => parse_f32(file, line_no, Some(t), "v coordinate")?,
                    None => 0.0,
                };
                if !(u.is_finite() && v.is_finite()) {
                    return Err(SceneError::NonFinite {
                        file: file.to_path_buf(),
                        location: format!("line {line_no}"),
                        what: "texture coordinate".into(),
                    });
                }
                self.texcoords.push(Vec2::new(u, flip_v(v)));
            }
            "vn" => {
                check_vertex_count(file, &format!("line {line_no}"), self.normals.len() as u64 + 1)?;
                let x = parse_f32(file, line_no, words.next(), "normal x")?;
                let y = parse_f32(file, line_no, words.next(), "normal y")?;
                let z = parse_f32(file, line_no, words.next(), "normal z")?;
                let n = Vec3::new(x, y, z);
                if !n.is_finite() {
                    return Err(SceneError::NonFinite {
                        file: file.to_path_buf(),
                        location: format!("line {line_no}"),
                        what: "normal".into(),
                    });
                }
                self.normals.push(n);
            }
            "f" | "fo" => self.face(file, line_no, words)?,
            "l" | "p" => self.points_and_lines += 1,
            "usemtl" => {
                if rest.is_empty() {
                    return Err(parse_err(file, line_no, "usemtl without a material name"));
                }
                let next = self.material_names.len() as u32;
                let id = *self.material_lookup.entry(rest.to_string()).or_insert(next);
                if id == next {
                    self.material_names.push(rest.to_string());
                }
                self.current_material = id;
            }
            "mtllib" => {
                if rest.is_empty() {
                    return Err(parse_err(file, line_no, "mtllib without a file name"));
                }
                self.mtllib(dir, rest)?;
            }
            _ => {}
        }
        Ok(())
    }

    /// Resolves one OBJ index (1-based, or negative relative to `count`).
    fn index(file: &Path, line_no: usize, token: &str, kind: &str, count: usize) -> Result<u32, SceneError> {
        let value: i64 =
            token.parse().map_err(|_| parse_err(file, line_no, format!("`{token}` is not a {kind} index")))?;
        let out_of_range = |index: u64| SceneError::IndexOutOfRange {
            file: file.to_path_buf(),
            location: format!("line {line_no}: {kind} index {value}"),
            index,
            len: count as u64,
        };
        if value == 0 {
            return Err(parse_err(file, line_no, format!("{kind} index 0 (OBJ indices start at 1)")));
        }
        if value < 0 {
            let resolved = count as i64 + value;
            if resolved < 0 {
                return Err(out_of_range(value.unsigned_abs()));
            }
            return Ok(resolved as u32);
        }
        let zero_based = (value - 1) as u64;
        // No file may hold more than MAX_VERTICES of anything, so a larger
        // index can never become valid later in the file.
        if zero_based >= crate::MAX_VERTICES as u64 {
            return Err(out_of_range(zero_based));
        }
        Ok(zero_based as u32)
    }

    fn face<'a>(
        &mut self,
        file: &Path,
        line_no: usize,
        words: impl Iterator<Item = &'a str>,
    ) -> Result<(), SceneError> {
        let start = self.corners.len();
        for word in words {
            let mut parts = word.split('/');
            let v = parts.next().unwrap_or("");
            let vt = parts.next().unwrap_or("");
            let vn = parts.next().unwrap_or("");
            if parts.next().is_some() || v.is_empty() {
                self.corners.truncate(start);
                return Err(parse_err(file, line_no, format!("bad face corner `{word}`")));
            }
            let v = Self::index(file, line_no, v, "vertex", self.positions.len())?;
            let vt = if vt.is_empty() {
                NONE
            } else {
                Self::index(file, line_no, vt, "texture coordinate", self.texcoords.len())?
            };
            let vn = if vn.is_empty() { NONE } else { Self::index(file, line_no, vn, "normal", self.normals.len())? };
            self.corners.push([v, vt, vn]);
            // Bound one giant polygon before its corners pile up.
            let fanned = (self.corners.len() - start).saturating_sub(2) as u64;
            check_triangle_count(file, &format!("line {line_no}"), self.triangle_count + fanned)?;
        }
        let len = self.corners.len() - start;
        if len < 3 {
            self.corners.truncate(start);
            self.short_faces += 1;
            return Ok(());
        }
        self.triangle_count += len as u64 - 2;
        check_triangle_count(file, &format!("line {line_no}"), self.triangle_count)?;
        self.faces.push(Face {
            start: start as u32,
            len: len as u32,
            line: line_no as u32,
            material: self.current_material,
        });
        Ok(())
    }

    /// Loads the MTL file(s) of an `mtllib` statement. The name may contain
    /// spaces; when no file has the whole name, each word is tried as a file.
    fn mtllib(&mut self, dir: &Path, rest: &str) -> Result<(), SceneError> {
        let whole = dir.join(rest);
        let names: Vec<&str> = if whole.is_file() || !rest.contains(char::is_whitespace) {
            vec![rest]
        } else {
            rest.split_whitespace().collect()
        };
        for name in names {
            let mtl_path = dir.join(name.replace('\\', "/"));
            if !self.confined(&mtl_path, "material library") {
                continue;
            }
            match load_mtl(&mtl_path)? {
                Ok((materials, by_name)) => {
                    let offset = self.mtl_materials.len();
                    for (name, i) in by_name {
                        self.mtl_by_name.entry(name).or_insert(i + offset);
                    }
                    self.mtl_materials.extend(materials.into_iter().map(|m| (m, mtl_path.clone())));
                }
                Err(reason) => self.warnings.push(format!(
                    "material library {} not read ({reason}); its materials are missing",
                    mtl_path.display()
                )),
            }
        }
        Ok(())
    }

    /// Whether `path` may be read (see [`may_read`]).
    fn confined(&mut self, path: &Path, what: &str) -> bool {
        may_read(&self.scene_dir, self.allow_outside_paths, path, what, &mut self.warnings)
    }

    fn build(mut self, file: &Path) -> Result<Scene, SceneError> {
        // Material names -> scene material indices. The scene's materials are
        // those of the MTL files in order, then the default one when a face
        // has no (known) material.
        let default_index = self.mtl_materials.len() as u32;
        let mut uses_default = false;
        let mut scene_index = Vec::with_capacity(self.material_names.len());
        for name in &self.material_names {
            match self.mtl_by_name.get(name) {
                Some(&i) => scene_index.push(i as u32),
                None => {
                    self.warnings.push(format!("material `{name}` is not defined; using the default material"));
                    scene_index.push(default_index);
                }
            }
        }

        let mut triangles = Vec::with_capacity(self.triangle_count as usize);
        let mut used = vec![false; self.mtl_materials.len()];
        let mut fanned = 0usize;
        for face in &self.faces {
            let corners = &self.corners[face.start as usize..(face.start + face.len) as usize];
            let material = if face.material == NONE { default_index } else { scene_index[face.material as usize] };
            if material == default_index {
                uses_default = true;
            } else {
                used[material as usize] = true;
            }
            let line = face.line as usize;
            let mut pos = Vec::with_capacity(corners.len());
            let mut uv = Vec::with_capacity(corners.len());
            let mut nrm = Vec::with_capacity(corners.len());
            for &[v, vt, vn] in corners {
                pos.push(lookup(file, line, "vertex", &self.positions, v)?);
                uv.push(if vt == NONE {
                    None
                } else {
                    Some(lookup(file, line, "texture coordinate", &self.texcoords, vt)?)
                });
                nrm.push(if vn == NONE { None } else { Some(lookup(file, line, "normal", &self.normals, vn)?) });
            }
            if corners.len() > 3 {
                fanned += 1;
            }
            // Fan (a,b,c), (a,c,d), ... (spec section 1).
            for k in 1..corners.len() - 1 {
                let ids = [0, k, k + 1];
                let normals = match (nrm[0], nrm[k], nrm[k + 1]) {
                    (Some(a), Some(b), Some(c)) => Some([a, b, c]),
                    _ => None,
                };
                let uvs = match (uv[0], uv[k], uv[k + 1]) {
                    (Some(a), Some(b), Some(c)) => Some([a, b, c]),
                    _ => None,
                };
                triangles.push(Triangle { positions: ids.map(|i| pos[i]), normals, uvs, material });
            }
        }

        let mut textures: Vec<Texture> = Vec::new();
        let mut texture_by_path: HashMap<PathBuf, Option<u32>> = HashMap::new();
        let mut materials = Vec::with_capacity(self.mtl_materials.len() + 1);
        for (i, (m, mtl_path)) in self.mtl_materials.iter().enumerate() {
            let location = format!("material `{}`", m.name);
            let base_color = match m.diffuse {
                Some(kd) => {
                    if !kd.iter().all(|c| c.is_finite()) {
                        return Err(SceneError::NonFinite {
                            file: mtl_path.clone(),
                            location,
                            what: "Kd colour".into(),
                        });
                    }
                    kd
                }
                None => Material::default().base_color,
            };
            let mut base_color_texture = None;
            if let (true, Some(map)) = (used[i], m.diffuse_texture.as_deref()) {
                let tex_path = texture_path(mtl_path, map);
                base_color_texture = match texture_by_path.get(&tex_path) {
                    Some(&t) => t,
                    None => {
                        let allow = self.allow_outside_paths;
                        let readable = may_read(&self.scene_dir, allow, &tex_path, "texture", &mut self.warnings);
                        let t = match readable {
                            true => load_texture(&tex_path, &location, &mut textures, &mut self.warnings)?,
                            false => None,
                        };
                        texture_by_path.insert(tex_path, t);
                        t
                    }
                };
            }
            materials.push(Material { name: m.name.clone(), base_color, base_color_texture });
        }
        if uses_default {
            materials.push(Material::default());
        }
        if self.short_faces > 0 {
            self.warnings.push(format!("{} faces with fewer than 3 corners skipped", self.short_faces));
        }
        if self.points_and_lines > 0 {
            self.warnings.push(format!("{} point and line statements ignored", self.points_and_lines));
        }
        finish(
            file,
            Loaded {
                triangles,
                materials,
                textures,
                camera: None,
                lights: Vec::new(),
                fanned_polygons: fanned,
                warnings: self.warnings,
            },
        )
    }
}

fn lookup<T: Copy>(file: &Path, line: usize, kind: &str, items: &[T], index: u32) -> Result<T, SceneError> {
    items.get(index as usize).copied().ok_or_else(|| SceneError::IndexOutOfRange {
        file: file.to_path_buf(),
        location: format!("line {line}: {kind} index {}", u64::from(index) + 1),
        index: u64::from(index),
        len: items.len() as u64,
    })
}

/// Whether `path` may be read: it resolves (symlinks followed) inside the
/// scene's folder `dir`, or `allow` (`--allow-outside-paths`) is set; else a
/// warning names it and the caller goes on without it.
fn may_read(dir: &Path, allow: bool, path: &Path, what: &str, warnings: &mut Vec<String>) -> bool {
    if allow || resolves_inside(dir, path) {
        return true;
    }
    warnings.push(format!(
        "{what} {} is outside the scene's folder {}: not read (--allow-outside-paths reads it)",
        path.display(),
        dir.display()
    ));
    false
}

/// The file a `map_Kd` value names, relative to the MTL file's folder.
/// Options (`-s 1 1 1 file.png`) are skipped by taking the last word.
fn texture_path(mtl_path: &Path, map: &str) -> PathBuf {
    let name = if map.starts_with('-') { map.split_whitespace().last().unwrap_or(map) } else { map };
    let dir = mtl_path.parent().map(Path::to_path_buf).unwrap_or_default();
    dir.join(name.replace('\\', "/"))
}

/// Reads and decodes one texture; a missing or undecodable file is a
/// warning (`Ok(None)`), a side past the limit an error.
fn load_texture(
    path: &Path,
    location: &str,
    textures: &mut Vec<Texture>,
    warnings: &mut Vec<String>,
) -> Result<Option<u32>, SceneError> {
    let bytes = match read_limited(path) {
        Ok(b) => b,
        Err(SceneError::Io { source, .. }) => {
            warnings.push(format!("{location}: texture {} not read ({source}); untextured", path.display()));
            return Ok(None);
        }
        Err(e) => return Err(e),
    };
    let name = path.display().to_string();
    match decode_texture(&bytes, name, path, location)? {
        Ok(texture) => {
            textures.push(texture);
            Ok(Some(textures.len() as u32 - 1))
        }
        Err(reason) => {
            warnings.push(format!("{location}: texture {} not decoded ({reason}); untextured", path.display()));
            Ok(None)
        }
    }
}

type MtlData = (Vec<tobj::Material>, HashMap<String, usize>);

/// Parses an MTL file with `tobj`. `Ok(Err(reason))` when the file cannot be
/// read (the caller warns and keeps the default material). tobj's errors
/// carry no line, so on an error each line is parsed alone to find the first
/// one that fails.
fn load_mtl(path: &Path) -> Result<Result<MtlData, String>, SceneError> {
    let bytes = match read_limited(path) {
        Ok(b) => b,
        Err(SceneError::Io { source, .. }) => return Ok(Err(source.to_string())),
        Err(e) => return Err(e),
    };
    // tobj reads lines as UTF-8; replace invalid bytes rather than fail.
    let text = String::from_utf8_lossy(&bytes).into_owned();
    let message = match no_panic(path, "file", || Ok(tobj::load_mtl_buf(&mut text.as_bytes()))) {
        Ok(Ok(data)) => return Ok(Ok(data)),
        Ok(Err(e)) => format!("MTL: {e}"),
        Err(e) => format!("MTL: {e}"),
    };
    let mut location = "file".to_string();
    for (i, line) in text.lines().enumerate() {
        let alone = no_panic(path, "file", || Ok(tobj::load_mtl_buf(&mut line.as_bytes())));
        if !matches!(alone, Ok(Ok(_))) {
            location = format!("line {}", i + 1);
            break;
        }
    }
    Err(SceneError::Parse { file: path.to_path_buf(), location, message })
}

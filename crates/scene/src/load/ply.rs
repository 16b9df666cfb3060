//! PLY meshes, ASCII and binary (little and big endian), parsed by `ply-rs`.
//!
//! Before `ply-rs` sees the file, the header is parsed here and every
//! declared element count is checked against [`MAX_VERTICES`] /
//! [`MAX_TRIANGLES`] and against what the file can hold (a binary element of
//! `N` items of at least `k` bytes each needs `N * k` bytes), so no count the
//! file chooses drives an allocation.
//!
//! The `vertex` element needs `x`, `y`, `z`; optional `nx`, `ny`, `nz`
//! normals and `u`/`v`, `s`/`t`, `texture_u`/`texture_v` or
//! `texture_s`/`texture_t` coordinates. The `face` element needs a list
//! named `vertex_indices` or `vertex_index`; polygons are fanned as
//! `(a,b,c), (a,c,d), ...` (spec section 1).

use super::{check_triangle_count, finish, flip_v, no_panic, read_limited, Loaded};
use crate::{Scene, SceneError, Triangle, MAX_TRIANGLES, MAX_VERTICES};
use glam::{Vec2, Vec3};
use ply_rs::ply::{Property, PropertyAccess};
use std::io::Cursor;
use std::path::Path;

/// The longest header accepted, in bytes.
const MAX_HEADER_BYTES: usize = 1 << 20;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Encoding {
    Ascii,
    BinaryLittleEndian,
    BinaryBigEndian,
}

#[derive(Debug)]
enum PropKind {
    /// A scalar of this many bytes.
    Scalar(u64),
    /// A list whose count has `count` bytes; `integer` when its items are integers.
    List { count: u64, integer: bool },
}

#[derive(Debug)]
struct PropDef {
    name: String,
    kind: PropKind,
}

#[derive(Debug)]
struct ElementDef {
    name: String,
    count: u64,
    props: Vec<PropDef>,
}

#[derive(Debug)]
struct Header {
    encoding: Encoding,
    elements: Vec<ElementDef>,
    /// Byte offset of the payload.
    payload_start: usize,
}

fn parse_err(file: &Path, location: impl Into<String>, message: impl Into<String>) -> SceneError {
    SceneError::Parse { file: file.to_path_buf(), location: location.into(), message: message.into() }
}

/// Size in bytes of a PLY scalar type name, and whether it is an integer.
fn scalar_size(name: &str) -> Option<(u64, bool)> {
    Some(match name {
        "char" | "int8" | "uchar" | "uint8" => (1, true),
        "short" | "int16" | "ushort" | "uint16" => (2, true),
        "int" | "int32" | "uint" | "uint32" => (4, true),
        "float" | "float32" => (4, false),
        "double" | "float64" => (8, false),
        _ => return None,
    })
}

/// Parses the header (up to and including `end_header`).
fn parse_header(file: &Path, bytes: &[u8]) -> Result<Header, SceneError> {
    let mut pos = 0usize;
    let mut line_no = 0usize;
    let mut encoding = None;
    let mut elements: Vec<ElementDef> = Vec::new();
    loop {
        if pos >= bytes.len() || pos > MAX_HEADER_BYTES {
            return Err(parse_err(file, "header", "no `end_header` line"));
        }
        let end = bytes[pos..].iter().position(|&b| b == b'\n').map(|i| pos + i).unwrap_or(bytes.len());
        let raw = &bytes[pos..end];
        pos = (end + 1).min(bytes.len());
        line_no += 1;
        let loc = format!("header line {line_no}");
        let text = std::str::from_utf8(raw).map_err(|_| parse_err(file, &loc, "header is not text"))?;
        let text = text.trim_end_matches('\r');
        let words: Vec<&str> = text.split_whitespace().collect();
        if line_no == 1 {
            if text.trim_end() != "ply" {
                return Err(parse_err(file, &loc, "not a PLY file (first line is not `ply`)"));
            }
            continue;
        }
        match words.first().copied() {
            None | Some("comment") | Some("obj_info") => {}
            Some("format") => {
                encoding = Some(match words.get(1).copied() {
                    Some("ascii") => Encoding::Ascii,
                    Some("binary_little_endian") => Encoding::BinaryLittleEndian,
                    Some("binary_big_endian") => Encoding::BinaryBigEndian,
                    _ => return Err(parse_err(file, &loc, format!("unknown format `{text}`"))),
                });
            }
            Some("element") => {
                let (Some(name), Some(count), None) = (words.get(1), words.get(2), words.get(3)) else {
                    return Err(parse_err(file, &loc, format!("bad element line `{text}`")));
                };
                let count: u64 =
                    count.parse().map_err(|_| parse_err(file, &loc, format!("bad element count `{count}`")))?;
                elements.push(ElementDef { name: name.to_string(), count, props: Vec::new() });
            }
            Some("property") => {
                let Some(element) = elements.last_mut() else {
                    return Err(parse_err(file, &loc, "property before any element"));
                };
                let bad = || parse_err(file, &loc, format!("bad property line `{text}`"));
                let prop = if words.get(1) == Some(&"list") {
                    let (Some(ct), Some(it), Some(name), None) =
                        (words.get(2), words.get(3), words.get(4), words.get(5))
                    else {
                        return Err(bad());
                    };
                    let (count, count_int) = scalar_size(ct).ok_or_else(bad)?;
                    let (_, integer) = scalar_size(it).ok_or_else(bad)?;
                    if !count_int {
                        return Err(parse_err(file, &loc, "list count type must be an integer"));
                    }
                    PropDef { name: name.to_string(), kind: PropKind::List { count, integer } }
                } else {
                    let (Some(ty), Some(name), None) = (words.get(1), words.get(2), words.get(3)) else {
                        return Err(bad());
                    };
                    let (size, _) = scalar_size(ty).ok_or_else(bad)?;
                    PropDef { name: name.to_string(), kind: PropKind::Scalar(size) }
                };
                element.props.push(prop);
            }
            Some("end_header") => break,
            Some(other) => return Err(parse_err(file, &loc, format!("unknown header keyword `{other}`"))),
        }
    }
    let encoding = encoding.ok_or_else(|| parse_err(file, "header", "no `format` line"))?;
    Ok(Header { encoding, elements, payload_start: pos })
}

/// Checks declared counts against the limits and the file size.
fn check_counts(file: &Path, header: &Header, file_len: usize) -> Result<(), SceneError> {
    let remaining = file_len.saturating_sub(header.payload_start) as u64;
    let mut needed: u64 = 0;
    for e in &header.elements {
        let location = format!("element {}", e.name);
        let (limit, what) = match e.name.as_str() {
            "face" => (MAX_TRIANGLES as u64, "faces"),
            "vertex" => (MAX_VERTICES as u64, "vertices"),
            _ => (MAX_VERTICES as u64, "elements"),
        };
        if e.count > limit {
            return Err(SceneError::TooLarge {
                file: file.to_path_buf(),
                location,
                what: what.into(),
                declared: e.count,
                limit,
            });
        }
        // The fewest bytes one item can take.
        let min_item = match header.encoding {
            Encoding::Ascii => {
                // At least one character per property and a separator.
                if e.props.is_empty() {
                    1
                } else {
                    2 * e.props.len() as u64
                }
            }
            _ => e
                .props
                .iter()
                .map(|p| match p.kind {
                    PropKind::Scalar(s) => s,
                    PropKind::List { count, .. } => count,
                })
                .sum::<u64>()
                .max(1),
        };
        // The last ASCII line may lack its newline.
        let available = remaining.saturating_sub(needed) + u64::from(header.encoding == Encoding::Ascii);
        let fits = available / min_item;
        if e.count > fits {
            return Err(SceneError::TooLarge {
                file: file.to_path_buf(),
                location,
                what: format!("{what} (the file's {remaining} payload bytes hold at most {fits})"),
                declared: e.count,
                limit: fits,
            });
        }
        needed = needed.saturating_add(e.count * min_item);
    }
    Ok(())
}

/// One parsed item of any element: only the properties this loader reads.
#[derive(Debug, Default)]
struct Item {
    /// `x, y, z, nx, ny, nz, u, v`.
    values: [f32; 8],
    /// The face's vertex indices; `i64::MIN` marks a non-integer value.
    indices: Vec<i64>,
}

fn scalar_value(p: &Property) -> Option<f64> {
    Some(match *p {
        Property::Char(v) => f64::from(v),
        Property::UChar(v) => f64::from(v),
        Property::Short(v) => f64::from(v),
        Property::UShort(v) => f64::from(v),
        Property::Int(v) => f64::from(v),
        Property::UInt(v) => f64::from(v),
        Property::Float(v) => f64::from(v),
        Property::Double(v) => v,
        _ => return None,
    })
}

fn list_values(p: Property) -> Vec<i64> {
    fn float_index(v: f64) -> i64 {
        if v.fract() == 0.0 && v.abs() < 1e15 {
            v as i64
        } else {
            i64::MIN
        }
    }
    match p {
        Property::ListChar(v) => v.into_iter().map(i64::from).collect(),
        Property::ListUChar(v) => v.into_iter().map(i64::from).collect(),
        Property::ListShort(v) => v.into_iter().map(i64::from).collect(),
        Property::ListUShort(v) => v.into_iter().map(i64::from).collect(),
        Property::ListInt(v) => v.into_iter().map(i64::from).collect(),
        Property::ListUInt(v) => v.into_iter().map(i64::from).collect(),
        Property::ListFloat(v) => v.into_iter().map(|x| float_index(f64::from(x))).collect(),
        Property::ListDouble(v) => v.into_iter().map(float_index).collect(),
        _ => Vec::new(),
    }
}

/// Which slot of [`Item::values`] a property fills.
fn slot(name: &str) -> Option<usize> {
    Some(match name {
        "x" => 0,
        "y" => 1,
        "z" => 2,
        "nx" => 3,
        "ny" => 4,
        "nz" => 5,
        "u" | "s" | "texture_u" | "texture_s" => 6,
        "v" | "t" | "texture_v" | "texture_t" => 7,
        _ => return None,
    })
}

fn is_index_list(name: &str) -> bool {
    name == "vertex_indices" || name == "vertex_index"
}

impl PropertyAccess for Item {
    fn new() -> Self {
        Item::default()
    }
    fn set_property(&mut self, name: String, property: Property) {
        if is_index_list(&name) {
            self.indices = list_values(property);
        } else if let (Some(i), Some(v)) = (slot(&name), scalar_value(&property)) {
            self.values[i] = v as f32;
        }
    }
}

/// Loads a PLY file (spec section 1).
pub fn load_ply(path: &Path) -> Result<Scene, SceneError> {
    let bytes = read_limited(path)?;
    let header = parse_header(path, &bytes)?;
    check_counts(path, &header, bytes.len())?;

    let vertex_def = header
        .elements
        .iter()
        .find(|e| e.name == "vertex")
        .ok_or_else(|| parse_err(path, "header", "no `vertex` element"))?;
    let has = |name: &str| vertex_def.props.iter().any(|p| p.name == name && matches!(p.kind, PropKind::Scalar(_)));
    if !(has("x") && has("y") && has("z")) {
        return Err(parse_err(path, "element vertex", "needs scalar properties x, y and z"));
    }
    let has_normals = has("nx") && has("ny") && has("nz");
    let uv_names = [("u", "v"), ("s", "t"), ("texture_u", "texture_v"), ("texture_s", "texture_t")];
    let has_uvs = uv_names.iter().any(|(u, v)| has(u) && has(v));
    if let Some(face_def) = header.elements.iter().find(|e| e.name == "face") {
        let list = face_def.props.iter().find(|p| is_index_list(&p.name));
        match list {
            Some(PropDef { kind: PropKind::List { integer: true, .. }, .. }) => {}
            Some(_) => return Err(parse_err(path, "element face", "vertex index list must be an integer list")),
            None => return Err(parse_err(path, "element face", "no `vertex_indices` or `vertex_index` list")),
        }
    }

    let mut payload = no_panic(path, "payload", || {
        ply_rs::parser::Parser::<Item>::new()
            .read_ply(&mut Cursor::new(&bytes[..]))
            .map_err(|e| parse_err(path, "payload", e.to_string()))
    })?
    .payload;
    let vertices = payload.remove("vertex").unwrap_or_default();
    let faces = payload.remove("face").unwrap_or_default();
    drop(payload);

    // Non-finite normals and UVs are errors; non-finite positions are not
    // (spec section 1 drops such triangles as degenerate).
    for (i, v) in vertices.iter().enumerate() {
        let [_, _, _, nx, ny, nz, u, w] = v.values;
        let bad = |what: &str| SceneError::NonFinite {
            file: path.to_path_buf(),
            location: format!("element vertex, vertex {i}"),
            what: what.into(),
        };
        if has_normals && !(nx.is_finite() && ny.is_finite() && nz.is_finite()) {
            return Err(bad("normal"));
        }
        if has_uvs && !(u.is_finite() && w.is_finite()) {
            return Err(bad("texture coordinate"));
        }
    }

    let n = vertices.len() as u64;
    let mut triangles = Vec::new();
    let mut total: u64 = 0;
    let mut fanned = 0usize;
    let mut short_faces = 0usize;
    for (fi, face) in faces.iter().enumerate() {
        let location = || format!("element face, face {fi}");
        if face.indices.len() < 3 {
            short_faces += 1;
            continue;
        }
        for &index in &face.indices {
            if index == i64::MIN {
                return Err(parse_err(path, location(), "vertex index is not an integer"));
            }
            if index < 0 {
                return Err(parse_err(path, location(), format!("negative vertex index {index}")));
            }
            if index as u64 >= n {
                return Err(SceneError::IndexOutOfRange {
                    file: path.to_path_buf(),
                    location: location(),
                    index: index as u64,
                    len: n,
                });
            }
        }
        total += face.indices.len() as u64 - 2;
        check_triangle_count(path, &location(), total)?;
        if face.indices.len() > 3 {
            fanned += 1;
        }
        let corner = |k: usize| &vertices[face.indices[k] as usize].values;
        // Fan (a,b,c), (a,c,d), ... (spec section 1).
        for k in 1..face.indices.len() - 1 {
            let c = [corner(0), corner(k), corner(k + 1)];
            let positions = c.map(|v| Vec3::new(v[0], v[1], v[2]));
            let normals = has_normals.then(|| c.map(|v| Vec3::new(v[3], v[4], v[5])));
            let uvs = has_uvs.then(|| c.map(|v| Vec2::new(v[6], flip_v(v[7]))));
            triangles.push(Triangle { positions, normals, uvs, material: 0 });
        }
    }
    let mut warnings = Vec::new();
    if short_faces > 0 {
        warnings.push(format!("{short_faces} faces with fewer than 3 corners skipped"));
    }
    finish(
        path,
        Loaded {
            triangles,
            materials: Vec::new(),
            textures: Vec::new(),
            camera: None,
            lights: Vec::new(),
            fanned_polygons: fanned,
            warnings,
        },
    )
}

//! Loader tests on small files generated into a temporary folder: good
//! OBJ + MTL, ASCII and binary PLY, `.gltf` with data: URIs and `.glb`, the
//! degenerate-triangle rule of spec section 1, and one test per error kind.
//! Real scenes from an optional local scene folder are checked by an ignored test.

use glam::{Vec2, Vec3};
use rayorder_scene::{load_scene, LightKind, LoadOptions, SceneError};
use std::path::{Path, PathBuf};

fn write(dir: &Path, name: &str, data: impl AsRef<[u8]>) -> PathBuf {
    let path = dir.join(name);
    if let Some(parent) = path.parent() {
        std::fs::create_dir_all(parent).unwrap();
    }
    std::fs::write(&path, data).unwrap();
    path
}

fn approx(a: Vec3, b: Vec3) -> bool {
    (a - b).abs().max_element() <= 1e-5
}

fn png_2x1() -> Vec<u8> {
    let img = image::RgbaImage::from_raw(2, 1, vec![255, 0, 0, 255, 0, 0, 255, 255]).unwrap();
    let mut out = std::io::Cursor::new(Vec::new());
    img.write_to(&mut out, image::ImageFormat::Png).unwrap();
    out.into_inner()
}

fn base64(data: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut s = String::new();
    for chunk in data.chunks(3) {
        let b = [chunk[0], *chunk.get(1).unwrap_or(&0), *chunk.get(2).unwrap_or(&0)];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for i in 0..4 {
            if i <= chunk.len() {
                s.push(A[(n >> (18 - 6 * i) & 63) as usize] as char);
            } else {
                s.push('=');
            }
        }
    }
    s
}

// ---------------------------------------------------------------- OBJ

const QUAD_OBJ: &str = "\
# a unit quad in the xy plane, one polygon
mtllib quad.mtl
v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
vt 0 0
vt 1 0
vt 1 1
vt 0 1
vn 0 0 1
usemtl red
f 1/1/1 2/2/1 3/3/1 4/4/1
";

#[test]
fn obj_with_mtl_quad_is_fanned() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "tex/red.png", png_2x1());
    write(dir.path(), "quad.mtl", "newmtl red\nKd 0.25 0.5 0.75\nmap_Kd tex/red.png\n");
    let path = write(dir.path(), "quad.obj", QUAD_OBJ);
    let scene = load_scene(&path).unwrap();

    assert_eq!(scene.triangles.len(), 2);
    assert_eq!(scene.report.input_triangles, 2);
    assert_eq!(scene.report.fanned_polygons, 1);
    assert_eq!(scene.report.dropped_triangles, 0);
    // Fan (a,b,c), (a,c,d) (spec section 1).
    let p = |x: f32, y: f32| Vec3::new(x, y, 0.0);
    assert_eq!(scene.triangles[0].positions, [p(0.0, 0.0), p(1.0, 0.0), p(1.0, 1.0)]);
    assert_eq!(scene.triangles[1].positions, [p(0.0, 0.0), p(1.0, 1.0), p(0.0, 1.0)]);
    for t in &scene.triangles {
        assert_eq!(t.normals, Some([Vec3::Z; 3]));
        assert_eq!(t.material, 0);
    }
    // UVs in the glTF convention: v flipped.
    assert_eq!(scene.triangles[0].uvs, Some([Vec2::new(0.0, 1.0), Vec2::new(1.0, 1.0), Vec2::new(1.0, 0.0)]));

    assert_eq!(scene.materials.len(), 1);
    assert_eq!(scene.materials[0].name, "red");
    assert_eq!(scene.materials[0].base_color, [0.25, 0.5, 0.75]);
    assert_eq!(scene.materials[0].base_color_texture, Some(0));
    assert_eq!(scene.textures.len(), 1);
    assert_eq!((scene.textures[0].width, scene.textures[0].height), (2, 1));
    assert_eq!(scene.textures[0].rgba8, vec![255, 0, 0, 255, 0, 0, 255, 255]);
    assert!(scene.report.warnings.is_empty(), "{:?}", scene.report.warnings);
    assert!(scene.camera.is_none());
}

#[test]
fn obj_relative_indices_missing_mtl_and_partial_attributes() {
    let dir = tempfile::tempdir().unwrap();
    let obj = "mtllib nowhere.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf -3//-1 -2//-1 -1\nusemtl ghost\nf 1 2 3\n";
    let path = write(dir.path(), "rel.OBJ", obj);
    let scene = load_scene(&path).unwrap();
    assert_eq!(scene.triangles.len(), 2);
    assert_eq!(scene.triangles[0].positions, [Vec3::ZERO, Vec3::X, Vec3::Y]);
    // The third corner has no normal, so the triangle has none.
    assert_eq!(scene.triangles[0].normals, None);
    assert_eq!(scene.triangles[0].uvs, None);
    assert_eq!(scene.materials.len(), 1);
    assert_eq!(scene.materials[0].base_color, [0.8; 3]);
    let warnings = scene.report.warnings.join("\n");
    assert!(warnings.contains("nowhere.mtl"), "{warnings}");
    assert!(warnings.contains("ghost"), "{warnings}");
}

#[test]
fn degenerate_triangles_are_dropped_and_counted() {
    let dir = tempfile::tempdir().unwrap();
    let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 2 0 0\nv nan 0 0\nf 1 2 3\nf 1 2 4\nf 1 2 5\nf 1 1 3\n";
    let path = write(dir.path(), "degenerate.obj", obj);
    let scene = load_scene(&path).unwrap();
    assert_eq!(scene.report.input_triangles, 4);
    assert_eq!(scene.triangles.len(), 1);
    assert_eq!(scene.report.dropped_triangles, 3);
    assert_eq!(scene.report.dropped_non_finite, 1);
}

// ---------------------------------------------------------------- PLY

#[test]
fn ascii_ply_with_normals_and_uvs() {
    let dir = tempfile::tempdir().unwrap();
    let ply = "ply\nformat ascii 1.0\ncomment a quad\nelement vertex 4\nproperty float x\nproperty float y\n\
               property float z\nproperty float nx\nproperty float ny\nproperty float nz\nproperty float s\n\
               property float t\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n\
               0 0 0 0 0 1 0 0\n1 0 0 0 0 1 1 0\n1 1 0 0 0 1 1 1\n0 1 0 0 0 1 0 1\n4 0 1 2 3\n";
    let path = write(dir.path(), "quad.ply", ply);
    let scene = load_scene(&path).unwrap();
    assert_eq!(scene.triangles.len(), 2);
    assert_eq!(scene.report.fanned_polygons, 1);
    assert_eq!(scene.triangles[1].positions, [Vec3::ZERO, Vec3::new(1.0, 1.0, 0.0), Vec3::Y]);
    assert_eq!(scene.triangles[0].normals, Some([Vec3::Z; 3]));
    assert_eq!(scene.triangles[0].uvs, Some([Vec2::new(0.0, 1.0), Vec2::new(1.0, 1.0), Vec2::new(1.0, 0.0)]));
    assert_eq!(scene.materials.len(), 1);
}

/// A binary PLY of two triangles sharing an edge, `x y z` floats and a
/// `uchar`/`int` (or `uint`) list named `list_name`.
fn binary_ply(big_endian: bool, list_name: &str) -> Vec<u8> {
    let format = if big_endian { "binary_big_endian" } else { "binary_little_endian" };
    let mut out = format!(
        "ply\nformat {format} 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n\
         element face 2\nproperty list uchar uint {list_name}\nend_header\n"
    )
    .into_bytes();
    let verts = [[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]];
    for v in verts {
        for c in v {
            out.extend(if big_endian { c.to_be_bytes() } else { c.to_le_bytes() });
        }
    }
    for face in [[0u32, 1, 2], [0, 2, 3]] {
        out.push(3);
        for i in face {
            out.extend(if big_endian { i.to_be_bytes() } else { i.to_le_bytes() });
        }
    }
    out
}

#[test]
fn binary_ply_little_and_big_endian() {
    let dir = tempfile::tempdir().unwrap();
    for (big, list) in [(false, "vertex_indices"), (true, "vertex_index")] {
        let path = write(dir.path(), &format!("two-{big}.ply"), binary_ply(big, list));
        let scene = load_scene(&path).unwrap();
        assert_eq!(scene.triangles.len(), 2, "big endian {big}");
        assert_eq!(scene.report.fanned_polygons, 0);
        assert_eq!(scene.triangles[1].positions, [Vec3::ZERO, Vec3::new(1.0, 1.0, 0.0), Vec3::Y]);
        assert_eq!(scene.triangles[0].normals, None);
    }
}

// ---------------------------------------------------------------- glTF

/// Buffer of one triangle: positions (36 bytes), normals (36), u16 indices
/// (6 + 2 padding).
fn triangle_buffer(indices: [u16; 3]) -> Vec<u8> {
    let mut out = Vec::new();
    for v in [[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]] {
        for c in v {
            out.extend(c.to_le_bytes());
        }
    }
    for _ in 0..3 {
        for c in [0.0f32, 0.0, 1.0] {
            out.extend(c.to_le_bytes());
        }
    }
    for i in indices {
        out.extend(i.to_le_bytes());
    }
    out.extend([0, 0]);
    out
}

/// A glTF document with one triangle mesh. `buffer` is the JSON of the one
/// buffer; `nodes`, `extra` are spliced in as given.
fn triangle_gltf(buffer: &str, nodes: &str, extra: &str) -> String {
    format!(
        r#"{{
  "asset": {{"version": "2.0"}},
  "scene": 0,
  "scenes": [{{"nodes": [0]}}],
  "nodes": {nodes},
  "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0, "NORMAL": 1}}, "indices": 2}}]}}],
  "buffers": [{buffer}],
  "bufferViews": [
    {{"buffer": 0, "byteOffset": 0, "byteLength": 36}},
    {{"buffer": 0, "byteOffset": 36, "byteLength": 36}},
    {{"buffer": 0, "byteOffset": 72, "byteLength": 6}}
  ],
  "accessors": [
    {{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0,0,0], "max": [1,1,0]}},
    {{"bufferView": 1, "componentType": 5126, "count": 3, "type": "VEC3"}},
    {{"bufferView": 2, "componentType": 5123, "count": 3, "type": "SCALAR"}}
  ]{extra}
}}"#
    )
}

fn data_uri(bytes: &[u8]) -> String {
    format!(r#"{{"byteLength": {}, "uri": "data:application/octet-stream;base64,{}"}}"#, bytes.len(), base64(bytes))
}

const TRANSFORMED_NODES: &str = r#"[
    {"translation": [0, 5, 0], "children": [1, 2]},
    {"mesh": 0, "translation": [10, 0, 0], "scale": [2, 2, 2]},
    {"camera": 0, "translation": [0, 0, 5]}
  ]"#;

#[test]
fn gltf_node_transforms_and_camera() {
    let dir = tempfile::tempdir().unwrap();
    let bin = triangle_buffer([0, 1, 2]);
    let cameras = r#", "cameras": [{"type": "perspective", "perspective": {"yfov": 0.8, "znear": 0.1}}]"#;
    let path = write(dir.path(), "tri.gltf", triangle_gltf(&data_uri(&bin), TRANSFORMED_NODES, cameras));
    let scene = load_scene(&path).unwrap();
    assert_eq!(scene.triangles.len(), 1);
    let t = scene.triangles[0];
    // parent (0,5,0) * child (translate (10,0,0), scale 2).
    assert!(approx(t.positions[0], Vec3::new(10.0, 5.0, 0.0)), "{:?}", t.positions);
    assert!(approx(t.positions[1], Vec3::new(12.0, 5.0, 0.0)), "{:?}", t.positions);
    assert!(approx(t.positions[2], Vec3::new(10.0, 7.0, 0.0)), "{:?}", t.positions);
    // Inverse transpose of scale 2, not renormalised.
    let n = t.normals.unwrap();
    assert!(approx(n[0], Vec3::new(0.0, 0.0, 0.5)), "{n:?}");
    assert_eq!(t.uvs, None);
    assert_eq!(scene.materials.len(), 1);
    assert_eq!(scene.materials[0].base_color, [0.8; 3]);
    let cam = scene.camera.unwrap();
    assert!(approx(cam.eye, Vec3::new(0.0, 5.0, 5.0)));
    assert!(approx(cam.target, Vec3::new(0.0, 5.0, 4.0)));
    assert!(approx(cam.up, Vec3::Y));
    assert!((cam.vfov_deg - 0.8f32.to_degrees()).abs() < 1e-4);
}

#[test]
fn gltf_khr_lights_punctual_with_node_transforms() {
    let dir = tempfile::tempdir().unwrap();
    let bin = triangle_buffer([0, 1, 2]);
    // Node 1: a spot under a parent at (0, 5, 0), rotated 90 degrees about
    // x (its -Z becomes -Y: pointing down); node 2: a directional light
    // with the identity transform (along -Z); node 3: a point light.
    let nodes = r#"[
    {"translation": [0, 5, 0], "children": [1, 2, 3, 4]},
    {"extensions": {"KHR_lights_punctual": {"light": 0}}, "rotation": [0.70710678, 0, 0, 0.70710678]},
    {"extensions": {"KHR_lights_punctual": {"light": 1}}},
    {"extensions": {"KHR_lights_punctual": {"light": 2}}, "translation": [1, 0, 0]},
    {"mesh": 0}
  ]"#;
    let lights = r#", "extensionsUsed": ["KHR_lights_punctual"],
  "extensions": {"KHR_lights_punctual": {"lights": [
    {"type": "spot", "color": [1, 0.5, 0.25], "intensity": 20, "range": 9, "spot": {"innerConeAngle": 0.1, "outerConeAngle": 0.5}},
    {"type": "directional", "intensity": 3},
    {"type": "point"}
  ]}}"#;
    let path = write(dir.path(), "lights.gltf", triangle_gltf(&data_uri(&bin), nodes, lights));
    let scene = load_scene(&path).unwrap();
    assert_eq!(scene.lights.len(), 3, "{:?}", scene.report.warnings);
    let spot = scene.lights[0];
    assert_eq!(spot.kind, LightKind::Spot { inner_cone: 0.1, outer_cone: 0.5 });
    assert!(approx(spot.position, Vec3::new(0.0, 5.0, 0.0)), "{:?}", spot.position);
    // Rotating -Z by +90 degrees about x gives -Y... or +Y; either way vertical.
    assert!((spot.direction.y.abs() - 1.0).abs() < 1e-5, "{:?}", spot.direction);
    assert_eq!((spot.color, spot.intensity, spot.range), ([1.0, 0.5, 0.25], 20.0, Some(9.0)));
    let sun = scene.lights[1];
    assert_eq!(sun.kind, LightKind::Directional);
    assert!(approx(sun.direction, Vec3::NEG_Z));
    assert_eq!(sun.intensity, 3.0);
    let point = scene.lights[2];
    assert_eq!((point.kind, point.intensity, point.range, point.color), (LightKind::Point, 1.0, None, [1.0; 3]));
    assert!(approx(point.position, Vec3::new(1.0, 5.0, 0.0)));
    // A light index past the list is an error, not a panic.
    let bad = nodes.replace(r#"{"light": 2}"#, r#"{"light": 7}"#);
    let path = write(dir.path(), "bad.gltf", triangle_gltf(&data_uri(&bin), &bad, lights));
    assert!(load_scene(&path).is_err());
}

/// Assembles a GLB from JSON and a BIN chunk.
fn glb(json: &str, bin: &[u8]) -> Vec<u8> {
    let mut json = json.as_bytes().to_vec();
    while json.len() % 4 != 0 {
        json.push(b' ');
    }
    let mut bin = bin.to_vec();
    while bin.len() % 4 != 0 {
        bin.push(0);
    }
    let total = 12 + 8 + json.len() + 8 + bin.len();
    let mut out = Vec::new();
    out.extend(b"glTF");
    out.extend(2u32.to_le_bytes());
    out.extend((total as u32).to_le_bytes());
    out.extend((json.len() as u32).to_le_bytes());
    out.extend(b"JSON");
    out.extend(json);
    out.extend((bin.len() as u32).to_le_bytes());
    out.extend(b"BIN\0");
    out.extend(bin);
    out
}

#[test]
fn glb_with_embedded_texture_and_material() {
    let dir = tempfile::tempdir().unwrap();
    let mut bin = triangle_buffer([0, 1, 2]);
    let png = png_2x1();
    let png_offset = bin.len();
    bin.extend(&png);
    let extra = r#",
  "materials": [{"name": "tinted", "pbrMetallicRoughness": {"baseColorFactor": [0.1, 0.2, 0.3, 1.0],
                  "baseColorTexture": {"index": 0}}}],
  "textures": [{"source": 0}],
  "images": [{"bufferView": 3, "mimeType": "image/png"}]"#;
    let mut json = triangle_gltf(&format!(r#"{{"byteLength": {}}}"#, bin.len()), r#"[{"mesh": 0}]"#, extra);
    json = json.replace(
        r#"{"buffer": 0, "byteOffset": 72, "byteLength": 6}"#,
        &format!(
            r#"{{"buffer": 0, "byteOffset": 72, "byteLength": 6}}, {{"buffer": 0, "byteOffset": {png_offset}, "byteLength": {}}}"#,
            png.len()
        ),
    );
    json = json.replace(r#""indices": 2}"#, r#""indices": 2, "material": 0}"#);
    let path = write(dir.path(), "tri.GLB", glb(&json, &bin));
    let scene = load_scene(&path).unwrap();
    assert_eq!(scene.triangles.len(), 1);
    assert_eq!(scene.triangles[0].positions, [Vec3::ZERO, Vec3::X, Vec3::Y]);
    assert_eq!(scene.materials.len(), 1);
    assert_eq!(scene.materials[0].name, "tinted");
    assert_eq!(scene.materials[0].base_color, [0.1, 0.2, 0.3]);
    assert_eq!(scene.materials[0].base_color_texture, Some(0));
    assert_eq!(scene.textures.len(), 1);
    assert_eq!(scene.textures[0].name, "embedded #0");
    assert_eq!(scene.textures[0].rgba8, vec![255, 0, 0, 255, 0, 0, 255, 255]);
}

// ---------------------------------------------------------------- errors, one test per kind

#[test]
fn error_io_missing_file() {
    let dir = tempfile::tempdir().unwrap();
    for name in ["none.obj", "none.ply", "none.gltf", "none.glb"] {
        let err = load_scene(&dir.path().join(name)).unwrap_err();
        assert!(matches!(err, SceneError::Io { .. }), "{name}: {err}");
    }
    // A glTF buffer file that is missing.
    let path =
        write(dir.path(), "a.gltf", triangle_gltf(r#"{"byteLength": 80, "uri": "gone.bin"}"#, "[{\"mesh\":0}]", ""));
    let err = load_scene(&path).unwrap_err();
    assert!(matches!(&err, SceneError::Io { file, .. } if file.ends_with("gone.bin")), "{err}");
}

#[test]
fn error_unknown_format() {
    let dir = tempfile::tempdir().unwrap();
    let path = write(dir.path(), "mesh.stl", "solid x\n");
    let err = load_scene(&path).unwrap_err();
    assert!(matches!(&err, SceneError::UnknownFormat { extension, .. } if extension == "stl"), "{err}");
    let err = load_scene(&dir.path().join("noextension")).unwrap_err();
    assert!(matches!(&err, SceneError::UnknownFormat { extension, .. } if extension.is_empty()), "{err}");
}

#[test]
fn error_parse() {
    let dir = tempfile::tempdir().unwrap();
    let path = write(dir.path(), "garbage.obj", "v 0 0 0\nv 1 abc 0\n");
    let err = load_scene(&path).unwrap_err();
    assert!(matches!(&err, SceneError::Parse { location, .. } if location == "line 2"), "{err}");

    let path = write(dir.path(), "bad-mtl.obj", "mtllib bad.mtl\nv 0 0 0\n");
    write(dir.path(), "bad.mtl", "newmtl a\nKd 1 1 1\nKd 0.5 nope 1\n");
    let err = load_scene(&path).unwrap_err();
    assert!(
        matches!(&err, SceneError::Parse { file, location, .. } if file.ends_with("bad.mtl") && location == "line 3"),
        "{err}"
    );
    // tobj panics on a short Kd; the panic becomes a parse error.
    write(dir.path(), "bad.mtl", "newmtl a\nKd 1 1\n");
    let err = load_scene(&path).unwrap_err();
    assert!(matches!(&err, SceneError::Parse { location, .. } if location == "line 2"), "{err}");

    let path = write(dir.path(), "bad.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty floot x\nend_header\n");
    let err = load_scene(&path).unwrap_err();
    assert!(matches!(&err, SceneError::Parse { location, .. } if location == "header line 4"), "{err}");
    let path = write(dir.path(), "notply.ply", "hello\n");
    assert!(matches!(load_scene(&path), Err(SceneError::Parse { .. })));
    // A truncated binary payload.
    let mut bytes = binary_ply(false, "vertex_indices");
    bytes.truncate(bytes.len() - 3);
    let path = write(dir.path(), "short.ply", bytes);
    assert!(matches!(load_scene(&path), Err(SceneError::Parse { .. })));

    let path = write(dir.path(), "bad.gltf", "{\"asset\": {\"version\": \"2.0\"}, \"nodes\": [");
    let err = load_scene(&path).unwrap_err();
    assert!(matches!(&err, SceneError::Parse { location, .. } if location.starts_with("JSON line 1")), "{err}");
    let path = write(dir.path(), "bad.glb", b"glTF\x02\x00\x00\x00\x05\x00\x00\x00");
    assert!(matches!(load_scene(&path), Err(SceneError::Parse { .. })));
}

#[test]
fn error_index_out_of_range() {
    let dir = tempfile::tempdir().unwrap();
    let path = write(dir.path(), "oor.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n");
    let err = load_scene(&path).unwrap_err();
    assert!(
        matches!(&err, SceneError::IndexOutOfRange { index: 8, len: 3, location, .. } if location.starts_with("line 4")),
        "{err}"
    );
    let path = write(dir.path(), "oor-rel.obj", "v 0 0 0\nf -1 -2 -3\n");
    assert!(matches!(load_scene(&path), Err(SceneError::IndexOutOfRange { .. })));

    let ply = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n\
               element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 5\n";
    let path = write(dir.path(), "oor.ply", ply);
    let err = load_scene(&path).unwrap_err();
    assert!(matches!(&err, SceneError::IndexOutOfRange { index: 5, len: 3, .. }), "{err}");

    let bin = triangle_buffer([0, 1, 7]);
    let path = write(dir.path(), "oor.gltf", triangle_gltf(&data_uri(&bin), r#"[{"mesh": 0}]"#, ""));
    let err = load_scene(&path).unwrap_err();
    assert!(
        matches!(&err, SceneError::IndexOutOfRange { index: 7, len: 3, location, .. } if location.starts_with("accessor 2")),
        "{err}"
    );
    // A reference past its array (caught by glTF validation).
    let bin = triangle_buffer([0, 1, 2]);
    let path = write(dir.path(), "oor-mesh.gltf", triangle_gltf(&data_uri(&bin), r#"[{"mesh": 4}]"#, ""));
    let err = load_scene(&path).unwrap_err();
    assert!(matches!(&err, SceneError::IndexOutOfRange { index: 4, len: 1, .. }), "{err}");
}

#[test]
fn error_non_finite() {
    let dir = tempfile::tempdir().unwrap();
    let path = write(dir.path(), "nan.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn nan 0 0\nf 1//1 2//1 3//1\n");
    let err = load_scene(&path).unwrap_err();
    assert!(
        matches!(&err, SceneError::NonFinite { location, what, .. } if location == "line 4" && what == "normal"),
        "{err}"
    );
    let path = write(dir.path(), "inf-uv.obj", "v 0 0 0\nvt inf 0\n");
    assert!(matches!(load_scene(&path), Err(SceneError::NonFinite { .. })));
    let path = write(dir.path(), "nan-kd.obj", "mtllib nan.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl m\nf 1 2 3\n");
    write(dir.path(), "nan.mtl", "newmtl m\nKd 1 NaN 1\n");
    assert!(matches!(load_scene(&path), Err(SceneError::NonFinite { .. })));

    let ply = "ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty float x\nproperty float y\n\
               property float z\nproperty float nx\nproperty float ny\nproperty float nz\nend_header\n";
    let mut bytes = ply.as_bytes().to_vec();
    for c in [0.0f32, 0.0, 0.0, f32::NAN, 0.0, 1.0] {
        bytes.extend(c.to_le_bytes());
    }
    let path = write(dir.path(), "nan.ply", bytes);
    assert!(matches!(load_scene(&path), Err(SceneError::NonFinite { .. })));

    // 1e39 does not fit an f32: the node matrix is infinite.
    let bin = triangle_buffer([0, 1, 2]);
    let nodes = r#"[{"mesh": 0, "matrix": [1e39,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1]}]"#;
    let path = write(dir.path(), "inf.gltf", triangle_gltf(&data_uri(&bin), nodes, ""));
    let err = load_scene(&path).unwrap_err();
    assert!(matches!(&err, SceneError::NonFinite { location, .. } if location == "node 0"), "{err}");
    // A NaN normal in the buffer.
    let mut bin = triangle_buffer([0, 1, 2]);
    bin[36..40].copy_from_slice(&f32::NAN.to_le_bytes());
    let path = write(dir.path(), "nan-normal.gltf", triangle_gltf(&data_uri(&bin), r#"[{"mesh": 0}]"#, ""));
    assert!(matches!(load_scene(&path), Err(SceneError::NonFinite { .. })));
}

#[test]
fn error_empty_after_dropping() {
    let dir = tempfile::tempdir().unwrap();
    let path = write(dir.path(), "flat.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nv inf 0 0\nf 1 2 3\nf 1 2 4\n");
    let err = load_scene(&path).unwrap_err();
    assert!(matches!(err, SceneError::Empty { dropped: 2, .. }), "{err}");
    let path = write(dir.path(), "nothing.obj", "# no faces\nv 0 0 0\n");
    assert!(matches!(load_scene(&path), Err(SceneError::Empty { dropped: 0, .. })));
}

#[test]
fn error_uri_outside_scene() {
    let root = tempfile::tempdir().unwrap();
    let scene_dir = root.path().join("scene");
    let bin = triangle_buffer([0, 1, 2]);
    write(root.path(), "secret.bin", &bin);
    let buffer = format!(r#"{{"byteLength": {}, "uri": "../secret.bin"}}"#, bin.len());
    let path = write(&scene_dir, "up.gltf", triangle_gltf(&buffer, r#"[{"mesh": 0}]"#, ""));
    let err = load_scene(&path).unwrap_err();
    assert!(matches!(&err, SceneError::UriOutsideScene { uri, .. } if uri == "../secret.bin"), "{err}");

    let extra = r#", "images": [{"uri": "/etc/passwd"}]"#;
    let path = write(&scene_dir, "abs.gltf", triangle_gltf(&data_uri(&bin), r#"[{"mesh": 0}]"#, extra));
    let err = load_scene(&path).unwrap_err();
    assert!(matches!(&err, SceneError::UriOutsideScene { uri, .. } if uri == "/etc/passwd"), "{err}");

    for uri in ["file:///etc/passwd", "https://example.com/a.bin", "a/../../secret.bin", "%2e%2e/secret.bin"] {
        let buffer = format!(r#"{{"byteLength": 80, "uri": "{uri}"}}"#);
        let path = write(&scene_dir, "other.gltf", triangle_gltf(&buffer, r#"[{"mesh": 0}]"#, ""));
        assert!(matches!(load_scene(&path), Err(SceneError::UriOutsideScene { .. })), "{uri}");
    }
}

#[test]
fn error_too_large() {
    let dir = tempfile::tempdir().unwrap();
    let ply = "ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\nproperty float y\n\
               property float z\nend_header\n";
    let mut bytes = ply.as_bytes().to_vec();
    bytes.extend([0u8; 12]);
    let path = write(dir.path(), "huge.ply", &bytes);
    let err = load_scene(&path).unwrap_err();
    assert!(
        matches!(&err, SceneError::TooLarge { declared: 4_000_000_000, location, .. } if location == "element vertex"),
        "{err}"
    );
    // Within the limit, but more than the file's 12 payload bytes hold.
    let thin = String::from_utf8(bytes).unwrap().replace("4000000000", "1000");
    let path = write(dir.path(), "thin.ply", thin);
    let err = load_scene(&path).unwrap_err();
    assert!(matches!(&err, SceneError::TooLarge { declared: 1000, limit: 1, .. }), "{err}");

    let path =
        write(dir.path(), "huge.gltf", triangle_gltf(r#"{"byteLength": 1000000000000}"#, r#"[{"mesh": 0}]"#, ""));
    let err = load_scene(&path).unwrap_err();
    assert!(
        matches!(&err, SceneError::TooLarge { declared: 1_000_000_000_000, location, .. } if location == "buffer 0"),
        "{err}"
    );
}

// ---------------------------------------------------------------- robustness

/// Truncations and seeded random byte edits of good files: every one loads
/// or fails with an error, none panics.
#[test]
fn malformed_inputs_never_panic() {
    let dir = tempfile::tempdir().unwrap();
    let bin = triangle_buffer([0, 1, 2]);
    let gltf = triangle_gltf(&data_uri(&bin), TRANSFORMED_NODES, "");
    let glb_bytes = glb(&triangle_gltf(&format!(r#"{{"byteLength": {}}}"#, bin.len()), r#"[{"mesh": 0}]"#, ""), &bin);
    let ascii_ply = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n\
                     element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
    write(dir.path(), "quad.mtl", "newmtl red\nKd 0.25 0.5 0.75\n");
    let files: Vec<(&str, Vec<u8>)> = vec![
        ("m.obj", QUAD_OBJ.as_bytes().to_vec()),
        ("m.ply", binary_ply(false, "vertex_indices")),
        ("b.ply", binary_ply(true, "vertex_index")),
        ("a.ply", ascii_ply.as_bytes().to_vec()),
        ("m.gltf", gltf.into_bytes()),
        ("m.glb", glb_bytes),
    ];
    let mut state: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    let mut errors = 0usize;
    for (name, good) in &files {
        let mut variants: Vec<Vec<u8>> = (0..good.len()).step_by(3).map(|n| good[..n].to_vec()).collect();
        for _ in 0..300 {
            let mut v = good.clone();
            for _ in 0..1 + next() % 4 {
                let at = (next() % v.len() as u64) as usize;
                v[at] = match next() % 4 {
                    0 => 0xFF,
                    1 => b'9',
                    2 => b'-',
                    _ => next() as u8,
                };
            }
            variants.push(v);
        }
        for v in variants {
            let path = write(dir.path(), name, &v);
            let result = std::panic::catch_unwind(|| load_scene(&path));
            match result {
                Ok(Ok(_)) => {}
                Ok(Err(_)) => errors += 1,
                Err(_) => panic!("{name}: loader panicked on {:?}", String::from_utf8_lossy(&v)),
            }
        }
    }
    assert!(errors > 0);
}

// ---------------------------------------------------------------- real scenes

/// Loads the real scenes of an optional local scene folder (when present) and
/// checks the triangle counts its README gives. Run with `--ignored`.
#[test]
#[ignore = "needs a local folder of real scenes; run with --ignored"]
fn real_scenes_load() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/scenes");
    if !root.join("README.md").is_file() {
        eprintln!("no scene folder at {}; skipped", root.display());
        return;
    }
    // (file, README triangle count, zero-area triangles the README names).
    let scenes: &[(&str, usize, usize)] = &[
        ("sibenik/sibenik.obj", 73_564, 11),
        ("dabrovic-sponza/sponza.obj", 66_454, 1),
        ("the-city/the_city.obj", 11_826, 0),
        ("armadillo-70k/Armadillo.ply", 70_744, 0),
        ("bunny/stanford-bunny.obj", 69_451, 0),
        ("duck/Duck.glb", 4_212, 0),
        ("box-textured/BoxTextured.glb", 12, 0),
        ("damaged-helmet/DamagedHelmet.gltf", 15_452, 0),
        ("balloon/scene.gltf", 35_698, 0),
    ];
    for &(file, count, zero_area) in scenes {
        let path = root.join(file);
        let t = std::time::Instant::now();
        let scene = match load_scene(&path) {
            Ok(s) => s,
            Err(e) => panic!("{file}: {e}"),
        };
        let r = &scene.report;
        let b = scene.bounds();
        println!(
            "{file}: input {} kept {} dropped {} (non-finite {}) fanned {} materials {} textures {} camera {:?} \
             bounds {:?}..{:?} warnings {:?} ({:.2?})",
            r.input_triangles,
            scene.triangles.len(),
            r.dropped_triangles,
            r.dropped_non_finite,
            r.fanned_polygons,
            scene.materials.len(),
            scene.textures.len(),
            scene.camera,
            b.min,
            b.max,
            r.warnings,
            t.elapsed()
        );
        assert_eq!(r.input_triangles, count, "{file}");
        let expected_kept = count - zero_area;
        let diff = scene.triangles.len().abs_diff(expected_kept);
        assert!(diff <= count / 1000 + 2, "{file}: kept {} expected about {expected_kept}", scene.triangles.len());
        for t in &scene.triangles {
            assert!((t.material as usize) < scene.materials.len());
        }
    }
}

/// A ground triangle (TRIANGLES), a strip wall (TRIANGLE_STRIP, 6
/// vertices), a fan roof (TRIANGLE_FAN, 5 vertices), the same fan indexed,
/// and one primitive of each mode without a surface (POINTS, LINES,
/// LINE_LOOP, LINE_STRIP): strips and fans expand with the glTF 2.0 winding
/// (section 3.7.2.1), so every triangle here faces +z as its first does;
/// the others are skipped with a warning naming the mode.
#[test]
fn gltf_strips_and_fans_expand_to_triangles_and_lines_are_skipped_with_a_warning() {
    let tri = [[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    let strip =
        [[0.0f32, 0.0, 1.0], [1.0, 0.0, 1.0], [0.0, 1.0, 1.0], [1.0, 1.0, 1.0], [0.0, 2.0, 1.0], [1.0, 2.0, 1.0]];
    let fan = [[0.0f32, 0.0, 2.0], [1.0, 0.0, 2.0], [1.0, 1.0, 2.0], [0.0, 1.0, 2.0], [-1.0, 1.0, 2.0]];
    let lines = [[0.0f32, 0.0, 3.0], [1.0, 0.0, 3.0]];
    let mut bin = Vec::new();
    for p in tri.iter().chain(&strip).chain(&fan).chain(&lines) {
        for c in p {
            bin.extend(c.to_le_bytes());
        }
    }
    for i in [0u16, 1, 2, 3, 4, 0] {
        bin.extend(i.to_le_bytes());
    }
    let accessor = |offset: usize, count: usize| {
        format!(
            r#"{{"bufferView": 0, "byteOffset": {offset}, "componentType": 5126, "count": {count}, "type": "VEC3", "min": [-1,0,0], "max": [1,2,3]}}"#
        )
    };
    let gltf = format!(
        r#"{{
  "asset": {{"version": "2.0"}},
  "scene": 0,
  "scenes": [{{"nodes": [0]}}],
  "nodes": [{{"mesh": 0}}],
  "meshes": [{{"primitives": [
    {{"attributes": {{"POSITION": 0}}, "mode": 4}},
    {{"attributes": {{"POSITION": 1}}, "mode": 5}},
    {{"attributes": {{"POSITION": 2}}, "mode": 6}},
    {{"attributes": {{"POSITION": 2}}, "indices": 4, "mode": 6}},
    {{"attributes": {{"POSITION": 3}}, "mode": 1}},
    {{"attributes": {{"POSITION": 3}}, "mode": 0}},
    {{"attributes": {{"POSITION": 2}}, "mode": 2}},
    {{"attributes": {{"POSITION": 2}}, "mode": 3}}
  ]}}],
  "buffers": [{buffer}],
  "bufferViews": [
    {{"buffer": 0, "byteOffset": 0, "byteLength": 192}},
    {{"buffer": 0, "byteOffset": 192, "byteLength": 10}}
  ],
  "accessors": [{a0}, {a1}, {a2}, {a3},
    {{"bufferView": 1, "componentType": 5123, "count": 5, "type": "SCALAR"}}]
}}"#,
        buffer = data_uri(&bin),
        a0 = accessor(0, 3),
        a1 = accessor(36, 6),
        a2 = accessor(108, 5),
        a3 = accessor(168, 2),
    );
    let dir = tempfile::tempdir().unwrap();
    let path = write(dir.path(), "modes.gltf", gltf);
    let scene = load_scene(&path).unwrap();
    // 1 + 4 (strip of 6) + 3 (fan of 5) + 3 (the indexed fan).
    assert_eq!(scene.triangles.len(), 11, "{:?}", scene.report.warnings);
    for t in &scene.triangles {
        let [a, b, c] = t.positions;
        let n = (b - a).cross(c - a);
        assert!(n.z > 0.0 && n.x == 0.0 && n.y == 0.0, "winding of {:?}: {n:?}", t.positions);
    }
    // The strip's triangles, in order: (v0 v1 v2), (v1 v3 v2), (v2 v3 v4), (v3 v5 v4).
    let s = |i: usize| Vec3::from_array(strip[i]);
    let expect = [[s(0), s(1), s(2)], [s(1), s(3), s(2)], [s(2), s(3), s(4)], [s(3), s(5), s(4)]];
    for (t, e) in scene.triangles[1..5].iter().zip(expect) {
        assert_eq!(t.positions, e);
    }
    // The fan's: (v1 v2 v0), (v2 v3 v0), (v3 v4 v0); the indexed one the same.
    let f = |i: usize| Vec3::from_array(fan[i]);
    let expect = [[f(1), f(2), f(0)], [f(2), f(3), f(0)], [f(3), f(4), f(0)]];
    for (t, e) in scene.triangles[5..8].iter().chain(&scene.triangles[8..11]).zip(expect.iter().chain(&expect)) {
        assert_eq!(t.positions, *e);
    }
    // Every mode without a surface is skipped and counted, one warning each.
    let warnings = scene.report.warnings.join("\n");
    for mode in ["Points", "Lines", "LineLoop", "LineStrip"] {
        assert!(warnings.contains(&format!("1 x primitives of mode {mode} skipped")), "{mode}: {warnings}");
    }
}

/// `folder/name` with `data`.
fn put(dir: &Path, name: &str, data: impl AsRef<[u8]>) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, data).unwrap();
    p
}

fn png(dir: &Path, name: &str) -> PathBuf {
    let p = dir.join(name);
    image::RgbaImage::from_pixel(2, 2, image::Rgba([255, 0, 0, 255])).save(&p).unwrap();
    p
}

const QUAD_OBJ_BODY: &str = "usemtl red\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n";

/// OBJ material libraries and textures are confined to the scene's folder,
/// symlinks followed: one named by `../`, by an absolute path or through a
/// symlink inside the folder is not read (the default material, a warning
/// naming the path); `allow_outside_paths` reads them.
#[test]
fn obj_material_libraries_and_textures_outside_the_folder_are_not_read() {
    let root = tempfile::tempdir().unwrap();
    let (scene_dir, outside) = (root.path().join("scene"), root.path().join("outside"));
    std::fs::create_dir_all(&scene_dir).unwrap();
    std::fs::create_dir_all(&outside).unwrap();
    let outside_mtl = put(&outside, "lib.mtl", "newmtl red\nKd 1 0 0\n");
    std::os::unix::fs::symlink(&outside_mtl, scene_dir.join("link.mtl")).unwrap();
    let refs = ["../outside/lib.mtl".to_string(), outside_mtl.display().to_string(), "link.mtl".to_string()];
    for (i, mtllib) in refs.iter().enumerate() {
        let obj = put(&scene_dir, &format!("m{i}.obj"), format!("mtllib {mtllib}\n{QUAD_OBJ_BODY}"));
        let scene = load_scene(&obj).unwrap();
        assert_eq!(scene.materials.len(), 1, "{mtllib}: only the default material");
        assert_eq!(scene.materials[0].base_color, [0.8; 3], "{mtllib}");
        let w = scene.report.warnings.join("\n");
        assert!(w.contains("material library") && w.contains("outside the scene's folder"), "{mtllib}: {w}");
        let allowed = LoadOptions { allow_outside_paths: true };
        let scene = rayorder_scene::load_scene_with(&obj, &allowed).unwrap();
        assert_eq!(scene.materials[0].base_color, [1.0, 0.0, 0.0], "{mtllib}: read when allowed");
    }
    // Textures: the MTL is inside, its map_Kd leads out.
    let outside_png = png(&outside, "tex.png");
    std::os::unix::fs::symlink(&outside_png, scene_dir.join("tex-link.png")).unwrap();
    let maps = ["../outside/tex.png".to_string(), outside_png.display().to_string(), "tex-link.png".to_string()];
    for (i, map) in maps.iter().enumerate() {
        put(&scene_dir, &format!("t{i}.mtl"), format!("newmtl red\nKd 1 1 1\nmap_Kd {map}\n"));
        let obj = put(&scene_dir, &format!("t{i}.obj"), format!("mtllib t{i}.mtl\n{QUAD_OBJ_BODY}"));
        let scene = load_scene(&obj).unwrap();
        assert_eq!(scene.materials[0].base_color_texture, None, "{map}");
        assert!(scene.textures.is_empty(), "{map}");
        let w = scene.report.warnings.join("\n");
        assert!(w.contains("texture") && w.contains("outside the scene's folder"), "{map}: {w}");
        let allowed = LoadOptions { allow_outside_paths: true };
        let scene = rayorder_scene::load_scene_with(&obj, &allowed).unwrap();
        assert_eq!(scene.materials[0].base_color_texture, Some(0), "{map}: read when allowed");
    }
    // Inside the folder, a texture and a library load as before, no warning.
    png(&scene_dir, "in.png");
    put(&scene_dir, "in.mtl", "newmtl red\nKd 1 1 1\nmap_Kd in.png\n");
    let obj = put(&scene_dir, "in.obj", format!("mtllib in.mtl\n{QUAD_OBJ_BODY}"));
    let scene = load_scene(&obj).unwrap();
    assert_eq!(scene.materials[0].base_color_texture, Some(0));
    assert!(scene.report.warnings.is_empty(), "{:?}", scene.report.warnings);
}

/// glTF buffer and image URIs are resolved, symlinks followed: one leaving
/// the folder by `../`, by an absolute path or through a symlink inside it
/// refuses the scene.
#[test]
fn gltf_uris_that_resolve_outside_the_folder_refuse_the_scene() {
    let root = tempfile::tempdir().unwrap();
    let (scene_dir, outside) = (root.path().join("scene"), root.path().join("outside"));
    std::fs::create_dir_all(&scene_dir).unwrap();
    std::fs::create_dir_all(&outside).unwrap();
    let bin = triangle_buffer([0, 1, 2]);
    let outside_bin = put(&outside, "tri.bin", &bin);
    std::os::unix::fs::symlink(&outside_bin, scene_dir.join("link.bin")).unwrap();
    let buffer = |uri: &str| format!(r#"{{"byteLength": {}, "uri": "{uri}"}}"#, bin.len());
    let absolute = outside_bin.display().to_string();
    for uri in ["../outside/tri.bin", absolute.as_str(), "link.bin"] {
        let path = put(&scene_dir, "tri.gltf", triangle_gltf(&buffer(uri), r#"[{"mesh": 0}]"#, ""));
        let err = load_scene(&path).unwrap_err();
        assert!(matches!(err, SceneError::UriOutsideScene { .. }), "{uri}: {err}");
    }
    // The same buffer inside the folder loads.
    put(&scene_dir, "in.bin", &bin);
    let path = put(&scene_dir, "tri.gltf", triangle_gltf(&buffer("in.bin"), r#"[{"mesh": 0}]"#, ""));
    assert_eq!(load_scene(&path).unwrap().triangles.len(), 1);
    // An image through a symlink that leads out refuses the scene too.
    let outside_png = png(&outside, "tex.png");
    std::os::unix::fs::symlink(&outside_png, scene_dir.join("tex-link.png")).unwrap();
    let images = r#", "images": [{"uri": "tex-link.png"}]"#;
    let path = put(&scene_dir, "img.gltf", triangle_gltf(&buffer("in.bin"), r#"[{"mesh": 0}]"#, images));
    let err = load_scene(&path).unwrap_err();
    assert!(matches!(err, SceneError::UriOutsideScene { .. }), "{err}");
}

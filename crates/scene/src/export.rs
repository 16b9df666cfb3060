//! Writing a [`Scene`] as Wavefront OBJ, so that a built-in scene (or a
//! loaded one, after its transforms are applied) can be rendered by an
//! outside renderer and compared pixel by pixel under the same spec.
//!
//! The file has a comment header (scene name, source, counts, the camera),
//! then `v`, `vt`, `vn` records and `f a/t/n b/t/n c/t/n` faces (`a//n` when
//! a triangle has no UVs), grouped by `usemtl` with one `# Kd` comment per
//! material. Every triangle gets normals: its own per-corner normals when it
//! has them, else its geometric normal at all three corners, so a reader
//! sees the same shading normal the spec (section 3) would use. Positions,
//! normals and UVs are deduplicated by their exact bits.
//!
//! Floats are written with 9 significant digits (`{:.8e}`), which is enough
//! for every f32 to read back bit-exactly even through a parser that reads
//! an f64 first and rounds it to f32 (the shortest round-trip form is not:
//! it can lie so close to a rounding boundary that the double rounding
//! crosses it).

use crate::Scene;
use glam::{Vec2, Vec3};
use std::collections::HashMap;
use std::io::{self, Write};

/// Writes `scene` as OBJ to `out`, with `usemtl` names but no `mtllib`
/// (see [`write_obj_with_mtllib`] and [`write_mtl`] to carry colours along).
pub fn write_obj<W: Write>(scene: &Scene, out: W) -> io::Result<()> {
    write_obj_with_mtllib(scene, out, None)
}

/// Writes `scene` as OBJ to `out`; with `mtllib = Some(file)` the file
/// names a material library (write it with [`write_mtl`]).
pub fn write_obj_with_mtllib<W: Write>(scene: &Scene, out: W, mtllib: Option<&str>) -> io::Result<()> {
    let mut out = io::BufWriter::new(out);
    let names = obj_material_names(scene);

    // Index the attributes first so the header can state the counts.
    let mut positions = Indexer::default();
    let mut normals = Indexer::default();
    let mut uvs = Indexer::default();
    let mut faces: Vec<[(u32, Option<u32>, u32); 3]> = Vec::with_capacity(scene.triangles.len());
    for tri in &scene.triangles {
        let [v0, v1, v2] = tri.positions;
        let ns = tri.normals.unwrap_or_else(|| {
            let ng = (v1 - v0).cross(v2 - v0).normalize_or_zero();
            [ng; 3]
        });
        let mut face = [(0, None, 0); 3];
        for (c, slot) in face.iter_mut().enumerate() {
            let p = positions.index(vec3_bits(tri.positions[c]));
            let t = tri.uvs.map(|uv| uvs.index(vec2_bits(uv[c])));
            let n = normals.index(vec3_bits(ns[c]));
            *slot = (p, t, n);
        }
        faces.push(face);
    }

    writeln!(out, "# rayorder-scene OBJ export")?;
    writeln!(out, "# scene: {}", one_line(&scene.name))?;
    writeln!(out, "# source: {}", one_line(&scene.report.source))?;
    writeln!(
        out,
        "# triangles: {}  positions: {}  normals: {}  uvs: {}",
        faces.len(),
        positions.items.len(),
        normals.items.len(),
        uvs.items.len()
    )?;
    if let Some(cam) = scene.camera {
        writeln!(
            out,
            "# camera: eye {} {} {}  target {} {} {}  up {} {} {}  vfov_deg {}",
            cam.eye.x,
            cam.eye.y,
            cam.eye.z,
            cam.target.x,
            cam.target.y,
            cam.target.z,
            cam.up.x,
            cam.up.y,
            cam.up.z,
            cam.vfov_deg
        )?;
    }
    for (i, (m, name)) in scene.materials.iter().zip(&names).enumerate() {
        let [r, g, b] = m.base_color;
        writeln!(out, "# material {i} {name} Kd {r} {g} {b}")?;
    }
    if let Some(lib) = mtllib {
        writeln!(out, "mtllib {}", one_line(lib))?;
    }

    for p in &positions.items {
        writeln!(out, "v {:.8e} {:.8e} {:.8e}", f32::from_bits(p[0]), f32::from_bits(p[1]), f32::from_bits(p[2]))?;
    }
    for t in &uvs.items {
        // The scene's UVs have v = 0 at the image top (glTF's convention);
        // OBJ's v = 0 is the bottom, and the OBJ loader flips it back.
        writeln!(out, "vt {:.8e} {:.8e}", f32::from_bits(t[0]), 1.0 - f32::from_bits(t[1]))?;
    }
    for n in &normals.items {
        writeln!(out, "vn {:.8e} {:.8e} {:.8e}", f32::from_bits(n[0]), f32::from_bits(n[1]), f32::from_bits(n[2]))?;
    }

    let mut current = None;
    for (tri, face) in scene.triangles.iter().zip(&faces) {
        if current != Some(tri.material) {
            current = Some(tri.material);
            if let Some(name) = names.get(tri.material as usize) {
                writeln!(out, "usemtl {name}")?;
            }
        }
        write!(out, "f")?;
        for &(p, t, n) in face {
            // OBJ indices are 1-based.
            match t {
                Some(t) => write!(out, " {}/{}/{}", p + 1, t + 1, n + 1)?,
                None => write!(out, " {}//{}", p + 1, n + 1)?,
            }
        }
        writeln!(out)?;
    }
    out.flush()
}

/// Writes a material library for `scene`: one `newmtl` with `Kd` per
/// material, under the names [`write_obj`] uses in `usemtl`.
pub fn write_mtl<W: Write>(scene: &Scene, out: W) -> io::Result<()> {
    let mut out = io::BufWriter::new(out);
    writeln!(out, "# rayorder-scene MTL export: {}", one_line(&scene.name))?;
    for (m, name) in scene.materials.iter().zip(obj_material_names(scene)) {
        let [r, g, b] = m.base_color;
        writeln!(out, "newmtl {name}\nKd {r:.8e} {g:.8e} {b:.8e}\n")?;
    }
    out.flush()
}

/// The names the exporter gives the materials, in order: each material's
/// own name with whitespace and `#` replaced by `_`, or `material_I` when it is
/// empty, with `_I` appended when a name would repeat (so every `usemtl`
/// names exactly one material).
pub fn obj_material_names(scene: &Scene) -> Vec<String> {
    let mut seen = std::collections::HashSet::new();
    let mut names = Vec::with_capacity(scene.materials.len());
    for (i, m) in scene.materials.iter().enumerate() {
        // `#` would start a comment in the `usemtl` line.
        let clean: String =
            m.name.chars().map(|c| if c.is_whitespace() || c.is_control() || c == '#' { '_' } else { c }).collect();
        let base = if clean.is_empty() { format!("material_{i}") } else { clean };
        let mut name = base.clone();
        // A repeat gets `_I`; if that is taken too (a user's own `x_3`), count up.
        let mut k = 0;
        while !seen.insert(name.clone()) {
            name = if k == 0 { format!("{base}_{i}") } else { format!("{base}_{i}_{k}") };
            k += 1;
        }
        names.push(name);
    }
    names
}

/// Deduplicates attribute records by their exact bits, numbering them in
/// first-use order (lookups only, so the output order is deterministic).
#[derive(Default)]
struct Indexer<const N: usize> {
    map: HashMap<[u32; N], u32>,
    items: Vec<[u32; N]>,
}

impl<const N: usize> Indexer<N> {
    fn index(&mut self, key: [u32; N]) -> u32 {
        *self.map.entry(key).or_insert_with(|| {
            self.items.push(key);
            (self.items.len() - 1) as u32
        })
    }
}

fn vec3_bits(v: Vec3) -> [u32; 3] {
    [v.x.to_bits(), v.y.to_bits(), v.z.to_bits()]
}

fn vec2_bits(v: Vec2) -> [u32; 2] {
    [v.x.to_bits(), v.y.to_bits()]
}

/// A name or path on one comment line (newlines would end the comment).
fn one_line(s: &str) -> String {
    s.replace(['\n', '\r'], " ")
}

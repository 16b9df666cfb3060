//! Tests of the built-in procedural scenes and the OBJ exporter.
//!
//! Besides structural checks (counts, determinism, closedness), a few tests
//! cast low-resolution primary rays through each scene's default camera
//! with a tiny BVH written here (the project's own BVH crate depends on this
//! one), to check that the cameras frame what the scene documentation
//! promises: the forest fills the frame, the city has sky at the top, the
//! armadillo sits inside the frame with background around it.

use glam::{Vec2, Vec3};
use rayorder_core::camera::Camera;
use rayorder_scene::builtin::{self, NAMES};
use rayorder_scene::export::{obj_material_names, write_mtl, write_obj, write_obj_with_mtllib};
use rayorder_scene::{Material, Scene, SceneError, Triangle};
use std::collections::{HashMap, HashSet};

/// Inclusive triangle-count ranges each built-in must land in (the paper
/// scenes' size classes for the stand-ins; exact counts for the small ones).
const COUNTS: &[(&str, usize, usize)] = &[
    ("city", 100_000, 160_000),
    ("forest", 150_000, 200_000),
    ("armadillo", 300_000, 400_000),
    ("plane", 2, 512),
    ("box-inside", 12, 12),
    ("corner", 6, 6),
    ("lit-room", 26, 26),
];

fn build(name: &str) -> Scene {
    match builtin::build(name) {
        Ok(s) => s,
        Err(e) => panic!("builtin:{name} failed to build: {e}"),
    }
}

fn camera(scene: &Scene) -> Camera {
    scene.camera.unwrap_or_else(|| panic!("{} has no camera", scene.name))
}

fn material_index(scene: &Scene, name: &str) -> u32 {
    scene.materials.iter().position(|m| m.name == name).unwrap_or_else(|| panic!("{}: no material {name}", scene.name))
        as u32
}

fn bits3(v: Vec3) -> [u32; 3] {
    [v.x.to_bits(), v.y.to_bits(), v.z.to_bits()]
}

/// Undirected edges of `tris` with positions identified by their bits:
/// `(edge -> uses, directed edge -> uses)`.
type EdgeUse = (HashMap<([u32; 3], [u32; 3]), u32>, HashMap<([u32; 3], [u32; 3]), u32>);

fn edge_uses(tris: &[Triangle]) -> EdgeUse {
    let mut undirected = HashMap::new();
    let mut directed = HashMap::new();
    for t in tris {
        for c in 0..3 {
            let a = bits3(t.positions[c]);
            let b = bits3(t.positions[(c + 1) % 3]);
            *directed.entry((a, b)).or_insert(0) += 1;
            *undirected.entry((a.min(b), a.max(b))).or_insert(0) += 1;
        }
    }
    (undirected, directed)
}

/// Asserts that `tris` form a closed, consistently oriented 2-manifold
/// surface: every undirected edge is used by exactly two triangles, once in
/// each direction.
fn assert_closed_manifold(name: &str, tris: &[Triangle]) {
    let (undirected, directed) = edge_uses(tris);
    let bad: Vec<_> = undirected.iter().filter(|(_, &n)| n != 2).take(5).collect();
    assert!(bad.is_empty(), "{name}: edges not used exactly twice (first few: {bad:?})");
    let twice: Vec<_> = directed.iter().filter(|(_, &n)| n != 1).take(5).collect();
    assert!(twice.is_empty(), "{name}: inconsistently oriented edges: {twice:?}");
}

// ---------------------------------------------------------------------------
// A tiny BVH and ray caster for the framing tests.

struct Bvh<'a> {
    tris: &'a [Triangle],
    order: Vec<u32>,
    nodes: Vec<Node>,
}

struct Node {
    min: Vec3,
    max: Vec3,
    /// Leaf: `count > 0`, triangles `order[start..start + count]`; inner:
    /// children at `start` and `start + 1`.
    start: u32,
    count: u32,
}

impl<'a> Bvh<'a> {
    fn new(tris: &'a [Triangle]) -> Self {
        let mut bvh = Bvh { tris, order: (0..tris.len() as u32).collect(), nodes: Vec::new() };
        let centroids: Vec<Vec3> =
            tris.iter().map(|t| (t.positions[0] + t.positions[1] + t.positions[2]) / 3.0).collect();
        bvh.nodes.push(Node { min: Vec3::ZERO, max: Vec3::ZERO, start: 0, count: 0 });
        bvh.build(0, 0, tris.len(), &centroids);
        bvh
    }

    fn build(&mut self, node: usize, lo: usize, hi: usize, centroids: &[Vec3]) {
        let (mut min, mut max) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
        let (mut cmin, mut cmax) = (min, max);
        for &i in &self.order[lo..hi] {
            for p in self.tris[i as usize].positions {
                min = min.min(p);
                max = max.max(p);
            }
            cmin = cmin.min(centroids[i as usize]);
            cmax = cmax.max(centroids[i as usize]);
        }
        self.nodes[node].min = min;
        self.nodes[node].max = max;
        let ext = cmax - cmin;
        if hi - lo <= 4 || ext.max_element() <= 0.0 {
            self.nodes[node].start = lo as u32;
            self.nodes[node].count = (hi - lo) as u32;
            return;
        }
        let axis = if ext.x >= ext.y && ext.x >= ext.z {
            0
        } else if ext.y >= ext.z {
            1
        } else {
            2
        };
        let mid = (lo + hi) / 2;
        self.order[lo..hi].select_nth_unstable_by(mid - lo, |&a, &b| {
            centroids[a as usize][axis].total_cmp(&centroids[b as usize][axis])
        });
        let left = self.nodes.len();
        self.nodes.push(Node { min: Vec3::ZERO, max: Vec3::ZERO, start: 0, count: 0 });
        self.nodes.push(Node { min: Vec3::ZERO, max: Vec3::ZERO, start: 0, count: 0 });
        self.nodes[node].start = left as u32;
        self.build(left, lo, mid, centroids);
        self.build(left + 1, mid, hi, centroids);
    }

    /// Closest hit `(t, triangle)` in `(0, t_max)`, both faces.
    fn hit(&self, o: Vec3, d: Vec3, t_max: f32) -> Option<(f32, u32)> {
        let inv = d.recip();
        let mut best: Option<(f32, u32)> = None;
        let mut stack = vec![0usize];
        while let Some(n) = stack.pop() {
            let node = &self.nodes[n];
            let limit = best.map_or(t_max, |b| b.0);
            let t0 = (node.min - o) * inv;
            let t1 = (node.max - o) * inv;
            let tn = t0.min(t1).max_element().max(0.0);
            let tf = t0.max(t1).min_element().min(limit);
            if tn > tf {
                continue;
            }
            if node.count > 0 {
                for &i in &self.order[node.start as usize..(node.start + node.count) as usize] {
                    if let Some(t) = intersect(&self.tris[i as usize], o, d) {
                        if t < best.map_or(t_max, |b| b.0) {
                            best = Some((t, i));
                        }
                    }
                }
            } else {
                stack.push(node.start as usize);
                stack.push(node.start as usize + 1);
            }
        }
        best
    }
}

/// Möller-Trumbore, both faces, `t > 0`.
fn intersect(tri: &Triangle, o: Vec3, d: Vec3) -> Option<f32> {
    let [v0, v1, v2] = tri.positions;
    let e1 = v1 - v0;
    let e2 = v2 - v0;
    let p = d.cross(e2);
    let det = e1.dot(p);
    if det == 0.0 {
        return None;
    }
    let inv = 1.0 / det;
    let s = o - v0;
    let u = s.dot(p) * inv;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = s.cross(e1);
    let v = d.dot(q) * inv;
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    let t = e2.dot(q) * inv;
    (t > 0.0).then_some(t)
}

/// Primary-ray hits of a `w x h` image through the scene's camera (spec
/// section 2), row-major, `y = 0` at the top.
fn primary_hits(scene: &Scene, bvh: &Bvh, w: u32, h: u32) -> Vec<Option<(f32, u32)>> {
    let basis = camera(scene).basis(w, h).expect("valid camera");
    let mut out = Vec::with_capacity((w * h) as usize);
    for y in 0..h {
        for x in 0..w {
            out.push(bvh.hit(basis.eye, basis.primary_dir(x, y), f32::INFINITY));
        }
    }
    out
}

fn hit_fraction(hits: &[Option<(f32, u32)>]) -> f64 {
    hits.iter().filter(|h| h.is_some()).count() as f64 / hits.len() as f64
}

/// A simplified AO estimate at a hit (cosine-weighted directions from a
/// Fibonacci-like set, origin nudged off the surface): enough to check the
/// analytic scenes' closed-form AO, not the spec's exact estimator.
fn simple_ao(bvh: &Bvh, tri: &Triangle, p: Vec3, view: Vec3, radius: f32, samples: u32) -> f32 {
    let [v0, v1, v2] = tri.positions;
    let mut n = (v1 - v0).cross(v2 - v0).normalize();
    if n.dot(view) > 0.0 {
        n = -n;
    }
    let (b1, b2) = n.any_orthonormal_pair();
    let origin = p + n * (1e-4 * (1.0 + p.abs().max_element()));
    let mut open = 0;
    for k in 0..samples {
        let u1 = (k as f32 + 0.5) / samples as f32;
        let u2 = (k as f32 * 0.618_034).fract();
        let r = u1.sqrt();
        let phi = std::f32::consts::TAU * u2;
        let d = b1 * (r * phi.cos()) + b2 * (r * phi.sin()) + n * (1.0 - u1).max(0.0).sqrt();
        if bvh.hit(origin, d.normalize(), radius).is_none() {
            open += 1;
        }
    }
    open as f32 / samples as f32
}

// ---------------------------------------------------------------------------

#[test]
fn every_name_builds_with_counts_in_range_and_nothing_dropped() {
    assert_eq!(COUNTS.iter().map(|c| c.0).collect::<Vec<_>>(), NAMES, "COUNTS table out of date");
    for &(name, lo, hi) in COUNTS {
        let scene = build(name);
        let n = scene.triangles.len();
        assert_eq!(scene.name, name);
        assert_eq!(scene.report.source, format!("builtin:{name}"));
        assert_eq!(scene.report.dropped_triangles, 0, "{name} has degenerate triangles");
        assert_eq!(scene.report.input_triangles, n);
        assert!((lo..=hi).contains(&n), "{name}: {n} triangles, expected {lo}..={hi}");
        assert!(scene.triangles.iter().all(|t| !t.is_degenerate() && t.positions.iter().all(|p| p.is_finite())));
        for t in &scene.triangles {
            assert!((t.material as usize) < scene.materials.len());
            if let Some(ns) = t.normals {
                assert!(
                    ns.iter().all(|v| v.is_finite() && (v.length() - 1.0).abs() < 1e-3),
                    "{name}: bad normal {ns:?}"
                );
            }
        }
        let cam = camera(&scene);
        assert!(cam.eye.is_finite() && cam.target.is_finite() && cam.up.is_finite());
        assert!(cam.basis(1024, 768).is_ok() && cam.basis(512, 512).is_ok(), "{name}: camera {cam:?}");
        // Distinct materials get distinct colours.
        let colours: HashSet<[u32; 3]> = scene.materials.iter().map(|m| m.base_color.map(f32::to_bits)).collect();
        assert_eq!(colours.len(), scene.materials.len(), "{name}: repeated material colours");
    }
}

#[test]
fn unknown_name_lists_the_known_ones() {
    match builtin::build("teapot") {
        Err(SceneError::UnknownBuiltin { name, known }) => {
            assert_eq!(name, "teapot");
            for n in NAMES {
                assert!(known.contains(n), "{known} lacks {n}");
            }
        }
        other => panic!("expected UnknownBuiltin, got {:?}", other.map(|s| s.name)),
    }
    let msg = builtin::build("").err().map(|e| e.to_string()).unwrap_or_default();
    assert!(msg.contains("box-inside"), "{msg}");
}

#[test]
fn list_matches_names_and_built_cameras() {
    let list = builtin::list();
    assert_eq!(list.iter().map(|i| i.name).collect::<Vec<_>>(), NAMES);
    for info in list {
        assert!(!info.description.is_empty() && !info.description.contains('\n'));
        assert_eq!(Some(info.camera), build(info.name).camera, "{}", info.name);
    }
}

#[test]
fn builds_are_deterministic_to_the_bit() {
    for &name in NAMES {
        let a = build(name);
        let b = build(name);
        assert_eq!(a.triangles.len(), b.triangles.len(), "{name}");
        let key = |t: &Triangle| {
            (
                t.positions.map(bits3),
                t.normals.map(|n| n.map(bits3)),
                t.uvs.map(|u| u.map(|v| [v.x, v.y].map(f32::to_bits))),
                t.material,
            )
        };
        let same = a.triangles.iter().zip(&b.triangles).all(|(x, y)| key(x) == key(y));
        assert!(same, "{name}: two builds differ");
        assert_eq!(a.materials, b.materials);
        assert_eq!(a.camera, b.camera);
    }
}

#[test]
fn armadillo_is_closed_and_manifold() {
    let scene = build("armadillo");
    assert_closed_manifold("armadillo", &scene.triangles);
    // A closed genus-0 surface: V - E + F = 2.
    let (edges, _) = edge_uses(&scene.triangles);
    let verts: HashSet<[u32; 3]> = scene.triangles.iter().flat_map(|t| t.positions.map(bits3)).collect();
    let euler = verts.len() as i64 - edges.len() as i64 + scene.triangles.len() as i64;
    assert_eq!(euler, 2);
    // Smooth normals everywhere, pointing out of the body (the body is
    // star-shaped about the origin, so outward means away from it).
    for t in &scene.triangles {
        let ns = t.normals.expect("armadillo has vertex normals");
        let c = (t.positions[0] + t.positions[1] + t.positions[2]) / 3.0;
        let ng = (t.positions[1] - t.positions[0]).cross(t.positions[2] - t.positions[0]);
        assert!(ng.dot(c) > 0.0, "inward-wound face");
        assert!(ns.iter().all(|n| n.dot(ng) > 0.0), "vertex normal against its face");
    }
}

#[test]
fn box_inside_is_a_closed_box_around_the_eye() {
    let scene = build("box-inside");
    assert_closed_manifold("box-inside", &scene.triangles);
    let b = scene.bounds();
    let eye = camera(&scene).eye;
    assert!(eye.cmpgt(b.min).all() && eye.cmplt(b.max).all(), "eye {eye} outside {b:?}");
    // Every vertex is a box corner.
    for t in &scene.triangles {
        for p in t.positions {
            for a in 0..3 {
                assert!(p[a] == b.min[a] || p[a] == b.max[a]);
            }
        }
    }
}

#[test]
fn plane_is_planar_and_alone() {
    let scene = build("plane");
    for t in &scene.triangles {
        assert!(t.positions.iter().all(|p| p.y == 0.0), "{t:?}");
        let n = (t.positions[1] - t.positions[0]).cross(t.positions[2] - t.positions[0]);
        assert!(n.x == 0.0 && n.z == 0.0);
    }
    // Above the plane: every AO ray leaves upward.
    assert!(camera(&scene).eye.y > 0.0);
}

#[test]
fn corner_is_a_floor_and_two_walls() {
    let scene = build("corner");
    let mut planes = HashSet::new();
    for t in &scene.triangles {
        let n = (t.positions[1] - t.positions[0]).cross(t.positions[2] - t.positions[0]).normalize();
        let axis = n.abs().max_position();
        assert_eq!(n.abs()[axis], 1.0);
        assert!(t.positions.iter().all(|p| p[axis] == 0.0));
        planes.insert(axis);
    }
    assert_eq!(planes.len(), 3);
    let b = scene.bounds();
    assert_eq!((b.min, b.max), (Vec3::ZERO, Vec3::splat(2.0)));
    let eye = camera(&scene).eye;
    assert!(eye.cmpgt(b.max).all(), "the eye looks in from the open octant");
}

#[test]
fn forest_has_many_thin_foliage_quads() {
    let scene = build("forest");
    let leaf = [material_index(&scene, "leaf"), material_index(&scene, "leaf-dark")];
    let tris: Vec<&Triangle> = scene.triangles.iter().filter(|t| leaf.contains(&t.material)).collect();
    assert!(tris.len() >= 100_000, "only {} foliage triangles", tris.len());
    assert_eq!(tris.len() % 2, 0);
    // Leaves are emitted as pairs (a, b, c), (a, c, d): two coplanar
    // triangles sharing the diagonal, single-sided geometry with no
    // thickness (no back quad), small.
    for pair in tris.chunks(2) {
        let ([a, b, c], [a2, c2, d]) = (pair[0].positions, pair[1].positions);
        assert!(a == a2 && c == c2, "leaf triangles do not share a diagonal");
        let n = (b - a).cross(c - a).normalize();
        assert!(n.dot(d - a).abs() < 1e-4, "leaf quad not planar");
        assert!((c - a).length() < 0.7 && (d - b).length() < 0.7, "leaf too big");
    }
    // Foliage is non-manifold: its outline edges are used once.
    let (edges, _) = edge_uses(&scene.triangles);
    assert!(edges.values().filter(|&&n| n == 1).count() > 100_000);
}

#[test]
fn forest_camera_stands_in_the_clear_above_ground() {
    let scene = build("forest");
    let cam = camera(&scene);
    let nearest =
        scene.triangles.iter().flat_map(|t| t.positions).map(|p| (p - cam.eye).length()).fold(f32::INFINITY, f32::min);
    assert!(nearest > 0.8, "geometry {nearest} m from the eye");
    // The top row of pixels looks below the horizon, so it must end on the
    // ground (whose lowest point is at most 2 m below y = 0) if nothing
    // else: check that the corner rays reach y = -2 inside the ground.
    let b = scene.bounds();
    let basis = cam.basis(1024, 768).expect("valid camera");
    for (x, y) in [(0, 0), (1023, 0), (0, 767), (1023, 767)] {
        let d = basis.primary_dir(x, y);
        assert!(d.y < 0.0, "pixel ({x},{y}) looks up");
        let t = (b.min.y - cam.eye.y) / d.y;
        let p = cam.eye + d * t;
        assert!(
            p.x > b.min.x && p.x < b.max.x && p.z > b.min.z && p.z < b.max.z,
            "corner ray leaves the ground at {p}"
        );
    }
}

#[test]
fn cameras_frame_their_subjects() {
    let (w, h) = (64u32, 48u32);
    for &name in NAMES {
        let scene = build(name);
        let bvh = Bvh::new(&scene.triangles);
        let hits = primary_hits(&scene, &bvh, w, h);
        let frac = hit_fraction(&hits);
        let rows = |r: std::ops::Range<u32>| {
            let sel: Vec<_> = r.flat_map(|y| (0..w).map(move |x| (y * w + x) as usize)).map(|i| hits[i]).collect();
            hit_fraction(&sel)
        };
        let cols = |c: std::ops::Range<u32>| {
            let sel: Vec<_> =
                (0..h).flat_map(|y| c.clone().map(move |x| (y * w + x) as usize)).map(|i| hits[i]).collect();
            hit_fraction(&sel)
        };
        match name {
            // Geometry in every pixel (paper: "geometry covers the whole screen space").
            "forest" | "box-inside" => assert_eq!(frac, 1.0, "{name}: {frac}"),
            // Much empty background, mostly sky at the top, city at the bottom.
            "city" => {
                assert!((0.35..0.9).contains(&frac), "city hit fraction {frac}");
                assert!(rows(0..h / 8) < 0.2, "city: top rows {}", rows(0..h / 8));
                assert_eq!(rows(h - h / 4..h), 1.0, "city: bottom rows");
            }
            // The body inside the frame with background all around.
            "armadillo" => {
                assert!((0.15..0.7).contains(&frac), "armadillo hit fraction {frac}");
                assert_eq!(
                    rows(0..1) + rows(h - 1..h) + cols(0..1) + cols(w - 1..w),
                    0.0,
                    "armadillo touches the border"
                );
                assert!(rows(h / 2 - 2..h / 2 + 2) > 0.2 && cols(w / 2 - 2..w / 2 + 2) > 0.6, "armadillo not centred");
            }
            "plane" => {
                assert!((0.3..1.0).contains(&frac), "plane hit fraction {frac}");
                assert_eq!(rows(h - 1..h), 1.0, "plane: bottom row");
            }
            "corner" => assert!((0.5..1.0).contains(&frac), "corner hit fraction {frac}"),
            "lit-room" => assert!((0.5..1.0).contains(&frac), "lit-room hit fraction {frac}"),
            _ => unreachable!(),
        }
    }
}

#[test]
fn analytic_scenes_have_their_closed_form_ao() {
    let (w, h) = (48u32, 36u32);
    for name in ["plane", "box-inside", "corner"] {
        let scene = build(name);
        let bvh = Bvh::new(&scene.triangles);
        let basis = camera(&scene).basis(w, h).expect("valid camera");
        let diag = scene.bounds().diagonal();
        let mut aos = Vec::new();
        for y in 0..h {
            for x in 0..w {
                let d = basis.primary_dir(x, y);
                let Some((t, i)) = bvh.hit(basis.eye, d, f32::INFINITY) else { continue };
                let p = basis.eye + d * t;
                let radius = if name == "box-inside" { diag * 1.01 } else { 0.1 * diag };
                aos.push((p, simple_ao(&bvh, &scene.triangles[i as usize], p, d, radius, 32)));
            }
        }
        match name {
            "plane" => assert!(aos.iter().all(|&(_, ao)| ao == 1.0)),
            "box-inside" => assert!(aos.iter().all(|&(_, ao)| ao == 0.0)),
            "corner" => {
                // Open far from the walls, occluded near the edges.
                // Near an edge: the second-smallest coordinate (distance to
                // the nearer other face) is small.
                let second = |p: &Vec3| {
                    let mut c = p.to_array();
                    c.sort_by(f32::total_cmp);
                    c[1]
                };
                let near_edge = aos.iter().filter(|(p, _)| second(p) < 0.05 && p.max_element() < 1.5);
                let far = aos.iter().filter(|(p, _)| p.y < 1e-4 && p.x > 1.5 && p.z > 1.5);
                let mean = |it: &mut dyn Iterator<Item = &(Vec3, f32)>| {
                    let v: Vec<f32> = it.map(|a| a.1).collect();
                    v.iter().sum::<f32>() / v.len().max(1) as f32
                };
                let (a_edge, a_far) = (mean(&mut near_edge.into_iter()), mean(&mut far.into_iter()));
                assert!(a_edge < a_far - 0.1, "corner AO near the edges {a_edge} vs far {a_far}");
            }
            _ => unreachable!(),
        }
    }
}

#[test]
fn eye_is_outside_the_closed_subjects() {
    for name in ["city", "armadillo", "corner", "plane"] {
        let scene = build(name);
        let b = scene.bounds();
        let eye = camera(&scene).eye;
        let inside = eye.cmpge(b.min).all() && eye.cmple(b.max).all();
        assert!(!inside, "{name}: eye {eye} inside bounds {b:?}");
    }
}

#[test]
fn builtin_materials_and_normals_are_where_natural() {
    let city = build("city");
    for m in ["street", "sidewalk", "roof", "glass", "brick"] {
        material_index(&city, m);
    }
    let forest = build("forest");
    let ground = material_index(&forest, "ground");
    let bark = material_index(&forest, "bark");
    assert!(forest.triangles.iter().filter(|t| t.material == ground).all(|t| t.normals.is_some()));
    assert!(forest.triangles.iter().any(|t| t.material == bark && t.normals.is_some()));
}

// ---------------------------------------------------------------------------
// OBJ export

/// What the tiny OBJ parser below reads back.
#[derive(Default)]
struct Obj {
    v: Vec<Vec3>,
    vn: Vec<Vec3>,
    vt: Vec<Vec2>,
    /// `(position, uv, normal)` indices, 0-based, per corner.
    f: Vec<[(usize, Option<usize>, usize); 3]>,
    /// The material name in force for each face.
    usemtl: Vec<Option<String>>,
    mtllib: Option<String>,
}

fn parse_obj(text: &str) -> Obj {
    let mut obj = Obj::default();
    let mut mtl = None;
    let num = |s: &str| -> f32 {
        let x: f32 = s.parse().unwrap_or_else(|_| panic!("bad float {s}"));
        // A reader that parses f64 and rounds gets the same f32.
        let y = s.parse::<f64>().expect("f64") as f32;
        assert_eq!(x.to_bits(), y.to_bits(), "{s}");
        x
    };
    for line in text.lines() {
        let tok: Vec<&str> = line.split_whitespace().collect();
        let Some(&head) = tok.first() else { continue };
        if head.starts_with('#') {
            continue;
        }
        let arity = |n: usize| assert_eq!(tok.len(), n + 1, "wrong arity: {line}");
        match head {
            "v" | "vn" => {
                arity(3);
                let p = Vec3::new(num(tok[1]), num(tok[2]), num(tok[3]));
                if head == "v" {
                    obj.v.push(p)
                } else {
                    obj.vn.push(p)
                }
            }
            "vt" => {
                arity(2);
                obj.vt.push(Vec2::new(num(tok[1]), num(tok[2])));
            }
            "usemtl" => {
                arity(1);
                mtl = Some(tok[1].to_string());
            }
            "mtllib" => {
                arity(1);
                obj.mtllib = Some(tok[1].to_string());
            }
            "f" => {
                arity(3);
                let corner = |c: &str| {
                    let parts: Vec<&str> = c.split('/').collect();
                    assert_eq!(parts.len(), 3, "corner {c}");
                    let idx = |s: &str| s.parse::<usize>().expect("index") - 1;
                    (idx(parts[0]), (!parts[1].is_empty()).then(|| idx(parts[1])), idx(parts[2]))
                };
                obj.f.push([corner(tok[1]), corner(tok[2]), corner(tok[3])]);
                obj.usemtl.push(mtl.clone());
            }
            other => panic!("unexpected record {other}"),
        }
    }
    obj
}

/// Exports `scene`, parses it back and checks that every triangle comes back
/// bit-exactly: positions, normals (its own or the geometric one), UVs and
/// material names.
fn assert_round_trip(scene: &Scene) {
    let mut bytes = Vec::new();
    write_obj(scene, &mut bytes).expect("write to a Vec");
    let text = String::from_utf8(bytes).expect("utf-8");
    assert!(text.starts_with("# "), "comment header");
    let obj = parse_obj(&text);
    let names = obj_material_names(scene);
    assert_eq!(obj.f.len(), scene.triangles.len());
    let distinct: HashSet<[u32; 3]> = scene.triangles.iter().flat_map(|t| t.positions.map(bits3)).collect();
    assert_eq!(obj.v.len(), distinct.len(), "positions deduplicated by bits");
    assert!(obj.mtllib.is_none());
    for ((t, f), m) in scene.triangles.iter().zip(&obj.f).zip(&obj.usemtl) {
        let geometric = (t.positions[1] - t.positions[0]).cross(t.positions[2] - t.positions[0]).normalize();
        for c in 0..3 {
            let (p, uv, n) = f[c];
            assert_eq!(bits3(obj.v[p]), bits3(t.positions[c]));
            let want_n = t.normals.map_or(geometric, |ns| ns[c]);
            assert_eq!(bits3(obj.vn[n]), bits3(want_n));
            match (uv, t.uvs) {
                (Some(i), Some(uvs)) => {
                    // OBJ's v runs bottom-up: the exporter writes 1 - v.
                    let want = [uvs[c].x, 1.0 - uvs[c].y];
                    assert_eq!(obj.vt[i].to_array().map(f32::to_bits), want.map(f32::to_bits))
                }
                (None, None) => {}
                other => panic!("uv mismatch {other:?}"),
            }
        }
        assert_eq!(m.as_deref(), Some(names[t.material as usize].as_str()));
    }
}

#[test]
fn export_round_trips_every_builtin() {
    for &name in NAMES {
        assert_round_trip(&build(name));
    }
}

#[test]
fn export_handles_uvs_odd_material_names_and_mtllib() {
    let v = |x: f32, y: f32, z: f32| Vec3::new(x, y, z);
    let mut t0 = Triangle::new(v(0.1, 0.2, 0.3), v(1.0e-7, 3.0e5, -0.0), v(-1.5, 2.0 / 3.0, 7.25));
    t0.uvs = Some([Vec2::new(0.0, 0.1), Vec2::new(1.0 / 3.0, 1.0), Vec2::new(0.5, 0.5)]);
    let mut t1 = Triangle::new(v(0.1, 0.2, 0.3), v(1.0, 0.0, 0.0), v(0.0, 1.0, f32::MIN_POSITIVE));
    t1.material = 1;
    t1.normals = Some([Vec3::Y, Vec3::X, v(0.6, 0.8, 0.0)]);
    let mut t2 = Triangle::new(v(0.0, 0.0, 0.0), v(1.0, 0.0, 0.0), v(0.0, 1.0, 0.0));
    t2.material = 2;
    let mats = vec![
        Material { name: "two words".into(), ..Default::default() },
        Material { name: "two_words".into(), base_color: [0.1, 0.2, 0.3], ..Default::default() },
        Material { name: String::new(), base_color: [1.0, 0.0, 0.0], ..Default::default() },
    ];
    let scene = Scene::from_triangles("odd", "test", vec![t0, t1, t2], mats).expect("valid scene");
    let names = obj_material_names(&scene);
    assert_eq!(names, ["two_words", "two_words_1", "material_2"]);
    assert_round_trip(&scene);

    let mut obj = Vec::new();
    write_obj_with_mtllib(&scene, &mut obj, Some("odd.mtl")).expect("write");
    let obj = parse_obj(&String::from_utf8(obj).expect("utf-8"));
    assert_eq!(obj.mtllib.as_deref(), Some("odd.mtl"));
    assert_eq!(obj.vt.len(), 3);
    assert_eq!(obj.f[0].map(|c| c.1.is_some()), [true; 3]);
    assert_eq!(obj.f[1].map(|c| c.1.is_some()), [false; 3]);

    let mut mtl = Vec::new();
    write_mtl(&scene, &mut mtl).expect("write");
    let mtl = String::from_utf8(mtl).expect("utf-8");
    let newmtl: Vec<&str> = mtl.lines().filter_map(|l| l.strip_prefix("newmtl ")).collect();
    assert_eq!(newmtl, names);
    let kd: Vec<[f32; 3]> = mtl
        .lines()
        .filter_map(|l| l.strip_prefix("Kd "))
        .map(|l| {
            let x: Vec<f32> = l.split_whitespace().map(|s| s.parse().expect("float")).collect();
            [x[0], x[1], x[2]]
        })
        .collect();
    assert_eq!(kd, scene.materials.iter().map(|m| m.base_color).collect::<Vec<_>>());
}

// ---------------------------------------------------------------------------
// Previews for a person to look at (not run by default):
// `RAYORDER_PREVIEW_DIR=/tmp/prev cargo test -p rayorder-scene --release --test builtins -- --ignored preview`

#[test]
#[ignore = "writes preview PNGs for a person to look at"]
fn preview_images() {
    let Some(dir) = std::env::var_os("RAYORDER_PREVIEW_DIR") else { return };
    let dir = std::path::PathBuf::from(dir);
    std::fs::create_dir_all(&dir).expect("preview dir");
    let (w, h) = (400u32, 300u32);
    for &name in NAMES {
        let start = std::time::Instant::now();
        let scene = build(name);
        let took = start.elapsed();
        let b = scene.bounds();
        eprintln!("{name}: {} triangles, built in {took:?}, bounds {} .. {}", scene.triangles.len(), b.min, b.max);
        let bvh = Bvh::new(&scene.triangles);
        let basis = camera(&scene).basis(w, h).expect("valid camera");
        let radius = 0.1 * scene.bounds().diagonal();
        let mut img = image::RgbImage::new(w, h);
        for y in 0..h {
            for x in 0..w {
                let d = basis.primary_dir(x, y);
                let px = match bvh.hit(basis.eye, d, f32::INFINITY) {
                    None => [40, 50, 70],
                    Some((t, i)) => {
                        let tri = &scene.triangles[i as usize];
                        let p = basis.eye + d * t;
                        let ao = simple_ao(&bvh, tri, p, d, radius, 16);
                        let n = (tri.positions[1] - tri.positions[0])
                            .cross(tri.positions[2] - tri.positions[0])
                            .normalize();
                        let c = Vec3::from(scene.materials[tri.material as usize].base_color);
                        let v = c * n.dot(-d).abs() * ao;
                        v.to_array().map(|c| (c.clamp(0.0, 1.0).powf(1.0 / 2.2) * 255.0).round() as u8)
                    }
                };
                img.put_pixel(x, y, image::Rgb(px));
            }
        }
        img.save(dir.join(format!("{name}.png"))).expect("save preview");
    }
}

#[test]
fn lit_room_has_two_valid_lights_and_textured_materials_with_uvs() {
    let scene = build("lit-room");
    assert_eq!(scene.lights.len(), 2);
    for light in &scene.lights {
        light.validate().unwrap();
    }
    assert_eq!(scene.textured_materials(), 2);
    for t in &scene.textures {
        assert_eq!(t.rgba8.len(), (t.width * t.height * 4) as usize, "{}", t.name);
    }
    for t in &scene.triangles {
        let textured = scene.materials[t.material as usize].base_color_texture.is_some();
        assert_eq!(t.uvs.is_some(), textured, "UVs exactly on the textured faces");
    }
    // The unlit built-ins declare no lights and no textures.
    for name in ["corner", "plane", "box-inside"] {
        let s = build(name);
        assert!(s.lights.is_empty() && s.textured_materials() == 0, "{name}");
    }
}

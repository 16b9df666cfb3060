//! The CPU reference renderer against an independent, brute-force
//! implementation of the render spec written here from the spec's text
//! alone (no BVH, no shared code but the scene), pixel by pixel.
//!
//! The whole contract is checked: the AO term (every order and BVH
//! layout, N = 16, scrambled and not), the default radius derived here from the vertices,
//! and the dot-normal shading (the material's `Kd`, the 0.8 grey default,
//! the background colour of pixels that hit nothing).
//!
//! Tolerance (spec section 5a): the two may differ only at float ties,
//! so at most 0.1% of the compared pixels may differ, each by exactly
//! `1/N`; where the AO agrees, the colour within 1e-5 of the spec's, except
//! at as many pixels again (a primary ray on a shared edge may shade from
//! either triangle).

use glam::Vec3;
use rayorder::core::camera::Camera;
use rayorder::core::settings::{BvhLayout, FrameSettings, Order};
use rayorder::render::Renderer;
use rayorder::scene::Scene;

/// Möller-Trumbore, both faces, `t in (t_min, t_max)` style checks done by the caller.
fn intersect(o: Vec3, d: Vec3, p: [Vec3; 3]) -> Option<(f32, f32, f32)> {
    let e1 = p[1] - p[0];
    let e2 = p[2] - p[0];
    let pv = d.cross(e2);
    let det = e1.dot(pv);
    if det == 0.0 {
        return None;
    }
    let inv = 1.0 / det;
    let tv = o - p[0];
    let u = tv.dot(pv) * inv;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let qv = tv.cross(e1);
    let v = d.dot(qv) * inv;
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    Some((e2.dot(qv) * inv, u, v))
}

fn radical_inverse_f64(base: u32, mut i: u32) -> f32 {
    let mut f = 1.0f64;
    let mut r = 0.0f64;
    while i > 0 {
        f /= base as f64;
        r += f * (i % base) as f64;
        i /= base;
    }
    r as f32
}

fn pcg(v: u32) -> u32 {
    let s = v.wrapping_mul(747796405).wrapping_add(2891336453);
    let w = ((s >> ((s >> 28) + 4)) ^ s).wrapping_mul(277803737);
    (w >> 22) ^ w
}

fn offset(p: Vec3, n: Vec3) -> Vec3 {
    let f = |p: f32, n: f32| {
        let oi = (256.0 * n) as i32;
        let pi = f32::from_bits((p.to_bits() as i32 + if p < 0.0 { -oi } else { oi }) as u32);
        if p.abs() < 1.0 / 32.0 {
            p + n / 65536.0
        } else {
            pi
        }
    };
    Vec3::new(f(p.x, n.x), f(p.y, n.y), f(p.z, n.z))
}

/// The default AO radius: 0.1 of the diagonal of the box around every
/// vertex of the scene (spec section 4).
fn spec_radius(scene: &Scene) -> f32 {
    let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
    for t in &scene.triangles {
        for p in t.positions {
            lo = lo.min(p);
            hi = hi.max(p);
        }
    }
    0.1 * (hi - lo).length()
}

/// The background colour the comparisons render with (not black, so that
/// a background pixel shaded as a hit, or the reverse, shows).
const BACKGROUND: [f32; 3] = [0.2, 0.3, 0.4];

/// AO and shaded colour of pixel (x, y) by the spec, brute force over all
/// triangles.
#[allow(clippy::too_many_arguments)]
fn spec_pixel(
    scene: &Scene,
    cam: &Camera,
    w: u32,
    h: u32,
    n: u32,
    radius: f32,
    scramble: bool,
    x: u32,
    y: u32,
) -> (f32, [f32; 3]) {
    let f = (cam.target - cam.eye).normalize();
    let r = f.cross(cam.up).normalize();
    let u = r.cross(f);
    let t = (cam.vfov_deg.to_radians() / 2.0).tan();
    let a = w as f32 / h as f32;
    let sx = ((x as f32 + 0.5) / w as f32 * 2.0 - 1.0) * t * a;
    let sy = (1.0 - (y as f32 + 0.5) / h as f32 * 2.0) * t;
    let dir = (f + sx * r + sy * u).normalize();
    let mut best: Option<(f32, f32, f32, usize)> = None;
    for (i, tri) in scene.triangles.iter().enumerate() {
        if let Some((tt, bu, bv)) = intersect(cam.eye, dir, tri.positions) {
            if tt > 0.0 && best.is_none_or(|b| tt < b.0) {
                best = Some((tt, bu, bv, i));
            }
        }
    }
    let Some((_, bu, bv, i)) = best else { return (1.0, BACKGROUND) };
    let tri = &scene.triangles[i];
    let [v0, v1, v2] = tri.positions;
    let w0 = 1.0 - bu - bv;
    let p = w0 * v0 + bu * v1 + bv * v2;
    let mut ng = (v1 - v0).cross(v2 - v0).normalize();
    if ng.dot(dir) > 0.0 {
        ng = -ng;
    }
    let mut ns = match tri.normals {
        Some([n0, n1, n2]) => {
            let b = w0 * n0 + bu * n1 + bv * n2;
            if b.length() > 0.0 {
                b.normalize()
            } else {
                ng
            }
        }
        None => ng,
    };
    if ns.dot(ng) < 0.0 {
        ns = -ns;
    }
    // Dot-normal shading (spec section 5): albedo = the material's Kd, or
    // 0.8 grey without one; times max(0, ns . -dir) and the AO term.
    let albedo = scene.materials.get(tri.material as usize).map_or([0.8; 3], |m| m.base_color);
    let cos_view = ns.dot(-dir).max(0.0);
    let shaded = |ao: f32| (ao, albedo.map(|a| a * cos_view * ao));
    if n == 0 {
        return shaded(1.0);
    }
    let sign = if ns.z.is_sign_negative() { -1.0 } else { 1.0 };
    let ca = -1.0 / (sign + ns.z);
    let cb = ns.x * ns.y * ca;
    let b1 = Vec3::new(1.0 + sign * ns.x * ns.x * ca, sign * cb, -sign * ns.x);
    let b2 = Vec3::new(cb, sign + ns.y * ns.y * ca, -ns.y);
    let origin = offset(p, ng);
    let pix = y * w + x;
    let mut unoccluded = 0;
    for k in 0..n {
        let mut h2 = radical_inverse_f64(2, k);
        let mut h3 = radical_inverse_f64(3, k);
        if scramble {
            let s0 = pcg(pix) as f32 / 4294967296.0;
            let s1 = pcg(pcg(pix)) as f32 / 4294967296.0;
            h2 = (h2 + s0) - (h2 + s0).floor();
            h3 = (h3 + s1) - (h3 + s1).floor();
        }
        let rr = h2.sqrt();
        let phi = 2.0 * std::f32::consts::PI * h3;
        let l = Vec3::new(rr * phi.cos(), rr * phi.sin(), (1.0 - h2).max(0.0).sqrt());
        let d = l.x * b1 + l.y * b2 + l.z * ns;
        if d.dot(ng) <= 0.0 {
            continue;
        }
        let hit = scene
            .triangles
            .iter()
            .any(|t| intersect(origin, d, t.positions).is_some_and(|(tt, _, _)| tt > 0.0 && tt <= radius));
        if !hit {
            unoccluded += 1;
        }
    }
    shaded(unoccluded as f32 / n as f32)
}

/// Compares the renderer with the brute-force spec on every `stride`-th pixel.
fn compare(name: &str, w: u32, h: u32, n: u32, scramble: bool, stride: usize) {
    let scene = rayorder::scene::builtin::build(name).expect("built-in scene");
    let camera = scene.camera_or_framed();
    compare_scene(name, &scene, camera, w, h, n, scramble, stride);
}

/// Renders `scene` in every order with every BVH layout and compares each
/// frame with the spec on every `stride`-th pixel (the spec's pixels
/// computed once).
#[allow(clippy::too_many_arguments)]
fn compare_scene(name: &str, scene: &Scene, camera: Camera, w: u32, h: u32, n: u32, scramble: bool, stride: usize) {
    let scene = scene.clone();
    let radius = spec_radius(&scene);
    let pixels: Vec<usize> = (0..(w * h) as usize).step_by(stride).collect();
    let expected: Vec<(f32, [f32; 3])> = pixels
        .iter()
        .map(|&p| spec_pixel(&scene, &camera, w, h, n, radius, scramble, p as u32 % w, p as u32 / w))
        .collect();
    let renderer = Renderer::new(&scene).expect("renderer");
    for (order, bvh) in Order::ALL.into_iter().flat_map(|o| BvhLayout::ALL.map(|l| (o, l))) {
        let settings = FrameSettings {
            width: w,
            height: h,
            spp: n,
            scramble,
            order,
            bvh,
            background: BACKGROUND,
            ..Default::default()
        };
        let frame = renderer.render(&camera, &settings).expect("frame");
        let what = format!("{name} {order} {bvh} N={n} scramble={scramble}");
        assert_eq!(frame.report.bvh, bvh.name(), "{what}");
        assert_eq!(frame.report.radius, radius, "{what}: the default radius");
        let (mut differing, mut shade_differing) = (0usize, 0usize);
        for (&p, &(ao, rgb)) in pixels.iter().zip(&expected) {
            let (x, y) = (p as u32 % w, p as u32 / w);
            let got = frame.ao[p];
            if got != ao {
                differing += 1;
                let diff = (got - ao).abs();
                assert!((diff - 1.0 / n as f32).abs() < 1e-6, "{what}: pixel ({x},{y}) AO {got} vs spec {ao}");
            } else if (0..3).any(|c| (frame.rgb[p][c] - rgb[c]).abs() > 1e-5) {
                shade_differing += 1;
            }
        }
        let compared = pixels.len();
        assert!(differing * 1000 <= compared, "{what}: {differing} of {compared} pixels' AO differ (over 0.1%)");
        assert!(
            shade_differing * 1000 <= compared.max(1000),
            "{what}: {shade_differing} of {compared} pixels' colours differ from the spec"
        );
    }
}

#[test]
fn corner_matches_the_spec() {
    compare("corner", 64, 48, 16, false, 1);
    compare("corner", 64, 48, 16, true, 1);
}

#[test]
fn box_inside_matches_the_spec() {
    compare("box-inside", 48, 36, 16, true, 1);
    compare("box-inside", 48, 36, 16, false, 1);
}

#[test]
fn plane_matches_the_spec() {
    compare("plane", 48, 36, 16, false, 1);
    compare("plane", 48, 36, 16, true, 1);
}

#[test]
fn city_matches_the_spec_on_sampled_pixels() {
    compare("city", 64, 48, 16, true, 13);
    compare("city", 64, 48, 16, false, 17);
}

#[test]
fn forest_matches_the_spec_on_sampled_pixels() {
    compare("forest", 48, 48, 16, true, 19);
    compare("forest", 48, 48, 16, false, 23);
}

#[test]
fn armadillo_matches_the_spec_on_sampled_pixels() {
    compare("armadillo", 48, 48, 16, false, 29);
    compare("armadillo", 48, 48, 16, true, 31);
}

/// Real scenes from an optional local scene folder, when it is there (never
/// in CI's tree): `cargo test --release --test independent_spec -- --ignored`.
#[test]
#[ignore]
fn real_scenes_match_the_spec_on_sampled_pixels() {
    use glam::Vec3;
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/scenes");
    if !root.exists() {
        eprintln!("no local scene folder: skipped");
        return;
    }
    let v = |x: f32, y: f32, z: f32| Vec3::new(x, y, z);
    let cases = [
        ("sibenik/sibenik.obj", v(-17.0, -11.0, 0.0), v(0.0, -8.0, 0.0), 60.0),
        ("armadillo-70k/Armadillo.ply", v(100.8, 48.5, 296.6), v(-2.25, -10.38, 2.2), 40.0),
        ("duck/Duck.glb", v(3.03, 1.88, 1.70), v(0.134, 0.870, -0.037), 40.0),
        ("the-city/the_city.obj", v(5.0, 6.5, 5.0), v(-3.0, 0.8, -6.0), 50.0),
    ];
    for (file, eye, target, vfov_deg) in cases {
        let scene = rayorder::scene::load_scene(&root.join(file)).expect("scene loads");
        let camera = Camera { eye, target, up: Vec3::Y, vfov_deg };
        compare_scene(file, &scene, camera, 64, 48, 4, true, 7);
    }
}

//! The `rayorder` binary's main paths, each run to success and checked in
//! what it wrote: a GPU render with all three outputs read back, scene
//! files of every format the test writes itself, `compare-ao` on every
//! kind of input, the camera flags, and the exit statuses (0 success, 1 an
//! error the run found, 2 a command line clap refused).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn rayorder() -> Command {
    Command::new(env!("CARGO_BIN_EXE_rayorder"))
}

fn run(args: &[&str]) -> Output {
    rayorder().args(args).output().unwrap()
}

fn ok(out: &Output) -> String {
    assert!(out.status.success(), "exit {:?}: {}", out.status.code(), String::from_utf8_lossy(&out.stderr));
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn path(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn report(p: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(p).unwrap()).unwrap()
}

/// Renders `scene` at 32 x 24 x `spp` into `dir`, returning the AO EXR's and
/// the report's paths.
fn render(dir: &Path, scene: &str, tag: &str, extra: &[&str]) -> (PathBuf, PathBuf) {
    let (ao, json) = (dir.join(format!("{tag}.exr")), dir.join(format!("{tag}.json")));
    let mut args = vec!["render", "--scene", scene, "--width", "32", "--height", "24", "--spp", "2"];
    args.extend(["--out-ao", path(&ao), "--report", path(&json)]);
    args.extend(extra);
    ok(&run(&args));
    (ao, json)
}

#[test]
fn a_gpu_render_writes_all_three_outputs() {
    // Fails without an adapter unless RAYORDER_SKIP_GPU=1 (README).
    if rayorder_gpu::context::test_context().is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let (ao, png, json) = (dir.path().join("ao.exr"), dir.path().join("img.png"), dir.path().join("r.json"));
    let out = run(&[
        "render",
        "--scene",
        "builtin:city",
        "--width",
        "40",
        "--height",
        "30",
        "--spp",
        "4",
        "--order",
        "hash32",
        "--backend",
        "gpu",
        "--out-ao",
        path(&ao),
        "--out-png",
        path(&png),
        "--report",
        path(&json),
    ]);
    ok(&out);
    let (w, h, values) = rayorder_render::output::read_exr_y(&ao).unwrap();
    assert_eq!((w, h, values.len()), (40, 30, 1200));
    // AO is a count over N = 4: every value a multiple of 1/4 in [0, 1].
    assert!(values.iter().all(|v| (0.0..=1.0).contains(v) && (v * 4.0).fract() == 0.0));
    let img = image::open(&png).unwrap().to_rgb8();
    assert_eq!(img.dimensions(), (40, 30));
    let r = report(&json);
    assert_eq!(r["backend"], "gpu");
    assert!(r["adapter"]["name"].as_str().is_some_and(|n| !n.is_empty()));
    assert_eq!(r["width"], 40);
    let mean = values.iter().map(|&v| v as f64).sum::<f64>() / values.len() as f64;
    assert!((r["ao_mean"].as_f64().unwrap() - mean).abs() < 1e-9, "the report's mean is the EXR's");
}

fn base64(data: &[u8]) -> String {
    const T: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::new();
    for c in data.chunks(3) {
        let n = (c[0] as u32) << 16 | (*c.get(1).unwrap_or(&0) as u32) << 8 | *c.get(2).unwrap_or(&0) as u32;
        for i in 0..4 {
            out.push(if i <= c.len() { T[(n >> (18 - 6 * i) & 63) as usize] as char } else { '=' });
        }
    }
    out
}

/// One quad (two triangles) facing +z at z = 0, written as OBJ, ASCII PLY
/// and glTF: each renders through the CLI with its two triangles.
#[test]
fn obj_ply_and_gltf_files_render_through_the_cli() {
    let dir = tempfile::tempdir().unwrap();
    let obj = dir.path().join("quad.obj");
    std::fs::write(&obj, "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3\nf 1 3 4\n").unwrap();
    let ply = dir.path().join("quad.ply");
    std::fs::write(
        &ply,
        "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n\
         element face 2\nproperty list uchar int vertex_indices\nend_header\n\
         0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n3 0 2 3\n",
    )
    .unwrap();
    let mut bin = Vec::new();
    for p in [[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]] {
        for c in p {
            bin.extend(c.to_le_bytes());
        }
    }
    for i in [0u16, 1, 2, 0, 2, 3] {
        bin.extend(i.to_le_bytes());
    }
    let gltf = dir.path().join("quad.gltf");
    std::fs::write(
        &gltf,
        format!(
            r#"{{"asset": {{"version": "2.0"}}, "scene": 0, "scenes": [{{"nodes": [0]}}], "nodes": [{{"mesh": 0}}],
  "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0}}, "indices": 1}}]}}],
  "buffers": [{{"byteLength": {len}, "uri": "data:application/octet-stream;base64,{data}"}}],
  "bufferViews": [{{"buffer": 0, "byteOffset": 0, "byteLength": 48}}, {{"buffer": 0, "byteOffset": 48, "byteLength": 12}}],
  "accessors": [{{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [0,0,0], "max": [1,1,0]}},
                {{"bufferView": 1, "componentType": 5123, "count": 6, "type": "SCALAR"}}]}}"#,
            len = bin.len(),
            data = base64(&bin)
        ),
    )
    .unwrap();
    let camera = ["--eye", "0.5,0.5,2", "--target", "0.5,0.5,0", "--backend", "cpu"];
    let mut checksums = Vec::new();
    for (file, tag) in [(&obj, "obj"), (&ply, "ply"), (&gltf, "gltf")] {
        let (_, json) = render(dir.path(), path(file), tag, &camera);
        let r = report(&json);
        assert_eq!(r["triangles"], 2, "{tag}");
        assert!(r["hit_pixels"].as_u64().unwrap() > 0, "{tag}: the quad is in view");
        // An open quad: nothing occludes its AO rays.
        assert_eq!(r["ao_mean"], 1.0, "{tag}");
        checksums.push(r["ao_checksum"].clone());
    }
    assert!(checksums.windows(2).all(|w| w[0] == w[1]), "the same quad in three formats: {checksums:?}");
}

#[test]
fn compare_ao_on_identical_differing_resized_and_unreadable_images() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (a, _) = render(d, "builtin:city", "a", &["--backend", "cpu"]);
    let (b, _) = render(d, "builtin:city", "b", &["--backend", "cpu", "--order", "csd32"]);
    let (scrambled, _) = render(d, "builtin:city", "s", &["--backend", "cpu", "--scramble"]);
    let wide = d.join("w.exr");
    ok(&run(&["render", "--scene", "builtin:city", "--width", "33", "--height", "24", "--spp", "2"]
        .into_iter()
        .chain(["--backend", "cpu", "--out-ao", path(&wide)])
        .collect::<Vec<_>>()));

    // The same frame in two orders: identical AO.
    let same = ok(&run(&["compare-ao", path(&a), path(&b), "--spp", "2"]));
    assert!(same.starts_with("0 of 768 pixels differ"), "{same}");
    // Scrambled samples: other AO, more than float ties, exit 1.
    let out = run(&["compare-ao", path(&a), path(&scrambled), "--spp", "2"]);
    assert_eq!(out.status.code(), Some(1), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stderr).contains("differ by more than float ties"));
    // Different sizes: refused with both sizes named.
    let out = run(&["compare-ao", path(&a), path(&wide), "--spp", "2"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("sizes differ: 32x24 against 33x24"));
    // Unreadable: a missing file and a file that is not an EXR.
    let junk = d.join("junk.exr");
    std::fs::write(&junk, b"not an exr").unwrap();
    for bad in [d.join("missing.exr"), junk] {
        let out = run(&["compare-ao", path(&a), path(&bad), "--spp", "2"]);
        assert_eq!(out.status.code(), Some(1), "{bad:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.starts_with("error:") && !err.contains("panicked"), "{err}");
    }
}

#[test]
fn camera_flags_set_the_camera_the_report_gives() {
    let dir = tempfile::tempdir().unwrap();
    let flags = ["--backend", "cpu", "--eye", "1,2,3", "--target", "0,0.5,0", "--up", "0,0,1", "--vfov", "50"];
    let (_, json) = render(dir.path(), "builtin:corner", "cam", &flags);
    let cam = &report(&json)["camera"];
    let v = |key: &str| -> Vec<f64> { cam[key].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect() };
    assert_eq!(v("eye"), [1.0, 2.0, 3.0]);
    assert_eq!(v("target"), [0.0, 0.5, 0.0]);
    assert_eq!(v("up"), [0.0, 0.0, 1.0]);
    assert_eq!(cam["vfov_deg"], 50.0);
    // One flag alone overrides one component of the scene's camera.
    let (_, json) = render(dir.path(), "builtin:corner", "vfov", &["--backend", "cpu", "--vfov", "20"]);
    assert_eq!(report(&json)["camera"]["vfov_deg"], 20.0);
}

#[test]
fn exit_statuses_say_who_refused_the_run() {
    // 2: clap refuses the command line before anything runs.
    for args in [&["render", "--scene"][..], &["render", "--scene", "builtin:corner", "--order", "fastest"], &["nope"]]
    {
        let out = run(args);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
    }
    // 1: the run itself finds the error, and says so.
    for args in [
        &["render", "--scene", "/no/such/scene.obj", "--backend", "cpu"][..],
        &["render", "--scene", "builtin:nope", "--backend", "cpu"],
        &["render", "--scene", "builtin:corner", "--backend", "cpu", "--width", "0"],
        &["render", "--scene", "builtin:corner", "--backend", "cpu", "--eye", "0,0,0", "--target", "0,0,0"],
    ] {
        let out = run(args);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
        assert!(String::from_utf8_lossy(&out.stderr).starts_with("error:"), "{args:?}");
    }
    // 0: success.
    assert_eq!(run(&["scenes"]).status.code(), Some(0));
}

/// An OBJ whose material library lies outside its folder renders with the
/// default material, a warning on stderr and in the report; with
/// `--allow-outside-paths` the library is read.
#[test]
fn outside_material_libraries_warn_unless_allowed() {
    let root = tempfile::tempdir().unwrap();
    let (scene_dir, outside) = (root.path().join("scene"), root.path().join("outside"));
    std::fs::create_dir_all(&scene_dir).unwrap();
    std::fs::create_dir_all(&outside).unwrap();
    std::fs::write(outside.join("lib.mtl"), "newmtl red\nKd 1 0 0\n").unwrap();
    let obj = scene_dir.join("quad.obj");
    std::fs::write(&obj, "mtllib ../outside/lib.mtl\nusemtl red\nv 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 3\n").unwrap();
    let json = root.path().join("r.json");
    let base = ["render", "--scene", path(&obj), "--width", "8", "--height", "8", "--spp", "1", "--backend", "cpu"];
    let out = rayorder().args(base).arg("--report").arg(&json).output().unwrap();
    ok(&out);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("warning:") && stderr.contains("outside the scene's folder"), "{stderr}");
    let warnings = report(&json)["warnings"].as_array().unwrap().clone();
    assert!(warnings.iter().any(|w| w.as_str().unwrap().contains("lib.mtl")), "{warnings:?}");
    let out = rayorder().args(base).args(["--allow-outside-paths", "--report"]).arg(&json).output().unwrap();
    ok(&out);
    assert!(report(&json)["warnings"].as_array().unwrap().is_empty());
}

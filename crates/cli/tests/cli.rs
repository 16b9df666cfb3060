//! The `rayorder` binary end to end: outputs, report keys, errors.

use std::path::Path;
use std::process::Command;

fn rayorder() -> Command {
    Command::new(env!("CARGO_BIN_EXE_rayorder"))
}

#[test]
fn render_writes_exr_png_and_a_report_with_every_key() {
    let dir = tempfile::tempdir().unwrap();
    let (ao, png, report) = (dir.path().join("ao.exr"), dir.path().join("img.png"), dir.path().join("r.json"));
    let out = rayorder()
        .args(["render", "--scene", "builtin:corner", "--width", "40", "--height", "30", "--spp", "4"])
        .args(["--order", "csd32", "--sort", "bitonic", "--scramble", "--backend", "cpu"])
        .arg("--out-ao")
        .arg(&ao)
        .arg("--out-png")
        .arg(&png)
        .arg("--report")
        .arg(&report)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stderr).contains("AO Mrays/s"));

    let (w, h, values) = rayorder_render::output::read_exr_y(&ao).unwrap();
    assert_eq!((w, h, values.len()), (40, 30, 1200));
    assert!(values.iter().all(|v| (0.0..=1.0).contains(v)));
    let bytes = std::fs::read(&png).unwrap();
    assert_eq!(&bytes[1..4], b"PNG");

    let json: serde_json::Value = serde_json::from_slice(&std::fs::read(&report).unwrap()).unwrap();
    for key in [
        "scene",
        "triangles",
        "dropped_triangles",
        "width",
        "height",
        "spp",
        "radius",
        "order",
        "sort",
        "intersector",
        "backend",
        "primary_rays",
        "ao_rays",
        "hit_pixels",
        "passes",
        "skipped_passes",
        "reorder_ms",
        "trace_ms",
        "total_ms",
        "ao_mean",
        "ao_checksum",
        "bvh",
        "bvh_nodes",
        "bvh_bytes",
        "bvh_build_ms",
    ] {
        assert!(json.get(key).is_some(), "report lacks `{key}`");
    }
    assert_eq!(json["order"], "csd32");
    assert_eq!(json["bvh"], "cwbvh", "the default layout");
    assert_eq!(json["sort"], "bitonic");
    assert_eq!(json["backend"], "cpu");
    assert_eq!(json["intersector"], "watertight");
    assert_eq!(json["primary_rays"], 1200);
    for pass in json["passes"].as_array().unwrap() {
        assert!(pass["name"].is_string() && pass["ms"].is_number() && pass["items"].is_number());
    }
    for skipped in json["skipped_passes"].as_array().unwrap() {
        assert!(skipped["name"].is_string() && skipped["reason"].is_string());
    }
    // The EXR's values are the report's: same checksum.
    assert_eq!(json["ao_checksum"], rayorder_core::report::ao_checksum(&values));
}

#[test]
fn scenes_lists_every_builtin_and_exports_obj() {
    let out = rayorder().arg("scenes").output().unwrap();
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    for name in rayorder_scene::builtin::NAMES {
        assert!(text.contains(name), "`{name}` missing from:\n{text}");
    }
    let dir = tempfile::tempdir().unwrap();
    let obj = dir.path().join("corner.obj");
    let out = rayorder().args(["scenes", "--export", "corner"]).arg(&obj).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let scene = rayorder_scene::load_scene(&obj).unwrap();
    assert_eq!(scene.triangles.len(), rayorder_scene::builtin::build("corner").unwrap().triangles.len());
}

fn fails_with(args: &[&str], needle: &str) {
    let out = rayorder().args(args).output().unwrap();
    assert!(!out.status.success(), "{args:?} should fail");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains(needle), "{args:?}: expected `{needle}` in:\n{err}");
}

#[test]
fn bad_input_is_an_error_with_a_message_not_a_panic() {
    fails_with(&["render", "--scene", "builtin:nope"], "unknown built-in");
    fails_with(&["render", "--scene", "/no/such/file.obj"], "cannot read");
    fails_with(&["render", "--scene", "x.txt"], "unknown scene format");
    fails_with(&["render", "--scene", "builtin:corner", "--width", "0"], "image size");
    fails_with(&["render", "--scene", "builtin:corner", "--eye", "1,2"], "x,y,z");
    fails_with(&["render", "--scene", "builtin:corner", "--eye", "1,nan,2"], "not finite");
    fails_with(&["render", "--scene", "builtin:corner", "--order", "zigzag"], "unknown order");
    fails_with(&["render", "--scene", "builtin:corner", "--radius", "-1"], "radius");
    fails_with(&["render", "--scene", "builtin:corner", "--vfov", "190"], "field of view");
    fails_with(&["render", "--scene", "builtin:corner", "--eye", "1,1,1", "--target", "1,1,1"], "coincide");
    for args in [["render", "--help"], ["scenes", "--help"]] {
        assert!(rayorder().args(args).output().unwrap().status.success());
    }
}

#[test]
fn a_failed_write_leaves_no_file_behind() {
    let dir = tempfile::tempdir().unwrap();
    let target = dir.path().join("missing-dir").join("img.png");
    let out = rayorder()
        .args(["render", "--scene", "builtin:plane", "--width", "8", "--height", "8", "--spp", "1", "--out-png"])
        .arg(&target)
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(!target.exists());
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0, "no temporary file may remain");
    let _ = Path::new(&target);
}

#[test]
fn plan_prints_the_passes_without_rendering() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("never.png");
    let out = rayorder()
        .args(["render", "--scene", "builtin:corner", "--plan", "--spp", "0", "--light", "point:1,1,1:5"])
        .arg("--out-png")
        .arg(&png)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("1 lights"), "{text}");
    let line = |name: &str| text.lines().find(|l| l.split_whitespace().nth(1) == Some(name)).unwrap_or("").to_string();
    assert!(line("shadow_rays").starts_with("run"), "{text}");
    assert!(line("any_hit").starts_with("skip") && line("any_hit").contains("N = 0"), "{text}");
    assert!(line("texture_fetch").starts_with("skip"), "{text}");
    assert!(!png.exists(), "--plan must not render");
}

#[test]
fn lit_textured_render_reports_its_plan_and_counts() {
    let dir = tempfile::tempdir().unwrap();
    let report = dir.path().join("r.json");
    let out = rayorder()
        .args(["render", "--scene", "builtin:lit-room", "--width", "40", "--height", "30", "--spp", "2"])
        .args(["--backend", "cpu", "--textures", "--light", "directional:0,-1,0:2:1,0.9,0.8"])
        .arg("--report")
        .arg(&report)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let json: serde_json::Value = serde_json::from_slice(&std::fs::read(&report).unwrap()).unwrap();
    // The scene's two lights and the one from the command line.
    assert_eq!(json["lights"], 3);
    let hits = json["hit_pixels"].as_u64().unwrap();
    assert_eq!(json["shadow_rays"].as_u64().unwrap(), 3 * hits);
    assert!(json["texel_fetches"].as_u64().unwrap() > 0);
    let plan = json["plan"].as_array().unwrap();
    let skipped = json["skipped_passes"].as_array().unwrap();
    assert_eq!(plan.iter().filter(|p| p["run"] == false).count(), skipped.len());
    for p in json["passes"].as_array().unwrap() {
        assert!(plan.iter().any(|q| q["name"] == p["name"] && q["run"] == true), "{p}");
    }
}

/// `--plan` prints exactly the passes the frame then executes, in order
/// (issue 10): on both backends, for a lit, textured scene in a dynamic
/// order and for the default frame.
#[test]
fn plan_prints_exactly_the_passes_the_render_executes() {
    let dir = tempfile::tempdir().unwrap();
    let cases: [&[&str]; 2] = [
        &["--scene", "builtin:lit-room", "--textures", "--order", "csd32", "--sort", "bitonic"],
        &["--scene", "builtin:corner", "--order", "static-3d"],
    ];
    let backends: &[&str] = if has_gpu() { &["cpu", "gpu"] } else { &["cpu"] };
    for case in cases {
        for &backend in backends {
            let common = ["--width", "24", "--height", "16", "--spp", "2", "--backend", backend];
            let plan = rayorder().arg("render").args(case).args(common).arg("--plan").output().unwrap();
            assert!(plan.status.success(), "{}", String::from_utf8_lossy(&plan.stderr));
            let text = String::from_utf8_lossy(&plan.stdout).to_string();
            let printed: Vec<String> = text
                .lines()
                .filter(|l| l.starts_with("run "))
                .map(|l| l.split_whitespace().nth(1).unwrap().to_string())
                .collect();
            let report = dir.path().join(format!("{backend}.json"));
            let out = rayorder().arg("render").args(case).args(common).arg("--report").arg(&report).output().unwrap();
            assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
            let json: serde_json::Value = serde_json::from_slice(&std::fs::read(&report).unwrap()).unwrap();
            let executed: Vec<String> =
                json["passes"].as_array().unwrap().iter().map(|p| p["name"].as_str().unwrap().to_string()).collect();
            assert_eq!(printed, executed, "{case:?} {backend}: --plan printed\n{text}");
        }
    }
}

/// `--bvh` picks the layout both trace passes traverse: the report and
/// `--plan` name it, with its nodes and bytes, and both layouts give the
/// same image on both backends; an unknown layout is a command-line error.
#[test]
fn bvh_flag_picks_the_layout_and_both_give_the_same_image() {
    let dir = tempfile::tempdir().unwrap();
    let backends: &[&str] = if has_gpu() { &["cpu", "gpu"] } else { &["cpu"] };
    let common = ["render", "--scene", "builtin:forest", "--width", "32", "--height", "24", "--spp", "4"];
    for &backend in backends {
        let (mut nodes, mut checksums) = (Vec::new(), Vec::new());
        for bvh in ["cwbvh", "bvh2"] {
            let report = dir.path().join(format!("{backend}-{bvh}.json"));
            let out = rayorder()
                .args(common)
                .args(["--backend", backend, "--bvh", bvh, "--order", "hash32", "--report"])
                .arg(&report)
                .output()
                .unwrap();
            assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
            assert!(String::from_utf8_lossy(&out.stderr).contains(&format!("bvh {bvh}: ")), "{backend} {bvh}");
            let json: serde_json::Value = serde_json::from_slice(&std::fs::read(&report).unwrap()).unwrap();
            assert_eq!(json["bvh"], bvh, "{backend}");
            let (n, bytes) = (json["bvh_nodes"].as_u64().unwrap(), json["bvh_bytes"].as_u64().unwrap());
            let node_size = if bvh == "cwbvh" { 80 } else { 64 };
            let triangles = json["triangles"].as_u64().unwrap();
            assert_eq!(bytes, n * node_size + triangles * 48, "{backend} {bvh}: nodes + triangles");
            assert!(json["bvh_build_ms"].as_f64().unwrap() > 0.0);
            nodes.push(n);
            checksums.push(json["ao_checksum"].as_str().unwrap().to_string());
        }
        assert!(nodes[0] < nodes[1], "{backend}: eight-wide nodes are fewer: {nodes:?}");
        assert_eq!(checksums[0], checksums[1], "{backend}: the layouts gave different images");
        let plan = rayorder().args(common).args(["--backend", backend, "--bvh", "bvh2", "--plan"]).output().unwrap();
        let text = String::from_utf8_lossy(&plan.stdout);
        assert!(text.lines().next().is_some_and(|l| l.contains("bvh bvh2")), "{text}");
        let any_hit = text.lines().find(|l| l.split_whitespace().nth(1) == Some("any_hit")).unwrap_or("");
        assert!(any_hit.starts_with("run") && any_hit.contains("bvh2 BVH"), "{text}");
    }
    let out = rayorder().args(["render", "--scene", "builtin:corner", "--plan", "--bvh", "bvh4"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("cwbvh, bvh2"), "{}", String::from_utf8_lossy(&out.stderr));
}

#[test]
fn malformed_lights_are_refused() {
    for bad in [
        "sun:0,-1,0",
        "directional:0,0,0",
        "directional:0,-1",
        "point:1,1,1:-2",
        "point:1,1,1:1:1,1",
        "point:nan,1,1",
        "spot:0,1,0:0,-1,0:1:1,1,1:50,40",
        "directional:0,-1,0:1:1,1,1:9",
    ] {
        let out = rayorder().args(["render", "--scene", "builtin:corner", "--plan", "--light", bad]).output().unwrap();
        assert!(!out.status.success(), "`{bad}` accepted");
        assert!(!String::from_utf8_lossy(&out.stderr).contains("panicked"), "`{bad}` panicked");
    }
}

/// Whether a GPU adapter exists (the GPU cases skip without one only with `RAYORDER_SKIP_GPU=1`).
fn has_gpu() -> bool {
    rayorder_gpu::context::test_context().is_some()
}

#[test]
fn intersector_flag_is_reported_and_checked() {
    let dir = tempfile::tempdir().unwrap();
    let report = dir.path().join("r.json");
    let out = rayorder()
        .args(["render", "--scene", "builtin:corner", "--width", "16", "--height", "12", "--spp", "2"])
        .args(["--backend", "cpu", "--intersector", "mt", "--report"])
        .arg(&report)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let json: serde_json::Value = serde_json::from_slice(&std::fs::read(&report).unwrap()).unwrap();
    assert_eq!(json["intersector"], "mt");
    let out = rayorder().args(["render", "--backend", "cpu", "--intersector", "fast"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2), "a bad value is a command-line error");
    assert!(String::from_utf8_lossy(&out.stderr).contains("watertight, mt"));
}

#[test]
fn limits_webgpu_renders_the_same_frame_under_webgpu_default_limits() {
    if !has_gpu() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let common = ["render", "--scene", "builtin:lit-room", "--width", "48", "--height", "36", "--spp", "4"];
    let mut checksums = Vec::new();
    for limits in ["adapter", "webgpu"] {
        let report = dir.path().join(format!("{limits}.json"));
        let out = rayorder()
            .args(common)
            .args(["--order", "hash32", "--textures", "--limits", limits, "--report"])
            .arg(&report)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success(), "{limits}: {stderr}");
        if limits == "webgpu" {
            assert!(stderr.contains("limits: 8 storage buffers per stage, 16 KiB of work-group memory"), "{stderr}");
        }
        let json: serde_json::Value = serde_json::from_slice(&std::fs::read(&report).unwrap()).unwrap();
        assert!(json["texel_fetches"].as_u64().unwrap() > 0, "{limits}: texture_fetch ran");
        checksums.push(json["ao_checksum"].as_str().unwrap().to_string());
    }
    assert_eq!(checksums[0], checksums[1]);
    let out = rayorder().args(common).args(["--limits", "browser", "--plan"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2), "a bad value is a command-line error");
}

#[test]
fn a_lost_device_exits_3_and_writes_nothing() {
    if !has_gpu() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let (png, report) = (dir.path().join("img.png"), dir.path().join("r.json"));
    let out = rayorder()
        .env("RAYORDER_FAULT", "device-lost")
        .args(["render", "--scene", "builtin:corner", "--width", "16", "--height", "12", "--spp", "2", "--out-png"])
        .arg(&png)
        .arg("--report")
        .arg(&report)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(3), "{stderr}");
    assert!(stderr.contains("device was lost"), "{stderr}");
    assert!(!png.exists() && !report.exists(), "no output after a device fault");
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0, "no temporary file left either");
}

#[test]
fn a_frame_larger_than_the_device_memory_is_tiled_to_fit_it() {
    if !has_gpu() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let report = dir.path().join("r.json");
    let out = rayorder()
        .env("RAYORDER_GPU_MEMORY_MB", "4")
        .args(["render", "--scene", "builtin:corner", "--width", "512", "--height", "512", "--spp", "1", "--report"])
        .arg(&report)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    let json: serde_json::Value = serde_json::from_slice(&std::fs::read(&report).unwrap()).unwrap();
    let tiling = &json["tiling"];
    assert!(tiling["tiles"].as_u64().unwrap() > 1, "{tiling}");
    assert!(tiling["peak_frame_bytes"].as_u64().unwrap() <= 4 << 20, "{tiling}");
    assert!(tiling["reason"].as_str().unwrap().contains("device memory"), "{tiling}");
    assert_eq!(json["sort_scope"], "tile");
}

#[test]
fn bad_tile_settings_are_refused_before_any_work() {
    let frame = ["render", "--scene", "builtin:corner", "--width", "32", "--height", "24", "--backend", "cpu"];
    let with = |extra: &[&'static str]| -> Vec<&'static str> { frame.iter().chain(extra).copied().collect() };
    fails_with(&with(&["--tile", "0x4"]), "zero side");
    fails_with(&with(&["--tile", "-3x4"]), "negative");
    fails_with(&with(&["--tile", "8"]), "WxH");
    fails_with(&with(&["--tile-rect", "30,0,5,5"]), "inside the 32x24 frame");
    fails_with(&with(&["--tile-rect", "0,0,0,5"]), "empty");
    fails_with(&with(&["--memory-budget", "0"]), "0 bytes");
    fails_with(&with(&["--memory-budget", "1K"]), "below the smallest tile");
    fails_with(&with(&["--tile", "32x24", "--memory-budget", "4K"]), "does not fit");
}

/// Renders `args` (a small frame) and returns its report.
fn render_report(args: &[&str], out_ao: &Path) -> serde_json::Value {
    let report = out_ao.with_extension("json");
    let out = rayorder().args(args).arg("--out-ao").arg(out_ao).arg("--report").arg(&report).output().unwrap();
    assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&std::fs::read(&report).unwrap()).unwrap()
}

#[test]
fn tile_rect_renders_merged_equal_the_whole_frame() {
    let dir = tempfile::tempdir().unwrap();
    let backend = if has_gpu() { "gpu" } else { "cpu" };
    let frame = [
        "render",
        "--scene",
        "builtin:lit-room",
        "--width",
        "30",
        "--height",
        "20",
        "--spp",
        "4",
        "--scramble",
        "--order",
        "hash32",
        "--textures",
        "--backend",
        backend,
    ];
    let whole_path = dir.path().join("whole.exr");
    let whole = render_report(&frame, &whole_path);
    let rects = ["0,0,13,20", "13,0,17,7", "13,7,17,13"];
    let mut tiles = Vec::new();
    for (i, rect) in rects.iter().enumerate() {
        let path = dir.path().join(format!("tile{i}.exr"));
        let args: Vec<&str> = frame.iter().copied().chain(["--tile-rect", rect, "--tile", "5x4"]).collect();
        let r = render_report(&args, &path);
        assert_eq!(r["sort_scope"], "tile");
        let tile = rayorder_render::output::read_exr_y_tile(&path).unwrap();
        assert_eq!(tile.frame, (30, 20));
        tiles.push(path);
    }
    let merged = dir.path().join("merged.exr");
    let out = rayorder().arg("merge-tiles").arg("--out").arg(&merged).args(&tiles).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let checksum = whole["ao_checksum"].as_str().unwrap();
    assert!(String::from_utf8_lossy(&out.stdout).contains(checksum), "{}", String::from_utf8_lossy(&out.stdout));
    let (a, b) = (
        rayorder_render::output::read_exr_y(&merged).unwrap(),
        rayorder_render::output::read_exr_y(&whole_path).unwrap(),
    );
    assert_eq!(a, b);
    // Missing and overlapping tiles are refused.
    let out = rayorder().arg("merge-tiles").arg("--out").arg(&merged).args(&tiles[..2]).output().unwrap();
    assert!(String::from_utf8_lossy(&out.stderr).contains("uncovered"), "{}", String::from_utf8_lossy(&out.stderr));
    let twice = [&tiles[..], &tiles[..1]].concat();
    let out = rayorder().arg("merge-tiles").arg("--out").arg(&merged).args(&twice).output().unwrap();
    assert!(String::from_utf8_lossy(&out.stderr).contains("overlaps"), "{}", String::from_utf8_lossy(&out.stderr));
}

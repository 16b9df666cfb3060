//! `rayorder bench` end to end: every output file (tables, CSVs, charts,
//! images), every cell of results.json (Table 1's in the first BVH layout,
//! one per order in the other), the studies' entries, Table 1's speedups
//! and the trace table's Mrays/s recomputed from the stored numbers, and
//! index.html in headless Chromium (`support::page`).

use serde_json::Value;
use std::path::Path;
use std::process::Command;

mod support;

const SCENES: [&str; 2] = ["builtin:corner", "builtin:plane"];
/// The run's entries by default (issue 13 item 5): each scene scrambled,
/// the headline with the scene's label and the studies, then unscrambled.
const ENTRIES: [(&str, &str, bool); 4] = [
    ("builtin:corner", "corner", true),
    ("builtin:corner", "corner-unscrambled", false),
    ("builtin:plane", "plane", true),
    ("builtin:plane", "plane-unscrambled", false),
];
const CELLS: [(&str, &str); 10] = [
    ("static-1d", "none"),
    ("static-3d", "none"),
    ("hash32", "radix"),
    ("hash32", "bitonic"),
    ("hash192", "radix"),
    ("hash192", "bitonic"),
    ("csd32", "radix"),
    ("csd32", "bitonic"),
    ("tile-sort", "tile"),
    ("coherent-gen", "tile"),
];

/// The orders of the trace table, each with its cell's sort: the cells of
/// the second layout.
const TRACE_CELLS: [(&str, &str); 7] = [
    ("static-1d", "none"),
    ("static-3d", "none"),
    ("hash32", "radix"),
    ("hash192", "radix"),
    ("csd32", "radix"),
    ("tile-sort", "tile"),
    ("coherent-gen", "tile"),
];
const LAYOUTS: [&str; 2] = ["cwbvh", "bvh2"];

fn run_bench(backend: &str, out: &Path) -> String {
    run_bench_with(backend, out, &SCENES, &[])
}

fn run_bench_with(backend: &str, out: &Path, scenes: &[&str], extra: &[&str]) -> String {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_rayorder"));
    cmd.args(["bench", "--quick"]).args(extra);
    for s in scenes {
        cmd.args(["--scene", s]);
    }
    cmd.args(["--width", "32", "--height", "24", "--spp", "2", "--runs", "1", "--backend", backend])
        .arg("--out")
        .arg(out);
    let result = cmd.output().unwrap();
    assert!(result.status.success(), "{}", String::from_utf8_lossy(&result.stderr));
    String::from_utf8(result.stdout).unwrap()
}

fn number(v: &Value, what: &str) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("{what} is not a number: {v}"))
}

/// Table 1's cell (the first layout's).
fn find_cell<'a>(scene: &'a Value, order: &str, sort: &str) -> &'a Value {
    find_layout_cell(scene, order, sort, LAYOUTS[0])
}

fn find_layout_cell<'a>(scene: &'a Value, order: &str, sort: &str, bvh: &str) -> &'a Value {
    scene["cells"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["order"] == order && c["sort"] == sort && c["bvh"] == bvh)
        .unwrap_or_else(|| panic!("no cell {order} {sort} {bvh} in {}", scene["scene"]))
}

fn median(cell: &Value, key: &str) -> f64 {
    number(&cell[key]["median"], key)
}

fn check(backend: &str) {
    let dir = tempfile::tempdir().unwrap();
    let stdout = run_bench(backend, dir.path());
    for file in [
        "table1.md",
        "accuracy.md",
        "results.json",
        "results.csv",
        "keys.csv",
        "samples.csv",
        "workgroups.csv",
        "effects.csv",
        "effects.md",
        "cost_model.json",
    ] {
        assert!(dir.path().join(file).is_file(), "{file} missing");
    }
    let mut charts = vec![
        "fig4_csd_phases.png",
        "fig6_times.png",
        "keys_times.png",
        "keys_lanes.png",
        "keys_pareto.png",
        "samples_error.png",
    ];
    if backend == "gpu" {
        charts.push("fig3_workgroup.png");
    }
    for chart in charts {
        let img = image::open(dir.path().join(chart)).unwrap_or_else(|e| panic!("{chart}: {e}"));
        assert!(img.width() >= 640 && img.height() >= 400, "{chart} is {}x{}", img.width(), img.height());
    }
    for (_, label, _) in ENTRIES {
        let (w, h, ao) = rayorder_render::output::read_exr_y(&dir.path().join(format!("{label}-ao.exr"))).unwrap();
        assert_eq!((w, h, ao.len()), (32, 24, 32 * 24));
        let png = std::fs::read(dir.path().join(format!("{label}.png"))).unwrap();
        assert_eq!(&png[1..4], b"PNG");
    }
    let table = std::fs::read_to_string(dir.path().join("table1.md")).unwrap();
    let accuracy = std::fs::read_to_string(dir.path().join("accuracy.md")).unwrap();
    assert_eq!(stdout, format!("{table}\n{accuracy}"), "stdout must be exactly the tables");

    let json: Value = serde_json::from_slice(&std::fs::read(dir.path().join("results.json")).unwrap()).unwrap();
    assert!(json["adapter"].as_str().is_some_and(|s| !s.is_empty()));
    assert_eq!(json["settings"]["runs"], 1);
    assert_eq!(json["settings"]["width"], 32);
    assert_eq!(json["settings"]["backend"], backend);
    let scenes = json["scenes"].as_array().unwrap();
    assert_eq!(scenes.len(), ENTRIES.len());
    assert_eq!(json["settings"]["scramble"], "both");
    assert_eq!(json["settings"]["bvh"], serde_json::json!(LAYOUTS));
    let layout_cells: Vec<(&str, &str, &str)> = CELLS
        .iter()
        .map(|&(o, s)| (o, s, LAYOUTS[0]))
        .chain(TRACE_CELLS.iter().map(|&(o, s)| (o, s, LAYOUTS[1])))
        .collect();
    for (scene, (name, label, scrambled)) in scenes.iter().zip(ENTRIES) {
        assert_eq!(
            (&scene["scene"], &scene["label"], &scene["scramble"]),
            (&name.into(), &label.into(), &scrambled.into())
        );
        assert_eq!(scene["bvh"], LAYOUTS[0]);
        assert_eq!(scene["cells"].as_array().unwrap().len(), layout_cells.len());
        let checksum = &find_cell(scene, "static-1d", "none")["ao_checksum"];
        for &(order, sort, bvh) in &layout_cells {
            let c = find_layout_cell(scene, order, sort, bvh);
            let (nodes, bytes) = (c["bvh_nodes"].as_u64().unwrap(), c["bvh_bytes"].as_u64().unwrap());
            let node_size = if bvh == "cwbvh" { 80 } else { 64 };
            assert_eq!(bytes, nodes * node_size + scene["triangles"].as_u64().unwrap() * 48, "{order} {bvh}");
            assert!(number(&c["bvh_build_ms"], "bvh_build_ms") > 0.0);
            for key in ["render_ms", "trace_ms", "shade_ms", "reorder_ms", "total_ms"] {
                let m = median(c, key);
                assert!(m.is_finite(), "{order} {sort} {key} = {m}");
                let samples = c[key]["samples"].as_array().unwrap();
                assert_eq!(samples.len(), 1);
                assert_eq!(number(&samples[0], key), m);
            }
            assert!(!c["pass_median_ms"].as_object().unwrap().is_empty());
            assert!(c["ao_rays"].as_u64().unwrap() > 0);
            assert!(c["hit_pixels"].as_u64().unwrap() > 0);
            assert!(number(&c["mrays_per_s"], "mrays_per_s").is_finite());
            assert_eq!(&c["ao_checksum"], checksum, "{order} {sort} {bvh} gave another AO image");
        }
    }
    // The trace table: one row per scene and layout, Mrays/s per order as
    // results.json has them.
    for (scene, (_, label, _)) in scenes.iter().zip(ENTRIES) {
        for bvh in LAYOUTS {
            let prefix = format!("| {label} | {bvh} |");
            let line = table.lines().find(|l| l.starts_with(&prefix)).unwrap_or_else(|| panic!("no row {prefix}"));
            let fields: Vec<&str> = line.trim_matches('|').split('|').map(str::trim).collect();
            assert_eq!(fields.len(), 5 + TRACE_CELLS.len(), "{line}");
            let first = find_layout_cell(scene, "static-1d", "none", bvh);
            assert_eq!(fields[2], first["bvh_nodes"].to_string(), "{line}");
            for (&(order, sort), shown) in TRACE_CELLS.iter().zip(&fields[5..]) {
                let c = find_layout_cell(scene, order, sort, bvh);
                assert_eq!(*shown, format!("{:.2}", number(&c["mrays_per_s"], "mrays_per_s")), "{line}");
            }
        }
    }
    for (scene, (_, label, scrambled)) in scenes.iter().zip(ENTRIES) {
        // The studies run on the scrambled entry of each scene alone.
        if !scrambled {
            assert!(scene["keys"].as_array().unwrap().is_empty(), "{label}: key study");
            assert!(scene["samples"].is_null() && scene["workgroup_sweep"].is_null(), "{label}: studies");
            continue;
        }
        // Key precision: the static orders, 5 keys, the 8 family keys
        // of extension E7 and the 2 leaf keys of E11 with hash32, hash192, the keys with an origin
        // part on the quantile grid (E10), tile-sort, coherent-gen; each
        // with lockstep statistics for every subgroup width.
        let keys = scene["keys"].as_array().unwrap();
        let names: Vec<&str> = keys.iter().map(|k| k["key"].as_str().unwrap()).collect();
        let families = [
            "origin-32",
            "origin-64",
            "octant-32",
            "octahedral-32",
            "origin-dir-32",
            "origin-dir-64",
            "two-point-32",
            "two-point-64",
        ];
        let mut want = vec!["none", "none", "30+2", "27+4", "24+8", "18+14", "64"];
        want.extend(families);
        want.extend(["leaf-32", "leaf-64"]);
        want.push("192");
        let quantile = ["24+8", "30+2", "origin-32", "two-point-32", "64", "192"];
        want.extend(quantile);
        want.extend(["none", "none"]);
        assert_eq!(names, want);
        let grids: Vec<&str> = keys.iter().map(|k| k["origin_grid"].as_str().unwrap()).collect();
        let quantile_rows = keys.len() - 2 - quantile.len()..keys.len() - 2;
        for (i, g) in grids.iter().enumerate() {
            assert_eq!(*g, if quantile_rows.contains(&i) { "quantile" } else { "box" }, "key row {i}");
        }
        let last: Vec<&Value> = keys[keys.len() - 2..].iter().map(|k| &k["order"]).collect();
        assert_eq!(last, ["tile-sort", "coherent-gen"]);
        // The Pareto table has one row per key-study row.
        let label = scene["label"].as_str().unwrap_or_else(|| scene["scene"].as_str().unwrap());
        let head = format!("**Reorder cost against trace gain, {label}**");
        let at = accuracy.find(&head).unwrap_or_else(|| panic!("no Pareto table for {label}"));
        let rows = accuracy[at..].lines().skip(4).take_while(|l| l.starts_with("| ")).count();
        assert_eq!(rows, keys.len(), "Pareto rows of {label}");
        assert!(accuracy[at..].lines().skip(4).take(rows).any(|l| l.ends_with("| yes |")), "{label}: no front");
        let lanes = scene["lanes"].as_array().unwrap();
        assert!(!lanes.is_empty());
        for k in keys {
            for field in ["reorder_ms", "trace_ms", "total_ms"] {
                assert!(median(k, field).is_finite(), "{field} of key {}", k["key"]);
            }
            let lockstep = k["lockstep"].as_array().unwrap();
            assert_eq!(lockstep.len(), lanes.len());
            for l in lockstep {
                let share = number(&l["active_lane_share"], "active_lane_share");
                assert!(share > 0.0 && share <= 1.0, "share {share}");
                assert!(number(&l["nodes_per_ray"], "nodes_per_ray") > 0.0);
            }
        }
        // Samples: 1..64 spp, the error falls from 1 to 64 samples.
        let points = scene["samples"]["points"].as_array().unwrap();
        let spp: Vec<u64> = points.iter().map(|p| p["spp"].as_u64().unwrap()).collect();
        assert_eq!(spp, [1, 2, 4, 8, 16, 32, 64]);
        let rmse: Vec<f64> = points.iter().map(|p| number(&p["rmse"], "rmse")).collect();
        assert!(rmse.iter().all(|r| r.is_finite()));
        assert!(rmse[6] <= rmse[0], "RMSE at 64 spp {} above 1 spp {}", rmse[6], rmse[0]);
        let sweep = &scene["workgroup_sweep"];
        if backend == "gpu" {
            let sizes: Vec<u64> =
                sweep.as_array().unwrap().iter().map(|p| p["workgroup_size"].as_u64().unwrap()).collect();
            assert_eq!(sizes, [32, 64, 128, 256, 512]);
        } else {
            assert!(sweep.is_null());
        }
    }
    // Where the run's own time went, and the studies' run count.
    for phase in ["table 1", "figure 3", "key precision", "samples", "effects"] {
        assert!(number(&json["phase_s"][phase], phase).is_finite());
    }
    assert_eq!(json["settings"]["study_runs"], 1);
    // `--runs 1`: one timed round of the key study's interleaved rows.
    assert_eq!(json["settings"]["key_rounds"], 1);
    assert!(accuracy.contains("one timed round over every row after a warm-up round"), "{accuracy}");
    // Effects: what a frame does not call for costs nothing.
    let effects = json["effects"].as_array().unwrap();
    assert_eq!(effects.len(), 6);
    for e in effects {
        let ms = |k: &str| number(&e[k]["median"], k);
        let frame = e["frame"].as_str().unwrap();
        let skipped: Vec<&str> = e["skipped"].as_array().unwrap().iter().map(|v| v.as_str().unwrap()).collect();
        // What does not run costs exactly nothing; what runs is shown by
        // its counts and pass lists, not by a time (no timing assertions).
        let no_ao = e["spp"] == 0;
        assert_eq!(no_ao, skipped.contains(&"any_hit"), "{frame}");
        if no_ao {
            assert_eq!(ms("ao_ms"), 0.0, "{frame}: AO time without AO");
        }
        let lit = e["scene"] == "lit-room";
        assert_eq!(lit, e["shadow_rays_cast"].as_u64().unwrap() > 0, "{frame}");
        assert_eq!(!lit, skipped.contains(&"shadow_any_hit"), "{frame}");
        if !lit {
            assert_eq!(ms("shadow_ms"), 0.0, "{frame}: shadow time without shadow rays");
        }
        if e["order"] != "hash32" {
            assert_eq!(ms("shadow_reorder_ms"), 0.0, "{frame}: shadow reorder without a dynamic order");
        }
        let fetched = e["texel_fetches"].as_u64().unwrap() > 0;
        assert_eq!(fetched, lit && e["textures"] == true, "{frame}: texels");
        assert_eq!(!fetched, skipped.contains(&"texture_fetch"), "{frame}");
        if !fetched {
            assert_eq!(ms("texture_ms"), 0.0, "{frame}: texture time without texel fetches");
        }
    }
    assert_eq!(std::fs::read_to_string(dir.path().join("effects.csv")).unwrap().lines().count(), 7);
    let csv = std::fs::read_to_string(dir.path().join("results.csv")).unwrap();
    // Every cell, and each scene's `auto` row.
    assert_eq!(csv.lines().count(), 1 + ENTRIES.len() * (layout_cells.len() + 1));
    assert_eq!(csv.lines().filter(|l| l.contains(",auto,auto,")).count(), ENTRIES.len());
    assert!(csv.starts_with("scene,order,sort,bvh,"), "{csv}");
    assert_eq!(csv.lines().filter(|l| l.contains(",bvh2,")).count(), ENTRIES.len() * TRACE_CELLS.len());

    // Speedup rows: `render: ORDER` and `reorder + render: ORDER[ (SORT)]`,
    // one column per scene, each `base / other` with two decimals.
    let mut checked = 0;
    for line in table.lines().filter(|l| l.starts_with("| render:") || l.starts_with("| reorder + render:")) {
        let fields: Vec<&str> = line.trim_matches('|').split('|').map(str::trim).collect();
        let (label, values) = fields.split_first().unwrap();
        assert_eq!(values.len(), scenes.len(), "{line}");
        let with_reorder = label.starts_with("reorder + render:");
        let spec = label.split_once(": ").unwrap().1;
        let (order, sort) = match spec.split_once(" (") {
            Some((o, s)) => (o, s.trim_end_matches(')')),
            None if spec.starts_with("static") => (spec, "none"),
            None if spec == "tile-sort" || spec == "coherent-gen" => (spec, "tile"),
            None => (spec, "radix"),
        };
        for (scene, shown) in scenes.iter().zip(values) {
            let time = |c: &Value| median(c, "render_ms") + if with_reorder { median(c, "reorder_ms") } else { 0.0 };
            let base = time(find_cell(scene, "static-1d", "none"));
            let other = time(find_cell(scene, order, sort));
            let want = if other > 0.0 { format!("{:.2}x", base / other) } else { "n/a".to_string() };
            assert_eq!(*shown, want, "{line}");
            checked += 1;
        }
    }
    assert_eq!(checked, (6 + 9) * scenes.len(), "expected 6 render-only and 9 reorder + render speedup rows");

    // `--order auto` (extension E9): each scene's row chose a fixed order and gave its image; the
    // cost model of the run prices every order in both layouts, for this adapter.
    for scene in scenes {
        let auto = &scene["auto"];
        let chosen = auto["chosen"].as_str().unwrap();
        assert!(CELLS.iter().any(|&(o, _)| o == chosen), "auto chose {chosen}");
        assert_eq!(auto["cell"]["ao_checksum"], find_cell(scene, "static-1d", "none")["ao_checksum"]);
        let probe_ms = number(&auto["probe_ms"], "probe_ms");
        assert!(probe_ms > 0.0 && number(&auto["predicted_ms"], "predicted_ms").is_finite());
        assert!(median(&auto["cell"], "reorder_ms") >= probe_ms);
        let probes = scene["probes"].as_array().unwrap();
        assert_eq!(probes.len(), LAYOUTS.len());
        // The interleaved rounds: Table 1's cells but the bitonic ones, each timed once per round, with
        // per-round ratios to static-1d's frame of the same round.
        let rounds = json["settings"]["key_rounds"].as_u64().unwrap() as usize;
        let samples_of = |v: &Value, k: &str| -> Vec<f64> {
            v[k]["samples"].as_array().unwrap().iter().map(|x| number(x, k)).collect()
        };
        let round_cells = scene["rounds"].as_array().unwrap();
        let in_rounds: Vec<(&str, &str)> =
            round_cells.iter().map(|c| (c["order"].as_str().unwrap(), c["sort"].as_str().unwrap())).collect();
        assert_eq!(in_rounds, TRACE_CELLS, "{round_cells:?}");
        let static1d_rounds = samples_of(&round_cells[0], "ms");
        for c in round_cells {
            let own = samples_of(c, "ms");
            assert_eq!(own.len(), rounds, "{c}");
            assert_eq!(samples_of(c, "reorder_ms").len(), rounds, "{c}");
            assert_eq!(samples_of(c, "trace_ms").len(), rounds, "{c}");
            for (i, ratio) in samples_of(c, "vs_static1d").into_iter().enumerate() {
                assert!((ratio - static1d_rounds[i] / own[i]).abs() < 1e-9, "{c}");
            }
        }
        // `auto`'s check: the best fixed order is the rounds' lowest median, and each ratio is
        // its own round's frames'.
        let paired = &auto["paired"];
        let best = round_cells.iter().min_by(|a, b| median(a, "ms").total_cmp(&median(b, "ms"))).unwrap();
        assert_eq!((&paired["best_order"], &paired["best_sort"]), (&best["order"], &best["sort"]), "{paired}");
        let (a, b, s) =
            (samples_of(paired, "auto_ms"), samples_of(paired, "best_ms"), samples_of(paired, "static1d_ms"));
        assert_eq!(a.len(), rounds, "{paired}");
        assert!(a.iter().chain(&b).chain(&s).all(|&ms| ms > 0.0), "{paired}");
        for (i, ratio) in samples_of(paired, "vs_best").into_iter().enumerate() {
            assert!((ratio - b[i] / a[i]).abs() < 1e-9, "{paired}");
            assert!((samples_of(paired, "vs_static1d")[i] - s[i] / a[i]).abs() < 1e-9, "{paired}");
        }
        if best["order"] == "static-1d" {
            assert_eq!(b, s, "the best is static-1d: its frames are static-1d's");
        }
        let chose = paired["chose"].as_array().unwrap();
        assert!(chose.iter().all(|c| CELLS.iter().any(|&(o, _)| o == c.as_str().unwrap())), "{paired}");
    }
    assert!(table.contains("| **auto, interleaved rounds: vs best fixed order** |"), "{table}");
    assert!(table.contains("| rounds: hash32 (radix) |") && table.contains("| rounds: coherent-gen |"), "{table}");
    let first_auto = &scenes[0]["auto"]["calibrated_on"];
    assert_eq!(first_auto, &serde_json::json!([ENTRIES[0].1]));
    assert!(table.contains("| auto (chosen order) |") && table.contains("| **reorder + render: auto** |"), "{table}");
    let model: Value = serde_json::from_slice(&std::fs::read(dir.path().join("cost_model.json")).unwrap()).unwrap();
    assert_eq!(model["format"], "rayorder-cost-model/1");
    let adapter = model["adapter"].as_str().unwrap();
    assert_eq!(adapter == "cpu", backend == "cpu", "{adapter}");
    let entries = model["entries"].as_array().unwrap();
    for &(order, sort, bvh) in &layout_cells {
        let sort = (sort != "none" && sort != "tile").then_some(sort);
        let found = entries.iter().any(|e| {
            e["order"] == order && e["bvh"] == bvh && e["sort"].as_str() == sort && e["samples"] == ENTRIES.len()
        });
        assert!(found, "cost model: no entry of {order} ({sort:?}, {bvh}) from every scene");
    }

    // The page of the same run: every chart, every table row.
    assert_eq!(json["complete"], true);
    support::page::check(dir.path());
}

#[test]
fn bench_on_the_cpu_writes_every_result_and_consistent_speedups() {
    check("cpu");
}

/// `--bvh bvh2`: Table 1 in the binary layout alone.
#[test]
fn bench_with_one_layout_runs_table_1_in_it() {
    let dir = tempfile::tempdir().unwrap();
    let stdout = run_bench_with("cpu", dir.path(), &SCENES[..1], &["--table-only", "--bvh", "bvh2"]);
    let json: Value = serde_json::from_slice(&std::fs::read(dir.path().join("results.json")).unwrap()).unwrap();
    assert_eq!(json["settings"]["bvh"], serde_json::json!(["bvh2"]));
    let cells = json["scenes"][0]["cells"].as_array().unwrap();
    assert_eq!(cells.len(), CELLS.len());
    assert!(cells.iter().all(|c| c["bvh"] == "bvh2"), "{cells:?}");
    assert!(stdout.contains("bvh2 BVH") && stdout.contains("| corner | bvh2 |"), "{stdout}");
    assert!(!stdout.contains("| corner | cwbvh |"), "{stdout}");
}

#[test]
fn bench_on_the_gpu_writes_every_result_and_consistent_speedups() {
    if rayorder_gpu::context::test_context().is_none() {
        return;
    }
    check("gpu");
}

/// `--open`: the page's path is the last line of stdout (after the
/// tables); without a display nothing is opened, and stderr says so.
#[test]
fn bench_open_prints_the_page_path() {
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_rayorder"))
        .args(["bench", "--quick", "--table-only", "--open", "--scene", SCENES[0], "--bvh", "cwbvh"])
        .args(["--width", "32", "--height", "24", "--spp", "2", "--runs", "1", "--backend", "cpu", "--out"])
        .arg(dir.path())
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    let stdout = String::from_utf8(out.stdout).unwrap();
    let page = dir.path().join("index.html").canonicalize().unwrap();
    assert_eq!(stdout.lines().last(), Some(page.to_str().unwrap()), "{stdout}");
    let table = std::fs::read_to_string(dir.path().join("table1.md")).unwrap();
    assert_eq!(stdout, format!("{table}{}\n", page.display()));
    if !cfg!(target_os = "macos") {
        assert!(stderr.contains("no display to open it on"), "{stderr}");
    }
}

/// The default run's budget (issue 15 item 3), on a frame just above the
/// studies' 256 x 256: neither `--quick`, `--runs`, `--bvh` nor `--full`,
/// so Table 1's cells time one run after a warm-up at the studies' size,
/// in the default layout alone (the key study three interleaved rounds),
/// and every timed frame still gives the scene's one AO image; with
/// `--bvh cwbvh,bvh2` both layouts run.
#[test]
fn the_default_run_warms_up_small_and_times_one_run_of_one_layout() {
    let run = |extra: &[&str]| {
        let dir = tempfile::tempdir().unwrap();
        let out = Command::new(env!("CARGO_BIN_EXE_rayorder"))
            .args(["bench", "--table-only", "--scene", "builtin:plane"])
            .args(extra)
            .args(["--width", "300", "--height", "260", "--spp", "1", "--backend", "cpu", "--out"])
            .arg(dir.path())
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let json: Value = serde_json::from_slice(&std::fs::read(dir.path().join("results.json")).unwrap()).unwrap();
        (String::from_utf8(out.stdout).unwrap(), json)
    };
    for (extra, layouts) in [(&[][..], &["cwbvh"][..]), (&["--bvh", "cwbvh,bvh2"][..], &LAYOUTS[..])] {
        let (stdout, json) = run(extra);
        let settings = &json["settings"];
        assert_eq!(settings["runs"], 1);
        // The key study would take the median of 3 interleaved rounds.
        assert_eq!(settings["key_rounds"], 3);
        assert_eq!(settings["bvh"], serde_json::json!(layouts));
        // 256^2 / (300 * 260) of the pixels, in the frame's aspect.
        assert_eq!(settings["warm_up_at"], serde_json::json!([274, 238]));
        let cells = json["scenes"][0]["cells"].as_array().unwrap();
        let want = CELLS.len() + (layouts.len() - 1) * TRACE_CELLS.len();
        assert_eq!(cells.len(), want, "{extra:?}");
        let checksum = &cells[0]["ao_checksum"];
        for c in cells {
            assert_eq!(c["total_ms"]["samples"].as_array().unwrap().len(), 1, "{c}");
            assert_eq!(&c["ao_checksum"], checksum, "{c}");
        }
        assert!(stdout.contains("One timed run per cell (after 1 warm-up run at 274 x 238 pixels)"), "{stdout}");
        assert!(stdout.contains("at one timed run of the trace"), "{stdout}");
    }
}

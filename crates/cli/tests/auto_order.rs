//! `rayorder render --order auto` end to end (extension E9): the chosen
//! order's image, the report's `auto`, the cost-model file from
//! `--cost-model` or `RAYORDER_COST_MODEL`, and every way that file can be
//! unusable giving a warning and the built-in model, never a failure.

use serde_json::Value;
use std::path::Path;
use std::process::{Command, Output};

fn rayorder() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_rayorder"));
    c.env_remove("RAYORDER_COST_MODEL");
    c
}

const FRAME: [&str; 10] =
    ["render", "--scene", "builtin:city", "--width", "48", "--height", "32", "--spp", "4", "--scramble"];

fn render(extra: &[&str], report: &Path, env: Option<&Path>) -> (Output, Value) {
    let mut c = rayorder();
    c.args(FRAME).args(["--backend", "cpu", "--quiet"]).args(extra).arg("--report").arg(report);
    if let Some(model) = env {
        c.env("RAYORDER_COST_MODEL", model);
    }
    let out = c.output().unwrap();
    assert!(out.status.success(), "{extra:?}: {}", String::from_utf8_lossy(&out.stderr));
    let json = serde_json::from_slice(&std::fs::read(report).unwrap()).unwrap();
    (out, json)
}

/// A cost model for the CPU backend in which only `cheap` reorders for free.
fn model_favouring(cheap: &str, adapter: &str) -> String {
    let orders = ["static-1d", "static-3d", "hash32", "hash192", "csd32", "tile-sort", "coherent-gen"];
    let entries: Vec<Value> = orders
        .iter()
        .flat_map(|&o| {
            let sorts: Vec<Option<&str>> = if ["hash32", "hash192", "csd32"].contains(&o) {
                vec![Some("radix"), Some("bitonic")]
            } else {
                vec![None]
            };
            sorts.into_iter().map(move |s| {
                let mut e = serde_json::json!({
                    "order": o, "bvh": "cwbvh",
                    "reorder_ns_per_slot": if o == cheap { 0.0 } else { 1e6 }, "trace_ns_per_step": 1.0
                });
                if let Some(s) = s {
                    e["sort"] = s.into();
                }
                e
            })
        })
        .collect();
    serde_json::json!({ "format": "rayorder-cost-model/1", "adapter": adapter, "lanes": 8, "entries": entries })
        .to_string()
}

#[test]
fn auto_renders_the_chosen_order_and_reports_why() {
    let dir = tempfile::tempdir().unwrap();
    let report = dir.path().join("r.json");
    let (_, fixed) = render(&["--order", "static-1d"], &report, None);
    let (out, json) = render(&["--order", "auto"], &report, None);
    let stderr = String::from_utf8_lossy(&out.stderr);
    let auto = &json["auto"];
    assert_eq!(json["order"], auto["chosen"]);
    assert_eq!(json["ao_checksum"], fixed["ao_checksum"], "auto changed the image");
    assert_eq!(auto["cost_model"], "built-in (cpu)");
    assert!(auto.get("cost_model_warning").is_none());
    for key in ["reason", "predicted_ms", "measured_ms", "probe", "expected_slots", "candidates", "unpriced"] {
        assert!(auto.get(key).is_some(), "auto.{key} missing: {auto}");
    }
    assert_eq!(json["reorder_ms"]["probe"], auto["probe"]["ms"]);
    assert!(stderr.contains(&format!("auto: chose {}", auto["chosen"].as_str().unwrap())), "{stderr}");
    assert!(!stderr.contains("warning"), "{stderr}");
}

#[test]
fn the_stored_model_decides_from_the_flag_or_the_environment() {
    let dir = tempfile::tempdir().unwrap();
    let report = dir.path().join("r.json");
    let model = dir.path().join("model.json");
    for cheap in ["csd32", "static-3d", "coherent-gen"] {
        std::fs::write(&model, model_favouring(cheap, "cpu")).unwrap();
        let (out, json) = render(&["--order", "auto", "--cost-model", model.to_str().unwrap()], &report, None);
        assert_eq!(json["order"], cheap, "{}", String::from_utf8_lossy(&out.stderr));
        assert_eq!(json["auto"]["cost_model"], format!("file {}", model.display()));
        let (_, from_env) = render(&["--order", "auto"], &report, Some(&model));
        assert_eq!(from_env["order"], cheap);
    }
    // The plan of `auto` is the chosen order's plan.
    std::fs::write(&model, model_favouring("hash192", "cpu")).unwrap();
    let out = rayorder()
        .args(FRAME)
        .args(["--backend", "cpu", "--order", "auto", "--plan", "--cost-model"])
        .arg(&model)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success() && stdout.starts_with("auto: hash192 ("), "{stdout}");
    assert!(stdout.contains("order hash192"), "{stdout}");
}

#[test]
fn an_unusable_model_file_warns_and_falls_back() {
    let dir = tempfile::tempdir().unwrap();
    let report = dir.path().join("r.json");
    let path = |name: &str| dir.path().join(name);
    std::fs::write(path("garbage.json"), "{ this is not json").unwrap();
    std::fs::write(path("format.json"), model_favouring("csd32", "cpu").replace("rayorder-cost-model/1", "v0"))
        .unwrap();
    std::fs::write(path("negative.json"), model_favouring("csd32", "cpu").replace("1.0}", "-1.0}")).unwrap();
    std::fs::write(path("other.json"), model_favouring("csd32", "some GPU | driver | Vulkan")).unwrap();
    std::fs::create_dir(path("folder.json")).unwrap();
    for (name, why) in [
        ("missing.json", "No such file"),
        ("garbage.json", "not a cost model"),
        ("format.json", "format `v0`"),
        ("negative.json", "is -1"),
        ("other.json", "made on `some GPU | driver | Vulkan`, this frame runs on `cpu`"),
        ("folder.json", ""),
    ] {
        let file = path(name);
        let (out, json) = render(&["--order", "auto", "--cost-model", file.to_str().unwrap()], &report, None);
        let stderr = String::from_utf8_lossy(&out.stderr);
        let warning = json["auto"]["cost_model_warning"].as_str().unwrap_or_else(|| panic!("{name}: no warning"));
        assert!(warning.starts_with(&format!("cost model {}: ", file.display())) && warning.contains(why), "{warning}");
        assert!(stderr.contains(&format!("warning: {warning}")), "{name}: {stderr}");
        assert_eq!(json["auto"]["cost_model"], "built-in (cpu)", "{name}");
    }
}

#[test]
fn an_unknown_order_names_auto_among_the_choices() {
    let out = rayorder().args(FRAME).args(["--backend", "cpu", "--order", "fastest"]).output().unwrap();
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("coherent-gen, auto"), "{stderr}");
}

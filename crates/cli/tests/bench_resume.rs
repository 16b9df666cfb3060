//! `rayorder bench` interrupted and resumed (issue 15 item 5): a run
//! killed after its first cells leaves only whole, readable files, and
//! `--resume` completes it with the cells of an uninterrupted run, keeping
//! those measured before; a folder of other settings, version or adapter,
//! or a damaged results.json, is refused with what differs, and left as
//! it was. CPU backend, `--table-only`, tiny frames: no GPU, little time.

use serde_json::Value;
use std::collections::BTreeSet;
use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Command, Output, Stdio};

/// The settings of every run here (and `--out DIR` or `--resume DIR`).
const ARGS: [&str; 18] = [
    "bench",
    "--backend",
    "cpu",
    "--table-only",
    "--scene",
    "builtin:corner",
    "--scene",
    "builtin:plane",
    "--width",
    "32",
    "--height",
    "24",
    "--spp",
    "2",
    "--runs",
    "1",
    "--bvh",
    "cwbvh,bvh2",
];
/// Cells per scene of `--table-only` with both layouts: 10 + 7.
const CELLS_PER_SCENE: usize = 17;
const HANG: &str = "RAYORDER_BENCH_HANG_AFTER_CELLS";

fn bench(extra: &[&str], folder: (&str, &Path)) -> Output {
    bench_with(&ARGS, extra, folder)
}

/// [`ARGS`] with `flag`'s value replaced.
fn args_with<'a>(flag: &str, value: &'a str) -> Vec<&'a str> {
    let mut args: Vec<&str> = ARGS.to_vec();
    let at = args.iter().position(|a| *a == flag).unwrap() + 1;
    args[at] = value;
    args
}

fn bench_with(args: &[&str], extra: &[&str], folder: (&str, &Path)) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rayorder"))
        .args(args)
        .args(extra)
        .arg(folder.0)
        .arg(folder.1)
        .env_remove(HANG)
        .output()
        .unwrap()
}

fn results(dir: &Path) -> Value {
    serde_json::from_slice(&std::fs::read(dir.join("results.json")).unwrap()).unwrap()
}

/// Every (entry, order, sort, bvh) of a results.json (an entry is a scene
/// scrambled, or unscrambled: its label).
fn cell_set(json: &Value) -> BTreeSet<(String, String, String, String)> {
    let mut set = BTreeSet::new();
    for sc in json["scenes"].as_array().unwrap() {
        for c in sc["cells"].as_array().unwrap() {
            let s = |v: &Value| v.as_str().unwrap().to_string();
            assert!(set.insert((s(&sc["label"]), s(&c["order"]), s(&c["sort"]), s(&c["bvh"]))), "a cell twice");
        }
    }
    set
}

/// Runs the bench into `dir` and kills it (SIGKILL, as a crash or a
/// power cut would stop it) once it has saved `cells` cells.
fn interrupted_run(dir: &Path, cells: u32) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_rayorder"))
        .args(ARGS)
        .arg("--out")
        .arg(dir)
        .env(HANG, cells.to_string())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let stderr = BufReader::new(child.stderr.take().unwrap());
    let mut seen = Vec::new();
    for line in stderr.lines() {
        let line = line.unwrap();
        let hung = line.contains(&format!("hanging after {cells} cells"));
        seen.push(line);
        if hung {
            break;
        }
    }
    child.kill().unwrap();
    let status = child.wait().unwrap();
    assert!(!status.success(), "the run finished before it was killed: {seen:#?}");
}

/// Every file of `dir` reads back whole: JSON parses, images decode; no
/// temporary file is left beside them.
fn check_files_whole(dir: &Path) -> Vec<String> {
    let mut names = Vec::new();
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        assert!(!name.starts_with('.'), "a temporary file is left: {name}");
        match path.extension().and_then(|e| e.to_str()) {
            Some("json") => {
                serde_json::from_slice::<Value>(&std::fs::read(&path).unwrap())
                    .unwrap_or_else(|e| panic!("{name}: {e}"));
            }
            Some("png") => {
                image::open(&path).unwrap_or_else(|e| panic!("{name}: {e}"));
            }
            Some("exr") => {
                rayorder_render::output::read_exr_y(&path).unwrap_or_else(|e| panic!("{name}: {e}"));
            }
            _ => {
                std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{name}: {e}"));
            }
        }
        names.push(name);
    }
    names.sort();
    names
}

#[test]
fn an_interrupted_bench_keeps_whole_files_and_resume_completes_it() {
    let whole = tempfile::tempdir().unwrap();
    let out = bench(&[], ("--out", whole.path()));
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let want = cell_set(&results(whole.path()));
    // Two scenes, each scrambled and unscrambled (the default).
    assert_eq!(want.len(), 4 * CELLS_PER_SCENE);

    let dir = tempfile::tempdir().unwrap();
    interrupted_run(dir.path(), 3);
    // What the killed run left: results.json with its first 3 cells, whole.
    assert_eq!(check_files_whole(dir.path()), ["results.json"]);
    let partial = results(dir.path());
    assert_eq!(partial["complete"], false);
    let measured = cell_set(&partial);
    assert_eq!(measured.len(), 3);
    assert!(measured.is_subset(&want), "{measured:?}");

    // A write the kill cut short leaves its temporary file (here, one of
    // a process that is gone); the resumed run removes it.
    let stale = dir.path().join(".results.json.tmp-4194999-0");
    std::fs::write(&stale, "{\"half\": ").unwrap();
    let out = bench(&[], ("--resume", dir.path()));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(stderr.contains("resuming after 3 measured cells"), "{stderr}");
    assert!(!stale.exists(), "the temporary file of a killed write is left");
    let done = results(dir.path());
    assert_eq!(done["complete"], true);
    assert_eq!(cell_set(&done), want, "the resumed run's cells against an uninterrupted run's");
    assert_eq!(done["run"]["resumed_utc"].as_array().unwrap().len(), 1);
    assert_eq!(done["run"]["started_utc"], partial["run"]["started_utc"]);
    // The cells measured before the interrupt are kept as measured.
    let first = &partial["scenes"][0]["cells"];
    for c in first.as_array().unwrap() {
        let kept = done["scenes"][0]["cells"]
            .as_array()
            .unwrap()
            .iter()
            .find(|d| d["order"] == c["order"] && d["sort"] == c["sort"] && d["bvh"] == c["bvh"])
            .unwrap();
        assert_eq!(kept, c, "a cell measured before the interrupt changed");
    }
    // And the files are those of an uninterrupted run.
    assert_eq!(check_files_whole(dir.path()), check_files_whole(whole.path()));
}

/// Runs `--resume dir` with `extra` flags and expects a refusal whose
/// message has every one of `says`, leaving results.json as it was.
fn refused(dir: &Path, extra: &[&str], says: &[&str]) {
    refused_with(&ARGS, dir, extra, says);
}

fn refused_with(args: &[&str], dir: &Path, extra: &[&str], says: &[&str]) {
    let before = std::fs::read(dir.join("results.json")).unwrap();
    let out = bench_with(args, extra, ("--resume", dir));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{extra:?}: {stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    for s in says {
        assert!(stderr.contains(s), "{extra:?}: no {s:?} in {stderr}");
    }
    assert_eq!(std::fs::read(dir.join("results.json")).unwrap(), before, "a refused folder changed");
}

#[test]
fn resume_refuses_another_setup_and_a_damaged_results_file() {
    let dir = tempfile::tempdir().unwrap();
    interrupted_run(dir.path(), 1);
    refused_with(&args_with("--spp", "4"), dir.path(), &[], &["spp: the folder's 2, this run's 4"]);
    refused(dir.path(), &["--scramble"], &["scramble: the folder's \"both\", this run's \"scrambled\""]);
    let bvh2 = &["bvh: the folder's [\"cwbvh\",\"bvh2\"], this run's [\"bvh2\"]"];
    refused_with(&args_with("--bvh", "bvh2"), dir.path(), &[], bvh2);

    let path = dir.path().join("results.json");
    let original = std::fs::read_to_string(&path).unwrap();
    let edit = |f: &dyn Fn(&mut Value)| {
        let mut json: Value = serde_json::from_str(&original).unwrap();
        f(&mut json);
        std::fs::write(&path, serde_json::to_vec_pretty(&json).unwrap()).unwrap();
    };
    edit(&|j| j["version"] = "0.0.0-elsewhere".into());
    refused(dir.path(), &[], &["version: the folder's 0.0.0-elsewhere, this rayorder's"]);
    edit(&|j| j["adapter"] = "another GPU".into());
    refused(dir.path(), &[], &["adapter: the folder's \"another GPU\", this run's \"cpu reference renderer\""]);
    edit(&|j| {
        let cell = j["scenes"][0]["cells"][0].clone();
        j["scenes"][0]["cells"].as_array_mut().unwrap().push(cell);
    });
    refused(dir.path(), &[], &["results.json is damaged", "appears twice"]);
    edit(&|j| {
        j.as_object_mut().unwrap().remove("run");
    });
    refused(dir.path(), &[], &["is damaged or not a bench's results", "missing field `run`"]);
    edit(&|j| {
        j.as_object_mut().unwrap().remove("version");
    });
    refused(dir.path(), &[], &["written by a rayorder before --resume existed"]);
    // Cut short, as a disk that filled up would leave it.
    std::fs::write(&path, &original[..original.len() / 2]).unwrap();
    refused(dir.path(), &[], &["is damaged or not a bench's results"]);
    std::fs::remove_file(&path).unwrap();
    let out = bench(&[], ("--resume", dir.path()));
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no results.json to continue from"));
}

/// Killed after a scene's last cell, before its images and studies: the
/// resumed run writes the images (from a frame of its own) and runs the
/// studies, as an uninterrupted run does.
#[test]
fn resume_after_the_last_cell_of_a_scene_writes_its_images_and_studies() {
    // One scene, with the studies (--quick: the samples study at 32 x 32).
    let args = [
        "bench",
        "--quick",
        "--backend",
        "cpu",
        "--scene",
        "builtin:corner",
        "--width",
        "32",
        "--height",
        "24",
        "--spp",
        "2",
        "--runs",
        "1",
    ];
    let whole = tempfile::tempdir().unwrap();
    let out = bench_with(&args, &[], ("--out", whole.path()));
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));

    let dir = tempfile::tempdir().unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_rayorder"))
        .args(args)
        .arg("--out")
        .arg(dir.path())
        .env(HANG, CELLS_PER_SCENE.to_string())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let stderr = BufReader::new(child.stderr.take().unwrap());
    for line in stderr.lines() {
        if line.unwrap().contains("hanging after") {
            break;
        }
    }
    child.kill().unwrap();
    assert!(!child.wait().unwrap().success());
    assert_eq!(check_files_whole(dir.path()), ["results.json"]);
    let partial = results(dir.path());
    assert_eq!(partial["scenes"][0]["cells"].as_array().unwrap().len(), CELLS_PER_SCENE);
    assert_eq!(partial["scenes"][0]["keys"], serde_json::json!([]));

    let out = bench_with(&args, &[], ("--resume", dir.path()));
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let done = results(dir.path());
    let whole_json = results(whole.path());
    assert_eq!(cell_set(&done), cell_set(&whole_json));
    let key_names =
        |j: &Value| j["scenes"][0]["keys"].as_array().unwrap().iter().map(|k| k["key"].clone()).collect::<Vec<_>>();
    assert_eq!(key_names(&done), key_names(&whole_json));
    assert_eq!(done["scenes"][0]["samples"]["points"].as_array().unwrap().len(), 7);
    assert_eq!(done["effects"].as_array().unwrap().len(), 6);
    assert_eq!(check_files_whole(dir.path()), check_files_whole(whole.path()));
    // The image of the resumed run is the uninterrupted run's.
    let ao = |d: &Path| rayorder_render::output::read_exr_y(&d.join("corner-ao.exr")).unwrap();
    assert_eq!(ao(dir.path()), ao(whole.path()));
}

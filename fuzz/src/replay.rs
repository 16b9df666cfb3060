//! The minimized corpus as a regression test: every file under
//! `fuzz/corpus/TARGET/` is run once through its target (the scene loader
//! through a file, or the CLI's value parsing) and must not panic and must
//! give the outcome recorded for it in `fuzz/corpus/outcomes.tsv` (the
//! outcome's shape: ok with its counts capped, or the error's variant and
//! message, digits removed). `.ci/run` runs it (`cargo test
//! --manifest-path fuzz/Cargo.toml`). After a deliberate change to what a
//! loader accepts, `FUZZ_RECORD_OUTCOMES=1` rewrites the file (say why in
//! the commit).

use crate::{outcome_shape, run_cli, Target};
use std::collections::BTreeMap;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};

const TARGETS: [Target; 4] = [Target::Obj, Target::Ply, Target::Gltf, Target::Cli];

/// The outcome of one corpus file; the work folder's path is replaced by
/// `<dir>` so that the outcome does not depend on where it ran.
fn outcome(target: Target, data: &[u8], work: &Path) -> Result<String, String> {
    let path = work.join(format!("input.{}", target.extension(data)));
    if target != Target::Cli {
        std::fs::write(&path, data).map_err(|e| format!("writing {}: {e}", path.display()))?;
    }
    let result = catch_unwind(AssertUnwindSafe(|| match target {
        Target::Cli => run_cli(data),
        _ => outcome_shape(&rayorder_scene::load_scene(&path)),
    }));
    let dir: String = work.display().to_string().chars().filter(|c| !c.is_ascii_digit()).collect();
    // One line of the manifest per file: newlines and tabs escaped.
    let line = |s: String| s.replace(&dir, "<dir>").replace('\\', "\\\\").replace('\n', "\\n").replace('\t', "\\t");
    result.map(line).map_err(|_| "panic".to_string())
}

#[test]
fn the_minimized_corpus_replays_with_its_recorded_outcomes() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let work = std::env::temp_dir().join(format!("rayorder-fuzz-replay-{}", std::process::id()));
    std::fs::create_dir_all(&work).unwrap();
    let manifest = root.join("corpus").join("outcomes.tsv");
    let recorded: BTreeMap<String, String> = std::fs::read_to_string(&manifest)
        .unwrap_or_default()
        .lines()
        .filter_map(|l| l.split_once('\t'))
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
    let mut seen = BTreeMap::new();
    let mut failures = Vec::new();
    for target in TARGETS {
        let dir = root.join("corpus").join(target.name());
        let mut files: Vec<PathBuf> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().path()).collect();
        files.sort();
        assert!(!files.is_empty(), "no corpus in {}", dir.display());
        for file in files {
            let key = format!("{}/{}", target.name(), file.file_name().unwrap().to_string_lossy());
            let data = std::fs::read(&file).unwrap();
            match outcome(target, &data, &work) {
                Err(e) => failures.push(format!("{key}: {e}")),
                Ok(shape) => {
                    match recorded.get(&key) {
                        Some(r) if *r == shape => {}
                        Some(r) => failures.push(format!("{key}: outcome `{shape}`, recorded `{r}`")),
                        None => failures.push(format!("{key}: no recorded outcome (`{shape}`)")),
                    }
                    seen.insert(key, shape);
                }
            }
        }
    }
    let _ = std::fs::remove_dir_all(&work);
    if std::env::var_os("FUZZ_RECORD_OUTCOMES").is_some() {
        let panics: Vec<&String> = failures.iter().filter(|f| f.ends_with(": panic")).collect();
        assert!(panics.is_empty(), "corpus files that panic:\n{panics:?}");
        let text: String = seen.iter().map(|(k, v)| format!("{k}\t{v}\n")).collect();
        std::fs::write(&manifest, text).unwrap();
        return;
    }
    for key in recorded.keys().filter(|k| !seen.contains_key(*k)) {
        failures.push(format!("{key}: recorded but not in the corpus"));
    }
    assert!(failures.is_empty(), "{} corpus files failed:\n{}", failures.len(), failures.join("\n"));
}

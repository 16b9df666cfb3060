//! `rayorder bench --resume DIR` (issue 15 item 5): the results.json an
//! interrupted run left, read back and checked against the run that would
//! continue it. A folder measured with other settings, on another adapter
//! or by another version, or whose results.json does not read, is refused
//! with what differs: a resumed run never mixes numbers of two setups.

use anyhow::{anyhow, bail, Context, Result};
use serde_json::Value;
use std::path::Path;

use super::results::{BenchResults, BenchSettings};
use super::table1::CellKey;

/// The results in `dir`, as the interrupted run last wrote them.
pub(super) fn load(dir: &Path) -> Result<BenchResults> {
    let path = dir.join("results.json");
    let bytes = std::fs::read(&path)
        .with_context(|| format!("--resume {}: no results.json to continue from", dir.display()))?;
    let start_again = "Start the bench again without --resume, or into another --out";
    let json: Value = serde_json::from_slice(&bytes).map_err(|e| {
        anyhow!("--resume: {} is damaged or not a bench's results ({e}). {start_again}", path.display())
    })?;
    // Whole JSON that is not this version's results: say whose it is.
    let version = json.get("version").and_then(Value::as_str).map(str::to_string);
    serde_json::from_value(json).map_err(|e| {
        let whose = match version {
            Some(v) if v != env!("CARGO_PKG_VERSION") => {
                format!("written by rayorder {v}, not this {}", env!("CARGO_PKG_VERSION"))
            }
            Some(_) => "damaged or not a bench's results".to_string(),
            None => "damaged, or written by a rayorder before --resume existed (no version)".to_string(),
        };
        anyhow!("--resume: {} is {whose} ({e}). {start_again}", path.display())
    })
}

/// Refuses `previous` when its version, settings or adapter are not
/// this run's, naming every difference.
pub(super) fn check_setup(
    previous: &BenchResults,
    version: &str,
    settings: &BenchSettings,
    adapter: &str,
    dir: &Path,
) -> Result<()> {
    let mut differences = Vec::new();
    if previous.version != version {
        differences.push(format!("version: the folder's {}, this rayorder's {version}", previous.version));
    }
    if previous.adapter != adapter {
        differences.push(format!("adapter: the folder's {:?}, this run's {adapter:?}", previous.adapter));
    }
    differences.extend(settings_differences(&previous.settings, settings)?);
    if !differences.is_empty() {
        bail!(
            "--resume {}: its results are of another setup, and would not be comparable: {}. \
             Resume with the settings it was started with, or start a new run into another --out",
            dir.display(),
            differences.join("; ")
        );
    }
    Ok(())
}

/// Each setting whose value differs, as `name: the folder's A, this run's B`.
fn settings_differences(previous: &BenchSettings, settings: &BenchSettings) -> Result<Vec<String>> {
    // Field by field through their JSON, so that a setting added later is
    // compared without being listed here.
    let (Value::Object(old), Value::Object(new)) = (serde_json::to_value(previous)?, serde_json::to_value(settings)?)
    else {
        bail!("the settings are not a JSON object");
    };
    let mut out = Vec::new();
    for (name, value) in &new {
        match old.get(name) {
            Some(v) if v == value => {}
            Some(v) => out.push(format!("{name}: the folder's {v}, this run's {value}")),
            None => out.push(format!("{name}: not in the folder's results, this run's {value}")),
        }
    }
    for name in old.keys().filter(|k| !new.contains_key(*k)) {
        out.push(format!("{name}: in the folder's results only"));
    }
    Ok(out)
}

/// Refuses results whose scenes or cells are not the plan's: what the
/// settings allow, each once, in the planned scenes' order.
pub(super) fn check_contents(
    previous: &BenchResults,
    scenes: &[String],
    labels: &[String],
    cells: &[CellKey],
) -> Result<()> {
    let damaged = |what: String| anyhow!("--resume: results.json is damaged: {what}");
    if previous.scenes.len() > scenes.len() {
        return Err(damaged(format!("{} scenes, the settings name {}", previous.scenes.len(), scenes.len())));
    }
    for (i, sc) in previous.scenes.iter().enumerate() {
        if sc.scene != scenes[i] || sc.label != labels[i] {
            return Err(damaged(format!(
                "scene {} is {} ({}), the settings' is {}",
                i + 1,
                sc.scene,
                sc.label,
                scenes[i]
            )));
        }
        for (j, c) in sc.cells.iter().enumerate() {
            if !cells.iter().any(|k| k.matches(c)) {
                return Err(damaged(format!(
                    "{}: cell {} ({}, {}) is not one of the bench's",
                    sc.label, c.order, c.sort, c.bvh
                )));
            }
            if sc.cells[..j].iter().any(|d| d.order == c.order && d.sort == c.sort && d.bvh == c.bvh) {
                return Err(damaged(format!("{}: cell {} ({}, {}) appears twice", sc.label, c.order, c.sort, c.bvh)));
            }
        }
    }
    Ok(())
}

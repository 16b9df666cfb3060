//! The check of a bench folder's index.html in headless Chromium (issue 15
//! item 1): the page loads with no console error, every chart and scene
//! image decodes and shows, and every table row results.json (and the
//! Markdown tables) has is a row of the page.
//!
//! Chromium runs a copy of the page with a probe script first in its head:
//! the probe records errors (script errors, console errors, resources that
//! fail to load) and, after the load event, every image's decoded size and
//! every table's caption and rows, as JSON in a `<pre id="probe">` that
//! `--dump-dom` prints. The page itself has no script.

use serde_json::Value;
use std::path::Path;
use std::process::Command;
use std::sync::OnceLock;

const PROBE: &str = r#"<script>
window.__errors = [];
window.addEventListener('error', function (e) {
  var t = e.target;
  window.__errors.push(t && t.tagName ? 'failed to load ' + t.tagName + ' ' + (t.getAttribute('src') || '').slice(0, 80) : String(e.message));
}, true);
var consoleError = console.error;
console.error = function () { window.__errors.push(Array.prototype.join.call(arguments, ' ')); consoleError.apply(console, arguments); };
window.addEventListener('load', function () {
  var out = { errors: window.__errors, images: [], tables: [] };
  document.querySelectorAll('img').forEach(function (img) {
    var r = img.getBoundingClientRect();
    out.images.push({ file: img.getAttribute('data-file'), complete: img.complete, natural: [img.naturalWidth, img.naturalHeight], shown: [r.width, r.height] });
  });
  document.querySelectorAll('table').forEach(function (t) {
    var c = t.querySelector('caption');
    out.tables.push({ id: t.id, caption: c ? c.textContent : '', rows: Array.prototype.map.call(t.querySelectorAll('tbody tr'), function (tr) {
      return { shown: tr.getBoundingClientRect().height > 0, cells: Array.prototype.map.call(tr.children, function (td) { return td.textContent; }) };
    }) });
  });
  var pre = document.createElement('pre');
  pre.id = 'probe';
  pre.textContent = JSON.stringify(out);
  document.body.appendChild(pre);
});
</script>
"#;

/// The Chromium binary, installed with apt-get when missing and this
/// process may (root, apt-get present); `Err` says why not.
fn chromium() -> &'static Result<String, String> {
    static CHROMIUM: OnceLock<Result<String, String>> = OnceLock::new();
    CHROMIUM.get_or_init(|| {
        let found = || {
            ["chromium", "chromium-browser"]
                .into_iter()
                .find(|b| Command::new(b).arg("--version").output().is_ok_and(|o| o.status.success()))
                .map(String::from)
        };
        if let Some(b) = found() {
            return Ok(b);
        }
        let root = Command::new("id").arg("-u").output().is_ok_and(|o| o.stdout.trim_ascii() == b"0");
        if !root {
            return Err("chromium is not installed, and this test is not root to install it".into());
        }
        let apt = |args: &[&str]| {
            Command::new("apt-get")
                .args(args)
                .env("DEBIAN_FRONTEND", "noninteractive")
                .output()
                .map_err(|e| e.to_string())
        };
        eprintln!("installing Debian's chromium for the page test (apt-get install -y chromium)");
        let mut installed = apt(&["install", "-y", "chromium"])?;
        if !installed.status.success() {
            // No package lists yet (a fresh container): fetch them once.
            let _ = apt(&["update"]);
            installed = apt(&["install", "-y", "chromium"])?;
        }
        if !installed.status.success() {
            return Err(format!(
                "apt-get install -y chromium failed: {}",
                String::from_utf8_lossy(&installed.stderr).lines().last().unwrap_or("")
            ));
        }
        found().ok_or_else(|| "chromium installed, but it does not run".into())
    })
}

/// What the probe saw of `dir`'s index.html; `None` (said on stderr) only
/// where Chromium cannot be installed.
pub fn load(dir: &Path) -> Option<Value> {
    let browser = match chromium() {
        Ok(b) => b,
        Err(why) => {
            eprintln!("SKIPPED the index.html check in Chromium: {why}");
            return None;
        }
    };
    let page = std::fs::read_to_string(dir.join("index.html")).expect("index.html");
    assert!(page.starts_with("<!DOCTYPE html>"), "index.html: {}", &page[..page.len().min(80)]);
    assert!(!page.contains("<script") && !page.contains("http://") && !page.contains("https://"), "not self-contained");
    let head = page.find("<head>\n").expect("<head>") + "<head>\n".len();
    let probed = format!("{}{PROBE}{}", &page[..head], &page[head..]);
    // Beside index.html, so that its links to the scene images resolve.
    let copy = dir.join("probe.html");
    std::fs::write(&copy, probed).unwrap();
    let url = format!("file://{}", copy.canonicalize().unwrap().display());
    let home = tempfile::tempdir().unwrap();
    let out = Command::new(browser)
        .args(["--headless", "--no-sandbox", "--disable-gpu", "--no-first-run", "--enable-logging=stderr", "--v=0"])
        .arg(format!("--user-data-dir={}", home.path().display()))
        .args(["--virtual-time-budget=30000", "--dump-dom", &url])
        .env("HOME", home.path())
        .output()
        .expect("running chromium");
    std::fs::remove_file(&copy).unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "chromium failed: {stderr}");
    // The page runs no script: any console message is the browser's
    // complaint about it (or the probe's error record).
    let console: Vec<&str> = stderr.lines().filter(|l| l.contains(":CONSOLE")).collect();
    assert!(console.is_empty(), "console messages: {console:#?}");
    let dom = String::from_utf8_lossy(&out.stdout);
    let start = dom.find("<pre id=\"probe\">").expect("the probe did not run: no load event?") + 16;
    let end = start + dom[start..].find("</pre>").expect("</pre>");
    let json =
        dom[start..end].replace("&lt;", "<").replace("&gt;", ">").replace("&nbsp;", "\u{a0}").replace("&amp;", "&");
    let probe: Value = serde_json::from_str(&json).unwrap_or_else(|e| panic!("probe JSON: {e}: {json}"));
    assert_eq!(probe["errors"], serde_json::json!([]), "errors while loading the page");
    Some(probe)
}

fn text(v: &Value) -> &str {
    v.as_str().unwrap_or_else(|| panic!("not a string: {v}"))
}

/// The rows (cell texts) of the table with this `id`.
fn rows_by_id<'a>(probe: &'a Value, id: &str) -> Vec<Vec<&'a str>> {
    let table = probe["tables"].as_array().unwrap().iter().find(|t| t["id"] == id);
    rows(table.unwrap_or_else(|| panic!("no table #{id}")))
}

/// The rows of the table whose caption starts with `caption`.
fn rows_by_caption<'a>(probe: &'a Value, caption: &str) -> Vec<Vec<&'a str>> {
    let table = probe["tables"].as_array().unwrap().iter().find(|t| text(&t["caption"]).starts_with(caption));
    rows(table.unwrap_or_else(|| panic!("no table captioned {caption:?}")))
}

fn rows(table: &Value) -> Vec<Vec<&str>> {
    table["rows"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| {
            assert_eq!(r["shown"], true, "a row of table {} is not shown: {r}", table["id"]);
            r["cells"].as_array().unwrap().iter().map(text).collect()
        })
        .collect()
}

/// The rows of the Markdown tables in `md`, cell texts as the page shows
/// them (no `**` or backticks), table by table.
fn markdown_rows(md: &str) -> Vec<Vec<Vec<String>>> {
    let mut tables: Vec<Vec<Vec<String>>> = Vec::new();
    let mut in_table = false;
    for line in md.lines() {
        if !line.starts_with('|') {
            in_table = false;
            continue;
        }
        if !in_table {
            tables.push(Vec::new());
            in_table = true;
        }
        let cells: Vec<String> =
            line.trim().trim_matches('|').split('|').map(|c| c.trim().replace("**", "").replace('`', "")).collect();
        tables.last_mut().unwrap().push(cells);
    }
    // Drop each table's header and rule.
    tables.into_iter().map(|t| t.into_iter().skip(2).collect()).collect()
}

/// Checks the page of the bench folder `dir` against its results.json and
/// Markdown; skips (saying so) only where Chromium cannot be installed.
pub fn check(dir: &Path) {
    let Some(probe) = load(dir) else { return };
    let json: Value = serde_json::from_slice(&std::fs::read(dir.join("results.json")).unwrap()).unwrap();
    let scenes = json["scenes"].as_array().unwrap();

    // Every chart of the folder and every scene image, decoded and shown.
    let mut want: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|f| f.ends_with(".png"))
        .collect();
    want.sort();
    let mut shown: Vec<String> = Vec::new();
    for img in probe["images"].as_array().unwrap() {
        let file = text(&img["file"]).to_string();
        assert_eq!(img["complete"], true, "{file} did not load");
        for axis in 0..2 {
            assert!(img["natural"][axis].as_f64().unwrap() > 0.0, "{file} did not decode: {img}");
            assert!(img["shown"][axis].as_f64().unwrap() > 0.0, "{file} is not shown: {img}");
        }
        shown.push(file);
    }
    shown.sort();
    assert_eq!(shown, want, "the page's images against the folder's PNGs");

    // The run and its settings.
    let run = rows_by_id(&probe, "run");
    let value = |rows: &[Vec<&str>], key: &str| -> String {
        rows.iter().find(|r| r[0] == key).unwrap_or_else(|| panic!("no row {key}"))[1].to_string()
    };
    assert_eq!(value(&run, "adapter"), text(&json["adapter"]));
    assert_eq!(value(&run, "started"), text(&json["run"]["started_utc"]));
    assert!(
        value(&run, "load average at start").contains("(1 / 5 / 15 min)")
            || value(&run, "load average at start") == "not reported"
    );
    let settings = rows_by_id(&probe, "settings");
    let st = &json["settings"];
    assert_eq!(value(&settings, "image"), format!("{} x {} pixels", st["width"], st["height"]));
    assert_eq!(value(&settings, "AO samples per pixel"), st["spp"].to_string());
    assert_eq!(value(&settings, "timed runs (Table 1)"), st["runs"].to_string());

    // Table 1 and the trace table, and every study table of accuracy.md
    // (key precision, samples, Pareto, effects): row for row the Markdown's.
    let md_tables = |file: &str| markdown_rows(&std::fs::read_to_string(dir.join(file)).unwrap());
    for (prefix, file) in [("table1", "table1.md"), ("study", "accuracy.md")] {
        let tables = md_tables(file);
        assert!(!tables.is_empty(), "{file} has no table");
        for (i, md_rows) in tables.iter().enumerate() {
            let page_rows = rows_by_id(&probe, &format!("{prefix}-{}", i + 1));
            assert_eq!(page_rows, *md_rows, "table {prefix}-{} against {file}", i + 1);
        }
    }

    // Every entry of results.json is a row of its table.
    for sc in scenes {
        let label = text(&sc["label"]);
        let passes = rows_by_id(&probe, &format!("passes-{label}"));
        let cells = sc["cells"].as_array().unwrap();
        assert_eq!(passes.len(), cells.len(), "pass rows of {label}");
        for (row, c) in passes.iter().zip(cells) {
            assert_eq!(&row[..3], [text(&c["order"]), text(&c["sort"]), text(&c["bvh"])]);
            assert_eq!(row[3] == "measured", c["estimate"].is_null(), "{row:?}");
            // Each pass this cell ran has its time, with its unit; the others a dash.
            assert!(row[4..].iter().all(|v| v.ends_with(" ms") || *v == "\u{2013}"), "{row:?}");
            let timed = row[4..row.len() - 3].iter().filter(|v| v.ends_with(" ms")).count();
            assert_eq!(timed, c["pass_median_ms"].as_object().unwrap().len(), "{row:?}");
        }
        let keys = sc["keys"].as_array().unwrap();
        if !keys.is_empty() {
            let rows = rows_by_caption(&probe, &format!("Key precision, {label}"));
            let got: Vec<(&str, &str)> = rows.iter().map(|r| (r[0], r[1])).collect();
            let want: Vec<(&str, &str)> = keys.iter().map(|k| (text(&k["key"]), text(&k["order"]))).collect();
            assert_eq!(got, want, "key rows of {label}");
            let pareto = rows_by_caption(&probe, &format!("Reorder cost against trace gain, {label}"));
            assert_eq!(pareto.len(), keys.len(), "Pareto rows of {label}");
        }
        if let Some(points) = sc["samples"]["points"].as_array() {
            let rows = rows_by_caption(&probe, &format!("Samples against error, {label}"));
            let got: Vec<&str> = rows.iter().map(|r| r[0]).collect();
            let want: Vec<String> = points.iter().map(|p| p["spp"].to_string()).collect();
            assert_eq!(got, want, "samples rows of {label}");
        }
        if let Some(points) = sc["workgroup_sweep"].as_array() {
            let rows = rows_by_id(&probe, &format!("workgroups-{label}"));
            let got: Vec<&str> = rows.iter().map(|r| r[0]).collect();
            let want: Vec<String> = points.iter().map(|p| p["workgroup_size"].to_string()).collect();
            assert_eq!(got, want, "work-group rows of {label}");
            assert!(rows.iter().all(|r| r[1].ends_with(" ms") && r[2].ends_with(" Mrays/s")), "{rows:?}");
        }
    }
    if let Some(effects) = json["effects"].as_array() {
        let rows = rows_by_caption(&probe, "Effects");
        let got: Vec<&str> = rows.iter().map(|r| r[0]).collect();
        let want: Vec<&str> = effects.iter().map(|e| text(&e["frame"])).collect();
        assert_eq!(got, want, "effects rows");
    }
}

//! index.html of `rayorder bench` (issue 15): one page a researcher opens
//! instead of the folder — the run (adapter, version, date, load), the
//! settings, a short "how to read this", Table 1 and the trace table, the
//! per-pass breakdown of every cell, every study's table and every chart.
//!
//! The page is self-contained: no script, no external style or font; the
//! charts are embedded as `data:` PNGs (the page can be mailed alone) and
//! the scene images, large at the paper's size, are linked beside it. The
//! tables of table1.md and accuracy.md are converted from their Markdown
//! ([`markdown_tables`]) so that the page and the files never disagree;
//! the tables that exist only here (settings, passes, work groups) are
//! built from the results.

use anyhow::{Context, Result};
use std::collections::BTreeSet;
use std::fmt::Write as _;
use std::path::Path;

use super::format::fmt_ms;
use super::results::{BenchResults, SceneResult, ScrambleMode};

/// The page's file name in the output folder.
pub(super) const PAGE: &str = "index.html";

/// The charts in the order the page shows them, each with its caption.
const CHART_CAPTIONS: [(&str, &str); 7] = [
    ("fig6_times.png", "Figure 6: render time (solid) and reorder time (light) per order and scene."),
    ("fig4_csd_phases.png", "Figure 4: how csd32's time splits into compress, sort and decompress."),
    ("fig3_workgroup.png", "Figure 3: static-1d trace time against threads per work group."),
    ("keys_times.png", "Key precision: trace (solid) and reorder (light) time per key."),
    ("keys_lanes.png", "Key precision: share of subgroup lanes active per lockstep step (higher is more coherent)."),
    ("keys_pareto.png", "Reorder cost against trace gain: the rows on the Pareto front are labelled."),
    ("samples_error.png", "Samples per pixel against RMSE to the reference, and RMSE against frame time."),
];

/// The page of `bench`, whose files are in `out`: `charts` are the chart
/// files written there (embedded), `table1_md` and `accuracy_md` the
/// Markdown of table1.md and accuracy.md.
pub(super) fn page(
    bench: &BenchResults,
    out: &Path,
    charts: &[String],
    table1_md: &str,
    accuracy_md: &str,
    summary_md: &str,
) -> Result<String> {
    let st = &bench.settings;
    let mut s = String::new();
    s.push_str("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n");
    let _ = writeln!(s, "<title>rayorder bench: {}</title>", escape(&bench.adapter));
    s.push_str(STYLE);
    s.push_str("</head>\n<body>\n<h1>rayorder bench</h1>\n");
    if !bench.complete {
        s.push_str(
            "<p class=\"warning\">This run is incomplete: it was interrupted, and the page shows the cells \
             measured so far. <code>rayorder bench --resume DIR</code> (with the same settings) continues it.</p>\n",
        );
    }
    if !summary_md.trim().is_empty() {
        let _ = writeln!(s, "<p class=\"summary\">{}</p>", inline(summary_md.trim()));
    }
    run_section(&mut s, bench);
    s.push_str(HOW_TO_READ);

    let scrambled = match st.scramble {
        ScrambleMode::Both => {
            "scrambled (Cranley-Patterson rotation of the Halton points per pixel), the headline; the columns \
             <code>-unscrambled</code>: one Halton point set shared by every pixel, the paper's frame"
        }
        ScrambleMode::Scrambled => "scrambled: Cranley-Patterson rotation of the Halton points per pixel",
        ScrambleMode::Unscrambled => "unscrambled: one Halton point set shared by every pixel",
    };
    let _ = writeln!(s, "<h2 id=\"table1\">Table 1 ({scrambled})</h2>");
    s.push_str(&markdown_tables(table1_md, "table1"));
    chart_figures(&mut s, out, charts, &["fig6_times.png", "fig4_csd_phases.png"])?;

    s.push_str("<h2 id=\"passes\">Per-pass breakdown of each order</h2>\n");
    for sc in &bench.scenes {
        pass_table(&mut s, sc);
    }

    let with_studies = bench.scenes.iter().any(|sc| sc.workgroup_sweep.is_some() || !sc.keys.is_empty())
        || !bench.effects.is_empty()
        || !accuracy_md.trim().is_empty();
    if with_studies {
        s.push_str("<h2 id=\"studies\">Studies</h2>\n");
        for sc in &bench.scenes {
            workgroup_table(&mut s, sc, st.study_runs);
        }
        chart_figures(&mut s, out, charts, &["fig3_workgroup.png"])?;
        s.push_str(&markdown_tables(accuracy_md, "study"));
        chart_figures(
            &mut s,
            out,
            charts,
            &["keys_times.png", "keys_lanes.png", "keys_pareto.png", "samples_error.png"],
        )?;
    }
    // Any chart the list above does not name still shows.
    let shown: BTreeSet<&str> = CHART_CAPTIONS.iter().map(|(f, _)| *f).collect();
    let others: Vec<&str> = charts.iter().map(String::as_str).filter(|c| !shown.contains(c)).collect();
    chart_figures(&mut s, out, charts, &others)?;

    s.push_str("<h2 id=\"images\">Scene images</h2>\n<div class=\"images\">\n");
    for sc in &bench.scenes {
        let _ = writeln!(
            s,
            "<figure><img src=\"{png}\" data-file=\"{png}\" alt=\"{label}: the shaded image\" width=\"256\">\
             <figcaption>{label} ({tris} triangles): <a href=\"{png}\">{png}</a>, AO as float EXR \
             <a href=\"{exr}\">{exr}</a></figcaption></figure>",
            png = escape(&sc.png_image),
            exr = escape(&sc.ao_image),
            label = escape(&sc.label),
            tris = sc.triangles
        );
    }
    s.push_str(
        "</div>\n<h2 id=\"files\">Files</h2>\n<p>The same numbers: <a href=\"results.json\">results.json</a> \
                (every sample), <a href=\"results.csv\">results.csv</a>, <a href=\"table1.md\">table1.md</a>",
    );
    if with_studies {
        s.push_str(
            ", <a href=\"accuracy.md\">accuracy.md</a>, <a href=\"keys.csv\">keys.csv</a>, \
             <a href=\"samples.csv\">samples.csv</a>, <a href=\"workgroups.csv\">workgroups.csv</a>, \
             <a href=\"effects.csv\">effects.csv</a>",
        );
    }
    s.push_str(".</p>\n</body>\n</html>\n");
    Ok(s)
}

const STYLE: &str = "<style>
body { font-family: sans-serif; max-width: 80em; margin: 1em auto; padding: 0 1em; color: #222; }
table { border-collapse: collapse; margin: 0.5em 0 1.5em; font-size: 0.9em; }
caption { text-align: left; padding: 0.3em 0; }
th, td { border: 1px solid #ccc; padding: 0.2em 0.5em; }
th { background: #f0f0f0; }
td.num { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
td.mid { text-align: center; }
.wide { overflow-x: auto; }
.warning { background: #fff3cd; border: 1px solid #e0c060; padding: 0.5em; }
tr.estimated td { color: #8a4b00; font-style: italic; }
figure { margin: 1em 0; }
figure img { max-width: 100%; height: auto; border: 1px solid #ddd; }
.images { display: flex; flex-wrap: wrap; gap: 1em; }
code { background: #f4f4f4; padding: 0 0.2em; }
</style>
";

const HOW_TO_READ: &str = "<h2 id=\"how-to-read\">How to read this</h2>
<ul>
<li><strong>Every time is a median</strong> of the timed runs named in the settings, after one warm-up run that is \
not counted (without <code>--full</code> it renders at the studies' size: it only compiles pipelines and builds \
the layout); results.json keeps every sample. With one timed run (the default run's budget) a time is that run's. Times are milliseconds (ms) of GPU passes as the adapter's timestamp \
queries report them (the CPU renderer's own clocks on the cpu backend).</li>
<li><strong>Table 1</strong> is the paper's: <em>render time</em> is the AO trace (<code>any_hit</code>) plus \
<code>ao_accumulate</code> and <code>shade</code>, without the reordering; <em>reorder time</em> is keys, sort (or \
c.s.d., or the tile sort) and gather. A speedup above 1.00x means faster than <code>static-1d</code>, the order the \
rays are generated in. The render-only speedup is what the paper reports; reorder + render is what a user pays.</li>
<li><strong>Trace speed</strong> is AO rays per second of the <code>any_hit</code> pass (Mrays/s, higher is better), \
per order and BVH layout.</li>
<li><strong>Per-pass breakdown</strong>: the median of every pass of each cell; &ldquo;&ndash;&rdquo; is a pass that \
order does not run.</li>
<li><strong>Studies</strong> (unless <code>--table-only</code>): Figure 3 sweeps the work-group size; key precision \
trades sort time against lockstep coherence (active lanes per step, from a CPU model of subgroups); samples trades \
error against time; effects shows that a frame costs only what its scene calls for.</li>
<li><strong>Estimated</strong> cells are marked <em>(est.)</em> in Table 1 and <em>estimated</em> in the \
per-pass breakdown; every other number is measured. Without <code>--full</code>, a bitonic sort above 2^20 keys \
(the paper's 16.7M take 25-47 s a frame on lavapipe) is measured at a smaller frame of the same aspect and \
samples, and scaled to the run's keys by n log2(n)^2, the bitonic network's compare-exchanges; the rest of \
that cell's frame is the radix cell's, as both sorts give the same permutation. <strong>n/a</strong> is a cell \
that did not run.</li>
<li><strong>Load</strong>: a busy machine measures slower. Compare the load averages with the CPU count before \
comparing runs.</li>
</ul>
";

/// The run and settings tables.
fn run_section(s: &mut String, bench: &BenchResults) {
    let st = &bench.settings;
    let run = &bench.run;
    let load = |l: &Option<[f64; 3]>| {
        l.map_or_else(|| "not reported".to_string(), |[a, b, c]| format!("{a:.2} / {b:.2} / {c:.2} (1 / 5 / 15 min)"))
    };
    let mut rows: Vec<(&str, String)> = vec![
        ("adapter", bench.adapter.clone()),
        ("rayorder version", bench.version.clone()),
        ("started", run.started_utc.clone()),
    ];
    if !run.resumed_utc.is_empty() {
        rows.push(("resumed", run.resumed_utc.join(", ")));
    }
    rows.push(("CPUs", run.cpus.to_string()));
    rows.push(("load average at start", load(&run.load_at_start)));
    rows.push(("load average at end", load(&run.load_at_end)));
    rows.push(("complete", if bench.complete { "yes".into() } else { "no: interrupted".into() }));
    let phases: Vec<String> = bench.phase_s.iter().map(|(k, v)| format!("{k} {v:.1} s")).collect();
    rows.push(("wall time per phase", phases.join(", ")));
    key_value_table(s, "run", "The run", &rows);

    let yes_no = |b: bool| if b { "yes" } else { "no" }.to_string();
    let rows: Vec<(&str, String)> = vec![
        ("image", format!("{} x {} pixels", st.width, st.height)),
        ("AO samples per pixel", st.spp.to_string()),
        (
            "scrambled",
            match st.scramble {
                ScrambleMode::Both => "both: each scene scrambled, then unscrambled (-unscrambled)".to_string(),
                ScrambleMode::Scrambled => yes_no(true),
                ScrambleMode::Unscrambled => yes_no(false),
            },
        ),
        ("timed runs (Table 1)", st.runs.to_string()),
        ("timed runs (studies)", st.study_runs.to_string()),
        (
            "timed rounds (interleaved: key precision; Table 1 cells but the bitonic ones, and auto)",
            st.key_rounds.to_string(),
        ),
        (
            "warm-up runs",
            st.warm_up_at.map_or_else(
                || format!("{} at the run's size", st.warm_up_runs),
                |[w, h]| format!("{} at {w} x {h} pixels", st.warm_up_runs),
            ),
        ),
        ("backend", st.backend.clone()),
        ("device limits", st.limits.clone()),
        ("quick", yes_no(st.quick)),
        ("full", yes_no(st.full)),
        ("studies' frame", format!("{} x {} pixels", st.study_width, st.study_height)),
        (
            "bitonic cells",
            st.bitonic_estimated_at.map_or("measured at the run's size".into(), |[w, h]| {
                format!("estimated: measured at {w} x {h} pixels, sort scaled by n log2(n)^2")
            }),
        ),
        ("BVH layouts", st.bvh.join(", ")),
        ("scenes", bench.scenes.iter().map(|sc| sc.scene.clone()).collect::<Vec<_>>().join(", ")),
    ];
    key_value_table(s, "settings", "Settings", &rows);
}

fn key_value_table(s: &mut String, id: &str, caption: &str, rows: &[(&str, String)]) {
    let _ = writeln!(s, "<table id=\"{id}\">\n<caption><strong>{caption}</strong></caption>\n<tbody>");
    for (k, v) in rows {
        let _ = writeln!(s, "<tr><th scope=\"row\">{}</th><td>{}</td></tr>", escape(k), escape(v));
    }
    s.push_str("</tbody>\n</table>\n");
}

/// One scene's passes: a row per cell (every order, sort and layout),
/// a column per pass any cell ran.
fn pass_table(s: &mut String, sc: &SceneResult) {
    let passes: BTreeSet<&str> = sc.cells.iter().flat_map(|c| c.pass_median_ms.keys().map(String::as_str)).collect();
    let _ = writeln!(
        s,
        "<div class=\"wide\"><table id=\"passes-{label}\">\n<caption><strong>Passes, {label}</strong> \
         (median ms of each pass per cell)</caption>\n<thead><tr><th>order</th><th>sort</th><th>bvh</th>\
         <th>cell</th>",
        label = escape(&sc.label)
    );
    for p in &passes {
        let _ = write!(s, "<th>{}</th>", escape(p));
    }
    s.push_str("<th>reorder</th><th>render</th><th>frame</th></tr></thead>\n<tbody>\n");
    for c in &sc.cells {
        let how = match &c.estimate {
            None => "measured".to_string(),
            Some(e) => format!(
                "estimated: sort measured at {} x {} ({} keys), scaled {:.1}x by n log2(n)^2; the rest from {}",
                e.measured_width, e.measured_height, e.measured_keys, e.scale, e.rest_from
            ),
        };
        let class = if c.estimate.is_some() { " class=\"estimated\"" } else { "" };
        let _ = write!(
            s,
            "<tr{class}><td>{}</td><td>{}</td><td>{}</td><td>{}</td>",
            escape(&c.order),
            escape(&c.sort),
            escape(&c.bvh),
            escape(&how)
        );
        for p in &passes {
            match c.pass_median_ms.get(*p) {
                Some(ms) => {
                    let _ = write!(s, "<td class=\"num\">{}</td>", fmt_ms(*ms));
                }
                None => s.push_str("<td class=\"mid\">&ndash;</td>"),
            }
        }
        let _ = writeln!(
            s,
            "<td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td></tr>",
            fmt_ms(c.reorder_ms.median),
            fmt_ms(c.render_ms.median),
            fmt_ms(c.total_ms.median)
        );
    }
    s.push_str("</tbody>\n</table></div>\n");
}

/// Figure 3's numbers for one scene (the GPU backend's; nothing else).
fn workgroup_table(s: &mut String, sc: &SceneResult, runs: u32) {
    let Some(points) = &sc.workgroup_sweep else { return };
    let _ = writeln!(
        s,
        "<table id=\"workgroups-{label}\">\n<caption><strong>Figure 3, {label}</strong> (static-1d trace time \
         against work-group size; {runs} timed run(s))</caption>\n<thead><tr><th>threads per work group</th>\
         <th>trace</th><th>trace speed</th></tr></thead>\n<tbody>",
        label = escape(&sc.label)
    );
    for p in points {
        let _ = writeln!(
            s,
            "<tr><td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{:.2} Mrays/s</td></tr>",
            p.workgroup_size,
            fmt_ms(p.trace_ms.median),
            p.mrays_per_s
        );
    }
    s.push_str("</tbody>\n</table>\n");
}

/// The figures of `files` that are among `charts` (written this run), each
/// embedded as a `data:` PNG read from `out`.
fn chart_figures(s: &mut String, out: &Path, charts: &[String], files: &[&str]) -> Result<()> {
    for file in files {
        if !charts.iter().any(|c| c == file) {
            continue;
        }
        let path = out.join(file);
        let bytes = std::fs::read(&path).with_context(|| format!("reading {} for {PAGE}", path.display()))?;
        let caption = CHART_CAPTIONS.iter().find(|(f, _)| f == file).map_or(*file, |(_, c)| *c);
        let _ = writeln!(
            s,
            "<figure><img src=\"data:image/png;base64,{}\" data-file=\"{file}\" alt=\"{cap}\">\
             <figcaption>{cap} (<a href=\"{file}\">{file}</a>)</figcaption></figure>",
            base64(&bytes),
            file = escape(file),
            cap = escape(caption)
        );
    }
    Ok(())
}

/// The Markdown of the bench's files as HTML: each pipe table a
/// `<table id="{prefix}-N">` (N from 1) whose caption is the bold
/// paragraph just before it, other paragraphs as `<p>`. Only what the
/// bench writes is understood: pipe tables with a `|---|---:|` rule,
/// `**bold**` and `` `code` ``.
pub(super) fn markdown_tables(md: &str, prefix: &str) -> String {
    let mut html = String::new();
    let mut blocks: Vec<Vec<&str>> = Vec::new();
    let mut current: Vec<&str> = Vec::new();
    let mut in_table = false;
    for line in md.lines() {
        let is_row = line.trim_start().starts_with('|');
        if line.trim().is_empty() || (!current.is_empty() && is_row != in_table) {
            if !current.is_empty() {
                blocks.push(std::mem::take(&mut current));
            }
            if line.trim().is_empty() {
                continue;
            }
        }
        in_table = is_row;
        current.push(line);
    }
    if !current.is_empty() {
        blocks.push(current);
    }
    let mut tables = 0;
    let mut caption: Option<String> = None;
    for block in blocks {
        let table = block.first().is_some_and(|l| l.trim_start().starts_with('|'));
        if !table {
            if let Some(c) = caption.take() {
                let _ = writeln!(html, "<p>{c}</p>");
            }
            let text = block.join(" ");
            if text.starts_with("**") {
                caption = Some(inline(&text));
            } else {
                let _ = writeln!(html, "<p>{}</p>", inline(&text));
            }
            continue;
        }
        tables += 1;
        let rows: Vec<Vec<&str>> = block.iter().map(|l| split_row(l)).collect();
        let aligns: Vec<&str> = rows.get(1).map_or_else(Vec::new, |rule| {
            rule.iter()
                .map(|c| {
                    let c = c.trim();
                    match (c.starts_with(':'), c.ends_with(':')) {
                        (true, true) => " class=\"mid\"",
                        (false, true) => " class=\"num\"",
                        _ => "",
                    }
                })
                .collect()
        });
        let _ = writeln!(html, "<div class=\"wide\"><table id=\"{prefix}-{tables}\">");
        if let Some(c) = caption.take() {
            let _ = writeln!(html, "<caption>{c}</caption>");
        }
        if let Some(head) = rows.first() {
            html.push_str("<thead><tr>");
            for h in head {
                let _ = write!(html, "<th>{}</th>", inline(h.trim()));
            }
            html.push_str("</tr></thead>\n");
        }
        html.push_str("<tbody>\n");
        for row in rows.iter().skip(2) {
            html.push_str("<tr>");
            for (i, cell) in row.iter().enumerate() {
                let align = aligns.get(i).copied().unwrap_or("");
                let _ = write!(html, "<td{align}>{}</td>", inline(cell.trim()));
            }
            html.push_str("</tr>\n");
        }
        html.push_str("</tbody>\n</table></div>\n");
    }
    if let Some(c) = caption {
        let _ = writeln!(html, "<p>{c}</p>");
    }
    html
}

/// The cells of a pipe-table row (without the outer pipes).
fn split_row(line: &str) -> Vec<&str> {
    let t = line.trim();
    let t = t.strip_prefix('|').unwrap_or(t);
    let t = t.strip_suffix('|').unwrap_or(t);
    t.split('|').collect()
}

/// Escaped text with `**bold**` as `<strong>` and `` `code` `` as `<code>`.
fn inline(text: &str) -> String {
    let mut out = String::new();
    let (mut bold, mut code) = (false, false);
    let mut rest = text;
    while let Some(c) = rest.chars().next() {
        if !code && rest.starts_with("**") {
            out.push_str(if bold { "</strong>" } else { "<strong>" });
            bold = !bold;
            rest = &rest[2..];
            continue;
        }
        if c == '`' {
            out.push_str(if code { "</code>" } else { "<code>" });
            code = !code;
        } else {
            out.push_str(&escape(c.encode_utf8(&mut [0; 4])));
        }
        rest = &rest[c.len_utf8()..];
    }
    if code {
        out.push_str("</code>");
    }
    if bold {
        out.push_str("</strong>");
    }
    out
}

/// Text safe in HTML content and attribute values.
pub(super) fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

/// Standard base64 (RFC 4648, with padding), for the `data:` URIs.
pub(super) fn base64(bytes: &[u8]) -> String {
    const ALPHABET: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b = [chunk[0], chunk.get(1).copied().unwrap_or(0), chunk.get(2).copied().unwrap_or(0)];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for i in 0..4 {
            if i <= chunk.len() {
                out.push(ALPHABET[(n >> (18 - 6 * i) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

/// Prints `page`'s path on stdout, and opens it where a desktop opener
/// exists: `open` on macOS, `xdg-open` where a display is set. Opening is
/// best effort: the path printed is the answer either way.
pub(super) fn open_page(page: &Path) {
    let page = page.canonicalize().unwrap_or_else(|_| page.to_path_buf());
    println!("{}", page.display());
    let has_display = ["DISPLAY", "WAYLAND_DISPLAY"].iter().any(|v| std::env::var_os(v).is_some_and(|s| !s.is_empty()));
    let opener = if cfg!(target_os = "macos") {
        "open"
    } else if has_display {
        "xdg-open"
    } else {
        eprintln!("no display to open it on (DISPLAY and WAYLAND_DISPLAY are unset): open it in a browser");
        return;
    };
    // Not waited for: an opener may run as long as the browser it starts.
    #[allow(clippy::zombie_processes)]
    let spawned = std::process::Command::new(opener)
        .arg(&page)
        .stdin(std::process::Stdio::null())
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn();
    if let Err(e) = spawned {
        eprintln!("could not run {opener} ({e}): open it in a browser");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_of_known_strings() {
        // RFC 4648, section 10.
        let cases =
            [("", ""), ("f", "Zg=="), ("fo", "Zm8="), ("foo", "Zm9v"), ("foob", "Zm9vYg=="), ("fooba", "Zm9vYmE=")];
        for (plain, encoded) in cases {
            assert_eq!(base64(plain.as_bytes()), encoded, "{plain}");
        }
        assert_eq!(base64(b"foobar"), "Zm9vYmFy");
    }

    #[test]
    fn a_markdown_table_becomes_an_html_table_with_its_caption() {
        let md = "**Key, a** (x < y)\n\n| key | time |\n|---|---:|\n| `24+8` | 1.00 ms |\n\nAfter.\n";
        let html = markdown_tables(md, "t");
        assert_eq!(
            html,
            "<div class=\"wide\"><table id=\"t-1\">\n<caption><strong>Key, a</strong> (x &lt; y)</caption>\n\
             <thead><tr><th>key</th><th>time</th></tr></thead>\n<tbody>\n\
             <tr><td><code>24+8</code></td><td class=\"num\">1.00 ms</td></tr>\n</tbody>\n</table></div>\n\
             <p>After.</p>\n"
        );
    }
}

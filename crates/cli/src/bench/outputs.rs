//! The files and tables of `rayorder bench`: table1.md, accuracy.md,
//! effects.md, summary.md, results.json, the CSVs, the charts (drawn by
//! `crate::charts`), index.html (`html`), and the tables printed on
//! stdout.

use anyhow::Result;
use rayorder_render::output;
use std::fmt::Write as _;
use std::path::Path;

use super::auto_cell;
use super::format::{csv_field, fmt_ms, timed_runs};
use super::html;
use super::pareto;
use super::results::{cell, layout_cell, BenchResults, CellResult, SceneResult};
use super::studies::{key_study_noise, key_study_runs, KeyRow, SamplesStudy};
use super::table1::{csv, table1, TRACE_ORDERS};
use crate::charts::{self, Bars, Lines};

/// The names of every file a run writes to its output folder (the charts
/// whether or not their data turns up), for checking them before it
/// measures anything: the scenes' images (`labels`), and the studies'
/// files when `studies`.
pub(super) fn file_names(labels: &[String], studies: bool) -> Vec<String> {
    let mut names: Vec<String> = TABLE_FILES.map(String::from).into();
    if studies {
        names.extend(STUDY_FILES.map(String::from));
    }
    names.extend(CHARTS.map(String::from));
    names.push(html::PAGE.to_string());
    names.push(auto_cell::COST_MODEL_FILE.to_string());
    for label in labels {
        names.push(format!("{label}-ao.exr"));
        names.push(format!("{label}.png"));
    }
    names
}

/// Removes what a killed run's writes left in `out`: the temporary file
/// (`.{name}.tmp-{pid}-{n}`, `rayorder_render::output`'s) of one of the
/// bench's `names` whose process is gone; its whole file beside it is the
/// previous version. Best effort: a file that cannot be removed stays.
pub(super) fn remove_stale_temporaries(out: &Path, names: &[String]) {
    let Ok(entries) = std::fs::read_dir(out) else { return };
    for entry in entries.flatten() {
        let file = entry.file_name().to_string_lossy().into_owned();
        let Some(pid) = names.iter().find_map(|n| file.strip_prefix(&format!(".{n}.tmp-"))) else { continue };
        let pid = pid.split('-').next().unwrap_or("");
        let alive = !pid.is_empty() && Path::new("/proc").join(pid).exists();
        if !alive && pid.bytes().all(|b| b.is_ascii_digit()) {
            let _ = std::fs::remove_file(entry.path());
        }
    }
}

/// Writes results.json alone: what an unfinished run has measured so far
/// (`bench.complete` false), for `--resume` and for a reader of an
/// interrupted run. Atomic, like every file of the bench, so that an
/// interrupt leaves the previous version whole.
pub(super) fn write_checkpoint(bench: &BenchResults, out: &Path) -> Result<()> {
    output::write_bytes(&out.join(TABLE_FILES[1]), &serde_json::to_vec_pretty(bench)?)?;
    Ok(())
}

/// The files every run writes ([`write_results`]).
const TABLE_FILES: [&str; 4] = ["table1.md", "results.json", "results.csv", "summary.md"];
/// The files a run with the studies writes besides.
const STUDY_FILES: [&str; 6] =
    ["accuracy.md", "keys.csv", "samples.csv", "workgroups.csv", "effects.csv", "effects.md"];

/// Every chart [`write_charts`] may write.
const CHARTS: [&str; 7] = [
    "fig6_times.png",
    "fig4_csd_phases.png",
    "fig3_workgroup.png",
    "keys_times.png",
    "keys_lanes.png",
    "keys_pareto.png",
    "samples_error.png",
];

/// Writes every result file of `bench` to `out` (the studies' files when
/// `studies`) and index.html last, prints Table 1 (and the accuracy
/// tables) on stdout, and says on stderr what it wrote. Returns the
/// page's path.
pub(super) fn write_results(bench: &BenchResults, out: &Path, studies: bool) -> Result<std::path::PathBuf> {
    let table = table1(bench);
    let accuracy = accuracy_md(bench) + &pareto::pareto_md(bench) + &effects_md(bench);
    let tables = [table.clone().into_bytes(), serde_json::to_vec_pretty(bench)?, csv(bench).into_bytes()];
    for (name, bytes) in TABLE_FILES.iter().zip(&tables) {
        output::write_bytes(&out.join(name), bytes)?;
    }
    let mut written: Vec<&str> = TABLE_FILES[..tables.len()].to_vec();
    if studies {
        let files = [
            accuracy.clone().into_bytes(),
            keys_csv(bench).into_bytes(),
            samples_csv(bench).into_bytes(),
            workgroups_csv(bench).into_bytes(),
            effects_csv(bench).into_bytes(),
            effects_md(bench).into_bytes(),
        ];
        for (name, bytes) in STUDY_FILES.iter().zip(&files) {
            output::write_bytes(&out.join(name), bytes)?;
        }
        written.extend(STUDY_FILES);
    }
    // The cost model of `--order auto`, calibrated from every measured cell (extension E9).
    output::write_bytes(&out.join(auto_cell::COST_MODEL_FILE), auto_cell::model_json(bench).as_bytes())?;
    written.push(auto_cell::COST_MODEL_FILE);
    let charts = write_charts(bench, out)?;
    let summary = summary_md(bench);
    output::write_bytes(&out.join(TABLE_FILES[3]), summary.as_bytes())?;
    written.push(TABLE_FILES[3]);
    let page_path = out.join(html::PAGE);
    let study_md = if studies { accuracy.as_str() } else { "" };
    let page = html::page(bench, out, &charts, &table, study_md, &summary)?;
    output::write_bytes(&page_path, page.as_bytes())?;
    written.push(html::PAGE);
    print!("{table}");
    if studies {
        print!("\n{accuracy}");
    }
    eprintln!(
        "wrote {}, the charts ({}) and the scene images to {}",
        written.join(", "),
        charts.join(", "),
        out.display()
    );
    Ok(page_path)
}

/// The median of a pass over a cell's runs (0 when it did not run).
fn cell_pass(c: &CellResult, name: &str) -> f64 {
    c.pass_median_ms.get(name).copied().unwrap_or(0.0)
}

/// Writes every chart the results have data for; returns their file names.
fn write_charts(bench: &BenchResults, out: &Path) -> Result<Vec<String>> {
    let mut written = Vec::new();
    let scenes = &bench.scenes;
    let labels: Vec<String> = scenes.iter().map(|s| s.label.clone()).collect();
    let st = &bench.settings;
    let size = format!("{}x{}, {} spp", st.width, st.height, st.spp);
    let study_size = format!("{}x{}, {} spp", st.study_width, st.study_height, st.spp);
    let estimated =
        |order: &str, sort: &str| scenes.iter().any(|sc| cell(sc, order, sort).is_some_and(|c| c.estimate.is_some()));

    // Figure 6: render and reorder time per order and scene.
    let orders = TRACE_ORDERS;
    let values = scenes
        .iter()
        .map(|sc| {
            orders
                .iter()
                .map(|(o, so)| {
                    cell(sc, o, so).map_or(vec![f64::NAN; 2], |c| vec![c.render_ms.median, c.reorder_ms.median])
                })
                .collect()
        })
        .collect();
    let title = format!("Figure 6: render (solid) + reorder (light) per order, radix ({size})");
    charts::bars(
        &out.join("fig6_times.png"),
        &Bars {
            title: &title,
            y_desc: "milliseconds",
            groups: labels.clone(),
            bars: orders.iter().map(|(o, _)| o.to_string()).collect(),
            segments: vec!["render".into(), "reorder".into()],
            values,
            color_by_bar: true,
        },
    )?;
    written.push("fig6_times.png".to_string());

    // Figure 4: share of compress, sort and decompress in csd time.
    let sorts = ["radix", "bitonic"];
    let values = scenes
        .iter()
        .map(|sc| {
            sorts
                .iter()
                .map(|so| {
                    let Some(c) = cell(sc, "csd32", so) else { return vec![f64::NAN; 3] };
                    let parts = [
                        cell_pass(c, "csd_compress"),
                        cell_pass(c, &format!("csd_sort_{so}")),
                        cell_pass(c, "csd_decompress"),
                    ];
                    let total: f64 = parts.iter().sum();
                    parts.iter().map(|p| if total > 0.0 { 100.0 * p / total } else { f64::NAN }).collect()
                })
                .collect()
        })
        .collect();
    let bitonic_estimated = if estimated("csd32", "bitonic") { ", bitonic estimated" } else { "" };
    let title = format!("Figure 4: csd32 time shares, left bar radix, right bitonic ({size}{bitonic_estimated})");
    charts::bars(
        &out.join("fig4_csd_phases.png"),
        &Bars {
            title: &title,
            y_desc: "percent of csd time",
            groups: labels.clone(),
            bars: sorts.iter().map(|s| s.to_string()).collect(),
            segments: vec!["compress".into(), "sort".into(), "decompress".into()],
            values,
            color_by_bar: false,
        },
    )?;
    written.push("fig4_csd_phases.png".to_string());

    // Figure 3: trace time against work-group size.
    let series: Vec<(String, Vec<(f64, f64)>)> = scenes
        .iter()
        .filter_map(|sc| {
            let points = sc.workgroup_sweep.as_ref()?;
            Some((sc.label.clone(), points.iter().map(|p| (p.workgroup_size as f64, p.trace_ms.median)).collect()))
        })
        .collect();
    if !series.is_empty() {
        let title = format!("Figure 3: static-1d trace time against work-group size ({study_size})");
        charts::lines(
            &out.join("fig3_workgroup.png"),
            &Lines {
                title: &title,
                x_desc: "threads per work group",
                y_desc: "trace ms",
                log_x: true,
                log_y: false,
                series,
            },
        )?;
        written.push("fig3_workgroup.png".to_string());
    }

    // Key precision: reorder + trace per key, and lockstep lane share.
    if scenes.iter().any(|sc| !sc.keys.is_empty()) {
        let names: Vec<String> = scenes
            .iter()
            .find(|sc| !sc.keys.is_empty())
            .map(|sc| sc.keys.iter().map(KeyRow::label).collect())
            .unwrap_or_default();
        let values = scenes
            .iter()
            .map(|sc| sc.keys.iter().map(|k| vec![k.trace_ms.median, k.reorder_ms.median]).collect())
            .collect();
        let title = format!("Key precision: trace (solid) + reorder (light), radix ({study_size})");
        charts::bars(
            &out.join("keys_times.png"),
            &Bars {
                title: &title,
                y_desc: "milliseconds",
                groups: labels.clone(),
                bars: names.clone(),
                segments: vec!["trace".into(), "reorder".into()],
                values,
                color_by_bar: true,
            },
        )?;
        written.push("keys_times.png".to_string());
        let lanes = scenes.first().and_then(|sc| sc.lanes.first().copied()).unwrap_or(8);
        let values = scenes
            .iter()
            .map(|sc| {
                sc.keys
                    .iter()
                    .map(|k| vec![k.lockstep.first().map_or(f64::NAN, |l| 100.0 * l.active_lane_share)])
                    .collect()
            })
            .collect();
        let title = format!("Active lanes per lockstep step, {lanes}-wide subgroups ({study_size})");
        charts::bars(
            &out.join("keys_lanes.png"),
            &Bars {
                title: &title,
                y_desc: "percent of lanes active",
                groups: labels.clone(),
                bars: names,
                segments: vec!["active".into()],
                values,
                color_by_bar: true,
            },
        )?;
        written.push("keys_lanes.png".to_string());
        if pareto::write_chart(bench, out, &study_size)? {
            written.push("keys_pareto.png".to_string());
        }
    }

    // Samples against error, and error against time.
    let with_samples: Vec<(&SceneResult, &SamplesStudy)> =
        scenes.iter().filter_map(|sc| sc.samples.as_ref().map(|s| (sc, s))).collect();
    if let Some((_, first)) = with_samples.first() {
        let by_spp = with_samples
            .iter()
            .map(|(sc, s)| (sc.label.clone(), s.points.iter().map(|p| (p.spp as f64, p.rmse)).collect()))
            .collect();
        let by_time = with_samples
            .iter()
            .map(|(sc, s)| (sc.label.clone(), s.points.iter().map(|p| (p.total_ms.median, p.rmse)).collect()))
            .collect();
        let left_title = format!("RMSE to {} spp ({}x{}, scrambled)", first.reference_spp, first.width, first.height);
        charts::lines_pair(
            &out.join("samples_error.png"),
            &Lines {
                title: &left_title,
                x_desc: "samples per pixel",
                y_desc: "RMSE of AO",
                log_x: true,
                log_y: true,
                series: by_spp,
            },
            &Lines {
                title: "RMSE against frame time",
                x_desc: "frame ms",
                y_desc: "RMSE of AO",
                log_x: true,
                log_y: true,
                series: by_time,
            },
        )?;
        written.push("samples_error.png".to_string());
    }
    Ok(written)
}

/// What the results show, in a few sentences computed from the medians
/// (the README's Results section quotes them): the best render-only and
/// reorder + render speedups against `static-1d`, and what the keys do to
/// lockstep coherence.
fn summary_md(bench: &BenchResults) -> String {
    let mut s = String::new();
    let mut best_render: Option<(f64, String, String)> = None;
    let mut best_both: Option<(f64, String, String)> = None;
    let mut worst_both: Option<(f64, String, String)> = None;
    for sc in &bench.scenes {
        let Some(base) = cell(sc, "static-1d", "none") else { continue };
        for c in sc.cells.iter().filter(|c| c.order != "static-1d" && c.bvh == sc.bvh) {
            let r = base.render_ms.median / c.render_ms.median;
            // The interleaved rounds' median where the cell was timed in them.
            let b = match sc.round(&c.order, &c.sort) {
                Some(x) => x.vs_static1d.median,
                None => base.reorder_render_ms() / c.reorder_render_ms(),
            };
            let what = if c.sort == "none" || c.sort == "tile" {
                c.order.clone()
            } else if c.estimate.is_some() {
                format!("{} ({}, estimated)", c.order, c.sort)
            } else {
                format!("{} ({})", c.order, c.sort)
            };
            if r.is_finite() && best_render.as_ref().is_none_or(|x| r > x.0) {
                best_render = Some((r, what.clone(), sc.label.clone()));
            }
            if b.is_finite() && best_both.as_ref().is_none_or(|x| b > x.0) {
                best_both = Some((b, what.clone(), sc.label.clone()));
            }
            if b.is_finite() && worst_both.as_ref().is_none_or(|x| b < x.0) {
                worst_both = Some((b, what, sc.label.clone()));
            }
        }
    }
    if let (Some(r), Some(b), Some(w)) = (best_render, best_both, worst_both) {
        let _ = write!(
            s,
            "Against `static-1d`, the best render-only speedup is {:.2}x ({} on {}); counting the reordering \
             as a user pays it (the interleaved rounds' medians where a cell was timed in them), the best is \
             {:.2}x ({} on {}) and the worst {:.2}x ({} on {}), so on this adapter a reorder pays only where its \
             sort costs less than the trace time it saves.",
            r.0, r.1, r.2, b.0, b.1, b.2, w.0, w.1, w.2
        );
    }
    let mut lanes_line = Vec::new();
    let mut finer_gain = Vec::new();
    for sc in &bench.scenes {
        let share = |key: &str, order: &str| {
            sc.keys
                .iter()
                .find(|k| k.key == key && k.order == order && k.origin_grid == "box")
                .and_then(|k| k.lockstep.first())
                .map(|l| (100.0 * l.active_lane_share, l.lanes))
        };
        if let (Some(a), Some(b), Some(c)) =
            (share("none", "static-1d"), share("24+8", "hash32"), share("192", "hash192"))
        {
            lanes_line.push(format!(
                "{}: {:.0}% of {}-wide lanes active in static-1d order, {:.0}% with the 24+8 key, {:.0}% with the 192-bit key",
                sc.label, a.0, a.1, b.0, c.0
            ));
            finer_gain.push(c.0 - b.0);
        }
    }
    if !lanes_line.is_empty() {
        let gain = finer_gain.iter().sum::<f64>() / finer_gain.len() as f64;
        let verdict = if gain < 2.0 {
            format!("the 192-bit key adds sort time for {gain:+.1} points of active lanes on average")
        } else {
            format!("the 192-bit key buys {gain:+.1} points of active lanes on average at its higher sort time")
        };
        let _ = write!(s, " Sorting by key raises lockstep coherence ({}); {verdict}.", lanes_line.join("; "));
    }
    s.push_str(&quantile_grid_line(bench));
    s.push_str(&auto_line(bench));
    s.push_str(&layouts_line(bench));
    s.push('\n');
    s
}

/// `auto` against the best fixed order and `static-1d` in the interleaved
/// rounds (`AutoPaired`), per frame, and on how many frames it stayed
/// within 5% of both (issue 13's bound; empty without an `auto` row).
fn auto_line(bench: &BenchResults) -> String {
    let mut parts = Vec::new();
    let mut within = 0;
    for sc in &bench.scenes {
        let Some(p) = sc.auto.as_ref().and_then(|a| a.paired.as_ref()) else { continue };
        parts.push(format!(
            "{} {:.2}x the best fixed order ({}) and {:.2}x static-1d",
            sc.label, p.vs_best.median, p.best_order, p.vs_static1d.median
        ));
        within += usize::from(p.vs_best.median >= 0.95 && p.vs_static1d.median >= 0.95);
    }
    if parts.is_empty() {
        return String::new();
    }
    format!(
        " `--order auto`, reorder + render in {} interleaved round(s) against the best fixed order of Table 1's rounds and \
         static-1d (the median of the rounds' ratios; below 1.00x auto was slower): {}; within 5% of both on {within} \
         of {} frames.",
        bench.settings.key_rounds,
        parts.join("; "),
        parts.len()
    )
}

/// What the quantile origin grid (extension E10) does in the key study:
/// per scene, the spec key's and the 192-bit key's reorder + trace and
/// active lanes on the quantile grid against the box grid (empty without
/// a key study).
fn quantile_grid_line(bench: &BenchResults) -> String {
    let mut parts = Vec::new();
    for sc in &bench.scenes {
        let row = |key: &str, order: &str, grid: &str| {
            sc.keys.iter().find(|k| k.key == key && k.order == order && k.origin_grid == grid)
        };
        for (key, order) in [("24+8", "hash32"), ("192", "hash192")] {
            let (Some(b), Some(q)) = (row(key, order, "box"), row(key, order, "quantile")) else { continue };
            let lanes =
                |k: &super::studies::KeyRow| k.lockstep.first().map_or(f64::NAN, |l| 100.0 * l.active_lane_share);
            parts.push(format!(
                "{} {key}: {:.0} against {:.0} ms reorder + trace ({:.2}x), {:.0}% against {:.0}% of lanes active",
                sc.label,
                q.reorder_plus_trace_ms,
                b.reorder_plus_trace_ms,
                b.reorder_plus_trace_ms / q.reorder_plus_trace_ms,
                lanes(q),
                lanes(b)
            ));
        }
    }
    if parts.is_empty() {
        return String::new();
    }
    format!(" The quantile origin grid (extension E10) against the box grid: {}.", parts.join("; "))
}

/// What the BVH layouts do to trace speed: per scene, the other layouts'
/// `static-1d` Mrays/s against the first's (empty with one layout).
fn layouts_line(bench: &BenchResults) -> String {
    let layouts = &bench.settings.bvh;
    let Some((first, others)) = layouts.split_first() else { return String::new() };
    let mut parts = Vec::new();
    for sc in &bench.scenes {
        let Some(a) = layout_cell(sc, "static-1d", "none", first) else { continue };
        for other in others {
            let Some(b) = layout_cell(sc, "static-1d", "none", other) else { continue };
            parts.push(format!(
                "{}: {first} {:.2} against {other} {:.2} AO Mrays/s ({:.2}x) in {:.1} against {:.1} MiB",
                sc.label,
                a.mrays_per_s,
                b.mrays_per_s,
                a.mrays_per_s / b.mrays_per_s,
                a.bvh_bytes as f64 / (1u64 << 20) as f64,
                b.bvh_bytes as f64 / (1u64 << 20) as f64
            ));
        }
    }
    if parts.is_empty() {
        return String::new();
    }
    format!(" BVH layouts, static-1d trace (the same image from each): {}.", parts.join("; "))
}

/// The accuracy tables as Markdown: key precision and samples, per scene.
fn accuracy_md(bench: &BenchResults) -> String {
    let mut s = String::new();
    let st = &bench.settings;
    for sc in &bench.scenes {
        if !sc.keys.is_empty() {
            let _ = writeln!(
                s,
                "**Key precision, {}** ({} x {}, {} spp{}, radix sort, {}; lockstep model: subgroups of {} lanes)\n",
                sc.label,
                st.study_width,
                st.study_height,
                st.spp,
                if sc.scramble { ", scrambled" } else { ", unscrambled" },
                key_study_runs(st.key_rounds),
                sc.lanes.iter().map(|l| l.to_string()).collect::<Vec<_>>().join(" / ")
            );
            if let Some(note) = key_study_noise(&sc.keys) {
                let _ = writeln!(s, "{note}\n");
            }
            let lane_cols: String =
                sc.lanes.iter().map(|l| format!(" active lanes ({l}) | steps/ray ({l}) |")).collect();
            let _ = writeln!(s, "| key | order | reorder | trace | reorder + trace | frame | nodes/ray |{lane_cols}");
            let _ = writeln!(s, "|---|---|---:|---:|---:|---:|---:|{}", "---:|---:|".repeat(sc.lanes.len()));
            for k in &sc.keys {
                let lanes: String = k
                    .lockstep
                    .iter()
                    .map(|l| format!(" {:.1}% | {:.1} |", 100.0 * l.active_lane_share, l.lockstep_nodes_per_ray))
                    .collect();
                let _ = writeln!(
                    s,
                    "| {} | {} | {} | {} | {} | {} | {:.1} |{lanes}",
                    k.key,
                    k.order,
                    fmt_ms(k.reorder_ms.median),
                    fmt_ms(k.trace_ms.median),
                    fmt_ms(k.reorder_plus_trace_ms),
                    fmt_ms(k.total_ms.median),
                    k.lockstep.first().map_or(f64::NAN, |l| l.nodes_per_ray),
                );
            }
            s.push('\n');
        }
        if let Some(sm) = &sc.samples {
            let _ = writeln!(
                s,
                "**Samples against error, {}** ({} x {}, scrambled, {}; RMSE over all pixels to a {}-spp reference that took {}; {})\n",
                sc.label,
                sm.width,
                sm.height,
                sm.order,
                sm.reference_spp,
                fmt_ms(sm.reference_total_ms),
                timed_runs(st.study_runs)
            );
            let _ = writeln!(s, "| spp | RMSE | frame | trace | AO rays |");
            let _ = writeln!(s, "|---:|---:|---:|---:|---:|");
            for p in &sm.points {
                let _ = writeln!(
                    s,
                    "| {} | {:.5} | {} | {} | {} |",
                    p.spp,
                    p.rmse,
                    fmt_ms(p.total_ms.median),
                    fmt_ms(p.trace_ms.median),
                    p.ao_rays
                );
            }
            s.push('\n');
        }
    }
    s
}

/// The effects study as a Markdown table (part of accuracy.md and stdout).
fn effects_md(bench: &BenchResults) -> String {
    let mut s = String::new();
    if bench.effects.is_empty() {
        return s;
    }
    let st = &bench.settings;
    let _ = writeln!(
        s,
        "**Effects: a frame costs what its scene calls for** (built-in lit-room: 2 lights, textured; {} x {}, {} spp unless N = 0; {}; AO = ao_ray_gen + AO reorder + any_hit + ao_accumulate, shadows = every shadow_* pass)\n",
        st.study_width,
        st.study_height,
        st.spp,
        timed_runs(st.study_runs)
    );
    let _ = writeln!(s, "| frame | passes run | AO | shadows | of which shadow reorder | texture fetch | frame | shadow rays | texels | skipped |");
    let _ = writeln!(s, "|---|---:|---:|---:|---:|---:|---:|---:|---:|---|");
    // A phase that did not run shows as "none", not as a time.
    let time = |ms: f64| if ms == 0.0 { "none".to_string() } else { fmt_ms(ms) };
    for e in &bench.effects {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            e.frame,
            e.passes_run,
            time(e.ao_ms.median),
            time(e.shadow_ms.median),
            time(e.shadow_reorder_ms.median),
            time(e.texture_ms.median),
            fmt_ms(e.total_ms.median),
            e.shadow_rays_cast,
            e.texel_fetches,
            e.skipped.join(", ")
        );
    }
    s.push('\n');
    s
}

fn effects_csv(bench: &BenchResults) -> String {
    let mut s = String::from(
        "frame,scene,spp,order,textures,passes_run,ao_ms,shadow_ms,shadow_reorder_ms,texture_ms,total_ms,shadow_rays_cast,texel_fetches,skipped\n",
    );
    for e in &bench.effects {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{:.4},{:.4},{:.4},{:.4},{:.4},{},{},{}",
            csv_field(&e.frame),
            e.scene,
            e.spp,
            e.order,
            e.textures,
            e.passes_run,
            e.ao_ms.median,
            e.shadow_ms.median,
            e.shadow_reorder_ms.median,
            e.texture_ms.median,
            e.total_ms.median,
            e.shadow_rays_cast,
            e.texel_fetches,
            csv_field(&e.skipped.join(" "))
        );
    }
    s
}

fn keys_csv(bench: &BenchResults) -> String {
    let mut s = String::from(
        "scene,key,order,bits,reorder_ms,trace_ms,reorder_plus_trace_ms,total_ms,lanes,nodes_per_ray,active_lane_share,lockstep_nodes_per_ray\n",
    );
    for sc in &bench.scenes {
        for k in &sc.keys {
            for l in &k.lockstep {
                let _ = writeln!(
                    s,
                    "{},{},{},{},{},{},{},{},{},{},{},{}",
                    csv_field(&sc.scene),
                    k.key,
                    k.order,
                    k.bits,
                    k.reorder_ms.median,
                    k.trace_ms.median,
                    k.reorder_plus_trace_ms,
                    k.total_ms.median,
                    l.lanes,
                    l.nodes_per_ray,
                    l.active_lane_share,
                    l.lockstep_nodes_per_ray
                );
            }
        }
    }
    s
}

fn samples_csv(bench: &BenchResults) -> String {
    let mut s = String::from("scene,width,height,spp,rmse,total_ms,trace_ms,ao_rays,reference_spp\n");
    for sc in &bench.scenes {
        if let Some(sm) = &sc.samples {
            for p in &sm.points {
                let _ = writeln!(
                    s,
                    "{},{},{},{},{},{},{},{},{}",
                    csv_field(&sc.scene),
                    sm.width,
                    sm.height,
                    p.spp,
                    p.rmse,
                    p.total_ms.median,
                    p.trace_ms.median,
                    p.ao_rays,
                    sm.reference_spp
                );
            }
        }
    }
    s
}

fn workgroups_csv(bench: &BenchResults) -> String {
    let mut s = String::from("scene,workgroup_size,trace_ms,mrays_per_s\n");
    for sc in &bench.scenes {
        for p in sc.workgroup_sweep.iter().flatten() {
            let _ =
                writeln!(s, "{},{},{},{}", csv_field(&sc.scene), p.workgroup_size, p.trace_ms.median, p.mrays_per_s);
        }
    }
    s
}
